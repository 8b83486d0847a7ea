//! Plant evaluation on the hot path (`f64`, no allocation), and the two-link
//! drift two ways in one run: the generic code with `S = f64`, and the
//! `ControlAffine` formulas (parameters bound) compiled by brunovsky-sym.
//!
//! `cargo bench -p brunovsky-plants --bench plants`

use std::hint::black_box;

use brunovsky_plants::{ControlAffinePlant, FlexibleJoint, TwoLinkArm};
use brunovsky_sym::compile;
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Vector2, Vector4};

fn two_link(c: &mut Criterion) {
    let arm = TwoLinkArm::default();
    let x = Vector4::new(0.3, 1.2, 1.0, -0.5);
    let tau = Vector2::new(0.5, -0.2);
    let mut g = c.benchmark_group("two_link");
    g.bench_function("xdot/generic_f64", |b| {
        b.iter(|| arm.xdot(black_box(&x), black_box(&tau)))
    });
    g.bench_function("drift/generic_f64", |b| b.iter(|| arm.drift(black_box(&x))));
    // the same drift from the symbolic model, parameters bound, compiled to a straight-line program
    let sys = arm.control_affine().bind_params();
    let compiled = compile(sys.f(), sys.states()).expect("drift compiles");
    let mut ev = compiled.evaluator();
    let mut out = [0.0; 4];
    g.bench_function("drift/compiled_expr", |b| {
        b.iter(|| {
            ev.eval(black_box(x.as_slice()), &mut out);
            out
        })
    });
    g.bench_function("ik_nearest", |b| {
        b.iter(|| {
            arm.ik_nearest(
                black_box(&Vector2::new(0.3, 1.1)),
                black_box(&Vector2::new(0.0, 1.0)),
            )
        })
    });
    g.bench_function("jacobian_inverse", |b| {
        b.iter(|| arm.jacobian_inverse(black_box(&Vector2::new(0.3, 1.2))))
    });
    g.finish();
}

fn flexible_joint(c: &mut Criterion) {
    let arm = FlexibleJoint::default();
    let x = Vector4::new(0.1, 0.2, 0.3, 0.4);
    let mut g = c.benchmark_group("flexible_joint");
    g.bench_function("xdot/generic_f64", |b| {
        b.iter(|| arm.xdot(black_box(&x), black_box(1.0)))
    });
    g.bench_function("drift/generic_f64", |b| b.iter(|| arm.drift(black_box(&x))));
    let sys = arm.control_affine().bind_params();
    let compiled = compile(sys.f(), sys.states()).expect("drift compiles");
    let mut ev = compiled.evaluator();
    let mut out = [0.0; 4];
    g.bench_function("drift/compiled_expr", |b| {
        b.iter(|| {
            ev.eval(black_box(x.as_slice()), &mut out);
            out
        })
    });
    g.finish();
}

criterion_group!(benches, two_link, flexible_joint);
criterion_main!(benches);
