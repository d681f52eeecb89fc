//! The Lanczos steps' vector kernels, each the same IEEE operations in the
//! same order as the loop it replaces (so the same bits), compiled twice:
//! for the baseline target and, picked at run time, for AVX2 (four `f64`
//! lanes instead of SSE2's two; multiplies and adds stay separate
//! instructions, never fused, so the rounding is the same).
//!
//! - [`times_vector`]: `g * v` as nalgebra's `gemv` sums it (each entry
//!   the products of its row with `v`, added one column after the other).
//! - [`dot`]: nalgebra's `dot` (eight strided partial sums, combined in
//!   its order, then the tail).
//! - [`axpy`]: `y += a * x`, entry by entry.
//!
//! The cluster PCAs' Lanczos steps (a matrix-vector product with a Gram
//! matrix of order up to a few hundred, and a full reorthogonalisation)
//! were about a sixth of chicken's encode; the global PCA's (order 1,200)
//! ran on one thread before the encoder could do anything else.

use rayon::prelude::*;

/// Order from which [`times_vector`] splits its rows between threads:
/// chicken's global Gram matrix (1,200 x 1,200, 11.5 MB read per product)
/// is, its cluster Gram matrices (at most 469) are not (they run in
/// parallel with each other already).
const PARALLEL_FROM: usize = 768;

/// Rows of one thread's share in [`times_vector`].
const ROWS_PER_TASK: usize = 256;

/// `out = g * v`, `g` being `n x cols` column-major (`g.len() == n *
/// cols`, `v.len() == cols`, `out.len() == n`): each entry is
/// `((g[i,0] v[0] + g[i,1] v[1]) + g[i,2] v[2]) + ...`, the sum nalgebra's
/// matrix-vector product forms, whatever the rows are split into.
pub(crate) fn times_vector(g: &[f64], n: usize, cols: usize, v: &[f64], out: &mut [f64]) {
    assert_eq!(g.len(), n * cols, "matrix is not {n} x {cols}");
    assert_eq!(v.len(), cols, "vector is not {cols} long");
    assert_eq!(out.len(), n, "output is not {n} long");
    if n == 0 {
        return;
    }
    if cols == 0 {
        out.fill(0.0);
        return;
    }
    if n >= PARALLEL_FROM {
        out.par_chunks_mut(ROWS_PER_TASK)
            .enumerate()
            .for_each(|(t, part)| rows_times_vector(g, n, t * ROWS_PER_TASK, v, part));
    } else {
        rows_times_vector(g, n, 0, v, out);
    }
}

/// Rows `r0 .. r0 + out.len()` of [`times_vector`].
fn rows_times_vector(g: &[f64], n: usize, r0: usize, v: &[f64], out: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2 (checked just above).
        unsafe { rows_times_vector_avx2(g, n, r0, v, out) };
        return;
    }
    rows_times_vector_body(g, n, r0, v, out);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn rows_times_vector_avx2(g: &[f64], n: usize, r0: usize, v: &[f64], out: &mut [f64]) {
    rows_times_vector_body(g, n, r0, v, out);
}

#[inline(always)]
fn rows_times_vector_body(g: &[f64], n: usize, r0: usize, v: &[f64], out: &mut [f64]) {
    let m = out.len();
    let cols = v.len();
    let col = |j: usize| &g[j * n + r0..j * n + r0 + m];
    for (o, x) in out.iter_mut().zip(col(0)) {
        *o = x * v[0];
    }
    // Eight columns per pass over the output (it stays in registers and
    // the first level cache); each entry still adds them one after the
    // other.
    let mut j = 1;
    while j + 8 <= cols {
        let c: [&[f64]; 8] = std::array::from_fn(|k| col(j + k));
        let w: [f64; 8] = std::array::from_fn(|k| v[j + k]);
        for (i, o) in out.iter_mut().enumerate() {
            let mut t = *o;
            for k in 0..8 {
                t += c[k][i] * w[k];
            }
            *o = t;
        }
        j += 8;
    }
    while j < cols {
        let vj = v[j];
        for (o, x) in out.iter_mut().zip(col(j)) {
            *o += x * vj;
        }
        j += 1;
    }
}

/// `a . b` summed as nalgebra's `dot` sums it: eight partial sums of the
/// entries `8 i + k`, then `((((0 + (s0 + s4)) + (s1 + s5)) + (s2 + s6)) +
/// (s3 + s7))`, then the last `len % 8` products one after the other.
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "dot product of unequal lengths");
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2 (checked just above).
        return unsafe { dot_avx2(a, b) };
    }
    dot_body(a, b)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn dot_avx2(a: &[f64], b: &[f64]) -> f64 {
    dot_body(a, b)
}

#[inline(always)]
fn dot_body(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 8];
    let whole = a.len() / 8 * 8;
    for (x, y) in a[..whole].chunks_exact(8).zip(b[..whole].chunks_exact(8)) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut res = 0.0f64;
    res += acc[0] + acc[4];
    res += acc[1] + acc[5];
    res += acc[2] + acc[6];
    res += acc[3] + acc[7];
    for (x, y) in a[whole..].iter().zip(&b[whole..]) {
        res += x * y;
    }
    res
}

/// `y += a * x`, entry by entry.
pub(crate) fn axpy(a: f64, x: &[f64], y: &mut [f64]) {
    assert_eq!(x.len(), y.len(), "axpy of unequal lengths");
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2 (checked just above).
        unsafe { axpy_avx2(a, x, y) };
        return;
    }
    axpy_body(a, x, y);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn axpy_avx2(a: f64, x: &[f64], y: &mut [f64]) {
    axpy_body(a, x, y);
}

#[inline(always)]
fn axpy_body(a: f64, x: &[f64], y: &mut [f64]) {
    for (y, x) in y.iter_mut().zip(x) {
        *y += a * x;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    fn values(len: usize, seed: u64) -> Vec<f64> {
        (0..len)
            .map(|i| {
                let x = ((i as u64 * 2_654_435_761 + seed * 97) % 10_007) as f64;
                (x * 0.731).sin() * (1.0 + (i % 13) as f64).powi(3)
            })
            .collect()
    }

    /// Every kernel gives nalgebra's bits, on every length around its
    /// unrolling (8 columns, 8 lanes) and on orders that split between
    /// threads (with a short last share).
    #[test]
    fn kernels_are_nalgebras_bits() {
        for n in [0usize, 1, 2, 5, 7, 8, 9, 15, 16, 17, 31, 64, 469, 800, 1030] {
            for cols in [0usize, 1, 2, 8, 9, 10, 17, 33] {
                let g = values(n * cols, (n * 31 + cols) as u64);
                let v = values(cols, 7 + n as u64);
                let mut out = vec![f64::NAN; n];
                times_vector(&g, n, cols, &v, &mut out);
                let want = if n == 0 {
                    DVector::zeros(0)
                } else if cols == 0 {
                    DVector::zeros(n)
                } else {
                    DMatrix::from_column_slice(n, cols, &g) * DVector::from_column_slice(&v)
                };
                let same = out
                    .iter()
                    .zip(want.iter())
                    .all(|(a, b)| a.to_bits() == b.to_bits());
                assert!(same, "times_vector {n} x {cols}");
            }
            let (a, b) = (values(n, 3), values(n, 4));
            let (va, vb) = (
                DVector::from_column_slice(&a),
                DVector::from_column_slice(&b),
            );
            assert_eq!(dot(&a, &b).to_bits(), va.dot(&vb).to_bits(), "dot of {n}");
            assert_eq!(
                dot(&a, &a).sqrt().to_bits(),
                va.norm().to_bits(),
                "norm {n}"
            );
            let mut y = b.clone();
            axpy(-0.375, &a, &mut y);
            let mut wy = vb.clone();
            wy.axpy(-0.375, &va, 1.0);
            let same = y
                .iter()
                .zip(wy.iter())
                .all(|(p, q)| p.to_bits() == q.to_bits());
            assert!(same, "axpy of {n}");
        }
    }
}
