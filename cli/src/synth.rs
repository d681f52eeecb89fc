//! A procedural animation for `dymesh demo`, tests and scaling studies: an
//! open tube (two boundary loops) that swims, bending along a travelling
//! wave while its radius breathes, plus a small rigid cube orbiting it (a
//! second component), so every part of the codec is exercised without input
//! files.

use dymesh_encoder::Animation;

/// Shape of the generated animation.
#[derive(Debug, Clone, Copy)]
pub struct SynthParams {
    /// Vertices around the tube.
    pub around: usize,
    /// Rings along the tube.
    pub along: usize,
    /// Frames.
    pub frames: usize,
}

impl Default for SynthParams {
    fn default() -> Self {
        SynthParams {
            around: 32,
            along: 64,
            frames: 120,
        }
    }
}

impl SynthParams {
    /// Parameters giving about `vertices` vertices (at least 16 per ring).
    pub fn with_size(vertices: usize, frames: usize) -> Self {
        let around = ((vertices as f64 / 4.0).sqrt().round() as usize).max(16);
        let along = ((vertices.saturating_sub(8)) / around).max(4);
        SynthParams {
            around,
            along,
            frames: frames.max(1),
        }
    }
}

/// Generates the animation.
pub fn generate(p: &SynthParams) -> Animation {
    let triangles = triangles(p);
    let vertex_count = vertex_count(p);
    let mut positions = Vec::with_capacity(vertex_count * p.frames * 3);
    for f in 0..p.frames {
        frame(p, f, &mut positions);
    }
    Animation {
        vertex_count,
        frame_count: p.frames,
        positions,
        triangles,
        ..Default::default()
    }
}

/// Vertices of the animation [`generate`] gives.
pub fn vertex_count(p: &SynthParams) -> usize {
    p.around.max(3) * p.along.max(2) + 8
}

/// Triangles of the animation [`generate`] gives.
pub fn triangles(p: &SynthParams) -> Vec<[u32; 3]> {
    let (m, n) = (p.around.max(3), p.along.max(2));
    let tube_vertices = m * n;
    let mut triangles = Vec::with_capacity(2 * m * (n - 1) + 12);
    for j in 0..n - 1 {
        for i in 0..m {
            let a = (j * m + i) as u32;
            let b = (j * m + (i + 1) % m) as u32;
            let c = a + m as u32;
            let d = b + m as u32;
            triangles.push([a, b, d]);
            triangles.push([a, d, c]);
        }
    }
    let cube = tube_vertices as u32;
    for f in [
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ] {
        triangles.push([cube + f[0], cube + f[1], cube + f[2]]);
    }
    triangles
}

/// Appends frame `f`'s positions (xyz per vertex) of the animation
/// [`generate`] gives to `positions`: a long animation can be written a
/// frame at a time.
pub fn frame(p: &SynthParams, f: usize, positions: &mut Vec<f32>) {
    let (m, n) = (p.around.max(3), p.along.max(2));
    let length = 4.0f64;
    let t = f as f64 / p.frames.max(1) as f64 * std::f64::consts::TAU;
    for j in 0..n {
        let s = j as f64 / (n - 1) as f64; // 0..1 along the body
        let x = (s - 0.5) * length + 0.8 * t.sin();
        // Travelling bend and a breathing radius.
        let bend = 0.35 * (2.0 * std::f64::consts::PI * s * 1.5 - 2.0 * t).sin() * (0.3 + s);
        let lift = 0.15 * (std::f64::consts::PI * s + t).cos();
        let radius = 0.3
            * (1.0 + 0.15 * (3.0 * t + 4.0 * s).sin())
            * (0.6 + 0.4 * (std::f64::consts::PI * s).sin());
        let twist = 0.5 * s * (t).sin();
        for i in 0..m {
            let a = i as f64 / m as f64 * std::f64::consts::TAU + twist;
            positions.push(x as f32);
            positions.push((bend + radius * a.cos()) as f32);
            positions.push((lift + radius * a.sin()) as f32);
        }
    }
    // A rigid cube orbiting the tube.
    let (cx, cy, cz) = (1.5 * t.cos(), 0.9 + 0.2 * (2.0 * t).sin(), 1.5 * t.sin());
    let (sa, ca) = (3.0 * t).sin_cos();
    for k in 0..8 {
        let lx = if k & 1 != 0 { 0.2 } else { -0.2 };
        let ly = if k & 2 != 0 { 0.2 } else { -0.2 };
        let lz = if k & 4 != 0 { 0.2 } else { -0.2 };
        positions.push((cx + ca * lx - sa * lz) as f32);
        positions.push((cy + ly) as f32);
        positions.push((cz + sa * lx + ca * lz) as f32);
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn sizes_are_consistent() {
        let a = super::generate(&super::SynthParams::default());
        assert_eq!(a.positions.len(), a.vertex_count * a.frame_count * 3);
        assert!(a
            .triangles
            .iter()
            .flatten()
            .all(|&i| (i as usize) < a.vertex_count));
        assert!(a.positions.iter().all(|x| x.is_finite()));
    }
}
