//! The symbolic model checked against the independent numeric RNEA and against the identities
//! of Lagrangian mechanics, at seeded random configurations of every shipped robot.
//!
//! Error model: the symbolic (Lagrange) and numeric (Newton–Euler) paths are different
//! algorithms with O(n^2) floating-point operations on quantities of the size of the entries, so
//! they agree to a few hundred ulps of the largest entry; the tolerance `1e-11 * (1 + scale)`
//! leaves a margin of ~100 while a wrong term (a missing inertia, a sign) is of the order of the
//! entries themselves.

// index loops mirror the matrix formulas
#![allow(clippy::needless_range_loop)]

use brunovsky_ode::{Dop853, Integrator};
use brunovsky_robot::{Model, Robot, aba, rnea};
use nalgebra::{DMatrix, DVector, SVector};

fn load(name: &str) -> Model {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../robots")
        .join(name);
    Model::new(Robot::load(p).unwrap()).unwrap()
}

mod common;
use common::Rng;

const ROBOTS: [&str; 5] = [
    "planar3r.toml",
    "puma560.toml",
    "panda.toml",
    "panda.urdf",
    "ur5.urdf",
];

fn max_abs(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0, |a, x| a.max(x.abs()))
}

#[test]
fn symbolic_dynamics_match_numeric_rnea() {
    for name in ROBOTS {
        let model = load(name);
        let (r, n) = (&model.robot, model.dof());
        let mut rng = Rng(17);
        let zero = vec![0.0; n];
        let mut ws = model.compiled.workspace();
        for _ in 0..5 {
            let q = rng.vec(n, -3.0, 3.0);
            let qd = rng.vec(n, -2.0, 2.0);
            let qdd = rng.vec(n, -2.0, 2.0);
            let e = model.evaluate(&q, &qd);
            let scale = 1.0 + max_abs(e.m.iter().copied()) + max_abs(e.g.iter().copied());
            let tol = 1e-11 * scale * (1.0 + max_abs(qd.iter().copied())).powi(2);
            for j in 0..n {
                let mut unit = zero.clone();
                unit[j] = 1.0;
                let col = rnea(r, &q, &zero, &unit, [0.0; 3]);
                for i in 0..n {
                    assert!(
                        (col[i] - e.m[(i, j)]).abs() < tol,
                        "{name}: M[{i},{j}] {} vs RNEA {}",
                        e.m[(i, j)],
                        col[i]
                    );
                }
            }
            let g = rnea(r, &q, &zero, &zero, r.gravity);
            let cqd_num = rnea(r, &q, &qd, &zero, [0.0; 3]);
            let cqd = &e.c * DVector::from_column_slice(&qd);
            let mut tau = vec![0.0; n];
            model.compiled.inverse_dynamics(&mut ws, &q, &qd, &qdd, &mut tau);
            let tau_num = rnea(r, &q, &qd, &qdd, r.gravity);
            for i in 0..n {
                assert!(
                    (g[i] - e.g[i]).abs() < tol,
                    "{name}: G[{i}] {} vs RNEA {}",
                    e.g[i],
                    g[i]
                );
                assert!(
                    (cqd_num[i] - cqd[i]).abs() < tol,
                    "{name}: (C qd)[{i}] {} vs RNEA {}",
                    cqd[i],
                    cqd_num[i]
                );
                assert!(
                    (tau_num[i] - tau[i]).abs() < tol,
                    "{name}: compiled tau[{i}] {} vs RNEA {}",
                    tau[i],
                    tau_num[i]
                );
            }
        }
    }
}

/// Forward dynamics three ways: the compiled articulated-body program, the numeric ABA, and
/// $M^{-1}(\tau - C\dot q - G)$ by Cholesky; and the compiled program inverts the compiled
/// inverse dynamics. Error model: $\ddot q$ carries the conditioning of $M$ (~1e3 for these
/// arms) times rounding, so `1e-10` relative to $1 + |\ddot q|$ leaves a margin of ~100.
#[test]
fn forward_dynamics_inverts_inverse_dynamics() {
    for name in ROBOTS {
        let model = load(name);
        let (r, n) = (&model.robot, model.dof());
        let mut rng = Rng(23);
        let mut ws = model.compiled.workspace();
        for _ in 0..5 {
            let q = rng.vec(n, -3.0, 3.0);
            let qd = rng.vec(n, -2.0, 2.0);
            let qdd = rng.vec(n, -2.0, 2.0);
            let mut tau = vec![0.0; n];
            model.compiled.inverse_dynamics(&mut ws, &q, &qd, &qdd, &mut tau);
            let mut back = vec![0.0; n];
            model.compiled.forward_dynamics(&mut ws, &q, &qd, &tau, &mut back);
            let num = aba(r, &q, &qd, &tau, r.gravity);
            let e = model.evaluate(&q, &qd);
            let rhs = DVector::from_column_slice(&tau) - &e.c * DVector::from_column_slice(&qd) - &e.g;
            let chol = e.m.clone().cholesky().unwrap().solve(&rhs);
            let tol = 1e-10 * (1.0 + max_abs(qdd.iter().copied()));
            for i in 0..n {
                for (what, got) in [
                    ("compiled ABA", back[i]),
                    ("numeric ABA", num[i]),
                    ("M^-1", chol[i]),
                ] {
                    assert!(
                        (got - qdd[i]).abs() < tol,
                        "{name}: {what} qdd[{i}] = {got} vs {} (tol {tol:e})",
                        qdd[i]
                    );
                }
            }
        }
    }
}

/// The separate `M` (CRBA), `C` and `G` (RNEA) programs equal the combined `(M, C, G)` program
/// (one base-frame pass): two recursions for M and G, so agreement to rounding (`1e-12` of the
/// entries' scale) checks both.
#[test]
fn separate_m_c_g_programs_equal_the_combined_one() {
    for name in ROBOTS {
        let model = load(name);
        let n = model.dof();
        let mut rng = Rng(31);
        let mut ws = model.compiled.workspace();
        let (mut m, mut c, mut g) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n), vec![0.0; n]);
        for _ in 0..5 {
            let q = rng.vec(n, -3.0, 3.0);
            let qd = rng.vec(n, -2.0, 2.0);
            let e = model.evaluate(&q, &qd);
            model.compiled.mass_matrix(&mut ws, &q, &mut m);
            model.compiled.coriolis(&mut ws, &q, &qd, &mut c);
            model.compiled.gravity(&mut ws, &q, &mut g);
            let scale = 1.0 + max_abs(e.m.iter().copied()) + max_abs(e.g.iter().copied());
            let tol = 1e-12 * scale * (1.0 + max_abs(qd.iter().copied())).powi(2);
            let dm = max_abs((&m - &e.m).iter().copied());
            let dc = max_abs((&c - &e.c).iter().copied());
            let dg = max_abs(g.iter().zip(e.g.iter()).map(|(a, b)| a - b));
            assert!(
                dm < tol && dc < tol && dg < tol,
                "{name}: M {dm:e}, C {dc:e}, G {dg:e} (tol {tol:e})"
            );
        }
    }
}

#[test]
fn mass_matrix_is_symmetric_positive_definite_and_mdot_minus_2c_is_skew() {
    for name in ROBOTS {
        let model = load(name);
        let n = model.dof();
        let mut rng = Rng(4);
        for _ in 0..5 {
            let q = rng.vec(n, -3.0, 3.0);
            let qd = rng.vec(n, -2.0, 2.0);
            let e = model.evaluate(&q, &qd);
            assert_eq!(e.m, e.m.transpose(), "{name}: M symmetric");
            assert!(
                e.m.clone().cholesky().is_some(),
                "{name}: M positive definite at {q:?}"
            );
            // Mdot = dM/dq . qd by a central difference along qd: truncation h^2 |M'''| |qd|^3 / 6,
            // rounding eps |M| / h; h = 1e-4 makes both ~1e-9 |M|.
            let h = 1e-4;
            let shifted = |s: f64| -> DMatrix<f64> {
                let qs: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + s * h * b).collect();
                model.evaluate(&qs, &qd).m
            };
            let mdot = (shifted(1.0) - shifted(-1.0)) / (2.0 * h);
            let nmat = &mdot - 2.0 * &e.c;
            let sym = &nmat + nmat.transpose();
            let scale = 1.0 + max_abs(mdot.iter().copied());
            let worst = max_abs(sym.iter().copied());
            assert!(
                worst < 1e-7 * scale,
                "{name}: M' - 2C not skew: |N + N^T| = {worst:e}"
            );
        }
    }
}

/// Forward dynamics of the Puma 560 with viscous friction (Coulomb friction zeroed: its
/// discontinuity at qd = 0 is not what this checks) under a smooth torque: the change of
/// kinetic plus potential energy equals the work of tau minus the friction work.
#[test]
fn energy_balance_in_simulation() {
    let mut model = load("puma560.toml");
    for j in &mut model.robot.joints {
        j.coulomb = [0.0, 0.0];
    }
    let model = model;
    let r = &model.robot;
    const N: usize = 6;
    let mut ws = model.compiled.workspace();
    let mut m = DMatrix::zeros(N, N);
    let mut c = DMatrix::zeros(N, N);
    let mut g = DVector::zeros(N);
    let torque = |t: f64| -> [f64; N] { std::array::from_fn(|k| 2.0 * (t + k as f64).sin()) };
    // state: q, qd, work of tau, friction work
    let mut rhs = |t: f64, y: &SVector<f64, 14>| -> SVector<f64, 14> {
        let q: Vec<f64> = y.as_slice()[..N].to_vec();
        let qd: Vec<f64> = y.as_slice()[N..2 * N].to_vec();
        model.compiled.dynamics(&mut ws, &q, &qd, &mut m, &mut c, &mut g);
        let tau = torque(t);
        let fr = r.friction(&qd);
        let qdv = DVector::from_column_slice(&qd);
        let rhs = DVector::from_fn(N, |i, _| tau[i] - fr[i]) - &c * &qdv - &g;
        let qdd = m.clone().cholesky().unwrap().solve(&rhs);
        let mut out = SVector::<f64, 14>::zeros();
        for i in 0..N {
            out[i] = qd[i];
            out[N + i] = qdd[i];
        }
        out[12] = (0..N).map(|i| tau[i] * qd[i]).sum::<f64>();
        out[13] = (0..N).map(|i| fr[i] * qd[i]).sum::<f64>();
        out
    };
    let energy = |y: &SVector<f64, 14>| -> f64 {
        let q: Vec<f64> = y.as_slice()[..N].to_vec();
        let qd = DVector::from_column_slice(&y.as_slice()[N..2 * N]);
        let e = model.evaluate(&q, &[0.0; N]);
        let kinetic = 0.5 * qd.dot(&(&e.m * &qd));
        let frames = r.fkine_all(&q);
        let potential: f64 = r
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| {
                let t = &frames[i];
                let pc =
                    t.fixed_view::<3, 3>(0, 0) * nalgebra::Vector3::from(j.com) + t.fixed_view::<3, 1>(0, 3);
                -j.mass * nalgebra::Vector3::from(r.gravity).dot(&pc)
            })
            .sum();
        kinetic + potential
    };
    let mut y0 = SVector::<f64, 14>::zeros();
    let q0 = [0.1, 0.7, 2.9, 0.2, 0.6, -0.3];
    for i in 0..N {
        y0[i] = q0[i];
        y0[N + i] = 0.3 * (i as f64 - 2.5);
    }
    let sol = Dop853::new(1e-11, 1e-12).solve(&mut rhs, 0.0, &y0, 1.0).unwrap();
    let (_, y1) = sol.last().unwrap();
    let (e0, e1) = (energy(&y0), energy(y1));
    let (work, friction) = (y1[12], y1[13]);
    let balance = (e1 - e0) - (work - friction);
    // integration error ~ rtol * (|E| + |W|) with rtol 1e-11, over ~1e2 steps
    let scale = e0.abs() + e1.abs() + work.abs() + friction.abs();
    assert!(
        friction > 0.0 && work.abs() > 1e-3,
        "the run must exercise both terms"
    );
    assert!(
        balance.abs() < 1e-7 * scale,
        "energy balance off by {balance:e} (scale {scale})"
    );
}
