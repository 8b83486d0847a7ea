//! Bad input to the feedback-linearization tools gives typed errors, never a panic.

use std::collections::BTreeMap;

use brunovsky_control::ControlError;
use brunovsky_control::{FeedbackLinearizingController, LinearizedLoop};
use brunovsky_lie::{ControlAffine, LieError};
use brunovsky_ode::{Dop853, Integrator, OdeError};
use brunovsky_plants::{FlexibleJoint, Pendulum};
use brunovsky_sym::{Expr, Symbol, parse};
use nalgebra::Vector2;

#[test]
fn relative_degree_below_n_is_refused() {
    // pendulum with y = x2 has r = 1 < n = 2: full-state linearization does not apply
    let sys = Pendulum::default().control_affine();
    let err =
        FeedbackLinearizingController::<2>::with_poles(&sys, &Expr::sym("x2"), &[-1.0, -2.0]).unwrap_err();
    assert!(
        matches!(
            err,
            ControlError::Lie(LieError::RelativeDegreeBelowN { r: 1, n: 2, .. })
        ),
        "{err}"
    );
}

#[test]
fn wrong_dimension_and_pole_count() {
    let sys = FlexibleJoint::default().control_affine();
    let err = FeedbackLinearizingController::<3>::with_poles(&sys, &sys.outputs()[0], &[-1.0, -2.0, -3.0])
        .unwrap_err();
    assert!(matches!(err, ControlError::Shape { .. }), "{err}");
    let err = FeedbackLinearizingController::<4>::with_poles(&sys, &sys.outputs()[0], &[-1.0]).unwrap_err();
    assert!(matches!(err, ControlError::PoleCount { n: 4, got: 1 }), "{err}");
    let err = FeedbackLinearizingController::<4>::with_poles(
        &sys,
        &sys.outputs()[0],
        &[-1.0, -2.0, f64::NAN, -4.0],
    )
    .unwrap_err();
    assert!(matches!(err, ControlError::NonFinitePole { .. }), "{err}");
}

#[test]
fn a_vanishing_decoupling_coefficient_stops_the_simulation_with_a_typed_error() {
    // x1' = x2, x2' = x1 u, y = x1: L_g L_f h = x1, beta = 1/x1 is infinite on x1 = 0
    let p = |s: &str| parse(s).unwrap();
    let sys = ControlAffine::new(
        "singular",
        vec![Symbol::new("x1"), Symbol::new("x2")],
        vec![Symbol::new("u")],
        vec![p("x2"), p("0")],
        vec![vec![p("0"), p("x1")]],
        vec![p("x1")],
        BTreeMap::new(),
    )
    .unwrap();
    let ctrl =
        FeedbackLinearizingController::<2>::with_poles(&sys, &sys.outputs()[0], &[-1.0, -2.0]).unwrap();
    let mut lp = LinearizedLoop::new(&sys, &ctrl, None).unwrap();
    let err = Dop853::default()
        .solve(&mut lp, 0.0, &Vector2::new(0.0, 1.0), 1.0)
        .unwrap_err();
    assert!(matches!(err, OdeError::NonFinite { .. }), "{err}");
    let err: ControlError = err.into();
    assert!(err.to_string().contains("non-finite"), "{err}");
}
