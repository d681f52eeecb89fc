//! Vertex clustering (thesis 3.1) and the repair of split clusters (3.4).
//!
//! Every method returns one label per vertex; [`cluster`] then passes the
//! labels through the same post-processing:
//!
//! 1. if a method produced more than the requested `K` clusters (only
//!    possible with the mesh-driven methods when the mesh has more connected
//!    components than `K`), the smallest cluster is merged into the cluster
//!    whose mean feature vector is nearest (Euclidean), repeatedly, until `K`
//!    remain ([`merge_to_count`]);
//! 2. [`repair`] drowns small separated parts of clusters;
//! 3. isolated vertices (in no triangle) join the cluster whose mean feature
//!    vector (over the vertices that are in triangles) is nearest;
//! 4. labels are made contiguous, `0..K'`, in order of first appearance by
//!    vertex index.
//!
//! Every step is deterministic: the parallel parts (rayon) compute values
//! independently per item and never reduce floating-point values in an order
//! that depends on the scheduling, so the labels do not depend on the thread
//! count.
//!
//! The methods (one file each):
//! - [`Method::KMeansL1`] / [`Method::KMeansL2`]: k-means on the PCA
//!   features ([`kmeans`]);
//! - [`Method::Facility`]: facility location ([`facility`]);
//! - [`Method::EdgeCollapse`] / [`Method::EdgeCollapseZero`]: hierarchical
//!   clustering by edge collapses with the FAMC cost or the thresholded-vector
//!   cost ([`edge_collapse`]);
//! - [`Method::Random`]: random seeds grown over the mesh ([`random`]).

use std::borrow::Cow;

pub mod edge_collapse;
pub mod facility;
pub mod kmeans;
pub mod random;
mod repair;

pub use repair::repair;

/// A vertex clustering method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// k-means with the L1 distance (thesis' recommendation; the default).
    KMeansL1,
    /// k-means with the Euclidean distance.
    KMeansL2,
    /// Facility location (thesis 3.1.3).
    Facility,
    /// Edge collapses driven by the FAMC motion-compensation error (3.1.4).
    EdgeCollapse,
    /// Edge collapses driven by thresholded feature vectors (eq. 3.5).
    EdgeCollapseZero,
    /// Random seeds grown over the mesh (4.2).
    Random,
}

impl Method {
    /// Every method, in the order of the thesis.
    pub const ALL: [Method; 6] = [
        Method::KMeansL1,
        Method::KMeansL2,
        Method::Facility,
        Method::EdgeCollapse,
        Method::EdgeCollapseZero,
        Method::Random,
    ];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Method::KMeansL1 => "kmeans-l1",
            Method::KMeansL2 => "kmeans-l2",
            Method::Facility => "facility",
            Method::EdgeCollapse => "edge-collapse",
            Method::EdgeCollapseZero => "edge-collapse-zero",
            Method::Random => "random",
        }
    }

    /// The method of a command-line name (ASCII case-insensitive).
    pub fn parse(s: &str) -> Option<Method> {
        Method::ALL
            .into_iter()
            .find(|m| m.name().eq_ignore_ascii_case(s.trim()))
    }

    /// The L_p exponent used when [`ClusterOptions::distance_norm`] is "auto"
    /// (not a positive finite number): 2 for kmeans-l2, 1 otherwise.
    pub fn default_norm(self) -> f64 {
        match self {
            Method::KMeansL2 => 2.0,
            _ => 1.0,
        }
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What the clustering sees of the animation.
#[derive(Debug, Clone, Copy)]
pub struct ClusterInput<'a> {
    /// Number of vertices `V`.
    pub vertex_count: usize,
    /// Number of frames `F`.
    pub frames: usize,
    /// Trajectories, row-major `V x 3F` (row `v` = `[x0,y0,z0,x1,y1,z1,...]`
    /// of vertex `v`), any consistent units.
    pub trajectories: &'a [f64],
    /// PCA-projected trajectories: row `v` = coefficients of vertex `v` on the
    /// global PCA basis, by decreasing importance, `V x D`.
    pub features: &'a [f64],
    /// `D`.
    pub feature_dim: usize,
    /// The mesh's triangles (indices `>= V` are ignored).
    pub triangles: &'a [[u32; 3]],
}

/// Clustering parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct ClusterOptions {
    /// The method.
    pub method: Method,
    /// Requested number of clusters `K` (0 is treated as 1; at most `V`).
    pub clusters: usize,
    /// The `p` of the L_p distance (eq. 3.1) used by k-means and facility
    /// location. A value that is not a positive finite number (the default,
    /// 0) means the method's own: 1 for kmeans-l1 and facility, 2 for
    /// kmeans-l2 ([`Method::default_norm`]). An explicit value overrides the
    /// method's (kmeans-l1 with `distance_norm = 3` is L3 k-means).
    pub distance_norm: f64,
    /// Repair threshold: separated parts of a cluster with at most this many
    /// vertices are drowned (parts of fewer than 3 vertices always are).
    pub small_part: usize,
    /// Seed of the random method (and of the candidate sampling of facility
    /// location).
    pub seed: u64,
    /// Threshold of edge-collapse-zero, relative: a feature coefficient is
    /// "zero" when its magnitude is below `zero_threshold` times the
    /// root-mean-square of the first (largest) feature column.
    pub zero_threshold: f64,
}

impl Default for ClusterOptions {
    fn default() -> Self {
        ClusterOptions {
            method: Method::KMeansL1,
            clusters: 8,
            distance_norm: 0.0,
            small_part: 10,
            seed: 0,
            zero_threshold: 0.02,
        }
    }
}

impl ClusterOptions {
    /// The default options with another method.
    pub fn for_method(method: Method) -> Self {
        ClusterOptions {
            method,
            ..ClusterOptions::default()
        }
    }

    /// The L_p exponent actually used.
    pub fn norm(&self) -> f64 {
        if self.distance_norm.is_finite() && self.distance_norm > 0.0 {
            self.distance_norm
        } else {
            self.method.default_norm()
        }
    }
}

/// Labels in `0..K'` (contiguous, `1 <= K' <= clusters requested`), one per
/// vertex, after repair. Empty when `vertex_count` is 0.
pub fn cluster(input: &ClusterInput, opts: &ClusterOptions) -> Vec<u32> {
    let v = input.vertex_count;
    if v == 0 {
        return Vec::new();
    }
    let k = opts.clusters.clamp(1, v);
    let adj = Adjacency::new(v, input.triangles);
    let points = Points::of_input(input);
    let mut labels = match opts.method {
        Method::KMeansL1 | Method::KMeansL2 => kmeans::kmeans(&points, k, opts.norm()),
        Method::Facility => facility::facility(&points, k, opts.norm(), opts.seed),
        Method::EdgeCollapse => edge_collapse::famc(input, &points, &adj, k),
        Method::EdgeCollapseZero => edge_collapse::zero(&points, &adj, k, opts.zero_threshold),
        Method::Random => random::random(&adj, k, opts.seed),
    };
    labels.resize(v, 0);
    merge_to_count(&mut labels, k, &points);
    repair::repair_with(&mut labels, &adj, opts.small_part);
    assign_isolated(&mut labels, &adj, &points);
    relabel_contiguous(&mut labels);
    labels
}

/// The vertices' feature vectors as the methods see them: the PCA features,
/// or the trajectories when there are no features, or nothing (dimension 0)
/// when there are neither.
#[derive(Debug, Clone)]
pub struct Points<'a> {
    data: Cow<'a, [f64]>,
    /// Number of points.
    pub n: usize,
    /// Dimension of each point.
    pub dim: usize,
}

impl<'a> Points<'a> {
    /// `n` points of `dim` values, row-major (a short slice gives fewer
    /// dimensions, never a panic).
    pub fn new(data: &'a [f64], n: usize, dim: usize) -> Points<'a> {
        let dim = data.len().checked_div(n).map_or(0, |per| dim.min(per));
        Points {
            data: Cow::Borrowed(&data[..n * dim]),
            n,
            dim,
        }
    }

    fn of_input(input: &ClusterInput<'a>) -> Points<'a> {
        let n = input.vertex_count;
        let p = Points::new(input.features, n, input.feature_dim);
        if p.dim > 0 {
            return p;
        }
        Points::new(input.trajectories, n, input.frames.saturating_mul(3))
    }

    /// Point `i`.
    #[inline]
    pub fn row(&self, i: usize) -> &[f64] {
        &self.data[i * self.dim..(i + 1) * self.dim]
    }

    /// The first `dim` coordinates of every point.
    pub fn truncated(&self, dim: usize) -> Points<'_> {
        let dim = dim.min(self.dim);
        if dim == self.dim {
            return Points {
                data: Cow::Borrowed(&self.data),
                n: self.n,
                dim,
            };
        }
        let mut data = Vec::with_capacity(self.n * dim);
        for i in 0..self.n {
            data.extend_from_slice(&self.row(i)[..dim]);
        }
        Points {
            data: Cow::Owned(data),
            n: self.n,
            dim,
        }
    }
}

/// Vertex adjacency through mesh edges, compressed (CSR), sorted, without
/// self-loops or duplicates.
#[derive(Debug, Clone)]
pub struct Adjacency {
    offsets: Vec<usize>,
    neighbours: Vec<u32>,
}

impl Adjacency {
    /// The adjacency of `vertex_count` vertices; triangle corners `>=
    /// vertex_count` are ignored (with the edges they would make).
    pub fn new(vertex_count: usize, triangles: &[[u32; 3]]) -> Adjacency {
        let mut pairs: Vec<(u32, u32)> = Vec::with_capacity(triangles.len() * 6);
        for t in triangles {
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                if a != b && (a as usize) < vertex_count && (b as usize) < vertex_count {
                    pairs.push((a, b));
                    pairs.push((b, a));
                }
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        let mut offsets = vec![0usize; vertex_count + 1];
        for &(a, _) in &pairs {
            offsets[a as usize + 1] += 1;
        }
        for i in 0..vertex_count {
            offsets[i + 1] += offsets[i];
        }
        let neighbours = pairs.into_iter().map(|(_, b)| b).collect();
        Adjacency {
            offsets,
            neighbours,
        }
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Whether there are no vertices.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The neighbours of `v`, ascending.
    #[inline]
    pub fn of(&self, v: usize) -> &[u32] {
        &self.neighbours[self.offsets[v]..self.offsets[v + 1]]
    }

    /// Whether `v` is on no mesh edge.
    #[inline]
    pub fn is_isolated(&self, v: usize) -> bool {
        self.offsets[v] == self.offsets[v + 1]
    }
}

/// `sum_i |a_i - b_i|^p` (the L_p distance raised to `p`: same order).
#[inline]
pub(crate) fn lp_pow(a: &[f64], b: &[f64], p: f64) -> f64 {
    if p == 1.0 {
        a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum()
    } else if p == 2.0 {
        a.iter()
            .zip(b)
            .map(|(x, y)| {
                let d = x - y;
                d * d
            })
            .sum()
    } else {
        a.iter().zip(b).map(|(x, y)| (x - y).abs().powf(p)).sum()
    }
}

/// The L_p distance itself.
#[inline]
pub(crate) fn lp_dist(a: &[f64], b: &[f64], p: f64) -> f64 {
    let s = lp_pow(a, b, p);
    if p == 1.0 {
        s
    } else if p == 2.0 {
        s.sqrt()
    } else {
        s.powf(1.0 / p)
    }
}

/// A small deterministic PRNG (SplitMix64).
#[derive(Debug, Clone)]
pub(crate) struct SplitMix64(u64);

impl SplitMix64 {
    pub(crate) fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (`n > 0`), without modulo bias.
    pub(crate) fn below(&mut self, n: usize) -> usize {
        let n = n as u64;
        let zone = u64::MAX - u64::MAX % n;
        loop {
            let x = self.next_u64();
            if x < zone {
                return (x % n) as usize;
            }
        }
    }

    /// `count` distinct values of `0..n` in draw order (partial
    /// Fisher-Yates); all of `0..n` if `count >= n`.
    pub(crate) fn sample(&mut self, n: usize, count: usize) -> Vec<usize> {
        let mut idx: Vec<usize> = (0..n).collect();
        let count = count.min(n);
        for i in 0..count {
            let j = i + self.below(n - i);
            idx.swap(i, j);
        }
        idx.truncate(count);
        idx
    }
}

/// Relabels to `0..K'` in order of first appearance by vertex index; returns
/// `K'`.
pub(crate) fn relabel_contiguous(labels: &mut [u32]) -> usize {
    let mut map: std::collections::HashMap<u32, u32> = std::collections::HashMap::new();
    for l in labels.iter_mut() {
        let next = map.len() as u32;
        *l = *map.entry(*l).or_insert(next);
    }
    map.len()
}

/// Per-cluster sums of the feature vectors (for mean feature vectors).
struct Centroids {
    count: Vec<f64>,
    sum: Vec<f64>,
    dim: usize,
}

impl Centroids {
    /// Sums over the vertices `v` with `include(v)`, labels in `0..k`.
    fn new(labels: &[u32], k: usize, points: &Points, include: impl Fn(usize) -> bool) -> Self {
        let dim = points.dim;
        let mut count = vec![0.0; k];
        let mut sum = vec![0.0; k * dim];
        for (v, &l) in labels.iter().enumerate() {
            if include(v) {
                let l = l as usize;
                count[l] += 1.0;
                for (s, x) in sum[l * dim..(l + 1) * dim].iter_mut().zip(points.row(v)) {
                    *s += x;
                }
            }
        }
        Centroids { count, sum, dim }
    }

    /// Squared distance between `x` and the mean of cluster `c`.
    fn dist2(&self, c: usize, x: &[f64]) -> f64 {
        let n = self.count[c];
        self.sum[c * self.dim..(c + 1) * self.dim]
            .iter()
            .zip(x)
            .map(|(s, x)| {
                let d = s / n - x;
                d * d
            })
            .sum()
    }
}

/// Merges clusters until at most `k` remain: repeatedly, the smallest cluster
/// (ties: smallest label) joins the cluster whose mean feature vector is
/// nearest to its own (Euclidean; ties: smallest label). Labels are made
/// contiguous first.
pub fn merge_to_count(labels: &mut [u32], k: usize, points: &Points) {
    let k = k.max(1);
    let mut count = relabel_contiguous(labels);
    if count <= k {
        return;
    }
    let c = Centroids::new(labels, count, points, |_| true);
    let dim = c.dim;
    let (mut size, mut sum) = (c.count, c.sum);
    let mut alive = vec![true; count];
    // target[l] = the label that cluster l was merged into.
    let mut target: Vec<u32> = (0..count as u32).collect();
    while count > k {
        let mut small = usize::MAX;
        for l in 0..alive.len() {
            if alive[l] && (small == usize::MAX || size[l] < size[small]) {
                small = l;
            }
        }
        let mean_s: Vec<f64> = sum[small * dim..(small + 1) * dim]
            .iter()
            .map(|s| s / size[small])
            .collect();
        let mut best = (f64::INFINITY, usize::MAX);
        for l in 0..alive.len() {
            if !alive[l] || l == small {
                continue;
            }
            let d: f64 = sum[l * dim..(l + 1) * dim]
                .iter()
                .zip(&mean_s)
                .map(|(s, m)| {
                    let d = s / size[l] - m;
                    d * d
                })
                .sum();
            if d < best.0 || best.1 == usize::MAX {
                best = (d, l);
            }
        }
        let into = best.1;
        alive[small] = false;
        size[into] += size[small];
        for j in 0..dim {
            sum[into * dim + j] += sum[small * dim + j];
        }
        target[small] = into as u32;
        count -= 1;
    }
    for l in labels.iter_mut() {
        let mut t = *l;
        while target[t as usize] != t {
            t = target[t as usize];
        }
        *l = t;
    }
    relabel_contiguous(labels);
}

/// Isolated vertices (on no mesh edge) join the cluster whose mean feature
/// vector, over the non-isolated vertices, is nearest (Euclidean; ties:
/// smallest label). Nothing changes when every vertex is isolated.
fn assign_isolated(labels: &mut [u32], adj: &Adjacency, points: &Points) {
    let n = labels.len();
    if !(0..n).any(|v| adj.is_isolated(v)) || (0..n).all(|v| adj.is_isolated(v)) {
        return;
    }
    let k = relabel_contiguous(labels);
    let c = Centroids::new(labels, k, points, |v| !adj.is_isolated(v));
    for (v, label) in labels.iter_mut().enumerate() {
        if !adj.is_isolated(v) {
            continue;
        }
        let x = points.row(v);
        let mut best = (f64::INFINITY, u32::MAX);
        for l in 0..k {
            if c.count[l] > 0.0 {
                let d = c.dist2(l, x);
                if d < best.0 || best.1 == u32::MAX {
                    best = (d, l as u32);
                }
            }
        }
        *label = best.1;
    }
}

#[cfg(test)]
mod tests;
