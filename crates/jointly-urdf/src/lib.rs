//! # jointly-urdf
//!
//! Loads robots and models for jointly: a URDF (read in one streaming pass) becomes a
//! [`jointly_core::Robot`]; a model file (TOML) adds the chain (base, tip),
//! the task, the mimic handling, a home posture and the joint equality
//! constraints, and becomes a [`jointly_core::Model`]. Shipped models are
//! embedded in the library.
//!
//! Entry point: [`load()`](fn@load). Every error is a [`LoadError`] whose `Display` is
//! one line naming the file, the line when known, and the item at fault.
//!
//! Files: `urdf.rs` (URDF → Robot), `model_file.rs` (TOML → Model),
//! `kinds.rs` (the `[[constraint]]` kinds, extensible), `entry.rs` (a
//! constraint table with the line of every key),
//! `shipped.rs` (embedded models), `load.rs` (the entry point),
//! `error.rs` (the error type), `limits.rs` (file size and nesting limits,
//! the bounded file reader), `names.rs` (closest names for unknown ones).
//!
//! ## The model file
//!
//! Every table denies unknown keys; errors carry `file:line:` and name the
//! key, joint or link at fault. `--base`/`--tip`/`--mimic` given in
//! [`LoadOptions`] override the file's keys.
//!
//! ```toml
//! name = "arm"
//! urdf = "arm.urdf"        # relative to this file
//! base = "base_link"       # optional, default: the URDF root
//! tip = "tool"
//! task = "position"        # position | pose (default position)
//! mimic = "constraint"     # constraint | eliminate (default constraint)
//!
//! [home]                   # joint = rad; unlisted joints 0
//! j1 = 0.3
//!
//! [[constraint]]
//! kind = "mirror"          # j2v = -j2
//! joint = "j2v"
//! of = "j2"
//!
//! [[constraint]]
//! kind = "linear"          # j4 = Σ multiplier·source + offset
//! joint = "j4"
//! sources = [{ joint = "j2", multiplier = -1.0 }, { joint = "j3", multiplier = -1.0 }]
//! offset = 0.0
//!
//! [[constraint]]
//! kind = "polynomial"      # joint = Σ coefficients[k]·u^k, in `units`
//! joint = "j1"
//! units = "deg"            # deg | rad, required
//! coefficients = [0.0, 0.085, 0.0036]
//! input = { kind = "elevation", from = "gh", to = "elbow", reference = [0, 0, -1] }
//! # or input = { kind = "joint", joint = "j3" }
//! ```
//!
//! In `mimic = "constraint"` mode every URDF `<mimic>` joint on the chain
//! whose source is on the chain becomes a `Linear` constraint named after the
//! mimic joint, placed before the file's constraints; a file constraint on
//! such a joint is "made dependent twice". In `mimic = "eliminate"` mode the
//! chain removes mimic joints from q.
#![forbid(unsafe_code)]

pub mod entry;
pub mod error;
pub mod kinds;
pub mod limits;
pub mod load;
mod model_file;
mod names;
mod options;
pub mod shipped;
pub mod urdf;

pub use error::{LoadError, LoadErrorKind};
pub use kinds::{ConstraintContext, ConstraintKinds, RegisterError};
pub use limits::{MAX_FILE_BYTES, MAX_TOML_DEPTH, MAX_XML_DEPTH};
pub use load::{
    LoadOptions, Loaded, leaf_links, load, load_model_str, load_model_str_with, load_urdf_str,
    load_with,
};
pub use model_file::{ExperimentDefaults, MAX_EXPERIMENT_SIZE};
pub use shipped::shipped_names;
pub use urdf::{UrdfRobot, read_urdf_file, read_urdf_str};
