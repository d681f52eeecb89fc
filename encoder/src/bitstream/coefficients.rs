//! The COEF chunk: every vertex's coefficients in traversal order,
//! predicted along the traversal (thesis eq. 2.44) with the decoder's own
//! predictor and models.

use super::range::RangeEncoder;
use crate::quantize::log2_1p;
use dymesh_decoder::codec::coefficients::{
    code_coefficients, coef_model_words, CoefficientModels, References,
};
use dymesh_decoder::codec::connectivity::Prediction;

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

    /// Visits every coded vertex but the aliases in traversal order with
    /// its geometry vertex and the references its coefficients are
    /// predicted from (as the decoder resolves them).
    fn for_each_vertex(&self, mut visit: impl FnMut(usize, References)) {
        let mut last_in_cluster: Vec<Option<u32>> = vec![None; self.cluster_count as usize];
        for (id, (&row, &prediction)) in self.order.iter().zip(self.predictions).enumerate() {
            if self.alias[id] {
                continue;
            }
            let label = self.labels[row as usize];
            let last = last_in_cluster[label as usize];
            visit(
                row as usize,
                References::resolve(prediction, label, |x| self.label_of(x), last),
            );
            last_in_cluster[label as usize] = Some(id as u32);
        }
    }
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
    let mut coef = RangeEncoder::new();
    let mut words = vec![0i32; coef_model_words(predicted.len())];
    let mut models = CoefficientModels::new(&mut words, predicted.len());
    for &p in predicted {
        models.code_predicted(&mut coef, p);
    }
    // One buffer for every vertex's values (the coder writes them back).
    let mut values = Vec::with_capacity(predicted.len());
    t.for_each_vertex(|row, refs| {
        values.clear();
        values.extend_from_slice(coef_of(row));
        let ok = code_coefficients(
            &mut coef,
            &mut models,
            refs,
            |k| predicted[k],
            |x, k| coef_of(t.order[x as usize] as usize)[k],
            &mut values,
        );
        debug_assert!(ok);
    });
    coef.finish()
}

/// Chooses, per component index, whether predicting along the traversal
/// beats coding the coefficient as is (sum of log magnitudes of residuals).
pub fn choose_predicted<'a>(
    t: Traversal<'_>,
    max_basis: usize,
    coef_of: &dyn Fn(usize) -> &'a [i32],
) -> Vec<bool> {
    let mut with = vec![0.0f64; max_basis];
    let mut without = vec![0.0f64; max_basis];
    t.for_each_vertex(|row, refs| {
        for (k, &c) in coef_of(row).iter().enumerate() {
            let pred = refs.predict(k, |x, k| coef_of(t.order[x as usize] as usize)[k]);
            with[k] += log2_1p((c as i64 - pred).unsigned_abs());
            without[k] += log2_1p(u64::from(c.unsigned_abs()));
        }
    });
    with.iter().zip(&without).map(|(w, wo)| w <= wo).collect()
}
