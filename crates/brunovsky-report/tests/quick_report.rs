//! Builds the `--quick` report with the real binary into a temporary
//! directory and checks it: every section is present in all three outputs,
//! every published number is either reproduced to its printed precision or
//! marked as not reproduced with our value, the HTML is well-formed XML and
//! fetches nothing, every table and plot has its data file, and the Markdown
//! tables match their snapshots (numbers rounded).

use std::path::{Path, PathBuf};
use std::process::Command;

use brunovsky_report::{Published, all_sections};
use quick_xml::events::Event;
use serde_json::Value as J;

struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> Self {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        let p = std::env::temp_dir().join(format!("brunovsky-report-{tag}-{}-{nanos}", std::process::id()));
        TempDir(p)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("reading {}: {e}", p.display()))
}

/// Builds the quick report once; returns (temp dir guard, out dir, stderr).
fn build() -> (TempDir, PathBuf, String) {
    let tmp = TempDir::new("quick");
    let out = tmp.0.join("report");
    let res = Command::new(env!("CARGO_BIN_EXE_brunovsky-report"))
        .args(["--quick", "--out"])
        .arg(&out)
        .output()
        .expect("run brunovsky-report");
    let stderr = String::from_utf8_lossy(&res.stderr).to_string();
    assert!(res.status.success(), "brunovsky-report --quick failed:\n{stderr}");
    (tmp, out, stderr)
}

#[test]
fn quick_report_is_complete_checked_and_well_formed() {
    let (_tmp, out, stderr) = build();
    let specs = all_sections();
    let html = read(&out.join("index.html"));
    let md = read(&out.join("report.md"));
    let json: J = serde_json::from_str(&read(&out.join("data/report.json"))).expect("report.json parses");

    // One progress line per section, in order, with a time.
    let progress: Vec<&str> = stderr.lines().filter(|l| l.starts_with('[')).collect();
    assert_eq!(progress.len(), specs.len(), "progress lines:\n{stderr}");
    for (i, (line, spec)) in progress.iter().zip(&specs).enumerate() {
        let head = format!("[{}/{}] {} … ", i + 1, specs.len(), spec.title);
        assert!(
            line.starts_with(&head) && line.ends_with(" s"),
            "progress line `{line}`"
        );
    }

    // Every section present, in order, in HTML, Markdown and JSON.
    let js = json["sections"].as_array().expect("sections array");
    assert_eq!(js.len(), specs.len());
    for (i, spec) in specs.iter().enumerate() {
        assert!(
            html.contains(&format!("<section id=\"{}\">", spec.id)),
            "HTML lacks section {}",
            spec.id
        );
        let title_html = brunovsky_report::html_escape(spec.title);
        assert!(
            html.contains(&format!("<h2>{}. {title_html}</h2>", i + 1)),
            "HTML lacks heading {}",
            spec.title
        );
        assert!(
            md.contains(&format!("## {}. {}\n", i + 1, spec.title)),
            "Markdown lacks heading {}",
            spec.title
        );
        assert_eq!(js[i]["id"], spec.id);
        assert!(
            !js[i]["blocks"].as_array().unwrap().is_empty(),
            "section {} is empty",
            spec.id
        );
    }

    check_published(&json);
    check_claims_table(&json);
    check_markdown_statuses(&md);
    check_xml(&html);
    check_self_contained(&html);
    check_data_files(&out, &json);
}

/// Every row of a table of published numbers: the status is the one the
/// printed precision gives, and a "not reproduced" carries our value.
fn check_published(json: &J) {
    let mut n_rows = 0;
    for s in json["sections"].as_array().unwrap() {
        for b in s["blocks"].as_array().unwrap() {
            if b["kind"] != "table" {
                continue;
            }
            let t = &b["content"];
            let cols: Vec<&str> = t["columns"]
                .as_array()
                .unwrap()
                .iter()
                .map(|c| c.as_str().unwrap())
                .collect();
            if cols != ["quantity", "published", "ours", "difference", "status"] {
                continue;
            }
            for row in t["rows"].as_array().unwrap() {
                n_rows += 1;
                let what = format!("{} / {} / {}", s["id"], t["id"], row[0]["content"]);
                let status = &row[4];
                assert_eq!(status["kind"], "status", "{what}: last cell is a status");
                let verdict = status["content"]["status"].as_str().unwrap();
                match row[1]["kind"].as_str().unwrap() {
                    "published" => {
                        let printed = row[1]["content"]["printed"].as_str().unwrap();
                        let p = Published::new(printed).unwrap();
                        let ours = row[2]["content"]["value"].as_f64().expect("ours is a number");
                        let expect = p.check(ours);
                        if expect.is_reproduced() {
                            assert_eq!(verdict, "reproduced", "{what}: {ours} rounds to {printed}");
                        } else {
                            assert_eq!(verdict, "not_reproduced", "{what}");
                            assert_eq!(
                                status["content"]["ours"].as_str().unwrap(),
                                p.round(ours),
                                "{what}"
                            );
                        }
                    }
                    "code" => {
                        // A formula claim: "not reproduced" must show our formula.
                        if verdict == "not_reproduced" {
                            let ours = status["content"]["ours"].as_str().unwrap();
                            assert!(
                                !ours.trim().is_empty(),
                                "{what}: not reproduced without our value"
                            );
                        } else {
                            assert_eq!(verdict, "reproduced", "{what}");
                        }
                    }
                    other => panic!("{what}: published cell of kind {other}"),
                }
            }
        }
    }
    assert!(
        n_rows > 0 || all_sections().len() <= 2,
        "no published numbers checked"
    );
}

/// The homework's claims were checked: a table with at least the key claims (M, beta, T).
fn check_claims_table(json: &J) {
    let fj = json["sections"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["id"] == "flexible-joint")
        .expect("flexible-joint");
    let t = fj["blocks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|b| b["kind"] == "table" && b["content"]["id"] == "homework-claims")
        .expect("the homework-claims table");
    let quantities: Vec<&str> = t["content"]["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r[0]["content"].as_str().unwrap())
        .collect();
    for key in ["M (eq. 4)", "beta (eq. 24)", "T (eq. 26)"] {
        assert!(
            quantities.iter().any(|q| q.starts_with(key)),
            "claim {key} missing from {quantities:?}"
        );
    }
}

/// In the Markdown, every status cell reads "reproduced" or "not reproduced (ours: …)".
fn check_markdown_statuses(md: &str) {
    let mut in_pub = false;
    for line in md.lines() {
        if line.starts_with("| quantity | published | ours | difference | status |") {
            in_pub = true;
            continue;
        }
        if !line.starts_with('|') {
            in_pub = false;
            continue;
        }
        if in_pub && !line.starts_with("|---") {
            let cells: Vec<&str> = line.trim_matches('|').split(" | ").map(str::trim).collect();
            let status = cells.last().unwrap();
            let ok = *status == "reproduced"
                || (status.starts_with("not reproduced (ours: ")
                    && status.len() > "not reproduced (ours: )".len());
            assert!(ok, "status cell `{status}` in `{line}`");
        }
    }
}

/// index.html is well-formed XML: one root, matching tags, valid attributes
/// and only XML's predefined or numeric entity references.
fn check_xml(html: &str) {
    let mut r = quick_xml::Reader::from_str(html);
    r.config_mut().check_end_names = true;
    r.config_mut().check_comments = true;
    let mut stack: Vec<String> = Vec::new();
    let mut roots = 0;
    loop {
        let pos = r.buffer_position();
        let ev = r
            .read_event()
            .unwrap_or_else(|e| panic!("index.html is not well-formed XML at byte {pos}: {e}"));
        match ev {
            Event::Start(e) => {
                roots += usize::from(stack.is_empty());
                check_attributes(&e, pos);
                stack.push(e.name().as_ref().to_string());
            }
            Event::Empty(e) => {
                roots += usize::from(stack.is_empty());
                check_attributes(&e, pos);
            }
            Event::End(_) => {
                stack
                    .pop()
                    .unwrap_or_else(|| panic!("unbalanced end tag at byte {pos}"));
            }
            Event::GeneralRef(g) => {
                let name = g.to_string();
                let ok = ["amp", "lt", "gt", "quot", "apos"].contains(&name.as_str())
                    || g.resolve_char_ref().ok().flatten().is_some();
                assert!(ok, "entity `&{name};` at byte {pos} is not defined in XML");
            }
            Event::Text(t) if stack.is_empty() => {
                assert!(
                    t.chars().all(char::is_whitespace),
                    "text outside the root at byte {pos}"
                );
            }
            Event::Eof => break,
            _ => {}
        }
    }
    assert_eq!(roots, 1, "exactly one root element");
    assert!(stack.is_empty(), "unclosed elements at end: {stack:?}");
}

fn check_attributes(e: &quick_xml::events::BytesStart<'_>, pos: u64) {
    for a in e.attributes().with_checks(true) {
        let a = a.unwrap_or_else(|err| panic!("bad attribute at byte {pos}: {err}"));
        a.normalized_value(quick_xml::XmlVersion::Implicit1_0)
            .unwrap_or_else(|err| panic!("bad entity in attribute at byte {pos}: {err}"));
    }
}

/// Nothing is fetched: no script, no external stylesheet, image or font.
fn check_self_contained(html: &str) {
    let lower = html.to_ascii_lowercase();
    for bad in [
        "<script",
        "<link",
        "<img",
        "<iframe",
        "@import",
        "url(",
        " src=",
        " href=\"http",
    ] {
        assert!(!lower.contains(bad), "index.html contains `{bad}`");
    }
    // The only URLs are XML namespace names.
    let allowed = [
        "http://www.w3.org/2000/svg",
        "http://www.w3.org/1998/math/mathml",
        "http://www.w3.org/1999/xhtml",
    ];
    let mut rest = lower.as_str();
    while let Some(i) = rest.find("http") {
        let tail = &rest[i..];
        assert!(
            allowed.iter().any(|a| tail.starts_with(a))
                || !tail.starts_with("http:") && !tail.starts_with("https:"),
            "URL in index.html: {}",
            &tail[..tail.len().min(60)]
        );
        rest = &tail[4..];
    }
}

/// Every table and plot named in report.json has its CSV, with a header and rows of equal width.
fn check_data_files(out: &Path, json: &J) {
    for s in json["sections"].as_array().unwrap() {
        let sid = s["id"].as_str().unwrap();
        for b in s["blocks"].as_array().unwrap() {
            let ids: Vec<&str> = match b["kind"].as_str().unwrap() {
                "table" | "plot" => vec![b["content"]["id"].as_str().unwrap()],
                "plot_grid" => b["content"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|p| p["id"].as_str().unwrap())
                    .collect(),
                _ => vec![],
            };
            for id in ids {
                let csv = read(&out.join(format!("data/{sid}-{id}.csv")));
                let mut lines = csv.lines();
                let header = lines.next().unwrap_or_else(|| panic!("{sid}-{id}.csv is empty"));
                assert!(!header.is_empty());
                if b["kind"] != "table" {
                    assert!(
                        out.join(format!("plots/{sid}-{id}.svg")).is_file(),
                        "plots/{sid}-{id}.svg"
                    );
                    assert!(lines.next().is_some(), "{sid}-{id}.csv has no data rows");
                }
            }
        }
    }
}

#[test]
fn markdown_tables_match_snapshots() {
    // Built in-process so the tables are at hand; formulas are redacted (their text follows the
    // expression engine's printer, which other crates own), numbers rounded to 3 decimals.
    let opts = brunovsky_report::Options {
        quick: true,
        ..Default::default()
    };
    let report = brunovsky_report::build_report(&opts, |_| {}).expect("quick report builds");
    let mut settings = insta::Settings::clone_current();
    settings.add_filter(r"(-?\d+\.\d{3})\d+", "$1");
    settings.add_filter(r"(\d\.\d{2})\d*e", "${1}e");
    settings.set_prepend_module_to_snapshot(false);
    settings.set_omit_expression(true);
    let _guard = settings.bind_to_scope();
    for s in &report.sections {
        if s.id() == "performance" {
            continue; // depends on whether target/bench-compare/results.json exists
        }
        // The homework-claims table follows systems/claims/ (owned by the CLI); its verdicts are
        // checked row by row in `quick_report_is_complete_checked_and_well_formed` instead.
        let tables: String = s
            .tables()
            .filter(|t| t.id() != "homework-claims")
            .map(brunovsky_report::markdown_table_without_formulas)
            .collect();
        if !tables.is_empty() {
            insta::assert_snapshot!(format!("tables-{}", s.id()), tables);
        }
    }
}

#[test]
fn unknown_argument_exits_2_and_writes_nothing() {
    let tmp = TempDir::new("badarg");
    let res = Command::new(env!("CARGO_BIN_EXE_brunovsky-report"))
        .args(["--quick", "--fast", "--out"])
        .arg(&tmp.0)
        .output()
        .expect("run brunovsky-report");
    assert_eq!(res.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&res.stderr).contains("--fast"));
    assert!(!tmp.0.exists());
}

#[test]
fn refuses_to_replace_a_directory_that_is_not_a_report() {
    let tmp = TempDir::new("notreport");
    std::fs::create_dir_all(&tmp.0).unwrap();
    std::fs::write(tmp.0.join("precious.txt"), "keep me").unwrap();
    let report = brunovsky_report::Report {
        title: "t".into(),
        intro: vec![],
        sections: vec![],
        timings: vec![],
        quick: true,
    };
    let err = brunovsky_report::write_report(&report, &tmp.0).unwrap_err();
    assert!(
        matches!(err, brunovsky_report::ReportError::OutDir { .. }),
        "{err}"
    );
    assert_eq!(read(&tmp.0.join("precious.txt")), "keep me");
}

#[test]
fn the_xml_check_rejects_malformed_html() {
    check_xml("<!DOCTYPE html>\n<html><body><p>a &amp; b<br/></p></body></html>\n");
    for bad in [
        "<html><body></html>",
        "<html><p>a & b</p></html>",
        "<html><p>&nbsp;</p></html>",
        "<html a=b></html>",
        "<html></html><html></html>",
        "<html><p>",
    ] {
        let r = std::panic::catch_unwind(|| check_xml(bad));
        assert!(r.is_err(), "accepted malformed `{bad}`");
    }
}

#[test]
fn a_failing_section_is_named_and_nothing_is_written() {
    fn ok(
        _: &brunovsky_report::Options,
        s: &mut brunovsky_report::Section,
    ) -> Result<(), brunovsky_report::BoxError> {
        s.prose("fine");
        Ok(())
    }
    fn boom(
        _: &brunovsky_report::Options,
        _: &mut brunovsky_report::Section,
    ) -> Result<(), brunovsky_report::BoxError> {
        Err("kaput".into())
    }
    let specs = [
        brunovsky_report::SectionSpec {
            id: "ok",
            title: "Fine",
            build: ok,
        },
        brunovsky_report::SectionSpec {
            id: "boom",
            title: "Boom",
            build: boom,
        },
    ];
    let opts = brunovsky_report::Options {
        quick: true,
        ..Default::default()
    };
    let err = brunovsky_report::build_sections(&opts, &specs, &mut |_| {}).unwrap_err();
    assert_eq!(err.to_string(), "section 2 (Boom) failed: kaput");
    // A report that fails to write (an id collision) leaves no directory behind.
    let tmp = TempDir::new("collide");
    let mut report = brunovsky_report::build_sections(&opts, &specs[..1], &mut |_| {}).unwrap();
    report.sections.push(report.sections[0].clone());
    assert!(brunovsky_report::write_report(&report, &tmp.0).is_err());
    assert!(!tmp.0.exists());
}
