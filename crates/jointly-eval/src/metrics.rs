//! The performance metrics of the paper (section IV-A, Table I).
//!
//! | metric | paper                                   | here                         |
//! |--------|-----------------------------------------|------------------------------|
//! | `I#`   | iterations per trajectory point, median (IQR) | [`median_iqr`] of the counts |
//! | `E3D`  | max Euclidean target–reached distance, mm | [`e3d_mm`]                 |
//! | `Eθ`   | max joint-constraint error, degrees     | [`max_abs`] of the residuals  |
//! | `S_M`  | Σ over joints of ∫\|d³θ/dt³\| dt, a.u.  | [`smoothness`]                |
//! | —      | orientation error of a pose task, degrees (ours) | [`max_abs`] and [`rms`] |
//! | —      | points whose solve did not converge (ours) | counts per status         |
//!
//! All functions are pure and take plain data. Error metrics propagate NaN (a
//! failed solve shows up as NaN instead of being hidden by a `max`).
//!
//! # Aggregation over planes
//!
//! Table I aggregates the three planes. Keep the raw per-point series of each
//! run in a [`RunData`] and reduce them together with [`RunMetrics::from_runs`]
//! (or [`aggregate`]):
//! * `I#`: the per-point iteration counts of all runs are pooled, then the
//!   median and IQR of the pooled sample are taken;
//! * `E3D`, `Eθ`: maximum over all points of all runs (the max of the maxima);
//! * `S_M`: **mean** of the runs' `S_M` (the paper does not say; each run's
//!   jerk is integrated over its own time line — concatenating runs would add
//!   spurious jerk at the joins — and the mean keeps the value comparable to a
//!   single-plane run; multiply by the number of runs for the sum).

use std::borrow::Cow;
use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// Median and interquartile range `Q3 − Q1` of `values`.
///
/// Quantiles use linear interpolation between order statistics, as numpy's
/// default (`method="linear"`, Hyndman & Fan type 7): with the sorted values
/// `x_0 ≤ … ≤ x_{n−1}`, the `p`-quantile is `x_⌊h⌋ + (h − ⌊h⌋)(x_{⌊h⌋+1} − x_⌊h⌋)`
/// with `h = (n − 1)p`; the median is `p = 0.5`, `Q1` is `p = 0.25`, `Q3` is
/// `p = 0.75`. Returns `(NaN, NaN)` for an empty slice. Values are sorted with
/// [`f64::total_cmp`], so NaNs sort last (inputs are expected to be finite).
///
/// # Examples
/// ```
/// use jointly_eval::metrics::median_iqr;
/// assert_eq!(median_iqr(&[1.0, 2.0, 3.0, 4.0]), (2.5, 1.5)); // numpy: Q1 1.75, Q3 3.25
/// assert_eq!(median_iqr(&[4.0, 4.0, 3.0, 4.0, 5.0]), (4.0, 0.0));
/// ```
pub fn median_iqr(values: &[f64]) -> (f64, f64) {
    if values.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mut x = values.to_vec();
    x.sort_by(f64::total_cmp);
    let q = |p: f64| {
        let h = (x.len() - 1) as f64 * p;
        let lo = h.floor() as usize;
        let hi = (lo + 1).min(x.len() - 1);
        let f = h - lo as f64;
        if f == 0.0 {
            x[lo]
        } else {
            x[lo] + f * (x[hi] - x[lo])
        }
    };
    (q(0.5), q(0.75) - q(0.25))
}

/// `E3D`: the maximum Euclidean distance between `targets[k]` and
/// `reached[k]`, converted from metres to millimetres (`1000·max_k ‖p_k − p̂_k‖`).
/// Pairs are taken up to the shorter length; `0` if there are none; NaN if any
/// distance is NaN.
///
/// # Examples
/// ```
/// use jointly_eval::metrics::e3d_mm;
/// let e = e3d_mm(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], &[[0.0, 0.0, 0.0], [1.0, 3e-6, 4e-6]]);
/// assert!((e - 0.005).abs() < 1e-12);
/// ```
pub fn e3d_mm(targets: &[[f64; 3]], reached: &[[f64; 3]]) -> f64 {
    let d = targets.iter().zip(reached).map(|(a, b)| {
        let (dx, dy, dz) = (a[0] - b[0], a[1] - b[1], a[2] - b[2]);
        (dx * dx + dy * dy + dz * dz).sqrt()
    });
    1000.0 * nan_max(d)
}

/// Maximum absolute value (`max_k |v_k|`); `0` for an empty slice, NaN if any
/// value is NaN. Used for the joint-space errors `Eθ` (the residuals are passed
/// already in display units, e.g. degrees).
///
/// # Examples
/// ```
/// use jointly_eval::metrics::max_abs;
/// assert_eq!(max_abs(&[0.5, -2.0, 1.0]), 2.0);
/// assert_eq!(max_abs(&[]), 0.0);
/// ```
pub fn max_abs(values: &[f64]) -> f64 {
    nan_max(values.iter().map(|v| v.abs()))
}

/// Root mean square `sqrt(Σ v_k² / n)`; `0` for an empty slice, NaN if any
/// value is NaN.
///
/// # Examples
/// ```
/// use jointly_eval::metrics::rms;
/// assert_eq!(rms(&[3.0, -3.0]), 3.0);
/// assert_eq!(rms(&[]), 0.0);
/// ```
pub fn rms(values: &[f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    // Scaled by the largest |v| so that squares cannot overflow.
    let m = max_abs(values);
    if m == 0.0 || !m.is_finite() {
        return m;
    }
    let sum: f64 = values.iter().map(|v| (v / m) * (v / m)).sum();
    m * (sum / values.len() as f64).sqrt()
}

/// Max of non-negative values, 0 if empty, NaN if any is NaN.
fn nan_max(values: impl Iterator<Item = f64>) -> f64 {
    let mut m = 0.0_f64;
    for v in values {
        if v.is_nan() {
            return f64::NAN;
        }
        m = m.max(v);
    }
    m
}

/// Movement smoothness `S_M = Σ_j ∫ |d³θ_j/dt³| dt` (paper IV-A.4, after its
/// ref. \[23\]: time integral of the absolute jerk, summed over the joints; in
/// the units of `q` per s², "a.u." in the paper).
///
/// `t` are the sample times (strictly increasing, **not** necessarily uniform)
/// and `q[k]` the joint values at `t[k]` (rows = samples, columns = joints).
///
/// The jerk is estimated with Newton divided differences on the actual time
/// stamps: for each window of four consecutive samples `k … k+3`,
/// `J_k = 6·θ[t_k, t_{k+1}, t_{k+2}, t_{k+3}]`, where
/// `θ[t_i] = θ_i` and `θ[t_i … t_{i+m}] = (θ[t_{i+1} … t_{i+m}] − θ[t_i … t_{i+m−1}]) / (t_{i+m} − t_i)`.
/// This is exact for cubics on any spacing (the derivative of the interpolating
/// cubic). The integral is a rectangle rule over a partition of `[t_0, t_{n−1}]`:
/// `J_k` is held over the middle interval of its window `[t_{k+1}, t_{k+2}]`,
/// except that the first window also covers `[t_0, t_1]` and the last one also
/// `[t_{n−2}, t_{n−1}]`:
///
/// `S_M = Σ_j Σ_{k=0}^{n−4} |J_{j,k}| · (b_{k+1} − b_k)`, with
/// `b_0 = t_0`, `b_k = t_{k+1}` for `0 < k < n−3`, `b_{n−3} = t_{n−1}`.
///
/// So for `θ(t) = a·t³` the result is exactly `6|a|(t_{n−1} − t_0)` (to
/// rounding), and `0` for polynomials of degree ≤ 2.
///
/// Returns `0` for fewer than 4 samples or no joints, and NaN if `t` and `q`
/// differ in length, rows differ in length, or `t` is not strictly increasing.
///
/// # Examples
/// ```
/// use jointly_eval::metrics::smoothness;
/// // θ(t) = 2t³ sampled at uneven times: jerk 12 everywhere, integral 12·T.
/// let t = [0.0, 0.1, 0.35, 0.4, 0.8, 1.0];
/// let q: Vec<Vec<f64>> = t.iter().map(|&t| vec![2.0 * t * t * t, 5.0 * t - 1.0]).collect();
/// assert!((smoothness(&t, &q) - 12.0).abs() < 1e-9);
/// ```
pub fn smoothness<Q: SampleRows + ?Sized>(t: &[f64], q: &Q) -> f64 {
    if t.len() != q.rows() {
        return f64::NAN;
    }
    let n = t.len();
    if n < 4 {
        return 0.0;
    }
    let joints = q.row(0).len();
    if (0..n).any(|k| q.row(k).len() != joints) {
        return f64::NAN;
    }
    if t.windows(2)
        .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
    {
        return f64::NAN;
    }
    // Interval boundaries b_0 … b_{n-3} of the rectangle rule.
    let m = n - 3; // number of jerk estimates
    let bound = |k: usize| {
        if k == 0 {
            t[0]
        } else if k == m {
            t[n - 1]
        } else {
            t[k + 1]
        }
    };
    let mut total = 0.0;
    let mut dd = vec![0.0; n];
    for j in 0..joints {
        // In-place Newton divided differences up to order 3.
        for (k, d) in dd.iter_mut().enumerate() {
            *d = q.row(k)[j];
        }
        for order in 1..=3 {
            for i in 0..n - order {
                dd[i] = (dd[i + 1] - dd[i]) / (t[i + order] - t[i]);
            }
        }
        for (k, d3) in dd.iter().take(m).enumerate() {
            total += (6.0 * d3).abs() * (bound(k + 1) - bound(k));
        }
    }
    total
}

/// Rows of samples, as [`smoothness`] reads them: a `[Vec<f64>]` (rows of
/// any length) or [`Samples`] (one buffer).
pub trait SampleRows {
    /// Number of rows.
    fn rows(&self) -> usize;
    /// Row `k` (`k < rows()`).
    fn row(&self, k: usize) -> &[f64];
}

impl SampleRows for [Vec<f64>] {
    fn rows(&self) -> usize {
        self.len()
    }
    fn row(&self, k: usize) -> &[f64] {
        &self[k]
    }
}

impl SampleRows for Vec<Vec<f64>> {
    fn rows(&self) -> usize {
        self.len()
    }
    fn row(&self, k: usize) -> &[f64] {
        &self[k]
    }
}

impl<const N: usize> SampleRows for [Vec<f64>; N] {
    fn rows(&self) -> usize {
        N
    }
    fn row(&self, k: usize) -> &[f64] {
        &self[k]
    }
}

impl SampleRows for Samples {
    fn rows(&self) -> usize {
        self.len()
    }
    fn row(&self, k: usize) -> &[f64] {
        &self[k]
    }
}

/// A row pushed into [`Samples`] whose length is not the rows' width.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("a sample row of {got} values where the rows have {width}")]
pub struct SampleWidth {
    /// The rows' width.
    pub width: usize,
    /// The offending row's length.
    pub got: usize,
}

/// Samples of equal width in one row-major buffer (rows = samples, e.g. the
/// joint values of each trajectory point): one allocation for a whole run
/// instead of one per point. Indexing gives a row (`samples[k]`, a slice);
/// serialised as a sequence of rows, as a `Vec<Vec<f64>>` would be.
///
/// # Examples
/// ```
/// use jointly_eval::metrics::Samples;
/// let mut q = Samples::with_capacity(2, 3);
/// q.push(&[0.0, 0.1, 0.2]).unwrap();
/// q.push(&[1.0, 1.1, 1.2]).unwrap();
/// assert!(q.push(&[1.0]).is_err()); // every row has the first row's width
/// assert_eq!((q.len(), q.width()), (2, 3));
/// assert_eq!(q[1], [1.0, 1.1, 1.2]);
/// assert_eq!(q.iter().map(|row| row[0]).sum::<f64>(), 1.0);
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Samples {
    width: usize,
    rows: usize,
    values: Vec<f64>,
}

impl Samples {
    /// Empty, with room for `rows` rows of `width` values; the width is
    /// that of the first row pushed.
    pub fn with_capacity(rows: usize, width: usize) -> Self {
        Self {
            width,
            rows: 0,
            values: Vec::with_capacity(rows.saturating_mul(width)),
        }
    }

    /// From rows of one length.
    ///
    /// # Errors
    /// A row whose length differs from the first one's.
    pub fn from_rows<R: AsRef<[f64]>>(rows: &[R]) -> Result<Self, SampleWidth> {
        let width = rows.first().map_or(0, |r| r.as_ref().len());
        let mut out = Self::with_capacity(rows.len(), width);
        for r in rows {
            out.push(r.as_ref())?;
        }
        Ok(out)
    }

    /// Appends a row. The first row sets the width (unless room was made for
    /// another width and nothing is pushed yet: the first row's counts).
    ///
    /// # Errors
    /// A row of another width than the first one's (nothing is appended).
    pub fn push(&mut self, row: &[f64]) -> Result<(), SampleWidth> {
        if self.rows == 0 {
            self.width = row.len();
        } else if row.len() != self.width {
            return Err(SampleWidth {
                width: self.width,
                got: row.len(),
            });
        }
        self.values.extend_from_slice(row);
        self.rows += 1;
        Ok(())
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.rows
    }

    /// No rows.
    pub fn is_empty(&self) -> bool {
        self.rows == 0
    }

    /// Values per row.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Row `k`, if any.
    pub fn get(&self, k: usize) -> Option<&[f64]> {
        (k < self.rows).then(|| &self.values[self.span(k)])
    }

    /// The rows in order.
    pub fn iter(&self) -> SampleIter<'_> {
        SampleIter {
            samples: self,
            next: 0,
        }
    }

    /// Where row `k` is in `values`.
    fn span(&self, k: usize) -> std::ops::Range<usize> {
        k * self.width..(k + 1) * self.width
    }

    /// Every value, row after row.
    pub fn as_slice(&self) -> &[f64] {
        &self.values
    }

    /// The rows as vectors.
    pub fn to_rows(&self) -> Vec<Vec<f64>> {
        self.iter().map(<[f64]>::to_vec).collect()
    }
}

impl std::ops::Index<usize> for Samples {
    type Output = [f64];
    /// Row `k`; panics when `k >= len()`, as a `Vec` index does.
    fn index(&self, k: usize) -> &[f64] {
        assert!(k < self.rows, "sample row {k} of {}", self.rows);
        &self.values[self.span(k)]
    }
}

impl std::ops::IndexMut<usize> for Samples {
    /// Row `k`, to change in place; panics when `k >= len()`.
    fn index_mut(&mut self, k: usize) -> &mut [f64] {
        assert!(k < self.rows, "sample row {k} of {}", self.rows);
        let span = self.span(k);
        &mut self.values[span]
    }
}

/// The rows of [`Samples`] in order ([`Samples::iter`]; nothing allocated).
#[derive(Debug, Clone)]
pub struct SampleIter<'a> {
    samples: &'a Samples,
    next: usize,
}

impl<'a> Iterator for SampleIter<'a> {
    type Item = &'a [f64];
    fn next(&mut self) -> Option<&'a [f64]> {
        let row = self.samples.get(self.next)?;
        self.next += 1;
        Some(row)
    }
    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = self.samples.rows - self.next;
        (left, Some(left))
    }
}

impl ExactSizeIterator for SampleIter<'_> {}

impl<'a> IntoIterator for &'a Samples {
    type Item = &'a [f64];
    type IntoIter = SampleIter<'a>;
    fn into_iter(self) -> SampleIter<'a> {
        self.iter()
    }
}

impl Serialize for Samples {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.iter())
    }
}

impl<'de> Deserialize<'de> for Samples {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let rows = Vec::<Vec<f64>>::deserialize(d)?;
        Self::from_rows(&rows).map_err(serde::de::Error::custom)
    }
}

/// The series of one link task over a tracking run.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TaskSeries {
    /// The task's name (`Task::name`: its link's name unless the model file
    /// names it).
    pub task: String,
    /// Target positions of the task's link (m).
    pub targets: Vec<[f64; 3]>,
    /// Reached positions of the task's link (m).
    pub reached: Vec<[f64; 3]>,
    /// Orientation error per sample in degrees (pose goals only; empty for
    /// position goals).
    #[serde(default)]
    pub orientation_errors: Vec<f64>,
}

impl TaskSeries {
    /// An empty series for `task` with room for `n` samples (`orientation`:
    /// the goals carry an orientation).
    pub fn with_capacity(task: &str, n: usize, orientation: bool) -> Self {
        Self {
            task: task.to_string(),
            targets: Vec::with_capacity(n),
            reached: Vec::with_capacity(n),
            orientation_errors: Vec::with_capacity(if orientation { n } else { 0 }),
        }
    }
}

/// Raw per-point data of one tracking run (one trajectory per link task, one
/// solver), kept so that runs can be pooled (see the
/// [module docs](self#aggregation-over-planes)).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RunData {
    /// Iterations needed for each trajectory point.
    pub iterations: Vec<usize>,
    /// Target, reached position and orientation error of each link task, in
    /// the model's task order (one entry for a single-tip model).
    pub tasks: Vec<TaskSeries>,
    /// Per-constraint residual series in display units (e.g. degrees), keyed by
    /// the column name of Table I (e.g. `"E_theta1"`).
    pub constraint_residuals: BTreeMap<String, Vec<f64>>,
    /// Sample times (s).
    pub t: Vec<f64>,
    /// Joint values per sample (rows = samples, columns = joints), in the units
    /// the smoothness is to be reported in (radians for Table I).
    pub q: Samples,
    /// How each sample's solve ended (`converged`, `max_iterations`, …, the
    /// names of `jointly_core::solver::Status::as_str`, borrowed: nothing is
    /// allocated per sample); may be empty for data that has none.
    #[serde(default)]
    pub statuses: Vec<Cow<'static, str>>,
}

impl RunData {
    /// The series of the first link task (the only one of a single-tip
    /// model), if any.
    pub fn first_task(&self) -> Option<&TaskSeries> {
        self.tasks.first()
    }

    /// Samples whose solve did not converge.
    pub fn failed_points(&self) -> usize {
        self.statuses.iter().filter(|s| *s != "converged").count()
    }

    /// Index of the first sample whose solve did not converge.
    pub fn first_failure(&self) -> Option<usize> {
        self.statuses.iter().position(|s| s != "converged")
    }

    /// Number of samples per status name (only the statuses that occur).
    pub fn status_counts(&self) -> BTreeMap<String, usize> {
        // Counted by name first: one String per status that occurs, not per sample.
        let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
        for s in &self.statuses {
            *counts.entry(s.as_ref()).or_insert(0) += 1;
        }
        counts
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect()
    }
}

/// Table I row for one run or an aggregate of runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunMetrics {
    /// Number of trajectory points the iteration statistics are over.
    pub points: usize,
    /// Median of the iterations per point (`I#`).
    pub iterations_median: f64,
    /// Interquartile range of the iterations per point (the `I#` parenthesis).
    pub iterations_iqr: f64,
    /// Maximum task-space error in millimetres (`E3D`).
    pub e3d_mm: f64,
    /// Maximum absolute residual of each constraint, in the residuals' units
    /// (degrees for Table I's `Eθ1`, `Eθ2`).
    pub constraint_errors_deg: BTreeMap<String, f64>,
    /// Smoothness `S_M` (see [`smoothness`]); for an aggregate, the mean over runs.
    pub smoothness: f64,
    /// Maximum orientation error in degrees (pose targets only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation_error_max_deg: Option<f64>,
    /// Root mean square of the orientation error in degrees over every
    /// sample (pose targets only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation_error_rms_deg: Option<f64>,
    /// Samples whose solve did not converge.
    #[serde(default)]
    pub failed_points: usize,
    /// Samples per status name (`converged`, `max_iterations`, …).
    #[serde(default)]
    pub statuses: BTreeMap<String, usize>,
    /// `E3D` and the orientation errors of each link task, keyed by task
    /// name (the top-level `e3d_mm` and orientation errors are over every
    /// task).
    #[serde(default)]
    pub tasks: BTreeMap<String, TaskMetrics>,
}

/// The task-space errors of one link task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskMetrics {
    /// Maximum position error in millimetres (`E3D` of this task).
    pub e3d_mm: f64,
    /// Maximum orientation error in degrees (pose goals only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation_error_max_deg: Option<f64>,
    /// RMS of the orientation error in degrees (pose goals only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation_error_rms_deg: Option<f64>,
}

impl TaskMetrics {
    /// The metrics of the series of one or more runs of one task.
    fn from_series<'a>(series: impl Iterator<Item = &'a TaskSeries> + Clone) -> Self {
        let e3d = nan_max(series.clone().map(|s| e3d_mm(&s.targets, &s.reached)));
        let o: Vec<f64> = series
            .flat_map(|s| s.orientation_errors.iter().copied())
            .collect();
        let (max, rms_) = if o.is_empty() {
            (None, None)
        } else {
            (Some(max_abs(&o)), Some(rms(&o)))
        };
        Self {
            e3d_mm: e3d,
            orientation_error_max_deg: max,
            orientation_error_rms_deg: rms_,
        }
    }
}

/// Metrics of one run from its raw series: `I#` = [`median_iqr`] of
/// `iterations`, `E3D` = [`e3d_mm`], each constraint's error = [`max_abs`] of its
/// residuals, `S_M` = [`smoothness`]`(t, q)`.
///
/// # Examples
/// ```
/// use std::collections::BTreeMap;
/// use jointly_eval::metrics::run_metrics;
/// let mut res = BTreeMap::new();
/// res.insert("E_theta1".to_string(), vec![0.01, -0.05, 0.02]);
/// let t = [0.0, 1.0, 2.0];
/// let q = vec![vec![0.0], vec![0.1], vec![0.2]];
/// let m = run_metrics(&[3, 4, 4], &[[0.0; 3]; 3], &[[0.0; 3]; 3], &res, &t, &q);
/// assert_eq!((m.iterations_median, m.iterations_iqr), (4.0, 0.5));
/// assert_eq!(m.constraint_errors_deg["E_theta1"], 0.05);
/// assert_eq!(m.e3d_mm, 0.0);
/// ```
pub fn run_metrics(
    iterations: &[usize],
    targets: &[[f64; 3]],
    reached: &[[f64; 3]],
    constraint_residuals: &BTreeMap<String, Vec<f64>>,
    t: &[f64],
    q: &[Vec<f64>],
) -> RunMetrics {
    let it: Vec<f64> = iterations.iter().map(|&i| i as f64).collect();
    let (iterations_median, iterations_iqr) = median_iqr(&it);
    RunMetrics {
        points: iterations.len(),
        iterations_median,
        iterations_iqr,
        e3d_mm: e3d_mm(targets, reached),
        constraint_errors_deg: constraint_residuals
            .iter()
            .map(|(k, v)| (k.clone(), max_abs(v)))
            .collect(),
        smoothness: smoothness(t, q),
        orientation_error_max_deg: None,
        orientation_error_rms_deg: None,
        failed_points: 0,
        statuses: BTreeMap::new(),
        tasks: BTreeMap::new(),
    }
}

impl RunMetrics {
    /// Metrics of a single run (same as [`run_metrics`] on its fields, with
    /// `E3D` and the orientation errors over every link task, and per task
    /// in `tasks`).
    pub fn from_run(run: &RunData) -> Self {
        Self::from_runs(std::slice::from_ref(run))
    }

    /// Aggregate of several runs (e.g. the three planes of Table I): iteration
    /// counts pooled before the median/IQR, max of the maxima for `E3D`, each
    /// constraint (union of the constraint names) and the orientation error,
    /// RMS of the orientation error over every sample, mean of the runs'
    /// `S_M`, failures and status counts summed.
    /// For no runs: 0 points, NaN statistics, no constraints.
    ///
    /// # Examples
    /// ```
    /// use jointly_eval::metrics::{RunData, RunMetrics};
    /// let a = RunData { iterations: vec![1, 1, 1], ..Default::default() };
    /// let b = RunData { iterations: vec![5, 5, 5], ..Default::default() };
    /// let m = RunMetrics::from_runs(&[a, b]);
    /// assert_eq!(m.points, 6);
    /// assert_eq!(m.iterations_median, 3.0); // of the pooled counts, not of the medians
    /// assert_eq!(m.iterations_iqr, 4.0);
    /// ```
    pub fn from_runs<R: std::borrow::Borrow<RunData>>(runs: &[R]) -> Self {
        // (owned runs or references to them: a caller holding its runs elsewhere
        // passes `&[&RunData]` instead of cloning their samples)
        let count = runs.len();
        let runs = || runs.iter().map(std::borrow::Borrow::borrow);
        let it: Vec<f64> = runs()
            .flat_map(|r| r.iterations.iter().map(|&i| i as f64))
            .collect();
        let (iterations_median, iterations_iqr) = median_iqr(&it);
        let mut tasks: BTreeMap<String, TaskMetrics> = BTreeMap::new();
        let mut names: Vec<&str> = Vec::new();
        for r in runs() {
            for s in &r.tasks {
                if !names.contains(&s.task.as_str()) {
                    names.push(&s.task);
                }
            }
        }
        for name in names {
            let series = runs().flat_map(|r| r.tasks.iter().filter(move |s| s.task == name));
            tasks.insert(name.to_string(), TaskMetrics::from_series(series));
        }
        let all = runs().flat_map(|r| r.tasks.iter());
        let overall = TaskMetrics::from_series(all);
        let e3d = if count == 0 { f64::NAN } else { overall.e3d_mm };
        let mut constraint_errors_deg: BTreeMap<String, f64> = BTreeMap::new();
        for r in runs() {
            for (k, v) in &r.constraint_residuals {
                let m = max_abs(v);
                let e = constraint_errors_deg.entry(k.clone()).or_insert(0.0);
                *e = if m.is_nan() || e.is_nan() {
                    f64::NAN
                } else {
                    e.max(m)
                };
            }
        }
        let smoothness = if count == 0 {
            f64::NAN
        } else {
            runs().map(|r| smoothness(&r.t, &r.q)).sum::<f64>() / count as f64
        };
        let mut statuses: BTreeMap<String, usize> = BTreeMap::new();
        for r in runs() {
            for (k, v) in r.status_counts() {
                *statuses.entry(k).or_insert(0) += v;
            }
        }
        RunMetrics {
            points: it.len(),
            iterations_median,
            iterations_iqr,
            e3d_mm: e3d,
            constraint_errors_deg,
            smoothness,
            orientation_error_max_deg: overall.orientation_error_max_deg,
            orientation_error_rms_deg: overall.orientation_error_rms_deg,
            failed_points: runs().map(RunData::failed_points).sum(),
            statuses,
            tasks,
        }
    }
}

/// Aggregates runs for one Table I row; same as [`RunMetrics::from_runs`].
pub fn aggregate(runs: &[RunData]) -> RunMetrics {
    RunMetrics::from_runs(runs)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;
    use proptest::prelude::*;

    #[test]
    fn quartiles_match_numpy_linear() {
        // numpy.percentile([7, 1, 3, 9, 4, 10], [25, 50, 75]) = [3.25, 5.5, 8.5]
        let (m, iqr) = median_iqr(&[7.0, 1.0, 3.0, 9.0, 4.0, 10.0]);
        assert_eq!(m, 5.5);
        assert!((iqr - 5.25).abs() < 1e-12);
        assert_eq!(median_iqr(&[3.0]), (3.0, 0.0));
        let (m, i) = median_iqr(&[]);
        assert!(m.is_nan() && i.is_nan());
        // numpy.percentile([1, 2, 10], [25, 75]) = [1.5, 6.0]
        assert_eq!(median_iqr(&[10.0, 1.0, 2.0]), (2.0, 4.5));
    }

    #[test]
    fn error_maxima_propagate_nan() {
        assert!(max_abs(&[1.0, f64::NAN, 2.0]).is_nan());
        assert!(e3d_mm(&[[0.0; 3]], &[[f64::NAN, 0.0, 0.0]]).is_nan());
        assert_eq!(e3d_mm(&[], &[]), 0.0);
        assert!((e3d_mm(&[[1.0, 2.0, 3.0]], &[[1.0, 2.0, 3.012]]) - 12.0).abs() < 1e-9);
    }

    fn cubic_rows(t: &[f64], a: f64) -> Vec<Vec<f64>> {
        t.iter().map(|&t| vec![a * t * t * t]).collect()
    }

    #[test]
    fn cubic_jerk_uniform_spacing() {
        let t: Vec<f64> = (0..=100).map(|k| k as f64 * 0.05).collect();
        let s = smoothness(&t, &cubic_rows(&t, -1.5));
        assert!((s - 6.0 * 1.5 * 5.0).abs() < 1e-9, "{s}");
    }

    #[test]
    fn cubic_jerk_four_samples() {
        let t = [0.0, 0.3, 0.5, 2.0];
        let s = smoothness(&t, &cubic_rows(&t, 0.7));
        assert!((s - 6.0 * 0.7 * 2.0).abs() < 1e-9, "{s}");
    }

    #[test]
    fn degenerate_inputs() {
        assert_eq!(
            smoothness(&[0.0, 1.0, 2.0], &[vec![0.0], vec![1.0], vec![8.0]]),
            0.0
        );
        assert_eq!(smoothness(&[], &[]), 0.0);
        assert!(smoothness(&[0.0, 1.0], &[vec![0.0]]).is_nan());
        let t = [0.0, 1.0, 1.0, 2.0];
        assert!(smoothness(&t, &cubic_rows(&t, 1.0)).is_nan());
        let ragged = vec![vec![0.0], vec![0.0, 1.0], vec![0.0], vec![0.0]];
        assert!(smoothness(&[0.0, 1.0, 2.0, 3.0], &ragged).is_nan());
        // No joints.
        assert_eq!(
            smoothness(&[0.0, 1.0, 2.0, 3.0], &[vec![], vec![], vec![], vec![]]),
            0.0
        );
    }

    #[test]
    fn sums_over_joints() {
        let t: Vec<f64> = (0..20).map(|k| (k as f64).powf(1.3) * 0.1).collect();
        let q: Vec<Vec<f64>> = t
            .iter()
            .map(|&t| vec![t.powi(3), -2.0 * t.powi(3) + t * t, 4.0])
            .collect();
        let span = t[19] - t[0];
        assert!((smoothness(&t, &q) - 18.0 * span).abs() < 1e-8);
    }

    #[test]
    fn sine_converges_to_analytic_value() {
        // θ = sin(t) on [0, 2π]: ∫|−cos t| dt = 4.
        let n = 2001;
        let t: Vec<f64> = (0..n)
            .map(|k| std::f64::consts::TAU * k as f64 / (n - 1) as f64)
            .collect();
        let q: Vec<Vec<f64>> = t.iter().map(|&t| vec![t.sin()]).collect();
        let s = smoothness(&t, &q);
        assert!((s - 4.0).abs() < 1e-3, "{s}");
    }

    #[test]
    fn aggregate_pools_and_maxes() {
        let mut r1 = RunData {
            iterations: vec![1, 2, 3],
            tasks: vec![TaskSeries {
                task: "tip".into(),
                targets: vec![[0.0; 3]; 2],
                reached: vec![[0.001, 0.0, 0.0], [0.0; 3]],
                ..Default::default()
            }],
            ..Default::default()
        };
        r1.constraint_residuals.insert("a".into(), vec![0.1, -0.3]);
        let mut r2 = RunData {
            iterations: vec![4, 5],
            tasks: vec![TaskSeries {
                task: "tip".into(),
                targets: vec![[0.0; 3]],
                reached: vec![[0.0, 0.002, 0.0]],
                ..Default::default()
            }],
            ..Default::default()
        };
        r2.constraint_residuals.insert("a".into(), vec![0.2]);
        r2.constraint_residuals.insert("b".into(), vec![-1.0]);
        let t: Vec<f64> = (0..10).map(|k| k as f64).collect();
        r1.t = t.clone();
        r1.q = Samples::from_rows(&cubic_rows(&t, 1.0)).unwrap(); // S_M = 54
        r2.t = t.clone();
        r2.q = Samples::from_rows(&cubic_rows(&t, 0.0)).unwrap(); // S_M = 0
        let m = aggregate(&[r1.clone(), r2.clone()]);
        // borrowed runs (what `ExperimentRuns::metrics` passes) give the same metrics
        assert_eq!(RunMetrics::from_runs(&[&r1, &r2]), m);
        assert_eq!(m.points, 5);
        assert_eq!((m.iterations_median, m.iterations_iqr), (3.0, 2.0));
        assert!((m.e3d_mm - 2.0).abs() < 1e-12);
        assert_eq!(m.constraint_errors_deg["a"], 0.3);
        assert_eq!(m.constraint_errors_deg["b"], 1.0);
        assert!((m.smoothness - 27.0).abs() < 1e-9);
        let single = RunMetrics::from_runs(std::slice::from_ref(&r1));
        assert_eq!(single, RunMetrics::from_run(&r1));
        let empty = aggregate(&[]);
        assert_eq!(empty.points, 0);
        assert!(empty.iterations_median.is_nan());
        let json = serde_json::to_string(&m).unwrap();
        assert!(json.contains("\"iterations_median\":3.0"), "{json}");
    }

    proptest! {
        #[test]
        fn cubic_jerk_any_spacing(
            seed in any::<u64>(),
            n in 4usize..100,
            a in -3.0f64..3.0,
            t0 in 0.0f64..1.0,
        ) {
            let mut rng = SplitMix64::new(seed);
            let mut t = vec![t0];
            for _ in 1..n {
                let last = t[t.len() - 1];
                t.push(last + rng.range(0.02, 0.2));
            }
            let s = smoothness(&t, &cubic_rows(&t, a));
            let expected = 6.0 * a.abs() * (t[n - 1] - t0);
            prop_assert!((s - expected).abs() < 1e-9 * expected.max(1.0), "{} vs {}", s, expected);
        }

        #[test]
        fn low_degree_polynomials_have_zero_jerk(
            seed in any::<u64>(),
            n in 4usize..100,
            c in prop::array::uniform3(-3.0f64..3.0),
        ) {
            let mut rng = SplitMix64::new(seed);
            let mut t = vec![0.0];
            for _ in 1..n {
                let last = t[t.len() - 1];
                t.push(last + rng.range(0.02, 0.2));
            }
            let q: Vec<Vec<f64>> = t.iter()
                .map(|&t| vec![c[0] + c[1] * t, c[0] + c[1] * t + c[2] * t * t])
                .collect();
            // Third divided differences of exact data are zero; of rounded
            // data they are ~ε·|q|/h³ per estimate, integrated over the
            // duration (regression: |q| ≈ 1 200 and h = 0.02 gave 1e-9+).
            let qmax = q.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
            let hmin = t.windows(2).map(|w| w[1] - w[0]).fold(f64::INFINITY, f64::min);
            let rounding = 64.0 * f64::EPSILON * qmax / hmin.powi(3) * t[n - 1];
            let s = smoothness(&t, &q);
            prop_assert!(s.abs() < 1e-9 + rounding, "{} (rounding bound {})", s, rounding);
        }

        #[test]
        fn iqr_nonnegative_and_median_within_range(
            v in prop::collection::vec(-1e6f64..1e6, 1..100),
        ) {
            let (m, iqr) = median_iqr(&v);
            let lo = v.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            prop_assert!(iqr >= 0.0);
            prop_assert!(m >= lo && m <= hi);
        }
    }
}
