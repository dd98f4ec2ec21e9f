//! The error type of the viewer.

use thiserror::Error;

/// Why a page could not be built. `Display` is one line naming the file,
/// line or column at fault.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ViewError {
    /// A file or directory could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The file or directory.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// A run CSV is malformed (not a column mismatch).
    #[error("{file}:{line}: {message}")]
    Csv {
        /// The CSV file.
        file: String,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A column of a run CSV is not a joint of the model (the run was
    /// written for another model).
    #[error(
        "{file}: column {index} '{column}' is not a joint of model '{model}' \
         (the run does not match the model; its joints: {joints})"
    )]
    UnknownColumn {
        /// The CSV file.
        file: String,
        /// 1-based column number.
        index: usize,
        /// The header of that column.
        column: String,
        /// The model's name.
        model: String,
        /// The model's joints, comma separated.
        joints: String,
    },
    /// A joint of the model has no column in a run CSV.
    #[error(
        "{file}: no column for joint '{joint}' of model '{model}' (the run does not match the model)"
    )]
    MissingColumn {
        /// The CSV file.
        file: String,
        /// The joint without a column.
        joint: String,
        /// The model's name.
        model: String,
    },
    /// The run directory is not usable as a whole.
    #[error("{dir}: {message}")]
    Run {
        /// The run directory.
        dir: String,
        /// What is wrong.
        message: String,
    },
    /// The model could not be evaluated (from jointly-core or jointly-urdf).
    #[error("{0}")]
    Model(String),
}

impl From<jointly_core::Error> for ViewError {
    fn from(e: jointly_core::Error) -> Self {
        Self::Model(e.to_string())
    }
}

impl From<jointly_core::ModelError> for ViewError {
    fn from(e: jointly_core::ModelError) -> Self {
        Self::Model(e.to_string())
    }
}

impl From<jointly_core::SolveError> for ViewError {
    fn from(e: jointly_core::SolveError) -> Self {
        Self::Model(e.to_string())
    }
}

impl From<jointly_urdf::LoadError> for ViewError {
    fn from(e: jointly_urdf::LoadError) -> Self {
        Self::Model(e.to_string())
    }
}
