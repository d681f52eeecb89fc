//! The COEF chunk: every vertex's coefficients in traversal order,
//! predicted along the traversal (thesis eq. 2.44) with the decoder's own
//! predictor and models.

use super::range::{BitCoder, RangeEncoder};
use dymesh_decoder::connectivity::Prediction;
use dymesh_decoder::geometry::{code_coefficients, CoefficientModels, References};

/// The connectivity traversal with the clustering: what the coefficient
/// stream is laid along.
#[derive(Clone, Copy)]
pub struct Traversal<'a> {
    /// `order[id]`: input vertex of traversal id.
    pub order: &'a [u32],
    /// The connectivity's prediction of each traversal id.
    pub predictions: &'a [Prediction],
    /// `labels[v]`: cluster of input vertex `v`.
    pub labels: &'a [u32],
    /// Number of clusters.
    pub cluster_count: u32,
}

/// The COEF chunk: the coefficients of every vertex along `t`, exactly as
/// the decoder's setup reads them; `coef_of(v)` is input vertex `v`'s
/// coefficient vector, `predicted[k]` whether component `k` is predicted
/// (see [`choose_predicted`]).
pub fn chunk<'a>(
    t: Traversal<'_>,
    predicted: &[bool],
    coef_of: impl Fn(usize) -> &'a [i32],
) -> Vec<u8> {
    let Traversal {
        order,
        predictions,
        labels,
        cluster_count,
    } = t;
    let mut coef = RangeEncoder::new();
    let mut models = CoefficientModels::default();
    for &p in predicted {
        coef.bit(&mut models.predicted, p as u32);
    }
    let mut last_in_cluster: Vec<Option<u32>> = vec![None; cluster_count as usize];
    let label_of = |id: u32| labels[order[id as usize] as usize];
    for (id, (&row, &prediction)) in order.iter().zip(predictions).enumerate() {
        let label = labels[row as usize];
        let refs =
            References::resolve(prediction, label, label_of, last_in_cluster[label as usize]);
        let mut values = coef_of(row as usize).to_vec();
        let ok = code_coefficients(
            &mut coef,
            &mut models,
            refs,
            |k| predicted[k],
            |x, k| coef_of(order[x as usize] as usize)[k],
            &mut values,
        );
        debug_assert!(ok);
        last_in_cluster[label as usize] = Some(id as u32);
    }
    coef.finish()
}

/// Chooses, per component index, whether predicting along the traversal
/// beats coding the coefficient as is (sum of log magnitudes of residuals).
pub fn choose_predicted<'a>(
    t: Traversal<'_>,
    max_basis: usize,
    coef_of: &dyn Fn(usize) -> &'a [i32],
) -> Vec<bool> {
    let Traversal {
        order,
        predictions,
        labels,
        cluster_count,
    } = t;
    let mut with = vec![0.0f64; max_basis];
    let mut without = vec![0.0f64; max_basis];
    let mut last_in_cluster: Vec<Option<u32>> = vec![None; cluster_count as usize];
    let label_of = |id: u32| labels[order[id as usize] as usize];
    for (id, (&row, &prediction)) in order.iter().zip(predictions).enumerate() {
        let label = labels[row as usize];
        let refs =
            References::resolve(prediction, label, label_of, last_in_cluster[label as usize]);
        for (k, &c) in coef_of(row as usize).iter().enumerate() {
            let pred = refs.predict(k, |x, k| coef_of(order[x as usize] as usize)[k]);
            with[k] += (1.0 + (c as i64 - pred).unsigned_abs() as f64).log2();
            without[k] += (1.0 + f64::from(c.unsigned_abs())).log2();
        }
        last_in_cluster[label as usize] = Some(id as u32);
    }
    with.iter().zip(&without).map(|(w, wo)| w <= wo).collect()
}
