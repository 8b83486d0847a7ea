//! The flexible-joint homework (Problem 1) end to end: the
//! flexible-joint arm with symbolic parameters and at the default numbers.
//! Each printed formula of the homework is checked against the derivation by
//! the zero test of the difference; snapshots hold the derivation as text and LaTeX.

#![allow(clippy::needless_range_loop)] // matrices are compared entry by entry

mod common;

use brunovsky_lie::{
    Derivation, FeedbackLinearization, Method, NewtonOptions, RankTolerance, Region, Verdict, ZeroCheck,
    check_linearizability, check_linearizing_output, lie_bracket, relative_degree,
    search_linearizing_outputs,
};
use brunovsky_sym::Expr;
use common::{flexible_joint, int, s};

fn zero(e: &Expr) -> bool {
    ZeroCheck::of(e).zero
}

fn same(a: &Expr, b: &Expr) -> bool {
    zero(&(a - b))
}

fn region() -> Region {
    // q1, q2 in [0, 2 pi), velocities in [-2, 2]
    let tau = std::f64::consts::TAU;
    Region::new(vec![(0.0, tau), (0.0, tau), (-2.0, 2.0), (-2.0, 2.0)])
        .unwrap()
        .with_grid(4)
        .with_random(32, 11)
}

/// The homework's eq. (4), rows of M.
fn homework_m() -> Vec<Vec<Expr>> {
    let (j1, j2, f1, f2, k, n) = (s("J1"), s("J2"), s("F1"), s("F2"), s("K"), s("N"));
    let c = &k / &(&j1 * &j2 * &n);
    vec![
        vec![
            int(0),
            -(int(1) / &j1),
            -(&f1 / j1.powi(2)),
            -(f1.powi(2) / j1.powi(3)) - &k / &(j1.powi(2) * n.powi(2)),
        ],
        vec![int(0), int(0), int(0), -c.clone()],
        vec![
            int(1) / &j1,
            &f1 / j1.powi(2),
            f1.powi(2) / j1.powi(3) + &k / &(j1.powi(2) * n.powi(2)),
            f1.powi(3) / j1.powi(4) + int(2) * &f1 * &k / &(j1.powi(3) * n.powi(2)),
        ],
        vec![
            int(0),
            int(0),
            c,
            &k * &(&f1 * &j2 + &f2 * &j1) / &(j1.powi(2) * j2.powi(2) * &n),
        ],
    ]
}

/// f4 = (-F2 x4 - K (x2 - x1/N) - m g d cos x2)/J2 = L_f^2 x2.
fn f4() -> Expr {
    (-(s("F2") * s("x4")) - s("K") * (s("x2") - s("x1") / s("N")) - s("m") * s("g") * s("d") * s("x2").cos())
        / s("J2")
}

fn f3() -> Expr {
    (-(s("F1") * s("x3")) - s("K") / s("N") * (s("x2") - s("x1") / s("N"))) / s("J1")
}

/// The homework's printed eq. (26) (G written as g).
fn homework_t() -> Vec<Expr> {
    let (x1, x2, x4, j2, f2, k, n, d, g, m) = (
        s("x1"),
        s("x2"),
        s("x4"),
        s("J2"),
        s("F2"),
        s("K"),
        s("N"),
        s("d"),
        s("g"),
        s("m"),
    );
    let inner = -(&f2 * &x4) / &j2 - &g * &d * &m * x2.cos() / &j2 - &k * &x2 / &j2 + &k * &x1 / &(&j2 * &n);
    vec![
        x2.clone(),
        &x4 + &inner,
        &f2 * &inner,
        -(&f2 * &inner) / &j2 + (&g * &d * &m * x2.sin() / &j2 - &k / &j2) * &x4 + &k * s("x3") / (&j2 * &n),
    ]
}

/// alpha derived by hand: with c = K/(J2 N), s2 = (-K + m g d sin x2)/J2, p = -F2/J2,
/// L_f^3 h = c x3 + s2 x4 + p f4 and
/// L_f^4 h = p c x3 + (m g d cos x2 / J2) x4^2 + p s2 x4 + c f3 + (s2 + p^2) f4,
/// alpha = -L_f^4 h / (c / J1).
fn hand_alpha() -> Expr {
    let c = s("K") / (s("J2") * s("N"));
    let s2 = (-s("K") + s("m") * s("g") * s("d") * s("x2").sin()) / s("J2");
    let p = -(s("F2") / s("J2"));
    let l4 = &p * &c * s("x3")
        + s("m") * s("g") * s("d") * s("x2").cos() / s("J2") * s("x4").powi(2)
        + &p * &s2 * s("x4")
        + &c * f3()
        + (&s2 + p.powi(2)) * f4();
    -(l4 / (c / s("J1")))
}

/// The homework's printed alpha, eqs. (19)-(23), with G = g.
fn homework_alpha() -> Expr {
    let (x1, x2, x3, x4) = (s("x1"), s("x2"), s("x3"), s("x4"));
    let (j1, j2, f1, f2, k, n, d, g, m) = (
        s("J1"),
        s("J2"),
        s("F1"),
        s("F2"),
        s("K"),
        s("N"),
        s("d"),
        s("g"),
        s("m"),
    );
    let gdm = &g * &d * &m;
    &f1 * &x3
        + f2.powi(3) * &j1 * &n * &x4 / (j2.powi(2) * &k)
        + f2.powi(2) * &gdm * &j1 * &n * x2.cos() / (j2.powi(2) * &k)
        + f2.powi(2) * &j1 * &n * &x2 / j2.powi(2)
        - f2.powi(2) * &j1 * &x1 / j2.powi(2)
        + int(2) * &f2 * &gdm * &j1 * &n * &x4 * x2.sin() / (&j2 * &k)
        - int(2) * &f2 * &j1 * &n * &x4 / &j2
        + &f2 * &j1 * &x3 / &j2
        + gdm.powi(2) * &j1 * &n * x2.sin() * x2.cos() / (&j2 * &k)
        - &gdm * &j1 * &n * x4.powi(2) * x2.cos() / &j2
        + &gdm * &j1 * &n * &x2 * x2.sin() / &j2
        - &gdm * &j1 * &n * x2.cos() / &j2
        - &gdm * &j1 * &x1 * x2.sin() / &j2
        - &j1 * &k * &n * &x2 / &j2
        + &j1 * &k * &x1 / &j2
        + &k * &x2 / &n
        - &k * &x1 / n.powi(2)
}

/// The homework's printed eq. (28).
fn homework_tinv() -> Vec<Expr> {
    let (z1, z2, z3, z4) = (s("z1"), s("z2"), s("z3"), s("z4"));
    let (j2, f2, k, n, d, g, m) = (s("J2"), s("F2"), s("K"), s("N"), s("d"), s("g"), s("m"));
    let gdm = &g * &d * &m;
    vec![
        &n * (&f2 * &z2 + &j2 * &z3 + &k * &z1 + &gdm * z1.cos()) / &k,
        z1.clone(),
        &n * (&f2 * &z3 + &j2 * &z4 + &k * &z2 - &gdm * &z2 * z1.sin()) / &k,
        z2.clone(),
    ]
}

#[test]
fn drift_eq_1_is_right_and_eq_2_has_k_for_g_in_the_gravity_term() {
    let sys = flexible_joint(false);
    assert!(same(&sys.f()[2], &f3()));
    assert!(same(&sys.f()[3], &f4()));
    // eq. (2), 4th row as printed: -F2 x4/J2 - K d m cos(x2)/J2 - K x2/J2 + K x1/(J2 N)
    let printed = -(s("F2") * s("x4")) / s("J2")
        - s("K") * s("d") * s("m") * s("x2").cos() / s("J2")
        - s("K") * s("x2") / s("J2")
        + s("K") * s("x1") / (s("J2") * s("N"));
    assert!(!same(&sys.f()[3], &printed));
    let fixed = -(s("F2") * s("x4")) / s("J2")
        - s("g") * s("d") * s("m") * s("x2").cos() / s("J2")
        - s("K") * s("x2") / s("J2")
        + s("K") * s("x1") / (s("J2") * s("N"));
    assert!(same(&sys.f()[3], &fixed));
    // eq. (2), 3rd row as printed
    let printed3 = -(s("F1") * s("x3")) / s("J1") - s("K") * s("x2") / (s("J1") * s("N"))
        + s("K") * s("x1") / (s("J1") * s("N").powi(2));
    assert!(same(&sys.f()[2], &printed3));
}

#[test]
fn eq_11_misprints_the_first_entry_of_ad3_g() {
    let sys = flexible_joint(false);
    let ad = brunovsky_lie::ad_chain(sys.f(), &sys.g()[0], 3, sys.states());
    let (j1, f1, k, n) = (s("J1"), s("F1"), s("K"), s("N"));
    let in_eq_4 = -(f1.powi(2) / j1.powi(3)) - &k / &(j1.powi(2) * n.powi(2));
    let in_eq_11 = -(f1.powi(3) / j1.powi(4)) - &k / &(j1.powi(2) * n.powi(2));
    assert!(same(&ad[3][0], &in_eq_4));
    assert!(!same(&ad[3][0], &in_eq_11));
}

#[test]
fn brackets_of_the_distribution_vanish_eqs_5_to_7() {
    let sys = flexible_joint(false);
    let ad = brunovsky_lie::ad_chain(sys.f(), &sys.g()[0], 3, sys.states());
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        let b = lie_bracket(&ad[i], &ad[j], sys.states());
        assert!(b.iter().all(zero), "[ad^{i} g, ad^{j} g] = {b:?}");
    }
    // ad_f^3 g depends on no state (eq. 4's claim that M is constant)
    for col in &ad {
        for e in col {
            assert!(
                sys.states().iter().all(|x| !e.depends_on(x)),
                "{e} depends on the state"
            );
        }
    }
}

#[test]
fn controllability_matrix_matches_eq_4_and_det_is_minus_k2_over_j1_4_j2_2_n2() {
    let sys = flexible_joint(false);
    let rep = check_linearizability(&sys, &region(), RankTolerance::default()).unwrap();
    let c = &rep.controllability;
    let hw = homework_m();
    for i in 0..4 {
        for j in 0..4 {
            assert!(
                same(&c.matrix[i][j], &hw[i][j]),
                "M[{i}][{j}] = {} vs homework {}",
                c.matrix[i][j],
                hw[i][j]
            );
        }
    }
    let det = c.det.clone().unwrap();
    let expected = -(s("K").powi(2) / (s("J1").powi(4) * s("J2").powi(2) * s("N").powi(2)));
    assert!(same(&det, &expected), "det M = {det}");
    assert!(!same(&det, &(-expected)), "the sign of det M is pinned");
    assert!(!c.det_depends_on_states);
    assert!(c.full_rank);
    assert_eq!(c.method, Method::Exact);
    assert_eq!(rep.involutivity.method, Method::Exact);
    assert!(rep.involutivity.involutive);
    assert_eq!(rep.verdict, Verdict::Linearizable);
    assert_eq!(rep.method, Method::Exact);
}

#[test]
fn lambda_x2_works_and_is_found_by_the_search_eqs_8_to_11() {
    let sys = flexible_joint(false);
    let chk = check_linearizing_output(&sys, &s("x2")).unwrap();
    assert!(chk.works);
    assert_eq!(chk.method, Method::Exact);
    // eq. (11): L_{ad^3 g} lambda = -K/(J1 J2 N)
    assert!(same(
        &chk.values[3].expr,
        &(-(s("K") / (s("J1") * s("J2") * s("N"))))
    ));
    let found = search_linearizing_outputs(&sys, 1).unwrap();
    let names: Vec<String> = found.found.iter().map(|c| c.lambda.to_string()).collect();
    assert!(names.contains(&"x2".to_string()), "{names:?}");
    // x1 does not work: L_{ad_f g} x1 = -1/J1 != 0
    assert!(!check_linearizing_output(&sys, &s("x1")).unwrap().works);
}

#[test]
fn relative_degree_is_4_with_leading_coefficient_eq_17() {
    let sys = flexible_joint(false);
    let rd = relative_degree(&sys, &s("x2"), Some(&region()), RankTolerance::default()).unwrap();
    assert_eq!(rd.r, 4);
    assert_eq!(rd.method, Method::Exact);
    assert!(same(&rd.leading, &(s("K") / (s("J1") * s("J2") * s("N")))));
    assert!(!rd.leading_depends_on_states);
    assert_eq!(rd.undefined_count, 0);
}

#[test]
fn tuple_against_the_homework() {
    let sys = flexible_joint(false);
    let fl = FeedbackLinearization::new(&sys, &s("x2")).unwrap();
    // T: z1 = x2, z2 = x4, z3 = f4, z4 = L_f^3 h
    assert!(same(&fl.t[0], &s("x2")));
    assert!(same(&fl.t[1], &s("x4")));
    assert!(same(&fl.t[2], &f4()));
    let hw = homework_t();
    assert!(same(&fl.t[0], &hw[0]));
    assert!(
        !same(&fl.t[1], &hw[1]),
        "eq. (26) z2 is printed as x4 + f4: it is not L_f h = x4"
    );
    assert!(
        !same(&fl.t[2], &hw[2]),
        "eq. (26) z3 is printed as F2 * f4: it is not L_f^2 h = f4"
    );
    assert!(same(&fl.t[3], &hw[3]), "eq. (26) z4 agrees with L_f^3 h");
    // beta, eq. (24)
    assert!(same(&fl.beta, &(s("J1") * s("J2") * s("N") / s("K"))));
    // alpha against the hand derivation, and against eqs. (19)-(23)
    assert!(same(&fl.alpha, &hand_alpha()), "alpha = {}", fl.alpha);
    assert!(
        !same(&fl.alpha, &homework_alpha()),
        "eqs. (19)-(23) as printed are not alpha"
    );
    // the one wrong term is the second of eq. (21): -G J1 N d m x4^2 cos(x2) / J2 must be / K
    let x4sq_cos = s("J1") * s("N") * s("d") * s("g") * s("m") * s("x4").powi(2) * s("x2").cos();
    let corrected = homework_alpha() + &x4sq_cos / s("J2") - &x4sq_cos / s("K");
    assert!(same(&fl.alpha, &corrected), "alpha = {}", fl.alpha);
    // T^-1, eq. (28)
    let inv = fl.inverse.as_ref().expect("closed form exists");
    let zmap: std::collections::HashMap<_, _> = inv
        .z
        .iter()
        .enumerate()
        .map(|(i, z)| (z.clone(), s(&format!("z{}", i + 1))))
        .collect();
    let hw_inv = homework_tinv();
    for i in 0..4 {
        assert!(
            same(&inv.x[i].subs(&zmap), &hw_inv[i]),
            "x{} = {} vs eq. (28) {}",
            i + 1,
            inv.x[i],
            hw_inv[i]
        );
    }
    // the normal form holds identically
    let nf = fl.verify_normal_form();
    assert!(nf.holds, "{nf:?}");
    assert_eq!(nf.method, Method::Exact);
}

#[test]
fn derivation_snapshots_symbolic() {
    let sys = flexible_joint(false);
    let d = Derivation::run(&sys, Some(&s("x2")), &region()).unwrap();
    assert!(d.round_trip.as_ref().unwrap().holds, "{:?}", d.round_trip);
    insta::assert_snapshot!("flexible_joint_symbolic_text", d.to_text());
}

#[test]
fn derivation_latex_snapshots() {
    let d = Derivation::run(&flexible_joint(false), Some(&s("x2")), &region()).unwrap();
    insta::assert_snapshot!("flexible_joint_symbolic_latex", d.to_latex());
    let d = Derivation::run(&flexible_joint(true), Some(&s("x2")), &region()).unwrap();
    insta::assert_snapshot!("flexible_joint_numbers_latex", d.to_latex());
}

#[test]
fn derivation_snapshots_default_numbers() {
    let sys = flexible_joint(true);
    let d = Derivation::run(&sys, None, &region()).unwrap();
    assert_eq!(d.output, Some(s("x2")));
    assert_eq!(d.linearizability.verdict, Verdict::Linearizable);
    let fl = d.tuple.as_ref().unwrap();
    // beta = J1 J2 N / K = 1 * 1 * 2 / 10
    assert_eq!(fl.beta.as_f64(), Some(0.2));
    // det M = -K^2 / (J1^4 J2^2 N^2) = -25
    assert_eq!(
        d.linearizability.controllability.det.as_ref().unwrap().as_f64(),
        Some(-25.0)
    );
    assert!(d.normal_form.as_ref().unwrap().holds);
    assert!(d.round_trip.as_ref().unwrap().holds);
    insta::assert_snapshot!("flexible_joint_numbers_text", d.to_text());
}

#[test]
fn compiled_tuple_matches_symbolic_and_inverts() {
    let sys = flexible_joint(true);
    let fl = FeedbackLinearization::new(&sys, &s("x2")).unwrap();
    let ct = fl.compile().unwrap();
    let x = [std::f64::consts::FRAC_PI_6, std::f64::consts::FRAC_PI_3, 1.0, 2.0];
    let bind: std::collections::HashMap<_, _> = sys.states().iter().cloned().zip(x).collect();
    let mut z = [0.0; 4];
    ct.t(&x, &mut z);
    for (i, e) in fl.t.iter().enumerate() {
        let want = e.eval(&bind).unwrap();
        assert!(
            (z[i] - want).abs() <= 1e-12 * (1.0 + want.abs()),
            "T{i}: {} vs {want}",
            z[i]
        );
    }
    let a = fl.alpha.eval(&bind).unwrap();
    assert!((ct.alpha(&x) - a).abs() <= 1e-12 * (1.0 + a.abs()));
    assert!((ct.beta(&x) - 0.2).abs() < 1e-15);
    let mut back = [0.0; 4];
    assert!(ct.inverse_closed_form(&z, &mut back));
    for i in 0..4 {
        assert!((back[i] - x[i]).abs() < 1e-12);
    }
    let sol = ct
        .inverse_newton(&z, &[0.0; 4], &NewtonOptions::default())
        .unwrap();
    for i in 0..4 {
        assert!((sol.x[i] - x[i]).abs() < 1e-9, "{:?}", sol);
    }
    let sol2 = fl
        .inverse_newton(&z, &[0.0; 4], &NewtonOptions::default())
        .unwrap();
    assert_eq!(sol.x.len(), sol2.x.len());
}

#[test]
fn compile_with_symbolic_parameters_is_a_typed_error() {
    let sys = flexible_joint(false);
    let fl = FeedbackLinearization::new(&sys, &s("x2")).unwrap();
    match fl.compile() {
        Err(brunovsky_lie::LieError::UnboundParameters { names, .. }) => {
            assert!(names.contains(&"K".to_string()))
        }
        other => panic!("expected UnboundParameters, got {other:?}"),
    }
    let values = common::FLEX_DEFAULTS
        .iter()
        .map(|(p, v)| (brunovsky_sym::Symbol::new(p), *v))
        .collect();
    assert!(fl.compile_with(&values).is_ok());
}

/// One line per printed claim of the homework: what it says, what the derivation gives, and
/// whether the zero test finds them equal. The snapshot is the table a reader holds next to the
/// homework; every verdict in it is computed, not written down.
#[test]
fn homework_comparison_table() {
    let sys = flexible_joint(false);
    let fl = FeedbackLinearization::new(&sys, &s("x2")).unwrap();
    let ad = brunovsky_lie::ad_chain(sys.f(), &sys.g()[0], 3, sys.states());
    let rep = check_linearizability(&sys, &region(), RankTolerance::default()).unwrap();
    let inv = fl.inverse.as_ref().unwrap();
    let zmap: std::collections::HashMap<_, _> = inv
        .z
        .iter()
        .enumerate()
        .map(|(i, z)| (z.clone(), s(&format!("z{}", i + 1))))
        .collect();
    let mut rows: Vec<(String, Expr, Expr)> = vec![];
    let printed2 = -(s("F2") * s("x4")) / s("J2")
        - s("K") * s("d") * s("m") * s("x2").cos() / s("J2")
        - s("K") * s("x2") / s("J2")
        + s("K") * s("x1") / (s("J2") * s("N"));
    rows.push(("(2) f4".into(), printed2, sys.f()[3].clone()));
    let hw = homework_m();
    for j in 0..4 {
        for i in 0..4 {
            rows.push((
                format!("(4) M[{}][{}]", i + 1, j + 1),
                hw[i][j].clone(),
                rep.controllability.matrix[i][j].clone(),
            ));
        }
    }
    let (j1, f1, k, n) = (s("J1"), s("F1"), s("K"), s("N"));
    rows.push((
        "(11) ad_f^3 g [1]".into(),
        -(f1.powi(3) / j1.powi(4)) - &k / &(j1.powi(2) * n.powi(2)),
        ad[3][0].clone(),
    ));
    rows.push((
        "(11) L_(ad_f^3 g) x2".into(),
        -(s("K") / (s("J1") * s("J2") * s("N"))),
        ad[3][1].clone(),
    ));
    for k in 0..3 {
        let eq = ["(8)", "(9)", "(10)"][k];
        rows.push((format!("{eq} L_(ad_f^{k} g) x2"), int(0), ad[k][1].clone()));
        let eq = ["(12)", "(13)", "(15)"][k];
        rows.push((
            format!("{eq} L_g L_f^{k} h"),
            int(0),
            fl.relative_degree.lg_lf[k].expr.clone(),
        ));
    }
    let printed15 = [
        s("K") / (s("J2") * s("N")),
        (-s("K") + s("d") * s("g") * s("m") * s("x2").sin()) / s("J2"),
        int(0),
        -(s("F2") / s("J2")),
    ];
    let grad = brunovsky_lie::jacobian_of(&[fl.t[2].clone()], sys.states());
    for (j, e) in printed15.into_iter().enumerate() {
        rows.push((format!("(15) d(L_f^2 h)/dx{}", j + 1), e, grad[0][j].clone()));
    }
    rows.push((
        "(17) L_g L_f^3 h".into(),
        s("K") / (s("J1") * s("J2") * s("N")),
        fl.lg_lf.clone(),
    ));
    rows.push(("(19)-(23) alpha".into(), homework_alpha(), fl.alpha.clone()));
    rows.push((
        "(24) beta".into(),
        s("J1") * s("J2") * s("N") / s("K"),
        fl.beta.clone(),
    ));
    for (i, e) in homework_t().into_iter().enumerate() {
        rows.push((format!("(26) z{}", i + 1), e, fl.t[i].clone()));
    }
    for (i, e) in homework_tinv().into_iter().enumerate() {
        rows.push((format!("(28) x{}", i + 1), e, inv.x[i].subs(&zmap)));
    }
    let mut out = String::new();
    let mut wrong = vec![];
    for (what, printed, ours) in &rows {
        let ok = same(printed, ours);
        if !ok {
            wrong.push(what.clone());
            out.push_str(&format!(
                "{what}: DIFFERS\n  printed: {printed}\n  derived: {ours}\n  derived - printed = {}\n",
                (ours - printed).expand()
            ));
        } else {
            out.push_str(&format!("{what}: agrees\n"));
        }
    }
    assert_eq!(
        wrong,
        vec![
            "(2) f4",
            "(11) ad_f^3 g [1]",
            "(19)-(23) alpha",
            "(26) z2",
            "(26) z3"
        ],
        "the claims that differ"
    );
    insta::assert_snapshot!("homework_comparison", out);
}
