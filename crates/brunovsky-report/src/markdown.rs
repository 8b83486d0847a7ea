//! The report as Markdown: headings, prose, formulas as LaTeX (`$$ … $$`,
//! or a text block when no LaTeX form exists), tables as pipe tables, plots as
//! links to `plots/*.svg` with their data files.

use std::fmt::Write as _;

use crate::model::{Block, Cell, Report, Section, Table};
use crate::published::Status;

/// Renders the report as Markdown.
pub fn render(report: &Report) -> String {
    let mut m = String::new();
    let _ = writeln!(m, "# {}\n", report.title);
    for b in &report.intro {
        block(&mut m, "intro", b);
    }
    for (i, s) in report.sections.iter().enumerate() {
        let _ = writeln!(m, "- [{}. {}](#{})", i + 1, s.title, s.id);
    }
    m.push('\n');
    for (i, s) in report.sections.iter().enumerate() {
        section(&mut m, i + 1, s);
    }
    m
}

fn section(m: &mut String, n: usize, s: &Section) {
    let _ = writeln!(m, "<a id=\"{}\"></a>\n\n## {n}. {}\n", s.id, s.title);
    for b in &s.blocks {
        block(m, &s.id, b);
    }
}

fn block(m: &mut String, sid: &str, b: &Block) {
    match b {
        Block::Heading(t) => {
            let _ = writeln!(m, "### {t}\n");
        }
        Block::Prose(t) => {
            let _ = writeln!(m, "{t}\n");
        }
        Block::Note(t) => {
            let _ = writeln!(m, "> **Note.** {t}\n");
        }
        Block::Code(t) => {
            let _ = writeln!(m, "```\n{t}\n```\n");
        }
        Block::Formula(f) => {
            let label = f
                .label
                .as_deref()
                .map(|l| format!(" \\quad \\text{{({l})}}"))
                .unwrap_or_default();
            if f.latex.is_empty() {
                let label = f
                    .label
                    .as_deref()
                    .map(|l| format!("   ({l})"))
                    .unwrap_or_default();
                let _ = writeln!(m, "```text\n{}{label}\n```\n", f.text);
            } else {
                let _ = writeln!(m, "$$\n{}{label}\n$$\n", f.latex);
            }
        }
        Block::Table(t) => {
            m.push_str(&table(t));
            let _ = writeln!(m, "Data: `data/{sid}-{}.csv`\n", t.id);
        }
        Block::Plot(p) => {
            let _ = writeln!(
                m,
                "![{}](plots/{sid}-{}.svg)\n\n*{}* Data: `data/{sid}-{}.csv`\n",
                p.id, p.id, p.caption, p.id
            );
        }
        Block::PlotGrid(ps) => {
            for p in ps {
                let _ = writeln!(m, "![{}](plots/{sid}-{}.svg)", p.id, p.id);
            }
            m.push('\n');
            for p in ps {
                let _ = writeln!(m, "- *{}* Data: `data/{sid}-{}.csv`", p.caption, p.id);
            }
            m.push('\n');
        }
    }
}

/// One table as a Markdown pipe table with its caption in bold above it.
pub fn table(t: &Table) -> String {
    render_table(t, false)
}

/// One table as a Markdown pipe table with its caption in bold above it, as in `report.md`,
/// except that every formula cell (code) is shown as `‹formula›` and a "not reproduced"
/// verdict on a formula without it: the structure and verdicts of a table, independent of how
/// the expression engine prints (for snapshots).
pub fn table_without_formulas(t: &Table) -> String {
    render_table(t, true)
}

fn render_table(t: &Table, redact: bool) -> String {
    let mut m = String::new();
    let _ = writeln!(m, "**{}**\n", t.caption);
    let cell = |s: &str| s.replace('|', "\\|").replace('\n', " ");
    let _ = writeln!(
        m,
        "| {} |",
        t.columns.iter().map(|c| cell(c)).collect::<Vec<_>>().join(" | ")
    );
    let _ = writeln!(m, "|{}", t.columns.iter().map(|_| "---|").collect::<String>());
    for r in &t.rows {
        let has_formula = r.iter().any(|c| matches!(c, Cell::Code(_)));
        let text = |c: &Cell| match c {
            Cell::Code(_) if redact => "‹formula›".to_string(),
            Cell::Status(Status::NotReproduced { .. }) if redact && has_formula => {
                "not reproduced (ours: ‹formula›)".to_string()
            }
            other => other.to_text(),
        };
        let _ = writeln!(
            m,
            "| {} |",
            r.iter().map(|c| cell(&text(c))).collect::<Vec<_>>().join(" | ")
        );
    }
    m.push('\n');
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pipes_in_cells_are_escaped() {
        let mut t = Table::new("t", "Cap", &["a", "b"]);
        t.row(vec![Cell::text("x|y"), Cell::num(1.5, 1)]);
        assert_eq!(table(&t), "**Cap**\n\n| a | b |\n|---|---|\n| x\\|y | 1.5 |\n\n");
    }

    #[test]
    fn redaction_hides_formulas_but_keeps_verdicts() {
        let mut t = Table::published("t", "Cap");
        t.claim(
            "beta",
            "J1/K",
            "J1*J2/K",
            "x",
            Status::NotReproduced {
                ours: "J1*J2/K".into(),
            },
        );
        let r = table_without_formulas(&t);
        assert!(
            r.contains("| beta | ‹formula› | ‹formula› | ‹formula› | not reproduced (ours: ‹formula›) |"),
            "{r}"
        );
    }
}
