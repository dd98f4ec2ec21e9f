//! Line charts for the experiments, written both as SVG and as PNG.
//!
//! Text is rendered with the DejaVu Sans font embedded in the binary
//! (`assets/DejaVuSans.ttf`, Bitstream Vera / DejaVu licence in
//! `assets/LICENSE-DejaVu`), registered with plotters' `ab_glyph` backend as the
//! `sans-serif` family on first use: nothing is needed at run time.
//!
//! Every function takes a path **without** extension and writes `<path>.svg`
//! and `<path>.png` (the extensions are appended, so dots in the file name are
//! kept). Missing parent directories are created. Non-finite points are
//! skipped.

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use thiserror::Error;

use crate::trajectory::Plane;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
const FAMILY: &str = "sans-serif";

/// Size in pixels of the PNG written by [`plot_series`].
pub const SERIES_PNG_SIZE: (u32, u32) = (900, 500);
/// Size in pixels of the PNG written by [`plot_paths`] (plot area about square).
pub const PATHS_PNG_SIZE: (u32, u32) = (720, 700);

/// Line colours, in order of the series (Tableau 10).
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Error writing a plot.
#[derive(Debug, Error)]
pub enum PlotError {
    /// The embedded font could not be registered.
    #[error("plot: cannot load the embedded font")]
    Font,
    /// The output directory could not be created.
    #[error("plot: cannot create directory {path}: {source}")]
    Io {
        /// The directory.
        path: PathBuf,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
    /// Drawing or writing the file failed.
    #[error("plot: cannot write {path}: {message}")]
    Draw {
        /// The output file.
        path: PathBuf,
        /// The plotters error.
        message: String,
    },
}

fn ensure_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED
        .get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok { Ok(()) } else { Err(PlotError::Font) }
}

fn with_ext(base: &Path, ext: &str) -> PathBuf {
    let mut s: OsString = base.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

fn prepare(base: &Path) -> Result<(PathBuf, PathBuf), PlotError> {
    ensure_font()?;
    if let Some(dir) = base.parent()
        && !dir.as_os_str().is_empty()
    {
        std::fs::create_dir_all(dir).map_err(|source| PlotError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
    }
    Ok((with_ext(base, "svg"), with_ext(base, "png")))
}

/// A chart to draw: axis ranges and labelled polylines.
struct Chart<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    x: (f64, f64),
    y: (f64, f64),
    lines: Vec<(&'a str, Vec<(f64, f64)>)>,
    /// Mark the first point of each line with a dot.
    mark_start: bool,
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, c: &Chart<'_>) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(c.title, (FAMILY, 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(75)
        .build_cartesian_2d(c.x.0..c.x.1, c.y.0..c.y.1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(c.x_label)
        .y_desc(c.y_label)
        .label_style((FAMILY, 14))
        .axis_desc_style((FAMILY, 16))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(e)?;
    for (i, (label, pts)) in c.lines.iter().enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        let style = color.stroke_width(2);
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), style))
            .map_err(e)?
            .label(*label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        if c.mark_start
            && let Some(&p) = pts.first()
        {
            chart
                .draw_series(std::iter::once(Circle::new(p, 4, color.filled())))
                .map_err(e)?;
        }
    }
    if c.lines.iter().any(|(l, _)| !l.is_empty()) {
        chart
            .configure_series_labels()
            .label_font((FAMILY, 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(e)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

fn render(base: &Path, png_size: (u32, u32), c: &Chart<'_>) -> Result<(), PlotError> {
    let (svg, png) = prepare(base)?;
    draw(SVGBackend::new(&svg, png_size).into_drawing_area(), c).map_err(|message| {
        PlotError::Draw {
            path: svg.clone(),
            message,
        }
    })?;
    draw(BitMapBackend::new(&png, png_size).into_drawing_area(), c).map_err(|message| {
        PlotError::Draw {
            path: png.clone(),
            message,
        }
    })?;
    Ok(())
}

/// Finite min/max of the values, padded by `pad` of the span (or ±0.5 / ±5 %
/// of the value when the span is zero); `(0, 1)` if there is none.
fn range(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    if span == 0.0 {
        let d = if lo == 0.0 { 0.5 } else { 0.05 * lo.abs() };
        return (lo - d, hi + d);
    }
    (lo - pad * span, hi + pad * span)
}

fn finite(pts: &[(f64, f64)]) -> Vec<(f64, f64)> {
    pts.iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect()
}

/// Plots labelled `(x, y)` series as lines on one chart (legend upper right),
/// writing `<path>.svg` and `<path>.png` ([`SERIES_PNG_SIZE`]). The x range is
/// the data range, the y range the data range padded by 5 %.
///
/// # Errors
/// [`PlotError`] if the font, a directory or a file cannot be written.
///
/// # Examples
/// ```no_run
/// use std::path::Path;
/// use jointly_eval::plot::plot_series;
/// let s: Vec<(f64, f64)> = (0..100).map(|k| (k as f64 * 0.1, (k as f64 * 0.1).sin())).collect();
/// plot_series(Path::new("out/e_theta1"), "Shoulder constraint error", "t [s]", "error [deg]",
///             &[("PG-IK".to_string(), s)])?;
/// # Ok::<(), jointly_eval::plot::PlotError>(())
/// ```
pub fn plot_series(
    path_without_ext: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[(String, Vec<(f64, f64)>)],
) -> Result<(), PlotError> {
    let lines: Vec<(&str, Vec<(f64, f64)>)> = series
        .iter()
        .map(|(l, p)| (l.as_str(), finite(p)))
        .collect();
    let x = range(lines.iter().flat_map(|(_, p)| p.iter().map(|q| q.0)), 0.0);
    let y = range(lines.iter().flat_map(|(_, p)| p.iter().map(|q| q.1)), 0.05);
    let chart = Chart {
        title,
        x_label,
        y_label,
        x,
        y,
        lines,
        mark_start: false,
    };
    render(path_without_ext, SERIES_PNG_SIZE, &chart)
}

/// Plots 3D paths projected on `plane` (horizontal axis = the plane's `u` axis,
/// vertical = `v`, see [`Plane::axes`]), in metres with equal scales on both
/// axes, e.g. the target path and the path reached by each solver. The first
/// point of each path (the start) is marked with a dot. Writes `<path>.svg` and
/// `<path>.png` ([`PATHS_PNG_SIZE`]).
///
/// # Errors
/// [`PlotError`] if the font, a directory or a file cannot be written.
pub fn plot_paths(
    path_without_ext: &Path,
    title: &str,
    plane: Plane,
    paths: &[(String, Vec<[f64; 3]>)],
) -> Result<(), PlotError> {
    let lines: Vec<(&str, Vec<(f64, f64)>)> = paths
        .iter()
        .map(|(l, p)| {
            let pts: Vec<(f64, f64)> = p.iter().map(|&q| plane.project(q)).collect();
            (l.as_str(), finite(&pts))
        })
        .collect();
    let x = range(lines.iter().flat_map(|(_, p)| p.iter().map(|q| q.0)), 0.0);
    let y = range(lines.iter().flat_map(|(_, p)| p.iter().map(|q| q.1)), 0.0);
    // Equal scale: same span on both axes, centred on the data, 10 % margin.
    let half = 0.55 * (x.1 - x.0).max(y.1 - y.0);
    let (cx, cy) = (0.5 * (x.0 + x.1), 0.5 * (y.0 + y.1));
    let (un, vn) = plane.axis_names();
    let x_label = format!("{un} [m]");
    let y_label = format!("{vn} [m]");
    let chart = Chart {
        title,
        x_label: &x_label,
        y_label: &y_label,
        x: (cx - half, cx + half),
        y: (cy - half, cy + half),
        lines,
        mark_start: true,
    };
    render(path_without_ext, PATHS_PNG_SIZE, &chart)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn extension_is_appended() {
        assert_eq!(
            with_ext(Path::new("a/b.c"), "svg"),
            PathBuf::from("a/b.c.svg")
        );
    }

    #[test]
    fn ranges() {
        assert_eq!(range([1.0, 3.0].into_iter(), 0.0), (1.0, 3.0));
        assert_eq!(range([1.0, 3.0, f64::NAN].into_iter(), 0.5), (0.0, 4.0));
        assert_eq!(range(std::iter::empty(), 0.1), (0.0, 1.0));
        assert_eq!(range([0.0].into_iter(), 0.1), (-0.5, 0.5));
        assert_eq!(range([2.0, 2.0].into_iter(), 0.1), (1.9, 2.1));
    }

    #[test]
    fn font_registers() {
        assert!(ensure_font().is_ok());
    }
}
