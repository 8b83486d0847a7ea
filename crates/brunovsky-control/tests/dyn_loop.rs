//! The run-time-dimension closed loop (`DynLinearizingController`, `DynLinearizedLoop`,
//! `compare_with_linear_model_dyn`) against the fixed-size one, and the one simulator
//! `simulate_dyn` joining a system file's plant and a control law.

use brunovsky_control::{
    AffineDynamics, DynLinearizingController, DynTracking, FeedbackLinearizingController, SineOutput,
    compare_with_linear_model, compare_with_linear_model_dyn, simulate_dyn,
};
use brunovsky_lie::{ControlAffine, FeedbackLinearization};
use brunovsky_ode::{Dop853, DormandPrince45, Integrator, Rk4};
use brunovsky_plants::FlexibleJoint;
use nalgebra::SVector;

fn same_bits(what: &str, a: &[f64], b: &[f64]) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert_eq!(x.to_bits(), y.to_bits(), "{what}[{i}]: {x} vs {y}");
    }
}

/// The fixed-size and the run-time comparison of one loop agree bit for bit.
fn check_same<const N: usize, I: Integrator>(
    name: &str,
    sys: &ControlAffine,
    poles: [f64; N],
    x0: [f64; N],
    sine: Option<SineOutput>,
    integ: &I,
) {
    let h = &sys.outputs()[0];
    let lin = FeedbackLinearization::new(sys, h).unwrap();
    let k = brunovsky_control::chain_gains_real(&poles).unwrap();
    let fixed =
        FeedbackLinearizingController::<N>::new(&lin, SVector::from_column_slice(k.as_slice())).unwrap();
    let dynamic = DynLinearizingController::new(&lin, k.as_slice()).unwrap();
    let times: Vec<f64> = (0..=50).map(|i| i as f64 * 0.08).collect();
    let (a, b) = match &sine {
        None => (
            compare_with_linear_model(sys, &fixed, None, &SVector::from(x0), &times, integ).unwrap(),
            compare_with_linear_model_dyn(sys, &dynamic, None, &x0, &times, integ).unwrap(),
        ),
        Some(r) => (
            compare_with_linear_model(sys, &fixed, Some(r), &SVector::from(x0), &times, integ).unwrap(),
            compare_with_linear_model_dyn(sys, &dynamic, Some(r), &x0, &times, integ).unwrap(),
        ),
    };
    assert_eq!(a.t, b.t, "{name}: times");
    assert_eq!(a.stats_plant, b.stats_plant, "{name}: plant stats");
    assert_eq!(a.stats_model, b.stats_model, "{name}: model stats");
    for k in 0..a.t.len() {
        same_bits(&format!("{name} x row {k}"), a.x[k].as_slice(), b.x[k].as_slice());
        same_bits(
            &format!("{name} T(x) row {k}"),
            a.z_of_x[k].as_slice(),
            b.z_of_x[k].as_slice(),
        );
        same_bits(
            &format!("{name} z row {k}"),
            a.z_model[k].as_slice(),
            b.z_model[k].as_slice(),
        );
    }
    same_bits(&format!("{name} u"), &a.u, &b.u);
    same_bits(
        &format!("{name} deviations"),
        &[a.max_deviation, a.max_deviation_at, a.max_deviation_exact],
        &[b.max_deviation, b.max_deviation_at, b.max_deviation_exact],
    );
    same_bits(
        &format!("{name} gains"),
        fixed.gains().as_slice(),
        dynamic.gains().as_slice(),
    );
    same_bits(
        &format!("{name} A_cl"),
        fixed.closed_loop_matrix().as_slice(),
        dynamic.closed_loop_matrix().as_slice(),
    );
}

fn pendulum() -> ControlAffine {
    brunovsky_plants::load_system(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../systems/pendulum.toml"
    ))
    .unwrap()
}

#[test]
fn dyn_comparison_is_bit_identical_to_the_fixed_one() {
    let fj = FlexibleJoint::default().control_affine();
    let x0 = [0.3, -0.2, 0.1, 0.0];
    let poles = [-1.0, -2.0, -3.0, -4.0];
    check_same(
        "fj dp45",
        &fj,
        poles,
        x0,
        None,
        &DormandPrince45::new(1e-9, 1e-11),
    );
    check_same("fj ode45", &fj, poles, x0, None, &DormandPrince45::ode45());
    check_same("fj dop853", &fj, poles, x0, None, &Dop853::new(1e-11, 1e-12));
    check_same("fj rk4", &fj, poles, x0, None, &Rk4::new(0.01));
    let pend = pendulum();
    check_same(
        "pendulum dp45",
        &pend,
        [-2.0, -3.0],
        [0.4, 0.1],
        None,
        &DormandPrince45::new(1e-8, 1e-10),
    );
}

#[test]
fn dyn_tracking_is_bit_identical_to_the_fixed_one() {
    let fj = FlexibleJoint::default().control_affine();
    let sine = SineOutput {
        offset: 0.1,
        amplitude: 0.2,
        omega: 1.5,
        phase: 0.3,
    };
    check_same(
        "fj tracking",
        &fj,
        [-2.0, -2.5, -3.0, -3.5],
        [0.0, 0.1, 0.0, 0.0],
        Some(sine),
        &DormandPrince45::new(1e-9, 1e-11),
    );
}

/// The simulator joining the system file's plant (`AffineDynamics`) and a law follows the
/// fused closed loop: they compute the same field with different roundings, so the two
/// trajectories differ by the integration error only (tolerances 1e-11 / 1e-13 over 4 s of a
/// stable loop: far below 1e-7), and the tracking error of `DynTracking` decays as
/// $e^{(A_c + B_c k^T) t} e_0$.
#[test]
fn simulate_dyn_follows_the_fused_loop_and_the_linear_model() {
    let fj = FlexibleJoint::default().control_affine();
    let h = &fj.outputs()[0];
    let ctrl = DynLinearizingController::with_poles(&fj, h, &[-1.0, -2.0, -3.0, -4.0]).unwrap();
    let x0 = [0.3, -0.2, 0.1, 0.0];
    let times: Vec<f64> = (0..=40).map(|i| i as f64 * 0.1).collect();
    let integ = DormandPrince45::new(1e-11, 1e-13);
    let fused = compare_with_linear_model_dyn(&fj, &ctrl, None, &x0, &times, &integ).unwrap();
    let mut plant = AffineDynamics::new(&fj).unwrap();
    let mut law = ctrl.clone();
    let run = simulate_dyn(&integ, &mut plant, &mut law, &x0, &times).unwrap();
    assert_eq!(run.x.len(), times.len());
    for (k, (a, b)) in run.x.iter().zip(&fused.x).enumerate() {
        assert!((a - b).amax() < 1e-7, "row {k}: {a} vs {b}");
        assert!((run.u[k][0] - fused.u[k]).abs() < 1e-6, "u row {k}");
    }
    assert!(fused.max_deviation_exact < 1e-7, "{}", fused.max_deviation_exact);
    // tracking through the law trait
    let sine = SineOutput {
        offset: 0.0,
        amplitude: 0.1,
        omega: 1.0,
        phase: 0.0,
    };
    let mut track = DynTracking::new(&ctrl, &sine);
    let run = simulate_dyn(&integ, &mut plant, &mut track, &x0, &times).unwrap();
    let a = ctrl.closed_loop_matrix();
    let mut yd = vec![0.0; 4];
    let e = |x: &nalgebra::DVector<f64>, t: f64, yd: &mut Vec<f64>| {
        brunovsky_control::DynOutputReference::eval_into(&sine, t, yd);
        ctrl.transform(x.as_slice()) - nalgebra::DVector::from_column_slice(yd)
    };
    let e0 = e(&run.x[0], 0.0, &mut yd);
    for (t, x) in run.t.iter().zip(&run.x) {
        let want = (&a * *t).exp() * &e0;
        let got = e(x, *t, &mut yd);
        assert!((got - want).amax() < 1e-7, "t = {t}");
    }
    // a wrong-length start is a typed error
    let err = simulate_dyn(&integ, &mut plant, &mut law, &[0.0; 3], &times).unwrap_err();
    assert!(err.to_string().contains('4'), "{err}");
}

#[test]
fn dyn_controller_inputs_are_validated_with_typed_errors() {
    use brunovsky_control::{ControlError, DynLinearizedLoop};
    let fj = FlexibleJoint::default().control_affine();
    let lin = FeedbackLinearization::new(&fj, &fj.outputs()[0]).unwrap();
    let e = DynLinearizingController::new(&lin, &[-1.0, -2.0, -3.0]).unwrap_err();
    assert!(matches!(e, ControlError::Shape { .. }), "{e}");
    let e = DynLinearizingController::new(&lin, &[-1.0, f64::NAN, -3.0, -4.0]).unwrap_err();
    assert!(matches!(e, ControlError::InvalidParameter { .. }), "{e}");
    let e = DynLinearizingController::with_poles(&fj, &fj.outputs()[0], &[-1.0, -2.0]).unwrap_err();
    assert!(matches!(e, ControlError::PoleCount { n: 4, got: 2 }), "{e}");
    // a plant with another number of states cannot close this controller's loop
    let ctrl = DynLinearizingController::new(&lin, &[-24.0, -50.0, -35.0, -10.0]).unwrap();
    let e = DynLinearizedLoop::new(&pendulum(), &ctrl, None)
        .err()
        .expect("a shape error");
    assert!(matches!(e, ControlError::Shape { .. }), "{e}");
    let e =
        compare_with_linear_model_dyn(&fj, &ctrl, None, &[0.0; 3], &[0.0, 1.0], &Rk4::new(0.1)).unwrap_err();
    assert!(matches!(e, ControlError::Shape { .. }), "{e}");
}

#[test]
fn the_comparison_ends_before_beta_changes_sign() {
    // x1' = x2, x2' = x1 u, h = x1: beta = 1/x1. With poles (-1, -3) from (0.5, -3),
    // x1 = 1.25 e^{-3t} - 0.75 e^{-t} crosses zero at ln(5/3)/2, where x1 u stays finite
    let s = |n: &str| brunovsky_sym::Symbol::new(n);
    let sys = ControlAffine::new(
        "x1'' = x1 u",
        vec![s("x1"), s("x2")],
        vec![s("u")],
        vec![brunovsky_sym::Expr::sym("x2"), brunovsky_sym::Expr::zero()],
        vec![vec![brunovsky_sym::Expr::zero(), brunovsky_sym::Expr::sym("x1")]],
        vec![brunovsky_sym::Expr::sym("x1")],
        Default::default(),
    )
    .unwrap();
    let ctrl = DynLinearizingController::with_poles(&sys, &sys.outputs()[0], &[-1.0, -3.0]).unwrap();
    let times: Vec<f64> = (0..=100).map(|i| 0.01 * f64::from(i)).collect();
    let cmp = compare_with_linear_model_dyn(
        &sys,
        &ctrl,
        None,
        &[0.5, -3.0],
        &times,
        &DormandPrince45::new(1e-10, 1e-12),
    )
    .unwrap();
    let t_star = (5.0f64 / 3.0).ln() / 2.0;
    let (ta, tb) = cmp.singular_crossing.expect("the crossing of x1 = 0 is reported");
    assert!(ta < t_star && t_star < tb, "{ta} < {t_star} < {tb}");
    assert_eq!(cmp.t.last(), Some(&ta));
    assert_eq!(
        (cmp.x.len(), cmp.z_model.len(), cmp.u.len()),
        (cmp.t.len(), cmp.t.len(), cmp.t.len())
    );
    // the fixed-size comparison ends at the same output time
    let fixed =
        FeedbackLinearizingController::<2>::with_poles(&sys, &sys.outputs()[0], &[-1.0, -3.0]).unwrap();
    let f = compare_with_linear_model(
        &sys,
        &fixed,
        None,
        &SVector::<f64, 2>::new(0.5, -3.0),
        &times,
        &DormandPrince45::new(1e-10, 1e-12),
    )
    .unwrap();
    assert_eq!(f.singular_crossing, Some((ta, tb)));
    assert_eq!(
        (f.t.len(), f.z_model.len(), f.u.len()),
        (cmp.t.len(), cmp.t.len(), cmp.t.len())
    );
    // from a start where the chain stays positive there is no crossing
    let cmp = compare_with_linear_model_dyn(
        &sys,
        &ctrl,
        None,
        &[0.5, 0.0],
        &times,
        &DormandPrince45::new(1e-10, 1e-12),
    )
    .unwrap();
    assert_eq!(cmp.singular_crossing, None);
    assert_eq!(cmp.t.len(), times.len());
}
