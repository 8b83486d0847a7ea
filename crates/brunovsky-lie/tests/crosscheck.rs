//! Numeric cross-checks: brackets and Lie derivatives against central finite
//! differences of the numeric fields at random points (proptest).

mod common;

use std::collections::HashMap;

use brunovsky_lie::{ControlAffine, FeedbackLinearization, lie_bracket, lie_derivative, solve_closed_form};
use brunovsky_sym::{Expr, Symbol};
use proptest::prelude::*;

/// Displacement of the central differences along `w`: the step is `H / max(1, |w|)`, so the
/// points stay within `H` of `x` whatever the size of `w`. The truncation error is then
/// `H^2 |D^3 v| |w| / 6`, about 1e-10 of the result `|Dv| |w|` for these fields, and the
/// rounding error `eps |v| max(1, |w|) / H` at most ~1e-8; hence the 1e-6 tolerance. (With a
/// fixed step along `w` the displacement grew with `|w|` and a fixed seed found a point where
/// the truncation error reached 2e-6.)
const H: f64 = 1e-5;
const TOL: f64 = 1e-6;

fn eval_vec(v: &[Expr], states: &[Symbol], x: &[f64]) -> Vec<f64> {
    let b: HashMap<Symbol, f64> = states.iter().cloned().zip(x.iter().copied()).collect();
    v.iter().map(|e| e.eval(&b).unwrap()).collect()
}

/// (dv/dx) w by central differences along w.
fn fd_directional(v: &[Expr], w: &[f64], states: &[Symbol], x: &[f64]) -> Vec<f64> {
    let h = H / w.iter().fold(1.0f64, |m, b| m.max(b.abs()));
    let xp: Vec<f64> = x.iter().zip(w).map(|(a, b)| a + h * b).collect();
    let xm: Vec<f64> = x.iter().zip(w).map(|(a, b)| a - h * b).collect();
    let p = eval_vec(v, states, &xp);
    let m = eval_vec(v, states, &xm);
    p.iter().zip(&m).map(|(a, b)| (a - b) / (2.0 * h)).collect()
}

fn fd_bracket(f: &[Expr], g: &[Expr], states: &[Symbol], x: &[f64]) -> Vec<f64> {
    let fx = eval_vec(f, states, x);
    let gx = eval_vec(g, states, x);
    let dg_f = fd_directional(g, &fx, states, x);
    let df_g = fd_directional(f, &gx, states, x);
    dg_f.iter().zip(&df_g).map(|(a, b)| a - b).collect()
}

fn close(a: &[f64], b: &[f64]) -> Result<(), TestCaseError> {
    for (p, q) in a.iter().zip(b) {
        prop_assert!((p - q).abs() <= TOL * (1.0 + q.abs()), "{a:?} vs {b:?}");
    }
    Ok(())
}

fn systems() -> Vec<ControlAffine> {
    vec![
        common::flexible_joint(true),
        common::ball_and_beam().bind_params(),
        common::khalil(Some(1.5)).bind_params(),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, rng_seed: proptest::test_runner::RngSeed::Fixed(0x11ec0de), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn brackets_match_finite_differences(x in proptest::collection::vec(-2.0f64..2.0, 4), which in 0usize..3) {
        let sys = &systems()[which];
        let n = sys.n();
        let x = &x[..n];
        let ad1 = lie_bracket(sys.f(), &sys.g()[0], sys.states());
        close(&eval_vec(&ad1, sys.states(), x), &fd_bracket(sys.f(), &sys.g()[0], sys.states(), x))?;
        // second bracket: [f, ad_f g] against differences of the (symbolic, then evaluated) ad_f g
        let ad2 = lie_bracket(sys.f(), &ad1, sys.states());
        close(&eval_vec(&ad2, sys.states(), x), &fd_bracket(sys.f(), &ad1, sys.states(), x))?;
        // antisymmetry [g, f] = -[f, g]
        let rev = lie_bracket(&sys.g()[0], sys.f(), sys.states());
        let neg: Vec<f64> = eval_vec(&ad1, sys.states(), x).iter().map(|v| -v).collect();
        close(&eval_vec(&rev, sys.states(), x), &neg)?;
    }

    #[test]
    fn lie_derivatives_match_finite_differences(x in proptest::collection::vec(-2.0f64..2.0, 4), which in 0usize..3) {
        let sys = &systems()[which];
        let n = sys.n();
        let x = &x[..n];
        let xs: Vec<Expr> = sys.states().iter().map(Expr::symbol).collect();
        // h = x1 sin(x_n) + x_n^2 / 2
        let h = &xs[0] * xs[n - 1].sin() + xs[n - 1].powi(2) / Expr::int(2);
        let lf = lie_derivative(&h, sys.f(), sys.states());
        let fx = eval_vec(sys.f(), sys.states(), x);
        close(
            &eval_vec(std::slice::from_ref(&lf), sys.states(), x),
            &fd_directional(std::slice::from_ref(&h), &fx, sys.states(), x),
        )?;
        // L_f^2 h and L_g L_f h
        let lf2 = lie_derivative(&lf, sys.f(), sys.states());
        close(&eval_vec(&[lf2], sys.states(), x), &fd_directional(std::slice::from_ref(&lf), &fx, sys.states(), x))?;
        let gx = eval_vec(&sys.g()[0], sys.states(), x);
        let lglf = lie_derivative(&lf, &sys.g()[0], sys.states());
        close(&eval_vec(&[lglf], sys.states(), x), &fd_directional(&[lf], &gx, sys.states(), x))?;
    }

    #[test]
    fn flexible_joint_round_trip_and_linearized_dynamics(
        x in proptest::collection::vec(-3.0f64..3.0, 4),
        v in -5.0f64..5.0,
    ) {
        let sys = common::flexible_joint(true);
        let fl = FeedbackLinearization::new(&sys, &Expr::sym("x2")).unwrap();
        let ct = fl.compile().unwrap();
        let mut z = [0.0; 4];
        ct.t(&x, &mut z);
        let mut back = [0.0; 4];
        prop_assert!(ct.inverse_closed_form(&z, &mut back));
        close(&back, &x)?;
        // d/dt T(x(t)) under u = alpha + beta v equals (z2, z3, z4, v): finite difference in time
        let u = ct.control(&x, v);
        let fx = eval_vec(sys.f(), sys.states(), &x);
        let gx = eval_vec(&sys.g()[0], sys.states(), &x);
        let xdot: Vec<f64> = fx.iter().zip(&gx).map(|(f, g)| f + g * u).collect();
        let zdot = fd_directional(&fl.t, &xdot, sys.states(), &x);
        close(&zdot, &[z[1], z[2], z[3], v])?;
    }

    /// A triangular map with non-linear terms, z = (x2, x4 + sin x2, a x1 + b x2^2 + c x4,
    /// d x3 + cos x1): the closed form exists and T(T^-1(z)) = z.
    #[test]
    fn closed_form_inverse_of_triangular_maps(
        a in prop_oneof![-3i64..=-1, 1i64..=3],
        b in -2i64..=2,
        c in -2i64..=2,
        d in prop_oneof![-3i64..=-1, 1i64..=3],
        x in proptest::collection::vec(-1.5f64..1.5, 4),
    ) {
        let states: Vec<Symbol> = ["x1", "x2", "x3", "x4"].iter().map(|n| Symbol::new(n)).collect();
        let zs: Vec<Symbol> = ["z1", "z2", "z3", "z4"].iter().map(|n| Symbol::new(n)).collect();
        let v = |n: &str| Expr::sym(n);
        let t = vec![
            v("x2"),
            v("x4") + v("x2").sin(),
            Expr::int(a) * v("x1") + Expr::int(b) * v("x2").powi(2) + Expr::int(c) * v("x4"),
            Expr::int(d) * v("x3") + v("x1").cos(),
        ];
        let inv = solve_closed_form(&t, &zs, &states).expect("triangular maps invert in closed form");
        let z = eval_vec(&t, &states, &x);
        let back = eval_vec(&inv.x, &zs, &z);
        close(&back, &x)?;
        prop_assert_eq!(inv.steps.len(), 4);
    }
}
