//! Section 2: the pendulum with friction and Lyapunov's indirect method —
//! equilibria, Jacobians, eigenvalues, verdicts (the slides' two printed
//! linearizations checked symbolically), and a phase portrait.

use std::collections::HashMap;
use std::f64::consts::PI;

use brunovsky_control::{
    CertifyOptions, EquilibriumSearch, SearchBox, Stability, certify_equilibria, find_equilibria,
};
use brunovsky_ode::{Dop853, Integrator};
use brunovsky_plants::{ControlAffinePlant, Pendulum};
use brunovsky_sym::{Expr, Symbol, jacobian};
use nalgebra::{Vector1, Vector2};

use super::common::{claim_row, column, matrix, parse_printed};
use crate::plot::{Marker, PhasePortrait};
use crate::{BoxError, Cell, Math, Options, Section, SectionSpec, Table};

/// The section's place in the report.
pub const SPEC: SectionSpec = SectionSpec {
    id: "pendulum",
    title: "Pendulum with friction: Lyapunov's indirect method",
    build,
};

fn verdict(s: Stability) -> &'static str {
    match s {
        Stability::ExponentiallyStable => "exponentially stable",
        Stability::Unstable => "unstable",
        Stability::Inconclusive => "inconclusive",
    }
}

fn build(opts: &Options, s: &mut Section) -> Result<(), BoxError> {
    let sym = Pendulum::symbolic().control_affine()?;
    let plant = Pendulum::default();
    let p = plant.params();
    s.prose(&format!(
        "The slides' pendulum `m l theta'' + m g sin(theta) + b l theta' = 0` with `x1 = theta`, `x2 = theta'` \
         (defaults m = {} kg, l = {} m, g = {} m/s^2, b = {} N s/m):",
        p.m, p.l, p.g, p.b
    ));
    s.formula(Math::eq(Math::ident("f"), column(sym.f())).formula());
    // The Jacobian, symbolically, and at the two equilibria the slides linearize about.
    let jac = jacobian(sym.f(), sym.states());
    s.formula(Math::eq(Math::words("∂f/∂x"), matrix(&jac)).formula());
    let at = |x1: Expr| -> Vec<Vec<Expr>> {
        let map: HashMap<Symbol, Expr> = [
            (sym.states()[0].clone(), x1),
            (sym.states()[1].clone(), Expr::zero()),
        ]
        .into_iter()
        .collect();
        jac.iter()
            .map(|r| r.iter().map(|e| e.subs(&map).simplify()).collect())
            .collect()
    };
    let a0 = at(Expr::zero());
    let api = at(Expr::pi());
    let mut t = Table::published(
        "slides-linearizations",
        "The slides' linearizations, checked symbolically",
    );
    let printed0 = [["0", "1"], ["-g/l", "-b/m"]];
    let printedpi = [["0", "1"], ["g/l", "-b/m"]];
    for (name, printed, ours) in [
        ("A at (0, 0)", &printed0, &a0),
        ("A at (pi, 0)", &printedpi, &api),
    ] {
        for i in 0..2 {
            for j in 0..2 {
                let pe = parse_printed(printed[i][j])?;
                claim_row(
                    &mut t,
                    &format!("{name}, entry ({}, {})", i + 1, j + 1),
                    printed[i][j],
                    &pe,
                    &ours[i][j],
                );
            }
        }
    }
    // Characteristic polynomials: det(s I - A) = s (s + b/m) ± g/l.
    let sv = Expr::sym("s");
    for (name, printed, a) in [
        ("det(sI - A) at (0, 0)", "s*(s + b/m) + g/l", &a0),
        ("det(sI - A) at (pi, 0)", "s*(s + b/m) - g/l", &api),
    ] {
        let charp = (&sv - &a[0][0]) * (&sv - &a[1][1]) - &a[0][1] * &a[1][0];
        claim_row(&mut t, name, printed, &parse_printed(printed)?, &charp.expand());
    }
    s.table(t);

    // Equilibria in a box, numerically, with verdicts.
    let sys = plant.control_affine();
    let bx = SearchBox::new(vec![(-2.0 * PI - 0.5, 2.0 * PI + 0.5), (-3.0, 3.0)])?;
    let rep = find_equilibria(&sys, &[0.0], &bx, &EquilibriumSearch::default())?;
    s.prose(&format!(
        "Equilibria of `f(x) = 0` in [-2 pi - 0.5, 2 pi + 0.5] x [-3, 3], found by damped Newton's method from {} \
         starts ({} on a grid, the rest seeded random), with the exact Jacobian and its eigenvalues at each. \
         The slides' verdicts: (0, 0) stable, (pi, 0) unstable.",
        rep.starts, rep.grid_starts
    ));
    let mut et = Table::new(
        "equilibria",
        "Equilibria, eigenvalues of the linearization and Lyapunov's verdict (defaults)",
        &[
            "x1 = theta (rad)",
            "x1 / pi",
            "x2 (rad/s)",
            "eigenvalues",
            "verdict",
            "|f(x_e)|",
            "found",
        ],
    );
    let fmt_l = |l: &nalgebra::Complex<f64>| {
        if l.im.abs() < 1e-12 {
            format!("{:.4}", l.re)
        } else {
            format!(
                "{:.4} {} {:.4}i",
                l.re,
                if l.im < 0.0 { "-" } else { "+" },
                l.im.abs()
            )
        }
    };
    for e in &rep.equilibria {
        et.row(vec![
            Cell::num(e.x[0], 6),
            Cell::num(e.x[0] / PI, 4),
            Cell::num(e.x[1], 6),
            Cell::text(e.eigenvalues.iter().map(fmt_l).collect::<Vec<_>>().join(", ")),
            Cell::text(verdict(e.stability)),
            Cell::sci(e.residual, 2),
            Cell::text(if e.certified_in.is_some() {
                "certified (unique in a box)"
            } else {
                "sampled (Newton)"
            }),
        ]);
    }
    s.table(et);
    // The same box by interval Newton (Krawczyk) with bisection: a certificate that the list
    // is complete, checked against Newton's list.
    let cert = certify_equilibria(&sys, &[0.0], &bx, &CertifyOptions::default())?;
    if cert.equilibria.len() != rep.equilibria.len() {
        return Err(format!(
            "Newton found {} equilibria in the box, the interval certificate {}",
            rep.equilibria.len(),
            cert.equilibria.len()
        )
        .into());
    }
    s.prose(&format!(
        "Certified: interval Newton (Krawczyk's test, outward-rounded interval arithmetic) with bisection \
         over the same box finds {} equilibria, each proved unique in its own box, and {} \
         ({} boxes examined).",
        cert.equilibria.len(),
        if cert.complete() {
            "no other equilibrium in the box".to_string()
        } else {
            format!("{} boxes it could not decide", cert.unresolved_count)
        },
        cert.boxes_examined
    ));
    let mut vt = Table::published(
        "slides-verdicts",
        "The slides' verdicts at the default parameters",
    );
    for (x1, printed) in [(0.0, "stable"), (PI, "unstable")] {
        let e = rep
            .equilibria
            .iter()
            .find(|e| (e.x[0] - x1).abs() < 1e-6 && e.x[1].abs() < 1e-6)
            .ok_or_else(|| format!("the equilibrium ({x1}, 0) was not found"))?;
        let ours = verdict(e.stability);
        let agrees = (printed == "stable") == (e.stability == Stability::ExponentiallyStable);
        let status = if agrees {
            crate::Status::Reproduced
        } else {
            crate::Status::NotReproduced {
                ours: ours.to_string(),
            }
        };
        let max_re = format!("max Re(lambda) = {:.4}", e.max_real_part);
        t_claim(
            &mut vt,
            &format!("({}, 0)", if x1 == 0.0 { "0" } else { "pi" }),
            printed,
            ours,
            &max_re,
            status,
        );
    }
    s.table(vt);

    // Phase portrait.
    let (nx, ny, t_end) = if opts.quick { (9, 5, 8.0) } else { (13, 7, 10.0) };
    let (xr, yr) = ((-2.0 * PI, 2.0 * PI), (-4.0, 4.0));
    let dop = Dop853::new(1e-7, 1e-9);
    let mut trajectories = Vec::new();
    let m = if opts.quick { 160 } else { 400 };
    let times: Vec<f64> = (0..=m).map(|i| t_end * i as f64 / m as f64).collect();
    for iy in 0..ny {
        for ix in 0..nx {
            let x0 = Vector2::new(
                xr.0 + (xr.1 - xr.0) * (ix as f64 + 0.5) / nx as f64,
                yr.0 + (yr.1 - yr.0) * (iy as f64 + 0.5) / ny as f64,
            );
            let mut f = |_t: f64, x: &Vector2<f64>| plant.state_derivative(x, &Vector1::new(0.0));
            let sol = dop.solve_at(&mut f, &times, &x0)?;
            trajectories.push(sol.y.iter().map(|y| (y[0], y[1])).collect::<Vec<_>>());
        }
    }
    let equilibria = rep
        .equilibria
        .iter()
        .map(|e| Marker {
            at: (e.x[0], e.x[1]),
            label: String::new(),
            filled: e.stability == Stability::ExponentiallyStable,
        })
        .collect();
    let portrait = PhasePortrait {
        title: "Pendulum with friction: phase portrait".into(),
        x_label: "theta = x1 (rad)".into(),
        y_label: "theta' = x2 (rad/s)".into(),
        trajectories,
        equilibria,
        x_range: xr,
        y_range: yr,
    };
    s.plot(portrait.render(
        "phase-portrait",
        &format!(
            "Trajectories over {t_end} s from a {nx} x {ny} grid of initial states (dots: starts; arrowheads: \
             direction). Filled circles: stable equilibria (2k pi, 0); open: unstable (odd multiples of pi)."
        ),
    )?);
    Ok(())
}

/// A row of a published table whose values are words.
fn t_claim(t: &mut Table, quantity: &str, printed: &str, ours: &str, detail: &str, status: crate::Status) {
    t.claim(quantity, printed, ours, detail, status);
}
