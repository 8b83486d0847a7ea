//! The damped Newton solver on problems with known answers: quadratic convergence on a smooth
//! problem, a singular Jacobian, a start where the full step diverges and the line search
//! converges, the acceptance rules, option validation, and its LU against nalgebra's bit for bit.

use brunovsky_sym::zero::SplitMix64;
use brunovsky_sym::{
    Convergence, FnSystem, LineSearch, Newton, NewtonStatus, NewtonSystem, NewtonWorkspace, SymError,
};

/// $x^3 = 2$ with every point at which $F$ is evaluated recorded.
fn cube_root(seen: &mut Vec<f64>) -> impl NewtonSystem + '_ {
    FnSystem(
        move |x: &[f64], f: &mut [f64]| {
            seen.push(x[0]);
            f[0] = x[0] * x[0] * x[0] - 2.0;
        },
        |x: &[f64], _f: &mut [f64], j: &mut [f64]| j[0] = 3.0 * x[0] * x[0],
    )
}

#[test]
fn converges_quadratically_on_a_smooth_problem() {
    let root = 2f64.cbrt();
    let mut seen = vec![];
    let mut x = [3.0];
    let mut ws = NewtonWorkspace::new(1);
    let newton = Newton {
        line_search: LineSearch::Full,
        ..Newton::default()
    };
    let rep = newton.solve(&mut cube_root(&mut seen), &mut x, &mut ws).unwrap();
    assert_eq!(rep.status, NewtonStatus::Converged);
    assert!((x[0] - root).abs() <= 4.0 * f64::EPSILON * root, "x = {}", x[0]);
    assert!(rep.residual <= 1e-12);
    // one F evaluation per iterate with the full step
    assert_eq!(seen.len(), rep.iterations + 1);
    // e_{k+1} <= C e_k^2 with C = |F''/(2F')| = 1/x near the root, 2 with margin for x in [root, 3]
    let e: Vec<f64> = seen.iter().map(|v| (v - root).abs()).collect();
    let mut checked = 0;
    for w in e.windows(2) {
        if w[0] < 0.5 && w[1] > 1e-14 {
            assert!(w[1] <= 2.0 * w[0] * w[0], "e_k = {}, e_k+1 = {}", w[0], w[1]);
            checked += 1;
        }
    }
    assert!(checked >= 2, "too few steps in the quadratic regime: {e:?}");
}

#[test]
fn a_singular_jacobian_is_reported() {
    // x + y = 1, 2x + 2y = 3: J = [[1, 1], [2, 2]] is singular everywhere
    let mut sys = FnSystem(
        |x: &[f64], f: &mut [f64]| {
            f[0] = x[0] + x[1] - 1.0;
            f[1] = 2.0 * x[0] + 2.0 * x[1] - 3.0;
        },
        |_x: &[f64], _f: &mut [f64], j: &mut [f64]| j.copy_from_slice(&[1.0, 1.0, 2.0, 2.0]),
    );
    let mut x = [0.0, 0.0];
    let mut ws = NewtonWorkspace::new(2);
    let rep = Newton::default().solve(&mut sys, &mut x, &mut ws).unwrap();
    assert_eq!(rep.status, NewtonStatus::SingularJacobian);
    assert_eq!(rep.iterations, 1);
    assert_eq!(rep.residual, 3.0);
    assert_eq!(x, [0.0, 0.0]);
    assert_eq!(ws.jacobian(), &[1.0, 1.0, 2.0, 2.0]);
}

/// A least-squares step supplied for a singular $J$ (here $J = \mathrm{diag}(1, 0)$ and $F$
/// does not depend on $x_2$).
struct Degenerate;
impl NewtonSystem for Degenerate {
    fn residual(&mut self, x: &[f64], f: &mut [f64]) {
        f[0] = x[0] - 1.0;
        f[1] = 0.0;
    }
    fn jacobian(&mut self, _x: &[f64], _f: &mut [f64], j: &mut [f64]) {
        j.copy_from_slice(&[1.0, 0.0, 0.0, 0.0]);
    }
    fn singular_step(&mut self, _j: &[f64], f: &[f64], step: &mut [f64]) -> bool {
        step[0] = f[0];
        step[1] = 0.0;
        true
    }
}

#[test]
fn a_singular_step_hook_takes_over() {
    let mut x = [5.0, 7.0];
    let mut ws = NewtonWorkspace::new(2);
    let rep = Newton::default().solve(&mut Degenerate, &mut x, &mut ws).unwrap();
    assert_eq!(rep.status, NewtonStatus::Converged);
    assert_eq!(x, [1.0, 7.0]);
}

fn arctan() -> impl NewtonSystem {
    FnSystem(
        |x: &[f64], f: &mut [f64]| f[0] = x[0].atan(),
        |x: &[f64], _f: &mut [f64], j: &mut [f64]| j[0] = 1.0 / (1.0 + x[0] * x[0]),
    )
}

#[test]
fn the_line_search_rescues_a_start_where_the_full_step_diverges() {
    // Newton on atan x = 0 diverges from |x0| > 1.3917 (the full step overshoots ever more)
    let mut ws = NewtonWorkspace::new(1);
    let full = Newton {
        line_search: LineSearch::Full,
        max_iterations: 8,
        ..Newton::default()
    };
    let mut x = [2.0];
    let rep = full.solve(&mut arctan(), &mut x, &mut ws).unwrap();
    assert_ne!(rep.status, NewtonStatus::Converged);
    assert!(x[0].abs() > 1e3 || !x[0].is_finite(), "x = {}", x[0]);
    for line_search in [
        LineSearch::ARMIJO,
        LineSearch::Halving {
            max_trials: 30,
            accept_equal_at_tol: false,
        },
    ] {
        let mut x = [2.0];
        let opts = Newton {
            line_search,
            ..Newton::default()
        };
        let rep = opts.solve(&mut arctan(), &mut x, &mut ws).unwrap();
        assert_eq!(rep.status, NewtonStatus::Converged, "{line_search:?}");
        assert!(x[0].abs() <= 1e-12, "{line_search:?}: x = {}", x[0]);
    }
}

#[test]
fn stops_are_typed() {
    let mut ws = NewtonWorkspace::new(1);
    // F not finite at the start
    let mut sys = FnSystem(
        |x: &[f64], f: &mut [f64]| f[0] = x[0].ln(),
        |x: &[f64], _f: &mut [f64], j: &mut [f64]| j[0] = 1.0 / x[0],
    );
    let rep = Newton::default().solve(&mut sys, &mut [-1.0], &mut ws).unwrap();
    assert_eq!((rep.status, rep.iterations), (NewtonStatus::NonFinite, 0));
    // no real root: x^2 + 1 = 0 stalls or runs out of iterations
    let mut sys = FnSystem(
        |x: &[f64], f: &mut [f64]| f[0] = x[0] * x[0] + 1.0,
        |x: &[f64], _f: &mut [f64], j: &mut [f64]| j[0] = 2.0 * x[0],
    );
    let rep = Newton::default().solve(&mut sys, &mut [0.5], &mut ws).unwrap();
    assert!(matches!(
        rep.status,
        NewtonStatus::Stalled | NewtonStatus::MaxIterations | NewtonStatus::SingularJacobian
    ));
    assert!(rep.residual >= 1.0);
    // a full-step iterate outside |x| <= 10 is rejected
    struct Boxed<S>(S);
    impl<S: NewtonSystem> NewtonSystem for Boxed<S> {
        fn residual(&mut self, x: &[f64], f: &mut [f64]) {
            self.0.residual(x, f)
        }
        fn jacobian(&mut self, x: &[f64], f: &mut [f64], j: &mut [f64]) {
            self.0.jacobian(x, f, j)
        }
        fn admissible(&mut self, x: &[f64]) -> bool {
            x[0].abs() <= 10.0
        }
    }
    let full = Newton {
        line_search: LineSearch::Full,
        ..Newton::default()
    };
    let mut x = [2.0];
    let rep = full.solve(&mut Boxed(arctan()), &mut x, &mut ws).unwrap();
    assert_eq!(rep.status, NewtonStatus::Rejected);
    assert!(x[0].abs() > 10.0);
    // max iterations
    let capped = Newton {
        max_iterations: 2,
        ..Newton::default()
    };
    let rep = capped.solve(&mut arctan(), &mut [1.0], &mut ws).unwrap();
    assert_eq!((rep.status, rep.iterations), (NewtonStatus::MaxIterations, 2));
}

#[test]
fn the_floor_and_stall_rules_accept_a_root_at_rounding() {
    // F(x) = x^2 - 2 evaluated with a floor: |F| is never below 1e-9 (a noisy residual)
    let noisy = || {
        FnSystem(
            |x: &[f64], f: &mut [f64]| f[0] = (x[0] * x[0] - 2.0).abs().max(1e-9),
            |x: &[f64], _f: &mut [f64], j: &mut [f64]| j[0] = 2.0 * x[0],
        )
    };
    let mut ws = NewtonWorkspace::new(1);
    let halving = LineSearch::Halving {
        max_trials: 30,
        accept_equal_at_tol: false,
    };
    let base = Newton {
        tol: 1e-8,
        line_search: halving,
        convergence: Convergence::ResidualAndStep { step_rtol: 1e-14 },
        ..Newton::default()
    };
    let rep = base.solve(&mut noisy(), &mut [1.5], &mut ws).unwrap();
    assert_ne!(rep.status, NewtonStatus::Converged);
    let floor = Newton {
        accept_at_floor: true,
        ..base
    };
    let mut x = [1.5];
    let rep = floor.solve(&mut noisy(), &mut x, &mut ws).unwrap();
    assert_eq!(rep.status, NewtonStatus::Converged);
    assert!((x[0] - 2f64.sqrt()).abs() < 1e-8);
    // the stall rule: a line-search failure with a step at the rounding level of x is a root
    let exact = || {
        FnSystem(
            |x: &[f64], f: &mut [f64]| f[0] = x[0] * x[0] - 2.0,
            |x: &[f64], _f: &mut [f64], j: &mut [f64]| j[0] = 2.0 * x[0],
        )
    };
    let strict = Newton {
        tol: 1e-300,
        line_search: halving,
        ..Newton::default()
    };
    let rep = strict.solve(&mut exact(), &mut [1.5], &mut ws).unwrap();
    assert_eq!(rep.status, NewtonStatus::Stalled);
    let stall = Newton {
        stall_step_rtol: Some(1e-13),
        ..strict
    };
    let mut x = [1.5];
    let rep = stall.solve(&mut exact(), &mut x, &mut ws).unwrap();
    assert_eq!(rep.status, NewtonStatus::Converged);
    assert!((x[0] - 2f64.sqrt()).abs() <= 2.0 * f64::EPSILON);
}

#[test]
fn invalid_options_are_errors() {
    let cases = [
        Newton {
            tol: f64::NAN,
            ..Newton::default()
        },
        Newton {
            tol: 0.0,
            ..Newton::default()
        },
        Newton {
            max_iterations: 0,
            ..Newton::default()
        },
        Newton {
            line_search: LineSearch::Armijo {
                c: 0.7,
                shrink: 0.5,
                max_trials: 10,
            },
            ..Newton::default()
        },
        Newton {
            stall_step_rtol: Some(-1.0),
            ..Newton::default()
        },
    ];
    let names = [
        "Newton.tol",
        "Newton.tol",
        "Newton.max_iterations",
        "LineSearch::Armijo.c",
        "Newton.stall_step_rtol",
    ];
    for (opts, name) in cases.iter().zip(names) {
        match opts.solve(&mut arctan(), &mut [1.0], &mut NewtonWorkspace::new(1)) {
            Err(SymError::InvalidOption { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{name}: {other:?}"),
        }
    }
}

#[test]
fn one_full_step_on_a_linear_system_equals_nalgebras_lu_solve_bit_for_bit() {
    let mut rng = SplitMix64::new(19);
    for n in [1usize, 2, 3, 5, 8] {
        for _ in 0..20 {
            let a: Vec<f64> = (0..n * n).map(|_| rng.uniform(-3.0, 3.0)).collect();
            let b: Vec<f64> = (0..n).map(|_| rng.uniform(-3.0, 3.0)).collect();
            let x0: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let mut sys = FnSystem(
                |x: &[f64], f: &mut [f64]| {
                    for r in 0..n {
                        f[r] = (0..n).map(|c| a[r * n + c] * x[c]).sum::<f64>() - b[r];
                    }
                },
                |_x: &[f64], _f: &mut [f64], j: &mut [f64]| j.copy_from_slice(&a),
            );
            let mut x = x0.clone();
            let mut ws = NewtonWorkspace::new(n);
            let opts = Newton {
                line_search: LineSearch::Full,
                max_iterations: 1,
                tol: 1e-300,
                ..Newton::default()
            };
            let _ = opts.solve(&mut sys, &mut x, &mut ws).unwrap();
            // the same step by nalgebra
            let mut f0 = vec![0.0; n];
            sys.residual(&x0, &mut f0);
            let jm = nalgebra::DMatrix::from_row_slice(n, n, &a);
            let dx = jm.lu().solve(&nalgebra::DVector::from_column_slice(&f0)).unwrap();
            let want: Vec<f64> = x0.iter().zip(dx.iter()).map(|(x, d)| x - 1.0 * d).collect();
            assert_eq!(ws.step(), dx.as_slice(), "n = {n}");
            assert_eq!(x, want, "n = {n}");
        }
    }
}
