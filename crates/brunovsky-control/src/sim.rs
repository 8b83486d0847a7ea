//! Closed-loop simulation plumbing: a plant $\dot x = f(t, x, u)$ and a
//! control law $u = k(t, x)$ joined into the right-hand side of
//! brunovsky-ode, either continuously or through a zero-order hold.
//!
//! - Continuous: $\dot x = f(t, x, k(t, x))$ ([`ContinuousLoop`]).
//! - Sampled with period $T$: $u(t) = k(t_j, x(t_j))$ for
//!   $t \in [t_j, t_{j+1})$, $t_j = t_0 + jT$ ([`SampledLoop`]). The sample
//!   instants are breakpoints of the integration
//!   ([`brunovsky_ode::Span::breakpoints`]): no step crosses one, the
//!   integrator calls [`brunovsky_ode::Rhs::sample`] there and restarts, so
//!   the held input is piecewise constant exactly and the integrator never
//!   straddles a jump.
//!
//! Plain closures are plants and laws: `|t, x, u| …` implements [`Plant`],
//! `|t, x| …` implements [`ControlLaw`].
//!
//! For sizes known only at run time (a system file): [`DynPlant`] ($n$, $m$, $f(t, x, u)$ in
//! place), [`DynControlLaw`] ($u(t, x)$ in place) and the one simulator [`simulate_dyn`] that
//! joins any of them on brunovsky-ode's run-time path.

use brunovsky_ode::{DSpan, DynRhs, Integrator, Rhs, Span, Stats};
use nalgebra::{DVector, SVector};

use crate::error::ControlError;

/// A plant $\dot x = f(t, x, u)$ with state in $\mathbb{R}^N$ and input in $\mathbb{R}^M$.
pub trait Plant<const N: usize, const M: usize> {
    /// $f(t, x, u)$.
    fn dynamics(&self, t: f64, x: &SVector<f64, N>, u: &SVector<f64, M>) -> SVector<f64, N>;
}

impl<F, const N: usize, const M: usize> Plant<N, M> for F
where
    F: Fn(f64, &SVector<f64, N>, &SVector<f64, M>) -> SVector<f64, N>,
{
    fn dynamics(&self, t: f64, x: &SVector<f64, N>, u: &SVector<f64, M>) -> SVector<f64, N> {
        self(t, x, u)
    }
}

/// The two-link arm's dynamics $\dot x = (\dot q, \ddot q)$, $x = (q, \dot q)$, $u = \tau$.
impl Plant<4, 2> for brunovsky_plants::TwoLinkArm<f64> {
    fn dynamics(&self, _t: f64, x: &SVector<f64, 4>, u: &SVector<f64, 2>) -> SVector<f64, 4> {
        self.xdot(x, u)
    }
}

/// A state-feedback law $u = k(t, x)$.
pub trait ControlLaw<const N: usize, const M: usize> {
    /// $k(t, x)$.
    fn control(&self, t: f64, x: &SVector<f64, N>) -> SVector<f64, M>;
}

impl<F, const N: usize, const M: usize> ControlLaw<N, M> for F
where
    F: Fn(f64, &SVector<f64, N>) -> SVector<f64, M>,
{
    fn control(&self, t: f64, x: &SVector<f64, N>) -> SVector<f64, M> {
        self(t, x)
    }
}

/// $\dot x = f(t, x, k(t, x))$ as a brunovsky-ode right-hand side
/// (`M` is the input dimension).
#[derive(Debug, Clone)]
pub struct ContinuousLoop<'a, P, C, const M: usize> {
    /// The plant.
    pub plant: &'a P,
    /// The law.
    pub law: &'a C,
}

impl<P, C, const N: usize, const M: usize> Rhs<N> for ContinuousLoop<'_, P, C, M>
where
    P: Plant<N, M>,
    C: ControlLaw<N, M>,
{
    fn eval(&mut self, t: f64, x: &SVector<f64, N>) -> SVector<f64, N> {
        let u = self.law.control(t, x);
        self.plant.dynamics(t, x, &u)
    }
}

/// $\dot x = f(t, x, u_j)$ with $u_j = k(t_j, x(t_j))$ held between samples.
/// Records every sample `(t_j, u_j)`.
#[derive(Debug, Clone)]
pub struct SampledLoop<'a, P, C, const M: usize> {
    /// The plant.
    pub plant: &'a P,
    /// The law.
    pub law: &'a C,
    /// The held input.
    pub held: SVector<f64, M>,
    /// The samples taken so far, `(t_j, u_j)`.
    pub samples: Vec<(f64, SVector<f64, M>)>,
}

impl<P, C, const N: usize, const M: usize> Rhs<N> for SampledLoop<'_, P, C, M>
where
    P: Plant<N, M>,
    C: ControlLaw<N, M>,
{
    fn eval(&mut self, t: f64, x: &SVector<f64, N>) -> SVector<f64, N> {
        self.plant.dynamics(t, x, &self.held)
    }

    fn sample(&mut self, t: f64, x: &SVector<f64, N>) {
        self.held = self.law.control(t, x);
        self.samples.push((t, self.held));
    }
}

/// A simulated closed loop: states and inputs at the output times.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedLoopRun<const N: usize, const M: usize> {
    /// Output times.
    pub t: Vec<f64>,
    /// States $x(t_i)$.
    pub x: Vec<SVector<f64, N>>,
    /// Inputs $u(t_i)$: $k(t_i, x(t_i))$ for a continuous loop; the held
    /// value in force at $t_i$ (the sample at $t_j \le t_i$) for a sampled one.
    pub u: Vec<SVector<f64, M>>,
    /// Integrator statistics.
    pub stats: Stats,
}

impl<const N: usize, const M: usize> ClosedLoopRun<N, M> {
    /// Largest Euclidean norm of the input over the output times.
    pub fn peak_input(&self) -> f64 {
        self.u.iter().map(|u| u.norm()).fold(0.0, f64::max)
    }
}

/// Simulate $\dot x = f(t, x, k(t, x))$ from `x0`, output at `tspan`
/// (MATLAB-style: at least 2 strictly monotone times).
///
/// # Errors
/// [`ControlError::Ode`] if the integrator fails.
///
/// # Examples
/// ```
/// use brunovsky_control::simulate;
/// use brunovsky_ode::{DormandPrince45, colon};
/// use nalgebra::{Vector1, Vector2};
/// // double integrator x1' = x2, x2' = u with u = -2 x1 - 3 x2: poles -1, -2
/// let plant = |_t: f64, x: &Vector2<f64>, u: &Vector1<f64>| Vector2::new(x[1], u[0]);
/// let law = |_t: f64, x: &Vector2<f64>| Vector1::new(-2.0 * x[0] - 3.0 * x[1]);
/// let tspan = colon(0.0, 0.5, 5.0).unwrap();
/// let run = simulate(&DormandPrince45::new(1e-10, 1e-12), &plant, &law, &Vector2::new(1.0, 0.0), &tspan).unwrap();
/// // x1(t) = 2 e^-t - e^-2t
/// let t = 5.0f64;
/// assert!((run.x[10][0] - (2.0 * (-t).exp() - (-2.0 * t).exp())).abs() < 1e-8);
/// ```
pub fn simulate<I, P, C, const N: usize, const M: usize>(
    solver: &I,
    plant: &P,
    law: &C,
    x0: &SVector<f64, N>,
    tspan: &[f64],
) -> Result<ClosedLoopRun<N, M>, ControlError>
where
    I: Integrator,
    P: Plant<N, M>,
    C: ControlLaw<N, M>,
{
    let mut rhs = ContinuousLoop::<P, C, M> { plant, law };
    let sol = solver.integrate(&mut rhs, x0, Span::tspan(tspan))?;
    let u = sol
        .t
        .iter()
        .zip(&sol.y)
        .map(|(&t, x)| law.control(t, x))
        .collect();
    Ok(ClosedLoopRun {
        t: sol.t,
        x: sol.y,
        u,
        stats: sol.stats,
    })
}

/// The sample instants $t_0 + jT$ strictly inside $(t_0, t_{end})$, used as
/// breakpoints (the sample at $t_0$ is taken by the integrator's start),
/// computed as MATLAB's colon `t0:T:t_end` ([`brunovsky_ode::colon`]) so
/// they coincide exactly with an output grid `colon(t0, T, t_end)`.
/// A sample within $10^{-9} T$ of $t_{end}$ is dropped (it would hold for no time).
///
/// # Errors
/// [`ControlError::InvalidParameter`] unless `period > 0` is finite and
/// `t_end > t0`, both finite; also if the span holds more than `10^7` samples.
pub fn sample_instants(t0: f64, t_end: f64, period: f64) -> Result<Vec<f64>, ControlError> {
    if !(period.is_finite() && period > 0.0) {
        return Err(ControlError::InvalidParameter {
            name: "sampling period".into(),
            value: period,
            valid: "finite and > 0 (s)".into(),
        });
    }
    if !(t0.is_finite() && t_end.is_finite() && t_end > t0) {
        return Err(ControlError::InvalidParameter {
            name: "t_end".into(),
            value: t_end,
            valid: format!("finite and > t0 = {t0}"),
        });
    }
    let n = ((t_end - t0) / period).floor();
    if n > 1e7 {
        return Err(ControlError::InvalidParameter {
            name: "sampling period".into(),
            value: period,
            valid: format!("at most 1e7 samples over [{t0}, {t_end}]"),
        });
    }
    // MATLAB's colon t0:period:t_end, so that sample instants coincide bit for
    // bit with an output grid built the same way (`brunovsky_ode::colon`).
    let grid = brunovsky_ode::colon(t0, period, t_end)?;
    Ok(grid
        .into_iter()
        .filter(|&t| t > t0 && t < t_end - 1e-9 * period)
        .collect())
}

/// Simulate the loop through a zero-order hold of period `period`: the law
/// is evaluated at $t_0 + jT$ and its value held until the next sample.
/// `tspan` must be increasing.
///
/// # Errors
/// As [`sample_instants`] and [`simulate`].
///
/// # Examples
/// ```
/// use brunovsky_control::simulate_sampled;
/// use brunovsky_ode::{Rk4, colon};
/// use nalgebra::Vector1;
/// // x' = u, u = -x sampled every 0.5 s: x((j+1)T) = (1 - T) x(jT) = x/2
/// let plant = |_t: f64, _x: &Vector1<f64>, u: &Vector1<f64>| *u;
/// let law = |_t: f64, x: &Vector1<f64>| -x;
/// let tspan = colon(0.0, 0.5, 2.0).unwrap();
/// let run = simulate_sampled(&Rk4::new(0.05), &plant, &law, &Vector1::new(1.0), &tspan, 0.5).unwrap();
/// assert!((run.x[4][0] - 0.0625).abs() < 1e-12);
/// ```
pub fn simulate_sampled<I, P, C, const N: usize, const M: usize>(
    solver: &I,
    plant: &P,
    law: &C,
    x0: &SVector<f64, N>,
    tspan: &[f64],
    period: f64,
) -> Result<ClosedLoopRun<N, M>, ControlError>
where
    I: Integrator,
    P: Plant<N, M>,
    C: ControlLaw<N, M>,
{
    let (t0, t_end) = match (tspan.first(), tspan.last()) {
        (Some(&a), Some(&b)) if tspan.len() >= 2 => (a, b),
        _ => {
            return Err(ControlError::Shape {
                what: "tspan".into(),
                expected: "at least 2 increasing times".into(),
                got: format!("{} times", tspan.len()),
            });
        }
    };
    let bps = sample_instants(t0, t_end, period)?;
    let mut rhs = SampledLoop {
        plant,
        law,
        held: SVector::<f64, M>::zeros(),
        samples: Vec::new(),
    };
    let sol = solver.integrate(&mut rhs, x0, Span::tspan(tspan).breakpoints(&bps))?;
    let samples = rhs.samples;
    let u = sol
        .t
        .iter()
        .map(|&t| {
            // the last sample at or before t
            let j = samples.partition_point(|(ts, _)| *ts <= t);
            samples[j.saturating_sub(1)].1
        })
        .collect();
    Ok(ClosedLoopRun {
        t: sol.t,
        x: sol.y,
        u,
        stats: sol.stats,
    })
}

/// A plant $\dot x = f(t, x, u)$ whose sizes are known only at run time: $n$ states and $m$
/// inputs (a system file becomes one through [`crate::AffineDynamics`]). The run-time
/// counterpart of [`Plant`], evaluated in place so a simulation allocates nothing per step.
pub trait DynPlant {
    /// Number of states $n$.
    fn n(&self) -> usize;

    /// Number of inputs $m$.
    fn m(&self) -> usize;

    /// Write $f(t, x, u)$ into `dx` (`x`, `dx` of length $n$, `u` of length $m$).
    fn f(&mut self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]);
}

/// A system file's compiled dynamics $\dot x = f(x) + \sum_j g_j(x) u_j$ (time-invariant).
impl DynPlant for crate::AffineDynamics {
    fn n(&self) -> usize {
        crate::AffineDynamics::n(self)
    }

    fn m(&self) -> usize {
        crate::AffineDynamics::m(self)
    }

    fn f(&mut self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        self.eval(x, u, dx);
    }
}

/// A state-feedback law $u = k(t, x)$ for run-time sizes: the run-time counterpart of
/// [`ControlLaw`], written in place. Implemented by the feedback-linearizing controllers
/// ([`crate::DynLinearizingController`], [`crate::FeedbackLinearizingController`], tracking
/// through [`crate::DynTracking`]), the MIMO one ([`crate::mimo::MimoFeedbackLinearizing`])
/// and closures `FnMut(f64, &[f64], &mut [f64])`.
pub trait DynControlLaw {
    /// Write $k(t, x)$ into `u` (length $m$ of the plant).
    fn u(&mut self, t: f64, x: &[f64], u: &mut [f64]);
}

impl<F> DynControlLaw for F
where
    F: FnMut(f64, &[f64], &mut [f64]),
{
    fn u(&mut self, t: f64, x: &[f64], u: &mut [f64]) {
        self(t, x, u)
    }
}

/// The MIMO law $u = A(x)^{-1}(v - b(x))$; where $A(x)$ is singular the input is NaN, which
/// the integrator reports as a non-finite state.
impl DynControlLaw for crate::mimo::MimoFeedbackLinearizing {
    fn u(&mut self, _t: f64, x: &[f64], u: &mut [f64]) {
        if self.control(x, u).is_err() {
            u.fill(f64::NAN);
        }
    }
}

/// $\dot x = f(t, x, k(t, x))$ for run-time sizes as a brunovsky-ode right-hand side
/// ([`brunovsky_ode::DynRhs`]); the input buffer is sized once.
pub struct DynClosedLoop<'a, P: ?Sized, C: ?Sized> {
    plant: &'a mut P,
    law: &'a mut C,
    u: Vec<f64>,
}

impl<'a, P: DynPlant + ?Sized, C: DynControlLaw + ?Sized> DynClosedLoop<'a, P, C> {
    /// Join `plant` and `law`.
    pub fn new(plant: &'a mut P, law: &'a mut C) -> Self {
        let m = plant.m();
        Self {
            plant,
            law,
            u: vec![0.0; m],
        }
    }

    /// The input $k(t, x)$ the loop applies (into the loop's buffer).
    pub fn input(&mut self, t: f64, x: &[f64]) -> &[f64] {
        self.law.u(t, x, &mut self.u);
        &self.u
    }
}

impl<P: DynPlant + ?Sized, C: DynControlLaw + ?Sized> DynRhs for DynClosedLoop<'_, P, C> {
    fn eval_into(&mut self, t: f64, x: &DVector<f64>, dx: &mut DVector<f64>) {
        self.law.u(t, x.as_slice(), &mut self.u);
        self.plant.f(t, x.as_slice(), &self.u, dx.as_mut_slice());
    }
}

/// A simulated closed loop of run-time sizes: states and inputs at the output times.
#[derive(Debug, Clone, PartialEq)]
pub struct DynClosedLoopRun {
    /// Output times.
    pub t: Vec<f64>,
    /// States $x(t_i)$ ($n$ entries each).
    pub x: Vec<DVector<f64>>,
    /// Inputs $u(t_i) = k(t_i, x(t_i))$ ($m$ entries each).
    pub u: Vec<DVector<f64>>,
    /// Integrator statistics.
    pub stats: Stats,
}

impl DynClosedLoopRun {
    /// Largest Euclidean norm of the input over the output times.
    pub fn peak_input(&self) -> f64 {
        self.u.iter().map(|u| u.norm()).fold(0.0, f64::max)
    }
}

/// The one simulator for run-time sizes: $\dot x = f(t, x, k(t, x))$ of any [`DynPlant`] under
/// any [`DynControlLaw`] from `x0`, output at `tspan` (MATLAB-style: at least 2 strictly
/// monotone times), on brunovsky-ode's run-time path (no allocation per step).
///
/// # Errors
/// [`ControlError::Shape`] when `x0` does not have the plant's $n$ entries;
/// [`ControlError::Ode`] if the integrator fails.
///
/// # Examples
/// ```
/// use brunovsky_control::{DynPlant, simulate_dyn};
/// use brunovsky_ode::{DormandPrince45, colon};
/// // the double integrator x1' = x2, x2' = u with u = -2 x1 - 3 x2 (poles -1, -2)
/// struct Double;
/// impl DynPlant for Double {
///     fn n(&self) -> usize { 2 }
///     fn m(&self) -> usize { 1 }
///     fn f(&mut self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) { dx[0] = x[1]; dx[1] = u[0]; }
/// }
/// let mut law = |_t: f64, x: &[f64], u: &mut [f64]| u[0] = -2.0 * x[0] - 3.0 * x[1];
/// let tspan = colon(0.0, 0.5, 5.0).unwrap();
/// let run = simulate_dyn(&DormandPrince45::new(1e-10, 1e-12), &mut Double, &mut law, &[1.0, 0.0], &tspan).unwrap();
/// let t = 5.0f64;
/// assert!((run.x[10][0] - (2.0 * (-t).exp() - (-2.0 * t).exp())).abs() < 1e-8);
/// ```
pub fn simulate_dyn<I, P, C>(
    solver: &I,
    plant: &mut P,
    law: &mut C,
    x0: &[f64],
    tspan: &[f64],
) -> Result<DynClosedLoopRun, ControlError>
where
    I: Integrator,
    P: DynPlant + ?Sized,
    C: DynControlLaw + ?Sized,
{
    if x0.len() != plant.n() {
        return Err(ControlError::Shape {
            what: "initial state x0".into(),
            expected: format!("{} entries", plant.n()),
            got: format!("{}", x0.len()),
        });
    }
    let mut rhs = DynClosedLoop::new(plant, law);
    let sol = solver.integrate_dyn(&mut rhs, &DVector::from_column_slice(x0), DSpan::tspan(tspan))?;
    let u = sol
        .t
        .iter()
        .zip(&sol.y)
        .map(|(&t, x)| DVector::from_column_slice(rhs.input(t, x.as_slice())))
        .collect();
    Ok(DynClosedLoopRun {
        t: sol.t,
        x: sol.y,
        u,
        stats: sol.stats,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use brunovsky_ode::{DormandPrince45, colon};
    use nalgebra::{Vector1, Vector2};

    #[test]
    fn sample_instants_grid() {
        let s = sample_instants(0.0, 1.0, 0.25).unwrap();
        assert_eq!(s, vec![0.25, 0.5, 0.75]);
        assert!(sample_instants(0.0, 1.0, 0.0).is_err());
        assert!(sample_instants(1.0, 0.0, 0.1).is_err());
    }

    #[test]
    fn zoh_matches_discrete_recursion() {
        // x' = a x + u, u = -k x held with period T: exact discretization
        // x_{j+1} = (e^{aT} - k (e^{aT} - 1)/a) x_j
        let (a, k, period) = (0.5, 2.0, 0.2);
        let plant = move |_t: f64, x: &Vector1<f64>, u: &Vector1<f64>| x * a + u;
        let law = move |_t: f64, x: &Vector1<f64>| -x * k;
        let tspan = colon(0.0, 0.2, 2.0).unwrap();
        let solver = DormandPrince45::new(1e-11, 1e-13);
        let run = simulate_sampled(&solver, &plant, &law, &Vector1::new(1.0), &tspan, period).unwrap();
        let phi = (a * period).exp() - k * ((a * period).exp() - 1.0) / a;
        for (j, x) in run.x.iter().enumerate() {
            // tolerance: 10 steps of an integrator at rtol 1e-11
            assert!(
                (x[0] - phi.powi(j as i32)).abs() < 1e-9,
                "j = {j}: {} vs {}",
                x[0],
                phi.powi(j as i32)
            );
            // held input at t_j is the sample taken there (no sample at t_end:
            // the last row shows the input held since t_end - T)
            let xs = if j == 10 { run.x[9][0] } else { x[0] };
            assert!(
                (run.u[j][0] + k * xs).abs() < 1e-9,
                "j = {j}: u = {}, x = {}",
                run.u[j][0],
                x[0]
            );
        }
        // and the continuous loop is different (a test that the hold is real)
        let cont = simulate(&solver, &plant, &law, &Vector1::new(1.0), &tspan).unwrap();
        assert!((cont.x[10][0] - run.x[10][0]).abs() > 1e-3);
    }

    #[test]
    fn continuous_loop_matches_closed_form() {
        let plant = |_t: f64, x: &Vector2<f64>, u: &Vector1<f64>| Vector2::new(x[1], u[0]);
        let law = |_t: f64, x: &Vector2<f64>| Vector1::new(-2.0 * x[0] - 3.0 * x[1]);
        let tspan = colon(0.0, 0.5, 5.0).unwrap();
        let run = simulate(
            &DormandPrince45::new(1e-10, 1e-12),
            &plant,
            &law,
            &Vector2::new(1.0, 0.0),
            &tspan,
        )
        .unwrap();
        for (t, x) in run.t.iter().zip(&run.x) {
            let want = 2.0 * (-t).exp() - (-2.0 * t).exp();
            assert!((x[0] - want).abs() < 1e-8);
        }
        assert!((run.peak_input() - 2.0).abs() < 1e-12); // u(0) = -2
    }
}
