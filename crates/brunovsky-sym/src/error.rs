//! The error type of `brunovsky-sym`.

use thiserror::Error;

/// Everything that can go wrong when building, parsing, or evaluating an expression.
///
/// Each variant names the input that caused it and, where it helps, what would be valid.
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SymError {
    /// The parser met `token` at `line`:`column` (1-based) where it expected `expected`.
    #[error("parse error at line {line}, column {column}: found {token}, expected {expected}")]
    ParseError {
        /// 1-based line in the parsed string.
        line: usize,
        /// 1-based column (in characters) in that line.
        column: usize,
        /// The offending token as written (or `end of input`).
        token: String,
        /// What the grammar allows at this point.
        expected: String,
    },
    /// A call `name(..)` to a function that is not one of `sin cos tan exp ln sqrt abs`.
    #[error(
        "unknown function `{name}` at line {line}, column {column} (known: sin, cos, tan, exp, ln, sqrt, abs)"
    )]
    UnknownFunction {
        /// The name that was called.
        name: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
    },
    /// An exact division by zero, e.g. `1/0`, `Rational::new(1, 0)` or `0^-1`.
    #[error("division by zero in `{expr}`")]
    DivisionByZero {
        /// The expression that divides by zero.
        expr: String,
    },
    /// A number that must be finite was `value` (NaN or infinite).
    #[error("{what} must be finite, got {value}")]
    NonFinite {
        /// What the number was for.
        what: String,
        /// The offending value.
        value: f64,
    },
    /// A product of nonzero constants whose `f64` value underflows to `0` (e.g. `1e-300*1e-300`,
    /// or the literal `1e-400`): the parser rejects it rather than fold it into an exact `0`.
    #[error(
        "{what} is a nonzero constant that underflows to 0 in f64 arithmetic; write it as an exact decimal (at most 38 digits of exponent) or rescale"
    )]
    Underflow {
        /// The sub-expression as written, with its line and column.
        what: String,
    },
    /// Evaluation or compilation met a symbol that has no value / no input slot.
    #[error("unbound symbol `{name}`: give it a value (or list it as an input)")]
    UnboundSymbol {
        /// The symbol's name.
        name: String,
    },
    /// Evaluation left the real domain: `ln` of a non-positive number, `sqrt` of a negative
    /// number, a division by zero at the evaluation point, or a non-finite intermediate.
    #[error("`{expr}` is undefined at this point (argument value {value})")]
    DomainError {
        /// The sub-expression that failed.
        expr: String,
        /// The value of its argument.
        value: f64,
    },
    /// The native backend could not translate a compiled program (`what` it was doing and the
    /// code generator's `reason`); the interpreter still evaluates the program.
    #[error("native code generation failed while {what}: {reason}")]
    NativeCompile {
        /// The step that failed.
        what: String,
        /// The code generator's message.
        reason: String,
    },
    /// An option of a numerical method (e.g. `Newton.tol`) is out of range.
    #[error("invalid option {name} = {value}: must be {valid}")]
    InvalidOption {
        /// The option, e.g. `Newton.tol`.
        name: String,
        /// The value given.
        value: f64,
        /// What is valid.
        valid: String,
    },
}
