//! Setup (one pass over every chunk into the caller's working memory) and
//! per-frame decoding.
//!
//! Working memory (see [`Info::work_words`]) holds, after setup: the cluster
//! records, each basis component's bit-packed column (its values divided by
//! its step, in as many bits as its largest value needs), the means, the
//! coefficients as 16-bit pairs grouped by cluster, and per vertex its slot
//! and per slot its output index. Nothing of size O(T) is kept: the
//! connectivity decoder needs only the border and the loop stack, whose
//! sizes the header declares.

use crate::basis::{
    code_series, pack, packed_words, unpack, value_width, Series, SeriesModels, TemporalPredictor,
    MAX_BASIS_VALUE,
};
use crate::connectivity::{self, ConnectivitySink, Prediction};
use crate::container::{
    Info, Layout, CLUSTER_WORDS, COMPONENT_WORDS, LANES, TAG_BASI, TAG_CLUS, TAG_COEF, TAG_CONN,
    TAG_MEAN, TAG_PERM,
};
use crate::entropy::{code_uniform, BitCoder, BitModel, RangeDecoder, UIntModel};
use crate::geometry::{code_coefficients, CoefficientModels, References};
use crate::kernel::{self, pair, Block, Rows, MAX_PAIRS};
use crate::{permutation, Error};

/// Chunk indices in the file, in [`crate::container::CHUNK_TAGS`] order.
const CONN: usize = 0;
const PERM: usize = 1;
const CLUS: usize = 2;
const BASI: usize = 3;
const MEAN: usize = 4;
const COEF: usize = 5;

/// Most bits of the reconstruction shift.
pub const MAX_SHIFT: u32 = 30;

/// Words of a cluster record (`CLUSTER_WORDS` of them).
mod record {
    /// Basis size `N_c`.
    pub const BASIS: usize = 0;
    /// Reconstruction shift `S_c`.
    pub const SHIFT: usize = 1;
    /// First word of its means in the means region.
    pub const MEANS: usize = 2;
    /// Its first component in the component table.
    pub const COMPONENTS: usize = 3;
    /// During setup: vertices seen so far, then last decoded id + 1.
    pub const CURSOR: usize = 4;
    /// Vertices in the cluster.
    pub const VERTICES: usize = 5;
    /// Its first slot.
    pub const FIRST_SLOT: usize = 6;
    /// First word of its coefficient pairs.
    pub const COEFS: usize = 7;
    /// Slots, the vertex count rounded up to `LANES`.
    pub const SLOTS: usize = 8;
    /// Bits of one packed basis row (the sum of its components' widths).
    pub const ROW_BITS: usize = 9;
    /// First word of its packed basis rows.
    pub const BASIS_AT: usize = 10;
}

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

    fn record(&self, cluster: u32) -> Option<&[i32]> {
        if cluster >= self.info.cluster_count {
            return None;
        }
        Some(
            &self.work[self.layout.clusters.start + cluster as usize * CLUSTER_WORDS..]
                [..CLUSTER_WORDS],
        )
    }

    /// Number of basis vectors of cluster `cluster` (0 if out of range).
    pub fn cluster_basis_size(&self, cluster: u32) -> u32 {
        self.record(cluster).map_or(0, |r| r[record::BASIS] as u32)
    }

    /// The reconstruction shift `S_c` of cluster `cluster` (0 if out of range).
    pub fn cluster_shift(&self, cluster: u32) -> u32 {
        self.record(cluster).map_or(0, |r| r[record::SHIFT] as u32)
    }

    /// Number of vertices in cluster `cluster` (0 if out of range).
    pub fn cluster_vertex_count(&self, cluster: u32) -> u32 {
        self.record(cluster)
            .map_or(0, |r| r[record::VERTICES] as u32)
    }

    /// The mean trajectory of cluster `cluster` in grid units: `3F` values,
    /// row `3 f + axis` (empty if out of range).
    pub fn cluster_mean(&self, cluster: u32) -> &[i32] {
        let rows = 3 * self.info.frame_count as usize;
        match self.record(cluster) {
            Some(r) => &self.work[self.layout.means.start + r[record::MEANS] as usize..][..rows],
            None => &[],
        }
    }

    /// The fixed-point basis value `B_c[row][k]` of cluster `cluster`
    /// (`row = 3 f + axis`; 0 if out of range). Position = mean +
    /// (sum_k coef[k] * B[row][k] + 2^(S-1)) >> S.
    pub fn basis_value(&self, cluster: u32, row: u32, k: u32) -> i32 {
        let rows = 3 * self.info.frame_count;
        match self.record(cluster) {
            Some(r) if k < r[record::BASIS] as u32 && row < rows => {
                self.component_value(r, k as usize, row as usize)
            }
            _ => 0,
        }
    }

    /// Calls `f(output_index, cluster, coefficients)` for every vertex, cluster
    /// by cluster; `coefficients` has the cluster's basis size of values.
    pub fn for_each_vertex(&self, mut f: impl FnMut(u32, u32, &[i32])) {
        let mut values = [0i32; crate::container::limits::MAX_BASIS as usize];
        for c in 0..self.info.cluster_count {
            let r = match self.record(c) {
                Some(r) => r,
                None => return,
            };
            let n = r[record::BASIS] as usize;
            let first = r[record::FIRST_SLOT] as usize;
            let pm = r[record::SLOTS] as usize;
            let coef = &self.work[self.layout.coef.start + r[record::COEFS] as usize..];
            for j in 0..r[record::VERTICES] as usize {
                for (k, v) in values[..n].iter_mut().enumerate() {
                    *v = half(coef[(k / 2) * pm + j], k);
                }
                let out = self.work[self.layout.output.start + first + j] as u32;
                f(out, c, &values[..n]);
            }
        }
    }

    /// Basis value `B[row][k]` of the cluster with record `rec`: the packed
    /// value times the component's step.
    #[inline(always)]
    fn component_value(&self, rec: &[i32], k: usize, row: usize) -> i32 {
        let entry = &self.work[self.layout.components.start
            + (rec[record::COMPONENTS] as usize + k) * COMPONENT_WORDS..][..COMPONENT_WORDS];
        let (at, width, step) = (
            entry[0] as usize,
            (entry[1] >> 16) as u32,
            entry[1] & 0xffff,
        );
        let bits = row * rec[record::ROW_BITS] as usize + at;
        unpack(
            &self.work[self.layout.basis.start + rec[record::BASIS_AT] as usize..],
            bits,
            width,
        ) * step
    }

    fn setup(&mut self) -> Result<(), Error> {
        let info = self.info;
        let l = self.layout.clone();
        let v = info.vertex_count as usize;
        let frames = info.frame_count as usize;
        let rows = 3 * frames;
        let k = info.cluster_count as usize;

        // Permutation (traversal id -> input index) into the first V words
        // of the coefficient region, which holds the temporaries.
        {
            let temp = &mut self.work[l.coef.clone()];
            let (perm, rest) = temp.split_at_mut(v);
            if info.keeps_order() {
                permutation::decode(info.chunk(self.file, PERM)?, perm, &mut rest[..v + 1])?;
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
        let mut components = 0usize;
        let mut max_basis = 0u32;
        for c in 0..k {
            let n = cmodels.basis_size.code(&mut clus, 0);
            let shift = cmodels.shift.code(&mut clus, 0);
            if n > info.max_basis || shift > MAX_SHIFT {
                return Err(Error::Corrupt { chunk: TAG_CLUS });
            }
            max_basis = max_basis.max(n);
            let rec = &mut self.work[l.clusters.start + c * CLUSTER_WORDS..][..CLUSTER_WORDS];
            rec.fill(0);
            rec[record::BASIS] = n as i32;
            rec[record::SHIFT] = shift as i32;
            rec[record::MEANS] = (c * rows) as i32;
            rec[record::COMPONENTS] = components as i32;
            // Checked at every cluster: the sum may not pass basis_total.
            components += n as usize;
            if components * COMPONENT_WORDS > l.components.len() {
                return Err(Error::Corrupt { chunk: TAG_CLUS });
            }
        }
        if components * COMPONENT_WORDS != l.components.len() || max_basis != info.max_basis {
            return Err(Error::Corrupt { chunk: TAG_CLUS });
        }

        // Means; bases bit-packed row by row, so that a frame's row of a
        // cluster is a few adjacent words. The row layout needs every
        // component's width first: a first pass over BASI finds them, a
        // second packs the values.
        {
            let (head, temp) = self.work.split_at_mut(l.coef.start);
            let (history, column) = temp[v..].split_at_mut(frames);
            let column = &mut column[..rows];
            let mut mean = RangeDecoder::new(info.chunk(self.file, MEAN)?);
            let mut mmodels = SeriesModels::default();
            for c in 0..k {
                let mean_at = head[l.clusters.start + c * CLUSTER_WORDS + record::MEANS] as usize;
                let series = Series {
                    values: &mut head[l.means.start + mean_at..][..rows],
                    stride: 1,
                    frames,
                };
                let zero = (0, TemporalPredictor::Zero);
                if code_series(&mut mean, &mut mmodels, 0, zero, series, history).is_none() {
                    return Err(Error::Corrupt { chunk: TAG_MEAN });
                }
            }
            if !mean.finish() {
                return Err(Error::Corrupt { chunk: TAG_MEAN });
            }
            for pass in 0..2 {
                let mut basi = RangeDecoder::new(info.chunk(self.file, BASI)?);
                let mut bmodels = SeriesModels::default();
                let mut packed = 0usize;
                for c in 0..k {
                    let rec_at = l.clusters.start + c * CLUSTER_WORDS;
                    let (n, first) = (
                        head[rec_at + record::BASIS] as usize,
                        head[rec_at + record::COMPONENTS] as usize,
                    );
                    let row_bits = head[rec_at + record::ROW_BITS] as usize;
                    let words = head[rec_at + record::BASIS_AT] as usize;
                    let mut prefix = 0usize;
                    for comp in 0..n {
                        let series = Series {
                            values: column,
                            stride: 1,
                            frames,
                        };
                        let zero = (0, TemporalPredictor::Zero);
                        let step =
                            code_series(&mut basi, &mut bmodels, comp, zero, series, history)
                                .ok_or(Error::Corrupt { chunk: TAG_BASI })?;
                        // Steps are 16-bit too: compared as u32, so that one
                        // of 2^31 or more is not a negative i32.
                        if step > MAX_BASIS_VALUE as u32
                            || column.iter().any(|b| b.abs() > MAX_BASIS_VALUE)
                        {
                            return Err(Error::Corrupt { chunk: TAG_BASI });
                        }
                        let step = step as i32;
                        let entry = l.components.start + (first + comp) * COMPONENT_WORDS;
                        if pass == 0 {
                            let width = value_width(column.iter().map(|&b| b / step));
                            head[entry] = prefix as i32;
                            head[entry + 1] = (width << 16) as i32 | step;
                            prefix += width as usize;
                        } else {
                            let width = (head[entry + 1] >> 16) as u32;
                            let at = head[entry] as usize;
                            let cluster =
                                &mut head[l.basis.start + words..][..packed_words(rows, row_bits)];
                            for (r, &b) in column.iter().enumerate() {
                                pack(cluster, r * row_bits + at, width, b / step);
                            }
                        }
                    }
                    if pass == 0 {
                        // The cluster's rows: its words follow the previous
                        // cluster's, zeroed for packing.
                        let words = packed_words(rows, prefix);
                        if packed + words > l.basis.len() {
                            return Err(Error::Corrupt { chunk: TAG_BASI });
                        }
                        head[l.basis.start + packed..][..words].fill(0);
                        head[rec_at + record::ROW_BITS] = prefix as i32;
                        head[rec_at + record::BASIS_AT] = packed as i32;
                        packed += words;
                    }
                }
                if (pass == 0 && packed != l.basis.len()) || !basi.finish() {
                    return Err(Error::Corrupt { chunk: TAG_BASI });
                }
            }
        }

        // First traversal: the labels (kept in the slot array for now) and
        // each cluster's vertex count.
        let conn = info.chunk(self.file, CONN)?;
        {
            let (head, rest) = self.work.split_at_mut(l.border.start);
            let border = &mut rest[..l.border.len()];
            let mut sink = LabelSink {
                head,
                layout: &l,
                clus: &mut clus,
                same: &mut cmodels.same_label,
                cluster_count: k as u32,
                next_id: 0,
            };
            connectivity::decode(conn, &info.connectivity, border, &mut sink)?;
            if sink.next_id as usize != v {
                return Err(Error::Corrupt { chunk: TAG_CONN });
            }
        }
        if !clus.finish() {
            return Err(Error::Corrupt { chunk: TAG_CLUS });
        }

        // Slots and coefficient storage per cluster, then each vertex's slot
        // and each slot's output index.
        // The sums are 64-bit: N_c x vertices can pass 2^32 on a 32-bit
        // target before the check.
        let mut slot = 0u64;
        let mut coef_words = 0u64;
        let mut coefficients = 0u64;
        let lanes = LANES as u64;
        for c in 0..k {
            let rec = &mut self.work[l.clusters.start + c * CLUSTER_WORDS..][..CLUSTER_WORDS];
            let (n, m) = (rec[record::BASIS] as u64, rec[record::CURSOR] as u64);
            let slots = (m + lanes - 1) / lanes * lanes;
            rec[record::VERTICES] = m as i32;
            rec[record::FIRST_SLOT] = slot as i32;
            rec[record::COEFS] = coef_words as i32;
            rec[record::SLOTS] = slots as i32;
            rec[record::CURSOR] = 0;
            slot += slots;
            coef_words += (n + 1) / 2 * slots;
            coefficients += n * m;
        }
        if coefficients != u64::from(info.coefficient_count)
            || slot > l.output.len() as u64
            || coef_words > l.coef.len() as u64
        {
            return Err(Error::Corrupt { chunk: TAG_CLUS });
        }
        // Within a cluster, slots follow the output order, so that a block
        // of consecutive vertices is written with plain stores. The
        // temporaries hold perm[id] (V words) and, after it, a per-output
        // array: first its label, then its slot.
        {
            let (head, temp) = self.work.split_at_mut(l.coef.start);
            let (perm, by_output) = temp.split_at_mut(v);
            let by_output = &mut by_output[..v];
            for id in 0..v {
                by_output[perm[id] as usize] = head[l.slot.start + id];
            }
            for (o, entry) in by_output.iter_mut().enumerate() {
                let rec = &mut head[l.clusters.start + *entry as usize * CLUSTER_WORDS..]
                    [..CLUSTER_WORDS];
                let s = rec[record::FIRST_SLOT] + rec[record::CURSOR];
                rec[record::CURSOR] += 1;
                head[l.output.start + s as usize] = o as i32;
                *entry = s;
            }
            for id in 0..v {
                head[l.slot.start + id] = by_output[perm[id] as usize];
            }
        }
        for c in 0..k {
            self.work[l.clusters.start + c * CLUSTER_WORDS + record::CURSOR] = 0;
        }
        // The temporaries are dead: odd components' high halves and padding
        // slots must read as zero.
        self.work[l.coef.clone()].fill(0);

        // Second traversal: the coefficients.
        let (head, rest) = self.work.split_at_mut(l.border.start);
        let (border, coef) = rest.split_at_mut(l.coef.start - l.border.start);
        let mut sink = CoefficientSink {
            head,
            coef,
            layout: &l,
            decoder: RangeDecoder::new(info.chunk(self.file, COEF)?),
            models: CoefficientModels::default(),
            cluster_count: k as u32,
            next_id: 0,
            predicted: [0u64; FLAG_WORDS],
        };
        for comp in 0..info.max_basis as usize {
            let bit = sink.decoder.bit(&mut sink.models.predicted, 0);
            sink.predicted[comp / 64] |= u64::from(bit) << (comp % 64);
        }
        connectivity::decode(conn, &info.connectivity, border, &mut sink)?;
        if sink.next_id as usize != v || !sink.decoder.finish() {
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
        let (head, rest) = self.work.split_at_mut(l.border.start);
        let mut sink = TriangleSink {
            slot: &head[l.slot.clone()],
            output: &head[l.output.clone()],
            out,
            next: 0,
        };
        connectivity::decode(
            self.info.chunk(self.file, CONN)?,
            &self.info.connectivity,
            &mut rest[..l.border.len()],
            &mut sink,
        )?;
        if sink.next != needed {
            return Err(Error::Corrupt { chunk: TAG_CONN });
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
        self.check_frame(frame, out.len())?;
        self.reconstruct(frame as usize, components as usize, |block, slots| {
            kernel::scatter(out, slots, &block.grid())
        });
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
        self.check_frame(frame, out.len())?;
        let grid = (self.info.grid_origin, self.info.grid_step);
        self.reconstruct(frame as usize, components as usize, |block, slots| {
            block.write_f32(out, slots, grid)
        });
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

    /// Reconstructs every vertex of frame `f` with at most `components`
    /// basis vectors per cluster, cluster by cluster, `LANES` vertices at a
    /// time: `write(output indices, grid positions per axis)` for each block
    /// (the last block of a cluster has fewer indices than lanes).
    #[inline(always)]
    fn reconstruct(&self, f: usize, components: usize, mut write: impl FnMut(Block<'_>, &[i32])) {
        let l = &self.layout;
        let w = &*self.work;
        let mut rows: Rows = [[0; MAX_PAIRS]; 3];
        for c in 0..self.info.cluster_count as usize {
            let rec = &w[l.clusters.start + c * CLUSTER_WORDS..][..CLUSTER_WORDS];
            let used = (rec[record::BASIS] as usize).min(components);
            let pairs = (used + 1) / 2;
            for (axis, row) in rows.iter_mut().enumerate() {
                let r = 3 * f + axis;
                for (p, word) in row[..pairs].iter_mut().enumerate() {
                    let low = self.component_value(rec, 2 * p, r);
                    let high = if 2 * p + 1 < used {
                        self.component_value(rec, 2 * p + 1, r)
                    } else {
                        0
                    };
                    *word = pair(low, high);
                }
            }
            let means = &w[l.means.start + rec[record::MEANS] as usize..][3 * f..3 * f + 3];
            let mean = [means[0], means[1], means[2]];
            let shift = rec[record::SHIFT] as u32;
            let m = rec[record::VERTICES] as usize;
            let pm = rec[record::SLOTS] as usize;
            let coef = &w[l.coef.start + rec[record::COEFS] as usize..];
            let output = &w[l.output.start + rec[record::FIRST_SLOT] as usize..][..pm];
            let mut first = 0;
            while first < m {
                let block = Block {
                    coef,
                    pm,
                    first,
                    pairs,
                    rows: &rows,
                    mean,
                    shift,
                };
                let lanes = (m - first).min(LANES);
                write(block, &output[first..first + lanes]);
                first += LANES;
            }
        }
    }
}

/// Component `k`'s half of a coefficient pair word.
fn half(word: i32, k: usize) -> i32 {
    if k % 2 == 0 {
        i32::from(word as i16)
    } else {
        word >> 16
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

/// Checks that a prediction names only vertices decoded before `id`.
fn check_prediction(prediction: Prediction, id: u32) -> Result<(), Error> {
    let ok = |x: u32| x < id;
    let fine = match prediction {
        Prediction::None => true,
        Prediction::Delta(a) => ok(a),
        Prediction::Average(a, b) => ok(a) && ok(b),
        Prediction::Parallelogram {
            left,
            right,
            opposite,
        } => ok(left) && ok(right) && ok(opposite),
    };
    if fine {
        Ok(())
    } else {
        Err(Error::Corrupt { chunk: TAG_CONN })
    }
}

/// First traversal: decodes each vertex's cluster label (stored in the slot
/// array) and counts the vertices of each cluster.
struct LabelSink<'f, 'w, 'm> {
    head: &'w mut [i32],
    layout: &'w Layout,
    clus: &'m mut RangeDecoder<'f>,
    same: &'m mut BitModel,
    cluster_count: u32,
    next_id: u32,
}

impl<'f, 'w, 'm> ConnectivitySink for LabelSink<'f, 'w, 'm> {
    fn vertex(&mut self, prediction: Prediction) -> Result<(), Error> {
        let l = self.layout;
        let id = self.next_id;
        if id as usize >= l.slot.len() {
            return Err(Error::Corrupt { chunk: TAG_CONN });
        }
        check_prediction(prediction, id)?;
        let reference =
            label_reference(prediction).map(|r| self.head[l.slot.start + r as usize] as u32);
        let label = code_label(self.clus, self.same, 0, reference, self.cluster_count);
        if label >= self.cluster_count {
            return Err(Error::Corrupt { chunk: TAG_CLUS });
        }
        self.head[l.slot.start + id as usize] = label as i32;
        self.head[l.clusters.start + label as usize * CLUSTER_WORDS + record::CURSOR] += 1;
        self.next_id = id + 1;
        Ok(())
    }

    fn triangle(&mut self, _corners: [u32; 3]) -> Result<(), Error> {
        Ok(())
    }
}

/// Second traversal: decodes each vertex's coefficients into its slot.
struct CoefficientSink<'f, 'w> {
    head: &'w mut [i32],
    coef: &'w mut [i32],
    layout: &'w Layout,
    decoder: RangeDecoder<'f>,
    models: CoefficientModels,
    cluster_count: u32,
    next_id: u32,
    predicted: [u64; FLAG_WORDS],
}

/// The cluster whose slots hold slot `slot`: the last with its first slot
/// at or before it (empty clusters share their successor's first slot).
fn cluster_of_slot(head: &[i32], l: &Layout, clusters: u32, slot: i32) -> u32 {
    let first = |c: u32| head[l.clusters.start + c as usize * CLUSTER_WORDS + record::FIRST_SLOT];
    let (mut lo, mut hi) = (0u32, clusters);
    // Invariant: first(lo) <= slot, and every c >= hi has first(c) > slot.
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if first(mid) <= slot {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

impl<'f, 'w> ConnectivitySink for CoefficientSink<'f, 'w> {
    fn vertex(&mut self, prediction: Prediction) -> Result<(), Error> {
        let l = self.layout;
        let id = self.next_id;
        if id as usize >= l.slot.len() {
            return Err(Error::Corrupt { chunk: TAG_COEF });
        }
        check_prediction(prediction, id)?;
        let head = &mut *self.head;
        let k = self.cluster_count;
        let slot_of = |head: &[i32], x: u32| head[l.slot.start + x as usize];
        let own = slot_of(head, id);
        let c = cluster_of_slot(head, l, k, own);
        let rec_at = l.clusters.start + c as usize * CLUSTER_WORDS;
        let rec = &head[rec_at..rec_at + CLUSTER_WORDS];
        let (n, first, pm, base) = (
            rec[record::BASIS] as usize,
            rec[record::FIRST_SLOT],
            rec[record::SLOTS] as usize,
            rec[record::COEFS] as usize,
        );
        let last = rec[record::CURSOR];
        let refs = References::resolve(
            prediction,
            c,
            |x| cluster_of_slot(head, l, k, slot_of(head, x)),
            if last > 0 {
                Some(last as u32 - 1)
            } else {
                None
            },
        );
        let coef = &mut *self.coef;
        let mut values = [0i32; crate::container::limits::MAX_BASIS as usize];
        let predicted = &self.predicted;
        {
            let coef = &*coef;
            let ok = code_coefficients(
                &mut self.decoder,
                &mut self.models,
                refs,
                |k| predicted[k / 64] >> (k % 64) & 1 != 0,
                |x, k| {
                    let j = (slot_of(head, x) - first) as usize;
                    half(coef[base + (k / 2) * pm + j], k)
                },
                &mut values[..n],
            );
            if !ok {
                return Err(Error::Corrupt { chunk: TAG_COEF });
            }
        }
        let j = (own - first) as usize;
        for p in 0..(n + 1) / 2 {
            let high = if 2 * p + 1 < n { values[2 * p + 1] } else { 0 };
            coef[base + p * pm + j] = pair(values[2 * p], high);
        }
        head[rec_at + record::CURSOR] = id as i32 + 1;
        self.next_id = id + 1;
        Ok(())
    }

    fn triangle(&mut self, _corners: [u32; 3]) -> Result<(), Error> {
        Ok(())
    }
}

/// Writes triangles in output vertex indices.
struct TriangleSink<'a> {
    slot: &'a [i32],
    output: &'a [i32],
    out: &'a mut [[u32; 3]],
    next: usize,
}

impl<'a> ConnectivitySink for TriangleSink<'a> {
    fn vertex(&mut self, _prediction: Prediction) -> Result<(), Error> {
        Ok(())
    }

    fn triangle(&mut self, corners: [u32; 3]) -> Result<(), Error> {
        let corrupt = Error::Corrupt { chunk: TAG_CONN };
        let slot = self.out.get_mut(self.next).ok_or(corrupt)?;
        for (s, &c) in slot.iter_mut().zip(&corners) {
            let at = *self.slot.get(c as usize).ok_or(corrupt)?;
            *s = *self.output.get(at as usize).ok_or(corrupt)? as u32;
        }
        self.next += 1;
        Ok(())
    }
}
