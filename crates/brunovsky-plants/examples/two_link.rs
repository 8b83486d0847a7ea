//! The two-link arm, numbers and formulas from the same code.
//!
//! Run with `cargo run -p brunovsky-plants --example two_link`.

use std::f64::consts::PI;

use brunovsky_plants::{Elbow, PlantError, TwoLinkArm, TwoLinkParams};
use brunovsky_sym::Expr;
use nalgebra::{Vector2, Vector4};

fn main() -> Result<(), PlantError> {
    // --- kinematics: the slides' example, l1 = l2 = 1, r_d = (0, 1), q0 = (0, pi/2)
    let arm = TwoLinkArm::default();
    let rd = Vector2::new(0.0, 1.0);
    let q0 = Vector2::new(0.0, PI / 2.0);
    let [pos, neg] = arm.ik(&rd)?;
    println!(
        "ik(r_d): positive elbow q = {:.6?}, negative elbow q = {:.6?}",
        pos.as_slice(),
        neg.as_slice()
    );
    let (qd, branch) = arm.ik_nearest(&rd, &q0)?;
    assert_eq!(branch, Elbow::Positive);
    println!(
        "nearest q0 = (0, pi/2): {branch:?}, q_d = ({:.6}, {:.6}) = (pi/6, 2 pi/3)",
        qd[0], qd[1]
    );
    println!("J_d    = {:.6}", arm.jacobian(&qd));
    println!("J_d^-1 = {:.6}", arm.jacobian_inverse(&qd)?);
    let (smax, smin) = arm.singular_values(&qd);
    println!(
        "sigma = ({smax:.6}, {smin:.6}), manipulability = {:.6}, condition number = {:.6}",
        arm.manipulability(&qd),
        arm.condition_number(&qd)
    );
    match arm.ik(&Vector2::new(2.5, 0.0)) {
        Err(e) => println!("ik((2.5, 0)): {e}"),
        Ok(_) => unreachable!("2.5 > l1 + l2"),
    }
    match arm.jacobian_inverse(&Vector2::new(0.3, 0.0)) {
        Err(e) => println!("J^-1 at q2 = 0: {e}"),
        Ok(_) => unreachable!("stretched out is singular"),
    }

    // --- dynamics: vertical plane, uniform rods
    let q = Vector2::new(0.3, 1.2);
    let w = Vector2::new(1.0, -0.5);
    println!("\nM(q) = {:.6}", arm.mass_matrix(&q));
    println!(
        "C(q, q') q' = {:.6?}, P(q) = {:.6?}",
        arm.coriolis_vector(&q, &w).as_slice(),
        arm.gravity(&q).as_slice()
    );
    let tau = arm.gravity(&q);
    println!(
        "holding torque P(q) gives q'' norm = {:.1e} at rest",
        arm.forward_dynamics(&q, &Vector2::zeros(), &tau).norm()
    );

    // unforced, frictionless swing: energy stays constant (RK4, h = 1e-3)
    let free = TwoLinkArm::new(TwoLinkParams {
        d1: 0.0,
        d2: 0.0,
        ..Default::default()
    })?;
    let mut x = Vector4::new(q[0], q[1], w[0], w[1]);
    let energy = |x: &Vector4<f64>| free.energy(&Vector2::new(x[0], x[1]), &Vector2::new(x[2], x[3]));
    let e0 = energy(&x);
    let (h, zero) = (1e-3, Vector2::zeros());
    for _ in 0..2000 {
        let k1 = free.xdot(&x, &zero);
        let k2 = free.xdot(&(x + k1 * (h / 2.0)), &zero);
        let k3 = free.xdot(&(x + k2 * (h / 2.0)), &zero);
        let k4 = free.xdot(&(x + k3 * h), &zero);
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    println!(
        "after 2 s: x = {:.4?}, relative energy change {:.1e}",
        x.as_slice(),
        (energy(&x) - e0) / e0
    );

    // --- formulas from the same code
    let sym = TwoLinkArm::symbolic();
    let qs = Vector2::new(Expr::sym("q1"), Expr::sym("q2"));
    let m = sym.mass_matrix(&qs);
    println!("\nM11 = {}\nM12 = {}\nM22 = {}", m[(0, 0)], m[(0, 1)], m[(1, 1)]);
    println!("fk(q) = ({}, {})", sym.fk(&qs)[0], sym.fk(&qs)[1]);
    let sys = arm.control_affine();
    println!(
        "control-affine: {} states {:?}, inputs {:?}",
        sys.n(),
        sys.states(),
        sys.inputs()
    );
    Ok(())
}
