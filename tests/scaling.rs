//! Size is a test input: the whole derivation on the n-state benchmark families of
//! `brunovsky_plants::families` (beyond the course's 4 states), checked three ways: the
//! derivation's own exact / randomized verdicts, the normal form it proves, and an independent
//! numeric check that `T` turns the closed loop into a chain of integrators (central
//! differences of `T` along `f + g u` at seeded points).

use std::collections::HashMap;

use brunovsky::lie::{Derivation, Region, Verdict};
use brunovsky::plants::families::{Family, load_family};
use brunovsky::sym::zero::SplitMix64;
use brunovsky::sym::{Expr, Symbol};

fn eval_all(es: &[Expr], at: &HashMap<Symbol, f64>) -> Vec<f64> {
    es.iter()
        .map(|e| e.eval(at).expect("defined on the box"))
        .collect()
}

/// Seeded uniform points in [-1, 1]^n: the same on every run.
fn points(n: usize, count: usize) -> Vec<Vec<f64>> {
    let mut rng = SplitMix64::new(0x5CA1_E000_0013);
    (0..count)
        .map(|_| (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect())
        .collect()
}

fn check(family: Family, n: usize) {
    let sys = load_family(family, n).expect("family loads");
    let region = Region::cube(n, -1.0, 1.0).unwrap();
    let d = Derivation::run(&sys, None, &region).expect("derivation runs");
    assert_ne!(
        d.linearizability.verdict,
        Verdict::NotLinearizable,
        "{family:?} n={n}"
    );
    assert_eq!(
        d.relative_degree.as_ref().map(|r| r.r),
        Some(n),
        "{family:?} n={n}"
    );
    let t = d.tuple.as_ref().expect("a tuple");
    let nf = d.normal_form.as_ref().expect("normal form checked");
    assert!(nf.holds, "{family:?} n={n}: normal form ({})", nf.method);
    // the text rendering stays printable at this size (large formulas by their size)
    assert!(d.to_text().len() < 4_000_000);

    // independent numeric check: d/dt T(x) along x' = f + g u is (T_2, ..., T_n, v) with
    // v = (u - alpha)/beta. Central differences of step h have error ~ h^2 |T'''| plus
    // rounding ~ eps |T| / h; with h = 1e-4 both are below 1e-6 of the scale of T here
    let states = sys.states();
    for x in points(n, 4) {
        let at: HashMap<Symbol, f64> = states.iter().cloned().zip(x.iter().copied()).collect();
        let f = eval_all(sys.f(), &at);
        let g = eval_all(&sys.g()[0], &at);
        let z = eval_all(&t.t, &at);
        let alpha = t.alpha.eval(&at).unwrap();
        let beta = t.beta.eval(&at).unwrap();
        for u in [-0.7, 1.3] {
            let h = 1e-4;
            let shifted = |s: f64| -> Vec<f64> {
                let at: HashMap<Symbol, f64> = states
                    .iter()
                    .cloned()
                    .zip((0..n).map(|i| x[i] + s * h * (f[i] + g[i] * u)))
                    .collect();
                eval_all(&t.t, &at)
            };
            let (zp, zm) = (shifted(1.0), shifted(-1.0));
            let scale = 1.0 + z.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let v = (u - alpha) / beta;
            for k in 0..n {
                let dz = (zp[k] - zm[k]) / (2.0 * h);
                let want = if k + 1 < n { z[k + 1] } else { v };
                assert!(
                    (dz - want).abs() <= 1e-5 * scale.max(want.abs()),
                    "{family:?} n={n} x={x:?} u={u}: dT_{}/dt = {dz}, expected {want}",
                    k + 1
                );
            }
        }
    }
}

#[test]
fn trig_chain_6_states() {
    check(Family::TrigChain, 6);
}

#[test]
fn poly_chain_7_states() {
    check(Family::PolyChain, 7);
}

#[test]
fn pendulum_chain_8_states() {
    check(Family::PendulumChain, 8);
}

#[test]
fn singular_set_excluded_by_certificate_is_said_so() {
    // poly_chain n = 5: det M = (x1^2/10 + 2)^5 depends on x1; the interval certificate excludes
    // its zero set on the box, while the generic rank and involutivity are decided by the
    // randomized test, so the verdict's method is "randomized". The summary named the state-free
    // case then, which is not what happened.
    let sys = load_family(Family::PolyChain, 5).expect("family loads");
    let region = Region::cube(5, -2.0, 2.0).unwrap();
    let d = Derivation::run(&sys, None, &region).expect("derivation runs");
    assert!(d.linearizability.singular_set_excluded);
    let text = d.to_text();
    let line = text
        .lines()
        .find(|l| l.starts_with("singular set excluded on the region"))
        .expect("the summary line");
    assert_eq!(
        line,
        "singular set excluded on the region: true (certified on the box by interval arithmetic)"
    );
}
