//! Post-processing of labels: contiguous numbering, merging down to the
//! requested count, and isolated vertices.

use super::adjacency::Adjacency;
use super::input::Points;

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
pub(super) fn assign_isolated(labels: &mut [u32], adj: &Adjacency, points: &Points) {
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
