//! # brunovsky-control
//!
//! Controllers and closed loops for the brunovsky toolkit. Every item is at
//! the crate root:
//!
//! - pole placement on the chain of integrators (closed form, any poles) and
//!   Ackermann's formula for a single-input pair, in the project's convention
//!   `u = k^T x`: [`chain_gains`], [`chain_gains_real`], [`chain_gains_of`], [`ackermann`],
//!   [`controllability`];
//! - resolved motion rate control and its variants on the kinematic two-link
//!   arm $\dot q = u$ (the slides' table): [`RmrcMethod`], [`rmrc_run`],
//!   [`slides`];
//! - inverse dynamics on the two-link arm with (possibly mismatched) parameter
//!   estimates: [`ComputedTorque`], [`simulate_computed_torque`];
//! - closed loops (continuous and zero-order hold) on brunovsky-ode:
//!   [`ContinuousLoop`], [`SampledLoop`], [`simulate`], [`simulate_sampled`];
//! - rayon sweeps (deterministic order, progress, shards) over RMRC and
//!   computed-torque grids: [`par_sweep`], [`rmrc_sweep`],
//!   [`computed_torque_sweep`], [`Shard`], [`merge_shards`];
//! - smooth references $(q_d, \dot q_d, \ddot q_d)$: [`Trajectory`],
//!   [`Quintic`], [`Sinusoid`], [`Constant`];
//! - the feedback-linearizing controller $u = \alpha + \beta v$ (regulation
//!   and tracking), its closed loop and the check $\max_t |T(x(t)) - z(t)|$
//!   against the linear model: [`FeedbackLinearizingController`],
//!   [`LinearizedLoop`], [`compare_with_linear_model`];
//! - input-output linearization ($r < n$), $u = a(x) + b(x) v$, zero dynamics
//!   and their stability: [`IoLinearizingController`], [`simulate_io`];
//! - the MIMO feedback-linearizing controller $u = A^{-1}(v - b)$ with pole
//!   placement per chain, and its closed loop (run-time $n$, $m$):
//!   [`MimoFeedbackLinearizing`], [`MimoClosedLoop`];
//! - Lyapunov's indirect method (equilibria in a box, exact Jacobian,
//!   eigenvalues, verdict): [`find_equilibria`], [`certify_equilibria`],
//!   [`classify`];
//! - claims files (a user's hand-derived results) checked claim by claim
//!   against the derivation: [`ClaimsFile`], [`check_claims`];
//! - the derived controller $u(x)$, $T(x)$ and the plant's $f$, $g$ as
//!   self-contained C99 or `no_std` Rust for deployment: [`generate`],
//!   [`CodegenOptions`];
//! - $\dot x = a x^2 + u$: finite escape detection and the cancelling
//!   feedback: [`detect_escape`], [`open_loop`], [`closed_loop`],
//!   [`cancelling_control`].

mod claims;
mod codegen;
mod computed_torque;
mod dyn_loop;
mod error;
mod feedback;
mod io_linearization;
mod lyapunov;
mod mimo;
mod poles;
mod quadratic;
mod rmrc;
mod sim;
mod sweep;
mod trajectory;

pub use claims::{
    Claim, ClaimEntry, ClaimParams, ClaimResult, ClaimValue, ClaimsFile, Derived, check_claims,
};
pub use codegen::{
    CodegenOptions, Placement, SUMMARY_EXPR_CHARS, c_identifier, generate, generate_folded, is_c_identifier,
};
pub use computed_torque::{
    ComputedTorque, TrackingRun, error_dynamics, mass_error, simulate_computed_torque, with_relative_errors,
};
pub use dyn_loop::{
    DynLinearModelComparison, DynLinearizedLoop, DynLinearizingController, DynOutputReference, DynTracking,
    PlacementRun, compare_with_linear_model_dyn, placement_run,
};
pub use error::ControlError;
pub use feedback::{
    AffineDynamics, ConstantOutput, FeedbackLinearizingController, FusedLinearizedLoop,
    LinearModelComparison, LinearizedLoop, OutputReference, SineOutput, closed_loop_system,
    compare_with_linear_model,
};
pub use io_linearization::{IoLinearizingController, IoLoop, IoRun, simulate_io};
pub use lyapunov::{
    CertifiedEquilibria, CertifiedEquilibrium, CertifyOptions, DEFAULT_ZERO_RTOL, Equilibrium,
    EquilibriumFamily, EquilibriumReport, EquilibriumSearch, FAMILY_STEP, MAX_UNRESOLVED_LISTED, POLE_RADIUS,
    SearchBox, Stability, Unresolved, UnresolvedBox, certify_equilibria, classify, find_equilibria,
    linearize_at, verdict_counts,
};
pub use mimo::{
    MimoClosedLoop, MimoFeedbackLinearizing, MimoLinearModelComparison, compare_mimo_with_linear_model,
};
pub use poles::{
    CONJUGATE_RTOL, CONTROLLABILITY_RTOL, Complex64, Controllability, ackermann, ackermann_static,
    ackermann_with_rtol, chain_gains, chain_gains_of, chain_gains_real, chain_gains_static,
    check_conjugate_symmetry, closed_loop_poles, controllability, controllability_matrix, integrator_chain,
    monic_poly_from_roots, singular_values,
};
pub use quadratic::{EscapeOptions, cancelling_control, closed_loop, detect_escape, open_loop};
pub use rmrc::{
    RmrcController, RmrcMethod, RmrcOptions, RmrcRun, RmrcSample, SINGULAR_RTOL, SingularHit, rmrc_run,
    rmrc_run_controller, singular_values_2x2, slides,
};
pub use sim::{
    ClosedLoopRun, ContinuousLoop, ControlLaw, DynClosedLoop, DynClosedLoopRun, DynControlLaw, DynPlant,
    Plant, SampledLoop, sample_instants, simulate, simulate_dyn, simulate_sampled,
};
pub use sweep::{
    Progress, RmrcPoint, RunMetrics, SCHEDULER_VARIABLES, Scheduler, Shard, ShardHeader, ShardMode,
    ShardTable, SweepDefinition, SweepRow, TableFormat, TorquePoint, computed_torque_sweep,
    configuration_grid, fnv1a64, linspace, merge_shards, par_sweep, point_seed, rmrc_csv, rmrc_grid,
    rmrc_sweep, scheduler_shard, settling_time, torque_csv, torque_grid, write_atomic,
};
pub use trajectory::{Constant, Quintic, Reference, Sinusoid, Trajectory};
