//! Trajectory PCA (thesis 2.3): each vertex's trajectory is a vector of
//! `3F` values; the basis is the leading eigenvectors of the sample
//! autocorrelation, found from the smaller of the `3F x 3F` and `V x V`
//! Gram matrices.

use nalgebra::{DMatrix, SymmetricEigen};

/// The PCA of a set of trajectories.
#[derive(Debug, Clone)]
pub struct Pca {
    /// The mean trajectory (`3F` values).
    pub mean: Vec<f64>,
    /// Basis vectors, `basis[k]` of `3F` values, orthonormal, by decreasing
    /// eigenvalue.
    pub basis: Vec<Vec<f64>>,
    /// `eigenvalues[k]` = sum over the trajectories of their squared
    /// coefficient on `basis[k]`.
    pub eigenvalues: Vec<f64>,
}

impl Pca {
    /// PCA of `rows` (each a trajectory of `dim` values, given as a flat
    /// row-major matrix), keeping at most `max_basis` vectors.
    pub fn fit(rows: &[f64], dim: usize, max_basis: usize) -> Pca {
        let n = rows.len() / dim;
        let mean = column_mean(rows, dim);
        let s = DMatrix::<f64>::from_fn(n, dim, |i, j| rows[i * dim + j] - mean[j]);
        let keep = max_basis.min(dim).min(n);
        let (basis, eigenvalues) = if dim <= n {
            let g = s.transpose() * &s;
            let (vals, vecs) = sorted_eigen(g);
            let basis: Vec<Vec<f64>> = (0..keep)
                .map(|k| vecs.column(k).iter().copied().collect())
                .collect();
            (basis, vals[..keep].to_vec())
        } else {
            let g = &s * s.transpose();
            let (vals, vecs) = sorted_eigen(g);
            let mut basis = Vec::with_capacity(keep);
            let mut kept = Vec::with_capacity(keep);
            for k in 0..keep {
                if vals[k] <= 1e-12 * vals[0].max(1e-300) {
                    break;
                }
                let d = s.transpose() * vecs.column(k);
                let norm = d.norm();
                basis.push(d.iter().map(|x| x / norm).collect());
                kept.push(vals[k]);
            }
            (basis, kept)
        };
        let mut pca = Pca {
            mean,
            basis,
            eigenvalues,
        };
        pca.fix_signs();
        pca
    }

    /// PCA of a subset of trajectories (`rows`, `dim` values each) whose
    /// coordinates on the orthonormal columns of `frame` (`dim x r`) are
    /// `coords` (row-major, `r` each): the eigen problem is solved in that
    /// `r`-dimensional subspace (or on the rows' own Gram matrix when there
    /// are fewer rows than `r`), so a cluster's PCA costs `O(r^3)` instead of
    /// `O(dim^3)`. The mean is the rows' exact mean; the basis is exact
    /// within the subspace.
    pub fn fit_in_subspace(
        rows: &[f64],
        dim: usize,
        coords: &[f64],
        frame: &DMatrix<f64>,
        max_basis: usize,
    ) -> Pca {
        let r = frame.ncols();
        let n = rows.len() / dim;
        let mean = column_mean(rows, dim);
        let ybar = column_mean(coords, r);
        let y = DMatrix::<f64>::from_fn(n, r, |i, j| coords[i * r + j] - ybar[j]);
        let keep = max_basis.min(r).min(n);
        let mut weights: Vec<nalgebra::DVector<f64>> = Vec::with_capacity(keep);
        let mut eigenvalues = Vec::with_capacity(keep);
        if keep == 0 {
            // An empty subspace (nothing moves): no basis, and no eigen
            // problem (nalgebra refuses empty matrices).
        } else if r <= n {
            let (vals, vecs) = sorted_eigen(y.transpose() * &y);
            for (k, &val) in vals.iter().enumerate().take(keep) {
                weights.push(vecs.column(k).into_owned());
                eigenvalues.push(val);
            }
        } else {
            let (vals, vecs) = sorted_eigen(&y * y.transpose());
            for k in 0..keep {
                if vals[k] <= 1e-12 * vals[0].max(1e-300) {
                    break;
                }
                let w = y.transpose() * vecs.column(k);
                let norm = w.norm();
                weights.push(w / norm);
                eigenvalues.push(vals[k]);
            }
        }
        let basis = if weights.is_empty() {
            Vec::new()
        } else {
            let w = DMatrix::from_columns(&weights);
            let b = frame * w;
            (0..b.ncols())
                .map(|k| b.column(k).iter().copied().collect())
                .collect()
        };
        let mut pca = Pca {
            mean,
            basis,
            eigenvalues,
        };
        pca.fix_signs();
        pca
    }

    /// Makes each basis vector's largest-magnitude entry positive, so that the
    /// result does not depend on the eigen solver's sign choice.
    fn fix_signs(&mut self) {
        for b in &mut self.basis {
            let (mut best, mut at) = (0.0f64, 0);
            for (i, x) in b.iter().enumerate() {
                if x.abs() > best {
                    best = x.abs();
                    at = i;
                }
            }
            if b.get(at).is_some_and(|x| *x < 0.0) {
                for x in b.iter_mut() {
                    *x = -*x;
                }
            }
        }
    }

    /// Squared residual norm of the trajectories when the first `n` basis
    /// vectors are kept: the sum of the other eigenvalues.
    pub fn residual_energy(&self, n: usize, total_energy: f64) -> f64 {
        (total_energy - self.eigenvalues.iter().take(n).sum::<f64>()).max(0.0)
    }
}

/// Mean of the rows of a row-major matrix with `dim` columns.
fn column_mean(rows: &[f64], dim: usize) -> Vec<f64> {
    let mut mean = vec![0.0; dim];
    let mut n = 0usize;
    for r in rows.chunks_exact(dim.max(1)) {
        for (m, x) in mean.iter_mut().zip(r) {
            *m += x;
        }
        n += 1;
    }
    for m in &mut mean {
        *m /= n.max(1) as f64;
    }
    mean
}

fn sorted_eigen(g: DMatrix<f64>) -> (Vec<f64>, DMatrix<f64>) {
    let eig = SymmetricEigen::new(g);
    let mut order: Vec<usize> = (0..eig.eigenvalues.len()).collect();
    order.sort_by(|&a, &b| {
        eig.eigenvalues[b]
            .total_cmp(&eig.eigenvalues[a])
            .then(a.cmp(&b))
    });
    let vals = order.iter().map(|&i| eig.eigenvalues[i].max(0.0)).collect();
    let vecs = DMatrix::from_fn(eig.eigenvectors.nrows(), order.len(), |r, c| {
        eig.eigenvectors[(r, order[c])]
    });
    (vals, vecs)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Finding of the `roundtrip` fuzz target: an animation in which every
    /// vertex has the same trajectory (here: all at one point, which f32
    /// rounding also produces from a tiny mesh far from the origin) has an
    /// empty global subspace; with two clusters (one per component) their
    /// PCAs were solved on a 0 x 0 matrix, and nalgebra panicked.
    #[test]
    fn still_animation_with_two_clusters_encodes() {
        use crate::codec::{encode, ClusterCount, Options};
        let anim = crate::Animation {
            vertex_count: 6,
            frame_count: 5,
            positions: vec![1.0; 6 * 5 * 3],
            triangles: vec![[0, 1, 2], [3, 4, 5]],
        };
        let opts = Options {
            clusters: ClusterCount::Fixed(2),
            method: crate::cluster::Method::EdgeCollapse,
            refine_rounds: 0,
            ..Options::default()
        };
        let e = encode(&anim, &opts).expect("encodes");
        assert_eq!(e.basis_sizes.len(), 2);
        let empty = DMatrix::<f64>::zeros(15, 0);
        let p = Pca::fit_in_subspace(&[0.0; 30], 15, &[], &empty, 8);
        assert!(p.basis.is_empty() && p.eigenvalues.is_empty());
    }

    #[test]
    fn subspace_fit_matches_the_full_fit() {
        let (n, dim) = (40usize, 12usize);
        let rows: Vec<f64> = (0..n)
            .flat_map(|i| {
                (0..dim)
                    .map(move |j| ((i * 7 + j * 3) % 11) as f64 + (i as f64 * 0.3 + j as f64).sin())
            })
            .collect();
        let full = Pca::fit(&rows, dim, dim);
        let frame = DMatrix::from_fn(dim, dim, |j, k| full.basis[k][j]);
        for subset in [0..n, 0..5, 10..30] {
            let sub: Vec<f64> = rows[subset.start * dim..subset.end * dim].to_vec();
            let coords: Vec<f64> = sub
                .chunks_exact(dim)
                .flat_map(|t| {
                    full.basis
                        .iter()
                        .map(|b| {
                            t.iter()
                                .zip(&full.mean)
                                .zip(b)
                                .map(|((x, m), d)| (x - m) * d)
                                .sum::<f64>()
                        })
                        .collect::<Vec<_>>()
                })
                .collect();
            let a = Pca::fit(&sub, dim, dim);
            let b = Pca::fit_in_subspace(&sub, dim, &coords, &frame, dim);
            for (x, y) in a.eigenvalues.iter().zip(&b.eigenvalues).take(3) {
                assert!((x - y).abs() <= 1e-6 * a.eigenvalues[0], "{x} vs {y}");
            }
            for (x, y) in a.mean.iter().zip(&b.mean) {
                assert!((x - y).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn recovers_a_rank_two_set_both_ways() {
        // 6 trajectories of dimension 4 (dim <= n) and 3 of dimension 8 (dim > n).
        for (n, dim) in [(6usize, 4usize), (3, 8)] {
            let rows: Vec<f64> = (0..n)
                .flat_map(|i| {
                    (0..dim).map(move |j| {
                        1.0 + (i as f64) * (j as f64).sin() + (i * i) as f64 * 0.1 * j as f64
                    })
                })
                .collect();
            let pca = Pca::fit(&rows, dim, 8);
            let total: f64 = pca.eigenvalues.iter().sum();
            assert!(pca.residual_energy(2, total) < 1e-9 * total);
            for a in &pca.basis {
                let norm: f64 = a.iter().map(|x| x * x).sum();
                assert!((norm - 1.0).abs() < 1e-9);
            }
            // Reconstruct with two vectors.
            for r in rows.chunks_exact(dim) {
                let mut rec = pca.mean.clone();
                for b in pca.basis.iter().take(2) {
                    let c: f64 = r
                        .iter()
                        .zip(&pca.mean)
                        .zip(b)
                        .map(|((x, m), d)| (x - m) * d)
                        .sum();
                    for (o, d) in rec.iter_mut().zip(b) {
                        *o += c * d;
                    }
                }
                for (a, b) in rec.iter().zip(r) {
                    assert!((a - b).abs() < 1e-6);
                }
            }
        }
    }
}
