//! [`EncodeError`]: why an animation could not be encoded, in the
//! library's terms (the `dymesh` tool words option errors with its flags).

use crate::connectivity::ConnectivityError;
use crate::options::OptionError;
use dymesh_decoder::limits::{MAX_FRAMES, MAX_VERTICES};
use dymesh_decoder::Error as DecodeError;
use std::fmt;

/// Why encoding failed.
#[derive(Debug)]
pub enum EncodeError {
    /// The mesh cannot be coded by the connectivity coder.
    Connectivity(ConnectivityError),
    /// The animation is empty, has inconsistent sizes or coordinates the
    /// format cannot hold.
    Animation(AnimationError),
    /// An option is out of range.
    Option(OptionError),
    /// No setting reaches the KG target (percent): truncation and the
    /// quantisation grid alone leave a larger error.
    Unreachable {
        /// The target.
        kg: f64,
    },
    /// The encoder's own output does not decode (a bug).
    Internal(DecodeError),
}

/// What is wrong with an animation.
#[derive(Debug, Clone, PartialEq)]
pub enum AnimationError {
    /// It has no vertices.
    NoVertices,
    /// It has no frames.
    NoFrames,
    /// It has no triangles.
    NoTriangles,
    /// The positions are not vertices x frames x 3 values.
    PositionCount {
        /// `vertex_count * frame_count * 3`.
        expected: usize,
        /// What `positions` holds.
        actual: usize,
    },
    /// A coordinate is NaN or infinite.
    NonFinite {
        /// Its frame.
        frame: usize,
        /// Its vertex.
        vertex: usize,
    },
    /// More vertices or frames than the format holds.
    TooLarge {
        /// Vertices.
        vertices: usize,
        /// Frames.
        frames: usize,
    },
    /// The groups are not consecutive vertex and triangle ranges that
    /// cover the animation, in order.
    Groups {
        /// What is wrong.
        reason: String,
    },
    /// The time base has a zero rate or a non-finite start.
    TimeBase,
    /// The coordinates span more than f32 holds, or so little that the grid
    /// step underflows.
    GridRange {
        /// Bits of the grid.
        bits: u32,
        /// The step it would have.
        step: f32,
    },
}

impl fmt::Display for EncodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EncodeError::Connectivity(e) => write!(f, "{e}"),
            EncodeError::Animation(e) => write!(f, "invalid animation: {e}"),
            EncodeError::Option(e) => write!(f, "invalid option: {e}"),
            EncodeError::Unreachable { kg } => write!(f, "no setting reaches KG {kg}%"),
            EncodeError::Internal(e) => {
                write!(
                    f,
                    "internal error (please report): decoding own output: {e}"
                )
            }
        }
    }
}

impl fmt::Display for AnimationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AnimationError::NoVertices => f.write_str("no vertices"),
            AnimationError::NoFrames => f.write_str("no frames"),
            AnimationError::NoTriangles => f.write_str("no triangles"),
            AnimationError::PositionCount { expected, actual } => write!(
                f,
                "position count does not match vertices x frames ({actual} values, {expected} expected)"
            ),
            AnimationError::NonFinite { frame, vertex } => {
                write!(f, "non-finite coordinate (frame {frame}, vertex {vertex})")
            }
            AnimationError::TooLarge { vertices, frames } => write!(
                f,
                "too many vertices or frames for the format's limits (FORMAT.md): \
                 {vertices} x {frames}, at most {MAX_VERTICES} x {MAX_FRAMES}"
            ),
            AnimationError::Groups { reason } => write!(f, "bad groups: {reason}"),
            AnimationError::TimeBase => {
                f.write_str("bad time base (a frame rate of 0 or a non-finite start)")
            }
            AnimationError::GridRange { bits, step } => write!(
                f,
                "the coordinates span too large or too small a range for a \
                 {bits}-bit grid in f32 (grid step {step})"
            ),
        }
    }
}

impl std::error::Error for EncodeError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            EncodeError::Connectivity(e) => Some(e),
            _ => None,
        }
    }
}

impl From<ConnectivityError> for EncodeError {
    fn from(e: ConnectivityError) -> Self {
        EncodeError::Connectivity(e)
    }
}

impl From<AnimationError> for EncodeError {
    fn from(e: AnimationError) -> Self {
        EncodeError::Animation(e)
    }
}

impl From<OptionError> for EncodeError {
    fn from(e: OptionError) -> Self {
        EncodeError::Option(e)
    }
}
