//! Benchmarks of the compiled robot models: inverse dynamics (compiled symbolic RNEA and the
//! numeric RNEA), M/C/G, kinematics, forward dynamics (compiled ABA and the numeric one, DH and
//! URDF models), building + compiling the Puma 560 model, and a 10 s RMRC run of the 7-joint
//! Panda in ode45 mode. The side-by-side comparison with Pinocchio is
//! `cargo xtask bench-compare --robots`.
//!
//! `cargo bench -p brunovsky-robot --bench dynamics -- --warm-up-time 1 --measurement-time 2`

use std::hint::black_box;

use brunovsky_robot::{Model, Robot, aba, rnea};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{DMatrix, DVector, Matrix4};

fn load(name: &str) -> Robot {
    Robot::load(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../robots")
            .join(name),
    )
    .unwrap()
}

fn inverse_dynamics(c: &mut Criterion) {
    let mut g = c.benchmark_group("inverse_dynamics");
    for name in ["puma560", "panda"] {
        let model = Model::new(load(&format!("{name}.toml"))).unwrap();
        let n = model.dof();
        let q: Vec<f64> = (0..n).map(|i| 0.3 + 0.1 * i as f64).collect();
        let qd: Vec<f64> = (0..n).map(|i| 0.5 - 0.2 * i as f64).collect();
        let qdd: Vec<f64> = (0..n).map(|i| -0.4 + 0.15 * i as f64).collect();
        let mut ws = model.compiled.workspace();
        let mut tau = vec![0.0; n];
        g.bench_function(format!("compiled/{name}"), |b| {
            b.iter(|| {
                model.compiled.inverse_dynamics(
                    &mut ws,
                    black_box(&q),
                    black_box(&qd),
                    black_box(&qdd),
                    &mut tau,
                );
                black_box(&tau);
            })
        });
        g.bench_function(format!("numeric_rnea/{name}"), |b| {
            b.iter(|| black_box(rnea(&model.robot, black_box(&q), &qd, &qdd, model.robot.gravity)))
        });
        let (mut m, mut cm, mut gv) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n), DVector::zeros(n));
        g.bench_function(format!("m_c_g/{name}"), |b| {
            b.iter(|| {
                model
                    .compiled
                    .dynamics(&mut ws, black_box(&q), black_box(&qd), &mut m, &mut cm, &mut gv);
                black_box(&m);
            })
        });
        let (mut t, mut j) = (Matrix4::identity(), DMatrix::zeros(6, n));
        g.bench_function(format!("kinematics/{name}"), |b| {
            b.iter(|| {
                model.compiled.kinematics(&mut ws, black_box(&q), &mut t, &mut j);
                black_box(&j);
            })
        });
    }
    g.finish();
}

/// Forward dynamics: the compiled articulated-body program and the numeric (f64, allocating)
/// spatial ABA, on the DH and the URDF models.
fn forward_dynamics(c: &mut Criterion) {
    let mut g = c.benchmark_group("forward_dynamics");
    for file in ["puma560.toml", "panda.toml", "ur5.urdf", "panda.urdf"] {
        let model = Model::new(load(file)).unwrap();
        let n = model.dof();
        let q: Vec<f64> = (0..n).map(|i| 0.3 + 0.1 * i as f64).collect();
        let qd: Vec<f64> = (0..n).map(|i| 0.5 - 0.2 * i as f64).collect();
        let tau: Vec<f64> = (0..n).map(|i| -4.0 + 1.5 * i as f64).collect();
        let mut ws = model.compiled.workspace();
        let mut qdd = vec![0.0; n];
        g.bench_function(format!("compiled/{file}"), |b| {
            b.iter(|| {
                model.compiled.forward_dynamics(
                    &mut ws,
                    black_box(&q),
                    black_box(&qd),
                    black_box(&tau),
                    &mut qdd,
                );
                black_box(&qdd);
            })
        });
        g.bench_function(format!("numeric_aba/{file}"), |b| {
            b.iter(|| black_box(aba(&model.robot, black_box(&q), &qd, &tau, model.robot.gravity)))
        });
    }
    g.finish();
}

fn build(c: &mut Criterion) {
    let mut g = c.benchmark_group("build_and_compile");
    g.sample_size(10);
    let robot = load("puma560.toml");
    g.bench_function("puma560", |b| {
        b.iter(|| black_box(Model::new(robot.clone()).unwrap()))
    });
    g.finish();
}

fn rmrc(c: &mut Criterion) {
    use brunovsky_robot::control::{Rmrc, RmrcMethod};
    let mut g = c.benchmark_group("rmrc_10s_ode45");
    let panda = Model::new(load("panda.toml")).unwrap();
    let q0 = nalgebra::SVector::<f64, 7>::from([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, std::f64::consts::FRAC_PI_4]);
    let tspan = brunovsky_ode::colon(0.0, 0.1, 10.0).unwrap();
    for (label, method, k0) in [
        ("panda_pinv", RmrcMethod::PseudoInverse, 0.0),
        ("panda_dls_null", RmrcMethod::Dls { mu: 0.01 }, 0.5),
    ] {
        let mut r = Rmrc::<7>::new(&panda, method, 1.0, k0).unwrap();
        let target = r.position(&q0) + nalgebra::Vector3::new(0.1, -0.15, 0.05);
        g.bench_function(label, |b| {
            b.iter(|| black_box(r.run(black_box(&q0), &target, &tspan).unwrap()))
        });
    }
    g.finish();
}

criterion_group!(benches, inverse_dynamics, forward_dynamics, build, rmrc);
criterion_main!(benches);
