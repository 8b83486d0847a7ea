//! Every operation of the Taylor type against the symbolic derivative: the same generic function
//! is run on `Expr` (differentiated `k` times with `Expr::diff` and evaluated) and on
//! `Taylor<6>` seeded with `t0 + t` (its `k`-th coefficient times `k!`), at seeded points, for
//! `k = 0..=5`.
//!
//! Tolerance: both sides are evaluations of the same formula in `f64`, differing by the order of
//! operations only; with the inner curves below all values are O(1)..O(1e2) and a few dozen
//! roundings separate the two, so they agree to `1e-13 * max(1, |d|)` (relative, with a floor of
//! one for derivatives that pass near zero).

use std::collections::HashMap;

use brunovsky_sym::{Expr, Scalar, Symbol, Taylor};

/// The inner curve u(t) = 0.9 + 0.6 t - 0.35 t^2 + 0.2 t^3 (positive on [-1, 1]).
fn u<S: Scalar>(t: &S) -> S {
    S::from_f64(0.9) + S::from_f64(0.6) * t.clone() - S::from_f64(0.35) * t.clone() * t.clone()
        + S::from_f64(0.2) * t.clone() * t.clone() * t.clone()
}

/// A second curve w(t) = 1.3 - 0.4 t + 0.25 t^2 (positive).
fn w<S: Scalar>(t: &S) -> S {
    S::from_f64(1.3) - S::from_f64(0.4) * t.clone() + S::from_f64(0.25) * t.clone() * t.clone()
}

fn points() -> Vec<f64> {
    let mut s = 0x9e37_79b9_7f4a_7c15u64;
    (0..8)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) * 1.6 - 0.8
        })
        .collect()
}

fn check(name: &str, f_expr: fn(&Expr) -> Expr, f_taylor: fn(&Taylor<6>) -> Taylor<6>) {
    let ts = Symbol::new("t");
    let t = Expr::symbol(&ts);
    let mut d = vec![f_expr(&t)];
    for k in 1..6 {
        let next = d[k - 1].diff(&ts);
        d.push(next);
    }
    for t0 in points() {
        let series = f_taylor(&Taylor::variable(t0));
        let b: HashMap<Symbol, f64> = [(ts.clone(), t0)].into_iter().collect();
        for (k, dk) in d.iter().enumerate() {
            let want = dk.eval(&b).unwrap();
            let got = series.derivative(k);
            let tol = 1e-13 * want.abs().max(1.0);
            assert!(
                (got - want).abs() <= tol,
                "{name}: d^{k}/dt^{k} at t = {t0}: taylor {got:e}, symbolic {want:e}, diff {:e}",
                (got - want).abs()
            );
        }
    }
}

macro_rules! case {
    ($test:ident, $f:ident) => {
        #[test]
        fn $test() {
            check(stringify!($test), $f::<Expr>, $f::<Taylor<6>>);
        }
    };
}

fn mul<S: Scalar>(t: &S) -> S {
    u(t) * w(t)
}
fn div<S: Scalar>(t: &S) -> S {
    u(t) / w(t)
}
fn sin<S: Scalar>(t: &S) -> S {
    u(t).sin()
}
fn cos<S: Scalar>(t: &S) -> S {
    (u(t) * S::from_f64(2.0)).cos()
}
fn tan<S: Scalar>(t: &S) -> S {
    (u(t) * S::from_f64(0.8)).tan()
}
fn sqrt<S: Scalar>(t: &S) -> S {
    u(t).sqrt()
}
fn exp<S: Scalar>(t: &S) -> S {
    u(t).exp()
}
fn ln<S: Scalar>(t: &S) -> S {
    u(t).ln()
}
fn powi_pos<S: Scalar>(t: &S) -> S {
    u(t).powi(5)
}
fn powi_neg<S: Scalar>(t: &S) -> S {
    w(t).powi(-3)
}
fn abs<S: Scalar>(t: &S) -> S {
    (u(t) - S::from_f64(3.0)).abs()
}
fn composite<S: Scalar>(t: &S) -> S {
    // the shape of a rigid-body term: products of sines and cosines of joint curves over a
    // square root, with an exponential
    let (a, b) = (u(t), w(t));
    a.sin() * b.cos() * (a.clone() * a + S::one()).sqrt() / (S::one() + b.exp()) - S::pi() * t.clone()
}

case!(mul_matches_symbolic, mul);
case!(div_matches_symbolic, div);
case!(sin_matches_symbolic, sin);
case!(cos_matches_symbolic, cos);
case!(tan_matches_symbolic, tan);
case!(sqrt_matches_symbolic, sqrt);
case!(exp_matches_symbolic, exp);
case!(ln_matches_symbolic, ln);
case!(powi_positive_matches_symbolic, powi_pos);
case!(powi_negative_matches_symbolic, powi_neg);
case!(abs_matches_symbolic, abs);
case!(composite_matches_symbolic, composite);

#[test]
fn sin_cos_together_equal_sin_and_cos() {
    for t0 in points() {
        let a = u(&Taylor::<6>::variable(t0));
        let (s, c) = a.sin_cos();
        assert_eq!(s, Scalar::sin(&a));
        assert_eq!(c, Scalar::cos(&a));
    }
}

#[test]
fn powf_matches_symbolic_power() {
    // a^p for real p through exp(p ln a) symbolically
    let ts = Symbol::new("t");
    let t = Expr::symbol(&ts);
    let p = 1.7;
    let e = (u(&t).ln() * <Expr as Scalar>::from_f64(p)).exp();
    let mut d = vec![e];
    for k in 1..6 {
        let next = d[k - 1].diff(&ts);
        d.push(next);
    }
    for t0 in points() {
        let s = u(&Taylor::<6>::variable(t0)).powf(p);
        let b: HashMap<Symbol, f64> = [(ts.clone(), t0)].into_iter().collect();
        for (k, dk) in d.iter().enumerate() {
            let want = dk.eval(&b).unwrap();
            assert!(
                (s.derivative(k) - want).abs() <= 1e-13 * want.abs().max(1.0),
                "k = {k}"
            );
        }
    }
}
