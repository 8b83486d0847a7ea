//! The `brunovsky` binary over a corpus of malformed input: system files in `tests/corpus/`
//! (syntax errors, wrong rows, unknown symbols and functions, non-finite parameters, duplicate
//! names, an empty file, binary garbage, malformed claims files) and bad arguments (wrong
//! counts, reversed or degenerate time spans, unknown methods, unreachable targets, singular
//! starts, invalid gains and tolerances).
//!
//! Every case must exit with status 2, print one or two lines on stderr that name the culprit
//! (for a file: `path:line:column` pointing at the offending token, checked by hand), print
//! nothing on stdout, and never mention `panicked at`.

use std::collections::BTreeSet;
use std::path::Path;

mod common;
use common::{root, run};

/// The corpus folder, relative to the workspace root (the binary runs there).
const CORPUS: &str = "crates/brunovsky-cli/tests/corpus";

/// Exit 2, one or two lines on stderr naming every culprit, nothing on stdout, no panic.
#[track_caller]
fn rejects(args: &[&str], culprits: &[&str]) {
    let out = run(args);
    let err = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        !err.contains("panicked at") && !stdout.contains("panicked at"),
        "{args:?} panicked: {err}"
    );
    assert_eq!(
        out.status.code(),
        Some(2),
        "{args:?} should exit 2; stderr: {err}"
    );
    let lines = err.lines().count();
    assert!(
        (1..=2).contains(&lines),
        "{args:?}: expected 1-2 lines on stderr, got {lines}: {err}"
    );
    assert!(
        stdout.trim().is_empty(),
        "{args:?}: nothing on stdout for an error, got {stdout}"
    );
    for c in culprits {
        assert!(err.contains(c), "{args:?}: stderr should name `{c}`: {err}");
    }
}

/// Malformed system files: (file, what stderr must contain besides `path:line:column`).
/// Positions were checked by hand against the files: each points at the offending token
/// (the string, key or value), 1-based, columns in characters.
const SYSTEM_FILES: &[(&str, &str, &[&str])] = &[
    ("syntax_error.toml", "4:1", &["expected `,`"]),
    (
        "f_wrong_rows.toml",
        "6:5",
        &["dynamics.f has 1 entry", "expected 2"],
    ),
    (
        "g_wrong_rows.toml",
        "7:5",
        &["dynamics.g has 3 entries", "expected 2"],
    ),
    (
        "g_wrong_columns.toml",
        "7:5",
        &["dynamics.g has 1 entry", "u1, u2"],
    ),
    (
        "unknown_symbol.toml",
        "8:28",
        &["unknown symbol `Q`", "dynamics.f[1]"],
    ),
    ("unknown_function.toml", "6:7", &["unknown function `sinh`"]),
    ("expression_error.toml", "6:17", &["expression error at `^`"]),
    (
        "double_star_power.toml",
        "8:25",
        &["expression error at `*`", "use ^ for powers"],
    ),
    (
        "juxtaposed_names.toml",
        "8:15",
        &["expression error at name `x1`: expected an operator"],
    ),
    ("nonfinite_param.toml", "6:5", &["parameter `K` = NaN", "finite"]),
    ("infinite_param.toml", "6:5", &["parameter `K` = inf", "finite"]),
    ("state_as_param.toml", "6:1", &["`x2` is declared as a state"]),
    (
        "duplicate_state.toml",
        "3:17",
        &["`x1` is declared more than once"],
    ),
    ("input_in_f.toml", "6:17", &["input `u` appears in dynamics.f[1]"]),
    ("division_by_zero.toml", "6:12", &["x1/0", "division by zero"]),
    ("unknown_key.toml", "5:1", &["unknown field `ouput`", "`output`"]),
    ("missing_dynamics.toml", "1:1", &["missing field `dynamics`"]),
    ("empty.toml", "1:1", &["missing field `name`"]),
    ("garbage_utf8.toml", "1:18", &[]),
];

/// Files that are not UTF-8 text at all: the reader names the file and the reason.
const UNREADABLE: &[(&str, &str)] = &[("garbage.bin", "valid UTF-8")];

/// Malformed claims files for `check` (against a valid system).
const CLAIMS: &[(&str, &[&str])] = &[
    ("claims_bad_value.toml", &["claim `beta`", "column 13"]),
    ("claims_unknown_what.toml", &["`what = \"gamma\"`", "valid:"]),
];

/// A valid system whose linearizing control is infinite on `x2 = 0` (`L_g L_f h = 3 x2^2`).
const CUBIC: &str = "cubic_singular.toml";

#[test]
fn a_singular_operating_point_is_an_error_not_a_number() {
    let path = format!("{CORPUS}/{CUBIC}");
    // the loop started on the singular set: the integrator refuses the first step
    rejects(
        &[
            "simulate", &path, "--x0", "1,0", "--poles", "-1,-2", "--t-end", "1",
        ],
        &["non-finite", "t = 0"],
    );
    // beta evaluated there: not an abort (issue 14 item 3) but beta = null with the reason
    let out = run(&["analyze", &path, "--at", "1,0", "--format", "json"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["at"]["beta"], serde_json::Value::Null);
    assert!(
        v["at"]["undefined"]["beta"].as_str().unwrap().contains("beta"),
        "{}",
        v["at"]
    );
    // off the singular set the same file works
    let out = run(&[
        "simulate", &path, "--x0", "1,0.5", "--poles", "-1,-2", "--t-end", "0.01",
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn every_corpus_file_is_in_a_table() {
    let listed: BTreeSet<&str> = SYSTEM_FILES
        .iter()
        .map(|c| c.0)
        .chain(UNREADABLE.iter().map(|c| c.0))
        .chain(CLAIMS.iter().map(|c| c.0))
        .chain([CUBIC])
        .collect();
    let on_disk: BTreeSet<String> = std::fs::read_dir(root().join(CORPUS))
        .expect("the corpus folder")
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    let on_disk: BTreeSet<&str> = on_disk.iter().map(String::as_str).collect();
    assert_eq!(
        listed, on_disk,
        "corpus files and the tables of this test must match"
    );
}

#[test]
fn malformed_system_files_are_rejected_by_every_command_that_reads_them() {
    for (file, position, culprits) in SYSTEM_FILES {
        let path = format!("{CORPUS}/{file}");
        let at = format!("{path}:{position}: ");
        let mut expect: Vec<&str> = vec![&at];
        expect.extend(culprits.iter());
        rejects(&["analyze", &path], &expect);
        rejects(&["linearize", &path], &expect);
        rejects(
            &[
                "simulate", &path, "--x0", "0,0", "--poles", "-1,-2", "--t-end", "1",
            ],
            &expect,
        );
        rejects(
            &[
                "sweep", "poles", &path, "--x0", "0,0", "--poles", "-1,-2", "--quiet",
            ],
            &expect,
        );
        rejects(
            &["check", &path, "systems/claims/homework_flexible_joint.toml"],
            &expect,
        );
    }
    for (file, reason) in UNREADABLE {
        let path = format!("{CORPUS}/{file}");
        rejects(&["analyze", &path], &[&path, reason]);
        rejects(&["linearize", &path], &[&path, reason]);
    }
    rejects(&["analyze", "no/such/system.toml"], &["no/such/system.toml"]);
}

#[test]
fn malformed_claims_files_are_rejected() {
    // a malformed claim is reported (exit 2, one line on stderr naming the file, line and
    // column) and does not stop the others from being checked (their results on stdout)
    for (file, culprits) in CLAIMS {
        let path = format!("{CORPUS}/{file}");
        let out = run(&["check", "systems/khalil_13_1.toml", &path]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{file}: {err}");
        assert_eq!(err.lines().count(), 1, "{file}: {err}");
        assert!(err.contains(&path), "{file}: {err}");
        for c in *culprits {
            assert!(err.contains(c), "{file}: stderr should name `{c}`: {err}");
        }
        assert!(String::from_utf8_lossy(&out.stdout).contains("MALFORMED"));
    }
    rejects(
        &["check", "systems/khalil_13_1.toml", "no/such/claims.toml"],
        &["no/such/claims.toml"],
    );
}

const KHALIL: &str = "systems/khalil_13_1.toml";

#[test]
fn bad_simulate_arguments() {
    let sim = |extra: &[&str], culprits: &[&str]| {
        let mut args = vec!["simulate", KHALIL];
        let has = |k: &str| extra.contains(&k);
        if !has("--x0") {
            args.extend(["--x0", "0.1,0.2"]);
        }
        if !has("--poles") {
            args.extend(["--poles", "-1,-2"]);
        }
        if !has("--t-end") {
            args.extend(["--t-end", "1"]);
        }
        args.extend(extra);
        rejects(&args, culprits);
    };
    sim(&["--x0", "0.1"], &["--x0", "expected 2", "got 1"]);
    sim(&["--x0", "0.1,0.2,0.3"], &["--x0", "got 3"]);
    sim(&["--x0", "0.1,abc"], &["--x0", "`abc`"]);
    sim(&["--x0", "0.1,nan"], &["--x0", "`nan`"]);
    sim(&["--poles", "-1"], &["--poles", "got 1"]);
    sim(&["--t-end", "-1"], &["--t-end", "-1"]);
    sim(&["--t-end", "0"], &["--t-end", "0"]);
    sim(&["--t-end", "nan"], &["--t-end", "NaN"]);
    sim(&["--dt-out", "0"], &["--dt-out", "0"]);
    sim(&["--solver", "dp45", "--rtol", "-1"], &["--rtol", "-1"]);
    sim(&["--solver", "dop853", "--atol", "0"], &["--atol", "0"]);
    sim(&["--solver", "rk4", "--dt", "0"], &["--dt", "0"]);
    sim(&["--solver", "euler"], &["'euler'"]);
    sim(&["--output", "x1 +* 2"], &["--output", "line 1, column 5"]);
    sim(&["--output", "Q"], &["--output", "`Q`"]);
    // no feedback-linearizing output: relative degree 3 < n = 4
    rejects(
        &[
            "simulate",
            "systems/ball_and_beam.toml",
            "--x0",
            "0.1,0,0,0.1",
            "--poles",
            "-1,-2,-3,-4",
            "--t-end",
            "1",
        ],
        &["relative degree r = 3 < n = 4", "needs r = n", "zero dynamics"],
    );
    // the state overflows at once: a typed integrator error, not NaN rows
    rejects(
        &[
            "simulate",
            "systems/quadratic.toml",
            "--x0",
            "1e200",
            "--poles",
            "-1",
            "--t-end",
            "1",
        ],
        &["non-finite", "t = 0"],
    );
}

#[test]
fn bad_rmrc_arguments() {
    let rmrc = |extra: &[&str], culprits: &[&str]| {
        let mut args = vec!["rmrc"];
        let has = |k: &str| extra.iter().any(|a| a.starts_with(k));
        if !has("--method") {
            args.extend(["--method", "jinv"]);
        }
        if !has("--q0") {
            args.extend(["--q0", "0,pi/2"]);
        }
        if !has("--target") {
            args.extend(["--target", "0,1"]);
        }
        args.extend(extra);
        rejects(&args, culprits);
    };
    // time spans: reversed, non-monotone, degenerate
    rmrc(&["--tspan", "20:0.1:0"], &["--tspan", "0 time(s)"]);
    rmrc(&["--tspan", "2,1,0"], &["--tspan", "2 is followed by 1"]);
    rmrc(&["--tspan", "0,1,1,2"], &["--tspan"]);
    rmrc(&["--tspan", "0"], &["--tspan"]);
    rmrc(&["--tspan", "0:0:1"], &["--tspan", "step != 0"]);
    // unknown method
    rmrc(&["--method", "foo"], &["'foo'", "--method"]);
    // configurations and targets
    rmrc(&["--q0", "0"], &["--q0", "expected 2", "got 1"]);
    rmrc(&["--q0", "nan,1"], &["--q0", "`nan`"]);
    rmrc(
        &["--target", "3,0"],
        &["target (3, 0) is unreachable", "0 <= |r| <= 2"],
    );
    rmrc(&["--target", "1,2,3"], &["--target", "got 3"]);
    rmrc(&["--target", "inf,1"], &["--target", "`inf`"]);
    rmrc(
        &["--l1", "1", "--l2", "0.5", "--target", "0.1,0"],
        &["target (0.1, 0) is unreachable", "0.5 <= |r| <= 1.5"],
    );
    // the singular start of J^-1, exactly and within 1e-9
    rmrc(&["--q0", "0,0"], &["J(q) is singular", "t = 0", "q = (0, 0)"]);
    rmrc(&["--q0", "0.3,1e-9"], &["J(q) is singular", "t = 0"]);
    rmrc(&["--q0", "0.3,pi"], &["J(q) is singular", "t = 0"]);
    // J_d singular for jd-inv: a target on the outer boundary
    rmrc(
        &["--method", "jd-inv", "--target", "2,0"],
        &["J_d = J(q_d)", "singular"],
    );
    // gains and method parameters
    rmrc(&["--lambda", "-1"], &["--lambda", "-1"]);
    rmrc(&["--lambda", "0"], &["--lambda", "0"]);
    rmrc(&["--method", "dls", "--mu=-1"], &["mu = -1"]);
    rmrc(&["--method", "dls", "--mu=0"], &["mu = 0"]);
    rmrc(&["--method", "svd", "--sigma-min=nan"], &["sigma_min = NaN"]);
    rmrc(&["--l1", "0"], &["`l1` = 0"]);
    rmrc(&["--l2=-1"], &["`l2` = -1"]);
    // a negative value after the option, separated by a space, reaches the validation too
    rmrc(&["--l2", "-1"], &["`l2` = -1"]);
    rmrc(&["--method", "dls", "--mu", "-1"], &["mu = -1"]);
    rmrc(&["--solver", "dp45", "--rtol", "0"], &["--rtol", "0"]);
}

#[test]
fn bad_analyze_linearize_and_sweep_arguments() {
    rejects(
        &["analyze", KHALIL, "--box", "x9=-1..1"],
        &["--box", "`x9`", "x1, x2"],
    );
    rejects(
        &["analyze", KHALIL, "--box", "x1=1..-1"],
        &["--box", "lower bound 1 exceeds upper bound -1"],
    );
    rejects(&["analyze", KHALIL, "--box", "x1=a..1"], &["--box", "`a`"]);
    rejects(&["analyze", KHALIL, "--at", "1,2,3"], &["--at", "got 3"]);
    rejects(
        &["analyze", KHALIL, "--output", "x1 +* 2"],
        &["--output", "line 1, column 5"],
    );
    rejects(
        &["analyze", KHALIL, "--output", "foo(x1)"],
        &["--output", "`foo`"],
    );
    rejects(&["analyze", KHALIL, "--output", "Q"], &["--output", "`Q`"]);
    rejects(&["analyze", KHALIL, "--format", "xml"], &["'xml'"]);
    rejects(&["linearize", KHALIL, "--input", "1,2"], &["--input", "got 2"]);
    rejects(&["linearize", KHALIL, "--box", "x1=nan..1"], &["--box", "`nan`"]);
    rejects(
        &["sweep", "rmrc", "--q1", "1..0:3", "--quiet"],
        &["--q1", "exceeds"],
    );
    rejects(
        &["sweep", "rmrc", "--q1", "0..1:0", "--quiet"],
        &["--q1", "0 points"],
    );
    rejects(&["sweep", "rmrc", "--q2", "0..1", "--quiet"], &["--q2"]);
    rejects(
        &["sweep", "rmrc", "--shard", "3/2", "--quiet"],
        &["--shard", "3/2"],
    );
    rejects(&["sweep", "rmrc", "--methods", "jinv,foo", "--quiet"], &["'foo'"]);
    rejects(&["sweep", "rmrc", "--tspan", "5:0.1:0", "--quiet"], &["--tspan"]);
    rejects(
        &[
            "sweep",
            "poles",
            "systems/ball_and_beam.toml",
            "--x0",
            "0,0,0,0",
            "--poles",
            "-1,-2,-3,-4",
            "--quiet",
        ],
        &["relative degree 3"],
    );
    rejects(&["frobnicate"], &["'frobnicate'"]);
}

#[test]
fn the_corpus_folder_exists() {
    assert!(Path::new(&root().join(CORPUS)).is_dir());
}

/// The workspace's seeded generator (`brunovsky_sym::zero::SplitMix64`) for the argument fuzz below.
struct SplitMix(brunovsky_sym::zero::SplitMix64);

impl SplitMix {
    fn below(&mut self, n: usize) -> usize {
        (self.0.next_u64() % n as u64) as usize
    }
}

/// Valid command lines to mutate (each runs in milliseconds).
const BASE: &[&[&str]] = &[
    &[
        "analyze",
        KHALIL,
        "--box",
        "x1=-1..1,x2=-1..1",
        "--samples",
        "8",
        "--at",
        "0.1,0.2",
    ],
    &[
        "linearize",
        "systems/pendulum.toml",
        "--box",
        "x1=-4..4",
        "--input",
        "0",
    ],
    &[
        "simulate", KHALIL, "--x0", "0.1,0.2", "--poles", "-1,-2", "--t-end", "1", "--dt-out", "0.1",
    ],
    &[
        "rmrc", "--method", "jinv", "--q0", "0,pi/2", "--target", "0,1", "--tspan", "0:0.5:5",
    ],
    &[
        "rmrc", "--method", "dls", "--mu", "0.1", "--q0", "0,0", "--target", "1,1", "--tspan", "0,1,2",
    ],
    &[
        "sweep",
        "rmrc",
        "--q1",
        "0..1:2",
        "--q2",
        "0.5..1:2",
        "--targets",
        "0,1;3,0",
        "--tspan",
        "0:1:3",
        "--quiet",
    ],
    &[
        "check",
        KHALIL,
        "crates/brunovsky-cli/tests/corpus/claims_unknown_what.toml",
    ],
];

/// Replacement tokens: malformed numbers, lists, ranges, names, unicode, options.
const BAD: &[&str] = &[
    "",
    "nan",
    "inf",
    "-inf",
    "1e309",
    "-1",
    "0",
    "1,2,3,4,5",
    "a",
    "pi/0",
    "1/0",
    ",",
    ";",
    "..",
    "0:0:0",
    "1..0:3",
    "0..1:0",
    "µ",
    "𝑥",
    "--",
    "-",
    "x1=1..0",
    "0,0",
    "1,",
    ",1",
    "(",
    "sin(",
    "x9=0..1",
    "--help-me",
    "--x0",
    "2,0",
    "0:1:0",
    "1e-320",
    "-0",
    "0x10",
    "1_000",
    "jinv",
    "frob",
    "systems/none.toml",
    "crates/brunovsky-cli/tests/corpus/garbage.bin",
];

/// Seeded mutations of valid command lines: any exit is 0, 1 or 2 (never a signal), no panic
/// message anywhere, and an error is one or two lines.
#[test]
fn mutated_command_lines_never_panic() {
    let mut rng = SplitMix(brunovsky_sym::zero::SplitMix64::new(0x6272_756e_6f76_736b));
    for case in 0..240 {
        let mut args: Vec<&str> = BASE[rng.below(BASE.len())].to_vec();
        for _ in 0..1 + rng.below(2) {
            let i = rng.below(args.len());
            match rng.below(3) {
                0 => args[i] = BAD[rng.below(BAD.len())],
                1 if args.len() > 1 => {
                    args.remove(i);
                }
                _ => args.insert(i, BAD[rng.below(BAD.len())]),
            }
        }
        let out = run(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            !err.contains("panicked at") && !stdout.contains("panicked at"),
            "case {case} {args:?} panicked: {err}"
        );
        let code = out.status.code();
        assert!(
            matches!(code, Some(0..=2)),
            "case {case} {args:?}: exit {code:?}; stderr: {err}"
        );
        if code == Some(2) {
            let lines = err.lines().count();
            assert!(
                (1..=2).contains(&lines),
                "case {case} {args:?}: {lines} lines on stderr: {err}"
            );
        }
    }
}
