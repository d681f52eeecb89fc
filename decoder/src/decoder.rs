//! Setup (one pass over every chunk into the caller's working memory) and
//! per-frame decoding.

use crate::basis::{code_series, Series, SeriesModels, TemporalPredictor};
use crate::connectivity::{self, ConnectivitySink, Prediction};
use crate::container::{
    Info, Layout, CLUSTER_WORDS, TAG_BASI, TAG_CLUS, TAG_COEF, TAG_MEAN, TAG_PERM,
};
use crate::entropy::{code_uniform, BitCoder, BitModel, RangeDecoder, UIntModel};
use crate::geometry::{code_coefficients, reconstruct, CoefficientModels, References};
use crate::{permutation, Error};

/// Chunk indices in the file, in [`crate::container::CHUNK_TAGS`] order.
const CONN: usize = 0;
const PERM: usize = 1;
const CLUS: usize = 2;
const BASI: usize = 3;
const MEAN: usize = 4;
const COEF: usize = 5;

/// Most bits of the reconstruction shift.
pub const MAX_SHIFT: u32 = 40;

/// A decoder set up over a file and the caller's working memory: gives the
/// triangles and decodes any frame on its own.
pub struct Decoder<'a> {
    info: Info,
    file: &'a [u8],
    work: &'a mut [i32],
    layout: Layout,
}

/// The cluster-table models shared by the cluster records and the labels.
struct ClusterModels {
    basis_size: UIntModel,
    shift: UIntModel,
    same_label: BitModel,
}

impl<'a> Decoder<'a> {
    /// Checks the header and every chunk's CRC, then decodes the
    /// permutation, cluster table, bases, means and coefficients into
    /// `work`, which must hold at least `Info::work_words()` words.
    pub fn new(file: &'a [u8], work: &'a mut [i32]) -> Result<Decoder<'a>, Error> {
        let info = Info::parse(file)?;
        let layout = info.layout().ok_or(Error::InvalidHeader)?;
        if work.len() < layout.total {
            return Err(Error::WorkTooSmall {
                needed: layout.total,
                given: work.len(),
            });
        }
        info.check_chunks(file)?;
        let mut d = Decoder {
            info,
            file,
            work,
            layout,
        };
        d.setup()?;
        Ok(d)
    }

    /// The header's information.
    pub fn info(&self) -> &Info {
        &self.info
    }

    /// The reconstruction shift `S_c` of cluster `cluster` (0 if out of range).
    pub fn cluster_shift(&self, cluster: u32) -> u32 {
        self.cluster_record(cluster).map_or(0, |r| r[1] as u32)
    }

    /// The mean trajectory of cluster `cluster` in grid units: `3F` values,
    /// row `3 f + axis` (empty if out of range).
    pub fn cluster_mean(&self, cluster: u32) -> &[i32] {
        let rows = 3 * self.info.frame_count as usize;
        match self.cluster_record(cluster) {
            Some(r) => &self.work[self.layout.means.start + r[2] as usize..][..rows],
            None => &[],
        }
    }

    /// The fixed-point basis of cluster `cluster`: `3F` rows of `N_c` values,
    /// row-major (`basis[(3 f + axis) * N_c + k]`; empty if out of range).
    /// Position = mean + (sum_k coef[k] * basis[row][k] + 2^(S-1)) >> S.
    pub fn cluster_basis(&self, cluster: u32) -> &[i32] {
        let rows = 3 * self.info.frame_count as usize;
        match self.cluster_record(cluster) {
            Some(r) => {
                &self.work[self.layout.basis.start + r[3] as usize..][..rows * r[0] as usize]
            }
            None => &[],
        }
    }

    /// The coefficients of vertex `vertex` (output order): its cluster's
    /// basis size of them (empty if out of range).
    pub fn vertex_coefficients(&self, vertex: u32) -> &[i32] {
        if vertex >= self.info.vertex_count {
            return &[];
        }
        let n = self.cluster_basis_size(self.vertex_cluster(vertex)) as usize;
        let at = self.work[self.layout.offset.start + vertex as usize] as usize;
        &self.work[self.layout.coef.start + at..][..n]
    }

    fn cluster_record(&self, cluster: u32) -> Option<&[i32]> {
        if cluster >= self.info.cluster_count {
            return None;
        }
        Some(
            &self.work[self.layout.clusters.start + cluster as usize * CLUSTER_WORDS..]
                [..CLUSTER_WORDS],
        )
    }

    /// The cluster of vertex `vertex` (in output order; 0 if out of range).
    pub fn vertex_cluster(&self, vertex: u32) -> u32 {
        if vertex >= self.info.vertex_count {
            return 0;
        }
        self.work[self.layout.label.start + vertex as usize] as u32
    }

    /// Number of basis vectors of cluster `cluster` (0 if out of range).
    pub fn cluster_basis_size(&self, cluster: u32) -> u32 {
        if cluster >= self.info.cluster_count {
            return 0;
        }
        self.work[self.layout.clusters.start + cluster as usize * CLUSTER_WORDS] as u32
    }

    fn setup(&mut self) -> Result<(), Error> {
        let info = self.info;
        let l = self.layout.clone();
        let v = info.vertex_count as usize;
        let frames = info.frame_count as usize;
        let rows = 3 * frames;

        // Permutation: traversal id -> input index.
        {
            let (head, tail) = self.work.split_at_mut(l.scratch.start);
            let perm = &mut head[l.perm.clone()];
            let fenwick = &mut tail[..l.scratch.len()];
            if info.keeps_order() {
                permutation::decode(info.chunk(self.file, PERM)?, perm, fenwick)?;
            } else {
                if !info.chunk(self.file, PERM)?.is_empty() {
                    return Err(Error::Corrupt { chunk: TAG_PERM });
                }
                for (i, p) in perm.iter_mut().enumerate() {
                    *p = i as i32;
                }
            }
        }

        // Cluster records.
        let mut clus = RangeDecoder::new(info.chunk(self.file, CLUS)?);
        let mut cmodels = ClusterModels {
            basis_size: UIntModel::new(),
            shift: UIntModel::new(),
            same_label: BitModel::new(),
        };
        let k = info.cluster_count as usize;
        let mut basis_at = 0usize;
        let mut max_basis = 0u32;
        for c in 0..k {
            let n = cmodels.basis_size.code(&mut clus, 0);
            let shift = cmodels.shift.code(&mut clus, 0);
            if n > info.max_basis || shift > MAX_SHIFT {
                return Err(Error::Corrupt { chunk: TAG_CLUS });
            }
            max_basis = max_basis.max(n);
            let rec = &mut self.work[l.clusters.start + c * CLUSTER_WORDS..][..CLUSTER_WORDS];
            rec[0] = n as i32;
            rec[1] = shift as i32;
            rec[2] = (c * rows) as i32;
            rec[3] = basis_at as i32;
            rec[4] = 0;
            // Checked at every cluster: the sum may not overflow (32-bit
            // targets) nor pass the header's basis_total.
            basis_at += rows * n as usize;
            if basis_at > l.basis.len() {
                return Err(Error::Corrupt { chunk: TAG_CLUS });
            }
        }
        if basis_at != l.basis.len() || max_basis != info.max_basis {
            return Err(Error::Corrupt { chunk: TAG_CLUS });
        }

        // Bases and means, cluster by cluster.
        {
            let (head, tail) = self.work.split_at_mut(l.scratch.start);
            let history = &mut tail[..frames];
            let mut basi = RangeDecoder::new(info.chunk(self.file, BASI)?);
            let mut mean = RangeDecoder::new(info.chunk(self.file, MEAN)?);
            let mut bmodels = SeriesModels::default();
            let mut mmodels = SeriesModels::default();
            for c in 0..k {
                let rec = &head[l.clusters.start + c * CLUSTER_WORDS..][..CLUSTER_WORDS];
                let (n, mean_at, basis_at) = (rec[0] as usize, rec[2] as usize, rec[3] as usize);
                let means = &mut head[l.means.start + mean_at..][..rows];
                let series = Series {
                    values: means,
                    stride: 1,
                    frames,
                };
                if !code_series(
                    &mut mean,
                    &mut mmodels,
                    0,
                    (0, TemporalPredictor::Zero),
                    series,
                    history,
                ) {
                    return Err(Error::Corrupt { chunk: TAG_MEAN });
                }
                let basis = &mut head[l.basis.start + basis_at..][..rows * n];
                for comp in 0..n {
                    let column = &mut basis[comp..];
                    let series = Series {
                        values: column,
                        stride: n,
                        frames,
                    };
                    if !code_series(
                        &mut basi,
                        &mut bmodels,
                        comp,
                        (0, TemporalPredictor::Zero),
                        series,
                        history,
                    ) {
                        return Err(Error::Corrupt { chunk: TAG_BASI });
                    }
                }
            }
            if !basi.finish() {
                return Err(Error::Corrupt { chunk: TAG_BASI });
            }
            if !mean.finish() {
                return Err(Error::Corrupt { chunk: TAG_MEAN });
            }
        }

        // Labels and coefficients along the connectivity traversal.
        let conn_chunk = info.chunk(self.file, CONN)?;
        let (head, scratch) = self.work.split_at_mut(l.scratch.start);
        let mut sink = SetupSink {
            head,
            layout: &l,
            clus,
            cmodels,
            coef: RangeDecoder::new(info.chunk(self.file, COEF)?),
            models: CoefficientModels::default(),
            cluster_count: k as u32,
            next_id: 0,
            next_offset: 0,
            predicted: [0u64; FLAG_WORDS],
        };
        for comp in 0..info.max_basis as usize {
            let bit = sink.coef.bit(&mut sink.models.predicted, 0);
            sink.predicted[comp / 64] |= u64::from(bit) << (comp % 64);
        }
        connectivity::decode(conn_chunk, &info.connectivity, scratch, &mut sink)?;
        if sink.next_id as usize != v || sink.next_offset != l.coef.len() {
            return Err(Error::Corrupt { chunk: TAG_COEF });
        }
        if !sink.clus.finish() {
            return Err(Error::Corrupt { chunk: TAG_CLUS });
        }
        if !sink.coef.finish() {
            return Err(Error::Corrupt { chunk: TAG_COEF });
        }
        Ok(())
    }

    /// Writes the triangles, as input vertex indices (or traversal order if
    /// the file was reordered), into `out`, which needs
    /// `Info::triangle_count` entries.
    pub fn triangles(&mut self, out: &mut [[u32; 3]]) -> Result<(), Error> {
        let needed = self.info.triangle_count as usize;
        if out.len() < needed {
            return Err(Error::OutputTooSmall {
                needed,
                given: out.len(),
            });
        }
        let l = &self.layout;
        let (head, scratch) = self.work.split_at_mut(l.scratch.start);
        let mut sink = TriangleSink {
            perm: &head[l.perm.clone()],
            out,
            next: 0,
            vertices: 0,
        };
        connectivity::decode(
            self.info.chunk(self.file, CONN)?,
            &self.info.connectivity,
            scratch,
            &mut sink,
        )?;
        if sink.next != needed {
            return Err(Error::Corrupt {
                chunk: crate::container::TAG_CONN,
            });
        }
        Ok(())
    }

    /// Decodes frame `frame` as integer grid positions into `out`
    /// (`Info::vertex_count` entries), using the first `components` basis
    /// vectors of each cluster (all of them if larger: fewer give a coarser
    /// level of detail).
    pub fn decode_frame_lod(
        &self,
        frame: u32,
        components: u32,
        out: &mut [[i32; 3]],
    ) -> Result<(), Error> {
        let v = self.check_frame(frame, out.len())?;
        self.reconstruct_range(frame as usize, components as usize, 0, &mut out[..v]);
        Ok(())
    }

    /// Decodes frame `frame` as integer grid positions into `out`.
    pub fn decode_frame(&self, frame: u32, out: &mut [[i32; 3]]) -> Result<(), Error> {
        self.decode_frame_lod(frame, u32::MAX, out)
    }

    /// Decodes frame `frame` as positions: `origin + step * grid`, in `f32`.
    pub fn decode_frame_f32(&self, frame: u32, out: &mut [[f32; 3]]) -> Result<(), Error> {
        self.decode_frame_f32_lod(frame, u32::MAX, out)
    }

    /// [`Decoder::decode_frame_f32`] with a level of detail, as in
    /// [`Decoder::decode_frame_lod`].
    pub fn decode_frame_f32_lod(
        &self,
        frame: u32,
        components: u32,
        out: &mut [[f32; 3]],
    ) -> Result<(), Error> {
        let v = self.check_frame(frame, out.len())?;
        // Through a small stack buffer of grid positions, block by block.
        const BLOCK: usize = 256;
        let mut grid = [[0i32; 3]; BLOCK];
        let mut start = 0;
        while start < v {
            let end = (start + BLOCK).min(v);
            let block = &mut grid[..end - start];
            self.reconstruct_range(frame as usize, components as usize, start, block);
            for (o, g) in out[start..end].iter_mut().zip(block.iter()) {
                *o = grid_to_f32(&self.info, *g);
            }
            start = end;
        }
        Ok(())
    }

    /// Checks a frame request; returns the vertex count.
    fn check_frame(&self, frame: u32, out_len: usize) -> Result<usize, Error> {
        let info = &self.info;
        if frame >= info.frame_count {
            return Err(Error::FrameOutOfRange {
                frame,
                frame_count: info.frame_count,
            });
        }
        let v = info.vertex_count as usize;
        if out_len < v {
            return Err(Error::OutputTooSmall {
                needed: v,
                given: out_len,
            });
        }
        Ok(v)
    }

    /// Grid positions of vertices `first..first + out.len()` in frame `f`
    /// with at most `components` basis vectors per cluster.
    fn reconstruct_range(&self, f: usize, components: usize, first: usize, out: &mut [[i32; 3]]) {
        let l = &self.layout;
        let w = &*self.work;
        let rows = 3 * self.info.frame_count as usize;
        for (j, p) in out.iter_mut().enumerate() {
            let i = first + j;
            let c = w[l.label.start + i] as usize;
            let rec = &w[l.clusters.start + c * CLUSTER_WORDS..][..CLUSTER_WORDS];
            let n = rec[0] as usize;
            let used = n.min(components);
            let means = &w[l.means.start + rec[2] as usize..][..rows];
            let basis = &w[l.basis.start + rec[3] as usize..][..rows * n];
            let cv = &w[l.coef.start + w[l.offset.start + i] as usize..][..used];
            for (axis, out) in p.iter_mut().enumerate() {
                let row = 3 * f + axis;
                *out = reconstruct(
                    means[row],
                    cv,
                    &basis[row * n..row * n + used],
                    rec[1] as u32,
                );
            }
        }
    }
}

/// The position of a grid point, exactly as every decoder computes it.
pub fn grid_to_f32(info: &Info, g: [i32; 3]) -> [f32; 3] {
    let s = info.grid_step;
    [
        info.grid_origin[0] + s * g[0] as f32,
        info.grid_origin[1] + s * g[1] as f32,
        info.grid_origin[2] + s * g[2] as f32,
    ]
}

/// Words of the per-component "predicted" flags (shared by all clusters).
const FLAG_WORDS: usize = (crate::container::limits::MAX_BASIS as usize + 63) / 64;

/// Decodes each vertex's cluster label and coefficients as the connectivity
/// traversal reaches it.
struct SetupSink<'f, 'w> {
    head: &'w mut [i32],
    layout: &'w Layout,
    clus: RangeDecoder<'f>,
    cmodels: ClusterModels,
    coef: RangeDecoder<'f>,
    models: CoefficientModels,
    cluster_count: u32,
    next_id: u32,
    next_offset: usize,
    predicted: [u64; FLAG_WORDS],
}

/// Codes the cluster label of a vertex: "same as the reference vertex's"
/// with an adaptive bit, else uniformly among the other clusters.
pub fn code_label<C: BitCoder>(
    c: &mut C,
    same: &mut BitModel,
    label: u32,
    reference: Option<u32>,
    clusters: u32,
) -> u32 {
    if clusters <= 1 {
        return 0;
    }
    match reference {
        Some(r) => {
            if c.bit(same, (label != r) as u32) == 0 {
                return r;
            }
            let other = if label > r { label - 1 } else { label };
            let x = code_uniform(c, other, clusters - 1);
            if x >= r {
                x + 1
            } else {
                x
            }
        }
        None => code_uniform(c, label, clusters),
    }
}

/// The vertex whose label predicts a new vertex's label.
pub fn label_reference(p: Prediction) -> Option<u32> {
    match p {
        Prediction::None => None,
        Prediction::Delta(a) | Prediction::Average(a, _) => Some(a),
        Prediction::Parallelogram { left, .. } => Some(left),
    }
}

impl<'f, 'w> ConnectivitySink for SetupSink<'f, 'w> {
    fn vertex(&mut self, prediction: Prediction) -> Result<(), Error> {
        let l = self.layout;
        let id = self.next_id;
        let v = l.perm.len() as u32;
        if id >= v {
            return Err(Error::Corrupt { chunk: TAG_COEF });
        }
        let check = |x: u32| {
            if x < id {
                Ok(())
            } else {
                Err(Error::Corrupt {
                    chunk: crate::container::TAG_CONN,
                })
            }
        };
        match prediction {
            Prediction::None => {}
            Prediction::Delta(a) => check(a)?,
            Prediction::Average(a, b) => {
                check(a)?;
                check(b)?
            }
            Prediction::Parallelogram {
                left,
                right,
                opposite,
            } => {
                check(left)?;
                check(right)?;
                check(opposite)?
            }
        }
        let head = &mut *self.head;
        let row_of = |head: &[i32], id: u32| head[l.perm.start + id as usize] as usize;
        let row = row_of(head, id);
        let reference =
            label_reference(prediction).map(|r| head[l.label.start + row_of(head, r)] as u32);
        let label = code_label(
            &mut self.clus,
            &mut self.cmodels.same_label,
            0,
            reference,
            self.cluster_count,
        );
        if label >= self.cluster_count {
            return Err(Error::Corrupt { chunk: TAG_CLUS });
        }
        head[l.label.start + row] = label as i32;
        let rec_at = l.clusters.start + label as usize * CLUSTER_WORDS;
        let n = head[rec_at] as usize;
        let last = head[rec_at + 4];
        let refs = References::resolve(
            prediction,
            label,
            |x| head[l.label.start + row_of(head, x)] as u32,
            if last > 0 {
                Some(last as u32 - 1)
            } else {
                None
            },
        );
        let at = self.next_offset;
        if at + n > l.coef.len() {
            return Err(Error::Corrupt { chunk: TAG_COEF });
        }
        head[l.offset.start + row] = at as i32;
        let (before, current) = head.split_at_mut(l.coef.start + at);
        let before = &*before;
        let predicted = &self.predicted;
        let ok = code_coefficients(
            &mut self.coef,
            &mut self.models,
            refs,
            |k| predicted[k / 64] >> (k % 64) & 1 != 0,
            |x, k| {
                let r = before[l.perm.start + x as usize] as usize;
                before[l.coef.start + before[l.offset.start + r] as usize + k]
            },
            &mut current[..n],
        );
        if !ok {
            return Err(Error::Corrupt { chunk: TAG_COEF });
        }
        head[rec_at + 4] = id as i32 + 1;
        self.next_offset = at + n;
        self.next_id = id + 1;
        Ok(())
    }

    fn triangle(&mut self, _corners: [u32; 3]) -> Result<(), Error> {
        Ok(())
    }
}

/// Writes triangles in input vertex indices.
struct TriangleSink<'a> {
    perm: &'a [i32],
    out: &'a mut [[u32; 3]],
    next: usize,
    vertices: u32,
}

impl<'a> ConnectivitySink for TriangleSink<'a> {
    fn vertex(&mut self, _prediction: Prediction) -> Result<(), Error> {
        self.vertices += 1;
        Ok(())
    }

    fn triangle(&mut self, corners: [u32; 3]) -> Result<(), Error> {
        let corrupt = Error::Corrupt {
            chunk: crate::container::TAG_CONN,
        };
        let slot = self.out.get_mut(self.next).ok_or(corrupt)?;
        for (s, &c) in slot.iter_mut().zip(&corners) {
            *s = *self.perm.get(c as usize).ok_or(corrupt)? as u32;
        }
        self.next += 1;
        Ok(())
    }
}
