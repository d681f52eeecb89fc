//! The driver: takes an [`Animation`] and [`Options`], gives the [`Encoded`]
//! file. It prepares the animation once, then for each cluster count tried
//! clusters the vertices, fits the [`Model`], refines the clustering once
//! from the encoding the rate control plans for it and judges the refined
//! clustering by an estimate search; `ClusterCount::Auto` descends over the
//! count (thesis 3.4, 4.1), two counts at a time when memory allows,
//! skipping counts that cannot meet the target. The best clustering, and a
//! runner-up close to it when memory lets both run at once, are refined
//! further while the file shrinks, and the smaller gets the full search.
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
use crate::decode::for_each_batch;
use crate::error::AnimationError;
use crate::error::{Change, EncodeError, Reached, Suggestion, Unreachable};
use crate::mesh;
use crate::metrics::{ErrorReport, ErrorSums, FrameTotals};
use crate::model::SegmentFigures;
use crate::model::{goal, verified, Encoded, Model};
use crate::options::{ClusterCount, Options, Target};
use crate::prepare::{check_shape, Grid, Prepared, Requantise, Segment};
use crate::ratecontrol::Measured;
use crate::ratecontrol::{self, Effort, Hint, Outcome, RateModel, Searched};
use crate::refine::refine;
use crate::shared::{self, SharedModel};
use crate::source::{FrameSource, Shape};
use crate::timing::{Stage, StageTimes};
use crate::weld::WeldStream;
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
    opts.check()?;
    either_quantisation(opts, |rq| {
        if anim.frame_count > opts.segment_length(anim.vertex_count) {
            return encode_segmented(Shape::of(anim), anim, opts, rq);
        }
        encode_whole(anim, opts, rq)
    })
}

/// `encode` ([`Requantise::Last`]: the plain search, its chosen model's
/// last full search requantised), or with [`Options::rdoq`] the smaller
/// of that file and the search over requantised files
/// ([`Requantise::Everywhere`]). Every file meets the target (each was
/// decoded and checked); neither way is the smaller at every point
/// (docs/experiments.md, section 3.9), so kept this way `--rdoq` never
/// costs bytes. The times are both encodes'.
fn either_quantisation(
    opts: &Options,
    encode: impl Fn(Requantise) -> Result<(Encoded, StageTimes), EncodeError>,
) -> Result<(Encoded, StageTimes), EncodeError> {
    if !opts.rdoq {
        return encode(Requantise::Last);
    }
    let plain = encode(Requantise::Last);
    let requantised = encode(Requantise::Everywhere);
    match (plain, requantised) {
        (Ok((a, mut times)), Ok((b, more))) => {
            times.add(&more);
            Ok((if b.bytes.len() < a.bytes.len() { b } else { a }, times))
        }
        // The other's error (a target one of the two missed) is moot.
        (Ok(a), Err(_)) | (Err(_), Ok(a)) => Ok(a),
        (Err(e), Err(_)) => Err(e),
    }
}

/// Encodes the animation of `shape` whose frames `frames` gives, reading
/// them from it a segment at a time: the streaming encoder. An animation
/// of one segment ([`Options::segment_length`] frames or fewer) is read
/// whole and encoded as [`encode_timed`] does; a longer one is encoded
/// segment by segment, with the frames of at most one segment per thread
/// in memory (docs/architecture.md, "Long animations"), and gives the same
/// bytes as [`encode_timed`] on the whole animation in memory.
pub fn encode_source(
    shape: Shape,
    frames: &dyn FrameSource,
    opts: &Options,
) -> Result<(Encoded, StageTimes), EncodeError> {
    opts.check()?;
    let (v, f) = (frames.vertex_count(), frames.frame_count());
    if f > opts.segment_length(v) {
        return either_quantisation(opts, |rq| encode_segmented(shape, frames, opts, rq));
    }
    let mut positions = Vec::new();
    frames.read_frames(0..f, &mut positions)?;
    let anim = shape.with_positions(v, f, positions);
    either_quantisation(opts, |rq| encode_whole(&anim, opts, rq))
}

/// One segment: the whole pipeline on the whole animation.
fn encode_whole(
    anim: &Animation,
    opts: &Options,
    rq: Requantise,
) -> Result<(Encoded, StageTimes), EncodeError> {
    let prep = Prepared::new(anim, opts)?.requantising(rq);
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

/// What a pass over the whole animation learns before any segment is
/// encoded ([`scan`]).
struct Scanned {
    /// The input's bounding box.
    lo: [f32; 3],
    hi: [f32; 3],
    /// Its welded vertex classes.
    weld: crate::weld::Weld,
    /// Its KG denominator and average edge, for the check of the file.
    totals: FrameTotals,
}

/// Reads every frame of `frames` once, `block` frames at a time (a second
/// time only if some vertices may be welded): checks that every position is
/// finite and gathers the bounding box, the weld and the error measures'
/// totals, all exactly as the whole-animation path computes them.
fn scan(shape: &Shape, frames: &dyn FrameSource, block: usize) -> Result<Scanned, EncodeError> {
    let (v, f) = (frames.vertex_count(), frames.frame_count());
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    let mut weld = WeldStream::new(v);
    let mut totals = FrameTotals::new(v, shape.triangles);
    let mut buf = Vec::new();
    let blocks = segment_ranges(f, block);
    for r in &blocks {
        frames.read_frames(r.clone(), &mut buf)?;
        if let Some(i) = buf.par_iter().position_first(|x| !x.is_finite()) {
            return Err(AnimationError::NonFinite {
                frame: r.start + i / 3 / v,
                vertex: i / 3 % v,
            }
            .into());
        }
        for p in buf.chunks_exact(3) {
            for a in 0..3 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        weld.hash(&buf);
        totals.add(&buf);
    }
    if weld.candidates() {
        for r in &blocks {
            frames.read_frames(r.clone(), &mut buf)?;
            weld.compare(&buf);
        }
    }
    Ok(Scanned {
        lo,
        hi,
        weld: weld.finish(),
        totals,
    })
}

/// What is kept of an encoded segment.
struct Done {
    body: SegmentBody,
    figures: SegmentFigures,
    times: StageTimes,
    /// The first segment's file, whose header and global chunks the file
    /// takes.
    file: Option<Vec<u8>>,
}

/// The header's time block for `shape`'s frame rate, if it has one.
fn time_base(shape: &Shape) -> Option<TimeBase> {
    shape.time.map(|t| TimeBase {
        rate_numerator: t.rate.numerator,
        rate_denominator: t.rate.denominator,
        start: t.start,
    })
}

/// Encodes an animation longer than one segment as temporal segments
/// (format 5), reading its frames from `frames` (the input in memory, or
/// a file read by range).
///
/// A first pass over the frames ([`scan`]) validates them and gives the
/// bounding box, the weld and the error measures' totals; the mesh is
/// coded once (welded on the whole trajectories) on one grid over every
/// frame. Each segment is then encoded on its own with the whole pipeline
/// (clustering, PCA, rate control), to the target against its own frames.
/// Segments are encoded in parallel, as many at once as there are threads:
/// each reads its frames just before it is encoded, and only its
/// compressed body is kept, so memory holds at most one segment's working
/// set per thread whatever the frame count. A KG target met by every
/// segment is met by the file: its squared error and its squared
/// denominator `||B - E(B)||^2` are both sums over frames. The file
/// assembled is decoded and measured against the whole input, segment by
/// segment, its frames read again.
fn encode_segmented(
    shape: Shape,
    frames: &dyn FrameSource,
    opts: &Options,
    rq: Requantise,
) -> Result<(Encoded, StageTimes), EncodeError> {
    let (v, f) = (frames.vertex_count(), frames.frame_count());
    let most = opts.segment_length(v);
    let ranges = segment_ranges(f, most);
    // Validates the animation's shape (its frames come in the scan).
    let header_only = shape.with_positions(v, 0, Vec::new());
    check_shape(&header_only, f)?;
    let scanned = scan(&shape, frames, most)?;
    let mesh = mesh::code_welded(&header_only, scanned.weld, !opts.reorder)?;
    let grid = Grid::fit_box(scanned.lo, scanned.hi, opts.grid_bits);
    if opts.shared_model {
        let shared = encode_shared(
            &shape,
            frames,
            opts,
            rq,
            &scanned.totals,
            &mesh,
            grid,
            &ranges,
        )?;
        if let Some(done) = shared {
            return Ok(done);
        }
    }
    let in_flight = rayon::current_num_threads().max(1);
    let mut done: Vec<Done> = Vec::with_capacity(ranges.len());
    for wave in ranges.chunks(in_flight) {
        let first = done.is_empty();
        let encoded: Vec<Done> = wave
            .par_iter()
            .enumerate()
            .map(|(i, r)| {
                // The segment's frames and the neighbours' it is fitted on.
                let wide = fitted_range(r, f);
                let mut positions = Vec::new();
                frames.read_frames(wide.clone(), &mut positions)?;
                let window = r.start - wide.start..r.end - wide.start;
                let own = positions[3 * v * window.start..3 * v * window.end].to_vec();
                let part = shape.with_positions(v, r.len(), own);
                let fitted = shape.with_positions(v, wide.len(), positions);
                let segment = Segment {
                    mesh: mesh.clone(),
                    grid,
                    fitted: &fitted,
                    window,
                    weights: border_weights(r, f),
                };
                let prep = Prepared::for_segment(&part, opts, segment)?.requantising(rq);
                let e = encode_prepared(&prep, opts)?;
                let body = SegmentBody::of_file(&e.bytes)
                    .ok_or(EncodeError::Internal(dymesh_decoder::Error::InvalidHeader))?;
                Ok(Done {
                    body,
                    figures: SegmentFigures::of(&e),
                    times: prep.stage_times(),
                    file: (first && i == 0).then_some(e.bytes),
                })
            })
            .collect::<Result<_, EncodeError>>()?;
        done.extend(encoded);
    }
    let first = done[0]
        .file
        .take()
        .ok_or(EncodeError::Internal(dymesh_decoder::Error::InvalidHeader))?;
    let info = Header::parse(&first).map_err(EncodeError::Internal)?;
    let global = |c: Chunk| {
        let e = &info.chunks[c.index()];
        &first[e.offset as usize..][..e.length as usize]
    };
    let globals = [Chunk::Conn, Chunk::Vmap, Chunk::Tris, Chunk::Grup].map(global);
    let mut header = info;
    header.time = time_base(&shape);
    let mut times = StageTimes::default();
    let mut bodies = Vec::with_capacity(done.len());
    let mut segments = Vec::with_capacity(done.len());
    for d in done {
        times.add(&d.times);
        bodies.push(d.body);
        segments.push(d.figures);
    }
    let bytes = container::write_segmented(&header, globals, None, &bodies);
    drop(bodies);
    let order = opts.reorder.then_some(&mesh.input_of_output[..]);
    let report = measure_source(&bytes, frames, order, &scanned.totals)?;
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
            bytes,
            basis_sizes: Vec::new(),
            cluster_sizes: Vec::new(),
            labels: Vec::new(),
            mesh: mesh.stats,
            coef_step: segments
                .iter()
                .map(|s| s.coef_step)
                .fold(f64::INFINITY, f64::min),
            kg: measured.kg,
            edge_error: measured.edge,
            segment_frames: segments.iter().map(|s| s.frames).collect(),
            segments,
        },
        times,
    ))
}

/// Share of the KG target's squared error budget the subsample of a
/// shared model is encoded to: the rest is left to the segments' bases,
/// fitted and quantised on their own frames. Against 0.85 and 0.97 on
/// three long sequences, the smallest files on two and within 0.4 % on the
/// third (BENCHMARKS.md, "The shared model").
const SHARED_SUBSAMPLE_TARGET: f64 = 0.92;

/// Encodes an animation longer than one segment with one model the
/// segments share (format 6, [`crate::shared`]): the whole pipeline on a
/// subsample of [`Options::shared_sample_length`] frames spread evenly over the
/// animation gives the clustering and coefficients; each segment is fitted
/// against them at every [`crate::shared::factor`], segments in
/// parallel, each reading its frames just before; the factors are chosen
/// together so that the file meets the KG target, and the file is decoded
/// and measured against the whole input. `None` where the shared model
/// does not serve: a target other than KG, a segment whose bases do not
/// fit the format at the shared shifts, a budget no choice meets, or a
/// measured file that misses the target; the caller then codes each
/// segment on its own.
#[allow(clippy::too_many_arguments)]
fn encode_shared(
    shape: &Shape,
    frames: &dyn FrameSource,
    opts: &Options,
    rq: Requantise,
    totals: &FrameTotals,
    mesh: &mesh::CodedMesh,
    grid: Grid,
    ranges: &[Range<usize>],
) -> Result<Option<(Encoded, StageTimes)>, EncodeError> {
    let Target::Kg(target) = opts.target else {
        return Ok(None);
    };
    let (v, f) = (frames.vertex_count(), frames.frame_count());
    let sampled = opts.shared_sample_length(v).min(f);
    let mut positions = Vec::with_capacity(3 * v * sampled);
    let mut frame = Vec::new();
    for i in 0..sampled {
        // The middle frame of each of `sampled` equal stretches.
        let at = ((2 * i + 1) * f / (2 * sampled)).min(f - 1);
        frames.read_frames(at..at + 1, &mut frame)?;
        positions.extend_from_slice(&frame);
    }
    let sub = shape.with_positions(v, sampled, positions);
    let sub_opts = Options {
        target: Target::Kg(target * SHARED_SUBSAMPLE_TARGET),
        ..opts.clone()
    };
    let segment = Segment {
        mesh: mesh.clone(),
        grid,
        fitted: &sub,
        window: 0..sampled,
        weights: Vec::new(),
    };
    let prep = Prepared::for_segment(&sub, &sub_opts, segment)?.requantising(rq);
    let e = match encode_prepared(&prep, &sub_opts) {
        Ok(e) => e,
        Err(EncodeError::Unreachable(_)) => return Ok(None),
        Err(err) => return Err(err),
    };
    let times = prep.stage_times();
    drop(prep);
    let order = opts.reorder.then_some(&mesh.input_of_output[..]);
    let model = SharedModel::fit(e.bytes, order, e.coef_step)?;
    let denominator = totals.kg_denominator();
    // A hair inside the target: the choice adds the segments' errors, the
    // file's check sums them in another order.
    let budget = (target / 100.0 * denominator).powi(2) * (1.0 - 1e-6);
    let in_flight = rayon::current_num_threads().max(1);
    let mut candidates = Vec::with_capacity(ranges.len());
    // The least error each segment can have, summed: once it passes the
    // budget, no choice meets the target (a subsample too sparse for the
    // motion), and the segments are coded on their own without fitting
    // the rest.
    let mut least = 0.0;
    for wave in ranges.chunks(in_flight) {
        let fitted: Vec<Vec<Option<shared::Fitted>>> = wave
            .par_iter()
            .map(|r| {
                let mut own = Vec::new();
                frames.read_frames(r.clone(), &mut own)?;
                model.fit_segment(&own, order)
            })
            .collect::<Result<_, EncodeError>>()?;
        for seg in &fitted {
            least += seg
                .iter()
                .flatten()
                .map(|c| c.squared_error)
                .fold(f64::INFINITY, f64::min);
        }
        // (A NaN, or a segment with no candidate, is a miss too.)
        let within = least <= budget;
        if !within {
            return Ok(None);
        }
        candidates.extend(fitted);
    }
    let Some(choice) = shared::allocate(&candidates, budget) else {
        return Ok(None);
    };
    let h = model.header();
    let mut bodies = Vec::with_capacity(ranges.len());
    let mut segments = Vec::with_capacity(ranges.len());
    for ((r, seg), &i) in ranges.iter().zip(&candidates).zip(&choice) {
        let Some(c) = &seg[i] else {
            return Ok(None);
        };
        bodies.push(SegmentBody {
            frames: r.len() as u32,
            cluster_count: h.cluster_count,
            basis_total: h.basis_total,
            coefficient_count: h.coefficient_count,
            max_basis: h.max_basis,
            basis_words: c.basis_words,
            chunks: [Vec::new(), c.basi.clone(), c.mean.clone(), Vec::new()],
        });
        let own = totals.kg_denominator_of(r.clone());
        segments.push(SegmentFigures {
            frames: r.len(),
            basis_sizes: e.basis_sizes.clone(),
            cluster_sizes: e.cluster_sizes.clone(),
            coef_step: e.coef_step,
            kg: 100.0 * c.squared_error.sqrt() / own.max(1e-300),
            bytes: c.bytes(),
        });
    }
    drop(candidates);
    let mut header = *h;
    header.time = time_base(shape);
    let globals = [Chunk::Conn, Chunk::Vmap, Chunk::Tris, Chunk::Grup].map(|c| model.chunk(c));
    let (clus, coef) = model.chunks();
    let bytes = container::write_segmented(&header, globals, Some([clus, coef]), &bodies);
    drop(bodies);
    let report = measure_source(&bytes, frames, order, totals)?;
    let measured = Measured {
        kg: report.kg_percent,
        edge: report.edge_error,
    };
    if !goal(opts.target).met(&measured) {
        return Ok(None);
    }
    Ok(Some((
        Encoded {
            bytes,
            basis_sizes: e.basis_sizes.clone(),
            cluster_sizes: e.cluster_sizes.clone(),
            labels: e.labels.clone(),
            mesh: mesh.stats,
            coef_step: e.coef_step,
            kg: measured.kg,
            edge_error: measured.edge,
            segment_frames: ranges.iter().map(Range::len).collect(),
            segments,
        },
        times,
    )))
}

/// Decodes `bytes` segment by segment and compares each segment's frames
/// with the same frames of `frames`, read again: the figures of
/// [`ErrorAccumulator::measure`] on the whole animation, bit for bit.
/// `order` as there.
fn measure_source(
    bytes: &[u8],
    frames: &dyn FrameSource,
    order: Option<&[u32]>,
    totals: &FrameTotals,
) -> Result<ErrorReport, EncodeError> {
    let mut sums = ErrorSums::default();
    let mut original = Vec::new();
    for_each_batch(bytes, order, None, |range, decoded| {
        frames.read_frames(range, &mut original)?;
        sums.add(&original, decoded);
        Ok::<(), EncodeError>(())
    })?;
    Ok(sums.report(totals.kg_denominator(), totals.average_edge()))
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
/// Every clustering tried is refined once (`refine_planned`) and judged
/// by an [`Effort::Estimate`] search (the levels compared on undecoded
/// files, the winner decoded). The best clustering, and a runner-up within
/// `RUNNER_UP_MARGIN` (3 %) of it when memory lets both run at once, get
/// the remaining refinement rounds; the smaller of the two gets an
/// [`Effort::Full`] search. The searches of a
/// batch of counts start from what the best clustering judged before it
/// learned ([`Hint`]), so that they do not depend on each other: the
/// counts of a batch are judged at the same time when memory allows
/// (`judge_together`), with the same result as one after the other.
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
    // favour other counts than raw ones); the finalists get the remaining
    // rounds.
    let during_descent = opts.refine_rounds.min(1);
    let together = judge_together(prep, opts);
    let mut hint = Hint::default();
    let mut closest: Option<Reached> = None;
    // The two smallest clusterings judged (size, count, labels, search),
    // the best first: the runner-up is kept as its labels, not its model.
    let mut finalists: Vec<(usize, usize, Vec<u32>, Searched)> = Vec::new();
    // What each clustering judged so far gave, by its labels as they came
    // and the hint it started from: counts whose clusterings come out the
    // same (a count above what the mesh's parts hold: the 30k demo's 5, 6
    // and 8 clusters all merge to the same 5) would repeat the same
    // deterministic work for the same result.
    let mut judged_before: Vec<(Vec<u32>, HintBits, Judgement)> = Vec::new();
    let mut at = |ks: &[usize]| -> Result<Vec<Option<Judged>>, EncodeError> {
        // Every count of a batch starts from the same hint (the best
        // clustering's so far), so that they may be judged at the same time.
        let start = hint;
        let clusterings: Vec<Vec<u32>> = if together {
            ks.par_iter()
                .map(|&k| cluster_vertices(prep, opts, k))
                .collect()
        } else {
            ks.iter()
                .map(|&k| cluster_vertices(prep, opts, k))
                .collect()
        };
        let judge = |labels: Vec<u32>| -> Result<Result<Trial, Option<Reached>>, EncodeError> {
            let model = Model::new(prep, labels);
            if during_descent > 0 {
                if let Some((t, as_it_came)) = refine_planned(prep, opts, &model, start)? {
                    if as_it_came.is_none_or(|n| n >= t.len()) {
                        return Ok(Ok(t));
                    }
                    // The clustering as it came, at the plan, is smaller than
                    // the refined one searched: search it too, keep the smaller.
                    return Ok(Ok(
                        match search_model(prep, &model, opts, Effort::Estimate, start)? {
                            Ok(searched) if searched.candidate.bytes.len() < t.len() => {
                                Trial { model, searched }
                            }
                            _ => t,
                        },
                    ));
                }
            }
            Ok(
                match search_model(prep, &model, opts, Effort::Estimate, start)? {
                    Ok(searched) => Ok(Trial { model, searched }),
                    Err(c) => Err(c),
                },
            )
        };
        // Each count's clustering is judged once: the counts of the batch
        // whose clustering was judged before (from the same hint), or comes
        // earlier in the batch, take that judgement.
        let key = HintBits::of(&start);
        let first_of = first_judgements(&clusterings, |labels| {
            judged_before
                .iter()
                .any(|(l, h, _)| *h == key && l == labels)
        });
        let todo: Vec<Vec<u32>> = clusterings
            .iter()
            .zip(&first_of)
            .filter(|(_, f)| f.is_some())
            .map(|(l, _)| l.clone())
            .collect();
        let fresh: Vec<_> = if together {
            todo.into_par_iter().map(judge).collect()
        } else {
            todo.into_iter().map(judge).collect()
        };
        let mut fresh: Vec<Option<Judging>> = fresh.into_iter().map(Some).collect();
        let mut out = Vec::with_capacity(ks.len());
        for ((&k, labels), first) in ks.iter().zip(clusterings).zip(first_of) {
            let judgement = match first.and_then(|i| fresh[i].take()) {
                Some(j) => {
                    let j = j?;
                    let record = match &j {
                        Ok(t) => Judgement::Met {
                            len: t.len(),
                            labels: t.model.labels().to_vec(),
                            searched: t.searched.clone(),
                        },
                        Err(c) => Judgement::Missed(c.clone()),
                    };
                    judged_before.push((labels, key, record));
                    j.map(Judged::Trial)
                }
                None => {
                    let (_, _, record) = judged_before
                        .iter()
                        .find(|(l, h, _)| *h == key && *l == labels)
                        .expect("a clustering judged before is recorded");
                    match record {
                        Judgement::Met {
                            len,
                            labels,
                            searched,
                        } => Ok(Judged::Again {
                            len: *len,
                            labels: labels.clone(),
                            searched: searched.clone(),
                        }),
                        Judgement::Missed(c) => Err(c.clone()),
                    }
                }
            };
            match judgement {
                Ok(trial) => {
                    if finalists.first().is_none_or(|f| trial.len() < f.0) {
                        hint = trial.searched().hint;
                    }
                    let entry = (
                        trial.len(),
                        k,
                        trial.labels().to_vec(),
                        trial.searched().clone(),
                    );
                    let at = finalists.partition_point(|f| f.0 <= entry.0);
                    finalists.insert(at, entry);
                    finalists.truncate(2);
                    out.push(Some(trial));
                }
                Err(c) => {
                    closest = closer(closest.take(), c, opts);
                    out.push(None);
                }
            }
        }
        Ok(out)
    };
    let best = match opts.clusters {
        ClusterCount::Fixed(k) => at(&[k.min(prep.anim.vertex_count)])?
            .pop()
            .flatten()
            .map(|t| (t, k)),
        ClusterCount::Auto => {
            ratecontrol::descend_cluster_count(prep.anim.vertex_count, &mut at, Judged::len)?
        }
    };
    let Some((best, best_k)) = best else {
        return Ok(Err(closest));
    };
    let best = best.into_trial(prep);
    let rounds = opts.refine_rounds - during_descent;
    // The runner-up, if its judged file is within `RUNNER_UP_MARGIN` of the
    // best's: the remaining rounds may reverse their order. Only when its
    // rounds run beside the best's (memory allows two clusterings at once):
    // one after the other they would double the time of the rounds for a
    // file that is mostly the same (30k x 800: 12 s more, the same bytes).
    let runner_up = finalists
        .into_iter()
        .find(|f| f.1 != best_k)
        .filter(|f| {
            together && rounds > 0 && (f.0 as f64) <= best.len() as f64 * (1.0 + RUNNER_UP_MARGIN)
        })
        .map(|(_, _, labels, searched)| Trial {
            model: Model::new(prep, labels),
            searched,
        });
    let finish = |t| refine_while_smaller(prep, opts, t, rounds);
    let (first, second) = match runner_up {
        None => (finish(best)?, None),
        Some(r) => {
            let (a, b) = rayon::join(|| finish(best), || finish(r));
            (a?, Some(b?))
        }
    };
    let Trial { model, searched } = match second {
        Some(s) if s.len() < first.len() => s,
        _ => first,
    };
    // The full search starts over from the estimates, its files
    // requantised (unless every build already was); keep the smaller.
    let model = model.requantised();
    let candidate = match search_model(prep, &model, opts, Effort::Full, searched.hint)? {
        Ok(last) if last.candidate.bytes.len() <= searched.candidate.bytes.len() => last.candidate,
        _ => searched.candidate,
    };
    verified(prep, opts.target, model.encoded(candidate)).map(Ok)
}

/// A count's judgement in the cluster-count descent: its trial, or that of
/// an earlier count whose clustering came out the same (from the same
/// hint), kept as the labels of its model and its search.
enum Judged<'p> {
    Trial(Trial<'p>),
    Again {
        len: usize,
        labels: Vec<u32>,
        searched: Searched,
    },
}

impl<'p> Judged<'p> {
    fn len(&self) -> usize {
        match self {
            Judged::Trial(t) => t.len(),
            Judged::Again { len, .. } => *len,
        }
    }

    fn labels(&self) -> &[u32] {
        match self {
            Judged::Trial(t) => t.model.labels(),
            Judged::Again { labels, .. } => labels,
        }
    }

    fn searched(&self) -> &Searched {
        match self {
            Judged::Trial(t) => &t.searched,
            Judged::Again { searched, .. } => searched,
        }
    }

    /// The trial: a repeated judgement's model made again from its labels
    /// (a model is a function of its labels, so it is the first one's).
    /// (The descent keeps a count only when it is strictly smaller than
    /// the best so far, so the count it returns is never a repeat; this
    /// only keeps that from being an assumption.)
    fn into_trial(self, prep: &'p Prepared) -> Trial<'p> {
        match self {
            Judged::Trial(t) => t,
            Judged::Again {
                labels, searched, ..
            } => Trial {
                model: Model::new(prep, labels),
                searched,
            },
        }
    }
}

/// One clustering judged: its trial, or (missing the target) the closest
/// file it measured.
type Judging<'p> = Result<Result<Trial<'p>, Option<Reached>>, EncodeError>;

/// What judging one clustering gave, kept for the counts whose
/// clusterings come out the same.
enum Judgement {
    Met {
        len: usize,
        labels: Vec<u32>,
        searched: Searched,
    },
    Missed(Option<Reached>),
}

/// Which clusterings of a batch are judged: for each, `Some(i)` (the `i`-th
/// to judge) if neither `judged_before` it nor an earlier one of the batch
/// is the same, else `None` (it takes that judgement).
fn first_judgements(
    clusterings: &[Vec<u32>],
    judged_before: impl Fn(&[u32]) -> bool,
) -> Vec<Option<usize>> {
    let mut count = 0;
    clusterings
        .iter()
        .enumerate()
        .map(|(i, labels)| {
            let repeat = judged_before(labels) || clusterings[..i].contains(labels);
            (!repeat).then(|| {
                count += 1;
                count - 1
            })
        })
        .collect()
}

/// A [`Hint`]'s bits: judgements are reused only from exactly the same
/// start.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct HintBits(u64, u64, Option<u64>);

impl HintBits {
    fn of(h: &Hint) -> HintBits {
        HintBits(
            h.step_scale.to_bits(),
            h.truncation.to_bits(),
            h.kg_per_edge.map(f64::to_bits),
        )
    }
}

/// How much larger than the best clustering's the runner-up's judged file
/// may be for it to get the remaining refinement rounds too (3 %): one
/// round judges a clustering, and the remaining rounds shrink some
/// clusterings by several percent more than others (chicken at
/// `--kg 1.0`: 4.7 % for six clusters, 1.6 % for fifteen).
const RUNNER_UP_MARGIN: f64 = 0.03;

/// Whether the cluster-count descent judges the counts of a batch at the
/// same time ([`ratecontrol::descend_cluster_count`]): when the working
/// memory of one more clustering in flight (its models' centred
/// trajectories, [`EXTRA_BYTES_PER_VERTEX_FRAME`]) fits in
/// `--segment-memory` with the segment's own. The batch's results are the
/// same either way (each count starts from the same hint and is taken in
/// order): this only decides whether they are computed at once.
fn judge_together(prep: &Prepared, opts: &Options) -> bool {
    if opts.segment_memory == 0 {
        return true;
    }
    let v = prep.anim.vertex_count.max(1);
    let frames = prep.trajectories.len() / (3 * v);
    let per = Options::SEGMENT_BYTES_PER_VERTEX_FRAME + EXTRA_BYTES_PER_VERTEX_FRAME;
    per.saturating_mul(v).saturating_mul(frames) <= opts.segment_memory
}

/// Bytes per vertex and frame that one more clustering judged at the same
/// time holds: up to three models' centred trajectories (the clustering,
/// its refinement and the refinement's second step) in `f64`.
const EXTRA_BYTES_PER_VERTEX_FRAME: usize = 72;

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

/// Two assignment steps of k-subspace refinement from `model` with the
/// basis sizes `sizes` and coefficient step `step` of an encoding: each
/// vertex to the cluster whose subspace codes it cheapest ([`refine`]),
/// the cluster PCAs again, then a second step against the moved clusters'
/// own PCAs (same sizes and step), so that a round gets closer to a fixed
/// point of the k-subspace iteration before the rate control judges it.
/// `None` if the first step moves no vertex.
fn reassign<'p>(
    prep: &'p Prepared,
    opts: &Options,
    model: &Model<'p>,
    sizes: &[usize],
    step: f64,
) -> Option<Model<'p>> {
    let labels = refine(model, sizes, step, opts.small_part);
    if labels == model.labels() {
        return None;
    }
    // The first step's model is only read for its PCAs unless the second
    // step moves nothing: its centred trajectories are made only then.
    let first = Model::fit(prep, labels);
    let again = refine(&first, sizes, step, opts.small_part);
    Some(if again != first.labels() {
        drop(first);
        Model::new(prep, again)
    } else {
        first.with_rows()
    })
}

/// The first refinement round of a clustering that the descent judges,
/// started from the encoding the rate control plans for it
/// ([`ratecontrol::planned`]: the sizes and step its search would build
/// first) instead of from a searched one, so that the clustering as it
/// came costs no search: two assignment steps ([`reassign`]) and one
/// estimate search of the refined clustering. With it, the size of the
/// clustering as it came built at the plan (one file, not decoded; `None`
/// if the format cannot hold it), for the caller to check that the
/// refinement did not make it larger. `None` (the caller then searches the
/// clustering as it came) if it has one cluster, nothing is planned, no
/// vertex moves or the refined clustering misses the target.
fn refine_planned<'p>(
    prep: &'p Prepared,
    opts: &Options,
    model: &Model<'p>,
    hint: Hint,
) -> Result<Option<(Trial<'p>, Option<usize>)>, EncodeError> {
    if model.cluster_count() < 2 {
        return Ok(None);
    }
    let Some((sizes, step)) = ratecontrol::planned(model, goal(opts.target), opts.basis_size, hint)
    else {
        return Ok(None);
    };
    let (as_it_came, refined) = rayon::join(
        || model.build(&sizes, step).map(|b| b.len()),
        || reassign(prep, opts, model, &sizes, step),
    );
    let Some(model) = refined else {
        return Ok(None);
    };
    Ok(search_model(prep, &model, opts, Effort::Estimate, hint)?
        .ok()
        .map(|searched| (Trial { model, searched }, as_it_came)))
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
        let Some(model) = reassign(prep, opts, &best.model, &c.sizes, c.step) else {
            break;
        };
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::pc2;
    use crate::metrics::ErrorAccumulator;
    use dymesh_decoder::Info;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// A batch's clusterings are judged once each: repeats of an earlier
    /// one of the batch, or of one judged before, take that judgement.
    #[test]
    fn repeated_clusterings_are_judged_once() {
        let a = vec![0u32, 0, 1];
        let b = vec![0u32, 1, 1];
        let c = vec![0u32, 1, 2];
        let batch = vec![a.clone(), b.clone(), a.clone(), c.clone()];
        assert_eq!(
            first_judgements(&batch, |_| false),
            vec![Some(0), Some(1), None, Some(2)]
        );
        assert_eq!(
            first_judgements(&batch, |l| l == b.as_slice()),
            vec![Some(0), None, None, Some(1)]
        );
        assert_eq!(
            first_judgements(&[c.clone(), c], |_| false),
            vec![Some(0), None]
        );
        assert!(first_judgements(&[], |_| true).is_empty());
    }

    /// Counts that cluster the same give the same file as when each is
    /// judged on its own: a fixed count and the descent agree with
    /// themselves run twice, and `Auto` on a mesh of a few vertices
    /// (where the larger counts collapse to the vertex count) still
    /// meets its target.
    #[test]
    fn descent_with_repeated_clusterings_meets_its_target() {
        let anim = animation(4, 12);
        let opts = Options::default();
        let a = encode(&anim, &opts).expect("encodes");
        let b = encode(&anim, &opts).expect("encodes");
        assert_eq!(a.bytes, b.bytes);
        let m = ErrorAccumulator::new(&anim)
            .measure(&a.bytes, None)
            .expect("decodes");
        assert!(m.kg_percent <= 0.1 + 1e-12, "{}", m.kg_percent);
    }

    /// `Options::rdoq` keeps the smaller of the default file and the
    /// search over requantised files, so it never writes a larger file
    /// than without it, at any target, and what it writes still meets the
    /// target (decoded here); the search over requantised files is the one
    /// kept somewhere among these points (else the option would do
    /// nothing).
    #[test]
    fn rdoq_never_writes_a_larger_file_and_meets_its_target() {
        let anim = animation(12, 40);
        let mut requantised_won = false;
        // One segment, and two sharing a model.
        for (kg, segment_frames) in [(0.1, 40), (0.3, 40), (1.0, 40), (3.0, 40), (0.3, 20)] {
            let plain = Options {
                target: crate::options::Target::Kg(kg),
                segment_frames,
                ..Options::default()
            };
            let rdoq = Options {
                rdoq: true,
                ..plain.clone()
            };
            let a = encode(&anim, &plain).expect("encodes");
            // Not larger than the plain file, and within the target.
            let check = |bytes: &[u8]| {
                assert!(bytes.len() <= a.bytes.len(), "--kg {kg}");
                let m = ErrorAccumulator::new(&anim)
                    .measure(bytes, None)
                    .expect("decodes");
                assert!(m.kg_percent <= kg + 1e-12, "--kg {kg}: {}", m.kg_percent);
                bytes.len() < a.bytes.len()
            };
            let b = encode(&anim, &rdoq).expect("encodes");
            requantised_won |= check(&b.bytes);
            assert_eq!(encode(&anim, &rdoq).expect("encodes").bytes, b.bytes);
        }
        assert!(requantised_won, "the requantised file was never smaller");
    }

    /// A wavy grid of `n x n` vertices over `frames` frames, its first
    /// column repeated as extra vertices (welded copies, as at a UV seam).
    fn animation(n: usize, frames: usize) -> Animation {
        let grid = n * n;
        let v = grid + n;
        let mut triangles = crate::test_util::grid_triangles(n, n, 0);
        // The copies share the first column's positions and are joined to
        // the second column, so the mesh stays one piece.
        for j in 0..n - 1 {
            let copy = (grid + j) as u32;
            let below = (grid + j + 1) as u32;
            let b = (j * n + 1) as u32;
            triangles.push([copy, b, below]);
        }
        let mut positions = Vec::with_capacity(v * frames * 3);
        for f in 0..frames {
            let t = f as f32 * 0.07;
            let at = |i: usize, j: usize| {
                let (x, y) = (i as f32 / n as f32, j as f32 / n as f32);
                let z = 0.2 * (3.0 * x + t).sin() * (2.0 * y - 0.5 * t).cos()
                    + 0.05 * (7.0 * y + 3.0 * t).sin();
                [x + 0.1 * (t + y).sin(), y, z]
            };
            for j in 0..n {
                for i in 0..n {
                    positions.extend(at(i, j));
                }
            }
            for j in 0..n {
                positions.extend(at(0, j));
            }
        }
        Animation {
            vertex_count: v,
            frame_count: frames,
            positions,
            triangles,
            ..Default::default()
        }
    }

    /// `animation(n, cycle)` played `loops` times (a loop exported
    /// several times).
    fn looped(n: usize, cycle: usize, loops: usize) -> Animation {
        let once = animation(n, cycle);
        let positions = (0..loops).flat_map(|_| once.positions.clone()).collect();
        Animation {
            frame_count: cycle * loops,
            positions,
            ..once
        }
    }

    /// Format 7's series lag: a loop played twice costs little more than
    /// once (its basis and mean series predict the second cycle from the
    /// first), at the same target; without the lag the basis values of the
    /// second cycle cost about as much as the first's.
    #[test]
    fn a_loop_played_twice_costs_little_more_than_once() {
        let opts = Options {
            clusters: ClusterCount::Fixed(2),
            ..Options::default()
        };
        let once = encode(&looped(8, 30, 1), &opts).expect("encodes");
        let twice = looped(8, 30, 2);
        assert_within_and_at_most(&twice, &opts, once.bytes.len(), 110);
    }

    /// `anim` encoded with `opts` meets KG 0.1 % and takes at most
    /// `percent` % of `bytes`; gives the file.
    fn assert_within_and_at_most(
        anim: &Animation,
        opts: &Options,
        bytes: usize,
        percent: usize,
    ) -> Vec<u8> {
        let e = encode(anim, opts).expect("encodes");
        let m = ErrorAccumulator::new(anim)
            .measure(&e.bytes, None)
            .expect("decodes");
        assert!(m.kg_percent <= 0.1 + 1e-12, "{}", m.kg_percent);
        let len = e.bytes.len();
        assert!(len * 100 <= bytes * percent, "{len} against {bytes}");
        e.bytes
    }

    /// The same in a long file whose segments share a model: each
    /// segment's bases and means are fitted on its own frames and lag by
    /// its own period: six cycles in three segments cost under 2.2 times
    /// two cycles in one (1.95; 2.72 without the lag, every segment's
    /// bases then costing the full price).
    #[test]
    fn a_shared_model_lags_its_segments_series_too() {
        let opts = |segment_frames| Options {
            clusters: ClusterCount::Fixed(2),
            segment_frames,
            ..Options::default()
        };
        let two = encode(&looped(8, 30, 2), &opts(60)).expect("encodes");
        let six = assert_within_and_at_most(&looped(8, 30, 6), &opts(60), two.bytes.len(), 220);
        let info = dymesh_decoder::Info::parse(&six).expect("parses");
        assert_ne!(
            info.flags & dymesh_decoder::codec::format::FLAG_SHARED_MODEL,
            0
        );
    }

    fn options(segment_frames: usize) -> Options {
        Options {
            target: crate::options::Target::Kg(0.3),
            clusters: ClusterCount::Fixed(2),
            refine_rounds: 1,
            segment_frames,
            ..Options::default()
        }
    }

    /// The segmented encoder as it was before it streamed (the whole
    /// animation in memory, every segment at once): what the streaming one
    /// must give byte for byte.
    fn whole_in_memory(anim: &Animation, opts: &Options) -> (Vec<u8>, f64) {
        let (mesh, grid) = Prepared::global_mesh(anim, opts).unwrap();
        let ranges = segment_ranges(anim.frame_count, opts.segment_frames);
        let per_frame = 3 * anim.vertex_count;
        let files: Vec<Vec<u8>> = ranges
            .par_iter()
            .map(|r| {
                let frames_of = |r: &Range<usize>| Animation {
                    frame_count: r.len(),
                    positions: anim.positions[r.start * per_frame..r.end * per_frame].to_vec(),
                    ..anim.clone()
                };
                let wide = fitted_range(r, anim.frame_count);
                let (part, fitted) = (frames_of(r), frames_of(&wide));
                let segment = Segment {
                    mesh: mesh.clone(),
                    grid,
                    fitted: &fitted,
                    window: r.start - wide.start..r.end - wide.start,
                    weights: border_weights(r, anim.frame_count),
                };
                let prep = Prepared::for_segment(&part, opts, segment).unwrap();
                encode_prepared(&prep, opts).unwrap().bytes
            })
            .collect();
        let bodies: Vec<SegmentBody> = files
            .iter()
            .map(|f| SegmentBody::of_file(f).unwrap())
            .collect();
        let info = Header::parse(&files[0]).unwrap();
        let global = |c: Chunk| {
            let e = &info.chunks[c.index()];
            &files[0][e.offset as usize..][..e.length as usize]
        };
        let globals = [Chunk::Conn, Chunk::Vmap, Chunk::Tris, Chunk::Grup].map(global);
        let bytes = container::write_segmented(&info, globals, None, &bodies);
        let order = opts.reorder.then_some(&mesh.input_of_output[..]);
        let kg = ErrorAccumulator::new(anim)
            .measure(&bytes, order)
            .unwrap()
            .kg_percent;
        (bytes, kg)
    }

    fn with_threads<T: Send>(n: usize, f: impl FnOnce() -> T + Send) -> T {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(f)
    }

    #[test]
    fn streaming_is_the_whole_in_memory_encoder_byte_for_byte() {
        let anim = animation(12, 100);
        // Segments of their own (the shared model has its own test).
        for opts in [
            Options {
                shared_model: false,
                ..options(30)
            },
            Options {
                reorder: true,
                shared_model: false,
                ..options(45)
            },
        ] {
            let (expected, kg) = whole_in_memory(&anim, &opts);
            for threads in [1, 2, 3] {
                let (e, _) = with_threads(threads, || encode_timed(&anim, &opts)).unwrap();
                assert_eq!(e.bytes, expected, "{threads} threads");
                assert_eq!(e.kg.to_bits(), kg.to_bits());
                assert_eq!(e.segments.len(), e.segment_frames.len());
                assert!(e.segments.len() >= 3);
            }
        }
    }

    #[test]
    fn counts_judged_at_once_or_one_after_the_other_give_the_same_file() {
        // 16 frames: one segment even in the smallest memory budget, which
        // leaves no room to judge two clusterings at once.
        let anim = animation(10, 16);
        let at_once = Options {
            target: crate::options::Target::Kg(0.3),
            ..Options::default()
        };
        let one_by_one = Options {
            segment_memory: 1,
            ..at_once.clone()
        };
        let together = |o: &Options| judge_together(&Prepared::new(&anim, o).unwrap(), o);
        assert!(together(&at_once) && !together(&one_by_one));
        // (Whatever count wins, the descent judged 1 to 4 in pairs.)
        let expected = encode(&anim, &at_once).unwrap();
        for threads in [1, 2, 3] {
            for o in [&at_once, &one_by_one] {
                let e = with_threads(threads, || encode(&anim, o)).unwrap();
                assert_eq!(e.bytes, expected.bytes, "{threads} threads");
            }
        }
    }

    #[test]
    fn a_pc2_file_read_by_range_encodes_as_the_animation_in_memory() {
        let anim = animation(10, 90);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.pc2");
        pc2::write(&path, anim.vertex_count, anim.frame_count, &anim.positions).unwrap();
        let file = pc2::open(&path).unwrap();
        let opts = options(32);
        let (from_file, _) = encode_source(Shape::of(&anim), &file, &opts).unwrap();
        let (in_memory, _) = encode_timed(&anim, &opts).unwrap();
        assert_eq!(from_file.bytes, in_memory.bytes);
        assert_eq!(from_file.segments, in_memory.segments);
        // One segment: read whole, the same as the whole-animation path.
        let long = options(512);
        let (a, _) = encode_source(Shape::of(&anim), &file, &long).unwrap();
        assert_eq!(a.bytes, encode_timed(&anim, &long).unwrap().0.bytes);
        assert_eq!(a.segments.len(), 1);
    }

    /// A source that counts what is asked of it.
    struct Counting<'a> {
        anim: &'a Animation,
        largest: AtomicUsize,
        reading: AtomicUsize,
        most_at_once: AtomicUsize,
        frames_read: AtomicUsize,
    }

    impl<'a> Counting<'a> {
        fn new(anim: &'a Animation) -> Counting<'a> {
            Counting {
                anim,
                largest: AtomicUsize::new(0),
                reading: AtomicUsize::new(0),
                most_at_once: AtomicUsize::new(0),
                frames_read: AtomicUsize::new(0),
            }
        }
    }

    impl FrameSource for Counting<'_> {
        fn vertex_count(&self) -> usize {
            self.anim.vertex_count
        }
        fn frame_count(&self) -> usize {
            self.anim.frame_count
        }
        fn read_frames(
            &self,
            range: Range<usize>,
            out: &mut Vec<f32>,
        ) -> Result<(), crate::io::InputError> {
            let now = self.reading.fetch_add(1, Ordering::SeqCst) + 1;
            self.most_at_once.fetch_max(now, Ordering::SeqCst);
            self.largest.fetch_max(range.len(), Ordering::SeqCst);
            self.frames_read.fetch_add(range.len(), Ordering::SeqCst);
            let r = self.anim.read_frames(range, out);
            std::thread::sleep(std::time::Duration::from_millis(5));
            self.reading.fetch_sub(1, Ordering::SeqCst);
            r
        }
    }

    #[test]
    fn an_obj_sequence_read_by_range_encodes_as_the_animation_in_memory() {
        use crate::io::sequence;
        let anim = animation(6, 70);
        let dir = tempfile::tempdir().unwrap();
        sequence::write(
            dir.path(),
            anim.vertex_count,
            anim.frame_count,
            &anim.positions,
            &anim.triangles,
        )
        .unwrap();
        let opened = sequence::open(dir.path()).unwrap();
        let whole = sequence::read(dir.path()).unwrap();
        assert_eq!(whole.positions, anim.positions);
        let opts = options(32);
        let (streamed, _) = encode_source(Shape::of(&whole), &opened, &opts).unwrap();
        let (in_memory, _) = encode_timed(&whole, &opts).unwrap();
        assert_eq!(streamed.bytes, in_memory.bytes);
        assert_eq!(streamed.segments.len(), 3);
    }

    #[test]
    fn the_streaming_encoder_asks_for_one_segment_at_a_time() {
        let anim = animation(8, 120);
        let source = Counting::new(&anim);
        let opts = Options {
            shared_model: false,
            ..options(20)
        };
        let (e, _) = with_threads(2, || encode_source(Shape::of(&anim), &source, &opts)).unwrap();
        assert_eq!(e.segment_frames, vec![20; 6]);
        // A segment reads its frames and those of its neighbours it is
        // fitted on.
        let fitted: Vec<Range<usize>> = segment_ranges(120, 20)
            .iter()
            .map(|r| fitted_range(r, 120))
            .collect();
        let widest = fitted.iter().map(|r| r.len()).max().unwrap();
        assert_eq!(widest, 20 + 2 * segment_overlap(20));
        assert_eq!(source.largest.load(Ordering::SeqCst), widest);
        assert!(source.most_at_once.load(Ordering::SeqCst) <= 2);
        // The scan, the weld's comparison (the copies) and the check: three
        // passes over the frames; and the segments' fitted frames.
        let segments: usize = fitted.iter().map(|r| r.len()).sum();
        assert_eq!(
            source.frames_read.load(Ordering::SeqCst),
            3 * 120 + segments
        );
    }

    /// With the shared model: the scan and the weld's comparison, the
    /// subsample a frame at a time (60 frames: the default segment length
    /// within this memory budget, longer than the 40-frame segments asked),
    /// each segment's own frames once, and the check.
    #[test]
    fn the_shared_model_reads_a_subsample_then_one_segment_at_a_time() {
        let anim = animation(8, 120);
        let source = Counting::new(&anim);
        let v = anim.vertex_count;
        let opts = Options {
            // 60 frames at 128 bytes per vertex and frame, 1.2 times.
            segment_memory: 60 * v * Options::SEGMENT_BYTES_PER_VERTEX_FRAME * 6 / 5,
            ..options(40)
        };
        assert_eq!(opts.segment_length(v), 40);
        assert_eq!(opts.shared_sample_length(v), 60);
        let (e, _) = with_threads(2, || encode_source(Shape::of(&anim), &source, &opts)).unwrap();
        assert!(Info::parse(&e.bytes).unwrap().is_shared());
        assert_eq!(e.segment_frames, vec![40; 3]);
        assert_eq!(source.largest.load(Ordering::SeqCst), 40);
        assert!(source.most_at_once.load(Ordering::SeqCst) <= 2);
        assert_eq!(source.frames_read.load(Ordering::SeqCst), 4 * 120 + 60);
        // The same bytes for any thread count, and from memory.
        let (one, _) = with_threads(1, || encode_timed(&anim, &opts)).unwrap();
        assert_eq!(one.bytes, e.bytes);
    }

    #[test]
    fn the_segment_length_follows_the_memory_budget() {
        let o = Options::default();
        assert_eq!(o.segment_length(3030), 512);
        assert_eq!(o.segment_length(8431), 512);
        assert_eq!(o.segment_length(100_000), 43);
        assert_eq!(o.segment_length(10_000_000), Options::MIN_SEGMENT_FRAMES);
        let unbounded = Options {
            segment_memory: 0,
            ..o
        };
        assert_eq!(unbounded.segment_length(100_000), 512);
        // Short segments asked keep the default subsample, in the budget.
        let short = Options {
            segment_frames: 128,
            ..unbounded
        };
        assert_eq!(short.segment_length(3030), 128);
        assert_eq!(short.shared_sample_length(3030), 512);
        assert_eq!(short.shared_sample_length(100_000), 128);
        assert_eq!(o.shared_sample_length(100_000), 43);
    }

    #[test]
    fn a_source_error_is_an_input_error() {
        let anim = animation(6, 40);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.pc2");
        let mut positions = anim.positions.clone();
        pc2::write(&path, anim.vertex_count, anim.frame_count, &positions).unwrap();
        let file = pc2::open(&path).unwrap();
        // The file shrinks after it was opened.
        let f = std::fs::OpenOptions::new().write(true).open(&path).unwrap();
        f.set_len(32 + 12 * anim.vertex_count as u64 * 30).unwrap();
        let e = encode_source(Shape::of(&anim), &file, &options(10)).unwrap_err();
        assert!(
            matches!(
                e,
                EncodeError::Input(ref i) if matches!(**i, crate::io::InputError::LengthMismatch { .. })
            ),
            "{e:?}"
        );
        // A non-finite position in a later segment names its frame.
        positions[(33 * anim.vertex_count + 2) * 3] = f32::NAN;
        let bad = Animation {
            positions,
            ..anim.clone()
        };
        let e = encode_timed(&bad, &options(10)).unwrap_err();
        assert!(
            matches!(
                e,
                EncodeError::Animation(AnimationError::NonFinite {
                    frame: 33,
                    vertex: 2
                })
            ),
            "{e:?}"
        );
    }
}
