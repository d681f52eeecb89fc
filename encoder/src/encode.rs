//! The driver: takes an [`Animation`] and [`Options`], gives the [`Encoded`]
//! file. It prepares the animation once, then for each cluster count tried
//! clusters the vertices, fits the [`Model`], runs the rate control on it
//! and refines the clustering while the file shrinks; `ClusterCount::Auto`
//! descends over the count (thesis 3.4, 4.1), skipping counts that cannot
//! meet the target.
//!
//! Whatever the target and the path (a fixed or searched basis, a fixed or
//! searched cluster count, refined or not), the file returned has been
//! decoded by the decoder crate and measured within the target, and
//! [`Encoded`] carries those figures. When no setting of the options given
//! meets the target, the driver tries a few other options (a finer grid,
//! other cluster counts, a chosen basis), and the error
//! ([`EncodeError::Unreachable`]) carries the closest file it measured and
//! the first change that it verified meets the target, if any does.

use crate::animation::Animation;
use crate::bitstream::container::{self, Header, SegmentBody};
use crate::cluster::{self, ClusterInput, ClusterOptions, Method};
use crate::error::{Change, EncodeError, Reached, Suggestion, Unreachable};
use crate::metrics::ErrorAccumulator;
use crate::model::{goal, verified, Encoded, Model};
use crate::options::{ClusterCount, Options};
use crate::prepare::{Prepared, Segment};
use crate::ratecontrol::Measured;
use crate::ratecontrol::{self, Effort, Hint, Outcome, RateModel, Searched};
use crate::refine::refine;
use crate::timing::{Stage, StageTimes};
use dymesh_decoder::codec::format::{Chunk, TimeBase};
use dymesh_decoder::limits::MAX_CLUSTERS;
use rayon::prelude::*;
use std::ops::Range;

/// Encodes `anim` as `opts` asks.
pub fn encode(anim: &Animation, opts: &Options) -> Result<Encoded, EncodeError> {
    Ok(encode_timed(anim, opts)?.0)
}

/// [`encode`], and where it spent its time (for a file of several
/// segments, summed over them).
pub fn encode_timed(
    anim: &Animation,
    opts: &Options,
) -> Result<(Encoded, StageTimes), EncodeError> {
    if anim.frame_count > opts.segment_frames && opts.segment_frames > 0 {
        return encode_segmented(anim, opts);
    }
    let prep = Prepared::new(anim, opts)?;
    let encoded = encode_prepared(&prep, opts)?;
    Ok((encoded, prep.stage_times()))
}

/// The frame ranges of the temporal segments of `frames` frames with at
/// most `most` each: `ceil(frames / most)` segments of near-equal length
/// (the first `frames % count` one frame longer).
pub fn segment_ranges(frames: usize, most: usize) -> Vec<Range<usize>> {
    let count = frames.div_ceil(most.max(1)).max(1);
    let (base, extra) = (frames / count, frames % count);
    let mut at = 0;
    (0..count)
        .map(|i| {
            let n = base + usize::from(i < extra);
            at += n;
            at - n..at
        })
        .collect()
}

/// The frames a segment's clustering and PCAs are fitted on: its own and,
/// past each border with another segment, `segment_overlap` of the
/// neighbour's. A PCA's error grows toward the ends of the frames it is
/// fitted on; fitted past its borders, a segment's border frames are as
/// well coded as its inner ones, so playback shows no pop where segments
/// meet.
fn fitted_range(own: &Range<usize>, frames: usize) -> Range<usize> {
    let o = segment_overlap(own.len());
    own.start.saturating_sub(o)..(own.end + o).min(frames)
}

/// Weight of a segment's border frame (one it shares a border with another
/// segment at) in its coefficients' fit, falling linearly to 1 over
/// [`border_taper`] frames: the coefficients' quantisation noise is largest
/// where the basis vectors are, toward a segment's ends, and a border
/// frame's error would otherwise stand above its segment's average, and
/// above its neighbour's across the border.
const BORDER_WEIGHT: f64 = 64.0;

/// Frames over which a segment of `len` frames weighs its borders up (at
/// most 5, fewer in short segments).
fn border_taper(len: usize) -> usize {
    (len / 20).clamp(1, 5)
}

/// Weights of a segment's frames in its coefficients' fit: up at borders
/// with another segment ([`BORDER_WEIGHT`]).
fn border_weights(own: &Range<usize>, frames: usize) -> Vec<f64> {
    let n = own.len();
    let taper = border_taper(n);
    let mut out = vec![1.0; n];
    for i in 0..taper.min(n) {
        let w = 1.0 + (BORDER_WEIGHT - 1.0) * (1.0 - i as f64 / taper as f64);
        if own.start > 0 {
            out[i] = f64::max(out[i], w);
        }
        if own.end < frames {
            out[n - 1 - i] = f64::max(out[n - 1 - i], w);
        }
    }
    out
}

/// Frames of overlap for a segment of `len` frames (see [`fitted_range`]):
/// a tenth of it, at least 1.
fn segment_overlap(len: usize) -> usize {
    len.div_ceil(10).max(1)
}

/// Frames `range` of `anim` as an animation of their own.
fn frames_of(anim: &Animation, range: Range<usize>) -> Animation {
    let per_frame = 3 * anim.vertex_count;
    Animation {
        vertex_count: anim.vertex_count,
        frame_count: range.len(),
        positions: anim.positions[range.start * per_frame..range.end * per_frame].to_vec(),
        triangles: anim.triangles.clone(),
        groups: anim.groups.clone(),
        time: anim.time,
    }
}

/// Encodes an animation longer than `opts.segment_frames` as temporal
/// segments (format 5): the mesh is coded once (welded on the whole
/// trajectories) on one grid over every frame; each segment is encoded on
/// its own, in parallel, with the whole pipeline (clustering, PCA, rate
/// control), to the target against its own frames. A KG target met by
/// every segment is met by the file: its squared error and its squared
/// denominator `||B - E(B)||^2` are both sums over frames. The file
/// assembled is decoded and measured against the whole input like any
/// other.
fn encode_segmented(
    anim: &Animation,
    opts: &Options,
) -> Result<(Encoded, StageTimes), EncodeError> {
    opts.check()?;
    // Validates the animation and codes the mesh once.
    let whole = Prepared::global_mesh(anim, opts)?;
    let (mesh, grid) = (&whole.0, whole.1);
    let ranges = segment_ranges(anim.frame_count, opts.segment_frames);
    let done: Vec<(Encoded, StageTimes)> = ranges
        .par_iter()
        .map(|r| {
            let part = frames_of(anim, r.clone());
            let wide = fitted_range(r, anim.frame_count);
            let fitted = frames_of(anim, wide.clone());
            let window = r.start - wide.start..r.end - wide.start;
            let segment = Segment {
                mesh: mesh.clone(),
                grid,
                fitted: &fitted,
                window,
                weights: border_weights(r, anim.frame_count),
            };
            let prep = Prepared::for_segment(&part, opts, segment)?;
            let e = encode_prepared(&prep, opts)?;
            Ok((e, prep.stage_times()))
        })
        .collect::<Result<_, EncodeError>>()?;
    let bodies: Vec<SegmentBody> = done
        .iter()
        .map(|(e, _)| SegmentBody::of_file(&e.bytes))
        .collect::<Option<_>>()
        .ok_or(EncodeError::Internal(dymesh_decoder::Error::InvalidHeader))?;
    let first = &done[0].0.bytes;
    let info = Header::parse(first).map_err(EncodeError::Internal)?;
    let global = |c: Chunk| {
        let e = &info.chunks[c.index()];
        &first[e.offset as usize..][..e.length as usize]
    };
    let globals = [Chunk::Conn, Chunk::Vmap, Chunk::Tris, Chunk::Grup].map(global);
    let mut header = info;
    header.time = anim.time.map(|t| TimeBase {
        rate_numerator: t.rate.numerator,
        rate_denominator: t.rate.denominator,
        start: t.start,
    });
    let bytes = container::write_segmented(&header, globals, &bodies);
    let mut times = StageTimes::default();
    for (_, t) in &done {
        times.add(t);
    }
    let (e0, _) = &done[0];
    let encoded = Encoded {
        bytes,
        segment_frames: ranges.iter().map(|r| r.len()).collect(),
        ..e0.clone()
    };
    let order = opts.reorder.then_some(&mesh.input_of_output[..]);
    let report = ErrorAccumulator::new(anim)
        .measure(&encoded.bytes, order)
        .map_err(EncodeError::Internal)?;
    let measured = Measured {
        kg: report.kg_percent,
        edge: report.edge_error,
    };
    if !goal(opts.target).met(&measured) {
        return Err(EncodeError::Unverified {
            target: opts.target,
            measured: goal(opts.target).error(&measured),
        });
    }
    Ok((
        Encoded {
            kg: measured.kg,
            edge_error: measured.edge,
            ..encoded
        },
        times,
    ))
}

/// Clusters the vertices as `opts` asks (`clusters` of them, before repair),
/// on the prepared trajectories and their global subspace coordinates.
pub fn cluster_vertices(prep: &Prepared, opts: &Options, clusters: usize) -> Vec<u32> {
    prep.clock.timed(Stage::Clustering, || {
        if clusters <= 1 {
            return vec![0; prep.anim.vertex_count];
        }
        let dim = (2 * clusters).clamp(16, 64);
        let features = prep.cluster_features(dim);
        let input = ClusterInput {
            vertex_count: prep.anim.vertex_count,
            frames: prep.anim.frame_count,
            trajectories: &prep.trajectories,
            features: &features,
            feature_dim: dim.min(prep.subspace_rank()),
            triangles: &prep.anim.triangles,
        };
        let mut copts = ClusterOptions {
            method: opts.method,
            clusters,
            small_part: opts.small_part,
            seed: opts.seed,
            ..Default::default()
        };
        if let Some(p) = opts.distance_norm {
            copts.distance_norm = p;
        } else if opts.method == Method::KMeansL2 {
            copts.distance_norm = 2.0;
        }
        cluster::cluster(&input, &copts)
    })
}

/// A clustering, its model and the best file the rate control found for it.
struct Trial<'p> {
    model: Model<'p>,
    searched: Searched,
}

impl Trial<'_> {
    fn len(&self) -> usize {
        self.searched.candidate.bytes.len()
    }
}

/// The closer of two files measured (in `opts`' target measure).
fn closer(a: Option<Reached>, b: Option<Reached>, opts: &Options) -> Option<Reached> {
    match (a, b) {
        (Some(a), Some(b)) => {
            let t = opts.target;
            let b_closer = b.error(t) < a.error(t)
                || (b.error(t) == a.error(t) && b.bytes < a.bytes)
                || (a.error(t).is_nan() && !b.error(t).is_nan());
            Some(if b_closer { b } else { a })
        }
        (a, b) => a.or(b),
    }
}

/// The rate control for one clustering at `effort`: the file found, or the
/// closest one measured.
fn search_model(
    prep: &Prepared,
    model: &Model,
    opts: &Options,
    effort: Effort,
    hint: Hint,
) -> Result<Result<Searched, Option<Reached>>, EncodeError> {
    let outcome = prep.clock.timed(Stage::RateSearch, || {
        ratecontrol::search(model, goal(opts.target), opts.basis_size, effort, hint)
    })?;
    Ok(match outcome {
        Outcome::Met(s) => Ok(s),
        Outcome::Missed(c) => Err(c.map(|c| Reached {
            kg: c.measured.kg,
            edge_error: c.measured.edge,
            clusters: model.cluster_count(),
            basis_sizes: c.sizes,
            bytes: c.len,
        })),
    })
}

/// Encodes with a prepared animation: a fixed cluster count, or the descent
/// over the count that `ClusterCount::Auto` asks for. When no setting of
/// `opts` meets the target, other options are tried for the error's
/// suggestion (see the module documentation).
///
/// Every clustering tried is judged by an [`Effort::Estimate`] search (the
/// levels compared on undecoded files, the winner decoded); the clustering
/// that is kept in the end gets an [`Effort::Full`] search. Each search
/// starts from what the one before learned ([`Hint`]), in the fixed order
/// the counts are tried in.
pub fn encode_prepared(prep: &Prepared, opts: &Options) -> Result<Encoded, EncodeError> {
    match attempt(prep, opts)? {
        Ok(e) => Ok(e),
        Err(closest) => Err(EncodeError::Unreachable(Box::new(alternatives(
            prep.input, opts, closest,
        )?))),
    }
}

/// The file, or the closest one measured.
type Attempt = Result<Encoded, Option<Reached>>;

/// [`encode_prepared`] without the alternatives.
fn attempt(prep: &Prepared, opts: &Options) -> Result<Attempt, EncodeError> {
    // Each count is judged after one refinement round (refined clusterings
    // favour other counts than raw ones); the winner gets the remaining rounds.
    let during_descent = opts.refine_rounds.min(1);
    let mut hint = Hint::default();
    let mut closest: Option<Reached> = None;
    let mut at = |k: usize| -> Result<Option<Trial>, EncodeError> {
        let model = Model::new(prep, cluster_vertices(prep, opts, k));
        match search_model(prep, &model, opts, Effort::Estimate, hint)? {
            Ok(searched) => {
                let first = Trial { model, searched };
                let trial = refine_while_smaller(prep, opts, first, during_descent)?;
                hint = trial.searched.hint;
                Ok(Some(trial))
            }
            Err(c) => {
                closest = closer(closest.take(), c, opts);
                Ok(None)
            }
        }
    };
    let best = match opts.clusters {
        ClusterCount::Fixed(k) => at(k.min(prep.anim.vertex_count))?,
        ClusterCount::Auto => {
            ratecontrol::descend_cluster_count(prep.anim.vertex_count, &mut at, Trial::len)?
                .map(|(t, _)| t)
        }
    };
    let Some(best) = best else {
        return Ok(Err(closest));
    };
    let Trial { model, searched } =
        refine_while_smaller(prep, opts, best, opts.refine_rounds - during_descent)?;
    // The full search starts over from the estimates; keep the smaller.
    let candidate = match search_model(prep, &model, opts, Effort::Full, searched.hint)? {
        Ok(last) if last.candidate.bytes.len() <= searched.candidate.bytes.len() => last.candidate,
        _ => searched.candidate,
    };
    verified(prep, opts.target, model.encoded(candidate)).map(Ok)
}

/// The changes of options tried when `opts` cannot meet its target, in
/// order: a chosen basis instead of a fixed one, the finest grid, one
/// cluster, the count chosen or more clusters, then the finest grid with
/// each of those.
fn candidate_changes(opts: &Options, vertex_count: usize) -> Vec<Vec<Change>> {
    let finest = *Options::GRID_BITS.end();
    let mut single: Vec<Change> = Vec::new();
    let most = vertex_count.min(MAX_CLUSTERS as usize);
    match opts.clusters {
        ClusterCount::Fixed(k) => {
            if k != 1 {
                single.push(Change::Clusters(ClusterCount::Fixed(1)));
            }
            single.push(Change::Clusters(ClusterCount::Auto));
            if k < most {
                single.push(Change::Clusters(ClusterCount::Fixed((4 * k).min(most))));
            }
        }
        ClusterCount::Auto => {
            single.push(Change::Clusters(ClusterCount::Fixed(1)));
            if most > 8 {
                single.push(Change::Clusters(ClusterCount::Fixed(most.min(32))));
            }
        }
    }
    let mut all: Vec<Vec<Change>> = Vec::new();
    if opts.basis_size.is_some() {
        all.push(vec![Change::BasisSize(None)]);
    }
    if opts.grid_bits < finest {
        all.push(vec![Change::GridBits(finest)]);
        if opts.basis_size.is_some() {
            all.push(vec![Change::GridBits(finest), Change::BasisSize(None)]);
        }
    }
    all.extend(single.iter().map(|&c| vec![c]));
    if opts.grid_bits < finest {
        all.extend(single.iter().map(|&c| vec![Change::GridBits(finest), c]));
    }
    all
}

/// The error for `opts`, whose closest file was `closest`: with the first
/// change of [`candidate_changes`] that meets the target (encoded, decoded
/// and measured like any file), if one does.
fn alternatives(
    anim: &Animation,
    opts: &Options,
    closest: Option<Reached>,
) -> Result<Unreachable, EncodeError> {
    let mut tried = Vec::new();
    for changes in candidate_changes(opts, anim.vertex_count) {
        let mut o = opts.clone();
        for c in &changes {
            match *c {
                Change::GridBits(b) => o.grid_bits = b,
                Change::Clusters(k) => o.clusters = k,
                Change::BasisSize(n) => o.basis_size = n,
            }
        }
        let met = match Prepared::new(anim, &o) {
            Ok(prep) => attempt(&prep, &o)?.ok(),
            // A grid that cannot hold these coordinates.
            Err(EncodeError::Animation(_)) => None,
            Err(e) => return Err(e),
        };
        match met {
            Some(e) => {
                let reached = Reached {
                    kg: e.kg,
                    edge_error: e.edge_error,
                    clusters: e.basis_sizes.len(),
                    basis_sizes: e.basis_sizes,
                    bytes: e.bytes.len(),
                };
                return Ok(Unreachable {
                    target: opts.target,
                    closest,
                    suggestion: Some(Suggestion { changes, reached }),
                    tried,
                });
            }
            None => tried.push(changes),
        }
    }
    Ok(Unreachable {
        target: opts.target,
        closest,
        suggestion: None,
        tried,
    })
}

/// Up to `rounds` rounds of k-subspace refinement, kept while the file
/// shrinks. A round is two assignment steps (each vertex to the cluster
/// whose subspace codes it cheapest, see [`refine`], then the cluster PCAs
/// again) and one rate search; a clustering whose search misses the target
/// ends the rounds.
fn refine_while_smaller<'p>(
    prep: &'p Prepared,
    opts: &Options,
    mut best: Trial<'p>,
    rounds: usize,
) -> Result<Trial<'p>, EncodeError> {
    for _ in 0..rounds {
        let c = &best.searched.candidate;
        if c.sizes.len() < 2 {
            break;
        }
        let labels = refine(&best.model, &c.sizes, c.step, opts.small_part);
        if labels == best.model.labels() {
            break;
        }
        // A second assignment step against the moved clusters' own PCAs
        // (same sizes and step): a round gets closer to a fixed point of
        // the k-subspace iteration before the rate control judges it.
        let mut model = Model::new(prep, labels);
        let again = refine(&model, &c.sizes, c.step, opts.small_part);
        if again != model.labels() {
            model = Model::new(prep, again);
        }
        let hint = best.searched.hint;
        let Ok(searched) = search_model(prep, &model, opts, Effort::Estimate, hint)? else {
            break;
        };
        let next = Trial { model, searched };
        if next.len() >= best.len() {
            break;
        }
        best = next;
    }
    Ok(best)
}

#[cfg(test)]
mod segment_border_tests {
    use super::*;

    #[test]
    fn segments_are_fitted_past_inner_borders_only() {
        assert_eq!(fitted_range(&(0..100), 300), 0..110);
        assert_eq!(fitted_range(&(100..200), 300), 90..210);
        assert_eq!(fitted_range(&(200..300), 300), 190..300);
        assert_eq!(fitted_range(&(0..5), 10), 0..6);
    }

    #[test]
    fn border_frames_weigh_up_at_inner_borders_only() {
        let w = border_weights(&(0..100), 200);
        assert_eq!(w[0], 1.0);
        assert_eq!(w[99], BORDER_WEIGHT);
        assert!(w[94] == 1.0 && w[95] > 1.0 && w[95] < w[96]);
        let w = border_weights(&(100..200), 200);
        assert_eq!((w[0], w[99]), (BORDER_WEIGHT, 1.0));
        let w = border_weights(&(10..16), 30);
        assert_eq!(w, vec![BORDER_WEIGHT, 1.0, 1.0, 1.0, 1.0, BORDER_WEIGHT]);
    }
}
