//! # brunovsky-ode
//!
//! The integrators every brunovsky simulation runs through, for
//! $y' = f(t, y)$, $y(t_0) = y_0$, $y \in \mathbb{R}^N$ held in a fixed-size
//! [`nalgebra::SVector<f64, N>`] (no allocation per step):
//!
//! - [`Rk4`] and [`FixedStep`] (any [`Tableau`]) with a fixed step;
//! - [`DormandPrince45`]: adaptive Dormand–Prince 5(4), scalar or
//!   per-component tolerances, FSAL, dense output, and
//!   [`DormandPrince45::ode45`], a step-for-step reimplementation of MATLAB's
//!   `ode45` (same steps, failures and function evaluations);
//! - [`Dop853`]: Hairer's 8th-order method for near-exact reference solutions.
//!
//! All share the [`Integrator`] interface: a right-hand side ([`Rhs`], any
//! closure `FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>`), an initial
//! state and a [`Span`] (outputs at steps or at requested times, breakpoints
//! where integration restarts, a termination predicate). The result is a
//! [`Solution`] with output rows, [`Stats`] and optional [`DenseOutput`].
//! Failures are [`OdeError`] values, never panics.
//!
//! ## Run-time dimensions
//! A state whose dimension is read from a file goes through the same
//! integrators as a [`nalgebra::DVector<f64>`]: [`Integrator::integrate_dyn`]
//! with a [`DynRhs`] (any closure `FnMut(f64, &DVector<f64>, &mut DVector<f64>)`
//! that writes $f(t, y)$ in place) and a [`DSpan`], returning a [`DSolution`].
//! As nalgebra does with `Const<N>` and `Dyn`, the stepping code is written once
//! over the dimension type ([`OSolution<D>`], [`OSpan<D>`], [`OSegment<D>`]; the
//! fixed-size names are aliases), so a fixed-size and a run-time-sized solve of
//! the same problem give bit-identical results, and the run-time one allocates
//! its stage buffers once per solve, nothing per step.
//!
//! # Examples
//! ```
//! use brunovsky_ode::{DormandPrince45, Integrator, colon};
//! use nalgebra::Vector2;
//!
//! // x'' = -x, sampled like MATLAB's [t, y] = ode45(f, 0:0.1:10, [1; 0]).
//! let tspan = colon(0.0, 0.1, 10.0).unwrap();
//! let mut f = |_t: f64, y: &Vector2<f64>| Vector2::new(y[1], -y[0]);
//! let sol = DormandPrince45::ode45().solve_at(&mut f, &tspan, &Vector2::new(1.0, 0.0)).unwrap();
//! assert_eq!(sol.t.len(), 101);
//! assert!((sol.y[100][0] - 10.0f64.cos()).abs() < 1e-2);
//! ```
//!
//! ## References
//! - J. R. Dormand, P. J. Prince, "A family of embedded Runge–Kutta
//!   formulae", J. Comput. Appl. Math. 6 (1980) 19–26.
//! - L. F. Shampine, M. W. Reichelt, "The MATLAB ODE Suite", SIAM J. Sci.
//!   Comput. 18 (1997) 1–22.
//! - E. Hairer, S. P. Nørsett, G. Wanner, *Solving Ordinary Differential
//!   Equations I*, 2nd ed., Springer (1993).

mod colon;
mod dop853;
mod dopri5;
mod driver;
mod error;
mod fixed;
mod grid;
mod integrator;
mod rhs;
mod solution;
mod span;
pub mod tableau;
mod tol;

pub use colon::{MAX_COLON_POINTS, colon};
pub use dop853::Dop853;
pub use dopri5::{DEFAULT_MAX_STEPS, DormandPrince45, StepControl};
pub use error::OdeError;
pub use fixed::{DEFAULT_MAX_STEPS_FIXED, FixedStep, Rk4};
pub use grid::{decimal_colon, decimal_linspace};
pub use integrator::Integrator;
pub use rhs::{DynRhs, Rhs};
pub use solution::{
    DDenseOutput, DSegment, DSolution, DenseOutput, ODenseOutput, OSegment, OSolution, Segment, Solution,
    Stats, Status,
};
pub use span::{DSpan, DTerminate, OSpan, OTerminate, Output, Span, Terminate};
pub use tableau::Tableau;
pub use tol::Tolerance;
