//! The `kind`s a `[[constraint]]` of a model file can have: one parse
//! function per kind in a table. The built-ins are `mirror`, `linear` and
//! `polynomial`; a user crate registers its own [`JointEquality`] under a new
//! kind name, so "URDF + TOML, no Rust" extends to "URDF + TOML + one trait
//! impl".
//!
//! # Examples
//! A kind `double` (θ_joint = 2·θ_of), registered and loaded:
//! ```
//! use jointly_core::constraint::Linear;
//! use jointly_urdf::{ConstraintKinds, LoadOptions, load_model_str_with};
//! let mut kinds = ConstraintKinds::builtin();
//! kinds.register("double", &["of"], |ctx, entry| {
//!     let of = ctx.joint(entry, "of")?;
//!     let c = Linear::new(ctx.chain(), ctx.dependent(), &[(of, 2.0)], 0.0)
//!         .map_err(|e| ctx.core_error(entry, "of", e))?;
//!     Ok(Box::new(c))
//! })?;
//! let urdf = r#"<robot name="r"><link name="a"/><link name="b"/><link name="c"/>
//!   <joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
//!     <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
//!   <joint name="j2" type="revolute"><parent link="b"/><child link="c"/>
//!     <limit lower="-2" upper="2" effort="1" velocity="1"/></joint></robot>"#;
//! let dir = std::env::temp_dir().join(format!("jointly-kinds-{}", std::process::id()));
//! std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
//! std::fs::write(dir.join("r.urdf"), urdf).map_err(|e| e.to_string())?;
//! let toml = "urdf = \"r.urdf\"\ntip = \"c\"\n[[constraint]]\nkind = \"double\"\njoint = \"j2\"\nof = \"j1\"\n";
//! let loaded = load_model_str_with(toml, "m.toml", &dir, &LoadOptions::default(), &kinds)?;
//! assert_eq!(loaded.model.constraints().len(), 1);
//! # std::fs::remove_dir_all(&dir).ok();
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::fmt;

use jointly_core::constraint::{
    Elevation, Input, JointEquality, Linear, Mirror, Polynomial, Units,
};
use jointly_core::{Chain, JointKind, ModelError, Robot};

use crate::entry::Entry;
use crate::error::{LoadError, LoadErrorKind};

/// A parse function: the context (chain, dependent joint) and the
/// `[[constraint]]` entry to a constraint.
pub type ConstraintParser = Box<
    dyn Fn(&ConstraintContext<'_>, &Entry<'_>) -> Result<Box<dyn JointEquality>, LoadError>
        + Send
        + Sync,
>;

struct Kind {
    name: String,
    keys: Vec<String>,
    parse: ConstraintParser,
}

/// The table of constraint kinds a loader knows.
pub struct ConstraintKinds {
    kinds: Vec<Kind>,
}

impl fmt::Debug for ConstraintKinds {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list().entries(self.names()).finish()
    }
}

impl Default for ConstraintKinds {
    fn default() -> Self {
        Self::builtin()
    }
}

/// Keys every `[[constraint]]` has, whatever its kind.
const COMMON: [&str; 2] = ["kind", "joint"];

/// A kind could not be registered.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("constraint kind '{kind}': {message}")]
pub struct RegisterError {
    /// The kind name.
    pub kind: String,
    /// Why.
    pub message: String,
}

impl ConstraintKinds {
    /// The built-in kinds: `mirror`, `linear`, `polynomial`.
    pub fn builtin() -> Self {
        let mut k = Self { kinds: Vec::new() };
        k.push("mirror", &["of"], Box::new(parse_mirror));
        k.push("linear", &["sources", "offset"], Box::new(parse_linear));
        k.push(
            "polynomial",
            &["units", "coefficients", "input"],
            Box::new(parse_polynomial),
        );
        k
    }

    fn push(&mut self, name: &str, keys: &[&str], parse: ConstraintParser) {
        self.kinds.push(Kind {
            name: name.to_string(),
            keys: keys.iter().map(|k| k.to_string()).collect(),
            parse,
        });
    }

    /// Registers a kind whose `[[constraint]]` tables may hold `keys`
    /// (besides `kind` and `joint`), parsed by `parse`.
    ///
    /// # Errors
    /// The name is taken, empty, or a key repeats `kind`/`joint`.
    pub fn register(
        &mut self,
        name: &str,
        keys: &[&str],
        parse: impl Fn(&ConstraintContext<'_>, &Entry<'_>) -> Result<Box<dyn JointEquality>, LoadError>
        + Send
        + Sync
        + 'static,
    ) -> Result<(), RegisterError> {
        let err = |message: &str| RegisterError {
            kind: name.to_string(),
            message: message.to_string(),
        };
        if name.trim().is_empty() {
            return Err(err("the name is empty"));
        }
        if self.kinds.iter().any(|k| k.name == name) {
            return Err(err("a kind of that name is registered already"));
        }
        if keys.iter().any(|k| COMMON.contains(k)) {
            return Err(err("'kind' and 'joint' are common to every kind"));
        }
        self.push(name, keys, Box::new(parse));
        Ok(())
    }

    /// The kind names, in registration order.
    pub fn names(&self) -> Vec<&str> {
        self.kinds.iter().map(|k| k.name.as_str()).collect()
    }

    fn expected(&self) -> String {
        let names: Vec<String> = self.kinds.iter().map(|k| format!("'{}'", k.name)).collect();
        match names.split_last() {
            Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
            Some((last, _)) => last.clone(),
            None => String::new(),
        }
    }

    /// Parses one `[[constraint]]`: returns the constraint and the name of
    /// its dependent joint.
    pub(crate) fn parse(
        &self,
        chain: &Chain,
        robot: &Robot,
        entry: &Entry<'_>,
    ) -> Result<(Box<dyn JointEquality>, String), LoadError> {
        let missing = |key: &str, context: String| {
            entry.error(
                None,
                LoadErrorKind::MissingKey {
                    key: key.into(),
                    context,
                },
            )
        };
        let Some((kind, kind_line)) = entry.str("kind")? else {
            return Err(missing("kind", " in [[constraint]]".into()));
        };
        let Some((joint, joint_line)) = entry.str("joint")? else {
            return Err(missing(
                "joint",
                format!(" in [[constraint]] of kind '{kind}'"),
            ));
        };
        let item = format!("constraint on joint '{joint}'");
        let Some(k) = self.kinds.iter().find(|k| k.name == kind) else {
            return Err(entry.error_at(
                kind_line,
                LoadErrorKind::UnknownValue {
                    what: "constraint kind",
                    value: kind.into(),
                    expected: self.expected(),
                },
            ));
        };
        for (key, line) in entry.keys() {
            if COMMON.contains(&key) || k.keys.iter().any(|x| x == key) {
                continue;
            }
            if self.kinds.iter().any(|o| o.keys.iter().any(|x| x == key)) {
                return Err(entry.error_at(
                    line,
                    LoadErrorKind::KeyNotAllowed {
                        key: key.into(),
                        context: format!(" for kind '{kind}' ({item})"),
                    },
                ));
            }
            let mut allowed: Vec<&str> = COMMON.to_vec();
            allowed.extend(k.keys.iter().map(String::as_str));
            return Err(entry.error_at(
                line,
                LoadErrorKind::Toml(format!(
                    "unknown key '{key}' (a '{kind}' constraint has {})",
                    allowed
                        .iter()
                        .map(|a| format!("'{a}'"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )),
            ));
        }
        let ctx = ConstraintContext {
            chain,
            robot,
            dependent: joint,
            kind,
            item,
        };
        ctx.check_joint(entry, joint, joint_line)?;
        let c = (k.parse)(&ctx, entry)?;
        Ok((c, joint.to_string()))
    }
}

/// What a constraint parser gets besides its entry: the chain to build the
/// constraint on, the dependent joint (the entry's `joint`, already checked)
/// and helpers that check names and format errors.
#[derive(Debug)]
pub struct ConstraintContext<'a> {
    chain: &'a Chain,
    robot: &'a Robot,
    dependent: &'a str,
    kind: &'a str,
    item: String,
}

impl<'a> ConstraintContext<'a> {
    /// The chain the constraint is built on.
    pub fn chain(&self) -> &'a Chain {
        self.chain
    }

    /// The dependent joint's name (the entry's `joint`, checked to be a
    /// movable joint on the chain).
    pub fn dependent(&self) -> &'a str {
        self.dependent
    }

    /// `constraint on joint '<dependent>'`, for messages.
    pub fn item(&self) -> &str {
        &self.item
    }

    /// The error "missing key" for `key` of this constraint.
    pub fn missing(&self, entry: &Entry<'_>, key: &str) -> LoadError {
        entry.error(
            None,
            LoadErrorKind::MissingKey {
                key: key.into(),
                context: format!(" in {} (kind '{}')", self.item, self.kind),
            },
        )
    }

    /// A core error (from a constraint's constructor) at the line of `key`.
    pub fn core_error(&self, entry: &Entry<'_>, key: &str, e: ModelError) -> LoadError {
        entry.error(Some(key), LoadErrorKind::from(e))
    }

    /// The joint named by string key `key` (required), checked to be a
    /// movable joint on the chain.
    ///
    /// # Errors
    /// Missing key, wrong type, unknown joint (with the closest names), a
    /// fixed joint, a joint off the chain.
    pub fn joint(&self, entry: &Entry<'a>, key: &str) -> Result<&'a str, LoadError> {
        let Some((name, line)) = entry.str(key)? else {
            return Err(self.missing(entry, key));
        };
        self.check_joint(entry, name, line)?;
        Ok(name)
    }

    /// Checks a joint name given at `line`: it exists, is movable and on the
    /// chain.
    ///
    /// # Errors
    /// As [`ConstraintContext::joint`].
    pub fn check_joint(&self, entry: &Entry<'_>, name: &str, line: usize) -> Result<(), LoadError> {
        check_joint(self.robot, self.chain, name).map_err(|kind| entry.error_at(line, kind))
    }

    /// The link named by string key `key` (required), checked to be on the
    /// chain.
    ///
    /// # Errors
    /// Missing key, wrong type, unknown link, a link off the chain.
    pub fn link(&self, entry: &Entry<'a>, key: &str) -> Result<&'a str, LoadError> {
        let Some((name, line)) = entry.str(key)? else {
            return Err(self.missing(entry, key));
        };
        check_link(self.robot, self.chain, name).map_err(|kind| entry.error_at(line, kind))?;
        Ok(name)
    }
}

/// A joint used by a model file: it exists, is movable and on the chain.
pub(crate) fn check_joint(robot: &Robot, chain: &Chain, n: &str) -> Result<(), LoadErrorKind> {
    let Some(j) = robot.joint(n) else {
        let joints = robot.joints.iter().map(|j| j.name.as_str());
        return Err(crate::model_file::unknown_name("unknown joint", n, joints));
    };
    match &j.kind {
        JointKind::Fixed => {
            return Err(LoadErrorKind::Invalid(format!(
                "joint '{n}' is a fixed joint: it cannot take part in a constraint"
            )));
        }
        JointKind::Unsupported(k) => {
            return Err(LoadErrorKind::Invalid(format!(
                "joint '{n}' is a {k} joint: it cannot take part in a constraint"
            )));
        }
        _ => {}
    }
    if !chain.joints().iter().any(|cj| cj.name == n) {
        return Err(LoadErrorKind::Invalid(format!(
            "joint '{n}' is not on the chain '{}' -> '{}'",
            chain.base(),
            chain.tips().join("', '")
        )));
    }
    Ok(())
}

/// A link used by a model file: it exists and is on the chain.
pub(crate) fn check_link(robot: &Robot, chain: &Chain, n: &str) -> Result<(), LoadErrorKind> {
    if !robot.links.iter().any(|l| l == n) {
        let links = robot.links.iter().map(String::as_str);
        return Err(crate::model_file::unknown_name("unknown link", n, links));
    }
    if chain.link_id(n).is_none() {
        return Err(LoadErrorKind::Invalid(format!(
            "link '{n}' is not on the chain '{}' -> '{}'",
            chain.base(),
            chain.tips().join("', '")
        )));
    }
    Ok(())
}

fn parse_mirror(
    ctx: &ConstraintContext<'_>,
    entry: &Entry<'_>,
) -> Result<Box<dyn JointEquality>, LoadError> {
    let of = ctx.joint(entry, "of")?;
    let c = Mirror::new(ctx.chain(), ctx.dependent(), of)
        .map_err(|e| ctx.core_error(entry, "joint", e))?;
    Ok(Box::new(c))
}

fn parse_linear(
    ctx: &ConstraintContext<'_>,
    entry: &Entry<'_>,
) -> Result<Box<dyn JointEquality>, LoadError> {
    let Some(sources) = entry.tables("sources")? else {
        return Err(ctx.missing(entry, "sources"));
    };
    let mut terms: Vec<(&str, f64)> = Vec::with_capacity(sources.len());
    for s in &sources {
        for (key, line) in s.keys() {
            if key != "joint" && key != "multiplier" {
                return Err(s.error_at(
                    line,
                    LoadErrorKind::Toml(format!(
                        "unknown key '{key}' (a source has 'joint', 'multiplier')"
                    )),
                ));
            }
        }
        let Some((joint, line)) = s.str("joint")? else {
            return Err(s.error(
                None,
                LoadErrorKind::MissingKey {
                    key: "joint".into(),
                    context: format!(" in a source of the {}", ctx.item()),
                },
            ));
        };
        ctx.check_joint(s, joint, line)?;
        let m = s.number("multiplier", ctx.item())?.map_or(1.0, |n| n.value);
        terms.push((joint, m));
    }
    let offset = entry.number("offset", ctx.item())?.map_or(0.0, |n| n.value);
    let c = Linear::new(ctx.chain(), ctx.dependent(), &terms, offset)
        .map_err(|e| ctx.core_error(entry, "joint", e))?;
    Ok(Box::new(c))
}

fn parse_polynomial(
    ctx: &ConstraintContext<'_>,
    entry: &Entry<'_>,
) -> Result<Box<dyn JointEquality>, LoadError> {
    let item = ctx.item();
    let units = match entry.str("units")? {
        None => {
            return Err(entry.error(
                None,
                LoadErrorKind::Invalid(format!(
                    "units missing in {item}: write units = \"deg\" or units = \"rad\""
                )),
            ));
        }
        Some(("deg", _)) => Units::Degrees,
        Some(("rad", _)) => Units::Radians,
        Some((other, line)) => {
            return Err(entry.error_at(
                line,
                LoadErrorKind::UnknownValue {
                    what: "units",
                    value: other.into(),
                    expected: "'deg' or 'rad'".into(),
                },
            ));
        }
    };
    let coefficients = match entry.numbers("coefficients", item)? {
        Some((c, _)) if !c.is_empty() => c,
        Some((_, line)) => {
            return Err(entry.error_at(
                line,
                LoadErrorKind::Invalid(format!(
                    "missing coefficients in {item}: the list is empty"
                )),
            ));
        }
        None => {
            return Err(entry.error(
                None,
                LoadErrorKind::Invalid(format!("missing coefficients in {item}")),
            ));
        }
    };
    let Some(input) = entry.table("input")? else {
        return Err(ctx.missing(entry, "input"));
    };
    let input = parse_input(ctx, &input)?;
    let c = Polynomial::new(ctx.chain(), ctx.dependent(), &coefficients, units, input)
        .map_err(|e| ctx.core_error(entry, "joint", e))?;
    Ok(Box::new(c))
}

fn parse_input(ctx: &ConstraintContext<'_>, input: &Entry<'_>) -> Result<Input, LoadError> {
    let item = ctx.item();
    let missing = |key: &str| {
        input.error(
            None,
            LoadErrorKind::MissingKey {
                key: key.into(),
                context: format!(" in the input of the {item}"),
            },
        )
    };
    let Some((kind, kind_line)) = input.str("kind")? else {
        return Err(missing("kind"));
    };
    let allowed: &[&str] = match kind {
        "joint" => &["kind", "joint"],
        "elevation" => &["kind", "from", "to", "reference"],
        other => {
            return Err(input.error_at(
                kind_line,
                LoadErrorKind::UnknownValue {
                    what: "input kind",
                    value: other.into(),
                    expected: "'joint' or 'elevation'".into(),
                },
            ));
        }
    };
    for (key, line) in input.keys() {
        if allowed.contains(&key) {
            continue;
        }
        let known = ["kind", "joint", "from", "to", "reference"].contains(&key);
        return Err(input.error_at(
            line,
            if known {
                LoadErrorKind::KeyNotAllowed {
                    key: key.into(),
                    context: format!(" for input kind '{kind}' ({item})"),
                }
            } else {
                LoadErrorKind::Toml(format!(
                    "unknown key '{key}' (an input has 'kind', 'joint', 'from', 'to', 'reference')"
                ))
            },
        ));
    }
    match kind {
        "joint" => {
            let Some((j, line)) = input.str("joint")? else {
                return Err(missing("joint"));
            };
            ctx.check_joint(input, j, line)?;
            Input::joint(ctx.chain(), j).map_err(|e| input.error_at(line, LoadErrorKind::from(e)))
        }
        _ => {
            let (Some(_), Some(_)) = (input.str("from")?, input.str("to")?) else {
                return Err(missing(if input.has("from") { "to" } else { "from" }));
            };
            let Some((r, r_line)) = input.numbers("reference", item)? else {
                return Err(missing("reference"));
            };
            let from = ctx.link(input, "from")?;
            let to = ctx.link(input, "to")?;
            if r.len() != 3 {
                return Err(input.error_at(
                    r_line,
                    LoadErrorKind::Invalid(format!(
                        "reference direction of the {item} has {} values, expected 3",
                        r.len()
                    )),
                ));
            }
            let v = [r[0], r[1], r[2]];
            if v.iter().all(|x| *x == 0.0) {
                return Err(input.error_at(
                    r_line,
                    LoadErrorKind::Invalid(format!(
                        "zero reference direction [{}, {}, {}] in the input of the {item}",
                        v[0], v[1], v[2]
                    )),
                ));
            }
            let e = Elevation::new(ctx.chain(), from, to, v)
                .map_err(|e| input.error(Some("from"), LoadErrorKind::from(e)))?;
            Ok(Input::Elevation(e))
        }
    }
}
