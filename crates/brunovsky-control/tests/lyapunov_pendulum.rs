//! Lyapunov's indirect method on the slides' pendulum with friction
//! (m = 1, l = 1, g = 9.81, b = 0.5) and edge cases.

use std::f64::consts::PI;

use brunovsky_control::ControlError;
use brunovsky_control::{Complex64, EquilibriumSearch, SearchBox, Stability, find_equilibria, linearize_at};
use brunovsky_lie::ControlAffine;
use brunovsky_plants::{Pendulum, PendulumParams};
use brunovsky_sym::{Expr, Symbol};

const M: f64 = 1.0;
const L: f64 = 1.0;
const G: f64 = 9.81;
const B: f64 = 0.5;

fn pendulum(b: f64) -> ControlAffine {
    Pendulum::new(PendulumParams { m: M, l: L, g: G, b })
        .unwrap()
        .control_affine()
}

/// Roots of s^2 + p s + q, sorted by (re, im).
fn quadratic_roots(p: f64, q: f64) -> [Complex64; 2] {
    let disc = p * p / 4.0 - q;
    let mut r = if disc >= 0.0 {
        [
            Complex64::new(-p / 2.0 - disc.sqrt(), 0.0),
            Complex64::new(-p / 2.0 + disc.sqrt(), 0.0),
        ]
    } else {
        [
            Complex64::new(-p / 2.0, -(-disc).sqrt()),
            Complex64::new(-p / 2.0, (-disc).sqrt()),
        ]
    };
    r.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    r
}

fn assert_eigs(got: &[Complex64], want: &[Complex64; 2]) {
    assert_eq!(got.len(), 2);
    for (g, w) in got.iter().zip(want) {
        // eigenvalues of a 2x2 companion matrix from the Schur form: rounding level
        assert!((g - w).norm() < 1e-12, "eigenvalue {g} vs closed form {w}");
    }
}

#[test]
fn box_contains_exactly_the_multiples_of_pi_within_4() {
    let sys = pendulum(B);
    let bx = SearchBox::new(vec![(-4.0, 4.0), (-2.0, 2.0)]).unwrap();
    let rep = find_equilibria(&sys, &[0.0], &bx, &EquilibriumSearch::default()).unwrap();
    let xs: Vec<(f64, f64)> = rep.equilibria.iter().map(|e| (e.x[0], e.x[1])).collect();
    assert_eq!(xs.len(), 3, "equilibria found: {xs:?}");
    for (k, (x1, x2)) in (-1..=1).zip(&xs) {
        assert!((x1 - k as f64 * PI).abs() < 1e-12, "x1 = {x1}, expected {k} pi");
        assert!(x2.abs() < 1e-12);
    }
    assert!(rep.starts >= 81 + 64);
    // every start either converged somewhere or failed; outside roots were dropped, not kept
    assert!(rep.converged >= rep.equilibria.iter().map(|e| e.hits).sum::<usize>());
}

#[test]
fn hanging_is_exponentially_stable_with_the_closed_form_eigenvalues() {
    let sys = pendulum(B);
    let bx = SearchBox::new(vec![(-4.0, 4.0), (-2.0, 2.0)]).unwrap();
    let rep = find_equilibria(&sys, &[0.0], &bx, &EquilibriumSearch::default()).unwrap();
    let origin = &rep.equilibria[1];
    assert_eq!(origin.stability, Stability::ExponentiallyStable);
    // A = [[0, 1], [-g/l, -b/m]]
    assert!((origin.jacobian[(1, 0)] + G / L).abs() < 1e-14);
    assert!((origin.jacobian[(1, 1)] + B / M).abs() < 1e-14);
    assert_eigs(&origin.eigenvalues, &quadratic_roots(B / M, G / L));
    println!(
        "(0, 0): eigenvalues {:?}, closed form {:?}",
        origin.eigenvalues,
        quadratic_roots(B / M, G / L)
    );
    assert!((origin.max_real_part + B / (2.0 * M)).abs() < 1e-12);
}

#[test]
fn upright_is_unstable_on_both_sides() {
    let sys = pendulum(B);
    let bx = SearchBox::new(vec![(-4.0, 4.0), (-2.0, 2.0)]).unwrap();
    let rep = find_equilibria(&sys, &[0.0], &bx, &EquilibriumSearch::default()).unwrap();
    for e in [&rep.equilibria[0], &rep.equilibria[2]] {
        assert_eq!(e.stability, Stability::Unstable, "at {:?}", e.x);
        // s^2 + (b/m) s - g/l
        assert_eigs(&e.eigenvalues, &quadratic_roots(B / M, -G / L));
        println!(
            "{:?}: eigenvalues {:?}, closed form {:?}",
            e.x,
            e.eigenvalues,
            quadratic_roots(B / M, -G / L)
        );
    }
    // and directly at (pi, 0)
    let e = linearize_at(&sys, &[PI, 0.0], &[0.0], 1e-12, 1e-6).unwrap();
    assert_eq!(e.stability, Stability::Unstable);
}

#[test]
fn undamped_origin_is_inconclusive_and_upright_still_unstable() {
    let sys = pendulum(0.0);
    let e = linearize_at(&sys, &[0.0, 0.0], &[0.0], 1e-12, 1e-6).unwrap();
    assert_eq!(
        e.stability,
        Stability::Inconclusive,
        "eigenvalues {:?}",
        e.eigenvalues
    );
    assert_eigs(&e.eigenvalues, &quadratic_roots(0.0, G / L));
    let e = linearize_at(&sys, &[-PI, 0.0], &[0.0], 1e-12, 1e-6).unwrap();
    assert_eq!(e.stability, Stability::Unstable);
}

#[test]
fn constant_torque_moves_the_equilibria() {
    // u = tau: sin x1 = tau / (m g l); tau = 0.5 m g l gives x1 = pi/6 (stable) and 5 pi/6 (unstable)
    let sys = pendulum(B);
    let tau = 0.5 * M * G * L;
    let bx = SearchBox::new(vec![(0.0, 3.0), (-1.0, 1.0)]).unwrap();
    let rep = find_equilibria(&sys, &[tau], &bx, &EquilibriumSearch::default()).unwrap();
    assert_eq!(rep.equilibria.len(), 2);
    assert!((rep.equilibria[0].x[0] - PI / 6.0).abs() < 1e-12);
    assert_eq!(rep.equilibria[0].stability, Stability::ExponentiallyStable);
    assert!((rep.equilibria[1].x[0] - 5.0 * PI / 6.0).abs() < 1e-12);
    assert_eq!(rep.equilibria[1].stability, Stability::Unstable);
}

#[test]
fn invalid_boxes_are_typed_errors() {
    assert!(matches!(
        SearchBox::new(vec![]),
        Err(ControlError::InvalidBox { .. })
    ));
    assert!(matches!(
        SearchBox::new(vec![(0.0, 1.0), (2.0, 1.0)]),
        Err(ControlError::InvalidBox { index: 1, .. })
    ));
    assert!(matches!(
        SearchBox::new(vec![(f64::NAN, 1.0)]),
        Err(ControlError::InvalidBox { index: 0, .. })
    ));
    let sys = pendulum(B);
    let bx = SearchBox::new(vec![(-1.0, 1.0)]).unwrap();
    assert!(matches!(
        find_equilibria(&sys, &[0.0], &bx, &EquilibriumSearch::default()),
        Err(ControlError::Shape { .. })
    ));
    let bx = SearchBox::new(vec![(-1.0, 1.0), (-1.0, 1.0)]).unwrap();
    let no_starts = EquilibriumSearch {
        max_grid_starts: 0,
        random_starts: 0,
        ..Default::default()
    };
    assert!(matches!(
        find_equilibria(&sys, &[0.0], &bx, &no_starts),
        Err(ControlError::InvalidParameter { .. })
    ));
    let bad_tol = EquilibriumSearch {
        dedup_tol: -1.0,
        ..Default::default()
    };
    assert!(matches!(
        find_equilibria(&sys, &[0.0], &bx, &bad_tol),
        Err(ControlError::InvalidParameter { .. })
    ));
    assert!(matches!(
        find_equilibria(&sys, &[f64::NAN], &bx, &EquilibriumSearch::default()),
        Err(ControlError::InvalidParameter { .. })
    ));
    assert!(matches!(
        find_equilibria(&sys, &[0.0, 1.0], &bx, &EquilibriumSearch::default()),
        Err(ControlError::Shape { .. })
    ));
    assert!(matches!(
        linearize_at(&sys, &[1.0, 0.0], &[0.0], 1e-10, 1e-6),
        Err(ControlError::NotAnEquilibrium { .. })
    ));
}

fn one_state(f: Expr, params: Vec<(&str, Option<f64>)>) -> ControlAffine {
    ControlAffine::new(
        "test",
        vec![Symbol::new("x")],
        vec![Symbol::new("u")],
        vec![f],
        vec![vec![Expr::one()]],
        vec![],
        params.into_iter().map(|(n, v)| (Symbol::new(n), v)).collect(),
    )
    .unwrap()
}

#[test]
fn a_field_that_cannot_be_evaluated_in_the_box_is_a_typed_error() {
    // F = ln(x) - 1 on x in [-3, -1]: ln of a negative number everywhere
    let sys = one_state(Expr::sym("x").ln() - Expr::one(), vec![]);
    let bx = SearchBox::new(vec![(-3.0, -1.0)]).unwrap();
    let err = find_equilibria(&sys, &[0.0], &bx, &EquilibriumSearch::default()).unwrap_err();
    assert!(matches!(err, ControlError::FieldNotEvaluable { .. }), "{err}");
    // ... while on [1, 4] it has the root e
    let bx = SearchBox::new(vec![(1.0, 4.0)]).unwrap();
    let rep = find_equilibria(&sys, &[0.0], &bx, &EquilibriumSearch::default()).unwrap();
    assert_eq!(rep.equilibria.len(), 1);
    assert!((rep.equilibria[0].x[0] - std::f64::consts::E).abs() < 1e-12);
    assert_eq!(rep.equilibria[0].stability, Stability::Unstable); // F' = 1/x > 0
}

#[test]
fn symbolic_parameters_are_a_typed_error() {
    let sys = one_state(Expr::sym("a") * Expr::sym("x"), vec![("a", None)]);
    let bx = SearchBox::new(vec![(-1.0, 1.0)]).unwrap();
    assert!(matches!(
        find_equilibria(&sys, &[0.0], &bx, &EquilibriumSearch::default()),
        Err(ControlError::Lie(_))
    ));
}

#[test]
fn degenerate_root_is_found_once_and_inconclusive() {
    // x' = -x^3: J(0) = 0, Newton converges linearly; still one root, verdict inconclusive
    let sys = one_state(-Expr::sym("x").powi(3), vec![]);
    let bx = SearchBox::new(vec![(-2.0, 2.0)]).unwrap();
    let rep = find_equilibria(&sys, &[0.0], &bx, &EquilibriumSearch::default()).unwrap();
    assert_eq!(
        rep.equilibria.len(),
        1,
        "{:?}",
        rep.equilibria.iter().map(|e| e.x[0]).collect::<Vec<_>>()
    );
    assert!(rep.equilibria[0].x[0].abs() < 1e-3);
    assert_eq!(rep.equilibria[0].stability, Stability::Inconclusive);
}
