//! The feedback-linearizing tuple $(T, \alpha, \beta)$ of a single-input system
//! with an output of relative degree $n$.
//!
//! $$z = T(x) = (h, L_f h, \dots, L_f^{n-1} h), \qquad u = \alpha(x) + \beta(x) v,$$
//! $$\alpha = -\frac{L_f^n h}{L_g L_f^{n-1} h}, \qquad \beta = \frac{1}{L_g L_f^{n-1} h},$$
//! which gives the Brunovsky form $\dot z = A_c z + B_c v$ (a chain of $n$ integrators).
//!
//! ## References
//! Isidori 1995, §4.2; Khalil 2002, §13.2.

use std::collections::{BTreeMap, BTreeSet, HashMap};

use brunovsky_sym::{Expr, Symbol, inf_norm};
use nalgebra::{DMatrix, DVector};

use crate::compiled::CompiledTuple;
use crate::distribution::{MAX_LISTED_POINTS, Settled, check_point};
use crate::inverse::{
    ClosedFormInverse, NewtonMaps, NewtonOptions, NewtonSolution, fresh_symbol, solve_closed_form,
};
use crate::lie::{jacobian_of, lie_derivative, tidy};
use crate::numeric::{NumFn, RankTolerance, param_values};
use crate::region::{Region, SampledParams};
use crate::reldeg::{RelativeDegree, relative_degree};
use crate::system::{ControlAffine, num_expr};
use crate::{LieError, Method, ZeroCheck};

/// The Brunovsky canonical pair of size `n`: $A_c$ with ones on the
/// superdiagonal, $B_c = e_n$.
///
/// # Examples
/// ```
/// let (a, b) = brunovsky_lie::brunovsky_form(3);
/// assert_eq!(a[(0, 1)], 1.0);
/// assert_eq!(a[(2, 2)], 0.0);
/// assert_eq!(b[2], 1.0);
/// ```
pub fn brunovsky_form(n: usize) -> (DMatrix<f64>, DVector<f64>) {
    let mut a = DMatrix::zeros(n, n);
    for i in 0..n.saturating_sub(1) {
        a[(i, i + 1)] = 1.0;
    }
    let mut b = DVector::zeros(n);
    if n > 0 {
        b[n - 1] = 1.0;
    }
    (a, b)
}

/// The feedback-linearizing tuple of a single-input system and its output.
#[derive(Debug, Clone)]
pub struct FeedbackLinearization {
    /// Coordinates `x`.
    pub states: Vec<Symbol>,
    /// The input symbol `u`.
    pub input: Symbol,
    /// Parameters (bound or symbolic), as in the system.
    pub params: BTreeMap<Symbol, Option<f64>>,
    /// The drift $f$ (kept to verify the normal form).
    pub f: Vec<Expr>,
    /// The input field $g$.
    pub g: Vec<Expr>,
    /// The output $h$ (the linearizing output $\lambda$).
    pub output: Expr,
    /// The relative-degree computation ($r = n$).
    pub relative_degree: RelativeDegree,
    /// $T(x) = (h, L_f h, \dots, L_f^{n-1} h)$.
    pub t: Vec<Expr>,
    /// $L_f^n h$.
    pub lf_n: Expr,
    /// $L_g L_f^{n-1} h$ (the "decoupling" coefficient, $1/\beta$).
    pub lg_lf: Expr,
    /// $\alpha = -L_f^n h / (L_g L_f^{n-1} h)$, simplified.
    pub alpha: Expr,
    /// $\beta = 1 / (L_g L_f^{n-1} h)$, simplified.
    pub beta: Expr,
    /// $A_c$ of the Brunovsky form.
    pub a_c: DMatrix<f64>,
    /// $B_c$ of the Brunovsky form.
    pub b_c: DVector<f64>,
    /// $\partial T / \partial x$ (rows = components of `T`).
    pub jacobian: Vec<Vec<Expr>>,
    /// The symbols $z_1, \dots, z_n$ of the new coordinates.
    pub z: Vec<Symbol>,
    /// $x = T^{-1}(z)$ in closed form, when each $z_i$ could be solved in turn
    /// for a new state appearing linearly.
    pub inverse: Option<ClosedFormInverse>,
}

/// The symbolic check of the normal form:
/// $\frac{\partial T}{\partial x}\,(f + g(\alpha + \beta v)) - (A_c T + B_c v) \equiv 0$.
#[derive(Debug, Clone, PartialEq)]
pub struct NormalFormCheck {
    /// The fresh symbol `v`.
    pub v: Symbol,
    /// Zero test of each component of the residual.
    pub residuals: Vec<ZeroCheck>,
    /// `true` when every component vanishes identically.
    pub holds: bool,
    /// How it was decided.
    pub method: Method,
}

/// The work bound of [`FeedbackLinearization::check_round_trip`]: sample points times DAG
/// nodes of $T$ and $\partial T / \partial x$.
pub const ROUND_TRIP_WORK: usize = 250_000;

/// The fewest points [`FeedbackLinearization::check_round_trip`] checks (all of a smaller sample).
pub const ROUND_TRIP_MIN_POINTS: usize = 32;

/// The round trip's Newton solves announce their expected evaluations (for the evaluators'
/// choice between interpreting and compiling) after this many points, at the rate measured on
/// them.
const ROUND_TRIP_PROBE_POINTS: usize = 16;

/// The verdict of [`RoundTripCheck::holds`]: no closed-form failure, no Newton solution at
/// another preimage, and every point where Newton did not converge verified by a closed form.
fn round_trip_holds(
    has_closed_form: bool,
    closed_failures: usize,
    other_preimage: usize,
    unconverged: usize,
) -> bool {
    closed_failures == 0 && other_preimage == 0 && (unconverged == 0 || has_closed_form)
}

/// The sampled check $T^{-1}(T(x)) = x$ over a region.
#[derive(Debug, Clone, PartialEq)]
pub struct RoundTripCheck {
    /// Number of points: the region's sample (its [`Region::cross_check`] when `settled`),
    /// or every k-th of it when the sample times the
    /// size of $T$ and its Jacobian exceeds [`ROUND_TRIP_WORK`] (never fewer than
    /// [`ROUND_TRIP_MIN_POINTS`]).
    pub points: usize,
    /// Largest $\|T^{-1}_{\text{closed}}(T(x)) - x\|_\infty / (1 + \|x\|_\infty)$ (when a closed form exists).
    pub closed_form_max_error: Option<f64>,
    /// Largest Newton error of the same kind over the points where Newton converged.
    pub newton_max_error: f64,
    /// Points where Newton (from the region's centre) failed, or converged to another
    /// preimage (error above `tol`) inside the region or outside it, with the message (at
    /// most [`MAX_LISTED_POINTS`]).
    pub newton_failures: Vec<(Vec<f64>, String)>,
    /// How many points failed Newton (every kind).
    pub newton_failure_count: usize,
    /// Of those, how many converged to another preimage inside the region: evidence that $T$
    /// is not injective on the region (the rest did not converge from the centre, or reached a
    /// preimage off the region, which refutes nothing on it).
    pub newton_other_preimage_count: usize,
    /// Of the failures, how many converged to a preimage outside the region (up to `tol`).
    pub newton_outside_count: usize,
    /// Of the failures, how many converged to `x` itself but only to within Newton's accuracy
    /// there, $10\,\|J(x)^{-1}\|_\infty \cdot$ the residual tolerance, which is above `tol`
    /// (an ill-conditioned Jacobian): not another preimage.
    pub newton_inaccurate_count: usize,
    /// Points where the closed form does not reproduce `x` within `tol`.
    pub closed_form_failures: Vec<Vec<f64>>,
    /// The tolerance on the relative error.
    pub tol: f64,
    /// `true` when nothing refutes $T^{-1}(T(x)) = x$ and every point is verified: the closed
    /// form reproduces every point and Newton reached no other preimage; a point where Newton
    /// did not converge from the centre counts as verified only by the closed form (so without
    /// a closed form such a point makes `holds` false).
    pub holds: bool,
    /// [`Settled::Everywhere`] when the closed form settles the question on every point of any
    /// box: every pivot of [`ClosedFormInverse::steps`] is a nonzero number (for the sample's
    /// parameter values) and $T$ is entire, so $T$ is a bijection of $\mathbb{R}^n$ with that
    /// inverse. The sample is then the region's [`Region::cross_check`] (no grid), a numeric
    /// cross-check.
    pub settled: Settled,
    /// The sample.
    pub method: Method,
    /// Parameter values used.
    pub params: SampledParams,
}

impl FeedbackLinearization {
    /// Derives the tuple for output `h` of a single-input system.
    ///
    /// # Errors
    /// [`LieError::NotSingleInput`]; [`LieError::NoRelativeDegree`];
    /// [`LieError::RelativeDegreeBelowN`] when $r < n$ (use [`crate::ZeroDynamics`]).
    pub fn new(sys: &ControlAffine, h: &Expr) -> Result<Self, LieError> {
        let n = sys.n();
        let rd = relative_degree(sys, h, None, RankTolerance::default())?;
        if rd.r < n {
            return Err(LieError::RelativeDegreeBelowN {
                output: h.to_string(),
                r: rd.r,
                n,
            });
        }
        let t: Vec<Expr> = rd.lf[..n].to_vec();
        let lf_n = rd.lf[n].clone();
        let lg_lf = rd.leading.clone();
        let alpha = tidy(-(lf_n.checked_div(&lg_lf)?));
        let beta = tidy(Expr::one().checked_div(&lg_lf)?);
        let (a_c, b_c) = brunovsky_form(n);
        let jacobian = jacobian_of(&t, &sys.states);
        let taken = taken_names(sys);
        let z: Vec<Symbol> = (1..=n).map(|i| fresh_symbol(&format!("z{i}"), &taken)).collect();
        let inverse = solve_closed_form(&t, &z, &sys.states);
        Ok(Self {
            states: sys.states.clone(),
            input: sys.inputs[0].clone(),
            params: sys.params.clone(),
            f: sys.f.clone(),
            g: sys.g[0].clone(),
            output: h.clone(),
            relative_degree: rd,
            t,
            lf_n,
            lg_lf,
            alpha,
            beta,
            a_c,
            b_c,
            jacobian,
            z,
            inverse,
        })
    }

    /// Number of states `n`.
    pub fn n(&self) -> usize {
        self.states.len()
    }

    /// Verifies $\frac{\partial T}{\partial x}(f + g(\alpha + \beta v)) = A_c T + B_c v$
    /// identically, with the symbolic zero test (`v` a fresh symbol).
    pub fn verify_normal_form(&self) -> NormalFormCheck {
        let n = self.n();
        let mut taken: BTreeSet<Symbol> = self.states.iter().cloned().collect();
        taken.extend(self.params.keys().cloned());
        taken.insert(self.input.clone());
        let v = fresh_symbol("v", &taken);
        let u = &self.alpha + &(&self.beta * Expr::symbol(&v));
        let closed: Vec<Expr> = self
            .f
            .iter()
            .zip(&self.g)
            .map(|(fi, gi)| fi + &(gi * &u))
            .collect();
        let mut residuals = vec![];
        let mut method = Method::Exact;
        for i in 0..n {
            let lhs = lie_derivative(&self.t[i], &closed, &self.states);
            let rhs = if i + 1 < n {
                self.t[i + 1].clone()
            } else {
                Expr::symbol(&v)
            };
            let z = ZeroCheck::of(&tidy(lhs - rhs));
            method = method.and(z.method);
            residuals.push(z);
        }
        let holds = residuals.iter().all(|z| z.zero);
        NormalFormCheck {
            v,
            residuals,
            holds,
            method,
        }
    }

    /// The bound parameter values, with `extra` supplying symbolic ones.
    fn values(&self, extra: &BTreeMap<Symbol, f64>, what: &str) -> Result<BTreeMap<Symbol, f64>, LieError> {
        param_values(&self.params, extra, what)
    }

    /// Solves $T(x) = z$ by damped Newton's method from `guess` (all parameters must be bound).
    ///
    /// # Errors
    /// [`LieError::InvalidTolerance`] when `opts` fails [`NewtonOptions::validate`];
    /// [`LieError::UnboundParameters`]; [`LieError::NewtonDidNotConverge`];
    /// [`LieError::SingularJacobian`]; shape errors.
    pub fn inverse_newton(
        &self,
        z: &[f64],
        guess: &[f64],
        opts: &NewtonOptions,
    ) -> Result<NewtonSolution, LieError> {
        check_point(z, self.n())?;
        check_point(guess, self.n())?;
        opts.validate()?;
        let values = self.values(&BTreeMap::new(), "Newton's method for T^-1")?;
        let mut maps = NewtonMaps::new(&self.t, &self.jacobian, &self.states, &values)?;
        maps.solve(z, guess, opts)
    }

    /// Evaluates the closed-form inverse at `z` (`None` when there is no closed form).
    ///
    /// # Errors
    /// [`LieError::UnboundParameters`], shape errors.
    pub fn inverse_closed_form(&self, z: &[f64]) -> Result<Option<Vec<f64>>, LieError> {
        let Some(inv) = &self.inverse else { return Ok(None) };
        check_point(z, self.n())?;
        let values = self.values(&BTreeMap::new(), "the closed-form T^-1")?;
        let mut nf = NumFn::new(&inv.x, &inv.z, &values)?;
        Ok(Some(nf.eval_vec(z)))
    }

    /// Checks $T^{-1}(T(x)) = x$ at the region's points: the closed form (if
    /// any) and Newton's method started from the region's centre. The relative
    /// error $\|\hat x - x\|_\infty / (1 + \|x\|_\infty)$ must stay below `tol`.
    ///
    /// # Errors
    /// [`LieError::InvalidTolerance`] unless `tol` is finite and `> 0` (a NaN `tol` would
    /// never flag a failure); region and evaluation errors.
    pub fn check_round_trip(&self, region: &Region, tol: f64) -> Result<RoundTripCheck, LieError> {
        crate::numeric::validate_positive_tol("round-trip tol", tol, "1e-9")?;
        // a closed form whose every pivot is a nonzero number, over an entire T, makes T a
        // bijection of R^n with that inverse: no point of any box can fail, so the grid (which
        // would look for other preimages) is left out and the random points cross-check it
        let (sample, settled) = region.settled_sample(&self.states, &self.params, |cross| {
            let pivots_nonzero = self.inverse.as_ref().is_some_and(|inv| {
                inv.steps.iter().all(|st| {
                    cross
                        .substitute(&st.coefficient)
                        .as_rational()
                        .is_some_and(|r| !r.is_zero())
                })
            });
            if pivots_nonzero && Expr::all_entire(&self.t) {
                Settled::Everywhere
            } else {
                Settled::No
            }
        })?;
        let n = self.n();
        let mut t = NumFn::new(&self.t, &self.states, &sample.params)?;
        let mut maps = NewtonMaps::new(&self.t, &self.jacobian, &self.states, &sample.params)?;
        let mut closed = match &self.inverse {
            Some(inv) => Some(NumFn::new(&inv.x, &inv.z, &sample.params)?),
            None => None,
        };
        let centre: Vec<f64> = region.bounds.iter().map(|(a, b)| 0.5 * (a + b)).collect();
        let rel = |a: &[f64], x: &[f64]| {
            let xn = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            a.iter().zip(x).fold(0.0f64, |m, (p, q)| m.max((p - q).abs())) / (1.0 + xn)
        };
        // inside the box up to the round trip's own relative tolerance
        let inside = |p: &[f64]| {
            p.iter().zip(&region.bounds).all(|(v, &(lo, hi))| {
                let slack = tol * (1.0 + lo.abs().max(hi.abs()));
                *v >= lo - slack && *v <= hi + slack
            })
        };
        let mut closed_max: Option<f64> = closed.as_ref().map(|_| 0.0);
        let mut closed_failures = vec![];
        let mut newton_max = 0.0f64;
        let mut newton_failures = vec![];
        let mut other_preimage = 0usize;
        let mut outside = 0usize;
        let mut inaccurate = 0usize;
        let opts = NewtonOptions::default();
        // every point costs Newton iterations over T and its Jacobian: at most
        // ROUND_TRIP_WORK DAG-node evaluations in all, spread evenly over the sample
        let size = Expr::node_count_of(&self.jacobian.concat()) + Expr::node_count_of(&self.t);
        let max_points = (ROUND_TRIP_WORK / size.max(1)).max(ROUND_TRIP_MIN_POINTS);
        let stride = sample.points.len().div_ceil(max_points).max(1);
        let points: Vec<&Vec<f64>> = sample.points.iter().step_by(stride).collect();
        t.expect_evaluations(points.len());
        if let Some(c) = closed.as_mut() {
            c.expect_evaluations(points.len());
        }
        for (i, x) in points.iter().copied().enumerate() {
            if i == ROUND_TRIP_PROBE_POINTS {
                // Newton's evaluations per point are known only by running it: after the
                // first points, announce what the rest will take at the same rate, so a long
                // pass compiles T and its Jacobian once, up front (values do not depend on it)
                let rest = points.len() - i;
                for f in [&mut maps.t, &mut maps.jac] {
                    let per_point = f.evaluations().div_ceil(i);
                    f.expect_evaluations(per_point * rest);
                }
            }
            let z = t.eval_vec(x);
            if let Some(c) = closed.as_mut() {
                let xh = c.eval_vec(&z);
                let e = rel(&xh, x);
                let e = if e.is_finite() { e } else { f64::INFINITY };
                closed_max = closed_max.map(|m| m.max(e));
                if e > tol {
                    closed_failures.push(x.clone());
                }
            }
            match maps.solve_continued(&z, &centre, &opts) {
                Ok(sol) => {
                    let e = rel(&sol.x, x);
                    // the same point reached inaccurately (an ill-conditioned Jacobian: the
                    // residual test holds while x is off by more than tol). Newton's residual
                    // test admits |T(x') - z| <= tol_N (1 + |z|), hence |x' - x| up to about
                    // |J(x)^-1| tol_N (1 + |z|) (with a factor 10 for the linearization)
                    let same_point = e > tol && {
                        let j = DMatrix::from_row_slice(n, n, &maps.jac.eval_vec(x));
                        let reach = j.try_inverse().map(|ji| {
                            let norm = ji
                                .row_iter()
                                .map(|r| r.iter().map(|v| v.abs()).sum::<f64>())
                                .fold(0.0, f64::max);
                            10.0 * norm * opts.tol * (1.0 + inf_norm(&z))
                        });
                        let d = sol.x.iter().zip(x).fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
                        reach.is_some_and(|r| d <= r)
                    };
                    if same_point {
                        inaccurate += 1;
                        newton_failures.push((
                            x.clone(),
                            format!(
                                "converged to x only within {e:.1e}: T's Jacobian is ill-conditioned there"
                            ),
                        ));
                    } else if e > tol && !inside(&sol.x) {
                        outside += 1;
                        // T(x') = T(x) with x' off the box says nothing of T on the box
                        newton_failures.push((
                            x.clone(),
                            format!("converged to a preimage outside the region {:?}", sol.x),
                        ));
                    } else if e > tol {
                        other_preimage += 1;
                        newton_failures
                            .push((x.clone(), format!("converged to another preimage {:?}", sol.x)));
                    } else {
                        newton_max = newton_max.max(e);
                    }
                }
                Err(err) => newton_failures.push((x.clone(), err.to_string())),
            }
        }
        let newton_failure_count = newton_failures.len();
        newton_failures.truncate(MAX_LISTED_POINTS);
        closed_failures.truncate(MAX_LISTED_POINTS);
        let holds = round_trip_holds(
            closed_max.is_some(),
            closed_failures.len(),
            other_preimage,
            newton_failure_count - other_preimage,
        );
        Ok(RoundTripCheck {
            points: points.len(),
            closed_form_max_error: closed_max,
            newton_max_error: newton_max,
            newton_failures,
            newton_failure_count,
            newton_other_preimage_count: other_preimage,
            newton_outside_count: outside,
            newton_inaccurate_count: inaccurate,
            closed_form_failures: closed_failures,
            tol,
            holds,
            settled,
            method: sample.method(),
            params: SampledParams::from(&sample),
        })
    }

    /// Compiles $T$, $\alpha$, $\beta$, $\partial T/\partial x$ and the closed-form
    /// inverse into allocation-free evaluators; every parameter must be bound.
    ///
    /// # Errors
    /// [`LieError::UnboundParameters`]; compilation errors.
    pub fn compile(&self) -> Result<CompiledTuple, LieError> {
        self.compile_with(&BTreeMap::new())
    }

    /// As [`FeedbackLinearization::compile`], with `params` giving (or overriding) parameter values.
    ///
    /// # Errors
    /// [`LieError::UnboundParameters`]; [`LieError::NonFiniteParameter`]; compilation errors.
    pub fn compile_with(&self, params: &BTreeMap<Symbol, f64>) -> Result<CompiledTuple, LieError> {
        for (p, v) in params {
            if !v.is_finite() {
                return Err(LieError::NonFiniteParameter {
                    name: p.name().to_string(),
                    value: *v,
                });
            }
        }
        let values = self.values(params, "compiling the tuple")?;
        let map: HashMap<Symbol, Expr> = values.iter().map(|(p, v)| (p.clone(), num_expr(*v))).collect();
        let sub = |e: &Expr| e.subs(&map);
        let t: Vec<Expr> = self.t.iter().map(sub).collect();
        // compile the smaller of the nested and the expanded form of each; the expansion is
        // tried within the budget of the printed `alpha (expanded)`: a derived alpha of 10^4
        // DAG nodes (10 states) expands into millions of monomials, never the smaller form
        let small = |e: Expr| match e.expand_within(crate::derivation::EXPANDED_ALPHA_BUDGET) {
            Some(x) if x.node_count() < e.node_count() => x,
            _ => e,
        };
        let ab = [small(sub(&self.alpha)), small(sub(&self.beta))];
        let jac: Vec<Expr> = self.jacobian.concat().iter().map(sub).collect();
        let inv = self
            .inverse
            .as_ref()
            .map(|i| (i.x.iter().map(sub).collect::<Vec<_>>(), i.z.clone()));
        CompiledTuple::build(&self.states, &t, &ab, &jac, inv)
    }
}

fn taken_names(sys: &ControlAffine) -> BTreeSet<Symbol> {
    let mut taken: BTreeSet<Symbol> = sys.states.iter().cloned().collect();
    taken.extend(sys.inputs.iter().cloned());
    taken.extend(sys.params.keys().cloned());
    taken
}

#[cfg(test)]
mod tests {
    use super::round_trip_holds;

    #[test]
    fn newton_that_does_not_converge_refutes_nothing_where_the_closed_form_holds() {
        // (closed form?, closed-form failures, other preimages, not converged)
        assert!(round_trip_holds(true, 0, 0, 0));
        assert!(
            round_trip_holds(true, 0, 0, 14),
            "the closed form verifies those points"
        );
        assert!(
            !round_trip_holds(false, 0, 0, 1),
            "no closed form: an unverified point"
        );
        assert!(
            !round_trip_holds(true, 0, 1, 0),
            "another preimage: T is not injective"
        );
        assert!(!round_trip_holds(true, 1, 0, 0), "the closed form fails");
        assert!(round_trip_holds(false, 0, 0, 0));
    }
}
