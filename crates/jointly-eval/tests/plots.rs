//! The plot functions write non-empty SVG and PNG files.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use jointly_eval::plot::{plot_paths, plot_series};
use jointly_eval::trajectory::{Plane, Shape, Speed, TrajectorySpec, generate};

#[path = "../../../tests/support/scratch.rs"]
mod scratch;
use scratch::Scratch;

/// Removes `dir` when dropped, unless `JOINTLY_KEEP_PLOTS` is set (to look
/// at the plots).
fn cleanup(dir: &std::path::Path) -> Option<Scratch> {
    std::env::var_os("JOINTLY_KEEP_PLOTS")
        .is_none()
        .then(|| Scratch::adopt(dir.to_path_buf()))
}

fn temp_dir(tag: &str) -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    let dir =
        std::env::temp_dir().join(format!("jointly-eval-{tag}-{}-{nanos}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn check(base: &std::path::Path, title: &str) {
    let svg = std::fs::read_to_string(base.with_extension("svg")).unwrap();
    assert!(svg.starts_with("<svg"), "{}", &svg[..svg.len().min(100)]);
    assert!(svg.contains(title));
    let png = std::fs::read(base.with_extension("png")).unwrap();
    assert!(png.len() > 1000);
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn series_plot_writes_svg_and_png() {
    let dir = temp_dir("series");
    let _cleanup = cleanup(&dir);
    let base = dir.join("nested").join("errors");
    let t: Vec<f64> = (0..=200).map(|k| k as f64 * 0.05).collect();
    let a: Vec<(f64, f64)> = t.iter().map(|&t| (t, 8.0 * (0.6 * t).sin())).collect();
    let b: Vec<(f64, f64)> = t.iter().map(|&t| (t, 0.2 * (1.3 * t).cos())).collect();
    let mut c: Vec<(f64, f64)> = t.iter().map(|&t| (t, 0.05 * (2.0 * t).sin())).collect();
    c[10].1 = f64::NAN; // skipped, not fatal
    let title = "Shoulder-coordination error (circle, frontal)";
    plot_series(
        &base,
        title,
        "t [s]",
        "E_theta1 [deg]",
        &[
            ("J-IK".into(), a),
            ("PG-IK".into(), b),
            ("CPG-IK".into(), c),
        ],
    )
    .unwrap();
    check(&base, title);
    if std::env::var_os("JOINTLY_KEEP_PLOTS").is_none() {
        std::fs::remove_dir_all(&dir).unwrap();
    } else {
        eprintln!("plots kept in {}", dir.display());
    }
}

#[test]
fn paths_plot_writes_svg_and_png() {
    let dir = temp_dir("paths");
    let _cleanup = cleanup(&dir);
    for plane in Plane::ALL {
        let spec =
            TrajectorySpec::new(Shape::Circle, plane, [0.3, -0.2, 0.1]).with_speed(Speed::Variable);
        let target = generate(&spec).unwrap().positions;
        let reached: Vec<[f64; 3]> = target
            .iter()
            .map(|p| [p[0] + 0.002, p[1] - 0.001, p[2] + 0.003])
            .collect();
        let base = dir.join(format!("path_{plane}.v1"));
        let title = format!("Circle, {plane} plane");
        plot_paths(
            &base,
            &title,
            plane,
            &[("target".into(), target), ("CPG-IK".into(), reached)],
        )
        .unwrap();
        // The extension is appended: `path_frontal.v1.svg`.
        let svg = dir.join(format!("path_{plane}.v1.svg"));
        assert!(std::fs::metadata(&svg).unwrap().len() > 0);
        let png = dir.join(format!("path_{plane}.v1.png"));
        assert!(std::fs::metadata(&png).unwrap().len() > 1000);
    }
    // Empty input still gives a valid (empty) chart.
    let base = dir.join("empty");
    plot_paths(&base, "empty", Plane::Frontal, &[]).unwrap();
    check(&base, "empty");
    if std::env::var_os("JOINTLY_KEEP_PLOTS").is_none() {
        std::fs::remove_dir_all(&dir).unwrap();
    } else {
        eprintln!("plots kept in {}", dir.display());
    }
}
