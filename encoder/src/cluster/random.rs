//! Random clustering (thesis 4.2): `K` seed vertices drawn with SplitMix64
//! from the seed (distinct, partial Fisher-Yates over all vertices; cluster
//! `i` = the `i`-th draw), grown over the mesh by breadth-first search in
//! rounds: in each round every cluster, in id order, takes the unassigned
//! neighbours of the vertices it took in the previous round (one ring per
//! round), so a vertex reached by several clusters in the same round goes to
//! the smallest id. Vertices still unassigned afterwards (mesh components
//! without a seed) are seeded in vertex order, each with a new cluster grown
//! over its component; [`super::cluster`] then merges clusters down to `K`
//! ([`super::merge_to_count`]) if that made more than `K`.

use super::adjacency::Adjacency;
use super::rng::SplitMix64;

/// Random-growth labels.
pub fn random(adj: &Adjacency, k: usize, seed: u64) -> Vec<u32> {
    let n = adj.len();
    if n == 0 {
        return Vec::new();
    }
    let mut rng = SplitMix64::new(seed);
    let seeds = rng.sample(n, k.clamp(1, n));
    let mut labels = vec![u32::MAX; n];
    let mut fronts: Vec<Vec<u32>> = Vec::with_capacity(seeds.len());
    for (c, &s) in seeds.iter().enumerate() {
        labels[s] = c as u32;
        fronts.push(vec![s as u32]);
    }
    grow(adj, &mut labels, &mut fronts);
    for v in 0..n {
        if labels[v] == u32::MAX {
            let c = fronts.len() as u32;
            labels[v] = c;
            let mut one = vec![vec![v as u32]];
            grow(adj, &mut labels, &mut one);
            fronts.push(Vec::new());
        }
    }
    labels
}

/// Grows the clusters whose last ring is `fronts[c]` (cluster ids are the
/// labels already set on those vertices) until no front moves.
fn grow(adj: &Adjacency, labels: &mut [u32], fronts: &mut [Vec<u32>]) {
    let mut next = Vec::new();
    loop {
        let mut moved = false;
        for front in fronts.iter_mut() {
            let Some(&first) = front.first() else {
                continue;
            };
            let c = labels[first as usize];
            next.clear();
            for &x in front.iter() {
                for &y in adj.of(x as usize) {
                    if labels[y as usize] == u32::MAX {
                        labels[y as usize] = c;
                        next.push(y);
                    }
                }
            }
            std::mem::swap(front, &mut next);
            moved |= !front.is_empty();
        }
        if !moved {
            break;
        }
    }
}
