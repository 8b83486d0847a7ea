//! The compiled tuple allocates nothing per call (after the first call on a thread
//! sizes its scratch buffer): counted with a global allocator in this test binary, on the
//! test's own thread only (the harness's threads may allocate at any time, e.g. under load).

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use brunovsky_lie::FeedbackLinearization;
use brunovsky_sym::Expr;

struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    // const-initialized, no destructor: reading it never allocates
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

// `GlobalAlloc` is an unsafe trait: this test-only allocator forwards every call unchanged to
// `System` (which upholds the trait's contract) and counts the allocations.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.try_with(Cell::get).unwrap_or(false) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn compiled_tuple_evaluation_does_not_allocate() {
    let sys = common::flexible_joint(true);
    let fl = FeedbackLinearization::new(&sys, &Expr::sym("x2")).unwrap();
    let ct = fl.compile().unwrap();
    let mut x = [0.5, 1.0, 1.0, 2.0];
    let mut z = [0.0; 4];
    let mut back = [0.0; 4];
    let mut jac = [0.0; 16];
    // first calls size the per-thread scratch
    ct.t(&x, &mut z);
    ct.jacobian(&x, &mut jac);
    let _ = ct.inverse_closed_form(&z, &mut back);
    let _ = ct.alpha_beta(&x);
    COUNTING.with(|c| c.set(true));
    let before = ALLOCS.load(Ordering::Relaxed);
    let mut acc = 0.0;
    for i in 0..1000 {
        x[0] = 0.001 * i as f64;
        ct.t(&x, &mut z);
        acc += ct.alpha(&x) + ct.beta(&x) + ct.control(&x, 0.1);
        ct.jacobian(&x, &mut jac);
        assert!(ct.inverse_closed_form(&z, &mut back));
        acc += back[0] + jac[0];
    }
    let after = ALLOCS.load(Ordering::Relaxed);
    COUNTING.with(|c| c.set(false));
    assert!(acc.is_finite());
    assert_eq!(after - before, 0, "allocations during 1000 evaluations");
}
