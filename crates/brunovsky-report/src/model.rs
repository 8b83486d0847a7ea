//! The document model: a [`Report`] of [`Section`]s, each a list of [`Block`]s
//! (prose, formulas, tables, plots), rendered to HTML and Markdown by
//! `html.rs` and `markdown.rs` and written with its data by `output.rs`.

use serde::Serialize;

use crate::published::{Published, Status};

/// The whole report: a title, an introduction and the sections in order.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// The report's title.
    pub title: String,
    /// Introductory blocks shown before the sections.
    pub intro: Vec<Block>,
    /// The sections, in reading order.
    pub sections: Vec<Section>,
    /// Wall-clock seconds each section took to compute, in section order.
    pub timings: Vec<f64>,
    /// Whether the report was built with coarse grids (`--quick`).
    pub quick: bool,
}

impl Report {
    /// All tables of all sections, with the id of the section that holds each.
    pub fn tables(&self) -> impl Iterator<Item = (&Section, &Table)> {
        self.sections.iter().flat_map(|s| s.tables().map(move |t| (s, t)))
    }
}

/// One section of the report: an id (used for anchors and data file names),
/// a title and its blocks.
#[derive(Clone, Debug, Serialize)]
pub struct Section {
    /// Anchor and file-name prefix: lowercase ASCII letters, digits and `-`.
    pub(crate) id: String,
    /// The heading shown.
    pub(crate) title: String,
    /// The content, in order.
    pub(crate) blocks: Vec<Block>,
    /// Extra data files (`data/<section>-<name>.json`) behind the section's results.
    pub(crate) attachments: Vec<Attachment>,
}

/// A JSON document written beside the report as `data/<section>-<name>.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Attachment {
    /// File stem (without section prefix or extension).
    pub name: String,
    /// The document.
    pub value: serde_json::Value,
}

impl Section {
    /// An empty section. `id` is turned into a slug (lowercase, `-` for other characters).
    pub fn new(id: &str, title: &str) -> Self {
        Section {
            id: slug(id),
            title: title.to_string(),
            blocks: Vec::new(),
            attachments: Vec::new(),
        }
    }
    /// The id: anchor and data-file prefix (a slug of the id given to [`Section::new`]).
    pub fn id(&self) -> &str {
        &self.id
    }
    /// The heading shown.
    pub fn title(&self) -> &str {
        &self.title
    }
    /// The content, in order.
    pub fn blocks(&self) -> &[Block] {
        &self.blocks
    }
    /// Appends a subheading.
    pub fn heading(&mut self, text: &str) -> &mut Self {
        self.blocks.push(Block::Heading(text.to_string()));
        self
    }
    /// Appends a paragraph. Text between backticks is shown as code.
    pub fn prose(&mut self, text: &str) -> &mut Self {
        self.blocks.push(Block::Prose(text.to_string()));
        self
    }
    /// Appends a highlighted remark (a discrepancy, a missing input, a caveat).
    pub fn note(&mut self, text: &str) -> &mut Self {
        self.blocks.push(Block::Note(text.to_string()));
        self
    }
    /// Appends a block of code or a command line, shown verbatim.
    pub fn code(&mut self, text: &str) -> &mut Self {
        self.blocks.push(Block::Code(text.to_string()));
        self
    }
    /// Appends a display formula.
    pub fn formula(&mut self, f: Formula) -> &mut Self {
        self.blocks.push(Block::Formula(f));
        self
    }
    /// Appends a table.
    pub fn table(&mut self, t: Table) -> &mut Self {
        self.blocks.push(Block::Table(t));
        self
    }
    /// Appends a plot.
    pub fn plot(&mut self, p: Plot) -> &mut Self {
        self.blocks.push(Block::Plot(p));
        self
    }
    /// Appends plots shown side by side (small multiples).
    pub fn plot_grid(&mut self, ps: Vec<Plot>) -> &mut Self {
        self.blocks.push(Block::PlotGrid(ps));
        self
    }
    /// Attaches a JSON data file.
    pub fn attach(&mut self, name: &str, value: serde_json::Value) -> &mut Self {
        self.attachments.push(Attachment {
            name: slug(name),
            value,
        });
        self
    }
    /// The section's tables, in order.
    pub fn tables(&self) -> impl Iterator<Item = &Table> {
        self.blocks.iter().filter_map(|b| match b {
            Block::Table(t) => Some(t),
            _ => None,
        })
    }
    /// The section's plots (including those in grids), in order.
    pub fn plots(&self) -> impl Iterator<Item = &Plot> {
        self.blocks.iter().flat_map(|b| match b {
            Block::Plot(p) => std::slice::from_ref(p).iter(),
            Block::PlotGrid(ps) => ps.iter(),
            _ => [].iter(),
        })
    }
}

/// One piece of a section.
#[derive(Clone, Debug, Serialize)]
#[serde(tag = "kind", content = "content", rename_all = "snake_case")]
pub enum Block {
    /// A subheading.
    Heading(String),
    /// A paragraph (backticks mark code).
    Prose(String),
    /// A highlighted remark.
    Note(String),
    /// Verbatim code or a command.
    Code(String),
    /// A display formula.
    Formula(Formula),
    /// A table.
    Table(Table),
    /// A plot.
    Plot(Plot),
    /// Plots side by side.
    PlotGrid(Vec<Plot>),
}

/// A display formula in three forms: presentation MathML (the fragment inside
/// `<math>`, for HTML), LaTeX (for Markdown) and plain text (the fallback).
#[derive(Clone, Debug, Serialize)]
pub struct Formula {
    /// An optional label shown beside it ("eq. 24").
    pub label: Option<String>,
    /// The MathML fragment without the outer `<math>` element; `None` shows the text form.
    pub mathml: Option<String>,
    /// LaTeX source (without `$$`); empty shows the text form in Markdown.
    pub latex: String,
    /// Plain-text form.
    pub text: String,
}

impl Formula {
    /// A formula known only as text (shown verbatim in both outputs).
    pub fn text(text: &str) -> Self {
        Formula {
            label: None,
            mathml: None,
            latex: String::new(),
            text: text.to_string(),
        }
    }
    /// A formula with all three forms.
    pub fn new(mathml: String, latex: String, text: String) -> Self {
        Formula {
            label: None,
            mathml: Some(mathml),
            latex,
            text,
        }
    }
    /// Sets the label.
    pub fn labeled(mut self, label: &str) -> Self {
        self.label = Some(label.to_string());
        self
    }
}

/// A table: a caption, column headings and rows of [`Cell`]s.
///
/// A table of published numbers has the columns
/// `quantity, published, ours, difference, status` (see [`Table::published`]).
#[derive(Clone, Debug, Serialize)]
pub struct Table {
    /// File-name part of `data/<section>-<id>.csv`.
    pub(crate) id: String,
    /// The caption shown above the table.
    pub(crate) caption: String,
    /// Column headings.
    pub(crate) columns: Vec<String>,
    /// Rows; each has one cell per column.
    pub(crate) rows: Vec<Vec<Cell>>,
}

/// The columns of a table of published numbers.
pub const PUBLISHED_COLUMNS: [&str; 5] = ["quantity", "published", "ours", "difference", "status"];

impl Table {
    /// An empty table with the given columns.
    pub fn new(id: &str, caption: &str, columns: &[&str]) -> Self {
        Table {
            id: slug(id),
            caption: caption.to_string(),
            columns: columns.iter().map(|c| c.to_string()).collect(),
            rows: Vec::new(),
        }
    }
    /// The id: file-name part of `data/<section>-<id>.csv` (a slug of the id given to [`Table::new`]).
    pub fn id(&self) -> &str {
        &self.id
    }
    /// The caption shown above the table.
    pub fn caption(&self) -> &str {
        &self.caption
    }
    /// The column headings.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }
    /// The rows, each with one cell per column (checked by [`Table::row`]).
    pub fn rows(&self) -> &[Vec<Cell>] {
        &self.rows
    }
    /// An empty table of published numbers: `quantity, published, ours, difference, status`.
    pub fn published(id: &str, caption: &str) -> Self {
        Table::new(id, caption, &PUBLISHED_COLUMNS)
    }
    /// Whether this is a table of published numbers (by its columns).
    pub fn is_published(&self) -> bool {
        self.columns.iter().map(String::as_str).eq(PUBLISHED_COLUMNS)
    }
    /// Appends a row.
    ///
    /// # Panics
    /// If the row's length differs from the number of columns (a bug in the section).
    #[track_caller]
    pub fn row(&mut self, cells: Vec<Cell>) -> &mut Self {
        assert_eq!(cells.len(), self.columns.len(), "table `{}`: row length", self.id);
        self.rows.push(cells);
        self
    }
    /// Appends a published number and ours: the status is decided by
    /// [`Published::check`] (our value rounded to the printed precision).
    /// `ours` is shown with 4 more decimals than were printed.
    ///
    /// # Panics
    /// If the table is not a table of published numbers.
    #[track_caller]
    pub fn compare(&mut self, quantity: &str, published: Published, ours: f64) -> &mut Self {
        assert!(
            self.is_published(),
            "table `{}` is not a table of published numbers",
            self.id
        );
        // A count printed as an integer (steps, evaluations) is shown as one when ours is integral.
        let decimals = if published.decimals() == 0 && ours.fract() == 0.0 {
            0
        } else {
            published.decimals() + 4
        };
        let status = published.check(ours);
        let difference = ours - published.value();
        self.rows.push(vec![
            Cell::Text(quantity.to_string()),
            Cell::Published(published),
            Cell::Num {
                value: ours,
                decimals,
            },
            Cell::Num {
                value: difference,
                decimals,
            },
            Cell::Status(status),
        ]);
        self
    }
    /// Appends a checked claim whose comparison is not numeric (a formula):
    /// the printed claim, ours, their difference and the verdict.
    ///
    /// # Panics
    /// If the table is not a table of published numbers.
    #[track_caller]
    pub fn claim(
        &mut self,
        quantity: &str,
        printed: &str,
        ours: &str,
        difference: &str,
        status: Status,
    ) -> &mut Self {
        assert!(
            self.is_published(),
            "table `{}` is not a table of published numbers",
            self.id
        );
        self.rows.push(vec![
            Cell::Text(quantity.to_string()),
            Cell::Code(printed.to_string()),
            Cell::Code(ours.to_string()),
            Cell::Code(difference.to_string()),
            Cell::Status(status),
        ]);
        self
    }
}

/// One table cell.
#[derive(Clone, Debug, Serialize)]
#[serde(tag = "kind", content = "content", rename_all = "snake_case")]
pub enum Cell {
    /// Plain text.
    Text(String),
    /// Code or a formula in text form (monospace).
    Code(String),
    /// A number shown with a fixed number of decimals.
    Num {
        /// The value.
        value: f64,
        /// Decimals shown.
        decimals: usize,
    },
    /// A number shown in scientific notation with `digits` significant digits.
    Sci {
        /// The value.
        value: f64,
        /// Significant digits shown.
        digits: usize,
    },
    /// A number as printed in the course material.
    Published(Published),
    /// The verdict of a comparison.
    Status(Status),
}

impl Cell {
    /// The cell as plain text (as shown in Markdown and CSV).
    pub fn to_text(&self) -> String {
        match self {
            Cell::Text(s) | Cell::Code(s) => s.clone(),
            Cell::Num { value, decimals } => fmt_fixed(*value, *decimals),
            Cell::Sci { value, digits } => fmt_sci(*value, *digits),
            Cell::Published(p) => p.printed().to_string(),
            Cell::Status(s) => s.to_string(),
        }
    }
    /// A fixed-decimals number cell.
    pub fn num(value: f64, decimals: usize) -> Self {
        Cell::Num { value, decimals }
    }
    /// A scientific-notation number cell.
    pub fn sci(value: f64, digits: usize) -> Self {
        Cell::Sci { value, digits }
    }
    /// A text cell.
    pub fn text(s: impl Into<String>) -> Self {
        Cell::Text(s.into())
    }
    /// A code cell.
    pub fn code(s: impl Into<String>) -> Self {
        Cell::Code(s.into())
    }
}

/// `value` with `decimals` decimals; `-0.00` is shown as `0.00`; non-finite as `NaN`, `inf`, `-inf`.
pub fn fmt_fixed(value: f64, decimals: usize) -> String {
    if !value.is_finite() {
        return format!("{value}");
    }
    let s = format!("{value:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// `value` in scientific notation with `digits` significant digits (`1.23e-4`).
pub fn fmt_sci(value: f64, digits: usize) -> String {
    if !value.is_finite() {
        return format!("{value}");
    }
    if value == 0.0 {
        return "0".to_string();
    }
    format!("{:.*e}", digits.saturating_sub(1), value)
}

/// A plot: an SVG document (inlined in HTML, a file beside the Markdown) and
/// the data behind it.
#[derive(Clone, Debug, Serialize)]
pub struct Plot {
    /// File-name part of `data/<section>-<id>.csv` and `plots/<section>-<id>.svg`.
    pub(crate) id: String,
    /// The caption shown under the plot.
    pub(crate) caption: String,
    /// The SVG document.
    #[serde(skip)]
    pub(crate) svg: String,
    /// The data drawn, in long form (one row per point).
    #[serde(skip)]
    pub(crate) data: DataTable,
}

impl Plot {
    /// The id: file-name part of `data/<section>-<id>.csv` and `plots/<section>-<id>.svg` (a slug).
    pub fn id(&self) -> &str {
        &self.id
    }
    /// The caption shown under the plot.
    pub fn caption(&self) -> &str {
        &self.caption
    }
    /// The SVG document.
    pub fn svg(&self) -> &str {
        &self.svg
    }
    /// The data drawn, in long form (one row per point).
    pub fn data(&self) -> &DataTable {
        &self.data
    }
}

/// Columns of numbers or text: the data behind a plot, written as CSV.
#[derive(Clone, Debug, Default, Serialize)]
pub struct DataTable {
    /// Column names.
    pub columns: Vec<String>,
    /// Rows, each with one value per column.
    pub rows: Vec<Vec<Value>>,
}

/// One value of a [`DataTable`].
#[derive(Clone, Debug, Serialize)]
#[serde(untagged)]
pub enum Value {
    /// A number (written with full precision).
    Num(f64),
    /// A label.
    Text(String),
}

impl DataTable {
    /// An empty table with the given columns.
    pub fn new(columns: &[&str]) -> Self {
        DataTable {
            columns: columns.iter().map(|c| c.to_string()).collect(),
            rows: Vec::new(),
        }
    }
    /// The table as CSV (RFC 4180 quoting; numbers in Rust's shortest round-trip form).
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        push_csv_row(&mut out, self.columns.iter().map(|c| csv_field(c)));
        for r in &self.rows {
            push_csv_row(
                &mut out,
                r.iter().map(|v| match v {
                    Value::Num(x) => format!("{x}"),
                    Value::Text(s) => csv_field(s),
                }),
            );
        }
        out
    }
}

impl Table {
    /// The table as CSV: numbers with full precision, other cells as shown.
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        push_csv_row(&mut out, self.columns.iter().map(|c| csv_field(c)));
        for r in &self.rows {
            push_csv_row(
                &mut out,
                r.iter().map(|c| match c {
                    Cell::Num { value, .. } | Cell::Sci { value, .. } => format!("{value}"),
                    other => csv_field(&other.to_text()),
                }),
            );
        }
        out
    }
}

fn push_csv_row(out: &mut String, fields: impl Iterator<Item = String>) {
    let mut first = true;
    for f in fields {
        if !first {
            out.push(',');
        }
        first = false;
        out.push_str(&f);
    }
    out.push('\n');
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Lowercase ASCII letters and digits, other characters collapsed to single `-`.
pub fn slug(s: &str) -> String {
    let mut out = String::new();
    for c in s.chars() {
        if c.is_ascii_alphanumeric() {
            out.push(c.to_ascii_lowercase());
        } else if !out.ends_with('-') && !out.is_empty() {
            out.push('-');
        }
    }
    while out.ends_with('-') {
        out.pop();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slug_collapses_and_trims() {
        assert_eq!(slug("x' = a x^2 + u"), "x-a-x-2-u");
        assert_eq!(slug("RMRC: J_d^-1"), "rmrc-j-d-1");
    }

    #[test]
    fn fixed_format_has_no_negative_zero() {
        assert_eq!(fmt_fixed(-0.0001, 2), "0.00");
        assert_eq!(fmt_fixed(-0.006, 2), "-0.01");
        assert_eq!(fmt_sci(1.23456e-4, 3), "1.23e-4");
    }

    #[test]
    fn csv_quotes_commas_and_quotes() {
        let mut d = DataTable::new(&["name", "x"]);
        d.rows.push(vec![Value::Text("a, \"b\"".into()), Value::Num(0.1)]);
        assert_eq!(d.to_csv(), "name,x\n\"a, \"\"b\"\"\",0.1\n");
    }

    #[test]
    fn compare_row_decides_status_from_rounding() {
        let mut t = Table::published("t", "c");
        t.compare("a", Published::new("413.28").unwrap(), 413.275009);
        t.compare("b", Published::new("413.28").unwrap(), 413.27499);
        assert!(matches!(t.rows[0][4], Cell::Status(Status::Reproduced)));
        assert_eq!(t.rows[1][4].to_text(), "not reproduced (ours: 413.27)");
        assert_eq!(t.rows[0][2].to_text(), "413.275009");
    }
}
