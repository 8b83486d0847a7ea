//! Interval arithmetic over [`Expr`]: guaranteed enclosures of a formula's range on a box.
//!
//! An [`Interval`] $[a, b]$ stands for every real in it. Each operation returns an interval that
//! contains $\{x \circ y : x \in X, y \in Y\}$ (the *inclusion property*), so an expression
//! evaluated over a box $B = X_1 \times \dots \times X_n$ gives $F(B) \supseteq \{f(x) : x \in B\}$.
//!
//! **Rounding.** `+ - * /` and `sqrt` are correctly rounded in IEEE 754, so the exact result of
//! an endpoint operation lies within one ulp of the computed one: the lower end is moved down
//! with [`f64::next_down`] and the upper end up with [`f64::next_up`] (for sums and products
//! only when the exact rounding error, from TwoSum or `fma`, shows the computed end is on the
//! wrong side, so exact results such as $1 + [0, 1]$ stay exact). `sin`, `cos`, `tan`,
//! `exp`, `ln` and `powf` come from the platform's libm, which is not correctly rounded;
//! glibc documents at most 1–2 ulp of error for these on x86-64 and aarch64 ("Errors in Math
//! Functions" of the glibc manual), so their results are widened by [`LIBM_ULPS`] = 4 ulp each
//! way. The constant $\pi$ is enclosed in `[PI, next_up(PI)]` (`f64::consts::PI` is the double
//! just below $\pi$); a rational is exact when it is an integer of at most 53 bits, else widened
//! by 2 ulp (its `to_f64` is one rounded division of two rounded integers).
//!
//! **Extrema.** $\sin$ and $\cos$ attain $\pm 1$ at $\pi/2 + k\pi$ and $k\pi$; whether such a point
//! lies in $X$ is decided with a relative margin of $10^{-12}$ on $(x - c)/2\pi$, so an
//! extremum is included whenever it might lie in $X$ (never missed), and otherwise the function
//! is monotone on $X$ and its range is spanned by the end values.
//!
//! **Decoration.** In the spirit of IEEE 1788's `com`/`dac` decorations, an [`Enclosure`]
//! carries `continuous`: `true` only when every operation of the expression was defined,
//! continuous and bounded on the whole box (IEEE 1788's `com`: no intermediate with an infinite
//! end, which also catches `f64` overflow, no division by an interval containing 0, no `ln` or fractional
//! power of an interval reaching $\le 0$ / $< 0$, no pole of `tan`, no non-finite constant). When
//! it is `false` the value is still an enclosure of the values where the expression *is*
//! defined, but a pole or a domain error may lie in the box, so no certificate (no zero, a
//! unique zero) may rest on it. Poles and domain errors are thus never hidden.
//!
//! # Examples
//! ```
//! use brunovsky_sym::interval::{Interval, IntervalProgram};
//! use brunovsky_sym::{parse, Symbol};
//! let x = Symbol::new("x");
//! let p = IntervalProgram::new(&[parse("cos(x)").unwrap(), parse("1/x").unwrap()], &[x]).unwrap();
//! let out = p.eval(&[Interval::new(-1.0, 1.0).unwrap()]);
//! assert!(out[0].continuous && out[0].value.lo() > 0.54 && out[0].value.hi() >= 1.0);
//! assert!(!out[1].continuous); // the pole at x = 0 is in the box
//! ```
//!
//! ## References
//! - R. E. Moore, R. B. Kearfott, M. J. Cloud, *Introduction to Interval Analysis*, SIAM 2009.
//! - IEEE Std 1788-2015, *Standard for Interval Arithmetic* (decorations, §8).

use std::collections::HashMap;
use std::f64::consts::PI;

use crate::SymError;
use crate::expr::{Expr, Func, Node, Rational, Symbol};

/// Ulps by which a libm result (`sin cos tan exp ln powf`) is widened each way (module docs).
pub const LIBM_ULPS: u32 = 4;

/// Above this magnitude an argument of `sin`/`cos` gets the range $[-1, 1]$ (the reduction
/// margin of the extremum test is relative to $|x|/2\pi$).
const TRIG_ARG_MAX: f64 = 1e9;

/// A closed interval $[lo, hi]$ of reals, $lo \le hi$; the ends may be $\mp\infty$
/// ($(-\infty, \infty)$ is [`Interval::ENTIRE`]). Never empty, never NaN.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    lo: f64,
    hi: f64,
}

fn down(x: f64) -> f64 {
    if x.is_nan() {
        f64::NEG_INFINITY
    } else {
        x.next_down()
    }
}

fn up(x: f64) -> f64 {
    if x.is_nan() { f64::INFINITY } else { x.next_up() }
}

fn down_n(mut x: f64, n: u32) -> f64 {
    for _ in 0..n {
        x = down(x);
    }
    x
}

fn up_n(mut x: f64, n: u32) -> f64 {
    for _ in 0..n {
        x = up(x);
    }
    x
}

/// The exact error of `s = a + b` (Knuth's TwoSum, exact in round-to-nearest without overflow).
fn two_sum_err(a: f64, b: f64, s: f64) -> f64 {
    let bb = s - a;
    (a - (s - bb)) + (b - bb)
}

/// The largest double $\le a + b$.
fn add_down(a: f64, b: f64) -> f64 {
    let s = a + b;
    if !s.is_finite() {
        return if s.is_nan() { f64::NEG_INFINITY } else { s };
    }
    if two_sum_err(a, b, s) < 0.0 {
        s.next_down()
    } else {
        s
    }
}

/// The smallest double $\ge a + b$.
fn add_up(a: f64, b: f64) -> f64 {
    let s = a + b;
    if !s.is_finite() {
        return if s.is_nan() { f64::INFINITY } else { s };
    }
    if two_sum_err(a, b, s) > 0.0 {
        s.next_up()
    } else {
        s
    }
}

/// Below this magnitude a product's error may not be representable (`fma` exactness needs a
/// normal product with room below it); such products are widened by one ulp unconditionally.
const FMA_EXACT_MIN: f64 = 1e-290;

/// A double $\le a b$ (the largest when the error term is exact), with $0 \cdot \infty = 0$.
fn mul_down(a: f64, b: f64) -> f64 {
    if a == 0.0 || b == 0.0 {
        return 0.0;
    }
    let p = a * b;
    if !p.is_finite() || p.abs() < FMA_EXACT_MIN {
        return if p.is_finite() { down(p) } else { p };
    }
    if a.mul_add(b, -p) < 0.0 { p.next_down() } else { p }
}

/// A double $\ge a b$ (the smallest when the error term is exact), with $0 \cdot \infty = 0$.
fn mul_up(a: f64, b: f64) -> f64 {
    if a == 0.0 || b == 0.0 {
        return 0.0;
    }
    let p = a * b;
    if !p.is_finite() || p.abs() < FMA_EXACT_MIN {
        return if p.is_finite() { up(p) } else { p };
    }
    if a.mul_add(b, -p) > 0.0 { p.next_up() } else { p }
}

impl Interval {
    /// $(-\infty, \infty)$.
    pub const ENTIRE: Interval = Interval {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };

    /// $[lo, hi]$.
    ///
    /// # Errors
    /// [`SymError::NonFinite`] when an end is NaN, or `lo > hi` (then `value` is `lo`).
    pub fn new(lo: f64, hi: f64) -> Result<Interval, SymError> {
        if lo.is_nan() || hi.is_nan() || lo > hi {
            return Err(SymError::NonFinite {
                what: format!("interval [{lo}, {hi}] (ends must be numbers with lower <= upper)"),
                value: if lo.is_nan() { lo } else { hi },
            });
        }
        Ok(Interval { lo, hi })
    }

    /// The point interval $[x, x]$ (`ENTIRE` for NaN).
    pub fn point(x: f64) -> Interval {
        if x.is_nan() {
            Interval::ENTIRE
        } else {
            Interval { lo: x, hi: x }
        }
    }

    /// `[lo, hi]` from computed ends: NaN ends become infinite, swapped ends are sorted
    /// (internal constructor of the operations; every caller passes outward-rounded ends).
    fn raw(lo: f64, hi: f64) -> Interval {
        let lo = if lo.is_nan() { f64::NEG_INFINITY } else { lo };
        let hi = if hi.is_nan() { f64::INFINITY } else { hi };
        if lo <= hi {
            Interval { lo, hi }
        } else {
            Interval { lo: hi, hi: lo }
        }
    }

    /// The lower end.
    pub fn lo(&self) -> f64 {
        self.lo
    }
    /// The upper end.
    pub fn hi(&self) -> f64 {
        self.hi
    }
    /// The midpoint $(lo + hi)/2$ (finite: `0` for `ENTIRE`, the finite end clamped for a
    /// half-unbounded interval), always inside the interval.
    pub fn mid(&self) -> f64 {
        match (self.lo.is_finite(), self.hi.is_finite()) {
            (true, true) => {
                let m = 0.5 * self.lo + 0.5 * self.hi;
                m.clamp(self.lo, self.hi)
            }
            (false, false) => 0.0,
            (true, false) => self.lo.max(0.0),
            (false, true) => self.hi.min(0.0),
        }
    }
    /// The width $hi - lo$ (rounded up; `inf` when unbounded).
    pub fn width(&self) -> f64 {
        up(self.hi - self.lo)
    }
    /// The radius $(hi - lo)/2$, rounded up.
    pub fn rad(&self) -> f64 {
        up(0.5 * self.width())
    }
    /// The magnitude $\max_{x \in X} |x|$.
    pub fn mag(&self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }
    /// The mignitude $\min_{x \in X} |x|$ (0 when $0 \in X$).
    pub fn mig(&self) -> f64 {
        if self.contains(0.0) {
            0.0
        } else {
            self.lo.abs().min(self.hi.abs())
        }
    }
    /// `lo <= x <= hi`.
    pub fn contains(&self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }
    /// `true` when $0 \in X$.
    pub fn contains_zero(&self) -> bool {
        self.contains(0.0)
    }
    /// `true` when `self` lies in the interior of `other`: `other.lo < lo` and `hi < other.hi`.
    pub fn interior_of(&self, other: &Interval) -> bool {
        other.lo < self.lo && self.hi < other.hi
    }
    /// The intersection $X \cap Y$, `None` when empty.
    pub fn intersect(&self, o: &Interval) -> Option<Interval> {
        let lo = self.lo.max(o.lo);
        let hi = self.hi.min(o.hi);
        (lo <= hi).then_some(Interval { lo, hi })
    }
    /// The hull $[\min(lo), \max(hi)]$ of both.
    pub fn hull(&self, o: &Interval) -> Interval {
        Interval {
            lo: self.lo.min(o.lo),
            hi: self.hi.max(o.hi),
        }
    }
    /// The two halves $[lo, m]$, $[m, hi]$ at the midpoint.
    pub fn bisect(&self) -> (Interval, Interval) {
        let m = self.mid();
        (Interval { lo: self.lo, hi: m }, Interval { lo: m, hi: self.hi })
    }

    /// $X + Y = [lo_X + lo_Y, hi_X + hi_Y]$, rounded outward.
    #[allow(clippy::should_implement_trait)]
    pub fn add(self, o: Interval) -> Interval {
        Interval::raw(add_down(self.lo, o.lo), add_up(self.hi, o.hi))
    }
    /// $X - Y = [lo_X - hi_Y, hi_X - lo_Y]$, rounded outward.
    #[allow(clippy::should_implement_trait)]
    pub fn sub(self, o: Interval) -> Interval {
        Interval::raw(add_down(self.lo, -o.hi), add_up(self.hi, -o.lo))
    }
    /// $-X = [-hi, -lo]$ (exact).
    #[allow(clippy::should_implement_trait)]
    pub fn neg(self) -> Interval {
        Interval {
            lo: -self.hi,
            hi: -self.lo,
        }
    }
    /// $X Y$: the hull of the four end products, rounded outward ($0 \cdot \infty = 0$).
    ///
    /// Sums and products round each end to the nearest double on the safe side: the rounding
    /// error is computed exactly (TwoSum; `fma` for products) and an end moves by one ulp only
    /// when the computed value lies on the wrong side of the exact one.
    #[allow(clippy::should_implement_trait)]
    pub fn mul(self, o: Interval) -> Interval {
        let ends = [(self.lo, o.lo), (self.lo, o.hi), (self.hi, o.lo), (self.hi, o.hi)];
        let lo = ends
            .iter()
            .map(|&(a, b)| mul_down(a, b))
            .fold(f64::INFINITY, f64::min);
        let hi = ends
            .iter()
            .map(|&(a, b)| mul_up(a, b))
            .fold(f64::NEG_INFINITY, f64::max);
        Interval::raw(lo, hi)
    }
    /// $c X$ for a point `c`.
    pub fn scale(self, c: f64) -> Interval {
        self.mul(Interval::point(c))
    }
    /// $1 / X$ and whether it is defined on all of $X$ ($0 \notin X$); when $0 \in X$ the value
    /// is [`Interval::ENTIRE`] (the reciprocal is unbounded near the pole).
    pub fn recip(self) -> (Interval, bool) {
        if self.contains_zero() {
            return (Interval::ENTIRE, false);
        }
        (Interval::raw(down(1.0 / self.hi), up(1.0 / self.lo)), true)
    }
    /// $X / Y = X \cdot (1/Y)$ and whether it is defined on the box ($0 \notin Y$).
    #[allow(clippy::should_implement_trait)]
    pub fn div(self, o: Interval) -> (Interval, bool) {
        if o.contains_zero() {
            return (Interval::ENTIRE, false);
        }
        let p = [self.lo / o.lo, self.lo / o.hi, self.hi / o.lo, self.hi / o.hi];
        if p.iter().any(|v| v.is_nan()) {
            // inf / inf: fall back to the reciprocal form
            return (self.mul(o.recip().0), true);
        }
        let lo = p.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = p.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (Interval::raw(down(lo), up(hi)), true)
    }
    /// $|X|$ (exact).
    pub fn abs(self) -> Interval {
        Interval {
            lo: self.mig(),
            hi: self.mag(),
        }
    }
    /// $\sqrt{X}$ on $X \cap [0, \infty)$ and whether $X \subseteq [0, \infty)$; `ENTIRE`
    /// (undefined) when $X < 0$ entirely.
    pub fn sqrt(self) -> (Interval, bool) {
        if self.hi < 0.0 {
            return (Interval::ENTIRE, false);
        }
        let ok = self.lo >= 0.0;
        let lo = self.lo.max(0.0);
        (Interval::raw(down(lo.sqrt()).max(0.0), up(self.hi.sqrt())), ok)
    }
    /// $X^n$ for an integer $n \ge 0$ by repeated squaring of nonnegative intervals (each
    /// product rounded outward): for even $n$ the range is $[\mathrm{mig}^n, \mathrm{mag}^n]$,
    /// for odd $n$ it is $[lo^n, hi^n]$.
    pub fn powu(self, n: u64) -> Interval {
        if n == 0 {
            return Interval::point(1.0);
        }
        if n == 1 {
            return self;
        }
        // enclosure of t^n for t >= 0
        let pow_pos = |t: f64| -> Interval {
            let mut base = Interval::point(t);
            let mut acc = Interval::point(1.0);
            let mut k = n;
            while k > 0 {
                if k & 1 == 1 {
                    acc = acc.mul(base);
                }
                k >>= 1;
                if k > 0 {
                    base = base.mul(base);
                }
            }
            Interval::raw(acc.lo.max(0.0), acc.hi)
        };
        if n.is_multiple_of(2) {
            let a = pow_pos(self.mig());
            let b = pow_pos(self.mag());
            Interval::raw(a.lo, b.hi)
        } else {
            // odd: monotone, t^n = sign(t) |t|^n
            let odd = |t: f64| -> Interval {
                let p = pow_pos(t.abs());
                if t < 0.0 { p.neg() } else { p }
            };
            Interval::raw(odd(self.lo).lo, odd(self.hi).hi)
        }
    }
    /// $X^k$ for a rational $k$ (as [`Expr::eval`] defines it: integer powers everywhere, a
    /// negative one except at 0, fractional powers for $x \ge 0$ only), and whether it is
    /// defined and continuous on all of $X$.
    pub fn pow_rat(self, k: Rational) -> (Interval, bool) {
        if k.is_integer() {
            let n = k.numer();
            let m = n.unsigned_abs();
            let m = u64::try_from(m).unwrap_or(u64::MAX);
            if n >= 0 {
                return (self.powu(m), true);
            }
            return self.powu(m).recip();
        }
        // fractional: x >= 0
        if self.hi < 0.0 || (self.hi == 0.0 && k.is_negative()) {
            return (Interval::ENTIRE, false);
        }
        let ok = self.lo >= 0.0 && !(k.is_negative() && self.lo == 0.0);
        let x = Interval::raw(self.lo.max(0.0), self.hi);
        if k.denom() == 2 {
            // x^(n/2) = sqrt(x)^n, sqrt correctly rounded
            let (s, _) = x.sqrt();
            let (v, d) = s.pow_rat(Rational::integer(k.numer()));
            return (v, ok && d);
        }
        let e = k.to_f64();
        // t^e is monotone on [0, inf): increasing for e > 0, decreasing for e < 0
        let (a, b) = (x.lo.powf(e), x.hi.powf(e));
        let (lo, hi) = if e > 0.0 { (a, b) } else { (b, a) };
        let lo = down_n(lo, LIBM_ULPS).max(0.0);
        (Interval::raw(lo, up_n(hi, LIBM_ULPS)), ok)
    }
    /// $e^X = [e^{lo}, e^{hi}]$, widened by [`LIBM_ULPS`].
    pub fn exp(self) -> Interval {
        Interval::raw(
            down_n(self.lo.exp(), LIBM_ULPS).max(0.0),
            up_n(self.hi.exp(), LIBM_ULPS),
        )
    }
    /// $\ln X$ on $X \cap (0, \infty)$ and whether $X \subseteq (0, \infty)$.
    pub fn ln(self) -> (Interval, bool) {
        if self.hi <= 0.0 {
            return (Interval::ENTIRE, false);
        }
        let ok = self.lo > 0.0;
        let lo = if ok {
            down_n(self.lo.ln(), LIBM_ULPS)
        } else {
            f64::NEG_INFINITY
        };
        (Interval::raw(lo, up_n(self.hi.ln(), LIBM_ULPS)), ok)
    }
    /// `true` when some $c + 2k\pi$ ($k$ an integer) might lie in $X$ (never a false `false`).
    fn may_contain_shift(&self, c: f64) -> bool {
        let two_pi = 2.0 * PI;
        let a = (self.lo - c) / two_pi;
        let b = (self.hi - c) / two_pi;
        let a = a - 1e-12 * (1.0 + a.abs());
        let b = b + 1e-12 * (1.0 + b.abs());
        a.ceil() <= b.floor()
    }
    /// The range of a $2\pi$-periodic function with maximum 1 at `cmax + 2k pi`, minimum -1 at
    /// `cmin + 2k pi`, monotone between, given its f64 implementation `f`.
    fn periodic(self, f: fn(f64) -> f64, cmax: f64, cmin: f64) -> Interval {
        if !self.lo.is_finite()
            || !self.hi.is_finite()
            || self.mag() > TRIG_ARG_MAX
            || self.width() >= 2.0 * PI
        {
            return Interval { lo: -1.0, hi: 1.0 };
        }
        let (fa, fb) = (f(self.lo), f(self.hi));
        let hi = if self.may_contain_shift(cmax) {
            1.0
        } else {
            up_n(fa.max(fb), LIBM_ULPS).min(1.0)
        };
        let lo = if self.may_contain_shift(cmin) {
            -1.0
        } else {
            down_n(fa.min(fb), LIBM_ULPS).max(-1.0)
        };
        Interval::raw(lo, hi)
    }
    /// $\sin X$, with the exact extrema $\pm 1$ at $\pm\pi/2 + 2k\pi$ (module docs).
    pub fn sin(self) -> Interval {
        self.periodic(f64::sin, 0.5 * PI, -0.5 * PI)
    }
    /// $\cos X$, with the exact extrema $1$ at $2k\pi$ and $-1$ at $\pi + 2k\pi$.
    pub fn cos(self) -> Interval {
        self.periodic(f64::cos, 0.0, PI)
    }
    /// $\tan X$ and whether $X$ is free of the poles $\pi/2 + k\pi$ (then $\tan$ is increasing
    /// on $X$); `ENTIRE` when a pole might lie in $X$.
    pub fn tan(self) -> (Interval, bool) {
        if !self.lo.is_finite()
            || !self.hi.is_finite()
            || self.mag() > TRIG_ARG_MAX
            || self.width() >= PI
            || self.may_contain_shift(0.5 * PI)
            || self.may_contain_shift(-0.5 * PI)
        {
            return (Interval::ENTIRE, false);
        }
        (
            Interval::raw(down_n(self.lo.tan(), LIBM_ULPS), up_n(self.hi.tan(), LIBM_ULPS)),
            true,
        )
    }
}

impl std::fmt::Display for Interval {
    /// `[lo, hi]` with shortest round-trip ends.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "[{}, {}]", self.lo, self.hi)
    }
}

/// The value of an expression over a box: an enclosure of its range, and whether the
/// expression is defined and continuous on the whole box (module docs, "Decoration").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Enclosure {
    /// Contains $f(x)$ for every $x$ of the box where $f$ is defined.
    pub value: Interval,
    /// `true` only when $f$ and every intermediate of it are defined, continuous and bounded on
    /// the whole box (IEEE 1788 `com`; module docs).
    pub continuous: bool,
}

impl Enclosure {
    /// `true` when the box certainly holds no zero of $f$ and no point where $f$ is undefined:
    /// $f$ is continuous on the box and $0 \notin F(B)$.
    pub fn certainly_nonzero(&self) -> bool {
        self.continuous && !self.value.contains_zero()
    }
}

#[derive(Debug, Clone)]
enum Step {
    Const(Interval, bool),
    Input(usize),
    Add(Vec<usize>),
    Mul(Vec<usize>),
    Pow(usize, Rational),
    Func(Func, usize),
}

/// A straight-line interval program for several expressions over an input layout (one node of
/// the DAG = one step, so common subexpressions are evaluated once).
///
/// $[f_1, \dots, f_k]{(B)}$ for a box $B$ given as one [`Interval`] per input; the result of
/// each output is an [`Enclosure`] (module docs).
#[derive(Debug, Clone)]
pub struct IntervalProgram {
    n_inputs: usize,
    steps: Vec<Step>,
    outputs: Vec<usize>,
}

fn rational_interval(r: &Rational) -> Interval {
    let v = r.to_f64();
    if r.is_integer() && r.numer().unsigned_abs() <= 1u128 << 53 {
        Interval::point(v)
    } else {
        Interval::raw(down_n(v, 2), up_n(v, 2))
    }
}

impl IntervalProgram {
    /// Compiles `exprs` over `inputs` (every symbol of `exprs` must be an input).
    ///
    /// # Errors
    /// [`SymError::UnboundSymbol`] for a symbol that is not in `inputs`.
    pub fn new(exprs: &[Expr], inputs: &[Symbol]) -> Result<IntervalProgram, SymError> {
        let slot: HashMap<&Symbol, usize> = inputs.iter().enumerate().map(|(i, s)| (s, i)).collect();
        let mut index: HashMap<Expr, usize> = HashMap::new();
        let mut steps: Vec<Step> = Vec::new();
        for root in exprs {
            let mut stack: Vec<(Expr, bool)> = vec![(root.clone(), false)];
            while let Some((e, done)) = stack.pop() {
                if index.contains_key(&e) {
                    continue;
                }
                if !done {
                    stack.push((e.clone(), true));
                    for c in e.children() {
                        if !index.contains_key(c) {
                            stack.push((c.clone(), false));
                        }
                    }
                    continue;
                }
                let step = match e.node() {
                    Node::Rat(r) => Step::Const(rational_interval(r), true),
                    Node::Float(f) if f.is_finite() => Step::Const(Interval::point(*f), true),
                    Node::Float(_) => Step::Const(Interval::ENTIRE, false),
                    Node::Pi => Step::Const(Interval { lo: PI, hi: up(PI) }, true),
                    Node::Sym(s) => Step::Input(*slot.get(s).ok_or_else(|| SymError::UnboundSymbol {
                        name: s.name().to_string(),
                    })?),
                    Node::Add(v) => Step::Add(v.iter().map(|c| index[c]).collect()),
                    Node::Mul(v) => Step::Mul(v.iter().map(|c| index[c]).collect()),
                    Node::Pow(b, k) => Step::Pow(index[b], *k),
                    Node::Func(f, a) => Step::Func(*f, index[a]),
                };
                index.insert(e, steps.len());
                steps.push(step);
            }
        }
        let outputs = exprs.iter().map(|e| index[e]).collect();
        Ok(IntervalProgram {
            n_inputs: inputs.len(),
            steps,
            outputs,
        })
    }

    /// Number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }

    /// Number of outputs.
    pub fn n_outputs(&self) -> usize {
        self.outputs.len()
    }

    /// The enclosures of the outputs over the box `inputs`.
    ///
    /// # Panics
    /// If `inputs.len() != n_inputs()`.
    #[track_caller]
    pub fn eval(&self, inputs: &[Interval]) -> Vec<Enclosure> {
        let mut ws = Vec::new();
        self.eval_into(inputs, &mut ws);
        self.outputs.iter().map(|&i| ws[i]).collect()
    }

    /// As [`IntervalProgram::eval`], reusing `ws` as the workspace (one entry per step).
    ///
    /// # Panics
    /// If `inputs.len() != n_inputs()`.
    #[track_caller]
    pub fn eval_into(&self, inputs: &[Interval], ws: &mut Vec<Enclosure>) {
        assert_eq!(
            inputs.len(),
            self.n_inputs,
            "IntervalProgram::eval: inputs has the wrong length"
        );
        ws.clear();
        for st in &self.steps {
            let e = match st {
                Step::Const(v, c) => Enclosure {
                    value: *v,
                    continuous: *c,
                },
                Step::Input(i) => Enclosure {
                    value: inputs[*i],
                    continuous: true,
                },
                Step::Add(ix) => {
                    let mut acc = Interval::point(0.0);
                    let mut c = true;
                    for &i in ix {
                        acc = acc.add(ws[i].value);
                        c &= ws[i].continuous;
                    }
                    Enclosure {
                        value: acc,
                        continuous: c,
                    }
                }
                Step::Mul(ix) => {
                    let mut acc = Interval::point(1.0);
                    let mut c = true;
                    for &i in ix {
                        acc = acc.mul(ws[i].value);
                        c &= ws[i].continuous;
                    }
                    Enclosure {
                        value: acc,
                        continuous: c,
                    }
                }
                Step::Pow(i, k) => {
                    let (v, ok) = ws[*i].value.pow_rat(*k);
                    Enclosure {
                        value: v,
                        continuous: ok && ws[*i].continuous,
                    }
                }
                Step::Func(f, i) => {
                    let a = ws[*i].value;
                    let (v, ok) = match f {
                        Func::Sin => (a.sin(), true),
                        Func::Cos => (a.cos(), true),
                        Func::Tan => a.tan(),
                        Func::Exp => (a.exp(), true),
                        Func::Ln => a.ln(),
                        Func::Abs => (a.abs(), true),
                    };
                    Enclosure {
                        value: v,
                        continuous: ok && ws[*i].continuous,
                    }
                }
            };
            let bounded = e.value.lo.is_finite() && e.value.hi.is_finite();
            ws.push(Enclosure {
                value: e.value,
                continuous: e.continuous && bounded,
            });
        }
    }
}

/// The enclosure of one expression over a box given by `bindings` (every symbol must be bound).
///
/// # Errors
/// [`SymError::UnboundSymbol`] for a symbol without an interval.
///
/// # Examples
/// ```
/// use brunovsky_sym::interval::{Interval, enclose};
/// use brunovsky_sym::{parse, Symbol};
/// use std::collections::HashMap;
/// let b = HashMap::from([(Symbol::new("x"), Interval::new(-1.0, 1.0).unwrap())]);
/// let e = enclose(&parse("1 + x^2").unwrap(), &b).unwrap();
/// assert!(e.certainly_nonzero() && e.value.lo() >= 1.0 && e.value.hi() >= 2.0);
/// ```
pub fn enclose(e: &Expr, bindings: &HashMap<Symbol, Interval>) -> Result<Enclosure, SymError> {
    let syms: Vec<Symbol> = bindings.keys().cloned().collect();
    let p = IntervalProgram::new(std::slice::from_ref(e), &syms)?;
    let inputs: Vec<Interval> = syms.iter().map(|s| bindings[s]).collect();
    Ok(p.eval(&inputs)[0])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn iv(a: f64, b: f64) -> Interval {
        Interval::new(a, b).unwrap()
    }

    #[test]
    fn sin_cos_extrema_and_monotone_pieces() {
        let s = iv(0.0, 3.0).sin();
        assert_eq!(s.hi(), 1.0);
        assert!(s.lo() <= 0.0 && s.lo() > -1e-15);
        let c = iv(-1.0, 1.0).cos();
        assert_eq!(c.hi(), 1.0);
        assert!(c.lo() <= 1f64.cos() && c.lo() > 1f64.cos() - 1e-15);
        let c = iv(1.0, 1.5).cos();
        assert!(c.hi() < 0.55 && c.lo() > 0.07);
        assert_eq!(iv(3.0, 3.3).cos().lo(), -1.0);
    }

    #[test]
    fn poles_and_domains_are_flagged() {
        assert!(!iv(-1.0, 1.0).recip().1);
        assert!(iv(1.0, 2.0).recip().1);
        assert!(!iv(-1.0, 1.0).ln().1);
        assert!(!iv(1.0, 2.0).tan().1);
        assert!(iv(-1.0, 1.0).tan().1);
        assert!(!iv(-1.0, 4.0).pow_rat(Rational::new(1, 2).unwrap()).1);
        assert!(!iv(-1.0, 1.0).pow_rat(Rational::integer(-2)).1);
    }

    #[test]
    fn even_powers_are_nonnegative() {
        let p = iv(-2.0, 1.0).powu(2);
        assert_eq!(p.lo(), 0.0);
        assert!(p.hi() >= 4.0 && p.hi() < 4.0 + 1e-14);
        let p = iv(-2.0, 1.0).powu(3);
        assert!(p.lo() <= -8.0 && p.hi() >= 1.0);
    }

    #[test]
    fn pi_is_enclosed() {
        let p = IntervalProgram::new(&[Expr::pi()], &[]).unwrap().eval(&[])[0];
        assert!(p.value.lo() < p.value.hi() && p.value.contains(PI));
    }
}
