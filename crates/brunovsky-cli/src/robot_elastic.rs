//! `brunovsky robot FILE --elastic K`: the elastic-joint arm (Spong's model) of a robot file:
//! its feedback-linearizing law at a state (`--x`, `--v`), or (`--simulate`) its closed loop
//! beside the linear model. The numbers come from `brunovsky_robot::elastic`; this file parses
//! and prints.

use brunovsky_control::Complex64;
use brunovsky_robot::Robot;
use brunovsky_robot::elastic::{
    ChainGains, ClosedLoopOptions, ElasticArm, Reference, StructureReport, simulate_closed_loop,
};
use serde_json::{Value, json};

use crate::args;
use crate::error::{CliError, Result};
use crate::robot::{RobotOpts, robot_err, rows, text_matrix};
use crate::util::Format;

/// One value per joint, or a single value for all of them.
fn per_joint(arg: &str, text: &str, robot: &Robot) -> Result<Vec<f64>> {
    let v = args::vector(arg, text)?;
    match v.len() {
        1 => Ok(vec![v[0]; robot.dof()]),
        n if n == robot.dof() => Ok(v),
        n => Err(CliError::arg(
            arg,
            format!(
                "expected one value or {} comma-separated values (one per joint of `{}`), got {n}",
                robot.dof(),
                robot.name
            ),
        )),
    }
}

fn structure_json(s: &StructureReport) -> Value {
    json!({
        "linearizable": s.linearizable,
        "method": s.method,
        "relative_degrees": s.relative_degrees,
        "statement": s.statement,
        "conditions": s.conditions.iter().map(|c| json!({
            "name": c.name, "holds": c.holds, "required": c.required, "detail": c.detail,
        })).collect::<Vec<_>>(),
    })
}

fn structure_text(s: &StructureReport) -> String {
    let mut out = format!("verdict ({}): {}\n", s.method, s.statement);
    for c in &s.conditions {
        out.push_str(&format!(
            "  [{}] {}{}: {}\n",
            if c.holds { "ok" } else { "FAILS" },
            c.name,
            if c.required {
                ""
            } else {
                " (reported, not required)"
            },
            c.detail
        ));
    }
    out
}

fn pretty(v: &Value) -> Result<String> {
    Ok(format!(
        "{}\n",
        serde_json::to_string_pretty(v).map_err(|e| CliError::Analysis(e.to_string()))?
    ))
}

/// Runs `brunovsky robot FILE --elastic K ...`.
pub fn run(o: &RobotOpts<'_>, robot: &Robot, k_text: &str) -> Result<String> {
    if o.flexible_system || o.stiffness.is_some() || o.q.is_some() || o.qd.is_some() {
        return Err(CliError::arg(
            "--elastic",
            "takes the state as --x q,qd,theta,thetad (4n values); not with --flexible-system, --stiffness, --q or --qd",
        ));
    }
    let k = per_joint("--elastic", k_text, robot)?;
    let b = o
        .motor_inertia
        .map(|t| per_joint("--motor-inertia", t, robot))
        .transpose()?;
    let arm = ElasticArm::new(robot, &k, b.as_deref()).map_err(|e| {
        let text = e.to_string();
        if b.is_none() && text.contains("motor inertia") {
            CliError::arg(
                "--motor-inertia",
                format!(
                    "{text}; `{}` has no motor inertias: give --motor-inertia B1,..,Bn",
                    robot.name
                ),
            )
        } else {
            robot_err(e)
        }
    })?;
    let structure = arm.structure();
    if o.simulate {
        return simulate(o, robot, &arm, &structure);
    }
    for (given, name) in [
        (o.poles.is_some(), "--poles"),
        (o.x0.is_some(), "--x0"),
        (o.t_end.is_some(), "--t-end"),
        (o.setpoint.is_some(), "--setpoint"),
        (o.track.is_some(), "--track"),
    ] {
        if given {
            return Err(CliError::arg(name, "only with --simulate"));
        }
    }
    let n = arm.dof();
    let x_text = o.x.ok_or_else(|| {
        CliError::arg(
            "--x",
            format!(
                "required with --elastic: the state q,qd,theta,thetad ({} values), e.g. `--x {}`",
                4 * n,
                vec!["0"; 4 * n].join(",")
            ),
        )
    })?;
    let x = args::vector_n("--x", x_text, 4 * n)?;
    let v = match o.v {
        Some(t) => args::vector_n("--v", t, n)?,
        None => vec![0.0; n],
    };
    let lin = arm.linearization(&x).map_err(robot_err)?;
    let mut ws = arm.workspace();
    let mut u = vec![0.0; n];
    arm.control(&x, &v, &mut ws, &mut u).map_err(robot_err)?;
    let z = |x: f64| x + 0.0;
    match o.format {
        Format::Json => pretty(&json!({
            "robot": robot.name,
            "T": lin.t.iter().map(|&x| z(x)).collect::<Vec<_>>(),
            "A": rows(&lin.a),
            "b": lin.b.iter().map(|&x| z(x)).collect::<Vec<_>>(),
            "u": u.iter().map(|&x| z(x)).collect::<Vec<_>>(),
            "v": v,
            "method": lin.method,
            "structure": structure_json(&structure),
        })),
        Format::Text => {
            let mut out = format!(
                "{} with elastic joints ({n} joints, {} states): q'''' = A(x) u + b(x), values {}\n",
                robot.name,
                4 * n,
                lin.method
            );
            out.push_str(&format!("T = (q, q', q'', q''') = {:?}\n", lin.t));
            text_matrix(&mut out, "A", &lin.a);
            out.push_str(&format!(
                "b = {:?}\nu = A^-1 (v - b) = {:?}\n",
                lin.b.as_slice(),
                u
            ));
            out.push_str(&structure_text(&structure));
            Ok(out)
        }
        other => Err(CliError::arg(
            "--format",
            format!("`{other:?}` is not available for `robot --elastic`; expected json or text"),
        )),
    }
}

fn simulate(
    o: &RobotOpts<'_>,
    robot: &Robot,
    arm: &ElasticArm,
    structure: &StructureReport,
) -> Result<String> {
    if o.x.is_some() || o.v.is_some() {
        return Err(CliError::arg(
            "--simulate",
            "starts from --x0 and computes v itself; --x and --v are for the law at one state",
        ));
    }
    if !structure.linearizable {
        let failing: Vec<String> = structure
            .conditions
            .iter()
            .filter(|c| c.required && !c.holds)
            .map(|c| format!("{} ({})", c.name, c.detail))
            .collect();
        return Err(CliError::Analysis(format!(
            "`{}`: the elastic-joint law is not known to exist everywhere: {}",
            robot.name,
            failing.join("; ")
        )));
    }
    let n = arm.dof();
    let x0_text = o.x0.ok_or_else(|| {
        CliError::arg(
            "--x0",
            format!(
                "required with --simulate: the initial state q,qd,theta,thetad ({} values)",
                4 * n
            ),
        )
    })?;
    let x0 = args::vector_n("--x0", x0_text, 4 * n)?;
    let poles_text = o.poles.ok_or_else(|| {
        CliError::arg(
            "--poles",
            "required with --simulate: four poles of every joint's chain of integrators, e.g. `-10,-10,-10,-10` or `-5+5i,-5-5i,-8,-9`",
        )
    })?;
    let poles: Vec<Complex64> = crate::simulate::poles("--poles", poles_text)?;
    if poles.len() != 4 {
        return Err(CliError::arg(
            "--poles",
            format!(
                "expected 4 poles (every joint's chain of 4 integrators), got {}",
                poles.len()
            ),
        ));
    }
    let gains = ChainGains::from_poles(&poles).map_err(|e| CliError::arg("--poles", e.to_string()))?;
    let t_end = o
        .t_end
        .ok_or_else(|| CliError::arg("--t-end", "required with --simulate: the end time (s)"))?;
    if !(t_end.is_finite() && t_end > 0.0) {
        return Err(CliError::arg(
            "--t-end",
            format!("{t_end} is invalid: expected a finite time > 0"),
        ));
    }
    let dt = o.dt_out.unwrap_or(t_end / 1000.0);
    if !(dt.is_finite() && dt > 0.0 && dt <= t_end) {
        return Err(CliError::arg(
            "--dt-out",
            format!("{dt} is invalid: expected 0 < dt-out <= t-end"),
        ));
    }
    let times =
        brunovsky_ode::decimal_colon(0.0, dt, t_end).map_err(|e| CliError::arg("--dt-out", e.to_string()))?;
    let center = match o.setpoint {
        Some(t) => per_joint("--setpoint", t, robot)?,
        None => vec![0.0; n],
    };
    let reference = match o.track {
        None => Reference::Setpoint(center),
        Some(t) => {
            let v = args::vector_n("--track", t, 2)?;
            Reference::Sinusoid {
                center,
                amplitude: vec![v[0]; n],
                omega: vec![v[1]; n],
            }
        }
    };
    let run = simulate_closed_loop(
        arm,
        &gains,
        &reference,
        &x0,
        &times,
        &ClosedLoopOptions::default(),
    )
    .map_err(robot_err)?;
    let names: Vec<String> = ["q", "qd", "th", "thd"]
        .iter()
        .flat_map(|p| (1..=n).map(move |i| format!("{p}{i}")))
        .collect();
    let z_of = |k: usize, lin: bool| -> Vec<f64> {
        let e = if lin { &run.linear_error[k] } else { &run.error[k] };
        (0..4 * n)
            .map(|j| e[j] + reference.derivatives(run.t[k], j % n)[j / n])
            .collect()
    };
    let z_model: Vec<nalgebra::DVector<f64>> = (0..run.t.len())
        .map(|k| nalgebra::DVector::from_vec(z_of(k, true)))
        .collect();
    let (follows, warning) = crate::simulate::follow_check(run.deviation, &z_model, false, "M(q)");
    let peak_u = run.u.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    let max_err_q = run
        .error
        .iter()
        .map(|e| e[..n].iter().fold(0.0f64, |m, x| m.max(x.abs())))
        .collect::<Vec<_>>();
    match o.format {
        Format::Csv => {
            let mut s = String::from("t");
            for name in &names {
                s.push_str(&format!(",{name}"));
            }
            for i in 1..=4 * n {
                s.push_str(&format!(",T{i}"));
            }
            for i in 1..=4 * n {
                s.push_str(&format!(",z{i}"));
            }
            for i in 1..=n {
                s.push_str(&format!(",u{i}"));
            }
            s.push('\n');
            for k in 0..run.t.len() {
                s.push_str(&format!("{}", run.t[k]));
                let row = run.x[k]
                    .iter()
                    .copied()
                    .chain(z_of(k, false))
                    .chain(z_of(k, true))
                    .chain(run.u[k].iter().copied());
                for v in row {
                    s.push_str(&format!(",{v}"));
                }
                s.push('\n');
            }
            Ok(s)
        }
        Format::Json => pretty(&json!({
            "robot": robot.name,
            "states": names,
            "method": run.method,
            "structure": structure_json(structure),
            "poles": poles.iter().map(|p| json!([p.re, p.im])).collect::<Vec<_>>(),
            "k": gains.a.iter().map(|a| -a).collect::<Vec<_>>(),
            "reference": match &reference {
                Reference::Setpoint(c) => json!({"setpoint": c}),
                Reference::Sinusoid { center, amplitude, omega } =>
                    json!({"center": center, "amplitude": amplitude, "omega": omega}),
            },
            "integrator": {"method": "dopri5", "rtol": 1e-8, "atol": 1e-10},
            "x0": x0,
            "t_end": t_end,
            "final_x": run.x.last(),
            "final_max_abs_q_error": max_err_q.last(),
            "max_abs_T_minus_z": run.deviation,
            "relative_T_minus_z": run.relative_deviation,
            "peak_u": peak_u,
            "follows_linear_model": follows,
            "warning": warning,
            "stats": {"steps": run.stats.steps, "rejected": run.stats.rejected, "rhs_evals": run.stats.rhs_evals},
        })),
        Format::Text => Ok(format!(
            "{} with elastic joints: closed loop u = A^-1 (v - b), v = y_d'''' - K_c (T(x) - z_d), values {}\n\
             poles {:?} per joint, k = {:?}\n\
             t_end = {t_end}, {} steps ({} rejected, {} right-hand sides)\n\
             max |q - q_d| at the end: {:.3e}\n\
             max |T(x) - z| (linear model, matrix exponential): {:.3e} ({:.3e} of the error signal's size)\n\
             peak |u| = {:.4}\n{}{}",
            robot.name,
            run.method,
            poles.iter().map(|p| (p.re, p.im)).collect::<Vec<_>>(),
            gains.a.iter().map(|a| -a).collect::<Vec<_>>(),
            run.stats.steps,
            run.stats.rejected,
            run.stats.rhs_evals,
            max_err_q.last().copied().unwrap_or(0.0),
            run.deviation,
            run.relative_deviation,
            peak_u,
            structure_text(structure),
            warning.map_or(String::new(), |w| format!("warning: {w}\n"))
        )),
        other => Err(CliError::arg(
            "--format",
            format!(
                "`{other:?}` is not available for `robot --elastic --simulate`; expected csv, json or text"
            ),
        )),
    }
}
