//! The feedback-linearizing controller, its closed loop and the check against the linear
//! model for a state dimension $n$ known only at run time (a system file), on brunovsky-ode's
//! run-time path ([`brunovsky_ode::Integrator::integrate_dyn`]).
//!
//! The mathematics is [`crate::FeedbackLinearizingController`]'s (module docs of the
//! feedback-linearizing controller): $u = \alpha(x) + \beta(x)\,v$ with $v = k^\top T(x)$
//! (regulation) or $v = y_d^{(n)} + k^\top (T(x) - Y_d)$ (tracking), and the closed loop
//! $\dot x = f(x) + g(x)\,\big(\alpha + \beta\,(k^\top T(x) + w)\big)$ compiled as one fused
//! program. The programs are built by the same code as the fixed-size controller's, states are
//! [`DVector`]s and every sum runs in the fixed-size order, so for $n = N$ the two give
//! bit-identical trajectories, controls and deviations. Evaluation allocates nothing per call
//! (buffers sized at construction, per-thread scratch for [`DynLinearizingController::control`]).

use std::cell::RefCell;

use brunovsky_lie::{ControlAffine, FeedbackLinearization};
use brunovsky_ode::{DynRhs, Integrator, Stats};
use brunovsky_sym::{Backend, Compiled, Evaluate, FastProgram};
use nalgebra::{DMatrix, DVector};

use crate::error::ControlError;
use crate::feedback::{
    ConstantOutput, DynLawParts, FeedbackLinearizingController, SineOutput, singular_crossing,
};
use crate::sim::DynControlLaw;

thread_local! {
    /// Arguments and scratch of [`DynLinearizingController::control`] (per thread, so the
    /// controller is `Sync` and its calls take `&self`).
    static U_SCRATCH: RefCell<Vec<f64>> = const { RefCell::new(Vec::new()) };
}

/// $k^\top y$ summed as nalgebra sums the fixed-size dot product of the same length (lengths
/// 2 to 4 have their own order), so the run-time loop matches the fixed-size one bit for bit.
fn dot_as_fixed(k: &DVector<f64>, y: &DVector<f64>) -> f64 {
    match k.len() {
        2 => k.fixed_rows::<2>(0).dot(&y.fixed_rows::<2>(0)),
        3 => k.fixed_rows::<3>(0).dot(&y.fixed_rows::<3>(0)),
        4 => k.fixed_rows::<4>(0).dot(&y.fixed_rows::<4>(0)),
        _ => k.dot(y),
    }
}

/// A reference for the output, $y_d(t)$, with its derivatives up to order $n$, for a run-time
/// $n$ ([`crate::OutputReference`] with the dimension a value).
pub trait DynOutputReference {
    /// Write $Y_d = (y_d, \dot y_d, \dots, y_d^{(n-1)})$ at `t` into `y_d` (its length is $n$)
    /// and return $y_d^{(n)}(t)$.
    fn eval_into(&self, t: f64, y_d: &mut [f64]) -> f64;
}

impl DynOutputReference for ConstantOutput {
    /// $Y_d = (y, 0, \dots, 0)$, $y_d^{(n)} = 0$.
    fn eval_into(&self, _t: f64, y_d: &mut [f64]) -> f64 {
        y_d.fill(0.0);
        if let Some(first) = y_d.first_mut() {
            *first = self.y;
        }
        0.0
    }
}

impl DynOutputReference for SineOutput {
    /// $Y_d = (y_d^{(i)}(t))_{i < n}$, $y_d^{(n)}(t)$ ([`SineOutput::derivative`]).
    fn eval_into(&self, t: f64, y_d: &mut [f64]) -> f64 {
        for (i, v) in y_d.iter_mut().enumerate() {
            *v = self.derivative(i, t);
        }
        self.derivative(y_d.len(), t)
    }
}

/// The feedback-linearizing controller $u = \alpha(x) + \beta(x)\,v$ of a single-input system
/// with an output of relative degree $n$, for any $n$ (known at run time): regulation
/// $v = k^\top T(x)$, tracking $v = y_d^{(n)} + k^\top (T(x) - Y_d)$.
///
/// # Examples
/// ```
/// use brunovsky_control::DynLinearizingController;
/// use brunovsky_plants::FlexibleJoint;
/// let sys = FlexibleJoint::default().control_affine();
/// let ctrl = DynLinearizingController::with_poles(&sys, &sys.outputs()[0], &[-1.0, -2.0, -3.0, -4.0]).unwrap();
/// assert_eq!(ctrl.n(), 4);
/// assert_eq!(ctrl.gains().as_slice(), &[-24.0, -50.0, -35.0, -10.0]);
/// assert!(ctrl.control(&[0.1, 0.2, 0.3, 0.4]).is_finite());
/// ```
#[derive(Debug, Clone)]
pub struct DynLinearizingController {
    parts: DynLawParts,
    k: DVector<f64>,
}

impl DynLinearizingController {
    /// The controller from a derived tuple and a gain `k` with `lin.n()` entries (all
    /// parameters of the tuple must be bound).
    ///
    /// # Errors
    /// [`ControlError::Shape`] when `k` does not have $n$ entries;
    /// [`ControlError::InvalidParameter`] for a non-finite gain; compilation errors.
    pub fn new(lin: &FeedbackLinearization, k: &[f64]) -> Result<Self, ControlError> {
        Ok(Self {
            parts: DynLawParts::new(lin, k)?,
            k: DVector::from_column_slice(k),
        })
    }

    /// Derives the tuple of output `h` of `sys` and places the poles of
    /// $A_c + B_c k^\top$ at `poles` ($n$ of them: `f64`, or `Complex64` with complex poles in
    /// conjugate pairs).
    ///
    /// # Errors
    /// Lie errors (relative degree below $n$, …), [`ControlError::PoleCount`], pole errors.
    pub fn with_poles<P: Copy + Into<crate::Complex64>>(
        sys: &ControlAffine,
        h: &brunovsky_sym::Expr,
        poles: &[P],
    ) -> Result<Self, ControlError> {
        if poles.len() != sys.n() {
            return Err(ControlError::PoleCount {
                n: sys.n(),
                got: poles.len(),
            });
        }
        let lin = FeedbackLinearization::new(sys, h)?;
        let k = crate::poles::chain_gains_of(poles)?;
        Self::new(&lin, k.as_slice())
    }

    /// The state dimension $n$.
    pub fn n(&self) -> usize {
        self.k.len()
    }

    /// The gain $k$.
    pub fn gains(&self) -> &DVector<f64> {
        &self.k
    }

    /// The compiled tuple.
    pub fn tuple(&self) -> &brunovsky_lie::CompiledTuple {
        &self.parts.tuple
    }

    /// $z = T(x)$ into `z` (both of length $n$).
    ///
    /// # Panics
    /// When `x` or `z` does not have $n$ entries.
    #[track_caller]
    pub fn transform_into(&self, x: &[f64], z: &mut [f64]) {
        assert!(
            x.len() == self.n() && z.len() == self.n(),
            "x and z need {} entries",
            self.n()
        );
        self.parts.tuple.t(x, z);
    }

    /// $z = T(x)$.
    ///
    /// # Panics
    /// When `x` does not have $n$ entries.
    #[track_caller]
    pub fn transform(&self, x: &[f64]) -> DVector<f64> {
        let mut z = DVector::zeros(self.n());
        self.transform_into(x, z.as_mut_slice());
        z
    }

    /// $u = \alpha(x) + \beta(x)\,(k^\top T(x) + w)$ by the one-program law.
    fn law_at(&self, x: &[f64], w: f64) -> f64 {
        let n = self.n();
        assert!(x.len() == n, "x needs {n} entries");
        U_SCRATCH.with(|s| {
            let mut s = s.borrow_mut();
            let len = self.parts.u_prog.scratch_len();
            if s.len() < len + n + 1 {
                s.resize(len + n + 1, 0.0);
            }
            let (args, scratch) = s.split_at_mut(n + 1);
            args[..n].copy_from_slice(x);
            args[n] = w;
            let mut u = [0.0];
            self.parts.u_prog.eval(args, &mut scratch[..len], &mut u);
            u[0]
        })
    }

    /// Regulation: $u = \alpha(x) + \beta(x)\,k^\top T(x)$ (no allocation per call after the
    /// first in a thread).
    ///
    /// # Panics
    /// When `x` does not have $n$ entries.
    #[track_caller]
    pub fn control(&self, x: &[f64]) -> f64 {
        self.law_at(x, 0.0)
    }

    /// Tracking: $u = \alpha(x) + \beta(x)\,\big(y_d^{(n)} + k^\top (T(x) - Y_d)\big)$, evaluated
    /// as $\alpha + \beta\,(k^\top T(x) + w)$ with $w = y_d^{(n)} - k^\top Y_d$.
    ///
    /// # Panics
    /// When `x` or `y_d` does not have $n$ entries.
    #[track_caller]
    pub fn tracking_control(&self, x: &[f64], y_d: &DVector<f64>, y_d_n: f64) -> f64 {
        assert!(y_d.len() == self.n(), "y_d needs {} entries", self.n());
        self.law_at(x, y_d_n - dot_as_fixed(&self.k, y_d))
    }

    /// The closed-loop matrix $A_c + B_c k^\top$ (companion form, last row $k^\top$).
    pub fn closed_loop_matrix(&self) -> DMatrix<f64> {
        let n = self.n();
        let mut a = DMatrix::<f64>::zeros(n, n);
        for i in 0..n.saturating_sub(1) {
            a[(i, i + 1)] = 1.0;
        }
        for j in 0..n {
            a[(n - 1, j)] += self.k[j];
        }
        a
    }
}

/// Regulation as a control law: $u_1 = \alpha(x) + \beta(x)\,k^\top T(x)$.
impl DynControlLaw for DynLinearizingController {
    fn u(&mut self, _t: f64, x: &[f64], u: &mut [f64]) {
        u[0] = self.control(x);
    }
}

/// Regulation as a control law (the fixed-size controller, `x` of length `N`).
impl<const N: usize> DynControlLaw for FeedbackLinearizingController<N> {
    fn u(&mut self, _t: f64, x: &[f64], u: &mut [f64]) {
        u[0] = self.control(&nalgebra::SVector::<f64, N>::from_column_slice(x));
    }
}

/// Tracking as a control law: the controller with its reference $y_d(t)$.
pub struct DynTracking<'a> {
    ctrl: &'a DynLinearizingController,
    reference: &'a dyn DynOutputReference,
    y_d: DVector<f64>,
}

impl<'a> DynTracking<'a> {
    /// `ctrl` tracking `reference`.
    pub fn new(ctrl: &'a DynLinearizingController, reference: &'a dyn DynOutputReference) -> Self {
        Self {
            ctrl,
            reference,
            y_d: DVector::zeros(ctrl.n()),
        }
    }
}

impl DynControlLaw for DynTracking<'_> {
    fn u(&mut self, t: f64, x: &[f64], u: &mut [f64]) {
        let ydn = self.reference.eval_into(t, self.y_d.as_mut_slice());
        u[0] = self.ctrl.tracking_control(x, &self.y_d, ydn);
    }
}

/// The closed loop of a system under a [`DynLinearizingController`] as one fused program
/// (the run-time counterpart of [`crate::LinearizedLoop`]; the plant may differ from the
/// system the controller was derived from, its $i$-th state being the controller's $i$-th).
///
/// # Examples
/// ```
/// use brunovsky_control::{DynLinearizedLoop, DynLinearizingController};
/// use brunovsky_ode::DynRhs;
/// use brunovsky_plants::FlexibleJoint;
/// use nalgebra::DVector;
/// let sys = FlexibleJoint::default().control_affine();
/// let ctrl = DynLinearizingController::with_poles(&sys, &sys.outputs()[0], &[-1.0, -2.0, -3.0, -4.0]).unwrap();
/// let mut lp = DynLinearizedLoop::new(&sys, &ctrl, None).unwrap();
/// let x = DVector::from_vec(vec![0.1, 0.2, 0.3, 0.4]);
/// let mut dx = DVector::zeros(4);
/// lp.eval_into(0.0, &x, &mut dx);
/// assert_eq!(dx[0], 0.3); // x1' = x3
/// ```
pub struct DynLinearizedLoop<'a> {
    prog: FastProgram,
    /// $(x, w)$
    args: Vec<f64>,
    scratch: Vec<f64>,
    y_d: DVector<f64>,
    ctrl: &'a DynLinearizingController,
    reference: Option<&'a dyn DynOutputReference>,
}

impl<'a> DynLinearizedLoop<'a> {
    /// The loop of `sys` (single input, $n$ states) under `ctrl`, regulating
    /// (`reference = None`) or tracking.
    ///
    /// # Errors
    /// [`ControlError::Shape`] when `sys` does not have $n$ states and one input;
    /// parameter and compilation errors.
    pub fn new(
        sys: &ControlAffine,
        ctrl: &'a DynLinearizingController,
        reference: Option<&'a dyn DynOutputReference>,
    ) -> Result<Self, ControlError> {
        let prog = ctrl.parts.fused_loop(sys, ctrl.k.as_slice())?;
        let n = ctrl.n();
        Ok(Self {
            args: vec![0.0; n + 1],
            scratch: vec![0.0; prog.scratch_len()],
            y_d: DVector::zeros(n),
            prog,
            ctrl,
            reference,
        })
    }

    /// The state dimension $n$.
    pub fn n(&self) -> usize {
        self.ctrl.n()
    }

    /// $w = y_d^{(n)} - k^\top Y_d$ at `t` (0 when regulating).
    fn w(&mut self, t: f64) -> f64 {
        match self.reference {
            None => 0.0,
            Some(r) => {
                let ydn = r.eval_into(t, self.y_d.as_mut_slice());
                ydn - dot_as_fixed(&self.ctrl.k, &self.y_d)
            }
        }
    }

    /// The control applied at `(t, x)` ([`DynLinearizingController::control`] or
    /// [`DynLinearizingController::tracking_control`]).
    pub fn control(&mut self, t: f64, x: &[f64]) -> f64 {
        match self.reference {
            None => self.ctrl.control(x),
            Some(r) => {
                let ydn = r.eval_into(t, self.y_d.as_mut_slice());
                self.ctrl.tracking_control(x, &self.y_d, ydn)
            }
        }
    }

    /// The fused program ($n + 1$ inputs $(x, w)$, $n$ outputs $\dot x$).
    pub fn program(&self) -> &Compiled {
        self.prog.program()
    }

    /// The backend the fused program runs on.
    pub fn backend(&self) -> Backend {
        self.prog.backend()
    }
}

impl DynRhs for DynLinearizedLoop<'_> {
    fn eval_into(&mut self, t: f64, x: &DVector<f64>, dx: &mut DVector<f64>) {
        let n = self.n();
        let w = self.w(t);
        self.args[..n].copy_from_slice(x.as_slice());
        self.args[n] = w;
        self.prog.eval(&self.args, &mut self.scratch, dx.as_mut_slice());
    }
}

/// The closed loop in $x$ beside the linear model at the same output times, for a run-time $n$
/// ([`crate::LinearModelComparison`]).
#[derive(Debug, Clone, PartialEq)]
pub struct DynLinearModelComparison {
    /// Output times.
    pub t: Vec<f64>,
    /// $x(t)$ of the nonlinear closed loop.
    pub x: Vec<DVector<f64>>,
    /// $T(x(t))$ (regulation) or $T(x(t)) - Y_d(t)$ (tracking).
    pub z_of_x: Vec<DVector<f64>>,
    /// The linear model $z(t)$ (or $e(t)$), $\dot z = (A_c + B_c k^\top) z$.
    pub z_model: Vec<DVector<f64>>,
    /// The control $u(t)$ along the nonlinear loop.
    pub u: Vec<f64>,
    /// $\max_t \|T(x(t)) - z(t)\|_\infty$ (tracking: of the errors).
    pub max_deviation: f64,
    /// The time where it occurs.
    pub max_deviation_at: f64,
    /// $\max_t \|T(x(t)) - e^{(A_c + B_c k^\top)(t - t_0)} z_0\|_\infty$ (exact linear model).
    pub max_deviation_exact: f64,
    /// Work of the nonlinear integration.
    pub stats_plant: Stats,
    /// Work of the linear integration.
    pub stats_model: Stats,
    /// `Some((t_a, t_b))` when $\beta = 1 / L_g L_f^{n-1} h$ changes sign (or is zero or not finite)
    /// between the output times `t_a` and `t_b`: the trajectory crossed the singular set, where
    /// $u$ is unbounded even though $g(x)\,u$ may stay finite and the integrator step over it.
    /// The results then end at `t_a`.
    pub singular_crossing: Option<(f64, f64)>,
}

/// Simulates the loop of `sys` under `ctrl` from `x0` and the linear model from
/// $z_0 = T(x_0)$ (tracking: $e_0 = T(x_0) - Y_d(t_0)$), both with `integrator`, output at
/// `times` (at least two, strictly monotone; the first is the start time), and compares them:
/// [`crate::compare_with_linear_model`] for a run-time $n$, with bit-identical results for
/// $n = N$.
///
/// Where $\beta(x(t))$ leaves the sign it has at $x_0$ between two output times, the results
/// end at the earlier one and [`DynLinearModelComparison::singular_crossing`] says where (a
/// crossing and return between two output times is not seen).
///
/// # Errors
/// [`ControlError::Shape`] when `x0` or `sys` does not match the controller's $n$; parameter
/// and integrator errors ([`ControlError::Ode`]; a control that becomes infinite surfaces as
/// the integrator's `NonFinite`); [`ControlError::NonFiniteSimulation`].
pub fn compare_with_linear_model_dyn<I: Integrator>(
    sys: &ControlAffine,
    ctrl: &DynLinearizingController,
    reference: Option<&dyn DynOutputReference>,
    x0: &[f64],
    times: &[f64],
    integrator: &I,
) -> Result<DynLinearModelComparison, ControlError> {
    let n = ctrl.n();
    if x0.len() != n {
        return Err(ControlError::Shape {
            what: "initial state x0".into(),
            expected: format!("{n} entries"),
            got: format!("{}", x0.len()),
        });
    }
    let mut lp = DynLinearizedLoop::new(sys, ctrl, reference)?;
    let x0 = DVector::from_column_slice(x0);
    let mut sol = integrator.solve_at_dyn(&mut lp, times, &x0)?;
    // past a crossing of L_g L_f^(n-1) h = 0 (beta infinite there) the results end
    let crossing = singular_crossing(&sol.t, &sol.y, |x| ctrl.parts.tuple.beta(x.as_slice()));
    if let Some((j, _)) = crossing {
        sol.t.truncate(j);
        sol.y.truncate(j);
    }
    let singular_crossing = crossing.map(|(_, c)| c);
    let kept = sol.t.len();
    let mut y_d = DVector::zeros(n);
    let z_minus_yd = |x: &[f64], t: f64, y_d: &mut DVector<f64>| {
        let mut z = ctrl.transform(x);
        if let Some(r) = reference {
            r.eval_into(t, y_d.as_mut_slice());
            z -= &*y_d;
        }
        z
    };
    let a = ctrl.closed_loop_matrix();
    let t0 = times.first().copied().unwrap_or(0.0);
    let z0 = z_minus_yd(x0.as_slice(), t0, &mut y_d);
    // z' = A z by gemv, the product `A * z` of the fixed-size path, in place
    let mut lin = |_t: f64, z: &DVector<f64>, dz: &mut DVector<f64>| dz.gemv(1.0, &a, z, 0.0);
    // (at least two output times for the integrator; the extra one is dropped)
    let mut model = integrator.solve_at_dyn(&mut lin, &times[..kept.max(2).min(times.len())], &z0)?;
    model.t.truncate(kept);
    model.y.truncate(kept);
    let mut z_of_x = Vec::with_capacity(sol.len());
    let mut u = Vec::with_capacity(sol.len());
    let mut max_deviation = 0.0f64;
    let mut max_deviation_at = t0;
    let mut max_deviation_exact = 0.0f64;
    for ((t, x), zm) in sol.t.iter().zip(&sol.y).zip(&model.y) {
        let z = z_minus_yd(x.as_slice(), *t, &mut y_d);
        let d = (&z - zm).amax();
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
        let exact = (&a * (*t - t0)).exp() * &z0;
        let dev = z
            .iter()
            .zip(exact.iter())
            .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
        max_deviation_exact = max_deviation_exact.max(dev);
        z_of_x.push(z);
        u.push(lp.control(*t, x.as_slice()));
    }
    Ok(DynLinearModelComparison {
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

/// One placement of a pole sweep ([`placement_run`]): the controller, the regulated loop's
/// solution at the requested times and the peak $|u|$ over them.
#[derive(Debug)]
pub struct PlacementRun {
    /// The controller with the placement's gains.
    pub controller: DynLinearizingController,
    /// $x(t)$ at the requested times.
    pub solution: brunovsky_ode::DSolution,
    /// $\max_t |u(x(t))|$ over the output times.
    pub peak_u: f64,
}

/// The regulation run of one pole placement, as the CLI's `sweep poles` and the report's pole
/// sweep do it: gains $k$ with $\det(sI - (A_c + B_c k^\top)) = \prod_i (s - p_i)$
/// ([`crate::chain_gains`]), the controller on the derivation `lin` of `sys`, the fused loop
/// integrated by `integrator` from `x0` with output at `times`, and the peak control.
///
/// # Errors
/// Pole placement ([`ControlError`] from [`crate::chain_gains`]: non-conjugate poles),
/// compilation, and the integrator's failure as [`ControlError::Ode`].
pub fn placement_run<I: Integrator>(
    sys: &ControlAffine,
    lin: &FeedbackLinearization,
    poles: &[crate::Complex64],
    x0: &DVector<f64>,
    times: &[f64],
    integrator: &I,
) -> Result<PlacementRun, ControlError> {
    let k = crate::poles::chain_gains(poles)?;
    let controller = DynLinearizingController::new(lin, k.as_slice())?;
    let (solution, peak_u) = {
        let mut lp = DynLinearizedLoop::new(sys, &controller, None)?;
        let solution = integrator.solve_at_dyn(&mut lp, times, x0)?;
        let peak_u = solution
            .t
            .iter()
            .zip(&solution.y)
            .fold(0.0f64, |m, (t, x)| m.max(lp.control(*t, x.as_slice()).abs()));
        (solution, peak_u)
    };
    Ok(PlacementRun {
        controller,
        solution,
        peak_u,
    })
}
