//! # brunovsky-control
//!
//! Controllers and closed loops for the brunovsky toolkit.
//!
//! - [`poles`]: pole placement on the chain of integrators (closed form, any
//!   poles) and Ackermann's formula for a single-input pair, in the project's
//!   convention `u = k^T x`.
//! - [`rmrc`]: resolved motion rate control and its variants on the
//!   kinematic two-link arm $\dot q = u$ (the slides' table).
//! - [`computed_torque`]: inverse dynamics on the two-link arm with
//!   (possibly mismatched) parameter estimates.
//! - [`sim`]: closed loops (continuous and zero-order hold) on brunovsky-ode.
//! - [`sweep`]: rayon sweeps (deterministic order, progress, shards) over
//!   RMRC and computed-torque grids.
//! - [`trajectory`]: smooth references $(q_d, \dot q_d, \ddot q_d)$.
//! - [`feedback`]: the feedback-linearizing controller $u = \alpha + \beta v$ (regulation and tracking),
//!   its closed loop and the check $\max_t |T(x(t)) - z(t)|$ against the linear model.
//! - [`io_linearization`]: input-output linearization ($r < n$), $u = a(x) + b(x) v$, zero dynamics and their stability.
//! - [`mimo`]: the MIMO feedback-linearizing controller $u = A^{-1}(v - b)$ with pole placement per chain, and its closed loop (run-time $n$, $m$).
//! - [`lyapunov`]: Lyapunov's indirect method (equilibria in a box, exact Jacobian, eigenvalues, verdict).
//! - [`claims`]: claims files (a user's hand-derived results) checked claim by claim against the derivation.
//! - [`codegen`]: the derived controller $u(x)$, $T(x)$ and the plant's $f$, $g$ as self-contained C99 or `no_std` Rust for deployment.
//! - [`quadratic`]: $\dot x = a x^2 + u$ — finite escape detection and the cancelling feedback.

pub mod claims;
pub mod codegen;
pub mod computed_torque;
pub mod error;
pub mod feedback;
pub mod io_linearization;
pub mod lyapunov;
pub mod mimo;
pub mod poles;
pub mod quadratic;
pub mod rmrc;
pub mod sim;
pub mod sweep;
pub mod trajectory;

pub use codegen::{CodegenOptions, Placement, generate, generate_folded};
pub use error::ControlError;
pub use feedback::{AffineDynamics, FeedbackLinearizingController, OutputReference, SineOutput};
pub use io_linearization::{IoLinearizingController, IoLoop};
