//! Scaling benchmark families: `n`-state systems, written as
//! system-file text (the TOML format of `systems/README.md`), for timing how a
//! derivation grows with the state dimension.
//!
//! Every family is in strict-feedback form — `x_i'` depends on `x_1..x_(i+1)`
//! only, with a constant non-zero coefficient of `x_(i+1)` — the input enters
//! the last state, and the output is `x1`. So each one is feedback linearizable
//! with relative degree `n` (`L_g L_f^(n-1) h` is the product of those
//! coefficients times the input gain, never zero).
//!
//! | family | `x_i'`, `i < n` | `x_n'` |
//! |---|---|---|
//! | [`Family::TrigChain`] | `x_(i+1) + sin(x_i) cos(x_(i-1))/10` (`x_0` read as `x_1`) | `sin(x_n) cos(x_(n-1))/10 + u` |
//! | [`Family::PolyChain`] | `x_(i+1) + x_i^2/10` | `x_1 x_n/10 + (2 + x_1^2/10) u` |
//! | [`Family::PendulumChain`] | pendula coupled by springs, see [`Family::PendulumChain`] | |
//!
//! [`coupled_chains_text`] is the multi-input family: `m` trig chains of `k`
//! states, each with its own input and output, coupled cyclically through their
//! first states (no SymPy reference; `benches/mimo_scaling.rs` times it).
//!
//! The text is the single source: the Rust benchmark loads it with
//! [`parse_system`], and the SymPy reference (`benches/compare/sympy_scaling.py`)
//! reads the same files, so both derive the same system.
//!
//! ```
//! use brunovsky_plants::families::{Family, load_family, system_text};
//! let text = system_text(Family::TrigChain, 3).unwrap();
//! assert!(text.contains(r#"f = ["x2 + sin(x1)*cos(x1)/10""#));
//! let sys = load_family(Family::TrigChain, 3).unwrap();
//! assert_eq!(sys.n(), 3);
//! ```

use std::fmt;
use std::str::FromStr;

use brunovsky_lie::ControlAffine;

use crate::{PlantError, parse_system};

/// The smallest state dimension a family is defined for.
pub const MIN_N: usize = 2;

/// The largest state dimension a family generates (a guard against typos such
/// as `n = 1000`; the benchmark goes to 12).
pub const MAX_N: usize = 64;

/// A family of `n`-state single-input benchmark systems (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Family {
    /// `x_i' = x_(i+1) + sin(x_i) cos(x_(i-1))/10` for `i < n` (`x_0` read as
    /// `x_1`), `x_n' = sin(x_n) cos(x_(n-1))/10 + u`: trigonometric products of
    /// neighbours (the family of issue 13). `det M` is constant.
    TrigChain,
    /// `x_i' = x_(i+1) + x_i^2/10` for `i < n`,
    /// `x_n' = x_1 x_n/10 + (2 + x_1^2/10) u`: polynomial, with a state-dependent
    /// input gain that is never zero (`det M = ±(2 + x_1^2/10)^n` depends on the
    /// state, `beta = 1/(2 + x_1^2/10)`).
    PolyChain,
    /// A chain of `m = floor(n/2)` unit pendula (angle `x_(2k-1)`, velocity
    /// `x_(2k)`), each coupled to its neighbours by springs of stiffness `1/2`,
    /// the first also to a wall, with damping `1/10`:
    /// `x_(2k-1)' = x_(2k)`,
    /// `x_(2k)' = -sin(x_(2k-1)) - x_(2k)/10 + (x_(2k-3) - 2 x_(2k-1) + x_(2k+1))/2`
    /// (`x_(-1)` read as the wall, `0`). With `n` even the torque `u` acts on the
    /// last pendulum, which has no spring on its right
    /// (`x_n' = -sin(x_(n-1)) - x_n/10 + (x_(n-3) - x_(n-1))/2 + u`); with `n` odd
    /// the last state is the angle of a velocity-commanded servo at the end of the
    /// last spring, `x_n' = u`.
    PendulumChain,
}

impl Family {
    /// Every family, in the order the benchmark runs them.
    pub const ALL: [Family; 3] = [Family::TrigChain, Family::PolyChain, Family::PendulumChain];

    /// The family's name: `trig_chain`, `poly_chain` or `pendulum_chain`.
    pub fn name(self) -> &'static str {
        match self {
            Family::TrigChain => "trig_chain",
            Family::PolyChain => "poly_chain",
            Family::PendulumChain => "pendulum_chain",
        }
    }

    /// The family with this name (see [`Family::name`]), if any.
    pub fn from_name(name: &str) -> Option<Family> {
        Family::ALL.into_iter().find(|f| f.name() == name)
    }

    /// One line describing the family.
    pub fn description(self) -> &'static str {
        match self {
            Family::TrigChain => {
                "strict-feedback chain: x_i' = x_(i+1) + sin(x_i) cos(x_(i-1))/10, x_n' = sin(x_n) cos(x_(n-1))/10 + u"
            }
            Family::PolyChain => {
                "strict-feedback chain: x_i' = x_(i+1) + x_i^2/10, x_n' = x_1 x_n/10 + (2 + x_1^2/10) u"
            }
            Family::PendulumChain => {
                "pendula coupled by springs (angle, velocity pairs), torque on the last one (n even) or a velocity-commanded servo at the end of the chain (n odd)"
            }
        }
    }

    /// The drift `f` and the input column `g` as expression strings over
    /// `x1..xn` (no parameters; rational constants only, so the text parses to
    /// exact numbers in both brunovsky and SymPy).
    ///
    /// # Errors
    /// [`PlantError::InvalidParameter`] when `n` is outside [`MIN_N`]`..=`[`MAX_N`].
    pub fn fields(self, n: usize) -> Result<(Vec<String>, Vec<String>), PlantError> {
        if !(MIN_N..=MAX_N).contains(&n) {
            return Err(PlantError::InvalidParameter {
                plant: self.name(),
                name: "n",
                value: n as f64,
                expected: "a state dimension from 2 to 64",
            });
        }
        let x = |i: usize| format!("x{i}");
        let mut f = Vec::with_capacity(n);
        let mut g = vec!["0".to_string(); n];
        match self {
            Family::TrigChain => {
                for i in 1..=n {
                    let prev = x(if i == 1 { 1 } else { i - 1 });
                    let trig = format!("sin({})*cos({prev})/10", x(i));
                    f.push(if i < n {
                        format!("{} + {trig}", x(i + 1))
                    } else {
                        trig
                    });
                }
                g[n - 1] = "1".into();
            }
            Family::PolyChain => {
                for i in 1..n {
                    f.push(format!("{} + {}^2/10", x(i + 1), x(i)));
                }
                f.push(format!("x1*{}/10", x(n)));
                g[n - 1] = "2 + x1^2/10".into();
            }
            Family::PendulumChain => {
                for i in 1..=n {
                    if i % 2 == 1 {
                        // an angle: its rate is the velocity, or the servo's command
                        f.push(if i < n { x(i + 1) } else { "0".into() });
                        continue;
                    }
                    // a velocity: gravity, damping, springs to the neighbours
                    let angle = x(i - 1);
                    // the first pendulum's left spring is to the wall (angle 0)
                    let springs = match (i >= 4, i < n) {
                        (true, true) => format!(" + ({} - 2*{angle} + {})/2", x(i - 3), x(i + 1)),
                        (true, false) => format!(" + ({} - {angle})/2", x(i - 3)),
                        (false, true) => format!(" + ({} - 2*{angle})/2", x(i + 1)),
                        (false, false) => format!(" - {angle}/2"),
                    };
                    f.push(format!("-sin({angle}) - {}/10{springs}", x(i)));
                }
                g[n - 1] = "1".into();
            }
        }
        Ok((f, g))
    }
}

impl fmt::Display for Family {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Family {
    type Err = PlantError;

    /// Parses a family name (see [`Family::name`]).
    fn from_str(s: &str) -> Result<Self, PlantError> {
        Family::from_name(s).ok_or_else(|| PlantError::UnknownFamily {
            name: s.to_string(),
            known: Family::ALL
                .iter()
                .map(|f| f.name())
                .collect::<Vec<_>>()
                .join(", "),
        })
    }
}

fn quoted(items: &[String]) -> String {
    let q: Vec<String> = items.iter().map(|s| format!("\"{s}\"")).collect();
    format!("[{}]", q.join(", "))
}

/// The system-file text (TOML, `systems/README.md`) of `family` with `n` states
/// `x1..xn`, input `u` and output `x1`.
///
/// # Errors
/// [`PlantError::InvalidParameter`] when `n` is outside [`MIN_N`]`..=`[`MAX_N`].
pub fn system_text(family: Family, n: usize) -> Result<String, PlantError> {
    let (f, g) = family.fields(n)?;
    let states: Vec<String> = (1..=n).map(|i| format!("x{i}")).collect();
    Ok(format!(
        "# Generated by brunovsky_plants::families::system_text({family:?}, {n}).\n\
         name        = \"{name} (n = {n})\"\n\
         description = \"{desc}\"\n\
         states      = {states}\n\
         inputs      = [\"u\"]\n\
         output      = \"x1\"\n\
         \n\
         [dynamics]\n\
         f = {f}\n\
         g = {g}\n",
        name = family.name(),
        desc = family.description(),
        states = quoted(&states),
        f = quoted(&f),
        g = quoted(&g),
    ))
}

/// The file name the benchmark writes `family` with `n` states to:
/// `{family}_n{n}.toml` (e.g. `trig_chain_n5.toml`).
pub fn file_name(family: Family, n: usize) -> String {
    format!("{}_n{n}.toml", family.name())
}

/// `family` with `n` states as a [`ControlAffine`], through the system-file
/// loader ([`parse_system`] of [`system_text`]).
///
/// # Errors
/// [`PlantError::InvalidParameter`] when `n` is outside [`MIN_N`]`..=`[`MAX_N`];
/// a [`PlantError::SystemFile`] would be a bug in the generator.
pub fn load_family(family: Family, n: usize) -> Result<ControlAffine, PlantError> {
    let text = system_text(family, n)?;
    parse_system(&text, &file_name(family, n))
}

/// The most chains (inputs) [`coupled_chains_text`] generates.
pub const MAX_CHAINS: usize = 8;

/// The system-file text of the multi-input scaling family: `m` trig chains
/// ([`Family::TrigChain`]) of `k` states each, `n = m k` states `x{c}_{i}`
/// (chain `c`, place `i`), input `u{c}` entering the last state of chain `c`,
/// outputs `x{c}_1`, and each chain's first rate coupled to the next chain's
/// first state (cyclically):
///
/// `x{c}_i' = x{c}_(i+1) + sin(x{c}_i) cos(x{c}_(i-1))/10` for `i < k`, with
/// `x{c}_0` read as `x{c+1}_1`, and `x{c}_k' = sin(x{c}_k) cos(x{c}_(k-1))/10 + u{c}`.
///
/// Every output has relative degree `k` and the decoupling matrix is the
/// identity, so the system is feedback linearizable with controllability
/// indices `(k, ..., k)`: the columns `ad_f^j g_c`, `j < k`, reach rank `n` and
/// the later ones of the full controllability matrix (up to `j = n - 1`) are
/// not needed. The benchmark `benches/mimo_scaling.rs` times the multi-input
/// analysis on it.
///
/// # Errors
/// [`PlantError::InvalidParameter`] when `m` is outside `2..=`[`MAX_CHAINS`]
/// or `k` outside `1..=`[`MAX_N`]` / m`.
pub fn coupled_chains_text(m: usize, k: usize) -> Result<String, PlantError> {
    let plant = "coupled_chains";
    if !(2..=MAX_CHAINS).contains(&m) {
        return Err(PlantError::InvalidParameter {
            plant,
            name: "m",
            value: m as f64,
            expected: "a number of chains (inputs) from 2 to 8",
        });
    }
    if k == 0 || m * k > MAX_N {
        return Err(PlantError::InvalidParameter {
            plant,
            name: "k",
            value: k as f64,
            expected: "a chain length from 1 with at most 64 states in all (m k <= 64)",
        });
    }
    let x = |c: usize, i: usize| format!("x{c}_{i}");
    let mut states = Vec::with_capacity(m * k);
    let mut f = Vec::with_capacity(m * k);
    let mut g = Vec::with_capacity(m);
    for c in 1..=m {
        for i in 1..=k {
            states.push(x(c, i));
            let prev = if i == 1 { x(c % m + 1, 1) } else { x(c, i - 1) };
            let trig = format!("sin({})*cos({prev})/10", x(c, i));
            f.push(if i < k {
                format!("{} + {trig}", x(c, i + 1))
            } else {
                trig
            });
        }
        let mut col = vec!["0".to_string(); m * k];
        col[c * k - 1] = "1".into();
        g.push(quoted(&col));
    }
    let inputs: Vec<String> = (1..=m).map(|c| format!("u{c}")).collect();
    let outputs: Vec<String> = (1..=m).map(|c| x(c, 1)).collect();
    Ok(format!(
        "# Generated by brunovsky_plants::families::coupled_chains_text({m}, {k}).\n\
         name        = \"coupled_chains (m = {m}, k = {k})\"\n\
         description = \"{m} trig chains of {k} states, each input at the end of its chain, \
         each chain's first rate coupled to the next chain's first state\"\n\
         states      = {states}\n\
         inputs      = {inputs}\n\
         output      = {outputs}\n\
         \n\
         [dynamics]\n\
         f = {f}\n\
         g = [\n  {g},\n]\n",
        states = quoted(&states),
        inputs = quoted(&inputs),
        outputs = quoted(&outputs),
        f = quoted(&f),
        g = g.join(",\n  "),
    ))
}

/// [`coupled_chains_text`]`(m, k)` as a [`ControlAffine`] (through [`parse_system`]).
///
/// # Errors
/// As [`coupled_chains_text`].
pub fn load_coupled_chains(m: usize, k: usize) -> Result<ControlAffine, PlantError> {
    let text = coupled_chains_text(m, k)?;
    parse_system(&text, &format!("coupled_chains_m{m}_k{k}.toml"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use brunovsky_sym::Expr;

    #[test]
    fn every_family_parses_for_n_2_to_12_with_n_states_one_input_output_x1() {
        for family in Family::ALL {
            for n in 2..=12 {
                let sys = load_family(family, n).unwrap_or_else(|e| panic!("{family} n = {n}: {e}"));
                assert_eq!(sys.n(), n, "{family} n = {n}");
                assert_eq!(sys.m(), 1, "{family} n = {n}");
                assert_eq!(sys.f().len(), n);
                assert_eq!(sys.g()[0].len(), n);
                let names: Vec<&str> = sys.states().iter().map(|s| s.name()).collect();
                let want: Vec<String> = (1..=n).map(|i| format!("x{i}")).collect();
                assert_eq!(names, want);
                assert_eq!(sys.outputs().len(), 1);
                assert_eq!(sys.outputs()[0], Expr::symbol(&sys.states()[0]));
                assert!(sys.params().is_empty());
                // the input enters the last state only
                for (i, gi) in sys.g()[0].iter().enumerate() {
                    assert_eq!(gi.is_exact_zero(), i + 1 < n, "{family} n = {n}: g[{i}]");
                }
            }
        }
    }

    #[test]
    fn strict_feedback_form_each_rate_depends_on_states_up_to_the_next() {
        for family in Family::ALL {
            for n in 2..=8 {
                let sys = load_family(family, n).unwrap();
                for (i, fi) in sys.f().iter().enumerate() {
                    for s in fi.free_symbols() {
                        let j = sys.states().iter().position(|x| *x == s).unwrap();
                        assert!(j <= i + 1, "{family} n = {n}: f[{i}] uses x{}", j + 1);
                    }
                }
                for s in sys.g()[0][n - 1].free_symbols() {
                    assert_eq!(s.name(), "x1", "{family}: the input gain depends on x1 only");
                }
            }
        }
    }

    #[test]
    fn the_trig_chain_is_the_issue_family() {
        let (f, g) = Family::TrigChain.fields(4).unwrap();
        assert_eq!(
            f,
            [
                "x2 + sin(x1)*cos(x1)/10",
                "x3 + sin(x2)*cos(x1)/10",
                "x4 + sin(x3)*cos(x2)/10",
                "sin(x4)*cos(x3)/10",
            ]
        );
        assert_eq!(g, ["0", "0", "0", "1"]);
    }

    #[test]
    fn pendulum_chain_pairs_angles_and_velocities() {
        let (f, g) = Family::PendulumChain.fields(5).unwrap();
        assert_eq!(
            f,
            [
                "x2",
                "-sin(x1) - x2/10 + (x3 - 2*x1)/2",
                "x4",
                "-sin(x3) - x4/10 + (x1 - 2*x3 + x5)/2",
                "0",
            ]
        );
        assert_eq!(g, ["0", "0", "0", "0", "1"]);
        let (f, _) = Family::PendulumChain.fields(4).unwrap();
        assert_eq!(f[3], "-sin(x3) - x4/10 + (x1 - x3)/2");
        let (f, _) = Family::PendulumChain.fields(2).unwrap();
        assert_eq!(f, ["x2", "-sin(x1) - x2/10 - x1/2"]);
    }

    #[test]
    fn coupled_chains_have_m_inputs_at_the_chain_ends_and_the_cyclic_coupling() {
        let text = coupled_chains_text(3, 2).unwrap();
        assert!(text.contains(r#"f = ["x1_2 + sin(x1_1)*cos(x2_1)/10", "sin(x1_2)*cos(x1_1)/10", "x2_2 + sin(x2_1)*cos(x3_1)/10""#), "{text}");
        // the last chain couples back to the first
        assert!(
            text.contains(r#""x3_2 + sin(x3_1)*cos(x1_1)/10", "sin(x3_2)*cos(x3_1)/10"]"#),
            "{text}"
        );
        assert!(
            text.contains(r#"output      = ["x1_1", "x2_1", "x3_1"]"#),
            "{text}"
        );
        for (m, k) in [(2, 1), (2, 3), (3, 4), (4, 3), (2, 6)] {
            let sys = load_coupled_chains(m, k).unwrap_or_else(|e| panic!("m = {m}, k = {k}: {e}"));
            assert_eq!((sys.n(), sys.m()), (m * k, m));
            assert_eq!(sys.outputs().len(), m);
            for (c, gc) in sys.g().iter().enumerate() {
                for (i, gi) in gc.iter().enumerate() {
                    assert_eq!(
                        gi.is_exact_zero(),
                        i != c * k + k - 1,
                        "m = {m}, k = {k}: g{}[{i}]",
                        c + 1
                    );
                }
            }
            assert_eq!(sys.outputs()[1], Expr::symbol(&sys.states()[k]));
        }
        for (m, k) in [(1, 3), (MAX_CHAINS + 1, 2), (2, 0), (4, 17)] {
            assert!(
                matches!(
                    coupled_chains_text(m, k),
                    Err(PlantError::InvalidParameter { .. })
                ),
                "m = {m}, k = {k}"
            );
        }
    }

    #[test]
    fn names_round_trip_and_bad_input_is_an_error() {
        for family in Family::ALL {
            assert_eq!(family.name().parse::<Family>().unwrap(), family);
            assert_eq!(family.to_string(), family.name());
        }
        let e = "trig".parse::<Family>().unwrap_err().to_string();
        assert!(e.contains("trig_chain, poly_chain, pendulum_chain"), "{e}");
        for n in [0, 1, MAX_N + 1] {
            assert!(matches!(
                system_text(Family::PolyChain, n),
                Err(PlantError::InvalidParameter { name: "n", .. })
            ));
        }
        assert_eq!(file_name(Family::TrigChain, 5), "trig_chain_n5.toml");
    }
}
