//! Lie derivatives and Lie brackets of vector fields given as expressions.
//!
//! Conventions (fixed project-wide, see `ARCHITECTURE.md`):
//!
//! * $L_f h = \frac{\partial h}{\partial x} f = \sum_i \frac{\partial h}{\partial x_i} f_i$, $L_f^0 h = h$;
//! * $[f, g] = \frac{\partial g}{\partial x} f - \frac{\partial f}{\partial x} g$;
//! * $\mathrm{ad}_f^0 g = g$, $\mathrm{ad}_f^k g = [f, \mathrm{ad}_f^{k-1} g]$.
//!
//! Every result of moderate size is passed through `Expr::simplify` so that chains stay small
//! (see [`TIDY_NODE_LIMIT`]).

use brunovsky_sym::{Expr, Symbol};

/// Expressions with more DAG nodes than this are not simplified by the derivations: their
/// expanded forms are larger than the shared DAG, and every decision on them is made by the
/// randomized identity test, which needs no normal form.
pub const TIDY_NODE_LIMIT: usize = 200;

/// The expansion budget (monomial products per candidate form) of the derivations' simplify.
pub const TIDY_BUDGET: usize = 1_000;

/// Brings an expression to the small canonical form used throughout the crate
/// (`Expr::simplify_within` [`TIDY_BUDGET`]), when it has at most [`TIDY_NODE_LIMIT`] DAG nodes; larger ones stay as
/// they are.
pub(crate) fn tidy(e: Expr) -> Expr {
    if e.node_count_exceeds(TIDY_NODE_LIMIT) {
        return e;
    }
    e.simplify_within(TIDY_BUDGET)
}

#[track_caller]
fn check_len(what: &str, got: usize, n: usize) {
    assert!(got == n, "{what} has {got} entries but there are {n} states");
}

/// The Lie derivative $L_f h = \sum_i \frac{\partial h}{\partial x_i} f_i$.
///
/// # Panics
/// When `field.len() != states.len()`.
///
/// # Examples
/// ```
/// use brunovsky_lie::lie_derivative;
/// use brunovsky_sym::{Expr, Symbol};
/// let x = [Symbol::new("x1"), Symbol::new("x2")];
/// let f = [Expr::sym("x2"), -Expr::sym("x1")];
/// // L_f (x1^2 + x2^2) = 2 x1 x2 - 2 x2 x1 = 0
/// let h = Expr::sym("x1").powi(2) + Expr::sym("x2").powi(2);
/// assert!(lie_derivative(&h, &f, &x).is_exact_zero());
/// ```
#[track_caller]
pub fn lie_derivative(h: &Expr, field: &[Expr], states: &[Symbol]) -> Expr {
    check_len("the vector field", field.len(), states.len());
    tidy(lie_derivative_raw(h, field, states))
}

/// $\sum_i \frac{\partial h}{\partial x_i} f_i$ as built, not simplified.
fn lie_derivative_raw(h: &Expr, field: &[Expr], states: &[Symbol]) -> Expr {
    let mut terms = Vec::with_capacity(states.len());
    for (x, fi) in states.iter().zip(field) {
        if fi.is_exact_zero() {
            continue;
        }
        let d = h.diff(x);
        if d.is_exact_zero() {
            continue;
        }
        terms.push(d * fi);
    }
    Expr::sum(terms)
}

/// The Jacobian-vector product $\frac{\partial v}{\partial x} w$ (component $i$
/// is $L_w v_i$).
#[track_caller]
pub fn jacobian_times(v: &[Expr], w: &[Expr], states: &[Symbol]) -> Vec<Expr> {
    check_len("the vector field", v.len(), states.len());
    v.iter().map(|vi| lie_derivative(vi, w, states)).collect()
}

/// The Lie bracket $[f, g] = \frac{\partial g}{\partial x} f - \frac{\partial f}{\partial x} g$.
///
/// # Panics
/// When `f` or `g` does not have one entry per state.
///
/// # Examples
/// ```
/// use brunovsky_lie::lie_bracket;
/// use brunovsky_sym::{Expr, Symbol};
/// let x = [Symbol::new("x1"), Symbol::new("x2")];
/// // f = (x2, 0), g = (0, 1): [f, g] = -(df/dx) g = (-1, 0)
/// let f = [Expr::sym("x2"), Expr::zero()];
/// let g = [Expr::zero(), Expr::one()];
/// let b = lie_bracket(&f, &g, &x);
/// assert_eq!(b[0], Expr::int(-1));
/// assert!(b[1].is_exact_zero());
/// ```
#[track_caller]
pub fn lie_bracket(f: &[Expr], g: &[Expr], states: &[Symbol]) -> Vec<Expr> {
    check_len("f", f.len(), states.len());
    check_len("g", g.len(), states.len());
    BracketTable::new(vec![f.to_vec(), g.to_vec()], states.to_vec()).bracket(0, 1)
}

/// $J w$ entry by entry: $\sum_k J_{rk} w_k$ (zero terms skipped), as [`lie_derivative`] builds it.
fn jacobian_apply(j: &[Vec<Expr>], w: &[Expr]) -> Vec<Expr> {
    j.iter()
        .map(|row| {
            Expr::sum(
                row.iter()
                    .zip(w)
                    .filter(|(d, wk)| !d.is_exact_zero() && !wk.is_exact_zero())
                    .map(|(d, wk)| d * wk)
                    .collect::<Vec<_>>(),
            )
        })
        .collect()
}

/// Lie brackets of pairs of fields, each field's Jacobian computed once and kept: a bracket
/// is then $J_g f - J_f g$, products and sums only ([`lie_bracket`] is one such bracket).
#[derive(Debug, Clone)]
pub struct BracketTable {
    states: Vec<Symbol>,
    fields: Vec<Vec<Expr>>,
    jac: Vec<Option<Vec<Vec<Expr>>>>,
}

impl BracketTable {
    /// A table over `fields` in coordinates `states`.
    ///
    /// # Panics
    /// When a field does not have one entry per state.
    #[track_caller]
    pub fn new(fields: Vec<Vec<Expr>>, states: Vec<Symbol>) -> Self {
        for v in &fields {
            check_len("a field", v.len(), states.len());
        }
        let jac = vec![None; fields.len()];
        BracketTable { states, fields, jac }
    }

    /// Appends a field; returns its index.
    ///
    /// # Panics
    /// When the field does not have one entry per state.
    #[track_caller]
    pub fn push(&mut self, v: Vec<Expr>) -> usize {
        check_len("a field", v.len(), self.states.len());
        self.fields.push(v);
        self.jac.push(None);
        self.fields.len() - 1
    }

    /// The field at index `i`.
    pub fn field(&self, i: usize) -> &[Expr] {
        &self.fields[i]
    }

    fn ensure_jacobian(&mut self, i: usize) {
        if self.jac[i].is_none() {
            self.jac[i] = Some(brunovsky_sym::jacobian(&self.fields[i], &self.states));
        }
    }

    /// $[v_i, v_j] = \frac{\partial v_j}{\partial x} v_i - \frac{\partial v_i}{\partial x} v_j$, each entry simplified.
    pub fn bracket(&mut self, i: usize, j: usize) -> Vec<Expr> {
        self.ensure_jacobian(i);
        self.ensure_jacobian(j);
        let jac = |k: usize| self.jac[k].as_deref().expect("computed above");
        let a = jacobian_apply(jac(j), &self.fields[i]);
        let b = jacobian_apply(jac(i), &self.fields[j]);
        a.into_iter().zip(b).map(|(x, y)| tidy(x - y)).collect()
    }
}

/// The chain $(\mathrm{ad}_f^0 g, \mathrm{ad}_f^1 g, \dots, \mathrm{ad}_f^k g)$ ($k+1$ fields).
///
/// # Panics
/// When `f` or `g` does not have one entry per state.
#[track_caller]
pub fn ad_chain(f: &[Expr], g: &[Expr], k: usize, states: &[Symbol]) -> Vec<Vec<Expr>> {
    let mut table = BracketTable::new(vec![f.to_vec()], states.to_vec());
    let mut last = table.push(g.iter().cloned().map(tidy).collect());
    for _ in 0..k {
        let next = table.bracket(0, last);
        last = table.push(next);
    }
    (1..=last).map(|i| table.field(i).to_vec()).collect()
}

/// Memoized Lie derivatives of one function $h$ along a drift $f$:
/// $L_f^0 h = h$, $L_f^{k} h = L_f (L_f^{k-1} h)$, each computed once.
///
/// # Examples
/// ```
/// use brunovsky_lie::LieChain;
/// use brunovsky_sym::{Expr, Symbol};
/// let x = vec![Symbol::new("x1"), Symbol::new("x2")];
/// let f = vec![Expr::sym("x2"), Expr::zero()];
/// let mut c = LieChain::new(Expr::sym("x1"), f, x);
/// assert_eq!(c.lf(1), &Expr::sym("x2"));
/// assert!(c.lf(2).is_exact_zero());
/// // L_g L_f h with g = (0, 1) is 1
/// assert_eq!(c.lg_lf(&[Expr::zero(), Expr::one()], 1), Expr::one());
/// ```
#[derive(Debug, Clone)]
pub struct LieChain {
    states: Vec<Symbol>,
    f: Vec<Expr>,
    chain: Vec<Expr>,
}

impl LieChain {
    /// A chain for `h` along `f` in coordinates `states`.
    ///
    /// # Panics
    /// When `f.len() != states.len()`.
    #[track_caller]
    pub fn new(h: Expr, f: Vec<Expr>, states: Vec<Symbol>) -> Self {
        check_len("f", f.len(), states.len());
        Self {
            states,
            f,
            chain: vec![tidy(h)],
        }
    }

    /// $L_f^k h$ (computed on first use, then cached).
    pub fn lf(&mut self, k: usize) -> &Expr {
        while self.chain.len() <= k {
            let next = lie_derivative(self.chain.last().expect("non-empty"), &self.f, &self.states);
            self.chain.push(next);
        }
        &self.chain[k]
    }

    /// $L_g L_f^k h$.
    ///
    /// # Panics
    /// When `g.len()` differs from the number of states.
    #[track_caller]
    pub fn lg_lf(&mut self, g: &[Expr], k: usize) -> Expr {
        let states = self.states.clone();
        lie_derivative(self.lf(k), g, &states)
    }

    /// The cached derivatives $L_f^0 h, \dots$ computed so far.
    pub fn computed(&self) -> &[Expr] {
        &self.chain
    }
}

/// The Jacobian $\partial e_i / \partial x_j$ (rows = expressions), simplified.
pub fn jacobian_of(es: &[Expr], states: &[Symbol]) -> Vec<Vec<Expr>> {
    es.iter()
        .map(|e| states.iter().map(|x| tidy(e.diff(x))).collect())
        .collect()
}

/// Matrices up to this size have every minor of [`determinant`] simplified (textbook-sized
/// formulas); larger ones keep the minors as shared DAG nodes and simplify only the result.
pub const SIMPLIFIED_MINORS_UP_TO: usize = 4;

/// Determinant of a square matrix of expressions (rows), by Laplace expansion
/// along rows with the minors of each column subset memoized ($O(n\,2^n)$
/// products of DAG nodes, never expanded into monomials). Up to
/// [`SIMPLIFIED_MINORS_UP_TO`] rows every minor is simplified; the result is
/// always passed through the budgeted `Expr::simplify` (a large determinant
/// comes back as its DAG, whose zero test is the randomized one of
/// `brunovsky-sym`).
///
/// # Panics
/// When the matrix is not square, or has more than 24 rows.
#[track_caller]
pub fn determinant(rows: &[Vec<Expr>]) -> Expr {
    let n = rows.len();
    assert!(
        rows.iter().all(|r| r.len() == n),
        "determinant of a non-square matrix"
    );
    assert!(n <= 24, "determinant of a {n} x {n} matrix: at most 24 rows");
    if n == 0 {
        return Expr::one();
    }
    // the derivation asks for the same determinant several times (det M, then the rank of M,
    // the minors of Delta for the rank and for the singular-set scan): a pure function of the
    // (interned) entries, so it is computed once per thread
    let key: Vec<Expr> = rows.concat();
    if let Some(d) = DETERMINANTS.with(|m| m.borrow().get(&key).cloned()) {
        return d;
    }
    let d = determinant_uncached(rows);
    DETERMINANTS.with(|m| {
        let mut m = m.borrow_mut();
        if m.len() >= DETERMINANT_MEMO_ENTRIES {
            m.clear();
        }
        m.insert(key, d.clone());
    });
    d
}

/// Determinants kept by [`determinant`]'s per-thread memo before it is cleared.
const DETERMINANT_MEMO_ENTRIES: usize = 256;

thread_local! {
    static DETERMINANTS: std::cell::RefCell<std::collections::HashMap<Vec<Expr>, Expr>> =
        std::cell::RefCell::new(std::collections::HashMap::new());
}

fn determinant_uncached(rows: &[Vec<Expr>]) -> Expr {
    let n = rows.len();
    let small = n <= SIMPLIFIED_MINORS_UP_TO;
    // minors[mask] = det of the submatrix of rows n-|mask|..n and columns in mask
    let mut minors: std::collections::HashMap<u32, Expr> = std::collections::HashMap::new();
    minors.insert(0, Expr::one());
    for size in 1..=n {
        let row = n - size;
        let masks: Vec<u32> = (0u32..(1u32 << n))
            .filter(|m| m.count_ones() as usize == size)
            .collect();
        for mask in masks {
            let mut terms = Vec::with_capacity(size);
            let mut sign_pos = 0usize;
            for c in 0..n {
                if mask & (1 << c) == 0 {
                    continue;
                }
                let a = &rows[row][c];
                if !a.is_exact_zero() {
                    let sub = &minors[&(mask & !(1 << c))];
                    if !sub.is_exact_zero() {
                        let term = a * sub;
                        terms.push(if sign_pos.is_multiple_of(2) { term } else { -term });
                    }
                }
                sign_pos += 1;
            }
            let acc = Expr::sum(terms);
            // intermediate minors are only expanded (one canonical form, cheap at this size);
            // the full minor is tidied once below
            let acc = if small && size < n {
                acc.expand_within(TIDY_BUDGET).unwrap_or(acc)
            } else {
                acc
            };
            minors.insert(mask, acc);
        }
        // free the minors of the size before last: they are no longer needed
        minors.retain(|m, _| m.count_ones() as usize >= size);
    }
    let d = minors.remove(&((1u32 << n) - 1)).expect("full minor computed");
    tidy(d)
}

/// Selects rows and columns of a matrix of expressions.
pub(crate) fn submatrix(rows: &[Vec<Expr>], r: &[usize], c: &[usize]) -> Vec<Vec<Expr>> {
    r.iter()
        .map(|&i| c.iter().map(|&j| rows[i][j].clone()).collect())
        .collect()
}

/// The number of `k`-subsets of `0..n`, $\binom{n}{k}$, saturating at `usize::MAX`: what
/// [`subsets`] would build, counted first so that a budget is checked before a combinatorial
/// list is materialized ($\binom{48}{12} \approx 7 \cdot 10^{10}$ for the 12 x 48
/// controllability matrix of a 12-state, 4-input system).
pub(crate) fn subset_count(n: usize, k: usize) -> usize {
    if k > n {
        return 0;
    }
    let k = k.min(n - k);
    let mut c: u128 = 1;
    for i in 0..k {
        // c * (n - i) / (i + 1) is exact at every step (a binomial coefficient)
        c = c * (n - i) as u128 / (i + 1) as u128;
        if c > usize::MAX as u128 {
            return usize::MAX;
        }
    }
    c as usize
}

/// The number of `s x s` minors of an `nr x nc` matrix, saturating.
pub(crate) fn minor_count(nr: usize, nc: usize, s: usize) -> usize {
    subset_count(nr, s).saturating_mul(subset_count(nc, s))
}

/// All `k`-subsets of `0..n` in lexicographic order.
pub(crate) fn subsets(n: usize, k: usize) -> Vec<Vec<usize>> {
    let mut out = vec![];
    let mut cur = vec![];
    fn rec(start: usize, n: usize, k: usize, cur: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
        if cur.len() == k {
            out.push(cur.clone());
            return;
        }
        for i in start..n {
            if n - i < k - cur.len() {
                break;
            }
            cur.push(i);
            rec(i + 1, n, k, cur, out);
            cur.pop();
        }
    }
    rec(0, n, k, &mut cur, &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subsets_count() {
        assert_eq!(subsets(4, 2).len(), 6);
        assert_eq!(subsets(4, 0), vec![Vec::<usize>::new()]);
        assert_eq!(subsets(3, 3), vec![vec![0, 1, 2]]);
        for n in 0..12 {
            for k in 0..=n + 1 {
                assert_eq!(subset_count(n, k), subsets(n, k).len(), "C({n}, {k})");
            }
        }
        assert_eq!(subset_count(48, 12), 69_668_534_468);
        assert_eq!(subset_count(200, 100), usize::MAX);
        assert_eq!(minor_count(12, 48, 12), 69_668_534_468);
        assert_eq!(minor_count(9, 27, 9), 4_686_825);
    }

    #[test]
    fn determinant_of_numbers() {
        let m = |v: &[&[i64]]| -> Vec<Vec<Expr>> {
            v.iter()
                .map(|r| r.iter().map(|&x| Expr::int(x)).collect())
                .collect()
        };
        assert_eq!(determinant(&m(&[&[1, 2], &[3, 4]])), Expr::int(-2));
        assert_eq!(
            determinant(&m(&[&[2, 0, 1], &[1, 3, 2], &[1, 1, 1]])),
            Expr::int(0)
        );
        assert_eq!(
            determinant(&m(&[&[0, 0, 1], &[0, 1, 0], &[1, 0, 0]])),
            Expr::int(-1)
        );
    }
}
