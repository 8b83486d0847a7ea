//! The `brunovsky` command: feedback-linearization analysis, claim checks,
//! Lyapunov linearization, closed-loop simulation, RMRC runs and sweeps of
//! control-affine systems given as TOML system files.
//!
//! Exit status: 0 success, 1 a `check` claim differs, 2 bad input or a
//! failure (one readable line on stderr, never a panic message).

mod analyze;
mod args;
mod check;
mod codegen;
mod error;
mod linearize;
mod rmrc;
mod robot;
mod robot_elastic;
mod simulate;
mod simulate_mimo;
mod sweep;
mod util;

use std::io::Write;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::error::Result;
use crate::rmrc::{MethodArg, Solver, SolverOpts};
use crate::util::Format;

/// The derivation allocates millions of small DAG nodes and vectors; mimalloc serves them
/// faster than the system allocator (measured on `analyze`: see the workspace Cargo.toml).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

#[derive(Parser)]
#[command(name = "brunovsky", version, about = "Feedback linearization, robot-arm control and simulation of control-affine systems x' = f(x) + g(x) u.", long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Args, Clone, Copy)]
struct SolverArgs {
    /// Integrator: ode45 (MATLAB-compatible, RelTol 1e-3, AbsTol 1e-6), dp45, dop853 (high order), rk4 (fixed step). Default: dop853 for `simulate`, dp45 for `sweep poles`, ode45 for `rmrc` and `sweep rmrc`; every output records the one used.
    #[arg(long, value_enum)]
    solver: Option<Solver>,
    /// Relative tolerance (dp45, dop853; ode45 keeps MATLAB's 1e-3).
    #[arg(long, default_value = "1e-9", allow_hyphen_values = true)]
    rtol: f64,
    /// Absolute tolerance (dp45, dop853; ode45 keeps MATLAB's 1e-6).
    #[arg(long, default_value = "1e-12", allow_hyphen_values = true)]
    atol: f64,
    /// Fixed step (rk4).
    #[arg(long, default_value_t = 1e-3, allow_hyphen_values = true)]
    dt: f64,
}

impl SolverArgs {
    fn opts(&self, default: Solver) -> SolverOpts {
        SolverOpts {
            solver: self.solver.unwrap_or(default),
            rtol: self.rtol,
            atol: self.atol,
            dt: self.dt,
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// The whole feedback-linearization analysis of a system file.
    #[command(
        after_help = "Example:\n  brunovsky analyze systems/flexible_joint.toml --box \"q2=-3.14..3.14,w1=-5..5\" --at 0.5,1,0,0 --format json"
    )]
    Analyze {
        /// The system file (TOML).
        system: String,
        /// A candidate linearizing output (else the file's `output`, else the first found); several inputs: `h1;h2`.
        #[arg(long, allow_hyphen_values = true)]
        output: Option<String>,
        /// The region: `state=lo..hi` entries, comma-separated; other states take the file's `[region]`, else -2..2.
        #[arg(long = "box", allow_hyphen_values = true)]
        region_box: Option<String>,
        /// Seeded random sample points of the region (besides its grid).
        #[arg(long, default_value_t = 64, allow_hyphen_values = true)]
        samples: usize,
        /// Seed of the random points.
        #[arg(long, default_value_t = 1, allow_hyphen_values = true)]
        seed: u64,
        /// Also evaluate M, its rank, T, alpha, beta at this state (comma-separated; pi expressions allowed; on the singular set the undefined ones are null with the reason). Multi-input: M, the decoupling matrix and the ranks.
        #[arg(long, allow_hyphen_values = true)]
        at: Option<String>,
        /// Output format: text, json, latex or markdown (several inputs: text, json or markdown).
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
    },
    /// Check hand-derived results (a claims file) against the derivation.
    #[command(
        after_help = "Example:\n  brunovsky check systems/flexible_joint.toml systems/claims/homework_flexible_joint.toml\n\nExit status 0 when every claim holds, 1 when any differs, 2 when a claim is malformed (each malformed claim is reported with its line and column; the others are still checked)."
    )]
    Check {
        /// The system file.
        system: String,
        /// The claims file (TOML, see systems/claims/README.md).
        claims: String,
        /// Keep the system file's parameter values (default: parameters symbolic).
        #[arg(long)]
        numeric: bool,
        /// Output format (text or json).
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
    },
    /// Equilibria in a box, Jacobians, eigenvalues and Lyapunov verdicts.
    #[command(
        after_help = "Example:\n  brunovsky linearize systems/pendulum.toml --box \"theta=-4..4,omega=-2..2\" --input -0.5 --format json"
    )]
    Linearize {
        /// The system file.
        system: String,
        /// The box searched: `state=lo..hi` entries; other states take the file's `[region]`, else -2..2.
        #[arg(long = "box", allow_hyphen_values = true)]
        region_box: Option<String>,
        /// A constant input (one value per input; default 0).
        #[arg(long, allow_hyphen_values = true)]
        input: Option<String>,
        /// Output format (text or json).
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
    },
    /// Simulate the feedback-linearized closed loop beside its linear model.
    #[command(
        after_help = "Example:\n  brunovsky simulate systems/flexible_joint.toml --x0 -pi/6,pi/3,1,2 --poles -1+2i,-1-2i,-3,-4 --t-end 10 --format json\n\nA run that reaches the singular set of beta stops there with a warning naming the state, the time and the expression; the output keeps the trajectory up to there."
    )]
    Simulate {
        /// The system file.
        system: String,
        /// Initial state (comma-separated; pi expressions allowed).
        #[arg(long, allow_hyphen_values = true)]
        x0: String,
        /// Poles of the linear loop, one per state: real (`-1`) or complex-conjugate pairs (`-1+2i,-1-2i`); a pole with real part >= 0 draws a warning.
        #[arg(long, allow_hyphen_values = true)]
        poles: String,
        /// End time (s).
        #[arg(long = "t-end", allow_hyphen_values = true)]
        t_end: f64,
        /// Output interval (default: t_end/1000).
        #[arg(long = "dt-out", allow_hyphen_values = true)]
        dt_out: Option<f64>,
        /// The linearizing output.
        #[arg(long, allow_hyphen_values = true)]
        output: Option<String>,
        #[command(flatten)]
        solver: SolverArgs,
        /// Output format (csv trajectory, json summary, or text).
        #[arg(long, value_enum, default_value_t = Format::Json)]
        format: Format,
    },
    /// One RMRC run on the kinematic two-link arm q' = u.
    #[command(after_help = "Example:\n  brunovsky rmrc --method jinv --q0 0,pi/2 --target 0,1 --format json")]
    Rmrc {
        /// The control law.
        #[arg(long, value_enum)]
        method: MethodArg,
        /// Initial configuration (q1,q2) in rad.
        #[arg(long, allow_hyphen_values = true)]
        q0: String,
        /// Target end-effector position (x,y) in m.
        #[arg(long, allow_hyphen_values = true)]
        target: String,
        /// Gain lambda.
        #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
        lambda: f64,
        /// Damping mu (dls).
        #[arg(long, default_value_t = 0.05, allow_hyphen_values = true)]
        mu: f64,
        /// Singular-value threshold (svd).
        #[arg(long = "sigma-min", default_value_t = 0.05, allow_hyphen_values = true)]
        sigma_min: f64,
        /// Output times, MATLAB colon `start:step:stop` or a list.
        #[arg(long, default_value = "0:0.1:20", allow_hyphen_values = true)]
        tspan: String,
        /// Link length l1 (m).
        #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
        l1: f64,
        /// Link length l2 (m).
        #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
        l2: f64,
        #[command(flatten)]
        solver: SolverArgs,
        /// Output format.
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
    },
    /// The derived controller u(x), T(x) and the plant's f, g as C99 or no_std Rust source for deployment.
    #[command(
        after_help = "Example:\n  brunovsky codegen systems/flexible_joint.toml --poles -1+2i,-1-2i,-3,-4 --lang c --prefix fj --out fj.c"
    )]
    Codegen(codegen::CodegenArgs),
    /// A serial-chain robot file: pose T, Jacobian J, and M, C, G at a configuration; or its flexible-joint system file.
    #[command(
        after_help = "Examples:\n  brunovsky robot robots/puma560.toml --q 0,pi/4,pi,0,pi/4,0 --format json\n  brunovsky robot robots/ur5.urdf --q 0,-1,1,0,0.5,0\n  brunovsky robot two_link.toml --flexible-system --stiffness 100,100\n  brunovsky robot robots/panda.toml --elastic 500 --motor-inertia 0.1 --x 0,0.3,0,-1.5,0,1.8,0.7,0,0,0,0,0,0,0,0,0.3,0,-1.5,0,1.8,0.7,0,0,0,0,0,0,0 --v 0,0,0,0,0,0,0 --format json\n  brunovsky robot robots/panda.toml --elastic 500 --motor-inertia 0.1 --simulate --poles -10,-10,-10,-10 --x0 0.1,0.3,0,-1.5,0,1.8,0.7,0,0,0,0,0,0,0,0.1,0.3,0,-1.5,0,1.8,0.7,0,0,0,0,0,0,0 --setpoint 0,0.3,0,-1.5,0,1.8,0.7 --t-end 2 --format text"
    )]
    Robot {
        /// The robot file: TOML (a DH table, see crates/brunovsky-robot) or URDF (`.urdf`).
        file: String,
        /// Joint positions q1,..,qn (rad or m; numbers or pi expressions).
        #[arg(long, allow_hyphen_values = true)]
        q: Option<String>,
        /// Joint velocities (default 0).
        #[arg(long, allow_hyphen_values = true)]
        qd: Option<String>,
        /// Print the flexible-joint (Spong) system file of the arm instead (1 or 2 joints).
        #[arg(long = "flexible-system")]
        flexible_system: bool,
        /// Joint stiffnesses k1,..,kn (N m/rad) for --flexible-system.
        #[arg(long, allow_hyphen_values = true)]
        stiffness: Option<String>,
        /// Motor inertias at the link side for --flexible-system or --elastic (default: G^2 Jm of the file; one value for all joints with --elastic).
        #[arg(long = "motor-inertia", allow_hyphen_values = true)]
        motor_inertia: Option<String>,
        /// The elastic-joint arm (Spong's model, any number of joints) with joint stiffnesses K1,..,Kn (one value: every joint): its linearizing law at --x, or --simulate.
        #[arg(long, allow_hyphen_values = true)]
        elastic: Option<String>,
        /// State of the elastic arm q,qd,theta,thetad (4n values) for --elastic.
        #[arg(long, allow_hyphen_values = true)]
        x: Option<String>,
        /// New input v of the law u = A^-1 (v - b) for --elastic (n values, default 0).
        #[arg(long, allow_hyphen_values = true)]
        v: Option<String>,
        /// Simulate the elastic arm's feedback-linearized closed loop beside its linear model.
        #[arg(long)]
        simulate: bool,
        /// Four poles of every joint's chain of integrators (--simulate).
        #[arg(long, allow_hyphen_values = true)]
        poles: Option<String>,
        /// Initial state q,qd,theta,thetad (--simulate).
        #[arg(long, allow_hyphen_values = true)]
        x0: Option<String>,
        /// End time (--simulate).
        #[arg(long = "t-end")]
        t_end: Option<f64>,
        /// Output interval (--simulate; default t-end/1000).
        #[arg(long = "dt-out")]
        dt_out: Option<f64>,
        /// Joint setpoint to regulate to, or the centre of --track (--simulate; default 0).
        #[arg(long, allow_hyphen_values = true)]
        setpoint: Option<String>,
        /// Track setpoint + AMPLITUDE sin(OMEGA t) on every joint (--simulate): `AMPLITUDE,OMEGA`.
        #[arg(long, allow_hyphen_values = true)]
        track: Option<String>,
        /// Output format: text or json (csv with --simulate).
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
    },
    /// Sweeps: RMRC convergence over a grid, or pole scales of the feedback-linearized loop; merge of shards.
    #[command(subcommand)]
    Sweep(SweepCommand),
}

#[derive(Subcommand)]
enum SweepCommand {
    /// RMRC convergence over a grid of initial configurations and targets.
    #[command(
        after_help = "Example:\n  brunovsky sweep rmrc --methods jinv,jd-t --q1=-pi..pi:9 --q2=-pi..pi:9 --targets \"0,1;1,1\" --threads 2 --format csv"
    )]
    Rmrc {
        /// Methods (comma-separated).
        #[arg(long, value_enum, value_delimiter = ',', default_value = "jinv")]
        methods: Vec<MethodArg>,
        /// Axis of q1: `lo..hi:n`.
        #[arg(long, allow_hyphen_values = true, default_value = "-pi..pi:9")]
        q1: String,
        /// Axis of q2: `lo..hi:n`.
        #[arg(long, allow_hyphen_values = true, default_value = "-pi..pi:9")]
        q2: String,
        /// Targets `x,y;x,y`.
        #[arg(long, allow_hyphen_values = true, default_value = "0,1")]
        targets: String,
        /// Gain lambda.
        #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
        lambda: f64,
        /// Damping mu (dls).
        #[arg(long, default_value_t = 0.05, allow_hyphen_values = true)]
        mu: f64,
        /// Singular-value threshold (svd).
        #[arg(long = "sigma-min", default_value_t = 0.05, allow_hyphen_values = true)]
        sigma_min: f64,
        /// Output times.
        #[arg(long, default_value = "0:0.1:20", allow_hyphen_values = true)]
        tspan: String,
        /// A run converges when |r_d - r| at the end is below this (m).
        #[arg(long, default_value_t = 1e-3, allow_hyphen_values = true)]
        tol: f64,
        /// Instead of the q1 x q2 grid, N configurations drawn uniformly from the box of the axes' ends
        /// (sample j from the seed and j alone, so the same in any shard); 0 = the grid.
        #[arg(long, default_value_t = 0)]
        samples: usize,
        /// Seed of --samples.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[command(flatten)]
        common: SweepArgs,
        #[command(flatten)]
        solver: SolverArgs,
    },
    /// Settling time and peak input of the feedback-linearized loop as its poles are scaled.
    #[command(
        after_help = "Example:\n  brunovsky sweep poles systems/flexible_joint.toml --x0 pi/6,pi/3,1,2 --poles -1,-2,-3,-4 --scale 0.5..3:11 --t-end 20"
    )]
    Poles {
        /// The system file.
        system: String,
        /// Initial state.
        #[arg(long, allow_hyphen_values = true)]
        x0: String,
        /// Base poles, one per state: real (`-1`) or complex-conjugate pairs (`-1+2i,-1-2i`); each run uses scale * poles; a pole with real part >= 0 draws a warning.
        #[arg(long, allow_hyphen_values = true)]
        poles: String,
        /// Scales `lo..hi:n`.
        #[arg(long, allow_hyphen_values = true, default_value = "0.5..3:11")]
        scale: String,
        /// End time (s).
        #[arg(long = "t-end", default_value_t = 20.0, allow_hyphen_values = true)]
        t_end: f64,
        /// Settled when the output |y| = |T_1(x)| stays below band * |y(0)|.
        #[arg(long, default_value_t = 0.02, allow_hyphen_values = true)]
        band: f64,
        /// The linearizing output.
        #[arg(long, allow_hyphen_values = true)]
        output: Option<String>,
        #[command(flatten)]
        common: SweepArgs,
        #[command(flatten)]
        solver: SolverArgs,
    },
    /// Merge the shard files of one sweep (written with -o) into the file the unsharded run writes.
    #[command(
        after_help = "Example:\n  brunovsky sweep merge out/shard-*.csv -o out/sweep.csv\n\nRefuses shards of different sweeps, and names missing and duplicated shards."
    )]
    Merge {
        /// The shard files (any order).
        #[arg(required = true)]
        files: Vec<String>,
        /// The merged file (written atomically).
        #[arg(short = 'o', long = "out")]
        out: String,
    },
}

#[derive(clap::Args)]
struct SweepArgs {
    /// Worker threads (0 = one per core).
    #[arg(long, default_value_t = 0, allow_hyphen_values = true)]
    threads: usize,
    /// Run only shard `k/n` (0-based, strided) of the grid, or `auto`: the shard from SLURM_ARRAY_TASK_*,
    /// JOB_COMPLETION_INDEX (with --shards) or AWS_BATCH_JOB_ARRAY_*.
    #[arg(long, allow_hyphen_values = true)]
    shard: Option<String>,
    /// The shard count for `--shard auto` where the scheduler does not say it (Kubernetes Indexed Jobs).
    #[arg(long)]
    shards: Option<usize>,
    /// Write the table to FILE atomically, behind a header naming the sweep and the shard (for `sweep merge`).
    #[arg(short = 'o', long = "out")]
    out: Option<String>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Output format: csv, or json (one object per line).
    #[arg(long, value_enum, default_value_t = Format::Csv)]
    format: Format,
}

/// Runs a command; `Ok(code)` is the exit status after printing.
fn run(cli: Cli) -> Result<(String, u8)> {
    Ok(match cli.command {
        Command::Analyze {
            system,
            output,
            region_box,
            samples,
            seed,
            at,
            format,
        } => {
            let o = analyze::AnalyzeOpts {
                system: &system,
                output: output.as_deref(),
                region_box: region_box.as_deref(),
                samples,
                seed,
                at: at.as_deref(),
                format,
            };
            (analyze::run(&o)?, 0)
        }
        Command::Check {
            system,
            claims,
            numeric,
            format,
        } => {
            let (results, _) = check::check_claims(&system, &claims, numeric)?;
            let malformed: Vec<&str> = results.iter().filter_map(|r| r.error.as_deref()).collect();
            let code = if let Some(first) = malformed.first() {
                eprintln!(
                    "brunovsky: {} malformed claim(s), not checked (the others were); first: {}",
                    malformed.len(),
                    first.replace('\n', " ")
                );
                2
            } else if results.iter().all(|r| r.holds) {
                0
            } else {
                1
            };
            (check::render(&results, format)?, code)
        }
        Command::Linearize {
            system,
            region_box,
            input,
            format,
        } => (
            linearize::run(&system, region_box.as_deref(), input.as_deref(), format)?,
            0,
        ),
        Command::Simulate {
            system,
            x0,
            poles,
            t_end,
            dt_out,
            output,
            solver,
            format,
        } => {
            let o = simulate::SimulateOpts {
                system: &system,
                output: output.as_deref(),
                x0: &x0,
                poles: &poles,
                t_end,
                dt_out,
                solver: solver.opts(Solver::Dop853),
                format,
            };
            (simulate::run(&o)?, 0)
        }
        Command::Rmrc {
            method,
            q0,
            target,
            lambda,
            mu,
            sigma_min,
            tspan,
            l1,
            l2,
            solver,
            format,
        } => {
            let o = rmrc::RmrcOpts {
                method: rmrc::method(method, mu, sigma_min),
                q0: &q0,
                target: &target,
                lambda,
                tspan: &tspan,
                l1,
                l2,
                solver: solver.opts(Solver::Ode45),
                format,
            };
            let run = rmrc::run_once(&o)?;
            (rmrc::render(&o, &run)?, 0)
        }
        Command::Codegen(a) => (codegen::run(&a)?, 0),
        Command::Robot {
            file,
            q,
            qd,
            flexible_system,
            stiffness,
            motor_inertia,
            elastic,
            x,
            v,
            simulate,
            poles,
            x0,
            t_end,
            dt_out,
            setpoint,
            track,
            format,
        } => {
            let o = robot::RobotOpts {
                file: &file,
                q: q.as_deref(),
                qd: qd.as_deref(),
                flexible_system,
                stiffness: stiffness.as_deref(),
                motor_inertia: motor_inertia.as_deref(),
                elastic: elastic.as_deref(),
                x: x.as_deref(),
                v: v.as_deref(),
                simulate,
                poles: poles.as_deref(),
                x0: x0.as_deref(),
                t_end,
                dt_out,
                setpoint: setpoint.as_deref(),
                track: track.as_deref(),
                format,
            };
            (robot::run(&o)?, 0)
        }
        Command::Sweep(SweepCommand::Rmrc {
            methods,
            q1,
            q2,
            targets,
            lambda,
            mu,
            sigma_min,
            tspan,
            tol,
            samples,
            seed,
            common,
            solver,
        }) => {
            let o = sweep::SweepOpts {
                methods: &methods,
                q1: &q1,
                q2: &q2,
                targets: &targets,
                lambda,
                mu,
                sigma_min,
                tspan: &tspan,
                tol,
                samples,
                seed,
                threads: common.threads,
                shard: common.shard.as_deref(),
                shards: common.shards,
                out: common.out.as_deref(),
                solver: solver.opts(Solver::Ode45),
                format: common.format,
                progress: !common.quiet,
            };
            (sweep::run(&o)?, 0)
        }
        Command::Sweep(SweepCommand::Poles {
            system,
            x0,
            poles,
            scale,
            t_end,
            band,
            output,
            common,
            solver,
        }) => {
            let o = sweep::PoleSweepOpts {
                system: &system,
                output: output.as_deref(),
                x0: &x0,
                poles: &poles,
                scale: &scale,
                t_end,
                band,
                threads: common.threads,
                shard: common.shard.as_deref(),
                shards: common.shards,
                out: common.out.as_deref(),
                solver: solver.opts(Solver::Dp45),
                format: common.format,
                progress: !common.quiet,
            };
            (sweep::run_poles(&o)?, 0)
        }
        Command::Sweep(SweepCommand::Merge { files, out }) => (sweep::merge(&files, &out)?, 0),
    })
}

fn main() -> ExitCode {
    // A bug must still end in one readable line and status 2, not a backtrace.
    std::panic::set_hook(Box::new(|info| {
        let msg = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown".into());
        eprintln!(
            "brunovsky: internal error (please report): {}",
            msg.lines().next().unwrap_or("")
        );
        std::process::exit(2);
    }));
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                let _ = e.print();
                return if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                    ExitCode::from(2)
                } else {
                    ExitCode::SUCCESS
                };
            }
            let text = e.render().to_string();
            let first = text
                .lines()
                .next()
                .unwrap_or("invalid arguments")
                .trim_start_matches("error: ");
            eprintln!("brunovsky: {first} (see --help)");
            return ExitCode::from(2);
        }
    };
    match run(cli) {
        Ok((out, code)) => {
            let mut stdout = std::io::stdout().lock();
            if stdout
                .write_all(out.as_bytes())
                .and_then(|_| stdout.flush())
                .is_err()
            {
                return ExitCode::from(2);
            }
            ExitCode::from(code)
        }
        Err(e) => {
            let msg = e.to_string().replace('\n', " ");
            eprintln!("brunovsky: {msg}");
            ExitCode::from(2)
        }
    }
}
