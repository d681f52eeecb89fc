//! The options commands share: how a glTF input is sampled (`--animation`,
//! `--fps`: `encode` and `eval`, so that eval reads the original as encode
//! did), the rate options of every encoding command (`--kg`, `--clusters`,
//! ...), and the parsers of their values.

use crate::failure::Failure;
use clap::Args;
use dymesh_encoder::cluster::Method;
use dymesh_encoder::io::gltf_import::ImportOptions;
use dymesh_encoder::{ClusterCount, Options, Target};

/// How a glTF input is read.
#[derive(Args, Clone)]
pub(crate) struct InputArgs {
    /// glTF input: which animation to sample, by index (default 0, the first; `dymesh info FILE.glb` lists them).
    /// For a .glb/.gltf output: the animations to bake (repeat it or give a list, `--animation 0,2`; default all).
    #[arg(long, value_name = "N", value_delimiter = ',')]
    animation: Vec<usize>,
    /// glTF input: frames per second to sample at (default: the clip's key rate if it is at least 20 fps,
    /// or 30 fps for a CUBICSPLINE clip; sparser keys at 30 fps).
    #[arg(long, value_name = "RATE")]
    fps: Option<f64>,
}

impl InputArgs {
    /// How to sample the one clip of a .dym output: more than one
    /// `--animation` is refused.
    pub(crate) fn import_options(&self) -> Result<ImportOptions, Failure> {
        match self.animation[..] {
            [] | [_] => Ok(ImportOptions {
                fps: self.fps,
                animation: self.animation.first().copied(),
            }),
            _ => Err(Failure::BadInput(format!(
                "--animation {}: one animation is encoded into a .dym file; several go into a .glb or .gltf output",
                self.list()
            ))),
        }
    }

    /// The animations to bake into a glTF output (`None`: all of them).
    pub(crate) fn animations(&self) -> Option<Vec<usize>> {
        (!self.animation.is_empty()).then(|| self.animation.clone())
    }

    /// `--fps`.
    pub(crate) fn fps(&self) -> Option<f64> {
        self.fps
    }

    fn list(&self) -> String {
        let a: Vec<String> = self.animation.iter().map(|a| a.to_string()).collect();
        a.join(",")
    }

    /// The flags as they were given, for messages (`--animation 2 --fps 30`).
    pub(crate) fn given(&self) -> String {
        let mut out = vec![];
        if !self.animation.is_empty() {
            out.push(format!("--animation {}", self.list()));
        }
        if let Some(f) = self.fps {
            out.push(format!("--fps {f}"));
        }
        out.join(" ")
    }
}

#[derive(Args, Clone)]
pub(crate) struct RateArgs {
    /// Target KG error in percent: the smallest file at most this far from the input (default 0.1).
    #[arg(long, conflicts_with = "error")]
    kg: Option<f64>,
    /// PCA error bound (thesis eq. 3.6, in average edge lengths) instead of a KG target.
    #[arg(long)]
    error: Option<f64>,
    /// Number of clusters, or `auto` for the count that gives the smallest file.
    #[arg(long, default_value = "auto", value_parser = parse_clusters)]
    clusters: ClusterCount,
    /// Clustering method: kmeans-l1, kmeans-l2, facility, edge-collapse, edge-collapse-zero, random.
    #[arg(long, default_value = "kmeans-l1", value_parser = parse_method)]
    clustering: Method,
    /// L_p norm of the trajectory distance (thesis eq. 3.1) for k-means and facility location.
    #[arg(long)]
    distance_norm: Option<f64>,
    /// Connected parts of a cluster with at most this many vertices are drowned into the surrounding cluster.
    #[arg(long, default_value = "10")]
    small_part: usize,
    /// Seed of the random clustering.
    #[arg(long, default_value = "1")]
    seed: u64,
    /// Rounds of k-subspace refinement of the clustering (0 keeps the method's clusters as they are).
    #[arg(long, default_value = "4")]
    refine: usize,
    /// Fix the number of basis vectors instead of choosing it.
    #[arg(long)]
    basis: Option<usize>,
    /// Drop the permutation back to the input's vertex order (smaller files, vertices in traversal order).
    #[arg(long)]
    pub(crate) reorder: bool,
    /// Bits of the quantisation grid over the animation's largest extent.
    #[arg(long, default_value = "20")]
    grid_bits: u32,
    /// Most frames of a temporal segment: longer animations are split into segments of near-equal length, encoded in
    /// parallel; a segment is what a decoder holds and seeks within [default: 512, fewer for meshes so wide that a
    /// segment would need more than --segment-memory; given explicitly, exactly this maximum; shorter segments keep
    /// the default length's subsample for the model they share, and cost a few percent of size]
    #[arg(long)]
    segment_frames: Option<usize>,
    /// Working memory (MiB) one segment's encoding may be estimated to need, when --segment-frames is not given
    /// (one segment per thread is encoded at a time).
    #[arg(long, default_value_t = Options::DEFAULT_SEGMENT_MEMORY >> 20)]
    segment_memory: usize,
    /// Code every temporal segment with a clustering and coefficients of its own instead of the model the segments
    /// share by default (format 6: one subsample's clustering and coefficients, each segment its own bases).
    #[arg(long)]
    independent_segments: bool,
    /// Also search with every candidate requantised (rate-distortion optimised quantisation: each coefficient's
    /// and basis value's level chosen by error plus its bits under the coder's adaptive models; by default only the
    /// last search requantises) and keep the smaller file: up to 5 % smaller, never larger, about twice the encode
    /// time (docs/experiments.md, section 3.9).
    #[arg(long)]
    rdoq: bool,
}

impl RateArgs {
    pub(crate) fn options(&self) -> Options {
        let target = match (self.kg, self.error) {
            (_, Some(e)) => Target::ErrorBound(e),
            (Some(k), None) => Target::Kg(k),
            (None, None) => Target::Kg(0.1),
        };
        Options {
            target,
            clusters: self.clusters,
            method: self.clustering,
            distance_norm: self.distance_norm,
            small_part: self.small_part,
            seed: self.seed,
            refine_rounds: self.refine,
            basis_size: self.basis,
            reorder: self.reorder,
            grid_bits: self.grid_bits,
            segment_frames: self
                .segment_frames
                .unwrap_or(Options::DEFAULT_SEGMENT_FRAMES),
            segment_memory: match self.segment_frames {
                Some(_) => 0,
                None => self.segment_memory.saturating_mul(1 << 20),
            },
            shared_model: !self.independent_segments,
            rdoq: self.rdoq,
        }
    }
}

pub(crate) fn parse_clusters(s: &str) -> Result<ClusterCount, String> {
    if s == "auto" {
        return Ok(ClusterCount::Auto);
    }
    match s.parse::<usize>() {
        Ok(n) if n >= 1 => Ok(ClusterCount::Fixed(n)),
        _ => Err(format!(
            "expected `auto` or a count of at least 1, got `{s}`"
        )),
    }
}

pub(crate) fn parse_method(s: &str) -> Result<Method, String> {
    Method::parse(s).ok_or_else(|| {
        let names: Vec<&str> = Method::ALL.iter().map(|m| m.name()).collect();
        format!("unknown clustering `{s}` (one of: {})", names.join(", "))
    })
}
