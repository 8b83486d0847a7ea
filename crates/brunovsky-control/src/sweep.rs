//! Parameter sweeps with rayon: many independent closed-loop runs, one row
//! of metrics per run, in a deterministic order whatever the thread count.
//!
//! - [`par_sweep`] is the engine: it maps a function over the points of one
//!   [`Shard`] in parallel and returns `(index, result)` in increasing index
//!   order (rayon's indexed `collect`, so the order never depends on
//!   scheduling), calling a progress callback `(done, total)` from the
//!   workers after each run (an `AtomicUsize` counter).
//! - [`Shard`] partitions `0..total` into `count` parts so a large sweep can
//!   run as independent jobs whose rows, concatenated and sorted by index,
//!   equal the unsharded sweep: [`ShardMode::Strided`] takes the indices
//!   `i` with `i % count == index`; [`ShardMode::Contiguous`] takes the block
//!   `[index * total / count, (index + 1) * total / count)` (block sizes differ
//!   by at most one).
//! - Concrete sweeps: [`rmrc_sweep`] (methods × gains × initial
//!   configurations × targets) and [`computed_torque_sweep`] (gains × initial
//!   configurations × mass errors), each giving [`RunMetrics`] per point.
//!
//! - Sweeps beyond one machine: [`scheduler_shard`] reads a shard from a
//!   scheduler's array variables (Slurm, Kubernetes Indexed Jobs, AWS Batch);
//!   a [`ShardTable`] is one shard's rows behind a header naming the sweep
//!   (a [`SweepDefinition`] hash), the shard and the count, written with
//!   [`write_atomic`]; [`merge_shards`] checks that all shards of one sweep are
//!   there once and gives the table the unsharded run writes.
//!
//! Each run is a pure function of its point, so a row is bit-for-bit the
//! same with 1 or 2 threads and in any shard; a random point takes its seed
//! from its global index ([`point_seed`]), never from a generator shared along
//! the shard, so it too is the same in any shard.

use std::sync::atomic::{AtomicUsize, Ordering};

use brunovsky_ode::Integrator;
use brunovsky_plants::TwoLinkArm;
use nalgebra::{Vector2, Vector4};
use rayon::prelude::*;

use crate::computed_torque::{ComputedTorque, mass_error, simulate_computed_torque};
use crate::error::ControlError;
use crate::rmrc::{RmrcMethod, rmrc_run};
use crate::trajectory::Trajectory;

mod scheduler;
mod shard_file;

pub use scheduler::{SCHEDULER_VARIABLES, Scheduler, scheduler_shard};
pub use shard_file::{
    ShardHeader, ShardTable, SweepDefinition, TableFormat, fnv1a64, merge_shards, write_atomic,
};

/// The seed of point `index` of a random sweep started from `seed`: the
/// `index`-th output (0-based) of [`brunovsky_sym::zero::SplitMix64`] started at
/// `seed`, computed in O(1) (the generator's state after `index + 1` steps is
/// `seed + (index + 1) * 0x9e3779b97f4a7c15`). A shard draws its points'
/// values from their own seeds, so a row does not depend on the shard count.
///
/// # Examples
/// ```
/// use brunovsky_control::point_seed;
/// let mut g = brunovsky_sym::zero::SplitMix64::new(42);
/// let stream: Vec<u64> = (0..5).map(|_| g.next_u64()).collect();
/// assert_eq!(stream[3], point_seed(42, 3));
/// ```
pub fn point_seed(seed: u64, index: usize) -> u64 {
    const GAMMA: u64 = 0x9e37_79b9_7f4a_7c15;
    brunovsky_sym::zero::SplitMix64::new(seed.wrapping_add((index as u64).wrapping_mul(GAMMA))).next_u64()
}

/// How a [`Shard`] picks its indices.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShardMode {
    /// Indices `i` with `i % count == index` (interleaved; balances runs whose
    /// cost varies smoothly along the grid).
    Strided,
    /// The block `[index * total / count, (index + 1) * total / count)`.
    Contiguous,
}

/// Part `index` of `count` of a sweep (`0 <= index < count`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    index: usize,
    count: usize,
    mode: ShardMode,
}

impl Shard {
    /// The whole sweep (`0` of `1`).
    pub const ALL: Shard = Shard {
        index: 0,
        count: 1,
        mode: ShardMode::Strided,
    };

    /// Part `index` of `count`.
    ///
    /// # Errors
    /// [`ControlError::InvalidParameter`] unless `count >= 1` and `index < count`.
    pub fn new(index: usize, count: usize, mode: ShardMode) -> Result<Self, ControlError> {
        if count == 0 || index >= count {
            return Err(ControlError::InvalidParameter {
                name: format!("shard {index} of {count}"),
                value: index as f64,
                valid: "count >= 1 and 0 <= index < count".into(),
            });
        }
        Ok(Shard { index, count, mode })
    }

    /// This shard's index.
    pub fn index(&self) -> usize {
        self.index
    }

    /// The number of shards.
    pub fn count(&self) -> usize {
        self.count
    }

    /// The mode.
    pub fn mode(&self) -> ShardMode {
        self.mode
    }

    /// The indices of `0..total` in this shard, increasing.
    pub fn indices(&self, total: usize) -> Vec<usize> {
        match self.mode {
            ShardMode::Strided => (self.index..total).step_by(self.count).collect(),
            ShardMode::Contiguous => {
                let a = self.index * total / self.count;
                let b = (self.index + 1) * total / self.count;
                (a..b).collect()
            }
        }
    }

    /// Whether index `i` of a sweep of `total` points is in this shard.
    pub fn contains(&self, i: usize, total: usize) -> bool {
        match self.mode {
            ShardMode::Strided => i < total && i % self.count == self.index,
            ShardMode::Contiguous => {
                i >= self.index * total / self.count && i < (self.index + 1) * total / self.count
            }
        }
    }
}

/// A progress callback `(done, total)`: called from the worker threads after
/// each run, `done` counting runs finished in this shard (in completion order).
pub type Progress<'a> = &'a (dyn Fn(usize, usize) + Sync);

/// Map `f(index, point)` over the points of `shard` in parallel (on the
/// current rayon pool: wrap the call in `ThreadPool::install` to choose the
/// thread count). Returns `(index, result)` in increasing index order.
///
/// # Examples
/// ```
/// use brunovsky_control::{par_sweep, Shard, ShardMode};
/// let pts: Vec<f64> = (0..10).map(f64::from).collect();
/// let all = par_sweep(&pts, Shard::ALL, None, |_, x| x * x);
/// let s1 = par_sweep(&pts, Shard::new(1, 3, ShardMode::Strided).unwrap(), None, |_, x| x * x);
/// assert_eq!(s1, vec![(1, 1.0), (4, 16.0), (7, 49.0)]);
/// assert_eq!(all.len(), 10);
/// ```
pub fn par_sweep<P, R, F>(points: &[P], shard: Shard, progress: Option<Progress<'_>>, f: F) -> Vec<(usize, R)>
where
    P: Sync,
    R: Send,
    F: Fn(usize, &P) -> R + Sync,
{
    let idx = shard.indices(points.len());
    let total = idx.len();
    let done = AtomicUsize::new(0);
    idx.par_iter()
        .map(|&i| {
            let r = f(i, &points[i]);
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Some(cb) = progress {
                cb(d, total);
            }
            (i, r)
        })
        .collect()
}

/// Metrics of one closed-loop run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunMetrics {
    /// `final_error < tol` (and the run did not fail).
    pub converged: bool,
    /// Final error: task-space $|r_d - r(q)|$ (RMRC, m) or joint-space $|q_d - q|$ (computed torque, rad).
    pub final_error: f64,
    /// First output time after which the error stays `<= tol`; `None` if it never settles.
    pub settling_time: Option<f64>,
    /// Largest input norm over the output times: $|\dot q|$ (RMRC, rad/s) or $|\tau|$ (N m).
    pub peak_u: f64,
    /// Smallest $\sigma_{\min}(J(q))$ over the output times (m).
    pub min_sigma: f64,
    /// The error message if the run failed (then the numbers are NaN).
    pub failure: Option<String>,
}

impl RunMetrics {
    /// Column names matching [`RunMetrics::csv_fields`].
    pub const CSV_HEADER: &'static str = "converged,final_error,settling_time,peak_u,min_sigma,failure";

    fn failed(e: &ControlError) -> Self {
        RunMetrics {
            converged: false,
            final_error: f64::NAN,
            settling_time: None,
            peak_u: f64::NAN,
            min_sigma: f64::NAN,
            failure: Some(e.to_string()),
        }
    }

    /// The metrics as CSV fields (`settling_time` empty when `None`, the
    /// failure message quoted).
    pub fn csv_fields(&self) -> String {
        format!(
            "{},{:e},{},{:e},{:e},{}",
            self.converged,
            self.final_error,
            self.settling_time.map(|t| t.to_string()).unwrap_or_default(),
            self.peak_u,
            self.min_sigma,
            self.failure
                .as_deref()
                .map(|m| format!("\"{}\"", m.replace('"', "'")))
                .unwrap_or_default()
        )
    }
}

/// The settling time of an error signal: the first `t[k]` such that
/// `err[j] <= tol` for all `j >= k`; `None` if the last value exceeds `tol`.
pub fn settling_time(t: &[f64], err: &[f64], tol: f64) -> Option<f64> {
    let last_bad = err.iter().rposition(|&e| e.is_nan() || e > tol);
    match last_bad {
        None => t.first().copied(),
        Some(k) if k + 1 < t.len().min(err.len()) => Some(t[k + 1]),
        Some(_) => None,
    }
}

/// One row of a sweep: the point's index in the full sweep, the point, its metrics.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRow<P> {
    /// Index in the full (unsharded) list of points.
    pub index: usize,
    /// The point.
    pub point: P,
    /// The metrics.
    pub metrics: RunMetrics,
}

/// `n` evenly spaced values from `a` to `b` inclusive (`[a]` when `n == 1`):
/// [`brunovsky_ode::decimal_linspace`], so the points of `0.1..0.5` are
/// `0.1, 0.2, 0.3, ...` (not `0.30000000000000004`).
pub fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    brunovsky_ode::decimal_linspace(a, b, n)
}

/// The grid of configurations $(q_1, q_2)$, $q_1$ varying slowest.
pub fn configuration_grid(q1: &[f64], q2: &[f64]) -> Vec<Vector2<f64>> {
    q1.iter()
        .flat_map(|&a| q2.iter().map(move |&b| Vector2::new(a, b)))
        .collect()
}

/// One RMRC run of a sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RmrcPoint {
    /// The law.
    pub method: RmrcMethod,
    /// The gain $\lambda$.
    pub lambda: f64,
    /// Initial configuration (rad).
    pub q0: Vector2<f64>,
    /// Target (m).
    pub rd: Vector2<f64>,
}

impl RmrcPoint {
    /// Column names matching [`RmrcPoint::csv_fields`].
    pub const CSV_HEADER: &'static str = "method,lambda,q0_1,q0_2,rd_x,rd_y";

    /// The point as CSV fields.
    pub fn csv_fields(&self) -> String {
        format!(
            "{},{},{},{},{},{}",
            self.method.label(),
            self.lambda,
            self.q0[0],
            self.q0[1],
            self.rd[0],
            self.rd[1]
        )
    }
}

/// The product methods × lambdas × initial configurations × targets, the
/// target varying fastest.
pub fn rmrc_grid(
    methods: &[RmrcMethod],
    lambdas: &[f64],
    q0s: &[Vector2<f64>],
    targets: &[Vector2<f64>],
) -> Vec<RmrcPoint> {
    let mut v = Vec::with_capacity(methods.len() * lambdas.len() * q0s.len() * targets.len());
    for &method in methods {
        for &lambda in lambdas {
            for &q0 in q0s {
                for &rd in targets {
                    v.push(RmrcPoint {
                        method,
                        lambda,
                        q0,
                        rd,
                    });
                }
            }
        }
    }
    v
}

/// Run [`rmrc_run`] for every point of `shard`, output at `tspan`; a run
/// converges when $|r_d - r(q(t_{end}))| <$ `tol` (m), and settles when
/// $|r_d - r(q)| \le$ `tol` from then on. A failed run (singular Jacobian,
/// unreachable target, integrator failure) is a row with `converged = false`
/// and the error message.
#[allow(clippy::too_many_arguments)]
pub fn rmrc_sweep<I: Integrator + Sync>(
    arm: &TwoLinkArm<f64>,
    points: &[RmrcPoint],
    tspan: &[f64],
    solver: &I,
    tol: f64,
    shard: Shard,
    progress: Option<Progress<'_>>,
) -> Vec<SweepRow<RmrcPoint>> {
    par_sweep(points, shard, progress, |_, p| {
        match rmrc_run(arm, p.method, &p.q0, &p.rd, p.lambda, tspan, solver) {
            Ok(run) => {
                let err: Vec<f64> = run.log.iter().map(|s| s.v.sqrt()).collect();
                RunMetrics {
                    converged: run.final_error < tol,
                    final_error: run.final_error,
                    settling_time: settling_time(&run.t, &err, tol),
                    peak_u: run.peak_rate(),
                    min_sigma: run.min_sigma(),
                    failure: None,
                }
            }
            Err(e) => RunMetrics::failed(&e),
        }
    })
    .into_iter()
    .map(|(index, metrics)| SweepRow {
        index,
        point: points[index],
        metrics,
    })
    .collect()
}

/// One computed-torque run of a sweep: gains, initial configuration (at
/// rest) and the plant's relative mass error with respect to the model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorquePoint {
    /// $k_1$ (1/s²).
    pub k1: f64,
    /// $k_2$ (1/s).
    pub k2: f64,
    /// Initial configuration, $\dot q(0) = 0$ (rad).
    pub q0: Vector2<f64>,
    /// The plant's masses and inertias are the model's times `1 + mass_error`.
    pub mass_error: f64,
}

impl TorquePoint {
    /// Column names matching [`TorquePoint::csv_fields`].
    pub const CSV_HEADER: &'static str = "k1,k2,q0_1,q0_2,mass_error";

    /// The point as CSV fields.
    pub fn csv_fields(&self) -> String {
        format!(
            "{},{},{},{},{}",
            self.k1, self.k2, self.q0[0], self.q0[1], self.mass_error
        )
    }
}

/// The product gains × initial configurations × mass errors, the mass error
/// varying fastest.
pub fn torque_grid(gains: &[(f64, f64)], q0s: &[Vector2<f64>], mass_errors: &[f64]) -> Vec<TorquePoint> {
    let mut v = Vec::with_capacity(gains.len() * q0s.len() * mass_errors.len());
    for &(k1, k2) in gains {
        for &q0 in q0s {
            for &mass_error in mass_errors {
                v.push(TorquePoint {
                    k1,
                    k2,
                    q0,
                    mass_error,
                });
            }
        }
    }
    v
}

/// Run the computed-torque loop (model `model`, plant = model with the
/// point's mass error, reference `reference`) for every point of `shard`,
/// output at `tspan`. Converged: $|q_d - q|(t_{end}) <$ `tol` (rad).
#[allow(clippy::too_many_arguments)]
pub fn computed_torque_sweep<I: Integrator + Sync, T: Trajectory<2> + Clone>(
    model: &TwoLinkArm<f64>,
    reference: &T,
    points: &[TorquePoint],
    tspan: &[f64],
    solver: &I,
    tol: f64,
    shard: Shard,
    progress: Option<Progress<'_>>,
) -> Vec<SweepRow<TorquePoint>> {
    par_sweep(points, shard, progress, |_, p| {
        let run = || -> Result<RunMetrics, ControlError> {
            let plant = TwoLinkArm::new(mass_error(model.params(), p.mass_error)?)?;
            let ctrl = ComputedTorque::new(model.clone(), p.k1, p.k2, reference.clone())?;
            let x0 = Vector4::new(p.q0[0], p.q0[1], 0.0, 0.0);
            let r = simulate_computed_torque(solver, &plant, &ctrl, &x0, tspan)?;
            let err: Vec<f64> = r.e.iter().map(|e| e.norm()).collect();
            let final_error = *err.last().unwrap_or(&f64::NAN);
            let min_sigma =
                r.x.iter()
                    .map(|x| plant.sigma_min(&Vector2::new(x[0], x[1])))
                    .fold(f64::INFINITY, f64::min);
            Ok(RunMetrics {
                converged: final_error < tol,
                final_error,
                settling_time: settling_time(&r.t, &err, tol),
                peak_u: r.peak_torque(),
                min_sigma,
                failure: None,
            })
        };
        run().unwrap_or_else(|e| RunMetrics::failed(&e))
    })
    .into_iter()
    .map(|(index, metrics)| SweepRow {
        index,
        point: points[index],
        metrics,
    })
    .collect()
}

/// A sweep table as CSV: `index,<point columns>,<metric columns>`, one line per row.
pub fn rmrc_csv(rows: &[SweepRow<RmrcPoint>]) -> String {
    let mut s = format!("index,{},{}\n", RmrcPoint::CSV_HEADER, RunMetrics::CSV_HEADER);
    for r in rows {
        s.push_str(&format!(
            "{},{},{}\n",
            r.index,
            r.point.csv_fields(),
            r.metrics.csv_fields()
        ));
    }
    s
}

/// [`rmrc_csv`] for a computed-torque sweep.
pub fn torque_csv(rows: &[SweepRow<TorquePoint>]) -> String {
    let mut s = format!("index,{},{}\n", TorquePoint::CSV_HEADER, RunMetrics::CSV_HEADER);
    for r in rows {
        s.push_str(&format!(
            "{},{},{}\n",
            r.index,
            r.point.csv_fields(),
            r.metrics.csv_fields()
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_indices() {
        for total in [0, 1, 7, 10, 11] {
            for count in 1..5 {
                for mode in [ShardMode::Strided, ShardMode::Contiguous] {
                    let mut all: Vec<usize> = (0..count)
                        .flat_map(|k| Shard::new(k, count, mode).unwrap().indices(total))
                        .collect();
                    for k in 0..count {
                        let s = Shard::new(k, count, mode).unwrap();
                        for i in 0..total {
                            assert_eq!(s.contains(i, total), s.indices(total).contains(&i));
                        }
                    }
                    all.sort_unstable();
                    assert_eq!(
                        all,
                        (0..total).collect::<Vec<_>>(),
                        "total {total}, count {count}, {mode:?}"
                    );
                }
            }
        }
        assert!(Shard::new(3, 3, ShardMode::Strided).is_err());
        assert!(Shard::new(0, 0, ShardMode::Contiguous).is_err());
    }

    #[test]
    fn point_seeds_are_the_generator_stream() {
        let mut g = brunovsky_sym::zero::SplitMix64::new(7);
        for i in 0..100 {
            assert_eq!(g.next_u64(), point_seed(7, i), "index {i}");
        }
    }

    #[test]
    fn settling_time_rules() {
        let t = [0.0, 1.0, 2.0, 3.0];
        assert_eq!(settling_time(&t, &[5.0, 0.5, 2.0, 0.1], 1.0), Some(3.0));
        assert_eq!(settling_time(&t, &[0.5, 0.5, 0.2, 0.1], 1.0), Some(0.0));
        assert_eq!(settling_time(&t, &[0.5, 0.5, 0.2, 1.1], 1.0), None);
        assert_eq!(settling_time(&t, &[0.5, f64::NAN, 0.2, 0.1], 1.0), Some(2.0));
    }

    #[test]
    fn progress_counts_every_run() {
        let pts: Vec<u32> = (0..50).collect();
        let calls = AtomicUsize::new(0);
        let max_done = AtomicUsize::new(0);
        let cb = |d: usize, total: usize| {
            assert_eq!(total, 17);
            calls.fetch_add(1, Ordering::Relaxed);
            max_done.fetch_max(d, Ordering::Relaxed);
        };
        let out = par_sweep(
            &pts,
            Shard::new(2, 3, ShardMode::Contiguous).unwrap(),
            Some(&cb),
            |i, p| {
                assert_eq!(i as u32, *p);
                p * 2
            },
        );
        assert_eq!(out.len(), 17);
        assert_eq!(out[0], (33, 66));
        assert_eq!(calls.load(Ordering::Relaxed), 17);
        assert_eq!(max_done.load(Ordering::Relaxed), 17);
    }
}
