//! The symbolic model compiled to straight-line numeric programs (brunovsky-sym's
//! [`FastProgram`]: native code where available, the interpreter otherwise).
//!
//! Nine programs, each computing its shared subexpressions once:
//! - kinematics $q \mapsto (T_e, J)$ (12 + 6n outputs: the top three rows of $T_e$ row-major,
//!   then $J$ row-major);
//! - the analytic Jacobian $q \mapsto J_a$;
//! - the link frames $q \mapsto (T_1, \dots, T_n)$;
//! - dynamics $(q, \dot q) \mapsto (M, C, G)$ ($2n^2 + n$ outputs, from the one base-frame pass of
//!   [`crate::spatial::mass_coriolis_gravity`]), and each of the three on its own:
//!   $q \mapsto M$ (CRBA), $(q, \dot q) \mapsto C$, $q \mapsto G$ (RNEA);
//! - inverse dynamics $(q, \dot q, \ddot q) \mapsto \tau$ (the symbolic RNEA);
//! - forward dynamics $(q, \dot q, \tau) \mapsto \ddot q$ (the symbolic articulated-body
//!   algorithm).
//!
//! Evaluation allocates nothing: every method writes into caller storage and uses the scratch of
//! a [`Workspace`] (one per thread).

use std::time::{Duration, Instant};

use brunovsky_sym::{Evaluate, Expr, FastProgram, Symbol, compile};
use nalgebra::{DMatrix, DVector, Matrix4};

use crate::RobotError;
use crate::symbolic::SymbolicModel;

/// The compiled programs of a [`SymbolicModel`].
#[derive(Debug, Clone)]
pub struct CompiledModel {
    n: usize,
    kinematics: FastProgram,
    analytic: FastProgram,
    frames: FastProgram,
    dynamics: FastProgram,
    inverse: FastProgram,
    forward: FastProgram,
    mass: FastProgram,
    coriolis: FastProgram,
    gravity: FastProgram,
    /// Wall time spent compiling (lowering and native code generation).
    pub compile_time: Duration,
}

/// Scratch for evaluating a [`CompiledModel`] (one per thread; [`CompiledModel::workspace`]).
#[derive(Debug, Clone)]
pub struct Workspace {
    input: Vec<f64>,
    out: Vec<f64>,
    s_kin: Vec<f64>,
    s_ana: Vec<f64>,
    s_frames: Vec<f64>,
    s_dyn: Vec<f64>,
    s_inv: Vec<f64>,
    s_fwd: Vec<f64>,
    s_mass: Vec<f64>,
    s_cor: Vec<f64>,
    s_grav: Vec<f64>,
}

/// The names of the programs in the order of [`CompiledModel::op_counts`] and
/// [`CompiledModel::backends`].
pub const PROGRAMS: [&str; 9] = [
    "kinematics",
    "analytic Jacobian",
    "frames",
    "M, C, G",
    "inverse dynamics",
    "forward dynamics",
    "M",
    "C",
    "G",
];

fn fast(exprs: &[Expr], inputs: &[Symbol]) -> Result<FastProgram, RobotError> {
    Ok(FastProgram::new(compile(exprs, inputs)?))
}

impl CompiledModel {
    /// Compiles every part of `model`.
    ///
    /// # Errors
    /// [`RobotError::Sym`] if an expression has a free symbol that is not a joint variable (not
    /// possible for a model built by [`SymbolicModel::new`]).
    pub fn new(model: &SymbolicModel) -> Result<CompiledModel, RobotError> {
        let t0 = Instant::now();
        let n = model.dof();
        let q = model.q.clone();
        let qqd: Vec<Symbol> = model.q.iter().chain(&model.qd).cloned().collect();
        let all: Vec<Symbol> = qqd.iter().chain(&model.qdd).cloned().collect();
        let fwd_in: Vec<Symbol> = qqd.iter().chain(&model.tau_in).cloned().collect();
        let mut kin = model.end_effector.entries();
        kin.extend(model.jacobian.iter().flatten().cloned());
        let ana: Vec<Expr> = model.analytic_jacobian.iter().flatten().cloned().collect();
        let frames: Vec<Expr> = model.frames.iter().flat_map(|f| f.entries()).collect();
        // M, C, G together from the one base-frame pass (shared kinematics and composites)
        let mut dynamics: Vec<Expr> = model.joint_dynamics.0.iter().flatten().cloned().collect();
        dynamics.extend(model.coriolis.iter().flatten().cloned());
        dynamics.extend(model.joint_dynamics.1.iter().cloned());
        let mass: Vec<Expr> = model.mass_matrix.iter().flatten().cloned().collect();
        let coriolis: Vec<Expr> = model.coriolis.iter().flatten().cloned().collect();
        let out = CompiledModel {
            n,
            kinematics: fast(&kin, &q)?,
            analytic: fast(&ana, &q)?,
            frames: fast(&frames, &q)?,
            dynamics: fast(&dynamics, &qqd)?,
            inverse: fast(&model.tau, &all)?,
            forward: fast(&model.forward, &fwd_in)?,
            mass: fast(&mass, &q)?,
            coriolis: fast(&coriolis, &qqd)?,
            gravity: fast(&model.gravity, &q)?,
            compile_time: Duration::ZERO,
        };
        Ok(CompiledModel {
            compile_time: t0.elapsed(),
            ..out
        })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.n
    }

    fn programs(&self) -> [&FastProgram; 9] {
        [
            &self.kinematics,
            &self.analytic,
            &self.frames,
            &self.dynamics,
            &self.inverse,
            &self.forward,
            &self.mass,
            &self.coriolis,
            &self.gravity,
        ]
    }

    /// Instruction counts of the nine programs, in the order of [`PROGRAMS`].
    pub fn op_counts(&self) -> [usize; 9] {
        self.programs().map(|p| p.program().n_ops())
    }

    /// The backends the nine programs run on (native code unless the host or a program is not
    /// supported by the JIT), in the order of [`PROGRAMS`].
    pub fn backends(&self) -> [brunovsky_sym::Backend; 9] {
        self.programs().map(|p| p.backend())
    }

    /// Scratch sized for this model.
    pub fn workspace(&self) -> Workspace {
        let n = self.n;
        Workspace {
            input: vec![0.0; 3 * n],
            out: vec![0.0; (12 + 6 * n).max(2 * n * n + n).max(12 * n)],
            s_kin: vec![0.0; self.kinematics.scratch_len()],
            s_ana: vec![0.0; self.analytic.scratch_len()],
            s_frames: vec![0.0; self.frames.scratch_len()],
            s_dyn: vec![0.0; self.dynamics.scratch_len()],
            s_inv: vec![0.0; self.inverse.scratch_len()],
            s_fwd: vec![0.0; self.forward.scratch_len()],
            s_mass: vec![0.0; self.mass.scratch_len()],
            s_cor: vec![0.0; self.coriolis.scratch_len()],
            s_grav: vec![0.0; self.gravity.scratch_len()],
        }
    }

    #[track_caller]
    fn check(&self, what: &str, v: &[f64]) {
        assert_eq!(
            v.len(),
            self.n,
            "CompiledModel: {what} must have {} entries",
            self.n
        );
    }

    /// The end-effector pose $T_e(q)$ and the geometric Jacobian $J(q)$ (6 x n, base frame)
    /// into `t` and `j`.
    ///
    /// # Panics
    /// If `q.len() != dof()` or `j` is not 6 x n.
    #[track_caller]
    pub fn kinematics(&self, ws: &mut Workspace, q: &[f64], t: &mut Matrix4<f64>, j: &mut DMatrix<f64>) {
        self.check("q", q);
        assert_eq!(
            j.shape(),
            (6, self.n),
            "CompiledModel::kinematics: j must be 6 x n"
        );
        let out = &mut ws.out[..12 + 6 * self.n];
        self.kinematics.eval(q, &mut ws.s_kin, out);
        *t = Matrix4::identity();
        for r in 0..3 {
            for k in 0..4 {
                t[(r, k)] = out[4 * r + k];
            }
        }
        for r in 0..6 {
            for k in 0..self.n {
                j[(r, k)] = out[12 + r * self.n + k];
            }
        }
    }

    /// The raw kinematics outputs at `q`: the top three rows of $T_e$ row-major (12 entries), then
    /// $J$ row-major (6n entries); the slice borrows `ws`.
    ///
    /// # Panics
    /// If `q.len() != dof()`.
    #[track_caller]
    pub fn kinematics_raw<'w>(&self, ws: &'w mut Workspace, q: &[f64]) -> &'w [f64] {
        self.check("q", q);
        let out = &mut ws.out[..12 + 6 * self.n];
        self.kinematics.eval(q, &mut ws.s_kin, out);
        out
    }

    /// The analytic Jacobian $J_a(q)$ (roll–pitch–yaw rates) into `ja` (6 x n); entries are
    /// infinite or NaN at $\cos\vartheta = 0$.
    ///
    /// # Panics
    /// If `q.len() != dof()` or `ja` is not 6 x n.
    #[track_caller]
    pub fn analytic_jacobian(&self, ws: &mut Workspace, q: &[f64], ja: &mut DMatrix<f64>) {
        self.check("q", q);
        assert_eq!(
            ja.shape(),
            (6, self.n),
            "CompiledModel::analytic_jacobian: ja must be 6 x n"
        );
        let out = &mut ws.out[..6 * self.n];
        self.analytic.eval(q, &mut ws.s_ana, out);
        for r in 0..6 {
            for k in 0..self.n {
                ja[(r, k)] = out[r * self.n + k];
            }
        }
    }

    /// The base-frame poses of the link frames $T_1..T_n$.
    ///
    /// # Panics
    /// If `q.len() != dof()` or `frames.len() != dof()`.
    #[track_caller]
    pub fn frames(&self, ws: &mut Workspace, q: &[f64], frames: &mut [Matrix4<f64>]) {
        self.check("q", q);
        assert_eq!(
            frames.len(),
            self.n,
            "CompiledModel::frames: frames must have n entries"
        );
        let out = &mut ws.out[..12 * self.n];
        self.frames.eval(q, &mut ws.s_frames, out);
        for (i, t) in frames.iter_mut().enumerate() {
            *t = Matrix4::identity();
            for r in 0..3 {
                for k in 0..4 {
                    t[(r, k)] = out[12 * i + 4 * r + k];
                }
            }
        }
    }

    /// $M(q)$, $C(q, \dot q)$ and $G(q)$ into `m`, `c` (n x n) and `g`.
    ///
    /// # Panics
    /// On wrong lengths or shapes.
    #[track_caller]
    pub fn dynamics(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        qd: &[f64],
        m: &mut DMatrix<f64>,
        c: &mut DMatrix<f64>,
        g: &mut DVector<f64>,
    ) {
        let n = self.n;
        self.check("q", q);
        self.check("qd", qd);
        assert!(
            m.shape() == (n, n) && c.shape() == (n, n) && g.len() == n,
            "CompiledModel::dynamics: m and c must be n x n, g of length n"
        );
        ws.input[..n].copy_from_slice(q);
        ws.input[n..2 * n].copy_from_slice(qd);
        let out = &mut ws.out[..2 * n * n + n];
        self.dynamics.eval(&ws.input[..2 * n], &mut ws.s_dyn, out);
        for r in 0..n {
            for k in 0..n {
                m[(r, k)] = out[r * n + k];
                c[(r, k)] = out[n * n + r * n + k];
            }
            g[r] = out[2 * n * n + r];
        }
    }

    /// Inverse dynamics $\tau = M(q)\ddot q + C(q,\dot q)\dot q + G(q)$ into `tau` (no friction;
    /// add [`crate::Robot::friction`]).
    ///
    /// # Panics
    /// On wrong lengths.
    #[track_caller]
    pub fn inverse_dynamics(&self, ws: &mut Workspace, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) {
        let n = self.n;
        self.check("q", q);
        self.check("qd", qd);
        self.check("qdd", qdd);
        self.check("tau", tau);
        ws.input[..n].copy_from_slice(q);
        ws.input[n..2 * n].copy_from_slice(qd);
        ws.input[2 * n..3 * n].copy_from_slice(qdd);
        self.inverse.eval(&ws.input, &mut ws.s_inv, tau);
    }

    /// Forward dynamics $\ddot q = M(q)^{-1}(\tau - C(q,\dot q)\dot q - G(q))$ into `qdd`, the
    /// exact inverse of [`CompiledModel::inverse_dynamics`] (armature included, no friction:
    /// pass $\tau - F(\dot q)$ with [`crate::Robot::friction`] to include it). The program is the
    /// articulated-body algorithm on expressions, compiled.
    ///
    /// # Panics
    /// On wrong lengths.
    #[track_caller]
    pub fn forward_dynamics(&self, ws: &mut Workspace, q: &[f64], qd: &[f64], tau: &[f64], qdd: &mut [f64]) {
        let n = self.n;
        self.check("q", q);
        self.check("qd", qd);
        self.check("tau", tau);
        self.check("qdd", qdd);
        ws.input[..n].copy_from_slice(q);
        ws.input[n..2 * n].copy_from_slice(qd);
        ws.input[2 * n..3 * n].copy_from_slice(tau);
        self.forward.eval(&ws.input, &mut ws.s_fwd, qdd);
    }

    /// $M(q)$ alone into `m` (n x n).
    ///
    /// # Panics
    /// On wrong lengths or shapes.
    #[track_caller]
    pub fn mass_matrix(&self, ws: &mut Workspace, q: &[f64], m: &mut DMatrix<f64>) {
        let n = self.n;
        self.check("q", q);
        assert!(m.shape() == (n, n), "CompiledModel::mass_matrix: m must be n x n");
        let out = &mut ws.out[..n * n];
        self.mass.eval(q, &mut ws.s_mass, out);
        for r in 0..n {
            for k in 0..n {
                m[(r, k)] = out[r * n + k];
            }
        }
    }

    /// $C(q, \dot q)$ alone into `c` (n x n).
    ///
    /// # Panics
    /// On wrong lengths or shapes.
    #[track_caller]
    pub fn coriolis(&self, ws: &mut Workspace, q: &[f64], qd: &[f64], c: &mut DMatrix<f64>) {
        let n = self.n;
        self.check("q", q);
        self.check("qd", qd);
        assert!(c.shape() == (n, n), "CompiledModel::coriolis: c must be n x n");
        ws.input[..n].copy_from_slice(q);
        ws.input[n..2 * n].copy_from_slice(qd);
        let out = &mut ws.out[..n * n];
        self.coriolis.eval(&ws.input[..2 * n], &mut ws.s_cor, out);
        for r in 0..n {
            for k in 0..n {
                c[(r, k)] = out[r * n + k];
            }
        }
    }

    /// $G(q)$ alone into `g`.
    ///
    /// # Panics
    /// On wrong lengths.
    #[track_caller]
    pub fn gravity(&self, ws: &mut Workspace, q: &[f64], g: &mut [f64]) {
        self.check("q", q);
        self.check("g", g);
        self.gravity.eval(q, &mut ws.s_grav, g);
    }
}
