//! Elastic-joint arms of any size (Spong's reduced model) and their feedback-linearizing law,
//! evaluated numerically by recursive Newton–Euler passes over Taylor series in time.
//!
//! # The model
//! Each joint is a linear spring of stiffness $K_i > 0$ between the link coordinate $q_i$ and the
//! motor coordinate $\theta_i$ (referred to the link side through the gear), the motor rotor has
//! the inertia $B_i > 0$ (link side, $G_i^2 J_{m,i}$ of the robot file or given):
//!
//! $$M(q)\,\ddot q + c(q,\dot q) + g(q) = K(\theta - q),\qquad B\,\ddot\theta + K(\theta - q) = u,$$
//!
//! with $M, c, g$ the rigid link model *without* the armature (which is the motor side's $B$),
//! $K = \operatorname{diag} K_i$, $B = \operatorname{diag} B_i$, the state
//! $x = (q, \dot q, \theta, \dot\theta) \in \mathbb{R}^{4n}$ and the motor torques $u \in \mathbb{R}^n$.
//! Any number of joints, revolute or prismatic, standard or modified DH: the links are a
//! [`Chain`] ([`Robot::chain`], DH tables and URDF files alike).
//!
//! # The linearizing law
//! The outputs $y = q$ have the vector relative degree $(4, \dots, 4)$: differentiating the link
//! equation twice and eliminating $\ddot\theta$ with the motor equation,
//!
//! $$q^{(4)} = A(x)\,u + b(x),\qquad A = M^{-1} K B^{-1},\qquad
//!   b = -M^{-1}\bigl(K B^{-1} K (\theta - q) + K \ddot q + r_2\bigr),$$
//!
//! where $r_2$ is $\frac{d^2}{dt^2}\,\mathrm{rnea}(q, \dot q, \ddot q)$ along the motion with
//! $q^{(4)}$ set to zero (the highest derivative enters linearly, through $M$). The law
//! $u = A^{-1}(v - b) = B K^{-1}(M v + r_2 + K\ddot q) + K(\theta - q)$ makes $q^{(4)} = v$, and the
//! normal-form coordinates are $z = T(x) = (q, \dot q, \ddot q, q^{(3)})$. At a state:
//!
//! 1. $M(q)$ by the composite-rigid-body algorithm ([`spatial::crba`]; the passes are [`spatial::rnea`] over `f64` and Taylor series) and its Cholesky factor;
//! 2. $\ddot q = M^{-1}\bigl(K(\theta - q) - \mathrm{rnea}(q, \dot q, 0)\bigr)$ (one `f64` pass);
//! 3. $q^{(3)} = M^{-1}\bigl(K(\dot\theta - \dot q) - r_1\bigr)$, $r_1$ the $t^1$ coefficient of
//!    RNEA over degree-1 Taylor series $q(t), \dot q(t), \ddot q(t)$ with $q^{(3)} = 0$;
//! 4. $r_2 = 2\times$ the $t^2$ coefficient of RNEA over degree-2 series with $q^{(4)} = 0$.
//!
//! That is three RNEA passes (O(n) each) and one CRBA and Cholesky: no closed forms, exact to
//! rounding. Every value it gives is labelled [`METHOD_NUMERIC`].
//!
//! # The verdict by structure
//! For this model class linearizability is a theorem ([`ElasticArm::structure`], labelled
//! [`METHOD_STRUCTURE`]): if every joint moves inertia ($s_j^T I_j s_j > 0$ for the joint's motion
//! $s_j$ and its body's spatial inertia $I_j$, which holds for positive masses with positive
//! definite inertias), then $M(q)$ is symmetric positive definite for every $q$ (for
//! $\dot q \ne 0$ let $j$ be the first joint with $\dot q_j \ne 0$: body $j$ moves with
//! $s_j \dot q_j$ and its kinetic energy is $\frac12 \dot q_j^2 s_j^T I_j s_j > 0$); with $K$, $B$
//! positive diagonal $\det A = \det K \det B^{-1} / \det M \ne 0$ everywhere, the relative degrees
//! sum to $4n$, and the system is input-state linearizable on the whole state space with the
//! outputs $q$ ($T$ is a global diffeomorphism: $\theta = q + K^{-1}(M\ddot q + c + g)$).
//!
//! ## References
//! - M. W. Spong, "Modeling and control of elastic joint robots", ASME J. Dyn. Syst. Meas.
//!   Control 109 (1987) 310–319.
//! - G. Buondonno, A. De Luca, "A recursive Newton–Euler algorithm for robots with elastic joints
//!   and its application to control", IEEE/RSJ IROS 2015, 5526–5532.
//! - A. Griewank, A. Walther, *Evaluating Derivatives*, 2nd ed., SIAM 2008, ch. 13.

// index loops mirror the matrix formulas
#![allow(clippy::needless_range_loop)]

use brunovsky_ode::{DormandPrince45, Integrator, Stats};
use brunovsky_sym::Taylor;
use nalgebra::{Complex, DMatrix, DVector, Matrix3, Matrix4, Vector3, Vector4};

use crate::RobotError;
use crate::robot::{JointType, Robot};
use crate::spatial::{self, Chain};

/// The label of every value computed by the Taylor-mode RNEA.
pub const METHOD_NUMERIC: &str = "numeric (Taylor-mode RNEA)";

/// The label of the linearizability verdict from the model class's theorem.
pub const METHOD_STRUCTURE: &str = "structure";

/// Spong's elastic-joint model of a serial chain (see the [module documentation](self)).
#[derive(Debug, Clone)]
pub struct ElasticArm {
    chain: Chain,
    k: Vec<f64>,
    b: Vec<f64>,
}

fn check_positive(what: &str, v: &[f64], n: usize) -> Result<(), RobotError> {
    if v.len() != n {
        return Err(RobotError::Dimension {
            what: what.into(),
            expected: n,
            got: v.len(),
        });
    }
    for (i, &x) in v.iter().enumerate() {
        if !(x.is_finite() && x > 0.0) {
            return Err(RobotError::Value {
                what: format!("{what} of joint {}", i + 1),
                value: x,
                expected: "expected a finite value > 0".into(),
            });
        }
    }
    Ok(())
}

/// The outputs of the law at one state: $T(x)$, $A(x)$, $b(x)$ with $q^{(4)} = A u + b$.
#[derive(Debug, Clone, PartialEq)]
pub struct Linearization {
    /// $T(x) = (q, \dot q, \ddot q, q^{(3)})$, $4n$ entries.
    pub t: Vec<f64>,
    /// The decoupling matrix $A = M^{-1} K B^{-1}$ ($n \times n$).
    pub a: DMatrix<f64>,
    /// The drift $b(x)$ ($n$).
    pub b: DVector<f64>,
    /// How the values were computed: [`METHOD_NUMERIC`].
    pub method: &'static str,
}

/// Buffers of the law's evaluation, reused across calls ([`ElasticArm::workspace`]).
#[derive(Debug, Clone)]
pub struct ElasticWorkspace {
    n: usize,
    m: DMatrix<f64>,
    l: Vec<f64>,
    qdd: Vec<f64>,
    q3: Vec<f64>,
    r2: Vec<f64>,
    tmp: Vec<f64>,
    zeros: Vec<f64>,
    s1: [Vec<Taylor<2>>; 3],
    s2: [Vec<Taylor<3>>; 3],
}

impl ElasticWorkspace {
    /// $M(q)$ of the last evaluation.
    pub fn mass_matrix(&self) -> &DMatrix<f64> {
        &self.m
    }
    /// $\ddot q$ of the last evaluation.
    pub fn qdd(&self) -> &[f64] {
        &self.qdd
    }
    /// $q^{(3)}$ of the last evaluation.
    pub fn q3(&self) -> &[f64] {
        &self.q3
    }
    /// $r_2$ of the last law evaluation (the second time derivative of the link torques with
    /// $q^{(4)} = 0$).
    pub fn r2(&self) -> &[f64] {
        &self.r2
    }
}

/// In-place Cholesky factorization of the column-major `n x n` matrix `a` (lower triangle
/// written, `a = L L^T`); `Err((i, pivot))` at the first non-positive pivot.
fn cholesky(a: &mut [f64], n: usize) -> Result<(), (usize, f64)> {
    for j in 0..n {
        let mut d = a[j + j * n];
        for k in 0..j {
            d -= a[j + k * n] * a[j + k * n];
        }
        if !(d > 0.0 && d.is_finite()) {
            return Err((j, d));
        }
        let d = d.sqrt();
        a[j + j * n] = d;
        for i in j + 1..n {
            let mut s = a[i + j * n];
            for k in 0..j {
                s -= a[i + k * n] * a[j + k * n];
            }
            a[i + j * n] = s / d;
        }
    }
    Ok(())
}

/// Solves `L L^T x = b` in place with the factor of [`cholesky`].
fn chol_solve(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i + k * n] * b[k];
        }
        b[i] = s / l[i + i * n];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[k + i * n] * b[k];
        }
        b[i] = s / l[i + i * n];
    }
}

impl ElasticArm {
    /// The elastic-joint model of `robot` (any geometry: DH table or URDF) with joint stiffnesses `stiffness` (N m/rad or N/m, one
    /// per joint) and motor inertias `motor_inertia` (link side; `None`: $G_i^2 J_{m,i}$ of the
    /// robot file).
    ///
    /// # Errors
    /// [`RobotError::Dimension`] when a vector does not have one entry per joint;
    /// [`RobotError::Value`] for a stiffness or motor inertia that is not finite and positive (a
    /// robot file without motor inertias needs `motor_inertia`).
    pub fn new(robot: &Robot, stiffness: &[f64], motor_inertia: Option<&[f64]>) -> Result<Self, RobotError> {
        let b = match motor_inertia {
            Some(b) => b.to_vec(),
            None => robot.armature(),
        };
        let what_b = if motor_inertia.is_some() {
            "motor inertia B"
        } else {
            "motor inertia B (G^2 Jm of the robot file; give it explicitly if the file has none)"
        };
        check_positive("stiffness K", stiffness, robot.dof())?;
        check_positive(what_b, &b, robot.dof())?;
        ElasticArm::from_chain(robot.chain(false), stiffness, &b)
    }

    /// The elastic-joint model of the links `chain` (their armature is dropped: the rotor
    /// inertia is the motor side's `motor_inertia`).
    ///
    /// # Errors
    /// As [`ElasticArm::new`].
    pub fn from_chain(
        mut chain: Chain,
        stiffness: &[f64],
        motor_inertia: &[f64],
    ) -> Result<Self, RobotError> {
        let n = chain.dof();
        check_positive("stiffness K", stiffness, n)?;
        check_positive("motor inertia B", motor_inertia, n)?;
        for body in &mut chain.bodies {
            body.armature = 0.0;
        }
        Ok(ElasticArm {
            chain,
            k: stiffness.to_vec(),
            b: motor_inertia.to_vec(),
        })
    }

    /// Number of joints $n$ (the state has $4n$ entries, the input $n$).
    pub fn dof(&self) -> usize {
        self.chain.dof()
    }

    /// The link chain (armature removed).
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The joint stiffnesses $K_i$.
    pub fn stiffness(&self) -> &[f64] {
        &self.k
    }

    /// The motor inertias $B_i$.
    pub fn motor_inertia(&self) -> &[f64] {
        &self.b
    }

    /// Buffers for [`ElasticArm::control`], [`ElasticArm::normal_form`] and
    /// [`ElasticArm::state_derivative`].
    pub fn workspace(&self) -> ElasticWorkspace {
        let n = self.dof();
        ElasticWorkspace {
            n,
            m: DMatrix::zeros(n, n),
            l: vec![0.0; n * n],
            qdd: vec![0.0; n],
            q3: vec![0.0; n],
            r2: vec![0.0; n],
            tmp: vec![0.0; n],
            zeros: vec![0.0; n],
            s1: std::array::from_fn(|_| vec![Taylor::default(); n]),
            s2: std::array::from_fn(|_| vec![Taylor::default(); n]),
        }
    }

    fn check_len(&self, what: &str, v: &[f64], expected: usize) -> Result<(), RobotError> {
        if v.len() != expected {
            return Err(RobotError::Dimension {
                what: what.into(),
                expected,
                got: v.len(),
            });
        }
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(RobotError::Value {
                what: format!("{what}[{i}]"),
                value: v[i],
                expected: "expected a finite number".into(),
            });
        }
        Ok(())
    }

    fn check_ws(&self, ws: &ElasticWorkspace) {
        assert_eq!(ws.n, self.dof(), "ElasticWorkspace of another arm");
    }

    /// $M(q)$, its factor and $\ddot q$ into `ws` (step 1 and 2 of the module documentation).
    fn acceleration(&self, x: &[f64], ws: &mut ElasticWorkspace) -> Result<(), RobotError> {
        let n = self.dof();
        self.check_len("x (q, qd, theta, thetad)", x, 4 * n)?;
        self.check_ws(ws);
        let (q, rest) = x.split_at(n);
        let (qd, rest) = rest.split_at(n);
        let th = &rest[..n];
        ws.m = link_crba(&self.chain, q);
        ws.l.copy_from_slice(ws.m.as_slice());
        cholesky(&mut ws.l, n).map_err(|(i, d)| RobotError::Value {
            what: format!("the Cholesky pivot {} of M(q)", i + 1),
            value: d,
            expected: "expected M(q) positive definite (every joint must move mass or inertia)".into(),
        })?;
        let tau0 = link_rnea(&self.chain, q, qd, &ws.zeros);
        for i in 0..n {
            ws.qdd[i] = self.k[i] * (th[i] - q[i]) - tau0[i];
        }
        chol_solve(&ws.l, n, &mut ws.qdd);
        Ok(())
    }

    /// Everything of the law at `x` into `ws`: $M$, $\ddot q$, $q^{(3)}$ and $r_2$.
    fn evaluate(&self, x: &[f64], ws: &mut ElasticWorkspace) -> Result<(), RobotError> {
        self.acceleration(x, ws)?;
        let n = self.dof();
        let (q, qd, thd) = (&x[..n], &x[n..2 * n], &x[3 * n..4 * n]);
        for i in 0..n {
            ws.s1[0][i] = Taylor::new([q[i], qd[i]]);
            ws.s1[1][i] = Taylor::new([qd[i], ws.qdd[i]]);
            ws.s1[2][i] = Taylor::new([ws.qdd[i], 0.0]);
        }
        let tau1 = link_rnea(&self.chain, &ws.s1[0], &ws.s1[1], &ws.s1[2]);
        for i in 0..n {
            ws.q3[i] = self.k[i] * (thd[i] - qd[i]) - tau1[i].c[1];
        }
        chol_solve(&ws.l, n, &mut ws.q3);
        for i in 0..n {
            ws.s2[0][i] = Taylor::new([q[i], qd[i], 0.5 * ws.qdd[i]]);
            ws.s2[1][i] = Taylor::new([qd[i], ws.qdd[i], 0.5 * ws.q3[i]]);
            ws.s2[2][i] = Taylor::new([ws.qdd[i], ws.q3[i], 0.0]);
        }
        let tau2 = link_rnea(&self.chain, &ws.s2[0], &ws.s2[1], &ws.s2[2]);
        for i in 0..n {
            ws.r2[i] = 2.0 * tau2[i].c[2];
        }
        Ok(())
    }

    /// The linearizing law $u = A^{-1}(v - b) = B K^{-1}(M v + r_2 + K\ddot q) + K(\theta - q)$
    /// at the state `x` ($4n$) for the new input `v` ($n$), written into `u` ($n$); `ws` keeps
    /// $M$, $\ddot q$, $q^{(3)}$ for [`ElasticWorkspace::qdd`] and friends. The buffers of `ws`
    /// are reused; the rigid-body passes allocate their O(n) result vectors.
    ///
    /// # Errors
    /// [`RobotError::Dimension`] for wrong lengths, [`RobotError::Value`] for a non-finite entry
    /// or an $M(q)$ that is not numerically positive definite.
    ///
    /// # Panics
    /// If `ws` belongs to an arm with another number of joints.
    pub fn control(
        &self,
        x: &[f64],
        v: &[f64],
        ws: &mut ElasticWorkspace,
        u: &mut [f64],
    ) -> Result<(), RobotError> {
        let n = self.dof();
        self.check_len("v", v, n)?;
        if u.len() != n {
            return Err(RobotError::Dimension {
                what: "u".into(),
                expected: n,
                got: u.len(),
            });
        }
        self.evaluate(x, ws)?;
        let (q, th) = (&x[..n], &x[2 * n..3 * n]);
        for i in 0..n {
            let mut mv = 0.0;
            for j in 0..n {
                mv += ws.m[(i, j)] * v[j];
            }
            u[i] =
                self.b[i] / self.k[i] * (mv + ws.r2[i] + self.k[i] * ws.qdd[i]) + self.k[i] * (th[i] - q[i]);
        }
        Ok(())
    }

    /// $T(x) = (q, \dot q, \ddot q, q^{(3)})$ into `z` ($4n$).
    ///
    /// # Errors
    /// As [`ElasticArm::control`].
    pub fn normal_form(&self, x: &[f64], ws: &mut ElasticWorkspace, z: &mut [f64]) -> Result<(), RobotError> {
        let n = self.dof();
        if z.len() != 4 * n {
            return Err(RobotError::Dimension {
                what: "z".into(),
                expected: 4 * n,
                got: z.len(),
            });
        }
        self.evaluate(x, ws)?;
        z[..2 * n].copy_from_slice(&x[..2 * n]);
        z[2 * n..3 * n].copy_from_slice(&ws.qdd);
        z[3 * n..].copy_from_slice(&ws.q3);
        Ok(())
    }

    /// $T(x)$, $A(x)$ and $b(x)$ at `x` (allocating; for loops use [`ElasticArm::control`]).
    ///
    /// # Errors
    /// As [`ElasticArm::control`].
    pub fn linearization(&self, x: &[f64]) -> Result<Linearization, RobotError> {
        let n = self.dof();
        let mut ws = self.workspace();
        let mut t = vec![0.0; 4 * n];
        self.normal_form(x, &mut ws, &mut t)?;
        let (q, th) = (&x[..n], &x[2 * n..3 * n]);
        for i in 0..n {
            ws.tmp[i] =
                -(self.k[i] * self.k[i] / self.b[i] * (th[i] - q[i]) + self.k[i] * ws.qdd[i] + ws.r2[i]);
        }
        chol_solve(&ws.l, n, &mut ws.tmp);
        let b = DVector::from_column_slice(&ws.tmp);
        let mut a = DMatrix::zeros(n, n);
        for j in 0..n {
            let mut col = vec![0.0; n];
            col[j] = self.k[j] / self.b[j];
            chol_solve(&ws.l, n, &mut col);
            a.set_column(j, &DVector::from_vec(col));
        }
        Ok(Linearization {
            t,
            a,
            b,
            method: METHOD_NUMERIC,
        })
    }

    /// The open-loop state derivative $\dot x = (\dot q, \ddot q, \dot\theta, B^{-1}(u - K(\theta - q)))$
    /// into `dx` ($4n$).
    ///
    /// # Errors
    /// As [`ElasticArm::control`].
    pub fn state_derivative(
        &self,
        x: &[f64],
        u: &[f64],
        ws: &mut ElasticWorkspace,
        dx: &mut [f64],
    ) -> Result<(), RobotError> {
        let n = self.dof();
        self.check_len("u", u, n)?;
        if dx.len() != 4 * n {
            return Err(RobotError::Dimension {
                what: "dx".into(),
                expected: 4 * n,
                got: dx.len(),
            });
        }
        self.acceleration(x, ws)?;
        self.write_derivative(x, u, ws, dx);
        Ok(())
    }

    fn write_derivative(&self, x: &[f64], u: &[f64], ws: &ElasticWorkspace, dx: &mut [f64]) {
        let n = self.dof();
        dx[..n].copy_from_slice(&x[n..2 * n]);
        dx[n..2 * n].copy_from_slice(&ws.qdd);
        dx[2 * n..3 * n].copy_from_slice(&x[3 * n..]);
        for i in 0..n {
            dx[3 * n + i] = (u[i] - self.k[i] * (x[2 * n + i] - x[i])) / self.b[i];
        }
    }

    /// The state with the normal-form coordinates `z` $= (q, \dot q, \ddot q, q^{(3)})$:
    /// $\theta = q + K^{-1}(M\ddot q + c + g)$, $\dot\theta = \dot q + K^{-1}(M q^{(3)} + r_1)$
    /// (the global inverse of $T$).
    ///
    /// # Errors
    /// [`RobotError::Dimension`] or [`RobotError::Value`] for a wrong length or a non-finite entry.
    pub fn state_of(&self, z: &[f64]) -> Result<Vec<f64>, RobotError> {
        let n = self.dof();
        self.check_len("z (q, qd, qdd, q3)", z, 4 * n)?;
        let (q, qd, qdd, q3) = (&z[..n], &z[n..2 * n], &z[2 * n..3 * n], &z[3 * n..]);
        let s0: Vec<Taylor<2>> = (0..n).map(|i| Taylor::new([q[i], qd[i]])).collect();
        let s1: Vec<Taylor<2>> = (0..n).map(|i| Taylor::new([qd[i], qdd[i]])).collect();
        let s2: Vec<Taylor<2>> = (0..n).map(|i| Taylor::new([qdd[i], q3[i]])).collect();
        // rnea over the series with q3 included gives tau and its time derivative: K(theta - q)
        // and K(thetad - qd)
        let tau = link_rnea(&self.chain, &s0, &s1, &s2);
        let mut x = z[..2 * n].to_vec();
        x.extend((0..n).map(|i| q[i] + tau[i].c[0] / self.k[i]));
        x.extend((0..n).map(|i| qd[i] + tau[i].c[1] / self.k[i]));
        Ok(x)
    }
}

/// The link-side inverse dynamics $\tau = M(q)\ddot q + c(q, \dot q) + g(q)$ of `chain`
/// (gravity included, no armature in an [`ElasticArm`]'s chain), over any scalar.
fn link_rnea<S: brunovsky_sym::Scalar>(chain: &Chain, q: &[S], qd: &[S], qdd: &[S]) -> Vec<S> {
    spatial::rnea(chain, q, qd, qdd, chain.gravity)
}

/// $M(q)$ of `chain` by the composite-rigid-body algorithm.
fn link_crba(chain: &Chain, q: &[f64]) -> DMatrix<f64> {
    let rows = spatial::crba(chain, q);
    let n = rows.len();
    DMatrix::from_fn(n, n, |i, j| rows[i][j])
}

/// What the structural verdict reads of one body.
struct BodyParams {
    mass: f64,
    /// Inertia about the centre of mass.
    inertia_com: Matrix3<f64>,
    /// $s^T I s$: the inertia the joint's motion moves.
    moved: f64,
}

fn body_params(chain: &Chain) -> Vec<BodyParams> {
    chain
        .bodies
        .iter()
        .map(|b| {
            let m = b.inertia.m;
            let io = Matrix3::from_fn(|i, j| b.inertia.io[i][j]);
            let h = Vector3::from(b.inertia.h);
            // I_c = I_o + m [c]x^2 = I_o - (|h|^2 1 - h h^T) / m
            let inertia_com = if m > 0.0 {
                io - (Matrix3::identity() * h.norm_squared() - h * h.transpose()) / m
            } else {
                io
            };
            let a = Vector3::from(b.axis);
            let moved = match b.kind {
                JointType::Prismatic => m * a.norm_squared(),
                JointType::Revolute => (a.transpose() * io * a)[(0, 0)],
            };
            BodyParams {
                mass: m,
                inertia_com,
                moved,
            }
        })
        .collect()
}

/// One checked condition of the structural verdict.
#[derive(Debug, Clone, PartialEq)]
pub struct Condition {
    /// What was checked, e.g. `stiffness K > 0`.
    pub name: String,
    /// Whether it holds on the model.
    pub holds: bool,
    /// Whether the theorem needs it (`false`: a physical-consistency check that is reported but
    /// does not decide the verdict).
    pub required: bool,
    /// The numbers: the failing joints and values, or the smallest margin.
    pub detail: String,
}

/// The verdict of [`ElasticArm::structure`].
#[derive(Debug, Clone, PartialEq)]
pub struct StructureReport {
    /// `true`: input-state linearizable on the whole state space with the outputs $q$ (every
    /// required condition holds); `false`: the theorem does not apply (a required condition
    /// fails), which decides nothing.
    pub linearizable: bool,
    /// The relative degrees $(4, \dots, 4)$ when linearizable.
    pub relative_degrees: Vec<usize>,
    /// [`METHOD_STRUCTURE`].
    pub method: &'static str,
    /// The theorem, in one sentence.
    pub statement: String,
    /// Every condition checked on the model.
    pub conditions: Vec<Condition>,
}

fn list_failures(items: &[(usize, f64)]) -> String {
    items
        .iter()
        .map(|(i, v)| format!("joint {}: {v:.6e}", i + 1))
        .collect::<Vec<_>>()
        .join(", ")
}

impl ElasticArm {
    /// The linearizability verdict by the model class's theorem (module documentation): the
    /// conditions are checked on the model, nothing is sampled.
    ///
    /// Required: $K_i > 0$, $B_i > 0$ and, for every joint, the inertia its motion moves,
    /// $s_j^T I_j s_j$ (revolute: $a^T(I_c + m(|c|^2 1 - c c^T))a$ about the axis $a$ through the
    /// joint origin; prismatic: $m$) $> 0$, so that $M(q)$ is SPD for every $q$. Reported besides
    /// (physical consistency of the file's parameters, not needed by the theorem): masses
    /// $\ge 0$, inertia tensors positive semidefinite and their principal moments satisfying the
    /// triangle inequalities $I_1 + I_2 \ge I_3$ (to a relative `1e-9`).
    pub fn structure(&self) -> StructureReport {
        let n = self.dof();
        let mut conditions = Vec::new();
        let bad = |v: &[f64]| -> Vec<(usize, f64)> {
            v.iter()
                .copied()
                .enumerate()
                .filter(|(_, x)| x.is_nan() || *x <= 0.0)
                .collect()
        };
        let min_of = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
        for (name, v) in [("stiffness K > 0", &self.k), ("motor inertia B > 0", &self.b)] {
            let f = bad(v);
            conditions.push(Condition {
                name: name.into(),
                holds: f.is_empty(),
                required: true,
                detail: if f.is_empty() {
                    format!("smallest {:.6e}", min_of(v))
                } else {
                    list_failures(&f)
                },
            });
        }
        let params: Vec<BodyParams> = body_params(&self.chain);
        let moved: Vec<f64> = params.iter().map(|p| p.moved).collect();
        let f = bad(&moved);
        conditions.push(Condition {
            name: "every joint moves inertia (s_j^T I_j s_j > 0), so M(q) is SPD for all q".into(),
            holds: f.is_empty(),
            required: true,
            detail: if f.is_empty() {
                format!("smallest {:.6e}", min_of(&moved))
            } else {
                list_failures(&f)
            },
        });
        let masses: Vec<(usize, f64)> = params
            .iter()
            .enumerate()
            .filter(|(_, b)| b.mass.is_nan() || b.mass < 0.0)
            .map(|(i, b)| (i, b.mass))
            .collect();
        conditions.push(Condition {
            name: "masses >= 0".into(),
            holds: masses.is_empty(),
            required: false,
            detail: if masses.is_empty() {
                format!(
                    "{} of {n} positive",
                    params.iter().filter(|b| b.mass > 0.0).count()
                )
            } else {
                list_failures(&masses)
            },
        });
        let mut tri = Vec::new();
        let mut psd = Vec::new();
        for (i, body) in params.iter().enumerate() {
            let ev = body.inertia_com.symmetric_eigenvalues();
            let mut e = [ev[0], ev[1], ev[2]];
            e.sort_by(f64::total_cmp);
            let scale = e[2].abs().max(f64::MIN_POSITIVE);
            if e[0] < -1e-9 * scale {
                psd.push((i, e[0]));
            }
            let margin = e[0] + e[1] - e[2];
            if margin < -1e-9 * scale {
                tri.push((i, margin));
            }
        }
        conditions.push(Condition {
            name: "inertia tensors positive semidefinite".into(),
            holds: psd.is_empty(),
            required: false,
            detail: if psd.is_empty() {
                "all".into()
            } else {
                format!("smallest eigenvalue {}", list_failures(&psd))
            },
        });
        conditions.push(Condition {
            name: "principal moments satisfy the triangle inequalities I1 + I2 >= I3".into(),
            holds: tri.is_empty(),
            required: false,
            detail: if tri.is_empty() {
                "all".into()
            } else {
                format!("I1 + I2 - I3 = {}", list_failures(&tri))
            },
        });
        let linearizable = conditions.iter().all(|c| c.holds || !c.required);
        StructureReport {
            linearizable,
            relative_degrees: if linearizable { vec![4; n] } else { Vec::new() },
            method: METHOD_STRUCTURE,
            statement: if linearizable {
                format!(
                    "M(q) is SPD for every q and K, B are positive diagonal, so det A = det K / (det B det M) != 0 everywhere: the {n}-joint elastic arm is input-state linearizable on the whole state space with the outputs q (relative degrees 4, sum 4n = {})",
                    4 * n
                )
            } else {
                "a required condition fails: the structural theorem does not apply (this decides nothing)"
                    .into()
            },
            conditions,
        }
    }
}

/// The gains of one chain of four integrators, $q_i^{(4)} = v_i$: the desired polynomial
/// $s^4 + a_3 s^3 + a_2 s^2 + a_1 s + a_0$ and the law
/// $v_i = y_{d,i}^{(4)} - \sum_k a_k (z_{k,i} - y_{d,i}^{(k)})$ (the project's convention
/// $v = k^T e$ with $k = -(a_0, \dots, a_3)$).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainGains {
    /// $(a_0, a_1, a_2, a_3)$.
    pub a: [f64; 4],
}

impl ChainGains {
    /// The gains placing the poles `poles` (four, real or in complex-conjugate pairs).
    ///
    /// # Errors
    /// [`RobotError::Dimension`] for other than four poles; [`RobotError::Value`] for a
    /// non-finite pole or one whose conjugate is missing.
    pub fn from_poles(poles: &[Complex<f64>]) -> Result<ChainGains, RobotError> {
        if poles.len() != 4 {
            return Err(RobotError::Dimension {
                what: "poles (one chain of 4 integrators per joint)".into(),
                expected: 4,
                got: poles.len(),
            });
        }
        // prod (s - p_i), coefficients low to high
        let mut c = [Complex::new(1.0, 0.0); 5];
        c[1..].fill(Complex::new(0.0, 0.0));
        for (deg, p) in poles.iter().enumerate() {
            if !(p.re.is_finite() && p.im.is_finite()) {
                return Err(RobotError::Value {
                    what: format!("pole {}", deg + 1),
                    value: if p.re.is_finite() { p.im } else { p.re },
                    expected: "expected a finite pole".into(),
                });
            }
            let mut next = [Complex::new(0.0, 0.0); 5];
            for k in 0..=deg + 1 {
                let shifted = if k > 0 { c[k - 1] } else { Complex::new(0.0, 0.0) };
                next[k] = shifted - p * c[k];
            }
            c = next;
        }
        let scale = c.iter().map(|z| z.norm()).fold(1.0, f64::max);
        if let Some(k) = (0..4).find(|&k| c[k].im.abs() > 1e-9 * scale) {
            return Err(RobotError::Value {
                what: format!("imaginary part of the s^{k} coefficient of the pole polynomial"),
                value: c[k].im,
                expected: "complex poles must come in conjugate pairs".into(),
            });
        }
        Ok(ChainGains {
            a: [c[0].re, c[1].re, c[2].re, c[3].re],
        })
    }

    /// The closed-loop matrix $A_c + B_c K_c$ of one chain (companion form).
    pub fn closed_loop_matrix(&self) -> Matrix4<f64> {
        let [a0, a1, a2, a3] = self.a;
        Matrix4::new(
            0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, -a0, -a1, -a2, -a3,
        )
    }
}

/// A joint reference $y_d(t)$ with its derivatives up to the fourth.
#[derive(Debug, Clone, PartialEq)]
pub enum Reference {
    /// Regulation to the fixed joint values (derivatives zero).
    Setpoint(Vec<f64>),
    /// $y_{d,i}(t) = c_i + a_i \sin(\omega_i t)$, smooth tracking.
    Sinusoid {
        /// $c_i$.
        center: Vec<f64>,
        /// $a_i$.
        amplitude: Vec<f64>,
        /// $\omega_i$ (rad/s).
        omega: Vec<f64>,
    },
}

impl Reference {
    /// Number of joints it describes.
    pub fn len(&self) -> usize {
        match self {
            Reference::Setpoint(v) => v.len(),
            Reference::Sinusoid { center, .. } => center.len(),
        }
    }

    /// `true` for no joints.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// $(y_{d,i}, \dot y_{d,i}, \dots, y_{d,i}^{(4)})$ at `t`.
    ///
    /// # Panics
    /// If `i >= len()`.
    pub fn derivatives(&self, t: f64, i: usize) -> [f64; 5] {
        match self {
            Reference::Setpoint(v) => [v[i], 0.0, 0.0, 0.0, 0.0],
            Reference::Sinusoid {
                center,
                amplitude,
                omega,
            } => {
                let (a, w) = (amplitude[i], omega[i]);
                let (s, c) = (w * t).sin_cos();
                [
                    center[i] + a * s,
                    a * w * c,
                    -a * w * w * s,
                    -a * w * w * w * c,
                    a * w * w * w * w * s,
                ]
            }
        }
    }
}

/// Options of [`simulate_closed_loop`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosedLoopOptions {
    /// Relative tolerance of Dormand–Prince 5(4) (default `1e-8`).
    pub rtol: f64,
    /// Absolute tolerance (default `1e-10`).
    pub atol: f64,
}

impl Default for ClosedLoopOptions {
    fn default() -> Self {
        ClosedLoopOptions {
            rtol: 1e-8,
            atol: 1e-10,
        }
    }
}

/// A closed-loop run beside its linear model.
#[derive(Debug, Clone)]
pub struct ClosedLoopRun {
    /// Output times.
    pub t: Vec<f64>,
    /// States $x(t)$ ($4n$ each).
    pub x: Vec<Vec<f64>>,
    /// Motor torques $u(t)$ ($n$ each).
    pub u: Vec<Vec<f64>>,
    /// Tracking errors in normal-form coordinates $e = T(x) - z_d$, ordered
    /// $(e_q, e_{\dot q}, e_{\ddot q}, e_{q^{(3)}})$ ($4n$ each).
    pub error: Vec<Vec<f64>>,
    /// The linear model's errors $e_i(t) = \exp((A_c + B_c K_c)(t - t_0))\, e_i(t_0)$ per joint,
    /// same layout.
    pub linear_error: Vec<Vec<f64>>,
    /// $\max_{t, k} |e_k(t) - e_{\mathrm{lin},k}(t)|$.
    pub deviation: f64,
    /// `deviation` over the size of the linear model's error signal, $\max_{t,k} |e_{\mathrm{lin},k}(t)|$
    /// (or `deviation` itself when that is zero).
    pub relative_deviation: f64,
    /// The integrator's counters.
    pub stats: Stats,
    /// How the law was evaluated: [`METHOD_NUMERIC`].
    pub method: &'static str,
}

/// Simulates $u = A^{-1}(v - b)$, $v = y_d^{(4)} - K_c(z - z_d)$ with Dormand–Prince 5(4) from
/// `x0` and outputs at `times` (at least two, increasing), beside the linear model
/// $e' = (A_c + B_c K_c) e$ (matrix exponential, per joint).
///
/// # Errors
/// [`RobotError::Dimension`] for a wrong length (`x0`, `reference`), [`RobotError::Value`] for a
/// non-finite state or a singular $M$ met on the way, [`RobotError::Ode`] from the integrator.
pub fn simulate_closed_loop(
    arm: &ElasticArm,
    gains: &ChainGains,
    reference: &Reference,
    x0: &[f64],
    times: &[f64],
    opts: &ClosedLoopOptions,
) -> Result<ClosedLoopRun, RobotError> {
    let n = arm.dof();
    arm.check_len("x0", x0, 4 * n)?;
    if reference.len() != n {
        return Err(RobotError::Dimension {
            what: "reference".into(),
            expected: n,
            got: reference.len(),
        });
    }
    let mut ws = arm.workspace();
    let mut v = vec![0.0; n];
    let mut u = vec![0.0; n];
    let mut failure: Option<RobotError> = None;
    // v from z = T(x): T needs the law's evaluation, so the law is evaluated with v = y_d^(4)
    // - K_c (z - z_d); z's last two blocks (qdd, q3) come from the same evaluation, and u is
    // affine in v: u = u(v = 0) + B K^-1 M v.
    let law = |arm: &ElasticArm,
               t: f64,
               x: &[f64],
               ws: &mut ElasticWorkspace,
               v: &mut [f64],
               u: &mut [f64]|
     -> Result<(), RobotError> {
        arm.control(x, vec_zero(v), ws, u)?;
        for i in 0..n {
            let d = reference.derivatives(t, i);
            let e = [x[i] - d[0], x[n + i] - d[1], ws.qdd[i] - d[2], ws.q3[i] - d[3]];
            v[i] = d[4] - gains.a.iter().zip(e).map(|(a, e)| a * e).sum::<f64>();
        }
        for i in 0..n {
            let mut mv = 0.0;
            for j in 0..n {
                mv += ws.m[(i, j)] * v[j];
            }
            u[i] += arm.b[i] / arm.k[i] * mv;
        }
        Ok(())
    };
    let mut rhs = |t: f64, y: &DVector<f64>, dy: &mut DVector<f64>| {
        if failure.is_some() {
            dy.fill(f64::NAN);
            return;
        }
        match law(arm, t, y.as_slice(), &mut ws, &mut v, &mut u) {
            Ok(()) => arm.write_derivative(y.as_slice(), &u, &ws, dy.as_mut_slice()),
            Err(e) => {
                failure = Some(e);
                dy.fill(f64::NAN);
            }
        }
    };
    let sol = DormandPrince45::new(opts.rtol, opts.atol).solve_at_dyn(
        &mut rhs,
        times,
        &DVector::from_column_slice(x0),
    );
    if let Some(e) = failure {
        return Err(e);
    }
    let sol = sol?;
    let mut ws = arm.workspace();
    let mut out = ClosedLoopRun {
        t: sol.t.clone(),
        x: Vec::with_capacity(sol.t.len()),
        u: Vec::with_capacity(sol.t.len()),
        error: Vec::with_capacity(sol.t.len()),
        linear_error: Vec::with_capacity(sol.t.len()),
        deviation: 0.0,
        relative_deviation: 0.0,
        stats: sol.stats,
        method: METHOD_NUMERIC,
    };
    let acl = gains.closed_loop_matrix();
    let mut e0: Vec<Vector4<f64>> = Vec::new();
    for (k, (&t, y)) in sol.t.iter().zip(&sol.y).enumerate() {
        let x = y.as_slice();
        let mut v = vec![0.0; n];
        let mut u = vec![0.0; n];
        law(arm, t, x, &mut ws, &mut v, &mut u)?;
        let mut e = vec![0.0; 4 * n];
        for i in 0..n {
            let d = reference.derivatives(t, i);
            let z = [x[i], x[n + i], ws.qdd[i], ws.q3[i]];
            for r in 0..4 {
                e[r * n + i] = z[r] - d[r];
            }
        }
        if k == 0 {
            e0 = (0..n)
                .map(|i| Vector4::new(e[i], e[n + i], e[2 * n + i], e[3 * n + i]))
                .collect();
        }
        let phi = (acl * (t - sol.t[0])).exp();
        let mut lin = vec![0.0; 4 * n];
        for i in 0..n {
            let el = phi * e0[i];
            for r in 0..4 {
                lin[r * n + i] = el[r];
                out.deviation = out.deviation.max((e[r * n + i] - el[r]).abs());
            }
        }
        out.x.push(x.to_vec());
        out.u.push(u);
        out.error.push(e);
        out.linear_error.push(lin);
    }
    let scale = out
        .linear_error
        .iter()
        .flatten()
        .fold(0.0f64, |m, x| m.max(x.abs()));
    out.relative_deviation = if scale > 0.0 {
        out.deviation / scale
    } else {
        out.deviation
    };
    Ok(out)
}

fn vec_zero(v: &mut [f64]) -> &[f64] {
    v.fill(0.0);
    v
}
