//! [`EncodeError`]: why an animation could not be encoded, in the
//! library's terms (the `dymesh` tool words option errors with its flags).

use crate::connectivity::ConnectivityError;
use crate::options::{ClusterCount, OptionError, Target};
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
    /// No setting of the options given meets the target: what came
    /// closest, and a change of options that was verified to meet it (by
    /// encoding and measuring), if one of those tried does.
    Unreachable(Box<Unreachable>),
    /// The file chosen measured over the target when decoded for the last
    /// check (a bug: the rate control only keeps files it measured within
    /// it). No file is returned.
    Unverified {
        /// The target.
        target: Target,
        /// The file's error in the target's measure.
        measured: f64,
    },
    /// The encoder's own output does not decode (a bug).
    Internal(DecodeError),
    /// The streaming encoder could not read frames from its source (a
    /// cache file that shrank or holds a non-finite position).
    Input(Box<crate::io::InputError>),
}

/// Why no file was written: see [`EncodeError::Unreachable`].
#[derive(Debug, Clone, PartialEq)]
pub struct Unreachable {
    /// The target.
    pub target: Target,
    /// The file with the smallest error (in the target's measure) built and
    /// measured with the options given; `None` if none could be built.
    pub closest: Option<Reached>,
    /// A change of options with which the encoder met the target (that
    /// file was encoded, decoded and measured, then dropped).
    pub suggestion: Option<Suggestion>,
    /// The changes tried that did not meet it, in the order tried.
    pub tried: Vec<Vec<Change>>,
}

/// A file that was built and measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Reached {
    /// Its KG error (percent).
    pub kg: f64,
    /// Its mean absolute error over the average edge length (thesis eq. 3.6).
    pub edge_error: f64,
    /// Its cluster count.
    pub clusters: usize,
    /// Basis size per cluster.
    pub basis_sizes: Vec<usize>,
    /// Its size in bytes.
    pub bytes: usize,
}

impl Reached {
    /// Its error in `target`'s measure.
    pub fn error(&self, target: Target) -> f64 {
        match target {
            Target::Kg(_) => self.kg,
            Target::ErrorBound(_) => self.edge_error,
        }
    }
}

/// Options that meet a target the options given did not.
#[derive(Debug, Clone, PartialEq)]
pub struct Suggestion {
    /// What to change (every other option as given).
    pub changes: Vec<Change>,
    /// What the encoder reached with them.
    pub reached: Reached,
}

/// One change to [`crate::Options`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Change {
    /// `grid_bits` this many.
    GridBits(u32),
    /// `clusters` this.
    Clusters(ClusterCount),
    /// `basis_size` this (`None`: chosen by the rate control).
    BasisSize(Option<usize>),
}

impl fmt::Display for Change {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Change::GridBits(b) => write!(f, "a {b}-bit grid"),
            Change::Clusters(ClusterCount::Auto) => f.write_str("the cluster count chosen"),
            Change::Clusters(ClusterCount::Fixed(k)) => write!(f, "{k} cluster(s)"),
            Change::BasisSize(None) => f.write_str("the basis sizes chosen"),
            Change::BasisSize(Some(n)) => write!(f, "{n} basis vectors"),
        }
    }
}

/// A target in words: "KG 0.1 %" or "an error of 0.003 average edge lengths".
pub(crate) fn describe_error(target: Target, value: f64) -> String {
    match target {
        Target::Kg(_) => format!("KG {value:.4} %"),
        Target::ErrorBound(_) => format!("{value:.3e} average edge lengths"),
    }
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
            EncodeError::Unreachable(u) => write!(f, "{u}"),
            EncodeError::Unverified { target, measured } => write!(
                f,
                "internal error (please report): the file measured {} over its target {}",
                describe_error(*target, *measured),
                describe_error(*target, target.limit())
            ),
            EncodeError::Internal(e) => {
                write!(
                    f,
                    "internal error (please report): decoding own output: {e}"
                )
            }
            EncodeError::Input(e) => write!(f, "{e}"),
        }
    }
}

impl fmt::Display for Unreachable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let t = self.target;
        write!(f, "no setting reaches {}", describe_error(t, t.limit()))?;
        match &self.closest {
            Some(c) => write!(
                f,
                "; the smallest error reached is {} ({} cluster(s), basis sizes {:?})",
                describe_error(t, c.error(t)),
                c.clusters,
                c.basis_sizes
            )?,
            None => f.write_str("; no file could be built")?,
        }
        match &self.suggestion {
            Some(s) => {
                let changes: Vec<String> = s.changes.iter().map(|c| c.to_string()).collect();
                write!(
                    f,
                    "; with {} it does ({}, {} bytes, verified)",
                    changes.join(" and "),
                    describe_error(t, s.reached.error(t)),
                    s.reached.bytes
                )
            }
            None if self.tried.is_empty() => Ok(()),
            None => f.write_str("; no other setting tried reaches it"),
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
            EncodeError::Input(e) => Some(e.as_ref()),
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

impl From<crate::io::InputError> for EncodeError {
    fn from(e: crate::io::InputError) -> Self {
        EncodeError::Input(Box::new(e))
    }
}

impl From<OptionError> for EncodeError {
    fn from(e: OptionError) -> Self {
        EncodeError::Option(e)
    }
}

/// The decoder refusing a file the encoder wrote (decoding its own output
/// to measure it): a bug, never the input's fault.
impl From<DecodeError> for EncodeError {
    fn from(e: DecodeError) -> Self {
        EncodeError::Internal(e)
    }
}
