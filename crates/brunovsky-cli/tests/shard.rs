//! Sweeps beyond one machine, end to end: shard processes run with each
//! scheduler's array variables (`--shard auto`), their `-o` files merged with
//! `sweep merge`, byte-identical to the unsharded run; missing, duplicated,
//! mixed and damaged shards refused with one readable line.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};

// every variable `--shard auto` reads: cleared in each child, so that a test
// run inside a real array job sees only what the test sets
use brunovsky_control::SCHEDULER_VARIABLES;

/// 2 laws x 3 x 3 configurations x 2 targets = 36 runs.
const RMRC: [&str; 9] = [
    "sweep",
    "rmrc",
    "--methods",
    "jinv,dls",
    "--q1=-1..1:3",
    "--q2=0.5..2:3",
    "--targets",
    "0,1;1,1",
    "--quiet",
];

mod common;

/// A fresh directory under the target dir (removed by the test that made it).
fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("shard-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn command(args: &[&str], env: &[(&str, String)]) -> Command {
    let mut c = common::command(args);
    for v in SCHEDULER_VARIABLES {
        c.env_remove(v);
    }
    for (k, v) in env {
        c.env(k, v);
    }
    c
}

fn run(args: &[&str], env: &[(&str, String)]) -> Output {
    command(args, env).output().expect("the brunovsky binary runs")
}

fn ok(out: &Output, what: &str) {
    assert_eq!(
        out.status.code(),
        Some(0),
        "{what}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Exit 2 with one readable line naming every one of `culprits`, never a panic.
fn fails_naming(out: &Output, culprits: &[&str]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "should exit 2; stderr: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    for c in culprits {
        assert!(err.contains(c), "stderr should name `{c}`: {err}");
    }
}

fn s(p: &Path) -> String {
    p.to_string_lossy().into_owned()
}

/// The environment of array task `k` of `n` for each scheduler, as it sets it.
#[derive(Clone, Copy, Debug)]
enum Sched {
    /// `sbatch --array=1-(2n-1):2`: ids 1, 3, 5, …
    Slurm,
    /// An Indexed Job of `n` completions (`--shards n`).
    Kubernetes,
    /// An AWS Batch array of size `n`.
    Aws,
    /// GNU parallel, `--shard {}/n ::: 0 … n-1` (no variables).
    Parallel,
}

fn task(sched: Sched, k: usize, n: usize) -> (Vec<String>, Vec<(&'static str, String)>) {
    match sched {
        Sched::Slurm => (
            vec!["--shard".into(), "auto".into()],
            vec![
                ("SLURM_ARRAY_TASK_ID", (1 + 2 * k).to_string()),
                ("SLURM_ARRAY_TASK_MIN", "1".into()),
                ("SLURM_ARRAY_TASK_MAX", (1 + 2 * (n - 1)).to_string()),
                ("SLURM_ARRAY_TASK_STEP", "2".into()),
                ("SLURM_ARRAY_TASK_COUNT", n.to_string()),
            ],
        ),
        Sched::Kubernetes => (
            vec!["--shard".into(), "auto".into(), "--shards".into(), n.to_string()],
            vec![("JOB_COMPLETION_INDEX", k.to_string())],
        ),
        Sched::Aws => (
            vec!["--shard".into(), "auto".into()],
            vec![
                ("AWS_BATCH_JOB_ARRAY_INDEX", k.to_string()),
                ("AWS_BATCH_JOB_ARRAY_SIZE", n.to_string()),
            ],
        ),
        Sched::Parallel => (vec!["--shard".into(), format!("{k}/{n}")], vec![]),
    }
}

/// Runs `n` shard processes of `base` at once (as an array would), each
/// writing `dir/shard-k.EXT`, and returns the files.
fn shards(base: &[&str], sched: Sched, n: usize, dir: &Path, ext: &str) -> Vec<PathBuf> {
    let files: Vec<PathBuf> = (0..n).map(|k| dir.join(format!("shard-{k}.{ext}"))).collect();
    let children: Vec<Child> = (0..n)
        .map(|k| {
            let (extra, env) = task(sched, k, n);
            let f = s(&files[k]);
            let mut args: Vec<&str> = base.to_vec();
            args.extend(extra.iter().map(String::as_str));
            args.extend(["--threads", "1", "-o", &f]);
            command(&args, &env)
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .expect("the brunovsky binary starts")
        })
        .collect();
    for (k, c) in children.into_iter().enumerate() {
        let out = c.wait_with_output().unwrap();
        ok(&out, &format!("{sched:?} shard {k}/{n}"));
        assert!(out.stdout.is_empty(), "-o writes nothing on stdout");
    }
    files
}

/// Merges `files` (in reverse order: the merge orders by index) into `out`.
fn merge(files: &[PathBuf], out: &Path) -> Output {
    let mut args = vec!["sweep".to_string(), "merge".into()];
    args.extend(files.iter().rev().map(|f| s(f)));
    args.extend(["-o".into(), s(out)]);
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    run(&refs, &[])
}

/// The unsharded run, to `dir/full.EXT` and to stdout.
fn unsharded(base: &[&str], dir: &Path, ext: &str) -> (Vec<u8>, Vec<u8>) {
    let full = dir.join(format!("full.{ext}"));
    let f = s(&full);
    let to_file = run(&[base, &["-o", &f]].concat(), &[]);
    ok(&to_file, "unsharded -o");
    let to_stdout = run(base, &[]);
    ok(&to_stdout, "unsharded stdout");
    (std::fs::read(&full).unwrap(), to_stdout.stdout)
}

fn assert_merge_identical(base: &[&str], scheds: &[(Sched, usize)], ext: &str, name: &str) {
    let dir = scratch(name);
    let (full, stdout) = unsharded(base, &dir, ext);
    // the file is the stdout table behind one header line
    let header_end = full.iter().position(|&b| b == b'\n').unwrap() + 1;
    assert_eq!(&full[header_end..], &stdout[..], "{name}: file body = stdout");
    for &(sched, n) in scheds {
        let sub = dir.join(format!("{sched:?}-{n}"));
        std::fs::create_dir_all(&sub).unwrap();
        let files = shards(base, sched, n, &sub, ext);
        let merged = sub.join(format!("merged.{ext}"));
        ok(
            &merge(&files, &merged),
            &format!("{name}: merge of {sched:?} x {n}"),
        );
        assert!(
            std::fs::read(&merged).unwrap() == full,
            "{name}: {sched:?} x {n} merged differs from the unsharded run"
        );
        // only the shards and the merge: no temporary file left behind
        let mut names: Vec<String> = std::fs::read_dir(&sub)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names.len(), n + 1, "{names:?}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn each_schedulers_shards_merge_to_the_unsharded_csv() {
    assert_merge_identical(
        &RMRC,
        &[
            (Sched::Slurm, 4),
            (Sched::Kubernetes, 3),
            (Sched::Aws, 2),
            (Sched::Parallel, 5),
        ],
        "csv",
        "csv",
    );
}

#[test]
fn json_lines_and_pole_sweeps_merge_too() {
    assert_merge_identical(
        &[&RMRC[..], &["--format", "json"]].concat(),
        &[(Sched::Slurm, 3)],
        "json",
        "json",
    );
    let poles = [
        "sweep",
        "poles",
        "systems/pendulum.toml",
        "--x0",
        "0.5,0",
        "--poles",
        "-1,-2",
        "--scale",
        "0.5..2:5",
        "--t-end",
        "10",
        "--quiet",
    ];
    assert_merge_identical(&poles, &[(Sched::Kubernetes, 2), (Sched::Aws, 3)], "csv", "poles");
}

#[test]
fn random_samples_take_their_seeds_from_the_global_index() {
    let base = [&RMRC[..], &["--samples", "7", "--seed", "3"]].concat();
    assert_merge_identical(
        &base,
        &[(Sched::Parallel, 3), (Sched::Slurm, 2)],
        "csv",
        "samples",
    );
    // the configurations are random: another seed moves them
    let a = run(&base, &[]);
    let b = run(&[&RMRC[..], &["--samples", "7", "--seed", "4"]].concat(), &[]);
    ok(&a, "seed 3");
    ok(&b, "seed 4");
    assert_ne!(a.stdout, b.stdout);
    let rows = String::from_utf8_lossy(&a.stdout).lines().count();
    assert_eq!(rows, 1 + 2 * 7 * 2, "header + methods x samples x targets");
}

#[test]
fn missing_duplicated_mixed_and_damaged_shards_are_refused() {
    let dir = scratch("refused");
    let files = shards(&RMRC, Sched::Parallel, 4, &dir, "csv");
    let out = dir.join("merged.csv");
    // shard 2 missing, shard 0 twice
    let given = [
        files[0].clone(),
        files[1].clone(),
        files[3].clone(),
        files[0].clone(),
    ];
    fails_naming(
        &merge(&given, &out),
        &[
            "missing shard(s) 2",
            &format!("shard 0 in {}, {}", s(&files[0]), s(&files[0])),
        ],
    );
    // a shard of another sweep (another tolerance): both files named
    let other = dir.join("other.csv");
    let o = run(
        &[&RMRC[..], &["--tol", "1e-4", "--shard", "2/4", "-o", &s(&other)]].concat(),
        &[],
    );
    ok(&o, "the other sweep");
    let mixed = [
        files[0].clone(),
        files[1].clone(),
        other.clone(),
        files[3].clone(),
    ];
    fails_naming(
        &merge(&mixed, &out),
        &["different sweeps", &s(&other), &s(&files[3])],
    );
    // another shard count of the same sweep
    let three = dir.join("three.csv");
    ok(
        &run(&[&RMRC[..], &["--shard", "0/3", "-o", &s(&three)]].concat(), &[]),
        "3 shards",
    );
    fails_naming(
        &merge(&[files[0].clone(), three.clone()], &out),
        &["different sweeps", "3 shard(s)", "4 shard(s)"],
    );
    // a truncated shard, a shard with a row removed, a file that is not a shard
    let text = std::fs::read_to_string(&files[1]).unwrap();
    let cut = dir.join("cut.csv");
    std::fs::write(&cut, &text[..text.len() - 5]).unwrap();
    let all = [files[0].clone(), cut.clone(), files[2].clone(), files[3].clone()];
    fails_naming(&merge(&all, &out), &[&s(&cut), "truncated"]);
    let short: String = text.lines().take(3).map(|l| format!("{l}\n")).collect();
    std::fs::write(&cut, short).unwrap();
    fails_naming(&merge(&all, &out), &[&s(&cut), "rows=9", "1 rows"]);
    let plain = dir.join("plain.csv");
    std::fs::write(&plain, &run(&RMRC, &[]).stdout).unwrap();
    fails_naming(
        &merge(std::slice::from_ref(&plain), &out),
        &[&s(&plain), "not a sweep shard header"],
    );
    assert!(
        !out.exists(),
        "no merged file is written when the merge is refused"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn shard_auto_names_what_is_missing_or_wrong() {
    let auto = [&RMRC[..], &["--shard", "auto"]].concat();
    fails_naming(
        &run(&auto, &[]),
        &[
            "--shard auto",
            "SLURM_ARRAY_TASK_ID",
            "JOB_COMPLETION_INDEX",
            "AWS_BATCH_JOB_ARRAY_INDEX",
        ],
    );
    fails_naming(
        &run(&auto, &[("JOB_COMPLETION_INDEX", "1".into())]),
        &["JOB_COMPLETION_INDEX=1", "--shards N"],
    );
    // sbatch --array=1,3,8: not one range
    let irregular = [
        ("SLURM_ARRAY_TASK_ID", "3".to_string()),
        ("SLURM_ARRAY_TASK_MIN", "1".into()),
        ("SLURM_ARRAY_TASK_MAX", "8".into()),
        ("SLURM_ARRAY_TASK_STEP", "1".into()),
        ("SLURM_ARRAY_TASK_COUNT", "3".into()),
    ];
    fails_naming(&run(&auto, &irregular), &["SLURM_ARRAY_TASK_ID", "one range"]);
    fails_naming(
        &run(
            &[&auto[..], &["--shards", "3"]].concat(),
            &[
                ("AWS_BATCH_JOB_ARRAY_INDEX", "0".into()),
                ("AWS_BATCH_JOB_ARRAY_SIZE", "2".into()),
            ],
        ),
        &["--shards 3", "2 tasks"],
    );
    fails_naming(
        &run(&[&RMRC[..], &["--shards", "3"]].concat(), &[]),
        &["--shards"],
    );
    fails_naming(
        &run(&[&RMRC[..], &["-o", "no/such/dir/out.csv"]].concat(), &[]),
        &["no/such/dir/out.csv"],
    );
}
