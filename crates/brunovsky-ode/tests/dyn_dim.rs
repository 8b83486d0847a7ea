//! The run-time-sized path (`integrate_dyn`, `DVector` states) runs the same
//! stepping code as the fixed-size one, so the same problem gives
//! bit-identical solutions: every output row, every statistic, the dense
//! output, for all four integrators (and the ode45 mode), with outputs at
//! steps and at requested times, breakpoints with `sample`, and termination.
//! Dimensions 1 to 6 and 9 cover nalgebra's special-cased dot products
//! (lengths 2 to 4) and its unrolled one (8 and more).

use brunovsky_ode::{
    DSpan, Dop853, DormandPrince45, DynRhs, FixedStep, Integrator, OSolution, Rhs, Rk4, Span, tableau,
};
use nalgebra::{Const, DVector, SVector};

/// A coupled nonlinear chain: $y_i' = y_{i+1} - \sin(y_i) \cdot c_i + u$ with
/// the last component damped, `u` a held input updated by `sample`.
fn field(t: f64, y: &[f64], u: f64, dy: &mut [f64]) {
    let n = y.len();
    for i in 0..n {
        let next = if i + 1 < n { y[i + 1] } else { -y[0] };
        dy[i] = next - (0.3 + 0.1 * i as f64) * y[i].sin() + u + 0.05 * (t * (i + 1) as f64).cos();
    }
}

struct Fixed<const N: usize> {
    u: f64,
}

impl<const N: usize> Rhs<N> for Fixed<N> {
    fn eval(&mut self, t: f64, y: &SVector<f64, N>) -> SVector<f64, N> {
        let mut dy = SVector::<f64, N>::zeros();
        field(t, y.as_slice(), self.u, dy.as_mut_slice());
        dy
    }
    fn sample(&mut self, _t: f64, y: &SVector<f64, N>) {
        self.u = -0.5 * y[0];
    }
}

struct Dynamic {
    u: f64,
}

impl DynRhs for Dynamic {
    fn eval_into(&mut self, t: f64, y: &DVector<f64>, dy: &mut DVector<f64>) {
        field(t, y.as_slice(), self.u, dy.as_mut_slice());
    }
    fn sample(&mut self, _t: f64, y: &DVector<f64>) {
        self.u = -0.5 * y[0];
    }
}

fn y0<const N: usize>() -> SVector<f64, N> {
    SVector::from_fn(|i, _| 0.7 - 0.3 * i as f64)
}

/// Bit-for-bit equality of a fixed and a dynamic solution (rows, stats,
/// status, dense output sampled at many points).
fn assert_same<const N: usize>(what: &str, a: &OSolution<Const<N>>, b: &OSolution<nalgebra::Dyn>) {
    assert_eq!(a.t, b.t, "{what}: output times");
    assert_eq!(a.stats, b.stats, "{what}: stats");
    assert_eq!(a.status, b.status, "{what}: status");
    for (k, (ya, yb)) in a.y.iter().zip(&b.y).enumerate() {
        assert_eq!(yb.len(), N);
        for i in 0..N {
            assert_eq!(ya[i].to_bits(), yb[i].to_bits(), "{what}: row {k} component {i}");
        }
    }
    assert_eq!(a.dense.is_some(), b.dense.is_some(), "{what}: dense presence");
    if let (Some(da), Some(db)) = (&a.dense, &b.dense) {
        assert_eq!(da.segments.len(), db.segments.len(), "{what}: segments");
        let (t0, t1) = (a.t[0], *a.t.last().unwrap());
        for j in 0..=97 {
            let t = t0 + (t1 - t0) * j as f64 / 97.0;
            let (pa, pb) = (da.eval(t).unwrap(), db.eval(t).unwrap());
            for i in 0..N {
                assert_eq!(
                    pa[i].to_bits(),
                    pb[i].to_bits(),
                    "{what}: dense at t = {t}, component {i}"
                );
            }
        }
    }
}

fn check<I: Integrator>(name: &str, integ: &I) {
    fn one<const N: usize, I: Integrator>(name: &str, integ: &I) {
        let x0 = y0::<N>();
        let d0 = DVector::from_column_slice(x0.as_slice());
        let times: Vec<f64> = (0..=40).map(|k| k as f64 * 0.1).collect();
        let bps = [1.3, 2.9];
        // outputs at steps, breakpoints (sample)
        let a = integ
            .integrate(
                &mut Fixed::<N> { u: 0.0 },
                &x0,
                Span::new(0.0, 4.0).breakpoints(&bps),
            )
            .unwrap();
        let b = integ
            .integrate_dyn(
                &mut Dynamic { u: 0.0 },
                &d0,
                DSpan::new(0.0, 4.0).breakpoints(&bps),
            )
            .unwrap();
        assert_same(&format!("{name} N={N} steps"), &a, &b);
        // outputs at times (interpolation)
        let a = integ.solve_at(&mut Fixed::<N> { u: 0.0 }, &times, &x0).unwrap();
        let b = integ.solve_at_dyn(&mut Dynamic { u: 0.0 }, &times, &d0).unwrap();
        assert_same(&format!("{name} N={N} times"), &a, &b);
        // backward, with termination
        let mut stop_a = |_t: f64, y: &SVector<f64, N>| y[0] < 0.0;
        let mut stop_b = |_t: f64, y: &DVector<f64>| y[0] < 0.0;
        let a = integ
            .integrate(
                &mut Fixed::<N> { u: 0.0 },
                &x0,
                Span::new(0.0, -6.0).terminate(&mut stop_a),
            )
            .unwrap();
        let b = integ
            .integrate_dyn(
                &mut Dynamic { u: 0.0 },
                &d0,
                DSpan::new(0.0, -6.0).terminate(&mut stop_b),
            )
            .unwrap();
        assert_same(&format!("{name} N={N} backward"), &a, &b);
    }
    one::<1, I>(name, integ);
    one::<2, I>(name, integ);
    one::<3, I>(name, integ);
    one::<4, I>(name, integ);
    one::<5, I>(name, integ);
    one::<6, I>(name, integ);
    one::<9, I>(name, integ);
}

#[test]
fn rk4_fixed_and_dyn_agree_bit_for_bit() {
    check("rk4", &Rk4::new(0.01));
    check("rk4 dense", &Rk4::new(0.05).with_dense(true));
}

#[test]
fn fixed_step_tableaux_agree_bit_for_bit() {
    check(
        "dp5 fixed",
        &FixedStep::new(tableau::DORMAND_PRINCE_45, 0.02).with_dense(true),
    );
    check("dop853 fixed", &FixedStep::new(tableau::DOP853, 0.1));
}

#[test]
fn dormand_prince_agrees_bit_for_bit() {
    check("dp45", &DormandPrince45::new(1e-9, 1e-11));
    check("dp45 dense", &DormandPrince45::new(1e-6, 1e-8).with_dense(true));
    check(
        "dp45 step options",
        &DormandPrince45::new(1e-7, 1e-9)
            .with_max_step(0.3)
            .with_initial_step(1e-3),
    );
}

#[test]
fn ode45_mode_agrees_bit_for_bit() {
    check("ode45", &DormandPrince45::ode45());
    check(
        "ode45 dense",
        &DormandPrince45::ode45().with_dense(true).with_rtol(1e-6),
    );
}

#[test]
fn dop853_agrees_bit_for_bit() {
    check("dop853", &Dop853::new(1e-12, 1e-12));
    check("dop853 dense", &Dop853::new(1e-8, 1e-10).with_dense(true));
}

#[test]
fn dyn_errors_match_the_fixed_ones() {
    // per-component tolerance of the wrong length, non-finite state, bad span
    let d0 = DVector::from_element(3, 1.0);
    let integ = DormandPrince45::new(1e-6, 1e-9).with_atol(vec![1e-9, 1e-9]);
    let e = integ
        .solve_dyn(&mut Dynamic { u: 0.0 }, 0.0, &d0, 1.0)
        .unwrap_err();
    assert!(
        matches!(e, brunovsky_ode::OdeError::ToleranceLength { len: 2, n: 3, .. }),
        "{e}"
    );
    let bad = DVector::from_vec(vec![1.0, f64::NAN]);
    let e = Rk4::new(0.1)
        .solve_dyn(&mut Dynamic { u: 0.0 }, 0.0, &bad, 1.0)
        .unwrap_err();
    assert!(
        matches!(e, brunovsky_ode::OdeError::NonFiniteInitialState { index: 1, .. }),
        "{e}"
    );
    let e = Dop853::default()
        .solve_dyn(&mut Dynamic { u: 0.0 }, 1.0, &d0, 1.0)
        .unwrap_err();
    assert!(matches!(e, brunovsky_ode::OdeError::InvalidSpan { .. }), "{e}");
}
