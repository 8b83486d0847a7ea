//! The compiled controller puts the flexible joint in the closed-loop Brunovsky
//! form pointwise: dT/dx (f(x) + g(x) u(x)) = (A_c + B_c k^T) T(x) at random x,
//! without any integration (proptest, seeded by proptest's default config).

use std::sync::OnceLock;

use brunovsky_control::cancelling_control;
use brunovsky_control::{AffineDynamics, FeedbackLinearizingController};
use brunovsky_lie::ControlAffine;
use brunovsky_plants::{FlexibleJoint, Quadratic};
use nalgebra::{Matrix4, Vector1, Vector4};
use proptest::prelude::*;

fn fixture() -> &'static (ControlAffine, FeedbackLinearizingController<4>) {
    static FIXTURE: OnceLock<(ControlAffine, FeedbackLinearizingController<4>)> = OnceLock::new();
    FIXTURE.get_or_init(|| {
        let sys = FlexibleJoint::default().control_affine();
        let ctrl = FeedbackLinearizingController::<4>::with_poles(
            &sys,
            &sys.outputs()[0],
            &[-1.0, -2.0, -3.0, -4.0],
        )
        .unwrap();
        (sys, ctrl)
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, rng_seed: proptest::test_runner::RngSeed::Fixed(0xf10de5), failure_persistence: None, ..ProptestConfig::default() })]
    #[test]
    fn closed_loop_field_is_the_companion_system(
        q1 in -3.2f64..3.2, q2 in -3.2f64..3.2, w1 in -3.0f64..3.0, w2 in -3.0f64..3.0,
    ) {
        // derived once (the symbolic derivation dominates the cost), shared by all cases
        let (sys, ctrl) = fixture();
        let mut plant = AffineDynamics::new(sys).unwrap();
        let x = Vector4::new(q1, q2, w1, w2);
        let u = ctrl.control(&x);
        let mut xdot = Vector4::zeros();
        plant.eval(x.as_slice(), &[u], xdot.as_mut_slice());
        let mut jac = [0.0; 16];
        ctrl.tuple().jacobian(x.as_slice(), &mut jac);
        let lhs = Matrix4::from_row_slice(&jac) * xdot;
        let rhs = ctrl.closed_loop_matrix() * ctrl.transform(&x);
        // rounding of sums of terms of size |z| * |k| ~ 1e3: relative 1e-12 of the scale
        let scale = 1.0 + lhs.amax().max(rhs.amax());
        prop_assert!((lhs - rhs).amax() <= 1e-12 * scale, "x = {x:?}: {lhs:?} vs {rhs:?}");
    }
}

#[test]
fn the_slides_cancelling_feedback_is_the_n_equals_1_linearizing_controller() {
    // h = x, n = 1: alpha = -a x^2, beta = 1, pole -1 gives k = -1: u = -a x^2 - x
    for a in [1.0, -2.5, 0.3] {
        let plant = Quadratic::new(a).unwrap();
        let sys = plant.control_affine();
        let ctrl = FeedbackLinearizingController::<1>::with_poles(&sys, &sys.outputs()[0], &[-1.0]).unwrap();
        for x in [-2.0, -0.1, 0.0, 0.7, 3.0] {
            let u = ctrl.control(&Vector1::new(x));
            assert!(
                (u - cancelling_control(&plant, x)).abs() < 1e-12 * (1.0 + u.abs()),
                "a = {a}, x = {x}: {u}"
            );
        }
    }
}
