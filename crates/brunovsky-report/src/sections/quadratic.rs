//! Section 3: `x' = a x^2 + u` (the slides' Example 5.1).
//!
//! Open loop (`u = 0`) the solution `x(t) = x0 / (1 - a x0 t)` escapes to
//! infinity at `t_escape = 1 / (a x0)` when `a x0 > 0`; the linearizing loop
//! `u = -a x^2 - x` cancels the nonlinearity and leaves `x' = -x`, so
//! `x(t) = x0 e^{-t}` from every `x0`. The section integrates both loops
//! (brunovsky-control on brunovsky-ode's DOP853), detects the escape
//! numerically and compares it with the formula.

use brunovsky_control::ControlError;
use brunovsky_control::{EscapeOptions, cancelling_control, closed_loop, open_loop};
use brunovsky_ode::Dop853;
use brunovsky_plants::Quadratic;

use crate::plot::{LinePlot, Style};
use crate::{BoxError, Cell, Math, Options, Section, SectionSpec, Table};

/// The section's place in the report.
pub const SPEC: SectionSpec = SectionSpec {
    id: "quadratic",
    title: "x' = a x^2 + u: finite escape and the linearizing loop",
    build,
};

fn build(opts: &Options, s: &mut Section) -> Result<(), BoxError> {
    let a = 1.0;
    let plant = Quadratic::new(a)?;
    let x0s = [0.5, 1.0, 2.0, -1.0];
    s.prose(
        "The slides ask whether `x' = a x^2 + u` is stable. Open loop it is not even defined for all time: \
         separating variables gives the solution below, which reaches infinity in finite time whenever \
         `a x0 > 0`.",
    );
    s.formula(
        Math::eq(
            Math::seq(&[Math::ident("x"), Math::op("("), Math::ident("t"), Math::op(")")]),
            Math::frac(
                Math::ident("x0"),
                Math::seq(&[
                    Math::num("1"),
                    Math::op("-"),
                    Math::ident("a"),
                    Math::ident("x0"),
                    Math::ident("t"),
                ]),
            ),
        )
        .formula()
        .labeled("open loop, u = 0"),
    );
    s.formula(
        Math::eq(
            Math::ident("t_escape"),
            Math::frac(Math::num("1"), Math::seq(&[Math::ident("a"), Math::ident("x0")])),
        )
        .formula()
        .labeled("a x0 > 0"),
    );
    s.prose(
        "Numerically (DOP853, rtol = atol = 1e-12), the run is stopped when |x| exceeds 1e8, or when the \
         integrator itself fails near the singularity; the escape time is then extrapolated from the last \
         accepted state as `t_b + |x_b| / |x'_b|` (exact for a quadratic blow-up). The table compares it \
         with the formula.",
    );
    let eopts = EscapeOptions::default();
    let mut t = Table::new(
        "escape",
        "Open loop (a = 1): escape time from the formula and from the integration",
        &[
            "x0",
            "1/(a x0) (s)",
            "detected (s)",
            "difference (s)",
            "last accepted t (s)",
            "detected by",
        ],
    );
    for &x0 in &x0s {
        match (plant.escape_time(x0), open_loop(&plant, x0, 10.0, &eopts)) {
            (
                Some(te),
                Err(ControlError::FiniteEscape {
                    t_escape_estimate,
                    t_last,
                    detected_by,
                    ..
                }),
            ) => {
                t.row(vec![
                    Cell::num(x0, 2),
                    Cell::num(te, 6),
                    Cell::num(t_escape_estimate, 6),
                    Cell::sci(t_escape_estimate - te, 2),
                    Cell::num(t_last, 6),
                    Cell::text(detected_by),
                ]);
            }
            (None, Ok(sol)) => {
                let (tl, xl) = sol.last().ok_or("empty open-loop solution")?;
                t.row(vec![
                    Cell::num(x0, 2),
                    Cell::text("none (a x0 <= 0)"),
                    Cell::text("none"),
                    Cell::text(""),
                    Cell::num(tl, 2),
                    Cell::text(format!("no escape: x({tl}) = {:.4}", xl[0])),
                ]);
            }
            (te, r) => {
                return Err(format!(
                    "x0 = {x0}: formula says escape {te:?}, integration says {:?}",
                    r.err()
                )
                .into());
            }
        }
    }
    s.table(t);

    s.prose(
        "The feedback `u = -a x^2 - x` cancels the quadratic term exactly and leaves the linear, globally \
         asymptotically stable `x' = -x`, so `x(t) = x0 e^(-t)`; it is the feedback-linearizing controller of \
         `h = x` (alpha = -a x^2, beta = 1) with the pole -1.",
    );
    let n = if opts.quick { 61 } else { 241 };
    let times: Vec<f64> = (0..n).map(|i| 6.0 * i as f64 / (n - 1) as f64).collect();
    let dop = Dop853::new(1e-10, 1e-12);
    let mut ct = Table::new(
        "closed-loop-errors",
        "Linearizing loop: simulated against x0 e^(-t) over [0, 6] s",
        &["x0", "max |x(t) - x0 e^(-t)|", "u(0)", "max |u(t)|"],
    );
    let mut open = LinePlot::new("Open loop x' = a x^2 (a = 1)", "t (s)", "x")
        .y_range(-1.2, 12.0)
        .x_range(0.0, 3.0);
    let mut closed = LinePlot::new("Linearizing loop u = -a x^2 - x", "t (s)", "x").x_range(0.0, 6.0);
    for (k, &x0) in x0s.iter().enumerate() {
        // Open loop: integrate up to just before the escape (or 3 s) and overlay the formula.
        let t_stop = plant.escape_time(x0).map_or(3.0, |te| (0.995 * te).min(3.0));
        let m = if opts.quick { 80 } else { 300 };
        let ot: Vec<f64> = (0..=m).map(|i| t_stop * i as f64 / m as f64).collect();
        let sol = open_loop_samples(&plant, x0, &ot, &dop)?;
        let exact: Vec<(f64, f64)> = ot
            .iter()
            .map(|&t| Ok((t, plant.open_loop_solution(x0, t)?)))
            .collect::<Result<_, BoxError>>()?;
        open = open
            .add_colored(&format!("x0 = {x0} (exact)"), exact, Style::Reference, k)
            .add_colored("", sol, Style::Line, k);
        let cl = closed_loop(&plant, x0, &times, &dop)?;
        let err =
            cl.t.iter()
                .zip(&cl.y)
                .map(|(t, y)| (y[0] - x0 * (-t).exp()).abs())
                .fold(0.0, f64::max);
        let umax =
            cl.y.iter()
                .map(|y| cancelling_control(&plant, y[0]).abs())
                .fold(0.0, f64::max);
        ct.row(vec![
            Cell::num(x0, 2),
            Cell::sci(err, 2),
            Cell::num(cancelling_control(&plant, x0), 4),
            Cell::num(umax, 4),
        ]);
        let exact: Vec<(f64, f64)> = times.iter().map(|&t| (t, x0 * (-t).exp())).collect();
        let sim: Vec<(f64, f64)> = cl.t.iter().zip(&cl.y).map(|(t, y)| (*t, y[0])).collect();
        closed = closed
            .add_colored(&format!("x0 = {x0} (exact)"), exact, Style::Reference, k)
            .add_colored("", sim, Style::Line, k);
    }
    s.table(ct);
    s.plot_grid(vec![
        open.size(490, 380).render(
            "open-loop",
            "Open loop: simulated (thin) over the exact solution (wide); each escaping solution is shown up to \
             0.995 of its escape time.",
        )?,
        closed.size(490, 380).render("closed-loop", "Linearizing loop: simulated (thin) over x0 e^(-t) (wide).")?,
    ]);
    Ok(())
}

/// The open loop `x' = a x^2` sampled at `times` (all before any escape).
fn open_loop_samples(
    plant: &Quadratic,
    x0: f64,
    times: &[f64],
    dop: &Dop853,
) -> Result<Vec<(f64, f64)>, BoxError> {
    use brunovsky_ode::Integrator;
    let p = plant.clone();
    let mut f = move |_t: f64, x: &nalgebra::Vector1<f64>| nalgebra::Vector1::new(p.xdot(x[0], 0.0));
    let sol = dop.solve_at(&mut f, times, &nalgebra::Vector1::new(x0))?;
    Ok(sol.t.iter().zip(&sol.y).map(|(t, y)| (*t, y[0])).collect())
}
