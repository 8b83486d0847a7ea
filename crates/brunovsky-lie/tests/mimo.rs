//! Multi-input answers of issue 14, item 2: the vector relative degree exists only
//! where the decoupling matrix is nonsingular, and the accessibility rank (LARC) is not
//! the rank of the controllability matrix `[ad_f^k g_j]`.

use std::collections::BTreeMap;

use brunovsky_lie::{
    ControlAffine, RankTolerance, Region, ZeroCheck, accessibility, controllability, vector_relative_degree,
};
use brunovsky_sym::{Expr, Symbol};

fn syms(names: &[&str]) -> Vec<Symbol> {
    names.iter().map(|n| Symbol::new(n)).collect()
}

fn s(n: &str) -> Expr {
    Expr::sym(n)
}

/// x' = cos(th) v, y' = sin(th) v, th' = w (inputs v, w; no drift).
fn kinematic_unicycle() -> ControlAffine {
    let z = Expr::zero();
    ControlAffine::new(
        "kinematic unicycle",
        syms(&["x", "y", "th"]),
        syms(&["v", "w"]),
        vec![z.clone(), z.clone(), z.clone()],
        vec![
            vec![s("th").cos(), s("th").sin(), z.clone()],
            vec![z.clone(), z, Expr::one()],
        ],
        vec![],
        BTreeMap::new(),
    )
    .unwrap()
}

/// x' = v cos(th), y' = v sin(th), th' = w, v' = a (inputs w, a).
fn dynamic_unicycle() -> ControlAffine {
    let z = Expr::zero();
    ControlAffine::new(
        "dynamic unicycle",
        syms(&["x", "y", "th", "v"]),
        syms(&["w", "a"]),
        vec![
            s("v") * s("th").cos(),
            s("v") * s("th").sin(),
            z.clone(),
            z.clone(),
        ],
        vec![
            vec![z.clone(), z.clone(), Expr::one(), z.clone()],
            vec![z.clone(), z.clone(), z, Expr::one()],
        ],
        vec![],
        BTreeMap::new(),
    )
    .unwrap()
}

#[test]
fn kinematic_unicycle_has_no_vector_relative_degree() {
    let sys = kinematic_unicycle();
    let region = Region::cube(3, -2.0, 2.0).unwrap();
    let v = vector_relative_degree(&sys, &[s("x"), s("y")], Some(&region), RankTolerance::default()).unwrap();
    // A = [[cos th, 0], [sin th, 0]]: det A = 0 identically
    assert!(v.det_zero.as_ref().unwrap().zero);
    assert!(
        !v.exists,
        "det A = 0 everywhere: there is no vector relative degree"
    );
    assert_eq!(v.singular_set, None);
    assert_eq!(v.decoupling_rank, Some(1));
    assert_eq!(v.singular_count, v.points);
}

#[test]
fn dynamic_unicycle_vector_relative_degree_fails_on_v_zero() {
    let sys = dynamic_unicycle();
    let region = Region::cube(4, -2.0, 2.0).unwrap();
    let v = vector_relative_degree(&sys, &[s("x"), s("y")], Some(&region), RankTolerance::default()).unwrap();
    assert_eq!(v.r, vec![2, 2]);
    assert!(v.exists);
    // det A = -v (sin^2 + cos^2): the singular set is {v = 0}
    let set = v.singular_set.clone().expect("det A depends on the states");
    assert!(ZeroCheck::of(&(set.clone() + s("v"))).zero, "det A = {set}");
}

#[test]
fn accessibility_rank_is_not_the_controllability_matrix_rank() {
    let sys = kinematic_unicycle();
    let region = Region::cube(3, -2.0, 2.0).unwrap();
    let tol = RankTolerance::default();
    // span{ad_f^k g_j} = span{g1, g2} (f = 0): rank 2 of 3
    let c = controllability(&sys, &region, tol).unwrap();
    assert_eq!(c.region.generic_rank, 2);
    // with [g1, g2] = (sin th, -cos th, 0)-ish the algebra has rank 3: controllable (Chow)
    let a = accessibility(&sys, &region, tol).unwrap();
    assert!(a.driftless);
    assert!(a.larc);
    assert_eq!(a.rank.generic_rank, 3);
    assert_eq!(a.rank.deficient_count, 0);
    assert!(
        a.names.iter().any(|n| n == "[g1,g2]" || n == "[g2,g1]"),
        "{:?}",
        a.names
    );
    // the dynamic unicycle has drift and is accessible (rank 4)
    let a = accessibility(&dynamic_unicycle(), &Region::cube(4, -2.0, 2.0).unwrap(), tol).unwrap();
    assert!(!a.driftless && a.larc, "{:?}", a.names);
}

#[test]
fn accessibility_rank_below_n_when_a_state_is_unreachable() {
    // x1' = u, x2' = 0: the algebra is span{(1, 0)}, rank 1 of 2, no LARC
    let z = Expr::zero();
    let sys = ControlAffine::new(
        "decoupled",
        syms(&["x1", "x2"]),
        syms(&["u"]),
        vec![z.clone(), z.clone()],
        vec![vec![Expr::one(), z]],
        vec![],
        BTreeMap::new(),
    )
    .unwrap();
    let a = accessibility(
        &sys,
        &Region::cube(2, -1.0, 1.0).unwrap(),
        RankTolerance::default(),
    )
    .unwrap();
    assert!(!a.larc);
    assert_eq!(a.rank.generic_rank, 1);
    assert!(!a.truncated);
}
