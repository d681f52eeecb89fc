//! What the encoder is asked for: [`Options`] with its rate [`Target`] and
//! [`ClusterCount`], the defaults, and the check of their ranges
//! ([`OptionError`]).

use crate::cluster::Method;
use dymesh_decoder::limits::MAX_CLUSTERS;
use std::fmt;
use std::ops::RangeInclusive;

/// What the encoder aims for: the smallest file it finds whose error,
/// measured on the decoded file (decoded by the decoder crate, compared
/// with the input coordinate by coordinate in world units), is at most the
/// target. A file over it is never returned: the encoder reports
/// [`crate::EncodeError::Unreachable`] instead.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// The KG error (percent, thesis eq. 2.54) at most this:
    /// `100 ||B - B~|| / ||B - E(B)||` (see [`crate::metrics::ErrorReport`]).
    Kg(f64),
    /// The mean absolute error over the average edge length at most this:
    /// `sum |B - B~| / (3 V F)` divided by the average length of the
    /// input's edges over all frames (thesis eq. 3.6, there a bound on the
    /// PCA truncation alone; here on the decoded file, truncation and
    /// quantisation together). See [`crate::metrics::ErrorReport::edge_error`].
    ErrorBound(f64),
}

impl Target {
    /// The most the error may be.
    pub fn limit(self) -> f64 {
        match self {
            Target::Kg(x) | Target::ErrorBound(x) => x,
        }
    }
}

/// How many clusters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClusterCount {
    /// Find the count that gives the smallest file (a descent over the count).
    Auto,
    /// Exactly this many before repair (repair may leave fewer).
    Fixed(usize),
}

/// Encoder options.
#[derive(Debug, Clone)]
pub struct Options {
    /// Rate target.
    pub target: Target,
    /// Number of clusters.
    pub clusters: ClusterCount,
    /// Clustering method.
    pub method: Method,
    /// L_p norm of the trajectory distance (eq. 3.1); `None`: the method's own.
    pub distance_norm: Option<f64>,
    /// Connected parts of a cluster with at most this many vertices are
    /// drowned into the surrounding cluster.
    pub small_part: usize,
    /// Seed of the random clustering.
    pub seed: u64,
    /// Rounds of k-subspace refinement after clustering (0: none).
    pub refine_rounds: usize,
    /// Fixed basis size instead of the one the target implies.
    pub basis_size: Option<usize>,
    /// Drop the permutation back to the input order.
    pub reorder: bool,
    /// Bits of the quantisation grid over the largest extent of the animation.
    pub grid_bits: u32,
    /// Most frames of a temporal segment (format 5): a longer animation is
    /// split into `ceil(F / segment_frames)` segments of near-equal length,
    /// each with its own clustering and PCA, encoded independently (and in
    /// parallel). The default, [`Options::DEFAULT_SEGMENT_FRAMES`], keeps
    /// the corpus (48 and 400 frames) one segment.
    pub segment_frames: usize,
    /// Working memory (bytes) one segment's encoding may be estimated to
    /// need: a segment has at most [`Options::segment_length`] frames, so
    /// that wide meshes get shorter segments (0: no bound, `segment_frames`
    /// alone decides). The estimate is
    /// [`Options::SEGMENT_BYTES_PER_VERTEX_FRAME`] bytes per vertex and
    /// frame; the streaming encoder has up to one segment per thread in
    /// flight. The default, [`Options::DEFAULT_SEGMENT_MEMORY`], leaves
    /// meshes of up to about 8,500 vertices at `segment_frames`.
    pub segment_memory: usize,
    /// Whether the temporal segments of a long animation may share one
    /// model (format 6, FORMAT.md section 1.1): one clustering and one set
    /// of coefficients, from an encode of frames spread over the whole
    /// animation, and per segment only its bases and means. The encoder
    /// takes it when it meets a KG target, else it codes every segment on
    /// its own. `false`: every segment on its own.
    pub shared_model: bool,
    /// Also search with every candidate file requantised, and keep the
    /// smaller file. Rate-distortion optimised quantisation requantises
    /// the coefficients in coding order against their prediction, and
    /// every basis column along time against its temporal predictor, each
    /// level chosen by squared error plus [`Options::RDOQ_COEF_SLOPE`] (or
    /// [`Options::RDOQ_BASIS_SLOPE`]) squared coefficient steps per bit of
    /// the adaptive models. By default only the last full search (on the
    /// model the plain search chose) requantises its files; with `rdoq`
    /// a second encode searches with every candidate requantised (the rate
    /// control finds the step that meets the target with it) and the
    /// encoder keeps the smaller of the two files. Off by default: the
    /// gain (up to 5 %, docs/experiments.md section 3.9) costs about twice
    /// the encode time.
    pub rdoq: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            target: Target::Kg(0.1),
            clusters: ClusterCount::Auto,
            method: Method::KMeansL1,
            distance_norm: None,
            small_part: 10,
            seed: 1,
            refine_rounds: 4,
            basis_size: None,
            reorder: false,
            grid_bits: 20,
            segment_frames: Options::DEFAULT_SEGMENT_FRAMES,
            segment_memory: Options::DEFAULT_SEGMENT_MEMORY,
            shared_model: true,
            rdoq: false,
        }
    }
}

impl Options {
    /// The grid sizes the format and the f32 output support.
    pub const GRID_BITS: RangeInclusive<u32> = 8..=24;

    /// The default [`Options::segment_frames`]: 512 frames (about 20 s at
    /// 25 fps). Every frame of a segment shares its basis, so a longer
    /// segment amortises its bases over more frames; past a few hundred
    /// frames the motion changes and the PCA needs more components per
    /// frame than a new basis costs (BENCHMARKS.md, "Temporal segments").
    pub const DEFAULT_SEGMENT_FRAMES: usize = 512;

    /// The default [`Options::segment_memory`]: 640 MiB.
    pub const DEFAULT_SEGMENT_MEMORY: usize = 640 << 20;

    /// Bytes of working memory per vertex and frame that encoding a segment
    /// is estimated to need: the geometry trajectories in `f64` grid units
    /// (24), each cluster's centred copy of them (24), the coordinates in
    /// the global subspace, the global PCA's products and the segment's
    /// input frames; measured at 107-127 on the scaling study's animations
    /// (BENCHMARKS.md, "Scaling").
    pub const SEGMENT_BYTES_PER_VERTEX_FRAME: usize = 128;

    /// The slope of [`Options::rdoq`] on the coefficients: a bit is worth
    /// this many squared coefficient steps of trajectory error (one value
    /// for every sequence, from the corpus: docs/experiments.md, section 3.9).
    pub const RDOQ_COEF_SLOPE: f64 = 0.1;

    /// The slope of [`Options::rdoq`] on the basis values, in the same
    /// units as [`Options::RDOQ_COEF_SLOPE`].
    pub const RDOQ_BASIS_SLOPE: f64 = 0.05;

    /// The slope on the basis values of the default's last search (the
    /// model the plain search chose, searched with its files
    /// requantised): twice [`Options::RDOQ_BASIS_SLOPE`], which keeps the
    /// file's STED at or below the plain file's where the latter would
    /// raise it (a coarser basis moves a cluster's vertices together;
    /// docs/experiments.md, section 3.9).
    pub const LAST_SEARCH_BASIS_SLOPE: f64 = 0.1;

    /// Fewest frames [`Options::segment_length`] gives.
    pub const MIN_SEGMENT_FRAMES: usize = 16;

    /// Most frames of a segment of an animation of `vertex_count` vertices:
    /// `segment_frames`, or fewer so that one segment's estimated working
    /// memory stays within `segment_memory` (not below
    /// [`Options::MIN_SEGMENT_FRAMES`] nor above `segment_frames`). A
    /// segment is fitted on its frames and up to a tenth more on either
    /// side, so the budget holds 1.2 times its length.
    pub fn segment_length(&self, vertex_count: usize) -> usize {
        Self::frames_within(self.segment_frames, self.segment_memory, vertex_count)
    }

    /// Frames of the subsample that a model the segments share is fitted
    /// on (format 6, [`Options::shared_model`]): [`Options::segment_length`],
    /// or the default segment length within the same memory budget (the
    /// default one if none is set) when that is longer. Short segments are
    /// asked for their random access and decoder memory; the shared model
    /// codes the segments only as well as its subsample samples the motion
    /// (dance-2000 in segments of 128 frames: 576,696 bytes with a
    /// subsample of 128 frames, 306,273 with 500; BENCHMARKS.md).
    pub fn shared_sample_length(&self, vertex_count: usize) -> usize {
        let memory = match self.segment_memory {
            0 => Self::DEFAULT_SEGMENT_MEMORY,
            m => m,
        };
        let default = Self::frames_within(Self::DEFAULT_SEGMENT_FRAMES, memory, vertex_count);
        self.segment_length(vertex_count).max(default)
    }

    /// At most `frames`, fewer so that one segment's estimated working
    /// memory stays within `memory` bytes (0: no bound), and not below
    /// [`Options::MIN_SEGMENT_FRAMES`].
    fn frames_within(frames: usize, memory: usize, vertex_count: usize) -> usize {
        if memory == 0 {
            return frames;
        }
        let per_frame = Self::SEGMENT_BYTES_PER_VERTEX_FRAME.saturating_mul(vertex_count.max(1));
        let fit = (memory / 6 * 5 / per_frame).max(Self::MIN_SEGMENT_FRAMES);
        frames.min(fit)
    }

    /// Checks that every option is in its range.
    pub fn check(&self) -> Result<(), OptionError> {
        match self.target {
            Target::Kg(p) if !(p > 0.0 && p.is_finite()) => return Err(OptionError::Kg(p)),
            Target::ErrorBound(d) if !(d > 0.0 && d.is_finite()) => {
                return Err(OptionError::ErrorBound(d))
            }
            _ => {}
        }
        match self.clusters {
            ClusterCount::Fixed(0) => return Err(OptionError::NoClusters),
            ClusterCount::Fixed(n) if n > MAX_CLUSTERS as usize => {
                return Err(OptionError::TooManyClusters {
                    count: n,
                    max: MAX_CLUSTERS as usize,
                })
            }
            _ => {}
        }
        match self.distance_norm {
            Some(p) if !(p >= 1.0 && p.is_finite()) => return Err(OptionError::DistanceNorm(p)),
            _ => {}
        }
        if !Self::GRID_BITS.contains(&self.grid_bits) {
            return Err(OptionError::GridBits(self.grid_bits));
        }
        if self.segment_frames == 0 {
            return Err(OptionError::SegmentFrames);
        }
        Ok(())
    }
}

/// Which option is out of range, with the value given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OptionError {
    /// The KG target is not a positive number.
    Kg(f64),
    /// The PCA error bound is not a positive number.
    ErrorBound(f64),
    /// A fixed cluster count of 0.
    NoClusters,
    /// A fixed cluster count above the format's limit.
    TooManyClusters {
        /// The count asked for.
        count: usize,
        /// The limit.
        max: usize,
    },
    /// A distance norm that is not a number of at least 1.
    DistanceNorm(f64),
    /// Grid bits outside [`Options::GRID_BITS`](Options::GRID_BITS).
    GridBits(u32),
    /// Segments of 0 frames.
    SegmentFrames,
}

impl fmt::Display for OptionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OptionError::Kg(p) => write!(f, "the KG target must be a positive number, not {p}"),
            OptionError::ErrorBound(d) => {
                write!(f, "the error bound must be a positive number, not {d}")
            }
            OptionError::NoClusters => f.write_str("the cluster count must be at least 1"),
            OptionError::TooManyClusters { count, max } => {
                write!(f, "the cluster count must be at most {max}, not {count}")
            }
            OptionError::DistanceNorm(p) => {
                write!(f, "the distance norm must be a number >= 1, not {p}")
            }
            OptionError::GridBits(b) => write!(
                f,
                "the grid must have between {} and {} bits, not {b}",
                Options::GRID_BITS.start(),
                Options::GRID_BITS.end()
            ),
            OptionError::SegmentFrames => f.write_str("a segment must have at least 1 frame"),
        }
    }
}

impl std::error::Error for OptionError {}
