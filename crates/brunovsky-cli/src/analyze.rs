//! `brunovsky analyze`: the whole feedback-linearization analysis of a system file.

use std::collections::HashMap;

use brunovsky_lie::{ControlAffine, Derivation, FailReason, Region, Verdict};
use brunovsky_sym::{Expr, Symbol};
use serde_json::{Value, json};

use crate::args;
use crate::error::{CliError, Result};
use crate::util::{Format, expr_json, exprs_json, load, parse_expr_for};

/// Options of `analyze` (see `brunovsky analyze --help`).
pub struct AnalyzeOpts<'a> {
    /// The system file.
    pub system: &'a str,
    /// A candidate linearizing output.
    pub output: Option<&'a str>,
    /// The region box.
    pub region_box: Option<&'a str>,
    /// Random sample points.
    pub samples: usize,
    /// Seed of the random points.
    pub seed: u64,
    /// A state at which to evaluate `M`, `T`, `alpha`, `beta`.
    pub at: Option<&'a str>,
    /// Output format.
    pub format: Format,
}

/// The most random sample points `--samples` may ask for.
pub const MAX_SAMPLES: usize = 100_000;

/// The region of `--box`, `--samples`, `--seed`.
pub fn region_for(
    sys: &ControlAffine,
    region_box: Option<&str>,
    samples: usize,
    seed: u64,
) -> Result<Region> {
    if samples > MAX_SAMPLES {
        return Err(CliError::arg(
            "--samples",
            format!("{samples} is too many: at most {MAX_SAMPLES}"),
        ));
    }
    let bounds = args::state_box("--box", region_box, &sys.states)?;
    Ok(Region::new(bounds)?.with_random(samples, seed))
}

/// Values of the states (from `--at`) and of every bound parameter.
pub fn bindings_at(sys: &ControlAffine, x: &[f64], what: &str) -> Result<HashMap<Symbol, f64>> {
    let mut b: HashMap<Symbol, f64> = sys.states.iter().cloned().zip(x.iter().copied()).collect();
    for (p, v) in &sys.params {
        match v {
            Some(v) => {
                b.insert(p.clone(), *v);
            }
            None => {
                return Err(CliError::arg(
                    what,
                    format!("parameter `{p}` has no value in the system file; numeric values need one"),
                ));
            }
        }
    }
    Ok(b)
}

fn eval(e: &Expr, b: &HashMap<Symbol, f64>, what: &str) -> Result<f64> {
    e.eval(b)
        .map_err(|err| CliError::Analysis(format!("{what} cannot be evaluated at the given state: {err}")))
}

fn reason_text(r: &FailReason) -> String {
    match r {
        FailReason::RankDeficient { rank } => format!("rank M = {rank} < n"),
        FailReason::NotInvolutive { rank, augmented } => {
            format!("not involutive: rank {rank} rises to {augmented} with the brackets")
        }
        FailReason::SingularDistribution { rank } => format!("the distribution is singular (rank {rank})"),
        FailReason::Undefined => {
            "a matrix entry is not finite there (a pole or a domain error of the system)".into()
        }
    }
}

fn verdict_text(v: Verdict) -> &'static str {
    match v {
        Verdict::Linearizable => "linearizable",
        Verdict::LinearizableAwayFromSingularSet => "linearizable away from the singular set",
        Verdict::NotLinearizable => "not linearizable",
    }
}

/// Runs `analyze` and returns the text to print.
pub fn run(o: &AnalyzeOpts<'_>) -> Result<String> {
    let sys = load(o.system)?;
    if sys.m() != 1 {
        return analyze_mimo(&sys, o);
    }
    let region = region_for(&sys, o.region_box, o.samples, o.seed)?;
    let output = match o.output {
        Some(text) => Some(parse_expr_for(&sys, "--output", text)?),
        None => sys.outputs.first().cloned(),
    };
    let d = Derivation::run(&sys, output.as_ref(), &region)?;
    let at = match o.at {
        Some(text) => Some(values_at(&d, &region, &args::vector_n("--at", text, sys.n())?)?),
        None => None,
    };
    Ok(match o.format {
        Format::Text | Format::Markdown => {
            let mut s = if o.format == Format::Markdown {
                format!("# Analysis of {}\n\n```text\n{}```\n", sys.name, d.to_text())
            } else {
                d.to_text()
            };
            if let Some(at) = &at {
                s.push_str(&values_text(at));
            }
            s
        }
        Format::Latex => d.to_latex(),
        Format::Json => {
            let mut v = json_of(&d);
            if let Some(at) = at {
                v["at"] = at;
            }
            serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
        }
        Format::Csv => {
            return Err(CliError::arg(
                "--format",
                "analyze writes text, json, latex or markdown; not csv",
            ));
        }
    })
}

/// The `--at` values for a person.
fn values_text(at: &Value) -> String {
    let list = |v: &Value| match v.as_array() {
        Some(xs) => xs.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(", "),
        None => v.to_string(),
    };
    let mut s = format!("\n-- at x = ({})\nM =\n", list(&at["x"]));
    for row in at["M"].as_array().into_iter().flatten() {
        s.push_str(&format!("  [{}]\n", list(row)));
    }
    s.push_str(&format!(
        "T = ({})\nalpha = {}\nbeta = {}\n",
        list(&at["T"]),
        at["alpha"],
        at["beta"]
    ));
    if let Some(w) = at["warning"].as_str() {
        s.push_str(&format!("warning: {w}\n"));
    }
    s
}

/// `M`, `T`, `alpha`, `beta` at a state, as numbers.
/// `--at` warns when `|L_g L_f^(n-1) h(x)|` is below this fraction of its largest
/// value on the region's sample: `beta = 1/L_g L_f^(n-1) h` is then huge and the
/// state is (numerically) on the singular set.
pub const NEAR_SINGULAR_RTOL: f64 = 1e-8;

fn values_at(d: &Derivation, region: &Region, x: &[f64]) -> Result<Value> {
    let b = bindings_at(&d.system, x, "--at")?;
    let m: Vec<Vec<f64>> = d
        .linearizability
        .controllability
        .matrix
        .iter()
        .map(|row| row.iter().map(|e| eval(e, &b, "M")).collect::<Result<Vec<_>>>())
        .collect::<Result<_>>()?;
    let mut v = json!({ "x": x, "M": m });
    if let Some(t) = &d.tuple {
        let tv: Vec<f64> = t.t.iter().map(|e| eval(e, &b, "T")).collect::<Result<_>>()?;
        v["T"] = json!(tv);
        v["alpha"] = json!(eval(&t.alpha, &b, "alpha")?);
        v["beta"] = json!(eval(&t.beta, &b, "beta")?);
        let lead = eval(&t.lg_lf, &b, "L_g L_f^(n-1) h")?;
        let scale = region
            .points()
            .iter()
            .filter_map(|p| {
                bindings_at(&d.system, p, "--at")
                    .ok()
                    .and_then(|bp| t.lg_lf.eval(&bp).ok())
            })
            .filter(|v| v.is_finite())
            .fold(lead.abs(), |m, v| m.max(v.abs()));
        let near = lead.abs() <= NEAR_SINGULAR_RTOL * scale;
        v["leading_coefficient"] = json!(lead);
        v["near_singular_set"] = json!(near);
        if near {
            v["warning"] = json!(format!(
                "L_g L_f^(n-1) h = {lead:e} here, at most {NEAR_SINGULAR_RTOL:e} of its largest value {scale:e} on the region: the state is on the singular set and alpha, beta are not meaningful"
            ));
        }
    } else {
        v["T"] = Value::Null;
        v["alpha"] = Value::Null;
        v["beta"] = Value::Null;
    }
    Ok(v)
}

/// The JSON form of an interval certificate on the region's box: `method` is `certified`
/// when $s \ne 0$ is proved on the whole box, else the enclosure of $\{s = 0\}$ and the poles.
pub fn certificate_json(c: &brunovsky_lie::BoxCertificate) -> Value {
    json!({
        "of": c.expr.to_text(),
        "nonzero": c.nonzero,
        "method": "certified",
        "boxes_examined": c.boxes_examined,
        "enclosure_count": c.enclosure_count,
        "verified_zero_count": c.verified_zero_count,
        "undefined_count": c.undefined_count,
        "width": c.width,
        "complete": c.complete,
        "enclosure": c.enclosure.iter().map(|b| json!({
            "bounds": b.bounds, "width": b.width, "continuous": b.continuous, "zero_verified": b.zero_verified,
        })).collect::<Vec<_>>(),
    })
}

/// Node counts of the derived quantities (distinct DAG nodes).
fn sizes_json(z: &brunovsky_lie::DerivationSizes) -> Value {
    json!({"ad_last": z.ad_last, "Lf_n_h": z.lf_n, "T": z.t, "alpha": z.alpha, "beta": z.beta})
}

/// The JSON form of a derivation (expressions as parseable strings; `null` for one whose text
/// would exceed `util::JSON_EXPR_CHARS`, with `sizes` and the let-bound `tuple_let` beside).
pub fn json_of(d: &Derivation) -> Value {
    let lin = &d.linearizability;
    let c = &lin.controllability;
    let inv = &lin.involutivity;
    let failures: Vec<Value> = lin
        .failing_points
        .iter()
        .map(|p| json!({ "x": p.x, "reason": reason_text(&p.reason) }))
        .collect();
    let t = d.tuple.as_ref();
    let mut v = json!({
        "system": d.system.name,
        "states": d.system.states.iter().map(|s| s.name()).collect::<Vec<_>>(),
        "f": exprs_json(&d.system.f),
        "g": exprs_json(&d.system.g[0]),
        "ad": d.ad.iter().map(|v| exprs_json(v)).collect::<Vec<_>>(),
        "M": c.matrix.iter().map(|r| exprs_json(r)).collect::<Vec<_>>(),
        "det_M": c.det.as_ref().map(expr_json),
        "controllability_rank": c.region.generic_rank,
        "controllability_method": c.method.to_string(),
        "involutive": inv.involutive,
        "involutivity_method": inv.method.to_string(),
        "brackets": inv.brackets.iter().map(|b| json!({"i": b.i, "j": b.j, "field": exprs_json(&b.field)})).collect::<Vec<_>>(),
        "verdict": verdict_text(lin.verdict),
        "linearizable": lin.verdict != Verdict::NotLinearizable,
        "method": lin.method.to_string(),
        "sample_points": lin.points,
        "reasons": lin.reasons,
        "failures": failures,
        "singular_set_excluded": lin.singular_set_excluded,
        "singular_set_found": lin.singular_set_found,
        "singular_points": lin
            .det_scan
            .iter()
            .chain(lin.distribution_scan.iter())
            .flat_map(|scan| scan.located.iter().map(move |z| json!({
                "x": z.x, "of": scan.expr.to_text(), "pole": z.pole, "width": z.width,
            })))
            .collect::<Vec<_>>(),
        "outputs_found": d.search.found.iter().map(|c| c.lambda.to_text()).collect::<Vec<_>>(),
        "output": d.output.as_ref().map(|e| e.to_text()),
        "relative_degree": d.relative_degree.as_ref().map(|r| r.r),
        "relative_degree_undefined_at": d.relative_degree.as_ref().map(|r| r.undefined_at.clone()),
        "T": t.map(|t| exprs_json(&t.t)),
        "alpha": t.map(|t| expr_json(&t.alpha)),
        "alpha_expanded": t.and_then(|t| t.alpha.expand_within(brunovsky_lie::derivation::EXPANDED_ALPHA_BUDGET)).map(|e| e.to_text()),
        "beta": t.map(|t| expr_json(&t.beta)),
        "Tinv": t.and_then(|t| t.inverse.as_ref()).map(|inv| exprs_json(&inv.x)),
        "Tinv_z": t.and_then(|t| t.inverse.as_ref()).map(|inv| inv.z.iter().map(|s| s.name()).collect::<Vec<_>>()),
        "normal_form_holds": d.normal_form.as_ref().map(|n| n.holds),
        "round_trip_holds": d.round_trip.as_ref().map(|r| r.holds),
        "sizes": sizes_json(&d.sizes()),
        "tuple_let": t.map(|t| {
            let mut q: Vec<Expr> = t.t.clone();
            q.extend([t.alpha.clone(), t.beta.clone()]);
            let form = brunovsky_sym::let_bind(&q, brunovsky_sym::LetOptions::default().prefix("w"));
            let n = t.t.len();
            json!({
                "bindings": form.bindings.iter().map(|(s, e)| json!([s.name(), e.to_text()])).collect::<Vec<_>>(),
                "T": form.results[..n].iter().map(|e| e.to_text()).collect::<Vec<_>>(),
                "alpha": form.results[n].to_text(),
                "beta": form.results[n + 1].to_text(),
            })
        }),
    });
    // how each verdict was reached (exact | randomized | certified | sampled) and the
    // interval certificates on the box (added outside the json! above: its recursion limit)
    let cert = |sc: Option<&brunovsky_lie::SingularSetScan>| {
        sc.and_then(|sc| sc.certificate.as_ref()).map(certificate_json)
    };
    v["method_label"] = json!(lin.method.label());
    v["singular_set_certificate"] = json!(cert(lin.det_scan.as_ref()));
    v["distribution_certificate"] = json!(cert(lin.distribution_scan.as_ref()));
    v["relative_degree_certificate"] = json!(cert(
        d.relative_degree.as_ref().and_then(|r| r.leading_scan.as_ref())
    ));
    v
}

/// `analyze` of a multi-input system: the controllability matrix and, for the
/// file's outputs, the vector relative degree and the decoupling matrix.
fn analyze_mimo(sys: &ControlAffine, o: &AnalyzeOpts<'_>) -> Result<String> {
    let region = region_for(sys, o.region_box, o.samples, o.seed)?;
    let tol = brunovsky_lie::RankTolerance::default();
    let c = brunovsky_lie::controllability(sys, &region, tol)?;
    let mut outputs = sys.outputs.clone();
    if let Some(text) = o.output {
        outputs = text
            .split(';')
            .map(|t| parse_expr_for(sys, "--output", t))
            .collect::<Result<_>>()?;
    }
    let vrd = if outputs.is_empty() {
        None
    } else {
        Some(brunovsky_lie::vector_relative_degree(
            sys,
            &outputs,
            Some(&region),
            tol,
        )?)
    };
    let v = json!({
        "system": sys.name,
        "inputs": sys.m(),
        "controllability_rank": c.region.generic_rank,
        "controllability_method": c.method.to_string(),
        "outputs": exprs_json(&outputs),
        "vector_relative_degree": vrd.as_ref().map(|v| v.r.clone()),
        "decoupling_matrix": vrd.as_ref().map(|v| v.decoupling.iter().map(|r| exprs_json(r)).collect::<Vec<_>>()),
        "decoupling_det": vrd.as_ref().and_then(|v| v.det.as_ref().map(|e| e.to_text())),
        "decoupling_det_certificate": decoupling_certificate(sys, vrd.as_ref(), &region).map(|c| certificate_json(&c)),
        "note": "full-state feedback linearization with one input only; for several inputs brunovsky reports the controllability rank and the vector relative degree of the outputs",
    });
    Ok(match o.format {
        Format::Json => serde_json::to_string_pretty(&v).unwrap_or_default() + "\n",
        _ => {
            let mut s = format!("system: {} ({} inputs)\n", sys.name, sys.m());
            s.push_str(&format!(
                "controllability rank: {} ({})\n",
                c.region.generic_rank, c.method
            ));
            if let Some(c) = decoupling_certificate(sys, vrd.as_ref(), &region) {
                s.push_str(&format!("{}\n", c.summary("the decoupling determinant")));
            }
            if let Some(vrd) = &vrd {
                s.push_str(&format!("vector relative degree: {:?}\n", vrd.r));
                s.push_str("decoupling matrix:\n");
                for row in &vrd.decoupling {
                    s.push_str(&format!(
                        "  [{}]\n",
                        row.iter().map(|e| e.to_text()).collect::<Vec<_>>().join(", ")
                    ));
                }
            } else {
                s.push_str(
                    "no outputs given (use --output \"h1;h2\" or a list `output = [...]` in the file)\n",
                );
            }
            s
        }
    })
}

/// The interval certificate of the decoupling determinant on the region's box (`None` when
/// there is no determinant, it is free of the states, or a parameter has no value).
fn decoupling_certificate(
    sys: &ControlAffine,
    vrd: Option<&brunovsky_lie::VectorRelativeDegree>,
    region: &Region,
) -> Option<brunovsky_lie::BoxCertificate> {
    let det = vrd?.det.as_ref()?;
    if sys.states.iter().all(|x| !det.depends_on(x)) {
        return None;
    }
    let params: std::collections::BTreeMap<Symbol, f64> = sys
        .params
        .iter()
        .map(|(p, v)| v.map(|v| (p.clone(), v)))
        .collect::<Option<_>>()?;
    brunovsky_lie::certify_nonzero(det, &sys.states, &params, &region.bounds, &Default::default()).ok()
}
