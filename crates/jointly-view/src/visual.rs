//! URDF `<visual>` elements, read leniently.
//!
//! jointly's loader ignores visuals (and urdf-rs rejects some real ones), so
//! the viewer reads them itself from the URDF text with a plain XML tree.
//! A visual that cannot be understood is skipped with a warning naming the
//! link, never an error: a viewer should show what it can.

use std::collections::HashMap;

/// The shape of a visual, in its own frame (URDF conventions: a cylinder's
/// axis is z, a box is centred on its origin).
#[derive(Debug, Clone, PartialEq)]
pub enum Geometry {
    /// `<box size="x y z"/>` (metres).
    Box([f64; 3]),
    /// `<cylinder radius length/>` along z.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Length (m).
        length: f64,
    },
    /// `<sphere radius/>`.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// `<mesh filename scale/>`: resolved and read by the scene.
    Mesh {
        /// The `filename` attribute as written.
        filename: String,
        /// The `scale` attribute (default `1 1 1`).
        scale: [f64; 3],
    },
}

/// One `<visual>` of a link.
#[derive(Debug, Clone, PartialEq)]
pub struct VisualSpec {
    /// `<origin xyz>` in the link frame.
    pub xyz: [f64; 3],
    /// `<origin rpy>` in the link frame.
    pub rpy: [f64; 3],
    /// The shape.
    pub geometry: Geometry,
    /// The material colour (`rgba`, each in 0…1), inline or by name.
    pub color: Option<[f64; 4]>,
}

/// Reads every link's visuals from URDF text. `file` names the URDF in
/// warnings, which are appended to `warnings`.
///
/// Never fails: malformed XML gives one warning and no visuals; a visual
/// with a missing or malformed shape, number or colour gives a warning
/// naming its link and is skipped (a bad colour only drops the colour).
///
/// # Examples
/// ```
/// use jointly_view::visual::{read_visuals, Geometry};
/// let urdf = r#"<robot name="r"><link name="a"><visual><geometry><box size="1 2 3"/></geometry></visual>
///   <visual><geometry><torus/></geometry></visual></link></robot>"#;
/// let mut warnings = Vec::new();
/// let v = read_visuals(urdf, "r.urdf", &mut warnings);
/// assert_eq!(v["a"][0].geometry, Geometry::Box([1.0, 2.0, 3.0]));
/// assert_eq!(v["a"].len(), 1);
/// assert!(warnings[0].contains("link 'a'"));
/// ```
pub fn read_visuals(
    text: &str,
    file: &str,
    warnings: &mut Vec<String>,
) -> HashMap<String, Vec<VisualSpec>> {
    let mut out = HashMap::new();
    let options = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..Default::default()
    };
    let doc = match roxmltree::Document::parse_with_options(text, options) {
        Ok(d) => d,
        Err(e) => {
            warnings.push(format!(
                "{file}: cannot read visuals ({e}); links are drawn as capsules"
            ));
            return out;
        }
    };
    let root = doc.root_element();
    // Named materials at the robot level.
    let mut materials: HashMap<String, [f64; 4]> = HashMap::new();
    for m in root.children().filter(|n| n.has_tag_name("material")) {
        if let (Some(name), Some(c)) = (m.attribute("name"), child(m, "color"))
            && let Some(rgba) = c.attribute("rgba").and_then(|s| numbers::<4>(s).ok())
        {
            materials.insert(name.to_string(), rgba);
        }
    }
    for link in root.children().filter(|n| n.has_tag_name("link")) {
        let Some(name) = link.attribute("name") else {
            continue;
        };
        let mut list = Vec::new();
        for (k, v) in link
            .children()
            .filter(|n| n.has_tag_name("visual"))
            .enumerate()
        {
            match visual(v, &materials) {
                Ok((spec, colour_problem)) => {
                    if let Some(p) = colour_problem {
                        warnings.push(format!(
                            "{file}: link '{name}', visual {}: {p}; drawn in the default colour",
                            k + 1
                        ));
                    }
                    list.push(spec);
                }
                Err(p) => warnings.push(format!(
                    "{file}: link '{name}', visual {}: {p}; skipped",
                    k + 1
                )),
            }
        }
        out.insert(name.to_string(), list);
    }
    out
}

fn child<'a, 'i>(n: roxmltree::Node<'a, 'i>, tag: &str) -> Option<roxmltree::Node<'a, 'i>> {
    n.children().find(|c| c.has_tag_name(tag))
}

/// A visual, and a problem with its colour if there was one.
fn visual(
    v: roxmltree::Node<'_, '_>,
    materials: &HashMap<String, [f64; 4]>,
) -> Result<(VisualSpec, Option<String>), String> {
    let (mut xyz, mut rpy) = ([0.0; 3], [0.0; 3]);
    if let Some(o) = child(v, "origin") {
        if let Some(s) = o.attribute("xyz") {
            xyz = numbers::<3>(s).map_err(|e| format!("origin xyz: {e}"))?;
        }
        if let Some(s) = o.attribute("rpy") {
            rpy = numbers::<3>(s).map_err(|e| format!("origin rpy: {e}"))?;
        }
    }
    let g = child(v, "geometry").ok_or("no <geometry>")?;
    let shape = g
        .children()
        .find(|c| c.is_element())
        .ok_or("an empty <geometry>")?;
    let positive = |attr: &str| -> Result<f64, String> {
        let s = shape
            .attribute(attr)
            .ok_or_else(|| format!("<{}> without '{attr}'", shape.tag_name().name()))?;
        let [x] = numbers::<1>(s).map_err(|e| format!("{attr}: {e}"))?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(format!("{attr} = {x} is not positive"))
        }
    };
    let geometry = match shape.tag_name().name() {
        "box" => {
            let s = shape.attribute("size").ok_or("<box> without 'size'")?;
            let size = numbers::<3>(s).map_err(|e| format!("box size: {e}"))?;
            if size.iter().any(|x| *x <= 0.0) {
                return Err(format!("box size '{s}' is not positive"));
            }
            Geometry::Box(size)
        }
        "cylinder" => Geometry::Cylinder {
            radius: positive("radius")?,
            length: positive("length")?,
        },
        "sphere" => Geometry::Sphere {
            radius: positive("radius")?,
        },
        "mesh" => {
            let filename = shape
                .attribute("filename")
                .filter(|f| !f.trim().is_empty())
                .ok_or("<mesh> without 'filename'")?
                .trim()
                .to_string();
            let scale = match shape.attribute("scale") {
                Some(s) => numbers::<3>(s).map_err(|e| format!("mesh scale: {e}"))?,
                None => [1.0; 3],
            };
            Geometry::Mesh { filename, scale }
        }
        other => return Err(format!("unknown geometry <{other}>")),
    };
    let (color, problem) = match child(v, "material") {
        None => (None, None),
        Some(m) => match child(m, "color").and_then(|c| c.attribute("rgba")) {
            Some(s) => match numbers::<4>(s) {
                Ok(c) if c.iter().all(|x| (0.0..=1.0).contains(x)) => (Some(c), None),
                Ok(_) => (None, Some(format!("colour '{s}' is outside 0…1"))),
                Err(e) => (None, Some(format!("colour: {e}"))),
            },
            None => (
                m.attribute("name").and_then(|n| materials.get(n)).copied(),
                None,
            ),
        },
    };
    Ok((
        VisualSpec {
            xyz,
            rpy,
            geometry,
            color,
        },
        problem,
    ))
}

/// Exactly `N` finite numbers separated by white space.
fn numbers<const N: usize>(s: &str) -> Result<[f64; N], String> {
    let mut out = [0.0; N];
    let mut it = s.split_whitespace();
    for o in out.iter_mut() {
        let w = it
            .next()
            .ok_or_else(|| format!("'{s}' has fewer than {N} numbers"))?;
        let v: f64 = w.parse().map_err(|_| format!("'{w}' is not a number"))?;
        if !v.is_finite() {
            return Err(format!("'{w}' is not finite"));
        }
        *o = v;
    }
    if it.next().is_some() {
        return Err(format!("'{s}' has more than {N} numbers"));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn primitives_materials_and_origins() {
        let urdf = r#"<?xml version="1.0"?>
<robot name="r">
  <material name="blue"><color rgba="0 0 1 1"/></material>
  <link name="a">
    <visual><origin xyz="0 0 0.5" rpy="0 1.5 0"/><geometry><cylinder radius="0.1" length="1"/></geometry>
      <material name="blue"/></visual>
    <visual><geometry><sphere radius="0.2"/></geometry><material name="x"><color rgba="1 0 0 0.5"/></material></visual>
    <visual><geometry><mesh filename=" package://p/m.stl " scale="0.001 0.001 0.001"/></geometry></visual>
  </link>
  <link name="b"/>
</robot>"#;
        let mut w = Vec::new();
        let v = read_visuals(urdf, "r.urdf", &mut w);
        assert!(w.is_empty(), "{w:?}");
        let a = &v["a"];
        assert_eq!(a.len(), 3);
        assert_eq!(a[0].xyz, [0.0, 0.0, 0.5]);
        assert_eq!(a[0].rpy, [0.0, 1.5, 0.0]);
        assert_eq!(a[0].color, Some([0.0, 0.0, 1.0, 1.0]));
        assert_eq!(
            a[0].geometry,
            Geometry::Cylinder {
                radius: 0.1,
                length: 1.0
            }
        );
        assert_eq!(a[1].color, Some([1.0, 0.0, 0.0, 0.5]));
        assert_eq!(
            a[2].geometry,
            Geometry::Mesh {
                filename: "package://p/m.stl".into(),
                scale: [0.001; 3]
            }
        );
        assert!(v["b"].is_empty());
    }

    #[test]
    fn bad_visuals_are_skipped_with_a_warning_naming_the_link() {
        let urdf = r#"<robot name="r"><link name="l">
          <visual><geometry><box size="1 2"/></geometry></visual>
          <visual><geometry><sphere radius="-1"/></geometry></visual>
          <visual><geometry><mesh/></geometry></visual>
          <visual><origin xyz="0 nan 0"/><geometry><sphere radius="1"/></geometry></visual>
          <visual><geometry/></visual>
          <visual/>
          <visual><geometry><box size="1 1 1"/></geometry><material><color rgba="2 0 0 1"/></material></visual>
          <visual><geometry><sphere radius="1"/></geometry><material><texture/></material></visual>
        </link></robot>"#;
        let mut w = Vec::new();
        let v = read_visuals(urdf, "r.urdf", &mut w);
        assert_eq!(v["l"].len(), 2, "{w:?}");
        assert_eq!(w.len(), 7, "{w:?}");
        assert!(w.iter().all(|m| m.contains("link 'l'")), "{w:?}");
        assert!(w[6].contains("default colour"), "{w:?}");
    }

    #[test]
    fn malformed_xml_is_one_warning() {
        let mut w = Vec::new();
        let v = read_visuals("<robot><link", "r.urdf", &mut w);
        assert!(v.is_empty());
        assert_eq!(w.len(), 1);
        assert!(w[0].starts_with("r.urdf:"), "{w:?}");
    }
}
