//! A table of reachable postures for restart seeds near a target: random
//! postures that hold the couplings within the limits, keyed by the poses
//! of the model's task links, in a k-d tree.
//!
//! Key of one link task: its position (m) for position tasks, its unit
//! quaternion (w ≥ 0) times a length for orientation tasks, both for pose
//! tasks. The length is the RMS distance of the sampled task positions
//! from their mean (1 m without a position), so a quaternion difference
//! weighs like a displacement across the workspace. q and −q are the same
//! rotation: a query whose quaternion is closer to the w = 0 boundary than
//! its current k-th neighbour is repeated with the quaternion flipped.
//!
//! Built once per model: [`PostureTable::shared`] caches it for as long as
//! the model lives, so solvers and batches made one after the other from
//! the same `Arc<Model>` share one table; queries allocate nothing.

use std::sync::{Arc, Mutex, Weak};

use crate::chain::KinematicState;
use crate::constraint::Projector;
use crate::model::Model;
use crate::rng::SplitMix64;
use crate::solver::target::Target;
use crate::task::TaskKind;

use super::sampling::{project_within_limits, sample_within_limits};

/// Points per leaf of the tree.
const LEAF: usize = 4;
/// Approximate search: a cell is skipped unless it may hold a point
/// (1 + ε) times closer than the k-th found, ε = 1 (squared: 4). Measured
/// on the Panda (1 000 targets, callgrind): ε = 0 costs 40 k instructions
/// per target for the queries, ε = 1 12 k, with the same iterations.
const SLACK: f64 = 4.0;
/// Random draws per posture kept before the build gives up on a model
/// whose couplings are hard to meet within the limits.
const DRAWS_PER_POSTURE: usize = 20;

/// One node of the k-d tree: an inner split or a leaf range.
#[derive(Debug, Clone, Copy)]
struct Node {
    /// Split dimension (inner nodes).
    dim: u32,
    /// Index of the right child (inner nodes); 0 for a leaf.
    right: u32,
    /// Leaf: first point; inner: unused.
    start: u32,
    /// Leaf: one past the last point.
    end: u32,
    /// Split value (inner nodes).
    split: f64,
}

/// The k nearest postures of a query, best first (see
/// [`PostureTable::nearest`]). Holds its own buffers: reuse it.
#[derive(Debug, Clone, Default)]
pub struct Neighbours {
    /// (squared weighted distance, point index in tree order).
    found: Vec<(f64, u32)>,
    k: usize,
    key: Vec<f64>,
    flipped: Vec<f64>,
    weight: Vec<f64>,
    off: Vec<f64>,
    /// Leaves a search may scan before it stops opening new cells.
    max_leaves: usize,
    /// Leaves scanned by the current search.
    leaves: usize,
}

impl Neighbours {
    /// Room for `k` neighbours of keys of `dim` entries.
    pub fn new(k: usize, dim: usize) -> Self {
        Self {
            found: Vec::with_capacity(k.max(1)),
            k: k.max(1),
            key: vec![0.0; dim],
            flipped: vec![0.0; dim],
            weight: vec![0.0; dim],
            off: vec![0.0; dim],
            max_leaves: usize::MAX,
            leaves: 0,
        }
    }

    /// A leaf budget: a search stops opening new cells once it has scanned
    /// `leaves` leaves (at least 1), the leaf of the query first and then
    /// the cells its backtracking reaches first. A coarser, cheaper search
    /// (the found postures are still sorted and their distances exact);
    /// without a budget ([`Neighbours::new`]) the search is only limited by
    /// the approximation slack.
    #[must_use]
    pub fn with_leaf_budget(mut self, leaves: usize) -> Self {
        self.max_leaves = leaves.max(1);
        self
    }

    /// Number found.
    pub fn len(&self) -> usize {
        self.found.len()
    }

    /// True when none was found.
    pub fn is_empty(&self) -> bool {
        self.found.is_empty()
    }

    /// The squared weighted key distance of neighbour `i` (m²).
    pub fn distance2(&self, i: usize) -> f64 {
        self.found.get(i).map_or(f64::INFINITY, |f| f.0)
    }

    fn worst(&self) -> f64 {
        if self.found.len() < self.k {
            f64::INFINITY
        } else {
            self.found.last().map_or(f64::INFINITY, |f| f.0)
        }
    }

    fn offer(&mut self, d: f64, i: u32) {
        if d >= self.worst() || self.found.iter().any(|f| f.1 == i) {
            return;
        }
        if self.found.len() == self.k {
            self.found.pop();
        }
        let at = self.found.partition_point(|f| f.0 <= d);
        self.found.insert(at, (d, i));
    }
}

/// Random reachable postures of one model in a k-d tree over their task
/// keys (module docs).
#[derive(Debug, Clone)]
pub struct PostureTable {
    dof: usize,
    dim: usize,
    /// Length that turns a quaternion difference into metres.
    scale: f64,
    /// Keys, row after row, in tree order.
    keys: Vec<f64>,
    /// Postures, row after row, in tree order.
    postures: Vec<f64>,
    nodes: Vec<Node>,
    /// Start of each orientation block in a key.
    quaternions: Vec<usize>,
}

/// The key entries of one link task.
fn key_len(kind: TaskKind) -> usize {
    match kind {
        TaskKind::Position => 3,
        TaskKind::Orientation => 4,
        TaskKind::Pose => 7,
        _ => 0,
    }
}

/// Unit quaternion `[w, x, y, z]` (w ≥ 0) of a rotation matrix (Shepperd's
/// method).
pub(crate) fn quaternion(r: &nalgebra::Matrix3<f64>) -> [f64; 4] {
    let t = r[(0, 0)] + r[(1, 1)] + r[(2, 2)];
    let q = if t > 0.0 {
        let s = (t + 1.0).sqrt() * 2.0;
        [
            0.25 * s,
            (r[(2, 1)] - r[(1, 2)]) / s,
            (r[(0, 2)] - r[(2, 0)]) / s,
            (r[(1, 0)] - r[(0, 1)]) / s,
        ]
    } else if r[(0, 0)] > r[(1, 1)] && r[(0, 0)] > r[(2, 2)] {
        let s = (1.0 + r[(0, 0)] - r[(1, 1)] - r[(2, 2)]).sqrt() * 2.0;
        [
            (r[(2, 1)] - r[(1, 2)]) / s,
            0.25 * s,
            (r[(0, 1)] + r[(1, 0)]) / s,
            (r[(0, 2)] + r[(2, 0)]) / s,
        ]
    } else if r[(1, 1)] > r[(2, 2)] {
        let s = (1.0 + r[(1, 1)] - r[(0, 0)] - r[(2, 2)]).sqrt() * 2.0;
        [
            (r[(0, 2)] - r[(2, 0)]) / s,
            (r[(0, 1)] + r[(1, 0)]) / s,
            0.25 * s,
            (r[(1, 2)] + r[(2, 1)]) / s,
        ]
    } else {
        let s = (1.0 + r[(2, 2)] - r[(0, 0)] - r[(1, 1)]).sqrt() * 2.0;
        [
            (r[(1, 0)] - r[(0, 1)]) / s,
            (r[(0, 2)] + r[(2, 0)]) / s,
            (r[(1, 2)] + r[(2, 1)]) / s,
            0.25 * s,
        ]
    };
    if q[0] < 0.0 {
        [-q[0], -q[1], -q[2], -q[3]]
    } else {
        q
    }
}

/// Process-wide cache: one table per (model, size, seed) for as long as the
/// model lives. The `Weak<Model>` keeps the model's allocation (not the
/// model), so its address cannot be reused by another model while the entry
/// exists; an entry whose model is gone is dropped, with its table, at the
/// next call of [`PostureTable::shared`] or [`PostureTable::release_unused`].
/// (Held only while a solver held it, the table was rebuilt by every
/// `solve_batch` call: 40-80 ms for a batch of 10 Panda targets that take
/// 0.2 ms.)
type CacheEntry = (Weak<Model>, usize, u64, Arc<PostureTable>);
static CACHE: Mutex<Vec<CacheEntry>> = Mutex::new(Vec::new());

/// Drops the entries whose model is gone.
fn prune(cache: &mut Vec<CacheEntry>) {
    cache.retain(|e| e.0.strong_count() > 0);
}

impl PostureTable {
    /// The table of `model` with `samples` postures drawn from `seed`:
    /// the cached one when it was built before for this model (the same
    /// `Arc`), else a new one, cached until the model is dropped.
    ///
    /// # Examples
    /// ```
    /// use std::sync::Arc;
    /// use jointly_core::solver::PostureTable;
    /// # use jointly_core::{Frame, Joint, JointKind, MimicMode, Model, Robot};
    /// # let robot = Robot::new("planar")
    /// #     .with_link("base").with_link("l1").with_link("tip")
    /// #     .with_joint(Joint::new("j1", JointKind::Revolute, "base", "l1"))
    /// #     .with_joint(Joint::new("t", JointKind::Fixed, "l1", "tip")
    /// #         .with_origin(Frame::from_xyz_rpy([1.0, 0.0, 0.0], [0.0; 3])));
    /// # let chain = robot.chain(None, "tip", MimicMode::Constraint)?;
    /// let model = Arc::new(Model::builder(chain).build()?);
    /// let first = PostureTable::shared(&model, 256, 1);
    /// drop(first); // no solver holds it any more
    /// let again = PostureTable::shared(&model, 256, 1);
    /// assert_eq!(Arc::strong_count(&again), 2); // this one and the cache's: not rebuilt
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn shared(model: &Arc<Model>, samples: usize, seed: u64) -> Arc<Self> {
        let hit = |cache: &mut Vec<CacheEntry>| {
            prune(cache);
            cache
                .iter()
                .find(|e| {
                    std::ptr::eq(e.0.as_ptr(), Arc::as_ptr(model)) && e.1 == samples && e.2 == seed
                })
                .map(|e| Arc::clone(&e.3))
        };
        if let Ok(mut cache) = CACHE.lock()
            && let Some(t) = hit(&mut cache)
        {
            return t;
        }
        // Built outside the lock: other threads may build the same table
        // meanwhile, and the first one stored wins.
        let table = Arc::new(Self::build(model, samples, seed));
        if let Ok(mut cache) = CACHE.lock() {
            if let Some(t) = hit(&mut cache) {
                return t;
            }
            cache.push((Arc::downgrade(model), samples, seed, Arc::clone(&table)));
        }
        table
    }

    /// Frees now the cached tables of models that were dropped (otherwise
    /// freed at the next [`PostureTable::shared`]).
    pub fn release_unused() {
        if let Ok(mut cache) = CACHE.lock() {
            prune(&mut cache);
        }
    }

    /// Draws up to `samples` postures of `model` (uniform within the
    /// limits, projected onto the couplings, kept when both hold; at most
    /// 20 draws per posture kept) and builds the tree. Deterministic in
    /// `seed`. Allocates (about `samples · (dof + key) · 8` bytes).
    pub fn build(model: &Model, samples: usize, seed: u64) -> Self {
        let chain = model.chain();
        let dof = model.dof();
        let mut quaternions = Vec::new();
        let mut dim = 0;
        for &ti in model.link_task_indices() {
            let kind = model.tasks()[ti].kind();
            if matches!(kind, TaskKind::Orientation | TaskKind::Pose) {
                quaternions.push(dim + if kind == TaskKind::Pose { 3 } else { 0 });
            }
            dim += key_len(kind);
        }
        let mut rng = SplitMix64::new(seed);
        let mut projector = Projector::new(chain, model.constraints());
        let mut state = chain.state();
        let mut q = vec![0.0; dof];
        let mut postures = Vec::with_capacity(samples * dof);
        let mut keys = Vec::with_capacity(samples * dim);
        let mut key = vec![0.0; dim];
        let mut kept = 0;
        for _ in 0..samples.saturating_mul(DRAWS_PER_POSTURE) {
            if kept == samples {
                break;
            }
            sample_within_limits(chain.limits(), &mut rng, &mut q);
            if !project_within_limits(model, &mut projector, &mut q)
                || chain.update(&mut state, &q).is_err()
            {
                continue;
            }
            key_of(model, &state, 1.0, &mut key);
            postures.extend_from_slice(&q);
            keys.extend_from_slice(&key);
            kept += 1;
        }
        // The quaternion length: RMS spread of the task positions.
        let positions: Vec<usize> = (0..dim)
            .filter(|d| !quaternions.iter().any(|&s| (s..s + 4).contains(d)))
            .collect();
        let mut scale = 1.0;
        if !positions.is_empty() && kept > 1 {
            let mut spread = 0.0;
            for &d in &positions {
                let mean = (0..kept).map(|i| keys[i * dim + d]).sum::<f64>() / kept as f64;
                spread += (0..kept)
                    .map(|i| (keys[i * dim + d] - mean).powi(2))
                    .sum::<f64>()
                    / kept as f64;
            }
            let blocks = (positions.len() / 3).max(1) as f64;
            let rms = (spread / blocks).sqrt();
            if rms.is_finite() && rms > 0.0 {
                scale = rms;
            }
        }
        for row in keys.chunks_exact_mut(dim.max(1)) {
            for &s in &quaternions {
                for v in &mut row[s..s + 4] {
                    *v *= scale;
                }
            }
        }
        let mut table = Self {
            dof,
            dim,
            scale,
            keys,
            postures,
            nodes: Vec::new(),
            quaternions,
        };
        table.build_tree(kept);
        table
    }

    /// Number of postures.
    pub fn len(&self) -> usize {
        self.postures.len() / self.dof.max(1)
    }

    /// True when the table holds no posture.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Entries of a key.
    pub fn key_dim(&self) -> usize {
        self.dim
    }

    /// The length a quaternion is multiplied by in a key (m).
    pub fn quaternion_scale(&self) -> f64 {
        self.scale
    }

    /// Posture `i` (tree order), within the limits and on the couplings.
    pub fn posture(&self, i: usize) -> &[f64] {
        &self.postures[i * self.dof..(i + 1) * self.dof]
    }

    /// The posture of neighbour `i` of `found`.
    pub fn neighbour(&self, found: &Neighbours, i: usize) -> Option<&[f64]> {
        found.found.get(i).map(|f| self.posture(f.1 as usize))
    }

    /// The key of posture `i` (tree order).
    pub fn key(&self, i: usize) -> &[f64] {
        &self.keys[i * self.dim..(i + 1) * self.dim]
    }

    fn build_tree(&mut self, n: usize) {
        let mut order: Vec<usize> = (0..n).collect();
        self.nodes.clear();
        self.split(&mut order, 0);
        // Reorder the points so that each leaf is contiguous.
        let (d, m) = (self.dim, self.dof);
        let mut keys = Vec::with_capacity(n * d);
        let mut postures = Vec::with_capacity(n * m);
        for &i in &order {
            keys.extend_from_slice(&self.keys[i * d..(i + 1) * d]);
            postures.extend_from_slice(&self.postures[i * m..(i + 1) * m]);
        }
        self.keys = keys;
        self.postures = postures;
    }

    /// Builds the subtree of `order[..]` (indices into the original
    /// points), which starts at position `offset` of the final order.
    fn split(&mut self, order: &mut [usize], offset: usize) -> usize {
        let id = self.nodes.len();
        let leaf = Node {
            dim: 0,
            right: 0,
            start: offset as u32,
            end: (offset + order.len()) as u32,
            split: 0.0,
        };
        self.nodes.push(leaf);
        if order.len() <= LEAF || self.dim == 0 {
            return id;
        }
        let d = self.dim;
        let mut best = (0, -1.0);
        for dim in 0..d {
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for &i in order.iter() {
                let v = self.keys[i * d + dim];
                lo = lo.min(v);
                hi = hi.max(v);
            }
            if hi - lo > best.1 {
                best = (dim, hi - lo);
            }
        }
        let dim = best.0;
        let mid = order.len() / 2;
        let keys = &self.keys;
        order.select_nth_unstable_by(mid, |&a, &b| {
            keys[a * d + dim].total_cmp(&keys[b * d + dim])
        });
        let split = self.keys[order[mid] * d + dim];
        let (left, right) = order.split_at_mut(mid);
        self.split(left, offset);
        let r = self.split(right, offset + mid);
        self.nodes[id] = Node {
            dim: dim as u32,
            right: r as u32,
            start: 0,
            end: 0,
            split,
        };
        id
    }

    /// Writes the key of `target` and the weight of each key entry (0
    /// where a goal's mask ignores it) into `found`.
    pub fn set_target(&self, model: &Model, target: &Target, found: &mut Neighbours) {
        let (key, weight) = (&mut found.key, &mut found.weight);
        let mut o = 0;
        for (k, &ti) in model.link_task_indices().iter().enumerate() {
            let kind = model.tasks()[ti].kind();
            let goal = target.goal(k);
            if matches!(kind, TaskKind::Position | TaskKind::Pose) {
                for i in 0..3 {
                    key[o + i] = goal.map_or(0.0, |g| g.position[i]);
                    weight[o + i] = if goal.is_some_and(|g| g.mask[i]) {
                        1.0
                    } else {
                        0.0
                    };
                }
                o += 3;
            }
            if matches!(kind, TaskKind::Orientation | TaskKind::Pose) {
                let rotation = goal.and_then(|g| {
                    g.mask[3..]
                        .iter()
                        .any(|m| *m)
                        .then_some(g.orientation)
                        .flatten()
                });
                let (qu, w) = match rotation {
                    Some(r) => (quaternion(&r), 1.0),
                    None => ([1.0, 0.0, 0.0, 0.0], 0.0),
                };
                for i in 0..4 {
                    key[o + i] = qu[i] * self.scale;
                    weight[o + i] = w;
                }
                o += 4;
            }
        }
    }

    /// The key of the task links at `state` (a posture's place in the
    /// table's metric), into `key` (length [`PostureTable::key_dim`]).
    pub fn posture_key(&self, model: &Model, state: &KinematicState, key: &mut [f64]) {
        key_of(model, state, self.scale, key);
    }

    /// The squared weighted distance from `key` (of
    /// [`PostureTable::posture_key`]) to the target set in `found` by
    /// [`PostureTable::set_target`], each quaternion up to sign.
    pub fn distance2(&self, key: &[f64], found: &Neighbours) -> f64 {
        self.weighted(key, &found.key, &found.weight)
    }

    /// Squared weighted distance with each quaternion block compared up to
    /// sign.
    fn weighted(&self, a: &[f64], b: &[f64], w: &[f64]) -> f64 {
        let mut s = 0.0;
        let mut i = 0;
        let mut blocks = self.quaternions.iter().peekable();
        while i < self.dim {
            if blocks.peek() == Some(&&i) {
                blocks.next();
                let (mut plus, mut minus) = (0.0, 0.0);
                for j in i..i + 4 {
                    plus += w[j] * (a[j] - b[j]).powi(2);
                    minus += w[j] * (a[j] + b[j]).powi(2);
                }
                s += plus.min(minus);
                i += 4;
            } else {
                s += w[i] * (a[i] - b[i]).powi(2);
                i += 1;
            }
        }
        s
    }

    /// The k nearest postures (k given to [`Neighbours::new`]) to the key
    /// set by [`PostureTable::set_target`], into `found`, within its leaf
    /// budget ([`Neighbours::with_leaf_budget`]). Allocation-free.
    pub fn nearest(&self, found: &mut Neighbours) {
        found.found.clear();
        if self.nodes.is_empty() || found.key.len() != self.dim {
            return;
        }
        let key = std::mem::take(&mut found.key);
        found.leaves = 0;
        self.search(&key, found);
        // The other sign of each quaternion, when its boundary is nearer
        // than the worst neighbour found.
        for &s in &self.quaternions {
            let boundary = found.weight[s] * key[s] * key[s];
            if boundary < found.worst() {
                let mut flipped = std::mem::take(&mut found.flipped);
                flipped.copy_from_slice(&key);
                for v in &mut flipped[s..s + 4] {
                    *v = -*v;
                }
                self.search(&flipped, found);
                found.flipped = flipped;
            }
        }
        found.key = key;
    }

    fn search(&self, key: &[f64], found: &mut Neighbours) {
        let mut off = std::mem::take(&mut found.off);
        off.fill(0.0);
        self.descend(0, 0.0, key, &mut off, found);
        found.off = off;
    }

    /// Depth-first search of node `id` whose cell is at squared distance
    /// at least `rd` from `key`; `off` holds the per-dimension offsets of
    /// the cell from the key (Arya and Mount's incremental distance).
    fn descend(&self, id: usize, rd: f64, key: &[f64], off: &mut [f64], found: &mut Neighbours) {
        let node = self.nodes[id];
        let d = self.dim;
        if node.right == 0 {
            found.leaves += 1;
            for i in node.start..node.end {
                let row = &self.keys[i as usize * d..(i as usize + 1) * d];
                let mut s = 0.0;
                for ((a, b), w) in row.iter().zip(key).zip(&found.weight) {
                    s += w * (a - b) * (a - b);
                }
                found.offer(s, i);
            }
            return;
        }
        let dim = node.dim as usize;
        let diff = key[dim] - node.split;
        let (near, far) = if diff < 0.0 {
            (id + 1, node.right as usize)
        } else {
            (node.right as usize, id + 1)
        };
        self.descend(near, rd, key, off, found);
        let w = found.weight[dim];
        let old = off[dim];
        let far_rd = rd + w * (diff * diff - old * old);
        if far_rd * SLACK < found.worst() && found.leaves < found.max_leaves {
            off[dim] = diff;
            self.descend(far, far_rd, key, off, found);
            off[dim] = old;
        }
    }
}

/// The key of the task links at `state` (quaternions times `scale`).
fn key_of(model: &Model, state: &KinematicState, scale: f64, key: &mut [f64]) {
    let chain = model.chain();
    let mut o = 0;
    for &ti in model.link_task_indices() {
        let t = &model.tasks()[ti];
        let f = match t.link_id() {
            Some(id) => chain.link_frame(state, id),
            None => *state.tip(),
        };
        let kind = t.kind();
        if matches!(kind, TaskKind::Position | TaskKind::Pose) {
            key[o..o + 3].copy_from_slice(f.translation.as_slice());
            o += 3;
        }
        if matches!(kind, TaskKind::Orientation | TaskKind::Pose) {
            for (k, v) in key[o..o + 4].iter_mut().zip(quaternion(&f.rotation)) {
                *k = v * scale;
            }
            o += 4;
        }
    }
}
