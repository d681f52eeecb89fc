//! How many adaptive context models the series (BASI, MEAN) and the
//! coefficients (COEF) code with, and the words their tables take in the
//! decoder's working memory (FORMAT.md sections 3, 7, 8). Apart from the
//! coding itself so that the working-memory layout can size the tables
//! without depending on the chunk decoders.

use crate::codec::entropy::{MAGNITUDE_BUCKETS, SINT_BITS, UINT_BITS};

/// Component contexts of the basis residuals: component `k` uses
/// `min(k, BASIS_COMPONENT_CONTEXTS - 1)` (a mean series, 0).
pub const BASIS_COMPONENT_CONTEXTS: usize = 4;

/// Residual contexts of a series' models: component context times
/// magnitude bucket ([`RecentMagnitudes`](crate::codec::entropy::RecentMagnitudes)).
pub const SERIES_CONTEXTS: usize = BASIS_COMPONENT_CONTEXTS * MAGNITUDE_BUCKETS;

/// Words of a series' model table ([`SeriesModels`](crate::codec::series::SeriesModels)): the step's UInt
/// model, the lag's UInt model, then one SInt model per residual context.
pub const SERIES_MODEL_WORDS: usize = SERIES_RESIDUALS_AT + SERIES_CONTEXTS * SINT_BITS;

/// Where a series' residual models start in its table: after the step's
/// and the lag's UInt models.
pub const SERIES_RESIDUALS_AT: usize = 2 * UINT_BITS;

/// Component contexts of the coefficient residuals: component `k` uses
/// `min(k, COEF_COMPONENT_CONTEXTS - 1)`.
pub const COEF_COMPONENT_CONTEXTS: usize = 24;

/// Words of the coefficient models
/// ([`CoefficientModels`](crate::codec::coefficients::CoefficientModels)) of
/// a file whose largest basis has `max_basis` components: the `predicted`
/// bit, then one SInt model per residual context `(min(k, 23), bucket)` that
/// a component `k < max_basis` can use.
pub const fn coef_model_words(max_basis: usize) -> usize {
    let components = if max_basis < COEF_COMPONENT_CONTEXTS {
        max_basis
    } else {
        COEF_COMPONENT_CONTEXTS
    };
    1 + components * MAGNITUDE_BUCKETS * SINT_BITS
}
