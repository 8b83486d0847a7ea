//! URDF robot files (parsed with the `urdf-rs` crate): serial chains of revolute, continuous and
//! prismatic joints.
//!
//! - Each moving joint's frame is its child link's frame: ${}^{i-1}X_i = P_i\,J_i(q_i)$ with $P_i$
//!   the joint's `origin`, $T(\text{xyz}) R_z(\text{yaw}) R_y(\text{pitch}) R_x(\text{roll})$, and
//!   $J_i$ the rotation by $q_i$ about the normalized `axis` (revolute, continuous) or the
//!   translation $q_i a_i$ (prismatic), as Pinocchio's `buildModelFromUrdf` does.
//! - A `fixed` joint merges its child link into the parent body: its `origin` is composed into
//!   the placements after it and the link's inertia is added to the body's (a fixed subtree
//!   hanging off the base is dropped: the base does not move).
//! - `inertial`: mass, and the inertia tensor about the centre of mass in the frame
//!   `origin` (xyz, rpy) of the link frame: $I_\text{link} = R I R^T$, centre of mass `xyz`.
//! - `limit` (`lower < upper`) becomes the joint limits (none for `continuous`);
//!   `dynamics` `damping` the viscous friction $B$ and `friction` the Coulomb friction
//!   $T_c^\pm = \pm$ `friction` (gear ratio 1, no motor inertia).
//! - Refused, naming the joint and its links: `mimic`, `floating`, `planar` and `spherical`
//!   joints, and a tree in which one body has two moving joints below it.
//! - The end effector: when the links fixed to the last moving body end in exactly one leaf
//!   link (Panda's `panda_hand_tcp`), that link's frame, as [`Robot::tool`]; otherwise (no
//!   fixed links, or several leaves such as UR5's `ee_link` and `tool0`) the last moving joint's
//!   frame. Gravity is $(0, 0, -9.81)$ (URDF has no gravity element).

use std::collections::HashMap;

use crate::RobotError;
use crate::robot::{Geometry, Inertia, Joint, JointType, Robot, Tool};
use crate::spatial::{Inertia6, Placement, link_inertia};

/// Rotation entries within this of $0$ or $\pm 1$ are taken as exact (the roundings of
/// $\cos(\pi/2)$ and friends in `f64`, ~1e-16), far below any value a file writes on purpose.
const SNAP: f64 = 1e-15;

fn pose(p: &urdf_rs::Pose) -> Placement<f64> {
    Placement::from_xyz_rpy(p.xyz.0, p.rpy.0, SNAP)
}

fn err(origin: &str, message: String) -> RobotError {
    RobotError::Urdf {
        origin: origin.to_string(),
        message,
    }
}

/// The inertia of a link's `inertial` about the origin of the body frame, given the link frame
/// in the body frame.
fn inertial_in(x_body_link: &Placement<f64>, inertial: &urdf_rs::Inertial) -> Inertia6<f64> {
    let i = &inertial.inertia;
    let ic = [
        [i.ixx, i.ixy, i.ixz],
        [i.ixy, i.iyy, i.iyz],
        [i.ixz, i.iyz, i.izz],
    ];
    let x = x_body_link.compose(&pose(&inertial.origin));
    link_inertia(&x, inertial.mass.value, [0.0; 3], ic)
}

/// Back from $(m, h, I_o)$ to mass, centre of mass and the tensor about it.
fn split(i: &Inertia6<f64>) -> (f64, [f64; 3], Inertia) {
    let (m, c, ic) = i.parts();
    (
        m,
        c,
        Inertia {
            xx: ic[0][0],
            yy: ic[1][1],
            zz: ic[2][2],
            xy: ic[0][1],
            yz: ic[1][2],
            xz: ic[0][2],
        },
    )
}

impl Robot {
    /// Parses a URDF robot (see the [module documentation](mod@crate::urdf)); `origin` names the
    /// file in errors and in [`Robot::source`].
    ///
    /// # Errors
    /// [`RobotError::Urdf`] for malformed XML, a joint naming a link that does not exist, no
    /// single root link, a refused joint type or a `mimic` joint (naming the joint and its
    /// links), a body with two moving joints below it (naming the link and both joints), a
    /// zero joint axis, a negative mass or no moving joint.
    pub fn parse_urdf(src: &str, origin: &str) -> Result<Robot, RobotError> {
        let doc =
            urdf_rs::read_from_string(src).map_err(|e| err(origin, format!("not a URDF robot: {e}")))?;
        let links: HashMap<&str, &urdf_rs::Link> = doc.links.iter().map(|l| (l.name.as_str(), l)).collect();
        let mut children: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
        let mut has_parent: HashMap<&str, &str> = HashMap::new();
        for j in &doc.joints {
            for (role, l) in [("parent", &j.parent.link), ("child", &j.child.link)] {
                if !links.contains_key(l.as_str()) {
                    return Err(err(
                        origin,
                        format!("joint `{}`: {role} link `{l}` is not defined", j.name),
                    ));
                }
            }
            if let Some(prev) = has_parent.insert(j.child.link.as_str(), j.name.as_str()) {
                return Err(err(
                    origin,
                    format!(
                        "link `{}` is the child of two joints, `{prev}` and `{}`; expected a tree",
                        j.child.link, j.name
                    ),
                ));
            }
            children.entry(j.parent.link.as_str()).or_default().push(j);
        }
        let roots: Vec<&str> = doc
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|l| !has_parent.contains_key(l))
            .collect();
        let root = match roots.as_slice() {
            [r] => *r,
            [] => return Err(err(origin, "no root link (every link is a joint's child)".into())),
            many => {
                return Err(err(
                    origin,
                    format!(
                        "{} root links ({}); expected one tree",
                        many.len(),
                        many.join(", ")
                    ),
                ));
            }
        };
        for l in &doc.links {
            if l.inertial.mass.value < 0.0 || !l.inertial.mass.value.is_finite() {
                return Err(err(
                    origin,
                    format!(
                        "link `{}`: mass {} is not valid; expected a finite value >= 0 (kg)",
                        l.name, l.inertial.mass.value
                    ),
                ));
            }
        }

        // Walk the tree: each moving joint starts a body; fixed joints extend the current one.
        struct Pending<'a> {
            link: &'a str,
            // the link frame in the current body's frame
            x: Placement<f64>,
        }
        let mut joints: Vec<Joint> = Vec::new();
        let mut inertias: Vec<Inertia6<f64>> = Vec::new();
        // (body index or None for the base, the moving joint that left it)
        let mut moving_out: HashMap<Option<usize>, &str> = HashMap::new();
        let mut stack: Vec<(Option<usize>, Pending<'_>)> = vec![(
            None,
            Pending {
                link: root,
                x: Placement::identity(),
            },
        )];
        // leaf links of each body: (body, link frame in the body frame)
        let mut leaves: Vec<(usize, Placement<f64>)> = Vec::new();
        while let Some((body, p)) = stack.pop() {
            if let Some(b) = body {
                let add = inertial_in(&p.x, &links[p.link].inertial);
                inertias[b] = inertias[b].add(&add);
                if !children.contains_key(p.link) {
                    leaves.push((b, p.x.clone()));
                }
            }
            for j in children.get(p.link).map_or(&[][..], |v| v.as_slice()) {
                let names = format!(
                    "joint `{}` (parent `{}`, child `{}`)",
                    j.name, j.parent.link, j.child.link
                );
                if j.mimic.is_some() {
                    return Err(err(
                        origin,
                        format!(
                            "{names} is a mimic joint; mimic joints are not supported (serial chains of independent revolute, continuous and prismatic joints)"
                        ),
                    ));
                }
                let kind = match j.joint_type {
                    urdf_rs::JointType::Fixed => {
                        stack.push((
                            body,
                            Pending {
                                link: &j.child.link,
                                x: p.x.compose(&pose(&j.origin)),
                            },
                        ));
                        continue;
                    }
                    urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => JointType::Revolute,
                    urdf_rs::JointType::Prismatic => JointType::Prismatic,
                    ref other => {
                        return Err(err(
                            origin,
                            format!(
                                "{names} is of type {other:?}; expected revolute, continuous, prismatic or fixed"
                            ),
                        ));
                    }
                };
                if let Some(prev) = moving_out.insert(body, &j.name) {
                    let at = body.map_or(root.to_string(), |b| joints[b].name.clone());
                    return Err(err(
                        origin,
                        format!(
                            "the robot branches: the body of {} has two moving joints below it, `{prev}` and `{}`; expected a serial chain",
                            match body {
                                None => format!("the root link `{at}`"),
                                Some(_) => format!("joint `{at}`"),
                            },
                            j.name
                        ),
                    ));
                }
                let a = j.axis.xyz.0;
                let norm = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
                if !(norm > 0.0 && norm.is_finite()) {
                    return Err(err(origin, format!("{names}: axis {a:?} is not a direction")));
                }
                let axis = a.map(|x| x / norm);
                let lim = &j.limit;
                let limits = (kind == JointType::Revolute && j.joint_type == urdf_rs::JointType::Revolute
                    || kind == JointType::Prismatic)
                    .then_some((lim.lower, lim.upper))
                    .filter(|(lo, hi)| lo.is_finite() && hi.is_finite() && lo < hi);
                let (damping, friction) = j
                    .dynamics
                    .as_ref()
                    .map_or((0.0, 0.0), |d| (d.damping, d.friction));
                if damping < 0.0 || friction < 0.0 {
                    return Err(err(
                        origin,
                        format!(
                            "{names}: dynamics damping {damping}, friction {friction}; expected values >= 0"
                        ),
                    ));
                }
                joints.push(Joint {
                    name: j.name.clone(),
                    kind,
                    placement: p.x.compose(&pose(&j.origin)),
                    axis,
                    frame: Placement::identity(),
                    a: 0.0,
                    alpha: 0.0,
                    d: 0.0,
                    theta: 0.0,
                    limits,
                    mass: 0.0,
                    com: [0.0; 3],
                    inertia: Inertia::default(),
                    gear: 1.0,
                    motor_inertia: 0.0,
                    viscous: damping,
                    coulomb: [friction, -friction],
                });
                inertias.push(Inertia6::zero());
                stack.push((
                    Some(joints.len() - 1),
                    Pending {
                        link: &j.child.link,
                        x: Placement::identity(),
                    },
                ));
            }
        }
        if joints.is_empty() {
            return Err(err(
                origin,
                "no revolute, continuous or prismatic joint; expected a chain of at least one".into(),
            ));
        }
        let last = joints.len() - 1;
        let tips: Vec<&Placement<f64>> = leaves
            .iter()
            .filter(|(b, _)| *b == last)
            .map(|(_, x)| x)
            .collect();
        let tool = match tips.as_slice() {
            [x] if **x != Placement::identity() => Some(Tool {
                xyz: x.p,
                rpy: rpy_of(&x.r),
            }),
            _ => None,
        };
        for (j, i) in joints.iter_mut().zip(&inertias) {
            let (m, c, ic) = split(i);
            j.mass = m;
            j.com = c;
            j.inertia = ic;
        }
        Ok(Robot {
            name: if doc.name.is_empty() {
                origin.to_string()
            } else {
                doc.name
            },
            source: format!("URDF file {origin}"),
            geometry: Geometry::Urdf,
            joints,
            gravity: [0.0, 0.0, -9.81],
            tool,
        })
    }
}

/// `[roll, pitch, yaw]` of $R = R_z(\text{yaw}) R_y(\text{pitch}) R_x(\text{roll})$.
fn rpy_of(r: &[[f64; 3]; 3]) -> [f64; 3] {
    let pitch = (-r[2][0]).atan2((r[0][0] * r[0][0] + r[1][0] * r[1][0]).sqrt());
    let yaw = r[1][0].atan2(r[0][0]);
    let roll = r[2][1].atan2(r[2][2]);
    [roll, pitch, yaw]
}

fn triple(v: [f64; 3]) -> String {
    format!("{:?} {:?} {:?}", v[0], v[1], v[2])
}

impl Robot {
    /// The robot as a URDF document of the same rigid-body model: links `base`, `link1`..`linkn`
    /// and `tip` (the end effector, on a fixed joint), each moving joint `joint1`.. with the
    /// origin $B_{i-1}P_i$ and axis of [`Robot::chain`] and its body's inertia; limits, damping
    /// and Coulomb friction where the robot has them. Numbers are written in the shortest form
    /// that reads back to the same `f64`, angles as roll-pitch-yaw. Armature (motor inertia) has
    /// no URDF element and is left out: Pinocchio's `model.armature` takes
    /// [`Robot::armature`].
    pub fn to_urdf(&self) -> String {
        use std::fmt::Write;
        let chain = self.chain(false);
        let mut s = String::new();
        let _ = writeln!(s, "<?xml version=\"1.0\"?>");
        // an XML comment may not contain "--"
        let comment =
            format!("{} (written by brunovsky-robot from {})", self.name, self.source).replace("--", "- -");
        let _ = writeln!(s, "<!-- {comment} -->");
        let _ = writeln!(s, "<robot name=\"{}\">", xml_escape(&self.name));
        let _ = writeln!(s, "  <link name=\"base\"/>");
        for (i, (b, j)) in chain.bodies.iter().zip(&self.joints).enumerate() {
            let n = i + 1;
            let (m, c, ic) = split(&b.inertia);
            let _ = writeln!(s, "  <link name=\"link{n}\">");
            let _ = writeln!(
                s,
                "    <inertial>\n      <origin xyz=\"{}\" rpy=\"0 0 0\"/>\n      <mass value=\"{m:?}\"/>\n      <inertia ixx=\"{:?}\" ixy=\"{:?}\" ixz=\"{:?}\" iyy=\"{:?}\" iyz=\"{:?}\" izz=\"{:?}\"/>\n    </inertial>",
                triple(c),
                ic.xx,
                ic.xy,
                ic.xz,
                ic.yy,
                ic.yz,
                ic.zz
            );
            let _ = writeln!(s, "  </link>");
            let kind = match (b.kind, j.limits) {
                (JointType::Revolute, None) => "continuous",
                (JointType::Revolute, Some(_)) => "revolute",
                (JointType::Prismatic, _) => "prismatic",
            };
            let parent = if i == 0 {
                "base".to_string()
            } else {
                format!("link{i}")
            };
            let _ = writeln!(s, "  <joint name=\"joint{n}\" type=\"{kind}\">");
            let _ = writeln!(
                s,
                "    <origin xyz=\"{}\" rpy=\"{}\"/>",
                triple(b.placement.p),
                triple(rpy_of(&b.placement.r))
            );
            let _ = writeln!(
                s,
                "    <parent link=\"{parent}\"/>\n    <child link=\"link{n}\"/>"
            );
            let _ = writeln!(s, "    <axis xyz=\"{}\"/>", triple(b.axis));
            match j.limits {
                Some((lo, hi)) => {
                    let _ = writeln!(
                        s,
                        "    <limit lower=\"{lo:?}\" upper=\"{hi:?}\" effort=\"0\" velocity=\"0\"/>"
                    );
                }
                None if kind == "prismatic" => {
                    let _ = writeln!(
                        s,
                        "    <limit lower=\"-1e3\" upper=\"1e3\" effort=\"0\" velocity=\"0\"/>"
                    );
                }
                None => {}
            }
            let g = j.gear.abs();
            let _ = writeln!(
                s,
                "    <dynamics damping=\"{:?}\" friction=\"{:?}\"/>",
                g * j.viscous * g,
                g * j.coulomb[0]
            );
            let _ = writeln!(s, "  </joint>");
        }
        let tip = self.tip();
        let _ = writeln!(s, "  <link name=\"tip\"/>");
        let _ = writeln!(
            s,
            "  <joint name=\"tip_joint\" type=\"fixed\">\n    <origin xyz=\"{}\" rpy=\"{}\"/>\n    <parent link=\"link{}\"/>\n    <child link=\"tip\"/>\n  </joint>",
            triple(tip.p),
            triple(rpy_of(&tip.r)),
            self.dof()
        );
        let _ = writeln!(s, "</robot>");
        s
    }
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}
