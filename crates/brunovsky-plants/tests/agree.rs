//! One model, two scalar types: the plants evaluated with `S = Expr` (symbols
//! for the parameters and the state, then bound) give the `f64` plants'
//! numbers, at random parameters and states; and so does each plant's
//! `control_affine()`.
//!
//! Tolerance: the symbolic path evaluates a canonicalized formula (sums and
//! products reordered, constants folded), the numeric path the code as
//! written; both are a few dozen well-conditioned flops, so they agree to a
//! few ulps times the terms' magnitude: `1e-12 * (1 + |a| + |b|)`.

mod common;

use brunovsky_plants::{
    ControlAffinePlant, FlexibleJoint, FlexibleJointParams, Pendulum, PendulumParams, Quadratic, TwoLinkArm,
    TwoLinkParams,
};
use brunovsky_sym::Expr;
use common::{assert_close, bind, eval, eval_system};
use nalgebra::{SVector, Vector2};
use proptest::prelude::*;

const RTOL: f64 = 1e-12;

/// Evaluates the symbolic plant's `f` and `G` at `x` with the parameter bindings.
fn symbolic_fg<P, const N: usize, const M: usize>(
    plant: &P,
    names: &[&'static str],
    params: &[(&'static str, f64)],
    x: &SVector<f64, N>,
) -> (Vec<f64>, Vec<f64>)
where
    P: ControlAffinePlant<Expr, N, M>,
{
    let xs = SVector::<Expr, N>::from_iterator(names.iter().map(|n| Expr::sym(n)));
    let mut b: Vec<(&str, f64)> = params.to_vec();
    b.extend(names.iter().zip(x.iter()).map(|(n, v)| (*n, *v)));
    let b = bind(&b);
    let f = plant.drift(&xs).iter().map(|e| eval(e, &b)).collect();
    let g = plant.input_matrix(&xs).iter().map(|e| eval(e, &b)).collect();
    (f, g)
}

fn pos() -> impl Strategy<Value = f64> {
    0.1..5.0f64
}
fn nonneg() -> impl Strategy<Value = f64> {
    0.0..2.0f64
}

prop_compose! {
    fn flex_params()(j1 in pos(), j2 in pos(), f1 in nonneg(), f2 in nonneg(), k in pos(), n in pos(),
                     m in pos(), g in 0.0..10.0f64, d in nonneg()) -> FlexibleJointParams {
        FlexibleJointParams { j1, j2, f1, f2, k, n, m, g, d }
    }
}

prop_compose! {
    fn arm_params()(l1 in pos(), l2 in pos(), m1 in pos(), m2 in pos(), lc1 in nonneg(), lc2 in nonneg(),
                    i1 in pos(), i2 in pos(), d1 in nonneg(), d2 in nonneg(), g in 0.0..10.0f64) -> TwoLinkParams {
        TwoLinkParams { l1, l2, m1, m2, lc1, lc2, i1, i2, d1, d2, g }
    }
}

fn state<const N: usize>() -> impl Strategy<Value = SVector<f64, N>> {
    proptest::array::uniform::<_, N>(-4.0..4.0f64).prop_map(SVector::<f64, N>::from)
}

proptest! {
    #![proptest_config(common::config(48))]

    #[test]
    fn flexible_joint_symbolic_equals_numeric(p in flex_params(), x in state::<4>(), u in -5.0..5.0f64) {
        let num = FlexibleJoint::new(p.clone()).unwrap();
        let sym = FlexibleJoint::symbolic();
        let (f, g) = symbolic_fg(&sym, &FlexibleJoint::<f64>::STATES, &p.to_named(), &x);
        assert_close(&f, num.drift(&x).as_slice(), RTOL, "f");
        assert_close(&g, num.input_matrix(&x).as_slice(), RTOL, "g");
        // control_affine() of the numeric plant: same numbers
        let (fa, ga) = eval_system(&num.control_affine(), x.as_slice());
        assert_close(&fa, num.drift(&x).as_slice(), RTOL, "control_affine f");
        assert_close(&ga[0], num.input_matrix(&x).as_slice(), RTOL, "control_affine g");
        let xdot = num.xdot(&x, u);
        let expect: Vec<f64> = (0..4).map(|i| fa[i] + ga[0][i] * u).collect();
        assert_close(xdot.as_slice(), &expect, RTOL, "xdot");
    }

    #[test]
    fn pendulum_symbolic_equals_numeric(m in pos(), l in pos(), g in 0.0..10.0f64, b in nonneg(),
                                        x in state::<2>()) {
        let p = PendulumParams { m, l, g, b };
        let num = Pendulum::new(p.clone()).unwrap();
        let (f, gg) = symbolic_fg(&Pendulum::symbolic(), &Pendulum::<f64>::STATES, &p.to_named(), &x);
        assert_close(&f, num.drift(&x).as_slice(), RTOL, "f");
        assert_close(&gg, num.input_matrix(&x).as_slice(), RTOL, "g");
        let (fa, ga) = eval_system(&num.control_affine(), x.as_slice());
        assert_close(&fa, &f, RTOL, "control_affine f");
        assert_close(&ga[0], &gg, RTOL, "control_affine g");
    }

    #[test]
    fn quadratic_symbolic_equals_numeric(a in -3.0..3.0f64, x in -4.0..4.0f64, u in -2.0..2.0f64) {
        let num = Quadratic::new(a).unwrap();
        let xv = SVector::<f64, 1>::new(x);
        let (f, g) = symbolic_fg(&Quadratic::symbolic(), &["x"], &[("a", a)], &xv);
        assert_close(&f, &[num.xdot(x, 0.0)], RTOL, "f");
        assert_close(&g, &[1.0], RTOL, "g");
        assert_close(&[num.xdot(x, u)], &[a * x * x + u], RTOL, "xdot");
        let (fa, _) = eval_system(&num.control_affine(), &[x]);
        assert_close(&fa, &f, RTOL, "control_affine f");
    }

    #[test]
    fn two_link_symbolic_equals_numeric(p in arm_params(), x in state::<4>(),
                                        tau in proptest::array::uniform2(-5.0..5.0f64)) {
        let num = TwoLinkArm::new(p.clone()).unwrap();
        let (f, g) = symbolic_fg(&TwoLinkArm::symbolic(), &TwoLinkArm::<f64>::STATES, &p.to_named(), &x);
        assert_close(&f, num.drift(&x).as_slice(), RTOL, "f");
        assert_close(&g, num.input_matrix(&x).as_slice(), RTOL, "G");
        let (fa, ga) = eval_system(&num.control_affine(), x.as_slice());
        assert_close(&fa, &f, RTOL, "control_affine f");
        assert_close(&ga.concat(), &g, RTOL, "control_affine G");
        let tau = Vector2::from(tau);
        let xdot = num.xdot(&x, &tau);
        let affine = num.drift(&x) + num.input_matrix(&x) * tau;
        assert_close(xdot.as_slice(), affine.as_slice(), RTOL, "forward dynamics vs f + G tau");
    }

    #[test]
    fn two_link_kinematics_symbolic_equals_numeric(l1 in pos(), l2 in pos(), q in state::<2>()) {
        let num = TwoLinkArm::with_lengths(l1, l2).unwrap();
        let sym = TwoLinkArm::symbolic();
        let qs = Vector2::new(Expr::sym("q1"), Expr::sym("q2"));
        let b = bind(&[("l1", l1), ("l2", l2), ("q1", q[0]), ("q2", q[1])]);
        let r: Vec<f64> = sym.fk(&qs).iter().map(|e| eval(e, &b)).collect();
        let j: Vec<f64> = sym.jacobian(&qs).iter().map(|e| eval(e, &b)).collect();
        let q = Vector2::new(q[0], q[1]);
        assert_close(&r, num.fk(&q).as_slice(), RTOL, "fk");
        assert_close(&j, num.jacobian(&q).as_slice(), RTOL, "J");
        // the kinematic system's outputs are fk
        let ks = num.kinematic_control_affine();
        let kb = common::system_bindings(&ks, q.as_slice());
        let out: Vec<f64> = ks.outputs().iter().map(|e| eval(e, &kb)).collect();
        assert_close(&out, num.fk(&q).as_slice(), RTOL, "kinematic outputs");
    }
}

/// The symbolic Jacobian of fk (by `diff`) is the plant's `jacobian` formula.
#[test]
fn symbolic_jacobian_is_the_derivative_of_fk() {
    let arm = TwoLinkArm::symbolic();
    let qs = Vector2::new(Expr::sym("q1"), Expr::sym("q2"));
    let r = arm.fk(&qs);
    let j = arm.jacobian(&qs);
    let vars = [brunovsky_sym::Symbol::new("q1"), brunovsky_sym::Symbol::new("q2")];
    for i in 0..2 {
        for k in 0..2 {
            let d = r[i].diff(&vars[k]);
            let diff = d - j[(i, k)].clone();
            assert!(
                diff.is_zero().is_zero(),
                "J[{i}][{k}]: {} vs {}",
                r[i].diff(&vars[k]),
                j[(i, k)]
            );
        }
    }
}

/// The symbolic flexible joint prints the homework's g and the drift's shape.
#[test]
fn flexible_joint_symbolic_fields() {
    let sys = FlexibleJoint::symbolic().control_affine().unwrap();
    assert_eq!(sys.n(), 4);
    assert_eq!(sys.m(), 1);
    assert!(sys.params().values().all(Option::is_none));
    let names: Vec<&str> = sys.params().keys().map(|s| s.name()).collect();
    assert_eq!(names.len(), 9, "{names:?}");
    for p in FlexibleJointParams::<f64>::NAMES {
        assert!(names.contains(p), "{p} missing from {names:?}");
    }
    let expect_g = brunovsky_sym::parse("1/J1").unwrap();
    assert_eq!(sys.g()[0][2], expect_g);
    assert!(sys.g()[0][0].is_exact_zero() && sys.g()[0][1].is_exact_zero() && sys.g()[0][3].is_exact_zero());
    assert_eq!(sys.f()[0], Expr::sym("x3"));
    assert_eq!(sys.outputs(), vec![Expr::sym("x2")]);
}
