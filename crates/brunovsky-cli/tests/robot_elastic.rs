//! End-to-end tests of `brunovsky robot FILE --elastic K`: the law's JSON at a state checked
//! independently (q'' from the DH Newton–Euler of `brunovsky_robot::rnea`, `A u + b = v`), the
//! broadcast of one stiffness, the closed loop in JSON and CSV, and bad input (exit 2, one line).

use brunovsky_robot::{Robot, rnea};

mod common;
use common::{json, root, run, text};

const PANDA_X: &str = "0.1,0.3,-0.2,-1.5,0.1,1.8,0.7,0.2,-0.1,0.3,0.1,-0.2,0.05,0.1,0.11,0.29,-0.19,-1.52,0.1,1.81,0.69,0.1,0.2,-0.3,0,0.1,-0.1,0.2";
const PANDA_V: &str = "1,-0.5,0.25,0,2,-1,0.5";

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

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Error model for the q'' check: the two Newton–Euler formulations (spatial, DH) differ by
/// O(100) ulps of the torques' size, and the solve with M (condition ~1e3 on the Panda) scales
/// that: `1e-9` relative to the largest entry.
#[test]
fn panda_law_json_is_consistent_and_matches_the_dh_dynamics() {
    let v = json(&[
        "robot",
        "robots/panda.toml",
        "--elastic",
        "500",
        "--motor-inertia",
        "0.1",
        "--x",
        PANDA_X,
        "--v",
        PANDA_V,
        "--format",
        "json",
    ]);
    assert_eq!(v["method"], "numeric (Taylor-mode RNEA)");
    assert_eq!(v["structure"]["method"], "structure");
    assert_eq!(v["structure"]["linearizable"], true);
    let (t, b, u) = (floats(&v["T"]), floats(&v["b"]), floats(&v["u"]));
    let a: Vec<Vec<f64>> = v["A"].as_array().unwrap().iter().map(floats).collect();
    assert_eq!((t.len(), a.len(), b.len(), u.len()), (28, 7, 7, 7));
    let x: Vec<f64> = PANDA_X.split(',').map(|s| s.parse().unwrap()).collect();
    let want_v: Vec<f64> = PANDA_V.split(',').map(|s| s.parse().unwrap()).collect();
    // T starts with q, q'
    assert_eq!(&t[..14], &x[..14]);
    // q'''' = A u + b = v
    for i in 0..7 {
        let q4: f64 = (0..7).map(|j| a[i][j] * u[j]).sum::<f64>() + b[i];
        assert!(
            (q4 - want_v[i]).abs() <= 1e-9 * (1.0 + b[i].abs()),
            "q''''[{i}] = {q4} vs v = {}",
            want_v[i]
        );
    }
    // q'' = M^-1 (K (theta - q) - rnea(q, q', 0)) with the DH formulation
    let robot = Robot::load(root().join("robots/panda.toml")).unwrap();
    let (q, qd, th) = (&x[..7], &x[7..14], &x[14..21]);
    let bias = rnea(&robot, q, qd, &[0.0; 7], robot.gravity);
    let mut m = nalgebra::DMatrix::zeros(7, 7);
    for j in 0..7 {
        let mut e = [0.0; 7];
        e[j] = 1.0;
        let col = rnea(&robot, q, &[0.0; 7], &e, [0.0; 3]);
        for i in 0..7 {
            m[(i, j)] = col[i];
        }
    }
    let rhs = nalgebra::DVector::from_fn(7, |i, _| 500.0 * (th[i] - q[i]) - bias[i]);
    let qdd = m.cholesky().unwrap().solve(&rhs);
    let scale = qdd.amax();
    for i in 0..7 {
        assert!(
            (t[14 + i] - qdd[i]).abs() <= 1e-9 * scale,
            "q''[{i}] {} vs {}",
            t[14 + i],
            qdd[i]
        );
    }
}

#[test]
fn one_stiffness_broadcasts_to_every_joint() {
    let one = text(&[
        "robot",
        "robots/panda.toml",
        "--elastic",
        "500",
        "--motor-inertia",
        "0.1",
        "--x",
        PANDA_X,
        "--format",
        "json",
    ]);
    let all = text(&[
        "robot",
        "robots/panda.toml",
        "--elastic",
        "500,500,500,500,500,500,500",
        "--motor-inertia",
        "0.1,0.1,0.1,0.1,0.1,0.1,0.1",
        "--x",
        PANDA_X,
        "--format",
        "json",
    ]);
    assert_eq!(one, all);
    let t = text(&[
        "robot",
        "robots/puma560.toml",
        "--elastic",
        "400",
        "--x",
        &["0.1"; 24].join(","),
    ]);
    assert!(
        t.contains("numeric (Taylor-mode RNEA)") && t.contains("verdict (structure)"),
        "{t}"
    );
}

#[test]
fn closed_loop_follows_the_linear_model() {
    let args = [
        "robot",
        "robots/planar3r.toml",
        "--elastic",
        "200",
        "--motor-inertia",
        "0.05",
        "--simulate",
        "--poles",
        "-6+3i,-6-3i,-8,-9",
        "--x0",
        "0.2,-0.3,0.4,0,0,0,0.2,-0.3,0.4,0,0,0",
        "--setpoint",
        "0.5,-0.5,0.3",
        "--track",
        "0.1,2",
        "--t-end",
        "2",
        "--dt-out",
        "0.1",
    ];
    let mut with_json = args.to_vec();
    with_json.extend(["--format", "json"]);
    let v = json(&with_json);
    assert_eq!(v["method"], "numeric (Taylor-mode RNEA)");
    let dev = v["max_abs_T_minus_z"].as_f64().unwrap();
    let rel = v["relative_T_minus_z"].as_f64().unwrap();
    assert!(
        rel < 1e-5 && dev.is_finite(),
        "deviation {dev:e}, relative {rel:e}"
    );
    assert_eq!(floats(&v["final_x"]).len(), 12);
    assert_eq!(v["follows_linear_model"], true);
    assert!(v["warning"].is_null());
    let mut with_csv = args.to_vec();
    with_csv.extend(["--format", "csv"]);
    let csv = text(&with_csv);
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 1 + 12 + 12 + 12 + 3);
    assert_eq!(&header[..3], ["t", "q1", "q2"]);
    assert_eq!(lines.count(), 21);
}

#[test]
fn flexible_system_beyond_two_joints_points_to_elastic() {
    fails_naming(
        &[
            "robot",
            "robots/planar3r.toml",
            "--flexible-system",
            "--stiffness",
            "100,100,100",
        ],
        &["--flexible-system", "--elastic", "3 joints"],
    );
}

#[test]
fn bad_elastic_input_exits_2_with_one_line() {
    let x12 = ["0"; 12].join(",");
    fails_naming(
        &[
            "robot",
            "robots/planar3r.toml",
            "--elastic",
            "100,100",
            "--motor-inertia",
            "1",
            "--x",
            &x12,
        ],
        &["--elastic", "3"],
    );
    fails_naming(
        &[
            "robot",
            "robots/planar3r.toml",
            "--elastic",
            "100,-1,100",
            "--motor-inertia",
            "1",
            "--x",
            &x12,
        ],
        &["stiffness", "-1"],
    );
    fails_naming(
        &["robot", "robots/planar3r.toml", "--elastic", "100"],
        &["--motor-inertia"],
    );
    fails_naming(
        &[
            "robot",
            "robots/planar3r.toml",
            "--elastic",
            "100",
            "--motor-inertia",
            "1",
        ],
        &["--x", "12"],
    );
    fails_naming(
        &[
            "robot",
            "robots/planar3r.toml",
            "--elastic",
            "100",
            "--motor-inertia",
            "1",
            "--x",
            "0,0",
        ],
        &["--x", "12"],
    );
    fails_naming(
        &[
            "robot",
            "robots/planar3r.toml",
            "--elastic",
            "100",
            "--motor-inertia",
            "1",
            "--simulate",
            "--x0",
            &x12,
            "--poles",
            "-1,-2,-3",
            "--t-end",
            "1",
        ],
        &["--poles", "4"],
    );
    fails_naming(
        &["robot", "robots/planar3r.toml", "--q", "0,0,0", "--x", &x12],
        &["--x", "--elastic"],
    );
}
