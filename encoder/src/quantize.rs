//! Quantisation of a cluster's PCA: takes a [`Pca`] and the cluster's
//! trajectories with [`QuantParams`], gives a [`QuantCluster`] holding the
//! integers the decoder will hold (fixed-point basis with its steps and time
//! predictors, mean, coefficients), ready for [`crate::bitstream`].

use crate::pca::Pca;
use dymesh_decoder::codec::clusters::MAX_SHIFT;
use dymesh_decoder::codec::coefficients::MAX_COEF;
use dymesh_decoder::codec::packing::{packed_words, value_width};
use dymesh_decoder::codec::series::{TemporalPredictor, MAX_BASIS_VALUE};
use nalgebra::DMatrix;

/// How one cluster is quantised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuantParams {
    /// Basis vectors kept.
    pub basis_size: usize,
    /// Coefficient quantisation step, in grid units.
    pub coef_step: f64,
    /// Basis step factor: component `k`'s basis step is
    /// `basis_factor * coef_step / sqrt(eigenvalue_k)` (the rate-distortion
    /// optimal ratio when both are coded at the same slope).
    pub basis_factor: f64,
    /// Mean step factor: the mean step is `mean_factor * coef_step / sqrt(vertices)`.
    pub mean_factor: f64,
}

/// A quantised cluster, as the decoder will hold it.
#[derive(Debug, Clone)]
pub struct QuantCluster {
    /// Basis size.
    pub n: usize,
    /// Reconstruction shift.
    pub shift: u32,
    /// Mean step (grid units).
    pub mean_step: u32,
    /// Mean predictor.
    pub mean_predictor: TemporalPredictor,
    /// Dequantised mean, `3F` values (grid units).
    pub mean: Vec<i32>,
    /// Per component: basis step multiplier.
    pub basis_steps: Vec<u32>,
    /// Per component: time predictor.
    pub basis_predictors: Vec<TemporalPredictor>,
    /// Dequantised fixed-point basis, `basis[row * n + k]`.
    pub basis: Vec<i32>,
    /// Coefficients of the cluster's vertices, `n` each, in the order of the
    /// `members` given to [`quantize`].
    pub coefs: Vec<i32>,
}

/// Quantises the PCA of a cluster whose members' trajectories (grid units,
/// `3F` each) are `rows`.
///
/// Basis values and coefficients are 16-bit (FORMAT.md section 8): the shift
/// puts the largest basis value just inside 16 bits, and is lowered further
/// if the worst-case sum of products would not fit 32 bits.
pub fn quantize(pca: &Pca, rows: &[f64], frames: usize, p: &QuantParams) -> QuantCluster {
    let n = p.basis_size.min(pca.basis.len());
    let max_b = pca
        .basis
        .iter()
        .take(n)
        .flat_map(|b| b.iter())
        .fold(0.0f64, |m, x| m.max(x.abs()))
        .max(1e-12);
    let mut shift = (f64::from(MAX_BASIS_VALUE) / (p.coef_step * max_b))
        .log2()
        .floor()
        .clamp(0.0, MAX_SHIFT as f64) as u32;
    loop {
        let q = quantize_with_shift(pca, rows, frames, p, n, shift);
        if shift == 0 || q.worst_sum() <= i64::from(i32::MAX) {
            return q;
        }
        shift -= 1;
    }
}

fn quantize_with_shift(
    pca: &Pca,
    rows: &[f64],
    frames: usize,
    p: &QuantParams,
    n: usize,
    shift: u32,
) -> QuantCluster {
    let dim = 3 * frames;
    let members = rows.len() / dim;
    let sigma = p.coef_step;
    let scale = sigma * (shift as f64).exp2();
    let mut basis = vec![0i32; dim * n];
    let mut basis_steps = Vec::with_capacity(n);
    let mut basis_predictors = Vec::with_capacity(n);
    let mut series = vec![0i32; dim];
    for k in 0..n {
        let lambda = pca.eigenvalues[k].max(1e-12);
        let raw = p.basis_factor * sigma * scale / lambda.sqrt();
        // A non-finite ratio (an infinite step times a zero factor, say)
        // takes the finest step rather than a zero one.
        let step = if raw.is_nan() {
            1.0
        } else {
            raw.round().clamp(1.0, f64::from(MAX_BASIS_VALUE))
        };
        let m = step as u32;
        // Values whose product with the step stays within 16 bits.
        let most = MAX_BASIS_VALUE / m as i32;
        for (j, s) in series.iter_mut().enumerate() {
            *s = ((pca.basis[k][j] * scale / step).round() as i32).clamp(-most, most);
        }
        basis_predictors.push(best_predictor(&series, frames));
        for (j, s) in series.iter().enumerate() {
            basis[j * n + k] = s * m as i32;
        }
        basis_steps.push(m);
    }
    let mean_step = (p.mean_factor * sigma / (members.max(1) as f64).sqrt())
        .round()
        .clamp(1.0, (1u32 << 20) as f64) as u32;
    let mean_q: Vec<i32> = pca
        .mean
        .iter()
        .map(|x| (x / mean_step as f64).round() as i32)
        .collect();
    let mean_predictor = best_predictor(&mean_q, frames);
    let mean: Vec<i32> = mean_q.iter().map(|q| q * mean_step as i32).collect();

    // Coefficients: least squares against the dequantised basis.
    let coefs = if n == 0 {
        Vec::new()
    } else {
        let bt = DMatrix::<f64>::from_fn(dim, n, |j, k| basis[j * n + k] as f64 / scale);
        let s = DMatrix::<f64>::from_fn(members, dim, |i, j| rows[i * dim + j] - mean[j] as f64);
        let gram = bt.transpose() * &bt;
        let proj = &s * &bt; // members x n
        let c = match gram.cholesky() {
            Some(ch) => ch.solve(&proj.transpose()).transpose(),
            None => proj,
        };
        let limit = MAX_COEF as f64;
        let mut out = Vec::with_capacity(members * n);
        for i in 0..members {
            for k in 0..n {
                out.push((c[(i, k)] / sigma).round().clamp(-limit, limit) as i32);
            }
        }
        out
    };
    QuantCluster {
        n,
        shift,
        mean_step,
        mean_predictor,
        mean,
        basis_steps,
        basis_predictors,
        basis,
        coefs,
    }
}

impl QuantCluster {
    /// The largest magnitude the reconstruction's sum (with its rounding)
    /// can reach: what must fit 32 bits.
    fn worst_sum(&self) -> i64 {
        let n = self.n;
        if n == 0 {
            return 0;
        }
        let mut coef = vec![0i64; n];
        for (i, &c) in self.coefs.iter().enumerate() {
            coef[i % n] = coef[i % n].max(i64::from(c).abs());
        }
        let mut basis = vec![0i64; n];
        for (i, &b) in self.basis.iter().enumerate() {
            basis[i % n] = basis[i % n].max(i64::from(b).abs());
        }
        let sum: i64 = coef.iter().zip(&basis).map(|(c, b)| c * b).sum();
        sum + (1i64 << self.shift >> 1)
    }

    /// Words of working memory the decoder packs this cluster's basis into:
    /// `3F` rows of the sum of its components' widths (FORMAT.md section 7).
    pub fn packed_basis_words(&self, frames: usize) -> usize {
        let rows = 3 * frames;
        let row_bits: usize = (0..self.n)
            .map(|k| {
                let step = self.basis_steps[k] as i32;
                value_width((0..rows).map(|r| self.basis[r * self.n + k] / step)) as usize
            })
            .sum();
        packed_words(rows, row_bits)
    }
}

/// The time predictor with the smallest estimated residual cost.
fn best_predictor(series: &[i32], frames: usize) -> TemporalPredictor {
    let mut best = (f64::INFINITY, TemporalPredictor::Zero);
    let mut hist = vec![0i32; frames];
    for p in TemporalPredictor::ALL {
        let mut cost = 0.0;
        for axis in 0..3 {
            for f in 0..frames {
                hist[f] = series[3 * f + axis];
                let r = (hist[f] as i64 - p.predict(&hist, f)).unsigned_abs() as f64;
                cost += (1.0 + r).log2();
            }
        }
        if cost < best.0 {
            best = (cost, p);
        }
    }
    best.1
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fuzz finding (roundtrip target, format 2): a basis step ratio that is
    /// NaN became a zero step multiplier, and the 16-bit clamp divided by it.
    #[test]
    fn quantize_survives_a_nan_basis_step() {
        let frames = 2;
        let pca = Pca {
            mean: vec![0.0; 3 * frames],
            basis: vec![vec![0.5; 3 * frames]],
            eigenvalues: vec![f64::INFINITY],
        };
        let rows = vec![1.0; 3 * frames];
        for (coef_step, basis_factor) in [(f64::INFINITY, 1.0), (1.0, f64::NAN), (1e300, 0.0)] {
            let p = QuantParams {
                basis_size: 1,
                coef_step,
                basis_factor,
                mean_factor: 1.0,
            };
            let q = quantize(&pca, &rows, frames, &p);
            assert!(q.basis_steps.iter().all(|&m| m >= 1), "{:?}", q.basis_steps);
            assert!(q.basis.iter().all(|b| b.abs() <= MAX_BASIS_VALUE));
        }
    }
}
