//! `brunovsky codegen`: the derived controller `u(x)`, `T(x)` and the plant's `f`, `g` as
//! self-contained C99 or `no_std` Rust source (`brunovsky_control::generate`).

use brunovsky_control::{CodegenOptions, Placement, generate, generate_folded, is_c_identifier};
use brunovsky_sym::Lang;

use crate::args;
use crate::error::{CliError, Result};
use crate::simulate::{choose_output, poles};
use crate::util::{load, require_numbers};

/// The language of `--lang`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LangArg {
    /// Rust that uses nothing outside `core` (a module for a `no_std` crate; the math through a `Math` trait).
    Rust,
    /// C99 with math.h only.
    C,
}

/// The arguments of `codegen`.
#[derive(clap::Args)]
pub struct CodegenArgs {
    /// The system file (single input).
    system: String,
    /// Poles of the linear loop, one per state: real (`-1`) or complex-conjugate pairs (`-1+2i,-1-2i`).
    #[arg(long, allow_hyphen_values = true, conflicts_with = "gains")]
    poles: Option<String>,
    /// The gain k of v = k^T z instead of poles (one per state; poles -1,-2,-3,-4 give -24,-50,-35,-10).
    #[arg(long, allow_hyphen_values = true)]
    gains: Option<String>,
    /// The linearizing output (else the file's, else the first found).
    #[arg(long, allow_hyphen_values = true)]
    output: Option<String>,
    /// The language.
    #[arg(long, value_enum)]
    lang: LangArg,
    /// C only: the prefix of the names (PREFIX_u, PREFIX_T, PREFIX_f, PREFIX_g); default: the system's name as a C identifier.
    #[arg(long, allow_hyphen_values = true)]
    prefix: Option<String>,
    /// Write the source to FILE (default: stdout).
    #[arg(long, allow_hyphen_values = true)]
    out: Option<String>,
    /// Fold the parameter values and the gain into the code (the library's own instructions for u,
    /// bit for bit; listed in the header comment) instead of named constants the code reads (and
    /// derived constants computed from them, so that code does the same operations per call).
    #[arg(long)]
    fold: bool,
}

/// Runs `codegen`: the source on stdout, or written to `--out` (then stdout is empty).
pub fn run(a: &CodegenArgs) -> Result<String> {
    let sys = load(&a.system)?;
    if sys.m() != 1 {
        return Err(CliError::Analysis(format!(
            "`{}` has {} inputs; codegen generates single-input controllers only (the library derives no multi-input state-feedback law to emit)",
            sys.name(),
            sys.m()
        )));
    }
    require_numbers(&sys, "codegen")?;
    let n = sys.n();
    let placement = match (&a.poles, &a.gains) {
        (Some(p), _) => {
            let p = poles("--poles", p)?;
            if p.len() != n {
                return Err(CliError::arg(
                    "--poles",
                    format!("expected {n} poles (one per state), got {}", p.len()),
                ));
            }
            Placement::Poles(p)
        }
        (None, Some(k)) => Placement::Gains(args::vector_n("--gains", k, n)?),
        (None, None) => {
            return Err(CliError::arg(
                "--poles",
                format!("missing: give {n} poles (`--poles -1,-2,...`) or {n} gains (`--gains ...`)"),
            ));
        }
    };
    let lang = match a.lang {
        LangArg::Rust => Lang::Rust,
        LangArg::C => Lang::C,
    };
    if let Some(p) = &a.prefix {
        if lang == Lang::Rust {
            return Err(CliError::arg(
                "--prefix",
                "applies to --lang c only; the Rust output is a module, named where it is included (`mod NAME;`)",
            ));
        }
        if !is_c_identifier(p) {
            return Err(CliError::arg(
                "--prefix",
                format!("`{p}` is not a C identifier; use letters, digits and _, not starting with a digit"),
            ));
        }
    }
    let h = choose_output(&sys, a.output.as_deref())?;
    let opts = CodegenOptions {
        lang,
        prefix: a.prefix.clone(),
    };
    let src = if a.fold {
        generate_folded(&sys, &h, &placement, &opts)?
    } else {
        generate(&sys, &h, &placement, &opts)?
    };
    match &a.out {
        Some(path) => {
            std::fs::write(path, &src).map_err(|e| CliError::File {
                path: path.clone(),
                message: format!("cannot write the generated source: {e}"),
            })?;
            Ok(String::new())
        }
        None => Ok(src),
    }
}
