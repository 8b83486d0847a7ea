//! `brunovsky linearize`: equilibria in a box, Jacobians, eigenvalues and
//! Lyapunov's indirect verdicts.

use brunovsky_control::lyapunov::{EquilibriumSearch, SearchBox, Stability, find_equilibria};
use serde_json::json;

use crate::args;
use crate::error::{CliError, Result};
use crate::util::{Format, load_file};

fn verdict(s: &Stability) -> &'static str {
    match s {
        Stability::ExponentiallyStable => "stable",
        Stability::Unstable => "unstable",
        _ => "inconclusive",
    }
}

/// Runs `linearize` on a system file.
pub fn run(system: &str, region_box: Option<&str>, input: Option<&str>, format: Format) -> Result<String> {
    let file = load_file(system)?;
    let sys = file.system;
    crate::util::require_numbers(&sys, "finding equilibria")?;
    let bounds = args::state_box_over("--box", region_box, &sys.states, &file.region)?;
    let u = match input {
        Some(text) => args::vector_n("--input", text, sys.m())?,
        None => vec![0.0; sys.m()],
    };
    let report = find_equilibria(&sys, &u, &SearchBox::new(bounds)?, &EquilibriumSearch::default())?;
    let names: Vec<&str> = sys.states.iter().map(|s| s.name()).collect();
    Ok(match format {
        Format::Json => {
            let eqs: Vec<_> = report
                .equilibria
                .iter()
                .map(|e| {
                    let a: Vec<Vec<f64>> = (0..e.jacobian.nrows())
                        .map(|i| e.jacobian.row(i).iter().copied().collect())
                        .collect();
                    json!({
                        "x": e.x,
                        "A": a,
                        "eigenvalues": e.eigenvalues.iter().map(|l| [l.re, l.im]).collect::<Vec<_>>(),
                        "verdict": verdict(&e.stability),
                        "residual": e.residual,
                        "zero_tol": e.zero_tol,
                    })
                })
                .collect();
            serde_json::to_string_pretty(&json!({
                "system": sys.name,
                "states": names,
                "input": u,
                "starts": report.starts,
                "complete": false,
                "note": "equilibria found from seeded Newton starts; the search is not a proof that none is missed",
                "equilibria": eqs,
            }))
            .unwrap_or_default()
                + "\n"
        }
        Format::Text | Format::Markdown => {
            let mut s = format!(
                "{}: {} equilibria found in the box ({} seeded Newton starts, input u = {:?}; the search is not a proof that none is missed)\n",
                sys.name,
                report.equilibria.len(),
                report.starts,
                u
            );
            for e in &report.equilibria {
                s.push_str(&format!(
                    "x = ({}): {}\n",
                    e.x.iter()
                        .map(|v| format!("{v:.6}"))
                        .collect::<Vec<_>>()
                        .join(", "),
                    verdict(&e.stability)
                ));
                for i in 0..e.jacobian.nrows() {
                    let row: Vec<String> = e.jacobian.row(i).iter().map(|v| format!("{v:>10.4}")).collect();
                    s.push_str(&format!("  A | {}\n", row.join(" ")));
                }
                let eig: Vec<String> = e
                    .eigenvalues
                    .iter()
                    .map(|l| format!("{:.6}{:+.6}i", l.re, l.im))
                    .collect();
                s.push_str(&format!("  eigenvalues: {}\n", eig.join(", ")));
            }
            if format == Format::Markdown {
                format!("# Equilibria of {}\n\n```text\n{s}```\n", sys.name)
            } else {
                s
            }
        }
        _ => {
            return Err(CliError::arg(
                "--format",
                "linearize writes text, json or markdown",
            ));
        }
    })
}
