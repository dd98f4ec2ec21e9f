//! Reading a URDF into a [`jointly_core::Robot`].
//!
//! The file is read by one streaming pass over the XML (quick-xml's pull
//! parser: no recursion, linear time), which keeps the byte position of every
//! element so that errors carry the line. Only what IK uses is interpreted:
//! the `<robot>` name and version, every `<link>` name, and each `<joint>`'s
//! `name`, `type`, `<origin>`, `<parent>`, `<child>`, `<axis>`, `<limit>` and
//! `<mimic>`. Everything else (`<visual>`, `<collision>`, `<inertial>`,
//! `<material>`, `<gazebo>`, `<transmission>`, `<calibration>`,
//! `<dynamics>`, `<safety_controller>`, vendor extensions) must be
//! well-formed XML but is never interpreted, so an empty `<texture/>` or a
//! mesh without a file name never blocks loading.
//!
//! Conventions and choices:
//! - joint kinds revolute, continuous, prismatic, fixed are kept; floating,
//!   planar and spherical become [`JointKind::Unsupported`] (an error only
//!   when such a joint is on the chosen chain);
//! - a missing `<axis>` is the URDF default `1 0 0`; a missing `<origin>`
//!   (or attribute) is zero;
//! - `<origin quat_xyzw="x y z w">` is read for `version="1.1"` and later
//!   (not together with `rpy`), ignored before, as urdfdom does (with a
//!   [`Warning::Ignored`] naming the joint and line);
//! - a missing `<limit>` (or `lower`/`upper`) reads as `lower = upper = 0`
//!   before URDF 1.2: continuous joints are always unlimited; a revolute or
//!   prismatic joint with `lower = upper = 0` gets a warning and is treated
//!   as unlimited. From `version="1.2"` a missing bound is infinite
//!   (unlimited), and `inf` may be written;
//! - velocity `0` (or missing) means no velocity limit;
//! - NaN anywhere, and infinite origins, axes or limits (before 1.2), are
//!   errors naming the joint; so are magnitudes beyond
//!   [`jointly_core::robot::MAX_MAGNITUDE`];
//! - `<mimic>` is kept on the joint (multiplier default 1, offset default 0);
//! - a `.xacro` file, or any `xacro:` element, is an error telling to run
//!   xacro first; an MJCF (`<mujoco>`) or SDF (`<sdf>`) file, or any other
//!   root element, is an error naming what was found.
//!
//! Limits: [`crate::limits::MAX_FILE_BYTES`] and
//! [`crate::limits::MAX_XML_DEPTH`].

use std::borrow::Cow;
use std::collections::HashMap;
use std::path::Path;

use jointly_core::warning::Range;
use jointly_core::{Frame, Joint, JointKind, Limits, Mimic, Robot, Warning};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use quick_xml::events::{BytesStart, Event};

use crate::error::{LoadError, LoadErrorKind, line_of, one_line};
use crate::limits::{MAX_XML_DEPTH, check_text_size, read_text};
use crate::names;

/// A robot read from a URDF, with the warnings found while reading it.
#[derive(Debug, Clone)]
pub struct UrdfRobot {
    /// The robot tree (validated).
    pub robot: Robot,
    /// Warnings (missing limits, contradictory mimic limits, skipped
    /// elements); those naming a joint are kept by a model only when the
    /// joint is on its chain.
    pub warnings: Vec<Warning>,
}

/// Reads and validates a URDF file (at most
/// [`MAX_FILE_BYTES`](crate::limits::MAX_FILE_BYTES)).
///
/// # Errors
/// A missing, unreadable, non-UTF-8 or too large file, or any error of
/// [`read_urdf_str`].
pub fn read_urdf_file(path: &Path) -> Result<UrdfRobot, LoadError> {
    let file = path.display().to_string();
    if is_xacro_name(&file) {
        return Err(xacro_error(&file, None));
    }
    let text = read_text(path, &file)?;
    read_urdf_str(&text, &file)
}

/// Reads and validates a URDF from a string; `file` names it in errors.
///
/// # Errors
/// Empty, too large, too deeply nested or malformed XML; a root other than
/// `<robot>` (MJCF, SDF, anything else) or unexpanded xacro; a link or joint
/// without a name, a joint without a type, parent or child; an unknown joint
/// type; a vector with the wrong number of numbers or a word where a number
/// goes; NaN/inf numbers; and every error of [`Robot::validate`] (unknown
/// links, duplicate names, link cycles, zero axes, inverted limits, mimic of
/// an unknown joint, mimic cycles, magnitudes that would overflow). Each
/// error names the file, the line and the element; unknown names list the
/// closest known ones.
///
/// # Examples
/// ```
/// let urdf = r#"<robot name="r">
///   <link name="a"/><link name="b"/>
///   <joint name="j" type="continuous"><parent link="a"/><child link="b"/></joint>
/// </robot>"#;
/// let r = jointly_urdf::read_urdf_str(urdf, "r.urdf")?;
/// assert_eq!(r.robot.joints[0].axis, nalgebra::Vector3::x()); // URDF default axis
///
/// let e = jointly_urdf::read_urdf_str(&urdf.replace("\"b\"/></joint>", "\"c\"/></joint>"), "r.urdf")
///     .unwrap_err();
/// assert_eq!(e.to_string(),
///     "r.urdf:3: joint 'j' refers to unknown child link 'c' (closest: 'a', 'b')");
/// # Ok::<(), jointly_urdf::LoadError>(())
/// ```
pub fn read_urdf_str(text: &str, file: &str) -> Result<UrdfRobot, LoadError> {
    check_text_size(text, file)?;
    let body = text.strip_prefix('\u{feff}').unwrap_or(text);
    if body.trim().is_empty() {
        return Err(LoadError::new(file, LoadErrorKind::Empty));
    }
    if is_xacro_name(file) {
        return Err(xacro_error(file, None));
    }
    let doc = Parser::new(body, file).run()?;
    let Document {
        robot,
        link_pos,
        joint_pos,
        mut warnings,
    } = doc;
    if let Err(e) = robot.validate() {
        return Err(locate_core_error(
            e, body, file, &robot, &link_pos, &joint_pos,
        ));
    }
    mimic_range_warnings(&robot, &mut warnings);
    Ok(UrdfRobot { robot, warnings })
}

fn is_xacro_name(file: &str) -> bool {
    file.to_ascii_lowercase().ends_with(".xacro")
}

/// "xacro is not expanded: run `xacro FILE > OUT` first", with an output
/// name that never overwrites the input.
fn xacro_error(file: &str, line: Option<usize>) -> LoadError {
    let out = match file.strip_suffix(".xacro") {
        Some(stem) if stem.ends_with(".urdf") => stem.to_string(),
        Some(stem) => format!("{stem}.urdf"),
        None => match file.strip_suffix(".urdf") {
            Some(stem) => format!("{stem}.expanded.urdf"),
            None => format!("{file}.urdf"),
        },
    };
    LoadError::at(
        file,
        line,
        LoadErrorKind::Xacro {
            command: format!("xacro {file} > {out}"),
        },
    )
}

/// What one pass over the XML produces.
struct Document {
    robot: Robot,
    /// Byte offset of each `<link>` (same order as `robot.links`).
    link_pos: Vec<usize>,
    /// Byte offset of each `<joint>` (same order as `robot.joints`).
    joint_pos: Vec<usize>,
    warnings: Vec<Warning>,
}

/// A `<joint>` being read.
struct RawJoint {
    name: String,
    kind: JointKind,
    pos: usize,
    origin: Option<Frame>,
    parent: Option<String>,
    child: Option<String>,
    axis: Option<[f64; 3]>,
    limit: Option<RawLimit>,
    mimic: Option<Mimic>,
}

#[derive(Default)]
struct RawLimit {
    lower: Option<f64>,
    upper: Option<f64>,
    velocity: Option<f64>,
}

/// An open element: where its `<` is and how long its name is (the name
/// is read back from the text only for an error message).
struct Open {
    pos: usize,
    name_len: usize,
}

/// The attributes of one tag, borrowed from it (at most a handful: a scan
/// beats hashing).
struct Attrs<'e>(Vec<(&'e [u8], Cow<'e, str>)>);

impl Attrs<'_> {
    fn get(&self, key: &str) -> Option<&str> {
        self.0
            .iter()
            .find(|(k, _)| *k == key.as_bytes())
            .map(|(_, v)| v.as_ref())
    }
}

/// The child elements of `<joint>` that IK reads.
#[derive(Clone, Copy, PartialEq)]
enum Tag {
    Origin,
    Parent,
    Child,
    Axis,
    Limit,
    Mimic,
}

/// A parsed child element of `<joint>`.
enum Parsed {
    Origin(Frame),
    Parent(String),
    Child(String),
    Axis([f64; 3]),
    Limit(RawLimit),
    Mimic(Mimic),
}

struct Parser<'a> {
    text: &'a str,
    file: &'a str,
    reader: quick_xml::Reader<&'a [u8]>,
    stack: Vec<Open>,
    /// URDF version ≥ 1.1 (quat_xyzw) and ≥ 1.2 (infinite default limits).
    v11: bool,
    v12: bool,
    root_seen: bool,
    robot: Robot,
    link_pos: Vec<usize>,
    joint_pos: Vec<usize>,
    joint: Option<RawJoint>,
    warnings: Vec<Warning>,
}

impl<'a> Parser<'a> {
    fn new(text: &'a str, file: &'a str) -> Self {
        let mut reader = quick_xml::Reader::from_reader(text.as_bytes());
        let config = reader.config_mut();
        config.check_end_names = true;
        config.expand_empty_elements = false;
        Self {
            text,
            file,
            reader,
            stack: Vec::new(),
            v11: false,
            v12: false,
            root_seen: false,
            robot: Robot::default(),
            link_pos: Vec::new(),
            joint_pos: Vec::new(),
            joint: None,
            warnings: Vec::new(),
        }
    }

    fn at(&self, pos: usize, kind: LoadErrorKind) -> LoadError {
        LoadError::at(self.file, Some(line_of(self.text, pos)), kind)
    }

    fn xml_error(&self, pos: usize, msg: impl Into<String>) -> LoadError {
        self.at(pos, LoadErrorKind::Xml(msg.into()))
    }

    /// An error about an element: `joint 'j2': <origin> ...`.
    fn element_error(&self, pos: usize, element: String, message: String) -> LoadError {
        self.at(pos, LoadErrorKind::Element { element, message })
    }

    fn run(mut self) -> Result<Document, LoadError> {
        if let Some(i) = self
            .text
            .bytes()
            .position(|b| b < 0x20 && !matches!(b, b'\t' | b'\n' | b'\r'))
        {
            return Err(self.xml_error(
                i,
                format!(
                    "character U+{:04X} is not allowed in XML",
                    self.text.as_bytes()[i]
                ),
            ));
        }
        loop {
            let pos = usize::try_from(self.reader.buffer_position()).unwrap_or(usize::MAX);
            let event = match self.reader.read_event() {
                Ok(e) => e,
                Err(e) => {
                    let at = usize::try_from(self.reader.error_position()).unwrap_or(pos);
                    return Err(self.xml_error(at, one_line(&e.to_string())));
                }
            };
            match event {
                Event::Start(e) => {
                    self.start(&e, pos, false)?;
                }
                Event::Empty(e) => {
                    self.start(&e, pos, true)?;
                }
                Event::End(_) => {
                    // quick-xml has checked that the name matches.
                    if let Some(open) = self.stack.pop() {
                        let is_joint = self.name_of(&open) == "joint";
                        self.end(is_joint, self.stack.len() + 1)?;
                    }
                }
                Event::Text(t) => {
                    if self.stack.is_empty()
                        && let Some(k) = t.iter().position(|b| !b.is_ascii_whitespace())
                    {
                        return Err(self.xml_error(pos + k, text_outside(self.root_seen)));
                    }
                }
                Event::CData(_) | Event::GeneralRef(_) => {
                    if self.stack.is_empty() {
                        return Err(self.xml_error(pos, text_outside(self.root_seen)));
                    }
                }
                Event::Comment(_) | Event::Decl(_) | Event::PI(_) | Event::DocType(_) => {}
                Event::Eof => break,
            }
        }
        if let Some(open) = self.stack.last() {
            return Err(self.xml_error(
                self.text.len(),
                format!(
                    "the file ends inside <{}> (opened at line {}, never closed)",
                    self.name_of(open),
                    line_of(self.text, open.pos)
                ),
            ));
        }
        if !self.root_seen {
            return Err(self.xml_error(0, "no XML element found (expected <robot>)"));
        }
        Ok(Document {
            robot: self.robot,
            link_pos: self.link_pos,
            joint_pos: self.joint_pos,
            warnings: self.warnings,
        })
    }

    /// The name of an open element, read back from the text.
    fn name_of(&self, open: &Open) -> &str {
        self.text
            .get(open.pos + 1..open.pos + 1 + open.name_len)
            .unwrap_or("?")
    }

    /// A start or empty-element tag at byte `pos`.
    fn start(&mut self, e: &BytesStart<'_>, pos: usize, empty: bool) -> Result<(), LoadError> {
        let qname = e.name();
        let name_len = qname.as_ref().len();
        let name = String::from_utf8_lossy(qname.as_ref());
        let name = name.as_ref();
        let depth = self.stack.len() + 1;
        if depth > MAX_XML_DEPTH {
            return Err(self.at(
                pos,
                LoadErrorKind::TooDeep {
                    what: format!("XML elements (at <{name}>)"),
                    limit: MAX_XML_DEPTH,
                },
            ));
        }
        if name.starts_with("xacro:") {
            return Err(xacro_error(self.file, Some(line_of(self.text, pos))));
        }
        match depth {
            1 => self.root(e, name, pos)?,
            2 => self.top_level(e, name, pos)?,
            3 if self.joint.is_some() => self.joint_child(e, name, pos)?,
            _ => {}
        }
        if empty {
            self.end(name == "joint", depth)?;
        } else {
            self.stack.push(Open { pos, name_len });
        }
        Ok(())
    }

    /// The end of an element at `depth` (1 = the root).
    fn end(&mut self, is_joint: bool, depth: usize) -> Result<(), LoadError> {
        if depth == 2
            && is_joint
            && let Some(raw) = self.joint.take()
        {
            let (joint, warning) = self.convert_joint(raw)?;
            self.robot.joints.push(joint);
            self.warnings.extend(warning);
        }
        Ok(())
    }

    fn root(&mut self, e: &BytesStart<'_>, name: &str, pos: usize) -> Result<(), LoadError> {
        if self.root_seen {
            return Err(self.xml_error(
                pos,
                format!("a second root element <{name}> after the <robot> element"),
            ));
        }
        self.root_seen = true;
        match name {
            "robot" => {}
            "mujoco" => return Err(self.at(pos, LoadErrorKind::Mjcf)),
            _ => {
                return Err(self.at(
                    pos,
                    LoadErrorKind::NotUrdf {
                        root: name.to_string(),
                    },
                ));
            }
        }
        let attrs = self.attributes(e, pos, &|| "<robot>".into())?;
        self.robot.name = attrs.get("name").unwrap_or_default().to_string();
        let version = attrs.get("version").and_then(|v| {
            let (major, minor) = v.trim().split_once('.')?;
            Some((major.parse::<u32>().ok()?, minor.parse::<u32>().ok()?))
        });
        let version = version.unwrap_or((1, 0));
        self.v11 = version >= (1, 1);
        self.v12 = version >= (1, 2);
        Ok(())
    }

    /// A direct child of `<robot>`.
    fn top_level(&mut self, e: &BytesStart<'_>, name: &str, pos: usize) -> Result<(), LoadError> {
        match name {
            "link" => {
                let attrs = self.attributes(e, pos, &|| "<link>".into())?;
                let Some(link) = attrs.get("name") else {
                    return Err(self.element_error(
                        pos,
                        "<link>".into(),
                        "the name attribute is missing".into(),
                    ));
                };
                self.robot.links.push(link.to_string());
                self.link_pos.push(pos);
            }
            "joint" => {
                let attrs = self.attributes(e, pos, &|| "<joint>".into())?;
                let Some(joint) = attrs.get("name").map(str::to_string) else {
                    return Err(self.element_error(
                        pos,
                        "<joint>".into(),
                        "the name attribute is missing".into(),
                    ));
                };
                let Some(ty) = attrs.get("type") else {
                    return Err(self.element_error(
                        pos,
                        format!("joint '{joint}'"),
                        "the type attribute is missing".into(),
                    ));
                };
                let kind = match ty {
                    "revolute" => JointKind::Revolute,
                    "continuous" => JointKind::Continuous,
                    "prismatic" => JointKind::Prismatic,
                    "fixed" => JointKind::Fixed,
                    "floating" | "planar" | "spherical" => JointKind::Unsupported(ty.to_string()),
                    other => {
                        return Err(self.at(
                            pos,
                            LoadErrorKind::UnknownJointType {
                                joint,
                                detail: format!(
                                    " '{other}' (expected revolute, continuous, prismatic, fixed, floating, planar or spherical)"
                                ),
                            },
                        ));
                    }
                };
                self.joint = Some(RawJoint {
                    name: joint,
                    kind,
                    pos,
                    origin: None,
                    parent: None,
                    child: None,
                    axis: None,
                    limit: None,
                    mimic: None,
                });
                self.joint_pos.push(pos);
            }
            // material, gazebo, transmission, ros2_control, ...: not used.
            _ => {}
        }
        Ok(())
    }

    /// A direct child of a `<joint>`.
    fn joint_child(&mut self, e: &BytesStart<'_>, name: &str, pos: usize) -> Result<(), LoadError> {
        let tag = match name {
            "origin" => Tag::Origin,
            "parent" => Tag::Parent,
            "child" => Tag::Child,
            "axis" => Tag::Axis,
            "limit" => Tag::Limit,
            "mimic" => Tag::Mimic,
            _ => return Ok(()), // calibration, dynamics, safety_controller, ...
        };
        let parsed = self.parse_joint_child(e, tag, name, pos)?;
        if tag == Tag::Origin
            && !self.v11
            && e.try_get_attribute("quat_xyzw").ok().flatten().is_some()
        {
            let joint = self.joint.as_ref().map_or("?", |raw| raw.name.as_str());
            self.warnings.push(Warning::Ignored {
                file: self.file.to_string(),
                line: Some(line_of(self.text, pos)),
                message: format!(
                    "joint '{joint}': <origin quat_xyzw> is URDF 1.1 and the robot has no \
                     version=\"1.1\": ignored (as urdfdom does), the rpy is used"
                ),
            });
        }
        let Some(raw) = self.joint.as_mut() else {
            return Ok(());
        };
        match parsed {
            Parsed::Origin(f) => raw.origin = Some(f),
            Parsed::Parent(l) => raw.parent = Some(l),
            Parsed::Child(l) => raw.child = Some(l),
            Parsed::Axis(a) => raw.axis = Some(a),
            Parsed::Limit(l) => raw.limit = Some(l),
            Parsed::Mimic(m) => raw.mimic = Some(m),
        }
        Ok(())
    }

    fn parse_joint_child(
        &self,
        e: &BytesStart<'_>,
        tag: Tag,
        name: &str,
        pos: usize,
    ) -> Result<Parsed, LoadError> {
        let joint = self.joint.as_ref().map_or("?", |raw| raw.name.as_str());
        let joint_pos = self.joint.as_ref().map_or(pos, |raw| raw.pos);
        // Error texts are built only when there is an error.
        let item = || format!("joint '{joint}'");
        let attrs = self.attributes(e, pos, &|| format!("{}: <{name}>", item()))?;
        let duplicate = self.joint.as_ref().is_some_and(|raw| match tag {
            Tag::Origin => raw.origin.is_some(),
            Tag::Parent => raw.parent.is_some(),
            Tag::Child => raw.child.is_some(),
            Tag::Axis => raw.axis.is_some(),
            Tag::Limit => raw.limit.is_some(),
            Tag::Mimic => raw.mimic.is_some(),
        });
        if duplicate {
            return Err(self.element_error(
                pos,
                item(),
                format!(
                    "a second <{name}> element (the joint starts at line {})",
                    line_of(self.text, joint_pos)
                ),
            ));
        }
        let bad =
            |key: &str, m: String| self.element_error(pos, item(), format!("<{name}> {key}: {m}"));
        let vector = |key: &str, default: [f64; 3]| -> Result<[f64; 3], LoadError> {
            match attrs.get(key) {
                None => Ok(default),
                Some(v) => numbers::<3>(v).map_err(|m| bad(key, m)),
            }
        };
        let number = |key: &str| -> Result<Option<f64>, LoadError> {
            match attrs.get(key) {
                None => Ok(None),
                Some(v) => numbers::<1>(v).map(|[x]| Some(x)).map_err(|m| bad(key, m)),
            }
        };
        let link = || -> Result<String, LoadError> {
            attrs.get("link").map(str::to_string).ok_or_else(|| {
                self.element_error(pos, item(), format!("<{name}> has no link attribute"))
            })
        };
        Ok(match tag {
            Tag::Origin => {
                let xyz = vector("xyz", [0.0; 3])?;
                let quat = if self.v11 {
                    attrs.get("quat_xyzw")
                } else {
                    None
                };
                Parsed::Origin(match quat {
                    None => Frame::from_xyz_rpy(xyz, vector("rpy", [0.0; 3])?),
                    Some(_) if attrs.get("rpy").is_some() => {
                        return Err(self.element_error(
                            pos,
                            item(),
                            "<origin> has both rpy and quat_xyzw: give one".into(),
                        ));
                    }
                    Some(q) => {
                        let [x, y, z, w] = numbers::<4>(q).map_err(|m| bad("quat_xyzw", m))?;
                        if ![x, y, z, w].iter().all(|v| v.is_finite()) {
                            return Err(self.at(
                                pos,
                                LoadErrorKind::NonFinite {
                                    item: item(),
                                    field: "origin quat_xyzw".into(),
                                },
                            ));
                        }
                        let Some([w, x, y, z]) =
                            jointly_core::frame::normalize_scaled(&[w, x, y, z])
                        else {
                            return Err(self.element_error(
                                pos,
                                item(),
                                "<origin> quat_xyzw is zero".into(),
                            ));
                        };
                        let q = UnitQuaternion::new_unchecked(Quaternion::new(w, x, y, z));
                        Frame::new(
                            *q.to_rotation_matrix().matrix(),
                            Vector3::new(xyz[0], xyz[1], xyz[2]),
                        )
                    }
                })
            }
            Tag::Parent => Parsed::Parent(link()?),
            Tag::Child => Parsed::Child(link()?),
            Tag::Axis => Parsed::Axis(vector("xyz", [1.0, 0.0, 0.0])?),
            Tag::Limit => {
                let limit = RawLimit {
                    lower: number("lower")?,
                    upper: number("upper")?,
                    velocity: number("velocity")?,
                };
                if self.v12 {
                    for (key, v) in [("velocity", limit.velocity), ("effort", number("effort")?)] {
                        if v.is_some_and(|v| v < 0.0) {
                            return Err(self.element_error(
                                pos,
                                item(),
                                format!("<limit> {key} is negative"),
                            ));
                        }
                    }
                }
                Parsed::Limit(limit)
            }
            Tag::Mimic => {
                let Some(source) = attrs.get("joint") else {
                    return Err(self.element_error(
                        pos,
                        item(),
                        "<mimic> has no joint attribute".into(),
                    ));
                };
                Parsed::Mimic(Mimic {
                    joint: source.to_string(),
                    multiplier: number("multiplier")?.unwrap_or(1.0),
                    offset: number("offset")?.unwrap_or(0.0),
                })
            }
        })
    }

    /// The attributes of a tag, unescaped (`&amp;` ...); duplicates and
    /// malformed attributes are errors naming `what()`.
    fn attributes<'e>(
        &self,
        e: &'e BytesStart<'_>,
        pos: usize,
        what: &dyn Fn() -> String,
    ) -> Result<Attrs<'e>, LoadError> {
        let mut out = Vec::new();
        for a in e.attributes() {
            let a = a.map_err(|err| self.xml_error(pos, format!("{}: {err}", what())))?;
            let key = a.key.into_inner();
            let value = a
                .decode_and_unescape_value(self.reader.decoder())
                .map_err(|err| {
                    self.xml_error(
                        pos,
                        format!(
                            "{}: attribute {}: {}",
                            what(),
                            String::from_utf8_lossy(key),
                            one_line(&err.to_string())
                        ),
                    )
                })?;
            out.push((key, value));
        }
        Ok(Attrs(out))
    }

    fn convert_joint(&self, j: RawJoint) -> Result<(Joint, Option<Warning>), LoadError> {
        let item = || format!("joint '{}'", j.name);
        let non_finite = |field: &str| {
            self.at(
                j.pos,
                LoadErrorKind::NonFinite {
                    item: item(),
                    field: field.to_string(),
                },
            )
        };
        if j.parent.is_none() || j.child.is_none() {
            let missing = if j.parent.is_none() {
                "parent"
            } else {
                "child"
            };
            return Err(self.element_error(
                j.pos,
                item(),
                format!("the <{missing} link=\"...\"/> element is missing"),
            ));
        }
        let origin = j.origin.unwrap_or_default();
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !finite(origin.translation.as_slice()) {
            return Err(non_finite("origin xyz"));
        }
        if !finite(origin.rotation.as_slice()) {
            return Err(non_finite("origin rpy"));
        }
        let axis = j.axis.unwrap_or([1.0, 0.0, 0.0]);
        if !finite(&axis) {
            return Err(non_finite("axis"));
        }
        let v12 = self.v12;
        let missing_bound = if v12 { f64::INFINITY } else { 0.0 };
        let (lower, upper, velocity) = match &j.limit {
            Some(l) => (
                l.lower.unwrap_or(-missing_bound),
                l.upper.unwrap_or(missing_bound),
                l.velocity.unwrap_or(if v12 { f64::INFINITY } else { 0.0 }),
            ),
            None => (0.0, 0.0, 0.0),
        };
        if lower.is_nan() || upper.is_nan() {
            return Err(non_finite("limit"));
        }
        if velocity.is_nan() {
            return Err(non_finite("velocity limit"));
        }
        if !v12 && (lower.is_infinite() || upper.is_infinite()) {
            return Err(non_finite("limit"));
        }
        if !v12 && velocity.is_infinite() {
            return Err(non_finite("velocity limit"));
        }
        let velocity = if velocity == 0.0 {
            f64::INFINITY
        } else {
            velocity
        };
        let mut warning = None;
        let limits = match j.kind {
            JointKind::Continuous => Limits {
                velocity,
                ..Limits::UNLIMITED
            },
            JointKind::Revolute | JointKind::Prismatic if lower == 0.0 && upper == 0.0 => {
                warning = Some(Warning::NoLimits {
                    joint: j.name.clone(),
                });
                Limits {
                    velocity,
                    ..Limits::UNLIMITED
                }
            }
            JointKind::Revolute | JointKind::Prismatic => Limits {
                lower,
                upper,
                velocity,
            },
            _ => Limits::UNLIMITED,
        };
        if let Some(m) = &j.mimic
            && !(m.multiplier.is_finite() && m.offset.is_finite())
        {
            return Err(non_finite("mimic multiplier or offset"));
        }
        let joint = Joint {
            name: j.name,
            kind: j.kind,
            parent: j.parent.unwrap_or_default(),
            child: j.child.unwrap_or_default(),
            origin,
            axis: Vector3::new(axis[0], axis[1], axis[2]),
            limits,
            mimic: j.mimic,
        };
        Ok((joint, warning))
    }
}

fn text_outside(root_seen: bool) -> String {
    if root_seen {
        "text after the root element".into()
    } else {
        "text before the root element: not an XML document".into()
    }
}

/// Exactly `N` whitespace-separated numbers.
fn numbers<const N: usize>(text: &str) -> Result<[f64; N], String> {
    let mut out = [0.0; N];
    let mut count = 0;
    for token in text.split_whitespace() {
        let Ok(x) = token.parse::<f64>() else {
            let hint = if token.contains("${") || token.contains("$(") {
                " (a xacro expression: run xacro first)"
            } else {
                ""
            };
            return Err(format!(
                "'{}' is not a number in \"{}\"{hint}",
                names::shown(token),
                names::shown(text)
            ));
        };
        if count < N {
            out[count] = x;
        }
        count += 1;
    }
    if count != N {
        return Err(format!(
            "\"{}\" has {count} numbers, expected {N}",
            names::shown(text)
        ));
    }
    Ok(out)
}

/// Gives a validation error of the core the line of the element it names,
/// and the closest known names when it names an unknown one.
fn locate_core_error(
    e: jointly_core::ModelError,
    text: &str,
    file: &str,
    robot: &Robot,
    link_pos: &[usize],
    joint_pos: &[usize],
) -> LoadError {
    use jointly_core::ModelError as E;
    // The last element of that name (for duplicates: the second one).
    let joint_line = |name: &str| {
        robot
            .joints
            .iter()
            .rposition(|j| j.name == name)
            .and_then(|i| joint_pos.get(i))
            .map(|&p| line_of(text, p))
    };
    let link_line = |name: &str| {
        robot
            .links
            .iter()
            .rposition(|l| l == name)
            .and_then(|i| link_pos.get(i))
            .map(|&p| line_of(text, p))
    };
    let line = match &e {
        E::DuplicateLink(l) | E::LinkCycle(l) => link_line(l),
        E::DuplicateJoint(j)
        | E::ZeroAxis(j)
        | E::MimicCycle(j)
        | E::NonFiniteMimic(j)
        | E::NonFiniteJoint { joint: j, .. }
        | E::InvertedLimits { joint: j, .. }
        | E::OutOfRange { joint: j, .. }
        | E::UnknownLink { joint: j, .. }
        | E::UnknownMimicSource { joint: j, .. } => joint_line(j),
        E::TwoParents { second, .. } => joint_line(second),
        _ => None,
    };
    let kind = match e {
        E::UnknownLink { joint, role, link } => LoadErrorKind::UnknownName {
            closest: names::closest(&link, robot.links.iter().map(String::as_str)).into(),
            context: format!("joint '{joint}' refers to unknown {role} link"),
            name: link,
        },
        E::UnknownMimicSource {
            joint,
            source_joint,
        } => LoadErrorKind::UnknownName {
            closest: names::closest(&source_joint, robot.joints.iter().map(|j| j.name.as_str()))
                .into(),
            context: format!("joint '{joint}' mimics unknown joint"),
            name: source_joint,
        },
        e => LoadErrorKind::from(e),
    };
    LoadError::at(file, line, kind)
}

/// Warns when a revolute or prismatic joint has no limits, and when a mimic
/// joint's own limits do not contain the range of its source mapped through
/// `multiplier · source + offset` (the Robotiq 2F-85 inner fingers:
/// multiplier −1, source 0…0.8, own limits [0, 0.8757]).
fn mimic_range_warnings(robot: &Robot, warnings: &mut Vec<Warning>) {
    let by_name: HashMap<&str, usize> = robot
        .joints
        .iter()
        .enumerate()
        .map(|(i, j)| (j.name.as_str(), i))
        .collect();
    for j in &robot.joints {
        let Some(m) = &j.mimic else { continue };
        let Some(src) = by_name.get(m.joint.as_str()).map(|&i| &robot.joints[i]) else {
            continue;
        };
        if !j.kind.is_movable() || !src.kind.is_movable() {
            continue;
        }
        if !(j.limits.is_bounded() && src.limits.is_bounded()) {
            continue;
        }
        let a = m.multiplier * src.limits.lower + m.offset;
        let b = m.multiplier * src.limits.upper + m.offset;
        let (lo, hi) = (a.min(b), a.max(b));
        let tol = 1e-9;
        if lo < j.limits.lower - tol || hi > j.limits.upper + tol {
            let angular = j.kind.is_angular();
            warnings.push(Warning::MimicLimitsContradict {
                joint: j.name.clone(),
                source: m.joint.clone(),
                multiplier: m.multiplier,
                offset: m.offset,
                source_range: Range {
                    lower: src.limits.lower,
                    upper: src.limits.upper,
                    angular: src.kind.is_angular(),
                },
                own: Range {
                    lower: j.limits.lower,
                    upper: j.limits.upper,
                    angular,
                },
                implied: Range {
                    lower: lo,
                    upper: hi,
                    angular,
                },
            });
        }
    }
}
