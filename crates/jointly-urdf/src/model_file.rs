//! The model file (TOML): a URDF, the chain (base, one or several task
//! links), the tasks, a home posture, the joint equality constraints and
//! experiment defaults. Every table denies unknown keys; every error names
//! the file, the line and the item.
//!
//! ```toml
//! name = "arm"
//! urdf = "arm.urdf"        # relative to this file
//! base = "base_link"       # optional, default: the URDF root
//! tip = "tool"             # shorthand for one task on `tip` …
//! task = "position"        # … of this kind: position | orientation | pose
//! mimic = "constraint"     # constraint | eliminate (default constraint)
//!
//! # … or a stack of tasks (instead of tip/task):
//! # [[task]]
//! # link = "tool"          # link tasks: position | orientation | pose
//! # kind = "pose"
//! # priority = 1           # 1 = highest after the couplings; levels contiguous
//! # weight = 1.0           # within the level
//! # [[task]]
//! # kind = "posture"       # or joint_limits; no link; optional joints = [..],
//! # priority = 2           # gain = 1.0, reference = { j1 = 0.2 } (posture)
//!
//! [home]                   # joint = rad; unlisted joints: 0 within limits, else mid-range
//! j1 = 0.3
//!
//! [experiment]             # defaults of `track`/`compare` for this model
//! size = 0.15              # circle diameter / square side (m)
//!
//! [[constraint]]
//! kind = "mirror"          # j2v = -j2 ; also linear, polynomial, and user kinds
//! joint = "j2v"
//! of = "j2"
//! ```
//!
//! In `mimic = "constraint"` mode every URDF `<mimic>` joint on the chain
//! whose source is on the chain becomes a `Linear` constraint (named after
//! the mimic joint), placed before the file's constraints. The
//! `[[constraint]]` kinds are a table of parse functions
//! ([`crate::ConstraintKinds`]).

use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;

use jointly_core::{
    Chain, ConstraintSet, JointEquality, MimicMode, Model, ModelError, Robot, Task, TaskKind,
    Warning,
};
use serde::Deserialize;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

use crate::entry::Entry;
use crate::error::{LoadError, LoadErrorKind, line_of, one_line};
use crate::kinds::{ConstraintKinds, check_joint};
use crate::options::LoadOptions;
use crate::urdf::UrdfRobot;

type S<T> = Spanned<T>;

/// The model file as written (spans kept for error lines). The
/// `[[constraint]]` tables are read separately, with every key's span
/// ([`constraint_entries`]).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawModel {
    name: Option<S<String>>,
    urdf: Option<S<String>>,
    base: Option<S<String>>,
    tip: Option<S<String>>,
    task: Option<S<RawTasks>>,
    mimic: Option<S<String>>,
    home: Option<BTreeMap<S<String>, S<f64>>>,
    experiment: Option<S<RawExperiment>>,
    /// Present when the file has `[[constraint]]` tables (read with their
    /// key spans by `constraint_entries`).
    constraint: Option<toml::Value>,
}

/// `task = "pose"` (the shorthand) or `[[task]]` tables.
#[derive(Debug)]
enum RawTasks {
    Kind(String),
    List(Vec<S<RawTask>>),
}

impl<'de> Deserialize<'de> for RawTasks {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = RawTasks;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(
                    "a task kind (\"position\", \"orientation\", \"pose\") or [[task]] tables",
                )
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<RawTasks, E> {
                Ok(RawTasks::Kind(v.to_string()))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<RawTasks, A::Error> {
                let mut v = Vec::new();
                while let Some(t) = seq.next_element::<S<RawTask>>()? {
                    v.push(t);
                }
                Ok(RawTasks::List(v))
            }
        }
        d.deserialize_any(V)
    }
}

/// A number written as a TOML integer or float.
#[derive(Debug, Clone, Copy)]
struct Num(f64);

impl<'de> Deserialize<'de> for Num {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = Num;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a number")
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Num, E> {
                Ok(Num(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Num, E> {
                Ok(Num(v as f64))
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Num, E> {
                Ok(Num(v))
            }
        }
        d.deserialize_any(V)
    }
}

/// One `[[task]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTask {
    kind: Option<S<String>>,
    link: Option<S<String>>,
    name: Option<S<String>>,
    priority: Option<S<i64>>,
    weight: Option<S<Num>>,
    gain: Option<S<Num>>,
    joints: Option<S<Vec<String>>>,
    reference: Option<S<BTreeMap<String, S<Num>>>>,
}

/// `[experiment]`: defaults of the built-in trajectories for this model.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawExperiment {
    size: Option<S<Num>>,
}

/// The largest `[experiment] size` accepted (m).
pub const MAX_EXPERIMENT_SIZE: f64 = 100.0;

/// Defaults a model file gives the experiments (`track`, `compare`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ExperimentDefaults {
    /// Circle diameter / square side (m) that fits this robot's workspace,
    /// within (0, [`MAX_EXPERIMENT_SIZE`]].
    pub size: Option<f64>,
}

/// Parses the TOML text; `file` names it in errors.
pub(crate) fn parse(text: &str, file: &str) -> Result<RawModel, LoadError> {
    crate::limits::check_text_size(text, file)?;
    if text.trim().is_empty() {
        return Err(LoadError::new(file, LoadErrorKind::Empty));
    }
    if let Some(at) = too_deep(text, crate::limits::MAX_TOML_DEPTH) {
        return Err(LoadError::at(
            file,
            Some(line_of(text, at)),
            LoadErrorKind::TooDeep {
                what: "TOML arrays and inline tables".into(),
                limit: crate::limits::MAX_TOML_DEPTH,
            },
        ));
    }
    toml::from_str::<RawModel>(text).map_err(|e| {
        let line = e.span().map(|s| line_of(text, s.start));
        let mut msg = toml_message(e.message());
        if let Some(span) = e.span() {
            name_the_culprit(&mut msg, text, span);
        }
        LoadError::at(file, line, LoadErrorKind::Toml(msg)).caused_by(e)
    })
}

/// The byte offset where `[` / `{` nesting first exceeds `limit`, outside
/// strings and comments; `None` when it never does. One pass, no recursion,
/// so it runs before the (recursive) TOML parser sees the text. Table
/// headers (`[a]`, `[[a]]`) count like arrays, which costs them at most 2.
fn too_deep(text: &str, limit: usize) -> Option<usize> {
    let b = text.as_bytes();
    let mut depth = 0usize;
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'#' => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
            }
            q @ (b'"' | b'\'') => {
                let triple = b.get(i..i + 3) == Some(&[q, q, q][..]);
                if triple {
                    i += 3;
                    while i < b.len() && b.get(i..i + 3) != Some(&[q, q, q][..]) {
                        i += if q == b'"' && b[i] == b'\\' { 2 } else { 1 };
                    }
                    i += 2;
                } else {
                    i += 1;
                    while i < b.len() && b[i] != q && b[i] != b'\n' {
                        i += if q == b'"' && b[i] == b'\\' { 2 } else { 1 };
                    }
                }
            }
            b'[' | b'{' => {
                depth += 1;
                if depth > limit {
                    return Some(i);
                }
            }
            b']' | b'}' => depth = depth.saturating_sub(1),
            _ => {}
        }
        i += 1;
    }
    None
}

/// The `[[constraint]]` tables with every key's span (the text parsed
/// again: serde's spans stop at the table).
fn constraint_tables<'a>(text: &'a str, file: &str) -> Result<Spanned<DeTable<'a>>, LoadError> {
    DeTable::parse(text).map_err(|e| {
        let line = e.span().map(|s| line_of(text, s.start));
        LoadError::at(file, line, LoadErrorKind::Toml(toml_message(e.message()))).caused_by(e)
    })
}

fn constraint_entries<'a>(
    doc: &'a DeTable<'a>,
    text: &'a str,
    file: &'a str,
) -> Result<Vec<Entry<'a>>, LoadError> {
    let Some((_, v)) = doc
        .iter()
        .find(|(k, _)| k.get_ref().as_ref() == "constraint")
    else {
        return Ok(Vec::new());
    };
    let DeValue::Array(a) = v.get_ref() else {
        return Err(LoadError::at(
            file,
            Some(line_of(text, v.span().start)),
            LoadErrorKind::Toml("'constraint' must be [[constraint]] tables".into()),
        ));
    };
    let mut out = Vec::with_capacity(a.len());
    for x in a.iter() {
        let DeValue::Table(t) = x.get_ref() else {
            return Err(LoadError::at(
                file,
                Some(line_of(text, x.span().start)),
                LoadErrorKind::Toml("'constraint' must be [[constraint]] tables".into()),
            ));
        };
        out.push(Entry::new(t, x.span().start, text, file));
    }
    Ok(out)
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

    /// The `[experiment]` defaults.
    pub(crate) fn experiment(
        &self,
        text: &str,
        file: &str,
    ) -> Result<ExperimentDefaults, LoadError> {
        let size = self
            .experiment
            .as_ref()
            .and_then(|e| e.get_ref().size.as_ref());
        let Some(v) = size else {
            return Ok(ExperimentDefaults::default());
        };
        let x = v.get_ref().0;
        if !(x.is_finite() && x > 0.0 && x <= MAX_EXPERIMENT_SIZE) {
            let shown = if x.is_finite() && x.abs() < 1e6 {
                format!("{x}")
            } else {
                format!("{x:e}")
            };
            return Err(LoadError::at(
                file,
                Some(line_of(text, v.span().start)),
                LoadErrorKind::Invalid(format!(
                    "[experiment] size must be a length in metres within (0, {MAX_EXPERIMENT_SIZE}], got {shown}"
                )),
            ));
        }
        Ok(ExperimentDefaults { size: Some(x) })
    }
}

/// Builds the model from the parsed file and its URDF.
pub(crate) struct Builder<'a> {
    pub text: &'a str,
    pub file: &'a str,
    pub urdf: &'a UrdfRobot,
    pub options: &'a LoadOptions,
    pub kinds: &'a ConstraintKinds,
}

/// Where a dependent joint was made dependent (for "dependent twice").
struct Origin {
    what: String,
    line: Option<usize>,
}

/// A link task of the file (or of the shorthand), with where it was given.
struct LinkGoal {
    link: String,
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

    fn number(&self, v: &S<Num>, item: &str, key: &str) -> Result<f64, LoadError> {
        let x = v.get_ref().0;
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

    fn task_kind(&self, t: &S<String>) -> Result<TaskKind, LoadError> {
        t.get_ref().parse::<TaskKind>().map_err(|_| {
            self.err(
                Some(t),
                unknown(
                    "task",
                    t.get_ref(),
                    "'position', 'orientation', 'pose', 'posture', 'joint_limits' or 'manipulability'",
                ),
            )
        })
    }

    /// Builds the model; returns it with the load warnings included.
    pub(crate) fn build(&self, raw: &RawModel) -> Result<Model, LoadError> {
        let opt = self.options;
        let (base, base_line) = match (&opt.base, &raw.base) {
            (Some(b), _) => (Some(b.as_str()), None),
            (None, Some(b)) => (Some(b.get_ref().as_str()), self.line(b)),
            (None, None) => (None, None),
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

        // Tasks: the [[task]] stack, or the tip/task shorthand.
        let stack: Option<&Vec<S<RawTask>>> = match raw.task.as_ref().map(|t| t.get_ref()) {
            Some(RawTasks::List(v)) => Some(v),
            _ => None,
        };
        let mut goals: Vec<LinkGoal> = Vec::new();
        // links of tasks without a goal (manipulability): on the tree too
        let mut extra_links: Vec<LinkGoal> = Vec::new();
        let mut shorthand_kind = TaskKind::Position;
        if let Some(list) = stack {
            if let Some(t) = &raw.tip {
                return Err(self.err(
                    Some(t),
                    LoadErrorKind::Invalid(
                        "give either `tip` (with `task = \"...\"`) or [[task]] tables, not both"
                            .into(),
                    ),
                ));
            }
            if opt.tip.is_some() || opt.task.is_some() {
                return Err(self.err_line(
                    raw.task.as_ref().and_then(|t| self.line(t)),
                    LoadErrorKind::Invalid(
                        "--tip/--task cannot override a model with [[task]] tables".into(),
                    ),
                ));
            }
            for t in list {
                let rt = t.get_ref();
                let Some(kind) = &rt.kind else {
                    return Err(self.err(
                        Some(t),
                        LoadErrorKind::MissingKey {
                            key: "kind".into(),
                            context: " in [[task]]".into(),
                        },
                    ));
                };
                let kind = self.task_kind(kind)?;
                let needs_link = kind.is_link_task() || kind == TaskKind::Manipulability;
                match (&rt.link, needs_link) {
                    (Some(l), true) if kind.is_link_task() => goals.push(LinkGoal {
                        link: l.get_ref().clone(),
                        line: self.line(l),
                    }),
                    (Some(l), true) => extra_links.push(LinkGoal {
                        link: l.get_ref().clone(),
                        line: self.line(l),
                    }),
                    (None, true) => {
                        return Err(self.err(
                            Some(t),
                            LoadErrorKind::MissingKey {
                                key: "link".into(),
                                context: format!(" in [[task]] of kind '{kind}'"),
                            },
                        ));
                    }
                    (Some(l), false) => {
                        return Err(self.err(
                            Some(l),
                            LoadErrorKind::KeyNotAllowed {
                                key: "link".into(),
                                context: format!(" for task kind '{kind}' (it acts on joints)"),
                            },
                        ));
                    }
                    (None, false) => {}
                }
            }
            if goals.is_empty() {
                return Err(self.err_line(
                    raw.task.as_ref().and_then(|t| self.line(t)),
                    LoadErrorKind::Invalid(
                        "[[task]] needs at least one position, orientation or pose task".into(),
                    ),
                ));
            }
        } else {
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
            shorthand_kind = match (&opt.task, &raw.task) {
                (Some(t), _) => *t,
                (None, Some(t)) => match t.get_ref() {
                    RawTasks::Kind(k) => match k.as_str() {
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
                    RawTasks::List(_) => TaskKind::Position,
                },
                (None, None) => TaskKind::Position,
            };
            goals.push(LinkGoal {
                link: tip.to_string(),
                line: tip_line,
            });
        }

        // Chain: the tree of the paths to every link task.
        let tips: Vec<&str> = goals
            .iter()
            .chain(&extra_links)
            .map(|g| g.link.as_str())
            .collect();
        let chain = self.robot().tree(base, &tips, mode).map_err(|e| {
            let line = match &e {
                ModelError::UnknownChainLink { role: "base", .. } => base_line,
                ModelError::UnknownChainLink { link, .. }
                | ModelError::TipNotBelowBase { tip: link, .. } => {
                    goals.iter().find(|g| &g.link == link).and_then(|g| g.line)
                }
                _ => goals.first().and_then(|g| g.line),
            };
            let kind = match e {
                ModelError::UnknownChainLink { role, link } => {
                    let links = self.robot().links.iter().map(String::as_str);
                    unknown_name(&format!("unknown {role} link"), &link, links)
                }
                e => LoadErrorKind::from(e),
            };
            self.err_line(line, kind)
        })?;

        let mut warnings = chain_warnings(self.urdf, &chain);

        // Constraints: URDF mimics first, then the file's.
        let mut items: Vec<Arc<dyn JointEquality>> = Vec::new();
        let mut lines: Vec<Option<usize>> = Vec::new();
        let mut owners: HashMap<String, Origin> = HashMap::new();
        for c in ConstraintSet::from_mimics(&chain)
            .map_err(|e| self.err_line(None, LoadErrorKind::from(e)))?
            .arcs()
        {
            let name = chain.variable_joint(c.dependent()).name.clone();
            let source = chain
                .joints()
                .iter()
                .find(|j| j.name == name)
                .and_then(|j| j.mimic.as_ref())
                .map_or_else(String::new, |m| m.joint.clone());
            owners.insert(
                name,
                Origin {
                    what: format!("its URDF <mimic> of '{source}'"),
                    line: None,
                },
            );
            items.push(Arc::clone(c));
            lines.push(None);
        }
        // (a bare URDF has no model file and no [[constraint]]: `text` is
        // then the URDF)
        let doc = match raw.constraint {
            Some(_) => Some(constraint_tables(self.text, self.file)?),
            None => None,
        };
        let entries = match &doc {
            Some(d) => constraint_entries(d.get_ref(), self.text, self.file)?,
            None => Vec::new(),
        };
        for entry in entries {
            let line = Some(entry.line());
            let (c, dep) = self.kinds.parse(&chain, self.robot(), &entry)?;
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
            items.push(Arc::from(c));
            lines.push(line);
        }
        let dependents: Vec<String> = items
            .iter()
            .map(|c| chain.variable_joint(c.dependent()).name.clone())
            .collect();
        let constraints = ConstraintSet::from_arcs(&chain, items).map_err(|e| {
            let line = match &e {
                ModelError::ConstraintCycle(names) => names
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
                check_joint(self.robot(), &chain, n).map_err(|k| self.err(Some(name), k))?;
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

        // Tasks.
        let mut tasks: Vec<(Task, Option<usize>)> = Vec::new();
        match stack {
            Some(list) => {
                for t in list {
                    tasks.push((self.task(&chain, t, &home)?, self.line(t)));
                }
            }
            None => {
                let tip = chain.tip().to_string();
                let task = Task::link_task(shorthand_kind, &tip)
                    .map_err(|e| self.err_line(None, LoadErrorKind::from(e)))?;
                tasks.push((task, goals.first().and_then(|g| g.line)));
            }
        }
        let task_lines: Vec<(String, Option<usize>)> = tasks
            .iter()
            .map(|(t, l)| (t.name().to_string(), *l))
            .collect();
        let mut builder = Model::builder(chain)
            .name(&name)
            .without_mimic_constraints()
            .constraint_set(constraints)
            .home(home);
        for (t, _) in tasks {
            builder = builder.task(t);
        }
        for w in warnings {
            builder = builder.warning(w);
        }
        builder.build().map_err(|e| {
            let line = match &e {
                ModelError::BadTask { task, .. } => task_lines
                    .iter()
                    .find(|(n, _)| n == task)
                    .and_then(|(_, l)| *l),
                _ => None,
            };
            self.err_line(line, LoadErrorKind::from(e))
        })
    }

    /// One `[[task]]` (its kind and link were checked already).
    fn task(&self, chain: &Chain, t: &S<RawTask>, home: &[f64]) -> Result<Task, LoadError> {
        let rt = t.get_ref();
        let Some(kind) = &rt.kind else {
            return Err(self.err(
                Some(t),
                LoadErrorKind::MissingKey {
                    key: "kind".into(),
                    context: " in [[task]]".into(),
                },
            ));
        };
        let kind = self.task_kind(kind)?;
        let mut task = match (kind, &rt.link) {
            (TaskKind::Posture, _) => Task::posture(),
            (TaskKind::JointLimits, _) => Task::joint_limits(),
            (TaskKind::Manipulability, Some(l)) => Task::manipulability(l.get_ref()),
            (k, Some(l)) => Task::link_task(k, l.get_ref())
                .map_err(|e| self.err(Some(l), LoadErrorKind::from(e)))?,
            (_, None) => {
                return Err(self.err(
                    Some(t),
                    LoadErrorKind::MissingKey {
                        key: "link".into(),
                        context: " in [[task]]".into(),
                    },
                ));
            }
        };
        let item = format!("[[task]] '{}'", task.name());
        if let Some(n) = &rt.name {
            task = task.with_name(n.get_ref());
        }
        if let Some(p) = &rt.priority {
            let v = *p.get_ref();
            let p_u = usize::try_from(v).ok().filter(|&x| x >= 1).ok_or_else(|| {
                self.err(
                    Some(p),
                    LoadErrorKind::Invalid(format!(
                        "priority of {item} is {v}: priority levels are integers from 1"
                    )),
                )
            })?;
            task = task.with_priority(p_u);
        }
        if let Some(w) = &rt.weight {
            task = task.with_weight(self.number(w, &item, "weight")?);
        }
        if let Some(g) = &rt.gain {
            task = task.with_gain(self.number(g, &item, "gain")?);
        }
        if let Some(j) = &rt.joints {
            if kind.is_link_task() {
                return Err(self.err(
                    Some(j),
                    LoadErrorKind::KeyNotAllowed {
                        key: "joints".into(),
                        context: format!(" for task kind '{kind}'"),
                    },
                ));
            }
            for n in j.get_ref() {
                check_joint(self.robot(), chain, n).map_err(|k| self.err(Some(j), k))?;
            }
            let names: Vec<&str> = j.get_ref().iter().map(String::as_str).collect();
            task = task.with_joints(&names);
        }
        if let Some(r) = &rt.reference {
            if kind != TaskKind::Posture {
                return Err(self.err(
                    Some(r),
                    LoadErrorKind::KeyNotAllowed {
                        key: "reference".into(),
                        context: format!(" for task kind '{kind}' (only posture has one)"),
                    },
                ));
            }
            let mut reference = home.to_vec();
            for (n, v) in r.get_ref() {
                check_joint(self.robot(), chain, n).map_err(|k| self.err(Some(r), k))?;
                let x = self.number(v, &item, n)?;
                if let Some(i) = chain.variable_index(n) {
                    reference[i] = x;
                }
            }
            task = task.with_reference(reference);
        }
        Ok(task)
    }
}

/// `unknown joint 'x' (closest: ...)` with up to three known names.
pub(crate) fn unknown_name<'a>(
    context: &str,
    name: &str,
    known: impl IntoIterator<Item = &'a str>,
) -> LoadErrorKind {
    LoadErrorKind::UnknownName {
        context: context.to_string(),
        name: name.to_string(),
        closest: crate::names::closest(name, known).into(),
    }
}

fn unknown(what: &'static str, value: &str, expected: &str) -> LoadErrorKind {
    LoadErrorKind::UnknownValue {
        what,
        value: value.into(),
        expected: expected.into(),
    }
}

/// URDF warnings about joints on the chain (and those about no joint).
pub(crate) fn chain_warnings(urdf: &UrdfRobot, chain: &Chain) -> Vec<Warning> {
    // A set, not a scan per warning: a long chain of unlimited joints made
    // this quadratic.
    let on_chain: std::collections::HashSet<&str> =
        chain.joints().iter().map(|cj| cj.name.as_str()).collect();
    urdf.warnings
        .iter()
        .filter(|w| w.joint().is_none_or(|j| on_chain.contains(j)))
        .cloned()
        .collect()
}
