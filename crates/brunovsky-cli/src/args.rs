//! Parsing of numeric arguments: numbers and `pi` expressions (`pi/8`),
//! comma-separated vectors, boxes `q2=-3.14..3.14,w1=-5..5`, time spans
//! `0:0.1:20` (MATLAB's colon).

use std::collections::HashMap;

use brunovsky_sym::Symbol;

use crate::error::{CliError, Result};

/// A number written as an expression of constants: `0.5`, `-pi/8`, `2*pi/3`, `1e-3`.
pub fn number(arg: &str, text: &str) -> Result<f64> {
    if text.trim().is_empty() {
        return Err(CliError::arg(
            arg,
            "a number is empty; expected a number or pi expression such as `0.5` or `-pi/8`",
        ));
    }
    let e = brunovsky_sym::parse(text.trim())
        .map_err(|err| CliError::arg(arg, format!("`{text}` is not a number or pi expression ({err})")))?;
    if let Some(s) = e.free_symbols().into_iter().next() {
        return Err(CliError::arg(
            arg,
            format!("`{text}` uses the name `{s}`; only numbers, pi and + - * / ^ are allowed"),
        ));
    }
    let v = e
        .eval(&HashMap::new())
        .map_err(|err| CliError::arg(arg, format!("`{text}` cannot be evaluated ({err})")))?;
    if !v.is_finite() {
        return Err(CliError::arg(arg, format!("`{text}` = {v} is not finite")));
    }
    Ok(v)
}

/// A comma-separated list of numbers (`pi/6,pi/3,1,2`).
pub fn vector(arg: &str, text: &str) -> Result<Vec<f64>> {
    if text.trim().is_empty() {
        return Err(CliError::arg(
            arg,
            "empty list; expected comma-separated numbers like `0,pi/2`",
        ));
    }
    text.split(',').map(|p| number(arg, p)).collect()
}

/// A list of exactly `n` numbers.
pub fn vector_n(arg: &str, text: &str, n: usize) -> Result<Vec<f64>> {
    let v = vector(arg, text)?;
    if v.len() != n {
        return Err(CliError::arg(
            arg,
            format!("expected {n} comma-separated numbers, got {}", v.len()),
        ));
    }
    Ok(v)
}

/// Default interval of a state that `--box` does not mention.
pub const DEFAULT_INTERVAL: (f64, f64) = (-2.0, 2.0);

/// A box over the named states: `name=lo..hi` entries separated by commas, over a
/// base box: a state not named in `text` gets its interval in
/// `base` (a system file's `[region]`) when there is one, else [`DEFAULT_INTERVAL`].
pub fn state_box_over(
    arg: &str,
    text: Option<&str>,
    states: &[Symbol],
    base: &[Option<(f64, f64)>],
) -> Result<Vec<(f64, f64)>> {
    let mut bounds: Vec<(f64, f64)> = (0..states.len())
        .map(|i| base.get(i).copied().flatten().unwrap_or(DEFAULT_INTERVAL))
        .collect();
    let Some(text) = text else { return Ok(bounds) };
    for entry in text.split(',').filter(|e| !e.trim().is_empty()) {
        let (name, range) = entry.split_once('=').ok_or_else(|| {
            CliError::arg(
                arg,
                format!("`{entry}`: expected `state=lo..hi`, e.g. `q2=-3.14..3.14`"),
            )
        })?;
        let name = name.trim();
        let i = states.iter().position(|s| s.name() == name).ok_or_else(|| {
            let names: Vec<&str> = states.iter().map(|s| s.name()).collect();
            CliError::arg(
                arg,
                format!("`{name}` is not a state; the states are {}", names.join(", ")),
            )
        })?;
        let (lo, hi) = range
            .split_once("..")
            .ok_or_else(|| CliError::arg(arg, format!("`{entry}`: expected `lo..hi`, e.g. `-pi..pi`")))?;
        for (which, bound) in [("lower", lo), ("upper", hi)] {
            if bound.trim().is_empty() {
                return Err(CliError::arg(
                    arg,
                    format!(
                        "`{entry}`: the {which} bound of `{name}` is empty; expected `lo..hi`, e.g. `{name}=-pi..pi`"
                    ),
                ));
            }
        }
        let (lo, hi) = (number(arg, lo)?, number(arg, hi)?);
        if lo > hi {
            return Err(CliError::arg(
                arg,
                format!(
                    "`{entry}`: lower bound {} exceeds upper bound {}",
                    crate::util::num(lo),
                    crate::util::num(hi)
                ),
            ));
        }
        bounds[i] = (lo, hi);
    }
    Ok(bounds)
}

/// A MATLAB colon span `start:step:stop` (or `start:stop` with step 1), or a
/// comma-separated list of strictly increasing times.
pub fn tspan(arg: &str, text: &str) -> Result<Vec<f64>> {
    let parts: Vec<&str> = text.split(':').collect();
    let ts = match parts.len() {
        1 => vector(arg, text)?,
        2 | 3 => {
            let start = number(arg, parts[0])?;
            let (step, stop) = if parts.len() == 3 {
                (number(arg, parts[1])?, number(arg, parts[2])?)
            } else {
                (1.0, number(arg, parts[1])?)
            };
            // MATLAB's count and ends, each point the decimal meant (7.8, not 78 * 0.1)
            brunovsky_ode::decimal_colon(start, step, stop)
                .map_err(|e| CliError::arg(arg, format!("`{text}`: {e}")))?
        }
        _ => {
            return Err(CliError::arg(
                arg,
                format!("`{text}`: expected `start:step:stop`, e.g. `0:0.1:20`"),
            ));
        }
    };
    if ts.len() < 2 {
        return Err(CliError::arg(
            arg,
            format!("`{text}` gives {} time(s); at least 2 are needed", ts.len()),
        ));
    }
    if let Some(w) = ts.windows(2).find(|w| w[1] <= w[0]) {
        return Err(CliError::arg(
            arg,
            format!(
                "times must increase strictly; {} is followed by {}",
                crate::util::num(w[0]),
                crate::util::num(w[1])
            ),
        ));
    }
    Ok(ts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pi_expressions_evaluate() {
        assert!((number("--q0", "pi/8").unwrap() - std::f64::consts::PI / 8.0).abs() < 1e-15);
        assert_eq!(number("--x", "-2*3").unwrap(), -6.0);
        assert!(number("--x", "q1").unwrap_err().to_string().contains("q1"));
        assert!(number("--x", "1/0").is_err());
    }

    #[test]
    fn boxes_name_states() {
        let s = vec![Symbol::new("q1"), Symbol::new("q2")];
        let b = state_box_over("--box", Some("q2=-pi..pi"), &s, &[]).unwrap();
        assert_eq!(b[0], DEFAULT_INTERVAL);
        assert!((b[1].1 - std::f64::consts::PI).abs() < 1e-15);
        let e = state_box_over("--box", Some("w9=0..1"), &s, &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains("w9") && e.contains("q1, q2"), "{e}");
        assert!(state_box_over("--box", Some("q1=1..0"), &s, &[]).is_err());
        // an empty bound is named, not quoted as the empty string
        let e = state_box_over("--box", Some("q1=0.5.."), &s, &[])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("upper bound of `q1` is empty") && !e.contains("``"),
            "{e}"
        );
        let e = state_box_over("--box", Some("q2=..1"), &s, &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains("lower bound of `q2` is empty"), "{e}");
        let e = vector("--x0", "0,,1").unwrap_err().to_string();
        assert!(e.contains("empty") && !e.contains("``"), "{e}");
        // a file's region is the base; --box entries replace it state by state
        let b = state_box_over(
            "--box",
            Some("q2=0..1"),
            &s,
            &[Some((-4.0, 4.0)), Some((-1.0, 1.0))],
        )
        .unwrap();
        assert_eq!(b, vec![(-4.0, 4.0), (0.0, 1.0)]);
        assert_eq!(
            state_box_over("--box", None, &s, &[None, Some((-1.0, 1.0))]).unwrap()[0],
            DEFAULT_INTERVAL
        );
    }

    #[test]
    fn tspans_follow_matlab_colon() {
        let t = tspan("--tspan", "0:0.1:20").unwrap();
        assert_eq!(t.len(), 201);
        assert_eq!(t[78].to_string(), "7.8");
        assert!(tspan("--tspan", "1,0.5").is_err());
        assert!(tspan("--tspan", "0").is_err());
    }
}
