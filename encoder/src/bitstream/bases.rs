//! The BASI and MEAN chunks: every cluster's basis vectors and mean as
//! series along time, coded with the decoder's own series coding
//! (step, temporal predictor, residuals).

use super::range::RangeEncoder;
use crate::quantize::QuantCluster;
use dymesh_decoder::codec::series::{code_series, Series, SeriesModels, SERIES_MODEL_WORDS};

/// The BASI and MEAN chunks of `clusters`.
pub fn chunks(clusters: &[QuantCluster], frames: usize) -> (Vec<u8>, Vec<u8>) {
    let mut basi = RangeEncoder::new();
    let mut mean = RangeEncoder::new();
    let (mut bwords, mut mwords) = (
        vec![0i32; SERIES_MODEL_WORDS],
        vec![0i32; SERIES_MODEL_WORDS],
    );
    let mut bmodels = SeriesModels::new(&mut bwords);
    let mut mmodels = SeriesModels::new(&mut mwords);
    let mut history = vec![0i32; frames];
    for c in clusters {
        let mut m = c.mean.clone();
        let series = Series {
            values: &mut m,
            stride: 1,
            frames,
        };
        let ok = code_series(
            &mut mean,
            &mut mmodels,
            0,
            (c.mean_step, c.mean_predictor),
            series,
            &mut history,
        );
        debug_assert!(ok.is_some() && m == c.mean);
        let mut b = c.basis.clone();
        for k in 0..c.n {
            let series = Series {
                values: &mut b[k..],
                stride: c.n,
                frames,
            };
            let ok = code_series(
                &mut basi,
                &mut bmodels,
                k,
                (c.basis_steps[k], c.basis_predictors[k]),
                series,
                &mut history,
            );
            debug_assert_eq!(ok, Some(c.basis_steps[k]));
        }
        debug_assert!(b == c.basis);
    }
    (basi.finish(), mean.finish())
}
