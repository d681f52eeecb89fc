//! One clustering with each cluster's PCA: takes the [`Prepared`] animation
//! and a label per vertex, gives a [`Model`] that the rate control
//! ([`RateModel`]) builds into candidate files (quantisation, then every
//! chunk of [`crate::bitstream`]) and measures by decoding them; and the
//! [`Encoded`] file chosen.

use crate::bitstream::coefficients::{self, choose_predicted, Traversal};
use crate::bitstream::container::{self, Header};
use crate::bitstream::{bases, clusters};
use crate::error::{EncodeError, Reached, Unreachable};
use crate::options::{Options, Target};
use crate::pca::{self, Pca};
use crate::prepare::{Prepared, Requantise};
use crate::quantize::{quantize_centred_exact, ExactCoefficients, QuantCluster, QuantParams};
use crate::ratecontrol::{self, Candidate, Effort, Goal, Hint, Measured, Outcome, RateModel};
use crate::timing::Stage;
use dymesh_decoder::codec::format::{TimeBase, CHUNK_COUNT, FLAG_KEEPS_ORDER};
use rayon::prelude::*;
use std::ops::Range;
use std::sync::OnceLock;

/// Most basis vectors a cluster's PCA keeps (far beyond what any useful
/// KG target needs: one cluster of chicken needs 76 at KG 0.1 %).
const CLUSTER_MAX_BASIS: usize = 256;

/// One encoded file with what went into it.
#[derive(Debug, Clone)]
pub struct Encoded {
    /// The .dym bytes.
    pub bytes: Vec<u8>,
    /// Basis size per cluster.
    pub basis_sizes: Vec<usize>,
    /// Geometry vertices (welded input vertices) per cluster.
    pub cluster_sizes: Vec<usize>,
    /// Cluster of each input vertex.
    pub labels: Vec<u32>,
    /// What welding and cutting did to the mesh.
    pub mesh: crate::mesh::MeshStats,
    /// Coefficient step (grid units) the rate control asked for (a cluster
    /// may use a coarser one: the finest its 16-bit coefficients hold).
    pub coef_step: f64,
    /// KG error (percent, thesis eq. 2.54) of the file, measured by
    /// decoding it with the decoder crate and comparing with the input.
    pub kg: f64,
    /// Mean absolute coordinate error over the average edge length (thesis
    /// eq. 3.6; see [`crate::metrics::ErrorReport`]) of the file, measured
    /// the same way.
    pub edge_error: f64,
    /// Frames of each temporal segment (one entry for a file of one
    /// segment).
    pub segment_frames: Vec<usize>,
    /// Each temporal segment's figures, in order (one entry for a file of
    /// one segment). A file of several segments has a clustering and bases
    /// per segment: its `basis_sizes`, `cluster_sizes` and `labels` are
    /// empty (they are here, per segment, but for the labels), and its
    /// `coef_step` is the finest of its segments'.
    pub segments: Vec<SegmentFigures>,
}

impl Encoded {
    /// The most clusters of any segment.
    pub fn clusters(&self) -> usize {
        self.segments
            .iter()
            .map(|s| s.basis_sizes.len())
            .max()
            .unwrap_or(self.basis_sizes.len())
    }
}

/// What went into one temporal segment of an [`Encoded`] file.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SegmentFigures {
    /// Its frames.
    pub frames: usize,
    /// Basis size per cluster.
    pub basis_sizes: Vec<usize>,
    /// Geometry vertices per cluster.
    pub cluster_sizes: Vec<usize>,
    /// Coefficient step (grid units) the rate control asked for.
    pub coef_step: f64,
    /// KG error (percent) of the segment against its own frames, measured.
    pub kg: f64,
    /// Bytes of the file the segment was encoded as on its own (header and
    /// mesh included); for a segment sharing the file's model, of its BASI
    /// and MEAN chunks.
    pub bytes: usize,
}

impl SegmentFigures {
    /// The figures of a file of one segment.
    pub(crate) fn of(e: &Encoded) -> SegmentFigures {
        SegmentFigures {
            frames: e.segment_frames.iter().sum(),
            basis_sizes: e.basis_sizes.clone(),
            cluster_sizes: e.cluster_sizes.clone(),
            coef_step: e.coef_step,
            kg: e.kg,
            bytes: e.bytes.len(),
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
    /// Per cluster: the trajectories (grid units) of its members minus
    /// its mean, row-major (what every candidate build quantises), and
    /// their total squared deviation over the frames the file codes. Made
    /// on first use ([`Model::rows`]): a model fitted only for a
    /// refinement step ([`Model::fit`]) never needs them.
    rows: OnceLock<CentredRows>,
    /// Each cluster's PCA, fitted on all the prepared frames (what the
    /// refinement compares trajectories with).
    pcas: Vec<Pca>,
    /// Those PCAs cut to the frames the file codes ([`cut`]): what every
    /// candidate build quantises. The same as `pcas` unless a temporal
    /// segment was fitted with its neighbours' border frames.
    coded: Vec<Pca>,
    /// Whether its builds requantise ([`Requantise`]).
    requantise: bool,
}

/// Each cluster's centred trajectories and its energy (see `Model::rows`).
type CentredRows = (Vec<Vec<f64>>, Vec<f64>);

impl<'p> Model<'p> {
    /// The model of a clustering (`labels[v]` in `0..K`, contiguous): every
    /// cluster's PCA, solved in the global subspace, and its members'
    /// centred trajectories.
    pub fn new(prep: &'p Prepared<'p>, labels: Vec<u32>) -> Model<'p> {
        let model = Model::fit(prep, labels);
        model.rows();
        model
    }

    /// [`Model::new`] without the centred trajectories, which are made
    /// when first asked for: what a refinement step that only reads the
    /// PCAs needs (the centred trajectories of a 30k-vertex segment are
    /// hundreds of MB, written and faulted in anew for every model).
    pub(crate) fn fit(prep: &'p Prepared<'p>, labels: Vec<u32>) -> Model<'p> {
        prep.clock.timed(Stage::ClusterPca, || {
            let k = labels.iter().map(|&l| l as usize + 1).max().unwrap_or(1);
            let dim = 3 * prep.anim.frame_count;
            let mut members: Vec<Vec<u32>> = vec![Vec::new(); k];
            for (v, &l) in labels.iter().enumerate() {
                members[l as usize].push(v as u32);
            }
            let pcas: Vec<Pca> = if k == 1 {
                vec![prep.global.clone()]
            } else {
                members
                    .par_iter()
                    .map(|m| {
                        let r = prep.subspace_rank();
                        let mut coords = Vec::with_capacity(m.len() * r);
                        for &v in m {
                            let v = v as usize;
                            coords.extend_from_slice(&prep.coords[v * r..(v + 1) * r]);
                        }
                        let mean =
                            pca::row_mean(m.iter().map(|&v| prep.trajectory(v as usize)), dim);
                        // The energy the left-out components may carry: this
                        // cluster's share (by vertex count) of `tail_energy`.
                        let tail =
                            prep.tail_energy * m.len() as f64 / prep.anim.vertex_count as f64;
                        Pca::fit_in_subspace(
                            mean,
                            &coords,
                            &prep.frame,
                            CLUSTER_MAX_BASIS,
                            tail,
                            prep.min_basis,
                        )
                    })
                    .collect()
            };
            let window = prep.window.clone();
            let coded: Vec<Pca> = pcas.iter().map(|p| cut(p, window.clone())).collect();
            Model {
                prep,
                labels,
                members,
                rows: OnceLock::new(),
                pcas,
                coded,
                requantise: prep.requantise == Requantise::Everywhere,
            }
        })
    }

    /// This model, its builds requantised (the last search of
    /// [`Requantise::Last`]).
    pub(crate) fn requantised(self) -> Model<'p> {
        Model {
            requantise: true,
            ..self
        }
    }

    /// This model with its centred trajectories made now (a
    /// [`Model::fit`] kept for building files).
    pub(crate) fn with_rows(self) -> Model<'p> {
        self.rows();
        self
    }

    /// Each cluster's centred trajectories and energy, made on first use.
    fn rows(&self) -> &CentredRows {
        self.rows.get_or_init(|| {
            self.prep.clock.timed(Stage::ClusterPca, || {
                self.members
                    .iter()
                    .zip(&self.coded)
                    .map(|(m, p)| centred_rows(self.prep, m, &p.mean))
                    .unzip()
            })
        })
    }

    /// Frames the file codes.
    fn frames(&self) -> usize {
        self.prep.window.len()
    }

    /// The preparation this model was made from.
    pub(crate) fn prepared(&self) -> &'p Prepared<'p> {
        self.prep
    }

    /// Cluster of each input vertex.
    pub fn labels(&self) -> &[u32] {
        &self.labels
    }

    /// Every cluster's PCA.
    pub(crate) fn pcas(&self) -> &[Pca] {
        &self.pcas
    }

    /// Vertices per cluster.
    pub fn cluster_sizes(&self) -> Vec<usize> {
        self.members.iter().map(Vec::len).collect()
    }

    /// Parameters for the given basis sizes and one coefficient step.
    fn params(&self, sizes: &[usize], step: f64) -> Vec<QuantParams> {
        sizes
            .iter()
            .map(|&n| QuantParams {
                basis_size: n,
                coef_step: step,
                basis_factor: 1.0,
                mean_factor: 1.0,
                period: self.prep.period,
            })
            .collect()
    }

    /// Quantises every cluster with `params[c]` and writes the file; `None`
    /// if a cluster cannot be held by the format's 16-bit values.
    fn write(&self, params: &[QuantParams]) -> Option<Vec<u8>> {
        let prep = self.prep;
        let frames = self.frames();
        let basis_slope = match prep.requantise {
            Requantise::Last => Options::LAST_SEARCH_BASIS_SLOPE,
            Requantise::Everywhere => Options::RDOQ_BASIS_SLOPE,
        };
        let rdoq = self
            .requantise
            .then_some((Options::RDOQ_COEF_SLOPE, basis_slope));
        let (mut clusters, exact): (Vec<QuantCluster>, Vec<ExactCoefficients>) = self
            .coded
            .par_iter()
            .zip(&self.rows().0)
            .zip(params)
            .map(|((pca, centred), p)| {
                quantize_centred_exact(pca, centred, frames, p, &prep.weights, rdoq.map(|s| s.1))
            })
            .collect::<Result<Vec<_>, _>>()
            .ok()?
            .into_iter()
            .unzip();
        // The coefficients go to the COEF coder, the rest of each cluster
        // to the BASI and MEAN coders beside it.
        let coefs: Vec<Vec<i32>> = clusters
            .iter_mut()
            .map(|c| std::mem::take(&mut c.coefs))
            .collect();
        let coefficient_count = coefs.iter().map(|c| c.len() as u32).sum();
        let sizes: Vec<usize> = clusters.iter().map(|c| c.n).collect();
        let v = prep.anim.vertex_count;
        let max_basis = sizes.iter().copied().max().unwrap_or(0);
        let k = clusters.len() as u32;
        let mesh = &prep.mesh;
        let traversal = Traversal {
            order: &mesh.class_of_coded,
            alias: &mesh.alias,
            predictions: &mesh.conn.predictions,
            labels: &self.labels,
            cluster_count: k,
        };
        let members = &self.members;
        // The coefficients and the bases are coded by separate coders: one
        // beside the other (the rate search's builds one after the other
        // leave the second thread idle here).
        let ((clus, coef), (basi, mean)) = rayon::join(
            || {
                let of_vertex = vertex_rows(v, members, &coefs, &sizes);
                let laid = traversal.lay(|vert| of_vertex[vert]);
                let predicted = choose_predicted(&laid, max_basis);
                let clus = clusters::chunk(&clusters, traversal);
                let Some((slope, _)) = rdoq else {
                    let coef = coefficients::chunk(&laid, &predicted);
                    return (clus, coef);
                };
                let mut coefs = coefs;
                coefficients::requantize(
                    traversal, members, &sizes, &mut coefs, &exact, &predicted, slope,
                );
                let of_vertex = vertex_rows(v, members, &coefs, &sizes);
                let laid = traversal.lay(|vert| of_vertex[vert]);
                (clus, coefficients::chunk(&laid, &predicted))
            },
            || bases::chunks(&clusters, frames),
        );
        let header = Header {
            vertex_count: prep.input.vertex_count as u32,
            triangle_count: prep.input.triangles.len() as u32,
            frame_count: frames as u32,
            cluster_count: k,
            basis_total: clusters.iter().map(|c| c.n as u32).sum(),
            coefficient_count,
            max_basis: max_basis as u32,
            basis_words: clusters
                .iter()
                .map(|c| c.packed_basis_words(frames) as u32)
                .sum(),
            connectivity: mesh.conn.counts,
            alias_count: mesh.alias_count,
            side_triangle_count: mesh.side_triangle_count,
            named_groups: mesh.named_groups,
            time: prep.input.time.map(|t| TimeBase {
                rate_numerator: t.rate.numerator,
                rate_denominator: t.rate.denominator,
                start: t.start,
            }),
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
            mesh.conn.bytes.clone(),
            mesh.vmap.clone(),
            mesh.tris.clone(),
            mesh.grup.clone(),
            clus,
            basi,
            mean,
            coef,
            Vec::new(),
        ];
        Some(container::write(&header, &chunks))
    }

    /// The file of a candidate, with what went into it.
    pub fn encoded(&self, c: Candidate) -> Encoded {
        let class_of = &self.prep.mesh.weld.class_of;
        let mut e = Encoded {
            bytes: c.bytes,
            basis_sizes: c.sizes,
            cluster_sizes: self.cluster_sizes(),
            labels: class_of.iter().map(|&k| self.labels[k as usize]).collect(),
            mesh: self.prep.mesh.stats,
            coef_step: c.step,
            kg: c.measured.kg,
            edge_error: c.measured.edge,
            segment_frames: vec![self.frames()],
            segments: Vec::new(),
        };
        e.segments = vec![SegmentFigures::of(&e)];
        e
    }

    /// Encodes at `target` with this clustering (a full rate search), or
    /// says that no setting of this clustering meets it. The file returned
    /// was decoded and measured within the target.
    pub fn encode(
        &self,
        target: Target,
        basis_size: Option<usize>,
    ) -> Result<Encoded, EncodeError> {
        let goal = goal(target);
        match ratecontrol::search(self, goal, basis_size, Effort::Full, Hint::default())? {
            Outcome::Met(s) => verified(self.prep, target, self.encoded(s.candidate)),
            Outcome::Missed(closest) => Err(EncodeError::Unreachable(Box::new(Unreachable {
                target,
                closest: closest.map(|c| Reached {
                    kg: c.measured.kg,
                    edge_error: c.measured.edge,
                    clusters: self.cluster_count(),
                    basis_sizes: c.sizes,
                    bytes: c.len,
                }),
                suggestion: None,
                tried: Vec::new(),
            }))),
        }
    }
}

/// The invariant of every file the encoder returns: `e`, decoded by the
/// decoder crate and measured against the input, within `target`. Its
/// measured figures are put in `e`; a file over the target is an error
/// ([`EncodeError::Unverified`]), never returned.
pub(crate) fn verified(
    prep: &Prepared,
    target: Target,
    mut e: Encoded,
) -> Result<Encoded, EncodeError> {
    let order = prep.output_order();
    let report = prep.clock.timed(Stage::Decoding, || {
        prep.errors
            .measure(&e.bytes, order)
            .map_err(EncodeError::Internal)
    })?;
    e.kg = report.kg_percent;
    e.edge_error = report.edge_error;
    if let [s] = &mut e.segments[..] {
        s.kg = e.kg;
    }
    let measured = Measured {
        kg: e.kg,
        edge: e.edge_error,
    };
    let goal = goal(target);
    if goal.met(&measured) {
        Ok(e)
    } else {
        Err(EncodeError::Unverified {
            target,
            measured: goal.error(&measured),
        })
    }
}

/// The rate control's goal for a target.
pub(crate) fn goal(target: Target) -> Goal {
    match target {
        Target::Kg(kg) => Goal::Kg(kg),
        Target::ErrorBound(e) => Goal::Edge(e),
    }
}

impl RateModel for Model<'_> {
    type Error = EncodeError;

    fn cluster_count(&self) -> usize {
        self.members.len()
    }

    fn max_sizes(&self) -> Vec<usize> {
        self.coded.iter().map(|p| p.basis.len()).collect()
    }

    /// Truncation levels, from coarse to fine: level `i` keeps, in every
    /// cluster, the components whose eigenvalue per coded value (the
    /// component's energy over the `V_c + 3F` values it costs) is at least
    /// the `i`-th largest such value. With one cluster, level `i` is basis
    /// size `i + 1`. The same threshold in every cluster spends the error
    /// where it buys the most.
    fn levels(&self) -> Vec<f64> {
        let dim = 3.0 * self.frames() as f64;
        let mut all: Vec<f64> = self
            .coded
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
    /// [`RateModel::levels`]).
    fn sizes_at(&self, threshold: f64) -> Vec<usize> {
        let dim = 3.0 * self.frames() as f64;
        self.coded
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

    /// The KG error (percent) that PCA truncation alone causes with
    /// `sizes[c]` basis vectors in cluster `c` (before quantisation).
    fn truncation_kg(&self, sizes: &[usize]) -> f64 {
        let residual: f64 = self
            .coded
            .iter()
            .zip(&self.rows().1)
            .zip(sizes)
            .map(|((p, &e), &n)| p.residual_energy(n, e))
            .sum();
        let step = self.prep.grid.step as f64;
        100.0 * (residual * step * step).sqrt() / self.prep.errors.kg_denominator()
    }

    /// The coefficient step that gives a quantisation KG error of about `kg`
    /// percent with basis sizes `sizes` (uniform quantisation noise model).
    fn step_for_quantization_kg(&self, sizes: &[usize], kg: f64) -> f64 {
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

    /// KG error per edge error if every coordinate were off by the same
    /// Gaussian noise: `100 sqrt(3VF) e / (||B - E(B)|| sqrt(2 / pi))`, with
    /// `e` the average edge length (real errors are less even: the search
    /// measures the ratio).
    fn kg_per_edge_error(&self) -> f64 {
        let values = (3 * self.prep.anim.vertex_count * self.frames()) as f64;
        let errors = &self.prep.errors;
        let r = 100.0 * values.sqrt() * errors.average_edge()
            / (errors.kg_denominator() * (2.0 / std::f64::consts::PI).sqrt());
        if r.is_finite() && r > 0.0 {
            r
        } else {
            1.0
        }
    }

    fn build(&self, sizes: &[usize], step: f64) -> Option<Vec<u8>> {
        self.prep
            .clock
            .timed(Stage::Coding, || self.write(&self.params(sizes, step)))
    }

    /// Decodes `bytes` with the decoder and measures its errors against the
    /// input.
    fn measure(&self, bytes: &[u8]) -> Result<Measured, EncodeError> {
        let prep = self.prep;
        let order = prep.output_order();
        prep.clock.timed(Stage::Decoding, || {
            let report = prep
                .errors
                .measure(bytes, order)
                .map_err(EncodeError::Internal)?;
            Ok(Measured {
                kg: report.kg_percent,
                edge: report.edge_error,
            })
        })
    }
}

/// `pca` cut to the frames `window` of those it was fitted on: the mean
/// and every basis vector keep those frames' values. A basis vector's
/// eigenvalue becomes the energy along it in those frames (its squared
/// norm there times the energy along it in all), which is what the rate
/// model's truncation estimates need. The least-squares coefficient fit
/// does not need the cut vectors orthonormal.
fn cut(pca: &Pca, window: Range<usize>) -> Pca {
    let dim = pca.mean.len();
    if window.len() * 3 == dim {
        return pca.clone();
    }
    let cols = 3 * window.start..3 * window.end;
    // At most as many vectors as the cut frames have values: the format
    // allows no more (and more would be linearly dependent).
    let basis: Vec<Vec<f64>> = pca
        .basis
        .iter()
        .take(cols.len())
        .map(|b| b[cols.clone()].to_vec())
        .collect();
    let eigenvalues = pca
        .eigenvalues
        .iter()
        .zip(&basis)
        .map(|(l, b)| l * b.iter().map(|x| x * x).sum::<f64>())
        .collect();
    Pca {
        mean: pca.mean[cols].to_vec(),
        basis,
        eigenvalues,
        frame_coords: Vec::new(),
    }
}

/// The frames the file codes ([`Prepared::window`]) of the trajectories of
/// `members`, minus `mean` (the cluster's mean over those frames), row-major,
/// read once from the prepared trajectories; with the total squared value
/// (the cluster's energy, summed row by row in member order).
fn centred_rows(prep: &Prepared, members: &[u32], mean: &[f64]) -> (Vec<f64>, f64) {
    let cols = 3 * prep.window.start..3 * prep.window.end;
    let own = cols.len();
    let mut out = vec![0.0; members.len() * own];
    let row_energies: Vec<[f64; CENTRED_TOGETHER]> = out
        .par_chunks_mut((CENTRED_TOGETHER * own).max(1))
        .zip(members.par_chunks(CENTRED_TOGETHER))
        .map(|(rows, vs)| {
            let mut energies = [0.0; CENTRED_TOGETHER];
            if vs.len() < CENTRED_TOGETHER || own == 0 {
                for ((row, &v), e) in rows.chunks_exact_mut(own.max(1)).zip(vs).zip(&mut energies) {
                    let t = &prep.trajectory(v as usize)[cols.clone()];
                    for ((x, &y), m) in row.iter_mut().zip(t).zip(mean) {
                        *x = y - m;
                        *e += *x * *x;
                    }
                }
                return energies;
            }
            // Four rows side by side: each row's energy is still summed in
            // its own column order (the same bits), but four chains of
            // additions run at once instead of one bound by the latency of
            // a floating-point add.
            let t: [&[f64]; CENTRED_TOGETHER] =
                std::array::from_fn(|r| &prep.trajectory(vs[r] as usize)[cols.clone()]);
            let (r0, rest) = rows.split_at_mut(own);
            let (r1, rest) = rest.split_at_mut(own);
            let (r2, r3) = rest.split_at_mut(own);
            let mut e = energies;
            for (i, m) in mean.iter().enumerate().take(own) {
                let x = [t[0][i] - m, t[1][i] - m, t[2][i] - m, t[3][i] - m];
                r0[i] = x[0];
                r1[i] = x[1];
                r2[i] = x[2];
                r3[i] = x[3];
                for r in 0..CENTRED_TOGETHER {
                    e[r] += x[r] * x[r];
                }
            }
            e
        })
        .collect();
    let total = row_energies
        .iter()
        .zip(members.chunks(CENTRED_TOGETHER))
        .flat_map(|(e, vs)| e.iter().take(vs.len()))
        .sum();
    (out, total)
}

/// Each geometry vertex's coefficients (of `v`), looked up once from its
/// cluster's (`coefs[c]`, `sizes[c]` per member of `members[c]`): the
/// coders read a vertex's and its references' many times.
fn vertex_rows<'c>(
    v: usize,
    members: &[Vec<u32>],
    coefs: &'c [Vec<i32>],
    sizes: &[usize],
) -> Vec<&'c [i32]> {
    let mut of_vertex: Vec<&[i32]> = vec![&[]; v];
    for ((m, c), &n) in members.iter().zip(coefs).zip(sizes) {
        for (&vert, row) in m.iter().zip(c.chunks_exact(n.max(1))) {
            of_vertex[vert as usize] = &row[..n];
        }
    }
    of_vertex
}

/// Rows [`centred_rows`] centres side by side.
const CENTRED_TOGETHER: usize = 4;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ratecontrol::RateModel;
    use crate::{Animation, Options};

    /// A model fitted without its centred trajectories makes them when a
    /// file is first built from it: the same files and truncation errors
    /// as a model made whole.
    #[test]
    fn a_fitted_model_builds_what_a_whole_one_does() {
        let (nx, ny, frames) = (6usize, 5usize, 9usize);
        let v = nx * ny;
        let positions: Vec<f32> = (0..frames * v * 3)
            .map(|i| {
                let (f, c) = (i / (3 * v), i % (3 * v));
                (c as f32 * 0.37).sin() + 0.2 * ((f * (c % 7 + 1)) as f32 * 0.3).cos()
            })
            .collect();
        let anim = Animation {
            vertex_count: v,
            frame_count: frames,
            positions,
            triangles: crate::test_util::grid_triangles(nx, ny, 0),
            ..Default::default()
        };
        let prep = Prepared::new(&anim, &Options::default()).expect("prepares");
        let count = prep.trajectories.len() / (3 * frames);
        let labels: Vec<u32> = (0..count as u32).map(|i| u32::from(i % 3 == 0)).collect();
        let whole = Model::new(&prep, labels.clone());
        let fitted = Model::fit(&prep, labels);
        assert!(fitted.rows.get().is_none());
        let sizes = whole.max_sizes();
        assert_eq!(
            whole.truncation_kg(&sizes).to_bits(),
            fitted.truncation_kg(&sizes).to_bits()
        );
        for step in [0.5, 2.0, 8.0] {
            assert_eq!(whole.build(&sizes, step), fitted.build(&sizes, step));
        }
        assert!(fitted.rows.get().is_some());
    }

    /// Four rows centred side by side give each row, and the energy, the
    /// bits of one row at a time (member counts that do and do not fill
    /// the last group of four).
    #[test]
    fn centred_rows_are_one_row_at_a_time() {
        let (nx, ny, frames) = (5usize, 3usize, 7usize);
        let v = nx * ny;
        let positions: Vec<f32> = (0..frames * v * 3)
            .map(|i| ((i * 37 % 101) as f32 * 0.173).sin() + (i % 3) as f32)
            .collect();
        let anim = Animation {
            vertex_count: v,
            frame_count: frames,
            positions,
            triangles: crate::test_util::grid_triangles(nx, ny, 0),
            ..Default::default()
        };
        let prep = Prepared::new(&anim, &Options::default()).expect("prepares");
        let dim = 3 * frames;
        let mean: Vec<f64> = (0..dim).map(|j| j as f64 * 1.5e3 + 0.25).collect();
        let count = prep.trajectories.len() / dim;
        for members in [
            (0..count as u32).collect::<Vec<_>>(),
            (0..count as u32).rev().take(9).collect(),
            vec![2, 0, 1],
            vec![],
        ] {
            let (rows, energy) = centred_rows(&prep, &members, &mean);
            let mut expected = Vec::new();
            let mut energies = Vec::new();
            for &m in &members {
                let mut e = 0.0;
                for (y, mu) in prep.trajectory(m as usize).iter().zip(&mean) {
                    let x = y - mu;
                    expected.push(x);
                    e += x * x;
                }
                energies.push(e);
            }
            let total: f64 = energies.iter().sum();
            assert_eq!(rows.len(), expected.len());
            assert!(rows
                .iter()
                .zip(&expected)
                .all(|(a, b)| a.to_bits() == b.to_bits()));
            assert_eq!(energy.to_bits(), total.to_bits(), "{members:?}");
        }
    }
}
