//! # jointly-view
//!
//! A 3-D viewer of jointly models and tracked trajectories as ONE
//! self-contained HTML file: no server, no network, works from `file://`.
//!
//! * [`scene`]: the model (chain, URDF joints, visuals, STL meshes) as plain
//!   data; the only module that reads jointly's model API.
//! * [`run`]: a run directory (`jointly track`/`compare` output) read,
//!   checked against the model, and evaluated (constraint and task errors
//!   per sample, in Rust).
//! * [`html`]: the page (data, three.js and `assets/viewer.js` inlined). The
//!   page sends joint values, not frames, and does the forward kinematics in
//!   JavaScript from the URDF joints; it exposes `window.jointlyViewer`
//!   (`ready`, `links`, `samples`, `joints`, `seek(k)`, `linkFrames()`,
//!   `tip()`) for tests.
//! * [`index`]: `index.html` linking the viewers and plots of a
//!   `compare`/`reproduce` output directory.
//! * [`visual`], [`stl`]: lenient URDF visuals and STL meshes.
#![forbid(unsafe_code)]

pub mod error;
pub mod html;
pub mod index;
pub mod run;
pub mod scene;
pub mod stl;
pub mod visual;

use std::path::{Path, PathBuf};

pub use error::ViewError;
pub use scene::{Scene, SceneOptions};

use jointly_core::{Model, Robot};

/// A built page and what was found while building it.
#[derive(Debug, Clone)]
pub struct Page {
    /// The HTML text.
    pub html: String,
    /// Problems that did not stop the page (skipped visuals, unresolved
    /// meshes), one line each.
    pub warnings: Vec<String>,
    /// Number of link bodies the page draws (the chain's links).
    pub links: usize,
    /// Number of time samples (1 without a run: the home posture).
    pub samples: usize,
    /// The model's name.
    pub model_name: String,
}

/// Builds the page of a model loaded from `spec` (a model TOML, a URDF or a
/// shipped name, as given to `jointly_urdf::load`, which produced `model`
/// and `robot`), with the run in `run_dir` when given.
///
/// # Errors
/// A run directory that cannot be read or does not match the model
/// ([`ViewError`] names the file and the column). Missing visuals and
/// meshes are warnings, not errors.
pub fn build_page(
    spec: &str,
    model: &Model,
    robot: &Robot,
    run_dir: Option<&Path>,
    options: &SceneOptions,
) -> Result<Page, ViewError> {
    build_labelled_page(spec, model, robot, run_dir, None, options)
}

/// [`build_page`], with the run shown as `label` (default: the run
/// directory's name).
///
/// # Errors
/// See [`build_page`].
pub fn build_labelled_page(
    spec: &str,
    model: &Model,
    robot: &Robot,
    run_dir: Option<&Path>,
    label: Option<&str>,
    options: &SceneOptions,
) -> Result<Page, ViewError> {
    let mut warnings = Vec::new();
    let urdf = match scene::urdf_text(spec) {
        Ok(u) => Some(u),
        Err(e) => {
            warnings.push(format!("no visuals: {e}; links are drawn as capsules"));
            None
        }
    };
    let scene = Scene::new(model, robot, urdf.as_ref(), options, &mut warnings)?;
    let run = match run_dir {
        Some(dir) => {
            let mut eval = scene::Evaluator::new(model);
            let mut run = run::read_run(dir, &scene, &mut eval, &mut warnings)?;
            if let Some(l) = label {
                run.label = l.to_string();
            }
            Some(run)
        }
        None => None,
    };
    Ok(Page {
        html: html::page(&scene, run.as_ref()),
        warnings,
        links: scene.links.len(),
        samples: run.as_ref().map_or(1, run::Run::samples),
        model_name: scene.name,
    })
}

/// How [`write_viewers`] writes a file: `(path relative to out, bytes)`,
/// an error message naming what went wrong.
pub type WriteFile<'a> = dyn FnMut(&str, &[u8]) -> Result<(), String> + 'a;

/// Writes `view.html` into every run directory under `out` (a directory
/// holding `target.csv`, at most two levels down, as `compare` and
/// `reproduce --out` write them) and `out/index.html` linking each viewer
/// and the plots beside it. Returns the warnings (once per distinct text).
///
/// Every file goes through `write(relative path, bytes)` (a path relative
/// to `out`, `/`-separated): the caller decides how files are written —
/// the CLI replaces each atomically and never follows a symlink
/// (`jointly_eval::files::OutDir`).
///
/// # Errors
/// A run directory that does not match the model, or a file that cannot
/// be written (the writer's message, naming the file).
pub fn write_viewers(
    out: &Path,
    spec: &str,
    model: &Model,
    robot: &Robot,
    options: &SceneOptions,
    write: &mut WriteFile<'_>,
) -> Result<Vec<String>, ViewError> {
    let io = |path: &Path, e: std::io::Error| ViewError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let runs = index::find_runs(out).map_err(|e| io(out, e))?;
    let mut warnings: Vec<String> = Vec::new();
    let mut entries = Vec::new();
    let mut name = String::new();
    for rel in &runs {
        let dir: PathBuf = out.join(rel);
        let entry = index::Entry::from_dir(out, rel).map_err(|e| io(&dir, e))?;
        let label = (!entry.path.is_empty()).then_some(entry.path.as_str());
        let page = build_labelled_page(spec, model, robot, Some(&dir), label, options)?;
        let file = if rel.as_os_str().is_empty() {
            "view.html".to_string()
        } else {
            format!("{}/view.html", rel.display())
        };
        write(&file, page.html.as_bytes()).map_err(|message| ViewError::Io {
            path: out.join(&file).display().to_string(),
            message,
        })?;
        name = page.model_name;
        for w in page.warnings {
            if !warnings.contains(&w) {
                warnings.push(w);
            }
        }
        entries.push(entry);
    }
    let title = if name.is_empty() {
        "jointly runs".to_string()
    } else {
        format!("jointly — {name}")
    };
    let top: Vec<String> = ["table.md", "metrics.json"]
        .iter()
        .filter(|f| out.join(f).is_file())
        .map(|f| (*f).to_string())
        .collect();
    write(
        "index.html",
        index::index_html(&title, &top, &entries).as_bytes(),
    )
    .map_err(|message| ViewError::Io {
        path: out.join("index.html").display().to_string(),
        message,
    })?;
    Ok(warnings)
}
