//! Vertex adjacency through the mesh's edges.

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
        // Each vertex's edge ends (duplicates included) bucketed by a
        // counting pass, then each short list sorted and deduplicated: the
        // same lists as sorting all the pairs, in time linear in the mesh
        // (the refinement repairs every clustering it gives).
        let edges = |t: &[u32; 3]| {
            [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])]
                .into_iter()
                .filter(|&(a, b)| {
                    a != b && (a as usize) < vertex_count && (b as usize) < vertex_count
                })
        };
        let mut starts = vec![0usize; vertex_count + 1];
        for t in triangles {
            for (a, b) in edges(t) {
                starts[a as usize + 1] += 1;
                starts[b as usize + 1] += 1;
            }
        }
        for i in 0..vertex_count {
            starts[i + 1] += starts[i];
        }
        let mut ends = vec![0u32; starts[vertex_count]];
        let mut fill = starts.clone();
        for t in triangles {
            for (a, b) in edges(t) {
                ends[fill[a as usize]] = b;
                fill[a as usize] += 1;
                ends[fill[b as usize]] = a;
                fill[b as usize] += 1;
            }
        }
        let mut offsets = vec![0usize; vertex_count + 1];
        let mut neighbours = Vec::with_capacity(ends.len());
        for v in 0..vertex_count {
            let list = &mut ends[starts[v]..starts[v + 1]];
            list.sort_unstable();
            let first = neighbours.len();
            for &b in list.iter() {
                if neighbours.len() == first || neighbours.last() != Some(&b) {
                    neighbours.push(b);
                }
            }
            offsets[v + 1] = neighbours.len();
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The lists are those of sorting and deduplicating every edge's two
    /// ends, out-of-range corners and degenerate edges left out.
    #[test]
    fn lists_are_the_sorted_distinct_neighbours() {
        let mut triangles: Vec<[u32; 3]> = (0..400u32)
            .map(|i| [i * 7 % 61, (i * 13 + 5) % 61, (i * 29 + 11) % 64])
            .collect();
        triangles.extend([[3, 3, 4], [5, 5, 5], [70, 1, 2]]);
        let v = 62;
        let adj = Adjacency::new(v, &triangles);
        let mut pairs: Vec<(u32, u32)> = Vec::new();
        for t in &triangles {
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                if a != b && (a as usize) < v && (b as usize) < v {
                    pairs.push((a, b));
                    pairs.push((b, a));
                }
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        assert_eq!(adj.len(), v);
        for x in 0..v {
            let want: Vec<u32> = pairs
                .iter()
                .filter(|p| p.0 == x as u32)
                .map(|p| p.1)
                .collect();
            assert_eq!(adj.of(x), &want[..], "vertex {x}");
            assert_eq!(adj.is_isolated(x), want.is_empty());
        }
        assert!(Adjacency::new(0, &triangles).is_empty());
    }
}
