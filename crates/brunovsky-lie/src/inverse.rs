//! Inverting a coordinate map $z = T(x)$: in closed form when each equation can
//! be solved in turn for one new state that appears linearly, and numerically
//! by Newton's method always.

use std::collections::{BTreeSet, HashMap};

use brunovsky_sym::{Convergence, FnSystem, LineSearch, Newton, NewtonStatus, NewtonWorkspace, inf_norm};
use brunovsky_sym::{Expr, Symbol};

use crate::lie::tidy;
use crate::numeric::{NumFn, RankTolerance, numeric_rank};
use crate::{LieError, ZeroCheck};

/// One step of a closed-form inversion: equation `equation` ($z_i = T_i(x)$,
/// with the earlier solutions substituted) is $a\,x_j + b$ with $a, b$ free of
/// $x_j$, solved as $x_j = (z_i - b)/a$, valid where $a \ne 0$.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveStep {
    /// Index `i` of the equation $z_i = T_i(x)$.
    pub equation: usize,
    /// Index `j` of the state solved for.
    pub state: usize,
    /// The coefficient $a$ (the solution divides by it).
    pub coefficient: Expr,
}

/// A closed-form inverse $x = T^{-1}(z)$.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedFormInverse {
    /// The new coordinates $z_1, \dots, z_n$ (fresh symbols).
    pub z: Vec<Symbol>,
    /// $x_j$ as an expression in `z` (and the parameters), in state order.
    pub x: Vec<Expr>,
    /// The solving steps, in order.
    pub steps: Vec<SolveStep>,
}

impl ClosedFormInverse {
    /// The conditions of validity $a_k \ne 0$ (one per step), with `x` expressed in `z`.
    pub fn conditions(&self) -> Vec<Expr> {
        self.steps.iter().map(|s| s.coefficient.clone()).collect()
    }
}

/// Tries to invert $z_i = e_i(x)$, $i = 1..n$ in closed form: equation by
/// equation, after substituting the states already solved, pick a new state
/// $v$ with $e = a v + b$ ($a \not\equiv 0$, $a$ and $b$ free of $v$) and set
/// $v = (z_i - b)/a$; backtrack over the choice of $v$. Returns `None` when no
/// order of choices solves every equation.
///
/// # Examples
/// ```
/// use brunovsky_lie::solve_closed_form;
/// use brunovsky_sym::{Expr, Symbol};
/// let x = [Symbol::new("x1"), Symbol::new("x2")];
/// let z = [Symbol::new("z1"), Symbol::new("z2")];
/// // z1 = x2, z2 = 2 x1 + sin x2  =>  x1 = (z2 - sin z1)/2, x2 = z1
/// let e = [Expr::sym("x2"), Expr::int(2) * Expr::sym("x1") + Expr::sym("x2").sin()];
/// let inv = solve_closed_form(&e, &z, &x).unwrap();
/// assert_eq!(inv.x[1], Expr::sym("z1"));
/// assert!(!inv.x[0].depends_on(&x[0]) && !inv.x[0].depends_on(&x[1]));
/// ```
pub fn solve_closed_form(eqs: &[Expr], z: &[Symbol], states: &[Symbol]) -> Option<ClosedFormInverse> {
    if eqs.len() != states.len() || z.len() != states.len() {
        return None;
    }
    let mut solved: HashMap<Symbol, Expr> = HashMap::new();
    let mut steps = vec![];
    if dfs(0, eqs, z, states, &mut solved, &mut steps) {
        let x = states.iter().map(|s| solved[s].clone()).collect();
        Some(ClosedFormInverse {
            z: z.to_vec(),
            x,
            steps,
        })
    } else {
        None
    }
}

fn dfs(
    i: usize,
    eqs: &[Expr],
    z: &[Symbol],
    states: &[Symbol],
    solved: &mut HashMap<Symbol, Expr>,
    steps: &mut Vec<SolveStep>,
) -> bool {
    if i == eqs.len() {
        return solved.len() == states.len();
    }
    let e = tidy(eqs[i].subs(solved));
    let unknowns: Vec<(usize, &Symbol)> = states
        .iter()
        .enumerate()
        .filter(|(_, s)| !solved.contains_key(*s) && e.depends_on(s))
        .collect();
    for (j, v) in unknowns {
        let a = tidy(e.diff(v));
        if a.depends_on(v) || ZeroCheck::of(&a).zero {
            continue;
        }
        let b = tidy(&e - &(&a * Expr::symbol(v)));
        let b = if !b.depends_on(v) {
            b
        } else if !in_denominator(&e, v) {
            // e = a v + b with a free of v: b = e(v = 0) (no division by zero: v is in no denominator)
            let at0: HashMap<Symbol, Expr> = [(v.clone(), Expr::zero())].into_iter().collect();
            let b0 = tidy(e.subs(&at0));
            if b0.depends_on(v) || !ZeroCheck::of(&tidy(&e - &(&(&a * Expr::symbol(v)) + &b0))).zero {
                continue;
            }
            b0
        } else {
            continue;
        };
        let Ok(sol) = (Expr::symbol(&z[i]) - b).checked_div(&a) else {
            continue;
        };
        let sol = tidy(sol);
        let saved = solved.clone();
        let one: HashMap<Symbol, Expr> = [(v.clone(), sol.clone())].into_iter().collect();
        for val in solved.values_mut() {
            if val.depends_on(v) {
                *val = tidy(val.subs(&one));
            }
        }
        solved.insert(v.clone(), sol);
        steps.push(SolveStep {
            equation: i,
            state: j,
            coefficient: a,
        });
        if dfs(i + 1, eqs, z, states, solved, steps) {
            return true;
        }
        steps.pop();
        *solved = saved;
    }
    false
}

/// `true` when `v` occurs under a negative power or inside a function other
/// than sin, cos, exp, abs (where setting it to zero could divide by zero or leave the domain).
fn in_denominator(e: &Expr, v: &Symbol) -> bool {
    use brunovsky_sym::{Func, Node};
    if !e.depends_on(v) {
        return false;
    }
    match e.node() {
        Node::Add(ts) | Node::Mul(ts) => ts.iter().any(|t| in_denominator(t, v)),
        Node::Pow(b, q) => q.numer() < 0 || q.denom() != 1 || in_denominator(b, v),
        Node::Func(f, arg) => match f {
            Func::Sin | Func::Cos | Func::Exp | Func::Abs => in_denominator(arg, v),
            _ => true,
        },
        _ => false,
    }
}

/// A Newton step of at most this times $1 + \|x\|_\infty$ that no damping makes decrease the
/// residual means $x$ is a root to rounding (about 500 ulp of $x$).
pub const STEP_AT_ROUNDING: f64 = 1e-13;

/// Iterations of the direct attempt of `NewtonMaps::solve_continued` before it continues.
pub const DIRECT_ITERATIONS: usize = 12;

/// Steps of the continuation of `NewtonMaps::solve_continued`.
pub const CONTINUATION_STEPS: usize = 8;

/// Options of Newton's method for $T(x) = z$.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonOptions {
    /// Iteration cap.
    pub max_iterations: usize,
    /// Converged when $\|T(x) - z\|_\infty \le$ `tol` $\cdot (1 + \|z\|_\infty)$.
    pub tol: f64,
}

impl NewtonOptions {
    /// Checks the options: `tol` finite and `> 0`, `max_iterations >= 1`. A NaN or
    /// negative `tol` could never be met and would end in a misleading
    /// [`LieError::NewtonDidNotConverge`]; every Newton entry point calls this first.
    ///
    /// # Errors
    /// [`LieError::InvalidTolerance`] naming `NewtonOptions.tol` or
    /// `NewtonOptions.max_iterations`, the value and what is valid.
    pub fn validate(&self) -> Result<(), LieError> {
        crate::numeric::validate_positive_tol("NewtonOptions.tol", self.tol, "the default 1e-12")?;
        if self.max_iterations == 0 {
            return Err(LieError::InvalidTolerance {
                name: "NewtonOptions.max_iterations".into(),
                value: 0.0,
                valid: "at least 1 (default 50)".into(),
            });
        }
        Ok(())
    }
}

impl Default for NewtonOptions {
    fn default() -> Self {
        Self {
            max_iterations: 50,
            tol: 1e-12,
        }
    }
}

/// A converged Newton solution of $T(x) = z$.
#[derive(Debug, Clone, PartialEq)]
pub struct NewtonSolution {
    /// The solution `x`.
    pub x: Vec<f64>,
    /// Iterations taken.
    pub iterations: usize,
    /// $\|T(x) - z\|_\infty$ at the solution.
    pub residual: f64,
}

/// Numeric $T$ and $\partial T / \partial x$ for Newton's method.
pub(crate) struct NewtonMaps {
    pub(crate) t: NumFn,
    pub(crate) jac: NumFn,
    pub(crate) n: usize,
}

impl NewtonMaps {
    pub(crate) fn new(
        t: &[Expr],
        jac: &[Vec<Expr>],
        states: &[Symbol],
        params: &std::collections::BTreeMap<Symbol, f64>,
    ) -> Result<Self, LieError> {
        Ok(Self {
            t: NumFn::new(t, states, params)?,
            jac: NumFn::new(&jac.concat(), states, params)?,
            n: states.len(),
        })
    }

    /// Damped Newton ([`newton_inverse`] with the stall-at-rounding rule): $T$ and
    /// $\partial T/\partial x$ evaluated by the two [`NumFn`]s.
    pub(crate) fn solve(
        &mut self,
        z: &[f64],
        guess: &[f64],
        opts: &NewtonOptions,
    ) -> Result<NewtonSolution, LieError> {
        let (t, jac) = (&mut self.t, &mut self.jac);
        newton_inverse(
            self.n,
            z,
            guess,
            opts,
            true,
            |x, out| out.copy_from_slice(&t.eval_vec(x)),
            |x, out| out.copy_from_slice(&jac.eval_vec(x)),
        )
    }

    /// [`NewtonMaps::solve`] from `guess`, first directly with at most
    /// [`DIRECT_ITERATIONS`] iterations, then (when that fails to converge) by continuation:
    /// $z_k = T(\text{guess}) + \frac{k}{K} (z - T(\text{guess}))$, $k = 1..K$ with
    /// [`CONTINUATION_STEPS`] steps, each solved from the previous solution. The same
    /// convergence test; the last error when a step fails.
    pub(crate) fn solve_continued(
        &mut self,
        z: &[f64],
        guess: &[f64],
        opts: &NewtonOptions,
    ) -> Result<NewtonSolution, LieError> {
        let direct = NewtonOptions {
            max_iterations: opts.max_iterations.min(DIRECT_ITERATIONS),
            ..*opts
        };
        match self.solve(z, guess, &direct) {
            Err(LieError::NewtonDidNotConverge { .. }) => {}
            other => return other,
        }
        let z0 = self.t.eval_vec(guess);
        let mut x = guess.to_vec();
        let mut last = None;
        for k in 1..=CONTINUATION_STEPS {
            let s = k as f64 / CONTINUATION_STEPS as f64;
            let zk: Vec<f64> = z0.iter().zip(z).map(|(a, b)| a + s * (b - a)).collect();
            let sol = self.solve(&zk, &x, opts)?;
            x = sol.x.clone();
            last = Some(sol);
        }
        last.ok_or(LieError::NewtonDidNotConverge {
            z: z.to_vec(),
            x,
            residual: f64::NAN,
            iterations: 0,
        })
    }
}

/// $x = T^{-1}(z)$ by [`brunovsky_sym::Newton`] on $F(x) = T(x) - z$ from `guess`, the one Newton
/// of [`crate::FeedbackLinearization::inverse_newton`], its round-trip check and
/// [`crate::CompiledTuple::inverse_newton`] (`t(x, out)` writes $T(x)$, `jac(x, out)` writes
/// $\partial T/\partial x$ row-major):
/// - converged when $\|T(x) - z\|_\infty \le$ `opts.tol` $(1 + \|z\|_\infty)$, tested before each
///   step ([`Convergence::Residual`]);
/// - damping $s = 1, \tfrac12, \dots$ (30 values) until the residual decreases
///   ([`LineSearch::Halving`]);
/// - with `stall_at_rounding`, a step that no damping makes decrease the residual and that is
///   already at most [`STEP_AT_ROUNDING`] $(1 + \|x\|_\infty)$ means $x$ is a root to rounding;
/// - a non-finite $J$ is left to the LU (a non-finite step is a singular Jacobian).
///
/// # Errors
/// [`LieError::InvalidTolerance`] when `opts` fails [`NewtonOptions::validate`];
/// [`LieError::SingularJacobian`] (with $\sigma_{\min}(J)$); otherwise
/// [`LieError::NewtonDidNotConverge`] with the last iterate and residual.
pub(crate) fn newton_inverse(
    n: usize,
    z: &[f64],
    guess: &[f64],
    opts: &NewtonOptions,
    stall_at_rounding: bool,
    mut t: impl FnMut(&[f64], &mut [f64]),
    mut jac: impl FnMut(&[f64], &mut [f64]),
) -> Result<NewtonSolution, LieError> {
    opts.validate()?;
    let znorm = z.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let goal = opts.tol * (1.0 + znorm);
    let mut x = guess.to_vec();
    let mut residual = |x: &[f64], f: &mut [f64]| {
        t(x, f);
        for (fi, zi) in f.iter_mut().zip(z) {
            *fi -= zi;
        }
    };
    let not_converged = |x: Vec<f64>, residual: f64| LieError::NewtonDidNotConverge {
        z: z.to_vec(),
        x,
        residual,
        iterations: opts.max_iterations,
    };
    if !goal.is_finite() {
        // an infinite z: no finite residual can meet it
        let mut f = vec![0.0; n];
        residual(&x, &mut f);
        return Err(not_converged(x, inf_norm(&f)));
    }
    let newton = Newton {
        tol: goal,
        max_iterations: opts.max_iterations,
        line_search: LineSearch::Halving {
            max_trials: 30,
            accept_equal_at_tol: false,
        },
        convergence: Convergence::Residual,
        stall_step_rtol: stall_at_rounding.then_some(STEP_AT_ROUNDING),
        accept_at_floor: false,
        require_finite_jacobian: false,
    };
    let mut ws = NewtonWorkspace::new(n);
    let mut sys = FnSystem(residual, |x: &[f64], _f: &mut [f64], j: &mut [f64]| jac(x, j));
    let rep = newton
        .solve(&mut sys, &mut x, &mut ws)
        .map_err(|e| LieError::InvalidTolerance {
            name: "NewtonOptions".into(),
            value: goal,
            valid: e.to_string(),
        })?;
    match rep.status {
        NewtonStatus::Converged => Ok(NewtonSolution {
            x,
            iterations: rep.iterations,
            residual: rep.residual,
        }),
        NewtonStatus::SingularJacobian => {
            let jv = ws.jacobian();
            let rows: Vec<Vec<f64>> = (0..n).map(|i| jv[i * n..(i + 1) * n].to_vec()).collect();
            let sigma_min = numeric_rank(&rows, RankTolerance::default())
                .ok()
                .and_then(|i| i.singular_values.last().copied())
                .unwrap_or(f64::NAN);
            Err(LieError::SingularJacobian { x, sigma_min })
        }
        _ => Err(not_converged(x, rep.residual)),
    }
}

/// A symbol named `base` (or `base_1`, `base_2`, … when taken).
pub(crate) fn fresh_symbol(base: &str, taken: &BTreeSet<Symbol>) -> Symbol {
    let s = Symbol::new(base);
    if !taken.contains(&s) {
        return s;
    }
    (1..)
        .map(|k| Symbol::new(&format!("{base}_{k}")))
        .find(|s| !taken.contains(s))
        .expect("an unused name exists")
}
