//! The encoder pipeline: connectivity, grid, clusters, PCA, quantisation,
//! coding, and the rate control that picks the parameters.

use crate::animation::Animation;
use crate::cluster;
use crate::connectivity::{self, ConnectivityError, EncodedConnectivity};
use crate::container::{self, Header};
use crate::entropy::RangeEncoder;
use crate::geometry::{self, QuantCluster, QuantParams};
use crate::metrics::ErrorAccumulator;
use crate::pca::Pca;
use crate::permutation;
use dymesh_decoder::codec::format::{CHUNK_COUNT, FLAG_KEEPS_ORDER};
use dymesh_decoder::limits::{MAX_BASIS as MAX_BASIS_U32, MAX_CLUSTERS as MAX_CLUSTERS_U32};

const MAX_BASIS: usize = MAX_BASIS_U32 as usize;
const MAX_CLUSTERS: usize = MAX_CLUSTERS_U32 as usize;
/// Most basis vectors a cluster's PCA keeps (far beyond what any useful
/// KG target needs: one cluster of chicken needs 76 at KG 0.1 %).
const CLUSTER_MAX_BASIS: usize = 256;
/// Clusters' PCAs are solved in the subspace of the global components that
/// leaves a truncation KG error (percent) of at most this.
const SUBSPACE_KG: f64 = 0.002;
/// A cluster PCA computes its leading components until those left out
/// (all clusters' together) would cause a truncation KG error of at most
/// this fraction of a `--kg` target.
const TAIL_KG: f64 = 0.05;
use crate::ratecontrol::{Effort, Hint};
use dymesh_decoder::{Decoder, Info};
use nalgebra::DMatrix;
use rayon::prelude::*;
use serde::Serialize;
use std::fmt;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// What the encoder aims for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// The smallest file whose KG error (percent) is at most this.
    Kg(f64),
    /// The PCA error bound of thesis eq. 3.6 (mean absolute trajectory error
    /// in units of the average edge length); quantisation matched to it.
    ErrorBound(f64),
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
    pub method: cluster::Method,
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
}

impl Default for Options {
    fn default() -> Self {
        Options {
            target: Target::Kg(0.1),
            clusters: ClusterCount::Auto,
            method: cluster::Method::KMeansL1,
            distance_norm: None,
            small_part: 10,
            seed: 1,
            refine_rounds: 4,
            basis_size: None,
            reorder: false,
            grid_bits: 20,
        }
    }
}

/// Why encoding failed.
#[derive(Debug)]
pub enum EncodeError {
    /// The mesh cannot be coded by the connectivity coder.
    Connectivity(ConnectivityError),
    /// The animation is empty or has inconsistent sizes.
    InvalidAnimation(String),
    /// An option is out of range.
    InvalidOption(String),
    /// The encoder's own decoding check failed (a bug).
    Internal(String),
}

impl fmt::Display for EncodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EncodeError::Connectivity(e) => write!(f, "{e}"),
            EncodeError::InvalidAnimation(m) => write!(f, "invalid animation: {m}"),
            EncodeError::InvalidOption(m) => write!(f, "invalid option: {m}"),
            EncodeError::Internal(m) => write!(f, "internal error (please report): {m}"),
        }
    }
}

impl std::error::Error for EncodeError {}

impl From<ConnectivityError> for EncodeError {
    fn from(e: ConnectivityError) -> Self {
        EncodeError::Connectivity(e)
    }
}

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
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        for p in anim.positions.chunks_exact(3) {
            for a in 0..3 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        let extent = (0..3).map(|a| hi[a] - lo[a]).fold(0.0f32, f32::max);
        let step = if extent > 0.0 {
            extent / ((1u64 << bits) - 1) as f32
        } else {
            1.0
        };
        Grid { origin: lo, step }
    }
}

/// One encoded file with what went into it.
#[derive(Debug, Clone)]
pub struct Encoded {
    /// The .dym bytes.
    pub bytes: Vec<u8>,
    /// Basis size per cluster.
    pub basis_sizes: Vec<usize>,
    /// Vertices per cluster.
    pub cluster_sizes: Vec<usize>,
    /// Cluster of each input vertex.
    pub labels: Vec<u32>,
    /// Coefficient step (grid units) used.
    pub coef_step: f64,
    /// KG error (percent) of the decoded file, measured by decoding it.
    pub kg: f64,
}

/// Where an encoding spent its time, in seconds, and how many candidate
/// files the rate control built and decoded.
///
/// The stages are wall-clock times of steps the encoder runs one after the
/// other (each may use every thread inside): `connectivity` (EdgeBreaker
/// coding and the permutation), `global_pca` (trajectories, the PCA of all
/// of them and their subspace coordinates), `clustering` (the clustering
/// method, repair and k-subspace refinement), `cluster_pca` (the PCA of
/// every cluster of every clustering tried) and `rate_search` (the search
/// over truncation levels and steps, building and decoding included).
/// `entropy_coding` and `decoding` are the time spent building candidate
/// files (quantisation and range coding) and decoding them to measure their
/// error, summed over the threads that did it: they are parts of
/// `rate_search` and may add up to more than its wall time.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct StageTimes {
    /// Connectivity and permutation coding.
    pub connectivity: f64,
    /// Global PCA and subspace coordinates.
    pub global_pca: f64,
    /// Clustering and refinement.
    pub clustering: f64,
    /// Cluster PCAs.
    pub cluster_pca: f64,
    /// Rate search (includes `entropy_coding` and `decoding`).
    pub rate_search: f64,
    /// Building candidate files, summed over threads.
    pub entropy_coding: f64,
    /// Decoding candidate files for their KG error, summed over threads.
    pub decoding: f64,
    /// Candidate files built.
    pub files_built: u64,
    /// Candidate files decoded.
    pub files_decoded: u64,
}

/// Nanosecond counters behind [`StageTimes`], shared by the threads.
#[derive(Debug, Default)]
struct Clock {
    nanos: [AtomicU64; 7],
    built: AtomicU64,
    decoded: AtomicU64,
}

#[derive(Clone, Copy)]
enum Stage {
    Connectivity = 0,
    GlobalPca = 1,
    Clustering = 2,
    ClusterPca = 3,
    RateSearch = 4,
    Coding = 5,
    Decoding = 6,
}

impl Clock {
    fn add(&self, stage: Stage, since: Instant) {
        let ns = since.elapsed().as_nanos().min(u64::MAX as u128) as u64;
        self.nanos[stage as usize].fetch_add(ns, Ordering::Relaxed);
    }

    fn times(&self) -> StageTimes {
        let s = |st: Stage| self.nanos[st as usize].load(Ordering::Relaxed) as f64 * 1e-9;
        StageTimes {
            connectivity: s(Stage::Connectivity),
            global_pca: s(Stage::GlobalPca),
            clustering: s(Stage::Clustering),
            cluster_pca: s(Stage::ClusterPca),
            rate_search: s(Stage::RateSearch),
            entropy_coding: s(Stage::Coding),
            decoding: s(Stage::Decoding),
            files_built: self.built.load(Ordering::Relaxed),
            files_decoded: self.decoded.load(Ordering::Relaxed),
        }
    }
}

/// Everything about an animation that depends neither on the clustering
/// nor on the rate parameters: computed once.
pub struct Prepared<'a> {
    clock: Clock,
    anim: &'a Animation,
    conn: EncodedConnectivity,
    grid: Grid,
    perm_chunk: Vec<u8>,
    errors: ErrorAccumulator<'a>,
    keeps_order: bool,
    /// Trajectories of all vertices in grid units, row-major V x 3F.
    trajectories: Vec<f64>,
    /// PCA of all trajectories (the one-cluster model and the clustering features).
    global: Pca,
    /// Coordinates of every trajectory on the leading `rank` global
    /// components, row-major V x rank: the clustering features, and the
    /// subspace in which each cluster's PCA is solved.
    coords: Vec<f64>,
    /// Those components as the columns of a `3F x rank` matrix.
    frame: DMatrix<f64>,
    /// Average edge length (world units), for eq. 3.6.
    pub average_edge: f64,
    /// Squared error (grid units) that the cluster PCAs may leave out
    /// altogether: components beyond it are never computed (0: all are).
    tail_energy: f64,
    /// Fewest components a cluster PCA computes (a fixed `--basis`).
    min_basis: usize,
}

impl<'a> Prepared<'a> {
    /// Validates the animation, codes the connectivity and computes the
    /// global PCA.
    pub fn new(anim: &'a Animation, opts: &Options) -> Result<Prepared<'a>, EncodeError> {
        validate(anim)?;
        if !(8..=24).contains(&opts.grid_bits) {
            return Err(EncodeError::InvalidOption(
                "--grid-bits must be between 8 and 24".to_string(),
            ));
        }
        let clock = Clock::default();
        let t = Instant::now();
        let conn = connectivity::encode(anim.vertex_count, &anim.triangles)?;
        let keeps_order = !opts.reorder;
        let perm_chunk = if keeps_order {
            permutation::encode(&conn.order)
        } else {
            Vec::new()
        };
        clock.add(Stage::Connectivity, t);
        let t = Instant::now();
        let grid = Grid::fit(anim, opts.grid_bits);
        // Finite coordinates can still span more than f32 holds (-3e38 to
        // 3e38: an infinite step) or so little that the step underflows.
        if !grid.step.is_normal() {
            return Err(EncodeError::InvalidAnimation(format!(
                "the coordinates span too large or too small a range for a \
                 {}-bit grid in f32 (grid step {})",
                opts.grid_bits, grid.step
            )));
        }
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
        let errors = ErrorAccumulator::new(anim);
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
        // The global PCA serves as the one-cluster model and gives the
        // subspace below: it needs the components down to the smaller of
        // both tails (with a margin for rounding).
        let global_tail = tail_energy.min(0.5 * energy_of(SUBSPACE_KG));
        let global = Pca::fit_leading(&trajectories, dim, MAX_BASIS, global_tail, min_basis);
        // The subspace that keeps all but a negligible part of the motion
        // (truncation KG error below SUBSPACE_KG).
        let total: f64 = trajectories
            .chunks_exact(dim)
            .map(|t| {
                t.iter()
                    .zip(&global.mean)
                    .map(|(x, m)| (x - m) * (x - m))
                    .sum::<f64>()
            })
            .sum();
        let kg_of = |residual: f64| {
            100.0 * (residual.max(0.0) * step * step).sqrt() / errors.kg_denominator()
        };
        let mut rank = global.basis.len();
        let mut kept = 0.0;
        for (k, l) in global.eigenvalues.iter().enumerate() {
            kept += l;
            if kg_of(total - kept) <= SUBSPACE_KG {
                rank = k + 1;
                break;
            }
        }
        let frame = DMatrix::from_fn(dim, rank, |j, k| global.basis[k][j]);
        // Coordinates: the centred trajectories times the frame, as one
        // matrix product per block of vertices (blocks in parallel; each
        // block's product does not depend on the thread count).
        let mut coords = vec![0.0; v * rank];
        const BLOCK: usize = 256;
        if rank > 0 {
            coords
                .par_chunks_mut(BLOCK * rank)
                .zip(trajectories.par_chunks(BLOCK * dim))
                .for_each(|(o, t)| {
                    let rows = t.len() / dim;
                    let centred =
                        DMatrix::from_fn(rows, dim, |i, j| t[i * dim + j] - global.mean[j]);
                    let product = centred * &frame;
                    for i in 0..rows {
                        for k in 0..rank {
                            o[i * rank + k] = product[(i, k)];
                        }
                    }
                });
        }
        let average_edge = average_edge_length(anim);
        clock.add(Stage::GlobalPca, t);
        Ok(Prepared {
            clock,
            anim,
            errors,
            coords,
            frame,
            conn,
            grid,
            perm_chunk,
            keeps_order,
            trajectories,
            global,
            average_edge,
            tail_energy,
            min_basis,
        })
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

    /// Clusters the vertices as `opts` asks (`clusters` of them, before repair).
    pub fn cluster(&self, opts: &Options, clusters: usize) -> Vec<u32> {
        let t = Instant::now();
        let labels = self.cluster_untimed(opts, clusters);
        self.clock.add(Stage::Clustering, t);
        labels
    }

    fn cluster_untimed(&self, opts: &Options, clusters: usize) -> Vec<u32> {
        if clusters <= 1 {
            return vec![0; self.anim.vertex_count];
        }
        let dim = (2 * clusters).clamp(16, 64);
        let features = self.cluster_features(dim);
        let feature_dim = dim.min(self.frame.ncols());
        let input = cluster::ClusterInput {
            vertex_count: self.anim.vertex_count,
            frames: self.anim.frame_count,
            trajectories: &self.trajectories,
            features: &features,
            feature_dim,
            triangles: &self.anim.triangles,
        };
        let mut copts = cluster::ClusterOptions {
            method: opts.method,
            clusters,
            small_part: opts.small_part,
            seed: opts.seed,
            ..Default::default()
        };
        if let Some(p) = opts.distance_norm {
            copts.distance_norm = p;
        } else if opts.method == cluster::Method::KMeansL2 {
            copts.distance_norm = 2.0;
        }
        cluster::cluster(&input, &copts)
    }

    /// k-subspace refinement (beyond the thesis): moves each vertex to the
    /// cluster whose PCA subspace, with the basis sizes `sizes` of an
    /// encoding at coefficient step `step`, reconstructs its trajectory with
    /// the smallest residual energy plus the price of its coefficients
    /// (`REFINE_PRICE * N_c * step^2`, the distortion-equivalent of coding
    /// `N_c` coefficients). A vertex stays unless the move gains 10%; the
    /// result is repaired like any clustering.
    pub fn refine(
        &self,
        labels: &[u32],
        sizes: &[usize],
        step: f64,
        small_part: usize,
    ) -> Vec<u32> {
        self.refine_model(&self.model(labels.to_vec()), sizes, step, small_part)
    }

    /// [`Prepared::refine`] of the clustering of `model`, with its PCAs.
    pub fn refine_model(
        &self,
        model: &Model,
        sizes: &[usize],
        step: f64,
        small_part: usize,
    ) -> Vec<u32> {
        const REFINE_PRICE: f64 = 2.0;
        let t = Instant::now();
        let labels = &model.labels[..];
        let dim = 3 * self.anim.frame_count;
        let gmean = &self.global.mean;
        // Every cluster's residual energy comes from one matrix product per
        // block of vertices: the trajectories centred on the global mean
        // times [the clusters' kept basis vectors | the clusters' mean
        // offsets from the global mean]. With `x = t - global mean` and
        // `o_c = mean_c - global mean`: `|t - mean_c|^2 = |x|^2 - 2 x.o_c +
        // |o_c|^2` and the coefficient on `b` is `x.b - o_c.b`.
        let sizes: Vec<usize> = model
            .pcas
            .iter()
            .zip(sizes)
            .map(|(p, &n)| n.min(p.basis.len()))
            .collect();
        let k = model.pcas.len();
        let starts: Vec<usize> = sizes
            .iter()
            .scan(0usize, |acc, &n| {
                let s = *acc;
                *acc += n;
                Some(s)
            })
            .collect();
        let kept: usize = sizes.iter().sum();
        let ncols = kept + k;
        let offsets: Vec<Vec<f64>> = model
            .pcas
            .iter()
            .map(|p| p.mean.iter().zip(gmean).map(|(m, g)| m - g).collect())
            .collect();
        let mut cols = DMatrix::<f64>::zeros(dim, ncols);
        // Per cluster: |o_c|^2 and o_c.b for each kept basis vector b.
        let mut offset_norm = vec![0.0; k];
        let mut offset_proj = vec![0.0; kept];
        for (c, p) in model.pcas.iter().enumerate() {
            for (j, b) in p.basis.iter().take(sizes[c]).enumerate() {
                cols.column_mut(starts[c] + j).copy_from_slice(b);
                offset_proj[starts[c] + j] = offsets[c].iter().zip(b).map(|(o, x)| o * x).sum();
            }
            cols.column_mut(kept + c).copy_from_slice(&offsets[c]);
            offset_norm[c] = offsets[c].iter().map(|o| o * o).sum();
        }
        const BLOCK: usize = 256;
        let mut out = vec![0u32; self.anim.vertex_count];
        out.par_chunks_mut(BLOCK)
            .zip(self.trajectories.par_chunks(BLOCK * dim))
            .zip(labels.par_chunks(BLOCK))
            .for_each(|((out, traj), labels)| {
                let rows = labels.len();
                let centred = DMatrix::from_fn(rows, dim, |i, j| traj[i * dim + j] - gmean[j]);
                let product = &centred * &cols;
                for i in 0..rows {
                    let x2: f64 = centred.row(i).iter().map(|x| x * x).sum();
                    let mut best = (f64::INFINITY, labels[i]);
                    for c in 0..k {
                        let mut e = x2 - 2.0 * product[(i, kept + c)] + offset_norm[c];
                        for j in starts[c]..starts[c] + sizes[c] {
                            let cf = product[(i, j)] - offset_proj[j];
                            e -= cf * cf;
                        }
                        let mut cost = e.max(0.0) + REFINE_PRICE * sizes[c] as f64 * step * step;
                        if c as u32 == labels[i] {
                            cost *= 0.9;
                        }
                        if cost < best.0 {
                            best = (cost, c as u32);
                        }
                    }
                    out[i] = best.1;
                }
            });
        cluster::repair(
            &mut out,
            self.anim.vertex_count,
            &self.anim.triangles,
            small_part,
        );
        self.clock.add(Stage::Clustering, t);
        out
    }

    /// The model for a clustering (`labels[v]` in `0..K`, contiguous).
    pub fn model(&self, labels: Vec<u32>) -> Model<'_> {
        let t = Instant::now();
        let model = self.model_untimed(labels);
        self.clock.add(Stage::ClusterPca, t);
        model
    }

    fn model_untimed(&self, labels: Vec<u32>) -> Model<'_> {
        let k = labels.iter().map(|&l| l as usize + 1).max().unwrap_or(1);
        let dim = 3 * self.anim.frame_count;
        let mut members: Vec<Vec<u32>> = vec![Vec::new(); k];
        for (v, &l) in labels.iter().enumerate() {
            members[l as usize].push(v as u32);
        }
        let fitted: Vec<(Vec<f64>, Pca)> = if k == 1 {
            vec![(self.trajectories.clone(), self.global.clone())]
        } else {
            members
                .par_iter()
                .map(|m| {
                    let r = self.frame.ncols();
                    let mut rows = Vec::with_capacity(m.len() * dim);
                    let mut coords = Vec::with_capacity(m.len() * r);
                    for &v in m {
                        let v = v as usize;
                        rows.extend_from_slice(&self.trajectories[v * dim..(v + 1) * dim]);
                        coords.extend_from_slice(&self.coords[v * r..(v + 1) * r]);
                    }
                    // The energy the left-out components may carry: this
                    // cluster's share (by vertex count) of `tail_energy`.
                    let tail = self.tail_energy * m.len() as f64 / self.anim.vertex_count as f64;
                    let pca = Pca::fit_in_subspace(
                        &rows,
                        dim,
                        &coords,
                        &self.frame,
                        CLUSTER_MAX_BASIS,
                        tail,
                        self.min_basis,
                    );
                    (rows, pca)
                })
                .collect()
        };
        let (rows, pcas): (Vec<Vec<f64>>, Vec<Pca>) = fitted.into_iter().unzip();
        let energies = rows
            .par_iter()
            .zip(&pcas)
            .map(|(r, p)| {
                r.chunks_exact(dim)
                    .map(|t| {
                        t.iter()
                            .zip(&p.mean)
                            .map(|(x, m)| (x - m) * (x - m))
                            .sum::<f64>()
                    })
                    .sum()
            })
            .collect();
        Model {
            prep: self,
            labels,
            members,
            rows,
            pcas,
            energies,
        }
    }
}

/// A clustering with each cluster's PCA: built into files many times by the
/// rate control.
pub struct Model<'p> {
    prep: &'p Prepared<'p>,
    /// Cluster of each input vertex.
    labels: Vec<u32>,
    /// Input vertices of each cluster.
    members: Vec<Vec<u32>>,
    /// Trajectories (grid units) of each cluster's members, row-major.
    rows: Vec<Vec<f64>>,
    pcas: Vec<Pca>,
    /// Total squared deviation of each cluster's trajectories from its mean.
    energies: Vec<f64>,
}

impl<'p> Model<'p> {
    fn frames(&self) -> usize {
        self.prep.anim.frame_count
    }

    /// Number of clusters.
    pub fn cluster_count(&self) -> usize {
        self.members.len()
    }

    /// Cluster of each input vertex.
    pub fn labels(&self) -> &[u32] {
        &self.labels
    }

    /// Largest basis size each cluster has.
    pub fn max_sizes(&self) -> Vec<usize> {
        self.pcas.iter().map(|p| p.basis.len()).collect()
    }

    /// Vertices per cluster.
    pub fn cluster_sizes(&self) -> Vec<usize> {
        self.members.iter().map(Vec::len).collect()
    }

    /// Quantises every cluster with `params[c]` and writes the file.
    pub fn build(&self, params: &[QuantParams]) -> Vec<u8> {
        let t = Instant::now();
        let bytes = self.build_untimed(params);
        self.prep.clock.add(Stage::Coding, t);
        self.prep.clock.built.fetch_add(1, Ordering::Relaxed);
        bytes
    }

    fn build_untimed(&self, params: &[QuantParams]) -> Vec<u8> {
        let prep = self.prep;
        let frames = self.frames();
        let clusters: Vec<QuantCluster> = self
            .pcas
            .par_iter()
            .zip(&self.rows)
            .zip(params)
            .map(|((pca, rows), p)| geometry::quantize(pca, rows, frames, p))
            .collect();
        let v = prep.anim.vertex_count;
        // Coefficients per input vertex.
        let mut local = vec![0usize; v];
        for m in &self.members {
            for (i, &vert) in m.iter().enumerate() {
                local[vert as usize] = i;
            }
        }
        let coef_of = |vert: usize| {
            let c = &clusters[self.labels[vert] as usize];
            &c.coefs[local[vert] * c.n..(local[vert] + 1) * c.n]
        };
        let max_basis = clusters.iter().map(|c| c.n).max().unwrap_or(0);
        let k = clusters.len() as u32;
        let traversal = geometry::Traversal {
            order: &prep.conn.order,
            predictions: &prep.conn.predictions,
            labels: &self.labels,
            cluster_count: k,
        };
        let predicted = geometry::choose_predicted(traversal, max_basis, &coef_of);
        let mut clus = RangeEncoder::new();
        geometry::code_cluster_records(&mut clus, &clusters);
        let coef_chunk = geometry::code_vertices(&mut clus, traversal, &predicted, coef_of);
        let (basi, mean) = geometry::code_bases(&clusters, frames);
        let header = Header {
            vertex_count: v as u32,
            triangle_count: prep.anim.triangles.len() as u32,
            frame_count: frames as u32,
            cluster_count: k,
            basis_total: clusters.iter().map(|c| c.n as u32).sum(),
            coefficient_count: clusters.iter().map(|c| c.coefs.len() as u32).sum(),
            max_basis: max_basis as u32,
            basis_words: clusters
                .iter()
                .map(|c| c.packed_basis_words(frames) as u32)
                .sum(),
            connectivity: prep.conn.counts,
            grid_origin: prep.grid.origin,
            grid_step: prep.grid.step,
            flags: if prep.keeps_order {
                FLAG_KEEPS_ORDER
            } else {
                0
            },
            ..Header::default()
        };
        let chunks: [Vec<u8>; CHUNK_COUNT] = [
            prep.conn.bytes.clone(),
            prep.perm_chunk.clone(),
            clus.finish(),
            basi,
            mean,
            coef_chunk,
        ];
        container::write(&header, &chunks)
    }

    /// Decodes `bytes` with the decoder and measures its KG error (percent)
    /// against the input.
    pub fn measure(&self, bytes: &[u8]) -> Result<f64, EncodeError> {
        let t = Instant::now();
        let kg = self.measure_untimed(bytes);
        self.prep.clock.add(Stage::Decoding, t);
        self.prep.clock.decoded.fetch_add(1, Ordering::Relaxed);
        kg
    }

    fn measure_untimed(&self, bytes: &[u8]) -> Result<f64, EncodeError> {
        let prep = self.prep;
        let order = if prep.keeps_order {
            None
        } else {
            Some(&prep.conn.order[..])
        };
        let report = prep
            .errors
            .measure(bytes, order)
            .map_err(|e| EncodeError::Internal(format!("decoding own output: {e}")))?;
        Ok(report.kg_percent)
    }

    /// The KG error (percent) that PCA truncation alone causes with
    /// `sizes[c]` basis vectors in cluster `c` (before quantisation).
    pub fn truncation_kg(&self, sizes: &[usize]) -> f64 {
        let residual: f64 = self
            .pcas
            .iter()
            .zip(&self.energies)
            .zip(sizes)
            .map(|((p, &e), &n)| p.residual_energy(n, e))
            .sum();
        let step = self.prep.grid.step as f64;
        100.0 * (residual * step * step).sqrt() / self.prep.errors.kg_denominator()
    }

    /// Truncation levels, from coarse to fine: level `i` keeps, in every
    /// cluster, the components whose eigenvalue per coded value (the
    /// component's energy over the `V_c + 3F` values it costs) is at least
    /// the `i`-th largest such value. With one cluster, level `i` is basis
    /// size `i + 1`. The same threshold in every cluster spends the error
    /// where it buys the most.
    pub fn levels(&self) -> Vec<f64> {
        let dim = 3.0 * self.frames() as f64;
        let mut all: Vec<f64> = self
            .pcas
            .iter()
            .zip(&self.members)
            .flat_map(|(p, m)| {
                let cost = m.len() as f64 + dim;
                p.eigenvalues.iter().map(move |l| l / cost)
            })
            .collect();
        all.sort_by(|a, b| b.total_cmp(a));
        all
    }

    /// Basis size per cluster at truncation threshold `threshold` (see
    /// [`Model::levels`]).
    pub fn sizes_at(&self, threshold: f64) -> Vec<usize> {
        let dim = 3.0 * self.frames() as f64;
        self.pcas
            .iter()
            .zip(&self.members)
            .map(|(p, m)| {
                let cost = m.len() as f64 + dim;
                p.eigenvalues
                    .iter()
                    .take_while(|&&l| l / cost >= threshold)
                    .count()
            })
            .collect()
    }

    /// Per cluster, the smallest basis size whose PCA error (thesis eq. 3.6:
    /// mean absolute trajectory error over the average edge length) is at
    /// most `bound`.
    pub fn sizes_for_bound(&self, bound: f64) -> Vec<usize> {
        let dim = 3 * self.frames();
        let scale = self.prep.grid.step as f64 / self.prep.average_edge.max(1e-30);
        self.pcas
            .iter()
            .zip(&self.rows)
            .map(|(pca, rows)| {
                let mut residual: Vec<f64> = rows
                    .chunks_exact(dim)
                    .flat_map(|t| t.iter().zip(&pca.mean).map(|(x, m)| x - m))
                    .collect();
                let mean_abs = |r: &[f64]| {
                    r.iter().map(|x| x.abs()).sum::<f64>() / r.len().max(1) as f64 * scale
                };
                if mean_abs(&residual) <= bound {
                    return 0;
                }
                for (n, b) in pca.basis.iter().enumerate() {
                    residual.par_chunks_mut(dim).for_each(|r| {
                        let c: f64 = r.iter().zip(b).map(|(x, d)| x * d).sum();
                        for (x, d) in r.iter_mut().zip(b) {
                            *x -= c * d;
                        }
                    });
                    if mean_abs(&residual) <= bound {
                        return n + 1;
                    }
                }
                pca.basis.len()
            })
            .collect()
    }

    /// The coefficient step that gives a quantisation KG error of about `kg`
    /// percent with basis sizes `sizes` (uniform quantisation noise model).
    pub fn step_for_quantization_kg(&self, sizes: &[usize], kg: f64) -> f64 {
        let dim = 3.0 * self.frames() as f64;
        let v = self.prep.anim.vertex_count as f64;
        let step = self.prep.grid.step as f64;
        let allowed = kg / 100.0 * self.prep.errors.kg_denominator() / step; // grid units
        let terms: f64 = self
            .members
            .iter()
            .zip(sizes)
            .map(|(m, &n)| m.len() as f64 * n as f64 + dim * n as f64 + dim)
            .sum();
        let grid_noise = v * dim / 12.0;
        ((allowed * allowed - grid_noise).max(allowed * allowed * 0.05) * 12.0 / terms.max(1.0))
            .sqrt()
    }

    /// Parameters for the given basis sizes and one coefficient step.
    pub fn params(&self, sizes: &[usize], step: f64) -> Vec<QuantParams> {
        sizes
            .iter()
            .map(|&n| QuantParams {
                basis_size: n,
                coef_step: step,
                basis_factor: 1.0,
                mean_factor: 1.0,
            })
            .collect()
    }

    /// Encodes at `target` with this clustering.
    pub fn encode(
        &self,
        target: Target,
        basis_size: Option<usize>,
    ) -> Result<Encoded, EncodeError> {
        match target {
            Target::ErrorBound(bound) => {
                let sizes = match basis_size {
                    Some(n) => vec![n; self.cluster_count()],
                    None => self.sizes_for_bound(bound),
                };
                let sizes: Vec<usize> = sizes
                    .iter()
                    .zip(&self.pcas)
                    .map(|(&n, p)| n.min(p.basis.len()))
                    .collect();
                // Quantisation noise matched to the PCA error.
                let kg_pca = self.truncation_kg(&sizes).max(1e-4);
                let step = self.step_for_quantization_kg(&sizes, kg_pca);
                let bytes = self.build(&self.params(&sizes, step));
                let kg = self.measure(&bytes)?;
                Ok(Encoded {
                    bytes,
                    basis_sizes: sizes,
                    cluster_sizes: self.cluster_sizes(),
                    labels: self.labels.clone(),
                    coef_step: step,
                    kg,
                })
            }
            Target::Kg(target) => crate::ratecontrol::search_kg(self, target, basis_size),
        }
    }
}

/// Encodes `anim` as `opts` asks.
pub fn encode(anim: &Animation, opts: &Options) -> Result<Encoded, EncodeError> {
    Ok(encode_timed(anim, opts)?.0)
}

/// [`encode`], and where it spent its time.
pub fn encode_timed(
    anim: &Animation,
    opts: &Options,
) -> Result<(Encoded, StageTimes), EncodeError> {
    check_options(opts)?;
    let prep = Prepared::new(anim, opts)?;
    let encoded = encode_prepared(&prep, opts)?;
    Ok((encoded, prep.stage_times()))
}

fn check_options(opts: &Options) -> Result<(), EncodeError> {
    match opts.target {
        Target::Kg(p) if !(p > 0.0 && p.is_finite()) => Err(EncodeError::InvalidOption(
            "--kg must be a positive number".to_string(),
        )),
        Target::ErrorBound(d) if !(d > 0.0 && d.is_finite()) => Err(EncodeError::InvalidOption(
            "--error must be a positive number".to_string(),
        )),
        _ => match opts.clusters {
            ClusterCount::Fixed(0) => Err(EncodeError::InvalidOption(
                "--clusters must be at least 1".to_string(),
            )),
            ClusterCount::Fixed(n) if n > MAX_CLUSTERS => Err(EncodeError::InvalidOption(format!(
                "--clusters must be at most {MAX_CLUSTERS}"
            ))),
            _ => match opts.distance_norm {
                Some(p) if !(p >= 1.0 && p.is_finite()) => Err(EncodeError::InvalidOption(
                    "--distance-norm must be a number >= 1".to_string(),
                )),
                _ => Ok(()),
            },
        },
    }
}

/// A clustering, its model and the best file the rate control found for it.
struct Trial<'p> {
    model: Model<'p>,
    searched: crate::ratecontrol::Searched,
}

/// The rate control for one clustering at `effort`.
fn search_model<'p>(
    prep: &'p Prepared,
    model: Model<'p>,
    opts: &Options,
    effort: Effort,
    hint: Hint,
) -> Result<Trial<'p>, EncodeError> {
    let t = Instant::now();
    let searched = match opts.target {
        Target::Kg(target) => {
            crate::ratecontrol::search(&model, target, opts.basis_size, effort, hint)?
        }
        Target::ErrorBound(_) => crate::ratecontrol::Searched {
            encoded: model.encode(opts.target, opts.basis_size)?,
            hint,
            level: None,
        },
    };
    prep.clock.add(Stage::RateSearch, t);
    Ok(Trial { model, searched })
}

/// Encodes with a prepared animation: a fixed cluster count, or the descent
/// over the count that `--clusters auto` asks for.
///
/// Every clustering tried is judged by an [`Effort::Estimate`] search (the
/// levels compared on undecoded files, the winner decoded); the clustering
/// that is kept in the end gets an [`Effort::Full`] search. Each search
/// starts from what the one before learned ([`Hint`]), in the fixed order
/// the counts are tried in.
pub fn encode_prepared(prep: &Prepared, opts: &Options) -> Result<Encoded, EncodeError> {
    // Each count is judged after one refinement round (refined clusterings
    // favour other counts than raw ones); the winner gets the remaining rounds.
    let during_descent = opts.refine_rounds.min(1);
    let mut hint = Hint::default();
    let mut at = |k: usize| -> Result<Trial, EncodeError> {
        let model = prep.model(prep.cluster(opts, k));
        let first = search_model(prep, model, opts, Effort::Estimate, hint)?;
        let trial = refine_while_smaller(prep, opts, first, during_descent)?;
        hint = trial.searched.hint;
        Ok(trial)
    };
    let best = match opts.clusters {
        ClusterCount::Fixed(k) => at(k.min(prep.anim.vertex_count))?,
        ClusterCount::Auto => {
            crate::ratecontrol::descend_cluster_count(prep.anim.vertex_count, &mut at, |t| {
                t.searched.encoded.bytes.len()
            })?
            .0
        }
    };
    let best = refine_while_smaller(prep, opts, best, opts.refine_rounds - during_descent)?;
    if matches!(opts.target, Target::Kg(_)) {
        let hint = best.searched.hint;
        let last = search_model(prep, best.model, opts, Effort::Full, hint)?;
        // The full search starts over from the estimates; keep the smaller.
        if last.searched.encoded.bytes.len() <= best.searched.encoded.bytes.len() {
            return Ok(last.searched.encoded);
        }
        return Ok(best.searched.encoded);
    }
    Ok(best.searched.encoded)
}

/// Up to `rounds` rounds of k-subspace refinement, kept while the file
/// shrinks. A round is two assignment steps (each vertex to the cluster
/// whose subspace codes it cheapest, see [`Prepared::refine`], then the
/// cluster PCAs again) and one rate search.
fn refine_while_smaller<'p>(
    prep: &'p Prepared,
    opts: &Options,
    mut best: Trial<'p>,
    rounds: usize,
) -> Result<Trial<'p>, EncodeError> {
    for _ in 0..rounds {
        let e = &best.searched.encoded;
        if e.basis_sizes.len() < 2 {
            break;
        }
        let labels = prep.refine_model(&best.model, &e.basis_sizes, e.coef_step, opts.small_part);
        if labels == e.labels {
            break;
        }
        // A second assignment step against the moved clusters' own PCAs
        // (same sizes and step): a round gets closer to a fixed point of
        // the k-subspace iteration before the rate control judges it.
        let mut model = prep.model(labels);
        let again = prep.refine_model(&model, &e.basis_sizes, e.coef_step, opts.small_part);
        if again != model.labels {
            model = prep.model(again);
        }
        let hint = best.searched.hint;
        let next = search_model(prep, model, opts, Effort::Estimate, hint)?;
        if next.searched.encoded.bytes.len() >= e.bytes.len() {
            break;
        }
        best = next;
    }
    Ok(best)
}

fn validate(anim: &Animation) -> Result<(), EncodeError> {
    let bad = |m: &str| Err(EncodeError::InvalidAnimation(m.to_string()));
    if anim.vertex_count == 0 {
        return bad("no vertices");
    }
    if anim.frame_count == 0 {
        return bad("no frames");
    }
    if anim.triangles.is_empty() {
        return bad("no triangles");
    }
    if anim.positions.len() != anim.vertex_count * anim.frame_count * 3 {
        return bad("position count does not match vertices x frames");
    }
    if anim.positions.iter().any(|x| !x.is_finite()) {
        return bad("non-finite coordinate");
    }
    let limits = dymesh_decoder::limits::MAX_VERTICES as usize;
    if anim.vertex_count > limits || anim.frame_count > dymesh_decoder::limits::MAX_FRAMES as usize
    {
        return bad("too many vertices or frames for the format's limits (FORMAT.md)");
    }
    Ok(())
}

/// Average edge length over all frames (world units).
pub fn average_edge_length(anim: &Animation) -> f64 {
    let edges = anim.edges();
    let total: f64 = (0..anim.frame_count)
        .into_par_iter()
        .map(|f| {
            edges
                .iter()
                .map(|&(a, b)| {
                    let p = anim.position(f, a as usize);
                    let q = anim.position(f, b as usize);
                    (0..3)
                        .map(|i| ((p[i] - q[i]) as f64).powi(2))
                        .sum::<f64>()
                        .sqrt()
                })
                .sum::<f64>()
        })
        .collect::<Vec<f64>>()
        // In frame order, whatever the thread count.
        .iter()
        .sum();
    total / (edges.len() * anim.frame_count).max(1) as f64
}

/// A whole decoded file.
#[derive(Debug, Clone)]
pub struct Decoded {
    /// Its header.
    pub info: Info,
    /// Triangles (input vertex indices when the file keeps the order).
    pub triangles: Vec<[u32; 3]>,
    /// Frame-major `f32` positions.
    pub positions: Vec<f32>,
}

/// Decodes a whole file with the decoder crate.
pub fn decode_all(bytes: &[u8]) -> Result<Decoded, dymesh_decoder::Error> {
    let info = Info::parse(bytes)?;
    let mut work = vec![0i32; info.work_words()];
    let mut dec = Decoder::new(bytes, &mut work)?;
    let mut tris = vec![[0u32; 3]; info.triangle_count as usize];
    dec.triangles(&mut tris)?;
    let v = info.vertex_count as usize;
    let mut positions = vec![0f32; v * 3 * info.frame_count as usize];
    let dec = &dec;
    positions
        .par_chunks_mut(v * 3)
        .enumerate()
        .try_for_each(|(f, out)| {
            let mut frame = vec![[0f32; 3]; v];
            dec.decode_frame_f32(f as u32, &mut frame)?;
            for (o, p) in out.chunks_exact_mut(3).zip(&frame) {
                o.copy_from_slice(p);
            }
            Ok::<(), dymesh_decoder::Error>(())
        })?;
    Ok(Decoded {
        info,
        triangles: tris,
        positions,
    })
}
