//! Zero test, expansion and simplification.

use brunovsky_sym::{Expr, ZeroMethod, parse};

fn p(s: &str) -> Expr {
    parse(s).unwrap()
}

fn exact_zero(s: &str) -> bool {
    let v = p(s).is_zero();
    v.is_zero() && *v.method() == ZeroMethod::Exact
}
fn exact_nonzero(s: &str) -> bool {
    let v = p(s).is_zero();
    !v.is_zero() && *v.method() == ZeroMethod::Exact
}

#[test]
fn zero_test_exact_cases() {
    assert!(exact_zero("sin(x)^2 + cos(x)^2 - 1"));
    assert!(exact_zero("(sin(x)^2 + cos(x)^2)^3 - 1"));
    assert!(exact_zero("sin(x)^4 - cos(x)^4 - sin(x)^2 + cos(x)^2"));
    assert!(exact_zero("(x + y)^3 - x^3 - 3*x^2*y - 3*x*y^2 - y^3"));
    assert!(exact_zero("1/(x*y) - 1/x * 1/y"));
    assert!(exact_zero("a/(b + c) + d/(b + c) - (a + d)/(b + c)"));
    assert!(exact_zero("1/(x - y) + 1/(y - x)"));
    assert!(exact_zero("1/(2*x + 2) - 1/(2*(x+1))"));
    assert!(exact_zero("x/(x^2 - 1) - 1/(2*(x - 1)) - 1/(2*(x + 1))"));
    assert!(exact_zero("sin(2*x) - 2*sin(x)*cos(x)"));
    assert!(exact_zero("cos(x + y) - cos(x)*cos(y) + sin(x)*sin(y)"));
    assert!(exact_zero("tan(x)*cos(x) - sin(x)"));
    assert!(exact_zero("sin(x + pi/2) - cos(x)"));
    assert!(exact_zero("K/(J1*N^2)*x1 - K*x1/N^2/J1"));
    assert!(exact_nonzero("x"));
    assert!(exact_nonzero("sin(x)^2 + cos(x)^2"));
    assert!(exact_nonzero("sin(x)^2 + cos(x)^2 - 1 + 1/1000000000"));
    assert!(exact_nonzero("x^2 - y^2 - (x - y)^2"));
    assert!(exact_nonzero("1/(x - y) - 1/(y - x)"));
    assert!(exact_nonzero("sin(x)*cos(y) - sin(y)*cos(x)"));
    assert!(exact_nonzero("pi - 3"));
}

#[test]
fn zero_test_sampled_cases() {
    let v = p("exp(x)*exp(-x) - 1").is_zero();
    // exp(x)*exp(-x) is not combined by the canonical form: decided by the randomized
    // identity test (exact arithmetic modulo primes), with its error bound
    assert!(v.is_zero());
    assert!(matches!(v.method(), ZeroMethod::Randomized { .. }), "{v:?}");
    assert!(v.method().error_bound().unwrap() <= 1e-30);
    let v = p("exp(x)*exp(-x) - 1 + 1/1000000").is_zero();
    assert!(!v.is_zero());
    let v = p("sqrt(x)*sqrt(x) - x").is_zero();
    assert!(v.is_zero());
    let v = p("ln(x^2) - 2*ln(x) + 1/1000").is_zero();
    assert!(!v.is_zero());
    let v = p("abs(x) - sqrt(x^2)").is_zero();
    assert!(v.is_zero(), "{v:?}");
}

#[test]
fn expand_gives_monomials() {
    assert_eq!(p("(x + 1)*(x - 1)").expand(), p("x^2 - 1"));
    assert_eq!(p("(a + b)^3").expand(), p("a^3 + 3*a^2*b + 3*a*b^2 + b^3"));
    assert_eq!(p("(x + 1)^2/y").expand(), p("x^2/y + 2*x/y + 1/y"));
    assert_eq!(p("sin(x*(y + 1))").expand(), p("sin(x*y + x)"));
    let e = p("(-F1*x3 - K/N*(x2 - x1/N))/J1");
    assert_eq!(e.expand(), p("-F1*x3/J1 - K*x2/(J1*N) + K*x1/(J1*N^2)"));
}

#[test]
fn simplify_keeps_things_small() {
    assert_eq!(p("sin(x)^2 + cos(x)^2").simplify(), Expr::one());
    assert_eq!(p("x/(x*y + x)").simplify(), p("1/(y + 1)"));
    let s = p("F1*J2*K/(J1^2*J2^2*N) + F2*J1*K/(J1^2*J2^2*N)").simplify();
    assert_eq!(s.to_text(), "K*(F1*J2 + F2*J1)/(J1^2*J2^2*N)");
}

#[test]
fn large_identity_is_decided_without_expansion() {
    // s^12 - (s^2 expanded)^6 with s = x1 + ... + x8: 50388 monomials when expanded, far beyond
    // the expansion budget; the randomized test decides it in one pass per point
    let s = Expr::sum((1..=8).map(|i| Expr::sym(&format!("x{i}"))));
    let q = s.powi(2).expand();
    let e = s.powi(12) - q.powi(6);
    let v = e.is_zero();
    assert!(v.is_zero());
    assert!(matches!(v.method(), ZeroMethod::Randomized { .. }), "{v:?}");
    // and one changed coefficient is a certain non-zero
    let e = s.powi(12) - q.powi(6) + Expr::sym("x3").powi(12) / 1000;
    let v = e.is_zero();
    assert!(!v.is_zero());
    assert_eq!(*v.method(), ZeroMethod::Exact);
    // the trigonometric identity behind Lie brackets, at a size the normal form cannot reach
    let t = Expr::sum((1..=8).map(|i| Expr::sym(&format!("x{i}")).sin()));
    let c = Expr::sum((1..=8).map(|i| Expr::sym(&format!("x{i}")).cos()));
    let lhs = (t.powi(2) + c.powi(2)).powi(6);
    let pairs = Expr::sum((1..=8).flat_map(|i| {
        (1..=8).map(move |j| {
            let (xi, xj) = (Expr::sym(&format!("x{i}")), Expr::sym(&format!("x{j}")));
            (xi - xj).cos()
        })
    }));
    let v = (lhs - pairs.powi(6)).is_zero();
    assert!(v.is_zero(), "{v:?}");
}
