//! The feedback-linearizing controller and its closed-loop right-hand side
//! allocate nothing per call (after the first call in a thread, which sizes the
//! per-thread scratch). A counting global allocator in this test binary (one
//! test only, so no other test thread allocates meanwhile) checks it.

// A global allocator is an `unsafe impl`; this test binary is the only place that needs one.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::f64::consts::PI;

use brunovsky_control::IoLinearizingController;
use brunovsky_control::{FeedbackLinearizingController, LinearizedLoop, SineOutput};
use brunovsky_ode::Rhs;
use brunovsky_plants::{FlexibleJoint, Pendulum};
use brunovsky_sym::Expr;
use nalgebra::{Vector1, Vector2, Vector4};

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

#[test]
fn controller_and_loop_do_not_allocate_per_call() {
    let sys = FlexibleJoint::default().control_affine();
    let ctrl =
        FeedbackLinearizingController::<4>::with_poles(&sys, &sys.outputs()[0], &[-1.0, -2.0, -3.0, -4.0])
            .unwrap();
    let yd = SineOutput {
        offset: 0.0,
        amplitude: 0.5,
        omega: 1.0,
        phase: 0.0,
    };
    let mut lp = LinearizedLoop::new(&sys, &ctrl, Some(&yd)).unwrap();
    let psys = Pendulum::default().control_affine();
    let io =
        IoLinearizingController::<2, 1>::with_poles(&psys, &Expr::sym("x2"), &[-1.0], &[0.0, 0.0]).unwrap();
    let mut x = Vector4::new(PI / 6.0, PI / 3.0, 1.0, 2.0);
    let xp = Vector2::new(0.3, 0.1);
    // warm-up: sizes the per-thread scratch buffers
    let mut acc = ctrl.control(&x) + lp.eval(0.0, &x)[0] + io.tracking_control(&xp, &Vector1::new(0.5), 0.0);
    let before = ALLOCS.with(Cell::get);
    for i in 0..1000 {
        let t = i as f64 * 1e-3;
        acc += ctrl.control(&x);
        acc += ctrl.tracking_control(&x, &Vector4::new(0.1, 0.0, 0.0, 0.0), 0.0);
        let d = lp.eval(t, &x);
        x += d * 1e-6;
        acc += io.control(&xp) + io.tracking_control(&xp, &Vector1::new(0.5), 0.0);
    }
    let after = ALLOCS.with(Cell::get);
    assert!(acc.is_finite());
    assert_eq!(
        after - before,
        0,
        "{} allocations in 1000 iterations",
        after - before
    );
}
