//! What the point-cache readers (PC2, MDD) give: positions, counts and
//! what the file says about time.

use super::error::InputError;
use crate::animation::{FrameRate, TimeBase};
use std::path::Path;

/// Positions of a point cache (PC2 or MDD) as read.
#[derive(Debug, Clone, PartialEq)]
pub struct PointCache {
    pub vertex_count: usize,
    pub frame_count: usize,
    /// Frame-major, like [`Animation::positions`](crate::Animation::positions).
    pub positions: Vec<f32>,
    /// What the file says about time.
    pub time: CacheTime,
}

/// What a point cache says about when its frames are.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum CacheTime {
    /// Nothing.
    #[default]
    Unknown,
    /// PC2: the first sample's frame number (the rate is not in the file).
    StartFrame(f32),
    /// MDD: each frame's time in seconds.
    Times(Vec<f32>),
}

impl CacheTime {
    /// The time base this says, with `fps` (frames per second, from the
    /// user) where the file has no rate or to override it: PC2 frames start
    /// at `start frame / fps`; MDD frames at their first time, at `fps` or,
    /// without it, at the rate of their times if those are evenly spaced.
    pub fn time_base(&self, fps: Option<f64>) -> Option<TimeBase> {
        let given = fps.and_then(FrameRate::from_fps);
        match self {
            CacheTime::Unknown => given.map(|rate| TimeBase { rate, start: 0.0 }),
            CacheTime::StartFrame(s) => given.map(|rate| TimeBase {
                rate,
                start: f64::from(*s) / rate.fps(),
            }),
            CacheTime::Times(t) => {
                let start = f64::from(*t.first()?);
                let rate = match given {
                    Some(r) => r,
                    None => rate_of_step(even_step(t)?)?,
                };
                Some(TimeBase { rate, start })
            }
        }
    }
}

/// The frame rate of frames `step` seconds apart, as stored in `f32`
/// times: a whole or NTSC-style (n x 1000/1001) rate when it is one within
/// the times' precision (1e-5), else as [`FrameRate::from_fps`] takes it.
fn rate_of_step(step: f64) -> Option<FrameRate> {
    let fps = 1.0 / step;
    let close = |r: f64| (fps - r).abs() <= 1e-5 * fps;
    let whole = fps.round();
    if whole >= 1.0 && whole <= f64::from(u32::MAX) && close(whole) {
        return Some(FrameRate {
            numerator: whole as u32,
            denominator: 1,
        });
    }
    let ntsc = (fps * 1.001).round();
    if ntsc >= 1.0 && ntsc * 1000.0 <= f64::from(u32::MAX) && close(ntsc / 1.001) {
        return Some(FrameRate {
            numerator: ntsc as u32 * 1000,
            denominator: 1001,
        });
    }
    FrameRate::from_fps(fps)
}

/// The step of evenly spaced, increasing times (within a thousandth of
/// it), or `None`.
fn even_step(times: &[f32]) -> Option<f64> {
    if times.len() < 2 {
        return None;
    }
    let first = f64::from(times[0]);
    let step = (f64::from(times[times.len() - 1]) - first) / (times.len() - 1) as f64;
    let even = step > 0.0
        && times
            .iter()
            .enumerate()
            .all(|(i, &t)| (f64::from(t) - first - i as f64 * step).abs() <= 1e-3 * step);
    even.then_some(step)
}

/// The first non-finite value of `positions` (flat, `vertex_count` x 3 per
/// frame) as an error naming the frame and vertex.
pub(crate) fn check_finite(
    positions: &[f32],
    vertex_count: usize,
    path: &Path,
) -> Result<(), InputError> {
    match positions.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => {
            let v = i / 3;
            let per_frame = vertex_count.max(1);
            Err(InputError::NonFiniteCachePosition {
                path: path.to_path_buf(),
                frame: v / per_frame,
                vertex: v % per_frame,
                value: positions.get(i).copied().unwrap_or(f32::NAN),
            })
        }
    }
}
