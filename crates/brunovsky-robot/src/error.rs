//! The crate's error type.

/// Everything that can go wrong reading a robot file, building a model or using it.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RobotError {
    /// A robot file is malformed: TOML syntax, an unknown key, a value out of range.
    /// `line` and `column` are 1-based (columns in characters).
    #[error("{origin}:{line}:{column}: {message}")]
    File {
        /// The file name (or `<text>` for a string).
        origin: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong, naming the key, the value and what is valid.
        message: String,
    },
    /// A URDF file is malformed or describes what this crate does not model (a refused joint
    /// type, a branching tree), naming the joints and links.
    #[error("{origin}: {message}")]
    Urdf {
        /// The file name (or `<text>` for a string).
        origin: String,
        /// What is wrong, naming the joint and its links.
        message: String,
    },
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A vector argument has the wrong length.
    #[error("{what}: expected {expected} values (one per joint), got {got}")]
    Dimension {
        /// Which argument (`q`, `qd`, `stiffness`, ...).
        what: String,
        /// The expected length.
        expected: usize,
        /// The given length.
        got: usize,
    },
    /// A numeric argument is not valid (not finite, negative stiffness, ...).
    #[error("{what} = {value}: {expected}")]
    Value {
        /// The argument.
        what: String,
        /// Its value.
        value: f64,
        /// What is valid.
        expected: String,
    },
    /// A request this crate does not support (with the reason and what is supported).
    #[error("{0}")]
    Unsupported(String),
    /// From the expression engine (compilation of a model).
    #[error(transparent)]
    Sym(#[from] brunovsky_sym::SymError),
    /// From an integrator.
    #[error(transparent)]
    Ode(#[from] brunovsky_ode::OdeError),
}
