//! A stack of tasks on a kinematic tree: two hands (TALOS, bimanual
//! Harmony), a posture objective in the null space, levels in conflict.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::Path;
use std::sync::Arc;

use common::Scratch;
use jointly_core::constraint::Linear;
use jointly_core::solver::{
    Goal, PriorityIk, PrioritySettings, Settings, Solver, SplitMix64, Status, Target,
};
use jointly_core::{MimicMode, Model, Robot, Task};

fn talos() -> Robot {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/talos-reduced.urdf");
    jointly_urdf::read_urdf_file(&p).expect("TALOS loads").robot
}

const HANDS: [&str; 2] = ["arm_left_7_link", "arm_right_7_link"];

/// TALOS with both hands as position tasks, home with the elbows bent
/// (q = 0 has both elbows straight at their limit: a singular posture where
/// reaching some targets needs an uphill move away from the limit, a local
/// optimum for any local solver).
fn talos_two_hands() -> Arc<Model> {
    let robot = talos();
    let chain = robot
        .tree(Some("base_link"), &HANDS, MimicMode::Constraint)
        .unwrap();
    let mut home = vec![0.0; chain.dof()];
    for elbow in ["arm_left_4_joint", "arm_right_4_joint"] {
        home[chain.variable_index(elbow).unwrap()] = -0.8;
    }
    home[chain.variable_index("arm_left_2_joint").unwrap()] = 0.3;
    home[chain.variable_index("arm_right_2_joint").unwrap()] = -0.3;
    Arc::new(
        Model::builder(chain)
            .task(Task::position(HANDS[0]))
            .task(Task::position(HANDS[1]))
            .home(home)
            .build()
            .unwrap(),
    )
}

/// Goals for every link task of `model` from FK at `q` (reachable by
/// construction).
fn goals_at(model: &Model, q: &[f64]) -> Target {
    let chain = model.chain();
    let mut s = chain.state();
    chain.update(&mut s, q).unwrap();
    let goals = model
        .link_tasks()
        .iter()
        .map(|t| {
            Goal::position(
                chain
                    .link_frame(&s, t.link_id().unwrap())
                    .translation
                    .into(),
            )
        })
        .collect();
    Target::from_goals(goals).unwrap()
}

/// A posture near `base`, within the limits.
fn near(model: &Model, base: &[f64], rng: &mut SplitMix64, spread: f64) -> Vec<f64> {
    base.iter()
        .zip(model.chain().limits())
        .map(|(b, l)| l.clamp(b + rng.range(-spread, spread)))
        .collect()
}

#[test]
fn talos_two_hands_reach_both_targets() {
    let model = talos_two_hands();
    assert_eq!(model.link_tasks().len(), 2);
    let mut solver = PriorityIk::new(
        Arc::clone(&model),
        PrioritySettings::default(),
        Settings::default(),
    )
    .unwrap();
    let mut rng = SplitMix64::new(3);
    let mut solved = 0;
    for _ in 0..30 {
        let goal_q = near(&model, model.home(), &mut rng, 0.4);
        let target = goals_at(&model, &goal_q);
        let mut q = model.home().to_vec();
        let report = solver.solve(&mut q, &target).unwrap();
        assert!(report.status.is_converged(), "{:?}", report.status);
        for (name, e) in report.tasks.iter() {
            assert!(e.position < 1e-5, "{name}: {}", e.position);
        }
        // independently: FK of both hands at the answer
        let check = goals_at(&model, &q);
        for k in 0..2 {
            let d = check.goal(k).unwrap().position - target.goal(k).unwrap().position;
            assert!(d.norm() < 1e-5);
        }
        assert!(
            q.iter()
                .zip(model.chain().limits())
                .all(|(v, l)| l.contains(*v))
        );
        solved += 1;
    }
    assert_eq!(solved, 30);
}

#[test]
fn bimanual_harmony_holds_both_hands_and_every_coupling() {
    for name in ["harmony-bimanual", "harmony-bimanual-symmetric"] {
        let model = Arc::new(jointly_urdf::load(name, &Default::default()).unwrap().model);
        assert!(!model.chain().is_serial());
        let n_constraints = if name.ends_with("symmetric") { 5 } else { 4 };
        assert_eq!(model.constraints().len(), n_constraints);
        let mut solver = PriorityIk::new(
            Arc::clone(&model),
            PrioritySettings::default(),
            Settings::default(),
        )
        .unwrap();
        let chain = model.chain();
        let mut s = chain.state();
        chain.update(&mut s, model.home()).unwrap();
        let mut rng = SplitMix64::new(5);
        for _ in 0..20 {
            // hand targets a few cm from home, mirror images when symmetric
            let d = [
                rng.range(-0.04, 0.04),
                rng.range(-0.04, 0.04),
                rng.range(-0.04, 0.04),
            ];
            let goals: Vec<Goal> = model
                .link_tasks()
                .iter()
                .map(|t| {
                    let p = chain.link_frame(&s, t.link_id().unwrap()).translation;
                    let dy = if t.name().starts_with("left") {
                        -d[1]
                    } else {
                        d[1]
                    };
                    Goal::position([p.x + d[0], p.y + dy, p.z + d[2]])
                })
                .collect();
            let target = Target::from_goals(goals).unwrap();
            let mut q = model.home().to_vec();
            let report = solver.solve(&mut q, &target).unwrap();
            assert!(report.status.is_converged(), "{name}: {:?}", report.status);
            assert!(report.position_error < 1e-5, "{name}");
            assert!(
                report.constraint_errors.max_abs() < 1e-8,
                "{name}: {:?}",
                report.constraint_errors
            );
        }
    }
}

#[test]
fn a_coupling_across_branches_holds() {
    // left shoulder rotation = 0.5 · right shoulder rotation, on the tree
    let loaded = jointly_urdf::load("harmony-bimanual", &Default::default()).unwrap();
    let chain = loaded.model.chain().clone();
    let c = Linear::new(
        &chain,
        "left_shoulder_rotation",
        &[("right_shoulder_rotation", 0.5)],
        0.0,
    )
    .unwrap();
    let model = Arc::new(
        Model::builder(chain)
            .constraint_set(loaded.model.constraints().clone())
            .without_mimic_constraints()
            .constraint(c)
            .task(Task::position("right_hand"))
            .task(Task::position("left_hand"))
            .build()
            .unwrap(),
    );
    let mut solver = PriorityIk::new(
        Arc::clone(&model),
        PrioritySettings::default(),
        Settings::default(),
    )
    .unwrap();
    let mut rng = SplitMix64::new(9);
    let goal_q = near(&model, model.home(), &mut rng, 0.15);
    let mut projected = goal_q.clone();
    model
        .constraints()
        .project(model.chain(), &mut projected, 1e-12)
        .unwrap();
    let target = goals_at(&model, &projected);
    let mut q = model.home().to_vec();
    let report = solver.solve(&mut q, &target).unwrap();
    assert!(report.status.is_converged(), "{:?}", report.status);
    let chain = model.chain();
    let (l, r) = (
        chain.variable_index("left_shoulder_rotation").unwrap(),
        chain.variable_index("right_shoulder_rotation").unwrap(),
    );
    assert!((q[l] - 0.5 * q[r]).abs() < 1e-9);
}

/// A posture task at level 2 moves only in the null space of level 1: the
/// level-1 task motion J·dθ of one step is the same with and without it,
/// and over a tracking run the distance to the reference posture shrinks.
#[test]
fn a_posture_objective_does_not_disturb_level_one() {
    let robot = talos();
    let chain = robot
        .chain(Some("base_link"), HANDS[1], MimicMode::Constraint)
        .unwrap();
    let reference: Vec<f64> = chain
        .limits()
        .iter()
        .map(|l| {
            if l.is_bounded() {
                0.5 * (l.lower + l.upper)
            } else {
                0.0
            }
        })
        .collect();
    let plain = Arc::new(
        Model::builder(chain.clone())
            .task(Task::position(HANDS[1]))
            .build()
            .unwrap(),
    );
    let with_posture = Arc::new(
        Model::builder(chain)
            .task(Task::position(HANDS[1]))
            .task(
                Task::posture()
                    .with_reference(reference.clone())
                    .with_gain(0.5),
            )
            .build()
            .unwrap(),
    );
    assert_eq!(with_posture.levels(), 2);
    let settings = Settings::default();
    let mut a = PriorityIk::new(Arc::clone(&plain), PrioritySettings::default(), settings).unwrap();
    let mut b = PriorityIk::new(
        Arc::clone(&with_posture),
        PrioritySettings::default(),
        settings,
    )
    .unwrap();
    let mut rng = SplitMix64::new(1);
    let jac = |model: &Model, q: &[f64]| {
        let c = model.chain();
        let mut s = c.state();
        c.update(&mut s, q).unwrap();
        let mut j = nalgebra::Matrix6xX::zeros(c.dof());
        c.link_jacobian_into(
            &s,
            c.link_id(HANDS[1]).unwrap(),
            &nalgebra::Vector3::zeros(),
            &mut j,
        );
        j
    };
    for _ in 0..20 {
        let q0 = near(&plain, plain.home(), &mut rng, 0.6);
        let goal_q = near(&plain, &q0, &mut rng, 0.05);
        let target = goals_at(&plain, &goal_q);
        let (mut qa, mut qb) = (q0.clone(), q0.clone());
        a.step(&mut qa, &target).unwrap();
        b.step(&mut qb, &target).unwrap();
        let j = jac(&plain, &q0);
        let da = nalgebra::DVector::from_iterator(q0.len(), qa.iter().zip(&q0).map(|(x, y)| x - y));
        let db = nalgebra::DVector::from_iterator(q0.len(), qb.iter().zip(&q0).map(|(x, y)| x - y));
        let (ma, mb) = (
            (&j * &da).fixed_rows::<3>(0).into_owned(),
            (&j * &db).fixed_rows::<3>(0).into_owned(),
        );
        assert!((ma - mb).norm() <= 1e-12, "{}", (ma - mb).norm());
        assert!((&da - &db).norm() > 1e-6, "the posture task moved nothing");
    }
    // tracking a small circle: with the posture task the arm stays closer
    // to the reference, and both track the hand
    let dist = |q: &[f64]| {
        q.iter()
            .zip(&reference)
            .map(|(x, r)| (x - r) * (x - r))
            .sum::<f64>()
            .sqrt()
    };
    let start = near(&plain, &reference, &mut rng, 0.5);
    let centre = goals_at(&plain, &start).first().position;
    let (mut qa, mut qb) = (start.clone(), start.clone());
    let d0 = dist(&start);
    for k in 0..100 {
        let a_ = std::f64::consts::TAU * f64::from(k) / 100.0;
        let p = [
            centre.x,
            centre.y + 0.03 * a_.cos() - 0.03,
            centre.z + 0.03 * a_.sin(),
        ];
        let t = Target::position(p);
        let ra = a.solve(&mut qa, &t).unwrap();
        let rb = b.solve(&mut qb, &t).unwrap();
        assert!(ra.status.is_converged() && rb.status.is_converged());
    }
    assert!(dist(&qb) < dist(&qa), "{} vs {}", dist(&qb), dist(&qa));
    assert!(dist(&qb) < d0, "{} vs {d0}", dist(&qb));
}

/// Conflicting levels: a reachable right-hand target at level 1 and an
/// unreachable left-hand target at level 2. The right hand converges; the
/// left is as close as the right allows; the solve says so.
#[test]
fn with_levels_in_conflict_the_lower_level_is_sacrificed() {
    let robot = talos();
    let chain = robot
        .tree(Some("base_link"), &HANDS, MimicMode::Constraint)
        .unwrap();
    let model = Arc::new(
        Model::builder(chain)
            .task(Task::position(HANDS[1]).with_priority(1))
            .task(Task::position(HANDS[0]).with_priority(2))
            .build()
            .unwrap(),
    );
    let mut solver = PriorityIk::new(
        Arc::clone(&model),
        PrioritySettings::default(),
        Settings::default(),
    )
    .unwrap();
    let mut rng = SplitMix64::new(4);
    let goal_q = near(&model, model.home(), &mut rng, 0.3);
    let reach = goals_at(&model, &goal_q);
    // goals in task order: [right (level 1), left (level 2)]
    let right = *reach.goal(0).unwrap();
    let far = Goal::position([3.0, 2.0, 1.5]); // 3 m away: out of reach
    let target = Target::from_goals(vec![right, far]).unwrap();
    let mut q = model.home().to_vec();
    let report = solver.solve(&mut q, &target).unwrap();
    assert!(!report.status.is_converged());
    assert!(matches!(
        report.status,
        Status::Unreachable | Status::MaxIterations
    ));
    let r = report.tasks.get(HANDS[1]).unwrap();
    let l = report.tasks.get(HANDS[0]).unwrap();
    assert!(r.converged && r.position < 1e-5, "{r:?}");
    assert!(!l.converged && l.position > 1.0, "{l:?}");
    assert!(report.tasks.level_converged(1) && !report.tasks.level_converged(2));
}

/// A manipulability objective at level 2: the hand reaches the same goals
/// and the arm ends further from singular postures than without it.
#[test]
fn a_manipulability_objective_moves_away_from_singularities() {
    let robot = talos();
    let chain = robot
        .chain(Some("base_link"), HANDS[1], MimicMode::Constraint)
        .unwrap();
    // elbow bent (at q = 0 it is straight, at its limit: singular)
    let mut home = vec![0.0; chain.dof()];
    home[chain.variable_index("arm_right_4_joint").unwrap()] = -0.8;
    home[chain.variable_index("arm_right_2_joint").unwrap()] = -0.3;
    let plain = Arc::new(
        Model::builder(chain.clone())
            .task(Task::position(HANDS[1]))
            .home(home.clone())
            .build()
            .unwrap(),
    );
    let with = Arc::new(
        Model::builder(chain)
            .task(Task::position(HANDS[1]))
            .task(Task::manipulability(HANDS[1]))
            .home(home)
            .build()
            .unwrap(),
    );
    let settings = Settings::default();
    let mut a = PriorityIk::new(Arc::clone(&plain), PrioritySettings::default(), settings).unwrap();
    let mut b = PriorityIk::new(Arc::clone(&with), PrioritySettings::default(), settings).unwrap();
    let manip = |q: &[f64]| {
        let c = plain.chain();
        let mut s = c.state();
        c.update(&mut s, q).unwrap();
        let id = c.link_id(HANDS[1]).unwrap();
        let mut j = nalgebra::Matrix6xX::zeros(c.dof());
        c.link_jacobian_into(&s, id, &nalgebra::Vector3::zeros(), &mut j);
        c.manipulability_gradient(&s, id, &j, &mut vec![0.0; c.dof()])
    };
    let mut rng = SplitMix64::new(8);
    let mut better = 0;
    for _ in 0..10 {
        let q0 = near(&plain, plain.home(), &mut rng, 0.3);
        let target = goals_at(&plain, &near(&plain, &q0, &mut rng, 0.02));
        let (mut qa, mut qb) = (q0.clone(), q0.clone());
        // a few control ticks toward the same goal
        for _ in 0..20 {
            a.step(&mut qa, &target).unwrap();
            b.step(&mut qb, &target).unwrap();
        }
        let ra = a.solve(&mut qa, &target).unwrap();
        let rb = b.solve(&mut qb, &target).unwrap();
        assert!(ra.status.is_converged(), "{:?}", ra.status);
        assert!(rb.status.is_converged(), "{:?}", rb.status);
        if manip(&qb) > manip(&qa) + 1e-6 {
            better += 1;
        }
    }
    assert!(better >= 9, "{better} of 10");
}

/// A joint-limits objective at level 2: joints within 10% of a limit move
/// inward while the hand holds its goal.
#[test]
fn a_joint_limits_objective_moves_joints_off_their_limits() {
    let robot = talos();
    let chain = robot
        .chain(Some("base_link"), HANDS[1], MimicMode::Constraint)
        .unwrap();
    let mut home = vec![0.0; chain.dof()];
    home[chain.variable_index("arm_right_4_joint").unwrap()] = -0.8;
    home[chain.variable_index("arm_right_2_joint").unwrap()] = -0.3;
    let model = Arc::new(
        Model::builder(chain)
            .task(Task::position(HANDS[1]))
            .task(Task::joint_limits())
            .home(home)
            .build()
            .unwrap(),
    );
    let mut solver = PriorityIk::new(
        Arc::clone(&model),
        PrioritySettings::default(),
        Settings::default(),
    )
    .unwrap();
    let limits = model.chain().limits().to_vec();
    // the hand where it is at home, from a posture with a joint near a limit
    let target = goals_at(&model, model.home());
    let mut q = model.home().to_vec();
    let j = model.chain().variable_index("arm_right_1_joint").unwrap();
    let l = limits[j];
    q[j] = l.lower + 0.02 * (l.upper - l.lower);
    let margin = |q: &[f64]| (q[j] - l.lower) / (l.upper - l.lower);
    let before = margin(&q);
    for _ in 0..300 {
        solver.step(&mut q, &target).unwrap();
    }
    let report = solver.solve(&mut q, &target).unwrap();
    assert!(report.status.is_converged(), "{:?}", report.status);
    assert!(margin(&q) > before + 0.01, "{before} -> {}", margin(&q));
}

/// Regression (objectives solved as pseudo-inverse levels): a level of
/// posture, joint-limit and manipulability objectives over the 16 joints of
/// bimanual Harmony (33 unit rows) cost a 33×33 pseudo-inverse per
/// iteration, 1.6 ms against 11 µs without the objectives (150×). An
/// objective level is now one gradient projection into the null space of
/// the levels above: the iteration costs a few times the plain one (the
/// bound is 10×, far from the old 150×, so load does not make it flaky).
#[test]
fn regression_objective_levels_cost_a_pseudo_inverse_per_iteration() {
    let harmony =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/harmony/harmony-bimanual.urdf");
    let dir = Scratch::dir(&format!("jointly-objectives-{}", std::process::id()));
    let hands = "urdf = \"URDF\"\n[[task]]\nlink = \"right_hand\"\nkind = \"pose\"\npriority = 1\n\
                 [[task]]\nlink = \"left_hand\"\nkind = \"position\"\npriority = 2\n"
        .replace("URDF", &harmony.display().to_string());
    let objectives = format!(
        "{hands}[[task]]\nkind = \"posture\"\npriority = 3\ngain = 0.5\njoints = [\"left_elbow_flexion\"]\n\
         reference = {{ left_elbow_flexion = -1.0 }}\n[[task]]\nkind = \"joint_limits\"\npriority = 3\n\
         [[task]]\nkind = \"manipulability\"\nlink = \"right_hand\"\npriority = 3\n"
    );
    let load = |text: &str, name: &str| {
        let f = dir.join(name);
        std::fs::write(&f, text).unwrap();
        Arc::new(
            jointly_urdf::load(f.to_str().unwrap(), &jointly_urdf::LoadOptions::default())
                .unwrap()
                .model,
        )
    };
    let plain = load(&hands, "hands.toml");
    let with = load(&objectives, "objectives.toml");
    assert_eq!(with.levels(), 3);
    // What `jointly solve` was given when the slowness was seen: the hands
    // of the shipped model's home, from this model's home (q = 0).
    let target = Target::from_goals(vec![
        Goal::pose(
            [0.456107, -0.265578, 1.083137],
            [0.567368, -0.128254, -0.793397, 0.179349],
        ),
        Goal::position([0.44, 0.28, 1.07]),
    ])
    .unwrap();
    let mut per_iteration = Vec::new();
    for model in [&plain, &with] {
        let mut solver = PriorityIk::new(
            Arc::clone(model),
            PrioritySettings::default(),
            Settings::default(),
        )
        .unwrap();
        let mut best = f64::INFINITY;
        for _ in 0..20 {
            let mut q = model.home().to_vec();
            let t0 = std::time::Instant::now();
            let r = solver.solve(&mut q, &target).unwrap();
            let dt = t0.elapsed().as_secs_f64() / r.iterations.max(1) as f64;
            assert!(r.status.is_converged(), "{:?}", r.status);
            best = best.min(dt);
        }
        per_iteration.push(best);
    }
    let ratio = per_iteration[1] / per_iteration[0];
    assert!(
        ratio < 10.0,
        "an iteration with objectives costs {ratio:.1}× one without ({:.1} µs vs {:.1} µs)",
        per_iteration[1] * 1e6,
        per_iteration[0] * 1e6
    );
}
