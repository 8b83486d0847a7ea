//! Prints the slides' RMRC table (published sums) beside ours, computed in
//! brunovsky-ode's ode45-compatible mode, with both ESM forms and the
//! integrator statistics.
//!
//! Run: `cargo run -p brunovsky-control --example rmrc_table`

use brunovsky_control::slides::{EXAMPLES, port_reference, published};
use brunovsky_control::{RmrcMethod, rmrc_run};
use brunovsky_ode::{DormandPrince45, colon};
use brunovsky_plants::TwoLinkArm;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let arm = TwoLinkArm::default();
    let tspan = colon(0.0, 0.1, 20.0)?;
    let solver = DormandPrince45::ode45();
    println!(
        "{:<28} {:<12} {:>18} {:>24} {:>18} {:>12}",
        "example", "method", "published", "ours (ode45 mode)", "steps/fail/fevals", "|ours-port|"
    );
    for ex in EXAMPLES {
        let methods = [
            RmrcMethod::JacobianInverse,
            RmrcMethod::ConstantJdInverse,
            RmrcMethod::ConstantJdTranspose,
            RmrcMethod::EsmCode,
            RmrcMethod::EsmSlide,
        ];
        for m in methods {
            let run = rmrc_run(&arm, m, &ex.q0, &ex.rd, 1.0, &tspan, &solver)?;
            let publ = published(ex.index, m)
                .map(|p| format!("{:.2} / {:.2}", p[0], p[1]))
                .unwrap_or_else(|| "-".into());
            let port = port_reference(ex.index, m)
                .map(|(p, _)| {
                    let d = (run.sum_abs_q[0] - p[0])
                        .abs()
                        .max((run.sum_abs_q[1] - p[1]).abs());
                    format!("{d:.1e}")
                })
                .unwrap_or_else(|| "-".into());
            let sums = format!("{:.6} / {:.6}", run.sum_abs_q[0], run.sum_abs_q[1]);
            let stats = format!(
                "{}/{}/{}",
                run.stats.steps, run.stats.rejected, run.stats.rhs_evals
            );
            println!(
                "{:<28} {:<12} {publ:>18} {sums:>24} {stats:>18} {port:>12}",
                ex.label,
                m.label()
            );
        }
    }
    Ok(())
}
