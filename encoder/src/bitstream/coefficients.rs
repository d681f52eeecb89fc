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
        Laid { by_id, vertices }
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
