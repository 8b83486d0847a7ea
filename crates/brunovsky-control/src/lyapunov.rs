//! Lyapunov's indirect method: equilibria in a box, the exact Jacobian there,
//! its eigenvalues and a stability verdict.
//!
//! For a control-affine system $\dot x = f(x) + \sum_j g_j(x)\,u_j$ held at a
//! constant input $u = \bar u$ (often $\bar u = 0$), the closed field is
//! $$F(x) = f(x) + \sum_j g_j(x)\,\bar u_j .$$
//! An equilibrium $x_e$ solves $F(x_e) = 0$. With the exact Jacobian
//! $$A = \frac{\partial F}{\partial x}\Big|_{x = x_e}$$
//! (differentiated symbolically, compiled, evaluated), the linearization
//! $\dot{\bar x} = A \bar x$ decides (Khalil 2002, Theorem 4.7; the slides'
//! Theorem 3.11):
//!
//! - every $\operatorname{Re}\lambda_i(A) < 0$: $x_e$ is **exponentially stable**;
//! - some $\operatorname{Re}\lambda_i(A) > 0$: $x_e$ is **unstable**;
//! - otherwise (a real part at zero, none positive): the linearization is
//!   **inconclusive** (the higher-order terms decide).
//!
//! "At zero" is decided with a stated relative tolerance:
//! $|\operatorname{Re}\lambda| \le \mathrm{rtol}\,\|A\|_F$ (see [`DEFAULT_ZERO_RTOL`]).
//!
//! Equilibria are found by damped Newton's method on $F(x) = 0$ with the same
//! compiled exact Jacobian, from a deterministic set of starts in the box (a
//! uniform grid plus SplitMix64 points), and deduplicated with a stated
//! tolerance. A Newton point next to a pole (where $F$ or $J$ is not defined and
//! continuous on $x \pm 10^{-6}(1 + \|x\|_\infty)$, checked in interval arithmetic)
//! is not an equilibrium; each equilibrium is certified by Krawczyk's test where
//! $J$ is nonsingular; rank-deficient roots along which solutions continue are
//! reported as one [`EquilibriumFamily`] with its dimension.
//!
//! [`certify_equilibria`] finds *all* equilibria in the box with interval Newton
//! (Krawczyk) and bisection: each certified unique in its sub-box, and either "no
//! other equilibrium in the box" or the unresolved boxes listed.
//!
//! # Examples
//! The slides' pendulum with friction: equilibria $(k\pi, 0)$, hanging stable,
//! upright unstable.
//! ```
//! use brunovsky_control::{SearchBox, EquilibriumSearch, Stability, find_equilibria};
//! use brunovsky_plants::Pendulum;
//! let sys = Pendulum::default().control_affine();
//! let bx = SearchBox::new(vec![(-4.0, 4.0), (-2.0, 2.0)]).unwrap();
//! let rep = find_equilibria(&sys, &[0.0], &bx, &EquilibriumSearch::default()).unwrap();
//! assert_eq!(rep.equilibria.len(), 3); // -pi, 0, pi
//! assert_eq!(rep.equilibria[1].stability, Stability::ExponentiallyStable);
//! assert_eq!(rep.equilibria[0].stability, Stability::Unstable);
//! ```
//!
//! ## References
//! - H. K. Khalil, *Nonlinear Systems*, 3rd ed., Prentice Hall 2002, §4.3.
//! - K. J. Åström, R. M. Murray, *Feedback Systems*, §5.3 (the slides' source).

use std::collections::BTreeMap;

use brunovsky_lie::JIT_AFTER_EVALUATIONS;
use brunovsky_lie::{ControlAffine, LieError};
use brunovsky_sym::{
    Compiled, Convergence, Enclosure, Evaluate, Expr, FastProgram, Interval, IntervalProgram, LineSearch,
    Newton, NewtonStatus, NewtonSystem, NewtonWorkspace, Symbol, compile, inf_norm, jacobian,
};
use nalgebra::{DMatrix, DVector};

use crate::error::ControlError;
use crate::poles::Complex64;

/// Default relative tolerance for "a real part at zero":
/// $|\operatorname{Re}\lambda| \le 10^{-6}\,\|A\|_F$ counts as zero.
///
/// Where it comes from: eigenvalues of a diagonalizable $A$ are computed with
/// an error of order $\varepsilon\,\|A\| \approx 10^{-16}\|A\|$, but a double
/// eigenvalue in a Jordan block (e.g. $\dot x_1 = x_2$, $\dot x_2 = -x_1^3$ at
/// the origin) moves by $\sqrt{\varepsilon}\,\|A\| \approx 1.5\cdot10^{-8}\|A\|$;
/// `1e-6` clears that with a factor of about 70 and is still far below the
/// decay rates of the plants studied here (the pendulum's $b/2m = 0.25$ against
/// $\|A\|_F \approx 9.9$ is $2.5\cdot10^{-2}$).
pub const DEFAULT_ZERO_RTOL: f64 = 1e-6;

/// An axis-aligned box $[l_1, u_1] \times \dots \times [l_n, u_n]$ in state
/// space (state order of the system), each interval finite with $l_i \le u_i$.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchBox {
    bounds: Vec<(f64, f64)>,
}

impl SearchBox {
    /// A box from its intervals `(lower, upper)`, one per state.
    ///
    /// # Errors
    /// [`ControlError::InvalidBox`] when there are no intervals, a bound is
    /// not finite, or `lower > upper` (an empty interval). A degenerate
    /// interval `lower == upper` (a slice) is allowed.
    ///
    /// # Examples
    /// ```
    /// use brunovsky_control::SearchBox;
    /// assert!(SearchBox::new(vec![(-1.0, 1.0)]).is_ok());
    /// assert!(SearchBox::new(vec![(1.0, -1.0)]).is_err());
    /// assert!(SearchBox::new(vec![]).is_err());
    /// ```
    pub fn new(bounds: Vec<(f64, f64)>) -> Result<Self, ControlError> {
        if bounds.is_empty() {
            return Err(ControlError::InvalidBox {
                index: 0,
                lower: f64::NAN,
                upper: f64::NAN,
                reason: "the box has no intervals; give one (lower, upper) per state".into(),
            });
        }
        for (index, &(lower, upper)) in bounds.iter().enumerate() {
            if !lower.is_finite() || !upper.is_finite() {
                return Err(ControlError::InvalidBox {
                    index,
                    lower,
                    upper,
                    reason: "bounds must be finite".into(),
                });
            }
            if lower > upper {
                return Err(ControlError::InvalidBox {
                    index,
                    lower,
                    upper,
                    reason: "the interval is empty: lower must be <= upper".into(),
                });
            }
        }
        Ok(Self { bounds })
    }

    /// The intervals.
    pub fn bounds(&self) -> &[(f64, f64)] {
        &self.bounds
    }

    /// Dimension of the box.
    pub fn dim(&self) -> usize {
        self.bounds.len()
    }

    /// `true` when $l_i - s_i \le x_i \le u_i + s_i$ for every `i`, with the
    /// slack $s_i = 10^{-9}(1 + \max(|l_i|, |u_i|))$ so that an equilibrium
    /// exactly on a face (a box $[-\pi, \pi]$) is not lost to rounding.
    pub fn contains(&self, x: &[f64]) -> bool {
        x.len() == self.bounds.len()
            && x.iter().zip(&self.bounds).all(|(&v, &(l, u))| {
                let s = 1e-9 * (1.0 + l.abs().max(u.abs()));
                v >= l - s && v <= u + s
            })
    }
}

/// The stability verdict of Lyapunov's indirect method at an equilibrium.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stability {
    /// Every eigenvalue of $A$ has $\operatorname{Re}\lambda < -\mathrm{tol}$:
    /// exponentially stable.
    ExponentiallyStable,
    /// Some eigenvalue has $\operatorname{Re}\lambda > \mathrm{tol}$: unstable.
    Unstable,
    /// No eigenvalue has $\operatorname{Re}\lambda > \mathrm{tol}$, but some has
    /// $|\operatorname{Re}\lambda| \le \mathrm{tol}$: the linearization does not decide.
    Inconclusive,
}

/// Classifies eigenvalues: the verdict and the threshold
/// $\mathrm{tol} = \mathrm{rtol}\cdot\mathrm{scale}$ used.
///
/// # Examples
/// ```
/// use brunovsky_control::{Complex64, Stability, classify};
/// let l = [Complex64::new(-1.0, 2.0), Complex64::new(-1.0, -2.0)];
/// assert_eq!(classify(&l, 1e-6, 1.0), Stability::ExponentiallyStable);
/// let l = [Complex64::new(0.0, 3.0), Complex64::new(0.0, -3.0)];
/// assert_eq!(classify(&l, 1e-6, 3.0), Stability::Inconclusive);
/// let l = [Complex64::new(0.0, 0.0), Complex64::new(2.0, 0.0)];
/// assert_eq!(classify(&l, 1e-6, 2.0), Stability::Unstable);
/// ```
pub fn classify(eigenvalues: &[Complex64], rtol: f64, scale: f64) -> Stability {
    let tol = rtol * scale.abs();
    if eigenvalues.iter().any(|l| l.re > tol) {
        Stability::Unstable
    } else if eigenvalues.iter().all(|l| l.re < -tol) {
        Stability::ExponentiallyStable
    } else {
        Stability::Inconclusive
    }
}

/// Options of [`find_equilibria`]. Every field's default is stated.
#[derive(Debug, Clone, PartialEq)]
pub struct EquilibriumSearch {
    /// Grid starts: this many equally spaced points per dimension, endpoints
    /// included (default 9), used when `grid_per_dim^n <= max_grid_starts`.
    pub grid_per_dim: usize,
    /// Largest grid (default 20 000 starts); above it only random starts are used.
    pub max_grid_starts: usize,
    /// Additional uniformly random starts from SplitMix64 (default 64).
    pub random_starts: usize,
    /// Seed of SplitMix64 (default `0xB0A7_5EED`).
    pub seed: u64,
    /// Newton converged when $\|F(x)\|_\infty \le$ `residual_tol` (default `1e-10`).
    pub residual_tol: f64,
    /// Newton iterations per start (default 60).
    pub max_iterations: usize,
    /// Two roots are one when
    /// $\|x - y\|_\infty \le$ `dedup_tol` $\cdot (1 + \max(\|x\|_\infty, \|y\|_\infty))$ (default `1e-6`).
    pub dedup_tol: f64,
    /// Relative tolerance of a zero real part (default [`DEFAULT_ZERO_RTOL`]).
    pub zero_rtol: f64,
}

impl Default for EquilibriumSearch {
    fn default() -> Self {
        Self {
            grid_per_dim: 9,
            max_grid_starts: 20_000,
            random_starts: 64,
            seed: 0xB0A7_5EED,
            residual_tol: 1e-10,
            max_iterations: 60,
            dedup_tol: 1e-6,
            zero_rtol: DEFAULT_ZERO_RTOL,
        }
    }
}

impl EquilibriumSearch {
    fn validate(&self) -> Result<(), ControlError> {
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ControlError::InvalidParameter {
                    name: name.into(),
                    value: v,
                    valid: "finite and > 0".into(),
                })
            }
        };
        pos("residual_tol", self.residual_tol)?;
        pos("dedup_tol", self.dedup_tol)?;
        pos("zero_rtol", self.zero_rtol)?;
        if self.max_iterations == 0 {
            return Err(ControlError::InvalidParameter {
                name: "max_iterations".into(),
                value: 0.0,
                valid: ">= 1".into(),
            });
        }
        Ok(())
    }
}

/// The linearization at one equilibrium.
#[derive(Debug, Clone, PartialEq)]
pub struct Equilibrium {
    /// The point $x_e$ (state order).
    pub x: Vec<f64>,
    /// $\|F(x_e)\|_\infty$.
    pub residual: f64,
    /// The exact Jacobian $A = \partial F/\partial x$ at $x_e$.
    pub jacobian: DMatrix<f64>,
    /// Eigenvalues of $A$ (nalgebra's real Schur form), sorted by real part, then imaginary part.
    pub eigenvalues: Vec<Complex64>,
    /// $\max_i \operatorname{Re}\lambda_i$.
    pub max_real_part: f64,
    /// The threshold $\mathrm{tol} = \mathrm{rtol}\,\|A\|_F$ for a zero real part.
    pub zero_tol: f64,
    /// The verdict.
    pub stability: Stability,
    /// How many Newton starts converged to this point (0 when classified directly).
    pub hits: usize,
    /// A box around `x` on which Krawczyk's test proved exactly one equilibrium (`None` when
    /// the test did not succeed, e.g. at a singular Jacobian, or when classified directly).
    pub certified_in: Option<Vec<(f64, f64)>>,
}

/// The result of [`find_equilibria`].
#[derive(Debug, Clone, PartialEq)]
pub struct EquilibriumReport {
    /// The constant input $\bar u$.
    pub input: Vec<f64>,
    /// The box searched.
    pub search_box: SearchBox,
    /// The distinct equilibria inside the box, sorted lexicographically.
    pub equilibria: Vec<Equilibrium>,
    /// Number of Newton starts (grid + random).
    pub starts: usize,
    /// Of which: grid starts.
    pub grid_starts: usize,
    /// Starts that converged (inside or outside the box).
    pub converged: usize,
    /// Converged roots outside the box (discarded).
    pub outside_box: usize,
    /// Starts where $F$ was not finite (skipped).
    pub non_finite_starts: usize,
    /// Converged Newton points rejected because $F$ or its Jacobian is not defined and
    /// continuous on the box $x \pm \rho$, $\rho$ = [`POLE_RADIUS`] $(1 + \|x\|_\infty)$ (a pole
    /// or a domain boundary next to them: not equilibria; issue 14, the maglev case).
    pub rejected_near_poles: Vec<Vec<f64>>,
    /// Continua of equilibria: roots whose Jacobian is rank deficient along directions of
    /// solutions, grouped (their members are not in `equilibria`).
    pub families: Vec<EquilibriumFamily>,
    /// The options used.
    pub options: EquilibriumSearch,
}

/// Radius (relative to $1 + \|x\|_\infty$) of the neighbourhood on which $F$ and its Jacobian must be
/// defined and continuous (checked in interval arithmetic) for a Newton root to be an
/// equilibrium, and on which Krawczyk's test certifies it.
pub const POLE_RADIUS: f64 = 1e-6;

/// A continuum of equilibria found by the search: a manifold of `dimension` through the
/// `members` (Newton roots on it), detected where $J$ is rank deficient and moving along a null
/// direction of $J$ by [`FAMILY_STEP`] $(1 + \|x\|)$ and correcting orthogonally to the null
/// space returns an equilibrium. Members are joined into one family when the straight segment
/// between them holds equilibria at 3 interior points (residual $\le$ `residual_tol`), so a
/// curved family may be reported as several.
#[derive(Debug, Clone, PartialEq)]
pub struct EquilibriumFamily {
    /// The dimension of the family (the number of null directions of $J$ along which solutions
    /// continue).
    pub dimension: usize,
    /// The rank of $J$ at the first member.
    pub jacobian_rank: usize,
    /// Newton roots on the family, as found.
    pub members: Vec<Vec<f64>>,
    /// Orthonormal null directions of $J$ at the first member (the family's tangent space).
    pub tangent: Vec<Vec<f64>>,
    /// The smallest box holding the members.
    pub hull: Vec<(f64, f64)>,
}

/// The step along a null direction used to detect a continuum (relative to $1 + \|x\|_\infty$).
pub const FAMILY_STEP: f64 = 1e-2;

/// The closed field $F(x) = f(x) + \sum_j g_j(x)\bar u_j$ and its exact Jacobian,
/// compiled over `(x, u, params)` with the parameter values fixed.
#[derive(Debug, Clone)]
pub(crate) struct CompiledField {
    n: usize,
    m: usize,
    /// outputs: F (n entries), then J row-major (n*n)
    fj: TieredProgram,
    /// outputs: F (n entries)
    f: TieredProgram,
    args: Vec<f64>,
    ws_fj: Vec<f64>,
    ws_f: Vec<f64>,
    out: Vec<f64>,
}

/// A compiled program evaluated on the interpreter for its first [`JIT_AFTER_EVALUATIONS`] calls
/// and as native code ([`FastProgram`]) after, as brunovsky-lie's numeric functions are: a
/// Newton search of a few dozen steps pays no compile time, a simulation of the plant or a long
/// search runs native. Both backends compute the same operations (bit-identical results) with
/// the same workspace length.
#[derive(Debug, Clone)]
struct TieredProgram {
    tier: Tier,
    evaluations: usize,
}

#[derive(Debug, Clone)]
enum Tier {
    Interpreted(Compiled),
    Fast(FastProgram),
}

impl TieredProgram {
    fn new(prog: Compiled) -> Self {
        Self {
            tier: Tier::Interpreted(prog),
            evaluations: 0,
        }
    }

    fn workspace_len(&self) -> usize {
        match &self.tier {
            Tier::Interpreted(c) => c.workspace_len(),
            Tier::Fast(f) => f.scratch_len(),
        }
    }

    fn eval(&mut self, inputs: &[f64], ws: &mut [f64], out: &mut [f64]) {
        self.evaluations += 1;
        if self.evaluations == JIT_AFTER_EVALUATIONS
            && let Tier::Interpreted(c) = &self.tier
        {
            self.tier = Tier::Fast(FastProgram::new(c.clone()));
        }
        match &self.tier {
            Tier::Interpreted(c) => c.eval(inputs, ws, out),
            Tier::Fast(f) => f.eval(inputs, ws, out),
        }
    }
}

/// Bound parameter values of `sys` in the order of `sys.params()`, or the typed error.
pub(crate) fn bound_params(sys: &ControlAffine, what: &str) -> Result<(Vec<Symbol>, Vec<f64>), ControlError> {
    let mut names = vec![];
    let mut values = vec![];
    let mut missing = vec![];
    for (p, v) in sys.params() {
        match v {
            Some(v) => {
                names.push(p.clone());
                values.push(*v);
            }
            None => missing.push(p.name().to_string()),
        }
    }
    if missing.is_empty() {
        Ok((names, values))
    } else {
        Err(ControlError::Lie(LieError::UnboundParameters {
            names: missing,
            what: what.into(),
        }))
    }
}

/// The pieces both compiled forms of $F$ are built from: $F(x, u) = f(x) + \sum_j g_j(x) u_j$,
/// $F$ followed by the rows of $\partial F / \partial x$, and the program inputs
/// `states ++ inputs ++ params`.
fn field_program_parts(sys: &ControlAffine, params: Vec<Symbol>) -> (Vec<Expr>, Vec<Expr>, Vec<Symbol>) {
    let field: Vec<Expr> = (0..sys.n())
        .map(|i| {
            let mut e = sys.f()[i].clone();
            for (j, gj) in sys.g().iter().enumerate() {
                e = e + &gj[i] * Expr::symbol(&sys.inputs()[j]);
            }
            e
        })
        .collect();
    let jac = jacobian(&field, sys.states());
    let mut all = field.clone();
    all.extend(jac.into_iter().flatten());
    let mut inputs: Vec<Symbol> = sys.states().to_vec();
    inputs.extend(sys.inputs().iter().cloned());
    inputs.extend(params);
    (field, all, inputs)
}

impl CompiledField {
    /// Compiles $F(x, u)$ and $\partial F/\partial x$ of `sys`.
    pub(crate) fn new(sys: &ControlAffine, what: &str) -> Result<Self, ControlError> {
        let n = sys.n();
        let m = sys.m();
        let (pnames, pvalues) = bound_params(sys, what)?;
        let (field, all, inputs) = field_program_parts(sys, pnames);
        let fj = TieredProgram::new(compile(&all, &inputs)?);
        let f = TieredProgram::new(compile(&field, &inputs)?);
        let mut args = vec![0.0; n + m];
        args.extend(pvalues);
        let ws_fj = vec![0.0; fj.workspace_len()];
        let ws_f = vec![0.0; f.workspace_len()];
        Ok(Self {
            n,
            m,
            fj,
            f,
            args,
            ws_fj,
            ws_f,
            out: vec![0.0; n + n * n],
        })
    }

    /// Sets the constant input.
    pub(crate) fn set_input(&mut self, u: &[f64]) {
        self.args[self.n..self.n + self.m].copy_from_slice(u);
    }

    /// $F(x)$ into `out` (no allocation).
    pub(crate) fn eval_f(&mut self, x: &[f64], out: &mut [f64]) {
        self.args[..self.n].copy_from_slice(x);
        self.f.eval(&self.args, &mut self.ws_f, out);
    }

    /// $F(x)$ and $J(x)$ (row-major) into the internal buffer; returns it.
    pub(crate) fn eval_fj(&mut self, x: &[f64]) -> &[f64] {
        self.args[..self.n].copy_from_slice(x);
        self.fj.eval(&self.args, &mut self.ws_fj, &mut self.out);
        &self.out
    }
}

/// The search box has one interval per state and `u` one value per input (finite).
fn check_box_and_input(sys: &ControlAffine, search_box: &SearchBox, u: &[f64]) -> Result<(), ControlError> {
    let n = sys.n();
    if search_box.dim() != n {
        return Err(ControlError::Shape {
            what: "search box".into(),
            expected: format!("{n} intervals (one per state of `{}`)", sys.name()),
            got: format!("{}", search_box.dim()),
        });
    }
    check_input(sys, u)
}

fn check_input(sys: &ControlAffine, u: &[f64]) -> Result<(), ControlError> {
    if u.len() != sys.m() {
        return Err(ControlError::Shape {
            what: "constant input u".into(),
            expected: format!("{} entries (one per input of `{}`)", sys.m(), sys.name()),
            got: format!("{}", u.len()),
        });
    }
    if let Some((i, v)) = u.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(ControlError::InvalidParameter {
            name: format!("u[{i}]"),
            value: *v,
            valid: "a finite constant input".into(),
        });
    }
    Ok(())
}

/// The Jacobian, its eigenvalues and the verdict at `x` from a buffer `[F, J]`.
fn linearization(n: usize, x: &[f64], fj: &[f64], rtol: f64) -> Result<Equilibrium, ControlError> {
    let residual = inf_norm(&fj[..n]);
    let jac = DMatrix::from_row_slice(n, n, &fj[n..n + n * n]);
    if let Some((k, v)) = jac.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        // column-major index k
        return Err(ControlError::FieldNotEvaluable {
            what: format!("the Jacobian entry dF{}/dx{}", k % n + 1, k / n + 1),
            value: *v,
            x: x.to_vec(),
        });
    }
    let mut eigenvalues: Vec<Complex64> = jac.complex_eigenvalues().iter().copied().collect();
    eigenvalues.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    let scale = jac.norm();
    let stability = classify(&eigenvalues, rtol, scale);
    let max_real_part = eigenvalues.iter().fold(f64::NEG_INFINITY, |a, l| a.max(l.re));
    Ok(Equilibrium {
        x: x.to_vec(),
        residual,
        jacobian: jac,
        eigenvalues,
        max_real_part,
        zero_tol: rtol * scale,
        stability,
        hits: 0,
        certified_in: None,
    })
}

/// Lyapunov's indirect method at a given point `x_e` with constant input `u`:
/// the exact Jacobian $A = \partial F/\partial x(x_e)$, its eigenvalues and the verdict.
///
/// `residual_tol` is the largest $\|F(x_e)\|_\infty$ accepted as an equilibrium.
///
/// # Errors
/// [`ControlError::Shape`] for wrong lengths; [`ControlError::NotAnEquilibrium`]
/// when $\|F(x_e)\|_\infty >$ `residual_tol`; [`ControlError::FieldNotEvaluable`]
/// when $F$ or $A$ is not finite at `x_e`; parameter errors (every parameter must be bound).
///
/// # Examples
/// ```
/// use brunovsky_control::{Stability, linearize_at};
/// use brunovsky_plants::Pendulum;
/// let sys = Pendulum::default().control_affine();
/// let eq = linearize_at(&sys, &[std::f64::consts::PI, 0.0], &[0.0], 1e-10, 1e-6).unwrap();
/// assert_eq!(eq.stability, Stability::Unstable);
/// ```
pub fn linearize_at(
    sys: &ControlAffine,
    x_e: &[f64],
    u: &[f64],
    residual_tol: f64,
    zero_rtol: f64,
) -> Result<Equilibrium, ControlError> {
    if x_e.len() != sys.n() {
        return Err(ControlError::Shape {
            what: "equilibrium x_e".into(),
            expected: format!("{} entries (one per state of `{}`)", sys.n(), sys.name()),
            got: format!("{}", x_e.len()),
        });
    }
    check_input(sys, u)?;
    let mut field = CompiledField::new(sys, "Lyapunov's indirect method")?;
    field.set_input(u);
    let n = sys.n();
    let fj = field.eval_fj(x_e).to_vec();
    if let Some((i, v)) = fj[..n].iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(ControlError::FieldNotEvaluable {
            what: format!("F{}", i + 1),
            value: *v,
            x: x_e.to_vec(),
        });
    }
    let eq = linearization(n, x_e, &fj, zero_rtol)?;
    if eq.residual > residual_tol {
        return Err(ControlError::NotAnEquilibrium {
            x: x_e.to_vec(),
            residual: eq.residual,
            tol: residual_tol,
        });
    }
    Ok(eq)
}

/// Finds the equilibria of $F(x) = f(x) + g(x)\bar u$ in `search_box` by damped
/// Newton's method from deterministic starts, and classifies each one
/// (module docs).
///
/// Newton: $x \leftarrow x - s\,\Delta$ with $J(x)\Delta = F(x)$ (LU; least
/// squares by SVD when $J$ is singular), $s = 1, \tfrac12, \dots$ until
/// $\|F\|_\infty$ decreases. A root is kept when it lies in the box (with the
/// slack of [`SearchBox::contains`]). Roots where $J$ is singular converge only
/// linearly and are located to about `residual_tol^(1/multiplicity)`.
///
/// # Errors
/// [`ControlError::Shape`] when the box or `u` has the wrong dimension;
/// [`ControlError::InvalidParameter`] for invalid options or a non-finite input;
/// [`ControlError::FieldNotEvaluable`] when $F$ is not finite at *every* start
/// (the system cannot be evaluated in the box) or the Jacobian is not finite at
/// a root; parameter/compilation errors when `sys` has symbolic parameters.
pub fn find_equilibria(
    sys: &ControlAffine,
    u: &[f64],
    search_box: &SearchBox,
    opts: &EquilibriumSearch,
) -> Result<EquilibriumReport, ControlError> {
    let n = sys.n();
    check_box_and_input(sys, search_box, u)?;
    opts.validate()?;
    let mut field = CompiledField::new(sys, "finding equilibria")?;
    field.set_input(u);

    let starts = starting_points(search_box, opts);
    if starts.is_empty() {
        return Err(ControlError::InvalidParameter {
            name: "random_starts".into(),
            value: 0.0,
            valid: format!(
                ">= 1 when the grid ({} per dimension in {n} dimensions) exceeds max_grid_starts = {}",
                opts.grid_per_dim, opts.max_grid_starts
            ),
        });
    }
    let grid_starts = starts.len() - opts.random_starts;
    let mut roots: Vec<(Vec<f64>, f64, usize)> = vec![];
    let mut converged = 0;
    let mut outside_box = 0;
    let mut non_finite_starts = 0;
    let mut first_bad: Option<(Vec<f64>, f64)> = None;
    let widths: Vec<f64> = search_box
        .bounds()
        .iter()
        .map(|(l, u)| (u - l).max(1.0))
        .collect();
    let mut ws = NewtonWorkspace::new(n);
    for x0 in &starts {
        match newton(&mut field, x0, opts, search_box, &widths, &mut ws) {
            NewtonOutcome::Converged(x, r) => {
                converged += 1;
                if !search_box.contains(&x) {
                    outside_box += 1;
                    continue;
                }
                let scale = |a: &[f64], b: &[f64]| 1.0 + inf_norm(a).max(inf_norm(b));
                match roots.iter_mut().find(|(y, _, _)| {
                    let d = x
                        .iter()
                        .zip(y.iter())
                        .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
                    d <= opts.dedup_tol * scale(&x, y)
                }) {
                    Some(entry) => {
                        entry.2 += 1;
                        if r < entry.1 {
                            entry.0 = x;
                            entry.1 = r;
                        }
                    }
                    None => roots.push((x, r, 1)),
                }
            }
            NewtonOutcome::NonFiniteStart(v) => {
                non_finite_starts += 1;
                if first_bad.is_none() {
                    first_bad = Some((x0.clone(), v));
                }
            }
            NewtonOutcome::Failed => {}
        }
    }
    if non_finite_starts == starts.len() {
        let (x, value) = first_bad.unwrap_or((vec![], f64::NAN));
        return Err(ControlError::FieldNotEvaluable {
            what: format!(
                "F of `{}` at every one of the {} starts in the box",
                sys.name(),
                starts.len()
            ),
            value,
            x,
        });
    }
    roots.sort_by(|a, b| {
        a.0.iter()
            .zip(&b.0)
            .map(|(p, q)| p.total_cmp(q))
            .find(|o| o.is_ne())
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let mut ifield = IntervalField::new(sys, u, "finding equilibria")?;
    let mut equilibria = vec![];
    let mut rejected_near_poles = vec![];
    let mut families: Vec<EquilibriumFamily> = vec![];
    for (x, _, hits) in roots {
        let rho = POLE_RADIUS * (1.0 + inf_norm(&x));
        let nbhd: Vec<Interval> = x
            .iter()
            .map(|&v| Interval::point(v - rho).hull(&Interval::point(v + rho)))
            .collect();
        if !ifield.continuous_on(&nbhd) {
            rejected_near_poles.push(x);
            continue;
        }
        let fj = field.eval_fj(&x).to_vec();
        let mut eq = linearization(n, &x, &fj, opts.zero_rtol)?;
        eq.hits = hits;
        if let Krawczyk::Unique(_) = krawczyk(&mut ifield, &nbhd) {
            eq.certified_in = Some(nbhd.iter().map(|iv| (iv.lo(), iv.hi())).collect());
        } else if let Some((rank, tangent)) = continuum_at(&mut field, &eq, opts) {
            let joined = families.iter_mut().find(|fam| {
                fam.dimension == tangent.len()
                    && on_segment(&mut field, &fam.members[0], &x, opts.residual_tol)
            });
            match joined {
                Some(fam) => {
                    for (h, v) in fam.hull.iter_mut().zip(&x) {
                        *h = (h.0.min(*v), h.1.max(*v));
                    }
                    fam.members.push(x);
                }
                None => families.push(EquilibriumFamily {
                    dimension: tangent.len(),
                    jacobian_rank: rank,
                    hull: x.iter().map(|&v| (v, v)).collect(),
                    members: vec![x],
                    tangent,
                }),
            }
            continue;
        }
        equilibria.push(eq);
    }
    Ok(EquilibriumReport {
        input: u.to_vec(),
        search_box: search_box.clone(),
        equilibria,
        starts: starts.len(),
        grid_starts,
        converged,
        outside_box,
        non_finite_starts,
        rejected_near_poles,
        families,
        options: opts.clone(),
    })
}

/// The grid (when small enough) followed by the random starts.
fn starting_points(bx: &SearchBox, opts: &EquilibriumSearch) -> Vec<Vec<f64>> {
    let n = bx.dim();
    let k = opts.grid_per_dim;
    let mut pts = vec![];
    let total = (k as u128).checked_pow(n as u32).unwrap_or(u128::MAX);
    if k > 0 && total <= opts.max_grid_starts as u128 {
        let total = total as usize;
        for idx in 0..total {
            let mut rem = idx;
            let p: Vec<f64> = bx
                .bounds()
                .iter()
                .map(|&(l, u)| {
                    let i = rem % k;
                    rem /= k;
                    if k == 1 {
                        0.5 * (l + u)
                    } else {
                        l + (u - l) * i as f64 / (k - 1) as f64
                    }
                })
                .collect();
            pts.push(p);
        }
    }
    let mut rng = brunovsky_sym::zero::SplitMix64::new(opts.seed);
    for _ in 0..opts.random_starts {
        pts.push(bx.bounds().iter().map(|&(l, u)| rng.uniform(l, u)).collect());
    }
    pts
}

enum NewtonOutcome {
    Converged(Vec<f64>, f64),
    NonFiniteStart(f64),
    Failed,
}

/// $F$ and $J$ of the equilibrium search for [`brunovsky_sym::Newton`]: iterates more than 10
/// box widths outside the box are refused (divergence), and a singular $J$ takes the least-squares
/// step (SVD, singular values below $10^{-13}\sigma_{\max}$ dropped).
struct EquilibriumSystem<'a> {
    field: &'a mut CompiledField,
    bx: &'a SearchBox,
    widths: &'a [f64],
    /// The start's $F$ comes from the $F$-and-$J$ program (as the first Jacobian will).
    start: bool,
}

impl NewtonSystem for EquilibriumSystem<'_> {
    fn residual(&mut self, x: &[f64], f: &mut [f64]) {
        if std::mem::take(&mut self.start) {
            let n = f.len();
            f.copy_from_slice(&self.field.eval_fj(x)[..n]);
        } else {
            self.field.eval_f(x, f);
        }
    }

    fn jacobian(&mut self, x: &[f64], f: &mut [f64], j: &mut [f64]) {
        let n = f.len();
        let fj = self.field.eval_fj(x);
        f.copy_from_slice(&fj[..n]);
        j.copy_from_slice(&fj[n..]);
    }

    fn admissible(&mut self, x: &[f64]) -> bool {
        !x.iter()
            .zip(self.bx.bounds())
            .zip(self.widths)
            .any(|((&v, &(l, u)), w)| v < l - 10.0 * w || v > u + 10.0 * w)
    }

    fn singular_step(&mut self, j: &[f64], f: &[f64], step: &mut [f64]) -> bool {
        let n = f.len();
        let svd = DMatrix::<f64>::from_row_slice(n, n, j).svd(true, true);
        let smax = svd.singular_values.max();
        match svd
            .solve(&DVector::from_column_slice(f), 1e-13 * smax)
            .ok()
            .filter(|d| d.iter().all(|v| v.is_finite()))
        {
            Some(d) => {
                step.copy_from_slice(d.as_slice());
                true
            }
            None => false,
        }
    }
}

/// Damped Newton from `x0` ([`find_equilibria`]'s rules): converged when $\|F\|_\infty \le$
/// `residual_tol` and the step is at the rounding level $10^{-14}(1 + \|x\|_\infty)$, or when
/// the iteration stops (no decrease, iteration cap, singular $J$ without a least-squares step)
/// with the residual already below `residual_tol`; halving line search that accepts an equal
/// residual once below `residual_tol`; a non-finite $J$ or leaving the box by 10 widths fails.
fn newton(
    field: &mut CompiledField,
    x0: &[f64],
    opts: &EquilibriumSearch,
    bx: &SearchBox,
    widths: &[f64],
    ws: &mut NewtonWorkspace,
) -> NewtonOutcome {
    let newton = Newton {
        tol: opts.residual_tol,
        max_iterations: opts.max_iterations,
        line_search: LineSearch::Halving {
            max_trials: 30,
            accept_equal_at_tol: true,
        },
        convergence: Convergence::ResidualAndStep { step_rtol: 1e-14 },
        stall_step_rtol: None,
        accept_at_floor: true,
        require_finite_jacobian: true,
    };
    let mut sys = EquilibriumSystem {
        field,
        bx,
        widths,
        start: true,
    };
    let mut x = x0.to_vec();
    // the options were validated by `find_equilibria` (residual_tol finite and > 0, max_iterations >= 1)
    let Ok(rep) = newton.solve(&mut sys, &mut x, ws) else {
        return NewtonOutcome::Failed;
    };
    match rep.status {
        NewtonStatus::Converged => NewtonOutcome::Converged(x, rep.residual),
        NewtonStatus::NonFinite if rep.iterations == 0 => NewtonOutcome::NonFiniteStart(
            ws.residual()
                .iter()
                .copied()
                .find(|v| !v.is_finite())
                .unwrap_or(f64::NAN),
        ),
        _ => NewtonOutcome::Failed,
    }
}

/// How many equilibria of a report have each verdict, keyed by
/// `"exponentially stable"`, `"unstable"`, `"inconclusive"` (absent keys: none).
pub fn verdict_counts(report: &EquilibriumReport) -> BTreeMap<&'static str, usize> {
    let mut m = BTreeMap::new();
    for e in &report.equilibria {
        let k = match e.stability {
            Stability::ExponentiallyStable => "exponentially stable",
            Stability::Unstable => "unstable",
            Stability::Inconclusive => "inconclusive",
        };
        *m.entry(k).or_insert(0) += 1;
    }
    m
}

// ------------------------------------------------------------------------------------------------
// Certified equilibria: interval Newton (Krawczyk) with bisection
// ------------------------------------------------------------------------------------------------

/// The closed field $F$ and its Jacobian as an interval program over the states, with the input
/// and the parameters fixed to point intervals.
#[derive(Debug, Clone)]
struct IntervalField {
    n: usize,
    prog: IntervalProgram,
    fixed: Vec<Interval>,
    ws: Vec<Enclosure>,
    full: Vec<Interval>,
}

impl IntervalField {
    fn new(sys: &ControlAffine, u: &[f64], what: &str) -> Result<Self, ControlError> {
        let n = sys.n();
        let (pnames, pvalues) = bound_params(sys, what)?;
        let (_, all, inputs) = field_program_parts(sys, pnames);
        let prog = IntervalProgram::new(&all, &inputs)?;
        let fixed: Vec<Interval> = u.iter().chain(&pvalues).map(|&v| Interval::point(v)).collect();
        let mut full = vec![Interval::point(0.0); n];
        full.extend(fixed.iter().copied());
        Ok(Self {
            n,
            prog,
            fixed,
            ws: vec![],
            full,
        })
    }

    /// Enclosures of `F` (n) and `J` (n*n, row-major) over the box `x`.
    fn eval(&mut self, x: &[Interval]) -> Vec<Enclosure> {
        debug_assert_eq!(self.full.len(), self.n + self.fixed.len());
        self.full[..self.n].copy_from_slice(x);
        self.prog.eval(&self.full)
    }

    /// `true` when $F$ and $J$ are defined, continuous and bounded on the box.
    fn continuous_on(&mut self, x: &[Interval]) -> bool {
        self.full[..self.n].copy_from_slice(x);
        self.prog.eval_into(&self.full, &mut self.ws);
        self.ws.iter().all(|e| e.continuous)
    }
}

/// One step of Krawczyk's method on a box.
enum Krawczyk {
    /// $K(X) \subset \operatorname{int} X$: exactly one zero of $F$ in $X$, and it lies in $K$.
    Unique(Vec<Interval>),
    /// No zero of $F$ in $X$ ($0 \notin F_i(X)$ for some $i$, or $K(X) \cap X = \emptyset$).
    NoZero,
    /// Undecided; the zeros in $X$ lie in the box given (`K ∩ X`, or `X` itself).
    Unknown(Vec<Interval>),
}

/// Krawczyk's operator (Krawczyk 1969; Moore, Kearfott, Cloud 2009, §8.2):
/// $$K(X) = c - Y F(c) + (I - Y J(X))(X - c),\quad c = \operatorname{mid} X,\ Y \approx J(c)^{-1}.$$
/// Every zero of $F$ in $X$ lies in $K(X)$; if $K(X) \subset \operatorname{int} X$ there is
/// exactly one (it needs $F$ continuously differentiable on $X$: the enclosure's flag).
fn krawczyk(field: &mut IntervalField, x: &[Interval]) -> Krawczyk {
    let n = field.n;
    let fx = field.eval(x);
    if fx[..n].iter().any(|e| !e.value.contains_zero()) {
        // the enclosure holds every value where F is defined; points where F is undefined are
        // not equilibria, so no zero in X
        return Krawczyk::NoZero;
    }
    if !fx.iter().all(|e| e.continuous) {
        return Krawczyk::Unknown(x.to_vec());
    }
    let c: Vec<Interval> = x.iter().map(|iv| Interval::point(iv.mid())).collect();
    let fc = field.eval(&c);
    if !fc.iter().all(|e| e.continuous) {
        return Krawczyk::Unknown(x.to_vec());
    }
    let jm = DMatrix::from_fn(n, n, |i, j| fc[n + i * n + j].value.mid());
    let Some(y) = jm.try_inverse().filter(|y| y.iter().all(|v| v.is_finite())) else {
        return Krawczyk::Unknown(x.to_vec());
    };
    let mut k = Vec::with_capacity(n);
    for i in 0..n {
        // c_i - sum_j Y_ij F_j(c)
        let mut acc = c[i];
        for j in 0..n {
            acc = acc.sub(fc[j].value.scale(y[(i, j)]));
        }
        // + sum_j (delta_ij - sum_l Y_il J_lj(X)) (X_j - c_j)
        for j in 0..n {
            let mut m = Interval::point(if i == j { 1.0 } else { 0.0 });
            for l in 0..n {
                m = m.sub(fx[n + l * n + j].value.scale(y[(i, l)]));
            }
            acc = acc.add(m.mul(x[j].sub(c[j])));
        }
        k.push(acc);
    }
    if k.iter().zip(x).all(|(ki, xi)| ki.interior_of(xi)) {
        return Krawczyk::Unique(k);
    }
    let mut meet = Vec::with_capacity(n);
    for (ki, xi) in k.iter().zip(x) {
        match ki.intersect(xi) {
            Some(m) => meet.push(m),
            None => return Krawczyk::NoZero,
        }
    }
    Krawczyk::Unknown(meet)
}

/// Limits of [`certify_equilibria`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CertifyOptions {
    /// Boxes narrower than `min_width` times the box's scale ($1 + \max_i |b_i|$) in every
    /// coordinate are not bisected further and are reported unresolved (> 0).
    pub min_width: f64,
    /// Most boxes examined (Krawczyk steps); the boxes still queued are reported unresolved.
    pub max_boxes: usize,
    /// Each box is inflated by this fraction of its widths before the Krawczyk test, so that a
    /// zero on a face shared by two boxes is certified (in [0, 0.5)).
    pub inflation: f64,
    /// A box on which $F$ or $J$ may be undefined (a pole, a domain boundary) is not bisected
    /// below `pole_width` times the box's scale (>= `min_width`): it is reported
    /// [`Unresolved::Undefined`], so that a surface of poles does not spend the budget.
    pub pole_width: f64,
}

impl Default for CertifyOptions {
    fn default() -> Self {
        Self {
            min_width: 1e-7,
            max_boxes: 50_000,
            inflation: 0.01,
            pole_width: 1e-3,
        }
    }
}

/// An equilibrium certified by Krawczyk's method.
#[derive(Debug, Clone, PartialEq)]
pub struct CertifiedEquilibrium {
    /// A tight box that contains the equilibrium (the last Krawczyk image), state order.
    pub enclosure: Vec<(f64, f64)>,
    /// A box on which it is the only equilibrium (the box the test succeeded on).
    pub unique_in: Vec<(f64, f64)>,
    /// The midpoint of `enclosure`.
    pub x: Vec<f64>,
}

/// Why a box is left unresolved by [`certify_equilibria`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unresolved {
    /// $F$ or its Jacobian may be undefined somewhere in the box (a pole, a domain boundary).
    Undefined,
    /// Neither excluded nor certified at the minimum width (a singular Jacobian: a multiple
    /// equilibrium or a continuum).
    Indeterminate,
    /// The budget ran out before the box was examined.
    Budget,
    /// A certified equilibrium whose enclosure straddles the search box's boundary.
    OnBoundary,
}

/// A box of [`CertifiedEquilibria::unresolved`].
#[derive(Debug, Clone, PartialEq)]
pub struct UnresolvedBox {
    /// `[lo, hi]` per state.
    pub bounds: Vec<(f64, f64)>,
    /// Why it is unresolved.
    pub why: Unresolved,
}

/// The result of [`certify_equilibria`]: every equilibrium in the box certified unique in its
/// sub-box, and the boxes that could not be decided. When `unresolved` is empty the list is
/// complete: *no other equilibrium lies in the box*.
#[derive(Debug, Clone, PartialEq)]
pub struct CertifiedEquilibria {
    /// The box searched.
    pub search_box: SearchBox,
    /// The certified equilibria, sorted lexicographically by `x`.
    pub equilibria: Vec<CertifiedEquilibrium>,
    /// Undecided boxes (at most [`MAX_UNRESOLVED_LISTED`] listed; `unresolved_count` counts all).
    pub unresolved: Vec<UnresolvedBox>,
    /// Number of undecided boxes.
    pub unresolved_count: usize,
    /// Boxes examined.
    pub boxes_examined: usize,
    /// The options used.
    pub options: CertifyOptions,
}

impl CertifiedEquilibria {
    /// `true` when every part of the box was decided: the equilibria listed are all there are.
    pub fn complete(&self) -> bool {
        self.unresolved_count == 0
    }
}

/// At most this many unresolved boxes are listed.
pub const MAX_UNRESOLVED_LISTED: usize = 32;

/// All equilibria of $F(x) = f(x) + g(x)\bar u$ in `search_box`, certified (module docs):
/// boxes are taken from a stack; a box where some $0 \notin F_i(X)$ holds no equilibrium
/// (points where $F$ is undefined are never equilibria); on a box where $F$ and $J$ are
/// defined and continuous, Krawczyk's test on the box inflated by `inflation` either proves a
/// unique equilibrium there, proves there is none, or contracts the box; otherwise the box is
/// bisected along its widest coordinate relative to the search box, until every width is at
/// most `min_width` (or `pole_width` where $F$ may be undefined) times the box's scale.
///
/// # Errors
/// [`ControlError::Shape`] for a box or input of the wrong dimension;
/// [`ControlError::InvalidParameter`] for invalid options or a non-finite input; parameter
/// errors when `sys` has symbolic parameters.
///
/// # Examples
/// ```
/// use brunovsky_control::{CertifyOptions, SearchBox, certify_equilibria};
/// use brunovsky_plants::Pendulum;
/// let sys = Pendulum::default().control_affine();
/// let bx = SearchBox::new(vec![(-10.0, 10.0), (-2.0, 2.0)]).unwrap();
/// let c = certify_equilibria(&sys, &[0.0], &bx, &CertifyOptions::default()).unwrap();
/// assert_eq!(c.equilibria.len(), 7); // k pi, k = -3..3
/// assert!(c.complete());
/// ```
pub fn certify_equilibria(
    sys: &ControlAffine,
    u: &[f64],
    search_box: &SearchBox,
    opts: &CertifyOptions,
) -> Result<CertifiedEquilibria, ControlError> {
    let n = sys.n();
    check_box_and_input(sys, search_box, u)?;
    if !(opts.min_width > 0.0 && opts.min_width.is_finite()) {
        return Err(ControlError::InvalidParameter {
            name: "min_width".into(),
            value: opts.min_width,
            valid: "finite and > 0".into(),
        });
    }
    if !(opts.pole_width >= opts.min_width && opts.pole_width.is_finite()) {
        return Err(ControlError::InvalidParameter {
            name: "pole_width".into(),
            value: opts.pole_width,
            valid: format!("finite and >= min_width = {}", opts.min_width),
        });
    }
    if !(0.0..0.5).contains(&opts.inflation) {
        return Err(ControlError::InvalidParameter {
            name: "inflation".into(),
            value: opts.inflation,
            valid: "in [0, 0.5)".into(),
        });
    }
    if opts.max_boxes == 0 {
        return Err(ControlError::InvalidParameter {
            name: "max_boxes".into(),
            value: 0.0,
            valid: ">= 1".into(),
        });
    }
    let mut field = IntervalField::new(sys, u, "certifying equilibria")?;
    let outer: Vec<Interval> = search_box
        .bounds()
        .iter()
        .map(|&(l, h)| Interval::point(l).hull(&Interval::point(h)))
        .collect();
    let scale = 1.0
        + search_box
            .bounds()
            .iter()
            .fold(0.0f64, |a, &(l, h)| a.max(l.abs()).max(h.abs()));
    let min_w = opts.min_width * scale;
    let pole_w = opts.pole_width * scale;
    let mut stack = vec![outer.clone()];
    let mut found: Vec<(Vec<Interval>, Vec<Interval>)> = vec![];
    let mut unresolved: Vec<(Vec<Interval>, Unresolved)> = vec![];
    let mut examined = 0usize;
    while let Some(x) = stack.pop() {
        if examined >= opts.max_boxes {
            unresolved.push((x, Unresolved::Budget));
            continue;
        }
        examined += 1;
        // exclusion on the box itself
        let fx = field.eval(&x);
        if fx[..n].iter().any(|e| !e.value.contains_zero()) {
            continue;
        }
        let defined = fx.iter().all(|e| e.continuous);
        let inflated: Vec<Interval> = x
            .iter()
            .map(|iv| {
                let d = opts.inflation * (iv.hi() - iv.lo()) + f64::EPSILON * (1.0 + iv.mag());
                Interval::point(iv.lo() - d).hull(&Interval::point(iv.hi() + d))
            })
            .collect();
        match krawczyk(&mut field, &inflated) {
            Krawczyk::NoZero => continue,
            Krawczyk::Unique(k) => {
                let k = tighten(&mut field, k);
                let inside = k
                    .iter()
                    .zip(&outer)
                    .all(|(a, b)| b.lo() <= a.lo() && a.hi() <= b.hi());
                let outside = k.iter().zip(&outer).any(|(a, b)| a.intersect(b).is_none());
                if outside {
                    continue;
                }
                if !inside {
                    unresolved.push((k, Unresolved::OnBoundary));
                    continue;
                }
                let same = found
                    .iter()
                    .any(|(k0, u0)| contains_box(u0, &k) || contains_box(&inflated, k0));
                if !same {
                    found.push((k, inflated));
                }
                continue;
            }
            Krawczyk::Unknown(m) => {
                // contract when Krawczyk's image is much smaller than the box
                let m: Vec<Interval> = m
                    .iter()
                    .zip(&x)
                    .map(|(a, b)| a.intersect(b).unwrap_or(*b))
                    .collect();
                let shrunk = m
                    .iter()
                    .zip(&x)
                    .all(|(a, b)| a.hi() - a.lo() <= 0.5 * (b.hi() - b.lo()));
                if shrunk && m.iter().any(|iv| iv.hi() > iv.lo()) {
                    stack.push(m);
                    continue;
                }
            }
        }
        // bisect the coordinate widest relative to the search box (states of different scales)
        let (k, _) = x
            .iter()
            .zip(&outer)
            .enumerate()
            .map(|(i, (iv, ov))| {
                (
                    i,
                    (iv.hi() - iv.lo()) / (ov.hi() - ov.lo()).max(f64::MIN_POSITIVE),
                )
            })
            .fold((0, -1.0), |a, b| if b.1 > a.1 { b } else { a });
        let w = x.iter().map(|iv| iv.hi() - iv.lo()).fold(0.0, f64::max);
        let (a, b) = x[k].bisect();
        if w <= min_w || (!defined && w <= pole_w) || a == x[k] || b == x[k] {
            let why = if defined && field.continuous_on(&x) {
                Unresolved::Indeterminate
            } else {
                Unresolved::Undefined
            };
            unresolved.push((x, why));
            continue;
        }
        for half in [b, a] {
            let mut child = x.clone();
            child[k] = half;
            stack.push(child);
        }
    }
    let mut equilibria: Vec<CertifiedEquilibrium> = found
        .into_iter()
        .map(|(k, u0)| CertifiedEquilibrium {
            x: k.iter().map(Interval::mid).collect(),
            enclosure: k.iter().map(|iv| (iv.lo(), iv.hi())).collect(),
            unique_in: u0.iter().map(|iv| (iv.lo(), iv.hi())).collect(),
        })
        .collect();
    equilibria.sort_by(|a, b| {
        a.x.iter()
            .zip(&b.x)
            .map(|(p, q)| p.total_cmp(q))
            .find(|o| o.is_ne())
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let unresolved_count = unresolved.len();
    Ok(CertifiedEquilibria {
        search_box: search_box.clone(),
        equilibria,
        unresolved: unresolved
            .into_iter()
            .take(MAX_UNRESOLVED_LISTED)
            .map(|(b, why)| UnresolvedBox {
                bounds: b.iter().map(|iv| (iv.lo(), iv.hi())).collect(),
                why,
            })
            .collect(),
        unresolved_count,
        boxes_examined: examined,
        options: *opts,
    })
}

/// `true` when box `a` contains box `b`.
fn contains_box(a: &[Interval], b: &[Interval]) -> bool {
    a.iter().zip(b).all(|(p, q)| p.lo() <= q.lo() && q.hi() <= p.hi())
}

/// Iterates Krawczyk on a box that holds a unique zero while it keeps shrinking (at most 30
/// steps): the enclosure of the zero to about the rounding level.
fn tighten(field: &mut IntervalField, mut k: Vec<Interval>) -> Vec<Interval> {
    for _ in 0..30 {
        let w0: f64 = k.iter().map(|iv| iv.hi() - iv.lo()).fold(0.0, f64::max);
        match krawczyk(field, &k) {
            Krawczyk::Unique(k2) | Krawczyk::Unknown(k2) => {
                let k2: Vec<Interval> = k2
                    .iter()
                    .zip(&k)
                    .map(|(a, b)| a.intersect(b).unwrap_or(*b))
                    .collect();
                let w1: f64 = k2.iter().map(|iv| iv.hi() - iv.lo()).fold(0.0, f64::max);
                k = k2;
                if w1 >= 0.5 * w0 {
                    break;
                }
            }
            Krawczyk::NoZero => break,
        }
    }
    k
}

/// When $J$ at `eq` is rank deficient (singular values below $10^{-8} \sigma_{max}$) and solutions
/// continue along its null directions: the rank and the null directions along which they do
/// (see [`EquilibriumFamily`]); `None` for a nonsingular $J$ or an isolated (multiple) root.
fn continuum_at(
    field: &mut CompiledField,
    eq: &Equilibrium,
    opts: &EquilibriumSearch,
) -> Option<(usize, Vec<Vec<f64>>)> {
    let n = eq.x.len();
    let svd = eq.jacobian.clone().svd(true, true);
    let v_t = svd.v_t.as_ref()?;
    let smax = svd.singular_values.max();
    let mut idx: Vec<usize> = (0..n).collect();
    idx.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    let rank = idx
        .iter()
        .filter(|&&i| svd.singular_values[i] > 1e-8 * smax && smax > 0.0)
        .count();
    if rank == n {
        return None;
    }
    let range: Vec<DVector<f64>> = idx[..rank].iter().map(|&i| v_t.row(i).transpose()).collect();
    let null: Vec<DVector<f64>> = idx[rank..].iter().map(|&i| v_t.row(i).transpose()).collect();
    let delta = FAMILY_STEP * (1.0 + inf_norm(&eq.x));
    let x0 = DVector::from_column_slice(&eq.x);
    let mut tangent = vec![];
    for v in &null {
        let mut y = &x0 + v * delta;
        let mut ok = false;
        for _ in 0..opts.max_iterations {
            let fj = field.eval_fj(y.as_slice()).to_vec();
            let f = DVector::from_column_slice(&fj[..n]);
            if !f.iter().all(|v| v.is_finite()) {
                break;
            }
            if inf_norm(f.as_slice()) <= opts.residual_tol {
                ok = true;
                break;
            }
            if rank == 0 {
                break;
            }
            // Gauss-Newton in the slice y + W z, W = the range directions
            let j = DMatrix::from_row_slice(n, n, &fj[n..]);
            let w = DMatrix::from_columns(&range);
            let jw = &j * &w;
            let Ok(z) = jw.svd(true, true).solve(&f, 1e-13 * smax) else {
                break;
            };
            y -= &w * z;
        }
        if ok {
            tangent.push(v.as_slice().to_vec());
        }
    }
    (!tangent.is_empty()).then_some((rank, tangent))
}

/// `true` when $F$ vanishes (residual $\le$ `tol`) at 3 interior points of the segment `[a, b]`.
fn on_segment(field: &mut CompiledField, a: &[f64], b: &[f64], tol: f64) -> bool {
    let mut out = vec![0.0; a.len()];
    [0.25, 0.5, 0.75].iter().all(|t| {
        let p: Vec<f64> = a.iter().zip(b).map(|(x, y)| x + t * (y - x)).collect();
        field.eval_f(&p, &mut out);
        inf_norm(&out) <= tol
    })
}

#[cfg(test)]
mod tiered_tests {
    use super::*;

    /// F and J of the pendulum are bit-identical before and after the switch to native code at
    /// the JIT_AFTER_EVALUATIONS-th call (the same operations in the same order).
    #[test]
    fn compiled_field_values_do_not_change_when_it_goes_native() {
        let sys = brunovsky_plants::Pendulum::default().control_affine();
        let mut field = CompiledField::new(&sys, "test").unwrap();
        field.set_input(&[0.3]);
        let pts: Vec<[f64; 2]> = (0..8)
            .map(|k| [0.41 * k as f64 - 1.7, 0.9 - 0.23 * k as f64])
            .collect();
        let before: Vec<Vec<u64>> = pts
            .iter()
            .map(|p| field.eval_fj(p).iter().map(|v| v.to_bits()).collect())
            .collect();
        for _ in 0..JIT_AFTER_EVALUATIONS {
            field.eval_fj(&pts[0]);
        }
        assert!(matches!(field.fj.tier, Tier::Fast(_)));
        for (p, b) in pts.iter().zip(&before) {
            let after: Vec<u64> = field.eval_fj(p).iter().map(|v| v.to_bits()).collect();
            assert_eq!(&after, b, "at {p:?}");
        }
    }
}
