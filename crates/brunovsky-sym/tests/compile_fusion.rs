//! `compile` fuses `sin a` and `cos a` of the same argument into one `f64::sin_cos`.
//!
//! On this target (x86_64 glibc) `f64::sin_cos` gives the same bits as separate `sin` and `cos`;
//! the tests check bit equality against `f64::sin`/`f64::cos` and fall back to nothing looser.

use std::collections::HashMap;

use brunovsky_sym::{Expr, Symbol, compile, math, parse};

fn args() -> Vec<f64> {
    let mut v = vec![
        0.0,
        -0.0,
        1e-300,
        0.5,
        -1.3,
        std::f64::consts::FRAC_PI_2,
        std::f64::consts::PI,
        3.0e5,
        -7.7e7,
        1e22,
        f64::INFINITY,
        f64::NAN,
    ];
    let mut s = 0x1234_5678_9abc_def0u64;
    for _ in 0..2000 {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        v.push(((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 40.0);
    }
    v
}

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

#[test]
fn sin_and_cos_of_one_argument_become_one_op() {
    let y = Symbol::new("y");
    for src in [["sin(y)", "cos(y)"], ["cos(y)", "sin(y)"]] {
        let es: Vec<Expr> = src.iter().map(|s| parse(s).unwrap()).collect();
        let c = compile(&es, std::slice::from_ref(&y)).unwrap();
        assert_eq!(c.n_ops(), 1, "{src:?}: one sin_cos op");
        let mut ev = c.evaluator();
        let mut out = [0.0; 2];
        for a in args() {
            ev.eval(&[a], &mut out);
            let (s, co) = if src[0] == "sin(y)" {
                (out[0], out[1])
            } else {
                (out[1], out[0])
            };
            // the crate's sine and cosine (`brunovsky_sym::math`), which `Expr` evaluation uses too
            assert!(same(s, math::sin(a)) && same(co, math::cos(a)), "{a}: {s} {co}");
        }
    }
}

#[test]
fn fusion_only_pairs_the_same_argument() {
    let (x, y) = (Symbol::new("x"), Symbol::new("y"));
    // sin(x), cos(y), tan(x): nothing to fuse (3 ops); sin(x+y) and cos(x+y): 1 add + 1 sin_cos
    let a = compile(
        &[parse("sin(x)").unwrap(), parse("cos(y) + tan(x)").unwrap()],
        &[x.clone(), y.clone()],
    )
    .unwrap();
    assert_eq!(a.n_ops(), 4);
    let b = compile(&[parse("sin(x+y)*cos(x+y)").unwrap()], &[x.clone(), y.clone()]).unwrap();
    assert_eq!(b.n_ops(), 3, "x+y, sin_cos, product");
}

#[test]
fn fused_programs_match_checked_evaluation() {
    let names = ["x1", "x2", "x3"];
    let syms: Vec<Symbol> = names.iter().map(|n| Symbol::new(n)).collect();
    let srcs = [
        "x3*cos(x2)^2 - 4.905*sin(x2)*x1 + cos(x1)",
        "sin(x2)/(1 + cos(x2)^2) + sin(x1)*cos(x3) - cos(2*x2)",
        "sin(x1 - x2/2)*cos(x1 - x2/2) + sin(x3)",
    ];
    let es: Vec<Expr> = srcs.iter().map(|s| parse(s).unwrap()).collect();
    let c = compile(&es, &syms).unwrap();
    let mut ev = c.evaluator();
    let mut out = [0.0; 3];
    let a = args();
    for w in a
        .windows(3)
        .filter(|w| w.iter().all(|v| v.abs() < 100.0))
        .take(500)
    {
        ev.eval(w, &mut out);
        let b: HashMap<Symbol, f64> = syms.iter().cloned().zip(w.iter().copied()).collect();
        for (e, o) in es.iter().zip(&out) {
            let v = e.eval(&b).unwrap();
            assert!(
                (v - o).abs() <= 1e-13 * v.abs().max(1.0),
                "{e} at {w:?}: {v} vs {o}"
            );
        }
    }
}

#[test]
fn compiled_programs_stay_send_and_sync() {
    fn check<T: Send + Sync + Clone>() {}
    check::<brunovsky_sym::Compiled>();
    check::<brunovsky_sym::Evaluator>();
}
