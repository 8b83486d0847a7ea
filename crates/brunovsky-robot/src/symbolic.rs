//! The symbolic model of a serial chain on the brunovsky-sym DAG.
//!
//! - **Kinematics.** $T_i = T_{i-1}\,{}^{i-1}A_i(q_i)$, the end effector $T_e = T_n T_\text{tool}$;
//!   the geometric Jacobian in the base frame, column $j$ = $(z_j \times (o_e - p_j);\ z_j)$ for a
//!   revolute joint about the axis $z_j$ through $p_j$, $(z_j;\ 0)$ for a prismatic one; the
//!   analytic Jacobian $J_a = \mathrm{diag}(I, E^{-1}) J$ for roll–pitch–yaw rates with
//!   $R = R_z(\psi) R_y(\vartheta) R_x(\varphi)$:
//!   $\dot\varphi = (R_{11}\omega_x + R_{21}\omega_y)/c^2$,
//!   $\dot\vartheta = (R_{11}\omega_y - R_{21}\omega_x)/c$,
//!   $\dot\psi = \omega_z - R_{31}\dot\varphi$ with $c = \cos\vartheta = \sqrt{R_{11}^2 + R_{21}^2}$
//!   (singular at $c = 0$).
//! - **Dynamics on the spatial-algebra core** ([`crate::spatial`], run on expressions): $M(q)$ by
//!   the composite-rigid-body algorithm, $C(q,\dot q)$ by the $O(n^2)$ Coriolis recursion
//!   (Christoffel-consistent, so $\dot M - 2C$ is skew-symmetric:
//!   $C_{kj} = \sum_i \Gamma_{ijk}\dot q_i$ with
//!   $\Gamma_{ijk} = \tfrac12(\partial_i M_{kj} + \partial_j M_{ki} - \partial_k M_{ij})$),
//!   $G(q)$ and the inverse dynamics $\tau(q,\dot q,\ddot q)$ by the recursive Newton–Euler
//!   algorithm, and the forward dynamics $\ddot q(q, \dot q, \tau)$ by the articulated-body
//!   algorithm; all in $O(n)$ or $O(n^2)$ nodes, never by differentiating $M$.
//!
//! Every expression is built once on the hash-consed DAG: link rotations, origins and joint axes
//! are shared by the kinematics, the Jacobians and the dynamics, and compilation computes each
//! distinct node once.

use brunovsky_sym::{Expr, Scalar, Symbol};

use crate::RobotError;
use crate::robot::{JointType, Robot};
use crate::spatial;

type V3 = [Expr; 3];
type M3 = [[Expr; 3]; 3];

fn c(v: f64) -> Expr {
    <Expr as Scalar>::from_f64(v)
}
fn zero() -> Expr {
    Expr::zero()
}
fn v3(v: [f64; 3]) -> V3 {
    v.map(c)
}
fn sub(a: &V3, b: &V3) -> V3 {
    std::array::from_fn(|k| Expr::sum([a[k].clone(), -&b[k]]))
}
fn cross(a: &V3, b: &V3) -> V3 {
    let t = |i: usize, j: usize| {
        Expr::sum([
            Expr::product([a[i].clone(), b[j].clone()]),
            -Expr::product([a[j].clone(), b[i].clone()]),
        ])
    };
    [t(1, 2), t(2, 0), t(0, 1)]
}
fn identity() -> M3 {
    std::array::from_fn(|i| std::array::from_fn(|j| if i == j { Expr::one() } else { zero() }))
}

/// A homogeneous transform's top three rows: rotation `r` and translation `p`.
#[derive(Debug, Clone)]
pub struct Frame {
    /// Rotation matrix (rows).
    pub r: [[Expr; 3]; 3],
    /// Origin.
    pub p: [Expr; 3],
}

impl Frame {
    /// The 12 entries of the top three rows of the 4x4 transform, row-major.
    pub fn entries(&self) -> Vec<Expr> {
        let mut v = Vec::with_capacity(12);
        for i in 0..3 {
            v.extend(self.r[i].iter().cloned());
            v.push(self.p[i].clone());
        }
        v
    }
}

/// Options of the symbolic model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ModelOptions {
    /// Add the reflected motor inertias $G_j^2 J_{m,j}$ to the diagonal of $M$ and to $\tau$
    /// (the rigid model of a geared arm, as Corke's toolbox does). Off for the link side of a
    /// flexible-joint model, where the motor inertia belongs to the motor coordinates.
    pub armature: bool,
}

impl Default for ModelOptions {
    fn default() -> Self {
        ModelOptions { armature: true }
    }
}

/// The symbolic kinematics and dynamics of a [`Robot`] (see the module documentation).
///
/// The joint variables are the symbols `q1..qn`, the velocities `qd1..qdn`, the accelerations
/// `qdd1..qddn`. Matrices are row-major `Vec<Vec<Expr>>`.
#[derive(Debug, Clone)]
pub struct SymbolicModel {
    /// $q_1..q_n$.
    pub q: Vec<Symbol>,
    /// $\dot q_1..\dot q_n$.
    pub qd: Vec<Symbol>,
    /// $\ddot q_1..\ddot q_n$.
    pub qdd: Vec<Symbol>,
    /// The base-frame pose of each link frame $T_1..T_n$.
    pub frames: Vec<Frame>,
    /// The end-effector pose $T_e = T_n T_\text{tool}$.
    pub end_effector: Frame,
    /// Geometric Jacobian, 6 x n, base frame: rows $v_x, v_y, v_z, \omega_x, \omega_y, \omega_z$.
    pub jacobian: Vec<Vec<Expr>>,
    /// Analytic Jacobian, 6 x n: rows $\dot x, \dot y, \dot z, \dot\varphi, \dot\vartheta, \dot\psi$
    /// (roll, pitch, yaw rates).
    pub analytic_jacobian: Vec<Vec<Expr>>,
    /// Joint-space inertia matrix $M(q)$, n x n.
    pub mass_matrix: Vec<Vec<Expr>>,
    /// Christoffel-form Coriolis matrix $C(q,\dot q)$, n x n.
    pub coriolis: Vec<Vec<Expr>>,
    /// Gravity torques $G(q)$.
    pub gravity: Vec<Expr>,
    /// $M$ and $G$ from the base-frame pass that also gives $C$
    /// ([`spatial::mass_coriolis_gravity`]): the same matrices as `mass_matrix` and `gravity`
    /// (by another recursion), sharing their nodes with `coriolis`; what the compiled
    /// $(M, C, G)$ program evaluates.
    pub joint_dynamics: (Vec<Vec<Expr>>, Vec<Expr>),
    /// Inverse dynamics $\tau = M\ddot q + C\dot q + G$ by symbolic RNEA (no friction).
    pub tau: Vec<Expr>,
    /// The joint torques $\tau_1..\tau_n$, inputs of [`SymbolicModel::forward`].
    pub tau_in: Vec<Symbol>,
    /// Forward dynamics $\ddot q(q, \dot q, \tau) = M^{-1}(\tau - C\dot q - G)$ by the
    /// articulated-body algorithm on expressions (no friction).
    pub forward: Vec<Expr>,
}

fn syms(prefix: &str, n: usize) -> Vec<Symbol> {
    (1..=n).map(|i| Symbol::new(&format!("{prefix}{i}"))).collect()
}

impl SymbolicModel {
    /// Builds the whole model of `robot`.
    ///
    /// # Errors
    /// [`RobotError::Sym`] if the analytic Jacobian's $\cos^2\vartheta$ is identically zero (a
    /// tool pointing along the base $z$ axis in every configuration).
    pub fn new(robot: &Robot, opts: ModelOptions) -> Result<SymbolicModel, RobotError> {
        let n = robot.dof();
        let (q, qd, qdd) = (syms("q", n), syms("qd", n), syms("qdd", n));
        let tau_sym = syms("tau", n);
        let qe: Vec<Expr> = q.iter().map(Expr::symbol).collect();
        let qde: Vec<Expr> = qd.iter().map(Expr::symbol).collect();
        let qdde: Vec<Expr> = qdd.iter().map(Expr::symbol).collect();
        let taue: Vec<Expr> = tau_sym.iter().map(Expr::symbol).collect();
        let chain = robot.chain(opts.armature);

        // ---- forward kinematics on the chain ----
        let joints = spatial::forward_kinematics(&chain, &qe);
        // joint axes and points on them, base frame
        let axes: Vec<V3> = joints
            .iter()
            .zip(&chain.bodies)
            .map(|(x, b)| spatial::mul3(&x.r, &v3(b.axis)))
            .collect();
        let points: Vec<V3> = joints.iter().map(|x| x.p.clone()).collect();
        let frames: Vec<Frame> = joints
            .iter()
            .zip(&robot.joints)
            .map(|(x, j)| {
                let f = x.compose(&j.frame.cast());
                Frame { r: f.r, p: f.p }
            })
            .collect();
        let end_effector = match joints.last() {
            Some(x) => {
                let f = x.compose(&robot.tip().cast());
                Frame { r: f.r, p: f.p }
            }
            None => Frame {
                r: identity(),
                p: [zero(), zero(), zero()],
            },
        };

        // ---- Jacobians ----
        let revolute: Vec<bool> = robot
            .joints
            .iter()
            .map(|j| j.kind == JointType::Revolute)
            .collect();
        let mut jac = vec![vec![zero(); n]; 6];
        for j in 0..n {
            let (lin, ang) = if revolute[j] {
                (
                    cross(&axes[j], &sub(&end_effector.p, &points[j])),
                    axes[j].clone(),
                )
            } else {
                (axes[j].clone(), [zero(), zero(), zero()])
            };
            for k in 0..3 {
                jac[k][j] = lin[k].clone();
                jac[3 + k][j] = ang[k].clone();
            }
        }
        let re = &end_effector.r;
        let c2 = Expr::sum([re[0][0].powi(2), re[1][0].powi(2)]);
        let cp = c2.sqrt();
        let mut ajac = vec![vec![zero(); n]; 6];
        for j in 0..n {
            let (wx, wy, wz) = (&jac[3][j], &jac[4][j], &jac[5][j]);
            let s = Expr::sum([
                Expr::product([re[0][0].clone(), wx.clone()]),
                Expr::product([re[1][0].clone(), wy.clone()]),
            ]);
            let roll = s.checked_div(&c2)?;
            let pitch = Expr::sum([
                Expr::product([re[0][0].clone(), wy.clone()]),
                -Expr::product([re[1][0].clone(), wx.clone()]),
            ])
            .checked_div(&cp)?;
            let yaw = Expr::sum([wz.clone(), -Expr::product([re[2][0].clone(), roll.clone()])]);
            for k in 0..3 {
                ajac[k][j] = jac[k][j].clone();
            }
            ajac[3][j] = roll;
            ajac[4][j] = pitch;
            ajac[5][j] = yaw;
        }

        // ---- dynamics on the chain: CRBA, the Coriolis recursion, RNEA, ABA ----
        let mass_matrix = spatial::crba(&chain, &qe);
        let zeros = vec![zero(); n];
        let gravity = spatial::rnea(&chain, &qe, &zeros, &zeros, robot.gravity);
        let (m_joint, coriolis, g_joint) = spatial::mass_coriolis_gravity(&chain, &qe, &qde, robot.gravity);
        let tau = spatial::rnea(&chain, &qe, &qde, &qdde, robot.gravity);
        let forward = spatial::aba(&chain, &qe, &qde, &taue, robot.gravity);
        Ok(SymbolicModel {
            q,
            qd,
            qdd,
            frames,
            end_effector,
            jacobian: jac,
            analytic_jacobian: ajac,
            mass_matrix,
            coriolis,
            gravity,
            tau,
            tau_in: tau_sym,
            joint_dynamics: (m_joint, g_joint),
            forward,
        })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.q.len()
    }

    /// Total DAG size of $M$, $C$ and $G$ (distinct nodes, shared subexpressions counted once).
    pub fn dynamics_node_count(&self) -> usize {
        let all: Vec<Expr> = self
            .mass_matrix
            .iter()
            .chain(self.coriolis.iter())
            .flatten()
            .chain(self.gravity.iter())
            .cloned()
            .collect();
        Expr::node_count_of(&all)
    }
}
