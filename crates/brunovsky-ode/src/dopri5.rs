//! Adaptive Dormand–Prince 5(4), with a standard (Hairer) step control and
//! an ode45-compatible one.

use nalgebra::allocator::Allocator;
use nalgebra::{DVector, DefaultAllocator, Dim, OVector, SVector};

use crate::driver::{
    Stepper, check_attempts, check_step_options, drive, eps, is_finite, norm_sq, zeros, zip2,
};
use crate::rhs::{DynField, Field, FixedField};
use crate::solution::{OSegment, OSolution, Stats, ntrp45};
use crate::span::OSpan;
use crate::tableau::DORMAND_PRINCE_45 as DP;
use crate::{DSolution, DSpan, DynRhs, Integrator, OdeError, Rhs, Solution, Span, Tolerance};

/// Default limit on step attempts for the adaptive methods.
pub const DEFAULT_MAX_STEPS: usize = 1_000_000;

/// How the step size is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StepControl {
    /// Hairer's `dopri5` control (Hairer, Nørsett & Wanner, *Solving ODE I*,
    /// II.4 and II.5): error norm
    /// $\mathrm{err} = \sqrt{\tfrac1N \sum_i \big(h\,(e^\top k)_i / sc_i\big)^2}$,
    /// $sc_i = atol_i + rtol_i \max(|y_i|, |y_{new,i}|)$, accepted when
    /// $\mathrm{err} \le 1$; PI step update $h_{new} = h / \mathrm{fac}$ with
    /// $\mathrm{fac} = \mathrm{clamp}(\mathrm{err}^{0.17} / (0.9\,\mathrm{err}_{old}^{0.04}), 0.1, 5)$,
    /// no growth right after a rejection (the factor is formed in logarithms,
    /// $h_{new} = |h|\,\mathrm{clamp}(\exp(\ln 0.9 + 0.04 \ln \mathrm{err}_{old} - 0.17 \ln \mathrm{err}), 0.2, 10)$
    /// with $\ln \mathrm{err} = \tfrac12 \ln \mathrm{err}^2$: one `ln` and one `exp` per
    /// step, equal to the powers to a few ulps); Hairer's automatic initial step;
    /// `max_step` defaults to the interval length; the last step is stretched
    /// when $t + 1.01 h$ passes `t_end`.
    #[default]
    Standard,
    /// MATLAB's `ode45` rules, line by line (see [`DormandPrince45::ode45`]).
    Matlab,
}

/// Adaptive Dormand–Prince 5(4) (the [`DP`](crate::tableau::DORMAND_PRINCE_45)
/// tableau, FSAL: six new evaluations per attempt) with the 4th-order
/// continuous extension of [`crate::tableau::DORMAND_PRINCE_45_DENSE`] for
/// output at requested times.
///
/// Tolerances may be scalar or per component ([`Tolerance`]); in the
/// [`StepControl::Matlab`] mode `rtol` must be scalar, as MATLAB's `RelTol`.
///
/// # Examples
/// ```
/// use brunovsky_ode::{DormandPrince45, Integrator};
/// use nalgebra::Vector1;
/// let sol = DormandPrince45::new(1e-8, 1e-10)
///     .solve(&mut |_t: f64, y: &Vector1<f64>| -y, 0.0, &Vector1::new(1.0), 2.0)
///     .unwrap();
/// assert!((sol.y.last().unwrap()[0] - (-2.0f64).exp()).abs() < 1e-8);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct DormandPrince45 {
    /// Relative tolerance.
    pub rtol: Tolerance,
    /// Absolute tolerance.
    pub atol: Tolerance,
    /// Initial step magnitude; `None` for the automatic rule of the control.
    pub initial_step: Option<f64>,
    /// Largest step magnitude; `None` for the control's default
    /// (Standard: the interval length; Matlab: `0.1 |t_end - t0|`).
    pub max_step: Option<f64>,
    /// Limit on step attempts (accepted + rejected).
    pub max_steps: usize,
    /// Keep the dense output of every step in [`Solution::dense`].
    pub dense: bool,
    /// Step-size control.
    pub control: StepControl,
}

impl Default for DormandPrince45 {
    /// `rtol = 1e-6`, `atol = 1e-9`, standard control.
    fn default() -> Self {
        DormandPrince45::new(1e-6, 1e-9)
    }
}

impl DormandPrince45 {
    /// Standard control with scalar tolerances (validated when the integration runs).
    pub fn new(rtol: f64, atol: f64) -> Self {
        DormandPrince45 {
            rtol: Tolerance::Scalar(rtol),
            atol: Tolerance::Scalar(atol),
            initial_step: None,
            max_step: None,
            max_steps: DEFAULT_MAX_STEPS,
            dense: false,
            control: StepControl::Standard,
        }
    }

    /// MATLAB's `ode45` with default options (`odeset` empty), step for step.
    ///
    /// Each rule, as published in Shampine & Reichelt (1997) and in MATLAB's
    /// `ode45.m`/`odearguments.m`, and how it is implemented here:
    ///
    /// | MATLAB | here |
    /// |---|---|
    /// | `RelTol = 1e-3`, raised to `100*eps` if smaller | `rtol = 1e-3`, same floor |
    /// | `AbsTol = 1e-6` (scalar or vector) | `atol = 1e-6` |
    /// | `threshold = AbsTol / RelTol` | per component |
    /// | `hmax = min(abs(tf - t0), abs(MaxStep))`, `MaxStep = 0.1*(tf - t0)` | `max_step: None` means `0.1 \|t_end - t0\|` |
    /// | `htspan = abs(tspan(2) - tspan(1))` | distance from `t0` to the first output time (or to `t_end`) |
    /// | `f0 = f(t0, y0)`, counted: `nfevals = 1` | counted in `rhs_evals` |
    /// | `hmin = 16*eps(t)` (recomputed at every step) | same (`eps(t)` = spacing of doubles at `t`) |
    /// | initial step: `absh = min(hmax, htspan)`; `rh = norm(f0 ./ max(abs(y0), threshold), inf) / (0.8*rtol^(1/5))`; `if absh*rh > 1, absh = 1/rh`; `absh = max(absh, hmin)` | same |
    /// | given `InitialStep`: `absh = min(hmax, max(hmin, htry))` | `initial_step: Some(h0)` |
    /// | each step: `absh = min(hmax, max(hmin, absh))`; `if 1.1*absh >= abs(tf - t)`: `h = tf - t`, done | same |
    /// | stages `y_i = y + h .* (sum_j b_ij .* f_j)`, `t_i = t + h*a_i` | same grouping |
    /// | `tnew = t + h` (`= tf` when done); `h = tnew - t` ("purify"); `ynew`, `f7 = f(tnew, ynew)`; `nfevals += 6` | same |
    /// | `err = absh * norm((f*E) ./ max(max(abs(y), abs(ynew)), threshold), inf)` | same |
    /// | failure (`err > rtol`): `nfailed += 1`; if `absh <= hmin`: stop ("tolerance not met") | [`OdeError::StepSizeTooSmall`] |
    /// | first failure: `absh = max(hmin, absh * max(0.1, 0.8*(rtol/err)^(1/5)))`; later failures: `absh = max(hmin, 0.5*absh)`; `done = false` | same |
    /// | success: `nsteps += 1`; output at `tspan` points in `(t, tnew]` through `ntrp45` (the value `ynew` itself when `tspan(k) == tnew`) | same, with MATLAB's `BI` matrix |
    /// | after a success without failure: `temp = 1.25*(err/rtol)^(1/5)`; `absh = absh/temp` if `temp > 0.2`, else `5*absh`; no change after a failure | same |
    /// | FSAL: `f1 = f7` | same |
    ///
    /// Where this mode departs from MATLAB: a NaN error estimate counts as a
    /// failure (MATLAB accepts it, since `NaN > rtol` is false); a tolerance
    /// that cannot be met is an error rather than a warning with a partial
    /// result; a two-point `tspan` gives no `Refine` points.
    ///
    /// # Examples
    /// ```
    /// use brunovsky_ode::{DormandPrince45, Integrator};
    /// use nalgebra::Vector1;
    /// let tspan: Vec<f64> = (0..=10).map(|i| i as f64 * 0.1).collect();
    /// let sol = DormandPrince45::ode45()
    ///     .solve_at(&mut |_t: f64, y: &Vector1<f64>| -y, &tspan, &Vector1::new(1.0))
    ///     .unwrap();
    /// assert_eq!(sol.t.len(), 11);
    /// assert!((sol.y[10][0] - (-1.0f64).exp()).abs() < 1e-5);
    /// // One f0 evaluation plus six per attempt, as MATLAB's nfevals.
    /// assert_eq!(sol.stats.rhs_evals, 1 + 6 * (sol.stats.steps + sol.stats.rejected));
    /// ```
    pub fn ode45() -> Self {
        DormandPrince45 {
            rtol: Tolerance::Scalar(1e-3),
            atol: Tolerance::Scalar(1e-6),
            initial_step: None,
            max_step: None,
            max_steps: DEFAULT_MAX_STEPS,
            dense: false,
            control: StepControl::Matlab,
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

impl Integrator for DormandPrince45 {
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

impl DormandPrince45 {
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
        let mut rtol = self.rtol.to_vector("rtol", dim)?;
        let atol = self.atol.to_vector("atol", dim)?;
        if self.control == StepControl::Matlab {
            if let Tolerance::PerComponent(v) = &self.rtol {
                return Err(OdeError::ScalarRtolRequired { len: v.len() });
            }
            // odearguments: RelTol below 100*eps is raised to 100*eps.
            let floor = 100.0 * f64::EPSILON;
            rtol.iter_mut().for_each(|r| *r = r.max(floor));
        }
        let (initial_step, max_step) = check_step_options(self.initial_step, self.max_step, self.max_steps)?;
        let threshold = atol.component_div(&rtol);
        let mut st = Dp45Stepper::<D> {
            control: self.control,
            rtol,
            atol,
            threshold,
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
            ln_facold: FACOLD_MIN.ln(),
            t_old: 0.0,
            y_old: zeros(dim),
            k: std::array::from_fn(|_| zeros(dim)),
            k0_pending: false,
            y_new: zeros(dim),
            fe: zeros(dim),
            work: std::array::from_fn(|_| zeros(dim)),
        };
        drive(&mut st, rhs, y0, span, self.dense)
    }
}

struct Dp45Stepper<D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    control: StepControl,
    rtol: OVector<f64, D>,
    atol: OVector<f64, D>,
    threshold: OVector<f64, D>,
    initial_step: Option<f64>,
    max_step: Option<f64>,
    max_steps: usize,
    /// Current time and state; `k[0]` holds f(t, y) between steps.
    t: f64,
    y: OVector<f64, D>,
    t_end: f64,
    dir: f64,
    /// Magnitude of the next step to try.
    absh: f64,
    hmax: f64,
    /// Signed size of the last accepted step.
    h: f64,
    /// Standard control: $\ln \max(\mathrm{err}_{old}, 10^{-4})$ of the last
    /// accepted step (PI memory).
    ln_facold: f64,
    t_old: f64,
    y_old: OVector<f64, D>,
    /// Stages of the last accepted step (k[6] = f(t, y) after it).
    k: [OVector<f64, D>; 7],
    /// `k[6]` must move to `k[0]` before the next step (FSAL). Done lazily so
    /// that `k` describes the last accepted step until then.
    k0_pending: bool,
    /// Work: the attempt's end state, its error combination $e^\top k$, and
    /// three more (stage point, error ratios, initial-step rule).
    y_new: OVector<f64, D>,
    fe: OVector<f64, D>,
    work: [OVector<f64, D>; 3],
}

/// Hairer's constants for dopri5.
const SAFE: f64 = 0.9;
const BETA: f64 = 0.04;
const FAC_MIN: f64 = 0.2; // step may shrink to 1/5 ...
const FAC_MAX: f64 = 10.0; // ... and grow 10-fold
/// The exponent of the error in the PI step factor, $1/5 - 0.75\,\beta$.
const EXPO1: f64 = 0.2 - BETA * 0.75;
/// The floor of the remembered error.
const FACOLD_MIN: f64 = 1e-4;

/// The standard control's step growth after an accepted step with error
/// `err` when the last accepted one had `facold` (both as natural logarithms):
/// $1/\mathrm{clamp}(\mathrm{err}^{0.17} / (0.9\,\mathrm{facold}^{0.04}), 0.1, 5)$, formed as
/// $\mathrm{clamp}(\exp(\ln 0.9 + 0.04 \ln \mathrm{facold} - 0.17 \ln \mathrm{err}), 0.2, 10)$.
#[inline]
fn pi_growth(ln_err: f64, ln_facold: f64) -> f64 {
    (SAFE.ln() + BETA * ln_facold - EXPO1 * ln_err)
        .exp()
        .clamp(FAC_MIN, FAC_MAX)
}

/// The standard control's step factor after a rejected step with finite
/// error `err` (as its natural logarithm):
/// $1/\min(\mathrm{err}^{0.17} / 0.9, 5)$, formed as $\max(\exp(\ln 0.9 - 0.17 \ln \mathrm{err}), 0.2)$.
#[inline]
fn rejection_shrink(ln_err: f64) -> f64 {
    (SAFE.ln() - EXPO1 * ln_err).exp().max(FAC_MIN)
}

/// Hairer's automatic initial step (`hinit` of dopri5/dop853) for a method of
/// order `order`; costs one evaluation. `work` holds three vectors of the
/// state's dimension (overwritten).
#[allow(clippy::too_many_arguments)]
pub(crate) fn hairer_initial_step<D: Dim, F: Field<D>>(
    rhs: &mut F,
    t: f64,
    y: &OVector<f64, D>,
    f0: &OVector<f64, D>,
    dir: f64,
    hmax: f64,
    rtol: &OVector<f64, D>,
    atol: &OVector<f64, D>,
    order: i32,
    stats: &mut Stats,
    work: &mut [OVector<f64, D>; 3],
) -> f64
where
    DefaultAllocator: Allocator<D>,
{
    let [sk, tmp, f1] = work;
    for ((s, (a, r)), yv) in sk
        .as_mut_slice()
        .iter_mut()
        .zip(atol.as_slice().iter().zip(rtol.as_slice().iter()))
        .zip(y.as_slice().iter())
    {
        *s = a + r * yv.abs();
    }
    let sk = &*sk;
    zip2(tmp, f0, sk, |o, f, s| *o = f / s);
    let dnf = norm_sq(tmp);
    zip2(tmp, y, sk, |o, yv, s| *o = yv / s);
    let dny = norm_sq(tmp);
    let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        (dny / dnf).sqrt() * 0.01
    };
    h = h.min(hmax);
    let dh = dir * h;
    zip2(tmp, y, f0, |o, yv, f| *o = yv + f * dh);
    rhs.eval_into(t + dir * h, tmp, f1);
    stats.rhs_evals += 1;
    for ((o, (a, b)), s) in tmp
        .as_mut_slice()
        .iter_mut()
        .zip(f1.as_slice().iter().zip(f0.as_slice().iter()))
        .zip(sk.as_slice().iter())
    {
        *o = (a - b) / s;
    }
    let der2 = norm_sq(tmp).sqrt() / h;
    let der12 = der2.abs().max(dnf.sqrt());
    let h1 = if der12.is_nan() || der12 <= 1e-15 {
        (h * 1e-3).max(1e-6)
    } else {
        (0.01 / der12).powf(1.0 / order as f64)
    };
    (100.0 * h).min(h1).min(hmax)
}

impl<D: Dim> Stepper<D> for Dp45Stepper<D>
where
    DefaultAllocator: Allocator<D>,
{
    fn begin<F: Field<D>>(
        &mut self,
        rhs: &mut F,
        t: f64,
        y: &OVector<f64, D>,
        t_end: f64,
        hint: f64,
        stats: &mut Stats,
    ) -> Result<(), OdeError> {
        let span = (t_end - t).abs();
        self.t = t;
        self.y.copy_from(y);
        self.t_end = t_end;
        self.dir = (t_end - t).signum();
        self.ln_facold = FACOLD_MIN.ln();
        rhs.eval_into(t, y, &mut self.k[0]);
        stats.rhs_evals += 1;
        if !is_finite(&self.k[0]) {
            return Err(OdeError::NonFinite { t });
        }
        self.k0_pending = false;
        let hmin = 16.0 * eps(t);
        match self.control {
            StepControl::Matlab => {
                // odearguments: hmax = min(|tf - t0|, |MaxStep|), MaxStep = 0.1 (tf - t0).
                self.hmax = span.min(self.max_step.unwrap_or(0.1 * span));
                self.absh = match self.initial_step {
                    Some(htry) => self.hmax.min(hmin.max(htry)),
                    None => {
                        let rtol = self.rtol[0];
                        let mut absh = self.hmax.min(hint);
                        let r = &mut self.work[0];
                        for ((o, f), (yv, th)) in r
                            .as_mut_slice()
                            .iter_mut()
                            .zip(self.k[0].as_slice().iter())
                            .zip(y.as_slice().iter().zip(self.threshold.as_slice().iter()))
                        {
                            *o = f / yv.abs().max(*th);
                        }
                        let rh = r.amax() / (0.8 * rtol.powf(0.2));
                        if absh * rh > 1.0 {
                            absh = 1.0 / rh;
                        }
                        absh.max(hmin)
                    }
                };
            }
            StepControl::Standard => {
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
                        5,
                        stats,
                        &mut self.work,
                    )
                    .max(hmin),
                };
            }
        }
        Ok(())
    }

    fn step<F: Field<D>>(&mut self, rhs: &mut F, stats: &mut Stats) -> Result<bool, OdeError> {
        if self.k0_pending {
            let [k0, .., k6] = &mut self.k;
            std::mem::swap(k0, k6);
            self.k0_pending = false;
        }
        match self.control {
            StepControl::Matlab => self.step_matlab(rhs, stats),
            StepControl::Standard => self.step_standard(rhs, stats),
        }
    }

    fn t(&self) -> f64 {
        self.t
    }

    fn y(&self) -> &OVector<f64, D> {
        &self.y
    }

    fn interpolate<F: Field<D>>(&mut self, _rhs: &mut F, t: f64, _stats: &mut Stats) -> OVector<f64, D> {
        ntrp45(t, self.t_old, self.h, &self.y_old, &self.k)
    }

    fn segment<F: Field<D>>(&mut self, _rhs: &mut F, _stats: &mut Stats) -> OSegment<D> {
        OSegment::Dp45 {
            t0: self.t_old,
            h: self.h,
            y0: self.y_old.clone(),
            k: self.k.clone(),
        }
    }
}

impl<D: Dim> Dp45Stepper<D>
where
    DefaultAllocator: Allocator<D>,
{
    /// One attempt from (t, y) with signed step `h`, `k[0] = f(t, y)`:
    /// fills `k[1..7]`, `y_new` and `fe` $= e^\top k$, returns `(t_new, h_purified)`.
    ///
    /// The stages are written out with the tableau's entries at constant
    /// indices (so they fold to constants and the zeros vanish); the sums
    /// run in MATLAB's order, `y + h .* (b_i1 .* f1 + b_i2 .* f2 + ...)`,
    /// component by component into the work vector `work[0]`.
    #[inline]
    fn attempt<F: Field<D>>(&mut self, rhs: &mut F, h: f64, last: bool, stats: &mut Stats) -> (f64, f64) {
        const A: [[f64; 7]; 7] = DP.a;
        const C: [f64; 7] = DP.c;
        const B: [f64; 7] = DP.b;
        const E: [f64; 7] = DP.e;
        let t = self.t;
        let n = self.y.len();
        /// `$out[i] = $e` for every component `i`, with `$k[j]` the j-th stage's
        /// slice (all cut to `n` so the indexing needs no checks).
        macro_rules! fill {
            ($out:expr, |$i:ident, $y:ident, $k:ident| $e:expr) => {{
                let $y = &self.y.as_slice()[..n];
                let ks = &self.k;
                let $k: [&[f64]; 7] = std::array::from_fn(|j| &ks[j].as_slice()[..n]);
                let out = &mut $out.as_mut_slice()[..n];
                for $i in 0..n {
                    out[$i] = $e;
                }
            }};
        }
        let yi = &mut self.work[0];
        fill!(yi, |i, y, k| y[i] + (k[0][i] * A[1][0]) * h);
        rhs.eval_into(t + h * C[1], &self.work[0], &mut self.k[1]);
        let yi = &mut self.work[0];
        fill!(yi, |i, y, k| y[i] + (k[0][i] * A[2][0] + k[1][i] * A[2][1]) * h);
        rhs.eval_into(t + h * C[2], &self.work[0], &mut self.k[2]);
        let yi = &mut self.work[0];
        fill!(yi, |i, y, k| y[i]
            + (k[0][i] * A[3][0] + k[1][i] * A[3][1] + k[2][i] * A[3][2]) * h);
        rhs.eval_into(t + h * C[3], &self.work[0], &mut self.k[3]);
        let yi = &mut self.work[0];
        fill!(yi, |i, y, k| y[i]
            + (k[0][i] * A[4][0]
                + k[1][i] * A[4][1]
                + k[2][i] * A[4][2]
                + k[3][i] * A[4][3])
                * h);
        rhs.eval_into(t + h * C[4], &self.work[0], &mut self.k[4]);
        let yi = &mut self.work[0];
        fill!(yi, |i, y, k| y[i]
            + (k[0][i] * A[5][0]
                + k[1][i] * A[5][1]
                + k[2][i] * A[5][2]
                + k[3][i] * A[5][3]
                + k[4][i] * A[5][4])
                * h);
        rhs.eval_into(t + h * C[5], &self.work[0], &mut self.k[5]);
        let t_new = if last { self.t_end } else { t + h };
        let h = t_new - t;
        // b_2 = 0 and b_7 = 0.
        let y_new = &mut self.y_new;
        fill!(y_new, |i, y, k| y[i]
            + (k[0][i] * B[0]
                + k[2][i] * B[2]
                + k[3][i] * B[3]
                + k[4][i] * B[4]
                + k[5][i] * B[5])
                * h);
        rhs.eval_into(t_new, &self.y_new, &mut self.k[6]);
        stats.rhs_evals += 6;
        // e_2 = 0.
        let fe = &mut self.fe;
        fill!(fe, |i, _y, k| k[0][i] * E[0]
            + k[2][i] * E[2]
            + k[3][i] * E[3]
            + k[4][i] * E[4]
            + k[5][i] * E[5]
            + k[6][i] * E[6]);
        (t_new, h)
    }

    /// Accept the attempt in `y_new` (its buffers trade places; nothing is copied).
    fn accept(&mut self, t_new: f64, h: f64, stats: &mut Stats) {
        stats.steps += 1;
        self.t_old = self.t;
        std::mem::swap(&mut self.y_old, &mut self.y);
        std::mem::swap(&mut self.y, &mut self.y_new);
        self.h = h;
        self.t = t_new;
    }

    fn step_matlab<F: Field<D>>(&mut self, rhs: &mut F, stats: &mut Stats) -> Result<bool, OdeError> {
        let rtol = self.rtol[0];
        let pow = 0.2;
        let t = self.t;
        let hmin = 16.0 * eps(t);
        self.absh = self.hmax.min(hmin.max(self.absh));
        let mut h = self.dir * self.absh;
        let mut done = false;
        // Stretch the step if within 10% of t_end - t.
        if 1.1 * self.absh >= (self.t_end - t).abs() {
            h = self.t_end - t;
            self.absh = h.abs();
            done = true;
        }
        let mut nofailed = true;
        loop {
            check_attempts(stats, self.max_steps, t)?;
            let (t_new, hp) = self.attempt(rhs, h, done, stats);
            // err = absh * max_i |fe_i| / max(|y_i|, |y_new,i|, threshold_i)
            let r = &mut self.work[1];
            for (((o, f), (yv, yn)), th) in r
                .as_mut_slice()
                .iter_mut()
                .zip(self.fe.as_slice().iter())
                .zip(self.y.as_slice().iter().zip(self.y_new.as_slice().iter()))
                .zip(self.threshold.as_slice().iter())
            {
                *o = f / yv.abs().max(yn.abs()).max(*th);
            }
            let err = self.absh * r.amax();
            let nonfinite = !err.is_finite() || !is_finite(&self.y_new) || !is_finite(&self.k[6]);
            if nonfinite || err > rtol {
                stats.rejected += 1;
                if self.absh <= hmin {
                    return Err(if nonfinite {
                        OdeError::NonFinite { t }
                    } else {
                        OdeError::StepSizeTooSmall { t, h: self.absh }
                    });
                }
                if nofailed && !nonfinite {
                    nofailed = false;
                    self.absh = hmin.max(self.absh * (0.8 * (rtol / err).powf(pow)).max(0.1));
                } else {
                    nofailed = false;
                    self.absh = hmin.max(0.5 * self.absh);
                }
                h = self.dir * self.absh;
                done = false;
                continue;
            }
            self.accept(t_new, hp, stats);
            if nofailed {
                let temp = 1.25 * (err / rtol).powf(pow);
                if temp > 0.2 {
                    self.absh /= temp;
                } else {
                    self.absh *= 5.0;
                }
            }
            self.k0_pending = true;
            return Ok(done);
        }
    }

    fn step_standard<F: Field<D>>(&mut self, rhs: &mut F, stats: &mut Stats) -> Result<bool, OdeError> {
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
            let (t_new, hp) = self.attempt(rhs, h, done, stats);
            // err = sqrt(sum_i (h fe_i / sc_i)^2 / n), sc = atol + rtol max(|y|, |y_new|)
            let r = &mut self.work[1];
            for (((o, f), (yv, yn)), (a, rt)) in r
                .as_mut_slice()
                .iter_mut()
                .zip(self.fe.as_slice().iter())
                .zip(self.y.as_slice().iter().zip(self.y_new.as_slice().iter()))
                .zip(self.atol.as_slice().iter().zip(self.rtol.as_slice().iter()))
            {
                *o = (f * hp) / (a + rt * yv.abs().max(yn.abs()));
            }
            let mean_sq = norm_sq(r) / r.len() as f64;
            let err = mean_sq.sqrt();
            let nonfinite = !err.is_finite() || !is_finite(&self.y_new) || !is_finite(&self.k[6]);
            // Hairer's step factor in logarithms, h_new = |h| / fac with
            // fac = clamp(err^EXPO1 / (SAFE facold^BETA), 1/FAC_MAX, 1/FAC_MIN), as
            // |h| clamp(exp(ln SAFE + BETA ln facold - EXPO1 ln err), FAC_MIN, FAC_MAX): one ln and
            // one exp per step where the powers take two pow calls and three divisions (the same
            // factor to a few ulps). ln err is taken from the mean square (the square root only
            // decides acceptance), so the step-size chain from the last stage to the next step
            // has no sqrt, pow or division in it. err = 0 gives ln err = -inf and the largest
            // growth, as err^0.17 = 0 does.
            let ln_err = 0.5 * mean_sq.ln();
            if !nonfinite && err <= 1.0 {
                let mut absh_new = hp.abs() * pi_growth(ln_err, self.ln_facold);
                if rejected {
                    absh_new = absh_new.min(hp.abs());
                }
                self.ln_facold = ln_err.max(FACOLD_MIN.ln());
                self.accept(t_new, hp, stats);
                self.absh = absh_new;
                self.k0_pending = true;
                return Ok(done);
            }
            stats.rejected += 1;
            rejected = true;
            last_nonfinite = nonfinite;
            self.absh = if nonfinite {
                hp.abs() / (1.0 / FAC_MIN)
            } else {
                hp.abs() * rejection_shrink(ln_err)
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The step factors in logarithms against Hairer's powers and divisions,
    /// over errors from 1e-14 to 1e3 and remembered errors from 1e-4 to 1.
    /// Error model: the exponent of `exp` is a sum of three terms of size at
    /// most 6 with relative rounding eps each (absolute error <= ~4e-15),
    /// and each side rounds ~4 more times, so they agree to 16 eps relative
    /// (measured: 2.9 eps);
    /// a wrong constant or sign misses by far more.
    #[test]
    fn log_domain_factors_match_the_powers() {
        let tol = 16.0 * f64::EPSILON;
        let mut worst: f64 = 0.0;
        for i in 0..=340 {
            let err = 10f64.powf(-14.0 + 0.05 * i as f64);
            // rejected steps (err > 1): |h| / min(err^0.17 / SAFE, 1/FAC_MIN)
            if err > 1.0 {
                let want = 1.0 / (err.powf(0.2 - BETA * 0.75) / SAFE).min(1.0 / FAC_MIN);
                let got = rejection_shrink(0.5 * (err * err).ln());
                worst = worst.max((got - want).abs() / want);
                continue;
            }
            for j in 0..=8 {
                let facold = 10f64.powf(-0.5 * j as f64);
                let fac = (err.powf(0.2 - BETA * 0.75) / facold.powf(BETA) / SAFE)
                    .clamp(1.0 / FAC_MAX, 1.0 / FAC_MIN);
                let want = 1.0 / fac;
                let got = pi_growth(0.5 * (err * err).ln(), facold.ln());
                worst = worst.max((got - want).abs() / want);
            }
        }
        assert!(worst <= tol, "largest relative difference {worst:e} > {tol:e}");
    }

    /// The limits: growth at most FAC_MAX (also for err = 0, ln = -inf),
    /// shrink at least FAC_MIN (also for a huge error).
    #[test]
    fn log_domain_factors_are_clamped() {
        assert_eq!(pi_growth(f64::NEG_INFINITY, FACOLD_MIN.ln()), FAC_MAX);
        assert!((pi_growth(0.0, 0.0) - SAFE).abs() <= 2.0 * f64::EPSILON);
        assert_eq!(rejection_shrink(1e6), FAC_MIN);
        assert!(rejection_shrink(0.0) <= SAFE * (1.0 + f64::EPSILON));
    }
}
