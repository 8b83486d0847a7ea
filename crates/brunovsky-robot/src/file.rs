//! Robot files: a TOML description of a serial-chain arm.
//!
//! ```toml
//! name = "planar 3R"                 # required
//! source = "where the numbers come from"   # required (a citation)
//! convention = "standard"            # required: "standard" or "modified" DH
//! gravity = [0, -9.81, 0]            # optional, m/s^2 in the base frame (default [0, 0, -9.81])
//!
//! [tool]                             # optional: T(xyz) Rz(yaw) Ry(pitch) Rx(roll) after frame n
//! xyz = [0, 0, 0.103]
//! rpy = [0, 0, "-pi/4"]
//!
//! [[joint]]                          # one table per joint, base to tip
//! type = "revolute"                  # "revolute" or "prismatic"
//! a = 1.0                            # m (a_{i-1} in the modified convention)
//! alpha = 0                          # rad (alpha_{i-1} in the modified convention)
//! d = 0                              # m (the offset d0 of a prismatic joint)
//! theta = 0                          # rad (the offset theta0 of a revolute joint)
//! limits = ["-pi", "pi"]             # optional [lo, hi]
//! mass = 1.0                         # kg, >= 0
//! com = [-0.5, 0, 0]                 # m, in the link frame
//! inertia = { xx = 0, yy = 0.083, zz = 0.083, xy = 0, yz = 0, xz = 0 }  # about the COM
//! gear = 1                           # optional (default 1), nonzero
//! motor_inertia = 0                  # optional (default 0), kg m^2 at the motor
//! viscous = 0                        # optional (default 0), at the motor
//! coulomb = [0, 0]                   # optional (default 0): [for qd > 0, for qd < 0], at the motor
//! ```
//!
//! Every number may be written as a constant expression string with `pi` (`"pi/2"`,
//! `"-160*pi/180"`). Arrays have exactly the length shown (`gravity`, `com`, `tool.xyz`,
//! `tool.rpy`: 3; `limits`, `coulomb`: 2). Unknown keys are errors; every error names the file,
//! the line and the column, the key, the value and what is valid. The user's guide to the format,
//! with units, conventions and an example per DH convention and joint type, is `robots/README.md`
//! in the repository.

use std::collections::HashMap;
use std::path::Path;

use brunovsky_sym::line_col;
use serde::Deserialize;
use serde::de::{self, Visitor};
use toml::Spanned;

use crate::RobotError;
use crate::robot::{DhConvention, Geometry, Inertia, Joint, JointType, Robot, Tool, dh_placements};

/// A number, or a string holding a constant expression with `pi`.
#[derive(Debug, Clone, Copy)]
struct Num(f64);

impl<'de> Deserialize<'de> for Num {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Num;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a number or a constant expression string such as \"pi/2\"")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Num, E> {
                if v.is_finite() {
                    Ok(Num(v))
                } else {
                    Err(E::custom(format!("{v} is not finite; expected a finite number")))
                }
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Num, E> {
                Ok(Num(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Num, E> {
                Ok(Num(v as f64))
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<Num, E> {
                let e = brunovsky_sym::parse(s.trim())
                    .map_err(|err| E::custom(format!("\"{s}\" is not a constant expression ({err})")))?;
                if let Some(name) = e.free_symbols().into_iter().next() {
                    return Err(E::custom(format!(
                        "\"{s}\" uses the name `{name}`; only numbers, pi and + - * / ^ are allowed"
                    )));
                }
                let v = e
                    .eval(&HashMap::new())
                    .map_err(|err| E::custom(format!("\"{s}\" cannot be evaluated ({err})")))?;
                if !v.is_finite() {
                    return Err(E::custom(format!("\"{s}\" = {v} is not finite")));
                }
                Ok(Num(v))
            }
        }
        d.deserialize_any(V)
    }
}

#[derive(Deserialize)]
#[serde(rename_all = "lowercase")]
enum ConventionDoc {
    Standard,
    Modified,
}

#[derive(Deserialize)]
#[serde(rename_all = "lowercase")]
enum JointTypeDoc {
    Revolute,
    Prismatic,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct InertiaDoc {
    xx: Num,
    yy: Num,
    zz: Num,
    #[serde(default)]
    xy: Option<Num>,
    #[serde(default)]
    yz: Option<Num>,
    #[serde(default)]
    xz: Option<Num>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ToolDoc {
    #[serde(default)]
    xyz: Option<Spanned<Vec<Num>>>,
    #[serde(default)]
    rpy: Option<Spanned<Vec<Num>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JointDoc {
    #[serde(rename = "type")]
    kind: JointTypeDoc,
    a: Num,
    alpha: Num,
    d: Num,
    theta: Num,
    #[serde(default)]
    limits: Option<Spanned<Vec<Num>>>,
    mass: Spanned<Num>,
    com: Spanned<Vec<Num>>,
    inertia: Spanned<InertiaDoc>,
    #[serde(default)]
    gear: Option<Spanned<Num>>,
    #[serde(default)]
    motor_inertia: Option<Spanned<Num>>,
    #[serde(default)]
    viscous: Option<Spanned<Num>>,
    #[serde(default)]
    coulomb: Option<Spanned<Vec<Num>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotDoc {
    name: String,
    source: String,
    convention: ConventionDoc,
    #[serde(default)]
    gravity: Option<Spanned<Vec<Num>>>,
    #[serde(default)]
    tool: Option<ToolDoc>,
    joint: Spanned<Vec<JointDoc>>,
}

/// The key of a `key = value` line at byte offset `at`, if that line has one.
fn key_at(src: &str, at: usize) -> Option<String> {
    let at = at.min(src.len());
    let start = src[..at].rfind('\n').map_or(0, |i| i + 1);
    let line = src[start..].lines().next()?;
    let (key, _) = line.split_once('=')?;
    let key = key.trim();
    (!key.is_empty() && key.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')).then(|| key.to_string())
}

struct Cx<'a> {
    src: &'a str,
    origin: &'a str,
}

impl Cx<'_> {
    fn err(&self, at: usize, message: String) -> RobotError {
        let (line, column) = line_col(self.src, at);
        RobotError::File {
            origin: self.origin.to_string(),
            line,
            column,
            message,
        }
    }

    /// The `N` entries of the array `key` (`what` says what they are, e.g. `[x, y, z] in m`),
    /// or an error naming the key, the length given and the length required; `prefix` is
    /// `"joint 2: "` for a joint's key, else empty.
    fn fixed<const N: usize>(
        &self,
        v: &Spanned<Vec<Num>>,
        prefix: &str,
        key: &str,
        what: &str,
    ) -> Result<[f64; N], RobotError> {
        let got = v.get_ref().len();
        if got != N {
            let entries = if got == 1 { "entry" } else { "entries" };
            return Err(self.err(
                v.span().start,
                format!("{prefix}`{key}` has {got} {entries}; expected exactly {N}: {what}"),
            ));
        }
        Ok(std::array::from_fn(|i| v.get_ref()[i].0))
    }
}

impl Robot {
    /// Reads a robot file from disk: a `.urdf` file with [`Robot::parse_urdf`], anything else
    /// as a TOML robot file with [`Robot::parse`].
    ///
    /// # Errors
    /// [`RobotError::Io`] when the file cannot be read, else as [`Robot::parse`] or
    /// [`Robot::parse_urdf`].
    pub fn load(path: impl AsRef<Path>) -> Result<Robot, RobotError> {
        let path = path.as_ref();
        let src = std::fs::read_to_string(path).map_err(|source| RobotError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let urdf = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("urdf"));
        if urdf {
            return Robot::parse_urdf(&src, &path.display().to_string());
        }
        Robot::parse(&src, &path.display().to_string())
    }

    /// Parses a robot file (the format is in the [module documentation](mod@crate::file)); `origin`
    /// names it in errors.
    ///
    /// # Errors
    /// [`RobotError::File`] with line and column for malformed TOML, an unknown or missing key, a
    /// value that is not a number or constant expression, a negative mass, motor inertia or
    /// viscous friction, an array key (`gravity`, `com`, `limits`, `coulomb`, `tool.xyz`,
    /// `tool.rpy`) with the wrong number of entries, an inertia tensor that is not positive semidefinite (a negative eigenvalue beyond a relative `1e-9`), a zero gear ratio, limits with
    /// `lo > hi`, or no joints.
    pub fn parse(src: &str, origin: &str) -> Result<Robot, RobotError> {
        let cx = Cx { src, origin };
        let doc: RobotDoc = toml::from_str(src).map_err(|e| {
            let at = e.span().map_or(0, |s| s.start);
            let message = e.message().trim().to_string();
            // name the key of a bad value (serde's messages for values do not)
            let message = match key_at(src, at) {
                Some(key) if !message.contains(&format!("`{key}`")) => format!("`{key}`: {message}"),
                _ => message,
            };
            cx.err(at, message)
        })?;
        if doc.joint.get_ref().is_empty() {
            return Err(cx.err(
                doc.joint.span().start,
                "`joint` is empty; expected at least one [[joint]] table".into(),
            ));
        }
        let convention = match doc.convention {
            ConventionDoc::Standard => DhConvention::Standard,
            ConventionDoc::Modified => DhConvention::Modified,
        };
        let mut joints = Vec::new();
        for (k, j) in doc.joint.into_inner().into_iter().enumerate() {
            let n = k + 1;
            let nonneg = |s: &Spanned<Num>, key: &str, unit: &str| -> Result<f64, RobotError> {
                let v = s.get_ref().0;
                if v < 0.0 {
                    return Err(cx.err(
                        s.span().start,
                        format!("joint {n}: `{key}` = {v} is negative; expected a value >= 0 ({unit})"),
                    ));
                }
                Ok(v)
            };
            let mass = nonneg(&j.mass, "mass", "kg")?;
            let motor_inertia = match &j.motor_inertia {
                Some(s) => nonneg(s, "motor_inertia", "kg m^2")?,
                None => 0.0,
            };
            let viscous = match &j.viscous {
                Some(s) => nonneg(s, "viscous", "N m s/rad")?,
                None => 0.0,
            };
            let gear = match &j.gear {
                Some(s) if s.get_ref().0 == 0.0 => {
                    return Err(cx.err(
                        s.span().start,
                        format!("joint {n}: `gear` = 0; expected a nonzero gear ratio (default 1)"),
                    ));
                }
                Some(s) => s.get_ref().0,
                None => 1.0,
            };
            let prefix = format!("joint {n}: ");
            let limits = match &j.limits {
                Some(s) => {
                    let [lo, hi] = cx.fixed::<2>(
                        s,
                        &prefix,
                        "limits",
                        "[lo, hi] in rad (revolute) or m (prismatic)",
                    )?;
                    if lo > hi {
                        return Err(cx.err(
                            s.span().start,
                            format!(
                                "joint {n}: `limits` = [{lo}, {hi}]: lower bound exceeds upper bound; expected [lo, hi] with lo <= hi"
                            ),
                        ));
                    }
                    Some((lo, hi))
                }
                None => None,
            };
            let com = cx.fixed::<3>(&j.com, &prefix, "com", "[x, y, z] in m, in the link frame")?;
            let coulomb = match &j.coulomb {
                Some(c) => cx.fixed::<2>(c, &prefix, "coulomb", "[for qd > 0, for qd < 0] at the motor")?,
                None => [0.0, 0.0],
            };
            let ispan = j.inertia.span().start;
            let idoc = j.inertia.into_inner();
            let inertia = Inertia {
                xx: idoc.xx.0,
                yy: idoc.yy.0,
                zz: idoc.zz.0,
                xy: idoc.xy.map_or(0.0, |v| v.0),
                yz: idoc.yz.map_or(0.0, |v| v.0),
                xz: idoc.xz.map_or(0.0, |v| v.0),
            };
            check_inertia(&inertia).map_err(|why| cx.err(ispan, format!("joint {n}: `inertia` {why}")))?;
            let (placement, axis, frame) = dh_placements(convention, j.a.0, j.alpha.0, j.d.0, j.theta.0);
            joints.push(Joint {
                name: format!("joint {n}"),
                placement,
                axis,
                frame,
                kind: match j.kind {
                    JointTypeDoc::Revolute => JointType::Revolute,
                    JointTypeDoc::Prismatic => JointType::Prismatic,
                },
                a: j.a.0,
                alpha: j.alpha.0,
                d: j.d.0,
                theta: j.theta.0,
                limits,
                mass,
                com,
                inertia,
                gear,
                motor_inertia,
                viscous,
                coulomb,
            });
        }
        let gravity = match &doc.gravity {
            Some(g) => cx.fixed::<3>(g, "", "gravity", "[gx, gy, gz] in m/s^2, in the base frame")?,
            None => [0.0, 0.0, -9.81],
        };
        let tool = match &doc.tool {
            Some(t) => Some(Tool {
                xyz: match &t.xyz {
                    Some(v) => cx.fixed::<3>(v, "", "tool.xyz", "[x, y, z] in m")?,
                    None => [0.0; 3],
                },
                rpy: match &t.rpy {
                    Some(v) => cx.fixed::<3>(v, "", "tool.rpy", "[roll, pitch, yaw] in rad")?,
                    None => [0.0; 3],
                },
            }),
            None => None,
        };
        Ok(Robot {
            name: doc.name,
            source: doc.source,
            geometry: Geometry::Dh(convention),
            joints,
            gravity,
            tool,
        })
    }
}

/// Positive semidefinite: the eigenvalues of the symmetric tensor are >= 0 (to a relative
/// `1e-9` of its largest entry, for rounded published values).
fn check_inertia(i: &Inertia) -> Result<(), String> {
    let m = i.matrix();
    let scale = m.abs().max().max(f64::MIN_POSITIVE);
    let ev = m.symmetric_eigenvalues();
    let min = ev.min();
    if min < -1e-9 * scale {
        return Err(format!(
            "{{ xx = {}, yy = {}, zz = {}, xy = {}, yz = {}, xz = {} }} has the eigenvalue {min:.3e}; expected a positive semidefinite tensor about the centre of mass",
            i.xx, i.yy, i.zz, i.xy, i.yz, i.xz
        ));
    }
    Ok(())
}
