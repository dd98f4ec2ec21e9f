//! A table of reachable postures for restart seeds near a target: random
//! postures that hold the couplings within the limits, keyed by the poses
//! of the model's task links, in a k-d tree.
//!
//! Key of one link task: its position (m) for position tasks, its unit
//! quaternion (w ≥ 0) times a length for orientation tasks, both for pose
//! tasks. The length is the RMS distance of the sampled task positions
//! from their mean (1 m without a position), so a quaternion difference
//! weighs like a displacement across the workspace. q and −q are the same
//! rotation: the tree also holds each posture with its quaternions near
//! the w = 0 boundary negated (every sign combination of its first four
//! blocks), so one search finds it from either side, and a query whose
//! current k-th neighbour is farther than the postures left out of a
//! block's copies could be is repeated with that block negated. Reported
//! distances are up to sign, each posture at most once.
//!
//! The search is depth-first without recursion (an explicit stack with
//! Arya and Mount's incremental cell distances), the leaves hold 4 points
//! each (the last one fewer) whose distances are summed side by side.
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

/// Points per leaf of the tree (at most).
const LEAF: usize = 4;
/// Points of a block of the tree's storage: the distances of a block's
/// points are summed side by side (SIMD).
const LANES: usize = 4;
/// [`PostureTable::owner`] of a padding point.
const PAD: u32 = u32::MAX;
/// Approximate search: a cell is skipped unless it may hold a point
/// (1 + ε) times closer than the k-th found, ε = 1 (squared: 4). Measured
/// on the Panda (1 000 targets, callgrind): ε = 0 costs 40 k instructions
/// per target for the queries, ε = 1 12 k, with the same iterations.
const SLACK: f64 = 4.0;
/// Random draws per posture kept before the build gives up on a model
/// whose couplings are hard to meet within the limits.
const DRAWS_PER_POSTURE: usize = 20;
/// A posture whose quaternion block has w below this (times the scale:
/// a rotation by more than 2·acos(0.2) ≈ 157°) is also in the tree with
/// that block negated, so that a query near the w = 0 boundary finds it on
/// either side in one search; a query whose k-th neighbour is farther than
/// (its w + the band)² searches again with the block negated. Measured
/// (callgrind, UR5, 2 000 targets; iterations of 10 000 UR5 / Panda /
/// xArm7 targets): band 0.2 costs 2.5 k instructions per first query,
/// 8.5 / 7.7 / 6.8 iterations; 0.3 2.5 k, 8.5 / 7.9 / 6.9; 0.5 2.4 k,
/// 8.6 / 7.9 / 6.9; every posture copied (1.0) 2.4 k, 8.8 / 8.1 / 7.0
/// (the second search, an extra leaf for the queries far from any
/// posture, never runs).
const FLIP_BAND: f64 = 0.2;
/// Quaternion blocks of a key whose negated copies are stored (the copies
/// of one posture are all sign combinations of its blocks in the band: at
/// most 2⁴); further blocks are flipped by a second search only.
const FLIPPED_BLOCKS: usize = 4;
/// Frames of the search stack a [`Neighbours`] holds: at most two per level
/// of the tree (a far cell pending and an offset to restore; a split halves
/// the points: 33 levels for 2³² points), so a query never grows it.
const STACK: usize = 2 * 40;
/// [`Frame::node`] of a frame that restores an offset.
const RESTORE: u32 = u32::MAX;

/// One node of the k-d tree: an inner split or a leaf range.
#[derive(Debug, Clone, Copy)]
struct Node {
    /// Split dimension (inner nodes).
    dim: u32,
    /// Index of the right child (inner nodes); 0 for a leaf.
    right: u32,
    /// Leaf: first block; inner: unused.
    start: u32,
    /// Leaf: one past the last block.
    end: u32,
    /// Split value (inner nodes).
    split: f64,
}

/// A pending step of the depth-first search: a far cell to open (its
/// lower bound `rd` and its offset `diff` from the key along `dim`), or,
/// with `node` = [`RESTORE`], the offset `rd` along `dim` to put back once
/// the far cell opened before is done.
#[derive(Debug, Clone, Copy, Default)]
struct Frame {
    node: u32,
    dim: u32,
    rd: f64,
    diff: f64,
}

/// The k nearest postures of a query, best first (see
/// [`PostureTable::nearest`]). Holds its own buffers: reuse it.
#[derive(Debug, Clone, Default)]
pub struct Neighbours {
    /// (squared weighted distance, posture index), no posture twice.
    found: Vec<(f64, u32)>,
    k: usize,
    /// The k-th distance found (∞ while fewer than k).
    worst: f64,
    /// A distance to a tree point below this is the distance up to sign.
    same_sign: f64,
    key: Vec<f64>,
    flipped: Vec<f64>,
    weight: Vec<f64>,
    off: Vec<f64>,
    stack: Vec<Frame>,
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
            worst: f64::INFINITY,
            same_sign: 0.0,
            key: vec![0.0; dim],
            flipped: vec![0.0; dim],
            weight: vec![0.0; dim],
            off: vec![0.0; dim],
            stack: Vec::with_capacity(STACK),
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

    fn clear(&mut self) {
        self.found.clear();
        self.worst = f64::INFINITY;
        self.leaves = 0;
    }

    /// Posture `i` at distance `d`, unless k nearer are known or it is
    /// there already (through another sign of its quaternions: the same
    /// distance).
    fn offer(&mut self, d: f64, i: u32) {
        if d >= self.worst {
            return;
        }
        if self.k == 1 {
            self.found.clear();
            self.found.push((d, i));
            self.worst = d;
            return;
        }
        if self.found.iter().any(|f| f.1 == i) {
            return;
        }
        if self.found.len() == self.k {
            self.found.pop();
        }
        let at = self.found.partition_point(|f| f.0 <= d);
        self.found.insert(at, (d, i));
        if self.found.len() == self.k {
            self.worst = self.found[self.k - 1].0;
        }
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
    /// Keys (each quaternion with w ≥ 0), row after row, one per posture.
    keys: Vec<f64>,
    /// Postures, row after row.
    postures: Vec<f64>,
    /// The keys in the tree, in blocks of [`LANES`] points (each
    /// posture's and its copies with quaternion blocks near w = 0 negated):
    /// a block is `dim` columns of one entry of its points; a leaf is a
    /// range of blocks, the last one padded with NaN.
    points: Vec<[f64; LANES]>,
    /// The posture of each point of the blocks ([`PAD`] for padding).
    owner: Vec<u32>,
    nodes: Vec<Node>,
    /// Start of each orientation block in a key.
    quaternions: Vec<usize>,
    /// For each orientation block, the w (times the scale) below which its
    /// negated copies are in the tree (0: none).
    bands: Vec<f64>,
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
        let bands = (0..quaternions.len())
            .map(|b| {
                if b < FLIPPED_BLOCKS {
                    FLIP_BAND * scale
                } else {
                    0.0
                }
            })
            .collect();
        let mut table = Self {
            dof,
            dim,
            scale,
            keys,
            postures,
            points: Vec::new(),
            owner: Vec::new(),
            nodes: Vec::new(),
            quaternions,
            bands,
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

    /// Posture `i` (in the order drawn), within the limits and on the
    /// couplings.
    pub fn posture(&self, i: usize) -> &[f64] {
        &self.postures[i * self.dof..(i + 1) * self.dof]
    }

    /// The posture of neighbour `i` of `found`.
    pub fn neighbour(&self, found: &Neighbours, i: usize) -> Option<&[f64]> {
        found.found.get(i).map(|f| self.posture(f.1 as usize))
    }

    /// The key of posture `i` (each quaternion with w ≥ 0).
    pub fn key(&self, i: usize) -> &[f64] {
        &self.keys[i * self.dim..(i + 1) * self.dim]
    }

    /// Puts the keys of the `n` postures and their copies with quaternion
    /// blocks in the band negated (every sign combination) into the tree.
    fn build_tree(&mut self, n: usize) {
        let d = self.dim;
        let mut points: Vec<f64> = Vec::with_capacity(n * d);
        let mut owner = Vec::with_capacity(n);
        let mut near = Vec::with_capacity(self.quaternions.len());
        for p in 0..n {
            let row = &self.keys[p * d..(p + 1) * d];
            near.clear();
            near.extend(
                self.quaternions
                    .iter()
                    .zip(&self.bands)
                    .filter(|&(&s, &band)| row[s] < band)
                    .map(|(&s, _)| s),
            );
            for signs in 0..1usize << near.len() {
                let at = points.len();
                points.extend_from_slice(row);
                for (b, &s) in near.iter().enumerate() {
                    if signs >> b & 1 == 1 {
                        for v in &mut points[at + s..at + s + 4] {
                            *v = -*v;
                        }
                    }
                }
                owner.push(p as u32);
            }
        }
        let mut order: Vec<usize> = (0..owner.len()).collect();
        self.nodes.clear();
        self.split(&points, &mut order, 0);
        // Each leaf's points in blocks of LANES, contiguous.
        self.points = Vec::with_capacity(order.len() * d / LANES + 1);
        self.owner = Vec::with_capacity(order.len() + LANES);
        for node in &mut self.nodes {
            if node.right != 0 {
                continue;
            }
            let (start, end) = (node.start as usize, node.end as usize);
            node.start = (self.owner.len() / LANES) as u32;
            for block in order[start..end].chunks(LANES) {
                for j in 0..d {
                    let mut col = [f64::NAN; LANES];
                    for (c, &i) in col.iter_mut().zip(block) {
                        *c = points[i * d + j];
                    }
                    self.points.push(col);
                }
                for l in 0..LANES {
                    self.owner.push(block.get(l).map_or(PAD, |&i| owner[i]));
                }
            }
            node.end = (self.owner.len() / LANES) as u32;
        }
    }

    /// Builds the subtree of `order[..]` (indices into the `points`, rows
    /// of `dim`) of leaves of at most [`LEAF`] points, which starts at
    /// position `offset` of the final order.
    fn split(&mut self, points: &[f64], order: &mut [usize], offset: usize) -> usize {
        let id = self.nodes.len();
        self.nodes.push(Node {
            dim: 0,
            right: 0,
            start: offset as u32,
            end: (offset + order.len()) as u32,
            split: 0.0,
        });
        if order.len() <= LEAF || self.dim == 0 {
            return id;
        }
        let d = self.dim;
        let mut best = (0, -1.0);
        for dim in 0..d {
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for &i in order.iter() {
                let v = points[i * d + dim];
                lo = lo.min(v);
                hi = hi.max(v);
            }
            if hi - lo > best.1 {
                best = (dim, hi - lo);
            }
        }
        let dim = best.0;
        // Half the leaves on each side, all full but the last one.
        let mid = order.len().div_ceil(LEAF) / 2 * LEAF;
        order.select_nth_unstable_by(mid, |&a, &b| {
            points[a * d + dim].total_cmp(&points[b * d + dim])
        });
        let split = points[order[mid] * d + dim];
        let (left, right) = order.split_at_mut(mid);
        self.split(points, left, offset);
        let r = self.split(points, right, offset + mid);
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
    /// sign, summed in key order, each term as the tree search sums it: the
    /// same bits as the search's distance to the nearer copy.
    fn weighted(&self, a: &[f64], b: &[f64], w: &[f64]) -> f64 {
        let mut s = 0.0;
        let mut i = 0;
        for &q in &self.quaternions {
            for j in i..q {
                let t = a[j] - b[j];
                s += w[j] * (t * t);
            }
            let (mut plus, mut minus) = (s, s);
            for j in q..q + 4 {
                let (t, u) = (a[j] - b[j], a[j] + b[j]);
                plus += w[j] * (t * t);
                minus += w[j] * (u * u);
            }
            s = plus.min(minus);
            i = q + 4;
        }
        for j in i..self.dim {
            let t = a[j] - b[j];
            s += w[j] * (t * t);
        }
        s
    }

    /// The k nearest postures (k given to [`Neighbours::new`]) to the key
    /// set by [`PostureTable::set_target`], into `found`, within its leaf
    /// budget ([`Neighbours::with_leaf_budget`]). Allocation-free.
    pub fn nearest(&self, found: &mut Neighbours) {
        found.clear();
        if self.nodes.is_empty() || found.key.len() != self.dim {
            return;
        }
        let key = std::mem::take(&mut found.key);
        // A block of a tree point whose sign is not the nearer one (q·p < 0
        // for the quaternions q of the key and p of the point) weighs more
        // than w·(|q|² + |p|²) = w·(|q|² + scale²): below that, the
        // distance to the point is the distance up to sign (a margin of 1 %
        // for rounding; 0 when the entries of a block weigh differently).
        found.same_sign = f64::INFINITY;
        for &s in &self.quaternions {
            let w = found.weight[s];
            if found.weight[s..s + 4].iter().any(|&v| v != w) {
                found.same_sign = 0.0;
            } else if w > 0.0 {
                let q2: f64 = key[s..s + 4].iter().map(|v| v * v).sum();
                let bound = 0.99 * w * (q2 + self.scale * self.scale);
                found.same_sign = found.same_sign.min(bound);
            }
        }
        self.search(&key, found);
        // A posture outside the band of a block, nearer with that block
        // negated, is at least (w of the key + band)² away: the other
        // sign's search when the worst neighbour found is farther.
        for (&s, &band) in self.quaternions.iter().zip(&self.bands) {
            let (w, reach) = (found.weight[s], key[s] + band);
            if w > 0.0 && w * reach * reach < found.worst {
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

    /// Depth-first search from the root, iterative: down to the leaf of
    /// `key`, then the far cells of the path, last first, while their lower
    /// bound is within the slack of the worst found and the leaf budget
    /// lasts. `off` holds the per-dimension offsets of the current cell
    /// from the key (Arya and Mount's incremental distance).
    fn search(&self, key: &[f64], found: &mut Neighbours) {
        let mut off = std::mem::take(&mut found.off);
        let mut stack = std::mem::take(&mut found.stack);
        off.fill(0.0);
        stack.clear();
        let d = self.dim;
        let (mut id, mut rd) = (0, 0.0);
        'search: loop {
            let node = self.nodes[id];
            if node.right != 0 {
                let dim = node.dim as usize;
                let diff = key[dim] - node.split;
                let (near, far) = if diff < 0.0 {
                    (id + 1, node.right)
                } else {
                    (node.right as usize, id as u32 + 1)
                };
                let old = off[dim];
                stack.push(Frame {
                    node: far,
                    dim: node.dim,
                    rd: rd + found.weight[dim] * (diff * diff - old * old),
                    diff,
                });
                id = near;
                continue;
            }
            for b in node.start as usize..node.end as usize {
                let mut sums = [0.0; LANES];
                for ((col, k), w) in self.points[b * d..(b + 1) * d]
                    .iter()
                    .zip(key)
                    .zip(&found.weight)
                {
                    for (s, c) in sums.iter_mut().zip(col) {
                        let t = c - k;
                        *s += w * (t * t);
                    }
                }
                for (l, &s) in sums.iter().enumerate() {
                    if s < found.worst {
                        let p = self.owner[b * LANES + l];
                        if p == PAD {
                            continue;
                        }
                        // the distance up to sign, when another sign of a
                        // quaternion may be nearer
                        let s = if s < found.same_sign {
                            s
                        } else {
                            self.weighted(self.key(p as usize), key, &found.weight)
                        };
                        found.offer(s, p);
                    }
                }
            }
            found.leaves += 1;
            if found.leaves >= found.max_leaves {
                break;
            }
            loop {
                let Some(f) = stack.pop() else {
                    break 'search;
                };
                let dim = f.dim as usize;
                if f.node == RESTORE {
                    off[dim] = f.rd;
                } else if f.rd * SLACK < found.worst {
                    stack.push(Frame {
                        node: RESTORE,
                        dim: f.dim,
                        rd: off[dim],
                        diff: 0.0,
                    });
                    off[dim] = f.diff;
                    (id, rd) = (f.node as usize, f.rd);
                    break;
                }
            }
        }
        found.off = off;
        found.stack = stack;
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
