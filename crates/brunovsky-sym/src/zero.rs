//! The zero test: decide $e = 0$ exactly where a normal form can, else by seeded sampling.

use std::collections::{HashMap, HashSet};

use crate::expr::{Expr, Func, Node, Symbol};
use crate::modular::{MODULAR_SEED, ModularProgram, ModularVerdict, decide_zero};
use crate::simplify::{EXPANSION_BUDGET, Rationalizer, trig_reduce, within_budget};

/// How a [`ZeroVerdict`] was reached.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ZeroMethod {
    /// Decided by an exact normal form (never wrong).
    Exact,
    /// Decided by the randomized identity test of [`crate::modular`]: exact arithmetic modulo
    /// primes above $2^{60}$ at `points` random points drawn from `seed`, every value zero. The
    /// expression is identically zero except with probability at most `error_bound()`
    /// ($\prod_k \deg / p_k$, Schwartz–Zippel with the degree bound `degree`). Only zero verdicts
    /// carry this method: a non-zero value modulo $p$ is a proof, reported as `Exact`.
    Randomized {
        /// Number of points evaluated.
        points: usize,
        /// The seed of the points.
        seed: u64,
        /// The bound on the numerator's degree used in the error bound.
        degree: u64,
    },
    /// Decided by evaluation at `points` pseudo-random points drawn from `seed` (a non-zero
    /// verdict is certain if a point gave a clearly non-zero value; a zero verdict is probabilistic).
    Sampled {
        /// Number of points evaluated.
        points: usize,
        /// The seed of the SplitMix64 generator.
        seed: u64,
    },
}

/// The answer of [`Expr::is_zero`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ZeroVerdict {
    /// $e = 0$ identically.
    Zero(ZeroMethod),
    /// $e \ne 0$ somewhere.
    NonZero(ZeroMethod),
}

impl ZeroVerdict {
    /// Whether the verdict is [`ZeroVerdict::Zero`].
    pub fn is_zero(&self) -> bool {
        matches!(self, ZeroVerdict::Zero(_))
    }
    /// The method that decided.
    pub fn method(&self) -> &ZeroMethod {
        match self {
            ZeroVerdict::Zero(m) | ZeroVerdict::NonZero(m) => m,
        }
    }
}

impl ZeroMethod {
    /// For [`ZeroMethod::Randomized`]: the probability bound that a zero verdict is wrong,
    /// $\prod_{k < \text{points}} \min(1, \deg / p_k)$; `0` for `Exact`, `None` for `Sampled`
    /// (floating-point sampling has no such bound).
    pub fn error_bound(&self) -> Option<f64> {
        match self {
            ZeroMethod::Exact => Some(0.0),
            ZeroMethod::Randomized { points, degree, .. } => Some(
                (0..*points)
                    .map(|k| {
                        let p = crate::modular::PRIMES[k % crate::modular::PRIMES.len()];
                        (*degree as f64 / p as f64).min(1.0)
                    })
                    .product(),
            ),
            ZeroMethod::Sampled { .. } => None,
        }
    }
}

impl std::fmt::Display for ZeroMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ZeroMethod::Exact => write!(f, "exact"),
            ZeroMethod::Randomized { points, .. } => write!(
                f,
                "randomized identity test ({points} points mod p > 2^60, error <= {:.1e})",
                self.error_bound().unwrap_or(1.0)
            ),
            ZeroMethod::Sampled { points, seed } => write!(f, "sampled ({points} points, seed {seed})"),
        }
    }
}

/// The seed of the sampling fallback (fixed, so verdicts are reproducible).
pub const SAMPLE_SEED: u64 = 0x5EED_B7A1_C0DE_0001;
/// Number of valid points the sampling fallback evaluates.
pub const SAMPLE_POINTS: usize = 16;

/// Magnitude scales of the sampled points, cycled: `|v| = scale * U(0.3, 2.1)`.
pub const SAMPLE_SCALES: [f64; 4] = [1.0, 3.0, 0.25, 6.0];
/// Relative tolerance of the sampling fallback: a value is "zero" when
/// $|e(p)| \le 10^{-9}\, m(p)$, with $m$ the magnitude bound of [`magnitude`].
pub const SAMPLE_RTOL: f64 = 1e-9;

/// SplitMix64 (Steele, Lea, Flood 2014): a tiny deterministic generator.
#[derive(Clone, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator started at `seed`.
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
}

/// Whether every atom of the expanded, trig-reduced numerator `n` is a symbol, `pi`, or
/// `sin`/`cos` of a bare symbol, with integer powers and no float constants: then the reduced
/// form is a normal form and `n != 0` proves `e != 0`.
fn in_exact_class(n: &Expr) -> bool {
    let mut stack = vec![n.clone()];
    let mut seen = HashSet::new();
    while let Some(e) = stack.pop() {
        if !seen.insert(e.clone()) {
            continue;
        }
        match e.node() {
            Node::Rat(_) | Node::Pi | Node::Sym(_) => {}
            Node::Float(_) => return false,
            Node::Add(v) | Node::Mul(v) => stack.extend(v.iter().cloned()),
            Node::Pow(b, k) => {
                if !k.is_integer() {
                    return false;
                }
                if matches!(b.node(), Node::Func(..)) && (k.is_negative() || k.numer() >= 2) {
                    // sin^2 must have been reduced; negative powers are not polynomial
                    if k.is_negative() {
                        return false;
                    }
                    if let Node::Func(Func::Sin, _) = b.node() {
                        return false;
                    }
                }
                if matches!(b.node(), Node::Add(_) | Node::Mul(_)) {
                    return false;
                }
                stack.push(b.clone());
            }
            Node::Func(f, a) => {
                if !matches!(f, Func::Sin | Func::Cos) || a.as_symbol().is_none() {
                    return false;
                }
            }
        }
    }
    true
}

/// Value and a rounding-magnitude bound $m$ of `e` at a point: $m(\sum t_i) = \sum m(t_i)$,
/// $m(\prod f_i) = \prod m(f_i)$, so cancellation in a sum leaves $|e| \ll m$.
pub fn magnitude(e: &Expr, at: &HashMap<Symbol, f64>) -> Option<(f64, f64)> {
    fn rec(e: &Expr, at: &HashMap<Symbol, f64>, memo: &mut HashMap<Expr, (f64, f64)>) -> Option<(f64, f64)> {
        if let Some(r) = memo.get(e) {
            return Some(*r);
        }
        let r = match e.node() {
            Node::Add(v) => {
                let (mut s, mut m) = (0.0, 0.0);
                for t in v.iter() {
                    let (a, b) = rec(t, at, memo)?;
                    s += a;
                    m += b;
                }
                (s, m)
            }
            Node::Mul(v) => {
                let (mut s, mut m) = (1.0, 1.0);
                for t in v.iter() {
                    let (a, b) = rec(t, at, memo)?;
                    s *= a;
                    m *= b;
                }
                (s, m)
            }
            Node::Pow(b, k) => {
                let (a, mb) = rec(b, at, memo)?;
                let v = crate::calculus::pow_f64(a, *k)?;
                let m = if k.is_negative() {
                    v.abs()
                } else {
                    crate::calculus::pow_f64(mb, *k)?
                };
                (v, m.max(v.abs()))
            }
            Node::Func(f, a) => {
                let (x, m) = rec(a, at, memo)?;
                if *f == Func::Ln && x <= 0.0 {
                    return None;
                }
                let v = f.apply_f64(x);
                (v, v.abs().max(1.0) * m.max(1.0))
            }
            _ => {
                let v = e.eval(at).ok()?;
                (v, v.abs())
            }
        };
        if !r.0.is_finite() || !r.1.is_finite() {
            return None;
        }
        memo.insert(e.clone(), r);
        Some(r)
    }
    rec(e, at, &mut HashMap::new())
}

fn sampled(e: &Expr) -> ZeroVerdict {
    let syms: Vec<Symbol> = e.free_symbols().into_iter().collect();
    let mut rng = SplitMix64::new(SAMPLE_SEED);
    let mut valid = 0;
    let mut attempts = 0;
    while valid < SAMPLE_POINTS && attempts < 20 * SAMPLE_POINTS {
        attempts += 1;
        // alternate between points of mixed sign and positive points (for ln, sqrt),
        // and spread the magnitudes over [0.075, 12.6] so that an expression that is
        // zero only on part of the line (`x - 2.5 + |x - 2.5|`) is caught
        let positive = attempts % 2 == 0;
        let scale = SAMPLE_SCALES[(attempts / 2) % SAMPLE_SCALES.len()];
        let at: HashMap<Symbol, f64> = syms
            .iter()
            .map(|s| {
                let v = scale * rng.uniform(0.3, 2.1);
                let neg = !positive && rng.next_u64() & 1 == 1;
                (s.clone(), if neg { -v } else { v })
            })
            .collect();
        let Some((v, m)) = magnitude(e, &at) else { continue };
        valid += 1;
        if v.abs() > SAMPLE_RTOL * m.max(f64::MIN_POSITIVE) && v != 0.0 {
            return ZeroVerdict::NonZero(ZeroMethod::Sampled {
                points: valid,
                seed: SAMPLE_SEED,
            });
        }
    }
    if valid == 0 {
        // undefined at every point tried: not shown to be zero
        return ZeroVerdict::NonZero(ZeroMethod::Sampled {
            points: 0,
            seed: SAMPLE_SEED,
        });
    }
    ZeroVerdict::Zero(ZeroMethod::Sampled {
        points: valid,
        seed: SAMPLE_SEED,
    })
}

/// The exact decision by the rational normal form and $\sin^2 \to 1 - \cos^2$, when it stays
/// within [`crate::EXPANSION_BUDGET`] monomial products and the remainder is a normal
/// form (or zero); `None` otherwise.
fn exact_normal_form(e: &Expr) -> Option<ZeroVerdict> {
    within_budget(EXPANSION_BUDGET, || {
        let mut rz = Rationalizer::new(true);
        let r = rz.run(e);
        let n = trig_reduce(&r.num, true);
        if n.is_exact_zero() {
            Some(ZeroVerdict::Zero(ZeroMethod::Exact))
        } else if in_exact_class(&n) {
            Some(ZeroVerdict::NonZero(ZeroMethod::Exact))
        } else {
            None
        }
    })
    .flatten()
}

impl Expr {
    /// Decide $e = 0$ (as a function of its symbols), never expanding beyond a budget.
    ///
    /// 1. In the modular class of [`crate::modular`] (rationals, symbols, $\pi$, integer powers,
    ///    $\sin$/$\cos$/$\tan$/$\exp$ of linear forms in the symbols): the expression is evaluated
    ///    with exact arithmetic modulo primes above $2^{60}$ at random points, one pass over the
    ///    DAG each. A non-zero value proves $e \ne 0$: `NonZero(Exact)`. All values zero: step 2
    ///    may upgrade the verdict to `Zero(Exact)`; otherwise it is `Zero(Randomized)`, wrong with
    ///    probability at most [`ZeroMethod::error_bound`] ($\le 10^{-30}$).
    /// 2. The exact normal form, within [`crate::EXPANSION_BUDGET`] monomial
    ///    products: $e = N/D$ ($\tan = \sin/\cos$, $\sin$/$\cos$ of integer combinations of
    ///    symbols and of $\pi/2$ expanded by the addition formulas), then $N$ expanded with
    ///    $\sin^2 a \to 1 - \cos^2 a$. A remainder $0$ gives `Zero(Exact)`; a non-zero remainder
    ///    whose atoms are all symbols, $\pi$ or $\sin$/$\cos$ of a symbol is a normal form:
    ///    `NonZero(Exact)`.
    /// 3. Otherwise the expression is evaluated in floating point at [`SAMPLE_POINTS`] seeded
    ///    points (`Sampled`).
    ///
    /// `Exact` is never wrong; `Randomized` and `Sampled` zeros are probabilistic, and only the
    /// first has an error bound.
    ///
    /// # Examples
    /// ```
    /// use brunovsky_sym::{parse, ZeroMethod};
    /// let v = parse("sin(x)^2 + cos(x)^2 - 1").unwrap().is_zero();
    /// assert!(v.is_zero() && *v.method() == ZeroMethod::Exact);
    /// let v = parse("sin(2*x) - 2*sin(x)*cos(x) + 1/1000000").unwrap().is_zero();
    /// assert!(!v.is_zero() && *v.method() == ZeroMethod::Exact);
    /// let v = parse("exp(x)*exp(-x) - 1").unwrap().is_zero();
    /// assert!(v.is_zero());
    /// ```
    pub fn is_zero(&self) -> ZeroVerdict {
        if self.is_exact_zero() {
            return ZeroVerdict::Zero(ZeroMethod::Exact);
        }
        if let Some(c) = self.num() {
            return if c.is_zero() {
                ZeroVerdict::Zero(ZeroMethod::Exact)
            } else {
                ZeroVerdict::NonZero(ZeroMethod::Exact)
            };
        }
        // 1. the randomized identity test with exact arithmetic: one pass over the DAG per point
        if let Some(prog) = ModularProgram::new(std::slice::from_ref(self)) {
            match decide_zero(&prog) {
                // a non-zero residue at an integer point is a proof
                ModularVerdict::NonZero => return ZeroVerdict::NonZero(ZeroMethod::Exact),
                ModularVerdict::Zero { points, .. } => {
                    // 2. an exact normal form upgrades the verdict where it stays small
                    return match exact_normal_form(self) {
                        Some(v) => v,
                        None => ZeroVerdict::Zero(ZeroMethod::Randomized {
                            points,
                            seed: MODULAR_SEED,
                            degree: prog.degree_bound(),
                        }),
                    };
                }
                ModularVerdict::Undefined => {}
            }
        }
        // 3. outside the class: the exact normal form within its budget, else sampling
        if let Some(v) = exact_normal_form(self) {
            return v;
        }
        sampled(self)
    }
}
