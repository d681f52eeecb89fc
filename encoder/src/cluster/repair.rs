//! Cluster repair (thesis 3.4): small separated parts of a cluster are
//! "drowned" into the surrounding cluster; large separated parts are kept
//! (the codec joins them by virtual bridges).

use super::adjacency::Adjacency;
use super::labels::relabel_contiguous;

/// The repair on its own.
///
/// Every cluster is split into its connected parts (vertices of the same
/// label connected through mesh edges). A part with at most `small_part`
/// vertices, and always a part of fewer than 3 vertices, is drowned: its
/// vertices take the label that most of the part's neighbouring vertices
/// (distinct vertices across mesh edges, all of other labels by definition)
/// have, ties to the smallest label. A part with no neighbour (an entire mesh
/// component, an isolated vertex) is kept. Larger parts are kept as they are.
///
/// Parts are drowned one at a time, smallest first (ties: smallest vertex
/// index), and a part whose extent may have changed in the current round (a
/// neighbour took its label) waits for the next round, when the parts are
/// recomputed. Each drowning joins the part to an existing part, so the
/// number of parts strictly decreases and the loop ends (at most one round
/// per part; in practice a handful).
///
/// Isolated vertices (in no triangle) keep their label when some vertex on a
/// mesh edge carries it; otherwise they join the cluster of the
/// lowest-indexed vertex that is on a mesh edge ([`super::cluster`] instead
/// puts them in the cluster nearest in feature space).
///
/// Finally labels are made contiguous, `0..K'`, in order of first appearance
/// by vertex index. `labels` is resized to `vertex_count` (new entries 0);
/// triangle corners `>= vertex_count` are ignored.
pub fn repair(
    labels: &mut Vec<u32>,
    vertex_count: usize,
    triangles: &[[u32; 3]],
    small_part: usize,
) {
    labels.resize(vertex_count, 0);
    let adj = Adjacency::new(vertex_count, triangles);
    repair_with(labels, &adj, small_part);
    let n = labels.len();
    if let Some(first) = (0..n).find(|&v| !adj.is_isolated(v)) {
        let connected: std::collections::HashSet<u32> = (0..n)
            .filter(|&v| !adj.is_isolated(v))
            .map(|v| labels[v])
            .collect();
        let fallback = labels[first];
        for (v, l) in labels.iter_mut().enumerate() {
            if adj.is_isolated(v) && !connected.contains(l) {
                *l = fallback;
            }
        }
    }
    relabel_contiguous(labels);
}

/// The drowning loop (labels need not be contiguous; they are not relabelled).
pub(crate) fn repair_with(labels: &mut [u32], adj: &Adjacency, small_part: usize) {
    let n = labels.len().min(adj.len());
    let threshold = small_part.max(2);
    let mut part = vec![u32::MAX; n];
    let mut stack: Vec<u32> = Vec::new();
    let mut seen_mark = vec![u32::MAX; n];
    // Every round that changes something removes at least one part, so `n`
    // rounds always suffice; the bound only makes that explicit.
    for _round in 0..=n {
        // Connected parts: members listed contiguously, part by part.
        part.iter_mut().for_each(|p| *p = u32::MAX);
        let mut members: Vec<u32> = Vec::with_capacity(n);
        let mut starts: Vec<usize> = Vec::new();
        for s in 0..n {
            if part[s] != u32::MAX {
                continue;
            }
            let id = starts.len() as u32;
            starts.push(members.len());
            part[s] = id;
            stack.push(s as u32);
            while let Some(x) = stack.pop() {
                members.push(x);
                for &y in adj.of(x as usize) {
                    let y = y as usize;
                    if part[y] == u32::MAX && labels[y] == labels[s] {
                        part[y] = id;
                        stack.push(y as u32);
                    }
                }
            }
        }
        starts.push(members.len());
        let parts = starts.len() - 1;
        let size = |p: usize| starts[p + 1] - starts[p];
        let mut order: Vec<usize> = (0..parts).filter(|&p| size(p) <= threshold).collect();
        // Parts are numbered by their smallest vertex, so the id breaks ties.
        order.sort_by_key(|&p| (size(p), p));
        let mut dirty = vec![false; parts];
        let mut changed = false;
        let mut counts: Vec<(u32, u32)> = Vec::new();
        for p in order {
            if dirty[p] {
                continue;
            }
            let verts = &members[starts[p]..starts[p + 1]];
            let own = labels[verts[0] as usize];
            counts.clear();
            for &x in verts {
                for &y in adj.of(x as usize) {
                    let y = y as usize;
                    if labels[y] != own && seen_mark[y] != p as u32 {
                        seen_mark[y] = p as u32;
                        counts.push((labels[y], 1));
                    }
                }
            }
            if counts.is_empty() {
                continue;
            }
            counts.sort_unstable();
            let mut best = (0u32, u32::MAX);
            let mut i = 0;
            while i < counts.len() {
                let mut j = i;
                while j < counts.len() && counts[j].0 == counts[i].0 {
                    j += 1;
                }
                let c = (j - i) as u32;
                if c > best.0 {
                    best = (c, counts[i].0);
                }
                i = j;
            }
            let new = best.1;
            for &x in verts {
                labels[x as usize] = new;
            }
            // The parts that touch this one and carry `new` have grown: their
            // extent is stale until the next round.
            for &x in verts {
                for &y in adj.of(x as usize) {
                    let q = part[y as usize] as usize;
                    if q != p && labels[y as usize] == new {
                        dirty[q] = true;
                    }
                }
            }
            dirty[p] = true;
            changed = true;
        }
        // Reset marks (part ids are reused next round).
        seen_mark.iter_mut().for_each(|m| *m = u32::MAX);
        if !changed {
            break;
        }
    }
}
