//! `brunovsky analyze`: the whole feedback-linearization analysis of a system file.

use std::collections::HashMap;

use brunovsky_control::Stability;
use brunovsky_lie::{ControlAffine, Derivation, FailReason, Region, Verdict, ZeroDynamics};
use brunovsky_sym::{Expr, Symbol};
use serde_json::{Value, json};

use crate::args;
use crate::error::{CliError, Result};
use crate::util::{Format, expr_json, exprs_json, load_file, parse_expr_for};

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

/// The region of `--box`, `--samples`, `--seed`, over the base box `base` (a system
/// file's `[region]`, one entry per state; `&[]` for none): states not in `--box` take
/// their `base` interval, else `args::DEFAULT_INTERVAL`.
pub fn region_for(
    sys: &ControlAffine,
    base: &[Option<(f64, f64)>],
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
    let bounds = args::state_box_over("--box", region_box, sys.states(), base)?;
    Ok(Region::new(bounds)?.with_random(samples, seed))
}

/// Values of the states (from `--at`) and of every bound parameter.
pub fn bindings_at(sys: &ControlAffine, x: &[f64], what: &str) -> Result<HashMap<Symbol, f64>> {
    let mut b: HashMap<Symbol, f64> = sys.states().iter().cloned().zip(x.iter().copied()).collect();
    for (p, v) in sys.params() {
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
    let file = load_file(o.system)?;
    let sys = file.system;
    if sys.m() != 1 {
        return analyze_mimo(&sys, &file.region, o);
    }
    let region = region_for(&sys, &file.region, o.region_box, o.samples, o.seed)?;
    let output = match o.output {
        Some(text) => Some(parse_expr_for(&sys, "--output", text)?),
        None => sys.outputs().first().cloned(),
    };
    let d = Derivation::run(&sys, output.as_ref(), &region)?;
    let io = io_part(&d, &region);
    let at = match o.at {
        Some(text) => Some(values_at(
            &d,
            io.as_ref(),
            &region,
            &args::vector_n("--at", text, sys.n())?,
        )?),
        None => None,
    };
    Ok(match o.format {
        Format::Text | Format::Markdown => {
            let mut body = d.to_text();
            body.push_str(&search_text(&d));
            if let Some(io) = &io {
                body.push_str(&io.text());
            }
            let mut s = if o.format == Format::Markdown {
                format!("# Analysis of {}\n\n```text\n{}```\n", sys.name(), body)
            } else {
                body
            };
            if let Some(at) = &at {
                s.push_str(&values_text(at));
            }
            s
        }
        Format::Latex => d.to_latex(),
        Format::Json => {
            let mut v = json_of(&d);
            if let Some(io) = &io {
                io.fill_json(&mut v);
            }
            if d.output.is_none() {
                v["note"] = json!(no_output_note(&d));
            }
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
    if let Some(r) = at["rank_M"].as_u64() {
        s.push_str(&format!("rank M = {r} of {}\n", at["n"]));
    }
    let t_name = if at["T_partial"] == true {
        "T (partial, r < n)"
    } else {
        "T"
    };
    s.push_str(&format!(
        "{t_name} = ({})\nalpha = {}\nbeta = {}\n",
        list(&at["T"]),
        at["alpha"],
        at["beta"]
    ));
    for why in at["undefined"].as_object().into_iter().flat_map(|o| o.values()) {
        s.push_str(&format!("undefined: {}\n", why.as_str().unwrap_or_default()));
    }
    if let Some(w) = at["warning"].as_str() {
        s.push_str(&format!("warning: {w}\n"));
    }
    s
}

/// `--at` warns when `|L_g L_f^(r-1) h(x)|` is below this fraction of its largest
/// value on the region's sample: `beta = 1/L_g L_f^(r-1) h` is then huge and the
/// state is (numerically) on the singular set.
pub const NEAR_SINGULAR_RTOL: f64 = 1e-8;

/// One value at a point: the number, or `null` and why it is not defined there
/// (an evaluation error such as a division by zero, or a non-finite result).
fn value_at(e: &Expr, b: &HashMap<Symbol, f64>) -> std::result::Result<f64, String> {
    match e.eval(b) {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) => Err(format!("its value is {v}")),
        Err(err) => Err(err.to_string()),
    }
}

/// Values of `es` (`null` where undefined); the undefined ones are added to `undefined`
/// under `name[i]`.
fn values_json(
    es: &[Expr],
    b: &HashMap<Symbol, f64>,
    name: &str,
    undefined: &mut serde_json::Map<String, Value>,
) -> Value {
    Value::Array(
        es.iter()
            .enumerate()
            .map(|(i, e)| match value_at(e, b) {
                Ok(v) => json!(v),
                Err(why) => {
                    undefined.insert(
                        format!("{name}[{i}]"),
                        json!(format!("{name}[{i}] = {e} is not defined here: {why}")),
                    );
                    Value::Null
                }
            })
            .collect(),
    )
}

/// The numeric rank of a matrix of JSON values (`None` when an entry is `null`).
fn rank_of(rows: &[Value]) -> Option<usize> {
    let m: Option<Vec<Vec<f64>>> = rows
        .iter()
        .map(|r| r.as_array().and_then(|r| r.iter().map(Value::as_f64).collect()))
        .collect();
    brunovsky_lie::numeric_rank(&m?, brunovsky_lie::RankTolerance::default())
        .ok()
        .map(|i| i.rank)
}

/// `M`, its rank, `T`, `alpha`, `beta` at a state: every quantity that is defined
/// there is given; the others are `null` with the reason under `undefined` (e.g. on
/// the singular set `L_g L_f^(r-1) h(x) = 0`, `alpha` and `beta` divide by zero).
/// For `r < n` the `T` is the partial one, `(h, ..., L_f^(r-1) h)`, and `alpha`,
/// `beta` those of input-output linearization.
fn values_at(d: &Derivation, io: Option<&IoPart>, region: &Region, x: &[f64]) -> Result<Value> {
    let b = bindings_at(&d.system, x, "--at")?;
    let mut undefined = serde_json::Map::new();
    let c = &d.linearizability.controllability;
    let m: Vec<Value> = c
        .matrix
        .iter()
        .enumerate()
        .map(|(i, row)| values_json(row, &b, &format!("M[{i}]"), &mut undefined))
        .collect();
    let rank = rank_of(&m);
    let mut v = json!({ "x": x, "M": m, "rank_M": rank, "n": d.system.n() });
    // (T, alpha, beta, leading coefficient, its name)
    let parts: Option<(&[Expr], &Expr, &Expr, &Expr, &str)> = match (&d.tuple, io.and_then(|p| p.zd.as_ref()))
    {
        (Some(t), _) => Some((&t.t, &t.alpha, &t.beta, &t.lg_lf, "L_g L_f^(n-1) h")),
        (None, Some(zd)) => Some((
            &zd.xi,
            &zd.alpha,
            &zd.beta,
            &zd.relative_degree.leading,
            "L_g L_f^(r-1) h",
        )),
        _ => None,
    };
    let Some((t, alpha, beta, lead_e, lead_name)) = parts else {
        v["T"] = Value::Null;
        v["alpha"] = Value::Null;
        v["beta"] = Value::Null;
        v["undefined"] = Value::Object(undefined);
        return Ok(v);
    };
    v["T"] = values_json(t, &b, "T", &mut undefined);
    if d.tuple.is_none() {
        v["T_partial"] = json!(true);
    }
    match value_at(lead_e, &b) {
        Ok(lead) if lead != 0.0 => {
            for (name, e) in [("alpha", alpha), ("beta", beta)] {
                v[name] = match value_at(e, &b) {
                    Ok(val) => json!(val),
                    Err(why) => {
                        undefined.insert(name.into(), json!(format!("{name} is not defined here: {why}")));
                        Value::Null
                    }
                };
            }
            let scale = region
                .points()
                .iter()
                .filter_map(|p| {
                    bindings_at(&d.system, p, "--at")
                        .ok()
                        .and_then(|bp| lead_e.eval(&bp).ok())
                })
                .filter(|v| v.is_finite())
                .fold(lead.abs(), |m, v| m.max(v.abs()));
            let near = lead.abs() <= NEAR_SINGULAR_RTOL * scale;
            v["leading_coefficient"] = json!(lead);
            v["near_singular_set"] = json!(near);
            if near {
                v["warning"] = json!(format!(
                    "{lead_name} = {lead:e} here, at most {NEAR_SINGULAR_RTOL:e} of its largest value {scale:e} on the region: the state is on the singular set and alpha, beta are not meaningful"
                ));
            }
        }
        lead => {
            let why = match &lead {
                Ok(_) => format!("{lead_name} = {lead_e} is 0 at this state"),
                Err(w) => format!("{lead_name} = {lead_e} is not defined at this state ({w})"),
            };
            v["alpha"] = Value::Null;
            v["beta"] = Value::Null;
            v["leading_coefficient"] = lead.as_ref().map_or(Value::Null, |l| json!(l));
            v["near_singular_set"] = json!(true);
            undefined.insert(
                "alpha".into(),
                json!(format!("alpha = -L_f^r h / {lead_name} is not defined: {why}")),
            );
            undefined.insert(
                "beta".into(),
                json!(format!("beta = 1 / {lead_name} is not defined: {why}")),
            );
            v["warning"] = json!(format!(
                "the state is on the singular set: {why}; the relative degree is not defined here and alpha, beta do not exist (M, its rank and T are given)"
            ));
        }
    }
    v["undefined"] = Value::Object(undefined);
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
        "system": d.system.name(),
        "states": d.system.states().iter().map(|s| s.name()).collect::<Vec<_>>(),
        "f": exprs_json(d.system.f()),
        "g": exprs_json(&d.system.g()[0]),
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
        "alpha_expanded": t.and_then(|t| t.alpha.expand_within(brunovsky_lie::EXPANDED_ALPHA_BUDGET)).map(|e| e.to_text()),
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
    v["domain"] = domain_json(&lin.domain);
    v["no_relative_degree"] = json!(d.no_relative_degree);
    v["singular_set_certificate"] = json!(cert(lin.det_scan.as_ref()));
    v["distribution_certificate"] = json!(cert(lin.distribution_scan.as_ref()));
    v["relative_degree_certificate"] = json!(cert(
        d.relative_degree.as_ref().and_then(|r| r.leading_scan.as_ref())
    ));
    v
}

/// What `analyze` says when no output was given and none was found.
fn no_output_note(d: &Derivation) -> String {
    let lin = &d.linearizability;
    if lin.verdict == Verdict::NotLinearizable {
        format!(
            "no linearizing output exists: the system is not input-state linearizable ({})",
            lin.reasons.join("; ")
        )
    } else {
        format!(
            "the system is linearizable but none of the {} candidate outputs tried (the states and their simple combinations) works; give one with --output \"h(x)\" (it must satisfy L_(ad_f^k g) h = 0 for k < n-1)",
            d.search.tried
        )
    }
}

/// The text line for a missing output (empty when there is one).
fn search_text(d: &Derivation) -> String {
    if d.output.is_some() {
        String::new()
    } else {
        format!("\nno output: {}\n", no_output_note(d))
    }
}

/// Input-output linearization of an output with relative degree `r < n`: the partial
/// `T = (h, ..., L_f^(r-1) h)`, the zero dynamics and their verdict at `eta = 0`.
pub struct IoPart {
    /// `r` and `n`.
    pub r: usize,
    /// The system's `n`.
    pub n: usize,
    /// The zero dynamics (`None` with `error` when they could not be formed).
    pub zd: Option<ZeroDynamics>,
    /// Why the zero dynamics could not be formed.
    pub error: Option<String>,
    /// The verdict of Lyapunov's indirect method on the zero dynamics at `eta = 0`, in words.
    pub verdict: String,
    /// The eigenvalues of the zero dynamics' Jacobian at `eta = 0`, `[re, im]`.
    pub eigenvalues: Vec<[f64; 2]>,
}

/// The zero dynamics are formed at the region's centre (the complement `eta` is chosen
/// there) and classified at `eta = 0` with the system's parameter values.
fn io_part(d: &Derivation, region: &Region) -> Option<IoPart> {
    let rd = d.relative_degree.as_ref()?;
    let h = d.output.as_ref()?;
    let n = d.system.n();
    if rd.r >= n {
        return None;
    }
    let centre: Vec<f64> = region.bounds.iter().map(|(a, b)| 0.5 * (a + b)).collect();
    let mut part = IoPart {
        r: rd.r,
        n,
        zd: None,
        error: None,
        verdict: String::new(),
        eigenvalues: vec![],
    };
    match ZeroDynamics::new(&d.system, h, &centre, &region.params) {
        Ok(zd) => {
            part.verdict = match &zd.zero_dynamics {
                None => "not decided: x -> (xi, eta) has no closed-form inverse, so the zero dynamics have no formula in eta".into(),
                Some(q) => {
                    let eta_e = vec![0.0; q.len()];
                    let zsys = ControlAffine::new(
                        "zero dynamics",
                        zd.eta_symbols.clone(),
                        vec![],
                        q.clone(),
                        vec![],
                        vec![],
                        d.system.params().clone(),
                    );
                    match zsys.map_err(CliError::from).and_then(|zs| {
                        brunovsky_control::linearize_at(
                            &zs,
                            &eta_e,
                            &[],
                            1e-10,
                            brunovsky_control::DEFAULT_ZERO_RTOL,
                        )
                        .map_err(CliError::from)
                    }) {
                        Ok(eq) => {
                            part.eigenvalues = eq.eigenvalues.iter().map(|l| [l.re, l.im]).collect();
                            match eq.stability {
                                Stability::ExponentiallyStable => "exponentially stable at eta = 0 (the output is minimum phase there)".into(),
                                Stability::Unstable => "unstable at eta = 0 (the output is non-minimum phase there)".into(),
                                _ => "inconclusive at eta = 0 (an eigenvalue on the imaginary axis: the linearization does not decide)".into(),
                            }
                        }
                        Err(e) => format!("not decided at eta = 0: {e}"),
                    }
                }
            };
            part.zd = Some(zd);
        }
        Err(e) => {
            part.error = Some(e.to_string());
            part.verdict = format!("not formed: {e}");
        }
    }
    Some(part)
}

impl IoPart {
    fn text(&self) -> String {
        let mut s = format!(
            "\n-- input-output linearization (r = {} < n = {}): partial T and zero dynamics\n",
            self.r, self.n
        );
        if let Some(zd) = &self.zd {
            for (i, e) in zd.xi.iter().enumerate() {
                s.push_str(&format!("xi{} = T{} = {}\n", i + 1, i + 1, e));
            }
            s.push_str(&format!("alpha = {}\nbeta = {}\n", zd.alpha, zd.beta));
            let eta: Vec<&str> = zd.eta_states.iter().map(|x| x.name()).collect();
            s.push_str(&format!("eta = ({})\n", eta.join(", ")));
            match &zd.zero_dynamics {
                Some(q) => {
                    for (e, q) in zd.eta_symbols.iter().zip(q) {
                        s.push_str(&format!("zero dynamics: {e}' = {q}\n"));
                    }
                }
                None => {
                    for (e, q) in zd.eta_states.iter().zip(&zd.zero_dynamics_x) {
                        s.push_str(&format!("zero dynamics (in x, on xi = 0): {e}' = {q}\n"));
                    }
                }
            }
        }
        s.push_str(&format!("zero dynamics: {}\n", self.verdict));
        s
    }

    fn fill_json(&self, v: &mut Value) {
        if let Some(zd) = &self.zd {
            v["T"] = exprs_json(&zd.xi);
            v["T_partial"] = json!(true);
            v["alpha"] = expr_json(&zd.alpha);
            v["beta"] = expr_json(&zd.beta);
        }
        v["zero_dynamics"] = json!({
            "r": self.r,
            "xi": self.zd.as_ref().map(|z| exprs_json(&z.xi)),
            "eta_states": self.zd.as_ref().map(|z| z.eta_states.iter().map(|s| s.name()).collect::<Vec<_>>()),
            "eta": self.zd.as_ref().map(|z| z.eta_symbols.iter().map(|s| s.name()).collect::<Vec<_>>()),
            "eta_dot_on_xi_0_in_x": self.zd.as_ref().map(|z| exprs_json(&z.zero_dynamics_x)),
            "eta_dot": self.zd.as_ref().and_then(|z| z.zero_dynamics.as_ref()).map(|q| exprs_json(q)),
            "verdict": self.verdict,
            "eigenvalues": self.eigenvalues,
            "error": self.error,
        });
    }
}

/// `analyze` of a multi-input system: the rank of the controllability matrix
/// `[ad_f^k g_j]`, the accessibility rank (LARC) and, for the outputs, the vector
/// relative degree (only where the decoupling matrix is nonsingular, with its
/// singular set named).
fn analyze_mimo(sys: &ControlAffine, base: &[Option<(f64, f64)>], o: &AnalyzeOpts<'_>) -> Result<String> {
    if matches!(o.format, Format::Latex | Format::Csv) {
        return Err(CliError::arg(
            "--format",
            format!(
                "analyze of a multi-input system (`{}` has {} inputs) writes text, json or markdown",
                sys.name(),
                sys.m()
            ),
        ));
    }
    let region = region_for(sys, base, o.region_box, o.samples, o.seed)?;
    let tol = brunovsky_lie::RankTolerance::default();
    let c = brunovsky_lie::controllability(sys, &region, tol)?;
    let acc = brunovsky_lie::accessibility(sys, &region, tol)?;
    let mut outputs = sys.outputs().to_vec();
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
    let n = sys.n();
    let mimo = mimo_part(sys, &region, &outputs, vrd.as_ref(), tol)?;
    let acc_word = if acc.larc {
        if acc.driftless {
            "rank n: the Lie algebra rank condition holds; the system is driftless, so it is locally controllable where the rank is n (Chow-Rashevskii)"
        } else {
            "rank n: the Lie algebra rank condition holds; the system is locally accessible where the rank is n"
        }
    } else if acc.truncated {
        "below n with the brackets formed (the search stopped at its depth or size limit; deeper brackets may raise it)"
    } else {
        "below n: the Lie algebra rank condition fails; the system is not accessible"
    };
    let vrd_word = |v: &brunovsky_lie::VectorRelativeDegree| -> String {
        if !v.exists {
            format!(
                "none: the decoupling matrix is singular everywhere (generic rank {} < {} outputs); the per-output indices {:?} are not a vector relative degree",
                v.decoupling_rank.map_or("unknown".to_string(), |r| r.to_string()),
                v.outputs.len(),
                v.r
            )
        } else if let Some(set) = v.singular_set.as_ref().filter(|_| v.singular_count == 0) {
            format!(
                "{:?} where det A = {set} != 0 (det A depends on x but vanishes at none of the {} sample points)",
                v.r, v.points
            )
        } else if let Some(set) = &v.singular_set {
            format!(
                "{:?} where det A != 0; not defined on the singular set {{det A = {set} = 0}} ({} of {} sample points singular)",
                v.r, v.singular_count, v.points
            )
        } else if v.singular_count > 0 {
            format!(
                "{:?} where A has full rank; A loses rank at {} of {} sample points",
                v.r, v.singular_count, v.points
            )
        } else {
            format!("{:?} (A nonsingular at every sample point)", v.r)
        }
    };
    let at = match o.at {
        Some(text) => {
            let x = args::vector_n("--at", text, n)?;
            let b = bindings_at(sys, &x, "--at")?;
            let mut undefined = serde_json::Map::new();
            let values_of =
                |rows: &[Vec<Expr>], undefined: &mut serde_json::Map<String, Value>| -> Vec<Value> {
                    rows.iter()
                        .enumerate()
                        .map(|(i, row)| values_json(row, &b, &format!("M[{i}]"), undefined))
                        .collect()
                };
            let mut m = values_of(&c.matrix, &mut undefined);
            if rank_of(&m).is_some_and(|r| r < n) && c.k_max + 1 < n {
                // the formed columns (k <= k_max) lose rank at x: the whole matrix decides there
                let chains: Vec<Vec<Vec<Expr>>> = sys
                    .g()
                    .iter()
                    .map(|gj| brunovsky_lie::ad_chain(sys.f(), gj, n - 1, sys.states()))
                    .collect();
                let columns: Vec<Vec<Expr>> = (0..n)
                    .flat_map(|k| chains.iter().map(move |ch| ch[k].clone()))
                    .collect();
                let mut whole = serde_json::Map::new();
                m = values_of(
                    &brunovsky_lie::Distribution::new(sys, columns)?.matrix(),
                    &mut whole,
                );
                undefined.extend(whole);
            }
            let acc_rows: Vec<Value> = brunovsky_lie::Distribution::new(sys, acc.fields.clone())?
                .matrix()
                .iter()
                .enumerate()
                .map(|(i, row)| values_json(row, &b, &format!("accessibility[{i}]"), &mut undefined))
                .collect();
            let mut v = json!({
                "x": x,
                "M": m,
                "controllability_matrix_rank": rank_of(&m),
                "accessibility_rank": rank_of(&acc_rows),
            });
            if let Some(vrd) = &vrd {
                let a: Vec<Value> = vrd
                    .decoupling
                    .iter()
                    .enumerate()
                    .map(|(i, row)| values_json(row, &b, &format!("A[{i}]"), &mut undefined))
                    .collect();
                v["decoupling_rank"] = json!(rank_of(&a));
                v["decoupling_det"] = match &vrd.det {
                    Some(dt) => value_at(dt, &b).map_or(Value::Null, |x| json!(x)),
                    None => Value::Null,
                };
                let full = rank_of(&a) == Some(vrd.outputs.len());
                v["vector_relative_degree"] = if full { json!(vrd.r) } else { Value::Null };
                v["decoupling_matrix"] = json!(a);
            }
            if let Some(lin) = &mimo.lin {
                v["T"] = values_json(&lin.t, &b, "T", &mut undefined);
                v["b"] = values_json(&lin.b, &b, "b", &mut undefined);
                v["linearization_outputs"] = exprs_json(&lin.outputs);
            }
            v["undefined"] = Value::Object(undefined);
            Some(v)
        }
        None => None,
    };
    let mut v = json!({
        "system": sys.name(),
        "inputs": sys.m(),
        "region": region.bounds,
        "sample_points": c.region.points,
        "controllability_matrix_rank": c.region.generic_rank,
        "controllability_matrix_method": c.method.to_string(),
        "controllability_matrix_k_max": c.k_max,
        "controllability_matrix_note": "rank of [ad_f^k g_j, k < n]: full rank n means the linearization along f is controllable; it is not a controllability test of the nonlinear system (see accessibility_rank)",
        "accessibility_rank": acc.rank.generic_rank,
        "accessibility_larc": acc.larc,
        "accessibility_driftless": acc.driftless,
        "accessibility_fields": acc.names,
        "accessibility_deficient_points": acc.rank.deficient_count,
        "accessibility_truncated": acc.truncated,
        "accessibility_method": acc.rank.method.to_string(),
        "accessibility_verdict": acc_word,
        "outputs": exprs_json(&outputs),
        "output_indices": vrd.as_ref().map(|v| v.r.clone()),
        "vector_relative_degree": vrd.as_ref().and_then(|v| v.exists.then(|| v.r.clone())),
        "vector_relative_degree_exists": vrd.as_ref().map(|v| v.exists),
        "vector_relative_degree_verdict": vrd.as_ref().map(vrd_word),
        "decoupling_matrix": vrd.as_ref().map(|v| v.decoupling.iter().map(|r| exprs_json(r)).collect::<Vec<_>>()),
        "decoupling_det": vrd.as_ref().and_then(|v| v.det.as_ref().map(|e| e.to_text())),
        "decoupling_singular_set": vrd.as_ref().and_then(|v| v.singular_set.as_ref().map(|e| format!("{} = 0", e.to_text()))),
        "decoupling_singular_points": vrd.as_ref().map(|v| v.singular_count),
        "decoupling_det_certificate": decoupling_certificate(sys, vrd.as_ref(), &region).map(|c| certificate_json(&c)),
        "note": "for several inputs brunovsky reports the rank of the controllability matrix, the accessibility rank, the input-state test (distributions G_i, controllability indices, linearizing outputs, T, A, b, the Brunovsky form) and the vector relative degree of the outputs (with zero dynamics, or a dynamic extension where A is singular)",
    });
    mimo.fill_json(&mut v);
    if let Some(at) = &at {
        v["at"] = at.clone();
    }
    Ok(match o.format {
        Format::Json => serde_json::to_string_pretty(&v).unwrap_or_default() + "\n",
        _ => {
            let mut s = format!("system: {} ({} inputs)\n", sys.name(), sys.m());
            s.push_str(&format!(
                "rank of the controllability matrix [ad_f^k g_j, k < n]: {} of {n} ({}{}); not a controllability test of the nonlinear system\n",
                c.region.generic_rank,
                c.method,
                if c.k_max + 1 < n {
                    format!(
                        "; rank n already with the columns k <= {}, which later columns cannot raise",
                        c.k_max
                    )
                } else {
                    String::new()
                }
            ));
            s.push_str(&format!(
                "accessibility rank (Lie algebra generated by {}; {} fields: {}): {} of {n} ({}) -- {acc_word}\n",
                if acc.driftless { "g_j, driftless" } else { "f, g_j" },
                acc.names.len(),
                acc.names.join(", "),
                acc.rank.generic_rank,
                acc.rank.method
            ));
            if acc.rank.deficient_count > 0 {
                s.push_str(&format!(
                    "  the accessibility rank drops at {} of {} sample points\n",
                    acc.rank.deficient_count, acc.rank.points
                ));
            }
            s.push_str(&mimo.text_input_state());
            if let Some(c) = decoupling_certificate(sys, vrd.as_ref(), &region) {
                s.push_str(&format!("{}\n", c.summary("the decoupling determinant")));
            }
            if let Some(vrd) = &vrd {
                s.push_str(&format!("vector relative degree: {}\n", vrd_word(vrd)));
                s.push_str("decoupling matrix A:\n");
                for row in &vrd.decoupling {
                    s.push_str(&format!(
                        "  [{}]\n",
                        row.iter().map(|e| e.to_text()).collect::<Vec<_>>().join(", ")
                    ));
                }
                if let Some(dt) = &vrd.det {
                    s.push_str(&format!("det A = {dt}\n"));
                }
            } else {
                s.push_str(
                    "no outputs given (use --output \"h1;h2\" or a list `output = [...]` in the file)\n",
                );
            }
            s.push_str(&mimo.text_linearization());
            if let Some(at) = &at {
                s.push_str(&format!("\n-- at x = {}\n", at["x"]));
                s.push_str(&format!(
                    "rank M = {}; accessibility rank = {}\n",
                    at["controllability_matrix_rank"], at["accessibility_rank"]
                ));
                if vrd.is_some() {
                    s.push_str(&format!(
                        "A = {}; det A = {}; rank A = {}; vector relative degree here: {}\n",
                        at["decoupling_matrix"],
                        at["decoupling_det"],
                        at["decoupling_rank"],
                        at["vector_relative_degree"]
                    ));
                }
                if !at["T"].is_null() {
                    s.push_str(&format!(
                        "T = {}; b = {} (outputs {})\n",
                        at["T"], at["b"], at["linearization_outputs"]
                    ));
                }
                for why in at["undefined"].as_object().into_iter().flat_map(|o| o.values()) {
                    s.push_str(&format!("undefined: {}\n", why.as_str().unwrap_or_default()));
                }
            }
            if o.format == Format::Markdown {
                format!("# Analysis of {}\n\n```text\n{s}```\n", sys.name())
            } else {
                s
            }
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
    if sys.states().iter().all(|x| !det.depends_on(x)) {
        return None;
    }
    let params: std::collections::BTreeMap<Symbol, f64> = sys
        .params()
        .iter()
        .map(|(p, v)| v.map(|v| (p.clone(), v)))
        .collect::<Option<_>>()?;
    brunovsky_lie::certify_nonzero(det, sys.states(), &params, &region.bounds, &Default::default()).ok()
}

/// The multi-input linearization part of `analyze`: the input-state test (distributions `G_i`,
/// controllability indices), the linearizing outputs found, the linearization `T`, `A`, `b` with
/// the Brunovsky form (by the given outputs when they have a vector relative degree, else by the
/// outputs found), the zero dynamics when `sum r_i < n`, and the dynamic extension when the given
/// outputs' decoupling matrix is singular everywhere.
struct MimoPart {
    /// `Some(true)` when `det A != 0` is certified on the whole box.
    det_certified: Option<bool>,
    rep: brunovsky_lie::MimoLinearizabilityReport,
    search: Option<brunovsky_lie::MimoOutputSearch>,
    lin: Option<brunovsky_lie::MimoLinearization>,
    normal_form: Option<brunovsky_lie::MimoNormalFormCheck>,
    zd: Option<std::result::Result<brunovsky_lie::MimoZeroDynamics, String>>,
    ext: Option<std::result::Result<brunovsky_lie::DynamicExtension, String>>,
}

/// Most candidate outputs the search of `analyze` tries.
pub const MAX_OUTPUT_CANDIDATES: usize = 500;

fn mimo_part(
    sys: &ControlAffine,
    region: &Region,
    outputs: &[Expr],
    vrd: Option<&brunovsky_lie::VectorRelativeDegree>,
    tol: brunovsky_lie::RankTolerance,
) -> Result<MimoPart> {
    let rep = brunovsky_lie::check_mimo_linearizability(sys, region, tol)?;
    let search = if rep.verdict != Verdict::NotLinearizable {
        Some(brunovsky_lie::search_mimo_outputs(
            sys,
            &rep.indices,
            outputs,
            MAX_OUTPUT_CANDIDATES,
        )?)
    } else {
        None
    };
    let given = match vrd {
        Some(v) if v.exists && v.outputs.len() == sys.m() => {
            Some(brunovsky_lie::MimoLinearization::from_vrd(sys, v)?)
        }
        _ => None,
    };
    let lin = match (given, search.as_ref().and_then(|s| s.found.as_ref())) {
        (Some(l), _) => Some(l),
        (None, Some(found)) => Some(brunovsky_lie::MimoLinearization::new(sys, found)?),
        (None, None) => None,
    };
    let normal_form = match &lin {
        Some(l) => Some(l.verify_normal_form(sys)?),
        None => None,
    };
    let zd = lin
        .as_ref()
        .filter(|l| !l.is_full_state())
        .map(|l| brunovsky_lie::MimoZeroDynamics::new(sys, l).map_err(|e| e.to_string()));
    let ext = match vrd {
        Some(v) if !v.exists && v.outputs.len() == sys.m() => {
            Some(brunovsky_lie::dynamic_extension(sys, outputs).map_err(|e| e.to_string()))
        }
        _ => None,
    };
    // is {det A = 0} empty on the box? (interval certificate of det A with the bound values)
    let det_certified = lin
        .as_ref()
        .and_then(|l| l.singular_set_certificate(sys, &region.bounds))
        .map(|c| c.nonzero);
    Ok(MimoPart {
        det_certified,
        rep,
        search,
        lin,
        normal_form,
        zd,
        ext,
    })
}

/// An expression for a person: its text, or `<N DAG nodes>` when longer than
/// `brunovsky_lie::SHOW_CHARS` (the convention of the one-input analysis).
fn show_expr(e: &Expr) -> String {
    if e.node_count_exceeds(2 * brunovsky_lie::SHOW_CHARS)
        || brunovsky_sym::text_exceeds(e, brunovsky_lie::SHOW_CHARS)
    {
        format!("<{} DAG nodes>", e.node_count())
    } else {
        e.to_text()
    }
}

fn matrix_json(m: &nalgebra::DMatrix<f64>) -> Value {
    json!(
        (0..m.nrows())
            .map(|i| m.row(i).iter().copied().collect::<Vec<f64>>())
            .collect::<Vec<_>>()
    )
}

impl MimoPart {
    fn fill_json(&self, v: &mut Value) {
        let r = &self.rep;
        v["controllability_indices"] = json!(r.indices);
        v["distributions_G"] = json!(
            r.distributions
                .iter()
                .map(|d| json!({
                    "i": d.i,
                    "generators": d.names,
                    "rank": d.rank,
                    "rank_method": d.rank_method.to_string(),
                    "involutive": d.involutive,
                    "involutivity_method": d.involutivity_method.map(|m| m.to_string()),
                    "brackets": d.brackets,
                    "witness": d.witness,
                    "deficient_points": d.deficient_count,
                    "not_involutive_points": d.not_involutive_count,
                    "constant_rank": d.constant_rank,
                }))
                .collect::<Vec<_>>()
        );
        v["input_state_verdict"] = json!(verdict_text(r.verdict));
        v["input_state_method"] = json!(r.method.to_string());
        v["input_state_generic_method"] = json!(r.generic_method.to_string());
        v["input_state_reasons"] = json!(r.reasons);
        v["input_state_domain"] = domain_json(&r.domain);
        v["input_state_failing_points"] = json!(
            r.failing_points
                .iter()
                .map(|p| json!({"x": p.x, "reason": reason_text(&p.reason)}))
                .collect::<Vec<_>>()
        );
        v["linearizing_outputs"] = match self.search.as_ref().and_then(|s| s.found.as_ref()) {
            Some(f) => exprs_json(f),
            None => Value::Null,
        };
        v["output_search_tried"] = json!(self.search.as_ref().map(|s| s.tried.len()));
        v["linearization"] = match &self.lin {
            Some(l) => {
                let (ac, bc) = l.brunovsky();
                let nf = self.normal_form.as_ref();
                json!({
                    "outputs": exprs_json(&l.outputs),
                    "relative_degrees": l.r,
                    "full_state": l.is_full_state(),
                    "T": exprs_json(&l.t),
                    "chain_starts": l.chain_starts,
                    "A": l.a.iter().map(|row| exprs_json(row)).collect::<Vec<_>>(),
                    "b": exprs_json(&l.b),
                    "det_A": expr_json(&l.det),
                    "det_A_nodes": l.det.node_count(),
                    "singular_set": l.singular_set.text(),
                    "singular_set_empty_on_box": self.det_certified,
                    "feedback": "u = A(x)^-1 (v - b(x))",
                    "A_c": matrix_json(&ac),
                    "B_c": matrix_json(&bc),
                    "method": l.method.to_string(),
                    "normal_form_holds": nf.map(|c| c.holds),
                    "normal_form_method": nf.map(|c| c.method.to_string()),
                })
            }
            None => Value::Null,
        };
        v["zero_dynamics"] = match &self.zd {
            Some(Ok(z)) => json!({
                "dimension": z.dimension,
                "eta_states": z.eta_states.iter().map(|s| s.name()).collect::<Vec<_>>(),
                "eta_dot_in_x": exprs_json(&z.eta_dot),
                "u_star": exprs_json(&z.u_star),
                "method": z.method.to_string(),
            }),
            Some(Err(e)) => json!({ "error": e }),
            None => Value::Null,
        };
        v["dynamic_extension"] = match &self.ext {
            Some(Ok(x)) => json!({
                "steps": x.steps.iter().map(|s| json!({
                    "delayed_inputs": s.delayed.iter().map(|s| s.name()).collect::<Vec<_>>(),
                    "new_states": s.new_states.iter().map(|s| s.name()).collect::<Vec<_>>(),
                    "new_inputs": s.new_inputs.iter().map(|s| s.name()).collect::<Vec<_>>(),
                })).collect::<Vec<_>>(),
                "states": x.system.states().iter().map(|s| s.name()).collect::<Vec<_>>(),
                "inputs": x.system.inputs().iter().map(|s| s.name()).collect::<Vec<_>>(),
                "f": exprs_json(x.system.f()),
                "g": x.system.g().iter().map(|gj| exprs_json(gj)).collect::<Vec<_>>(),
                "vector_relative_degree": x.after.r,
                "decoupling_matrix": x.after.decoupling.iter().map(|row| exprs_json(row)).collect::<Vec<_>>(),
                "decoupling_det": x.after.det.as_ref().map(expr_json),
                "full_state": x.full_state,
            }),
            Some(Err(e)) => json!({ "error": e }),
            None => Value::Null,
        };
    }

    fn text_input_state(&self) -> String {
        let r = &self.rep;
        let mut s = format!(
            "input-state linearization: {} ({})\n",
            verdict_text(r.verdict),
            r.method
        );
        s.push_str(&format!("  controllability indices: {:?}\n", r.indices));
        for d in &r.distributions {
            let inv = match d.involutive {
                Some(true) => format!(
                    "involutive ({} brackets; {})",
                    d.brackets,
                    d.involutivity_method.unwrap_or(brunovsky_lie::Method::Exact)
                ),
                Some(false) => format!(
                    "not involutive: {} leaves it ({})",
                    d.witness.as_deref().unwrap_or("a bracket"),
                    d.involutivity_method.unwrap_or(brunovsky_lie::Method::Exact)
                ),
                None => "involutivity not needed".into(),
            };
            s.push_str(&format!(
                "  G_{} = span{{{}}}: rank {} ({}); {inv}{}\n",
                d.i,
                d.names.join(", "),
                d.rank,
                d.rank_method,
                if d.deficient_count > 0 {
                    format!(
                        "; rank drops at {} of {} sample points",
                        d.deficient_count, r.points
                    )
                } else {
                    String::new()
                }
            ));
        }
        for why in &r.reasons {
            s.push_str(&format!("  {why}\n"));
        }
        for d in &r.distributions {
            if let Some(c) = &d.constant_rank {
                s.push_str(&format!("  {c}\n"));
            }
        }
        for p in r.failing_points.iter().take(5) {
            s.push_str(&format!("  fails at {:?}: {}\n", p.x, reason_text(&p.reason)));
        }
        if let Some(search) = &self.search {
            match &search.found {
                Some(f) => s.push_str(&format!(
                    "  linearizing outputs: ({}) (found after {} candidates; {})\n",
                    f.iter().map(|e| e.to_text()).collect::<Vec<_>>().join(", "),
                    search.tried.len(),
                    search.method
                )),
                None => s.push_str(&format!(
                    "  no linearizing outputs among {} candidates (states, their sums and differences)\n",
                    search.tried.len()
                )),
            }
        }
        s
    }

    fn text_linearization(&self) -> String {
        let mut s = String::new();
        if let Some(l) = &self.lin {
            s.push_str(&format!(
                "linearization by ({}) with relative degrees {:?}{}: u = A(x)^-1 (v - b(x)) ({})\n",
                l.outputs
                    .iter()
                    .map(|e| e.to_text())
                    .collect::<Vec<_>>()
                    .join(", "),
                l.r,
                if l.is_full_state() {
                    ", sum = n (input-state)"
                } else {
                    ", sum < n (input-output)"
                },
                l.method
            ));
            for (i, &start) in l.chain_starts.iter().enumerate() {
                let chain: Vec<String> = l.t[start..start + l.r[i]].iter().map(show_expr).collect();
                s.push_str(&format!("  T chain {}: ({})\n", i + 1, chain.join(", ")));
            }
            s.push_str(&format!(
                "  b = ({})\n",
                l.b.iter().map(show_expr).collect::<Vec<_>>().join(", ")
            ));
            s.push_str(&format!(
                "  singular set: {}{}\n",
                l.singular_set
                    .text()
                    .replace(&l.det_bound.to_text(), &show_expr(&l.det_bound)),
                if self.det_certified == Some(true) {
                    " -- empty on the box (det A != 0 certified by interval arithmetic)"
                } else {
                    ""
                }
            ));
            let (ac, bc) = l.brunovsky();
            s.push_str(&format!(
                "  Brunovsky form: z' = A_c z + B_c v with {} chains of integrators of lengths {:?} (A_c {}x{}, B_c {}x{}, block diagonal)\n",
                l.r.len(),
                l.r,
                ac.nrows(),
                ac.ncols(),
                bc.nrows(),
                bc.ncols()
            ));
            if let Some(nf) = &self.normal_form {
                s.push_str(&format!(
                    "  normal form dT/dx (f + g A^-1 (v - b)) == A_c T + B_c v: {} ({})\n",
                    if nf.holds { "holds" } else { "FAILS" },
                    nf.method
                ));
            }
        }
        match &self.zd {
            Some(Ok(z)) => s.push_str(&format!(
                "  zero dynamics: dimension {}, eta = ({}), eta' = ({}) on T(x) = 0\n",
                z.dimension,
                z.eta_states
                    .iter()
                    .map(|s| s.name())
                    .collect::<Vec<_>>()
                    .join(", "),
                z.eta_dot.iter().map(show_expr).collect::<Vec<_>>().join(", ")
            )),
            Some(Err(e)) => s.push_str(&format!("  zero dynamics: {e}\n")),
            None => {}
        }
        match &self.ext {
            Some(Ok(x)) => {
                for st in &x.steps {
                    s.push_str(&format!(
                        "dynamic extension: integrators on ({}): new states ({}), new inputs ({})\n",
                        st.delayed.iter().map(|s| s.name()).collect::<Vec<_>>().join(", "),
                        st.new_states
                            .iter()
                            .map(|s| s.name())
                            .collect::<Vec<_>>()
                            .join(", "),
                        st.new_inputs
                            .iter()
                            .map(|s| s.name())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ));
                }
                s.push_str(&format!(
                    "  extended system: states ({}), vector relative degree {:?}{}; det A = {}\n",
                    x.system
                        .states()
                        .iter()
                        .map(|s| s.name())
                        .collect::<Vec<_>>()
                        .join(", "),
                    x.after.r,
                    if x.full_state {
                        " (sum = n: full linearization of the extended system)"
                    } else {
                        ""
                    },
                    x.after.det.as_ref().map_or("-".into(), show_expr)
                ));
            }
            Some(Err(e)) => s.push_str(&format!("dynamic extension: {e}\n")),
            None => {}
        }
        s
    }
}

/// The domain conditions of a system on the box, for JSON: `holds_on_box`, and per condition the
/// requirement, where it comes from and its status (`holds` with the method, `on_parameters`,
/// `fails` with sampled points, `not_excluded`).
fn domain_json(d: &brunovsky_lie::DomainReport) -> Value {
    use brunovsky_lie::DomainStatus;
    json!({
        "holds_on_box": d.holds_on_box(),
        "conditions": d.conditions.iter().map(|c| {
            let (status, extra) = match &c.status {
                DomainStatus::Holds { method } => ("holds", json!({"method": method.to_string()})),
                DomainStatus::OnParameters => ("on_parameters", json!({})),
                DomainStatus::Fails { points, count, of } => ("fails", json!({"points": points, "count": count, "of": of})),
                DomainStatus::NotExcluded { boxes } => ("not_excluded", json!({"boxes": boxes})),
            };
            json!({
                "requirement": c.requirement(),
                "term": c.term.to_text(),
                "entry": c.entry,
                "status": status,
                "detail": extra,
            })
        }).collect::<Vec<_>>(),
    })
}
