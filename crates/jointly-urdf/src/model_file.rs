//! The model file (TOML): a URDF, a chain, a task, a home posture and the
//! joint equality constraints. Every table denies unknown keys; every error
//! names the file, the line and the item.
//!
//! ```toml
//! name = "arm"
//! urdf = "arm.urdf"        # relative to this file
//! base = "base_link"       # optional, default: the URDF root
//! tip = "tool"
//! task = "position"        # position | pose (default position)
//! mimic = "constraint"     # constraint | eliminate (default constraint)
//!
//! [home]                   # joint = rad; unlisted joints 0
//! j1 = 0.3
//!
//! [[constraint]]
//! kind = "mirror"          # j2v = -j2
//! joint = "j2v"
//! of = "j2"
//!
//! [[constraint]]
//! kind = "linear"          # j4 = Σ multiplier·source + offset
//! joint = "j4"
//! sources = [{ joint = "j2", multiplier = -1.0 }, { joint = "j3", multiplier = -1.0 }]
//! offset = 0.0
//!
//! [[constraint]]
//! kind = "polynomial"      # joint = Σ coefficients[k]·u^k, in `units`
//! joint = "j1"
//! units = "deg"            # deg | rad, required
//! coefficients = [0.0, 0.085, 0.0036]
//! input = { kind = "elevation", from = "gh", to = "elbow", reference = [0, 0, -1] }
//! # or input = { kind = "joint", joint = "j3" }
//! ```
//!
//! In `mimic = "constraint"` mode every URDF `<mimic>` joint on the chain
//! whose source is on the chain becomes a `Linear` constraint (named after
//! the mimic joint), placed before the file's constraints.

use std::collections::{BTreeMap, HashMap};

use jointly_core::constraint::{
    Elevation, Input, JointEquality, Linear, Mirror, Polynomial, Units,
};
use jointly_core::{
    Chain, ConstraintSet, JointKind, MimicMode, Model, Robot, Task, TaskKind, Warning,
};
use serde::Deserialize;
use toml::Spanned;

use crate::error::{LoadError, LoadErrorKind, line_of, one_line};
use crate::load::LoadOptions;
use crate::urdf::UrdfRobot;

type S<T> = Spanned<T>;

/// The model file as written (spans kept for error lines).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawModel {
    name: Option<S<String>>,
    urdf: Option<S<String>>,
    base: Option<S<String>>,
    tip: Option<S<String>>,
    task: Option<S<String>>,
    mimic: Option<S<String>>,
    home: Option<BTreeMap<S<String>, S<f64>>>,
    #[serde(default)]
    constraint: Vec<S<RawConstraint>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConstraint {
    kind: Option<S<String>>,
    joint: Option<S<String>>,
    of: Option<S<String>>,
    sources: Option<S<Vec<RawSource>>>,
    offset: Option<S<f64>>,
    units: Option<S<String>>,
    coefficients: Option<S<Vec<S<f64>>>>,
    input: Option<S<RawInput>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSource {
    joint: S<String>,
    multiplier: Option<S<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawInput {
    kind: Option<S<String>>,
    joint: Option<S<String>>,
    from: Option<S<String>>,
    to: Option<S<String>>,
    reference: Option<S<Vec<S<f64>>>>,
}

/// Parses the TOML text; `file` names it in errors.
pub(crate) fn parse(text: &str, file: &str) -> Result<RawModel, LoadError> {
    if text.trim().is_empty() {
        return Err(LoadError::new(file, LoadErrorKind::Empty));
    }
    toml::from_str::<RawModel>(text).map_err(|e| {
        let line = e.span().map(|s| line_of(text, s.start));
        let mut msg = toml_message(e.message());
        if let Some(span) = e.span() {
            name_the_culprit(&mut msg, text, span);
        }
        LoadError::at(file, line, LoadErrorKind::Toml(msg))
    })
}

/// Adds the key (duplicate keys) or the offending line (wrong types, syntax)
/// to a TOML message that does not name anything yet.
fn name_the_culprit(msg: &mut String, text: &str, span: std::ops::Range<usize>) {
    if msg.contains('\'') {
        return;
    }
    if msg == "duplicate key"
        && let Some(key) = text.get(span.clone()).map(str::trim)
        && !key.is_empty()
    {
        *msg = format!("duplicate key '{}'", key.trim_matches('"'));
        return;
    }
    let start = text
        .get(..span.start.min(text.len()))
        .and_then(|t| t.rfind('\n'))
        .map_or(0, |i| i + 1);
    let Some(rest) = text.get(start..) else {
        return;
    };
    let src = rest.lines().next().unwrap_or("").trim();
    if !src.is_empty() {
        let short: String = src.chars().take(60).collect();
        let dots = if short.len() < src.len() { "…" } else { "" };
        msg.push_str(&format!(" in `{short}{dots}`"));
    }
}

/// Rewrites serde's wording (`unknown field `x``) in the file's terms.
fn toml_message(m: &str) -> String {
    let m = one_line(m);
    if let Some(rest) = m.strip_prefix("unknown field `")
        && let Some((key, tail)) = rest.split_once('`')
    {
        let tail = tail.trim_start_matches(',').trim().replace("field", "key");
        return format!("unknown key '{key}' ({tail})");
    }
    if let Some(rest) = m.strip_prefix("missing field `")
        && let Some((key, tail)) = rest.split_once('`')
    {
        return format!("missing key '{key}'{tail}");
    }
    m
}

impl RawModel {
    /// The `urdf` key and its line.
    pub(crate) fn urdf(&self) -> Option<&S<String>> {
        self.urdf.as_ref()
    }
}

/// Builds the model from the parsed file and its URDF.
pub(crate) struct Builder<'a> {
    pub text: &'a str,
    pub file: &'a str,
    pub urdf: &'a UrdfRobot,
    pub options: &'a LoadOptions,
}

/// Where a dependent joint was made dependent (for "dependent twice").
struct Origin {
    what: String,
    line: Option<usize>,
}

impl Builder<'_> {
    fn line<T>(&self, s: &S<T>) -> Option<usize> {
        Some(line_of(self.text, s.span().start))
    }

    fn err<T>(&self, at: Option<&S<T>>, kind: LoadErrorKind) -> LoadError {
        LoadError::at(self.file, at.and_then(|s| self.line(s)), kind)
    }

    fn err_line(&self, line: Option<usize>, kind: LoadErrorKind) -> LoadError {
        LoadError::at(self.file, line, kind)
    }

    fn robot(&self) -> &Robot {
        &self.urdf.robot
    }

    /// Checks a joint name used by a constraint: it exists, is movable and on
    /// the chain.
    fn check_joint(&self, chain: &Chain, name: &S<String>) -> Result<(), LoadError> {
        let n = name.get_ref();
        let Some(j) = self.robot().joint(n) else {
            return Err(self.err(Some(name), LoadErrorKind::UnknownJoint(n.clone())));
        };
        match &j.kind {
            JointKind::Fixed => {
                return Err(self.err(
                    Some(name),
                    LoadErrorKind::Invalid(format!(
                        "joint '{n}' is a fixed joint: it cannot take part in a constraint"
                    )),
                ));
            }
            JointKind::Unsupported(k) => {
                return Err(self.err(
                    Some(name),
                    LoadErrorKind::Invalid(format!(
                        "joint '{n}' is a {k} joint: it cannot take part in a constraint"
                    )),
                ));
            }
            _ => {}
        }
        if !chain.joints().iter().any(|cj| &cj.name == n) {
            return Err(self.err(
                Some(name),
                LoadErrorKind::Invalid(format!(
                    "joint '{n}' is not on the chain '{}' -> '{}'",
                    chain.base(),
                    chain.tip()
                )),
            ));
        }
        Ok(())
    }

    fn check_link(&self, chain: &Chain, name: &S<String>) -> Result<(), LoadError> {
        let n = name.get_ref();
        if !self.robot().links.iter().any(|l| l == n) {
            return Err(self.err(Some(name), LoadErrorKind::UnknownLink(n.clone())));
        }
        if chain.link_id(n).is_none() {
            return Err(self.err(
                Some(name),
                LoadErrorKind::Invalid(format!(
                    "link '{n}' is not on the chain '{}' -> '{}'",
                    chain.base(),
                    chain.tip()
                )),
            ));
        }
        Ok(())
    }

    fn finite(&self, v: &S<f64>, item: &str, key: &str) -> Result<f64, LoadError> {
        let x = *v.get_ref();
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.err(
                Some(v),
                LoadErrorKind::NonFinite {
                    item: item.to_string(),
                    field: format!("value for key '{key}'"),
                },
            ))
        }
    }

    /// Builds the model; returns it with the load warnings included.
    pub(crate) fn build(&self, raw: &RawModel) -> Result<Model, LoadError> {
        let opt = self.options;
        // Chain.
        let (tip, tip_line) = match (&opt.tip, &raw.tip) {
            (Some(t), _) => (t.as_str(), None),
            (None, Some(t)) => (t.get_ref().as_str(), self.line(t)),
            (None, None) => {
                return Err(self.err_line(
                    None,
                    LoadErrorKind::MissingKey {
                        key: "tip".into(),
                        context: String::new(),
                    },
                ));
            }
        };
        let (base, base_line) = match (&opt.base, &raw.base) {
            (Some(b), _) => (Some(b.as_str()), None),
            (None, Some(b)) => (Some(b.get_ref().as_str()), self.line(b)),
            (None, None) => (None, None),
        };
        let task = match (&opt.task, &raw.task) {
            (Some(t), _) => *t,
            (None, Some(t)) => match t.get_ref().as_str() {
                "position" => TaskKind::Position,
                "pose" => TaskKind::Pose,
                "orientation" => TaskKind::Orientation,
                other => {
                    return Err(self.err(
                        Some(t),
                        unknown("task", other, "'position', 'orientation' or 'pose'"),
                    ));
                }
            },
            (None, None) => TaskKind::Position,
        };
        let mode = match (&opt.mimic, &raw.mimic) {
            (Some(m), _) => *m,
            (None, Some(m)) => match m.get_ref().as_str() {
                "constraint" => MimicMode::Constraint,
                "eliminate" => MimicMode::Eliminate,
                other => {
                    return Err(self.err(
                        Some(m),
                        unknown("mimic", other, "'constraint' or 'eliminate'"),
                    ));
                }
            },
            (None, None) => MimicMode::Constraint,
        };
        let chain = self.robot().chain(base, tip, mode).map_err(|e| {
            let line = match &e {
                jointly_core::ModelError::UnknownChainLink { role: "base", .. } => base_line,
                _ => tip_line,
            };
            self.err_line(line, LoadErrorKind::from(e))
        })?;

        let mut warnings = chain_warnings(self.urdf, &chain);

        // Constraints: URDF mimics first, then the file's.
        let mut items: Vec<Box<dyn JointEquality>> = Vec::new();
        let mut lines: Vec<Option<usize>> = Vec::new();
        let mut owners: HashMap<String, Origin> = HashMap::new();
        if mode == MimicMode::Constraint {
            for cj in chain.joints() {
                let Some(m) = &cj.mimic else { continue };
                if !chain.joints().iter().any(|o| o.name == m.joint) {
                    continue;
                }
                let c = Linear::new(&chain, &cj.name, &[(&m.joint, m.multiplier)], m.offset)
                    .map_err(|e| self.err_line(None, LoadErrorKind::from(e)))?;
                owners.insert(
                    cj.name.clone(),
                    Origin {
                        what: format!("its URDF <mimic> of '{}'", m.joint),
                        line: None,
                    },
                );
                items.push(Box::new(c));
                lines.push(None);
            }
        }
        for rc in &raw.constraint {
            let line = self.line(rc);
            let (c, dep) = self.constraint(&chain, rc.get_ref(), line)?;
            let what = match line {
                Some(l) => format!("the [[constraint]] at line {l}"),
                None => "a [[constraint]]".to_string(),
            };
            if let Some(prev) = owners.get(&dep) {
                let first = match prev.line {
                    Some(l) if prev.what.starts_with("the [[constraint]]") => {
                        format!("the [[constraint]] at line {l}")
                    }
                    _ => prev.what.clone(),
                };
                return Err(self.err_line(
                    line,
                    LoadErrorKind::Invalid(format!(
                        "joint '{dep}' is made dependent twice: by {first} and by {what}"
                    )),
                ));
            }
            owners.insert(dep, Origin { what, line });
            items.push(c);
            lines.push(line);
        }
        let dependents: Vec<String> = items.iter().map(|c| c.name().to_string()).collect();
        let constraints = ConstraintSet::new(&chain, items).map_err(|e| {
            let line = match &e {
                jointly_core::ModelError::ConstraintCycle(names) => names
                    .first()
                    .and_then(|first| dependents.iter().position(|d| d == first))
                    .and_then(|k| lines[k]),
                _ => None,
            };
            self.err_line(line, LoadErrorKind::from(e))
        })?;

        // Home: the default rule (0 within the limits, else mid-range) for
        // every joint the file does not list.
        let mut home: Vec<f64> = chain
            .limits()
            .iter()
            .map(jointly_core::model::default_home_value)
            .collect();
        if let Some(h) = &raw.home {
            for (name, value) in h {
                let n = name.get_ref();
                let v = self.finite(value, "[home]", n)?;
                self.check_joint(&chain, name)?;
                match chain.variable_index(n) {
                    Some(i) => home[i] = v,
                    None => warnings.push(Warning::HomeValueIgnored {
                        joint: n.clone(),
                        reason: "it is an eliminated mimic joint",
                    }),
                }
            }
        }
        let name = raw
            .name
            .as_ref()
            .map(|n| n.get_ref().clone())
            .unwrap_or_else(|| self.robot().name.clone());
        let tip_name = chain.tip().to_string();
        let task = Task::link_task(task, &tip_name)
            .map_err(|e| self.err_line(None, LoadErrorKind::from(e)))?;
        let mut builder = Model::builder(chain)
            .name(&name)
            .without_mimic_constraints()
            .constraint_set(constraints)
            .task(task)
            .home(home);
        for w in warnings {
            builder = builder.warning(w);
        }
        builder
            .build()
            .map_err(|e| self.err_line(None, LoadErrorKind::from(e)))
    }

    /// One `[[constraint]]`: returns it and its dependent joint name.
    fn constraint(
        &self,
        chain: &Chain,
        rc: &RawConstraint,
        line: Option<usize>,
    ) -> Result<(Box<dyn JointEquality>, String), LoadError> {
        let missing = |key: &str, context: String| {
            self.err_line(
                line,
                LoadErrorKind::MissingKey {
                    key: key.into(),
                    context,
                },
            )
        };
        let Some(kind) = &rc.kind else {
            return Err(missing("kind", " in [[constraint]]".into()));
        };
        let Some(joint) = &rc.joint else {
            return Err(missing(
                "joint",
                format!(" in [[constraint]] of kind '{}'", kind.get_ref()),
            ));
        };
        let dep = joint.get_ref().clone();
        let item = format!("constraint on joint '{dep}'");
        let allowed: &[&str] = match kind.get_ref().as_str() {
            "mirror" => &["of"],
            "linear" => &["sources", "offset"],
            "polynomial" => &["units", "coefficients", "input"],
            other => {
                return Err(self.err(
                    Some(kind),
                    unknown(
                        "constraint kind",
                        other,
                        "'mirror', 'linear' or 'polynomial'",
                    ),
                ));
            }
        };
        let present: [(&str, Option<usize>); 6] = [
            ("of", rc.of.as_ref().and_then(|s| self.line(s))),
            ("sources", rc.sources.as_ref().and_then(|s| self.line(s))),
            ("offset", rc.offset.as_ref().and_then(|s| self.line(s))),
            ("units", rc.units.as_ref().and_then(|s| self.line(s))),
            (
                "coefficients",
                rc.coefficients.as_ref().and_then(|s| self.line(s)),
            ),
            ("input", rc.input.as_ref().and_then(|s| self.line(s))),
        ];
        for (key, at) in present {
            if at.is_some() && !allowed.contains(&key) {
                return Err(self.err_line(
                    at,
                    LoadErrorKind::KeyNotAllowed {
                        key: key.into(),
                        context: format!(" for kind '{}' ({item})", kind.get_ref()),
                    },
                ));
            }
        }
        self.check_joint(chain, joint)?;
        let core = |e: jointly_core::ModelError| self.err(Some(joint), LoadErrorKind::from(e));
        let c: Box<dyn JointEquality> = match kind.get_ref().as_str() {
            "mirror" => {
                let Some(of) = &rc.of else {
                    return Err(missing("of", format!(" in {item} (kind 'mirror')")));
                };
                self.check_joint(chain, of)?;
                Box::new(Mirror::new(chain, &dep, of.get_ref()).map_err(core)?)
            }
            "linear" => {
                let Some(sources) = &rc.sources else {
                    return Err(missing("sources", format!(" in {item} (kind 'linear')")));
                };
                let mut terms = Vec::new();
                for s in sources.get_ref() {
                    self.check_joint(chain, &s.joint)?;
                    let m = match &s.multiplier {
                        Some(m) => self.finite(m, &item, "multiplier")?,
                        None => 1.0,
                    };
                    terms.push((s.joint.get_ref().as_str(), m));
                }
                let offset = match &rc.offset {
                    Some(o) => self.finite(o, &item, "offset")?,
                    None => 0.0,
                };
                Box::new(Linear::new(chain, &dep, &terms, offset).map_err(core)?)
            }
            _ => {
                let units = match &rc.units {
                    None => {
                        return Err(self.err_line(
                            line,
                            LoadErrorKind::Invalid(format!(
                                "units missing in {item}: write units = \"deg\" or units = \"rad\""
                            )),
                        ));
                    }
                    Some(u) => match u.get_ref().as_str() {
                        "deg" => Units::Degrees,
                        "rad" => Units::Radians,
                        other => {
                            return Err(
                                self.err(Some(u), unknown("units", other, "'deg' or 'rad'"))
                            );
                        }
                    },
                };
                let coefficients = match &rc.coefficients {
                    Some(c) if !c.get_ref().is_empty() => c
                        .get_ref()
                        .iter()
                        .map(|v| self.finite(v, &item, "coefficients"))
                        .collect::<Result<Vec<f64>, _>>()?,
                    Some(c) => {
                        return Err(self.err(
                            Some(c),
                            LoadErrorKind::Invalid(format!(
                                "missing coefficients in {item}: the list is empty"
                            )),
                        ));
                    }
                    None => {
                        return Err(self.err_line(
                            line,
                            LoadErrorKind::Invalid(format!("missing coefficients in {item}")),
                        ));
                    }
                };
                let Some(input) = &rc.input else {
                    return Err(missing("input", format!(" in {item} (kind 'polynomial')")));
                };
                let input = self.input(chain, input, &item)?;
                Box::new(Polynomial::new(chain, &dep, &coefficients, units, input).map_err(core)?)
            }
        };
        Ok((c, dep))
    }

    fn input(&self, chain: &Chain, input: &S<RawInput>, item: &str) -> Result<Input, LoadError> {
        let ri = input.get_ref();
        let line = self.line(input);
        let missing = |key: &str| {
            self.err_line(
                line,
                LoadErrorKind::MissingKey {
                    key: key.into(),
                    context: format!(" in the input of the {item}"),
                },
            )
        };
        let not_allowed = |key: &str, k: &str| {
            self.err_line(
                line,
                LoadErrorKind::KeyNotAllowed {
                    key: key.into(),
                    context: format!(" for input kind '{k}' ({item})"),
                },
            )
        };
        let Some(kind) = &ri.kind else {
            return Err(missing("kind"));
        };
        match kind.get_ref().as_str() {
            "joint" => {
                for (key, present) in [
                    ("from", ri.from.is_some()),
                    ("to", ri.to.is_some()),
                    ("reference", ri.reference.is_some()),
                ] {
                    if present {
                        return Err(not_allowed(key, "joint"));
                    }
                }
                let Some(j) = &ri.joint else {
                    return Err(missing("joint"));
                };
                self.check_joint(chain, j)?;
                Input::joint(chain, j.get_ref())
                    .map_err(|e| self.err(Some(j), LoadErrorKind::from(e)))
            }
            "elevation" => {
                if ri.joint.is_some() {
                    return Err(not_allowed("joint", "elevation"));
                }
                let (Some(from), Some(to)) = (&ri.from, &ri.to) else {
                    return Err(missing(if ri.from.is_none() { "from" } else { "to" }));
                };
                let Some(reference) = &ri.reference else {
                    return Err(missing("reference"));
                };
                self.check_link(chain, from)?;
                self.check_link(chain, to)?;
                let r = reference.get_ref();
                if r.len() != 3 {
                    return Err(self.err(
                        Some(reference),
                        LoadErrorKind::Invalid(format!(
                            "reference direction of the {item} has {} values, expected 3",
                            r.len()
                        )),
                    ));
                }
                let mut v = [0.0; 3];
                for (k, x) in r.iter().enumerate() {
                    v[k] = self.finite(x, item, "reference")?;
                }
                if v.iter().map(|x| x * x).sum::<f64>().sqrt() < 1e-12 {
                    return Err(self.err(
                        Some(reference),
                        LoadErrorKind::Invalid(format!(
                            "zero reference direction [{}, {}, {}] in the input of the {item}",
                            v[0], v[1], v[2]
                        )),
                    ));
                }
                let e = Elevation::new(chain, from.get_ref(), to.get_ref(), v)
                    .map_err(|e| self.err(Some(from), LoadErrorKind::from(e)))?;
                Ok(Input::Elevation(e))
            }
            other => Err(self.err(
                Some(kind),
                unknown("input kind", other, "'joint' or 'elevation'"),
            )),
        }
    }
}

fn unknown(what: &str, value: &str, expected: &str) -> LoadErrorKind {
    LoadErrorKind::UnknownValue {
        what: what.into(),
        value: value.into(),
        expected: expected.into(),
    }
}

/// URDF warnings about joints on the chain (and those about no joint).
pub(crate) fn chain_warnings(urdf: &UrdfRobot, chain: &Chain) -> Vec<Warning> {
    urdf.warnings
        .iter()
        .filter(|w| {
            w.joint()
                .is_none_or(|j| chain.joints().iter().any(|cj| cj.name == j))
        })
        .cloned()
        .collect()
}
