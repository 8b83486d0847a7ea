//! `cargo xtask bench-compare --scaling [--family F]... [--min-n N] [--max-n N] [--cap SECONDS]
//! [--skip-python] [--out FILE]`
//!
//! Time against the state dimension `n`: for each benchmark family of
//! `brunovsky_plants::families` (default: all three) and `n = min-n..=max-n` (default 3..=12), SymPy's
//! unsimplified derivation of the analysis quantities (`benches/compare/sympy_scaling.py`) and
//! `brunovsky analyze` through the library (`examples/bench_scaling.rs`), both on the same generated
//! system files (`target/bench-compare/scaling-systems/{family}_n{n}.toml`), family by family, back
//! to back. Each sample runs in a child process killed after `--cap` seconds (default 60); a family
//! stops at its first `n` that times out, on each side separately. Prints the time-against-`n` table
//! with node counts and writes `target/bench-compare/scaling.json` (or `--out FILE`; schema
//! `brunovsky-bench-compare-scaling/1`, described in `benches/compare/README.md`).

use anyhow::{Context, Result, anyhow, bail};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use super::{Json, Tasks, cpu_model, load_average, run_json_lines, seconds_text};

/// The family names of `brunovsky_plants::families::Family::ALL`, in run order.
const FAMILIES: [&str; 3] = ["trig_chain", "poly_chain", "pendulum_chain"];

/// Where the generated system files go, relative to the workspace root.
const SYSTEMS_DIR: &str = "target/bench-compare/scaling-systems";

const USAGE: &str = "usage: cargo xtask bench-compare --scaling [--family F]... [--min-n N] [--max-n N] \
                     [--cap SECONDS] [--skip-python] [--out FILE]";

struct Options {
    families: Vec<String>,
    min_n: usize,
    max_n: usize,
    cap: f64,
    skip_python: bool,
    out: Option<PathBuf>,
}

fn parse_args(args: &[String]) -> Result<Options> {
    let mut o = Options {
        families: Vec::new(),
        min_n: 3,
        max_n: 12,
        cap: 60.0,
        skip_python: false,
        out: None,
    };
    let mut it = args.iter();
    let int = |flag: &str, v: Option<&String>| -> Result<usize> {
        let v = v.ok_or_else(|| anyhow!("{flag} needs a value (an integer from 2 to 64)"))?;
        v.parse()
            .ok()
            .filter(|n| (2..=64).contains(n))
            .ok_or_else(|| anyhow!("{flag} {v}: expected an integer from 2 to 64"))
    };
    while let Some(a) = it.next() {
        match a.as_str() {
            "--scaling" => {}
            "--skip-python" => o.skip_python = true,
            "--family" => {
                let v = it
                    .next()
                    .ok_or_else(|| anyhow!("--family needs a value (one of {})", FAMILIES.join(", ")))?;
                for name in v.split(',').map(str::trim).filter(|s| !s.is_empty()) {
                    if !FAMILIES.contains(&name) {
                        bail!(
                            "--family {name}: unknown family; expected one of {}",
                            FAMILIES.join(", ")
                        );
                    }
                    if !o.families.iter().any(|f| f == name) {
                        o.families.push(name.to_string());
                    }
                }
            }
            "--min-n" => o.min_n = int("--min-n", it.next())?,
            "--max-n" => o.max_n = int("--max-n", it.next())?,
            "--cap" => {
                let v = it
                    .next()
                    .ok_or_else(|| anyhow!("--cap needs a value (seconds)"))?;
                o.cap = v
                    .parse()
                    .ok()
                    .filter(|c: &f64| c.is_finite() && *c > 0.0)
                    .ok_or_else(|| anyhow!("--cap {v}: expected a positive number of seconds"))?;
            }
            "--out" => {
                let v = it.next().ok_or_else(|| anyhow!("--out needs a file path"))?;
                o.out = Some(PathBuf::from(v));
            }
            other => bail!("unknown argument `{other}` with --scaling; {USAGE}"),
        }
    }
    if o.min_n > o.max_n {
        bail!("--min-n {} exceeds --max-n {}", o.min_n, o.max_n);
    }
    if o.families.is_empty() {
        o.families = FAMILIES.iter().map(|s| s.to_string()).collect();
    }
    Ok(o)
}

/// Runs the scaling comparison (called by `bench_compare::run` when `--scaling` is given).
pub fn run(root: &Path, args: &[String]) -> Result<()> {
    let opts = parse_args(args)?;
    let compare = root.join("benches/compare");
    let systems = root.join(SYSTEMS_DIR);
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());

    eprintln!("bench-compare --scaling: building the Rust side (release)…");
    let built = build_example(root, &cargo)?;
    // Run a private copy: a build in this working tree during the run (other work goes on here)
    // cannot replace the binary between families.
    let bin_dir = root.join("target/bench-compare/scaling-bin");
    std::fs::create_dir_all(&bin_dir).with_context(|| format!("creating {}", bin_dir.display()))?;
    let exe = bin_dir.join("bench_scaling");
    std::fs::copy(&built, &exe)
        .with_context(|| format!("copying {} to {}", built.display(), exe.display()))?;
    let example = |extra: &[&str]| {
        let mut c = Command::new(&exe);
        c.current_dir(root).args(extra);
        c
    };
    let (min_n, max_n, cap) = (
        opts.min_n.to_string(),
        opts.max_n.to_string(),
        opts.cap.to_string(),
    );
    let families = opts.families.join(",");
    let systems_arg = systems.display().to_string();

    // The system files, written once by the Rust generator and read by both sides.
    let status = example(&[
        "--write-systems",
        &systems_arg,
        "--family",
        &families,
        "--min-n",
        &min_n,
        "--max-n",
        &max_n,
    ])
    .stdout(Stdio::null())
    .stderr(Stdio::null())
    .status()
    .context("writing the system files")?;
    if !status.success() {
        bail!("bench_scaling --write-systems {systems_arg} failed ({status})");
    }

    let python = if opts.skip_python {
        None
    } else {
        Some(super::bootstrap_python(&compare)?)
    };

    let load_before = load_average();
    let mut tasks = Tasks::new();
    for family in &opts.families {
        if let Some(py) = &python {
            run_json_lines(
                Command::new(py).current_dir(&compare).args([
                    "sympy_scaling.py",
                    "--dir",
                    &systems_arg,
                    "--family",
                    family,
                    "--min-n",
                    &min_n,
                    "--max-n",
                    &max_n,
                    "--cap",
                    &cap,
                ]),
                &mut tasks,
            )?;
        }
        run_json_lines(
            &mut example(&[
                "--family",
                family,
                "--min-n",
                &min_n,
                "--max-n",
                &max_n,
                "--cap",
                &cap,
                "--systems-dir",
                &systems_arg,
            ]),
            &mut tasks,
        )?;
    }
    let load_after = load_average();

    let rows = rows(&opts, &tasks);
    println!("{}", render_table(&rows, opts.cap));
    let out = opts
        .out
        .clone()
        .unwrap_or_else(|| root.join("target/bench-compare/scaling.json"));
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let json = scaling_json(
        args,
        &opts,
        &rows,
        &tasks,
        load_before.as_deref(),
        load_after.as_deref(),
    );
    std::fs::write(&out, json.pretty()).with_context(|| format!("writing {}", out.display()))?;
    eprintln!("bench-compare --scaling: wrote {}", out.display());
    Ok(())
}

/// `cargo build --release -p brunovsky --example bench_scaling`; returns the executable's path (from
/// cargo's JSON messages, so `CARGO_TARGET_DIR` and `build.target-dir` are honoured).
fn build_example(root: &Path, cargo: &str) -> Result<PathBuf> {
    let out = Command::new(cargo)
        .current_dir(root)
        .args([
            "build",
            "--release",
            "-p",
            "brunovsky",
            "--example",
            "bench_scaling",
            "--message-format=json-render-diagnostics",
        ])
        .stderr(Stdio::inherit())
        .output()
        .context("running cargo build")?;
    if !out.status.success() {
        bail!(
            "cargo build --release --example bench_scaling failed ({})",
            out.status
        );
    }
    let text = String::from_utf8_lossy(&out.stdout);
    for line in text.lines().filter(|l| l.contains("\"executable\"")) {
        let Ok(msg) = Json::parse(line) else { continue };
        let is_it = msg
            .get("target")
            .and_then(|t| t.get("name"))
            .and_then(Json::as_str)
            == Some("bench_scaling");
        if let (true, Some(exe)) = (is_it, msg.get("executable").and_then(Json::as_str)) {
            return Ok(PathBuf::from(exe));
        }
    }
    bail!("cargo build printed no executable for the bench_scaling example")
}

/// One `(family, n)` of the table.
struct Row {
    family: String,
    n: usize,
    ours: Option<Json>,
    sympy: Option<Json>,
}

impl Row {
    fn seconds(side: Option<&Json>) -> Option<f64> {
        let s = side?;
        (s.get("status").and_then(Json::as_str) == Some("ok"))
            .then(|| s.get("seconds").and_then(Json::as_f64))
            .flatten()
    }
    fn ratio(&self) -> Option<f64> {
        match (
            Self::seconds(self.sympy.as_ref()),
            Self::seconds(self.ours.as_ref()),
        ) {
            (Some(s), Some(o)) if o > 0.0 => Some(s / o),
            _ => None,
        }
    }
    fn ours_num(&self, key: &str) -> Option<f64> {
        self.ours.as_ref()?.get(key)?.as_f64()
    }
    fn sympy_num(&self, key: &str) -> Option<f64> {
        self.sympy.as_ref()?.get(key)?.as_f64()
    }
}

fn rows(opts: &Options, tasks: &Tasks) -> Vec<Row> {
    let mut rows = Vec::new();
    for family in &opts.families {
        for n in opts.min_n..=opts.max_n {
            rows.push(Row {
                family: family.clone(),
                n,
                ours: tasks.get(&format!("rust_scaling_{family}_n{n}")).cloned(),
                sympy: tasks.get(&format!("sympy_scaling_{family}_n{n}")).cloned(),
            });
        }
    }
    rows
}

/// A side's time, or why there is none.
fn side_text(side: Option<&Json>, cap: f64) -> String {
    let Some(s) = side else {
        return "—".into();
    };
    match s.get("status").and_then(Json::as_str) {
        Some("ok") => s
            .get("seconds")
            .and_then(Json::as_f64)
            .map_or("?".into(), seconds_text),
        Some("timeout") => format!("> {} (cap)", seconds_text(cap)),
        Some(other) => other.to_string(),
        None => "?".into(),
    }
}

fn render_table(rows: &[Row], cap: f64) -> String {
    let head = [
        "family",
        "n",
        "ours",
        "SymPy",
        "SymPy/ours",
        "verdict, r",
        "ad_f^(n-1) g",
        "L_f^n h",
        "T",
        "alpha",
        "alpha (SymPy)",
        "peak RSS",
    ];
    let int = |x: Option<f64>| x.map_or("—".to_string(), |v| format!("{v:.0}"));
    let mut lines: Vec<Vec<String>> = vec![head.iter().map(|s| s.to_string()).collect()];
    for r in rows {
        if r.ours.is_none() && r.sympy.is_none() {
            continue; // not run on either side (larger than a timed-out n)
        }
        let verdict = r.ours.as_ref().map_or("—".to_string(), |o| {
            let v = match o.get("verdict").and_then(Json::as_str) {
                Some("Linearizable") => "yes",
                Some("LinearizableAwayFromSingularSet") => "yes*",
                Some("NotLinearizable") => "no",
                _ => "—",
            };
            match o.get("relative_degree").and_then(Json::as_f64) {
                Some(rd) => format!("{v}, {rd:.0}"),
                None => v.to_string(),
            }
        });
        lines.push(vec![
            r.family.clone(),
            r.n.to_string(),
            side_text(r.ours.as_ref(), cap),
            side_text(r.sympy.as_ref(), cap),
            r.ratio().map_or("—".into(), |x| {
                if x >= 100.0 {
                    format!("{x:.0}x")
                } else {
                    format!("{x:.2}x")
                }
            }),
            verdict,
            int(r.ours_num("ad_nodes")),
            int(r.ours_num("lf_n_nodes")),
            int(r.ours_num("t_nodes")),
            int(r.ours_num("alpha_nodes")),
            int(r.sympy_num("alpha_nodes")),
            r.ours_num("peak_rss_mib")
                .map_or("—".into(), |m| format!("{m:.0} MiB")),
        ]);
    }
    let mut widths = vec![0usize; head.len()];
    for l in &lines {
        for (w, c) in widths.iter_mut().zip(l) {
            *w = (*w).max(c.chars().count());
        }
    }
    let mut s = String::new();
    for (i, l) in lines.iter().enumerate() {
        for (j, (c, w)) in l.iter().zip(&widths).enumerate() {
            let pad = " ".repeat(w - c.chars().count());
            if j == 0 || j == 5 {
                let _ = write!(s, "{c}{pad}");
            } else {
                let _ = write!(s, "{pad}{c}");
            }
            s.push_str(if j + 1 < l.len() { "  " } else { "" });
        }
        s = s.trim_end().to_string();
        s.push('\n');
        if i == 0 {
            let total = widths.iter().sum::<usize>() + 2 * (widths.len() - 1);
            s.push_str(&"-".repeat(total));
            s.push('\n');
        }
    }
    s.push_str(
        "ours: `brunovsky analyze FILE` through the library (read, Derivation::run, to_text), one fresh process \
         per sample, median;\nSymPy: benches/compare/sympy_scaling.py, unsimplified; verdict yes = Linearizable, \
         yes* = LinearizableAwayFromSingularSet, r = relative degree;\nnode counts (distinct DAG nodes, ours): \
         ad_f^(n-1) g and T summed over their entries; — = not run (a smaller n timed out)\n",
    );
    s
}

fn scaling_json(
    args: &[String],
    opts: &Options,
    rows: &[Row],
    tasks: &Tasks,
    load_before: Option<&str>,
    load_after: Option<&str>,
) -> Json {
    let s = |x: &str| Json::Str(x.to_string());
    let num = |x: Option<f64>| x.map_or(Json::Null, Json::Num);
    let unix = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let mut command = String::from("cargo xtask bench-compare");
    for a in args {
        command.push(' ');
        command.push_str(a);
    }
    let status = |side: Option<&Json>| {
        side.and_then(|j| j.get("status"))
            .cloned()
            .unwrap_or_else(|| s("not_run"))
    };
    let rows_json = rows
        .iter()
        .map(|r| {
            let ours = r.ours.as_ref();
            let sympy = r.sympy.as_ref();
            let field =
                |side: Option<&Json>, k: &str| side.and_then(|j| j.get(k)).cloned().unwrap_or(Json::Null);
            Json::Obj(vec![
                ("family".into(), s(&r.family)),
                ("n".into(), Json::Num(r.n as f64)),
                ("ours_status".into(), status(ours)),
                ("ours_seconds".into(), num(Row::seconds(ours))),
                ("sympy_status".into(), status(sympy)),
                ("sympy_seconds".into(), num(Row::seconds(sympy))),
                ("ratio".into(), num(r.ratio())),
                ("verdict".into(), field(ours, "verdict")),
                ("relative_degree".into(), field(ours, "relative_degree")),
                ("ad_nodes".into(), field(ours, "ad_nodes")),
                ("lf_n_nodes".into(), field(ours, "lf_n_nodes")),
                ("t_nodes".into(), field(ours, "t_nodes")),
                ("alpha_nodes".into(), field(ours, "alpha_nodes")),
                ("peak_rss_mib".into(), field(ours, "peak_rss_mib")),
                ("sympy_ad_nodes".into(), field(sympy, "ad_nodes")),
                ("sympy_lf_n_nodes".into(), field(sympy, "lf_n_nodes")),
                ("sympy_t_nodes".into(), field(sympy, "t_nodes")),
                ("sympy_alpha_nodes".into(), field(sympy, "alpha_nodes")),
            ])
        })
        .collect();
    let machine = Json::Obj(vec![
        ("cpu".into(), cpu_model().map_or(Json::Null, Json::Str)),
        (
            "threads_available".into(),
            Json::Num(std::thread::available_parallelism().map_or(0, |n| n.get()) as f64),
        ),
        ("os".into(), s(std::env::consts::OS)),
        ("arch".into(), s(std::env::consts::ARCH)),
        ("loadavg_before".into(), load_before.map_or(Json::Null, s)),
        ("loadavg_after".into(), load_after.map_or(Json::Null, s)),
    ]);
    Json::Obj(vec![
        ("schema".into(), s("brunovsky-bench-compare-scaling/1")),
        ("command".into(), Json::Str(command)),
        ("unix_time".into(), Json::Num(unix as f64)),
        ("cap_seconds".into(), Json::Num(opts.cap)),
        ("min_n".into(), Json::Num(opts.min_n as f64)),
        ("max_n".into(), Json::Num(opts.max_n as f64)),
        (
            "families".into(),
            Json::Arr(opts.families.iter().map(|f| s(f)).collect()),
        ),
        ("python".into(), Json::Bool(!opts.skip_python)),
        ("machine".into(), machine),
        ("rows".into(), Json::Arr(rows_json)),
        (
            "tasks".into(),
            Json::Obj(tasks.iter().map(|(k, v)| (k.clone(), v.clone())).collect()),
        ),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn task(status: &str, seconds: Option<f64>) -> Json {
        Json::Obj(vec![
            ("status".into(), Json::Str(status.into())),
            ("seconds".into(), seconds.map_or(Json::Null, Json::Num)),
            ("alpha_nodes".into(), Json::Num(42.0)),
            ("verdict".into(), Json::Str("Linearizable".into())),
            ("relative_degree".into(), Json::Num(3.0)),
        ])
    }

    #[test]
    fn options_default_and_reject_bad_values() {
        let a = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let o = parse_args(&a(&["--scaling"])).unwrap();
        assert_eq!((o.min_n, o.max_n, o.cap), (3, 12, 60.0));
        assert_eq!(o.families, FAMILIES);
        let o = parse_args(&a(&[
            "--scaling",
            "--family",
            "poly_chain,trig_chain",
            "--max-n",
            "5",
            "--cap",
            "2.5",
        ]))
        .unwrap();
        assert_eq!(o.families, ["poly_chain", "trig_chain"]);
        assert_eq!((o.max_n, o.cap), (5, 2.5));
        assert!(parse_args(&a(&["--scaling", "--family", "nope"])).is_err());
        assert!(parse_args(&a(&["--scaling", "--max-n", "1"])).is_err());
        assert!(parse_args(&a(&["--scaling", "--min-n", "6", "--max-n", "5"])).is_err());
        assert!(parse_args(&a(&["--scaling", "--cap", "0"])).is_err());
        assert!(parse_args(&a(&["--scaling", "--rounds", "2"])).is_err());
    }

    #[test]
    fn rows_pair_the_sides_and_the_table_marks_timeouts() {
        let mut tasks = Tasks::new();
        tasks.insert("rust_scaling_trig_chain_n3".into(), task("ok", Some(0.01)));
        tasks.insert("sympy_scaling_trig_chain_n3".into(), task("ok", Some(1.0)));
        tasks.insert("rust_scaling_trig_chain_n4".into(), task("ok", Some(0.5)));
        tasks.insert("sympy_scaling_trig_chain_n4".into(), task("timeout", None));
        let opts = Options {
            families: vec!["trig_chain".into()],
            min_n: 3,
            max_n: 5,
            cap: 60.0,
            skip_python: false,
            out: None,
        };
        let rows = rows(&opts, &tasks);
        assert_eq!(rows.len(), 3);
        assert_eq!(rows[0].ratio(), Some(100.0));
        assert_eq!(rows[1].ratio(), None);
        let t = render_table(&rows, 60.0);
        assert!(t.contains("100x"), "{t}");
        assert!(t.contains("> 60.000 s (cap)"), "{t}");
        assert!(t.contains("yes, 3"), "{t}");
        // n = 5 ran on neither side: no line
        assert!(!t.lines().any(|l| l.starts_with("trig_chain   5")), "{t}");
        let j = scaling_json(&[], &opts, &rows, &tasks, None, None);
        let Some(Json::Arr(rs)) = j.get("rows") else {
            panic!("rows")
        };
        assert_eq!(rs[1].get("sympy_status").and_then(Json::as_str), Some("timeout"));
        assert_eq!(rs[2].get("ours_status").and_then(Json::as_str), Some("not_run"));
        assert_eq!(rs[0].get("ratio").and_then(Json::as_f64), Some(100.0));
        assert!(Json::parse(&j.pretty()).is_ok());
    }
}
