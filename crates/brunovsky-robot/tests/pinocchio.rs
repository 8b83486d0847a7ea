//! The models against Pinocchio 4 (`pip install pin`), where a Python with `pinocchio` is found:
//! `$BRUNOVSKY_PYTHON`, else `benches/compare/.venv/bin/python` (made by
//! `benches/compare/setup.sh`), else `python3`. Where none imports it the test says so on stderr
//! and checks nothing else (it never passes silently).
//!
//! Each URDF is given to Pinocchio's `buildModelFromUrdf` as it is; each DH robot is given as the
//! URDF that `Robot::to_urdf` writes, with `model.armature` set to its reflected motor inertias.
//! At seeded random states `M` (`crba`), `C` and `C qd` (`computeCoriolisMatrix`), `G`
//! (`computeGeneralizedGravity`), `tau` (`rnea`), `qdd` (`aba`) and the last joint's placement
//! must agree with ours to `1e-12` relative to the size of the entries (both sides are
//! rigid-body recursions in double precision on the same numbers: they differ by rounding,
//! ~1e-15; the forward dynamics is compared to `1e-10`, as it carries the conditioning of `M`).

// index loops mirror the matrix formulas
#![allow(clippy::needless_range_loop)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use brunovsky_robot::{Model, Robot, spatial};
use serde_json::{Value, json};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A Python that imports pinocchio, or why there is none.
fn python() -> Result<PathBuf, String> {
    let mut tried = Vec::new();
    let mut candidates: Vec<PathBuf> = Vec::new();
    if let Ok(p) = std::env::var("BRUNOVSKY_PYTHON") {
        candidates.push(p.into());
    }
    candidates.push(repo().join("benches/compare/.venv/bin/python"));
    candidates.push("python3".into());
    for c in candidates {
        let ok = Command::new(&c)
            .args(["-c", "import pinocchio"])
            .output()
            .is_ok_and(|o| o.status.success());
        if ok {
            return Ok(c);
        }
        tried.push(c.display().to_string());
    }
    Err(format!("none of {} imports pinocchio", tried.join(", ")))
}

mod common;
use common::Rng;

fn floats(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(floats).collect(),
        Value::Number(x) => vec![x.as_f64().unwrap()],
        other => panic!("not a number: {other}"),
    }
}

fn max_abs(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0, |a, x| a.max(x.abs()))
}

#[test]
fn models_match_pinocchio() {
    let py = match python() {
        Ok(p) => p,
        Err(why) => {
            let _ = writeln!(
                std::io::stderr(),
                "models_match_pinocchio: SKIPPED, nothing compared: {why} (run benches/compare/setup.sh, or set BRUNOVSKY_PYTHON)"
            );
            return;
        }
    };
    let dir = std::env::temp_dir().join(format!("brunovsky-pin-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let robots = repo().join("robots");
    let mut specs = Vec::new();
    let mut models = Vec::new();
    for name in [
        "ur5.urdf",
        "panda.urdf",
        "puma560.toml",
        "panda.toml",
        "planar3r.toml",
    ] {
        let robot = Robot::load(robots.join(name)).unwrap();
        let urdf = if name.ends_with(".urdf") {
            robots.join(name)
        } else {
            let p = dir.join(name.replace(".toml", ".urdf"));
            std::fs::write(&p, robot.to_urdf()).unwrap();
            p
        };
        let n = robot.dof();
        let mut rng = Rng(5);
        let states: Vec<Value> = (0..8)
            .map(|_| {
                json!({
                    "q": rng.vec(n, -3.0, 3.0),
                    "qd": rng.vec(n, -2.0, 2.0),
                    "qdd": rng.vec(n, -2.0, 2.0),
                    "tau": rng.vec(n, -20.0, 20.0),
                })
            })
            .collect();
        specs.push(json!({
            "name": name,
            "urdf": urdf,
            "armature": robot.armature(),
            "gravity": robot.gravity,
            "states": states,
        }));
        models.push(Model::new(robot).unwrap());
    }
    let req = dir.join("request.json");
    std::fs::write(&req, json!({"mode": "values", "models": specs}).to_string()).unwrap();
    let out = Command::new(&py)
        .arg(repo().join("benches/compare/pin_reference.py"))
        .arg(&req)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "pin_reference.py failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let reply: Value = serde_json::from_slice(&out.stdout).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    for ((spec, model), got) in specs.iter().zip(&models).zip(reply["models"].as_array().unwrap()) {
        let name = spec["name"].as_str().unwrap();
        let n = model.dof();
        assert_eq!(got["nq"].as_u64(), Some(n as u64), "{name}: Pinocchio's nq");
        let chain = model.robot.chain(true);
        let mut ws = model.compiled.workspace();
        for (st, want) in spec["states"]
            .as_array()
            .unwrap()
            .iter()
            .zip(got["states"].as_array().unwrap())
        {
            let (q, qd, qdd, tau) = (
                floats(&st["q"]),
                floats(&st["qd"]),
                floats(&st["qdd"]),
                floats(&st["tau"]),
            );
            let e = model.evaluate(&q, &qd);
            let m_rows: Vec<f64> = (0..n)
                .flat_map(|i| (0..n).map(move |j| (i, j)))
                .map(|(i, j)| e.m[(i, j)])
                .collect();
            let cqd: Vec<f64> = (0..n)
                .map(|i| (0..n).map(|j| e.c[(i, j)] * qd[j]).sum())
                .collect();
            let mut t = vec![0.0; n];
            model.compiled.inverse_dynamics(&mut ws, &q, &qd, &qdd, &mut t);
            let mut a = vec![0.0; n];
            model.compiled.forward_dynamics(&mut ws, &q, &qd, &tau, &mut a);
            let last = spatial::forward_kinematics(&chain, &q).pop().unwrap();
            let r: Vec<f64> = last.r.iter().flatten().copied().collect();
            let scale = 1.0 + max_abs(m_rows.iter().copied()) + max_abs(e.g.iter().copied());
            let tol = 1e-12 * scale * (1.0 + max_abs(qd.iter().copied())).powi(2);
            let c_rows: Vec<f64> = (0..n)
                .flat_map(|i| (0..n).map(move |j| (i, j)))
                .map(|(i, j)| e.c[(i, j)])
                .collect();
            let checks: [(&str, Vec<f64>, &str, f64); 8] = [
                ("M", m_rows, "m", tol),
                ("C", c_rows, "c", tol),
                ("C qd", cqd, "cqd", tol),
                ("G", e.g.iter().copied().collect(), "g", tol),
                ("tau", t, "tau", tol),
                ("qdd", a, "qdd", 1e-10 * (1.0 + max_abs(floats(&want["qdd"])))),
                ("R", r, "r", 1e-12),
                ("p", last.p.to_vec(), "p", 1e-12),
            ];
            for (what, ours, key, tol) in checks {
                let theirs = floats(&want[key]);
                assert_eq!(ours.len(), theirs.len(), "{name}: {what} size");
                let d = max_abs(ours.iter().zip(&theirs).map(|(x, y)| x - y));
                assert!(
                    d < tol,
                    "{name}: {what} differs from Pinocchio's by {d:e} (tol {tol:e}) at q = {q:?}\nours   {ours:?}\ntheirs {theirs:?}"
                );
            }
        }
    }
}
