//! Charts of the experiments, written both as SVG and as PNG.
//!
//! Made to be read, not just looked at:
//! * every series has its own colour, dash pattern and marker, so solvers
//!   that overlap stay distinguishable (and in grey print);
//! * the legend sits in a panel right of the data, never over it;
//! * errors use a log scale (the solvers span 1e-12° to 10°), with the
//!   floor below which values are drawn written in the axis label;
//! * iterations per point are steps on integer ticks, one panel per solver,
//!   with the points that did not converge marked;
//! * a path chart draws the target last, on top of the solvers' paths.
//!
//! Text is rendered with the DejaVu Sans font embedded in the binary
//! (`assets/DejaVuSans.ttf`, Bitstream Vera / DejaVu licence in
//! `assets/LICENSE-DejaVu`), registered with plotters' `ab_glyph` backend as the
//! `sans-serif` family on first use: nothing is needed at run time.
//!
//! Every function takes a path **without** extension and writes `<path>.svg`
//! and `<path>.png` (the extensions are appended, so dots in the file name are
//! kept), atomically through [`crate::files::OutDir`] (no symlink followed, no
//! partial file). Missing parent directories are created. Non-finite points
//! are skipped.

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, Ranged, ValueFormatter};
use plotters::prelude::*;
use plotters::style::FontStyle;
use thiserror::Error;

use crate::files::{FileError, OutDir};
use crate::trajectory::Plane;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
const FAMILY: &str = "sans-serif";

/// Size in pixels of the PNG written by [`plot_series`] and [`plot_log_series`].
pub const SERIES_PNG_SIZE: (u32, u32) = (1000, 500);
/// Size in pixels of the PNG written by [`plot_paths`] (plot area about square).
pub const PATHS_PNG_SIZE: (u32, u32) = (900, 700);
/// Width in pixels of the legend panel right of the data.
pub const LEGEND_WIDTH: u32 = 190;
/// Height in pixels of one solver's panel in [`plot_iterations`].
pub const ITERATIONS_PANEL_HEIGHT: u32 = 130;

/// Line colours, in order of the series (Tableau 10 without red and orange,
/// which the paths keep for the target and for failures).
const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];
/// Colour of the failure marks.
const FAILED: RGBColor = RGBColor(214, 39, 40);

/// Dash patterns `(dash, gap)` in pixels; `(0, 0)` is a solid line.
const DASHES: [(u32, u32); 5] = [(0, 0), (12, 6), (3, 4), (7, 4), (20, 5)];

/// Marker shapes, cycled through by the series.
#[derive(Debug, Clone, Copy)]
enum Marker {
    Circle,
    Square,
    TriangleUp,
    Diamond,
    TriangleDown,
    Plus,
    Cross,
}

const MARKERS: [Marker; 7] = [
    Marker::Circle,
    Marker::Square,
    Marker::TriangleUp,
    Marker::Diamond,
    Marker::TriangleDown,
    Marker::Plus,
    Marker::Cross,
];

impl Marker {
    /// The marker's outline as a polygon around (0, 0), in pixels.
    fn polygon(self, r: i32) -> Vec<(i32, i32)> {
        let h = r / 3 + 1;
        match self {
            Self::Circle => (0..10)
                .map(|k| {
                    let a = std::f64::consts::TAU * f64::from(k) / 10.0;
                    (
                        (f64::from(r) * a.cos()).round() as i32,
                        (f64::from(r) * a.sin()).round() as i32,
                    )
                })
                .collect(),
            Self::Square => vec![(-r, -r), (r, -r), (r, r), (-r, r)],
            Self::TriangleUp => vec![(0, -r - 1), (r + 1, r), (-r - 1, r)],
            Self::TriangleDown => vec![(0, r + 1), (r + 1, -r), (-r - 1, -r)],
            Self::Diamond => vec![(0, -r - 1), (r + 1, 0), (0, r + 1), (-r - 1, 0)],
            Self::Plus => vec![
                (-h, -r - 1),
                (h, -r - 1),
                (h, -h),
                (r + 1, -h),
                (r + 1, h),
                (h, h),
                (h, r + 1),
                (-h, r + 1),
                (-h, h),
                (-r - 1, h),
                (-r - 1, -h),
                (-h, -h),
            ],
            Self::Cross => {
                // The plus turned by 45°.
                let s = std::f64::consts::FRAC_1_SQRT_2;
                Self::Plus
                    .polygon(r)
                    .into_iter()
                    .map(|(x, y)| {
                        let (x, y) = (f64::from(x), f64::from(y));
                        (((x - y) * s).round() as i32, ((x + y) * s).round() as i32)
                    })
                    .collect()
            }
        }
    }
}

/// How one series is drawn.
#[derive(Debug, Clone, Copy)]
struct Look {
    color: RGBColor,
    dash: (u32, u32),
    marker: Marker,
    width: u32,
}

impl Look {
    /// The look of series `i` (colour, dash and marker all change with `i`).
    fn nth(i: usize) -> Self {
        Self {
            color: PALETTE[i % PALETTE.len()],
            dash: DASHES[i % DASHES.len()],
            marker: MARKERS[i % MARKERS.len()],
            width: 2,
        }
    }

    /// The target of a path chart: black, thin, solid, no marker drawn on
    /// the path (its start is marked like the others).
    fn target() -> Self {
        Self {
            color: RGBColor(0, 0, 0),
            dash: (0, 0),
            marker: Marker::Circle,
            width: 1,
        }
    }
}

/// Error writing a plot.
#[derive(Debug, Error)]
pub enum PlotError {
    /// The embedded font could not be registered.
    #[error("plot: cannot load the embedded font")]
    Font,
    /// The output directory or file could not be written.
    #[error("plot: {0}")]
    File(#[from] FileError),
    /// Drawing failed.
    #[error("plot: cannot draw {path}: {message}")]
    Draw {
        /// The output file.
        path: String,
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

/// Writes `<base>.svg` and `<base>.png` drawn by `draw`.
fn render(
    base: &Path,
    size: (u32, u32),
    draw: &dyn Fn(Canvas<'_>) -> Result<(), String>,
) -> Result<(), PlotError> {
    ensure_font()?;
    let parent = match base.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let stem = base
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let dir = OutDir::create(parent)?;
    let svg_name = format!("{stem}.svg");
    let mut svg = String::new();
    {
        let area = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        draw(Canvas::Svg(area)).map_err(|message| PlotError::Draw {
            path: parent.join(&svg_name).display().to_string(),
            message,
        })?;
    }
    dir.write(&svg_name, svg.as_bytes())?;
    let png_name = format!("{stem}.png");
    dir.write_with(&png_name, |tmp| {
        let area = BitMapBackend::new(tmp, size).into_drawing_area();
        draw(Canvas::Png(area))
    })?;
    Ok(())
}

/// The two backends a chart is drawn on.
enum Canvas<'a> {
    Svg(DrawingArea<SVGBackend<'a>, Shift>),
    Png(DrawingArea<BitMapBackend<'a>, Shift>),
}

/// Calls `$body` with `$area` bound to the canvas's drawing area.
macro_rules! on_canvas {
    ($canvas:expr, $area:ident => $body:expr) => {
        match $canvas {
            Canvas::Svg($area) => $body,
            Canvas::Png($area) => $body,
        }
    };
}

fn e<E: std::fmt::Display>(err: E) -> String {
    err.to_string()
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

/// Indices of about `count` evenly spread points of a series of `n`, shifted
/// by `phase` (0…1) so that the markers of different series do not sit on
/// top of each other.
fn marker_indices(n: usize, count: usize, phase: f64) -> impl Iterator<Item = usize> {
    let step = (n / count.max(1)).max(1);
    let offset = ((phase * step as f64) as usize).min(step - 1);
    (offset..n).step_by(step)
}

/// A chart title plus the legend panel right of it: returns the data area.
fn frame<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    legend: &[(&str, Look)],
) -> Result<DrawingArea<DB, Shift>, String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(e)?;
    let root = root.titled(title, (FAMILY, 20)).map_err(e)?;
    let (w, _) = root.dim_in_pixel();
    let (data, panel) = root.split_horizontally(w.saturating_sub(LEGEND_WIDTH));
    draw_legend(&panel, legend)?;
    Ok(data)
}

/// The legend: one row per series with its line, dash and marker.
fn draw_legend<DB: DrawingBackend>(
    panel: &DrawingArea<DB, Shift>,
    entries: &[(&str, Look)],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let x0 = 8;
    let mut y = 40;
    for (label, look) in entries {
        let style = look.color.stroke_width(look.width);
        let (dash, gap) = look.dash;
        if dash == 0 {
            panel
                .draw(&PathElement::new(vec![(x0, y), (x0 + 40, y)], style))
                .map_err(e)?;
        } else {
            let mut x = x0;
            while x < x0 + 40 {
                let end = (x + dash as i32).min(x0 + 40);
                panel
                    .draw(&PathElement::new(vec![(x, y), (end, y)], style))
                    .map_err(e)?;
                x = end + gap as i32;
            }
        }
        panel
            .draw(&Polygon::new(
                look.marker
                    .polygon(4)
                    .into_iter()
                    .map(|(dx, dy)| (x0 + 20 + dx, y + dy))
                    .collect::<Vec<_>>(),
                look.color.filled(),
            ))
            .map_err(e)?;
        let short: String = label.chars().take(22).collect();
        panel
            .draw(&Text::new(short, (x0 + 50, y - 8), (FAMILY, 14)))
            .map_err(e)?;
        y += 26;
    }
    Ok(())
}

/// Draws the lines (with their dashes and markers) on a chart.
fn draw_lines<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    lines: &[(&str, Vec<(f64, f64)>)],
    looks: &[Look],
) -> Result<(), String>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let count = lines.len().max(1);
    for (i, ((_, pts), look)) in lines.iter().zip(looks).enumerate() {
        let style = look.color.stroke_width(look.width);
        if look.dash.0 == 0 {
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), style))
                .map_err(e)?;
        } else {
            chart
                .draw_series(DashedLineSeries::new(
                    pts.iter().copied(),
                    look.dash.0,
                    look.dash.1,
                    style,
                ))
                .map_err(e)?;
        }
        let shape = look.marker.polygon(4);
        let color = look.color;
        chart
            .draw_series(
                marker_indices(pts.len(), 12, i as f64 / count as f64).map(|k| {
                    EmptyElement::at(pts[k]) + Polygon::new(shape.clone(), color.filled())
                }),
            )
            .map_err(e)?;
    }
    Ok(())
}

/// Draws a chart of lines with linear or log y.
#[allow(clippy::too_many_arguments)]
fn line_chart<DB, Y>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    x: (f64, f64),
    y: Y,
    y_format: &dyn Fn(&f64) -> String,
    lines: &[(&str, Vec<(f64, f64)>)],
) -> Result<(), String>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
    Y: AsRangedCoord<Value = f64>,
    Y::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let looks: Vec<Look> = (0..lines.len()).map(Look::nth).collect();
    let legend: Vec<(&str, Look)> = lines
        .iter()
        .map(|(l, _)| *l)
        .zip(looks.iter().copied())
        .collect();
    let data = frame(root, title, &legend)?;
    let mut chart = ChartBuilder::on(&data)
        .margin(10)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(x.0..x.1, y)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .y_label_formatter(y_format)
        .label_style((FAMILY, 14))
        .axis_desc_style((FAMILY, 15))
        .light_line_style(RGBColor(238, 238, 238))
        .max_light_lines(4)
        .draw()
        .map_err(e)?;
    draw_lines(&mut chart, lines, &looks)?;
    root.present().map_err(e)?;
    Ok(())
}

/// Plots labelled `(x, y)` series as lines on one chart with a linear y
/// axis (legend right of the data), writing `<path>.svg` and `<path>.png`
/// ([`SERIES_PNG_SIZE`]). The x range is the data range, the y range the
/// data range padded by 5 %.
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
    let fmt = |v: &f64| compact_tick(*v);
    render(
        path_without_ext,
        SERIES_PNG_SIZE,
        &|canvas| on_canvas!(canvas, area => line_chart(&area, title, x_label, y_label, x, y.0..y.1, &fmt, &lines)),
    )
}

/// The floor of a log chart: `floor`, or a decade below the smallest
/// positive value when that is lower (never below 1e-20). Zeros and values
/// under it are drawn at it, so `floor` should be the resolution of the
/// quantity (an exact result then sits at the bottom, not at some error
/// level).
fn log_floor(values: impl Iterator<Item = f64>, floor: f64) -> f64 {
    let min = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold(f64::INFINITY, f64::min);
    let below = if min.is_finite() {
        10f64.powf(min.log10().floor())
    } else {
        floor
    };
    below.min(floor).max(1e-20)
}

/// Plots labelled `(x, y)` series of magnitudes (errors) on a log10 y axis:
/// `|y|` is drawn, and values below the chart's floor (`floor`, the
/// quantity's resolution, or a decade under the smallest positive value
/// when that is lower) are drawn at the floor, which the y label states. Legend right of the data; writes `<path>.svg` and
/// `<path>.png` ([`SERIES_PNG_SIZE`]).
///
/// # Errors
/// [`PlotError`] if the font, a directory or a file cannot be written.
pub fn plot_log_series(
    path_without_ext: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[(String, Vec<(f64, f64)>)],
    floor: f64,
) -> Result<(), PlotError> {
    let floor = if floor.is_finite() && floor > 0.0 {
        floor
    } else {
        1e-16
    };
    let raw: Vec<(&str, Vec<(f64, f64)>)> = series
        .iter()
        .map(|(l, p)| {
            let abs: Vec<(f64, f64)> = p.iter().map(|&(x, y)| (x, y.abs())).collect();
            (l.as_str(), finite(&abs))
        })
        .collect();
    let lo = log_floor(raw.iter().flat_map(|(_, p)| p.iter().map(|q| q.1)), floor);
    let lines: Vec<(&str, Vec<(f64, f64)>)> = raw
        .into_iter()
        .map(|(l, p)| (l, p.into_iter().map(|(x, y)| (x, y.max(lo))).collect()))
        .collect();
    let x = range(lines.iter().flat_map(|(_, p)| p.iter().map(|q| q.0)), 0.0);
    let hi = lines
        .iter()
        .flat_map(|(_, p)| p.iter().map(|q| q.1))
        .fold(lo, f64::max);
    let hi = 10f64.powf(hi.log10().ceil()).max(lo * 10.0);
    let label = format!("{y_label} (log scale; below {} drawn at it)", sci(lo));
    let fmt = |v: &f64| sci(*v);
    render(
        path_without_ext,
        SERIES_PNG_SIZE,
        &|canvas| on_canvas!(canvas, area => line_chart(&area, title, x_label, &label, x, (lo..hi).log_scale(), &fmt, &lines)),
    )
}

/// `1e-9`, `3e2`: a power-of-ten tick label.
fn sci(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let s = format!("{v:.0e}");
    match s.strip_suffix("e0") {
        Some(m) => m.to_string(),
        None => s,
    }
}

/// A linear tick label with at most 4 significant digits.
fn compact_tick(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if v.abs() < 1e-3 || v.abs() >= 1e5 {
        return format!("{v:.1e}");
    }
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.to_string() }
}

/// Plots 3D paths projected on `plane` (horizontal axis = the plane's `u` axis,
/// vertical = `v`, see [`Plane::axes`]), in metres with equal scales on both
/// axes, each path in its own colour, dash and marker, the first point of
/// each (the start) marked. Writes `<path>.svg` and `<path>.png`
/// ([`PATHS_PNG_SIZE`]). [`plot_tracking`] draws a target on top.
///
/// # Errors
/// [`PlotError`] if the font, a directory or a file cannot be written.
pub fn plot_paths(
    path_without_ext: &Path,
    title: &str,
    plane: Plane,
    paths: &[(String, Vec<[f64; 3]>)],
) -> Result<(), PlotError> {
    plot_tracking(path_without_ext, title, plane, None, paths)
}

/// [`plot_paths`] of the solvers' reached paths with the `target` (when
/// given) drawn last, on top, as a thin black line.
///
/// # Errors
/// [`PlotError`] if the font, a directory or a file cannot be written.
pub fn plot_tracking(
    path_without_ext: &Path,
    title: &str,
    plane: Plane,
    target: Option<&[[f64; 3]]>,
    paths: &[(String, Vec<[f64; 3]>)],
) -> Result<(), PlotError> {
    let project = |p: &[[f64; 3]]| -> Vec<(f64, f64)> {
        let pts: Vec<(f64, f64)> = p.iter().map(|&q| plane.project(q)).collect();
        finite(&pts)
    };
    let lines: Vec<(&str, Vec<(f64, f64)>)> = paths
        .iter()
        .map(|(l, p)| (l.as_str(), project(p)))
        .collect();
    let target: Option<Vec<(f64, f64)>> = target.map(project);
    let all = || {
        lines
            .iter()
            .flat_map(|(_, p)| p.iter())
            .chain(target.iter().flatten())
    };
    let x = range(all().map(|q| q.0), 0.0);
    let y = range(all().map(|q| q.1), 0.0);
    // Equal scale: same span on both axes, centred on the data, 10 % margin.
    let half = 0.55 * (x.1 - x.0).max(y.1 - y.0);
    let (cx, cy) = (0.5 * (x.0 + x.1), 0.5 * (y.0 + y.1));
    let (un, vn) = plane.axis_names();
    let x_label = format!("{un} [m]");
    let y_label = format!("{vn} [m]");
    render(path_without_ext, PATHS_PNG_SIZE, &|canvas| {
        on_canvas!(canvas, area => paths_chart(
            &area, title, &x_label, &y_label,
            (cx - half, cx + half), (cy - half, cy + half), &lines, target.as_deref(),
        ))
    })
}

#[allow(clippy::too_many_arguments)]
fn paths_chart<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    x: (f64, f64),
    y: (f64, f64),
    lines: &[(&str, Vec<(f64, f64)>)],
    target: Option<&[(f64, f64)]>,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let looks: Vec<Look> = (0..lines.len()).map(Look::nth).collect();
    let mut legend: Vec<(&str, Look)> = lines
        .iter()
        .map(|(l, _)| *l)
        .zip(looks.iter().copied())
        .collect();
    if target.is_some() {
        legend.push(("target", Look::target()));
    }
    let data = frame(root, title, &legend)?;
    let mut chart = ChartBuilder::on(&data)
        .margin(10)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(e)?;
    let fmt = |v: &f64| compact_tick(*v);
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_label_formatter(&fmt)
        .y_label_formatter(&fmt)
        .label_style((FAMILY, 14))
        .axis_desc_style((FAMILY, 15))
        .light_line_style(RGBColor(238, 238, 238))
        .max_light_lines(4)
        .draw()
        .map_err(e)?;
    draw_lines(&mut chart, lines, &looks)?;
    if let Some(t) = target {
        let look = Look::target();
        chart
            .draw_series(LineSeries::new(
                t.iter().copied(),
                look.color.stroke_width(look.width),
            ))
            .map_err(e)?;
        if let Some(&p) = t.first() {
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at(p) + Polygon::new(look.marker.polygon(5), look.color.filled()),
                ))
                .map_err(e)?;
        }
    }
    root.present().map_err(e)?;
    Ok(())
}

/// One solver's panel of [`plot_iterations`]: its label, then per point the
/// time (s), the iterations and whether the solve converged.
pub type IterationPanel = (String, Vec<(f64, usize, bool)>);

/// Plots the iterations per point of each solver as steps on integer ticks,
/// one panel per solver stacked over a shared time axis, with the points
/// whose solve did not converge marked by red crosses (and counted in the
/// panel's title). Writes `<path>.svg` and `<path>.png`
/// (width [`SERIES_PNG_SIZE`]`.0`, [`ITERATIONS_PANEL_HEIGHT`] per panel).
///
/// # Errors
/// [`PlotError`] if the font, a directory or a file cannot be written.
pub fn plot_iterations(
    path_without_ext: &Path,
    title: &str,
    panels: &[IterationPanel],
) -> Result<(), PlotError> {
    let x = range(panels.iter().flat_map(|(_, p)| p.iter().map(|q| q.0)), 0.0);
    let height = 40 + ITERATIONS_PANEL_HEIGHT * panels.len().max(1) as u32 + 30;
    render(
        path_without_ext,
        (SERIES_PNG_SIZE.0, height),
        &|canvas| on_canvas!(canvas, area => iterations_chart(&area, title, x, panels)),
    )
}

fn iterations_chart<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x: (f64, f64),
    panels: &[IterationPanel],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(e)?;
    let root = root.titled(title, (FAMILY, 20)).map_err(e)?;
    let (_, h) = root.dim_in_pixel();
    let n = panels.len().max(1);
    let fmt_t = |v: &f64| compact_tick(*v);
    // Equal panels, the last one taller by its time axis.
    let axis = 30u32;
    let each = (h.saturating_sub(axis) / n as u32).max(1);
    let mut rest = root.clone();
    for (k, (label, pts)) in panels.iter().enumerate() {
        let last = k + 1 == panels.len();
        let area = if last {
            rest.clone()
        } else {
            let (a, b) = rest.split_vertically(each);
            rest = b;
            a
        };
        let look = Look::nth(k);
        let max = pts.iter().map(|p| p.1).max().unwrap_or(0);
        let top = i32::try_from(max).unwrap_or(i32::MAX - 1).saturating_add(1);
        let failed = pts.iter().filter(|p| !p.2).count();
        let most = if max == 1 {
            "at most 1 iteration".to_string()
        } else {
            format!("at most {max} iterations")
        };
        let caption = if failed == 0 {
            format!(
                "{label}: {most} per point, all {} points converged",
                pts.len()
            )
        } else {
            format!(
                "{label}: {most} per point, {failed} of {} points not converged (red ×)",
                pts.len()
            )
        };
        let mut chart = ChartBuilder::on(&area)
            .margin_left(10)
            .margin_right(40)
            .margin_top(2)
            .caption(caption, (FAMILY, 14))
            .x_label_area_size(if last { axis + 20 } else { 18 })
            .y_label_area_size(60)
            .build_cartesian_2d(x.0..x.1, 0..top)
            .map_err(e)?;
        let ticks = usize::try_from(top).unwrap_or(1).min(4) + 1;
        let mut mesh = chart.configure_mesh();
        mesh.y_desc("iterations")
            .y_labels(ticks)
            .x_labels(11)
            .x_label_formatter(&fmt_t)
            .label_style((FAMILY, 12))
            .axis_desc_style((FAMILY, 13))
            .light_line_style(RGBColor(238, 238, 238))
            .max_light_lines(4);
        if last {
            mesh.x_desc("t [s]");
        }
        mesh.draw().map_err(e)?;
        // Steps: each point's count held until the next point.
        let mut steps: Vec<(f64, i32)> = Vec::with_capacity(2 * pts.len());
        for (i, p) in pts.iter().enumerate() {
            let v = i32::try_from(p.1).unwrap_or(i32::MAX);
            let next = pts.get(i + 1).map_or(p.0, |n| n.0);
            steps.push((p.0, v));
            steps.push((next, v));
        }
        chart
            .draw_series(LineSeries::new(steps, look.color.stroke_width(2)))
            .map_err(e)?;
        let cross = Marker::Cross.polygon(4);
        chart
            .draw_series(pts.iter().filter(|p| !p.2).map(|p| {
                EmptyElement::at((p.0, i32::try_from(p.1).unwrap_or(i32::MAX)))
                    + Polygon::new(cross.clone(), FAILED.filled())
            }))
            .map_err(e)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

/// Size in pixels of the PNG written by [`plot_histogram`].
pub const HISTOGRAM_PNG_SIZE: (u32, u32) = (1000, 520);

/// Log-spaced bins of the positive finite `values` (with their
/// converged flag): `(lower edge, upper edge, converged count, failed
/// count)`, `bins` of them from the smallest to the largest value.
pub fn log_bins(values: &[(f64, bool)], bins: usize) -> Vec<(f64, f64, usize, usize)> {
    let pos = || values.iter().filter(|v| v.0.is_finite() && v.0 > 0.0);
    let lo = pos().map(|v| v.0).fold(f64::INFINITY, f64::min);
    let hi = pos().map(|v| v.0).fold(f64::NEG_INFINITY, f64::max);
    let bins = bins.max(1);
    if lo > hi {
        return Vec::new();
    }
    let (a, b) = (lo.log10(), (hi * 1.000_001).log10().max(lo.log10() + 1e-6));
    let w = (b - a) / bins as f64;
    let mut out: Vec<(f64, f64, usize, usize)> = (0..bins)
        .map(|i| {
            let l = 10f64.powf(a + w * i as f64);
            let u = 10f64.powf(a + w * (i + 1) as f64);
            (l, u, 0, 0)
        })
        .collect();
    for &(v, ok) in pos() {
        let i = (((v.log10() - a) / w) as usize).min(bins - 1);
        if ok {
            out[i].2 += 1;
        } else {
            out[i].3 += 1;
        }
    }
    out
}

/// A histogram of per-target `values` (x on a log scale, `x_label` its
/// unit) in 40 log-spaced bins, converged targets in blue and the others
/// stacked in red, counts on a log scale so that the tail shows, with a
/// dashed vertical line per `marks` entry (`(label, x)`: percentiles, the
/// budget) listed in the legend. Writes `<path>.svg` and `<path>.png`
/// ([`HISTOGRAM_PNG_SIZE`]).
///
/// # Errors
/// [`PlotError`] if the font, a directory or a file cannot be written.
pub fn plot_histogram(
    path_without_ext: &Path,
    title: &str,
    x_label: &str,
    values: &[(f64, bool)],
    marks: &[(String, f64)],
) -> Result<(), PlotError> {
    let bins = log_bins(values, 40);
    render(
        path_without_ext,
        HISTOGRAM_PNG_SIZE,
        &|canvas| on_canvas!(canvas, area => histogram_chart(&area, title, x_label, &bins, marks)),
    )
}

fn histogram_chart<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    bins: &[(f64, f64, usize, usize)],
    marks: &[(String, f64)],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let failed: usize = bins.iter().map(|b| b.3).sum();
    let mut legend: Vec<(&str, Look)> = vec![("converged", Look::nth(0))];
    let fail_look = Look {
        color: FAILED,
        dash: DASHES[0],
        marker: MARKERS[0],
        width: 2,
    };
    if failed > 0 {
        legend.push(("not converged", fail_look));
    }
    for (k, (label, _)) in marks.iter().enumerate() {
        legend.push((label.as_str(), Look::nth(k + 1)));
    }
    let data = frame(root, title, &legend)?;
    let x_lo = bins.first().map_or(1.0, |b| b.0);
    let x_hi = marks
        .iter()
        .map(|m| m.1 * 1.2)
        .filter(|v| v.is_finite())
        .fold(bins.last().map_or(10.0, |b| b.1), f64::max);
    let top = bins.iter().map(|b| b.2 + b.3).max().unwrap_or(1).max(1) as f64;
    let mut chart = ChartBuilder::on(&data)
        .margin(10)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d((x_lo..x_hi).log_scale(), (0.8..top * 2.0).log_scale())
        .map_err(e)?;
    let fmt = |v: &f64| compact_tick(*v);
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc("targets per bin")
        .x_label_formatter(&fmt)
        .y_label_formatter(&fmt)
        .label_style((FAMILY, 12))
        .axis_desc_style((FAMILY, 13))
        .light_line_style(RGBColor(238, 238, 238))
        .draw()
        .map_err(e)?;
    let blue = Look::nth(0).color;
    chart
        .draw_series(
            bins.iter()
                .filter(|b| b.2 > 0)
                .map(|b| Rectangle::new([(b.0, 0.8), (b.1, b.2 as f64)], blue.mix(0.8).filled())),
        )
        .map_err(e)?;
    chart
        .draw_series(bins.iter().filter(|b| b.3 > 0).map(|b| {
            let base = (b.2 as f64).max(0.8);
            Rectangle::new([(b.0, base), (b.1, base + b.3 as f64)], FAILED.filled())
        }))
        .map_err(e)?;
    for (k, (_, x)) in marks.iter().enumerate() {
        if !(x.is_finite() && *x > 0.0) {
            continue;
        }
        let look = Look::nth(k + 1);
        let (dash, gap) = if look.dash.0 == 0 { (8, 5) } else { look.dash };
        chart
            .draw_series(DashedLineSeries::new(
                [(*x, 0.8), (*x, top * 2.0)],
                dash,
                gap,
                look.color.stroke_width(look.width),
            ))
            .map_err(e)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn ranges() {
        assert_eq!(range([1.0, 3.0].into_iter(), 0.0), (1.0, 3.0));
        assert_eq!(range([1.0, 3.0, f64::NAN].into_iter(), 0.5), (0.0, 4.0));
        assert_eq!(range(std::iter::empty(), 0.1), (0.0, 1.0));
        assert_eq!(range([0.0].into_iter(), 0.1), (-0.5, 0.5));
        assert_eq!(range([2.0, 2.0].into_iter(), 0.1), (1.9, 2.1));
    }

    #[test]
    fn log_floor_is_the_resolution_or_a_decade_below_the_smallest_value() {
        assert_eq!(log_floor([3e-9, 1.0, 0.0].into_iter(), 1e-16), 1e-16);
        assert_eq!(log_floor([3e-9, 1.0, 0.0].into_iter(), 1e-6), 1e-9);
        assert_eq!(log_floor([0.0].into_iter(), 1e-12), 1e-12);
        assert_eq!(log_floor([1e-300].into_iter(), 1e-16), 1e-20);
    }

    #[test]
    fn every_series_looks_different_from_its_neighbours() {
        for i in 0..6 {
            let (a, b) = (Look::nth(i), Look::nth(i + 1));
            assert_ne!(a.color, b.color);
            assert_ne!(a.dash, b.dash);
            assert_ne!(format!("{:?}", a.marker), format!("{:?}", b.marker));
        }
    }

    #[test]
    fn markers_spread_and_stay_in_bounds() {
        let v: Vec<usize> = marker_indices(201, 12, 0.5).collect();
        assert!(v.len() >= 12 && v.iter().all(|&k| k < 201), "{v:?}");
        assert_eq!(
            marker_indices(3, 12, 0.9).collect::<Vec<_>>(),
            vec![0, 1, 2]
        );
        assert_eq!(marker_indices(0, 12, 0.0).count(), 0);
    }

    #[test]
    fn tick_labels() {
        assert_eq!(sci(1e-9), "1e-9");
        assert_eq!(sci(1.0), "1");
        assert_eq!(compact_tick(0.125), "0.125");
        assert_eq!(compact_tick(2.0), "2");
    }

    #[test]
    fn font_registers() {
        assert!(ensure_font().is_ok());
    }
}
