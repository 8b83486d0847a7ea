//! `brunovsky rmrc`: one resolved-motion-rate-control run on the kinematic
//! two-link arm `q' = u`.

use brunovsky_control::{RmrcMethod, RmrcRun, rmrc_run};
use brunovsky_plants::TwoLinkArm;
use nalgebra::Vector2;
use serde_json::json;

use crate::args;
use crate::error::{CliError, Result};
use crate::util::Format;

/// Which integrator to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Solver {
    /// MATLAB-compatible ode45 (RelTol 1e-3, AbsTol 1e-6, its step rules).
    Ode45,
    /// Dormand–Prince 5(4) with `--rtol`/`--atol`.
    Dp45,
    /// DOP853 with `--rtol`/`--atol`.
    Dop853,
    /// Classical RK4 with a fixed step `--dt`.
    Rk4,
}

/// The solver options shared by `rmrc` and `simulate`.
#[derive(Debug, Clone, Copy)]
pub struct SolverOpts {
    /// The method.
    pub solver: Solver,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Fixed step.
    pub dt: f64,
}

impl SolverOpts {
    /// What an output records of the integrator: its name and the tolerances or the
    /// step it ran with (ode45: MATLAB's RelTol 1e-3, AbsTol 1e-6).
    pub fn to_json(self) -> serde_json::Value {
        match self.solver {
            Solver::Ode45 => serde_json::json!({"solver": "ode45", "rtol": 1e-3, "atol": 1e-6}),
            Solver::Dp45 => serde_json::json!({"solver": "dp45", "rtol": self.rtol, "atol": self.atol}),
            Solver::Dop853 => serde_json::json!({"solver": "dop853", "rtol": self.rtol, "atol": self.atol}),
            Solver::Rk4 => serde_json::json!({"solver": "rk4", "dt": self.dt}),
        }
    }

    /// [`SolverOpts::to_json`] as one line of text (`dop853, rtol 1e-9, atol 1e-12`).
    pub fn to_text(self) -> String {
        match self.solver {
            Solver::Ode45 => "ode45, rtol 1e-3, atol 1e-6".into(),
            Solver::Dp45 => format!("dp45, rtol {:e}, atol {:e}", self.rtol, self.atol),
            Solver::Dop853 => format!("dop853, rtol {:e}, atol {:e}", self.rtol, self.atol),
            Solver::Rk4 => format!("rk4, fixed step {:e}", self.dt),
        }
    }

    /// Checks the tolerances and the step.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [("--rtol", self.rtol), ("--atol", self.atol), ("--dt", self.dt)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(CliError::arg(
                    name,
                    format!("{v} is invalid: expected a finite number > 0"),
                ));
            }
        }
        Ok(())
    }
}

/// Runs `f` with the chosen integrator.
#[macro_export]
macro_rules! with_solver {
    ($opts:expr, |$s:ident| $body:expr) => {{
        let o: &$crate::rmrc::SolverOpts = &$opts;
        o.validate()?;
        match o.solver {
            $crate::rmrc::Solver::Ode45 => {
                let $s = brunovsky_ode::DormandPrince45::ode45();
                $body
            }
            $crate::rmrc::Solver::Dp45 => {
                let $s = brunovsky_ode::DormandPrince45::new(o.rtol, o.atol);
                $body
            }
            $crate::rmrc::Solver::Dop853 => {
                let $s = brunovsky_ode::Dop853::new(o.rtol, o.atol);
                $body
            }
            $crate::rmrc::Solver::Rk4 => {
                let $s = brunovsky_ode::Rk4::new(o.dt);
                $body
            }
        }
    }};
}

/// The RMRC laws by their command-line names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// `u = lambda J(q)^-1 (r_d - r)` (Whitney's RMRC).
    Jinv,
    /// `u = lambda J_d^-1 (r_d - r)`, `J_d = J(q_d)` constant.
    JdInv,
    /// `u = lambda J_d^T (r_d - r)`.
    JdT,
    /// The MATLAB code's ESM: `(J_d + J) \ (r_d - r) / 2` (this one gives the slides' printed numbers).
    EsmCode,
    /// The slide's ESM formula: `lambda ((J + J_d)/2)^-1 (r_d - r)`.
    EsmSlide,
    /// Damped least squares `J^T (J J^T + mu^2 I)^-1 (r_d - r)` with `--mu`.
    Dls,
    /// Truncated pseudo-inverse dropping singular values below `--sigma-min`.
    Svd,
}

/// The library method for a command-line method.
pub fn method(m: MethodArg, mu: f64, sigma_min: f64) -> RmrcMethod {
    match m {
        MethodArg::Jinv => RmrcMethod::JacobianInverse,
        MethodArg::JdInv => RmrcMethod::ConstantJdInverse,
        MethodArg::JdT => RmrcMethod::ConstantJdTranspose,
        MethodArg::EsmCode => RmrcMethod::EsmCode,
        MethodArg::EsmSlide => RmrcMethod::EsmSlide,
        MethodArg::Dls => RmrcMethod::DampedLeastSquares { mu },
        MethodArg::Svd => RmrcMethod::SvdThreshold { sigma_min },
    }
}

/// Options of `rmrc`.
pub struct RmrcOpts<'a> {
    /// The law.
    pub method: RmrcMethod,
    /// Initial configuration.
    pub q0: &'a str,
    /// Target position.
    pub target: &'a str,
    /// Gain.
    pub lambda: f64,
    /// Output times.
    pub tspan: &'a str,
    /// Link lengths.
    pub l1: f64,
    /// Link lengths.
    pub l2: f64,
    /// Integrator.
    pub solver: SolverOpts,
    /// Output format.
    pub format: Format,
}

/// Runs one RMRC simulation.
pub fn run_once(o: &RmrcOpts<'_>) -> Result<RmrcRun> {
    let q0 = args::vector_n("--q0", o.q0, 2)?;
    let rd = args::vector_n("--target", o.target, 2)?;
    let ts = args::tspan("--tspan", o.tspan)?;
    if !(o.lambda.is_finite() && o.lambda > 0.0) {
        return Err(CliError::arg(
            "--lambda",
            format!("{} is invalid: expected a finite gain > 0", o.lambda),
        ));
    }
    let arm = TwoLinkArm::with_lengths(o.l1, o.l2)?;
    let (q0, rd) = (Vector2::new(q0[0], q0[1]), Vector2::new(rd[0], rd[1]));
    let run = with_solver!(o.solver, |s| rmrc_run(
        &arm, o.method, &q0, &rd, o.lambda, &ts, &s
    )?);
    Ok(run)
}

/// Renders a run.
pub fn render(o: &RmrcOpts<'_>, run: &RmrcRun) -> Result<String> {
    Ok(match o.format {
        Format::Json => {
            let v = json!({
                "method": run.method.label(),
                "lambda": run.lambda,
                "sum_abs_q": run.sum_abs_q,
                "final_q": [run.q_final[0], run.q_final[1]],
                "final_error": run.final_error,
                "qd": [run.q_d[0], run.q_d[1]],
                "elbow_d": format!("{:?}", run.elbow_d),
                "min_sigma": run.min_sigma(),
                "peak_u": run.peak_rate(),
                "stats": { "steps": run.stats.steps, "rejected": run.stats.rejected, "rhs_evals": run.stats.rhs_evals },
                "outputs": run.t.len(),
                "integrator": o.solver.to_json(),
            });
            serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
        }
        Format::Csv => {
            let mut s = String::from("t,q1,q2,sigma_min,condition,V,u_norm\n");
            for ((t, q), l) in run.t.iter().zip(&run.q).zip(&run.log) {
                s.push_str(&format!(
                    "{t},{},{},{},{},{},{}\n",
                    q[0], q[1], l.sigma_min, l.condition, l.v, l.u_norm
                ));
            }
            s
        }
        Format::Text | Format::Markdown | Format::Latex => format!(
            "method {} (lambda = {})\nq_d = ({:.6}, {:.6}) [{:?} branch]\nsum |q1| = {:.6}, sum |q2| = {:.6} over {} output times\nfinal q = ({:.6}, {:.6}), final |r_d - r| = {:.3e}\nsmallest sigma(J) = {:.4e}; steps {}, rejected {}, f-evals {}\nintegrator: {}\n",
            run.method.label(),
            run.lambda,
            run.q_d[0],
            run.q_d[1],
            run.elbow_d,
            run.sum_abs_q[0],
            run.sum_abs_q[1],
            run.t.len(),
            run.q_final[0],
            run.q_final[1],
            run.final_error,
            run.min_sigma(),
            run.stats.steps,
            run.stats.rejected,
            run.stats.rhs_evals,
            o.solver.to_text()
        ),
    })
}
