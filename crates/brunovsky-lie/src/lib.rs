//! # brunovsky-lie
//!
//! Lie-algebra tools for control-affine systems
//! $\dot x = f(x) + \sum_j g_j(x) u_j$: Lie derivatives and brackets,
//! distributions (rank, involutivity), the controllability matrix, full-state
//! feedback linearizability over a region, the linearizing output, relative
//! degree (SISO and vector), the tuple $(T, \alpha, \beta)$ with the Brunovsky
//! form and $T^{-1}$, zero dynamics, and compiled evaluators for controllers.
//!
//! Conventions (fixed, see `ARCHITECTURE.md`):
//! $\lbrack f,g\rbrack = \frac{\partial g}{\partial x} f - \frac{\partial f}{\partial x} g$,
//! $\mathrm{ad}_f^k g = [f, \mathrm{ad}_f^{k-1} g]$, $L_f h = \frac{\partial h}{\partial x} f$,
//! $\alpha = -L_f^n h / L_g L_f^{n-1} h$, $\beta = 1/L_g L_f^{n-1} h$.
//!
//! # Examples
//! Khalil's $\dot x_1 = a \sin x_2$, $\dot x_2 = -x_1^2 + u$: linearizable where $\cos x_2 \ne 0$,
//! with $T = (x_1, a \sin x_2)$.
//! ```
//! use brunovsky_lie::{ControlAffine, FeedbackLinearization, RankTolerance, Region, Verdict, check_linearizability};
//! use brunovsky_sym::{Expr, Symbol};
//! let x = vec![Symbol::new("x1"), Symbol::new("x2")];
//! let f = vec![Expr::sym("a") * Expr::sym("x2").sin(), -Expr::sym("x1").powi(2)];
//! let g = vec![vec![Expr::zero(), Expr::one()]];
//! let params = [(Symbol::new("a"), Some(2.0))].into_iter().collect();
//! let sys = ControlAffine::new("khalil", x, vec![Symbol::new("u")], f, g, vec![], params).unwrap();
//! // on a box that contains x2 = +-pi/2 the singular set is found
//! let pi = std::f64::consts::PI;
//! let region = Region::new(vec![(-1.0, 1.0), (-pi, pi)]).unwrap();
//! let rep = check_linearizability(&sys, &region, RankTolerance::default()).unwrap();
//! assert_eq!(rep.verdict, Verdict::LinearizableAwayFromSingularSet);
//! assert!(rep.failing_points.iter().all(|p| (p.x[1].abs() - pi / 2.0).abs() < 1e-12));
//! let fl = FeedbackLinearization::new(&sys, &Expr::sym("x1")).unwrap();
//! assert_eq!(fl.t[1], Expr::sym("a") * Expr::sym("x2").sin());
//! let ct = fl.compile().unwrap(); // a = 2 folded in
//! assert!((ct.beta(&[0.0, 0.0]) - 0.5).abs() < 1e-15); // beta = 1 / (a cos x2)
//! ```
//!
//! Every verdict is plain data (`Debug`, `Clone`) carrying the expressions it
//! rests on, the [`Method`] (exact symbolic zero test, or sampled points with
//! counts and seed) and the points where it fails.

mod accessibility;
mod certify;
mod compiled;
mod controllability;
mod derivation;
mod distribution;
mod domain;
mod dynamic_extension;
mod error;
mod inverse;
mod lie;
mod linearizability;
mod method;
mod mimo;
mod mimo_tuple;
mod numeric;
mod output;
mod region;
mod reldeg;
mod singular;
mod system;
mod tuple;
mod zero_dynamics;

pub use accessibility::{AccessibilityReport, MAX_BRACKET_DEPTH, MAX_FIELDS, accessibility};
pub use certify::{
    BoxCertificate, BoxOptions, DEFAULT_MAX_BOXES, DEFAULT_MIN_WIDTH, MAX_LISTED_BOXES, SubBox,
    certify_nonzero,
};
pub use compiled::CompiledTuple;
pub use controllability::{ControllabilityReport, controllability};
pub use derivation::{Derivation, DerivationSizes, EXPANDED_ALPHA_BUDGET, SHOW_CHARS, verdict_words};
pub use distribution::{
    Bracket, Distribution, InvolutivityFailure, InvolutivityReport, MAX_LISTED_POINTS, RegionRank,
    SETTLE_MARGIN, SETTLE_MAX_BOXES, Settled, SymbolicRank, symbolic_rank,
};
pub use domain::{DomainCondition, DomainKind, DomainReport, DomainStatus, MAX_DOMAIN_POINTS, check_domain};
pub use dynamic_extension::{
    DynamicExtension, ExtensionStep, MAX_EXTENSION_STEPS, MimoZeroDynamics, dynamic_extension,
};
pub use error::LieError;
pub use inverse::{ClosedFormInverse, NewtonOptions, NewtonSolution, SolveStep, solve_closed_form};
pub use lie::{
    BracketTable, LieChain, SIMPLIFIED_MINORS_UP_TO, ad_chain, determinant, jacobian_of, jacobian_times,
    lie_bracket, lie_derivative,
};
pub use linearizability::{FailReason, FailingPoint, LinearizabilityReport, Verdict, check_linearizability};
pub use method::{Method, VERDICT_EXPR_CHARS, ZeroCheck};
pub use mimo::{GDistribution, MimoLinearizabilityReport, check_mimo_linearizability, indices_from_ranks};
pub use mimo_tuple::{
    MimoCandidate, MimoLinearization, MimoNormalFormCheck, MimoOutputSearch, SingularSet, brunovsky_chains,
    search_mimo_outputs,
};
pub use numeric::{
    JIT_AFTER_EVALUATIONS, PointRank, RankInfo, RankTolerance, equilibration_scales, numeric_rank,
    numeric_rank_scaled,
};
pub use output::{
    MAX_COMBINATION_STATES, OutputCheck, OutputSearch, check_linearizing_output, search_linearizing_outputs,
};
pub use region::{
    CORNERLESS_RANDOM, DEFAULT_GRID, DEFAULT_RANDOM, DEFAULT_SEED, MAX_CORNER_POINTS, MAX_GRID_POINTS,
    PARAM_SAMPLE_RANGE, Region, SampledParams,
};
pub use reldeg::{RelativeDegree, VectorRelativeDegree, lg, relative_degree, vector_relative_degree};
pub use singular::{LocatedZero, MAX_LOCATED, SingularSetScan};
pub use system::ControlAffine;
pub use tuple::{
    FeedbackLinearization, NormalFormCheck, ROUND_TRIP_MIN_POINTS, ROUND_TRIP_WORK, RoundTripCheck,
    brunovsky_form,
};
pub use zero_dynamics::ZeroDynamics;
