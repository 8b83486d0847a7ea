//! `cargo xtask bench-compare [--quick] [--rounds N] [--skip-python] [--only PREFIX]... [--out FILE]`, and
//! `cargo xtask bench-compare --scaling [--family F]... [--min-n N] [--max-n N] [--cap SECONDS]`
//!
//! Runs, back to back on this machine, the Python references in `benches/compare/` (SymPy derivation,
//! SciPy `solve_ivp(RK45)` closed loop; venv bootstrapped by `benches/compare/setup.sh`) and the Rust
//! side (`cargo run --release -p brunovsky --example bench_compare`), then prints a table of ratios
//! against the performance targets and writes it, with every raw measurement, to
//! `target/bench-compare/results.json` (schema: `benches/compare/README.md`).
//!
//! With `--rounds N` the whole Python + Rust pair runs N times, alternating, and each ratio is the
//! median of the N per-round ratios (these machines are noisy: two cores, other builds running).
//!
//! With `--only PREFIX` (repeatable) only the tasks whose names start with one of the prefixes run
//! (the example's `--only`; a Python script runs when a prefix names its tasks, `sympy_derivation`
//! or `scipy_rk45`), and the printed table lists only the rows with a measured task (the file
//! keeps every row, the others "not measured"), e.g.
//! `--only rust_controller --only codegen --only rust_jit` for the controller-call, generated-code
//! and compile-time rows.
//!
//! With `--scaling` it runs the time-against-`n` comparison instead (`scaling.rs`: the benchmark
//! families of `brunovsky_plants::families`, SymPy's `sympy_scaling.py` against
//! `examples/bench_scaling.rs`, written to `target/bench-compare/scaling.json`); without it the
//! behaviour above is unchanged.
//!
//! With `--robots` it compares the compiled rigid-body kernels of brunovsky-robot with
//! Pinocchio's (C++ and Python) on the same models and states instead (`robots.rs`, written to
//! `target/bench-compare/robots.json`).
//!
//! The JSON the scripts print is parsed by serde_json into the small `Json` value at the end of
//! this file (it keeps members in order and reads Python's `NaN`/`Infinity`), which also writes
//! `results.json`.

use anyhow::{Context, Result, anyhow, bail};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};

mod robots;
mod scaling;

/// Entry point from `main.rs`: errors are printed on stderr, exit status 1.
pub fn main(root: &Path, args: &[String]) -> ExitCode {
    match run(root, args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask bench-compare: {e:#}");
            ExitCode::from(1)
        }
    }
}

struct Options {
    quick: bool,
    rounds: usize,
    skip_python: bool,
    only: Vec<String>,
    out: Option<PathBuf>,
}

impl Options {
    /// Whether the tasks named `tag…` run under `--only` (all run without it).
    fn wants(&self, tag: &str) -> bool {
        self.only.is_empty()
            || self
                .only
                .iter()
                .any(|p| tag.starts_with(p.as_str()) || p.starts_with(tag))
    }
}

fn parse_args(args: &[String]) -> Result<Options> {
    let mut o = Options {
        quick: false,
        rounds: 1,
        skip_python: false,
        only: Vec::new(),
        out: None,
    };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--quick" => o.quick = true,
            "--skip-python" => o.skip_python = true,
            "--rounds" => {
                let v = it
                    .next()
                    .ok_or_else(|| anyhow!("--rounds needs a value (a positive integer)"))?;
                o.rounds = v
                    .parse()
                    .ok()
                    .filter(|&n: &usize| n > 0)
                    .ok_or_else(|| anyhow!("--rounds {v}: expected a positive integer"))?;
            }
            "--only" => {
                let v = it
                    .next()
                    .ok_or_else(|| anyhow!("--only needs a task-name prefix (e.g. rust_controller)"))?;
                o.only.push(v.clone());
            }
            "--out" => {
                let v = it.next().ok_or_else(|| anyhow!("--out needs a file path"))?;
                o.out = Some(PathBuf::from(v));
            }
            other => bail!(
                "unknown argument `{other}`; usage: cargo xtask bench-compare [--quick] [--rounds N] \
                 [--skip-python] [--only PREFIX]... [--out FILE], or cargo xtask bench-compare --scaling [--family F]... \
                 [--min-n N] [--max-n N] [--cap SECONDS] [--skip-python] [--out FILE], or cargo xtask bench-compare --robots \
                 [--quick] [--skip-cpp] [--skip-python] [--out FILE]"
            ),
        }
    }
    Ok(o)
}

/// Tasks of one round: task name -> its JSON object (the last line with that name wins).
type Tasks = BTreeMap<String, Json>;

fn run(root: &Path, args: &[String]) -> Result<()> {
    if args.iter().any(|a| a == "--scaling") {
        return scaling::run(root, args);
    }
    if args.iter().any(|a| a == "--robots") {
        return robots::run(root, args);
    }
    let opts = parse_args(args)?;
    let compare = root.join("benches/compare");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());

    // Build the Rust side first so that no compilation overlaps a timed run.
    eprintln!("bench-compare: building the Rust side (release)…");
    let status = Command::new(&cargo)
        .current_dir(root)
        .args([
            "build",
            "--release",
            "-p",
            "brunovsky",
            "--example",
            "bench_compare",
        ])
        .status()
        .context("running cargo build")?;
    if !status.success() {
        bail!("cargo build --release --example bench_compare failed ({status})");
    }

    let python = if opts.skip_python || !(opts.wants("sympy_derivation") || opts.wants("scipy_rk45")) {
        None
    } else {
        Some(bootstrap_python(&compare)?)
    };

    let load_before = load_average();
    let mut rounds: Vec<Tasks> = Vec::new();
    for r in 0..opts.rounds {
        eprintln!("bench-compare: round {}/{}", r + 1, opts.rounds);
        let mut tasks = Tasks::new();
        if let Some(py) = &python {
            let reps = if opts.quick {
                ["--repeats", "1", "--expand-repeats", "2"]
            } else {
                ["--repeats", "3", "--expand-repeats", "5"]
            };
            if opts.wants("sympy_derivation") {
                run_json_lines(
                    Command::new(py)
                        .current_dir(&compare)
                        .arg("sympy_derivation.py")
                        .args(reps),
                    &mut tasks,
                )?;
            }
            let reps = if opts.quick { "3" } else { "9" };
            if opts.wants("scipy_rk45") {
                run_json_lines(
                    Command::new(py).current_dir(&compare).args([
                        "scipy_closed_loop.py",
                        "--check",
                        "--repeats",
                        reps,
                    ]),
                    &mut tasks,
                )?;
            }
        }
        let mut rust = Command::new(&cargo);
        rust.current_dir(root).args([
            "run",
            "-q",
            "--release",
            "-p",
            "brunovsky",
            "--example",
            "bench_compare",
            "--",
        ]);
        if opts.quick {
            rust.arg("--quick");
        }
        for p in &opts.only {
            rust.args(["--only", p]);
        }
        run_json_lines(&mut rust, &mut tasks)?;
        rounds.push(tasks);
    }
    let load_after = load_average();

    let rows: Vec<Row> = COMPARISONS.iter().map(|c| evaluate(c, &rounds)).collect();
    // under --only the printed table lists the measured rows; the file keeps every row
    let shown: Vec<&Row> = rows
        .iter()
        .filter(|r| opts.only.is_empty() || r.num_value.is_some() || r.den_value.is_some())
        .collect();
    let table = render_table(&shown);
    println!("{table}");

    let out = opts
        .out
        .clone()
        .unwrap_or_else(|| root.join("target/bench-compare/results.json"));
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let json = results_json(
        args,
        &opts,
        &rows,
        &rounds,
        load_before.as_deref(),
        load_after.as_deref(),
    );
    std::fs::write(&out, json.pretty()).with_context(|| format!("writing {}", out.display()))?;
    eprintln!("bench-compare: wrote {}", out.display());
    Ok(())
}

/// Bootstraps `benches/compare/.venv` (`setup.sh`) and returns its python.
fn bootstrap_python(compare: &Path) -> Result<PathBuf> {
    eprintln!("bench-compare: bootstrapping benches/compare/.venv…");
    let out = Command::new("bash")
        .arg(compare.join("setup.sh"))
        .stderr(Stdio::inherit())
        .output()
        .context("running benches/compare/setup.sh")?;
    if !out.status.success() {
        bail!("benches/compare/setup.sh failed ({})", out.status);
    }
    let py = String::from_utf8(out.stdout)?
        .trim()
        .lines()
        .last()
        .unwrap_or_default()
        .to_string();
    if py.is_empty() {
        bail!("benches/compare/setup.sh printed no python path");
    }
    Ok(PathBuf::from(py))
}

/// Run a command whose stdout is JSON Lines; add each object (keyed by its "task") to `tasks`.
fn run_json_lines(cmd: &mut Command, tasks: &mut Tasks) -> Result<()> {
    let shown = format!("{cmd:?}");
    eprintln!("bench-compare: {shown}");
    let out = cmd
        .stderr(Stdio::inherit())
        .output()
        .with_context(|| format!("running {shown}"))?;
    if !out.status.success() {
        bail!("{shown} failed ({})", out.status);
    }
    let text = String::from_utf8(out.stdout).with_context(|| format!("{shown}: stdout is not UTF-8"))?;
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if !line.starts_with('{') {
            continue;
        }
        let v = Json::parse(line).with_context(|| format!("{shown}: line {}: {line}", i + 1))?;
        let name = v
            .get("task")
            .and_then(Json::as_str)
            .ok_or_else(|| anyhow!("{shown}: line {}: no \"task\" string", i + 1))?
            .to_string();
        tasks.insert(name, v);
    }
    Ok(())
}

/// How a ratio is judged.
#[derive(Clone, Copy)]
enum Target {
    /// ratio >= x
    AtLeast(f64),
    /// ratio <= x
    AtMost(f64),
    /// |ratio - 1| <= x
    Within(f64),
    /// reported, no target
    Info,
}

/// One line of the table: `ratio = num.field / den.field`; with an empty `den` the value
/// `num.field` itself (an absolute target, e.g. a compile time in seconds).
struct Comparison {
    id: &'static str,
    what: &'static str,
    num: &'static str,
    den: &'static str,
    field: &'static str,
    target: Target,
}

/// The targets of the issue "Performance: benchmarks and side-by-side comparisons".
const COMPARISONS: &[Comparison] = &[
    Comparison {
        id: "derivation_vs_sympy_simplify",
        what: "flexible-joint tuple: SymPy (simplify) time / brunovsky-lie time",
        num: "sympy_derivation_simplify",
        den: "rust_derivation",
        field: "seconds",
        target: Target::AtLeast(300.0),
    },
    Comparison {
        id: "derivation_vs_sympy_expand",
        what: "flexible-joint tuple: SymPy (expand only) time / brunovsky-lie time",
        num: "sympy_derivation_expand",
        den: "rust_derivation",
        field: "seconds",
        target: Target::Info,
    },
    Comparison {
        id: "closed_loop_vs_scipy_rtol1e-6",
        what: "10 s closed loop, rtol 1e-6: SciPy RK45 + lambdify / DP5 + LinearizedLoop (all compiled)",
        num: "scipy_rk45_lambdify_rtol1e-06",
        den: "rust_dp5_derived_rtol1e-06",
        field: "seconds",
        target: Target::AtLeast(200.0),
    },
    Comparison {
        id: "closed_loop_vs_scipy_rtol1e-9",
        what: "10 s closed loop, rtol 1e-9: SciPy RK45 + lambdify / DP5 + LinearizedLoop (all compiled)",
        num: "scipy_rk45_lambdify_rtol1e-09",
        den: "rust_dp5_derived_rtol1e-09",
        field: "seconds",
        target: Target::AtLeast(200.0),
    },
    Comparison {
        id: "user_path_vs_scipy_hand_rtol1e-6",
        what: "the documented user path (FeedbackLinearizingController, LinearizedLoop::new, DormandPrince45::solve), 10 s, rtol 1e-6: SciPy RK45 + hand-coded Python RHS / Rust",
        num: "scipy_rk45_hand_rtol1e-06",
        den: "rust_dp5_derived_rtol1e-06",
        field: "seconds",
        target: Target::AtLeast(400.0),
    },
    Comparison {
        id: "user_path_vs_scipy_hand_rtol1e-9",
        what: "the documented user path (FeedbackLinearizingController, LinearizedLoop::new, DormandPrince45::solve), 10 s, rtol 1e-9: SciPy RK45 + hand-coded Python RHS / Rust",
        num: "scipy_rk45_hand_rtol1e-09",
        den: "rust_dp5_derived_rtol1e-09",
        field: "seconds",
        target: Target::AtLeast(400.0),
    },
    Comparison {
        id: "closed_loop_vs_scipy_derived_u_rtol1e-6",
        what: "10 s closed loop, rtol 1e-6: SciPy RK45 + lambdify / DP5 + u compiled as one program",
        num: "scipy_rk45_lambdify_rtol1e-06",
        den: "rust_dp5_derived_u_rtol1e-06",
        field: "seconds",
        target: Target::Info,
    },
    Comparison {
        id: "closed_loop_vs_scipy_hand_rtol1e-6",
        what: "10 s closed loop, rtol 1e-6, both hand-written controllers: SciPy / DP5",
        num: "scipy_rk45_hand_rtol1e-06",
        den: "rust_dp5_hand_rtol1e-06",
        field: "seconds",
        target: Target::Info,
    },
    Comparison {
        id: "rhs_count_vs_scipy_rtol1e-6",
        what: "RHS evaluations, rtol 1e-6: DP5 / SciPy RK45",
        num: "rust_dp5_derived_rtol1e-06",
        den: "scipy_rk45_lambdify_rtol1e-06",
        field: "nfev",
        target: Target::Within(0.10),
    },
    Comparison {
        id: "rhs_count_vs_scipy_rtol1e-9",
        what: "RHS evaluations, rtol 1e-9: DP5 / SciPy RK45",
        num: "rust_dp5_derived_rtol1e-09",
        den: "scipy_rk45_lambdify_rtol1e-09",
        field: "nfev",
        target: Target::Within(0.10),
    },
    Comparison {
        id: "controller_call_derived_vs_hand",
        what: "one controller call u(x): FeedbackLinearizingController::control (u as one native program) / hand-written Rust",
        num: "rust_controller_derived_call",
        den: "rust_controller_hand_call",
        field: "seconds",
        target: Target::AtMost(1.2),
    },
    Comparison {
        id: "controller_call_tracking_derived_vs_hand",
        what: "one tracking controller call u(x, Y_d, y_d^(n)): FeedbackLinearizingController::tracking_control / hand-written Rust",
        num: "rust_controller_tracking_derived_call",
        den: "rust_controller_tracking_hand_call",
        field: "seconds",
        target: Target::AtMost(1.2),
    },
    Comparison {
        id: "codegen_c_vs_hand",
        what: "one call of the generated C controller (brunovsky codegen --lang c --fold, cc -O2) / the closed form written by hand in C, same driver",
        num: "codegen_c_u_call",
        den: "codegen_c_hand_call",
        field: "seconds",
        target: Target::AtMost(1.1),
    },
    Comparison {
        id: "codegen_rust_vs_hand",
        what: "one call of the generated Rust controller (brunovsky codegen --lang rust --fold, rustc -O) / the closed form written by hand in Rust, same driver",
        num: "codegen_rust_u_call",
        den: "codegen_rust_hand_call",
        field: "seconds",
        target: Target::AtMost(1.1),
    },
    Comparison {
        id: "codegen_params_c_vs_hand",
        what: "one call of the generated C controller with the parameters and gain as named constants the code reads (brunovsky codegen --lang c, cc -O2) / the closed form written by hand in C",
        num: "codegen_params_c_u_call",
        den: "codegen_params_c_hand_call",
        field: "seconds",
        target: Target::AtMost(1.1),
    },
    Comparison {
        id: "codegen_params_rust_vs_hand",
        what: "one call of the generated Rust controller with the parameters and gain as named constants the code reads (brunovsky codegen --lang rust, rustc -O) / the closed form written by hand in Rust",
        num: "codegen_params_rust_u_call",
        den: "codegen_params_rust_hand_call",
        field: "seconds",
        target: Target::AtMost(1.1),
    },
    Comparison {
        id: "codegen_rust_vs_library_hand",
        what: "one call of the generated Rust controller (own driver) / the hand-written closed form of the bench (rust_controller_hand_call)",
        num: "codegen_rust_u_call",
        den: "rust_controller_hand_call",
        field: "seconds",
        target: Target::Info,
    },
    Comparison {
        id: "jit_compile_flexible_joint",
        what: "Cranelift compile time of the flexible joint's native programs (the controller's law u and LinearizedLoop's fused closed loop), seconds",
        num: "rust_jit_compile_fj_programs",
        den: "",
        field: "seconds",
        target: Target::AtMost(0.005),
    },
    Comparison {
        id: "jit_compile_largest_family_program",
        what: "Cranelift compile time of the largest program of the scaling family the bench derives (trig_chain n = 8, fused closed loop), seconds",
        num: "rust_jit_compile_family_trig_chain8",
        den: "",
        field: "seconds",
        target: Target::Info,
    },
    Comparison {
        id: "controller_call_derived_u_vs_hand",
        what: "one controller call u(x): u compiled as one program / hand-written Rust",
        num: "rust_controller_derived_u_call",
        den: "rust_controller_hand_call",
        field: "seconds",
        target: Target::Info,
    },
    Comparison {
        id: "closed_loop_derived_vs_hand_rtol1e-6",
        what: "the documented user path (LinearizedLoop::new, DormandPrince45::solve), 10 s, rtol 1e-6 / the same loop written by hand (both DP5)",
        num: "rust_dp5_derived_rtol1e-06",
        den: "rust_dp5_hand_rtol1e-06",
        field: "seconds",
        target: Target::AtMost(1.2),
    },
    Comparison {
        id: "closed_loop_derived_vs_hand_rtol1e-9",
        what: "the documented user path (LinearizedLoop::new, DormandPrince45::solve), 10 s, rtol 1e-9 / the same loop written by hand (both DP5)",
        num: "rust_dp5_derived_rtol1e-09",
        den: "rust_dp5_hand_rtol1e-09",
        field: "seconds",
        target: Target::AtMost(1.2),
    },
    Comparison {
        id: "closed_loop_composed_vs_derived_rtol1e-6",
        what: "10 s closed loop, rtol 1e-6: compiled plant + controller (LinearizedLoop before fusion) / LinearizedLoop",
        num: "rust_dp5_composed_rtol1e-06",
        den: "rust_dp5_derived_rtol1e-06",
        field: "seconds",
        target: Target::Info,
    },
    Comparison {
        id: "closed_loop_composed_vs_derived_rtol1e-9",
        what: "10 s closed loop, rtol 1e-9: compiled plant + controller (LinearizedLoop before fusion) / LinearizedLoop",
        num: "rust_dp5_composed_rtol1e-09",
        den: "rust_dp5_derived_rtol1e-09",
        field: "seconds",
        target: Target::Info,
    },
    Comparison {
        id: "lyapunov_jacobian_interp_vs_native",
        what: "one evaluation of F and its Jacobian (flexible joint, lyapunov's CompiledField program): interpreter / native (after JIT_AFTER_EVALUATIONS calls)",
        num: "rust_lyapunov_fj_interp_call",
        den: "rust_lyapunov_fj_native_call",
        field: "seconds",
        target: Target::Info,
    },
    Comparison {
        id: "sweep_1_vs_2_threads",
        what: "sweep of 10^4 closed loops: 1-thread time / 2-thread time",
        num: "rust_sweep_threads1",
        den: "rust_sweep_threads2",
        field: "seconds",
        target: Target::AtLeast(1.85),
    },
    Comparison {
        id: "sweep_cpu_1_vs_2_threads",
        what: "sweep of 10^4 closed loops: CPU seconds (seconds x cpu_per_wall) 1-thread / 2-thread",
        num: "rust_sweep_threads1",
        den: "rust_sweep_threads2",
        field: "cpu_seconds",
        target: Target::Info,
    },
    Comparison {
        id: "sweep_hand_1_vs_2_threads",
        what: "sweep of 10^4 hand-written closed loops: 1-thread time / 2-thread time (machine check)",
        num: "rust_sweep_hand_threads1",
        den: "rust_sweep_hand_threads2",
        field: "seconds",
        target: Target::Info,
    },
    Comparison {
        id: "dp5_vs_ode_solvers_rtol1e-6",
        what: "10 s closed loop (hand controller), rtol 1e-6: our DP5 / ode_solvers Dopri5",
        num: "rust_dp5_hand_rtol1e-06",
        den: "ode_solvers_dopri5_hand_rtol1e-06",
        field: "seconds",
        target: Target::AtMost(1.0),
    },
    Comparison {
        id: "dp5_vs_ode_solvers_rtol1e-9",
        what: "10 s closed loop (hand controller), rtol 1e-9: our DP5 / ode_solvers Dopri5",
        num: "rust_dp5_hand_rtol1e-09",
        den: "ode_solvers_dopri5_hand_rtol1e-09",
        field: "seconds",
        target: Target::AtMost(1.0),
    },
    Comparison {
        id: "dp5_vs_ode_solvers_per_rhs_rtol1e-9",
        what: "seconds per RHS evaluation, rtol 1e-9: our DP5 / ode_solvers Dopri5",
        num: "rust_dp5_hand_rtol1e-09",
        den: "ode_solvers_dopri5_hand_rtol1e-09",
        field: "seconds_per_rhs",
        target: Target::Info,
    },
];

/// A comparison evaluated over the rounds.
struct Row {
    c: &'static Comparison,
    /// Median over rounds of num.field / den.field, if both were measured.
    ratio: Option<f64>,
    /// Median over rounds of the same ratio taken between the fastest samples.
    ratio_min: Option<f64>,
    per_round: Vec<f64>,
    num_value: Option<f64>,
    den_value: Option<f64>,
    met: Option<bool>,
    missing: Vec<&'static str>,
}

fn field_of(tasks: &Tasks, task: &str, field: &str) -> Option<f64> {
    if task.is_empty() {
        return Some(1.0);
    }
    let t = tasks.get(task)?;
    match field {
        "seconds_per_rhs" => Some(t.get("seconds")?.as_f64()? / t.get("nfev")?.as_f64()?),
        "cpu_seconds" => Some(t.get("seconds")?.as_f64()? * t.get("cpu_per_wall")?.as_f64()?),
        f => t.get(f)?.as_f64(),
    }
}

/// As [`field_of`], with the fastest sample in place of the median for the time fields (the least
/// disturbed estimate on a busy machine).
fn field_of_min(tasks: &Tasks, task: &str, field: &str) -> Option<f64> {
    if task.is_empty() {
        return Some(1.0);
    }
    let t = tasks.get(task)?;
    let fastest = || match t.get("samples")? {
        Json::Arr(a) => a.iter().filter_map(Json::as_f64).reduce(f64::min),
        _ => None,
    };
    match field {
        "seconds" => fastest(),
        "seconds_per_rhs" => Some(fastest()? / t.get("nfev")?.as_f64()?),
        _ => field_of(tasks, task, field),
    }
}

fn median(v: &[f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    Some(if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    })
}

fn evaluate(c: &'static Comparison, rounds: &[Tasks]) -> Row {
    let mut per_round = Vec::new();
    let (mut nums, mut dens) = (Vec::new(), Vec::new());
    let mut missing = Vec::new();
    for t in rounds {
        match (field_of(t, c.num, c.field), field_of(t, c.den, c.field)) {
            (Some(n), Some(d)) if d > 0.0 => {
                per_round.push(n / d);
                nums.push(n);
                dens.push(d);
            }
            (n, d) => {
                if n.is_none() && !missing.contains(&c.num) {
                    missing.push(c.num);
                }
                if d.is_none() && !missing.contains(&c.den) {
                    missing.push(c.den);
                }
            }
        }
    }
    let ratio = median(&per_round);
    let mins: Vec<f64> = rounds
        .iter()
        .filter_map(
            |t| match (field_of_min(t, c.num, c.field), field_of_min(t, c.den, c.field)) {
                (Some(n), Some(d)) if d > 0.0 => Some(n / d),
                _ => None,
            },
        )
        .collect();
    let ratio_min = median(&mins);
    let met = ratio.and_then(|r| match c.target {
        Target::AtLeast(x) => Some(r >= x),
        Target::AtMost(x) => Some(r <= x),
        Target::Within(x) => Some((r - 1.0).abs() <= x),
        Target::Info => None,
    });
    Row {
        c,
        ratio,
        ratio_min,
        per_round,
        num_value: median(&nums),
        den_value: if c.den.is_empty() { None } else { median(&dens) },
        met,
        missing,
    }
}

fn target_text(t: Target) -> String {
    match t {
        Target::AtLeast(x) => format!(">= {x}"),
        Target::AtMost(x) => format!("<= {x}"),
        Target::Within(x) => format!("1 ± {x}"),
        Target::Info => "(info)".into(),
    }
}

/// The target of an absolute (seconds) row.
fn absolute_target_text(t: Target) -> String {
    match t {
        Target::AtLeast(x) => format!(">= {}", seconds_text(x)),
        Target::AtMost(x) => format!("<= {}", seconds_text(x)),
        Target::Within(x) => format!("1 ± {x}"),
        Target::Info => "(info)".into(),
    }
}

fn value_text(v: Option<f64>, field: &str) -> String {
    match v {
        None => "—".into(),
        Some(x) if matches!(field, "seconds" | "seconds_per_rhs" | "cpu_seconds") => seconds_text(x),
        Some(x) => format!("{x}"),
    }
}

fn seconds_text(s: f64) -> String {
    if s >= 1.0 {
        format!("{s:.3} s")
    } else if s >= 1e-3 {
        format!("{:.3} ms", s * 1e3)
    } else if s >= 1e-6 {
        format!("{:.3} µs", s * 1e6)
    } else {
        format!("{:.2} ns", s * 1e9)
    }
}

fn render_table(rows: &[&Row]) -> String {
    let mut lines = vec![[
        "comparison".to_string(),
        "numerator".to_string(),
        "denominator".to_string(),
        "ratio".to_string(),
        "ratio(min)".to_string(),
        "target".to_string(),
        "verdict".to_string(),
    ]];
    let ratio_text = |r: Option<f64>, absolute: bool| match r {
        Some(x) if absolute => seconds_text(x),
        Some(x) if x >= 100.0 => format!("{x:.0}x"),
        Some(x) => format!("{x:.3}x"),
        None => "—".into(),
    };
    for r in rows {
        let absolute = r.c.den.is_empty();
        let ratio = ratio_text(r.ratio, absolute);
        let verdict = match (r.met, r.ratio) {
            (_, None) => format!("not measured ({})", r.missing.join(", ")),
            (Some(true), _) => "met".into(),
            (Some(false), _) => "MISSED".into(),
            (None, _) => "".into(),
        };
        lines.push([
            r.c.id.to_string(),
            value_text(r.num_value, r.c.field),
            value_text(r.den_value, r.c.field),
            ratio,
            ratio_text(r.ratio_min, absolute),
            if absolute {
                absolute_target_text(r.c.target)
            } else {
                target_text(r.c.target)
            },
            verdict,
        ]);
    }
    let mut widths = [0usize; 7];
    for l in &lines {
        for (w, cell) in widths.iter_mut().zip(l) {
            *w = (*w).max(cell.chars().count());
        }
    }
    let mut s = String::new();
    for (i, l) in lines.iter().enumerate() {
        for (j, (cell, w)) in l.iter().zip(widths).enumerate() {
            let pad = w - cell.chars().count();
            if j == 0 || j == 6 {
                let _ = write!(s, "{cell}{}", " ".repeat(pad));
            } else {
                let _ = write!(s, "{}{cell}", " ".repeat(pad));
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
    s
}

fn load_average() -> Option<String> {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
}

fn cpu_model() -> Option<String> {
    let info = std::fs::read_to_string("/proc/cpuinfo").ok()?;
    info.lines()
        .find(|l| l.starts_with("model name"))
        .and_then(|l| l.split(':').nth(1))
        .map(|s| s.trim().to_string())
}

fn results_json(
    args: &[String],
    opts: &Options,
    rows: &[Row],
    rounds: &[Tasks],
    load_before: Option<&str>,
    load_after: Option<&str>,
) -> Json {
    let s = |x: &str| Json::Str(x.to_string());
    let opt_num = |x: Option<f64>| x.map_or(Json::Null, Json::Num);
    let unix = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let mut command = String::from("cargo xtask bench-compare");
    for a in args {
        command.push(' ');
        command.push_str(a);
    }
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
    let comparisons = rows
        .iter()
        .map(|r| {
            let (kind, bound) = match r.c.target {
                Target::AtLeast(x) => ("at_least", Json::Num(x)),
                Target::AtMost(x) => ("at_most", Json::Num(x)),
                Target::Within(x) => ("within", Json::Num(x)),
                Target::Info => ("info", Json::Null),
            };
            Json::Obj(vec![
                ("id".into(), s(r.c.id)),
                ("what".into(), s(r.c.what)),
                ("numerator_task".into(), s(r.c.num)),
                ("denominator_task".into(), s(r.c.den)),
                ("field".into(), s(r.c.field)),
                ("numerator".into(), opt_num(r.num_value)),
                ("denominator".into(), opt_num(r.den_value)),
                ("ratio".into(), opt_num(r.ratio)),
                (
                    "ratio_per_round".into(),
                    Json::Arr(r.per_round.iter().copied().map(Json::Num).collect()),
                ),
                (
                    "target".into(),
                    Json::Obj(vec![("kind".into(), s(kind)), ("bound".into(), bound)]),
                ),
                ("met".into(), r.met.map_or(Json::Null, Json::Bool)),
                (
                    "missing_tasks".into(),
                    Json::Arr(r.missing.iter().map(|m| s(m)).collect()),
                ),
            ])
        })
        .collect();
    let rounds_json = rounds
        .iter()
        .map(|t| Json::Obj(t.iter().map(|(k, v)| (k.clone(), v.clone())).collect()))
        .collect();
    Json::Obj(vec![
        ("schema".into(), s("brunovsky-bench-compare/1")),
        ("command".into(), Json::Str(command)),
        ("unix_time".into(), Json::Num(unix as f64)),
        ("quick".into(), Json::Bool(opts.quick)),
        ("rounds".into(), Json::Num(opts.rounds as f64)),
        ("machine".into(), machine),
        ("comparisons".into(), Json::Arr(comparisons)),
        ("tasks".into(), Json::Arr(rounds_json)),
    ])
}

/// A JSON value: just enough to read the scripts' JSON Lines and write `results.json`.
#[derive(Clone, Debug, PartialEq)]
enum Json {
    Null,
    Bool(bool),
    Num(f64),
    Str(String),
    Arr(Vec<Json>),
    /// Members in order of appearance.
    Obj(Vec<(String, Json)>),
}

impl Json {
    fn get(&self, key: &str) -> Option<&Json> {
        match self {
            Json::Obj(m) => m.iter().rev().find(|(k, _)| k == key).map(|(_, v)| v),
            _ => None,
        }
    }

    fn as_f64(&self) -> Option<f64> {
        match self {
            Json::Num(x) => Some(*x),
            _ => None,
        }
    }

    fn as_str(&self) -> Option<&str> {
        match self {
            Json::Str(s) => Some(s),
            _ => None,
        }
    }

    /// Parses one JSON text with serde_json, also accepting Python's `NaN`, `Infinity` and
    /// `-Infinity`; object members keep their order (a repeated key: [`Json::get`] finds the last).
    fn parse(text: &str) -> Result<Json> {
        use serde::de::DeserializeSeed as _;
        let text = with_nonfinite_markers(text);
        let mut de = serde_json::Deserializer::from_str(&text);
        let v = JsonSeed.deserialize(&mut de)?;
        de.end()?;
        Ok(v)
    }

    fn pretty(&self) -> String {
        let mut s = String::new();
        self.write(&mut s, 0);
        s.push('\n');
        s
    }

    fn write(&self, s: &mut String, indent: usize) {
        let pad = |s: &mut String, n: usize| s.push_str(&"  ".repeat(n));
        match self {
            Json::Null => s.push_str("null"),
            Json::Bool(b) => s.push_str(if *b { "true" } else { "false" }),
            // Non-finite numbers have no JSON spelling.
            Json::Num(x) if !x.is_finite() => s.push_str("null"),
            Json::Num(x) => {
                let _ = write!(s, "{x:?}");
            }
            Json::Str(t) => write_str(s, t),
            Json::Arr(a) if a.iter().all(|v| !matches!(v, Json::Arr(_) | Json::Obj(_))) => {
                s.push('[');
                for (i, v) in a.iter().enumerate() {
                    if i > 0 {
                        s.push_str(", ");
                    }
                    v.write(s, indent);
                }
                s.push(']');
            }
            Json::Arr(a) => {
                s.push_str("[\n");
                for (i, v) in a.iter().enumerate() {
                    pad(s, indent + 1);
                    v.write(s, indent + 1);
                    s.push_str(if i + 1 < a.len() { ",\n" } else { "\n" });
                }
                pad(s, indent);
                s.push(']');
            }
            Json::Obj(m) if m.is_empty() => s.push_str("{}"),
            Json::Obj(m) => {
                s.push_str("{\n");
                for (i, (k, v)) in m.iter().enumerate() {
                    pad(s, indent + 1);
                    write_str(s, k);
                    s.push_str(": ");
                    v.write(s, indent + 1);
                    s.push_str(if i + 1 < m.len() { ",\n" } else { "\n" });
                }
                pad(s, indent);
                s.push('}');
            }
        }
    }
}

fn write_str(s: &mut String, t: &str) {
    s.push('"');
    for c in t.chars() {
        match c {
            '"' => s.push_str("\\\""),
            '\\' => s.push_str("\\\\"),
            '\n' => s.push_str("\\n"),
            '\t' => s.push_str("\\t"),
            '\r' => s.push_str("\\r"),
            c if (c as u32) < 0x20 => {
                let _ = write!(s, "\\u{:04x}", c as u32);
            }
            c => s.push(c),
        }
    }
    s.push('"');
}

/// The spellings Python's `json.dumps` uses for non-finite floats (`allow_nan=True`, its default),
/// which are not JSON, and the marker strings [`with_nonfinite_markers`] replaces them with.
const NONFINITE: [(&str, &str, f64); 3] = [
    ("-Infinity", "\u{0}-Infinity", f64::NEG_INFINITY),
    ("Infinity", "\u{0}Infinity", f64::INFINITY),
    ("NaN", "\u{0}NaN", f64::NAN),
];

/// `text` with every `NaN`, `Infinity` and `-Infinity` outside a string literal replaced by a
/// JSON string holding its marker (a NUL character and the spelling), so that serde_json reads
/// it; [`JsonVisitor`] turns the marker back into the number. Text inside strings is unchanged.
fn with_nonfinite_markers(text: &str) -> std::borrow::Cow<'_, str> {
    if !NONFINITE.iter().any(|(lit, _, _)| text.contains(lit)) {
        return text.into();
    }
    let mut out = String::with_capacity(text.len() + 16);
    let (mut in_string, mut escaped) = (false, false);
    let mut i = 0;
    while let Some(c) = text[i..].chars().next() {
        if in_string {
            match (escaped, c) {
                (true, _) => escaped = false,
                (false, '\\') => escaped = true,
                (false, '"') => in_string = false,
                _ => {}
            }
        } else if c == '"' {
            in_string = true;
        } else if let Some((lit, marker, _)) = NONFINITE.iter().find(|(lit, _, _)| text[i..].starts_with(lit))
        {
            out.push('"');
            // The marker's NUL is written as the JSON escape `\u0000`.
            out.push_str("\\u0000");
            out.push_str(&marker[1..]);
            out.push('"');
            i += lit.len();
            continue;
        }
        out.push(c);
        i += c.len_utf8();
    }
    out.into()
}

/// Builds a [`Json`] from serde_json's parse, keeping object members in order of appearance
/// (serde_json's own `Value` sorts them) and reading the markers of [`with_nonfinite_markers`].
struct JsonVisitor;

impl<'de> serde::de::Visitor<'de> for JsonVisitor {
    type Value = Json;

    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_unit<E>(self) -> Result<Json, E> {
        Ok(Json::Null)
    }

    fn visit_bool<E>(self, b: bool) -> Result<Json, E> {
        Ok(Json::Bool(b))
    }

    fn visit_i64<E>(self, x: i64) -> Result<Json, E> {
        Ok(Json::Num(x as f64))
    }

    fn visit_u64<E>(self, x: u64) -> Result<Json, E> {
        Ok(Json::Num(x as f64))
    }

    fn visit_f64<E>(self, x: f64) -> Result<Json, E> {
        Ok(Json::Num(x))
    }

    fn visit_str<E>(self, t: &str) -> Result<Json, E> {
        Ok(match NONFINITE.iter().find(|(_, marker, _)| *marker == t) {
            Some((_, _, x)) => Json::Num(*x),
            None => Json::Str(t.to_string()),
        })
    }

    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Json, A::Error> {
        let mut a = Vec::new();
        while let Some(v) = seq.next_element_seed(JsonSeed)? {
            a.push(v);
        }
        Ok(Json::Arr(a))
    }

    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Json, A::Error> {
        let mut m = Vec::new();
        while let Some(k) = map.next_key::<String>()? {
            m.push((k, map.next_value_seed(JsonSeed)?));
        }
        Ok(Json::Obj(m))
    }
}

/// Deserializes one [`Json`] with [`JsonVisitor`].
struct JsonSeed;

impl<'de> serde::de::DeserializeSeed<'de> for JsonSeed {
    type Value = Json;

    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Json, D::Error> {
        d.deserialize_any(JsonVisitor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_round_trip() {
        let text =
            r#"{"task": "a\"b", "seconds": 1.5e-3, "v": [1, -2.0, true, null, {"k": "é"}], "nan": NaN}"#;
        let v = Json::parse(text).unwrap();
        assert_eq!(v.get("task").and_then(Json::as_str), Some("a\"b"));
        assert_eq!(v.get("seconds").and_then(Json::as_f64), Some(1.5e-3));
        let again = Json::parse(&v.pretty()).unwrap();
        // NaN is written as null, everything else survives.
        assert_eq!(again.get("v"), v.get("v"));
        assert_eq!(again.get("nan"), Some(&Json::Null));
        assert!(Json::parse("{\"a\": 1,}").is_err());
        assert!(Json::parse("[1 2]").is_err());
        assert!(Json::parse("{} x").is_err());
    }

    #[test]
    fn json_reads_python_nonfinite_floats_and_keeps_member_order() {
        let v = Json::parse(
            r#"{"z": -Infinity, "a": [Infinity, NaN], "s": "NaN -Infinity \"NaN\"", "m": "\u0000x"}"#,
        )
        .unwrap();
        let Json::Obj(m) = &v else {
            panic!("an object: {v:?}")
        };
        let keys: Vec<&str> = m.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(keys, ["z", "a", "s", "m"]);
        assert_eq!(v.get("z").and_then(Json::as_f64), Some(f64::NEG_INFINITY));
        let Some(Json::Arr(a)) = v.get("a") else {
            panic!("an array")
        };
        assert_eq!(a[0], Json::Num(f64::INFINITY));
        assert!(a[1].as_f64().is_some_and(f64::is_nan));
        // Inside strings the spellings stay text.
        assert_eq!(v.get("s").and_then(Json::as_str), Some("NaN -Infinity \"NaN\""));
        assert_eq!(v.get("m").and_then(Json::as_str), Some("\u{0}x"));
        // Numbers are read exactly (shortest round-trip spellings, as Python prints them).
        for t in [
            "0.0012345678901234567",
            "97.186514",
            "1e-300",
            "12345678901234567890",
        ] {
            assert_eq!(
                Json::parse(t).unwrap().as_f64(),
                Some(t.parse::<f64>().unwrap()),
                "{t}"
            );
        }
    }

    #[test]
    fn ratios_take_the_median_over_rounds_and_judge_the_target() {
        let round = |num: f64, den: f64| {
            let mut t = Tasks::new();
            t.insert("n".into(), Json::Obj(vec![("seconds".into(), Json::Num(num))]));
            t.insert("d".into(), Json::Obj(vec![("seconds".into(), Json::Num(den))]));
            t
        };
        static C: Comparison = Comparison {
            id: "x",
            what: "x",
            num: "n",
            den: "d",
            field: "seconds",
            target: Target::AtLeast(2.0),
        };
        let r = evaluate(&C, &[round(3.0, 1.0), round(1.0, 1.0), round(10.0, 1.0)]);
        assert_eq!(r.ratio, Some(3.0));
        assert_eq!(r.met, Some(true));
        let r = evaluate(&C, &[round(1.0, 1.0)]);
        assert_eq!(r.met, Some(false));
        // The fastest-sample ratio reads "samples".
        let mut t = Tasks::new();
        let samples = |v: &[f64]| Json::Arr(v.iter().copied().map(Json::Num).collect());
        t.insert(
            "n".into(),
            Json::Obj(vec![
                ("seconds".into(), Json::Num(4.0)),
                ("samples".into(), samples(&[4.0, 3.0])),
            ]),
        );
        t.insert(
            "d".into(),
            Json::Obj(vec![
                ("seconds".into(), Json::Num(2.0)),
                ("samples".into(), samples(&[2.0, 1.0])),
            ]),
        );
        let r = evaluate(&C, &[t]);
        assert_eq!((r.ratio, r.ratio_min), (Some(2.0), Some(3.0)));
        let r = evaluate(&C, &[Tasks::new()]);
        assert_eq!(r.ratio, None);
        assert_eq!(r.missing, vec!["n", "d"]);
    }
}
