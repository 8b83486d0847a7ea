//! The slides' RMRC table, row by row, in brunovsky-ode's ode45-compatible
//! mode (`tspan = 0:0.1:20`, `l1 = l2 = 1`, lambda = 1).
//!
//! Each row checks (a) the printed two-decimal pair, by rounding our sum the
//! way the slides print it, and, where the seeds' README gives them, (b) the
//! unrounded sums of an independent ode45 port to 1e-6 and (c) identical
//! step statistics (steps / failed / f-evals). The port's sums are quoted to
//! 6 decimals, so rounding alone allows 5e-7; 1e-6 is the seeds' README's
//! "agreement to about 1e-6 is what a faithful port reaches" (measured:
//! at most 5.0e-7, i.e. agreement to the quoted digits).

use brunovsky_control::slides::{EXAMPLES, port_reference, published};
use brunovsky_control::{RmrcMethod, RmrcRun, rmrc_run};
use brunovsky_ode::{DormandPrince45, colon};
use brunovsky_plants::TwoLinkArm;

fn run(example: usize, method: RmrcMethod) -> RmrcRun {
    let ex = EXAMPLES[example - 1];
    let tspan = colon(0.0, 0.1, 20.0).unwrap();
    rmrc_run(
        &TwoLinkArm::default(),
        method,
        &ex.q0,
        &ex.rd,
        1.0,
        &tspan,
        &DormandPrince45::ode45(),
    )
    .unwrap()
}

fn check_row(example: usize, method: RmrcMethod) {
    let r = run(example, method);
    assert_eq!(r.t.len(), 201);
    let printed = published(example, method).expect("a row of the slides' table");
    for (i, p) in printed.iter().enumerate() {
        let ours = format!("{:.2}", r.sum_abs_q[i]);
        let theirs = format!("{p:.2}");
        assert_eq!(
            ours,
            theirs,
            "example {example}, {}: sum|q{}| = {}",
            method.label(),
            i + 1,
            r.sum_abs_q[i]
        );
    }
    if let Some((sums, [steps, failed, fevals])) = port_reference(example, method) {
        for (i, s) in sums.iter().enumerate() {
            let d = (r.sum_abs_q[i] - s).abs();
            assert!(
                d < 1e-6,
                "example {example}, {}: sum|q{}| = {:.9}, port {s:.6} (diff {d:e})",
                method.label(),
                i + 1,
                r.sum_abs_q[i],
            );
        }
        assert_eq!(
            (r.stats.steps, r.stats.rejected, r.stats.rhs_evals),
            (steps, failed, fevals),
            "example {example}, {}: step statistics",
            method.label()
        );
    }
}

#[test]
fn example1_jacobian_inverse() {
    check_row(1, RmrcMethod::JacobianInverse);
}

#[test]
fn example1_constant_jd_inverse() {
    check_row(1, RmrcMethod::ConstantJdInverse);
}

#[test]
fn example1_constant_jd_transpose() {
    check_row(1, RmrcMethod::ConstantJdTranspose);
}

#[test]
fn example1_esm_code() {
    check_row(1, RmrcMethod::EsmCode);
}

#[test]
fn example2_jacobian_inverse() {
    check_row(2, RmrcMethod::JacobianInverse);
}

#[test]
fn example2_constant_jd_inverse() {
    check_row(2, RmrcMethod::ConstantJdInverse);
}

#[test]
fn example2_constant_jd_transpose() {
    check_row(2, RmrcMethod::ConstantJdTranspose);
}

#[test]
fn example2_esm_code() {
    check_row(2, RmrcMethod::EsmCode);
}

/// The example slides' form lambda ((J + J_d)/2)^-1 has four times the code's
/// gain and does NOT give the printed ESM sums: the printed numbers come from
/// the MATLAB code's `(K+Ja)\(rd-r)/2`.
#[test]
fn esm_slide_form_does_not_reproduce_the_printed_numbers() {
    for example in [1, 2] {
        let slide = run(example, RmrcMethod::EsmSlide);
        let printed = published(example, RmrcMethod::EsmCode).unwrap();
        assert!(
            (slide.sum_abs_q[1] - printed[1]).abs() > 1.0,
            "example {example}: the slide form gives {:?}",
            slide.sum_abs_q
        );
    }
}

/// Example 2 with ESM: q1 stays at 0 (sum |q1| = 0.00). On q1 = 0 the target
/// r_d = (1, 1) lies on the circle that the tip draws when only q2 moves
/// (centre (1, 0), radius l2 = 1), and q_d = (0, pi/2) is on the same branch.
/// The chord from r(q) to r_d is parallel to the mean of the circle's tangents
/// at its two ends (reflection symmetry about the chord's bisector), i.e. to
/// the second column of J(q) + J_d; the first rows then give
/// (J + J_d)^-1 (r_d - r) = (0, *) exactly: 2 du1 = 1 - sin^2 q2 - cos^2 q2 = 0.
/// So {q1 = 0} is invariant under ESM but not under J^-1 (the tangent at the
/// current point alone is not parallel to the chord).
#[test]
fn example2_esm_keeps_q1_at_zero() {
    let r = run(2, RmrcMethod::EsmCode);
    let max_q1 = r.q.iter().map(|q| q[0].abs()).fold(0.0, f64::max);
    assert!(max_q1 < 1e-12, "max |q1| = {max_q1:e}");
    let ji = run(2, RmrcMethod::JacobianInverse);
    assert!(ji.sum_abs_q[0] > 1.0);
    // Near q_d the code's ESM is u ~ (1/4) J_d^-1 e: rate 1/4, so after 20 s
    // the distance to q_d = (0, pi/2) has shrunk by about e^-5 = 6.7e-3.
    let d0 = (r.q[0] - r.q_d).norm();
    let d = (r.q_final - r.q_d).norm();
    assert!(
        d < 2.0 * (-5.0f64).exp() * d0 && d > 0.5 * (-5.0f64).exp() * d0,
        "d0 = {d0}, d(20) = {d}"
    );
}

/// The final errors and the logged Lyapunov function decrease for J^-1 on
/// example 1 (V' = -2 lambda V along the exact solution).
#[test]
fn jacobian_inverse_log_decays_like_exp_minus_2t() {
    let r = run(1, RmrcMethod::JacobianInverse);
    let v0 = r.log[0].v;
    // V(0) = |(0,1) - (1,1)|^2 = 1 ; V(t) = e^{-2t}, ode45 at rtol 1e-3
    assert!((v0 - 1.0).abs() < 1e-12);
    for (t, s) in r.t.iter().zip(&r.log).step_by(20).take(5) {
        let want = (-2.0 * t).exp();
        assert!(
            (s.v - want).abs() < 2e-3 * want.max(1e-3),
            "t = {t}: V = {}, e^-2t = {want}",
            s.v
        );
    }
    assert!(r.final_error < 1e-6);
    assert!(r.min_sigma() > 0.4 && r.log.iter().all(|s| s.condition >= 1.0));
}

/// "RMRC yields a straight line trajectory": with J^-1 the tip obeys
/// r' = lambda (r_d - r) exactly, so r(t) = r_d + e^(-lambda t) (r_0 - r_d).
/// At rtol 1e-10 the integrated tip stays on it to 1e-8 (lambda = 2 here).
#[test]
fn jacobian_inverse_tip_moves_on_the_straight_line() {
    let arm = TwoLinkArm::default();
    let ex = EXAMPLES[0];
    let tspan = colon(0.0, 0.1, 5.0).unwrap();
    let lambda = 2.0;
    let solver = DormandPrince45::new(1e-10, 1e-12);
    let r = rmrc_run(
        &arm,
        RmrcMethod::JacobianInverse,
        &ex.q0,
        &ex.rd,
        lambda,
        &tspan,
        &solver,
    )
    .unwrap();
    let r0 = arm.fk(&ex.q0);
    for (t, q) in r.t.iter().zip(&r.q) {
        let want = ex.rd + (r0 - ex.rd) * (-lambda * t).exp();
        assert!((arm.fk(q) - want).norm() < 1e-8, "t = {t}");
    }
    // J_d^T does not move on the line
    let jt = rmrc_run(
        &arm,
        RmrcMethod::ConstantJdTranspose,
        &ex.q0,
        &ex.rd,
        1.0,
        &tspan,
        &solver,
    )
    .unwrap();
    let off_line = jt.q.iter().map(|q| {
        let d = arm.fk(q) - ex.rd;
        let dir = (r0 - ex.rd).normalize();
        (d - dir * d.dot(&dir)).norm()
    });
    assert!(off_line.fold(0.0, f64::max) > 1e-2);
}
