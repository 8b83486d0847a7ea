//! Resolved motion rate control (RMRC) and its variants on the kinematic
//! two-link arm $\dot q = u$, $r = \mathrm{fk}(q)$.
//!
//! All laws drive the task-space error $e = r_d - r(q)$ to zero. With
//! $\lambda > 0$ (default 1), $J = J(q)$, $J_d = J(q_d)$ (constant) and
//! $q_d$ the inverse-kinematics branch nearest $q_0$ (the slides' `invkin(rd, q0)`):
//!
//! | [`RmrcMethod`] | law $u = \dot q$ | MATLAB (slides) |
//! |---|---|---|
//! | `JacobianInverse` | $\lambda J^{-1} e$ (closed loop $\dot r = \lambda e$) | `rob0`: `dq = Ja\(rd-r)` |
//! | `ConstantJdInverse` | $\lambda J_d^{-1} e$ | `rob` with `K = inv(Jacd)` |
//! | `ConstantJdTranspose` | $\lambda J_d^{T} e$ | `rob` with `K = Jacd'` |
//! | `EsmSlide` | $\lambda J_{esm}^{-1} e$, $J_{esm} = \tfrac12 (J + J_d)$, i.e. $2\lambda (J+J_d)^{-1} e$ | the example slides' formula |
//! | `EsmCode` | $\tfrac{\lambda}{2} (J + J_d)^{-1} e = \tfrac{\lambda}{4} J_{esm}^{-1} e$ | `rob1`: `dq = (K+Ja)\(rd-r)/2`, `K = Jacd` |
//! | `DampedLeastSquares { mu }` | $\lambda J^T (J J^T + \mu^2 I)^{-1} e$ | — |
//! | `SvdThreshold { sigma_min }` | $\lambda J^{+}_{\sigma} e$: pseudo-inverse keeping singular values $> \sigma_{\min}$ | — |
//!
//! **The two ESM forms.** MATLAB's `\` and `/` have equal precedence and
//! associate left to right, so `(K+Ja)\(rd-r)/2` is `((K+Ja)\(rd-r))/2`
//! $= \tfrac12 (J+J_d)^{-1} e$. That is the literal reading of the ESM
//! definition slide, $u = \lambda\,\tfrac12 (J + J_d)^{-1} e$, but it is a
//! *quarter* of the example slides' $\lambda J_{esm}^{-1} e$ with
//! $J_{esm} = (J + J_d)/2$, since $J_{esm}^{-1} = 2 (J + J_d)^{-1}$.
//! Running both in the ode45 mode shows that the printed ESM sums
//! (84.33/401.02 and 0.00/270.15) come from `EsmCode` (see the crate README
//! and `tests/rmrc_table.rs`).
//!
//! **Singularities.** The laws that invert a configuration-dependent matrix
//! ($J$ for `JacobianInverse`, $J + J_d$ for the ESM forms) check its
//! smallest singular value at every evaluation of the right-hand side and
//! stop with [`ControlError::SingularJacobian`] when it falls below the
//! threshold $\sigma_{thr} = \varepsilon_J\, l_1 l_2 / (l_1 + l_2)$
//! ([`RmrcOptions::singular_rtol`], default [`SINGULAR_RTOL`]). Since
//! $\sigma_{\min}(J)\,\sigma_{\max}(J) = l_1 l_2 |\sin q_2|$ and
//! $\sigma_{\max} \le l_1 + l_2$, a configuration flagged for $J$ has
//! $|\sin q_2| < \varepsilon_J$. The run is stopped (not integrated into a
//! NaN trajectory) at the first accepted step after the flag. The constant
//! $J_d$ is checked once, before the run.
//!
//! ## References
//! - D. E. Whitney, "Resolved motion rate control of manipulators and human
//!   prostheses", IEEE Trans. Man-Machine Systems 10 (1969) 47–53.
//! - E. Malis, "Improving vision-based control using efficient second-order
//!   minimization techniques", ICRA 2004 (ESM).
//! - C. W. Wampler, "Manipulator inverse kinematic solutions based on vector
//!   formulations and damped least-squares methods", IEEE Trans. SMC 16 (1986).

use std::cell::Cell;

use brunovsky_ode::{Integrator, Span, Stats, Status};
use brunovsky_plants::{Elbow, TwoLinkArm};
use nalgebra::{Matrix2, Vector2};

use crate::error::ControlError;

/// Default relative singularity tolerance $\varepsilon_J$ (module docs): a
/// matrix the law inverts counts as singular when its smallest singular value
/// is below $10^{-6}\, l_1 l_2/(l_1 + l_2)$. At that point the joint rates are
/// of order $|e| / \sigma_{\min} \sim 10^6 |e|$: still finite, long before the
/// inverse overflows, but the integrator would need steps of order
/// $10^{-6}$ s to follow.
pub const SINGULAR_RTOL: f64 = 1e-6;

/// One of the RMRC laws of the module table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RmrcMethod {
    /// $u = \lambda J(q)^{-1} e$ (Whitney's RMRC; MATLAB `rob0`: `Ja\(rd-r)`).
    JacobianInverse,
    /// $u = \lambda J_d^{-1} e$, $J_d = J(q_d)$ constant.
    ConstantJdInverse,
    /// $u = \lambda J_d^{T} e$.
    ConstantJdTranspose,
    /// The example slides' ESM: $u = \lambda \big(\tfrac12 (J(q) + J_d)\big)^{-1} e$.
    EsmSlide,
    /// The MATLAB code's ESM (`rob1`): $u = \tfrac{\lambda}{2} (J(q) + J_d)^{-1} e$,
    /// a quarter of [`RmrcMethod::EsmSlide`]'s gain.
    EsmCode,
    /// Damped least squares: $u = \lambda J^T (J J^T + \mu^2 I)^{-1} e$, `mu > 0`.
    DampedLeastSquares {
        /// Damping $\mu$ (same units as $J$, length).
        mu: f64,
    },
    /// Truncated pseudo-inverse: $u = \lambda \sum_{\sigma_i > \sigma_{\min}} v_i u_i^T e / \sigma_i$
    /// ($J = \sum_i \sigma_i u_i v_i^T$); zero rate when both are below.
    SvdThreshold {
        /// Absolute threshold on the singular values of $J$ (length), `>= 0`.
        sigma_min: f64,
    },
}

impl RmrcMethod {
    /// The four methods of the slides' table, with the code's ESM form:
    /// `[JacobianInverse, ConstantJdInverse, ConstantJdTranspose, EsmCode]`.
    pub const SLIDES: [RmrcMethod; 4] = [
        RmrcMethod::JacobianInverse,
        RmrcMethod::ConstantJdInverse,
        RmrcMethod::ConstantJdTranspose,
        RmrcMethod::EsmCode,
    ];

    /// A short label: `J^-1`, `J_d^-1`, `J_d^T`, `ESM (slide)`, `ESM (code)`,
    /// `DLS mu=…`, `SVD sigma>…`.
    pub fn label(&self) -> String {
        match self {
            RmrcMethod::JacobianInverse => "J^-1".into(),
            RmrcMethod::ConstantJdInverse => "J_d^-1".into(),
            RmrcMethod::ConstantJdTranspose => "J_d^T".into(),
            RmrcMethod::EsmSlide => "ESM (slide)".into(),
            RmrcMethod::EsmCode => "ESM (code)".into(),
            RmrcMethod::DampedLeastSquares { mu } => format!("DLS mu={mu}"),
            RmrcMethod::SvdThreshold { sigma_min } => format!("SVD sigma>{sigma_min}"),
        }
    }

    /// Which matrix the law inverts at every evaluation, if any
    /// (`"J(q)"` or `"J(q) + J_d"`); those are checked for singularity.
    pub fn inverted_matrix(&self) -> Option<&'static str> {
        match self {
            RmrcMethod::JacobianInverse => Some("J(q)"),
            RmrcMethod::EsmSlide | RmrcMethod::EsmCode => Some("J(q) + J_d"),
            _ => None,
        }
    }

    /// Whether the law uses the constant $J_d$ (and so $q_d$ from inverse kinematics).
    pub fn uses_jd(&self) -> bool {
        matches!(
            self,
            RmrcMethod::ConstantJdInverse
                | RmrcMethod::ConstantJdTranspose
                | RmrcMethod::EsmSlide
                | RmrcMethod::EsmCode
        )
    }

    fn validate(&self) -> Result<(), ControlError> {
        match *self {
            RmrcMethod::DampedLeastSquares { mu } if !(mu.is_finite() && mu > 0.0) => {
                Err(ControlError::InvalidParameter {
                    name: "DampedLeastSquares mu".into(),
                    value: mu,
                    valid: "finite and > 0".into(),
                })
            }
            RmrcMethod::SvdThreshold { sigma_min } if !(sigma_min.is_finite() && sigma_min >= 0.0) => {
                Err(ControlError::InvalidParameter {
                    name: "SvdThreshold sigma_min".into(),
                    value: sigma_min,
                    valid: "finite and >= 0".into(),
                })
            }
            _ => Ok(()),
        }
    }
}

/// Options of an RMRC controller beyond the method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RmrcOptions {
    /// Gain $\lambda > 0$ (default 1).
    pub lambda: f64,
    /// Relative singularity tolerance $\varepsilon_J$ (module docs), in `(0, 1)`.
    pub singular_rtol: f64,
}

impl Default for RmrcOptions {
    /// `lambda = 1`, `singular_rtol = SINGULAR_RTOL`.
    fn default() -> Self {
        RmrcOptions {
            lambda: 1.0,
            singular_rtol: SINGULAR_RTOL,
        }
    }
}

/// The smallest and largest singular values of a 2×2 matrix, closed form:
/// $\sigma_{\max} = \tfrac12(\lVert(a+d, c-b)\rVert + \lVert(a-d, c+b)\rVert)$,
/// $\sigma_{\min} = |\det| / \sigma_{\max}$. Returns `(sigma_min, sigma_max)`.
pub fn singular_values_2x2(m: &Matrix2<f64>) -> (f64, f64) {
    let (a, b, c, d) = (m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]);
    let smax = 0.5 * ((a + d).hypot(c - b) + (a - d).hypot(c + b));
    if smax == 0.0 {
        return (0.0, 0.0);
    }
    ((a * d - b * c).abs() / smax, smax)
}

/// Solve the 2×2 system `m x = e` by Gaussian elimination with partial
/// pivoting (what MATLAB's `\` does for a square matrix).
fn solve_2x2(m: &Matrix2<f64>, e: &Vector2<f64>) -> Vector2<f64> {
    let (mut a, mut b, mut c, mut d) = (m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]);
    let (mut e0, mut e1) = (e[0], e[1]);
    if c.abs() > a.abs() {
        std::mem::swap(&mut a, &mut c);
        std::mem::swap(&mut b, &mut d);
        std::mem::swap(&mut e0, &mut e1);
    }
    let l = c / a;
    let u22 = d - l * b;
    let x1 = (e1 - l * e0) / u22;
    let x0 = (e0 - b * x1) / a;
    Vector2::new(x0, x1)
}

/// A configured RMRC law: arm, method, target, gain and (where used) the
/// constant $J_d$. Evaluate with [`RmrcController::rate`].
#[derive(Debug, Clone)]
pub struct RmrcController {
    arm: TwoLinkArm<f64>,
    method: RmrcMethod,
    rd: Vector2<f64>,
    options: RmrcOptions,
    q_d: Vector2<f64>,
    elbow_d: Elbow,
    j_d: Matrix2<f64>,
    j_d_inv: Matrix2<f64>,
    sigma_thr: f64,
}

/// A singular configuration met by a law (see [`ControlError::SingularJacobian`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingularHit {
    /// Configuration.
    pub q: Vector2<f64>,
    /// Smallest singular value of the inverted matrix.
    pub sigma_min: f64,
}

impl RmrcController {
    /// Configure the law for target `rd` from the initial configuration `q0`
    /// (which selects the inverse-kinematics branch $q_d$ nearest it).
    ///
    /// # Errors
    /// [`ControlError::Plant`] (unreachable or non-finite target, non-finite
    /// `q0`), [`ControlError::InvalidParameter`] for a bad `lambda`,
    /// `singular_rtol` or method parameter, [`ControlError::SingularTargetJacobian`]
    /// when $J_d$ is singular for a method that inverts it.
    pub fn new(
        arm: &TwoLinkArm<f64>,
        method: RmrcMethod,
        q0: &Vector2<f64>,
        rd: &Vector2<f64>,
        options: RmrcOptions,
    ) -> Result<Self, ControlError> {
        method.validate()?;
        let RmrcOptions {
            lambda,
            singular_rtol,
        } = options;
        if !(lambda.is_finite() && lambda > 0.0) {
            return Err(ControlError::InvalidParameter {
                name: "lambda".into(),
                value: lambda,
                valid: "finite and > 0".into(),
            });
        }
        if !(singular_rtol.is_finite() && singular_rtol > 0.0 && singular_rtol < 1.0) {
            return Err(ControlError::InvalidParameter {
                name: "singular_rtol".into(),
                value: singular_rtol,
                valid: "finite, in (0, 1)".into(),
            });
        }
        for (i, &v) in q0.iter().enumerate() {
            if !v.is_finite() {
                return Err(ControlError::InvalidParameter {
                    name: format!("q0[{i}]"),
                    value: v,
                    valid: "a finite angle (rad)".into(),
                });
            }
        }
        let (q_d, elbow_d) = arm.ik_nearest(rd, q0)?;
        let p = arm.params();
        let sigma_thr = singular_rtol * p.l1 * p.l2 / (p.l1 + p.l2);
        let j_d = arm.jacobian(&q_d);
        let mut j_d_inv = Matrix2::zeros();
        if method == RmrcMethod::ConstantJdInverse {
            let (smin, _) = singular_values_2x2(&j_d);
            if smin.is_nan() || smin <= sigma_thr {
                return Err(ControlError::SingularTargetJacobian {
                    q_d: [q_d[0], q_d[1]],
                    sigma_min: smin,
                    threshold: sigma_thr,
                });
            }
            // MATLAB: K = inv(Jacd)
            j_d_inv = j_d.try_inverse().ok_or(ControlError::SingularTargetJacobian {
                q_d: [q_d[0], q_d[1]],
                sigma_min: smin,
                threshold: sigma_thr,
            })?;
        }
        Ok(RmrcController {
            arm: arm.clone(),
            method,
            rd: *rd,
            options,
            q_d,
            elbow_d,
            j_d,
            j_d_inv,
            sigma_thr,
        })
    }

    /// The joint rate $u(q)$ of the law, or the singular configuration when
    /// the inverted matrix has $\sigma_{\min} <$ [`RmrcController::singular_threshold`].
    #[allow(non_snake_case)]
    pub fn rate(&self, q: &Vector2<f64>) -> Result<Vector2<f64>, SingularHit> {
        let lambda = self.options.lambda;
        let e = self.rd - self.arm.fk(q);
        match self.method {
            RmrcMethod::JacobianInverse => {
                let J = self.arm.jacobian(q);
                let (smin, _) = singular_values_2x2(&J);
                if smin.is_nan() || smin < self.sigma_thr {
                    return Err(SingularHit {
                        q: *q,
                        sigma_min: smin,
                    });
                }
                Ok(solve_2x2(&J, &e) * lambda)
            }
            RmrcMethod::ConstantJdInverse => Ok(self.j_d_inv * e * lambda),
            RmrcMethod::ConstantJdTranspose => Ok(self.j_d.transpose() * e * lambda),
            RmrcMethod::EsmSlide | RmrcMethod::EsmCode => {
                let S = self.arm.jacobian(q) + self.j_d; // K + Ja
                let (smin, _) = singular_values_2x2(&S);
                if smin.is_nan() || smin < self.sigma_thr {
                    return Err(SingularHit {
                        q: *q,
                        sigma_min: smin,
                    });
                }
                let x = solve_2x2(&S, &e);
                if self.method == RmrcMethod::EsmCode {
                    // ((K + Ja) \ (rd - r)) / 2
                    Ok(x / 2.0 * lambda)
                } else {
                    // ((K + Ja)/2)^-1 (rd - r) = 2 (K + Ja)^-1 (rd - r)
                    Ok(x * (2.0 * lambda))
                }
            }
            RmrcMethod::DampedLeastSquares { mu } => {
                let J = self.arm.jacobian(q);
                let A = J * J.transpose() + Matrix2::identity() * (mu * mu);
                Ok(J.transpose() * solve_2x2(&A, &e) * lambda)
            }
            RmrcMethod::SvdThreshold { sigma_min } => {
                let J = self.arm.jacobian(q);
                let svd = J.svd(true, true);
                let (u, vt) = (svd.u.expect("requested"), svd.v_t.expect("requested"));
                let mut x = Vector2::zeros();
                for i in 0..2 {
                    let s = svd.singular_values[i];
                    if s > sigma_min {
                        let ui = u.column(i);
                        let vi = vt.row(i).transpose();
                        x += vi * (ui.dot(&e) / s);
                    }
                }
                Ok(x * lambda)
            }
        }
    }

    /// The target inverse-kinematics solution $q_d$ (branch nearest $q_0$).
    pub fn q_d(&self) -> Vector2<f64> {
        self.q_d
    }

    /// The branch of $q_d$.
    pub fn elbow_d(&self) -> Elbow {
        self.elbow_d
    }

    /// $J_d = J(q_d)$.
    pub fn j_d(&self) -> Matrix2<f64> {
        self.j_d
    }

    /// The absolute singularity threshold $\varepsilon_J l_1 l_2/(l_1+l_2)$.
    pub fn singular_threshold(&self) -> f64 {
        self.sigma_thr
    }

    /// The method.
    pub fn method(&self) -> RmrcMethod {
        self.method
    }

    /// The target $r_d$.
    pub fn target(&self) -> Vector2<f64> {
        self.rd
    }
}

/// Per-output-time log of an RMRC run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RmrcSample {
    /// $\sigma_{\min}(J(q))$.
    pub sigma_min: f64,
    /// $\kappa(J(q)) = \sigma_{\max}/\sigma_{\min}$ (`inf` at a singularity).
    pub condition: f64,
    /// $V = |r_d - r(q)|^2$.
    pub v: f64,
    /// $|u(q)|$, the Euclidean norm of the commanded joint rate (`NaN` if singular).
    pub u_norm: f64,
}

/// The result of [`rmrc_run`].
#[derive(Debug, Clone, PartialEq)]
pub struct RmrcRun {
    /// The method.
    pub method: RmrcMethod,
    /// The gain used.
    pub lambda: f64,
    /// Output times.
    pub t: Vec<f64>,
    /// Configurations at the output times.
    pub q: Vec<Vector2<f64>>,
    /// Singular values, condition number, $V$ and $|u|$ at the output times.
    pub log: Vec<RmrcSample>,
    /// MATLAB's `sum(abs(dq))`: $\big(\sum_k |q_1(t_k)|, \sum_k |q_2(t_k)|\big)$ over the output times.
    pub sum_abs_q: [f64; 2],
    /// The last configuration.
    pub q_final: Vector2<f64>,
    /// $|r_d - r(q_{final})|$.
    pub final_error: f64,
    /// The inverse-kinematics target $q_d$ (branch nearest $q_0$).
    pub q_d: Vector2<f64>,
    /// Its branch.
    pub elbow_d: Elbow,
    /// Integrator statistics (steps, failed attempts, evaluations).
    pub stats: Stats,
}

impl RmrcRun {
    /// Smallest $\sigma_{\min}(J)$ over the output times.
    pub fn min_sigma(&self) -> f64 {
        self.log.iter().map(|s| s.sigma_min).fold(f64::INFINITY, f64::min)
    }

    /// Largest $|u|$ over the output times.
    pub fn peak_rate(&self) -> f64 {
        self.log.iter().map(|s| s.u_norm).fold(0.0, f64::max)
    }
}

/// Simulate $\dot q = u(q)$ under `method` from `q0` to target `rd` with
/// gain `lambda`, output at the times `tspan` (MATLAB-style, at least 2,
/// strictly monotone; the slides use `colon(0.0, 0.1, 20.0)`), integrated by
/// `solver` (the slides: [`brunovsky_ode::DormandPrince45::ode45`]).
///
/// Equivalent to MATLAB's `[~, dq] = ode45(@rob*, tspan, q0, [], rd, K); sum(abs(dq))`.
///
/// # Errors
/// As [`RmrcController::new`]; [`ControlError::SingularJacobian`] with the
/// configuration and time when the inverted matrix becomes singular;
/// [`ControlError::Ode`] when the integrator fails.
///
/// # Examples
/// ```
/// use brunovsky_control::{rmrc_run, RmrcMethod};
/// use brunovsky_ode::{colon, DormandPrince45};
/// use brunovsky_plants::TwoLinkArm;
/// use nalgebra::Vector2;
/// let tspan = colon(0.0, 0.1, 20.0).unwrap();
/// let run = rmrc_run(&TwoLinkArm::default(), RmrcMethod::JacobianInverse,
///     &Vector2::new(0.0, std::f64::consts::FRAC_PI_2), &Vector2::new(0.0, 1.0),
///     1.0, &tspan, &DormandPrince45::ode45()).unwrap();
/// assert_eq!(run.t.len(), 201);
/// assert!((run.sum_abs_q[0] - 97.19).abs() < 0.005);
/// ```
pub fn rmrc_run<I: Integrator>(
    arm: &TwoLinkArm<f64>,
    method: RmrcMethod,
    q0: &Vector2<f64>,
    rd: &Vector2<f64>,
    lambda: f64,
    tspan: &[f64],
    solver: &I,
) -> Result<RmrcRun, ControlError> {
    let options = RmrcOptions {
        lambda,
        ..RmrcOptions::default()
    };
    let ctrl = RmrcController::new(arm, method, q0, rd, options)?;
    rmrc_run_controller(&ctrl, q0, tspan, solver)
}

/// [`rmrc_run`] with a configured controller (for non-default options).
///
/// # Errors
/// As [`rmrc_run`].
pub fn rmrc_run_controller<I: Integrator>(
    ctrl: &RmrcController,
    q0: &Vector2<f64>,
    tspan: &[f64],
    solver: &I,
) -> Result<RmrcRun, ControlError> {
    // The first singular configuration met by the right-hand side, with its time.
    let hit: Cell<Option<(f64, SingularHit)>> = Cell::new(None);
    let mut rhs = |t: f64, q: &Vector2<f64>| match ctrl.rate(q) {
        Ok(u) => u,
        Err(h) => {
            if hit.get().is_none() {
                hit.set(Some((t, h)));
            }
            Vector2::zeros()
        }
    };
    let mut stop = |_t: f64, _q: &Vector2<f64>| hit.get().is_some();
    let result = solver.integrate(&mut rhs, q0, Span::tspan(tspan).terminate(&mut stop));
    if let Some((t, h)) = hit.get() {
        return Err(ControlError::SingularJacobian {
            q: [h.q[0], h.q[1]],
            t,
            sigma_min: h.sigma_min,
            threshold: ctrl.singular_threshold(),
            matrix: ctrl.method().inverted_matrix().unwrap_or("J(q)"),
        });
    }
    let sol = result?;
    debug_assert!(matches!(sol.status, Status::Completed));
    let arm = &ctrl.arm;
    let mut sum_abs_q = [0.0; 2];
    let mut log = Vec::with_capacity(sol.y.len());
    for q in &sol.y {
        sum_abs_q[0] += q[0].abs();
        sum_abs_q[1] += q[1].abs();
        let (smax, smin) = arm.singular_values(q);
        let condition = if smin == 0.0 { f64::INFINITY } else { smax / smin };
        let v = (ctrl.rd - arm.fk(q)).norm_squared();
        let u_norm = ctrl.rate(q).map(|u| u.norm()).unwrap_or(f64::NAN);
        log.push(RmrcSample {
            sigma_min: smin,
            condition,
            v,
            u_norm,
        });
    }
    let q_final = *sol.y.last().expect("a successful integration has output rows");
    Ok(RmrcRun {
        method: ctrl.method,
        lambda: ctrl.options.lambda,
        final_error: (ctrl.rd - arm.fk(&q_final)).norm(),
        t: sol.t,
        q: sol.y,
        log,
        sum_abs_q,
        q_final,
        q_d: ctrl.q_d,
        elbow_d: ctrl.elbow_d,
        stats: sol.stats,
    })
}

/// The slides' two RMRC examples and their printed sums (`l1 = l2 = 1`,
/// `tspan = 0:0.1:20`, MATLAB `ode45` defaults), plus the unrounded sums and
/// step statistics of an independent ode45 port (the seeds' README).
pub mod slides {
    use super::RmrcMethod;
    use nalgebra::Vector2;
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_8};

    /// One example's setup.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct Example {
        /// 1 or 2 (order in the slides).
        pub index: usize,
        /// Human-readable label.
        pub label: &'static str,
        /// Initial configuration $q_0$ (rad).
        pub q0: Vector2<f64>,
        /// Target $r_d$ (m).
        pub rd: Vector2<f64>,
    }

    /// Example 1: $q_0 = (0, \pi/2)$ ($r_0 = (1, 1)$), $r_d = (0, 1)$;
    /// example 2 (after the code): $q_0 = (0, \pi/8)$, $r_d = (1, 1)$.
    pub const EXAMPLES: [Example; 2] = [
        Example {
            index: 1,
            label: "q0=(0,pi/2), rd=(0,1)",
            q0: Vector2::new(0.0, FRAC_PI_2),
            rd: Vector2::new(0.0, 1.0),
        },
        Example {
            index: 2,
            label: "q0=(0,pi/8), rd=(1,1)",
            q0: Vector2::new(0.0, FRAC_PI_8),
            rd: Vector2::new(1.0, 1.0),
        },
    ];

    /// The slides' printed `sum(abs(dq))` (2 decimals) for `example` (1 or 2)
    /// and a method of [`RmrcMethod::SLIDES`]. The printed ESM pair is given
    /// for [`RmrcMethod::EsmCode`], the form that reproduces it;
    /// [`RmrcMethod::EsmSlide`] gets `None`.
    pub fn published(example: usize, method: RmrcMethod) -> Option<[f64; 2]> {
        use RmrcMethod::*;
        Some(match (example, method) {
            (1, JacobianInverse) => [97.19, 417.98],
            (1, ConstantJdInverse) => [102.41, 413.28],
            (1, ConstantJdTranspose) => [103.22, 415.68],
            (1, EsmCode) => [84.33, 401.02],
            (2, JacobianInverse) => [3.57, 308.58],
            (2, ConstantJdInverse) => [3.75, 298.35],
            (2, ConstantJdTranspose) => [14.39, 286.80],
            (2, EsmCode) => [0.00, 270.15],
            _ => return None,
        })
    }

    /// Unrounded sums and `(steps, failed, f-evals)` of the independent ode45
    /// port quoted in the seeds' README (no ESM rows there).
    pub fn port_reference(example: usize, method: RmrcMethod) -> Option<([f64; 2], [usize; 3])> {
        use RmrcMethod::*;
        Some(match (example, method) {
            (1, JacobianInverse) => ([97.186514, 417.977417], [16, 0, 97]),
            (1, ConstantJdInverse) => ([102.405598, 413.275009], [18, 0, 109]),
            (1, ConstantJdTranspose) => ([103.219128, 415.681899], [19, 0, 115]),
            (2, JacobianInverse) => ([3.571260, 308.576434], [25, 0, 151]),
            (2, ConstantJdInverse) => ([3.753992, 298.353016], [24, 0, 145]),
            (2, ConstantJdTranspose) => ([14.391214, 286.801331], [29, 0, 175]),
            _ => return None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solve_2x2_matches_inverse() {
        let m = Matrix2::new(0.1, 2.0, -3.0, 0.5);
        let e = Vector2::new(1.0, -2.0);
        let x = solve_2x2(&m, &e);
        assert!((m * x - e).norm() < 1e-14);
    }

    #[test]
    fn singular_values_closed_form() {
        let m = Matrix2::new(0.1, 2.0, -3.0, 0.5);
        let (smin, smax) = singular_values_2x2(&m);
        let s = m.singular_values();
        assert!((smax - s.max()).abs() < 1e-14 && (smin - s.min()).abs() < 1e-14);
    }

    #[test]
    fn slides_jd_for_example_one() {
        let arm = TwoLinkArm::default();
        let c = RmrcController::new(
            &arm,
            RmrcMethod::ConstantJdInverse,
            &Vector2::new(0.0, std::f64::consts::FRAC_PI_2),
            &Vector2::new(0.0, 1.0),
            RmrcOptions::default(),
        )
        .unwrap();
        let s3 = 3.0f64.sqrt();
        // slides: J_d = [-1 -1/2; 0 -sqrt3/2], J_d^-1 = [-1 1/sqrt3; 0 -2/sqrt3]
        assert!((c.j_d() - Matrix2::new(-1.0, -0.5, 0.0, -s3 / 2.0)).norm() < 1e-14);
        assert!((c.j_d_inv - Matrix2::new(-1.0, 1.0 / s3, 0.0, -2.0 / s3)).norm() < 1e-14);
    }

    #[test]
    fn all_laws_reduce_the_error_near_the_target() {
        // Each law's u is a descent direction for V = |e|^2 near q_d: dV/dt = -2 e^T J u < 0.
        let arm = TwoLinkArm::default();
        let q0 = Vector2::new(0.0, std::f64::consts::FRAC_PI_2);
        let rd = Vector2::new(0.0, 1.0);
        for m in [
            RmrcMethod::JacobianInverse,
            RmrcMethod::ConstantJdInverse,
            RmrcMethod::ConstantJdTranspose,
            RmrcMethod::EsmSlide,
            RmrcMethod::EsmCode,
            RmrcMethod::DampedLeastSquares { mu: 0.1 },
            RmrcMethod::SvdThreshold { sigma_min: 1e-3 },
        ] {
            let c = RmrcController::new(&arm, m, &q0, &rd, RmrcOptions::default()).unwrap();
            let q = c.q_d() + Vector2::new(0.05, -0.03);
            let e = rd - arm.fk(&q);
            let u = c.rate(&q).unwrap();
            let vdot = -2.0 * e.dot(&(arm.jacobian(&q) * u));
            assert!(vdot < 0.0, "{}: dV/dt = {vdot}", m.label());
        }
    }

    #[test]
    fn dls_and_svd_reduce_to_the_inverse_away_from_singularities() {
        let arm = TwoLinkArm::default();
        let q0 = Vector2::new(0.3, 1.2);
        let rd = Vector2::new(0.2, 1.1);
        let o = RmrcOptions::default();
        let inv = RmrcController::new(&arm, RmrcMethod::JacobianInverse, &q0, &rd, o).unwrap();
        let svd =
            RmrcController::new(&arm, RmrcMethod::SvdThreshold { sigma_min: 1e-3 }, &q0, &rd, o).unwrap();
        let dls =
            RmrcController::new(&arm, RmrcMethod::DampedLeastSquares { mu: 1e-6 }, &q0, &rd, o).unwrap();
        let u = inv.rate(&q0).unwrap();
        assert!((svd.rate(&q0).unwrap() - u).norm() < 1e-13 * u.norm());
        // DLS differs from J^-1 by O(mu^2 / sigma_min^2)
        assert!((dls.rate(&q0).unwrap() - u).norm() < 1e-10 * u.norm());
        // a threshold above sigma_max drops everything
        let none =
            RmrcController::new(&arm, RmrcMethod::SvdThreshold { sigma_min: 10.0 }, &q0, &rd, o).unwrap();
        assert_eq!(none.rate(&q0).unwrap(), Vector2::zeros());
    }

    #[test]
    fn esm_forms_differ_by_four() {
        let arm = TwoLinkArm::default();
        let q0 = Vector2::new(0.0, std::f64::consts::FRAC_PI_2);
        let rd = Vector2::new(0.0, 1.0);
        let o = RmrcOptions::default();
        let slide = RmrcController::new(&arm, RmrcMethod::EsmSlide, &q0, &rd, o).unwrap();
        let code = RmrcController::new(&arm, RmrcMethod::EsmCode, &q0, &rd, o).unwrap();
        let us = slide.rate(&q0).unwrap();
        let uc = code.rate(&q0).unwrap();
        assert!((us - uc * 4.0).norm() < 1e-14 * us.norm());
    }

    #[test]
    fn bad_parameters_are_named() {
        let arm = TwoLinkArm::default();
        let q0 = Vector2::new(0.0, 1.0);
        let rd = Vector2::new(0.0, 1.0);
        let o = RmrcOptions {
            lambda: -1.0,
            ..RmrcOptions::default()
        };
        assert!(matches!(
            RmrcController::new(&arm, RmrcMethod::JacobianInverse, &q0, &rd, o),
            Err(ControlError::InvalidParameter { .. })
        ));
        assert!(matches!(
            RmrcController::new(
                &arm,
                RmrcMethod::DampedLeastSquares { mu: 0.0 },
                &q0,
                &rd,
                RmrcOptions::default()
            ),
            Err(ControlError::InvalidParameter { .. })
        ));
        // unreachable target: the plant's typed error
        let far = Vector2::new(3.0, 0.0);
        assert!(matches!(
            RmrcController::new(
                &arm,
                RmrcMethod::JacobianInverse,
                &q0,
                &far,
                RmrcOptions::default()
            ),
            Err(ControlError::Plant(
                brunovsky_plants::PlantError::Unreachable { .. }
            ))
        ));
        // a target on the outer boundary: J_d singular
        let edge = Vector2::new(2.0, 0.0);
        assert!(matches!(
            RmrcController::new(
                &arm,
                RmrcMethod::ConstantJdInverse,
                &q0,
                &edge,
                RmrcOptions::default()
            ),
            Err(ControlError::SingularTargetJacobian { .. })
        ));
    }
}
