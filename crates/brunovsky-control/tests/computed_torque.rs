//! Computed torque on the two-link arm: exact estimates give the linear error
//! dynamics e'' + k2 e' + k1 e = 0; a 20 % mass error leaves a residual.

use brunovsky_control::{ComputedTorque, error_dynamics, mass_error, simulate_computed_torque};
use brunovsky_control::{Quintic, Sinusoid, Trajectory};
use brunovsky_ode::{DormandPrince45, colon};
use brunovsky_plants::TwoLinkArm;
use nalgebra::{Vector2, Vector4};

const RTOL: f64 = 1e-10;
const ATOL: f64 = 1e-12;

fn quintic() -> Quintic<2> {
    Quintic::new(Vector2::new(0.0, 0.5), Vector2::new(1.0, -0.5), 0.0, 2.0).unwrap()
}

fn sinusoid() -> Sinusoid<2> {
    Sinusoid::new(
        Vector2::new(0.3, 0.8),
        Vector2::new(0.5, 0.4),
        Vector2::new(2.0, 3.0),
        Vector2::new(0.0, 0.5),
    )
    .unwrap()
}

/// Exact estimates: the simulated error matches the closed-form solution of
/// e'' + k2 e' + k1 e = 0 from the initial error. Bound: the integrator runs
/// at rtol 1e-10 on states of size ~1-10 over 4 s of a contracting error
/// system, so its global error is a small multiple of 1e-10 (measured: 2e-11
/// at worst); we allow 1e-9 = 10 rtol.
fn check_exact<T: Trajectory<2>>(traj: T, k1: f64, k2: f64) {
    let arm = TwoLinkArm::default();
    let r0 = traj.eval(0.0);
    let e0 = Vector2::new(0.1, -0.2);
    let e0dot = Vector2::new(0.0, 0.3);
    let q0 = r0.q - e0;
    let qd0 = r0.qd - e0dot;
    let ctrl = ComputedTorque::new(arm.clone(), k1, k2, traj).unwrap();
    let tspan = colon(0.0, 0.05, 4.0).unwrap();
    let solver = DormandPrince45::new(RTOL, ATOL);
    let run = simulate_computed_torque(
        &solver,
        &arm,
        &ctrl,
        &Vector4::new(q0[0], q0[1], qd0[0], qd0[1]),
        &tspan,
    )
    .unwrap();
    let mut worst = 0.0f64;
    for (k, &t) in run.t.iter().enumerate() {
        for j in 0..2 {
            let (e, ed) = error_dynamics(k1, k2, e0[j], e0dot[j], t);
            worst = worst
                .max((run.e[k][j] - e).abs())
                .max((run.edot[k][j] - ed).abs() / k2);
        }
    }
    assert!(
        worst < 1e-9,
        "k = ({k1}, {k2}): worst deviation from the analytic error {worst:e}"
    );
}

#[test]
fn exact_estimates_quintic_critically_damped() {
    check_exact(quintic(), 25.0, 10.0);
}

#[test]
fn exact_estimates_quintic_underdamped() {
    check_exact(quintic(), 16.0, 4.0);
}

#[test]
fn exact_estimates_sinusoid_overdamped() {
    check_exact(sinusoid(), 4.0, 5.0);
}

/// A 20 % mass error (masses and inertias of both links 20 % heavier in the
/// plant than in the model) leaves a tracking error that does not decay to
/// zero, bounded by the gains. Printed by `--example computed_torque`.
#[test]
fn twenty_percent_mass_error_leaves_a_residual() {
    let model = TwoLinkArm::default();
    let plant = TwoLinkArm::new(mass_error(model.params(), 0.2).unwrap()).unwrap();
    let traj = sinusoid();
    let r0 = traj.eval(0.0);
    let x0 = Vector4::new(r0.q[0], r0.q[1], r0.qd[0], r0.qd[1]);
    let tspan = colon(0.0, 0.01, 10.0).unwrap();
    let solver = DormandPrince45::new(RTOL, ATOL);
    let ctrl = ComputedTorque::new(model.clone(), 25.0, 10.0, traj).unwrap();
    let run = simulate_computed_torque(&solver, &plant, &ctrl, &x0, &tspan).unwrap();
    let (rms, max) = run.error_stats_after(0.0);
    // starts on the reference: an exact model would keep e = 0 (to ~1e-9)
    let exact = simulate_computed_torque(&solver, &model, &ctrl, &x0, &tspan).unwrap();
    assert!(exact.max_error() < 1e-8, "exact model: {}", exact.max_error());
    assert!(
        rms > 1e-3 && max > 1e-3,
        "mismatch should show: rms {rms}, max {max}"
    );
    assert!(max < 0.5, "and stay bounded with k1 = 25, k2 = 10: max {max}");
    // higher gains shrink it (the residual scales roughly like 1/k1)
    let stiff = ComputedTorque::new(model, 400.0, 40.0, sinusoid()).unwrap();
    let run2 = simulate_computed_torque(&solver, &plant, &stiff, &x0, &tspan).unwrap();
    assert!(
        run2.max_error() < 0.25 * max,
        "k1 = 400: {} vs {max}",
        run2.max_error()
    );
}

/// A sampled computed-torque controller (zero-order hold through the ode
/// crate's breakpoints): at 1 kHz it tracks almost like the continuous law,
/// at 20 Hz the hold visibly degrades tracking.
#[test]
fn sampled_controller_through_zero_order_hold() {
    use brunovsky_control::{simulate, simulate_sampled};
    let arm = TwoLinkArm::default();
    let traj = sinusoid();
    let r0 = traj.eval(0.0);
    let x0 = Vector4::new(r0.q[0], r0.q[1], r0.qd[0], r0.qd[1]);
    let ctrl = ComputedTorque::new(arm.clone(), 100.0, 20.0, traj).unwrap();
    let tspan = colon(0.0, 0.05, 2.0).unwrap();
    let solver = DormandPrince45::new(1e-8, 1e-10);
    let err = |x: &[Vector4<f64>]| {
        x.iter()
            .zip(&tspan)
            .map(|(x, &t)| (traj.eval(t).q - Vector2::new(x[0], x[1])).norm())
            .fold(0.0, f64::max)
    };
    let cont = simulate(&solver, &arm, &ctrl, &x0, &tspan).unwrap();
    let fast = simulate_sampled(&solver, &arm, &ctrl, &x0, &tspan, 1e-3).unwrap();
    let slow = simulate_sampled(&solver, &arm, &ctrl, &x0, &tspan, 0.05).unwrap();
    let (ec, ef, es) = (err(&cont.x), err(&fast.x), err(&slow.x));
    assert!(ec < 1e-6, "continuous, exact model: {ec:e}");
    assert!(ef < 1e-3 && ef > ec, "1 kHz hold: {ef:e}");
    assert!(es > 10.0 * ef, "20 Hz hold: {es:e} vs {ef:e}");
}
