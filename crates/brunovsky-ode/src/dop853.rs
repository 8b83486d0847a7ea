//! Hairer's DOP853: explicit Runge–Kutta of order 8 with a 5(3) error
//! estimate and 7th-order dense output.

use nalgebra::allocator::Allocator;
use nalgebra::{DVector, DefaultAllocator, Dim, OVector, SVector};

use crate::dopri5::{DEFAULT_MAX_STEPS, hairer_initial_step};
use crate::driver::{
    Stepper, check_attempts, check_step_options, combine_into, drive, eps, is_finite, norm_sq, stages,
    step_point, zeros, zip1, zip2,
};
use crate::rhs::{DynField, Field, FixedField};
use crate::solution::{OSegment, OSolution, Stats, dop853_eval};
use crate::span::OSpan;
use crate::tableau::{DOP853 as T, DOP853_DENSE, DOP853_E3};
use crate::{DSolution, DSpan, DynRhs, Integrator, OdeError, Rhs, Solution, Span, Tolerance};

/// DOP853 (Hairer's 8(5,3) pair): the reference integrator for tight
/// tolerances, so tests can compare against a near-exact solution.
///
/// Why DOP853 rather than Tsit5: Tsit5 is a 5(4) pair — more efficient than
/// Dormand–Prince at moderate tolerances, but of the same order, so it cannot
/// reach `1e-12`-level accuracy cheaply. DOP853 is 8th order, the standard
/// near-exact reference of Hairer's codes, SciPy and Julia's `DP8`, and its
/// coefficients are published with 30 digits.
///
/// Twelve evaluations per attempt (stage 13 is FSAL). Error estimate
/// (Hairer & Wanner, II.10):
/// $$\mathrm{err} = |h| \frac{\|e_5^\top k / sc\|_2^2}{\sqrt{N\,(\|e_5^\top k/sc\|_2^2 + 0.01\,\|e_3^\top k/sc\|_2^2)}},
///   \quad sc_i = atol_i + rtol_i \max(|y_i|, |y_{new,i}|),$$
/// accepted when $\mathrm{err} \le 1$; step update
/// $h_{new} = h \cdot \mathrm{clamp}(0.9\,\mathrm{err}^{-1/8}, 1/3, 6)$, no growth
/// right after a rejection. Output at requested times uses the 7th-order
/// dense output (three more evaluations per step that contains an output
/// time, counted in [`crate::Stats::rhs_evals`]).
///
/// # Examples
/// ```
/// use brunovsky_ode::{Dop853, Integrator};
/// use nalgebra::Vector2;
/// let mut f = |_t: f64, y: &Vector2<f64>| Vector2::new(y[1], -y[0]);
/// let sol = Dop853::new(1e-12, 1e-12).solve(&mut f, 0.0, &Vector2::new(1.0, 0.0), 10.0).unwrap();
/// let (_, y) = sol.last().unwrap();
/// assert!((y[0] - 10.0f64.cos()).abs() < 1e-10);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Dop853 {
    /// Relative tolerance.
    pub rtol: Tolerance,
    /// Absolute tolerance.
    pub atol: Tolerance,
    /// Initial step magnitude; `None` for Hairer's automatic rule.
    pub initial_step: Option<f64>,
    /// Largest step magnitude; `None` for the interval length.
    pub max_step: Option<f64>,
    /// Limit on step attempts (accepted + rejected).
    pub max_steps: usize,
    /// Keep the dense output of every step (three extra evaluations per step).
    pub dense: bool,
}

impl Default for Dop853 {
    /// `rtol = atol = 1e-12`.
    fn default() -> Self {
        Dop853::new(1e-12, 1e-12)
    }
}

impl Dop853 {
    /// DOP853 with scalar tolerances (validated when the integration runs).
    pub fn new(rtol: f64, atol: f64) -> Self {
        Dop853 {
            rtol: Tolerance::Scalar(rtol),
            atol: Tolerance::Scalar(atol),
            initial_step: None,
            max_step: None,
            max_steps: DEFAULT_MAX_STEPS,
            dense: false,
        }
    }

    /// Set the relative tolerance.
    pub fn with_rtol(mut self, rtol: impl Into<Tolerance>) -> Self {
        self.rtol = rtol.into();
        self
    }

    /// Set the absolute tolerance.
    pub fn with_atol(mut self, atol: impl Into<Tolerance>) -> Self {
        self.atol = atol.into();
        self
    }

    /// Set the initial step magnitude.
    pub fn with_initial_step(mut self, h0: f64) -> Self {
        self.initial_step = Some(h0);
        self
    }

    /// Set the largest step magnitude.
    pub fn with_max_step(mut self, h_max: f64) -> Self {
        self.max_step = Some(h_max);
        self
    }

    /// Set the limit on step attempts.
    pub fn with_max_steps(mut self, max_steps: usize) -> Self {
        self.max_steps = max_steps;
        self
    }

    /// Keep the dense output.
    pub fn with_dense(mut self, dense: bool) -> Self {
        self.dense = dense;
        self
    }
}

impl Integrator for Dop853 {
    fn integrate<const N: usize, R: Rhs<N> + ?Sized>(
        &self,
        rhs: &mut R,
        y0: &SVector<f64, N>,
        span: Span<'_, N>,
    ) -> Result<Solution<N>, OdeError> {
        self.run(&mut FixedField(rhs), y0, span)
    }

    fn integrate_dyn<R: DynRhs + ?Sized>(
        &self,
        rhs: &mut R,
        y0: &DVector<f64>,
        span: DSpan<'_>,
    ) -> Result<DSolution, OdeError> {
        self.run(&mut DynField(rhs), y0, span)
    }
}

impl Dop853 {
    /// The integration for either dimension type (stage buffers sized once here).
    fn run<D: Dim, F: Field<D>>(
        &self,
        rhs: &mut F,
        y0: &OVector<f64, D>,
        span: OSpan<'_, D>,
    ) -> Result<OSolution<D>, OdeError>
    where
        DefaultAllocator: Allocator<D>,
    {
        let dim = y0.shape_generic().0;
        let rtol = self.rtol.to_vector("rtol", dim)?;
        let atol = self.atol.to_vector("atol", dim)?;
        let (initial_step, max_step) = check_step_options(self.initial_step, self.max_step, self.max_steps)?;
        let mut st = Dop853Stepper::<D> {
            rtol,
            atol,
            initial_step,
            max_step,
            max_steps: self.max_steps,
            t: 0.0,
            y: zeros(dim),
            t_end: 0.0,
            dir: 1.0,
            absh: 0.0,
            hmax: 0.0,
            h: 0.0,
            t_old: 0.0,
            y_old: zeros(dim),
            k: std::array::from_fn(|_| zeros(dim)),
            k0_pending: false,
            dense_ready: false,
            f: std::array::from_fn(|_| zeros(dim)),
            y_new: zeros(dim),
            work: std::array::from_fn(|_| zeros(dim)),
        };
        drive(&mut st, rhs, y0, span, self.dense)
    }
}

struct Dop853Stepper<D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    rtol: OVector<f64, D>,
    atol: OVector<f64, D>,
    initial_step: Option<f64>,
    max_step: Option<f64>,
    max_steps: usize,
    t: f64,
    y: OVector<f64, D>,
    t_end: f64,
    dir: f64,
    absh: f64,
    hmax: f64,
    h: f64,
    t_old: f64,
    y_old: OVector<f64, D>,
    /// Stages 1..13 of the last step, and 14..16 once the dense output is built.
    k: [OVector<f64, D>; 16],
    k0_pending: bool,
    dense_ready: bool,
    /// Dense-output coefficients F_0..F_6 of the last step.
    f: [OVector<f64, D>; 7],
    /// Work: the attempt's end state; a stage point, a stage sum, the error scale.
    y_new: OVector<f64, D>,
    work: [OVector<f64, D>; 3],
}

const SAFE: f64 = 0.9;
const FAC_MIN: f64 = 0.333;
const FAC_MAX: f64 = 6.0;

impl<D: Dim> Dop853Stepper<D>
where
    DefaultAllocator: Allocator<D>,
{
    fn build_dense<F: Field<D>>(&mut self, rhs: &mut F, stats: &mut Stats) {
        if self.dense_ready {
            return;
        }
        let h = self.h;
        let [yi, acc, _] = &mut self.work;
        for s in 0..3 {
            let i = 13 + s;
            combine_into(acc, &DOP853_DENSE.a[s][..i], &self.k[..i]);
            step_point(yi, &self.y_old, acc, h);
            rhs.eval_into(self.t_old + DOP853_DENSE.c[s] * h, yi, &mut self.k[i]);
        }
        stats.rhs_evals += 3;
        let [f0, f1, f2, rest @ ..] = &mut self.f;
        // F_0 = y - y_old, F_1 = h k_1 - F_0, F_2 = 2 F_0 - h (k_13 + k_1)
        zip2(f0, &self.y, &self.y_old, |o, a, b| *o = a - b);
        zip2(f1, &self.k[0], &*f0, |o, k, dy| *o = k * h - dy);
        for ((o, dy), (k12, k0)) in f2
            .as_mut_slice()
            .iter_mut()
            .zip(f0.as_slice().iter())
            .zip(self.k[12].as_slice().iter().zip(self.k[0].as_slice().iter()))
        {
            *o = dy * 2.0 - (k12 + k0) * h;
        }
        for (r, fr) in rest.iter_mut().enumerate() {
            combine_into(acc, &DOP853_DENSE.d[r], &self.k);
            zip1(fr, &*acc, |o, a| *o = a * h);
        }
        self.dense_ready = true;
    }
}

impl<D: Dim> Stepper<D> for Dop853Stepper<D>
where
    DefaultAllocator: Allocator<D>,
{
    fn begin<F: Field<D>>(
        &mut self,
        rhs: &mut F,
        t: f64,
        y: &OVector<f64, D>,
        t_end: f64,
        _hint: f64,
        stats: &mut Stats,
    ) -> Result<(), OdeError> {
        let span = (t_end - t).abs();
        self.t = t;
        self.y.copy_from(y);
        self.t_end = t_end;
        self.dir = (t_end - t).signum();
        rhs.eval_into(t, y, &mut self.k[0]);
        stats.rhs_evals += 1;
        if !is_finite(&self.k[0]) {
            return Err(OdeError::NonFinite { t });
        }
        self.k0_pending = false;
        let hmin = 16.0 * eps(t);
        self.hmax = self.max_step.unwrap_or(span).min(span);
        self.absh = match self.initial_step {
            Some(h0) => self.hmax.min(hmin.max(h0)),
            None => hairer_initial_step(
                rhs,
                t,
                y,
                &self.k[0],
                self.dir,
                self.hmax,
                &self.rtol,
                &self.atol,
                8,
                stats,
                &mut self.work,
            )
            .max(hmin),
        };
        Ok(())
    }

    fn step<F: Field<D>>(&mut self, rhs: &mut F, stats: &mut Stats) -> Result<bool, OdeError> {
        if self.k0_pending {
            let (head, tail) = self.k.split_at_mut(12);
            std::mem::swap(&mut head[0], &mut tail[0]);
            self.k0_pending = false;
        }
        let t = self.t;
        let hmin = 16.0 * eps(t);
        let mut rejected = false;
        let mut last_nonfinite = false;
        loop {
            check_attempts(stats, self.max_steps, t)?;
            self.absh = self.absh.min(self.hmax);
            if self.absh < hmin {
                return Err(if last_nonfinite {
                    OdeError::NonFinite { t }
                } else {
                    OdeError::StepSizeTooSmall { t, h: self.absh }
                });
            }
            let mut h = self.dir * self.absh;
            let done = self.dir * (t + 1.01 * h - self.t_end) >= 0.0;
            if done {
                h = self.t_end - t;
            }
            let [yi, acc, sc] = &mut self.work;
            stages(&T.a, &T.c, rhs, t, &self.y, h, &mut self.k[..13], yi, acc, 1..12);
            let t_new = if done { self.t_end } else { t + h };
            let h = t_new - t;
            combine_into(acc, &T.b[..12], &self.k[..12]);
            step_point(&mut self.y_new, &self.y, acc, h);
            rhs.eval_into(t_new, &self.y_new, &mut self.k[12]);
            stats.rhs_evals += 12;

            // sc = atol + rtol max(|y|, |y_new|); e5, e3 = |e^T k / sc|^2
            for ((o, (a, r)), (yv, yn)) in sc
                .as_mut_slice()
                .iter_mut()
                .zip(self.atol.as_slice().iter().zip(self.rtol.as_slice().iter()))
                .zip(self.y.as_slice().iter().zip(self.y_new.as_slice().iter()))
            {
                *o = a + r * yv.abs().max(yn.abs());
            }
            combine_into(acc, &T.e, &self.k[..13]);
            zip2(yi, &*acc, &*sc, |o, e, s| *o = e / s);
            let e5 = norm_sq(yi);
            combine_into(acc, &DOP853_E3, &self.k[..13]);
            zip2(yi, &*acc, &*sc, |o, e, s| *o = e / s);
            let e3 = norm_sq(yi);
            let err = if e5 == 0.0 && e3 == 0.0 {
                0.0
            } else {
                h.abs() * e5 / ((e5 + 0.01 * e3) * self.y.len() as f64).sqrt()
            };
            let nonfinite = !err.is_finite() || !is_finite(&self.y_new) || !is_finite(&self.k[12]);
            let fac11 = err.powf(1.0 / 8.0);
            if !nonfinite && err <= 1.0 {
                let fac = (fac11 / SAFE).clamp(1.0 / FAC_MAX, 1.0 / FAC_MIN);
                let mut absh_new = h.abs() / fac;
                if rejected {
                    absh_new = absh_new.min(h.abs());
                }
                stats.steps += 1;
                self.t_old = t;
                std::mem::swap(&mut self.y_old, &mut self.y);
                std::mem::swap(&mut self.y, &mut self.y_new);
                self.h = h;
                self.t = t_new;
                self.absh = absh_new;
                self.k0_pending = true;
                self.dense_ready = false;
                return Ok(done);
            }
            stats.rejected += 1;
            rejected = true;
            last_nonfinite = nonfinite;
            let shrink = if nonfinite {
                1.0 / FAC_MIN
            } else {
                (fac11 / SAFE).min(1.0 / FAC_MIN)
            };
            self.absh = h.abs() / shrink;
        }
    }

    fn t(&self) -> f64 {
        self.t
    }

    fn y(&self) -> &OVector<f64, D> {
        &self.y
    }

    fn interpolate<F: Field<D>>(&mut self, rhs: &mut F, t: f64, stats: &mut Stats) -> OVector<f64, D> {
        self.build_dense(rhs, stats);
        dop853_eval(t, self.t_old, self.h, &self.y_old, &self.f)
    }

    fn segment<F: Field<D>>(&mut self, rhs: &mut F, stats: &mut Stats) -> OSegment<D> {
        self.build_dense(rhs, stats);
        OSegment::Dop853 {
            t0: self.t_old,
            h: self.h,
            y0: self.y_old.clone(),
            f: self.f.clone(),
        }
    }
}
