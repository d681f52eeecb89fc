//! The in-memory animation every input format is read into.

/// A dynamic triangle mesh: constant triangles, `frame_count` frames of
/// `vertex_count` positions.
#[derive(Debug, Clone, PartialEq)]
pub struct Animation {
    /// Number of vertices per frame.
    pub vertex_count: usize,
    /// Number of frames.
    pub frame_count: usize,
    /// Positions, frame-major: `positions[(f * vertex_count + v) * 3 + axis]`
    /// (the PC2 layout).
    pub positions: Vec<f32>,
    /// Triangles as vertex indices (0-based), counter-clockwise as read.
    pub triangles: Vec<[u32; 3]>,
}

impl Animation {
    /// Position of vertex `v` in frame `f`.
    pub fn position(&self, f: usize, v: usize) -> [f32; 3] {
        let i = (f * self.vertex_count + v) * 3;
        [
            self.positions[i],
            self.positions[i + 1],
            self.positions[i + 2],
        ]
    }

    /// The undirected edges of the triangles, each once, sorted.
    pub fn edges(&self) -> Vec<(u32, u32)> {
        let mut edges: Vec<(u32, u32)> = self
            .triangles
            .iter()
            .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
            .map(|(a, b)| (a.min(b), a.max(b)))
            .collect();
        edges.sort_unstable();
        edges.dedup();
        edges
    }

    /// The smallest and largest coordinate on each axis over all frames.
    pub fn bounding_box(&self) -> ([f32; 3], [f32; 3]) {
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        for p in self.positions.chunks_exact(3) {
            for a in 0..3 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        (lo, hi)
    }

    /// One frame's positions as a flat `[x, y, z, ...]` slice.
    pub fn frame(&self, f: usize) -> &[f32] {
        &self.positions[f * self.vertex_count * 3..(f + 1) * self.vertex_count * 3]
    }
}

/// The rotation of triangle `t` that starts with its smallest index
/// (orientation kept): equal for two triangles that are the same.
pub fn canonical_rotation(t: [u32; 3]) -> [u32; 3] {
    let [a, b, c] = t;
    if a <= b && a <= c {
        [a, b, c]
    } else if b <= a && b <= c {
        [b, c, a]
    } else {
        [c, a, b]
    }
}

/// Triangles as a sorted list of [`canonical_rotation`]s: equal for two
/// lists of the same oriented triangles in any order.
pub fn canonical_triangles(triangles: &[[u32; 3]]) -> Vec<[u32; 3]> {
    let mut v: Vec<[u32; 3]> = triangles.iter().map(|&t| canonical_rotation(t)).collect();
    v.sort_unstable();
    v
}
