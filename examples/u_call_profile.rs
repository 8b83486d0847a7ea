//! One controller call `u(x)` of the flexible joint, for instruction counts:
//! `valgrind --tool=callgrind --collect-atstart=no --toggle-collect='*profiled*'
//! target/release/examples/u_call_profile VARIANT N` runs N passes over 1024 seeded states
//! (`fixture::seeded_states(1024, 7)`, the states of bench-compare's `rust_controller` tasks) of
//! one variant inside `profiled`, so `callgrind_annotate` gives the instructions per call
//! (total / 1024 N). Variants: `derived` (`FeedbackLinearizingController::control`),
//! `tracking` (`tracking_control` at a fixed reference point), `hand` and `hand_tracking` (the
//! closed forms written by hand), `interp` (the same law on the interpreter, `FastProgram::interpreted`);
//! `rhs_derived` / `rhs_hand`: one closed-loop right-hand side (`LinearizedLoop::eval`, the
//! documented path, against `HandFlexJoint::closed_loop`) per state; `dp5_derived_1e-6`,
//! `dp5_hand_1e-6`, `dp5_derived_1e-9`, `dp5_hand_1e-9`: one 10 s DP5 run of the closed loop per
//! pass (then divide callgrind's total by N, not 1024 N).
//! Without valgrind it prints the per-call time of the variant (one sample, for orientation).

#[path = "../benches/compare/fixture.rs"]
mod fixture;

use std::hint::black_box;

use brunovsky::ode::Rhs;
use brunovsky::sym::FastProgram;
use fixture::HandFlexJoint;
use nalgebra::Vector4;

/// The measured region: `n` passes of `f`.
#[inline(never)]
fn profiled(f: &mut dyn FnMut() -> f64, n: usize) -> f64 {
    let mut acc = 0.0;
    for _ in 0..n {
        acc += f();
    }
    acc
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let variant = args.first().map_or("derived", String::as_str).to_string();
    let n: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(100);
    let sys = fixture::system();
    let (_, _, fl) = fixture::derive(&sys);
    let ctrl = fixture::derived_controller(&fl);
    let hand = HandFlexJoint::default();
    let interp = FastProgram::interpreted(ctrl.law_program().clone());
    if std::env::var_os("U_CALL_DUMP").is_some() {
        eprintln!("{:#?}", ctrl.law_program());
    }
    let states = fixture::seeded_states(1024, 7);
    let (yd, ydn) = (Vector4::new(1.0, 0.5, -0.25, 0.125), 0.75);
    let mut f: Box<dyn FnMut() -> f64> = match variant.as_str() {
        "derived" => Box::new(|| states.iter().map(|x| ctrl.control(black_box(x))).sum()),
        "tracking" => Box::new(|| {
            states
                .iter()
                .map(|x| ctrl.tracking_control(black_box(x), &yd, ydn))
                .sum()
        }),
        "hand" => Box::new(|| states.iter().map(|x| hand.u(black_box(x))).sum()),
        "hand_tracking" => Box::new(|| {
            states
                .iter()
                .map(|x| hand.u_tracking(black_box(x), &yd, ydn))
                .sum()
        }),
        "interp" => Box::new(|| {
            states
                .iter()
                .map(|x| {
                    let mut u = [0.0];
                    let args = [x[0], x[1], x[2], x[3], 0.0];
                    interp.call(black_box(&args), &mut u);
                    u[0]
                })
                .sum()
        }),
        "rhs_derived" => {
            let mut lp = fixture::derived_loop(&sys, &ctrl);
            let states = &states;
            Box::new(move || states.iter().map(|x| lp.eval(0.0, black_box(x)).sum()).sum())
        }
        "rhs_hand" => Box::new(|| states.iter().map(|x| hand.closed_loop(black_box(x)).sum()).sum()),
        v if v.starts_with("dp5_") => {
            let rtol = if v.ends_with("1e-9") { 1e-9 } else { 1e-6 };
            let x0 = Vector4::from(fixture::X0);
            if v.starts_with("dp5_derived") {
                let mut lp = fixture::derived_loop(&sys, &ctrl);
                Box::new(move || fixture::dp5_solve(rtol, rtol * 1e-3, &x0, &mut lp).final_state[0])
            } else {
                Box::new(move || {
                    fixture::dp5_run(rtol, rtol * 1e-3, &x0, |x| hand.closed_loop(x)).final_state[0]
                })
            }
        }
        other => {
            eprintln!(
                "u_call_profile: unknown variant `{other}` (derived, tracking, hand, hand_tracking, interp)"
            );
            std::process::exit(2);
        }
    };
    let t = std::time::Instant::now();
    let acc = profiled(&mut f, n);
    let per = t.elapsed().as_secs_f64() / (n * states.len()) as f64;
    println!("{variant}: {:.2} ns per call (sum {acc:e})", per * 1e9);
}
