//! System files: a control-affine system $\dot x = f(x) + \sum_j g_j(x) u_j$
//! written as TOML with expression strings (format: `systems/README.md`).
//!
//! ```toml
//! name   = "flexible-joint arm"
//! states = ["q1", "q2", "w1", "w2"]
//! inputs = ["tau"]
//! output = "q2"                  # optional; a list of strings for several outputs
//! [params]                       # a number binds; "symbolic" keeps the symbol
//! J1 = 1.0
//! J2 = "1/12"                    # a constant expression (numbers, pi, + - * / ^) binds too
//! K  = "symbolic"
//! [dynamics]
//! f = ["w1", "w2", "(-F1*w1 - K/N*(q2 - q1/N))/J1", "(-F2*w2 - K*(q2 - q1/N) - m*g*d*cos(q2))/J2"]
//! g = ["0", "0", "1/J1", "0"]    # one input: a flat list; several: a list of columns
//! ```
//!
//! Every error names the file, the line and column (1-based, in characters)
//! and what was expected: TOML syntax, unknown or missing keys, wrong types,
//! a parse error inside an expression string (its position within the
//! string is carried over to the file), an unknown symbol (pointed at inside
//! the string), an input inside an expression, a state or input declared as
//! a parameter, wrong numbers of rows or columns.

use std::collections::{BTreeMap, HashSet};
use std::fmt;
use std::ops::Range;
use std::path::Path;

use brunovsky_lie::ControlAffine;
use brunovsky_sym::{Expr, SymError, Symbol, line_col};
use serde::Deserialize;
use serde::de::{Deserializer, SeqAccess, Visitor};
use toml::Spanned;

use crate::{PlantError, SystemFileProblem};

/// The string value that keeps a parameter symbolic.
pub const SYMBOLIC: &str = "symbolic";

/// Names that cannot be states, inputs or parameters: the constant `pi` and
/// the function names of the expression grammar.
pub const RESERVED: [&str; 8] = ["pi", "sin", "cos", "tan", "exp", "ln", "sqrt", "abs"];

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileDoc {
    name: String,
    #[serde(default)]
    #[allow(dead_code)]
    description: Option<String>,
    states: Spanned<Vec<Spanned<String>>>,
    #[serde(default)]
    inputs: Option<Spanned<Vec<Spanned<String>>>>,
    #[serde(default)]
    output: Option<Spanned<OneOrMany>>,
    #[serde(default)]
    params: Option<BTreeMap<Spanned<String>, Spanned<ParamValue>>>,
    dynamics: Spanned<Dynamics>,
    #[serde(default)]
    region: Option<BTreeMap<Spanned<String>, Spanned<toml::Value>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Dynamics {
    f: Spanned<Vec<Spanned<String>>>,
    #[serde(default)]
    g: Option<Spanned<Vec<Spanned<GEntry>>>>,
}

/// An entry of `g`: an expression (flat SISO form) or a column.
enum GEntry {
    Expr(String),
    Column(Vec<Spanned<String>>),
}

impl<'de> Deserialize<'de> for GEntry {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = GEntry;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("an expression string, or a list of expression strings (one column of g)")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<GEntry, E> {
                Ok(GEntry::Expr(v.to_owned()))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<GEntry, A::Error> {
                let mut col = Vec::new();
                while let Some(e) = seq.next_element::<Spanned<String>>()? {
                    col.push(e);
                }
                Ok(GEntry::Column(col))
            }
        }
        d.deserialize_any(V)
    }
}

/// `output`: one expression or a list.
enum OneOrMany {
    One(String),
    Many(Vec<Spanned<String>>),
}

impl<'de> Deserialize<'de> for OneOrMany {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = OneOrMany;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("an expression string or a list of expression strings")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<OneOrMany, E> {
                Ok(OneOrMany::One(v.to_owned()))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<OneOrMany, A::Error> {
                let mut v = Vec::new();
                while let Some(e) = seq.next_element::<Spanned<String>>()? {
                    v.push(e);
                }
                Ok(OneOrMany::Many(v))
            }
        }
        d.deserialize_any(V)
    }
}

/// A `[params]` value: a number, or a string (`"symbolic"` or a constant expression).
enum ParamValue {
    Number(f64),
    Text(String),
}

impl<'de> Deserialize<'de> for ParamValue {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = ParamValue;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a number, a constant expression string such as \"1/12\" or \"pi/2\", or the string \"symbolic\"")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<ParamValue, E> {
                Ok(ParamValue::Number(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<ParamValue, E> {
                Ok(ParamValue::Number(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<ParamValue, E> {
                Ok(ParamValue::Number(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<ParamValue, E> {
                Ok(ParamValue::Text(v.to_owned()))
            }
        }
        d.deserialize_any(V)
    }
}

/// The value of a parameter written as a constant expression string (`"1/12"`, `"pi/2"`,
/// `"-3"`, `"9.81*0.5"`): `Some` when it parses, uses no name but `pi` and is finite.
fn constant_value(text: &str) -> Option<f64> {
    let e = brunovsky_sym::parse(text.trim()).ok()?;
    if !e.free_symbols().is_empty() {
        return None;
    }
    e.eval(&std::collections::HashMap::new())
        .ok()
        .filter(|v| v.is_finite())
}

/// A system file: the system and its region of interest.
#[derive(Debug, Clone)]
pub struct SystemFile {
    /// The control-affine system.
    pub system: ControlAffine,
    /// The `[region]` table: per state (in `states` order) its interval
    /// $[\mathrm{lo}, \mathrm{hi}]$ when the file gives one, else `None`.
    pub region: Vec<Option<(f64, f64)>>,
}

/// Reads and parses a system file with its `[region]` (see [`parse_system_file`]).
///
/// # Errors
/// As [`load_system`].
pub fn load_system_file(path: impl AsRef<Path>) -> Result<SystemFile, PlantError> {
    let path = path.as_ref();
    let src = std::fs::read_to_string(path).map_err(|e| PlantError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    parse_system_file(&src, &path.display().to_string())
}

/// Reads and parses a system file.
///
/// # Errors
/// [`PlantError::Io`] if the file cannot be read; otherwise as [`parse_system`],
/// with the path as origin.
pub fn load_system(path: impl AsRef<Path>) -> Result<ControlAffine, PlantError> {
    let path = path.as_ref();
    let src = std::fs::read_to_string(path).map_err(|e| PlantError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    parse_system(&src, &path.display().to_string())
}

/// Parses the text of a system file; `origin` names it in errors (a path,
/// or `"<stdin>"`).
///
/// `g` is either a list of columns, one per input in `inputs` order
/// (`g = [["0", "0", "1/J1", "0"]]`), or — for exactly one input — the
/// flat list of that column (`g = ["0", "0", "1/J1", "0"]`). A parameter is
/// bound by a number or a constant expression string (`"1/12"`, `"pi/2"`, `"-3"`: numbers,
/// `pi`, `+ - * / ^` and the functions, evaluated to the nearest `f64`) and kept symbolic by
/// the string `"symbolic"`; every symbol used must be a state or a parameter.
///
/// # Errors
/// [`PlantError::SystemFile`] with the file position and a
/// [`SystemFileProblem`] saying what is wrong and what was expected.
pub fn parse_system(src: &str, origin: &str) -> Result<ControlAffine, PlantError> {
    parse_system_file(src, origin).map(|f| f.system)
}

/// Parses the text of a system file with its optional `[region]` table, whose keys are
/// states and values strings `"lo..hi"` (numbers or constant expressions with `pi`,
/// `lo <= hi`, both finite), e.g. `theta = "-4..4"`, `q2 = "-pi..pi"`.
///
/// # Errors
/// As [`parse_system`]; a `[region]` key that is not a state is
/// [`SystemFileProblem::RegionUnknownState`], a malformed interval
/// [`SystemFileProblem::InvalidRegion`] (naming the state), at its position.
pub fn parse_system_file(src: &str, origin: &str) -> Result<SystemFile, PlantError> {
    let cx = Cx { src, origin };
    let doc: FileDoc = toml::from_str(src).map_err(|e| {
        let at = e.span().map_or(0, |s| s.start);
        cx.err(
            at,
            SystemFileProblem::Toml {
                message: e.message().to_string(),
            },
        )
    })?;

    // ---- names ----
    let mut declared: HashSet<String> = HashSet::new();
    let mut declare = |name: &Spanned<String>| -> Result<(), PlantError> {
        let n = name.get_ref();
        if !is_identifier(n) || RESERVED.contains(&n.as_str()) {
            return Err(cx.err(
                name.span().start,
                SystemFileProblem::InvalidName { name: n.clone() },
            ));
        }
        if !declared.insert(n.clone()) {
            return Err(cx.err(
                name.span().start,
                SystemFileProblem::DuplicateName { name: n.clone() },
            ));
        }
        Ok(())
    };
    if doc.states.get_ref().is_empty() {
        return Err(cx.err(
            doc.states.span().start,
            SystemFileProblem::WrongLength {
                field: "states".into(),
                expected: "at least one state".into(),
                got: 0,
            },
        ));
    }
    for s in doc.states.get_ref() {
        declare(s)?;
    }
    let inputs: Vec<Spanned<String>> = doc.inputs.map(|i| i.into_inner()).unwrap_or_default();
    for u in &inputs {
        declare(u)?;
    }
    let state_names: Vec<String> = doc.states.get_ref().iter().map(|s| s.get_ref().clone()).collect();
    let input_names: Vec<String> = inputs.iter().map(|s| s.get_ref().clone()).collect();

    // ---- params ----
    let mut params: BTreeMap<Symbol, Option<f64>> = BTreeMap::new();
    for (key, value) in doc.params.into_iter().flatten() {
        let name = key.get_ref();
        let kind = if state_names.contains(name) {
            Some("state")
        } else if input_names.contains(name) {
            Some("input")
        } else {
            None
        };
        if let Some(kind) = kind {
            return Err(cx.err(
                key.span().start,
                SystemFileProblem::StateAsParameter {
                    name: name.clone(),
                    kind,
                },
            ));
        }
        declare(&key)?;
        let v = match value.get_ref() {
            ParamValue::Number(v) if v.is_finite() => Some(*v),
            ParamValue::Text(t) if t == SYMBOLIC => None,
            ParamValue::Text(t) if constant_value(t).is_some() => constant_value(t),
            ParamValue::Number(v) => {
                return Err(cx.err(
                    value.span().start,
                    SystemFileProblem::InvalidParameterValue {
                        name: name.clone(),
                        value: v.to_string(),
                    },
                ));
            }
            ParamValue::Text(t) => {
                return Err(cx.err(
                    value.span().start,
                    SystemFileProblem::InvalidParameterValue {
                        name: name.clone(),
                        value: format!("{t:?}"),
                    },
                ));
            }
        };
        params.insert(Symbol::new(name), v);
    }
    let param_names: Vec<String> = params.keys().map(|s| s.name().to_string()).collect();
    let known: Vec<String> = state_names.iter().chain(param_names.iter()).cloned().collect();
    let scope = Scope {
        states: &state_names,
        inputs: &input_names,
        params: &param_names,
        known: &known,
    };

    // ---- f ----
    let n = state_names.len();
    let dynamics_at = doc.dynamics.span().start;
    let dynamics = doc.dynamics.into_inner();
    let f_list = dynamics.f.get_ref();
    if f_list.len() != n {
        return Err(cx.err(
            dynamics.f.span().start,
            SystemFileProblem::WrongLength {
                field: "dynamics.f".into(),
                expected: format!("{n} (one per state: {})", state_names.join(", ")),
                got: f_list.len(),
            },
        ));
    }
    let f = f_list
        .iter()
        .enumerate()
        .map(|(i, s)| cx.expr(s, &format!("dynamics.f[{i}]"), &scope))
        .collect::<Result<Vec<_>, _>>()?;

    // ---- g ----
    let m = input_names.len();
    let g = match dynamics.g {
        None if m == 0 => Vec::new(),
        None => {
            return Err(cx.err(
                dynamics_at,
                SystemFileProblem::Toml {
                    message: format!("missing field `g` in [dynamics]: {m} input(s) need {m} column(s)"),
                },
            ));
        }
        Some(g) => cx.g_columns(&g, n, &input_names, &state_names, &scope)?,
    };

    // ---- outputs ----
    let outputs = match &doc.output {
        None => Vec::new(),
        Some(o) => match o.get_ref() {
            // the span of `o` is that of the string itself
            OneOrMany::One(s) => vec![cx.expr(&Spanned::new(o.span(), s.clone()), "output", &scope)?],
            OneOrMany::Many(list) => list
                .iter()
                .enumerate()
                .map(|(i, s)| cx.expr(s, &format!("output[{i}]"), &scope))
                .collect::<Result<Vec<_>, _>>()?,
        },
    };

    // ---- region ----
    let mut region = vec![None; n];
    for (key, value) in doc.region.into_iter().flatten() {
        let name = key.get_ref();
        let Some(i) = state_names.iter().position(|s| s == name) else {
            return Err(cx.err(
                key.span().start,
                SystemFileProblem::RegionUnknownState {
                    name: name.clone(),
                    states: state_names.clone(),
                },
            ));
        };
        let bad = |reason: String| {
            cx.err(
                value.span().start,
                SystemFileProblem::InvalidRegion {
                    state: name.clone(),
                    value: value.get_ref().to_string(),
                    reason,
                },
            )
        };
        let toml::Value::String(text) = value.get_ref() else {
            return Err(bad("not a string".into()));
        };
        let (lo, hi) = text
            .split_once("..")
            .ok_or_else(|| bad("no `..` between the bounds".into()))?;
        let bound = |b: &str| -> Result<f64, PlantError> {
            let e = brunovsky_sym::parse(b.trim())
                .map_err(|e| bad(format!("`{}` is not a number ({e})", b.trim())))?;
            if let Some(s) = e.free_symbols().into_iter().next() {
                return Err(bad(format!(
                    "`{}` uses the name `{s}`; only numbers and pi are allowed",
                    b.trim()
                )));
            }
            let v = e
                .eval(&std::collections::HashMap::new())
                .map_err(|e| bad(format!("`{}` cannot be evaluated ({e})", b.trim())))?;
            if !v.is_finite() {
                return Err(bad(format!("`{}` = {v} is not finite", b.trim())));
            }
            Ok(v)
        };
        let (lo, hi) = (bound(lo)?, bound(hi)?);
        if lo > hi {
            return Err(bad(format!("lower bound {lo} exceeds upper bound {hi}")));
        }
        region[i] = Some((lo, hi));
    }

    let states = state_names.iter().map(|s| Symbol::new(s)).collect();
    let inputs = input_names.iter().map(|s| Symbol::new(s)).collect();
    Ok(SystemFile {
        system: ControlAffine::new(doc.name, states, inputs, f, g, outputs, params)?,
        region,
    })
}

/// The names an expression may see.
struct Scope<'a> {
    states: &'a [String],
    inputs: &'a [String],
    params: &'a [String],
    known: &'a [String],
}

struct Cx<'a> {
    src: &'a str,
    origin: &'a str,
}

impl Cx<'_> {
    /// An error at byte offset `at` of the file.
    fn err(&self, at: usize, problem: SystemFileProblem) -> PlantError {
        let (line, column) = line_col(self.src, at);
        PlantError::SystemFile {
            origin: self.origin.to_string(),
            line,
            column,
            problem,
        }
    }

    /// Parses one expression string and checks its symbols.
    fn expr(&self, s: &Spanned<String>, field: &str, scope: &Scope<'_>) -> Result<Expr, PlantError> {
        let text = s.get_ref();
        let e = brunovsky_sym::parse(text).map_err(|err| match err {
            SymError::ParseError {
                line,
                column,
                token,
                expected,
            } => {
                // `^` -> ^; a description (name `x1`, end of input) stays as it is
                let token = match token.strip_prefix('`').and_then(|t| t.strip_suffix('`')) {
                    Some(t) if !t.contains('`') => t.to_string(),
                    _ => token,
                };
                self.err(
                    self.offset_in(s, line, column),
                    SystemFileProblem::Expression { token, expected },
                )
            }
            SymError::UnknownFunction { name, line, column } => self.err(
                self.offset_in(s, line, column),
                SystemFileProblem::UnknownFunction { name },
            ),
            other => self.err(
                s.span().start,
                SystemFileProblem::InvalidExpression {
                    expression: text.clone(),
                    message: other.to_string(),
                },
            ),
        })?;
        for sym in e.free_symbols() {
            let name = sym.name();
            if scope.states.iter().any(|x| x == name) || scope.params.iter().any(|x| x == name) {
                continue;
            }
            let at = self.symbol_offset(s, name);
            let problem = if scope.inputs.iter().any(|x| x == name) {
                SystemFileProblem::InputInExpression {
                    name: name.to_string(),
                    field: field.to_string(),
                }
            } else {
                SystemFileProblem::UnknownSymbol {
                    name: name.to_string(),
                    field: field.to_string(),
                    known: scope.known.to_vec(),
                }
            };
            return Err(self.err(at, problem));
        }
        Ok(e)
    }

    /// The columns of `g`, from either accepted form.
    fn g_columns(
        &self,
        g: &Spanned<Vec<Spanned<GEntry>>>,
        n: usize,
        inputs: &[String],
        states: &[String],
        scope: &Scope<'_>,
    ) -> Result<Vec<Vec<Expr>>, PlantError> {
        let m = inputs.len();
        let entries = g.get_ref();
        let n_flat = entries
            .iter()
            .filter(|e| matches!(e.get_ref(), GEntry::Expr(_)))
            .count();
        let shape_err =
            |found: String| self.err(g.span().start, SystemFileProblem::GShape { inputs: m, found });
        if n_flat > 0 && n_flat < entries.len() {
            return Err(shape_err("a mixture of strings and lists".into()));
        }
        let rows_expected = format!("{n} (one per state: {})", states.join(", "));
        if !entries.is_empty() && n_flat == entries.len() {
            // flat SISO form
            if m != 1 {
                return Err(shape_err(format!("a flat list of {} strings", entries.len())));
            }
            if entries.len() != n {
                return Err(self.err(
                    g.span().start,
                    SystemFileProblem::WrongLength {
                        field: "dynamics.g".into(),
                        expected: rows_expected,
                        got: entries.len(),
                    },
                ));
            }
            let col = entries
                .iter()
                .enumerate()
                .map(|(i, e)| {
                    let GEntry::Expr(t) = e.get_ref() else {
                        unreachable!("checked flat")
                    };
                    self.expr(
                        &Spanned::new(e.span(), t.clone()),
                        &format!("dynamics.g[{i}]"),
                        scope,
                    )
                })
                .collect::<Result<Vec<_>, _>>()?;
            return Ok(vec![col]);
        }
        if entries.len() != m {
            return Err(self.err(
                g.span().start,
                SystemFileProblem::WrongLength {
                    field: "dynamics.g".into(),
                    expected: format!("{m} column(s) (one per input: {})", inputs.join(", ")),
                    got: entries.len(),
                },
            ));
        }
        entries
            .iter()
            .enumerate()
            .map(|(j, e)| {
                let GEntry::Column(col) = e.get_ref() else {
                    unreachable!("checked columns")
                };
                if col.len() != n {
                    return Err(self.err(
                        e.span().start,
                        SystemFileProblem::WrongLength {
                            field: format!("dynamics.g[{j}] (the column of input {})", inputs[j]),
                            expected: rows_expected.clone(),
                            got: col.len(),
                        },
                    ));
                }
                col.iter()
                    .enumerate()
                    .map(|(i, s)| self.expr(s, &format!("dynamics.g[{j}][{i}]"), scope))
                    .collect::<Result<Vec<_>, _>>()
            })
            .collect()
    }

    /// The file offset of (1-based) `line`, `column` inside the string `s`,
    /// when the string is written without escapes; otherwise the string's start.
    fn offset_in(&self, s: &Spanned<String>, line: usize, column: usize) -> usize {
        let Some(start) = self.content_start(s) else {
            return s.span().start;
        };
        let text = s.get_ref();
        let mut off = 0;
        for (i, l) in text.split('\n').enumerate() {
            if i + 1 == line {
                let col_bytes: usize = l
                    .chars()
                    .take(column.saturating_sub(1))
                    .map(char::len_utf8)
                    .sum::<usize>();
                return start + off + col_bytes;
            }
            off += l.len() + 1;
        }
        start + text.len()
    }

    /// The file offset of the first whole-identifier occurrence of `name` in `s`.
    fn symbol_offset(&self, s: &Spanned<String>, name: &str) -> usize {
        let text = s.get_ref();
        let (Some(start), Some(pos)) = (self.content_start(s), find_identifier(text, name)) else {
            return s.span().start;
        };
        start + pos
    }

    /// Where the characters of `s` begin in the file, if the literal holds
    /// them verbatim (no escape sequences).
    fn content_start(&self, s: &Spanned<String>) -> Option<usize> {
        let Range { start, end } = s.span();
        let raw = self.src.get(start..end)?;
        let mut content = start;
        if raw.starts_with("\"\"\"") || raw.starts_with("'''") {
            content += 3;
            let rest = &self.src[content..];
            if rest.starts_with("\r\n") {
                content += 2;
            } else if rest.starts_with('\n') {
                content += 1;
            }
        } else if raw.starts_with('"') || raw.starts_with('\'') {
            content += 1;
        }
        self.src
            .get(content..)?
            .starts_with(s.get_ref().as_str())
            .then_some(content)
    }
}

/// 1-based line and column (characters) of byte offset `at` in `src`.
fn is_ident_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_') && chars.all(is_ident_char)
}

/// Byte index of the first occurrence of identifier `name` in `text` not
/// preceded or followed by an identifier character.
fn find_identifier(text: &str, name: &str) -> Option<usize> {
    let mut from = 0;
    while let Some(i) = text[from..].find(name) {
        let i = from + i;
        let before_ok = text[..i].chars().next_back().is_none_or(|c| !is_ident_char(c));
        let after_ok = text[i + name.len()..]
            .chars()
            .next()
            .is_none_or(|c| !is_ident_char(c));
        if before_ok && after_ok {
            return Some(i);
        }
        from = i + name.len();
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identifiers_are_found_whole() {
        assert_eq!(find_identifier("x10 + x1", "x1"), Some(6));
        assert_eq!(find_identifier("1e3*e3", "e3"), Some(4));
        assert_eq!(find_identifier("ab", "a"), None);
        assert!(is_identifier("_a1"));
        assert!(!is_identifier("1a"));
        assert!(!is_identifier(""));
    }
}
