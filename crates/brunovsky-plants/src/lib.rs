//! # brunovsky-plants
//!
//! The plants of the course material, each written once over a scalar type
//! `S` ([`PlantScalar`]): with `S = f64` they give numbers for simulation
//! (fixed-size nalgebra vectors, no allocation), with
//! `S = brunovsky_sym::Expr` they give the formulas, and every plant turns
//! into a [`brunovsky_lie::ControlAffine`] system for the Lie-algebra tools.
//! With the `dual` feature, `dual::Dual` is a third scalar type (forward-mode
//! derivatives for cross-checks).
//!
//! | plant | equation | state | input |
//! |---|---|---|---|
//! | [`FlexibleJoint`] | $J_1\ddot q_1 + F_1\dot q_1 + \frac{K}{N}(q_2 - \frac{q_1}{N}) = \tau$, $J_2\ddot q_2 + F_2\dot q_2 + K(q_2 - \frac{q_1}{N}) = -mgd\cos q_2$ | `x1..x4` $= (q_1, q_2, \dot q_1, \dot q_2)$ | `u` $=\tau$ |
//! | [`Pendulum`] | $\dot x_1 = x_2$, $\dot x_2 = -\frac{g}{l}\sin x_1 - \frac{b}{m}x_2 + \frac{u}{m l^2}$ | `x1 x2` $= (\theta, \dot\theta)$ | `u` (torque) |
//! | [`Quadratic`] | $\dot x = a x^2 + u$ | `x` | `u` |
//! | [`TwoLinkArm`] | $M(q)\ddot q + C(q,\dot q)\dot q + D\dot q + P(q) = \tau$; $r = \mathrm{fk}(q)$ | `q1 q2 w1 w2` | `tau1 tau2` |
//!
//! [`families`] generates `n`-state benchmark systems (as system-file text) for
//! scaling measurements.
//!
//! System files (TOML, see `systems/README.md` in the repository) describe
//! a control-affine system as expression strings: [`load_system`],
//! [`parse_system`].
//!
//! # Examples
//! ```
//! use brunovsky_plants::{ControlAffinePlant, FlexibleJoint};
//! use nalgebra::Vector4;
//! // numbers
//! let arm = FlexibleJoint::default();
//! let xdot = arm.xdot(&Vector4::new(0.1, 0.2, 0.0, 0.0), 1.0);
//! assert_eq!(xdot[0], 0.0);
//! // formulas, from the same code
//! let sys = FlexibleJoint::symbolic().control_affine().unwrap();
//! assert_eq!(sys.g()[0][2].to_text(), "1/J1");
//! ```

#[cfg(feature = "dual")]
pub mod dual;
pub mod error;
pub mod families;
pub mod flexible_joint;
mod params;
pub mod pendulum;
pub mod quadratic;
pub mod scalar;
mod symbolic;
pub mod system_file;
pub mod two_link;

pub use error::{PlantError, SystemFileProblem};
pub use flexible_joint::{FlexibleJoint, FlexibleJointParams};
pub use pendulum::{Pendulum, PendulumParams};
pub use quadratic::{Quadratic, QuadraticParams};
pub use scalar::{ControlAffinePlant, PlantScalar};
pub use system_file::{SystemFile, load_system, load_system_file, parse_system, parse_system_file};
pub use two_link::{Elbow, TwoLinkArm, TwoLinkParams};

/// The crate README's examples, compiled and run as doc tests.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
