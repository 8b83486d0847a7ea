//! Truncated univariate Taylor series: Taylor-mode automatic differentiation.
//!
//! A [`Taylor<N>`] holds the first `N` normalized coefficients of a function of one variable `t`
//! about a point, $x(t) = \sum_{k=0}^{N-1} c_k\,t^k + O(t^N)$ with $c_k = x^{(k)}(0)/k!$, on the
//! stack (`Copy`, no allocation). It implements [`Scalar`], so code written once over the scalar
//! type (a plant, the recursive Newton–Euler algorithm of brunovsky-robot) run on `Taylor<N>`
//! returns the value **and** the first `N - 1` time derivatives of its result along a curve,
//! exactly to rounding, in one pass: the degree-`N-1` Taylor polynomial of $f(x(t))$ is computed
//! from that of $x(t)$ by the recurrences below, each $O(N^2)$.
//!
//! With $a = \sum a_k t^k$, $b = \sum b_k t^k$ and the result $c$:
//!
//! | operation | recurrence ($k \ge 1$ unless said) |
//! |---|---|
//! | $c = a b$ | $c_k = \sum_{j=0}^{k} a_j b_{k-j}$ ($k \ge 0$) |
//! | $c = a / b$ | $c_k = \bigl(a_k - \sum_{j=1}^{k} b_j c_{k-j}\bigr) / b_0$ ($k \ge 0$) |
//! | $c = e^a$ | $c_k = \frac1k \sum_{j=1}^{k} j\,a_j\,c_{k-j}$ |
//! | $c = \ln a$ | $c_k = \bigl(a_k - \frac1k\sum_{j=1}^{k-1} j\,c_j\,a_{k-j}\bigr) / a_0$ |
//! | $s = \sin a,\ \gamma = \cos a$ | $s_k = \frac1k\sum_{j=1}^{k} j\,a_j\,\gamma_{k-j}$, $\gamma_k = -\frac1k\sum_{j=1}^{k} j\,a_j\,s_{k-j}$ |
//! | $c = \tan a,\ w = 1 + c^2$ | $c_k = \frac1k\sum_{j=1}^{k} j\,a_j\,w_{k-j}$, $w_k = \sum_{j=0}^{k} c_j c_{k-j}$ |
//! | $c = \sqrt a$ | $c_k = \bigl(a_k - \sum_{j=1}^{k-1} c_j c_{k-j}\bigr) / (2 c_0)$ |
//! | $c = a^p$ (real $p$, $a_0 \ne 0$) | $c_k = \frac{1}{k\,a_0}\sum_{j=1}^{k}\bigl((p+1)j - k\bigr) a_j c_{k-j}$ |
//!
//! Integer powers ([`Scalar::powi`]) use repeated squaring, so they hold at $a_0 = 0$ too
//! (the recurrence for $a^p$ needs $a_0 \ne 0$). Sine and cosine come together
//! ([`Taylor::sin_cos`]); [`Scalar::sin`] and [`Scalar::cos`] each run it and keep one half.
//! `abs` is $\operatorname{sign}(a)\,a$ with the sign of the first nonzero coefficient (the
//! one-sided series for $t > 0$ where $a_0 = 0$).
//!
//! The const parameter is the number of coefficients `N` (degree `N - 1`): stable Rust cannot
//! write an array of `D + 1` entries for a degree `D`. [`Taylor::variable`] seeds the identity
//! $x(t) = x_0 + t$.
//!
//! ```
//! use brunovsky_sym::{Scalar, Taylor};
//! // d^k/dt^k sin(t) at t = 0.3: sin, cos, -sin, -cos
//! let t = Taylor::<5>::variable(0.3);
//! let s = t.sin();
//! let d: Vec<f64> = (0..5).map(|k| s.derivative(k)).collect();
//! assert!((d[1] - 0.3f64.cos()).abs() < 1e-15);
//! assert!((d[2] + 0.3f64.sin()).abs() < 1e-15);
//! assert!((d[4] - 0.3f64.sin()).abs() < 1e-15);
//! ```
//!
//! ## References
//! - A. Griewank, A. Walther, *Evaluating Derivatives*, 2nd ed., SIAM 2008, §13.2 (Taylor
//!   arithmetic and the recurrences of the table).
//! - R. E. Moore, *Methods and Applications of Interval Analysis*, SIAM 1979, ch. 11.

// the recurrences index the coefficient arrays as the formulas do
#![allow(clippy::needless_range_loop)]

use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

use crate::Scalar;

/// A truncated Taylor series $\sum_{k=0}^{N-1} c_k t^k$, $c_k = x^{(k)}(0)/k!$ (see the
/// [module documentation](self) for the arithmetic).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Taylor<const N: usize> {
    /// The normalized coefficients $c_k = x^{(k)}(0)/k!$, $k = 0, \dots, N-1$.
    pub c: [f64; N],
}

impl<const N: usize> Default for Taylor<N> {
    fn default() -> Self {
        Taylor { c: [0.0; N] }
    }
}

impl<const N: usize> Taylor<N> {
    /// The series with coefficients `c` ($c_k = x^{(k)}/k!$).
    pub const fn new(c: [f64; N]) -> Self {
        Taylor { c }
    }

    /// The constant $x(t) = v$.
    pub fn constant(v: f64) -> Self {
        let mut c = [0.0; N];
        if N > 0 {
            c[0] = v;
        }
        Taylor { c }
    }

    /// The independent variable about `x0`: $x(t) = x_0 + t$.
    pub fn variable(x0: f64) -> Self {
        let mut c = [0.0; N];
        if N > 0 {
            c[0] = x0;
        }
        if N > 1 {
            c[1] = 1.0;
        }
        Taylor { c }
    }

    /// The series of a curve from its derivatives $x(0), \dot x(0), \ddot x(0), \dots$ (missing
    /// ones are zero, extra ones dropped): $c_k = x^{(k)}/k!$.
    pub fn from_derivatives(d: &[f64]) -> Self {
        let mut c = [0.0; N];
        let mut fact = 1.0;
        for (k, slot) in c.iter_mut().enumerate() {
            if k > 0 {
                fact *= k as f64;
            }
            if let Some(&v) = d.get(k) {
                *slot = v / fact;
            }
        }
        Taylor { c }
    }

    /// The value $c_0 = x(0)$.
    #[inline]
    pub fn value(&self) -> f64 {
        self.c[0]
    }

    /// The `k`-th derivative $x^{(k)}(0) = k!\,c_k$.
    ///
    /// # Panics
    /// If `k >= N`.
    #[track_caller]
    pub fn derivative(&self, k: usize) -> f64 {
        let fact: f64 = (1..=k).map(|i| i as f64).product();
        self.c[k] * fact
    }

    /// The time derivative $\dot x(t)$ as a series: coefficients $(k+1) c_{k+1}$, the last one
    /// zero (unknown at this truncation).
    pub fn differentiate(&self) -> Self {
        let mut c = [0.0; N];
        for k in 0..N.saturating_sub(1) {
            c[k] = (k + 1) as f64 * self.c[k + 1];
        }
        Taylor { c }
    }

    /// $\sin a$ and $\cos a$ together (the two recurrences feed each other).
    pub fn sin_cos(&self) -> (Self, Self) {
        let mut s = [0.0; N];
        let mut co = [0.0; N];
        if N == 0 {
            return (Taylor { c: s }, Taylor { c: co });
        }
        let (s0, c0) = self.c[0].sin_cos();
        s[0] = s0;
        co[0] = c0;
        for k in 1..N {
            let (mut ss, mut cc) = (0.0, 0.0);
            for j in 1..=k {
                let ja = j as f64 * self.c[j];
                ss += ja * co[k - j];
                cc += ja * s[k - j];
            }
            let inv = 1.0 / k as f64;
            s[k] = ss * inv;
            co[k] = -cc * inv;
        }
        (Taylor { c: s }, Taylor { c: co })
    }

    /// $a^p$ for a real exponent `p` (needs $a_0 \ne 0$; $a_0 < 0$ gives NaN for non-integer `p`,
    /// as `f64::powf`).
    pub fn powf(&self, p: f64) -> Self {
        let mut c = [0.0; N];
        if N == 0 {
            return Taylor { c };
        }
        let a0 = self.c[0];
        c[0] = a0.powf(p);
        for k in 1..N {
            let mut acc = 0.0;
            for j in 1..=k {
                acc += ((p + 1.0) * j as f64 - k as f64) * self.c[j] * c[k - j];
            }
            c[k] = acc / (k as f64 * a0);
        }
        Taylor { c }
    }

    /// `self * s` for a number `s`.
    #[inline]
    pub fn scale(&self, s: f64) -> Self {
        let mut c = self.c;
        for x in &mut c {
            *x *= s;
        }
        Taylor { c }
    }

    #[inline]
    fn mul_ref(&self, b: &Self) -> Self {
        let mut c = [0.0; N];
        for k in 0..N {
            let mut acc = 0.0;
            for j in 0..=k {
                acc += self.c[j] * b.c[k - j];
            }
            c[k] = acc;
        }
        Taylor { c }
    }

    #[inline]
    fn div_ref(&self, b: &Self) -> Self {
        let mut c = [0.0; N];
        if N == 0 {
            return Taylor { c };
        }
        let inv = 1.0 / b.c[0];
        for k in 0..N {
            let mut acc = self.c[k];
            for j in 1..=k {
                acc -= b.c[j] * c[k - j];
            }
            c[k] = acc * inv;
        }
        Taylor { c }
    }
}

impl<const N: usize> From<f64> for Taylor<N> {
    fn from(v: f64) -> Self {
        Taylor::constant(v)
    }
}

impl<const N: usize> Add for Taylor<N> {
    type Output = Self;
    #[inline]
    fn add(mut self, b: Self) -> Self {
        for k in 0..N {
            self.c[k] += b.c[k];
        }
        self
    }
}
impl<const N: usize> Sub for Taylor<N> {
    type Output = Self;
    #[inline]
    fn sub(mut self, b: Self) -> Self {
        for k in 0..N {
            self.c[k] -= b.c[k];
        }
        self
    }
}
impl<const N: usize> Mul for Taylor<N> {
    type Output = Self;
    #[inline]
    fn mul(self, b: Self) -> Self {
        self.mul_ref(&b)
    }
}
impl<const N: usize> Div for Taylor<N> {
    type Output = Self;
    #[inline]
    fn div(self, b: Self) -> Self {
        self.div_ref(&b)
    }
}
impl<const N: usize> Neg for Taylor<N> {
    type Output = Self;
    #[inline]
    fn neg(mut self) -> Self {
        for x in &mut self.c {
            *x = -*x;
        }
        self
    }
}
impl<'a, const N: usize> Add<&'a Taylor<N>> for Taylor<N> {
    type Output = Self;
    #[inline]
    fn add(self, b: &'a Self) -> Self {
        self + *b
    }
}
impl<'a, const N: usize> Sub<&'a Taylor<N>> for Taylor<N> {
    type Output = Self;
    #[inline]
    fn sub(self, b: &'a Self) -> Self {
        self - *b
    }
}
impl<'a, const N: usize> Mul<&'a Taylor<N>> for Taylor<N> {
    type Output = Self;
    #[inline]
    fn mul(self, b: &'a Self) -> Self {
        self.mul_ref(b)
    }
}
impl<'a, const N: usize> Div<&'a Taylor<N>> for Taylor<N> {
    type Output = Self;
    #[inline]
    fn div(self, b: &'a Self) -> Self {
        self.div_ref(b)
    }
}
impl<const N: usize> AddAssign for Taylor<N> {
    #[inline]
    fn add_assign(&mut self, b: Self) {
        *self = *self + b;
    }
}
impl<const N: usize> SubAssign for Taylor<N> {
    #[inline]
    fn sub_assign(&mut self, b: Self) {
        *self = *self - b;
    }
}
impl<const N: usize> MulAssign for Taylor<N> {
    #[inline]
    fn mul_assign(&mut self, b: Self) {
        *self = *self * b;
    }
}
impl<const N: usize> Mul<f64> for Taylor<N> {
    type Output = Self;
    #[inline]
    fn mul(self, s: f64) -> Self {
        self.scale(s)
    }
}

impl<const N: usize> Scalar for Taylor<N> {
    fn from_i64(i: i64) -> Self {
        Taylor::constant(i as f64)
    }
    fn from_f64(v: f64) -> Self {
        Taylor::constant(v)
    }
    fn zero() -> Self {
        Taylor::default()
    }
    fn one() -> Self {
        Taylor::constant(1.0)
    }
    fn pi() -> Self {
        Taylor::constant(std::f64::consts::PI)
    }
    fn sin(&self) -> Self {
        self.sin_cos().0
    }
    fn cos(&self) -> Self {
        self.sin_cos().1
    }
    fn tan(&self) -> Self {
        let mut t = [0.0; N];
        let mut w = [0.0; N];
        if N == 0 {
            return Taylor { c: t };
        }
        t[0] = self.c[0].tan();
        w[0] = 1.0 + t[0] * t[0];
        for k in 1..N {
            let mut acc = 0.0;
            for j in 1..=k {
                acc += j as f64 * self.c[j] * w[k - j];
            }
            t[k] = acc / k as f64;
            let mut wk = 0.0;
            for j in 0..=k {
                wk += t[j] * t[k - j];
            }
            w[k] = wk;
        }
        Taylor { c: t }
    }
    fn exp(&self) -> Self {
        let mut c = [0.0; N];
        if N == 0 {
            return Taylor { c };
        }
        c[0] = self.c[0].exp();
        for k in 1..N {
            let mut acc = 0.0;
            for j in 1..=k {
                acc += j as f64 * self.c[j] * c[k - j];
            }
            c[k] = acc / k as f64;
        }
        Taylor { c }
    }
    fn ln(&self) -> Self {
        let mut c = [0.0; N];
        if N == 0 {
            return Taylor { c };
        }
        let a0 = self.c[0];
        c[0] = a0.ln();
        for k in 1..N {
            let mut acc = 0.0;
            for j in 1..k {
                acc += j as f64 * c[j] * self.c[k - j];
            }
            c[k] = (self.c[k] - acc / k as f64) / a0;
        }
        Taylor { c }
    }
    fn sqrt(&self) -> Self {
        let mut c = [0.0; N];
        if N == 0 {
            return Taylor { c };
        }
        c[0] = self.c[0].sqrt();
        let inv = 0.5 / c[0];
        for k in 1..N {
            let mut acc = self.c[k];
            for j in 1..k {
                acc -= c[j] * c[k - j];
            }
            c[k] = acc * inv;
        }
        Taylor { c }
    }
    fn abs(&self) -> Self {
        match self.c.iter().find(|&&x| x != 0.0) {
            Some(&x) if x < 0.0 => -*self,
            _ => *self,
        }
    }
    fn powi(&self, n: i32) -> Self {
        let mut base = *self;
        let mut e = n.unsigned_abs();
        let mut acc = Taylor::constant(1.0);
        while e > 0 {
            if e & 1 == 1 {
                acc = acc.mul_ref(&base);
            }
            e >>= 1;
            if e > 0 {
                base = base.mul_ref(&base);
            }
        }
        if n < 0 {
            Taylor::constant(1.0).div_ref(&acc)
        } else {
            acc
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn product_rule_and_quotient_round_trip() {
        let a = Taylor::<5>::new([1.5, -0.3, 0.7, 0.2, -0.1]);
        let b = Taylor::<5>::new([0.8, 0.4, -0.5, 0.3, 0.25]);
        let q = (a * b) / b;
        for k in 0..5 {
            assert!((q.c[k] - a.c[k]).abs() < 1e-14, "{k}: {:?}", q.c);
        }
        // (a^2)^(1/2) = a for a_0 > 0, and a^-2 * a^2 = 1
        let r = a.powi(2).sqrt();
        let one = a.powi(-2) * a.powi(2);
        for k in 0..5 {
            assert!((r.c[k] - a.c[k]).abs() < 1e-14);
            assert!((one.c[k] - if k == 0 { 1.0 } else { 0.0 }).abs() < 1e-14);
        }
        assert!((a.powf(2.0).c[3] - a.powi(2).c[3]).abs() < 1e-14);
    }

    #[test]
    fn from_derivatives_and_back() {
        let d = [1.0, 2.0, 3.0, 4.0, 5.0];
        let t = Taylor::<5>::from_derivatives(&d);
        for (k, &v) in d.iter().enumerate() {
            assert!((t.derivative(k) - v).abs() < 1e-14);
        }
        let dt = t.differentiate();
        assert!((dt.derivative(0) - 2.0).abs() < 1e-14 && (dt.derivative(3) - 5.0).abs() < 1e-13);
        assert_eq!(dt.c[4], 0.0);
    }

    #[test]
    fn abs_takes_the_sign_of_the_first_nonzero_coefficient() {
        let a = Taylor::<3>::new([0.0, -2.0, 1.0]);
        assert_eq!(a.abs().c, [0.0, 2.0, -1.0]);
        let b = Taylor::<3>::new([-1.0, 3.0, 1.0]);
        assert_eq!(b.abs().c, [1.0, -3.0, -1.0]);
    }
}
