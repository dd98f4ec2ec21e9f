//! Printing helpers and the CLI error type.

use std::fmt;
use std::io::Write;

use jointly::core::{JointKind, Limits};

/// An error of the CLI: one line, printed as `jointly: <message>`.
#[derive(Debug)]
pub struct CliError(pub String);

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let one: Vec<&str> = self.0.split_whitespace().collect();
        f.write_str(&one.join(" "))
    }
}

impl From<jointly::urdf::LoadError> for CliError {
    fn from(e: jointly::urdf::LoadError) -> Self {
        Self(e.to_string())
    }
}

impl From<jointly::core::Error> for CliError {
    fn from(e: jointly::core::Error) -> Self {
        Self(e.to_string())
    }
}

impl From<jointly::core::ModelError> for CliError {
    fn from(e: jointly::core::ModelError) -> Self {
        Self(e.to_string())
    }
}

impl From<jointly::core::SolveError> for CliError {
    fn from(e: jointly::core::SolveError) -> Self {
        Self(e.to_string())
    }
}

impl From<jointly::eval::experiment::ExperimentError> for CliError {
    fn from(e: jointly::eval::experiment::ExperimentError) -> Self {
        Self(e.to_string())
    }
}

impl From<std::io::Error> for CliError {
    fn from(e: std::io::Error) -> Self {
        Self(format!("cannot write the output: {e}"))
    }
}

/// Writes `text` to stdout; a closed pipe (`| head`) is not an error.
pub fn print(text: &str) -> Result<(), CliError> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => Ok(r?),
    }
}

/// A compact number: up to 6 decimals, trailing zeros removed.
pub fn num(v: f64) -> String {
    if v.is_infinite() {
        return if v > 0.0 { "inf".into() } else { "-inf".into() };
    }
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.').to_string();
    if s == "-0" { "0".into() } else { s }
}

/// `[x, y, z]` with compact numbers.
pub fn vec3(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| num(*x)).collect();
    format!("[{}]", parts.join(", "))
}

/// Position and velocity limits, degrees for angular joints.
pub fn limits(kind: &JointKind, l: &Limits) -> String {
    let (scale, unit, vunit) = if kind.is_angular() {
        (180.0 / std::f64::consts::PI, "°", "°/s")
    } else {
        (1.0, " m", " m/s")
    };
    let mut s = if l.is_bounded() {
        format!(
            "[{}{unit}, {}{unit}]",
            num(l.lower * scale),
            num(l.upper * scale)
        )
    } else if l.lower.is_infinite() && l.upper.is_infinite() {
        "unlimited".to_string()
    } else {
        format!("[{}, {}]", num(l.lower * scale), num(l.upper * scale))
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

/// Parses a comma-separated list of finite numbers for `flag`; errors name
/// the flag and the bad item.
pub fn parse_list(flag: &str, text: &str) -> Result<Vec<f64>, CliError> {
    let mut v = Vec::new();
    for (i, item) in text.split(',').map(str::trim).enumerate() {
        let x: f64 = item
            .parse()
            .map_err(|_| CliError(format!("{flag}: item {} '{item}' is not a number", i + 1)))?;
        if !x.is_finite() {
            return Err(CliError(format!(
                "{flag}: item {} '{item}' is not a finite number",
                i + 1
            )));
        }
        v.push(x);
    }
    Ok(v)
}
