//! The linearizing output $\lambda(x)$ of the feedback-linearization theorem.
//!
//! $\lambda$ works when $L_{\mathrm{ad}_f^k g} \lambda = \frac{\partial\lambda}{\partial x}\,
//! \mathrm{ad}_f^k g \equiv 0$ for $k = 0..n-2$ and $L_{\mathrm{ad}_f^{n-1} g} \lambda \not\equiv 0$
//! (Isidori 1995, Lemma 4.1.1 and §4.2; Khalil 2002, §13.2). Then $y = \lambda(x)$ has
//! relative degree $n$.

use brunovsky_sym::Expr;

use crate::lie::{ad_chain, lie_derivative};
use crate::reldeg::check_output;
use crate::system::{ControlAffine, zero_check_bound};
use crate::{LieError, Method, ZeroCheck};

/// The check of one candidate output $\lambda$.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputCheck {
    /// The candidate $\lambda$.
    pub lambda: Expr,
    /// $L_{\mathrm{ad}_f^k g}\lambda$ for $k = 0..n-1$ (up to the first failing `k`).
    pub values: Vec<ZeroCheck>,
    /// `true` when the first $n-1$ vanish identically and the last does not (decided
    /// with the system's bound parameter values, [`ControlAffine::bound_values`]).
    pub works: bool,
    /// The first `k` that breaks the conditions (`None` when it works).
    pub fails_at: Option<usize>,
    /// How the zero tests were decided.
    pub method: Method,
}

/// Checks whether $\lambda$ is a linearizing output of a single-input `sys`.
///
/// # Errors
/// [`LieError::NotSingleInput`]; an output with an unknown symbol or an input.
///
/// # Examples
/// ```
/// use brunovsky_lie::{ControlAffine, check_linearizing_output};
/// use brunovsky_sym::{Expr, Symbol};
/// let sys = ControlAffine::new("di", vec![Symbol::new("x1"), Symbol::new("x2")], vec![Symbol::new("u")],
///     vec![Expr::sym("x2"), Expr::zero()], vec![vec![Expr::zero(), Expr::one()]], vec![], Default::default()).unwrap();
/// assert!(check_linearizing_output(&sys, &Expr::sym("x1")).unwrap().works);
/// assert!(!check_linearizing_output(&sys, &Expr::sym("x2")).unwrap().works);
/// ```
pub fn check_linearizing_output(sys: &ControlAffine, lambda: &Expr) -> Result<OutputCheck, LieError> {
    if sys.m() != 1 {
        return Err(LieError::NotSingleInput {
            what: "check_linearizing_output".into(),
            inputs: sys.m(),
        });
    }
    check_output(sys, lambda)?;
    let chain = ad_chain(&sys.f, &sys.g[0], sys.n() - 1, &sys.states);
    Ok(check_with_chain(sys, lambda, &chain))
}

fn check_with_chain(sys: &ControlAffine, lambda: &Expr, chain: &[Vec<Expr>]) -> OutputCheck {
    let n = sys.n();
    let mut values = vec![];
    let mut method = Method::Exact;
    let mut fails_at = None;
    let bound = sys.bound_values();
    for (k, field) in chain.iter().enumerate() {
        // decided with the system's bound parameter values (the formula is kept in `expr`)
        let (z, _) = zero_check_bound(&lie_derivative(lambda, field, &sys.states), &bound);
        method = method.and(z.method);
        let bad = if k + 1 < n { !z.zero } else { z.zero };
        values.push(z);
        if bad {
            fails_at = Some(k);
            break;
        }
    }
    OutputCheck {
        lambda: lambda.clone(),
        values,
        works: fails_at.is_none(),
        fails_at,
        method,
    }
}

/// The result of [`search_linearizing_outputs`].
#[derive(Debug, Clone, PartialEq)]
pub struct OutputSearch {
    /// How many candidates were tried.
    pub tried: usize,
    /// The candidates that work, in the order tried (single states first).
    pub found: Vec<OutputCheck>,
}

/// Largest `n` for which integer combinations of states are searched
/// (there are $(2c+1)^n$ coefficient vectors).
pub const MAX_COMBINATION_STATES: usize = 6;

/// Searches linearizing outputs among the state coordinates $x_i$ and, for
/// $n \le$ [`MAX_COMBINATION_STATES`], among the linear combinations
/// $\sum_i c_i x_i$ with integer $|c_i| \le$ `max_coefficient` (first non-zero
/// coefficient positive, at least two non-zero). `max_coefficient = 0`
/// searches single states only.
///
/// # Errors
/// [`LieError::NotSingleInput`].
pub fn search_linearizing_outputs(
    sys: &ControlAffine,
    max_coefficient: i64,
) -> Result<OutputSearch, LieError> {
    if sys.m() != 1 {
        return Err(LieError::NotSingleInput {
            what: "search_linearizing_outputs".into(),
            inputs: sys.m(),
        });
    }
    let n = sys.n();
    let chain = ad_chain(&sys.f, &sys.g[0], n - 1, &sys.states);
    let mut tried = 0;
    let mut found = vec![];
    for s in &sys.states {
        tried += 1;
        let c = check_with_chain(sys, &Expr::symbol(s), &chain);
        if c.works {
            found.push(c);
        }
    }
    let c = max_coefficient.max(0);
    if c > 0 && (2..=MAX_COMBINATION_STATES).contains(&n) {
        let screen = ChainAtPoint::new(sys, &chain);
        let base = (2 * c + 1) as usize;
        let total = base.pow(n as u32);
        for idx in 0..total {
            let mut k = idx;
            let coeffs: Vec<i64> = (0..n)
                .map(|_| {
                    let d = (k % base) as i64 - c;
                    k /= base;
                    d
                })
                .collect();
            let nonzero: Vec<i64> = coeffs.iter().copied().filter(|&d| d != 0).collect();
            if nonzero.len() < 2 || nonzero[0] < 0 {
                continue;
            }
            tried += 1;
            if screen.as_ref().is_some_and(|sc| sc.proves_failure(&coeffs)) {
                // L_(ad_f^k g) lambda != 0 for some k < n-1, proved at one point
                continue;
            }
            let lambda = coeffs
                .iter()
                .zip(&sys.states)
                .filter(|(d, _)| **d != 0)
                .fold(Expr::zero(), |acc, (d, s)| acc + Expr::int(*d) * Expr::symbol(s));
            let check = check_with_chain(sys, &lambda, &chain);
            if check.works {
                found.push(check);
            }
        }
    }
    Ok(OutputSearch { tried, found })
}

/// The fields $\mathrm{ad}_f^k g$, $k = 0..n-2$, enclosed by interval arithmetic at one fixed
/// point: a screen for the combinations $\lambda = \sum_i c_i x_i$ of the search. There
/// $L_{\mathrm{ad}_f^k g} \lambda = \sum_i c_i (\mathrm{ad}_f^k g)_i$, and when the enclosure of
/// that sum excludes 0 (every entry defined there) it is not identically zero: $\lambda$ fails,
/// a proof, so the exact check is skipped. Any other outcome leaves the candidate to the exact
/// check, so the search finds exactly the same outputs.
struct ChainAtPoint {
    /// `fields[k][i]`: the enclosure of $(\mathrm{ad}_f^k g)_i$ at the point.
    fields: Vec<Vec<brunovsky_sym::Enclosure>>,
}

/// The screening point's coordinates: fixed, irrational-looking, away from the usual special
/// values (0, 1, multiples of pi/2).
const SCREEN_POINT: [f64; MAX_COMBINATION_STATES] = [0.5317, -0.6143, 0.7389, -0.3521, 0.4271, -0.2963];

impl ChainAtPoint {
    fn new(sys: &ControlAffine, chain: &[Vec<Expr>]) -> Option<Self> {
        let n = sys.n();
        if n < 2 || n > SCREEN_POINT.len() {
            return None;
        }
        let bound = sys.bound_values();
        let exprs: Vec<Expr> = chain[..n - 1]
            .iter()
            .flatten()
            .map(|e| {
                if bound.is_empty() {
                    e.clone()
                } else {
                    e.subs(&bound)
                }
            })
            .collect();
        // a parameter without a value is not an input: no screen
        let prog = brunovsky_sym::IntervalProgram::new(&exprs, &sys.states).ok()?;
        let point: Vec<brunovsky_sym::Interval> = SCREEN_POINT[..n]
            .iter()
            .map(|&v| brunovsky_sym::Interval::point(v))
            .collect();
        let values = prog.eval(&point);
        Some(Self {
            fields: values.chunks(n).map(<[_]>::to_vec).collect(),
        })
    }

    /// `true` when some $\sum_i c_i (\mathrm{ad}_f^k g)_i$, $k < n-1$, is certainly nonzero at
    /// the point.
    fn proves_failure(&self, coeffs: &[i64]) -> bool {
        self.fields.iter().any(|field| {
            let mut sum = brunovsky_sym::Interval::point(0.0);
            for (e, &c) in field.iter().zip(coeffs) {
                if c == 0 {
                    continue;
                }
                if !e.continuous {
                    return false;
                }
                sum = sum.add(e.value.scale(c as f64));
            }
            !sum.contains_zero()
        })
    }
}
