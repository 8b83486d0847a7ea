//! The error type of brunovsky-control.
//!
//! One `#[non_exhaustive]` enum for the whole crate. Each variant carries the
//! numbers that caused it; errors of the lower crates are wrapped with
//! `#[from]` so `?` works across layers.

/// Errors of the controllers and closed loops. Each variant names the input
/// that caused it, its value and what would be valid.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    /// A vector or matrix has the wrong size.
    #[error("{what}: expected {expected}, got {got}")]
    Shape {
        /// Which input.
        what: String,
        /// What would be valid.
        expected: String,
        /// What was given.
        got: String,
    },
    /// A scalar parameter is out of its valid range (or not finite).
    #[error("{name} = {value} is invalid: {valid}")]
    InvalidParameter {
        /// The parameter.
        name: String,
        /// Its value.
        value: f64,
        /// What would be valid.
        valid: String,
    },
    /// A requested pole is NaN or infinite.
    #[error("pole #{index} = {re} + {im}i is not finite")]
    NonFinitePole {
        /// Index of the pole in the list given.
        index: usize,
        /// Real part.
        re: f64,
        /// Imaginary part.
        im: f64,
    },
    /// A complex pole has no conjugate partner in the list, so the closed-loop
    /// polynomial would have complex coefficients and no real gain exists.
    #[error(
        "pole #{index} = {re} + {im}i has no complex-conjugate partner {re} - {im}i in the list \
         (matched within {tol:.1e}); a real gain needs conjugate-symmetric poles"
    )]
    MissingConjugate {
        /// Index of the unmatched pole.
        index: usize,
        /// Real part.
        re: f64,
        /// Imaginary part.
        im: f64,
        /// The matching tolerance used.
        tol: f64,
    },
    /// The number of poles differs from the state dimension.
    #[error("{got} poles given for a system of order {n}; give exactly {n}")]
    PoleCount {
        /// System order.
        n: usize,
        /// Number of poles given.
        got: usize,
    },
    /// The pair `(A, b)` is not controllable: the controllability matrix
    /// `C = [b, A b, …, A^(n-1) b]` has numerical rank below `n`.
    #[error(
        "(A, b) is not controllable: rank [b, Ab, ..., A^(n-1) b] = {rank} < n = {n} \
         (smallest singular value {sigma_min:e}, largest {sigma_max:e}, rank counts \
         singular values above rtol * sigma_max with rtol = {rtol:e})"
    )]
    Uncontrollable {
        /// Numerical rank of the controllability matrix.
        rank: usize,
        /// System order.
        n: usize,
        /// Smallest singular value of the controllability matrix.
        sigma_min: f64,
        /// Largest singular value of the controllability matrix.
        sigma_max: f64,
        /// Relative tolerance used for the rank decision.
        rtol: f64,
    },
    /// The singular value decomposition did not converge.
    #[error("singular value decomposition of {what} did not converge")]
    SvdNoConvergence {
        /// Which matrix.
        what: String,
    },
    /// A matrix an RMRC law inverts became singular during the run: its
    /// smallest singular value fell below the stated threshold at `(t, q)`.
    #[error(
        "{matrix} is singular at t = {t}, q = ({q0}, {q1}) rad: smallest singular value {sigma_min:e} \
         is below the threshold {threshold:e}; use DampedLeastSquares or SvdThreshold near singularities",
        q0 = q[0], q1 = q[1]
    )]
    SingularJacobian {
        /// Configuration (rad).
        q: [f64; 2],
        /// Time of the right-hand-side evaluation that met it.
        t: f64,
        /// Smallest singular value there.
        sigma_min: f64,
        /// The threshold it fell below.
        threshold: f64,
        /// Which matrix (`"J(q)"` or `"J(q) + J_d"`).
        matrix: &'static str,
    },
    /// The constant target Jacobian `J_d = J(q_d)` is singular (target on the
    /// workspace boundary), so `J_d^-1` does not exist.
    #[error(
        "J_d = J(q_d) at q_d = ({q0}, {q1}) rad is singular: smallest singular value {sigma_min:e} \
         is below {threshold:e}; pick a target strictly inside the workspace annulus",
        q0 = q_d[0], q1 = q_d[1]
    )]
    SingularTargetJacobian {
        /// The inverse-kinematics target (rad).
        q_d: [f64; 2],
        /// Smallest singular value of `J_d`.
        sigma_min: f64,
        /// The threshold.
        threshold: f64,
    },
    /// A search box for equilibria is invalid (no intervals, a non-finite
    /// bound, or an empty interval `lower > upper`).
    #[error("search box interval {index} is [{lower}, {upper}]: {reason}")]
    InvalidBox {
        /// Index of the offending interval (state order).
        index: usize,
        /// Its lower bound.
        lower: f64,
        /// Its upper bound.
        upper: f64,
        /// Why it is invalid and what would be valid.
        reason: String,
    },
    /// The vector field (or its Jacobian) of a system cannot be evaluated:
    /// it is NaN or infinite at the point.
    #[error("{what} is not finite ({value}) at x = {x:?}; the system cannot be evaluated there")]
    FieldNotEvaluable {
        /// What was evaluated.
        what: String,
        /// The value obtained.
        value: f64,
        /// The point.
        x: Vec<f64>,
    },
    /// A point given as an equilibrium is not one: `|F(x)|_inf` exceeds the tolerance.
    #[error("x = {x:?} is not an equilibrium: |F(x)|_inf = {residual:e} > {tol:e}")]
    NotAnEquilibrium {
        /// The point.
        x: Vec<f64>,
        /// `|F(x)|_inf`.
        residual: f64,
        /// The tolerance it exceeds.
        tol: f64,
    },
    /// The solution escapes to infinity in finite time (e.g. `x' = a x^2`,
    /// `a x0 > 0`, escapes at `1/(a x0)`): detected from the integrator.
    #[error(
        "finite escape time: from x0 = {x0:?} the solution leaves every bound near t = {t_escape_estimate} \
         (last finite state at t = {t_last}, |x| = {norm_last:e}; detected by {detected_by})"
    )]
    FiniteEscape {
        /// Estimated escape time.
        t_escape_estimate: f64,
        /// The initial state.
        x0: Vec<f64>,
        /// Time of the last accepted state (a lower bound of the escape time up to the
        /// integration error: the numerical solution lags the exact one).
        t_last: f64,
        /// `|x|_inf` there.
        norm_last: f64,
        /// The bound on `|x|_inf` used to declare the blow-up (infinite if none).
        bound: f64,
        /// How it was detected (the bound, or the integrator's error).
        detected_by: String,
    },
    /// A closed-loop simulation met a non-finite control or state.
    #[error("{what} is not finite at t = {t}")]
    NonFiniteSimulation {
        /// What became non-finite.
        what: String,
        /// The time.
        t: f64,
    },
    /// `--shard auto` found no scheduler's array variables in the environment.
    #[error(
        "no scheduler array variables are set (looked for {looked_for}); run inside a Slurm array job, \
         a Kubernetes Indexed Job or an AWS Batch array job, or give the shard as k/n"
    )]
    NoScheduler {
        /// The variables looked for.
        looked_for: String,
    },
    /// A scheduler's array variable is malformed or inconsistent with the others.
    #[error("{variable}={value}: {valid}")]
    SchedulerVariable {
        /// The variable (or variables).
        variable: String,
        /// Its value.
        value: String,
        /// What would be valid.
        valid: String,
    },
    /// A sweep shard file cannot be read as one (header, column line or rows).
    #[error("{source_name}: {message}")]
    ShardFile {
        /// The file (or other source) name.
        source_name: String,
        /// What is wrong.
        message: String,
    },
    /// Shard files of different sweeps (definition hash, grid size or shard count) were given to one merge.
    #[error(
        "{first} and {other} are shards of different sweeps ({first_sweep} vs {other_sweep}); \
         merge only the shards of one sweep"
    )]
    MixedSweeps {
        /// The first file.
        first: String,
        /// What the first file's header says.
        first_sweep: String,
        /// The file that differs.
        other: String,
        /// What its header says.
        other_sweep: String,
    },
    /// The shards given to a merge are not each of `0..count` exactly once.
    #[error(
        "sweep {sweep}: {count} shards expected, {}{}{}",
        if missing.is_empty() { String::new() } else { format!("missing shard(s) {}", list(missing)) },
        if missing.is_empty() || duplicated.is_empty() { "" } else { "; " },
        if duplicated.is_empty() { String::new() } else { format!("duplicated: {}", duplicated.join("; ")) }
    )]
    IncompleteShards {
        /// The sweep's definition hash.
        sweep: String,
        /// The shard count in the headers.
        count: usize,
        /// Shard indices absent from the inputs.
        missing: Vec<usize>,
        /// Each shard given more than once, as `k in FILE, FILE`.
        duplicated: Vec<String>,
    },
    /// A claims file (or one claim in it) is malformed: `path` is the file,
    /// with `:line:column` where the position is known.
    #[error("{path}: {message}")]
    Claims {
        /// The claims file (or `file:line:column`).
        path: String,
        /// What is wrong and what would be valid.
        message: String,
    },
    /// An integrator failed.
    #[error(transparent)]
    Ode(#[from] brunovsky_ode::OdeError),
    /// A plant rejected its input (e.g. an unreachable target).
    #[error(transparent)]
    Plant(#[from] brunovsky_plants::PlantError),
    /// An error of the Lie-algebra tools.
    #[error(transparent)]
    Lie(#[from] brunovsky_lie::LieError),
    /// An error of the expression engine.
    #[error(transparent)]
    Sym(#[from] brunovsky_sym::SymError),
}

/// `0, 2, 5` (the first 20, then `…`).
fn list(v: &[usize]) -> String {
    let mut s: Vec<String> = v.iter().take(20).map(|i| i.to_string()).collect();
    if v.len() > 20 {
        s.push(format!("… ({} in all)", v.len()));
    }
    s.join(", ")
}
