//! Sweeps: identical rows with 1 and 2 threads, and the union of the shards
//! equals the unsharded sweep (both shard modes).

use brunovsky_control::Quintic;
use brunovsky_control::RmrcMethod;
use brunovsky_control::{
    Shard, ShardMode, SweepRow, computed_torque_sweep, configuration_grid, linspace, rmrc_grid, rmrc_sweep,
    torque_grid,
};
use brunovsky_ode::{DormandPrince45, colon};
use brunovsky_plants::TwoLinkArm;
use nalgebra::Vector2;

/// Rows compared through their `Debug` text: Rust prints floats with the
/// shortest round-trip representation, so equal text means bit-equal numbers,
/// and the NaNs of failed rows compare equal (which `==` on f64 would not).
fn same<T: std::fmt::Debug>(a: &[T], b: &[T]) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

fn pool(n: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap()
}

fn rmrc_points() -> Vec<brunovsky_control::RmrcPoint> {
    let q0s = configuration_grid(&linspace(-1.0, 1.0, 3), &linspace(0.3, 2.5, 3));
    let targets = [
        Vector2::new(0.0, 1.0),
        Vector2::new(1.0, 1.0),
        Vector2::new(2.5, 0.0),
    ];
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

fn run_rmrc(shard: Shard) -> Vec<SweepRow<brunovsky_control::RmrcPoint>> {
    let tspan = colon(0.0, 0.1, 10.0).unwrap();
    rmrc_sweep(
        &TwoLinkArm::default(),
        &rmrc_points(),
        &tspan,
        &DormandPrince45::ode45(),
        1e-3,
        shard,
        None,
    )
}

#[test]
fn rmrc_sweep_is_deterministic_across_thread_counts() {
    let one = pool(1).install(|| run_rmrc(Shard::ALL));
    let two = pool(2).install(|| run_rmrc(Shard::ALL));
    assert_eq!(one.len(), 81);
    assert!(same(&one, &two));
    assert!(one.windows(2).all(|w| w[0].index < w[1].index));
    // the unreachable target (2.5, 0) fails with the plant's error in every row
    let unreachable: Vec<_> = one.iter().filter(|r| r.point.rd[0] == 2.5).collect();
    assert_eq!(unreachable.len(), 27);
    assert!(
        unreachable
            .iter()
            .all(|r| !r.metrics.converged && r.metrics.failure.is_some())
    );
    // and J^-1 from inside the workspace converges to 1e-3 within 10 s for the reachable targets
    assert!(
        one.iter()
            .filter(|r| r.point.method == RmrcMethod::JacobianInverse && r.point.rd[0] < 2.0)
            .all(|r| r.metrics.converged),
    );
}

#[test]
fn rmrc_shards_union_equals_unsharded() {
    let all = pool(2).install(|| run_rmrc(Shard::ALL));
    for mode in [ShardMode::Strided, ShardMode::Contiguous] {
        let mut union: Vec<_> = (0..3)
            .flat_map(|k| run_rmrc(Shard::new(k, 3, mode).unwrap()))
            .collect();
        union.sort_by_key(|r| r.index);
        assert!(same(&union, &all), "{mode:?}");
    }
}

#[test]
fn torque_sweep_threads_and_shards() {
    let model = TwoLinkArm::default();
    let traj = Quintic::new(Vector2::new(0.0, 0.5), Vector2::new(1.0, -0.5), 0.0, 2.0).unwrap();
    let points = torque_grid(
        &[(25.0, 10.0), (100.0, 20.0)],
        &[Vector2::new(0.1, 0.4), Vector2::new(-0.1, 0.6)],
        &[0.0, 0.2],
    );
    let tspan = colon(0.0, 0.05, 4.0).unwrap();
    let solver = DormandPrince45::new(1e-8, 1e-10);
    let run = |shard| computed_torque_sweep(&model, &traj, &points, &tspan, &solver, 1e-3, shard, None);
    let one = pool(1).install(|| run(Shard::ALL));
    let two = pool(2).install(|| run(Shard::ALL));
    assert!(same(&one, &two));
    let mut union: Vec<_> = (0..2)
        .flat_map(|k| run(Shard::new(k, 2, ShardMode::Contiguous).unwrap()))
        .collect();
    union.sort_by_key(|r| r.index);
    assert!(same(&union, &one));
    // exact model converges; the final error with a 20 % mass error is larger
    for pair in one.chunks(2) {
        assert_eq!(pair[0].point.mass_error, 0.0);
        assert!(pair[0].metrics.converged, "{:?}", pair[0]);
        assert!(pair[1].metrics.final_error > pair[0].metrics.final_error);
    }
}
