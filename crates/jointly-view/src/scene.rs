//! The one place that reads jointly's model API: a loaded model, its robot
//! tree and its URDF text become a plain [`Scene`]; [`Evaluator`] gives the
//! tip pose and the constraint residuals of a posture.
//!
//! Everything else in this crate works on [`Scene`] and plain numbers, so a
//! change of the `Model`/`Chain` API touches this file only.

use std::path::{Path, PathBuf};

use jointly_core::{Frame, JointKind, KinematicState, LinkId, Model, Robot};

use crate::error::ViewError;
use crate::stl::parse_stl;
use crate::visual::{Geometry, VisualSpec, read_visuals};

/// A rigid transform as 12 numbers: the rotation row-major (9), then the
/// translation (3). `x_parent = R · x_child + t`.
pub type Pose = [f64; 12];

/// The identity [`Pose`].
pub const IDENTITY: Pose = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0];

/// Meshes larger than this many triangles are not embedded (the link gets a
/// capsule and a warning).
pub const MAX_MESH_TRIANGLES: usize = 300_000;

/// The URDF text a model was built from, for its visuals.
#[derive(Debug, Clone)]
pub struct UrdfText {
    /// The URDF text.
    pub text: String,
    /// Its name in warnings.
    pub file: String,
    /// The directory relative mesh paths resolve against (`None` for a
    /// shipped model: its URDF is embedded).
    pub dir: Option<PathBuf>,
}

/// Options of the scene.
#[derive(Debug, Clone, Default)]
pub struct SceneOptions {
    /// `package://NAME/…` resolves to `DIR/…` for each `(NAME, DIR)`.
    pub package_paths: Vec<(String, PathBuf)>,
}

/// How a link moves relative to its parent link.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Motion {
    /// Welded.
    Fixed,
    /// Rotation about the axis (revolute and continuous joints).
    Revolute,
    /// Translation along the axis.
    Prismatic,
}

/// The URDF joint between a link and its parent.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkJoint {
    /// Joint name.
    pub name: String,
    /// Kind of motion.
    pub motion: Motion,
    /// `<origin>` of the joint in the parent link frame.
    pub origin: Pose,
    /// Unit axis in the joint frame.
    pub axis: [f64; 3],
    /// For a moving joint, its index in [`Scene::joints`].
    pub drive: Option<usize>,
}

/// A movable joint of the chain and how q drives it.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneJoint {
    /// Joint name.
    pub name: String,
    /// `value = multiplier · q[variable] + offset`.
    pub variable: usize,
    /// See `variable`.
    pub multiplier: f64,
    /// See `variable`.
    pub offset: f64,
    /// Revolute or continuous (the value is an angle).
    pub angular: bool,
}

/// The shape of a body.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// Box of these sizes, centred.
    Box([f64; 3]),
    /// Cylinder along z, centred.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Length (m).
        length: f64,
    },
    /// Sphere.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// A triangle mesh read from an STL file.
    Mesh {
        /// Vertex positions, 9 per triangle, in the file's units.
        vertices: Vec<f32>,
        /// URDF `scale`.
        scale: [f64; 3],
        /// The file it came from (for the page's tooltip and tests).
        source: String,
    },
}

/// One drawn visual of a link.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Pose in the link frame.
    pub origin: Pose,
    /// Shape.
    pub shape: Shape,
    /// RGBA colour (0…1), or the page's default.
    pub color: Option<[f64; 4]>,
}

/// A link of the chain as the page draws it.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneLink {
    /// Link name.
    pub name: String,
    /// Index of the parent link in [`Scene::links`] (`None` for the base).
    pub parent: Option<usize>,
    /// The joint from the parent (`None` for the base).
    pub joint: Option<LinkJoint>,
    /// Visuals that could be drawn.
    pub bodies: Vec<Body>,
    /// When the link has no body: a capsule from the link origin to each
    /// of these points of the link frame (its child joints' origins), a
    /// ball for a point at the origin (coincident joints) and for a link
    /// without children (the tip). Empty when the link has bodies.
    pub capsules: Vec<[f64; 3]>,
}

/// A constraint shown in the side panel.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneConstraint {
    /// Its name.
    pub name: String,
    /// Display unit of its error: `deg` (angular dependent joint) or `m`.
    pub unit: &'static str,
}

/// Everything the page needs about a model, as plain data.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Model name.
    pub name: String,
    /// Base link.
    pub base: String,
    /// Tip link (the first tip of a tree).
    pub tip: String,
    /// Links of the chain (a kinematic tree: every link on the paths from
    /// the base to the tips), base first; a link's parent comes before it.
    pub links: Vec<SceneLink>,
    /// Index in `links` of the chain's tip (the first tip of a tree): its
    /// trace is drawn and its frame shown.
    pub tip_index: usize,
    /// Movable joints of the chain, base to tip.
    pub joints: Vec<SceneJoint>,
    /// Names of the variables of q (the columns of a run CSV), in order.
    pub variables: Vec<String>,
    /// Home posture (q).
    pub home: Vec<f64>,
    /// Constraints.
    pub constraints: Vec<SceneConstraint>,
    /// The task includes the orientation.
    pub pose_task: bool,
    /// Size of the robot at home (m): the diagonal of its link origins'
    /// bounding box, at least 0.05.
    pub size: f64,
    /// Radius of the capsules drawn for links without a visual (m).
    pub capsule_radius: f64,
}

fn pose_of(f: &Frame) -> Pose {
    let r = &f.rotation;
    let t = &f.translation;
    [
        r[(0, 0)],
        r[(0, 1)],
        r[(0, 2)],
        r[(1, 0)],
        r[(1, 1)],
        r[(1, 2)],
        r[(2, 0)],
        r[(2, 1)],
        r[(2, 2)],
        t.x,
        t.y,
        t.z,
    ]
}

/// Finds the URDF text of a model named as on the command line (`spec`):
/// the same order as `jointly_urdf::load` (an existing file first, then a
/// shipped name). A model TOML's `urdf` key is resolved relative to it.
///
/// # Errors
/// A message when the URDF cannot be found or read (the caller warns and
/// draws capsules).
pub fn urdf_text(spec: &str) -> Result<UrdfText, String> {
    let path = Path::new(spec);
    let dir_of = |p: &Path| Some(p.parent().map(Path::to_path_buf).unwrap_or_default());
    let read = |p: &Path| std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()));
    if path.is_file() {
        let is_toml = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
        if !is_toml {
            return Ok(UrdfText {
                text: read(path)?,
                file: spec.to_string(),
                dir: dir_of(path),
            });
        }
        let name = urdf_key(&read(path)?).map_err(|e| format!("{spec}: {e}"))?;
        let dir = dir_of(path).unwrap_or_default();
        let urdf = dir.join(&name);
        return Ok(UrdfText {
            text: read(&urdf)?,
            file: urdf.display().to_string(),
            dir: dir_of(&urdf),
        });
    }
    let m = jointly_urdf::shipped::find(spec).ok_or_else(|| format!("no model '{spec}'"))?;
    let name = urdf_key(m.toml).map_err(|e| format!("{}: {e}", m.toml_file))?;
    let (file, text) = m
        .urdfs
        .iter()
        .find(|(n, _)| *n == name)
        .ok_or_else(|| format!("URDF '{name}' is not shipped with '{spec}'"))?;
    Ok(UrdfText {
        text: (*text).to_string(),
        file: format!("{file} (shipped)"),
        dir: None,
    })
}

fn urdf_key(toml_text: &str) -> Result<String, String> {
    let table: toml::Table = toml::from_str(toml_text).map_err(|e| e.message().to_string())?;
    table
        .get("urdf")
        .and_then(|v| v.as_str())
        .map(str::to_string)
        .ok_or_else(|| "no 'urdf' key".to_string())
}

impl Scene {
    /// Builds the scene of `model` (cut from `robot`), with the visuals of
    /// `urdf` when given. Problems with visuals and meshes are appended to
    /// `warnings`; they never fail the scene.
    ///
    /// # Errors
    /// Only an inconsistency between the model and the robot tree (a chain
    /// link that is no joint's child), which a loaded model never has.
    pub fn new(
        model: &Model,
        robot: &Robot,
        urdf: Option<&UrdfText>,
        options: &SceneOptions,
        warnings: &mut Vec<String>,
    ) -> Result<Self, ViewError> {
        let chain = model.chain();
        let visuals = urdf
            .map(|u| read_visuals(&u.text, &u.file, warnings))
            .unwrap_or_default();
        let joints: Vec<SceneJoint> = chain
            .joints()
            .iter()
            .map(|cj| SceneJoint {
                name: cj.name.clone(),
                variable: cj.variable,
                multiplier: cj.multiplier,
                offset: cj.offset,
                angular: cj.is_angular(),
            })
            .collect();
        let names: Vec<&str> = chain.links().iter().map(|l| l.name.as_str()).collect();
        let mut links = Vec::with_capacity(names.len());
        for (i, name) in names.iter().enumerate() {
            let (parent, joint) = if i == 0 {
                (None, None)
            } else {
                let j = robot
                    .joints
                    .iter()
                    .find(|j| j.child == *name)
                    .ok_or_else(|| {
                        ViewError::Model(format!("link '{name}' has no parent joint"))
                    })?;
                let parent = names[..i]
                    .iter()
                    .rposition(|n| *n == j.parent)
                    .ok_or_else(|| {
                        ViewError::Model(format!(
                            "joint '{}': parent link '{}' is not on the chain",
                            j.name, j.parent
                        ))
                    })?;
                let motion = match j.kind {
                    JointKind::Revolute | JointKind::Continuous => Motion::Revolute,
                    JointKind::Prismatic => Motion::Prismatic,
                    _ => Motion::Fixed,
                };
                let norm = j.axis.norm();
                let axis = if norm > 0.0 {
                    [j.axis.x / norm, j.axis.y / norm, j.axis.z / norm]
                } else {
                    [1.0, 0.0, 0.0]
                };
                let drive =
                    match motion {
                        Motion::Fixed => None,
                        _ => Some(joints.iter().position(|s| s.name == j.name).ok_or_else(
                            || ViewError::Model(format!("joint '{}' is not on the chain", j.name)),
                        )?),
                    };
                (
                    Some(parent),
                    Some(LinkJoint {
                        name: j.name.clone(),
                        motion,
                        origin: pose_of(&j.origin),
                        axis,
                        drive,
                    }),
                )
            };
            let specs = visuals.get(*name).map(Vec::as_slice).unwrap_or(&[]);
            let bodies = bodies(name, specs, urdf, options, warnings);
            links.push(SceneLink {
                name: (*name).to_string(),
                parent,
                joint,
                bodies,
                capsules: Vec::new(),
            });
        }
        // Capsules for links with nothing to draw: to each child joint's
        // origin (a kinematic tree branches), a ball when there is none.
        for i in 0..links.len() {
            if !links[i].bodies.is_empty() {
                continue;
            }
            let mut to: Vec<[f64; 3]> = links
                .iter()
                .filter(|l| l.parent == Some(i))
                .filter_map(|l| l.joint.as_ref())
                .map(|j| [j.origin[9], j.origin[10], j.origin[11]])
                .collect();
            if to.is_empty() {
                to.push([0.0; 3]);
            }
            links[i].capsules = to;
        }
        let tip_index = names
            .iter()
            .position(|n| *n == chain.tip())
            .unwrap_or(names.len() - 1);
        let size = home_size(model)?;
        let constraints = model
            .constraints()
            .iter()
            .map(|c| SceneConstraint {
                name: c.name().to_string(),
                unit: if chain.variable_joint(c.dependent()).kind.is_angular() {
                    "deg"
                } else {
                    "m"
                },
            })
            .collect();
        Ok(Self {
            name: model.name().to_string(),
            base: chain.base().to_string(),
            tip: chain.tip().to_string(),
            links,
            tip_index,
            joints,
            variables: chain.variable_names().map(str::to_string).collect(),
            home: model.home().to_vec(),
            constraints,
            pose_task: model.task_kind() == jointly_core::TaskKind::Pose,
            size,
            capsule_radius: (0.02 * size).clamp(0.003, 0.04),
        })
    }
}

/// The diagonal of the bounding box of the link origins at home.
fn home_size(model: &Model) -> Result<f64, ViewError> {
    let frames = link_frames(model, model.home())?;
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for f in &frames {
        for k in 0..3 {
            lo[k] = lo[k].min(f[9 + k]);
            hi[k] = hi[k].max(f[9 + k]);
        }
    }
    let d: f64 = (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt();
    Ok(if d.is_finite() { d.max(0.05) } else { 0.05 })
}

/// The frame of every chain link at `q`, in base coordinates, as computed
/// by jointly (the reference the page's own forward kinematics is tested
/// against).
///
/// # Errors
/// A q of the wrong length or with non-finite values.
pub fn link_frames(model: &Model, q: &[f64]) -> Result<Vec<Pose>, ViewError> {
    let chain = model.chain();
    let mut state = chain.state();
    chain.update(&mut state, q)?;
    Ok((0..chain.links().len())
        .map(|i| pose_of(&chain.link_frame(&state, LinkId(i))))
        .collect())
}

fn bodies(
    link: &str,
    specs: &[VisualSpec],
    urdf: Option<&UrdfText>,
    options: &SceneOptions,
    warnings: &mut Vec<String>,
) -> Vec<Body> {
    let mut out = Vec::new();
    let mut failed = Vec::new();
    for s in specs {
        let shape = match &s.geometry {
            Geometry::Box(size) => Shape::Box(*size),
            Geometry::Cylinder { radius, length } => Shape::Cylinder {
                radius: *radius,
                length: *length,
            },
            Geometry::Sphere { radius } => Shape::Sphere { radius: *radius },
            Geometry::Mesh { filename, scale } => {
                match load_mesh(filename, urdf.and_then(|u| u.dir.as_deref()), options) {
                    Ok((vertices, path)) => Shape::Mesh {
                        vertices,
                        scale: *scale,
                        source: path,
                    },
                    Err(why) => {
                        failed.push(format!("mesh '{filename}': {why}"));
                        continue;
                    }
                }
            }
        };
        out.push(Body {
            origin: pose_of(&Frame::from_xyz_rpy(s.xyz, s.rpy)),
            shape,
            color: s.color,
        });
    }
    let fallback = if out.is_empty() {
        "drawn as a capsule"
    } else {
        "left out"
    };
    for f in failed {
        warnings.push(format!("link '{link}': {f}; {fallback}"));
    }
    out
}

/// Where a mesh `filename` points to, or why it does not resolve.
///
/// `package://NAME/rest` needs a `(NAME, DIR)` package path; `file://` URLs
/// and absolute paths are taken as they are; relative paths resolve against
/// the URDF's directory.
///
/// # Errors
/// A message saying why the file cannot be found.
pub fn resolve_mesh(
    filename: &str,
    urdf_dir: Option<&Path>,
    options: &SceneOptions,
) -> Result<PathBuf, String> {
    let path = if let Some(rest) = filename.strip_prefix("package://") {
        let (package, inner) = rest.split_once('/').unwrap_or((rest, ""));
        let Some((_, dir)) = options.package_paths.iter().find(|(n, _)| n == package) else {
            return Err(format!(
                "package '{package}' is not given (--package-path {package}=DIR)"
            ));
        };
        dir.join(inner)
    } else if let Some(p) = filename.strip_prefix("file://") {
        PathBuf::from(p)
    } else if filename.contains("://") {
        return Err("only package:// and file:// URLs are resolved".into());
    } else {
        let p = Path::new(filename);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            match urdf_dir {
                Some(d) => d.join(p),
                None => return Err("a relative path in a shipped URDF has no directory".into()),
            }
        }
    };
    if !path.is_file() {
        return Err(format!("{} not found", path.display()));
    }
    Ok(path)
}

fn load_mesh(
    filename: &str,
    urdf_dir: Option<&Path>,
    options: &SceneOptions,
) -> Result<(Vec<f32>, String), String> {
    let path = resolve_mesh(filename, urdf_dir, options)?;
    let shown = path.display().to_string();
    let is_stl = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("stl"));
    if !is_stl {
        return Err(format!("{shown}: only STL meshes are loaded"));
    }
    let bytes = std::fs::read(&path).map_err(|e| format!("{shown}: {e}"))?;
    let v = parse_stl(&bytes).map_err(|e| format!("{shown}: {e}"))?;
    if v.len() / 9 > MAX_MESH_TRIANGLES {
        return Err(format!(
            "{shown}: {} triangles, more than the {MAX_MESH_TRIANGLES} embedded per mesh",
            v.len() / 9
        ));
    }
    Ok((v, shown))
}

/// Evaluates postures of a model: tip pose and constraint residuals in
/// display units (degrees for angular dependent joints, metres otherwise).
pub struct Evaluator<'m> {
    model: &'m Model,
    state: KinematicState,
    residuals: Vec<f64>,
    scales: Vec<f64>,
}

/// One evaluated posture.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluated<'a> {
    /// Tip position (m, base frame).
    pub tip: [f64; 3],
    /// Tip orientation, quaternion `w, x, y, z`.
    pub quaternion: [f64; 4],
    /// Constraint residuals in display units, in [`Scene::constraints`] order.
    pub residuals: &'a [f64],
}

impl<'m> Evaluator<'m> {
    /// An evaluator for `model`.
    pub fn new(model: &'m Model) -> Self {
        let chain = model.chain();
        let scales = model
            .constraints()
            .iter()
            .map(|c| {
                if chain.variable_joint(c.dependent()).kind.is_angular() {
                    180.0 / std::f64::consts::PI
                } else {
                    1.0
                }
            })
            .collect();
        Self {
            model,
            state: chain.state(),
            residuals: vec![0.0; model.constraints().len()],
            scales,
        }
    }

    /// Evaluates q.
    ///
    /// # Errors
    /// A q of the wrong length or with non-finite values.
    pub fn evaluate(&mut self, q: &[f64]) -> Result<Evaluated<'_>, ViewError> {
        let chain = self.model.chain();
        chain.update(&mut self.state, q)?;
        self.model
            .constraints()
            .residuals_into(chain, &self.state, &mut self.residuals);
        for (r, s) in self.residuals.iter_mut().zip(&self.scales) {
            *r *= s;
        }
        let tip = self.state.tip();
        let quat = tip.quaternion();
        Ok(Evaluated {
            tip: [tip.translation.x, tip.translation.y, tip.translation.z],
            quaternion: [quat.w, quat.i, quat.j, quat.k],
            residuals: &self.residuals,
        })
    }
}
