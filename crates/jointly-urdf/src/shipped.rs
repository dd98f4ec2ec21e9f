//! Models shipped inside the library (embedded with `include_str!`), so
//! `jointly check harmony` works from any directory. A shipped TOML's
//! `urdf = "x.urdf"` resolves to the embedded URDF of the same file name.
//!
//! To ship a model, add one `shipped!` line to `MODELS` in this file; the files
//! live in `models/<dir>/` at the workspace root.

use std::sync::LazyLock;

/// One shipped model: its model TOML and the URDF files it names.
#[derive(Debug)]
pub struct ShippedModel {
    /// The name users type (`harmony`, `panda` …).
    pub name: &'static str,
    /// File name of the model TOML (for messages).
    pub toml_file: &'static str,
    /// The model TOML text.
    pub toml: &'static str,
    /// `(file name, text)` of each URDF the TOML may name in `urdf = "…"`.
    pub urdfs: &'static [(&'static str, &'static str)],
}

/// `shipped!("name", "dir", "model.toml", ["robot.urdf", …])`
macro_rules! shipped {
    ($name:literal, $dir:literal, $toml:literal, [$($urdf:literal),+ $(,)?]) => {
        ShippedModel {
            name: $name,
            toml_file: $toml,
            toml: include_str!(concat!("../../../models/", $dir, "/", $toml)),
            urdfs: &[$(($urdf, include_str!(concat!("../../../models/", $dir, "/", $urdf)))),+],
        }
    };
}

static MODELS: &[ShippedModel] = &[
    shipped!(
        "harmony",
        "harmony",
        "harmony-right.toml",
        ["harmony-right.urdf"]
    ),
    shipped!(
        "harmony-right",
        "harmony",
        "harmony-right.toml",
        ["harmony-right.urdf"]
    ),
    shipped!(
        "harmony-left",
        "harmony",
        "harmony-left.toml",
        ["harmony-left.urdf"]
    ),
    shipped!("panda", "panda", "panda.toml", ["panda.urdf"]),
    shipped!("iiwa14", "iiwa14", "iiwa14.toml", ["iiwa14.urdf"]),
    shipped!(
        "dobot-magician",
        "dobot-magician",
        "dobot-magician.toml",
        ["dobot-magician.urdf"]
    ),
    shipped!(
        "robotiq-2f85",
        "robotiq-2f85",
        "robotiq-2f85.toml",
        ["robotiq-2f85.urdf"]
    ),
    shipped!(
        "human-arm",
        "human-arm",
        "human-arm.toml",
        ["human-arm.urdf"]
    ),
];

static NAMES: LazyLock<Vec<&'static str>> =
    LazyLock::new(|| MODELS.iter().map(|m| m.name).collect());

/// Names of the shipped models.
///
/// # Examples
/// ```
/// for name in jointly_urdf::shipped_names() {
///     assert!(jointly_urdf::shipped::find(name).is_some());
/// }
/// ```
pub fn shipped_names() -> &'static [&'static str] {
    NAMES.as_slice()
}

/// The shipped model called `name`, if any.
pub fn find(name: &str) -> Option<&'static ShippedModel> {
    MODELS.iter().find(|m| m.name == name)
}
