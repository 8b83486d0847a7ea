//! x' = a x^2 + u (the slides' Example 5.1): finite escape in open loop,
//! x0 e^{-t} in closed loop.

use brunovsky_control::ControlError;
use brunovsky_control::{EscapeOptions, cancelling_control, closed_loop, open_loop};
use brunovsky_ode::{Dop853, colon};
use brunovsky_plants::Quadratic;

/// The escape estimate t_b + |x_b| / |x'_b| is exact for a quadratic blow-up, so
/// its error is the integrator's: DOP853 at rtol = atol = 1e-12 gives about 1e-12
/// relative (measured 1.4e-13 .. 7.6e-13 for the cases below); 1e-9 leaves margin.
const ESCAPE_RTOL: f64 = 1e-9;

#[test]
fn open_loop_escape_is_detected_at_one_over_a_x0() {
    for (a, x0) in [(1.0, 1.0), (2.0, 0.5), (0.5, 3.0), (-1.0, -2.0), (3.0, 0.1)] {
        let exact = 1.0 / (a * x0);
        let err = open_loop(
            &Quadratic::new(a).unwrap(),
            x0,
            10.0 * exact,
            &EscapeOptions::default(),
        )
        .expect_err("the solution must escape");
        let ControlError::FiniteEscape {
            t_escape_estimate,
            t_last,
            x0: x0s,
            norm_last,
            ..
        } = err
        else {
            panic!("expected FiniteEscape, got {err}");
        };
        assert_eq!(x0s, vec![x0]);
        assert!(
            t_last < exact && t_last > 0.99 * exact,
            "t_last = {t_last}, exact {exact}"
        );
        assert!(norm_last > 1e8 && norm_last.is_finite());
        let rel = (t_escape_estimate - exact).abs() / exact;
        println!(
            "a = {a}, x0 = {x0}: t_escape estimate {t_escape_estimate:.12} vs 1/(a x0) = {exact:.12} (rel {rel:.1e})"
        );
        assert!(
            rel < ESCAPE_RTOL,
            "a = {a}, x0 = {x0}: estimate {t_escape_estimate} vs {exact} (rel {rel:e})"
        );
    }
}

#[test]
fn without_a_bound_the_integrators_failure_is_reported_as_escape() {
    let opts = EscapeOptions {
        bound: f64::INFINITY,
        ..Default::default()
    };
    let err = open_loop(&Quadratic::new(1.0).unwrap(), 1.0, 3.0, &opts).expect_err("must escape");
    let ControlError::FiniteEscape {
        t_escape_estimate,
        detected_by,
        ..
    } = &err
    else {
        panic!("expected FiniteEscape, got {err}");
    };
    assert!(detected_by.contains("integrator"), "{detected_by}");
    println!("no bound: {err}");
    assert!(
        (t_escape_estimate - 1.0).abs() < ESCAPE_RTOL,
        "estimate {t_escape_estimate}"
    );
    // the message names the numbers, not NaN
    let msg = err.to_string();
    assert!(msg.contains("finite escape") && !msg.contains("NaN"), "{msg}");
}

#[test]
fn no_escape_when_a_x0_is_not_positive() {
    for (a, x0) in [(1.0, -1.0), (-1.0, 1.0), (1.0, 0.0)] {
        let sol = open_loop(&Quadratic::new(a).unwrap(), x0, 5.0, &EscapeOptions::default()).unwrap();
        let (t, y) = sol.last().unwrap();
        assert_eq!(t, 5.0);
        let exact = x0 / (1.0 - a * x0 * t);
        assert!((y[0] - exact).abs() < 1e-10, "{} vs {exact}", y[0]);
    }
}

#[test]
fn escape_before_t_end_only() {
    // t_end before the escape time: the run completes and matches x0 / (1 - a x0 t)
    let sol = open_loop(&Quadratic::new(1.0).unwrap(), 1.0, 0.9, &EscapeOptions::default()).unwrap();
    let (_, y) = sol.last().unwrap();
    assert!((y[0] - 10.0).abs() < 1e-9, "{}", y[0]);
}

#[test]
fn closed_loop_is_x0_exp_minus_t() {
    let times = colon(0.0, 0.1, 10.0).unwrap();
    for (a, x0) in [(1.0, 2.0), (5.0, -3.0), (-2.0, 0.7)] {
        let p = Quadratic::new(a).unwrap();
        assert_eq!(cancelling_control(&p, 2.0), -a * 4.0 - 2.0);
        let sol = closed_loop(&p, x0, &times, &Dop853::new(1e-12, 1e-12)).unwrap();
        assert_eq!(sol.t.len(), times.len());
        let worst = sol
            .t
            .iter()
            .zip(&sol.y)
            .map(|(t, y)| (y[0] - x0 * (-t).exp()).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-10, "a = {a}: max |x - x0 e^-t| = {worst:e}");
    }
}

#[test]
fn bad_bound_is_rejected() {
    let opts = EscapeOptions {
        bound: -1.0,
        ..Default::default()
    };
    assert!(matches!(
        open_loop(&Quadratic::new(1.0).unwrap(), 1.0, 3.0, &opts),
        Err(ControlError::InvalidParameter { .. })
    ));
}
