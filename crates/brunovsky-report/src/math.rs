//! Building display formulas in three forms at once: presentation MathML (for
//! HTML), LaTeX (for Markdown) and plain text (the fallback and the data).
//!
//! Leaves come from names ([`Math::ident`]: `J1` → $J_1$, `alpha` → $\alpha$),
//! numbers, or an expression printer (brunovsky-sym's `to_mathml`, `to_latex`,
//! `to_text`, via [`Math::raw`]); [`Math::matrix`], [`Math::column`],
//! [`Math::seq`] combine them.

use crate::html::escape;
use crate::model::Formula;

/// A piece of mathematics in MathML (a fragment, no `<math>`), LaTeX and text.
#[derive(Clone, Debug, PartialEq)]
pub struct Math {
    /// Presentation MathML fragment.
    pub mathml: String,
    /// LaTeX.
    pub latex: String,
    /// Plain text.
    pub text: String,
    /// Whether some part has no real MathML/LaTeX form (only text): the
    /// formula is then shown as text.
    pub text_only: bool,
}

const GREEK: [(&str, &str, &str); 14] = [
    ("eta", "η", "\\eta"),
    ("xi", "ξ", "\\xi"),
    ("alpha", "α", "\\alpha"),
    ("beta", "β", "\\beta"),
    ("gamma", "γ", "\\gamma"),
    ("delta", "δ", "\\delta"),
    ("lambda", "λ", "\\lambda"),
    ("tau", "τ", "\\tau"),
    ("theta", "θ", "\\theta"),
    ("omega", "ω", "\\omega"),
    ("pi", "π", "\\pi"),
    ("sigma", "σ", "\\sigma"),
    ("mu", "μ", "\\mu"),
    ("phi", "φ", "\\varphi"),
];

impl Math {
    /// Given forms, as produced by an expression printer.
    pub fn raw(mathml: impl Into<String>, latex: impl Into<String>, text: impl Into<String>) -> Self {
        Math {
            mathml: mathml.into(),
            latex: latex.into(),
            text: text.into(),
            text_only: false,
        }
    }
    /// A piece known only as text (e.g. an expression while no MathML printer
    /// is available): formulas containing it are shown as text.
    pub fn text_only(text: impl Into<String>) -> Self {
        let text = text.into();
        Math {
            mathml: format!("<mtext>{}</mtext>", escape(&text)),
            latex: text.clone(),
            text,
            text_only: true,
        }
    }
    /// A name, with a trailing number or `_suffix` as subscript and Greek names as letters:
    /// `x2` → x₂, `J_d` → J_d, `alpha` → α.
    pub fn ident(name: &str) -> Self {
        let (base, sub) = match name.split_once('_') {
            Some((b, s)) if !b.is_empty() && !s.is_empty() => (b, s),
            _ => {
                let cut = name.trim_end_matches(|c: char| c.is_ascii_digit()).len();
                if cut == 0 || cut == name.len() {
                    (name, "")
                } else {
                    (&name[..cut], &name[cut..])
                }
            }
        };
        let (b_ml, b_tex) = greek(base);
        if sub.is_empty() {
            return Math::raw(format!("<mi>{b_ml}</mi>"), b_tex, name);
        }
        let (s_ml, s_tex) = greek(sub);
        let s_tag = if sub.bytes().all(|b| b.is_ascii_digit()) {
            "mn"
        } else {
            "mi"
        };
        Math::raw(
            format!("<msub><mi>{b_ml}</mi><{s_tag}>{s_ml}</{s_tag}></msub>"),
            format!("{b_tex}_{{{s_tex}}}"),
            name,
        )
    }
    /// An operator or delimiter (`=`, `+`, `,`, `(`).
    pub fn op(s: &str) -> Self {
        let latex = match s {
            "->" | "→" => "\\to".to_string(),
            "*" | "·" => "\\cdot".to_string(),
            "<=" | "≤" => "\\le".to_string(),
            ">=" | "≥" => "\\ge".to_string(),
            "!=" | "≠" => "\\ne".to_string(),
            "{" => "\\{".to_string(),
            "}" => "\\}".to_string(),
            other => other.to_string(),
        };
        let ml = match s {
            "->" => "→",
            "*" => "·",
            // U+2212 MINUS SIGN, not the hyphen-minus
            "-" => "\u{2212}",
            "<=" => "≤",
            ">=" => "≥",
            "!=" => "≠",
            other => other,
        };
        Math::raw(
            format!("<mo>{}</mo>", escape(ml)),
            latex,
            format!(" {s} ").replace("  ", " "),
        )
    }
    /// A number as given.
    pub fn num(s: &str) -> Self {
        Math::raw(format!("<mn>{}</mn>", escape(s)), s, s)
    }
    /// Upright text (words inside a formula).
    pub fn words(s: &str) -> Self {
        Math::raw(
            format!("<mtext>{}</mtext>", escape(s)),
            format!("\\text{{{s}}}"),
            s,
        )
    }
    /// The pieces one after another.
    pub fn seq(parts: &[Math]) -> Self {
        let mut m = Math::raw("<mrow>", "", "");
        for p in parts {
            m.mathml.push_str(&p.mathml);
            if !m.latex.is_empty() && !p.latex.starts_with(['_', '^']) {
                m.latex.push(' ');
            }
            m.latex.push_str(&p.latex);
            m.text.push_str(&p.text);
            m.text_only |= p.text_only;
        }
        m.mathml.push_str("</mrow>");
        m.text = m.text.trim().to_string();
        m
    }
    /// `lhs = rhs`.
    pub fn eq(lhs: Math, rhs: Math) -> Self {
        Math::seq(&[lhs, Math::op("="), rhs])
    }
    /// A subscript: `base_sub`.
    pub fn subscript(base: Math, sub: Math) -> Self {
        let t = base.text_only || sub.text_only;
        Math::raw(
            format!("<msub>{}{}</msub>", wrap(&base.mathml), wrap(&sub.mathml)),
            format!("{{{}}}_{{{}}}", base.latex, sub.latex),
            format!("{}_{}", base.text, sub.text),
        )
        .taint(t)
    }
    /// A subscript and a superscript: `base_sub^sup` (e.g. `ad_f^k`).
    pub fn subsup(base: Math, sub: Math, sup: Math) -> Self {
        let t = base.text_only || sub.text_only || sup.text_only;
        Math::raw(
            format!(
                "<msubsup>{}{}{}</msubsup>",
                wrap(&base.mathml),
                wrap(&sub.mathml),
                wrap(&sup.mathml)
            ),
            format!("{{{}}}_{{{}}}^{{{}}}", base.latex, sub.latex, sup.latex),
            format!("{}_{}^{}", base.text, sub.text, sup.text),
        )
        .taint(t)
    }
    /// A time derivative: `x` with a dot over it.
    pub fn dot(base: Math) -> Self {
        let t = base.text_only;
        Math::raw(
            format!("<mover accent=\"true\">{}<mo>˙</mo></mover>", wrap(&base.mathml)),
            format!("\\dot{{{}}}", base.latex),
            format!("{}'", base.text),
        )
        .taint(t)
    }
    /// A fraction.
    pub fn frac(num: Math, den: Math) -> Self {
        let t = num.text_only || den.text_only;
        Math::raw(
            format!("<mfrac>{}{}</mfrac>", wrap(&num.mathml), wrap(&den.mathml)),
            format!("\\frac{{{}}}{{{}}}", num.latex, den.latex),
            format!("({}) / ({})", num.text, den.text),
        )
        .taint(t)
    }
    /// A matrix in square brackets; `rows[i][j]`.
    pub fn matrix(rows: &[Vec<Math>]) -> Self {
        let mut ml = String::from("<mrow><mtable class=\"bmatrix\" displaystyle=\"true\">");
        let mut tex = String::from("\\begin{bmatrix}");
        let mut txt = String::from("[");
        for (i, r) in rows.iter().enumerate() {
            ml.push_str("<mtr>");
            for c in r {
                ml.push_str("<mtd>");
                ml.push_str(&c.mathml);
                ml.push_str("</mtd>");
            }
            ml.push_str("</mtr>");
            if i > 0 {
                tex.push_str(" \\\\ ");
                txt.push_str(";\n ");
            }
            tex.push_str(&r.iter().map(|c| c.latex.as_str()).collect::<Vec<_>>().join(" & "));
            txt.push_str(&r.iter().map(|c| c.text.as_str()).collect::<Vec<_>>().join(", "));
        }
        ml.push_str("</mtable></mrow>");
        tex.push_str("\\end{bmatrix}");
        txt.push(']');
        let t = rows.iter().flatten().any(|c| c.text_only);
        Math::raw(ml, tex, txt).taint(t)
    }
    /// A column vector.
    pub fn column(entries: &[Math]) -> Self {
        let rows: Vec<Vec<Math>> = entries.iter().map(|e| vec![e.clone()]).collect();
        Math::matrix(&rows)
    }
    fn taint(mut self, t: bool) -> Self {
        self.text_only |= t;
        self
    }
    /// The formula block, unlabelled (text only when some part has no MathML form).
    pub fn formula(self) -> Formula {
        if self.text_only {
            Formula::text(&self.text)
        } else {
            Formula::new(self.mathml, self.latex, self.text)
        }
    }
}

fn wrap(ml: &str) -> String {
    format!("<mrow>{ml}</mrow>")
}

fn greek(s: &str) -> (String, String) {
    for (name, letter, tex) in GREEK {
        if s == name {
            return (letter.to_string(), tex.to_string());
        }
    }
    (escape(s), s.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn idents_get_subscripts_and_greek() {
        assert_eq!(Math::ident("J1").mathml, "<msub><mi>J</mi><mn>1</mn></msub>");
        assert_eq!(Math::ident("J1").latex, "J_{1}");
        assert_eq!(Math::ident("alpha").mathml, "<mi>α</mi>");
        assert_eq!(Math::ident("J_d").latex, "J_{d}");
        assert_eq!(Math::ident("x").latex, "x");
    }

    #[test]
    fn matrix_has_rows_in_all_forms() {
        let m = Math::matrix(&[
            vec![Math::num("1"), Math::num("2")],
            vec![Math::num("3"), Math::num("4")],
        ]);
        assert_eq!(m.latex, "\\begin{bmatrix}1 & 2 \\\\ 3 & 4\\end{bmatrix}");
        assert_eq!(m.text, "[1, 2;\n 3, 4]");
        assert_eq!(m.mathml.matches("<mtr>").count(), 2);
    }
}
