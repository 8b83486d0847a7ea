//! Pendulum, quadratic system and flexible joint: equilibria, energy,
//! escape time, parameter validation.

mod common;

use std::f64::consts::PI;

use brunovsky_plants::{
    ControlAffinePlant, FlexibleJoint, FlexibleJointParams, Pendulum, PendulumParams, PlantError, Quadratic,
};
use brunovsky_sym::Expr;
use nalgebra::{SVector, Vector2, Vector4};
use proptest::prelude::*;

/// The slides' equilibria (k pi, 0): f vanishes (numerically to rounding of
/// sin(k pi) ~ k * 1.2e-16 * g/l, symbolically exactly after binding).
#[test]
fn pendulum_equilibria_are_k_pi() {
    let p = Pendulum::default();
    for k in -4..=4 {
        let x = p.equilibrium(k);
        assert_eq!(x, Vector2::new(k as f64 * PI, 0.0));
        assert!(p.drift(&x).norm() < 1e-14, "k = {k}: f = {:?}", p.drift(&x));
        let a = p.linearization(&x);
        // s^2 + (b/m) s + (g/l) cos(k pi): stable for even k, saddle for odd k
        let det = a.determinant();
        if k % 2 == 0 {
            assert!(det > 0.0 && a.trace() < 0.0, "k = {k}");
            assert!(a.complex_eigenvalues().iter().all(|l| l.re < 0.0));
        } else {
            assert!(det < 0.0, "k = {k}");
            assert!(a.complex_eigenvalues().iter().any(|l| l.re > 0.0));
        }
    }
    // away from the equilibria f does not vanish
    assert!(p.drift(&Vector2::new(0.5, 0.0)).norm() > 1.0);
    assert!(p.drift(&Vector2::new(0.0, 0.1)).norm() > 0.01);
    // symbolically: f at (pi, 0) is exactly zero
    let s = Pendulum::symbolic();
    let f = s.drift(&s.equilibrium(1));
    assert!(f[0].is_exact_zero(), "{}", f[0]);
    assert!(f[1].is_exact_zero(), "{}", f[1]);
}

/// The slides' linearizations: A = [[0, 1], [-g/l, -b/m]] at 0 and [[0, 1], [g/l, -b/m]] at pi.
#[test]
fn pendulum_linearization_matches_the_slides() {
    let p = Pendulum::new(PendulumParams {
        m: 2.0,
        l: 0.5,
        g: 9.81,
        b: 0.3,
    })
    .unwrap();
    let a0 = p.linearization(&p.equilibrium(0));
    assert_eq!(a0, nalgebra::Matrix2::new(0.0, 1.0, -9.81 / 0.5, -0.3 / 2.0));
    let a1 = p.linearization(&p.equilibrium(1));
    assert!((a1 - nalgebra::Matrix2::new(0.0, 1.0, 9.81 / 0.5, -0.3 / 2.0)).norm() < 1e-14);
}

proptest! {
    #![proptest_config(common::config(64))]

    /// dE/dt along the pendulum's vector field = -b l^2 x2^2 + u x2 (which also
    /// pins the torque scaling u/(m l^2)).
    #[test]
    fn pendulum_energy_balance(m in 0.1..5.0f64, l in 0.1..3.0f64, b in 0.0..2.0f64, th in -PI..PI,
                               w in -3.0..3.0f64, u in -3.0..3.0f64) {
        let p = Pendulum::new(PendulumParams { m, l, g: 9.81, b }).unwrap();
        let x = Vector2::new(th, w);
        let xd = p.xdot(&x, u);
        let h = 1e-6;
        let de = (p.energy(&(x + xd * h)) - p.energy(&(x - xd * h))) / (2.0 * h);
        let expect = -b * l * l * w * w + u * w;
        prop_assert!((de - expect).abs() < 1e-6 * (1.0 + p.energy(&x).abs() * (1.0 + xd.norm())));
    }

    /// The open-loop solution x0/(1 - a x0 t) solves x' = a x^2 (RK4 to 1e-9
    /// before 0.8 t_escape), and the cancelling feedback gives x' = -x.
    #[test]
    fn quadratic_solution_and_escape(a in 0.2..3.0f64, x0 in 0.1..2.0f64, xn in -3.0..3.0f64) {
        let q = Quadratic::new(a).unwrap();
        let te = q.escape_time(x0).unwrap();
        prop_assert!((te - 1.0 / (a * x0)).abs() <= 1e-15 * te);
        let t = 0.8 * te;
        let exact = q.open_loop_solution(x0, t).unwrap();
        let h = te / 20_000.0;
        let x = common::rk4(|x| SVector::<f64, 1>::new(q.xdot(x[0], 0.0)), SVector::<f64, 1>::new(x0), h, t, |_| {});
        prop_assert!((x[0] - exact).abs() <= 1e-9 * exact.abs(), "{} vs {exact}", x[0]);
        let escaped = matches!(q.open_loop_solution(x0, te), Err(PlantError::FiniteEscape { .. }));
        prop_assert!(escaped, "no FiniteEscape at t_escape");
        prop_assert!(q.escape_time(-x0).is_none());
        prop_assert!(q.open_loop_solution(-x0, 100.0 * te).is_ok());
        let u = -a * xn * xn - xn;
        prop_assert!((q.xdot(xn, u) + xn).abs() <= 1e-12 * (1.0 + a * xn * xn));
    }

    /// The flexible joint's equilibria: x' = 0 at (N (q2 + m g d cos q2 / K), q2, 0, 0)
    /// with tau = -m g d cos q2 / N.
    #[test]
    fn flexible_joint_equilibria(q2 in -PI..PI, k in 1.0..50.0f64, n in 0.5..10.0f64) {
        let arm = FlexibleJoint::new(FlexibleJointParams { k, n, ..Default::default() }).unwrap();
        let (x, tau) = arm.equilibrium(q2);
        prop_assert!(arm.xdot(&x, tau).norm() < 1e-12 * (1.0 + x.norm()));
        prop_assert!(arm.xdot(&x, tau + 0.1).norm() > 1e-3);
    }
}

/// The flexible joint's f, g at a hand-computed point (defaults J = 1,
/// F = 0.5, K = 10, N = 2, m = 1, g = 9.81, d = 0.5).
#[test]
fn flexible_joint_hand_computed() {
    let arm = FlexibleJoint::default();
    let x = Vector4::new(1.0, 0.0, 2.0, -1.0);
    // spring: q2 - q1/N = -0.5
    // x3' = (-0.5*2 - 10/2*(-0.5))/1 = -1 + 2.5 = 1.5 (+ u)
    // x4' = (-0.5*(-1) - 10*(-0.5) - 1*9.81*0.5*cos 0)/1 = 0.5 + 5 - 4.905 = 0.595
    let xd = arm.xdot(&x, 3.0);
    let expect = Vector4::new(2.0, -1.0, 1.5 + 3.0, 0.595);
    assert!((xd - expect).norm() < 1e-14, "{xd:?}");
    assert_eq!(arm.input_matrix(&x).as_slice(), &[0.0, 0.0, 1.0, 0.0]);
}

#[test]
fn flexible_joint_parameters_are_validated() {
    type P = FlexibleJointParams;
    let d = P::default();
    let bad: Vec<(&str, P)> = vec![
        ("J1", P { j1: 0.0, ..d.clone() }),
        (
            "J2",
            P {
                j2: -1.0,
                ..d.clone()
            },
        ),
        (
            "F1",
            P {
                f1: -0.1,
                ..d.clone()
            },
        ),
        (
            "F2",
            P {
                f2: f64::NAN,
                ..d.clone()
            },
        ),
        ("K", P { k: 0.0, ..d.clone() }),
        ("N", P { n: -2.0, ..d.clone() }),
        (
            "m",
            P {
                m: f64::INFINITY,
                ..d.clone()
            },
        ),
        (
            "g",
            P {
                g: -9.81,
                ..d.clone()
            },
        ),
        ("d", P { d: -0.5, ..d.clone() }),
    ];
    for (name, p) in bad {
        match FlexibleJoint::new(p) {
            Err(PlantError::InvalidParameter {
                plant: "flexible joint",
                name: n,
                ..
            }) => assert_eq!(n, name),
            other => panic!("{name}: {other:?}"),
        }
    }
    // zero friction and zero gravity are physical
    assert!(
        FlexibleJoint::new(P {
            f1: 0.0,
            f2: 0.0,
            g: 0.0,
            d: 0.0,
            ..d
        })
        .is_ok()
    );
    assert!(
        Pendulum::new(PendulumParams {
            l: 0.0,
            ..Default::default()
        })
        .is_err()
    );
    assert!(
        Pendulum::new(PendulumParams {
            b: -1.0,
            ..Default::default()
        })
        .is_err()
    );
    assert!(
        Pendulum::new(PendulumParams {
            b: 0.0,
            ..Default::default()
        })
        .is_ok()
    );
    assert!(Quadratic::new(f64::NAN).is_err());
    assert!(Quadratic::new(-2.0).is_ok());
    let msg = FlexibleJoint::new(FlexibleJointParams {
        k: -1.0,
        ..Default::default()
    })
    .unwrap_err()
    .to_string();
    assert_eq!(
        msg,
        "flexible joint: parameter `K` = -1 is invalid: expected a finite number > 0"
    );
}

/// Parameters as expressions: K = 2 c gives formulas in c.
#[test]
fn expression_parameters() {
    let mut p = FlexibleJointParams::symbolic();
    p.k = Expr::int(2) * Expr::sym("c");
    let sys = FlexibleJoint::with_params(p).control_affine().unwrap();
    let names: Vec<&str> = sys.params().keys().map(|s| s.name()).collect();
    assert!(names.contains(&"c") && !names.contains(&"K"), "{names:?}");
    // a parameter expression using the input's name is rejected
    let mut p = FlexibleJointParams::symbolic();
    p.k = Expr::sym("u");
    assert!(matches!(
        FlexibleJoint::with_params(p).control_affine(),
        Err(PlantError::Lie(_))
    ));
}
