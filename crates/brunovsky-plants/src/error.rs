//! The error type of brunovsky-plants.

use std::fmt;

/// Errors of the plants and of the system-file loader. Each variant carries
/// the input that caused it and what would have been valid.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlantError {
    /// A physical parameter is non-finite or outside its physical range.
    #[error("{plant}: parameter `{name}` = {value} is invalid: expected {expected}")]
    InvalidParameter {
        /// The plant ("flexible joint", "two-link arm", …).
        plant: &'static str,
        /// The parameter's name as the plant documents it (`K`, `l1`, …).
        name: &'static str,
        /// The value that was given.
        value: f64,
        /// What would be valid ("a finite number > 0").
        expected: &'static str,
    },
    /// A state or input passed to a numeric method is not finite.
    #[error("{what} = {value} is not finite")]
    NonFinite {
        /// Which argument ("target x", "x0", …).
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// A Cartesian target lies outside the two-link arm's annulus
    /// `|l1 - l2| <= |r| <= l1 + l2`.
    #[error(
        "target ({}, {}) is unreachable: |r| = {} but the workspace is {min} <= |r| <= {max}",
        target[0], target[1], (target[0] * target[0] + target[1] * target[1]).sqrt()
    )]
    Unreachable {
        /// The requested end-effector position `r = (x, y)`.
        target: [f64; 2],
        /// Inner radius `|l1 - l2|`.
        min: f64,
        /// Outer radius `l1 + l2`.
        max: f64,
    },
    /// The Jacobian is (numerically) singular at `q`: its smallest singular
    /// value is below the stated tolerance.
    #[error(
        "the Jacobian is singular at q = ({}, {}): smallest singular value {sigma_min:.3e} <= tolerance {tol:.3e}",
        q[0], q[1]
    )]
    Singular {
        /// The joint angles.
        q: [f64; 2],
        /// The smallest singular value of `J(q)`.
        sigma_min: f64,
        /// The tolerance it was compared with.
        tol: f64,
    },
    /// The open-loop solution of `x' = a x^2` does not exist at time `t`:
    /// it escapes to infinity at `t_escape = 1 / (a x0)`.
    #[error(
        "x' = a x^2 from x0 = {x0} with a = {a} escapes to infinity at t = {t_escape}; t = {t} is past it"
    )]
    FiniteEscape {
        /// The coefficient `a`.
        a: f64,
        /// The initial state.
        x0: f64,
        /// The requested time.
        t: f64,
        /// The escape time `1 / (a x0)`.
        t_escape: f64,
    },
    /// A system file could not be read.
    #[error("cannot read system file {path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// A system file is malformed; the position is 1-based line and column
    /// (in characters) within the file.
    #[error("{origin}:{line}:{column}: {problem}")]
    SystemFile {
        /// The file name (or the `origin` given to `parse_system`).
        origin: String,
        /// 1-based line in the file.
        line: usize,
        /// 1-based column (characters) in the line.
        column: usize,
        /// What is wrong, and what was expected.
        problem: SystemFileProblem,
    },
    /// A benchmark family name (`families::Family`) is not one of the known ones.
    #[error("unknown benchmark family `{name}`: expected one of {known}")]
    UnknownFamily {
        /// The name given.
        name: String,
        /// The known names, comma-separated.
        known: String,
    },
    /// A symbolic parameter set could not be turned into a control-affine
    /// system (e.g. a parameter expression uses an input's name).
    #[error("cannot build the control-affine system: {0}")]
    Lie(#[from] brunovsky_lie::LieError),
}

/// What is wrong in a system file (see [`PlantError::SystemFile`]).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum SystemFileProblem {
    /// TOML syntax error, unknown key, missing key or wrong value type
    /// (the message is the TOML reader's).
    Toml {
        /// The reader's message.
        message: String,
    },
    /// An expression string does not parse.
    Expression {
        /// The offending token: an operator as written (`^`), or the parser's description of
        /// it with the name quoted (``name `x1` ``, ``number `2` ``, `end of input`).
        token: String,
        /// What the expression grammar expected there.
        expected: String,
    },
    /// An expression parses but is invalid (e.g. an exact division by zero).
    InvalidExpression {
        /// The expression as written.
        expression: String,
        /// The expression engine's message.
        message: String,
    },
    /// An expression uses a function the grammar does not have.
    UnknownFunction {
        /// The function name.
        name: String,
    },
    /// A name in an expression is neither a state nor a parameter.
    UnknownSymbol {
        /// The name.
        name: String,
        /// Where (`dynamics.f[2]`).
        field: String,
        /// The names that would be valid.
        known: Vec<String>,
    },
    /// An input appears inside `f`, `g` or `output` (inputs may only
    /// multiply the columns of `g`).
    InputInExpression {
        /// The input.
        name: String,
        /// Where.
        field: String,
    },
    /// `f`, a column of `g`, or `g` itself has the wrong number of entries.
    WrongLength {
        /// Which list (`dynamics.f`, `dynamics.g[1]`, `dynamics.g`).
        field: String,
        /// How many entries it must have and why.
        expected: String,
        /// How many it has.
        got: usize,
    },
    /// A name in `[params]` is also a state or an input.
    StateAsParameter {
        /// The name.
        name: String,
        /// "state" or "input".
        kind: &'static str,
    },
    /// A name is declared twice (among states, inputs, parameters).
    DuplicateName {
        /// The name.
        name: String,
    },
    /// A name is not an identifier `[A-Za-z_][A-Za-z0-9_]*`, or is reserved (`pi`, a function name).
    InvalidName {
        /// The name.
        name: String,
    },
    /// A parameter value is neither a finite number nor the string `"symbolic"`.
    InvalidParameterValue {
        /// The parameter.
        name: String,
        /// The value as written.
        value: String,
    },
    /// A `[region]` key is not a state.
    RegionUnknownState {
        /// The key as written.
        name: String,
        /// The states.
        states: Vec<String>,
    },
    /// A `[region]` interval is not `"lo..hi"` with finite constant bounds `lo <= hi`.
    InvalidRegion {
        /// The state.
        state: String,
        /// The value as written.
        value: String,
        /// What is wrong with it.
        reason: String,
    },
    /// `g` mixes strings and lists, or is a flat list for several inputs.
    GShape {
        /// Number of inputs declared.
        inputs: usize,
        /// What was found.
        found: String,
    },
}

impl fmt::Display for SystemFileProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Toml { message } => write!(f, "{}", message.trim_end()),
            Self::Expression { token, expected } => {
                if token.contains('`') || token == "end of input" {
                    write!(f, "expression error at {token}: expected {expected}")
                } else {
                    write!(f, "expression error at `{token}`: expected {expected}")
                }
            }
            Self::InvalidExpression { expression, message } => {
                write!(f, "invalid expression \"{expression}\": {message}")
            }
            Self::UnknownFunction { name } => write!(
                f,
                "unknown function `{name}`: expected one of sin, cos, tan, exp, ln, sqrt, abs"
            ),
            Self::UnknownSymbol { name, field, known } => write!(
                f,
                "unknown symbol `{name}` in {field}: expected a state or a parameter ({})",
                known.join(", ")
            ),
            Self::InputInExpression { name, field } => write!(
                f,
                "input `{name}` appears in {field}: an input may only multiply its column of g \
                 (the system must be control-affine)"
            ),
            Self::WrongLength { field, expected, got } => {
                let entries = if *got == 1 { "entry" } else { "entries" };
                write!(f, "{field} has {got} {entries}: expected {expected}")
            }
            Self::StateAsParameter { name, kind } => {
                let article = if kind.starts_with(['a', 'e', 'i', 'o', 'u']) {
                    "an"
                } else {
                    "a"
                };
                write!(
                    f,
                    "`{name}` is declared as {article} {kind} and cannot also be a parameter: rename one of them"
                )
            }
            Self::DuplicateName { name } => write!(
                f,
                "`{name}` is declared more than once among states, inputs and parameters"
            ),
            Self::InvalidName { name } => write!(
                f,
                "`{name}` is not a valid name: expected an identifier [A-Za-z_][A-Za-z0-9_]* \
                 other than pi and the function names"
            ),
            Self::InvalidParameterValue { name, value } => write!(
                f,
                "parameter `{name}` = {value}: expected a finite number, a constant expression \
                 string of numbers, pi and + - * / ^ (\"1/12\", \"pi/2\", \"-3\"), or the string \
                 \"symbolic\" to keep it a symbol"
            ),
            Self::RegionUnknownState { name, states } => write!(
                f,
                "[region] key `{name}` is not a state: expected one of {}",
                states.join(", ")
            ),
            Self::InvalidRegion { state, value, reason } => write!(
                f,
                "[region] {state} = {value}: {reason}; expected a string \"lo..hi\" of numbers or pi \
                 expressions with lo <= hi, e.g. \"-pi..pi\""
            ),
            Self::GShape { inputs, found } => write!(
                f,
                "dynamics.g for {inputs} input(s): expected a list of {inputs} column(s) \
                 (each a list of strings), or for one input a flat list of strings; found {found}"
            ),
        }
    }
}

/// Checks that a numeric parameter is finite and satisfies `ok`.
pub(crate) fn check(
    plant: &'static str,
    name: &'static str,
    value: f64,
    ok: bool,
    expected: &'static str,
) -> Result<(), PlantError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(PlantError::InvalidParameter {
            plant,
            name,
            value,
            expected,
        })
    }
}

/// `value` finite and `> 0`.
pub(crate) fn positive(plant: &'static str, name: &'static str, value: f64) -> Result<(), PlantError> {
    check(plant, name, value, value > 0.0, "a finite number > 0")
}

/// `value` finite and `>= 0`.
pub(crate) fn nonnegative(plant: &'static str, name: &'static str, value: f64) -> Result<(), PlantError> {
    check(plant, name, value, value >= 0.0, "a finite number >= 0")
}

/// `value` finite.
pub(crate) fn finite(plant: &'static str, name: &'static str, value: f64) -> Result<(), PlantError> {
    check(plant, name, value, true, "a finite number")
}

/// Checks that a numeric argument is finite.
pub(crate) fn finite_arg(what: &'static str, value: f64) -> Result<(), PlantError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(PlantError::NonFinite { what, value })
    }
}
