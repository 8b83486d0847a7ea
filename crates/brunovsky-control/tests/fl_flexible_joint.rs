//! The homework's flexible-joint arm under the feedback-linearizing controller
//! (default parameters, y = x2, poles -1..-4, x0 = (pi/6, pi/3, 1, 2)).

use std::f64::consts::PI;

use brunovsky_control::{
    FeedbackLinearizingController, LinearizedLoop, SineOutput, compare_with_linear_model,
};
use brunovsky_ode::{Dop853, Integrator, colon};
use brunovsky_plants::FlexibleJoint;
use nalgebra::Vector4;

const POLES: [f64; 4] = [-1.0, -2.0, -3.0, -4.0];
/// The tolerance of the integrator for the 1e-6 check: DOP853, rtol = atol = 1e-12.
const TOL: f64 = 1e-12;

fn x0() -> Vector4<f64> {
    Vector4::new(PI / 6.0, PI / 3.0, 1.0, 2.0)
}

#[test]
fn gains_follow_the_project_convention() {
    let sys = FlexibleJoint::default().control_affine();
    let ctrl = FeedbackLinearizingController::<4>::with_poles(&sys, &sys.outputs()[0], &POLES).unwrap();
    assert_eq!(ctrl.gains().as_slice(), &[-24.0, -50.0, -35.0, -10.0]);
    let a = ctrl.closed_loop_matrix();
    let mut eig: Vec<f64> = a.complex_eigenvalues().iter().map(|l| l.re).collect();
    eig.sort_by(f64::total_cmp);
    for (e, p) in eig.iter().zip([-4.0, -3.0, -2.0, -1.0]) {
        assert!((e - p).abs() < 1e-8, "{eig:?}");
    }
}

/// Complex-conjugate poles: -1 +- 2i, -3, -4 give (s^2 + 2 s + 5)(s^2 + 7 s + 12)
/// = s^4 + 9 s^3 + 31 s^2 + 59 s + 60, so k = (-60, -59, -31, -9) exactly; the closed loop has
/// those eigenvalues (to the eigen-solver's rounding), in both the fixed-size and the run-time
/// controller. An unpaired complex pole is an error naming it.
#[test]
fn complex_conjugate_poles_are_placed() {
    use brunovsky_control::{Complex64, DynLinearizingController};
    let sys = FlexibleJoint::default().control_affine();
    let poles = [
        Complex64::new(-1.0, 2.0),
        Complex64::new(-1.0, -2.0),
        Complex64::new(-3.0, 0.0),
        Complex64::new(-4.0, 0.0),
    ];
    let ctrl = FeedbackLinearizingController::<4>::with_poles(&sys, &sys.outputs()[0], &poles).unwrap();
    assert_eq!(ctrl.gains().as_slice(), &[-60.0, -59.0, -31.0, -9.0]);
    let mut eig: Vec<Complex64> = ctrl
        .closed_loop_matrix()
        .complex_eigenvalues()
        .iter()
        .copied()
        .collect();
    for p in poles {
        let (i, d) = eig
            .iter()
            .enumerate()
            .map(|(i, e)| (i, (e - p).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        assert!(d < 1e-8, "{p} not among the eigenvalues: {eig:?}");
        eig.remove(i);
    }
    let dynamic = DynLinearizingController::with_poles(&sys, &sys.outputs()[0], &poles).unwrap();
    assert_eq!(dynamic.gains().as_slice(), ctrl.gains().as_slice());
    let unpaired = [poles[0], poles[0], poles[2], poles[3]];
    assert!(
        FeedbackLinearizingController::<4>::with_poles(&sys, &sys.outputs()[0], &unpaired)
            .is_err_and(|e| e.to_string().contains("conjugate"))
    );
}

#[test]
fn nonlinear_loop_matches_the_linear_model_to_1e_6() {
    let sys = FlexibleJoint::default().control_affine();
    let ctrl = FeedbackLinearizingController::<4>::with_poles(&sys, &sys.outputs()[0], &POLES).unwrap();
    let times = colon(0.0, 0.01, 10.0).unwrap();
    let cmp = compare_with_linear_model(&sys, &ctrl, None, &x0(), &times, &Dop853::new(TOL, TOL)).unwrap();
    assert_eq!(cmp.t.len(), 1001);
    assert!(
        cmp.max_deviation < 1e-6,
        "max |T(x) - z| = {:e} at t = {}",
        cmp.max_deviation,
        cmp.max_deviation_at
    );
    assert!(
        cmp.max_deviation_exact < 1e-6,
        "against e^(A t) z0: {:e}",
        cmp.max_deviation_exact
    );
    println!(
        "DOP853 rtol = atol = {TOL:e}: max |T(x) - z| = {:e} at t = {} (vs e^(A t) z0: {:e})",
        cmp.max_deviation, cmp.max_deviation_at, cmp.max_deviation_exact
    );
    // the check is not vacuous: z moves by O(1..100) over the run
    let spread = cmp.z_model.iter().map(|z| z.amax()).fold(0.0, f64::max);
    assert!(spread > 1.0, "{spread}");
    // and it can fail: a wrong gain in the model would show (compare against k's own model with poles -1..-4
    // while the loop runs with a slightly different gain)
    let other =
        FeedbackLinearizingController::<4>::with_poles(&sys, &sys.outputs()[0], &[-1.0, -2.0, -3.0, -4.1])
            .unwrap();
    let mut lp = LinearizedLoop::new(&sys, &other, None).unwrap();
    let sol = Dop853::new(TOL, TOL).solve_at(&mut lp, &times, &x0()).unwrap();
    let worst = sol
        .y
        .iter()
        .zip(&cmp.z_model)
        .map(|(x, z)| (ctrl.transform(x) - z).amax())
        .fold(0.0, f64::max);
    assert!(worst > 1e-3, "a different pole must be visible: {worst:e}");
}

#[test]
fn closed_loop_converges_to_the_origin_of_z() {
    // z -> 0 means y = q2 -> 0 and every derivative -> 0; in x that is T^-1(0) =
    // (N m g d / K, 0, 0, 0): the motor angle that holds the link against gravity.
    let arm = FlexibleJoint::default();
    let p = arm.params().clone();
    let sys = arm.control_affine();
    let ctrl = FeedbackLinearizingController::<4>::with_poles(&sys, &sys.outputs()[0], &POLES).unwrap();
    let mut lp = LinearizedLoop::new(&sys, &ctrl, None).unwrap();
    let sol = Dop853::new(1e-10, 1e-10)
        .solve(&mut lp, 0.0, &x0(), 20.0)
        .unwrap();
    let (_, x_end) = sol.last().unwrap();
    let z_end = ctrl.transform(x_end);
    // slowest mode e^{-t} (times a polynomial): |z(20)| ~ 1e-6 z0-scale
    assert!(z_end.amax() < 1e-5, "z(20) = {z_end:?}");
    let x_star = Vector4::new(p.n * p.m * p.g * p.d / p.k, 0.0, 0.0, 0.0);
    assert!(
        (x_end - x_star).amax() < 1e-5,
        "x(20) = {x_end:?}, expected {x_star:?}"
    );
    // and T(x*) = 0 exactly at the analytic point
    assert!(ctrl.transform(&x_star).amax() < 1e-12);
    // the control settles to the static torque that holds the link: -m g d cos(0) / N ... plus spring: u* = alpha(x*)
    let (xe, tau) = arm.equilibrium(0.0);
    assert!((xe - x_star).amax() < 1e-12);
    assert!(
        (ctrl.control(x_end) - tau).abs() < 1e-4,
        "u = {} vs {tau}",
        ctrl.control(x_end)
    );
}

#[test]
fn tracking_error_obeys_the_linear_error_model() {
    let sys = FlexibleJoint::default().control_affine();
    let ctrl = FeedbackLinearizingController::<4>::with_poles(&sys, &sys.outputs()[0], &POLES).unwrap();
    let yd = SineOutput {
        offset: 0.2,
        amplitude: 0.5,
        omega: 1.0,
        phase: 0.0,
    };
    let times = colon(0.0, 0.01, 10.0).unwrap();
    let cmp =
        compare_with_linear_model(&sys, &ctrl, Some(&yd), &x0(), &times, &Dop853::new(TOL, TOL)).unwrap();
    assert!(
        cmp.max_deviation < 1e-6,
        "tracking: max |e(x) - e_model| = {:e}",
        cmp.max_deviation
    );
    // the output follows y_d: after 10 s the error is ~ e^{-10}
    let (t, x) = (cmp.t[1000], cmp.x[1000]);
    assert!(
        (x[1] - yd.derivative(0, t)).abs() < 1e-2,
        "y = {} vs y_d = {}",
        x[1],
        yd.derivative(0, t)
    );
}
