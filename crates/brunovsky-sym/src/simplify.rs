//! Expansion, rational normal form, trigonometric reduction and simplification.
//!
//! * [`Expr::expand`] distributes products over sums and expands positive integer powers of
//!   sums: the result is a sum of monomials $c \prod b_i^{e_i}$ whose bases are symbols,
//!   functions, or (for negative or fractional exponents) expanded sums.
//! * The rational normal form writes $e = N / D$ with $N$ expanded and $D$ a product of
//!   normalized factors (common denominator = least common multiple of the factor multisets).
//! * The trigonometric reduction rewrites $\sin^2 a \to 1 - \cos^2 a$ in an expanded $N$; modulo
//!   the single relation $\sin^2 a + \cos^2 a = 1$ this remainder is unique.

use rustc_hash::FxHashMap as HashMap;
use std::cell::Cell;

use crate::expr::{Expr, Func, Node, Num, Rational, base_exp, looks_negative, split_coef, term_parts};

// ------------------------------------------------------------------------------------------------
// expand
// ------------------------------------------------------------------------------------------------

pub(crate) struct Expander {
    memo: HashMap<Expr, Expr>,
    /// rewrite tan(a) -> sin(a)/cos(a) and sin/cos of linear combinations by addition formulas
    trig: bool,
}

fn terms_of(e: &Expr) -> Vec<Expr> {
    match e.node() {
        Node::Add(v) => v.to_vec(),
        _ => vec![e.clone()],
    }
}

/// The memo of [`Expr::simplify_within`] is cleared when it holds more entries than this.
pub const SIMPLIFY_MEMO_MAX_ENTRIES: usize = 1 << 16;

/// `(node address, budget) -> (node, simplified)`; the stored node keeps its address from being
/// reused while the entry lives.
type SimplifyMemo = rustc_hash::FxHashMap<(usize, usize), (Expr, Expr)>;

thread_local! {
    static SIMPLIFY_MEMO: std::cell::RefCell<SimplifyMemo> = std::cell::RefCell::new(SimplifyMemo::default());
    /// Products of monomials the running expansion may still form (`None`: unbounded).
    static BUDGET: Cell<Option<usize>> = const { Cell::new(None) };
    /// Set when an expansion ran out of [`BUDGET`]: its result is meaningless.
    static EXCEEDED: Cell<bool> = const { Cell::new(false) };
}

/// The default budget of `within_budget` for the exact normal forms behind
/// [`Expr::simplify`] and [`Expr::is_zero`]: this many monomial products.
pub const EXPANSION_BUDGET: usize = 60_000;

/// [`Expr::simplify`] tries no expansion of an expression whose monomial bound
/// ([`monomial_bound`]) is above this: such a form would be too long to read anyway.
pub const SIMPLIFY_MONOMIALS: usize = 4_000;

/// Runs `f` (which expands) allowing at most `products` products of monomials in
/// [`mul_expanded`]; `None` when `f` ran out of them (its result is then discarded, so an
/// expansion that would produce millions of monomials costs at most `products` steps).
/// Nested calls get the smaller of their budget and what is left of the outer one.
pub(crate) fn within_budget<T>(products: usize, f: impl FnOnce() -> T) -> Option<T> {
    let outer = BUDGET.with(|b| b.get());
    let outer_exceeded = EXCEEDED.with(|x| x.replace(false));
    let mine = outer.map_or(products, |o| o.min(products));
    BUDGET.with(|b| b.set(Some(mine)));
    let r = f();
    let left = BUDGET.with(|b| b.get()).unwrap_or(0);
    let exceeded = EXCEEDED.with(|x| x.get());
    // hand what was used back to the outer budget
    BUDGET.with(|b| b.set(outer.map(|o| o.saturating_sub(mine - left))));
    EXCEEDED.with(|x| x.set(outer_exceeded || (exceeded && outer.is_some_and(|o| o <= mine))));
    if exceeded { None } else { Some(r) }
}

/// An upper bound on the number of monomials of the expansion of `e` (saturating): sums add,
/// products multiply, a positive integer power of a sum raises, everything else is one atom
/// (a negative power of a sum is a denominator; its expansion is counted as one atom).
/// One pass over the DAG.
pub(crate) fn monomial_bound(e: &Expr) -> usize {
    fn rec(e: &Expr, memo: &mut HashMap<Expr, usize>) -> usize {
        if let Some(&c) = memo.get(e) {
            return c;
        }
        let c = match e.node() {
            Node::Add(v) => v.iter().fold(0usize, |a, t| a.saturating_add(rec(t, memo))),
            Node::Mul(v) => v.iter().fold(1usize, |a, t| a.saturating_mul(rec(t, memo))),
            Node::Pow(b, k) if k.is_integer() && !k.is_negative() => {
                let t = rec(b, memo);
                let k = u32::try_from(k.numer()).unwrap_or(u32::MAX);
                t.checked_pow(k).unwrap_or(usize::MAX)
            }
            _ => 1,
        };
        memo.insert(e.clone(), c);
        c
    }
    rec(e, &mut HashMap::default())
}

/// Whether a power with a negative integer exponent (a denominator) occurs anywhere in `e`,
/// function arguments included. One pass over the DAG.
///
/// Without one, the rational normal form of `e` is its expansion over the denominator 1: the
/// rationalizer runs the same products as the expander (a sum's terms times the cofactor 1,
/// a function's argument expanded again), so [`Expr::simplify_within`] takes the expansion
/// instead of building it twice.
pub(crate) fn has_denominator(e: &Expr) -> bool {
    fn rec(e: &Expr, seen: &mut rustc_hash::FxHashSet<usize>) -> bool {
        if !seen.insert(e.ptr()) {
            return false;
        }
        match e.node() {
            Node::Add(v) | Node::Mul(v) => v.iter().any(|t| rec(t, seen)),
            Node::Pow(b, k) => (k.is_integer() && k.is_negative()) || rec(b, seen),
            Node::Func(_, a) => rec(a, seen),
            Node::Rat(_) | Node::Float(_) | Node::Pi | Node::Sym(_) => false,
        }
    }
    rec(e, &mut rustc_hash::FxHashSet::default())
}

/// Takes `n` products from the running budget; `false` (and the budget marked exceeded)
/// when there are not that many left.
fn spend(n: usize) -> bool {
    BUDGET.with(|b| match b.get() {
        None => true,
        Some(left) if left >= n && !EXCEEDED.with(|x| x.get()) => {
            b.set(Some(left - n));
            true
        }
        Some(_) => {
            EXCEEDED.with(|x| x.set(true));
            false
        }
    })
}

/// Product of two expanded expressions, expanded.
pub(crate) fn mul_expanded(a: &Expr, b: &Expr) -> Expr {
    let (ta, tb) = (terms_of(a), terms_of(b));
    if ta.len() == 1 && tb.len() == 1 {
        return Expr::product([a.clone(), b.clone()]);
    }
    if !spend(ta.len() * tb.len()) {
        // out of budget: the caller's result is discarded; stop growing it
        return Expr::product([a.clone(), b.clone()]);
    }
    let mut out = Vec::with_capacity(ta.len() * tb.len());
    for x in &ta {
        for y in &tb {
            // a product of monomials may come back as an (already expanded) sum, e.g.
            // (x+1)^2 * (x+1)^-1 = x + 1; Expr::sum flattens it
            out.push(Expr::product([x.clone(), y.clone()]));
        }
    }
    Expr::sum(out)
}

fn pow_expanded(b: &Expr, n: u32) -> Expr {
    // binary powering of an expanded sum
    let mut acc: Option<Expr> = None;
    let mut base = b.clone();
    let mut k = n;
    while k > 0 {
        if k & 1 == 1 {
            acc = Some(match acc {
                None => base.clone(),
                Some(a) => mul_expanded(&a, &base),
            });
        }
        k >>= 1;
        if k > 0 {
            base = mul_expanded(&base, &base);
        }
    }
    acc.unwrap_or_else(Expr::one)
}

impl Expander {
    pub(crate) fn new(trig: bool) -> Self {
        Expander {
            memo: HashMap::default(),
            trig,
        }
    }

    pub(crate) fn run(&mut self, e: &Expr) -> Expr {
        if e.mask() == 0
            && !matches!(
                e.node(),
                Node::Add(_) | Node::Mul(_) | Node::Pow(..) | Node::Func(..)
            )
        {
            return e.clone();
        }
        if let Some(r) = self.memo.get(e) {
            return r.clone();
        }
        let r = match e.node() {
            Node::Rat(_) | Node::Float(_) | Node::Pi | Node::Sym(_) => e.clone(),
            Node::Add(v) => {
                let ts: Vec<Expr> = v.iter().map(|t| self.run(t)).collect();
                Expr::sum(ts)
            }
            Node::Mul(v) => {
                let mut acc = Expr::one();
                for f in v.iter() {
                    let x = self.run(f);
                    acc = mul_expanded(&acc, &x);
                }
                acc
            }
            Node::Pow(b, k) => {
                let eb = self.run(b);
                if k.is_integer() && !k.is_negative() && k.numer() <= 64 && matches!(eb.node(), Node::Add(_))
                {
                    pow_expanded(&eb, k.numer() as u32)
                } else {
                    // (expanded monomial)^k distributes automatically for integer k
                    Expr::pow_rat(&eb, *k)
                }
            }
            Node::Func(f, a) => {
                let ea = self.run(a);
                if self.trig {
                    match f {
                        Func::Tan => {
                            let s = self.trig_of(Func::Sin, &ea);
                            let c = self.trig_of(Func::Cos, &ea);
                            mul_expanded(&s, &Expr::pow_rat(&c, Rational::MINUS_ONE))
                        }
                        Func::Sin | Func::Cos => self.trig_of(*f, &ea),
                        _ => Expr::func(*f, &ea),
                    }
                } else {
                    Expr::func(*f, &ea)
                }
            }
        };
        self.memo.insert(e.clone(), r.clone());
        r
    }

    /// sin / cos of an expanded argument, by the addition formulas when the argument is a sum
    /// of integer multiples of symbols and of $\pi/2$.
    fn trig_of(&mut self, f: Func, a: &Expr) -> Expr {
        let Some(parts) = linear_parts(a) else {
            return Expr::func(f, a);
        };
        // parts: (multiple of pi/2, [(symbol expr, integer coefficient)])
        let (k, syms) = parts;
        // start with angle k*pi/2
        let (mut s, mut c) = match k.rem_euclid(4) {
            0 => (Expr::zero(), Expr::one()),
            1 => (Expr::one(), Expr::zero()),
            2 => (Expr::zero(), Expr::int(-1)),
            _ => (Expr::int(-1), Expr::zero()),
        };
        for (x, n) in syms {
            let (sx, cx) = (Expr::func(Func::Sin, &x), Expr::func(Func::Cos, &x));
            let (sn, cn) = multiple_angle(&sx, &cx, n);
            // sin(A + B) = sA cB + cA sB, cos(A + B) = cA cB - sA sB
            let ns = Expr::sum([mul_expanded(&s, &cn), mul_expanded(&c, &sn)]);
            let nc = Expr::sum([mul_expanded(&c, &cn), -mul_expanded(&s, &sn)]);
            s = ns;
            c = nc;
        }
        if f == Func::Sin { s } else { c }
    }
}

/// `(sin(n x), cos(n x))` expanded in `sin x`, `cos x` for an integer `n`.
fn multiple_angle(sx: &Expr, cx: &Expr, n: i64) -> (Expr, Expr) {
    let m = n.unsigned_abs();
    let (mut s, mut c) = (Expr::zero(), Expr::one());
    for _ in 0..m {
        let ns = Expr::sum([mul_expanded(&s, cx), mul_expanded(&c, sx)]);
        let nc = Expr::sum([mul_expanded(&c, cx), -mul_expanded(&s, sx)]);
        s = ns;
        c = nc;
    }
    if n < 0 { (-s, c) } else { (s, c) }
}

/// `a = k*pi/2 + sum n_i x_i` with integers `k`, `n_i` (|n_i| <= 8) and symbols `x_i`; `None`
/// for any other shape (a bare symbol gives `None` too: nothing to expand).
fn linear_parts(a: &Expr) -> Option<(i64, Vec<(Expr, i64)>)> {
    if a.as_symbol().is_some() {
        return None;
    }
    let mut k = 0i64;
    let mut syms = Vec::new();
    for t in terms_of(a) {
        let (c, fs) = term_parts(&t);
        let Num::R(c) = c else { return None };
        if t.num().is_some() {
            return None;
        }
        if fs.len() != 1 {
            return None;
        }
        match fs[0].node() {
            Node::Sym(_) if c.is_integer() && c.numer().abs() <= 8 => {
                syms.push((fs[0].clone(), c.numer() as i64))
            }
            Node::Pi => {
                let twice = c.checked_mul(&Rational::integer(2))?;
                if !twice.is_integer() {
                    return None;
                }
                k = k.checked_add(i64::try_from(twice.numer()).ok()?)?;
            }
            _ => return None,
        }
    }
    Some((k, syms))
}

impl Expr {
    /// Distribute products over sums and expand positive integer powers of sums, so the result
    /// is a sum of monomials (as a textbook writes $\alpha(x)$). Memoized over the DAG;
    /// functions keep their (expanded) arguments; negative powers of sums stay as denominators.
    ///
    /// # Examples
    /// ```
    /// use brunovsky_sym::parse;
    /// let e = parse("(x + y)^2 - x*(x - 1)").unwrap();
    /// assert_eq!(e.expand(), parse("2*x*y + y^2 + x").unwrap());
    /// ```
    pub fn expand(&self) -> Expr {
        Expander::new(false).run(self)
    }

    /// [`Expr::expand`] within `products` monomial products: `None` when the expansion would
    /// need more (a large derived expression has far more monomials than DAG nodes).
    pub fn expand_within(&self, products: usize) -> Option<Expr> {
        if monomial_bound(self) > products.saturating_mul(4) {
            return None;
        }
        within_budget(products, || self.expand())
    }
}

// ------------------------------------------------------------------------------------------------
// rational normal form
// ------------------------------------------------------------------------------------------------

/// `e = num / den`: `num` expanded, `den` a canonical product of normalized factors.
#[derive(Clone, Debug)]
pub(crate) struct Ratio {
    pub num: Expr,
    pub den: Expr,
}

pub(crate) struct Rationalizer {
    memo: HashMap<Expr, Ratio>,
    pub(crate) expander: Expander,
}

/// Least common multiple of two canonical products of factors (max exponent per base).
fn lcm(a: &Expr, b: &Expr) -> Expr {
    let mut exps: Vec<(Expr, Rational)> = Vec::new();
    for f in term_parts(a).1.iter().chain(term_parts(b).1.iter()) {
        if f.num().is_some() {
            continue;
        }
        let (base, k) = base_exp(f);
        match exps.iter_mut().find(|(x, _)| x == base) {
            Some((_, e)) => {
                if k > *e {
                    *e = k
                }
            }
            None => exps.push((base.clone(), k)),
        }
    }
    Expr::product(exps.into_iter().map(|(b, k)| Expr::pow_rat(&b, k)))
}

impl Rationalizer {
    pub(crate) fn new(trig: bool) -> Self {
        Rationalizer {
            memo: HashMap::default(),
            expander: Expander::new(trig),
        }
    }

    /// Normalize a denominator base `b` (an expanded sum): divide by the coefficient of its
    /// leading term so that `2x + 2` and `-x - 1` both become `x + 1`. Returns `(factor, c)`
    /// with `b = c * factor`.
    fn normalize_base(b: &Expr) -> (Expr, Num) {
        if let Node::Add(v) = b.node() {
            // pull out the common monomial: x*y + x = x*(y + 1)
            let m = common_monomial(v);
            let (b, m) = if m.is_exact_zero() || m == Expr::one() {
                (b.clone(), Expr::one())
            } else {
                let inv = Expr::pow_rat(&m, Rational::MINUS_ONE);
                (
                    Expr::sum(
                        v.iter()
                            .map(|t| Expr::product([t.clone(), inv.clone()]))
                            .collect::<Vec<_>>(),
                    ),
                    m,
                )
            };
            if let Node::Add(v) = b.node()
                && let Some(lead) = v.iter().find(|t| t.num().is_none())
                && let (Num::R(r), _) = split_coef(lead)
                && let Some(inv) = r.checked_recip()
                && !r.is_one()
            {
                let nb = Expr::product([Expr::from_rational(inv), b.clone()]);
                return (Expr::product([m, nb]), Num::R(r));
            }
            return (Expr::product([m, b]), Num::ONE);
        }
        (b.clone(), Num::ONE)
    }

    pub(crate) fn run(&mut self, e: &Expr) -> Ratio {
        if let Some(r) = self.memo.get(e) {
            return r.clone();
        }
        let r = match e.node() {
            Node::Rat(_) | Node::Float(_) | Node::Pi | Node::Sym(_) => Ratio {
                num: e.clone(),
                den: Expr::one(),
            },
            Node::Add(v) => {
                let parts: Vec<Ratio> = v.iter().map(|t| self.run(t)).collect();
                let mut den = Expr::one();
                for p in &parts {
                    den = lcm(&den, &p.den);
                }
                let mut terms = Vec::with_capacity(parts.len());
                for p in parts {
                    let cof = Expr::product([den.clone(), Expr::pow_rat(&p.den, Rational::MINUS_ONE)]);
                    terms.push(mul_expanded(&p.num, &self.expander.run(&cof)));
                }
                Ratio {
                    num: Expr::sum(terms),
                    den,
                }
            }
            Node::Mul(v) => {
                let mut num = Expr::one();
                let mut den = Expr::one();
                for f in v.iter() {
                    let p = self.run(f);
                    num = mul_expanded(&num, &p.num);
                    den = Expr::product([den, p.den]);
                }
                Ratio { num, den }
            }
            Node::Pow(b, k) if k.is_integer() => {
                let p = self.run(b);
                let n = k.numer().unsigned_abs().min(64) as u32;
                if k.is_negative() {
                    // (N/D)^-n = D^n / N^n; the numerator N becomes a denominator factor
                    let (nb, c) = Rationalizer::normalize_base(&p.num);
                    let d = self
                        .expander
                        .run(&Expr::pow_rat(&p.den, Rational::integer(n as i128)));
                    let cn = c.to_expr().powi(n as i64);
                    Ratio {
                        num: mul_expanded(&d, &Expr::pow_rat(&cn, Rational::MINUS_ONE)),
                        den: Expr::pow_rat(&nb, Rational::integer(n as i128)),
                    }
                } else {
                    Ratio {
                        num: pow_expanded(&p.num, n),
                        den: Expr::pow_rat(&p.den, Rational::integer(n as i128)),
                    }
                }
            }
            Node::Pow(b, k) => {
                // fractional power: an atom of the normalized base
                let p = self.run(b);
                let base = Expr::product([p.num, Expr::pow_rat(&p.den, Rational::MINUS_ONE)]);
                Ratio {
                    num: Expr::pow_rat(&base, *k),
                    den: Expr::one(),
                }
            }
            Node::Func(..) => {
                let x = self.expander.run(e);
                if x == *e || matches!(x.node(), Node::Func(..)) {
                    // normalize the argument too
                    if let Node::Func(f, a) = x.node() {
                        let p = self.run(a);
                        let arg = Expr::product([p.num, Expr::pow_rat(&p.den, Rational::MINUS_ONE)]);
                        let arg = self.expander.run(&arg);
                        Ratio {
                            num: Expr::func(*f, &arg),
                            den: Expr::one(),
                        }
                    } else {
                        Ratio {
                            num: x,
                            den: Expr::one(),
                        }
                    }
                } else {
                    self.run(&x)
                }
            }
        };
        self.memo.insert(e.clone(), r.clone());
        r
    }
}

// ------------------------------------------------------------------------------------------------
// trigonometric reduction
// ------------------------------------------------------------------------------------------------

/// In an expanded sum, rewrite every $\sin^{k} a$ with $k \ge 2$ as
/// $\sin^{k \bmod 2} a \,(1 - \cos^2 a)^{\lfloor k/2 \rfloor}$ (or cos -> sin when `to_cos` is
/// false) and re-expand.
pub(crate) fn trig_reduce(e: &Expr, to_cos: bool) -> Expr {
    let (from, to) = if to_cos {
        (Func::Sin, Func::Cos)
    } else {
        (Func::Cos, Func::Sin)
    };
    let mut out = Vec::new();
    let reducible = |f: &Expr| {
        let (b, k) = base_exp(f);
        matches!(b.node(), Node::Func(g, _) if *g == from) && k.is_integer() && k.numer() >= 2
    };
    for t in terms_of(e) {
        let (c, fs) = term_parts(&t);
        // a term without a power of `from` stays as it is (without re-multiplying its factors)
        if !fs.iter().any(reducible) {
            out.push(t.clone());
            continue;
        }
        let mut acc = c.to_expr();
        let mut changed = false;
        for f in fs {
            let (b, k) = base_exp(f);
            if let Node::Func(g, a) = b.node()
                && *g == from
                && k.is_integer()
                && k.numer() >= 2
            {
                let n = k.numer();
                let other = Expr::func(to, a).powi(2);
                let repl = pow_expanded(&Expr::sum([Expr::one(), -other]), (n / 2) as u32);
                let rest = if n % 2 == 1 { b.clone() } else { Expr::one() };
                acc = mul_expanded(&acc, &mul_expanded(&repl, &rest));
                changed = true;
            } else {
                acc = mul_expanded(&acc, f);
            }
        }
        out.push(if changed { acc } else { t.clone() });
    }
    Expr::sum(out)
}

// ------------------------------------------------------------------------------------------------
// simplify
// ------------------------------------------------------------------------------------------------

/// The common monomial factor $\prod b^{\min e}$ (non-negative exponents) of the terms `v`.
pub(crate) fn common_monomial(v: &[Expr]) -> Expr {
    let mut common: Option<Vec<(Expr, Rational)>> = None;
    for t in v {
        if t.num().is_some() {
            return Expr::one();
        }
        let fs: Vec<(Expr, Rational)> = term_parts(t)
            .1
            .iter()
            .map(|f| {
                let (b, k) = base_exp(f);
                (b.clone(), k)
            })
            .collect();
        common = Some(match common {
            None => fs.into_iter().filter(|(_, k)| !k.is_negative()).collect(),
            Some(cm) => cm
                .into_iter()
                .filter_map(|(b, k)| {
                    fs.iter().find(|(x, _)| *x == b).and_then(|(_, k2)| {
                        let m = if *k2 < k { *k2 } else { k };
                        (!m.is_negative() && !m.is_zero()).then_some((b, m))
                    })
                })
                .collect(),
        });
    }
    Expr::product(
        common
            .unwrap_or_default()
            .into_iter()
            .map(|(b, k)| Expr::pow_rat(&b, k)),
    )
}

/// Pull the common monomial factor and rational content out of a sum:
/// $6 x^2 y + 4 x y^2 = 2 x y (3 x + 2 y)$.
pub(crate) fn factor_content(e: &Expr) -> Expr {
    let Node::Add(v) = e.node() else { return e.clone() };
    let mut common: Option<Vec<(Expr, Rational)>> = None;
    let mut g_num: i128 = 0;
    let mut g_den: i128 = 0;
    let mut exact = true;
    for t in v.iter() {
        let (c, fs) = term_parts(t);
        match c {
            Num::R(r) => {
                g_num = gcd(g_num, r.numer());
                g_den = gcd(g_den, r.denom());
            }
            Num::F(_) => exact = false,
        }
        let fs: Vec<(Expr, Rational)> = if t.num().is_some() {
            vec![]
        } else {
            fs.iter()
                .map(|f| {
                    let (b, k) = base_exp(f);
                    (b.clone(), k)
                })
                .collect()
        };
        common = Some(match common {
            None => fs.into_iter().filter(|(_, k)| !k.is_negative()).collect(),
            Some(cm) => cm
                .into_iter()
                .filter_map(|(b, k)| {
                    fs.iter().find(|(x, _)| *x == b).and_then(|(_, k2)| {
                        let m = if *k2 < k { *k2 } else { k };
                        (!m.is_negative() && !m.is_zero()).then_some((b, m))
                    })
                })
                .collect(),
        });
    }
    let mut fac: Vec<Expr> = common
        .unwrap_or_default()
        .into_iter()
        .map(|(b, k)| Expr::pow_rat(&b, k))
        .collect();
    if exact && g_num > 1 {
        // content = gcd(numerators) / lcm(denominators) is not needed for readability; use the
        // gcd of numerators when all denominators are 1
        if g_den == 1 {
            fac.push(Expr::from_rational(Rational::integer(g_num)));
        }
    }
    if looks_negative(e) {
        fac.push(Expr::int(-1));
    }
    if fac.is_empty() {
        return e.clone();
    }
    let f = Expr::product(fac);
    let inner = Expr::sum(
        v.iter()
            .map(|t| Expr::product([t.clone(), Expr::pow_rat(&f, Rational::MINUS_ONE)]))
            .collect::<Vec<_>>(),
    );
    if f.num().is_some() && matches!(inner.node(), Node::Add(_)) {
        // a bare number in front of a sum is distributed again by the canonical product
        return e.clone();
    }
    Expr::product([f, inner])
}

fn gcd(a: i128, b: i128) -> i128 {
    let (mut a, mut b) = (a.abs(), b.abs());
    while b != 0 {
        let t = a % b;
        a = b;
        b = t;
    }
    a
}

/// The cost simplify minimizes: the size of the expression as a tree (shared subexpressions
/// counted at every use, as a reader sees them), computed over the DAG with saturation. Numbers
/// with large numerators or denominators count by their digits.
pub(crate) fn cost(e: &Expr) -> usize {
    fn rec(e: &Expr, memo: &mut HashMap<Expr, usize>) -> usize {
        if let Some(&c) = memo.get(e) {
            return c;
        }
        let c = match e.node() {
            Node::Rat(r) => 1 + (r.numer().unsigned_abs().max(r.denom() as u128).ilog10() as usize) / 3,
            Node::Float(_) | Node::Pi | Node::Sym(_) => 1,
            Node::Pow(b, k) => {
                let kc = if k.is_integer() { 1 } else { 2 };
                rec(b, memo).saturating_add(kc)
            }
            _ => e
                .children()
                .iter()
                .fold(1usize, |acc, c| acc.saturating_add(rec(c, memo))),
        };
        memo.insert(e.clone(), c);
        c
    }
    rec(e, &mut HashMap::default())
}

impl Expr {
    /// A small equivalent form: the smallest (as a tree) of the expression itself, its expansion,
    /// and its rational normal form $N/D$ with $N$ reduced by $\sin^2 + \cos^2 = 1$ in either
    /// direction and common monomial factors pulled out of $N$. Each candidate is built under
    /// [`EXPANSION_BUDGET`] monomial products; one that would exceed it is not built, so the cost
    /// is bounded for any DAG (a large derived expression comes back in its DAG form).
    ///
    /// # Examples
    /// ```
    /// use brunovsky_sym::parse;
    /// let e = parse("sin(x)^2 + cos(x)^2 + a/b - 1/b").unwrap();
    /// assert_eq!(e.simplify().to_text(), "(a + b - 1)/b");
    /// assert_eq!(parse("x/(x*y + x)").unwrap().simplify(), parse("1/(y + 1)").unwrap());
    /// ```
    pub fn simplify(&self) -> Expr {
        self.simplify_within(EXPANSION_BUDGET)
    }

    /// [`Expr::simplify`] with every candidate built under `products` monomial products (at
    /// most [`EXPANSION_BUDGET`]) instead of the default budget.
    ///
    /// Results of calls made outside any other expansion budget are remembered on this thread
    /// (`(node, budget) -> result`, at most [`SIMPLIFY_MEMO_MAX_ENTRIES`] entries): the
    /// derivation simplifies the same minors and brackets several times (`det M` for the
    /// controllability verdict and again for the rank of the distribution).
    pub fn simplify_within(&self, products: usize) -> Expr {
        let budget = products.min(EXPANSION_BUDGET);
        // a call nested in another budget may see less than `budget`: its result depends on
        // the caller and is not remembered
        if BUDGET.with(|b| b.get()).is_some() {
            return self.simplify_uncached(budget);
        }
        let key = (self.ptr(), budget);
        if let Some((_, r)) = SIMPLIFY_MEMO.with(|m| m.borrow().get(&key).cloned()) {
            return r;
        }
        let r = self.simplify_uncached(budget);
        SIMPLIFY_MEMO.with(|m| {
            let mut m = m.borrow_mut();
            if m.len() >= SIMPLIFY_MEMO_MAX_ENTRIES {
                m.clear();
            }
            m.insert(key, (self.clone(), r.clone()));
        });
        r
    }

    fn simplify_uncached(&self, budget: usize) -> Expr {
        let mut best = self.clone();
        let mut best_cost = cost(self);
        let mut consider = |c: Expr| {
            let k = cost(&c);
            if k < best_cost {
                best_cost = k;
                best = c;
            }
        };
        // each candidate is built under its own expansion budget: a form whose expansion would
        // run into millions of monomials is skipped instead of built (the DAG form stays);
        // when even the bound on the monomial count is beyond the budget, nothing is tried
        if monomial_bound(self) > SIMPLIFY_MONOMIALS {
            return best;
        }
        // the rational normal form expands its numerator at least as far as `expand` does:
        // when the expansion does not fit, neither does it
        let ex = match within_budget(budget, || self.expand()) {
            Some(ex) => ex,
            None => return best,
        };
        consider(ex.clone());
        let r = if has_denominator(self) {
            let Some(r) = within_budget(budget, || Rationalizer::new(false).run(self)) else {
                return best;
            };
            r
        } else {
            Ratio {
                num: ex,
                den: Expr::one(),
            }
        };
        let den_inv = Expr::pow_rat(&r.den, Rational::MINUS_ONE);
        consider(Expr::product([r.num.clone(), den_inv.clone()]));
        consider(Expr::product([factor_content(&r.num), den_inv.clone()]));
        // the trigonometric reduction is worth it when it shrinks the numerator: it may spend a
        // few products per term of it, not the whole budget
        let terms = match r.num.node() {
            Node::Add(v) => v.len(),
            _ => 1,
        };
        let reduce_budget = budget.min(1_000 + 20 * terms);
        for to_cos in [true, false] {
            if let Some(n) = within_budget(reduce_budget, || trig_reduce(&r.num, to_cos)) {
                if n == r.num {
                    // nothing to reduce: both forms were considered above
                    continue;
                }
                consider(Expr::product([n.clone(), den_inv.clone()]));
                consider(Expr::product([factor_content(&n), den_inv.clone()]));
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::{Rationalizer, has_denominator};
    use crate::expr::{Expr, Rational};
    use crate::zero::SplitMix64;

    /// A seeded random expression of sums, products, small powers, sin and cos over three
    /// symbols; with `denominators`, also negative powers.
    fn random(rng: &mut SplitMix64, depth: u32, denominators: bool) -> Expr {
        let pick = |rng: &mut SplitMix64, n: u64| rng.next_u64() % n;
        if depth == 0 || pick(rng, 4) == 0 {
            return match pick(rng, 4) {
                0 => Expr::from_rational(
                    Rational::new(pick(rng, 7) as i128 - 3, 1 + pick(rng, 4) as i128)
                        .expect("nonzero denominator"),
                ),
                k => Expr::sym(["x1", "x2", "x3"][k as usize - 1]),
            };
        }
        let a = random(rng, depth - 1, denominators);
        let b = random(rng, depth - 1, denominators);
        match pick(rng, if denominators { 7 } else { 6 }) {
            0 | 1 => a + b,
            2 | 3 => a * b,
            4 => a.powi(1 + pick(rng, 3) as i64),
            5 => {
                if pick(rng, 2) == 0 {
                    (a + b).sin()
                } else {
                    (a * b).cos()
                }
            }
            _ => a * (b + Expr::int(2)).powi(-1),
        }
    }

    #[test]
    fn without_a_denominator_the_rational_normal_form_is_the_expansion() {
        // what simplify_within relies on when it skips the rationalizer: on 400 seeded
        // denominator-free expressions the rationalizer returns the expansion over 1
        let mut rng = SplitMix64::new(0xDE40);
        let mut checked = 0;
        for _ in 0..400 {
            let e = random(&mut rng, 4, false);
            assert!(!has_denominator(&e), "{e}");
            let r = Rationalizer::new(false).run(&e);
            assert_eq!(r.den, Expr::one(), "{e}");
            assert_eq!(r.num, e.expand(), "{e}");
            checked += 1;
        }
        assert_eq!(checked, 400);
    }

    #[test]
    fn denominators_are_found_inside_function_arguments() {
        let x = Expr::sym("x1");
        assert!(has_denominator(&(x.clone() + Expr::int(1)).powi(-1)));
        assert!(has_denominator(
            &(x.clone() * (x.clone() + Expr::int(1)).powi(-2)).sin()
        ));
        assert!(
            !has_denominator(&(x.clone() / Expr::int(3)).cos()),
            "a rational coefficient is not one"
        );
        assert!(!has_denominator(&x.clone().powi(3)));
        let mut rng = SplitMix64::new(0xDE41);
        let with = (0..200)
            .filter(|_| has_denominator(&random(&mut rng, 4, true)))
            .count();
        assert!(with > 20, "the generator makes denominators: {with} of 200");
    }
}
