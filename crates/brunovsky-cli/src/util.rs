//! Shared pieces of the subcommands: formats, loading, expression arguments.

use brunovsky_lie::ControlAffine;
use brunovsky_sym::Expr;
use serde_json::Value;

use crate::error::{CliError, Result};

/// Output formats (not every command writes every one).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Plain text for a person.
    Text,
    /// JSON for a script.
    Json,
    /// LaTeX formulas.
    Latex,
    /// Markdown.
    Markdown,
    /// Comma-separated values (trajectories, sweeps).
    Csv,
}

impl Format {
    /// The name on the command line (`text`, `json`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Format::Text => "text",
            Format::Json => "json",
            Format::Latex => "latex",
            Format::Markdown => "markdown",
            Format::Csv => "csv",
        }
    }
}

/// The formats `analyze` prints (a multi-input system: all but latex).
pub const ANALYZE_FORMATS: &[Format] = &[Format::Text, Format::Json, Format::Latex, Format::Markdown];
/// The formats `check` prints.
pub const CHECK_FORMATS: &[Format] = &[Format::Text, Format::Json];
/// The formats `linearize` prints.
pub const LINEARIZE_FORMATS: &[Format] = &[Format::Text, Format::Json, Format::Markdown];
/// The formats `simulate` prints: the trajectory (csv) or the summary (json, text).
pub const SIMULATE_FORMATS: &[Format] = &[Format::Json, Format::Csv, Format::Text];
/// The formats `rmrc` prints.
pub const RMRC_FORMATS: &[Format] = &[Format::Text, Format::Json, Format::Csv];
/// The formats `robot` prints (csv only for `--elastic --simulate`).
pub const ROBOT_FORMATS: &[Format] = &[Format::Text, Format::Json, Format::Csv];
/// The formats of the sweeps' tables.
pub const SWEEP_FORMATS: &[Format] = &[Format::Csv, Format::Json];

/// The clap parser of a command's `--format`: exactly the formats in `allowed`, which `--help`
/// lists (clap rejects any other with the list of these).
pub fn formats(allowed: &'static [Format]) -> impl clap::builder::TypedValueParser<Value = Format> {
    use clap::ValueEnum;
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(allowed.iter().filter_map(|f| f.to_possible_value()))
        .map(|s: String| Format::from_str(&s, false).expect("the parser admits only the listed formats"))
}

/// `text, json or csv`: the names of `formats` for a message.
pub fn names(formats: &[Format]) -> String {
    let n: Vec<&str> = formats.iter().map(|f| f.name()).collect();
    match n.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        _ => n.join(""),
    }
}

/// A number for a message: six significant digits, trailing zeros dropped (`3.14159`, `0.5`,
/// `-2`), and scientific notation outside `1e-4 <= |v| < 1e6` (`2.23607e-9`); non-finite values
/// as Rust prints them.
pub fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{}", if v == 0.0 { 0.0 } else { v });
    }
    let a = v.abs();
    if (1e-4..1e6).contains(&a) {
        let decimals = (5 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.decimals$}");
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        };
        if s == "-0" { "0".into() } else { s }
    } else {
        let s = format!("{v:.5e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.')
        } else {
            m
        };
        format!("{m}e{e}")
    }
}

/// Loads a system file (errors name the file, line and column).
pub fn load(path: &str) -> Result<ControlAffine> {
    Ok(brunovsky_plants::load_system(path)?)
}

/// Loads a system file with its `[region]` (one interval or `None` per state).
pub fn load_file(path: &str) -> Result<brunovsky_plants::SystemFile> {
    Ok(brunovsky_plants::load_system_file(path)?)
}

/// Parses an expression given on the command line and checks that it uses
/// only the system's states and parameters.
pub fn parse_expr_for(sys: &ControlAffine, arg: &str, text: &str) -> Result<Expr> {
    let e = brunovsky_sym::parse(text).map_err(|err| CliError::arg(arg, format!("`{text}`: {err}")))?;
    for s in e.free_symbols() {
        if !sys.states().contains(&s) && !sys.params().contains_key(&s) {
            let names: Vec<&str> = sys.states().iter().map(|s| s.name()).collect();
            return Err(CliError::arg(
                arg,
                format!(
                    "`{s}` is neither a state ({}) nor a parameter of `{}`",
                    names.join(", "),
                    sys.name()
                ),
            ));
        }
    }
    Ok(e)
}

/// Expressions as a JSON list of parseable strings.
pub fn exprs_json(es: &[Expr]) -> Value {
    Value::Array(es.iter().map(expr_json).collect())
}

/// Expressions whose text would be longer than this are written as `null` in JSON (their
/// size is in `sizes`, the tuple in the let-bound `tuple_let`).
pub const JSON_EXPR_CHARS: usize = 100_000;

/// One expression as its parseable text, or `null` when the text would exceed
/// [`JSON_EXPR_CHARS`] characters.
pub fn expr_json(e: &Expr) -> Value {
    if brunovsky_sym::text_exceeds(e, JSON_EXPR_CHARS) {
        Value::Null
    } else {
        Value::String(e.to_text())
    }
}

/// Fails unless every parameter of `sys` has a number (`needed_for` says why).
pub fn require_numbers(sys: &ControlAffine, needed_for: &str) -> Result<()> {
    if let Some((p, _)) = sys.params().iter().find(|(_, v)| v.is_none()) {
        return Err(CliError::Analysis(format!(
            "`{}`: parameter `{p}` is symbolic; {needed_for} needs a number for it in [params]",
            sys.name()
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_in_messages_have_six_significant_digits() {
        assert_eq!(num(std::f64::consts::PI), "3.14159");
        assert_eq!(num(-std::f64::consts::PI), "-3.14159");
        assert_eq!(num(0.5), "0.5");
        assert_eq!(num(-2.0), "-2");
        assert_eq!(num(0.0), "0");
        assert_eq!(num(-0.0), "0");
        assert_eq!(num(123456.0), "123456");
        assert_eq!(num(0.000_1), "0.0001");
        assert_eq!(num(2.236_067_977_499_789_7e-9), "2.23607e-9");
        assert_eq!(num(1.5e7), "1.5e7");
        assert_eq!(num(f64::INFINITY), "inf");
    }

    #[test]
    fn format_lists_read_as_a_sentence() {
        assert_eq!(names(ROBOT_FORMATS), "text, json or csv");
        assert_eq!(names(SIMULATE_FORMATS), "json, csv or text");
        assert_eq!(names(&[Format::Csv]), "csv");
    }
}
