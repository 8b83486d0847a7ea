//! MIMO input-state and input-output linearization (issue 17): controllability indices and the
//! distributions G_i, the linearizing-output search, the tuple with its normal form checked as
//! an identity, zero dynamics, and the dynamic extension of the kinematic unicycle (the textbook
//! result: one integrator on the speed gives relative degrees (2, 2) and det A = v).

// matrix entries are compared by index (i, j), as in the formulas
#![allow(clippy::needless_range_loop)]

use std::collections::BTreeMap;

use brunovsky_lie::{
    ControlAffine, FailReason, Method, MimoLinearization, MimoZeroDynamics, RankTolerance, Region,
    SingularSet, Verdict, check_mimo_linearizability, dynamic_extension, search_mimo_outputs,
};
use brunovsky_sym::{Expr, Symbol};

fn syms(names: &[&str]) -> Vec<Symbol> {
    names.iter().map(|n| Symbol::new(n)).collect()
}

fn s(n: &str) -> Expr {
    Expr::sym(n)
}

fn e(i: usize, n: usize) -> Vec<Expr> {
    (0..n)
        .map(|k| if k == i { Expr::one() } else { Expr::zero() })
        .collect()
}

fn tol() -> RankTolerance {
    RankTolerance::default()
}

/// x' = v cos th, y' = v sin th, th' = w.
fn kinematic_unicycle() -> ControlAffine {
    let z = Expr::zero();
    ControlAffine::new(
        "kinematic unicycle",
        syms(&["x", "y", "th"]),
        syms(&["v", "w"]),
        vec![z.clone(), z.clone(), z.clone()],
        vec![vec![s("th").cos(), s("th").sin(), z.clone()], e(2, 3)],
        vec![s("x"), s("y")],
        BTreeMap::new(),
    )
    .unwrap()
}

/// x1' = x2, x2' = x3, x3' = u1 + sin(x4), x4' = u2 + x1^2: indices (3, 1).
fn chains_3_1() -> ControlAffine {
    ControlAffine::new(
        "3+1",
        syms(&["x1", "x2", "x3", "x4"]),
        syms(&["u1", "u2"]),
        vec![s("x2"), s("x3"), s("x4").sin(), s("x1").powi(2)],
        vec![e(2, 4), e(3, 4)],
        vec![],
        BTreeMap::new(),
    )
    .unwrap()
}

#[test]
fn indices_3_1_and_the_search_finds_x1_x4() {
    let sys = chains_3_1();
    let rep = check_mimo_linearizability(&sys, &Region::cube(4, -1.0, 1.0).unwrap(), tol()).unwrap();
    assert_eq!(rep.ranks, vec![2, 3, 4]);
    assert_eq!(rep.indices, vec![3, 1]);
    assert_eq!(rep.verdict, Verdict::Linearizable);
    // G_0 has full column rank (exact); G_1's rank 3 of 4 columns is the randomized modular rank
    assert!(
        matches!(rep.generic_method, Method::Randomized { .. }),
        "{:?}",
        rep.generic_method
    );
    let search = search_mimo_outputs(&sys, &rep.indices, &[], 100).unwrap();
    assert_eq!(search.found, Some(vec![s("x1"), s("x4")]));
    let lin = MimoLinearization::new(&sys, &[s("x1"), s("x4")]).unwrap();
    assert_eq!(lin.r, vec![3, 1]);
    assert_eq!(lin.t, vec![s("x1"), s("x2"), s("x3"), s("x4")]);
    assert_eq!(lin.chain_starts, vec![0, 3]);
    assert_eq!(lin.singular_set, SingularSet::Empty);
    let (a, b) = lin.brunovsky();
    assert_eq!((a[(0, 1)], a[(1, 2)], a[(2, 3)]), (1.0, 1.0, 0.0));
    assert_eq!((b[(2, 0)], b[(3, 1)], b[(0, 0)]), (1.0, 1.0, 0.0));
    assert!(lin.verify_normal_form(&sys).unwrap().holds);
}

#[test]
fn wrong_outputs_are_rejected_by_the_search_with_their_indices() {
    let sys = chains_3_1();
    let search = search_mimo_outputs(&sys, &[3, 1], &[s("x2"), s("x4")], 100).unwrap();
    let first = &search.tried[0];
    assert_eq!(first.outputs, vec![s("x2"), s("x4")]);
    assert_eq!(first.indices, Some(vec![2, 1]));
    assert!(!first.linearizing);
}

#[test]
fn kinematic_unicycle_g0_is_not_involutive_and_the_ranks_stall() {
    // [g1, g2] = (-sin th, cos th, 0) leaves span{g1, g2}; f = 0 so G_1 = G_0: rank 2 < 3
    let sys = kinematic_unicycle();
    let rep = check_mimo_linearizability(&sys, &Region::cube(3, -1.0, 1.0).unwrap(), tol()).unwrap();
    assert_eq!(rep.ranks, vec![2]);
    assert_eq!(rep.verdict, Verdict::NotLinearizable);
    let g0 = &rep.distributions[0];
    assert_eq!(g0.involutive, Some(false));
    assert_eq!(g0.witness.as_deref(), Some("[ad_f^0 g1, ad_f^0 g2]"));
    assert_eq!(g0.involutivity_method, Some(Method::Exact));
    assert_eq!(g0.not_involutive_count, rep.points, "it fails at every point");
    assert!(
        rep.reasons.iter().any(|r| r.contains("stop growing")),
        "{:?}",
        rep.reasons
    );
}

#[test]
fn kinematic_unicycle_decoupling_is_singular_everywhere() {
    // A = [[cos th, 0], [sin th, 0]] (the w column is zero): no vector relative degree
    let sys = kinematic_unicycle();
    let err = MimoLinearization::new(&sys, sys.outputs()).unwrap_err();
    assert!(err.to_string().contains("singular everywhere"), "{err}");
}

/// The textbook result (d'Andrea-Novel, Bastin, Campion 1992; Oriolo, De Luca, Vendittelli 2002):
/// one integrator on the driving speed, xi = v, xi' = a, gives the extended state
/// (x, y, th, v), relative degrees (2, 2) for (x, y), decoupling matrix
/// [[cos th, -v sin th], [sin th, v cos th]] with det A = v, so full linearization away from v = 0.
#[test]
fn unicycle_dynamic_extension_gives_2_2_and_det_v() {
    let sys = kinematic_unicycle();
    let ext = dynamic_extension(&sys, sys.outputs()).unwrap();
    assert_eq!(ext.steps.len(), 1);
    assert_eq!(ext.steps[0].delayed, syms(&["v"]));
    assert_eq!(ext.steps[0].new_states, syms(&["v"]));
    assert_eq!(ext.steps[0].new_inputs, syms(&["v_dot"]));
    assert_eq!(ext.system.states(), syms(&["x", "y", "th", "v"]));
    assert_eq!(ext.system.inputs(), syms(&["v_dot", "w"]));
    assert_eq!(ext.after.r, vec![2, 2]);
    assert!(ext.full_state && ext.after.exists);
    let a = &ext.after.decoupling;
    let want = [
        [s("th").cos(), -s("v") * s("th").sin()],
        [s("th").sin(), s("v") * s("th").cos()],
    ];
    for i in 0..2 {
        for j in 0..2 {
            assert!(
                (a[i][j].clone() - want[i][j].clone()).is_zero().is_zero(),
                "A[{i}][{j}] = {}",
                a[i][j]
            );
        }
    }
    let det = ext.after.det.clone().unwrap();
    assert!((det - s("v")).is_zero().is_zero());
    // the extended system is linearized by (x, y): the normal form holds as an identity
    let lin = MimoLinearization::new(&ext.system, sys.outputs()).unwrap();
    assert!(lin.is_full_state());
    assert!(
        matches!(lin.singular_set, SingularSet::Zeros(_)),
        "{:?}",
        lin.singular_set
    );
    assert!(lin.singular_set.text().contains("= 0"));
    assert!(lin.verify_normal_form(&ext.system).unwrap().holds);
    // and the extended system passes the input-state test with indices (2, 2)
    let rep = check_mimo_linearizability(&ext.system, &Region::cube(4, 0.5, 1.5).unwrap(), tol()).unwrap();
    assert_eq!(rep.indices, vec![2, 2]);
    assert_ne!(rep.verdict, Verdict::NotLinearizable, "{:?}", rep.reasons);
}

#[test]
fn dynamic_extension_is_refused_when_not_needed() {
    let sys = chains_3_1();
    let err = dynamic_extension(&sys, &[s("x1"), s("x4")]).unwrap_err();
    assert!(err.to_string().contains("already nonsingular"), "{err}");
}

#[test]
fn the_singular_set_of_a_state_dependent_decoupling_matrix_is_named_and_sampled() {
    // x1' = x3 u1, x2' = u2, x3' = 0 ... A = diag(x3, 1): det A = x3; on [-1, 1]^3 it vanishes
    // on x3 = 0, which the G_0 rank test sees at points near it
    let z = Expr::zero();
    let sys = ControlAffine::new(
        "scaled",
        syms(&["x1", "x2", "x3"]),
        syms(&["u1", "u2"]),
        vec![z.clone(), s("x1"), z.clone()],
        vec![vec![s("x3"), z.clone(), z.clone()], e(1, 3)],
        vec![],
        BTreeMap::new(),
    )
    .unwrap();
    let lin = MimoLinearization::new(&sys, &[s("x1"), s("x2")]).unwrap();
    assert_eq!(lin.singular_set, SingularSet::Zeros(s("x3")));
    assert_eq!(lin.singular_set.text(), "det A = x3 = 0");
    let pts = Region::cube(3, -1.0, 1.0)
        .unwrap()
        .with_points(vec![vec![0.5, 0.5, 0.0], vec![0.5, 0.5, 0.5]]);
    let rep = check_mimo_linearizability(&sys, &pts, tol()).unwrap();
    // G_0 = span{(x3, 0, 0), (0, 1, 0)}, G_1 adds ad_f g1 = (0, -x3, 0): rank 2 at most
    assert_eq!(rep.ranks, vec![2]);
    assert!(
        rep.distributions[0]
            .deficient
            .iter()
            .any(|(x, r)| x == &vec![0.5, 0.5, 0.0] && *r == 1)
    );
}

#[test]
fn a_rank_drop_inside_the_region_is_a_failing_point() {
    // x1' = x2, x2' = (1 + x3^2 - c) u1 ... with c = 1 + 0.25: G_0 drops rank on x3 = +-0.5
    let z = Expr::zero();
    let sys = ControlAffine::new(
        "drop",
        syms(&["x1", "x2", "x3"]),
        syms(&["u1", "u2"]),
        vec![s("x2"), z.clone(), z.clone()],
        vec![
            vec![
                z.clone(),
                s("x3").powi(2) - Expr::rational(1, 4).unwrap(),
                z.clone(),
            ],
            e(2, 3),
        ],
        vec![],
        BTreeMap::new(),
    )
    .unwrap();
    let region = Region::cube(3, -1.0, 1.0)
        .unwrap()
        .with_points(vec![vec![0.0, 0.0, 0.5], vec![0.0, 0.0, 0.9]]);
    let rep = check_mimo_linearizability(&sys, &region, tol()).unwrap();
    assert_eq!(rep.indices, vec![2, 1]);
    assert_eq!(
        rep.verdict,
        Verdict::LinearizableAwayFromSingularSet,
        "{:?}",
        rep.reasons
    );
    // every failing point lies on x3 = +-0.5 (the default grid has such points too), and
    // G_0 drops to rank 1 there
    assert!(!rep.failing_points.is_empty());
    assert!(
        rep.failing_points
            .iter()
            .all(|p| (p.x[2].abs() - 0.5).abs() < 1e-15),
        "{:?}",
        rep.failing_points
    );
    assert!(
        rep.failing_points
            .iter()
            .any(|p| matches!(p.reason, FailReason::SingularDistribution { rank: 1 }))
    );
    assert!(rep.distributions[0].deficient_count >= 1);
    assert!(!rep.failing_points.iter().any(|p| p.x == vec![0.0, 0.0, 0.9]));
}

#[test]
fn zero_dynamics_of_a_partial_linearization() {
    // x1' = x2, x2' = u1, x3' = u2, x4' = -x4 + x1 + x3: outputs (x1, x3), r = (2, 1), one zero
    // dynamics state x4 with eta' = -x4 + x1 + x3 (= -x4 on Z* = {x1 = x2 = x3 = 0})
    let z = Expr::zero();
    let sys = ControlAffine::new(
        "zd",
        syms(&["x1", "x2", "x3", "x4"]),
        syms(&["u1", "u2"]),
        vec![s("x2"), z.clone(), z.clone(), -s("x4") + s("x1") + s("x3")],
        vec![e(1, 4), e(2, 4)],
        vec![],
        BTreeMap::new(),
    )
    .unwrap();
    let lin = MimoLinearization::new(&sys, &[s("x1"), s("x3")]).unwrap();
    assert_eq!(lin.r, vec![2, 1]);
    assert!(!lin.is_full_state());
    assert!(lin.verify_normal_form(&sys).unwrap().holds);
    let zd = MimoZeroDynamics::new(&sys, &lin).unwrap();
    assert_eq!(zd.dimension, 1);
    assert_eq!(zd.eta_states, syms(&["x4"]));
    let on_z: std::collections::HashMap<Symbol, Expr> = ["x1", "x2", "x3"]
        .iter()
        .map(|n| (Symbol::new(n), Expr::zero()))
        .collect();
    assert!((zd.eta_dot[0].subs(&on_z) + s("x4")).is_zero().is_zero());
    // u* = -A^-1 b = 0 here (b = 0)
    assert!(zd.u_star.iter().all(|u| u.is_zero().is_zero()));
}

#[test]
fn outputs_must_match_the_inputs() {
    let sys = chains_3_1();
    let err = MimoLinearization::new(&sys, &[s("x1")]).unwrap_err();
    assert!(err.to_string().contains("one per input"), "{err}");
}
