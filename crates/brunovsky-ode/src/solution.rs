//! What an integration returns: output rows, statistics, dense output.

use nalgebra::allocator::Allocator;
use nalgebra::{Const, DefaultAllocator, Dim, Dyn, OVector};

use crate::driver::zip1;
use crate::tableau::DORMAND_PRINCE_45_DENSE;

/// Work counters of one integration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub steps: usize,
    /// Rejected step attempts (error estimate above tolerance, or non-finite).
    pub rejected: usize,
    /// Evaluations of the right-hand side, including the initial `f(t0, y0)`,
    /// those of the automatic initial-step rule, and extra stages computed for
    /// dense output. For the ode45 mode this equals MATLAB's `nfevals`.
    pub rhs_evals: usize,
}

/// How the integration ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Status {
    /// `t_end` was reached.
    Completed,
    /// The termination predicate returned `true` after the step that ended at `t`.
    Terminated {
        /// Time of the accepted step at which the predicate fired.
        t: f64,
    },
}

/// The result of an integration: output rows `(t[i], y[i])`, statistics,
/// and (when requested) the dense output over every accepted step.
///
/// `D` is the state's dimension type: [`Solution`] (`Const<N>`) from the
/// fixed-size API, [`DSolution`] (`Dyn`) from [`crate::Integrator::integrate_dyn`].
#[derive(Debug, Clone, PartialEq)]
pub struct OSolution<D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    /// Output times.
    pub t: Vec<f64>,
    /// States at the output times: `y[i]` approximates $y(t_i)$.
    pub y: Vec<OVector<f64, D>>,
    /// Work counters.
    pub stats: Stats,
    /// Completed, or stopped by the termination predicate.
    pub status: Status,
    /// The continuous solution, if the integrator was asked to keep it.
    pub dense: Option<ODenseOutput<D>>,
}

/// The result of a fixed-size integration, $y \in \mathbb{R}^N$.
pub type Solution<const N: usize> = OSolution<Const<N>>;

/// The result of a run-time-sized integration.
pub type DSolution = OSolution<Dyn>;

impl<D: Dim> OSolution<D>
where
    DefaultAllocator: Allocator<D>,
{
    /// Number of output rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True when there are no output rows (never the case for a successful run).
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The last output row `(t, y)`.
    pub fn last(&self) -> Option<(f64, &OVector<f64, D>)> {
        Some((*self.t.last()?, self.y.last()?))
    }

    /// The output values of component `i`, one per row.
    ///
    /// # Panics
    /// If `i` is not below the state dimension.
    #[track_caller]
    pub fn component(&self, i: usize) -> impl Iterator<Item = f64> + '_ {
        if let Some(n) = self.y.first().map(|y| y.len()) {
            assert!(i < n, "component {i} out of range for a state of dimension {n}");
        }
        self.y.iter().map(move |y| y[i])
    }

    /// Evaluate the dense output at `t`; `None` without dense output or for
    /// `t` outside the integrated span.
    pub fn at(&self, t: f64) -> Option<OVector<f64, D>> {
        self.dense.as_ref()?.eval(t)
    }
}

/// The interpolant over one accepted step from `t0` to `t0 + h`, on a state
/// of dimension `D` ([`Segment`] for `Const<N>`, [`DSegment`] for `Dyn`).
#[derive(Debug, Clone, PartialEq)]
pub enum OSegment<D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    /// Dormand–Prince 5(4) continuous extension (MATLAB's `ntrp45`):
    /// $y_0 + h \sum_i k_i \sum_p BI_{ip} s^p$.
    Dp45 {
        /// Step start.
        t0: f64,
        /// Signed step size.
        h: f64,
        /// State at the step start.
        y0: OVector<f64, D>,
        /// The seven stages $k_1 \dots k_7$.
        k: [OVector<f64, D>; 7],
    },
    /// DOP853's 7th-order interpolant with coefficients $F_0 \dots F_6$
    /// (see [`crate::tableau::Dop853Dense`]).
    Dop853 {
        /// Step start.
        t0: f64,
        /// Signed step size.
        h: f64,
        /// State at the step start.
        y0: OVector<f64, D>,
        /// Interpolation coefficients.
        f: [OVector<f64, D>; 7],
    },
    /// Cubic Hermite interpolation from the end values and slopes (fixed-step
    /// methods): third order, exact at both ends.
    Hermite {
        /// Step start.
        t0: f64,
        /// Signed step size.
        h: f64,
        /// State at the step start.
        y0: OVector<f64, D>,
        /// State at the step end.
        y1: OVector<f64, D>,
        /// $f(t_0, y_0)$.
        f0: OVector<f64, D>,
        /// $f(t_0 + h, y_1)$.
        f1: OVector<f64, D>,
    },
}

/// The interpolant over one accepted step of a fixed-size integration.
pub type Segment<const N: usize> = OSegment<Const<N>>;

/// The interpolant over one accepted step of a run-time-sized integration.
pub type DSegment = OSegment<Dyn>;

impl<D: Dim> OSegment<D>
where
    DefaultAllocator: Allocator<D>,
{
    /// Start time and signed step of the segment.
    pub fn span(&self) -> (f64, f64) {
        match self {
            OSegment::Dp45 { t0, h, .. }
            | OSegment::Dop853 { t0, h, .. }
            | OSegment::Hermite { t0, h, .. } => (*t0, *h),
        }
    }

    /// Evaluate the interpolant at `t` (meant for `t` inside the step; it
    /// extrapolates polynomially outside).
    pub fn eval(&self, t: f64) -> OVector<f64, D> {
        match self {
            OSegment::Dp45 { t0, h, y0, k } => ntrp45(t, *t0, *h, y0, k),
            OSegment::Dop853 { t0, h, y0, f } => dop853_eval(t, *t0, *h, y0, f),
            OSegment::Hermite {
                t0,
                h,
                y0,
                y1,
                f0,
                f1,
            } => hermite_eval(t, *t0, *h, y0, y1, f0, f1),
        }
    }
}

/// DOP853's interpolant at `t` in the step from `t0` of size `h` with
/// coefficients `f`: $y_0 + s(F_0 + (1-s)(F_1 + s(F_2 + \dots)))$, one
/// allocation (the result).
pub(crate) fn dop853_eval<D: Dim>(
    t: f64,
    t0: f64,
    h: f64,
    y0: &OVector<f64, D>,
    f: &[OVector<f64, D>; 7],
) -> OVector<f64, D>
where
    DefaultAllocator: Allocator<D>,
{
    let s = (t - t0) / h;
    let mut y = OVector::<f64, D>::zeros_generic(y0.shape_generic().0, Const::<1>);
    for (i, fi) in f.iter().rev().enumerate() {
        y += fi;
        if i % 2 == 0 {
            y *= s;
        } else {
            y *= 1.0 - s;
        }
    }
    y += y0;
    y
}

/// Cubic Hermite interpolation at `t` in the step from `t0` of size `h`
/// (end values `y0`, `y1`, slopes `f0`, `f1`), one allocation (the result).
pub(crate) fn hermite_eval<D: Dim>(
    t: f64,
    t0: f64,
    h: f64,
    y0: &OVector<f64, D>,
    y1: &OVector<f64, D>,
    f0: &OVector<f64, D>,
    f1: &OVector<f64, D>,
) -> OVector<f64, D>
where
    DefaultAllocator: Allocator<D>,
{
    let s = (t - t0) / h;
    let s2 = s * s;
    let s3 = s2 * s;
    let (c0, c1, c2, c3) = (
        2.0 * s3 - 3.0 * s2 + 1.0,
        h * (s3 - 2.0 * s2 + s),
        -2.0 * s3 + 3.0 * s2,
        h * (s3 - s2),
    );
    let mut out = y0.clone();
    for (((o, a), b), c) in out
        .as_mut_slice()
        .iter_mut()
        .zip(f0.as_slice().iter())
        .zip(y1.iter())
        .zip(f1.as_slice().iter())
    {
        *o = *o * c0 + a * c1 + b * c2 + c * c3;
    }
    out
}

/// MATLAB's `ntrp45`: the Dormand–Prince continuous extension at `t` in the
/// step from `t0` of size `h` with stages `k`.
pub(crate) fn ntrp45<D: Dim>(
    t: f64,
    t0: f64,
    h: f64,
    y0: &OVector<f64, D>,
    k: &[OVector<f64, D>; 7],
) -> OVector<f64, D>
where
    DefaultAllocator: Allocator<D>,
{
    let s = (t - t0) / h;
    let p = [s, s * s, s * s * s, s * s * s * s];
    let mut acc = OVector::<f64, D>::zeros_generic(y0.shape_generic().0, Const::<1>);
    for (ki, bi) in k.iter().zip(DORMAND_PRINCE_45_DENSE.iter()) {
        let w = bi[0] * p[0] + bi[1] * p[1] + bi[2] * p[2] + bi[3] * p[3];
        if w != 0.0 {
            // acc += k_i w, in place
            zip1(&mut acc, ki, |a, x| *a += x * w);
        }
    }
    // y0 + acc h, into acc
    zip1(&mut acc, y0, |a, y| *a = y + *a * h);
    acc
}

/// The continuous solution: one [`OSegment`] per accepted step, in the
/// order of integration.
#[derive(Debug, Clone, PartialEq)]
pub struct ODenseOutput<D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    /// The step interpolants.
    pub segments: Vec<OSegment<D>>,
}

impl<D: Dim> Default for ODenseOutput<D>
where
    DefaultAllocator: Allocator<D>,
{
    fn default() -> Self {
        ODenseOutput { segments: Vec::new() }
    }
}

/// The continuous solution of a fixed-size integration.
pub type DenseOutput<const N: usize> = ODenseOutput<Const<N>>;

/// The continuous solution of a run-time-sized integration.
pub type DDenseOutput = ODenseOutput<Dyn>;

impl<D: Dim> ODenseOutput<D>
where
    DefaultAllocator: Allocator<D>,
{
    /// Evaluate at `t`: the interpolant of the step containing `t` (at a step
    /// boundary, the earlier step). `None` outside the integrated span or
    /// without segments.
    pub fn eval(&self, t: f64) -> Option<OVector<f64, D>> {
        let first = self.segments.first()?;
        let last = self.segments.last()?;
        let (a, h0) = first.span();
        let (b0, hl) = last.span();
        let dir = h0.signum();
        let b = b0 + hl;
        if !t.is_finite() || dir * (t - a) < 0.0 || dir * (t - b) > 0.0 {
            return None;
        }
        // First segment whose end is at or beyond t (in the direction of integration).
        let idx = self.segments.partition_point(|s| {
            let (t0, h) = s.span();
            dir * (t0 + h - t) < 0.0
        });
        let seg = &self.segments[idx.min(self.segments.len() - 1)];
        Some(seg.eval(t))
    }
}
