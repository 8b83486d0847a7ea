//! Input-output linearization with relative degree below n: the pendulum with
//! output x2 (r = 1, the slides' v = y_d - y) and a 3-state system with r = 2
//! whose zero dynamics are stable or unstable.

use std::collections::BTreeMap;

use brunovsky_control::ConstantOutput;
use brunovsky_control::ControlError;
use brunovsky_control::Stability;
use brunovsky_control::{IoLinearizingController, simulate_io};
use brunovsky_lie::ControlAffine;
use brunovsky_ode::{Dop853, colon};
use brunovsky_plants::Pendulum;
use brunovsky_sym::{Expr, Symbol, parse};
use nalgebra::{SVector, Vector1, Vector2, Vector3};

/// x1' = x2, x2' = -sin x1 + x3^2 + (1 + x3^2) u, x3' = c x3 + x1 x2, y = x1.
/// r = 2 (L_g L_f h = 1 + x3^2); zero dynamics on x1 = x2 = 0: eta' = c eta.
fn three_state(c: f64) -> ControlAffine {
    let p = |s: &str| parse(s).unwrap();
    ControlAffine::new(
        "r = 2 example",
        vec![Symbol::new("x1"), Symbol::new("x2"), Symbol::new("x3")],
        vec![Symbol::new("u")],
        vec![p("x2"), p("-sin(x1) + x3^2"), p("c*x3 + x1*x2")],
        vec![vec![p("0"), p("1 + x3^2"), p("0")]],
        vec![p("x1")],
        BTreeMap::from([(Symbol::new("c"), Some(c))]),
    )
    .unwrap()
}

#[test]
fn pendulum_velocity_output_converges_as_exp_minus_t() {
    // y = x2 = theta', r = 1, L_g h = 1/(m l^2); v = y_d - y (pole -1, k = -1)
    let sys = Pendulum::default().control_affine();
    let h = Expr::sym("x2");
    let ctrl = IoLinearizingController::<2, 1>::with_poles(&sys, &h, &[-1.0], &[0.0, 0.0]).unwrap();
    assert_eq!(ctrl.relative_degree().r, 1);
    assert_eq!(ctrl.gains().as_slice(), &[-1.0]);
    let yd = ConstantOutput { y: 0.8 };
    let times = colon(0.0, 0.05, 8.0).unwrap();
    let x0 = Vector2::new(0.3, -0.5);
    let run = simulate_io(&sys, &ctrl, Some(&yd), &x0, &times, &Dop853::new(1e-12, 1e-12)).unwrap();
    let e0 = x0[1] - yd.y;
    let worst = run
        .t
        .iter()
        .zip(&run.y)
        .map(|(t, y)| (y - yd.y - e0 * (-t).exp()).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "max |y - y_d - e0 e^-t| = {worst:e}");
    // the slides' law: with k = -1 and constant y_d, v = y_d - y, so u = (m l^2) (v - L_f h)
    let x = Vector2::new(0.7, 0.1);
    let lf_h = -9.81 * 0.7f64.sin() - 0.5 * 0.1;
    let expect = (yd.y - x[1]) - lf_h;
    assert!((ctrl.tracking_control(&x, &Vector1::new(yd.y), 0.0) - expect).abs() < 1e-12);
    // the angle is the zero dynamics: theta' = 0 on y = 0, a marginal (inconclusive) equilibrium
    let zd = ctrl.zero_dynamics().expect("r < n");
    assert_eq!(zd.eta_states, vec![Symbol::new("x1")]);
    let eq = ctrl.zero_dynamics_stability(&[0.0]).unwrap();
    assert_eq!(eq.stability, Stability::Inconclusive);
    assert_eq!(eq.eigenvalues.len(), 1);
    assert_eq!(eq.eigenvalues[0].re, 0.0);
}

#[test]
fn relative_degree_two_tracks_with_the_closed_form_error() {
    // poles -1, -2: e(t) = (2 e0 + e0') e^{-t} - (e0 + e0') e^{-2t}
    let sys = three_state(-1.0);
    let h = Expr::sym("x1");
    let ctrl = IoLinearizingController::<3, 2>::with_poles(&sys, &h, &[-1.0, -2.0], &[0.0; 3]).unwrap();
    assert_eq!(ctrl.gains().as_slice(), &[-2.0, -3.0]);
    let yd = ConstantOutput { y: 0.5 };
    let x0 = Vector3::new(1.2, -0.4, 0.3);
    let (e0, e0d) = (x0[0] - yd.y, x0[1]);
    let times = colon(0.0, 0.05, 10.0).unwrap();
    let run = simulate_io(&sys, &ctrl, Some(&yd), &x0, &times, &Dop853::new(1e-12, 1e-12)).unwrap();
    let exact = |t: f64| (2.0 * e0 + e0d) * (-t).exp() - (e0 + e0d) * (-2.0 * t).exp();
    let worst = run
        .t
        .iter()
        .zip(&run.y)
        .map(|(t, y)| (y - yd.y - exact(*t)).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "max |e - e_exact| = {worst:e}");
    // after the fast mode dies, the error decays as e^{-t}: ratio over 1 s is e^{-1}
    let (i5, i6) = (100, 120);
    let ratio = (run.y[i6] - yd.y) / (run.y[i5] - yd.y);
    assert!((ratio - (-1.0f64).exp()).abs() < 1e-3, "ratio {ratio}");
}

#[test]
fn zero_dynamics_stable_and_unstable() {
    let h = Expr::sym("x1");
    for (c, verdict) in [(-1.0, Stability::ExponentiallyStable), (1.0, Stability::Unstable)] {
        let sys = three_state(c);
        let ctrl = IoLinearizingController::<3, 2>::with_poles(&sys, &h, &[-1.0, -2.0], &[0.0; 3]).unwrap();
        let zd = ctrl.zero_dynamics().unwrap();
        assert_eq!(zd.eta_states, vec![Symbol::new("x3")]);
        let eq = ctrl.zero_dynamics_stability(&[0.0]).unwrap();
        assert_eq!(eq.stability, verdict, "c = {c}");
        assert!((eq.eigenvalues[0].re - c).abs() < 1e-14);
        // simulation: y -> 0 either way, the internal state decays or grows like e^{c t}
        let x0 = Vector3::new(0.5, 0.0, 0.1);
        let times = colon(0.0, 0.1, 5.0).unwrap();
        let run = simulate_io(&sys, &ctrl, None, &x0, &times, &Dop853::new(1e-12, 1e-12)).unwrap();
        let last = run.x.last().unwrap();
        assert!(
            run.y.last().unwrap().abs() < 0.05,
            "y(5) = {}",
            run.y.last().unwrap()
        );
        if c < 0.0 {
            assert!(last[2].abs() < 0.01, "stable zero dynamics: x3(5) = {}", last[2]);
        } else {
            assert!(last[2].abs() > 1.0, "unstable zero dynamics: x3(5) = {}", last[2]);
        }
    }
}

#[test]
fn wrong_relative_degree_is_a_typed_error() {
    let sys = three_state(-1.0);
    let err =
        IoLinearizingController::<3, 1>::with_poles(&sys, &Expr::sym("x1"), &[-1.0], &[0.0; 3]).unwrap_err();
    assert!(matches!(err, ControlError::Shape { .. }), "{err}");
    let err = IoLinearizingController::<3, 2>::new(
        &sys,
        &Expr::sym("x1"),
        SVector::from([f64::NAN, 1.0]),
        &[0.0; 3],
    )
    .unwrap_err();
    assert!(matches!(err, ControlError::InvalidParameter { .. }), "{err}");
}
