//! Properties of the RMRC laws over random configurations and targets
//! (proptest, fixed number of cases): each law satisfies its defining
//! equation to rounding, and the singular-value log is consistent.

use brunovsky_control::{RmrcController, RmrcMethod, RmrcOptions, singular_values_2x2};
use brunovsky_plants::TwoLinkArm;
use nalgebra::{Matrix2, Vector2};
use proptest::prelude::*;

fn ctrl(m: RmrcMethod, q0: Vector2<f64>, rd: Vector2<f64>, lambda: f64) -> RmrcController {
    let o = RmrcOptions {
        lambda,
        ..RmrcOptions::default()
    };
    RmrcController::new(&TwoLinkArm::default(), m, &q0, &rd, o).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, rng_seed: proptest::test_runner::RngSeed::Fixed(0x3a3c5eed), failure_persistence: None, ..ProptestConfig::default() })]

    /// q with |sin q2| >= 0.1 (away from singularities), a target inside the
    /// annulus 0.2 <= |rd| <= 1.9, lambda in [0.2, 3]. Relative tolerance
    /// 1e-10: rounding amplified by cond(J) <= ~40 in this region.
    #[test]
    fn laws_satisfy_their_equations(
        q1 in -3.1f64..3.1, q2 in 0.1f64..3.04, sign in prop::bool::ANY,
        rho in 0.2f64..1.9, phi in -3.1f64..3.1, lambda in 0.2f64..3.0, mu in 0.01f64..1.0,
    ) {
        let q = Vector2::new(q1, if sign { q2 } else { -q2 });
        let rd = Vector2::new(rho * phi.cos(), rho * phi.sin());
        let arm = TwoLinkArm::default();
        let e = rd - arm.fk(&q);
        let j = arm.jacobian(&q);
        let tol = 1e-10 * (1.0 + e.norm()) * lambda;

        // J^-1: J u = lambda e
        let u = ctrl(RmrcMethod::JacobianInverse, q, rd, lambda).rate(&q).unwrap();
        prop_assert!((j * u - e * lambda).norm() <= tol * 40.0);

        // J_d^-1 and J_d^T with J_d = J(q_d), fk(q_d) = rd
        let c = ctrl(RmrcMethod::ConstantJdInverse, q, rd, lambda);
        prop_assert!((arm.fk(&c.q_d()) - rd).norm() < 1e-12);
        let jd = c.j_d();
        let (smin_d, _) = singular_values_2x2(&jd);
        if smin_d > 1e-3 {
            let u = c.rate(&q).unwrap();
            prop_assert!((jd * u - e * lambda).norm() <= tol / smin_d);
        }
        let u = ctrl(RmrcMethod::ConstantJdTranspose, q, rd, lambda).rate(&q).unwrap();
        prop_assert!((u - jd.transpose() * e * lambda).norm() <= 1e-14 * (1.0 + u.norm()));

        // ESM: (J + J_d) u = 2 lambda e (slide), (J + J_d) u = lambda e / 2 (code)
        let s: Matrix2<f64> = j + jd;
        let (smin_s, _) = singular_values_2x2(&s);
        if smin_s > 1e-3 {
            let us = ctrl(RmrcMethod::EsmSlide, q, rd, lambda).rate(&q).unwrap();
            let uc = ctrl(RmrcMethod::EsmCode, q, rd, lambda).rate(&q).unwrap();
            prop_assert!((s * us - e * (2.0 * lambda)).norm() <= 4.0 * tol / smin_s);
            prop_assert!((s * uc - e * (0.5 * lambda)).norm() <= tol / smin_s);
        }

        // DLS normal equations: (J^T J + mu^2 I) u = lambda J^T e
        let u = ctrl(RmrcMethod::DampedLeastSquares { mu }, q, rd, lambda).rate(&q).unwrap();
        let lhs = (j.transpose() * j + Matrix2::identity() * (mu * mu)) * u;
        prop_assert!((lhs - j.transpose() * e * lambda).norm() <= tol * 10.0);
    }

    /// The closed-form 2x2 singular values agree with nalgebra's SVD.
    #[test]
    fn closed_form_singular_values(a in -3.0f64..3.0, b in -3.0f64..3.0, c in -3.0f64..3.0, d in -3.0f64..3.0) {
        let m = Matrix2::new(a, b, c, d);
        let (smin, smax) = singular_values_2x2(&m);
        let sv = m.singular_values();
        prop_assert!((smax - sv.max()).abs() <= 1e-13 * (1.0 + smax));
        prop_assert!((smin - sv.min()).abs() <= 1e-13 * (1.0 + smax));
    }
}
