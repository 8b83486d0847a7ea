//! The red-team repros (W1, W2, W9): region verdicts must not claim more than the sample shows.

mod common;

use std::collections::BTreeMap;
use std::f64::consts::FRAC_PI_2;

use brunovsky_lie::{
    ControlAffine, Derivation, FailReason, RankTolerance, Region, Verdict, check_linearizability,
    relative_degree,
};
use brunovsky_sym::{Expr, Symbol};
use common::{s, syms};

fn tol() -> RankTolerance {
    RankTolerance::default()
}

fn khalil_bound(a: f64) -> ControlAffine {
    common::khalil(Some(a))
}

/// /tmp/review/thin3.toml: x1' = x2, x2' = x1 x3, x3' = u, y = x1 (det M = x1^2).
fn thin3() -> ControlAffine {
    ControlAffine::new(
        "thin3",
        syms(&["x1", "x2", "x3"]),
        syms(&["u"]),
        vec![s("x2"), s("x1") * s("x3"), Expr::zero()],
        vec![vec![Expr::zero(), Expr::zero(), Expr::one()]],
        vec![s("x1")],
        BTreeMap::new(),
    )
    .unwrap()
}

fn near_pi2(x: f64) -> bool {
    (x.abs() - FRAC_PI_2).abs() < 1e-10
}

#[test]
fn khalil_default_box_is_not_unconditionally_linearizable() {
    // the CLI's default box [-2, 2]^2 and sampling (25 grid + 64 random points)
    let sys = khalil_bound(1.0);
    let region = Region::cube(2, -2.0, 2.0).unwrap();
    let rep = check_linearizability(&sys, &region, tol()).unwrap();
    assert_eq!(rep.verdict, Verdict::LinearizableAwayFromSingularSet);
    assert!(!rep.singular_set_excluded);
    assert!(rep.singular_set_found);
    let scan = rep.det_scan.as_ref().unwrap();
    assert!(scan.depends_on_states);
    assert!(scan.sign_change.is_some());
    // the bisection locates both lines x2 = +-pi/2, and they are failing points
    assert!(
        scan.located.iter().any(|z| near_pi2(z.x[1]) && z.x[1] > 0.0),
        "{:?}",
        scan.located
    );
    assert!(
        scan.located.iter().any(|z| near_pi2(z.x[1]) && z.x[1] < 0.0),
        "{:?}",
        scan.located
    );
    assert!(scan.located.iter().all(|z| near_pi2(z.x[1]) && z.width < 1e-10));
    assert!(
        rep.failing_points
            .iter()
            .any(|p| near_pi2(p.x[1]) && matches!(p.reason, FailReason::RankDeficient { rank: 1 }))
    );
    assert!(!rep.method.is_exact());
    // the relative degree's leading coefficient a cos x2 changes sign too
    let rd = relative_degree(&sys, &s("x1"), Some(&region), tol()).unwrap();
    let ls = rd.leading_scan.as_ref().unwrap();
    assert!(!ls.excluded && ls.sign_change.is_some());
    assert!(ls.located.iter().all(|z| near_pi2(z.x[1])) && !ls.located.is_empty());
}

#[test]
fn khalil_thin_box_around_pi_over_2() {
    // --box x2=1.5..1.6 (x1 keeps the default [-2, 2])
    let sys = khalil_bound(1.0);
    let region = Region::new(vec![(-2.0, 2.0), (1.5, 1.6)]).unwrap();
    let rep = check_linearizability(&sys, &region, tol()).unwrap();
    assert_eq!(rep.verdict, Verdict::LinearizableAwayFromSingularSet);
    assert!(rep.singular_set_found && !rep.singular_set_excluded);
    assert!(
        rep.failing_points
            .iter()
            .any(|p| (p.x[1] - FRAC_PI_2).abs() < 1e-10)
    );
    let text = Derivation::run(&sys, None, &region).unwrap().to_text();
    assert!(text.contains("singular point located by bisection"), "{text}");
    assert!(
        text.contains("singular set excluded on the region: false"),
        "{text}"
    );
}

#[test]
fn khalil_strip_without_singular_points_is_certified() {
    // cos x2 >= cos 1.2 = 0.36 on the box: a sample cannot prove it, interval arithmetic does
    // (issue 16: this was "the singular set was NOT excluded")
    let sys = khalil_bound(1.0);
    let region = Region::new(vec![(-2.0, 2.0), (-1.2, 1.2)]).unwrap();
    let rep = check_linearizability(&sys, &region, tol()).unwrap();
    assert_eq!(rep.verdict, Verdict::Linearizable);
    assert!(rep.singular_set_excluded && !rep.singular_set_found);
    assert_eq!(rep.method.label(), "certified");
    assert!(rep.failing_points.is_empty());
    let scan = rep.det_scan.as_ref().unwrap();
    assert!(scan.certified_nonzero());
    let (rel, _) = scan.min_relative.clone().unwrap();
    assert!(
        rel > 0.3 && rel < 0.4,
        "min |cos x2| / max = cos 1.2 = 0.36: {rel}"
    );
    assert!(
        rep.reasons.iter().all(|r| !r.contains("NOT excluded"))
            && rep.reasons.iter().any(|r| r.contains("certified")),
        "{:?}",
        rep.reasons
    );
    let d = Derivation::run(&sys, None, &region).unwrap();
    assert!(
        d.to_text().contains(
            "singular set excluded on the region: true (certified on the box by interval arithmetic)"
        )
    );
}

#[test]
fn khalil_singular_set_enclosed_to_1e_9() {
    // issue 16 target: on x2 in [-2, 2] the set {cos x2 = 0} is x2 = +-pi/2, enclosed in boxes of
    // width <= 1e-9 that provably contain a zero
    let sys = khalil_bound(1.0);
    let region = Region::new(vec![(-2.0, 2.0), (-2.0, 2.0)]).unwrap();
    let rep = check_linearizability(&sys, &region, tol()).unwrap();
    let c = rep.det_scan.as_ref().unwrap().certificate.clone().unwrap();
    assert!(c.complete && !c.nonzero);
    assert_eq!(c.enclosure_count, 2);
    assert_eq!(c.verified_zero_count, 2);
    assert!(c.width <= 1e-9);
    for b in &c.enclosure {
        // the box holds +pi/2 or -pi/2 (f64 pi/2 is within 1e-16 of it, far below the width)
        let (lo, hi) = b.bounds[1];
        assert!(hi - lo <= 1e-9);
        assert!(
            [FRAC_PI_2, -FRAC_PI_2]
                .iter()
                .any(|z| lo - 1e-15 <= *z && *z <= hi + 1e-15),
            "{lo} {hi}"
        );
        assert_eq!(b.bounds[0], (-2.0, 2.0), "x1 is free: the box keeps its range");
    }
    assert_eq!(rep.verdict, Verdict::LinearizableAwayFromSingularSet);
}

#[test]
fn one_plus_square_det_is_certified() {
    // x1' = x2 + x1^3/3... any system with det M = -(1 + x1^2): x1' = (1 + x1^2) x2 ... built so
    // that M = [g, ad_f g] has det 1 + x1^2 (up to sign)
    let sys = ControlAffine::new(
        "one_plus_square",
        syms(&["x1", "x2"]),
        syms(&["u"]),
        vec![(Expr::one() + s("x1").powi(2)) * s("x2"), Expr::zero()],
        vec![vec![Expr::zero(), Expr::one()]],
        vec![],
        BTreeMap::new(),
    )
    .unwrap();
    let region = Region::new(vec![(-1.0, 1.0), (-1.0, 1.0)]).unwrap();
    let rep = check_linearizability(&sys, &region, tol()).unwrap();
    let det = rep.controllability.det_bound.clone().unwrap();
    assert!(det.depends_on(&Symbol::new("x1")), "{det}");
    assert_eq!(rep.verdict, Verdict::Linearizable, "{:?}", rep.reasons);
    assert_eq!(rep.method.label(), "certified");
}

#[test]
fn thin3_singular_set_that_does_not_change_sign_is_not_excluded() {
    let sys = thin3();
    let region = Region::new(vec![(-1.1, 2.0), (-2.0, 2.0), (-2.0, 2.0)]).unwrap();
    let rep = check_linearizability(&sys, &region, tol()).unwrap();
    assert_eq!(rep.verdict, Verdict::LinearizableAwayFromSingularSet);
    assert!(!rep.singular_set_excluded);
    // det M = x1^2 touches zero without changing sign: no sign change, but minimizing
    // |det M| from the sample reaches the plane x1 = 0
    let scan = rep.det_scan.as_ref().unwrap();
    assert!(scan.depends_on_states && scan.sign_change.is_none() && scan.located.is_empty());
    let x = scan.minimized_near().expect("minimization reaches x1 = 0");
    assert!(x[0].abs() < 1e-6, "{x:?}");
    // but Delta = span{g, ad_f g} = span{(0,0,1), (0,-x1,0)} loses rank on x1 = 0, and its
    // witness minor changes sign: the plane is located
    let ds = rep.distribution_scan.as_ref().unwrap();
    assert!(!ds.located.is_empty());
    assert!(rep.singular_set_found);
    assert!(rep.failing_points.iter().all(|p| p.x[0].abs() < 1e-6));
    assert!(rep.failing_points.iter().any(|p| p.x[0].abs() < 1e-12
        && matches!(p.reason, FailReason::SingularDistribution { rank: 1 })));
    assert!(
        rep.failing_points
            .iter()
            .any(|p| matches!(p.reason, FailReason::RankDeficient { rank: 2 }))
    );
    // L_g L_f^2 h = x1 changes sign: the relative degree is undefined on x1 = 0
    let rd = relative_degree(&sys, &s("x1"), Some(&region), tol()).unwrap();
    assert_eq!(rd.r, 3);
    let ls = rd.leading_scan.as_ref().unwrap();
    assert!(!ls.located.is_empty() && ls.located.iter().all(|z| z.x[0].abs() < 1e-12));
}

/// x1' = x2^3, x2' = u: det M = 3 x2^2 touches zero without a sign change, and
/// Delta = span{g} is constant: only minimizing |det M| finds the line x2 = 0.
fn cubic() -> ControlAffine {
    ControlAffine::new(
        "cubic",
        syms(&["x1", "x2"]),
        syms(&["u"]),
        vec![s("x2").powi(3), Expr::zero()],
        vec![vec![Expr::zero(), Expr::one()]],
        vec![s("x1")],
        BTreeMap::new(),
    )
    .unwrap()
}

#[test]
fn touching_singular_set_is_found_by_minimization() {
    let sys = cubic();
    let region = Region::new(vec![(-2.0, 2.0), (-1.1, 2.0)]).unwrap();
    let rep = check_linearizability(&sys, &region, tol()).unwrap();
    assert_eq!(rep.verdict, Verdict::LinearizableAwayFromSingularSet);
    assert!(!rep.singular_set_excluded);
    let scan = rep.det_scan.as_ref().unwrap();
    assert!(scan.sign_change.is_none());
    // no sample point is near x2 = 0 ...
    assert_eq!(scan.near_count, 0);
    let (rel, _) = scan.min_relative.clone().unwrap();
    assert!(rel > 1e-9 && rel < 0.05, "{rel}");
    // ... but the minimization from the sample reaches it
    assert!(rep.singular_set_found, "{:?}", rep.reasons);
    assert!(
        rep.failing_points
            .iter()
            .any(|p| p.x[1].abs() < 1e-6 && matches!(p.reason, FailReason::RankDeficient { rank: 1 })),
        "{:?}",
        rep.failing_points
    );
    let d = Derivation::run(&sys, None, &region).unwrap();
    assert!(
        d.to_text().contains("a point near {det M = 0}"),
        "{}",
        d.to_text()
    );
}

#[test]
fn state_free_det_gives_unconditional_verdict() {
    // double integrator: det M = -1
    let sys = ControlAffine::new(
        "di",
        syms(&["x1", "x2"]),
        syms(&["u"]),
        vec![s("x2"), Expr::zero()],
        vec![vec![Expr::zero(), Expr::one()]],
        vec![],
        BTreeMap::new(),
    )
    .unwrap();
    let rep = check_linearizability(&sys, &Region::cube(2, -5.0, 5.0).unwrap(), tol()).unwrap();
    assert_eq!(rep.verdict, Verdict::Linearizable);
    assert!(rep.singular_set_excluded);
    assert!(rep.det_scan.as_ref().unwrap().excluded);
    // a function of the parameters only is excluded too
    let params = [(Symbol::new("b"), None)].into_iter().collect();
    let sys = ControlAffine::new(
        "dib",
        syms(&["x1", "x2"]),
        syms(&["u"]),
        vec![s("x2"), Expr::zero()],
        vec![vec![Expr::zero(), s("b")]],
        vec![],
        params,
    )
    .unwrap();
    let rep = check_linearizability(&sys, &Region::cube(2, -5.0, 5.0).unwrap(), tol()).unwrap();
    assert_eq!(rep.verdict, Verdict::Linearizable);
}

#[test]
fn rank_decision_does_not_depend_on_units() {
    // /tmp/review/ka12.toml, ka_1e-9.toml: a = 1e12 or 1e-9 is a change of units of x1
    let region = Region::cube(2, -2.0, 2.0).unwrap();
    let reference = check_linearizability(&khalil_bound(1.0), &region, tol()).unwrap();
    for a in [1e-9, 1e-3, 1.0, 1e9, 1e12] {
        let sys = khalil_bound(a);
        let rep = check_linearizability(&sys, &region, tol()).unwrap();
        let c = &rep.controllability.region;
        assert_eq!(c.deficient_count, 0, "a = {a}: {:?}", c.deficient.first());
        assert_eq!(rep.verdict, Verdict::LinearizableAwayFromSingularSet, "a = {a}");
        // the scaled problem is the same one: same smallest relative singular value
        let r0 = reference.controllability.region.min_relative_sigma;
        assert!(
            (c.min_relative_sigma / r0 - 1.0).abs() < 1e-9,
            "a = {a}: {} vs {r0}",
            c.min_relative_sigma
        );
        // the scaling is reported: column 2 (ad_f g = (-a cos x2, 0)) was divided by about a
        assert!(
            (c.col_scale[1] * c.row_scale[0] / a - 1.0).abs() < 1e-6,
            "a = {a}: {:?} {:?}",
            c.row_scale,
            c.col_scale
        );
        // the same run's relative degree agrees (L_g L_f h = a cos x2 = -det M)
        let rd = relative_degree(&sys, &s("x1"), Some(&region), tol()).unwrap();
        assert_eq!(rd.undefined_count, 0);
        // the located singular points do not depend on a either
        let located = &rep.det_scan.as_ref().unwrap().located;
        assert!(!located.is_empty() && located.iter().all(|z| near_pi2(z.x[1])));
    }
    // points on the singular set are still found after scaling, whatever a is
    for a in [1e-9, 1e12] {
        let on = Region::new(vec![(-1.0, 1.0), (-FRAC_PI_2, FRAC_PI_2)]).unwrap();
        let rep = check_linearizability(&khalil_bound(a), &on, tol()).unwrap();
        assert_eq!(rep.controllability.region.deficient_count, 10, "a = {a}");
    }
}

/// /tmp/review/k0.toml: Khalil with a = 0 (x1 is not controllable).
#[test]
fn degenerate_bound_parameter_is_decided_with_its_value() {
    let sys = khalil_bound(0.0);
    let region = Region::cube(2, -2.0, 2.0).unwrap();
    let rep = check_linearizability(&sys, &region, tol()).unwrap();
    assert_eq!(rep.verdict, Verdict::NotLinearizable);
    let c = &rep.controllability;
    assert!(!c.full_rank && c.det_zero_for_values);
    assert!(c.det_bound.as_ref().unwrap().is_exact_zero());
    // the formula keeps the parameter
    assert!(c.det.as_ref().unwrap().depends_on(&Symbol::new("a")));
    assert_eq!(c.region.generic_rank, 1);
    assert!(
        rep.reasons[0].contains("vanishes for the system's parameter values (a = 0)"),
        "{:?}",
        rep.reasons
    );
    // relative degree undefined: L_g L_f^k h vanishes for k = 0, 1 with a = 0
    assert!(matches!(
        relative_degree(&sys, &s("x1"), Some(&region), tol()),
        Err(brunovsky_lie::LieError::NoRelativeDegree { .. })
    ));
    assert!(
        !brunovsky_lie::check_linearizing_output(&sys, &s("x1"))
            .unwrap()
            .works
    );
    let d = Derivation::run(&sys, None, &region).unwrap();
    assert!(d.relative_degree.is_none() && d.tuple.is_none());
    assert!(d.search.found.is_empty());
    // a = 1 on the same region is still decided generically, with the symbolic formulas printed
    let d = Derivation::run(&khalil_bound(1.0), None, &region).unwrap();
    assert_eq!(d.relative_degree.as_ref().unwrap().r, 2);
    let fl = d.tuple.as_ref().unwrap();
    assert!(fl.beta.depends_on(&Symbol::new("a")), "{}", fl.beta);
}

#[test]
fn symbolic_parameter_condition_is_named() {
    let sys = common::khalil(None);
    let region = Region::new(vec![(-1.0, 1.0), (-1.0, 1.0)]).unwrap();
    let rep = check_linearizability(&sys, &region, tol()).unwrap();
    assert!(
        rep.reasons.iter().any(|r| r.contains("symbolic parameters (a)")),
        "{:?}",
        rep.reasons
    );
}

/// /tmp/review/p1x.toml: f = (x2, x1), g = (0, 1/x1): g has a pole on x1 = 0.
#[test]
fn pole_of_g_inside_the_box_is_named_not_called_linearizable() {
    let sys = ControlAffine::new(
        "p1x",
        syms(&["x1", "x2"]),
        syms(&["u"]),
        vec![s("x2"), s("x1")],
        vec![vec![Expr::zero(), Expr::one() / s("x1")]],
        vec![s("x1")],
        BTreeMap::new(),
    )
    .unwrap();
    let region = Region::new(vec![(-1.1, 2.0), (-2.0, 2.0)]).unwrap();
    let rep = check_linearizability(&sys, &region, tol()).unwrap();
    assert_eq!(rep.verdict, Verdict::LinearizableAwayFromSingularSet);
    assert!(!rep.singular_set_excluded && rep.singular_set_found);
    let ds = rep.distribution_scan.as_ref().unwrap();
    assert!(!ds.located.is_empty() && ds.located.iter().all(|z| z.pole && z.x[0].abs() < 1e-12));
    // a pole is not reported as a rank drop
    assert!(rep.failing_points.is_empty());
    let rd = relative_degree(&sys, &s("x1"), Some(&region), tol()).unwrap();
    let ls = rd.leading_scan.as_ref().unwrap();
    assert!(!ls.located.is_empty() && ls.located.iter().all(|z| z.pole));
    // Khalil's zeros are not poles
    let k = check_linearizability(&khalil_bound(1.0), &Region::cube(2, -2.0, 2.0).unwrap(), tol()).unwrap();
    assert!(k.det_scan.unwrap().located.iter().all(|z| !z.pole));
}
