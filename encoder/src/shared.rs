//! The shared model of a file of temporal segments (format 6, FORMAT.md
//! section 1.1): one clustering and one set of coefficients for every
//! segment, stored once, and per segment only its bases and means.
//!
//! Segments coded on their own pay every vertex's coefficients again, so a
//! long animation cut into segments was larger than one PCA over all its
//! frames. Here the clustering and coefficients come from one encode of a
//! subsample of frames spread over the whole animation ([`SharedModel::fit`]);
//! each segment then solves its basis rows by least squares against those
//! fixed, dequantised coefficients. A basis row is the fit of one frame
//! alone, so the error does not grow toward a segment's ends (no pops at
//! borders), and the fit is at least as good as any basis sharing the
//! coefficients (one PCA's, cut to the segment, is one of them).
//!
//! The rate control is the file's: each segment is quantised at a few
//! basis step factors and measured by decoding it, and the factors are
//! chosen across segments at one Lagrangian slope so that the squared error
//! of the file stays within the target's budget (KG is one square root of
//! sums over frames, FORMAT.md and [`crate::metrics`]).

use crate::bitstream::{bases, container};
use crate::decode::for_each_batch;
use crate::error::EncodeError;
use crate::metrics::ErrorSums;
use crate::quantize::{basis_column, mean_step, quantized_mean, QuantCluster};
use dymesh_decoder::codec::format::{Chunk, Header, CHUNK_COUNT};
use dymesh_decoder::codec::series::MAX_BASIS_VALUE;
use dymesh_decoder::{Decoder, Info};
use nalgebra::DMatrix;
use rayon::prelude::*;

/// How many basis step factors each segment is tried at (relative to the
/// rate-distortion ratio of [`crate::quantize::QuantParams::basis_factor`]
/// 1): from a factor two finer to eight coarser, in steps of `2^(1/4)`, so
/// that the choice across segments can spend the error budget closely.
pub const FACTOR_COUNT: usize = 17;

/// Factor `i` of the [`FACTOR_COUNT`] tried: `2^(i/4 - 1)`.
pub fn factor(i: usize) -> f64 {
    (i as f64 / 4.0 - 1.0).exp2()
}

/// One cluster of the shared model.
struct SharedCluster {
    /// Its reconstruction shift.
    shift: u32,
    /// Its basis size.
    n: usize,
    /// Its members: indices of input vertices (the trajectories read).
    members: Vec<u32>,
    /// Their coefficients, `n` per member in member order (as decoded).
    coefs: Vec<i32>,
    /// The coefficients as an `members x n` matrix.
    matrix: DMatrix<f64>,
    /// `(C^T C)^+`: what turns the products `C^T X` into the least-squares
    /// basis rows.
    solve: DMatrix<f64>,
    /// `(A^T A)^+` for `A = [1 C]`: what gives the mean trajectory fitted
    /// jointly with the basis. The coefficients of a PCA sum to zero over
    /// its geometry vertices, not over the output vertices measured (welded
    /// copies count again), so the plain average of the members would leave
    /// an offset no basis row can take up.
    solve_mean: DMatrix<f64>,
    /// Per component, `sqrt(sum_v C_vk^2)`: its energy in coefficient units.
    norms: Vec<f64>,
    /// Per component, `sum_v C_vk`: what a mean's change moves `C^T X` by.
    sums: Vec<f64>,
}

/// The clustering and coefficients every segment of a file shares, as the
/// decoder holds them, with what fitting a segment against them needs.
pub struct SharedModel {
    /// A file of one segment (the subsample's): its header and global
    /// chunks are the file's, its CLUS and COEF the shared chunks.
    file: Vec<u8>,
    header: Header,
    clusters: Vec<SharedCluster>,
    /// The coefficient step (grid units) the subsample was encoded at.
    sigma: f64,
}

/// One segment fitted against the shared model at one step factor.
#[derive(Debug, Clone)]
pub struct Fitted {
    /// Its BASI chunk.
    pub basi: Vec<u8>,
    /// Its MEAN chunk.
    pub mean: Vec<u8>,
    /// Words of its bit-packed bases.
    pub basis_words: u32,
    /// Its squared error (world units squared, summed over its frames'
    /// coordinates), measured by decoding it.
    pub squared_error: f64,
}

impl Fitted {
    /// Bytes it adds to the file.
    pub fn bytes(&self) -> usize {
        self.basi.len() + self.mean.len()
    }
}

impl SharedModel {
    /// The shared model of a file of one segment (`file`, the subsample
    /// encoded at coefficient step `sigma`): its clusters, shifts and
    /// coefficients as the decoder reads them. `order` maps output to input
    /// vertices for a file that does not keep the order.
    pub fn fit(
        file: Vec<u8>,
        order: Option<&[u32]>,
        sigma: f64,
    ) -> Result<SharedModel, EncodeError> {
        let header = Info::parse(&file)?;
        let mut work = vec![0i32; header.work_words()];
        let mut clusters = {
            let dec = Decoder::new(&file, &mut work)?;
            let mut clusters: Vec<SharedCluster> = (0..header.cluster_count)
                .filter_map(|c| dec.cluster(c))
                .map(|c| SharedCluster {
                    shift: c.shift(),
                    n: c.basis_size() as usize,
                    members: Vec::new(),
                    coefs: Vec::new(),
                    matrix: DMatrix::zeros(0, 0),
                    solve: DMatrix::zeros(0, 0),
                    solve_mean: DMatrix::zeros(0, 0),
                    norms: Vec::new(),
                    sums: Vec::new(),
                })
                .collect();
            dec.for_each_vertex(|output, c, coefs| {
                let cluster = &mut clusters[c as usize];
                cluster
                    .members
                    .push(order.map_or(output, |o| o[output as usize]));
                cluster.coefs.extend_from_slice(coefs);
            });
            clusters
        };
        for c in &mut clusters {
            let m = c.members.len();
            c.matrix = DMatrix::from_fn(m, c.n, |i, k| f64::from(c.coefs[i * c.n + k]));
            let gram = c.matrix.tr_mul(&c.matrix);
            c.norms = (0..c.n).map(|k| gram[(k, k)].sqrt()).collect();
            c.sums = (0..c.n).map(|k| c.matrix.column(k).sum()).collect();
            c.solve = pseudo_inverse(gram);
            let a = DMatrix::from_fn(
                m,
                c.n + 1,
                |i, k| {
                    if k == 0 {
                        1.0
                    } else {
                        c.matrix[(i, k - 1)]
                    }
                },
            );
            c.solve_mean = pseudo_inverse(a.tr_mul(&a));
        }
        Ok(SharedModel {
            file,
            header,
            clusters,
            sigma,
        })
    }

    /// The shared CLUS and COEF chunks.
    pub fn chunks(&self) -> (&[u8], &[u8]) {
        (self.chunk(Chunk::Clus), self.chunk(Chunk::Coef))
    }

    /// The file's header (the subsample's: grid, mesh, counts of the shared
    /// model).
    pub fn header(&self) -> &Header {
        &self.header
    }

    /// Chunk `c` of the subsample's file.
    pub fn chunk(&self, c: Chunk) -> &[u8] {
        let e = &self.header.chunks[c.index()];
        &self.file[e.offset as usize..][..e.length as usize]
    }

    /// Fits the segment whose frames are `frames` (`f32` positions, input
    /// vertex order, frame-major) at every [`factor`]: its
    /// means, its least-squares basis rows, quantised and coded, each
    /// measured by decoding (in [`factor`] order). `None` for a factor at which a basis value or
    /// a reconstruction sum does not fit the format (the shift is the
    /// shared model's), or a segment too short for the shared basis sizes.
    pub fn fit_segment(
        &self,
        frames: &[f32],
        order: Option<&[u32]>,
    ) -> Result<Vec<Option<Fitted>>, EncodeError> {
        let v = self.header.vertex_count as usize;
        let f = frames.len() / (3 * v).max(1);
        if f == 0 || self.header.max_basis as usize > 3 * f {
            return Ok(vec![None; FACTOR_COUNT]);
        }
        let (origin, step) = (self.header.grid_origin, f64::from(self.header.grid_step));
        let dim = 3 * f;
        // The segment's own period, for its series' lag (format 7).
        let period = crate::prepare::period_of(frames, v, 0..f);
        // Per cluster: the members' mean trajectory (grid units) and the
        // products `C^T X` of the coefficients with the trajectories, from
        // which each factor's basis rows follow once its mean is quantised.
        let fits: Vec<(Vec<f64>, DMatrix<f64>)> = self
            .clusters
            .par_iter()
            .map(|c| {
                let m = c.members.len();
                let x = DMatrix::from_fn(m, dim, |i, j| {
                    let (frame, axis) = (j / 3, j % 3);
                    let p = frames[(frame * v + c.members[i] as usize) * 3 + axis];
                    (f64::from(p) - f64::from(origin[axis])) / step
                });
                let products = c.matrix.tr_mul(&x);
                // The mean of the joint fit `X ~ 1 m^T + C B^T`: row 0 of
                // `(A^T A)^+ A^T X`, `A^T X` being the column sums over the
                // products.
                let sums = x.row_sum();
                let first = c.solve_mean.row(0);
                let mean: Vec<f64> = (0..dim)
                    .map(|j| {
                        first[0] * sums[j]
                            + (0..c.n)
                                .map(|k| first[k + 1] * products[(k, j)])
                                .sum::<f64>()
                    })
                    .collect();
                (mean, products)
            })
            .collect();
        (0..FACTOR_COUNT)
            .into_par_iter()
            .map(|i| {
                let g = factor(i);
                let mut quantized = Vec::with_capacity(self.clusters.len());
                for (c, (mean, products)) in self.clusters.iter().zip(&fits) {
                    match self.quantize(c, mean, products, (f, period), g) {
                        Some(q) => quantized.push(q),
                        None => return Ok(None),
                    }
                }
                let (basi, mean) = bases::chunks(&quantized, f);
                let basis_words: usize = quantized.iter().map(|q| q.packed_basis_words(f)).sum();
                let basis_words = u32::try_from(basis_words).map_err(|_| internal())?;
                let file = self.segment_file(f as u32, basis_words, &basi, &mean);
                let mut sums = ErrorSums::default();
                for_each_batch(&file, order, None, |range, decoded| {
                    let per_frame = 3 * v;
                    sums.add(
                        &frames[range.start * per_frame..range.end * per_frame],
                        decoded,
                    );
                    Ok::<(), EncodeError>(())
                })?;
                let kg = sums.report(1.0, 1.0).kg_percent / 100.0;
                Ok(Some(Fitted {
                    basi,
                    mean,
                    basis_words,
                    squared_error: kg * kg,
                }))
            })
            .collect()
    }

    /// Cluster `c` of a segment of `f` frames (repeating every `period`, or
    /// 0) quantised at step factor `g`:
    /// the mean on its step, then the basis rows fitted to the trajectories
    /// minus that mean (from `products`, `C^T X` in grid units) and put on
    /// the shared shift.
    fn quantize(
        &self,
        c: &SharedCluster,
        mean: &[f64],
        products: &DMatrix<f64>,
        (f, period): (usize, usize),
        g: f64,
    ) -> Option<QuantCluster> {
        let dim = 3 * f;
        let mstep = mean_step(g, self.sigma, c.members.len());
        let (mean_q, mean_predictor) = quantized_mean(mean, mstep, (f, period)).ok()?;
        // `C^T (X - 1 m^T) = C^T X - (C^T 1) m^T`.
        let mut centred = products.clone();
        for (k, &sum) in c.sums.iter().enumerate() {
            for (j, &m) in mean_q.iter().enumerate() {
                centred[(k, j)] -= sum * f64::from(m);
            }
        }
        // n x dim: row k is component k's basis over the segment's rows.
        let rows = &c.solve * centred;
        let scale = f64::from(c.shift).exp2();
        let mut basis = vec![0i32; dim * c.n];
        let mut basis_steps = Vec::with_capacity(c.n);
        let mut basis_predictors = Vec::with_capacity(c.n);
        let mut column = vec![0f64; dim];
        let mut series = vec![0i32; dim];
        for k in 0..c.n {
            // The shift is the subsample's, chosen so that its largest
            // basis value just fits 16 bits; a segment's least-squares rows
            // may pass that by a little (chicken played forward then
            // backward: 32,884 against 32,767), which failed every factor
            // and sent the whole file to independent segments. Saturated,
            // the value costs a little error, which the decode below
            // measures with the rest.
            let limit = f64::from(MAX_BASIS_VALUE);
            for (j, x) in column.iter_mut().enumerate() {
                *x = (rows[(k, j)] * scale).clamp(-limit, limit);
            }
            // `basis_factor * sigma * scale / sqrt(lambda)` of
            // `quantize_with_shift`, with the coefficients in their own
            // units: `lambda = sigma^2 sum_v C_vk^2`, `scale = sigma 2^S`.
            let raw = g * self.sigma * scale / c.norms[k].max(1e-12);
            let (m, predictor) = basis_column(&column, raw, (f, period), &mut series).ok()?;
            for (j, s) in series.iter().enumerate() {
                basis[j * c.n + k] = s * m as i32;
            }
            basis_steps.push(m);
            basis_predictors.push(predictor);
        }
        let q = QuantCluster {
            n: c.n,
            shift: c.shift,
            coef_step: self.sigma,
            mean_step: mstep,
            mean_predictor,
            mean: mean_q,
            basis_steps,
            basis_predictors,
            basis,
            coefs: c.coefs.clone(),
        };
        (q.worst_sum() <= i64::from(i32::MAX)).then_some(q)
    }

    /// A file of one segment of `frames` frames: the shared model with
    /// these BASI and MEAN chunks (what a segment is measured with).
    fn segment_file(&self, frames: u32, basis_words: u32, basi: &[u8], mean: &[u8]) -> Vec<u8> {
        let mut h = self.header;
        h.frame_count = frames;
        h.basis_words = basis_words;
        let mut chunks: [Vec<u8>; CHUNK_COUNT] = Default::default();
        for c in Chunk::ALL {
            chunks[c.index()] = match c {
                Chunk::Basi => basi.to_vec(),
                Chunk::Mean => mean.to_vec(),
                _ => self.chunk(c).to_vec(),
            };
        }
        container::write(&h, &chunks)
    }
}

/// The factor index each segment takes: the fewest bytes whose squared
/// errors sum to at most `budget`, from one Lagrangian slope (each segment
/// the candidate of least `bytes + slope * error`), or `None` if even the
/// least error of every segment passes it.
pub fn allocate(candidates: &[Vec<Option<Fitted>>], budget: f64) -> Option<Vec<usize>> {
    let pick = |slope: f64| -> Option<(Vec<usize>, f64, usize)> {
        let mut choice = Vec::with_capacity(candidates.len());
        let (mut error, mut bytes) = (0.0, 0usize);
        for seg in candidates {
            let (i, c) = seg
                .iter()
                .enumerate()
                .filter_map(|(i, c)| c.as_ref().map(|c| (i, c)))
                .min_by(|(_, a), (_, b)| {
                    let cost = |c: &Fitted| c.bytes() as f64 + slope * c.squared_error;
                    cost(a).total_cmp(&cost(b))
                })?;
            choice.push(i);
            error += c.squared_error;
            bytes += c.bytes();
        }
        Some((choice, error, bytes))
    };
    // The slope that buys error at any price first: if that fails, nothing
    // meets the budget.
    let finest = pick(f64::MAX / 4.0)?;
    if finest.1 > budget {
        return None;
    }
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    let mut best = finest;
    // Grow `hi` until it meets the budget, then bisect the slope (in the
    // log domain: errors and bytes span orders of magnitude).
    while pick(hi).is_some_and(|p| p.1 > budget) && hi < f64::MAX / 16.0 {
        lo = hi;
        hi *= 16.0;
    }
    for _ in 0..60 {
        let mid = if lo == 0.0 {
            hi / 2.0
        } else {
            (lo * hi).sqrt()
        };
        match pick(mid) {
            Some(p) if p.1 <= budget => {
                if p.2 <= best.2 {
                    best = p.clone();
                }
                hi = mid;
            }
            _ => lo = mid,
        }
    }
    if let Some(p) = pick(hi).filter(|p| p.1 <= budget && p.2 <= best.2) {
        best = p;
    }
    // One slope leaves budget where the candidates are coarse; spend it
    // greedily, each time on the move to a coarser factor that saves the
    // most bytes per error added.
    let (mut choice, mut error) = (best.0, best.1);
    loop {
        let mut best_move: Option<(usize, usize, f64, f64)> = None;
        for (s, seg) in candidates.iter().enumerate() {
            let Some(now) = seg[choice[s]].as_ref() else {
                continue;
            };
            for (i, c) in seg.iter().enumerate().skip(choice[s] + 1) {
                let Some(c) = c else { continue };
                let added = c.squared_error - now.squared_error;
                let saved = now.bytes() as f64 - c.bytes() as f64;
                if saved <= 0.0 || error + added.max(0.0) > budget {
                    continue;
                }
                let gain = saved / added.max(1e-300);
                if best_move.is_none_or(|m| gain > m.3) {
                    best_move = Some((s, i, added, gain));
                }
            }
        }
        let Some((s, i, added, _)) = best_move else {
            break;
        };
        choice[s] = i;
        error += added;
    }
    Some(choice)
}

/// `(C^T C)^+` for a Gram matrix: the inverse where it is well
/// conditioned, otherwise the pseudo-inverse (a component whose
/// coefficients are all zero gets no basis).
fn pseudo_inverse(gram: DMatrix<f64>) -> DMatrix<f64> {
    let eig = nalgebra::SymmetricEigen::new(gram);
    let top = eig.eigenvalues.iter().fold(0.0f64, |m, x| m.max(*x));
    let inverse =
        DMatrix::from_diagonal(&eig.eigenvalues.map(
            |l| {
                if l > 1e-12 * top {
                    1.0 / l
                } else {
                    0.0
                }
            },
        ));
    &eig.eigenvectors * inverse * eig.eigenvectors.transpose()
}

fn internal() -> EncodeError {
    EncodeError::Internal(dymesh_decoder::Error::InvalidHeader)
}
