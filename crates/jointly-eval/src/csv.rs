//! Reading and writing trajectory and joint tables as CSV.
//!
//! # Trajectory files
//!
//! The first non-blank line is a header, either `t,x,y,z` (positions only) or
//! `t,x,y,z,qw,qx,qy,qz` (poses; the quaternion is `[w, x, y, z]`). Header names
//! are compared case-insensitively after trimming spaces. Every following
//! non-blank line is one sample; fields are separated by `,` and may be padded
//! with spaces. A UTF-8 byte-order mark and `\r\n` line ends are accepted.
//!
//! A file is rejected — with the file name, the 1-based line number and the
//! column (index and header name) in the message — when a row has the wrong
//! number of fields, a field is not a number or not finite, the time stamps are
//! not strictly increasing, or a quaternion has zero norm. Quaternions are
//! normalised on reading. A file without data rows is rejected as empty.
//!
//! # Float format
//!
//! Numbers are written with Rust's `{}` formatting of `f64`, which prints the
//! shortest decimal string that parses back to the same `f64`, so
//! [`write_trajectory`] followed by [`parse_trajectory`] is lossless (except
//! that quaternions are re-normalised).

use std::path::Path;

use thiserror::Error;

use crate::trajectory::Trajectory;

const POSITION_HEADER: [&str; 4] = ["t", "x", "y", "z"];
const POSE_HEADER: [&str; 8] = ["t", "x", "y", "z", "qw", "qx", "qy", "qz"];

/// Error reading a CSV file. Every variant names the file (as given by the
/// caller) and, where it applies, the 1-based line and column.
#[derive(Debug, Error)]
pub enum CsvError {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// File name.
        file: String,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
    /// No header, or a header but no data rows.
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
        /// Number of header columns.
        expected: usize,
        /// Number of fields in the row.
        found: usize,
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
        /// Header name of the column.
        name: String,
        /// The offending text.
        text: String,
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
    /// A quaternion of zero norm.
    #[error("{file}:{line}: columns 5-8 (`qw,qx,qy,qz`): quaternion has zero norm")]
    ZeroQuaternion {
        /// File name.
        file: String,
        /// Line number.
        line: usize,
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

/// Reads a trajectory CSV file (see the [module docs](self)); the path as
/// displayed is used as the file name in errors.
///
/// # Errors
/// [`CsvError::Io`] if the file cannot be read, otherwise as [`parse_trajectory`].
pub fn read_trajectory(path: &Path) -> Result<Trajectory, CsvError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| CsvError::Io {
        file: name.clone(),
        source,
    })?;
    parse_trajectory(&name, &text)
}

/// Parses trajectory CSV text (see the [module docs](self)); `file` is only used
/// in error messages.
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
///
/// let err = parse_trajectory("demo.csv", "t,x,y,z\n0,0,0,nan\n").unwrap_err();
/// assert_eq!(err.to_string(), "demo.csv:2: column 4 (`z`): `nan` is not a finite number");
/// # Ok::<(), jointly_eval::csv::CsvError>(())
/// ```
pub fn parse_trajectory(file: &str, text: &str) -> Result<Trajectory, CsvError> {
    let mut lines = data_lines(text);
    let Some((hline, header)) = lines.next() else {
        return Err(CsvError::Empty {
            file: file.to_string(),
            expected: POSITION_HEADER.join(","),
        });
    };
    let names: Vec<String> = split(header).map(|s| s.to_ascii_lowercase()).collect();
    let pose = if names == POSITION_HEADER {
        false
    } else if names == POSE_HEADER {
        true
    } else {
        return Err(CsvError::Header {
            file: file.to_string(),
            line: hline,
            found: header.trim().to_string(),
            expected: format!(
                "`{}` or `{}`",
                POSITION_HEADER.join(","),
                POSE_HEADER.join(",")
            ),
        });
    };

    let mut t = Vec::new();
    let mut positions = Vec::new();
    let mut orientations = Vec::new();
    for (line, row) in lines {
        let v = parse_row(file, line, row, &names)?;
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
        positions.push([v[1], v[2], v[3]]);
        if pose {
            let n = (v[4] * v[4] + v[5] * v[5] + v[6] * v[6] + v[7] * v[7]).sqrt();
            if !(n > 0.0 && n.is_finite()) {
                return Err(CsvError::ZeroQuaternion {
                    file: file.to_string(),
                    line,
                });
            }
            orientations.push([v[4] / n, v[5] / n, v[6] / n, v[7] / n]);
        }
    }
    if t.is_empty() {
        return Err(CsvError::Empty {
            file: file.to_string(),
            expected: names.join(","),
        });
    }
    Ok(Trajectory {
        t,
        positions,
        orientations: pose.then_some(orientations),
    })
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

/// Parses a joint table written by [`write_joint_table`]: the header must start
/// with `t`; every row must have as many finite numbers as the header has
/// columns, and `t` must be strictly increasing. `file` is used in errors.
///
/// # Errors
/// A [`CsvError`] naming `file`, the line and the column of the first problem.
pub fn parse_joint_table(file: &str, text: &str) -> Result<JointTable, CsvError> {
    let mut lines = data_lines(text);
    let Some((hline, header)) = lines.next() else {
        return Err(CsvError::Empty {
            file: file.to_string(),
            expected: "t,<joint names>".to_string(),
        });
    };
    let names: Vec<String> = split(header).map(str::to_string).collect();
    if names.first().map(|s| s.to_ascii_lowercase()).as_deref() != Some("t") {
        return Err(CsvError::Header {
            file: file.to_string(),
            line: hline,
            found: header.trim().to_string(),
            expected: "`t,<joint names>`".to_string(),
        });
    }
    let mut t: Vec<f64> = Vec::new();
    let mut rows = Vec::new();
    for (line, row) in lines {
        let mut v = parse_row(file, line, row, &names)?;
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

/// Non-blank lines with their 1-based line numbers (BOM stripped).
fn data_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l))
        .filter(|(_, l)| !l.trim().is_empty())
}

fn split(line: &str) -> impl Iterator<Item = &str> {
    line.split(',').map(str::trim)
}

fn parse_row(file: &str, line: usize, row: &str, names: &[String]) -> Result<Vec<f64>, CsvError> {
    let fields: Vec<&str> = split(row).collect();
    if fields.len() != names.len() {
        return Err(CsvError::Arity {
            file: file.to_string(),
            line,
            expected: names.len(),
            found: fields.len(),
        });
    }
    fields
        .iter()
        .enumerate()
        .map(|(i, text)| match text.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(CsvError::Number {
                file: file.to_string(),
                line,
                column: i + 1,
                name: names[i].clone(),
                text: (*text).to_string(),
            }),
        })
        .collect()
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

    #[test]
    fn errors_name_file_line_and_column() {
        assert!(err("").contains("f.csv: empty file"));
        assert!(err("\n  \n").contains("empty file"));
        assert!(err("t,x,y,z\n").contains("empty file"));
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
    }

    #[test]
    fn read_missing_file_names_it() {
        let p = std::env::temp_dir().join("jointly-eval-no-such-file-8f3a.csv");
        let e = read_trajectory(&p).unwrap_err().to_string();
        assert!(
            e.contains("jointly-eval-no-such-file-8f3a.csv: cannot read"),
            "{e}"
        );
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
