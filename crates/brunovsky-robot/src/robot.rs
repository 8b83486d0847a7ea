//! The validated description of a serial-chain arm: DH table, link inertias, drive parameters.
//!
//! # Denavit–Hartenberg conventions
//! Joint $i$ has the variable $q_i$; for a revolute joint $\theta_i = q_i + \theta^0_i$ and $d_i$ is
//! fixed, for a prismatic joint $d_i = q_i + d^0_i$ and $\theta_i$ is fixed.
//!
//! - **standard** (Denavit–Hartenberg; Spong, Corke's `RevoluteDH`): frame $i$ is attached to link
//!   $i$ at its distal end, $^{i-1}A_i = R_z(\theta_i)\,T_z(d_i)\,T_x(a_i)\,R_x(\alpha_i)$, and
//!   joint $i$ moves about $z_{i-1}$;
//! - **modified** (Craig; Corke's `RevoluteMDH`): frame $i$ is attached to link $i$ at joint $i$,
//!   $^{i-1}A_i = R_x(\alpha_{i-1})\,T_x(a_{i-1})\,R_z(\theta_i)\,T_z(d_i)$, and joint $i$ moves
//!   about $z_i$; the file's `a` and `alpha` of joint $i$ are $a_{i-1}$ and $\alpha_{i-1}$.
//!
//! In both, link $i$'s centre of mass and inertia are given in frame $i$; the end effector is
//! frame $n$ followed by the optional tool transform.

use nalgebra::{Matrix3, Matrix4, Vector3};

use crate::spatial::{Body, Chain, Placement, link_inertia};

/// Which DH convention a robot file uses (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DhConvention {
    /// Denavit–Hartenberg: $R_z(\theta) T_z(d) T_x(a) R_x(\alpha)$, joint $i$ about $z_{i-1}$.
    Standard,
    /// Craig: $R_x(\alpha_{i-1}) T_x(a_{i-1}) R_z(\theta_i) T_z(d_i)$, joint $i$ about $z_i$.
    Modified,
}

/// The kind of a joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointType {
    /// $\theta = q + \theta^0$.
    Revolute,
    /// $d = q + d^0$.
    Prismatic,
}

/// A symmetric inertia tensor about the centre of mass, in the link frame (kg m^2):
/// $I = \begin{pmatrix} I_{xx} & I_{xy} & I_{xz} \\ I_{xy} & I_{yy} & I_{yz} \\ I_{xz} & I_{yz} & I_{zz} \end{pmatrix}$.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Inertia {
    /// $I_{xx}$.
    pub xx: f64,
    /// $I_{yy}$.
    pub yy: f64,
    /// $I_{zz}$.
    pub zz: f64,
    /// $I_{xy}$ (the tensor entry, not the product of inertia with a minus sign).
    pub xy: f64,
    /// $I_{yz}$.
    pub yz: f64,
    /// $I_{xz}$.
    pub xz: f64,
}

impl Inertia {
    /// The tensor as rows.
    pub fn rows(&self) -> [[f64; 3]; 3] {
        [
            [self.xx, self.xy, self.xz],
            [self.xy, self.yy, self.yz],
            [self.xz, self.yz, self.zz],
        ]
    }

    /// The 3x3 matrix.
    pub fn matrix(&self) -> Matrix3<f64> {
        Matrix3::new(
            self.xx, self.xy, self.xz, self.xy, self.yy, self.yz, self.xz, self.yz, self.zz,
        )
    }
}

/// One joint and the link it moves.
///
/// The geometry is both a DH row (`a`, `alpha`, `d`, `theta`; zeros for a URDF joint) and, for
/// every robot, the general form ${}^{i-1}A_i(q_i) = P_i\,J_i(q_i)\,B_i$: the fixed placement
/// `placement` ($P_i$, from link frame $i-1$ to the joint frame), the joint motion $J_i$ about
/// (or along) the unit `axis` of the joint frame, and the fixed `frame` ($B_i$, from the joint
/// frame to link frame $i$, in which `com` and `inertia` are given). For standard DH
/// $P_i = I$, $B_i = R_z(\theta^0_i) T_z(d_i) T_x(a_i) R_x(\alpha_i)$; for modified DH
/// $P_i = R_x(\alpha_{i-1}) T_x(a_{i-1})$, $B_i = R_z(\theta^0_i) T_z(d_i)$; for URDF $P_i$ is the
/// joint's `origin` and $B_i = I$.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// The joint's name (`joint 1`, ... for a DH file; the URDF joint name).
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointType,
    /// $P_i$: the joint frame at $q_i = 0$ in link frame $i-1$.
    pub placement: Placement<f64>,
    /// The unit joint axis in the joint frame.
    pub axis: [f64; 3],
    /// $B_i$: link frame $i$ in the joint frame.
    pub frame: Placement<f64>,
    /// Link length $a$ (m; $a_{i-1}$ for the modified convention).
    pub a: f64,
    /// Link twist $\alpha$ (rad; $\alpha_{i-1}$ for the modified convention).
    pub alpha: f64,
    /// Link offset $d$ (m): fixed for a revolute joint, the offset $d^0$ for a prismatic one.
    pub d: f64,
    /// Joint angle offset $\theta^0$ (rad): added to $q$ for a revolute joint, the fixed angle of a
    /// prismatic one.
    pub theta: f64,
    /// Joint limits `(lo, hi)` with `lo <= hi`, if any (rad or m).
    pub limits: Option<(f64, f64)>,
    /// Link mass $m$ (kg, >= 0).
    pub mass: f64,
    /// Centre of mass in the link frame (m).
    pub com: [f64; 3],
    /// Inertia about the centre of mass in the link frame.
    pub inertia: Inertia,
    /// Gear ratio $G$ (motor turns per joint turn; the sign is the motor's direction).
    pub gear: f64,
    /// Motor (armature) inertia $J_m$ at the motor side (kg m^2); it adds $G^2 J_m$ to
    /// $M_{ii}$ of the rigid model.
    pub motor_inertia: f64,
    /// Viscous friction $B$ at the motor (N m s/rad): joint torque $|G| B |G| \dot q$.
    pub viscous: f64,
    /// Coulomb friction at the motor for $\dot q > 0$ and for $\dot q < 0$ (N m; the toolbox's `Tc`
    /// order): joint torque $|G| T_c^\pm$.
    pub coulomb: [f64; 2],
}

/// An optional fixed transform from the last link frame to the tool (end-effector) frame:
/// $T_\text{tool} = T(\text{xyz})\, R_z(\text{yaw}) R_y(\text{pitch}) R_x(\text{roll})$.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Tool {
    /// Translation in the last link frame (m).
    pub xyz: [f64; 3],
    /// `[roll, pitch, yaw]` (rad), $R = R_z(\text{yaw}) R_y(\text{pitch}) R_x(\text{roll})$.
    pub rpy: [f64; 3],
}

impl Tool {
    /// The homogeneous transform.
    pub fn matrix(&self) -> Matrix4<f64> {
        let [r, p, y] = self.rpy;
        let rot = rotz(y) * roty(p) * rotx(r);
        let mut t = Matrix4::identity();
        t.fixed_view_mut::<3, 3>(0, 0).copy_from(&rot);
        t.fixed_view_mut::<3, 1>(0, 3).copy_from(&Vector3::from(self.xyz));
        t
    }
}

fn rotx(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}
fn roty(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}
fn rotz(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Where a robot's geometry comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Geometry {
    /// A DH table in this convention (the joints' `a`, `alpha`, `d`, `theta`).
    Dh(DhConvention),
    /// Placements and axes (a URDF file): the joints' `placement`, `axis` and `frame`.
    Urdf,
}

/// A validated serial-chain arm (read from a robot file by [`Robot::parse`] or [`Robot::load`],
/// or from a URDF file by [`Robot::parse_urdf`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    /// Display name.
    pub name: String,
    /// Where the parameters come from.
    pub source: String,
    /// DH table or URDF placements.
    pub geometry: Geometry,
    /// The joints, base to tip.
    pub joints: Vec<Joint>,
    /// Gravitational acceleration in the base frame (m/s^2), e.g. `[0, 0, -9.81]`.
    pub gravity: [f64; 3],
    /// Tool transform after the last link frame.
    pub tool: Option<Tool>,
}

/// $\cos$ and $\sin$ of a fixed DH angle, with values within `1e-12` of $0$ or $\pm 1$ taken as
/// exact (so $\alpha = \pi/2$ written as `1.5707963267948966` gives an exact zero cosine and the
/// symbolic model drops the term).
pub fn snapped_cos_sin(angle: f64) -> (f64, f64) {
    let snap = |x: f64| {
        for v in [-1.0, 0.0, 1.0] {
            if (x - v).abs() < 1e-12 {
                return v;
            }
        }
        x
    };
    (snap(angle.cos()), snap(angle.sin()))
}

impl Robot {
    /// The DH convention of a robot read from a DH table (`None` for a URDF robot). Replaces the
    /// former public field `convention`, which is now part of [`Robot::geometry`].
    pub fn convention(&self) -> Option<DhConvention> {
        match self.geometry {
            Geometry::Dh(c) => Some(c),
            Geometry::Urdf => None,
        }
    }

    /// Number of joints $n$.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The transform $^{i-1}A_i(q_i)$ of joint `i` (0-based) as rotation and translation: the DH
    /// formula for a DH robot ([`Robot::dh_transform`]), $P_i J_i(q_i) B_i$ otherwise.
    ///
    /// # Panics
    /// If `i >= dof()`.
    pub fn link_transform(&self, i: usize, q: f64) -> (Matrix3<f64>, Vector3<f64>) {
        match self.geometry {
            Geometry::Dh(convention) => self.dh_transform(convention, i, q),
            Geometry::Urdf => self.general_transform(i, q),
        }
    }

    /// $P_i J_i(q_i) B_i$ of joint `i` (the general form, any geometry).
    ///
    /// # Panics
    /// If `i >= dof()`.
    pub fn general_transform(&self, i: usize, q: f64) -> (Matrix3<f64>, Vector3<f64>) {
        let chain_joint = Chain {
            bodies: vec![self.body(i, Placement::identity())],
            gravity: self.gravity,
        };
        let x = chain_joint.joint_placement(0, &q).compose(&self.joints[i].frame);
        (Matrix3::from_fn(|r, c| x.r[r][c]), Vector3::from(x.p))
    }

    fn body(&self, i: usize, before: Placement<f64>) -> Body {
        let j = &self.joints[i];
        Body {
            kind: j.kind,
            placement: before.compose(&j.placement),
            axis: j.axis,
            inertia: link_inertia(&j.frame, j.mass, j.com, j.inertia.rows()),
            armature: j.gear * j.gear * j.motor_inertia,
        }
    }

    /// The chain of placements, axes and inertias that the spatial recursions run on (see
    /// [`crate::spatial`]): body $i$'s frame is joint frame $i$, its placement $B_{i-1} P_i$, its
    /// inertia the link's moved from link frame $i$ by $B_i$; armature $G_i^2 J_{m,i}$ when
    /// `armature` is set. The end effector is the last joint frame times [`Robot::tip`].
    pub fn chain(&self, armature: bool) -> Chain {
        let mut bodies = Vec::with_capacity(self.dof());
        let mut before = Placement::identity();
        for i in 0..self.dof() {
            let mut b = self.body(i, before);
            if !armature {
                b.armature = 0.0;
            }
            bodies.push(b);
            before = self.joints[i].frame.clone();
        }
        Chain {
            bodies,
            gravity: self.gravity,
        }
    }

    /// The end effector in the last joint frame: $B_n\,T_\text{tool}$.
    pub fn tip(&self) -> Placement<f64> {
        let last = self
            .joints
            .last()
            .map_or(Placement::identity(), |j| j.frame.clone());
        match &self.tool {
            Some(t) => last.compose(&tool_placement(t)),
            None => last,
        }
    }

    /// The DH transform $^{i-1}A_i(q_i)$ of joint `i` in `convention`.
    ///
    /// # Panics
    /// If `i >= dof()`.
    pub fn dh_transform(&self, convention: DhConvention, i: usize, q: f64) -> (Matrix3<f64>, Vector3<f64>) {
        let j = &self.joints[i];
        let (theta, d) = match j.kind {
            JointType::Revolute => (q + j.theta, j.d),
            JointType::Prismatic => (j.theta, q + j.d),
        };
        let (st, ct) = theta.sin_cos();
        let (ca, sa) = snapped_cos_sin(j.alpha);
        match convention {
            DhConvention::Standard => (
                Matrix3::new(ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca),
                Vector3::new(j.a * ct, j.a * st, d),
            ),
            DhConvention::Modified => (
                Matrix3::new(ct, -st, 0.0, st * ca, ct * ca, -sa, st * sa, ct * sa, ca),
                Vector3::new(j.a, -sa * d, ca * d),
            ),
        }
    }

    /// The base-frame poses of every link frame $T_1, \dots, T_n$ and of the end effector
    /// $T_n T_\text{tool}$ (last entry), computed numerically.
    ///
    /// # Panics
    /// If `q.len() != dof()`.
    pub fn fkine_all(&self, q: &[f64]) -> Vec<Matrix4<f64>> {
        assert_eq!(q.len(), self.dof(), "Robot::fkine_all: q has the wrong length");
        let mut t = Matrix4::identity();
        let mut out = Vec::with_capacity(self.dof() + 1);
        for (i, &qi) in q.iter().enumerate() {
            let (r, p) = self.link_transform(i, qi);
            let mut a = Matrix4::identity();
            a.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
            a.fixed_view_mut::<3, 1>(0, 3).copy_from(&p);
            t *= a;
            out.push(t);
        }
        if let Some(tool) = &self.tool {
            t *= tool.matrix();
        }
        out.push(t);
        out
    }

    /// The joint friction torque the drives must supply,
    /// $F_i(\dot q) = |G_i| \bigl(B_i |G_i| \dot q_i + T_{c,i}^{\pm}\bigr)$ with $T_c^+$ for
    /// $\dot q_i > 0$, $T_c^-$ for $\dot q_i < 0$ and no Coulomb term at $\dot q_i = 0$ (the
    /// convention of Corke's toolbox, whose `rne` adds it to the rigid-body torque).
    ///
    /// # Panics
    /// If `qd.len() != dof()`.
    pub fn friction(&self, qd: &[f64]) -> Vec<f64> {
        assert_eq!(qd.len(), self.dof(), "Robot::friction: qd has the wrong length");
        self.joints
            .iter()
            .zip(qd)
            .map(|(j, &v)| {
                let g = j.gear.abs();
                let tc = if v > 0.0 {
                    j.coulomb[0]
                } else if v < 0.0 {
                    j.coulomb[1]
                } else {
                    0.0
                };
                g * (j.viscous * g * v + tc)
            })
            .collect()
    }

    /// The reflected motor inertias $G_i^2 J_{m,i}$.
    pub fn armature(&self) -> Vec<f64> {
        self.joints
            .iter()
            .map(|j| j.gear * j.gear * j.motor_inertia)
            .collect()
    }
}

fn tool_placement(t: &Tool) -> Placement<f64> {
    let m = t.matrix();
    Placement {
        r: std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)])),
        p: [m[(0, 3)], m[(1, 3)], m[(2, 3)]],
    }
}

/// The DH row of a joint as $P_i$, axis and $B_i$ (see [`Joint`]), with $\cos$ and $\sin$ of the
/// fixed angles snapped as [`snapped_cos_sin`] does.
pub fn dh_placements(
    convention: DhConvention,
    a: f64,
    alpha: f64,
    d: f64,
    theta: f64,
) -> (Placement<f64>, [f64; 3], Placement<f64>) {
    let (ca, sa) = snapped_cos_sin(alpha);
    let (ct, st) = snapped_cos_sin(theta);
    let rz = [[ct, -st, 0.0], [st, ct, 0.0], [0.0, 0.0, 1.0]];
    let rx = [[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]];
    let eye = Placement::<f64>::identity().r;
    let pl = |r: [[f64; 3]; 3], p: [f64; 3]| Placement { r, p };
    match convention {
        DhConvention::Standard => {
            // Rz(theta) Tz(d) Tx(a) Rx(alpha)
            let b = pl(rz, [0.0; 3])
                .compose(&pl(eye, [0.0, 0.0, d]))
                .compose(&pl(eye, [a, 0.0, 0.0]))
                .compose(&pl(rx, [0.0; 3]));
            (Placement::identity(), [0.0, 0.0, 1.0], b)
        }
        DhConvention::Modified => {
            let p = pl(rx, [0.0; 3]).compose(&pl(eye, [a, 0.0, 0.0]));
            let b = pl(rz, [0.0; 3]).compose(&pl(eye, [0.0, 0.0, d]));
            (p, [0.0, 0.0, 1.0], b)
        }
    }
}
