//! `brunovsky robot FILE`: the pose, Jacobian and dynamics matrices of a robot file at one
//! configuration, or (`--flexible-system`) the flexible-joint system file generated from it, or
//! (`--elastic`) the elastic-joint arm's linearizing law at a state and its closed loop.

use brunovsky_robot::{Model, Robot, RobotError};
use serde_json::{Value, json};

use crate::args;
use crate::error::{CliError, Result};
use crate::util::Format;

/// Options of `brunovsky robot`.
pub struct RobotOpts<'a> {
    /// The robot file.
    pub file: &'a str,
    /// `--q`.
    pub q: Option<&'a str>,
    /// `--qd`.
    pub qd: Option<&'a str>,
    /// `--flexible-system`.
    pub flexible_system: bool,
    /// `--stiffness`.
    pub stiffness: Option<&'a str>,
    /// `--motor-inertia`.
    pub motor_inertia: Option<&'a str>,
    /// `--elastic` (joint stiffnesses, one value or one per joint).
    pub elastic: Option<&'a str>,
    /// `--x` (state q, qd, theta, thetad of the elastic arm).
    pub x: Option<&'a str>,
    /// `--v` (new input of the law, default 0).
    pub v: Option<&'a str>,
    /// `--simulate`.
    pub simulate: bool,
    /// `--poles` (four, for every joint's chain of integrators).
    pub poles: Option<&'a str>,
    /// `--x0`.
    pub x0: Option<&'a str>,
    /// `--t-end`.
    pub t_end: Option<f64>,
    /// `--dt-out`.
    pub dt_out: Option<f64>,
    /// `--setpoint` (joint values to regulate to, or the centre of `--track`; default 0).
    pub setpoint: Option<&'a str>,
    /// `--track AMPLITUDE,OMEGA`: track setpoint + amplitude sin(omega t) on every joint.
    pub track: Option<&'a str>,
    /// Output format.
    pub format: Format,
}

pub(crate) fn robot_err(e: RobotError) -> CliError {
    CliError::Analysis(e.to_string())
}

pub(crate) fn vec_for(arg: &str, text: &str, robot: &Robot) -> Result<Vec<f64>> {
    let v = args::vector(arg, text)?;
    if v.len() != robot.dof() {
        return Err(CliError::arg(
            arg,
            format!(
                "expected {} comma-separated numbers (one per joint of `{}`), got {}",
                robot.dof(),
                robot.name,
                v.len()
            ),
        ));
    }
    Ok(v)
}

pub(crate) fn rows(m: &nalgebra::DMatrix<f64>) -> Value {
    Value::Array(
        (0..m.nrows())
            .map(|i| json!((0..m.ncols()).map(|j| m[(i, j)] + 0.0).collect::<Vec<f64>>()))
            .collect(),
    )
}

pub(crate) fn text_matrix(out: &mut String, name: &str, m: &nalgebra::DMatrix<f64>) {
    out.push_str(&format!("{name} =\n"));
    for i in 0..m.nrows() {
        let row: Vec<String> = (0..m.ncols()).map(|j| format!("{:>12.6}", m[(i, j)])).collect();
        out.push_str(&format!("  {}\n", row.join(" ")));
    }
}

/// One line per joint whose `--q` value lies outside its `limits` in the robot file, naming the
/// joint, the value and the limits (the evaluation goes on: the model is defined there).
pub fn limit_warnings(robot: &Robot, q: &[f64]) -> Vec<String> {
    robot
        .joints
        .iter()
        .zip(q)
        .enumerate()
        .filter_map(|(i, (j, &v))| {
            let (lo, hi) = j.limits?;
            let unit = match j.kind {
                brunovsky_robot::JointType::Revolute => "rad",
                brunovsky_robot::JointType::Prismatic => "m",
            };
            (v < lo || v > hi).then(|| {
                format!(
                    "--q: joint {} = {} {unit} is outside its limits [{}, {}] {unit} in `{}`",
                    i + 1,
                    crate::util::num(v),
                    crate::util::num(lo),
                    crate::util::num(hi),
                    robot.name
                )
            })
        })
        .collect()
}

/// Runs `brunovsky robot`.
pub fn run(o: &RobotOpts<'_>) -> Result<String> {
    let robot = Robot::load(o.file).map_err(robot_err)?;
    if let Some(k) = o.elastic {
        return crate::robot_elastic::run(o, &robot, k);
    }
    for (given, name) in [
        (o.x.is_some(), "--x"),
        (o.v.is_some(), "--v"),
        (o.simulate, "--simulate"),
        (o.poles.is_some(), "--poles"),
        (o.x0.is_some(), "--x0"),
        (o.t_end.is_some(), "--t-end"),
        (o.setpoint.is_some(), "--setpoint"),
        (o.track.is_some(), "--track"),
    ] {
        if given {
            return Err(CliError::arg(
                name,
                "only with --elastic K1,..,Kn (the elastic-joint arm's law or closed loop)",
            ));
        }
    }
    if o.flexible_system {
        if o.q.is_some() || o.qd.is_some() {
            return Err(CliError::arg(
                "--flexible-system",
                "prints a system file and takes no --q/--qd; give --stiffness k1,..,kn",
            ));
        }
        let k = o.stiffness.ok_or_else(|| {
            CliError::arg("--stiffness", "required with --flexible-system: one stiffness per joint (N m/rad), e.g. `--stiffness 100,100`")
        })?;
        if robot.dof() > 2 {
            return Err(CliError::arg(
                "--flexible-system",
                format!(
                    "`{}` has {} joints; the flexible-joint system file writes M^-1 in closed form for 1 or 2 joints only: use `--elastic K1,..,Kn` for the numeric law of any size",
                    robot.name,
                    robot.dof()
                ),
            ));
        }
        let k = vec_for("--stiffness", k, &robot)?;
        let jm = o
            .motor_inertia
            .map(|t| vec_for("--motor-inertia", t, &robot))
            .transpose()?;
        return brunovsky_robot::flexible::flexible_system_toml(&robot, &k, jm.as_deref()).map_err(robot_err);
    }
    if o.stiffness.is_some() || o.motor_inertia.is_some() {
        return Err(CliError::arg(
            "--stiffness",
            "only with --flexible-system (which prints the flexible-joint system file)",
        ));
    }
    let q_text = o.q.ok_or_else(|| {
        CliError::arg(
            "--q",
            format!(
                "required: {} comma-separated joint values, e.g. `--q {}`",
                robot.dof(),
                vec!["0"; robot.dof()].join(",")
            ),
        )
    })?;
    let q = vec_for("--q", q_text, &robot)?;
    let qd = match o.qd {
        Some(t) => vec_for("--qd", t, &robot)?,
        None => vec![0.0; robot.dof()],
    };
    for w in limit_warnings(&robot, &q) {
        eprintln!("brunovsky: warning: {w}");
    }
    let model = Model::new(robot).map_err(robot_err)?;
    let e = model.evaluate(&q, &qd);
    let t = nalgebra::DMatrix::from_fn(4, 4, |i, j| e.t[(i, j)]);
    let g = nalgebra::DMatrix::from_column_slice(model.dof(), 1, e.g.as_slice());
    match o.format {
        Format::Json => {
            let v = json!({
                "T": rows(&t),
                "J": rows(&e.j),
                "M": rows(&e.m),
                "C": rows(&e.c),
                "G": e.g.iter().map(|x| x + 0.0).collect::<Vec<f64>>(),
            });
            Ok(format!(
                "{}\n",
                serde_json::to_string_pretty(&v).map_err(|e| CliError::Analysis(e.to_string()))?
            ))
        }
        Format::Text => {
            let mut out = format!(
                "{} ({} joints)\nq  = {:?}\nqd = {:?}\n",
                model.robot.name,
                model.dof(),
                q,
                qd
            );
            text_matrix(&mut out, "T", &t);
            text_matrix(&mut out, "J", &e.j);
            text_matrix(&mut out, "M", &e.m);
            text_matrix(&mut out, "C", &e.c);
            text_matrix(&mut out, "G", &g);
            Ok(out)
        }
        other => Err(CliError::arg(
            "--format",
            format!(
                "`robot` prints {} here (csv only for an --elastic --simulate run); not {}",
                crate::util::names(&[Format::Text, Format::Json]),
                other.name()
            ),
        )),
    }
}
