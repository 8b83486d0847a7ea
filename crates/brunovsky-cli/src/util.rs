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
