//! `brunovsky simulate`: the feedback-linearized closed loop of a system file,
//! beside its linear model, with the check `max |T(x(t)) - z(t)|`.

use brunovsky_control::Complex64;
use brunovsky_control::{DynLinearizingController, compare_with_linear_model_dyn};
use brunovsky_lie::ControlAffine;
use brunovsky_sym::Expr;
use serde_json::json;

use crate::args;
use crate::error::{CliError, Result};
use crate::rmrc::SolverOpts;
use crate::util::{Format, load, parse_expr_for};
use crate::with_solver;

/// `simulate` warns when `max |T(x) - z|` exceeds this fraction of `max |z|`.
pub const FOLLOW_RTOL: f64 = 1e-3;

/// The most output points `simulate` writes.
pub const MAX_OUTPUT_POINTS: usize = 10_000_000;

/// Options of `simulate`.
pub struct SimulateOpts<'a> {
    /// The system file.
    pub system: &'a str,
    /// The linearizing output (else the file's, else the first found).
    pub output: Option<&'a str>,
    /// Initial state.
    pub x0: &'a str,
    /// Desired poles of the linear loop (real or complex-conjugate pairs).
    pub poles: &'a str,
    /// End time.
    pub t_end: f64,
    /// Output interval.
    pub dt_out: Option<f64>,
    /// Integrator.
    pub solver: SolverOpts,
    /// Output format.
    pub format: Format,
}

/// The linearizing output to use.
pub fn choose_output(sys: &ControlAffine, given: Option<&str>) -> Result<Expr> {
    if let Some(text) = given {
        return parse_expr_for(sys, "--output", text);
    }
    if let Some(h) = sys.outputs().first() {
        return Ok(h.clone());
    }
    let search = brunovsky_lie::search_linearizing_outputs(sys, 1)?;
    if let Some(c) = search.found.first() {
        return Ok(c.lambda.clone());
    }
    // say why: a system that is not input-state linearizable has no such output at all
    let bounds = vec![args::DEFAULT_INTERVAL; sys.n()];
    let region = brunovsky_lie::Region::new(bounds)?;
    let lin = brunovsky_lie::check_linearizability(sys, &region, brunovsky_lie::RankTolerance::default())?;
    Err(CliError::Analysis(
        if lin.verdict == brunovsky_lie::Verdict::NotLinearizable {
            format!(
                "`{}` is not input-state linearizable ({}), so no output with relative degree n exists and the feedback-linearized loop cannot be built; `brunovsky analyze` shows the conditions",
                sys.name(),
                lin.reasons.join("; ")
            )
        } else {
            format!(
                "`{}` is input-state linearizable, but none of the {} candidate outputs tried (the states and their simple combinations) has relative degree n; give one with --output \"h(x)\"",
                sys.name(),
                search.tried
            )
        },
    ))
}

/// Poles `re`, `re+imi`, `re-imi` or `imi` (`j` also accepted; real and imaginary parts
/// may be pi expressions), comma-separated.
pub fn poles(arg: &str, text: &str) -> Result<Vec<Complex64>> {
    if text.trim().is_empty() {
        return Err(CliError::arg(
            arg,
            "empty list; expected poles like `-1,-2` or `-1+2i,-1-2i`",
        ));
    }
    text.split(',').map(|p| pole(arg, p.trim())).collect()
}

fn pole(arg: &str, p: &str) -> Result<Complex64> {
    let Some(body) = p.strip_suffix(['i', 'j']) else {
        return Ok(Complex64::new(args::number(arg, p)?, 0.0));
    };
    // the sign that separates the real and imaginary parts: the last + or - that is
    // neither the first character nor an exponent's sign (1e-3)
    let bytes = body.as_bytes();
    let split = (1..bytes.len()).rev().find(|&k| {
        (bytes[k] == b'+' || bytes[k] == b'-') && !matches!(bytes[k - 1], b'e' | b'E' | b'*' | b'/' | b'^')
    });
    let (re, im) = match split {
        Some(k) => (args::number(arg, &body[..k])?, &body[k..]),
        None => (0.0, body),
    };
    let im = match im.trim() {
        "" | "+" => 1.0,
        "-" => -1.0,
        t => args::number(arg, t.strip_prefix('+').unwrap_or(t)).map_err(|_| {
            CliError::arg(
                arg,
                format!("`{p}` is not a pole; expected `re`, `re+imi` or `re-imi`, e.g. `-1+2i`"),
            )
        })?,
    };
    Ok(Complex64::new(re, im))
}

/// The text of a pole: `-1`, `-1+2i`.
pub(crate) fn pole_text(p: &Complex64) -> String {
    if p.im == 0.0 {
        format!("{}", p.re)
    } else {
        format!("{}{:+}i", p.re, p.im)
    }
}

/// A warning (on stderr) for poles in the closed right half plane: the linear loop
/// they place is not asymptotically stable.
pub(crate) fn unstable_poles_warning(poles: &[Complex64]) -> Option<String> {
    let bad: Vec<String> = poles.iter().filter(|p| p.re >= 0.0).map(pole_text).collect();
    (!bad.is_empty()).then(|| {
        format!(
            "pole(s) {} have real part >= 0: the linear loop z' = (A_c + B_c k) z they place is not asymptotically stable",
            bad.join(", ")
        )
    })
}

/// Why `simulate` stopped early: the trajectory reached the singular set.
/// Reruns up to a failure (each ending before the previous rerun's own failure) before the
/// trajectory is given up.
const RERUN_ATTEMPTS: u32 = 12;

struct Stop {
    t: f64,
    x: Vec<f64>,
    lead: Option<f64>,
    cause: String,
}

/// The CSV of a `simulate` run: the header `t`, the `states` by name, `T1..Tn`, `z1..zn`, then
/// `inputs`; then one line per `(t, values)` of `rows` in that column order.
pub(crate) fn run_csv(
    states: &[&str],
    inputs: &[&str],
    rows: impl Iterator<Item = (f64, Vec<f64>)>,
) -> String {
    let n = states.len();
    let mut s = String::from("t");
    for name in states {
        s.push_str(&format!(",{name}"));
    }
    for i in 1..=n {
        s.push_str(&format!(",T{i}"));
    }
    for i in 1..=n {
        s.push_str(&format!(",z{i}"));
    }
    for u in inputs {
        s.push_str(&format!(",{u}"));
    }
    s.push('\n');
    for (t, values) in rows {
        s.push_str(&format!("{t}"));
        for v in values {
            s.push_str(&format!(",{v}"));
        }
        s.push('\n');
    }
    s
}

/// The loop must follow its linear model: `max |T(x) - z| <= FOLLOW_RTOL * max(1, max |z|)`.
/// When it does not (an integrator too coarse, a start on the singular set) and the run did not
/// stop early, the warning says so instead of passing the run off, naming the `singular` set.
pub(crate) fn follow_check(
    max_deviation: f64,
    z_model: &[nalgebra::DVector<f64>],
    stopped: bool,
    singular: &str,
) -> (bool, Option<String>) {
    let z_scale = z_model.iter().fold(1.0f64, |m, z| m.max(z.amax()));
    let follows = max_deviation <= FOLLOW_RTOL * z_scale;
    let warning = (!follows && !stopped).then(|| {
        format!(
            "the closed loop does not follow its linear model: max |T(x) - z| = {max_deviation:.3e} exceeds {FOLLOW_RTOL:e} x max |z| = {:.3e}; tighten the integrator or check the start against the singular set of {singular}",
            FOLLOW_RTOL * z_scale
        )
    });
    (follows, warning)
}

/// An integration's work in JSON: `steps`, `rejected`, `rhs_evals`.
pub(crate) fn stats_json(s: &brunovsky_ode::Stats) -> serde_json::Value {
    json!({ "steps": s.steps, "rejected": s.rejected, "rhs_evals": s.rhs_evals })
}

/// `--x0` (n entries), `--poles` (n of them) and the output times of a `simulate` run.
pub(crate) fn run_inputs(o: &SimulateOpts<'_>, n: usize) -> Result<(Vec<f64>, Vec<Complex64>, Vec<f64>)> {
    let x0 = args::vector_n("--x0", o.x0, n)?;
    let poles = poles("--poles", o.poles)?;
    if poles.len() != n {
        return Err(CliError::arg(
            "--poles",
            format!("expected {n} poles (one per state), got {}", poles.len()),
        ));
    }
    Ok((x0, poles, output_times(o)?))
}

/// The output times `0, dt, ..., t_end` of `--t-end` and `--dt-out` (default `t_end/1000`).
pub(crate) fn output_times(o: &SimulateOpts<'_>) -> Result<Vec<f64>> {
    if !(o.t_end.is_finite() && o.t_end > 0.0) {
        return Err(CliError::arg(
            "--t-end",
            format!("{} is invalid: expected a finite time > 0", o.t_end),
        ));
    }
    let dt = o.dt_out.unwrap_or(o.t_end / 1000.0);
    if !(dt.is_finite() && dt > 0.0 && dt <= o.t_end) {
        return Err(CliError::arg(
            "--dt-out",
            format!("{dt} is invalid: expected 0 < dt-out <= t-end"),
        ));
    }
    let steps = (o.t_end / dt).round().max(1.0);
    if steps > MAX_OUTPUT_POINTS as f64 {
        return Err(CliError::arg(
            "--dt-out",
            format!(
                "{dt} gives {steps:e} output points over {} s; at most {MAX_OUTPUT_POINTS} are allowed",
                o.t_end
            ),
        ));
    }
    let steps = steps as usize;
    // the decimals meant: t_end = 7.8 in 78 steps gives 0.1, 0.2, ..., not 0.30000000000000004
    Ok(brunovsky_ode::decimal_linspace(0.0, o.t_end, steps + 1))
}

/// The closed loop of `sys` (any number of states `n`, on the run-time path of
/// brunovsky-ode and brunovsky-control) beside its linear model.
fn run_loop(o: &SimulateOpts<'_>, sys: &ControlAffine, h: &Expr) -> Result<String> {
    let n = sys.n();
    let (x0, poles, times) = run_inputs(o, n)?;
    let lin = brunovsky_lie::FeedbackLinearization::new(sys, h)?;
    let k = brunovsky_control::chain_gains(&poles)?;
    let ctrl = DynLinearizingController::new(&lin, k.as_slice())?;
    if let Some(w) = unstable_poles_warning(&poles) {
        eprintln!("brunovsky: warning: {w}");
    }
    let first = with_solver!(o.solver, |s| compare_with_linear_model_dyn(
        sys, &ctrl, None, &x0, &times, &s
    ));
    // A run that reaches the singular set of beta (L_g L_f^(n-1) h = 0) cannot go on: the
    // control grows without bound and the step size collapses. Keep the trajectory up to
    // the failure and say where it stopped and why.
    let (cmp, stop) = match first {
        Ok(c) => (c, None),
        Err(e) => {
            use brunovsky_control::ControlError as C;
            use brunovsky_ode::OdeError as O;
            // The rerun up to the failure: its own last step is shortened to land on its end
            // time, so near a finite escape it may itself fail a few ulps earlier. Then it ends
            // before its own failure, backing off twice as far each time; the trajectory ends
            // at `t_stop`, the last time the integration reached.
            let fail_time = |e: &brunovsky_control::ControlError| match e {
                C::Ode(O::StepSizeTooSmall { t, .. } | O::NonFinite { t } | O::MaxSteps { t, .. }) => {
                    Some(*t)
                }
                C::NonFiniteSimulation { t, .. } => Some(*t),
                _ => None,
            };
            let Some(t_fail) = fail_time(&e) else {
                return Err(e.into());
            };
            let mut t_stop = t_fail;
            let mut rerun = None;
            for attempt in 0..RERUN_ATTEMPTS {
                let mut kept: Vec<f64> = times.iter().copied().filter(|&s| s < t_stop).collect();
                if kept.last().is_some_and(|&l| l < t_stop) && t_stop > times[0] {
                    kept.push(t_stop);
                }
                if kept.len() < 2 {
                    break;
                }
                match with_solver!(o.solver, |s| compare_with_linear_model_dyn(
                    sys, &ctrl, None, &x0, &kept, &s
                )) {
                    Ok(c) => {
                        rerun = Some(c);
                        break;
                    }
                    Err(e2) => match fail_time(&e2) {
                        Some(t2) if t2 < t_stop => {
                            let gap = (t_stop - t2).max(f64::EPSILON * t2.abs());
                            t_stop = t2 - gap * f64::from(1u32 << attempt);
                        }
                        _ => break,
                    },
                }
            }
            let x_stop: Vec<f64> = match &rerun {
                Some(c) => {
                    c.x.last()
                        .map(|x| x.iter().copied().collect())
                        .unwrap_or_default()
                }
                None => x0.clone(),
            };
            let b = crate::analyze::bindings_at(sys, &x_stop, "--x0")?;
            let lead = lin.lg_lf.eval(&b).ok().filter(|v| v.is_finite());
            let lead0 = crate::analyze::bindings_at(sys, &x0, "--x0")
                .ok()
                .and_then(|b0| lin.lg_lf.eval(&b0).ok());
            let near = match (lead, lead0) {
                (Some(l), Some(l0)) => l.abs() <= 1e-3 * l0.abs().max(f64::MIN_POSITIVE),
                (None, _) => true,
                _ => false,
            };
            let cause = if near {
                format!(
                    "the trajectory reached the singular set of beta = 1/(L_g L_f^(n-1) h), L_g L_f^(n-1) h = {} = {} at x = {:?}, t = {t_stop}: the control grows without bound there ({e})",
                    lin.lg_lf,
                    lead.map_or("not finite".to_string(), |l| format!("{l:e}")),
                    x_stop
                )
            } else {
                format!("the integration failed at t = {t_stop}, x = {x_stop:?}: {e}")
            };
            match rerun {
                Some(c) => (
                    c,
                    Some(Stop {
                        t: t_stop,
                        x: x_stop,
                        lead,
                        cause,
                    }),
                ),
                None => return Err(CliError::Analysis(format!("`{}`: {cause}", sys.name()))),
            }
        }
    };
    // A crossing of L_g L_f^(n-1) h = 0 between output times where g(x) u stays finite: the
    // integrator may step over it, the control does not exist there.
    let stop = match (stop, cmp.singular_crossing) {
        (None, Some((ta, tb))) => {
            let x_stop: Vec<f64> = cmp
                .x
                .last()
                .map(|x| x.iter().copied().collect())
                .unwrap_or_default();
            let b = crate::analyze::bindings_at(sys, &x_stop, "--x0")?;
            let lead = lin.lg_lf.eval(&b).ok().filter(|v| v.is_finite());
            let cause = format!(
                "the trajectory crosses the singular set of beta = 1/(L_g L_f^(n-1) h), L_g L_f^(n-1) h = {} = 0, between t = {ta} and t = {tb}: it changes sign there, so the control is unbounded on the way (g(x) u may stay finite, so the integrator could step over it); the run ends at t = {ta}, x = {x_stop:?}",
                lin.lg_lf
            );
            Some(Stop {
                t: ta,
                x: x_stop,
                lead,
                cause,
            })
        }
        (s, _) => s,
    };
    if let Some(st) = &stop {
        eprintln!("brunovsky: warning: stopped early: {}", st.cause);
    }
    let names: Vec<&str> = sys.states().iter().map(|s| s.name()).collect();
    Ok(match o.format {
        Format::Csv => run_csv(
            &names,
            &["u"],
            (0..cmp.t.len()).map(|k| {
                let row = cmp.x[k]
                    .iter()
                    .chain(cmp.z_of_x[k].iter())
                    .chain(cmp.z_model[k].iter());
                (cmp.t[k], row.copied().chain([cmp.u[k]]).collect())
            }),
        ),
        _ => {
            let last = cmp
                .x
                .last()
                .map(|x| x.iter().copied().collect::<Vec<_>>())
                .unwrap_or_default();
            let peak_u = cmp.u.iter().fold(0.0f64, |m, u| m.max(u.abs()));
            let (follows, warning) = follow_check(cmp.max_deviation, &cmp.z_model, stop.is_some(), "beta");
            let v = json!({
                "system": sys.name(),
                "output": h.to_text(),
                "poles": poles_json(&poles),
                "k": ctrl.gains().iter().copied().collect::<Vec<_>>(),
                "integrator": o.solver.to_json(),
                "completed": stop.is_none(),
                "stopped_at": stop.as_ref().map(|st| json!({"t": st.t, "x": st.x, "leading_coefficient": st.lead, "reason": st.cause})),
                "t_last": cmp.t.last(),
                "x0": x0,
                "t_end": o.t_end,
                "final_x": last,
                "max_abs_T_minus_z": cmp.max_deviation,
                "max_abs_T_minus_z_at": cmp.max_deviation_at,
                "max_abs_T_minus_exp": cmp.max_deviation_exact,
                "peak_u": peak_u,
                "follows_linear_model": follows,
                "warning": warning,
                "stats": stats_json(&cmp.stats_plant),
                "stats_linear_model": stats_json(&cmp.stats_model),
            });
            if let Some(w) = &warning {
                eprintln!("brunovsky: warning: {w}");
            }
            if o.format == Format::Json {
                serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
            } else {
                let stopped = stop.as_ref().map_or(String::new(), |st| {
                    format!("stopped early at t = {}: {}\n", st.t, st.cause)
                });
                format!(
                    "{}: output {}, poles [{}], k = {:?}\n{stopped}final x = {:?}\nmax |T(x(t)) - z(t)| = {:.3e} at t = {}\npeak |u| = {:.4}; steps {}, rejected {}, f-evals {}\nintegrator: {}\n",
                    sys.name(),
                    h,
                    poles.iter().map(pole_text).collect::<Vec<_>>().join(", "),
                    ctrl.gains().iter().copied().collect::<Vec<_>>(),
                    last,
                    cmp.max_deviation,
                    cmp.max_deviation_at,
                    peak_u,
                    cmp.stats_plant.steps,
                    cmp.stats_plant.rejected,
                    cmp.stats_plant.rhs_evals,
                    o.solver.to_text()
                )
            }
        }
    })
}

/// Poles in JSON: numbers when real, `"re+imi"` strings when complex.
pub(crate) fn poles_json(poles: &[Complex64]) -> serde_json::Value {
    serde_json::Value::Array(
        poles
            .iter()
            .map(|p| {
                if p.im == 0.0 {
                    json!(p.re)
                } else {
                    json!(pole_text(p))
                }
            })
            .collect(),
    )
}

/// Runs `simulate`.
pub fn run(o: &SimulateOpts<'_>) -> Result<String> {
    let sys = load(o.system)?;
    if sys.m() != 1 {
        return crate::simulate_mimo::run(o, &sys);
    }
    crate::util::require_numbers(&sys, "simulation")?;
    let h = choose_output(&sys, o.output)?;
    // an output with r < n: input-output linearization, which `simulate` does not run;
    // say what that output gives instead of failing inside the tuple
    if let Ok(rd) = brunovsky_lie::relative_degree(&sys, &h, None, brunovsky_lie::RankTolerance::default())
        && rd.r < sys.n()
    {
        let centre = vec![0.0; sys.n()];
        let zd = brunovsky_lie::ZeroDynamics::new(&sys, &h, &centre, &Default::default());
        let (xi, zd_text) = match &zd {
            Ok(z) => (
                z.xi.iter().map(|e| e.to_string()).collect::<Vec<_>>().join(", "),
                match &z.zero_dynamics {
                    Some(q) => q
                        .iter()
                        .zip(&z.eta_symbols)
                        .map(|(q, e)| format!("{e}' = {q}"))
                        .collect::<Vec<_>>()
                        .join(", "),
                    None => z
                        .zero_dynamics_x
                        .iter()
                        .zip(&z.eta_states)
                        .map(|(q, e)| format!("{e}' = {q} (on xi = 0)"))
                        .collect::<Vec<_>>()
                        .join(", "),
                },
            ),
            Err(e) => (String::new(), format!("not formed ({e})")),
        };
        return Err(CliError::Analysis(format!(
            "`{}`: output {h} has relative degree r = {} < n = {}: it input-output linearizes (partial T = ({xi}), zero dynamics {zd_text}) but `simulate` runs full-state feedback linearization, which needs r = n; `brunovsky analyze {} --output \"{h}\"` gives the zero dynamics and their verdict",
            sys.name(),
            rd.r,
            sys.n(),
            o.system
        )));
    }
    run_loop(o, &sys, &h)
}
