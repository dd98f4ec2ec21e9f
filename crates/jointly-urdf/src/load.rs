//! The one entry point: a model TOML, a bare URDF or a shipped model name to
//! a [`Model`].

use std::path::{Path, PathBuf};

use jointly_core::{Model, Robot};

use crate::error::{LoadError, LoadErrorKind};
use crate::kinds::ConstraintKinds;
use crate::model_file::{self, Builder, ExperimentDefaults, RawModel};
pub use crate::options::LoadOptions;
use crate::shipped;
use crate::urdf::{UrdfRobot, read_urdf_file, read_urdf_str};

/// A loaded model with what it was loaded from.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The model (chain, constraints, tasks, projected home). Its
    /// `warnings()` include every load warning.
    pub model: Model,
    /// The whole robot tree from the URDF.
    pub robot: Robot,
    /// The file (or `<name> (shipped)`) the model came from.
    pub source: String,
    /// Every warning (the same list as `model.warnings()`).
    pub warnings: Vec<jointly_core::Warning>,
    /// The model file's `[experiment]` defaults (empty for a bare URDF).
    pub experiment: ExperimentDefaults,
}

/// Loads a model from `spec`: a model TOML path (`*.toml`), a bare URDF path
/// (any other existing file; `options.tip` required), or a shipped model
/// name (see [`crate::shipped_names`]). Existing files win over shipped
/// names.
///
/// # Errors
/// A [`LoadError`] naming the file, the line when known, and the item at
/// fault (joint, link, key).
///
/// # Examples
/// ```
/// use jointly_urdf::{load, LoadOptions};
/// let urdf = r#"<robot name="planar">
///   <link name="base"/><link name="l1"/><link name="tip"/>
///   <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
///     <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
///   <joint name="j1_tip" type="fixed"><parent link="l1"/><child link="tip"/>
///     <origin xyz="1 0 0"/></joint>
/// </robot>"#;
/// let path = std::env::temp_dir().join(format!("jointly-doc-{}.urdf", std::process::id()));
/// std::fs::write(&path, urdf).map_err(|e| e.to_string())?;
/// let options = LoadOptions { tip: Some("tip".into()), ..Default::default() };
/// let loaded = load(path.to_str().ok_or("path")?, &options)?;
/// let tip = loaded.model.chain().fk(&[std::f64::consts::FRAC_PI_2])?;
/// assert!((tip.translation.y - 1.0).abs() < 1e-12);
/// # std::fs::remove_file(&path).ok();
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn load(spec: &str, options: &LoadOptions) -> Result<Loaded, LoadError> {
    load_with(spec, options, &ConstraintKinds::builtin())
}

/// [`load`] with the constraint kinds of `kinds` (the built-ins plus the
/// user's, see [`ConstraintKinds::register`]).
///
/// # Errors
/// As [`load`].
pub fn load_with(
    spec: &str,
    options: &LoadOptions,
    kinds: &ConstraintKinds,
) -> Result<Loaded, LoadError> {
    let path = Path::new(spec);
    if path.is_file() {
        let is_toml = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
        let text = crate::limits::read_text(path, spec)?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        return if is_toml {
            load_model_str_with(&text, spec, &dir, options, kinds)
        } else {
            load_urdf_str(&text, spec, options)
        };
    }
    if let Some(m) = shipped::find(spec) {
        return load_shipped(m, options, kinds);
    }
    if path.exists() {
        return Err(LoadError::new(
            spec,
            LoadErrorKind::Io("not a regular file".into()),
        ));
    }
    let looks_like_path = spec.contains('/')
        || spec.contains('\\')
        || [".toml", ".urdf", ".xml"].iter().any(|e| spec.ends_with(e));
    if looks_like_path {
        return Err(LoadError::new(
            spec,
            LoadErrorKind::Io("file not found".into()),
        ));
    }
    Err(LoadError::new(
        spec,
        LoadErrorKind::NotFound {
            spec: spec.to_string(),
            shipped: shipped::shipped_names().join(", "),
        },
    ))
}

/// Loads a bare URDF given as text; `file` names it in errors and in
/// [`Loaded::source`]. `options.tip` is required.
///
/// # Errors
/// See [`load`].
pub fn load_urdf_str(text: &str, file: &str, options: &LoadOptions) -> Result<Loaded, LoadError> {
    let urdf = read_urdf_str(text, file)?;
    if options.tip.is_none() {
        return Err(LoadError::new(
            file,
            LoadErrorKind::Invalid(format!(
                "a bare URDF needs a tip link (--tip); leaf links: {}",
                leaf_links(&urdf.robot).join(", ")
            )),
        ));
    }
    let raw = RawModel::default();
    finish(
        &raw,
        text,
        file,
        urdf,
        options,
        file,
        &ConstraintKinds::builtin(),
    )
}

/// Loads a model TOML given as text; `file` names it in errors, and its
/// `urdf` key is resolved relative to `dir`.
///
/// # Errors
/// See [`load`].
pub fn load_model_str(
    text: &str,
    file: &str,
    dir: &Path,
    options: &LoadOptions,
) -> Result<Loaded, LoadError> {
    load_model_str_with(text, file, dir, options, &ConstraintKinds::builtin())
}

/// [`load_model_str`] with the constraint kinds of `kinds`.
///
/// # Errors
/// See [`load`].
pub fn load_model_str_with(
    text: &str,
    file: &str,
    dir: &Path,
    options: &LoadOptions,
    kinds: &ConstraintKinds,
) -> Result<Loaded, LoadError> {
    let raw = model_file::parse(text, file)?;
    let urdf = urdf_of(&raw, text, file, |name| {
        let p: PathBuf = dir.join(name);
        if !p.is_file() {
            return Err(format!("URDF file '{}' not found", p.display()));
        }
        Ok(UrdfSource::File(p))
    })?;
    finish(&raw, text, file, urdf, options, file, kinds)
}

enum UrdfSource {
    File(PathBuf),
    Text(&'static str, String),
}

fn urdf_of(
    raw: &RawModel,
    text: &str,
    file: &str,
    resolve: impl Fn(&str) -> Result<UrdfSource, String>,
) -> Result<UrdfRobot, LoadError> {
    let Some(u) = raw.urdf() else {
        return Err(LoadError::new(
            file,
            LoadErrorKind::MissingKey {
                key: "urdf".into(),
                context: String::new(),
            },
        ));
    };
    let line = Some(crate::error::line_of(text, u.span().start));
    match resolve(u.get_ref()).map_err(|m| LoadError::at(file, line, LoadErrorKind::Invalid(m)))? {
        UrdfSource::File(p) => read_urdf_file(&p),
        UrdfSource::Text(t, name) => read_urdf_str(t, &name),
    }
}

fn load_shipped(
    m: &'static shipped::ShippedModel,
    options: &LoadOptions,
    kinds: &ConstraintKinds,
) -> Result<Loaded, LoadError> {
    let file = format!("{} (shipped)", m.toml_file);
    let raw = model_file::parse(m.toml, &file)?;
    let urdf = urdf_of(&raw, m.toml, &file, |name| {
        m.urdfs
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(n, t)| UrdfSource::Text(t, format!("{n} (shipped)")))
            .ok_or_else(|| {
                format!(
                    "URDF '{name}' is not embedded with shipped model '{}'",
                    m.name
                )
            })
    })?;
    finish(
        &raw,
        m.toml,
        &file,
        urdf,
        options,
        &format!("{} (shipped)", m.name),
        kinds,
    )
}

fn finish(
    raw: &RawModel,
    text: &str,
    file: &str,
    urdf: UrdfRobot,
    options: &LoadOptions,
    source: &str,
    kinds: &ConstraintKinds,
) -> Result<Loaded, LoadError> {
    let model = Builder {
        text,
        file,
        urdf: &urdf,
        options,
        kinds,
    }
    .build(raw)?;
    let warnings = model.warnings().to_vec();
    Ok(Loaded {
        model,
        // Moved, not cloned: a copy of a 100k-joint robot was a tenth of
        // the load.
        robot: urdf.robot,
        source: source.to_string(),
        warnings,
        experiment: raw.experiment(text, file)?,
    })
}

/// Links that are no joint's parent (candidate tips), in file order.
pub fn leaf_links(robot: &Robot) -> Vec<String> {
    let parents: std::collections::HashSet<&str> =
        robot.joints.iter().map(|j| j.parent.as_str()).collect();
    robot
        .links
        .iter()
        .filter(|l| !parents.contains(l.as_str()))
        .cloned()
        .collect()
}
