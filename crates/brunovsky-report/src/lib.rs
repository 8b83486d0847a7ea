//! # brunovsky-report
//!
//! The brunovsky report: one command (`cargo xtask report`) that reproduces,
//! checks and extends the course material — the flexible-joint homework and
//! the lecture slides — and writes a self-contained HTML file, a Markdown
//! version and the data behind every table and plot.
//!
//! The public API is this page, flat:
//!
//! - building: [`Options`], [`all_sections`] (each a [`SectionSpec`]),
//!   [`build_report`] / [`build_sections`] with their [`Progress`], and [`run`]
//!   (build and write), [`default_out_dir`];
//! - the document model: a [`Report`] of [`Section`]s of [`Block`]s (prose,
//!   [`Formula`]s, [`Table`]s of [`Cell`]s, [`Plot`]s with their [`DataTable`]
//!   of [`Value`]s);
//! - published numbers: a number as printed ([`Published`]) and the verdict
//!   on ours ([`Status`]): reproduced when ours, rounded to the printed
//!   precision, prints the same digits;
//! - writing: [`write_report`] (all or nothing), [`html_escape`],
//!   [`markdown_table_without_formulas`] (the snapshot form of a table);
//! - errors: [`ReportError`], and [`BoxError`] for a section's builder.
//!
//! Inside (private modules, for whoever changes the report): `model.rs`,
//! `published.rs`, `math.rs` (formulas in MathML, LaTeX and text at once),
//! `plot/` (line plots, heat maps, category maps, phase portraits and arm
//! drawings as SVG strings, one file per kind), `html.rs`, `markdown.rs`,
//! `output.rs`, and `sections/`, the report's content, one module per section.
//!
//! # Examples
//! ```
//! use brunovsky_report::{Published, Section, Table};
//! let mut s = Section::new("demo", "Demo");
//! let mut t = Table::published("sums", "A printed number and ours");
//! t.compare("sum |theta1|", Published::new("97.19").unwrap(), 97.186514);
//! s.table(t);
//! let status = s.tables().next().unwrap().rows()[0][4].to_text();
//! assert_eq!(status, "reproduced");
//! ```

mod error;
mod html;
mod markdown;
mod math;
mod model;
mod output;
mod plot;
mod published;
mod sections;

use std::path::{Path, PathBuf};
use std::time::Instant;

pub use error::{BoxError, ReportError};
pub use html::escape as html_escape;
pub use markdown::table_without_formulas as markdown_table_without_formulas;
pub use model::{Block, Cell, DataTable, Formula, Plot, Report, Section, Table, Value};
pub use output::write_report;
pub use published::{Published, Status};
pub use sections::all as all_sections;

pub(crate) use math::Math;

/// How the report is built.
#[derive(Clone, Debug)]
pub struct Options {
    /// Coarse grids and short sweeps (for CI and tests).
    pub quick: bool,
    /// The workspace root, where inputs such as `systems/` and
    /// `target/bench-compare/results.json` are looked up.
    pub workspace_root: PathBuf,
}

impl Default for Options {
    /// Full grids; the workspace this crate was built in.
    fn default() -> Self {
        Options {
            quick: false,
            workspace_root: workspace_root(),
        }
    }
}

/// The workspace root this crate was built in (two levels above its manifest).
fn workspace_root() -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    dir.ancestors().nth(2).unwrap_or(dir).to_path_buf()
}

/// The default output directory: `<workspace>/target/report`.
pub fn default_out_dir() -> PathBuf {
    workspace_root().join("target").join("report")
}

/// A section of the report: its id, title and the function that fills it.
#[derive(Clone, Copy, Debug)]
pub struct SectionSpec {
    /// Anchor and data-file prefix.
    pub id: &'static str,
    /// Heading (and progress line).
    pub title: &'static str,
    /// Fills the (empty) section; any error aborts the report naming the section.
    pub build: fn(&Options, &mut Section) -> Result<(), BoxError>,
}

/// What [`build_report`] tells its observer.
#[derive(Clone, Copy, Debug)]
pub enum Progress<'a> {
    /// Section `index` of `total` (1-based) starts.
    Started {
        /// 1-based position.
        index: usize,
        /// Number of sections.
        total: usize,
        /// Its title.
        title: &'a str,
    },
    /// It finished after `seconds`.
    Finished {
        /// 1-based position.
        index: usize,
        /// Wall-clock seconds.
        seconds: f64,
    },
}

/// Builds every section of [`all_sections`] in order.
///
/// # Errors
/// [`ReportError::Section`] naming the first section that failed.
pub fn build_report(opts: &Options, mut progress: impl FnMut(Progress<'_>)) -> Result<Report, ReportError> {
    build_sections(opts, &sections::all(), &mut progress)
}

/// Builds the given sections in order (see [`build_report`]).
///
/// # Errors
/// [`ReportError::Section`] naming the first section that failed.
pub fn build_sections(
    opts: &Options,
    specs: &[SectionSpec],
    progress: &mut dyn FnMut(Progress<'_>),
) -> Result<Report, ReportError> {
    let total = specs.len();
    let mut report = Report {
        title: "brunovsky: feedback linearization and robot control, reproduced and checked".into(),
        intro: sections::intro(opts),
        sections: Vec::with_capacity(total),
        timings: Vec::with_capacity(total),
        quick: opts.quick,
    };
    for (i, spec) in specs.iter().enumerate() {
        progress(Progress::Started {
            index: i + 1,
            total,
            title: spec.title,
        });
        let start = Instant::now();
        let mut section = Section::new(spec.id, spec.title);
        (spec.build)(opts, &mut section).map_err(|source| ReportError::Section {
            index: i + 1,
            title: spec.title.to_string(),
            source,
        })?;
        let seconds = start.elapsed().as_secs_f64();
        progress(Progress::Finished {
            index: i + 1,
            seconds,
        });
        report.sections.push(section);
        report.timings.push(seconds);
    }
    let summary = summary_table(&report);
    if !summary.rows.is_empty() {
        report.intro.push(Block::Prose(
            "Every comparison with a printed result, at a glance (each table is in its section, with the \
             differences). Some tables deliberately run a variant the course did not use — a tight tolerance \
             instead of ode45's defaults, the slide's ESM formula instead of the code's — to show which one \
             produced the printed numbers."
                .into(),
        ));
        report.intro.push(Block::Table(summary));
    }
    output::check_ids(&report)?;
    Ok(report)
}

/// One row per table of published numbers: section, table, reproduced, not reproduced.
fn summary_table(report: &Report) -> Table {
    let mut t = Table::new(
        "summary",
        "Checks of the course material's printed results",
        &["section", "table", "reproduced", "not reproduced"],
    );
    for (i, s) in report.sections.iter().enumerate() {
        for tb in s.tables().filter(|t| t.is_published()) {
            let (ok, bad) = tb.rows.iter().fold((0, 0), |(a, b), r| match r.last() {
                Some(Cell::Status(Status::Reproduced)) => (a + 1, b),
                Some(Cell::Status(_)) => (a, b + 1),
                _ => (a, b),
            });
            t.row(vec![
                Cell::text(format!("{}. {}", i + 1, s.title)),
                Cell::text(tb.caption.clone()),
                Cell::text(ok.to_string()),
                Cell::text(bad.to_string()),
            ]);
        }
    }
    t
}

/// Builds the report and writes it to `out` (see [`write_report`]); returns the directory written.
///
/// # Errors
/// Any error of [`build_report`] or [`write_report`]; nothing is written then.
pub fn run(opts: &Options, out: &Path, progress: impl FnMut(Progress<'_>)) -> Result<PathBuf, ReportError> {
    let report = build_report(opts, progress)?;
    output::write_report(&report, out)
}
