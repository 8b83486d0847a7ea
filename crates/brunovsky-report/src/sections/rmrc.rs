//! Section 5: the two-link arm and resolved motion rate control — the
//! slides' table reproduced (both printed examples, four methods each, both
//! ESM forms, in brunovsky-ode's ode45 mode and at a tight tolerance), the
//! finer figures of an independent ode45 port, end-effector paths, arm
//! drawings like the slides', `V(t)`, joint rates, the smallest singular
//! value, and convergence maps over a grid of initial configurations.

use std::f64::consts::PI;

use brunovsky_control::ControlError;
use brunovsky_control::{RmrcMethod, RmrcRun, rmrc_run};
use brunovsky_ode::{Dop853, DormandPrince45, colon};
use brunovsky_plants::TwoLinkArm;
use brunovsky_sym::Expr;
use nalgebra::Vector2;

use super::common::matrix;
use crate::plot::{ArmDrawing, CategoryMap, LinePlot, Marker, Style};
use crate::{BoxError, Cell, Math, Options, Published, Section, SectionSpec, Status, Table};

/// The section's place in the report.
pub const SPEC: SectionSpec = SectionSpec {
    id: "rmrc",
    title: "Two-link arm: resolved motion rate control",
    build,
};

/// The slides' printed `sum(abs(dq))` pairs, as printed: (example, method label, [sum |theta1|, sum |theta2|]).
const PRINTED: [(usize, &str, [&str; 2]); 8] = [
    (1, "J^-1", ["97.19", "417.98"]),
    (1, "J_d^-1", ["102.41", "413.28"]),
    (1, "J_d^T", ["103.22", "415.68"]),
    (1, "ESM", ["84.33", "401.02"]),
    (2, "J^-1", ["3.57", "308.58"]),
    (2, "J_d^-1", ["3.75", "298.35"]),
    (2, "J_d^T", ["14.39", "286.80"]),
    (2, "ESM", ["0.00", "270.15"]),
];

/// The independent ode45 port's unrounded sums and step statistics (seeds README):
/// (example, method, [sums], [steps, failed, f-evals]).
const PORT: [(usize, &str, [&str; 2], [&str; 3]); 6] = [
    (1, "J^-1", ["97.186514", "417.977417"], ["16", "0", "97"]),
    (1, "J_d^-1", ["102.405598", "413.275009"], ["18", "0", "109"]),
    (1, "J_d^T", ["103.219128", "415.681899"], ["19", "0", "115"]),
    (2, "J^-1", ["3.571260", "308.576434"], ["25", "0", "151"]),
    (2, "J_d^-1", ["3.753992", "298.353016"], ["24", "0", "145"]),
    (2, "J_d^T", ["14.391214", "286.801331"], ["29", "0", "175"]),
];

/// The two examples: (q0, rd).
fn examples() -> [(Vector2<f64>, Vector2<f64>); 2] {
    [
        (Vector2::new(0.0, PI / 2.0), Vector2::new(0.0, 1.0)),
        (Vector2::new(0.0, PI / 8.0), Vector2::new(1.0, 1.0)),
    ]
}

fn methods_for(label: &str) -> Vec<RmrcMethod> {
    match label {
        "J^-1" => vec![RmrcMethod::JacobianInverse],
        "J_d^-1" => vec![RmrcMethod::ConstantJdInverse],
        "J_d^T" => vec![RmrcMethod::ConstantJdTranspose],
        _ => vec![RmrcMethod::EsmCode, RmrcMethod::EsmSlide],
    }
}

fn build(opts: &Options, s: &mut Section) -> Result<(), BoxError> {
    let arm = TwoLinkArm::default();
    s.prose(
        "The slides' planar arm (l1 = l2 = 1 m), velocity-controlled: `theta' = u`, tip `r = g(theta)`, \
         `r' = J(theta) u`. Every law drives `e = r_d - r` to zero: RMRC `u = lambda J^-1 e` (the closed loop \
         is `r' = lambda e`, a straight line), the constant-gain variants `lambda J_d^-1 e` and `lambda J_d^T e` \
         with `J_d = J(theta_d)`, and efficient second-order minimization (ESM). The Jacobian, derived \
         symbolically:",
    );
    let sym = TwoLinkArm::<Expr>::symbolic();
    let q = Vector2::new(Expr::sym("theta1"), Expr::sym("theta2"));
    let j = sym.jacobian(&q);
    let rows = vec![
        vec![j[(0, 0)].clone(), j[(0, 1)].clone()],
        vec![j[(1, 0)].clone(), j[(1, 1)].clone()],
    ];
    s.formula(
        Math::eq(
            Math::seq(&[
                Math::ident("J"),
                Math::op("("),
                Math::ident("theta"),
                Math::op(")"),
            ]),
            matrix(&rows),
        )
        .formula(),
    );
    s.prose(
        "The code's ESM line `(K + Ja) \\ (rd - r) / 2` is `((J + J_d) \\ e) / 2` (MATLAB's `\\` and `/` \
         associate left to right): a quarter of the gain of the slide's `lambda ((J + J_d)/2)^-1 e`. Both forms \
         are run and both are compared with the printed ESM pair. `theta_d` is the inverse-kinematics branch \
         nearest `q0` (the slides' `invkin(rd, q0)`).",
    );

    // The slides' J_d and J_d^-1 of example 1.
    let (q0, rd) = examples()[0];
    let (qd, _) = arm.ik_nearest(&rd, &q0)?;
    let jd = arm.jacobian(&qd);
    let jdi = jd.try_inverse().ok_or("J_d of example 1 is singular")?;
    let mut jt = Table::published(
        "slides-jd",
        "Example 1: the slides' J_d and J_d^-1 (exact entries) against ours",
    );
    let printed_jd = [["-1", "-1/2"], ["0", "-sqrt(3)/2"]];
    let printed_jdi = [["-1", "1/sqrt(3)"], ["0", "-2/sqrt(3)"]];
    for (name, printed, ours) in [("J_d", printed_jd, jd), ("J_d^-1", printed_jdi, jdi)] {
        for i in 0..2 {
            for k in 0..2 {
                let pv = brunovsky_sym::parse(printed[i][k])?.eval(&Default::default())?;
                let diff = ours[(i, k)] - pv;
                let status = if diff.abs() <= 1e-12 {
                    Status::Reproduced
                } else {
                    Status::NotReproduced {
                        ours: format!("{:.12}", ours[(i, k)]),
                    }
                };
                jt.claim(
                    &format!("{name} ({}, {})", i + 1, k + 1),
                    printed[i][k],
                    &format!("{:.12}", ours[(i, k)]),
                    &format!("{diff:.1e} (tolerance 1e-12)"),
                    status,
                );
            }
        }
    }
    s.prose(&format!(
        "Example 1 (q0 = (0, pi/2), r0 = (1, 1), rd = (0, 1)): theta_d = ({:.6}, {:.6}) = (pi/6, 2 pi/3).",
        qd[0], qd[1]
    ));
    s.table(jt);

    // The table: ode45 mode and a tight reference.
    let tspan = colon(0.0, 0.1, 20.0)?;
    let ode45 = DormandPrince45::ode45();
    let tight = Dop853::new(1e-12, 1e-12);
    let mut runs: Vec<(usize, RmrcMethod, RmrcRun)> = Vec::new();
    for (ex, (q0, rd)) in examples().iter().enumerate() {
        for m in [
            RmrcMethod::JacobianInverse,
            RmrcMethod::ConstantJdInverse,
            RmrcMethod::ConstantJdTranspose,
            RmrcMethod::EsmCode,
            RmrcMethod::EsmSlide,
        ] {
            runs.push((ex + 1, m, rmrc_run(&arm, m, q0, rd, 1.0, &tspan, &ode45)?));
        }
    }
    let find = |ex: usize, m: RmrcMethod| runs.iter().find(|r| r.0 == ex && r.1 == m).map(|r| &r.2);
    s.heading("The slides' table");
    s.prose(
        "Each printed pair is MATLAB's `sum(abs(dq))` over `[~, dq] = ode45(odefun, 0:0.1:20, q0, [], rd, K)`: the \
         sums of |theta1| and |theta2| over the 201 output times. Ours are computed with brunovsky-ode's ode45 \
         mode (MATLAB's defaults: RelTol 1e-3, AbsTol 1e-6, its initial step, output through its interpolant), \
         lambda = 1.",
    );
    let mut t = Table::published(
        "slides-table",
        "The slides' RMRC table: sum |theta_i| over the 201 output times (ode45 mode; ESM in the code's form)",
    );
    let mut t_esm = Table::published(
        "slides-esm-slide-form",
        "The printed ESM pairs against the slide's ESM form lambda ((J + J_d)/2)^-1 e (ode45 mode)",
    );
    let mut t_tight = Table::published(
        "slides-table-tight",
        "The slides' table at a tight tolerance (DOP853, rtol = atol = 1e-12; ESM in the code's form)",
    );
    for (ex, label, pair) in PRINTED {
        let (q0, rd) = examples()[ex - 1];
        for m in methods_for(label) {
            let run = find(ex, m).ok_or("missing run")?;
            let tight_run = rmrc_run(&arm, m, &q0, &rd, 1.0, &tspan, &tight)?;
            for (i, printed) in pair.iter().enumerate() {
                let what = format!("example {ex}, {}, sum |theta{}|", m.label(), i + 1);
                if m == RmrcMethod::EsmSlide {
                    t_esm.compare(&what, Published::new(printed)?, run.sum_abs_q[i]);
                } else {
                    t.compare(&what, Published::new(printed)?, run.sum_abs_q[i]);
                    t_tight.compare(&what, Published::new(printed)?, tight_run.sum_abs_q[i]);
                }
            }
        }
    }
    let count = |t: &Table| {
        t.rows
            .iter()
            .filter(|r| matches!(&r[4], Cell::Status(Status::Reproduced)))
            .count()
    };
    s.prose(&format!(
        "ode45 mode: {} of {} printed numbers reproduced. The slide's ESM form reproduces {} of the {} printed ESM \
         numbers, so the printed ESM pairs come from the code's form `((J + J_d) \\ e) / 2`. At a tight tolerance \
         {} of {} reproduce: the printed second decimals belong to ode45's loose defaults, not to the exact \
         solution.",
        count(&t),
        t.rows.len(),
        count(&t_esm),
        t_esm.rows.len(),
        count(&t_tight),
        t_tight.rows.len()
    ));
    s.table(t);
    s.table(t_esm);
    s.table(t_tight);

    // The independent port's unrounded figures and step statistics.
    let mut pt = Table::published(
        "port-figures",
        "Against an independent ode45 port (seeds README): unrounded sums and steps / failed / f-evals",
    );
    for (ex, label, sums, stats) in PORT {
        let m = methods_for(label)[0];
        let run = find(ex, m).ok_or("missing run")?;
        for (i, p) in sums.iter().enumerate() {
            pt.compare(
                &format!("example {ex}, {label}, sum |theta{}|", i + 1),
                Published::new(p)?,
                run.sum_abs_q[i],
            );
        }
        let ours = [run.stats.steps, run.stats.rejected, run.stats.rhs_evals];
        for (k, name) in ["steps", "failed", "f-evals"].iter().enumerate() {
            pt.compare(
                &format!("example {ex}, {label}, {name}"),
                Published::new(stats[k])?,
                ours[k] as f64,
            );
        }
    }
    s.table(pt);

    // Figures per example.
    let shown = [
        RmrcMethod::JacobianInverse,
        RmrcMethod::ConstantJdInverse,
        RmrcMethod::ConstantJdTranspose,
        RmrcMethod::EsmCode,
        RmrcMethod::EsmSlide,
    ];
    for (ex, (q0, rd)) in examples().iter().enumerate() {
        let ex = ex + 1;
        s.heading(&format!(
            "Example {ex}: q0 = ({:.4}, {:.4}), rd = ({}, {})",
            q0[0], q0[1], rd[0], rd[1]
        ));
        let r0 = arm.fk(q0);
        let mut paths = LinePlot::new(&format!("Example {ex}: end-effector paths"), "x (m)", "y (m)")
            .equal_aspect()
            .size(620, 520)
            .legend(crate::plot::Legend::LowerLeft)
            .marker((r0[0], r0[1]), " r0", false)
            .marker((rd[0], rd[1]), " rd", true);
        let mut vplot =
            LinePlot::new(&format!("Example {ex}: V(t) = |r_d - r|^2"), "t (s)", "log10 V").size(620, 320);
        let mut uplot = LinePlot::new(
            &format!("Example {ex}: joint rate |theta'(t)|"),
            "t (s)",
            "|u| (rad/s)",
        )
        .size(620, 320);
        let mut splot = LinePlot::new(
            &format!("Example {ex}: smallest singular value of J"),
            "t (s)",
            "sigma_min(J) (m)",
        )
        .size(620, 320);
        let mut drawings = Vec::new();
        for (k, m) in shown.iter().enumerate() {
            let run = find(ex, *m).ok_or("missing run")?;
            let tips: Vec<(f64, f64)> = run.q.iter().map(|q| arm.fk(q)).map(|r| (r[0], r[1])).collect();
            paths = paths.add_colored(&m.label(), tips.clone(), Style::Line, k);
            vplot = vplot.add_colored(
                &m.label(),
                run.t
                    .iter()
                    .zip(&run.log)
                    .map(|(t, l)| (*t, l.v.max(1e-300).log10()))
                    .collect(),
                Style::Line,
                k,
            );
            uplot = uplot.add_colored(
                &m.label(),
                run.t.iter().zip(&run.log).map(|(t, l)| (*t, l.u_norm)).collect(),
                Style::Line,
                k,
            );
            splot = splot.add_colored(
                &m.label(),
                run.t
                    .iter()
                    .zip(&run.log)
                    .map(|(t, l)| (*t, l.sigma_min))
                    .collect(),
                Style::Line,
                k,
            );
            let step = if opts.quick { 4 } else { 2 };
            let frames = run
                .q
                .iter()
                .step_by(step)
                .map(|q| {
                    let e = arm.elbow_position(q);
                    let r = arm.fk(q);
                    [(0.0, 0.0), (e[0], e[1]), (r[0], r[1])]
                })
                .collect();
            let d = ArmDrawing {
                title: format!("{} (ex. {ex})", m.label()),
                frames,
                path: tips,
                target: Some((rd[0], rd[1])),
                reach: 2.2,
                size: (340, 360),
            };
            drawings.push(d.render(
                &format!("ex{ex}-arm-{}", crate::model::slug(&m.label())),
                &format!(
                    "{}: the arm at every {} output time (light: early), sums ({:.2}, {:.2}).",
                    m.label(),
                    if step == 2 { "second" } else { "fourth" },
                    run.sum_abs_q[0],
                    run.sum_abs_q[1]
                ),
            )?);
        }
        s.plot(paths.render(
            &format!("ex{ex}-paths"),
            "End-effector paths: only J^-1 moves on the straight line r' = lambda e.",
        )?);
        s.plot_grid(drawings);
        s.plot_grid(vec![
            vplot.render(
                &format!("ex{ex}-v"),
                "V(t) on a log scale: exponential decay for J^-1 (slope 2 lambda / ln 10).",
            )?,
            uplot.render(&format!("ex{ex}-rates"), "Joint-rate norm along the motion.")?,
            splot.render(
                &format!("ex{ex}-sigma"),
                "Smallest singular value of J(theta) along the motion (0: singular).",
            )?,
        ]);
    }

    convergence_maps(opts, s, &arm)?;
    Ok(())
}

fn convergence_maps(opts: &Options, s: &mut Section, arm: &TwoLinkArm) -> Result<(), BoxError> {
    s.heading("Convergence over initial configurations");
    let n = if opts.quick { 9 } else { 37 };
    let (q0s, rd) = (examples()[0].0, examples()[0].1);
    let grid: Vec<f64> = (0..n)
        .map(|i| -PI + 2.0 * PI * (i as f64 + 0.5) / n as f64)
        .collect();
    s.prose(&format!(
        "From each of {n} x {n} initial configurations in [-pi, pi]^2, every law runs 60 s towards rd = (0, 1) \
         (Dormand–Prince 5(4), rtol 1e-6, output every 0.25 s); damped least squares \
         `lambda J^T (J J^T + mu^2 I)^-1 e` (mu = 0.1) is beside them. A run converged when |r_d - r| < 1e-3 m \
         at t = 60 s; its convergence time is the first output time from which |r_d - r| stays below 1e-3 m. A run \
         is singular when the matrix its law inverts loses rank on the way (it is stopped there). The second row \
         of maps shows which of the two inverse-kinematics solutions each run ends in."
    ));
    let methods = [
        RmrcMethod::JacobianInverse,
        RmrcMethod::ConstantJdInverse,
        RmrcMethod::ConstantJdTranspose,
        RmrcMethod::EsmCode,
        RmrcMethod::EsmSlide,
        RmrcMethod::DampedLeastSquares { mu: 0.1 },
    ];
    let tspan = colon(0.0, 0.25, 60.0)?;
    let integ = DormandPrince45::new(1e-6, 1e-9);
    let mut time_maps = Vec::new();
    let mut branch_maps = Vec::new();
    let mut summary = Table::new(
        "convergence-summary",
        &format!("Outcomes over the {n} x {n} grid of initial configurations"),
        &[
            "method",
            "converged",
            "not converged",
            "singular",
            "other failure",
            "median time (s)",
            "ends with sin theta2 > 0",
        ],
    );
    let branches = vec![
        ("ends with sin theta2 > 0".to_string(), Some(0)),
        ("ends with sin theta2 < 0".to_string(), Some(1)),
        ("singular, not converged or failed".to_string(), None),
    ];
    for (k, m) in methods.iter().enumerate() {
        let mut times = vec![vec![f64::NAN; n]; n];
        let mut branch = vec![vec![2usize; n]; n];
        let mut counts = [0usize; 4];
        let mut conv_times = Vec::new();
        for (iy, &q2) in grid.iter().enumerate() {
            for (ix, &q1) in grid.iter().enumerate() {
                let q0 = Vector2::new(q1, q2);
                match rmrc_run(arm, *m, &q0, &rd, 1.0, &tspan, &integ) {
                    Ok(run) if run.final_error < 1e-3 => {
                        counts[0] += 1;
                        let last_out = run.log.iter().rposition(|l| l.v.sqrt() >= 1e-3);
                        let tc = last_out.map_or(0.0, |i| run.t[(i + 1).min(run.t.len() - 1)]);
                        times[iy][ix] = tc;
                        conv_times.push(tc);
                        branch[iy][ix] = if run.q_final[1].sin() > 0.0 { 0 } else { 1 };
                    }
                    Ok(_) => counts[1] += 1,
                    Err(
                        ControlError::SingularJacobian { .. } | ControlError::SingularTargetJacobian { .. },
                    ) => counts[2] += 1,
                    Err(_) => counts[3] += 1,
                }
            }
        }
        conv_times.sort_by(f64::total_cmp);
        let median = conv_times.get(conv_times.len() / 2).copied();
        let positive = branch.iter().flatten().filter(|&&b| b == 0).count();
        summary.row(vec![
            Cell::text(m.label()),
            Cell::text(counts[0].to_string()),
            Cell::text(counts[1].to_string()),
            Cell::text(counts[2].to_string()),
            Cell::text(counts[3].to_string()),
            median.map_or(Cell::text("-"), |t| Cell::num(t, 2)),
            Cell::text(positive.to_string()),
        ]);
        let marker = vec![Marker {
            at: (q0s[0], q0s[1]),
            label: " ex. 1".into(),
            filled: true,
        }];
        let hm = crate::plot::HeatMap {
            title: format!("{}: time to |e| < 1e-3", m.label()),
            x_label: "theta1(0) (rad)".into(),
            y_label: "theta2(0) (rad)".into(),
            value_label: "time (s)".into(),
            xs: grid.clone(),
            ys: grid.clone(),
            values: times,
            log_color: false,
            missing: "singular on the way, or not converged in 60 s".into(),
            markers: marker.clone(),
            size: (460, 380),
        };
        time_maps.push(hm.render(
            &format!("convergence-time-{k}"),
            &format!("{}: convergence time by initial configuration.", m.label()),
        )?);
        let cm = CategoryMap {
            title: format!("{}: final branch", m.label()),
            x_label: "theta1(0) (rad)".into(),
            y_label: "theta2(0) (rad)".into(),
            xs: grid.clone(),
            ys: grid.clone(),
            cells: branch,
            categories: branches.clone(),
            markers: marker,
            size: (380, 380),
        };
        branch_maps.push(cm.render(
            &format!("final-branch-{k}"),
            &format!(
                "{}: which inverse-kinematics solution the run ends in.",
                m.label()
            ),
        )?);
    }
    s.table(summary);
    s.plot_grid(time_maps);
    s.plot_grid(branch_maps);
    Ok(())
}
