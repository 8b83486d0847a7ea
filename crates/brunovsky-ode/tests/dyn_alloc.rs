//! A run-time-sized solve allocates a constant number of times, not per step:
//! a counting global allocator (per thread) sees the same count for 1 s and
//! for 20 s of integration (hundreds of steps more) with output only at the
//! end, for each integrator; the constant is the stage buffers (once per
//! solve) and the returned `Solution`.
// A global allocator is an `unsafe impl`; it only forwards to `System` and bumps a counter.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use brunovsky_ode::{DSpan, Dop853, DormandPrince45, Integrator, Rk4};
use nalgebra::DVector;

struct Counting;

thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn bump() {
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

fn allocations<R>(f: impl FnOnce() -> R) -> (usize, R) {
    let before = ALLOCS.with(Cell::get);
    let r = f();
    (ALLOCS.with(Cell::get) - before, r)
}

/// A 10-state damped oscillator chain, written in place.
fn chain(_t: f64, y: &DVector<f64>, dy: &mut DVector<f64>) {
    let n = y.len();
    for i in 0..n {
        let left = if i > 0 { y[i - 1] } else { 0.0 };
        let right = if i + 1 < n { y[i + 1] } else { 0.0 };
        dy[i] = left - 2.0 * y[i] + right - 0.1 * y[i].sin();
    }
}

/// (allocations, accepted steps) of a solve to `t_end` with output at `t_end` only.
fn run<I: Integrator>(integ: &I, t_end: f64) -> (usize, usize) {
    let y0 = DVector::from_fn(10, |i, _| (i as f64 * 0.7).cos());
    let out = [t_end];
    let mut f = chain;
    let (n, sol) = allocations(|| {
        integ
            .integrate_dyn(&mut f, &y0, DSpan::new(0.0, t_end).output_at(&out))
            .expect("integrates")
    });
    (n, sol.stats.steps)
}

fn check<I: Integrator>(name: &str, integ: &I) {
    let (a1, s1) = run(integ, 1.0);
    let (a2, s2) = run(integ, 20.0);
    assert!(
        s2 > s1 + 50,
        "{name}: the long run must take many more steps ({s1} vs {s2})"
    );
    assert_eq!(
        a1, a2,
        "{name}: allocations must not grow with the steps ({s1} -> {s2} steps)"
    );
    // a constant: the stage and work buffers of one solve plus the output
    assert!(a1 <= 40, "{name}: {a1} allocations for one solve");
}

#[test]
fn dyn_solves_allocate_once_per_solve() {
    check("rk4", &Rk4::new(0.01));
    check("dp45", &DormandPrince45::new(1e-9, 1e-12));
    check("ode45", &DormandPrince45::ode45().with_max_step(0.01));
    check("dop853", &Dop853::new(1e-12, 1e-12).with_max_step(0.05));
}
