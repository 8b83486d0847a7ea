//! Shared test helpers: bindings for symbolic evaluation, a seeded proptest
//! configuration, a classical RK4 integrator.
#![allow(dead_code)]

use std::collections::HashMap;

use brunovsky_lie::ControlAffine;
use brunovsky_sym::{Expr, Symbol};
use nalgebra::SVector;
use proptest::test_runner::{Config, RngSeed};

/// Seeded, modest proptest configuration (reproducible, fast).
pub fn config(cases: u32) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(0x6272_756e_6f76),
        failure_persistence: None,
        ..Config::default()
    }
}

/// `name -> value` bindings.
pub fn bind(pairs: &[(&str, f64)]) -> HashMap<Symbol, f64> {
    pairs.iter().map(|(n, v)| (Symbol::new(n), *v)).collect()
}

/// Evaluates `e` at `b` (panics with the expression on failure: a test helper).
pub fn eval(e: &Expr, b: &HashMap<Symbol, f64>) -> f64 {
    e.eval(b).unwrap_or_else(|err| panic!("eval {e}: {err}"))
}

/// Bindings of a control-affine system: its bound parameters plus the state.
pub fn system_bindings(sys: &ControlAffine, x: &[f64]) -> HashMap<Symbol, f64> {
    let mut b: HashMap<Symbol, f64> = sys
        .params()
        .iter()
        .filter_map(|(p, v)| v.map(|v| (p.clone(), v)))
        .collect();
    assert_eq!(sys.states().len(), x.len());
    for (s, v) in sys.states().iter().zip(x) {
        b.insert(s.clone(), *v);
    }
    b
}

/// `f(x)` and the columns of `G(x)` of a system, numerically.
pub fn eval_system(sys: &ControlAffine, x: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>) {
    let b = system_bindings(sys, x);
    let f = sys.f().iter().map(|e| eval(e, &b)).collect();
    let g = sys
        .g()
        .iter()
        .map(|col| col.iter().map(|e| eval(e, &b)).collect())
        .collect();
    (f, g)
}

/// `|a - b| <= rtol * (1 + |a| + |b|)` elementwise, with a message.
#[track_caller]
pub fn assert_close(a: &[f64], b: &[f64], rtol: f64, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= rtol * (1.0 + x.abs() + y.abs()),
            "{what}[{i}]: {x} vs {y} (rtol {rtol:e})"
        );
    }
}

/// Classical fourth-order Runge–Kutta with fixed step `h` from `t = 0` to `t_end`.
pub fn rk4<const N: usize>(
    f: impl Fn(&SVector<f64, N>) -> SVector<f64, N>,
    x0: SVector<f64, N>,
    h: f64,
    t_end: f64,
    mut observe: impl FnMut(&SVector<f64, N>),
) -> SVector<f64, N> {
    let steps = (t_end / h).round() as usize;
    let mut x = x0;
    for _ in 0..steps {
        let k1 = f(&x);
        let k2 = f(&(x + k1 * (h / 2.0)));
        let k3 = f(&(x + k2 * (h / 2.0)));
        let k4 = f(&(x + k3 * h));
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        observe(&x);
    }
    x
}
