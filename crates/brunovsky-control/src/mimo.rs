//! The multi-input feedback-linearizing controller and its closed loop, for run-time `n`
//! and `m` (system files).
//!
//! With the MIMO tuple of brunovsky-lie ([`MimoLinearization`]): $z = T(x)$, the decoupling
//! matrix $A(x)$ and $b(x)$, the control
//! $$u = A(x)^{-1}\bigl(v - b(x)\bigr), \qquad v_i = k_i^\top z^{(i)}$$
//! (pole placement per chain: $z^{(i)} = (h_i, \dots, L_f^{r_i-1} h_i)$, $k_i$ from the poles of
//! chain $i$ in the project's convention, [`crate::poles::chain_gains_real`]) gives
//! $\dot z^{(i)} = (A_{r_i} + e_{r_i} k_i^\top) z^{(i)}$: decoupled chains with the chosen poles.
//!
//! $T$, $A$ and $b$ are one compiled program ([`brunovsky_sym::compile()`], parameters folded
//! in, shared subexpressions once); $A u = v - b$ is solved by Gaussian elimination with
//! partial pivoting in the controller's own buffers. [`MimoFeedbackLinearizing::control`] and
//! the closed loop [`MimoClosedLoop`] allocate nothing per call.
//!
//! ## References
//! A. Isidori, *Nonlinear Control Systems*, 3rd ed., Springer 1995, §5.3–5.4.

use brunovsky_lie::{ControlAffine, MimoLinearization};
use brunovsky_ode::{Integrator, Rhs, Stats};
use brunovsky_sym::{Compiled, Expr, Symbol, compile};
use nalgebra::{DMatrix, DVector, SVector};

use crate::error::ControlError;
use crate::feedback::{AffineDynamics, singular_crossing};

/// The MIMO feedback-linearizing controller (module docs).
#[derive(Debug, Clone)]
pub struct MimoFeedbackLinearizing {
    n: usize,
    m: usize,
    r: Vec<usize>,
    starts: Vec<usize>,
    /// per chain: the gains k_i (length r_i), concatenated in chain order
    k: Vec<f64>,
    prog: Compiled,
    inputs: Vec<f64>,
    work: Vec<f64>,
    /// [T (order), A (m*m, row-major), b (m)]
    out: Vec<f64>,
    lu: Vec<f64>,
    rhs: Vec<f64>,
}

impl MimoFeedbackLinearizing {
    /// The controller for the linearization `lin` of `sys` with gains `k[i]` per chain
    /// ($v_i = k_i^\top z^{(i)}$, `k[i]` of length $r_i$).
    ///
    /// # Errors
    /// [`ControlError::Shape`] when `k` does not have one gain vector of length $r_i$ per chain;
    /// parameter errors when `sys` has symbolic parameters; compilation errors.
    pub fn new(sys: &ControlAffine, lin: &MimoLinearization, k: &[Vec<f64>]) -> Result<Self, ControlError> {
        let m = lin.r.len();
        if k.len() != m {
            return Err(ControlError::Shape {
                what: "gains of the MIMO controller".into(),
                expected: format!("{m} gain vectors (one per chain)"),
                got: k.len().to_string(),
            });
        }
        for (i, (ki, &ri)) in k.iter().zip(&lin.r).enumerate() {
            if ki.len() != ri {
                return Err(ControlError::Shape {
                    what: format!("gains of chain {i}"),
                    expected: format!("{ri} entries (the chain's length r_{i})"),
                    got: ki.len().to_string(),
                });
            }
            if let Some(v) = ki.iter().find(|v| !v.is_finite()) {
                return Err(ControlError::InvalidParameter {
                    name: format!("gain of chain {i}"),
                    value: *v,
                    valid: "finite".into(),
                });
            }
        }
        if sys.states() != lin.states || sys.m() != m {
            return Err(ControlError::Shape {
                what: "system of the MIMO controller".into(),
                expected: format!(
                    "the {} states and {m} inputs of the linearization",
                    lin.states.len()
                ),
                got: format!("{} states, {} inputs", sys.n(), sys.m()),
            });
        }
        let (names, values) = crate::lyapunov::bound_params(sys, "the MIMO feedback-linearizing controller")?;
        let mut exprs: Vec<Expr> = lin.t.clone();
        exprs.extend(lin.a.iter().flatten().cloned());
        exprs.extend(lin.b.iter().cloned());
        let mut syms: Vec<Symbol> = sys.states().to_vec();
        syms.extend(names);
        let prog = compile(&exprs, &syms)?;
        let mut inputs = vec![0.0; sys.n()];
        inputs.extend(values);
        let work = vec![0.0; prog.workspace_len()];
        Ok(Self {
            n: sys.n(),
            m,
            r: lin.r.clone(),
            starts: lin.chain_starts.clone(),
            k: k.concat(),
            out: vec![0.0; exprs.len()],
            prog,
            inputs,
            work,
            lu: vec![0.0; m * m],
            rhs: vec![0.0; m],
        })
    }

    /// The controller with the poles `poles[i]` for chain $i$ ($r_i$ of them: `f64`, or
    /// `Complex64` with complex poles in conjugate pairs within the chain).
    ///
    /// # Errors
    /// As [`MimoFeedbackLinearizing::new`]; pole errors.
    pub fn with_poles<P: Copy + Into<crate::Complex64>>(
        sys: &ControlAffine,
        lin: &MimoLinearization,
        poles: &[Vec<P>],
    ) -> Result<Self, ControlError> {
        if poles.len() != lin.r.len() {
            return Err(ControlError::Shape {
                what: "poles of the MIMO controller".into(),
                expected: format!("{} pole lists (one per chain)", lin.r.len()),
                got: poles.len().to_string(),
            });
        }
        let mut k = vec![];
        for (p, &ri) in poles.iter().zip(&lin.r) {
            if p.len() != ri {
                return Err(ControlError::PoleCount { got: p.len(), n: ri });
            }
            k.push(crate::poles::chain_gains_of(p)?.as_slice().to_vec());
        }
        Self::new(sys, lin, &k)
    }

    /// Number of states.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Number of inputs (and chains).
    pub fn m(&self) -> usize {
        self.m
    }

    /// The chain lengths $r_i$.
    pub fn chains(&self) -> &[usize] {
        &self.r
    }

    /// The gains $k_i$ of chain `i`.
    ///
    /// # Panics
    /// When `i >= m`.
    #[track_caller]
    pub fn gains(&self, i: usize) -> &[f64] {
        &self.k[self.starts[i]..self.starts[i] + self.r[i]]
    }

    /// The closed-loop matrix of the linear part, $A_c + B_c K$ (block diagonal).
    pub fn closed_loop_matrix(&self) -> DMatrix<f64> {
        let (mut a, _) = brunovsky_lie::brunovsky_chains(&self.r);
        for (i, (&s, &ri)) in self.starts.iter().zip(&self.r).enumerate() {
            for c in 0..ri {
                a[(s + ri - 1, s + c)] += self.k[self.starts[i] + c];
            }
        }
        a
    }

    fn evaluate(&mut self, x: &[f64]) {
        self.inputs[..self.n].copy_from_slice(x);
        self.prog.eval(&self.inputs, &mut self.work, &mut self.out);
    }

    /// $z = T(x)$ into `z` ($\sum r_i$ entries).
    ///
    /// # Panics
    /// When `x` does not have `n` entries or `z` not $\sum r_i$.
    #[track_caller]
    pub fn transform(&mut self, x: &[f64], z: &mut [f64]) {
        assert_eq!(x.len(), self.n, "x needs n entries");
        let order: usize = self.r.iter().sum();
        assert_eq!(z.len(), order, "z needs sum r_i entries");
        self.evaluate(x);
        z.copy_from_slice(&self.out[..order]);
    }

    /// $u = A(x)^{-1}(v - b(x))$ for a given `v` (one entry per chain) into `u`.
    ///
    /// # Errors
    /// [`ControlError::SingularJacobian`]-like failure reported as
    /// [`ControlError::FieldNotEvaluable`] when $A(x)$ is singular or not finite at `x`.
    ///
    /// # Panics
    /// When the slices do not have `n`, `m`, `m` entries.
    #[track_caller]
    pub fn control_for(&mut self, x: &[f64], v: &[f64], u: &mut [f64]) -> Result<(), ControlError> {
        assert_eq!(x.len(), self.n, "x needs n entries");
        assert_eq!(v.len(), self.m, "v needs m entries");
        assert_eq!(u.len(), self.m, "u needs m entries");
        self.evaluate(x);
        self.solve(x, Some(v), u)
    }

    /// The regulating control $u = A^{-1}(K T(x) - b)$ into `u` (module docs).
    ///
    /// # Errors
    /// [`ControlError::FieldNotEvaluable`] when $A(x)$ is singular (relative pivot below
    /// `1e-14`) or an entry is not finite at `x`.
    ///
    /// # Panics
    /// When `x` does not have `n` entries or `u` not `m`.
    #[track_caller]
    pub fn control(&mut self, x: &[f64], u: &mut [f64]) -> Result<(), ControlError> {
        assert_eq!(x.len(), self.n, "x needs n entries");
        assert_eq!(u.len(), self.m, "u needs m entries");
        self.evaluate(x);
        self.solve(x, None, u)
    }

    /// $\det A(x)$ of the decoupling matrix at `x` (Gaussian elimination with partial pivoting;
    /// NaN when an entry of $A(x)$ is not finite).
    ///
    /// # Panics
    /// When `x` does not have `n` entries.
    #[track_caller]
    pub fn decoupling_det(&mut self, x: &[f64]) -> f64 {
        assert_eq!(x.len(), self.n, "x needs n entries");
        self.evaluate(x);
        let m = self.m;
        let order: usize = self.r.iter().sum();
        self.lu.copy_from_slice(&self.out[order..order + m * m]);
        if self.lu.iter().any(|v| !v.is_finite()) {
            return f64::NAN;
        }
        let mut det = 1.0;
        for c in 0..m {
            let p = (c..m).fold(c, |best, r| {
                if self.lu[r * m + c].abs() > self.lu[best * m + c].abs() {
                    r
                } else {
                    best
                }
            });
            let pivot = self.lu[p * m + c];
            if pivot == 0.0 {
                return 0.0;
            }
            if p != c {
                for j in 0..m {
                    self.lu.swap(c * m + j, p * m + j);
                }
                det = -det;
            }
            det *= pivot;
            for r in c + 1..m {
                let f = self.lu[r * m + c] / pivot;
                for j in c..m {
                    self.lu[r * m + j] -= f * self.lu[c * m + j];
                }
            }
        }
        det
    }

    /// Solves $A u = v - b$ with the evaluated outputs; `v = None` takes $v_i = k_i^\top z^{(i)}$.
    fn solve(&mut self, x: &[f64], v: Option<&[f64]>, u: &mut [f64]) -> Result<(), ControlError> {
        let m = self.m;
        let order: usize = self.starts.last().map_or(0, |s| s + self.r[m - 1]);
        for i in 0..m {
            let vi = match v {
                Some(v) => v[i],
                None => {
                    let s = self.starts[i];
                    (0..self.r[i]).map(|c| self.k[s + c] * self.out[s + c]).sum()
                }
            };
            self.rhs[i] = vi - self.out[order + m * m + i];
        }
        self.lu.copy_from_slice(&self.out[order..order + m * m]);
        let scale = self.lu.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if !scale.is_finite() || self.rhs.iter().any(|v| !v.is_finite()) {
            return Err(ControlError::FieldNotEvaluable {
                what: "the decoupling matrix A(x) or b(x)".into(),
                value: f64::NAN,
                x: x.to_vec(),
            });
        }
        // Gaussian elimination with partial pivoting, in place
        for c in 0..m {
            let (p, pv) = (c..m)
                .map(|r| (r, self.lu[r * m + c].abs()))
                .fold((c, -1.0), |best, cur| if cur.1 > best.1 { cur } else { best });
            if pv <= 1e-14 * scale {
                return Err(ControlError::FieldNotEvaluable {
                    what: "the decoupling matrix A(x) (singular)".into(),
                    value: pv,
                    x: x.to_vec(),
                });
            }
            if p != c {
                for j in 0..m {
                    self.lu.swap(c * m + j, p * m + j);
                }
                self.rhs.swap(c, p);
            }
            for r in c + 1..m {
                let f = self.lu[r * m + c] / self.lu[c * m + c];
                for j in c..m {
                    self.lu[r * m + j] -= f * self.lu[c * m + j];
                }
                self.rhs[r] -= f * self.rhs[c];
            }
        }
        for c in (0..m).rev() {
            let row = &self.lu[c * m..(c + 1) * m];
            let s = self.rhs[c]
                - row[c + 1..]
                    .iter()
                    .zip(&u[c + 1..])
                    .map(|(a, x)| a * x)
                    .sum::<f64>();
            u[c] = s / row[c];
        }
        Ok(())
    }
}

/// The closed loop $\dot x = f(x) + g(x)\,u(x)$ with the MIMO controller, as an [`Rhs`] for any
/// `N` equal to the system's run-time `n` (checked on construction). Allocates nothing per call.
/// A point where the controller fails (singular $A$) gives a non-finite derivative, which the
/// integrators report as an error.
#[derive(Debug, Clone)]
pub struct MimoClosedLoop<const N: usize> {
    plant: AffineDynamics,
    ctrl: MimoFeedbackLinearizing,
    u: Vec<f64>,
    dx: Vec<f64>,
}

impl<const N: usize> MimoClosedLoop<N> {
    /// The loop of `sys` under `ctrl`.
    ///
    /// # Errors
    /// [`ControlError::Shape`] when `N` or the controller's sizes differ from `sys`; parameter
    /// and compilation errors of the plant.
    pub fn new(sys: &ControlAffine, ctrl: MimoFeedbackLinearizing) -> Result<Self, ControlError> {
        if sys.n() != N || ctrl.n() != N || ctrl.m() != sys.m() {
            return Err(ControlError::Shape {
                what: "MIMO closed loop".into(),
                expected: format!("N = {N} states and the controller's {} inputs", ctrl.m()),
                got: format!("{} states, {} inputs", sys.n(), sys.m()),
            });
        }
        let m = sys.m();
        Ok(Self {
            plant: AffineDynamics::new(sys)?,
            ctrl,
            u: vec![0.0; m],
            dx: vec![0.0; N],
        })
    }

    /// The controller.
    pub fn controller(&mut self) -> &mut MimoFeedbackLinearizing {
        &mut self.ctrl
    }
}

impl<const N: usize> Rhs<N> for MimoClosedLoop<N> {
    fn eval(&mut self, _t: f64, y: &SVector<f64, N>) -> SVector<f64, N> {
        if self.ctrl.control(y.as_slice(), &mut self.u).is_err() {
            return SVector::from_element(f64::NAN);
        }
        self.plant.eval(y.as_slice(), &self.u, &mut self.dx);
        SVector::from_column_slice(&self.dx)
    }
}

/// The MIMO closed loop in $x$ beside its linear model, at the same output times
/// ([`compare_mimo_with_linear_model`]).
#[derive(Debug, Clone, PartialEq)]
pub struct MimoLinearModelComparison {
    /// Output times.
    pub t: Vec<f64>,
    /// $x(t)$ of the nonlinear closed loop.
    pub x: Vec<DVector<f64>>,
    /// $T(x(t))$.
    pub z_of_x: Vec<DVector<f64>>,
    /// The linear model $z(t)$, $\dot z = (A_c + B_c K) z$, $z(t_0) = T(x_0)$.
    pub z_model: Vec<DVector<f64>>,
    /// The inputs $u(t) = A(x)^{-1}(K T(x) - b(x))$ along the loop ($m$ entries each).
    pub u: Vec<DVector<f64>>,
    /// $\max_t \|T(x(t)) - z(t)\|_\infty$.
    pub max_deviation: f64,
    /// The time where it occurs.
    pub max_deviation_at: f64,
    /// $\max_t \|T(x(t)) - e^{(A_c + B_c K)(t - t_0)} T(x_0)\|_\infty$: against the exact
    /// solution of the linear model (matrix exponential).
    pub max_deviation_exact: f64,
    /// Work of the nonlinear integration.
    pub stats_plant: Stats,
    /// Work of the linear integration.
    pub stats_model: Stats,
    /// `Some((t_a, t_b))` when $\det A$ changes sign (or is zero or not finite) between the
    /// output times `t_a` and `t_b`: the trajectory crossed the singular set, where
    /// $u = A^{-1}(v - b)$ is unbounded even though $g(x)\,u$ may stay finite and the integrator
    /// step over it. The results then end at `t_a`.
    pub singular_crossing: Option<(f64, f64)>,
}

/// Simulates $\dot x = f(x) + g(x)\,u$ under the MIMO controller `ctrl` (full-state
/// linearization, $\sum r_i = n$) from `x0` at the output `times`, with the linear model
/// $\dot z = (A_c + B_c K) z$ from $z(t_0) = T(x_0)$ on the same integrator: in exact arithmetic
/// $T(x(t)) = z(t)$ (Isidori §5.4), so `max_deviation` measures the integration error and
/// `max_deviation_exact` the distance to $e^{(A_c + B_c K) t} T(x_0)$.
///
/// Where $\det A(x(t))$ leaves the sign it has at $x_0$ between two output times, the results
/// end at the earlier one and [`MimoLinearModelComparison::singular_crossing`] says where (a
/// crossing and return between two output times, or a touch without a sign change, is not
/// seen at the output times).
///
/// # Errors
/// [`ControlError::Shape`] when $\sum r_i \ne n$, when `x0` does not have $n$ entries or when
/// the controller's sizes differ from `sys`; [`ControlError::FieldNotEvaluable`] when $A(x_0)$ is
/// singular or $T$, $A$, $b$ are not finite at `x0`; [`ControlError::Ode`] when the integration
/// fails (a trajectory reaching $\det A = 0$ makes the input NaN, reported as the integrator's
/// `NonFinite` at that time); [`ControlError::NonFiniteSimulation`].
pub fn compare_mimo_with_linear_model<I: Integrator>(
    sys: &ControlAffine,
    ctrl: &mut MimoFeedbackLinearizing,
    x0: &[f64],
    times: &[f64],
    integrator: &I,
) -> Result<MimoLinearModelComparison, ControlError> {
    let n = ctrl.n();
    let order: usize = ctrl.chains().iter().sum();
    if order != n || sys.n() != n || sys.m() != ctrl.m() {
        return Err(ControlError::Shape {
            what: "MIMO closed loop beside its linear model".into(),
            expected: format!(
                "full-state linearization (sum of the relative degrees = n = {}) with {} inputs",
                sys.n(),
                sys.m()
            ),
            got: format!(
                "relative degrees {:?} over {n} states, {} inputs",
                ctrl.chains(),
                ctrl.m()
            ),
        });
    }
    if x0.len() != n {
        return Err(ControlError::Shape {
            what: "initial state x0".into(),
            expected: format!("{n} entries"),
            got: format!("{}", x0.len()),
        });
    }
    let t0 = times.first().copied().unwrap_or(0.0);
    // the start: T, A and b evaluable and A nonsingular, else the controller says where
    let mut u0 = vec![0.0; ctrl.m()];
    ctrl.control(x0, &mut u0)?;
    let mut z0 = DVector::zeros(n);
    ctrl.transform(x0, z0.as_mut_slice());
    if z0.iter().any(|v| !v.is_finite()) {
        return Err(ControlError::NonFiniteSimulation {
            what: "T(x0)".into(),
            t: t0,
        });
    }
    let mut plant = AffineDynamics::new(sys)?;
    let mut run = crate::sim::simulate_dyn(integrator, &mut plant, ctrl, x0, times)?;
    // past a crossing of det A = 0 the results end
    let crossing = singular_crossing(&run.t, &run.x, |x| ctrl.decoupling_det(x.as_slice()));
    if let Some((j, _)) = crossing {
        run.t.truncate(j);
        run.x.truncate(j);
        run.u.truncate(j);
    }
    let singular_crossing = crossing.map(|(_, c)| c);
    let kept = run.t.len();
    let a = ctrl.closed_loop_matrix();
    let mut lin = |_t: f64, z: &DVector<f64>, dz: &mut DVector<f64>| dz.gemv(1.0, &a, z, 0.0);
    // (at least two output times for the integrator; the extra one is dropped)
    let mut model = integrator.solve_at_dyn(&mut lin, &times[..kept.max(2)], &z0)?;
    model.t.truncate(kept);
    model.y.truncate(kept);
    let mut z_of_x = Vec::with_capacity(run.t.len());
    let mut max_deviation = 0.0f64;
    let mut max_deviation_at = t0;
    let mut max_deviation_exact = 0.0f64;
    for ((t, x), zm) in run.t.iter().zip(&run.x).zip(&model.y) {
        let mut z = DVector::zeros(n);
        ctrl.transform(x.as_slice(), z.as_mut_slice());
        let d = (&z - zm).amax();
        if !d.is_finite() {
            return Err(ControlError::NonFiniteSimulation {
                what: "T(x(t)) - z(t)".into(),
                t: *t,
            });
        }
        if d > max_deviation {
            max_deviation = d;
            max_deviation_at = *t;
        }
        let exact = (&a * (*t - t0)).exp() * &z0;
        max_deviation_exact = max_deviation_exact.max((&z - exact).amax());
        z_of_x.push(z);
    }
    Ok(MimoLinearModelComparison {
        t: run.t,
        x: run.x,
        z_of_x,
        z_model: model.y,
        u: run.u,
        max_deviation,
        max_deviation_at,
        max_deviation_exact,
        stats_plant: run.stats,
        stats_model: model.stats,
        singular_crossing,
    })
}
