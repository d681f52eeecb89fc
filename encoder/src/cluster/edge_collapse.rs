//! Edge-collapse (hierarchical) clustering (thesis 3.1.4, FAMC 2.5.4).
//!
//! Every vertex starts as its own cluster. A priority queue holds, for every
//! pair of clusters joined by a mesh edge, the cost of merging them; the
//! cheapest pair (ties: smallest cluster ids) is merged, the costs of the
//! merged cluster's pairs are recomputed, and so on until `K` clusters remain
//! or no pair is left. Clusters merge across mesh edges only, as long as a
//! mesh edge joins two clusters. When none does and more than `K` clusters
//! remain (the mesh has more than `K` connected components, like chicken's
//! 41), the hierarchy continues with the same cost over every pair of
//! remaining clusters (whole components, or clusters made of several), as
//! long as that all-pairs phase is within [`COMPLETE_BUDGET`]; otherwise it
//! stops and [`super::cluster`] merges the smallest remaining clusters into
//! the nearest in feature space ([`super::merge_to_count`]). Consequence: a
//! component is never split while more than `K` clusters exist, so with many
//! components the result is a grouping of whole components. The queue is
//! lazy (stale entries are skipped by a version check); costs of new pairs
//! are computed in parallel, each independently, so the result does not
//! depend on the thread count.
//!
//! ## FAMC cost ([`famc`])
//!
//! The motion-compensation error of a cluster is the residual of the
//! least-squares fit of one affine map per frame from the first frame
//! (eq. 2.37/2.38). With `x~ = (x, y, z, 1)` the first-frame position and
//! `y` the vertex's motion vector, the per-cluster sufficient statistics are
//! `G = sum x~ x~^T` (4x4), `M = sum y x~^T` (`dim x 4`) and `S = sum |y|^2`;
//! the error is `S - tr(M G^+ M^T)` (`G^+` the pseudo-inverse, so
//! degenerate clusters, e.g. fewer than 4 vertices or a planar first frame,
//! are fitted exactly as far as they determine the map). Statistics add up
//! under merges, so a merge cost is `O(dim)`. The motion vectors are:
//! - the trajectories themselves (`dim = 3F`, the exact FAMC error: the 3x4
//!   maps of all frames stacked are one `3F x 4` map), mean-centred, when
//!   `V * 3F <=` [`EXACT_LIMIT`];
//! - otherwise the PCA features (`dim = D`): the trajectories' coordinates
//!   in the PCA subspace. An affine map per frame is a `3F x 4` matrix `B`,
//!   and `min_B sum |y - B x~|^2` splits into the part inside the PCA
//!   subspace (the fit of the features by a `D x 4` map) and the part outside
//!   it, which is dropped: FAMC's error minus the PCA residual.
//!
//! The first-frame positions are centred and scaled to unit RMS radius
//! (conditioning only; the fit is invariant to it). The merge cost is the
//! increase of the total error, `E(A+B) - E(A) - E(B)`, plus [`WARD_WEIGHT`]
//! times Ward's increase of the sum of squared distances of the motion
//! vectors to their cluster mean. The Ward term is a tie-breaker: an affine
//! map fits up to 4 points exactly, so the first merges of plain FAMC all
//! cost 0 and would be made in arbitrary (edge index) order, possibly across
//! motion boundaries; with the term small clusters grow by trajectory
//! similarity until the affine error takes over.
//!
//! ## Thresholded-vector cost ([`zero`], eq. 3.5)
//!
//! Feature coefficients are thresholded (`|f| < threshold` -> 0, else 1); a
//! cluster's vector is the OR of its vertices' (its non-zero components).
//! The cost implemented is the increase of `sum over clusters of (vertex
//! count x number of non-zero components)`, i.e. of the coefficients that
//! cannot be neglected when each cluster drops the components that are zero
//! for all its vertices (thesis figure 15):
//! `(n_A + n_B) |a OR b| - n_A |a| - n_B |b|`. Eq. 3.5's pairwise form
//! (the count of common zeros, a similarity) is what this measures for two
//! single vertices, up to sign and constants; the weighted form also stays
//! meaningful for clusters of different sizes, where a plain count of common
//! zeros would favour absorbing everything into one large cluster with few
//! zeros. Ties (frequent: the cost is an integer) are broken by Ward's
//! increase on the features.

use std::borrow::Cow;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

use nalgebra::{Matrix4, SymmetricEigen};
use rayon::prelude::*;

use super::adjacency::Adjacency;
use super::input::{ClusterInput, Points};

/// Largest `V x 3F` for which the FAMC cost uses the trajectories (exact)
/// rather than the PCA features.
pub const EXACT_LIMIT: usize = 4_000_000;

/// Bound on the work (pairs x per-pair cost) of the all-pairs phase that
/// merges separate mesh components; beyond it that phase is skipped and
/// [`super::merge_to_count`] merges by features instead.
pub const COMPLETE_BUDGET: usize = 400_000_000;

/// Weight of the Ward tie-breaking term of the FAMC cost.
pub const WARD_WEIGHT: f64 = 0.01;

/// What an agglomeration needs of a cost model.
trait Model: Sync {
    type Stats: Clone + Send + Sync;
    fn singleton(&self, v: usize) -> Self::Stats;
    fn merged(&self, a: &Self::Stats, b: &Self::Stats) -> Self::Stats;
    /// (primary, secondary) cost of merging; compared lexicographically.
    fn cost(&self, a: &Self::Stats, b: &Self::Stats) -> (f64, f64);
    /// Rough cost of one `cost` call (for the work bound of the final
    /// all-pairs phase).
    fn work(&self) -> usize;
}

/// Edge collapse with the FAMC cost.
pub fn famc(input: &ClusterInput, points: &Points, adj: &Adjacency, k: usize) -> Vec<u32> {
    let n = adj.len();
    if n == 0 {
        return Vec::new();
    }
    let frames = input.frames;
    let stride = frames.saturating_mul(3);
    let traj_ok = frames > 0 && input.trajectories.len() / stride.max(1) >= n;
    // First-frame positions, centred and scaled.
    let mut x1 = vec![0.0f64; n * 3];
    if traj_ok {
        for v in 0..n {
            x1[v * 3..v * 3 + 3].copy_from_slice(&input.trajectories[v * stride..v * stride + 3]);
        }
        let mut c = [0.0f64; 3];
        for p in x1.chunks_exact(3) {
            for a in 0..3 {
                c[a] += p[a];
            }
        }
        c.iter_mut().for_each(|x| *x /= n as f64);
        let mut r2 = 0.0;
        for p in x1.chunks_exact_mut(3) {
            for a in 0..3 {
                p[a] -= c[a];
                r2 += p[a] * p[a];
            }
        }
        let r = (r2 / n as f64).sqrt();
        if r > 0.0 {
            x1.iter_mut().for_each(|x| *x /= r);
        }
    }
    let motion: Cow<[f64]>;
    let dim;
    if traj_ok && n.saturating_mul(stride) <= EXACT_LIMIT {
        let mut m = input.trajectories[..n * stride].to_vec();
        let mut mean = vec![0.0; stride];
        for row in m.chunks_exact(stride) {
            for (s, x) in mean.iter_mut().zip(row) {
                *s += x;
            }
        }
        mean.iter_mut().for_each(|s| *s /= n as f64);
        for row in m.chunks_exact_mut(stride) {
            for (x, s) in row.iter_mut().zip(&mean) {
                *x -= s;
            }
        }
        motion = Cow::Owned(m);
        dim = stride;
    } else {
        motion = Cow::Borrowed(&points.data[..]);
        dim = points.dim;
    }
    let model = Famc {
        x1: &x1,
        motion: &motion,
        dim,
    };
    agglomerate(&model, adj, k)
}

/// Edge collapse with the thresholded-vector cost (eq. 3.5); `threshold` is
/// relative to the RMS of the first feature column (not positive: every
/// non-zero coefficient counts as non-zero).
pub fn zero(points: &Points, adj: &Adjacency, k: usize, threshold: f64) -> Vec<u32> {
    let n = adj.len().min(points.n);
    if n == 0 {
        return vec![0; adj.len()];
    }
    let dim = points.dim;
    let rms = if dim > 0 {
        ((0..n).map(|v| points.row(v)[0].powi(2)).sum::<f64>() / n as f64).sqrt()
    } else {
        0.0
    };
    let tau = if threshold.is_finite() && threshold > 0.0 {
        threshold * rms
    } else {
        0.0
    };
    let words = dim.div_ceil(64);
    let model = Zero { points, tau, words };
    agglomerate(&model, adj, k)
}

#[derive(Clone)]
struct FamcStats {
    n: f64,
    g: [f64; 16],
    s: f64,
    /// `dim x 4`, row-major.
    m: Vec<f64>,
    /// The cluster's fit error.
    e: f64,
}

struct Famc<'a> {
    x1: &'a [f64],
    motion: &'a [f64],
    dim: usize,
}

impl Famc<'_> {
    fn xt(&self, v: usize) -> [f64; 4] {
        [self.x1[v * 3], self.x1[v * 3 + 1], self.x1[v * 3 + 2], 1.0]
    }

    /// `S - tr(M G^+ M^T)` for the sums of two statistics (`b` optional).
    fn error(&self, a: &FamcStats, b: Option<&FamcStats>) -> f64 {
        let mut g = a.g;
        let mut s = a.s;
        if let Some(b) = b {
            for (x, y) in g.iter_mut().zip(&b.g) {
                *x += y;
            }
            s += b.s;
        }
        let p = pinv4(&g);
        let mut fitted = 0.0;
        for r in 0..self.dim {
            let mut row = [0.0; 4];
            row.copy_from_slice(&a.m[r * 4..r * 4 + 4]);
            if let Some(b) = b {
                for (x, y) in row.iter_mut().zip(&b.m[r * 4..r * 4 + 4]) {
                    *x += y;
                }
            }
            let mut q = 0.0;
            for i in 0..4 {
                let mut t = 0.0;
                for j in 0..4 {
                    t += p[i * 4 + j] * row[j];
                }
                q += row[i] * t;
            }
            fitted += q;
        }
        (s - fitted).max(0.0)
    }
}

/// Pseudo-inverse of a symmetric positive semi-definite 4x4 matrix.
fn pinv4(g: &[f64; 16]) -> [f64; 16] {
    let m = Matrix4::from_row_slice(g);
    let eig = SymmetricEigen::new(m);
    let top = eig.eigenvalues.iter().copied().fold(0.0f64, f64::max);
    let mut p = [0.0; 16];
    if top <= 0.0 {
        return p;
    }
    for k in 0..4 {
        let l = eig.eigenvalues[k];
        if l > 1e-10 * top {
            let v = eig.eigenvectors.column(k);
            for i in 0..4 {
                for j in 0..4 {
                    p[i * 4 + j] += v[i] * v[j] / l;
                }
            }
        }
    }
    p
}

/// Ward's increase of the within-cluster sum of squares when merging two
/// clusters of sizes `na`, `nb` and coordinate sums given by `sa(i)`, `sb(i)`.
fn ward(na: f64, nb: f64, dim: usize, sa: impl Fn(usize) -> f64, sb: impl Fn(usize) -> f64) -> f64 {
    let d2: f64 = (0..dim)
        .map(|i| {
            let d = sa(i) / na - sb(i) / nb;
            d * d
        })
        .sum();
    na * nb / (na + nb) * d2
}

impl Model for Famc<'_> {
    type Stats = FamcStats;

    fn singleton(&self, v: usize) -> FamcStats {
        let x = self.xt(v);
        let y = &self.motion[v * self.dim..(v + 1) * self.dim];
        let mut g = [0.0; 16];
        for i in 0..4 {
            for j in 0..4 {
                g[i * 4 + j] = x[i] * x[j];
            }
        }
        let mut m = Vec::with_capacity(self.dim * 4);
        for &yr in y {
            m.extend(x.iter().map(|xj| yr * xj));
        }
        FamcStats {
            n: 1.0,
            g,
            s: y.iter().map(|t| t * t).sum(),
            m,
            e: 0.0,
        }
    }

    fn merged(&self, a: &FamcStats, b: &FamcStats) -> FamcStats {
        let mut g = a.g;
        for (x, y) in g.iter_mut().zip(&b.g) {
            *x += y;
        }
        let m = a.m.iter().zip(&b.m).map(|(x, y)| x + y).collect();
        FamcStats {
            n: a.n + b.n,
            g,
            s: a.s + b.s,
            m,
            e: self.error(a, Some(b)),
        }
    }

    fn cost(&self, a: &FamcStats, b: &FamcStats) -> (f64, f64) {
        let e = self.error(a, Some(b)) - a.e - b.e;
        let w = ward(a.n, b.n, self.dim, |i| a.m[i * 4 + 3], |i| b.m[i * 4 + 3]);
        (e + WARD_WEIGHT * w, 0.0)
    }

    fn work(&self) -> usize {
        20 * self.dim + 200
    }
}

#[derive(Clone)]
struct ZeroStats {
    n: f64,
    bits: Vec<u64>,
    sum: Vec<f64>,
}

struct Zero<'a, 'b> {
    points: &'a Points<'b>,
    tau: f64,
    words: usize,
}

fn popcount(bits: &[u64]) -> f64 {
    bits.iter().map(|w| w.count_ones() as f64).sum()
}

impl Model for Zero<'_, '_> {
    type Stats = ZeroStats;

    fn singleton(&self, v: usize) -> ZeroStats {
        let row = self.points.row(v);
        let mut bits = vec![0u64; self.words];
        for (i, x) in row.iter().enumerate() {
            if x.abs() >= self.tau && *x != 0.0 {
                bits[i / 64] |= 1 << (i % 64);
            }
        }
        ZeroStats {
            n: 1.0,
            bits,
            sum: row.to_vec(),
        }
    }

    fn merged(&self, a: &ZeroStats, b: &ZeroStats) -> ZeroStats {
        ZeroStats {
            n: a.n + b.n,
            bits: a.bits.iter().zip(&b.bits).map(|(x, y)| x | y).collect(),
            sum: a.sum.iter().zip(&b.sum).map(|(x, y)| x + y).collect(),
        }
    }

    fn cost(&self, a: &ZeroStats, b: &ZeroStats) -> (f64, f64) {
        let union: f64 = a
            .bits
            .iter()
            .zip(&b.bits)
            .map(|(x, y)| (x | y).count_ones() as f64)
            .sum();
        let c = (a.n + b.n) * union - a.n * popcount(&a.bits) - b.n * popcount(&b.bits);
        let w = ward(a.n, b.n, self.points.dim, |i| a.sum[i], |i| b.sum[i]);
        (c, w)
    }

    fn work(&self) -> usize {
        self.words + 3 * self.points.dim + 16
    }
}

/// A queued merge (min-heap order by cost, then ids).
struct Entry {
    cost: (f64, f64),
    a: u32,
    b: u32,
    va: u32,
    vb: u32,
}

impl Entry {
    fn key_cmp(&self, o: &Self) -> Ordering {
        self.cost
            .0
            .total_cmp(&o.cost.0)
            .then(self.cost.1.total_cmp(&o.cost.1))
            .then(self.a.cmp(&o.a))
            .then(self.b.cmp(&o.b))
    }
}

impl PartialEq for Entry {
    fn eq(&self, o: &Self) -> bool {
        self.key_cmp(o) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Entry {
    fn cmp(&self, o: &Self) -> Ordering {
        // Reversed: BinaryHeap is a max-heap.
        o.key_cmp(self)
    }
}

/// Hierarchical merging over mesh edges until `k` clusters remain or no
/// edge joins two clusters; labels are the surviving cluster ids (the
/// smallest vertex id of each cluster).
fn agglomerate<M: Model>(model: &M, adj: &Adjacency, k: usize) -> Vec<u32> {
    let n = adj.len();
    let mut stats: Vec<Option<M::Stats>> = (0..n).map(|_| None).collect();
    let mut alive = vec![true; n];
    let mut version = vec![0u32; n];
    let mut parent: Vec<u32> = (0..n as u32).collect();
    let mut nbrs: Vec<Vec<u32>> = (0..n).map(|v| adj.of(v).to_vec()).collect();
    let mut live = n;

    fn get<'s, M: Model>(model: &M, stats: &'s [Option<M::Stats>], id: usize) -> Cow<'s, M::Stats> {
        match &stats[id] {
            Some(s) => Cow::Borrowed(s),
            None => Cow::Owned(model.singleton(id)),
        }
    }

    let edges: Vec<(u32, u32)> = (0..n)
        .flat_map(|v| {
            adj.of(v)
                .iter()
                .filter(move |&&w| w as usize > v)
                .map(move |&w| (v as u32, w))
        })
        .collect();
    let mut heap: BinaryHeap<Entry> = edges
        .par_iter()
        .map(|&(a, b)| {
            let cost = model.cost(
                &get(model, &stats, a as usize),
                &get(model, &stats, b as usize),
            );
            Entry {
                cost,
                a,
                b,
                va: 0,
                vb: 0,
            }
        })
        .collect::<Vec<_>>()
        .into();

    // Once no mesh edge joins two clusters: the live cluster ids, all of
    // which are then candidate partners.
    let mut complete: Option<Vec<u32>> = None;
    while live > k {
        let Some(e) = heap.pop() else {
            if complete.is_some() {
                break;
            }
            let ids: Vec<u32> = (0..n as u32).filter(|&i| alive[i as usize]).collect();
            let c = ids.len();
            if (c * (c - 1) / 2).saturating_mul(model.work()) > COMPLETE_BUDGET {
                break;
            }
            let pairs: Vec<(u32, u32)> = (0..c)
                .flat_map(|i| (i + 1..c).map(move |j| (i, j)))
                .map(|(i, j)| (ids[i], ids[j]))
                .collect();
            let fresh: Vec<Entry> = pairs
                .par_iter()
                .map(|&(a, b)| Entry {
                    cost: model.cost(
                        &get(model, &stats, a as usize),
                        &get(model, &stats, b as usize),
                    ),
                    a,
                    b,
                    va: version[a as usize],
                    vb: version[b as usize],
                })
                .collect();
            heap.extend(fresh);
            complete = Some(ids);
            continue;
        };
        let (a, b) = (e.a as usize, e.b as usize);
        if !alive[a] || !alive[b] || version[a] != e.va || version[b] != e.vb {
            continue;
        }
        let (s, t) = (a.min(b), a.max(b));
        let merged = model.merged(&get(model, &stats, s), &get(model, &stats, t));
        stats[s] = Some(merged);
        stats[t] = None;
        alive[t] = false;
        version[s] += 1;
        parent[t] = s as u32;
        live -= 1;

        let nt = std::mem::take(&mut nbrs[t]);
        let ns = std::mem::take(&mut nbrs[s]);
        let mut nb: Vec<u32> = ns
            .iter()
            .chain(&nt)
            .copied()
            .filter(|&x| x as usize != s && x as usize != t)
            .collect();
        nb.sort_unstable();
        nb.dedup();
        for &x in &nt {
            if x as usize == s {
                continue;
            }
            let list = &mut nbrs[x as usize];
            if let Ok(i) = list.binary_search(&(t as u32)) {
                list.remove(i);
            }
            if let Err(i) = list.binary_search(&(s as u32)) {
                list.insert(i, s as u32);
            }
        }
        if live <= k {
            break;
        }
        if let Some(ids) = complete.as_mut() {
            if let Ok(i) = ids.binary_search(&(t as u32)) {
                ids.remove(i);
            }
            nb = ids.iter().copied().filter(|&x| x as usize != s).collect();
        }
        let ss = stats[s].as_ref().expect("merged cluster has statistics");
        let eval = |&x: &u32| {
            let cost = model.cost(ss, &get(model, &stats, x as usize));
            let (a, b) = (s.min(x as usize), s.max(x as usize));
            Entry {
                cost,
                a: a as u32,
                b: b as u32,
                va: version[a],
                vb: version[b],
            }
        };
        let fresh: Vec<Entry> = if nb.len() > 16 {
            nb.par_iter().map(eval).collect()
        } else {
            nb.iter().map(eval).collect()
        };
        heap.extend(fresh);
        nbrs[s] = nb;
    }

    // A cluster always merges into a smaller id, so the roots resolve in one
    // ascending pass.
    let mut root = parent;
    for v in 0..n {
        let p = root[v] as usize;
        if p != v {
            root[v] = root[p];
        }
    }
    root
}
