//! `brunovsky check SYSTEM.toml CLAIMS.toml`: a user's hand-derived results,
//! claim by claim, against the derivation.
//!
//! The claims file (`systems/claims/README.md`) lists `[[claim]]` entries with
//! `what`, `equation`, `value` (and `k`, `fields`, `poles` where the claim
//! needs them), and a `[rename]` table mapping the author's symbols to the
//! system file's. By default the system's parameters are made symbolic, so
//! that symbolic claims are checked as formulas; `--numeric` keeps the file's
//! numbers.

use std::collections::{BTreeMap, HashMap};

use brunovsky_lie::{ControlAffine, Derivation, LieChain, ZeroCheck, lie_bracket, lie_derivative};
use brunovsky_sym::{Expr, Symbol};
use serde::Deserialize;
use serde_json::{Value, json};

use crate::analyze::region_for;
use crate::error::{CliError, Result};
use crate::util::{Format, load};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ClaimsFile {
    #[serde(default)]
    rename: BTreeMap<String, String>,
    #[serde(default)]
    claim: Vec<toml::Spanned<toml::Value>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Claim {
    what: String,
    #[serde(default)]
    equation: Option<String>,
    #[serde(default)]
    note: Option<String>,
    #[serde(default)]
    k: Option<usize>,
    #[serde(default)]
    fields: Option<Vec<String>>,
    #[serde(default)]
    poles: Option<Vec<f64>>,
    value: ClaimValue,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum ClaimValue {
    Int(i64),
    Float(f64),
    Scalar(String),
    Vector(Vec<String>),
    Matrix(Vec<Vec<String>>),
}

/// The outcome of one claim.
#[derive(Debug)]
pub struct ClaimResult {
    /// `what` with its `k` or `fields`.
    pub name: String,
    /// The equation number.
    pub equation: String,
    /// Whether it holds.
    pub holds: bool,
    /// `claimed - derived`, simplified, per element (empty when it holds).
    pub difference: Vec<(String, String)>,
    /// How it was decided.
    pub method: String,
    /// The author's note.
    pub note: Option<String>,
    /// When the claim itself is malformed (unknown `what`, a value of the wrong shape,
    /// an unknown symbol, …): `file:line:column: what is wrong`. It is reported and the
    /// other claims are still checked; `holds` is then `false`.
    pub error: Option<String>,
}

struct Ctx<'a> {
    sys: &'a ControlAffine,
    d: &'a Derivation,
    rename: HashMap<Symbol, Expr>,
    lambda: Option<Expr>,
    path: &'a str,
}

impl Ctx<'_> {
    fn parse(&self, claim: &str, text: &str, extra: &[Symbol]) -> Result<Expr> {
        parse_claim(self.sys, &self.rename, self.path, claim, text, extra)
    }

    fn shape_err(&self, claim: &str, expected: &str) -> CliError {
        CliError::File {
            path: self.path.into(),
            message: format!("claim `{claim}`: value should be {expected}"),
        }
    }

    fn scalar(&self, claim: &str, v: &ClaimValue, extra: &[Symbol]) -> Result<Expr> {
        match v {
            ClaimValue::Scalar(s) => self.parse(claim, s, extra),
            ClaimValue::Int(i) => Ok(Expr::int(*i)),
            ClaimValue::Float(f) => Ok(Expr::float(*f)?),
            _ => Err(self.shape_err(claim, "one expression string")),
        }
    }

    fn vector(&self, claim: &str, v: &ClaimValue, n: usize, extra: &[Symbol]) -> Result<Vec<Expr>> {
        match v {
            ClaimValue::Vector(xs) if xs.len() == n => {
                xs.iter().map(|s| self.parse(claim, s, extra)).collect()
            }
            ClaimValue::Vector(xs) => {
                Err(self.shape_err(claim, &format!("a list of {n} expressions (got {})", xs.len())))
            }
            _ => Err(self.shape_err(claim, &format!("a list of {n} expression strings"))),
        }
    }

    fn matrix(&self, claim: &str, v: &ClaimValue, rows: usize, cols: usize) -> Result<Vec<Vec<Expr>>> {
        match v {
            ClaimValue::Matrix(m) if m.len() == rows && m.iter().all(|r| r.len() == cols) => m
                .iter()
                .map(|r| r.iter().map(|s| self.parse(claim, s, &[])).collect())
                .collect(),
            _ => Err(self.shape_err(claim, &format!("a {rows}x{cols} matrix (a list of {rows} rows)"))),
        }
    }

    fn integer(&self, claim: &str, v: &ClaimValue) -> Result<i64> {
        match v {
            ClaimValue::Int(i) => Ok(*i),
            ClaimValue::Scalar(s) => s.trim().parse().map_err(|_| self.shape_err(claim, "an integer")),
            _ => Err(self.shape_err(claim, "an integer")),
        }
    }

    /// `ad_f^k g` from a field name `g`, `ad1`, `ad2`, … .
    fn field(&self, claim: &str, name: &str) -> Result<Vec<Expr>> {
        let k = match name {
            "g" => 0,
            _ => name
                .strip_prefix("ad")
                .and_then(|k| k.parse::<usize>().ok())
                .ok_or_else(|| self.shape_err(claim, "fields named g, ad1, ad2, …"))?,
        };
        self.d
            .ad
            .get(k)
            .cloned()
            .ok_or_else(|| self.shape_err(claim, &format!("fields up to ad{}", self.d.ad.len() - 1)))
    }

    fn lambda(&self, claim: &str) -> Result<Expr> {
        self.lambda.clone().ok_or_else(|| {
            self.shape_err(
                claim,
                "preceded by a `lambda` claim (or an output in the system file)",
            )
        })
    }
}

fn parse_claim(
    sys: &ControlAffine,
    rename: &HashMap<Symbol, Expr>,
    path: &str,
    claim: &str,
    text: &str,
    extra: &[Symbol],
) -> Result<Expr> {
    let e = brunovsky_sym::parse(text).map_err(|err| CliError::File {
        path: path.into(),
        message: format!("claim `{claim}`: `{}`: {err}", text.trim()),
    })?;
    let e = e.subs(rename);
    for s in e.free_symbols() {
        if !sys.states.contains(&s) && !sys.params.contains_key(&s) && !extra.contains(&s) {
            return Err(CliError::File {
                path: path.into(),
                message: format!(
                    "claim `{claim}`: symbol `{s}` is neither a state nor a parameter of `{}` (map it in [rename])",
                    sys.name
                ),
            });
        }
    }
    Ok(e)
}

fn compare(name: String, eq: &str, note: Option<String>, pairs: Vec<(String, Expr, Expr)>) -> ClaimResult {
    let mut difference = vec![];
    let mut method = brunovsky_lie::Method::Exact;
    for (label, claimed, derived) in pairs {
        let diff = (claimed - derived).simplify();
        let z = ZeroCheck::of(&diff);
        method = method.and(z.method);
        if !z.zero {
            difference.push((label, diff.to_text()));
        }
    }
    ClaimResult {
        name,
        equation: eq.into(),
        holds: difference.is_empty(),
        difference,
        method: method.to_string(),
        note,
        error: None,
    }
}

fn exact(name: String, eq: &str, note: Option<String>, holds: bool, what: String) -> ClaimResult {
    ClaimResult {
        name,
        equation: eq.into(),
        holds,
        difference: if holds {
            vec![]
        } else {
            vec![(String::new(), what)]
        },
        method: "exact".into(),
        note,
        error: None,
    }
}

/// 1-based line and column (in characters) of byte offset `at` of `src`.
fn line_col(src: &str, at: usize) -> (usize, usize) {
    let before = &src[..at.min(src.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

fn labelled(prefix: &str, claimed: Vec<Expr>, derived: &[Expr]) -> Vec<(String, Expr, Expr)> {
    claimed
        .into_iter()
        .zip(derived.iter().cloned())
        .enumerate()
        .map(|(i, (c, d))| (format!("{prefix}[{}]", i + 1), c, d))
        .collect()
}

/// Checks every claim; returns the results in file order.
pub fn check_claims(
    system: &str,
    claims_path: &str,
    numeric: bool,
) -> Result<(Vec<ClaimResult>, Derivation)> {
    let mut sys = load(system)?;
    if sys.m() != 1 {
        return Err(CliError::Analysis(format!(
            "{system}: `check` handles single-input systems; this one has {} inputs",
            sys.m()
        )));
    }
    // With --numeric, every bound parameter becomes its value (exact for short
    // decimals: `9.81` parses as 981/100), in the system and in the claims alike.
    let mut values: HashMap<Symbol, Expr> = HashMap::new();
    if numeric {
        for (p, v) in &sys.params {
            if let Some(v) = v {
                let e = brunovsky_sym::parse(&format!("{v}")).or_else(|_| Expr::float(*v))?;
                values.insert(p.clone(), e);
            }
        }
        sys = sys.bind_params();
    } else {
        sys.params.values_mut().for_each(|v| *v = None);
    }
    let src = std::fs::read_to_string(claims_path).map_err(|e| CliError::File {
        path: claims_path.into(),
        message: format!("cannot read: {e}"),
    })?;
    let file: ClaimsFile = toml::from_str(&src).map_err(|e| {
        let (line, column) = line_col(&src, e.span().map_or(0, |s| s.start));
        CliError::File {
            path: format!("{claims_path}:{line}:{column}"),
            message: e.message().trim_end().replace('\n', " "),
        }
    })?;
    // each claim is read on its own, so one malformed claim does not hide the others
    let claims: Vec<(String, std::result::Result<Claim, String>)> = file
        .claim
        .iter()
        .enumerate()
        .map(|(i, c)| {
            // errors of a claim point at its `value` (most are about it), else at its table
            let span = c.span();
            let start = span.start.min(src.len());
            let end = src[start..]
                .match_indices("[[")
                .map(|(k, _)| start + k)
                .find(|&k| k > start)
                .unwrap_or(src.len())
                .max(span.end.min(src.len()));
            let body = &src[start..end];
            let value_at = body
                .match_indices("value")
                .find(|(k, _)| *k == 0 || body.as_bytes()[k - 1] == b'\n')
                .map(|(k, _)| {
                    let rest = &body[k..];
                    let v = rest.find(['"', '\'', '[']).filter(|&q| !rest[..q].contains('\n'));
                    start + k + v.unwrap_or(0)
                });
            let (line, column) = line_col(&src, value_at.unwrap_or(span.start));
            let at = format!("{claims_path}:{line}:{column}");
            let parsed = c.get_ref().clone().try_into::<Claim>().map_err(|e| {
                format!(
                    "{at}: claim {}: {}",
                    i + 1,
                    e.message().trim_end().replace('\n', " ")
                )
            });
            (at, parsed)
        })
        .collect();
    let mut rename = HashMap::new();
    for (from, to) in &file.rename {
        let (Ok(a), Ok(b)) = (Symbol::try_new(from), Symbol::try_new(to)) else {
            return Err(CliError::File {
                path: claims_path.into(),
                message: format!("[rename] {from} = \"{to}\": both sides must be names"),
            });
        };
        rename.insert(a, Expr::symbol(&b));
    }
    // a claim's symbol goes through [rename], then (with --numeric) to its value
    let rename: HashMap<Symbol, Expr> = rename
        .into_iter()
        .map(|(a, b)| (a, b.subs(&values)))
        .chain(values.iter().map(|(p, v)| (p.clone(), v.clone())))
        .collect();
    // The output to derive with: a `lambda` claim, else the file's output.
    let lambda = match claims
        .iter()
        .filter_map(|(_, c)| c.as_ref().ok())
        .find(|c| c.what == "lambda")
    {
        Some(Claim {
            value: ClaimValue::Scalar(text),
            ..
        }) => Some(parse_claim(&sys, &rename, claims_path, "lambda", text, &[])?),
        Some(_) => {
            return Err(CliError::File {
                path: claims_path.into(),
                message: "claim `lambda`: value should be one expression string".into(),
            });
        }
        None => sys.outputs.first().cloned(),
    };
    let region = region_for(&sys, &[], None, 32, 1)?;
    let d = Derivation::run(&sys, lambda.as_ref(), &region)?;
    let ctx = Ctx {
        sys: &sys,
        d: &d,
        rename,
        lambda,
        path: claims_path,
    };
    let mut out = vec![];
    for (at, c) in &claims {
        let r = match c {
            Ok(c) => check_one(&ctx, c, claims_path).map_err(|e| {
                // the CLI error names the claims file; give the claim's position instead
                let msg = match e {
                    CliError::File { path, message } if path == claims_path => message,
                    other => other.to_string(),
                };
                format!("{at}: {msg}")
            }),
            Err(e) => Err(e.clone()),
        };
        out.push(r.unwrap_or_else(|e| {
            let what = c.as_ref().map_or("?".to_string(), |c| c.what.clone());
            ClaimResult {
                name: what,
                equation: c
                    .as_ref()
                    .ok()
                    .and_then(|c| c.equation.clone())
                    .unwrap_or_default(),
                holds: false,
                difference: vec![],
                method: "not checked".into(),
                note: c.as_ref().ok().and_then(|c| c.note.clone()),
                error: Some(e),
            }
        }));
    }
    Ok((out, d))
}

/// Checks one claim against the derivation.
fn check_one(ctx: &Ctx<'_>, c: &Claim, claims_path: &str) -> Result<ClaimResult> {
    let sys = ctx.sys;
    let d = ctx.d;
    let n = sys.n();
    {
        let eq = c.equation.clone().unwrap_or_default();
        let note = c.note.clone();
        let w = c.what.as_str();
        let r = match w {
            "f" => compare(
                "f".into(),
                &eq,
                note,
                labelled("f", ctx.vector(w, &c.value, n, &[])?, &sys.f),
            ),
            "g" => compare(
                "g".into(),
                &eq,
                note,
                labelled("g", ctx.vector(w, &c.value, n, &[])?, &sys.g[0]),
            ),
            _ if w.starts_with("ad") && w[2..].parse::<usize>().is_ok() => {
                let field = ctx.field(w, w)?;
                compare(
                    w.into(),
                    &eq,
                    note,
                    labelled(w, ctx.vector(w, &c.value, n, &[])?, &field),
                )
            }
            "M" => {
                let claimed = ctx.matrix(w, &c.value, n, n)?;
                let derived = &d.linearizability.controllability.matrix;
                let pairs = claimed
                    .into_iter()
                    .zip(derived)
                    .enumerate()
                    .flat_map(|(i, (cr, dr))| {
                        cr.into_iter()
                            .zip(dr.iter().cloned())
                            .enumerate()
                            .map(move |(j, (a, b))| (format!("M[{},{}]", i + 1, j + 1), a, b))
                    })
                    .collect();
                compare("M".into(), &eq, note, pairs)
            }
            "rank_M" => {
                let claimed = ctx.integer(w, &c.value)?;
                let rank = d.linearizability.controllability.region.generic_rank as i64;
                exact(
                    "rank_M".into(),
                    &eq,
                    note,
                    claimed == rank,
                    format!("claimed {claimed}, derived {rank}"),
                )
            }
            "bracket" => {
                let f = c.fields.as_deref().unwrap_or_default();
                if f.len() != 2 {
                    return Err(ctx.shape_err(w, "given with `fields = [\"a\", \"b\"]`"));
                }
                let (a, b) = (ctx.field(w, &f[0])?, ctx.field(w, &f[1])?);
                let br = lie_bracket(&a, &b, &sys.states);
                let name = format!("[{}, {}]", f[0], f[1]);
                compare(
                    name.clone(),
                    &eq,
                    note,
                    labelled(&name, ctx.vector(w, &c.value, n, &[])?, &br),
                )
            }
            "lambda" => {
                let l = ctx.lambda(w)?;
                let oc = brunovsky_lie::check_linearizing_output(sys, &l)?;
                exact(
                    "lambda".into(),
                    &eq,
                    note,
                    oc.works,
                    match oc.fails_at {
                        Some(k) => {
                            format!("{l} is not a linearizing output (the condition at k = {k} fails)")
                        }
                        None => format!("{l} is not a linearizing output"),
                    },
                )
            }
            "lie_adk_lambda" => {
                let k = c.k.ok_or_else(|| ctx.shape_err(w, "given with `k`"))?;
                let field = ctx.field(w, &if k == 0 { "g".into() } else { format!("ad{k}") })?;
                let derived = lie_derivative(&ctx.lambda(w)?, &field, &sys.states);
                compare(
                    format!("L_(ad_f^{k} g) lambda"),
                    &eq,
                    note,
                    vec![(String::new(), ctx.scalar(w, &c.value, &[])?, derived)],
                )
            }
            "LgLf" => {
                let k = c.k.ok_or_else(|| ctx.shape_err(w, "given with `k`"))?;
                let mut chain = LieChain::new(ctx.lambda(w)?, sys.f.clone(), sys.states.clone());
                let derived = chain.lg_lf(&sys.g[0], k);
                compare(
                    format!("L_g L_f^{k} h"),
                    &eq,
                    note,
                    vec![(String::new(), ctx.scalar(w, &c.value, &[])?, derived)],
                )
            }
            "gradient_Lfk" => {
                let k = c.k.ok_or_else(|| ctx.shape_err(w, "given with `k`"))?;
                let mut chain = LieChain::new(ctx.lambda(w)?, sys.f.clone(), sys.states.clone());
                let lfk = chain.lf(k).clone();
                let grad = brunovsky_sym::gradient(&lfk, &sys.states);
                let name = format!("d(L_f^{k} h)/dx");
                compare(
                    name.clone(),
                    &eq,
                    note,
                    labelled(&name, ctx.vector(w, &c.value, n, &[])?, &grad),
                )
            }
            "relative_degree" => {
                let claimed = ctx.integer(w, &c.value)?;
                let r = d.relative_degree.as_ref().map(|r| r.r as i64);
                exact(
                    w.into(),
                    &eq,
                    note,
                    r == Some(claimed),
                    format!(
                        "claimed {claimed}, derived {}",
                        r.map_or("undefined".into(), |r| r.to_string())
                    ),
                )
            }
            "alpha" | "beta" | "T"
                if d.tuple.is_none() && d.relative_degree.as_ref().is_some_and(|r| r.r < n) =>
            {
                // r < n: the partial T = (h, ..., L_f^(r-1) h) and input-output linearization's
                // alpha = -L_f^r h / L_g L_f^(r-1) h, beta = 1 / L_g L_f^(r-1) h
                let rd = d.relative_degree.as_ref().expect("guarded");
                let r = rd.r;
                match w {
                    "T" => compare(
                        "T (partial, r < n)".into(),
                        &eq,
                        note,
                        labelled("T", ctx.vector(w, &c.value, r, &[])?, &rd.lf[..r]),
                    ),
                    "alpha" => {
                        let derived = -(rd.lf[r].checked_div(&rd.leading)?);
                        compare(
                            "alpha (input-output, r < n)".into(),
                            &eq,
                            note,
                            vec![(String::new(), ctx.scalar(w, &c.value, &[])?, derived)],
                        )
                    }
                    _ => {
                        let derived = Expr::one().checked_div(&rd.leading)?;
                        compare(
                            "beta (input-output, r < n)".into(),
                            &eq,
                            note,
                            vec![(String::new(), ctx.scalar(w, &c.value, &[])?, derived)],
                        )
                    }
                }
            }
            "alpha" | "beta" | "T" | "Tinv" | "A" | "B" => {
                let Some(t) = &d.tuple else {
                    return Ok(exact(
                        w.into(),
                        &eq,
                        note,
                        false,
                        "no tuple: the relative degree is not n".into(),
                    ));
                };
                match w {
                    "alpha" => compare(
                        w.into(),
                        &eq,
                        note,
                        vec![(String::new(), ctx.scalar(w, &c.value, &[])?, t.alpha.clone())],
                    ),
                    "beta" => compare(
                        w.into(),
                        &eq,
                        note,
                        vec![(String::new(), ctx.scalar(w, &c.value, &[])?, t.beta.clone())],
                    ),
                    "T" => compare(
                        w.into(),
                        &eq,
                        note,
                        labelled("T", ctx.vector(w, &c.value, n, &[])?, &t.t),
                    ),
                    "Tinv" => {
                        // the author's z1..zn; the claim holds when T(Tinv(z)) = z identically
                        let zs: Vec<Symbol> = (1..=n).map(|i| Symbol::new(&format!("z{i}"))).collect();
                        let claimed = ctx.vector(w, &c.value, n, &zs)?;
                        let at_claim: HashMap<Symbol, Expr> =
                            sys.states.iter().cloned().zip(claimed.iter().cloned()).collect();
                        let pairs =
                            t.t.iter()
                                .zip(&zs)
                                .enumerate()
                                .map(|(i, (ti, zi))| {
                                    (
                                        format!("T[{}](Tinv(z)) - z{}", i + 1, i + 1),
                                        ti.subs(&at_claim),
                                        Expr::symbol(zi),
                                    )
                                })
                                .collect();
                        compare("Tinv".into(), &eq, note, pairs)
                    }
                    "A" => {
                        let claimed = ctx.matrix(w, &c.value, n, n)?;
                        let pairs = (0..n)
                            .flat_map(|i| (0..n).map(move |j| (i, j)))
                            .map(|(i, j)| {
                                (
                                    format!("A[{},{}]", i + 1, j + 1),
                                    claimed[i][j].clone(),
                                    num(t.a_c[(i, j)]),
                                )
                            })
                            .collect();
                        compare("A".into(), &eq, note, pairs)
                    }
                    _ => {
                        let derived: Vec<Expr> = t.b_c.iter().map(|v| num(*v)).collect();
                        compare(
                            "B".into(),
                            &eq,
                            note,
                            labelled("B", ctx.vector(w, &c.value, n, &[])?, &derived),
                        )
                    }
                }
            }
            "k" => {
                let poles = c
                    .poles
                    .as_ref()
                    .ok_or_else(|| ctx.shape_err(w, "given with `poles = [...]`"))?;
                let k = brunovsky_control::poles::chain_gains_real(poles)?;
                let derived: Vec<Expr> = k.iter().map(|v| num(*v)).collect();
                compare(
                    "k".into(),
                    &eq,
                    note,
                    labelled("k", ctx.vector(w, &c.value, poles.len(), &[])?, &derived),
                )
            }
            other => {
                return Err(CliError::File {
                    path: claims_path.into(),
                    message: format!(
                        "unknown claim `what = \"{other}\"`; valid: f, g, adK, M, rank_M, bracket, lambda, lie_adk_lambda, LgLf, gradient_Lfk, relative_degree, T, alpha, beta, Tinv, A, B, k"
                    ),
                });
            }
        };
        Ok(r)
    }
}

fn num(v: f64) -> Expr {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        Expr::int(v as i64)
    } else {
        Expr::float(v).unwrap_or_else(|_| Expr::zero())
    }
}

/// Renders the results; the exit status is 1 when any claim differs.
pub fn render(results: &[ClaimResult], format: Format) -> Result<String> {
    match format {
        Format::Json => {
            let v: Vec<Value> = results
                .iter()
                .map(|r| {
                    json!({
                        "name": r.name,
                        "equation": r.equation,
                        "holds": r.holds,
                        "difference": r.difference.iter().map(|(l, d)| json!({"element": l, "claimed_minus_derived": d})).collect::<Vec<_>>(),
                        "method": r.method,
                        "note": r.note,
                        "error": r.error,
                    })
                })
                .collect();
            let holds = results.iter().filter(|r| r.holds).count();
            let malformed = results.iter().filter(|r| r.error.is_some()).count();
            Ok(serde_json::to_string_pretty(&json!({
                "claims": v, "holds": holds, "differs": results.len() - holds - malformed, "malformed": malformed
            }))
            .unwrap_or_default()
                + "\n")
        }
        Format::Text | Format::Markdown => {
            let mut s = String::new();
            for r in results {
                if let Some(e) = &r.error {
                    s.push_str(&format!("MALFORMED  {e}\n"));
                    continue;
                }
                let status = if r.holds { "holds  " } else { "DIFFERS" };
                s.push_str(&format!(
                    "eq. ({:>7})  {:<22} {} ({})\n",
                    r.equation, r.name, status, r.method
                ));
                for (label, d) in &r.difference {
                    if label.is_empty() {
                        s.push_str(&format!("    claimed - derived = {d}\n"));
                    } else {
                        s.push_str(&format!("    {label}: claimed - derived = {d}\n"));
                    }
                }
            }
            let holds = results.iter().filter(|r| r.holds).count();
            let malformed = results.iter().filter(|r| r.error.is_some()).count();
            s.push_str(&format!(
                "{holds} of {} claims hold; {} differ{}\n",
                results.len(),
                results.len() - holds - malformed,
                if malformed > 0 {
                    format!("; {malformed} malformed (not checked)")
                } else {
                    String::new()
                }
            ));
            Ok(s)
        }
        _ => Err(CliError::arg("--format", "check writes text or json")),
    }
}
