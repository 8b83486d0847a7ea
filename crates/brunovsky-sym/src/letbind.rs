//! Let-bound printing: large derived expressions with their shared subexpressions named once.
//!
//! A derived expression (a Lie derivative chain, `T(x)`, `alpha(x)`) is a DAG with heavy sharing;
//! printed as a tree it repeats every shared subexpression at every use and grows to megabytes (or
//! beyond any memory: the tree of $e_{k+1} = (e_k + 1)(e_k + 2)$ doubles with every step while the
//! DAG grows by three nodes). [`let_bind`] performs common-subexpression elimination over the DAG of
//! several expressions at once and returns a [`LetForm`]:
//!
//! ```text
//! s1 = x + y + sin(z) + cos(z)
//! sin(s1) + (s1^2 + x)^2
//! ```
//!
//! Bodies and results refer to the bound names as ordinary symbols; substituting the bindings back
//! gives the original expressions exactly ([`LetForm::inline`], node-equal `==`). Every pass is
//! memoized over the DAG (linear in the number of distinct nodes; sizes are computed with
//! saturating arithmetic, so an astronomically large tree costs no more than its DAG).

use std::collections::{HashMap, HashSet};
use std::fmt;
use std::hash::{BuildHasherDefault, Hasher};

use crate::expr::{Expr, Node, Rational, Symbol};

// ------------------------------------------------------------------------------------------------
// DAG walk
// ------------------------------------------------------------------------------------------------

/// `Expr`'s `Hash` writes its (already mixed, structural) 64-bit hash once: use it as is.
#[derive(Default)]
struct IdHasher(u64);

impl Hasher for IdHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = self.0.rotate_left(8) ^ u64::from(b);
        }
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = v;
    }
}

type Map<V> = HashMap<Expr, V, BuildHasherDefault<IdHasher>>;

/// The distinct nodes under some roots in post-order (children before parents), with the child
/// lists as indices into `nodes`.
struct Dag {
    nodes: Vec<Expr>,
    /// children of node `i` are `kids[start[i]..start[i + 1]]`
    start: Vec<usize>,
    kids: Vec<usize>,
    /// the index of each root, in the order given
    roots: Vec<usize>,
}

impl Dag {
    /// Iterative (no recursion on deep expressions), each distinct node visited once.
    fn new(exprs: &[Expr]) -> Dag {
        let mut index: Map<usize> = Map::default();
        let mut nodes = Vec::new();
        let mut start = vec![0];
        let mut kids = Vec::new();
        let mut roots = Vec::with_capacity(exprs.len());
        let mut stack: Vec<(Expr, usize)> = Vec::new();
        for r in exprs {
            if !index.contains_key(r) {
                stack.push((r.clone(), 0));
                while let Some(top) = stack.last_mut() {
                    let next = top.0.children().get(top.1).cloned();
                    top.1 += 1;
                    match next {
                        Some(c) => {
                            // a DAG: an unindexed child is not on the stack (that would be a cycle)
                            if !index.contains_key(&c) {
                                stack.push((c, 0));
                            }
                        }
                        None => {
                            let (e, _) = stack.pop().expect("non-empty stack");
                            kids.extend(e.children().iter().map(|c| index[c]));
                            start.push(kids.len());
                            index.insert(e.clone(), nodes.len());
                            nodes.push(e);
                        }
                    }
                }
            }
            roots.push(index[r]);
        }
        Dag {
            nodes,
            start,
            kids,
            roots,
        }
    }

    fn children(&self, i: usize) -> &[usize] {
        &self.kids[self.start[i]..self.start[i + 1]]
    }
}

/// The tokens a node prints besides its children: one per number, symbol, `pi` and function name
/// (`sqrt` included), one per operator `+ - * /` between terms or factors, and `^` plus the
/// exponent for a power (a power `b^-1` prints as a plain denominator `/b`, so it adds none). A
/// coefficient `-1` prints as the sign alone (`x - y`), which the enclosing sum counts: it and its
/// operator are taken back (`-1`).
fn own_tokens(e: &Expr) -> i64 {
    match e.node() {
        Node::Mul(v) if matches!(v[0].as_rational(), Some(r) if r == Rational::MINUS_ONE) => {
            v.len() as i64 - 3
        }
        Node::Add(v) | Node::Mul(v) => v.len() as i64 - 1,
        Node::Pow(_, k) => {
            let a = k.abs();
            if a.is_one() {
                0
            } else if a == Rational::HALF {
                1
            } else {
                2
            }
        }
        _ => 1,
    }
}

/// `acc + own`, saturating at both ends (a saturated `acc` stays saturated).
fn add_own(acc: u64, own: i64) -> u64 {
    if acc == u64::MAX {
        acc
    } else if own >= 0 {
        acc.saturating_add(own as u64)
    } else {
        acc.saturating_sub(own.unsigned_abs())
    }
}

/// An upper estimate of the characters that node `e` adds to [`Expr::to_text`] around its
/// children, including parentheses the printer may put around it in any context.
fn own_chars(e: &Expr) -> i64 {
    match e.node() {
        Node::Rat(r) => r.to_string().len() as i64 + 2,
        Node::Float(x) => {
            if x.is_finite() {
                format!("{x:?}").len() as i64 + 2
            } else {
                17
            }
        }
        Node::Pi => 2,
        Node::Sym(s) => s.name().len() as i64,
        Node::Func(f, _) => f.name().len() as i64 + 2,
        Node::Add(v) => 2 + 3 * v.len() as i64,
        Node::Mul(v) => 8 + v.len() as i64,
        // `(1/b)`, `(1/sqrt(b))`, `(b^(p/q))`, `(1/b^(p/q))`: parentheses and `1/` take 4
        Node::Pow(_, k) => {
            let a = k.abs();
            4 + if a.is_one() {
                0
            } else if a == Rational::HALF {
                6
            } else {
                5 + k.to_string().len() as i64
            }
        }
    }
}

/// Sizes of the trees under every node (children first), saturating at `u64::MAX`.
fn tree_sizes(dag: &Dag, own: impl Fn(&Expr) -> i64) -> Vec<u64> {
    let mut size: Vec<u64> = Vec::with_capacity(dag.nodes.len());
    for (i, e) in dag.nodes.iter().enumerate() {
        let s = dag
            .children(i)
            .iter()
            .fold(0u64, |acc, &c| acc.saturating_add(size[c]));
        size.push(add_own(s, own(e)));
    }
    size
}

impl Expr {
    /// The size of the printed tree, in tokens, estimated over the DAG without printing:
    /// one token per number, symbol, `pi` and function name (`sqrt` included), per operator
    /// `+ - * / ^` and per exponent; parentheses are not counted, nor is a coefficient `-1` (it
    /// prints as the sign of a term: `x - y` is 3 tokens). A subexpression shared by `k`
    /// parents counts `k` times, as the tree printers ([`Expr::to_text`], [`Expr::to_latex`])
    /// repeat it; compare [`Expr::node_count`], which counts it once.
    ///
    /// Linear in the number of distinct nodes; saturates at `u64::MAX` (a DAG of a few hundred
    /// nodes can stand for a tree larger than any memory).
    ///
    /// # Examples
    /// ```
    /// use brunovsky_sym::parse;
    /// assert_eq!(parse("x + 2*y").unwrap().tree_size(), 5);
    /// assert_eq!(parse("sin(x)^2").unwrap().tree_size(), 4);
    /// let mut e = parse("x").unwrap();
    /// for _ in 0..100 {
    ///     e = (&e + 1) * (&e + 2);
    /// }
    /// assert_eq!(e.tree_size(), u64::MAX);
    /// assert!(e.node_count() < 400);
    /// ```
    pub fn tree_size(&self) -> u64 {
        let dag = Dag::new(std::slice::from_ref(self));
        tree_sizes(&dag, own_tokens)[dag.roots[0]]
    }
}

/// An upper estimate of `e.to_text().len()` (saturating), linear in the DAG.
fn text_len_estimate(e: &Expr) -> u64 {
    let dag = Dag::new(std::slice::from_ref(e));
    tree_sizes(&dag, own_chars)[dag.roots[0]]
}

// ------------------------------------------------------------------------------------------------
// Options and result
// ------------------------------------------------------------------------------------------------

/// Options of [`let_bind`]: the prefix of the bound names and the size from which a shared
/// subexpression gets a name.
///
/// # Examples
/// ```
/// use brunovsky_sym::LetOptions;
/// let o = LetOptions::default().prefix("w").min_size(4);
/// assert_eq!((o.get_prefix(), o.get_min_size()), ("w", 4));
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LetOptions {
    prefix: String,
    min_size: u64,
}

impl Default for LetOptions {
    /// Names `s1, s2, ...`; a subexpression is named when its body prints more than 8 tokens.
    fn default() -> LetOptions {
        LetOptions {
            prefix: "s".to_string(),
            min_size: 8,
        }
    }
}

impl LetOptions {
    /// The bound names are `prefix` followed by `1, 2, 3, ...`. Only the ASCII letters of `prefix`
    /// are kept (so every name is an identifier that [`crate::parse()`] reads back and that LaTeX
    /// subscripts as $s_{1}$); an empty result means the default `s`. When a free symbol of the
    /// expressions could be confused with a bound name (`prefix` followed by digits, or by `_`
    /// and digits), [`let_bind`] extends the prefix by letters (`sa`, `sb`, ...) until none can.
    pub fn prefix(mut self, prefix: &str) -> LetOptions {
        let p: String = prefix.chars().filter(|c| c.is_ascii_alphabetic()).collect();
        self.prefix = if p.is_empty() { "s".to_string() } else { p };
        self
    }
    /// A shared subexpression is named only when its body, as printed in the let form (with the
    /// names of the subexpressions bound inside it counting one token each), is more than
    /// `min_size` tokens (see [`Expr::tree_size`] for the count). `0` names every shared compound
    /// node that shortens the print.
    pub fn min_size(mut self, min_size: u64) -> LetOptions {
        self.min_size = min_size;
        self
    }
    /// The requested prefix (after filtering; the names may extend it, see [`LetOptions::prefix`]).
    pub fn get_prefix(&self) -> &str {
        &self.prefix
    }
    /// The size threshold.
    pub fn get_min_size(&self) -> u64 {
        self.min_size
    }
}

/// Expressions with their shared subexpressions named once: `bindings` (in dependency order: the
/// body of a binding refers only to names bound before it) and `results`, one per expression given
/// to [`let_bind`], in the same order. Bodies and results are ordinary expressions in which the
/// bound names occur as symbols.
///
/// The contract: substituting the bindings back in reverse order (the last binding first) gives
/// the original expressions, node-equal (`==`); [`LetForm::inline`] does it in one pass (see
/// [`let_bind`] for the one condition under which [`Expr::subs`] step by step can differ: input
/// nodes that are not fixed points of the canonical constructors).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LetForm {
    /// `(name, body)` in dependency order.
    pub bindings: Vec<(Symbol, Expr)>,
    /// The expressions, written with the names.
    pub results: Vec<Expr>,
}

/// Label `i`, if there is one.
fn label<'a>(labels: &'a [&'a str], i: usize) -> Option<&'a str> {
    labels.get(i).copied()
}

impl LetForm {
    /// The original expressions: every name replaced by its body (memoized over the DAG, one
    /// pass). Equal (`==`) to the slice given to [`let_bind`].
    pub fn inline(&self) -> Vec<Expr> {
        let mut memo: Map<Expr> = Map::default();
        for (s, body) in &self.bindings {
            let v = back(body, &mut memo);
            memo.insert(Expr::symbol(s), v);
        }
        self.results.iter().map(|r| back(r, &mut memo)).collect()
    }

    /// The printed size of the let form in tokens: each binding counts its body's
    /// [`Expr::tree_size`] plus two (the name and `=`), each result its tree size.
    pub fn size(&self) -> u64 {
        let b = self.bindings.iter().fold(0u64, |acc, (_, e)| {
            acc.saturating_add(e.tree_size()).saturating_add(2)
        });
        self.results
            .iter()
            .fold(b, |acc, e| acc.saturating_add(e.tree_size()))
    }

    /// Plain text: one line `s1 = body` per binding, then one line per result, lines separated by
    /// `\n` (no trailing newline). Each body and result is [`Expr::to_text`], so every line after
    /// `=` parses back with [`crate::parse()`]. Without bindings and with a single result, this
    /// is exactly that result's `to_text()`.
    pub fn to_text(&self) -> String {
        self.to_text_labeled(&[])
    }

    /// Like [`LetForm::to_text`], with result `i` printed as `labels[i] = result` (results beyond
    /// the labels are printed bare).
    pub fn to_text_labeled(&self, labels: &[&str]) -> String {
        let mut lines: Vec<String> = self
            .bindings
            .iter()
            .map(|(s, b)| format!("{} = {}", s.name(), b.to_text()))
            .collect();
        for (i, r) in self.results.iter().enumerate() {
            lines.push(match label(labels, i) {
                Some(l) => format!("{l} = {}", r.to_text()),
                None => r.to_text(),
            });
        }
        lines.join("\n")
    }

    /// LaTeX (math-mode body): an `aligned` environment with one line `s_{1} &= body` per binding,
    /// then one line `& result` per result, lines separated by `\\`. Without bindings and with a
    /// single result, this is exactly that result's [`Expr::to_latex`].
    pub fn to_latex(&self) -> String {
        self.to_latex_labeled(&[])
    }

    /// Like [`LetForm::to_latex`], with result `i` printed as `labels[i] &= result`; the labels
    /// are LaTeX, inserted as given (`\alpha(x)`).
    pub fn to_latex_labeled(&self, labels: &[&str]) -> String {
        if self.bindings.is_empty() && self.results.len() == 1 && labels.is_empty() {
            return self.results[0].to_latex();
        }
        let mut lines: Vec<String> = self
            .bindings
            .iter()
            .map(|(s, b)| format!("{} &= {}", Expr::symbol(s).to_latex(), b.to_latex()))
            .collect();
        for (i, r) in self.results.iter().enumerate() {
            lines.push(match label(labels, i) {
                Some(l) => format!("{l} &= {}", r.to_latex()),
                None => format!("& {}", r.to_latex()),
            });
        }
        format!("\\begin{{aligned}}\n{}\n\\end{{aligned}}", lines.join(" \\\\\n"))
    }

    /// Presentation MathML fragment (without the outer `<math>`): an `<mtable>` with one row
    /// `s1 = body` per binding (name and `=` in separate cells, aligned), then one row per result.
    /// Without bindings and with a single result, this is exactly that result's
    /// [`Expr::to_mathml`].
    pub fn to_mathml(&self) -> String {
        self.to_mathml_labeled(&[])
    }

    /// Like [`LetForm::to_mathml`], with result `i` in a row `labels[i] = result`; the labels are
    /// MathML, inserted as given (`<mi>α</mi>`).
    pub fn to_mathml_labeled(&self, labels: &[&str]) -> String {
        if self.bindings.is_empty() && self.results.len() == 1 && labels.is_empty() {
            return self.results[0].to_mathml();
        }
        let mut s = String::from("<mtable columnalign=\"right left\">");
        let row = |s: &mut String, lhs: Option<&str>, rhs: &str| {
            s.push_str("<mtr><mtd>");
            match lhs {
                Some(l) => {
                    s.push_str(l);
                    s.push_str("</mtd><mtd><mo>=</mo>");
                }
                None => s.push_str("</mtd><mtd>"),
            }
            s.push_str(rhs);
            s.push_str("</mtd></mtr>");
        };
        for (name, b) in &self.bindings {
            row(&mut s, Some(&Expr::symbol(name).to_mathml()), &b.to_mathml());
        }
        for (i, r) in self.results.iter().enumerate() {
            row(&mut s, label(labels, i), &r.to_mathml());
        }
        s.push_str("</mtable>");
        s
    }
}

impl fmt::Display for LetForm {
    /// [`LetForm::to_text`].
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.to_text())
    }
}

// ------------------------------------------------------------------------------------------------
// Common-subexpression elimination
// ------------------------------------------------------------------------------------------------

/// `e` with every name replaced by its original node, re-canonicalized through the public
/// constructors; `memo` maps names (and every node already mapped) to their originals.
fn back(e: &Expr, memo: &mut Map<Expr>) -> Expr {
    if let Some(v) = memo.get(e) {
        return v.clone();
    }
    // iterative post-order: a result may hold a deep unchanged subtree
    let mut stack = vec![(e.clone(), false)];
    while let Some((x, expanded)) = stack.pop() {
        if memo.contains_key(&x) {
            continue;
        }
        let cs = x.children();
        if !expanded && !cs.is_empty() {
            stack.push((x.clone(), true));
            stack.extend(
                cs.iter()
                    .filter(|c| !memo.contains_key(*c))
                    .map(|c| (c.clone(), false)),
            );
            continue;
        }
        let nc: Vec<Expr> = cs.iter().map(|c| memo[c].clone()).collect();
        let v = if nc.iter().zip(cs).all(|(a, b)| a == b) {
            x.clone()
        } else {
            rebuild(&x, nc).unwrap_or_else(|| x.clone())
        };
        memo.insert(x, v);
    }
    memo[e].clone()
}

/// The node `e` with its children replaced by `nc` (same length), through the canonical
/// constructors; `None` for a power of an exact zero with a negative exponent (which the
/// constructors refuse).
fn rebuild(e: &Expr, mut nc: Vec<Expr>) -> Option<Expr> {
    Some(match e.node() {
        Node::Add(_) => Expr::sum(nc),
        Node::Mul(_) => Expr::product(nc),
        Node::Pow(_, k) => Expr::checked_pow_rat(&nc.pop()?, *k).ok()?,
        Node::Func(f, _) => Expr::func(*f, &nc.pop()?),
        _ => e.clone(),
    })
}

/// Whether the free symbol `name` could be read as a bound name `prefix<digits>`: it is
/// `prefix` followed by digits, or by `_` and digits (which LaTeX prints the same way).
fn confusable(name: &str, prefix: &str) -> bool {
    name.strip_prefix(prefix).is_some_and(|rest| {
        let rest = rest.strip_prefix('_').unwrap_or(rest);
        !rest.is_empty() && rest.bytes().all(|b| b.is_ascii_digit())
    })
}

/// `a, b, ..., z, aa, ab, ...` for `k = 1, 2, ...`.
fn letters(mut k: usize) -> String {
    let mut out = Vec::new();
    while k > 0 {
        k -= 1;
        out.push(b'a' + (k % 26) as u8);
        k /= 26;
    }
    out.reverse();
    String::from_utf8(out).expect("ASCII")
}

fn choose_prefix(want: &str, free: &HashSet<&str>) -> String {
    (0..)
        .map(|k| format!("{want}{}", letters(k)))
        .find(|p| !free.iter().any(|n| confusable(n, p)))
        .expect("finitely many symbols")
}

/// Common-subexpression elimination over the DAG of `exprs` (all expressions at once).
///
/// A node is bound to a name when
/// * it is used at least twice, counting one use per parent node in the DAG and one per
///   occurrence in `exprs`;
/// * its body, as printed in the let form (the names bound inside it counting one token each), is
///   more than [`LetOptions::min_size`] tokens, in the count of [`Expr::tree_size`];
/// * naming it makes the total printed size smaller (`uses * size > size + uses + 2`, the `2`
///   for the name and `=` of its line);
/// * it is not a power `b^e` that a product holds beside a power of it (`b^e * (b^e)^k`): as a
///   name `s` it would merge with `s^k` when the names are substituted back one at a time, so
///   such a power stays written out and its uses count for its base `b` instead.
///
/// Names are the prefix of [`LetOptions::prefix`] followed by `1, 2, ...` in binding order; the
/// prefix is extended when a free symbol of `exprs` could be confused with a name, so a name is
/// never a free symbol of the expressions. Bindings are in dependency order (children before
/// parents); every body and result is built from the original node by replacing its children
/// through the canonical constructors ([`Expr::sum`], [`Expr::product`], [`Expr::pow_rat`],
/// [`Expr::func`]) and checked while it is built: substituting the names back gives the original
/// node. Where a rebuilt node fails that check, the original node is kept there instead.
///
/// Exactness: `let_bind(exprs, o).inline() == exprs` always. Substituting the bindings back one
/// at a time in reverse order with [`Expr::subs`] gives `exprs` too when every node of `exprs` is
/// a fixed point of the canonical constructors (rebuilding a node from its own children gives the
/// node back), as nodes built through the public API are meant to be: `subs` rebuilds every node
/// it walks through, so it cannot give back a node that is not one.
///
/// Linear in the number of distinct nodes (each is visited a bounded number of times, with hash
/// lookups; rebuilding a sum or product sorts its terms), with no recursion on the depth of the
/// expressions.
///
/// # Examples
/// ```
/// use brunovsky_sym::{LetOptions, let_bind, parse};
/// let u = parse("x + y + sin(z) + cos(z)").unwrap();
/// let e = (&u * &u + parse("x").unwrap()).powi(2) + u.sin();
/// let l = let_bind(&[e.clone()], LetOptions::default());
/// assert_eq!(l.to_text(), "s1 = x + y + sin(z) + cos(z)\nsin(s1) + (s1^2 + x)^2");
/// assert_eq!(l.inline(), vec![e]);
/// ```
pub fn let_bind(exprs: &[Expr], opts: LetOptions) -> LetForm {
    let dag = Dag::new(exprs);
    let n = dag.nodes.len();
    let mut uses = vec![0u64; n];
    for &c in &dag.kids {
        uses[c] += 1;
    }
    for &r in &dag.roots {
        uses[r] += 1;
    }
    // A power `p = b^e` written as a name changes its base in a product from `b` to the name, so
    // a sibling factor `p^k` (base `p`) would combine with it once the names are substituted one
    // at a time: `x^(1/2) * (x^(1/2))^(1/2)` is canonical, but `s * s^(1/2)` is `s^(3/2)`. Such a
    // power is not named; its uses pass to its base, which is named in its place.
    let mut nameable = vec![true; n];
    for i in 0..n {
        if matches!(dag.nodes[i].node(), Node::Mul(_)) {
            let kids = dag.children(i);
            for &q in kids {
                if matches!(dag.nodes[q].node(), Node::Pow(..)) {
                    let b = dag.children(q)[0];
                    if matches!(dag.nodes[b].node(), Node::Pow(..)) && kids.contains(&b) {
                        nameable[b] = false;
                    }
                }
            }
        }
    }
    // parents before children (reverse post-order): a node's uses are final when it is reached
    for i in (0..n).rev() {
        if !nameable[i] && uses[i] >= 2 {
            let b = dag.children(i)[0];
            uses[b] = uses[b].saturating_add(uses[i] - 1);
        }
    }
    // bottom-up: a node's printed size counts its bound children as one token each
    let mut size = vec![0u64; n];
    let mut bound = vec![false; n];
    for i in 0..n {
        let s = dag.children(i).iter().fold(0u64, |acc, &c| {
            acc.saturating_add(if bound[c] { 1 } else { size[c] })
        });
        let s = add_own(s, own_tokens(&dag.nodes[i]));
        size[i] = s;
        let (u, s128) = (u128::from(uses[i]), u128::from(s));
        bound[i] = nameable[i]
            && !dag.children(i).is_empty()
            && uses[i] >= 2
            && s > opts.min_size
            && u * s128 > s128 + u + 2;
    }
    let free: HashSet<&str> = dag
        .nodes
        .iter()
        .filter_map(|e| e.as_symbol().map(Symbol::name))
        .collect();
    let prefix = choose_prefix(&opts.prefix, &free);

    // rep[i]: how node i is written in the let form (its name, or its rebuilt body);
    // memo: written form -> original node, for the exactness check
    let mut rep: Vec<Expr> = Vec::with_capacity(n);
    let mut memo: Map<Expr> = Map::with_capacity_and_hasher(2 * n, Default::default());
    let mut bindings = Vec::new();
    for (i, e) in dag.nodes.iter().enumerate() {
        let kids = dag.children(i);
        let changed = kids.iter().any(|&c| rep[c] != dag.nodes[c]);
        let body = if changed {
            let nc: Vec<Expr> = kids.iter().map(|&c| rep[c].clone()).collect();
            match rebuild(e, nc) {
                Some(b) if back(&b, &mut memo) == *e => b,
                // not reproduced by substituting back: keep the original node here
                _ => e.clone(),
            }
        } else {
            e.clone()
        };
        memo.insert(body.clone(), e.clone());
        if bound[i] {
            let name = Symbol::new(&format!("{prefix}{}", bindings.len() + 1));
            let se = Expr::symbol(&name);
            memo.insert(se.clone(), e.clone());
            bindings.push((name, body));
            rep.push(se);
        } else {
            rep.push(body);
        }
    }
    LetForm {
        bindings,
        results: dag.roots.iter().map(|&r| rep[r].clone()).collect(),
    }
}

// ------------------------------------------------------------------------------------------------
// Text or let form
// ------------------------------------------------------------------------------------------------

/// `Some(e.to_text())` when it has at most `max_chars` characters, `None` when it has more.
/// The tree text is built only when an upper estimate of its length over the DAG (saturating,
/// linear in the DAG) is at most `8 * max_chars + 1024`; above that it is too long by far.
fn short_text(e: &Expr, max_chars: usize) -> Option<String> {
    let limit = (max_chars as u64).saturating_mul(8).saturating_add(1024);
    if text_len_estimate(e) > limit {
        return None;
    }
    let t = e.to_text();
    (t.len() <= max_chars).then_some(t)
}

/// Whether `e.to_text()` has more than `max_chars` characters, decided without printing the tree
/// when it is far longer (see [`text_or_let`]).
///
/// # Examples
/// ```
/// use brunovsky_sym::{parse, text_exceeds};
/// assert!(!text_exceeds(&parse("x + 1").unwrap(), 5));
/// assert!(text_exceeds(&parse("x + 1").unwrap(), 4));
/// ```
pub fn text_exceeds(e: &Expr, max_chars: usize) -> bool {
    short_text(e, max_chars).is_none()
}

/// `e.to_text()` when it has at most `max_chars` characters (as `String::len`, i.e. bytes),
/// otherwise the let form `let_bind(&[e], LetOptions::default()).to_text()`.
///
/// The full tree text is never built when it would be huge: an upper estimate of its length is
/// computed over the DAG first (saturating, linear in the number of distinct nodes), and the
/// tree is printed only when that estimate is at most `8 * max_chars + 1024`. The let form is
/// returned even when it too is longer than `max_chars` (it is the shortest print this crate
/// has).
///
/// # Examples
/// ```
/// use brunovsky_sym::{parse, text_or_let};
/// let e = parse("sin(x + y)").unwrap();
/// assert_eq!(text_or_let(&e, 80), "sin(x + y)");
/// let mut big = parse("x").unwrap();
/// for _ in 0..40 {
///     big = (&big + 1) * (&big + 2);
/// }
/// let t = text_or_let(&big, 1000);
/// assert!(t.starts_with("s1 = ") && t.len() < 10_000);
/// ```
pub fn text_or_let(e: &Expr, max_chars: usize) -> String {
    match short_text(e, max_chars) {
        Some(t) => t,
        None => let_bind(std::slice::from_ref(e), LetOptions::default()).to_text(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse;

    #[test]
    fn the_text_length_estimate_is_an_upper_bound_within_a_small_factor() {
        let cases = [
            "x",
            "-x",
            "x - y",
            "2*x^2",
            "x^2*y^2",
            "1/x",
            "1/sqrt(x)",
            "-3/(4*sin(1))",
            "x^(-3/2)",
            "sqrt(x)^(3/2)",
            "(x + 1)/(2*(y - 1))",
            "-(x + y)/3",
            "x/(2*y*z^2)",
            "sin(x)^2 + cos(x)^2 - 1",
            "exp(-x/4)*abs(y - 1/N)",
            "(a + b)^(1/3)*pi - 7/9",
            "1.5*x - 2.25e-7/y",
            "-F1*x3/J1 + K*x1/(J1*N^2) - K*x2/(J1*N)",
            "tan(x)^-2",
            "ln(1 + x^2)^3/(1 - x)^4",
            "y/(a*b*c*d*e*f*g*h)",
            "2*a^2*b^2*c^2*d^2",
            "sqrt(1/x) + (1/x)^(1/3) + sin(1/x) + 1/x^2 + 1/sqrt(x)",
            "-x/2/(a + b)",
        ];
        for src in cases {
            let e = parse(src).unwrap();
            let len = e.to_text().len() as u64;
            let est = text_len_estimate(&e);
            assert!(est >= len, "{src}: estimate {est} < {len} ({})", e.to_text());
            assert!(est <= 5 * len + 16, "{src}: estimate {est} vs {len}");
        }
        // a repeated subexpression is counted at every use, saturating
        let mut e = parse("x").unwrap();
        for _ in 0..80 {
            e = (&e + 1) * (&e + 2);
        }
        assert_eq!(text_len_estimate(&e), u64::MAX);
    }

    #[test]
    fn prefixes_and_names() {
        assert_eq!(letters(1), "a");
        assert_eq!(letters(26), "z");
        assert_eq!(letters(27), "aa");
        assert!(confusable("s1", "s") && confusable("s_12", "s"));
        assert!(!confusable("s", "s") && !confusable("sx1", "s") && !confusable("s_", "s"));
        let free: HashSet<&str> = ["s1", "sa_2", "x"].into_iter().collect();
        assert_eq!(choose_prefix("s", &free), "sb");
        assert_eq!(LetOptions::default().prefix("9_").get_prefix(), "s");
    }
}
