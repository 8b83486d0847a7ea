//! What to integrate over: the time span, the outputs, breakpoints and the
//! termination predicate.

use nalgebra::{Const, Dim, Dyn, OVector};
use nalgebra::{DefaultAllocator, allocator::Allocator};

/// Where the solution is reported.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Output<'a> {
    /// `t0` and the end of every accepted step.
    Steps,
    /// Exactly these times (strictly monotone, inside `[t0, t_end]`), through
    /// the method's interpolant; a time equal to a step end takes the step's
    /// value itself, as MATLAB does.
    Times(&'a [f64]),
}

/// A termination predicate on a state of dimension `D`: `true` stops the integration.
pub type OTerminate<'a, D> = &'a mut dyn FnMut(f64, &OVector<f64, D>) -> bool;

/// A termination predicate on a fixed-size state: `true` stops the integration.
pub type Terminate<'a, const N: usize> = OTerminate<'a, Const<N>>;

/// A termination predicate on a run-time-sized state.
pub type DTerminate<'a> = OTerminate<'a, Dyn>;

/// The integration request: from `t0` to `t_end` (either direction), with
/// outputs, breakpoints and an optional termination predicate.
///
/// - **Breakpoints** `t0 < b_1 < … < t_end` (or decreasing, for backward
///   integration): no step crosses one. The integration stops exactly at
///   each, calls [`crate::Rhs::sample`] there, and restarts as a fresh
///   integration of the next interval (new `f(t, y)`, new initial step; in
///   the ode45 mode exactly as a new `ode45` call over that interval). Use
///   them for piecewise inputs and sampled controllers. Select the input
///   piece in `sample`, not from `t` inside `eval`: stages with $c_i = 1$
///   evaluate $f$ at the interval's end, which must still see the piece of
///   the interval being integrated.
/// - **Termination**: the predicate is evaluated after each accepted step
///   with its end `(t, y)`; when it returns `true` the integration stops, the
///   row `(t, y)` is appended to the output (if not already the last row) and
///   [`crate::Status::Terminated`] is reported.
///
/// `D` is the state's dimension type: [`Span`] (`Const<N>`) for the
/// fixed-size API, [`DSpan`] (`Dyn`) for [`crate::Integrator::integrate_dyn`].
pub struct OSpan<'a, D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    pub(crate) t0: f64,
    pub(crate) t_end: f64,
    pub(crate) output: Output<'a>,
    pub(crate) breakpoints: &'a [f64],
    pub(crate) terminate: Option<OTerminate<'a, D>>,
    pub(crate) from_tspan: bool,
}

/// The integration request for a fixed-size state $y \in \mathbb{R}^N$.
pub type Span<'a, const N: usize> = OSpan<'a, Const<N>>;

/// The integration request for a run-time-sized state.
pub type DSpan<'a> = OSpan<'a, Dyn>;

impl<'a, D: Dim> OSpan<'a, D>
where
    DefaultAllocator: Allocator<D>,
{
    /// Integrate from `t0` to `t_end`, output at every step.
    pub fn new(t0: f64, t_end: f64) -> Self {
        OSpan {
            t0,
            t_end,
            output: Output::Steps,
            breakpoints: &[],
            terminate: None,
            from_tspan: false,
        }
    }

    /// MATLAB-style `tspan`: integrate from `tspan[0]` to the last entry and
    /// output at every entry. An empty or one-point `tspan` is reported as
    /// [`crate::OdeError::TspanTooShort`] when the integration runs.
    pub fn tspan(tspan: &'a [f64]) -> Self {
        let t0 = tspan.first().copied().unwrap_or(f64::NAN);
        let t_end = if tspan.len() >= 2 {
            tspan[tspan.len() - 1]
        } else {
            f64::NAN
        };
        OSpan {
            t0,
            t_end,
            output: Output::Times(tspan),
            breakpoints: &[],
            terminate: None,
            from_tspan: true,
        }
    }

    /// Output at these times instead of every step.
    pub fn output_at(mut self, times: &'a [f64]) -> Self {
        self.output = Output::Times(times);
        self
    }

    /// Stop and restart at these times (see the type's documentation).
    pub fn breakpoints(mut self, breakpoints: &'a [f64]) -> Self {
        self.breakpoints = breakpoints;
        self
    }

    /// Stop after the first accepted step whose end `(t, y)` satisfies `pred`.
    pub fn terminate(mut self, pred: OTerminate<'a, D>) -> Self {
        self.terminate = Some(pred);
        self
    }

    /// Start time.
    pub fn t0(&self) -> f64 {
        self.t0
    }

    /// End time.
    pub fn t_end(&self) -> f64 {
        self.t_end
    }
}
