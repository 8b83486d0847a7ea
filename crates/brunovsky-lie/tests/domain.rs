//! Domain conditions (`check_domain`) and their place in the verdicts: a model undefined
//! everywhere or on the whole box is an error, one undefined on part of the box is never
//! `Linearizable`, and one defined on the box is certified so.

use brunovsky_lie::{
    ControlAffine, DomainKind, DomainStatus, LieError, RankTolerance, Region, Verdict, check_domain,
    check_linearizability, check_mimo_linearizability,
};
use brunovsky_sym::{Symbol, parse};

fn sys(f: &[&str], g: &[&[&str]], params: &[(&str, Option<f64>)]) -> ControlAffine {
    let n = f.len();
    let states: Vec<Symbol> = (1..=n).map(|i| Symbol::new(&format!("x{i}"))).collect();
    let inputs: Vec<Symbol> = (1..=g.len()).map(|j| Symbol::new(&format!("u{j}"))).collect();
    let f = f.iter().map(|e| parse(e).unwrap()).collect();
    let g = g
        .iter()
        .map(|c| c.iter().map(|e| parse(e).unwrap()).collect())
        .collect();
    let params = params.iter().map(|(p, v)| (Symbol::new(p), *v)).collect();
    ControlAffine::new("t", states, inputs, f, g, vec![], params).unwrap()
}

#[test]
fn zero_denominator_for_the_parameter_values_is_undefined_everywhere() {
    let s = sys(
        &["x2", "x3", "x1^2*x3/L"],
        &[&["0", "0", "1"]],
        &[("L", Some(0.0))],
    );
    let r = Region::cube(3, -2.0, 2.0).unwrap();
    let e = check_domain(&s, &r).unwrap_err();
    assert!(
        matches!(&e, LieError::UndefinedModel { entry, detail, .. } if entry == "f[3] (x3')" && detail.contains("with L = 0 that is 0")),
        "{e:?}"
    );
    // the verdict itself refuses: no "linearizable away from the singular set" for it
    assert!(matches!(
        check_linearizability(&s, &r, RankTolerance::default()),
        Err(LieError::UndefinedModel { .. })
    ));
    // with L = 1 the same model is defined everywhere, decided exactly
    let s1 = sys(
        &["x2", "x3", "x1^2*x3/L"],
        &[&["0", "0", "1"]],
        &[("L", Some(1.0))],
    );
    let d = check_domain(&s1, &r).unwrap();
    assert!(d.holds_on_box());
    assert_eq!(d.conditions.len(), 1);
    assert_eq!(d.conditions[0].kind, DomainKind::Denominator);
    assert!(matches!(d.conditions[0].status, DomainStatus::Holds { .. }));
    // symbolic L: a condition on the parameters, stated
    let sl = sys(&["x2", "x3", "x1^2*x3/L"], &[&["0", "0", "1"]], &[("L", None)]);
    let d = check_domain(&sl, &r).unwrap();
    assert_eq!(d.conditions[0].status, DomainStatus::OnParameters);
    assert!(d.summary_lines()[0].contains("L != 0"));
}

#[test]
fn several_inputs_undefined_everywhere() {
    let s = sys(&["0", "0"], &[&["1", "0"], &["0", "1/m"]], &[("m", Some(0.0))]);
    let r = Region::cube(2, -1.0, 1.0).unwrap();
    assert!(matches!(
        check_mimo_linearizability(&s, &r, RankTolerance::default()),
        Err(LieError::UndefinedModel { entry, .. }) if entry == "g_2[2]"
    ));
}

#[test]
fn fractional_power_restricts_the_verdict() {
    let s = sys(&["x2 + x1^2.5", "0"], &[&["0", "1"]], &[]);
    // half of [-2, 2]^2 has x1 < 0: not linearizable on the box, the violating points named
    let r = Region::cube(2, -2.0, 2.0).unwrap();
    let rep = check_linearizability(&s, &r, RankTolerance::default()).unwrap();
    assert_eq!(rep.verdict, Verdict::LinearizableAwayFromSingularSet);
    assert!(!rep.singular_set_excluded && rep.singular_set_found);
    assert!(!rep.method.is_exact());
    let c = &rep.domain.conditions[0];
    assert_eq!(c.requirement(), "x1 > 0");
    match &c.status {
        DomainStatus::Fails { points, count, of } => {
            assert!(points.iter().all(|p| p[0] <= 0.0));
            assert!(*count > 0 && count < of);
        }
        other => panic!("{other:?}"),
    }
    assert!(
        rep.failing_points
            .iter()
            .any(|p| p.x[0] <= 0.0 && p.reason == brunovsky_lie::FailReason::Undefined)
    );
    // on x1 in [0.5, 2] it is certified defined, and linearizable on the whole box
    let r = Region::new(vec![(0.5, 2.0), (-2.0, 2.0)]).unwrap();
    let rep = check_linearizability(&s, &r, RankTolerance::default()).unwrap();
    assert_eq!(rep.verdict, Verdict::Linearizable);
    assert_eq!(rep.method.label(), "certified");
    // on x1 in [-2, -0.5] it is undefined on the whole box
    let r = Region::new(vec![(-2.0, -0.5), (-2.0, 2.0)]).unwrap();
    assert!(matches!(
        check_linearizability(&s, &r, RankTolerance::default()),
        Err(LieError::UndefinedOnRegion { .. })
    ));
}

#[test]
fn sqrt_ln_tan_abs_have_domains() {
    let r = Region::cube(2, -1.0, 1.0).unwrap();
    let cases: [(&str, DomainKind, &str); 4] = [
        (
            "sqrt(x1 + 3)",
            DomainKind::FractionalPower {
                exponent: "1/2".into(),
            },
            "x1 + 3 > 0",
        ),
        ("ln(x1 + 2)", DomainKind::Logarithm, "x1 + 2 > 0"),
        ("tan(x1)", DomainKind::TangentPole, "cos(x1) != 0"),
        ("abs(x1 - 5)", DomainKind::AbsoluteValue, "x1 - 5 != 0"),
    ];
    for (term, kind, req) in cases {
        let s = sys(&[&format!("x2 + {term}"), "0"], &[&["0", "1"]], &[]);
        let d = check_domain(&s, &r).unwrap();
        assert_eq!(d.conditions.len(), 1, "{term}");
        assert_eq!(d.conditions[0].kind, kind, "{term}");
        assert_eq!(d.conditions[0].requirement(), req, "{term}");
        assert!(d.holds_on_box(), "{term}: {:?}", d.conditions[0].status);
        let rep = check_linearizability(&s, &r, RankTolerance::default()).unwrap();
        assert_eq!(rep.verdict, Verdict::Linearizable, "{term}");
    }
    // each of them violated inside the box: never Linearizable
    for term in ["sqrt(x1)", "ln(x1 + 0.5)", "tan(2*x1)", "abs(x1)"] {
        let s = sys(&[&format!("x2 + {term}"), "0"], &[&["0", "1"]], &[]);
        let d = check_domain(&s, &r).unwrap();
        assert!(!d.holds_on_box(), "{term}");
        let rep = check_linearizability(&s, &r, RankTolerance::default()).unwrap();
        assert_ne!(rep.verdict, Verdict::Linearizable, "{term}");
    }
}

#[test]
fn a_state_dependent_denominator_certified_nonzero() {
    // 1/(2 + cos x1) is defined everywhere: certified on the box, verdict unchanged
    let s = sys(&["x2", "1/(2 + cos(x1))"], &[&["0", "1"]], &[]);
    let r = Region::cube(2, -3.0, 3.0).unwrap();
    let d = check_domain(&s, &r).unwrap();
    assert!(d.holds_on_box());
    assert!(matches!(
        d.conditions[0].status,
        DomainStatus::Holds {
            method: brunovsky_lie::Method::Certified { .. }
        }
    ));
}
