//! Singular Jacobians are named errors with the configuration and time, not
//! NaN trajectories; the damped and truncated laws pass through them.

use brunovsky_control::ControlError;
use brunovsky_control::{RmrcMethod, rmrc_run};
use brunovsky_ode::{DormandPrince45, colon};
use brunovsky_plants::TwoLinkArm;
use nalgebra::Vector2;

#[test]
fn singular_start_is_reported_at_t0() {
    let arm = TwoLinkArm::default();
    let tspan = colon(0.0, 0.1, 5.0).unwrap();
    // stretched out: q2 = 0, det J = 0
    let q0 = Vector2::new(0.3, 0.0);
    let rd = Vector2::new(0.5, 1.0);
    match rmrc_run(
        &arm,
        RmrcMethod::JacobianInverse,
        &q0,
        &rd,
        1.0,
        &tspan,
        &DormandPrince45::ode45(),
    ) {
        Err(ControlError::SingularJacobian {
            q,
            t,
            sigma_min,
            threshold,
            matrix,
        }) => {
            assert_eq!(t, 0.0);
            assert_eq!(q, [0.3, 0.0]);
            assert!(sigma_min < threshold);
            assert_eq!(matrix, "J(q)");
        }
        other => panic!("expected SingularJacobian, got {other:?}"),
    }
}

/// A target on the outer boundary (|r_d| = l1 + l2): J^-1 moves the tip on
/// the straight line to it, r - r_d ~ e^-t, so the elbow straightens,
/// q2 ~ e^-t/2, and sigma_min(J) ~ |sin q2| falls below the threshold
/// 1e-6 * l1 l2 / (l1 + l2) = 5e-7 after about 2 ln(1/5e-7) ~ 29 s: a named
/// error at that time, with q2 close to 0, not a NaN trajectory.
#[test]
fn approach_to_a_boundary_target_is_stopped_at_the_threshold() {
    let arm = TwoLinkArm::default();
    let tspan = colon(0.0, 0.1, 60.0).unwrap();
    let q0 = Vector2::new(0.4, 1.0);
    let rd = Vector2::new(2.0, 0.0);
    let res = rmrc_run(
        &arm,
        RmrcMethod::JacobianInverse,
        &q0,
        &rd,
        1.0,
        &tspan,
        &DormandPrince45::ode45(),
    );
    match res {
        Err(ControlError::SingularJacobian {
            q,
            t,
            sigma_min,
            threshold,
            matrix,
        }) => {
            assert_eq!(matrix, "J(q)");
            assert!((threshold - 5e-7).abs() < 1e-20);
            assert!(sigma_min < threshold);
            assert!(t > 20.0 && t < 40.0, "t = {t}");
            assert!(q.iter().all(|v| v.is_finite()) && q[1].abs() < 1e-5, "q = {q:?}");
        }
        other => panic!("expected SingularJacobian, got {other:?}"),
    }
}

#[test]
fn damped_and_truncated_laws_start_at_a_singularity() {
    let arm = TwoLinkArm::default();
    let tspan = colon(0.0, 0.1, 20.0).unwrap();
    let q0 = Vector2::new(0.3, 0.0);
    let rd = Vector2::new(0.5, 1.0);
    for m in [
        RmrcMethod::DampedLeastSquares { mu: 0.1 },
        RmrcMethod::SvdThreshold { sigma_min: 1e-3 },
    ] {
        let r = rmrc_run(&arm, m, &q0, &rd, 1.0, &tspan, &DormandPrince45::ode45()).unwrap();
        assert!(r.q.iter().all(|q| q.iter().all(|v| v.is_finite())));
        assert!(r.log[0].sigma_min < 1e-12, "{}: starts singular", m.label());
        assert!(
            r.final_error < 1e-3,
            "{}: final error {}",
            m.label(),
            r.final_error
        );
    }
}

#[test]
fn unreachable_target_is_the_plants_error() {
    let arm = TwoLinkArm::default();
    let tspan = colon(0.0, 0.1, 1.0).unwrap();
    let r = rmrc_run(
        &arm,
        RmrcMethod::JacobianInverse,
        &Vector2::new(0.0, 1.0),
        &Vector2::new(2.5, 0.0),
        1.0,
        &tspan,
        &DormandPrince45::ode45(),
    );
    assert!(
        matches!(
            r,
            Err(ControlError::Plant(
                brunovsky_plants::PlantError::Unreachable { .. }
            ))
        ),
        "{r:?}"
    );
}
