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

/// `brunovsky_sym::Newton` with one workspace: repeated solves of $T(x) = z$ on the compiled
/// tuple (its `t` and `jacobian` write into the solver's buffers) allocate nothing, for every
/// line search.
#[test]
fn repeated_newton_solves_on_the_compiled_tuple_do_not_allocate() {
    use brunovsky_sym::{FnSystem, LineSearch, Newton, NewtonWorkspace};
    let sys = common::flexible_joint(true);
    let fl = FeedbackLinearization::new(&sys, &Expr::sym("x2")).unwrap();
    let ct = fl.compile().unwrap();
    let target = [0.5, 1.0, 1.0, 2.0];
    let mut z = [0.0; 4];
    ct.t(&target, &mut z);
    let mut jac = [0.0; 16];
    ct.jacobian(&target, &mut jac); // sizes the per-thread scratch
    let mut ws = NewtonWorkspace::new(4);
    let searches = [
        LineSearch::Full,
        LineSearch::ARMIJO,
        LineSearch::Halving {
            max_trials: 30,
            accept_equal_at_tol: false,
        },
    ];
    COUNTING.with(|c| c.set(true));
    let before = ALLOCS.load(Ordering::Relaxed);
    let mut converged = 0;
    let mut worst = 0.0f64;
    for k in 0..60 {
        let mut sys = FnSystem(
            |x: &[f64], f: &mut [f64]| {
                ct.t(x, f);
                for (fi, zi) in f.iter_mut().zip(&z) {
                    *fi -= zi;
                }
            },
            |x: &[f64], _f: &mut [f64], j: &mut [f64]| ct.jacobian(x, j),
        );
        let mut x = [0.4 + 0.002 * k as f64, 0.9, 1.1, 1.9];
        let opts = Newton {
            tol: 1e-10,
            line_search: searches[k % 3],
            ..Newton::default()
        };
        if opts.solve(&mut sys, &mut x, &mut ws).is_ok_and(|r| r.converged()) {
            converged += 1;
            worst = x
                .iter()
                .zip(&target)
                .fold(worst, |m, (a, b)| m.max((a - b).abs()));
        }
    }
    let after = ALLOCS.load(Ordering::Relaxed);
    COUNTING.with(|c| c.set(false));
    assert_eq!(after - before, 0, "allocations in 60 Newton solves");
    assert_eq!(converged, 60);
    assert!(worst < 1e-8, "{worst}");
}
