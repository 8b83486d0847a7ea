//! Shared fixture of the cross-crate benches (`benches/*.rs`), the side-by-side comparison
//! (`examples/bench_compare.rs`) and the allocation test (`tests/alloc.rs`): the flexible-joint closed
//! loop of seed 000 with a hand-written plant and controller, seeded states, and the `ode_solvers`
//! Dopri5 run of the same loop. Included with `#[path = ".../benches/compare/fixture.rs"] mod fixture;`.
//!
//! Plant ($x = (q_1, q_2, \dot q_1, \dot q_2)$, $s = x_2 - x_1/N$):
//! $\dot x = (x_3,\ x_4,\ (-F_1 x_3 - \tfrac{K}{N} s + u)/J_1,\ (-F_2 x_4 - K s - m g d \cos x_2)/J_2)$.
//!
//! Controller: $u = \alpha(x) + \beta(x)\,k^\top T(x)$ with $h = x_2$, $T = (h, L_f h, L_f^2 h, L_f^3 h)$,
//! $\alpha = -L_f^4 h / L_g L_f^3 h$, $\beta = 1 / L_g L_f^3 h = J_1 J_2 N / K$, $k = (-24, -50, -35, -10)$
//! (poles -1, -2, -3, -4), written out by hand (the same closed form as `flexjoint.hand_controller` in
//! `benches/compare/flexjoint.py`).
#![allow(dead_code)]

use brunovsky::control::{FeedbackLinearizingController, FusedLinearizedLoop, LinearizedLoop};
use brunovsky::lie::{self, ControlAffine, FeedbackLinearization};
use brunovsky::ode::{DormandPrince45, Integrator, Rhs};
use brunovsky::plants::FlexibleJoint;
use brunovsky::sym::{Compiled, Evaluator, Expr};
use nalgebra::Vector4;

/// Initial state of the closed-loop runs: $(\pi/6, \pi/3, 1, 2)$.
pub const X0: [f64; 4] = [std::f64::consts::FRAC_PI_6, std::f64::consts::FRAC_PI_3, 1.0, 2.0];
/// Gains $k$ of $v = k^\top z$ (poles -1, -2, -3, -4).
pub const GAINS: [f64; 4] = [-24.0, -50.0, -35.0, -10.0];
/// Simulated time of one closed loop, seconds.
pub const T_END: f64 = 10.0;
/// The two tolerance pairs `(rtol, atol)` and the labels the Python side uses for them.
pub const TOLS: [(f64, f64, &str); 2] = [(1e-6, 1e-9, "1e-06"), (1e-9, 1e-12, "1e-09")];

/// The flexible joint's parameters (the defaults of `FlexibleJointParams`) and the hand-written loop.
#[derive(Clone, Copy, Debug)]
pub struct HandFlexJoint {
    /// Actuator inertia.
    pub j1: f64,
    /// Link inertia.
    pub j2: f64,
    /// Actuator damping.
    pub f1: f64,
    /// Link damping.
    pub f2: f64,
    /// Spring constant.
    pub k: f64,
    /// Gear ratio.
    pub n: f64,
    /// $m g d$.
    pub mgd: f64,
    /// Gains of $v = k^\top T(x)$.
    pub gains: [f64; 4],
}

impl Default for HandFlexJoint {
    fn default() -> Self {
        HandFlexJoint {
            j1: 1.0,
            j2: 1.0,
            f1: 0.5,
            f2: 0.5,
            k: 10.0,
            n: 2.0,
            mgd: 1.0 * 9.81 * 0.5,
            gains: GAINS,
        }
    }
}

impl HandFlexJoint {
    /// $\dot x = f(x) + g(x) u$.
    #[inline]
    pub fn xdot(&self, x: &Vector4<f64>, u: f64) -> Vector4<f64> {
        let s = x[1] - x[0] / self.n;
        Vector4::new(
            x[2],
            x[3],
            (-self.f1 * x[2] - self.k / self.n * s + u) / self.j1,
            (-self.f2 * x[3] - self.k * s - self.mgd * x[1].cos()) / self.j2,
        )
    }

    /// $(L_f^4 h, \beta, T(x))$ in closed form by hand.
    #[inline(always)]
    fn parts(&self, x: &Vector4<f64>) -> (f64, f64, [f64; 4]) {
        let (x1, x2, x3, x4) = (x[0], x[1], x[2], x[3]);
        let Self {
            j1,
            j2,
            f1,
            f2,
            k,
            n,
            mgd,
            ..
        } = *self;
        let (sn, c) = x2.sin_cos();
        let s = x2 - x1 / n;
        let f3 = (-f1 * x3 - k / n * s) / j1;
        let f4 = (-f2 * x4 - k * s - mgd * c) / j2;
        // L_f^3 h = (K/(J2 N)) x3 + ((mgd sin x2 - K)/J2) x4 - (F2/J2) f4
        let z4 = k / (j2 * n) * x3 + (mgd * sn - k) / j2 * x4 - f2 / j2 * f4;
        // L_f^4 h = sum_i d(L_f^3 h)/dx_i f_i
        let da1 = -f2 / j2 * k / (j2 * n);
        let da2 = mgd * c / j2 * x4 - f2 / j2 * (mgd * sn - k) / j2;
        let da3 = k / (j2 * n);
        let da4 = (mgd * sn - k) / j2 + f2 * f2 / (j2 * j2);
        let lf4 = da1 * x3 + da2 * x4 + da3 * f3 + da4 * f4;
        let beta = j1 * j2 * n / k;
        (lf4, beta, [x2, x4, f4, z4])
    }

    /// $u(x) = \alpha(x) + \beta(x)\,k^\top T(x)$, closed form by hand.
    #[inline]
    pub fn u(&self, x: &Vector4<f64>) -> f64 {
        let (lf4, beta, z) = self.parts(x);
        let g = self.gains;
        -lf4 * beta + beta * (g[0] * z[0] + g[1] * z[1] + g[2] * z[2] + g[3] * z[3])
    }

    /// Tracking, $u = \alpha(x) + \beta(x)\,\big(y_d^{(4)} + k^\top (T(x) - Y_d)\big)$, closed form
    /// by hand.
    #[inline]
    pub fn u_tracking(&self, x: &Vector4<f64>, y_d: &Vector4<f64>, y_d_4: f64) -> f64 {
        let (lf4, beta, z) = self.parts(x);
        let g = self.gains;
        let v = y_d_4
            + (g[0] * (z[0] - y_d[0])
                + g[1] * (z[1] - y_d[1])
                + g[2] * (z[2] - y_d[2])
                + g[3] * (z[3] - y_d[3]));
        -lf4 * beta + beta * v
    }

    /// The closed loop $\dot x = f(x) + g(x) u(x)$.
    #[inline]
    pub fn closed_loop(&self, x: &Vector4<f64>) -> Vector4<f64> {
        self.xdot(x, self.u(x))
    }
}

/// SplitMix64: a tiny seeded generator, so that benches need no `rand`.
pub struct SplitMix(pub u64);

impl SplitMix {
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// `n` seeded states around the closed loop's initial state: angles in $x0 \pm 0.5$ rad,
/// rates in $x0 \pm 1$ rad/s.
pub fn seeded_states(n: usize, seed: u64) -> Vec<Vector4<f64>> {
    let mut r = SplitMix(seed);
    (0..n)
        .map(|_| {
            Vector4::new(
                X0[0] + r.uniform(-0.5, 0.5),
                X0[1] + r.uniform(-0.5, 0.5),
                X0[2] + r.uniform(-1.0, 1.0),
                X0[3] + r.uniform(-1.0, 1.0),
            )
        })
        .collect()
}

/// The symbolic system: states `x1..x4`, parameters `J1 … d` kept as symbols (their default values
/// attached for compiling), `g(x) = (0, 0, 1/J1, 0)`.
pub fn system() -> ControlAffine {
    FlexibleJoint::default().control_affine()
}

/// What `sympy_derivation.py` derives, in `brunovsky-lie`. Returns `(det M, ranks, tuple)`.
pub fn derive(sys: &ControlAffine) -> (Expr, Vec<Option<usize>>, FeedbackLinearization) {
    let (f, g, x) = (sys.f(), &sys.g()[0], sys.states());
    let ad = lie::ad_chain(f, g, 3, x);
    // M has the fields as columns; det M = det M^T.
    let det_m = lie::determinant(&ad);
    let mut ranks = Vec::new();
    for i in 0..3 {
        for j in i + 1..3 {
            let b = lie::lie_bracket(&ad[i], &ad[j], x);
            let rows = vec![ad[0].clone(), ad[1].clone(), ad[2].clone(), b];
            ranks.push(lie::symbolic_rank(&rows).rank);
        }
    }
    let h = Expr::symbol(&x[1]);
    let fl = FeedbackLinearization::new(sys, &h).expect("x2 has relative degree 4");
    (det_m, ranks, fl)
}

/// The derived controller as one compiled expression: $u = \alpha + \beta\, k^\top T$ with the
/// parameters folded in (one evaluator, shared subexpressions evaluated once).
pub fn compile_u(fl: &FeedbackLinearization) -> Compiled {
    let values: std::collections::HashMap<_, _> = fl
        .params
        .iter()
        .map(|(p, v)| {
            (
                p.clone(),
                Expr::float(v.expect("default parameters are bound")).expect("finite"),
            )
        })
        .collect();
    let mut v = Expr::zero();
    for (k, t) in GAINS.iter().zip(&fl.t) {
        v = v + Expr::int(*k as i64) * t.clone();
    }
    let u = (fl.alpha.clone() + fl.beta.clone() * v).subs(&values);
    brunovsky::sym::compile(&[u], &fl.states).expect("u compiles")
}

/// The derived controller compiled as one program ([`compile_u`]), with its own workspace.
pub struct DerivedU(Evaluator);

impl DerivedU {
    pub fn new(c: &Compiled) -> Self {
        DerivedU(c.evaluator())
    }

    #[inline]
    pub fn u(&mut self, x: &Vector4<f64>) -> f64 {
        let mut out = [0.0];
        self.0.eval(x.as_slice(), &mut out);
        out[0]
    }
}

/// The generic derived controller of `brunovsky-control`: $u = \alpha(x) + \beta(x)\,k^\top T(x)$ on
/// the compiled tuple ($T$, then $\alpha, \beta$), gains $k$ = [`GAINS`].
pub fn derived_controller(fl: &FeedbackLinearization) -> FeedbackLinearizingController<4> {
    FeedbackLinearizingController::new(fl, Vector4::from(GAINS)).expect("the tuple compiles")
}

/// The generic derived closed loop: the plant compiled from the system, the controller above.
pub fn derived_loop<'a>(
    sys: &ControlAffine,
    ctrl: &'a FeedbackLinearizingController<4>,
) -> LinearizedLoop<'a, 4> {
    LinearizedLoop::new(sys, ctrl, None).expect("the plant compiles")
}

/// The derived closed loop compiled as one program: $f + g\,(\alpha + \beta\, k^\top T)$ with the
/// parameters folded in, gains $k$ = [`GAINS`].
pub fn fused_loop(fl: &FeedbackLinearization) -> FusedLinearizedLoop<4> {
    FusedLinearizedLoop::new(fl, &Vector4::from(GAINS)).expect("the closed loop compiles")
}

/// One 10 s run of `DormandPrince45::new(rtol, atol).solve` (output at every step).
pub fn dp5_solve<R: Rhs<4>>(rtol: f64, atol: f64, x0: &Vector4<f64>, rhs: &mut R) -> RunStats {
    let sol = DormandPrince45::new(rtol, atol)
        .solve(rhs, 0.0, x0, T_END)
        .expect("DP5 integrates the loop");
    let y = sol.y.last().expect("a final state");
    RunStats {
        final_state: [y[0], y[1], y[2], y[3]],
        nfev: sol.stats.rhs_evals,
        accepted: sol.stats.steps,
        rejected: sol.stats.rejected,
    }
}

/// [`dp5_solve`] for a closed loop given as `x -> x'`.
pub fn dp5_run(
    rtol: f64,
    atol: f64,
    x0: &Vector4<f64>,
    mut rhs: impl FnMut(&Vector4<f64>) -> Vector4<f64>,
) -> RunStats {
    let mut f = |_t: f64, x: &Vector4<f64>| rhs(x);
    dp5_solve(rtol, atol, x0, &mut f)
}

/// Statistics of one closed-loop integration.
#[derive(Clone, Copy, Debug)]
pub struct RunStats {
    /// State at `T_END`.
    pub final_state: [f64; 4],
    /// Right-hand-side evaluations.
    pub nfev: usize,
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps.
    pub rejected: usize,
}

/// The hand-written closed loop as an `ode_solvers` system (its nalgebra 0.34 vectors).
struct OdeSolversLoop(HandFlexJoint);

impl ode_solvers::System<f64, ode_solvers::Vector4<f64>> for OdeSolversLoop {
    #[inline]
    fn system(&self, _t: f64, y: &ode_solvers::Vector4<f64>, dy: &mut ode_solvers::Vector4<f64>) {
        let x = Vector4::new(y[0], y[1], y[2], y[3]);
        let d = self.0.closed_loop(&x);
        *dy = ode_solvers::Vector4::new(d[0], d[1], d[2], d[3]);
    }
}

/// One 10 s closed loop with `ode_solvers::Dopri5` (Hairer's dopri5 control), output at every
/// accepted step (`OutputType::Sparse`), as `DormandPrince45::solve` and SciPy's `solve_ivp` do.
pub fn ode_solvers_closed_loop(plant: HandFlexJoint, rtol: f64, atol: f64) -> RunStats {
    let y0 = ode_solvers::Vector4::new(X0[0], X0[1], X0[2], X0[3]);
    let mut s = ode_solvers::Dopri5::new(OdeSolversLoop(plant), 0.0, T_END, T_END, y0, rtol, atol);
    s.set_output(ode_solvers::OutputType::Sparse);
    let st = s
        .integrate()
        .expect("ode_solvers Dopri5 integrates the flexible-joint loop");
    let (_, ys) = s.results().get();
    let y = ys.last().expect("ode_solvers stores the final state");
    RunStats {
        final_state: [y[0], y[1], y[2], y[3]],
        nfev: st.num_eval as usize,
        accepted: st.accepted_steps as usize,
        rejected: st.rejected_steps as usize,
    }
}
