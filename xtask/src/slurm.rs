//! `cargo xtask slurm [--shards N]`: runs `deploy/slurm/submit.sh` on a real
//! Slurm (a single-node one is enough: `deploy/slurm/single-node.sh`) and
//! checks that the merged file is byte-identical to the unsharded run.
//!
//! Skipped, with a message and exit 0, where `sbatch` is not installed or no
//! controller answers `sinfo`; not part of CI. Steps: build the `brunovsky`
//! binary, submit a small RMRC sweep as an `N`-task array with its dependent
//! merge (`SUBMIT_WAIT=1`: wait for the merge), run the same sweep unsharded
//! with `-o`, compare the two files, print the job logs. Its files stay in
//! `target/xtask-slurm/<unix time>/`.

use std::path::Path;
use std::process::{Command, ExitCode};

use anyhow::{Context, Result, bail};

const USAGE: &str = "usage: cargo xtask slurm [--shards N]";

/// The sweep submitted: 2 laws x 5 x 5 configurations x 2 targets = 100 runs.
const SWEEP: [&str; 9] = [
    "rmrc",
    "--methods",
    "jinv,dls",
    "--q1=-pi..pi:5",
    "--q2=-pi..pi:5",
    "--targets",
    "0,1;1,1",
    "--tspan",
    "0:0.1:10",
];

fn shards(args: &[String]) -> Result<usize> {
    match args {
        [] => Ok(4),
        [flag, n] if flag == "--shards" => n
            .parse::<usize>()
            .ok()
            .filter(|&n| (1..=1000).contains(&n))
            .with_context(|| format!("`--shards {n}`: expected a whole number 1 to 1000; {USAGE}")),
        _ => bail!("unknown arguments {args:?}; {USAGE}"),
    }
}

/// Whether `cmd args` runs and exits 0.
fn answers(cmd: &str, args: &[&str]) -> Option<String> {
    let out = Command::new(cmd).args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).into_owned())
}

fn run(root: &Path, n: usize) -> Result<bool> {
    let Some(version) = answers("sbatch", &["--version"]) else {
        println!(
            "xtask slurm: skipped: `sbatch` is not installed (Debian: apt-get install slurm-wlm, then \
             deploy/slurm/single-node.sh on a scratch machine)"
        );
        return Ok(true);
    };
    let nodes = answers("sinfo", &["-h", "-o", "%T"]).unwrap_or_default();
    if !nodes
        .lines()
        .any(|s| ["idle", "mixed", "allocated"].iter().any(|u| s.starts_with(u)))
    {
        println!(
            "xtask slurm: skipped: {} is installed but no Slurm controller answers with a usable node \
             (`sinfo` says {:?}); start one with deploy/slurm/single-node.sh",
            version.trim(),
            nodes.trim()
        );
        return Ok(true);
    }
    println!(
        "xtask slurm: {} with node(s) {}",
        version.trim(),
        nodes.split_whitespace().collect::<Vec<_>>().join(",")
    );
    let status = Command::new(env!("CARGO"))
        .args(["build", "-p", "brunovsky-cli", "--bin", "brunovsky"])
        .current_dir(root)
        .status()
        .context("cannot run cargo build")?;
    if !status.success() {
        bail!("cargo build -p brunovsky-cli failed");
    }
    let target = std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| root.join("target"), Into::into);
    let bin = target.join("debug/brunovsky");
    let stamp = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let dir = target.join(format!("xtask-slurm/{stamp}"));
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let started = std::time::Instant::now();
    let submit = Command::new("bash")
        .arg(root.join("deploy/slurm/submit.sh"))
        .arg(&dir)
        .args(SWEEP)
        .env("BRUNOVSKY", &bin)
        .env("SHARDS", n.to_string())
        .env("SUBMIT_WAIT", "1")
        .current_dir(root)
        .status()
        .context("cannot run deploy/slurm/submit.sh")?;
    let elapsed = started.elapsed().as_secs_f64();
    let mut logs: Vec<_> = std::fs::read_dir(dir.join("logs"))
        .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    logs.sort();
    for l in &logs {
        let text = std::fs::read_to_string(l).unwrap_or_default();
        println!("--- {} ({} bytes)", l.display(), text.len());
        print!("{text}");
    }
    if !submit.success() {
        bail!(
            "submit.sh failed ({submit}); logs above, files in {}",
            dir.display()
        );
    }
    let full = dir.join("full.csv");
    let local = Command::new(&bin)
        .arg("sweep")
        .args(SWEEP)
        .args(["--quiet", "-o"])
        .arg(&full)
        .status()
        .context("cannot run the unsharded sweep")?;
    if !local.success() {
        bail!("the unsharded sweep failed ({local})");
    }
    let merged = std::fs::read(dir.join("sweep.csv")).context("the merge job wrote no sweep.csv")?;
    let expected = std::fs::read(&full)?;
    let header = String::from_utf8_lossy(&merged)
        .lines()
        .next()
        .unwrap_or("")
        .to_string();
    println!("merged: {header}");
    if merged == expected {
        println!(
            "xtask slurm: {n} array tasks + merge in {elapsed:.1} s; {} ({} bytes, {} rows) is byte-identical \
             to the unsharded run",
            dir.join("sweep.csv").display(),
            merged.len(),
            String::from_utf8_lossy(&merged).lines().count().saturating_sub(2)
        );
        Ok(true)
    } else {
        println!(
            "xtask slurm: the merged file differs from the unsharded run: diff {} {}",
            dir.join("sweep.csv").display(),
            full.display()
        );
        Ok(false)
    }
}

/// Entry point from `main.rs`: 0 when identical or skipped, 1 when different, 2 on bad arguments or a failure.
pub fn main(root: &Path, args: &[String]) -> ExitCode {
    let n = match shards(args) {
        Ok(n) => n,
        Err(e) => {
            eprintln!("xtask slurm: {e}");
            return ExitCode::from(2);
        }
    };
    match run(root, n) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            eprintln!("xtask slurm: {e:#}");
            ExitCode::from(2)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_counts_parse() {
        assert_eq!(shards(&[]).unwrap(), 4);
        assert_eq!(shards(&["--shards".into(), "7".into()]).unwrap(), 7);
        assert!(shards(&["--shards".into(), "0".into()]).is_err());
        assert!(shards(&["--bogus".into()]).is_err());
    }
}
