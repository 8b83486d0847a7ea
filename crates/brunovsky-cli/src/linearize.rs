//! `brunovsky linearize`: equilibria in a box, Jacobians, eigenvalues and
//! Lyapunov's indirect verdicts.

use brunovsky_control::{
    CertifiedEquilibria, CertifyOptions, DEFAULT_ZERO_RTOL, Equilibrium, EquilibriumSearch, SearchBox,
    Stability, Unresolved, certify_equilibria, find_equilibria, linearize_at,
};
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
    let bounds = args::state_box_over("--box", region_box, sys.states(), &file.region)?;
    let u = match input {
        Some(text) => args::vector_n("--input", text, sys.m())?,
        None => vec![0.0; sys.m()],
    };
    // a model undefined everywhere (a zero denominator for the parameter values) or on the whole
    // box has no equilibria to find: say so before searching
    brunovsky_lie::check_domain(&sys, &brunovsky_lie::Region::new(bounds.clone())?)?;
    let search_box = SearchBox::new(bounds)?;
    let report = find_equilibria(&sys, &u, &search_box, &EquilibriumSearch::default())?;
    let cert = certify_equilibria(&sys, &u, &search_box, &CertifyOptions::default())?;
    let equilibria = merge(&sys, &u, report.equilibria.clone(), &cert)?;
    let complete = cert.complete();
    // listed undecided boxes that meet the hull of a family of equilibria found by the search
    let meets = |b: &[(f64, f64)], h: &[(f64, f64)]| b.iter().zip(h).all(|(x, y)| x.0 <= y.1 && y.0 <= x.1);
    let on_families = cert
        .unresolved
        .iter()
        .filter(|b| report.families.iter().any(|f| meets(&b.bounds, &f.hull)))
        .count();
    let method = if complete { "certified" } else { "sampled" };
    let note = if complete {
        format!(
            "every equilibrium in the box is certified unique in its sub-box by interval Newton (Krawczyk) with bisection over {} boxes: no other equilibrium lies in the box",
            cert.boxes_examined
        )
    } else {
        format!(
            "{} equilibria certified by interval Newton (Krawczyk); {} boxes were not decided ({}{}), so the list may be incomplete there; the rest come from seeded Newton starts",
            cert.equilibria.len(),
            cert.unresolved_count,
            unresolved_text(&cert),
            if on_families > 0 {
                format!(
                    "; {on_families} of the {} listed meet a continuum of equilibria",
                    cert.unresolved.len()
                )
            } else {
                String::new()
            }
        )
    };
    let names: Vec<&str> = sys.states().iter().map(|s| s.name()).collect();
    Ok(match format {
        Format::Json => {
            let eqs: Vec<_> = equilibria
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
                        "method": if e.certified_in.is_some() { "certified" } else { "sampled" },
                        "unique_in": e.certified_in,
                    })
                })
                .collect();
            serde_json::to_string_pretty(&json!({
                "system": sys.name(),
                "states": names,
                "input": u,
                "starts": report.starts,
                "complete": complete,
                "method": method,
                "note": note,
                "boxes_examined": cert.boxes_examined,
                "unresolved_count": cert.unresolved_count,
                "unresolved_listed_on_families": on_families,
                "unresolved": cert.unresolved.iter().map(|b| json!({
                    "bounds": b.bounds, "why": why_text(b.why),
                })).collect::<Vec<_>>(),
                "families": report.families.iter().map(|f| json!({
                    "dimension": f.dimension, "jacobian_rank": f.jacobian_rank,
                    "members": f.members.len(), "hull": f.hull, "tangent": f.tangent,
                    "representative": f.members[0],
                })).collect::<Vec<_>>(),
                "rejected_near_poles": report.rejected_near_poles,
                "equilibria": eqs,
            }))
            .unwrap_or_default()
                + "\n"
        }
        Format::Text | Format::Markdown => {
            let mut s = format!(
                "{}: {} equilibria in the box (input u = {:?}; {method}: {note})\n",
                sys.name(),
                equilibria.len(),
                u
            );
            for f in &report.families {
                s.push_str(&format!(
                    "a continuum of equilibria of dimension {} (rank J = {}), {} Newton roots on it, spanning {} (through x = ({}))\n",
                    f.dimension,
                    f.jacobian_rank,
                    f.members.len(),
                    f.hull
                        .iter()
                        .zip(&names)
                        .map(|((l, h), n)| format!("{n} in [{l:.6}, {h:.6}]"))
                        .collect::<Vec<_>>()
                        .join(", "),
                    f.members[0].iter().map(|v| format!("{v:.6}")).collect::<Vec<_>>().join(", ")
                ));
            }
            if !report.rejected_near_poles.is_empty() {
                s.push_str(&format!(
                    "{} Newton points next to a pole of f (f undefined within 1e-6) rejected: not equilibria\n",
                    report.rejected_near_poles.len()
                ));
            }
            for e in &equilibria {
                s.push_str(&format!(
                    "x = ({}): {} ({})\n",
                    e.x.iter()
                        .map(|v| format!("{v:.6}"))
                        .collect::<Vec<_>>()
                        .join(", "),
                    verdict(&e.stability),
                    if e.certified_in.is_some() {
                        "certified unique in its box"
                    } else {
                        "found by Newton, not certified"
                    }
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
                format!("# Equilibria of {}\n\n```text\n{s}```\n", sys.name())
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

/// The search's equilibria with the certified ones: a Newton root inside a certified
/// equilibrium's uniqueness box is that equilibrium (marked certified); a certified one that
/// Newton missed is linearized at the midpoint of its enclosure. Sorted lexicographically.
fn merge(
    sys: &brunovsky_lie::ControlAffine,
    u: &[f64],
    mut found: Vec<Equilibrium>,
    cert: &CertifiedEquilibria,
) -> Result<Vec<Equilibrium>> {
    let inside = |x: &[f64], b: &[(f64, f64)]| x.iter().zip(b).all(|(v, (l, h))| l <= v && v <= h);
    for c in &cert.equilibria {
        match found.iter_mut().find(|e| inside(&e.x, &c.unique_in)) {
            Some(e) => e.certified_in = Some(c.unique_in.clone()),
            None => {
                // the enclosure is tight (rounding level): F at its midpoint is at rounding level too
                let mut e = linearize_at(sys, &c.x, u, 1e-8, DEFAULT_ZERO_RTOL)?;
                e.certified_in = Some(c.unique_in.clone());
                found.push(e);
            }
        }
    }
    found.sort_by(|a, b| {
        a.x.iter()
            .zip(&b.x)
            .map(|(p, q)| p.total_cmp(q))
            .find(|o| o.is_ne())
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    Ok(found)
}

fn why_text(w: Unresolved) -> &'static str {
    match w {
        Unresolved::Undefined => "f may be undefined there (a pole or a domain boundary)",
        Unresolved::Indeterminate => {
            "neither excluded nor certified at the minimum width (a singular Jacobian)"
        }
        Unresolved::Budget => "the budget of boxes ran out",
        Unresolved::OnBoundary => "an equilibrium on the boundary of the box",
    }
}

/// Counts of the unresolved boxes by reason, in words.
fn unresolved_text(c: &CertifiedEquilibria) -> String {
    let mut parts = vec![];
    for w in [
        Unresolved::Undefined,
        Unresolved::Indeterminate,
        Unresolved::Budget,
        Unresolved::OnBoundary,
    ] {
        let k = c.unresolved.iter().filter(|b| b.why == w).count();
        if k > 0 {
            parts.push(format!("{k} listed: {}", why_text(w)));
        }
    }
    parts.join("; ")
}
