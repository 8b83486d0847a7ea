//! A fixed-size solve with each integrator, for instruction counts of the
//! stepping core (`valgrind --tool=callgrind` or `perf stat -e instructions`):
//! a damped pendulum chain of 4 states from t = 0 to 20, output only at the
//! end, 20 times. Run with `cargo run --release -p brunovsky-ode --example fixed_solves -- dp45`
//! (one of `rk4`, `dp45`, `ode45`, `dop853`, `all`; append `-dyn`, e.g. `dp45-dyn`,
//! for the same solves through the run-time-sized path `integrate_dyn`, which
//! prints the same numbers).

use brunovsky_ode::{DSpan, Dop853, DormandPrince45, Integrator, Rk4, Span};
use nalgebra::{DVector, Vector4};

fn f(_t: f64, y: &Vector4<f64>) -> Vector4<f64> {
    Vector4::new(
        y[1],
        -y[0].sin() - 0.1 * y[1] + 0.5 * (y[2] - y[0]),
        y[3],
        -0.5 * (y[2] - y[0]) - 0.2 * y[3],
    )
}

/// `f` in place on a run-time-sized state (the same arithmetic).
fn f_dyn(t: f64, y: &DVector<f64>, dy: &mut DVector<f64>) {
    let v = f(t, &Vector4::new(y[0], y[1], y[2], y[3]));
    dy.copy_from_slice(v.as_slice());
}

fn main() -> Result<(), brunovsky_ode::OdeError> {
    let which = std::env::args().nth(1).unwrap_or_else(|| "all".into());
    if let Some(method) = which.strip_suffix("-dyn") {
        let y0 = DVector::from_vec(vec![1.0, 0.0, -0.5, 0.2]);
        let out = [20.0];
        let mut rhs = f_dyn;
        for _ in 0..20 {
            let span = DSpan::new(0.0, 20.0).output_at(&out);
            let sol = match method {
                "rk4" => Rk4::new(1e-3).integrate_dyn(&mut rhs, &y0, span)?,
                "dp45" => DormandPrince45::new(1e-10, 1e-12).integrate_dyn(&mut rhs, &y0, span)?,
                "ode45" => DormandPrince45::ode45()
                    .with_rtol(1e-9)
                    .integrate_dyn(&mut rhs, &y0, span)?,
                _ => Dop853::new(1e-13, 1e-13).integrate_dyn(&mut rhs, &y0, span)?,
            };
            let (t, y) = sol.last().expect("a row");
            println!(
                "{method}: t = {t}, y = {:?}, steps {}",
                y.as_slice(),
                sol.stats.steps
            );
        }
        return Ok(());
    }
    let y0 = Vector4::new(1.0, 0.0, -0.5, 0.2);
    let out = [20.0];
    let mut rhs = f;
    let report = |name: &str, sol: brunovsky_ode::Solution<4>| {
        let (t, y) = sol.last().expect("a row");
        println!(
            "{name}: t = {t}, y = {:?}, steps {}",
            y.as_slice(),
            sol.stats.steps
        );
    };
    for _ in 0..20 {
        if which == "rk4" || which == "all" {
            report(
                "rk4",
                Rk4::new(1e-3).integrate(&mut rhs, &y0, Span::new(0.0, 20.0).output_at(&out))?,
            );
        }
        if which == "dp45" || which == "all" {
            report(
                "dp45",
                DormandPrince45::new(1e-10, 1e-12).integrate(
                    &mut rhs,
                    &y0,
                    Span::new(0.0, 20.0).output_at(&out),
                )?,
            );
        }
        if which == "ode45" || which == "all" {
            report(
                "ode45",
                DormandPrince45::ode45().with_rtol(1e-9).integrate(
                    &mut rhs,
                    &y0,
                    Span::new(0.0, 20.0).output_at(&out),
                )?,
            );
        }
        if which == "dop853" || which == "all" {
            report(
                "dop853",
                Dop853::new(1e-13, 1e-13).integrate(&mut rhs, &y0, Span::new(0.0, 20.0).output_at(&out))?,
            );
        }
    }
    Ok(())
}
