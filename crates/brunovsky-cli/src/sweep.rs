//! `brunovsky sweep`: RMRC convergence over a grid of initial configurations
//! and targets, in parallel (rayon), sharded for cluster schedulers, with a
//! progress bar on stderr.
//!
//! Beyond one machine: `--shard auto` takes the shard from the scheduler's
//! array variables ([`brunovsky_control::scheduler_shard`]); `-o FILE`
//! writes the table atomically behind a header naming the sweep (a hash of
//! everything that determines its rows), the shard and the count; `sweep merge`
//! joins the shards of one sweep into the file the unsharded `-o` run writes.

use std::path::Path;

use brunovsky_control::{
    Shard, ShardMode, ShardTable, SweepDefinition, TableFormat, configuration_grid, linspace, merge_shards,
    point_seed, rmrc_grid, rmrc_sweep, scheduler_shard, write_atomic,
};
use brunovsky_plants::TwoLinkArm;
use nalgebra::Vector2;
use serde_json::json;

use crate::args;
use crate::error::{CliError, Result};
use crate::rmrc::{MethodArg, SolverOpts, method};
use crate::util::Format;
use crate::with_solver;

/// The most runs one sweep (or one shard of it) may ask for.
pub const MAX_SWEEP_RUNS: usize = 1_000_000;

fn check_runs(runs: usize) -> Result<()> {
    if runs > MAX_SWEEP_RUNS {
        return Err(CliError::arg(
            "--shard",
            format!(
                "the sweep has {runs} runs; at most {MAX_SWEEP_RUNS} per job: split it with --shard k/n or coarsen the grid"
            ),
        ));
    }
    Ok(())
}

/// A grid axis `lo..hi:n` (n equally spaced values, ends included).
pub fn axis(arg: &str, text: &str) -> Result<Vec<f64>> {
    let (range, n) = text
        .rsplit_once(':')
        .ok_or_else(|| CliError::arg(arg, format!("`{text}`: expected `lo..hi:n`, e.g. `-pi..pi:9`")))?;
    let (lo, hi) = range
        .split_once("..")
        .ok_or_else(|| CliError::arg(arg, format!("`{text}`: expected `lo..hi:n`, e.g. `-pi..pi:9`")))?;
    let n: usize = n
        .trim()
        .parse()
        .map_err(|_| CliError::arg(arg, format!("`{n}` is not a count; expected a whole number >= 1")))?;
    if n == 0 || n > MAX_SWEEP_RUNS {
        return Err(CliError::arg(
            arg,
            format!("{n} points: expected 1 to {MAX_SWEEP_RUNS}"),
        ));
    }
    let (lo, hi) = (args::number(arg, lo)?, args::number(arg, hi)?);
    if lo > hi {
        return Err(CliError::arg(
            arg,
            format!("`{text}`: lower end {lo} exceeds upper end {hi}"),
        ));
    }
    Ok(linspace(lo, hi, n))
}

/// `k/n`: run the `k`-th of `n` shards (0-based, strided); `auto`: the shard
/// from the scheduler's variables, `shards` giving the count where the
/// scheduler does not (`--shards`, only with `auto`).
pub fn shard(text: Option<&str>, shards: Option<usize>) -> Result<Shard> {
    if text.map(str::trim) == Some("auto") {
        return scheduler_shard(|k| std::env::var(k).ok(), shards)
            .map(|(s, _)| s)
            .map_err(|e| CliError::arg("--shard auto", e.to_string()));
    }
    if let Some(n) = shards {
        return Err(CliError::arg(
            "--shards",
            format!("--shards {n} is only for --shard auto (`--shard k/n` says the count itself)"),
        ));
    }
    let Some(text) = text else {
        return Ok(Shard::new(0, 1, ShardMode::Strided)?);
    };
    let (k, n) = text.split_once('/').ok_or_else(|| {
        CliError::arg(
            "--shard",
            format!("`{text}`: expected `k/n`, e.g. `0/4`, or `auto`"),
        )
    })?;
    let parse = |s: &str| {
        s.trim().parse::<usize>().map_err(|_| {
            CliError::arg(
                "--shard",
                format!("`{text}`: expected whole numbers `k/n` with k < n, or `auto`"),
            )
        })
    };
    let (k, n) = (parse(k)?, parse(n)?);
    if n == 0 || k >= n {
        return Err(CliError::arg("--shard", format!("`{text}`: expected 0 <= k < n")));
    }
    Ok(Shard::new(k, n, ShardMode::Strided)?)
}

/// Options of `sweep rmrc`.
pub struct SweepOpts<'a> {
    /// Methods.
    pub methods: &'a [MethodArg],
    /// `q1` axis.
    pub q1: &'a str,
    /// `q2` axis.
    pub q2: &'a str,
    /// Targets `x,y;x,y`.
    pub targets: &'a str,
    /// Gain.
    pub lambda: f64,
    /// DLS damping.
    pub mu: f64,
    /// SVD threshold.
    pub sigma_min: f64,
    /// Output times.
    pub tspan: &'a str,
    /// Convergence tolerance on `|r_d - r|`.
    pub tol: f64,
    /// Random configurations instead of the grid (0 = the grid).
    pub samples: usize,
    /// Seed of the random configurations.
    pub seed: u64,
    /// Threads (0 = all cores).
    pub threads: usize,
    /// Shard `k/n` or `auto`.
    pub shard: Option<&'a str>,
    /// The shard count for `auto`.
    pub shards: Option<usize>,
    /// Write the table to this file (with a shard header) instead of stdout.
    pub out: Option<&'a str>,
    /// Integrator.
    pub solver: SolverOpts,
    /// csv or json (lines).
    pub format: Format,
    /// Show a progress bar.
    pub progress: bool,
}

/// Runs the sweep and renders the rows.
pub fn run(o: &SweepOpts<'_>) -> Result<String> {
    let q1 = axis("--q1", o.q1)?;
    let q2 = axis("--q2", o.q2)?;
    let targets: Vec<Vector2<f64>> = o
        .targets
        .split(';')
        .map(|t| args::vector_n("--targets", t, 2).map(|v| Vector2::new(v[0], v[1])))
        .collect::<Result<_>>()?;
    let ts = args::tspan("--tspan", o.tspan)?;
    if !(o.tol.is_finite() && o.tol > 0.0) {
        return Err(CliError::arg(
            "--tol",
            format!("{} is invalid: expected a finite number > 0", o.tol),
        ));
    }
    let methods: Vec<_> = o.methods.iter().map(|m| method(*m, o.mu, o.sigma_min)).collect();
    let shard = shard(o.shard, o.shards)?;
    let configurations = if o.samples == 0 {
        q1.len() as u128 * q2.len() as u128
    } else {
        o.samples as u128
    };
    // counted before the grid is built, so that a huge product is refused, not allocated
    let runs =
        (methods.len() as u128 * configurations * targets.len() as u128).div_ceil(shard.count() as u128);
    check_runs(usize::try_from(runs).unwrap_or(usize::MAX))?;
    let q0s = if o.samples == 0 {
        configuration_grid(&q1, &q2)
    } else {
        // sample j from its own seed: the same configuration in any shard
        let (a, b) = (q1[0], q1[q1.len() - 1]);
        let (c, d) = (q2[0], q2[q2.len() - 1]);
        (0..o.samples)
            .map(|j| {
                let mut g = brunovsky_sym::zero::SplitMix64::new(point_seed(o.seed, j));
                let x = g.uniform(a, b);
                Vector2::new(x, g.uniform(c, d))
            })
            .collect()
    };
    let points = rmrc_grid(&methods, &[o.lambda], &q0s, &targets);
    let arm = TwoLinkArm::default();
    let total = shard.indices(points.len()).len();
    let bar = progress_bar(o.progress, total);
    let tick = |_done: usize, _total: usize| bar.inc(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(o.threads)
        .build()
        .map_err(|e| CliError::arg("--threads", format!("cannot start {} threads: {e}", o.threads)))?;
    let rows = with_solver!(o.solver, |s| pool.install(|| rmrc_sweep(
        &arm,
        &points,
        &ts,
        &s,
        o.tol,
        shard,
        Some(&tick)
    )));
    bar.finish_and_clear();
    let body = match o.format {
        Format::Json => {
            let mut s = String::new();
            for r in &rows {
                let m = &r.metrics;
                let v = json!({
                    "index": r.index,
                    "method": r.point.method.label(),
                    "lambda": r.point.lambda,
                    "q0": [r.point.q0[0], r.point.q0[1]],
                    "target": [r.point.rd[0], r.point.rd[1]],
                    "converged": m.converged,
                    "final_error": finite_or_null(m.final_error),
                    "settling_time": m.settling_time,
                    "peak_u": finite_or_null(m.peak_u),
                    "min_sigma": finite_or_null(m.min_sigma),
                    "failure": m.failure,
                });
                s.push_str(&v.to_string());
                s.push('\n');
            }
            s
        }
        _ => brunovsky_control::rmrc_csv(&rows),
    };
    let labels: Vec<String> = methods.iter().map(|m| m.label()).collect();
    let flat_targets: Vec<f64> = targets.iter().flat_map(|t| [t[0], t[1]]).collect();
    let definition = SweepDefinition::new("rmrc")
        .str("version", env!("CARGO_PKG_VERSION"))
        .str("methods", &labels.join("\n"))
        .f64s("lambda", &[o.lambda])
        .f64s("q1", &q1)
        .f64s("q2", &q2)
        .u64("samples", o.samples as u64)
        .u64("seed", if o.samples == 0 { 0 } else { o.seed })
        .f64s("targets", &flat_targets)
        .f64s("tspan", &ts)
        .f64s("tol", &[o.tol])
        .str("solver", &format!("{:?}", o.solver))
        .finish();
    emit("rmrc", definition, shard, points.len(), o.format, body, o.out)
}

/// The table on stdout, or (with `-o FILE`) in FILE behind its shard header,
/// written atomically (then nothing on stdout).
fn emit(
    kind: &str,
    definition: u64,
    shard: Shard,
    points: usize,
    format: Format,
    body: String,
    out: Option<&str>,
) -> Result<String> {
    let Some(out) = out else { return Ok(body) };
    let format = match format {
        Format::Json => TableFormat::JsonLines,
        _ => TableFormat::Csv,
    };
    let definition = SweepDefinition::new(kind)
        .u64("definition", definition)
        .str("format", if format == TableFormat::Csv { "csv" } else { "json" })
        .finish();
    let table = ShardTable::from_body(out, kind, definition, shard, points, format, &body)?;
    write_atomic(Path::new(out), table.render().as_bytes()).map_err(|e| CliError::File {
        path: out.into(),
        message: format!("cannot write the shard file: {e}"),
    })?;
    Ok(String::new())
}

/// `sweep merge FILES... -o OUT`: reads the shard files, checks they are all
/// shards of one sweep, each once, and writes (atomically) the table the
/// unsharded `-o` run writes; nothing on stdout.
pub fn merge(files: &[String], out: &str) -> Result<String> {
    let tables = files
        .iter()
        .map(|f| {
            let text = std::fs::read_to_string(f).map_err(|e| CliError::File {
                path: f.clone(),
                message: format!("cannot read the shard file: {e}"),
            })?;
            Ok((f.clone(), ShardTable::parse(f, &text)?))
        })
        .collect::<Result<Vec<_>>>()?;
    let merged = merge_shards(&tables)?;
    write_atomic(Path::new(out), merged.render().as_bytes()).map_err(|e| CliError::File {
        path: out.into(),
        message: format!("cannot write the merged file: {e}"),
    })?;
    Ok(String::new())
}

fn finite_or_null(v: f64) -> serde_json::Value {
    if v.is_finite() {
        json!(v)
    } else {
        serde_json::Value::Null
    }
}

/// Options of `sweep poles`.
pub struct PoleSweepOpts<'a> {
    /// The system file.
    pub system: &'a str,
    /// The linearizing output.
    pub output: Option<&'a str>,
    /// Initial state.
    pub x0: &'a str,
    /// Base poles.
    pub poles: &'a str,
    /// Scales of the base poles `lo..hi:n`.
    pub scale: &'a str,
    /// End time.
    pub t_end: f64,
    /// Settling band on the output `|y(t)| = |T_1(x(t))|` relative to `|y(0)|`.
    pub band: f64,
    /// Threads.
    pub threads: usize,
    /// Shard `k/n` or `auto`.
    pub shard: Option<&'a str>,
    /// The shard count for `auto`.
    pub shards: Option<usize>,
    /// Write the table to this file (with a shard header) instead of stdout.
    pub out: Option<&'a str>,
    /// Integrator.
    pub solver: SolverOpts,
    /// csv or json lines.
    pub format: Format,
    /// Progress bar.
    pub progress: bool,
}

/// One run of a pole sweep.
struct PoleRow {
    scale: f64,
    poles: Vec<brunovsky_control::Complex64>,
    converged: bool,
    settling_time: Option<f64>,
    peak_u: f64,
    final_norm: f64,
    failure: Option<String>,
}

/// A pole sweep's rows, its shard, its point count and its definition.
type PoleSweep = (Vec<(usize, PoleRow)>, Shard, usize, SweepDefinition);

/// The pole sweep of `sys` (any number of states `n`, on the run-time path of
/// brunovsky-ode and brunovsky-control).
fn pole_sweep(
    o: &PoleSweepOpts<'_>,
    sys: &brunovsky_lie::ControlAffine,
    h: &brunovsky_sym::Expr,
) -> Result<PoleSweep> {
    use brunovsky_control::{DynLinearizedLoop, DynLinearizingController};
    use brunovsky_ode::Integrator;
    let n = sys.n();
    let x0 = nalgebra::DVector::from_vec(args::vector_n("--x0", o.x0, n)?);
    // real or complex-conjugate poles, as `simulate` takes them
    let base = crate::simulate::poles("--poles", o.poles)?;
    if base.len() != n {
        return Err(CliError::arg(
            "--poles",
            format!("expected {n} poles (one per state), got {}", base.len()),
        ));
    }
    brunovsky_control::check_conjugate_symmetry(&base)
        .map_err(|e| CliError::arg("--poles", e.to_string()))?;
    if let Some(w) = crate::simulate::unstable_poles_warning(&base) {
        eprintln!("brunovsky: warning: {w}");
    }
    if !(o.t_end.is_finite() && o.t_end > 0.0) {
        return Err(CliError::arg(
            "--t-end",
            format!("{} is invalid: expected a finite time > 0", o.t_end),
        ));
    }
    if !(o.band.is_finite() && o.band > 0.0 && o.band < 1.0) {
        return Err(CliError::arg(
            "--band",
            format!("{} is invalid: expected 0 < band < 1", o.band),
        ));
    }
    let scales = axis("--scale", o.scale)?;
    if let Some(s) = scales.iter().find(|s| **s <= 0.0) {
        return Err(CliError::arg(
            "--scale",
            format!("scale {s} is invalid: expected scales > 0"),
        ));
    }
    // derive once; each run only changes the gains
    let lin = brunovsky_lie::FeedbackLinearization::new(sys, h)?;
    let times = brunovsky_ode::decimal_linspace(0.0, o.t_end, 2001);
    let shard = shard(o.shard, o.shards)?;
    let total = shard.indices(scales.len()).len();
    let bar = progress_bar(o.progress, total);
    let tick = |_: usize, _: usize| bar.inc(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(o.threads)
        .build()
        .map_err(|e| CliError::arg("--threads", format!("cannot start {} threads: {e}", o.threads)))?;
    let rows = with_solver!(o.solver, |s| pool.install(|| {
        brunovsky_control::par_sweep(&scales, shard, Some(&tick), |_, &scale| {
            let poles: Vec<_> = base.iter().map(|p| p * scale).collect();
            let run = || -> std::result::Result<(Option<f64>, f64, f64), String> {
                let k = brunovsky_control::chain_gains(&poles).map_err(|e| e.to_string())?;
                let ctrl = DynLinearizingController::new(&lin, k.as_slice()).map_err(|e| e.to_string())?;
                let mut lp = DynLinearizedLoop::new(sys, &ctrl, None).map_err(|e| e.to_string())?;
                let sol = s.solve_at_dyn(&mut lp, &times, &x0).map_err(|e| e.to_string())?;
                // 2 % settling of the output y = T_1(x) (of |T(x)|_inf when y(0) = 0)
                let by_output = ctrl.transform(x0.as_slice())[0] != 0.0;
                let mut z = nalgebra::DVector::zeros(n);
                let mut size = |x: &nalgebra::DVector<f64>| {
                    ctrl.transform_into(x.as_slice(), z.as_mut_slice());
                    if by_output { z[0].abs() } else { z.amax() }
                };
                let z0 = size(&x0).max(f64::MIN_POSITIVE);
                let err: Vec<f64> = sol.y.iter().map(&mut size).collect();
                let peak_u = sol
                    .t
                    .iter()
                    .zip(&sol.y)
                    .fold(0.0f64, |m, (t, x)| m.max(lp.control(*t, x.as_slice()).abs()));
                let settle = brunovsky_control::settling_time(&sol.t, &err, o.band * z0);
                Ok((settle, peak_u, *err.last().unwrap_or(&f64::NAN)))
            };
            match run() {
                Ok((settling_time, peak_u, final_norm)) => PoleRow {
                    scale,
                    poles: poles.clone(),
                    converged: settling_time.is_some(),
                    settling_time,
                    peak_u,
                    final_norm,
                    failure: None,
                },
                Err(e) => PoleRow {
                    scale,
                    poles: poles.clone(),
                    converged: false,
                    settling_time: None,
                    peak_u: f64::NAN,
                    final_norm: f64::NAN,
                    failure: Some(e),
                },
            }
        })
    }));
    bar.finish_and_clear();
    // real poles hash as before; complex ones as (re, im) pairs
    let flat_poles: Vec<f64> = if base.iter().all(|p| p.im == 0.0) {
        base.iter().map(|p| p.re).collect()
    } else {
        base.iter().flat_map(|p| [p.re, p.im]).collect()
    };
    let definition = SweepDefinition::new("poles")
        .f64s("x0", x0.as_slice())
        .f64s("poles", &flat_poles)
        .f64s("scales", &scales)
        .f64s("t_end", &[o.t_end])
        .f64s("band", &[o.band]);
    Ok((rows, shard, scales.len(), definition))
}

fn progress_bar(show: bool, total: usize) -> indicatif::ProgressBar {
    let bar = if show {
        indicatif::ProgressBar::new(total as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{spinner} {pos}/{len} runs [{elapsed_precise}] {wide_bar}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

/// Runs a gain (pole-scale) sweep of the feedback-linearized loop.
pub fn run_poles(o: &PoleSweepOpts<'_>) -> Result<String> {
    let sys = crate::util::load(o.system)?;
    if sys.m() != 1 {
        return Err(CliError::Analysis(format!(
            "`{}` has {} inputs; the pole sweep needs one",
            sys.name(),
            sys.m()
        )));
    }
    crate::util::require_numbers(&sys, "simulation")?;
    let h = crate::simulate::choose_output(&sys, o.output)?;
    let (rows, shard, points, definition) = pole_sweep(o, &sys, &h)?;
    let body = match o.format {
        Format::Json => rows
            .iter()
            .map(|(i, r)| {
                json!({
                    "index": i, "scale": r.scale, "poles": crate::simulate::poles_json(&r.poles), "converged": r.converged,
                    "settling_time": r.settling_time, "peak_u": finite_or_null(r.peak_u),
                    "final_abs_T": finite_or_null(r.final_norm), "failure": r.failure,
                })
                .to_string()
                    + "\n"
            })
            .collect(),
        _ => {
            let mut s =
                String::from("index,scale,poles,converged,settling_time,peak_u,final_abs_T,failure\n");
            for (i, r) in &rows {
                let poles: Vec<String> = r.poles.iter().map(crate::simulate::pole_text).collect();
                s.push_str(&format!(
                    "{i},{},\"{}\",{},{},{:e},{:e},{}\n",
                    r.scale,
                    poles.join(" "),
                    r.converged,
                    r.settling_time.map(|t| t.to_string()).unwrap_or_default(),
                    r.peak_u,
                    r.final_norm,
                    r.failure
                        .as_deref()
                        .map(|m| format!("\"{}\"", m.replace('"', "'")))
                        .unwrap_or_default()
                ));
            }
            s
        }
    };
    let file = std::fs::read(o.system).map_err(|e| CliError::File {
        path: o.system.into(),
        message: format!("cannot read: {e}"),
    })?;
    let definition = definition
        .str("version", env!("CARGO_PKG_VERSION"))
        .bytes("system", &file)
        .str("output", &h.to_text())
        .str("solver", &format!("{:?}", o.solver))
        .finish();
    emit("poles", definition, shard, points, o.format, body, o.out)
}
