//! Shard files: one shard's rows of a sweep table behind a one-line header,
//! written atomically, and the merge of all shards of one sweep into the
//! table the unsharded run writes.
//!
//! A shard file is
//!
//! ```text
//! # brunovsky-sweep v1 kind=rmrc definition=5d0c8e0f6a3b2e71 shard=1/4 mode=strided points=36 rows=9 format=csv
//! index,method,…            (csv only: the column line)
//! 1,J^-1,…                  (the rows of shard 1, by increasing global index)
//! ```
//!
//! and in JSON lines the header is an object of its own,
//! `{"brunovsky_sweep":"v1 kind=rmrc definition=… format=json"}`. The
//! `definition` is a [`SweepDefinition`] hash of everything that determines
//! the rows (the grid, the laws, the integrator, the format, the program
//! version), not of the shard, the threads or the progress bar; `points` is the
//! size of the whole sweep and `rows` this file's row count.
//!
//! [`merge_shards`] checks that the files are shards of one sweep (same kind,
//! definition, point count, shard count and mode, format and columns), that
//! every shard `0..count` is there exactly once, and that each file holds its
//! shard's rows completely; it then orders the rows by global index and gives
//! the table of shard `0/1`, which renders to the bytes the unsharded run writes.

use std::io::Write;
use std::path::Path;

use super::{Shard, ShardMode};
use crate::error::ControlError;

/// The table formats a shard file can hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TableFormat {
    /// Comma-separated values with a column line; each row starts with its index.
    Csv,
    /// One JSON object per line, each with an integer `"index"`.
    JsonLines,
}

impl TableFormat {
    fn token(self) -> &'static str {
        match self {
            TableFormat::Csv => "csv",
            TableFormat::JsonLines => "json",
        }
    }
}

/// FNV-1a, 64 bits: `h = 0xcbf29ce484222325`, then `h = (h ^ b) * 0x100000001b3`
/// for each byte `b` (wrapping). Stable across platforms and releases, unlike
/// `std`'s `DefaultHasher`; not a cryptographic hash.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h = FNV_OFFSET;
    fnv_feed(&mut h, bytes);
    h
}

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const FNV_PRIME: u64 = 0x0100_0000_01b3;

fn fnv_feed(h: &mut u64, bytes: &[u8]) {
    for &b in bytes {
        *h ^= u64::from(b);
        *h = h.wrapping_mul(FNV_PRIME);
    }
}

/// A stable hash of a sweep's definition: [`fnv1a64`] over a sequence of named
/// fields, each fed as `name`, its length and its bytes (little-endian for
/// numbers, IEEE bits for `f64`), so that no two different field sequences
/// feed the same bytes.
///
/// # Examples
/// ```
/// use brunovsky_control::SweepDefinition;
/// let a = SweepDefinition::new("rmrc").f64s("q1", &[0.0, 1.0]).finish();
/// let b = SweepDefinition::new("rmrc").f64s("q1", &[0.0, 1.5]).finish();
/// assert_ne!(a, b);
/// assert_eq!(a, SweepDefinition::new("rmrc").f64s("q1", &[0.0, 1.0]).finish());
/// ```
#[derive(Debug, Clone)]
pub struct SweepDefinition {
    hash: u64,
}

impl SweepDefinition {
    /// A definition of the sweep called `kind` (e.g. `"rmrc"`).
    pub fn new(kind: &str) -> Self {
        let mut d = SweepDefinition { hash: FNV_OFFSET };
        d.field("kind", kind.as_bytes());
        d
    }

    fn field(&mut self, name: &str, bytes: &[u8]) {
        fnv_feed(&mut self.hash, &(name.len() as u64).to_le_bytes());
        fnv_feed(&mut self.hash, name.as_bytes());
        fnv_feed(&mut self.hash, &(bytes.len() as u64).to_le_bytes());
        fnv_feed(&mut self.hash, bytes);
    }

    /// Adds a text field.
    pub fn str(mut self, name: &str, value: &str) -> Self {
        self.field(name, value.as_bytes());
        self
    }

    /// Adds a byte field (e.g. a system file's contents).
    pub fn bytes(mut self, name: &str, value: &[u8]) -> Self {
        self.field(name, value);
        self
    }

    /// Adds an integer field.
    pub fn u64(mut self, name: &str, value: u64) -> Self {
        self.field(name, &value.to_le_bytes());
        self
    }

    /// Adds a list of numbers, bit-exact (`0.0` and `-0.0` differ).
    pub fn f64s(mut self, name: &str, values: &[f64]) -> Self {
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_bits().to_le_bytes()).collect();
        self.field(name, &bytes);
        self
    }

    /// The hash.
    pub fn finish(&self) -> u64 {
        self.hash
    }
}

/// The header line of a shard file (see the module documentation).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ShardHeader {
    /// The sweep's name: letters, digits, `-` and `_`.
    pub kind: String,
    /// Its [`SweepDefinition`] hash.
    pub definition: u64,
    /// Which shard of how many.
    pub shard: Shard,
    /// The number of points of the whole sweep.
    pub points: usize,
    /// The number of rows in this file.
    pub rows: usize,
    /// The table's format.
    pub format: TableFormat,
}

const MAGIC_CSV: &str = "# brunovsky-sweep ";
const MAGIC_JSON: &str = "{\"brunovsky_sweep\":\"";

impl ShardHeader {
    /// The header's fields as text: `v1 kind=… definition=<16 hex> shard=k/n mode=… points=… rows=… format=…`.
    pub fn fields(&self) -> String {
        format!(
            "v1 kind={} definition={:016x} shard={}/{} mode={} points={} rows={} format={}",
            self.kind,
            self.definition,
            self.shard.index(),
            self.shard.count(),
            match self.shard.mode() {
                ShardMode::Strided => "strided",
                ShardMode::Contiguous => "contiguous",
            },
            self.points,
            self.rows,
            self.format.token()
        )
    }

    /// The header line (without its newline) in the table's format.
    pub fn line(&self) -> String {
        match self.format {
            TableFormat::Csv => format!("{MAGIC_CSV}{}", self.fields()),
            TableFormat::JsonLines => format!("{MAGIC_JSON}{}\"}}", self.fields()),
        }
    }

    /// The sweep this header belongs to, for messages: `rmrc 5d0c8e0f6a3b2e71, 4 shards (strided) of 36 points, csv`.
    pub fn sweep(&self) -> String {
        format!(
            "{} {:016x}, {} shard(s) ({:?}) of {} points, {}",
            self.kind,
            self.definition,
            self.shard.count(),
            self.shard.mode(),
            self.points,
            self.format.token()
        )
    }

    /// Parses a header line.
    ///
    /// # Errors
    /// [`ControlError::ShardFile`] naming `source` when the line is not a
    /// version-1 header or a field is missing or malformed.
    pub fn parse(source: &str, line: &str) -> Result<Self, ControlError> {
        let bad = |message: String| ControlError::ShardFile {
            source_name: source.into(),
            message,
        };
        let body = if let Some(rest) = line.strip_prefix(MAGIC_CSV) {
            rest
        } else if let Some(rest) = line.strip_prefix(MAGIC_JSON).and_then(|r| r.strip_suffix("\"}")) {
            rest
        } else {
            return Err(bad(format!(
                "line 1 is not a sweep shard header (`{MAGIC_CSV}v1 …` or `{MAGIC_JSON}v1 …\"}}`); \
                 write shards with `brunovsky sweep … -o FILE`"
            )));
        };
        let mut words = body.split(' ');
        if words.next() != Some("v1") {
            return Err(bad(format!("header `{body}`: expected version v1")));
        }
        let mut get = std::collections::HashMap::new();
        for w in words {
            let (k, v) = w
                .split_once('=')
                .ok_or_else(|| bad(format!("header field `{w}`: expected key=value")))?;
            get.insert(k, v);
        }
        let field = |k: &str| {
            get.get(k)
                .copied()
                .ok_or_else(|| bad(format!("header `{body}` has no `{k}=`")))
        };
        let count = |k: &str, v: &str| {
            v.parse::<usize>()
                .map_err(|_| bad(format!("header field {k}={v}: expected a whole number")))
        };
        let kind = field("kind")?;
        if kind.is_empty()
            || !kind
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_')
        {
            return Err(bad(format!(
                "header field kind={kind}: expected letters, digits, - or _"
            )));
        }
        let definition = field("definition")?;
        let definition = u64::from_str_radix(definition, 16)
            .ok()
            .filter(|_| definition.len() == 16)
            .ok_or_else(|| {
                bad(format!(
                    "header field definition={definition}: expected 16 hex digits"
                ))
            })?;
        let shard = field("shard")?;
        let (k, n) = shard
            .split_once('/')
            .ok_or_else(|| bad(format!("header field shard={shard}: expected k/n")))?;
        let mode = match field("mode")? {
            "strided" => ShardMode::Strided,
            "contiguous" => ShardMode::Contiguous,
            m => {
                return Err(bad(format!(
                    "header field mode={m}: expected strided or contiguous"
                )));
            }
        };
        let shard = Shard::new(count("shard", k)?, count("shard", n)?, mode)
            .map_err(|_| bad(format!("header field shard={shard}: expected 0 <= k < n")))?;
        let format = match field("format")? {
            "csv" => TableFormat::Csv,
            "json" => TableFormat::JsonLines,
            f => return Err(bad(format!("header field format={f}: expected csv or json"))),
        };
        let magic_format = if line.starts_with(MAGIC_CSV) {
            TableFormat::Csv
        } else {
            TableFormat::JsonLines
        };
        if format != magic_format {
            return Err(bad(format!(
                "header says format={} but is written as the other format's header",
                format.token()
            )));
        }
        Ok(ShardHeader {
            kind: kind.into(),
            definition,
            shard,
            points: count("points", field("points")?)?,
            rows: count("rows", field("rows")?)?,
            format,
        })
    }
}

/// One shard's table: its header, the column line (csv) and the rows, each
/// with its global index.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ShardTable {
    /// The header.
    pub header: ShardHeader,
    /// The csv column line (`None` for JSON lines).
    pub columns: Option<String>,
    /// `(global index, line)` by increasing index.
    pub rows: Vec<(usize, String)>,
}

impl ShardTable {
    /// The table of a sweep's output `body` (a csv column line then rows that
    /// start with their index, or JSON objects with an `"index"`, one a line),
    /// the rows of `shard` of a sweep of `points` points.
    ///
    /// # Errors
    /// [`ControlError::ShardFile`] naming `source` when `kind` is not a token,
    /// a line has no index, or the indices are not exactly those of `shard`.
    pub fn from_body(
        source: &str,
        kind: &str,
        definition: u64,
        shard: Shard,
        points: usize,
        format: TableFormat,
        body: &str,
    ) -> Result<Self, ControlError> {
        let mut header = ShardHeader {
            kind: kind.into(),
            definition,
            shard,
            points,
            rows: 0,
            format,
        };
        // the same validation as a file read back
        header = ShardHeader::parse(source, &header.line())?;
        let (columns, rows) = parse_body(source, format, body, 1)?;
        header.rows = rows.len();
        let t = ShardTable {
            header,
            columns,
            rows,
        };
        t.check_rows(source)?;
        Ok(t)
    }

    /// The file's text: header line, column line (csv), rows, each ending in `\n`.
    pub fn render(&self) -> String {
        let mut s = self.header.line();
        s.push('\n');
        if let Some(c) = &self.columns {
            s.push_str(c);
            s.push('\n');
        }
        for (_, r) in &self.rows {
            s.push_str(r);
            s.push('\n');
        }
        s
    }

    /// The table without its header line: what the sweep prints on stdout.
    pub fn body(&self) -> String {
        let r = self.render();
        r.split_once('\n').map(|(_, b)| b.to_string()).unwrap_or_default()
    }

    /// Reads a shard file's text (`source` names it in errors).
    ///
    /// # Errors
    /// [`ControlError::ShardFile`] when the header is malformed, the text does
    /// not end in a newline (a truncated file), a row has no index, or the rows
    /// are not exactly those of the header's shard (`rows=` of them).
    pub fn parse(source: &str, text: &str) -> Result<Self, ControlError> {
        let bad = |message: String| ControlError::ShardFile {
            source_name: source.into(),
            message,
        };
        if text.is_empty() {
            return Err(bad("empty file".into()));
        }
        if !text.ends_with('\n') {
            return Err(bad("the last line has no newline: the file is truncated".into()));
        }
        let (first, rest) = text.split_once('\n').unwrap_or((text, ""));
        let header = ShardHeader::parse(source, first)?;
        let (columns, rows) = parse_body(source, header.format, rest, 2)?;
        if rows.len() != header.rows {
            return Err(bad(format!(
                "the header says rows={} but the file has {} rows: the file is incomplete or altered",
                header.rows,
                rows.len()
            )));
        }
        let t = ShardTable {
            header,
            columns,
            rows,
        };
        t.check_rows(source)?;
        Ok(t)
    }

    /// The rows' indices are exactly those of the header's shard, increasing.
    fn check_rows(&self, source: &str) -> Result<(), ControlError> {
        let h = &self.header;
        let want = h.shard.indices(h.points);
        let got: Vec<usize> = self.rows.iter().map(|(i, _)| *i).collect();
        if got != want {
            let first_bad = got
                .iter()
                .zip(&want)
                .position(|(a, b)| a != b)
                .unwrap_or(got.len().min(want.len()));
            return Err(ControlError::ShardFile {
                source_name: source.into(),
                message: format!(
                    "shard {}/{} of {} points must hold {} rows (indices {}); it holds {} and row {} has {}",
                    h.shard.index(),
                    h.shard.count(),
                    h.points,
                    want.len(),
                    preview(&want),
                    got.len(),
                    first_bad + 1,
                    got.get(first_bad)
                        .map(|i| format!("index {i}"))
                        .unwrap_or_else(|| "no row".into())
                ),
            });
        }
        Ok(())
    }
}

fn preview(v: &[usize]) -> String {
    match v {
        [] => "none".into(),
        [a] => a.to_string(),
        [a, b] => format!("{a}, {b}"),
        [a, b, .., z] => format!("{a}, {b}, …, {z}"),
    }
}

/// The column line (csv) and `(index, line)` rows of a table body whose first
/// line is line `first_line` of its file.
#[allow(clippy::type_complexity)]
fn parse_body(
    source: &str,
    format: TableFormat,
    body: &str,
    first_line: usize,
) -> Result<(Option<String>, Vec<(usize, String)>), ControlError> {
    let bad = |line: usize, message: String| ControlError::ShardFile {
        source_name: source.into(),
        message: format!("line {line}: {message}"),
    };
    let mut lines = body.lines().enumerate().map(|(k, l)| (k + first_line, l));
    let columns = match format {
        TableFormat::Csv => {
            let (n, c) = lines
                .next()
                .ok_or_else(|| bad(first_line, "no csv column line".into()))?;
            if !c.starts_with("index,") {
                return Err(bad(n, format!("`{c}`: expected the column line `index,…`")));
            }
            Some(c.to_string())
        }
        TableFormat::JsonLines => None,
    };
    let mut rows = Vec::new();
    for (n, l) in lines {
        let index = match format {
            TableFormat::Csv => l.split(',').next().and_then(|f| f.parse::<usize>().ok()),
            TableFormat::JsonLines => serde_json::from_str::<serde_json::Value>(l)
                .ok()
                .and_then(|v| v.get("index").and_then(serde_json::Value::as_u64))
                .and_then(|i| usize::try_from(i).ok()),
        };
        let index = index.ok_or_else(|| {
            let shown: String = l.chars().take(60).collect();
            bad(
                n,
                format!(
                    "`{shown}`: expected a row {}",
                    match format {
                        TableFormat::Csv => "that starts with its index",
                        TableFormat::JsonLines => "object with an integer \"index\"",
                    }
                ),
            )
        })?;
        rows.push((index, l.to_string()));
    }
    Ok((columns, rows))
}

/// Merges the shards of one sweep, given as `(file name, table)`, into the
/// table of shard `0/1` (all rows by increasing global index).
///
/// # Errors
/// [`ControlError::ShardFile`] when none is given or the column lines differ;
/// [`ControlError::MixedSweeps`] when two files belong to different sweeps
/// (kind, definition hash, point count, shard count or mode, format);
/// [`ControlError::IncompleteShards`] naming the missing shards and the
/// duplicated ones with their files.
///
/// # Examples
/// ```
/// use brunovsky_control::{merge_shards, Shard, ShardMode, ShardTable, TableFormat};
/// let body = |k: usize| format!("index,x\n{}\n", (k..5).step_by(2).map(|i| format!("{i},{}", i * i)).collect::<Vec<_>>().join("\n"));
/// let shard = |k: usize| {
///     let s = Shard::new(k, 2, ShardMode::Strided).unwrap();
///     ShardTable::from_body("s", "demo", 7, s, 5, TableFormat::Csv, &body(k)).unwrap()
/// };
/// let all = merge_shards(&[("b".into(), shard(1)), ("a".into(), shard(0))]).unwrap();
/// assert_eq!(all.body(), "index,x\n0,0\n1,1\n2,4\n3,9\n4,16\n");
/// assert!(merge_shards(&[("a".into(), shard(0))]).unwrap_err().to_string().contains("missing shard(s) 1"));
/// ```
pub fn merge_shards(inputs: &[(String, ShardTable)]) -> Result<ShardTable, ControlError> {
    let Some((first_name, first)) = inputs.first() else {
        return Err(ControlError::ShardFile {
            source_name: "merge".into(),
            message: "no shard files given".into(),
        });
    };
    let h0 = &first.header;
    let same = |h: &ShardHeader| {
        h.kind == h0.kind
            && h.definition == h0.definition
            && h.points == h0.points
            && h.shard.count() == h0.shard.count()
            && h.shard.mode() == h0.shard.mode()
            && h.format == h0.format
    };
    for (name, t) in &inputs[1..] {
        if !same(&t.header) {
            return Err(ControlError::MixedSweeps {
                first: first_name.clone(),
                first_sweep: h0.sweep(),
                other: name.clone(),
                other_sweep: t.header.sweep(),
            });
        }
        if t.columns != first.columns {
            return Err(ControlError::ShardFile {
                source_name: name.clone(),
                message: format!("its column line differs from {first_name}'s"),
            });
        }
    }
    let count = h0.shard.count();
    let mut files: Vec<Vec<&str>> = vec![Vec::new(); count];
    for (name, t) in inputs {
        files[t.header.shard.index()].push(name);
    }
    let missing: Vec<usize> = (0..count).filter(|&k| files[k].is_empty()).collect();
    let duplicated: Vec<String> = (0..count)
        .filter(|&k| files[k].len() > 1)
        .map(|k| format!("shard {k} in {}", files[k].join(", ")))
        .collect();
    if !missing.is_empty() || !duplicated.is_empty() {
        return Err(ControlError::IncompleteShards {
            sweep: format!("{} {:016x}", h0.kind, h0.definition),
            count,
            missing,
            duplicated,
        });
    }
    let mut rows: Vec<(usize, String)> = inputs.iter().flat_map(|(_, t)| t.rows.iter().cloned()).collect();
    rows.sort_by_key(|(i, _)| *i);
    let merged = ShardTable {
        header: ShardHeader {
            shard: Shard::ALL,
            rows: rows.len(),
            ..h0.clone()
        },
        columns: first.columns.clone(),
        rows,
    };
    // each shard held exactly its indices, so the union is 0..points; checked anyway
    merged.check_rows("merge")?;
    Ok(merged)
}

/// Writes `bytes` to `path` atomically: into a new temporary file beside it
/// (`.NAME.PID-NANOS.tmp`, created exclusively), flushed to disk, then renamed
/// over `path`, so a reader (or a merge) sees either the old file or the whole
/// new one, never a partial shard. The temporary file is removed on failure.
///
/// # Errors
/// The I/O error of creating, writing, syncing or renaming.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let name = path.file_name().ok_or_else(|| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("{} does not name a file", path.display()),
        )
    })?;
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.subsec_nanos())
        .unwrap_or(0);
    let tmp = dir.join(format!(
        ".{}.{}-{nanos}.tmp",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a64_matches_the_published_vectors() {
        // Fowler/Noll/Vo test vectors for FNV-1a 64
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn definitions_separate_their_fields() {
        let a = SweepDefinition::new("k").str("x", "ab").str("y", "c").finish();
        let b = SweepDefinition::new("k").str("x", "a").str("y", "bc").finish();
        assert_ne!(a, b);
        let z = SweepDefinition::new("k").f64s("v", &[0.0]).finish();
        assert_ne!(z, SweepDefinition::new("k").f64s("v", &[-0.0]).finish());
    }

    fn table(k: usize, n: usize, points: usize, format: TableFormat) -> ShardTable {
        let s = Shard::new(k, n, ShardMode::Strided).unwrap();
        let rows: String = s
            .indices(points)
            .iter()
            .map(|i| match format {
                TableFormat::Csv => format!("{i},{}\n", i * 10),
                TableFormat::JsonLines => format!("{{\"a\":1,\"index\":{i}}}\n"),
            })
            .collect();
        let body = match format {
            TableFormat::Csv => format!("index,v\n{rows}"),
            TableFormat::JsonLines => rows,
        };
        ShardTable::from_body("t", "demo", 0xabc, s, points, format, &body).unwrap()
    }

    #[test]
    fn headers_and_tables_round_trip() {
        for format in [TableFormat::Csv, TableFormat::JsonLines] {
            let t = table(1, 3, 8, format);
            assert_eq!(t.header.rows, 3);
            let text = t.render();
            assert!(text.starts_with(match format {
                TableFormat::Csv => "# brunovsky-sweep v1 kind=demo definition=0000000000000abc shard=1/3",
                TableFormat::JsonLines => "{\"brunovsky_sweep\":\"v1 kind=demo",
            }));
            assert_eq!(ShardTable::parse("f", &text).unwrap(), t);
        }
    }

    #[test]
    fn damaged_files_are_refused_with_the_reason() {
        let text = table(0, 2, 5, TableFormat::Csv).render();
        let err = |t: &str| ShardTable::parse("f.csv", t).unwrap_err().to_string();
        assert!(err(&text[..text.len() - 1]).contains("truncated"));
        let dropped: String = text
            .lines()
            .filter(|l| !l.starts_with("2,"))
            .map(|l| format!("{l}\n"))
            .collect();
        let e = err(&dropped);
        assert!(
            e.starts_with("f.csv:") && e.contains("rows=3") && e.contains("2 rows"),
            "{e}"
        );
        let e = err(&text.replace("rows=3", "rows=2").replace("4,40\n", ""));
        assert!(e.contains("must hold 3 rows"), "{e}");
        let e = err(&text.replace("2,20", "x,20"));
        assert!(e.contains("line 4") && e.contains("starts with its index"), "{e}");
        let e = err("index,v\n0,0\n");
        assert!(e.contains("not a sweep shard header"), "{e}");
        let e = err(&text.replace("definition=0000000000000abc", "definition=abc"));
        assert!(e.contains("16 hex digits"), "{e}");
    }

    #[test]
    fn merge_orders_by_index_and_names_missing_duplicated_and_mixed() {
        let n = 4;
        let parts: Vec<(String, ShardTable)> = (0..n)
            .rev()
            .map(|k| (format!("s{k}.csv"), table(k, n, 10, TableFormat::Csv)))
            .collect();
        let all = merge_shards(&parts).unwrap();
        assert_eq!(all, table(0, 1, 10, TableFormat::Csv));
        let mut bad = parts.clone();
        bad.remove(1); // shard 2
        bad.push(("again.csv".into(), table(0, n, 10, TableFormat::Csv)));
        let e = merge_shards(&bad).unwrap_err().to_string();
        assert!(
            e.contains("missing shard(s) 2") && e.contains("shard 0 in s0.csv, again.csv"),
            "{e}"
        );
        let mut mixed = parts.clone();
        let mut other = table(1, n, 10, TableFormat::Csv);
        other.header.definition = 0xdef;
        mixed[0] = ("other.csv".into(), other);
        let e = merge_shards(&mixed).unwrap_err().to_string();
        assert!(
            e.contains("other.csv and s2.csv") && e.contains("different sweeps"),
            "{e}"
        );
        let mut counts = parts.clone();
        counts[3] = ("three.csv".into(), table(0, 3, 10, TableFormat::Csv));
        assert!(matches!(
            merge_shards(&counts),
            Err(ControlError::MixedSweeps { .. })
        ));
    }

    #[test]
    fn atomic_writes_leave_no_temporary_file() {
        let dir = std::env::temp_dir().join(format!("brunovsky-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("out.csv");
        write_atomic(&p, b"one\n").unwrap();
        write_atomic(&p, b"two\n").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two\n");
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
        assert!(write_atomic(&dir.join("missing/out.csv"), b"x").is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
