//! Quantisation of a cluster's PCA: takes a [`Pca`] and the cluster's
//! trajectories with [`QuantParams`], gives a [`QuantCluster`] holding the
//! integers the decoder will hold (fixed-point basis with its steps and time
//! predictors, mean, coefficients), ready for [`crate::bitstream`].

use crate::pca::Pca;
use crate::rdo::choose_level;
use dymesh_decoder::codec::clusters::MAX_SHIFT;
use dymesh_decoder::codec::coefficients::MAX_COEF;
use dymesh_decoder::codec::entropy::{fresh_words, RecentMagnitudes, SIntWords, MAGNITUDE_BUCKETS};
use dymesh_decoder::codec::packing::{packed_words, value_width};
use dymesh_decoder::codec::series::{
    TemporalPredictor, TimePrediction, BASIS_COMPONENT_CONTEXTS, MAX_BASIS_VALUE,
    SERIES_MODEL_WORDS, SERIES_RESIDUALS_AT,
};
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
    /// The animation's period in frames ([`crate::prepare`]'s
    /// `period`; 0: none): a basis or mean series may predict each frame
    /// from this many frames before (FORMAT.md section 7), where that is
    /// cheaper.
    pub period: usize,
}

/// A quantised cluster, as the decoder will hold it.
#[derive(Debug, Clone)]
pub struct QuantCluster {
    /// Basis size.
    pub n: usize,
    /// Reconstruction shift.
    pub shift: u32,
    /// The coefficient step used (grid units): the one asked for, or the
    /// finest that holds every coefficient in 16 bits when that is coarser.
    pub coef_step: f64,
    /// Mean step (grid units).
    pub mean_step: u32,
    /// Mean predictor.
    pub mean_predictor: TimePrediction,
    /// Dequantised mean, `3F` values (grid units).
    pub mean: Vec<i32>,
    /// Per component: basis step multiplier.
    pub basis_steps: Vec<u32>,
    /// Per component: time predictor.
    pub basis_predictors: Vec<TimePrediction>,
    /// Dequantised fixed-point basis, `basis[row * n + k]`.
    pub basis: Vec<i32>,
    /// Coefficients of the cluster's vertices, `n` each, in the order of the
    /// `members` given to [`quantize`].
    pub coefs: Vec<i32>,
}

/// Why a cluster cannot be quantised: no coefficient step and shift put
/// every coefficient, basis value and reconstruction sum within the
/// format's ranges (16-bit values, 32-bit sums; FORMAT.md sections 7 and 8).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Unrepresentable;

/// Quantises the PCA of a cluster whose members' trajectories (grid units,
/// `3F` each) are `rows`.
///
/// Basis values and coefficients are 16-bit (FORMAT.md section 8) and
/// nothing is clamped into that range: the coefficient step used is the
/// one asked for or, when that would give a coefficient beyond 16 bits,
/// the finest one that holds every coefficient ([`QuantCluster::coef_step`]
/// says which; a finer step than that buys nothing); the shift puts the
/// largest basis value just inside 16 bits and is lowered further if the
/// worst-case sum of products would not fit 32 bits. `Err` if no step and
/// shift hold this cluster (coordinates far beyond what a 24-bit grid
/// gives).
pub fn quantize(
    pca: &Pca,
    rows: &[f64],
    frames: usize,
    p: &QuantParams,
) -> Result<QuantCluster, Unrepresentable> {
    quantize_centred(pca, &centre(rows, &pca.mean), frames, p, &[])
}

/// The trajectories `rows` (row-major, `mean.len()` values each) minus
/// `mean`: what [`quantize_centred`] takes, computed once per cluster by a
/// caller that quantises it many times.
pub fn centre(rows: &[f64], mean: &[f64]) -> Vec<f64> {
    let mut out = rows.to_vec();
    for r in out.chunks_exact_mut(mean.len().max(1)) {
        for (x, m) in r.iter_mut().zip(mean) {
            *x -= m;
        }
    }
    out
}

/// [`quantize`] of the trajectories minus the PCA's mean (`centred`, as
/// [`centre`] gives them): the rate control quantises each cluster many
/// times, at many steps, and centres its trajectories once.
///
/// `weights` (one per frame, or none for all 1) weigh each frame's squared
/// error in the coefficients' least-squares fit.
pub fn quantize_centred(
    pca: &Pca,
    centred: &[f64],
    frames: usize,
    p: &QuantParams,
    weights: &[f64],
) -> Result<QuantCluster, Unrepresentable> {
    quantize_centred_exact(pca, centred, frames, p, weights, None).map(|(q, _)| q)
}

/// What the coefficients were before rounding: what a rate-distortion
/// optimised requantisation ([`crate::bitstream::coefficients::requantize`])
/// weighs each choice of level against.
#[derive(Debug, Clone, Default)]
pub struct ExactCoefficients {
    /// The least-squares coefficients over the step used
    /// ([`QuantCluster::coef_step`]), in the layout of
    /// [`QuantCluster::coefs`].
    pub values: Vec<f64>,
    /// The Gram matrix of the dequantised basis (`n x n`, row-major; each
    /// frame weighed as the fit weighs it), in grid units per coefficient
    /// unit: a vertex's squared trajectory error, in squared steps, is
    /// `d^T G d` for `d` its coefficients' errors in steps.
    pub gram: Vec<f64>,
}

/// [`quantize_centred`], for a rate-distortion optimised quantisation
/// (`basis_slope` some): with the coefficients before rounding and the
/// Gram matrix of the basis they were fitted to (both empty for `None`).
/// A `basis_slope` above 0 requantises each basis column along time at
/// that rate-distortion slope (`basis_column_rdo`); otherwise it is
/// rounded.
pub fn quantize_centred_exact(
    pca: &Pca,
    centred: &[f64],
    frames: usize,
    p: &QuantParams,
    weights: &[f64],
    basis_slope: Option<f64>,
) -> Result<(QuantCluster, ExactCoefficients), Unrepresentable> {
    let n = p.basis_size.min(pca.basis.len());
    let max_b = pca
        .basis
        .iter()
        .take(n)
        .flat_map(|b| b.iter())
        .fold(0.0f64, |m, x| m.max(x.abs()))
        .max(1e-12);
    // The coarsest step whose largest basis value fits 16 bits at shift 0.
    let coarsest = f64::from(MAX_BASIS_VALUE) / max_b * (1.0 - 1e-12);
    let mut sigma = if p.coef_step > 0.0 {
        p.coef_step.min(coarsest)
    } else {
        // A NaN step (or none): the finest that 16 bits may need.
        1.0
    };
    // Each retry moves the step to where the last attempt says it must be;
    // a step pushed both ways (coefficients wanting it coarser, the basis
    // finer) is no step at all.
    for _ in 0..8 {
        let mut shift = (f64::from(MAX_BASIS_VALUE) / (sigma * max_b))
            .log2()
            .floor()
            .clamp(0.0, MAX_SHIFT as f64) as u32;
        let retry = loop {
            match quantize_with_shift(
                pca,
                centred,
                frames,
                p,
                weights,
                n,
                (sigma, shift),
                basis_slope,
            ) {
                Ok(q) if q.0.worst_sum() <= i64::from(i32::MAX) => return Ok(q),
                Ok(_) | Err(Overflow::Basis) if shift > 0 => shift -= 1,
                Ok(_) => return Err(Unrepresentable),
                Err(Overflow::Basis) => break (sigma * 0.5).min(coarsest),
                Err(Overflow::Coefficients { needed }) => break needed,
                Err(Overflow::NonFinite) => return Err(Unrepresentable),
            }
        };
        if !(retry.is_finite() && retry > 0.0) || retry == sigma {
            return Err(Unrepresentable);
        }
        sigma = retry;
    }
    Err(Unrepresentable)
}

/// What does not fit at a step and shift.
#[derive(Debug)]
pub(crate) enum Overflow {
    /// A basis value beyond 16 bits even at the finest basis step: the
    /// coefficient step must be finer.
    Basis,
    /// A coefficient beyond 16 bits: the step must be at least `needed`.
    Coefficients { needed: f64 },
    /// A value that is not a number (a degenerate input).
    NonFinite,
}

/// `x.round() as i32` (half away from zero, saturating, NaN to 0): the
/// same integer, from the truncation and the fraction it leaves (exact
/// below 2^31) instead of a call to libm's `round`, for the basis values
/// and coefficients every candidate build rounds.
#[inline]
fn round_i32(x: f64) -> i32 {
    if x.abs() < f64::from(i32::MAX) {
        let t = x as i32;
        // Exact: `t` and `x` are within a factor two of each other (or `t`
        // is zero).
        let fraction = x - f64::from(t);
        t + i32::from(fraction >= 0.5) - i32::from(fraction <= -0.5)
    } else {
        x.round() as i32
    }
}

/// Ratio below which a direction of the dequantised basis counts as
/// missing in the coefficients' least-squares solve (relative to the
/// largest eigenvalue of its Gram matrix, about 1).
const RCOND: f64 = 1e-9;

#[allow(clippy::too_many_arguments)]
fn quantize_with_shift(
    pca: &Pca,
    centred: &[f64],
    frames: usize,
    p: &QuantParams,
    weights: &[f64],
    n: usize,
    (sigma, shift): (f64, u32),
    rdo: Option<f64>,
) -> Result<(QuantCluster, ExactCoefficients), Overflow> {
    let basis_slope = rdo.unwrap_or(0.0);
    let dim = 3 * frames;
    let members = centred.len() / dim;
    let scale = sigma * (shift as f64).exp2();
    let mut basis = vec![0i32; dim * n];
    let mut basis_steps = Vec::with_capacity(n);
    let mut basis_predictors = Vec::with_capacity(n);
    let mut series = vec![0i32; dim];
    let mut column = vec![0f64; dim];
    // The BASI models as this cluster's series would leave them, coded
    // from fresh models (what the requantisation prices its bits with).
    let mut series_models = if basis_slope > 0.0 {
        vec![0i32; SERIES_MODEL_WORDS]
    } else {
        Vec::new()
    };
    fresh_words(&mut series_models);
    for k in 0..n {
        for (c, b) in column.iter_mut().zip(&pca.basis[k]) {
            *c = b * scale;
        }
        let lambda = pca.eigenvalues[k].max(1e-12);
        let raw = p.basis_factor * sigma * scale / lambda.sqrt();
        let (m, predictor) = if basis_slope > 0.0 {
            // A value's error of one basis step moves every member by its
            // coefficient times the step: `lambda m^2 / scale^2` squared
            // grid units, in squared coefficient steps.
            let weight = |m: u32| lambda * f64::from(m).powi(2) / (scale * sigma).powi(2);
            let rdo = SeriesRdo {
                slope: basis_slope,
                weight: &weight,
                component: k,
                models: &mut series_models,
            };
            basis_column_rdo(&column, raw, (frames, p.period), &mut series, rdo)?
        } else {
            basis_column(&column, raw, (frames, p.period), &mut series)?
        };
        basis_predictors.push(predictor);
        for (j, s) in series.iter().enumerate() {
            basis[j * n + k] = s * m as i32;
        }
        basis_steps.push(m);
    }
    let mean_step = mean_step(p.mean_factor, sigma, members);
    let (mean, mean_predictor) = quantized_mean(&pca.mean, mean_step, (frames, p.period))?;

    // Coefficients: least squares against the dequantised basis. The
    // trajectories minus the quantised mean are `centred + offset`, with
    // `offset` the PCA's mean minus the quantised one; their products with
    // the basis come from one matrix product on `centred` as it lies in
    // memory (each trajectory a column), without a copy.
    let mut exact = ExactCoefficients::default();
    let coefs = if n == 0 {
        Vec::new()
    } else {
        // The basis' transpose (`basis` is row-major `dim x n`: column-major
        // `n x dim`), each frame's columns times its weight.
        let mut btt =
            DMatrix::<f64>::from_iterator(n, dim, basis.iter().map(|&b| f64::from(b) / scale));
        let bt = btt.transpose();
        let offset = nalgebra::DVector::<f64>::from_fn(dim, |j, _| pca.mean[j] - mean[j] as f64);
        if !weights.is_empty() {
            for (j, mut col) in btt.column_iter_mut().enumerate() {
                col *= weights[j / 3];
            }
        }
        // n x members
        let mut proj = crate::matmul::product(btt.as_slice(), n, dim, centred, members);
        let shifted = &btt * offset;
        for mut col in proj.column_iter_mut() {
            col += &shifted;
        }
        // The weighted columns' products with the plain ones: the weighted
        // Gram matrix.
        let gram = &btt * &bt;
        if rdo.is_some() {
            exact.gram = gram.as_slice().to_vec();
        }
        let c = least_squares(gram, proj);
        let limit = f64::from(MAX_COEF);
        let largest = c.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        if !largest.is_finite() {
            return Err(Overflow::NonFinite);
        }
        if (largest / sigma).round() > limit {
            // One step below the limit, so that rounding cannot pass it.
            return Err(Overflow::Coefficients {
                needed: (largest / (limit - 1.0)).max(sigma * (1.0 + 1e-9)),
            });
        }
        // `c` is `n x members`, column-major: each member's coefficients
        // lie together, in the order they are stored.
        if rdo.is_some() {
            exact.values = c.iter().map(|x| x / sigma).collect();
            exact.values.iter().map(|&x| round_i32(x)).collect()
        } else {
            c.iter().map(|x| round_i32(x / sigma)).collect()
        }
    };
    let q = QuantCluster {
        n,
        shift,
        coef_step: sigma,
        mean_step,
        mean_predictor,
        mean,
        basis_steps,
        basis_predictors,
        basis,
        coefs,
    };
    Ok((q, exact))
}

/// Quantises one basis column (`column`: fixed-point values, the basis
/// times `sigma 2^shift`) with the step `raw` asks for (the rate-distortion
/// one): the coarsest step of at most `raw` at which every value, rounded
/// to a multiple of it, fits 16 bits. Gives the step and the column's time
/// prediction, the quantised values (before the step) in `series`;
/// `(frames, period)` the column's frames and the animation's period.
pub(crate) fn basis_column(
    column: &[f64],
    raw: f64,
    (frames, period): (usize, usize),
    series: &mut [i32],
) -> Result<(u32, TimePrediction), Overflow> {
    let max_value = f64::from(MAX_BASIS_VALUE);
    let largest = column.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if !largest.is_finite() {
        return Err(Overflow::NonFinite);
    }
    if largest.round() > max_value {
        return Err(Overflow::Basis);
    }
    // A non-finite ratio (an infinite step times a zero factor, say)
    // takes the finest step rather than a zero one.
    let mut step = if raw.is_nan() {
        1.0
    } else {
        raw.round().clamp(1.0, max_value)
    };
    // Step 1 always fits: `largest` rounds to at most 32767.
    while step > 1.0 && (largest / step).round() * step > max_value {
        step = (step - (step / 64.0).ceil()).max(1.0);
    }
    for (s, c) in series.iter_mut().zip(column) {
        *s = round_i32(c / step);
    }
    Ok((step as u32, best_prediction(series, frames, period)))
}

/// How [`basis_column_rdo`] weighs a series' levels.
pub(crate) struct SeriesRdo<'a> {
    /// A bit is worth this many units of distortion.
    pub slope: f64,
    /// The distortion of an error of one level at step multiplier `m`.
    pub weight: &'a dyn Fn(u32) -> f64,
    /// The component (its residual context, FORMAT.md section 7).
    pub component: usize,
    /// The series models (`SERIES_MODEL_WORDS`), learning every value
    /// chosen.
    pub models: &'a mut [i32],
}

/// [`basis_column`] with the levels chosen along time by rate and
/// distortion: the step and predictor as [`basis_column`] chooses them
/// (from the rounded values), then, axis by axis in coding order, each
/// value takes the level of least `weight(m) e^2 + slope R` among its
/// rounded level, that level one towards its temporal prediction (from
/// the levels already chosen) and the prediction itself, `e` the level's
/// error and `R` the residual's bits with `models` as they stand; no level
/// beyond 16 bits.
pub(crate) fn basis_column_rdo(
    column: &[f64],
    raw: f64,
    (frames, period): (usize, usize),
    series: &mut [i32],
    rdo: SeriesRdo<'_>,
) -> Result<(u32, TimePrediction), Overflow> {
    let (m, predictor) = basis_column(column, raw, (frames, period), series)?;
    let step = f64::from(m);
    let weight = (rdo.weight)(m) as f32;
    let slope = rdo.slope as f32;
    let limit = i64::from(MAX_BASIS_VALUE / m as i32);
    let base = rdo.component.min(BASIS_COMPONENT_CONTEXTS - 1) * MAGNITUDE_BUCKETS;
    let residuals = &mut rdo.models[SERIES_RESIDUALS_AT..];
    let mut history = vec![0i32; frames];
    for axis in 0..3 {
        let mut recent = RecentMagnitudes::new();
        for f in 0..frames {
            let at = 3 * f + axis;
            let pred = predictor.predict(&history, f);
            let wanted = column[at] / step;
            let rounded = i64::from(series[at]);
            let Some(mut model) = SIntWords::of(residuals, base + recent.bucket()) else {
                return Ok((m, predictor));
            };
            let distortion = |v: i64| {
                let e = (wanted - v as f64) as f32;
                weight * e * e
            };
            let (v, r) = choose_level(rounded, pred, limit, slope, &mut model, distortion);
            recent.push(f == 0, r);
            history[f] = v as i32;
            series[at] = v as i32;
        }
    }
    Ok((m, predictor))
}

/// The mean step of a cluster of `members` trajectories: `mean_factor *
/// sigma / sqrt(members)` in grid units, at least 1.
pub(crate) fn mean_step(mean_factor: f64, sigma: f64, members: usize) -> u32 {
    (mean_factor * sigma / (members.max(1) as f64).sqrt())
        .round()
        .clamp(1.0, (1u32 << 20) as f64) as u32
}

/// A mean trajectory (grid units, `3F` values) on the multiples of `step`,
/// with its time prediction (`(frames, period)` as [`basis_column`]'s).
pub(crate) fn quantized_mean(
    mean: &[f64],
    step: u32,
    (frames, period): (usize, usize),
) -> Result<(Vec<i32>, TimePrediction), Overflow> {
    let mut q = Vec::with_capacity(mean.len());
    for x in mean {
        let v = (x / step as f64).round();
        // FORMAT.md section 7: |q * m| <= 2^30 (grid values are far inside).
        let fits = v.abs() * step as f64 <= (1u32 << 30) as f64;
        if !fits {
            return Err(Overflow::NonFinite);
        }
        q.push(v as i32);
    }
    let predictor = best_prediction(&q, frames, period);
    Ok((q.iter().map(|v| v * step as i32).collect(), predictor))
}

/// The coefficients (`n x members`, a column per member) that best
/// reconstruct the members from the columns of a basis, given the Gram
/// matrix of those columns (`gram`, `n x n`, weighted as the fit is) and
/// the products of the members with them (`proj`, `n x members`): the
/// normal equations by Cholesky while the columns are clearly independent;
/// otherwise (a column that quantised to zero, two that quantised alike) by
/// the pseudo-inverse, which gives a missing direction no weight instead of
/// an arbitrary one.
fn least_squares(gram: DMatrix<f64>, proj: DMatrix<f64>) -> DMatrix<f64> {
    let largest = gram.diagonal().iter().fold(0.0f64, |m, x| m.max(*x));
    if let Some(ch) = gram.clone().cholesky() {
        let l = ch.l_dirty();
        let smallest = (0..l.nrows()).fold(f64::INFINITY, |m, i| m.min(l[(i, i)] * l[(i, i)]));
        if smallest > RCOND * largest {
            let mut c = proj;
            cholesky_solve(l, &mut c);
            return c;
        }
    }
    let eig = nalgebra::SymmetricEigen::new(gram);
    let top = eig.eigenvalues.iter().fold(0.0f64, |m, x| m.max(*x));
    let inverse =
        DMatrix::from_diagonal(&eig.eigenvalues.map(
            |l| {
                if l > RCOND * top {
                    1.0 / l
                } else {
                    0.0
                }
            },
        ));
    let pinv = &eig.eigenvectors * inverse * eig.eigenvectors.transpose();
    pinv * proj
}

/// Columns of the right-hand side [`cholesky_solve`] solves side by side.
const SOLVE_LANES: usize = 8;

/// Solves `L L^T x = b` in place for every column of `b`, `L` being the
/// lower triangle of `l` (a Cholesky factor; its upper triangle is not
/// read): nalgebra's `Cholesky::solve_mut`, operation for operation on
/// each column (its forward substitution's `axpy`, its backward
/// substitution's eight-way `dot`), so the same bits. nalgebra solves one
/// column after the other through views, a chain of dependent operations
/// per column; here [`SOLVE_LANES`] columns go through the same steps side
/// by side (each column's operations in its own order), which the
/// compiler vectorises. With a few basis vectors and thousands of
/// vertices, the solve was a large part of a candidate build.
fn cholesky_solve(l: &DMatrix<f64>, b: &mut DMatrix<f64>) {
    const W: usize = SOLVE_LANES;
    let n = l.nrows();
    if n == 0 {
        return;
    }
    let l = l.as_slice();
    let cols = b.ncols();
    let data = b.as_mut_slice();
    // `t[i][c]`: row `i` of the block's column `c`.
    let mut t = vec![[0.0f64; W]; n];
    for start in (0..cols).step_by(W) {
        let w = W.min(cols - start);
        for (c, col) in data[start * n..(start + w) * n].chunks_exact(n).enumerate() {
            for (row, &x) in t.iter_mut().zip(col) {
                row[c] = x;
            }
        }
        for row in &mut t {
            row[w..].fill(0.0);
        }
        for i in 0..n {
            let d = l[i * n + i];
            let coeff = t[i].map(|x| x / d);
            t[i] = coeff;
            for (row, &x) in t[i + 1..].iter_mut().zip(&l[i * n + i + 1..(i + 1) * n]) {
                for c in 0..W {
                    row[c] += -coeff[c] * x;
                }
            }
        }
        for i in (0..n).rev() {
            let x = &l[i * n + i + 1..(i + 1) * n];
            let (head, tail) = t.split_at_mut(i + 1);
            let res = unrolled_dots(x, tail);
            let d = l[i * n + i];
            for c in 0..W {
                head[i][c] = (head[i][c] - res[c]) / d;
            }
        }
        for (c, col) in data[start * n..(start + w) * n]
            .chunks_exact_mut(n)
            .enumerate()
        {
            for (y, row) in col.iter_mut().zip(&t) {
                *y = row[c];
            }
        }
    }
}

/// `x . y[..][c]` for every lane `c`, each summed as nalgebra's `dot` sums
/// a dynamic vector: eight running sums over the blocks of eight, added
/// pairwise, then the rest in order.
fn unrolled_dots(x: &[f64], y: &[[f64; SOLVE_LANES]]) -> [f64; SOLVE_LANES] {
    const W: usize = SOLVE_LANES;
    let mut acc = [[0.0f64; W]; 8];
    let blocks = x.len() / 8 * 8;
    for (xs, ys) in x[..blocks].chunks_exact(8).zip(y[..blocks].chunks_exact(8)) {
        for k in 0..8 {
            for c in 0..W {
                acc[k][c] += xs[k] * ys[k][c];
            }
        }
    }
    let mut res = [0.0f64; W];
    for c in 0..W {
        res[c] += acc[0][c] + acc[4][c];
        res[c] += acc[1][c] + acc[5][c];
        res[c] += acc[2][c] + acc[6][c];
        res[c] += acc[3][c] + acc[7][c];
    }
    for (&a, row) in x[blocks..].iter().zip(&y[blocks..]) {
        for c in 0..W {
            res[c] += a * row[c];
        }
    }
    res
}

impl QuantCluster {
    /// The largest magnitude the reconstruction's sum (with its rounding)
    /// can reach: what must fit 32 bits.
    pub(crate) fn worst_sum(&self) -> i64 {
        let n = self.n;
        if n == 0 {
            return 0;
        }
        // Each component's largest magnitude, a row (a member's
        // coefficients, a basis row) at a time.
        let largest = |values: &[i32]| {
            let mut most = vec![0u32; n];
            for row in values.chunks_exact(n) {
                for (m, &x) in most.iter_mut().zip(row) {
                    *m = (*m).max(x.unsigned_abs());
                }
            }
            most
        };
        let (coef, basis) = (largest(&self.coefs), largest(&self.basis));
        let sum: i64 = coef
            .iter()
            .zip(&basis)
            .map(|(&c, &b)| i64::from(c) * i64::from(b))
            .sum();
        sum + (1i64 << self.shift >> 1)
    }

    /// Words of working memory the decoder packs this cluster's basis into:
    /// `3F` rows of the sum of its components' widths (FORMAT.md section 7).
    pub fn packed_basis_words(&self, frames: usize) -> usize {
        let rows = 3 * frames;
        let n = self.n;
        // Every basis value is its step times the value the decoder packs:
        // the column's widest packed value is its largest or its smallest
        // over the step (the division is exact), so two divisions per
        // column give the width, not one per value.
        let (mut high, mut low) = (vec![0i32; n], vec![0i32; n]);
        for row in self.basis.chunks_exact(n.max(1)).take(rows) {
            for ((h, l), &x) in high.iter_mut().zip(&mut low).zip(row) {
                *h = (*h).max(x);
                *l = (*l).min(x);
            }
        }
        let row_bits: usize = (0..n)
            .map(|k| {
                let step = self.basis_steps[k] as i32;
                value_width([high[k] / step, low[k] / step].into_iter()) as usize
            })
            .sum();
        packed_words(rows, row_bits)
    }
}

/// Residual magnitudes below this have their cost `log2(1 + r)` from a
/// table (the same values the function gives: only faster).
const LOG_TABLE: usize = 1 << 12;

/// `log2(1 + r)`: from the table below [`LOG_TABLE`], the same value as
/// the function gives (the cost estimates of the predictor choices).
pub(crate) fn log2_1p(r: u64) -> f64 {
    match usize::try_from(r).ok().and_then(|i| log_table().get(i)) {
        Some(&c) => c,
        None => (1.0 + r as f64).log2(),
    }
}

/// `log2(1 + r)` for `r` below [`LOG_TABLE`].
fn log_table() -> &'static [f64] {
    static TABLE: std::sync::OnceLock<Vec<f64>> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| (0..LOG_TABLE).map(|r| (1.0 + r as f64).log2()).collect())
}

/// The time prediction with the smallest estimated residual cost: the
/// predictor of [`best_predictor`] over every frame, or, with `period`
/// (not 0, below `frames`), the value `period` frames earlier from there
/// on and the best predictor before, if that costs less, the lag's own
/// code counted (twice `log2(1 + period)`, an Exp-Golomb code).
fn best_prediction(series: &[i32], frames: usize, period: usize) -> TimePrediction {
    if period == 0 || period >= frames {
        return TimePrediction::of(best_predictor(series, frames, frames).0);
    }
    // One pass prices every predictor before the period and over all frames.
    let (prefix, all) = predictor_costs(series, frames, period);
    let (plain, whole) = cheapest(&all);
    let (before, head) = cheapest(&prefix);
    let mut repeats = 2.0 * log2_1p(period as u64);
    for axis in 0..3 {
        let x = |f: usize| i64::from(series[3 * f + axis]);
        for f in period..frames {
            repeats += log2_1p((x(f) - x(f - period)).unsigned_abs());
        }
    }
    if head + repeats < whole {
        TimePrediction {
            predictor: before,
            lag: period as u32,
        }
    } else {
        TimePrediction::of(plain)
    }
}

/// The time predictor with the smallest estimated residual cost over the
/// first `until` frames, and that cost ([`predictor_costs`]).
fn best_predictor(series: &[i32], frames: usize, until: usize) -> (TemporalPredictor, f64) {
    cheapest(&predictor_costs(series, frames, until).0)
}

/// The predictor of least cost in `costs` (by code), and that cost.
fn cheapest(costs: &[f64; 5]) -> (TemporalPredictor, f64) {
    let mut best = (f64::INFINITY, TemporalPredictor::Zero);
    for p in TemporalPredictor::ALL {
        let cost = costs[p as usize];
        if cost < best.0 {
            best = (cost, p);
        }
    }
    (best.1, best.0)
}

/// Each predictor's estimated residual cost over the frames before
/// `split` and over every frame: the sum of `log2(1 + |residual|)` over
/// the three axes' series, each predictor's residuals formed directly on
/// the axis's samples (the same sums, in the same order, as
/// [`TemporalPredictor::predict`]'s residuals give).
///
/// One pass over the samples prices all five predictors: at frame `f`,
/// predictor order `p` leaves the residual of order `min(p, f)` (lower
/// orders near the start), and each predictor's costs are added in the
/// order of one pass per predictor (axis by axis, frame by frame), so the
/// sums are the same bits.
fn predictor_costs(series: &[i32], frames: usize, split: usize) -> ([f64; 5], [f64; 5]) {
    let table = log_table();
    let cost_of = |r: i64| match usize::try_from(r.unsigned_abs())
        .ok()
        .and_then(|i| table.get(i))
    {
        Some(&c) => c,
        None => (1.0 + r.unsigned_abs() as f64).log2(),
    };
    let (mut before, mut costs) = ([0.0f64; 5], [0.0f64; 5]);
    for axis in 0..3 {
        let x = |f: usize| i64::from(series[3 * f + axis]);
        // The last four samples, newest first.
        let (mut x1, mut x2, mut x3, mut x4) = (0i64, 0i64, 0i64, 0i64);
        for f in 0..frames {
            let x0 = x(f);
            // Residual of each order (orders above `f` are not used).
            let r = [
                x0,
                x0 - x1,
                x0 - (2 * x1 - x2),
                x0 - (3 * x1 - 3 * x2 + x3),
                x0 - (4 * x1 - 6 * x2 + 4 * x3 - x4),
            ];
            let top = f.min(4);
            let mut last = 0.0;
            for (p, cost) in costs.iter_mut().enumerate() {
                if p <= top {
                    last = cost_of(r[p]);
                }
                *cost += last;
                if f < split {
                    before[p] += last;
                }
            }
            (x4, x3, x2, x1) = (x3, x2, x1, x0);
        }
    }
    (before, costs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bitstream::range::{Learn, PeekCost};
    use dymesh_decoder::codec::entropy::code_sint_in;

    /// The predictor choice as `TemporalPredictor::predict` defines it:
    /// each predictor's summed `log2(1 + |residual|)`, smallest first.
    fn reference_predictor(series: &[i32], frames: usize) -> TemporalPredictor {
        let mut best = (f64::INFINITY, TemporalPredictor::Zero);
        let mut hist = vec![0i32; frames];
        for p in TemporalPredictor::ALL {
            let mut cost = 0.0;
            for axis in 0..3 {
                for f in 0..frames {
                    hist[f] = series[3 * f + axis];
                    let r = (i64::from(hist[f]) - p.predict(&hist, f)).unsigned_abs();
                    cost += (1.0 + r as f64).log2();
                }
            }
            if cost < best.0 {
                best = (cost, p);
            }
        }
        best.1
    }

    /// The direct residual sums choose what the predictors' definition
    /// does: on still, linear, curved, noisy and wide series (residuals
    /// past the cost table), short ones (fewer frames than an order's
    /// history) included.
    #[test]
    fn predictor_choice_follows_the_predictors() {
        let mut state = 12345u64;
        let mut next = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) as i64
        };
        let mut chosen = [0usize; 5];
        for frames in [0usize, 1, 2, 3, 4, 5, 9, 40] {
            for shape in 0..6 {
                for _ in 0..20 {
                    let noise = [0, 1, 3, 40, 4000, 30000][shape];
                    let series: Vec<i32> = (0..3 * frames)
                        .map(|j| {
                            let t = (j / 3) as i64;
                            let base = match shape {
                                0 => 7,
                                1 => 3 * t - 20,
                                2 => t * t - 5 * t,
                                3 => (t * t * t) / 4,
                                _ => 100 * t,
                            };
                            let jitter = if noise > 0 {
                                next() % (2 * noise + 1) - noise
                            } else {
                                0
                            };
                            (base + jitter).clamp(-32767, 32767) as i32
                        })
                        .collect();
                    let p = best_predictor(&series, frames, frames).0;
                    assert_eq!(
                        p,
                        reference_predictor(&series, frames),
                        "{frames} frames, shape {shape}: {series:?}"
                    );
                    chosen[p as usize] += 1;
                }
            }
        }
        // The cases reach more than one predictor.
        assert!(chosen.iter().filter(|&&n| n > 0).count() >= 3, "{chosen:?}");
    }

    /// A series that repeats every `period` frames predicts its repeats
    /// from one period back (and the frames before with the best
    /// predictor); a smooth series that does not repeat keeps its
    /// predictor alone, and so does any series without a period.
    #[test]
    fn a_repeating_series_predicts_from_one_period_back() {
        let frames = 30;
        let series = |value: &dyn Fn(usize, usize) -> f64| -> Vec<i32> {
            (0..3 * frames)
                .map(|j| value(j / 3, j % 3).round() as i32)
                .collect()
        };
        let looped = series(&|f, a| 900.0 * ((f % 10) as f64 * 0.7 + a as f64).sin());
        let p = best_prediction(&looped, frames, 10);
        assert_eq!(p.lag, 10);
        assert_eq!(p.predictor, best_predictor(&looped, frames, 10).0);
        assert_eq!(best_prediction(&looped, frames, 0).lag, 0);
        assert_eq!(best_prediction(&looped, frames, frames).lag, 0);
        let smooth = series(&|f, a| 50.0 * f as f64 + 3.0 * a as f64);
        let p = best_prediction(&smooth, frames, 10);
        assert_eq!(
            p,
            TimePrediction::of(best_predictor(&smooth, frames, frames).0)
        );
    }

    /// The requantised basis column keeps the rounded levels at a
    /// negligible slope, and at a large one moves levels towards their
    /// temporal prediction: fewer distinct residuals, none beyond 16 bits.
    #[test]
    fn basis_column_rdo_trades_error_for_rate() {
        let frames = 40;
        let column: Vec<f64> = (0..3 * frames)
            .map(|j| {
                let (f, a) = ((j / 3) as f64, (j % 3) as f64);
                3000.0 * (f * 0.2 + a).sin() + 37.0 * (f * 1.7).cos()
            })
            .collect();
        let mut plain = vec![0i32; 3 * frames];
        let (m, predictor) = basis_column(&column, 9.0, (frames, 0), &mut plain).unwrap();
        let weight = |_: u32| 1.0;
        for (slope, same) in [(1e-9, true), (50.0, false)] {
            let mut models = vec![0i32; SERIES_MODEL_WORDS];
            fresh_words(&mut models);
            let mut series = vec![0i32; 3 * frames];
            let rdo = SeriesRdo {
                slope,
                weight: &weight,
                component: 1,
                models: &mut models,
            };
            let got = basis_column_rdo(&column, 9.0, (frames, 0), &mut series, rdo).unwrap();
            assert_eq!(got, (m, predictor));
            assert_eq!(series == plain, same, "slope {slope}");
            // The bits of the series' residuals with fresh models, in
            // coding order and context (FORMAT.md section 7), and the
            // squared error of its levels.
            let bits = |s: &[i32]| -> f64 {
                let mut table = vec![0i32; SERIES_MODEL_WORDS];
                fresh_words(&mut table);
                let mut total = 0.0;
                for axis in 0..3 {
                    let h: Vec<i32> = (0..frames).map(|f| s[3 * f + axis]).collect();
                    let mut recent = RecentMagnitudes::new();
                    for f in 0..frames {
                        let r = (i64::from(h[f]) - predictor.predict(&h, f)) as i32;
                        let ctx = MAGNITUDE_BUCKETS + recent.bucket();
                        let mut model =
                            SIntWords::of(&mut table[SERIES_RESIDUALS_AT..], ctx).unwrap();
                        let mut peek = PeekCost::default();
                        code_sint_in(&mut peek, &mut model, r);
                        total += f64::from(peek.bits);
                        code_sint_in(&mut Learn, &mut model, r);
                        recent.push(f == 0, r);
                    }
                }
                total
            };
            let error = |s: &[i32]| -> f64 {
                s.iter()
                    .zip(&column)
                    .map(|(&v, &c)| (c / f64::from(m) - f64::from(v)).powi(2))
                    .sum()
            };
            if !same {
                assert!(bits(&series) < bits(&plain));
                assert!(error(&series) > error(&plain));
                assert!(series
                    .iter()
                    .all(|&v| (v * m as i32).abs() <= MAX_BASIS_VALUE));
            }
        }
    }

    /// The slice solve gives nalgebra's `Cholesky::solve_mut` bit for bit
    /// (the files do not change with it), for orders on both sides of the
    /// eight-way dot's blocks, with one and many right-hand sides.
    #[test]
    fn cholesky_solve_is_nalgebras_bit_for_bit() {
        for n in [1usize, 2, 5, 8, 9, 16, 17, 21, 40] {
            for cols in [1usize, 3, 257] {
                let a = DMatrix::<f64>::from_fn(n + 3, n, |i, j| {
                    ((i * 131 + j * 71 + n) as f64 * 0.7345).sin() * (1.0 + j as f64)
                });
                let gram = a.transpose() * &a + DMatrix::<f64>::identity(n, n) * 1e-3;
                let b = DMatrix::<f64>::from_fn(n, cols, |i, j| {
                    ((i * 37 + j * 113) as f64 * 0.4123).cos() * 1e4
                });
                let ch = gram.clone().cholesky().expect("positive definite");
                let mut want = b.clone();
                ch.solve_mut(&mut want);
                let mut got = b.clone();
                cholesky_solve(ch.l_dirty(), &mut got);
                for (w, g) in want.iter().zip(got.iter()) {
                    assert_eq!(w.to_bits(), g.to_bits(), "order {n}, {cols} columns");
                }
            }
        }
    }

    /// Fuzz finding (roundtrip target, format 2): a basis step ratio that is
    /// NaN became a zero step multiplier, and the 16-bit clamp divided by it.
    #[test]
    fn quantize_survives_a_nan_basis_step() {
        let frames = 2;
        let pca = Pca {
            mean: vec![0.0; 3 * frames],
            basis: vec![vec![0.5; 3 * frames]],
            eigenvalues: vec![f64::INFINITY],
            frame_coords: Vec::new(),
        };
        let rows = vec![1.0; 3 * frames];
        for (coef_step, basis_factor) in [(f64::INFINITY, 1.0), (1.0, f64::NAN), (1e300, 0.0)] {
            let p = QuantParams {
                basis_size: 1,
                coef_step,
                basis_factor,
                mean_factor: 1.0,
                period: 0,
            };
            let q = quantize(&pca, &rows, frames, &p).expect("representable");
            assert!(q.basis_steps.iter().all(|&m| m >= 1), "{:?}", q.basis_steps);
            assert!(q.basis.iter().all(|b| b.abs() <= MAX_BASIS_VALUE));
        }
    }

    /// Rows reconstructed as the decoder does (FORMAT.md section 8).
    fn reconstruct(q: &QuantCluster, members: usize, dim: usize) -> Vec<f64> {
        let mut out = Vec::with_capacity(members * dim);
        for i in 0..members {
            for j in 0..dim {
                let mut acc = 0i32;
                for k in 0..q.n {
                    acc = acc.wrapping_add(q.coefs[i * q.n + k] * q.basis[j * q.n + k]);
                }
                let half = (1i32 << q.shift) >> 1;
                out.push(f64::from(
                    q.mean[j].wrapping_add(acc.wrapping_add(half) >> q.shift),
                ));
            }
        }
        out
    }

    fn rms(a: &[f64], b: &[f64]) -> f64 {
        (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
    }

    fn params(n: usize, step: f64) -> QuantParams {
        QuantParams {
            basis_size: n,
            coef_step: step,
            basis_factor: 1.0,
            mean_factor: 1.0,
            period: 0,
        }
    }

    /// Trajectories (grid units) of `members` vertices over `frames`
    /// frames: a static spread of `spread` grid units, `strong` motions of
    /// about `spread / 4` and `faint` ones from 1e-3 of the spread down
    /// (the morph-stress kind), each a random shape (three directions, one
    /// per axis) along a sine, from a fixed seed.
    fn rows(members: usize, frames: usize, spread: f64, strong: usize, faint: usize) -> Vec<f64> {
        let dim = 3 * frames;
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut modes: Vec<(Vec<f64>, Vec<f64>, f64)> = Vec::new();
        for m in 0..strong + faint {
            let amp = if m < strong {
                spread / 4.0
            } else {
                spread * 10f64.powi(-3 - (m - strong) as i32)
            };
            let shape: Vec<f64> = (0..members * 3).map(|_| rnd()).collect();
            let curve: Vec<f64> = (0..frames)
                .map(|f| (f as f64 * (0.3 + m as f64 * 0.17)).sin())
                .collect();
            modes.push((shape, curve, amp));
        }
        let base: Vec<f64> = (0..members * 3).map(|_| spread * (rnd() + 0.5)).collect();
        let mut out = vec![0.0; members * dim];
        for v in 0..members {
            for f in 0..frames {
                for a in 0..3 {
                    let mut x = base[v * 3 + a];
                    for (shape, curve, amp) in &modes {
                        x += amp * shape[v * 3 + a] * curve[f];
                    }
                    out[v * dim + 3 * f + a] = x.round();
                }
            }
        }
        out
    }

    /// [`round_i32`] is `round() as i32` on halves, near-halves, integers,
    /// the ends of the `i32` range and beyond, NaN and random values.
    #[test]
    fn round_i32_is_round_as_i32() {
        let mut cases: Vec<f64> = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            -1.5,
            2.5,
            -2.5,
            0.49999999999999994,
            -0.49999999999999994,
            4503599627370495.5,
            f64::from(i32::MAX),
            f64::from(i32::MAX) - 0.5,
            f64::from(i32::MAX) - 0.7,
            f64::from(i32::MIN),
            f64::from(i32::MIN) + 0.5,
            f64::from(i32::MIN) - 0.5,
            f64::from(i32::MIN) + 0.3,
            3e9,
            -3e9,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            f64::MIN_POSITIVE,
            1e-300,
        ];
        for i in -2000..2000 {
            let x = f64::from(i) * 0.5;
            cases.extend([x, x.next_up(), x.next_down()]);
        }
        let mut seed = 7u64;
        for _ in 0..20_000 {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let unit = (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            cases.push(unit * 10f64.powi((seed % 12) as i32));
        }
        for x in cases {
            assert_eq!(round_i32(x), x.round() as i32, "{x:e}");
        }
    }

    /// The packed basis widths and the worst-case reconstruction sum, from
    /// each column's extremes, are what every value gives (a basis value
    /// over its step, one by one; each component's largest magnitudes), on
    /// clusters with negative and positive values at several steps, shifts
    /// and basis sizes, and with no component.
    #[test]
    fn basis_widths_and_worst_sums_follow_every_value() {
        let (members, frames) = (120, 16);
        let dim = 3 * frames;
        let r = rows(members, frames, 3e5, 4, 2);
        let pca = Pca::fit(&r, dim, 30);
        let mut cases = 0;
        for n in [0usize, 1, 5, 14] {
            for step in [0.7, 9.0, 300.0, 5e3] {
                let q = quantize(&pca, &r, frames, &params(n, step)).expect("representable");
                let rows_of = 3 * frames;
                let bits: usize = (0..q.n)
                    .map(|k| {
                        let m = q.basis_steps[k] as i32;
                        value_width((0..rows_of).map(|j| q.basis[j * q.n + k] / m)) as usize
                    })
                    .sum();
                assert_eq!(q.packed_basis_words(frames), packed_words(rows_of, bits));
                let mut coef = vec![0i64; q.n];
                let mut basis = vec![0i64; q.n];
                for (i, &c) in q.coefs.iter().enumerate() {
                    coef[i % q.n] = coef[i % q.n].max(i64::from(c).abs());
                }
                for (i, &b) in q.basis.iter().enumerate() {
                    basis[i % q.n] = basis[i % q.n].max(i64::from(b).abs());
                }
                let sum: i64 = coef.iter().zip(&basis).map(|(c, b)| c * b).sum();
                let want = if q.n == 0 {
                    0
                } else {
                    sum + (1i64 << q.shift >> 1)
                };
                assert_eq!(q.worst_sum(), want, "n {n}, step {step}");
                if q.n > 0 {
                    assert!(q.basis.iter().any(|&b| b < 0) && q.basis.iter().any(|&b| b > 0));
                    cases += 1;
                }
            }
        }
        assert_eq!(cases, 12);
    }

    /// The MorphStressTest collapse: a step far finer than 16-bit
    /// coefficients can hold used to clamp every large coefficient at
    /// +-32767 and reconstruct a blob. The quantiser now takes the finest
    /// step that holds them and reconstructs the rows to within it.
    #[test]
    fn a_step_too_fine_for_16_bits_is_coarsened_not_clamped() {
        let (members, frames) = (300, 20);
        let dim = 3 * frames;
        let r = rows(members, frames, 1e6, 6, 4);
        let pca = Pca::fit(&r, dim, 64);
        // Every direction: 3 static, 3 per motion.
        let n = 33;
        let q = quantize(&pca, &r, frames, &params(n, 0.05)).expect("representable");
        assert!(q.coefs.iter().all(|c| c.abs() <= MAX_COEF));
        assert!(q.basis.iter().all(|b| b.abs() <= MAX_BASIS_VALUE));
        // The step used holds the largest coefficient, and no finer one would.
        let largest = (0..members)
            .flat_map(|i| (0..n).map(move |k| (i, k)))
            .map(|(i, k)| {
                (0..dim)
                    .map(|j| (r[i * dim + j] - pca.mean[j]) * pca.basis[k][j])
                    .sum::<f64>()
                    .abs()
            })
            .fold(0.0f64, f64::max);
        assert!(
            q.coef_step >= largest / f64::from(MAX_COEF) * 0.99,
            "{}",
            q.coef_step
        );
        assert!(
            q.coef_step <= largest / f64::from(MAX_COEF) * 1.01,
            "{}",
            q.coef_step
        );
        // Reconstructed to about the step (not a collapse of the spread).
        let err = rms(&reconstruct(&q, members, dim), &r);
        assert!(
            err < q.coef_step,
            "rms {err} grid units at step {}",
            q.coef_step
        );
        // A step that fits is used as asked.
        let coarse = quantize(&pca, &r, frames, &params(n, 4.0 * q.coef_step)).unwrap();
        assert_eq!(coarse.coef_step, 4.0 * q.coef_step);
    }

    /// Components with no energy at all (a rank-deficient cluster: the
    /// clip-24fps case) quantise to empty or coarse columns; their
    /// coefficients must not spoil the others' (they did, when the normal
    /// equations' Cholesky failed and plain projections were used).
    #[test]
    fn empty_components_do_not_spoil_the_others() {
        let (members, frames) = (200, 30);
        let dim = 3 * frames;
        // 18 directions (3 static, 3 for each of 5 motions), and beyond
        // them only the rounding to whole grid units.
        let r = rows(members, frames, 4e5, 5, 0);
        let pca = Pca::fit(&r, dim, 40);
        assert!(pca.basis.len() >= 26);
        assert!(pca.eigenvalues[18] < 1e-9 * pca.eigenvalues[17]);
        let step = 40.0;
        let err = |n: usize| {
            let q = quantize(&pca, &r, frames, &params(n, step)).expect("representable");
            rms(&reconstruct(&q, members, dim), &r)
        };
        let (kept, padded) = (err(18), err(26));
        assert!(padded <= kept * 1.05, "18 components: {kept}, 26: {padded}");
    }

    /// Values that no step and shift put in 16-bit values and 32-bit sums
    /// are refused, not wrapped.
    #[test]
    fn what_the_format_cannot_hold_is_refused() {
        let frames = 1;
        let pca = Pca {
            mean: vec![0.0; 3],
            basis: vec![
                vec![1.0, 0.0, 0.0],
                vec![0.0, 1.0, 0.0],
                vec![0.0, 0.0, 1.0],
            ],
            eigenvalues: vec![1e30, 1e30, 1e30],
            frame_coords: Vec::new(),
        };
        // Coefficients of 1e12 on unit vectors need a step of 3e7, whose
        // basis values (3e7 at shift 0) do not fit 16 bits.
        let rows = vec![1e12, -1e12, 1e12, -1e12, 1e12, -1e12];
        assert_eq!(
            quantize(&pca, &rows, frames, &params(3, 1.0)).err(),
            Some(Unrepresentable)
        );
    }
}
