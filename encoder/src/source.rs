//! Where the encoder reads frames from: a [`FrameSource`] gives any range
//! of an animation's frames on request, so that the streaming encoder
//! ([`crate::encode::encode_source`]) holds only a few segments' frames at
//! once. An in-memory [`Animation`] is one; a PC2 or MDD file opened with [`crate::io::pc2::open`]
//! or [`crate::io::mdd::open`] reads its frames from disk by seeking
//! ([`crate::io::CacheFile`]), and an OBJ sequence opened with
//! [`crate::io::sequence::open`] parses only the files of the frames asked
//! for, and a glTF clip opened with [`crate::io::gltf_import::open`]
//! samples only those frames.

use crate::animation::{Animation, Group, TimeBase};
use crate::io::InputError;
use std::ops::Range;

/// Frames of an animation, read by range.
///
/// `Sync`: the streaming encoder reads the frames of several segments from
/// several threads.
pub trait FrameSource: Sync {
    /// Vertices per frame.
    fn vertex_count(&self) -> usize;
    /// Frames.
    fn frame_count(&self) -> usize;
    /// Replaces `out` with the positions of frames `range`, frame-major
    /// (`3 x vertex_count` per frame, the layout of
    /// [`Animation::positions`]). A range past the last frame is an
    /// [`InputError::FrameRange`]; a file that turns out shorter or
    /// corrupt an error naming it.
    fn read_frames(&self, range: Range<usize>, out: &mut Vec<f32>) -> Result<(), InputError>;
}

/// The error for `range` if it does not lie within `frame_count` frames.
pub(crate) fn check_range(range: &Range<usize>, frame_count: usize) -> Result<(), InputError> {
    if range.start > range.end || range.end > frame_count {
        return Err(InputError::FrameRange {
            start: range.start,
            end: range.end,
            frame_count,
        });
    }
    Ok(())
}

impl FrameSource for Animation {
    fn vertex_count(&self) -> usize {
        self.vertex_count
    }

    fn frame_count(&self) -> usize {
        self.frame_count
    }

    fn read_frames(&self, range: Range<usize>, out: &mut Vec<f32>) -> Result<(), InputError> {
        check_range(&range, self.frame_count)?;
        let per_frame = 3 * self.vertex_count;
        let data = self
            .positions
            .get(range.start * per_frame..range.end * per_frame)
            .ok_or(InputError::FrameRange {
                start: range.start,
                end: range.end,
                frame_count: self.positions.len() / per_frame.max(1),
            })?;
        out.clear();
        out.extend_from_slice(data);
        Ok(())
    }
}

/// What the encoder needs of an animation besides its positions: its
/// triangles, named parts and time base (see [`Animation`]).
#[derive(Debug, Clone, Copy)]
pub struct Shape<'a> {
    /// Triangles as vertex indices.
    pub triangles: &'a [[u32; 3]],
    /// Named parts ([`Animation::groups`]).
    pub groups: &'a [Group],
    /// When the frames are, if known.
    pub time: Option<TimeBase>,
}

impl<'a> Shape<'a> {
    /// The shape of `anim`.
    pub fn of(anim: &'a Animation) -> Shape<'a> {
        Shape {
            triangles: &anim.triangles,
            groups: &anim.groups,
            time: anim.time,
        }
    }

    /// An animation of this shape with `frame_count` frames of
    /// `vertex_count` vertices at `positions`.
    pub(crate) fn with_positions(
        &self,
        vertex_count: usize,
        frame_count: usize,
        positions: Vec<f32>,
    ) -> Animation {
        Animation {
            vertex_count,
            frame_count,
            positions,
            triangles: self.triangles.to_vec(),
            groups: self.groups.to_vec(),
            time: self.time,
        }
    }
}
