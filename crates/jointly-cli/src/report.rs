//! The CLI's error type, its outcome, the standard streams and the number
//! formats of its reports.
//!
//! * Errors are one line: `jointly: <message>` (exit 1), or a usage error
//!   in clap's style `error: <message>` (exit 2) for a bad argument.
//! * stdout: a closed pipe (`| head`) is not an error; a full disk
//!   (`>/dev/full`) or a closed stdout (`>&-`) is (exit 1): output is never
//!   lost silently.
//! * stderr: warnings and errors never panic when stderr cannot be written
//!   (`2>/dev/full`); they are then lost, the exit code still says what
//!   happened.

use std::fmt;
use std::io::Write;

use jointly::core::format::compact;
use jointly::core::{Chain, JointKind, Limits};

/// An error of the CLI.
#[derive(Debug)]
pub enum CliError {
    /// A bad command-line argument (exit 2), e.g. `--q` with the wrong
    /// count for the model.
    Usage(String),
    /// Anything else (exit 1): a bad file, a model error, a failed write.
    Failed(String),
}

impl CliError {
    /// A usage error (exit 2).
    pub fn usage(message: impl Into<String>) -> Self {
        Self::Usage(message.into())
    }
    /// An error (exit 1).
    pub fn new(message: impl Into<String>) -> Self {
        Self::Failed(message.into())
    }
    /// The exit code: 2 for usage errors, 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Usage(_) => 2,
            Self::Failed(_) => 1,
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (Self::Usage(m) | Self::Failed(m)) = self;
        let one: Vec<&str> = m.split_whitespace().collect();
        f.write_str(&one.join(" "))
    }
}

macro_rules! failed_from {
    ($($t:ty),+) => {
        $(impl From<$t> for CliError {
            fn from(e: $t) -> Self {
                Self::Failed(e.to_string())
            }
        })+
    };
}

failed_from!(
    jointly::urdf::LoadError,
    jointly::core::Error,
    jointly::core::ModelError,
    jointly::core::SolveError,
    jointly::eval::experiment::ExperimentError,
    jointly::eval::files::FileError
);

/// How a command ended when it did not fail.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Every solve converged (or the command solves nothing): exit 0.
    Done,
    /// Some solve did not converge: exit 3 (0 with `--allow-failures`).
    NotConverged,
}

impl Outcome {
    /// `Done` when `failed == 0`.
    pub fn from_failures(failed: usize) -> Self {
        if failed == 0 {
            Self::Done
        } else {
            Self::NotConverged
        }
    }
}

/// True when fd 1 is the `/dev/null` that the Rust runtime opens (read and
/// write) in place of a stdout that was closed at start (`>&-`); a
/// redirect `>/dev/null` opens it write-only and is not reported. Linux
/// only (elsewhere: false).
pub fn stdout_was_closed() -> bool {
    if !cfg!(target_os = "linux") {
        return false;
    }
    let Ok(link) = std::fs::read_link("/proc/self/fd/1") else {
        return false;
    };
    if link != std::path::Path::new("/dev/null") {
        return false;
    }
    let Ok(info) = std::fs::read_to_string("/proc/self/fdinfo/1") else {
        return false;
    };
    info.lines()
        .find_map(|l| l.strip_prefix("flags:"))
        .and_then(|f| u32::from_str_radix(f.trim(), 8).ok())
        .is_some_and(|flags| flags & 0o3 == 0o2)
}

/// Writes `text` to stdout. A closed pipe (`| head`) is not an error.
///
/// # Errors
/// stdout closed, or the write fails (a full disk).
pub fn print(text: &str) -> Result<(), CliError> {
    if stdout_was_closed() {
        return Err(CliError::new(
            "cannot write the output: standard output is closed",
        ));
    }
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(CliError::new(format!("cannot write the output: {e}"))),
    }
}

/// Writes one line to stderr; never fails (a full or closed stderr loses
/// the line).
pub fn eprint_line(line: &str) {
    let mut err = std::io::stderr().lock();
    let _ = writeln!(err, "{line}");
    let _ = err.flush();
}

/// Writes `warning: <w>` lines to stderr.
pub fn warn_all<W: fmt::Display>(warnings: &[W]) {
    for w in warnings {
        eprint_line(&format!("warning: {w}"));
    }
}

/// A compact number (the core's [`compact`]: up to 6 decimals; callers
/// never pass infinities, see [`limits`]).
pub fn num(v: f64) -> String {
    compact(v)
}

/// `[x, y, z]` with compact numbers.
pub fn vec3(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| num(*x)).collect();
    format!("[{}]", parts.join(", "))
}

/// Position and velocity limits, degrees for angular joints; one-sided and
/// missing bounds in words (never `inf`).
pub fn limits(kind: &JointKind, l: &Limits) -> String {
    let (scale, unit, vunit) = if kind.is_angular() {
        (180.0 / std::f64::consts::PI, "°", "°/s")
    } else {
        (1.0, " m", " m/s")
    };
    let mut s = match (l.lower.is_finite(), l.upper.is_finite()) {
        (true, true) => format!(
            "[{}{unit}, {}{unit}]",
            num(l.lower * scale),
            num(l.upper * scale)
        ),
        (false, false) => "unlimited".to_string(),
        (true, false) => format!("≥ {}{unit}", num(l.lower * scale)),
        (false, true) => format!("≤ {}{unit}", num(l.upper * scale)),
    };
    if l.velocity.is_finite() {
        s.push_str(&format!(", velocity {}{vunit}", num(l.velocity * scale)));
    }
    s
}

/// A joint value with its unit (rad with degrees, or m).
pub fn value(kind: &JointKind, v: f64) -> String {
    if kind.is_angular() {
        format!("{} rad ({}°)", num(v), num(v.to_degrees()))
    } else {
        format!("{} m", num(v))
    }
}

/// Parses a comma-separated list of finite numbers; errors name the bad
/// item (1-based). An empty text is an empty list.
///
/// # Errors
/// The first item that is not a finite number (a message for clap, which
/// prefixes the flag and makes it a usage error).
pub fn parse_list(text: &str) -> Result<Vec<f64>, String> {
    if text.trim().is_empty() {
        return Ok(Vec::new());
    }
    let mut v = Vec::new();
    for (i, item) in text.split(',').map(str::trim).enumerate() {
        let x: f64 = item
            .parse()
            .map_err(|_| format!("item {} '{item}' is not a number", i + 1))?;
        if !x.is_finite() {
            return Err(format!("item {} '{item}' is not a finite number", i + 1));
        }
        v.push(x);
    }
    Ok(v)
}

/// Checks a posture given on the command line (`--q`, `--seed-q`): one
/// value per variable of `chain`.
///
/// # Errors
/// A usage error naming the flag, the counts and the variables.
pub fn posture(flag: &str, values: &[f64], chain: &Chain) -> Result<Vec<f64>, CliError> {
    let n = chain.dof();
    if values.len() != n {
        let names: Vec<&str> = chain.variable_names().collect();
        return Err(CliError::usage(format!(
            "{flag} has {} values, expected {n} (joints: {})",
            values.len(),
            names.join(", ")
        )));
    }
    Ok(values.to_vec())
}

/// A value for one link task: `link=value`, or a bare `value` for a model
/// with one link task.
#[derive(Debug, Clone)]
pub struct ForTask<T> {
    /// The task's link (or task) name, if given.
    pub link: Option<String>,
    /// The value.
    pub value: T,
}

/// Puts one value per link task in the model's task order: a bare value
/// fits a model with one link task; otherwise every value names its task's
/// link (or task), each task exactly once. `option` is the flag's name for
/// the messages (usage errors, exit 2).
pub fn per_task<T: Clone>(
    model: &jointly::core::Model,
    option: &str,
    items: &[ForTask<T>],
) -> Result<Vec<T>, CliError> {
    let tasks = model.link_tasks();
    let known: Vec<String> = tasks
        .iter()
        .map(|t| t.link().unwrap_or(t.name()).to_string())
        .collect();
    let list = known.join(", ");
    if let [one] = items
        && tasks.len() == 1
        && one.link.is_none()
    {
        return Ok(vec![one.value.clone()]);
    }
    let mut out: Vec<Option<T>> = vec![None; tasks.len()];
    for item in items {
        let Some(link) = &item.link else {
            return Err(CliError::usage(format!(
                "{option}: {} has {} link tasks ({list}): give one {option} LINK=… per task",
                model.name(),
                tasks.len()
            )));
        };
        let Some(k) = tasks
            .iter()
            .position(|t| t.link() == Some(link.as_str()) || t.name() == link)
        else {
            return Err(CliError::usage(format!(
                "{option} {link}=…: {} has no link task '{link}' (its link tasks: {list})",
                model.name()
            )));
        };
        if out[k].is_some() {
            return Err(CliError::usage(format!("{option} {link}=… is given twice")));
        }
        out[k] = Some(item.value.clone());
    }
    let missing: Vec<&str> = known
        .iter()
        .zip(&out)
        .filter(|(_, v)| v.is_none())
        .map(|(n, _)| n.as_str())
        .collect();
    if !missing.is_empty() {
        return Err(CliError::usage(format!(
            "{option}: no value for the link task(s) {} of {} (give one {option} LINK=… per task: {list})",
            missing.join(", "),
            model.name()
        )));
    }
    Ok(out.into_iter().flatten().collect())
}

/// Residual (rad, or m) above which the CLI says a coupling is not held
/// (`fk` at a given q, a converged `solve`): the solvers' holding band floor.
pub const COUPLING_HELD: f64 = 1e-6;

/// Most stale files named in [`warn_stale`].
const STALE_LISTED: usize = 8;

/// The time to give [`warn_stale`]: `dir`'s file-system clock now
/// (`None` when `dir` does not exist yet: nothing in it can be stale).
pub fn before_writing(dir: &std::path::Path) -> Option<std::time::SystemTime> {
    jointly::eval::files::file_clock(dir)
}

/// Warns (stderr) about the files directly in `dir` that this run did not
/// write (modified before `since`, from [`before_writing`]): an earlier
/// run's results, which no longer match this one's.
pub fn warn_stale(dir: &std::path::Path, since: Option<std::time::SystemTime>) {
    let Some(since) = since else {
        return;
    };
    let old = jointly::eval::files::stale(dir, since);
    if old.is_empty() {
        return;
    }
    let mut names = old
        .iter()
        .take(STALE_LISTED)
        .map(String::as_str)
        .collect::<Vec<_>>()
        .join(", ");
    if old.len() > STALE_LISTED {
        names.push_str(&format!(" and {} more", old.len() - STALE_LISTED));
    }
    eprint_line(&format!(
        "warning: {} also has files this run did not write (from an earlier run, they do not match these results): {names}",
        dir.display()
    ));
}
