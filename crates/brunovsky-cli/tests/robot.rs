//! End-to-end tests of `brunovsky robot`: the JSON of a configuration checked against the
//! library's independent numeric RNEA and forward kinematics, the flexible-joint system file
//! loaded back with the system-file loader, and bad input (exit 2, one line naming it).

use brunovsky_robot::{Robot, rnea};

mod common;
use common::{root, run, text as ok};

/// Exit 2 with one readable line containing every `needle`, never a panic.
fn fails_naming(args: &[&str], needles: &[&str]) {
    let out = run(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{args:?} should exit 2; stderr: {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: `{err}` should name `{n}`");
    }
}

fn temp_file(name: &str, text: &str) -> String {
    let p = std::env::temp_dir().join(format!("brunovsky-robot-{}-{name}", std::process::id()));
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

fn matrix(v: &serde_json::Value) -> Vec<Vec<f64>> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|r| {
            r.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect()
}

/// Error model: JSON carries shortest round-trip floats; the two paths differ by round-off of
/// O(100) ulps of the entries' size (see crates/brunovsky-robot/tests/identities.rs).
fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-11 * (1.0 + scale)
}

#[test]
fn puma_json_matches_the_numeric_rnea_and_kinematics() {
    let q = [
        -0.5,
        std::f64::consts::FRAC_PI_4,
        std::f64::consts::PI,
        0.0,
        std::f64::consts::FRAC_PI_4,
        0.0,
    ];
    let qd = [1.0, -2.0, 3.0, 1.0, 2.0, 3.0];
    let text = ok(&[
        "robot",
        "robots/puma560.toml",
        "--q",
        "-0.5,pi/4,pi,0,pi/4,0",
        "--qd",
        "1,-2,3,1,2,3",
        "--format",
        "json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let mut keys: Vec<&String> = v.as_object().unwrap().keys().collect();
    keys.sort();
    assert_eq!(keys, ["C", "G", "J", "M", "T"]);
    let robot = Robot::load(root().join("robots/puma560.toml")).unwrap();
    let (t, j, m, c) = (matrix(&v["T"]), matrix(&v["J"]), matrix(&v["M"]), matrix(&v["C"]));
    let g: Vec<f64> = v["G"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!((t.len(), t[0].len(), j.len(), j[0].len()), (4, 4, 6, 6));
    assert_eq!((m.len(), c.len(), g.len()), (6, 6, 6));
    let fk = robot.fkine_all(&q);
    let te = fk.last().unwrap();
    for r in 0..4 {
        for k in 0..4 {
            assert!(close(t[r][k], te[(r, k)], 1.0), "T[{r}][{k}]");
        }
    }
    let zero = [0.0; 6];
    let gn = rnea(&robot, &q, &zero, &zero, robot.gravity);
    let cqd = rnea(&robot, &q, &qd, &zero, [0.0; 3]);
    for i in 0..6 {
        assert!(close(g[i], gn[i], 40.0), "G[{i}] {} vs {}", g[i], gn[i]);
        let ci: f64 = (0..6).map(|k| c[i][k] * qd[k]).sum();
        assert!(close(ci, cqd[i], 100.0), "(C qd)[{i}] {ci} vs {}", cqd[i]);
    }
    for col in 0..6 {
        let mut e = zero;
        e[col] = 1.0;
        let mc = rnea(&robot, &q, &zero, &e, [0.0; 3]);
        for i in 0..6 {
            assert!(close(m[i][col], mc[i], 5.0), "M[{i}][{col}]");
        }
    }
    // J: the linear velocity of the end effector is d/dt of its position (central difference
    // of the forward kinematics along qd: truncation ~h^2, rounding ~eps/h)
    let h = 1e-6;
    let at = |s: f64| {
        let qs: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + s * h * b).collect();
        *robot.fkine_all(&qs).last().unwrap()
    };
    let (tp, tm) = (at(1.0), at(-1.0));
    for r in 0..3 {
        let v_fd = (tp[(r, 3)] - tm[(r, 3)]) / (2.0 * h);
        let v_j: f64 = (0..6).map(|k| j[r][k] * qd[k]).sum();
        assert!(
            (v_fd - v_j).abs() < 1e-7,
            "J row {r}: {v_j} vs finite difference {v_fd}"
        );
    }
}

/// A URDF robot goes through the same command: its JSON agrees with the library's model of the
/// same file (`Robot::load` reads `.urdf` with the URDF parser).
#[test]
fn urdf_robot_json_matches_the_library() {
    let text = ok(&[
        "robot",
        "robots/ur5.urdf",
        "--q",
        "0.1,-1,1,0.2,0.5,-0.3",
        "--format",
        "json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let robot = Robot::load(root().join("robots/ur5.urdf")).unwrap();
    let q = [0.1, -1.0, 1.0, 0.2, 0.5, -0.3];
    let zero = [0.0; 6];
    let gn = rnea(&robot, &q, &zero, &zero, robot.gravity);
    let g: Vec<f64> = v["G"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    for i in 0..6 {
        assert!(close(g[i], gn[i], 40.0), "G[{i}] {} vs {}", g[i], gn[i]);
    }
    let t = matrix(&v["T"]);
    let te = *robot.fkine_all(&q).last().unwrap();
    for r in 0..4 {
        for k in 0..4 {
            assert!(close(t[r][k], te[(r, k)], 1.0), "T[{r}][{k}]");
        }
    }
    // a branching URDF is refused in one line naming the joints
    let two = temp_file(
        "branch.urdf",
        r#"<robot name="y"><link name="b"/><link name="l"/><link name="r"/>
<joint name="left" type="continuous"><parent link="b"/><child link="l"/></joint>
<joint name="right" type="continuous"><parent link="b"/><child link="r"/></joint></robot>"#,
    );
    fails_naming(&["robot", &two, "--q", "0"], &["branches", "`left`", "`right`"]);
}

#[test]
fn text_output_names_the_robot_and_every_matrix() {
    let text = ok(&["robot", "robots/planar3r.toml", "--q", "0.1,-0.2,0.3"]);
    assert!(text.starts_with("planar 3R (3 joints)"), "{text}");
    for k in ["T =", "J =", "M =", "C =", "G ="] {
        assert!(text.contains(k), "{k} in {text}");
    }
}

#[test]
fn flexible_system_file_loads_and_has_spongs_structure() {
    let file = temp_file(
        "two_link.toml",
        r#"
name = "two-link planar"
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
inertia = { xx = 0, yy = 0.0833, zz = 0.0833 }
gear = 10
motor_inertia = 0.005
[[joint]]
type = "revolute"
a = 0.8
alpha = 0
d = 0
theta = 0
mass = 0.5
com = [-0.4, 0, 0]
inertia = { xx = 0, yy = 0.0267, zz = 0.0267 }
gear = 10
motor_inertia = 0.005
"#,
    );
    let text = ok(&["robot", &file, "--flexible-system", "--stiffness", "100,200"]);
    let sys = brunovsky_plants::parse_system(&text, "generated").unwrap();
    let names: Vec<&str> = sys.states().iter().map(|s| s.name()).collect();
    assert_eq!(names, ["ql1", "ql2", "wl1", "wl2", "qm1", "qm2", "wm1", "wm2"]);
    assert_eq!(sys.inputs().len(), 2);
    fails_naming(
        &["robot", &file, "--flexible-system", "--stiffness", "100"],
        &["--stiffness", "2", "got 1"],
    );
    fails_naming(
        &["robot", &file, "--flexible-system", "--stiffness", "100,-1"],
        &["stiffness", "-1"],
    );
    fails_naming(&["robot", &file, "--flexible-system"], &["--stiffness"]);
    fails_naming(
        &[
            "robot",
            "robots/puma560.toml",
            "--flexible-system",
            "--stiffness",
            "1,1,1,1,1,1",
        ],
        &["6 joints", "1 or 2"],
    );
}

#[test]
fn bad_input_exits_2_with_one_line() {
    fails_naming(
        &["robot", "robots/puma560.toml", "--q", "0,0"],
        &["--q", "6", "got 2"],
    );
    fails_naming(
        &["robot", "robots/puma560.toml", "--q", "0,0,0,0,0,x"],
        &["--q", "`x`"],
    );
    fails_naming(
        &["robot", "robots/puma560.toml", "--q", "0,0,0,0,0,0", "--qd", "1"],
        &["--qd"],
    );
    fails_naming(&["robot", "robots/puma560.toml"], &["--q", "required"]);
    fails_naming(
        &[
            "robot",
            "robots/puma560.toml",
            "--q",
            "0,0,0,0,0,0",
            "--format",
            "csv",
        ],
        &[
            "--format",
            "text or json here (csv only for an --elastic --simulate run)",
        ],
    );
    fails_naming(
        &["robot", "robots/no_such.toml", "--q", "0"],
        &["robots/no_such.toml"],
    );
    let src = std::fs::read_to_string(root().join("robots/planar3r.toml")).unwrap();
    let bad = temp_file(
        "bad_key.toml",
        &src.replacen("mass = 1\n", "mass = 1\ncolour = \"red\"\n", 1),
    );
    fails_naming(&["robot", &bad, "--q", "0,0,0"], &["colour", "mass", "inertia"]);
    let neg = temp_file("neg_mass.toml", &src.replacen("mass = 1\n", "mass = -2\n", 1));
    fails_naming(&["robot", &neg, "--q", "0,0,0"], &["mass", "-2", ">= 0"]);
}
