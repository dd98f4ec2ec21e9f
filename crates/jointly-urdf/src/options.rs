//! What completes or overrides a model file when it is loaded: shared by
//! the entry point (`load`) and the model-file reader, so neither depends
//! on the other for it.

use jointly_core::{MimicMode, TaskKind};

/// Choices that complete or override a model file.
///
/// For a bare URDF, `tip` is required and the rest default to: base = URDF
/// root, mimic = constraint, task = position. For a model TOML (file or
/// shipped), every field that is `Some` **overrides** the file's key
/// (`--tip`, `--base`, `--mimic`, `--task` on the command line win).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LoadOptions {
    /// Base link (default: the file's `base`, else the URDF root).
    pub base: Option<String>,
    /// Tip link (required for a bare URDF).
    pub tip: Option<String>,
    /// Mimic handling (default: the file's `mimic`, else constraint).
    pub mimic: Option<MimicMode>,
    /// Task kind (default: the file's `task`, else position).
    pub task: Option<TaskKind>,
}
