//! What the point-cache readers (PC2, MDD) give: positions and counts.

use super::error::InputError;
use std::path::Path;

/// Positions of a point cache (PC2 or MDD) as read.
#[derive(Debug, Clone, PartialEq)]
pub struct PointCache {
    pub vertex_count: usize,
    pub frame_count: usize,
    /// Frame-major, like [`Animation::positions`](crate::Animation::positions).
    pub positions: Vec<f32>,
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
