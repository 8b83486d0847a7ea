//! The hot path allocates nothing: a counting global allocator (per thread, so parallel tests do not
//! disturb each other) checks that
//! - an adaptive `DormandPrince45` run and a fixed-step `Rk4` run with output only at the end
//!   allocate the same number of times for 1 s and for 10 s of the flexible-joint closed loop
//!   (so zero allocations per step; the constant is the output `Solution` itself);
//! - a compiled controller call (`brunovsky-control`'s `FeedbackLinearizingController::control`
//!   after its first call in a thread, which sizes the tuple's per-thread scratch, and
//!   `Evaluator::eval` of the derived `u(x)` compiled as one program) allocates nothing, nor does a
//!   right-hand-side evaluation of the generic derived loop `LinearizedLoop`.
// A global allocator is an `unsafe impl`; it only forwards to `System` and bumps a counter.
#![allow(unsafe_code)]

#[path = "../benches/compare/fixture.rs"]
mod fixture;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use brunovsky::ode::Rhs;
use brunovsky::ode::{DormandPrince45, Integrator, Rk4, Span};
use fixture::{DerivedU, HandFlexJoint, X0, compile_u, derive, derived_controller, derived_loop, system};
use nalgebra::Vector4;

struct Counting;

thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn bump() {
    // `try_with`: the allocator may run while this thread's locals are being torn down.
    let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: every method forwards to `System` with the caller's arguments unchanged.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        bump();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        bump();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        bump();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by `f` on this thread, and its result.
fn allocations<R>(f: impl FnOnce() -> R) -> (usize, R) {
    let before = ALLOCS.with(Cell::get);
    let r = f();
    (ALLOCS.with(Cell::get) - before, r)
}

#[test]
fn dp5_allocates_nothing_per_step() {
    let plant = HandFlexJoint::default();
    let x0 = Vector4::from(X0);
    let run = |t_end: f64| {
        let out = [t_end];
        let mut rhs = |_t: f64, x: &Vector4<f64>| plant.closed_loop(x);
        let span = Span::new(0.0, t_end).output_at(&out);
        let sol = DormandPrince45::new(1e-9, 1e-12)
            .integrate(&mut rhs, &x0, span)
            .expect("integrates");
        sol.stats.steps
    };
    let (a1, s1) = allocations(|| run(1.0));
    let (a10, s10) = allocations(|| run(10.0));
    assert!(
        s10 > s1 + 100,
        "10 s should take many more steps than 1 s: {s1} vs {s10}"
    );
    assert_eq!(a1, a10, "allocations: {a1} for {s1} steps, {a10} for {s10} steps");
}

#[test]
fn rk4_allocates_nothing_per_step() {
    let plant = HandFlexJoint::default();
    let x0 = Vector4::from(X0);
    let run = |t_end: f64| {
        let out = [t_end];
        let mut rhs = |_t: f64, x: &Vector4<f64>| plant.closed_loop(x);
        let span = Span::new(0.0, t_end).output_at(&out);
        Rk4::new(1e-3)
            .integrate(&mut rhs, &x0, span)
            .expect("integrates")
            .stats
            .steps
    };
    let (a1, s1) = allocations(|| run(1.0));
    let (a10, s10) = allocations(|| run(10.0));
    assert!(s10 >= 9 * s1, "steps: {s1} vs {s10}");
    assert_eq!(a1, a10, "allocations: {a1} for {s1} steps, {a10} for {s10} steps");
}

#[test]
fn compiled_controller_calls_allocate_nothing() {
    let sys = system();
    let (_, _, fl) = derive(&sys);
    let mut u = DerivedU::new(&compile_u(&fl));
    let ctrl = derived_controller(&fl);
    let mut lp = derived_loop(&sys, &ctrl);
    let states = fixture::seeded_states(500, 3);
    // The first call in this thread may size the per-thread scratch of CompiledTuple.
    let _ = ctrl.control(&states[0]);
    let (a, sum) = allocations(|| {
        states
            .iter()
            .map(|x| u.u(x) + ctrl.control(x) + lp.eval(0.0, x)[3])
            .sum::<f64>()
    });
    assert!(sum.is_finite());
    assert_eq!(
        a,
        0,
        "{a} allocations in {} controller and loop calls",
        3 * states.len()
    );
}

#[test]
fn the_counter_counts() {
    let (a, v) = allocations(|| vec![1.0f64; 16]);
    assert_eq!((a, v.len()), (1, 16));
    // Output at every step grows the solution's vectors: counted, so the tests above could fail.
    let plant = HandFlexJoint::default();
    let mut rhs = |_t: f64, x: &Vector4<f64>| plant.closed_loop(x);
    let (a1, _) =
        allocations(|| DormandPrince45::new(1e-9, 1e-12).solve(&mut rhs, 0.0, &Vector4::from(X0), 1.0));
    let (a10, _) =
        allocations(|| DormandPrince45::new(1e-9, 1e-12).solve(&mut rhs, 0.0, &Vector4::from(X0), 10.0));
    assert!(
        a10 > a1,
        "every-step output: {a1} allocations for 1 s, {a10} for 10 s"
    );
}

/// The run-time-dimension closed loop (a system file's path): `DynLinearizedLoop::eval_into`
/// allocates nothing, a DP45 solve of it through `integrate_dyn` allocates the same for 1 s and
/// 10 s (its stage buffers once per solve), and so does the one simulator `simulate_dyn`
/// joining the system's compiled plant and the controller as a control law.
#[test]
fn dyn_closed_loop_allocates_nothing_per_step() {
    use brunovsky::control::{AffineDynamics, DynLinearizedLoop, DynLinearizingController, simulate_dyn};
    use brunovsky::ode::{DSpan, DynRhs};
    use nalgebra::DVector;

    let sys = system();
    let (_, _, fl) = derive(&sys);
    let ctrl = DynLinearizingController::new(&fl, &fixture::GAINS).expect("the tuple compiles");
    let mut lp = DynLinearizedLoop::new(&sys, &ctrl, None).expect("the plant compiles");
    let states: Vec<DVector<f64>> = fixture::seeded_states(500, 3)
        .iter()
        .map(|x| DVector::from_column_slice(x.as_slice()))
        .collect();
    // The first call in this thread sizes the per-thread scratch of the controller's law.
    let _ = ctrl.control(states[0].as_slice());
    let mut dx = DVector::zeros(4);
    let (a, sum) = allocations(|| {
        let mut sum = 0.0;
        for x in &states {
            lp.eval_into(0.0, x, &mut dx);
            sum += dx[3] + ctrl.control(x.as_slice());
        }
        sum
    });
    assert!(sum.is_finite());
    assert_eq!(
        a,
        0,
        "{a} allocations in {} loop and controller calls",
        2 * states.len()
    );

    let x0 = DVector::from_column_slice(&X0);
    let mut solve = |t_end: f64| {
        let out = [t_end];
        DormandPrince45::new(1e-9, 1e-12)
            .integrate_dyn(&mut lp, &x0, DSpan::new(0.0, t_end).output_at(&out))
            .expect("integrates")
            .stats
            .steps
    };
    let (a1, s1) = allocations(|| solve(1.0));
    let (a10, s10) = allocations(|| solve(10.0));
    assert!(
        s10 > s1 + 100,
        "10 s should take many more steps than 1 s: {s1} vs {s10}"
    );
    assert_eq!(a1, a10, "allocations: {a1} for {s1} steps, {a10} for {s10} steps");

    let mut plant = AffineDynamics::new(&sys).expect("the plant compiles");
    let mut law = ctrl.clone();
    let mut sim = |t_end: f64| {
        simulate_dyn(
            &DormandPrince45::new(1e-9, 1e-12),
            &mut plant,
            &mut law,
            &X0,
            &[0.0, t_end],
        )
        .expect("simulates")
        .stats
        .steps
    };
    let (a1, s1) = allocations(|| sim(1.0));
    let (a10, s10) = allocations(|| sim(10.0));
    assert!(s10 > s1 + 100, "simulate_dyn steps: {s1} vs {s10}");
    assert_eq!(
        a1, a10,
        "simulate_dyn allocations: {a1} for {s1} steps, {a10} for {s10} steps"
    );
}
