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

/// `m` strict-feedback trig chains of length `k`, each coupled to the next through its first
/// state (`x_c,1' = x_c,2 + sin(x_c,1) cos(x_(c+1),1)/10`, ..., `x_c,k' = sin(x_c,k)
/// cos(x_c,k-1)/10 + u_c`): `m k` states, `m` inputs, controllability indices all `k`.
fn coupled_trig_chains(m: usize, k: usize) -> ControlAffine {
    let name = |c: usize, i: usize| format!("x{}_{}", c + 1, i + 1);
    let mut f = vec![];
    let mut g = vec![vec![Expr::zero(); m * k]; m];
    for c in 0..m {
        for i in 0..k {
            let prev = if i > 0 {
                s(&name(c, i - 1))
            } else {
                s(&name((c + 1) % m, 0))
            };
            let mut e = s(&name(c, i)).sin() * prev.cos() / Expr::int(10);
            if i + 1 < k {
                e = s(&name(c, i + 1)) + e;
            }
            f.push(e);
        }
        g[c][c * k + k - 1] = Expr::one();
    }
    let states: Vec<Symbol> = (0..m)
        .flat_map(|c| (0..k).map(move |i| Symbol::new(&name(c, i))))
        .collect();
    let inputs: Vec<Symbol> = (0..m).map(|c| Symbol::new(&format!("u{}", c + 1))).collect();
    ControlAffine::new(
        "coupled trig chains",
        states,
        inputs,
        f,
        g,
        vec![],
        BTreeMap::new(),
    )
    .unwrap()
}

#[test]
fn controllability_matrix_columns_stop_where_the_rank_is_n() {
    let tol = RankTolerance::default();
    // 12 states, 4 inputs: rank 12 with k <= 2 (indices 3, 3, 3, 3). The whole 12 x 48 matrix
    // [ad_f^k g_j, k < 12] took 33 s and 1 GB (24 GB and an abort before the minor count was
    // checked before the subsets were listed); its columns up to k = 2 decide it.
    let sys = coupled_trig_chains(4, 3);
    let region = Region::cube(12, -1.0, 1.0).unwrap();
    let c = controllability(&sys, &region, tol).unwrap();
    assert_eq!(c.k_max, 2);
    assert_eq!(c.columns.len(), 12);
    assert_eq!(c.matrix[0].len(), 12);
    assert!(c.full_rank);
    assert_eq!(c.region.generic_rank, 12);
    assert_eq!(c.region.deficient_count, 0);

    // the same verdict as the whole matrix where that is affordable (6 states, 2 inputs)
    let sys = coupled_trig_chains(2, 3);
    let region = Region::cube(6, -1.0, 1.0).unwrap();
    let c = controllability(&sys, &region, tol).unwrap();
    assert_eq!(c.k_max, 2);
    let chains: Vec<Vec<Vec<Expr>>> = sys
        .g()
        .iter()
        .map(|gj| brunovsky_lie::ad_chain(sys.f(), gj, 5, sys.states()))
        .collect();
    let whole: Vec<Vec<Expr>> = (0..6)
        .flat_map(|k| chains.iter().map(move |ch| ch[k].clone()))
        .collect();
    let w = brunovsky_lie::Distribution::new(&sys, whole)
        .unwrap()
        .region_rank(&region, tol)
        .unwrap();
    assert_eq!(
        (c.region.generic_rank, c.region.deficient_count),
        (w.generic_rank, w.deficient_count)
    );
    assert_eq!((w.generic_rank, w.deficient_count), (6, 0));
}

#[test]
fn controllability_matrix_columns_grow_past_a_point_where_the_first_ones_lose_rank() {
    // f = (x3, 0, (x1^2 + x2^2)/2), g1 = e1, g2 = e2: [g1, g2, ad_f g1, ad_f g2] has rank 3
    // except on x1 = x2 = 0, where ad_f^2 g1 = (x1, 0, -x3) restores it (x3 != 0)
    let sys = ControlAffine::new(
        "prefix deficient on a line",
        syms(&["x1", "x2", "x3"]),
        syms(&["u1", "u2"]),
        vec![
            s("x3"),
            Expr::zero(),
            (s("x1").powi(2) + s("x2").powi(2)) / Expr::int(2),
        ],
        vec![
            vec![Expr::one(), Expr::zero(), Expr::zero()],
            vec![Expr::zero(), Expr::one(), Expr::zero()],
        ],
        vec![],
        BTreeMap::new(),
    )
    .unwrap();
    let tol = RankTolerance::default();
    // the grid of the symmetric box meets x1 = x2 = 0: k = 1 is deficient there, so k grows
    // to n - 1 = 2 (the whole matrix), which has rank 3 where x3 != 0
    let c = controllability(&sys, &Region::cube(3, -1.0, 1.0).unwrap(), tol).unwrap();
    assert_eq!(c.k_max, 2);
    assert_eq!(c.columns.len(), 6);
    // (the grid meets x1 = x2 = x3 = 0, where even the whole matrix has rank 2)
    assert!(c.region.deficient_count > 0);
    assert!(
        c.region.deficient.iter().all(|p| p.x[2] == 0.0),
        "{:?}",
        c.region.deficient
    );
    // a box off that line: k <= 1 suffices
    let off = Region::new(vec![(0.5, 1.0), (0.5, 1.0), (-1.0, 1.0)]).unwrap();
    let c = controllability(&sys, &off, tol).unwrap();
    assert_eq!(c.k_max, 1);
    assert_eq!(c.region.deficient_count, 0);
}

#[test]
fn accessibility_follows_the_drift_chains_to_rank_n() {
    // 12 states, 2 inputs, indices (6, 6): the algebra reaches rank 12 only with ad_f^5 g_j,
    // which the breadth-first search (all brackets with f and the g_j, level by level) does not
    // reach within MAX_FIELDS = 24 (it stopped at rank 10, truncated); the chains do
    let sys = coupled_trig_chains(2, 6);
    let region = Region::cube(12, -1.0, 1.0).unwrap();
    let a = accessibility(&sys, &region, RankTolerance::default()).unwrap();
    assert!(a.larc && !a.truncated && !a.driftless, "{:?}", a.names);
    assert_eq!(a.rank.generic_rank, 12);
    assert_eq!(a.rank.deficient_count, 0);
    assert_eq!(a.depth, 6);
    assert_eq!(a.fields.len(), 3 + 2 * 5);
    assert!(
        a.names.iter().any(|n| n == "[f,[f,[f,[f,[f,g2]]]]]"),
        "{:?}",
        a.names
    );
    // each chain field is the bracket it is named after
    let g1 = &sys.g()[0];
    let ad1 = brunovsky_lie::lie_bracket(sys.f(), g1, sys.states());
    let i = a.names.iter().position(|n| n == "[f,g1]").unwrap();
    assert!(
        a.fields[i]
            .iter()
            .zip(&ad1)
            .all(|(p, q)| ZeroCheck::of(&(p.clone() - q.clone())).zero)
    );
}

#[test]
fn a_prefix_does_not_stand_for_the_matrix_where_f_is_undefined() {
    // f = (x2, 1/x1), g = I: [g1, g2] has rank 2 everywhere, but ad_f g_j contain 1/x1^2,
    // undefined on the grid's x1 = 0. The whole matrix is formed and those points counted
    let sys = ControlAffine::new(
        "pole in f",
        syms(&["x1", "x2"]),
        syms(&["u1", "u2"]),
        vec![s("x2"), Expr::one() / s("x1")],
        vec![vec![Expr::one(), Expr::zero()], vec![Expr::zero(), Expr::one()]],
        vec![],
        BTreeMap::new(),
    )
    .unwrap();
    let tol = RankTolerance::default();
    let region = Region::cube(2, -1.0, 1.0).unwrap();
    assert!(region.points().iter().any(|p| p[0] == 0.0));
    let c = controllability(&sys, &region, tol).unwrap();
    assert_eq!(c.k_max, 1);
    assert!(c.region.undefined_count > 0, "{:?}", c.region);
    // off the pole the prefix k = 0 decides
    let off = Region::new(vec![(0.5, 1.0), (-1.0, 1.0)]).unwrap();
    let c = controllability(&sys, &off, tol).unwrap();
    assert_eq!(
        (c.k_max, c.region.undefined_count, c.region.deficient_count),
        (0, 0, 0)
    );
}

#[test]
fn accessibility_chains_drop_identically_zero_brackets() {
    // f = (x2, x3, 0, x1^2), g1 = e3, g2 = e4: [f, g2] = -df/dx4 = 0, so the chain of g2 ends at
    // g2; [f, g1] = (0, -1, 0, 0) and [f, [f, g1]] = (1, 0, 0, 0) give rank 4
    let sys = ControlAffine::new(
        "zero chain",
        syms(&["x1", "x2", "x3", "x4"]),
        syms(&["u1", "u2"]),
        vec![s("x2"), s("x3"), Expr::zero(), s("x1").powi(2)],
        vec![
            vec![Expr::zero(), Expr::zero(), Expr::one(), Expr::zero()],
            vec![Expr::zero(), Expr::zero(), Expr::zero(), Expr::one()],
        ],
        vec![],
        BTreeMap::new(),
    )
    .unwrap();
    let a = accessibility(
        &sys,
        &Region::cube(4, -1.0, 1.0).unwrap(),
        RankTolerance::default(),
    )
    .unwrap();
    assert!(a.larc, "{:?}", a.names);
    assert_eq!(a.names, ["f", "g1", "g2", "[f,g1]", "[f,[f,g1]]"]);
    assert_eq!(a.depth, 3);
}
