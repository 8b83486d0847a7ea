//! The two concrete sweeps: RMRC convergence over a grid of initial
//! configurations and targets per method, and a computed-torque gain sweep
//! (k1, k2) with and without a 20 % mass error. Prints summaries; pass
//! `--csv` to print the full tables, `--shard k/n` to run one shard
//! (strided), `--threads N` to size the rayon pool.
//!
//! Run: `cargo run --release -p brunovsky-control --example sweeps -- --threads 2`

use std::sync::atomic::{AtomicUsize, Ordering};

use brunovsky_control::Quintic;
use brunovsky_control::RmrcMethod;
use brunovsky_control::{
    Shard, ShardMode, computed_torque_sweep, configuration_grid, linspace, rmrc_csv, rmrc_grid, rmrc_sweep,
    torque_csv, torque_grid,
};
use brunovsky_ode::{DormandPrince45, colon};
use brunovsky_plants::TwoLinkArm;
use nalgebra::Vector2;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let csv = args.iter().any(|a| a == "--csv");
    let value = |flag: &str| {
        args.iter()
            .position(|a| a == flag)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let shard = match value("--shard") {
        Some(s) => {
            let (k, n) = s.split_once('/').ok_or("--shard expects k/n")?;
            Shard::new(k.parse()?, n.parse()?, ShardMode::Strided)?
        }
        None => Shard::ALL,
    };
    let threads: usize = value("--threads").map(|s| s.parse()).transpose()?.unwrap_or(2);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;

    // RMRC: 12 x 8 initial configurations x 3 targets x 6 methods
    let arm = TwoLinkArm::default();
    let q0s = configuration_grid(
        &linspace(-std::f64::consts::PI, std::f64::consts::PI * 10.0 / 12.0, 12),
        &linspace(-2.8, 2.8, 8),
    );
    let targets = [
        Vector2::new(0.0, 1.0),
        Vector2::new(1.0, 1.0),
        Vector2::new(-1.2, 0.4),
    ];
    let methods = [
        RmrcMethod::JacobianInverse,
        RmrcMethod::ConstantJdInverse,
        RmrcMethod::ConstantJdTranspose,
        RmrcMethod::EsmCode,
        RmrcMethod::EsmSlide,
        RmrcMethod::DampedLeastSquares { mu: 0.1 },
    ];
    let points = rmrc_grid(&methods, &[1.0], &q0s, &targets);
    let tspan = colon(0.0, 0.1, 20.0)?;
    let done = AtomicUsize::new(0);
    let progress = |d: usize, total: usize| {
        if d * 10 / total > done.load(Ordering::Relaxed) {
            done.store(d * 10 / total, Ordering::Relaxed);
            eprintln!("rmrc sweep: {d}/{total}");
        }
    };
    let rows = pool.install(|| {
        rmrc_sweep(
            &arm,
            &points,
            &tspan,
            &DormandPrince45::ode45(),
            1e-3,
            shard,
            Some(&progress),
        )
    });
    println!(
        "RMRC sweep ({} runs in shard {}/{}): tol |r_d - r(20)| < 1e-3 m",
        rows.len(),
        shard.index(),
        shard.count()
    );
    println!(
        "{:<12} {:>6} {:>10} {:>8} {:>14}",
        "method", "runs", "converged", "failed", "mean settle s"
    );
    for m in methods {
        let rs: Vec<_> = rows.iter().filter(|r| r.point.method == m).collect();
        let conv = rs.iter().filter(|r| r.metrics.converged).count();
        let failed = rs.iter().filter(|r| r.metrics.failure.is_some()).count();
        let settle: Vec<f64> = rs.iter().filter_map(|r| r.metrics.settling_time).collect();
        let mean = if settle.is_empty() {
            f64::NAN
        } else {
            settle.iter().sum::<f64>() / settle.len() as f64
        };
        println!(
            "{:<12} {:>6} {:>10} {:>8} {:>14.2}",
            m.label(),
            rs.len(),
            conv,
            failed,
            mean
        );
    }
    if csv {
        print!("{}", rmrc_csv(&rows));
    }

    // Computed torque: gains x initial configurations x mass error
    let model = TwoLinkArm::default();
    let traj = Quintic::new(Vector2::new(0.0, 0.5), Vector2::new(1.0, -0.5), 0.0, 2.0)?;
    let mut gains = Vec::new();
    for k1 in [4.0, 16.0, 64.0, 256.0] {
        for zeta in [0.5, 1.0, 2.0] {
            gains.push((k1, 2.0 * zeta * f64::sqrt(k1)));
        }
    }
    let q0s = [
        Vector2::new(0.0, 0.5),
        Vector2::new(0.2, 0.2),
        Vector2::new(-0.2, 0.8),
    ];
    let tp = torque_grid(&gains, &q0s, &[0.0, 0.2]);
    let tspan = colon(0.0, 0.02, 6.0)?;
    let solver = DormandPrince45::new(1e-8, 1e-10);
    let trows =
        pool.install(|| computed_torque_sweep(&model, &traj, &tp, &tspan, &solver, 1e-3, shard, None));
    println!(
        "\nComputed-torque gain sweep ({} runs): tol |q_d - q|(6 s) < 1e-3 rad; rows from q0 = (0.2, 0.2) at rest",
        trows.len()
    );
    println!(
        "{:>6} {:>6} {:>6} {:>12} {:>12} {:>10}",
        "k1", "k2", "mass", "final |e|", "settle s", "peak|tau|"
    );
    for r in trows.iter().filter(|r| r.point.q0 == q0s[1]) {
        println!(
            "{:>6} {:>6.2} {:>6} {:>12.3e} {:>12} {:>10.2}",
            r.point.k1,
            r.point.k2,
            r.point.mass_error,
            r.metrics.final_error,
            r.metrics
                .settling_time
                .map(|t| format!("{t:.2}"))
                .unwrap_or_else(|| "-".into()),
            r.metrics.peak_u
        );
    }
    if csv {
        print!("{}", torque_csv(&trows));
    }
    Ok(())
}
