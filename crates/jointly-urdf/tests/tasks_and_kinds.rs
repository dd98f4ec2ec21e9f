//! Model files with `[[task]]` stacks, and `[[constraint]]` kinds registered
//! by a user crate.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::Path;

use common::Scratch;
use jointly_core::constraint::{JointEquality, Linear};
use jointly_core::{Chain, KinematicState, TaskKind};
use jointly_urdf::{ConstraintKinds, LoadOptions, load_model_str, load_model_str_with};

/// A two-branch robot: base → trunk → {left arm (l1, l2, lhand), right arm
/// (r1, r2, rhand)}, plus a link `side` fixed to the base.
const TREE: &str = r#"<?xml version="1.0"?>
<robot name="two">
  <link name="base"/><link name="torso"/><link name="side"/>
  <link name="l1"/><link name="l2"/><link name="lhand"/>
  <link name="r1"/><link name="r2"/><link name="rhand"/>
  <joint name="waist" type="revolute"><parent link="base"/><child link="torso"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="side_fixed" type="fixed"><parent link="base"/><child link="side"/><origin xyz="0.2 0 0"/></joint>
  <joint name="ls" type="revolute"><parent link="torso"/><child link="l1"/>
    <origin xyz="0 0.2 0.3"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="le" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 -0.3"/><axis xyz="0 1 0"/><limit lower="-2" upper="0.5" effort="1" velocity="1"/></joint>
  <joint name="lh" type="fixed"><parent link="l2"/><child link="lhand"/><origin xyz="0 0 -0.25"/></joint>
  <joint name="rs" type="revolute"><parent link="torso"/><child link="r1"/>
    <origin xyz="0 -0.2 0.3"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="re" type="revolute"><parent link="r1"/><child link="r2"/>
    <origin xyz="0 0 -0.3"/><axis xyz="0 1 0"/><limit lower="-2" upper="0.5" effort="1" velocity="1"/></joint>
  <joint name="rh" type="fixed"><parent link="r2"/><child link="rhand"/><origin xyz="0 0 -0.25"/></joint>
</robot>
"#;

/// A directory of the test `tag` holding `two.urdf`, removed when dropped
/// (one per test: tests run in parallel, and one's cleanup must not take
/// the file another is reading).
fn tree(tag: &str) -> Scratch {
    let d = Scratch::dir(&format!("jointly-tasks-{}-{tag}", std::process::id()));
    std::fs::write(d.join("two.urdf"), TREE).unwrap();
    d
}

fn load(dir: &Path, body: &str) -> Result<jointly_urdf::Loaded, jointly_urdf::LoadError> {
    let text = format!("urdf = \"two.urdf\"\n{body}");
    load_model_str(&text, "m.toml", dir, &LoadOptions::default())
}

fn error(dir: &Path, body: &str) -> String {
    load(dir, body).unwrap_err().to_string()
}

#[test]
fn a_task_stack_cuts_the_tree_of_its_links() {
    let dir = tree("cut");
    let l = load(
        &dir,
        "[[task]]\nlink = \"lhand\"\nkind = \"position\"\n\n\
         [[task]]\nlink = \"rhand\"\nkind = \"pose\"\npriority = 1\nweight = 2.0\n\n\
         [[task]]\nkind = \"posture\"\npriority = 2\ngain = 0.5\njoints = [\"waist\"]\nreference = { waist = 0.3 }\n\n\
         [[task]]\nkind = \"joint_limits\"\npriority = 3\n",
    )
    .unwrap();
    let m = &l.model;
    assert!(!m.chain().is_serial());
    assert_eq!(m.dof(), 5); // the waist once, two joints per arm
    assert_eq!(m.levels(), 3);
    let kinds: Vec<TaskKind> = m.tasks().iter().map(|t| t.kind()).collect();
    assert_eq!(
        kinds,
        [
            TaskKind::Position,
            TaskKind::Pose,
            TaskKind::Posture,
            TaskKind::JointLimits
        ]
    );
    assert_eq!(m.link_tasks().len(), 2);
    assert_eq!(m.tasks()[1].weight(), 2.0);
    let posture = &m.tasks()[2];
    assert_eq!(posture.gain(), 0.5);
    assert_eq!(
        posture.joints(),
        &[m.chain().variable_index("waist").unwrap()]
    );
    assert_eq!(posture.reference().unwrap()[0], 0.3);
}

#[test]
fn task_errors_name_the_task_and_its_line() {
    let dir = tree("errors");
    // an unknown link, at its line
    let e = error(&dir, "[[task]]\nlink = \"lhnad\"\nkind = \"position\"\n");
    assert!(e.contains("m.toml:3:") && e.contains("'lhnad'"), "{e}");
    // a link off the tree (not below the base)
    let e = error(
        &dir,
        "base = \"torso\"\n[[task]]\nlink = \"side\"\nkind = \"position\"\n",
    );
    assert!(e.contains("m.toml:4:") && e.contains("'side'"), "{e}");
    // gaps in the priority levels
    let e = error(
        &dir,
        "[[task]]\nlink = \"lhand\"\nkind = \"position\"\n[[task]]\nlink = \"rhand\"\nkind = \"position\"\npriority = 3\n",
    );
    assert!(
        e.contains("m.toml:5:") && e.contains("no task has priority 2") && e.contains("'rhand'"),
        "{e}"
    );
    // unknown kind, unknown key, missing link, link on a joint-space task
    let e = error(&dir, "[[task]]\nlink = \"lhand\"\nkind = \"teleport\"\n");
    assert!(
        e.contains("m.toml:4:") && e.contains("unknown task 'teleport'"),
        "{e}"
    );
    let e = error(
        &dir,
        "[[task]]\nlink = \"lhand\"\nkind = \"position\"\ncolour = 1\n",
    );
    assert!(e.contains("unknown key 'colour'"), "{e}");
    let e = error(&dir, "[[task]]\nkind = \"pose\"\n");
    assert!(e.contains("missing key 'link'"), "{e}");
    let e = error(
        &dir,
        "[[task]]\nlink = \"lhand\"\nkind = \"position\"\n[[task]]\nlink = \"torso\"\nkind = \"posture\"\npriority = 2\n",
    );
    assert!(
        e.contains("m.toml:6:") && e.contains("'link' is not allowed"),
        "{e}"
    );
    // tip and [[task]] together
    let e = error(
        &dir,
        "tip = \"lhand\"\n[[task]]\nlink = \"rhand\"\nkind = \"position\"\n",
    );
    assert!(e.contains("m.toml:2:") && e.contains("not both"), "{e}");
    // a priority of 0, a negative weight
    let e = error(
        &dir,
        "[[task]]\nlink = \"lhand\"\nkind = \"position\"\npriority = 0\n",
    );
    assert!(e.contains("m.toml:5:") && e.contains("priority"), "{e}");
    let e = error(
        &dir,
        "[[task]]\nlink = \"lhand\"\nkind = \"position\"\nweight = -1\n",
    );
    assert!(e.contains("weight must be"), "{e}");
    // only joint-space tasks
    let e = error(&dir, "[[task]]\nkind = \"posture\"\npriority = 1\n");
    assert!(e.contains("at least one position"), "{e}");
    // a posture reference naming an unknown joint
    let e = error(
        &dir,
        "[[task]]\nlink = \"lhand\"\nkind = \"position\"\n[[task]]\nkind = \"posture\"\npriority = 2\nreference = { wasit = 1.0 }\n",
    );
    assert!(e.contains("unknown joint 'wasit'"), "{e}");
}

#[test]
fn the_shorthand_still_works_and_experiment_defaults_are_read() {
    let dir = tree("shorthand");
    let l = load(
        &dir,
        "tip = \"rhand\"\ntask = \"orientation\"\n[experiment]\nsize = 0.05\n",
    )
    .unwrap();
    assert_eq!(l.model.task_kind(), TaskKind::Orientation);
    assert!(l.model.chain().is_serial());
    assert_eq!(l.experiment.size, Some(0.05));
    let e = error(
        &dir,
        "tip = \"rhand\"\n[experiment]\nsize = 0.05\npoints = 3\n",
    );
    assert!(e.contains("unknown key 'points'"), "{e}");
}

/// A user constraint: θ_joint = 2·θ_of + shift, loaded as kind `double`.
#[test]
fn a_user_kind_is_registered_and_loaded() {
    let dir = tree("user-kind");
    let mut kinds = ConstraintKinds::builtin();
    kinds
        .register("double", &["of", "shift"], |ctx, entry| {
            let of = ctx.joint(entry, "of")?;
            let shift = entry.number("shift", ctx.item())?.map_or(0.0, |n| n.value);
            let c = Linear::new(ctx.chain(), ctx.dependent(), &[(of, 2.0)], shift)
                .map_err(|e| ctx.core_error(entry, "of", e))?;
            Ok(Box::new(c))
        })
        .unwrap();
    assert_eq!(kinds.names(), ["mirror", "linear", "polynomial", "double"]);
    let text = "urdf = \"two.urdf\"\ntip = \"lhand\"\n[[constraint]]\nkind = \"double\"\njoint = \"le\"\nof = \"ls\"\nshift = 0.1\n";
    let l = load_model_str_with(text, "m.toml", &dir, &LoadOptions::default(), &kinds).unwrap();
    let m = &l.model;
    assert_eq!(m.constraints().len(), 1);
    assert!((m.home()[2] - (2.0 * m.home()[1] + 0.1)).abs() < 1e-12);
    // its errors name the line and the key; the built-in loader does not know it
    let bad = "urdf = \"two.urdf\"\ntip = \"lhand\"\n[[constraint]]\nkind = \"double\"\njoint = \"le\"\nof = \"ls\"\nshift = nan\n";
    let e = load_model_str_with(bad, "m.toml", &dir, &LoadOptions::default(), &kinds)
        .unwrap_err()
        .to_string();
    assert!(e.contains("m.toml:7:") && e.contains("'shift'"), "{e}");
    let bad = "urdf = \"two.urdf\"\ntip = \"lhand\"\n[[constraint]]\nkind = \"double\"\njoint = \"le\"\nof = \"ls\"\nfactor = 3\n";
    let e = load_model_str_with(bad, "m.toml", &dir, &LoadOptions::default(), &kinds)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("m.toml:7:") && e.contains("unknown key 'factor'"),
        "{e}"
    );
    let e = load_model_str(text, "m.toml", &dir, &LoadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown constraint kind 'double'"), "{e}");
    // names cannot be taken twice or clash with the common keys
    assert!(
        kinds
            .register("mirror", &[], |_, _| unreachable!())
            .is_err()
    );
    assert!(
        kinds
            .register("triple", &["joint"], |_, _| unreachable!())
            .is_err()
    );
}

/// A user `JointEquality` (not built on a built-in) through a kind.
#[derive(Debug)]
struct Square {
    dep: usize,
    src: [usize; 1],
}

impl JointEquality for Square {
    fn name(&self) -> &str {
        "square"
    }
    fn kind(&self) -> &'static str {
        "square"
    }
    fn dependent(&self) -> usize {
        self.dep
    }
    fn sources(&self) -> &[usize] {
        &self.src
    }
    fn residual(&self, _: &Chain, s: &KinematicState) -> f64 {
        s.q()[self.dep] - s.q()[self.src[0]].powi(2)
    }
    fn residual_gradient(&self, c: &Chain, s: &KinematicState, g: &mut [f64]) -> f64 {
        g.fill(0.0);
        g[self.dep] = 1.0;
        g[self.src[0]] = -2.0 * s.q()[self.src[0]];
        self.residual(c, s)
    }
    fn describe(&self, _: &Chain) -> String {
        "dep = src²".into()
    }
}

#[test]
fn a_user_joint_equality_loads_from_toml() {
    let dir = tree("user-equality");
    let mut kinds = ConstraintKinds::default();
    kinds
        .register("square", &["of"], |ctx, entry| {
            let of = ctx.joint(entry, "of")?;
            let chain = ctx.chain();
            Ok(Box::new(Square {
                dep: chain.variable_index(ctx.dependent()).unwrap(),
                src: [chain.variable_index(of).unwrap()],
            }))
        })
        .unwrap();
    let text = "urdf = \"two.urdf\"\ntip = \"rhand\"\n[home]\nrs = 0.5\n[[constraint]]\nkind = \"square\"\njoint = \"re\"\nof = \"rs\"\n";
    let l = load_model_str_with(text, "m.toml", &dir, &LoadOptions::default(), &kinds).unwrap();
    let m = &l.model;
    let (rs, re) = (
        m.chain().variable_index("rs").unwrap(),
        m.chain().variable_index("re").unwrap(),
    );
    assert!((m.home()[re] - 0.25).abs() < 1e-12);
    assert_eq!(m.home()[rs], 0.5);
    assert!(Path::new(&*dir).join("two.urdf").exists());
}
