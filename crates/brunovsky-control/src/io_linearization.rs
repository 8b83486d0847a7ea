//! Input-output linearization of a single-input output $y = h(x)$ with
//! relative degree $r \le n$, and the zero dynamics left over when $r < n$.
//!
//! With $\xi = (h, L_f h, \dots, L_f^{r-1} h)$ the output obeys
//! $$y^{(r)} = L_f^r h(x) + L_g L_f^{r-1} h(x)\, u ,$$
//! so (the slides' $r = 1$ case: $\dot y = L_f h + L_g h\,u$)
//! $$u = a(x) + b(x)\,v, \qquad a = -\frac{L_f^r h}{L_g L_f^{r-1} h}, \qquad b = \frac{1}{L_g L_f^{r-1} h}$$
//! gives $y^{(r)} = v$. The outer loop is
//! $$v = y_d^{(r)} + k^\top (\xi - Y_d), \qquad Y_d = (y_d, \dots, y_d^{(r-1)}),$$
//! with $k = -(a_0, \dots, a_{r-1})$ from the desired poles ([`crate::poles`]),
//! so the tracking error $e = y - y_d$ obeys
//! $e^{(r)} = k_{r} e^{(r-1)} + \dots + k_1 e$. For $r = 1$, $k = -1$ and a constant
//! $y_d$ this is the slides' $v = y_d - y$ and $y - y_d = (y_0 - y_d)\,e^{-t}$.
//!
//! Only the output is linearized: the remaining $n - r$ states $\eta$ follow
//! the internal dynamics, on $\{\xi = 0\}$ the **zero dynamics**
//! $\dot\eta = q(0, \eta)$ (brunovsky-lie's [`ZeroDynamics`]). Their
//! stability at an equilibrium is decided here by Lyapunov's indirect method
//! ([`IoLinearizingController::zero_dynamics_stability`]): unstable zero
//! dynamics mean the output converges while the internal state diverges.
//!
//! # Examples
//! The pendulum with torque and output $y = \dot\theta$ ($r = 1$): $y \to y_d$ as $e^{-t}$.
//! ```
//! use brunovsky_control::ConstantOutput;
//! use brunovsky_control::{IoLinearizingController, simulate_io};
//! use brunovsky_ode::Dop853;
//! use brunovsky_plants::Pendulum;
//! use brunovsky_sym::Expr;
//! use nalgebra::Vector2;
//! let sys = Pendulum::default().control_affine();
//! let ctrl = IoLinearizingController::<2, 1>::with_poles(&sys, &Expr::sym("x2"), &[-1.0], &[0.0, 0.0]).unwrap();
//! let yd = ConstantOutput { y: 1.0 };
//! let run = simulate_io(&sys, &ctrl, Some(&yd), &Vector2::new(0.0, 0.0), &[0.0, 2.0], &Dop853::default()).unwrap();
//! assert!((run.y[1] - (1.0 - (-2.0f64).exp())).abs() < 1e-9);
//! ```
//!
//! ## References
//! - A. Isidori, *Nonlinear Control Systems*, 3rd ed., 1995, §4.3–4.5.
//! - H. K. Khalil, *Nonlinear Systems*, 3rd ed., 2002, §13.2.

use std::cell::RefCell;
use std::collections::BTreeMap;

use brunovsky_lie::{ControlAffine, LieError, RankTolerance, RelativeDegree, ZeroDynamics, relative_degree};
use brunovsky_ode::{Integrator, Rhs, Stats};
use brunovsky_sym::{Backend, Evaluate, Expr, FastProgram, Symbol, compile};
use nalgebra::SVector;

use crate::error::ControlError;
use crate::feedback::{
    OutputReference, bound_single_input_plant, closed_loop_program, law_expr, param_values, reference_symbol,
    rename_states,
};
use crate::lyapunov::{Equilibrium, linearize_at};

thread_local! {
    /// Arguments and outputs of the controller's programs (per thread, sized once).
    static SCRATCH: RefCell<Vec<f64>> = const { RefCell::new(Vec::new()) };
}

/// The input-output linearizing controller of an output with relative degree
/// `R` of a system with `N` states (module docs). Evaluation takes `&self`
/// and allocates nothing per call (a per-thread buffer, sized once); it runs as native code
/// ([`brunovsky_sym::FastProgram`]; the interpreter when brunovsky-sym's `jit` feature is off),
/// the parameters folded in as constants.
#[derive(Debug, Clone)]
pub struct IoLinearizingController<const N: usize, const R: usize> {
    /// outputs: xi_1..xi_R, a, b; inputs: the states
    prog: FastProgram,
    /// $u = a + b\,(k^\top \xi + w)$ over (states, w)
    u_prog: FastProgram,
    /// the states and the law $u$ over (states, w), for closed loops ([`IoLoop`])
    states: Vec<Symbol>,
    u_law: Expr,
    k: SVector<f64, R>,
    relative_degree: RelativeDegree,
    zero_dynamics: Option<ZeroDynamics>,
    sys_params: BTreeMap<Symbol, Option<f64>>,
    a: Expr,
    b: Expr,
}

impl<const N: usize, const R: usize> IoLinearizingController<N, R> {
    /// The controller for output `h` of the single-input `sys` with gain `k`.
    /// When $r < n$ the zero dynamics are computed, their coordinates chosen
    /// to be well conditioned at `zero_dynamics_at` (state order; e.g. an
    /// equilibrium).
    ///
    /// # Errors
    /// [`ControlError::Shape`] when `sys` does not have `N` states or the
    /// relative degree is not `R`; Lie errors (no relative degree, not single
    /// input, zero-dynamics coordinates); parameter errors (all parameters
    /// must be bound); [`ControlError::InvalidParameter`] for a non-finite gain.
    pub fn new(
        sys: &ControlAffine,
        h: &Expr,
        k: SVector<f64, R>,
        zero_dynamics_at: &[f64],
    ) -> Result<Self, ControlError> {
        if sys.n() != N {
            return Err(ControlError::Shape {
                what: format!("system `{}`", sys.name()),
                expected: format!("{N} states"),
                got: format!("{} states", sys.n()),
            });
        }
        if let Some((i, v)) = k.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(ControlError::InvalidParameter {
                name: format!("k[{i}]"),
                value: *v,
                valid: "finite gains".into(),
            });
        }
        let rd = relative_degree(sys, h, None, RankTolerance::default())?;
        if rd.r != R {
            return Err(ControlError::Shape {
                what: format!("relative degree of y = {h}"),
                expected: format!("R = {R} (the controller's type parameter)"),
                got: format!("r = {}", rd.r),
            });
        }
        let values = param_values(sys.params(), "input-output linearization")?;
        let a = (-(rd.lf[R].checked_div(&rd.leading)?)).simplify();
        let b = Expr::one().checked_div(&rd.leading)?.simplify();
        let xi: Vec<Expr> = rd.lf[..R].iter().map(|e| e.subs(&values)).collect();
        let (a_bound, b_bound) = (a.subs(&values), b.subs(&values));
        let mut outs = xi.clone();
        outs.push(a_bound.clone());
        outs.push(b_bound.clone());
        let prog = FastProgram::new(compile(&outs, sys.states())?);
        let w = Expr::symbol(&reference_symbol());
        let u_law = law_expr(&xi, &a_bound, &b_bound, k.as_slice(), Some(&w))?;
        let mut u_inputs = sys.states().to_vec();
        u_inputs.push(reference_symbol());
        let u_prog = FastProgram::new(compile(std::slice::from_ref(&u_law), &u_inputs)?);
        let zero_dynamics = if R < N {
            let values: BTreeMap<Symbol, f64> = sys
                .params()
                .iter()
                .filter_map(|(p, v)| v.map(|v| (p.clone(), v)))
                .collect();
            Some(ZeroDynamics::new(sys, h, zero_dynamics_at, &values)?)
        } else {
            None
        };
        Ok(Self {
            prog,
            u_prog,
            states: sys.states().to_vec(),
            u_law,
            k,
            relative_degree: rd,
            zero_dynamics,
            sys_params: sys.params().clone(),
            a,
            b,
        })
    }

    /// As [`IoLinearizingController::new`] with $k$ placing the poles of the error
    /// dynamics at `poles` (`R` poles: `f64`, or `Complex64` with complex poles in conjugate
    /// pairs).
    ///
    /// # Errors
    /// [`ControlError::PoleCount`], pole errors, and those of `new`.
    pub fn with_poles<P: Copy + Into<crate::Complex64>>(
        sys: &ControlAffine,
        h: &Expr,
        poles: &[P],
        zero_dynamics_at: &[f64],
    ) -> Result<Self, ControlError> {
        if poles.len() != R {
            return Err(ControlError::PoleCount {
                n: R,
                got: poles.len(),
            });
        }
        let k = crate::poles::chain_gains_of(poles)?;
        Self::new(
            sys,
            h,
            SVector::<f64, R>::from_column_slice(k.as_slice()),
            zero_dynamics_at,
        )
    }

    /// The gain $k$.
    pub fn gains(&self) -> &SVector<f64, R> {
        &self.k
    }

    /// The relative-degree computation (with $L_f^k h$ and $L_g L_f^{r-1} h$).
    pub fn relative_degree(&self) -> &RelativeDegree {
        &self.relative_degree
    }

    /// $a(x) = -L_f^r h / L_g L_f^{r-1} h$ as an expression.
    pub fn a_expr(&self) -> &Expr {
        &self.a
    }

    /// $b(x) = 1 / L_g L_f^{r-1} h$ as an expression.
    pub fn b_expr(&self) -> &Expr {
        &self.b
    }

    /// The zero dynamics (from brunovsky-lie), `None` when $r = n$.
    pub fn zero_dynamics(&self) -> Option<&ZeroDynamics> {
        self.zero_dynamics.as_ref()
    }

    /// $(\xi(x), a(x), b(x))$ in one compiled pass.
    pub fn evaluate(&self, x: &SVector<f64, N>) -> (SVector<f64, R>, f64, f64) {
        SCRATCH.with(|s| {
            let mut s = s.borrow_mut();
            if s.len() < R + 2 {
                s.resize(R + 2, 0.0);
            }
            let out = &mut s[..R + 2];
            self.prog.call(x.as_slice(), out);
            (
                SVector::<f64, R>::from_column_slice(&out[..R]),
                out[R],
                out[R + 1],
            )
        })
    }

    /// $u = a(x) + b(x)\,(k^\top \xi(x) + w)$ by one compiled program.
    fn law_at(&self, x: &SVector<f64, N>, w: f64) -> f64 {
        SCRATCH.with(|s| {
            let mut s = s.borrow_mut();
            if s.len() < N + 1 {
                s.resize(N + 1, 0.0);
            }
            s[..N].copy_from_slice(x.as_slice());
            s[N] = w;
            let mut u = [0.0];
            self.u_prog.call(&s[..=N], &mut u);
            u[0]
        })
    }

    /// The backend the controller's programs run on.
    pub fn backend(&self) -> Backend {
        self.u_prog.backend()
    }

    /// $\xi = (y, \dot y, \dots, y^{(r-1)})$ as functions of $x$.
    pub fn output_coordinates(&self, x: &SVector<f64, N>) -> SVector<f64, R> {
        self.evaluate(x).0
    }

    /// $y = h(x)$.
    pub fn output(&self, x: &SVector<f64, N>) -> f64 {
        self.evaluate(x).0[0]
    }

    /// Regulation to $y = 0$: $u = a(x) + b(x)\,k^\top \xi(x)$, one compiled program.
    pub fn control(&self, x: &SVector<f64, N>) -> f64 {
        self.law_at(x, 0.0)
    }

    /// Tracking: $u = a(x) + b(x)\,\big(y_d^{(r)} + k^\top(\xi(x) - Y_d)\big)$, evaluated as
    /// $a + b\,(k^\top \xi(x) + w)$ with $w = y_d^{(r)} - k^\top Y_d$ by one compiled program.
    pub fn tracking_control(&self, x: &SVector<f64, N>, y_d: &SVector<f64, R>, y_d_r: f64) -> f64 {
        self.law_at(x, y_d_r - self.k.dot(y_d))
    }

    /// Lyapunov's indirect method on the zero dynamics $\dot\eta = q(0, \eta)$ at
    /// the equilibrium `eta_e` (coordinates
    /// [`ZeroDynamics::eta_symbols`], the states [`ZeroDynamics::eta_states`]).
    ///
    /// # Errors
    /// [`ControlError::Lie`] with [`LieError::NoZeroDynamics`] when $r = n$;
    /// [`ControlError::InvalidParameter`] when the zero dynamics have no
    /// closed form in $\eta$; the errors of [`linearize_at`] (e.g.
    /// [`ControlError::NotAnEquilibrium`], with `residual_tol = 1e-10`).
    pub fn zero_dynamics_stability(&self, eta_e: &[f64]) -> Result<Equilibrium, ControlError> {
        let zd = self.zero_dynamics.as_ref().ok_or_else(|| {
            ControlError::Lie(LieError::NoZeroDynamics {
                output: self.relative_degree.output.to_string(),
                r: self.relative_degree.r,
            })
        })?;
        let Some(q) = &zd.zero_dynamics else {
            return Err(ControlError::InvalidParameter {
                name: "zero dynamics".into(),
                value: f64::NAN,
                valid: "a closed form in eta (x -> (xi, eta) did not invert in closed form)".into(),
            });
        };
        let sys = ControlAffine::new(
            "zero dynamics",
            zd.eta_symbols.clone(),
            vec![],
            q.clone(),
            vec![],
            vec![],
            self.sys_params.clone(),
        )?;
        linearize_at(&sys, eta_e, &[], 1e-10, crate::lyapunov::DEFAULT_ZERO_RTOL)
    }
}

/// The closed loop $\dot x = f(x) + g(x)\,u$ under an input-output linearizing
/// controller, regulating ($y \to 0$) or tracking $y_d$: one compiled program per right-hand
/// side over $(x, w)$, $u = a(x) + b(x)\,(k^\top \xi(x) + w)$ computed once inside it (as
/// [`crate::feedback::LinearizedLoop`]), $w = 0$ or $y_d^{(r)} - k^\top Y_d$, run as native code
/// when available ([`IoLoop::backend`]). The plant `sys` may differ from the controller's system
/// (model mismatch): its own parameters are folded into $f, g$, and the $i$-th state of the
/// controller is the $i$-th state of `sys`.
pub struct IoLoop<'a, const N: usize, const R: usize> {
    prog: FastProgram,
    /// $(x, w)$
    args: Vec<f64>,
    scratch: Vec<f64>,
    ctrl: &'a IoLinearizingController<N, R>,
    reference: Option<&'a dyn OutputReference<R>>,
}

impl<'a, const N: usize, const R: usize> IoLoop<'a, N, R> {
    /// The loop of `sys` under `ctrl`.
    ///
    /// # Errors
    /// [`ControlError::Shape`] when `sys` does not have `N` states and one
    /// input; parameter and compilation errors.
    pub fn new(
        sys: &ControlAffine,
        ctrl: &'a IoLinearizingController<N, R>,
        reference: Option<&'a dyn OutputReference<R>>,
    ) -> Result<Self, ControlError> {
        let (f, g) = bound_single_input_plant(sys, N)?;
        let u = rename_states(&ctrl.states, sys.states())(&ctrl.u_law);
        let prog = closed_loop_program(&f, &g, u, sys.states())?;
        Ok(Self {
            args: vec![0.0; N + 1],
            scratch: vec![0.0; prog.scratch_len()],
            prog,
            ctrl,
            reference,
        })
    }

    /// The control at `(t, x)` ([`IoLinearizingController::control`] or
    /// [`IoLinearizingController::tracking_control`]).
    pub fn control(&self, t: f64, x: &SVector<f64, N>) -> f64 {
        match self.reference {
            None => self.ctrl.control(x),
            Some(r) => {
                let (yd, ydr) = r.eval(t);
                self.ctrl.tracking_control(x, &yd, ydr)
            }
        }
    }

    /// The backend the fused program runs on.
    pub fn backend(&self) -> Backend {
        self.prog.backend()
    }
}

impl<const N: usize, const R: usize> Rhs<N> for IoLoop<'_, N, R> {
    fn eval(&mut self, t: f64, x: &SVector<f64, N>) -> SVector<f64, N> {
        let mut out = SVector::<f64, N>::zeros();
        self.eval_into(t, x, &mut out);
        out
    }

    fn eval_into(&mut self, t: f64, x: &SVector<f64, N>, dy: &mut SVector<f64, N>) {
        self.args[..N].copy_from_slice(x.as_slice());
        self.args[N] = match self.reference {
            None => 0.0,
            Some(r) => {
                let (yd, ydr) = r.eval(t);
                ydr - self.ctrl.k.dot(&yd)
            }
        };
        self.prog.eval(&self.args, &mut self.scratch, dy.as_mut_slice());
    }
}

/// A simulated input-output linearized loop.
#[derive(Debug, Clone, PartialEq)]
pub struct IoRun<const N: usize> {
    /// Output times.
    pub t: Vec<f64>,
    /// States.
    pub x: Vec<SVector<f64, N>>,
    /// The output $y = h(x)$.
    pub y: Vec<f64>,
    /// The reference $y_d$ (zero when regulating).
    pub y_d: Vec<f64>,
    /// The control $u$.
    pub u: Vec<f64>,
    /// Integrator work.
    pub stats: Stats,
}

/// Simulates the loop from `x0` with outputs at `times`.
///
/// # Errors
/// Shape, parameter and integrator errors.
pub fn simulate_io<const N: usize, const R: usize, I: Integrator>(
    sys: &ControlAffine,
    ctrl: &IoLinearizingController<N, R>,
    reference: Option<&dyn OutputReference<R>>,
    x0: &SVector<f64, N>,
    times: &[f64],
    integrator: &I,
) -> Result<IoRun<N>, ControlError> {
    let mut lp = IoLoop::new(sys, ctrl, reference)?;
    let sol = integrator.solve_at(&mut lp, times, x0)?;
    let y = sol.y.iter().map(|x| ctrl.output(x)).collect();
    let y_d = sol
        .t
        .iter()
        .map(|&t| reference.map_or(0.0, |r| r.eval(t).0[0]))
        .collect();
    let u = sol.t.iter().zip(&sol.y).map(|(&t, x)| lp.control(t, x)).collect();
    Ok(IoRun {
        t: sol.t,
        x: sol.y,
        y,
        y_d,
        u,
        stats: sol.stats,
    })
}
