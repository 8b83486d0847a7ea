//! Section 1: the flexible-joint arm of the homework — the whole
//! feedback-linearization derivation (brackets, `M` and `det M`,
//! involutivity over the state space, the output `lambda = x2`, relative
//! degree, `T`, `alpha`, `beta`, `T^-1`, the Brunovsky form, the meaning and
//! units of `z`), the homework's printed results checked claim by claim, the
//! closed loop from `x0 = (pi/6, pi/3, 1, 2)` simulated in `x` and in `z`,
//! and a pole sweep.

use std::f64::consts::PI;
use std::path::Path;

use brunovsky_control::{
    ClaimParams, ClaimValue, ClaimsFile, ControlError, Derived, FeedbackLinearizingController,
    LinearizedLoop, Shard, chain_gains_real, check_claims, par_sweep,
};
use brunovsky_lie::{
    CompiledTuple, ControlAffine, Derivation, FeedbackLinearization, Region, lie_derivative,
};
use brunovsky_ode::{DormandPrince45, Integrator};
use brunovsky_plants::FlexibleJoint;
use brunovsky_sym::Expr;
use nalgebra::Vector4;

use super::common::{check_formula, column, ex, matrix, series};
use crate::plot::{HeatMap, LinePlot, Marker, Style};
use crate::{BoxError, Cell, Math, Options, Section, SectionSpec, Status, Table};

/// The section's place in the report.
pub const SPEC: SectionSpec = SectionSpec {
    id: "flexible-joint",
    title: "Flexible-joint arm: feedback linearization",
    build,
};

/// The homework's claims file, relative to the workspace root.
pub const CLAIMS: &str = "systems/claims/homework_flexible_joint.toml";

/// The homework's initial state `x0 = (pi/6, pi/3, 1, 2)`.
pub fn x0() -> Vector4<f64> {
    Vector4::new(PI / 6.0, PI / 3.0, 1.0, 2.0)
}

/// The homework's poles.
pub const POLES: [f64; 4] = [-1.0, -2.0, -3.0, -4.0];

fn build(opts: &Options, s: &mut Section) -> Result<(), BoxError> {
    let sym = FlexibleJoint::symbolic().control_affine()?;
    let h = Expr::sym("x2");
    derivation(opts, s, &sym, &h)?;
    claims(opts, s)?;
    let num = FlexibleJoint::default();
    let sys = num.control_affine();
    let lin = FeedbackLinearization::new(&sys, &h)?;
    let ct = lin.compile()?;
    closed_loop(opts, s, &num, &ct)?;
    sweep(opts, s, &sys, &lin)?;
    Ok(())
}

/// `ad_f^k g` as a formula.
fn ad_f(k: usize) -> Math {
    Math::seq(&[
        Math::subsup(
            Math::raw("<mi>ad</mi>", "\\mathrm{ad}", "ad"),
            Math::ident("f"),
            Math::num(&k.to_string()),
        ),
        Math::ident("g"),
    ])
}

fn region(opts: &Options) -> Result<Region, BoxError> {
    let r = Region::new(vec![
        (0.0, 2.0 * PI),
        (0.0, 2.0 * PI),
        (-10.0, 10.0),
        (-10.0, 10.0),
    ])?;
    Ok(if opts.quick {
        r.with_grid(3).with_random(16, 7)
    } else {
        r.with_grid(5).with_random(64, 7)
    })
}

fn derivation(opts: &Options, s: &mut Section, sys: &ControlAffine, h: &Expr) -> Result<(), BoxError> {
    s.prose(
        "The homework's single-link arm with a flexible joint: `J1 q1'' + F1 q1' + K/N (q2 - q1/N) = tau`, \
         `J2 q2'' + F2 q2' + K (q2 - q1/N) = -m g d cos q2`, with state `x = (q1, q2, q1', q2')` and input \
         `u = tau`. Everything below is derived symbolically, with the parameters as symbols, by brunovsky-lie \
         (brackets `[f, g] = (dg/dx) f - (df/dx) g`).",
    );
    s.formula(
        Math::eq(Math::ident("f"), column(sys.f()))
            .formula()
            .labeled("drift"),
    );
    s.formula(
        Math::eq(Math::ident("g"), column(&sys.g()[0]))
            .formula()
            .labeled("input field"),
    );
    let region = region(opts)?;
    let d = Derivation::run(sys, Some(h), &region)?;
    s.heading("Brackets and the controllability matrix");
    for (k, a) in d.ad.iter().enumerate().skip(1) {
        s.formula(Math::eq(ad_f(k), column(a)).formula());
    }
    let c = &d.linearizability.controllability;
    s.formula(
        Math::eq(Math::ident("M"), matrix(&c.matrix))
            .formula()
            .labeled("[g, ad_f g, ad_f^2 g, ad_f^3 g]"),
    );
    if let Some(det) = &c.det {
        s.formula(Math::eq(Math::words("det M"), ex(det)).formula());
    }
    s.prose(&format!(
        "rank M = 4 generically: {} (decided {}); det M {} on the states, so M has full rank on the whole state \
         space. On the sample of [0, 2 pi]^2 x [-10, 10]^2 ({} points) the numeric rank drops at {} points.",
        c.full_rank,
        c.method,
        if c.det_depends_on_states { "depends" } else { "does not depend" },
        c.region.points,
        c.region.deficient_count
    ));
    let inv = &d.linearizability.involutivity;
    s.heading("Involutivity of span{g, ad_f g, ad_f^2 g}");
    let mut bt = Table::new(
        "brackets",
        "Brackets of the distribution's generators",
        &["bracket", "value", "in the span"],
    );
    let names = ["g", "ad_f g", "ad_f^2 g"];
    for b in &inv.brackets {
        let in_span = match &b.in_span {
            Some(z) => format!("{} ({})", if z.zero { "yes" } else { "no" }, z.method),
            None => "decided on the sample".into(),
        };
        bt.row(vec![
            Cell::text(format!(
                "[{}, {}]",
                names.get(b.i).unwrap_or(&"?"),
                names.get(b.j).unwrap_or(&"?")
            )),
            Cell::code(format!(
                "({})",
                b.field.iter().map(|e| e.to_text()).collect::<Vec<_>>().join(", ")
            )),
            Cell::text(in_span),
        ]);
    }
    s.table(bt);
    s.prose(&format!(
        "Involutive: {} (decided {}); failing sampled points: {}; points where the distribution is singular: {}. \
         Verdict over the region: {:?}.",
        inv.involutive, inv.method, inv.failing_count, inv.singular_count, d.linearizability.verdict
    ));
    for r in &d.linearizability.reasons {
        s.prose(r);
    }
    s.heading("The linearizing output and the relative degree");
    if let Some(oc) = &d.output_check {
        let vals: Vec<String> = oc
            .values
            .iter()
            .enumerate()
            .map(|(k, z)| format!("L_(ad_f^{k} g) x2 = {}", z.expr))
            .collect();
        s.prose(&format!(
            "lambda = x2 satisfies the PDEs of the theorem: {} — it {} a linearizing output ({}).",
            vals.join("; "),
            if oc.works { "is" } else { "is not" },
            oc.method
        ));
    }
    let found: Vec<String> = d.search.found.iter().map(|c| c.lambda.to_text()).collect();
    s.prose(&format!(
        "Searching the states and their {{-1, 0, 1}} combinations ({} candidates) finds these linearizing \
         outputs: {}.",
        d.search.tried,
        found.join(", ")
    ));
    if let Some(rd) = &d.relative_degree {
        let mut rt = Table::new(
            "relative-degree",
            "y = x2: the Lie derivatives that decide the relative degree",
            &["k", "L_f^k h", "L_g L_f^k h", "zero?"],
        );
        for (k, lg) in rd.lg_lf.iter().enumerate() {
            rt.row(vec![
                Cell::text(k.to_string()),
                Cell::code(rd.lf[k].to_text()),
                Cell::code(lg.expr.to_text()),
                Cell::text(format!("{} ({})", if lg.zero { "yes" } else { "no" }, lg.method)),
            ]);
        }
        s.table(rt);
        s.prose(&format!(
            "Relative degree r = {} = n (decided {}); the leading coefficient {} on the states, and is undefined \
             at {} of {} sampled points.",
            rd.r,
            rd.method,
            if rd.leading_depends_on_states { "depends" } else { "does not depend" },
            rd.undefined_count,
            rd.points
        ));
    }
    let t = d
        .tuple
        .as_ref()
        .ok_or("the flexible joint has no feedback-linearizing tuple for y = x2")?;
    s.heading("The tuple (T, alpha, beta), the inverse and the Brunovsky form");
    s.formula(
        Math::eq(
            Math::seq(&[
                Math::ident("z"),
                Math::op("="),
                Math::ident("T"),
                Math::op("("),
                Math::ident("x"),
                Math::op(")"),
            ]),
            column(&t.t),
        )
        .formula(),
    );
    s.formula(Math::eq(Math::ident("alpha"), ex(&t.alpha)).formula());
    s.formula(Math::eq(Math::ident("beta"), ex(&t.beta)).formula());
    match &t.inverse {
        Some(inv) => s.formula(
            Math::eq(
                Math::seq(&[Math::ident("x"), Math::op("="), Math::words("T⁻¹(z)")]),
                column(&inv.x),
            )
            .formula(),
        ),
        None => s.note("No closed-form inverse was found; T^-1 is computed by Newton's method."),
    };
    let ac: Vec<Vec<Math>> = (0..4)
        .map(|i| (0..4).map(|j| Math::num(&format!("{}", t.a_c[(i, j)]))).collect())
        .collect();
    let bc: Vec<Math> = (0..4).map(|i| Math::num(&format!("{}", t.b_c[i]))).collect();
    s.formula(
        Math::eq(
            Math::dot(Math::ident("z")),
            Math::seq(&[
                Math::matrix(&ac),
                Math::ident("z"),
                Math::op("+"),
                Math::column(&bc),
                Math::ident("v"),
            ]),
        )
        .formula()
        .labeled("Brunovsky form"),
    );
    if let Some(nf) = &d.normal_form {
        s.prose(&format!(
            "Normal form check: (dT/dx)(f + g (alpha + beta v)) - (A_c T + B_c v) vanishes identically: {} ({}).",
            nf.holds, nf.method
        ));
    }
    if let Some(rt) = &d.round_trip {
        s.prose(&format!(
            "Round trip T^-1(T(x)) = x on {} sampled points: {} (closed form: largest relative error {}; Newton: {:.1e}).",
            rt.points,
            rt.holds,
            rt.closed_form_max_error.map_or("n/a".into(), |e| format!("{e:.1e}")),
            rt.newton_max_error
        ));
    }
    // The physical meaning of z, checked: z3 is the link's acceleration f4, z4 its time derivative.
    s.heading("What z means");
    let mut zt = Table::new(
        "z-meaning",
        "The new coordinates z = T(x): meaning and units, each identity checked symbolically",
        &["z", "is", "unit", "identity checked", "holds"],
    );
    let lf_t3 = lie_derivative(&t.t[2], &t.f, &t.states);
    let checks = [
        (
            "z1",
            "the link angle q2",
            "rad",
            "z1 - x2",
            check_formula(&t.t[0], &Expr::sym("x2")),
        ),
        (
            "z2",
            "the link's angular velocity q2'",
            "rad/s",
            "z2 - x4",
            check_formula(&t.t[1], &Expr::sym("x4")),
        ),
        (
            "z3",
            "the link's angular acceleration q2'' (= f4)",
            "rad/s^2",
            "z3 - f4",
            check_formula(&t.t[2], &t.f[3]),
        ),
        (
            "z4",
            "the link's angular jerk q2''' (= L_f z3, u does not enter)",
            "rad/s^3",
            "z4 - L_f z3",
            check_formula(&t.t[3], &lf_t3),
        ),
    ];
    for (z, what, unit, ident, c) in checks {
        zt.row(vec![
            Cell::text(z),
            Cell::text(what),
            Cell::text(unit),
            Cell::code(ident),
            Cell::text(format!("{} ({})", if c.equal { "yes" } else { "no" }, c.method)),
        ]);
    }
    s.table(zt);
    s.prose(
        "So the linearizing coordinates are the link angle and its first three time derivatives: a pole \
         placement on z places the poles of the link's motion, and v = z4' is the link's snap (rad/s^4). The \
         homework's reading of z4 as 'how the acceleration changes along f' is the jerk, in rad/s^3.",
    );
    Ok(())
}

// ---------------------------------------------------------------------------
// The homework's claims.

/// A printed value: a scalar, a vector or a matrix of expression strings.
/// The system file the claims are checked against (as `brunovsky check` does).
pub const SYSTEM: &str = "systems/flexible_joint.toml";

/// The key claims, used when the claims file is absent: eq. 4 (M), 24 (beta), 26 (T).
const BUILTIN_CLAIMS: &str = r#"
[rename]
x1 = "q1"
x2 = "q2"
x3 = "w1"
x4 = "w2"
G = "g"

[[claim]]
what = "M"
equation = "4"
value = [
  ["0", "-1/J1", "-F1/J1^2", "-F1^2/J1^3 - K/(J1^2*N^2)"],
  ["0", "0", "0", "-K/(J1*J2*N)"],
  ["1/J1", "F1/J1^2", "F1^2/J1^3 + K/(J1^2*N^2)", "F1^3/J1^4 + 2*F1*K/(J1^3*N^2)"],
  ["0", "0", "K/(J1*J2*N)", "K*(F1*J2 + F2*J1)/(J1^2*J2^2*N)"],
]

[[claim]]
what = "beta"
equation = "24"
value = "J1*J2*N/K"

[[claim]]
what = "T"
equation = "26"
value = [
  "x2",
  "x4 - F2*x4/J2 - g*d*m*cos(x2)/J2 - K*x2/J2 + K*x1/(J2*N)",
  "F2*(-F2*x4/J2 - g*d*m*cos(x2)/J2 - K*x2/J2 + K*x1/(J2*N))",
  "-F2*(-F2*x4/J2 - g*d*m*cos(x2)/J2 - K*x2/J2 + K*x1/(J2*N))/J2 + (g*d*m*sin(x2)/J2 - K/J2)*x4 + K*x3/(J2*N)",
]
"#;

/// A printed value as the table shows it.
fn printed_text(v: &ClaimValue) -> String {
    match v {
        ClaimValue::Int(i) => i.to_string(),
        ClaimValue::Float(f) => f.to_string(),
        ClaimValue::Scalar(s) => s.split_whitespace().collect::<Vec<_>>().join(" "),
        ClaimValue::Vector(v) => format!("({})", v.join(", ")),
        ClaimValue::Matrix(m) => format!(
            "[{}]",
            m.iter().map(|r| r.join(", ")).collect::<Vec<_>>().join("; ")
        ),
    }
}

/// A derived value as the table shows it.
fn derived_text(d: &Derived) -> String {
    let row = |v: &[Expr]| v.iter().map(Expr::to_text).collect::<Vec<_>>().join(", ");
    match d {
        Derived::Scalar(e) => e.to_text(),
        Derived::Vector(v) => format!("({})", row(v)),
        Derived::Matrix(m) => format!("[{}]", m.iter().map(|r| row(r)).collect::<Vec<_>>().join("; ")),
    }
}

/// The homework's claims, read and checked by `brunovsky_control::check_claims`
/// against the system file [`SYSTEM`], exactly as `brunovsky check` does.
fn claims(opts: &Options, s: &mut Section) -> Result<(), BoxError> {
    s.heading("The homework's printed results, claim by claim");
    let path = opts.workspace_root.join(CLAIMS);
    let (file, source) = match std::fs::read_to_string(&path) {
        Ok(text) => (
            ClaimsFile::parse(&text, CLAIMS)?,
            format!("the transcription `{CLAIMS}`"),
        ),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            s.note(&format!(
                "`{CLAIMS}` is absent: only the key claims (eq. 4, 24, 26) are checked."
            ));
            (
                ClaimsFile::parse(BUILTIN_CLAIMS, "the key claims")?,
                "the key claims".to_string(),
            )
        }
        Err(e) => return Err(format!("reading {}: {e}", Path::new(&path).display()).into()),
    };
    let sys = brunovsky_plants::load_system(opts.workspace_root.join(SYSTEM))?;
    // the region of `brunovsky check`: the default box -2..2 with 32 seeded samples
    let region = Region::new(vec![(-2.0, 2.0); sys.n()])?.with_random(32, 1);
    let (results, _) = check_claims(&sys, &file, ClaimParams::Symbolic, &region)?;
    s.prose(&format!(
        "Each printed formula of the homework (from {source}) is parsed, its symbols renamed to those of \
         `{SYSTEM}` (the homework's x1..x4 are q1, q2, w1, w2; its G is g), and compared with ours, as \
         `brunovsky check {SYSTEM} {CLAIMS}` does: the difference `printed - ours` is simplified and tested \
         for zero (exactly where the expression engine can decide, otherwise at seeded random points; the \
         method is named). A claim is reproduced only when every entry agrees; otherwise the table shows our \
         value and the non-zero differences."
    ));
    let mut table = Table::published(
        "homework-claims",
        "The homework's results (Problem 1) against the derivation",
    );
    let (mut n_ok, mut n_bad) = (0, 0);
    let mut skipped: Vec<String> = Vec::new();
    for (entry, r) in file.claims().iter().zip(&results) {
        let (Ok(c), None) = (&entry.claim, &r.error) else {
            skipped.push(r.error.clone().unwrap_or_else(|| entry.at.clone()));
            continue;
        };
        let label = {
            let mut l = format!("{} (eq. {})", c.what, c.equation.as_deref().unwrap_or_default());
            if let Some(k) = c.k {
                l.push_str(&format!(", k = {k}"));
            }
            if let Some(f) = c.fields.as_ref().filter(|f| !f.is_empty()) {
                l.push_str(&format!(", [{}]", f.join(", ")));
            }
            if let Some(n) = &c.note {
                l.push_str(&format!(" — {n}"));
            }
            l
        };
        let ours_text = r.derived.as_ref().map(derived_text).unwrap_or_default();
        let (diff_text, status) = if r.holds {
            n_ok += 1;
            (format!("0 ({})", r.method), Status::Reproduced)
        } else {
            n_bad += 1;
            let diffs: Vec<String> = r
                .difference
                .iter()
                .map(|(l, d)| format!("{l} {d}").trim().to_string())
                .collect();
            // the differing entries of ours, named as the differences name them
            let differing: Vec<String> = r
                .difference
                .iter()
                .filter_map(|(l, _)| {
                    let e = r.derived_element(l)?.to_text();
                    Some(if l.is_empty() { e } else { format!("{l} = {e}") })
                })
                .collect();
            (
                format!("{} ({})", diffs.join("; "), r.method),
                Status::NotReproduced {
                    ours: if differing.is_empty() {
                        ours_text.clone()
                    } else {
                        differing.join("; ")
                    },
                },
            )
        };
        table.claim(&label, &printed_text(&c.value), &ours_text, &diff_text, status);
    }
    s.prose(&format!(
        "{n_ok} of {} claims reproduced, {n_bad} not reproduced{}.",
        n_ok + n_bad,
        if !skipped.is_empty() {
            format!("; not checked (malformed): {}", skipped.join(", "))
        } else {
            String::new()
        }
    ));
    s.table(table);
    Ok(())
}

// ---------------------------------------------------------------------------
// Closed loop and sweep.

/// Simulates the feedback-linearizing loop `u = alpha(x) + beta(x) k^T T(x)` on the plant,
/// and the linear loop `z' = (A_c + B_c k^T) z` from `T(x0)`, at the times given.
struct Runs {
    t: Vec<f64>,
    x: Vec<Vector4<f64>>,
    u: Vec<f64>,
    z_of_x: Vec<[f64; 4]>,
    z: Vec<[f64; 4]>,
    x_of_z: Vec<[f64; 4]>,
    u_of_z: Vec<f64>,
}

fn control(ct: &CompiledTuple, k: &[f64; 4], x: &[f64]) -> f64 {
    let mut z = [0.0; 4];
    ct.t(x, &mut z);
    let v: f64 = k.iter().zip(&z).map(|(a, b)| a * b).sum();
    ct.control(x, v)
}

fn simulate(
    plant: &FlexibleJoint,
    ct: &CompiledTuple,
    k: &[f64; 4],
    times: &[f64],
    tight: bool,
) -> Result<Runs, BoxError> {
    let integ = if tight {
        DormandPrince45::new(1e-10, 1e-12)
    } else {
        DormandPrince45::new(1e-6, 1e-9)
    };
    let mut fx = |_t: f64, x: &Vector4<f64>| plant.xdot(x, control(ct, k, x.as_slice()));
    let xs = integ.solve_at(&mut fx, times, &x0())?;
    let mut z0 = [0.0; 4];
    ct.t(x0().as_slice(), &mut z0);
    let mut fz = |_t: f64, z: &Vector4<f64>| {
        let v: f64 = k.iter().zip(z.iter()).map(|(a, b)| a * b).sum();
        Vector4::new(z[1], z[2], z[3], v)
    };
    let zs = integ.solve_at(&mut fz, times, &Vector4::from(z0))?;
    let mut runs = Runs {
        t: xs.t.clone(),
        x: xs.y.clone(),
        u: vec![],
        z_of_x: vec![],
        z: vec![],
        x_of_z: vec![],
        u_of_z: vec![],
    };
    for (x, z) in xs.y.iter().zip(&zs.y) {
        runs.u.push(control(ct, k, x.as_slice()));
        let mut tz = [0.0; 4];
        ct.t(x.as_slice(), &mut tz);
        runs.z_of_x.push(tz);
        let zz = [z[0], z[1], z[2], z[3]];
        runs.z.push(zz);
        let mut xz = [0.0; 4];
        if !ct.inverse_closed_form(&zz, &mut xz) {
            xz = ct
                .inverse_newton(&zz, x.as_slice(), &Default::default())?
                .x
                .try_into()
                .map_err(|_| "inverse size")?;
        }
        runs.x_of_z.push(xz);
        let v: f64 = k.iter().zip(&zz).map(|(a, b)| a * b).sum();
        runs.u_of_z.push(ct.control(&xz, v));
    }
    Ok(runs)
}

fn closed_loop(
    opts: &Options,
    s: &mut Section,
    plant: &FlexibleJoint,
    ct: &CompiledTuple,
) -> Result<(), BoxError> {
    s.heading("Closed loop: poles -1, -2, -3, -4 from x0 = (pi/6, pi/3, 1, 2)");
    let kv = chain_gains_real(&POLES)?;
    let k = [kv[0], kv[1], kv[2], kv[3]];
    let p = plant.params();
    s.prose(&format!(
        "Parameters (the homework gives none; brunovsky's defaults): J1 = {}, J2 = {}, F1 = {}, F2 = {}, K = {}, \
         N = {}, m = {}, g = {}, d = {} (SI). Pole placement on the integrator chain, v = k^T z with k = ({}) for \
         the poles (-1, -2, -3, -4). Two simulations, each by Dormand–Prince 5(4) at rtol 1e-10: the plant in x \
         under u = alpha(x) + beta(x) v, and the Brunovsky form in z from z0 = T(x0) (its x = T^-1(z) and u \
         recovered from it).",
        p.j1, p.j2, p.f1, p.f2, p.k, p.n, p.m, p.g, p.d,
        k.iter().map(|v| format!("{v}")).collect::<Vec<_>>().join(", ")
    ));
    let n = if opts.quick { 201 } else { 801 };
    let t_end = 10.0;
    let times: Vec<f64> = (0..n).map(|i| t_end * i as f64 / (n - 1) as f64).collect();
    let r = simulate(plant, ct, &k, &times, true)?;
    let xnames = ["q1 (rad)", "q2 (rad)", "q1' (rad/s)", "q2' (rad/s)"];
    let mut xp = LinePlot::new(
        "State x(t): plant simulation over T^-1 of the z simulation",
        "t (s)",
        "x",
    )
    .size(720, 400);
    for (i, name) in xnames.iter().enumerate() {
        xp = xp
            .add_colored(
                &format!("{name}, from z"),
                series(&r.t, r.x_of_z.iter().map(|x| x[i])),
                Style::Reference,
                i,
            )
            .add_colored(name, series(&r.t, r.x.iter().map(|x| x[i])), Style::Line, i);
    }
    let zunits = ["z1 (rad)", "z2 (rad/s)", "z3 (rad/s^2)", "z4 (rad/s^3)"];
    let mut zp = LinePlot::new(
        "z(t): Brunovsky simulation over T(x(t)) of the plant simulation",
        "t (s)",
        "z",
    )
    .size(720, 400);
    for (i, name) in zunits.iter().enumerate() {
        zp = zp
            .add_colored(
                &format!("{name}, z simulation"),
                series(&r.t, r.z.iter().map(|z| z[i])),
                Style::Reference,
                i,
            )
            .add_colored(
                &format!("{name}, T(x)"),
                series(&r.t, r.z_of_x.iter().map(|z| z[i])),
                Style::Line,
                i,
            );
    }
    let up = LinePlot::new("Torque u(t)", "t (s)", "u = tau (N m)")
        .add_colored(
            "u from z simulation",
            series(&r.t, r.u_of_z.iter().copied()),
            Style::Reference,
            1,
        )
        .add_colored(
            "u = alpha + beta k^T T(x)",
            series(&r.t, r.u.iter().copied()),
            Style::Line,
            1,
        )
        .size(720, 320);
    let err: Vec<(f64, f64)> =
        r.t.iter()
            .zip(r.z_of_x.iter().zip(&r.z))
            .map(|(t, (a, b))| {
                (
                    *t,
                    a.iter()
                        .zip(b)
                        .map(|(a, b)| (a - b).abs())
                        .fold(0.0, f64::max)
                        .max(1e-17)
                        .log10(),
                )
            })
            .collect();
    let max_err = r
        .z_of_x
        .iter()
        .zip(&r.z)
        .map(|(a, b)| a.iter().zip(b).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max);
    let ep = LinePlot::new(
        "The two simulations agree: |T(x(t)) - z(t)|",
        "t (s)",
        "log10 max_i |T_i(x) - z_i|",
    )
    .add_colored("log10 |T(x) - z|_inf", err, Style::Line, 6)
    .size(720, 300);
    s.plot(xp.render("x", "x(t) of the plant under the linearizing loop (thin) over T^-1(z(t)) of the linear simulation (wide).")?);
    s.plot(zp.render(
        "z",
        "z(t) of the linear simulation (wide) over T(x(t)) of the plant simulation (thin).",
    )?);
    s.plot(up.render("u", "The torque from both simulations.")?);
    s.plot(ep.render(
        "t-of-x-minus-z",
        &format!("Largest difference over [0, {t_end}] s: {max_err:.2e}."),
    )?);
    let peak_u = r.u.iter().fold(0.0f64, |a, u| a.max(u.abs()));
    let mut st = Table::new(
        "closed-loop-summary",
        "Closed loop from x0 = (pi/6, pi/3, 1, 2)",
        &["quantity", "value"],
    );
    let fmt4 = |v: &[f64; 4], d: usize| {
        format!(
            "({})",
            v.iter()
                .map(|x| format!("{x:.d$}"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    st.row(vec![Cell::text("k = (k1, k2, k3, k4)"), Cell::code(fmt4(&k, 0))]);
    st.row(vec![Cell::text("z0 = T(x0)"), Cell::code(fmt4(&r.z[0], 6))]);
    st.row(vec![Cell::text("u(0) (N m)"), Cell::num(r.u[0], 4)]);
    st.row(vec![Cell::text("peak |u| (N m)"), Cell::num(peak_u, 4)]);
    st.row(vec![
        Cell::text("2 % settling time of q2 (s)"),
        settling(&r.t, &r.x.iter().map(|x| x[1]).collect::<Vec<_>>())
            .map_or(Cell::text("not settled"), |t| Cell::num(t, 3)),
    ]);
    st.row(vec![Cell::text("max |T(x) - z|"), Cell::sci(max_err, 2)]);
    let xl = r.x.last().ok_or("empty closed-loop run")?;
    st.row(vec![
        Cell::text(format!("x({t_end} s)")),
        Cell::code(format!(
            "({:.4}, {:.4}, {:.4}, {:.4})",
            xl[0], xl[1], xl[2], xl[3]
        )),
    ]);
    let xe = (p.n * p.m * p.g * p.d) / p.k;
    st.row(vec![
        Cell::text("x = T^-1(0) = (N m g d / K, 0, 0, 0)"),
        Cell::code(format!("({xe:.4}, 0, 0, 0)")),
    ]);
    s.table(st);
    s.prose(
        "The state does not go to zero: z = 0 is the link at q2 = 0 at rest with the spring wound against \
         gravity, x = T^-1(0) = (N m g d / K, 0, 0, 0).",
    );
    Ok(())
}

/// The last time `|y|` is above 2 % of `|y(0)|` (None when still above at the end).
/// The 2 % settling time of `y`: the first time after which `|y| <= 0.02 |y(0)|`
/// ([`brunovsky_control::settling_time`]; `None` if it never settles).
fn settling(t: &[f64], y: &[f64]) -> Option<f64> {
    let band = 0.02 * y.first()?.abs();
    let size: Vec<f64> = y.iter().map(|v| v.abs()).collect();
    // a signal that starts inside the band (y(0) = 0) has no 2 % settling time
    if size.iter().all(|v| *v <= band) {
        return None;
    }
    brunovsky_control::settling_time(t, &size, band)
}

fn sweep(
    opts: &Options,
    s: &mut Section,
    sys: &ControlAffine,
    lin: &FeedbackLinearization,
) -> Result<(), BoxError> {
    s.heading("Pole sweep: settling time and peak torque");
    let (ns, nd) = if opts.quick { (6, 5) } else { (20, 16) };
    let scales: Vec<f64> = (0..ns).map(|i| 0.4 + 2.1 * i as f64 / (ns - 1) as f64).collect();
    let spreads: Vec<f64> = (0..nd).map(|j| 0.0 + 2.0 * j as f64 / (nd - 1) as f64).collect();
    s.prose(&format!(
        "Poles -s (1, 1 + d, 1 + 2d, 1 + 3d): s scales the speed, d spreads the poles (d = 1, s = 1 are the \
         homework's -1, -2, -3, -4). For each of the {} x {} placements, the loop runs 15 s from x0 \
         (Dormand–Prince 5(4), rtol 1e-6); the settling time is the last time |q2| leaves 2 % of |q2(0)|, the \
         peak torque the largest |u| at the 0.01 s output grid.",
        ns, nd
    ));
    let n = 1501;
    let times: Vec<f64> = (0..n).map(|i| 15.0 * i as f64 / (n - 1) as f64).collect();
    // the placements row by row (spread d outer, scale s inner), as the heat maps index them
    let grid: Vec<(f64, f64)> = spreads
        .iter()
        .flat_map(|&d| scales.iter().map(move |&sc| (d, sc)))
        .collect();
    let runs = par_sweep(&grid, Shard::ALL, None, |_, &(d, sc)| {
        sweep_run(
            sys,
            lin,
            &[-sc, -sc * (1.0 + d), -sc * (1.0 + 2.0 * d), -sc * (1.0 + 3.0 * d)],
            &times,
        )
    });
    let mut settle = vec![vec![f64::NAN; ns]; nd];
    let mut peak = vec![vec![f64::NAN; ns]; nd];
    for (idx, run) in runs {
        // A failed integration leaves the cell grey (NaN), as the caption says.
        if let Some((st, pk)) = run? {
            settle[idx / ns][idx % ns] = st;
            peak[idx / ns][idx % ns] = pk;
        }
    }
    let marker = vec![Marker {
        at: (1.0, 1.0),
        label: " -1,-2,-3,-4".into(),
        filled: false,
    }];
    let h1 = HeatMap {
        title: "2 % settling time of q2".into(),
        x_label: "pole scale s".into(),
        y_label: "pole spread d".into(),
        value_label: "settling time (s)".into(),
        xs: scales.clone(),
        ys: spreads.clone(),
        values: settle.clone(),
        log_color: false,
        missing: "not settled within 15 s, or the integration failed".into(),
        markers: marker.clone(),
        size: (760, 440),
    };
    let h2 = HeatMap {
        title: "Peak torque |u|".into(),
        x_label: "pole scale s".into(),
        y_label: "pole spread d".into(),
        value_label: "peak |u| (N m)".into(),
        xs: scales,
        ys: spreads,
        values: peak,
        log_color: true,
        missing: "the integration failed".into(),
        markers: marker,
        size: (760, 440),
    };
    s.plot(h1.render(
        "sweep-settling",
        "Settling time over the pole placement (circle: the homework's poles).",
    )?);
    s.plot(h2.render("sweep-peak-torque", "Peak torque over the pole placement, colour on a log scale: faster poles settle sooner and cost torque.")?);
    Ok(())
}

/// One placement of the pole sweep, as `brunovsky sweep poles` runs it: the
/// [`FeedbackLinearizingController`] with the chain gains for `poles`, its fused closed loop
/// [`LinearizedLoop`] (`x' = f(x) + g(x) u(x)` as one compiled program) integrated from x0 at
/// `times` by Dormand–Prince 5(4) (rtol 1e-6, atol 1e-9). Returns the 2 % settling time of q2
/// (NaN when it does not settle) and the peak `|u|` at `times`, or `None` when the integration
/// failed.
///
/// # Errors
/// Pole-placement and compilation errors (the same for every placement, so the section fails).
fn sweep_run(
    sys: &ControlAffine,
    lin: &FeedbackLinearization,
    poles: &[f64; 4],
    times: &[f64],
) -> Result<Option<(f64, f64)>, ControlError> {
    let k = chain_gains_real(poles)?;
    let ctrl = FeedbackLinearizingController::<4>::new(lin, Vector4::from_column_slice(k.as_slice()))?;
    let mut lp = LinearizedLoop::new(sys, &ctrl, None)?;
    let integ = DormandPrince45::new(1e-6, 1e-9);
    let Ok(sol) = integ.solve_at(&mut lp, times, &x0()) else {
        return Ok(None);
    };
    let q2: Vec<f64> = sol.y.iter().map(|x| x[1]).collect();
    let settle = settling(&sol.t, &q2).unwrap_or(f64::NAN);
    let peak = sol
        .t
        .iter()
        .zip(&sol.y)
        .fold(0.0, |m: f64, (t, x)| m.max(lp.control(*t, x).abs()));
    Ok(Some((settle, peak)))
}
