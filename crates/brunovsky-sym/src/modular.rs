//! Randomized identity testing with exact arithmetic: expressions evaluated modulo large primes
//! at random points, never expanded.
//!
//! # The class of expressions
//! An expression is in the *modular class* when it is built from rationals, symbols, $\pi$,
//! sums, products, integer powers, and $\sin a$, $\cos a$, $\tan a$, $e^a$ whose argument is a
//! linear form $a = \sum_j q_j x_j + m \pi / 2$ in the symbols with rational $q_j$ and integer
//! $m$ ($m = 0$ for $e^a$). Floats, $\ln$, $|\cdot|$, fractional powers and other arguments are
//! outside it (the caller falls back to another test).
//!
//! # Why evaluation decides
//! For each symbol $x$ let $D$ be the common denominator of its coefficients in trigonometric
//! arguments and $y = x / D$; then every $\sin$/$\cos$ is a polynomial in $c_y = \cos y$,
//! $s_y = \sin y$ (by $e^{i k y} = (c_y + i s_y)^k$), and every exponential a Laurent monomial in
//! $E_x = e^{x / D'}$. The functions $x$, $e^{x/D'}$, $e^{i x / D}$ of distinct symbols are
//! algebraically independent over $\mathbb{C}$ (Ax 1971; $\pi$ is transcendental), so the
//! expression is identically zero iff it is zero in
//! $\mathbb{Q}(x, \pi, E)[c, s] / (c^2 + s^2 - 1)$. With the rational parametrization
//! $c = (1 - t^2)/(1 + t^2)$, $s = 2t/(1 + t^2)$ of the circle the expression becomes a rational
//! function $N/D$ of independent variables $(x, \pi, t, E)$ whose numerator degree is at most the
//! bound computed by [`ModularProgram::degree_bound`].
//!
//! * A value that is **non-zero** modulo $p$ at an integer point (where every denominator is a
//!   unit) is the residue of a non-zero rational value at a real point: the expression is
//!   certainly not identically zero.
//! * A value that is **zero** at a uniformly random point modulo $p$ happens for a non-zero
//!   numerator with probability at most $\deg N / p$ (Schwartz–Zippel). Independent points with
//!   different primes multiply these bounds; [`decide_zero`] stops when the product is at most
//!   [`TARGET_ERROR`]. (A numerator whose integer content is divisible by every prime used would
//!   also read zero; the primes are distinct and above $2^{60}$.)
//!
//! The cost is one pass over the DAG per point: it does not grow with the number of monomials
//! the expression would have when expanded.

use std::collections::HashMap;

use crate::expr::{Expr, Func, Node, Num, Rational, Symbol, term_parts};
use crate::zero::SplitMix64;

/// Distinct primes above $2^{60}$; point `k` is evaluated modulo `PRIMES[k % PRIMES.len()]`.
pub const PRIMES: [u64; 4] = [
    (1u64 << 61) - 1,
    (1u64 << 62) - 57,
    (1u64 << 63) - 25,
    u64::MAX - 58, // 2^64 - 59
];

/// The error bound [`decide_zero`] reaches before it calls an expression zero.
pub const TARGET_ERROR: f64 = 1e-30;

/// At most this many points are evaluated by [`decide_zero`].
pub const MAX_POINTS: usize = 8;

/// The seed of the random points (fixed, so verdicts are reproducible).
pub const MODULAR_SEED: u64 = 0x5EED_F1E1_D000_0002;

// ------------------------------------------------------------------------------------------------
// arithmetic modulo p
// ------------------------------------------------------------------------------------------------

#[inline]
fn mul(a: u64, b: u64, p: u64) -> u64 {
    ((a as u128 * b as u128) % p as u128) as u64
}

#[inline]
fn add(a: u64, b: u64, p: u64) -> u64 {
    let (s, o) = a.overflowing_add(b);
    if o || s >= p { s.wrapping_sub(p) } else { s }
}

#[inline]
fn neg(a: u64, p: u64) -> u64 {
    if a == 0 { 0 } else { p - a }
}

fn pow(mut a: u64, mut e: u128, p: u64) -> u64 {
    let mut r = 1u64 % p;
    while e > 0 {
        if e & 1 == 1 {
            r = mul(r, a, p);
        }
        a = mul(a, a, p);
        e >>= 1;
    }
    r
}

/// The inverse modulo the prime `p`; `None` for zero.
fn inv(a: u64, p: u64) -> Option<u64> {
    (a != 0).then(|| pow(a, (p - 2) as u128, p))
}

/// `r` as a residue modulo `p`; `None` when its denominator is divisible by `p`.
fn rat_mod(r: &Rational, p: u64) -> Option<u64> {
    let pm = p as i128;
    let n = r.numer().rem_euclid(pm) as u64;
    let d = r.denom().rem_euclid(pm) as u64;
    Some(mul(n, inv(d, p)?, p))
}

/// $(a + i b)(c + i d)$ in $\mathbb{F}_p[i]$.
fn cmul((a, b): (u64, u64), (c, d): (u64, u64), p: u64) -> (u64, u64) {
    (
        add(mul(a, c, p), neg(mul(b, d, p), p), p),
        add(mul(a, d, p), mul(b, c, p), p),
    )
}

fn cpow(mut z: (u64, u64), mut e: u64, p: u64) -> (u64, u64) {
    let mut r = (1u64, 0u64);
    while e > 0 {
        if e & 1 == 1 {
            r = cmul(r, z, p);
        }
        z = cmul(z, z, p);
        e >>= 1;
    }
    r
}

// ------------------------------------------------------------------------------------------------
// the class and its analysis
// ------------------------------------------------------------------------------------------------

/// A linear form $\sum_j q_j x_j + m \pi / 2$.
#[derive(Clone, Debug)]
struct LinearForm {
    half_pi: i64,
    terms: Vec<(Symbol, Rational)>,
}

fn linear_form(a: &Expr) -> Option<LinearForm> {
    let mut half_pi = 0i64;
    let mut terms: Vec<(Symbol, Rational)> = Vec::new();
    let one = [a.clone()];
    let ts: &[Expr] = match a.node() {
        Node::Add(v) => v,
        _ => &one,
    };
    for t in ts {
        if t.num().is_some() {
            return None; // a constant offset (other than a multiple of pi/2)
        }
        let (c, fs) = term_parts(t);
        let Num::R(c) = c else { return None };
        if fs.len() != 1 {
            return None;
        }
        match fs[0].node() {
            Node::Sym(s) => terms.push((s.clone(), c)),
            Node::Pi => {
                let twice = c.checked_mul(&Rational::integer(2))?;
                if !twice.is_integer() {
                    return None;
                }
                half_pi = half_pi.checked_add(i64::try_from(twice.numer()).ok()?)?;
            }
            _ => return None,
        }
    }
    Some(LinearForm { half_pi, terms })
}

fn lcm_i128(a: i128, b: i128) -> Option<i128> {
    let (mut x, mut y) = (a, b);
    while y != 0 {
        (x, y) = (y, x % y);
    }
    (a / x).checked_mul(b)
}

/// One step of the evaluation program: a node of the DAG in topological order.
#[derive(Clone, Debug)]
enum Step {
    Rat(Rational),
    Pi,
    Sym(usize),
    Add(Vec<usize>),
    Mul(Vec<usize>),
    Pow(usize, i128),
    /// `sin`, `cos` or `tan` of a linear form: `(func, m, [(symbol index, integer k)])` with
    /// $e^{i a} = i^m \prod_j (c_j + i s_j)^{k_j}$.
    Trig(Func, i64, Vec<(usize, i64)>),
    /// `exp` of a linear form: $\prod_j E_j^{k_j}$.
    Exp(Vec<(usize, i64)>),
}

/// Expressions compiled for evaluation modulo primes (see the module docs).
#[derive(Clone, Debug)]
pub struct ModularProgram {
    symbols: Vec<Symbol>,
    steps: Vec<Step>,
    roots: Vec<usize>,
    /// Per root: bounds on the total degrees of its numerator and denominator.
    root_degrees: Vec<(u64, u64)>,
    degree: u64,
}

/// Why a point gave no value: a denominator vanished there.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Undefined;

/// A random point for a [`ModularProgram`]: per symbol its value, the parameter $t$ of its circle
/// point and its exponential, and a value for $\pi$, modulo `prime`.
#[derive(Clone, Debug)]
pub struct ModPoint {
    /// The prime.
    pub prime: u64,
    x: HashMap<Symbol, u64>,
    circle: HashMap<Symbol, (u64, u64)>,
    exp: HashMap<Symbol, u64>,
    pi: u64,
}

impl ModPoint {
    /// A random point modulo `PRIMES[index % 4]` from the generator `rng`, covering `symbols`.
    pub fn random(index: usize, symbols: &[Symbol], rng: &mut SplitMix64) -> ModPoint {
        let p = PRIMES[index % PRIMES.len()];
        let mut pt = ModPoint {
            prime: p,
            x: HashMap::new(),
            circle: HashMap::new(),
            exp: HashMap::new(),
            pi: rng.next_u64() % p,
        };
        for s in symbols {
            pt.resample(s, rng);
        }
        pt
    }

    /// Draws new values for the symbol `s` (its value, circle point and exponential).
    pub fn resample(&mut self, s: &Symbol, rng: &mut SplitMix64) {
        let p = self.prime;
        self.x.insert(s.clone(), rng.next_u64() % p);
        let circle = loop {
            let t = rng.next_u64() % p;
            let t2 = mul(t, t, p);
            if let Some(d) = inv(add(1, t2, p), p) {
                let c = mul(add(1, neg(t2, p), p), d, p);
                let sn = mul(mul(2, t, p), d, p);
                break (c, sn);
            }
        };
        self.circle.insert(s.clone(), circle);
        let e = loop {
            let e = rng.next_u64() % p;
            if e != 0 {
                break e;
            }
        };
        self.exp.insert(s.clone(), e);
    }
}

impl ModularProgram {
    /// Compiles `exprs`; `None` when one of them is outside the modular class.
    pub fn new(exprs: &[Expr]) -> Option<ModularProgram> {
        // pass 1: the class, the linear forms, the common denominators per symbol
        let mut order: Vec<Expr> = Vec::new();
        let mut index: HashMap<Expr, usize> = HashMap::new();
        let mut forms: HashMap<Expr, LinearForm> = HashMap::new();
        let mut trig_den: HashMap<Symbol, i128> = HashMap::new();
        let mut exp_den: HashMap<Symbol, i128> = HashMap::new();
        // iterative post-order over the DAG
        for root in exprs {
            let mut stack: Vec<(Expr, bool)> = vec![(root.clone(), false)];
            while let Some((e, done)) = stack.pop() {
                if index.contains_key(&e) {
                    continue;
                }
                if done {
                    index.insert(e.clone(), order.len());
                    order.push(e);
                    continue;
                }
                match e.node() {
                    Node::Float(_) => return None,
                    Node::Rat(_) | Node::Pi | Node::Sym(_) => {}
                    Node::Pow(_, k) if !k.is_integer() => return None,
                    Node::Func(f, a) => {
                        let lf = match f {
                            Func::Sin | Func::Cos | Func::Tan | Func::Exp => linear_form(a)?,
                            Func::Ln | Func::Abs => return None,
                        };
                        let dens = if *f == Func::Exp {
                            if lf.half_pi != 0 {
                                return None;
                            }
                            &mut exp_den
                        } else {
                            &mut trig_den
                        };
                        for (s, q) in &lf.terms {
                            let d = dens.entry(s.clone()).or_insert(1);
                            *d = lcm_i128(*d, q.denom())?;
                        }
                        forms.insert(e.clone(), lf);
                        // the argument itself is not evaluated
                        stack.push((e.clone(), true));
                        continue;
                    }
                    _ => {}
                }
                stack.push((e.clone(), true));
                for c in e.children() {
                    if !index.contains_key(c) {
                        stack.push((c.clone(), false));
                    }
                }
            }
        }
        // pass 2: steps and degree bounds (numerator, denominator) of each node
        let mut symbols: Vec<Symbol> = Vec::new();
        let mut sym_index: HashMap<Symbol, usize> = HashMap::new();
        let mut sym_of = |s: &Symbol, symbols: &mut Vec<Symbol>| -> usize {
            *sym_index.entry(s.clone()).or_insert_with(|| {
                symbols.push(s.clone());
                symbols.len() - 1
            })
        };
        let mut steps = Vec::with_capacity(order.len());
        let mut deg: Vec<(u64, u64)> = Vec::with_capacity(order.len());
        for e in &order {
            let (step, d) = match e.node() {
                Node::Rat(r) => (Step::Rat(*r), (0, 0)),
                Node::Pi => (Step::Pi, (1, 0)),
                Node::Sym(s) => (Step::Sym(sym_of(s, &mut symbols)), (1, 0)),
                Node::Add(v) => {
                    let ix: Vec<usize> = v.iter().map(|c| index[c]).collect();
                    let den_sum = ix.iter().fold(0u64, |a, &i| a.saturating_add(deg[i].1));
                    let num = ix
                        .iter()
                        .map(|&i| deg[i].0.saturating_add(den_sum - deg[i].1))
                        .max()
                        .unwrap_or(0);
                    (Step::Add(ix), (num, den_sum))
                }
                Node::Mul(v) => {
                    let ix: Vec<usize> = v.iter().map(|c| index[c]).collect();
                    let d = ix.iter().fold((0u64, 0u64), |a, &i| {
                        (a.0.saturating_add(deg[i].0), a.1.saturating_add(deg[i].1))
                    });
                    (Step::Mul(ix), d)
                }
                Node::Pow(b, k) => {
                    let i = index[b];
                    let m = u64::try_from(k.numer().unsigned_abs()).unwrap_or(u64::MAX);
                    let (n, d) = deg[i];
                    let d = if k.is_negative() {
                        (d.saturating_mul(m), n.saturating_mul(m))
                    } else {
                        (n.saturating_mul(m), d.saturating_mul(m))
                    };
                    (Step::Pow(i, k.numer()), d)
                }
                Node::Func(f, _) => {
                    let lf = &forms[e];
                    let dens = if *f == Func::Exp { &exp_den } else { &trig_den };
                    let mut ks = Vec::with_capacity(lf.terms.len());
                    for (s, q) in &lf.terms {
                        let k = q.checked_mul(&Rational::integer(dens[s]))?;
                        ks.push((sym_of(s, &mut symbols), i64::try_from(k.numer()).ok()?));
                    }
                    if *f == Func::Exp {
                        let num = ks.iter().filter(|k| k.1 > 0).map(|k| k.1.unsigned_abs()).sum();
                        let den = ks.iter().filter(|k| k.1 < 0).map(|k| k.1.unsigned_abs()).sum();
                        (Step::Exp(ks), (num, den))
                    } else {
                        let kk: u64 = ks.iter().map(|k| 2 * k.1.unsigned_abs()).sum();
                        let d = if *f == Func::Tan {
                            (2 * kk, 2 * kk)
                        } else {
                            (kk, kk)
                        };
                        (Step::Trig(*f, lf.half_pi, ks), d)
                    }
                }
                Node::Float(_) => return None,
            };
            steps.push(step);
            deg.push(d);
        }
        let roots: Vec<usize> = exprs.iter().map(|e| index[e]).collect();
        let degree = roots.iter().map(|&r| deg[r].0).max().unwrap_or(0);
        let root_degrees = roots.iter().map(|&r| deg[r]).collect();
        Some(ModularProgram {
            symbols,
            steps,
            roots,
            root_degrees,
            degree,
        })
    }

    /// The symbols the program reads.
    pub fn symbols(&self) -> &[Symbol] {
        &self.symbols
    }

    /// A bound on the total degree of the numerator of every compiled expression as a rational
    /// function of the point's variables (saturating).
    pub fn degree_bound(&self) -> u64 {
        self.degree
    }

    /// Per compiled expression, bounds on the total degrees of the numerator and the
    /// denominator of its rational function (saturating; see the module docs).
    pub fn root_degrees(&self) -> &[(u64, u64)] {
        &self.root_degrees
    }

    /// Number of steps (DAG nodes outside function arguments).
    pub fn len(&self) -> usize {
        self.steps.len()
    }

    /// `true` when there is nothing to evaluate.
    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }

    /// The values of the compiled expressions at `pt` modulo `pt.prime`, or [`Undefined`] when
    /// a denominator vanishes there. Symbols missing from `pt` read as zero.
    pub fn eval(&self, pt: &ModPoint) -> Result<Vec<u64>, Undefined> {
        let p = pt.prime;
        let xs: Vec<u64> = self
            .symbols
            .iter()
            .map(|s| pt.x.get(s).copied().unwrap_or(0))
            .collect();
        let mut v: Vec<u64> = Vec::with_capacity(self.steps.len());
        for st in &self.steps {
            let r = match st {
                Step::Rat(r) => rat_mod(r, p).ok_or(Undefined)?,
                Step::Pi => pt.pi,
                Step::Sym(i) => xs[*i],
                Step::Add(ix) => ix.iter().fold(0, |a, &i| add(a, v[i], p)),
                Step::Mul(ix) => ix.iter().fold(1 % p, |a, &i| mul(a, v[i], p)),
                Step::Pow(i, k) => {
                    let b = v[*i];
                    let m = k.unsigned_abs();
                    if *k < 0 {
                        pow(inv(b, p).ok_or(Undefined)?, m, p)
                    } else {
                        pow(b, m, p)
                    }
                }
                Step::Trig(f, m, ks) => {
                    // i^m
                    let mut z = match m.rem_euclid(4) {
                        0 => (1, 0),
                        1 => (0, 1),
                        2 => (p - 1, 0),
                        _ => (0, p - 1),
                    };
                    for (j, k) in ks {
                        let (c, s) = pt.circle.get(&self.symbols[*j]).copied().unwrap_or((1, 0));
                        // |c + i s| = 1: a negative power is the conjugate's
                        let w = if *k < 0 { (c, neg(s, p)) } else { (c, s) };
                        z = cmul(z, cpow(w, k.unsigned_abs(), p), p);
                    }
                    match f {
                        Func::Sin => z.1,
                        Func::Cos => z.0,
                        _ => mul(z.1, inv(z.0, p).ok_or(Undefined)?, p),
                    }
                }
                Step::Exp(ks) => {
                    let mut r = 1 % p;
                    for (j, k) in ks {
                        let e = pt.exp.get(&self.symbols[*j]).copied().unwrap_or(1);
                        let e = if *k < 0 { inv(e, p).ok_or(Undefined)? } else { e };
                        r = mul(r, pow(e, k.unsigned_abs() as u128, p), p);
                    }
                    r
                }
            };
            v.push(r);
        }
        Ok(self.roots.iter().map(|&r| v[r]).collect())
    }

    /// The error bound of one point modulo `p`: $\min(1, \deg / p)$.
    pub fn point_error(&self, p: u64) -> f64 {
        (self.degree as f64 / p as f64).min(1.0)
    }
}

/// The outcome of [`decide_zero`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ModularVerdict {
    /// A point gave a non-zero value: the expression is certainly not identically zero.
    NonZero,
    /// Every one of `points` points gave zero: identically zero except with probability at most
    /// `error_bound`.
    Zero {
        /// Points evaluated.
        points: usize,
        /// $\prod_k \deg N / p_k$.
        error_bound: f64,
    },
    /// No point where the expression is defined was found (a denominator vanished at each).
    Undefined,
}

/// Decides whether the first expression of `prog` is identically zero (see the module docs).
pub fn decide_zero(prog: &ModularProgram) -> ModularVerdict {
    let mut rng = SplitMix64::new(MODULAR_SEED);
    let mut err = 1.0f64;
    let mut points = 0usize;
    let mut attempts = 0usize;
    while attempts < 4 * MAX_POINTS {
        let pt = ModPoint::random(attempts, prog.symbols(), &mut rng);
        attempts += 1;
        let Ok(v) = prog.eval(&pt) else { continue };
        if v[0] != 0 {
            return ModularVerdict::NonZero;
        }
        points += 1;
        err *= prog.point_error(pt.prime);
        if err <= TARGET_ERROR || points >= MAX_POINTS {
            break;
        }
    }
    if points == 0 {
        return ModularVerdict::Undefined;
    }
    ModularVerdict::Zero {
        points,
        error_bound: err,
    }
}

/// The generic rank of a matrix of expressions (its rank over the field of functions of the
/// symbols), by Gaussian elimination modulo primes at random points; see [`modular_rank`].
#[derive(Clone, Debug, PartialEq)]
pub struct ModularRank {
    /// The largest rank met at a point. It is a proven lower bound of the generic rank (a
    /// minor of this size is non-zero at a point, so it is not identically zero).
    pub rank: usize,
    /// `true` when `rank` is the number of rows or of columns: the rank is then exact.
    pub full: bool,
    /// Points evaluated (a point where an entry is undefined is skipped).
    pub points: usize,
    /// A bound on the probability that the generic rank exceeds `rank` (0 when `full`):
    /// $\prod_k \min(1, d_{r+1} / p_k)$, with $d_{r+1} = (r+1)^2 \max_{ij} \max(\deg N_{ij},
    /// \deg D_{ij})$ bounding the numerator degree of an $(r+1)$-minor (after clearing the
    /// entries' denominators, each term of the minor's expansion has degree at most the sum of
    /// $\max(\deg N, \deg D)$ over the minor's entries).
    pub error_bound: f64,
    /// Rows of a minor of size `rank` that is non-zero (at the point that reached `rank`).
    pub rows: Vec<usize>,
    /// Its columns.
    pub cols: Vec<usize>,
}

/// The rank of the matrix `rows` (row-major; rows of equal length) over the field of functions:
/// every entry compiled into one [`ModularProgram`], the matrix evaluated modulo
/// `PRIMES[k % 4]` at seeded random points ([`MODULAR_SEED`]) and reduced by Gaussian
/// elimination there. The rank at a point never exceeds the generic rank, and equals it unless
/// the point is a root of a non-zero minor's numerator (Schwartz–Zippel). Points are added
/// until the rank is full, or the error bound (see [`ModularRank::error_bound`]) is at most
/// [`TARGET_ERROR`], or [`MAX_POINTS`] points were used.
///
/// Costs one pass over the DAG of all entries and one $O(m n \min(m, n))$ elimination per
/// point; no determinant or minor is ever built. `None` when an entry is outside the modular
/// class, or when no point was found where every entry is defined.
///
/// # Examples
/// ```
/// use brunovsky_sym::{modular::modular_rank, parse};
/// let m = |s: &str| parse(s).unwrap();
/// // rows (sin x, cos x) and (cos x, -sin x): determinant -1, rank 2 (exact)
/// let r = modular_rank(&[vec![m("sin(x)"), m("cos(x)")], vec![m("cos(x)"), m("-sin(x)")]]).unwrap();
/// assert_eq!((r.rank, r.full), (2, true));
/// // (sin x, cos x) and (2 sin x cos x, 2 cos x^2): the second row is 2 cos x times the first
/// let r = modular_rank(&[
///     vec![m("sin(x)"), m("cos(x)")],
///     vec![m("sin(2*x)"), m("1 + cos(2*x)")],
/// ])
/// .unwrap();
/// assert_eq!((r.rank, r.full), (1, false));
/// assert!(r.error_bound <= 1e-30);
/// ```
pub fn modular_rank(rows: &[Vec<Expr>]) -> Option<ModularRank> {
    modular_ranks(&[rows.to_vec()]).pop().flatten()
}

/// [`modular_rank`] of several matrices at once: all their entries compiled into one
/// [`ModularProgram`] (shared subexpressions evaluated once per point) and every matrix reduced
/// at the same seeded points, each stopping as [`modular_rank`] does. Every matrix gets the
/// verdict it would get alone (the points are the same sequence). `None` for every matrix when
/// an entry is outside the modular class; `None` for a matrix that is not rectangular.
pub fn modular_ranks(matrices: &[Vec<Vec<Expr>>]) -> Vec<Option<ModularRank>> {
    struct State {
        nr: usize,
        nc: usize,
        offset: usize,
        entry_degree: u64,
        best: Option<(usize, Vec<usize>, Vec<usize>)>,
        primes: Vec<u64>,
        done: bool,
    }
    let mut entries: Vec<Expr> = Vec::new();
    let mut states: Vec<Option<State>> = Vec::new();
    for m in matrices {
        let nr = m.len();
        let nc = m.first().map_or(0, Vec::len);
        if m.iter().any(|r| r.len() != nc) {
            states.push(None);
            continue;
        }
        states.push(Some(State {
            nr,
            nc,
            offset: entries.len(),
            entry_degree: 0,
            best: None,
            primes: vec![],
            done: nr.min(nc) == 0,
        }));
        entries.extend(m.iter().flat_map(|r| r.iter().cloned()));
    }
    let Some(prog) = ModularProgram::new(&entries) else {
        return matrices.iter().map(|_| None).collect();
    };
    let degrees = prog.root_degrees();
    for st in states.iter_mut().flatten() {
        st.entry_degree = degrees[st.offset..st.offset + st.nr * st.nc]
            .iter()
            .map(|&(n, d)| n.max(d))
            .max()
            .unwrap_or(0);
    }
    let minor_error = |st: &State, r: usize| -> f64 {
        let d = ((r + 1) * (r + 1)) as f64 * st.entry_degree as f64;
        st.primes.iter().map(|&p| (d / p as f64).min(1.0)).product()
    };
    let mut rng = SplitMix64::new(MODULAR_SEED);
    let mut attempts = 0usize;
    while attempts < 4 * MAX_POINTS && states.iter().flatten().any(|st| !st.done) {
        let pt = ModPoint::random(attempts, prog.symbols(), &mut rng);
        attempts += 1;
        let Ok(v) = prog.eval(&pt) else { continue };
        for st in states.iter_mut().flatten().filter(|st| !st.done) {
            st.primes.push(pt.prime);
            let block = v[st.offset..st.offset + st.nr * st.nc].to_vec();
            let (r, prow, pcol) = eliminate(block, st.nr, st.nc, pt.prime);
            if st.best.as_ref().is_none_or(|b| r > b.0) {
                st.best = Some((r, prow, pcol));
            }
            let rank = st.best.as_ref().map_or(0, |b| b.0);
            st.done = rank == st.nr.min(st.nc)
                || minor_error(st, rank) <= TARGET_ERROR
                || st.primes.len() >= MAX_POINTS;
        }
    }
    states
        .into_iter()
        .map(|st| {
            let st = st?;
            let full_rank = st.nr.min(st.nc);
            if full_rank == 0 {
                return Some(ModularRank {
                    rank: 0,
                    full: true,
                    points: 0,
                    error_bound: 0.0,
                    rows: vec![],
                    cols: vec![],
                });
            }
            let (rank, mut rows, mut cols) = st.best.clone()?;
            rows.sort_unstable();
            cols.sort_unstable();
            let full = rank == full_rank;
            Some(ModularRank {
                rank,
                full,
                points: st.primes.len(),
                error_bound: if full { 0.0 } else { minor_error(&st, rank) },
                rows,
                cols,
            })
        })
        .collect()
}

/// Gaussian elimination of the `nr x nc` row-major matrix `a` modulo the prime `p`: its rank and
/// the rows and columns of the pivots (a non-singular minor of that size).
fn eliminate(mut a: Vec<u64>, nr: usize, nc: usize, p: u64) -> (usize, Vec<usize>, Vec<usize>) {
    // row permutation tracked so pivot rows name rows of the input
    let mut perm: Vec<usize> = (0..nr).collect();
    let mut prow = vec![];
    let mut pcol = vec![];
    let mut r = 0;
    for c in 0..nc {
        if r == nr {
            break;
        }
        let Some(piv) = (r..nr).find(|&i| a[i * nc + c] != 0) else {
            continue;
        };
        if piv != r {
            for j in 0..nc {
                a.swap(piv * nc + j, r * nc + j);
            }
            perm.swap(piv, r);
        }
        let inv_p = inv(a[r * nc + c], p).expect("a non-zero residue modulo a prime is invertible");
        for i in r + 1..nr {
            let f = a[i * nc + c];
            if f == 0 {
                continue;
            }
            let f = mul(f, inv_p, p);
            for j in c..nc {
                let t = mul(f, a[r * nc + j], p);
                a[i * nc + j] = add(a[i * nc + j], neg(t, p), p);
            }
        }
        prow.push(perm[r]);
        pcol.push(c);
        r += 1;
    }
    (r, prow, pcol)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse;

    fn is_prime(n: u64) -> bool {
        // deterministic Miller-Rabin for 64-bit n
        if n < 2 {
            return false;
        }
        for p in [2u64, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37] {
            if n.is_multiple_of(p) {
                return n == p;
            }
        }
        let (mut d, mut r) = (n - 1, 0);
        while d.is_multiple_of(2) {
            d /= 2;
            r += 1;
        }
        'w: for a in [2u64, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37] {
            let mut x = pow(a, d as u128, n);
            if x == 1 || x == n - 1 {
                continue;
            }
            for _ in 0..r - 1 {
                x = mul(x, x, n);
                if x == n - 1 {
                    continue 'w;
                }
            }
            return false;
        }
        true
    }

    #[test]
    fn primes_are_prime() {
        for p in PRIMES {
            assert!(is_prime(p), "{p}");
            assert!(p > 1u64 << 60);
        }
        assert!(!is_prime((1u64 << 62) - 1));
    }

    fn verdict(s: &str) -> ModularVerdict {
        decide_zero(&ModularProgram::new(&[parse(s).unwrap()]).expect("in class"))
    }

    #[test]
    fn identities() {
        for s in [
            "sin(x)^2 + cos(x)^2 - 1",
            "sin(2*x) - 2*sin(x)*cos(x)",
            "cos(x + y) - cos(x)*cos(y) + sin(x)*sin(y)",
            "sin(x/2)^2 - (1 - cos(x))/2",
            "tan(x) - sin(x)/cos(x)",
            "exp(x)*exp(-x) - 1",
            "exp(x/2)^2 - exp(x)",
            "sin(x + pi/2) - cos(x)",
            "cos(x - 3*pi/2) + sin(x)",
            "(x + y)^5 - (x + y)^3*(x + y)^2",
            "1/(x - y) + 1/(y - x)",
        ] {
            assert!(matches!(verdict(s), ModularVerdict::Zero { .. }), "{s}");
        }
    }

    #[test]
    fn non_identities() {
        for s in [
            "sin(x)^2 + cos(x)^2 - 1 + 1/1000000000000",
            "sin(2*x) - sin(x)*cos(x)",
            "x - sin(x)",
            "exp(x) - 1 - x",
            "pi - 3",
            "sin(x/3)^2 + cos(x/2)^2 - 1",
            "2305843009213693951*x", // 2^61 - 1 itself: zero modulo the first prime only
        ] {
            assert_eq!(verdict(s), ModularVerdict::NonZero, "{s}");
        }
    }

    #[test]
    fn outside_the_class() {
        for s in [
            "sqrt(x)",
            "ln(x)",
            "abs(x)",
            "sin(x*y)",
            "sin(x + 1)",
            "exp(x + pi)",
        ] {
            assert!(ModularProgram::new(&[parse(s).unwrap()]).is_none(), "{s}");
        }
        let float = Expr::float(0.1).unwrap() * Expr::sym("x");
        assert!(ModularProgram::new(&[float]).is_none());
    }

    #[test]
    fn undefined_everywhere() {
        let e = Expr::pow_rat(&parse("sin(x)^2 + cos(x)^2 - 1").unwrap(), Rational::MINUS_ONE);
        // the constructor may already fold this; when it does not, no point is defined
        if let Some(p) = ModularProgram::new(&[e]) {
            assert_eq!(decide_zero(&p), ModularVerdict::Undefined);
        }
    }

    fn m(rows: &[&[&str]]) -> Vec<Vec<Expr>> {
        rows.iter()
            .map(|r| r.iter().map(|s| parse(s).unwrap()).collect())
            .collect()
    }

    #[test]
    fn rank_of_trigonometric_matrices() {
        // row 3 = sin(x)^2 * row 1 + cos(x)^2 * row 2, written so that only
        // sin^2 + cos^2 = 1 and the double-angle formulas reveal it
        let a = m(&[
            &["sin(x)", "y", "1"],
            &["cos(y)", "x*y", "exp(x)"],
            &[
                "sin(x)^3 + cos(x)^2*cos(y)",
                "(1 - cos(2*x))/2*y + x*y*cos(x)^2",
                "sin(x)^2 + exp(x)*(1 + cos(2*x))/2",
            ],
        ]);
        let r = modular_rank(&a).unwrap();
        assert_eq!((r.rank, r.full), (2, false));
        assert!(r.error_bound <= TARGET_ERROR, "{}", r.error_bound);
        // the pivots name a non-singular 2x2 minor of rows 0..3
        assert_eq!((r.rows.len(), r.cols.len()), (2, 2));
        // perturb the third row: full rank, exact
        let mut b = a.clone();
        b[2][2] = &b[2][2] + Expr::sym("x");
        let r = modular_rank(&b).unwrap();
        assert_eq!((r.rank, r.full, r.error_bound), (3, true, 0.0));
    }

    #[test]
    fn rank_of_integer_matrices_matches_elimination_over_q() {
        // rank of random small integer matrices with planted dependencies, compared with a
        // fraction-free elimination over the integers (i128, exact)
        fn rank_exact(mut a: Vec<Vec<i128>>) -> usize {
            let (nr, nc) = (a.len(), a[0].len());
            let mut r = 0;
            for c in 0..nc {
                let Some(p) = (r..nr).find(|&i| a[i][c] != 0) else {
                    continue;
                };
                a.swap(p, r);
                for i in r + 1..nr {
                    let (f, g) = (a[i][c], a[r][c]);
                    let pivot_row = a[r].clone();
                    for (v, pv) in a[i].iter_mut().zip(&pivot_row) {
                        *v = *v * g - pv * f;
                    }
                    let gcd = a[i].iter().fold(0i128, |x, &y| {
                        let (mut x, mut y) = (x.abs(), y.abs());
                        while y != 0 {
                            (x, y) = (y, x % y);
                        }
                        x
                    });
                    if gcd > 1 {
                        a[i].iter_mut().for_each(|v| *v /= gcd);
                    }
                }
                r += 1;
            }
            r
        }
        let mut rng = SplitMix64::new(7);
        for case in 0..200 {
            let nr = 1 + (rng.next_u64() % 5) as usize;
            let nc = 1 + (rng.next_u64() % 5) as usize;
            let mut a: Vec<Vec<i128>> = (0..nr)
                .map(|_| (0..nc).map(|_| (rng.next_u64() % 7) as i128 - 3).collect())
                .collect();
            if nr > 2 && case % 2 == 0 {
                // plant a dependency: last row = row 0 - 2 row 1
                a[nr - 1] = (0..nc).map(|j| a[0][j] - 2 * a[1][j]).collect();
            }
            let e: Vec<Vec<Expr>> = a
                .iter()
                .map(|r| r.iter().map(|&v| Expr::int(v as i64)).collect())
                .collect();
            let got = modular_rank(&e).unwrap();
            assert_eq!(got.rank, rank_exact(a.clone()), "case {case}: {a:?}");
        }
    }

    #[test]
    fn several_matrices_share_points_and_verdicts() {
        let a = m(&[&["sin(x)", "cos(x)"], &["sin(2*x)", "1 + cos(2*x)"]]);
        let b = m(&[&["x", "y"], &["y", "x"]]);
        let both = modular_ranks(&[a.clone(), b.clone()]);
        assert_eq!(both[0], modular_rank(&a));
        assert_eq!(both[1], modular_rank(&b));
        assert_eq!(both[1].as_ref().unwrap().rank, 2);
        // an entry outside the class: no verdict for any matrix
        let c = m(&[&["sqrt(x)"]]);
        assert_eq!(modular_ranks(&[a, c]), vec![None, None]);
    }
}
