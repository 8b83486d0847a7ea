//! Symbolic derivation of the flexible joint's full feedback-linearizing tuple via `brunovsky-lie`
//! (parameters symbolic): the same work as `benches/compare/sympy_derivation.py` (`tuple`), the whole
//! `Derivation::run` with its sampled checks (`full`), and compiling the tuple (`compile`).
//! The SymPy ratio comes from `cargo xtask bench-compare`.

#[path = "compare/fixture.rs"]
mod fixture;

use std::hint::black_box;

use brunovsky::lie::{Derivation, Region};
use brunovsky::sym::Expr;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

fn derivation(c: &mut Criterion) {
    let sys = fixture::system();
    let h = Expr::symbol(&sys.states()[1]);
    let region = Region::cube(4, -1.0, 1.0).expect("a region");
    let (_, _, fl) = fixture::derive(&sys);
    let mut g = c.benchmark_group("flexible_joint_derivation");
    g.bench_function(BenchmarkId::new("tuple", "n=4"), |b| {
        b.iter(|| fixture::derive(black_box(&sys)))
    });
    g.bench_function(BenchmarkId::new("full", "n=4"), |b| {
        b.iter(|| Derivation::run(black_box(&sys), Some(&h), &region).expect("runs"))
    });
    g.bench_function(BenchmarkId::new("compile_tuple", "n=4"), |b| {
        b.iter(|| fl.compile().expect("compiles"))
    });
    g.bench_function(BenchmarkId::new("compile_u", "n=4"), |b| {
        b.iter(|| fixture::compile_u(black_box(&fl)))
    });
    g.finish();
}

criterion_group!(benches, derivation);
criterion_main!(benches);
