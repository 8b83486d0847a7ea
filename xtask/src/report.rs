//! `cargo xtask report [--out DIR] [--quick] [--release]`: builds the report by running
//! `cargo run -p brunovsky-report -- <args>` from the workspace root and propagates its exit
//! status. A relative `--out` is taken relative to the directory `cargo xtask` was started in.
//!
//! The report builds in the dev profile, whose dependencies are optimized (`opt-level = 3`, the
//! workspace's `[profile.dev.package."*"]`) and whose features agree with the tests' and the
//! CLI's (`crates/brunovsky-workspace-hack`): one build of the dependencies then serves `cargo
//! xtask report`, `cargo test --workspace` and `cargo run -p brunovsky-cli`. The report never
//! times anything itself, so the profile changes how long it runs, not what it says.
//! `--release` builds it in the release profile instead (its own build of every dependency).

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

use anyhow::{Context, Result, bail};

const USAGE: &str = "usage: cargo xtask report [--out DIR] [--quick] [--release]";

/// The arguments forwarded to the report binary.
#[derive(Debug, PartialEq)]
struct Args {
    out: Option<PathBuf>,
    quick: bool,
    release: bool,
}

fn parse(args: &[String], cwd: &Path) -> Result<Args> {
    let mut out = None;
    let mut quick = false;
    let mut release = false;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--quick" => quick = true,
            "--release" => release = true,
            "--out" => match it.next() {
                Some(d) if !d.starts_with("--") => out = Some(cwd.join(d)),
                _ => bail!("`--out` needs a directory; {USAGE}"),
            },
            s if s.starts_with("--out=") => out = Some(cwd.join(&s["--out=".len()..])),
            other => bail!("unknown argument `{other}`; {USAGE}"),
        }
    }
    Ok(Args { out, quick, release })
}

/// Entry point from `main.rs`: bad arguments exit 2, a failing report exits with its status.
pub fn main(root: &Path, args: &[String]) -> ExitCode {
    let cwd = std::env::current_dir().unwrap_or_else(|_| root.to_path_buf());
    let parsed = match parse(args, &cwd) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("xtask report: {e:#}");
            return ExitCode::from(2);
        }
    };
    match run(root, &parsed) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("xtask report: {e:#}");
            ExitCode::from(1)
        }
    }
}

fn run(root: &Path, args: &Args) -> Result<ExitCode> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = Command::new(&cargo);
    let profile: &[&str] = if args.release { &["--release"] } else { &[] };
    cmd.current_dir(root)
        .arg("run")
        .args(profile)
        .args(["-p", "brunovsky-report", "--"]);
    if let Some(out) = &args.out {
        cmd.arg("--out").arg(out);
    }
    if args.quick {
        cmd.arg("--quick");
    }
    let status = cmd.status().with_context(|| {
        format!(
            "running `{cargo} run {}-p brunovsky-report`",
            if args.release { "--release " } else { "" }
        )
    })?;
    Ok(match status.code() {
        Some(0) => ExitCode::SUCCESS,
        Some(c) => ExitCode::from(u8::try_from(c).unwrap_or(1)),
        None => {
            eprintln!("xtask report: the report was stopped by a signal");
            ExitCode::from(1)
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(v: &[&str]) -> Vec<String> {
        v.iter().map(|x| x.to_string()).collect()
    }

    #[test]
    fn parses_and_absolutizes() {
        let cwd = Path::new("/w");
        assert_eq!(
            parse(&s(&[]), cwd).unwrap(),
            Args {
                out: None,
                quick: false,
                release: false
            }
        );
        let a = parse(&s(&["--quick", "--out", "r"]), cwd).unwrap();
        assert_eq!(
            a,
            Args {
                out: Some(PathBuf::from("/w/r")),
                quick: true,
                release: false
            }
        );
        assert_eq!(
            parse(&s(&["--out=/abs"]), cwd).unwrap().out,
            Some(PathBuf::from("/abs"))
        );
        assert!(parse(&s(&["--release"]), cwd).unwrap().release);
    }

    #[test]
    fn rejects_unknown_and_missing_values() {
        let cwd = Path::new("/w");
        assert!(
            parse(&s(&["--fast"]), cwd)
                .unwrap_err()
                .to_string()
                .contains("--fast")
        );
        assert!(parse(&s(&["--out"]), cwd).is_err());
        assert!(parse(&s(&["--out", "--quick"]), cwd).is_err());
    }
}
