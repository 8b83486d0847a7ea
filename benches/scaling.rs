//! `Derivation::run` (what `brunovsky analyze` runs, on the CLI's default region: every state in
//! `-2..2`, 64 seeded random points) on the `trig_chain` benchmark family of
//! `brunovsky_plants::families` (issue 13's strict-feedback chain with trigonometric products of
//! neighbours) at n = 4, 6, 8. Small sample size and measurement time, so the three sizes finish in
//! about a minute once the derivation scales; `BRUNOVSKY_SCALING_N=4,5` picks other sizes. The
//! comparison with SymPy, against n, is `cargo xtask bench-compare --scaling`.

use std::hint::black_box;
use std::time::Duration;

use brunovsky::lie::{Derivation, Region};
use brunovsky::plants::families::{Family, load_family};
use criterion::{BenchmarkId, Criterion, SamplingMode, criterion_group, criterion_main};

fn sizes() -> Vec<usize> {
    match std::env::var("BRUNOVSKY_SCALING_N") {
        Ok(v) => v
            .split(',')
            .map(|s| {
                s.trim()
                    .parse()
                    .expect("BRUNOVSKY_SCALING_N: comma-separated integers")
            })
            .collect(),
        Err(_) => vec![4, 6, 8],
    }
}

fn scaling(c: &mut Criterion) {
    let mut g = c.benchmark_group("trig_chain_derivation");
    // Flat sampling: every sample runs the same number of iterations (one, for the slow sizes).
    g.sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(10));
    for n in sizes() {
        let sys = load_family(Family::TrigChain, n).expect("a generated system");
        let region = Region::new(vec![(-2.0, 2.0); n])
            .expect("a region")
            .with_random(64, 1);
        let h = sys.outputs().first().cloned();
        g.bench_function(BenchmarkId::new("full", format!("n={n}")), |b| {
            b.iter(|| Derivation::run(black_box(&sys), h.as_ref(), &region).expect("runs"))
        });
    }
    g.finish();
}

criterion_group!(benches, scaling);
criterion_main!(benches);
