//! Trajectory PCA (thesis 2.3): each vertex's trajectory is a vector of
//! `3F` values; the basis is the leading eigenvectors of the sample
//! autocorrelation, found from the smaller of the `3F x 3F` and `V x V`
//! Gram matrices.

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use rayon::prelude::*;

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
    /// For a PCA solved in a subspace ([`Pca::fit_in_subspace`]): each
    /// basis vector's coordinates on the subspace's orthonormal columns
    /// (`r` values: `basis[k] = frame * frame_coords[k]`), so that a
    /// trajectory's coefficient can be had from its `r` coordinates instead
    /// of its `3F` values. Empty for a PCA solved otherwise.
    pub frame_coords: Vec<Vec<f64>>,
}

impl Pca {
    /// PCA of `rows` (each a trajectory of `dim` values, given as a flat
    /// row-major matrix), keeping at most `max_basis` vectors.
    pub fn fit(rows: &[f64], dim: usize, max_basis: usize) -> Pca {
        Pca::fit_leading(rows, dim, max_basis, 0.0, 0)
    }

    /// [`Pca::fit`] computing only the leading components when that is
    /// cheaper (see `leading_eigen`): enough that the energy of the ones
    /// left out is at most `tail`, and at least `min_basis`. When that takes
    /// more than an eighth of the Gram matrix's order in Lanczos steps, or
    /// with `tail <= 0`, it computes all, as [`Pca::fit`].
    pub fn fit_leading(
        rows: &[f64],
        dim: usize,
        max_basis: usize,
        tail: f64,
        min_basis: usize,
    ) -> Pca {
        let n = rows.len() / dim;
        let mean = column_mean(rows, dim);
        let s = DMatrix::<f64>::from_fn(n, dim, |i, j| rows[i * dim + j] - mean[j]);
        let keep = max_basis.min(dim).min(n);
        let solve = |g: DMatrix<f64>| {
            let give_up = g.nrows() / 8;
            leading_eigen_or_all(&g, tail, min_basis.min(keep), give_up)
        };
        let (basis, eigenvalues) = if dim <= n {
            let (vals, vecs) = solve(gram(&s));
            let keep = keep.min(vals.len());
            let basis: Vec<Vec<f64>> = (0..keep)
                .map(|k| vecs.column(k).iter().copied().collect())
                .collect();
            (basis, vals[..keep].to_vec())
        } else {
            let (vals, vecs) = solve(gram(&s.transpose()));
            let mut basis = Vec::with_capacity(keep);
            let mut kept = Vec::with_capacity(keep);
            for k in 0..keep.min(vals.len()) {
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
            frame_coords: Vec::new(),
        };
        pca.fix_signs();
        pca
    }

    /// PCA of a subset of trajectories whose exact mean is `mean` ([`row_mean`])
    /// and whose coordinates on the orthonormal columns of `frame` (`dim x
    /// r`) are `coords` (row-major, `r` each): the eigen problem is solved in
    /// that `r`-dimensional subspace (or on the rows' own Gram matrix when
    /// there are fewer rows than `r`), so a cluster's PCA costs `O(r^3)`
    /// instead of `O(dim^3)`, and the trajectories themselves are not read
    /// (nor copied). The basis is exact within the subspace.
    ///
    /// With `tail > 0`, only the leading components are computed (see
    /// `leading_eigen`): enough that the energy of the ones left out is at
    /// most `tail`, and at least `min_basis`; `tail <= 0` computes all.
    ///
    /// The Gram matrix (one triangle) and the basis' product with `frame`
    /// are `crate::matmul`'s (faer's with the `faer` feature): the model
    /// of every clustering the rate search judges fits each of its
    /// clusters here.
    pub fn fit_in_subspace(
        mean: Vec<f64>,
        coords: &[f64],
        frame: &DMatrix<f64>,
        max_basis: usize,
        tail: f64,
        min_basis: usize,
    ) -> Pca {
        let r = frame.ncols();
        let n = coords.len().checked_div(r).unwrap_or(0);
        let ybar = column_mean(coords, r);
        let y = DMatrix::<f64>::from_fn(n, r, |i, j| coords[i * r + j] - ybar[j]);
        let keep = max_basis.min(r).min(n);
        let mut weights: Vec<nalgebra::DVector<f64>> = Vec::with_capacity(keep);
        let mut eigenvalues = Vec::with_capacity(keep);
        if keep == 0 {
            // An empty subspace (nothing moves): no basis, and no eigen
            // problem (nalgebra refuses empty matrices).
        } else if r <= n {
            let g = crate::matmul::gram_of_columns(y.as_slice(), n, r);
            let (vals, vecs) = leading_eigen(&g, tail, min_basis);
            for (k, &val) in vals.iter().enumerate().take(keep) {
                weights.push(vecs.column(k).into_owned());
                eigenvalues.push(val);
            }
        } else {
            let g = crate::matmul::gram_of_rows(y.as_slice(), n, r);
            let yt = y.transpose();
            let (vals, vecs) = leading_eigen(&g, tail, min_basis);
            for k in 0..keep.min(vals.len()) {
                if vals[k] <= 1e-12 * vals[0].max(1e-300) {
                    break;
                }
                let w = times_vector(&yt, &vecs.column(k).into_owned());
                let norm = norm(&w);
                weights.push(w / norm);
                eigenvalues.push(vals[k]);
            }
        }
        let basis = if weights.is_empty() {
            Vec::new()
        } else {
            let w = DMatrix::from_columns(&weights);
            let b =
                crate::matmul::product(frame.as_slice(), frame.nrows(), r, w.as_slice(), w.ncols());
            (0..b.ncols())
                .map(|k| b.column(k).iter().copied().collect())
                .collect()
        };
        let frame_coords = weights
            .iter()
            .map(|w| w.iter().copied().collect())
            .collect();
        let mut pca = Pca {
            mean,
            basis,
            eigenvalues,
            frame_coords,
        };
        pca.fix_signs();
        pca
    }

    /// Makes each basis vector's largest-magnitude entry positive, so that the
    /// result does not depend on the eigen solver's sign choice (its
    /// `frame_coords`, if any, flip with it).
    fn fix_signs(&mut self) {
        for (k, b) in self.basis.iter_mut().enumerate() {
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
                for x in self.frame_coords.get_mut(k).into_iter().flatten() {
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
/// Columns of [`gram`]'s strips: each strip is one product of `GRAM_STRIP`
/// rows of `a^T` with the columns of `a` from the strip's first on.
const GRAM_STRIP: usize = 64;

/// `a^T a`, the Gram matrix of the columns of `a`: one triangle computed
/// (strips of [`GRAM_STRIP`] rows, each one matrix product with the
/// columns from its diagonal on), the other mirrored, which is about half
/// the work of the whole product. Every entry is the same sum over the
/// rows of `a`, in the same order, as the whole product computes it (the
/// product's blocking is over its output, not over that sum), so the
/// result is the same as `a.transpose() * a`.
fn gram(a: &DMatrix<f64>) -> DMatrix<f64> {
    let n = a.ncols();
    // nalgebra hands a product to its blocked kernel when every side is
    // longer than 5 (below, it sums in another order): a strip is never
    // narrower than that, and a matrix of 5 rows or fewer is one product.
    const NARROWEST: usize = 6;
    if n <= GRAM_STRIP || a.nrows() < NARROWEST {
        return a.transpose() * a;
    }
    let at = a.transpose();
    let mut strips: Vec<(usize, usize)> = Vec::new();
    let mut i0 = 0;
    while i0 < n {
        let w = if n - i0 < GRAM_STRIP + NARROWEST {
            n - i0
        } else {
            GRAM_STRIP
        };
        strips.push((i0, w));
        i0 += w;
    }
    // The strips are independent products (each entry is summed over the
    // rows of `a` in the kernel's order, whatever strip or thread computes
    // it), so they run in parallel: chicken's global Gram matrix (3,030 x
    // 1,200) was a serial tenth of its encode. Each strip is its own
    // `w x (n - i0)` matrix (half of `g` in all), copied into place.
    let parts: Vec<DMatrix<f64>> = strips
        .par_iter()
        .map(|&(i0, w)| at.rows(i0, w) * a.columns(i0, n - i0))
        .collect();
    let mut g = DMatrix::<f64>::zeros(n, n);
    for (&(i0, w), part) in strips.iter().zip(&parts) {
        g.view_mut((i0, i0), (w, n - i0)).copy_from(part);
    }
    for j in 0..n {
        for i in j + 1..n {
            g[(i, j)] = g[(j, i)];
        }
    }
    g
}

/// `g * v`, the same bits as nalgebra's product (its
/// `gemv`: each entry the products of a row with `v` added one column after
/// the other, from the first), by [`crate::kernels::times_vector`]: on
/// plain slices, vectorised over the rows (AVX2 where the CPU has it),
/// and split between threads for the global PCA's large order. The
/// Lanczos steps of the cluster PCAs spent a tenth of chicken's encode in
/// nalgebra's strided loop.
fn times_vector(g: &DMatrix<f64>, v: &DVector<f64>) -> DVector<f64> {
    let mut out = vec![0.0f64; g.nrows()];
    crate::kernels::times_vector(g.as_slice(), g.nrows(), g.ncols(), v.as_slice(), &mut out);
    DVector::from_vec(out)
}

/// `v . w`, nalgebra's bits ([`crate::kernels::dot`]).
fn dot(v: &DVector<f64>, w: &DVector<f64>) -> f64 {
    crate::kernels::dot(v.as_slice(), w.as_slice())
}

/// `|v|`, nalgebra's `norm` bits (the square root of [`dot`]).
fn norm(v: &DVector<f64>) -> f64 {
    dot(v, v).sqrt()
}

fn column_mean(rows: &[f64], dim: usize) -> Vec<f64> {
    row_mean(rows.chunks_exact(dim.max(1)), dim)
}

/// Mean of rows of `dim` values each, summed in the order given (the same
/// sums as over those rows copied one after the other into one slice).
pub fn row_mean<'a>(rows: impl Iterator<Item = &'a [f64]>, dim: usize) -> Vec<f64> {
    let mut mean = vec![0.0; dim];
    let mut n = 0usize;
    for r in rows {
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

/// The leading eigenpairs of the symmetric positive semi-definite `g`, by
/// decreasing eigenvalue: enough of them that the eigenvalues left out sum
/// to at most `tail` (the trace tells without computing them), and at least
/// `min_count` (both capped by `g`'s order). With `tail <= 0`, or a small
/// matrix, every pair from the dense solver.
///
/// Lanczos with full reorthogonalisation (twice) from a fixed start vector,
/// so the result is deterministic; Ritz pairs are accepted once their
/// residual norms are below `1e-10` times the largest eigenvalue. The work
/// is `O(n^2 j)` for `j` Lanczos steps (a few times the count returned)
/// instead of the dense solver's `O(n^3)`.
fn leading_eigen(g: &DMatrix<f64>, tail: f64, min_count: usize) -> (Vec<f64>, DMatrix<f64>) {
    leading_eigen_or_all(g, tail, min_count, usize::MAX)
}

/// [`leading_eigen`], giving up after `give_up` Lanczos steps for the dense
/// solver's every pair (when the count needed is a large part of the order,
/// the dense solver is the cheaper).
fn leading_eigen_or_all(
    g: &DMatrix<f64>,
    tail: f64,
    min_count: usize,
    give_up: usize,
) -> (Vec<f64>, DMatrix<f64>) {
    let n = g.nrows();
    if tail <= 0.0 || n <= 48 {
        return sorted_eigen(g.clone());
    }
    const TOL: f64 = 1e-10;
    let trace = g.trace().max(0.0);
    let min_count = min_count.min(n);
    // A fixed pseudo-random start vector (splitmix64).
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut random = move || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let mut q: Vec<DVector<f64>> = Vec::new();
    // `g q_j` for every Lanczos vector, as the step computed it (before
    // its orthogonalisation): `n x steps`, column-major.
    let mut gq: Vec<f64> = Vec::new();
    let mut alpha: Vec<f64> = Vec::new();
    let mut beta: Vec<f64> = Vec::new();
    let orthogonalise = |w: &mut DVector<f64>, q: &[DVector<f64>]| {
        for _ in 0..2 {
            for qi in q {
                let d = dot(qi, w);
                // nalgebra's `w.axpy(-d, qi, 1.0)` (`-d * qi + w`, entry by
                // entry; addition commutes, so the same bits), vectorised.
                crate::kernels::axpy(-d, qi.as_slice(), w.as_mut_slice());
            }
        }
    };
    let mut v = DVector::from_fn(n, |_, _| random());
    v /= norm(&v);
    let mut next_check = (min_count + 8).max(16);
    loop {
        let j = q.len();
        let mut w = times_vector(g, &v);
        gq.extend_from_slice(w.as_slice());
        let a = dot(&v, &w);
        q.push(v);
        alpha.push(a);
        orthogonalise(&mut w, &q);
        let b = norm(&w);
        let steps = j + 1;
        if steps > give_up {
            return sorted_eigen(g.clone());
        }
        let exhausted = steps == n;
        let invariant = b <= 1e-13 * trace.max(1e-300);
        if exhausted || steps >= next_check || invariant {
            // Rayleigh-Ritz on the tridiagonal matrix of the steps so far.
            let mut t = DMatrix::<f64>::zeros(steps, steps);
            for i in 0..steps {
                t[(i, i)] = alpha[i];
                if i + 1 < steps {
                    t[(i, i + 1)] = beta[i];
                    t[(i + 1, i)] = beta[i];
                }
            }
            let (theta, s) = sorted_eigen(t);
            let mut count = min_count.min(steps);
            let mut kept: f64 = theta[..count].iter().sum();
            while count < steps && trace - kept > tail {
                kept += theta[count];
                count += 1;
            }
            let enough = trace - kept <= tail || exhausted;
            let scale = theta[0].max(1e-300);
            let converged =
                exhausted || (0..count).all(|i| (b * s[(steps - 1, i)]).abs() <= TOL * scale);
            if (enough && converged && count < steps) || exhausted {
                let basis = DMatrix::from_columns(&q);
                let vecs = basis * s.columns(0, count);
                // The residual estimate above holds in exact arithmetic; a
                // Ritz value can converge with a vector that does not (seen
                // on a component 2e-6 of the largest, right value, vector
                // in the noise: the rate control then trusted a truncation
                // error 8,000 times too small). Each vector must carry its
                // value's energy, or the dense solver answers.
                // `g * vecs` is `(g * basis) * s`, and the steps made
                // `g * basis` already (`gq`): one `n x steps x count`
                // product instead of `n x n x count`, the same in exact
                // arithmetic whatever `basis`'s loss of orthogonality (what
                // this check is for), a rounding apart in floating point
                // (the check's tolerance is a million times coarser).
                let gv =
                    crate::matmul::product(&gq, n, steps, &s.as_slice()[..steps * count], count);
                let honest = (0..count).all(|i| {
                    let energy = vecs.column(i).dot(&gv.column(i));
                    (energy - theta[i]).abs() <= RITZ_ENERGY_TOL * trace
                });
                if !honest {
                    return sorted_eigen(g.clone());
                }
                return (theta[..count].to_vec(), vecs);
            }
            next_check = steps + 8.max(steps / 4);
        }
        if invariant {
            // The Krylov space is invariant: go on from a new direction.
            let mut w = DVector::from_fn(n, |_, _| random());
            orthogonalise(&mut w, &q);
            let norm = norm(&w);
            if norm <= 1e-8 {
                // Cannot happen before `steps == n` in exact arithmetic.
                let (theta, s) = sorted_eigen(g.clone());
                return (theta, s);
            }
            beta.push(0.0);
            v = w / norm;
        } else {
            beta.push(b);
            v = w / b;
        }
    }
}

/// How far (relative to the trace) the energy a Lanczos vector carries may
/// be from its Ritz value: at 1e-10, a truncation KG error estimated from
/// the values is off by at most 1e-5 of the motion (0.001 %).
const RITZ_ENERGY_TOL: f64 = 1e-10;

/// Eigenvalues (at least 0, as a Gram matrix has them) and eigenvectors of
/// a symmetric matrix, by decreasing value.
fn sorted_eigen(g: DMatrix<f64>) -> (Vec<f64>, DMatrix<f64>) {
    let (vals, vecs) = eigen_pairs(g);
    (vals.into_iter().map(|l| l.max(0.0)).collect(), vecs)
}

/// Order from which the dense eigen problem goes to `faer` (with the
/// `faer` feature, on by default; a blocked
/// tridiagonalisation and divide and conquer: on chicken's 1,200 x 1,200
/// global Gram matrix several times faster than nalgebra's
/// `SymmetricEigen`); smaller ones stay with nalgebra, whose results the
/// tests and the small-matrix paths were written against.
#[cfg(feature = "faer")]
const FAER_FROM: usize = 192;

/// Eigenvectors (as the columns of a matrix) of a symmetric matrix, in any
/// order: nalgebra's solver below [`FAER_FROM`], faer's (sequential, so
/// the same for any thread count) from it, or nalgebra's if faer fails.
fn eigenvectors(g: &DMatrix<f64>) -> DMatrix<f64> {
    #[cfg(feature = "faer")]
    if g.nrows() >= FAER_FROM {
        let n = g.nrows();
        let a = faer::Mat::<f64>::from_fn(n, n, |i, j| g[(i, j)]);
        if let Ok(eig) = a.self_adjoint_eigen(faer::Side::Lower) {
            let u = eig.U();
            let vecs = DMatrix::from_fn(n, n, |i, j| u[(i, j)]);
            if vecs.iter().all(|x| x.is_finite()) {
                return vecs;
            }
        }
    }
    SymmetricEigen::new(g.clone()).eigenvectors
}

/// Columns of `vecs` per product in [`rayleigh_quotients`].
const QUOTIENT_COLUMNS: usize = 128;

/// `v^T g v` for every column `v` of `vecs`: from the product `g * vecs`,
/// taken [`QUOTIENT_COLUMNS`] columns at a time in parallel when there are
/// many (chicken's 1,200 x 1,200 global problem: a serial product as large
/// as its Gram matrix). A column of a product does not depend on the other
/// columns multiplied with it (each entry is one sum over `g`'s row, in the
/// kernel's order), so the values are the whole product's bits. Blocks are
/// never narrower than nalgebra's blocked kernel takes (6 columns).
fn rayleigh_quotients(g: &DMatrix<f64>, vecs: &DMatrix<f64>) -> Vec<f64> {
    let m = vecs.ncols();
    let quotients = |c0: usize, w: usize| -> Vec<f64> {
        let v = vecs.columns(c0, w);
        let gv = g * v;
        (0..w).map(|i| v.column(i).dot(&gv.column(i))).collect()
    };
    if m < 2 * QUOTIENT_COLUMNS {
        return quotients(0, m);
    }
    let blocks: Vec<(usize, usize)> = (0..m)
        .step_by(QUOTIENT_COLUMNS)
        .map(|c0| (c0, QUOTIENT_COLUMNS.min(m - c0)))
        .collect();
    // A last block narrower than 6 columns goes with the one before.
    let mut blocks = blocks;
    if let [.., a, b] = blocks.as_mut_slice() {
        if b.1 < 6 {
            a.1 += b.1;
            b.1 = 0;
        }
    }
    blocks.retain(|b| b.1 > 0);
    blocks
        .par_iter()
        .flat_map_iter(|&(c0, w)| quotients(c0, w))
        .collect()
}

/// Eigenvalues and eigenvectors of a symmetric matrix, by decreasing value.
fn eigen_pairs(g: DMatrix<f64>) -> (Vec<f64>, DMatrix<f64>) {
    let eigenvectors = eigenvectors(&g);
    // nalgebra's SymmetricEigen can pair an eigenvalue with another one's
    // vector (nalgebra issue 1109; seen here on two components of 8.2e8
    // and 7.2e8 beside one of 4e14). The vectors are right: each one's
    // value is its own Rayleigh quotient, one matrix product.
    let values = rayleigh_quotients(&g, &eigenvectors);
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[b].total_cmp(&values[a]).then(a.cmp(&b)));
    let vals = order.iter().map(|&i| values[i]).collect();
    let vecs = DMatrix::from_fn(eigenvectors.nrows(), order.len(), |r, c| {
        eigenvectors[(r, order[c])]
    });
    (vals, vecs)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The one-triangle Gram matrix is the whole product's, entry for
    /// entry (the PCAs, and so the files, do not change with it), and
    /// symmetric; on one strip, on strips that end exactly and on a short
    /// last strip, with fewer and more rows than columns.
    #[test]
    fn gram_is_the_whole_product() {
        for (rows, cols) in [
            (7, 5),
            (300, 64),
            (90, 128),
            (301, 129),
            (40, 200),
            (513, 469),
        ] {
            let a = DMatrix::<f64>::from_fn(rows, cols, |i, j| {
                ((i * 131 + j * 71) as f64 * 0.7345).sin() * (1.0 + j as f64).sqrt()
            });
            let g = gram(&a);
            let whole = a.transpose() * &a;
            assert_eq!(g.shape(), (cols, cols));
            for i in 0..cols {
                for j in 0..cols {
                    assert_eq!(
                        g[(i, j)].to_bits(),
                        whole[(i, j)].to_bits(),
                        "({i}, {j}) of {rows} x {cols}"
                    );
                    assert_eq!(g[(i, j)].to_bits(), g[(j, i)].to_bits());
                }
            }
        }
    }

    /// The Lanczos step's product is nalgebra's `g * v`, bit for bit, at
    /// orders around its four-column passes.
    #[test]
    fn times_vector_is_nalgebras_product() {
        for n in [1usize, 2, 5, 7, 8, 49, 130, 469] {
            let g = DMatrix::<f64>::from_fn(n, n, |i, j| {
                ((i * 131 + j * 71) as f64 * 0.7345).sin() * (1.0 + (i + j) as f64).sqrt()
            });
            let v = DVector::<f64>::from_fn(n, |i, _| (i as f64 * 1.37).cos() * 1e3);
            let ours = times_vector(&g, &v);
            let theirs = &g * &v;
            for i in 0..n {
                assert_eq!(ours[i].to_bits(), theirs[i].to_bits(), "{i} of {n}");
            }
        }
    }

    /// The Rayleigh quotients taken in parallel blocks of columns are the
    /// whole product's, bit for bit (with a last block too narrow to stand
    /// alone, and one that does).
    #[test]
    fn rayleigh_quotients_are_the_whole_products() {
        for (n, m) in [
            (300usize, 300usize),
            (260, 2 * QUOTIENT_COLUMNS + 3),
            (40, 2 * QUOTIENT_COLUMNS + 9),
            (20, 7),
        ] {
            let g = DMatrix::<f64>::from_fn(n, n, |i, j| {
                ((i.min(j) * 37 + i.max(j) * 113) as f64 * 0.4123).sin()
            });
            let vecs =
                DMatrix::<f64>::from_fn(n, m, |i, j| ((i * 17 + j * 29) as f64 * 0.917).cos());
            let gv = &g * &vecs;
            let whole: Vec<f64> = (0..m).map(|i| vecs.column(i).dot(&gv.column(i))).collect();
            let ours = rayleigh_quotients(&g, &vecs);
            assert_eq!(ours.len(), m);
            for i in 0..m {
                assert_eq!(ours[i].to_bits(), whole[i].to_bits(), "{i} of {n} x {m}");
            }
        }
    }

    /// Finding of the `roundtrip` fuzz target: an animation in which every
    /// vertex has the same trajectory (here: all at one point, which f32
    /// rounding also produces from a tiny mesh far from the origin) has an
    /// empty global subspace; with two clusters (one per component) their
    /// PCAs were solved on a 0 x 0 matrix, and nalgebra panicked. (Since
    /// format 3 the encoder welds such vertices into one, so that only the
    /// direct call below still reaches the empty subspace.)
    #[test]
    fn still_animation_with_two_clusters_encodes() {
        use crate::{encode, ClusterCount, Options};
        let anim = crate::Animation {
            vertex_count: 6,
            frame_count: 5,
            positions: vec![1.0; 6 * 5 * 3],
            triangles: vec![[0, 1, 2], [3, 4, 5]],
            ..Default::default()
        };
        let opts = Options {
            clusters: ClusterCount::Fixed(2),
            method: crate::cluster::Method::EdgeCollapse,
            refine_rounds: 0,
            ..Options::default()
        };
        let e = encode(&anim, &opts).expect("encodes");
        assert_eq!(e.mesh.welded, 1);
        assert_eq!(e.basis_sizes.len(), 1);
        let empty = DMatrix::<f64>::zeros(15, 0);
        let p = Pca::fit_in_subspace(vec![0.0; 15], &[], &empty, 8, 0.0, 0);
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
            let b = Pca::fit_in_subspace(column_mean(&sub, dim), &coords, &frame, dim, 0.0, 0);
            for (x, y) in a.eigenvalues.iter().zip(&b.eigenvalues).take(3) {
                assert!((x - y).abs() <= 1e-6 * a.eigenvalues[0], "{x} vs {y}");
            }
            for (x, y) in a.mean.iter().zip(&b.mean) {
                assert!((x - y).abs() < 1e-9);
            }
        }
    }

    /// The Lanczos solver finds the leading pairs of the dense solver, as
    /// many as the tail energy asks for (and at least `min_count`).
    #[test]
    fn leading_eigen_matches_the_dense_solver() {
        // G = Q diag(0.85^k) Q^T with a pseudo-random orthogonal Q.
        let n = 120usize;
        let a = DMatrix::<f64>::from_fn(n, n, |i, j| ((i * 131 + j * 71) as f64 * 0.7345).sin());
        let q = a.qr().q();
        let d = DMatrix::<f64>::from_fn(
            n,
            n,
            |i, j| if i == j { 0.85f64.powi(i as i32) } else { 0.0 },
        );
        let g = &q * d * q.transpose();
        let (dense_vals, dense_vecs) = sorted_eigen(g.clone());
        let trace = g.trace();
        for (tail, min_count) in [
            (1e-3 * trace, 0usize),
            (1e-6 * trace, 0),
            (1e-3 * trace, 40),
        ] {
            let (vals, vecs) = leading_eigen(&g, tail, min_count);
            let left: f64 = trace - vals.iter().sum::<f64>();
            assert!(left <= tail * (1.0 + 1e-9), "left {left} > tail {tail}");
            assert!(vals.len() >= min_count && vals.len() < n);
            for (k, v) in vals.iter().enumerate() {
                assert!(
                    (v - dense_vals[k]).abs() <= 1e-8 * dense_vals[0],
                    "{k}: {v}"
                );
                let dot = vecs.column(k).dot(&dense_vecs.column(k)).abs();
                assert!(dot > 1.0 - 1e-6, "{k}: |cos| {dot}");
            }
        }
        // No tail: every pair, as the dense solver gives them.
        assert_eq!(leading_eigen(&g, 0.0, 0).0.len(), n);
    }

    /// nalgebra issue 1109: this matrix's dense decomposition pairs two
    /// eigenvalues with each other's vectors; the values sorted_eigen gives
    /// are each vector's own.
    #[test]
    fn dense_pairs_are_each_vectors_own() {
        #[rustfmt::skip]
        let m = DMatrix::<f64>::from_row_slice(4, 4, &[
            -19884.07, -10.07188, 11.277279, -188560.63,
            -10.07188, 12.518197, 1.3770627, -102.97504,
            11.277279, 1.3770627, 14.587362, 113.26099,
            -188560.63, -102.97504, 113.26099, -1788112.3,
        ]);
        let raw = SymmetricEigen::new(m.clone());
        let paired_wrong = (0..4).any(|k| {
            let v = raw.eigenvectors.column(k);
            (&m * v - v * raw.eigenvalues[k]).norm() > 1e-6 * m.norm()
        });
        // (If a later nalgebra fixes it, this test still checks ours.)
        eprintln!("nalgebra pairs a value with another's vector: {paired_wrong}");
        let (vals, vecs) = eigen_pairs(m.clone());
        for (k, &val) in vals.iter().enumerate() {
            let v = vecs.column(k);
            let r = (&m * v - v * val).norm();
            assert!(r <= 1e-9 * m.norm(), "pair {k}: residual {r}");
        }
        assert!(vals.windows(2).all(|w| w[0] >= w[1]), "{vals:?}");
    }

    /// Every pair the Lanczos solver returns carries its value's energy,
    /// even for components a millionth of the largest beside a noise floor
    /// (the property test of issue 12 found a Ritz value right to 1e-6 with
    /// a vector in the noise, on an animation with eigenvalues like these).
    #[test]
    fn lanczos_vectors_carry_their_values() {
        let n = 81usize;
        let a = DMatrix::<f64>::from_fn(n, n, |i, j| ((i * 37 + j * 113) as f64 * 0.4123).sin());
        let q = a.qr().q();
        let mut lambda = vec![3.6e14, 2.77e14, 1.8e14, 1.52e14, 2.5e12, 7.67e8, 6.8e8];
        lambda.extend((0..n - lambda.len()).map(|k| 1.2 * 0.99f64.powi(k as i32)));
        for scale in [1.0, 1e-6, 1e6] {
            let d =
                DMatrix::<f64>::from_fn(n, n, |i, j| if i == j { scale * lambda[i] } else { 0.0 });
            let g = &q * d * q.transpose();
            let trace = g.trace();
            for tail in [1e3, 1e5, 1e8, 1e10].map(|t| t * scale) {
                for give_up in [n / 8, usize::MAX] {
                    let (vals, vecs) = leading_eigen_or_all(&g, tail, 0, give_up);
                    assert!(trace - vals.iter().sum::<f64>() <= tail * (1.0 + 1e-6));
                    for (k, &val) in vals.iter().enumerate() {
                        let v = vecs.column(k);
                        let energy = v.dot(&(&g * v));
                        assert!(
                            (energy - val).abs() <= 1e-9 * trace,
                            "scale {scale} tail {tail}: pair {k} value {val:e} carries {energy:e}"
                        );
                    }
                }
            }
        }
    }

    /// The same on trajectories: a static spread, one strong motion and
    /// motions of 1e-3 to 1e-12 of it, rounded to whole grid units (the
    /// property test's near-degenerate basis): the kept vectors leave the
    /// residual their values say.
    #[test]
    fn leading_components_of_a_near_degenerate_animation() {
        for (nx, ny, frames, size) in [
            (12usize, 11usize, 27usize, 1e6),
            (11, 12, 27, 1e6),
            (9, 7, 20, 3e5),
            (12, 11, 30, 1e5),
        ] {
            let dim = 3 * frames;
            let mut rows = Vec::new();
            for j in 0..ny {
                for i in 0..nx {
                    for f in 0..frames {
                        let t = f as f64 * 0.3;
                        let mut p = [
                            i as f64 / nx as f64,
                            0.1 * ((i * 7 + j * 3) % 5) as f64 / 5.0 + 0.5 * (t + i as f64).sin(),
                            j as f64 / ny as f64,
                        ];
                        for k in 0..4 {
                            p[(k % 3 + 1) % 3] += 10f64.powi(-3 - 3 * k as i32)
                                * ((k + 2) as f64 * t + j as f64).cos();
                        }
                        rows.extend(p.map(|x| (x * size).round()));
                    }
                }
            }
            let n = nx * ny;
            let mean = column_mean(&rows, dim);
            let total: f64 = rows
                .chunks_exact(dim)
                .map(|r| {
                    r.iter()
                        .zip(&mean)
                        .map(|(x, m)| (x - m).powi(2))
                        .sum::<f64>()
                })
                .sum();
            for tail in [1e2, 1e4, 1e6, 1e8] {
                let pca = Pca::fit_leading(&rows, dim, dim, tail, 0);
                let mut res: Vec<f64> = rows
                    .chunks_exact(dim)
                    .flat_map(|r| r.iter().zip(&mean).map(|(x, m)| x - m).collect::<Vec<_>>())
                    .collect();
                for (k, b) in pca.basis.iter().enumerate() {
                    for r in res.chunks_exact_mut(dim) {
                        let c: f64 = r.iter().zip(b).map(|(x, d)| x * d).sum();
                        for (x, d) in r.iter_mut().zip(b) {
                            *x -= c * d;
                        }
                    }
                    let left: f64 = res.iter().map(|x| x * x).sum();
                    let said = pca.residual_energy(k + 1, total);
                    assert!(
                        (left - said).abs() <= 1e-9 * total,
                        "{nx} x {ny} x {frames}, tail {tail:e}: {} vectors leave {left:e}, their values say {said:e} (of {n} rows)",
                        k + 1
                    );
                }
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
