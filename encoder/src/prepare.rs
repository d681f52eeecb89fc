//! Everything about an animation that depends neither on the clustering nor
//! on the rate parameters, computed once: takes an [`Animation`] and the
//! [`Options`], validates both, and gives a [`Prepared`] holding the coded
//! mesh ([`crate::mesh`]: welded, cut, its connectivity, vertex map,
//! triangle side data and groups), the quantisation [`Grid`], every
//! geometry vertex's trajectory in grid units, the global PCA and the
//! global subspace in which clustering and the cluster PCAs work.
//!
//! From here on the pipeline sees the *geometry* animation: one vertex per
//! welded class ([`CodedMesh::geometry`]); errors are measured against the
//! input.

use crate::animation::Animation;
use crate::error::{AnimationError, EncodeError};
use crate::mesh::{self, CodedMesh};
use crate::metrics::ErrorAccumulator;
use crate::options::{Options, Target};
use crate::pca::Pca;
use crate::timing::{Clock, Stage, StageTimes};
use dymesh_decoder::limits::{MAX_BASIS, MAX_FRAMES, MAX_TRIANGLES, MAX_VERTICES};
use nalgebra::DMatrix;
use rayon::prelude::*;
use std::borrow::Cow;
use std::ops::Range;

/// Clusters' PCAs are solved in the subspace of the global components that
/// leaves a truncation KG error (percent) of at most this.
const SUBSPACE_KG: f64 = 0.002;
/// A cluster PCA computes its leading components until those left out
/// (all clusters' together) would cause a truncation KG error of at most
/// this fraction of a `--kg` target.
const TAIL_KG: f64 = 0.05;

/// The quantisation grid: position = origin + step * grid value.
#[derive(Debug, Clone, Copy)]
pub struct Grid {
    /// Origin (the animation's bounding-box minimum).
    pub origin: [f32; 3],
    /// Step.
    pub step: f32,
}

impl Grid {
    /// A grid of `2^bits` steps over the largest extent of the animation.
    pub fn fit(anim: &Animation, bits: u32) -> Grid {
        let (lo, hi) = anim.bounding_box();
        Grid::fit_box(lo, hi, bits)
    }

    /// [`Grid::fit`] for an animation whose bounding box is `lo..hi`.
    pub fn fit_box(lo: [f32; 3], hi: [f32; 3], bits: u32) -> Grid {
        let extent = (0..3).map(|a| hi[a] - lo[a]).fold(0.0f32, f32::max);
        let step = if extent > 0.0 {
            extent / ((1u64 << bits) - 1) as f32
        } else {
            1.0
        };
        Grid { origin: lo, step }
    }
}

/// What a temporal segment's [`Prepared::for_segment`] takes besides its
/// frames.
pub(crate) struct Segment<'a> {
    /// The whole animation's coded mesh.
    pub mesh: CodedMesh,
    /// The whole animation's grid.
    pub grid: Grid,
    /// The segment's frames and its neighbours' that it is fitted on.
    pub fitted: &'a Animation,
    /// Where the segment's frames lie in `fitted`.
    pub window: Range<usize>,
    /// Each of its frames' weight in the coefficients' fit (or none).
    pub weights: Vec<f64>,
}

/// Everything about an animation that depends neither on the clustering
/// nor on the rate parameters: computed once.
pub struct Prepared<'a> {
    pub(crate) clock: Clock,
    /// The input.
    pub(crate) input: &'a Animation,
    /// The geometry animation: one vertex per welded class.
    pub(crate) anim: Cow<'a, Animation>,
    /// The coded mesh and its chunks.
    pub(crate) mesh: CodedMesh,
    pub(crate) grid: Grid,
    /// Measures decoded files against the input.
    pub(crate) errors: ErrorAccumulator<'a>,
    pub(crate) keeps_order: bool,
    /// Trajectories of all geometry vertices in grid units, row-major G x 3F.
    pub(crate) trajectories: Vec<f64>,
    /// PCA of all trajectories (the one-cluster model and the clustering features).
    pub(crate) global: Pca,
    /// Each trajectory's energy about the global mean, `|t - mean|^2`
    /// summed over its `3F` values in order: the same for every model the
    /// refinement judges (it was summed again for each), and the
    /// subspace's total.
    pub(crate) centred_energy: Vec<f64>,
    /// Coordinates of every trajectory on the leading `rank` global
    /// components, row-major V x rank: the clustering features, and the
    /// subspace in which each cluster's PCA is solved.
    pub(crate) coords: Vec<f64>,
    /// Those components as the columns of a `3F x rank` matrix.
    pub(crate) frame: DMatrix<f64>,
    /// Average edge length (world units), for eq. 3.6.
    pub average_edge: f64,
    /// Squared error (grid units) that the cluster PCAs may leave out
    /// altogether: components beyond it are never computed (0: all are).
    pub(crate) tail_energy: f64,
    /// Fewest components a cluster PCA computes (a fixed `--basis`).
    pub(crate) min_basis: usize,
    /// The frames of `anim` (and of the trajectories) that the file codes,
    /// the input's: all of them, except for a temporal segment fitted with
    /// its neighbours' border frames ([`Prepared::for_segment`]).
    pub(crate) window: Range<usize>,
    /// Weight of each coded frame's squared error in the coefficients'
    /// fit (none: all 1): a temporal segment weighs its border frames up.
    pub(crate) weights: Vec<f64>,
    /// Which searches requantise their files.
    pub(crate) requantise: Requantise,
    /// The lag (frames) at which the coded frames repeat best, if that
    /// beats the previous frame ([`period_of`]; 0: none): what a series may
    /// be predicted from (`QuantParams::period`).
    pub(crate) period: usize,
}

/// Which searches of an encoding requantise their files: each coefficient
/// and basis level chosen by squared error plus [`Options::RDOQ_COEF_SLOPE`]
/// (or [`Options::RDOQ_BASIS_SLOPE`]) squared coefficient steps per bit
/// of the adaptive models (docs/experiments.md, section 3.9).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Requantise {
    /// Only the last full search, on the model the plain search chose
    /// (kept if its file is smaller than the plain search's): the default.
    Last,
    /// Every candidate build: the search chooses clustering, sizes and step
    /// for the requantised files ([`Options::rdoq`]'s second encode).
    Everywhere,
}

impl<'a> Prepared<'a> {
    /// Checks the options, validates the animation, codes the connectivity
    /// and computes the global PCA.
    pub fn new(anim: &'a Animation, opts: &Options) -> Result<Prepared<'a>, EncodeError> {
        Prepared::with_mesh(anim, opts, None)
    }

    /// [`Prepared::new`] for one temporal segment of a longer animation:
    /// `anim` holds the segment's frames, `mesh` and `grid` are the whole
    /// animation's (welded on its whole trajectories, its grid over all its
    /// frames), so that every segment codes the same global chunks on the
    /// same grid. `fitted` holds the segment's frames with some of its
    /// neighbours' on either side (`window` says where the segment's lie in
    /// it): the clustering and the PCAs are fitted on those, and the bases
    /// cut to the segment's frames, so that a segment's border frames are
    /// fitted like inner ones (PCA error grows toward the ends of the frames
    /// it is fitted on) and no border pops.
    pub(crate) fn for_segment(
        anim: &'a Animation,
        opts: &Options,
        segment: Segment<'a>,
    ) -> Result<Prepared<'a>, EncodeError> {
        debug_assert_eq!(segment.window.len(), anim.frame_count);
        debug_assert!(segment.window.end <= segment.fitted.frame_count);
        debug_assert!(segment.weights.is_empty() || segment.weights.len() == anim.frame_count);
        Prepared::with_mesh(anim, opts, Some(segment))
    }

    /// Validates `anim` and codes its mesh and grid once for all its
    /// segments ([`Prepared::for_segment`]), from the whole animation in
    /// memory (the streaming encoder's scan computes the same from frame
    /// blocks; its tests compare the two).
    #[cfg(test)]
    pub(crate) fn global_mesh(
        anim: &Animation,
        opts: &Options,
    ) -> Result<(CodedMesh, Grid), EncodeError> {
        validate(anim)?;
        let mesh = mesh::code(anim, !opts.reorder)?;
        Ok((mesh, Grid::fit(anim, opts.grid_bits)))
    }

    fn with_mesh(
        anim: &'a Animation,
        opts: &Options,
        given: Option<Segment<'a>>,
    ) -> Result<Prepared<'a>, EncodeError> {
        opts.check()?;
        validate(anim)?;
        let clock = Clock::default();
        let keeps_order = !opts.reorder;
        let input = anim;
        let Segment {
            mesh,
            grid,
            fitted,
            window,
            weights,
        } = match given {
            Some(g) => g,
            None => Segment {
                mesh: clock.timed(Stage::Connectivity, || mesh::code(input, keeps_order))?,
                grid: Grid::fit(input, opts.grid_bits),
                fitted: input,
                window: 0..input.frame_count,
                weights: Vec::new(),
            },
        };
        let anim = mesh.geometry(fitted);
        // Finite coordinates can still span more than f32 holds (-3e38 to
        // 3e38: an infinite step) or so little that the step underflows.
        if !grid.step.is_normal() {
            return Err(AnimationError::GridRange {
                bits: opts.grid_bits,
                step: grid.step,
            }
            .into());
        }
        let step = grid.step as f64;
        let errors = ErrorAccumulator::new(input);
        // Energy (grid units) of a truncation KG error of `kg` percent.
        let energy_of = |kg: f64| {
            let e = kg / 100.0 * errors.kg_denominator() / step;
            if e.is_finite() {
                e * e
            } else {
                0.0
            }
        };
        // For a KG target, components whose energy together gives a
        // truncation error of TAIL_KG times the target are too small for
        // the rate control to ever keep; the error bound target keeps all.
        let tail_energy = match opts.target {
            Target::Kg(kg) => energy_of(TAIL_KG * kg),
            Target::ErrorBound(_) => 0.0,
        };
        let min_basis = opts.basis_size.unwrap_or(0);
        let dim = 3 * anim.frame_count;
        let period = period_of(&anim.positions, anim.vertex_count, window.clone());
        let (trajectories, global, centred_energy, frame, coords, average_edge) =
            clock.timed(Stage::GlobalPca, || {
                let trajectories = trajectories(&anim, &grid);
                // The global PCA serves as the one-cluster model and gives the
                // subspace below: it needs the components down to the smaller of
                // both tails (with a margin for rounding).
                let global_tail = tail_energy.min(0.5 * energy_of(SUBSPACE_KG));
                let max_basis = MAX_BASIS as usize;
                let global =
                    Pca::fit_leading(&trajectories, dim, max_basis, global_tail, min_basis);
                let kg_of = |residual: f64| {
                    100.0 * (residual.max(0.0) * step * step).sqrt() / errors.kg_denominator()
                };
                let centred_energy = centred_energies(&trajectories, dim, &global.mean);
                let frame = subspace(&centred_energy, dim, &global, kg_of);
                let coords = coordinates(&trajectories, dim, &global, &frame);
                let average_edge = errors.average_edge();
                (
                    trajectories,
                    global,
                    centred_energy,
                    frame,
                    coords,
                    average_edge,
                )
            });
        Ok(Prepared {
            clock,
            input,
            anim,
            mesh,
            errors,
            coords,
            frame,
            grid,
            keeps_order,
            trajectories,
            global,
            centred_energy,
            average_edge,
            tail_energy,
            min_basis,
            window,
            weights,
            requantise: Requantise::Last,
            period,
        })
    }

    /// This preparation with `requantise` for its searches.
    pub(crate) fn requantising(self, requantise: Requantise) -> Prepared<'a> {
        Prepared { requantise, ..self }
    }

    /// For a file that does not keep the input's vertex order, the input
    /// vertex of each output vertex (what [`ErrorAccumulator::measure`]
    /// needs to compare it with the input); `None` when it does.
    pub(crate) fn output_order(&self) -> Option<&[u32]> {
        (!self.keeps_order).then_some(&self.mesh.input_of_output[..])
    }

    /// Where the encodings with this preparation spent their time so far.
    pub fn stage_times(&self) -> StageTimes {
        self.clock.times()
    }

    /// What the clustering methods see: trajectories and their coordinates
    /// on the leading `dim` global principal components.
    pub fn cluster_features(&self, dim: usize) -> Vec<f64> {
        let r = self.frame.ncols();
        let d = dim.min(r);
        self.coords
            .chunks_exact(r.max(1))
            .flat_map(|row| row[..d].iter().copied())
            .collect()
    }

    /// What welding and cutting did to the mesh.
    pub fn mesh_stats(&self) -> mesh::MeshStats {
        self.mesh.stats
    }

    /// How many global components span the subspace.
    pub(crate) fn subspace_rank(&self) -> usize {
        self.frame.ncols()
    }

    /// The trajectory of geometry vertex `v` (grid units, every prepared
    /// frame: `3F` values).
    pub(crate) fn trajectory(&self, v: usize) -> &[f64] {
        let dim = 3 * self.anim.frame_count;
        &self.trajectories[v * dim..(v + 1) * dim]
    }
}

/// Trajectories of all vertices in grid units, row-major V x 3F.
fn trajectories(anim: &Animation, grid: &Grid) -> Vec<f64> {
    let v = anim.vertex_count;
    let frames = anim.frame_count;
    let dim = 3 * frames;
    let mut trajectories = vec![0.0; v * dim];
    let (origin, step) = (grid.origin.map(f64::from), grid.step as f64);
    trajectories
        .par_chunks_mut(dim)
        .enumerate()
        .for_each(|(vert, row)| {
            for f in 0..frames {
                for a in 0..3 {
                    row[3 * f + a] =
                        (anim.positions[(f * v + vert) * 3 + a] as f64 - origin[a]) / step;
                }
            }
        });
    trajectories
}

/// The subspace that keeps all but a negligible part of the motion
/// (truncation KG error below SUBSPACE_KG; `kg_of` gives the KG error of a
/// residual energy): its global components as the columns of a `3F x rank`
/// matrix.
fn subspace(
    centred_energy: &[f64],
    dim: usize,
    global: &Pca,
    kg_of: impl Fn(f64) -> f64,
) -> DMatrix<f64> {
    let total: f64 = centred_energy.iter().sum();
    let mut rank = global.basis.len();
    let mut kept = 0.0;
    for (k, l) in global.eigenvalues.iter().enumerate() {
        kept += l;
        if kg_of(total - kept) <= SUBSPACE_KG {
            rank = k + 1;
            break;
        }
    }
    DMatrix::from_fn(dim, rank, |j, k| global.basis[k][j])
}

/// `|t - mean|^2` of every trajectory `t` (`dim` values each), each summed
/// over its values in order (in parallel over the trajectories).
fn centred_energies(trajectories: &[f64], dim: usize, mean: &[f64]) -> Vec<f64> {
    trajectories
        .par_chunks_exact(dim.max(1))
        .map(|t| t.iter().zip(mean).map(|(x, m)| (x - m) * (x - m)).sum())
        .collect()
}

/// Coordinates of every trajectory in the subspace `frame`, row-major V x
/// rank: the centred trajectories times the frame, as one matrix product per
/// block of vertices (blocks in parallel; each block's product does not
/// depend on the thread count).
fn coordinates(trajectories: &[f64], dim: usize, global: &Pca, frame: &DMatrix<f64>) -> Vec<f64> {
    let rank = frame.ncols();
    let mut coords = vec![0.0; trajectories.len() / dim.max(1) * rank];
    const BLOCK: usize = 256;
    if rank > 0 {
        coords
            .par_chunks_mut(BLOCK * rank)
            .zip(trajectories.par_chunks(BLOCK * dim))
            .for_each(|(o, t)| {
                let rows = t.len() / dim;
                let centred = DMatrix::from_fn(rows, dim, |i, j| t[i * dim + j] - global.mean[j]);
                let product = centred * frame;
                for i in 0..rows {
                    for k in 0..rank {
                        o[i * rank + k] = product[(i, k)];
                    }
                }
            });
    }
    coords
}

fn validate(anim: &Animation) -> Result<(), AnimationError> {
    check_counts(anim, anim.frame_count)?;
    let expected = anim.vertex_count * anim.frame_count * 3;
    if anim.positions.len() != expected {
        return Err(AnimationError::PositionCount {
            expected,
            actual: anim.positions.len(),
        });
    }
    if let Some(i) = anim.positions.iter().position(|x| !x.is_finite()) {
        return Err(AnimationError::NonFinite {
            frame: i / 3 / anim.vertex_count,
            vertex: i / 3 % anim.vertex_count,
        });
    }
    check_rest(anim, anim.frame_count)
}

/// [`validate`] of all but the positions of an animation of `frames`
/// frames (`anim` gives its vertex count, triangles, groups and time
/// base): what the streaming encoder checks before it reads any frame.
pub(crate) fn check_shape(anim: &Animation, frames: usize) -> Result<(), AnimationError> {
    check_counts(anim, frames)?;
    check_rest(anim, frames)
}

fn check_counts(anim: &Animation, frames: usize) -> Result<(), AnimationError> {
    if anim.vertex_count == 0 {
        return Err(AnimationError::NoVertices);
    }
    if frames == 0 {
        return Err(AnimationError::NoFrames);
    }
    if anim.triangles.is_empty() {
        return Err(AnimationError::NoTriangles);
    }
    Ok(())
}

fn check_rest(anim: &Animation, frames: usize) -> Result<(), AnimationError> {
    if anim.vertex_count > MAX_VERTICES as usize
        || frames > MAX_FRAMES as usize
        || anim.triangles.len() > MAX_TRIANGLES as usize
    {
        return Err(AnimationError::TooLarge {
            vertices: anim.vertex_count,
            frames,
        });
    }
    mesh::check_groups(anim)?;
    if let Some(t) = anim.time {
        let r = t.rate;
        if r.numerator == 0 || r.denominator == 0 || !t.start.is_finite() {
            return Err(AnimationError::TimeBase);
        }
    }
    Ok(())
}

/// Average edge length over all frames (world units), for eq. 3.6.
pub use crate::metrics::average_edge_length;

/// Vertices [`period_of`] compares frames on: spread over the animation.
const PERIOD_VERTICES: usize = 128;

/// The lag at which the frames `window` of `positions` (frame-major, `v`
/// vertices a frame) repeat best: the lag
/// `L` (2 to half the frames) of the least mean squared difference between
/// each frame and the one `L` before, over [`PERIOD_VERTICES`] vertices
/// spread over the mesh (ties: the shorter lag), if that is below the
/// difference at lag 1 (else 0: nothing repeats better than the motion
/// continues). A loop exported twice repeats (horse-gallop's 48 frames
/// are one 24-frame gallop twice, to within 1e-4 of a coordinate).
pub(crate) fn period_of(positions: &[f32], v: usize, window: Range<usize>) -> usize {
    let frames = window.len();
    if frames < 4 || v == 0 {
        return 0;
    }
    let picked: Vec<usize> = (0..PERIOD_VERTICES.min(v))
        .map(|i| i * v / PERIOD_VERTICES.min(v))
        .collect();
    let at = |f: usize, vert: usize| {
        let p = &positions[3 * (v * (window.start + f) + vert)..][..3];
        [f64::from(p[0]), f64::from(p[1]), f64::from(p[2])]
    };
    let difference = |lag: usize| {
        let mut sum = 0.0;
        for f in lag..frames {
            for &vert in &picked {
                let (a, b) = (at(f, vert), at(f - lag, vert));
                sum += (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2);
            }
        }
        sum / (frames - lag) as f64
    };
    let continues = difference(1);
    let mut best = (continues, 0);
    for lag in 2..=frames / 2 {
        let d = difference(lag);
        if d < best.0 {
            best = (d, lag);
        }
    }
    best.1
}

#[cfg(test)]
mod period_tests {
    use super::*;

    /// [`period_of`] of the frames `window` of `anim`.
    fn period(anim: &Animation, window: Range<usize>) -> usize {
        period_of(&anim.positions, anim.vertex_count, window)
    }

    /// Points moving on `frames` frames of `motion(f, vertex)`.
    fn moving(vertices: usize, frames: usize, motion: impl Fn(usize, usize) -> f32) -> Animation {
        let mut positions = Vec::with_capacity(3 * vertices * frames);
        for f in 0..frames {
            for v in 0..vertices {
                positions.extend([v as f32, motion(f, v), 0.0]);
            }
        }
        Animation {
            vertex_count: vertices,
            frame_count: frames,
            positions,
            ..Default::default()
        }
    }

    /// A cycle of 7 frames played three times and a bit is found at 7,
    /// in any window; a motion that only continues (a drift, a slow
    /// swing) repeats at no lag.
    #[test]
    fn period_finds_a_loop_and_nothing_in_a_motion_that_continues() {
        let cycle = |f: usize, v: usize| ((f % 7) as f32 * 0.9 + v as f32).sin();
        let looped = moving(50, 24, cycle);
        assert_eq!(period(&looped, 0..24), 7);
        assert_eq!(period(&looped, 3..20), 7);
        let drift = moving(50, 24, |f, v| f as f32 * 0.1 + v as f32);
        assert_eq!(period(&drift, 0..24), 0);
        let swing = moving(50, 24, |f, v| (f as f32 * 0.05 + v as f32).sin());
        assert_eq!(period(&swing, 0..24), 0);
        assert_eq!(period(&looped, 0..3), 0);
    }
}
