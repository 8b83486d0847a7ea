//! `brunovsky check SYSTEM.toml CLAIMS.toml`: a user's hand-derived results,
//! claim by claim, against the derivation.
//!
//! The claims file (`systems/claims/README.md`) lists `[[claim]]` entries with
//! `what`, `equation`, `value` (and `k`, `fields`, `poles` where the claim
//! needs them), and a `[rename]` table mapping the author's symbols to the
//! system file's. By default the system's parameters are made symbolic, so
//! that symbolic claims are checked as formulas; `--numeric` keeps the file's
//! numbers.

use brunovsky_lie::Derivation;
use serde_json::{Value, json};

use crate::analyze::region_for;
use crate::error::{CliError, Result};
use crate::util::{Format, load};

pub use brunovsky_control::ClaimResult;
use brunovsky_control::{ClaimParams, ClaimsFile};

/// Checks every claim ([`brunovsky_control::check_claims`] over the
/// default region, 32 seeded samples); returns the results in file order.
pub fn check_claims(
    system: &str,
    claims_path: &str,
    numeric: bool,
) -> Result<(Vec<ClaimResult>, Derivation)> {
    let sys = load(system)?;
    if sys.m() != 1 {
        return Err(CliError::Analysis(format!(
            "{system}: `check` handles single-input systems; this one has {} inputs",
            sys.m()
        )));
    }
    let src = std::fs::read_to_string(claims_path).map_err(|e| CliError::File {
        path: claims_path.into(),
        message: format!("cannot read: {e}"),
    })?;
    let file = ClaimsFile::parse(&src, claims_path)?;
    let region = region_for(&sys, &[], None, 32, 1)?;
    let params = if numeric {
        ClaimParams::Numeric
    } else {
        ClaimParams::Symbolic
    };
    Ok(brunovsky_control::check_claims(&sys, &file, params, &region)?)
}

/// Renders the results; the exit status is 1 when any claim differs.
pub fn render(results: &[ClaimResult], format: Format) -> Result<String> {
    match format {
        Format::Json => {
            let v: Vec<Value> = results
                .iter()
                .map(|r| {
                    json!({
                        "name": r.name,
                        "equation": r.equation,
                        "holds": r.holds,
                        "difference": r.difference.iter().map(|(l, d)| json!({"element": l, "claimed_minus_derived": d})).collect::<Vec<_>>(),
                        "method": r.method,
                        "note": r.note,
                        "error": r.error,
                    })
                })
                .collect();
            let holds = results.iter().filter(|r| r.holds).count();
            let malformed = results.iter().filter(|r| r.error.is_some()).count();
            Ok(serde_json::to_string_pretty(&json!({
                "claims": v, "holds": holds, "differs": results.len() - holds - malformed, "malformed": malformed
            }))
            .unwrap_or_default()
                + "\n")
        }
        Format::Text | Format::Markdown => {
            let mut s = String::new();
            for r in results {
                if let Some(e) = &r.error {
                    s.push_str(&format!("MALFORMED  {e}\n"));
                    continue;
                }
                let status = if r.holds { "holds  " } else { "DIFFERS" };
                s.push_str(&format!(
                    "eq. ({:>7})  {:<22} {} ({})\n",
                    r.equation, r.name, status, r.method
                ));
                for (label, d) in &r.difference {
                    if label.is_empty() {
                        s.push_str(&format!("    claimed - derived = {d}\n"));
                    } else {
                        s.push_str(&format!("    {label}: claimed - derived = {d}\n"));
                    }
                }
            }
            let holds = results.iter().filter(|r| r.holds).count();
            let malformed = results.iter().filter(|r| r.error.is_some()).count();
            s.push_str(&format!(
                "{holds} of {} claims hold; {} differ{}\n",
                results.len(),
                results.len() - holds - malformed,
                if malformed > 0 {
                    format!("; {malformed} malformed (not checked)")
                } else {
                    String::new()
                }
            ));
            Ok(s)
        }
        _ => Err(CliError::arg("--format", "check writes text or json")),
    }
}
