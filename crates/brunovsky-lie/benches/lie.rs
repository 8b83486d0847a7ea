//! Benchmarks of brunovsky-lie: the full symbolic derivation for the
//! flexible-joint arm, and the compiled alpha(x) against the same alpha
//! written by hand in Rust.
//!
//! Run: `cargo bench -p brunovsky-lie -- --warm-up-time 1 --measurement-time 3`

#[path = "../tests/common/mod.rs"]
mod common;

use std::hint::black_box;

use brunovsky_lie::{
    FeedbackLinearization, RankTolerance, Region, ad_chain, check_linearizability, controllability,
    determinant, relative_degree,
};
use brunovsky_sym::Expr;
use criterion::{Criterion, criterion_group, criterion_main};

/// The full derivation, step by step: brackets, M and det M, relative degree,
/// T, alpha, beta, and alpha expanded and simplified.
fn derive(sys: &brunovsky_lie::ControlAffine) -> (Expr, Expr) {
    let ad = ad_chain(sys.f(), &sys.g()[0], 3, sys.states());
    let rows: Vec<Vec<Expr>> = (0..4)
        .map(|i| ad.iter().map(|c| c[i].clone()).collect())
        .collect();
    let det = determinant(&rows);
    let rd = relative_degree(sys, &Expr::sym("x2"), None, RankTolerance::default()).unwrap();
    assert_eq!(rd.r, 4);
    let fl = FeedbackLinearization::new(sys, &Expr::sym("x2")).unwrap();
    let expanded = fl.alpha.expand();
    let simplified = expanded.simplify();
    black_box(det);
    (simplified, fl.beta)
}

/// alpha(x) of the flexible joint at the default numbers, by hand:
/// with c = K/(J2 N), s = (-K + m g d sin x2)/J2, p = -F2/J2,
/// L_f^4 h = p c x3 + (m g d cos x2 / J2) x4^2 + p s x4 + c f3 + (s + p^2) f4, alpha = -J1 L_f^4 h / c.
#[inline(never)]
fn alpha_by_hand(x: &[f64; 4]) -> f64 {
    let (j1, j2, f1, f2, k, n, m, g, d) = (1.0, 1.0, 0.5, 0.5, 10.0, 2.0, 1.0, 9.81, 0.5);
    let (x1, x2, x3, x4) = (x[0], x[1], x[2], x[3]);
    let (s2, c2) = x2.sin_cos();
    let mgd = m * g * d;
    let c = k / (j2 * n);
    let s = (-k + mgd * s2) / j2;
    let p = -f2 / j2;
    let spring = x2 - x1 / n;
    let f3 = (-f1 * x3 - k / n * spring) / j1;
    let f4 = (-f2 * x4 - k * spring - mgd * c2) / j2;
    let l4 = p * c * x3 + mgd * c2 / j2 * x4 * x4 + p * s * x4 + c * f3 + (s + p * p) * f4;
    -j1 * l4 / c
}

fn bench_derivation(c: &mut Criterion) {
    let mut group = c.benchmark_group("derivation");
    let symbolic = common::flexible_joint(false);
    let numbers = common::flexible_joint(true);
    group.bench_function("flexible_joint_symbolic/n=4", |b| {
        b.iter(|| derive(black_box(&symbolic)))
    });
    group.bench_function("flexible_joint_numbers/n=4", |b| {
        b.iter(|| derive(black_box(&numbers)))
    });
    let region = Region::new(vec![
        (0.0, std::f64::consts::TAU),
        (0.0, std::f64::consts::TAU),
        (-2.0, 2.0),
        (-2.0, 2.0),
    ])
    .unwrap();
    let points = region.points().len();
    group.bench_function(
        format!("linearizability_check_symbolic/n=4,points={points}"),
        |b| {
            b.iter(|| check_linearizability(black_box(&symbolic), &region, RankTolerance::default()).unwrap())
        },
    );
    group.bench_function(format!("controllability_symbolic/n=4,points={points}"), |b| {
        b.iter(|| controllability(black_box(&symbolic), &region, RankTolerance::default()).unwrap())
    });
    group.finish();
}

fn bench_alpha(c: &mut Criterion) {
    let sys = common::flexible_joint(true);
    let fl = FeedbackLinearization::new(&sys, &Expr::sym("x2")).unwrap();
    let ct = fl.compile().unwrap();
    // the two agree before we time them
    let x0 = [0.52, 1.05, 1.0, 2.0];
    assert!((ct.alpha(&x0) - alpha_by_hand(&x0)).abs() < 1e-10 * (1.0 + alpha_by_hand(&x0).abs()));
    // a seeded set of states so the branch predictor and sin/cos see varied inputs
    let mut state = 0x1234_5678_u64;
    let xs: Vec<[f64; 4]> = (0..256)
        .map(|_| {
            let mut v = [0.0; 4];
            for vi in &mut v {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                *vi = ((state >> 11) as f64 / (1u64 << 53) as f64) * 4.0 - 2.0;
            }
            v
        })
        .collect();
    // the same alpha through brunovsky_sym's evaluator directly (no per-thread scratch lookup)
    let values: std::collections::HashMap<_, _> = common::FLEX_DEFAULTS
        .iter()
        .map(|(p, v)| {
            (
                brunovsky_sym::Symbol::new(p),
                brunovsky_sym::parse(&v.to_string()).unwrap(),
            )
        })
        .collect();
    let alpha_num = fl.alpha.subs(&values);
    let raw = brunovsky_sym::compile(&[alpha_num], sys.states()).unwrap();
    let mut ev = raw.evaluator();
    let mut group = c.benchmark_group("alpha_eval");
    group.bench_function("sym_evaluator_direct/256_states", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            let mut out = [0.0];
            for x in &xs {
                ev.eval(black_box(x), &mut out);
                acc += out[0];
            }
            acc
        })
    });
    group.bench_function("compiled/256_states", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for x in &xs {
                acc += ct.alpha(black_box(x));
            }
            acc
        })
    });
    group.bench_function("by_hand/256_states", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for x in &xs {
                acc += alpha_by_hand(black_box(x));
            }
            acc
        })
    });
    group.bench_function("compiled_alpha_beta_control/256_states", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for x in &xs {
                acc += ct.control(black_box(x), 0.5);
            }
            acc
        })
    });
    group.finish();
}

criterion_group!(benches, bench_derivation, bench_alpha);
criterion_main!(benches);
