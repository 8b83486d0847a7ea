//! Lyapunov's indirect method on the feedback-linearized flexible joint: the
//! closed loop has one equilibrium in the box, T^-1(0) = (N m g d / K, 0, 0, 0),
//! and its Jacobian has exactly the placed poles -1, -2, -3, -4 (T is a
//! diffeomorphism, so the spectrum of the linearization is that of A_c + B_c k^T).

use brunovsky_control::closed_loop_system;
use brunovsky_control::{EquilibriumSearch, SearchBox, Stability, find_equilibria};
use brunovsky_plants::FlexibleJoint;

#[test]
fn closed_loop_equilibrium_has_the_placed_poles() {
    let arm = FlexibleJoint::default();
    let p = arm.params().clone();
    let sys = arm.control_affine();
    let cl = closed_loop_system(&sys, &sys.outputs()[0], &[-24.0, -50.0, -35.0, -10.0]).unwrap();
    assert_eq!(cl.m(), 0);
    let bx = SearchBox::new(vec![(-2.0, 2.0), (-1.0, 1.0), (-1.0, 1.0), (-1.0, 1.0)]).unwrap();
    let opts = EquilibriumSearch {
        grid_per_dim: 3,
        random_starts: 32,
        ..Default::default()
    };
    let rep = find_equilibria(&cl, &[], &bx, &opts).unwrap();
    assert_eq!(
        rep.equilibria.len(),
        1,
        "{:?}",
        rep.equilibria.iter().map(|e| &e.x).collect::<Vec<_>>()
    );
    let e = &rep.equilibria[0];
    let x_star = [p.n * p.m * p.g * p.d / p.k, 0.0, 0.0, 0.0];
    for (a, b) in e.x.iter().zip(x_star) {
        assert!((a - b).abs() < 1e-12, "{:?} vs {x_star:?}", e.x);
    }
    assert_eq!(e.stability, Stability::ExponentiallyStable);
    for (l, pole) in e.eigenvalues.iter().zip([-4.0, -3.0, -2.0, -1.0]) {
        // eigenvalues of a non-normal 4x4 Jacobian with entries up to ~1e2: 1e-9 absolute
        assert!(
            (l.re - pole).abs() < 1e-9 && l.im.abs() < 1e-9,
            "eigenvalues {:?}",
            e.eigenvalues
        );
    }
}
