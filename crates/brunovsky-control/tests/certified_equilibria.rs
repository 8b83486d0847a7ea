//! Certified equilibria (issue 16) and the wrong answers of issue 14 near poles and on continua.

use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::time::Instant;

use brunovsky_control::{
    CertifyOptions, EquilibriumSearch, SearchBox, Unresolved, certify_equilibria, find_equilibria,
};
use brunovsky_lie::ControlAffine;
use brunovsky_plants::Pendulum;
use brunovsky_sym::{Expr, Symbol, parse};

fn system(states: &[&str], f: &[&str], g: &[&str], params: &[(&str, f64)]) -> ControlAffine {
    ControlAffine::new(
        "test",
        states.iter().map(|s| Symbol::new(s)).collect(),
        vec![Symbol::new("u")],
        f.iter().map(|e| parse(e).unwrap()).collect(),
        vec![g.iter().map(|e| parse(e).unwrap()).collect()],
        vec![],
        params
            .iter()
            .map(|(p, v)| (Symbol::new(p), Some(*v)))
            .collect::<BTreeMap<_, _>>(),
    )
    .unwrap()
}

/// A magnetic levitation model (issue 14 item 1): position x1, speed x2, current x3, the
/// force k x3^2 / (a + x1)^2 with a pole at x1 = -a, the inductance L1 + L0 a / (a + x1).
/// With u = 0 there is no equilibrium: x2 = 0, then x3 = 0, then x2' = g != 0 — except in the
/// limit x1 -> -a along x3 ~ (a + x1), where the residual tends to 0 at the pole.
fn maglev() -> ControlAffine {
    system(
        &["x1", "x2", "x3"],
        &[
            "x2",
            "g - k/m*x3^2/(a + x1)^2",
            "(-R*x3 + L0*a*x2*x3/(a + x1)^2)/(L1 + L0*a/(a + x1))",
        ],
        &["0", "0", "1/(L1 + L0*a/(a + x1))"],
        &[
            ("g", 9.81),
            ("k", 1e-4),
            ("m", 0.05),
            ("a", 0.05),
            ("R", 1.0),
            ("L0", 0.01),
            ("L1", 0.02),
        ],
    )
}

#[test]
fn pendulum_seven_equilibria_on_minus_10_10() {
    let sys = Pendulum::default().control_affine();
    let bx = SearchBox::new(vec![(-10.0, 10.0), (-2.0, 2.0)]).unwrap();
    let c = certify_equilibria(&sys, &[0.0], &bx, &CertifyOptions::default()).unwrap();
    assert!(c.complete(), "{:?}", c.unresolved);
    assert_eq!(c.equilibria.len(), 7);
    for (e, k) in c.equilibria.iter().zip(-3..=3) {
        let kpi = k as f64 * PI;
        assert!(
            e.enclosure[0].0 <= kpi + 1e-15 && kpi - 1e-15 <= e.enclosure[0].1,
            "{e:?}"
        );
        assert!(e.enclosure[0].1 - e.enclosure[0].0 <= 1e-12, "{e:?}");
        assert!(e.enclosure[1].0 <= 0.0 && 0.0 <= e.enclosure[1].1);
    }
}

#[test]
fn pendulum_sixty_three_equilibria_on_minus_100_100() {
    let sys = Pendulum::default().control_affine();
    let bx = SearchBox::new(vec![(-100.0, 100.0), (-2.0, 2.0)]).unwrap();
    let t = Instant::now();
    let c = certify_equilibria(&sys, &[0.0], &bx, &CertifyOptions::default()).unwrap();
    assert!(c.complete());
    assert_eq!(c.equilibria.len(), 63); // k = -31..31, 31 pi = 97.4
    assert!(t.elapsed().as_secs_f64() < 5.0, "{:?}", t.elapsed());
}

#[test]
fn maglev_has_no_equilibrium_and_none_is_reported_at_the_pole() {
    let sys = maglev();
    // x1 > -0.06 keeps the second pole, L(x1) = 0 at a + x1 = -L0 a / L1 (x1 = -0.075), out
    let bx = SearchBox::new(vec![(-0.06, 0.1), (-1.0, 1.0), (-2.0, 2.0)]).unwrap();
    let rep = find_equilibria(&sys, &[0.0], &bx, &EquilibriumSearch::default()).unwrap();
    assert!(
        rep.equilibria.is_empty(),
        "{:?}",
        rep.equilibria.iter().map(|e| &e.x).collect::<Vec<_>>()
    );
    // a coarser stop on the pole plane keeps the test fast (the default 1e-3 examines 73k boxes)
    let opts = CertifyOptions {
        pole_width: 1e-2,
        ..CertifyOptions::default()
    };
    let c = certify_equilibria(&sys, &[0.0], &bx, &opts).unwrap();
    assert!(c.equilibria.is_empty() && !c.complete());
    // what is left is at the pole x1 = -a, where F is undefined
    assert!(
        c.unresolved
            .iter()
            .all(|b| b.bounds[0].0 <= -0.05 && -0.05 <= b.bounds[0].1 && b.why == Unresolved::Undefined),
        "{:?}",
        c.unresolved
    );
}

#[test]
fn cubic_origin_is_a_multiple_equilibrium_left_unresolved() {
    // x1' = x2, x2' = -x1^3: the origin is the only equilibrium, with a singular Jacobian
    let sys = system(&["x1", "x2"], &["x2", "-x1^3"], &["0", "1"], &[]);
    let bx = SearchBox::new(vec![(-1.0, 1.0), (-1.0, 1.0)]).unwrap();
    let c = certify_equilibria(&sys, &[0.0], &bx, &CertifyOptions::default()).unwrap();
    assert!(c.equilibria.is_empty());
    assert!(!c.complete());
    assert!(c.unresolved.iter().all(|b| {
        b.bounds
            .iter()
            .all(|&(l, h)| l <= 0.0 && 0.0 <= h && h - l < 1e-5)
    }));
    // the search reports it as one isolated equilibrium (not a family, not certified)
    let rep = find_equilibria(&sys, &[0.0], &bx, &EquilibriumSearch::default()).unwrap();
    assert_eq!(rep.equilibria.len(), 1);
    assert!(rep.families.is_empty() && rep.equilibria[0].certified_in.is_none());
}

#[test]
fn a_free_coordinate_is_one_family_of_dimension_one() {
    // x1 free (a cart's position): equilibria x2 = 0 (k pi outside), x3 = x4 = 0, any x1
    let sys = system(
        &["x1", "x2", "x3", "x4"],
        &["x3", "x4", "-sin(x2)", "-sin(x2) - x4"],
        &["0", "0", "1", "1"],
        &[],
    );
    let bx = SearchBox::new(vec![(-2.0, 2.0), (-1.0, 1.0), (-1.0, 1.0), (-1.0, 1.0)]).unwrap();
    let rep = find_equilibria(&sys, &[0.0], &bx, &EquilibriumSearch::default()).unwrap();
    assert!(rep.equilibria.is_empty(), "{:?}", rep.equilibria.len());
    assert_eq!(rep.families.len(), 1);
    let fam = &rep.families[0];
    assert_eq!((fam.dimension, fam.jacobian_rank), (1, 3));
    assert!(fam.tangent[0][0].abs() > 1.0 - 1e-12, "{:?}", fam.tangent);
    assert!(fam.members.len() > 10 && fam.hull[0].1 - fam.hull[0].0 > 3.0);
}

#[test]
fn a_driftless_system_is_one_family_of_full_dimension() {
    // the kinematic unicycle with u = 0: every state is an equilibrium
    let sys = ControlAffine::new(
        "unicycle",
        ["x", "y", "th"].iter().map(|s| Symbol::new(s)).collect(),
        vec![Symbol::new("v"), Symbol::new("w")],
        vec![Expr::zero(), Expr::zero(), Expr::zero()],
        vec![
            vec![parse("cos(th)").unwrap(), parse("sin(th)").unwrap(), Expr::zero()],
            vec![Expr::zero(), Expr::zero(), Expr::one()],
        ],
        vec![],
        BTreeMap::new(),
    )
    .unwrap();
    let bx = SearchBox::new(vec![(-1.0, 1.0); 3]).unwrap();
    let rep = find_equilibria(&sys, &[0.0, 0.0], &bx, &EquilibriumSearch::default()).unwrap();
    assert!(rep.equilibria.is_empty());
    assert_eq!(rep.families.len(), 1);
    assert_eq!(rep.families[0].dimension, 3);
    assert_eq!(rep.families[0].jacobian_rank, 0);
}

#[test]
fn isolated_equilibria_are_certified_by_krawczyk() {
    let sys = Pendulum::default().control_affine();
    let bx = SearchBox::new(vec![(-4.0, 4.0), (-2.0, 2.0)]).unwrap();
    let rep = find_equilibria(&sys, &[0.0], &bx, &EquilibriumSearch::default()).unwrap();
    assert_eq!(rep.equilibria.len(), 3);
    assert!(rep.equilibria.iter().all(|e| e.certified_in.is_some()));
    assert!(rep.families.is_empty() && rep.rejected_near_poles.is_empty());
}
