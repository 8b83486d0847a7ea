//! Timing driver of the generated Rust controller (`cargo xtask bench-compare`, task
//! `codegen_rust_*`).
//!
//! Built by examples/bench_compare.rs as `rustc --edition 2021 -O codegen_driver.rs` next to
//! `gen.rs`, the Rust file of `brunovsky_control::generate` (the library function
//! `brunovsky codegen --lang rust` prints) for `FlexibleJoint::default()`, output `x2`, gains
//! (-24, -50, -35, -10). It times one call of the
//! generated `u` (with `std`'s `f64` math through the file's `Math` trait) and of the closed form
//! written by hand below (the same formula as `HandFlexJoint::u` in benches/compare/fixture.rs),
//! each over the same 1024 seeded states (SplitMix64, seed 7: `fixture::seeded_states(1024, 7)`),
//! checks that the two agree to 1e-9 (1 + |u|), and prints one JSON line per variant:
//! `{"task", "seconds" (median per call), "repeats", "samples", "iters_per_sample"}`.
//!
//! Usage: `driver [--quick] [--profile gen|hand N]` (`--profile`: no timing, N passes over the
//! states of one variant, for callgrind).

use std::hint::black_box;
use std::time::Instant;

#[allow(dead_code)]
mod ctrl {
    include!("gen.rs");
}

struct StdMath;
impl ctrl::Math for StdMath {
    fn sin(x: f64) -> f64 {
        x.sin()
    }
    fn cos(x: f64) -> f64 {
        x.cos()
    }
    fn tan(x: f64) -> f64 {
        x.tan()
    }
    fn exp(x: f64) -> f64 {
        x.exp()
    }
    fn ln(x: f64) -> f64 {
        x.ln()
    }
    fn powf(x: f64, e: f64) -> f64 {
        x.powf(e)
    }
    fn sqrt(x: f64) -> f64 {
        x.sqrt()
    }
    fn sin_cos(x: f64) -> (f64, f64) {
        x.sin_cos()
    }
}

const NSTATES: usize = 1024;

/// `u = alpha + beta k^T T` written out by hand (fixture.rs's `HandFlexJoint::u`).
#[inline]
fn hand_u(x: &[f64; 4]) -> f64 {
    let (j1, j2, f1, f2, k, n, mgd) = (1.0f64, 1.0f64, 0.5f64, 0.5f64, 10.0f64, 2.0f64, 1.0f64 * 9.81 * 0.5);
    let gains = [-24.0f64, -50.0, -35.0, -10.0];
    let (x1, x2, x3, x4) = (x[0], x[1], x[2], x[3]);
    let (sn, c) = x2.sin_cos();
    let s = x2 - x1 / n;
    let f3 = (-f1 * x3 - k / n * s) / j1;
    let f4 = (-f2 * x4 - k * s - mgd * c) / j2;
    let z4 = k / (j2 * n) * x3 + (mgd * sn - k) / j2 * x4 - f2 / j2 * f4;
    let da1 = -f2 / j2 * k / (j2 * n);
    let da2 = mgd * c / j2 * x4 - f2 / j2 * (mgd * sn - k) / j2;
    let da3 = k / (j2 * n);
    let da4 = (mgd * sn - k) / j2 + f2 * f2 / (j2 * j2);
    let lf4 = da1 * x3 + da2 * x4 + da3 * f3 + da4 * f4;
    let beta = j1 * j2 * n / k;
    -lf4 * beta + beta * (gains[0] * x2 + gains[1] * x4 + gains[2] * f4 + gains[3] * z4)
}

fn states() -> Vec<[f64; 4]> {
    let mut s = 7u64;
    let mut next = move || {
        s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    };
    let mut uniform = move |lo: f64, hi: f64| lo + (hi - lo) * ((next() >> 11) as f64 / (1u64 << 53) as f64);
    (0..NSTATES)
        .map(|_| {
            [
                std::f64::consts::FRAC_PI_6 + uniform(-0.5, 0.5),
                std::f64::consts::FRAC_PI_3 + uniform(-0.5, 0.5),
                1.0 + uniform(-1.0, 1.0),
                2.0 + uniform(-1.0, 1.0),
            ]
        })
        .collect()
}

fn pass_gen(xs: &[[f64; 4]]) -> f64 {
    xs.iter().map(|x| ctrl::u::<StdMath>(black_box(x))[0]).sum()
}

fn pass_hand(xs: &[[f64; 4]]) -> f64 {
    xs.iter().map(|x| hand_u(black_box(x))).sum()
}

fn calibrate(pass: fn(&[[f64; 4]]) -> f64, xs: &[[f64; 4]], min_sample: f64) -> usize {
    black_box(pass(xs));
    let mut iters = 1usize;
    loop {
        let t = Instant::now();
        for _ in 0..iters {
            black_box(pass(xs));
        }
        let e = t.elapsed().as_secs_f64();
        if e >= min_sample || iters >= 1 << 28 {
            return iters;
        }
        let grow = if e > 0.0 { (min_sample / e * 1.2).ceil() as usize } else { 16 };
        iters *= grow.clamp(2, 16);
    }
}

fn sample(pass: fn(&[[f64; 4]]) -> f64, xs: &[[f64; 4]], iters: usize) -> f64 {
    let t = Instant::now();
    for _ in 0..iters {
        black_box(pass(xs));
    }
    t.elapsed().as_secs_f64() / iters as f64 / xs.len() as f64
}

fn emit(task: &str, samples: &[f64], iters: usize) {
    let mut s = samples.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    let med = if n % 2 == 1 { s[n / 2] } else { 0.5 * (s[n / 2 - 1] + s[n / 2]) };
    let list: Vec<String> = samples.iter().map(|x| format!("{x:e}")).collect();
    println!(
        "{{\"task\": \"{task}\", \"seconds\": {med:e}, \"repeats\": {n}, \"samples\": [{}], \"iters_per_sample\": {}, \"compiler\": \"rustc -O\"}}",
        list.join(", "),
        iters * NSTATES
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let xs = states();
    for (i, x) in xs.iter().enumerate() {
        let (g, h) = (ctrl::u::<StdMath>(x)[0], hand_u(x));
        if !((g - h).abs() <= 1e-9 * (1.0 + h.abs())) {
            eprintln!("codegen_driver.rs: state {i}: generated u = {g:e}, hand u = {h:e}");
            std::process::exit(1);
        }
    }
    if let Some(i) = args.iter().position(|a| a == "--profile") {
        let which = args.get(i + 1).map(String::as_str);
        let n: usize = args.get(i + 2).and_then(|s| s.parse().ok()).unwrap_or(100);
        let pass = if which == Some("gen") { pass_gen } else { pass_hand };
        for _ in 0..n {
            black_box(pass(&xs));
        }
        return;
    }
    let quick = args.iter().any(|a| a == "--quick");
    let (min_sample, reps) = if quick { (0.02, 3) } else { (0.05, 9) };
    let (it_gen, it_hand) = (calibrate(pass_gen, &xs, min_sample), calibrate(pass_hand, &xs, min_sample));
    let (mut s_gen, mut s_hand) = (Vec::new(), Vec::new());
    // alternating samples, so that a change of load hits both variants alike
    for _ in 0..reps {
        s_gen.push(sample(pass_gen, &xs, it_gen));
        s_hand.push(sample(pass_hand, &xs, it_hand));
    }
    emit("codegen_rust_u_call", &s_gen, it_gen);
    emit("codegen_rust_hand_call", &s_hand, it_hand);
}
