//! Benchmarks of brunovsky-control: sweep throughput (simulations per second)
//! with 1 and 2 threads (RMRC and computed torque), and one RMRC run (the slides' example 1) per method.
//!
//! Run: `cargo bench -p brunovsky-control -- --warm-up-time 1 --measurement-time 3`

use std::hint::black_box;

use brunovsky_control::Quintic;
use brunovsky_control::{RmrcMethod, rmrc_run};
use brunovsky_control::{
    Shard, computed_torque_sweep, configuration_grid, linspace, rmrc_grid, rmrc_sweep, torque_grid,
};
use brunovsky_ode::{DormandPrince45, colon};
use brunovsky_plants::TwoLinkArm;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::Vector2;

/// The sweep fixture: J^-1, J_d^T and ESM (code) from a 4 x 4 grid of initial
/// configurations to two targets, `tspan = 0:0.1:20`, ode45 mode: 96 runs.
fn sweep_points() -> Vec<brunovsky_control::RmrcPoint> {
    let q0s = configuration_grid(&linspace(-1.0, 1.0, 4), &linspace(0.4, 2.4, 4));
    let targets = [Vector2::new(0.0, 1.0), Vector2::new(1.0, 1.0)];
    rmrc_grid(
        &[
            RmrcMethod::JacobianInverse,
            RmrcMethod::ConstantJdTranspose,
            RmrcMethod::EsmCode,
        ],
        &[1.0],
        &q0s,
        &targets,
    )
}

fn bench_sweep(c: &mut Criterion) {
    let arm = TwoLinkArm::default();
    let tspan = colon(0.0, 0.1, 20.0).unwrap();
    let solver = DormandPrince45::ode45();
    let points = sweep_points();
    let mut g = c.benchmark_group("rmrc_sweep");
    g.throughput(Throughput::Elements(points.len() as u64));
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        g.bench_function(format!("{}_runs/threads_{threads}", points.len()), |b| {
            b.iter(|| {
                pool.install(|| {
                    black_box(rmrc_sweep(
                        &arm,
                        black_box(&points),
                        &tspan,
                        &solver,
                        1e-3,
                        Shard::ALL,
                        None,
                    ))
                })
            })
        });
    }
    g.finish();
}

/// Computed-torque gain sweep: 6 gain pairs x 2 initial configurations x
/// mass error {0, 0.2}, quintic reference, `0:0.02:4`, DormandPrince45 at
/// rtol 1e-8: 24 runs.
fn bench_torque_sweep(c: &mut Criterion) {
    let model = TwoLinkArm::default();
    let traj = Quintic::new(Vector2::new(0.0, 0.5), Vector2::new(1.0, -0.5), 0.0, 2.0).unwrap();
    let gains = [
        (16.0, 8.0),
        (25.0, 10.0),
        (64.0, 16.0),
        (100.0, 20.0),
        (256.0, 32.0),
        (400.0, 40.0),
    ];
    let points = torque_grid(
        &gains,
        &[Vector2::new(0.2, 0.2), Vector2::new(-0.2, 0.8)],
        &[0.0, 0.2],
    );
    let tspan = colon(0.0, 0.02, 4.0).unwrap();
    let solver = DormandPrince45::new(1e-8, 1e-10);
    let mut g = c.benchmark_group("torque_sweep");
    g.throughput(Throughput::Elements(points.len() as u64));
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        g.bench_function(format!("{}_runs/threads_{threads}", points.len()), |b| {
            b.iter(|| {
                pool.install(|| {
                    black_box(computed_torque_sweep(
                        &model,
                        &traj,
                        black_box(&points),
                        &tspan,
                        &solver,
                        1e-3,
                        Shard::ALL,
                        None,
                    ))
                })
            })
        });
    }
    g.finish();
}

fn bench_rmrc_run(c: &mut Criterion) {
    let arm = TwoLinkArm::default();
    let tspan = colon(0.0, 0.1, 20.0).unwrap();
    let solver = DormandPrince45::ode45();
    let q0 = Vector2::new(0.0, std::f64::consts::FRAC_PI_2);
    let rd = Vector2::new(0.0, 1.0);
    let mut g = c.benchmark_group("rmrc_run_example1");
    for m in [
        RmrcMethod::JacobianInverse,
        RmrcMethod::ConstantJdInverse,
        RmrcMethod::ConstantJdTranspose,
        RmrcMethod::EsmSlide,
        RmrcMethod::EsmCode,
        RmrcMethod::DampedLeastSquares { mu: 0.1 },
        RmrcMethod::SvdThreshold { sigma_min: 1e-3 },
    ] {
        g.bench_function(m.label(), |b| {
            b.iter(|| black_box(rmrc_run(&arm, m, black_box(&q0), &rd, 1.0, &tspan, &solver).unwrap()))
        });
    }
    g.finish();
}

criterion_group!(benches, bench_sweep, bench_torque_sweep, bench_rmrc_run);
criterion_main!(benches);
