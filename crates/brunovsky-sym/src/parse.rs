//! The parser for the expression syntax of system files.
//!
//! ```text
//! expr   := term (("+" | "-") term)*
//! term   := unary (("*" | "/") unary)*
//! unary  := ("-" | "+") unary | power
//! power  := atom ("^" unary)?            right-associative; the exponent must be a rational constant
//! atom   := number | "pi" | name | func "(" expr ")" | "(" expr ")"
//! func   := sin | cos | tan | exp | ln | sqrt | abs
//! number := digits ["." digits] [("e" | "E") ["+" | "-"] digits]
//! ```
//!
//! Decimal numbers are exact: `0.5` is $1/2$, `9.81` is $981/100$, `1e-3` is $1/1000$.
//! `-x^2` is $-(x^2)$. Errors carry the 1-based line and column.
//!
//! Decimals that do not fit an `i128` rational (exponent beyond ±38, or more digits) become
//! `f64` constants, and constant folding of floats can leave the finite range. The parser never
//! returns such a constant: a literal beyond the `f64` range (`1e400`) is
//! [`SymError::ParseError`], a sub-expression whose float value overflows to ±inf or NaN
//! (`1e300*1e300`, `(1e-300)^-2`) is [`SymError::NonFinite`] naming it as written, and
//! a product of nonzero constants that underflows to `0` (`1e-300*1e-300`, `1e-400`) is
//! [`SymError::Underflow`] rather than an exact `0`. A float power that underflows
//! (`1e-300^2`) stays the unevaluated power, which is finite and nonzero as written.

use std::collections::HashSet;

use crate::SymError;
use crate::expr::{Expr, Func, Node, Rational, Symbol};

/// Maximum nesting depth of parentheses, unary signs and powers.
pub const MAX_DEPTH: usize = 256;

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(String),
    Ident(String),
    Op(char),
    End,
}

#[derive(Clone, Debug)]
struct Token {
    tok: Tok,
    line: usize,
    col: usize,
}

fn describe(t: &Tok) -> String {
    match t {
        Tok::Num(s) => format!("number `{s}`"),
        Tok::Ident(s) => format!("name `{s}`"),
        Tok::Op(c) => format!("`{c}`"),
        Tok::End => "end of input".to_string(),
    }
}

fn lex(src: &str) -> Result<Vec<Token>, SymError> {
    let chars: Vec<char> = src.chars().collect();
    let mut out = Vec::new();
    let (mut i, mut line, mut col) = (0usize, 1usize, 1usize);
    while i < chars.len() {
        let c = chars[i];
        let (l0, c0) = (line, col);
        if c == '\n' {
            i += 1;
            line += 1;
            col = 1;
            continue;
        }
        if c.is_whitespace() {
            i += 1;
            col += 1;
            continue;
        }
        if c.is_ascii_digit() || (c == '.' && chars.get(i + 1).is_some_and(|d| d.is_ascii_digit())) {
            let start = i;
            while i < chars.len() && chars[i].is_ascii_digit() {
                i += 1;
            }
            if i < chars.len() && chars[i] == '.' {
                i += 1;
                while i < chars.len() && chars[i].is_ascii_digit() {
                    i += 1;
                }
            }
            if i < chars.len() && (chars[i] == 'e' || chars[i] == 'E') {
                let mut j = i + 1;
                if j < chars.len() && (chars[j] == '+' || chars[j] == '-') {
                    j += 1;
                }
                if j < chars.len() && chars[j].is_ascii_digit() {
                    while j < chars.len() && chars[j].is_ascii_digit() {
                        j += 1;
                    }
                    i = j;
                }
            }
            let s: String = chars[start..i].iter().collect();
            col += i - start;
            out.push(Token {
                tok: Tok::Num(s),
                line: l0,
                col: c0,
            });
            continue;
        }
        if c.is_ascii_alphabetic() || c == '_' {
            let start = i;
            while i < chars.len() && (chars[i].is_ascii_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
            let s: String = chars[start..i].iter().collect();
            col += i - start;
            out.push(Token {
                tok: Tok::Ident(s),
                line: l0,
                col: c0,
            });
            continue;
        }
        if "+-*/^()".contains(c) {
            out.push(Token {
                tok: Tok::Op(c),
                line: l0,
                col: c0,
            });
            i += 1;
            col += 1;
            continue;
        }
        return Err(SymError::ParseError {
            line: l0,
            column: c0,
            token: format!("`{c}`"),
            expected: "a number, a name, an operator + - * / ^ or a parenthesis".into(),
        });
    }
    out.push(Token {
        tok: Tok::End,
        line,
        col,
    });
    Ok(out)
}

/// Exact value of a decimal literal (`None` when it does not fit an `i128` rational).
fn decimal(s: &str) -> Option<Rational> {
    let (mant, exp) = match s.find(['e', 'E']) {
        Some(k) => (&s[..k], s[k + 1..].parse::<i64>().ok()?),
        None => (s, 0),
    };
    let (ip, fp) = match mant.find('.') {
        Some(k) => (&mant[..k], &mant[k + 1..]),
        None => (mant, ""),
    };
    let digits = format!("{ip}{fp}");
    let digits = digits.trim_start_matches('0');
    let n: i128 = if digits.is_empty() {
        0
    } else {
        digits.parse().ok()?
    };
    let e10 = exp.checked_sub(fp.len() as i64)?;
    if n == 0 {
        return Some(Rational::ZERO);
    }
    if e10.unsigned_abs() > 38 {
        return None;
    }
    let p = 10i128.checked_pow(e10.unsigned_abs() as u32)?;
    if e10 >= 0 {
        Rational::checked_new(n.checked_mul(p)?, 1)
    } else {
        Rational::checked_new(n, p)
    }
}

struct Parser {
    toks: Vec<Token>,
    pos: usize,
    depth: usize,
    /// Nodes already checked to hold only finite constants (held, so that no checked node is
    /// freed and its address reused by a new one during the parse).
    finite: HashSet<Expr>,
}

/// The first non-finite constant in `e`: a float node that is NaN or infinite, or a float
/// base raised to a power that overflows. `seen` holds nodes already checked (hash-consed
/// nodes are immutable, so each is visited once per parse).
fn non_finite(e: &Expr, seen: &mut HashSet<Expr>) -> Option<f64> {
    if seen.contains(e) {
        return None;
    }
    let bad = match e.node() {
        Node::Float(x) if !x.is_finite() => Some(*x),
        Node::Rat(_) | Node::Float(_) | Node::Pi | Node::Sym(_) => None,
        Node::Func(_, a) => non_finite(a, seen),
        Node::Add(v) | Node::Mul(v) => v.iter().find_map(|t| non_finite(t, seen)),
        Node::Pow(b, k) => match b.node() {
            Node::Float(x) if x.powf(k.to_f64()).is_infinite() => Some(x.powf(k.to_f64())),
            _ => non_finite(b, seen),
        },
    };
    if bad.is_none() {
        seen.insert(e.clone());
    }
    bad
}

impl Parser {
    fn peek(&self) -> &Token {
        &self.toks[self.pos]
    }
    fn bump(&mut self) -> Token {
        let t = self.toks[self.pos].clone();
        if self.pos + 1 < self.toks.len() {
            self.pos += 1;
        }
        t
    }
    fn err(&self, t: &Token, expected: &str) -> SymError {
        SymError::ParseError {
            line: t.line,
            column: t.col,
            token: describe(&t.tok),
            expected: expected.into(),
        }
    }
    /// The tokens `from..self.pos` as written (without spaces), and where they start.
    fn source(&self, from: usize) -> String {
        let mut s = String::new();
        for t in &self.toks[from..self.pos] {
            match &t.tok {
                Tok::Num(n) | Tok::Ident(n) => s.push_str(n),
                Tok::Op(c) => s.push(*c),
                Tok::End => {}
            }
        }
        let t = &self.toks[from];
        format!("the constant `{s}` at line {}, column {}", t.line, t.col)
    }

    /// `e`, the value of the tokens `from..self.pos`, unless it holds a non-finite constant.
    fn finite(&mut self, e: Expr, from: usize) -> Result<Expr, SymError> {
        match non_finite(&e, &mut self.finite) {
            None => Ok(e),
            Some(value) => Err(SymError::NonFinite {
                what: self.source(from),
                value,
            }),
        }
    }

    fn enter(&mut self) -> Result<(), SymError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            let t = self.peek().clone();
            return Err(self.err(&t, &format!("at most {MAX_DEPTH} levels of nesting")));
        }
        Ok(())
    }

    fn expr(&mut self) -> Result<Expr, SymError> {
        let from = self.pos;
        let mut terms = vec![self.term()?];
        loop {
            match self.peek().tok {
                Tok::Op('+') => {
                    self.bump();
                    terms.push(self.term()?);
                }
                Tok::Op('-') => {
                    self.bump();
                    terms.push(-self.term()?);
                }
                _ => return self.finite(Expr::sum(terms), from),
            }
        }
    }

    /// A product of factors, built in one canonical product (so `-(x + 1)/y` keeps its sum
    /// factor intact, exactly as the printer writes it).
    fn term(&mut self) -> Result<Expr, SymError> {
        let from = self.pos;
        let mut factors = Vec::new();
        self.unary(&mut factors)?;
        loop {
            match self.peek().tok {
                Tok::Op('*') => {
                    self.bump();
                    self.unary(&mut factors)?;
                }
                Tok::Op('/') => {
                    let t = self.bump();
                    let mut den = Vec::new();
                    self.unary(&mut den)?;
                    let d = Expr::product(den);
                    if d.is_exact_zero() {
                        let num = Expr::product(factors);
                        return Err(SymError::DivisionByZero {
                            expr: format!("({num})/0 at line {}, column {}", t.line, t.col),
                        });
                    }
                    factors.push(Expr::pow_rat(&d, Rational::MINUS_ONE));
                }
                _ => {
                    let p = self.finite(Expr::product(factors.iter().cloned()), from)?;
                    if p.is_exact_zero() && !factors.iter().any(Expr::is_exact_zero) {
                        return Err(SymError::Underflow {
                            what: self.source(from),
                        });
                    }
                    return Ok(p);
                }
            }
        }
    }

    /// Signs and one power, pushed as factors (`-` pushes the factor `-1`).
    fn unary(&mut self, factors: &mut Vec<Expr>) -> Result<(), SymError> {
        let mut n = 0;
        loop {
            match self.peek().tok {
                Tok::Op('-') => {
                    self.bump();
                    n += 1;
                }
                Tok::Op('+') => {
                    self.bump();
                }
                _ => break,
            }
        }
        if n % 2 == 1 {
            factors.push(Expr::int(-1));
        }
        self.enter()?;
        let p = self.power();
        self.depth -= 1;
        factors.push(p?);
        Ok(())
    }

    fn power(&mut self) -> Result<Expr, SymError> {
        let from = self.pos;
        let base = self.atom()?;
        if self.peek().tok != Tok::Op('^') {
            return Ok(base);
        }
        self.bump();
        let at = self.peek().clone();
        let mut exf = Vec::new();
        self.unary(&mut exf)?;
        let ex = Expr::product(exf);
        let Some(k) = ex.as_rational() else {
            return Err(SymError::ParseError {
                line: at.line,
                column: at.col,
                token: format!("exponent `{ex}`"),
                expected: "a rational constant exponent (like 2, -1 or (1/2))".into(),
            });
        };
        if i64::try_from(k.numer()).is_err() || i64::try_from(k.denom()).is_err() {
            return Err(SymError::ParseError {
                line: at.line,
                column: at.col,
                token: format!("exponent `{k}`"),
                expected: "an exponent whose numerator and denominator fit in 64 bits".into(),
            });
        }
        let p = Expr::checked_pow_rat(&base, k).map_err(|_| SymError::DivisionByZero {
            expr: format!("({base})^({k}) at line {}, column {}", at.line, at.col),
        })?;
        self.finite(p, from)
    }

    fn atom(&mut self) -> Result<Expr, SymError> {
        let prev = self.pos.checked_sub(1).map(|i| self.toks[i].clone());
        let t = self.bump();
        match &t.tok {
            Tok::Num(s) => match decimal(s) {
                Some(r) => Ok(Expr::from_rational(r)),
                None => {
                    let v: f64 = s.parse().map_err(|_| self.err(&t, "a number"))?;
                    if v == 0.0
                        && s.split(['e', 'E'])
                            .next()
                            .is_some_and(|m| m.bytes().any(|b| b.is_ascii_digit() && b != b'0'))
                    {
                        return Err(SymError::Underflow {
                            what: format!("the number `{s}` at line {}, column {}", t.line, t.col),
                        });
                    }
                    Expr::float(v).map_err(|_| self.err(&t, "a finite number"))
                }
            },
            Tok::Ident(name) => {
                if name == "pi" {
                    return Ok(Expr::pi());
                }
                let f = match name.as_str() {
                    "sin" => Some(Some(Func::Sin)),
                    "cos" => Some(Some(Func::Cos)),
                    "tan" => Some(Some(Func::Tan)),
                    "exp" => Some(Some(Func::Exp)),
                    "ln" => Some(Some(Func::Ln)),
                    "abs" => Some(Some(Func::Abs)),
                    "sqrt" => Some(None),
                    _ => None,
                };
                if self.peek().tok == Tok::Op('(') {
                    let Some(f) = f else {
                        return Err(SymError::UnknownFunction {
                            name: name.clone(),
                            line: t.line,
                            column: t.col,
                        });
                    };
                    self.bump();
                    self.enter()?;
                    let arg = self.expr()?;
                    self.depth -= 1;
                    let close = self.bump();
                    if close.tok != Tok::Op(')') {
                        return Err(self.err(&close, "`)` closing the function argument"));
                    }
                    return Ok(match f {
                        Some(f) => Expr::func(f, &arg),
                        None => arg.sqrt(),
                    });
                }
                if f.is_some() {
                    let n = self.peek().clone();
                    return Err(self.err(&n, &format!("`(` after the function name `{name}`")));
                }
                Ok(Expr::symbol(&Symbol::new(name)))
            }
            Tok::Op('(') => {
                self.enter()?;
                let e = self.expr()?;
                self.depth -= 1;
                let close = self.bump();
                if close.tok != Tok::Op(')') {
                    return Err(self.err(&close, "`)` or an operator + - * / ^"));
                }
                Ok(e)
            }
            // `x**2`: the second `*` right after the first
            Tok::Op('*')
                if prev.is_some_and(|p| p.tok == Tok::Op('*') && p.line == t.line && p.col + 1 == t.col) =>
            {
                Err(self.err(
                    &t,
                    "a number, a name, a function call, `-` or `(` (use ^ for powers: `x^2`, not `x**2`)",
                ))
            }
            _ => Err(self.err(&t, "a number, a name, a function call, `-` or `(`")),
        }
    }
}

/// Parse an expression in the system-file syntax (see the module docs).
///
/// Errors: [`SymError::ParseError`] with 1-based line and column, the token found and what was
/// expected; [`SymError::UnknownFunction`]; [`SymError::DivisionByZero`] for exact `1/0`;
/// [`SymError::NonFinite`] when float constant folding overflows (`1e300*1e300`);
/// [`SymError::Underflow`] when a product of nonzero constants underflows to `0`.
/// No input panics; nesting deeper than [`MAX_DEPTH`] is an error.
///
/// # Examples
/// ```
/// use brunovsky_sym::{parse, Expr, SymError};
/// let e = parse("(-F1*w1 - K/N*(q2 - q1/N))/J1").unwrap();
/// assert_eq!(parse(&e.to_text()).unwrap(), e);
/// assert_eq!(parse("0.5").unwrap(), Expr::rational(1, 2).unwrap());
/// assert!(matches!(parse("x +\n  * y"), Err(SymError::ParseError { line: 2, column: 3, .. })));
/// assert!(matches!(parse("foo(x)"), Err(SymError::UnknownFunction { .. })));
/// assert!(matches!(parse("1/0"), Err(SymError::DivisionByZero { .. })));
/// assert!(parse("c*x3**2").unwrap_err().to_string().contains("use ^ for powers"));
/// ```
pub fn parse(src: &str) -> Result<Expr, SymError> {
    let toks = lex(src)?;
    let mut p = Parser {
        toks,
        pos: 0,
        depth: 0,
        finite: HashSet::new(),
    };
    let e = p.expr()?;
    let t = p.peek().clone();
    if t.tok != Tok::End {
        return Err(p.err(&t, "an operator + - * / ^ or end of input"));
    }
    Ok(e)
}
