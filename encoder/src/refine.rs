//! k-subspace refinement of a clustering (beyond the thesis): takes a
//! [`Model`] with the basis sizes and coefficient step of an encoding, and
//! gives new labels, each vertex in the cluster whose subspace codes its
//! trajectory cheapest.

use crate::cluster;
use crate::model::Model;
use crate::timing::Stage;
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
        let sizes: Vec<usize> = model
            .pcas()
            .iter()
            .zip(sizes)
            .map(|(p, &n)| n.min(p.basis.len()))
            .collect();
        let k = model.pcas().len();
        let labels = model.labels();
        let chosen = residual_energies(model, &sizes, |first, energies| {
            energies
                .chunks_exact(k)
                .zip(&labels[first..])
                .map(|(energies, &label)| {
                    let mut best = (f64::INFINITY, label);
                    for (c, (&e, &n)) in energies.iter().zip(&sizes).enumerate() {
                        let mut cost = e.max(0.0) + REFINE_PRICE * n as f64 * step * step;
                        if c as u32 == label {
                            cost *= 0.9;
                        }
                        if cost < best.0 {
                            best = (cost, c as u32);
                        }
                    }
                    best.1
                })
                .collect::<Vec<u32>>()
        });
        let mut out: Vec<u32> = chosen.concat();
        cluster::repair(
            &mut out,
            prep.anim.vertex_count,
            &prep.anim.triangles,
            small_part,
        );
        out
    })
}

/// Each trajectory's residual energy in each cluster's subspace (the
/// cluster's mean and its first `sizes[c]` basis vectors, `sizes[c]` at
/// most the cluster's basis) over all the prepared frames (those a
/// temporal segment is fitted on too: the PCAs the refinement compares
/// with are fitted on all of them), block by block of vertices (in
/// parallel): `per_block(first vertex, energies row-major rows x K)`, its
/// results in block order.
///
/// Two matrix products per block of vertices. With `x = t - global mean`
/// and `o_c = mean_c - global mean`: `|t - mean_c|^2 = |x|^2 - 2 x.o_c +
/// |o_c|^2`, with `x.o_c` from the trajectories (a cluster's mean is its
/// members' exact mean, not in the global subspace), and the coefficient
/// on `b` is `x.b - o_c.b`. A cluster's basis lies in the global subspace
/// (`b = frame * w`, [`crate::pca::Pca::frame_coords`]), so `x.b = y.w`
/// from the trajectory's `r` coordinates `y = frame^T x`
/// ([`Prepared::coords`](crate::prepare::Prepared)) instead of its `3F`
/// values: the same to rounding, at `r / 3F` of the cost (469 of 1200
/// values for chicken).
fn residual_energies<T: Send>(
    model: &Model,
    sizes: &[usize],
    per_block: impl Fn(usize, &[f64]) -> T + Sync,
) -> Vec<T> {
    let prep = model.prepared();
    let dim = 3 * prep.anim.frame_count;
    let r = prep.subspace_rank();
    let gmean = &prep.global.mean;
    let pcas = model.pcas();
    let k = pcas.len();
    let starts: Vec<usize> = sizes
        .iter()
        .scan(0usize, |acc, &n| {
            let s = *acc;
            *acc += n;
            Some(s)
        })
        .collect();
    let kept: usize = sizes.iter().sum();
    // The clusters' mean offsets, `dim x k` column-major.
    let offsets: Vec<f64> = pcas
        .iter()
        .flat_map(|p| p.mean.iter().zip(gmean).map(|(m, g)| m - g))
        .collect();
    // The kept basis vectors' coordinates in the subspace, `r x kept`
    // column-major.
    let mut weights = vec![0.0; r * kept];
    // Per cluster: |o_c|^2 and o_c.b for each kept basis vector b.
    let mut offset_norm = vec![0.0; k];
    let mut offset_proj = vec![0.0; kept];
    for (c, p) in pcas.iter().enumerate() {
        let o = &offsets[c * dim..(c + 1) * dim];
        for (j, b) in p.basis.iter().take(sizes[c]).enumerate() {
            let col = &mut weights[(starts[c] + j) * r..(starts[c] + j + 1) * r];
            match p.frame_coords.get(j) {
                Some(w) => col.copy_from_slice(w),
                // A basis not solved in the subspace (the one-cluster
                // model's global PCA, whose single cluster needs no costs to
                // choose) is projected on it.
                None => {
                    for (q, w) in col.iter_mut().enumerate() {
                        *w = prep.frame.column(q).iter().zip(b).map(|(f, x)| f * x).sum();
                    }
                }
            }
            offset_proj[starts[c] + j] = o.iter().zip(b).map(|(o, x)| o * x).sum();
        }
        offset_norm[c] = o.iter().map(|o| o * o).sum();
    }
    const BLOCK: usize = 256;
    let v = prep.anim.vertex_count;
    (0..v.div_ceil(BLOCK))
        .into_par_iter()
        .map(|block| {
            let first = block * BLOCK;
            let rows = BLOCK.min(v - first);
            let mut out = vec![0.0; rows * k];
            let traj = &prep.trajectories[first * dim..(first + rows) * dim];
            let coords = &prep.coords[first * r..(first + rows) * r];
            let mut centred = vec![0.0; rows * dim];
            for (x, t) in centred.chunks_exact_mut(dim).zip(traj.chunks_exact(dim)) {
                for ((x, t), g) in x.iter_mut().zip(t).zip(gmean) {
                    *x = t - g;
                }
            }
            // `k x rows` and `kept x rows`: one column per vertex.
            let dots = crate::matmul::product_tn(&offsets, dim, k, &centred, rows);
            let coefs = crate::matmul::product_tn(&weights, r, kept, coords, rows);
            for (i, out) in out.chunks_exact_mut(k).enumerate() {
                // `|x|^2` (`x = t - mean`, summed in order): the same for
                // every model, summed once by the preparation.
                let x2 = prep.centred_energy[first + i];
                for (c, e) in out.iter_mut().enumerate() {
                    *e = x2 - 2.0 * dots[(c, i)] + offset_norm[c];
                    for j in starts[c]..starts[c] + sizes[c] {
                        let cf = coefs[(j, i)] - offset_proj[j];
                        *e -= cf * cf;
                    }
                }
            }
            per_block(first, &out)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::animation::Animation;
    use crate::options::Options;
    use crate::prepare::Prepared;

    /// A wavy `n x n` grid over `frames` frames, each row of vertices
    /// moving with its own phase, so that the motion spans many
    /// components (the global subspace leaves some out).
    fn animation(n: usize, frames: usize) -> Animation {
        let mut positions = Vec::with_capacity(n * n * frames * 3);
        for f in 0..frames {
            let t = f as f32 * 0.11;
            for j in 0..n {
                for i in 0..n {
                    let (x, y) = (i as f32 / n as f32, j as f32 / n as f32);
                    let z = 0.2 * (3.0 * x + t * (1.0 + y)).sin() * (2.0 * y - 0.5 * t).cos()
                        + 0.01 * (17.0 * x * y + 5.0 * t).sin();
                    positions.extend([x + 0.1 * (t + 4.0 * y).sin(), y, z]);
                }
            }
        }
        Animation {
            vertex_count: n * n,
            frame_count: frames,
            positions,
            triangles: crate::test_util::grid_triangles(n, n, 0),
            ..Default::default()
        }
    }

    /// The residual energies of the full trajectories: `|t - mean_c|^2`
    /// less the squared coefficients on the kept basis vectors, row-major
    /// `V x K`, with a scale of each (for the rounding allowed).
    fn full_energies(model: &Model, sizes: &[usize]) -> (Vec<f64>, Vec<f64>) {
        let prep = model.prepared();
        let dim = 3 * prep.anim.frame_count;
        let (mut energies, mut scales) = (Vec::new(), Vec::new());
        for traj in prep.trajectories.chunks_exact(dim) {
            for (c, p) in model.pcas().iter().enumerate() {
                let d: Vec<f64> = traj.iter().zip(&p.mean).map(|(x, m)| x - m).collect();
                let mut e: f64 = d.iter().map(|x| x * x).sum();
                scales.push(e + 1e-6 * traj.iter().map(|x| x * x).sum::<f64>());
                for b in &p.basis[..sizes[c]] {
                    let cf: f64 = d.iter().zip(b).map(|(x, y)| x * y).sum();
                    e -= cf * cf;
                }
                energies.push(e);
            }
        }
        (energies, scales)
    }

    fn clamped(model: &Model, sizes: &[usize]) -> Vec<usize> {
        model
            .pcas()
            .iter()
            .zip(sizes)
            .map(|(p, &n)| n.min(p.basis.len()))
            .collect()
    }

    /// The residual energies from the subspace coordinates are those of the
    /// full trajectories, to rounding.
    #[test]
    fn subspace_residuals_are_the_full_ones() {
        let anim = animation(14, 30);
        let prep = Prepared::new(&anim, &Options::default()).unwrap();
        let v = prep.anim.vertex_count;
        let dim = 3 * prep.anim.frame_count;
        // The subspace leaves some of the motion out.
        assert!(prep.subspace_rank() < dim.min(v));
        // Three bands of rows.
        let labels: Vec<u32> = (0..v).map(|i| (3 * i / v) as u32).collect();
        let model = Model::new(&prep, labels);
        assert_eq!(model.pcas().len(), 3);
        for sizes in [[0, 0, 0], [1, 4, 2], [6, 6, 6]] {
            let sizes = clamped(&model, &sizes);
            let got = residual_energies(&model, &sizes, |_, e| e.to_vec()).concat();
            let (want, scales) = full_energies(&model, &sizes);
            assert_eq!(got.len(), want.len());
            for (i, ((e, w), s)) in got.iter().zip(&want).zip(&scales).enumerate() {
                assert!((e - w).abs() <= 1e-9 * s, "{i}: {e} vs {w}");
            }
        }
    }

    /// The refined labels are those chosen from the full trajectories'
    /// residuals (cheapest cluster, 10% to move, then the repair), and
    /// some vertices move.
    #[test]
    fn refinement_chooses_by_the_full_residuals() {
        let anim = animation(14, 30);
        let prep = Prepared::new(&anim, &Options::default()).unwrap();
        let v = prep.anim.vertex_count;
        // Split along a diagonal, across the waves' fronts.
        let halves: Vec<u32> = (0..v).map(|i| (i % 14 > i / 14) as u32).collect();
        let model = Model::new(&prep, halves);
        let mut moved = 0;
        for (sizes, step) in [([2, 2], 0.0), ([3, 1], 0.5), ([5, 5], 2.0)] {
            let sizes = clamped(&model, &sizes);
            let got = refine(&model, &sizes, step, 4);
            let (energies, _) = full_energies(&model, &sizes);
            let mut want: Vec<u32> = energies
                .chunks_exact(2)
                .zip(model.labels())
                .map(|(e, &l)| {
                    let cost = |c: usize| {
                        let x = e[c].max(0.0) + 2.0 * sizes[c] as f64 * step * step;
                        if c as u32 == l {
                            0.9 * x
                        } else {
                            x
                        }
                    };
                    if cost(1 - l as usize) < cost(l as usize) {
                        1 - l
                    } else {
                        l
                    }
                })
                .collect();
            moved += want
                .iter()
                .zip(model.labels())
                .filter(|(a, b)| a != b)
                .count();
            cluster::repair(&mut want, v, &prep.anim.triangles, 4);
            assert_eq!(got, want);
        }
        assert!(moved > 0);
    }
}
