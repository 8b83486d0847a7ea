//! The feedback-linearizing controller of a single-input system with an output
//! of relative degree $n$, its closed loop, and the check against the linear model.
//!
//! With the tuple of brunovsky-lie ([`FeedbackLinearization`]),
//! $$z = T(x) = (h, L_f h, \dots, L_f^{n-1} h), \qquad
//!   \alpha = -\frac{L_f^n h}{L_g L_f^{n-1} h}, \qquad \beta = \frac{1}{L_g L_f^{n-1} h},$$
//! the control $u = \alpha(x) + \beta(x)\,v$ turns $\dot x = f(x) + g(x) u$ into
//! the Brunovsky form $\dot z = A_c z + B_c v$. The controller closes it with
//!
//! - regulation: $v = k^\top z$, so $\dot z = (A_c + B_c k^\top) z$;
//! - tracking of $y_d(t)$: $v = y_d^{(n)} + k^\top (T(x) - Y_d)$ with
//!   $Y_d = (y_d, \dot y_d, \dots, y_d^{(n-1)})$, so the error
//!   $e = T(x) - Y_d$ obeys $\dot e = (A_c + B_c k^\top) e$.
//!
//! The gain is the project's convention $k = -(a_0, \dots, a_{n-1})$ for the
//! desired polynomial $s^n + a_{n-1}s^{n-1} + \dots + a_0$ ([`crate::poles`]);
//! poles $-1, -2, -3, -4$ give $k = (-24, -50, -35, -10)$.
//!
//! [`compare_with_linear_model`] simulates the loop in $x$ and the linear model
//! $\dot z = (A_c + B_c k^\top) z$ from $z_0 = T(x_0)$ (or the error model from
//! $e_0 = T(x_0) - Y_d(0)$) at the same output times and reports
//! $\max_t \|T(x(t)) - z(t)\|_\infty$: zero up to integration error when the
//! derivation, the compiled evaluators and the simulation agree.
//!
//! Evaluation allocates nothing per call: $T$, $\alpha$, $\beta$ come from
//! [`CompiledTuple`] (compiled once, per-thread scratch), and states are fixed-size
//! [`SVector`]s. The closed loop [`LinearizedLoop`] is **one** program per
//! right-hand side, $\dot x = f(x) + g(x)\,\big(\alpha(x) + \beta(x)\,(k^\top T(x) + w)\big)$
//! with $w = 0$ (regulation) or $w = y_d^{(n)} - k^\top Y_d$ (tracking), built from the
//! plant's and the controller's expressions (each with its own parameters folded in) and run
//! as native code ([`brunovsky_sym::FastProgram`]; the interpreter when brunovsky-sym's `jit`
//! feature is off): every shared subexpression ($\sin x_2$, $L_f^k h$, …) is computed once per
//! call instead of once in the plant, in $T$ and in $\alpha, \beta$.
//!
//! ## References
//! - A. Isidori, *Nonlinear Control Systems*, 3rd ed., Springer 1995, §4.2, §4.5.
//! - H. K. Khalil, *Nonlinear Systems*, 3rd ed., 2002, §13.2–13.4.

use std::cell::RefCell;
use std::collections::{BTreeMap, HashMap};
use std::sync::{Arc, Mutex};

use brunovsky_lie::{CompiledTuple, ControlAffine, FeedbackLinearization, LieError};
use brunovsky_ode::{Integrator, Rhs, Stats};
use brunovsky_sym::{Backend, Compiled, Evaluate, Expr, FastProgram, Symbol, compile, compile_with_lets};
use nalgebra::{SMatrix, SVector};

use crate::Complex64;
use crate::error::ControlError;
use crate::lyapunov::{CompiledField, bound_params};
use crate::poles::chain_gains_of;

/// Up to this many arguments $(x, w)$ of the controller's law live on the stack in
/// [`FeedbackLinearizingController::control`]; larger systems use a per-thread buffer.
const LAW_ARGS_ON_STACK: usize = 16;

thread_local! {
    /// Arguments of [`FeedbackLinearizingController::control`] for systems of
    /// [`LAW_ARGS_ON_STACK`] or more states (per thread, so the controller is `Sync` and its
    /// calls take `&self`).
    static U_SCRATCH: RefCell<Vec<f64>> = const { RefCell::new(Vec::new()) };
}

/// A reference for the output, $y_d(t)$, with its derivatives up to order `N`.
pub trait OutputReference<const N: usize> {
    /// $(Y_d, y_d^{(N)})$ at `t`, with $Y_d = (y_d, \dot y_d, \dots, y_d^{(N-1)})$.
    fn eval(&self, t: f64) -> (SVector<f64, N>, f64);
}

/// A constant set point $y_d(t) = y$ (all derivatives zero).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstantOutput {
    /// The set point $y$.
    pub y: f64,
}

impl<const N: usize> OutputReference<N> for ConstantOutput {
    /// $Y_d = (y, 0, \dots, 0)$, $y_d^{(N)} = 0$ (for `N = 0` nothing but $0$).
    fn eval(&self, _t: f64) -> (SVector<f64, N>, f64) {
        let mut v = SVector::<f64, N>::zeros();
        if N > 0 {
            v[0] = self.y;
        }
        (v, 0.0)
    }
}

/// A sinusoid $y_d(t) = c + a \sin(\omega t + \varphi)$, whose $k$-th derivative is
/// $a\,\omega^k \sin(\omega t + \varphi + k\pi/2)$.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SineOutput {
    /// Offset $c$.
    pub offset: f64,
    /// Amplitude $a$.
    pub amplitude: f64,
    /// Angular frequency $\omega$ (rad/s).
    pub omega: f64,
    /// Phase $\varphi$ (rad).
    pub phase: f64,
}

impl SineOutput {
    /// The `k`-th derivative at `t`.
    pub fn derivative(&self, k: usize, t: f64) -> f64 {
        let arg = self.omega * t + self.phase + k as f64 * std::f64::consts::FRAC_PI_2;
        let d = self.amplitude * self.omega.powi(k as i32) * arg.sin();
        if k == 0 { self.offset + d } else { d }
    }
}

impl<const N: usize> OutputReference<N> for SineOutput {
    fn eval(&self, t: f64) -> (SVector<f64, N>, f64) {
        (
            SVector::<f64, N>::from_fn(|i, _| self.derivative(i, t)),
            self.derivative(N, t),
        )
    }
}

/// The dynamics $\dot x = f(x) + \sum_j g_j(x) u_j$ of a [`ControlAffine`]
/// system, compiled once (parameters folded in); evaluation allocates nothing.
#[derive(Debug, Clone)]
pub struct AffineDynamics {
    field: CompiledField,
    n: usize,
    m: usize,
}

impl AffineDynamics {
    /// Compiles $f + \sum_j g_j u_j$ over $(x, u)$.
    ///
    /// # Errors
    /// Parameter errors when `sys` has symbolic parameters; compilation errors.
    pub fn new(sys: &ControlAffine) -> Result<Self, ControlError> {
        Ok(Self {
            field: CompiledField::new(sys, "simulating the plant")?,
            n: sys.n(),
            m: sys.m(),
        })
    }

    /// Number of states.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Number of inputs.
    pub fn m(&self) -> usize {
        self.m
    }

    /// $\dot x = f(x) + g(x) u$ into `out`.
    ///
    /// # Panics
    /// When `x`, `out` do not have `n` entries or `u` does not have `m`.
    #[track_caller]
    pub fn eval(&mut self, x: &[f64], u: &[f64], out: &mut [f64]) {
        assert!(
            x.len() == self.n && out.len() == self.n,
            "x and out need {} entries",
            self.n
        );
        assert!(u.len() == self.m, "u needs {} entries", self.m);
        self.field.set_input(u);
        self.field.eval_f(x, out);
    }
}

/// The feedback-linearizing controller $u = \alpha(x) + \beta(x)\,v$ with
/// $v = k^\top T(x)$ (regulation) or $v = y_d^{(N)} + k^\top (T(x) - Y_d)$
/// (tracking); `N` is the state dimension $n$ (module docs).
///
/// # Examples
/// ```
/// use brunovsky_control::FeedbackLinearizingController;
/// use brunovsky_plants::FlexibleJoint;
/// let sys = FlexibleJoint::default().control_affine();
/// let ctrl = FeedbackLinearizingController::<4>::with_poles(&sys, &sys.outputs()[0], &[-1.0, -2.0, -3.0, -4.0]).unwrap();
/// assert_eq!(ctrl.gains().as_slice(), &[-24.0, -50.0, -35.0, -10.0]);
/// let x = nalgebra::Vector4::new(0.1, 0.2, 0.3, 0.4);
/// assert!(ctrl.control(&x).is_finite());
/// ```
#[derive(Debug, Clone)]
pub struct FeedbackLinearizingController<const N: usize> {
    tuple: CompiledTuple,
    k: SVector<f64, N>,
    /// The tuple's expressions with the parameters folded in, for fused closed loops.
    law: Arc<BoundLaw>,
    /// $u = \alpha + \beta\,k^\top T$ over $x$ as one program (regulation: the state is the
    /// argument slice, nothing copied).
    u_reg: FastProgram,
    /// $u = \alpha + \beta\,(k^\top T + w)$ over $(x, w)$ as one program (tracking).
    u_prog: FastProgram,
    /// The last closed loop compiled for this controller, keyed by the plant's bound field
    /// (a [`LinearizedLoop::new`] on the same plant reuses its native code).
    loop_cache: Arc<Mutex<Option<LoopEntry>>>,
}

/// A compiled closed loop and the plant field it was compiled for.
type LoopEntry = (Vec<Expr>, FastProgram);

/// $T$, $\alpha$, $\beta$ over the states of the tuple, parameters folded in as constants.
#[derive(Debug)]
struct BoundLaw {
    states: Vec<Symbol>,
    t: Vec<Expr>,
    alpha: Expr,
    beta: Expr,
}

/// The substitution binding every parameter of `params` to its value.
///
/// # Errors
/// [`LieError::UnboundParameters`] naming the unbound ones (`what` says what needed them);
/// [`ControlError::InvalidParameter`] for a non-finite value.
pub(crate) fn param_values(
    params: &BTreeMap<Symbol, Option<f64>>,
    what: &str,
) -> Result<HashMap<Symbol, Expr>, ControlError> {
    let missing: Vec<String> = params
        .iter()
        .filter(|(_, v)| v.is_none())
        .map(|(p, _)| p.name().to_string())
        .collect();
    if !missing.is_empty() {
        return Err(ControlError::Lie(LieError::UnboundParameters {
            names: missing,
            what: what.into(),
        }));
    }
    let mut values = HashMap::new();
    for (p, v) in params {
        let v = v.unwrap_or(f64::NAN);
        let e = Expr::float(v).map_err(|_| ControlError::InvalidParameter {
            name: p.name().to_string(),
            value: v,
            valid: "finite parameter values".into(),
        })?;
        values.insert(p.clone(), e);
    }
    Ok(values)
}

impl BoundLaw {
    fn new(lin: &FeedbackLinearization) -> Result<Self, ControlError> {
        let values = param_values(&lin.params, "compiling the controller")?;
        Ok(Self {
            states: lin.states.clone(),
            t: lin.t.iter().map(|e| e.subs(&values)).collect(),
            alpha: lin.alpha.subs(&values),
            beta: lin.beta.subs(&values),
        })
    }
}

/// $u = \alpha + \beta\,(k^\top T + w)$ symbolically (`w` absent: regulation).
pub(crate) fn law_expr(
    t: &[Expr],
    alpha: &Expr,
    beta: &Expr,
    k: &[f64],
    w: Option<&Expr>,
) -> Result<Expr, ControlError> {
    let n = t.len();
    if k.len() != n {
        return Err(ControlError::Shape {
            what: "gain k".into(),
            expected: format!("{n} entries"),
            got: format!("{}", k.len()),
        });
    }
    let mut v = Expr::zero();
    for (i, (ki, ti)) in k.iter().zip(t).enumerate() {
        let c = Expr::float(*ki).map_err(|_| ControlError::InvalidParameter {
            name: format!("k[{i}]"),
            value: *ki,
            valid: "finite gains".into(),
        })?;
        v = v + c * ti;
    }
    if let Some(w) = w {
        v = v + w;
    }
    Ok(alpha + &(beta * &v))
}

impl<const N: usize> FeedbackLinearizingController<N> {
    /// The controller from a derived tuple and a gain `k` (all parameters of the
    /// tuple must be bound).
    ///
    /// # Errors
    /// [`ControlError::Shape`] when the tuple's `n` differs from `N`;
    /// [`ControlError::InvalidParameter`] for a non-finite gain; compilation errors.
    pub fn new(lin: &FeedbackLinearization, k: SVector<f64, N>) -> Result<Self, ControlError> {
        if lin.n() != N {
            return Err(ControlError::Shape {
                what: "feedback-linearizing tuple".into(),
                expected: format!("n = {N} states"),
                got: format!("n = {}", lin.n()),
            });
        }
        if let Some((i, v)) = k.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(ControlError::InvalidParameter {
                name: format!("k[{i}]"),
                value: *v,
                valid: "finite gains".into(),
            });
        }
        let law = BoundLaw::new(lin)?;
        let u_reg = law_expr(&law.t, &law.alpha, &law.beta, k.as_slice(), None)?;
        let u_reg = FastProgram::new(compile(&[u_reg], &law.states)?);
        let w = reference_symbol();
        let u = law_expr(
            &law.t,
            &law.alpha,
            &law.beta,
            k.as_slice(),
            Some(&Expr::symbol(&w)),
        )?;
        let mut inputs = law.states.clone();
        inputs.push(w);
        let u_prog = FastProgram::new(compile(&[u], &inputs)?);
        Ok(Self {
            tuple: lin.compile()?,
            k,
            law: Arc::new(law),
            u_reg,
            u_prog,
            loop_cache: Arc::new(Mutex::new(None)),
        })
    }

    /// Derives the tuple of output `h` of `sys` and places the poles of
    /// $A_c + B_c k^\top$ at `poles` (`N` of them: `f64` for real poles, or [`Complex64`]
    /// with complex poles in conjugate pairs).
    ///
    /// # Errors
    /// Lie errors (relative degree below `N`, …), [`ControlError::PoleCount`],
    /// pole errors ([`ControlError::MissingConjugate`] for an unpaired complex pole) and shape
    /// errors.
    pub fn with_poles<P: Copy + Into<Complex64>>(
        sys: &ControlAffine,
        h: &Expr,
        poles: &[P],
    ) -> Result<Self, ControlError> {
        if poles.len() != N {
            return Err(ControlError::PoleCount {
                n: N,
                got: poles.len(),
            });
        }
        let lin = FeedbackLinearization::new(sys, h)?;
        let k = chain_gains_of(poles)?;
        Self::new(&lin, SVector::<f64, N>::from_column_slice(k.as_slice()))
    }

    /// The gain $k$.
    pub fn gains(&self) -> &SVector<f64, N> {
        &self.k
    }

    /// The compiled tuple.
    pub fn tuple(&self) -> &CompiledTuple {
        &self.tuple
    }

    /// The regulation law $u = \alpha + \beta\,k^\top T$ as one program over $x$, parameters
    /// folded in (what [`FeedbackLinearizingController::control`] runs).
    pub fn law_program(&self) -> &Compiled {
        self.u_reg.program()
    }

    /// The tracking law $u = \alpha + \beta\,(k^\top T + w)$ as one program over $(x, w)$,
    /// parameters folded in (what [`FeedbackLinearizingController::tracking_control`] runs).
    pub fn tracking_law_program(&self) -> &Compiled {
        self.u_prog.program()
    }

    /// The backend the laws run on ([`Backend::Native`] unless brunovsky-sym's `jit` feature is
    /// off or the host is unsupported).
    pub fn backend(&self) -> Backend {
        self.u_reg.backend()
    }

    /// $z = T(x)$.
    pub fn transform(&self, x: &SVector<f64, N>) -> SVector<f64, N> {
        let mut z = SVector::<f64, N>::zeros();
        self.tuple.t(x.as_slice(), z.as_mut_slice());
        z
    }

    /// $u = \alpha(x) + \beta(x)\,(k^\top T(x) + w)$ by the one-program law: the arguments
    /// $(x, w)$ on the stack (up to [`LAW_ARGS_ON_STACK`] of them, else a per-thread buffer) and
    /// [`FastProgram::call`], i.e. one indirect call into native code that needs no scratch. No
    /// allocation per call.
    #[inline]
    fn law_at(&self, x: &SVector<f64, N>, w: f64) -> f64 {
        let mut u = [0.0];
        if N < LAW_ARGS_ON_STACK {
            let mut args = [0.0; LAW_ARGS_ON_STACK];
            args[..N].copy_from_slice(x.as_slice());
            args[N] = w;
            self.u_prog.call(&args[..=N], &mut u);
        } else {
            U_SCRATCH.with(|s| {
                let mut s = s.borrow_mut();
                if s.len() < N + 1 {
                    s.resize(N + 1, 0.0);
                }
                s[..N].copy_from_slice(x.as_slice());
                s[N] = w;
                self.u_prog.call(&s[..=N], &mut u);
            });
        }
        u[0]
    }

    /// Regulation: $u = \alpha(x) + \beta(x)\,k^\top T(x)$, evaluated as one compiled
    /// program over $x$ (native code when available: one indirect call, no scratch, no copy).
    #[inline]
    pub fn control(&self, x: &SVector<f64, N>) -> f64 {
        let mut u = [0.0];
        self.u_reg.call(x.as_slice(), &mut u);
        u[0]
    }

    /// Tracking: $u = \alpha(x) + \beta(x)\,\big(y_d^{(N)} + k^\top (T(x) - Y_d)\big)$,
    /// evaluated as $\alpha + \beta\,(k^\top T(x) + w)$ with $w = y_d^{(N)} - k^\top Y_d$ by
    /// one compiled program.
    pub fn tracking_control(&self, x: &SVector<f64, N>, y_d: &SVector<f64, N>, y_d_n: f64) -> f64 {
        self.law_at(x, y_d_n - self.k.dot(y_d))
    }

    /// The closed-loop matrix $A_c + B_c k^\top$ (companion form, last row $k^\top$).
    pub fn closed_loop_matrix(&self) -> SMatrix<f64, N, N> {
        let mut a = SMatrix::<f64, N, N>::zeros();
        for i in 0..N.saturating_sub(1) {
            a[(i, i + 1)] = 1.0;
        }
        for j in 0..N {
            a[(N - 1, j)] += self.k[j];
        }
        a
    }
}

/// The regulated closed loop as a symbolic system without inputs,
/// $\dot x = f(x) + g(x)\,\big(\alpha(x) + \beta(x)\,k^\top T(x)\big)$, for
/// Lyapunov's indirect method ([`crate::find_equilibria`]) or printing. Its equilibrium
/// $T^{-1}(0)$ has the Jacobian eigenvalues of $A_c + B_c k^\top$ (the poles), since
/// $T$ is a local diffeomorphism.
///
/// # Errors
/// [`ControlError::Shape`] when `k` does not have `n` entries;
/// [`ControlError::InvalidParameter`] for a non-finite gain; Lie errors
/// (single input, relative degree).
pub fn closed_loop_system(sys: &ControlAffine, h: &Expr, k: &[f64]) -> Result<ControlAffine, ControlError> {
    let lin = FeedbackLinearization::new(sys, h)?;
    let f = closed_loop_field(&lin, k)?;
    Ok(ControlAffine::new(
        format!("{} under feedback linearization", sys.name()),
        sys.states().to_vec(),
        vec![],
        f,
        vec![],
        sys.outputs().to_vec(),
        sys.params().clone(),
    )?)
}

/// $f(x) + g(x)\,\big(\alpha(x) + \beta(x)\,k^\top T(x)\big)$ of a derived tuple, symbolically.
fn closed_loop_field(lin: &FeedbackLinearization, k: &[f64]) -> Result<Vec<Expr>, ControlError> {
    let u = law_expr(&lin.t, &lin.alpha, &lin.beta, k, None)?;
    Ok(lin.f.iter().zip(&lin.g).map(|(fi, gi)| fi + &(gi * &u)).collect())
}

/// The regulated closed loop $\dot x = f(x) + g(x)\,\big(\alpha(x) + \beta(x)\,k^\top T(x)\big)$
/// compiled as **one** program over the states (parameters folded in as constants), as a
/// brunovsky-ode right-hand side: the same field as [`LinearizedLoop`] without reference, but
/// every shared subexpression (e.g. $\sin x_2$, $\cos x_2$, $L_f^k h$) is computed once per call
/// instead of once in the plant, in $T$ and in $\alpha, \beta$. No allocation per call.
///
/// # Examples
/// ```
/// use brunovsky_control::FusedLinearizedLoop;
/// use brunovsky_ode::Rhs;
/// use brunovsky_plants::FlexibleJoint;
/// let sys = FlexibleJoint::default().control_affine();
/// let mut lp = FusedLinearizedLoop::<4>::with_poles(&sys, &sys.outputs()[0], &[-1.0, -2.0, -3.0, -4.0]).unwrap();
/// let dx = lp.eval(0.0, &nalgebra::Vector4::new(0.1, 0.2, 0.3, 0.4));
/// assert_eq!(dx[0], 0.3); // x1' = x3
/// ```
#[derive(Debug, Clone)]
pub struct FusedLinearizedLoop<const N: usize> {
    prog: FastProgram,
    ws: Vec<f64>,
}

impl<const N: usize> FusedLinearizedLoop<N> {
    /// Compiles the closed loop of the derived tuple `lin` under the gain `k`
    /// (all parameters of `lin` must be bound).
    ///
    /// # Errors
    /// [`ControlError::Shape`] when the tuple's `n` differs from `N`;
    /// [`ControlError::InvalidParameter`] for a non-finite gain; unbound parameters
    /// ([`brunovsky_lie::LieError::UnboundParameters`]); compilation errors.
    pub fn new(lin: &FeedbackLinearization, k: &SVector<f64, N>) -> Result<Self, ControlError> {
        if lin.n() != N {
            return Err(ControlError::Shape {
                what: "feedback-linearizing tuple".into(),
                expected: format!("n = {N} states"),
                got: format!("n = {}", lin.n()),
            });
        }
        let values = param_values(&lin.params, "compiling the fused closed loop")?;
        let field: Vec<Expr> = closed_loop_field(lin, k.as_slice())?
            .iter()
            .map(|e| e.subs(&values))
            .collect();
        let prog = FastProgram::new(compile(&field, &lin.states)?);
        let ws = vec![0.0; prog.scratch_len()];
        Ok(Self { prog, ws })
    }

    /// Derives the tuple of output `h` of `sys` and places the poles of
    /// $A_c + B_c k^\top$ at `poles` (`N` of them, real or complex-conjugate pairs), as
    /// [`FeedbackLinearizingController::with_poles`].
    ///
    /// # Errors
    /// Lie errors, [`ControlError::PoleCount`], pole, shape and compilation errors.
    pub fn with_poles<P: Copy + Into<Complex64>>(
        sys: &ControlAffine,
        h: &Expr,
        poles: &[P],
    ) -> Result<Self, ControlError> {
        if poles.len() != N {
            return Err(ControlError::PoleCount {
                n: N,
                got: poles.len(),
            });
        }
        let lin = FeedbackLinearization::new(sys, h)?;
        let k = chain_gains_of(poles)?;
        Self::new(&lin, &SVector::<f64, N>::from_column_slice(k.as_slice()))
    }

    /// The compiled program ($N$ inputs $x$, $N$ outputs $\dot x$).
    pub fn program(&self) -> &Compiled {
        self.prog.program()
    }

    /// The backend the program runs on.
    pub fn backend(&self) -> Backend {
        self.prog.backend()
    }
}

impl<const N: usize> Rhs<N> for FusedLinearizedLoop<N> {
    fn eval(&mut self, _t: f64, x: &SVector<f64, N>) -> SVector<f64, N> {
        let mut out = SVector::<f64, N>::zeros();
        self.prog.eval(x.as_slice(), &mut self.ws, out.as_mut_slice());
        out
    }

    fn eval_into(&mut self, _t: f64, x: &SVector<f64, N>, dy: &mut SVector<f64, N>) {
        self.prog.eval(x.as_slice(), &mut self.ws, dy.as_mut_slice());
    }
}

/// The closed loop $\dot x = f(x) + g(x)\,u(t, x)$ with the feedback-linearizing
/// controller, as a brunovsky-ode right-hand side (no allocation per call).
///
/// The right-hand side is one compiled program over $(x, w)$,
/// $$u = \alpha(x) + \beta(x)\,(k^\top T(x) + w), \qquad \dot x = f(x) + g(x)\,u,$$
/// ($u$ a value of the program, not substituted into $g u$, so nothing cancels where the
/// controller's $u$ is infinite; [`brunovsky_sym::compile_with_lets`]) with $w = 0$ (regulation) or $w = y_d^{(N)}(t) - k^\top Y_d(t)$ (tracking): the same
/// field as the plant fed with [`FeedbackLinearizingController::control`] /
/// [`FeedbackLinearizingController::tracking_control`], up to rounding (the fused program
/// shares subexpressions and sums in another order), run as native code when available
/// ([`LinearizedLoop::backend`]). The plant `sys` may differ from the system the controller was
/// derived from (model mismatch): its own parameters are folded into $f, g$, the controller's
/// into $T, \alpha, \beta$, and the $i$-th state of the controller is the $i$-th state of `sys`.
///
/// # Examples
/// ```
/// use brunovsky_control::{FeedbackLinearizingController, LinearizedLoop};
/// use brunovsky_ode::Rhs;
/// use brunovsky_plants::FlexibleJoint;
/// let sys = FlexibleJoint::default().control_affine();
/// let ctrl = FeedbackLinearizingController::<4>::with_poles(&sys, &sys.outputs()[0], &[-1.0, -2.0, -3.0, -4.0]).unwrap();
/// let mut lp = LinearizedLoop::new(&sys, &ctrl, None).unwrap();
/// let x = nalgebra::Vector4::new(0.1, 0.2, 0.3, 0.4);
/// let dx = lp.eval(0.0, &x);
/// assert_eq!(dx[0], 0.3); // x1' = x3
/// ```
pub struct LinearizedLoop<'a, const N: usize> {
    prog: FastProgram,
    /// $(x, w)$
    args: Vec<f64>,
    scratch: Vec<f64>,
    ctrl: &'a FeedbackLinearizingController<N>,
    reference: Option<&'a dyn OutputReference<N>>,
}

/// The input symbol $w$ of the fused loop (a name no parsed system can use).
pub(crate) fn reference_symbol() -> Symbol {
    Symbol::new("w#reference")
}

/// The plant's $f$ and $g$ (first input) with its parameters folded in.
///
/// # Errors
/// [`ControlError::Shape`] when `sys` does not have `n` states and one input; parameter errors.
pub(crate) fn bound_single_input_plant(
    sys: &ControlAffine,
    n: usize,
) -> Result<(Vec<Expr>, Vec<Expr>), ControlError> {
    if sys.n() != n || sys.m() != 1 {
        return Err(ControlError::Shape {
            what: format!("system `{}`", sys.name()),
            expected: format!("{n} states and 1 input"),
            got: format!("{} states and {} inputs", sys.n(), sys.m()),
        });
    }
    let (names, values) = bound_params(sys, "simulating the plant")?;
    let mut plant_values = HashMap::new();
    for (p, v) in names.iter().zip(values) {
        let e = Expr::float(v).map_err(|_| ControlError::InvalidParameter {
            name: p.name().to_string(),
            value: v,
            valid: "finite parameter values".into(),
        })?;
        plant_values.insert(p.clone(), e);
    }
    let f = sys.f().iter().map(|e| e.subs(&plant_values)).collect();
    let g = sys.g()[0].iter().map(|e| e.subs(&plant_values)).collect();
    Ok((f, g))
}

/// The closed loop $\dot x = f(x) + g(x)\,u$ as one program over $(x, w)$ (`states`, then the
/// reference input $w$), with `u` (an expression of the states and $w$) computed once as a let:
/// $g u$ must not simplify ($x_1 \cdot (1/x_1)\,v$ is not $v$ where the controller's $u$ is
/// infinite), only share subexpressions with $f$ and $g$.
pub(crate) fn closed_loop_program(
    f: &[Expr],
    g: &[Expr],
    u: Expr,
    states: &[Symbol],
) -> Result<FastProgram, ControlError> {
    let u_sym = Symbol::new("u#control");
    let field: Vec<Expr> = f
        .iter()
        .zip(g)
        .map(|(f, g)| f + &(g * Expr::symbol(&u_sym)))
        .collect();
    let mut inputs = states.to_vec();
    inputs.push(reference_symbol());
    Ok(FastProgram::new(compile_with_lets(
        &[(u_sym, u)],
        &field,
        &inputs,
    )?))
}

/// `e` with the symbols `from[i]` renamed to `to[i]` (the controller's states to the plant's,
/// position by position).
pub(crate) fn rename_states(from: &[Symbol], to: &[Symbol]) -> impl Fn(&Expr) -> Expr {
    let rename: HashMap<Symbol, Expr> = from
        .iter()
        .zip(to)
        .filter(|(a, b)| a != b)
        .map(|(a, b)| (a.clone(), Expr::symbol(b)))
        .collect();
    move |e: &Expr| {
        if rename.is_empty() {
            e.clone()
        } else {
            e.subs(&rename)
        }
    }
}

/// The fused closed-loop program of `sys` under `ctrl` over $(x, w)$ (module docs), cached in
/// the controller per plant.
fn fused_loop_program<const N: usize>(
    sys: &ControlAffine,
    ctrl: &FeedbackLinearizingController<N>,
) -> Result<FastProgram, ControlError> {
    let (f, g) = bound_single_input_plant(sys, N)?;
    let mut key: Vec<Expr> = f;
    key.extend(g);
    key.extend(sys.states().iter().map(Expr::symbol));
    let mut cache = ctrl.loop_cache.lock().unwrap_or_else(|p| p.into_inner());
    if let Some((k, prog)) = cache.as_ref()
        && *k == key
    {
        return Ok(prog.clone());
    }
    let law = &ctrl.law;
    // the controller's states are the plant's, position by position
    let re = rename_states(&law.states, sys.states());
    let t: Vec<Expr> = law.t.iter().map(&re).collect();
    let w = Expr::symbol(&reference_symbol());
    let u = law_expr(&t, &re(&law.alpha), &re(&law.beta), ctrl.k.as_slice(), Some(&w))?;
    let prog = closed_loop_program(&key[..N], &key[N..2 * N], u, sys.states())?;
    *cache = Some((key, prog.clone()));
    Ok(prog)
}

impl<'a, const N: usize> LinearizedLoop<'a, N> {
    /// The loop of `sys` (single input, `N` states) under `ctrl`, regulating
    /// (`reference = None`) or tracking.
    ///
    /// # Errors
    /// [`ControlError::Shape`] when `sys` does not have `N` states and one input;
    /// parameter and compilation errors.
    pub fn new(
        sys: &ControlAffine,
        ctrl: &'a FeedbackLinearizingController<N>,
        reference: Option<&'a dyn OutputReference<N>>,
    ) -> Result<Self, ControlError> {
        let prog = fused_loop_program(sys, ctrl)?;
        Ok(Self {
            args: vec![0.0; N + 1],
            scratch: vec![0.0; prog.scratch_len()],
            prog,
            ctrl,
            reference,
        })
    }

    /// The control applied at `(t, x)` ([`FeedbackLinearizingController::control`] or
    /// [`FeedbackLinearizingController::tracking_control`]).
    pub fn control(&self, t: f64, x: &SVector<f64, N>) -> f64 {
        match self.reference {
            None => self.ctrl.control(x),
            Some(r) => {
                let (yd, ydn) = r.eval(t);
                self.ctrl.tracking_control(x, &yd, ydn)
            }
        }
    }

    /// The fused program ($N + 1$ inputs $(x, w)$, $N$ outputs $\dot x$).
    pub fn program(&self) -> &Compiled {
        self.prog.program()
    }

    /// The backend the fused program runs on.
    pub fn backend(&self) -> Backend {
        self.prog.backend()
    }
}

impl<const N: usize> LinearizedLoop<'_, N> {
    /// $\dot x = f(x) + g(x)\,u(x, w)$ into `out`, `w` from the reference at `t` (0 when
    /// regulating): the arguments $(x, w)$ go to the loop's own buffer, and the fused program
    /// writes straight into `out`.
    #[inline]
    fn eval_in_place(&mut self, t: f64, x: &SVector<f64, N>, out: &mut SVector<f64, N>) {
        let w = match self.reference {
            None => 0.0,
            Some(r) => {
                let (yd, ydn) = r.eval(t);
                ydn - self.ctrl.k.dot(&yd)
            }
        };
        // `args` has N + 1 entries since `new`: one bounds check, no zeroing
        let args = &mut self.args[..=N];
        args[..N].copy_from_slice(x.as_slice());
        args[N] = w;
        self.prog.eval(args, &mut self.scratch, out.as_mut_slice());
    }
}

impl<const N: usize> Rhs<N> for LinearizedLoop<'_, N> {
    #[inline]
    fn eval(&mut self, t: f64, x: &SVector<f64, N>) -> SVector<f64, N> {
        let mut out = SVector::<f64, N>::zeros();
        self.eval_in_place(t, x, &mut out);
        out
    }

    #[inline]
    fn eval_into(&mut self, t: f64, x: &SVector<f64, N>, dy: &mut SVector<f64, N>) {
        self.eval_in_place(t, x, dy);
    }
}

/// The closed loop in $x$ beside the linear model, at the same output times.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearModelComparison<const N: usize> {
    /// Output times.
    pub t: Vec<f64>,
    /// $x(t)$ of the nonlinear closed loop.
    pub x: Vec<SVector<f64, N>>,
    /// $T(x(t))$ (regulation) or $T(x(t)) - Y_d(t)$ (tracking).
    pub z_of_x: Vec<SVector<f64, N>>,
    /// The linear model $z(t)$ (or $e(t)$), $\dot z = (A_c + B_c k^\top) z$.
    pub z_model: Vec<SVector<f64, N>>,
    /// The control $u(t)$ along the nonlinear loop.
    pub u: Vec<f64>,
    /// $\max_t \|T(x(t)) - z(t)\|_\infty$ (tracking: of the errors).
    pub max_deviation: f64,
    /// The time where it occurs.
    pub max_deviation_at: f64,
    /// $\max_t \|T(x(t)) - e^{(A_c + B_c k^\top)(t - t_0)} z_0\|_\infty$: the same check
    /// against the exact solution of the linear model (matrix exponential), which
    /// separates the nonlinear loop's integration error from the model's.
    pub max_deviation_exact: f64,
    /// Work of the nonlinear integration.
    pub stats_plant: Stats,
    /// Work of the linear integration.
    pub stats_model: Stats,
    /// `Some((t_a, t_b))` when $\beta = 1 / L_g L_f^{n-1} h$ changes sign (or is zero or not finite)
    /// between the output times `t_a` and `t_b`: the trajectory crossed the singular set, where
    /// $u$ is unbounded even though $g(x)\,u$ may stay finite and the integrator step over it.
    /// The results then end at `t_a` ([`crate::DynLinearModelComparison::singular_crossing`]).
    pub singular_crossing: Option<(f64, f64)>,
}

/// Where a run at output times `t` with states `x` crosses the singular set of a scalar `s`
/// ($\beta$, $\det A$): the first output `j > 0` where $s(x_j)$ is zero, not finite, or of the
/// other sign than $s(x_0)$, with the interval $(t_{j-1}, t_j)$ it lies in. `None` when there is
/// none, or when $s(x_0)$ is itself zero or not finite.
pub(crate) fn singular_crossing<X>(
    t: &[f64],
    x: &[X],
    mut s: impl FnMut(&X) -> f64,
) -> Option<(usize, (f64, f64))> {
    let s0 = s(x.first()?);
    let j = x.iter().position(|xi| {
        let v = s(xi);
        !(v.is_finite() && v != 0.0 && (v > 0.0) == (s0 > 0.0))
    })?;
    (j > 0).then(|| (j, (t[j - 1], t[j])))
}

/// Simulates the loop of `sys` under `ctrl` from `x0` and the linear model
/// from $z_0 = T(x_0)$ (tracking: $e_0 = T(x_0) - Y_d(t_0)$), both with
/// `integrator`, output at `times` (at least two, strictly monotone; the first
/// is the start time), and compares them (module docs). Where $\beta(x(t))$ leaves the sign it
/// has at $x_0$ between two output times, the results end at the earlier one
/// ([`LinearModelComparison::singular_crossing`]).
///
/// # Errors
/// Shape, parameter and integrator errors ([`ControlError::Ode`]; a control
/// that becomes infinite, e.g. where $L_g L_f^{n-1} h = 0$, surfaces as the
/// integrator's `NonFinite`).
pub fn compare_with_linear_model<const N: usize, I: Integrator>(
    sys: &ControlAffine,
    ctrl: &FeedbackLinearizingController<N>,
    reference: Option<&dyn OutputReference<N>>,
    x0: &SVector<f64, N>,
    times: &[f64],
    integrator: &I,
) -> Result<LinearModelComparison<N>, ControlError> {
    let mut lp = LinearizedLoop::new(sys, ctrl, reference)?;
    let mut sol = integrator.solve_at(&mut lp, times, x0)?;
    // past a crossing of L_g L_f^(n-1) h = 0 (beta infinite there) the results end
    let crossing = singular_crossing(&sol.t, &sol.y, |x| ctrl.tuple().beta(x.as_slice()));
    if let Some((j, _)) = crossing {
        sol.t.truncate(j);
        sol.y.truncate(j);
    }
    let singular_crossing = crossing.map(|(_, c)| c);
    let kept = sol.t.len();
    let y_d = |t: f64| reference.map_or_else(SVector::<f64, N>::zeros, |r| r.eval(t).0);
    let a = ctrl.closed_loop_matrix();
    let t0 = times.first().copied().unwrap_or(0.0);
    let z0 = ctrl.transform(x0) - y_d(t0);
    let mut lin = |_t: f64, z: &SVector<f64, N>| a * z;
    // (at least two output times for the integrator; the extra one is dropped)
    let mut model = integrator.solve_at(&mut lin, &times[..kept.max(2).min(times.len())], &z0)?;
    model.t.truncate(kept);
    model.y.truncate(kept);
    let mut z_of_x = Vec::with_capacity(sol.len());
    let mut u = Vec::with_capacity(sol.len());
    let mut max_deviation = 0.0f64;
    let mut max_deviation_at = t0;
    let mut max_deviation_exact = 0.0f64;
    let a_dyn = nalgebra::DMatrix::from_column_slice(N, N, a.as_slice());
    let z0_dyn = nalgebra::DVector::from_column_slice(z0.as_slice());
    for ((t, x), zm) in sol.t.iter().zip(&sol.y).zip(&model.y) {
        let z = ctrl.transform(x) - y_d(*t);
        let d = (z - zm).amax();
        if !d.is_finite() {
            return Err(ControlError::NonFiniteSimulation {
                what: "T(x(t)) - z(t)".into(),
                t: *t,
            });
        }
        if d > max_deviation {
            max_deviation = d;
            max_deviation_at = *t;
        }
        let exact = (&a_dyn * (*t - t0)).exp() * &z0_dyn;
        let dev = z
            .iter()
            .zip(exact.iter())
            .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
        max_deviation_exact = max_deviation_exact.max(dev);
        z_of_x.push(z);
        u.push(lp.control(*t, x));
    }
    Ok(LinearModelComparison {
        t: sol.t,
        x: sol.y,
        z_of_x,
        z_model: model.y,
        u,
        max_deviation,
        max_deviation_at,
        max_deviation_exact,
        stats_plant: sol.stats,
        stats_model: model.stats,
        singular_crossing,
    })
}

/// The compiled parts of a feedback-linearizing controller whose state dimension is known only
/// at run time ([`crate::DynLinearizingController`]): the same tuple, one-program law and fused
/// closed loop as [`FeedbackLinearizingController`] builds (so both evaluate bit for bit alike),
/// without the compile-time `N`.
#[derive(Debug, Clone)]
pub(crate) struct DynLawParts {
    pub(crate) tuple: CompiledTuple,
    /// $u = \alpha + \beta\,(k^\top T + w)$ over $(x, w)$.
    pub(crate) u_prog: FastProgram,
    law: Arc<BoundLaw>,
    loop_cache: Arc<Mutex<Option<LoopEntry>>>,
}

impl DynLawParts {
    /// The parts for tuple `lin` and gain `k` (`lin.n()` finite entries).
    ///
    /// # Errors
    /// [`ControlError::Shape`] when `k` does not have `n` entries;
    /// [`ControlError::InvalidParameter`] for a non-finite gain; parameter and compilation errors.
    pub(crate) fn new(lin: &FeedbackLinearization, k: &[f64]) -> Result<Self, ControlError> {
        if k.len() != lin.n() {
            return Err(ControlError::Shape {
                what: "gain k".into(),
                expected: format!("{} entries", lin.n()),
                got: format!("{}", k.len()),
            });
        }
        if let Some((i, v)) = k.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(ControlError::InvalidParameter {
                name: format!("k[{i}]"),
                value: *v,
                valid: "finite gains".into(),
            });
        }
        let law = BoundLaw::new(lin)?;
        let w = reference_symbol();
        let u = law_expr(&law.t, &law.alpha, &law.beta, k, Some(&Expr::symbol(&w)))?;
        let mut inputs = law.states.clone();
        inputs.push(w);
        let u_prog = FastProgram::new(compile(&[u], &inputs)?);
        Ok(Self {
            tuple: lin.compile()?,
            u_prog,
            law: Arc::new(law),
            loop_cache: Arc::new(Mutex::new(None)),
        })
    }

    /// The fused closed-loop program of `sys` (`n` states, one input) under the law with gain
    /// `k` over $(x, w)$, as [`LinearizedLoop::new`] compiles it, cached per plant.
    ///
    /// # Errors
    /// [`ControlError::Shape`] when `sys` does not have `k.len()` states and one input;
    /// parameter and compilation errors.
    pub(crate) fn fused_loop(&self, sys: &ControlAffine, k: &[f64]) -> Result<FastProgram, ControlError> {
        let n = k.len();
        if sys.n() != n || sys.m() != 1 {
            return Err(ControlError::Shape {
                what: format!("system `{}`", sys.name()),
                expected: format!("{n} states and 1 input"),
                got: format!("{} states and {} inputs", sys.n(), sys.m()),
            });
        }
        let (names, values) = bound_params(sys, "simulating the plant")?;
        let mut plant_values = HashMap::new();
        for (p, v) in names.iter().zip(values) {
            let e = Expr::float(v).map_err(|_| ControlError::InvalidParameter {
                name: p.name().to_string(),
                value: v,
                valid: "finite parameter values".into(),
            })?;
            plant_values.insert(p.clone(), e);
        }
        let mut key: Vec<Expr> = sys.f().iter().map(|e| e.subs(&plant_values)).collect();
        key.extend(sys.g()[0].iter().map(|e| e.subs(&plant_values)));
        key.extend(sys.states().iter().map(Expr::symbol));
        let mut cache = self.loop_cache.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((cached, prog)) = cache.as_ref()
            && *cached == key
        {
            return Ok(prog.clone());
        }
        let law = &self.law;
        let rename: HashMap<Symbol, Expr> = law
            .states
            .iter()
            .zip(sys.states())
            .filter(|(a, b)| a != b)
            .map(|(a, b)| (a.clone(), Expr::symbol(b)))
            .collect();
        let re = |e: &Expr| {
            if rename.is_empty() {
                e.clone()
            } else {
                e.subs(&rename)
            }
        };
        let t: Vec<Expr> = law.t.iter().map(re).collect();
        let w = Expr::symbol(&reference_symbol());
        let u = law_expr(&t, &re(&law.alpha), &re(&law.beta), k, Some(&w))?;
        // as in fused_loop_program: u is a let, so g u does not simplify
        let u_sym = Symbol::new("u#control");
        let field: Vec<Expr> = (0..n)
            .map(|i| &key[i] + &(&key[n + i] * Expr::symbol(&u_sym)))
            .collect();
        let mut inputs = sys.states().to_vec();
        inputs.push(reference_symbol());
        let prog = FastProgram::new(compile_with_lets(&[(u_sym, u)], &field, &inputs)?);
        *cache = Some((key, prog.clone()));
        Ok(prog)
    }
}
