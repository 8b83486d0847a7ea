//! The generated flexible-joint system file, loaded with brunovsky-plants' system-file loader,
//! against the numeric model: at seeded random states its `f` and `g` must equal Spong's
//! equations evaluated with the compiled rigid model (without armature).

use std::collections::HashMap;

use brunovsky_robot::flexible::flexible_system_toml;
use brunovsky_robot::{Model, ModelOptions, Robot, RobotError};
use brunovsky_sym::Symbol;
use nalgebra::{DVector, Matrix2, Vector2};

const TWO_LINK: &str = r#"
name = "two-link planar"
source = "test: uniform rods"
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
inertia = { xx = 0, yy = "1/12", zz = "1/12" }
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

#[test]
fn generated_file_loads_and_matches_spongs_equations() {
    let robot = Robot::parse(TWO_LINK, "two_link.toml").unwrap();
    let k = [100.0, 250.0];
    let text = flexible_system_toml(&robot, &k, None).unwrap();
    let sys = brunovsky_plants::parse_system(&text, "generated").unwrap();
    assert_eq!(sys.states().len(), 8);
    assert_eq!(sys.inputs().len(), 2);
    assert_eq!(sys.outputs().len(), 2);
    let rigid = Model::with_options(robot.clone(), ModelOptions { armature: false }).unwrap();
    let jm = robot.armature(); // [0.5, 0.4]
    let mut seed = 7u64;
    let mut next = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 4.0 - 2.0
    };
    for _ in 0..10 {
        let x: Vec<f64> = (0..8).map(|_| next()).collect();
        let mut b: HashMap<Symbol, f64> = sys.states().iter().cloned().zip(x.iter().copied()).collect();
        for (p, v) in sys.params() {
            b.insert(p.clone(), v.unwrap());
        }
        let f: Vec<f64> = sys.f().iter().map(|e| e.eval(&b).unwrap()).collect();
        let (ql, wl, qm, wm) = (&x[0..2], &x[2..4], &x[4..6], &x[6..8]);
        let e = rigid.evaluate(ql, wl);
        let spring = Vector2::new(k[0] * (ql[0] - qm[0]), k[1] * (ql[1] - qm[1]));
        let m = Matrix2::new(e.m[(0, 0)], e.m[(0, 1)], e.m[(1, 0)], e.m[(1, 1)]);
        let cw = &e.c * DVector::from_column_slice(wl);
        let rhs = -Vector2::new(cw[0], cw[1]) - Vector2::new(e.g[0], e.g[1]) - spring;
        let wl_dot = m.lu().solve(&rhs).unwrap();
        let want = [
            wl[0],
            wl[1],
            wl_dot[0],
            wl_dot[1],
            wm[0],
            wm[1],
            spring[0] / jm[0],
            spring[1] / jm[1],
        ];
        // the file's decimals are exact rationals of the printed shortest floats: agreement to
        // round-off of the closed-form inverse (cond(M) ~ 10 here)
        for i in 0..8 {
            assert!(
                (f[i] - want[i]).abs() < 1e-9 * (1.0 + want[i].abs()),
                "f[{i}] = {} vs {}",
                f[i],
                want[i]
            );
        }
        for (j, col) in sys.g().iter().enumerate() {
            for (i, gij) in col.iter().enumerate() {
                let v = gij.eval(&b).unwrap();
                let w = if i == 6 + j { 1.0 / jm[j] } else { 0.0 };
                assert!((v - w).abs() < 1e-12, "g[{j}][{i}] = {v}");
            }
        }
    }
}

#[test]
fn bad_requests_are_typed_errors() {
    let robot = Robot::parse(TWO_LINK, "two_link.toml").unwrap();
    assert!(matches!(
        flexible_system_toml(&robot, &[1.0], None),
        Err(RobotError::Dimension {
            expected: 2,
            got: 1,
            ..
        })
    ));
    assert!(matches!(
        flexible_system_toml(&robot, &[1.0, 0.0], None),
        Err(RobotError::Value { .. })
    ));
    assert!(matches!(
        flexible_system_toml(&robot, &[1.0, 1.0], Some(&[1.0, f64::NAN])),
        Err(RobotError::Value { .. })
    ));
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/planar3r.toml");
    let three = Robot::load(p).unwrap();
    assert!(matches!(
        flexible_system_toml(&three, &[1.0; 3], None),
        Err(RobotError::Unsupported(_))
    ));
}
