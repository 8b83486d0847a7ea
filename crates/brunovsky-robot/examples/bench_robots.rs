//! The Rust side of `cargo xtask bench-compare --robots`: times the compiled kernels of each robot
//! on 64 seeded random states and writes what Pinocchio needs for the same models and states.
//!
//! `cargo run --release -p brunovsky-robot --example bench_robots -- DIR [--quick]`
//!
//! Writes `DIR/<robot>.urdf` (the URDF of each DH robot, `Robot::to_urdf`),
//! `DIR/request.json` (for `benches/compare/pin_reference.py`: models, armature, gravity, states)
//! and, for `benches/compare/pin_bench.cpp`, `DIR/<robot>.states` (a line `n gx gy gz`, a line
//! of armatures, one line of q, qd, qdd, tau per state) and `DIR/<robot>.model` (the chain, one
//! body per line: kind, axis, placement, mass, centre of mass, inertia)
//! and prints one JSON line per robot and kernel on stdout:
//! `{"robot": ..., "kernel": "id" | "m" | "c" | "g" | "mcg" | "fd" | "numeric_id" | "numeric_fd",
//! "seconds": best time per call}`; each kernel's time is the best of 7 rounds, each round a
//! loop over the 64 states repeated until it lasts ~20 ms (`--quick`: 3 rounds of ~5 ms).

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

use brunovsky_robot::{Model, Robot, aba, rnea};
use nalgebra::{DMatrix, DVector};
use serde_json::json;

/// splitmix64: deterministic uniform numbers in [lo, hi).
struct Rng(u64);
impl Rng {
    fn next(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        lo + (hi - lo) * (z >> 11) as f64 / (1u64 << 53) as f64
    }
    fn vec(&mut self, n: usize, lo: f64, hi: f64) -> Vec<f64> {
        (0..n).map(|_| self.next(lo, hi)).collect()
    }
}

struct State {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    tau: Vec<f64>,
}

/// Best seconds per call of `f` over `states`: `rounds` rounds of ~`round_s` each.
fn time(states: &[State], rounds: usize, round_s: f64, mut f: impl FnMut(&State)) -> f64 {
    // calibrate the repetitions of one pass over the states
    let t0 = Instant::now();
    for s in states {
        f(s);
    }
    let once = t0.elapsed().as_secs_f64().max(1e-9);
    let reps = ((round_s / once).ceil() as usize).max(1);
    let mut best = f64::INFINITY;
    for _ in 0..rounds {
        let t0 = Instant::now();
        for _ in 0..reps {
            for s in states {
                f(s);
            }
        }
        best = best.min(t0.elapsed().as_secs_f64() / (reps * states.len()) as f64);
    }
    best
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let dir = PathBuf::from(args.first().expect("usage: bench_robots DIR [--quick]"));
    let quick = args.iter().any(|a| a == "--quick");
    let (rounds, round_s) = if quick { (3, 0.005) } else { (7, 0.02) };
    std::fs::create_dir_all(&dir).unwrap();
    let robots_dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../robots");
    let mut specs = Vec::new();
    for file in ["puma560.toml", "panda.toml", "ur5.urdf", "panda.urdf"] {
        let robot = Robot::load(robots_dir.join(file)).unwrap();
        let urdf = if file.ends_with(".urdf") {
            robots_dir.join(file)
        } else {
            let p = dir.join(file.replace(".toml", ".urdf"));
            std::fs::write(&p, robot.to_urdf()).unwrap();
            p
        };
        let n = robot.dof();
        let mut rng = Rng(2026);
        let states: Vec<State> = (0..64)
            .map(|_| State {
                q: rng.vec(n, -3.0, 3.0),
                qd: rng.vec(n, -2.0, 2.0),
                qdd: rng.vec(n, -2.0, 2.0),
                tau: rng.vec(n, -20.0, 20.0),
            })
            .collect();
        let mut text = format!(
            "{n} {:?} {:?} {:?}\n",
            robot.gravity[0], robot.gravity[1], robot.gravity[2]
        );
        let line = |v: &[f64]| v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(" ");
        text += &(line(&robot.armature()) + "\n");
        for s in &states {
            text += &format!(
                "{} {} {} {}\n",
                line(&s.q),
                line(&s.qd),
                line(&s.qdd),
                line(&s.tau)
            );
        }
        std::fs::write(dir.join(format!("{file}.states")), text).unwrap();
        // the chain for pin_bench.cpp, one body per line: kind (0 revolute, 1 prismatic), axis,
        // placement R (rows) and p, mass, centre of mass, inertia about it (xx xy xz yy yz zz)
        let mut model_text = String::new();
        for b in &robot.chain(false).bodies {
            let (m, c, ic) = b.inertia.parts();
            let kind = if b.kind == brunovsky_robot::JointType::Revolute {
                0
            } else {
                1
            };
            let mut v = b.axis.to_vec();
            v.extend(b.placement.r.iter().flatten());
            v.extend(b.placement.p);
            v.push(m);
            v.extend(c);
            v.extend([ic[0][0], ic[0][1], ic[0][2], ic[1][1], ic[1][2], ic[2][2]]);
            model_text += &format!("{kind} {}\n", line(&v));
        }
        std::fs::write(dir.join(format!("{file}.model")), model_text).unwrap();
        specs.push(json!({
            "name": file,
            "urdf": urdf,
            "armature": robot.armature(),
            "gravity": robot.gravity,
            "states": states.iter().map(|s| json!({"q": s.q, "qd": s.qd, "qdd": s.qdd, "tau": s.tau})).collect::<Vec<_>>(),
        }));
        let model = Model::new(robot).unwrap();
        let c = &model.compiled;
        let mut ws = c.workspace();
        let (mut m, mut cm, mut g) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n), DVector::zeros(n));
        let mut gv = vec![0.0; n];
        let mut out = vec![0.0; n];
        let mut rows: Vec<(&str, f64)> = Vec::new();
        rows.push((
            "id",
            time(&states, rounds, round_s, |s| {
                c.inverse_dynamics(&mut ws, black_box(&s.q), &s.qd, &s.qdd, &mut out);
                black_box(&out);
            }),
        ));
        rows.push((
            "m",
            time(&states, rounds, round_s, |s| {
                c.mass_matrix(&mut ws, black_box(&s.q), &mut m);
                black_box(&m);
            }),
        ));
        rows.push((
            "c",
            time(&states, rounds, round_s, |s| {
                c.coriolis(&mut ws, black_box(&s.q), &s.qd, &mut cm);
                black_box(&cm);
            }),
        ));
        rows.push((
            "g",
            time(&states, rounds, round_s, |s| {
                c.gravity(&mut ws, black_box(&s.q), &mut gv);
                black_box(&gv);
            }),
        ));
        rows.push((
            "mcg",
            time(&states, rounds, round_s, |s| {
                c.dynamics(&mut ws, black_box(&s.q), &s.qd, &mut m, &mut cm, &mut g);
                black_box((&m, &cm, &g));
            }),
        ));
        rows.push((
            "fd",
            time(&states, rounds, round_s, |s| {
                c.forward_dynamics(&mut ws, black_box(&s.q), &s.qd, &s.tau, &mut out);
                black_box(&out);
            }),
        ));
        let r = &model.robot;
        rows.push((
            "numeric_id",
            time(&states, rounds, round_s, |s| {
                black_box(rnea(r, black_box(&s.q), &s.qd, &s.qdd, r.gravity));
            }),
        ));
        rows.push((
            "numeric_fd",
            time(&states, rounds, round_s, |s| {
                black_box(aba(r, black_box(&s.q), &s.qd, &s.tau, r.gravity));
            }),
        ));
        let ops = c.op_counts();
        for (kernel, seconds) in rows {
            println!(
                "{}",
                json!({"robot": file, "dof": n, "kernel": kernel, "seconds": seconds, "ops": {
                    "id": ops[4], "fd": ops[5], "mcg": ops[3], "m": ops[6], "c": ops[7], "g": ops[8]
                }})
            );
        }
    }
    std::fs::write(
        dir.join("request.json"),
        json!({"mode": "timing", "models": specs}).to_string(),
    )
    .unwrap();
}
