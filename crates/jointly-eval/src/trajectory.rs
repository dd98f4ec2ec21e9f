//! Task-space test trajectories of the paper's section IV: a circle (Ø 15 cm)
//! and a square (side 15 cm) in the frontal, sagittal or horizontal plane, at
//! constant or variable speed.
//!
//! # Geometry
//!
//! Every plane is spanned by two world axes `(u, v)` (see [`Plane::axes`]):
//!
//! | plane        | `u` | `v` | constant (normal) axis |
//! |--------------|-----|-----|------------------------|
//! | frontal      | y   | z   | x                      |
//! | sagittal     | x   | z   | y                      |
//! | horizontal   | x   | y   | z                      |
//!
//! The path **starts at** [`TrajectorySpec::start`] (meant to be the hand
//! position of the model's home posture, which satisfies the joint
//! constraints) and **returns to it** at the last sample.
//!
//! * **Circle** of diameter `size`, radius `r = size / 2`: centre
//!   `c = start + r·u`, so the start is the point of the circle at the minimum
//!   `u`. With path parameter `s ∈ [0, 1]` (uniform in arc length) the point is
//!   `c + r·(−cos 2πs · u − sin 2πs · v)`: the circle is traversed
//!   counter-clockwise in the `(u, v)` axes, leaving the start towards `−v`.
//! * **Square** of side `size`: the start is a corner and the square lies on the
//!   `+u`, `+v` side of it; the corners are visited in the order
//!   `start → start + a·u → start + a·u + a·v → start + a·v → start`
//!   (counter-clockwise in `(u, v)`), `s` uniform in perimeter length.
//!
//! If [`TrajectorySpec::center`] is given it overrides `start`: the start is
//! then derived from the centre (`c − r·u` for the circle, the corner
//! `c − (a/2)(u + v)` for the square).
//!
//! # Timing and speed
//!
//! There are `n = points` samples at uniform time stamps `t_k = k·dt`,
//! `dt = duration / (n − 1)`, `k = 0 … n − 1`. Sample `0` has `s = 0` and sample
//! `n − 1` has `s = 1`, so both are *exactly* the start point.
//!
//! * [`Speed::Constant`]: `s_k = k / (n − 1)`, the tip moves at constant speed.
//! * [`Speed::Variable`]: our reading of the paper ("we divided the trajectory
//!   into intervals and randomly picked the samples within each interval, so as
//!   to render different speeds of movement"). With `h = 1 / (n − 1)`, each
//!   interior sample `k = 1 … n − 2` owns the interval
//!   `I_k = [(k − ½)h, (k + ½)h)` of the path parameter (the intervals tile
//!   `[h/2, 1 − h/2)` and are centred on the constant-speed nodes) and
//!   `s_k` is drawn uniformly inside `I_k` with the seeded
//!   [`SplitMix64`] generator. The end samples stay at
//!   `s = 0` and `s = 1`. Time stamps stay uniform, so the path distance
//!   covered per time step varies randomly between `0` and `2h` (times the path
//!   length) around the nominal `h`: the speed varies, the samples stay
//!   strictly increasing along the path.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use jointly_core::frame::normalize_scaled;

use crate::rng::SplitMix64;

/// Default circle diameter / square side of the paper: 15 cm.
pub const DEFAULT_SIZE: f64 = 0.15;
/// Default number of samples. `201` gives 200 steps, so at constant speed the
/// four corners of the square (at `s = 0, ¼, ½, ¾`) are sampled exactly.
pub const DEFAULT_POINTS: usize = 201;
/// Default duration of one lap in seconds (`dt = 0.05 s` with
/// [`DEFAULT_POINTS`]; circle tip speed ≈ 4.7 cm/s, square 6 cm/s).
pub const DEFAULT_DURATION: f64 = 10.0;
/// Default seed for the variable-speed sampling.
pub const DEFAULT_SEED: u64 = 42;
/// Minimum number of samples accepted by [`generate`] (the smoothness metric
/// needs four samples for a third derivative).
pub const MIN_POINTS: usize = 4;
/// Maximum number of samples of a trajectory (generated or read): 100 000,
/// about 30 MB per solver run of an 8-joint model. Larger requests are a
/// [`TrajectoryError::TooManyPoints`], never an allocation failure.
pub const MAX_POINTS: usize = 100_000;
/// Largest circle diameter / square side: 100 m.
pub const MAX_SIZE: f64 = 100.0;
/// Largest |x|, |y|, |z| of a trajectory point, a start or a centre (10⁶ m)
/// and smallest time step (1 µs): the CSV reader's bounds, one definition.
pub use crate::csv::{MAX_COORDINATE, MIN_TIME_STEP};
/// Largest duration (and largest |t|) of a trajectory: the CSV reader's
/// [`crate::csv::MAX_TIME`], 10⁹ s.
pub const MAX_DURATION: f64 = crate::csv::MAX_TIME;

pub use crate::names::ParseEnumError;
use crate::names::named_enum;

named_enum! {
    /// Anatomical plane in which a trajectory lies (world frame: x forward,
    /// y lateral, z up).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
    #[serde(rename_all = "lowercase")]
    pub enum Plane: "plane" {
        /// The y–z plane (x constant).
        Frontal = "frontal",
        /// The x–z plane (y constant).
        Sagittal = "sagittal",
        /// The x–y plane (z constant).
        Horizontal = "horizontal",
    }
}

impl Plane {
    /// Indices `(u, v)` of the world axes spanning the plane (0 = x, 1 = y, 2 = z):
    /// frontal `(1, 2)`, sagittal `(0, 2)`, horizontal `(0, 1)`.
    pub fn axes(self) -> (usize, usize) {
        match self {
            Plane::Frontal => (1, 2),
            Plane::Sagittal => (0, 2),
            Plane::Horizontal => (0, 1),
        }
    }

    /// Index of the world axis normal to the plane (constant along the path).
    pub fn normal_axis(self) -> usize {
        match self {
            Plane::Frontal => 0,
            Plane::Sagittal => 1,
            Plane::Horizontal => 2,
        }
    }

    /// Names of the `(u, v)` axes, e.g. `("y", "z")` for the frontal plane.
    pub fn axis_names(self) -> (&'static str, &'static str) {
        const NAMES: [&str; 3] = ["x", "y", "z"];
        let (u, v) = self.axes();
        (NAMES[u], NAMES[v])
    }

    /// Projects a point onto the plane's `(u, v)` coordinates.
    pub fn project(self, p: [f64; 3]) -> (f64, f64) {
        let (u, v) = self.axes();
        (p[u], p[v])
    }
}

named_enum! {
    /// Shape of a generated trajectory.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
    #[serde(rename_all = "lowercase")]
    pub enum Shape: "shape" {
        /// A circle of diameter [`TrajectorySpec::size`].
        Circle = "circle",
        /// A square of side [`TrajectorySpec::size`].
        Square = "square",
    }
}

named_enum! {
    /// Speed profile along the path (see the [module docs](self)).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
    #[serde(rename_all = "lowercase")]
    pub enum Speed: "speed" {
        /// Samples uniform in path length.
        Constant = "constant",
        /// One seeded random sample per path interval, uniform time stamps.
        Variable = "variable",
    }
}

/// Everything needed to generate a trajectory. Build with
/// [`TrajectorySpec::new`] (paper defaults) and adjust the public fields.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrajectorySpec {
    /// Circle or square.
    pub shape: Shape,
    /// Plane of the path.
    pub plane: Plane,
    /// Circle diameter or square side in metres (default [`DEFAULT_SIZE`]).
    pub size: f64,
    /// Speed profile (default [`Speed::Constant`]).
    pub speed: Speed,
    /// Number of samples, including the start and the final return to it
    /// (default [`DEFAULT_POINTS`], at least [`MIN_POINTS`]).
    pub points: usize,
    /// Time of one lap in seconds (default [`DEFAULT_DURATION`]).
    pub duration: f64,
    /// Seed of the variable-speed sampling (default [`DEFAULT_SEED`]; unused at
    /// constant speed).
    pub seed: u64,
    /// First (and last) point of the path, in metres.
    pub start: [f64; 3],
    /// Optional centre of the shape; when set, `start` is ignored and derived
    /// from it (see [`TrajectorySpec::start_point`]).
    pub center: Option<[f64; 3]>,
    /// Orientation held along the whole path, as a quaternion `[w, x, y, z]`
    /// (normalised by [`generate`]); `None` for a position-only path. For a
    /// pose task the experiments hold the home orientation of the tip.
    #[serde(default)]
    pub orientation: Option<[f64; 4]>,
}

impl TrajectorySpec {
    /// A spec with the paper's defaults (15 cm, constant speed,
    /// [`DEFAULT_POINTS`] samples over [`DEFAULT_DURATION`] s, [`DEFAULT_SEED`])
    /// starting at `start`.
    pub fn new(shape: Shape, plane: Plane, start: [f64; 3]) -> Self {
        Self {
            shape,
            plane,
            size: DEFAULT_SIZE,
            speed: Speed::Constant,
            points: DEFAULT_POINTS,
            duration: DEFAULT_DURATION,
            seed: DEFAULT_SEED,
            start,
            center: None,
            orientation: None,
        }
    }

    /// Returns the spec with `speed` replaced.
    pub fn with_speed(mut self, speed: Speed) -> Self {
        self.speed = speed;
        self
    }

    /// Returns the spec with `seed` replaced.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Returns the spec with the centre override set (the start is then derived).
    pub fn with_center(mut self, center: [f64; 3]) -> Self {
        self.center = Some(center);
        self
    }

    /// Returns the spec holding the orientation `quaternion_wxyz` along the
    /// path (a pose path).
    pub fn with_orientation(mut self, quaternion_wxyz: [f64; 4]) -> Self {
        self.orientation = Some(quaternion_wxyz);
        self
    }

    /// Unit vectors `(u, v)` of the plane.
    fn unit_axes(&self) -> ([f64; 3], [f64; 3]) {
        let (iu, iv) = self.plane.axes();
        let mut u = [0.0; 3];
        let mut v = [0.0; 3];
        u[iu] = 1.0;
        v[iv] = 1.0;
        (u, v)
    }

    /// Offset from the start point to the centre of the shape: `r·u` for the
    /// circle, `(a/2)(u + v)` for the square.
    fn start_to_center(&self) -> [f64; 3] {
        let (u, v) = self.unit_axes();
        let h = self.size / 2.0;
        match self.shape {
            Shape::Circle => scale(u, h),
            Shape::Square => add(scale(u, h), scale(v, h)),
        }
    }

    /// The first (and last) point of the path: `start`, or derived from
    /// `center` when that override is set.
    pub fn start_point(&self) -> [f64; 3] {
        match self.center {
            Some(c) => sub(c, self.start_to_center()),
            None => self.start,
        }
    }

    /// The centre of the circle or square.
    pub fn center_point(&self) -> [f64; 3] {
        match self.center {
            Some(c) => c,
            None => add(self.start, self.start_to_center()),
        }
    }

    /// Checks the fields; [`generate`] calls it. Bounds: `0 < size ≤`
    /// [`MAX_SIZE`], `MIN_POINTS ≤ points ≤ MAX_POINTS`, `0 < duration ≤`
    /// [`MAX_DURATION`] with a time step of at least [`MIN_TIME_STEP`],
    /// start and centre within ±[`MAX_COORDINATE`], a finite non-zero
    /// orientation quaternion.
    ///
    /// # Errors
    /// The first [`TrajectoryError`] found, naming the field.
    pub fn validate(&self) -> Result<(), TrajectoryError> {
        if !(self.size.is_finite() && self.size > 0.0) {
            return Err(TrajectoryError::NotPositive {
                field: "size",
                value: self.size,
            });
        }
        if self.size > MAX_SIZE {
            return Err(TrajectoryError::TooLarge {
                field: "size",
                value: self.size,
                max: MAX_SIZE,
                unit: "m",
            });
        }
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(TrajectoryError::NotPositive {
                field: "duration",
                value: self.duration,
            });
        }
        if self.duration > MAX_DURATION {
            return Err(TrajectoryError::TooLarge {
                field: "duration",
                value: self.duration,
                max: MAX_DURATION,
                unit: "s",
            });
        }
        if self.points < MIN_POINTS {
            return Err(TrajectoryError::TooFewPoints {
                points: self.points,
                min: MIN_POINTS,
            });
        }
        if self.points > MAX_POINTS {
            return Err(TrajectoryError::TooManyPoints {
                points: self.points,
                max: MAX_POINTS,
            });
        }
        let dt = self.duration / (self.points - 1) as f64;
        if dt < MIN_TIME_STEP {
            return Err(TrajectoryError::TimeStep {
                line: None,
                step: dt,
                min: MIN_TIME_STEP,
            });
        }
        check_point("start", self.start)?;
        if let Some(c) = self.center {
            check_point("center", c)?;
        }
        if let Some(q) = self.orientation
            && normalize_scaled(&q).is_none()
        {
            return Err(TrajectoryError::Quaternion { index: None });
        }
        Ok(())
    }

    /// The point at path parameter `s ∈ [0, 1]` (uniform in arc length;
    /// values outside are wrapped, `s = 1` is exactly the start).
    pub fn point_at(&self, s: f64) -> [f64; 3] {
        let s = s.rem_euclid(1.0);
        let (u, v) = self.unit_axes();
        let start = self.start_point();
        match self.shape {
            Shape::Circle => {
                if s == 0.0 {
                    return start;
                }
                let r = self.size / 2.0;
                let c = self.center_point();
                let phi = std::f64::consts::TAU * s;
                add(c, add(scale(u, -r * phi.cos()), scale(v, -r * phi.sin())))
            }
            Shape::Square => {
                let a = self.size;
                let x = 4.0 * s;
                // x in [0, 4): side index and position along it.
                let side = (x.floor() as usize).min(3);
                let f = x - side as f64;
                let (du, dv) = match side {
                    0 => (f, 0.0),
                    1 => (1.0, f),
                    2 => (1.0 - f, 1.0),
                    _ => (0.0, 1.0 - f),
                };
                add(start, add(scale(u, a * du), scale(v, a * dv)))
            }
        }
    }
}

impl Default for TrajectorySpec {
    /// A frontal circle at the origin with the paper defaults.
    fn default() -> Self {
        Self::new(Shape::Circle, Plane::Frontal, [0.0; 3])
    }
}

/// A sampled task-space trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Time stamps in seconds, strictly increasing.
    pub t: Vec<f64>,
    /// Target tip positions in metres, one per time stamp.
    pub positions: Vec<[f64; 3]>,
    /// Optional target orientations as unit quaternions `[w, x, y, z]`, one per
    /// time stamp (`None` for position-only targets).
    pub orientations: Option<Vec<[f64; 4]>>,
}

impl Trajectory {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// `true` if there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The target of sample `k`: a pose when the trajectory has
    /// orientations, else a position.
    pub fn target(&self, k: usize) -> Option<jointly_core::solver::Target> {
        let p = *self.positions.get(k)?;
        Some(match &self.orientations {
            Some(o) => jointly_core::solver::Target::pose(p, *o.get(k)?),
            None => jointly_core::solver::Target::position(p),
        })
    }

    /// Checks what the runner relies on, for trajectories from any source
    /// (a CSV file, user code): 1 to [`MAX_POINTS`] samples, one position
    /// (and orientation) per time stamp, time stamps finite, within
    /// ±[`MAX_DURATION`] and increasing by at least [`MIN_TIME_STEP`],
    /// coordinates within ±[`MAX_COORDINATE`] m, quaternions finite and
    /// non-zero.
    ///
    /// # Errors
    /// The first problem, naming the sample.
    pub fn validate(&self) -> Result<(), TrajectoryError> {
        let n = self.t.len();
        if n == 0 {
            return Err(TrajectoryError::TooFewPoints { points: 0, min: 1 });
        }
        if n > MAX_POINTS {
            return Err(TrajectoryError::TooManyPoints {
                points: n,
                max: MAX_POINTS,
            });
        }
        let lengths = [
            Some(self.positions.len()),
            self.orientations.as_ref().map(Vec::len),
        ];
        if let Some(&Some(bad)) = lengths.iter().find(|l| l.is_some_and(|l| l != n)) {
            return Err(TrajectoryError::Lengths {
                times: n,
                samples: bad,
            });
        }
        for (k, &t) in self.t.iter().enumerate() {
            if !(t.is_finite() && t.abs() <= MAX_DURATION) {
                return Err(TrajectoryError::Time { index: k, value: t });
            }
            if k > 0 {
                let step = t - self.t[k - 1];
                if step.is_nan() || step < MIN_TIME_STEP {
                    return Err(TrajectoryError::TimeStep {
                        line: Some(k),
                        step,
                        min: MIN_TIME_STEP,
                    });
                }
            }
        }
        for (k, p) in self.positions.iter().enumerate() {
            if !p.iter().all(|x| x.is_finite() && x.abs() <= MAX_COORDINATE) {
                return Err(TrajectoryError::Coordinate {
                    index: k,
                    value: *p,
                });
            }
        }
        if let Some(o) = &self.orientations
            && let Some(k) = o.iter().position(|q| normalize_scaled(q).is_none())
        {
            return Err(TrajectoryError::Quaternion { index: Some(k) });
        }
        Ok(())
    }
}

/// Invalid [`TrajectorySpec`] or [`Trajectory`]. Messages name the field or
/// the sample (0-based) and give units.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum TrajectoryError {
    /// A length or duration that must be finite and strictly positive.
    #[error("trajectory: `{field}` must be finite and > 0, got {value}")]
    NotPositive {
        /// Field name (`size`, `duration`).
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A length or duration above its bound.
    #[error("trajectory: `{field}` is {value} {unit}, above the maximum {max} {unit}")]
    TooLarge {
        /// Field name (`size`, `duration`).
        field: &'static str,
        /// The value given.
        value: f64,
        /// The bound.
        max: f64,
        /// The unit of both.
        unit: &'static str,
    },
    /// Too few samples.
    #[error("trajectory: `points` must be at least {min}, got {points}")]
    TooFewPoints {
        /// The value given.
        points: usize,
        /// The minimum accepted.
        min: usize,
    },
    /// Too many samples.
    #[error("trajectory: `points` must be at most {max}, got {points}")]
    TooManyPoints {
        /// The value given.
        points: usize,
        /// The maximum accepted.
        max: usize,
    },
    /// A time step below [`MIN_TIME_STEP`] (or time going backwards).
    #[error(
        "trajectory: {}time step {step} s is below the minimum {min} s",
        sample_prefix(.line)
    )]
    TimeStep {
        /// The sample that ends the step, when known.
        line: Option<usize>,
        /// The step (s).
        step: f64,
        /// The minimum (s).
        min: f64,
    },
    /// A time stamp that is not finite or beyond [`MAX_DURATION`].
    #[error("trajectory: sample {index}: time {value} s is not within ±{MAX_DURATION} s")]
    Time {
        /// The sample.
        index: usize,
        /// Its time stamp.
        value: f64,
    },
    /// A point with a non-finite coordinate (spec fields).
    #[error(
        "trajectory: `{field}` must have finite coordinates within ±{MAX_COORDINATE} m, got {value:?}"
    )]
    NonFinite {
        /// Field name (`start`, `center`).
        field: &'static str,
        /// The value given.
        value: [f64; 3],
    },
    /// A sample position that is not finite or beyond [`MAX_COORDINATE`].
    #[error("trajectory: sample {index}: position {value:?} m is not within ±{MAX_COORDINATE} m")]
    Coordinate {
        /// The sample.
        index: usize,
        /// Its position.
        value: [f64; 3],
    },
    /// A zero or non-finite quaternion.
    #[error(
        "trajectory: {}the orientation quaternion (qw,qx,qy,qz) is zero or not finite",
        sample_prefix(.index)
    )]
    Quaternion {
        /// The sample, or `None` for the spec's held orientation.
        index: Option<usize>,
    },
    /// Positions or orientations not one per time stamp.
    #[error("trajectory: {times} time stamps but {samples} positions or orientations")]
    Lengths {
        /// Number of time stamps.
        times: usize,
        /// The other length.
        samples: usize,
    },
}

fn sample_prefix(k: &Option<usize>) -> String {
    k.map_or_else(String::new, |k| format!("sample {k}: "))
}

fn check_point(field: &'static str, p: [f64; 3]) -> Result<(), TrajectoryError> {
    if p.iter().all(|x| x.is_finite() && x.abs() <= MAX_COORDINATE) {
        Ok(())
    } else {
        Err(TrajectoryError::NonFinite { field, value: p })
    }
}

/// The path parameters `s_k ∈ [0, 1]` of the `points` samples for a speed
/// profile (see the [module docs](self)): `s_0 = 0`, `s_{n−1} = 1`, interior
/// samples at `k·h` (constant) or uniform in `[(k − ½)h, (k + ½)h)` (variable),
/// `h = 1/(n − 1)`. Returns `[0.0]` for `points == 1` and nothing for `0`.
///
/// # Errors
/// [`TrajectoryError::TooManyPoints`] above [`MAX_POINTS`].
pub fn path_parameters(
    points: usize,
    speed: Speed,
    seed: u64,
) -> Result<Vec<f64>, TrajectoryError> {
    if points > MAX_POINTS {
        return Err(TrajectoryError::TooManyPoints {
            points,
            max: MAX_POINTS,
        });
    }
    match points {
        0 => return Ok(Vec::new()),
        1 => return Ok(vec![0.0]),
        _ => {}
    }
    let steps = (points - 1) as f64;
    let mut rng = SplitMix64::new(seed);
    Ok((0..points)
        .map(|k| {
            if k == 0 {
                0.0
            } else if k == points - 1 {
                1.0
            } else {
                match speed {
                    Speed::Constant => k as f64 / steps,
                    Speed::Variable => {
                        let lo = (k as f64 - 0.5) / steps;
                        let hi = (k as f64 + 0.5) / steps;
                        rng.range(lo, hi)
                    }
                }
            }
        })
        .collect())
}

/// Samples the trajectory described by `spec` (see the [module docs](self) for
/// the geometry, timing and the variable-speed reading). `orientations` is
/// the held [`TrajectorySpec::orientation`] at every sample, or `None`.
///
/// # Errors
/// [`TrajectoryError`] naming the offending field (see
/// [`TrajectorySpec::validate`] for the bounds).
///
/// # Examples
/// ```
/// use jointly_eval::trajectory::{generate, Plane, Shape, Speed, TrajectorySpec};
///
/// let start = [0.3, -0.2, 0.1];
/// let spec = TrajectorySpec::new(Shape::Circle, Plane::Frontal, start)
///     .with_speed(Speed::Variable);
/// let traj = generate(&spec)?;
/// assert_eq!(traj.len(), 201);
/// assert_eq!(traj.positions[0], start); // begins exactly at the home hand position
/// assert_eq!(traj.positions.last(), Some(&start)); // and returns to it
/// // Frontal plane: x is constant, the centre is 7.5 cm along +y from the start.
/// let c = spec.center_point();
/// assert_eq!(c, [0.3, -0.2 + 0.075, 0.1]);
/// for p in &traj.positions {
///     assert_eq!(p[0], 0.3);
///     let r = ((p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)).sqrt();
///     assert!((r - 0.075).abs() < 1e-12);
/// }
/// // Uniform time stamps: 10 s over 200 steps.
/// assert!((traj.t[1] - 0.05).abs() < 1e-15);
/// # Ok::<(), jointly_eval::trajectory::TrajectoryError>(())
/// ```
pub fn generate(spec: &TrajectorySpec) -> Result<Trajectory, TrajectoryError> {
    spec.validate()?;
    let s = path_parameters(spec.points, spec.speed, spec.seed)?;
    let dt = spec.duration / (spec.points - 1) as f64;
    let last = spec.points - 1;
    let t = (0..spec.points)
        .map(|k| {
            if k == last {
                spec.duration
            } else {
                k as f64 * dt
            }
        })
        .collect();
    let positions = s.iter().map(|&s| spec.point_at(s)).collect();
    let orientations = match spec.orientation {
        Some(q) => {
            let q = normalize_scaled(&q).ok_or(TrajectoryError::Quaternion { index: None })?;
            Some(vec![q; spec.points])
        }
        None => None,
    };
    Ok(Trajectory {
        t,
        positions,
        orientations,
    })
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn scale(a: [f64; 3], k: f64) -> [f64; 3] {
    [a[0] * k, a[1] * k, a[2] * k]
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
        let d = sub(a, b);
        (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
    }

    fn on_square_perimeter(spec: &TrajectorySpec, p: [f64; 3], tol: f64) -> bool {
        let (iu, iv) = spec.plane.axes();
        let s0 = spec.start_point();
        let a = spec.size;
        let du = p[iu] - s0[iu];
        let dv = p[iv] - s0[iv];
        let inside = du >= -tol && du <= a + tol && dv >= -tol && dv <= a + tol;
        let on_edge =
            du.abs() <= tol || (du - a).abs() <= tol || dv.abs() <= tol || (dv - a).abs() <= tol;
        inside && on_edge
    }

    #[test]
    fn enums_round_trip_through_strings() {
        for p in Plane::ALL {
            assert_eq!(p.to_string().parse::<Plane>(), Ok(p));
        }
        for s in [Speed::Constant, Speed::Variable] {
            assert_eq!(s.to_string().parse::<Speed>(), Ok(s));
        }
        for s in [Shape::Circle, Shape::Square] {
            assert_eq!(s.to_string().parse::<Shape>(), Ok(s));
        }
        assert_eq!(" Frontal ".parse::<Plane>(), Ok(Plane::Frontal));
        let e = "coronal".parse::<Plane>().unwrap_err();
        assert!(e.to_string().contains("coronal"));
        assert!(e.to_string().contains("frontal, sagittal, horizontal"));
        assert!("fast".parse::<Speed>().is_err());
    }

    #[test]
    fn plane_axes_are_documented_ones() {
        assert_eq!(Plane::Frontal.axis_names(), ("y", "z"));
        assert_eq!(Plane::Sagittal.axis_names(), ("x", "z"));
        assert_eq!(Plane::Horizontal.axis_names(), ("x", "y"));
        for p in Plane::ALL {
            let (u, v) = p.axes();
            assert_eq!(u + v + p.normal_axis(), 3);
        }
    }

    #[test]
    fn errors_name_the_field() {
        let base = TrajectorySpec::default();
        let e = generate(&TrajectorySpec {
            size: 0.0,
            ..base.clone()
        })
        .unwrap_err();
        assert!(e.to_string().contains("`size`"), "{e}");
        let e = generate(&TrajectorySpec {
            size: f64::NAN,
            ..base.clone()
        })
        .unwrap_err();
        assert!(e.to_string().contains("`size`"), "{e}");
        let e = generate(&TrajectorySpec {
            duration: -1.0,
            ..base.clone()
        })
        .unwrap_err();
        assert!(e.to_string().contains("`duration`"), "{e}");
        let e = generate(&TrajectorySpec {
            points: 3,
            ..base.clone()
        })
        .unwrap_err();
        assert!(e.to_string().contains("`points`"), "{e}");
        let e = generate(&TrajectorySpec {
            start: [0.0, f64::INFINITY, 0.0],
            ..base.clone()
        })
        .unwrap_err();
        assert!(e.to_string().contains("`start`"), "{e}");
        let e = generate(&base.clone().with_center([f64::NAN, 0.0, 0.0])).unwrap_err();
        assert!(e.to_string().contains("`center`"), "{e}");
        assert!(generate(&TrajectorySpec { points: 4, ..base }).is_ok());
    }

    #[test]
    fn constant_square_hits_the_corners() {
        let start = [0.1, 0.2, 0.3];
        let spec = TrajectorySpec::new(Shape::Square, Plane::Horizontal, start);
        let tr = generate(&spec).unwrap();
        let a = spec.size;
        assert_eq!(tr.positions[0], start);
        assert_eq!(tr.positions[50], [0.1 + a, 0.2, 0.3]);
        assert_eq!(tr.positions[100], [0.1 + a, 0.2 + a, 0.3]);
        assert_eq!(tr.positions[150], [0.1, 0.2 + a, 0.3]);
        assert_eq!(tr.positions[200], start);
        // Constant speed: equal steps along the perimeter.
        for w in tr.positions.windows(2) {
            assert!((dist(w[0], w[1]) - 4.0 * a / 200.0).abs() < 1e-12);
        }
    }

    #[test]
    fn constant_circle_has_equal_chords_and_documented_direction() {
        let spec = TrajectorySpec::new(Shape::Circle, Plane::Sagittal, [0.0; 3]);
        let tr = generate(&spec).unwrap();
        let chord = dist(tr.positions[0], tr.positions[1]);
        for w in tr.positions.windows(2) {
            assert!((dist(w[0], w[1]) - chord).abs() < 1e-12);
        }
        // Leaves the start towards -v (z) ; the quarter point is at -v.
        let q = tr.positions[50];
        assert!(
            (q[0] - 0.075).abs() < 1e-12 && (q[2] + 0.075).abs() < 1e-12,
            "{q:?}"
        );
        // Half way: opposite side, +2r along u (x).
        let h = tr.positions[100];
        assert!((h[0] - 0.15).abs() < 1e-12 && h[2].abs() < 1e-12, "{h:?}");
    }

    #[test]
    fn center_override_derives_start() {
        let c = [0.4, 0.0, 0.2];
        let spec = TrajectorySpec::new(Shape::Circle, Plane::Frontal, [9.0; 3]).with_center(c);
        assert_eq!(spec.start_point(), [0.4, -0.075, 0.2]);
        assert_eq!(spec.center_point(), c);
        let tr = generate(&spec).unwrap();
        assert_eq!(tr.positions[0], spec.start_point());
        let sq = TrajectorySpec::new(Shape::Square, Plane::Sagittal, [9.0; 3]).with_center(c);
        assert_eq!(sq.start_point(), [0.4 - 0.075, 0.0, 0.2 - 0.075]);
    }

    #[test]
    fn variable_speed_is_deterministic_and_seed_dependent() {
        let spec = TrajectorySpec::new(Shape::Circle, Plane::Frontal, [0.0; 3])
            .with_speed(Speed::Variable);
        let a = generate(&spec).unwrap();
        let b = generate(&spec).unwrap();
        let c = generate(&spec.clone().with_seed(43)).unwrap();
        assert_eq!(a, b);
        assert_ne!(a.positions, c.positions);
        assert_eq!(a.t, c.t);
        // The speed really varies.
        let steps: Vec<f64> = a.positions.windows(2).map(|w| dist(w[0], w[1])).collect();
        let max = steps.iter().cloned().fold(0.0, f64::max);
        let min = steps.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(max > 3.0 * min, "min {min} max {max}");
    }

    #[test]
    fn time_stamps_uniform_and_end_at_duration() {
        let spec = TrajectorySpec {
            points: 7,
            duration: 3.0,
            ..TrajectorySpec::default()
        };
        let tr = generate(&spec).unwrap();
        assert_eq!(tr.t, vec![0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0]);
    }

    fn plane_strategy() -> impl Strategy<Value = Plane> {
        prop_oneof![
            Just(Plane::Frontal),
            Just(Plane::Sagittal),
            Just(Plane::Horizontal)
        ]
    }

    fn speed_strategy() -> impl Strategy<Value = Speed> {
        prop_oneof![Just(Speed::Constant), Just(Speed::Variable)]
    }

    proptest! {
        #[test]
        fn circles_lie_on_the_circle(
            plane in plane_strategy(),
            speed in speed_strategy(),
            size in 0.01f64..0.5,
            points in 4usize..400,
            seed in any::<u64>(),
            start in prop::array::uniform3(-1.0f64..1.0),
        ) {
            let spec = TrajectorySpec { size, points, seed, speed,
                ..TrajectorySpec::new(Shape::Circle, plane, start) };
            let tr = generate(&spec).unwrap();
            prop_assert_eq!(tr.positions.len(), points);
            prop_assert_eq!(tr.positions[0], start);
            prop_assert_eq!(tr.positions[points - 1], start);
            let c = spec.center_point();
            let n = plane.normal_axis();
            for p in &tr.positions {
                prop_assert_eq!(p[n], start[n]);
                prop_assert!((dist(*p, c) - size / 2.0).abs() < 1e-12);
            }
        }

        #[test]
        fn squares_lie_on_the_perimeter(
            plane in plane_strategy(),
            speed in speed_strategy(),
            size in 0.01f64..0.5,
            points in 4usize..400,
            seed in any::<u64>(),
            start in prop::array::uniform3(-1.0f64..1.0),
        ) {
            let spec = TrajectorySpec { size, points, seed, speed,
                ..TrajectorySpec::new(Shape::Square, plane, start) };
            let tr = generate(&spec).unwrap();
            prop_assert_eq!(tr.positions[0], start);
            prop_assert_eq!(tr.positions[points - 1], start);
            let n = plane.normal_axis();
            for p in &tr.positions {
                prop_assert_eq!(p[n], start[n]);
                prop_assert!(on_square_perimeter(&spec, *p, 1e-12), "{:?}", p);
            }
        }

        #[test]
        fn variable_parameters_monotone_and_in_their_intervals(
            points in 2usize..1000,
            seed in any::<u64>(),
        ) {
            let s = path_parameters(points, Speed::Variable, seed).unwrap();
            prop_assert_eq!(s.len(), points);
            prop_assert_eq!(s[0], 0.0);
            prop_assert_eq!(s[points - 1], 1.0);
            let steps = (points - 1) as f64;
            for (k, &sk) in s.iter().enumerate().take(points - 1).skip(1) {
                let lo = (k as f64 - 0.5) / steps;
                let hi = (k as f64 + 0.5) / steps;
                prop_assert!(sk >= lo && sk < hi, "k {} s {} [{}, {})", k, sk, lo, hi);
            }
            for w in s.windows(2) {
                prop_assert!(w[1] > w[0]);
            }
            prop_assert_eq!(&s, &path_parameters(points, Speed::Variable, seed).unwrap());
        }
    }
}
