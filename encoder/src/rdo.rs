//! The rate-distortion choice of one quantised level ([`crate::Options::rdoq`]),
//! the same for a coefficient against its prediction along the traversal
//! and for a basis value against its temporal prediction.

use crate::bitstream::range::{Learn, PeekCost};
use dymesh_decoder::codec::entropy::{code_sint_in, BitStore};

/// The level of least `distortion(v) + slope * bits(v - pred)` among
/// `rounded`, the level one step from it towards `pred`, and `pred` itself
/// (`rounded` always; the others only within `|v| <= limit`), the bits
/// those of `model` as it stands. `model` then learns the residual chosen,
/// as the writer's models will; the level and that residual are returned.
pub(crate) fn choose_level<S: BitStore + ?Sized>(
    rounded: i64,
    pred: i64,
    limit: i64,
    slope: f32,
    model: &mut S,
    distortion: impl Fn(i64) -> f32,
) -> (i64, i32) {
    let mut cost = |v: i64| {
        let mut peek = PeekCost::default();
        let r = (v - pred).clamp(i64::from(i32::MIN), i64::from(i32::MAX)) as i32;
        code_sint_in(&mut peek, model, r);
        distortion(v) + slope * peek.bits
    };
    let mut best = (cost(rounded), rounded);
    if rounded != pred {
        let toward = rounded + (pred - rounded).signum();
        let tried = if toward == pred {
            [Some(toward), None]
        } else {
            [Some(toward), Some(pred)]
        };
        for v in tried.into_iter().flatten() {
            if v.abs() <= limit {
                let j = cost(v);
                if j < best.0 {
                    best = (j, v);
                }
            }
        }
    }
    let v = best.1;
    let r = (v - pred).clamp(i64::from(i32::MIN), i64::from(i32::MAX)) as i32;
    code_sint_in(&mut Learn, model, r);
    (v, r)
}
