//! The per-step cost of `DormandPrince45` on the path a user writes,
//! `DormandPrince45::new(rtol, atol).solve(...)` with output at every step,
//! for instruction counts (`valgrind --tool=callgrind`) and CPU time
//! (`/usr/bin/time`), and a fingerprint of every output bit to check that a
//! change of the stepping code leaves the results bit-identical.
//!
//! The right-hand side is the flexible joint of the benchmarks in closed loop
//! with its linearizing controller (`x0 = (pi/6, pi/3, 1, 2)`,
//! `k = (-24, -50, -35, -10)`, 10 s), written by hand and called out of line
//! (as a compiled closed loop is).
//!
//! Run: `cargo run --release -p brunovsky-ode --example step_cost -- [ITERS] [CASE]`
//! with `CASE` one of `dp45-6` (rtol 1e-6, atol 1e-9), `dp45-9` (1e-9, 1e-12)
//! or `check` (default: one run of every case below, fingerprints printed):
//! the two user-path solves, the same with output at requested times, with
//! dense output, through `integrate_dyn`, and the ode45 mode on `0:0.1:10`.

use std::hint::black_box;

use brunovsky_ode::{DSpan, DormandPrince45, Integrator, OSolution, Rhs, Span};
use nalgebra::allocator::Allocator;
use nalgebra::{DVector, DefaultAllocator, Dim, Vector4};

/// The flexible joint under $u = \alpha(x) + \beta(x) k^\top T(x)$.
struct Loop {
    gains: [f64; 4],
}

impl Loop {
    #[inline(never)]
    fn f(&self, x: &Vector4<f64>) -> Vector4<f64> {
        let (j1, j2, f1, f2, k, n, mgd) = (1.0, 1.0, 0.5, 0.5, 10.0, 2.0, 9.81 * 0.5);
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
        let g = self.gains;
        let u = -lf4 * beta + beta * (g[0] * x2 + g[1] * x4 + g[2] * f4 + g[3] * z4);
        Vector4::new(x3, x4, (-f1 * x3 - k / n * s + u) / j1, f4)
    }
}

impl Rhs<4> for Loop {
    fn eval(&mut self, _t: f64, y: &Vector4<f64>) -> Vector4<f64> {
        self.f(y)
    }
}

const X0: [f64; 4] = [std::f64::consts::FRAC_PI_6, std::f64::consts::FRAC_PI_3, 1.0, 2.0];
const GAINS: [f64; 4] = [-24.0, -50.0, -35.0, -10.0];

/// FNV-1a over the bits of every output time and state, and the counters.
fn fingerprint<D: Dim>(sol: &OSolution<D>) -> u64
where
    DefaultAllocator: Allocator<D>,
{
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: u64| {
        h ^= x;
        h = h.wrapping_mul(0x0100_0000_01b3);
    };
    for (t, y) in sol.t.iter().zip(&sol.y) {
        eat(t.to_bits());
        y.iter().for_each(|v| eat(v.to_bits()));
    }
    eat(sol.stats.steps as u64);
    eat(sol.stats.rejected as u64);
    eat(sol.stats.rhs_evals as u64);
    if let Some(d) = &sol.dense {
        for s in &d.segments {
            for i in 0..=8 {
                let (t0, h) = s.span();
                s.eval(t0 + h * i as f64 / 8.0)
                    .iter()
                    .for_each(|v| eat(v.to_bits()));
            }
        }
    }
    h
}

fn print<D: Dim>(case: &str, sol: &OSolution<D>)
where
    DefaultAllocator: Allocator<D>,
{
    let (_, y) = sol.last().expect("a row");
    println!(
        "{case}: rows {}, steps {}, rejected {}, rhs_evals {}, y_end {:?}, fingerprint {:016x}, first row step {:e}",
        sol.len(),
        sol.stats.steps,
        sol.stats.rejected,
        sol.stats.rhs_evals,
        y.as_slice(),
        fingerprint(sol),
        sol.t[1] - sol.t[0]
    );
}

fn main() -> Result<(), brunovsky_ode::OdeError> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let iters: usize = args.first().and_then(|a| a.parse().ok()).unwrap_or(1);
    let case = args.get(1).map(String::as_str).unwrap_or("check");
    let mut rhs = Loop { gains: GAINS };
    let x0 = Vector4::from(X0);
    let tols = match case {
        "dp45-6" => Some((1e-6, 1e-9)),
        "dp45-9" => Some((1e-9, 1e-12)),
        _ => None,
    };
    if let Some((rtol, atol)) = tols {
        let mut last = None;
        for _ in 0..iters {
            let sol = DormandPrince45::new(rtol, atol).solve(&mut rhs, 0.0, black_box(&x0), 10.0)?;
            last = Some(black_box(sol));
        }
        print(case, &last.expect("one run"));
        return Ok(());
    }
    let times: Vec<f64> = (0..=100).map(|i| i as f64 * 0.1).collect();
    for (rtol, atol) in [(1e-6, 1e-9), (1e-9, 1e-12), (1e-3, 1e-6)] {
        let dp = DormandPrince45::new(rtol, atol);
        print(&format!("solve {rtol:e}"), &dp.solve(&mut rhs, 0.0, &x0, 10.0)?);
        print(
            &format!("solve_at {rtol:e}"),
            &dp.solve_at(&mut rhs, &times, &x0)?,
        );
        let dense = dp.clone().with_dense(true);
        print(
            &format!("dense {rtol:e}"),
            &dense.solve(&mut rhs, 0.0, &x0, 10.0)?,
        );
        let mut f_dyn = |t: f64, y: &DVector<f64>, dy: &mut DVector<f64>| {
            let v = rhs.eval(t, &Vector4::new(y[0], y[1], y[2], y[3]));
            dy.copy_from_slice(v.as_slice());
        };
        let y0 = DVector::from_column_slice(&X0);
        print(
            &format!("dyn {rtol:e}"),
            &dp.integrate_dyn(&mut f_dyn, &y0, DSpan::new(0.0, 10.0))?,
        );
        let bps = [2.5, 5.0];
        print(
            &format!("breakpoints {rtol:e}"),
            &dp.integrate(&mut rhs, &x0, Span::new(0.0, 10.0).breakpoints(&bps))?,
        );
        let ode45 = DormandPrince45::ode45().with_rtol(rtol).with_atol(atol);
        print(
            &format!("ode45 {rtol:e}"),
            &ode45.solve_at(&mut rhs, &times, &x0)?,
        );
        print(
            &format!("ode45 dense {rtol:e}"),
            &ode45.clone().with_dense(true).solve(&mut rhs, 0.0, &x0, 10.0)?,
        );
    }
    Ok(())
}
