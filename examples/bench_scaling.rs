//! The Rust side of `cargo xtask bench-compare --scaling`: times, for the `n`-state benchmark
//! families of `brunovsky_plants::families`, what a user runs with `brunovsky analyze FILE` (default
//! options, text output): read the system file, build the CLI's default region (every state in
//! `-2..2`, 64 seeded random points, seed 1), `Derivation::run`, `Derivation::to_text`. Prints one
//! JSON object per line (JSON Lines) on stdout.
//!
//! ```text
//! bench_scaling [--family F]... [--min-n N] [--max-n N] [--cap SECONDS] [--systems-dir DIR]
//! bench_scaling --write-systems DIR [--family F]... [--min-n N] [--max-n N]
//! bench_scaling --one FILE
//! ```
//!
//! - default mode: for each family (default: all) and `n = min-n..=max-n` (default 3..=12), writes
//!   the generated system file to the systems directory (default: a fresh directory under the
//!   system's temporary directory), then times it in child processes (`--one`), each killed after
//!   `--cap` seconds of wall time (default 60). After the first `n` of a family that times out (or
//!   fails), the larger `n` of that family are not run. Each sample is a fresh process, so no memo
//!   table or intern table of one run can help the next. Fast cases are repeated (up to 5 samples
//!   while the samples so far sum to less than 3 s); the reported `seconds` is their median.
//!   One line per `(family, n)`:
//!   `{"task": "rust_scaling_trig_chain_n5", "family", "n", "status": "ok" | "timeout" | "error",
//!   "seconds": median or null, "repeats", "samples", "cap_seconds", "seconds_total" (of the last
//!   sample, split into) "seconds_load" (read + parse + region), "seconds_run" (`Derivation::run`),
//!   "seconds_text", "verdict", "relative_degree", "ad_nodes", "ad_nodes_shared", "lf_n_nodes",
//!   "t_nodes", "t_nodes_shared", "alpha_nodes", "text_bytes", "peak_rss_mib", "file"}`.
//!   Node counts are `Expr::node_count` (distinct DAG nodes) of `ad_f^(n-1) g` (summed over its
//!   entries; `_shared`: distinct nodes of all entries together), `L_f^n h`, `T` (summed; shared)
//!   and `alpha`, from the last sample.
//! - `--write-systems DIR`: only writes the files (`{family}_n{n}.toml`), for the SymPy side.
//! - `--one FILE`: one timed analysis in this process (what the children run).

use std::collections::HashSet;
use std::fmt::Write as _;
use std::io::Read as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use brunovsky::lie::{Derivation, Region, Verdict};

/// The allocator of the `brunovsky` binary, so the times are those of `brunovsky analyze`.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;
use brunovsky::plants::families::{self, Family};
use brunovsky::sym::Expr;

/// The CLI's defaults (`brunovsky analyze --help`): every state in `-2..2`, 64 random points, seed 1.
const BOX: (f64, f64) = (-2.0, 2.0);
const RANDOM_POINTS: usize = 64;
const SEED: u64 = 1;
/// At most this many samples per `n`, and no new sample once the samples sum to this many seconds.
const MAX_SAMPLES: usize = 5;
const SAMPLE_BUDGET: f64 = 3.0;

struct Options {
    families: Vec<Family>,
    min_n: usize,
    max_n: usize,
    cap: f64,
    systems_dir: Option<PathBuf>,
}

enum Mode {
    Bench(Options),
    Write(PathBuf, Options),
    One(PathBuf),
}

fn usage() -> ! {
    eprintln!(
        "usage: bench_scaling [--family F]... [--min-n N] [--max-n N] [--cap SECONDS] [--systems-dir DIR]\n\
         \x20      bench_scaling --write-systems DIR [--family F]... [--min-n N] [--max-n N]\n\
         \x20      bench_scaling --one FILE\n\
         families: {}",
        Family::ALL.map(Family::name).join(", ")
    );
    std::process::exit(2)
}

fn parse_args() -> Mode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut o = Options {
        families: Vec::new(),
        min_n: 3,
        max_n: 12,
        cap: 60.0,
        systems_dir: None,
    };
    let mut write = None;
    let mut it = args.iter();
    let value = |it: &mut std::slice::Iter<'_, String>, flag: &str| -> String {
        it.next().cloned().unwrap_or_else(|| {
            eprintln!("bench_scaling: {flag} needs a value");
            usage()
        })
    };
    let number = |v: String, flag: &str| -> usize {
        v.parse().unwrap_or_else(|_| {
            eprintln!("bench_scaling: {flag} {v}: expected a non-negative integer");
            usage()
        })
    };
    while let Some(a) = it.next() {
        match a.as_str() {
            "--one" => return Mode::One(PathBuf::from(value(&mut it, "--one"))),
            "--write-systems" => write = Some(PathBuf::from(value(&mut it, "--write-systems"))),
            "--systems-dir" => o.systems_dir = Some(PathBuf::from(value(&mut it, "--systems-dir"))),
            "--family" => {
                for name in value(&mut it, "--family").split(',') {
                    match name.trim().parse::<Family>() {
                        Ok(f) if !o.families.contains(&f) => o.families.push(f),
                        Ok(_) => {}
                        Err(e) => {
                            eprintln!("bench_scaling: {e}");
                            usage()
                        }
                    }
                }
            }
            "--min-n" => o.min_n = number(value(&mut it, "--min-n"), "--min-n"),
            "--max-n" => o.max_n = number(value(&mut it, "--max-n"), "--max-n"),
            "--cap" => {
                let v = value(&mut it, "--cap");
                o.cap = v.parse().ok().filter(|c: &f64| *c > 0.0).unwrap_or_else(|| {
                    eprintln!("bench_scaling: --cap {v}: expected a positive number of seconds");
                    usage()
                });
            }
            // `cargo bench` passes this to every harness-less target it runs.
            "--bench" => {}
            other => {
                eprintln!("bench_scaling: unknown argument `{other}`");
                usage()
            }
        }
    }
    if o.families.is_empty() {
        o.families = Family::ALL.to_vec();
    }
    if o.min_n < families::MIN_N || o.max_n > families::MAX_N || o.min_n > o.max_n {
        eprintln!(
            "bench_scaling: n range {}..={} must lie in {}..={} and not be empty",
            o.min_n,
            o.max_n,
            families::MIN_N,
            families::MAX_N
        );
        usage()
    }
    match write {
        Some(dir) => Mode::Write(dir, o),
        None => Mode::Bench(o),
    }
}

fn main() {
    match parse_args() {
        Mode::One(path) => match one(&path) {
            Ok(line) => println!("{line}"),
            Err(e) => {
                eprintln!("bench_scaling --one {}: {e}", path.display());
                std::process::exit(1)
            }
        },
        Mode::Write(dir, o) => {
            for &family in &o.families {
                for n in o.min_n..=o.max_n {
                    let path = write_system(&dir, family, n);
                    eprintln!("bench_scaling: wrote {}", path.display());
                }
            }
        }
        Mode::Bench(o) => bench(&o),
    }
}

/// Writes the generated file of `family` with `n` states into `dir` (unless it is already there
/// with the same text); returns its path.
fn write_system(dir: &Path, family: Family, n: usize) -> PathBuf {
    let text = families::system_text(family, n).expect("n is in range");
    let path = dir.join(families::file_name(family, n));
    if std::fs::read_to_string(&path).ok().as_deref() != Some(text.as_str()) {
        std::fs::create_dir_all(dir).unwrap_or_else(|e| panic!("creating {}: {e}", dir.display()));
        std::fs::write(&path, text).unwrap_or_else(|e| panic!("writing {}: {e}", path.display()));
    }
    path
}

fn bench(o: &Options) {
    let dir = o
        .systems_dir
        .clone()
        .unwrap_or_else(|| std::env::temp_dir().join(format!("brunovsky-scaling-{}", std::process::id())));
    let exe = std::env::current_exe().expect("the path of this executable");
    for &family in &o.families {
        for n in o.min_n..=o.max_n {
            let path = write_system(&dir, family, n);
            let task = format!("rust_scaling_{}_n{n}", family.name());
            let mut samples = Vec::new();
            let mut last: Option<String> = None;
            let mut status = "ok";
            let mut message = None;
            while samples.len() < MAX_SAMPLES && samples.iter().sum::<f64>() < SAMPLE_BUDGET {
                match run_child(&exe, &path, o.cap) {
                    Child::Done(line) => {
                        let s = number_field(&line, "seconds_total").unwrap_or(f64::NAN);
                        samples.push(s);
                        last = Some(line);
                    }
                    Child::Timeout => {
                        status = "timeout";
                        break;
                    }
                    Child::Failed(m) => {
                        status = "error";
                        message = Some(m);
                        break;
                    }
                }
                // A slow first sample is the measurement: do not repeat it.
                if samples.iter().sum::<f64>() > o.cap / 4.0 {
                    break;
                }
            }
            // A timeout after good samples still measured n: keep what was measured.
            if status == "timeout" && !samples.is_empty() {
                status = "ok";
            }
            let mut s = String::new();
            let _ = write!(
                s,
                "{{\"task\": {}, \"family\": {}, \"n\": {n}, \"status\": {}, \"seconds\": {}, \"repeats\": {}, \
                 \"samples\": [{}], \"cap_seconds\": {}",
                json_str(&task),
                json_str(family.name()),
                json_str(status),
                if status == "ok" {
                    json_num(median(&samples))
                } else {
                    "null".into()
                },
                samples.len(),
                samples
                    .iter()
                    .map(|&x| json_num(x))
                    .collect::<Vec<_>>()
                    .join(", "),
                json_num(o.cap),
            );
            if let Some(m) = &message {
                let _ = write!(s, ", \"message\": {}", json_str(m));
            }
            // The child's own fields (node counts, phases) from the last sample.
            if status == "ok"
                && let Some(line) = &last
            {
                let inner = line.trim().trim_start_matches('{').trim_end_matches('}');
                let _ = write!(s, ", {inner}");
            } else {
                let _ = write!(s, ", \"file\": {}", json_str(&path.display().to_string()));
            }
            s.push('}');
            println!("{s}");
            eprintln!(
                "bench_scaling: {} n = {n}: {status}{}",
                family.name(),
                if status == "ok" {
                    format!(" {:.4} s (median of {})", median(&samples), samples.len())
                } else {
                    String::new()
                }
            );
            if status != "ok" {
                break;
            }
        }
    }
}

enum Child {
    Done(String),
    Timeout,
    Failed(String),
}

/// Runs `exe --one path`, killing it after `cap` seconds of wall time.
fn run_child(exe: &Path, path: &Path, cap: f64) -> Child {
    let mut child = match Command::new(exe)
        .arg("--one")
        .arg(path)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
    {
        Ok(c) => c,
        Err(e) => return Child::Failed(format!("cannot start {}: {e}", exe.display())),
    };
    // Drain the pipes in threads so a chatty child cannot block on a full pipe.
    let drain = |mut r: Box<dyn std::io::Read + Send>| {
        std::thread::spawn(move || {
            let mut s = String::new();
            let _ = r.read_to_string(&mut s);
            s
        })
    };
    let out = drain(Box::new(child.stdout.take().expect("piped")));
    let err = drain(Box::new(child.stderr.take().expect("piped")));
    let start = Instant::now();
    let deadline = Duration::from_secs_f64(cap);
    let status = loop {
        match child.try_wait() {
            Ok(Some(status)) => break status,
            Ok(None) if start.elapsed() > deadline => {
                let _ = child.kill();
                let _ = child.wait();
                return Child::Timeout;
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(5)),
            Err(e) => return Child::Failed(format!("waiting for the child: {e}")),
        }
    };
    let out = out.join().unwrap_or_default();
    let err = err.join().unwrap_or_default();
    if !status.success() {
        return Child::Failed(format!("{status}: {}", err.trim()));
    }
    match out.lines().find(|l| l.trim_start().starts_with('{')) {
        Some(l) => Child::Done(l.trim().to_string()),
        None => Child::Failed(format!("no JSON line on stdout ({})", err.trim())),
    }
}

/// One `brunovsky analyze FILE` (default options, text output), timed by phase.
fn one(path: &Path) -> Result<String, String> {
    let t0 = Instant::now();
    let sys = brunovsky::plants::load_system(path).map_err(|e| e.to_string())?;
    let region = Region::new(vec![BOX; sys.n()])
        .map_err(|e| e.to_string())?
        .with_random(RANDOM_POINTS, SEED);
    let output = sys.outputs().first().cloned();
    let t1 = Instant::now();
    let d = Derivation::run(&sys, output.as_ref(), &region).map_err(|e| e.to_string())?;
    let t2 = Instant::now();
    let text = d.to_text();
    let t3 = Instant::now();
    std::hint::black_box(&text);

    let n = sys.n();
    let sum = |es: &[Expr]| es.iter().map(Expr::node_count).sum::<usize>();
    let opt = |x: Option<usize>| x.map_or("null".to_string(), |v| v.to_string());
    let ad_last = d.ad.get(n - 1);
    let tuple = d.tuple.as_ref();
    let verdict = match d.linearizability.verdict {
        Verdict::Linearizable => "Linearizable",
        Verdict::LinearizableAwayFromSingularSet => "LinearizableAwayFromSingularSet",
        Verdict::NotLinearizable => "NotLinearizable",
    };
    let lf_n = d
        .relative_degree
        .as_ref()
        .and_then(|r| r.lf.get(n))
        .or(tuple.map(|t| &t.lf_n));
    Ok(format!(
        "{{\"seconds_total\": {}, \"seconds_load\": {}, \"seconds_run\": {}, \"seconds_text\": {}, \
         \"verdict\": {}, \"relative_degree\": {}, \"ad_nodes\": {}, \"ad_nodes_shared\": {}, \
         \"lf_n_nodes\": {}, \"t_nodes\": {}, \"t_nodes_shared\": {}, \"alpha_nodes\": {}, \
         \"text_bytes\": {}, \"peak_rss_mib\": {}, \"file\": {}}}",
        json_num((t3 - t0).as_secs_f64()),
        json_num((t1 - t0).as_secs_f64()),
        json_num((t2 - t1).as_secs_f64()),
        json_num((t3 - t2).as_secs_f64()),
        json_str(verdict),
        opt(d.relative_degree.as_ref().map(|r| r.r)),
        opt(ad_last.map(|v| sum(v))),
        opt(ad_last.map(|v| shared_nodes(v))),
        opt(lf_n.map(Expr::node_count)),
        opt(tuple.map(|t| sum(&t.t))),
        opt(tuple.map(|t| shared_nodes(&t.t))),
        opt(tuple.map(|t| t.alpha.node_count())),
        text.len(),
        peak_rss_mib().map_or("null".into(), json_num),
        json_str(&path.display().to_string()),
    ))
}

/// Distinct DAG nodes of several expressions together (a node shared between them counts once).
fn shared_nodes(es: &[Expr]) -> usize {
    let mut seen: HashSet<Expr> = HashSet::new();
    let mut stack: Vec<Expr> = es.to_vec();
    while let Some(e) = stack.pop() {
        if !seen.contains(&e) {
            stack.extend(e.children().iter().cloned());
            seen.insert(e);
        }
    }
    seen.len()
}

/// The process's peak resident set (`VmHWM` of `/proc/self/status`), in MiB.
fn peak_rss_mib() -> Option<f64> {
    let mut s = String::new();
    std::fs::File::open("/proc/self/status")
        .ok()?
        .read_to_string(&mut s)
        .ok()?;
    let kib: f64 = s
        .lines()
        .find(|l| l.starts_with("VmHWM:"))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()?;
    Some(kib / 1024.0)
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    match s.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => s[n / 2],
        n => 0.5 * (s[n / 2 - 1] + s[n / 2]),
    }
}

/// A value of the child's one-line JSON object (the numbers this file writes).
fn number_field(line: &str, key: &str) -> Option<f64> {
    let pat = format!("\"{key}\": ");
    let rest = &line[line.find(&pat)? + pat.len()..];
    let end = rest.find([',', '}']).unwrap_or(rest.len());
    rest[..end].trim().parse().ok()
}

fn json_num(x: f64) -> String {
    if x.is_finite() {
        format!("{x:?}")
    } else {
        "null".into()
    }
}

fn json_str(s: &str) -> String {
    let mut o = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => o.push_str("\\\""),
            '\\' => o.push_str("\\\\"),
            '\n' => o.push_str("\\n"),
            c if (c as u32) < 0x20 => {
                let _ = write!(o, "\\u{:04x}", c as u32);
            }
            c => o.push(c),
        }
    }
    o.push('"');
    o
}
