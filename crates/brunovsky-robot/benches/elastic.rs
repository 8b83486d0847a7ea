//! Benchmarks of the elastic-joint law (Taylor-mode RNEA, `brunovsky_robot::elastic`): the law
//! `u(x)` against the joint count 1..7 (planar chains built here, plus the Puma 560 and the
//! Panda), its parts (the f64 RNEA, the degree-2 Taylor RNEA, CRBA), and 10 s of the elastic
//! Panda's closed loop (Dormand–Prince 5(4), rtol 1e-8).
//!
//! `cargo bench -p brunovsky-robot --bench elastic -- --warm-up-time 1 --measurement-time 3`

use std::hint::black_box;

use brunovsky_robot::Robot;
use brunovsky_robot::elastic::{ChainGains, ClosedLoopOptions, ElasticArm, Reference, simulate_closed_loop};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Complex;

fn load(name: &str) -> Robot {
    Robot::load(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../robots")
            .join(name),
    )
    .unwrap()
}

/// A planar chain of `n` uniform rods (1 m, 1 kg) in a vertical plane, standard DH.
fn planar(n: usize) -> Robot {
    let mut src = String::from(
        "name = \"planar\"\nsource = \"bench\"\nconvention = \"standard\"\ngravity = [0, -9.81, 0]\n",
    );
    for _ in 0..n {
        src.push_str("[[joint]]\ntype = \"revolute\"\na = 1\nalpha = 0\nd = 0\ntheta = 0\nmass = 1\ncom = [-0.5, 0, 0]\ninertia = { xx = 0.001, yy = \"1/12\", zz = \"1/12\" }\n");
    }
    Robot::parse(&src, "planar.toml").unwrap()
}

/// A seeded state near the spring equilibrium.
fn state(n: usize) -> (Vec<f64>, Vec<f64>) {
    let q: Vec<f64> = (0..n).map(|i| 0.3 + 0.1 * i as f64).collect();
    let mut x = q.clone();
    x.extend((0..n).map(|i| 0.5 - 0.2 * i as f64));
    x.extend(q.iter().map(|v| v + 0.01));
    x.extend((0..n).map(|i| -0.4 + 0.15 * i as f64));
    let v: Vec<f64> = (0..n).map(|i| 1.0 - 0.3 * i as f64).collect();
    (x, v)
}

fn law(c: &mut Criterion) {
    let mut g = c.benchmark_group("elastic_law");
    let mut arms: Vec<(String, ElasticArm)> = (1..=7)
        .map(|n| {
            (
                format!("planar/{n}"),
                ElasticArm::new(&planar(n), &vec![300.0; n], Some(&vec![0.05; n])).unwrap(),
            )
        })
        .collect();
    arms.push((
        "puma560/6".into(),
        ElasticArm::new(&load("puma560.toml"), &[400.0; 6], None).unwrap(),
    ));
    arms.push((
        "panda/7".into(),
        ElasticArm::new(&load("panda.toml"), &[500.0; 7], Some(&[0.1; 7])).unwrap(),
    ));
    for (name, arm) in &arms {
        let n = arm.dof();
        let (x, v) = state(n);
        let mut ws = arm.workspace();
        let mut u = vec![0.0; n];
        g.bench_function(format!("u/{name}"), |b| {
            b.iter(|| {
                arm.control(black_box(&x), black_box(&v), &mut ws, &mut u)
                    .unwrap();
                black_box(&u);
            })
        });
    }
    g.finish();
}

fn closed_loop(c: &mut Criterion) {
    let mut g = c.benchmark_group("elastic_closed_loop");
    g.sample_size(10);
    let arm = ElasticArm::new(&load("panda.toml"), &[500.0; 7], Some(&[0.1; 7])).unwrap();
    let q_d = [0.0, 0.3, 0.0, -1.5, 0.0, 1.8, 0.7];
    let z0: Vec<f64> = q_d.iter().map(|q| q + 0.05).chain([0.0; 21]).collect();
    let x0 = arm.state_of(&z0).unwrap();
    let poles: Vec<Complex<f64>> = [(-8.0, 4.0), (-8.0, -4.0), (-10.0, 0.0), (-12.0, 0.0)]
        .iter()
        .map(|&(r, i)| Complex::new(r, i))
        .collect();
    let gains = ChainGains::from_poles(&poles).unwrap();
    let reference = Reference::Sinusoid {
        center: q_d.to_vec(),
        amplitude: vec![0.2; 7],
        omega: vec![1.5; 7],
    };
    let times: Vec<f64> = (0..=100).map(|k| k as f64 * 0.1).collect();
    g.bench_function("panda_tracking_10s", |b| {
        b.iter(|| {
            black_box(
                simulate_closed_loop(
                    &arm,
                    &gains,
                    &reference,
                    black_box(&x0),
                    &times,
                    &ClosedLoopOptions::default(),
                )
                .unwrap(),
            )
        })
    });
    g.finish();
}

criterion_group!(benches, law, closed_loop);
criterion_main!(benches);
