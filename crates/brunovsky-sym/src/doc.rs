//! LaTeX and presentation-MathML printers over one layout tree.
//!
//! The layout follows how a person writes formulas: a product with negative powers becomes a
//! fraction $-\frac{F_{1} x_{3}}{J_{1}}$, `sqrt` a radical, `J1` a subscripted $J_{1}$,
//! $\sin^{2}(x)$ for a power of a function, and parentheses only where precedence needs them.

use crate::expr::{Expr, Func, Node, Num, Rational};
use crate::print::{layout, sum_terms};

#[derive(Debug)]
enum Doc {
    Sym {
        base: String,
        sub: Option<String>,
    },
    Num(String),
    Pi,
    Sum(Vec<(bool, Doc)>),
    Prod(Vec<Doc>),
    Frac(Box<Doc>, Box<Doc>),
    Neg(Box<Doc>),
    Pow(Box<Doc>, Box<Doc>),
    Sqrt(Box<Doc>),
    Func {
        f: Func,
        pow: Option<Box<Doc>>,
        arg: Box<Doc>,
    },
    Paren(Box<Doc>),
}

#[derive(Clone, Copy, PartialEq, PartialOrd)]
enum Ctx {
    Top,
    Factor,
    Base,
}

fn split_name(name: &str) -> (String, Option<String>) {
    if let Some(i) = name.find('_')
        && i > 0
        && i + 1 < name.len()
    {
        return (name[..i].to_string(), Some(name[i + 1..].to_string()));
    }
    let t = name.trim_end_matches(|c: char| c.is_ascii_digit());
    if !t.is_empty() && t.len() < name.len() {
        return (t.to_string(), Some(name[t.len()..].to_string()));
    }
    (name.to_string(), None)
}

fn num_doc(n: Num) -> Doc {
    match n {
        Num::R(r) if r.is_integer() => Doc::Num(r.numer().abs().to_string()),
        Num::R(r) => Doc::Frac(
            Box::new(Doc::Num(r.numer().abs().to_string())),
            Box::new(Doc::Num(r.denom().to_string())),
        ),
        Num::F(x) => Doc::Num(format!("{:?}", x.abs())),
    }
}

fn rat_doc(r: Rational) -> Doc {
    if r.is_integer() {
        Doc::Num(r.numer().to_string())
    } else {
        Doc::Frac(
            Box::new(Doc::Num(r.numer().to_string())),
            Box::new(Doc::Num(r.denom().to_string())),
        )
    }
}

fn paren_if(yes: bool, d: Doc) -> Doc {
    if yes { Doc::Paren(Box::new(d)) } else { d }
}

fn build(e: &Expr, ctx: Ctx) -> Doc {
    match e.node() {
        Node::Rat(_) | Node::Float(_) => {
            let n = e.num().expect("number");
            let d = num_doc(n);
            if n.is_negative() {
                paren_if(ctx > Ctx::Top, Doc::Neg(Box::new(d)))
            } else {
                paren_if(ctx == Ctx::Base && matches!(d, Doc::Frac(..)), d)
            }
        }
        Node::Pi => Doc::Pi,
        Node::Sym(s) => {
            let (base, sub) = split_name(s.name());
            Doc::Sym { base, sub }
        }
        Node::Func(f, a) => Doc::Func {
            f: *f,
            pow: None,
            arg: Box::new(build(a, Ctx::Top)),
        },
        Node::Add(v) => {
            let terms = sum_terms(v, ctx > Ctx::Top)
                .iter()
                .map(|t| {
                    let neg = crate::expr::looks_negative(t) && !matches!(t.node(), Node::Add(_));
                    let body = if neg { -t } else { t.clone() };
                    (neg, build(&body, Ctx::Top))
                })
                .collect();
            paren_if(ctx > Ctx::Top, Doc::Sum(terms))
        }
        Node::Pow(b, k) if !k.is_negative() || crate::print::keeps_negative_power(b, k) => {
            if *k == Rational::HALF {
                return Doc::Sqrt(Box::new(build(b, Ctx::Top)));
            }
            if let Node::Func(f, a) = b.node()
                && k.is_integer()
                && *f != Func::Abs
                && *f != Func::Exp
            {
                return Doc::Func {
                    f: *f,
                    pow: Some(Box::new(rat_doc(*k))),
                    arg: Box::new(build(a, Ctx::Top)),
                };
            }
            let base = build(b, Ctx::Base);
            // e^{x} and powers as bases need parentheses: (e^{x})^{2}
            let base = paren_if(
                matches!(b.node(), Node::Func(Func::Exp, _))
                    || (matches!(b.node(), Node::Pow(_, j) if !j.is_negative() && *j != Rational::HALF)),
                base,
            );
            Doc::Pow(Box::new(base), Box::new(rat_doc(*k)))
        }
        Node::Mul(_) | Node::Pow(..) => {
            let f = layout(e);
            let mut num: Vec<Doc> = Vec::new();
            if let Some(c) = f.num_coef {
                num.push(num_doc(c));
            }
            let single_num = f.num.len() + num.len() == 1;
            let has_den = !f.den.is_empty() || f.den_coef.is_some();
            let num_ctx = if single_num && has_den {
                Ctx::Top
            } else {
                Ctx::Factor
            };
            for x in &f.num {
                num.push(build(x, num_ctx));
            }
            let mut den: Vec<Doc> = Vec::new();
            if let Some(c) = f.den_coef {
                den.push(Doc::Num(c.to_string()));
            }
            let single_den = f.den.len() + den.len() == 1;
            for x in &f.den {
                den.push(build(x, if single_den { Ctx::Top } else { Ctx::Factor }));
            }
            let prod = |mut v: Vec<Doc>| {
                if v.len() == 1 {
                    v.pop().expect("one")
                } else {
                    Doc::Prod(v)
                }
            };
            let body = if den.is_empty() {
                prod(num)
            } else {
                let n = if num.is_empty() {
                    Doc::Num("1".into())
                } else {
                    prod(num)
                };
                Doc::Frac(Box::new(n), Box::new(prod(den)))
            };
            let body = if f.negative {
                Doc::Neg(Box::new(body))
            } else {
                body
            };
            paren_if(ctx == Ctx::Base || (ctx == Ctx::Factor && f.negative), body)
        }
    }
}

// ---- LaTeX ----

const GREEK: &[&str] = &[
    "alpha", "beta", "gamma", "delta", "epsilon", "zeta", "eta", "theta", "iota", "kappa", "lambda", "mu",
    "nu", "xi", "rho", "sigma", "tau", "upsilon", "phi", "chi", "psi", "omega", "Gamma", "Delta", "Theta",
    "Lambda", "Xi", "Pi", "Sigma", "Upsilon", "Phi", "Psi", "Omega",
];

fn tex_ident(s: &str) -> String {
    if GREEK.contains(&s) {
        format!("\\{s}")
    } else if s.chars().count() > 1 && !s.chars().all(|c| c.is_ascii_digit()) {
        format!("\\mathrm{{{s}}}")
    } else {
        s.to_string()
    }
}

fn is_atomic(d: &Doc) -> bool {
    matches!(d, Doc::Sym { .. } | Doc::Num(_) | Doc::Pi)
}

fn tex(d: &Doc, out: &mut String) {
    match d {
        Doc::Sym { base, sub } => {
            out.push_str(&tex_ident(base));
            if let Some(s) = sub {
                out.push_str("_{");
                out.push_str(&tex_ident(s));
                out.push('}');
            }
        }
        Doc::Num(s) => out.push_str(s),
        Doc::Pi => out.push_str("\\pi"),
        Doc::Sum(ts) => {
            for (i, (neg, t)) in ts.iter().enumerate() {
                match (i, neg) {
                    (0, true) => out.push('-'),
                    (0, false) => {}
                    (_, true) => out.push_str(" - "),
                    (_, false) => out.push_str(" + "),
                }
                tex(t, out);
            }
        }
        Doc::Prod(fs) => {
            for (i, f) in fs.iter().enumerate() {
                if i > 0 {
                    let prev_num = matches!(fs[i - 1], Doc::Num(_) | Doc::Frac(..));
                    if prev_num && matches!(f, Doc::Num(_) | Doc::Frac(..)) {
                        out.push_str(" \\cdot ");
                    } else {
                        out.push(' ');
                    }
                }
                tex(f, out);
            }
        }
        Doc::Frac(a, b) => {
            out.push_str("\\frac{");
            tex(a, out);
            out.push_str("}{");
            tex(b, out);
            out.push('}');
        }
        Doc::Neg(a) => {
            out.push('-');
            tex(a, out);
        }
        Doc::Pow(b, k) => {
            tex(b, out);
            out.push_str("^{");
            tex(k, out);
            out.push('}');
        }
        Doc::Sqrt(a) => {
            out.push_str("\\sqrt{");
            tex(a, out);
            out.push('}');
        }
        Doc::Func { f, pow, arg } => match f {
            Func::Exp => {
                out.push_str("e^{");
                tex(arg, out);
                out.push('}');
            }
            Func::Abs => {
                out.push_str("\\left|");
                tex(arg, out);
                out.push_str("\\right|");
            }
            _ => {
                out.push('\\');
                out.push_str(f.name());
                if let Some(p) = pow {
                    out.push_str("^{");
                    tex(p, out);
                    out.push('}');
                }
                if is_atomic(arg) {
                    out.push('(');
                    tex(arg, out);
                    out.push(')');
                } else {
                    out.push_str("\\left(");
                    tex(arg, out);
                    out.push_str("\\right)");
                }
            }
        },
        Doc::Paren(a) => {
            out.push_str("\\left(");
            tex(a, out);
            out.push_str("\\right)");
        }
    }
}

// ---- MathML ----

fn mi(s: &str, out: &mut String) {
    let greek = match s {
        "alpha" => Some("α"),
        "beta" => Some("β"),
        "gamma" => Some("γ"),
        "delta" => Some("δ"),
        "theta" => Some("θ"),
        "lambda" => Some("λ"),
        "mu" => Some("μ"),
        "tau" => Some("τ"),
        "omega" => Some("ω"),
        "phi" => Some("φ"),
        _ => None,
    };
    if s.chars().all(|c| c.is_ascii_digit()) {
        out.push_str(&format!("<mn>{s}</mn>"));
    } else {
        out.push_str(&format!("<mi>{}</mi>", greek.unwrap_or(s)));
    }
}

fn mml(d: &Doc, out: &mut String) {
    match d {
        Doc::Sym { base, sub } => match sub {
            Some(s) => {
                out.push_str("<msub>");
                mi(base, out);
                mi(s, out);
                out.push_str("</msub>");
            }
            None => mi(base, out),
        },
        Doc::Num(s) => out.push_str(&format!("<mn>{s}</mn>")),
        Doc::Pi => out.push_str("<mi>π</mi>"),
        Doc::Sum(ts) => {
            out.push_str("<mrow>");
            for (i, (neg, t)) in ts.iter().enumerate() {
                if *neg {
                    out.push_str("<mo>&#x2212;</mo>");
                } else if i > 0 {
                    out.push_str("<mo>+</mo>");
                }
                mml(t, out);
            }
            out.push_str("</mrow>");
        }
        Doc::Prod(fs) => {
            out.push_str("<mrow>");
            for (i, f) in fs.iter().enumerate() {
                if i > 0 {
                    out.push_str("<mo>&#x2062;</mo>");
                    // a thin space between juxtaposed factors, so that `d g m cos(x2)` does not
                    // render as `dgmcos(x2)`; none after a numeric coefficient (`2x`)
                    if !matches!(fs[i - 1], Doc::Num(_)) {
                        out.push_str("<mspace width=\"0.1667em\"></mspace>");
                    }
                }
                mml(f, out);
            }
            out.push_str("</mrow>");
        }
        Doc::Frac(a, b) => {
            out.push_str("<mfrac>");
            mml(a, out);
            mml(b, out);
            out.push_str("</mfrac>");
        }
        Doc::Neg(a) => {
            out.push_str("<mrow><mo>&#x2212;</mo>");
            mml(a, out);
            out.push_str("</mrow>");
        }
        Doc::Pow(b, k) => {
            out.push_str("<msup>");
            mml(b, out);
            mml(k, out);
            out.push_str("</msup>");
        }
        Doc::Sqrt(a) => {
            out.push_str("<msqrt>");
            mml(a, out);
            out.push_str("</msqrt>");
        }
        Doc::Func { f, pow, arg } => match f {
            Func::Exp => {
                out.push_str("<msup><mi>e</mi>");
                mml(arg, out);
                out.push_str("</msup>");
            }
            Func::Abs => {
                out.push_str("<mrow><mo>|</mo>");
                mml(arg, out);
                out.push_str("<mo>|</mo></mrow>");
            }
            _ => {
                out.push_str("<mrow>");
                match pow {
                    Some(p) => {
                        out.push_str(&format!("<msup><mi>{}</mi>", f.name()));
                        mml(p, out);
                        out.push_str("</msup>");
                    }
                    None => out.push_str(&format!("<mi>{}</mi>", f.name())),
                }
                out.push_str("<mo>&#x2061;</mo><mrow><mo>(</mo>");
                mml(arg, out);
                out.push_str("<mo>)</mo></mrow></mrow>");
            }
        },
        Doc::Paren(a) => {
            out.push_str("<mrow><mo>(</mo>");
            mml(a, out);
            out.push_str("<mo>)</mo></mrow>");
        }
    }
}

impl Expr {
    /// LaTeX (math-mode body): `J1 -> J_{1}`, products with negative powers as fractions
    /// (`-\frac{F_{1} x_{3}}{J_{1}}`), `\sqrt{..}`, `\sin^{2}(x)`, Greek names (`tau -> \tau`).
    ///
    /// # Examples
    /// ```
    /// use brunovsky_sym::parse;
    /// assert_eq!(parse("-F1*x3/J1").unwrap().to_latex(), r"-\frac{F_{1} x_{3}}{J_{1}}");
    /// assert_eq!(parse("m*g*d*cos(x2)^2").unwrap().to_latex(), r"d g m \cos^{2}(x_{2})");
    /// ```
    pub fn to_latex(&self) -> String {
        let mut s = String::new();
        tex(&build(self, Ctx::Top), &mut s);
        s
    }

    /// Presentation MathML fragment (without the outer `<math>` element): `<mfrac>` for
    /// fractions, `<msub>` for `J1 -> J_1`, `<msup>` for powers, `<mi>sin</mi>` for functions.
    /// A minus sign is U+2212 (`&#x2212;`, not the hyphen); juxtaposed factors are joined by an
    /// invisible times and a thin space (`<mspace width="0.1667em">`), except after a numeric
    /// coefficient.
    ///
    /// # Examples
    /// ```
    /// use brunovsky_sym::parse;
    /// assert_eq!(
    ///     parse("K/J1").unwrap().to_mathml(),
    ///     "<mfrac><mi>K</mi><msub><mi>J</mi><mn>1</mn></msub></mfrac>"
    /// );
    /// assert_eq!(
    ///     parse("-m*g").unwrap().to_mathml(),
    ///     "<mrow><mo>&#x2212;</mo><mrow><mi>g</mi><mo>&#x2062;</mo><mspace width=\"0.1667em\"></mspace><mi>m</mi></mrow></mrow>"
    /// );
    /// ```
    pub fn to_mathml(&self) -> String {
        let mut s = String::new();
        mml(&build(self, Ctx::Top), &mut s);
        s
    }
}
