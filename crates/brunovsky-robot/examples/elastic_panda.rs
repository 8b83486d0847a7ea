//! The Franka Emika Panda with elastic joints (Spong's model, 28 states, 7 motor torques): the
//! structural verdict, the linearizing law at a state (checked: the law makes `q'''' = v`), and
//! a 10 s tracking run of the feedback-linearized closed loop beside its linear model.
//!
//! ```text
//! cargo run --release -p brunovsky-robot --example elastic_panda
//! ```

use std::time::Instant;

use brunovsky_robot::Robot;
use brunovsky_robot::elastic::{ChainGains, ClosedLoopOptions, ElasticArm, Reference, simulate_closed_loop};
use nalgebra::Complex;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/panda.toml");
    let robot = Robot::load(&path)?;
    // The file models direct drives (no motor inertia): give B, and K = 500 N m/rad per joint.
    let arm = ElasticArm::new(&robot, &[500.0; 7], Some(&[0.1; 7]))?;
    let s = arm.structure();
    println!(
        "{} with elastic joints: {} ({})",
        robot.name, s.statement, s.method
    );
    for c in &s.conditions {
        println!(
            "  [{}] {}: {}",
            if c.holds { "ok" } else { "FAILS" },
            c.name,
            c.detail
        );
    }

    let q_d = [0.0, 0.3, 0.0, -1.5, 0.0, 1.8, 0.7];
    let z0: Vec<f64> = q_d.iter().map(|q| q + 0.05).chain([0.0; 21]).collect();
    let x0 = arm.state_of(&z0)?;
    let lin = arm.linearization(&x0)?;
    println!("\nat x0: T = (q, q', q'', q''') = {:.4?}", lin.t);
    println!("b = {:.4?} ({})", lin.b.as_slice(), lin.method);
    let v = [1.0, -0.5, 0.25, 0.0, 2.0, -1.0, 0.5];
    let mut ws = arm.workspace();
    let mut u = vec![0.0; 7];
    let t0 = Instant::now();
    let calls = 10_000;
    for _ in 0..calls {
        arm.control(&x0, &v, &mut ws, &mut u)?;
    }
    println!(
        "u(x0, v) = {u:.4?}  ({:.2} us per call in this loop; the criterion bench is benches/elastic.rs)",
        t0.elapsed().as_secs_f64() / calls as f64 * 1e6
    );
    let q4 = &lin.a * nalgebra::DVector::from_column_slice(&u) + &lin.b;
    let miss = q4.iter().zip(v).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    println!("check: max |A u + b - v| = {miss:.2e}");

    let poles: Vec<Complex<f64>> = [(-8.0, 4.0), (-8.0, -4.0), (-10.0, 0.0), (-12.0, 0.0)]
        .iter()
        .map(|&(r, i)| Complex::new(r, i))
        .collect();
    let gains = ChainGains::from_poles(&poles)?;
    let reference = Reference::Sinusoid {
        center: q_d.to_vec(),
        amplitude: vec![0.2; 7],
        omega: vec![1.5; 7],
    };
    let times: Vec<f64> = (0..=100).map(|k| k as f64 * 0.1).collect();
    let t0 = Instant::now();
    let run = simulate_closed_loop(
        &arm,
        &gains,
        &reference,
        &x0,
        &times,
        &ClosedLoopOptions::default(),
    )?;
    let wall = t0.elapsed().as_secs_f64();
    println!(
        "\ntracking q_d + 0.2 sin(1.5 t), 10 s, DP45 rtol 1e-8: {wall:.3} s wall, {} steps, {} right-hand sides",
        run.stats.steps, run.stats.rhs_evals
    );
    println!("   t    max|q - q_d|   max|u|");
    for k in (0..run.t.len()).step_by(10) {
        let eq = run.error[k][..7].iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let um = run.u[k].iter().fold(0.0f64, |m, x| m.max(x.abs()));
        println!("{:5.1}  {eq:12.3e}  {um:8.3}", run.t[k]);
    }
    println!(
        "max |T(x) - z_linear| = {:.3e} ({:.3e} of the error signal's size)",
        run.deviation, run.relative_deviation
    );
    Ok(())
}
