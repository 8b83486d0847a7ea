//! Fixed-step explicit Runge–Kutta methods.

use nalgebra::allocator::Allocator;
use nalgebra::{DVector, DefaultAllocator, Dim, OVector, SVector};

use crate::driver::{
    Stepper, check_attempts, check_step, combine_into, drive, is_finite, stages, step_point, zeros,
};
use crate::rhs::{DynField, Field, FixedField};
use crate::solution::{OSegment, OSolution, Stats, hermite_eval};
use crate::span::OSpan;
use crate::tableau::{DORMAND_PRINCE_45, RK4, Tableau};
use crate::{DSolution, DSpan, DynRhs, Integrator, OdeError, Rhs, Solution, Span};

/// Default limit on steps for the fixed-step methods.
pub const DEFAULT_MAX_STEPS_FIXED: usize = 100_000_000;

/// Any explicit Runge–Kutta tableau run with a fixed step `dt`.
///
/// The step points of each interval `[a, b]` (between `t0`, breakpoints and
/// `t_end`) are $t_k = a + k\,dt$, not accumulated sums; the last step is
/// shortened to end exactly at `b` (and a remainder below `1e-9 dt` is merged
/// into the previous step instead of taking a sliver step).
/// Output at requested times uses cubic Hermite interpolation with the
/// slopes at both step ends (third order; free, since the end slope is the
/// next step's first stage). Work: `1 + (S - fsal) * steps` evaluations.
///
/// # Examples
/// ```
/// use brunovsky_ode::{FixedStep, Integrator, tableau::DORMAND_PRINCE_45};
/// use nalgebra::Vector1;
/// let dp5 = FixedStep::new(DORMAND_PRINCE_45, 0.1);
/// let sol = dp5.solve(&mut |_t: f64, y: &Vector1<f64>| -y, 0.0, &Vector1::new(1.0), 1.0).unwrap();
/// assert!((sol.y.last().unwrap()[0] - (-1.0f64).exp()).abs() < 1e-8);
/// assert_eq!(sol.stats.rhs_evals, 1 + 6 * 10);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct FixedStep<const S: usize> {
    /// The method.
    pub tableau: Tableau<S>,
    /// Step size (> 0; the sign follows the direction of integration).
    pub dt: f64,
    /// Limit on the number of steps.
    pub max_steps: usize,
    /// Keep the dense output (cubic Hermite segments).
    pub dense: bool,
}

impl<const S: usize> FixedStep<S> {
    /// Run `tableau` with step `dt`.
    pub fn new(tableau: Tableau<S>, dt: f64) -> Self {
        FixedStep {
            tableau,
            dt,
            max_steps: DEFAULT_MAX_STEPS_FIXED,
            dense: false,
        }
    }

    /// Keep the dense output.
    pub fn with_dense(mut self, dense: bool) -> Self {
        self.dense = dense;
        self
    }

    /// Set the step limit.
    pub fn with_max_steps(mut self, max_steps: usize) -> Self {
        self.max_steps = max_steps;
        self
    }
}

/// The classical fourth-order Runge–Kutta method with fixed step `dt`
/// ([`RK4`] tableau): four evaluations per step, global error $O(dt^4)$.
///
/// # Examples
/// ```
/// use brunovsky_ode::{Integrator, Rk4};
/// use nalgebra::Vector2;
/// // Harmonic oscillator x'' = -x from (1, 0): x(t) = cos t.
/// let mut f = |_t: f64, y: &Vector2<f64>| Vector2::new(y[1], -y[0]);
/// let sol = Rk4::new(0.01).solve(&mut f, 0.0, &Vector2::new(1.0, 0.0), 1.0).unwrap();
/// let (t, y) = sol.last().unwrap();
/// assert_eq!(t, 1.0);
/// assert!((y[0] - 1.0f64.cos()).abs() < 1e-9);
/// assert_eq!(sol.stats.steps, 100);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Rk4 {
    /// Step size (> 0).
    pub dt: f64,
    /// Limit on the number of steps.
    pub max_steps: usize,
    /// Keep the dense output (cubic Hermite segments).
    pub dense: bool,
}

impl Rk4 {
    /// RK4 with step `dt` (validated when the integration runs).
    pub fn new(dt: f64) -> Self {
        Rk4 {
            dt,
            max_steps: DEFAULT_MAX_STEPS_FIXED,
            dense: false,
        }
    }

    /// Keep the dense output.
    pub fn with_dense(mut self, dense: bool) -> Self {
        self.dense = dense;
        self
    }

    /// Set the step limit.
    pub fn with_max_steps(mut self, max_steps: usize) -> Self {
        self.max_steps = max_steps;
        self
    }
}

impl Rk4 {
    fn as_fixed_step(&self) -> FixedStep<4> {
        FixedStep {
            tableau: RK4,
            dt: self.dt,
            max_steps: self.max_steps,
            dense: self.dense,
        }
    }
}

impl Integrator for Rk4 {
    fn integrate<const N: usize, R: Rhs<N> + ?Sized>(
        &self,
        rhs: &mut R,
        y0: &SVector<f64, N>,
        span: Span<'_, N>,
    ) -> Result<Solution<N>, OdeError> {
        self.as_fixed_step().run(&mut FixedField(rhs), y0, span)
    }

    fn integrate_dyn<R: DynRhs + ?Sized>(
        &self,
        rhs: &mut R,
        y0: &DVector<f64>,
        span: DSpan<'_>,
    ) -> Result<DSolution, OdeError> {
        self.as_fixed_step().run(&mut DynField(rhs), y0, span)
    }
}

impl FixedStep<7> {
    /// Dormand–Prince 5(4)'s fifth-order formula with a fixed step (no error
    /// control): for convergence studies.
    pub fn dormand_prince(dt: f64) -> Self {
        FixedStep::new(DORMAND_PRINCE_45, dt)
    }
}

impl<const S: usize> Integrator for FixedStep<S> {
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

impl<const S: usize> FixedStep<S> {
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
        let dt = check_step("dt", self.dt)?;
        if self.max_steps == 0 {
            return Err(OdeError::ZeroMaxSteps);
        }
        let dim = y0.shape_generic().0;
        let mut st = FixedStepper::<S, D> {
            tab: &self.tableau,
            dt,
            max_steps: self.max_steps,
            a: 0.0,
            b: 0.0,
            dir: 1.0,
            k_index: 0,
            t: 0.0,
            y: zeros(dim),
            f: zeros(dim),
            t_old: 0.0,
            y_old: zeros(dim),
            f_old: zeros(dim),
            y_new: zeros(dim),
            f_new: zeros(dim),
            yi: zeros(dim),
            acc: zeros(dim),
            k: std::array::from_fn(|_| zeros(dim)),
        };
        drive(&mut st, rhs, y0, span, self.dense)
    }
}

struct FixedStepper<'a, const S: usize, D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    tab: &'a Tableau<S>,
    dt: f64,
    max_steps: usize,
    a: f64,
    b: f64,
    dir: f64,
    k_index: u64,
    t: f64,
    y: OVector<f64, D>,
    f: OVector<f64, D>,
    t_old: f64,
    y_old: OVector<f64, D>,
    f_old: OVector<f64, D>,
    /// Work: the attempt's end state and slope, a stage point, a stage sum.
    y_new: OVector<f64, D>,
    f_new: OVector<f64, D>,
    yi: OVector<f64, D>,
    acc: OVector<f64, D>,
    k: [OVector<f64, D>; S],
}

impl<const S: usize, D: Dim> Stepper<D> for FixedStepper<'_, S, D>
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
        self.a = t;
        self.b = t_end;
        self.dir = (t_end - t).signum();
        self.k_index = 0;
        self.t = t;
        self.y.copy_from(y);
        rhs.eval_into(t, y, &mut self.f);
        stats.rhs_evals += 1;
        if !is_finite(&self.f) {
            return Err(OdeError::NonFinite { t });
        }
        Ok(())
    }

    fn step<F: Field<D>>(&mut self, rhs: &mut F, stats: &mut Stats) -> Result<bool, OdeError> {
        check_attempts(stats, self.max_steps, self.t)?;
        self.k_index += 1;
        let mut t_new = self.a + self.dir * self.dt * self.k_index as f64;
        let reached = self.dir * (self.b - t_new) <= 1e-9 * self.dt;
        if reached {
            t_new = self.b;
        }
        let h = t_new - self.t;
        let tab = self.tab;
        self.k[0].copy_from(&self.f);
        if tab.fsal {
            stages(
                &tab.a,
                &tab.c,
                rhs,
                self.t,
                &self.y,
                h,
                &mut self.k,
                &mut self.yi,
                &mut self.acc,
                1..S - 1,
            );
            combine_into(&mut self.acc, &tab.a[S - 1][..S - 1], &self.k[..S - 1]);
            stats.rhs_evals += S - 1;
        } else {
            stages(
                &tab.a,
                &tab.c,
                rhs,
                self.t,
                &self.y,
                h,
                &mut self.k,
                &mut self.yi,
                &mut self.acc,
                1..S,
            );
            combine_into(&mut self.acc, &tab.b, &self.k);
            stats.rhs_evals += S;
        }
        step_point(&mut self.y_new, &self.y, &self.acc, h);
        rhs.eval_into(t_new, &self.y_new, &mut self.f_new);
        if !is_finite(&self.y_new) || !is_finite(&self.f_new) {
            return Err(OdeError::NonFinite { t: self.t });
        }
        stats.steps += 1;
        self.t_old = self.t;
        std::mem::swap(&mut self.y_old, &mut self.y);
        std::mem::swap(&mut self.y, &mut self.y_new);
        std::mem::swap(&mut self.f_old, &mut self.f);
        std::mem::swap(&mut self.f, &mut self.f_new);
        self.t = t_new;
        Ok(reached)
    }

    fn t(&self) -> f64 {
        self.t
    }

    fn y(&self) -> &OVector<f64, D> {
        &self.y
    }

    fn interpolate<F: Field<D>>(&mut self, _rhs: &mut F, t: f64, _stats: &mut Stats) -> OVector<f64, D> {
        hermite_eval(
            t,
            self.t_old,
            self.t - self.t_old,
            &self.y_old,
            &self.y,
            &self.f_old,
            &self.f,
        )
    }

    fn segment<F: Field<D>>(&mut self, _rhs: &mut F, _stats: &mut Stats) -> OSegment<D> {
        OSegment::Hermite {
            t0: self.t_old,
            h: self.t - self.t_old,
            y0: self.y_old.clone(),
            y1: self.y.clone(),
            f0: self.f_old.clone(),
            f1: self.f.clone(),
        }
    }
}
