//! The one CSV reader of jointly (trajectories, targets and joint tables, on
//! the `csv` crate) and the CSV writers.
//!
//! # The dialect
//!
//! * Fields are separated by `,`, may be padded with spaces and may be
//!   quoted (`"x"`). `\n` and `\r\n` line ends; a UTF-8 byte-order mark is
//!   skipped.
//! * Blank lines and lines whose first non-blank character is `#` are
//!   skipped (they still count for line numbers).
//! * The header is optional: a first row in which no field is a number is
//!   a header and must name the columns of one of the layouts below
//!   (case-insensitive); otherwise the number of fields of the first row
//!   chooses the layout and the columns get its names.
//! * Trajectories (`jointly track --trajectory FILE.csv`): `t,x,y,z`
//!   (positions) or `t,x,y,z,qw,qx,qy,qz` (poses, quaternion `[w, x, y, z]`).
//!   Time stamps are finite, within ±10⁹ s, and strictly increasing by at
//!   least [`MIN_TIME_STEP`] (1 µs: the smoothness metric divides by the
//!   cube of the step).
//! * Targets (`jointly bench --targets FILE.csv`): `x,y,z` or
//!   `x,y,z,qw,qx,qy,qz`; without a header, position and pose rows may be
//!   mixed (each row is one target).
//! * Every number is finite; positions are within ±[`MAX_COORDINATE`] m;
//!   quaternions are any non-zero finite 4-vector, normalised on reading
//!   after scaling (so `1e200,0,0,0` is the identity, exactly as
//!   [`Target::pose`] reads it).
//! * Files are at most [`MAX_CSV_BYTES`] (64 MiB).
//!
//! Every error names the file, the 1-based line and, for a bad value, the
//! column (index and name): `targets.csv:7: column 2 (`y`): `1e300` is
//! beyond ±1000000 m`.
//!
//! # Float format
//!
//! Numbers are written with Rust's `{}` formatting of `f64`, which prints the
//! shortest decimal string that parses back to the same `f64`, so
//! [`write_trajectory`] followed by [`parse_trajectory`] is lossless (except
//! that quaternions are re-normalised).

use std::borrow::Cow;
use std::io::Read;
use std::path::Path;

use jointly_core::solver::Target;
use thiserror::Error;

use crate::trajectory::Trajectory;

const POSITION_HEADER: [&str; 4] = ["t", "x", "y", "z"];
const POSE_HEADER: [&str; 8] = ["t", "x", "y", "z", "qw", "qx", "qy", "qz"];
const TARGET_POSITION: [&str; 3] = ["x", "y", "z"];
const TARGET_POSE: [&str; 7] = ["x", "y", "z", "qw", "qx", "qy", "qz"];

/// The largest CSV file read: 64 MiB (over a million trajectory samples).
pub const MAX_CSV_BYTES: u64 = 64 * 1024 * 1024;

/// The largest |x|, |y|, |z| of a target or trajectory position: 10⁶ m, the
/// bound jointly puts on joint origins
/// ([`jointly_core::robot::MAX_MAGNITUDE`]). `1e300` would overflow the
/// squared task error.
pub const MAX_COORDINATE: f64 = 1e6;

/// The largest |t| of a trajectory: 10⁹ s (31 years).
pub const MAX_TIME: f64 = 1e9;

/// The smallest step between two trajectory time stamps: 1 µs.
pub const MIN_TIME_STEP: f64 = 1e-6;

/// Error reading a CSV file. Every variant names the file (as given by the
/// caller) and, where it applies, the 1-based line and column.
#[derive(Debug, Error)]
pub enum CsvError {
    /// The file could not be read (or is not UTF-8 text).
    #[error("{file}: cannot read: {source}")]
    Io {
        /// File name.
        file: String,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The file is larger than [`MAX_CSV_BYTES`].
    #[error("{file}: the file is {bytes} bytes, over the limit of {limit} bytes (64 MiB)")]
    TooLarge {
        /// File name.
        file: String,
        /// Its size.
        bytes: u64,
        /// The limit.
        limit: u64,
    },
    /// No data rows.
    #[error("{file}: empty file (expected a header `{expected}` and at least one data row)")]
    Empty {
        /// File name.
        file: String,
        /// The expected header.
        expected: String,
    },
    /// The header is not one of the accepted ones.
    #[error("{file}:{line}: bad header `{found}` (expected {expected})")]
    Header {
        /// File name.
        file: String,
        /// Line number.
        line: usize,
        /// The header found.
        found: String,
        /// Description of the accepted headers.
        expected: String,
    },
    /// A row with the wrong number of fields.
    #[error("{file}:{line}: expected {expected} fields, found {found}")]
    Arity {
        /// File name.
        file: String,
        /// Line number.
        line: usize,
        /// Number of columns of the layout.
        expected: usize,
        /// Number of fields in the row.
        found: usize,
    },
    /// A first row (no header) whose number of fields is no layout's.
    #[error("{file}:{line}: {found} fields, expected {expected}")]
    Layout {
        /// File name.
        file: String,
        /// Line number.
        line: usize,
        /// Number of fields in the row.
        found: usize,
        /// The accepted layouts, e.g. `4 (t,x,y,z) or 8 (t,x,y,z,qw,qx,qy,qz)`.
        expected: String,
    },
    /// A field that does not parse as a number, or is NaN or infinite.
    #[error("{file}:{line}: column {column} (`{name}`): `{text}` is not a finite number")]
    Number {
        /// File name.
        file: String,
        /// Line number.
        line: usize,
        /// 1-based column index.
        column: usize,
        /// Name of the column.
        name: String,
        /// The offending text.
        text: String,
    },
    /// A finite number beyond what the column allows.
    #[error("{file}:{line}: column {column} (`{name}`): `{text}` is beyond ±{max} {unit}")]
    OutOfRange {
        /// File name.
        file: String,
        /// Line number.
        line: usize,
        /// 1-based column index.
        column: usize,
        /// Name of the column.
        name: String,
        /// The offending text.
        text: String,
        /// The bound.
        max: f64,
        /// `m` or `s`.
        unit: &'static str,
    },
    /// A time stamp not greater than the previous one.
    #[error(
        "{file}:{line}: column 1 (`t`): time {t} is not greater than the previous time {previous}"
    )]
    NonIncreasingTime {
        /// File name.
        file: String,
        /// Line number.
        line: usize,
        /// The time stamp on this line.
        t: f64,
        /// The previous time stamp.
        previous: f64,
    },
    /// A time step below [`MIN_TIME_STEP`].
    #[error(
        "{file}:{line}: column 1 (`t`): time `{t}` is only {step:e} s after the previous time `{previous}` (the smallest step is 1e-6 s)"
    )]
    TimeStep {
        /// File name.
        file: String,
        /// Line number.
        line: usize,
        /// The time stamp on this line, as written.
        t: String,
        /// The previous time stamp, as written.
        previous: String,
        /// The step.
        step: f64,
    },
    /// A target row that does not fit the model's task: an orientation for
    /// a position task, or none for a pose task.
    #[error("{file}:{line}: {message}")]
    Task {
        /// File name.
        file: String,
        /// Line number.
        line: usize,
        /// What does not fit and what to do.
        message: &'static str,
    },
    /// A quaternion of zero norm.
    #[error("{file}:{line}: columns {first}-{last} (`qw,qx,qy,qz`): quaternion has zero norm")]
    ZeroQuaternion {
        /// File name.
        file: String,
        /// Line number.
        line: usize,
        /// 1-based column of `qw`.
        first: usize,
        /// 1-based column of `qz`.
        last: usize,
    },
    /// The CSV structure could not be read.
    #[error("{file}:{line}: malformed CSV: {message}")]
    Syntax {
        /// File name.
        file: String,
        /// Line number.
        line: usize,
        /// What the CSV reader said.
        message: String,
    },
}

/// A table of joint values over time, as written by [`write_joint_table`].
#[derive(Debug, Clone, PartialEq)]
pub struct JointTable {
    /// Column names after `t` (joint names).
    pub names: Vec<String>,
    /// Time stamps.
    pub t: Vec<f64>,
    /// One row per time stamp, one value per name.
    pub rows: Vec<Vec<f64>>,
}

/// Reads a CSV file of at most [`MAX_CSV_BYTES`] as UTF-8 text; `name` is
/// the file name in errors.
fn read_text(path: &Path, name: &str) -> Result<String, CsvError> {
    let io = |source| CsvError::Io {
        file: name.to_string(),
        source,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let too_large = |bytes| CsvError::TooLarge {
        file: name.to_string(),
        bytes,
        limit: MAX_CSV_BYTES,
    };
    if let Ok(meta) = file.metadata()
        && meta.len() > MAX_CSV_BYTES
    {
        return Err(too_large(meta.len()));
    }
    let mut bytes = Vec::new();
    file.take(MAX_CSV_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_CSV_BYTES {
        return Err(too_large(bytes.len() as u64));
    }
    String::from_utf8(bytes).map_err(|e| {
        io(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "the file is not UTF-8 text (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ),
        ))
    })
}

/// Reads a trajectory CSV file (see the [module docs](self)); the path as
/// displayed is used as the file name in errors.
///
/// # Errors
/// [`CsvError::Io`] or [`CsvError::TooLarge`] if the file cannot be read,
/// otherwise as [`parse_trajectory`].
pub fn read_trajectory(path: &Path) -> Result<Trajectory, CsvError> {
    let name = path.display().to_string();
    let text = read_text(path, &name)?;
    parse_trajectory(&name, &text)
}

/// Parses trajectory CSV text (see the [module docs](self)); `file` is only
/// used in error messages.
///
/// # Errors
/// A [`CsvError`] naming `file`, the line and the column of the first problem.
///
/// # Examples
/// ```
/// use jointly_eval::csv::parse_trajectory;
/// let tr = parse_trajectory("demo.csv", "t,x,y,z\n0,0.1,0.2,0.3\n0.5,0.1,0.25,0.3\n")?;
/// assert_eq!(tr.t, vec![0.0, 0.5]);
/// assert_eq!(tr.positions[1], [0.1, 0.25, 0.3]);
/// assert!(tr.orientations.is_none());
/// // No header, a comment and a blank line: the same samples.
/// let again = parse_trajectory("demo.csv", "# t x y z\n0,0.1,0.2,0.3\n\n0.5,0.1,0.25,0.3\n")?;
/// assert_eq!(again, tr);
///
/// let err = parse_trajectory("demo.csv", "t,x,y,z\n0,0,0,nan\n").unwrap_err();
/// assert_eq!(err.to_string(), "demo.csv:2: column 4 (`z`): `nan` is not a finite number");
/// # Ok::<(), jointly_eval::csv::CsvError>(())
/// ```
pub fn parse_trajectory(file: &str, text: &str) -> Result<Trajectory, CsvError> {
    let table = Table::read(file, text, &[&POSITION_HEADER, &POSE_HEADER], false)?;
    let pose = table.names.len() == POSE_HEADER.len();
    let mut t: Vec<f64> = Vec::with_capacity(table.rows.len());
    let mut positions = Vec::with_capacity(table.rows.len());
    let mut orientations = Vec::new();
    for (k, row) in table.rows.iter().enumerate() {
        let v = &row.values;
        let time = v[0];
        if time.abs() > MAX_TIME {
            return Err(table.out_of_range(row, 0, MAX_TIME, "s"));
        }
        if let Some(&previous) = t.last() {
            if time <= previous {
                return Err(CsvError::NonIncreasingTime {
                    file: file.to_string(),
                    line: row.line,
                    t: time,
                    previous,
                });
            }
            if time - previous < MIN_TIME_STEP {
                return Err(CsvError::TimeStep {
                    file: file.to_string(),
                    line: row.line,
                    t: shown(&row.texts[0]),
                    previous: shown(&table.rows[k - 1].texts[0]),
                    step: time - previous,
                });
            }
        }
        t.push(time);
        positions.push(table.position(row, 1)?);
        if pose {
            orientations.push(table.quaternion(row, 4)?);
        }
    }
    Ok(Trajectory {
        t,
        positions,
        orientations: pose.then_some(orientations),
    })
}

/// Reads a targets CSV file (see the [module docs](self)): one target per
/// row, `x,y,z` or `x,y,z,qw,qx,qy,qz`. `position_only` says the model's
/// task is a position task: every row must then be `x,y,z`; otherwise every
/// row must have its orientation ([`CsvError::Task`] names the first row
/// that does not; an orientation is never dropped silently).
///
/// # Errors
/// [`CsvError::Io`] or [`CsvError::TooLarge`] if the file cannot be read,
/// otherwise as [`parse_targets`].
pub fn read_targets(path: &Path, position_only: bool) -> Result<Vec<Target>, CsvError> {
    let name = path.display().to_string();
    let text = read_text(path, &name)?;
    parse_targets(&name, &text, position_only)
}

/// Parses targets CSV text (see [`read_targets`]); `file` is only used in
/// error messages.
///
/// # Errors
/// A [`CsvError`] naming `file`, the line and the column of the first problem.
///
/// # Examples
/// ```
/// use jointly_eval::csv::parse_targets;
/// let t = parse_targets("t.csv", "x,y,z,qw,qx,qy,qz\n0.3,0,0.5,1e200,0,0,0\n", false)?;
/// assert_eq!(t[0].first().orientation, Some(nalgebra::Matrix3::identity()));
/// let e = parse_targets("t.csv", "0.3,0,0.5\n0.3,1e300,0.5\n", false).unwrap_err();
/// assert_eq!(e.to_string(), "t.csv:2: column 2 (`y`): `1e300` is beyond ±1000000 m");
/// # Ok::<(), jointly_eval::csv::CsvError>(())
/// ```
pub fn parse_targets(file: &str, text: &str, position_only: bool) -> Result<Vec<Target>, CsvError> {
    let table = Table::read(file, text, &[&TARGET_POSITION, &TARGET_POSE], true)?;
    let mut out = Vec::with_capacity(table.rows.len());
    // Every number is checked first, then the rows' fit to the task.
    let mut misfit = None;
    for row in &table.rows {
        let pose = row.values.len() == TARGET_POSE.len();
        let p = table.position(row, 0)?;
        if pose == position_only && misfit.is_none() {
            misfit = Some((row.line, pose));
        }
        out.push(if pose {
            // `Target::pose` normalises the same way (scaled first).
            Target::pose(p, table.quaternion(row, 3)?)
        } else {
            Target::position(p)
        });
    }
    if let Some((line, pose)) = misfit {
        return Err(CsvError::Task {
            file: file.to_string(),
            line,
            message: if pose {
                "this row has an orientation (qw,qx,qy,qz) but the model's task is a position \
                 task: drop the quaternion, or make the task a pose task (`--task pose`)"
            } else {
                "this row has no orientation but the model's task is a pose task: add \
                 qw,qx,qy,qz, or make the task a position task (`--task position`)"
            },
        });
    }
    Ok(out)
}

/// Writes a trajectory as CSV text with the header `t,x,y,z`, or
/// `t,x,y,z,qw,qx,qy,qz` when it has orientations. Numbers use the shortest
/// round-trip format. Rows are written for the common length of `t`,
/// `positions` (and `orientations`).
///
/// # Examples
/// ```
/// use jointly_eval::csv::{parse_trajectory, write_trajectory};
/// use jointly_eval::trajectory::Trajectory;
/// let tr = Trajectory { t: vec![0.0, 0.1], positions: vec![[0.1, 0.2, 0.3], [1.0 / 3.0, 0.2, 0.3]], orientations: None };
/// let text = write_trajectory(&tr);
/// assert!(text.starts_with("t,x,y,z\n0,0.1,0.2,0.3\n"));
/// assert_eq!(parse_trajectory("x.csv", &text)?, tr);
/// # Ok::<(), jointly_eval::csv::CsvError>(())
/// ```
pub fn write_trajectory(traj: &Trajectory) -> String {
    let mut out = String::new();
    match &traj.orientations {
        None => {
            out.push_str(&POSITION_HEADER.join(","));
            out.push('\n');
            for (t, p) in traj.t.iter().zip(&traj.positions) {
                push_row(&mut out, std::iter::once(t).chain(p));
            }
        }
        Some(q) => {
            out.push_str(&POSE_HEADER.join(","));
            out.push('\n');
            for ((t, p), q) in traj.t.iter().zip(&traj.positions).zip(q) {
                push_row(&mut out, std::iter::once(t).chain(p).chain(q));
            }
        }
    }
    out
}

/// Writes a joint table: header `t,<header…>`, then one line per time stamp with
/// `t[k]` followed by `rows[k]`. Numbers use the shortest round-trip format.
/// Rows are written for the common length of `t` and `rows`; each row is written
/// as given (callers keep `rows[k].len() == header.len()`).
///
/// # Examples
/// ```
/// use jointly_eval::csv::write_joint_table;
/// let names = vec!["q1".to_string(), "q2".to_string()];
/// let s = write_joint_table(&names, &[0.0, 0.5], &[vec![0.1, -0.2], vec![0.15, -0.25]]);
/// assert_eq!(s, "t,q1,q2\n0,0.1,-0.2\n0.5,0.15,-0.25\n");
/// ```
pub fn write_joint_table(header: &[String], t: &[f64], rows: &[Vec<f64>]) -> String {
    let mut out = String::from("t");
    for h in header {
        out.push(',');
        out.push_str(h);
    }
    out.push('\n');
    for (t, row) in t.iter().zip(rows) {
        push_row(&mut out, std::iter::once(t).chain(row));
    }
    out
}

/// Parses a joint table written by [`write_joint_table`]: the header (here
/// required) must start with `t`; every row must have as many finite numbers
/// as the header has columns, and `t` must be strictly increasing. `file` is
/// used in errors.
///
/// # Errors
/// A [`CsvError`] naming `file`, the line and the column of the first problem.
pub fn parse_joint_table(file: &str, text: &str) -> Result<JointTable, CsvError> {
    let mut records = Records::new(file, text);
    let Some((hline, header)) = records.next_record()? else {
        return Err(CsvError::Empty {
            file: file.to_string(),
            expected: "t,<joint names>".to_string(),
        });
    };
    let names: Vec<String> = header.iter().map(str::to_string).collect();
    if names.first().map(|s| s.to_ascii_lowercase()).as_deref() != Some("t") {
        return Err(CsvError::Header {
            file: file.to_string(),
            line: hline,
            found: shown(&header.iter().collect::<Vec<_>>().join(",")),
            expected: "`t,<joint names>`".to_string(),
        });
    }
    let mut t: Vec<f64> = Vec::new();
    let mut rows = Vec::new();
    while let Some((line, record)) = records.next_record()? {
        let mut v = numbers(file, line, &record, &names)?;
        if let Some(&previous) = t.last()
            && v[0] <= previous
        {
            return Err(CsvError::NonIncreasingTime {
                file: file.to_string(),
                line,
                t: v[0],
                previous,
            });
        }
        t.push(v[0]);
        v.remove(0);
        rows.push(v);
    }
    if t.is_empty() {
        return Err(CsvError::Empty {
            file: file.to_string(),
            expected: names.join(","),
        });
    }
    Ok(JointTable {
        names: names[1..].to_vec(),
        t,
        rows,
    })
}

/// The records of a CSV text: BOM stripped, blank and `#` lines skipped,
/// fields trimmed, each with its 1-based line.
struct Records<'a> {
    file: &'a str,
    reader: ::csv::Reader<std::io::Cursor<Vec<u8>>>,
    record: ::csv::StringRecord,
    /// Byte offsets of the line ends (the reader's own line count skips
    /// blank lines).
    newlines: Vec<usize>,
}

impl<'a> Records<'a> {
    fn new(file: &'a str, text: &str) -> Self {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        // Comment lines become blank lines (which the reader skips), so a
        // quote inside a comment cannot open a field and line numbers stay.
        let text: Cow<'_, str> = if text.contains('#') {
            Cow::Owned(
                text.split_inclusive('\n')
                    .map(|l| {
                        if l.trim_start().starts_with('#') {
                            if l.ends_with("\r\n") {
                                "\r\n"
                            } else if l.ends_with('\n') {
                                "\n"
                            } else {
                                ""
                            }
                        } else {
                            l
                        }
                    })
                    .collect(),
            )
        } else {
            Cow::Borrowed(text)
        };
        let newlines = text
            .bytes()
            .enumerate()
            .filter(|&(_, b)| b == b'\n')
            .map(|(i, _)| i)
            .collect();
        let reader = ::csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .trim(::csv::Trim::All)
            .from_reader(std::io::Cursor::new(text.into_owned().into_bytes()));
        Self {
            file,
            reader,
            record: ::csv::StringRecord::new(),
            newlines,
        }
    }

    /// The 1-based line of the first character at or after a byte offset
    /// that is not a line end (a record's position is where the reader
    /// started, before the blank lines it skipped).
    fn line(&self, byte: u64) -> usize {
        let bytes = self.reader.get_ref().get_ref();
        let mut at = usize::try_from(byte).unwrap_or(usize::MAX).min(bytes.len());
        while at < bytes.len() && matches!(bytes[at], b'\n' | b'\r') {
            at += 1;
        }
        self.newlines.partition_point(|&nl| nl < at) + 1
    }

    /// The next non-blank record and its line.
    fn next_record(&mut self) -> Result<Option<(usize, ::csv::StringRecord)>, CsvError> {
        loop {
            let more = self.reader.read_record(&mut self.record).map_err(|e| {
                let line = e.position().map_or(0, |p| self.line(p.byte()));
                CsvError::Syntax {
                    file: self.file.to_string(),
                    line,
                    message: e.to_string(),
                }
            })?;
            if !more {
                return Ok(None);
            }
            if self.record.iter().all(str::is_empty) {
                continue;
            }
            let line = self.record.position().map_or(0, |p| self.line(p.byte()));
            if self.record.iter().any(|f| f.contains(['\n', '\r'])) {
                return Err(multi_line(self.file, line));
            }
            return Ok(Some((line, self.record.clone())));
        }
    }
}

/// A data row: its line, its numbers, their texts and column names.
struct Row {
    line: usize,
    values: Vec<f64>,
    texts: Vec<String>,
    names: Layout,
}

/// The layout whose arity is the record's.
fn layout_of(
    file: &str,
    line: usize,
    record: &::csv::StringRecord,
    layouts: &[Layout],
) -> Result<Layout, CsvError> {
    layouts
        .iter()
        .find(|l| l.len() == record.len())
        .copied()
        .ok_or_else(|| CsvError::Layout {
            file: file.to_string(),
            line,
            found: record.len(),
            expected: layouts
                .iter()
                .map(|l| format!("{} ({})", l.len(), l.join(",")))
                .collect::<Vec<_>>()
                .join(" or "),
        })
}

/// A CSV read against a list of layouts (column names).
struct Table<'a> {
    file: &'a str,
    /// The header's layout, or the first row's.
    names: &'static [&'static str],
    rows: Vec<Row>,
}

type Layout = &'static [&'static str];

impl<'a> Table<'a> {
    /// Reads the rows; with `mixed` and no header, each row may have the
    /// arity of any layout (targets: positions and poses in one file),
    /// otherwise every row has the first row's (or the header's).
    fn read(file: &'a str, text: &str, layouts: &[Layout], mixed: bool) -> Result<Self, CsvError> {
        let mut records = Records::new(file, text);
        let mut rows = Vec::new();
        let Some((first_line, first)) = records.next_record()? else {
            return Err(CsvError::Empty {
                file: file.to_string(),
                expected: layouts[0].join(","),
            });
        };
        let is_header = first.iter().all(|f| f.parse::<f64>().is_err());
        let names: Layout = if is_header {
            let found: Vec<String> = first.iter().map(str::to_ascii_lowercase).collect();
            let Some(layout) = layouts.iter().find(|l| **l == found.as_slice()) else {
                return Err(CsvError::Header {
                    file: file.to_string(),
                    line: first_line,
                    found: shown(&first.iter().collect::<Vec<_>>().join(",")),
                    expected: layouts
                        .iter()
                        .map(|l| format!("`{}`", l.join(",")))
                        .collect::<Vec<_>>()
                        .join(" or "),
                });
            };
            layout
        } else {
            let layout = layout_of(file, first_line, &first, layouts)?;
            rows.push(row(file, first_line, &first, layout)?);
            layout
        };
        while let Some((line, record)) = records.next_record()? {
            let layout = if mixed && !is_header {
                layout_of(file, line, &record, layouts)?
            } else {
                names
            };
            rows.push(row(file, line, &record, layout)?);
        }
        if rows.is_empty() {
            return Err(CsvError::Empty {
                file: file.to_string(),
                expected: names.join(","),
            });
        }
        Ok(Self { file, names, rows })
    }

    fn out_of_range(&self, row: &Row, i: usize, max: f64, unit: &'static str) -> CsvError {
        CsvError::OutOfRange {
            file: self.file.to_string(),
            line: row.line,
            column: i + 1,
            name: row.names[i].to_string(),
            text: shown(&row.texts[i]),
            max,
            unit,
        }
    }

    /// Columns `at..at + 3` as a position within ±[`MAX_COORDINATE`].
    fn position(&self, row: &Row, at: usize) -> Result<[f64; 3], CsvError> {
        let mut p = [0.0; 3];
        for (k, v) in p.iter_mut().enumerate() {
            let x = row.values[at + k];
            if x.abs() > MAX_COORDINATE {
                return Err(self.out_of_range(row, at + k, MAX_COORDINATE, "m"));
            }
            *v = x;
        }
        Ok(p)
    }

    /// Columns `at..at + 4` as a unit quaternion (scaled, then normalised).
    fn quaternion(&self, row: &Row, at: usize) -> Result<[f64; 4], CsvError> {
        let q = [
            row.values[at],
            row.values[at + 1],
            row.values[at + 2],
            row.values[at + 3],
        ];
        jointly_core::frame::normalize_scaled(&q).ok_or_else(|| CsvError::ZeroQuaternion {
            file: self.file.to_string(),
            line: row.line,
            first: at + 1,
            last: at + 4,
        })
    }
}

fn row(
    file: &str,
    line: usize,
    record: &::csv::StringRecord,
    names: Layout,
) -> Result<Row, CsvError> {
    Ok(Row {
        line,
        values: numbers(file, line, record, names)?,
        texts: record.iter().map(str::to_string).collect(),
        names,
    })
}

/// The finite numbers of a record with exactly `names.len()` fields.
fn numbers<S: AsRef<str>>(
    file: &str,
    line: usize,
    record: &::csv::StringRecord,
    names: &[S],
) -> Result<Vec<f64>, CsvError> {
    if record.len() != names.len() {
        return Err(CsvError::Arity {
            file: file.to_string(),
            line,
            expected: names.len(),
            found: record.len(),
        });
    }
    record
        .iter()
        .enumerate()
        .map(|(i, text)| match text.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(CsvError::Number {
                file: file.to_string(),
                line,
                column: i + 1,
                name: names[i].as_ref().to_string(),
                text: shown(text),
            }),
        })
        .collect()
}

/// A quoted field that runs over line ends: almost always an unbalanced `"`.
fn multi_line(file: &str, line: usize) -> CsvError {
    CsvError::Syntax {
        file: file.to_string(),
        line,
        message: "a quoted field runs over several lines (an unbalanced `\"`?)".into(),
    }
}

/// A field as quoted in a message: control characters escaped, at most 40
/// characters.
fn shown(text: &str) -> String {
    let mut out: String = text
        .chars()
        .take(40)
        .flat_map(char::escape_default)
        .collect();
    if text.chars().count() > 40 {
        out.push('…');
    }
    out
}

fn push_row<'a>(out: &mut String, values: impl Iterator<Item = &'a f64>) {
    use std::fmt::Write;
    for (i, v) in values.enumerate() {
        if i > 0 {
            out.push(',');
        }
        // Writing to a String cannot fail.
        let _ = write!(out, "{v}");
    }
    out.push('\n');
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn parses_pose_and_normalises_quaternion() {
        let tr = parse_trajectory(
            "p.csv",
            "\u{feff}T, X, Y, Z, QW, QX, QY, QZ\r\n0, 1, 2, 3, 2, 0, 0, 0\r\n\r\n1, 1, 2, 3, 0, 0, 3, 4\r\n",
        )
        .unwrap();
        assert_eq!(tr.t, vec![0.0, 1.0]);
        let q = tr.orientations.unwrap();
        assert_eq!(q[0], [1.0, 0.0, 0.0, 0.0]);
        assert_eq!(q[1], [0.0, 0.0, 0.6, 0.8]);
    }

    fn err(text: &str) -> String {
        parse_trajectory("f.csv", text).unwrap_err().to_string()
    }

    fn targets_err(text: &str) -> String {
        parse_targets("g.csv", text, true).unwrap_err().to_string()
    }

    #[test]
    fn errors_name_file_line_and_column() {
        assert!(err("").contains("f.csv: empty file"));
        assert!(err("\n  \n").contains("empty file"));
        assert!(err("t,x,y,z\n").contains("empty file"));
        assert!(err("# only a comment\n\n").contains("empty file"));
        assert_eq!(
            err("t,x,y\n0,0,0\n"),
            "f.csv:1: bad header `t,x,y` (expected `t,x,y,z` or `t,x,y,z,qw,qx,qy,qz`)"
        );
        assert_eq!(
            err("t,x,y,z\n0,0,0,0\n1,0,0\n"),
            "f.csv:3: expected 4 fields, found 3"
        );
        assert_eq!(
            err("t,x,y,z\n0,0,abc,0\n"),
            "f.csv:2: column 3 (`y`): `abc` is not a finite number"
        );
        assert_eq!(
            err("t,x,y,z\n0,inf,0,0\n"),
            "f.csv:2: column 2 (`x`): `inf` is not a finite number"
        );
        assert_eq!(
            err("t,x,y,z\n0,1e999,0,0\n"),
            "f.csv:2: column 2 (`x`): `1e999` is not a finite number"
        );
        assert_eq!(
            err("t,x,y,z\n0,0,0,0\n\n0,0,0,0\n"),
            "f.csv:4: column 1 (`t`): time 0 is not greater than the previous time 0"
        );
        assert!(err("t,x,y,z\n1,0,0,0\n0.5,0,0,0\n").contains("f.csv:3:"));
        assert_eq!(
            err("t,x,y,z,qw,qx,qy,qz\n0,0,0,0,0,0,0,0\n"),
            "f.csv:2: columns 5-8 (`qw,qx,qy,qz`): quaternion has zero norm"
        );
        assert_eq!(
            err("t,x,y,z\n0,0,0,\n"),
            "f.csv:2: column 4 (`z`): `` is not a finite number"
        );
        // Without a header, the first row's arity chooses the layout.
        assert_eq!(
            err("0,0,0\n"),
            "f.csv:1: 3 fields, expected 4 (t,x,y,z) or 8 (t,x,y,z,qw,qx,qy,qz)"
        );
        assert_eq!(
            err("0,0,abc,0\n"),
            "f.csv:1: column 3 (`y`): `abc` is not a finite number"
        );
    }

    #[test]
    fn regression_csv_targets_of_1e300_are_rejected_naming_file_line_and_column() {
        assert_eq!(
            targets_err("x,y,z\n0.3,0,0.5\n0.3,0,1e300\n"),
            "g.csv:3: column 3 (`z`): `1e300` is beyond ±1000000 m"
        );
        assert_eq!(
            targets_err("# targets\n0.3,-2e6,0.5\n"),
            "g.csv:2: column 2 (`y`): `-2e6` is beyond ±1000000 m"
        );
        for bad in ["nan", "inf", "-inf", "1e999", "NaN", "infinity"] {
            assert_eq!(
                targets_err(&format!("0.3,{bad},0.5\n")),
                format!("g.csv:1: column 2 (`y`): `{bad}` is not a finite number")
            );
        }
        assert_eq!(
            err("t,x,y,z\n0,1e300,0,0\n"),
            "f.csv:2: column 2 (`x`): `1e300` is beyond ±1000000 m"
        );
        assert_eq!(
            err("t,x,y,z\n1e300,0,0,0\n"),
            "f.csv:2: column 1 (`t`): `1e300` is beyond ±1000000000 s"
        );
        // A step of 1e-300 s would overflow the jerk of the smoothness metric.
        assert_eq!(
            err("t,x,y,z\n0,0,0,0\n1e-300,0,0,0\n"),
            "f.csv:3: column 1 (`t`): time `1e-300` is only 1e-300 s after the previous \
             time `0` (the smallest step is 1e-6 s)"
        );
    }

    #[test]
    fn regression_csv_quaternion_of_1e200_is_read_as_target_pose_reads_it() {
        let t = parse_targets("g.csv", "0.3,0,0.5,1e200,1e200,0,0\n", false).unwrap();
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let expected = Target::pose([0.3, 0.0, 0.5], [1e200, 1e200, 0.0, 0.0]);
        assert_eq!(t[0], expected);
        assert_eq!(t[0], Target::pose([0.3, 0.0, 0.5], [s, s, 0.0, 0.0]));
        let tr = parse_trajectory("f.csv", "0,0,0,0,0,0,1e200,1e200\n").unwrap();
        let q = tr.orientations.unwrap()[0];
        assert_eq!(
            q,
            jointly_core::frame::normalize_scaled(&[0.0, 0.0, 1.0, 1.0]).unwrap()
        );
        assert!((q[3] - s).abs() < 2e-16, "{q:?}");
        assert_eq!(
            targets_err("0.3,0,0.5,0,0,0,0\n"),
            "g.csv:1: columns 4-7 (`qw,qx,qy,qz`): quaternion has zero norm"
        );
        assert!(parse_targets("g.csv", "0.3,0,0.5,0,0,0,0\n", true).is_err());
    }

    #[test]
    fn the_dialect_header_optional_bom_comments_blank_lines_quotes() {
        let plain = parse_targets("g.csv", "0.1,0.2,0.3\n0.4,0.5,0.6\n", true).unwrap();
        for text in [
            "x,y,z\n0.1,0.2,0.3\n0.4,0.5,0.6\n",
            "\u{feff}X, Y, Z\r\n0.1, 0.2, 0.3\r\n0.4,0.5,0.6",
            "# a comment with a \"quote\n  # indented comment, 1,2\n\n0.1,0.2,0.3\n   \n0.4,0.5,0.6\n",
            "\"x\",\"y\",\"z\"\n\"0.1\",0.2,0.3\n0.4,0.5,\"0.6\"\n",
        ] {
            assert_eq!(
                parse_targets("g.csv", text, true).unwrap(),
                plain,
                "{text:?}"
            );
        }
        // Line numbers count the skipped lines.
        assert_eq!(
            targets_err("# c\n\n0.1,0.2,0.3\n# c\n0.1,0.2\n"),
            "g.csv:5: 2 fields, expected 3 (x,y,z) or 7 (x,y,z,qw,qx,qy,qz)"
        );
        assert_eq!(
            targets_err("x,y,z,qw\n"),
            "g.csv:1: bad header `x,y,z,qw` (expected `x,y,z` or `x,y,z,qw,qx,qy,qz`)"
        );
        assert_eq!(
            targets_err("1,2,3,4\n"),
            "g.csv:1: 4 fields, expected 3 (x,y,z) or 7 (x,y,z,qw,qx,qy,qz)"
        );
        assert!(targets_err("").contains("g.csv: empty file"));
        // An unbalanced quote: one line naming where the field starts.
        assert_eq!(
            targets_err("0.1,0.2,0.3\n\"0.1,0.2,0.3\n0.1,0.2,0.3\n"),
            "g.csv:2: malformed CSV: a quoted field runs over several lines (an unbalanced `\"`?)"
        );
        let long = format!("0.1,{},0.3\n", "9".repeat(400) + "x");
        assert!(
            targets_err(&long).contains("`99999999"),
            "{}",
            targets_err(&long)
        );
        assert!(targets_err(&long).len() < 120, "{}", targets_err(&long));
        // Without a header, position and pose rows parse, and then the task
        // refuses the rows that do not fit it (regression test below); with
        // a header they do not parse.
        assert_eq!(
            targets_err("x,y,z\n0.1,0.2,0.3\n0.1,0.2,0.3,1,0,0,0\n"),
            "g.csv:3: expected 3 fields, found 7"
        );
        assert_eq!(
            targets_err("0.1,0.2,0.3\n0.1,0.2,0.3,1\n"),
            "g.csv:2: 4 fields, expected 3 (x,y,z) or 7 (x,y,z,qw,qx,qy,qz)"
        );
    }

    /// `jointly bench --targets` on a position task dropped the quaternion
    /// of pose rows and reported success for answers 99.7° off the asked
    /// orientation; on a pose task a position row failed later without
    /// the file or the line. Each is now an error naming the row.
    #[test]
    fn regression_a_pose_row_for_a_position_task_lost_its_orientation_silently() {
        let mixed = "0.1,0.2,0.3\n0.1,0.2,0.3,1,0,0,0\n";
        let e = parse_targets("g.csv", mixed, true).unwrap_err().to_string();
        assert!(
            e.starts_with("g.csv:2: this row has an orientation (qw,qx,qy,qz) but the model's task is a position task"),
            "{e}"
        );
        let e = parse_targets("g.csv", mixed, false)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with(
                "g.csv:1: this row has no orientation but the model's task is a pose task"
            ),
            "{e}"
        );
        let pose = parse_targets("g.csv", "0.1,0.2,0.3,1,0,0,0\n", false).unwrap();
        assert!(pose[0].first().orientation.is_some());
        let p = parse_targets("g.csv", "# c\n0.1,0.2,0.3\n", true).unwrap();
        assert_eq!(p[0], Target::position([0.1, 0.2, 0.3]));
    }

    #[test]
    fn read_missing_file_names_it() {
        let p = std::env::temp_dir().join("jointly-eval-no-such-file-8f3a.csv");
        let e = read_trajectory(&p).unwrap_err().to_string();
        assert!(
            e.contains("jointly-eval-no-such-file-8f3a.csv: cannot read"),
            "{e}"
        );
        assert!(read_targets(&p, false).is_err());
    }

    #[test]
    fn regression_csv_files_over_64_mib_are_refused_before_they_are_read() {
        let p = std::env::temp_dir().join(format!("jointly-huge-{}.csv", std::process::id()));
        let cleanup = crate::test_scratch::Scratch::adopt(p.clone());
        let f = std::fs::File::create(&p).unwrap();
        f.set_len(MAX_CSV_BYTES + 1).unwrap();
        drop(f);
        let e = read_trajectory(&p).unwrap_err();
        let e2 = read_targets(&p, false).unwrap_err();
        drop(cleanup); // removes the file
        for e in [e, e2] {
            assert!(matches!(e, CsvError::TooLarge { .. }), "{e}");
            assert!(
                e.to_string().contains("over the limit of 67108864 bytes"),
                "{e}"
            );
        }
    }

    #[test]
    fn joint_table_round_trip_and_errors() {
        let names = vec!["a".to_string(), "b".to_string()];
        let t = vec![0.0, 0.1, 0.30000000000000004];
        let rows = vec![vec![1.0 / 3.0, -2.5e-12], vec![0.0, 1e300], vec![-0.0, 7.0]];
        let s = write_joint_table(&names, &t, &rows);
        let jt = parse_joint_table("j.csv", &s).unwrap();
        assert_eq!(jt.names, names);
        assert_eq!(jt.t, t);
        assert_eq!(jt.rows, rows);
        let e = parse_joint_table("j.csv", "q,a\n0,1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("j.csv:1: bad header"), "{e}");
        let e = parse_joint_table("j.csv", "t,a\n0,1,2\n")
            .unwrap_err()
            .to_string();
        assert_eq!(e, "j.csv:2: expected 2 fields, found 3");
    }

    proptest! {
        #[test]
        fn trajectory_round_trips_exactly(
            rows in prop::collection::vec(
                (0.001f64..10.0, prop::array::uniform3(-1e3f64..1e3)), 1..50),
        ) {
            let mut t = Vec::new();
            let mut acc = -5.0;
            for (dt, _) in &rows {
                acc += dt;
                t.push(acc);
            }
            let tr = Trajectory {
                t,
                positions: rows.iter().map(|r| r.1).collect(),
                orientations: None,
            };
            let back = parse_trajectory("r.csv", &write_trajectory(&tr)).unwrap();
            prop_assert_eq!(back, tr);
        }

        #[test]
        fn pose_round_trips_to_unit_quaternions(
            q in prop::array::uniform4(-1.0f64..1.0),
        ) {
            prop_assume!(q.iter().map(|x| x * x).sum::<f64>() > 1e-6);
            let tr = Trajectory { t: vec![0.0], positions: vec![[1.0, 2.0, 3.0]], orientations: Some(vec![q]) };
            let back = parse_trajectory("r.csv", &write_trajectory(&tr)).unwrap();
            let bq = back.orientations.unwrap()[0];
            let n: f64 = bq.iter().map(|x| x * x).sum();
            prop_assert!((n - 1.0).abs() < 1e-12);
            let qn = q.iter().map(|x| x * x).sum::<f64>().sqrt();
            for i in 0..4 {
                prop_assert!((bq[i] - q[i] / qn).abs() < 1e-12);
            }
        }
    }
}
