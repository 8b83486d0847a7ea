//! `brunovsky simulate` on multi-input system files: the MIMO feedback-linearized loop
//! u = A(x)^-1 (K T(x) - b(x)) beside its linear model, checked against closed forms, on the
//! shipped two-link systems, and at the singular set of the decoupling matrix; and the
//! single-input loop crossing the singular set of beta.

use serde_json::{Value, json};

mod common;
use common::{json as json_of, run, text};

const TWO_CHAINS: &str = "crates/brunovsky-cli/tests/data/two_chains.toml";
const SINGULAR: &str = "crates/brunovsky-cli/tests/data/two_chains_singular.toml";

/// Exit code 2 and one line on stderr; returns it.
#[track_caller]
fn fails(args: &[&str]) -> String {
    let out = run(args);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    err
}

/// y(t) of y'' - (p + q) y' + p q y = 0 from (y, y') = (a, b).
fn chain(p: f64, q: f64, a: f64, b: f64, t: f64) -> f64 {
    let c1 = (b - q * a) / (p - q);
    c1 * (p * t).exp() + (a - c1) * (q * t).exp()
}

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn two_chains_follow_their_closed_form() {
    // T = x and A = I: the closed loop is linear in x, each chain with its own poles
    let v = json_of(&[
        "simulate",
        TWO_CHAINS,
        "--x0",
        "1,0,0.5,0.25",
        "--poles=-1,-2,-1,-3",
        "--t-end",
        "2",
        "--format",
        "json",
    ]);
    assert_eq!(v["outputs"], json!(["x1", "x3"]));
    assert_eq!(v["relative_degrees"], json!([2, 2]));
    assert_eq!(v["k"], json!([[-2.0, -3.0], [-3.0, -4.0]]));
    assert_eq!(v["completed"], true);
    assert_eq!(v["follows_linear_model"], true);
    let x = f64s(&v["final_x"]);
    // dop853 at rtol 1e-9, atol 1e-12 (the default): 1e-8 is ten times the tolerance
    assert!((x[0] - chain(-1.0, -2.0, 1.0, 0.0, 2.0)).abs() < 1e-8, "{x:?}");
    assert!((x[2] - chain(-1.0, -3.0, 0.5, 0.25, 2.0)).abs() < 1e-8, "{x:?}");
    assert!(
        v["max_abs_T_minus_exp"].as_f64().unwrap() < 1e-8,
        "{}",
        v["max_abs_T_minus_exp"]
    );
    // CSV: t, the states, T1..T4, z1..z4, then the inputs by name
    let csv = text(&[
        "simulate",
        TWO_CHAINS,
        "--x0",
        "1,0,0.5,0.25",
        "--poles=-1,-2,-1,-3",
        "--t-end",
        "1",
        "--format",
        "csv",
    ]);
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("t,x1,x2,x3,x4,T1,T2,T3,T4,z1,z2,z3,z4,u1,u2"));
    let first: Vec<f64> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|s| s.parse().unwrap())
        .collect();
    // u at the start: u1 = -2 x1 - 3 x2 - sin(x3), u2 = -3 x3 - 4 x4 - x1^2/10
    assert!((first[13] - (-2.0 - 0.5f64.sin())).abs() < 1e-14, "{first:?}");
    assert!((first[14] - (-1.5 - 1.0 - 0.1)).abs() < 1e-14, "{first:?}");
    assert_eq!(csv.lines().count(), 1 + 1001);
}

#[test]
fn complex_poles_within_a_chain_and_the_shipped_two_link_systems() {
    let v = json_of(&[
        "simulate",
        TWO_CHAINS,
        "--x0",
        "1,0,0.5,0",
        "--poles=-1,-2,-1+2i,-1-2i",
        "--t-end",
        "1",
        "--format",
        "json",
    ]);
    // s^2 + 2 s + 5: k = (-5, -2)
    assert_eq!(v["k"][1], json!([-5.0, -2.0]));
    for (file, x0, poles) in [
        ("systems/two_link_arm.toml", "0.1,0.2,0,0", "--poles=-2,-3,-2,-3"),
        (
            "systems/flexible_two_link.toml",
            "0.1,0.2,0,0,0.1,0.2,0,0",
            "--poles=-1,-2,-3,-4,-1,-2,-3,-4",
        ),
    ] {
        let v = json_of(&[
            "simulate", file, "--x0", x0, poles, "--t-end", "2", "--format", "json",
        ]);
        assert_eq!(v["completed"], true, "{file}");
        assert_eq!(
            v["follows_linear_model"], true,
            "{file}: {}",
            v["max_abs_T_minus_z"]
        );
        assert_eq!(v["outputs"], json!(["q1", "q2"]), "{file}");
        // the loop against exp(A_cl t) T(x0): within 1e-6 of |z| ~ 10 (dop853 at 1e-9)
        assert!(
            v["max_abs_T_minus_exp"].as_f64().unwrap() < 1e-6,
            "{file}: {}",
            v["max_abs_T_minus_exp"]
        );
    }
}

#[test]
fn the_singular_set_of_the_decoupling_matrix_is_named() {
    // det A = x3. From x3 = 0.5, x3' = -3 with poles (-1, -3) the chain crosses x3 = 0 at
    // t* = ln(5/3)/2 = 0.2554; x3 u1 stays finite there, u1 does not
    let v = json_of(&[
        "simulate",
        SINGULAR,
        "--x0",
        "1,0,0.5,-3",
        "--poles=-1,-2,-1,-3",
        "--t-end",
        "2",
        "--format",
        "json",
    ]);
    assert_eq!(v["completed"], false);
    let t_stop = v["stopped_at"]["t"].as_f64().unwrap();
    let t_star = (5.0f64 / 3.0).ln() / 2.0;
    assert!(
        t_stop < t_star && t_star - t_stop <= 0.002 + 1e-12,
        "{t_stop} vs {t_star}"
    );
    assert_eq!(v["t_last"].as_f64(), Some(t_stop));
    let reason = v["stopped_at"]["reason"].as_str().unwrap();
    assert!(reason.contains("det A = x3 = 0"), "{reason}");
    // a start on it: exit 2, naming the set
    let e = fails(&[
        "simulate",
        SINGULAR,
        "--x0",
        "1,0,0,0",
        "--poles=-1,-2,-1,-3",
        "--t-end",
        "1",
    ]);
    assert!(
        e.contains("lies on the singular set") && e.contains("det A = x3 = 0"),
        "{e}"
    );
}

#[test]
fn bad_outputs_and_poles_are_named() {
    let fails_with = |extra: &[&str]| {
        let mut a = vec!["simulate", TWO_CHAINS, "--x0", "1,0,0.5,0", "--t-end", "1"];
        a.extend_from_slice(extra);
        fails(&a)
    };
    // one output for two inputs
    let e = fails_with(&["--poles=-1,-2,-3,-4", "--output", "x1"]);
    assert!(e.contains("--output") && e.contains("2 inputs"), "{e}");
    // sum r_i < n: input-output only
    let e = fails_with(&["--poles=-1,-2,-3,-4", "--output", "x2; x4"]);
    assert!(e.contains("[1, 1]") && e.contains("sum r_i = n"), "{e}");
    // a complex pair split between the chains
    let e = fails_with(&["--poles=-1,-1+i,-1-i,-2"]);
    assert!(e.contains("--poles") && e.contains("within one chain"), "{e}");
    // the wrong number of poles
    let e = fails_with(&["--poles=-1,-2,-3"]);
    assert!(e.contains("expected 4 poles"), "{e}");
}

#[test]
fn a_single_input_loop_crossing_the_singular_set_of_beta_stops_before_it() {
    // beta = 1/x1; x1 = 1.25 e^{-3t} - 0.75 e^{-t} crosses zero at ln(5/3)/2 while x1 u stays
    // finite: without the sign check the run "completed" with a peak |u| of ~7000
    let v = json_of(&[
        "simulate",
        "crates/brunovsky-cli/tests/data/double_integrator_singular.toml",
        "--x0",
        "0.5,-3",
        "--poles=-1,-3",
        "--t-end",
        "2",
        "--format",
        "json",
    ]);
    assert_eq!(v["completed"], false);
    let t_stop = v["stopped_at"]["t"].as_f64().unwrap();
    let t_star = (5.0f64 / 3.0).ln() / 2.0;
    assert!(
        t_stop < t_star && t_star - t_stop <= 0.002 + 1e-12,
        "{t_stop} vs {t_star}"
    );
    assert_eq!(v["t_last"].as_f64(), Some(t_stop));
    assert!(
        v["stopped_at"]["reason"].as_str().unwrap().contains("x1 = 0"),
        "{}",
        v["stopped_at"]
    );
}
