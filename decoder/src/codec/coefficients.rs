//! Coefficient prediction and coding (the COEF chunk, FORMAT.md section 8):
//! each vertex's PCA coefficients are predicted from earlier vertices of its
//! own cluster along the connectivity traversal (thesis eq. 2.44), and the
//! residuals coded with a context per component index and the magnitude of
//! the vertex's last two residuals.
//!
//! The encoder codes with these same functions, so the two sides cannot
//! disagree on a prediction.

use crate::codec::connectivity::Prediction;
pub use crate::codec::contexts::{coef_model_words, COEF_COMPONENT_CONTEXTS};
use crate::codec::entropy::{
    code_sint_in, fresh_words, BitCoder, BitStore, RecentMagnitudes, SIntWords, WordModel,
    MAGNITUDE_BUCKETS,
};

/// Largest magnitude of a quantised coefficient: coefficients are 16-bit,
/// so that the reconstruction is a sum of exact 32-bit products.
pub const MAX_COEF: i32 = 32767;

/// The vertices a coefficient vector is predicted from, after keeping only
/// those in the vertex's own cluster (rows in the coefficient store).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum References {
    /// Predict zero (the cluster's mean trajectory).
    Zero,
    /// Predict the coefficients of one vertex.
    One(u32),
    /// Predict the average of two vertices' coefficients (rounded down).
    Average(u32, u32),
    /// The parallelogram rule: `left + right - opposite`.
    Parallelogram(u32, u32, u32),
}

impl References {
    /// Keeps the references of `prediction` (traversal ids) that are in
    /// `cluster`; `label(id)` tells a decoded vertex's cluster. When a
    /// prediction names only vertices of other clusters, `last_in_cluster`
    /// (the last decoded vertex of this cluster) stands in for them, like a
    /// virtual bridge.
    pub fn resolve(
        prediction: Prediction,
        cluster: u32,
        label: impl Fn(u32) -> u32,
        last_in_cluster: Option<u32>,
    ) -> References {
        let same = |id: u32| label(id) == cluster;
        let fallback = match last_in_cluster {
            Some(id) => References::One(id),
            None => References::Zero,
        };
        match prediction {
            Prediction::None => References::Zero,
            Prediction::Delta(a) => {
                if same(a) {
                    References::One(a)
                } else {
                    fallback
                }
            }
            Prediction::Average(a, b) => match (same(a), same(b)) {
                (true, true) => References::Average(a, b),
                (true, false) => References::One(a),
                (false, true) => References::One(b),
                (false, false) => fallback,
            },
            Prediction::Parallelogram {
                left,
                right,
                opposite,
            } => match (same(left), same(right), same(opposite)) {
                (true, true, true) => References::Parallelogram(left, right, opposite),
                (true, true, false) => References::Average(left, right),
                (true, false, _) => References::One(left),
                (false, true, _) => References::One(right),
                (false, false, true) => References::One(opposite),
                (false, false, false) => fallback,
            },
        }
    }

    /// The predicted value of component `k`, given `coef(id, k)`.
    pub fn predict(self, k: usize, coef: impl Fn(u32, usize) -> i32) -> i64 {
        match self {
            References::Zero => 0,
            References::One(a) => i64::from(coef(a, k)),
            References::Average(a, b) => (i64::from(coef(a, k)) + i64::from(coef(b, k))) >> 1,
            References::Parallelogram(l, r, o) => {
                i64::from(coef(l, k)) + i64::from(coef(r, k)) - i64::from(coef(o, k))
            }
        }
    }
}

/// The adaptive models of the coefficient stream, kept as words
/// ([`WordModel`]): the `predicted` bit at word 0, then residual context
/// `x = min(k, 23) x 6 + bucket` at `1 + x SINT_BITS`
/// ([`coef_model_words`] of them). The decoder keeps them in its working
/// memory, the encoder in a vector.
pub struct CoefficientModels<'a> {
    words: &'a mut [i32],
}

impl<'a> CoefficientModels<'a> {
    /// Fresh models in `words`, which holds at least
    /// [`coef_model_words`]`(max_basis)` words.
    pub fn new(words: &'a mut [i32], max_basis: usize) -> Self {
        let words = &mut words[..coef_model_words(max_basis)];
        fresh_words(words);
        CoefficientModels { words }
    }

    /// Codes whether a component is predicted (the flags that precede the
    /// vertices).
    pub fn code_predicted<C: BitCoder>(&mut self, c: &mut C, predicted: bool) -> bool {
        WordModel(&mut self.words[..1]).bit(c, 0, predicted as u32) != 0
    }
}

/// Codes the coefficient vector `out` (holding the values when encoding) of
/// one vertex: residuals against the prediction from `refs`, for the
/// components whose bit in `predicted` is set, else against zero, with
/// context `(min(k, 23), bucket of the vertex's last two residuals)`.
/// `out` is at most as long as the `max_basis` the models were made for.
/// Returns `false` on a value out of range (or an `out` longer than that).
/// When decoding, what `out` holds on entry is ignored.
pub fn code_coefficients<C: BitCoder>(
    c: &mut C,
    models: &mut CoefficientModels<'_>,
    refs: References,
    predicted: impl Fn(usize) -> bool,
    coef: impl Fn(u32, usize) -> i32,
    out: &mut [i32],
) -> bool {
    let residuals = &mut models.words[1..];
    let mut recent = RecentMagnitudes::new();
    for (k, slot) in out.iter_mut().enumerate() {
        let pred = if predicted(k) {
            refs.predict(k, &coef)
        } else {
            0
        };
        // The decoder ignores the value it is given: `out` holds no value.
        let residual = if C::DECODES {
            0
        } else {
            (i64::from(*slot) - pred).clamp(i32::MIN as i64, i32::MAX as i64) as i32
        };
        let ctx = k.min(COEF_COMPONENT_CONTEXTS - 1) * MAGNITUDE_BUCKETS + recent.bucket();
        // The table holds every context of a component below `max_basis`.
        let mut model = match SIntWords::of(residuals, ctx) {
            Some(model) => model,
            None => return false,
        };
        let r = code_sint_in(c, &mut model, residual);
        recent.push(k == 0, r);
        let value = pred.wrapping_add(i64::from(r));
        if value.abs() > i64::from(MAX_COEF) {
            return false;
        }
        *slot = value as i32;
    }
    true
}
