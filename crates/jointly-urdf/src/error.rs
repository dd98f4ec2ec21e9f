//! The loading error: one line naming the file, the line when known, and the
//! item at fault.

use std::fmt;

use thiserror::Error;

/// An error loading a URDF or a model file.
///
/// Its `Display` is one line: `<file>: <what> '<item>'`, or
/// `<file>:<line>: <what> '<item>'` when the position in the file is known.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadError {
    /// The file (or shipped model name) at fault.
    pub file: String,
    /// 1-based line in `file`, when known.
    pub line: Option<usize>,
    /// What is wrong.
    pub kind: LoadErrorKind,
}

/// What is wrong, naming the element at fault.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LoadErrorKind {
    /// The file could not be read.
    #[error("cannot read the file: {0}")]
    Io(String),
    /// The spec is neither a file nor a shipped model.
    #[error("no such file, and '{spec}' is not a shipped model (shipped: {shipped})")]
    NotFound {
        /// What the user asked for.
        spec: String,
        /// Comma-separated shipped names.
        shipped: String,
    },
    /// The file is empty.
    #[error("the file is empty")]
    Empty,
    /// The URDF XML could not be parsed.
    #[error("malformed URDF: {0}")]
    Xml(String),
    /// A joint `type` that URDF does not define.
    #[error("joint '{joint}' has an unknown joint type{detail}")]
    UnknownJointType {
        /// The joint (or `?` when it could not be found).
        joint: String,
        /// Extra detail from the parser (may be empty).
        detail: String,
    },
    /// A NaN or infinite number.
    #[error("{item} has a non-finite {field}")]
    NonFinite {
        /// The element (`joint 'x'`, `key 'y'` …).
        item: String,
        /// Which number.
        field: String,
    },
    /// The TOML could not be parsed (syntax, unknown key, wrong type).
    #[error("{0}")]
    Toml(String),
    /// A required key is missing.
    #[error("missing key '{key}'{context}")]
    MissingKey {
        /// The key.
        key: String,
        /// Where (may be empty), e.g. ` in constraint on joint 'j4'`.
        context: String,
    },
    /// A key that is not allowed in this context.
    #[error("key '{key}' is not allowed{context}")]
    KeyNotAllowed {
        /// The key.
        key: String,
        /// Where, e.g. ` for kind 'mirror'`.
        context: String,
    },
    /// A value that is not one of the allowed names.
    #[error("unknown {what} '{value}' (expected {expected})")]
    UnknownValue {
        /// `kind`, `units`, `task`, `mimic`, `input kind`.
        what: String,
        /// The value given.
        value: String,
        /// The allowed values.
        expected: String,
    },
    /// A joint name that is not in the URDF.
    #[error("unknown joint '{0}'")]
    UnknownJoint(String),
    /// A link name that is not in the URDF.
    #[error("unknown link '{0}'")]
    UnknownLink(String),
    /// A model-level problem, fully described.
    #[error("{0}")]
    Invalid(String),
    /// An error of the core (robot, chain, constraints), naming the item.
    #[error("{0}")]
    Core(jointly_core::Error),
}

impl LoadError {
    /// An error in `file` without a line.
    pub fn new(file: impl Into<String>, kind: LoadErrorKind) -> Self {
        Self {
            file: file.into(),
            line: None,
            kind,
        }
    }

    /// An error in `file` at a 1-based line.
    pub fn at(file: impl Into<String>, line: Option<usize>, kind: LoadErrorKind) -> Self {
        Self {
            file: file.into(),
            line,
            kind,
        }
    }
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // Keep it to one line whatever the inner message holds.
        let msg = one_line(&self.kind.to_string());
        match self.line {
            Some(l) => write!(f, "{}:{}: {}", self.file, l, msg),
            None => write!(f, "{}: {}", self.file, msg),
        }
    }
}

impl std::error::Error for LoadError {}

/// Collapses whitespace runs (including newlines) into single spaces.
pub(crate) fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// 1-based line of a byte offset in `text`.
pub(crate) fn line_of(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()[..end]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

impl From<jointly_core::Error> for LoadErrorKind {
    fn from(e: jointly_core::Error) -> Self {
        Self::Core(e)
    }
}

impl From<jointly_core::ModelError> for LoadErrorKind {
    fn from(e: jointly_core::ModelError) -> Self {
        Self::Core(e.into())
    }
}
