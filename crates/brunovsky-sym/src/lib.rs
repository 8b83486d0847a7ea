//! # brunovsky-sym
//!
//! Exact symbolic expressions for nonlinear control: a hash-consed expression DAG
//! ([`Expr`]) with canonical sums and products, derivatives ([`Expr::diff`], [`jacobian`]),
//! substitution, evaluation, an exact zero test, printers (text, LaTeX, MathML), a parser for the
//! system-file syntax ([`parse()`]) and compiled evaluators ([`compile()`]). The [`Scalar`] trait
//! lets a model be written once for numbers and formulas.
//!
//! Equal canonical forms are one node of a hash-consed DAG, so `e == 0` for a canonical zero is a
//! pointer comparison, and the mathematical zero test [`Expr::is_zero`] handles the rest:
//! $\sin^2 x + \cos^2 x - 1 = 0$ is decided exactly.
//!
//! ```
//! use brunovsky_sym::{Expr, Symbol};
//! let x = Symbol::new("x");
//! let e = Expr::symbol(&x).sin().powi(2);
//! assert_eq!(e.diff(&x).to_text(), "2*sin(x)*cos(x)");
//! let id = e + Expr::symbol(&x).cos().powi(2) - 1;
//! assert!(id.is_zero().is_zero());
//! ```
//!
//! See `README.md` for the list of features and limits.

mod calculus;
pub mod compile;
mod doc;
pub mod error;
pub mod expr;
pub mod interval;
mod letbind;
pub mod math;
pub mod modular;
mod newton;
mod ops;
pub mod parse;
mod position;
mod print;
mod rational;
pub mod scalar;
mod simplify;
pub mod taylor;
pub mod zero;

pub use calculus::{DIFF_MEMO_MAX_ENTRIES, clear_diff_memo, gradient, jacobian};
#[cfg(feature = "jit")]
pub use compile::NativeProgram;
pub use compile::{
    Backend, Compiled, Evaluate, Evaluator, FastProgram, FnSpec, Lang, MATH_TRAIT_RUST, compile,
    compile_with_lets, float_literal,
};
pub use error::SymError;
pub use expr::{Expr, Func, Node, Rational, Symbol};
pub use interval::{Enclosure, Interval, IntervalProgram};
pub use letbind::{LetForm, LetOptions, let_bind, text_exceeds, text_or_let};
pub use newton::{
    Convergence, FnSystem, LineSearch, Newton, NewtonReport, NewtonStatus, NewtonSystem, NewtonWorkspace,
    inf_norm,
};
pub use parse::parse;
pub use position::line_col;
pub use scalar::Scalar;
pub use simplify::{EXPANSION_BUDGET, SIMPLIFY_MEMO_MAX_ENTRIES};
pub use taylor::Taylor;
pub use zero::{ZeroMethod, ZeroVerdict};

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
