//! The dense matrix products on the encoder's hot paths: each cluster's
//! Gram matrix and basis in the global subspace ([`crate::pca`]) and the
//! coefficients' projections of every candidate build
//! ([`crate::quantize`]). With the `faer` feature (on by default) they are
//! faer's products, sequential so that the result does not depend on the
//! thread count; without it nalgebra's. faer's kernels pack less than
//! nalgebra's (`matrixmultiply`) on these shapes: a few basis vectors
//! times thousands of trajectories, a product of a strip of a small
//! cluster's coordinates (BENCHMARKS.md, "One candidate build").

use nalgebra::DMatrix;

/// `a * b`, `a` being `m x k` and `b` `k x n`, both column-major slices.
pub(crate) fn product(a: &[f64], m: usize, k: usize, b: &[f64], n: usize) -> DMatrix<f64> {
    multiply(a, m, k, false, b, n)
}

/// `a^T * b`, `a` being `k x m` and `b` `k x n`, both column-major slices
/// (so a row-major `m x k` matrix is `a` as it lies in memory): the
/// refinement's products of each block of trajectories, or of their
/// coordinates, with the clusters' vectors ([`crate::refine`]).
pub(crate) fn product_tn(a: &[f64], k: usize, m: usize, b: &[f64], n: usize) -> DMatrix<f64> {
    multiply(a, k, m, true, b, n)
}

/// [`product_tn`] if `transpose` (`a` is `rows x cols` as stored, the
/// product `cols x n`), else [`product`] (the product `rows x n`).
fn multiply(
    a: &[f64],
    rows: usize,
    cols: usize,
    transpose: bool,
    b: &[f64],
    n: usize,
) -> DMatrix<f64> {
    let (m, k) = if transpose {
        (cols, rows)
    } else {
        (rows, cols)
    };
    assert_eq!(a.len(), m * k, "lhs is not {rows} x {cols}");
    assert_eq!(b.len(), k * n, "rhs is not {k} x {n}");
    let mut out = DMatrix::<f64>::zeros(m, n);
    #[cfg(feature = "faer")]
    {
        if m > 0 && n > 0 && k > 0 {
            let a = faer::MatRef::from_column_major_slice(a, rows, cols);
            let lhs = if transpose { a.transpose() } else { a };
            let rhs = faer::MatRef::from_column_major_slice(b, k, n);
            let dst = faer::MatMut::from_column_major_slice_mut(out.as_mut_slice(), m, n);
            faer::linalg::matmul::matmul(dst, faer::Accum::Replace, lhs, rhs, 1.0, faer::Par::Seq);
        }
    }
    #[cfg(not(feature = "faer"))]
    {
        let lhs = nalgebra::DMatrixView::<f64>::from_slice(a, rows, cols);
        let rhs = nalgebra::DMatrixView::<f64>::from_slice(b, k, n);
        if transpose {
            out.gemm_tr(1.0, &lhs, &rhs, 0.0);
        } else {
            out.gemm(1.0, &lhs, &rhs, 0.0);
        }
    }
    out
}

/// The Gram matrix `a^T a` of the columns of `a` (`rows x cols`,
/// column-major): one triangle computed, the other mirrored (exactly
/// symmetric).
pub(crate) fn gram_of_columns(a: &[f64], rows: usize, cols: usize) -> DMatrix<f64> {
    gram(a, rows, cols, false)
}

/// The Gram matrix `a a^T` of the rows of `a` (`rows x cols`,
/// column-major), as [`gram_of_columns`].
pub(crate) fn gram_of_rows(a: &[f64], rows: usize, cols: usize) -> DMatrix<f64> {
    gram(a, rows, cols, true)
}

/// [`gram_of_rows`] if `of_rows`, else [`gram_of_columns`].
fn gram(a: &[f64], rows: usize, cols: usize, of_rows: bool) -> DMatrix<f64> {
    assert_eq!(a.len(), rows * cols, "not {rows} x {cols}");
    let n = if of_rows { rows } else { cols };
    let mut g = DMatrix::<f64>::zeros(n, n);
    #[cfg(feature = "faer")]
    {
        use faer::linalg::matmul::triangular::{matmul, BlockStructure};
        if rows > 0 && cols > 0 {
            let a = faer::MatRef::from_column_major_slice(a, rows, cols);
            let (lhs, rhs) = if of_rows {
                (a, a.transpose())
            } else {
                (a.transpose(), a)
            };
            let dst = faer::MatMut::from_column_major_slice_mut(g.as_mut_slice(), n, n);
            matmul(
                dst,
                BlockStructure::TriangularLower,
                faer::Accum::Replace,
                lhs,
                BlockStructure::Rectangular,
                rhs,
                BlockStructure::Rectangular,
                1.0,
                faer::Par::Seq,
            );
        }
    }
    #[cfg(not(feature = "faer"))]
    {
        let a = nalgebra::DMatrixView::<f64>::from_slice(a, rows, cols);
        if of_rows {
            g.gemm(1.0, &a, &a.transpose(), 0.0);
        } else {
            g.gemm_tr(1.0, &a, &a, 0.0);
        }
    }
    for j in 0..n {
        for i in j + 1..n {
            g[(j, i)] = g[(i, j)];
        }
    }
    g
}

#[cfg(test)]
mod tests {
    use super::*;

    fn matrix(rows: usize, cols: usize, seed: usize) -> DMatrix<f64> {
        DMatrix::from_fn(rows, cols, |i, j| {
            ((i * 131 + j * 71 + seed * 17) as f64 * 0.7345).sin() * (1.0 + j as f64).sqrt()
        })
    }

    /// The products are nalgebra's to rounding, on empty, thin, square and
    /// wide shapes (those of a cluster's Gram matrices and projections).
    #[test]
    fn products_are_the_plain_ones() {
        for (m, k, n) in [
            (0, 3, 4),
            (3, 0, 4),
            (1, 1, 1),
            (7, 5, 3),
            (21, 1200, 787),
            (64, 30, 129),
            (200, 469, 5),
        ] {
            let (a, b) = (matrix(m, k, 1), matrix(k, n, 2));
            let p = product(a.as_slice(), m, k, b.as_slice(), n);
            let want = &a * &b;
            assert_eq!(p.shape(), (m, n));
            let scale = 1.0 + want.amax();
            assert!((p - want).amax() <= 1e-12 * scale * k.max(1) as f64);
            let at = a.transpose();
            let p = product_tn(at.as_slice(), k, m, b.as_slice(), n);
            assert_eq!(p.shape(), (m, n));
            assert!((p - &a * &b).amax() <= 1e-12 * scale * k.max(1) as f64);
        }
        for (rows, cols) in [(0, 3), (3, 0), (7, 5), (300, 64), (40, 200), (513, 469)] {
            let a = matrix(rows, cols, 3);
            let scale = 1.0 + a.amax() * a.amax() * rows.max(cols) as f64;
            let g = gram_of_columns(a.as_slice(), rows, cols);
            let want = a.transpose() * &a;
            assert_eq!(g.shape(), (cols, cols));
            assert!((&g - want).amax() <= 1e-13 * scale);
            assert_eq!(g, g.transpose());
            let g = gram_of_rows(a.as_slice(), rows, cols);
            let want = &a * a.transpose();
            assert_eq!(g.shape(), (rows, rows));
            assert!((&g - want).amax() <= 1e-13 * scale);
            assert_eq!(g, g.transpose());
        }
    }
}
