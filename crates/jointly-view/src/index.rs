//! `index.html` of a `compare`/`reproduce` output directory: one row per
//! run with links to its viewer, plots and CSVs. Plain HTML, no script.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One run directory of the index.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Entry {
    /// The run's path relative to the index, `/`-separated (`circle-constant/frontal`).
    pub path: String,
    /// Plot files (SVG, PNG) beside the run, relative to the index.
    pub plots: Vec<String>,
    /// CSV files of the run, relative to the index.
    pub csvs: Vec<String>,
}

fn slash(p: &Path) -> String {
    p.components()
        .map(|c| c.as_os_str().to_string_lossy().to_string())
        .collect::<Vec<_>>()
        .join("/")
}

impl Entry {
    /// The entry of run directory `out/rel`.
    ///
    /// # Errors
    /// The directory cannot be listed.
    pub fn from_dir(out: &Path, rel: &Path) -> std::io::Result<Self> {
        let mut names: Vec<String> = std::fs::read_dir(out.join(rel))?
            .filter_map(Result::ok)
            .map(|e| e.file_name().to_string_lossy().to_string())
            .collect();
        names.sort();
        let path = slash(rel);
        let join = |n: &String| {
            if path.is_empty() {
                n.clone()
            } else {
                format!("{path}/{n}")
            }
        };
        let with = |ext: &[&str]| -> Vec<String> {
            names
                .iter()
                .filter(|n| ext.iter().any(|e| n.ends_with(e)))
                .map(join)
                .collect()
        };
        // A plot written both as SVG and PNG is linked once, as SVG.
        let plots = with(&[".svg", ".png"])
            .into_iter()
            .filter(|p| {
                !(p.ends_with(".png") && names.contains(&format!("{}.svg", stem(file_label(p)))))
            })
            .collect();
        Ok(Self {
            plots,
            csvs: with(&[".csv"]),
            path,
        })
    }
}

/// Run directories under `out` (holding `target.csv`): `out` itself, its
/// subdirectories and theirs (two levels), sorted, relative to `out`.
///
/// # Errors
/// `out` cannot be listed.
pub fn find_runs(out: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut found = Vec::new();
    if out.join("target.csv").is_file() {
        found.push(PathBuf::new());
    }
    let subdirs = |d: &Path| -> std::io::Result<Vec<PathBuf>> {
        let mut v: Vec<PathBuf> = std::fs::read_dir(d)?
            .filter_map(Result::ok)
            .filter(|e| e.file_type().is_ok_and(|t| t.is_dir()))
            .map(|e| PathBuf::from(e.file_name()))
            .collect();
        v.sort();
        Ok(v)
    };
    for a in subdirs(out)? {
        if out.join(&a).join("target.csv").is_file() {
            found.push(a.clone());
        }
        for b in subdirs(&out.join(&a))? {
            let rel = a.join(&b);
            if out.join(&rel).join("target.csv").is_file() {
                found.push(rel);
            }
        }
    }
    Ok(found)
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn file_label(href: &str) -> &str {
    href.rsplit('/').next().unwrap_or(href)
}

fn stem(file: &str) -> &str {
    file.rsplit_once('.').map_or(file, |(s, _)| s)
}

/// The index page: `top` are files beside it to link first (`table.md`,
/// `metrics.json`), then one row per run.
///
/// # Examples
/// ```
/// use jointly_view::index::{index_html, Entry};
/// let e = Entry { path: "circle/frontal".into(), plots: vec!["circle/frontal/path.svg".into()], csvs: vec![] };
/// let html = index_html("runs", &["table.md".into()], &[e]);
/// assert!(html.contains("href=\"circle/frontal/view.html\""));
/// assert!(html.contains("href=\"circle/frontal/path.svg\">path</a>"));
/// assert!(html.contains("href=\"table.md\""));
/// ```
pub fn index_html(title: &str, top: &[String], entries: &[Entry]) -> String {
    let mut s = String::new();
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{t}</title>\n\
         <style>\nbody{{font:14px/1.45 system-ui,sans-serif;margin:2em auto;max-width:70em;padding:0 1em;color:#1d2733}}\n\
         table{{border-collapse:collapse;width:100%}}th,td{{text-align:left;padding:.35em .6em;border-bottom:1px solid #dde3ea;vertical-align:top}}\n\
         a{{color:#1f5fa8}}.view{{font-weight:600}}small{{color:#5b6b7c}}\n</style>\n</head>\n<body>\n\
         <h1>{t}</h1>\n<p>Each viewer is one self-contained HTML file (three.js inside, no network): \
         the robot's posture over time for every solver, the target path, tip traces and the \
         constraint and task errors against time.</p>\n\
         {extra}<table>\n<tr><th>run</th><th>viewer</th><th>plots</th><th>data</th></tr>\n",
        t = esc(title),
        extra = if top.is_empty() {
            String::new()
        } else {
            let links: Vec<String> = top
                .iter()
                .map(|f| format!("<a href=\"{0}\">{0}</a>", esc(f)))
                .collect();
            format!("<p>Summary: {}</p>\n", links.join(" · "))
        }
    );
    for e in entries {
        let viewer = if e.path.is_empty() {
            "view.html".to_string()
        } else {
            format!("{}/view.html", e.path)
        };
        let links = |v: &[String]| {
            v.iter()
                .map(|h| format!("<a href=\"{}\">{}</a>", esc(h), esc(stem(file_label(h)))))
                .collect::<Vec<_>>()
                .join(" · ")
        };
        let _ = writeln!(
            s,
            "<tr><td>{}</td><td><a class=\"view\" href=\"{}\">3-D viewer</a></td><td><small>{}</small></td><td><small>{}</small></td></tr>",
            esc(if e.path.is_empty() { "." } else { &e.path }),
            esc(&viewer),
            links(&e.plots),
            links(&e.csvs)
        );
    }
    s.push_str("</table>\n</body>\n</html>\n");
    s
}
