//! `cargo xtask <task>`: workspace chores.
//!
//! - `report [--out DIR] [--quick]`: build the report (`report.rs`).
//! - `bench-compare …`: benchmark comparisons (`bench_compare.rs`; `--scaling`: time against the
//!   state dimension, `bench_compare/scaling.rs`).
//! - `features`: check that the binaries and the workspace's tests resolve the same dependency
//!   features, so they share one build (`features.rs`).
//! - `slurm [--shards N]`: run `deploy/slurm/submit.sh` on a real Slurm and check the merged
//!   sweep against the unsharded run (`slurm.rs`); skipped with a message where Slurm is absent.

mod bench_compare;
mod features;
mod report;
mod slurm;

use std::path::PathBuf;
use std::process::ExitCode;

/// The workspace root: the parent of this crate's manifest directory.
fn project_root() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    dir.parent().map(PathBuf::from).unwrap_or(dir)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("report") => report::main(&project_root(), &args[1..]),
        Some("bench-compare") => bench_compare::main(&project_root(), &args[1..]),
        Some("slurm") => slurm::main(&project_root(), &args[1..]),
        Some("features") => features::main(&project_root(), &args[1..]),
        Some(other) => {
            eprintln!("xtask: unknown task `{other}`; valid tasks: report, bench-compare, features, slurm");
            ExitCode::from(2)
        }
        None => {
            eprintln!(
                "usage: cargo xtask report [--out DIR] [--quick] | cargo xtask bench-compare [..] | cargo xtask features | cargo xtask slurm [--shards N]"
            );
            ExitCode::from(2)
        }
    }
}
