//! The in-memory animation every input format is read into.

use std::ops::Range;

/// A dynamic triangle mesh: constant triangles, `frame_count` frames of
/// `vertex_count` positions, with the named parts and the time base of its
/// source when it has them.
#[derive(Debug, Clone, PartialEq, Default)]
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
    /// Named parts (a glTF primitive, an OBJ `o`/`g`): consecutive vertex
    /// and triangle ranges that together cover every vertex and triangle,
    /// in order. Empty: the whole animation is one unnamed part.
    pub groups: Vec<Group>,
    /// When the frames are, if the source says (glTF, PC2, MDD).
    pub time: Option<TimeBase>,
}

/// A named part of an animation: the vertices and triangles of one source
/// mesh or primitive.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Group {
    /// The source's name for it (may be empty).
    pub name: String,
    /// Its vertices.
    pub vertices: Range<u32>,
    /// Its triangles.
    pub triangles: Range<u32>,
}

/// The time of each frame: frame `i` is at `start + i / rate` seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeBase {
    /// Frames per second.
    pub rate: FrameRate,
    /// Time of frame 0, in seconds.
    pub start: f64,
}

/// A frame rate as an exact fraction, frames per second =
/// `numerator / denominator` (24/1, 30000/1001, ...).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameRate {
    /// Frames...
    pub numerator: u32,
    /// ... per this many seconds (at least 1).
    pub denominator: u32,
}

impl FrameRate {
    /// Frames per second.
    pub fn fps(self) -> f64 {
        f64::from(self.numerator) / f64::from(self.denominator.max(1))
    }

    /// The fraction for `fps` frames per second: exact for whole and
    /// NTSC-style rates (29.97 = 30000/1001), else to a thousandth of a
    /// frame per second; `None` unless `fps` is finite, positive and at
    /// most 2^20.
    pub fn from_fps(fps: f64) -> Option<FrameRate> {
        if !(fps.is_finite() && fps > 0.0 && fps <= f64::from(1u32 << 20)) {
            return None;
        }
        let ntsc = fps * 1.001;
        if (ntsc - ntsc.round()).abs() < 1e-6 && (fps - fps.round()).abs() > 1e-6 {
            return Some(FrameRate {
                numerator: ntsc.round() as u32 * 1000,
                denominator: 1001,
            });
        }
        let numerator = (fps * 1000.0).round() as u64;
        let g = gcd(numerator, 1000);
        Some(FrameRate {
            numerator: (numerator / g) as u32,
            denominator: (1000 / g) as u32,
        })
        .filter(|r| r.numerator > 0)
    }
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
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

/// The rotation of triangle `t` that is smallest (lexicographically; it
/// starts with its smallest index, orientation kept): equal for two
/// triangles that are the same, and the form the decoder outputs every
/// triangle in (the format's one definition).
pub fn canonical_rotation(t: [u32; 3]) -> [u32; 3] {
    dymesh_decoder::codec::triangles::canonical(t)
}

/// Triangles as a sorted list of [`canonical_rotation`]s: equal for two
/// lists of the same oriented triangles in any order.
pub fn canonical_triangles(triangles: &[[u32; 3]]) -> Vec<[u32; 3]> {
    let mut v: Vec<[u32; 3]> = triangles.iter().map(|&t| canonical_rotation(t)).collect();
    v.sort_unstable();
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_rates_are_exact_fractions() {
        let r = |n, d| {
            Some(FrameRate {
                numerator: n,
                denominator: d,
            })
        };
        assert_eq!(FrameRate::from_fps(24.0), r(24, 1));
        assert_eq!(FrameRate::from_fps(30000.0 / 1001.0), r(30000, 1001));
        assert_eq!(FrameRate::from_fps(23.976), r(2997, 125));
        assert_eq!(FrameRate::from_fps(24000.0 / 1001.0), r(24000, 1001));
        assert_eq!(FrameRate::from_fps(12.5), r(25, 2));
        assert_eq!(FrameRate::from_fps(0.0), None);
        assert_eq!(FrameRate::from_fps(f64::NAN), None);
        assert_eq!(FrameRate::from_fps(1e-9), None);
        // A rounded NTSC rate is taken as written.
        assert_eq!(FrameRate::from_fps(59.94), r(2997, 50));
    }
}
