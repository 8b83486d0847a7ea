//! The Puma 560: build and compile its symbolic model, print the pose, Jacobian and dynamics at
//! the toolbox's nominal configuration, and time the compiled inverse dynamics.
//!
//! ```text
//! cargo run --release -p brunovsky-robot --example puma
//! ```

use std::f64::consts::PI;
use std::time::Instant;

use brunovsky_robot::{Model, Robot, rnea};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/puma560.toml");
    let t0 = Instant::now();
    let robot = Robot::load(&path)?;
    let model = Model::new(robot)?;
    let total = t0.elapsed();
    println!(
        "{} ({} joints), source: {}",
        model.robot.name,
        model.dof(),
        model.robot.source
    );
    println!(
        "symbolic model built in {:.3} s, compiled in {:.3} s (total with parsing {:.3} s)",
        model.build_time.as_secs_f64(),
        model.compiled.compile_time.as_secs_f64(),
        total.as_secs_f64()
    );
    println!(
        "DAG nodes of M, C, G: {}; program ops {:?}: {:?}",
        model.symbolic.dynamics_node_count(),
        brunovsky_robot::PROGRAMS,
        model.compiled.op_counts()
    );
    println!("backends: {:?}", model.compiled.backends());
    let qn = [0.0, PI / 4.0, PI, 0.0, PI / 4.0, 0.0];
    let qd = [1.0, 2.0, 3.0, 1.0, 2.0, 3.0];
    let e = model.evaluate(&qn, &qd);
    println!("T(qn) = {:.4}", e.t);
    println!("J(qn) = {:.4}", e.j);
    println!("M(qn) = {:.4}", e.m);
    println!("C(qn, qd) = {:.4}", e.c);
    println!("G(qn) = {:.4}", e.g.transpose());

    // inverse dynamics: compiled symbolic RNEA vs the numeric RNEA
    let mut ws = model.compiled.workspace();
    let mut tau = [0.0; 6];
    let qdd = [0.5, -0.2, 0.1, 0.3, -0.4, 0.2];
    let reps = 200_000;
    let t = Instant::now();
    for k in 0..reps {
        let mut q = qn;
        q[0] = k as f64 * 1e-6;
        model
            .compiled
            .inverse_dynamics(&mut ws, std::hint::black_box(&q), &qd, &qdd, &mut tau);
        std::hint::black_box(&tau);
    }
    let compiled = t.elapsed().as_secs_f64() / reps as f64;
    let t = Instant::now();
    for k in 0..reps / 10 {
        let mut q = qn;
        q[0] = k as f64 * 1e-6;
        std::hint::black_box(rnea(
            &model.robot,
            std::hint::black_box(&q),
            &qd,
            &qdd,
            model.robot.gravity,
        ));
    }
    let numeric = t.elapsed().as_secs_f64() / (reps / 10) as f64;
    println!(
        "inverse dynamics: compiled {:.3} us/call, numeric RNEA (allocating) {:.3} us/call",
        compiled * 1e6,
        numeric * 1e6
    );
    Ok(())
}
