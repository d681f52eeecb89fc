//! The encoder pipeline: connectivity, grid, clusters, PCA, quantisation,
//! coding, and the rate control that picks the parameters.

use crate::animation::Animation;
use crate::connectivity::{self, ConnectivityError, EncodedConnectivity};
use crate::container::{self, Header};
use crate::entropy::RangeEncoder;
use crate::geometry::{self, QuantCluster, QuantParams};
use crate::metrics::ErrorAccumulator;
use crate::pca::Pca;
use crate::permutation;
use dymesh_decoder::container::CHUNK_COUNT;
use dymesh_decoder::{Decoder, Info};
use rayon::prelude::*;
use std::fmt;

/// What the encoder aims for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// The smallest file whose KG error (percent) is at most this.
    Kg(f64),
    /// The PCA error bound of thesis eq. 3.6 (mean absolute trajectory error
    /// in units of the average edge length); quantisation matched to it.
    ErrorBound(f64),
}

/// Encoder options.
#[derive(Debug, Clone)]
pub struct Options {
    /// Rate target.
    pub target: Target,
    /// Number of clusters (1 until clustering lands).
    pub clusters: usize,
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
            clusters: 1,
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
    /// Coefficient step (grid units) used.
    pub coef_step: f64,
    /// KG error (percent) of the decoded file, measured by decoding it.
    pub kg: f64,
}

/// Everything about an animation that does not depend on the rate
/// parameters: computed once, then built into files many times.
pub struct Model<'a> {
    anim: &'a Animation,
    conn: EncodedConnectivity,
    grid: Grid,
    perm_chunk: Vec<u8>,
    /// Cluster of each input vertex.
    labels: Vec<u32>,
    /// Input vertices of each cluster.
    members: Vec<Vec<u32>>,
    /// Trajectories (grid units) of each cluster's members, row-major.
    rows: Vec<Vec<f64>>,
    pcas: Vec<Pca>,
    /// Total squared deviation of each cluster's trajectories from its mean.
    energies: Vec<f64>,
    errors: ErrorAccumulator<'a>,
    keeps_order: bool,
    /// Average edge length (world units), for eq. 3.6.
    pub average_edge: f64,
}

impl<'a> Model<'a> {
    /// Codes the connectivity and computes each cluster's PCA.
    pub fn new(anim: &'a Animation, opts: &Options) -> Result<Model<'a>, EncodeError> {
        validate(anim)?;
        if opts.clusters != 1 {
            return Err(EncodeError::InvalidOption(
                "only --clusters 1 is supported by this version".to_string(),
            ));
        }
        if !(8..=24).contains(&opts.grid_bits) {
            return Err(EncodeError::InvalidOption(
                "--grid-bits must be between 8 and 24".to_string(),
            ));
        }
        let conn = connectivity::encode(anim.vertex_count, &anim.triangles)?;
        let grid = Grid::fit(anim, opts.grid_bits);
        let v = anim.vertex_count;
        let frames = anim.frame_count;
        let dim = 3 * frames;
        let labels = vec![0u32; v];
        let members: Vec<Vec<u32>> = vec![(0..v as u32).collect()];
        let to_grid = |f: usize, vert: usize, a: usize| {
            (anim.positions[(f * v + vert) * 3 + a] as f64 - grid.origin[a] as f64)
                / grid.step as f64
        };
        let rows: Vec<Vec<f64>> = members
            .iter()
            .map(|m| {
                let mut r = vec![0.0; m.len() * dim];
                r.par_chunks_mut(dim)
                    .zip(m.par_iter())
                    .for_each(|(row, &vert)| {
                        for f in 0..frames {
                            for a in 0..3 {
                                row[3 * f + a] = to_grid(f, vert as usize, a);
                            }
                        }
                    });
                r
            })
            .collect();
        let max_basis = dymesh_decoder::container::limits::MAX_BASIS as usize;
        let pcas: Vec<Pca> = rows.iter().map(|r| Pca::fit(r, dim, max_basis)).collect();
        let energies = rows
            .iter()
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
        let keeps_order = !opts.reorder;
        let perm_chunk = if keeps_order {
            permutation::encode(&conn.order)
        } else {
            Vec::new()
        };
        let average_edge = average_edge_length(anim);
        Ok(Model {
            anim,
            errors: ErrorAccumulator::new(anim),
            conn,
            grid,
            perm_chunk,
            labels,
            members,
            rows,
            pcas,
            energies,
            keeps_order,
            average_edge,
        })
    }

    /// Number of frames.
    fn frames(&self) -> usize {
        self.anim.frame_count
    }

    /// Quantises every cluster with `params[c]` and writes the file.
    pub fn build(&self, params: &[QuantParams]) -> Vec<u8> {
        let frames = self.frames();
        let clusters: Vec<QuantCluster> = self
            .pcas
            .par_iter()
            .zip(&self.rows)
            .zip(params)
            .map(|((pca, rows), p)| geometry::quantize(pca, rows, frames, p))
            .collect();
        let v = self.anim.vertex_count;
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
            order: &self.conn.order,
            predictions: &self.conn.predictions,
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
            triangle_count: self.anim.triangles.len() as u32,
            frame_count: frames as u32,
            cluster_count: k,
            basis_total: clusters.iter().map(|c| c.n as u32).sum(),
            coefficient_count: clusters.iter().map(|c| c.coefs.len() as u32).sum(),
            max_basis: max_basis as u32,
            connectivity: self.conn.counts,
            grid_origin: self.grid.origin,
            grid_step: self.grid.step,
            keeps_order: self.keeps_order,
        };
        let chunks: [Vec<u8>; CHUNK_COUNT] = [
            self.conn.bytes.clone(),
            self.perm_chunk.clone(),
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
        let order = if self.keeps_order {
            None
        } else {
            Some(&self.conn.order[..])
        };
        let report = self
            .errors
            .measure(bytes, order)
            .map_err(|e| EncodeError::Internal(format!("decoding own output: {e}")))?;
        Ok(report.kg_percent)
    }

    /// The KG error (percent) that PCA truncation alone causes with `n`
    /// basis vectors in every cluster (before quantisation).
    pub fn truncation_kg(&self, n: usize) -> f64 {
        let residual: f64 = self
            .pcas
            .iter()
            .zip(&self.energies)
            .map(|(p, &e)| p.residual_energy(n, e))
            .sum();
        let step = self.grid.step as f64;
        100.0 * (residual * step * step).sqrt() / self.errors.kg_denominator()
    }

    /// Smallest basis size whose PCA error (thesis eq. 3.6: mean absolute
    /// trajectory error over the average edge length) is at most `bound`.
    pub fn basis_size_for_bound(&self, bound: f64) -> usize {
        let pca = &self.pcas[0];
        let rows = &self.rows[0];
        let dim = 3 * self.frames();
        let members = rows.len() / dim;
        let scale = self.grid.step as f64 / self.average_edge.max(1e-30);
        let mut residual: Vec<f64> = rows
            .chunks_exact(dim)
            .flat_map(|t| {
                t.iter()
                    .zip(&pca.mean)
                    .map(|(x, m)| x - m)
                    .collect::<Vec<_>>()
            })
            .collect();
        let mean_abs =
            |r: &[f64]| r.iter().map(|x| x.abs()).sum::<f64>() / r.len().max(1) as f64 * scale;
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
        let _ = members;
        pca.basis.len()
    }

    /// Largest basis size available.
    pub fn max_basis(&self) -> usize {
        self.pcas.iter().map(|p| p.basis.len()).max().unwrap_or(0)
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.anim.vertex_count
    }

    /// The KG denominator in grid units squared is not needed outside; the
    /// coefficient step that gives a quantisation KG error of about `kg`
    /// percent with basis size `n` (uniform quantisation noise model).
    pub fn step_for_quantization_kg(&self, n: usize, kg: f64) -> f64 {
        let v = self.anim.vertex_count as f64;
        let dim = 3.0 * self.frames() as f64;
        let step = self.grid.step as f64;
        let allowed = kg / 100.0 * self.errors.kg_denominator() / step; // grid units
        let terms = v * n as f64 + dim * n as f64 + dim;
        let grid_noise = v * dim / 12.0;
        ((allowed * allowed - grid_noise).max(allowed * allowed * 0.05) * 12.0 / terms.max(1.0))
            .sqrt()
    }
}

/// Parameters for one basis size and coefficient step, in every cluster.
pub fn uniform_params(clusters: usize, n: usize, step: f64) -> Vec<QuantParams> {
    vec![
        QuantParams {
            basis_size: n,
            coef_step: step,
            basis_factor: 1.0,
            mean_factor: 1.0
        };
        clusters
    ]
}

/// Encodes `anim` as `opts` asks.
pub fn encode(anim: &Animation, opts: &Options) -> Result<Encoded, EncodeError> {
    let model = Model::new(anim, opts)?;
    encode_model(&model, opts)
}

/// Encodes with a prepared [`Model`].
pub fn encode_model(model: &Model, opts: &Options) -> Result<Encoded, EncodeError> {
    let clusters = 1;
    let max_n = model.max_basis();
    match opts.target {
        Target::ErrorBound(bound) => {
            if !(bound > 0.0 && bound.is_finite()) {
                return Err(EncodeError::InvalidOption(
                    "--error must be a positive number".to_string(),
                ));
            }
            let n = opts
                .basis_size
                .unwrap_or_else(|| model.basis_size_for_bound(bound))
                .min(max_n);
            // Quantisation noise matched to the PCA error.
            let kg_pca = model.truncation_kg(n).max(1e-4);
            let step = model.step_for_quantization_kg(n, kg_pca);
            let bytes = model.build(&uniform_params(clusters, n, step));
            let kg = model.measure(&bytes)?;
            Ok(Encoded {
                bytes,
                basis_sizes: vec![n],
                coef_step: step,
                kg,
            })
        }
        Target::Kg(target) => {
            if !(target > 0.0 && target.is_finite()) {
                return Err(EncodeError::InvalidOption(
                    "--kg must be a positive number".to_string(),
                ));
            }
            crate::ratecontrol::search_kg(model, target, opts.basis_size, clusters)
        }
    }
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
    let limits = dymesh_decoder::container::limits::MAX_VERTICES as usize;
    if anim.vertex_count > limits
        || anim.frame_count > dymesh_decoder::container::limits::MAX_FRAMES as usize
    {
        return bad("too many vertices or frames for the format's limits (FORMAT.md)");
    }
    Ok(())
}

/// Average edge length over all frames (world units).
pub fn average_edge_length(anim: &Animation) -> f64 {
    let mut edges: Vec<(u32, u32)> = anim
        .triangles
        .iter()
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect();
    edges.sort_unstable();
    edges.dedup();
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
