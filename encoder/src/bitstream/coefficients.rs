//! The COEF chunk: every vertex's coefficients in traversal order,
//! predicted along the traversal (thesis eq. 2.44) with the decoder's own
//! predictor and models.

use super::range::RangeEncoder;
use crate::quantize::{log2_1p, ExactCoefficients};
use crate::rdo::choose_level;
use dymesh_decoder::codec::coefficients::{
    code_coefficients, coef_model_words, CoefficientModels, References, COEF_COMPONENT_CONTEXTS,
};
use dymesh_decoder::codec::connectivity::Prediction;
use dymesh_decoder::codec::entropy::{fresh_words, RecentMagnitudes, SIntWords, MAGNITUDE_BUCKETS};

/// The connectivity traversal with the clustering: what the coefficient
/// stream is laid along.
#[derive(Clone, Copy)]
pub struct Traversal<'a> {
    /// `order[id]`: geometry vertex (of the geometry animation) of
    /// traversal id.
    pub order: &'a [u32],
    /// `alias[id]`: the coded vertex shares an earlier one's geometry (it
    /// has no label or coefficients of its own).
    pub alias: &'a [bool],
    /// The connectivity's prediction of each traversal id.
    pub predictions: &'a [Prediction],
    /// `labels[v]`: cluster of input vertex `v`.
    pub labels: &'a [u32],
    /// Number of clusters.
    pub cluster_count: u32,
}

impl Traversal<'_> {
    /// Cluster of the vertex with traversal id `id`.
    pub fn label_of(&self, id: u32) -> u32 {
        self.labels[self.order[id as usize] as usize]
    }

    /// Every coded vertex but the aliases, in traversal order, with its
    /// coefficients and the references they are predicted from (as the
    /// decoder resolves them); `coef_of(v)` is input vertex `v`'s
    /// coefficient vector. Laid out once per file for both the choice of
    /// the predicted components ([`choose_predicted`]) and the coding
    /// ([`chunk`]).
    pub fn lay<'c>(&self, coef_of: impl Fn(usize) -> &'c [i32]) -> Laid<'c> {
        // Each traversal id's coefficients (an alias's are its geometry
        // vertex's), which the references name.
        let by_id: Vec<&'c [i32]> = self.order.iter().map(|&v| coef_of(v as usize)).collect();
        Laid {
            by_id,
            vertices: self.resolved(),
        }
    }

    /// The coded vertices but the aliases, in traversal order: traversal
    /// id and references, resolved as the decoder resolves them.
    fn resolved(&self) -> Vec<(u32, References)> {
        let mut vertices = Vec::with_capacity(self.order.len());
        let mut last_in_cluster: Vec<Option<u32>> = vec![None; self.cluster_count as usize];
        for (id, (&row, &prediction)) in self.order.iter().zip(self.predictions).enumerate() {
            if self.alias[id] {
                continue;
            }
            let label = self.labels[row as usize];
            let last = last_in_cluster[label as usize];
            let refs = References::resolve(prediction, label, |x| self.label_of(x), last);
            vertices.push((id as u32, refs));
            last_in_cluster[label as usize] = Some(id as u32);
        }
        vertices
    }
}

/// The coefficient stream of one file, laid along its traversal
/// ([`Traversal::lay`]).
pub struct Laid<'c> {
    /// `by_id[id]`: the coefficients of the coded vertex with traversal id
    /// `id`.
    by_id: Vec<&'c [i32]>,
    /// The coded vertices but the aliases, in traversal order: traversal id
    /// and references.
    vertices: Vec<(u32, References)>,
}

impl Laid<'_> {
    /// Component `k` of the coefficients of traversal id `id`.
    fn coef(&self, id: u32, k: usize) -> i32 {
        self.by_id[id as usize][k]
    }
}

/// The COEF chunk: the coefficients of every vertex of `laid`, exactly as
/// the decoder's setup reads them; `predicted[k]` whether component `k` is
/// predicted (see [`choose_predicted`]).
pub fn chunk(laid: &Laid<'_>, predicted: &[bool]) -> Vec<u8> {
    let mut coef = RangeEncoder::new();
    let mut words = vec![0i32; coef_model_words(predicted.len())];
    let mut models = CoefficientModels::new(&mut words, predicted.len());
    for &p in predicted {
        models.code_predicted(&mut coef, p);
    }
    // One buffer for every vertex's values (the coder writes them back).
    let mut values = Vec::with_capacity(predicted.len());
    for &(id, refs) in &laid.vertices {
        values.clear();
        values.extend_from_slice(laid.by_id[id as usize]);
        let ok = code_coefficients(
            &mut coef,
            &mut models,
            refs,
            |k| predicted[k],
            |x, k| laid.coef(x, k),
            &mut values,
        );
        debug_assert!(ok);
    }
    coef.finish()
}

/// Chooses, per component index, whether predicting along the traversal
/// beats coding the coefficient as is (sum of log magnitudes of residuals).
pub fn choose_predicted(laid: &Laid<'_>, max_basis: usize) -> Vec<bool> {
    let mut with = vec![0.0f64; max_basis];
    let mut without = vec![0.0f64; max_basis];
    for &(id, refs) in &laid.vertices {
        for (k, &c) in laid.by_id[id as usize].iter().enumerate() {
            let pred = refs.predict(k, |x, k| laid.coef(x, k));
            with[k] += log2_1p((c as i64 - pred).unsigned_abs());
            without[k] += log2_1p(u64::from(c.unsigned_abs()));
        }
    }
    with.iter().zip(&without).map(|(w, wo)| w <= wo).collect()
}

/// Rate-distortion optimised requantisation of every cluster's
/// coefficients, in the coding order of the COEF chunk: each coefficient,
/// against its prediction from the values already chosen (what the decoder
/// will have decoded), takes the level of least `D + slope R` among its
/// rounded value, that value one step towards the prediction, and the
/// prediction itself. `D` is the squared trajectory error in squared steps
/// that the level leaves, `d^T G d` over the vertex's components with the
/// cluster's Gram matrix (the components after `k` counted at their
/// least-squares values), and `R` the bits the residual costs with the
/// chunk's adaptive models as they stand at that point of the stream
/// (models that learn every value chosen, as the writer's will). A level
/// never exceeds the largest rounded magnitude of its cluster's component,
/// so the reconstruction's worst sum (what the quantiser checked against
/// 32 bits) does not grow.
///
/// `coefs[c]` holds cluster `c`'s rounded coefficients (`sizes[c]` per
/// member, in member order), `exact[c]` what they were before rounding;
/// `members[c]` the geometry vertices of cluster `c`, in member order;
/// `predicted` the components predicted along the traversal (as
/// [`choose_predicted`] chose them for the rounded values). A slope of 0
/// leaves every rounded value.
pub fn requantize(
    t: Traversal<'_>,
    members: &[Vec<u32>],
    sizes: &[usize],
    coefs: &mut [Vec<i32>],
    exact: &[ExactCoefficients],
    predicted: &[bool],
    slope: f64,
) {
    if slope.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return;
    }
    let slope = slope as f32;
    // Each geometry vertex's index among its cluster's members.
    let mut place = vec![0u32; t.labels.len()];
    for m in members {
        for (i, &vert) in m.iter().enumerate() {
            place[vert as usize] = i as u32;
        }
    }
    let max_basis = predicted.len();
    let mut table = vec![0i32; coef_model_words(max_basis).saturating_sub(1)];
    fresh_words(&mut table);
    // Per cluster and component, the largest rounded magnitude.
    let limits: Vec<Vec<i32>> = coefs
        .iter()
        .zip(sizes)
        .map(|(c, &n)| {
            let mut l = vec![0i32; n];
            for row in c.chunks_exact(n.max(1)) {
                for (m, &v) in l.iter_mut().zip(row) {
                    *m = (*m).max(v.abs());
                }
            }
            l
        })
        .collect();
    // The current vertex's errors (in steps) of the components chosen.
    let mut errors = vec![0f64; max_basis];
    for (id, refs) in t.resolved() {
        let row = t.order[id as usize];
        let l = t.labels[row as usize] as usize;
        let n = sizes[l];
        let base = place[row as usize] as usize * n;
        let gram = &exact[l].gram;
        let wanted = &exact[l].values[base..base + n];
        let mut recent = RecentMagnitudes::new();
        for k in 0..n {
            let cluster = &coefs[l];
            let pred = if predicted[k] {
                refs.predict(k, |x, k| {
                    cluster[place[t.order[x as usize] as usize] as usize * n + k]
                })
            } else {
                0
            };
            let rounded = i64::from(cluster[base + k]);
            let limit = i64::from(limits[l][k]);
            let g = &gram[k * n..k * n + n];
            let cross: f64 = g[..k].iter().zip(&errors[..k]).map(|(a, b)| a * b).sum();
            let ctx = k.min(COEF_COMPONENT_CONTEXTS - 1) * MAGNITUDE_BUCKETS + recent.bucket();
            let Some(mut model) = SIntWords::of(&mut table, ctx) else {
                return;
            };
            let x = wanted[k];
            let distortion = |v: i64| {
                let e = x - v as f64;
                (g[k] * e * e + 2.0 * e * cross) as f32
            };
            let (v, r) = choose_level(rounded, pred, limit, slope, &mut model, distortion);
            recent.push(k == 0, r);
            errors[k] = x - v as f64;
            coefs[l][base + k] = v as i32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Six vertices of one cluster along a traversal that reaches every
    /// kind of prediction, with `n` components each.
    fn traversal_parts() -> (Vec<u32>, Vec<bool>, Vec<Prediction>, Vec<u32>) {
        let order: Vec<u32> = (0..6).collect();
        let alias = vec![false; 6];
        let predictions = vec![
            Prediction::None,
            Prediction::Delta(0),
            Prediction::Average(0, 1),
            Prediction::Parallelogram {
                left: 1,
                right: 2,
                opposite: 0,
            },
            Prediction::Parallelogram {
                left: 2,
                right: 3,
                opposite: 1,
            },
            Prediction::Delta(4),
        ];
        (order, alias, predictions, vec![0; 6])
    }

    fn exact(n: usize) -> ExactCoefficients {
        let values: Vec<f64> = (0..6 * n)
            .map(|i| ((i * 37 % 23) as f64 - 11.0) * 0.83 + 0.31 * (i as f64).sin())
            .collect();
        let mut gram = vec![0.0; n * n];
        for k in 0..n {
            gram[k * n + k] = 1.0;
        }
        ExactCoefficients { values, gram }
    }

    /// The six vertices' rounded levels (`n` components each) and what
    /// [`requantize`] makes of them at `slope`, given to `check` with
    /// their traversal.
    fn requantized(n: usize, slope: f64, check: impl FnOnce(Traversal<'_>, &[i32], &[i32])) {
        let (order, alias, predictions, labels) = traversal_parts();
        let t = Traversal {
            order: &order,
            alias: &alias,
            predictions: &predictions,
            labels: &labels,
            cluster_count: 1,
        };
        let e = exact(n);
        let rounded: Vec<i32> = e.values.iter().map(|x| x.round() as i32).collect();
        let members: Vec<Vec<u32>> = vec![(0..6).collect()];
        let mut coefs = vec![rounded.clone()];
        let exact = std::slice::from_ref(&e);
        requantize(t, &members, &[n], &mut coefs, exact, &[true; 4], slope);
        check(t, &rounded, &coefs[0]);
    }

    /// With a negligible slope every level stays the rounded one (the
    /// least squared error, the Gram matrix being the identity); with a
    /// slope of 0 nothing is touched.
    #[test]
    fn a_tiny_slope_keeps_the_rounded_levels() {
        for slope in [0.0, 1e-9] {
            requantized(4, slope, |_, rounded, chosen| {
                assert_eq!(chosen, rounded, "slope {slope}");
            });
        }
    }

    /// With a large slope each level moves to (or towards) its prediction
    /// from the levels chosen before it: no residual grows, some shrink,
    /// no level passes its component's largest rounded magnitude, and the
    /// chunk of the requantised values costs less.
    #[test]
    fn a_large_slope_moves_levels_towards_their_predictions() {
        let n = 4;
        requantized(n, 1e3, |t, rounded, chosen| {
            assert_ne!(chosen, rounded);
            let limit: Vec<i32> = (0..n)
                .map(|k| (0..6).map(|v| rounded[v * n + k].abs()).max().unwrap())
                .collect();
            let refs: Vec<References> = t
                .lay(|v| &chosen[v * n..(v + 1) * n])
                .vertices
                .iter()
                .map(|&(_, r)| r)
                .collect();
            for (v, r) in refs.iter().enumerate() {
                for k in 0..n {
                    let pred = r.predict(k, |x, k| chosen[x as usize * n + k]);
                    let c = i64::from(chosen[v * n + k]);
                    let was = i64::from(rounded[v * n + k]);
                    assert!((c - pred).abs() <= (was - pred).abs(), "vertex {v}, {k}");
                    assert!(c.abs() <= i64::from(limit[k]));
                    // Between the rounded level and the prediction.
                    assert!((c - was).abs() <= (pred - was).abs());
                }
            }
            let bytes = |values: &[i32]| {
                let laid = t.lay(|v| &values[v * n..(v + 1) * n]);
                chunk(&laid, &[true; 4]).len()
            };
            assert!(bytes(chosen) < bytes(rounded));
        });
    }
}
