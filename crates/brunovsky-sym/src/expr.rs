//! The expression DAG: [`Symbol`], [`Expr`], hash-consing and canonical construction.
//!
//! Every [`Expr`] is built through canonicalizing constructors, so that equal formulas in the
//! canonical form are the *same node* (one `Arc`):
//!
//! * sums $\sum_i c_i t_i + c_0$ are flattened, like terms combined ($2x + 3x = 5x$), zero terms
//!   dropped, and sorted by a structural order;
//! * products $c \prod_i b_i^{e_i}$ are flattened, like bases combined ($x x = x^2$,
//!   $x x^{-1} = 1$), the numeric coefficient folded, $x \cdot 0 = 0$; a numeric coefficient is
//!   distributed over a single sum factor ($2(x+1) = 2x + 2$);
//! * powers $b^e$ have a rational exponent $e$; $x^0 = 1$, $x^1 = x$, $(x^a)^n = x^{an}$ and
//!   $(xy)^n = x^n y^n$ for integer $n$;
//! * functions fold at special points ($\sin 0 = 0$, $\cos 0 = 1$, $e^0 = 1$, $\ln 1 = 0$) and
//!   pull signs ($\sin(-x) = -\sin x$, $\cos(-x) = \cos x$, $|-x| = |x|$).

pub use crate::rational::Rational;

use std::cmp::Ordering;
use std::collections::HashMap;
use std::fmt;
use std::hash::{Hash, Hasher};
use std::sync::{Arc, Mutex, OnceLock, Weak};

use crate::SymError;

// ------------------------------------------------------------------------------------------------
// Symbol
// ------------------------------------------------------------------------------------------------

/// A named variable or parameter (`x1`, `J1`, `q2`), compared and ordered by name.
///
/// Names are interned: cloning a symbol clones an `Arc<str>`.
///
/// # Examples
/// ```
/// use brunovsky_sym::Symbol;
/// let a = Symbol::new("J1");
/// assert_eq!(a.name(), "J1");
/// assert_eq!(a, Symbol::new("J1"));
/// ```
#[derive(Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct Symbol(Arc<str>);

fn symbol_table() -> &'static Mutex<HashMap<Box<str>, Arc<str>>> {
    static T: OnceLock<Mutex<HashMap<Box<str>, Arc<str>>>> = OnceLock::new();
    T.get_or_init(|| Mutex::new(HashMap::new()))
}

impl Symbol {
    /// The interned name's address: equal for equal symbols (names are interned for the life
    /// of the process), a cheap memo key.
    pub(crate) fn ptr(&self) -> usize {
        Arc::as_ptr(&self.0) as *const u8 as usize
    }
    /// The symbol named `name`. Names that parse back are identifiers `[A-Za-z_][A-Za-z0-9_]*`
    /// (see [`Symbol::is_valid_name`]); other names are accepted but print verbatim.
    pub fn new(name: &str) -> Symbol {
        let mut t = symbol_table().lock().unwrap_or_else(|p| p.into_inner());
        if let Some(a) = t.get(name) {
            return Symbol(a.clone());
        }
        let a: Arc<str> = Arc::from(name);
        t.insert(Box::from(name), a.clone());
        Symbol(a)
    }
    /// Checked construction: `Err(ParseError)` unless `name` is an identifier
    /// `[A-Za-z_][A-Za-z0-9_]*` that is not the constant `pi` nor a function name.
    pub fn try_new(name: &str) -> Result<Symbol, SymError> {
        if Symbol::is_valid_name(name) {
            Ok(Symbol::new(name))
        } else {
            Err(SymError::ParseError {
                line: 1,
                column: 1,
                token: format!("`{name}`"),
                expected:
                    "an identifier [A-Za-z_][A-Za-z0-9_]* other than pi, sin, cos, tan, exp, ln, sqrt, abs"
                        .into(),
            })
        }
    }
    /// Whether `name` is an identifier that the parser reads back as this symbol.
    pub fn is_valid_name(name: &str) -> bool {
        let mut ch = name.chars();
        matches!(ch.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
            && ch.all(|c| c.is_ascii_alphanumeric() || c == '_')
            && !matches!(name, "pi" | "sin" | "cos" | "tan" | "exp" | "ln" | "sqrt" | "abs")
    }
    /// The name.
    pub fn name(&self) -> &str {
        &self.0
    }
}

impl fmt::Display for Symbol {
    /// The plain name.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

// ------------------------------------------------------------------------------------------------
// Nodes
// ------------------------------------------------------------------------------------------------

/// An elementary function of one argument.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub enum Func {
    /// $\sin x$
    Sin,
    /// $\cos x$
    Cos,
    /// $\tan x$
    Tan,
    /// $e^x$
    Exp,
    /// $\ln x$ (natural logarithm)
    Ln,
    /// $|x|$
    Abs,
}

impl Func {
    /// The name as written in the text syntax.
    pub fn name(self) -> &'static str {
        match self {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Tan => "tan",
            Func::Exp => "exp",
            Func::Ln => "ln",
            Func::Abs => "abs",
        }
    }
    /// `f(x)` in `f64`.
    pub fn apply_f64(self, x: f64) -> f64 {
        match self {
            Func::Sin => crate::math::sin(x),
            Func::Cos => crate::math::cos(x),
            Func::Tan => x.tan(),
            Func::Exp => x.exp(),
            Func::Ln => x.ln(),
            Func::Abs => x.abs(),
        }
    }
}

/// The shape of one node of the DAG (read access for printers, compilers, other crates).
#[derive(Debug)]
pub enum Node {
    /// An exact rational constant.
    Rat(Rational),
    /// A float constant: finite when made by [`Expr::float`] or [`crate::parse()`]; only the
    /// operators on floats (`Expr::float(1e300)? * Expr::float(1e300)?`) can overflow it to ±inf.
    Float(f64),
    /// The constant $\pi$.
    Pi,
    /// A symbol.
    Sym(Symbol),
    /// A canonical sum (at least two terms; a numeric term, if any, first).
    Add(Box<[Expr]>),
    /// A canonical product (at least two factors; a numeric coefficient, if any, first).
    Mul(Box<[Expr]>),
    /// $b^e$ with a rational exponent $e \notin \{0, 1\}$.
    Pow(Expr, Rational),
    /// $f(x)$.
    Func(Func, Expr),
}

pub(crate) struct Inner {
    node: Node,
    hash: u64,
    mask: u64,
}

/// An immutable symbolic expression: a node of a hash-consed DAG (an `Arc` inside).
///
/// Clone is a reference-count increment. Equal canonical forms are the same node, so `==` and
/// `Hash` are O(1) and structural at once. `Expr` is `Send + Sync`.
///
/// # Examples
/// ```
/// use brunovsky_sym::Expr;
/// let x = Expr::sym("x");
/// assert_eq!(&x - &x, Expr::zero());
/// assert_eq!(&x * &x, x.powi(2));
/// assert_eq!((&x + 1) - (Expr::int(1) + &x), Expr::zero());
/// ```
#[derive(Clone)]
pub struct Expr(Arc<Inner>);

impl PartialEq for Expr {
    fn eq(&self, o: &Self) -> bool {
        Arc::ptr_eq(&self.0, &o.0)
    }
}
impl Eq for Expr {}
impl Hash for Expr {
    fn hash<H: Hasher>(&self, h: &mut H) {
        h.write_u64(self.0.hash)
    }
}

// ---- structural hashing (deterministic across runs) ----

const FNV_OFF: u64 = 0xcbf29ce484222325;
const FNV_PRIME: u64 = 0x100000001b3;

fn mix(h: u64, v: u64) -> u64 {
    let mut z = (h ^ v).wrapping_mul(FNV_PRIME).wrapping_add(0x9e3779b97f4a7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
    z ^ (z >> 27)
}

fn str_hash(s: &str) -> u64 {
    let mut h = FNV_OFF;
    for b in s.bytes() {
        h = (h ^ b as u64).wrapping_mul(FNV_PRIME);
    }
    h
}

fn rat_hash(h: u64, r: &Rational) -> u64 {
    let n = r.numer() as u128;
    let d = r.denom() as u128;
    mix(
        mix(mix(mix(h, n as u64), (n >> 64) as u64), d as u64),
        (d >> 64) as u64,
    )
}

fn node_hash_mask(n: &Node) -> (u64, u64) {
    match n {
        Node::Rat(r) => (rat_hash(1, r), 0),
        Node::Float(f) => (mix(2, f.to_bits()), 0),
        Node::Pi => (mix(3, 0), 0),
        Node::Sym(s) => {
            let h = str_hash(s.name());
            (mix(4, h), 1u64 << (h % 64))
        }
        Node::Add(v) | Node::Mul(v) => {
            let mut h = if matches!(n, Node::Add(_)) { 5 } else { 6 };
            let mut m = 0;
            for c in v.iter() {
                h = mix(h, c.0.hash);
                m |= c.0.mask;
            }
            (mix(h, v.len() as u64), m)
        }
        Node::Pow(b, e) => (rat_hash(mix(7, b.0.hash), e), b.0.mask),
        Node::Func(f, a) => (mix(mix(8, *f as u64), a.0.hash), a.0.mask),
    }
}

fn shallow_eq(a: &Node, b: &Node) -> bool {
    match (a, b) {
        (Node::Rat(x), Node::Rat(y)) => x == y,
        (Node::Float(x), Node::Float(y)) => x.to_bits() == y.to_bits(),
        (Node::Pi, Node::Pi) => true,
        (Node::Sym(x), Node::Sym(y)) => x == y,
        (Node::Add(x), Node::Add(y)) | (Node::Mul(x), Node::Mul(y)) => {
            x.len() == y.len() && x.iter().zip(y.iter()).all(|(p, q)| p == q)
        }
        (Node::Pow(b1, e1), Node::Pow(b2, e2)) => b1 == b2 && e1 == e2,
        (Node::Func(f1, a1), Node::Func(f2, a2)) => f1 == f2 && a1 == a2,
        _ => false,
    }
}

// ---- the interner ----

const SHARDS: usize = 16;

struct Shard {
    map: rustc_hash::FxHashMap<u64, Vec<Weak<Inner>>>,
    entries: usize,
    next_sweep: usize,
}

fn shards() -> &'static [Mutex<Shard>; SHARDS] {
    static S: OnceLock<[Mutex<Shard>; SHARDS]> = OnceLock::new();
    S.get_or_init(|| {
        std::array::from_fn(|_| {
            Mutex::new(Shard {
                map: rustc_hash::FxHashMap::default(),
                entries: 0,
                next_sweep: 1024,
            })
        })
    })
}

pub(crate) fn intern(node: Node) -> Expr {
    let (hash, mask) = node_hash_mask(&node);
    let shard = &shards()[(hash >> 59) as usize % SHARDS];
    let mut s = shard.lock().unwrap_or_else(|p| p.into_inner());
    if let Some(bucket) = s.map.get_mut(&hash) {
        for w in bucket.iter() {
            if let Some(a) = w.upgrade()
                && shallow_eq(&a.node, &node)
            {
                return Expr(a);
            }
        }
    }
    let a = Arc::new(Inner { node, hash, mask });
    let bucket = s.map.entry(hash).or_default();
    bucket.retain(|w| w.strong_count() > 0);
    bucket.push(Arc::downgrade(&a));
    s.entries += 1;
    if s.entries >= s.next_sweep {
        s.map.retain(|_, b| {
            b.retain(|w| w.strong_count() > 0);
            !b.is_empty()
        });
        let live: usize = s.map.values().map(|b| b.len()).sum();
        s.entries = live;
        s.next_sweep = (2 * live).max(1024);
    }
    drop(s);
    Expr(a)
}

// ------------------------------------------------------------------------------------------------
// Numbers inside the canonicalizer
// ------------------------------------------------------------------------------------------------

/// A numeric constant: exact or float. Floats absorb: rational op float = float.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Num {
    R(Rational),
    F(f64),
}

impl Num {
    pub(crate) const ONE: Num = Num::R(Rational::ONE);
    pub(crate) const ZERO: Num = Num::R(Rational::ZERO);
    pub(crate) fn to_f64(self) -> f64 {
        match self {
            Num::R(r) => r.to_f64(),
            Num::F(f) => f,
        }
    }
    pub(crate) fn add(self, o: Num) -> Num {
        match (self, o) {
            (Num::R(a), Num::R(b)) => a.checked_add(&b).map_or(Num::F(a.to_f64() + b.to_f64()), Num::R),
            _ => Num::F(self.to_f64() + o.to_f64()),
        }
    }
    pub(crate) fn mul(self, o: Num) -> Num {
        match (self, o) {
            (Num::R(a), Num::R(b)) => a.checked_mul(&b).map_or(Num::F(a.to_f64() * b.to_f64()), Num::R),
            _ => Num::F(self.to_f64() * o.to_f64()),
        }
    }
    pub(crate) fn is_zero(self) -> bool {
        match self {
            Num::R(r) => r.is_zero(),
            Num::F(f) => f == 0.0,
        }
    }
    pub(crate) fn is_one(self) -> bool {
        matches!(self, Num::R(r) if r.is_one())
    }
    pub(crate) fn is_negative(self) -> bool {
        match self {
            Num::R(r) => r.is_negative(),
            Num::F(f) => f < 0.0,
        }
    }
    pub(crate) fn neg_if(self, yes: bool) -> Num {
        if yes { self.neg() } else { self }
    }
    pub(crate) fn neg(self) -> Num {
        match self {
            Num::R(r) => Num::R(r.neg()),
            Num::F(f) => Num::F(-f),
        }
    }
    pub(crate) fn to_expr(self) -> Expr {
        match self {
            Num::R(r) => intern(Node::Rat(r)),
            Num::F(0.0) => Expr::zero(),
            Num::F(f) => intern(Node::Float(f)),
        }
    }
    fn cmp(self, o: Num) -> Ordering {
        match (self, o) {
            (Num::R(a), Num::R(b)) => a.cmp(&b),
            (Num::F(a), Num::F(b)) => a.total_cmp(&b),
            (Num::R(a), Num::F(b)) => a.to_f64().total_cmp(&b).then(Ordering::Less),
            (Num::F(a), Num::R(b)) => a.total_cmp(&b.to_f64()).then(Ordering::Greater),
        }
    }
}

// ------------------------------------------------------------------------------------------------
// Structural order (deterministic, used for canonical sorting and printing)
// ------------------------------------------------------------------------------------------------

fn rank(e: &Expr) -> u8 {
    match e.node() {
        Node::Rat(_) | Node::Float(_) => 0,
        Node::Pi => 1,
        Node::Sym(_) => 2,
        Node::Func(..) => 3,
        Node::Add(_) => 4,
        Node::Pow(..) => 5,
        Node::Mul(_) => 6,
    }
}

/// The non-numeric factors of a term and its coefficient.
pub(crate) fn term_parts(e: &Expr) -> (Num, &[Expr]) {
    match e.node() {
        Node::Mul(v) => match v[0].num() {
            Some(c) => (c, &v[1..]),
            None => (Num::ONE, &v[..]),
        },
        _ => (Num::ONE, std::slice::from_ref(e)),
    }
}

pub(crate) fn base_exp(e: &Expr) -> (&Expr, Rational) {
    match e.node() {
        Node::Pow(b, x) => (b, *x),
        _ => (e, Rational::ONE),
    }
}

/// Total structural order on canonical expressions: numbers first, then terms compared as
/// lexicographic lists of factors `base^exp` (bases by kind, then name / content).
pub(crate) fn cmp_term(a: &Expr, b: &Expr) -> Ordering {
    if a == b {
        return Ordering::Equal;
    }
    match (a.num(), b.num()) {
        (Some(x), Some(y)) => return x.cmp(y),
        (Some(_), None) => return Ordering::Less,
        (None, Some(_)) => return Ordering::Greater,
        _ => {}
    }
    let (ca, fa) = term_parts(a);
    let (cb, fb) = term_parts(b);
    for (x, y) in fa.iter().zip(fb.iter()) {
        let c = cmp_factor(x, y);
        if c != Ordering::Equal {
            return c;
        }
    }
    fa.len().cmp(&fb.len()).then_with(|| ca.cmp(cb))
}

fn cmp_factor(a: &Expr, b: &Expr) -> Ordering {
    let (ba, ea) = base_exp(a);
    let (bb, eb) = base_exp(b);
    cmp_base(ba, bb).then_with(|| ea.cmp(&eb))
}

fn cmp_base(a: &Expr, b: &Expr) -> Ordering {
    if a == b {
        return Ordering::Equal;
    }
    let (ra, rb) = (rank(a), rank(b));
    if ra != rb {
        return ra.cmp(&rb);
    }
    match (a.node(), b.node()) {
        (Node::Sym(x), Node::Sym(y)) => x.cmp(y),
        (Node::Func(f, x), Node::Func(g, y)) => f.cmp(g).then_with(|| cmp_term(x, y)),
        (Node::Add(x), Node::Add(y)) => {
            for (p, q) in x.iter().rev().zip(y.iter().rev()) {
                let c = cmp_term(p, q);
                if c != Ordering::Equal {
                    return c;
                }
            }
            x.len().cmp(&y.len())
        }
        (Node::Pow(..), Node::Pow(..)) => cmp_factor(a, b),
        _ => cmp_term(a, b),
    }
}

// ------------------------------------------------------------------------------------------------
// Canonical constructors
// ------------------------------------------------------------------------------------------------

impl Expr {
    /// The node (for printers, compilers and pattern matching in other crates).
    pub fn node(&self) -> &Node {
        &self.0.node
    }
    pub(crate) fn ptr(&self) -> usize {
        Arc::as_ptr(&self.0) as usize
    }
    /// Bloom mask of the symbols the expression may contain (bit `hash(name) % 64`).
    pub(crate) fn mask(&self) -> u64 {
        self.0.mask
    }
    pub(crate) fn num(&self) -> Option<Num> {
        match self.node() {
            Node::Rat(r) => Some(Num::R(*r)),
            Node::Float(f) => Some(Num::F(*f)),
            _ => None,
        }
    }

    /// The exact integer `i`.
    pub fn int(i: i64) -> Expr {
        intern(Node::Rat(Rational::integer(i as i128)))
    }
    /// The exact rational `n/d`; `d == 0` is [`SymError::DivisionByZero`].
    pub fn rational(n: i64, d: i64) -> Result<Expr, SymError> {
        Ok(Expr::from_rational(Rational::new(n as i128, d as i128)?))
    }
    /// The exact rational `r`.
    pub fn from_rational(r: Rational) -> Expr {
        intern(Node::Rat(r))
    }
    /// A float constant; NaN or infinite is [`SymError::NonFinite`]. `0.0` becomes the exact `0`.
    pub fn float(v: f64) -> Result<Expr, SymError> {
        if !v.is_finite() {
            return Err(SymError::NonFinite {
                what: "float constant".into(),
                value: v,
            });
        }
        Ok(Num::F(v).to_expr())
    }
    /// The symbol named `name` (same as [`Expr::symbol`]).
    pub fn sym(name: &str) -> Expr {
        Expr::symbol(&Symbol::new(name))
    }
    /// The symbol `s` as an expression.
    pub fn symbol(s: &Symbol) -> Expr {
        intern(Node::Sym(s.clone()))
    }
    /// The constant $\pi$.
    pub fn pi() -> Expr {
        intern(Node::Pi)
    }
    /// `0`.
    pub fn zero() -> Expr {
        Expr::int(0)
    }
    /// `1`.
    pub fn one() -> Expr {
        Expr::int(1)
    }

    /// The canonical sum $\sum_i t_i$ (flattened, like terms combined, sorted).
    pub fn sum<I: IntoIterator<Item = Expr>>(terms: I) -> Expr {
        struct Entry {
            term: Expr,
            coef: Num,
            changed: bool,
        }
        let mut constant = Num::ZERO;
        let mut acc: Vec<Entry> = Vec::new();
        let mut index: HashMap<u64, usize> = HashMap::new();
        let mut push = |t: &Expr, constant: &mut Num| {
            if let Some(c) = t.num() {
                *constant = constant.add(c);
                return;
            }
            let (c, fs) = term_parts(t);
            let found = if acc.len() < 16 {
                acc.iter().position(|e| term_parts(&e.term).1 == fs)
            } else {
                if index.is_empty() {
                    for (k, e) in acc.iter().enumerate() {
                        index.entry(slice_hash(term_parts(&e.term).1)).or_insert(k);
                    }
                }
                let h = slice_hash(fs);
                match index.get(&h) {
                    Some(&k) if term_parts(&acc[k].term).1 == fs => Some(k),
                    Some(_) => acc.iter().position(|e| term_parts(&e.term).1 == fs),
                    None => {
                        index.insert(h, acc.len());
                        None
                    }
                }
            };
            match found {
                Some(k) => {
                    acc[k].coef = acc[k].coef.add(c);
                    acc[k].changed = true;
                }
                None => acc.push(Entry {
                    term: t.clone(),
                    coef: c,
                    changed: false,
                }),
            }
        };
        for t in terms {
            match t.node() {
                Node::Add(v) => {
                    for s in v.iter() {
                        push(s, &mut constant);
                    }
                }
                _ => push(&t, &mut constant),
            }
        }
        let mut out: Vec<Expr> = acc
            .into_iter()
            .filter(|e| !e.coef.is_zero())
            .map(|e| {
                if e.changed {
                    with_coef_parts(e.coef, term_parts(&e.term).1)
                } else {
                    e.term
                }
            })
            .collect();
        out.sort_by(cmp_term);
        let has_const = !constant.is_zero();
        match (out.len(), has_const) {
            (0, _) => constant.to_expr(),
            (1, false) => out.pop().expect("one term"),
            _ => {
                if has_const {
                    out.insert(0, constant.to_expr());
                }
                intern(Node::Add(out.into_boxed_slice()))
            }
        }
    }

    /// The canonical product $\prod_i f_i$ (flattened, like bases combined, coefficient folded).
    pub fn product<I: IntoIterator<Item = Expr>>(factors: I) -> Expr {
        struct Entry {
            base: Expr,
            exp: Rational,
            factor: Expr,
            changed: bool,
        }
        let mut coef = Num::ONE;
        let mut index: HashMap<Expr, usize> = HashMap::new();
        let mut acc: Vec<Entry> = Vec::new();
        let mut overflow: Vec<Expr> = Vec::new();
        let mut push = |f: &Expr, coef: &mut Num| {
            if let Some(c) = f.num() {
                *coef = coef.mul(c);
                return;
            }
            let (b, e) = base_exp(f);
            let found = if acc.len() < 16 {
                acc.iter().position(|x| x.base == *b)
            } else {
                if index.is_empty() {
                    for (k, x) in acc.iter().enumerate() {
                        index.insert(x.base.clone(), k);
                    }
                }
                let k = index.get(b).copied();
                if k.is_none() {
                    index.insert(b.clone(), acc.len());
                }
                k
            };
            match found {
                Some(k) => match acc[k].exp.checked_add(&e) {
                    Some(s) => {
                        acc[k].exp = s;
                        acc[k].changed = true;
                    }
                    None => overflow.push(f.clone()),
                },
                None => acc.push(Entry {
                    base: b.clone(),
                    exp: e,
                    factor: f.clone(),
                    changed: false,
                }),
            }
        };
        for f in factors {
            match f.node() {
                Node::Mul(v) => {
                    for s in v.iter() {
                        push(s, &mut coef);
                    }
                }
                _ => push(&f, &mut coef),
            }
        }
        let acc: Vec<(Expr, Rational, Option<Expr>)> = acc
            .into_iter()
            .map(|e| (e.base, e.exp, (!e.changed).then_some(e.factor)))
            .collect();
        if coef.is_zero() {
            return Expr::zero();
        }
        let mut out: Vec<Expr> = overflow;
        // square roots of positive rationals combine: sqrt(2) sqrt(6) = sqrt(12) = 2 sqrt(3)
        let mut rad = Rational::ONE;
        let mut n_rad = 0;
        let mut pending: Vec<(Expr, Rational, Option<Expr>)> = Vec::with_capacity(acc.len());
        for (b, e, orig) in acc {
            if e == Rational::HALF
                && let Node::Rat(r) = b.node()
                && !r.is_negative()
                && let Some(x) = rad.checked_mul(r)
            {
                rad = x;
                n_rad += 1;
                continue;
            }
            pending.push((b, e, orig));
        }
        if !rad.is_one() || n_rad > 0 {
            pending.push((Expr::from_rational(rad), Rational::HALF, None));
        }
        for (b, e, orig) in pending {
            if e.is_zero() {
                continue;
            }
            if let Some(f) = orig {
                // an untouched canonical factor needs no rebuilding
                out.push(f);
                continue;
            }
            let p = Expr::pow_rat(&b, e);
            match p.num() {
                Some(c) => coef = coef.mul(c),
                None => {
                    if let Node::Mul(v) = p.node() {
                        // e.g. 2^(3/2) -> 2 * 2^(1/2): a numeric coefficient came out
                        for s in v.iter() {
                            match s.num() {
                                Some(c) => coef = coef.mul(c),
                                None => out.push(s.clone()),
                            }
                        }
                    } else {
                        out.push(p)
                    }
                }
            }
        }
        if coef.is_zero() {
            return Expr::zero();
        }
        out.sort_by(cmp_factor);
        if out.is_empty() {
            return coef.to_expr();
        }
        if out.len() == 1 {
            if coef.is_one() {
                return out.pop().expect("one factor");
            }
            if let Node::Add(terms) = out[0].node() {
                // distribute a numeric coefficient over a single sum: 2 (x + 1) = 2 x + 2
                return Expr::sum(terms.iter().map(|t| scale(t, coef)));
            }
        }
        if !coef.is_one() {
            out.insert(0, coef.to_expr());
        }
        intern(Node::Mul(out.into_boxed_slice()))
    }

    /// $b^e$ for a rational exponent (exact constant folding where the result is rational).
    ///
    /// # Panics
    /// When `b` is the exact `0` and `e < 0` (use [`Expr::checked_pow_rat`]).
    #[track_caller]
    pub fn pow_rat(b: &Expr, e: Rational) -> Expr {
        match Expr::checked_pow_rat(b, e) {
            Ok(p) => p,
            Err(err) => panic!("{err} (use checked_powi / checked_div for untrusted input)"),
        }
    }

    /// $b^e$ for a rational exponent; `0^e` with `e < 0` is [`SymError::DivisionByZero`].
    pub fn checked_pow_rat(b: &Expr, e: Rational) -> Result<Expr, SymError> {
        if e.is_zero() {
            return Ok(Expr::one());
        }
        if e.is_one() {
            return Ok(b.clone());
        }
        match b.node() {
            Node::Rat(r) => {
                if r.is_zero() {
                    if e.is_negative() {
                        return Err(SymError::DivisionByZero {
                            expr: format!("0^({e})"),
                        });
                    }
                    return Ok(Expr::zero());
                }
                if r.is_one() {
                    return Ok(Expr::one());
                }
                if e.is_integer() {
                    let n = e.numer();
                    if let Ok(n64) = i64::try_from(n)
                        && let Some(p) = r.checked_powi(n64)
                    {
                        return Ok(Expr::from_rational(p));
                    }
                    // too large for i128: keep the exact power unevaluated
                    return Ok(intern(Node::Pow(b.clone(), e)));
                }
                // fractional exponent: split e = k + f with 0 < f < 1
                let k = e.numer().div_euclid(e.denom());
                let f = Rational::checked_new(e.numer().rem_euclid(e.denom()), e.denom()).expect("reduced");
                if f == Rational::HALF
                    && !r.is_negative()
                    && let Some(pq) = r.numer().checked_mul(r.denom())
                {
                    // sqrt(p/q) = sqrt(p q)/q = s sqrt(t)/q with p q = s^2 t
                    let (sq, t) = split_square(pq);
                    let kk = i64::try_from(k).ok().and_then(|k| r.checked_powi(k));
                    let c = kk.and_then(|p| p.checked_mul(&Rational::checked_new(sq, r.denom())?));
                    if let Some(c) = c {
                        if t == 1 {
                            return Ok(Expr::from_rational(c));
                        }
                        let root = intern(Node::Pow(
                            Expr::from_rational(Rational::integer(t)),
                            Rational::HALF,
                        ));
                        if c.is_one() {
                            return Ok(root);
                        }
                        return Ok(intern(Node::Mul(Box::new([Expr::from_rational(c), root]))));
                    }
                }
                if k != 0
                    && !r.is_negative()
                    && let Some(p) = i64::try_from(k).ok().and_then(|k| r.checked_powi(k))
                {
                    let root = intern(Node::Pow(b.clone(), f));
                    return Ok(intern(Node::Mul(Box::new([Expr::from_rational(p), root]))));
                }
                Ok(intern(Node::Pow(b.clone(), e)))
            }
            Node::Float(x) => {
                let v = x.powf(e.to_f64());
                // fold only a finite, nonzero power: an overflow (inf) or an underflow of a
                // nonzero base to 0 stays the unevaluated power `x^e` (an exact 0 means zero)
                if v.is_finite() && v != 0.0 {
                    Ok(Num::F(v).to_expr())
                } else if *x == 0.0 {
                    Err(SymError::DivisionByZero {
                        expr: format!("0^({e})"),
                    })
                } else {
                    Ok(intern(Node::Pow(b.clone(), e)))
                }
            }
            Node::Pow(bb, e2) if e.is_integer() => match e2.checked_mul(&e) {
                Some(p) => Expr::checked_pow_rat(bb, p),
                None => Ok(intern(Node::Pow(b.clone(), e))),
            },
            Node::Mul(v) if e.is_integer() => {
                let mut fs = Vec::with_capacity(v.len());
                for f in v.iter() {
                    fs.push(Expr::checked_pow_rat(f, e)?);
                }
                Ok(Expr::product(fs))
            }
            _ => Ok(intern(Node::Pow(b.clone(), e))),
        }
    }

    /// `f(arg)` with the folding rules of the module docs.
    pub fn func(f: Func, arg: &Expr) -> Expr {
        if let Some(c) = arg.num() {
            if c.is_zero() {
                return match f {
                    Func::Sin | Func::Tan | Func::Abs => Expr::zero(),
                    Func::Cos | Func::Exp => Expr::one(),
                    Func::Ln => intern(Node::Func(f, arg.clone())),
                };
            }
            if f == Func::Ln && c.is_one() {
                return Expr::zero();
            }
            if f == Func::Abs {
                return if c.is_negative() {
                    c.neg().to_expr()
                } else {
                    arg.clone()
                };
            }
            if let Num::F(x) = c {
                let v = f.apply_f64(x);
                if v.is_finite() {
                    return Num::F(v).to_expr();
                }
            }
        }
        // integer multiples of pi
        if matches!(f, Func::Sin | Func::Cos | Func::Tan)
            && let Some(k) = pi_multiple(arg)
        {
            let even = k % 2 == 0;
            return match f {
                Func::Sin | Func::Tan => Expr::zero(),
                _ => Expr::int(if even { 1 } else { -1 }),
            };
        }
        if f == Func::Ln
            && let Node::Func(Func::Exp, a) = arg.node()
        {
            return a.clone();
        }
        if looks_negative(arg) {
            let m = -arg;
            return match f {
                Func::Sin | Func::Tan => -Expr::func(f, &m),
                Func::Cos | Func::Abs => Expr::func(f, &m),
                _ => intern(Node::Func(f, arg.clone())),
            };
        }
        intern(Node::Func(f, arg.clone()))
    }
}

/// `n = s^2 t` with the square part found by trial division by 2, 3, 5, ... up to 1000 and an
/// exact square-root test of the rest.
fn split_square(n: i128) -> (i128, i128) {
    let (mut s, mut t) = (1i128, n);
    let mut p = 2i128;
    while p <= 1000 && p * p <= t {
        while t % (p * p) == 0 {
            t /= p * p;
            s *= p;
        }
        p += if p == 2 { 1 } else { 2 };
    }
    if let Some(r) = Rational::integer(t).exact_sqrt() {
        s *= r.numer();
        t = 1;
    }
    (s, t)
}

fn pi_multiple(e: &Expr) -> Option<i128> {
    match e.node() {
        Node::Pi => Some(1),
        Node::Mul(v) if v.len() == 2 && matches!(v[1].node(), Node::Pi) => match v[0].node() {
            Node::Rat(r) if r.is_integer() => Some(r.numer()),
            _ => None,
        },
        _ => None,
    }
}

/// Whether the canonical form of `e` carries a leading minus sign (so `-e` is "positive").
pub(crate) fn looks_negative(e: &Expr) -> bool {
    match e.node() {
        Node::Rat(r) => r.is_negative(),
        Node::Float(f) => *f < 0.0,
        Node::Mul(v) => v[0].num().is_some_and(|c| c.is_negative()),
        Node::Add(v) => v.iter().find(|t| t.num().is_none()).is_some_and(looks_negative),
        _ => false,
    }
}

/// `(c, body)` with `t = c * body`, `body` non-numeric.
pub(crate) fn split_coef(t: &Expr) -> (Num, Expr) {
    match t.node() {
        Node::Mul(v) => match v[0].num() {
            Some(c) => {
                let body = if v.len() == 2 {
                    v[1].clone()
                } else {
                    intern(Node::Mul(v[1..].into()))
                };
                (c, body)
            }
            None => (Num::ONE, t.clone()),
        },
        _ => (Num::ONE, t.clone()),
    }
}

fn slice_hash(fs: &[Expr]) -> u64 {
    fs.iter().fold(FNV_OFF, |h, f| mix(h, f.0.hash))
}

/// `c * prod(fs)` for the canonical non-numeric factors `fs` of a term.
fn with_coef_parts(c: Num, fs: &[Expr]) -> Expr {
    if c.is_one() && fs.len() == 1 {
        return fs[0].clone();
    }
    if fs.len() == 1 && matches!(fs[0].node(), Node::Add(_)) {
        return Expr::product([c.to_expr(), fs[0].clone()]);
    }
    let mut out = Vec::with_capacity(fs.len() + 1);
    if !c.is_one() {
        out.push(c.to_expr());
    }
    out.extend(fs.iter().cloned());
    intern(Node::Mul(out.into_boxed_slice()))
}

/// `c * body` for a canonical non-numeric, non-sum `body` (no re-canonicalization needed).
fn with_coef(c: Num, body: &Expr) -> Expr {
    if c.is_one() {
        return body.clone();
    }
    match body.node() {
        Node::Mul(v) => {
            let mut out = Vec::with_capacity(v.len() + 1);
            out.push(c.to_expr());
            out.extend(v.iter().cloned());
            intern(Node::Mul(out.into_boxed_slice()))
        }
        Node::Add(_) => Expr::product([c.to_expr(), body.clone()]),
        _ => intern(Node::Mul(Box::new([c.to_expr(), body.clone()]))),
    }
}

fn scale(t: &Expr, c: Num) -> Expr {
    if let Some(x) = t.num() {
        return x.mul(c).to_expr();
    }
    let (c0, body) = split_coef(t);
    let k = c0.mul(c);
    if k.is_zero() {
        Expr::zero()
    } else {
        with_coef(k, &body)
    }
}

impl fmt::Debug for Expr {
    /// The text form.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.to_text())
    }
}
impl fmt::Display for Expr {
    /// The text form ([`Expr::to_text`]), which [`crate::parse()`] reads back.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.to_text())
    }
}

impl From<i64> for Expr {
    fn from(i: i64) -> Expr {
        Expr::int(i)
    }
}
impl From<Symbol> for Expr {
    fn from(s: Symbol) -> Expr {
        Expr::symbol(&s)
    }
}
impl From<&Symbol> for Expr {
    fn from(s: &Symbol) -> Expr {
        Expr::symbol(s)
    }
}
impl From<Rational> for Expr {
    fn from(r: Rational) -> Expr {
        Expr::from_rational(r)
    }
}
