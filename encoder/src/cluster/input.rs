//! What the clustering methods see: the animation's trajectories, their
//! PCA features, and the mesh.

use std::borrow::Cow;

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

/// The vertices' feature vectors as the methods see them: the PCA features,
/// or the trajectories when there are no features, or nothing (dimension 0)
/// when there are neither.
#[derive(Debug, Clone)]
pub struct Points<'a> {
    pub(super) data: Cow<'a, [f64]>,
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

    pub(super) fn of_input(input: &ClusterInput<'a>) -> Points<'a> {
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
