//! The right-hand side of `y' = f(t, y)`.

use nalgebra::allocator::Allocator;
use nalgebra::{Const, DVector, DefaultAllocator, Dim, Dyn, OVector, SVector};

/// A right-hand side $y' = f(t, y)$ on a fixed-size state $y \in \mathbb{R}^N$.
///
/// Every closure `FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>` is one.
/// A closed loop (plant plus controller) can implement it directly, and use
/// [`Rhs::sample`] to update a held input: the integrators call `sample` at
/// `t0` and at every breakpoint, before integrating the interval that starts
/// there (a sampled controller with period `T` gets breakpoints `k T`).
///
/// # Examples
/// ```
/// use brunovsky_ode::{Integrator, Rhs, Rk4};
/// use nalgebra::Vector1;
///
/// // A zero-order-hold controller u = -2 y, sampled every 0.5 s.
/// struct Held { u: f64 }
/// impl Rhs<1> for Held {
///     fn eval(&mut self, _t: f64, _y: &Vector1<f64>) -> Vector1<f64> { Vector1::new(self.u) }
///     fn sample(&mut self, _t: f64, y: &Vector1<f64>) { self.u = -2.0 * y[0]; }
/// }
/// let bps = [0.5];
/// let span = brunovsky_ode::Span::new(0.0, 1.0).breakpoints(&bps);
/// let sol = Rk4::new(0.1).integrate(&mut Held { u: 0.0 }, &Vector1::new(1.0), span).unwrap();
/// // y(0.5) = 1 - 2*0.5 = 0, then u = 0: y stays 0.
/// assert!(sol.y.last().unwrap()[0].abs() < 1e-12);
/// ```
pub trait Rhs<const N: usize> {
    /// Evaluate $f(t, y)$.
    fn eval(&mut self, t: f64, y: &SVector<f64, N>) -> SVector<f64, N>;

    /// Write $f(t, y)$ into `dy`, every entry. The integrators call this (`dy` is one of their
    /// stage vectors); the default is `*dy = self.eval(t, y)`. Override it where the value can be
    /// written in place, to save the copy of the returned vector; it must equal `eval` bit for
    /// bit.
    #[inline]
    fn eval_into(&mut self, t: f64, y: &SVector<f64, N>, dy: &mut SVector<f64, N>) {
        *dy = self.eval(t, y);
    }

    /// Called at `t0` and at each breakpoint `t` with the state `y` there,
    /// before the integration of the next interval starts. Default: nothing.
    fn sample(&mut self, t: f64, y: &SVector<f64, N>) {
        let _ = (t, y);
    }
}

impl<F, const N: usize> Rhs<N> for F
where
    F: FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
{
    #[inline]
    fn eval(&mut self, t: f64, y: &SVector<f64, N>) -> SVector<f64, N> {
        self(t, y)
    }
}

/// A right-hand side $y' = f(t, y)$ on a state $y \in \mathbb{R}^n$ whose
/// dimension $n$ is known only at run time (a system read from a file).
///
/// The integrators call [`DynRhs::eval_into`] with `y` and `dy` of the
/// length of the initial state and expect every entry of `dy` to be written;
/// `dy` is one of the stage buffers they allocate once per solve, so an
/// implementation that writes in place allocates nothing per step. Every
/// closure `FnMut(f64, &DVector<f64>, &mut DVector<f64>)` is one.
/// [`DynRhs::sample`] has the contract of [`Rhs::sample`].
///
/// # Examples
/// ```
/// use brunovsky_ode::{DynRhs, Integrator, Rk4};
/// use nalgebra::DVector;
///
/// // y' = -y in three components, dimension chosen at run time.
/// let mut f = |_t: f64, y: &DVector<f64>, dy: &mut DVector<f64>| dy.copy_from(&(-y));
/// let sol = Rk4::new(0.01).solve_dyn(&mut f, 0.0, &DVector::from_element(3, 1.0), 1.0).unwrap();
/// let (_, y) = sol.last().unwrap();
/// assert_eq!(y.len(), 3);
/// assert!((y[2] - (-1.0f64).exp()).abs() < 1e-9);
/// ```
pub trait DynRhs {
    /// Write $f(t, y)$ into `dy` (same length as `y`).
    fn eval_into(&mut self, t: f64, y: &DVector<f64>, dy: &mut DVector<f64>);

    /// Called at `t0` and at each breakpoint, as [`Rhs::sample`]. Default: nothing.
    fn sample(&mut self, t: f64, y: &DVector<f64>) {
        let _ = (t, y);
    }
}

impl<F> DynRhs for F
where
    F: FnMut(f64, &DVector<f64>, &mut DVector<f64>),
{
    #[inline]
    fn eval_into(&mut self, t: f64, y: &DVector<f64>, dy: &mut DVector<f64>) {
        self(t, y, dy)
    }
}

/// What the stepping core calls: an in-place right-hand side on a state of
/// dimension `D` (`Const<N>` for [`Rhs`], `Dyn` for [`DynRhs`]).
pub(crate) trait Field<D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    /// Write $f(t, y)$ into `dy`.
    fn eval_into(&mut self, t: f64, y: &OVector<f64, D>, dy: &mut OVector<f64, D>);

    /// [`Rhs::sample`].
    fn sample(&mut self, t: f64, y: &OVector<f64, D>);
}

/// A fixed-size [`Rhs`] seen by the core.
pub(crate) struct FixedField<'r, R: ?Sized>(pub(crate) &'r mut R);

impl<const N: usize, R: Rhs<N> + ?Sized> Field<Const<N>> for FixedField<'_, R> {
    #[inline(always)]
    fn eval_into(&mut self, t: f64, y: &SVector<f64, N>, dy: &mut SVector<f64, N>) {
        self.0.eval_into(t, y, dy);
    }

    #[inline]
    fn sample(&mut self, t: f64, y: &SVector<f64, N>) {
        self.0.sample(t, y);
    }
}

/// A run-time-sized [`DynRhs`] seen by the core.
pub(crate) struct DynField<'r, R: ?Sized>(pub(crate) &'r mut R);

impl<R: DynRhs + ?Sized> Field<Dyn> for DynField<'_, R> {
    #[inline(always)]
    fn eval_into(&mut self, t: f64, y: &DVector<f64>, dy: &mut DVector<f64>) {
        self.0.eval_into(t, y, dy);
    }

    #[inline]
    fn sample(&mut self, t: f64, y: &DVector<f64>) {
        self.0.sample(t, y);
    }
}
