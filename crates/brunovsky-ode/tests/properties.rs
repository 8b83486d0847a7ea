//! Properties over random inputs.

use brunovsky_ode::{DormandPrince45, Integrator, Rk4};
use nalgebra::{Matrix2, Vector1, Vector2};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, rng_seed: proptest::test_runner::RngSeed::Fixed(0xde5eed), failure_persistence: None, ..ProptestConfig::default() })]

    /// RK4 on y' = λ y multiplies by its stability polynomial
    /// R(z) = 1 + z + z²/2 + z³/6 + z⁴/24 every step, exactly up to rounding.
    #[test]
    fn rk4_is_its_stability_polynomial(lambda in -3.0f64..1.0, h in 0.01f64..0.3, n in 1usize..40) {
        let mut f = |_t: f64, y: &Vector1<f64>| y * lambda;
        let sol = Rk4::new(h).solve(&mut f, 0.0, &Vector1::new(1.0), h * n as f64).unwrap();
        prop_assert_eq!(sol.stats.steps, n);
        let z = lambda * h;
        let r = 1.0 + z + z * z / 2.0 + z * z * z / 6.0 + z * z * z * z / 24.0;
        let expect = r.powi(n as i32);
        let got = sol.y.last().unwrap()[0];
        prop_assert!((got - expect).abs() <= 1e-12 * expect.abs().max(1.0), "{} vs {}", got, expect);
    }

    /// The ode45 mode's steps depend on tspan only through tspan(2) - tspan(1)
    /// and the end points, as MATLAB's: extra output times change neither the
    /// statistics nor the values at the common times.
    #[test]
    fn ode45_outputs_do_not_change_the_steps(
        a in -2.0f64..0.5, b in -2.0f64..2.0, c in -2.0f64..2.0, d in -2.0f64..0.5,
        extra in proptest::collection::vec(0.2f64..5.0, 0..20),
    ) {
        let m = Matrix2::new(a, b, c, d);
        let mut f = |_t: f64, y: &Vector2<f64>| m * y + Vector2::new(y[1].sin(), 0.0);
        let base = [0.0, 0.1, 2.5, 5.0];
        let mut more: Vec<f64> = base.iter().copied().chain(extra).collect();
        more.sort_by(f64::total_cmp);
        more.dedup();
        let y0 = Vector2::new(1.0, -0.5);
        let s1 = DormandPrince45::ode45().solve_at(&mut f, &base, &y0).unwrap();
        let s2 = DormandPrince45::ode45().solve_at(&mut f, &more, &y0).unwrap();
        prop_assert_eq!(s1.stats, s2.stats);
        for (t, y) in s1.t.iter().zip(&s1.y) {
            let i = more.iter().position(|x| x == t).unwrap();
            prop_assert_eq!(*y, s2.y[i]);
        }
    }

    /// The dense output of the standard control is continuous across steps
    /// and reproduces every step end.
    #[test]
    fn dense_output_is_continuous(a in -2.0f64..0.5, b in -2.0f64..2.0, c in -2.0f64..2.0, d in -2.0f64..0.5) {
        let m = Matrix2::new(a, b, c, d);
        let mut f = |_t: f64, y: &Vector2<f64>| m * y;
        let sol = DormandPrince45::new(1e-6, 1e-9).with_dense(true)
            .solve(&mut f, 0.0, &Vector2::new(1.0, 1.0), 3.0).unwrap();
        let dense = sol.dense.as_ref().unwrap();
        for (seg, (t1, y1)) in dense.segments.iter().zip(sol.t.iter().skip(1).zip(sol.y.iter().skip(1))) {
            let scale = y1.amax().max(1.0);
            prop_assert!((seg.eval(*t1) - y1).amax() <= 1e-12 * scale);
        }
    }
}
