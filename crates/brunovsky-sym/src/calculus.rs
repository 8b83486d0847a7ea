//! Queries, derivatives, substitution and numeric evaluation, all memoized over the DAG so
//! shared subexpressions are visited once.

use std::cell::RefCell;
use std::collections::{BTreeSet, HashMap};

use rustc_hash::{FxHashMap, FxHashSet};

use crate::SymError;
use crate::expr::{Expr, Func, Node, Rational, Symbol};

fn sym_mask(s: &Symbol) -> u64 {
    Expr::symbol(s).mask()
}

impl Expr {
    /// The exact rational value, when `self` is an exact constant.
    pub fn as_rational(&self) -> Option<Rational> {
        match self.node() {
            Node::Rat(r) => Some(*r),
            _ => None,
        }
    }
    /// The value of a constant expression (no free symbols; `pi`, `sqrt(2)`, `sin(1)` included),
    /// or `None` when it has symbols or is undefined.
    pub fn as_f64(&self) -> Option<f64> {
        match self.node() {
            Node::Rat(r) => Some(r.to_f64()),
            Node::Float(f) => Some(*f),
            _ if self.mask() == 0 => self.eval(&HashMap::new()).ok(),
            _ => None,
        }
    }
    /// Whether `self` is the canonical constant `0` (structural; see [`Expr::is_zero`] for the
    /// mathematical test).
    pub fn is_exact_zero(&self) -> bool {
        matches!(self.node(), Node::Rat(r) if r.is_zero())
    }
    /// The symbol, when `self` is a bare symbol.
    pub fn as_symbol(&self) -> Option<&Symbol> {
        match self.node() {
            Node::Sym(s) => Some(s),
            _ => None,
        }
    }
    /// The children of this node (arguments, terms, factors, base).
    pub fn children(&self) -> &[Expr] {
        match self.node() {
            Node::Add(v) | Node::Mul(v) => v,
            Node::Pow(b, _) | Node::Func(_, b) => std::slice::from_ref(b),
            _ => &[],
        }
    }
    /// The set of symbols occurring in `self`, sorted by name.
    pub fn free_symbols(&self) -> BTreeSet<Symbol> {
        Expr::free_symbols_of(std::slice::from_ref(self))
    }

    /// The symbols occurring in any of `exprs`, one pass over their shared DAG (a node
    /// shared by several of them is visited once).
    pub fn free_symbols_of(exprs: &[Expr]) -> BTreeSet<Symbol> {
        let mut out = BTreeSet::new();
        let mut seen = FxHashSet::default();
        let mut stack: Vec<&Expr> = exprs.iter().collect();
        while let Some(e) = stack.pop() {
            if e.mask() == 0 || !seen.insert(e.ptr()) {
                continue;
            }
            if let Node::Sym(s) = e.node() {
                out.insert(s.clone());
            }
            stack.extend(e.children().iter());
        }
        out
    }
    /// Whether the symbol `s` occurs in `self`.
    pub fn depends_on(&self, s: &Symbol) -> bool {
        let m = sym_mask(s);
        let mut seen = FxHashSet::default();
        let mut stack = vec![self];
        while let Some(e) = stack.pop() {
            if e.mask() & m == 0 || !seen.insert(e.ptr()) {
                continue;
            }
            if let Node::Sym(t) = e.node()
                && t == s
            {
                return true;
            }
            stack.extend(e.children().iter());
        }
        false
    }
    /// Whether `self` is an entire function of its symbols: defined and finite at every
    /// finite value of them. True for numbers, $\pi$, symbols, sums and products of entire
    /// expressions, powers with a non-negative integer exponent, and $\sin$, $\cos$, $\exp$,
    /// $|\cdot|$ of an entire argument; false for a negative or fractional power (a pole or a
    /// branch point), $\tan$ and $\ln$. A `true` answer is exact (no expression that can be
    /// undefined is called entire); `false` only means "not shown entire".
    pub fn is_entire(&self) -> bool {
        Expr::all_entire(std::slice::from_ref(self))
    }

    /// [`Expr::is_entire`] for every one of `exprs` (shared nodes visited once).
    pub fn all_entire(exprs: &[Expr]) -> bool {
        let mut seen = FxHashSet::default();
        let mut stack: Vec<&Expr> = exprs.iter().collect();
        while let Some(e) = stack.pop() {
            if !seen.insert(e.ptr()) {
                continue;
            }
            match e.node() {
                Node::Float(v) if !v.is_finite() => return false,
                Node::Rat(_) | Node::Float(_) | Node::Pi | Node::Sym(_) => {}
                Node::Add(v) | Node::Mul(v) => stack.extend(v.iter()),
                Node::Pow(b, k) => {
                    if !k.is_integer() || k.is_negative() {
                        return false;
                    }
                    stack.push(b);
                }
                Node::Func(f, a) => match f {
                    Func::Sin | Func::Cos | Func::Exp | Func::Abs => stack.push(a),
                    Func::Tan | Func::Ln => return false,
                },
            }
        }
        true
    }

    /// The number of distinct nodes of the DAG under `self` (shared subexpressions count once).
    pub fn node_count(&self) -> usize {
        Expr::node_count_of(std::slice::from_ref(self))
    }

    /// The number of distinct nodes of the DAG under all of `exprs` (a node shared by several
    /// of them counts once).
    pub fn node_count_of(exprs: &[Expr]) -> usize {
        count_nodes(exprs, usize::MAX)
    }

    /// `self.node_count() > limit`, decided without visiting more than `limit + 1` distinct
    /// nodes (the cheap size test before an expensive step on a DAG that may be huge).
    ///
    /// # Examples
    /// ```
    /// use brunovsky_sym::parse;
    /// let e = parse("sin(x) + x^2").unwrap(); // nodes: +, sin, x, x^2
    /// assert!(e.node_count_exceeds(3));
    /// assert!(!e.node_count_exceeds(4));
    /// ```
    pub fn node_count_exceeds(&self, limit: usize) -> bool {
        count_nodes(std::slice::from_ref(self), limit.saturating_add(1)) > limit
    }

    /// The partial derivative $\partial e / \partial x$, by the sum, product, power and chain
    /// rules:
    /// $(x^n)' = n x^{n-1}$, $\sin' = \cos$, $\cos' = -\sin$, $\tan' = 1 + \tan^2$, $\exp' = \exp$,
    /// $\ln'(u) = 1/u$, $|u|' = u/|u|$. Memoized over the DAG.
    ///
    /// # Examples
    /// ```
    /// use brunovsky_sym::{Expr, Symbol};
    /// let x = Symbol::new("x");
    /// let e = Expr::symbol(&x).powi(3) + Expr::symbol(&x).sin();
    /// assert_eq!(e.diff(&x), Expr::int(3) * Expr::symbol(&x).powi(2) + Expr::symbol(&x).cos());
    /// ```
    pub fn diff(&self, x: &Symbol) -> Expr {
        with_diff_memo(|memo| diff_rec(self, x, sym_mask(x), memo))
    }

    /// Simultaneous substitution $e[s_i \mapsto v_i]$ (a replacement is not substituted again),
    /// re-canonicalized. Substituting `0` into a negative power keeps `0^-n` unevaluated (its
    /// [`Expr::eval`] is a [`SymError::DomainError`]); check `is_exact_zero` of denominators first
    /// where that matters.
    ///
    /// # Examples
    /// ```
    /// use brunovsky_sym::{Expr, Symbol};
    /// use std::collections::HashMap;
    /// let (x, y) = (Symbol::new("x"), Symbol::new("y"));
    /// let e = Expr::symbol(&x) + Expr::symbol(&y);
    /// let m = HashMap::from([(x.clone(), Expr::symbol(&y)), (y.clone(), Expr::symbol(&x))]);
    /// assert_eq!(e.subs(&m), e);
    /// ```
    pub fn subs(&self, map: &HashMap<Symbol, Expr>) -> Expr {
        let mut m = 0u64;
        let mut smap = FxHashMap::default();
        for (s, v) in map {
            let se = Expr::symbol(s);
            m |= se.mask();
            smap.insert(se.ptr(), (se, v.clone()));
        }
        let mut memo = FxHashMap::default();
        subs_rec(self, m, &smap, &mut memo)
    }

    /// Numeric value at the point `bindings`. An unbound symbol is [`SymError::UnboundSymbol`];
    /// `ln` of $\le 0$, even roots of negatives, division by zero and non-finite results are
    /// [`SymError::DomainError`].
    ///
    /// # Examples
    /// ```
    /// use brunovsky_sym::{Expr, Symbol};
    /// use std::collections::HashMap;
    /// let x = Symbol::new("x");
    /// let e = Expr::symbol(&x).powi(2) + 1;
    /// assert_eq!(e.eval(&HashMap::from([(x, 3.0)])).unwrap(), 10.0);
    /// assert!(Expr::sym("nobody").eval(&HashMap::new()).is_err());
    /// ```
    pub fn eval(&self, bindings: &HashMap<Symbol, f64>) -> Result<f64, SymError> {
        let mut memo = FxHashMap::default();
        eval_rec(self, bindings, &mut memo)
    }
}

/// The distinct nodes under `exprs`, counting stops at `stop`.
fn count_nodes(exprs: &[Expr], stop: usize) -> usize {
    let mut seen = FxHashSet::default();
    let mut stack: Vec<&Expr> = exprs.iter().collect();
    while let Some(e) = stack.pop() {
        if seen.insert(e.ptr()) {
            if seen.len() >= stop {
                break;
            }
            stack.extend(e.children().iter());
        }
    }
    seen.len()
}

/// Derivatives already taken on this thread: `(node address, symbol address) -> (node, d node / d symbol)`.
/// The stored node keeps its address from being reused while the entry lives (symbols are
/// interned for the life of the process). Shared across calls, so the Jacobian of
/// `ad_f^(k+1) g` reuses the derivatives of the `ad_f^k g` subexpressions it contains.
type DiffMemo = FxHashMap<(usize, usize), (Expr, Expr)>;

/// The derivative memo is cleared when it holds more entries than this (about 100 MB with the
/// nodes it keeps alive), so a long-running process does not keep every DAG it ever saw.
pub const DIFF_MEMO_MAX_ENTRIES: usize = 1 << 21;

thread_local! {
    static DIFF_MEMO: RefCell<DiffMemo> = RefCell::new(DiffMemo::default());
}

/// Runs `f` with this thread's derivative memo (taken out of the thread-local while `f` runs,
/// so a nested call sees an empty memo and stays correct).
fn with_diff_memo<T>(f: impl FnOnce(&mut DiffMemo) -> T) -> T {
    let mut memo = DIFF_MEMO.with(|m| std::mem::take(&mut *m.borrow_mut()));
    if memo.len() > DIFF_MEMO_MAX_ENTRIES {
        memo = DiffMemo::default();
    }
    let out = f(&mut memo);
    DIFF_MEMO.with(|m| *m.borrow_mut() = memo);
    out
}

/// Drops this thread's memo of derivatives (see [`Expr::diff`]); results are unchanged, only
/// memory is returned. Call it after a large derivation in a long-running process.
pub fn clear_diff_memo() {
    DIFF_MEMO.with(|m| *m.borrow_mut() = DiffMemo::default());
}

fn diff_rec(e: &Expr, x: &Symbol, m: u64, memo: &mut DiffMemo) -> Expr {
    if e.mask() & m == 0 {
        return Expr::zero();
    }
    let key = (e.ptr(), x.ptr());
    if let Some((_, d)) = memo.get(&key) {
        return d.clone();
    }
    let d = match e.node() {
        Node::Rat(_) | Node::Float(_) | Node::Pi => Expr::zero(),
        Node::Sym(s) => {
            if s == x {
                Expr::one()
            } else {
                Expr::zero()
            }
        }
        Node::Add(v) => Expr::sum(v.iter().map(|t| diff_rec(t, x, m, memo)).collect::<Vec<_>>()),
        Node::Mul(v) => {
            let mut terms = Vec::new();
            for i in 0..v.len() {
                let di = diff_rec(&v[i], x, m, memo);
                if di.is_exact_zero() {
                    continue;
                }
                let others = v
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| *j != i)
                    .map(|(_, f)| f.clone());
                terms.push(Expr::product(std::iter::once(di).chain(others)));
            }
            Expr::sum(terms)
        }
        Node::Pow(b, k) => {
            let db = diff_rec(b, x, m, memo);
            let km1 = k
                .checked_sub(&Rational::ONE)
                .expect("exponent - 1 overflows i128");
            Expr::product([Expr::from_rational(*k), Expr::pow_rat(b, km1), db])
        }
        Node::Func(f, a) => {
            let da = diff_rec(a, x, m, memo);
            let outer = match f {
                Func::Sin => a.cos(),
                Func::Cos => -a.sin(),
                Func::Tan => Expr::one() + a.tan().powi(2),
                Func::Exp => e.clone(),
                Func::Ln => Expr::pow_rat(a, Rational::MINUS_ONE),
                Func::Abs => a * Expr::pow_rat(e, Rational::MINUS_ONE),
            };
            outer * da
        }
    };
    memo.insert(key, (e.clone(), d.clone()));
    d
}

fn subs_rec(
    e: &Expr,
    m: u64,
    smap: &FxHashMap<usize, (Expr, Expr)>,
    memo: &mut FxHashMap<usize, (Expr, Expr)>,
) -> Expr {
    if e.mask() & m == 0 {
        return e.clone();
    }
    if let Some((_, v)) = smap.get(&e.ptr()) {
        return v.clone();
    }
    if let Some((_, r)) = memo.get(&e.ptr()) {
        return r.clone();
    }
    let r = match e.node() {
        Node::Rat(_) | Node::Float(_) | Node::Pi | Node::Sym(_) => e.clone(),
        Node::Add(v) => Expr::sum(v.iter().map(|t| subs_rec(t, m, smap, memo)).collect::<Vec<_>>()),
        Node::Mul(v) => Expr::product(v.iter().map(|t| subs_rec(t, m, smap, memo)).collect::<Vec<_>>()),
        Node::Pow(b, k) => {
            let nb = subs_rec(b, m, smap, memo);
            // substituting 0 into x^-1 has no value: the power 0^-1 is kept unevaluated (its
            // `eval` is a DomainError) rather than panicking or inventing a number
            Expr::checked_pow_rat(&nb, *k).unwrap_or_else(|_| crate::expr::intern(Node::Pow(nb, *k)))
        }
        Node::Func(f, a) => Expr::func(*f, &subs_rec(a, m, smap, memo)),
    };
    memo.insert(e.ptr(), (e.clone(), r.clone()));
    r
}

fn eval_rec(e: &Expr, b: &HashMap<Symbol, f64>, memo: &mut FxHashMap<usize, f64>) -> Result<f64, SymError> {
    match e.node() {
        Node::Rat(r) => return Ok(r.to_f64()),
        Node::Float(f) if f.is_finite() => return Ok(*f),
        Node::Float(f) => {
            return Err(SymError::NonFinite {
                what: "float constant (overflowed)".into(),
                value: *f,
            });
        }
        Node::Pi => return Ok(std::f64::consts::PI),
        Node::Sym(s) => {
            return b.get(s).copied().ok_or_else(|| SymError::UnboundSymbol {
                name: s.name().to_string(),
            });
        }
        _ => {}
    }
    if let Some(v) = memo.get(&e.ptr()) {
        return Ok(*v);
    }
    let v = match e.node() {
        Node::Add(v) => {
            let mut s = 0.0;
            for t in v.iter() {
                s += eval_rec(t, b, memo)?;
            }
            s
        }
        Node::Mul(v) => {
            let mut s = 1.0;
            for t in v.iter() {
                s *= eval_rec(t, b, memo)?;
            }
            s
        }
        Node::Pow(base, k) => {
            let x = eval_rec(base, b, memo)?;
            pow_f64(x, *k).ok_or_else(|| SymError::DomainError {
                expr: e.to_text(),
                value: x,
            })?
        }
        Node::Func(f, a) => {
            let x = eval_rec(a, b, memo)?;
            if *f == Func::Ln && x <= 0.0 {
                return Err(SymError::DomainError {
                    expr: e.to_text(),
                    value: x,
                });
            }
            f.apply_f64(x)
        }
        _ => unreachable!("leaves handled above"),
    };
    if !v.is_finite() {
        return Err(SymError::DomainError {
            expr: e.to_text(),
            value: v,
        });
    }
    memo.insert(e.ptr(), v);
    Ok(v)
}

/// $x^k$ in `f64`: `powi` for integers, `sqrt` for halves, `None` outside the real domain.
pub(crate) fn pow_f64(x: f64, k: Rational) -> Option<f64> {
    if k.is_integer() {
        if x == 0.0 && k.is_negative() {
            return None;
        }
        return Some(match i32::try_from(k.numer()) {
            Ok(n) => x.powi(n),
            Err(_) => x.powf(k.to_f64()),
        });
    }
    // fractional powers are defined for x >= 0 only (as IEEE powf), odd roots included
    if x < 0.0 || (x == 0.0 && k.is_negative()) {
        return None;
    }
    if k.denom() == 2 {
        let s = x.sqrt();
        // x^(n/2) = sqrt(x)^n
        if let Ok(n) = i32::try_from(k.numer()) {
            return Some(s.powi(n));
        }
    }
    Some(x.powf(k.to_f64()))
}

/// The gradient $\nabla e = (\partial e/\partial v_1, \dots, \partial e/\partial v_n)$.
pub fn gradient(e: &Expr, vars: &[Symbol]) -> Vec<Expr> {
    vars.iter().map(|v| e.diff(v)).collect()
}

/// The Jacobian $J_{ij} = \partial e_i / \partial v_j$ (rows = `es`, columns = `vars`), with
/// one derivative memo per variable shared across all rows.
pub fn jacobian(es: &[Expr], vars: &[Symbol]) -> Vec<Vec<Expr>> {
    let mut rows: Vec<Vec<Expr>> = es.iter().map(|_| Vec::with_capacity(vars.len())).collect();
    with_diff_memo(|memo| {
        for v in vars {
            let m = sym_mask(v);
            for (i, e) in es.iter().enumerate() {
                rows[i].push(diff_rec(e, v, m, memo));
            }
        }
    });
    rows
}
