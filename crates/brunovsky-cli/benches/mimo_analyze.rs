//! `brunovsky analyze FILE` (the command a user types; default options, text output) on the
//! multi-input scaling family `brunovsky_plants::families::coupled_chains_text(m, k)`: `m` coupled
//! trig chains of `k` states, `n = m k`. Each sample is a fresh process of the release binary, so
//! no memo table of one run helps the next; process start-up (about 1.3 ms) is inside the time.
//! Default sizes `m x k` = 2x3, 3x3, 2x5, 2x6, 3x4, 4x3 (6 to 12 states);
//! `BRUNOVSKY_MIMO_SIZES=2x3,3x4` picks others.
//!
//! Before the controllability matrix of several inputs stopped at its first full-rank prefix,
//! 3x4 and 4x3 did not finish in 6 GB (the whole `n x n m` matrix, `k < n`).

use std::path::PathBuf;
use std::process::Command;
use std::time::Duration;

use brunovsky_plants::families::coupled_chains_text;
use criterion::{BenchmarkId, Criterion, SamplingMode, criterion_group, criterion_main};

fn sizes() -> Vec<(usize, usize)> {
    let parse = |s: &str| -> (usize, usize) {
        let (m, k) = s
            .trim()
            .split_once('x')
            .expect("BRUNOVSKY_MIMO_SIZES: comma-separated MxK, e.g. 2x3,3x4");
        (
            m.parse().expect("BRUNOVSKY_MIMO_SIZES: M is an integer"),
            k.parse().expect("BRUNOVSKY_MIMO_SIZES: K is an integer"),
        )
    };
    match std::env::var("BRUNOVSKY_MIMO_SIZES") {
        Ok(v) => v.split(',').map(parse).collect(),
        Err(_) => vec![(2, 3), (3, 3), (2, 5), (2, 6), (3, 4), (4, 3)],
    }
}

fn analyze(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("brunovsky_mimo_bench_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    let mut g = c.benchmark_group("coupled_chains_analyze");
    g.sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(5));
    for (m, k) in sizes() {
        let text = coupled_chains_text(m, k).expect("a generated system");
        let file: PathBuf = dir.join(format!("coupled_chains_m{m}_k{k}.toml"));
        std::fs::write(&file, text).expect("the system file is written");
        let run = || {
            let out = Command::new(env!("CARGO_BIN_EXE_brunovsky"))
                .arg("analyze")
                .arg(&file)
                .output()
                .expect("brunovsky runs");
            assert!(
                out.status.success(),
                "brunovsky analyze {}: {}",
                file.display(),
                String::from_utf8_lossy(&out.stderr)
            );
            out.stdout.len()
        };
        g.bench_function(
            BenchmarkId::new(format!("m={m}"), format!("k={k} (n={})", m * k)),
            |b| b.iter(run),
        );
    }
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, analyze);
criterion_main!(benches);
