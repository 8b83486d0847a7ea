//! The common interface of the integrators.

use nalgebra::{DVector, SVector};

use crate::{DSolution, DSpan, DynRhs, OdeError, Rhs, Solution, Span};

/// An ODE integrator for $y' = f(t, y)$, $y(t_0) = y_0$.
///
/// Implementors: [`crate::Rk4`], [`crate::FixedStep`],
/// [`crate::DormandPrince45`] (including its ode45 mode), [`crate::Dop853`].
/// Every method validates its options and the request and returns a typed
/// [`OdeError`] instead of panicking.
///
/// Each method has a fixed-size form (`integrate`, state
/// [`SVector<f64, N>`](nalgebra::SVector), right-hand side [`Rhs<N>`]) and a
/// run-time-sized one (`integrate_dyn`, state [`DVector<f64>`], right-hand
/// side [`DynRhs`]). Both run the same stepping code, generic over nalgebra's
/// dimension type, so the same problem gives bit-identical solutions either
/// way; the run-time form allocates its stage buffers once per solve and
/// nothing per step (besides the output rows it returns).
pub trait Integrator {
    /// Integrate over `span` (outputs, breakpoints, termination: see [`Span`]).
    fn integrate<const N: usize, R: Rhs<N> + ?Sized>(
        &self,
        rhs: &mut R,
        y0: &SVector<f64, N>,
        span: Span<'_, N>,
    ) -> Result<Solution<N>, OdeError>;

    /// Integrate from `t0` to `t_end`; output at `t0` and every step end.
    fn solve<const N: usize, R: Rhs<N> + ?Sized>(
        &self,
        rhs: &mut R,
        t0: f64,
        y0: &SVector<f64, N>,
        t_end: f64,
    ) -> Result<Solution<N>, OdeError> {
        self.integrate(rhs, y0, Span::new(t0, t_end))
    }

    /// MATLAB-style: integrate from `tspan[0]` to `tspan[last]` and output at
    /// every entry of `tspan` (at least 2, strictly monotone). Unlike MATLAB,
    /// a two-point `tspan` outputs just those two points.
    fn solve_at<const N: usize, R: Rhs<N> + ?Sized>(
        &self,
        rhs: &mut R,
        tspan: &[f64],
        y0: &SVector<f64, N>,
    ) -> Result<Solution<N>, OdeError> {
        self.integrate(rhs, y0, Span::tspan(tspan))
    }

    /// [`Integrator::integrate`] for a state whose dimension is known only at
    /// run time (`y0.len()`; the right-hand side writes `dy` of that length).
    fn integrate_dyn<R: DynRhs + ?Sized>(
        &self,
        rhs: &mut R,
        y0: &DVector<f64>,
        span: DSpan<'_>,
    ) -> Result<DSolution, OdeError>;

    /// [`Integrator::solve`] for a run-time-sized state.
    fn solve_dyn<R: DynRhs + ?Sized>(
        &self,
        rhs: &mut R,
        t0: f64,
        y0: &DVector<f64>,
        t_end: f64,
    ) -> Result<DSolution, OdeError> {
        self.integrate_dyn(rhs, y0, DSpan::new(t0, t_end))
    }

    /// [`Integrator::solve_at`] for a run-time-sized state.
    fn solve_at_dyn<R: DynRhs + ?Sized>(
        &self,
        rhs: &mut R,
        tspan: &[f64],
        y0: &DVector<f64>,
    ) -> Result<DSolution, OdeError> {
        self.integrate_dyn(rhs, y0, DSpan::tspan(tspan))
    }
}
