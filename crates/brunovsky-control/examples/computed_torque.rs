//! Computed torque on the two-link arm: deviation of the simulated error
//! from the analytic solution of e'' + k2 e' + k1 e = 0 with exact
//! estimates, and the residual tracking error with a 20 % mass error.
//!
//! Run: `cargo run -p brunovsky-control --example computed_torque`

use brunovsky_control::{ComputedTorque, error_dynamics, mass_error, simulate_computed_torque};
use brunovsky_control::{Quintic, Sinusoid, Trajectory};
use brunovsky_ode::{DormandPrince45, colon};
use brunovsky_plants::TwoLinkArm;
use nalgebra::{Vector2, Vector4};

fn report<T: Trajectory<2> + Clone>(
    name: &str,
    traj: T,
    k1: f64,
    k2: f64,
) -> Result<(), Box<dyn std::error::Error>> {
    let model = TwoLinkArm::default();
    let heavy = TwoLinkArm::new(mass_error(model.params(), 0.2)?)?;
    let tspan = colon(0.0, 0.01, 10.0)?;
    let solver = DormandPrince45::new(1e-10, 1e-12);
    let r0 = traj.eval(0.0);
    let ctrl = ComputedTorque::new(model.clone(), k1, k2, traj)?;

    // exact estimates, initial error e0 = (0.1, -0.2), e0' = (0, 0.3)
    let (e0, e0d) = (Vector2::new(0.1, -0.2), Vector2::new(0.0, 0.3));
    let q0 = r0.q - e0;
    let w0 = r0.qd - e0d;
    let x0 = Vector4::new(q0[0], q0[1], w0[0], w0[1]);
    let run = simulate_computed_torque(&solver, &model, &ctrl, &x0, &tspan)?;
    let mut dev = 0.0f64;
    for (k, &t) in run.t.iter().enumerate() {
        for j in 0..2 {
            dev = dev.max((run.e[k][j] - error_dynamics(k1, k2, e0[j], e0d[j], t).0).abs());
        }
    }
    // 20 % mass error, starting on the reference
    let x_on = Vector4::new(r0.q[0], r0.q[1], r0.qd[0], r0.qd[1]);
    let mis = simulate_computed_torque(&solver, &heavy, &ctrl, &x_on, &tspan)?;
    let mis_off = simulate_computed_torque(&solver, &heavy, &ctrl, &x0, &tspan)?;
    let [m1, m2] = mis.max_error_per_joint();
    let (rms_late, max_late) = mis_off.error_stats_after(2.0);
    println!(
        "{name:<10} k1={k1:<5} k2={k2:<4} exact: max|e - e_analytic| = {dev:.2e} rad ({} steps) | \
         20% mass error from the reference: RMS |e| = {:.3e}, max |e| = {:.3e} (joint max {m1:.3e}, {m2:.3e}), \
         peak |tau| = {:.2} N m | from e0: RMS/max |e| for t >= 2 s = {rms_late:.3e} / {max_late:.3e}",
        run.stats.steps,
        mis.rms_error(),
        mis.max_error(),
        mis.peak_torque(),
    );
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let quintic = Quintic::new(Vector2::new(0.0, 0.5), Vector2::new(1.0, -0.5), 0.0, 2.0)?;
    let sinusoid = Sinusoid::new(
        Vector2::new(0.3, 0.8),
        Vector2::new(0.5, 0.4),
        Vector2::new(2.0, 3.0),
        Vector2::new(0.0, 0.5),
    )?;
    for (k1, k2) in [(25.0, 10.0), (100.0, 20.0), (400.0, 40.0)] {
        report("quintic", quintic, k1, k2)?;
        report("sinusoid", sinusoid, k1, k2)?;
    }
    Ok(())
}
