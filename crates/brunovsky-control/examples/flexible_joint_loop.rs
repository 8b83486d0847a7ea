//! The homework's flexible-joint arm under the feedback-linearizing controller:
//! default parameters, y = x2, poles -1, -2, -3, -4, x0 = (pi/6, pi/3, 1, 2).
//!
//! Simulates the closed loop in x and the linear model z' = (A_c + B_c k^T) z
//! from z0 = T(x0) at the same output times (0:0.01:10) and prints
//! max_t |T(x(t)) - z(t)|_inf for several integrators and tolerances.
//!
//! Run: `cargo run -p brunovsky-control --example flexible_joint_loop`

use std::f64::consts::PI;

use brunovsky_control::{FeedbackLinearizingController, compare_with_linear_model};
use brunovsky_ode::{Dop853, DormandPrince45, colon};
use brunovsky_plants::FlexibleJoint;
use nalgebra::Vector4;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let sys = FlexibleJoint::default().control_affine();
    let poles = [-1.0, -2.0, -3.0, -4.0];
    let ctrl = FeedbackLinearizingController::<4>::with_poles(&sys, &sys.outputs()[0], &poles)?;
    let x0 = Vector4::new(PI / 6.0, PI / 3.0, 1.0, 2.0);
    let times = colon(0.0, 0.01, 10.0)?;
    println!("flexible joint (J1 = J2 = 1, F1 = F2 = 0.5, K = 10, N = 2, m = 1, g = 9.81, d = 0.5), y = x2");
    println!("poles {poles:?} -> k = {:?}", ctrl.gains().as_slice());
    println!(
        "x0 = {:?}, z0 = T(x0) = {:?}",
        x0.as_slice(),
        ctrl.transform(&x0).as_slice()
    );
    println!(
        "{:<28} {:>14} {:>8} {:>18} {:>10}",
        "integrator", "max|T(x)-z|", "at t", "max|T(x)-e^At z0|", "steps(x)"
    );
    for tol in [1e-6, 1e-9, 1e-12] {
        let c = compare_with_linear_model(&sys, &ctrl, None, &x0, &times, &Dop853::new(tol, tol))?;
        let name = format!("DOP853 rtol=atol={tol:e}");
        println!(
            "{name:<28} {:>14.3e} {:>8.2} {:>18.3e} {:>10}",
            c.max_deviation, c.max_deviation_at, c.max_deviation_exact, c.stats_plant.steps
        );
    }
    for tol in [1e-6, 1e-9] {
        let c = compare_with_linear_model(&sys, &ctrl, None, &x0, &times, &DormandPrince45::new(tol, tol))?;
        let name = format!("DP45 rtol=atol={tol:e}");
        println!(
            "{name:<28} {:>14.3e} {:>8.2} {:>18.3e} {:>10}",
            c.max_deviation, c.max_deviation_at, c.max_deviation_exact, c.stats_plant.steps
        );
    }
    let c = compare_with_linear_model(&sys, &ctrl, None, &x0, &times, &Dop853::new(1e-12, 1e-12))?;
    let verdict = if c.max_deviation < 1e-6 { "PASS" } else { "FAIL" };
    println!(
        "check: max |T(x(t)) - z(t)| over 10 s with DOP853 at rtol = atol = 1e-12: {:.3e} < 1e-6: {verdict}",
        c.max_deviation
    );
    let (t, x) = (c.t[c.t.len() - 1], c.x[c.x.len() - 1]);
    println!(
        "x({t}) = {:?}, |z({t})| = {:.3e}",
        x.as_slice(),
        ctrl.transform(&x).amax()
    );
    Ok(())
}
