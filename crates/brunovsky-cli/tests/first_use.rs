//! What a new user meets first: strict robot files and joint-limit warnings, each subcommand's
//! `--format` limited to what it prints (and `--help` listing only those), clap's suggestions
//! kept, empty numbers named, numbers in messages to a readable precision.

mod common;
use common::{run, text};

/// Exit 2 with one line on stderr containing every needle (and none of `absent`), nothing on
/// stdout, no panic.
#[track_caller]
fn fails_naming(args: &[&str], needles: &[&str], absent: &[&str]) -> String {
    let out = run(args);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(
        out.status.code(),
        Some(2),
        "{args:?} should exit 2; stderr: {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.lines().count(), 1, "{args:?}: one line: {err}");
    assert!(out.stdout.is_empty(), "{args:?}: nothing on stdout");
    for n in needles {
        assert!(err.contains(n), "{args:?}: `{err}` should contain `{n}`");
    }
    for a in absent {
        assert!(!err.contains(a), "{args:?}: `{err}` should not contain `{a}`");
    }
    err
}

fn temp_file(name: &str, text: &str) -> String {
    let p = std::env::temp_dir().join(format!("brunovsky-first-use-{}-{name}", std::process::id()));
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

fn planar3r() -> String {
    std::fs::read_to_string(common::root().join("robots/planar3r.toml")).unwrap()
}

#[test]
fn a_four_entry_gravity_is_rejected_naming_the_key() {
    let f = temp_file(
        "gravity4.toml",
        &planar3r().replacen("gravity = [0, -9.81, 0]", "gravity = [0, 0, -9.81, 0]", 1),
    );
    fails_naming(
        &["robot", &f, "--q", "0,0,0"],
        &["`gravity`", "4 entries", "exactly 3", ":11:"],
        &[],
    );
    let f = temp_file(
        "com4.toml",
        &planar3r().replacen("com = [-0.5, 0, 0]", "com = [-0.5, 0, 0, 0]", 1),
    );
    fails_naming(
        &["robot", &f, "--q", "0,0,0"],
        &["joint 1", "`com`", "4 entries", "exactly 3"],
        &[],
    );
}

#[test]
fn a_joint_outside_its_limits_gets_a_warning() {
    // planar3r's limits are [-pi, pi]: joint 2 at 4 rad is outside, the others inside
    let out = run(&["robot", "robots/planar3r.toml", "--q", "0,4,-1"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert_eq!(err.lines().count(), 1, "one warning: {err}");
    assert!(
        err.contains("warning") && err.contains("joint 2 = 4 rad") && err.contains("[-3.14159, 3.14159] rad"),
        "{err}"
    );
    assert!(!out.stdout.is_empty(), "the model is still evaluated");
    // inside the limits: no warning
    let out = run(&["robot", "robots/planar3r.toml", "--q", "0,pi,-pi"]);
    assert_eq!(out.status.code(), Some(0));
    assert!(out.stderr.is_empty(), "{}", String::from_utf8_lossy(&out.stderr));
}

/// The `[possible values: ...]` of `--format` in a subcommand's `--help`.
fn help_formats(cmd: &[&str]) -> Vec<String> {
    let mut args = cmd.to_vec();
    args.push("--help");
    let help = text(&args);
    let at = help
        .find("--format")
        .unwrap_or_else(|| panic!("{cmd:?} --help has --format"));
    let rest = &help[at..];
    let list = rest
        .find("[possible values: ")
        .map(|i| &rest[i + "[possible values: ".len()..])
        .and_then(|r| r.split(']').next())
        .map(|l| l.split(',').map(|s| s.trim().to_string()).collect());
    // long help lists the values one per line: `- text: ...`
    list.unwrap_or_else(|| {
        rest.lines()
            .skip(1)
            .take_while(|l| !l.trim_start().starts_with("--") && !l.trim_start().starts_with("-h"))
            .filter_map(|l| l.trim().strip_prefix("- "))
            .map(|l| l.split(':').next().unwrap().trim().to_string())
            .collect()
    })
}

#[test]
fn each_subcommand_lists_and_accepts_only_its_formats() {
    let cases: &[(&[&str], &[&str])] = &[
        (&["analyze"], &["text", "json", "latex", "markdown"]),
        (&["check"], &["text", "json"]),
        (&["linearize"], &["text", "json", "markdown"]),
        (&["simulate"], &["json", "csv", "text"]),
        (&["rmrc"], &["text", "json", "csv"]),
        (&["robot"], &["text", "json", "csv"]),
        (&["sweep", "rmrc"], &["csv", "json"]),
        (&["sweep", "poles"], &["csv", "json"]),
    ];
    for (cmd, formats) in cases {
        assert_eq!(help_formats(cmd), *formats, "{cmd:?} --help");
    }
    // a format a command does not print is refused before anything runs, with the list
    fails_naming(
        &[
            "simulate",
            "systems/flexible_joint.toml",
            "--x0",
            "0,0,0,0",
            "--poles",
            "-1,-2,-3,-4",
            "--t-end",
            "1",
            "--format",
            "latex",
        ],
        &["'latex'", "--format", "json, csv, text"],
        &[],
    );
    fails_naming(
        &["robot", "robots/planar3r.toml", "--q", "0,0,0", "--format", "csv"],
        &[
            "--format",
            "text or json",
            "csv only for an --elastic --simulate run",
        ],
        &["Csv"],
    );
    fails_naming(
        &[
            "check",
            "systems/flexible_joint.toml",
            "x.toml",
            "--format",
            "markdown",
        ],
        &["'markdown'", "text, json"],
        &[],
    );
}

#[test]
fn clap_suggestions_are_kept() {
    fails_naming(
        &["analyze", "systems/pendulum.toml", "--formt", "json"],
        &[
            "unexpected argument '--formt'",
            "did you mean '--format'?",
            "(see --help)",
        ],
        &["Usage:"],
    );
    fails_naming(&["analyse"], &["'analyse'", "did you mean 'analyze'?"], &[]);
}

#[test]
fn an_empty_bound_is_named() {
    fails_naming(
        &["analyze", "systems/pendulum.toml", "--box", "theta=0.5.."],
        &["--box", "upper bound of `theta` is empty"],
        &["``"],
    );
    fails_naming(
        &["linearize", "systems/pendulum.toml", "--box", "theta=..1"],
        &["--box", "lower bound of `theta` is empty"],
        &["``"],
    );
}

#[test]
fn an_unpaired_complex_pole_names_the_tolerance_readably() {
    let err = fails_naming(
        &[
            "simulate",
            "systems/flexible_joint.toml",
            "--x0",
            "0,0,0,0",
            "--poles",
            "-1+2i,-1-3i,-3,-4",
            "--t-end",
            "1",
        ],
        &["conjugate", "matched within"],
        &[],
    );
    let within = err.split("matched within ").nth(1).unwrap();
    let number = within.split(')').next().unwrap();
    assert!(number.len() <= 8, "`{number}` should be a short number");
    number.parse::<f64>().expect("a number");
}
