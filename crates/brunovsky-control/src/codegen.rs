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
//! **Derived constants.** A compiler may not reassociate floating-point arithmetic, so code that
//! reads `K` and `N` computes `K*(q2 - q1/N)` per call as written (a division, a product
//! `m*g*d` recomputed) where the folded form computes `5*q2 - 2.5*q1`. [`generate`] therefore
//! rewrites each function first: a parameter coefficient of a sum is distributed over its terms,
//! like terms are collected, and every maximal parameter-only subexpression (a coefficient, the
//! parameter factors of a product, a reciprocal or power of parameters) becomes one derived
//! constant $d_j$ whose formula reads the named parameters and gains (`d3 = K/N`). The code per
//! call then has the shape of the folded form (one product per term, no division by a
//! parameter), and every number in it still comes from a named parameter. In C the derived
//! constants are `const double` locals at the top of each function that reads them
//! (`const double d3 = fj_P_K / fj_P_N; /* K/N */`: C99 allows no other static constant computed
//! from another; at `-O1` and above the compiler evaluates them once, at compile time, from the
//! `static const` parameters); in Rust `pub const D3: f64 = P_K / P_N;` items after the
//! parameters (a formula that needs `sqrt`, `sin`, … is a `let` in the function instead, as
//! `const` items allow arithmetic only). Past a budget of 200 000 terms in the rewriting the
//! expressions are printed as they are (no derived constants).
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
//!   or from `libm` or a vendor library on a microcontroller. Constants `P_<name>`, `K`, `D<j>`,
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

use std::collections::{HashMap, HashSet};
use std::fmt::Write as _;

use brunovsky_lie::{ControlAffine, FeedbackLinearization};
use brunovsky_sym::{
    Compiled, Expr, FnSpec, Func, Lang, MATH_TRAIT_RUST, Node, Rational, Symbol, compile, float_literal,
};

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
/// Every parameter of `sys` must have a value (they become named constants); the parameter-only
/// parts of the code are derived constants computed from them (module docs), so the per-call
/// code has the shape of [`generate_folded`]'s: for the flexible joint the same number of
/// arithmetic operations in each function and no division by a parameter; where folded numbers
/// merge or cancel (a coefficient that is `1` for the values at hand), a few more.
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

    // named constants: the parameter-only parts hoisted into derived constants (the per-call
    // code then has the folded form's shape; the formulas read the named parameters)
    let mut derived: Vec<(Symbol, Expr)> = Vec::new();
    let g_summary = g0.clone();
    if !fold {
        let mut konst: HashSet<Symbol> = pnames.iter().cloned().collect();
        konst.extend(ksyms.iter().cloned());
        let mut hoist = Hoist::new(&konst);
        let mut rw = |es: &[Expr]| -> Result<Vec<Expr>, OverBudget> {
            let r: Vec<Expr> = es.iter().map(|e| hoist.rewrite(e)).collect::<Result<_, _>>()?;
            Ok(hoist.push_constants(&r))
        };
        if let (Ok(ru), Ok(rt), Ok(rf), Ok(rg)) = (rw(std::slice::from_ref(&u)), rw(&t), rw(&f), rw(&g0)) {
            u = ru.into_iter().next().expect("one expression");
            (t, f, g0) = (rt, rf, rg);
            derived = hoist.derived;
        }
    }

    // which parameters and derived constants the code reads (C warns about unused static
    // constants; the derived ones are numbered in order of first use)
    let mut all: Vec<Expr> = vec![u.clone()];
    all.extend(t.iter().cloned());
    all.extend(f.iter().cloned());
    all.extend(g0.iter().cloned());
    let mut used: HashSet<Symbol> = Expr::free_symbols_of(&all).into_iter().collect();
    let derived: Vec<(Symbol, Expr)> = derived.into_iter().filter(|(d, _)| used.contains(d)).collect();
    for (_, formula) in &derived {
        used.extend(formula.free_symbols());
    }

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

    // the inputs of every program: states, parameters, gains, derived constants, and how the
    // code reads each
    let mut inputs: Vec<Symbol> = sys.states().to_vec();
    inputs.extend(pnames.iter().cloned());
    inputs.extend(ksyms.iter().cloned());
    let mut reads: Vec<String> = (0..n).map(|i| format!("x[{i}]")).collect();
    reads.extend(pconst.iter().map(|c| cname(c)));
    reads.extend((0..n).map(|i| format!("{}[{i}]", cname("K"))));
    let konst_read: HashMap<Symbol, String> = inputs[n..]
        .iter()
        .cloned()
        .zip(reads[n..].iter().cloned())
        .collect();
    let konst_read = |s: &Symbol| konst_read[s].clone();
    // per derived constant: its name, its code (over the parameter constants) and whether it is
    // a Rust `const` (arithmetic only) rather than a `let` in each function that reads it
    let dcode: Vec<(String, String, bool)> = derived
        .iter()
        .enumerate()
        .map(|(i, (_, e))| {
            let (code, pure) = formula_code(e, opts.lang, &konst_read);
            let name = match opts.lang {
                Lang::Rust if pure => format!("D{i}"),
                _ => format!("d{i}"),
            };
            (name, code, pure && opts.lang == Lang::Rust)
        })
        .collect();
    inputs.extend(derived.iter().map(|(d, _)| d.clone()));
    reads.extend(dcode.iter().map(|(name, _, _)| name.clone()));
    // the formula as the comment beside a derived constant (the code line is the formula too)
    let dtext = |e: &Expr| {
        if brunovsky_sym::text_exceeds(e, SUMMARY_EXPR_CHARS) {
            return format!("({} DAG nodes)", Expr::node_count_of(std::slice::from_ref(e)));
        }
        let mut s = e.to_text();
        for i in (0..n).rev() {
            s = s.replace(&format!("k#{i}"), &format!("k[{i}]"));
        }
        s
    };

    let prog_u = compile(std::slice::from_ref(&u), &inputs)?;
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
    for (i, gi) in g_summary.iter().enumerate() {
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
    if !derived.is_empty() {
        summary.push(format!(
            "{} derived constants d0..d{} (D0.. in Rust): parameter expressions, computed from the named constants (at compile time), not per call.",
            derived.len(),
            derived.len() - 1
        ));
    }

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
            if dcode.iter().any(|(_, _, c)| *c) {
                s.push_str(
                    "// Derived constants: parameter expressions of the code, computed from the constants above\n// at compile time (change the parameters, not these).\n",
                );
                for ((_, e), (name, code, is_const)) in derived.iter().zip(&dcode) {
                    if *is_const {
                        let _ = writeln!(s, "/// `{}`\npub const {name}: f64 = {code};", dtext(e));
                    }
                }
                s.push('\n');
            }
            s.push_str(MATH_TRAIT_RUST);
            s.push('\n');
        }
    }
    // the derived constants a function reads that are not file-level constants: computed at its
    // top from the named parameters (C: all of them, `const double` locals the compiler folds)
    let locals = |es: &[Expr]| -> String {
        let reads: HashSet<Symbol> = Expr::free_symbols_of(es).into_iter().collect();
        let mut out = String::new();
        for ((d, e), (name, code, is_const)) in derived.iter().zip(&dcode) {
            if *is_const || !reads.contains(d) {
                continue;
            }
            let text = dtext(e);
            let _ = match opts.lang {
                Lang::C => writeln!(
                    out,
                    "    const double {name} = {code}; /* {} */",
                    text.replace("*/", "* /")
                ),
                Lang::Rust => writeln!(out, "    let {name} = {code}; // {text}"),
            };
        }
        if !out.is_empty() {
            out.insert_str(
                0,
                match opts.lang {
                    Lang::C => {
                        "    /* derived constants: parameter expressions (folded by the compiler) */\n"
                    }
                    Lang::Rust => "    // derived constants: parameter expressions\n",
                },
            );
        }
        out
    };
    let (fu, ft, ff, fg) = match opts.lang {
        Lang::C => (cname("u"), cname("T"), cname("f"), cname("g")),
        Lang::Rust => ("u".into(), "t".into(), "f".into(), "g".into()),
    };
    let u_of = std::slice::from_ref(&u);
    let funcs: [(&Compiled, &str, &[Expr], &str, String); 4] = [
        (
            &prog_u,
            &fu,
            u_of,
            "u",
            "u(x) = alpha(x) + beta(x) k^T T(x): the regulating control (inf or NaN on the singular set)."
                .into(),
        ),
        (
            &prog_t,
            &ft,
            &t,
            "z",
            "z = T(x) = (h, L_f h, ...): the linearizing coordinates.".into(),
        ),
        (
            &prog_f,
            &ff,
            &f,
            "f",
            "f(x): the drift of x' = f(x) + g(x) u.".into(),
        ),
        (
            &prog_g,
            &fg,
            &g0,
            "g",
            "g(x): the input field of x' = f(x) + g(x) u.".into(),
        ),
    ];
    for (prog, name, exprs, out, doc) in funcs {
        let mut src = prog.to_source(
            opts.lang,
            &FnSpec {
                name,
                n_x: n,
                inputs: &reads,
                out,
                doc: &[doc],
            },
        );
        // the locals go first in the body (C: after `(void)x;`)
        let head = match opts.lang {
            Lang::C => src.find("    (void)x;\n").map(|i| i + "    (void)x;\n".len()),
            Lang::Rust => src
                .find(&format!("pub fn {name}<"))
                .and_then(|i| src[i..].find("{\n").map(|j| i + j + 2)),
        };
        let head = head.expect("to_source prints the function header");
        src.insert_str(head, &locals(exprs));
        s.push_str(&src);
        s.push('\n');
    }
    Ok(s)
}

// ------------------------------------------------------------------------------------------------
// Derived constants: the parameter-only parts of the code hoisted out of the per-call functions
// ------------------------------------------------------------------------------------------------

/// The most terms the rewriting into derived constants (module docs) builds over all the linear
/// forms of one file; past it [`generate`] prints the expressions as they are (correct, slower:
/// no derived constants).
const HOIST_TERM_BUDGET: usize = 200_000;

/// A linear form $\sum_j c_j(p)\, b_j(x)$: x-dependent bodies $b_j$ (never a sum; `1` for the
/// constant term) with parameter-only coefficients $c_j$ (in first-seen order).
type Terms = Vec<(Expr, Expr)>;

/// Rewrites expressions over the states and the parameter/gain symbols `konst` so that every
/// maximal parameter-only subexpression (a coefficient of a sum, the parameter factors of a
/// product, a reciprocal or power of parameters) is one symbol of a derived constant, and the
/// code that remains per call is the shape the folded form has: a parameter coefficient times a
/// single sum is distributed over its terms, like terms are collected, so
/// `K/N*(q2 - q1/N)` becomes `d0*q2 + d1*q1` with `d0 = K/N`, `d1 = -K/N^2` — exactly what
/// folding the numbers in gives (`5*q2 - 2.5*q1`), one product per term, no division.
struct Hoist<'a> {
    konst: &'a HashSet<Symbol>,
    is_param: HashMap<Expr, bool>,
    split: HashMap<Expr, std::rc::Rc<Terms>>,
    norm: HashMap<Expr, Expr>,
    /// The derived constants: symbol `d#j` and its formula over `konst`.
    derived: Vec<(Symbol, Expr)>,
    /// formula -> its index in `derived`
    index: HashMap<Expr, usize>,
    /// coefficient -> how the code reads it (a derived constant, or the atom it simplified to)
    named: HashMap<Expr, Expr>,
    /// rewritten sum -> its linear form (for [`Hoist::push_constants`])
    sums: HashMap<Expr, std::rc::Rc<Terms>>,
    terms: usize,
}

/// The monomial-product budget of the simplification of each derived constant's formula
/// (`Expr::simplify_within`): enough for the coefficients of mechanical systems, bounded for
/// large ones (a formula past it is kept as it came).
const SIMPLIFY_PRODUCTS: usize = 256;

/// The budget of [`HOIST_TERM_BUDGET`] was exceeded.
struct OverBudget;

impl<'a> Hoist<'a> {
    fn new(konst: &'a HashSet<Symbol>) -> Self {
        Self {
            konst,
            is_param: HashMap::new(),
            split: HashMap::new(),
            norm: HashMap::new(),
            derived: Vec::new(),
            index: HashMap::new(),
            named: HashMap::new(),
            sums: HashMap::new(),
            terms: 0,
        }
    }

    /// `true` when `e` depends on no state (numbers, parameters, gains only).
    fn param_only(&mut self, e: &Expr) -> bool {
        if let Some(&b) = self.is_param.get(e) {
            return b;
        }
        let b = match e.node() {
            Node::Sym(s) => self.konst.contains(s),
            Node::Rat(_) | Node::Float(_) | Node::Pi => true,
            _ => e.children().to_vec().iter().all(|c| self.param_only(c)),
        };
        self.is_param.insert(e.clone(), b);
        b
    }

    /// The coefficient `c` as it is read in the code: a number or a single symbol as it is,
    /// anything else as the symbol of a derived constant (one per distinct formula).
    fn constant(&mut self, c: &Expr) -> Expr {
        let atom = |e: &Expr| matches!(e.node(), Node::Rat(_) | Node::Float(_) | Node::Pi | Node::Sym(_));
        if atom(c) {
            return c.clone();
        }
        if let Some(r) = self.named.get(c) {
            return r.clone();
        }
        // the formula in its smallest equivalent form (for the reader, and so that equal
        // formulas written differently are one constant; bounded work)
        let f = c.simplify_within(SIMPLIFY_PRODUCTS);
        let r = if atom(&f) {
            f
        } else {
            let j = match self.index.get(&f) {
                Some(&j) => j,
                None => {
                    let j = self.derived.len();
                    self.derived.push((Symbol::new(&format!("d#{j}")), f.clone()));
                    self.index.insert(f, j);
                    j
                }
            };
            Expr::symbol(&self.derived[j].0)
        };
        self.named.insert(c.clone(), r.clone());
        r
    }

    /// `e` with its parameter-only parts replaced by derived constants.
    fn rewrite(&mut self, e: &Expr) -> Result<Expr, OverBudget> {
        if let Some(r) = self.norm.get(e) {
            return Ok(r.clone());
        }
        let r = if self.param_only(e) {
            self.constant(e)
        } else {
            let ts = self.linear(e)?;
            let mut parts = Vec::with_capacity(ts.len());
            for (b, c) in ts.iter() {
                parts.push(self.constant(c) * b);
            }
            let r = Expr::sum(parts);
            if matches!(r.node(), Node::Add(_)) {
                self.sums.insert(r.clone(), ts);
            }
            r
        };
        self.norm.insert(e.clone(), r.clone());
        Ok(r)
    }

    /// The rewritten outputs of one function with each product's constant factor moved into a
    /// sum factor that nothing else in the function reads (the shortest such):
    /// `d0 * x3 * (d1 + d2 * sin x2)` becomes `x3 * (d3 + d4 * sin x2)` with `d3 = d0 d1`,
    /// `d4 = d0 d2`, one multiplication per call fewer (and off the chain after `sin`). A sum
    /// read twice keeps its constants (moving them in would compute it twice).
    fn push_constants(&mut self, outs: &[Expr]) -> Vec<Expr> {
        // how many distinct nodes (or outputs) read each node of the function's DAG
        let mut refs: HashMap<Expr, usize> = HashMap::new();
        let mut seen: HashSet<Expr> = HashSet::new();
        let mut stack: Vec<Expr> = outs.to_vec();
        for o in outs {
            *refs.entry(o.clone()).or_default() += 1;
        }
        while let Some(e) = stack.pop() {
            if !seen.insert(e.clone()) {
                continue;
            }
            for c in e.children() {
                *refs.entry(c.clone()).or_default() += 1;
                stack.push(c.clone());
            }
        }
        let formulas: HashMap<Symbol, Expr> = self.derived.iter().cloned().collect();
        let mut memo: HashMap<Expr, Expr> = HashMap::new();
        outs.iter()
            .map(|o| self.pushed(o, &refs, &formulas, &mut memo))
            .collect()
    }

    fn pushed(
        &mut self,
        e: &Expr,
        refs: &HashMap<Expr, usize>,
        formulas: &HashMap<Symbol, Expr>,
        memo: &mut HashMap<Expr, Expr>,
    ) -> Expr {
        if let Some(r) = memo.get(e) {
            return r.clone();
        }
        let r = match e.node() {
            Node::Add(v) => {
                let ts: Vec<Expr> = v.iter().map(|t| self.pushed(t, refs, formulas, memo)).collect();
                Expr::sum(ts)
            }
            Node::Mul(v) => {
                // the constant factors (numbers, parameters, gains, derived constants) and the rest
                let formula = |f: &Expr| -> Option<Expr> {
                    match f.node() {
                        Node::Rat(_) | Node::Float(_) | Node::Pi => Some(f.clone()),
                        Node::Sym(s) if self.konst.contains(s) => Some(f.clone()),
                        Node::Sym(s) => formulas.get(s).cloned(),
                        _ => None,
                    }
                };
                let mut c = Vec::new();
                let mut rest = Vec::new();
                for f in v.iter() {
                    match formula(f) {
                        Some(x) => c.push(x),
                        None => rest.push(f.clone()),
                    }
                }
                let target = rest
                    .iter()
                    .enumerate()
                    .filter(|(_, f)| refs.get(*f) == Some(&1))
                    .filter_map(|(i, f)| self.sums.get(f).map(|ts| (ts.len(), i)))
                    .min();
                match target {
                    Some((_, i)) if !c.is_empty() => {
                        let c = Expr::product(c);
                        let ts = self.sums[&rest[i]].clone();
                        let mut parts = Vec::with_capacity(ts.len());
                        for (b, ci) in ts.iter() {
                            parts.push(self.constant(&(ci * &c)) * b);
                        }
                        rest[i] = Expr::sum(parts);
                        let fs: Vec<Expr> = rest
                            .iter()
                            .map(|f| self.pushed(f, refs, formulas, memo))
                            .collect();
                        Expr::product(fs)
                    }
                    _ => {
                        let fs: Vec<Expr> = v.iter().map(|f| self.pushed(f, refs, formulas, memo)).collect();
                        Expr::product(fs)
                    }
                }
            }
            Node::Pow(b, k) => Expr::pow_rat(&self.pushed(b, refs, formulas, memo), *k),
            Node::Func(f, a) => Expr::func(*f, &self.pushed(a, refs, formulas, memo)),
            _ => e.clone(),
        };
        memo.insert(e.clone(), r.clone());
        r
    }

    /// `e` as a linear form over parameter-only coefficients ([`Terms`]).
    fn linear(&mut self, e: &Expr) -> Result<std::rc::Rc<Terms>, OverBudget> {
        if let Some(t) = self.split.get(e) {
            return Ok(t.clone());
        }
        let one = Expr::one();
        let ts: Terms = if self.param_only(e) {
            vec![(one, e.clone())]
        } else {
            match e.node() {
                Node::Add(v) => {
                    let mut acc = Collect::default();
                    for t in v.iter() {
                        for (b, c) in self.linear(t)?.iter() {
                            acc.add(b, c);
                        }
                    }
                    acc.finish()
                }
                Node::Mul(v) => {
                    let (params, xdep): (Vec<Expr>, Vec<Expr>) =
                        v.iter().cloned().partition(|f| self.param_only(f));
                    let mut pc = Expr::product(params);
                    if let [only] = xdep.as_slice() {
                        // a parameter coefficient distributes over a single factor's terms
                        let inner = self.linear(only)?;
                        let mut acc = Collect::default();
                        for (b, c) in inner.iter() {
                            acc.add(b, &(c * &pc));
                        }
                        acc.finish()
                    } else {
                        // several state factors: each as one body (a sum keeps its own constants),
                        // the coefficient of a one-term factor joins the product's
                        let mut fs = Vec::with_capacity(xdep.len());
                        for f in &xdep {
                            let inner = self.linear(f)?;
                            if let [(b, c)] = inner.as_slice() {
                                pc = pc * c;
                                fs.push(b.clone());
                            } else {
                                fs.push(self.rewrite(f)?);
                            }
                        }
                        vec![(Expr::product(fs), pc)]
                    }
                }
                Node::Pow(b, k) => {
                    let inner = self.linear(b)?;
                    match inner.as_slice() {
                        // (c b)^k = c^k b^k for an integer k
                        [(body, c)] if k.is_integer() => {
                            vec![(Expr::pow_rat(body, *k), Expr::pow_rat(c, *k))]
                        }
                        _ => vec![(Expr::pow_rat(&self.rewrite(b)?, *k), one)],
                    }
                }
                Node::Func(f, a) => vec![(Expr::func(*f, &self.rewrite(a)?), one)],
                // a state
                _ => vec![(e.clone(), one)],
            }
        };
        // a body may come out of canonical rebuilding with a numeric coefficient: move it over
        let ts: Terms = ts
            .into_iter()
            .map(|(b, c)| match b.node() {
                Node::Mul(v) if v[0].as_rational().is_some() || matches!(v[0].node(), Node::Float(_)) => {
                    (Expr::product(v[1..].iter().cloned()), c * &v[0])
                }
                _ => (b, c),
            })
            .collect();
        self.terms += ts.len();
        if self.terms > HOIST_TERM_BUDGET {
            return Err(OverBudget);
        }
        let ts = std::rc::Rc::new(ts);
        self.split.insert(e.clone(), ts.clone());
        Ok(ts)
    }
}

/// Like terms of a linear form collected in first-seen order.
#[derive(Default)]
struct Collect {
    terms: Terms,
    at: HashMap<Expr, usize>,
}

impl Collect {
    fn add(&mut self, body: &Expr, c: &Expr) {
        match self.at.get(body) {
            Some(&i) => self.terms[i].1 = &self.terms[i].1 + c,
            None => {
                self.at.insert(body.clone(), self.terms.len());
                self.terms.push((body.clone(), c.clone()));
            }
        }
    }
    fn finish(self) -> Terms {
        self.terms
            .into_iter()
            .filter(|(_, c)| !c.is_exact_zero())
            .collect()
    }
}

/// `e` (over numbers and the symbols `read` names) as an expression of `lang`, and whether it is
/// a Rust constant expression (only `+ - * /` and literals: `const` items allow no more). Powers
/// are written as products (`p * p`), a negative one as a division.
fn formula_code(e: &Expr, lang: Lang, read: &dyn Fn(&Symbol) -> String) -> (String, bool) {
    let mut pure = true;
    let s = formula(e, lang, read, &mut pure);
    (bare(s), pure)
}

/// `s` without parentheses that enclose all of it (Rust warns about them in `let x = (a);` and
/// around call arguments).
fn bare(s: String) -> String {
    if !s.starts_with('(') {
        return s;
    }
    let mut depth = 0usize;
    for (i, ch) in s.char_indices() {
        match ch {
            '(' => depth += 1,
            ')' => {
                depth -= 1;
                if depth == 0 {
                    return if i + 1 == s.len() {
                        bare(s[1..i].to_string())
                    } else {
                        s
                    };
                }
            }
            _ => {}
        }
    }
    s
}

fn formula(e: &Expr, lang: Lang, read: &dyn Fn(&Symbol) -> String, pure: &mut bool) -> String {
    let lit = |v: f64| float_literal(lang, v);
    match e.node() {
        Node::Rat(q) => lit(q.to_f64()),
        Node::Float(v) => lit(*v),
        Node::Pi => lit(std::f64::consts::PI),
        Node::Sym(s) => read(s),
        Node::Add(v) => {
            let mut s = String::new();
            for (i, t) in v.iter().enumerate() {
                let tt = formula(t, lang, read, pure);
                match (i, tt.strip_prefix('-')) {
                    (0, _) => s.push_str(&tt),
                    (_, Some(rest)) => {
                        s.push_str(" - ");
                        s.push_str(rest);
                    }
                    (_, None) => {
                        s.push_str(" + ");
                        s.push_str(&tt);
                    }
                }
            }
            s
        }
        Node::Mul(v) => {
            let (mut num, mut den) = (Vec::new(), Vec::new());
            let mut neg = false;
            for f in v.iter() {
                if let Some(q) = f.as_rational()
                    && q.is_negative()
                    && q.abs().is_one()
                {
                    neg = true;
                    continue;
                }
                match f.node() {
                    Node::Pow(b, k) if k.is_negative() => den.push(power(b, k.abs(), lang, read, pure)),
                    Node::Pow(b, k) => num.push(power(b, *k, lang, read, pure)),
                    _ => num.push(factor(f, lang, read, pure)),
                }
            }
            // one denominator that is a product of several factors goes in parentheses
            if let [d] = den.as_mut_slice()
                && d.contains(" * ")
            {
                *d = format!("({d})");
            }
            let mut s = if num.is_empty() { lit(1.0) } else { num.join(" * ") };
            match den.len() {
                0 => {}
                1 => {
                    s.push_str(" / ");
                    s.push_str(&den[0]);
                }
                _ => {
                    let _ = write!(s, " / ({})", den.join(" * "));
                }
            }
            if neg { format!("-{s}") } else { s }
        }
        Node::Pow(b, k) => {
            if k.is_negative() {
                let d = power(b, k.abs(), lang, read, pure);
                let d = if d.contains(" * ") { format!("({d})") } else { d };
                format!("{} / {d}", lit(1.0))
            } else {
                power(b, *k, lang, read, pure)
            }
        }
        Node::Func(f, a) => {
            *pure = false;
            let a = bare(formula(a, lang, read, pure));
            match (lang, f) {
                (Lang::C, Func::Abs) => format!("fabs({a})"),
                (Lang::C, Func::Ln) => format!("log({a})"),
                (Lang::C, f) => format!("{}({a})", f.name()),
                (Lang::Rust, Func::Abs) => format!("f64::from_bits(({a}).to_bits() & 0x7fff_ffff_ffff_ffff)"),
                (Lang::Rust, f) => format!("M::{}({a})", f.name()),
            }
        }
    }
}

/// A factor of a product or the base of a power: a sum or product in parentheses, anything
/// else as it is.
fn factor(e: &Expr, lang: Lang, read: &dyn Fn(&Symbol) -> String, pure: &mut bool) -> String {
    let s = formula(e, lang, read, pure);
    match e.node() {
        Node::Add(_) | Node::Mul(_) | Node::Pow(..) => format!("({s})"),
        _ => s,
    }
}

/// `b^k` for `k > 0`: a product for an integer `k` (`b * b`, unparenthesized), a product and a
/// square root for halves (`b * sqrt(b)` for 3/2), `pow` otherwise.
fn power(b: &Expr, k: Rational, lang: Lang, read: &dyn Fn(&Symbol) -> String, pure: &mut bool) -> String {
    if k.is_integer() && k.numer() <= 16 {
        return vec![factor(b, lang, read, pure); k.numer() as usize].join(" * ");
    }
    *pure = false;
    let base = bare(formula(b, lang, read, pure));
    if k.denom() == 2 && k.numer() <= 33 {
        // b^(n/2) = b^((n-1)/2) sqrt(b)
        let mut fs = vec![factor(b, lang, read, pure); (k.numer() / 2) as usize];
        fs.push(match lang {
            Lang::C => format!("sqrt({base})"),
            Lang::Rust => format!("M::sqrt({base})"),
        });
        return fs.join(" * ");
    }
    let e = float_literal(lang, k.to_f64());
    match lang {
        Lang::C => format!("pow({base}, {e})"),
        Lang::Rust => format!("M::powf({base}, {e})"),
    }
}
