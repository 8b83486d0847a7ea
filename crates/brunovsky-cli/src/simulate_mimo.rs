//! `brunovsky simulate` of a multi-input system file: the MIMO feedback-linearized closed loop
//! $u = A(x)^{-1}(K T(x) - b(x))$ (brunovsky-control's [`MimoFeedbackLinearizing`]) beside its
//! linear model, with the check `max |T(x(t)) - z(t)|`.
//!
//! The outputs are `--output "h1; h2; ..."` (one per input), else the file's `output` list when
//! it has one per input, else the first found by the output search of `analyze`. They must have
//! a vector relative degree with $\sum r_i = n$; the `n` poles of `--poles` go to the chains in
//! order ($r_1$ for the chain of $h_1$, then $r_2$, ...), a complex pair within one chain.

use brunovsky_control::{Complex64, MimoFeedbackLinearizing, compare_mimo_with_linear_model};
use brunovsky_lie::{ControlAffine, MimoLinearization, RankTolerance, Verdict};
use brunovsky_sym::Expr;
use serde_json::json;

use crate::args;
use crate::error::{CliError, Result};
use crate::simulate::{
    SimulateOpts, follow_check, pole_text, poles_json, run_csv, run_inputs, stats_json,
    unstable_poles_warning,
};
use crate::util::{Format, parse_expr_for};
use crate::with_solver;

/// The outputs `simulate` linearizes a multi-input system by.
fn choose_outputs(sys: &ControlAffine, given: Option<&str>) -> Result<Vec<Expr>> {
    let m = sys.m();
    let outputs: Vec<Expr> = match given {
        Some(text) => text
            .split(';')
            .map(|t| parse_expr_for(sys, "--output", t.trim()))
            .collect::<Result<_>>()?,
        None if sys.outputs().len() == m => sys.outputs().to_vec(),
        None => {
            let bounds = vec![args::DEFAULT_INTERVAL; sys.n()];
            let region = brunovsky_lie::Region::new(bounds)?;
            let rep = brunovsky_lie::check_mimo_linearizability(sys, &region, RankTolerance::default())?;
            if rep.verdict == Verdict::NotLinearizable {
                return Err(CliError::Analysis(format!(
                    "`{}` is not input-state linearizable ({}), so no outputs with a vector relative degree summing to n exist and the feedback-linearized loop cannot be built; `brunovsky analyze` shows the conditions",
                    sys.name(),
                    rep.reasons.join("; ")
                )));
            }
            let search = brunovsky_lie::search_mimo_outputs(
                sys,
                &rep.indices,
                sys.outputs(),
                crate::analyze::MAX_OUTPUT_CANDIDATES,
            )?;
            match search.found {
                Some(found) => found,
                None => {
                    return Err(CliError::Analysis(format!(
                        "`{}` is input-state linearizable (controllability indices {:?}), but none of the {} candidate output tuples tried has them as relative degrees; give {m} outputs with --output \"h1; h2\"",
                        sys.name(),
                        rep.indices,
                        search.tried.len()
                    )));
                }
            }
        }
    };
    if outputs.len() != m {
        return Err(CliError::arg(
            "--output",
            format!(
                "{} output(s) given; `{}` has {m} inputs, so the MIMO loop needs {m} outputs separated by `;`, e.g. \"{}\"",
                outputs.len(),
                sys.name(),
                sys.states()
                    .iter()
                    .take(m)
                    .map(|s| s.name())
                    .collect::<Vec<_>>()
                    .join("; ")
            ),
        ));
    }
    Ok(outputs)
}

/// The gains of each chain from its share of the poles (in order, `r_i` each).
fn chain_gains(lin: &MimoLinearization, poles: &[Complex64]) -> Result<Vec<Vec<f64>>> {
    let mut k = Vec::with_capacity(lin.r.len());
    for (i, (&s, &ri)) in lin.chain_starts.iter().zip(&lin.r).enumerate() {
        let share = &poles[s..s + ri];
        let ki = brunovsky_control::chain_gains(share).map_err(|e| {
            CliError::arg(
                "--poles",
                format!(
                    "poles {} to {} ([{}]) go to the chain of output {} (relative degree {ri}): {e}; a complex pair must lie within one chain",
                    s + 1,
                    s + ri,
                    share.iter().map(pole_text).collect::<Vec<_>>().join(", "),
                    lin.outputs[i]
                ),
            )
        })?;
        k.push(ki.as_slice().to_vec());
    }
    Ok(k)
}

/// Runs `simulate` on a system with several inputs.
pub fn run(o: &SimulateOpts<'_>, sys: &ControlAffine) -> Result<String> {
    crate::util::require_numbers(sys, "simulation")?;
    let n = sys.n();
    let outputs = choose_outputs(sys, o.output)?;
    let (x0, poles, times) = run_inputs(o, n)?;
    let text = |hs: &[Expr]| hs.iter().map(|h| h.to_string()).collect::<Vec<_>>().join(", ");
    let vrd = brunovsky_lie::vector_relative_degree(sys, &outputs, None, RankTolerance::default())?;
    if !vrd.exists {
        return Err(CliError::Analysis(format!(
            "`{}`: the outputs ({}) have no vector relative degree: their decoupling matrix is singular everywhere (generic rank {} < {}); `brunovsky analyze {} --output \"{}\"` gives the dynamic extension",
            sys.name(),
            text(&outputs),
            vrd.decoupling_rank
                .map_or("unknown".to_string(), |r| r.to_string()),
            outputs.len(),
            o.system,
            outputs.iter().map(|h| h.to_text()).collect::<Vec<_>>().join("; ")
        )));
    }
    let order: usize = vrd.r.iter().sum();
    if order != n {
        return Err(CliError::Analysis(format!(
            "`{}`: the outputs ({}) have vector relative degree {:?}, sum {order} < n = {n}: they input-output linearize with zero dynamics of dimension {}, but `simulate` runs full-state feedback linearization, which needs sum r_i = n; `brunovsky analyze {} --output \"{}\"` gives the zero dynamics",
            sys.name(),
            text(&outputs),
            vrd.r,
            n - order,
            o.system,
            outputs.iter().map(|h| h.to_text()).collect::<Vec<_>>().join("; ")
        )));
    }
    let lin = MimoLinearization::from_vrd(sys, &vrd)?;
    let k = chain_gains(&lin, &poles)?;
    let mut ctrl = MimoFeedbackLinearizing::new(sys, &lin, &k)?;
    if let Some(w) = unstable_poles_warning(&poles) {
        eprintln!("brunovsky: warning: {w}");
    }
    let mut u0 = vec![0.0; sys.m()];
    if ctrl.control(&x0, &mut u0).is_err() {
        return Err(CliError::Analysis(format!(
            "`{}`: x0 = {x0:?} lies on the singular set of the decoupling matrix ({}; det A = {:e} there) or A, b are not finite there: u = A(x)^-1 (v - b(x)) is undefined; start off it",
            sys.name(),
            lin.singular_set.text(),
            ctrl.decoupling_det(&x0)
        )));
    }
    let cmp = with_solver!(o.solver, |s| compare_mimo_with_linear_model(
        sys, &mut ctrl, &x0, &times, &s
    ))
    .map_err(|e| {
        CliError::Analysis(format!(
            "`{}`: {e}; the loop needs the decoupling matrix A(x) nonsingular along the trajectory (singular set: {})",
            sys.name(),
            lin.singular_set.text()
        ))
    })?;
    let stop = cmp.singular_crossing.map(|(ta, tb)| {
        let x: Vec<f64> = cmp.x.last().map(|x| x.iter().copied().collect()).unwrap_or_default();
        let cause = format!(
            "the trajectory crosses the singular set of the decoupling matrix ({}) between t = {ta} and t = {tb}: det A changes sign there, so u = A(x)^-1 (v - b(x)) is unbounded on the way (g(x) u may stay finite, so the integrator could step over it); the run ends at t = {ta}, x = {x:?}",
            lin.singular_set.text()
        );
        (ta, x, cause)
    });
    if let Some((_, _, cause)) = &stop {
        eprintln!("brunovsky: warning: stopped early: {cause}");
    }
    let names: Vec<&str> = sys.states().iter().map(|s| s.name()).collect();
    let inputs: Vec<&str> = sys.inputs().iter().map(|s| s.name()).collect();
    let m = sys.m();
    Ok(match o.format {
        Format::Csv => run_csv(
            &names,
            &inputs,
            (0..cmp.t.len()).map(|j| {
                let row = cmp.x[j]
                    .iter()
                    .chain(cmp.z_of_x[j].iter())
                    .chain(cmp.z_model[j].iter());
                (cmp.t[j], row.chain(cmp.u[j].iter()).copied().collect())
            }),
        ),
        _ => {
            let last: Vec<f64> = cmp
                .x
                .last()
                .map(|x| x.iter().copied().collect())
                .unwrap_or_default();
            let peak_u: Vec<f64> = (0..m)
                .map(|i| cmp.u.iter().fold(0.0f64, |p, u| p.max(u[i].abs())))
                .collect();
            let (follows, warning) = follow_check(
                cmp.max_deviation,
                &cmp.z_model,
                stop.is_some(),
                "the decoupling matrix",
            );
            if let Some(w) = &warning {
                eprintln!("brunovsky: warning: {w}");
            }
            let gains: Vec<Vec<f64>> = (0..m).map(|i| ctrl.gains(i).to_vec()).collect();
            if o.format == Format::Json {
                let v = json!({
                    "system": sys.name(),
                    "outputs": outputs.iter().map(|h| h.to_text()).collect::<Vec<_>>(),
                    "relative_degrees": vrd.r,
                    "poles": poles_json(&poles),
                    "k": gains,
                    "integrator": o.solver.to_json(),
                    "completed": stop.is_none(),
                    "stopped_at": stop.as_ref().map(|(t, x, cause)| json!({"t": t, "x": x, "reason": cause})),
                    "t_last": cmp.t.last(),
                    "x0": x0,
                    "t_end": o.t_end,
                    "final_x": last,
                    "max_abs_T_minus_z": cmp.max_deviation,
                    "max_abs_T_minus_z_at": cmp.max_deviation_at,
                    "max_abs_T_minus_exp": cmp.max_deviation_exact,
                    "peak_u": peak_u,
                    "inputs": inputs,
                    "follows_linear_model": follows,
                    "warning": warning,
                    "stats": stats_json(&cmp.stats_plant),
                    "stats_linear_model": stats_json(&cmp.stats_model),
                });
                serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
            } else {
                let peaks: Vec<String> = inputs
                    .iter()
                    .zip(&peak_u)
                    .map(|(u, p)| format!("|{u}| {p:.4}"))
                    .collect();
                let stopped = stop.as_ref().map_or(String::new(), |(t, _, cause)| {
                    format!("stopped early at t = {t}: {cause}\n")
                });
                format!(
                    "{}: outputs ({}), vector relative degree {:?}, poles [{}], k = {:?}\n{stopped}final x = {:?}\nmax |T(x(t)) - z(t)| = {:.3e} at t = {}\npeak {}; steps {}, rejected {}, f-evals {}\nintegrator: {}\n",
                    sys.name(),
                    text(&outputs),
                    vrd.r,
                    poles.iter().map(pole_text).collect::<Vec<_>>().join(", "),
                    gains,
                    last,
                    cmp.max_deviation,
                    cmp.max_deviation_at,
                    peaks.join(", "),
                    cmp.stats_plant.steps,
                    cmp.stats_plant.rejected,
                    cmp.stats_plant.rhs_evals,
                    o.solver.to_text()
                )
            }
        }
    })
}
