//! Section 7: performance — the benchmark ratios that `cargo xtask bench-compare`
//! writes to `target/bench-compare/results.json` (criterion benches, run
//! back to back), and the time against the state dimension that
//! `cargo xtask bench-compare --scaling` writes to `target/bench-compare/scaling.json`
//! (a log-scale plot and a table, ours and SymPy's). The report never times anything
//! itself: a speed claim comes only from those files, and when one is absent the
//! section says how to produce it.

use std::collections::BTreeSet;

use serde_json::Value as J;

use crate::plot::{LinePlot, Style};
use crate::{BoxError, Cell, Options, Section, SectionSpec, Table};

/// The section's place in the report.
pub const SPEC: SectionSpec = SectionSpec {
    id: "performance",
    title: "Performance",
    build,
};

/// Where the benchmark comparison is read from, relative to the workspace root.
pub const RESULTS: &str = "target/bench-compare/results.json";

/// Where the time-against-`n` comparison is read from, relative to the workspace root.
pub const SCALING: &str = "target/bench-compare/scaling.json";

fn build(opts: &Options, s: &mut Section) -> Result<(), BoxError> {
    ratios(opts, s)?;
    scaling(opts, s)
}

/// The ratios of `results.json`.
fn ratios(opts: &Options, s: &mut Section) -> Result<(), BoxError> {
    s.prose(
        "The report never times anything itself. `cargo xtask bench-compare` runs each comparison back to \
         back on one machine (the Python references and the Rust side; the criterion benches live in \
         `benches/`) and writes the ratios to `target/bench-compare/results.json`; this section shows that \
         file.",
    );
    let path = opts.workspace_root.join(RESULTS);
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            s.note(&format!(
                "No benchmark results: `{RESULTS}` does not exist in this checkout. Run the comparison, \
                 then rebuild the report:"
            ));
            s.code("cargo xtask bench-compare\ncargo xtask report");
            return Ok(());
        }
        Err(e) => return Err(format!("reading `{}`: {e}", path.display()).into()),
    };
    let json: J =
        serde_json::from_str(&text).map_err(|e| format!("`{}` is not valid JSON: {e}", path.display()))?;
    if json.get("schema").and_then(J::as_str) == Some("brunovsky-bench-compare/1") {
        schema_v1(s, &json);
        s.attach("bench-compare-results", json);
        return Ok(());
    }
    let (rows, context) = records(&json);
    if let Some(ctx) = context {
        s.prose(&ctx);
    }
    if rows.is_empty() {
        s.note(&format!("`{RESULTS}` holds no benchmark records."));
    } else {
        s.table(record_table(&rows));
    }
    s.attach("bench-compare-results", json);
    Ok(())
}

/// The comparisons of a `brunovsky-bench-compare/1` file (schema: `benches/compare/README.md`).
fn schema_v1(s: &mut Section, json: &J) {
    let get = |k: &str| json.get(k).map(scalar).unwrap_or_default();
    let machine = json.get("machine");
    let m = |k: &str| machine.and_then(|m| m.get(k)).map(scalar).unwrap_or_default();
    s.prose(&format!(
        "From `{}` (quick: {}, rounds: {}), on {} ({} threads; load average {} before, {} after). Each ratio is \
         numerator / denominator of the named tasks, the median over the rounds; a target is a bound the ratio \
         should meet.",
        get("command"),
        get("quick"),
        get("rounds"),
        m("cpu"),
        m("threads_available"),
        m("loadavg_before"),
        m("loadavg_after")
    ));
    if json.get("quick").and_then(J::as_bool) == Some(true) {
        s.note("These figures come from a `--quick` run (fewer repeats): treat them as indicative.");
    }
    let comps = json
        .get("comparisons")
        .and_then(J::as_array)
        .map(Vec::as_slice)
        .unwrap_or_default();
    let columns = ["comparison", "ratio", "target", "met", "numerator", "denominator"];
    let mut t = Table::new(
        "bench-compare",
        "Benchmark ratios (from `cargo xtask bench-compare`)",
        &columns,
    );
    for c in comps {
        t.row(comparison_cells(c));
    }
    let (met, unmet) = comps.iter().fold((0, 0), |(a, b), c| match c.get("met") {
        Some(J::Bool(true)) => (a + 1, b),
        Some(J::Bool(false)) => (a, b + 1),
        _ => (a, b),
    });
    s.prose(&format!(
        "{met} targets met, {unmet} not met; the other rows are for information."
    ));
    s.table(t);

    // the targets of native-speed evaluation and generated code, one row each
    let id_of = |c: &J| c.get("id").and_then(J::as_str).unwrap_or_default().to_string();
    let native: Vec<&J> = NATIVE_SPEED_ROWS
        .iter()
        .filter_map(|id| comps.iter().find(|c| id_of(c) == *id))
        .collect();
    if !native.is_empty() {
        s.prose(
            "Native-speed evaluation and generated code: the documented user path \
             (`FeedbackLinearizingController`, `LinearizedLoop::new`, `DormandPrince45::solve`) against SciPy and \
             against the same loop written by hand, one controller call against the closed form written by hand, \
             the Cranelift compile time, the two-thread sweep, and the controllers `brunovsky codegen` emits \
             (compiled with `cc -O2` / `rustc -O`) against the closed form written by hand in the same language. \
             Compile times are absolute (seconds, no denominator).",
        );
        let mut t = Table::new(
            "bench-compare-native",
            "Native-speed and generated-code targets (rows of the table above)",
            &columns,
        );
        for c in native {
            t.row(comparison_cells(c));
        }
        s.table(t);
    }
}

/// The rows of the native-speed table, by comparison id (`xtask/src/bench_compare.rs`).
const NATIVE_SPEED_ROWS: &[&str] = &[
    "user_path_vs_scipy_hand_rtol1e-6",
    "user_path_vs_scipy_hand_rtol1e-9",
    "closed_loop_derived_vs_hand_rtol1e-6",
    "closed_loop_derived_vs_hand_rtol1e-9",
    "controller_call_derived_vs_hand",
    "controller_call_tracking_derived_vs_hand",
    "jit_compile_flexible_joint",
    "jit_compile_largest_family_program",
    "sweep_1_vs_2_threads",
    "codegen_c_vs_hand",
    "codegen_rust_vs_hand",
    "codegen_params_c_vs_hand",
    "codegen_params_rust_vs_hand",
];

/// Seconds with a unit (`1.05 ms`).
fn seconds_text(x: f64) -> String {
    if x >= 1.0 {
        format!("{x:.3} s")
    } else if x >= 1e-3 {
        format!("{:.3} ms", x * 1e3)
    } else if x >= 1e-6 {
        format!("{:.3} µs", x * 1e6)
    } else {
        format!("{:.2} ns", x * 1e9)
    }
}

/// The cells of one comparison: what, ratio (or, for an absolute row without a denominator task,
/// the value in seconds), target, met, numerator, denominator.
fn comparison_cells(c: &J) -> Vec<Cell> {
    let num = |v: Option<&J>| v.and_then(J::as_f64);
    let field = c.get("field").map(scalar).unwrap_or_default();
    let absolute = c
        .get("denominator_task")
        .map(scalar)
        .is_some_and(|d| d.is_empty())
        && field == "seconds";
    let side = |task: &str, value: &str| {
        let v = num(c.get(value)).map_or("missing".to_string(), |x| crate::model::fmt_sci(x, 4));
        format!("{} = {v} {field}", c.get(task).map(scalar).unwrap_or_default())
    };
    let bound_text = |b: f64| if absolute { seconds_text(b) } else { b.to_string() };
    let target = match c.get("target") {
        Some(tg) => {
            let bound = num(tg.get("bound"));
            match (tg.get("kind").and_then(J::as_str), bound) {
                (Some("at_least"), Some(b)) => format!(">= {}", bound_text(b)),
                (Some("at_most"), Some(b)) => format!("<= {}", bound_text(b)),
                (Some("within"), Some(b)) => format!("|ratio - 1| <= {b}"),
                (Some("info"), _) => "info".to_string(),
                (k, b) => format!(
                    "{} {}",
                    k.unwrap_or("?"),
                    b.map_or(String::new(), |b| b.to_string())
                ),
            }
        }
        None => String::new(),
    };
    let met = match c.get("met") {
        Some(J::Bool(true)) => "yes",
        Some(J::Bool(false)) => "no",
        _ => "-",
    };
    let mut missing = c
        .get("missing_tasks")
        .and_then(J::as_array)
        .map(Vec::len)
        .unwrap_or(0);
    if num(c.get("ratio")).is_none() {
        missing = missing.max(1);
    }
    let ratio = match num(c.get("ratio")) {
        None => Cell::text(if missing > 0 { "not measured" } else { "" }),
        Some(r) if absolute => Cell::text(seconds_text(r)),
        Some(r) => ratio_cell(r),
    };
    vec![
        Cell::text(c.get("what").map(scalar).unwrap_or_default()),
        ratio,
        Cell::text(target),
        Cell::text(met),
        Cell::code(side("numerator_task", "numerator")),
        if absolute {
            Cell::text("-")
        } else {
            Cell::code(side("denominator_task", "denominator"))
        },
    ]
}

/// A ratio with three or four significant digits, in fixed notation where that reads well.
fn ratio_cell(r: f64) -> Cell {
    let a = r.abs();
    if !(1e-3..1e6).contains(&a) {
        Cell::sci(r, 3)
    } else if a >= 100.0 {
        Cell::num(r, 0)
    } else if a >= 10.0 {
        Cell::num(r, 1)
    } else if a >= 1.0 {
        Cell::num(r, 2)
    } else {
        Cell::num(r, 3)
    }
}

/// The list of benchmark records in the file: a top-level array, or the first
/// array of objects inside a top-level object (whose scalar fields become context).
fn records(json: &J) -> (Vec<&serde_json::Map<String, J>>, Option<String>) {
    match json {
        J::Array(a) => (objs(a), None),
        J::Object(o) => {
            let ctx: Vec<String> = o
                .iter()
                .filter(|(_, v)| !v.is_array() && !v.is_object())
                .map(|(k, v)| format!("{k}: {}", scalar(v)))
                .collect();
            let ctx = (!ctx.is_empty()).then(|| ctx.join("; "));
            for v in o.values() {
                if let J::Array(a) = v {
                    let rows = objs(a);
                    if !rows.is_empty() {
                        return (rows, ctx);
                    }
                }
            }
            // An object of objects: one record per key.
            let rows: Vec<_> = o.values().filter_map(J::as_object).collect();
            (rows, ctx)
        }
        _ => (Vec::new(), None),
    }
}

fn scalar(v: &J) -> String {
    match v {
        J::String(s) => s.clone(),
        J::Null => String::new(),
        J::Number(n) if n.as_f64().is_some_and(|x| x.fract() == 0.0 && x.abs() < 1e15) => {
            format!("{}", n.as_f64().unwrap_or_default() as i64)
        }
        other => other.to_string(),
    }
}

fn record_table(rows: &[&serde_json::Map<String, J>]) -> Table {
    let mut cols: Vec<String> = Vec::new();
    let mut seen = BTreeSet::new();
    for r in rows {
        for k in r.keys() {
            if seen.insert(k.clone()) {
                cols.push(k.clone());
            }
        }
    }
    let col_refs: Vec<&str> = cols.iter().map(String::as_str).collect();
    let mut t = Table::new(
        "bench-compare",
        "Benchmark comparisons (from `cargo xtask bench-compare`)",
        &col_refs,
    );
    for r in rows {
        t.row(
            cols.iter()
                .map(|c| match r.get(c) {
                    Some(J::Number(n)) => match n.as_f64() {
                        Some(x) if x.fract() == 0.0 && x.abs() < 1e15 => Cell::text(format!("{x}")),
                        Some(x) => Cell::sci(x, 4),
                        None => Cell::text(n.to_string()),
                    },
                    Some(v) => Cell::text(scalar(v)),
                    None => Cell::text(""),
                })
                .collect(),
        );
    }
    t
}

fn objs(a: &[J]) -> Vec<&serde_json::Map<String, J>> {
    a.iter().filter_map(J::as_object).collect()
}

/// The time against `n` of `scaling.json` (schema `brunovsky-bench-compare-scaling/1`, described in
/// `benches/compare/README.md`): a log-scale plot and a table.
fn scaling(opts: &Options, s: &mut Section) -> Result<(), BoxError> {
    s.heading("Scaling with the state dimension");
    s.prose(
        "`cargo xtask bench-compare --scaling` times, against the number of states n, the whole `brunovsky \
         analyze` derivation (read the file, `Derivation::run`, the text) and SymPy's unsimplified derivation \
         of the same quantities (brackets, det M, the involutivity brackets and their rank tests, L_f^k h, T, \
         alpha, beta; `benches/compare/sympy_scaling.py`) on generated single-input systems in strict-feedback \
         form (`brunovsky_plants::families`: `trig_chain`, `poly_chain`, `pendulum_chain`), both sides reading \
         the same files, each sample in a fresh process under a wall-time cap; a family stops at its first n \
         that reaches the cap.",
    );
    let path = opts.workspace_root.join(SCALING);
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            s.note(&format!(
                "No scaling results: `{SCALING}` does not exist in this checkout. Run the comparison (it takes \
                 minutes: every n up to 12 of three families, SymPy capped at 60 s per n; `--max-n`, `--family` \
                 and `--cap` make it shorter), then rebuild the report:"
            ));
            s.code("cargo xtask bench-compare --scaling\ncargo xtask report");
            return Ok(());
        }
        Err(e) => return Err(format!("reading `{}`: {e}", path.display()).into()),
    };
    let json: J =
        serde_json::from_str(&text).map_err(|e| format!("`{}` is not valid JSON: {e}", path.display()))?;
    if json.get("schema").and_then(J::as_str) != Some("brunovsky-bench-compare-scaling/1") {
        s.note(&format!(
            "`{SCALING}` is not a `brunovsky-bench-compare-scaling/1` file; rerun `cargo xtask bench-compare --scaling`."
        ));
        return Ok(());
    }
    let get = |k: &str| json.get(k).map(scalar).unwrap_or_default();
    let machine = json.get("machine");
    let m = |k: &str| machine.and_then(|m| m.get(k)).map(scalar).unwrap_or_default();
    let cap = json.get("cap_seconds").and_then(J::as_f64).unwrap_or(f64::NAN);
    s.prose(&format!(
        "From `{}`, on {} ({} threads; load average {} before, {} after); cap {} s per n and side. Times are \
         medians of the samples; node counts are distinct DAG nodes of our expressions (`ad_f^(n-1) g` and `T` \
         summed over their entries).",
        get("command"),
        m("cpu"),
        m("threads_available"),
        m("loadavg_before"),
        m("loadavg_after"),
        scalar(json.get("cap_seconds").unwrap_or(&J::Null)),
    ));
    let rows = json
        .get("rows")
        .and_then(J::as_array)
        .map(Vec::as_slice)
        .unwrap_or_default();
    let mut families: Vec<String> = Vec::new();
    for r in rows {
        let f = r.get("family").map(scalar).unwrap_or_default();
        if !families.contains(&f) {
            families.push(f);
        }
    }
    let num = |r: &J, k: &str| r.get(k).and_then(J::as_f64);
    let points = |family: &str, key: &str| -> Vec<(f64, f64)> {
        rows.iter()
            .filter(|r| r.get("family").and_then(J::as_str) == Some(family))
            .filter_map(|r| Some((num(r, "n")?, num(r, key)?)))
            .collect()
    };
    let mut plot = LinePlot::new(
        "Full derivation time against the number of states",
        "n (states)",
        "time (s), log scale",
    )
    .log_y()
    .legend(crate::plot::Legend::UpperLeft)
    .size(720, 440);
    let (n_lo, n_hi) = rows
        .iter()
        .filter_map(|r| num(r, "n"))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), n| {
            (a.min(n), b.max(n))
        });
    if n_lo.is_finite() {
        plot = plot.x_labels((n_hi - n_lo) as usize + 1);
    }
    let mut any = false;
    for (i, f) in families.iter().enumerate() {
        let ours = points(f, "ours_seconds");
        let sympy = points(f, "sympy_seconds");
        any |= !ours.is_empty() || !sympy.is_empty();
        plot = plot
            .add_colored(&format!("{f}: brunovsky"), ours, Style::Line, i)
            .add_colored(&format!("{f}: SymPy"), sympy, Style::Thin, i);
    }
    if any && cap.is_finite() && cap > 0.0 {
        plot = plot.add_colored(
            &format!("cap ({cap} s)"),
            vec![(n_lo, cap), (n_hi, cap)],
            Style::Reference,
            6,
        );
    }
    if any {
        s.plot(plot.render(
            "scaling",
            "Time of the full feedback-linearization derivation against n (log scale): brunovsky (solid) and \
             SymPy unsimplified (thin, dotted), one colour per family; a missing point timed out at the cap.",
        )?);
    } else {
        s.note(&format!("`{SCALING}` holds no measured time."));
    }
    let mut t = Table::new(
        "bench-compare-scaling",
        "Time against n (from `cargo xtask bench-compare --scaling`)",
        &[
            "family",
            "n",
            "ours (s)",
            "SymPy (s)",
            "SymPy / ours",
            "verdict, r",
            "nodes ad_f^(n-1) g",
            "nodes L_f^n h",
            "nodes T",
            "nodes alpha",
            "nodes alpha (SymPy)",
            "peak RSS (MiB)",
        ],
    );
    let side = |r: &J, status: &str, seconds: &str| -> Cell {
        match (r.get(status).and_then(J::as_str), num(r, seconds)) {
            (Some("ok"), Some(x)) => Cell::sci(x, 3),
            (Some("timeout"), _) => Cell::text(format!("> {cap} (cap)")),
            (Some("not_run"), _) => Cell::text("not run"),
            (Some(other), _) => Cell::text(other),
            (None, _) => Cell::text(""),
        }
    };
    let count = |r: &J, k: &str| num(r, k).map_or(Cell::text("-"), |x| Cell::num(x, 0));
    for r in rows {
        if r.get("ours_status").and_then(J::as_str) == Some("not_run")
            && r.get("sympy_status").and_then(J::as_str) == Some("not_run")
        {
            continue;
        }
        let verdict = match r.get("verdict").and_then(J::as_str) {
            Some("Linearizable") => "linearizable",
            Some("LinearizableAwayFromSingularSet") => "away from the singular set",
            Some("NotLinearizable") => "not linearizable",
            _ => "-",
        };
        let rd = num(r, "relative_degree").map_or(String::new(), |x| format!(", r = {x}"));
        t.row(vec![
            Cell::text(r.get("family").map(scalar).unwrap_or_default()),
            count(r, "n"),
            side(r, "ours_status", "ours_seconds"),
            side(r, "sympy_status", "sympy_seconds"),
            num(r, "ratio").map_or(Cell::text("-"), ratio_cell),
            Cell::text(format!("{verdict}{rd}")),
            count(r, "ad_nodes"),
            count(r, "lf_n_nodes"),
            count(r, "t_nodes"),
            count(r, "alpha_nodes"),
            count(r, "sympy_alpha_nodes"),
            num(r, "peak_rss_mib").map_or(Cell::text("-"), |x| Cell::num(x, 0)),
        ]);
    }
    s.table(t);
    s.attach("bench-compare-scaling", json);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_from_array_or_object() {
        let a: J = serde_json::json!([{"bench": "rk4", "ratio": 2.5}]);
        assert_eq!(records(&a).0.len(), 1);
        let o: J = serde_json::json!({"machine": "2 cores", "results": [{"bench": "rk4", "ratio": 2.5}, {"bench": "x"}]});
        let (r, ctx) = records(&o);
        assert_eq!(r.len(), 2);
        assert_eq!(ctx.as_deref(), Some("machine: 2 cores"));
        let t = record_table(&r);
        assert_eq!(t.columns, vec!["bench", "ratio"]);
        assert_eq!(t.rows[1][1].to_text(), "");
    }

    #[test]
    fn schema_v1_lists_comparisons_with_targets() {
        let j: J = serde_json::json!({
            "schema": "brunovsky-bench-compare/1", "command": "cargo xtask bench-compare", "quick": false, "rounds": 3,
            "machine": {"cpu": "x", "threads_available": 2},
            "comparisons": [
                {"what": "a", "numerator_task": "n", "denominator_task": "d", "field": "seconds", "numerator": 2.0,
                 "denominator": 1.0, "ratio": 2.0, "target": {"kind": "at_least", "bound": 1.5}, "met": true},
                {"what": "b", "field": "seconds", "ratio": null, "target": {"kind": "info", "bound": null}, "met": null,
                 "missing_tasks": ["d"]}
            ]
        });
        let mut s = Section::new("performance", "Performance");
        schema_v1(&mut s, &j);
        let t = s.tables().next().unwrap();
        assert_eq!(t.rows.len(), 2);
        assert_eq!(t.rows[0][2].to_text(), ">= 1.5");
        assert_eq!(t.rows[0][3].to_text(), "yes");
        assert_eq!(t.rows[1][1].to_text(), "not measured");
    }

    #[test]
    fn native_speed_rows_get_their_own_table_and_absolute_rows_read_in_seconds() {
        let j: J = serde_json::json!({
            "schema": "brunovsky-bench-compare/1", "command": "cargo xtask bench-compare", "quick": true, "rounds": 1,
            "comparisons": [
                {"id": "derivation_vs_sympy_simplify", "what": "d", "numerator_task": "n", "denominator_task": "d",
                 "field": "seconds", "numerator": 3.0, "denominator": 1.0, "ratio": 3.0,
                 "target": {"kind": "at_least", "bound": 300.0}, "met": false},
                {"id": "jit_compile_flexible_joint", "what": "compile", "numerator_task": "rust_jit_compile_fj_programs",
                 "denominator_task": "", "field": "seconds", "numerator": 0.00105, "denominator": null,
                 "ratio": 0.00105, "target": {"kind": "at_most", "bound": 0.005}, "met": true},
                {"id": "codegen_c_vs_hand", "what": "c", "numerator_task": "codegen_c_u_call",
                 "denominator_task": "codegen_c_hand_call", "field": "seconds", "numerator": 2.2e-8,
                 "denominator": 2.0e-8, "ratio": 1.1, "target": {"kind": "at_most", "bound": 1.1}, "met": true}
            ]
        });
        let mut s = Section::new("performance", "Performance");
        schema_v1(&mut s, &j);
        let all = s.tables().find(|t| t.id == "bench-compare").unwrap();
        assert_eq!(all.rows.len(), 3);
        let native = s.tables().find(|t| t.id == "bench-compare-native").unwrap();
        assert_eq!(
            native.rows.len(),
            2,
            "only the native-speed rows, in NATIVE_SPEED_ROWS order"
        );
        assert_eq!(native.rows[0][1].to_text(), "1.050 ms");
        assert_eq!(native.rows[0][2].to_text(), "<= 5.000 ms");
        assert_eq!(native.rows[0][5].to_text(), "-");
        assert_eq!(native.rows[1][1].to_text(), "1.10");
        assert_eq!(native.rows[1][2].to_text(), "<= 1.1");
    }

    #[test]
    fn scaling_file_gives_a_log_plot_and_a_table() {
        let root = std::env::temp_dir().join(format!("brunovsky-report-scaling-{}", std::process::id()));
        std::fs::create_dir_all(root.join("target/bench-compare")).unwrap();
        let j = serde_json::json!({
            "schema": "brunovsky-bench-compare-scaling/1", "command": "cargo xtask bench-compare --scaling",
            "cap_seconds": 60.0, "machine": {"cpu": "x", "threads_available": 2},
            "rows": [
                {"family": "trig_chain", "n": 3.0, "ours_status": "ok", "ours_seconds": 0.01, "sympy_status": "ok",
                 "sympy_seconds": 0.5, "ratio": 50.0, "verdict": "Linearizable", "relative_degree": 3.0,
                 "ad_nodes": 29.0, "lf_n_nodes": 30.0, "t_nodes": 26.0, "alpha_nodes": 31.0, "sympy_alpha_nodes": 32.0},
                {"family": "trig_chain", "n": 4.0, "ours_status": "ok", "ours_seconds": 0.04, "sympy_status": "timeout",
                 "sympy_seconds": null, "ratio": null},
                {"family": "trig_chain", "n": 5.0, "ours_status": "not_run", "sympy_status": "not_run"}
            ]
        });
        std::fs::write(root.join(SCALING), j.to_string()).unwrap();
        let opts = Options {
            quick: true,
            workspace_root: root.clone(),
        };
        let mut s = Section::new("performance", "Performance");
        scaling(&opts, &mut s).unwrap();
        let _ = std::fs::remove_dir_all(&root);
        let t = s.tables().find(|t| t.id == "bench-compare-scaling").unwrap();
        assert_eq!(t.rows.len(), 2, "the not-run row is left out");
        assert_eq!(t.rows[0][4].to_text(), "50.0");
        assert_eq!(t.rows[1][3].to_text(), "> 60 (cap)");
        assert_eq!(t.rows[0][5].to_text(), "linearizable, r = 3");
        let p = s.plots().next().expect("a plot");
        assert!(p.svg.contains("<svg"));
        // the data file keeps the seconds, not their logarithms
        assert!(
            p.data
                .rows
                .iter()
                .any(|row| matches!(row[2], crate::model::Value::Num(y) if y == 0.5))
        );
    }

    #[test]
    fn log_ticks_read_as_values() {
        use crate::plot::log_tick_label;
        assert_eq!(log_tick_label(-2.0), "0.01");
        assert_eq!(log_tick_label(0.0), "1");
        assert_eq!(log_tick_label(2.0), "100");
        assert_eq!(log_tick_label(-6.0), "1e-6");
        assert_eq!(log_tick_label(0.5f64.log10()), "0.50");
        assert_eq!(log_tick_label(3.2e5f64.log10()), "3.2e5");
    }

    #[test]
    fn missing_file_says_how_to_make_it() {
        let opts = Options {
            quick: true,
            workspace_root: std::env::temp_dir().join("no-such-brunovsky-root"),
        };
        let mut s = Section::new("performance", "Performance");
        build(&opts, &mut s).unwrap();
        assert!(
            s.blocks
                .iter()
                .any(|b| matches!(b, crate::Block::Code(c) if c.contains("cargo xtask bench-compare\n")))
        );
        assert!(s.blocks.iter().any(
            |b| matches!(b, crate::Block::Code(c) if c.contains("cargo xtask bench-compare --scaling"))
        ));
    }
}
