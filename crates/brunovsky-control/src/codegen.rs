//! Generated source for deployment: the feedback-linearizing controller
//! $u(x) = \alpha(x) + \beta(x)\,k^\top T(x)$, the transformation $z = T(x)$ and the plant's
//! $f(x)$, $g(x)$ of a single-input system as self-contained, allocation-free C99 or Rust.
//!
//! [`generate`] derives the tuple (brunovsky-lie's [`FeedbackLinearization`]), compiles
//! each function into one straight-line program over the states, the system's parameters and
//! the gains (so common subexpressions are computed once), and prints it with
//! [`brunovsky_sym::Compiled::to_source`]. The parameters and the gain $k$ are named constants
//! at the top of the file (change them there without regenerating: the code reads them, it does
//! not fold them), and a comment block summarises the derivation (states, output, relative
//! degree, poles, gains, the singular set $L_g L_f^{n-1} h = 0$ where $u$ is undefined).
//!
//! - **C** ([`Lang::C`]): C99 with `math.h` only;
//!   `void PREFIX_u(const double *x, double *u)` (1 entry),
//!   `void PREFIX_T(const double *x, double *z)` ($n$),
//!   `void PREFIX_f(const double *x, double *f)` ($n$),
//!   `void PREFIX_g(const double *x, double *g)` ($n$: the input field), constants
//!   `PREFIX_P_<name>` and `PREFIX_K[n]`, and `PREFIX_STATES`, `PREFIX_INPUTS`.
//!   Compile without contraction (`-ffp-contract=off`, the default of `-std=c99`; no
//!   `-ffast-math`) to round as the library does.
//! - **Rust** ([`Lang::Rust`]): code that uses nothing outside `core`: no `std`, no
//!   allocation, no `libm`. It compiles inside a `#![no_std]` crate and is meant to be a module
//!   (`mod controller;`, or `mod controller { include!(concat!(env!("OUT_DIR"), "/controller.rs")); }`
//!   from a `build.rs`). The functions are `pub fn u<M: Math>(x: &[f64; N]) -> [f64; 1]`,
//!   `t`, `f`, `g` (each `-> [f64; N]`), generic over a small `Math` trait defined in the file
//!   (`sin`, `cos`, `tan`, `exp`, `ln`, `powf`, `sqrt`; `sin_cos` has a default): the caller
//!   supplies the math, from `std` (`x.sin()`, then the results equal the library's bit for bit)
//!   or from `libm` or a vendor library on a microcontroller. Constants `P_<name>`, `K`,
//!   `STATES`, `INPUTS`.
//!
//! Outside the domain (on the singular set, `ln` of a negative number) the functions return
//! IEEE infinities or NaN, as the library's compiled evaluators do; they never panic.
//!
//! Multi-input systems are refused ([`ControlError::Shape`]): the library derives no
//! multi-input state-feedback law to emit.
//!
//! # Examples
//! A `build.rs` writes the controller of a system file into `OUT_DIR`:
//! ```
//! use brunovsky_control::{CodegenOptions, Placement, generate};
//! use brunovsky_control::Complex64;
//! use brunovsky_plants::FlexibleJoint;
//! use brunovsky_sym::Lang;
//! let sys = FlexibleJoint::default().control_affine();
//! let poles = vec![Complex64::new(-1.0, 2.0), Complex64::new(-1.0, -2.0), Complex64::new(-3.0, 0.0), Complex64::new(-4.0, 0.0)];
//! let opts = CodegenOptions { lang: Lang::C, prefix: Some("fj".into()) };
//! let c = generate(&sys, &sys.outputs()[0], &Placement::Poles(poles), &opts).unwrap();
//! assert!(c.contains("void fj_u(const double *x, double *u)"));
//! assert!(c.contains("void fj_T(const double *x, double *z)"));
//! // in build.rs: std::fs::write(Path::new(&std::env::var("OUT_DIR")?).join("fj.c"), c)?;
//! let rust = generate(&sys, &sys.outputs()[0], &Placement::Gains(vec![-24.0, -50.0, -35.0, -10.0]),
//!     &CodegenOptions { lang: Lang::Rust, prefix: None }).unwrap();
//! assert!(rust.contains("pub fn u<M: Math>(x: &[f64; 4]) -> [f64; 1]"));
//! assert!(rust.contains("pub const K: [f64; 4] = [-2.4"));
//! ```

use std::collections::HashSet;
use std::fmt::Write as _;

use brunovsky_lie::{ControlAffine, FeedbackLinearization};
use brunovsky_sym::{Compiled, Expr, FnSpec, Lang, MATH_TRAIT_RUST, Symbol, compile, float_literal};

use crate::error::ControlError;
use crate::poles::{Complex64, chain_gains};

/// How the gain $k$ of $v = k^\top z$ is given.
#[derive(Debug, Clone, PartialEq)]
pub enum Placement {
    /// Poles of $A_c + B_c k^\top$, one per state (real, or complex-conjugate pairs); $k$ from
    /// [`chain_gains`].
    Poles(Vec<Complex64>),
    /// The gain itself, $k = (k_1, \dots, k_n)$ (the project's sign convention: $v = k^\top z$).
    Gains(Vec<f64>),
}

/// Options of [`generate`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CodegenOptions {
    /// The language.
    pub lang: Lang,
    /// C only: the prefix of every name (`PREFIX_u`, …), a C identifier; `None`: the system's
    /// name made an identifier ([`c_identifier`]). Must be `None` for Rust (the file is a module,
    /// named where it is included).
    pub prefix: Option<String>,
}

impl Default for CodegenOptions {
    /// C, prefix from the system's name.
    fn default() -> Self {
        Self {
            lang: Lang::C,
            prefix: None,
        }
    }
}

/// The longest expression printed in the summary comment (longer ones are summarised by size).
pub const SUMMARY_EXPR_CHARS: usize = 240;

/// `name` made a C identifier: every character outside `[A-Za-z0-9_]` becomes `_`, runs of `_`
/// collapse, leading and trailing `_` go, and a name that is empty or starts with a digit gets
/// the prefix `sys_`. `"flexible-joint arm"` gives `flexible_joint_arm`.
pub fn c_identifier(name: &str) -> String {
    let mut s = String::new();
    for ch in name.chars() {
        let c = if ch.is_ascii_alphanumeric() { ch } else { '_' };
        if !(c == '_' && (s.is_empty() || s.ends_with('_'))) {
            s.push(c);
        }
    }
    while s.ends_with('_') {
        s.pop();
    }
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert_str(0, "sys_");
    }
    s
}

/// `true` when `s` is a C identifier (`[A-Za-z_][A-Za-z0-9_]*`).
pub fn is_c_identifier(s: &str) -> bool {
    let mut cs = s.chars();
    matches!(cs.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && cs.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// The text of `e`, or its size when longer than [`SUMMARY_EXPR_CHARS`].
fn summary_text(e: &Expr) -> String {
    if brunovsky_sym::text_exceeds(e, SUMMARY_EXPR_CHARS) {
        format!(
            "({} DAG nodes; `brunovsky analyze` prints it)",
            Expr::node_count_of(std::slice::from_ref(e))
        )
    } else {
        e.to_text()
    }
}

fn pole_text(p: &Complex64) -> String {
    if p.im == 0.0 {
        format!("{}", p.re)
    } else {
        format!("{}{:+}i", p.re, p.im)
    }
}

/// The source of the controller $u(x) = \alpha(x) + \beta(x)\,k^\top T(x)$ of output `h` of the
/// single-input `sys`, of $T$, $f$ and $g$, in `opts.lang` (module docs for the two layouts).
/// Every parameter of `sys` must have a value (they become named constants).
///
/// # Errors
/// [`ControlError::Shape`] for a multi-input system, a gain or pole list without one entry per
/// state, or a Rust request with a prefix; [`ControlError::InvalidParameter`] for a prefix that
/// is not a C identifier or a non-finite gain; pole errors of [`chain_gains`]; Lie errors (no
/// relative degree $n$, unbound parameters).
pub fn generate(
    sys: &ControlAffine,
    h: &Expr,
    placement: &Placement,
    opts: &CodegenOptions,
) -> Result<String, ControlError> {
    generate_impl(sys, h, placement, opts, false)
}

/// As [`generate`], with the parameter values and the gain folded into the code instead of
/// named constants the code reads (they are listed in the summary comment): the fastest code,
/// the very instructions [`crate::FeedbackLinearizingController::control`] runs for $u$ (its
/// regulation program), so a C or Rust compiler that keeps IEEE semantics (no `-ffast-math`, no
/// contraction into fused multiply-adds) computes the library's values bit for bit. To change a
/// parameter or the gain, generate again.
///
/// # Errors
/// Those of [`generate`].
pub fn generate_folded(
    sys: &ControlAffine,
    h: &Expr,
    placement: &Placement,
    opts: &CodegenOptions,
) -> Result<String, ControlError> {
    generate_impl(sys, h, placement, opts, true)
}

fn generate_impl(
    sys: &ControlAffine,
    h: &Expr,
    placement: &Placement,
    opts: &CodegenOptions,
    fold: bool,
) -> Result<String, ControlError> {
    let n = sys.n();
    if sys.m() != 1 {
        return Err(ControlError::Shape {
            what: format!("code generation for `{}`", sys.name()),
            expected: "a single-input system (the library derives no multi-input state-feedback law to emit)"
                .into(),
            got: format!("{} inputs", sys.m()),
        });
    }
    let prefix = match (&opts.lang, &opts.prefix) {
        (Lang::Rust, Some(_)) => {
            return Err(ControlError::Shape {
                what: "prefix".into(),
                expected: "none for Rust (the generated file is a module; name it where it is included)"
                    .into(),
                got: "a prefix".into(),
            });
        }
        (Lang::C, Some(p)) if !is_c_identifier(p) => {
            return Err(ControlError::InvalidParameter {
                name: "prefix".into(),
                value: f64::NAN,
                valid: format!(
                    "`{p}` is not a C identifier; use letters, digits and _, not starting with a digit"
                ),
            });
        }
        (_, Some(p)) => p.clone(),
        (_, None) => c_identifier(sys.name()),
    };
    let (k, poles) = match placement {
        Placement::Poles(p) => {
            if p.len() != n {
                return Err(ControlError::PoleCount { n, got: p.len() });
            }
            (chain_gains(p)?.iter().copied().collect::<Vec<f64>>(), Some(p))
        }
        Placement::Gains(k) => (k.clone(), None),
    };
    if k.len() != n {
        return Err(ControlError::Shape {
            what: "gain k".into(),
            expected: format!("{n} entries (one per state)"),
            got: format!("{}", k.len()),
        });
    }
    if let Some((i, v)) = k.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(ControlError::InvalidParameter {
            name: format!("k[{i}]"),
            value: *v,
            valid: "finite gains".into(),
        });
    }
    let (pnames, pvalues) = crate::lyapunov::bound_params(sys, "generating code")?;
    let lin = FeedbackLinearization::new(sys, h)?;

    // u = alpha + beta (sum k_i T_i) with the gains as inputs (named constants in the code)
    let ksyms: Vec<Symbol> = (0..n).map(|i| Symbol::new(&format!("k#{i}"))).collect();
    let mut v = Expr::zero();
    for (ks, ti) in ksyms.iter().zip(&lin.t) {
        v = v + Expr::symbol(ks) * ti;
    }
    let mut u = &lin.alpha + &(&lin.beta * &v);
    let mut g0 = sys.g()[0].clone();
    let (mut t, mut f) = (lin.t.clone(), sys.f().to_vec());
    if fold {
        // the parameters folded in, then u built as the controller builds its regulation law
        let values = crate::feedback::param_values(sys.params(), "generating code")?;
        let sub = |es: &[Expr]| -> Vec<Expr> { es.iter().map(|e| e.subs(&values)).collect() };
        t = sub(&lin.t);
        f = sub(sys.f());
        g0 = sub(&g0);
        u = crate::feedback::law_expr(&t, &lin.alpha.subs(&values), &lin.beta.subs(&values), &k, None)?;
    }

    // which parameters the code reads (C warns about unused static constants)
    let mut all: Vec<Expr> = vec![u.clone()];
    all.extend(t.iter().cloned());
    all.extend(f.iter().cloned());
    all.extend(g0.iter().cloned());
    let used: HashSet<Symbol> = Expr::free_symbols_of(&all).into_iter().collect();

    // the names of the parameter constants: P_<name> made an identifier, unique
    let mut taken = HashSet::new();
    let pconst: Vec<String> = pnames
        .iter()
        .map(|p| {
            let base = format!("P_{}", c_identifier(p.name()).trim_start_matches("sys_"));
            let mut name = base.clone();
            let mut i = 2;
            while !taken.insert(name.to_ascii_lowercase()) {
                name = format!("{base}_{i}");
                i += 1;
            }
            name
        })
        .collect();
    let cname = |s: &str| match opts.lang {
        Lang::C => format!("{prefix}_{s}"),
        Lang::Rust => s.to_string(),
    };

    let mut inputs: Vec<Symbol> = sys.states().to_vec();
    inputs.extend(pnames.iter().cloned());
    let mut reads: Vec<String> = (0..n).map(|i| format!("x[{i}]")).collect();
    reads.extend(pconst.iter().map(|c| cname(c)));
    let mut inputs_u = inputs.clone();
    inputs_u.extend(ksyms.iter().cloned());
    let mut reads_u = reads.clone();
    reads_u.extend((0..n).map(|i| format!("{}[{i}]", cname("K"))));

    let prog_u = compile(std::slice::from_ref(&u), &inputs_u)?;
    let prog_t = compile(&t, &inputs)?;
    let prog_f = compile(&f, &inputs)?;
    let prog_g = compile(&g0, &inputs)?;

    // the summary comment
    let names = |s: &[Symbol]| {
        s.iter()
            .map(|s| s.name().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let fmt_k = k.iter().map(|v| format!("{v}")).collect::<Vec<_>>().join(", ");
    let mut summary = vec![
        format!(
            "The feedback-linearizing controller of `{}`, generated by brunovsky-control {} (`brunovsky codegen`).",
            sys.name(),
            env!("CARGO_PKG_VERSION")
        ),
        if fold {
            "Regenerate rather than edit: the parameters and the gain are folded into the code (listed below).".into()
        } else {
            "Regenerate rather than edit; the parameters and the gain below may be changed in place.".into()
        },
        String::new(),
        format!(
            "Plant: x' = f(x) + g(x) u, states x = ({}), input {}.",
            names(sys.states()),
            names(sys.inputs())
        ),
        format!(
            "Output y = h(x) = {} has relative degree {n} = n (derived by brunovsky-lie).",
            summary_text(h)
        ),
        format!(
            "z = T(x) = (h, L_f h, ..., L_f^{} h); v = k^T z; u = alpha(x) + beta(x) v,",
            n - 1
        ),
        format!(
            "alpha = -L_f^{n} h / (L_g L_f^{} h), beta = 1 / (L_g L_f^{} h), so z' = (A_c + B_c k^T) z.",
            n - 1,
            n - 1
        ),
    ];
    match poles {
        Some(p) => summary.push(format!(
            "Poles of A_c + B_c k^T: {}; k = ({fmt_k}).",
            p.iter().map(pole_text).collect::<Vec<_>>().join(", ")
        )),
        None => summary.push(format!("Gain k = ({fmt_k}) (given).")),
    }
    summary.push(format!(
        "u is undefined where L_g L_f^{} h = {} = 0 (there it is inf or NaN).",
        n - 1,
        summary_text(&lin.lg_lf)
    ));
    for (i, fi) in sys.f().iter().enumerate() {
        summary.push(format!("f[{i}] = {}", summary_text(fi)));
    }
    for (i, gi) in g0.iter().enumerate() {
        summary.push(format!("g[{i}] = {}", summary_text(gi)));
    }
    if fold {
        let listed: Vec<String> = pnames
            .iter()
            .zip(&pvalues)
            .map(|(p, v)| format!("{} = {v}", p.name()))
            .collect();
        summary.push(format!(
            "Folded into the code: the parameters {} and the gain k.",
            if listed.is_empty() {
                "(none)".to_string()
            } else {
                listed.join(", ")
            }
        ));
    }
    let size = |c: &Compiled| c.n_ops();
    summary.push(format!(
        "Straight-line code, no allocation: u {} ops, T {} ops, f {} ops, g {} ops.",
        size(&prog_u),
        size(&prog_t),
        size(&prog_f),
        size(&prog_g)
    ));

    let mut s = String::new();
    let unused: Vec<&str> = pnames
        .iter()
        .filter(|p| !fold && !used.contains(*p))
        .map(|p| p.name())
        .collect();
    match opts.lang {
        Lang::C => {
            s.push_str("/*\n");
            for l in &summary {
                let _ = writeln!(s, " * {}", l.replace("*/", "* /"));
            }
            let _ = writeln!(
                s,
                " *\n * C99, math.h only. Compile with -std=c99 (no -ffast-math). Declarations:\n *   void {p}_u(const double *x, double *u);  x: {n}, u: 1\n *   void {p}_T(const double *x, double *z);  z: {n}\n *   void {p}_f(const double *x, double *f);  f: {n}\n *   void {p}_g(const double *x, double *g);  g: {n}\n */",
                p = prefix
            );
            s.push_str("#include <math.h>\n\n");
            let _ = writeln!(s, "#define {prefix}_STATES {n}");
            let _ = writeln!(s, "#define {prefix}_INPUTS 1\n");
            for ((p, c), v) in pnames.iter().zip(&pconst).zip(&pvalues) {
                if used.contains(p) {
                    let _ = writeln!(
                        s,
                        "static const double {} = {}; /* {} */",
                        cname(c),
                        float_literal(Lang::C, *v),
                        p.name()
                    );
                }
            }
            if !unused.is_empty() {
                let _ = writeln!(s, "/* parameters not used by this code: {} */", unused.join(", "));
            }
            let ks: Vec<String> = k.iter().map(|v| float_literal(Lang::C, *v)).collect();
            if fold {
                s.push('\n');
            } else {
                let _ = writeln!(
                    s,
                    "/* the gain k of v = k^T z */\nstatic const double {}[{n}] = {{{}}};\n",
                    cname("K"),
                    ks.join(", ")
                );
            }
        }
        Lang::Rust => {
            for l in &summary {
                let _ = writeln!(s, "// {l}");
            }
            s.push_str(
                "//\n// Uses nothing outside `core` (compiles in a `#![no_std]` crate): the math comes from the\n// `Math` trait below, implemented by the caller. Call as `u::<MyMath>(&x)`.\n\n",
            );
            let _ = writeln!(s, "/// Number of states.\npub const STATES: usize = {n};");
            let _ = writeln!(s, "/// Number of inputs.\npub const INPUTS: usize = 1;");
            for ((p, c), v) in pnames.iter().zip(&pconst).zip(&pvalues) {
                if used.contains(p) {
                    let _ = writeln!(
                        s,
                        "/// The parameter `{}`.\n#[allow(non_upper_case_globals)]\npub const {c}: f64 = {};",
                        p.name(),
                        float_literal(Lang::Rust, *v)
                    );
                }
            }
            if !unused.is_empty() {
                let _ = writeln!(s, "// parameters not used by this code: {}", unused.join(", "));
            }
            let ks: Vec<String> = k.iter().map(|v| float_literal(Lang::Rust, *v)).collect();
            if fold {
                s.push('\n');
            } else {
                let _ = writeln!(
                    s,
                    "/// The gain k of v = k^T z.\npub const K: [f64; {n}] = [{}];\n",
                    ks.join(", ")
                );
            }
            s.push_str(MATH_TRAIT_RUST);
            s.push('\n');
        }
    }
    let (fu, ft, ff, fg) = match opts.lang {
        Lang::C => (cname("u"), cname("T"), cname("f"), cname("g")),
        Lang::Rust => ("u".into(), "t".into(), "f".into(), "g".into()),
    };
    let funcs: [(&Compiled, &str, &[String], &str, String); 4] = [
        (
            &prog_u,
            &fu,
            &reads_u,
            "u",
            "u(x) = alpha(x) + beta(x) k^T T(x): the regulating control (inf or NaN on the singular set)."
                .into(),
        ),
        (
            &prog_t,
            &ft,
            &reads,
            "z",
            "z = T(x) = (h, L_f h, ...): the linearizing coordinates.".into(),
        ),
        (
            &prog_f,
            &ff,
            &reads,
            "f",
            "f(x): the drift of x' = f(x) + g(x) u.".into(),
        ),
        (
            &prog_g,
            &fg,
            &reads,
            "g",
            "g(x): the input field of x' = f(x) + g(x) u.".into(),
        ),
    ];
    for (prog, name, reads, out, doc) in funcs {
        s.push_str(&prog.to_source(
            opts.lang,
            &FnSpec {
                name,
                n_x: n,
                inputs: reads,
                out,
                doc: &[doc],
            },
        ));
        s.push('\n');
    }
    Ok(s)
}
