//! The loading error: one line naming the file, the line when known, and the
//! item at fault.

use std::fmt;
use std::sync::Arc;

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
    /// The underlying error (an I/O error, the TOML parser's error), when
    /// there is one: [`std::error::Error::source`] returns it.
    pub cause: Option<Cause>,
}

/// An underlying error kept for [`std::error::Error::source`]: shared, so
/// that a [`LoadError`] stays `Clone`; two causes are equal when they read
/// the same.
#[derive(Debug, Clone)]
pub struct Cause(Arc<Box<dyn std::error::Error + Send + Sync + 'static>>);

impl Cause {
    /// Wraps an error.
    pub fn new(e: impl std::error::Error + Send + Sync + 'static) -> Self {
        Self(Arc::new(Box::new(e)))
    }
    /// The error.
    pub fn get(&self) -> &(dyn std::error::Error + Send + Sync + 'static) {
        self.0.as_ref().as_ref()
    }
}

impl PartialEq for Cause {
    fn eq(&self, other: &Self) -> bool {
        self.0.to_string() == other.0.to_string()
    }
}

impl fmt::Display for Cause {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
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
    /// The file is larger than [`crate::limits::MAX_FILE_BYTES`].
    #[error("the file is {bytes} bytes, over the limit of {limit} bytes (64 MiB)")]
    TooLarge {
        /// Size of the file (or of the text given).
        bytes: u64,
        /// The limit.
        limit: u64,
    },
    /// Elements, arrays or tables nested beyond the limit
    /// ([`crate::limits::MAX_XML_DEPTH`], [`crate::limits::MAX_TOML_DEPTH`]).
    #[error("{what} are nested more than {limit} levels deep")]
    TooDeep {
        /// What is nested, e.g. `XML elements (at <x>)`.
        what: String,
        /// The limit.
        limit: usize,
    },
    /// The URDF XML could not be parsed.
    #[error("malformed URDF: {0}")]
    Xml(String),
    /// A xacro file (by its name, or an `xacro:` element) given as a URDF.
    #[error("xacro is not expanded: run `{command}` first")]
    Xacro {
        /// The command to run, e.g. `xacro arm.urdf.xacro > arm.urdf`.
        command: String,
    },
    /// An MJCF (MuJoCo) file given as a URDF.
    #[error(
        "this is an MJCF (MuJoCo) file (root element <mujoco>): MJCF is not read, jointly reads URDF only"
    )]
    Mjcf,
    /// An XML file whose root element is not `<robot>`.
    #[error("the root element is <{root}>, expected <robot>: not a URDF file")]
    NotUrdf {
        /// The root element found.
        root: String,
    },
    /// A URDF element that is missing something or holds a bad value.
    #[error("{element}: {message}")]
    Element {
        /// The element, e.g. `joint 'j2'` or `<link>`.
        element: String,
        /// What is wrong, e.g. `<origin> xyz: "0 0" has 2 numbers, expected 3`.
        message: String,
    },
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
        what: &'static str,
        /// The value given.
        value: String,
        /// The allowed values.
        expected: String,
    },
    /// A joint or link name that does not exist, with the closest known
    /// names (edit distance, up to 3).
    #[error(
        "{context} '{}'{}",
        crate::names::shown(name),
        crate::names::suffix(closest)
    )]
    UnknownName {
        /// What was looked for, e.g. `unknown joint`, `unknown tip link`,
        /// `joint 'j1' refers to unknown child link`.
        context: String,
        /// The unknown name.
        name: String,
        /// The closest known names, closest first (may be empty).
        closest: Box<[String]>,
    },
    /// A model-level problem, fully described.
    #[error("{0}")]
    Invalid(String),
    /// An error of the core (robot, chain, constraints), naming the item.
    #[error("{0}")]
    Core(Box<jointly_core::Error>),
}

impl LoadError {
    /// An error in `file` without a line.
    pub fn new(file: impl Into<String>, kind: LoadErrorKind) -> Self {
        Self {
            file: file.into(),
            line: None,
            kind,
            cause: None,
        }
    }

    /// An error in `file` at a 1-based line.
    pub fn at(file: impl Into<String>, line: Option<usize>, kind: LoadErrorKind) -> Self {
        Self {
            file: file.into(),
            line,
            kind,
            cause: None,
        }
    }

    /// The same error with its underlying `cause` (returned by
    /// [`std::error::Error::source`]).
    pub fn caused_by(mut self, cause: impl std::error::Error + Send + Sync + 'static) -> Self {
        self.cause = Some(Cause::new(cause));
        self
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

impl std::error::Error for LoadError {
    /// The underlying error when there is one (I/O, TOML parser), else the
    /// core error of a [`LoadErrorKind::Core`].
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        if let Some(c) = &self.cause {
            return Some(c.get());
        }
        match &self.kind {
            LoadErrorKind::Core(e) => Some(e.as_ref()),
            _ => None,
        }
    }
}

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
        Self::Core(Box::new(e))
    }
}

impl From<jointly_core::ModelError> for LoadErrorKind {
    fn from(e: jointly_core::ModelError) -> Self {
        Self::Core(Box::new(e.into()))
    }
}
