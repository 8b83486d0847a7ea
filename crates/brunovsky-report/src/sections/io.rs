//! Section 4: input-output linearization (the slides' `y' = L_f h + L_g h u`,
//! `u = a(x) + b(x) v`, `v = y_d - y`), on the pendulum with a pivot torque and
//! the output `y = x1 + x2` (relative degree 1 < n = 2), with its zero dynamics.

use brunovsky_control::ConstantOutput;
use brunovsky_control::{IoLinearizingController, simulate_io};
use brunovsky_lie::lie_derivative;
use brunovsky_ode::DormandPrince45;
use brunovsky_plants::Pendulum;
use brunovsky_sym::Expr;
use nalgebra::Vector2;

use super::common::{column, ex};
use crate::plot::{LinePlot, Style};
use crate::{BoxError, Cell, Math, Options, Section, SectionSpec, Table};

/// The section's place in the report.
pub const SPEC: SectionSpec = SectionSpec {
    id: "io-linearization",
    title: "Input-output linearization",
    build,
};

fn build(opts: &Options, s: &mut Section) -> Result<(), BoxError> {
    s.prose(
        "The slides: for `x' = f(x) + g(x) u`, `y = h(x)`, the output obeys `y' = L_f h(x) + L_g h(x) u`; with \
         `u = a(x) + b(x) v`, `b = 1 / L_g h`, `a = -L_f h / L_g h` it becomes `y' = v`, and `v = y_d - y` \
         makes `y -> y_d` as `e^(-t)`. An example with `L_g h != 0` everywhere: the pendulum with a pivot torque \
         (`x2' = -(g/l) sin x1 - (b/m) x2 + u/(m l^2)`) and the output `y = x1 + x2`.",
    );
    let sym = Pendulum::symbolic().control_affine()?;
    let h = Expr::sym("x1") + Expr::sym("x2");
    let lfh = lie_derivative(&h, sym.f(), sym.states()).simplify();
    let lgh = lie_derivative(&h, &sym.g()[0], sym.states()).simplify();
    s.formula(Math::eq(Math::ident("f"), column(sym.f())).formula());
    s.formula(Math::eq(Math::ident("g"), column(&sym.g()[0])).formula());
    let lie = |v: &str| {
        Math::seq(&[
            Math::subscript(Math::ident("L"), Math::ident(v)),
            Math::ident("h"),
        ])
    };
    s.formula(Math::eq(lie("f"), ex(&lfh)).formula());
    s.formula(Math::eq(lie("g"), ex(&lgh)).formula());
    let a_sym = (-(&lfh) / &lgh).simplify();
    let b_sym = (Expr::one() / &lgh).simplify();
    s.formula(
        Math::eq(Math::ident("a"), ex(&a_sym))
            .formula()
            .labeled("a(x) = -L_f h / L_g h"),
    );
    s.formula(
        Math::eq(Math::ident("b"), ex(&b_sym))
            .formula()
            .labeled("b(x) = 1 / L_g h"),
    );

    let plant = Pendulum::default();
    let sys = plant.control_affine();
    let ctrl = IoLinearizingController::<2, 1>::with_poles(&sys, &h, &[-1.0], &[0.0, 0.0])?;
    let rd = ctrl.relative_degree();
    s.prose(&format!(
        "Relative degree r = {} ({}), so only one state is linearized: on `y = 0` the remaining state follows the \
         zero dynamics. The pole -1 gives k = ({}), i.e. v = y_d - y exactly as on the slides.",
        rd.r,
        rd.method,
        ctrl.gains()[0]
    ));
    if let Some(zd) = ctrl.zero_dynamics() {
        if let Some(q) = &zd.zero_dynamics {
            let names: Vec<String> = zd.eta_symbols.iter().map(|s| s.name().to_string()).collect();
            s.formula(
                Math::eq(Math::dot(Math::ident(&names.join(", "))), column(q))
                    .formula()
                    .labeled("zero dynamics"),
            );
        }
        match ctrl.zero_dynamics_stability(&[0.0]) {
            Ok(eq) => s.prose(&format!(
                "At eta = 0 the zero dynamics have the eigenvalue(s) {}: {}.",
                eq.eigenvalues
                    .iter()
                    .map(|l| format!("{:.4}", l.re))
                    .collect::<Vec<_>>()
                    .join(", "),
                match eq.stability {
                    brunovsky_control::Stability::ExponentiallyStable => {
                        "exponentially stable — the internal state settles too"
                    }
                    brunovsky_control::Stability::Unstable => {
                        "unstable — the output can converge while the internal state diverges"
                    }
                    brunovsky_control::Stability::Inconclusive => "the linearization does not decide",
                }
            )),
            Err(e) => s.note(&format!("Zero-dynamics stability at eta = 0 not decided: {e}")),
        };
    }
    let y_d = 0.5;
    let x0 = Vector2::new(1.0, 0.5);
    let n = if opts.quick { 121 } else { 601 };
    let times: Vec<f64> = (0..n).map(|i| 12.0 * i as f64 / (n - 1) as f64).collect();
    let reference = ConstantOutput { y: y_d };
    let run = simulate_io(
        &sys,
        &ctrl,
        Some(&reference),
        &x0,
        &times,
        &DormandPrince45::new(1e-10, 1e-12),
    )?;
    let y0 = run.y[0];
    let err = run
        .t
        .iter()
        .zip(&run.y)
        .map(|(t, y)| (y - (y_d + (y0 - y_d) * (-t).exp())).abs())
        .fold(0.0, f64::max);
    let mut t = Table::new(
        "tracking",
        "Set point y_d = 0.5 from x0 = (1, 0.5): the output follows y_d + (y0 - y_d) e^(-t)",
        &["quantity", "value"],
    );
    t.row(vec![Cell::text("y0 = h(x0)"), Cell::num(y0, 4)]);
    t.row(vec![
        Cell::text("max |y(t) - (y_d + (y0 - y_d) e^(-t))| over [0, 12] s"),
        Cell::sci(err, 2),
    ]);
    let xf = run.x.last().ok_or("empty run")?;
    t.row(vec![
        Cell::text("x(12 s)"),
        Cell::code(format!("({:.5}, {:.5})", xf[0], xf[1])),
    ]);
    t.row(vec![
        Cell::text("peak |u| (N m)"),
        Cell::num(run.u.iter().fold(0.0f64, |a, u| a.max(u.abs())), 4),
    ]);
    s.table(t);
    let exact: Vec<(f64, f64)> = run
        .t
        .iter()
        .map(|&t| (t, y_d + (y0 - y_d) * (-t).exp()))
        .collect();
    let yp = LinePlot::new("Output y = x1 + x2 under v = y_d - y", "t (s)", "y (rad, rad/s)")
        .add_colored("y_d + (y0 - y_d) e^(-t)", exact, Style::Reference, 0)
        .add_colored(
            "y (simulated)",
            run.t.iter().copied().zip(run.y.iter().copied()).collect(),
            Style::Line,
            0,
        )
        .add_colored("y_d", run.t.iter().map(|&t| (t, y_d)).collect(), Style::Thin, 6)
        .size(490, 340);
    let xp = LinePlot::new(
        "The states: the output converges, and so does the internal state",
        "t (s)",
        "x",
    )
    .add_colored(
        "x1 = theta (rad)",
        run.t.iter().zip(&run.x).map(|(t, x)| (*t, x[0])).collect(),
        Style::Line,
        1,
    )
    .add_colored(
        "x2 = theta' (rad/s)",
        run.t.iter().zip(&run.x).map(|(t, x)| (*t, x[1])).collect(),
        Style::Line,
        2,
    )
    .add_colored(
        "u (N m)",
        run.t.iter().copied().zip(run.u.iter().copied()).collect(),
        Style::Thin,
        3,
    )
    .size(490, 340);
    s.plot_grid(vec![
        yp.render(
            "output",
            "The simulated output (thin) over the exact first-order response (wide).",
        )?,
        xp.render("states", "States and torque of the same run.")?,
    ]);
    Ok(())
}
