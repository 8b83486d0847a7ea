//! Distributions on R^3 with known answers: rank at a point, symbolic rank, involutivity.

mod common;

use std::collections::BTreeMap;

use brunovsky_lie::{CompiledTuple, Distribution, Method, RankTolerance, Region, symbolic_rank};
use brunovsky_sym::Expr;
use common::{int, s, syms};

fn dist(fields: Vec<Vec<Expr>>) -> Distribution {
    Distribution::from_parts(syms(&["x1", "x2", "x3"]), BTreeMap::new(), fields).unwrap()
}

#[test]
fn contact_distribution_is_not_involutive() {
    // v1 = d/dx1 + x2 d/dx3, v2 = d/dx2: [v1, v2] = -d/dx3 leaves the span everywhere
    let d = dist(vec![vec![int(1), int(0), s("x2")], vec![int(0), int(1), int(0)]]);
    let rep = d
        .involutivity(&Region::cube(3, -1.0, 1.0).unwrap(), RankTolerance::default())
        .unwrap();
    assert_eq!(rep.brackets.len(), 1);
    assert_eq!(rep.brackets[0].field, vec![int(0), int(0), int(-1)]);
    assert!(!rep.involutive);
    assert_eq!(rep.method, Method::Exact);
    assert!(rep.witness.is_some());
    assert_eq!(
        rep.failing_count, rep.points,
        "the bracket leaves the span at every point"
    );
    assert_eq!(rep.symbolic_rank.rank, Some(2));
}

#[test]
fn coordinate_planes_and_a_twisted_but_involutive_pair() {
    let flat = dist(vec![vec![int(1), int(0), int(0)], vec![int(0), int(1), int(0)]]);
    let region = Region::cube(3, -1.0, 1.0).unwrap();
    let rep = flat.involutivity(&region, RankTolerance::default()).unwrap();
    assert!(rep.involutive && rep.method == Method::Exact && rep.failing_count == 0);
    // v1 = (1, 0, x2), v2 = (0, 1, x1): [v1, v2] = (0, 0, 1 - 1) = 0 -> involutive (level sets of x3 - x1 x2)
    let twisted = dist(vec![vec![int(1), int(0), s("x2")], vec![int(0), int(1), s("x1")]]);
    let rep = twisted.involutivity(&region, RankTolerance::default()).unwrap();
    assert!(rep.brackets[0].field.iter().all(Expr::is_exact_zero));
    assert!(rep.involutive);
    assert_eq!(rep.failing_count, 0);
}

#[test]
fn rank_at_a_point_reports_singular_values_and_gap() {
    // v1 = (1, x1, 0), v2 = (x1, x1^2, 0): dependent everywhere -> rank 1
    let d = dist(vec![
        vec![int(1), s("x1"), int(0)],
        vec![s("x1"), s("x1").powi(2), int(0)],
    ]);
    let r = d
        .rank_at(&[2.0, 0.0, 0.0], &BTreeMap::new(), RankTolerance::default())
        .unwrap();
    assert_eq!(r.info.rank, 1);
    assert_eq!(r.info.singular_values.len(), 2);
    assert!((r.info.singular_values[0] - 5.0).abs() < 1e-12, "{:?}", r.info);
    assert!(r.info.gap.unwrap() > 1e12);
    assert_eq!(d.symbolic_rank().rank, Some(1));
    // v = (x1, 0, 0): rank 1 generically, 0 on x1 = 0
    let d = dist(vec![vec![s("x1"), int(0), int(0)]]);
    let region = Region::cube(3, -1.0, 1.0).unwrap().with_grid(3).with_random(0, 0);
    let rr = d.region_rank(&region, RankTolerance::default()).unwrap();
    assert_eq!(rr.generic_rank, 1);
    assert_eq!(rr.deficient_count, 9, "the grid plane x1 = 0");
    assert!(rr.deficient.iter().all(|p| p.x[0] == 0.0 && p.info.rank == 0));
}

#[test]
fn symbolic_rank_of_parameter_matrices() {
    // [[a, b], [2a, 2b]] has rank 1; [[a, 0], [0, b]] rank 2
    let m = vec![vec![s("a"), s("b")], vec![int(2) * s("a"), int(2) * s("b")]];
    let r = symbolic_rank(&m);
    assert_eq!(r.rank, Some(1));
    assert_eq!(r.method, Method::Exact);
    let m = vec![vec![s("a"), int(0)], vec![int(0), s("b")]];
    assert_eq!(symbolic_rank(&m).rank, Some(2));
    assert_eq!(symbolic_rank(&m).witness, Some(s("a") * s("b")));
}

#[test]
fn compiled_tuple_is_send_sync_clone() {
    fn assert_traits<T: Send + Sync + Clone + std::fmt::Debug>() {}
    assert_traits::<CompiledTuple>();
    assert_traits::<brunovsky_lie::FeedbackLinearization>();
    assert_traits::<brunovsky_lie::LinearizabilityReport>();
}

/// Five fields in R^6: the coordinate fields e1..e4 and v5 = sin(x1) e5 + w e6. Above 4x4 the
/// involutivity minors are never built: the augmented matrices are reduced modulo primes.
fn six_state(w: Expr) -> Distribution {
    let states = syms(&["x1", "x2", "x3", "x4", "x5", "x6"]);
    let e = |k: usize| (0..6).map(|i| int(i64::from(i == k))).collect::<Vec<_>>();
    let mut v5 = vec![int(0); 6];
    v5[4] = s("x1").sin();
    v5[5] = w;
    Distribution::from_parts(states, BTreeMap::new(), vec![e(0), e(1), e(2), e(3), v5]).unwrap()
}

#[test]
fn six_states_in_span_by_modular_elimination() {
    // w = x6 sin(x1): [e1, v5] = cos(x1) (e5 + x6 e6) = cot(x1) v5, in the span wherever
    // sin(x1) != 0, i.e. generically (the other brackets vanish)
    let d = six_state(s("x6") * s("x1").sin());
    let rep = d
        .involutivity(&Region::cube(6, 0.5, 1.0).unwrap(), RankTolerance::default())
        .unwrap();
    assert_eq!(rep.symbolic_rank.rank, Some(5));
    assert!(rep.involutive, "{:?}", rep.method);
    assert!(
        matches!(rep.method, Method::Randomized { error_bound, .. } if error_bound <= 1e-30),
        "{:?}",
        rep.method
    );
    // every bracket decided, the non-zero one by the randomized test with expr 0
    for b in &rep.brackets {
        let z = b.in_span.as_ref().expect("decided");
        assert!(z.zero);
    }
    assert_eq!(rep.failing_count, 0);
}

#[test]
fn six_states_leaving_the_span_is_proved_with_a_witness_minor() {
    // w = x1: [e1, v5] = cos(x1) e5 + e6, not a multiple of v5 = sin(x1) e5 + x1 e6
    let d = six_state(s("x1"));
    let rep = d
        .involutivity(&Region::cube(6, 0.5, 1.0).unwrap(), RankTolerance::default())
        .unwrap();
    assert!(!rep.involutive);
    assert_eq!(rep.method, Method::Exact, "a non-zero residue is a proof");
    let (i, j, minor) = rep.witness.clone().expect("a witness minor");
    assert_eq!((i, j), (0, 4));
    // the minor is det [e1..e4, v5, [e1, v5]] = sin(x1) - x1 cos(x1), up to sign
    let expected = s("x1").sin() - s("x1") * s("x1").cos();
    assert!(
        (&minor - &expected).is_exact_zero() || (&minor + &expected).is_exact_zero(),
        "{}",
        minor.to_text()
    );
    assert_eq!(rep.failing_count, rep.points);
}
