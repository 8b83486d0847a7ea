//! The controllers' laws on native code: `FeedbackLinearizingController::control` and
//! `tracking_control` equal their programs on the interpreter bit for bit (same instructions),
//! and the input-output linearizing controller and its closed loop `IoLoop` (now one native
//! program per right-hand side) agree with the parts they are made of: $u = a + b\,(k^\top \xi + w)$
//! from `evaluate`, and $f + g u$ from the compiled plant.
//!
//! Tolerance of the composed checks $10^{-12}(1 + |v|)$: the fused programs evaluate the same
//! expressions with shared subexpressions and sums in another order, a few dozen roundings of
//! $\epsilon = 2.2\cdot 10^{-16}$ on values of the size of the output (states away from the
//! singular sets).

use brunovsky_control::{
    AffineDynamics, FeedbackLinearizingController, IoLinearizingController, IoLoop, OutputReference,
    SineOutput,
};
use brunovsky_ode::Rhs;
use brunovsky_plants::{FlexibleJoint, Pendulum};
use brunovsky_sym::zero::SplitMix64;
use brunovsky_sym::{Backend, Expr, FastProgram};
use nalgebra::{Vector1, Vector2, Vector4};

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

#[test]
fn controller_laws_native_equal_the_interpreter_bit_for_bit() {
    let sys = FlexibleJoint::default().control_affine();
    let ctrl =
        FeedbackLinearizingController::<4>::with_poles(&sys, &sys.outputs()[0], &[-1.0, -2.0, -3.0, -4.0])
            .unwrap();
    assert_eq!(ctrl.backend(), Backend::Native);
    let reg = FastProgram::interpreted(ctrl.law_program().clone());
    let track = FastProgram::interpreted(ctrl.tracking_law_program().clone());
    assert_eq!((reg.program().n_inputs(), track.program().n_inputs()), (4, 5));
    let mut r = SplitMix64::new(0x15_2001);
    for _ in 0..500 {
        let x = Vector4::from_fn(|_, _| r.uniform(-2.0, 2.0));
        let (yd, ydn) = (
            Vector4::from_fn(|_, _| r.uniform(-1.0, 1.0)),
            r.uniform(-1.0, 1.0),
        );
        let mut want = [0.0];
        reg.call(x.as_slice(), &mut want);
        assert!(same(want[0], ctrl.control(&x)), "u at {x:?}");
        let w = ydn - ctrl.gains().dot(&yd);
        track.call(&[x[0], x[1], x[2], x[3], w], &mut want);
        assert!(
            same(want[0], ctrl.tracking_control(&x, &yd, ydn)),
            "tracking u at {x:?}"
        );
    }
}

#[test]
fn io_controller_and_loop_are_native_and_agree_with_their_parts() {
    let sys = Pendulum::default().control_affine();
    let h = Expr::sym("x2");
    let ctrl = IoLinearizingController::<2, 1>::with_poles(&sys, &h, &[-1.0], &[0.0, 0.0]).unwrap();
    assert_eq!(ctrl.backend(), Backend::Native);
    let yd = SineOutput {
        offset: 0.2,
        amplitude: 0.5,
        omega: 1.5,
        phase: 0.3,
    };
    let mut regulate = IoLoop::new(&sys, &ctrl, None).unwrap();
    let mut track = IoLoop::new(&sys, &ctrl, Some(&yd)).unwrap();
    assert_eq!(
        (regulate.backend(), track.backend()),
        (Backend::Native, Backend::Native)
    );
    let mut plant = AffineDynamics::new(&sys).unwrap();
    let k = ctrl.gains()[0];
    let mut r = SplitMix64::new(0x15_2002);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + a.abs());
    for _ in 0..300 {
        let x = Vector2::new(r.uniform(-3.0, 3.0), r.uniform(-3.0, 3.0));
        let t = r.uniform(0.0, 10.0);
        let (xi, a, b) = ctrl.evaluate(&x);
        let u = ctrl.control(&x);
        assert!(
            close(a + b * k * xi[0], u),
            "u at {x:?}: {} vs {u}",
            a + b * k * xi[0]
        );
        let (y, ydr) = <SineOutput as OutputReference<1>>::eval(&yd, t);
        let ut = ctrl.tracking_control(&x, &y, ydr);
        let want = a + b * (ydr + k * (xi[0] - y[0]));
        assert!(close(want, ut), "tracking u at {x:?}: {want} vs {ut}");
        for (lp, u) in [(&mut regulate, u), (&mut track, ut)] {
            let mut want = Vector2::zeros();
            plant.eval(x.as_slice(), &[u], want.as_mut_slice());
            let got = lp.eval(t, &x);
            assert!(
                close(want[0], got[0]) && close(want[1], got[1]),
                "x' at t = {t}, x = {x:?}: {want:?} vs {got:?}"
            );
        }
    }
    // the loop's control is the controller's
    assert_eq!(track.control(1.0, &Vector2::new(0.1, 0.2)), {
        let (y, ydr) = <SineOutput as OutputReference<1>>::eval(&yd, 1.0);
        ctrl.tracking_control(&Vector2::new(0.1, 0.2), &Vector1::new(y[0]), ydr)
    });
}
