//! `cargo xtask features`: checks that the binaries resolve their dependencies' features as
//! `cargo test --workspace` does, so that the tests, `cargo xtask report` and `cargo run -p
//! brunovsky-cli` build every dependency once (crates/brunovsky-workspace-hack). It runs
//! `cargo tree` for the workspace with dev-dependencies and for each binary package alone, and
//! names every package whose features differ, with the features to enable in
//! `crates/brunovsky-workspace-hack/Cargo.toml`. Exit 0 when they agree, 1 when not.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::process::{Command, ExitCode};

use anyhow::{Context, Result, bail};

/// The packages run on their own (`cargo run -p`, `cargo xtask report`).
pub const BINARIES: [&str; 2] = ["brunovsky-cli", "brunovsky-report"];

/// Package (`name vX.Y.Z`) to its enabled features, from `cargo tree -f '{p}|{f}'` lines.
pub fn parse_tree(text: &str) -> BTreeMap<String, BTreeSet<String>> {
    let mut out: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for line in text.lines() {
        let line = line.trim().trim_end_matches(" (*)");
        let Some((pkg, features)) = line.split_once('|') else {
            continue;
        };
        let pkg = pkg.replace(" (proc-macro)", "");
        let pkg = pkg.split(" (").next().unwrap_or(&pkg).trim().to_string();
        out.entry(pkg)
            .or_default()
            .extend(features.split(',').filter(|f| !f.is_empty()).map(String::from));
    }
    out
}

/// The packages of `alone` whose features differ from `workspace`'s: (package, features only
/// the workspace enables, features only `alone` enables).
pub fn differences(
    workspace: &BTreeMap<String, BTreeSet<String>>,
    alone: &BTreeMap<String, BTreeSet<String>>,
) -> Vec<(String, Vec<String>, Vec<String>)> {
    alone
        .iter()
        .filter_map(|(pkg, f)| {
            let w = workspace.get(pkg)?;
            (w != f).then(|| {
                (
                    pkg.clone(),
                    w.difference(f).cloned().collect(),
                    f.difference(w).cloned().collect(),
                )
            })
        })
        .collect()
}

fn tree(root: &Path, args: &[&str]) -> Result<BTreeMap<String, BTreeSet<String>>> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(&cargo)
        .current_dir(root)
        .arg("tree")
        .args(args)
        .args(["-f", "{p}|{f}", "--prefix", "none"])
        .output()
        .with_context(|| format!("running `{cargo} tree`"))?;
    if !out.status.success() {
        bail!(
            "`cargo tree {}` failed: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr)
        );
    }
    Ok(parse_tree(&String::from_utf8_lossy(&out.stdout)))
}

/// Every difference between the workspace's test resolution and each binary's own, as lines.
pub fn check(root: &Path) -> Result<Vec<String>> {
    let ws = tree(root, &["--workspace", "-e", "normal,build,dev"])?;
    let mut lines = Vec::new();
    for bin in BINARIES {
        let alone = tree(root, &["-p", bin, "-e", "normal,build"])?;
        for (pkg, missing, extra) in differences(&ws, &alone) {
            let mut l = format!(
                "`cargo run -p {bin}` builds {pkg} with other features than `cargo test --workspace`"
            );
            if !missing.is_empty() {
                l.push_str(&format!(
                    "; enable {} in crates/brunovsky-workspace-hack",
                    missing.join(", ")
                ));
            }
            if !extra.is_empty() {
                l.push_str(&format!("; only it enables {}", extra.join(", ")));
            }
            lines.push(l);
        }
    }
    Ok(lines)
}

/// Entry point from `main.rs`.
pub fn main(root: &Path, args: &[String]) -> ExitCode {
    if !args.is_empty() {
        eprintln!("xtask features: takes no arguments");
        return ExitCode::from(2);
    }
    match check(root) {
        Ok(lines) if lines.is_empty() => {
            println!(
                "features agree: {} and the workspace's tests share every dependency build",
                BINARIES.join(", ")
            );
            ExitCode::SUCCESS
        }
        Ok(lines) => {
            for l in lines {
                eprintln!("xtask features: {l}");
            }
            ExitCode::from(1)
        }
        Err(e) => {
            eprintln!("xtask features: {e:#}");
            ExitCode::from(1)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trees_parse_and_differences_name_the_features() {
        let ws = parse_tree(
            "serde v1.0.0|alloc,derive,std\nsyn v2.0.0 (proc-macro)|full\nxtask v0.1.0 (/w/xtask)|\n",
        );
        let alone = parse_tree("serde v1.0.0|derive,std\nsyn v2.0.0|full\nnum v1.0.0 (*)|std\n");
        assert_eq!(ws["xtask v0.1.0"], BTreeSet::new());
        let d = differences(&ws, &alone);
        assert_eq!(
            d,
            vec![("serde v1.0.0".to_string(), vec!["alloc".to_string()], vec![])]
        );
    }

    /// The committed workspace hack is complete: the binaries alone resolve as the tests do.
    #[test]
    fn the_binaries_share_the_tests_dependency_builds() {
        let lines = check(&crate::project_root()).unwrap();
        assert!(lines.is_empty(), "{}", lines.join("\n"));
    }
}
