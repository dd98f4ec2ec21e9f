//! Numerical robustness: singular postures (stretched arm, aligned axes),
//! targets on and beyond the workspace boundary, zero-length links, a 1 mm
//! finger and a 10 m crane, continuous joints near ±π, and elevation inputs
//! at 0° and 180°. Every solver must return `Ok` with a meaningful status
//! and finite errors, residuals and q.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::f64::consts::PI;
use std::sync::Arc;

use jointly::constraint::{Elevation, Input, Polynomial, Units};
use jointly::qp::QpKind;
use jointly::solver::{Pinv, Report, Settings, Status, Target};
use jointly::{
    ConstraintSet, Frame, Joint, JointKind, MimicMode, Model, Robot, SolverConfig, SolverKind,
    Task, TaskKind,
};

/// A serial arm along x: joint i sits at the end of link i-1, axes given.
fn arm(name: &str, lengths: &[f64], kinds: &[JointKind], axes: &[[f64; 3]]) -> Robot {
    let n = lengths.len();
    let mut r = Robot::new(name);
    for i in 0..=n {
        r = r.with_link(&format!("l{i}"));
    }
    r = r.with_link("tip");
    for i in 0..n {
        let offset = if i == 0 { 0.0 } else { lengths[i - 1] };
        r = r.with_joint(
            Joint::new(
                &format!("j{i}"),
                kinds[i % kinds.len()].clone(),
                &format!("l{i}"),
                &format!("l{}", i + 1),
            )
            .with_axis(axes[i % axes.len()])
            .with_origin(Frame::from_xyz_rpy([offset, 0.0, 0.0], [0.0; 3])),
        );
    }
    r.with_joint(
        Joint::new("jtip", JointKind::Fixed, &format!("l{n}"), "tip")
            .with_origin(Frame::from_xyz_rpy([lengths[n - 1], 0.0, 0.0], [0.0; 3])),
    )
}

fn model(robot: &Robot, task: TaskKind) -> Arc<Model> {
    let chain = robot.chain(None, "tip", MimicMode::Constraint).unwrap();
    Arc::new(
        Model::builder(chain)
            .name(&robot.name)
            .task(Task::link_task(task, "tip").unwrap())
            .build()
            .unwrap(),
    )
}

const Z: [f64; 3] = [0.0, 0.0, 1.0];
const Y: [f64; 3] = [0.0, 1.0, 0.0];
const X: [f64; 3] = [1.0, 0.0, 0.0];

fn settings() -> SolverConfig {
    SolverConfig::with_settings(
        Settings::default()
            .with_max_iterations(300)
            .with_deadline_us(Some(2_000_000)),
    )
}

fn meaningful(s: &Status) -> bool {
    matches!(
        s,
        Status::Converged
            | Status::MaxIterations
            | Status::Unreachable
            | Status::Deadline
            | Status::Infeasible(_)
    )
}

/// Runs every solver from `seed` to `target`; asserts Ok, a meaningful
/// status, finite output and that a converged report meets the tolerance.
fn run_all(
    what: &str,
    model: &Arc<Model>,
    seed: &[f64],
    target: &Target,
    config: SolverConfig,
) -> Vec<(SolverKind, Report, Vec<f64>)> {
    let mut out = Vec::new();
    for kind in SolverKind::all() {
        let mut solver = kind
            .build_with(Arc::clone(model), &config)
            .unwrap_or_else(|e| panic!("{what}/{kind}: {e}"));
        let mut q = seed.to_vec();
        let r = solver
            .solve(&mut q, target)
            .unwrap_or_else(|e| panic!("{what}/{kind}: {e}"));
        assert!(meaningful(&r.status), "{what}/{kind}: {:?}", r.status);
        assert!(
            r.position_error.is_finite() && r.orientation_error.is_finite(),
            "{what}/{kind}: {r:?}"
        );
        assert!(
            r.constraint_errors.values().iter().all(|v| v.is_finite()),
            "{what}/{kind}: {r:?}"
        );
        assert!(q.iter().all(|v| v.is_finite()), "{what}/{kind}: q {q:?}");
        if r.status.is_converged() {
            assert!(
                r.position_error < config.settings.task_tolerance,
                "{what}/{kind}: {r:?}"
            );
        }
        out.push((kind, r, q));
    }
    out
}

fn converged(runs: &[(SolverKind, Report, Vec<f64>)], kind: SolverKind) -> bool {
    runs.iter()
        .any(|(k, r, _)| *k == kind && r.status.is_converged())
}

#[test]
fn stretched_arm_singular_posture_and_boundary_targets() {
    let r = arm("planar3", &[1.0, 0.8, 0.6], &[JointKind::Revolute], &[Z]);
    let m = model(&r, TaskKind::Position);
    let stretched = [0.0; 3];
    // From the singular stretched posture to an interior target.
    let runs = run_all(
        "stretched->inside",
        &m,
        &stretched,
        &Target::position([1.2, 0.9, 0.0]),
        settings(),
    );
    assert!(converged(&runs, SolverKind::Priority) && converged(&runs, SolverKind::Jik));
    // Exactly on the boundary (the stretched posture itself) and a boundary
    // point at 90°, from a bent seed.
    run_all(
        "on boundary",
        &m,
        &stretched,
        &Target::position([2.4, 0.0, 0.0]),
        settings(),
    );
    let runs = run_all(
        "to boundary",
        &m,
        &[0.3, 0.5, -0.4],
        &Target::position([0.0, 2.4, 0.0]),
        settings(),
    );
    for (k, rep, _) in &runs {
        assert!(rep.position_error < 1e-2, "{k}: {rep:?}");
    }
    // Beyond the boundary: no convergence, the best iterate points at it.
    let runs = run_all(
        "beyond",
        &m,
        &[0.3, 0.5, -0.4],
        &Target::position([0.0, 3.0, 0.0]),
        settings(),
    );
    for (k, rep, _) in &runs {
        assert!(!rep.status.is_converged(), "{k}");
        assert!((rep.position_error - 0.6).abs() < 0.05, "{k}: {rep:?}");
    }
    // Fully folded (another singularity) with a pose target.
    let mp = model(&r, TaskKind::Pose);
    run_all(
        "folded pose",
        &mp,
        &[0.0, PI, PI],
        &Target::pose([0.5, 0.5, 0.0], [0.0, 0.0, 0.0, 1.0]),
        settings(),
    );
}

#[test]
fn aligned_axes_and_zero_length_links() {
    // j0 and j1 coincide (zero-length link 0) with parallel axes: a rank-
    // deficient Jacobian at every posture.
    let r = arm(
        "aligned",
        &[0.0, 1.0, 0.5, 0.3],
        &[JointKind::Revolute],
        &[Z, Z, Y, Z],
    );
    let m = model(&r, TaskKind::Position);
    let runs = run_all(
        "aligned",
        &m,
        &[0.0; 4],
        &Target::position([0.6, 0.6, 0.3]),
        settings(),
    );
    assert!(converged(&runs, SolverKind::Priority));
    // Every link has zero length: the tip never moves.
    let r = arm(
        "point",
        &[0.0, 0.0, 0.0],
        &[JointKind::Revolute],
        &[Z, Y, X],
    );
    let m = model(&r, TaskKind::Position);
    let runs = run_all(
        "zero-length at origin",
        &m,
        &[0.1, 0.2, 0.3],
        &Target::position([0.0; 3]),
        settings(),
    );
    assert!(runs.iter().all(|(_, rep, _)| rep.status.is_converged()));
    let runs = run_all(
        "zero-length elsewhere",
        &m,
        &[0.0; 3],
        &Target::position([0.1, 0.0, 0.0]),
        settings(),
    );
    assert!(runs.iter().all(|(_, rep, _)| !rep.status.is_converged()));
    let mp = model(&r, TaskKind::Pose);
    run_all(
        "zero-length pose",
        &mp,
        &[0.0; 3],
        &Target::pose([0.0; 3], [0.5, 0.5, 0.5, 0.5]),
        settings(),
    );
}

#[test]
fn a_one_millimetre_finger_and_a_ten_metre_crane() {
    // 1 mm finger: three phalanges 0.4 + 0.35 + 0.25 mm, tolerance 10 nm.
    let finger = arm(
        "finger",
        &[4e-4, 3.5e-4, 2.5e-4],
        &[JointKind::Revolute],
        &[Z],
    );
    let m = model(&finger, TaskKind::Position);
    // The adaptive DLS thresholds are absolute (metres): scale them to the
    // finger, or the damping swamps its 1e-3 m singular values.
    let mut s = settings();
    s.settings = s.settings.with_task_tolerance(1e-8);
    let pinv = Pinv::Dls {
        max_damping: 5e-5,
        threshold: 2e-5,
    };
    s.methods.differential.pinv = pinv;
    s.methods.priority.pinv = pinv;
    let home = m.chain().fk(&[0.2, 0.3, 0.2]).unwrap().translation;
    let runs = run_all(
        "finger",
        &m,
        &[0.2, 0.3, 0.2],
        &Target::position([home.x - 1e-4, home.y + 1e-4, 0.0]),
        s.clone(),
    );
    assert!(converged(&runs, SolverKind::Priority) && converged(&runs, SolverKind::Jik));
    run_all(
        "finger beyond",
        &m,
        &[0.2, 0.3, 0.2],
        &Target::position([2e-3, 0.0, 0.0]),
        s.clone(),
    );
    run_all(
        "finger far",
        &m,
        &[0.2, 0.3, 0.2],
        &Target::position([1e3, -1e3, 1e3]),
        s,
    );

    // 10 m crane: slewing about z, luffing boom, prismatic telescope, jib.
    let mut crane = Robot::new("crane");
    for l in ["base", "tower", "boom", "tele", "jib", "hook"] {
        crane = crane.with_link(l);
    }
    let crane = crane
        .with_joint(Joint::new("slew", JointKind::Continuous, "base", "tower"))
        .with_joint(
            Joint::new("luff", JointKind::Revolute, "tower", "boom")
                .with_axis(Y)
                .with_origin(Frame::from_xyz_rpy([0.0, 0.0, 4.0], [0.0; 3]))
                .with_limits(jointly::Limits::position(-1.4, 0.2)),
        )
        .with_joint(
            Joint::new("telescope", JointKind::Prismatic, "boom", "tele")
                .with_axis(X)
                .with_origin(Frame::from_xyz_rpy([3.0, 0.0, 0.0], [0.0; 3]))
                .with_limits(jointly::Limits::position(0.0, 3.0)),
        )
        .with_joint(
            Joint::new("jib", JointKind::Revolute, "tele", "jib")
                .with_axis(Y)
                .with_origin(Frame::from_xyz_rpy([0.5, 0.0, 0.0], [0.0; 3]))
                .with_limits(jointly::Limits::position(-1.5, 1.5)),
        )
        .with_joint(
            Joint::new("hook_joint", JointKind::Fixed, "jib", "hook")
                .with_origin(Frame::from_xyz_rpy([2.5, 0.0, 0.0], [0.0; 3])),
        );
    let chain = crane.chain(None, "hook", MimicMode::Constraint).unwrap();
    let m = Arc::new(Model::builder(chain).name("crane").build().unwrap());
    let seed = [0.0, -0.5, 1.0, 0.2];
    let runs = run_all(
        "crane",
        &m,
        &seed,
        &Target::position([4.0, 3.0, 7.0]),
        settings(),
    );
    assert!(converged(&runs, SolverKind::Priority), "{runs:?}");
    run_all(
        "crane beyond",
        &m,
        &seed,
        &Target::position([30.0, 0.0, 4.0]),
        settings(),
    );
    run_all(
        "crane below ground",
        &m,
        &seed,
        &Target::position([2.0, 0.0, -20.0]),
        settings(),
    );
    // Both in one suite: their scales differ by 10^4.
    let reach = m.chain().fk(&seed).unwrap().translation.norm();
    let tiny = finger_reach(&finger);
    assert!(reach / tiny > 1e3, "{reach} vs {tiny}");
}

fn finger_reach(r: &Robot) -> f64 {
    let m = model(r, TaskKind::Position);
    m.chain().fk(&[0.0; 3]).unwrap().translation.norm()
}

#[test]
fn continuous_joints_near_plus_minus_pi() {
    let r = arm("wheel", &[1.0, 0.5], &[JointKind::Continuous], &[Z]);
    let m = model(&r, TaskKind::Position);
    let eps = 1e-12;
    for seed in [
        [PI - eps, 0.0],
        [-PI + eps, 0.0],
        [PI, -PI],
        [3.0 * PI + eps, -5.0 * PI],
        [1e6 * PI, 0.0],
    ] {
        // A target on the far side of ±π: the shortest way crosses it.
        let runs = run_all(
            "±π",
            &m,
            &seed,
            &Target::position([-1.2, -0.3, 0.0]),
            settings(),
        );
        assert!(converged(&runs, SolverKind::Priority), "{seed:?}");
        assert!(converged(&runs, SolverKind::Jik), "{seed:?}");
    }
    // Pose targets at a rotation of exactly π (the rotation log's hard case),
    // from stretched and folded (singular) seeds: finite, meaningful status.
    let mp = model(&r, TaskKind::Pose);
    for seed in [[0.0, 0.0], [PI - eps, 0.0], [0.0, PI], [0.3, 0.2]] {
        let target = Target::pose([-1.5, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]);
        run_all("pose π", &mp, &seed, &target, settings());
    }
    let runs = run_all(
        "pose π bent",
        &mp,
        &[2.0, 0.5],
        &Target::pose([-1.5, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]),
        settings(),
    );
    assert!(converged(&runs, SolverKind::Priority), "{runs:?}");
}

/// A shoulder with an elevation-driven joint: `scap` (about the vertical,
/// first on the chain) = 0.085·β + 0.0036·β² deg, β = angle between
/// GH→elbow and the downward vertical; `flex` (about y) swings the arm from
/// down (β = 0°) to up (β = 180°), so β = flex on [0, π].
fn shoulder() -> Arc<Model> {
    let r = Robot::new("shoulder")
        .with_link("base")
        .with_link("gh")
        .with_link("upper")
        .with_link("elbow")
        .with_link("hand")
        .with_joint(Joint::new("scap", JointKind::Revolute, "base", "gh").with_axis(Z))
        .with_joint(
            Joint::new("flex", JointKind::Revolute, "gh", "upper")
                .with_axis(Y)
                .with_origin(Frame::from_xyz_rpy([0.0, 0.1, 0.0], [0.0; 3])),
        )
        .with_joint(
            Joint::new("elbow_joint", JointKind::Revolute, "upper", "elbow")
                .with_axis(Y)
                .with_origin(Frame::from_xyz_rpy([0.0, 0.0, -0.3], [0.0; 3])),
        )
        .with_joint(
            Joint::new("wrist", JointKind::Fixed, "elbow", "hand")
                .with_origin(Frame::from_xyz_rpy([0.0, 0.0, -0.25], [0.0; 3])),
        );
    let chain = r.chain(None, "hand", MimicMode::Constraint).unwrap();
    let input =
        Input::Elevation(Elevation::new(&chain, "upper", "elbow", [0.0, 0.0, -1.0]).unwrap());
    let poly =
        Polynomial::new(&chain, "scap", &[0.0, 0.085, 0.0036], Units::Degrees, input).unwrap();
    let set = ConstraintSet::new(&chain, vec![Box::new(poly)]).unwrap();
    Arc::new(
        Model::builder(chain)
            .name("shoulder")
            .constraint_set(set)
            .build()
            .unwrap(),
    )
}

#[test]
fn elevation_inputs_at_zero_and_one_eighty_degrees() {
    let m = shoulder();
    let fk = |q: &[f64]| m.chain().fk(q).unwrap().translation;
    // q = 0: arm straight down, β = 0 exactly (acos at 1: infinite slope).
    let scap_at = |beta_deg: f64| (0.085 * beta_deg + 0.0036 * beta_deg * beta_deg).to_radians();
    let down = [0.0, 0.0, 0.0];
    let up = [scap_at(180.0), PI, 0.0];
    for (what, seed) in [("β=0°", down), ("β=180°", up)] {
        let p = fk(&seed);
        // Stay, move slightly, and move far.
        for (dx, dz) in [(0.0, 0.0), (0.02, 0.01), (0.3, 0.2)] {
            let target = Target::position([p.x + dx, p.y, p.z + dz]);
            run_all(what, &m, &seed, &target, settings());
        }
    }
    // Targets whose solution is exactly at β = 0 / 180°, from elsewhere.
    let mid = [scap_at(90.0), PI / 2.0, -0.3];
    for (what, goal) in [("to β=0°", down), ("to β=180°", up)] {
        let target = Target::position(fk(&goal).into());
        let runs = run_all(what, &m, &mid, &target, settings());
        for (k, rep, _) in &runs {
            assert!(rep.position_error < 0.05, "{what}/{k}: {rep:?}");
        }
    }
    // The shipped Harmony model at its zero posture (arm down) too.
    let h = Arc::new(jointly::load("harmony", &Default::default()).unwrap().model);
    let zero = vec![0.0; h.dof()];
    let p = h.chain().fk(&zero).unwrap().translation;
    run_all(
        "harmony zero",
        &h,
        &zero,
        &Target::position([p.x, p.y + 0.05, p.z + 0.05]),
        settings(),
    );
}

#[test]
fn deadline_returns_the_best_iterate_with_status_deadline() {
    let m = Arc::new(jointly::load("harmony", &Default::default()).unwrap().model);
    let seed = m.home().to_vec();
    let p = m.chain().fk(&seed).unwrap().translation;
    let at_seed = |t: &Target| (t.first().position - p).norm();
    // Out of reach, and no stall or iteration exit: only the deadline ends it.
    let target = Target::position([p.x + 3.0, p.y, p.z]);
    for kind in SolverKind::all() {
        for us in [0_u64, 300, 3_000] {
            let s = Settings::default()
                .with_max_iterations(usize::MAX)
                .with_stall_iterations(usize::MAX)
                .with_deadline_us(Some(us));
            let mut solver = kind.build(Arc::clone(&m), s).unwrap();
            let mut q = seed.clone();
            let r = solver.solve(&mut q, &target).unwrap();
            // The deadline, or before it a vanishing step at a local optimum:
            // `qp-soft`, whose couplings are restored beyond its holding band,
            // reaches one (28 iterations, 2.776 m against 3 m from the seed) where
            // its trust box collapses; the others still step when the deadline comes.
            let vanished = kind == SolverKind::Qp(QpKind::QpSoft)
                && r.status == Status::Unreachable
                && us > 0
                && r.iterations > 0;
            assert!(
                r.status == Status::Deadline || vanished,
                "{kind} {us} µs: {r:?}"
            );
            if us == 0 {
                assert_eq!(r.iterations, 0, "{kind}");
                assert_eq!(q, seed, "{kind}: no step before a zero deadline");
            }
            // Ends within one iteration of the deadline (generous for CI).
            assert!(
                r.time < std::time::Duration::from_micros(us + 50_000),
                "{kind} {us} µs: {:?}",
                r.time
            );
            assert!(q.iter().all(|v| v.is_finite()), "{kind}");
            assert!(
                r.position_error <= at_seed(&target) + 1e-12,
                "{kind}: not the best iterate"
            );
        }
    }
}
