//! The loop shared by all integrators: validation, intervals between
//! breakpoints, output at steps or requested times, dense output and the
//! termination predicate. Each method supplies a [`Stepper`].
//!
//! Everything here is generic over the state's dimension type `D`
//! (`Const<N>` for the fixed-size API, `Dyn` for the run-time one): the
//! steppers keep their stages and work vectors in buffers sized once per
//! solve and update them in place, element by element, in the order the
//! fixed-size expressions `y + (k_1 a_1 + k_2 a_2) h` evaluate, so both
//! dimension types give bit-identical results and a step allocates nothing.

use nalgebra::allocator::Allocator;
use nalgebra::{Const, DefaultAllocator, Dim, OVector};

use crate::OdeError;
use crate::rhs::Field;
use crate::solution::{ODenseOutput, OSegment, OSolution, Stats, Status};
use crate::span::{OSpan, Output};

/// One method's stepping machinery over one interval.
pub(crate) trait Stepper<D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    /// Start a fresh integration at `(t, y)` towards `t_end`. `hint` is the
    /// distance from `t` to the first requested output (MATLAB's `htspan`),
    /// or to `t_end`.
    fn begin<F: Field<D>>(
        &mut self,
        rhs: &mut F,
        t: f64,
        y: &OVector<f64, D>,
        t_end: f64,
        hint: f64,
        stats: &mut Stats,
    ) -> Result<(), OdeError>;

    /// Take one accepted step. Returns `true` when `t_end` has been reached
    /// (then `t()` equals `t_end` exactly).
    fn step<F: Field<D>>(&mut self, rhs: &mut F, stats: &mut Stats) -> Result<bool, OdeError>;

    /// Time at the end of the last accepted step.
    fn t(&self) -> f64;

    /// State at the end of the last accepted step.
    fn y(&self) -> &OVector<f64, D>;

    /// Interpolate inside the last accepted step.
    fn interpolate<F: Field<D>>(&mut self, rhs: &mut F, t: f64, stats: &mut Stats) -> OVector<f64, D>;

    /// The interpolant of the last accepted step.
    fn segment<F: Field<D>>(&mut self, rhs: &mut F, stats: &mut Stats) -> OSegment<D>;
}

/// A zero vector of dimension `dim`.
#[inline]
pub(crate) fn zeros<D: Dim>(dim: D) -> OVector<f64, D>
where
    DefaultAllocator: Allocator<D>,
{
    OVector::zeros_generic(dim, Const::<1>)
}

/// $\|v\|_2^2$ exactly as nalgebra computes it for the fixed-size vector of
/// the same length (its dot product sums lengths 2 to 4 in a special order).
#[inline]
pub(crate) fn norm_sq<D: Dim>(v: &OVector<f64, D>) -> f64
where
    DefaultAllocator: Allocator<D>,
{
    match v.len() {
        2 => v.fixed_rows::<2>(0).norm_squared(),
        3 => v.fixed_rows::<3>(0).norm_squared(),
        4 => v.fixed_rows::<4>(0).norm_squared(),
        _ => v.norm_squared(),
    }
}

/// MATLAB's `eps(x)`: the distance from `|x|` to the next larger double.
pub(crate) fn eps(x: f64) -> f64 {
    let a = x.abs();
    a.next_up() - a
}

/// Check a step-size option.
pub(crate) fn check_step(name: &'static str, value: f64) -> Result<f64, OdeError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(OdeError::InvalidStep { name, value })
    }
}

/// Check the step options of an adaptive method: the optional initial and
/// largest step magnitudes (finite, `> 0`) and a nonzero attempt limit.
pub(crate) fn check_step_options(
    initial_step: Option<f64>,
    max_step: Option<f64>,
    max_steps: usize,
) -> Result<(Option<f64>, Option<f64>), OdeError> {
    let initial_step = initial_step.map(|h| check_step("initial_step", h)).transpose()?;
    let max_step = max_step.map(|h| check_step("max_step", h)).transpose()?;
    if max_steps == 0 {
        return Err(OdeError::ZeroMaxSteps);
    }
    Ok((initial_step, max_step))
}

/// Fail with `MaxSteps` once the attempts reach the limit.
pub(crate) fn check_attempts(stats: &Stats, max_steps: usize, t: f64) -> Result<(), OdeError> {
    if stats.steps + stats.rejected >= max_steps {
        Err(OdeError::MaxSteps { t, steps: max_steps })
    } else {
        Ok(())
    }
}

pub(crate) fn is_finite<D: Dim>(v: &OVector<f64, D>) -> bool
where
    DefaultAllocator: Allocator<D>,
{
    v.as_slice().iter().all(|x| x.is_finite())
}

fn validate<D: Dim>(span: &OSpan<'_, D>, y0: &OVector<f64, D>) -> Result<(), OdeError>
where
    DefaultAllocator: Allocator<D>,
{
    let (t0, t_end) = (span.t0, span.t_end);
    if span.from_tspan
        && let Output::Times(ts) = span.output
        && ts.len() < 2
    {
        return Err(OdeError::TspanTooShort { len: ts.len() });
    }
    if !t0.is_finite() || !t_end.is_finite() || t0 == t_end {
        return Err(OdeError::InvalidSpan { t0, t_end });
    }
    let dir = (t_end - t0).signum();
    if let Some((index, &value)) = y0.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(OdeError::NonFiniteInitialState { index, value });
    }
    if let Output::Times(ts) = span.output {
        let mut prev: Option<f64> = None;
        for (index, &value) in ts.iter().enumerate() {
            let bad = !value.is_finite()
                || dir * (value - t0) < 0.0
                || dir * (value - t_end) > 0.0
                || prev.is_some_and(|p| dir * (value - p) <= 0.0);
            if bad {
                return Err(OdeError::InvalidOutputTime {
                    index,
                    value,
                    t0,
                    t_end,
                });
            }
            prev = Some(value);
        }
    }
    let mut prev = t0;
    for (index, &value) in span.breakpoints.iter().enumerate() {
        if !value.is_finite() || dir * (value - prev) <= 0.0 || dir * (t_end - value) <= 0.0 {
            return Err(OdeError::InvalidBreakpoint {
                index,
                value,
                t0,
                t_end,
            });
        }
        prev = value;
    }
    Ok(())
}

/// Output rows reserved up front when every step is an output row.
const STEP_ROWS: usize = 128;

/// Run `stepper` over `span`.
pub(crate) fn drive<D: Dim, St: Stepper<D>, F: Field<D>>(
    stepper: &mut St,
    rhs: &mut F,
    y0: &OVector<f64, D>,
    span: OSpan<'_, D>,
    dense: bool,
) -> Result<OSolution<D>, OdeError>
where
    DefaultAllocator: Allocator<D>,
{
    validate(&span, y0)?;
    let OSpan {
        t0,
        t_end,
        output,
        breakpoints,
        mut terminate,
        ..
    } = span;
    let dir = (t_end - t0).signum();

    let mut stats = Stats::default();
    let mut t_out = Vec::new();
    let mut y_out = Vec::new();
    let mut next = 0;
    match output {
        Output::Steps => {
            // room for the first STEP_ROWS rows at once (a short solve does not regrow
            // its output vectors six times)
            t_out.reserve(STEP_ROWS);
            y_out.reserve(STEP_ROWS);
            t_out.push(t0);
            y_out.push(y0.clone());
        }
        Output::Times(ts) => {
            t_out.reserve(ts.len());
            y_out.reserve(ts.len());
            if ts.first() == Some(&t0) {
                t_out.push(t0);
                y_out.push(y0.clone());
                next = 1;
            }
        }
    }
    let mut segments = Vec::new();
    let mut status = Status::Completed;
    let mut t = t0;
    let mut y = y0.clone();

    'intervals: for k in 0..=breakpoints.len() {
        let tb = breakpoints.get(k).copied().unwrap_or(t_end);
        rhs.sample(t, &y);
        let hint = match output {
            Output::Times(ts)
                if next < ts.len() && dir * (ts[next] - t) > 0.0 && dir * (ts[next] - tb) <= 0.0 =>
            {
                (ts[next] - t).abs()
            }
            _ => (tb - t).abs(),
        };
        stepper.begin(rhs, t, &y, tb, hint, &mut stats)?;
        loop {
            let reached = stepper.step(rhs, &mut stats)?;
            let tn = stepper.t();
            match output {
                Output::Steps => {
                    t_out.push(tn);
                    y_out.push(stepper.y().clone());
                }
                Output::Times(ts) => {
                    while next < ts.len() && dir * (ts[next] - tn) <= 0.0 {
                        let v = if ts[next] == tn {
                            stepper.y().clone()
                        } else {
                            stepper.interpolate(rhs, ts[next], &mut stats)
                        };
                        t_out.push(ts[next]);
                        y_out.push(v);
                        next += 1;
                    }
                }
            }
            if dense {
                segments.push(stepper.segment(rhs, &mut stats));
            }
            if let Some(pred) = terminate.as_mut()
                && pred(tn, stepper.y())
            {
                if t_out.last() != Some(&tn) {
                    t_out.push(tn);
                    y_out.push(stepper.y().clone());
                }
                status = Status::Terminated { t: tn };
                break 'intervals;
            }
            if reached {
                break;
            }
        }
        t = tb;
        y.copy_from(stepper.y());
    }
    Ok(OSolution {
        t: t_out,
        y: y_out,
        stats,
        status,
        dense: if dense {
            Some(ODenseOutput { segments })
        } else {
            None
        },
    })
}

/// Compute stages `range` of an explicit Runge–Kutta step:
/// $k_i = f(t + c_i h, y + h \sum_{j<i} a_{ij} k_j)$, with the stage points in
/// `yi` and the sums in `acc` (work buffers of the state's dimension).
#[inline]
#[allow(clippy::too_many_arguments)]
pub(crate) fn stages<const S: usize, D: Dim, F: Field<D>>(
    a: &[[f64; S]; S],
    c: &[f64; S],
    rhs: &mut F,
    t: f64,
    y: &OVector<f64, D>,
    h: f64,
    k: &mut [OVector<f64, D>],
    yi: &mut OVector<f64, D>,
    acc: &mut OVector<f64, D>,
    range: std::ops::Range<usize>,
) where
    DefaultAllocator: Allocator<D>,
{
    for i in range {
        combine_into(acc, &a[i][..i], &k[..i]);
        step_point(yi, y, acc, h);
        rhs.eval_into(t + c[i] * h, yi, &mut k[i]);
    }
}

/// `acc` $= \sum_j w_j k_j$, skipping zero weights (the sum starts from zero,
/// component by component, in the order of `j`).
#[inline]
pub(crate) fn combine_into<D: Dim>(acc: &mut OVector<f64, D>, w: &[f64], k: &[OVector<f64, D>])
where
    DefaultAllocator: Allocator<D>,
{
    // (nalgebra's fill unrolls for a fixed length, the slice's for a run-time one)
    if D::try_to_usize().is_some() {
        acc.fill(0.0);
    } else {
        acc.as_mut_slice().fill(0.0);
    }
    let acc = acc.as_mut_slice();
    for (wj, kj) in w.iter().zip(k) {
        if *wj != 0.0 {
            for (a, x) in acc.iter_mut().zip(kj.as_slice()) {
                *a += x * *wj;
            }
        }
    }
}

/// `out` $= y + \mathrm{acc}\, h$, component by component.
#[inline]
pub(crate) fn step_point<D: Dim>(
    out: &mut OVector<f64, D>,
    y: &OVector<f64, D>,
    acc: &OVector<f64, D>,
    h: f64,
) where
    DefaultAllocator: Allocator<D>,
{
    for ((o, yv), a) in out
        .as_mut_slice()
        .iter_mut()
        .zip(y.as_slice())
        .zip(acc.as_slice())
    {
        *o = yv + a * h;
    }
}

/// `f(out_i, a_i)` for every component (on the contiguous slices: no stride
/// bookkeeping for a run-time length).
#[inline(always)]
pub(crate) fn zip1<D: Dim>(out: &mut OVector<f64, D>, a: &OVector<f64, D>, mut f: impl FnMut(&mut f64, f64))
where
    DefaultAllocator: Allocator<D>,
{
    for (o, x) in out.as_mut_slice().iter_mut().zip(a.as_slice()) {
        f(o, *x);
    }
}

/// `f(out_i, a_i, b_i)` for every component.
#[inline(always)]
pub(crate) fn zip2<D: Dim>(
    out: &mut OVector<f64, D>,
    a: &OVector<f64, D>,
    b: &OVector<f64, D>,
    mut f: impl FnMut(&mut f64, f64, f64),
) where
    DefaultAllocator: Allocator<D>,
{
    for ((o, x), y) in out.as_mut_slice().iter_mut().zip(a.as_slice()).zip(b.as_slice()) {
        f(o, *x, *y);
    }
}
