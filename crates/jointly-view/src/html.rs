//! The page: one HTML file with the data, three.js and the viewer inlined.
//!
//! Layout of the file:
//! * `<script type="application/json" id="jointly-data">`: the [`Scene`] and
//!   the [`Run`] as JSON; long number series are little-endian `Float64`
//!   (exact) or `Float32` (error curves) arrays in base64;
//! * `<script type="application/octet-stream" id="jointly-three">`: three.js
//!   (`assets/three.module.min.js`), zlib-compressed and base64-encoded (a
//!   third of its size); the page inflates it with the browser's
//!   `DecompressionStream` and imports it from a `blob:` URL, so nothing is
//!   fetched and `file://` works;
//! * `<script type="module">`: the viewer (`assets/viewer.js`).

use std::fmt::Write as _;
use std::sync::LazyLock;

use serde_json::{Value, json};

use crate::run::Run;
use crate::scene::{Motion, Scene, Shape};

/// three.js as vendored (the npm registry's `three`, see `assets/README.md`).
pub const THREE_JS: &str = include_str!("../assets/three.module.min.js");
/// The vendored three.js version.
pub const THREE_VERSION: &str = "0.170.0";
/// three.js's licence, reproduced in every page.
pub const THREE_LICENSE: &str = include_str!("../assets/three.LICENSE");
const VIEWER_JS: &str = include_str!("../assets/viewer.js");
const VIEWER_CSS: &str = include_str!("../assets/viewer.css");

static THREE_PACKED: LazyLock<String> = LazyLock::new(|| {
    base64(&miniz_oxide::deflate::compress_to_vec_zlib(
        THREE_JS.as_bytes(),
        9,
    ))
});

/// Standard base64 with padding.
///
/// # Examples
/// ```
/// assert_eq!(jointly_view::html::base64(b"jointly"), "am9pbnRseQ==");
/// ```
pub fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        let sextet = |k: u32| char::from(A[((n >> (18 - 6 * k)) & 63) as usize]);
        out.push(sextet(0));
        out.push(sextet(1));
        out.push(if chunk.len() > 1 { sextet(2) } else { '=' });
        out.push(if chunk.len() > 2 { sextet(3) } else { '=' });
    }
    out
}

fn f64s<'a>(values: impl IntoIterator<Item = &'a f64>) -> String {
    let bytes: Vec<u8> = values.into_iter().flat_map(|v| v.to_le_bytes()).collect();
    base64(&bytes)
}

fn f32s<'a>(values: impl IntoIterator<Item = &'a f64>) -> String {
    let bytes: Vec<u8> = values
        .into_iter()
        .flat_map(|v| (*v as f32).to_le_bytes())
        .collect();
    base64(&bytes)
}

fn scene_json(scene: &Scene) -> Value {
    let links: Vec<Value> = scene
        .links
        .iter()
        .map(|l| {
            let joint = l.joint.as_ref().map(|j| {
                json!({
                    "name": j.name,
                    "motion": match j.motion {
                        Motion::Fixed => "fixed",
                        Motion::Revolute => "revolute",
                        Motion::Prismatic => "prismatic",
                    },
                    "origin": j.origin,
                    "axis": j.axis,
                    "drive": j.drive,
                })
            });
            let bodies: Vec<Value> = l
                .bodies
                .iter()
                .map(|b| {
                    let mut v = match &b.shape {
                        Shape::Box(size) => json!({"shape": "box", "size": size}),
                        Shape::Cylinder { radius, length } => {
                            json!({"shape": "cylinder", "radius": radius, "length": length})
                        }
                        Shape::Sphere { radius } => json!({"shape": "sphere", "radius": radius}),
                        Shape::Mesh {
                            vertices,
                            scale,
                            source,
                        } => {
                            let bytes: Vec<u8> =
                                vertices.iter().flat_map(|v| v.to_le_bytes()).collect();
                            json!({"shape": "mesh", "vertices": base64(&bytes), "scale": scale,
                                   "source": source})
                        }
                    };
                    v["origin"] = json!(b.origin);
                    v["color"] = json!(b.color);
                    v
                })
                .collect();
            json!({
                "name": l.name,
                "parent": l.parent,
                "joint": joint,
                "bodies": bodies,
                "capsules": l.capsules,
            })
        })
        .collect();
    let joints: Vec<Value> = scene
        .joints
        .iter()
        .map(|j| {
            json!({"name": j.name, "variable": j.variable, "multiplier": j.multiplier,
                   "offset": j.offset, "angular": j.angular})
        })
        .collect();
    let constraints: Vec<Value> = scene
        .constraints
        .iter()
        .map(|c| json!({"name": c.name, "unit": c.unit}))
        .collect();
    json!({
        "name": scene.name,
        "base": scene.base,
        "tip": scene.tip,
        "tipIndex": scene.tip_index,
        "size": scene.size,
        "capsuleRadius": scene.capsule_radius,
        "poseTask": scene.pose_task,
        "variables": scene.variables,
        "home": scene.home,
        "joints": joints,
        "links": links,
        "constraints": constraints,
    })
}

fn run_json(run: &Run) -> Value {
    let solvers: Vec<Value> = run
        .solvers
        .iter()
        .map(|s| {
            let status = s.status.as_ref().map(|st| {
                let mut names: Vec<&str> = Vec::new();
                let codes: Vec<u8> = st
                    .iter()
                    .map(|x| {
                        let i = names.iter().position(|n| *n == x).unwrap_or_else(|| {
                            names.push(x);
                            names.len() - 1
                        });
                        u8::try_from(i).unwrap_or(u8::MAX)
                    })
                    .collect();
                json!({"names": names, "codes": base64(&codes)})
            });
            json!({
                "name": s.name,
                "q": f64s(s.q.iter().flatten()),
                "status": status,
                "constraintErrors": s.constraint_errors.iter().map(f32s).collect::<Vec<_>>(),
                "taskErrorMm": f32s(&s.task_error_mm),
                "orientationErrorDeg": s.orientation_error_deg.as_ref().map(f32s),
            })
        })
        .collect();
    json!({
        "label": run.label,
        "samples": run.samples(),
        "t": f64s(&run.t),
        "target": f64s(run.target.iter().flatten()),
        "targetQuat": run.target_quat.as_ref().map(|q| f64s(q.iter().flatten())),
        "solvers": solvers,
    })
}

fn escape_html(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The whole page for `scene`, with `run` when given.
///
/// # Examples
/// ```
/// # use jointly_view::scene::*;
/// let scene = Scene { name: "one".into(), base: "b".into(), tip: "b".into(),
///     links: vec![SceneLink { name: "b".into(), parent: None, joint: None, bodies: vec![],
///                             capsules: vec![[0.0; 3]] }], tip_index: 0,
///     joints: vec![], variables: vec![], home: vec![], constraints: vec![],
///     pose_task: false, size: 1.0, capsule_radius: 0.02 };
/// let html = jointly_view::html::page(&scene, None);
/// assert!(html.starts_with("<!DOCTYPE html>") && html.contains("jointly-three"));
/// ```
pub fn page(scene: &Scene, run: Option<&Run>) -> String {
    let mut data = scene_json(scene);
    data["run"] = run.map_or(Value::Null, run_json);
    data["generator"] = json!(format!("jointly-view {}", env!("CARGO_PKG_VERSION")));
    data["three"] = json!(THREE_VERSION);
    // `<` only occurs inside JSON strings; escaping it keeps `</script>` out.
    let data = data.to_string().replace('<', "\\u003c");
    let title = match run {
        Some(r) => format!("jointly view — {} — {}", scene.name, r.label),
        None => format!("jointly view — {}", scene.name),
    };
    let mut html = String::with_capacity(data.len() + THREE_PACKED.len() + 64 * 1024);
    let _ = write!(
        html,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{}</title>\n<style>\n{VIEWER_CSS}</style>\n</head>\n<body>\n\
         <div id=\"view\"><div id=\"legend\"></div><div id=\"message\">Loading…</div></div>\n\
         <aside id=\"panel\"></aside>\n\
         <script type=\"application/json\" id=\"jointly-data\">{data}</script>\n\
         <!-- three.js {THREE_VERSION} (from the npm registry), zlib + base64.\n{}\n-->\n\
         <script type=\"application/octet-stream\" id=\"jointly-three\">{}</script>\n\
         <script type=\"module\">\n{VIEWER_JS}</script>\n</body>\n</html>\n",
        escape_html(&title),
        THREE_LICENSE.replace("--", "- -"),
        THREE_PACKED.as_str(),
    );
    html
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_the_rfc_vectors() {
        for (i, o) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(i.as_bytes()), o);
        }
    }

    #[test]
    fn three_round_trips_through_the_packing() {
        let z = miniz_oxide::deflate::compress_to_vec_zlib(THREE_JS.as_bytes(), 9);
        let back = miniz_oxide::inflate::decompress_to_vec_zlib(&z).unwrap();
        assert_eq!(back, THREE_JS.as_bytes());
        // three.js's REVISION is the first constant of the minified build.
        assert!(THREE_JS.contains(&format!("const t=\"{}\"", &THREE_VERSION[2..5])));
        assert!(!VIEWER_JS.contains("</script"));
        assert!(!VIEWER_CSS.contains("</style"));
    }
}
