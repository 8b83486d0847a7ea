//! Damped Newton's method for a square system $F(x) = 0$, $F: \mathbb{R}^n \to \mathbb{R}^n$.
//!
//! One iteration solves $J(x_k)\,\Delta_k = F(x_k)$ ($J = \partial F/\partial x$, LU with
//! partial pivoting) and sets $x_{k+1} = x_k - s_k \Delta_k$, the damping $s_k \in (0, 1]$
//! chosen by a [`LineSearch`]:
//!
//! - [`LineSearch::Full`]: $s = 1$ (plain Newton);
//! - [`LineSearch::Halving`]: $s = 1, \tfrac12, \tfrac14, \dots$ until
//!   $\|F(x_k - s\Delta_k)\|_\infty < \|F(x_k)\|_\infty$;
//! - [`LineSearch::Armijo`]: backtracking on the merit $\phi(x) = \|F(x)\|_2^2$ until
//!   $\phi(x_k - s\Delta_k) \le (1 - 2cs)\,\phi(x_k)$ (the Newton direction has
//!   $\nabla\phi^\top(-\Delta_k) = -2\phi(x_k)$).
//!
//! The caller supplies $F$ and $J$ ([`NewtonSystem`], or two closures through
//! [`FnSystem`]), the options ([`Newton`]) and a [`NewtonWorkspace`] that holds every buffer,
//! so repeated solves of one size allocate nothing. The result is a typed [`NewtonReport`]:
//! converged, stalled (no damped step acceptable), out of iterations, singular Jacobian,
//! non-finite values, or rejected by the caller's admissibility check, with the iteration
//! count and the final residual $\|F(x)\|_\infty$.
//!
//! The LU factorization and triangular solves perform the same floating-point operations in the
//! same order as `nalgebra`'s `LU::new(..).solve(..)` (0.35), so a caller moving from nalgebra
//! to this solver keeps its iterates bit for bit.
//!
//! # Examples
//! ```
//! use brunovsky_sym::{FnSystem, Newton, NewtonStatus, NewtonWorkspace};
//! // x^2 = 2 from x = 1
//! let mut ws = NewtonWorkspace::new(1);
//! let mut x = [1.0];
//! let mut sys = FnSystem(
//!     |x: &[f64], f: &mut [f64]| f[0] = x[0] * x[0] - 2.0,
//!     |x: &[f64], _f: &mut [f64], j: &mut [f64]| j[0] = 2.0 * x[0],
//! );
//! let rep = Newton::default().solve(&mut sys, &mut x, &mut ws).unwrap();
//! assert_eq!(rep.status, NewtonStatus::Converged);
//! assert!((x[0] - 2f64.sqrt()).abs() < 1e-15);
//! assert!(rep.iterations <= 6);
//! ```
//!
//! ## References
//! - J. E. Dennis, R. B. Schnabel, *Numerical Methods for Unconstrained Optimization and
//!   Nonlinear Equations*, SIAM (1996), §6.3 (backtracking line search, Armijo's condition).
//! - C. T. Kelley, *Solving Nonlinear Equations with Newton's Method*, SIAM (2003), §1.7.

use crate::SymError;

/// $F$ and $J$ of a square system for [`Newton::solve`], plus two optional hooks.
///
/// Slices have the workspace's `n` entries (`J` has `n * n`, row-major:
/// `j[r * n + c]` $= \partial F_r / \partial x_c$).
pub trait NewtonSystem {
    /// Writes $F(x)$ into `f`.
    fn residual(&mut self, x: &[f64], f: &mut [f64]);

    /// Writes $J(x)$ into `j`. On entry `f` holds $F(x)$ as last written by
    /// [`NewtonSystem::residual`] at this `x`; an implementation that evaluates $F$ and $J$
    /// together may overwrite `f` with its own $F(x)$, which is then the right-hand side of the
    /// step (the residual norm is not recomputed).
    fn jacobian(&mut self, x: &[f64], f: &mut [f64], j: &mut [f64]);

    /// `false` stops the iteration with [`NewtonStatus::Rejected`] after a step to `x`
    /// (e.g. the iterate left a search box). Default: every `x` is admissible.
    fn admissible(&mut self, _x: &[f64]) -> bool {
        true
    }

    /// A step for a singular $J$ (the LU found a zero pivot or a non-finite solution): writes
    /// $\Delta$ with $J\Delta \approx F$ (e.g. least squares) into `step` and returns `true`, or
    /// returns `false` to stop with [`NewtonStatus::SingularJacobian`] (the default).
    fn singular_step(&mut self, _j: &[f64], _f: &[f64], _step: &mut [f64]) -> bool {
        false
    }
}

/// A [`NewtonSystem`] from two closures: `.0` is $F$ (`|x, f|`), `.1` is $J$ (`|x, f, j|`,
/// same contract as [`NewtonSystem::jacobian`]).
#[derive(Debug, Clone, Copy)]
pub struct FnSystem<R, J>(pub R, pub J);

impl<R, J> NewtonSystem for FnSystem<R, J>
where
    R: FnMut(&[f64], &mut [f64]),
    J: FnMut(&[f64], &mut [f64], &mut [f64]),
{
    fn residual(&mut self, x: &[f64], f: &mut [f64]) {
        (self.0)(x, f)
    }

    fn jacobian(&mut self, x: &[f64], f: &mut [f64], j: &mut [f64]) {
        (self.1)(x, f, j)
    }
}

/// How the damping $s$ of a Newton step $x - s\Delta$ is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LineSearch {
    /// $s = 1$; the step is taken when $F$ is finite there.
    Full,
    /// $s = 1, \tfrac12, \dots$ (at most `max_trials` values) until
    /// $\|F(x - s\Delta)\|_\infty < \|F(x)\|_\infty$, or `<=` when
    /// `accept_equal_at_tol` and $\|F(x)\|_\infty \le$ `tol` already (lets a converged
    /// iterate move on at the rounding floor).
    Halving {
        /// Number of step lengths tried (30 reaches $s = 2^{-29}$).
        max_trials: usize,
        /// Accept an equal residual once $\|F(x)\|_\infty \le$ `tol`.
        accept_equal_at_tol: bool,
    },
    /// Backtracking by `shrink` (at most `max_trials` values of $s$) until Armijo's condition
    /// on $\phi = \|F\|_2^2$ holds: $\phi(x - s\Delta) \le (1 - 2cs)\,\phi(x)$.
    Armijo {
        /// Sufficient-decrease constant $c \in (0, \tfrac12)$ (commonly $10^{-4}$).
        c: f64,
        /// Factor $\in (0, 1)$ applied to $s$ after a rejected trial.
        shrink: f64,
        /// Number of step lengths tried.
        max_trials: usize,
    },
}

impl LineSearch {
    /// Armijo backtracking with $c = 10^{-4}$, halving, 30 trials.
    pub const ARMIJO: LineSearch = LineSearch::Armijo {
        c: 1e-4,
        shrink: 0.5,
        max_trials: 30,
    };
}

/// When an iterate counts as a root.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Convergence {
    /// $\|F(x)\|_\infty \le$ `tol`, tested before each Jacobian evaluation (a converged start
    /// takes no iteration).
    Residual,
    /// $\|F(x)\|_\infty \le$ `tol` and the Newton step $\|\Delta\|_\infty \le$
    /// `step_rtol` $(1 + \|x\|_\infty)$, tested after each solve (iterating on lets a multiple
    /// root, where convergence is linear, get closer).
    ResidualAndStep {
        /// Relative size of a step at the rounding level of $x$.
        step_rtol: f64,
    },
}

/// Options of damped Newton's method (module docs). `Default`: `tol = 1e-12`, 50 iterations,
/// [`LineSearch::ARMIJO`], [`Convergence::Residual`], no stall or floor rule, a non-finite $J$
/// stops the iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Newton {
    /// Absolute residual tolerance on $\|F(x)\|_\infty$ (finite, `> 0`).
    pub tol: f64,
    /// Iteration cap: at most this many Jacobian evaluations and linear solves.
    pub max_iterations: usize,
    /// The damping policy.
    pub line_search: LineSearch,
    /// The convergence test.
    pub convergence: Convergence,
    /// When the line search accepts no step and the full step has
    /// $\|\Delta\|_\infty \le$ `stall_step_rtol` $(1 + \|x\|_\infty)$, $x$ is a root to rounding
    /// ([`NewtonStatus::Converged`]) rather than [`NewtonStatus::Stalled`].
    pub stall_step_rtol: Option<f64>,
    /// A stop by [`NewtonStatus::Stalled`], [`NewtonStatus::MaxIterations`] or
    /// [`NewtonStatus::SingularJacobian`] with $\|F(x)\|_\infty \le$ `tol` counts as
    /// [`NewtonStatus::Converged`] (the residual floor is reached; only the step test failed).
    pub accept_at_floor: bool,
    /// Stop with [`NewtonStatus::NonFinite`] when $J(x)$ has a non-finite entry. When `false`
    /// the LU runs anyway and only a non-finite step counts as singular.
    pub require_finite_jacobian: bool,
}

impl Default for Newton {
    fn default() -> Self {
        Self {
            tol: 1e-12,
            max_iterations: 50,
            line_search: LineSearch::ARMIJO,
            convergence: Convergence::Residual,
            stall_step_rtol: None,
            accept_at_floor: false,
            require_finite_jacobian: true,
        }
    }
}

/// Why [`Newton::solve`] stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NewtonStatus {
    /// The convergence test (or the stall or floor rule of [`Newton`]) is met: `x` is a root.
    Converged,
    /// No damped step was acceptable to the line search.
    Stalled,
    /// `max_iterations` iterations without convergence.
    MaxIterations,
    /// The LU of $J$ met a zero pivot or gave a non-finite step, and
    /// [`NewtonSystem::singular_step`] gave none.
    SingularJacobian,
    /// $F$ at the start, or $J$ at an iterate, has a non-finite entry.
    NonFinite,
    /// [`NewtonSystem::admissible`] refused an iterate.
    Rejected,
}

/// The outcome of [`Newton::solve`]; `x` (the caller's slice) holds the last iterate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonReport {
    /// Why the iteration stopped.
    pub status: NewtonStatus,
    /// Iterations performed (Jacobian evaluations).
    pub iterations: usize,
    /// $\|F(x)\|_\infty$ at the last iterate (NaN propagates).
    pub residual: f64,
    /// $\|\Delta\|_\infty$ of the last full Newton step (NaN when none was computed).
    pub step: f64,
}

impl NewtonReport {
    /// `true` when [`NewtonReport::status`] is [`NewtonStatus::Converged`].
    pub fn converged(&self) -> bool {
        self.status == NewtonStatus::Converged
    }
}

/// The buffers of [`Newton::solve`] for systems of size `n`: $F$ at the iterate and at a trial,
/// $J$ and its LU factors, the pivots, the step and the trial point. After a solve,
/// [`NewtonWorkspace::residual`] and [`NewtonWorkspace::jacobian`] hold the last values.
#[derive(Debug, Clone, PartialEq)]
pub struct NewtonWorkspace {
    n: usize,
    f: Vec<f64>,
    f_trial: Vec<f64>,
    j: Vec<f64>,
    lu: Vec<f64>,
    pivots: Vec<usize>,
    step: Vec<f64>,
    trial: Vec<f64>,
}

impl NewtonWorkspace {
    /// Buffers for $n$ unknowns (allocates $n^2 + 5n$ numbers once).
    pub fn new(n: usize) -> Self {
        Self {
            n,
            f: vec![0.0; n],
            f_trial: vec![0.0; n],
            j: vec![0.0; n * n],
            lu: vec![0.0; n * n],
            pivots: vec![0; n],
            step: vec![0.0; n],
            trial: vec![0.0; n],
        }
    }

    /// The number of unknowns.
    pub fn n(&self) -> usize {
        self.n
    }

    /// $F$ at the last iterate of the last solve.
    pub fn residual(&self) -> &[f64] {
        &self.f
    }

    /// The last $J$ evaluated (row-major, `n * n`).
    pub fn jacobian(&self) -> &[f64] {
        &self.j
    }

    /// The last full Newton step $\Delta$.
    pub fn step(&self) -> &[f64] {
        &self.step
    }
}

/// $\max_i |v_i|$, NaN when some entry is NaN (0 for an empty slice).
pub fn inf_norm(v: &[f64]) -> f64 {
    v.iter()
        .fold(0.0f64, |a, x| if x.is_nan() { f64::NAN } else { a.max(x.abs()) })
}

fn invalid(name: &str, value: f64, valid: &str) -> SymError {
    SymError::InvalidOption {
        name: name.into(),
        value,
        valid: valid.into(),
    }
}

impl Newton {
    /// Checks the options: `tol` finite and `> 0`; `max_iterations >= 1`; a line search with
    /// `max_trials >= 1`, Armijo's `c` in $(0, \tfrac12)$ and `shrink` in $(0, 1)$;
    /// `step_rtol` and `stall_step_rtol` finite and `>= 0`.
    ///
    /// # Errors
    /// [`SymError::InvalidOption`] naming the option (`Newton.tol`, …), the value and what is
    /// valid.
    pub fn validate(&self) -> Result<(), SymError> {
        if !(self.tol.is_finite() && self.tol > 0.0) {
            return Err(invalid("Newton.tol", self.tol, "finite and > 0"));
        }
        if self.max_iterations == 0 {
            return Err(invalid("Newton.max_iterations", 0.0, "at least 1"));
        }
        match self.line_search {
            LineSearch::Full => {}
            LineSearch::Halving { max_trials: 0, .. } => {
                return Err(invalid("LineSearch::Halving.max_trials", 0.0, "at least 1"));
            }
            LineSearch::Halving { .. } => {}
            LineSearch::Armijo {
                c,
                shrink,
                max_trials,
            } => {
                if !(c > 0.0 && c < 0.5) {
                    return Err(invalid("LineSearch::Armijo.c", c, "in (0, 0.5)"));
                }
                if !(shrink > 0.0 && shrink < 1.0) {
                    return Err(invalid("LineSearch::Armijo.shrink", shrink, "in (0, 1)"));
                }
                if max_trials == 0 {
                    return Err(invalid("LineSearch::Armijo.max_trials", 0.0, "at least 1"));
                }
            }
        }
        if let Convergence::ResidualAndStep { step_rtol } = self.convergence
            && !(step_rtol.is_finite() && step_rtol >= 0.0)
        {
            return Err(invalid(
                "Convergence::ResidualAndStep.step_rtol",
                step_rtol,
                "finite and >= 0",
            ));
        }
        if let Some(t) = self.stall_step_rtol
            && !(t.is_finite() && t >= 0.0)
        {
            return Err(invalid("Newton.stall_step_rtol", t, "finite and >= 0"));
        }
        Ok(())
    }

    /// Runs damped Newton on `sys` from the point in `x`, leaving the last iterate in `x`
    /// (module docs). Allocates nothing; the one exception is whatever `sys` does.
    ///
    /// # Errors
    /// [`SymError::InvalidOption`] when the options fail [`Newton::validate`]. Numerical
    /// failures are not errors: they are the report's [`NewtonStatus`].
    ///
    /// # Panics
    /// When `x.len()` differs from the workspace's `n`.
    #[track_caller]
    pub fn solve<S: NewtonSystem + ?Sized>(
        &self,
        sys: &mut S,
        x: &mut [f64],
        ws: &mut NewtonWorkspace,
    ) -> Result<NewtonReport, SymError> {
        self.validate()?;
        assert_eq!(x.len(), ws.n, "x has {} entries, the workspace {}", x.len(), ws.n);
        let mut report = self.iterate(sys, x, ws);
        if self.accept_at_floor
            && matches!(
                report.status,
                NewtonStatus::Stalled | NewtonStatus::MaxIterations | NewtonStatus::SingularJacobian
            )
            && report.residual <= self.tol
        {
            report.status = NewtonStatus::Converged;
        }
        Ok(report)
    }

    fn iterate<S: NewtonSystem + ?Sized>(
        &self,
        sys: &mut S,
        x: &mut [f64],
        ws: &mut NewtonWorkspace,
    ) -> NewtonReport {
        let n = ws.n;
        let done = |status, iterations, residual, step| NewtonReport {
            status,
            iterations,
            residual,
            step,
        };
        sys.residual(x, &mut ws.f);
        let mut r = inf_norm(&ws.f);
        let mut step_norm = f64::NAN;
        if !r.is_finite() {
            return done(NewtonStatus::NonFinite, 0, r, step_norm);
        }
        for it in 0..=self.max_iterations {
            if self.convergence == Convergence::Residual && r <= self.tol {
                return done(NewtonStatus::Converged, it, r, step_norm);
            }
            if it == self.max_iterations {
                break;
            }
            sys.jacobian(x, &mut ws.f, &mut ws.j);
            if self.require_finite_jacobian && !ws.j.iter().all(|v| v.is_finite()) {
                return done(NewtonStatus::NonFinite, it + 1, r, step_norm);
            }
            ws.lu.copy_from_slice(&ws.j);
            ws.step.copy_from_slice(&ws.f);
            let solved = lu_solve(n, &mut ws.lu, &mut ws.pivots, &mut ws.step)
                && ws.step.iter().all(|v| v.is_finite());
            let stepped = solved
                || (sys.singular_step(&ws.j, &ws.f, &mut ws.step) && ws.step.iter().all(|v| v.is_finite()));
            if !stepped {
                return done(NewtonStatus::SingularJacobian, it + 1, r, step_norm);
            }
            step_norm = inf_norm(&ws.step);
            let x_norm = inf_norm(x);
            if let Convergence::ResidualAndStep { step_rtol } = self.convergence
                && r <= self.tol
                && step_norm <= step_rtol * (1.0 + x_norm)
            {
                return done(NewtonStatus::Converged, it + 1, r, step_norm);
            }
            match self.line_search(sys, x, ws, r) {
                Some(rt) => {
                    x.copy_from_slice(&ws.trial);
                    std::mem::swap(&mut ws.f, &mut ws.f_trial);
                    r = rt;
                }
                None => {
                    let at_rounding = self
                        .stall_step_rtol
                        .is_some_and(|t| step_norm <= t * (1.0 + x_norm));
                    let status = if at_rounding {
                        NewtonStatus::Converged
                    } else {
                        NewtonStatus::Stalled
                    };
                    return done(status, it + 1, r, step_norm);
                }
            }
            if !sys.admissible(x) {
                return done(NewtonStatus::Rejected, it + 1, r, step_norm);
            }
        }
        done(NewtonStatus::MaxIterations, self.max_iterations, r, step_norm)
    }

    /// The accepted trial's residual norm, with the trial in `ws.trial` and its $F$ in
    /// `ws.f_trial`; `None` when no step length is acceptable.
    fn line_search<S: NewtonSystem + ?Sized>(
        &self,
        sys: &mut S,
        x: &[f64],
        ws: &mut NewtonWorkspace,
        r: f64,
    ) -> Option<f64> {
        let mut eval = |s: f64, ws: &mut NewtonWorkspace| {
            for ((t, xi), d) in ws.trial.iter_mut().zip(x).zip(&ws.step) {
                *t = xi - s * d;
            }
            sys.residual(&ws.trial, &mut ws.f_trial);
            inf_norm(&ws.f_trial)
        };
        match self.line_search {
            LineSearch::Full => {
                let rt = eval(1.0, ws);
                (rt.is_finite() && ws.f_trial.iter().all(|v| v.is_finite())).then_some(rt)
            }
            LineSearch::Halving {
                max_trials,
                accept_equal_at_tol,
            } => {
                let mut s = 1.0;
                for _ in 0..max_trials {
                    let rt = eval(s, ws);
                    if rt.is_finite() && (rt < r || (accept_equal_at_tol && r <= self.tol && rt <= r)) {
                        return Some(rt);
                    }
                    s *= 0.5;
                }
                None
            }
            LineSearch::Armijo {
                c,
                shrink,
                max_trials,
            } => {
                let phi0: f64 = ws.f.iter().map(|v| v * v).sum();
                let mut s = 1.0;
                for _ in 0..max_trials {
                    let rt = eval(s, ws);
                    let phi: f64 = ws.f_trial.iter().map(|v| v * v).sum();
                    if rt.is_finite() && phi <= (1.0 - 2.0 * c * s) * phi0 {
                        return Some(rt);
                    }
                    s *= shrink;
                }
                None
            }
        }
    }
}

/// Solves $A y = b$ in place ($A$ row-major `n * n`, overwritten by its LU factors; `b`
/// overwritten by $y$) by Gaussian elimination with partial pivoting, performing the operations
/// of nalgebra 0.35's `LU::new(a).solve_mut(b)` in the same order (so the results agree bit for
/// bit: `y += a * x` is nalgebra's `a * x + y`, IEEE addition being commutative). `false` when
/// a pivot is exactly zero.
fn lu_solve(n: usize, a: &mut [f64], pivots: &mut [usize], b: &mut [f64]) -> bool {
    let at = |r: usize, c: usize| r * n + c;
    for i in 0..n {
        // icamax: the first row of the largest |a[r, i]|, r >= i (NaN never wins)
        let mut piv = i;
        let mut max = a[at(i, i)].abs();
        for r in i + 1..n {
            let v = a[at(r, i)].abs();
            if v > max {
                max = v;
                piv = r;
            }
        }
        pivots[i] = piv;
        let diag = a[at(piv, i)];
        if diag == 0.0 {
            return false;
        }
        if piv != i {
            for c in 0..n {
                a.swap(at(i, c), at(piv, c));
            }
        }
        let inv_diag = 1.0 / diag;
        for r in i + 1..n {
            a[at(r, i)] *= inv_diag;
        }
        for c in i + 1..n {
            let p = -a[at(i, c)];
            for r in i + 1..n {
                a[at(r, c)] += p * a[at(r, i)];
            }
        }
    }
    for (i, &p) in pivots.iter().enumerate().take(n) {
        b.swap(i, p);
    }
    // L (unit diagonal)
    for i in 0..n.saturating_sub(1) {
        let coeff = -b[i];
        for r in i + 1..n {
            b[r] += coeff * a[at(r, i)];
        }
    }
    // U
    for i in (0..n).rev() {
        let diag = a[at(i, i)];
        if diag == 0.0 {
            return false;
        }
        let coeff = b[i] / diag;
        b[i] = coeff;
        for r in 0..i {
            b[r] += -coeff * a[at(r, i)];
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lu_solve_solves_a_pivoting_system() {
        // [[0, 2], [1, 1]] y = [4, 3]  =>  y = (1, 2)
        let mut a = [0.0, 2.0, 1.0, 1.0];
        let mut b = [4.0, 3.0];
        let mut p = [0; 2];
        assert!(lu_solve(2, &mut a, &mut p, &mut b));
        assert_eq!(b, [1.0, 2.0]);
        let mut a = [1.0, 2.0, 2.0, 4.0];
        assert!(!lu_solve(2, &mut a, &mut p, &mut [1.0, 1.0]));
    }
}
