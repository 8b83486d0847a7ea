//! `cargo xtask bench-compare --robots [--quick] [--rounds N] [--skip-cpp] [--skip-python] [--out FILE]`
//!
//! With `--rounds N` (default 3) the Rust and C++ timings alternate N times and each kernel keeps
//! its best time over the rounds (these machines are noisy: two cores, other builds running; the
//! best time is the one least disturbed).
//!
//! Our compiled rigid-body kernels beside Pinocchio's on the same models and the same 64 seeded
//! states: the Puma 560 and the Panda of `robots/*.toml` (given to Pinocchio as the URDF that
//! `Robot::to_urdf` writes, armature set) and the shipped `robots/ur5.urdf` and
//! `robots/panda.urdf`. Kernels: inverse dynamics (`rnea`), M (`crba`), C
//! (`computeCoriolisMatrix`), G (`computeGeneralizedGravity`), M + C + G and forward dynamics
//! (`aba`).
//!
//! 1. `cargo build --release -p brunovsky-robot --example bench_robots`, which times ours (from
//!    Rust: best of 7 rounds of ~20 ms loops over the states) and writes the models and states
//!    to `target/bench-compare/robots/`.
//! 2. Pinocchio from Python: `benches/compare/setup.sh` installs `pin` into
//!    `benches/compare/.venv` (as it does SciPy), and `pin_reference.py` times the same loops
//!    from Python, so each call includes the binding's overhead (printed beside: the cost of a
//!    Python call that does nothing).
//! 3. Pinocchio from C++ (unless `--skip-cpp`): `benches/compare/pin_bench.cpp` compiled with
//!    `-O3 -march=native` against the wheel's headers and `libpinocchio_default.so` (under its
//!    `cmeel.prefix`) and Debian's `libeigen3-dev`, timed the same way, on the model built from
//!    the same chain (`<robot>.model`; the wheel has no urdfdom headers for the C++ URDF
//!    parser). This is the comparison the targets are about; the build takes a few minutes
//!    once and is cached.
//!
//! Prints the table of ratios ours / Pinocchio against the targets (inverse dynamics <= 0.5,
//! M + C + G <= 1, forward dynamics <= 1; the others reported) and writes every measurement to
//! `target/bench-compare/robots.json` (or `--out FILE`).

use anyhow::{Context, Result, anyhow, bail};
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use super::{bootstrap_python, cpu_model, load_average};

const USAGE: &str = "usage: cargo xtask bench-compare --robots [--quick] [--rounds N] [--skip-cpp] [--skip-python] [--out FILE]";

const ROBOTS: [&str; 4] = ["puma560.toml", "panda.toml", "ur5.urdf", "panda.urdf"];

/// Kernel, what it is, target ratio (None: reported only).
const KERNELS: [(&str, &str, Option<f64>); 6] = [
    ("id", "inverse dynamics (rnea)", Some(0.5)),
    ("m", "M (crba)", None),
    ("c", "C (computeCoriolisMatrix)", None),
    ("g", "G (computeGeneralizedGravity)", None),
    ("mcg", "M + C + G", Some(1.0)),
    ("fd", "forward dynamics (aba)", Some(1.0)),
];

struct Options {
    quick: bool,
    rounds: usize,
    skip_cpp: bool,
    skip_python: bool,
    out: Option<PathBuf>,
}

fn parse_args(args: &[String]) -> Result<Options> {
    let mut o = Options {
        quick: false,
        rounds: 3,
        skip_cpp: false,
        skip_python: false,
        out: None,
    };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--robots" => {}
            "--quick" => o.quick = true,
            "--rounds" => {
                let v = it
                    .next()
                    .ok_or_else(|| anyhow!("--rounds needs a positive integer"))?;
                o.rounds = v
                    .parse()
                    .ok()
                    .filter(|&n: &usize| n > 0)
                    .ok_or_else(|| anyhow!("--rounds {v}: expected a positive integer"))?;
            }
            "--skip-cpp" => o.skip_cpp = true,
            "--skip-python" => o.skip_python = true,
            "--out" => {
                o.out = Some(PathBuf::from(
                    it.next().ok_or_else(|| anyhow!("--out needs a file path"))?,
                ))
            }
            other => bail!("unknown argument `{other}`; {USAGE}"),
        }
    }
    Ok(o)
}

/// (robot, kernel) -> seconds per call.
type Times = BTreeMap<(String, String), f64>;

fn json_lines(cmd: &mut Command) -> Result<Vec<Value>> {
    let shown = format!("{cmd:?}");
    eprintln!("bench-compare: {shown}");
    let out = cmd
        .stderr(Stdio::inherit())
        .output()
        .with_context(|| format!("running {shown}"))?;
    if !out.status.success() {
        bail!("{shown} failed ({})", out.status);
    }
    let text = String::from_utf8(out.stdout)?;
    text.lines()
        .filter(|l| l.trim_start().starts_with('{'))
        .map(|l| serde_json::from_str(l).with_context(|| format!("{shown}: {l}")))
        .collect()
}

/// Keeps the smaller time of each (robot, kernel).
fn keep_best(best: &mut Times, new: Times) {
    for (k, v) in new {
        let e = best.entry(k).or_insert(f64::INFINITY);
        *e = e.min(v);
    }
}

fn times_of(rows: &[Value]) -> Times {
    rows.iter()
        .filter_map(|r| {
            Some((
                (
                    r["robot"].as_str()?.to_string(),
                    r["kernel"].as_str()?.to_string(),
                ),
                r["seconds"].as_f64()?,
            ))
        })
        .collect()
}

/// The wheel's `cmeel.prefix` (headers and libraries) of `python`'s environment.
fn cmeel_prefix(python: &Path) -> Result<PathBuf> {
    let out = Command::new(python)
        .args(["-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"])
        .output()
        .context("asking python for its site-packages")?;
    let p = PathBuf::from(String::from_utf8(out.stdout)?.trim()).join("cmeel.prefix");
    if !p.join("include/pinocchio").is_dir() {
        bail!("{}: no Pinocchio headers (is `pin` installed?)", p.display());
    }
    Ok(p)
}

/// Builds `pin_bench` (cached: rebuilt when the source is newer than the binary).
fn build_cpp(root: &Path, prefix: &Path) -> Result<PathBuf> {
    let src = root.join("benches/compare/pin_bench.cpp");
    let exe = root.join("target/bench-compare/pin_bench");
    let fresh = match (std::fs::metadata(&src), std::fs::metadata(&exe)) {
        (Ok(s), Ok(e)) => e.modified()? >= s.modified()?,
        _ => false,
    };
    if fresh {
        return Ok(exe);
    }
    let eigen = Path::new("/usr/include/eigen3");
    if !eigen.is_dir() {
        bail!(
            "no {} (install Debian's libeigen3-dev: apt-get install libeigen3-dev)",
            eigen.display()
        );
    }
    let lib = prefix.join("lib");
    eprintln!(
        "bench-compare: compiling benches/compare/pin_bench.cpp against Pinocchio's headers (-O3, a few minutes)…"
    );
    let status = Command::new("g++")
        .args(["-O3", "-march=native", "-DNDEBUG", "-std=c++17"])
        .args([
            "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
            "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
            "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
            "-DBOOST_FUSION_INVOKE_MAX_ARITY=12",
        ])
        .arg(format!("-I{}", prefix.join("include").display()))
        .arg(format!("-I{}", eigen.display()))
        .arg(&src)
        .arg("-o")
        .arg(&exe)
        .arg(format!("-L{}", lib.display()))
        .arg(format!("-Wl,-rpath,{}", lib.display()))
        .arg("-lpinocchio_default")
        .status()
        .context("running g++")?;
    if !status.success() {
        bail!("g++ pin_bench.cpp failed ({status})");
    }
    Ok(exe)
}

/// Entry point of `--robots`.
pub fn run(root: &Path, args: &[String]) -> Result<()> {
    let opts = parse_args(args)?;
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let dir = root.join("target/bench-compare/robots");
    std::fs::create_dir_all(&dir)?;
    eprintln!("bench-compare: building the Rust side (release)…");
    let status = Command::new(&cargo)
        .current_dir(root)
        .args([
            "build",
            "--release",
            "-p",
            "brunovsky-robot",
            "--example",
            "bench_robots",
        ])
        .status()
        .context("running cargo build")?;
    if !status.success() {
        bail!("cargo build --release --example bench_robots failed ({status})");
    }
    let target = std::env::var_os("CARGO_TARGET_DIR").map_or(root.join("target"), PathBuf::from);
    let run_ours = || -> Result<Vec<Value>> {
        let mut cmd = Command::new(target.join("release/examples/bench_robots"));
        cmd.arg(&dir);
        if opts.quick {
            cmd.arg("--quick");
        }
        json_lines(&mut cmd)
    };
    let ours_rows = run_ours()?;
    let mut ours = times_of(&ours_rows);

    let python = if opts.skip_python && opts.skip_cpp {
        None
    } else {
        Some(bootstrap_python(&root.join("benches/compare"))?)
    };
    let (mut py_times, mut py_call, mut pin_version) = (Times::new(), BTreeMap::new(), Value::Null);
    if let (Some(py), false) = (&python, opts.skip_python) {
        let mut req: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("request.json"))?)?;
        if opts.quick {
            req["rounds"] = json!(3);
            req["reps"] = json!(20);
        }
        let req_path = dir.join("request-timing.json");
        std::fs::write(&req_path, req.to_string())?;
        let rows = json_lines(
            Command::new(py)
                .arg(root.join("benches/compare/pin_reference.py"))
                .arg(&req_path),
        )?;
        let reply = rows
            .first()
            .ok_or_else(|| anyhow!("pin_reference.py printed nothing"))?;
        pin_version = reply["pinocchio"].clone();
        for m in reply["models"].as_array().into_iter().flatten() {
            let name = m["name"].as_str().unwrap_or_default().to_string();
            for (k, v) in m["seconds"].as_object().into_iter().flatten() {
                if k == "python_call" {
                    py_call.insert(name.clone(), v.as_f64().unwrap_or(f64::NAN));
                } else {
                    py_times.insert((name.clone(), k.clone()), v.as_f64().unwrap_or(f64::NAN));
                }
            }
        }
    }
    let mut cpp_times = Times::new();
    let mut cpp_note = String::new();
    let cpp_exe = match (&python, opts.skip_cpp) {
        (Some(py), false) => match cmeel_prefix(py).and_then(|p| build_cpp(root, &p)) {
            Ok(exe) => Some(exe),
            Err(e) => {
                cpp_note = format!("C++ comparison not run: {e:#}");
                eprintln!("bench-compare: {cpp_note}");
                None
            }
        },
        _ => None,
    };
    for round in 0..opts.rounds {
        if round > 0 {
            keep_best(&mut ours, times_of(&run_ours()?));
        }
        if let Some(exe) = &cpp_exe {
            for r in ROBOTS {
                let (rounds, round_s) = if opts.quick { ("3", "0.005") } else { ("7", "0.02") };
                let rows = json_lines(
                    Command::new(exe)
                        .arg(r)
                        .arg(dir.join(format!("{r}.model")))
                        .arg(dir.join(format!("{r}.states")))
                        .args([rounds, round_s]),
                )?;
                keep_best(&mut cpp_times, times_of(&rows));
            }
        }
    }

    // the table
    let mut s = String::new();
    let _ = writeln!(
        s,
        "ours (compiled, from Rust) / Pinocchio {} (C++ -O3 -march=native; and from Python, which adds the binding's call overhead), 64 seeded states, best of {} loops x {} alternating rounds",
        pin_version.as_str().unwrap_or("?"),
        if opts.quick { 3 } else { 7 },
        opts.rounds
    );
    let _ = writeln!(
        s,
        "{:<13} {:<30} {:>10} {:>10} {:>7} {:>10} {:>7}  target",
        "robot", "kernel", "ours", "pin C++", "ratio", "pin Py", "ratio"
    );
    let ns = |t: Option<f64>| t.map_or("-".to_string(), |t| format!("{:.0} ns", t * 1e9));
    let ratio = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) => format!("{:.2}", a / b),
        _ => "-".into(),
    };
    let mut results = Vec::new();
    let mut missed = Vec::new();
    for r in ROBOTS {
        for (k, what, target) in KERNELS {
            let key = (r.to_string(), k.to_string());
            let (o, c, p) = (
                ours.get(&key).copied(),
                cpp_times.get(&key).copied(),
                py_times.get(&key).copied(),
            );
            let verdict = match (target, o, c) {
                (Some(t), Some(o), Some(c)) if o / c <= t => format!("<= {t}: met"),
                (Some(t), Some(_), Some(_)) => {
                    missed.push(format!("{r} {what}"));
                    format!("<= {t}: MISSED")
                }
                (Some(t), _, _) => format!("<= {t}: no C++ time"),
                (None, ..) => "info".into(),
            };
            let _ = writeln!(
                s,
                "{:<13} {:<30} {:>10} {:>10} {:>7} {:>10} {:>7}  {verdict}",
                r,
                what,
                ns(o),
                ns(c),
                ratio(o, c),
                ns(p),
                ratio(o, p)
            );
            results.push(json!({
                "robot": r, "kernel": k, "what": what, "ours_s": o, "pinocchio_cpp_s": c,
                "pinocchio_python_s": p, "target_ratio": target, "verdict": verdict,
            }));
        }
        if let Some(call) = py_call.get(r) {
            let _ = writeln!(
                s,
                "{:<13} (a Python call that does nothing: {:.0} ns)",
                r,
                call * 1e9
            );
        }
    }
    for row in &ours_rows {
        if let (Some("numeric_id" | "numeric_fd"), Some(r)) = (row["kernel"].as_str(), row["robot"].as_str())
        {
            let _ = writeln!(
                s,
                "{:<13} {:<30} {:>10}  (the f64 spatial recursions, not compiled, for reference)",
                r,
                row["kernel"].as_str().unwrap_or_default(),
                ns(row["seconds"].as_f64())
            );
        }
    }
    if !cpp_note.is_empty() {
        let _ = writeln!(s, "{cpp_note}");
    }
    print!("{s}");
    let out = opts
        .out
        .unwrap_or_else(|| root.join("target/bench-compare/robots.json"));
    let doc = json!({
        "schema": "brunovsky-bench-compare-robots/1",
        "pinocchio": pin_version,
        "cpu": cpu_model(),
        "load_average": load_average(),
        "quick": opts.quick,
        "rounds": opts.rounds,
        "results": results,
        "ours_raw": ours_rows,
        "python_call_s": py_call,
        "cpp_note": cpp_note,
        "missed": missed,
    });
    std::fs::write(&out, serde_json::to_string_pretty(&doc)? + "\n")?;
    eprintln!("bench-compare: wrote {}", out.display());
    Ok(())
}
