//! COBRA series (thesis 2.5.6, FORMAT.md section 7): the coding of the BASI
//! and MEAN chunks. A basis vector and a mean trajectory are both read as
//! the trajectory of a point (three time series, one per axis), quantised
//! with its own step and predicted along time with one of the
//! [`TemporalPredictor`]s.

pub use crate::codec::contexts::{
    BASIS_COMPONENT_CONTEXTS, SERIES_CONTEXTS, SERIES_MODEL_WORDS, SERIES_RESIDUALS_AT,
};
use crate::codec::entropy::{
    code_sint_in, code_uint_in, code_uniform, fresh_words, BitCoder, RecentMagnitudes, SIntWords,
    WordModel, MAGNITUDE_BUCKETS, UINT_BITS,
};

/// The time predictors of COBRA, plus "none" and "previous value".
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum TemporalPredictor {
    /// Predict 0.
    Zero = 0,
    /// Predict the previous value.
    Previous = 1,
    /// pred1 (eq. 2.45): constant speed, `2 x1 - x2`.
    Linear = 2,
    /// pred2 (eq. 2.51): constant acceleration, `3 x1 - 3 x2 + x3`.
    Quadratic = 3,
    /// pred3 (eq. 2.52): constant change of acceleration, `4 x1 - 6 x2 + 4 x3 - x4`.
    Cubic = 4,
}

/// Number of [`TemporalPredictor`]s.
pub const PREDICTOR_COUNT: u32 = 5;

impl TemporalPredictor {
    /// The predictor with the given code, if any.
    pub fn from_code(code: u32) -> Option<Self> {
        Some(match code {
            0 => TemporalPredictor::Zero,
            1 => TemporalPredictor::Previous,
            2 => TemporalPredictor::Linear,
            3 => TemporalPredictor::Quadratic,
            4 => TemporalPredictor::Cubic,
            _ => return None,
        })
    }

    /// All predictors, by code.
    pub const ALL: [TemporalPredictor; 5] = [
        TemporalPredictor::Zero,
        TemporalPredictor::Previous,
        TemporalPredictor::Linear,
        TemporalPredictor::Quadratic,
        TemporalPredictor::Cubic,
    ];

    /// Predicts sample `t` of `series` from samples `t-1..t-4`; near the start
    /// the highest order that has its history is used.
    pub fn predict(self, series: &[i32], t: usize) -> i64 {
        let order = (self as usize).min(t);
        let x = |i: usize| i64::from(series[t - i]);
        match order {
            0 => 0,
            1 => x(1),
            2 => 2 * x(1) - x(2),
            3 => 3 * x(1) - 3 * x(2) + x(3),
            _ => 4 * x(1) - 6 * x(2) + 4 * x(3) - x(4),
        }
    }
}

/// How a series is predicted along time: a [`TemporalPredictor`], and
/// from frame `lag` on (if `lag` is not 0) the value `lag` frames earlier
/// instead (format 7: an animation whose motion repeats, such as a loop
/// exported twice, codes its repeats as near-zero residuals).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TimePrediction {
    /// The predictor of the frames before `lag` (of all of them when `lag`
    /// is 0).
    pub predictor: TemporalPredictor,
    /// Frames back from which a frame at or after it is predicted; 0: none.
    pub lag: u32,
}

impl TimePrediction {
    /// Predict 0 everywhere (what a decoder passes: it reads the choice).
    pub const ZERO: TimePrediction = TimePrediction {
        predictor: TemporalPredictor::Zero,
        lag: 0,
    };

    /// `predictor` alone.
    pub const fn of(predictor: TemporalPredictor) -> TimePrediction {
        TimePrediction { predictor, lag: 0 }
    }

    /// Predicts sample `t` of `series` from the samples before it.
    pub fn predict(self, series: &[i32], t: usize) -> i64 {
        let lag = self.lag as usize;
        if lag != 0 && t >= lag {
            i64::from(series[t - lag])
        } else {
            self.predictor.predict(series, t)
        }
    }
}

/// The adaptive models of a basis or mean stream, kept as words
/// ([`WordModel`]): [`SERIES_MODEL_WORDS`] of them, the step model first,
/// then the lag model, then residual context `x` at `2 UINT_BITS + x
/// SINT_BITS`. The decoder
/// keeps them in its working memory, the encoder in a vector.
pub struct SeriesModels<'a> {
    words: &'a mut [i32],
}

impl<'a> SeriesModels<'a> {
    /// Fresh models in `words`, which holds at least [`SERIES_MODEL_WORDS`].
    pub fn new(words: &'a mut [i32]) -> Self {
        let words = &mut words[..SERIES_MODEL_WORDS];
        fresh_words(words);
        SeriesModels { words }
    }
}

/// Largest magnitude of a dequantised mean value.
pub const MAX_VALUE: i64 = 1 << 30;

/// Largest magnitude of a dequantised basis value: bases are 16-bit, so
/// that the reconstruction is a sum of exact 32-bit products.
pub const MAX_BASIS_VALUE: i32 = 32767;

/// Where a series lives: value `(f, axis)` at `values[(3 f + axis) * stride]`.
pub struct Series<'a> {
    /// The storage (holding `value * step` when encoding).
    pub values: &'a mut [i32],
    /// Distance between consecutive rows.
    pub stride: usize,
    /// Number of frames.
    pub frames: usize,
}

/// Codes one quantised vector of `3 * frames` values: its step multiplier,
/// its predictor, its lag (below `frames`) and the residuals of each axis
/// along time, with residual context `(min(component, 3), bucket of the
/// axis' last two residuals)`.
/// `history` is scratch of `frames` values. When decoding, the values are
/// written multiplied by the step. Returns the step, or `None` on a value
/// out of range.
pub fn code_series<C: BitCoder>(
    c: &mut C,
    models: &mut SeriesModels<'_>,
    component: usize,
    (step, prediction): (u32, TimePrediction),
    series: Series<'_>,
    history: &mut [i32],
) -> Option<u32> {
    let Series {
        values,
        stride,
        frames,
    } = series;
    let (step_model, rest) = models.words.split_at_mut(UINT_BITS);
    let (lag_model, residuals) = rest.split_at_mut(UINT_BITS);
    let step = i64::from(code_uint_in(
        c,
        &mut WordModel(step_model),
        step.wrapping_sub(1),
    )) + 1;
    let code = code_uniform(c, prediction.predictor as u32, PREDICTOR_COUNT);
    let predictor = TemporalPredictor::from_code(code)?;
    let lag = code_uint_in(c, &mut WordModel(lag_model), prediction.lag);
    if lag as usize >= frames.max(1) {
        return None;
    }
    let prediction = TimePrediction { predictor, lag };
    let base = component.min(BASIS_COMPONENT_CONTEXTS - 1) * MAGNITUDE_BUCKETS;
    for axis in 0..3 {
        let mut recent = RecentMagnitudes::new();
        for f in 0..frames {
            let at = (3 * f + axis) * stride;
            let pred = prediction.predict(history, f);
            // When encoding, `values` holds value * step; recover the value.
            let value = if C::DECODES {
                0
            } else {
                i64::from(values[at]) / step
            };
            let residual = if C::DECODES {
                0
            } else {
                (value - pred).clamp(i32::MIN as i64, i32::MAX as i64) as i32
            };
            // The table holds every context (SERIES_MODEL_WORDS).
            let mut model = SIntWords::of(residuals, base + recent.bucket())?;
            let r = code_sint_in(c, &mut model, residual);
            recent.push(f == 0, r);
            let value = pred.wrapping_add(i64::from(r));
            let scaled = value.wrapping_mul(step);
            if value.abs() > MAX_VALUE || scaled.abs() > MAX_VALUE {
                return None;
            }
            history[f] = value as i32;
            values[at] = scaled as i32;
        }
    }
    u32::try_from(step).ok()
}
