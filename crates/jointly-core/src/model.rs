//! A model ready for the solvers: a chain, its joint couplings, its tasks and
//! a home posture, validated together once by [`ModelBuilder::build`].
//!
//! ## The home rule
//! Without a given home, each variable starts at 0 if 0 is within its
//! limits, else at the middle of its range (at its finite bound when only
//! one is finite). The posture is then projected onto the constraints (only
//! the dependent joints move). A given home is kept as given (then
//! projected). Either way, a home value outside its joint's limits, and a
//! constraint that asks its dependent joint for a value outside the joint's
//! limits at home, are [`Warning`]s naming the joint.

use std::sync::{Arc, OnceLock};

use crate::chain::Chain;
use crate::constraint::{ConstraintSet, JointEquality};
use crate::error::{ModelError, Result, check_given};
use crate::task::{Task, TaskKind};
use crate::warning::{Range, Value, Warning};

/// A robot model ready for the solvers. `Send + Sync`: share one model
/// read-only between threads, one solver per thread. Its parts are
/// validated together and cannot be swapped afterwards.
///
/// # Examples
/// ```
/// use jointly_core::{Frame, Joint, JointKind, Limits, MimicMode, Model, Robot, Task};
/// let robot = Robot::new("arm")
///     .with_link("base").with_link("l1").with_link("l2").with_link("tip")
///     .with_joint(Joint::new("j1", JointKind::Revolute, "base", "l1")
///         .with_limits(Limits::position(0.5, 2.0)))
///     .with_joint(Joint::new("j2", JointKind::Revolute, "l1", "l2")
///         .with_origin(Frame::from_xyz_rpy([1.0, 0.0, 0.0], [0.0; 3]))
///         .with_mimic("j1", -1.0, 0.0))
///     .with_joint(Joint::new("t", JointKind::Fixed, "l2", "tip")
///         .with_origin(Frame::from_xyz_rpy([1.0, 0.0, 0.0], [0.0; 3])));
/// let chain = robot.chain(None, "tip", MimicMode::Constraint)?;
/// let model = Model::builder(chain).name("arm").task(Task::position("tip")).build()?;
/// assert_eq!(model.constraints().len(), 1); // the URDF mimic became a constraint
/// assert_eq!(model.home(), &[1.25, -1.25]); // mid-range (0 is outside [0.5, 2]), projected
/// # Ok::<(), jointly_core::ModelError>(())
/// ```
#[derive(Debug, Clone)]
pub struct Model {
    name: String,
    chain: Chain,
    constraints: ConstraintSet,
    tasks: Vec<Task>,
    link_tasks: Vec<usize>,
    levels: usize,
    home: Vec<f64>,
    warnings: Vec<Warning>,
    /// [`Model::coupling_pattern`], found on first use.
    coupling_pattern: OnceLock<Vec<Vec<usize>>>,
}

impl Model {
    /// Starts building a model on `chain`.
    pub fn builder(chain: Chain) -> ModelBuilder {
        ModelBuilder {
            name: chain.tip().to_string(),
            chain,
            items: Vec::new(),
            set: None,
            mimics: true,
            tasks: Vec::new(),
            home: None,
            warnings: Vec::new(),
        }
    }

    /// Model name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// The kinematic chain.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }
    /// The joint couplings.
    pub fn constraints(&self) -> &ConstraintSet {
        &self.constraints
    }

    /// The structural non-zeros of the coupling Jacobian, per variable: the couplings
    /// whose row has a non-zero in that column anywhere the sampling looked (the home
    /// posture and 16 random postures within the limits, fixed seed). Found on first use
    /// and kept with the model (17 FK and coupling-Jacobian evaluations), so the solvers
    /// built on one model share it. A sparse solver must still widen it when a later
    /// posture shows a non-zero outside it (an input that is exactly zero at every sample).
    ///
    /// # Examples
    /// ```
    /// use jointly_core::{Frame, Joint, JointKind, MimicMode, Model, Robot, Task};
    /// let o = Frame::from_xyz_rpy([1.0, 0.0, 0.0], [0.0; 3]);
    /// let robot = Robot::new("arm")
    ///     .with_link("base").with_link("l1").with_link("l2").with_link("l3")
    ///     .with_joint(Joint::new("j1", JointKind::Revolute, "base", "l1"))
    ///     .with_joint(Joint::new("j2", JointKind::Revolute, "l1", "l2").with_origin(o))
    ///     .with_joint(Joint::new("j3", JointKind::Revolute, "l2", "l3").with_origin(o)
    ///         .with_mimic("j2", 0.5, 0.0));
    /// let chain = robot.chain(None, "l3", MimicMode::Constraint)?;
    /// let model = Model::builder(chain).task(Task::position("l3")).build()?;
    /// // one coupling, j3 = 0.5 j2: its row touches j2 and j3, not j1
    /// assert_eq!(model.coupling_pattern(), &[vec![], vec![0], vec![0]]);
    /// # Ok::<(), jointly_core::ModelError>(())
    /// ```
    pub fn coupling_pattern(&self) -> &[Vec<usize>] {
        self.coupling_pattern
            .get_or_init(|| self.sample_coupling_pattern())
    }

    fn sample_coupling_pattern(&self) -> Vec<Vec<usize>> {
        use crate::rng::SplitMix64;
        use crate::solver::{RowMatrix, sample_within_limits};
        let chain = &self.chain;
        let (n, p) = (self.dof(), self.constraints.len());
        let mut pattern = vec![Vec::new(); n];
        if p == 0 {
            return pattern;
        }
        let mut state = chain.state();
        let mut residuals = vec![0.0; p];
        let mut rows = RowMatrix::zeros(p, n);
        let mut q = self.home.clone();
        let mut rng = SplitMix64::new(0x5eed_c0de);
        let mut hit = vec![false; p * n];
        for draw in 0..17 {
            if draw > 0 {
                sample_within_limits(chain.limits(), &mut rng, &mut q);
            }
            if chain.update(&mut state, &q).is_err() {
                continue;
            }
            self.constraints
                .jacobian_into(chain, &state, &mut residuals, &mut rows);
            for (h, v) in hit.iter_mut().zip(rows.view().as_slice()) {
                *h |= *v != 0.0;
            }
        }
        for (j, col) in pattern.iter_mut().enumerate() {
            col.extend((0..p).filter(|&k| hit[k * n + j]));
        }
        pattern
    }
    /// Every task, in the order given.
    pub fn tasks(&self) -> &[Task] {
        &self.tasks
    }
    /// The link tasks (which take goals), in the order given: a
    /// [`crate::solver::Target`] has one goal per entry.
    pub fn link_tasks(&self) -> Vec<&Task> {
        self.link_tasks.iter().map(|&i| &self.tasks[i]).collect()
    }
    /// Indices (into [`Model::tasks`]) of the link tasks, in goal order.
    pub fn link_task_indices(&self) -> &[usize] {
        &self.link_tasks
    }
    /// Number of priority levels of the tasks (1 for a single task).
    pub fn levels(&self) -> usize {
        self.levels
    }
    /// The kind of the first link task (the model's task for single-task
    /// models).
    pub fn task_kind(&self) -> TaskKind {
        self.link_tasks
            .first()
            .map_or(TaskKind::Position, |&i| self.tasks[i].kind())
    }
    /// The home posture (see the module docs).
    pub fn home(&self) -> &[f64] {
        &self.home
    }
    /// Warnings found while building (and loading) the model.
    pub fn warnings(&self) -> &[Warning] {
        &self.warnings
    }
    /// Number of variables (the length of q).
    pub fn dof(&self) -> usize {
        self.chain.dof()
    }

    /// Warnings about a posture `q` against this model: values outside
    /// their limits, and constraints whose dependent value at `q` is outside
    /// the dependent joint's limits. Allocates; for reports, not hot paths.
    ///
    /// # Errors
    /// A q of the wrong length or non-finite.
    pub fn posture_warnings(&self, q: &[f64]) -> Result<Vec<Warning>, crate::SolveError> {
        crate::error::check_input("q", q, self.dof())?;
        let mut out = Vec::new();
        let limits = self.chain.limits();
        for (i, (v, l)) in q.iter().zip(limits).enumerate() {
            if !l.contains(*v) {
                let j = self.chain.variable_joint(i);
                out.push(Warning::HomeOutsideLimits {
                    joint: j.name.clone(),
                    value: Value {
                        value: *v,
                        angular: j.is_angular(),
                    },
                    limits: range(l, j.is_angular()),
                });
            }
        }
        let mut state = self.chain.state();
        self.chain.update(&mut state, q)?;
        for c in self.constraints.iter() {
            let d = c.dependent();
            let wanted = c.target(&self.chain, &state);
            let l = &limits[d];
            if wanted.is_finite() && !l.contains(wanted) {
                let j = self.chain.variable_joint(d);
                out.push(Warning::ConstraintOutsideLimits {
                    constraint: c.name().to_string(),
                    joint: j.name.clone(),
                    value: Value {
                        value: wanted,
                        angular: j.is_angular(),
                    },
                    limits: range(l, j.is_angular()),
                });
            }
        }
        Ok(out)
    }
}

fn range(l: &crate::Limits, angular: bool) -> Range {
    Range {
        lower: l.lower,
        upper: l.upper,
        angular,
    }
}

/// The default home value of a joint with limits `l` (module docs).
pub fn default_home_value(l: &crate::Limits) -> f64 {
    if l.contains(0.0) {
        0.0
    } else if l.is_bounded() {
        0.5 * (l.lower + l.upper)
    } else if l.lower.is_finite() {
        l.lower
    } else {
        l.upper
    }
}

/// Builds a [`Model`]: see [`Model::builder`].
///
/// Defaults: the URDF mimics of the chain become `Linear` constraints (in
/// [`crate::MimicMode::Constraint`]), before the constraints added here;
/// one position task on the chain's tip when no task is added; the home
/// rule of the module docs.
#[derive(Debug)]
pub struct ModelBuilder {
    chain: Chain,
    name: String,
    items: Vec<Arc<dyn JointEquality>>,
    set: Option<ConstraintSet>,
    mimics: bool,
    tasks: Vec<Task>,
    home: Option<Vec<f64>>,
    warnings: Vec<Warning>,
}

impl ModelBuilder {
    /// Names the model (default: the tip link's name).
    pub fn name(mut self, name: &str) -> Self {
        self.name = name.to_string();
        self
    }

    /// Adds a joint coupling.
    pub fn constraint(mut self, c: impl JointEquality + 'static) -> Self {
        self.items.push(Arc::new(c));
        self
    }

    /// Adds a boxed joint coupling.
    pub fn boxed_constraint(mut self, c: Box<dyn JointEquality>) -> Self {
        self.items.push(Arc::from(c));
        self
    }

    /// Adds every constraint of a set validated on this chain (e.g. the set
    /// of another model on the same chain, to add user constraints to a
    /// shipped model).
    pub fn constraint_set(mut self, set: ConstraintSet) -> Self {
        self.set = Some(set);
        self
    }

    /// Does not turn the chain's URDF mimics into constraints (for a caller
    /// that adds them itself, e.g. from [`ConstraintSet::from_mimics`]).
    pub fn without_mimic_constraints(mut self) -> Self {
        self.mimics = false;
        self
    }

    /// Adds a task.
    pub fn task(mut self, task: Task) -> Self {
        self.tasks.push(task);
        self
    }

    /// Sets the home posture (one value per variable, rad or m).
    pub fn home(mut self, home: Vec<f64>) -> Self {
        self.home = Some(home);
        self
    }

    /// Adds a warning found by the caller (a loader), kept with the model's.
    pub fn warning(mut self, warning: Warning) -> Self {
        self.warnings.push(warning);
        self
    }

    /// Validates everything together and builds the model.
    ///
    /// # Errors
    /// A constraint set validated on another chain, constraint errors
    /// ([`ConstraintSet::new`]), bad tasks (unknown links or joints, gaps
    /// in the priority levels, bad weights), a home of the wrong length or
    /// non-finite, a home that cannot be projected onto the constraints.
    pub fn build(self) -> Result<Model> {
        let Self {
            chain,
            name,
            items,
            set,
            mimics,
            mut tasks,
            home,
            warnings: given,
        } = self;
        let mut all: Vec<Arc<dyn JointEquality>> = Vec::new();
        if mimics {
            all.extend(ConstraintSet::from_mimics(&chain)?.arcs().iter().cloned());
        }
        if let Some(set) = set {
            if !set.is_for(&chain) {
                return Err(ModelError::BadConstraint {
                    joint: set.names().join(", "),
                    message: "the constraint set was validated on another chain".into(),
                });
            }
            all.extend(set.arcs().iter().cloned());
        }
        all.extend(items);
        let constraints = ConstraintSet::from_arcs(&chain, all)?;

        let mut warnings: Vec<Warning> = chain.warnings().to_vec();
        warnings.extend(given);

        let mut home = match home {
            Some(h) => {
                check_given("home", &h, chain.dof())?;
                h
            }
            None => chain.limits().iter().map(default_home_value).collect(),
        };
        constraints
            .project(&chain, &mut home, 1e-12)
            .map_err(|e| ModelError::BadHome {
                constraints: constraints.names().join(", "),
                message: e.to_string(),
            })?;

        if tasks.is_empty() {
            tasks.push(Task::position(chain.tip()));
        }
        for t in &mut tasks {
            t.resolve(&chain, &home)?;
        }
        let mut names: Vec<&str> = Vec::new();
        for t in &tasks {
            if names.contains(&t.name()) {
                return Err(ModelError::BadTask {
                    task: t.name().to_string(),
                    message: "two tasks have this name; give one a name with `name`".into(),
                });
            }
            names.push(t.name());
        }
        let levels = tasks.iter().map(Task::priority).max().unwrap_or(1);
        for level in 1..=levels {
            if !tasks.iter().any(|t| t.priority() == level) {
                return Err(ModelError::BadTask {
                    task: tasks
                        .iter()
                        .find(|t| t.priority() > level)
                        .map_or_else(String::new, |t| t.name().to_string()),
                    message: format!(
                        "priority levels must be contiguous from 1, but no task has priority {level}"
                    ),
                });
            }
        }
        let link_tasks: Vec<usize> = (0..tasks.len())
            .filter(|&i| tasks[i].kind().is_link_task())
            .collect();
        if link_tasks.is_empty() {
            return Err(ModelError::BadTask {
                task: names.join(", "),
                message: "a model needs at least one position, orientation or pose task".into(),
            });
        }
        let mut model = Model {
            name,
            chain,
            constraints,
            tasks,
            link_tasks,
            levels,
            home,
            warnings,
            coupling_pattern: OnceLock::new(),
        };
        let posture = model
            .posture_warnings(&model.home)
            .map_err(|e| ModelError::BadHome {
                constraints: String::new(),
                message: e.to_string(),
            })?;
        model.warnings.extend(posture);
        Ok(model)
    }
}
