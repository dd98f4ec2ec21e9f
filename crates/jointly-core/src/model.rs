//! A loaded model: a chain, its constraints, the task kind and a home posture.

use crate::chain::Chain;
use crate::constraint::ConstraintSet;
use crate::error::{Result, check_vector};

/// What the end effector must follow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TaskKind {
    /// The tip position (3 rows).
    #[default]
    Position,
    /// The tip position and orientation (6 rows).
    Pose,
}

impl TaskKind {
    /// Number of task rows (3 or 6).
    pub fn rows(self) -> usize {
        match self {
            Self::Position => 3,
            Self::Pose => 6,
        }
    }
    /// `position` or `pose`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Position => "position",
            Self::Pose => "pose",
        }
    }
}

/// A robot model ready for the solvers. `Send + Sync`: share one model
/// read-only between threads, one solver per thread.
#[derive(Debug, Clone)]
pub struct Model {
    /// Model name.
    pub name: String,
    /// The kinematic chain.
    pub chain: Chain,
    /// Joint equality constraints.
    pub constraints: ConstraintSet,
    /// Task kind.
    pub task: TaskKind,
    /// Home posture (projected onto the constraints by [`Model::new`]).
    pub home: Vec<f64>,
    /// Warnings found while loading (shown by `jointly check`).
    pub warnings: Vec<String>,
}

impl Model {
    /// Builds a model; `home` defaults to zeros and is projected onto the
    /// constraints (dependent joints adjusted, the rest kept).
    ///
    /// # Errors
    /// A home of the wrong length or non-finite, or a home that cannot be
    /// projected onto the constraints.
    pub fn new(
        name: &str,
        chain: Chain,
        constraints: ConstraintSet,
        task: TaskKind,
        home: Option<Vec<f64>>,
    ) -> Result<Self> {
        let mut home = home.unwrap_or_else(|| vec![0.0; chain.dof()]);
        check_vector("home", &home, chain.dof())?;
        constraints.project(&chain, &mut home, 1e-12)?;
        let warnings = chain.warnings().to_vec();
        Ok(Self {
            name: name.to_string(),
            chain,
            constraints,
            task,
            home,
            warnings,
        })
    }

    /// Number of variables.
    pub fn dof(&self) -> usize {
        self.chain.dof()
    }
}
