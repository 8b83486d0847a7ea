//! Lyapunov's indirect method on a 4-state system: the homework's flexible joint
//! at zero torque.
//!
//! Equilibria: velocities zero, K (q2 - q1/N) = -m g d cos q2 and (K/N)(q2 - q1/N) = 0,
//! so cos q2 = 0 and q1 = N q2. Linearizing (M = diag(J1, J2), D = diag(F1, F2)) gives the
//! characteristic polynomial
//!   p(s) = (s^2 + (F1/J1) s - K/(J1 N^2)) (s^2 + (F2/J2) s + (K - m g d sin q2)/J2) + K^2/(J1 J2 N^2).
//! Note the homework's first equation, J1 q1'' + F1 q1' + (K/N)(q2 - q1/N) = tau, gives the
//! motor shaft the negative stiffness -K/N^2 (a physical spring would give +K/N^2): with the
//! model as published neither equilibrium is stable, and the tool must say so.

use std::f64::consts::FRAC_PI_2;

use brunovsky_control::{Complex64, EquilibriumSearch, SearchBox, Stability, find_equilibria};
use brunovsky_plants::FlexibleJoint;

#[test]
fn flexible_joint_equilibria_eigenvalues_and_verdicts() {
    let arm = FlexibleJoint::default();
    let p = arm.params().clone();
    let sys = arm.control_affine();
    let bx = SearchBox::new(vec![(-4.0, 4.0), (-2.0, 2.0), (-1.0, 1.0), (-1.0, 1.0)]).unwrap();
    let opts = EquilibriumSearch {
        grid_per_dim: 5,
        ..Default::default()
    };
    let rep = find_equilibria(&sys, &[0.0], &bx, &opts).unwrap();
    assert_eq!(rep.grid_starts, 625);
    let xs: Vec<&Vec<f64>> = rep.equilibria.iter().map(|e| &e.x).collect();
    assert_eq!(xs.len(), 2, "{xs:?}");
    for (e, q2) in rep.equilibria.iter().zip([-FRAC_PI_2, FRAC_PI_2]) {
        let want = [p.n * q2, q2, 0.0, 0.0];
        for (a, b) in e.x.iter().zip(want) {
            assert!((a - b).abs() < 1e-12, "{:?} vs {want:?}", e.x);
        }
        let charpoly = |s: Complex64| {
            let a = s * s + s * (p.f1 / p.j1) - p.k / (p.j1 * p.n * p.n);
            let b = s * s + s * (p.f2 / p.j2) + (p.k - p.m * p.g * p.d * q2.sin()) / p.j2;
            a * b + p.k * p.k / (p.j1 * p.j2 * p.n * p.n)
        };
        assert_eq!(e.eigenvalues.len(), 4);
        for l in &e.eigenvalues {
            // |p(l)| against the size of its terms (|l|^4 and the constant ~ 1e2)
            let scale = 1.0 + l.norm().powi(4) + 1e2;
            assert!(
                charpoly(*l).norm() < 1e-12 * scale,
                "q2 = {q2}: p({l}) = {}",
                charpoly(*l)
            );
        }
        assert_eq!(
            e.stability,
            Stability::Unstable,
            "q2 = {q2}: eigenvalues {:?}",
            e.eigenvalues
        );
        println!("q2 = {q2:+.4}: x_e = {:?}, eigenvalues {:?}", e.x, e.eigenvalues);
    }
}
