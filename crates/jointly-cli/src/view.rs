//! `jointly view <model> [--run DIR] [--package-path NAME=DIR]… --out FILE.html`:
//! one self-contained HTML page (three.js inside, no network) showing the
//! chain and, with `--run`, every solver's posture over time. Also the
//! viewers and `index.html` that `compare` and `reproduce --out` write.

use std::path::{Path, PathBuf};

use clap::Args;
use jointly_view::SceneOptions;

use crate::args::ModelArgs;
use crate::report::{self, CliError, Outcome};

/// `jointly view`.
#[derive(Debug, Args)]
pub struct ViewArgs {
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// A run directory written by `jointly track` or `compare`
    /// (`target.csv`, `<solver>.csv`, `metrics.json`).
    #[arg(long, value_name = "DIR")]
    pub run: Option<String>,
    /// Resolve `package://NAME/…` mesh files to `DIR/…` (repeatable).
    #[arg(long = "package-path", value_name = "NAME=DIR", value_parser = parse_package_path)]
    pub package_path: Vec<String>,
    /// The HTML file to write.
    #[arg(long, value_name = "FILE.html")]
    pub out: String,
}

/// `NAME=DIR` with both parts non-empty (checked when the arguments are
/// parsed: a usage error otherwise).
fn parse_package_path(s: &str) -> Result<String, String> {
    match s.split_once('=') {
        Some((name, dir)) if !name.is_empty() && !dir.is_empty() => Ok(s.to_string()),
        _ => Err("expected NAME=DIR".into()),
    }
}

/// The `--package-path` directories; one that does not exist is an error
/// (exit 1, like a missing input file).
fn package_paths(items: &[String]) -> Result<Vec<(String, PathBuf)>, CliError> {
    items
        .iter()
        .map(|s| match s.split_once('=') {
            Some((name, dir)) if !name.is_empty() && !dir.is_empty() => {
                if Path::new(dir).is_dir() {
                    Ok((name.to_string(), PathBuf::from(dir)))
                } else {
                    Err(CliError::new(format!(
                        "--package-path {s}: '{dir}' is not a directory"
                    )))
                }
            }
            _ => Err(CliError::usage(format!(
                "--package-path '{s}': expected NAME=DIR"
            ))),
        })
        .collect()
}

/// Runs `jointly view`. Nothing is written unless the whole page was built;
/// the page is written atomically (a temporary file renamed over `--out`,
/// which replaces a symlink there instead of following it).
pub fn run(args: &ViewArgs) -> Result<Outcome, CliError> {
    let options = SceneOptions {
        package_paths: package_paths(&args.package_path)?,
    };
    let loaded = args.model.load()?;
    let page = jointly_view::build_page(
        &args.model.model,
        &loaded.model,
        &loaded.robot,
        args.run.as_deref().map(Path::new),
        &options,
    )
    .map_err(|e| CliError::new(e.to_string()))?;
    report::warn_all(&page.warnings);
    let out = Path::new(&args.out);
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .ok_or_else(|| CliError::usage(format!("--out '{}' is not a file name", args.out)))?;
    let dir = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(CliError::new(format!(
            "cannot write {}: the directory {} does not exist",
            args.out,
            dir.display()
        )));
    }
    jointly::eval::files::OutDir::create(dir)?.write(&name, page.html.as_bytes())?;
    report::print(&format!(
        "{}: {} links, {} sample{}, {:.0} KiB\n",
        args.out,
        page.links,
        page.samples,
        if page.samples == 1 { "" } else { "s" },
        page.html.len() as f64 / 1024.0
    ))?;
    Ok(Outcome::Done)
}

/// A model by name (shipped or a path) without overrides.
pub fn named(model: &str) -> ModelArgs {
    ModelArgs {
        model: model.to_string(),
        base: None,
        tip: None,
        mimic: None,
        task: None,
    }
}

/// Writes `view.html` in every run directory under `out` and `out/index.html`
/// (what `compare` and `reproduce --out` call after writing their CSVs).
pub fn write_viewers(model: &ModelArgs, out: &Path) -> Result<(), CliError> {
    let loaded = model.load()?;
    let root = jointly::eval::files::OutDir::create(out)?;
    // Each file replaced atomically inside `out`, symlinks never followed
    // (a symlinked sub-directory is refused).
    let mut write = |rel: &str, bytes: &[u8]| -> Result<(), String> {
        let mut dir = root.clone();
        let mut parts: Vec<&str> = rel.split('/').collect();
        let name = parts.pop().unwrap_or(rel);
        for p in parts {
            dir = dir.subdir(p).map_err(|e| e.to_string())?;
        }
        dir.write(name, bytes).map_err(|e| e.to_string())
    };
    let warnings = jointly_view::write_viewers(
        out,
        &model.model,
        &loaded.model,
        &loaded.robot,
        &SceneOptions::default(),
        &mut write,
    )
    .map_err(|e| CliError::new(e.to_string()))?;
    report::warn_all(&warnings);
    Ok(())
}
