//! The error type of brunovsky-lie.

/// Errors of the Lie-algebra tools. Each variant names the input that caused it.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LieError {
    /// A vector, field or list has the wrong length.
    #[error("{what}: expected {expected}, got {got}")]
    Shape {
        /// Which input.
        what: String,
        /// What would be valid.
        expected: String,
        /// What was given.
        got: usize,
    },
    /// A name is used twice among states, inputs and parameters.
    #[error("the name `{name}` is used more than once among states, inputs and parameters")]
    DuplicateName {
        /// The repeated name.
        name: String,
    },
    /// A symbol in an expression is neither a state nor a parameter.
    #[error("unknown symbol `{name}` in {field}: it is neither a state nor a parameter")]
    UnknownSymbol {
        /// The symbol.
        name: String,
        /// Where it appeared.
        field: String,
    },
    /// An input symbol appears inside `f`, `g` or an output (the system would not be control-affine).
    #[error(
        "input `{name}` appears inside {field}; a control-affine system has inputs only as multipliers of g"
    )]
    InputInField {
        /// The input.
        name: String,
        /// Where it appeared.
        field: String,
    },
    /// A parameter is bound to NaN or infinity.
    #[error("parameter `{name}` = {value} is not finite")]
    NonFiniteParameter {
        /// The parameter.
        name: String,
        /// Its value.
        value: f64,
    },
    /// The model is undefined everywhere for its parameter values: a state-free domain condition
    /// fails (a denominator that is 0, the logarithm or fractional power of a non-positive constant).
    /// No verdict exists.
    #[error(
        "the model is undefined everywhere: {entry} contains {term}, which {detail}, so f and g are defined nowhere and there is no verdict (valid: {valid})"
    )]
    UndefinedModel {
        /// Where it occurs: `f[3] (x3')`, `g[1]`, `output 1`.
        entry: String,
        /// The sub-expression, as written.
        term: String,
        /// What the sub-expression does and its value for the parameter values that make it fail
        /// (`divides by L; with L = 0 that is 0`).
        detail: String,
        /// What would be valid.
        valid: String,
    },
    /// The model is undefined on the whole region: a domain condition fails at every sampled point
    /// and holds nowhere on the box.
    #[error(
        "the model is undefined on the whole region ({region}): {entry} contains {term}, which needs {requirement}; choose a region where it holds"
    )]
    UndefinedOnRegion {
        /// Where it occurs.
        entry: String,
        /// The sub-expression, as written.
        term: String,
        /// The condition that fails (`x1 > 0`).
        requirement: String,
        /// The region.
        region: String,
    },
    /// A parameter is needed as a number (numeric evaluation, compilation) but is symbolic.
    #[error("parameters {names:?} are symbolic; {what} needs every parameter bound to a number")]
    UnboundParameters {
        /// The symbolic parameters.
        names: Vec<String>,
        /// What needed the numbers.
        what: String,
    },
    /// The operation is defined for single-input systems only.
    #[error("{what} needs a single-input system, but the system has {inputs} inputs")]
    NotSingleInput {
        /// What was asked.
        what: String,
        /// The number of inputs.
        inputs: usize,
    },
    /// A region bound is invalid (non-finite, or lower above upper).
    #[error(
        "region interval {index} for `{state}` is [{lower}, {upper}]; bounds must be finite with lower <= upper"
    )]
    InvalidRegion {
        /// The interval's index (state order).
        index: usize,
        /// The state's name (or `?` when unknown).
        state: String,
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
    /// A point has a non-finite coordinate.
    #[error("{what}: coordinate {index} is {value}; points must be finite")]
    NonFinitePoint {
        /// Which point.
        what: String,
        /// The coordinate index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// The relative degree is not defined: `L_g L_f^k h` vanishes identically for every `k < n`.
    #[error(
        "output `{output}` has no relative degree: L_g L_f^k h = 0 for every k ({method}: zero for k = 0..n-1, hence for every k, since a relative degree cannot exceed n = {n}): the input never reaches the output"
    )]
    NoRelativeDegree {
        /// The output.
        output: String,
        /// The state dimension.
        n: usize,
        /// How the zero tests of $L_g L_f^k h$, $k < n$, were decided.
        method: crate::Method,
    },
    /// Full-state feedback linearization needs relative degree `n`.
    #[error(
        "output `{output}` has relative degree {r}, but full-state feedback linearization needs r = n = {n}"
    )]
    RelativeDegreeBelowN {
        /// The output.
        output: String,
        /// Its relative degree.
        r: usize,
        /// The state dimension.
        n: usize,
    },
    /// Zero dynamics exist only when the relative degree is below `n`.
    #[error("output `{output}` has relative degree {r} = n: there are no zero dynamics")]
    NoZeroDynamics {
        /// The output.
        output: String,
        /// Its relative degree.
        r: usize,
    },
    /// No choice of complementary state coordinates gives a nonsingular Jacobian at the point.
    #[error("no {count} states complete the output coordinates to a local diffeomorphism at x = {point:?}")]
    NoComplement {
        /// How many coordinates were needed.
        count: usize,
        /// The point.
        point: Vec<f64>,
    },
    /// Newton's method for `T(x) = z` did not converge.
    #[error(
        "Newton's method for T(x) = z did not converge from the guess: z = {z:?}, last x = {x:?}, residual {residual:e} after {iterations} iterations"
    )]
    NewtonDidNotConverge {
        /// The target.
        z: Vec<f64>,
        /// The last iterate.
        x: Vec<f64>,
        /// `|T(x) - z|_inf` at the last iterate.
        residual: f64,
        /// Iterations taken.
        iterations: usize,
    },
    /// A Jacobian is singular (or not finite) at a point.
    #[error("the Jacobian dT/dx is singular at x = {x:?} (smallest singular value {sigma_min:e})")]
    SingularJacobian {
        /// The point.
        x: Vec<f64>,
        /// Smallest singular value.
        sigma_min: f64,
    },
    /// An expression evaluated to a non-finite number.
    #[error("{what} is not finite ({value}) at x = {x:?}")]
    NonFiniteValue {
        /// What was evaluated.
        what: String,
        /// The value.
        value: f64,
        /// The point.
        x: Vec<f64>,
    },
    /// The singular value decomposition failed to converge.
    #[error("the singular value decomposition of {what} did not converge")]
    Svd {
        /// The matrix.
        what: String,
    },
    /// A numeric option (rank tolerance, round-trip tolerance, Newton option) is outside its valid range.
    #[error("invalid {name} = {value}: must be {valid}")]
    InvalidTolerance {
        /// The option, e.g. `RankTolerance.rtol` or `NewtonOptions.tol`.
        name: String,
        /// The value given.
        value: f64,
        /// What would be valid, e.g. `finite with 0 < rtol < 1`.
        valid: String,
    },
    /// The decoupling matrix of the outputs is singular everywhere: no vector relative degree.
    #[error(
        "the decoupling matrix of the outputs ({outputs}) is singular everywhere (generic rank {rank:?} < {p}): no vector relative degree; a dynamic extension may give one"
    )]
    SingularDecoupling {
        /// The outputs.
        outputs: String,
        /// The generic rank of the decoupling matrix (`None` when it was not decided).
        rank: Option<usize>,
        /// The number of outputs.
        p: usize,
    },
    /// Dynamic extension was not needed, or found no integrators that make the decoupling
    /// matrix nonsingular.
    #[error("dynamic extension of the outputs ({outputs}): {reason}")]
    NoDynamicExtension {
        /// The outputs.
        outputs: String,
        /// Why.
        reason: String,
    },
    /// An error of the expression engine.
    #[error(transparent)]
    Sym(#[from] brunovsky_sym::SymError),
}
