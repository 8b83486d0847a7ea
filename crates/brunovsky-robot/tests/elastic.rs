//! The elastic-joint law (Taylor-mode RNEA) checked independently:
//! - against the closed-form 1- and 2-joint flexible-joint system files of `flexible.rs`
//!   (standard and modified DH), whose `L_f^k h` and `L_g L_f^3 h` are taken symbolically;
//! - `q'''` and `q''''` against central differences of the numeric dynamics along the flow;
//! - the law making `q'''' = v` on a prismatic arm and a modified-DH arm;
//! - the closed loop of the 7-joint Panda against 7 decoupled chains of 4 integrators;
//! - bad input as typed errors, and the structural verdict.

// index loops mirror the matrix formulas
#![allow(clippy::needless_range_loop)]

use std::collections::HashMap;

use brunovsky_robot::elastic::{
    ChainGains, ClosedLoopOptions, ElasticArm, METHOD_NUMERIC, METHOD_STRUCTURE, Reference,
    simulate_closed_loop,
};
use brunovsky_robot::flexible::flexible_system_toml;
use brunovsky_robot::{Robot, RobotError};
use brunovsky_sym::{Expr, Symbol};
use nalgebra::Complex;

mod common;
use common::Rng;

fn shipped(name: &str) -> Robot {
    Robot::load(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../robots")
            .join(name),
    )
    .unwrap()
}

const ONE_LINK: &str = r#"
name = "one link"
source = "test"
convention = "standard"
gravity = [0, -9.81, 0]
[[joint]]
type = "revolute"
a = 0.7
alpha = 0
d = 0
theta = 0.1
mass = 1.3
com = [-0.3, 0.02, 0]
inertia = { xx = 0.01, yy = 0.05, zz = 0.06 }
gear = 50
motor_inertia = 0.0002
"#;

const TWO_LINK: &str = r#"
name = "two-link spatial"
source = "test"
convention = "standard"
gravity = [0, -9.81, 0]
[[joint]]
type = "revolute"
a = 1
alpha = 0
d = 0
theta = 0
mass = 1
com = [-0.5, 0, 0]
inertia = { xx = 0.001, yy = "1/12", zz = "1/12" }
gear = 10
motor_inertia = 0.005
[[joint]]
type = "revolute"
a = 0.8
alpha = 0.3
d = 0.1
theta = 0.2
mass = 0.5
com = [-0.4, 0.05, 0.02]
inertia = { xx = 0.001, yy = 0.03, zz = 0.03, xy = 0.001 }
gear = 20
motor_inertia = 0.001
"#;

const TWO_LINK_MDH: &str = r#"
name = "two-link modified DH"
source = "test"
convention = "modified"
gravity = [0, 0, -9.81]
[[joint]]
type = "revolute"
a = 0
alpha = 0
d = 0.3
theta = 0
mass = 2
com = [0.01, -0.02, -0.1]
inertia = { xx = 0.02, yy = 0.025, zz = 0.01, xy = 0.001, xz = -0.002 }
gear = 30
motor_inertia = 0.0001
[[joint]]
type = "revolute"
a = 0.4
alpha = "-pi/2"
d = 0.05
theta = 0.3
mass = 1.2
com = [0.15, 0.01, 0.02]
inertia = { xx = 0.004, yy = 0.02, zz = 0.021, yz = 0.0005 }
gear = 40
motor_inertia = 0.00005
"#;

/// A revolute-prismatic-revolute arm (standard DH) with a slider in the middle.
const RPR: &str = r#"
name = "RPR"
source = "test"
convention = "standard"
gravity = [0, 0, -9.81]
[[joint]]
type = "revolute"
a = 0.2
alpha = "pi/2"
d = 0.4
theta = 0
mass = 3
com = [-0.1, 0, 0.02]
inertia = { xx = 0.03, yy = 0.04, zz = 0.035 }
[[joint]]
type = "prismatic"
a = 0
alpha = "-pi/2"
d = 0.5
theta = "pi/2"
mass = 2
com = [0, 0.02, -0.2]
inertia = { xx = 0.02, yy = 0.02, zz = 0.004 }
[[joint]]
type = "revolute"
a = 0.3
alpha = 0
d = 0
theta = 0
mass = 1
com = [-0.15, 0, 0]
inertia = { xx = 0.001, yy = 0.008, zz = 0.008 }
"#;

/// A three-joint modified-DH arm with a prismatic joint last.
const MDH_RRP: &str = r#"
name = "RRP modified DH"
source = "test"
convention = "modified"
gravity = [0, 0, -9.81]
[[joint]]
type = "revolute"
a = 0
alpha = 0
d = 0.35
theta = 0
mass = 4
com = [0, 0.01, -0.1]
inertia = { xx = 0.05, yy = 0.05, zz = 0.02 }
[[joint]]
type = "revolute"
a = 0.1
alpha = "pi/2"
d = 0
theta = 0.2
mass = 2.5
com = [0.2, 0, 0.01]
inertia = { xx = 0.01, yy = 0.04, zz = 0.04, xz = 0.002 }
[[joint]]
type = "prismatic"
a = 0.4
alpha = "pi/2"
d = 0.1
theta = 0
mass = 1
com = [0, 0, -0.1]
inertia = { xx = 0.01, yy = 0.01, zz = 0.001 }
"#;

fn max_abs(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0, |a, x| a.max(x.abs()))
}

/// `L_f h = sum_j dh/dx_j f_j`, as built.
fn lie(h: &Expr, f: &[Expr], x: &[Symbol]) -> Expr {
    Expr::sum(
        x.iter()
            .zip(f)
            .map(|(xj, fj)| Expr::product([h.diff(xj), fj.clone()])),
    )
}

/// The closed form: from the generated system file, `T = (h, L_f h, L_f^2 h, L_f^3 h)`,
/// `A_ij = L_{g_j} L_f^3 h_i` and `b_i = L_f^4 h_i` at `x`, evaluated from the expressions.
fn closed_form(robot: &Robot, k: &[f64], x: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>, Vec<f64>) {
    let text = flexible_system_toml(robot, k, None).unwrap();
    let sys = brunovsky_plants::parse_system(&text, "generated")
        .unwrap()
        .bind_params();
    let n = robot.dof();
    let states = sys.states().to_vec();
    let bind: HashMap<Symbol, f64> = states.iter().cloned().zip(x.iter().copied()).collect();
    let mut t = vec![0.0; 4 * n];
    let mut a = vec![vec![0.0; n]; n];
    let mut b = vec![0.0; n];
    for i in 0..n {
        let mut h = Expr::symbol(&states[i]);
        for r in 0..4 {
            t[r * n + i] = h.eval(&bind).unwrap();
            if r < 3 {
                h = lie(&h, sys.f(), &states);
            }
        }
        for j in 0..n {
            a[i][j] = lie(&h, &sys.g()[j], &states).eval(&bind).unwrap();
        }
        b[i] = lie(&h, sys.f(), &states).eval(&bind).unwrap();
    }
    (t, a, b)
}

/// Error model: the closed form and the Taylor-mode RNEA are different O(n^2)-operation
/// evaluations of the same quantities; each `L_f^k h` is a sum of products of the model's
/// entries, so they agree to a few hundred ulps of the largest term, which is bounded by the
/// size of the state's entries and of `K / B` raised to the derivative order: `1e-10` relative
/// (to the largest entry of each block, so a near-zero entry is not divided by itself).
#[test]
fn law_matches_the_closed_form_for_one_and_two_joints() {
    let cases: [(&str, &[f64]); 3] = [
        (ONE_LINK, &[80.0]),
        (TWO_LINK, &[100.0, 250.0]),
        (TWO_LINK_MDH, &[300.0, 150.0]),
    ];
    let mut rng = Rng(11);
    for (src, k) in cases {
        let robot = Robot::parse(src, "test.toml").unwrap();
        let n = robot.dof();
        let arm = ElasticArm::new(&robot, k, None).unwrap();
        for _ in 0..4 {
            let mut x = rng.vec(2 * n, -1.5, 1.5);
            let q = x[..n].to_vec();
            x.extend(q.iter().map(|qi| qi + rng.next(-0.05, 0.05)));
            x.extend(rng.vec(n, -1.0, 1.0));
            let lin = arm.linearization(&x).unwrap();
            assert_eq!(lin.method, METHOD_NUMERIC);
            let (t, a, b) = closed_form(&robot, k, &x);
            for r in 0..4 {
                let block = &t[r * n..(r + 1) * n];
                let scale = max_abs(block.iter().copied()).max(1e-300);
                for i in 0..n {
                    let (got, want) = (lin.t[r * n + i], block[i]);
                    assert!(
                        (got - want).abs() <= 1e-10 * scale,
                        "{}: T[{r}][{i}] {got:e} vs {want:e}",
                        robot.name
                    );
                }
            }
            let sa = max_abs(a.iter().flatten().copied());
            let sb = max_abs(b.iter().copied());
            for i in 0..n {
                assert!(
                    (lin.b[i] - b[i]).abs() <= 1e-10 * sb,
                    "{}: b[{i}] {:e} vs {:e}",
                    robot.name,
                    lin.b[i],
                    b[i]
                );
                for j in 0..n {
                    assert!(
                        (lin.a[(i, j)] - a[i][j]).abs() <= 1e-10 * sa,
                        "{}: A[{i}][{j}]",
                        robot.name
                    );
                }
            }
            // and the law itself: u = A^-1 (v - b) from the closed form's A, b
            let v = rng.vec(n, -5.0, 5.0);
            let mut ws = arm.workspace();
            let mut u = vec![0.0; n];
            arm.control(&x, &v, &mut ws, &mut u).unwrap();
            let am = nalgebra::DMatrix::from_fn(n, n, |i, j| a[i][j]);
            let rhs = nalgebra::DVector::from_fn(n, |i, _| v[i] - b[i]);
            let u_cf = am.lu().solve(&rhs).unwrap();
            let su = max_abs(u_cf.iter().copied());
            for i in 0..n {
                assert!(
                    (u[i] - u_cf[i]).abs() <= 1e-10 * su,
                    "{}: u[{i}] {} vs {}",
                    robot.name,
                    u[i],
                    u_cf[i]
                );
            }
        }
    }
}

/// The directional derivative of `g` at `x` along `d` by central differences with Richardson
/// extrapolation, and its error estimate: `D(h)` has the error `c h^2 + O(h^4)` plus rounding
/// `~ eps |g| / h`; `(4 D(h/2) - D(h)) / 3` removes the `h^2` term, and `|D(h/2) - D(h)|`
/// bounds what is left (an over-estimate by the factor ~3 of the extrapolated error's
/// `h^2`-part, plus the rounding the two share).
fn fd(g: &dyn Fn(&[f64]) -> Vec<f64>, x: &[f64], d: &[f64], h: f64) -> (Vec<f64>, Vec<f64>) {
    let at = |s: f64| -> Vec<f64> { g(&x.iter().zip(d).map(|(a, b)| a + s * b).collect::<Vec<_>>()) };
    let central = |h: f64| -> Vec<f64> {
        at(h)
            .iter()
            .zip(at(-h))
            .map(|(p, m)| (p - m) / (2.0 * h))
            .collect()
    };
    let (d1, d2) = (central(h), central(h / 2.0));
    let rich: Vec<f64> = d1.iter().zip(&d2).map(|(a, b)| (4.0 * b - a) / 3.0).collect();
    let scale = max_abs(g(x));
    let err: Vec<f64> = d1
        .iter()
        .zip(&d2)
        .map(|(a, b)| (a - b).abs() + 1e3 * f64::EPSILON * scale / h)
        .collect();
    (rich, err)
}

/// `q'''` and `q'''' = A u + b` against finite differences of `q''(x)` and `q'''(x)` along the
/// open-loop flow `f(x, u)`, on every shipped robot and the test arms.
#[test]
fn third_and_fourth_derivatives_match_finite_differences_along_the_flow() {
    let mut rng = Rng(5);
    let arms: Vec<(String, ElasticArm)> = vec![
        (
            "planar3r".into(),
            ElasticArm::new(&shipped("planar3r.toml"), &[200.0; 3], Some(&[0.05; 3])).unwrap(),
        ),
        (
            "puma560".into(),
            ElasticArm::new(&shipped("puma560.toml"), &[400.0; 6], None).unwrap(),
        ),
        (
            "panda".into(),
            ElasticArm::new(&shipped("panda.toml"), &[500.0; 7], Some(&[0.1; 7])).unwrap(),
        ),
        (
            "ur5 (URDF)".into(),
            ElasticArm::new(&shipped("ur5.urdf"), &[800.0; 6], Some(&[0.2; 6])).unwrap(),
        ),
        (
            "RPR".into(),
            ElasticArm::new(
                &Robot::parse(RPR, "rpr.toml").unwrap(),
                &[300.0, 2000.0, 150.0],
                Some(&[0.02, 0.5, 0.01]),
            )
            .unwrap(),
        ),
        (
            "RRP MDH".into(),
            ElasticArm::new(
                &Robot::parse(MDH_RRP, "rrp.toml").unwrap(),
                &[500.0, 400.0, 3000.0],
                Some(&[0.05, 0.03, 0.4]),
            )
            .unwrap(),
        ),
    ];
    for (name, arm) in &arms {
        let n = arm.dof();
        for _ in 0..3 {
            let mut x = rng.vec(2 * n, -1.0, 1.0);
            let q = x[..n].to_vec();
            x.extend(q.iter().map(|qi| qi + rng.next(-0.02, 0.02)));
            x.extend(rng.vec(n, -1.0, 1.0));
            let u = rng.vec(n, -2.0, 2.0);
            let mut ws = arm.workspace();
            let mut f = vec![0.0; 4 * n];
            arm.state_derivative(&x, &u, &mut ws, &mut f).unwrap();
            let lin = arm.linearization(&x).unwrap();
            let qdd = |y: &[f64]| arm.linearization(y).unwrap().t[2 * n..3 * n].to_vec();
            let q3 = |y: &[f64]| arm.linearization(y).unwrap().t[3 * n..].to_vec();
            let (d3, e3) = fd(&qdd, &x, &f, 1e-3);
            let q4: Vec<f64> = (0..n)
                .map(|i| (0..n).map(|j| lin.a[(i, j)] * u[j]).sum::<f64>() + lin.b[i])
                .collect();
            let (d4, e4) = fd(&q3, &x, &f, 1e-3);
            for i in 0..n {
                let got3 = lin.t[3 * n + i];
                assert!(
                    (got3 - d3[i]).abs() <= 10.0 * e3[i],
                    "{name}: q'''[{i}] {got3:e} vs FD {:e} (err {:e})",
                    d3[i],
                    e3[i]
                );
                assert!(
                    (q4[i] - d4[i]).abs() <= 10.0 * e4[i],
                    "{name}: q''''[{i}] {:e} vs FD {:e} (err {:e})",
                    q4[i],
                    d4[i],
                    e4[i]
                );
            }
        }
    }
}

/// On the prismatic and modified-DH arms the law makes `q'''' = v`: the derivative of `q'''`
/// along the closed-loop flow `f(x, u(x, v))`, by finite differences, equals `v`.
#[test]
fn law_gives_v_on_prismatic_and_modified_dh_arms() {
    let mut rng = Rng(23);
    for (src, k, b) in [
        (RPR, [300.0, 2000.0, 150.0], [0.02, 0.5, 0.01]),
        (MDH_RRP, [500.0, 400.0, 3000.0], [0.05, 0.03, 0.4]),
    ] {
        let robot = Robot::parse(src, "t.toml").unwrap();
        let arm = ElasticArm::new(&robot, &k, Some(&b)).unwrap();
        assert!(arm.structure().linearizable);
        let n = 3;
        let mut x = rng.vec(2 * n, -1.0, 1.0);
        let q = x[..n].to_vec();
        x.extend(q.iter().map(|qi| qi + rng.next(-0.02, 0.02)));
        x.extend(rng.vec(n, -1.0, 1.0));
        let v = rng.vec(n, -3.0, 3.0);
        let mut ws = arm.workspace();
        let mut u = vec![0.0; n];
        arm.control(&x, &v, &mut ws, &mut u).unwrap();
        let mut f = vec![0.0; 4 * n];
        arm.state_derivative(&x, &u, &mut ws, &mut f).unwrap();
        let q3 = |y: &[f64]| arm.linearization(y).unwrap().t[3 * n..].to_vec();
        let (d4, e4) = fd(&q3, &x, &f, 1e-3);
        for i in 0..n {
            assert!(
                (d4[i] - v[i]).abs() <= 10.0 * e4[i],
                "{}: q''''[{i}] {} vs v {}",
                robot.name,
                d4[i],
                v[i]
            );
        }
        // and T's inverse: the state back from T(x)
        let lin = arm.linearization(&x).unwrap();
        let back = arm.state_of(&lin.t).unwrap();
        for i in 0..4 * n {
            assert!(
                (back[i] - x[i]).abs() <= 1e-12 * (1.0 + x[i].abs()),
                "{}: T^-1 entry {i}",
                robot.name
            );
        }
    }
}

/// The 28-state Panda's closed loop equals 7 decoupled chains of four integrators: the errors
/// `T(x) - z_d` against `exp((A_c + B_c K_c) t) e(0)`, relative to the size of the error
/// signal. Error model: the deviation is the integrator's global error mapped through `T`
/// (the law itself is exact to rounding, ~1e-13); DP45's global error is a small multiple of
/// `rtol`, so `rtol = 1e-10` (`atol = 1e-12`) bounds it well below `1e-8` (measured 3e-10 for
/// regulation, 1.6e-9 for tracking; at `rtol = 1e-8` the same runs give 3e-8 and 1.7e-7).
#[test]
fn panda_closed_loop_is_seven_chains_of_four_integrators() {
    let arm = ElasticArm::new(&shipped("panda.toml"), &[500.0; 7], Some(&[0.1; 7])).unwrap();
    let q_d = [0.0, 0.3, 0.0, -1.5, 0.0, 1.8, 0.7];
    let z0: Vec<f64> = q_d
        .iter()
        .map(|q| q + 0.05)
        .chain([0.1; 7])
        .chain([0.0; 7])
        .chain([0.0; 7])
        .collect();
    let x0 = arm.state_of(&z0).unwrap();
    let poles: Vec<Complex<f64>> = [(-8.0, 4.0), (-8.0, -4.0), (-10.0, 0.0), (-12.0, 0.0)]
        .iter()
        .map(|&(r, i)| Complex::new(r, i))
        .collect();
    let gains = ChainGains::from_poles(&poles).unwrap();
    let times: Vec<f64> = (0..=40).map(|k| k as f64 * 0.05).collect();
    for reference in [
        Reference::Setpoint(q_d.to_vec()),
        Reference::Sinusoid {
            center: q_d.to_vec(),
            amplitude: vec![0.2; 7],
            omega: vec![1.5; 7],
        },
    ] {
        let run = simulate_closed_loop(
            &arm,
            &gains,
            &reference,
            &x0,
            &times,
            &ClosedLoopOptions {
                rtol: 1e-10,
                atol: 1e-12,
            },
        )
        .unwrap();
        assert!(
            run.relative_deviation <= 1e-8,
            "{reference:?}: deviation {:e} (relative {:e})",
            run.deviation,
            run.relative_deviation
        );
        // the error decays: the last position errors are far below the first
        let last = run.error.last().unwrap();
        assert!(max_abs(last[..7].iter().copied()) < 0.05 * max_abs(run.error[0][..7].iter().copied()));
    }
}

#[test]
fn chain_gains_follow_the_project_convention() {
    // poles -1, -2, -3, -4: s^4 + 10 s^3 + 35 s^2 + 50 s + 24, k = (-24, -50, -35, -10)
    let p: Vec<Complex<f64>> = [-1.0, -2.0, -3.0, -4.0]
        .iter()
        .map(|&r| Complex::new(r, 0.0))
        .collect();
    assert_eq!(ChainGains::from_poles(&p).unwrap().a, [24.0, 50.0, 35.0, 10.0]);
    let bad = [
        Complex::new(-1.0, 1.0),
        Complex::new(-1.0, 2.0),
        Complex::new(-2.0, 0.0),
        Complex::new(-3.0, 0.0),
    ];
    assert!(matches!(
        ChainGains::from_poles(&bad),
        Err(RobotError::Value { .. })
    ));
    assert!(matches!(
        ChainGains::from_poles(&p[..3]),
        Err(RobotError::Dimension { .. })
    ));
}

#[test]
fn bad_parameters_are_typed_errors() {
    let robot = shipped("planar3r.toml");
    let err = |r: Result<ElasticArm, RobotError>| r.unwrap_err();
    assert!(
        matches!(err(ElasticArm::new(&robot, &[100.0, 0.0, 100.0], Some(&[0.1; 3]))), RobotError::Value { value, .. } if value == 0.0)
    );
    assert!(
        matches!(err(ElasticArm::new(&robot, &[100.0; 3], Some(&[0.1, -1.0, 0.1]))), RobotError::Value { value, .. } if value == -1.0)
    );
    assert!(matches!(
        err(ElasticArm::new(&robot, &[100.0; 2], Some(&[0.1; 3]))),
        RobotError::Dimension {
            expected: 3,
            got: 2,
            ..
        }
    ));
    // planar3r has no motor inertias: B must be given
    let e = err(ElasticArm::new(&robot, &[100.0; 3], None)).to_string();
    assert!(e.contains("motor inertia"), "{e}");
    let arm = ElasticArm::new(&robot, &[100.0; 3], Some(&[0.1; 3])).unwrap();
    assert!(matches!(
        arm.linearization(&[0.0; 11]),
        Err(RobotError::Dimension {
            expected: 12,
            got: 11,
            ..
        })
    ));
    let mut x = vec![0.0; 12];
    x[4] = f64::NAN;
    assert!(matches!(arm.linearization(&x), Err(RobotError::Value { .. })));
    let mut ws = arm.workspace();
    let mut u = vec![0.0; 3];
    assert!(matches!(
        arm.control(&[0.0; 12], &[0.0; 2], &mut ws, &mut u),
        Err(RobotError::Dimension { .. })
    ));
}

#[test]
fn structure_verdict_names_its_method_and_conditions() {
    for (name, b) in [
        ("planar3r.toml", Some(vec![0.05; 3])),
        ("puma560.toml", None),
        ("panda.toml", Some(vec![0.1; 7])),
    ] {
        let robot = shipped(name);
        let n = robot.dof();
        let arm = ElasticArm::new(&robot, &vec![300.0; n], b.as_deref()).unwrap();
        let s = arm.structure();
        assert_eq!(s.method, METHOD_STRUCTURE);
        assert!(s.linearizable, "{name}: {s:?}");
        assert_eq!(s.relative_degrees, vec![4; n]);
        assert!(s.conditions.iter().any(|c| c.name.contains("stiffness")));
        assert!(s.conditions.iter().any(|c| c.name.contains("triangle")));
    }
    // a joint that moves nothing (a massless link with no inertia about its axis): the theorem
    // does not apply, and the verdict says which condition fails
    let src = ONE_LINK.replace("mass = 1.3", "mass = 0").replace(
        "{ xx = 0.01, yy = 0.05, zz = 0.06 }",
        "{ xx = 0.01, yy = 0.05, zz = 0 }",
    );
    let robot = Robot::parse(&src, "massless.toml").unwrap();
    let s = ElasticArm::new(&robot, &[100.0], None).unwrap().structure();
    assert!(!s.linearizable);
    let failing: Vec<&str> = s
        .conditions
        .iter()
        .filter(|c| c.required && !c.holds)
        .map(|c| c.name.as_str())
        .collect();
    assert_eq!(failing.len(), 1, "{failing:?}");
    assert!(failing[0].contains("moves inertia"));
}
