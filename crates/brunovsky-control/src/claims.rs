//! Claims files: a user's hand-derived results (brackets, `M`, `T`,
//! `alpha`, `beta`, gains, …), checked claim by claim against the
//! derivation. `brunovsky check` and the report both read and check them
//! here, so that a claim means the same in both.
//!
//! A claim holds when `claimed - derived`, after the `[rename]` table maps
//! the author's symbols to the system's, is identically zero: decided by
//! [`ZeroCheck`] (exactly where the expression engine can, else by the
//! randomized identity test; the method is named in the result). The file
//! format is described in `systems/claims/README.md`.

use std::collections::{BTreeMap, HashMap};

use brunovsky_lie::{ControlAffine, Derivation, LieChain, Region, ZeroCheck, lie_bracket, lie_derivative};
use brunovsky_sym::{Expr, Symbol, line_col};
use serde::Deserialize;

use crate::ControlError;

/// A claims file as read: the `[rename]` table and each `[[claim]]` on its own
/// (a malformed claim is kept as its error, so that the others are still checked).
///
/// ```toml
/// [rename]            # the author's symbols -> the system's
/// G = "g"
/// [[claim]]
/// what = "beta"       # f, g, adK, M, rank_M, bracket, lambda, lie_adk_lambda, LgLf,
/// equation = "24"     # gradient_Lfk, relative_degree, T, alpha, beta, Tinv, A, B, k
/// value = "J1*J2*N/K" # expression strings; vectors as lists, matrices as lists of rows
/// ```
///
/// Unknown keys are errors (a misspelt `equaton` is not silently dropped).
#[derive(Debug, Clone)]
pub struct ClaimsFile {
    path: String,
    rename: BTreeMap<String, String>,
    claims: Vec<ClaimEntry>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawClaimsFile {
    #[serde(default)]
    rename: BTreeMap<String, String>,
    #[serde(default)]
    claim: Vec<toml::Spanned<toml::Value>>,
}

/// One `[[claim]]` of a claims file, where it stands, and what was read.
#[derive(Debug, Clone)]
pub struct ClaimEntry {
    /// `path:line:column` of its `value` (else of its table).
    pub at: String,
    /// The claim, or why it is malformed (`path:line:column: claim i: ...`).
    pub claim: Result<Claim, String>,
}

/// One printed result to check.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Claim {
    /// What is claimed: `f`, `g`, `adK`, `M`, `rank_M`, `bracket`, `lambda`,
    /// `lie_adk_lambda`, `LgLf`, `gradient_Lfk`, `relative_degree`, `T`,
    /// `alpha`, `beta`, `Tinv`, `A`, `B` or `k`.
    pub what: String,
    /// The author's equation number.
    #[serde(default)]
    pub equation: Option<String>,
    /// The author's note.
    #[serde(default)]
    pub note: Option<String>,
    /// The `k` of `lie_adk_lambda`, `LgLf`, `gradient_Lfk`.
    #[serde(default)]
    pub k: Option<usize>,
    /// The two fields of a `bracket` (`g`, `ad1`, ...).
    #[serde(default)]
    pub fields: Option<Vec<String>>,
    /// The (real) poles of a `k` claim.
    #[serde(default)]
    pub poles: Option<Vec<f64>>,
    /// The printed value.
    pub value: ClaimValue,
}

/// A claim's printed value.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum ClaimValue {
    /// An integer (`rank_M`, `relative_degree`).
    Int(i64),
    /// A number.
    Float(f64),
    /// One expression string.
    Scalar(String),
    /// A list of expression strings.
    Vector(Vec<String>),
    /// A list of rows of expression strings.
    Matrix(Vec<Vec<String>>),
}

/// The derived value a claim is compared with, of the claim's shape.
#[derive(Debug, Clone, PartialEq)]
pub enum Derived {
    /// One expression.
    Scalar(Expr),
    /// A vector.
    Vector(Vec<Expr>),
    /// A matrix, by rows.
    Matrix(Vec<Vec<Expr>>),
}

/// The outcome of one claim.
#[derive(Debug, Clone)]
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
    /// What the claim was compared with (`None` for a malformed claim). For
    /// `Tinv` it is the closed-form inverse where one was found (the check
    /// itself is `T(Tinv(z)) = z`).
    pub derived: Option<Derived>,
}

impl ClaimResult {
    /// The derived element that a [`ClaimResult::difference`] label names:
    /// `""` the scalar, `X[i]` entry `i` of a vector, `X[i,j]` entry `(i, j)`
    /// of a matrix (1-based).
    pub fn derived_element(&self, label: &str) -> Option<&Expr> {
        let index = |label: &str| -> Option<Vec<usize>> {
            let inside = label.rsplit_once('[')?.1.strip_suffix(']')?;
            inside.split(',').map(|k| k.trim().parse().ok()).collect()
        };
        match (self.derived.as_ref()?, label) {
            (Derived::Scalar(e), "") => Some(e),
            (Derived::Vector(v), l) => match index(l)?.as_slice() {
                [i] => v.get(i.checked_sub(1)?),
                _ => None,
            },
            (Derived::Matrix(m), l) => match index(l)?.as_slice() {
                [i, j] => m.get(i.checked_sub(1)?)?.get(j.checked_sub(1)?),
                _ => None,
            },
            _ => None,
        }
    }
}

struct Ctx<'a> {
    sys: &'a ControlAffine,
    d: &'a Derivation,
    rename: HashMap<Symbol, Expr>,
    lambda: Option<Expr>,
    path: &'a str,
}

impl Ctx<'_> {
    fn parse(&self, claim: &str, text: &str, extra: &[Symbol]) -> Result<Expr, ControlError> {
        parse_claim(self.sys, &self.rename, self.path, claim, text, extra)
    }

    fn shape_err(&self, claim: &str, expected: &str) -> ControlError {
        ControlError::Claims {
            path: self.path.into(),
            message: format!("claim `{claim}`: value should be {expected}"),
        }
    }

    fn scalar(&self, claim: &str, v: &ClaimValue, extra: &[Symbol]) -> Result<Expr, ControlError> {
        match v {
            ClaimValue::Scalar(s) => self.parse(claim, s, extra),
            ClaimValue::Int(i) => Ok(Expr::int(*i)),
            ClaimValue::Float(f) => Ok(Expr::float(*f)?),
            _ => Err(self.shape_err(claim, "one expression string")),
        }
    }

    fn vector(
        &self,
        claim: &str,
        v: &ClaimValue,
        n: usize,
        extra: &[Symbol],
    ) -> Result<Vec<Expr>, ControlError> {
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

    fn matrix(
        &self,
        claim: &str,
        v: &ClaimValue,
        rows: usize,
        cols: usize,
    ) -> Result<Vec<Vec<Expr>>, ControlError> {
        match v {
            ClaimValue::Matrix(m) if m.len() == rows && m.iter().all(|r| r.len() == cols) => m
                .iter()
                .map(|r| r.iter().map(|s| self.parse(claim, s, &[])).collect())
                .collect(),
            _ => Err(self.shape_err(claim, &format!("a {rows}x{cols} matrix (a list of {rows} rows)"))),
        }
    }

    fn integer(&self, claim: &str, v: &ClaimValue) -> Result<i64, ControlError> {
        match v {
            ClaimValue::Int(i) => Ok(*i),
            ClaimValue::Scalar(s) => s.trim().parse().map_err(|_| self.shape_err(claim, "an integer")),
            _ => Err(self.shape_err(claim, "an integer")),
        }
    }

    /// `ad_f^k g` from a field name `g`, `ad1`, `ad2`, … .
    fn field(&self, claim: &str, name: &str) -> Result<Vec<Expr>, ControlError> {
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

    fn lambda(&self, claim: &str) -> Result<Expr, ControlError> {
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
) -> Result<Expr, ControlError> {
    let e = brunovsky_sym::parse(text).map_err(|err| ControlError::Claims {
        path: path.into(),
        message: format!("claim `{claim}`: `{}`: {err}", text.trim()),
    })?;
    let e = e.subs(rename);
    for s in e.free_symbols() {
        if !sys.states().contains(&s) && !sys.params().contains_key(&s) && !extra.contains(&s) {
            return Err(ControlError::Claims {
                path: path.into(),
                message: format!(
                    "claim `{claim}`: symbol `{s}` is neither a state nor a parameter of `{}` (map it in [rename])",
                    sys.name()
                ),
            });
        }
    }
    Ok(e)
}

fn compare(name: String, eq: &str, note: Option<String>, pairs: Vec<(String, Expr, Expr)>) -> ClaimResult {
    let derived = derived_of(&pairs);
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
        derived: Some(derived),
    }
}

/// The derived side of labelled pairs, in its shape: one unlabelled pair is a
/// scalar, labels `X[i,j]` a matrix (row `i`), other labels a vector.
fn derived_of(pairs: &[(String, Expr, Expr)]) -> Derived {
    if let [(label, _, d)] = pairs
        && label.is_empty()
    {
        return Derived::Scalar(d.clone());
    }
    let row = |label: &str| -> Option<usize> {
        let inside = label.rsplit_once('[')?.1.strip_suffix(']')?;
        inside.split_once(',')?.0.parse().ok()
    };
    if !pairs.is_empty() && pairs.iter().all(|(l, _, _)| row(l).is_some()) {
        let mut rows: Vec<Vec<Expr>> = vec![];
        for (l, _, d) in pairs {
            let i = row(l).unwrap_or(1);
            while rows.len() < i {
                rows.push(vec![]);
            }
            rows[i - 1].push(d.clone());
        }
        return Derived::Matrix(rows);
    }
    Derived::Vector(pairs.iter().map(|(_, _, d)| d.clone()).collect())
}

fn exact(
    name: String,
    eq: &str,
    note: Option<String>,
    holds: bool,
    what: String,
    derived: Option<Derived>,
) -> ClaimResult {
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
        derived,
    }
}

fn labelled(prefix: &str, claimed: Vec<Expr>, derived: &[Expr]) -> Vec<(String, Expr, Expr)> {
    claimed
        .into_iter()
        .zip(derived.iter().cloned())
        .enumerate()
        .map(|(i, (c, d))| (format!("{prefix}[{}]", i + 1), c, d))
        .collect()
}

impl ClaimsFile {
    /// Reads a claims file's text (`path` names it in errors and positions).
    ///
    /// # Errors
    /// [`ControlError::Claims`] with `path:line:column` when the file is not
    /// TOML or has a key other than `rename` and `claim`. A malformed
    /// `[[claim]]` is not an error here: it is kept as a [`ClaimEntry`]
    /// holding its error.
    pub fn parse(src: &str, path: &str) -> Result<Self, ControlError> {
        let file: RawClaimsFile = toml::from_str(src).map_err(|e| {
            let (line, column) = line_col(src, e.span().map_or(0, |s| s.start));
            ControlError::Claims {
                path: format!("{path}:{line}:{column}"),
                message: e.message().trim_end().replace('\n', " "),
            }
        })?;
        // each claim is read on its own, so one malformed claim does not hide the others
        let claims = file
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
                let (line, column) = line_col(src, value_at.unwrap_or(span.start));
                let at = format!("{path}:{line}:{column}");
                let claim = c.get_ref().clone().try_into::<Claim>().map_err(|e| {
                    format!(
                        "{at}: claim {}: {}",
                        i + 1,
                        e.message().trim_end().replace('\n', " ")
                    )
                });
                ClaimEntry { at, claim }
            })
            .collect();
        Ok(ClaimsFile {
            path: path.to_string(),
            rename: file.rename,
            claims,
        })
    }

    /// The `[rename]` table: the author's symbol -> the system's.
    pub fn rename(&self) -> &BTreeMap<String, String> {
        &self.rename
    }

    /// The claims in file order.
    pub fn claims(&self) -> &[ClaimEntry] {
        &self.claims
    }
}

/// How [`check_claims`] treats the system's parameters.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum ClaimParams {
    /// Every parameter symbolic, so that symbolic claims are checked as formulas
    /// (the default of `brunovsky check`).
    #[default]
    Symbolic,
    /// Every bound parameter replaced by its value (exact for short decimals:
    /// `9.81` is `981/100`), in the system and in the claims alike.
    Numeric,
}

/// Checks every claim of `file` against the derivation of `sys` (single
/// input), run over `region` with the output of the file's `lambda` claim
/// (else the system's first output). Returns the results in file order, a
/// malformed claim as a result with its `error` and `holds = false`, and the
/// derivation.
///
/// A claim holds when `claimed - derived` simplifies to zero element by
/// element ([`ZeroCheck`], whose method is named), or, for `rank_M`,
/// `relative_degree` and `lambda`, when the integer or the property agrees.
///
/// # Errors
/// [`ControlError::Claims`] for a `[rename]` entry that is not two names, a
/// `lambda` claim that is not one expression, or a system with more than one
/// input; the derivation's errors.
pub fn check_claims(
    sys: &ControlAffine,
    file: &ClaimsFile,
    params: ClaimParams,
    region: &Region,
) -> Result<(Vec<ClaimResult>, Derivation), ControlError> {
    let claims_path = file.path.as_str();
    if sys.m() != 1 {
        return Err(ControlError::Claims {
            path: sys.name().to_string(),
            message: format!(
                "claims are checked on single-input systems; this one has {} inputs",
                sys.m()
            ),
        });
    }
    let mut sys = sys.clone();
    let mut values: HashMap<Symbol, Expr> = HashMap::new();
    if params == ClaimParams::Numeric {
        for (p, v) in sys.params() {
            if let Some(v) = v {
                let e = brunovsky_sym::parse(&format!("{v}")).or_else(|_| Expr::float(*v))?;
                values.insert(p.clone(), e);
            }
        }
        sys = sys.bind_params();
    } else {
        sys = sys.unbind_params();
    }
    let claims: Vec<(String, Result<Claim, String>)> = file
        .claims
        .iter()
        .map(|e| (e.at.clone(), e.claim.clone()))
        .collect();
    let mut rename = HashMap::new();
    for (from, to) in &file.rename {
        let (Ok(a), Ok(b)) = (Symbol::try_new(from), Symbol::try_new(to)) else {
            return Err(ControlError::Claims {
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
            return Err(ControlError::Claims {
                path: claims_path.into(),
                message: "claim `lambda`: value should be one expression string".into(),
            });
        }
        None => sys.outputs().first().cloned(),
    };
    let d = Derivation::run(&sys, lambda.as_ref(), region)?;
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
                    ControlError::Claims { path, message } if path == claims_path => message,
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
                derived: None,
            }
        }));
    }
    Ok((out, d))
}

/// Checks one claim against the derivation.
fn check_one(ctx: &Ctx<'_>, c: &Claim, claims_path: &str) -> Result<ClaimResult, ControlError> {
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
                labelled("f", ctx.vector(w, &c.value, n, &[])?, sys.f()),
            ),
            "g" => compare(
                "g".into(),
                &eq,
                note,
                labelled("g", ctx.vector(w, &c.value, n, &[])?, &sys.g()[0]),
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
                    Some(Derived::Scalar(Expr::int(rank))),
                )
            }
            "bracket" => {
                let f = c.fields.as_deref().unwrap_or_default();
                if f.len() != 2 {
                    return Err(ctx.shape_err(w, "given with `fields = [\"a\", \"b\"]`"));
                }
                let (a, b) = (ctx.field(w, &f[0])?, ctx.field(w, &f[1])?);
                let br = lie_bracket(&a, &b, sys.states());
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
                    Some(Derived::Scalar(l.clone())),
                )
            }
            "lie_adk_lambda" => {
                let k = c.k.ok_or_else(|| ctx.shape_err(w, "given with `k`"))?;
                let field = ctx.field(w, &if k == 0 { "g".into() } else { format!("ad{k}") })?;
                let derived = lie_derivative(&ctx.lambda(w)?, &field, sys.states());
                compare(
                    format!("L_(ad_f^{k} g) lambda"),
                    &eq,
                    note,
                    vec![(String::new(), ctx.scalar(w, &c.value, &[])?, derived)],
                )
            }
            "LgLf" => {
                let k = c.k.ok_or_else(|| ctx.shape_err(w, "given with `k`"))?;
                let mut chain = LieChain::new(ctx.lambda(w)?, sys.f().to_vec(), sys.states().to_vec());
                let derived = chain.lg_lf(&sys.g()[0], k);
                compare(
                    format!("L_g L_f^{k} h"),
                    &eq,
                    note,
                    vec![(String::new(), ctx.scalar(w, &c.value, &[])?, derived)],
                )
            }
            "gradient_Lfk" => {
                let k = c.k.ok_or_else(|| ctx.shape_err(w, "given with `k`"))?;
                let mut chain = LieChain::new(ctx.lambda(w)?, sys.f().to_vec(), sys.states().to_vec());
                let lfk = chain.lf(k).clone();
                let grad = brunovsky_sym::gradient(&lfk, sys.states());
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
                    r.map(|r| Derived::Scalar(Expr::int(r))),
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
                        None,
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
                        let at_claim: HashMap<Symbol, Expr> = sys
                            .states()
                            .iter()
                            .cloned()
                            .zip(claimed.iter().cloned())
                            .collect();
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
                        let mut r = compare("Tinv".into(), &eq, note, pairs);
                        if let Some(inv) = &t.inverse {
                            r.derived = Some(Derived::Vector(inv.x.clone()));
                        }
                        r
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
                let k = crate::poles::chain_gains_real(poles)?;
                let derived: Vec<Expr> = k.iter().map(|v| num(*v)).collect();
                compare(
                    "k".into(),
                    &eq,
                    note,
                    labelled("k", ctx.vector(w, &c.value, poles.len(), &[])?, &derived),
                )
            }
            other => {
                return Err(ControlError::Claims {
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

#[cfg(test)]
mod tests {
    use super::*;

    const SRC: &str = "[rename]\nG = \"g\"\n\n[[claim]]\nwhat = \"beta\"\nvalue = \"1/G\"\n\n[[claim]]\nwhat = \"beta\"\nequaton = \"3\"\nvalue = \"1\"\n";

    #[test]
    fn an_unknown_key_is_an_error_of_its_claim_only() {
        let f = ClaimsFile::parse(SRC, "c.toml").unwrap();
        assert_eq!(f.rename().get("G").map(String::as_str), Some("g"));
        assert_eq!(f.claims().len(), 2);
        assert!(f.claims()[0].claim.is_ok());
        let e = f.claims()[1].claim.as_ref().unwrap_err();
        // the error names the file, the line and column of the value, and the key
        assert!(
            e.starts_with("c.toml:11:9: claim 2:") && e.contains("equaton"),
            "{e}"
        );
        let top = ClaimsFile::parse("[renames]\n", "c.toml")
            .unwrap_err()
            .to_string();
        assert!(top.starts_with("c.toml:1:") && top.contains("renames"), "{top}");
    }

    #[test]
    fn checks_against_the_derivation_and_names_the_differing_entry() {
        // x1' = x2, x2' = -a sin(x1) + u/b: beta = 1/L_g L_f h = b for h = x1
        let sys = ControlAffine::new(
            "pendulum",
            vec![Symbol::new("x1"), Symbol::new("x2")],
            vec![Symbol::new("u")],
            vec![Expr::sym("x2"), brunovsky_sym::parse("-a*sin(x1)").unwrap()],
            vec![vec![Expr::zero(), brunovsky_sym::parse("1/b").unwrap()]],
            vec![Expr::sym("x1")],
            BTreeMap::from([(Symbol::new("a"), Some(1.0)), (Symbol::new("b"), Some(2.0))]),
        )
        .unwrap();
        let src = "[[claim]]\nwhat = \"beta\"\nvalue = \"B\"\n[rename]\nB = \"b\"\n[[claim]]\nwhat = \"T\"\nvalue = [\"x1\", \"x1\"]\n";
        let f = ClaimsFile::parse(src, "p.toml").unwrap();
        let region = Region::new(vec![(-2.0, 2.0); 2]).unwrap().with_random(8, 1);
        let (r, _) = check_claims(&sys, &f, ClaimParams::Symbolic, &region).unwrap();
        assert!(r[0].holds, "{:?}", r[0]);
        assert!(!r[1].holds);
        assert_eq!(r[1].difference.len(), 1);
        let (label, diff) = &r[1].difference[0];
        assert_eq!(label, "T[2]");
        assert_eq!(diff, "x1 - x2");
        assert_eq!(r[1].derived_element(label), Some(&Expr::sym("x2")));
        // numeric: b = 2, so the claim beta = B (renamed to b) is 2 = 2
        let (r, _) = check_claims(&sys, &f, ClaimParams::Numeric, &region).unwrap();
        assert!(r[0].holds, "{:?}", r[0]);
    }
}
