//! k-subspace refinement of a clustering (beyond the thesis): takes a
//! [`Model`] with the basis sizes and coefficient step of an encoding, and
//! gives new labels, each vertex in the cluster whose subspace codes its
//! trajectory cheapest.

use crate::cluster;
use crate::model::Model;
use crate::timing::Stage;
use nalgebra::DMatrix;
use rayon::prelude::*;

/// k-subspace refinement (beyond the thesis): moves each vertex to the
/// cluster whose PCA subspace, with the basis sizes `sizes` of an
/// encoding at coefficient step `step`, reconstructs its trajectory with
/// the smallest residual energy plus the price of its coefficients
/// (`REFINE_PRICE * N_c * step^2`, the distortion-equivalent of coding
/// `N_c` coefficients). A vertex stays unless the move gains 10%; the
/// result is repaired like any clustering.
pub fn refine(model: &Model, sizes: &[usize], step: f64, small_part: usize) -> Vec<u32> {
    let prep = model.prepared();
    prep.clock.timed(Stage::Clustering, || {
        const REFINE_PRICE: f64 = 2.0;
        let labels = model.labels();
        let dim = 3 * prep.anim.frame_count;
        let gmean = &prep.global.mean;
        // Every cluster's residual energy comes from one matrix product per
        // block of vertices: the trajectories centred on the global mean
        // times [the clusters' kept basis vectors | the clusters' mean
        // offsets from the global mean]. With `x = t - global mean` and
        // `o_c = mean_c - global mean`: `|t - mean_c|^2 = |x|^2 - 2 x.o_c +
        // |o_c|^2` and the coefficient on `b` is `x.b - o_c.b`.
        let sizes: Vec<usize> = model
            .pcas()
            .iter()
            .zip(sizes)
            .map(|(p, &n)| n.min(p.basis.len()))
            .collect();
        let k = model.pcas().len();
        let starts: Vec<usize> = sizes
            .iter()
            .scan(0usize, |acc, &n| {
                let s = *acc;
                *acc += n;
                Some(s)
            })
            .collect();
        let kept: usize = sizes.iter().sum();
        let ncols = kept + k;
        let offsets: Vec<Vec<f64>> = model
            .pcas()
            .iter()
            .map(|p| p.mean.iter().zip(gmean).map(|(m, g)| m - g).collect())
            .collect();
        let mut cols = DMatrix::<f64>::zeros(dim, ncols);
        // Per cluster: |o_c|^2 and o_c.b for each kept basis vector b.
        let mut offset_norm = vec![0.0; k];
        let mut offset_proj = vec![0.0; kept];
        for (c, p) in model.pcas().iter().enumerate() {
            for (j, b) in p.basis.iter().take(sizes[c]).enumerate() {
                cols.column_mut(starts[c] + j).copy_from_slice(b);
                offset_proj[starts[c] + j] = offsets[c].iter().zip(b).map(|(o, x)| o * x).sum();
            }
            cols.column_mut(kept + c).copy_from_slice(&offsets[c]);
            offset_norm[c] = offsets[c].iter().map(|o| o * o).sum();
        }
        const BLOCK: usize = 256;
        let mut out = vec![0u32; prep.anim.vertex_count];
        out.par_chunks_mut(BLOCK)
            .zip(prep.trajectories.par_chunks(BLOCK * dim))
            .zip(labels.par_chunks(BLOCK))
            .for_each(|((out, traj), labels)| {
                let rows = labels.len();
                let centred = DMatrix::from_fn(rows, dim, |i, j| traj[i * dim + j] - gmean[j]);
                let product = &centred * &cols;
                for i in 0..rows {
                    let x2: f64 = centred.row(i).iter().map(|x| x * x).sum();
                    let mut best = (f64::INFINITY, labels[i]);
                    for c in 0..k {
                        let mut e = x2 - 2.0 * product[(i, kept + c)] + offset_norm[c];
                        for j in starts[c]..starts[c] + sizes[c] {
                            let cf = product[(i, j)] - offset_proj[j];
                            e -= cf * cf;
                        }
                        let mut cost = e.max(0.0) + REFINE_PRICE * sizes[c] as f64 * step * step;
                        if c as u32 == labels[i] {
                            cost *= 0.9;
                        }
                        if cost < best.0 {
                            best = (cost, c as u32);
                        }
                    }
                    out[i] = best.1;
                }
            });
        cluster::repair(
            &mut out,
            prep.anim.vertex_count,
            &prep.anim.triangles,
            small_part,
        );
        out
    })
}
