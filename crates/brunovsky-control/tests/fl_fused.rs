//! `LinearizedLoop` and `FusedLinearizedLoop` (the closed loop compiled as one native program)
//! against the loop composed from its parts (compiled plant fed with the controller's `u`) along a
//! trajectory, in tracking and under model mismatch, and no allocation per call.
//! A counting global allocator in this test binary (one test only, so no other test thread
//! allocates meanwhile) checks the latter.

// A global allocator is an `unsafe impl`; this test binary is the only place that needs one.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::f64::consts::PI;

use brunovsky_control::{
    AffineDynamics, FeedbackLinearizingController, FusedLinearizedLoop, LinearizedLoop, OutputReference,
    SineOutput,
};
use brunovsky_lie::FeedbackLinearization;
use brunovsky_ode::{DormandPrince45, Integrator, Rhs};
use brunovsky_plants::{FlexibleJoint, FlexibleJointParams};
use brunovsky_sym::Backend;
use nalgebra::Vector4;

struct Counting;
thread_local! {
    // per thread: the harness runs other tests (and may allocate) on other threads.
    // const-initialized, no destructor: reading it never allocates
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: every call forwards unchanged to the system allocator; the counter has no effect on memory.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The loop composed by hand from its parts: the compiled plant fed with the controller's `u`
/// (what `LinearizedLoop` computed before it became one fused program).
fn composed(
    plant: &mut AffineDynamics,
    ctrl: &FeedbackLinearizingController<4>,
    reference: Option<&SineOutput>,
    t: f64,
    x: &Vector4<f64>,
) -> Vector4<f64> {
    let u = match reference {
        None => ctrl.control(x),
        Some(r) => {
            let (yd, ydn) = <SineOutput as OutputReference<4>>::eval(r, t);
            ctrl.tracking_control(x, &yd, ydn)
        }
    };
    let mut out = Vector4::zeros();
    plant.eval(x.as_slice(), &[u], out.as_mut_slice());
    out
}

/// Relative difference `|a - b| / (1 + |a|)`, componentwise maximum.
fn rel(a: &Vector4<f64>, b: &Vector4<f64>) -> f64 {
    (0..4)
        .map(|i| (a[i] - b[i]).abs() / (1.0 + a[i].abs()))
        .fold(0.0, f64::max)
}

#[test]
fn fused_loop_matches_generic_loop_and_does_not_allocate() {
    let sys = FlexibleJoint::default().control_affine();
    let poles = [-1.0, -2.0, -3.0, -4.0];
    let ctrl = FeedbackLinearizingController::<4>::with_poles(&sys, &sys.outputs()[0], &poles).unwrap();
    let mut plant = AffineDynamics::new(&sys).unwrap();
    let mut generic = LinearizedLoop::new(&sys, &ctrl, None).unwrap();
    assert_eq!(generic.backend(), Backend::Native);
    let mut fused = FusedLinearizedLoop::<4>::with_poles(&sys, &sys.outputs()[0], &poles).unwrap();
    assert_eq!(fused.backend(), Backend::Native);
    let lin = FeedbackLinearization::new(&sys, &sys.outputs()[0]).unwrap();
    let same = FusedLinearizedLoop::<4>::new(&lin, ctrl.gains()).unwrap();
    // bad input: typed errors, no panic
    assert!(FusedLinearizedLoop::<4>::with_poles(&sys, &sys.outputs()[0], &[-1.0, -2.0]).is_err());
    assert!(FusedLinearizedLoop::<3>::new(&lin, &nalgebra::Vector3::new(-1.0, -3.0, -3.0)).is_err());
    assert!(FusedLinearizedLoop::<4>::new(&lin, &Vector4::new(-24.0, f64::NAN, -35.0, -10.0)).is_err());
    assert_eq!(same.program().n_ops(), fused.program().n_ops());
    println!(
        "fused closed loop: {} ops, {} registers; LinearizedLoop: {} ops",
        fused.program().n_ops(),
        fused.program().workspace_len(),
        generic.program().n_ops()
    );

    // along the composed loop's trajectory (DP5 at rtol 1e-9, every step); tolerance: the same
    // field evaluated with another operation order and sharing, a few tens of roundings of
    // values up to ~1e2, far below 1e-12 relative to 1 + |x'|
    let x0 = Vector4::new(PI / 6.0, PI / 3.0, 1.0, 2.0);
    let mut reference = |t: f64, x: &Vector4<f64>| composed(&mut plant, &ctrl, None, t, x);
    let sol = DormandPrince45::new(1e-9, 1e-12)
        .solve(&mut reference, 0.0, &x0, 10.0)
        .unwrap();
    assert!(sol.y.len() > 50);
    let mut worst = 0.0f64;
    for (t, x) in sol.t.iter().zip(&sol.y) {
        let want = reference(*t, x);
        let (a, b) = (generic.eval(*t, x), fused.eval(*t, x));
        let d = rel(&want, &a).max(rel(&want, &b));
        worst = worst.max(d);
        assert!(
            d <= 1e-12,
            "t = {t}, x = {x:?}: composed {want:?}, LinearizedLoop {a:?}, fused {b:?}"
        );
    }
    println!("max relative difference along the trajectory: {worst:e}");
    // and the loops integrate to the same final state
    let sol_g = DormandPrince45::new(1e-9, 1e-12)
        .solve(&mut generic, 0.0, &x0, 10.0)
        .unwrap();
    let sol_f = DormandPrince45::new(1e-9, 1e-12)
        .solve(&mut fused, 0.0, &x0, 10.0)
        .unwrap();
    let (ya, yb, yc) = (
        sol.y.last().unwrap(),
        sol_f.y.last().unwrap(),
        sol_g.y.last().unwrap(),
    );
    assert!((ya - yb).amax() <= 1e-9, "final states {ya:?} vs {yb:?}");
    assert!((ya - yc).amax() <= 1e-9, "final states {ya:?} vs {yc:?}");

    // no allocation per call
    let mut x = x0;
    let mut acc = fused.eval(0.0, &x)[0];
    let before = ALLOCS.with(Cell::get);
    for i in 0..1000 {
        let d = fused.eval(i as f64 * 1e-3, &x);
        x += d * 1e-6;
        acc += d[3];
    }
    let after = ALLOCS.with(Cell::get);
    assert!(acc.is_finite());
    assert_eq!(after - before, 0, "{} allocations in 1000 calls", after - before);

    // tracking, and a plant whose parameters differ from the controller's model (the fused loop
    // folds each set into its own part)
    let yd = SineOutput {
        offset: 0.2,
        amplitude: 0.5,
        omega: 1.5,
        phase: 0.3,
    };
    let mut tracking = LinearizedLoop::new(&sys, &ctrl, Some(&yd)).unwrap();
    let other = FlexibleJoint::new(FlexibleJointParams {
        k: 13.0,
        ..Default::default()
    })
    .unwrap()
    .control_affine();
    let mut mismatch = LinearizedLoop::new(&other, &ctrl, Some(&yd)).unwrap();
    let mut other_plant = AffineDynamics::new(&other).unwrap();
    let mut r = brunovsky_sym::zero::SplitMix64::new(0x15_0c01);
    for _ in 0..200 {
        let x = Vector4::from_fn(|_, _| r.uniform(-2.0, 2.0));
        let t = r.uniform(0.0, 10.0);
        // the controller's one-program u against its compiled tuple (T, then alpha, beta);
        // the same error model as above
        let mut z = Vector4::zeros();
        ctrl.tuple().t(x.as_slice(), z.as_mut_slice());
        let want = ctrl.tuple().control(x.as_slice(), ctrl.gains().dot(&z));
        let got = ctrl.control(&x);
        assert!(
            (want - got).abs() <= 1e-12 * (1.0 + want.abs()),
            "u at {x:?}: {want} vs {got}"
        );
        let (y, yn) = <SineOutput as OutputReference<4>>::eval(&yd, t);
        let want = ctrl
            .tuple()
            .control(x.as_slice(), yn + ctrl.gains().dot(&(z - y)));
        let got = ctrl.tracking_control(&x, &y, yn);
        assert!(
            (want - got).abs() <= 1e-12 * (1.0 + want.abs()),
            "tracking u at {x:?}: {want} vs {got}"
        );
        let want = composed(&mut plant, &ctrl, Some(&yd), t, &x);
        let got = tracking.eval(t, &x);
        assert!(
            rel(&want, &got) <= 1e-12,
            "tracking at t = {t}, x = {x:?}: {want:?} vs {got:?}"
        );
        let want = composed(&mut other_plant, &ctrl, Some(&yd), t, &x);
        let got = mismatch.eval(t, &x);
        assert!(
            rel(&want, &got) <= 1e-12,
            "mismatch at t = {t}, x = {x:?}: {want:?} vs {got:?}"
        );
        // the mismatch is real
        assert!(rel(&want, &tracking.eval(t, &x)) > 1e-9);
    }
}

#[test]
fn in_place_evaluation_is_the_returned_value_bit_for_bit() {
    // The integrators call `Rhs::eval_into`, which the loops implement in place; it must be
    // `eval` exactly, and a solve through it the solve of a closure around `eval`.
    let sys = FlexibleJoint::default().control_affine();
    let poles = [-1.0, -2.0, -3.0, -4.0];
    let ctrl = FeedbackLinearizingController::<4>::with_poles(&sys, &sys.outputs()[0], &poles).unwrap();
    let yd = SineOutput {
        offset: 0.2,
        amplitude: 0.5,
        omega: 1.5,
        phase: 0.3,
    };
    let mut regulating = LinearizedLoop::new(&sys, &ctrl, None).unwrap();
    let mut tracking = LinearizedLoop::new(&sys, &ctrl, Some(&yd)).unwrap();
    let mut fused = FusedLinearizedLoop::<4>::with_poles(&sys, &sys.outputs()[0], &poles).unwrap();
    let bits = |v: &Vector4<f64>| v.map(f64::to_bits);
    let mut r = brunovsky_sym::zero::SplitMix64::new(0x15_0c02);
    let mut dy = Vector4::repeat(f64::NAN);
    for _ in 0..200 {
        let x = Vector4::from_fn(|_, _| r.uniform(-2.0, 2.0));
        let t = r.uniform(0.0, 10.0);
        let loops: [&mut dyn Rhs<4>; 3] = [&mut regulating, &mut tracking, &mut fused];
        for (i, lp) in loops.into_iter().enumerate() {
            let want = lp.eval(t, &x);
            dy.fill(f64::NAN);
            lp.eval_into(t, &x, &mut dy);
            assert_eq!(bits(&dy), bits(&want), "loop {i} at t = {t}, x = {x:?}");
        }
    }
    let x0 = Vector4::new(PI / 6.0, PI / 3.0, 1.0, 2.0);
    let dp5 = DormandPrince45::new(1e-9, 1e-12);
    let in_place = dp5.solve(&mut tracking, 0.0, &x0, 10.0).unwrap();
    let mut returned = LinearizedLoop::new(&sys, &ctrl, Some(&yd)).unwrap();
    let mut by_value = |t: f64, x: &Vector4<f64>| returned.eval(t, x);
    let copied = dp5.solve(&mut by_value, 0.0, &x0, 10.0).unwrap();
    assert_eq!(in_place.t.len(), copied.t.len());
    for ((t, a), b) in in_place.t.iter().zip(&in_place.y).zip(&copied.y) {
        assert_eq!(bits(a), bits(b), "t = {t}");
    }

    // and no allocation per in-place call
    let before = ALLOCS.with(Cell::get);
    let mut x = x0;
    for i in 0..1000 {
        regulating.eval_into(i as f64 * 1e-3, &x, &mut dy);
        x += dy * 1e-6;
        tracking.eval_into(i as f64 * 1e-3, &x, &mut dy);
    }
    let after = ALLOCS.with(Cell::get);
    assert!(x.iter().all(|v| v.is_finite()));
    assert_eq!(after - before, 0, "{} allocations in 2000 calls", after - before);
}
