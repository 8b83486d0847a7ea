//! MIMO feedback linearization of Spong's two-link flexible-joint arm
//! (`systems/flexible_two_link.toml`, 8 states, 2 inputs) and of the rigid two-link arm:
//! the verdict and indices, the tuple checked three ways (the normal form as a symbolic
//! identity, finite differences, the closed loop against the exact solution of the linear
//! chains), and the textbook decoupling matrix $A = M(q)^{-1} K J^{-1}$ (Spong 1987).

// matrix entries are compared by index (i, j), as in the formulas
#![allow(clippy::needless_range_loop)]

use std::path::PathBuf;

use brunovsky_control::{MimoClosedLoop, MimoFeedbackLinearizing};
use brunovsky_lie::{
    ControlAffine, MimoLinearization, RankTolerance, Region, Verdict, check_mimo_linearizability,
    search_mimo_outputs,
};
use brunovsky_ode::{DormandPrince45, Integrator};
use brunovsky_sym::{Expr, Symbol, parse};
use nalgebra::{DMatrix, DVector, SVector};

fn system(file: &str) -> ControlAffine {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../systems")
        .join(file);
    brunovsky_plants::load_system(&path).expect("shipped system file loads")
}

fn flexible() -> ControlAffine {
    system("flexible_two_link.toml")
}

/// The region of the file: [-2, 2]^8.
fn region() -> Region {
    Region::cube(8, -2.0, 2.0).unwrap().with_random(64, 7)
}

#[test]
fn flexible_two_link_is_input_state_linearizable_with_indices_4_4() {
    let sys = flexible();
    let rep = check_mimo_linearizability(&sys, &region(), RankTolerance::default()).unwrap();
    assert_eq!(rep.ranks, vec![2, 4, 6, 8], "{:?}", rep.reasons);
    assert_eq!(rep.indices, vec![4, 4]);
    assert_eq!(rep.verdict, Verdict::Linearizable, "{:?}", rep.reasons);
    // G_0, G_1, G_2 involutive (needed for i <= kappa_1 - 2 = 2), G_3 = R^8 not tested
    let inv: Vec<Option<bool>> = rep.distributions.iter().map(|d| d.involutive).collect();
    assert_eq!(inv, vec![Some(true), Some(true), Some(true), None]);
    assert!(!matches!(
        rep.generic_method,
        brunovsky_lie::Method::Sampled { .. }
    ));
    // the search finds the link angles first (the file's outputs)
    let search = search_mimo_outputs(&sys, &rep.indices, sys.outputs(), 200).unwrap();
    assert_eq!(
        search.found,
        Some(vec![Expr::sym("q1"), Expr::sym("q2")]),
        "{:?}",
        search.tried
    );
}

#[test]
fn the_search_also_finds_outputs_without_a_hint() {
    // without the file's outputs the first pair of states with indices (4, 4) and a nonsingular
    // A is (q1, q2): the motor angles have index 2, the rates 3 or 1
    let sys = flexible();
    let search = search_mimo_outputs(&sys, &[4, 4], &[], 200).unwrap();
    assert_eq!(search.found, Some(vec![Expr::sym("q1"), Expr::sym("q2")]));
    let motor = search
        .tried
        .iter()
        .find(|c| c.outputs == vec![Expr::sym("qm1"), Expr::sym("qm2")]);
    assert!(
        motor.is_none(),
        "the search stopped at (q1, q2), before the motor angles"
    );
}

/// Spong (1987): with the link angles as outputs, $y^{(4)} = b(x) + M(q)^{-1} K J^{-1} \tau$, so
/// the relative degrees are (4, 4) and $A = M^{-1} K J^{-1}$ exactly.
#[test]
fn decoupling_matrix_is_spongs_m_inverse_k_j_inverse() {
    let sys = flexible();
    let lin = MimoLinearization::new(&sys, sys.outputs()).unwrap();
    assert_eq!(lin.r, vec![4, 4]);
    assert!(lin.is_full_state());
    let p = |s: &str| parse(s).unwrap();
    let m11 = p("m1*lc1^2 + I1 + m2*(l1^2 + lc2^2 + 2*l1*lc2*cos(q2)) + I2");
    let m12 = p("m2*(lc2^2 + l1*lc2*cos(q2)) + I2");
    let m22 = p("m2*lc2^2 + I2");
    let det = m11.clone() * m22.clone() - m12.clone() * m12.clone();
    let minv = [
        [m22.clone() / det.clone(), -m12.clone() / det.clone()],
        [-m12.clone() / det.clone(), m11.clone() / det.clone()],
    ];
    let kj = [p("K1/J1"), p("K2/J2")];
    for i in 0..2 {
        for j in 0..2 {
            let want = minv[i][j].clone() * kj[j].clone();
            let z = (lin.a[i][j].clone() - want).is_zero();
            assert!(z.is_zero(), "A[{i}][{j}] = {}", lin.a[i][j]);
        }
    }
    // det A = K1 K2 / (J1 J2 det M): the singular set is empty for positive parameters
    assert!((lin.det.clone() - p("K1*K2/(J1*J2)") / det).is_zero().is_zero());
}

#[test]
fn normal_form_holds_as_an_identity() {
    // dT/dx (f + g A^-1 (v - b)) == A_c T + B_c v, entry by entry, parameters symbolic
    for file in ["flexible_two_link.toml", "two_link_arm.toml"] {
        let sys = system(file);
        let lin = MimoLinearization::new(&sys, sys.outputs()).unwrap();
        let check = lin.verify_normal_form(&sys).unwrap();
        assert_eq!(check.residuals.len(), lin.t.len());
        assert!(
            check.holds,
            "{file}: {:?}",
            check.residuals.iter().map(|c| c.zero).collect::<Vec<_>>()
        );
        assert!(
            !matches!(check.method, brunovsky_lie::Method::Sampled { .. }),
            "{file}"
        );
    }
}

#[test]
fn normal_form_check_fails_for_a_wrong_b() {
    let sys = flexible();
    let mut lin = MimoLinearization::new(&sys, sys.outputs()).unwrap();
    lin.b[1] = lin.b[1].clone() + Expr::sym("q1");
    let check = lin.verify_normal_form(&sys).unwrap();
    assert!(!check.holds);
    // only the last entry of the second chain is wrong
    let bad: Vec<usize> = (0..8).filter(|&k| !check.residuals[k].zero).collect();
    assert_eq!(bad, vec![7]);
}

/// Finite differences: $\frac{d}{dt} T(x(t))$ along $f + g u$ with the controller's $u$ against
/// $A_c T + B_c v$. Central differences of step $h$ have error $O(h^2 \|T'''\|)$; with
/// $h = 10^{-5}$ and $|z| \lesssim 10^3$ that is about $10^{-7}$ relative, far below the
/// $10^{-4}$ allowed, and far above rounding ($\epsilon |T| / h \approx 10^{-8}$).
#[test]
fn finite_differences_agree_with_the_chains() {
    let sys = flexible();
    let lin = MimoLinearization::new(&sys, sys.outputs()).unwrap();
    let mut ctrl =
        MimoFeedbackLinearizing::with_poles(&sys, &lin, &[vec![-1.0, -2.0, -3.0, -4.0], vec![-2.0; 4]])
            .unwrap();
    let mut plant = brunovsky_control::AffineDynamics::new(&sys).unwrap();
    let a_cl = ctrl.closed_loop_matrix();
    let mut seed = 0x9E37_79B9_7F4A_7C15u64;
    let mut uniform = |lo: f64, hi: f64| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
    };
    for _ in 0..20 {
        let x: Vec<f64> = (0..8).map(|_| uniform(-1.0, 1.0)).collect();
        let mut u = [0.0; 2];
        ctrl.control(&x, &mut u).unwrap();
        let mut dx = vec![0.0; 8];
        plant.eval(&x, &u, &mut dx);
        let h = 1e-5;
        let mut zp = [0.0; 8];
        let mut zm = [0.0; 8];
        let xp: Vec<f64> = x.iter().zip(&dx).map(|(a, d)| a + h * d).collect();
        let xm: Vec<f64> = x.iter().zip(&dx).map(|(a, d)| a - h * d).collect();
        ctrl.transform(&xp, &mut zp);
        ctrl.transform(&xm, &mut zm);
        let mut z = [0.0; 8];
        ctrl.transform(&x, &mut z);
        let want = &a_cl * DVector::from_column_slice(&z);
        let scale = want.amax().max(1.0);
        for k in 0..8 {
            let fd = (zp[k] - zm[k]) / (2.0 * h);
            assert!(
                (fd - want[k]).abs() < 1e-4 * scale,
                "x = {x:?}, k = {k}: {fd} vs {}",
                want[k]
            );
        }
    }
}

/// The closed loop under $u = A^{-1}(v - b)$, $v_i = k_i^\top z^{(i)}$, simulated in $x$ with
/// Dormand–Prince 5(4) at rtol = atol = 1e-12, against the exact solution
/// $z(t) = e^{(A_c + B_c K) t} T(x_0)$ of the two chains of four integrators.
///
/// Error model: each step commits a local error below the tolerance in the weighted norm,
/// $\|e\| \le 10^{-12}(1 + |x|)$; the loop is exponentially stable (slowest pole $-1$), so the
/// global error stays within about (steps) x (local error) $\approx 10^3 \cdot 10^{-12}$ in $x$,
/// and $T$ maps it with $\|\partial T/\partial x\| \lesssim 10^3$ (the $K/J = 200$ in $L_f^3 h$):
/// $\max_t |T(x(t)) - z(t)| \lesssim 10^{-6}$ absolute, i.e. below $10^{-8}$ relative to
/// $\max_t |z(t)|$ (which is about $4 \cdot 10^2$ here). Errors of independent steps add like a
/// random walk rather than coherently, $\sqrt{\text{steps}} \approx 50$ instead of $10^3$, which
/// puts the expected absolute deviation near $10^{-8}$ (measured: $2.1 \cdot 10^{-9}$). The test
/// asserts the 1e-8 target both relative and absolute, and that a 1 % wrong gain is visible far
/// above it.
#[test]
fn closed_loop_behaves_as_two_chains_of_four_integrators_to_1e8() {
    let sys = flexible();
    let lin = MimoLinearization::new(&sys, sys.outputs()).unwrap();
    let poles = vec![vec![-1.0, -2.0, -3.0, -4.0], vec![-2.0, -3.0, -4.0, -5.0]];
    let ctrl = MimoFeedbackLinearizing::with_poles(&sys, &lin, &poles).unwrap();
    let a_cl = ctrl.closed_loop_matrix();
    let mut lp = MimoClosedLoop::<8>::new(&sys, ctrl.clone()).unwrap();
    let x0 = SVector::<f64, 8>::from_column_slice(&[0.4, -0.3, 0.1, -0.2, 0.35, -0.25, 0.0, 0.1]);
    let times: Vec<f64> = (0..=50).map(|k| 0.1 * k as f64).collect();
    let sol = DormandPrince45::new(1e-12, 1e-12)
        .with_max_steps(1_000_000)
        .solve_at(&mut lp, &times, &x0)
        .unwrap();
    let mut c = ctrl.clone();
    let mut z0 = [0.0; 8];
    c.transform(x0.as_slice(), &mut z0);
    let z0 = DVector::from_column_slice(&z0);
    let mut worst = 0.0f64;
    let mut zmax = 0.0f64;
    let mut worst_wrong = 0.0f64;
    let mut a_wrong = a_cl.clone();
    a_wrong[(7, 4)] *= 1.01; // a 1 % change of one gain of chain 2
    for (t, x) in sol.t.iter().zip(&sol.y) {
        let mut z = [0.0; 8];
        c.transform(x.as_slice(), &mut z);
        let exact: DVector<f64> = (&a_cl * *t).exp() * &z0;
        let wrong: DVector<f64> = (&a_wrong * *t).exp() * &z0;
        for k in 0..8 {
            worst = worst.max((z[k] - exact[k]).abs());
            worst_wrong = worst_wrong.max((z[k] - wrong[k]).abs());
            zmax = zmax.max(exact[k].abs());
        }
    }
    let rel = worst / zmax;
    eprintln!(
        "max |T(x(t)) - e^(A t) z0| = {worst:e} (relative {rel:e}, max |z| = {zmax:e}); {} steps",
        sol.stats.steps
    );
    assert!(rel < 1e-8, "relative deviation {rel:e}");
    assert!(
        worst_wrong / zmax > 1e-6,
        "a wrong gain must show: {:e}",
        worst_wrong / zmax
    );
    // the chains are decoupled: z's second chain does not depend on the first's initial value
    assert!(a_cl.view((4, 0), (4, 4)).iter().all(|v| *v == 0.0));
    // the issue's target in absolute terms (measured 2.1e-9 at rtol = atol = 1e-12, 2794 steps)
    assert!(worst < 1e-8, "absolute deviation {worst:e}");
}

#[test]
fn controller_errors_name_the_chain() {
    let sys = flexible();
    let lin = MimoLinearization::new(&sys, sys.outputs()).unwrap();
    let e = MimoFeedbackLinearizing::with_poles(&sys, &lin, &[vec![-1.0; 4]]).unwrap_err();
    assert!(e.to_string().contains("one per chain"), "{e}");
    let e = MimoFeedbackLinearizing::with_poles(&sys, &lin, &[vec![-1.0; 4], vec![-1.0; 3]]).unwrap_err();
    assert!(e.to_string().contains('3'), "{e}");
    let e = MimoFeedbackLinearizing::new(&sys, &lin, &[vec![-1.0; 4], vec![f64::NAN; 4]]).unwrap_err();
    assert!(e.to_string().contains("chain 1"), "{e}");
}

#[test]
fn control_for_inverts_the_decoupling_matrix() {
    // A u = v - b at a point, checked against nalgebra's LU on the same numbers
    let sys = system("two_link_arm.toml");
    let lin = MimoLinearization::new(&sys, sys.outputs()).unwrap();
    let mut ctrl =
        MimoFeedbackLinearizing::with_poles(&sys, &lin, &[vec![-1.0, -2.0], vec![-1.0, -2.0]]).unwrap();
    let x = [0.3, 0.7, -0.2, 0.5];
    let v = [1.5, -0.5];
    let mut u = [0.0; 2];
    ctrl.control_for(&x, &v, &mut u).unwrap();
    let values: std::collections::HashMap<Symbol, f64> = sys
        .states()
        .iter()
        .cloned()
        .zip(x)
        .chain(sys.params().iter().map(|(p, v)| (p.clone(), v.unwrap())))
        .collect();
    let ev = |e: &Expr| e.eval(&values).unwrap();
    let a = DMatrix::from_fn(2, 2, |i, j| ev(&lin.a[i][j]));
    let b = DVector::from_fn(2, |i, _| ev(&lin.b[i]));
    let want = a.lu().solve(&(DVector::from_column_slice(&v) - b)).unwrap();
    assert!(
        (u[0] - want[0]).abs() < 1e-9 && (u[1] - want[1]).abs() < 1e-9,
        "{u:?} vs {want}"
    );
}

/// The CLI's test system `two_chains.toml` (x1'' = sin(x3) + u1, x3'' = x1^2/10 + u2, outputs
/// x1, x3; T = x, A = I), with u1 scaled by `gain1` (an expression in the states).
fn two_chains(gain1: &str) -> ControlAffine {
    let text = format!(
        r#"
name = "two chains"
states = ["x1", "x2", "x3", "x4"]
inputs = ["u1", "u2"]
output = ["x1", "x3"]
[dynamics]
f = ["x2", "sin(x3)", "x4", "x1^2/10"]
g = [["0", "{gain1}", "0", "0"], ["0", "0", "0", "1"]]
"#
    );
    brunovsky_plants::parse_system(&text, "two_chains.toml").unwrap()
}

/// Chain with poles p, q (distinct) from (y, y') = (a, b): y(t).
fn chain_solution(p: f64, q: f64, a: f64, b: f64, t: f64) -> f64 {
    // y = c1 e^{pt} + c2 e^{qt}, c1 + c2 = a, p c1 + q c2 = b
    let c1 = (b - q * a) / (p - q);
    let c2 = a - c1;
    c1 * (p * t).exp() + c2 * (q * t).exp()
}

#[test]
fn mimo_comparison_follows_the_closed_form_of_the_decoupled_chains() {
    let sys = two_chains("1");
    let lin = MimoLinearization::new(&sys, sys.outputs()).unwrap();
    let mut ctrl =
        MimoFeedbackLinearizing::with_poles(&sys, &lin, &[vec![-1.0, -2.0], vec![-1.0, -3.0]]).unwrap();
    let x0 = [1.0, 0.0, 0.5, 0.25];
    let times: Vec<f64> = (0..=20).map(|i| 0.1 * f64::from(i)).collect();
    let dp = DormandPrince45::new(1e-10, 1e-12);
    let cmp = brunovsky_control::compare_mimo_with_linear_model(&sys, &mut ctrl, &x0, &times, &dp).unwrap();
    assert_eq!(cmp.singular_crossing, None);
    assert_eq!(cmp.t.len(), times.len());
    // the loop is linear in x (T = x): each chain is its closed form; 1e-8 is ~100 x the
    // tolerances of the run
    for (t, x) in cmp.t.iter().zip(&cmp.x) {
        let want = [
            chain_solution(-1.0, -2.0, 1.0, 0.0, *t),
            chain_solution(-1.0, -3.0, 0.5, 0.25, *t),
        ];
        assert!((x[0] - want[0]).abs() < 1e-8, "x1({t}) = {} vs {}", x[0], want[0]);
        assert!((x[2] - want[1]).abs() < 1e-8, "x3({t}) = {} vs {}", x[2], want[1]);
    }
    assert!(cmp.max_deviation < 1e-8, "{}", cmp.max_deviation);
    assert!(cmp.max_deviation_exact < 1e-8, "{}", cmp.max_deviation_exact);
    // u = A^-1 (K z - b) at the start: u1 = -2 x1 - 3 x2 - sin(x3), u2 = -3 x3 - 4 x4 - x1^2/10
    let u0 = &cmp.u[0];
    assert!((u0[0] - (-2.0 - 0.5f64.sin())).abs() < 1e-14, "{u0}");
    assert!((u0[1] - (-1.5 - 1.0 - 0.1)).abs() < 1e-14, "{u0}");
}

#[test]
fn mimo_comparison_ends_before_the_trajectory_crosses_det_a_zero() {
    // det A = x3; x3 = 1.25 e^{-3t} - 0.75 e^{-t} (poles -1, -3 from x3 = 0.5, x3' = -3)
    // crosses zero at t* = ln(5/3)/2 = 0.2554, where u1 = (v1 - sin x3)/x3 is unbounded although
    // x3 u1 stays finite
    let sys = two_chains("x3");
    let lin = MimoLinearization::new(&sys, sys.outputs()).unwrap();
    let mut ctrl =
        MimoFeedbackLinearizing::with_poles(&sys, &lin, &[vec![-1.0, -2.0], vec![-1.0, -3.0]]).unwrap();
    assert_eq!(ctrl.decoupling_det(&[0.0, 0.0, -0.25, 0.0]), -0.25);
    assert_eq!(ctrl.decoupling_det(&[0.0, 0.0, 0.0, 0.0]), 0.0);
    let x0 = [1.0, 0.0, 0.5, -3.0];
    let times: Vec<f64> = (0..=100).map(|i| 0.01 * f64::from(i)).collect();
    let dp = DormandPrince45::new(1e-10, 1e-12);
    let cmp = brunovsky_control::compare_mimo_with_linear_model(&sys, &mut ctrl, &x0, &times, &dp).unwrap();
    let t_star = (5.0f64 / 3.0).ln() / 2.0;
    let (ta, tb) = cmp.singular_crossing.expect("the crossing of x3 = 0 is reported");
    assert!(ta < t_star && t_star < tb, "{ta} < {t_star} < {tb}");
    assert!((tb - ta - 0.01).abs() < 1e-12);
    assert_eq!(cmp.t.last(), Some(&ta));
    assert_eq!(cmp.x.len(), cmp.t.len());
    assert_eq!(cmp.z_model.len(), cmp.t.len());
    assert_eq!(cmp.u.len(), cmp.t.len());
    // a start on the singular set is an error, not a run
    let e = brunovsky_control::compare_mimo_with_linear_model(
        &sys,
        &mut ctrl,
        &[1.0, 0.0, 0.0, 0.0],
        &times,
        &dp,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("singular"), "{e}");
    // and an input-output linearization (sum r_i < n) is refused
    let io = two_chains("1");
    let x2x4 = [Expr::symbol(&Symbol::new("x2")), Expr::symbol(&Symbol::new("x4"))];
    let lin = MimoLinearization::new(&io, &x2x4).unwrap();
    let mut ctrl = MimoFeedbackLinearizing::with_poles(&io, &lin, &[vec![-1.0], vec![-2.0]]).unwrap();
    let e = brunovsky_control::compare_mimo_with_linear_model(&io, &mut ctrl, &x0, &times, &dp)
        .unwrap_err()
        .to_string();
    assert!(e.contains("sum of the relative degrees"), "{e}");
}
