//! The Rust side of `cargo xtask bench-compare`: times, with `std::time::Instant` and medians of
//! repeats, the same work as the Python references in `benches/compare/`, and prints one JSON
//! object per line (JSON Lines) on stdout:
//! `{"task": str, "seconds": median, "repeats": int, "samples": [..], "iters_per_sample": int, ...}`.
//!
//! Run: `cargo run --release --example bench_compare [-- --quick] [--only PREFIX]... [--profile N]`
//! (`--profile N`: no timing, each selected task's work runs N times inside `profiled`, for callgrind).
//!
//! Tasks (the flexible joint of seed 000, default parameters, `x0 = (pi/6, pi/3, 1, 2)`,
//! `k = (-24, -50, -35, -10)`, 10 s):
//! - `rust_derivation`: what `sympy_derivation.py` does, with `brunovsky-lie` on symbolic parameters
//!   (`ad_f^k g`, `det M`, involutivity brackets and their symbolic rank, relative degree, `T`,
//!   `alpha`, `beta`; `FeedbackLinearization::new` also derives `dT/dx` and a closed-form inverse);
//! - `rust_derivation_full`: `Derivation::run` (adds the sampled checks, the output search, the
//!   normal-form check and the round trip) — more work than SymPy does;
//! - `rust_compile_tuple`: compiling the tuple with the parameters folded in;
//! - `rust_controller_{derived,derived_u,hand}_call`: one controller call `u(x)`: `derived` is
//!   `brunovsky-control`'s `FeedbackLinearizingController::control` (the law as one native program,
//!   arguments on the stack, no scratch), `derived_u` the same `u` compiled by the fixture and run
//!   on the interpreter, `hand` the closed form written out;
//!   `rust_controller_tracking_{derived,hand}_call` the same for tracking (`tracking_control` at a
//!   fixed reference point);
//! - `rust_dp5_{derived,derived_u,hand}_rtol{1e-06,1e-09}`: one closed loop with `DormandPrince45`
//!   (standard control), output at every step as `solve_ivp`, with `nfev` and the final state;
//!   `derived` is `LinearizedLoop` (plant and controller fused into one native program);
//! - `rust_dp5_composed_rtol{1e-06,1e-09}`: the compiled plant fed with
//!   `FeedbackLinearizingController::control` (what `LinearizedLoop` was before it became one fused
//!   native program);
//! - `rust_jit_compile`: Cranelift code generation of the fused closed-loop program;
//!   `rust_jit_compile_fj_programs`: of both native programs of the documented path (the
//!   controller's law and the fused closed loop);
//! - `codegen_{c,rust}_{u,hand}_call`: one call of the generated controller (`generate_folded`,
//!   the library function `brunovsky codegen --lang c|rust --fold` prints, gains `k` above;
//!   `codegen_params_*` the same with `generate`, parameters and gain as named constants) compiled with `cc -std=c99 -O2` /
//!   `rustc -O` into the drivers `benches/compare/codegen_driver.{c,rs}`, and of the closed form
//!   written by hand in the same language in the same driver, over the same 1024 seeded states
//!   (alternating samples); skipped with a note on stderr when `cc` or `rustc` is missing;
//! - `rust_dp5_fused_rtol{1e-06,1e-09}`: the same loop with `FusedLinearizedLoop` (the regulated
//!   closed loop `f + g (alpha + beta k^T T)` compiled from the expressions as one program);
//! - `rust_rhs_{derived,fused,hand}_call`: one right-hand-side evaluation of the closed loop
//!   (`LinearizedLoop`, `FusedLinearizedLoop`, hand-written) over seeded states;
//! - `ode_solvers_dopri5_hand_rtol{..}`: the same loop with `ode_solvers::Dopri5`;
//! - `rust_rmrc_ex{1,2}_{jinv,jd_inv,jd_t,esm_slide,esm_code}`: one RMRC run of the slides (ode45
//!   mode, `0:0.1:20`) per method (a run that stops at a singularity is skipped);
//! - `rust_sweep_threads{1,2}` (`LinearizedLoop`) and `rust_sweep_hand_threads{1,2}` (hand-written
//!   loop): 10^4 closed loops from seeded initial states, rayon pools of 1 and 2 (alternating), with
//!   `cpu_per_wall` (process CPU seconds per wall second while timing: below the thread count
//!   when other processes hold the cores).

#[path = "../benches/compare/fixture.rs"]
mod fixture;

use std::fmt::Write as _;
use std::hint::black_box;
use std::time::Instant;

use brunovsky::control::AffineDynamics;
use brunovsky::lie;
use brunovsky::ode::Rhs;
use brunovsky::sym::{Evaluate, Expr, FastProgram, NativeProgram};
use fixture::{
    DerivedU, HandFlexJoint, RunStats, T_END, TOLS, X0, compile_u, derive, derived_controller, derived_loop,
    dp5_run, dp5_solve, fused_loop, system,
};
use nalgebra::Vector4;
use rayon::prelude::*;

/// One measurement: per-iteration seconds of each sample, median first.
struct Timing {
    seconds: f64,
    samples: Vec<f64>,
    iters: usize,
}

impl Timing {
    /// The median of per-iteration `samples` (batches of `iters`).
    fn from_samples(samples: Vec<f64>, iters: usize) -> Timing {
        let mut s = samples.clone();
        s.sort_by(f64::total_cmp);
        let n = s.len();
        let seconds = if n % 2 == 1 {
            s[n / 2]
        } else {
            0.5 * (s[n / 2 - 1] + s[n / 2])
        };
        Timing {
            seconds,
            samples,
            iters,
        }
    }
}

/// With `--profile N`: every measurement runs its closure exactly `N` times inside [`profiled`], for
/// `valgrind --tool=callgrind --collect-atstart=no --toggle-collect='*profiled*'`.
static PROFILE_ITERS: std::sync::OnceLock<usize> = std::sync::OnceLock::new();

/// The region a profile collects: `n` calls of `f`.
#[inline(never)]
fn profiled(f: &mut dyn FnMut(), n: usize) {
    for _ in 0..n {
        f();
    }
}

/// Time `f`: calibrate a batch lasting at least `min_sample` seconds, then `repeats` batches.
fn measure(mut f: impl FnMut(), min_sample: f64, repeats: usize) -> Timing {
    if let Some(&n) = PROFILE_ITERS.get() {
        let t = Instant::now();
        profiled(&mut f, n);
        let s = t.elapsed().as_secs_f64() / n as f64;
        return Timing {
            seconds: s,
            samples: vec![s],
            iters: n,
        };
    }
    f(); // warm-up
    let mut iters = 1usize;
    loop {
        let t = Instant::now();
        for _ in 0..iters {
            f();
        }
        let e = t.elapsed().as_secs_f64();
        if e >= min_sample || iters >= 1 << 28 {
            break;
        }
        let grow = if e > 0.0 {
            (min_sample / e * 1.2).ceil() as usize
        } else {
            16
        };
        iters = iters.saturating_mul(grow.clamp(2, 16));
    }
    let samples: Vec<f64> = (0..repeats)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..iters {
                f();
            }
            t.elapsed().as_secs_f64() / iters as f64
        })
        .collect();
    Timing::from_samples(samples, iters)
}

/// A JSON value for the output lines.
enum V {
    N(f64),
    S(String),
    A(Vec<f64>),
}

fn emit(task: &str, t: &Timing, extra: &[(&str, V)]) {
    let mut s = format!(
        "{{\"task\": \"{task}\", \"seconds\": {:e}, \"repeats\": {}, ",
        t.seconds,
        t.samples.len()
    );
    let samples: Vec<String> = t.samples.iter().map(|x| format!("{x:e}")).collect();
    let _ = write!(
        s,
        "\"samples\": [{}], \"iters_per_sample\": {}",
        samples.join(", "),
        t.iters
    );
    for (k, v) in extra {
        let _ = match v {
            V::N(x) => write!(s, ", \"{k}\": {x:e}"),
            V::S(x) => write!(s, ", \"{k}\": \"{x}\""),
            V::A(a) => {
                let a: Vec<String> = a.iter().map(|x| format!("{x:e}")).collect();
                write!(s, ", \"{k}\": [{}]", a.join(", "))
            }
        };
    }
    s.push('}');
    println!("{s}");
}

fn run_extra(r: &RunStats, rtol: f64, atol: f64, controller: &str) -> Vec<(&'static str, V)> {
    vec![
        ("controller", V::S(controller.into())),
        ("rtol", V::N(rtol)),
        ("atol", V::N(atol)),
        ("t_end", V::N(T_END)),
        ("nfev", V::N(r.nfev as f64)),
        ("n_accepted", V::N(r.accepted as f64)),
        ("n_rejected", V::N(r.rejected as f64)),
        ("final_state", V::A(r.final_state.to_vec())),
    ]
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let quick = args.iter().any(|a| a == "--quick");
    // every `--only PREFIX` (repeatable): the tasks whose names start with one of them
    let only: Vec<String> = args
        .iter()
        .zip(args.iter().skip(1))
        .filter(|(a, _)| *a == "--only")
        .map(|(_, p)| p.clone())
        .collect();
    if let Some(n) = args
        .iter()
        .position(|a| a == "--profile")
        .and_then(|i| args.get(i + 1))
    {
        let n: usize = n.parse().expect("--profile N: a positive number of iterations");
        PROFILE_ITERS.set(n.max(1)).expect("set once");
    }
    let want = |task: &str| only.is_empty() || only.iter().any(|p| task.starts_with(p.as_str()));
    // Sample length and repeats: medians of 9 (3 with --quick) samples of >= 50 ms (20 ms).
    let (min_sample, reps) = if quick { (0.02, 3) } else { (0.05, 9) };

    let sys = system();
    let (_, _, fl) = derive(&sys);
    let plant = HandFlexJoint::default();
    let x0 = Vector4::from(X0);

    if want("rust_derivation") {
        let t = measure(|| drop(black_box(derive(black_box(&sys)))), min_sample, reps);
        let (det_m, ranks, fl) = derive(&sys);
        let ok = ranks.iter().all(|r| *r == Some(3)) && fl.relative_degree.r == 4;
        assert!(ok, "derivation: ranks {ranks:?}, r = {}", fl.relative_degree.r);
        emit(
            "rust_derivation",
            &t,
            &[
                ("det_M", V::S(det_m.to_string())),
                ("alpha_nodes", V::N(fl.alpha.node_count() as f64)),
            ],
        );
    }
    if want("rust_derivation_full") {
        let region = lie::Region::cube(4, -1.0, 1.0).expect("a region");
        let h = Expr::symbol(&sys.states()[1]);
        let t = measure(
            || {
                drop(black_box(
                    lie::Derivation::run(&sys, Some(&h), &region).expect("runs"),
                ))
            },
            min_sample,
            reps,
        );
        emit("rust_derivation_full", &t, &[]);
    }
    let states_fj = fixture::seeded_states(1024, 5);
    if want("rust_jit_compile") {
        // native code generation of the fused closed loop (flexible joint), alone
        let prog = derived_loop(&sys, &derived_controller(&fl)).program().clone();
        let t = measure(
            || drop(black_box(NativeProgram::new(black_box(&prog)).expect("JIT"))),
            min_sample,
            reps,
        );
        emit("rust_jit_compile", &t, &[("ops", V::N(prog.n_ops() as f64))]);
        // both native programs of the flexible joint's documented path: the controller's law
        // (FeedbackLinearizingController::control) and the fused closed loop (LinearizedLoop)
        let ctrl = derived_controller(&fl);
        let law = ctrl.law_program().clone();
        let t = measure(
            || {
                drop(black_box(NativeProgram::new(black_box(&law)).expect("JIT")));
                drop(black_box(NativeProgram::new(black_box(&prog)).expect("JIT")));
            },
            min_sample,
            reps,
        );
        emit(
            "rust_jit_compile_fj_programs",
            &t,
            &[
                ("ops", V::N((law.n_ops() + prog.n_ops()) as f64)),
                ("law_ops", V::N(law.n_ops() as f64)),
            ],
        );
    }
    if want("rust_jit_compile_family") {
        // native compilation of the closed loop (LinearizedLoop's fused program) of two members
        // of the scaling families, the largest programs a quick run derives
        use brunovsky::control::{FeedbackLinearizingController, LinearizedLoop};
        use brunovsky::plants::families::{Family, load_family};
        for family in [Family::TrigChain, Family::PolyChain] {
            const N: usize = 8;
            let fsys = load_family(family, N).expect("family member");
            let lin = lie::FeedbackLinearization::new(&fsys, &fsys.outputs()[0]).expect("r = n");
            let ctrl =
                FeedbackLinearizingController::<N>::new(&lin, nalgebra::SVector::<f64, N>::repeat(-1.0))
                    .expect("compiles");
            let prog = LinearizedLoop::new(&fsys, &ctrl, None)
                .expect("loop")
                .program()
                .clone();
            let t = measure(
                || drop(black_box(NativeProgram::new(black_box(&prog)).expect("JIT"))),
                min_sample,
                reps,
            );
            emit(
                &format!("rust_jit_compile_family_{}{N}", family.name()),
                &t,
                &[("ops", V::N(prog.n_ops() as f64))],
            );
        }
    }
    if want("rust_lyapunov_fj") {
        // the program lyapunov's CompiledField evaluates in Newton and in plant simulations:
        // F = f + g u and its Jacobian over (x, u, params), on the interpreter (its first
        // JIT_AFTER_EVALUATIONS calls) and on native code (after)
        let mut field: Vec<Expr> = Vec::new();
        for i in 0..4 {
            field.push(sys.f()[i].clone() + sys.g()[0][i].clone() * Expr::symbol(&sys.inputs()[0]));
        }
        let mut all = field.clone();
        all.extend(
            brunovsky::sym::jacobian(&field, sys.states())
                .into_iter()
                .flatten(),
        );
        let mut inputs = sys.states().to_vec();
        inputs.extend(sys.inputs().iter().cloned());
        let mut args = vec![0.0; 5];
        for (p, v) in sys.params() {
            inputs.push(p.clone());
            args.push(v.expect("bound"));
        }
        let prog = brunovsky::sym::compile(&all, &inputs).expect("compiles");
        for (task, fast) in [
            (
                "rust_lyapunov_fj_interp_call",
                FastProgram::interpreted(prog.clone()),
            ),
            ("rust_lyapunov_fj_native_call", FastProgram::new(prog.clone())),
        ] {
            let mut ws = vec![0.0; fast.scratch_len()];
            let mut out = vec![0.0; fast.n_outputs()];
            let mut t = measure(
                || {
                    let mut acc = 0.0;
                    for x in &states_fj {
                        args[..4].copy_from_slice(x.as_slice());
                        fast.eval(black_box(&args), &mut ws, &mut out);
                        acc += out[0];
                    }
                    black_box(acc);
                },
                min_sample,
                reps,
            );
            scale(&mut t, states_fj.len() as f64);
            emit(task, &t, &[("ops", V::N(prog.n_ops() as f64))]);
        }
    }
    if want("codegen") {
        match codegen_rows(&sys, quick) {
            Ok(lines) => lines.iter().for_each(|l| println!("{l}")),
            Err(e) => eprintln!("bench_compare: codegen rows skipped: {e}"),
        }
    }
    if want("rust_compile_tuple") {
        let t = measure(
            || drop(black_box(fl.compile().expect("compiles"))),
            min_sample,
            reps,
        );
        emit("rust_compile_tuple", &t, &[]);
    }

    let ctrl = derived_controller(&fl);
    let compiled_u = compile_u(&fl);
    let mut du = DerivedU::new(&compiled_u);
    // The derived controllers agree with the hand-written one.
    for x in fixture::seeded_states(200, 11) {
        let (a, b, c) = (plant.u(&x), du.u(&x), ctrl.control(&x));
        let tol = 1e-9 * (1.0 + a.abs());
        assert!(
            (a - b).abs() <= tol && (a - c).abs() <= tol,
            "u: hand {a}, derived_u {b}, derived {c}"
        );
    }

    // Per-call controller timings over 1024 seeded states.
    let states = fixture::seeded_states(1024, 7);
    let per = states.len() as f64;
    if want("rust_controller") {
        let mut t = measure(
            || {
                black_box(states.iter().map(|x| ctrl.control(black_box(x))).sum::<f64>());
            },
            min_sample,
            reps,
        );
        scale(&mut t, per);
        let what =
            "FeedbackLinearizingController::control (u = alpha + beta (k^T T + w) as one native program)";
        emit("rust_controller_derived_call", &t, &[("what", V::S(what.into()))]);
        let mut t = measure(
            || {
                black_box(states.iter().map(|x| du.u(black_box(x))).sum::<f64>());
            },
            min_sample,
            reps,
        );
        scale(&mut t, per);
        emit(
            "rust_controller_derived_u_call",
            &t,
            &[
                (
                    "what",
                    V::S("u = alpha + beta k^T T compiled as one program".into()),
                ),
                ("registers", V::N(compiled_u.workspace_len() as f64)),
            ],
        );
        let mut t = measure(
            || {
                black_box(states.iter().map(|x| plant.u(black_box(x))).sum::<f64>());
            },
            min_sample,
            reps,
        );
        scale(&mut t, per);
        emit("rust_controller_hand_call", &t, &[]);
        // tracking: a fixed reference point (Y_d, y_d^(4)), the same for both
        let (yd, ydn) = (Vector4::new(1.0, 0.5, -0.25, 0.125), 0.75);
        for x in states.iter().take(200) {
            let (a, b) = (plant.u_tracking(x, &yd, ydn), ctrl.tracking_control(x, &yd, ydn));
            assert!(
                (a - b).abs() <= 1e-9 * (1.0 + a.abs()),
                "tracking u: hand {a}, derived {b}"
            );
        }
        let mut t = measure(
            || {
                black_box(
                    states
                        .iter()
                        .map(|x| ctrl.tracking_control(black_box(x), &yd, ydn))
                        .sum::<f64>(),
                );
            },
            min_sample,
            reps,
        );
        scale(&mut t, per);
        let what = "FeedbackLinearizingController::tracking_control (one native program over (x, w))";
        emit(
            "rust_controller_tracking_derived_call",
            &t,
            &[("what", V::S(what.into()))],
        );
        let mut t = measure(
            || {
                black_box(
                    states
                        .iter()
                        .map(|x| plant.u_tracking(black_box(x), &yd, ydn))
                        .sum::<f64>(),
                );
            },
            min_sample,
            reps,
        );
        scale(&mut t, per);
        emit("rust_controller_tracking_hand_call", &t, &[]);
    }

    let mut fused = fused_loop(&fl);
    {
        let mut lp = derived_loop(&sys, &ctrl);
        for x in fixture::seeded_states(200, 13) {
            let (a, b, c) = (plant.closed_loop(&x), lp.eval(0.0, &x), fused.eval(0.0, &x));
            for i in 0..4 {
                let tol = 1e-9 * (1.0 + a[i].abs());
                assert!(
                    (a[i] - b[i]).abs() <= tol && (a[i] - c[i]).abs() <= tol,
                    "x': hand {a}, derived {b}, fused {c}"
                );
            }
        }
    }
    // Per-call right-hand sides of the closed loop over the same 1024 seeded states.
    if want("rust_rhs") {
        let mut lp = derived_loop(&sys, &ctrl);
        let mut t = measure(
            || {
                black_box(
                    states
                        .iter()
                        .map(|x| lp.eval(0.0, black_box(x)).sum())
                        .sum::<f64>(),
                );
            },
            min_sample,
            reps,
        );
        scale(&mut t, per);
        emit(
            "rust_rhs_derived_call",
            &t,
            &[(
                "what",
                V::S("LinearizedLoop::eval (plant and controller fused into one native program)".into()),
            )],
        );
        let mut t = measure(
            || {
                black_box(
                    states
                        .iter()
                        .map(|x| fused.eval(0.0, black_box(x)).sum())
                        .sum::<f64>(),
                );
            },
            min_sample,
            reps,
        );
        scale(&mut t, per);
        emit(
            "rust_rhs_fused_call",
            &t,
            &[
                (
                    "what",
                    V::S("FusedLinearizedLoop::eval (closed loop as one program)".into()),
                ),
                ("ops", V::N(fused.program().n_ops() as f64)),
                ("registers", V::N(fused.program().workspace_len() as f64)),
            ],
        );
        let mut t = measure(
            || {
                black_box(
                    states
                        .iter()
                        .map(|x| plant.closed_loop(black_box(x)).sum())
                        .sum::<f64>(),
                );
            },
            min_sample,
            reps,
        );
        scale(&mut t, per);
        emit("rust_rhs_hand_call", &t, &[]);
    }

    for (rtol, atol, label) in TOLS {
        let name = format!("rust_dp5_fused_rtol{label}");
        if want(&name) {
            let r = dp5_solve(rtol, atol, &x0, &mut fused);
            let t = measure(
                || {
                    black_box(dp5_solve(rtol, atol, black_box(&x0), &mut fused));
                },
                min_sample,
                reps,
            );
            let mut extra = run_extra(&r, rtol, atol, "fused");
            extra.push((
                "what",
                V::S("brunovsky-control FusedLinearizedLoop: closed loop compiled as one program".into()),
            ));
            emit(&name, &t, &extra);
        }
        let name = format!("rust_dp5_derived_rtol{label}");
        if want(&name) {
            let mut lp = derived_loop(&sys, &ctrl);
            let r = dp5_solve(rtol, atol, &x0, &mut lp);
            let t = measure(
                || {
                    black_box(dp5_solve(rtol, atol, black_box(&x0), &mut lp));
                },
                min_sample,
                reps,
            );
            let mut extra = run_extra(&r, rtol, atol, "derived");
            extra.push((
                "what",
                V::S(
                    "brunovsky-control LinearizedLoop: plant + FeedbackLinearizingController fused into one native program".into(),
                ),
            ));
            emit(&name, &t, &extra);
        }
        let name = format!("rust_dp5_composed_rtol{label}");
        if want(&name) {
            // what `LinearizedLoop` computed before it became one fused program: the compiled plant
            // (`AffineDynamics`) fed with `FeedbackLinearizingController::control` (`T`, then
            // `alpha, beta`, on the interpreter)
            let mut dynamics = AffineDynamics::new(&sys).expect("the plant compiles");
            let mut rhs = |_t: f64, x: &Vector4<f64>| {
                let u = ctrl.control(x);
                let mut out = Vector4::zeros();
                dynamics.eval(x.as_slice(), &[u], out.as_mut_slice());
                out
            };
            let r = dp5_solve(rtol, atol, &x0, &mut rhs);
            let t = measure(
                || {
                    black_box(dp5_solve(rtol, atol, black_box(&x0), &mut rhs));
                },
                min_sample,
                reps,
            );
            let mut extra = run_extra(&r, rtol, atol, "composed");
            extra.push((
                "what",
                V::S(
                    "compiled plant + FeedbackLinearizingController::control (LinearizedLoop before fusion)"
                        .into(),
                ),
            ));
            emit(&name, &t, &extra);
        }
        let name = format!("rust_dp5_derived_u_rtol{label}");
        if want(&name) {
            let r = dp5_run(rtol, atol, &x0, |x| plant.xdot(x, du.u(x)));
            let t = measure(
                || {
                    black_box(dp5_run(rtol, atol, black_box(&x0), |x| plant.xdot(x, du.u(x))));
                },
                min_sample,
                reps,
            );
            let mut extra = run_extra(&r, rtol, atol, "derived_u");
            extra.push((
                "what",
                V::S("hand-written plant + u compiled as one program".into()),
            ));
            emit(&name, &t, &extra);
        }
        let name = format!("rust_dp5_hand_rtol{label}");
        if want(&name) {
            let r = dp5_run(rtol, atol, &x0, |x| plant.closed_loop(x));
            let t = measure(
                || {
                    black_box(dp5_run(rtol, atol, black_box(&x0), |x| plant.closed_loop(x)));
                },
                min_sample,
                reps,
            );
            emit(&name, &t, &run_extra(&r, rtol, atol, "hand"));
        }
        let name = format!("ode_solvers_dopri5_hand_rtol{label}");
        if want(&name) {
            let r = fixture::ode_solvers_closed_loop(plant, rtol, atol);
            let t = measure(
                || {
                    black_box(fixture::ode_solvers_closed_loop(black_box(plant), rtol, atol));
                },
                min_sample,
                reps,
            );
            emit(&name, &t, &run_extra(&r, rtol, atol, "hand"));
        }
    }

    // One RMRC run (ode45 mode, tspan = 0:0.1:20) per method, both examples of the slides (info:
    // the per-method bench lives in brunovsky-control's own criterion bench).
    if want("rust_rmrc") {
        use brunovsky::control::{RmrcMethod, rmrc_run, slides::EXAMPLES};
        let arm = brunovsky::plants::TwoLinkArm::default();
        let tspan = brunovsky::ode::colon(0.0, 0.1, 20.0).expect("a tspan");
        let solver = brunovsky::ode::DormandPrince45::ode45();
        let methods = [
            ("jinv", RmrcMethod::JacobianInverse),
            ("jd_inv", RmrcMethod::ConstantJdInverse),
            ("jd_t", RmrcMethod::ConstantJdTranspose),
            ("esm_slide", RmrcMethod::EsmSlide),
            ("esm_code", RmrcMethod::EsmCode),
        ];
        for ex in EXAMPLES {
            for (tag, m) in methods {
                let run = || rmrc_run(&arm, m, &ex.q0, &ex.rd, 1.0, &tspan, &solver);
                let Ok(r) = run() else { continue };
                let t = measure(
                    || {
                        black_box(run().ok());
                    },
                    min_sample,
                    reps,
                );
                emit(
                    &format!("rust_rmrc_ex{}_{tag}", ex.index),
                    &t,
                    &[
                        ("method", V::S(m.label())),
                        ("nfev", V::N(r.stats.rhs_evals as f64)),
                        ("sum_abs_q", V::A(r.sum_abs_q.to_vec())),
                    ],
                );
            }
        }
    }

    if want("rust_sweep") {
        let n = 10_000;
        let starts = fixture::seeded_states(n, 2026);
        let pools: Vec<rayon::ThreadPool> = [1, 2]
            .iter()
            .map(|&k| {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(k)
                    .build()
                    .expect("a rayon pool")
            })
            .collect();
        // One sweep on `pool`: the generic derived loop (`hand = false`) or the hand-written one.
        let run = |pool: &rayon::ThreadPool, hand: bool| {
            pool.install(|| {
                if hand {
                    starts
                        .par_iter()
                        .map(|x| dp5_run(1e-6, 1e-9, x, |x| plant.closed_loop(x)).final_state[1].abs())
                        .reduce(|| 0.0, f64::max)
                } else {
                    starts
                        .par_iter()
                        .map_init(
                            || derived_loop(&sys, &ctrl),
                            |lp, x| dp5_solve(1e-6, 1e-9, x, lp).final_state[1].abs(),
                        )
                        .reduce(|| 0.0, f64::max)
                }
            })
        };
        for (hand, tag) in [(false, "rust_sweep"), (true, "rust_sweep_hand")] {
            let worst: Vec<f64> = pools.iter().map(|p| run(p, hand)).collect();
            assert_eq!(
                worst[0], worst[1],
                "the sweep's result does not depend on the thread count"
            );
            // The 1- and 2-thread sweeps alternate, so that both see the same background load; one
            // sample is a whole sweep (about a second), hence fewer repeats than the other tasks.
            let reps = if quick { 3 } else { 7 };
            let mut samples = [vec![], vec![]];
            let mut cpu = [0.0; 2];
            let mut cpu_ok = true;
            for _ in 0..reps {
                for (k, pool) in pools.iter().enumerate() {
                    let (c0, t0) = (process_cpu_seconds(), Instant::now());
                    black_box(run(pool, hand));
                    samples[k].push(t0.elapsed().as_secs_f64());
                    match c0.zip(process_cpu_seconds()) {
                        Some((a, b)) => cpu[k] += b - a,
                        None => cpu_ok = false,
                    }
                }
            }
            for (k, threads) in [1, 2].into_iter().enumerate() {
                let wall: f64 = samples[k].iter().sum();
                let t = Timing::from_samples(samples[k].clone(), 1);
                let mut extra = vec![
                    ("loops", V::N(n as f64)),
                    ("threads", V::N(threads as f64)),
                    ("max_abs_final_q2", V::N(worst[k])),
                    ("controller", V::S(if hand { "hand" } else { "derived" }.into())),
                ];
                // CPU seconds per wall second while timing: below `threads` when other processes
                // hold the cores.
                if cpu_ok {
                    extra.push(("cpu_per_wall", V::N(cpu[k] / wall)));
                }
                emit(&format!("{tag}_threads{threads}"), &t, &extra);
            }
        }
    }
}

/// CPU seconds (user + system, all threads) of this process so far, from `/proc/self/stat`
/// (Linux; clock ticks of 1/100 s); `None` elsewhere.
fn process_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesized command name: state is field 3, utime 14, stime 15.
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// Per-batch timings to per-item timings.
fn scale(t: &mut Timing, per: f64) {
    t.seconds /= per;
    t.samples.iter_mut().for_each(|s| *s /= per);
}

/// The generated controller of the flexible joint (gains [`fixture::GAINS`], output `x2`) in C
/// and Rust, compiled with the drivers `benches/compare/codegen_driver.{c,rs}` (the hand-written
/// closed form beside it) in `target/bench-compare/codegen/` and run; their JSON lines.
fn codegen_rows(sys: &lie::ControlAffine, quick: bool) -> Result<Vec<String>, String> {
    use brunovsky::control::{CodegenOptions, Placement, generate, generate_folded};
    use brunovsky::sym::Lang;
    use std::process::Command;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = root.join("target/bench-compare/codegen");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let h = Expr::symbol(&sys.states()[1]);
    let gains = Placement::Gains(fixture::GAINS.to_vec());
    let gen_src = |lang, prefix: Option<&str>, fold: bool| {
        let opts = CodegenOptions {
            lang,
            prefix: prefix.map(str::to_string),
        };
        if fold {
            generate_folded(sys, &h, &gains, &opts)
        } else {
            generate(sys, &h, &gains, &opts)
        }
        .map_err(|e| format!("codegen: {e}"))
    };
    let write =
        |name: &str, text: &str| std::fs::write(dir.join(name), text).map_err(|e| format!("{name}: {e}"));
    for d in ["codegen_driver.c", "codegen_driver.rs"] {
        let text =
            std::fs::read_to_string(root.join("benches/compare").join(d)).map_err(|e| format!("{d}: {e}"))?;
        write(d, &text)?;
    }
    let run = |cmd: &mut Command, what: &str| -> Result<String, String> {
        let out = cmd
            .current_dir(&dir)
            .output()
            .map_err(|e| format!("{what}: {e}"))?;
        if !out.status.success() {
            return Err(format!(
                "{what} failed ({}): {}",
                out.status,
                String::from_utf8_lossy(&out.stderr)
            ));
        }
        String::from_utf8(out.stdout).map_err(|e| format!("{what}: {e}"))
    };
    let mut lines = Vec::new();
    let flag: &[&str] = if quick { &["--quick"] } else { &[] };
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    // `generate_folded` (`brunovsky codegen --fold`: tasks codegen_*) and `generate` (parameters
    // and gain as named constants the code reads: tasks codegen_params_*)
    // (the sources and drivers stay in the directory as gen_{folded,params}.{c,rs} and
    // driver_{c,rs}_{folded,params}, e.g. for `driver_c_folded --profile gen N` under callgrind)
    for fold in [true, false] {
        let tag = if fold { "folded" } else { "params" };
        let (c_src, rs_src) = (
            gen_src(Lang::C, Some("fj"), fold)?,
            gen_src(Lang::Rust, None, fold)?,
        );
        write("gen.c", &c_src)?;
        write("gen.rs", &rs_src)?;
        write(&format!("gen_{tag}.c"), &c_src)?;
        write(&format!("gen_{tag}.rs"), &rs_src)?;
        let (dc, dr) = (format!("driver_c_{tag}"), format!("driver_rs_{tag}"));
        run(
            Command::new("cc").args(["-std=c99", "-O2", "-o", &dc, "codegen_driver.c", "-lm"]),
            "cc -std=c99 -O2",
        )?;
        let mut out = run(Command::new(dir.join(&dc)).args(flag), &dc)?;
        run(
            Command::new(&rustc).args(["--edition", "2021", "-O", "-o", &dr, "codegen_driver.rs"]),
            "rustc -O",
        )?;
        out.push_str(&run(Command::new(dir.join(&dr)).args(flag), &dr)?);
        for l in out.lines() {
            lines.push(if fold {
                l.to_string()
            } else {
                l.replace("\"codegen_", "\"codegen_params_")
            });
        }
    }
    Ok(lines)
}
