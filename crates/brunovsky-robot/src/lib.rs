//! # brunovsky-robot
//!
//! Serial-chain robot arms for brunovsky: a robot file (TOML, [`mod@file`]) with a
//! Denavit–Hartenberg table in the standard or modified convention, link masses, centres of mass,
//! inertias, gear ratios, motor inertias and friction, or a URDF file ([`mod@urdf`]); both become
//! a chain of placements, axes and inertias for the spatial-algebra recursions ([`spatial`]:
//! RNEA, CRBA, the Coriolis matrix, ABA, written once over the scalar type); the symbolic forward
//! kinematics, geometric and analytic Jacobians and the dynamics
//! $M(q)\ddot q + C(q,\dot q)\dot q + G(q) = \tau$ and $\ddot q(q, \dot q, \tau)$ on
//! brunovsky-sym's DAG ([`SymbolicModel`]), compiled to numeric programs ([`CompiledModel`]); an
//! independent numeric recursive Newton–Euler algorithm ([`rnea()`]); damped-least-squares inverse
//! kinematics ([`ik`]); the $n$-link flexible-joint arm as a control-affine system file
//! ([`flexible`]); elastic-joint arms of any size with their feedback-linearizing law evaluated
//! by Taylor-mode Newton–Euler passes ([`elastic`]); and joint-space controllers ([`control`]).
//!
//! ```
//! use brunovsky_robot::{Model, Robot};
//! let src = r#"
//! name = "one link"
//! source = "a test"
//! convention = "standard"
//! gravity = [0, -9.81, 0]
//! [[joint]]
//! type = "revolute"
//! a = 1
//! alpha = 0
//! d = 0
//! theta = 0
//! mass = 2
//! com = [-0.5, 0, 0]
//! inertia = { xx = 0, yy = 0, zz = 0 }
//! "#;
//! let model = Model::new(Robot::parse(src, "one.toml").unwrap()).unwrap();
//! // G(q) = m g (l/2) cos q for a uniform point mass at the middle
//! let e = model.evaluate(&[0.3], &[0.0]);
//! assert!((e.g[0] - 2.0 * 9.81 * 0.5 * 0.3f64.cos()).abs() < 1e-12);
//! ```

pub mod compiled;
pub mod control;
pub mod elastic;
pub mod error;
pub mod file;
pub mod flexible;
pub mod ik;
pub mod rnea;
pub mod robot;
pub mod spatial;
pub mod symbolic;
pub mod urdf;

use std::time::{Duration, Instant};

use nalgebra::{DMatrix, DVector, Matrix4};

pub use compiled::{CompiledModel, PROGRAMS, Workspace};
pub use error::RobotError;
pub use rnea::{aba, rnea};
pub use robot::{DhConvention, Geometry, Inertia, Joint, JointType, Robot, Tool};
pub use symbolic::{Frame, ModelOptions, SymbolicModel};

/// A robot with its symbolic model and the compiled programs.
#[derive(Debug, Clone)]
pub struct Model {
    /// The description.
    pub robot: Robot,
    /// The expressions.
    pub symbolic: SymbolicModel,
    /// The numeric programs.
    pub compiled: CompiledModel,
    /// Wall time of building the symbolic model.
    pub build_time: Duration,
}

/// Everything at one configuration: pose, Jacobian, dynamics matrices.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// End-effector pose $T_e$ (4x4).
    pub t: Matrix4<f64>,
    /// Geometric Jacobian (6 x n, base frame).
    pub j: DMatrix<f64>,
    /// Inertia matrix $M(q)$.
    pub m: DMatrix<f64>,
    /// Coriolis matrix $C(q, \dot q)$ (Christoffel form).
    pub c: DMatrix<f64>,
    /// Gravity torques $G(q)$.
    pub g: DVector<f64>,
}

impl Model {
    /// Builds and compiles the rigid model of `robot` (armature included, [`ModelOptions::default`]).
    ///
    /// # Errors
    /// As [`SymbolicModel::new`] and [`CompiledModel::new`].
    pub fn new(robot: Robot) -> Result<Model, RobotError> {
        Model::with_options(robot, ModelOptions::default())
    }

    /// [`Model::new`] with options.
    ///
    /// # Errors
    /// As [`SymbolicModel::new`] and [`CompiledModel::new`].
    pub fn with_options(robot: Robot, opts: ModelOptions) -> Result<Model, RobotError> {
        let t0 = Instant::now();
        let symbolic = SymbolicModel::new(&robot, opts)?;
        let build_time = t0.elapsed();
        let compiled = CompiledModel::new(&symbolic)?;
        Ok(Model {
            robot,
            symbolic,
            compiled,
            build_time,
        })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.robot.dof()
    }

    /// $T_e$, $J$, $M$, $C$, $G$ at $(q, \dot q)$ (allocates the results; for loops use
    /// [`CompiledModel`]'s methods with a [`Workspace`]).
    ///
    /// # Panics
    /// If `q` or `qd` does not have `dof()` entries (check with [`Model::check_dims`] first for
    /// user input).
    #[track_caller]
    pub fn evaluate(&self, q: &[f64], qd: &[f64]) -> Evaluation {
        let n = self.dof();
        let mut ws = self.compiled.workspace();
        let mut e = Evaluation {
            t: Matrix4::identity(),
            j: DMatrix::zeros(6, n),
            m: DMatrix::zeros(n, n),
            c: DMatrix::zeros(n, n),
            g: DVector::zeros(n),
        };
        self.compiled.kinematics(&mut ws, q, &mut e.t, &mut e.j);
        self.compiled
            .dynamics(&mut ws, q, qd, &mut e.m, &mut e.c, &mut e.g);
        e
    }

    /// Checks that `v` has one entry per joint.
    ///
    /// # Errors
    /// [`RobotError::Dimension`] naming `what`.
    pub fn check_dims(&self, what: &str, v: &[f64]) -> Result<(), RobotError> {
        if v.len() != self.dof() {
            return Err(RobotError::Dimension {
                what: what.to_string(),
                expected: self.dof(),
                got: v.len(),
            });
        }
        Ok(())
    }
}

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
