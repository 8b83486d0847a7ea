//! Models that are undefined or degenerate (`tests/undefined/`): the three wrong answers a new
//! user met (issue 33) and variants of them. A model undefined everywhere, or on the whole region,
//! gets exit 2 with one line naming the entry, the term and the parameter; a model undefined on
//! part of the box gets a verdict restricted to where it is defined, never `linearizable`; an
//! uncontrollable system gets one statement about its rank and an exact "no relative degree".

mod common;
use common::{json, run, text};

const DIR: &str = "crates/brunovsky-cli/tests/undefined";

fn path(name: &str) -> String {
    format!("{DIR}/{name}")
}

/// Exit 2, one line on stderr containing every part, nothing on stdout, no panic.
#[track_caller]
fn rejected(args: &[&str], parts: &[&str]) {
    let out = run(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(out.stdout.is_empty(), "{args:?} printed on stdout");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    for p in parts {
        assert!(err.contains(p), "{args:?}: `{p}` missing from: {err}");
    }
}

#[test]
fn a_parameter_that_zeroes_a_denominator_is_no_verdict() {
    let f = path("param_zero_denominator.toml");
    for cmd in ["analyze", "linearize"] {
        rejected(
            &[cmd, &f],
            &["undefined everywhere", "f[3] (x3')", "1/L", "L = 0", "no verdict"],
        );
    }
    rejected(
        &["analyze", &f, "--format", "json"],
        &["undefined everywhere", "L = 0"],
    );
}

#[test]
fn several_inputs_undefined_everywhere() {
    rejected(
        &["analyze", &path("two_input_zero_param.toml")],
        &["undefined everywhere", "g_2[2]", "1/m", "m = 0"],
    );
}

#[test]
fn a_log_of_a_negative_constant_is_no_verdict() {
    rejected(
        &["analyze", &path("log_of_negative.toml")],
        &["undefined everywhere", "ln(a)", "a = -1", "a > 0"],
    );
}

#[test]
fn a_model_undefined_on_the_whole_box_is_no_verdict() {
    rejected(
        &["analyze", &path("sqrt_outside_box.toml")],
        &[
            "undefined on the whole region",
            "sqrt(x1 - 5)",
            "x1 - 5 > 0",
            "x1 in [-2, 2]",
        ],
    );
    // on a box where it is defined the same model is analysed
    let out = text(&["analyze", &path("sqrt_outside_box.toml"), "--box", "x1=6..8"]);
    assert!(out.contains("verdict: linearizable (certified"), "{out}");
}

#[test]
fn a_fractional_power_restricts_the_verdict_to_its_domain() {
    let v = json(&["analyze", &path("fractional_power.toml"), "--format", "json"]);
    assert_eq!(v["verdict"], "linearizable away from the singular set", "{v}");
    assert_ne!(v["method_label"], "exact");
    assert_eq!(v["singular_set_excluded"], false);
    let dom = &v["domain"];
    assert_eq!(dom["holds_on_box"], false);
    let c = &dom["conditions"][0];
    assert_eq!(c["requirement"], "x1 > 0");
    assert_eq!(c["term"], "x1^(5/2)");
    assert_eq!(c["status"], "fails");
    // every listed violating point has x1 <= 0, and the failures list them as undefined
    for p in c["detail"]["points"].as_array().unwrap() {
        assert!(p[0].as_f64().unwrap() <= 0.0, "{p}");
    }
    let undefined = v["failures"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|f| f["x"][0].as_f64().unwrap() <= 0.0)
        .count();
    assert!(undefined > 0, "{}", v["failures"]);
    let t = text(&["analyze", &path("fractional_power.toml")]);
    assert!(t.contains("needs x1 > 0"), "{t}");
    assert!(!t.contains("verdict: linearizable (exact)"), "{t}");
}

#[test]
fn a_fractional_power_on_its_domain_is_certified() {
    let v = json(&[
        "analyze",
        &path("fractional_power_positive.toml"),
        "--format",
        "json",
    ]);
    assert_eq!(v["verdict"], "linearizable", "{v}");
    assert_eq!(v["method_label"], "certified");
    assert_eq!(v["domain"]["holds_on_box"], true);
    assert_eq!(v["domain"]["conditions"][0]["status"], "holds");
}

#[test]
fn a_pole_inside_the_box_is_not_linearizable_on_the_box() {
    // det M = 1, but f is undefined on x1 = 0
    let v = json(&["analyze", &path("pole_in_box.toml"), "--format", "json"]);
    assert_eq!(v["verdict"], "linearizable away from the singular set", "{v}");
    assert_eq!(v["domain"]["conditions"][0]["requirement"], "x1 != 0");
}

#[test]
fn an_uncontrollable_system_says_one_thing_about_its_rank() {
    let t = text(&["analyze", &path("uncontrollable.toml")]);
    assert!(t.contains("rank M = 1 < n = 2 at every point"), "{t}");
    assert!(!t.contains("rank n at every point"), "{t}");
    assert!(!t.contains("rank-deficient sample points: 0"), "{t}");
    // the output the input never reaches: an exact statement, not a missing section
    assert!(t.contains("-- relative degree"), "{t}");
    assert!(
        t.contains("the output has no relative degree: L_g L_f^k h = 0 for every k (exact"),
        "{t}"
    );
    let v = json(&["analyze", &path("uncontrollable.toml"), "--format", "json"]);
    assert!(v["relative_degree"].is_null());
    assert!(
        v["no_relative_degree"].as_str().unwrap().contains("for every k"),
        "{v}"
    );
}

#[test]
fn verdict_lines_name_long_expressions_by_size() {
    // det M and the involutivity minor of this system print in thousands of characters: the
    // verdict's reasons name them by their size
    let t = text(&["analyze", &path("long_det.toml")]);
    let verdict = t
        .split("\nverdict:")
        .nth(1)
        .and_then(|s| s.split("\n-- ").next())
        .expect("a verdict section");
    let longest = verdict.lines().map(|l| l.chars().count()).max().unwrap_or(0);
    assert!(
        longest < 700,
        "a verdict line of {longest} characters:\n{verdict}"
    );
    assert!(verdict.contains("DAG nodes>"), "{verdict}");
    assert!(verdict.len() > brunovsky_lie::VERDICT_EXPR_CHARS);
}
