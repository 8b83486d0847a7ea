//! Section 6: inverse dynamics (computed torque) on the two-link arm in a
//! vertical plane — tracking with exact estimates (the error follows
//! `e'' + k2 e' + k1 e = 0` exactly) and with a 20 % mass error, and a gain
//! sweep of the tracking error.

use brunovsky_control::Sinusoid;
use brunovsky_control::{ComputedTorque, error_dynamics, mass_error, simulate_computed_torque};
use brunovsky_ode::DormandPrince45;
use brunovsky_plants::TwoLinkArm;
use nalgebra::{Vector2, Vector4};

use crate::plot::{HeatMap, LinePlot, Marker, Style};
use crate::{BoxError, Cell, Math, Options, Section, SectionSpec, Table};

/// The section's place in the report.
pub const SPEC: SectionSpec = SectionSpec {
    id: "inverse-dynamics",
    title: "Inverse dynamics: computed torque, exact and mismatched",
    build,
};

fn reference() -> Result<Sinusoid<2>, BoxError> {
    Ok(Sinusoid::new(
        Vector2::new(0.0, 0.8),
        Vector2::new(0.6, 0.4),
        Vector2::new(1.0, 1.5),
        Vector2::new(0.0, 0.0),
    )?)
}

fn build(opts: &Options, s: &mut Section) -> Result<(), BoxError> {
    s.prose(
        "The slides' robot `M(theta) theta'' + C(theta', theta) + D theta' + P(theta) = tau` with estimates \
         `M^, C^, D^, P^` and the law below. With exact estimates `theta'' = v` and the error `e = theta_d - \
         theta` obeys `e'' + k2 e' + k1 e = 0` on each joint. The arm: l1 = l2 = 1 m, uniform rods of 1 kg, \
         joint friction 0.1 N m s/rad, in a vertical plane (g = 9.81 m/s^2).",
    );
    s.formula(
        Math::eq(
            Math::ident("tau"),
            Math::raw(
                "<mrow><mover><mi>M</mi><mo>^</mo></mover><mi>v</mi><mo>+</mo><mover><mi>C</mi><mo>^</mo></mover><mo>+</mo><mover><mi>D</mi><mo>^</mo></mover><mover><mi>θ</mi><mo>˙</mo></mover><mo>+</mo><mover><mi>P</mi><mo>^</mo></mover></mrow>",
                "\\hat M(\\theta) v + \\hat C(\\dot\\theta, \\theta) + \\hat D \\dot\\theta + \\hat P(\\theta)",
                "tau = M^(theta) v + C^(theta', theta) + D^ theta' + P^(theta)",
            ),
        )
        .formula(),
    );
    s.formula(
        Math::eq(
            Math::ident("v"),
            Math::raw(
                "<mrow><msub><mover><mi>θ</mi><mo>¨</mo></mover><mi>d</mi></msub><mo>+</mo><msub><mi>k</mi><mn>2</mn></msub><mo>(</mo><msub><mover><mi>θ</mi><mo>˙</mo></mover><mi>d</mi></msub><mo>&#x2212;</mo><mover><mi>θ</mi><mo>˙</mo></mover><mo>)</mo><mo>+</mo><msub><mi>k</mi><mn>1</mn></msub><mo>(</mo><msub><mi>θ</mi><mi>d</mi></msub><mo>&#x2212;</mo><mi>θ</mi><mo>)</mo></mrow>",
                "\\ddot\\theta_d + k_2 (\\dot\\theta_d - \\dot\\theta) + k_1 (\\theta_d - \\theta)",
                "v = theta_d'' + k2 (theta_d' - theta') + k1 (theta_d - theta)",
            ),
        )
        .formula(),
    );
    let plant = TwoLinkArm::default();
    let (k1, k2) = (25.0, 10.0);
    let r = reference()?;
    let x0 = Vector4::new(0.3, 0.4, 0.0, 0.0);
    s.prose(&format!(
        "Reference theta_d(t) = (0.6 sin t, 0.8 + 0.4 sin 1.5t) rad from theta(0) = ({}, {}) rad at rest; gains k1 = \
         {k1} 1/s^2, k2 = {k2} 1/s (a double pole at -5). Mismatch: both links' masses and inertias estimated 20 % \
         high (and, for comparison, 20 % low).",
        x0[0], x0[1]
    ));
    let n = if opts.quick { 201 } else { 1001 };
    let t_end = 10.0;
    let times: Vec<f64> = (0..n).map(|i| t_end * i as f64 / (n - 1) as f64).collect();
    let tight = DormandPrince45::new(1e-10, 1e-12);
    let cases = [
        ("exact estimates", 0.0),
        ("masses +20 %", 0.2),
        ("masses -20 %", -0.2),
    ];
    let mut runs = Vec::new();
    for (name, rel) in cases {
        let model = TwoLinkArm::new(mass_error(plant.params(), rel)?)?;
        let ctrl = ComputedTorque::new(model, k1, k2, r)?;
        runs.push((
            name,
            simulate_computed_torque(&tight, &plant, &ctrl, &x0, &times)?,
        ));
    }
    // Exact estimates: the error against the closed form of e'' + k2 e' + k1 e = 0.
    let exact = &runs[0].1;
    let e0 = exact.e[0];
    let ed0 = exact.edot[0];
    let dev = exact
        .t
        .iter()
        .zip(&exact.e)
        .map(|(t, e)| {
            (0..2)
                .map(|j| (e[j] - error_dynamics(k1, k2, e0[j], ed0[j], *t).0).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    let mut t = Table::new(
        "tracking",
        "Tracking over 10 s (errors |e| = |theta_d - theta|, Euclidean over the joints)",
        &[
            "estimates",
            "max |e| (rad)",
            "RMS |e| after 3 s (rad)",
            "max |e| after 3 s (rad)",
            "peak |tau| (N m)",
        ],
    );
    for (name, run) in &runs {
        let (rms, max_after) = run.error_stats_after(3.0);
        t.row(vec![
            Cell::text(*name),
            Cell::num(run.max_error(), 4),
            Cell::sci(rms, 3),
            Cell::sci(max_after, 3),
            Cell::num(run.peak_torque(), 3),
        ]);
    }
    s.table(t);
    s.prose(&format!(
        "With exact estimates the simulated error agrees with the closed-form solution of e'' + k2 e' + k1 e = 0 \
         to {dev:.1e} rad over the run; with a mass error the error no longer vanishes but stays bounded, driven by \
         the residual -M^-1((M^ - M) v + ...)."
    ));
    let mut ep = LinePlot::new(
        "Tracking error of joint 2",
        "t (s)",
        "e2 = theta_d2 - theta2 (rad)",
    )
    .size(720, 340);
    let mut ep1 = LinePlot::new(
        "Tracking error of joint 1",
        "t (s)",
        "e1 = theta_d1 - theta1 (rad)",
    )
    .size(720, 340);
    for (k, (name, run)) in runs.iter().enumerate() {
        ep1 = ep1.add_colored(
            name,
            run.t.iter().zip(&run.e).map(|(t, e)| (*t, e[0])).collect(),
            Style::Line,
            k,
        );
        ep = ep.add_colored(
            name,
            run.t.iter().zip(&run.e).map(|(t, e)| (*t, e[1])).collect(),
            Style::Line,
            k,
        );
    }
    let closed: Vec<(f64, f64)> = exact
        .t
        .iter()
        .map(|&t| (t, error_dynamics(k1, k2, e0[1], ed0[1], t).0))
        .collect();
    ep = ep.add_colored("closed form (exact estimates)", closed, Style::Reference, 0);
    let tp = LinePlot::new("Torques (exact estimates and +20 %)", "t (s)", "tau (N m)")
        .add_colored(
            "tau1, exact",
            runs[0]
                .1
                .t
                .iter()
                .zip(&runs[0].1.tau)
                .map(|(t, u)| (*t, u[0]))
                .collect(),
            Style::Line,
            0,
        )
        .add_colored(
            "tau2, exact",
            runs[0]
                .1
                .t
                .iter()
                .zip(&runs[0].1.tau)
                .map(|(t, u)| (*t, u[1]))
                .collect(),
            Style::Line,
            2,
        )
        .add_colored(
            "tau1, +20 %",
            runs[1]
                .1
                .t
                .iter()
                .zip(&runs[1].1.tau)
                .map(|(t, u)| (*t, u[0]))
                .collect(),
            Style::Thin,
            1,
        )
        .add_colored(
            "tau2, +20 %",
            runs[1]
                .1
                .t
                .iter()
                .zip(&runs[1].1.tau)
                .map(|(t, u)| (*t, u[1]))
                .collect(),
            Style::Thin,
            3,
        )
        .size(720, 340);
    s.plot(ep1.render("error-joint1", "Joint 1 error for the three estimates.")?);
    s.plot(ep.render(
        "error-joint2",
        "Joint 2 error; the wide line is the closed form of the exact case.",
    )?);
    s.plot(tp.render("torques", "Joint torques.")?);

    // Gain sweep with the +20 % model.
    s.heading("Gain sweep of the tracking error (masses +20 %)");
    let (nw, nz) = if opts.quick { (6, 5) } else { (20, 16) };
    let omegas: Vec<f64> = (0..nw).map(|i| 1.0 + 11.0 * i as f64 / (nw - 1) as f64).collect();
    let zetas: Vec<f64> = (0..nz).map(|j| 0.3 + 1.7 * j as f64 / (nz - 1) as f64).collect();
    s.prose(&format!(
        "k1 = omega^2, k2 = 2 zeta omega over {nw} x {nz} values of omega in [1, 12] rad/s and zeta in [0.3, 2]; each \
         cell is the RMS tracking error after 3 s of a 10 s run (Dormand–Prince 5(4), rtol 1e-6) with the +20 % \
         model."
    ));
    let model = TwoLinkArm::new(mass_error(plant.params(), 0.2)?)?;
    let loose = DormandPrince45::new(1e-6, 1e-9);
    let coarse: Vec<f64> = (0..=200).map(|i| t_end * i as f64 / 200.0).collect();
    let mut vals = vec![vec![f64::NAN; nw]; nz];
    for (j, &z) in zetas.iter().enumerate() {
        for (i, &w) in omegas.iter().enumerate() {
            let ctrl = ComputedTorque::new(model.clone(), w * w, 2.0 * z * w, r)?;
            if let Ok(run) = simulate_computed_torque(&loose, &plant, &ctrl, &x0, &coarse) {
                vals[j][i] = run.error_stats_after(3.0).0;
            }
        }
    }
    // How the error scales with the stiffness: the log-log slope over omega >= 3 at the zeta nearest 1.
    let jz = (0..nz)
        .min_by(|&a, &b| (zetas[a] - 1.0).abs().total_cmp(&(zetas[b] - 1.0).abs()))
        .unwrap_or(0);
    let pts: Vec<(f64, f64)> = omegas
        .iter()
        .zip(&vals[jz])
        .filter(|(w, e)| **w >= 3.0 && e.is_finite() && **e > 0.0)
        .map(|(w, e)| (w.ln(), e.ln()))
        .collect();
    if pts.len() >= 2 {
        let m = pts.len() as f64;
        let (sx, sy) = pts.iter().fold((0.0, 0.0), |(a, b), p| (a + p.0, b + p.1));
        let (mx, my) = (sx / m, sy / m);
        let slope = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>()
            / pts.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>();
        s.prose(&format!(
            "At zeta = {:.2}, the RMS error falls with the stiffness as omega^{slope:.2} (least-squares slope of \
             ln error against ln omega over omega >= 3 rad/s).",
            zetas[jz]
        ));
    }
    let hm = HeatMap {
        title: "RMS tracking error after 3 s, masses +20 %".into(),
        x_label: "omega (rad/s), k1 = omega^2".into(),
        y_label: "zeta, k2 = 2 zeta omega".into(),
        value_label: "RMS |e| (rad)".into(),
        xs: omegas,
        ys: zetas,
        values: vals,
        log_color: true,
        missing: "the integration failed".into(),
        markers: vec![Marker {
            at: (5.0, 1.0),
            label: " k1 = 25, k2 = 10".into(),
            filled: false,
        }],
        size: (760, 440),
    };
    s.plot(hm.render(
        "gain-sweep",
        "Tracking error over the gains (colour: log10 of the RMS error).",
    )?);
    Ok(())
}
