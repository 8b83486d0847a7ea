//! Repeated Newton solves with one workspace allocate nothing. A counting global allocator in
//! this test binary (one test only, so no other test thread allocates meanwhile) checks it.

// A global allocator is an `unsafe impl`; this test binary is the only place that needs one.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use brunovsky_sym::{FnSystem, LineSearch, Newton, NewtonWorkspace};

struct Counting;
thread_local! {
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

#[test]
fn repeated_solves_do_not_allocate() {
    // x^2 + y^2 = 4, x y = 1
    let mut sys = FnSystem(
        |x: &[f64], f: &mut [f64]| {
            f[0] = x[0] * x[0] + x[1] * x[1] - 4.0;
            f[1] = x[0] * x[1] - 1.0;
        },
        |x: &[f64], _f: &mut [f64], j: &mut [f64]| {
            j[0] = 2.0 * x[0];
            j[1] = 2.0 * x[1];
            j[2] = x[1];
            j[3] = x[0];
        },
    );
    let mut ws = NewtonWorkspace::new(2);
    let searches = [
        LineSearch::Full,
        LineSearch::ARMIJO,
        LineSearch::Halving {
            max_trials: 30,
            accept_equal_at_tol: true,
        },
    ];
    let before = ALLOCS.with(|c| c.get());
    let mut converged = 0;
    for k in 0..100 {
        let mut x = [2.0 + 0.01 * k as f64, 0.3];
        let opts = Newton {
            line_search: searches[k % 3],
            ..Newton::default()
        };
        converged += usize::from(opts.solve(&mut sys, &mut x, &mut ws).unwrap().converged());
    }
    let after = ALLOCS.with(|c| c.get());
    assert_eq!(converged, 100);
    assert_eq!(after - before, 0, "allocations during 100 solves");
}
