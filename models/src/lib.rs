//! # jointly-models
//!
//! The robot models shipped with `jointly`: each is a URDF plus a model file
//! (TOML) in its own folder of this crate (`harmony/`, `panda/`, …), with a
//! README giving the source of its parameters. This crate is the only one
//! that embeds those files; `jointly-urdf` looks shipped models up here by
//! name, so `jointly check harmony` works from any directory.
//!
//! [`harmony`] also generates the Harmony exoskeleton's URDF from a user's
//! sizes.
//!
//! To ship a model, add its folder and one `shipped!` line to `MODELS` in
//! this file.
//!
//! # Examples
//! ```
//! let m = jointly_models::find("harmony").expect("shipped");
//! assert_eq!(m.toml_file, "harmony-right.toml");
//! assert!(m.urdf("harmony-right.urdf").is_some());
//! assert!(jointly_models::names().contains(&"panda"));
//! ```
#![forbid(unsafe_code)]

pub mod harmony;

/// One shipped model: its model TOML and the URDF files it names.
#[derive(Debug)]
pub struct ShippedModel {
    /// The name users type (`harmony`, `panda` …).
    pub name: &'static str,
    /// The folder of this crate that holds its files.
    pub dir: &'static str,
    /// File name of the model TOML (for messages).
    pub toml_file: &'static str,
    /// The model TOML text.
    pub toml: &'static str,
    /// `(file name, text)` of each URDF the TOML may name in `urdf = "…"`.
    pub urdfs: &'static [(&'static str, &'static str)],
}

impl ShippedModel {
    /// The text of the embedded URDF called `file`, if any.
    pub fn urdf(&self, file: &str) -> Option<&'static str> {
        self.urdfs.iter().find(|(n, _)| *n == file).map(|(_, t)| *t)
    }
}

/// `shipped!("name", "dir", "model.toml", ["robot.urdf", …])`
macro_rules! shipped {
    ($name:literal, $dir:literal, $toml:literal, [$($urdf:literal),+ $(,)?]) => {
        ShippedModel {
            name: $name,
            dir: $dir,
            toml_file: $toml,
            toml: include_str!(concat!("../", $dir, "/", $toml)),
            urdfs: &[$(($urdf, include_str!(concat!("../", $dir, "/", $urdf)))),+],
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
    shipped!(
        "harmony-bimanual",
        "harmony",
        "harmony-bimanual.toml",
        ["harmony-bimanual.urdf"]
    ),
    shipped!(
        "harmony-bimanual-symmetric",
        "harmony",
        "harmony-bimanual-symmetric.toml",
        ["harmony-bimanual.urdf"]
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

/// Every shipped model, in a fixed order.
pub fn all() -> &'static [ShippedModel] {
    MODELS
}

/// Names of the shipped models.
pub fn names() -> Vec<&'static str> {
    MODELS.iter().map(|m| m.name).collect()
}

/// The shipped model called `name`, if any.
pub fn find(name: &str) -> Option<&'static ShippedModel> {
    MODELS.iter().find(|m| m.name == name)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    /// The embedded texts are the files of this crate's folders, and every
    /// URDF a model file names is embedded with it.
    #[test]
    fn embedded_files_are_the_files_on_disk() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        for m in super::all() {
            let toml = std::fs::read_to_string(root.join(m.dir).join(m.toml_file)).unwrap();
            assert_eq!(toml, m.toml, "{}", m.name);
            for (file, text) in m.urdfs {
                let disk = std::fs::read_to_string(root.join(m.dir).join(file)).unwrap();
                assert_eq!(&disk, text, "{}: {file}", m.name);
                assert!(m.toml.contains(&format!("urdf = \"{file}\"")), "{}", m.name);
            }
        }
    }
}
