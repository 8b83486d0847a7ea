//! The slides' Example 5.1, $\dot x = a x^2 + u$: finite escape in open loop,
//! and the cancelling feedback $u = -a x^2 - x$ that gives $\dot x = -x$.
//!
//! Open loop ($u = 0$): $x(t) = x_0 / (1 - a x_0 t)$. For $a x_0 > 0$ the
//! solution leaves every bound as $t \to t_{\text{escape}} = 1/(a x_0)$; an
//! integrator run past that time must not return NaN rows but a typed
//! [`ControlError::FiniteEscape`] with an estimate of the escape time.
//!
//! Detection ([`detect_escape`]): the run stops when $\|x\|_\infty$ exceeds a
//! bound $B$ (a termination predicate), or the integrator itself fails near
//! the singularity ([`brunovsky_ode::OdeError::StepSizeTooSmall`] or
//! [`brunovsky_ode::OdeError::NonFinite`]). From the last accepted state
//! $(t_b, x_b)$ the escape time is extrapolated as
//! $$\hat t_{\text{escape}} = t_b + \frac{\|x_b\|_\infty}{\|\dot x_b\|_\infty},$$
//! which is exact for a quadratic blow-up: with $x = x_0/(1 - a x_0 t)$,
//! $x/\dot x = (1 - a x_0 t)/(a x_0) = t_{\text{escape}} - t$. For a blow-up
//! $x \sim c\,(t_e - t)^{-p}$ it underestimates the remaining time by the
//! factor $1/p$. $t_b$ is a lower bound up to the integration error (the
//! numerical solution lags the exact one: with `bound = inf` and DOP853 at
//! `1e-12` the run fails at $t_b = 1 + 1.3\cdot10^{-13}$ for $t_{\text{escape}} = 1$).
//!
//! Closed loop: $u = -a x^2 - x$ gives $\dot x = -x$, $x(t) = x_0 e^{-t}$; it
//! is also the feedback-linearizing controller of $h = x$ ($n = 1$,
//! $\alpha = -a x^2$, $\beta = 1$) with the pole $-1$ ($k = -1$).

use std::cell::Cell;

use brunovsky_ode::{Dop853, Integrator, OdeError, Rhs, Solution, Span};
use brunovsky_plants::Quadratic;
use brunovsky_sym::inf_norm;
use nalgebra::{SVector, Vector1};

use crate::error::ControlError;

/// Options of the escape detection.
#[derive(Debug, Clone, PartialEq)]
pub struct EscapeOptions {
    /// Declare a blow-up when $\|x\|_\infty > $ `bound` (default `1e8`); `f64::INFINITY`
    /// leaves the detection to the integrator's own failure.
    pub bound: f64,
    /// The integrator (default DOP853 with `rtol = atol = 1e-12`).
    pub integrator: Dop853,
}

impl Default for EscapeOptions {
    fn default() -> Self {
        Self {
            bound: 1e8,
            integrator: Dop853::new(1e-12, 1e-12),
        }
    }
}

/// Integrates $\dot x = F(t, x)$ from `(t0, x0)` to `t_end` and turns a blow-up
/// into [`ControlError::FiniteEscape`] (module docs); on success the solution
/// at every step.
///
/// # Errors
/// [`ControlError::FiniteEscape`] on a blow-up (bound exceeded, or
/// `StepSizeTooSmall`/`NonFinite` from the integrator after at least one
/// accepted step); [`ControlError::InvalidParameter`] when `bound` is not
/// positive; other integrator errors as [`ControlError::Ode`].
pub fn detect_escape<const N: usize, R: Rhs<N>>(
    rhs: &mut R,
    t0: f64,
    x0: &SVector<f64, N>,
    t_end: f64,
    opts: &EscapeOptions,
) -> Result<Solution<N>, ControlError> {
    let bound = opts.bound;
    if bound.is_nan() || bound <= 0.0 {
        return Err(ControlError::InvalidParameter {
            name: "escape bound".into(),
            value: bound,
            valid: "> 0 (or +inf to rely on the integrator's failure)".into(),
        });
    }
    let last: Cell<Option<(f64, SVector<f64, N>)>> = Cell::new(None);
    let mut pred = |t: f64, y: &SVector<f64, N>| {
        last.set(Some((t, *y)));
        let norm = inf_norm(y.as_slice());
        norm.is_nan() || norm > bound
    };
    let span = Span::new(t0, t_end).terminate(&mut pred);
    let result = opts.integrator.integrate(rhs, x0, span);
    let escape = |t_b: f64, x_b: SVector<f64, N>, rhs: &mut R, by: String| {
        let xd = rhs.eval(t_b, &x_b);
        let (nx, nd) = (inf_norm(x_b.as_slice()), inf_norm(xd.as_slice()));
        let est = if nx.is_finite() && nd.is_finite() && nd > 0.0 {
            t_b + nx / nd
        } else {
            t_b
        };
        ControlError::FiniteEscape {
            t_escape_estimate: est,
            x0: x0.iter().copied().collect(),
            t_last: t_b,
            norm_last: nx,
            bound,
            detected_by: by,
        }
    };
    match result {
        Ok(sol) => {
            if let brunovsky_ode::Status::Terminated { t } = sol.status {
                let (_, y) = sol.last().expect("a terminated run has rows");
                return Err(escape(t, *y, rhs, format!("|x|_inf > {bound:e}")));
            }
            Ok(sol)
        }
        Err(e @ (OdeError::StepSizeTooSmall { .. } | OdeError::NonFinite { .. })) => match last.get() {
            Some((t_b, x_b)) if inf_norm(x_b.as_slice()).is_finite() => {
                Err(escape(t_b, x_b, rhs, format!("the integrator: {e}")))
            }
            _ => Err(e.into()),
        },
        Err(e) => Err(e.into()),
    }
}

/// The open loop $\dot x = a x^2$ of `plant` from `x0` over `[0, t_end]`.
///
/// # Errors
/// [`ControlError::FiniteEscape`] when the solution escapes before `t_end`
/// (for $a x_0 > 0$ and $t_{\text{end}} \ge 1/(a x_0)$), with the estimate of
/// the module docs; integrator errors otherwise.
///
/// # Examples
/// ```
/// use brunovsky_control::{ControlError, EscapeOptions, open_loop};
/// use brunovsky_plants::Quadratic;
/// let err = open_loop(&Quadratic::new(1.0).unwrap(), 2.0, 5.0, &EscapeOptions::default()).unwrap_err();
/// let ControlError::FiniteEscape { t_escape_estimate, .. } = err else { panic!() };
/// assert!((t_escape_estimate - 0.5).abs() < 1e-6);   // 1 / (a x0)
/// ```
pub fn open_loop(
    plant: &Quadratic,
    x0: f64,
    t_end: f64,
    opts: &EscapeOptions,
) -> Result<Solution<1>, ControlError> {
    let a = plant.params().a;
    let mut f = move |_t: f64, x: &Vector1<f64>| Vector1::new(a * x[0] * x[0]);
    detect_escape(&mut f, 0.0, &Vector1::new(x0), t_end, opts)
}

/// The cancelling feedback of the slides, $u = -a x^2 - x$.
pub fn cancelling_control(plant: &Quadratic, x: f64) -> f64 {
    let a = plant.params().a;
    -a * x * x - x
}

/// The closed loop $\dot x = a x^2 + u$, $u = -a x^2 - x$ (so $\dot x = -x$),
/// from `x0`, output at `times` (strictly increasing, first entry the start time).
///
/// # Errors
/// Integrator errors (invalid times, tolerances) as [`ControlError::Ode`].
///
/// # Examples
/// ```
/// use brunovsky_control::closed_loop;
/// use brunovsky_ode::Dop853;
/// use brunovsky_plants::Quadratic;
/// let sol = closed_loop(&Quadratic::new(1.0).unwrap(), 2.0, &[0.0, 1.0, 5.0], &Dop853::default()).unwrap();
/// assert!((sol.y[2][0] - 2.0 * (-5.0f64).exp()).abs() < 1e-10);
/// ```
pub fn closed_loop(
    plant: &Quadratic,
    x0: f64,
    times: &[f64],
    integrator: &Dop853,
) -> Result<Solution<1>, ControlError> {
    let p = plant.clone();
    let mut f = move |_t: f64, x: &Vector1<f64>| Vector1::new(p.xdot(x[0], cancelling_control(&p, x[0])));
    Ok(integrator.solve_at(&mut f, times, &Vector1::new(x0))?)
}
