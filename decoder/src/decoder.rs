//! The decoder: set up once over a file and the caller's working memory
//! ([`crate::setup`]), it gives the triangles, any frame on its own, and the
//! PCA model of each cluster.

use crate::codec::connectivity::{self, ConnectivitySink, Prediction};
use crate::codec::format::limits::MAX_BASIS;
use crate::codec::format::{Chunk, Header};
use crate::codec::packing::unpack;
use crate::kernel::{self, half, pair, Block, Rows, LANES, MAX_PAIRS};
use crate::layout::{ClusterRecord, Layout};
use crate::setup::Setup;
use crate::{Error, Info};
use core::fmt;

/// A decoder set up over a file and the caller's working memory: gives the
/// triangles and decodes any frame on its own.
pub struct Decoder<'a> {
    info: Header,
    file: &'a [u8],
    work: &'a mut [i32],
    layout: Layout,
}

impl<'a> Decoder<'a> {
    /// Checks the header and every chunk's CRC, then decodes the
    /// permutation, cluster table, bases, means and coefficients into
    /// `work`, which must hold at least `Info::work_words()` words.
    pub fn new(file: &'a [u8], work: &'a mut [i32]) -> Result<Decoder<'a>, Error> {
        let info = Header::parse(file)?;
        let layout = info.layout().ok_or(Error::InvalidHeader)?;
        if work.len() < layout.total {
            return Err(Error::WorkTooSmall {
                needed: layout.total,
                given: work.len(),
            });
        }
        info.check_chunks(file)?;
        let setup = Setup {
            header: &info,
            file,
            layout: &layout,
            work: &mut *work,
        };
        setup.run()?;
        Ok(Decoder {
            info,
            file,
            work,
            layout,
        })
    }

    /// The header's information.
    pub fn info(&self) -> &Info {
        &self.info
    }

    /// The PCA model of cluster `cluster`, or `None` if the file has no such
    /// cluster (`cluster >= Info::cluster_count`).
    pub fn cluster(&self, cluster: u32) -> Option<Cluster<'_>> {
        if cluster >= self.info.cluster_count {
            return None;
        }
        Some(Cluster {
            work: self.work,
            layout: &self.layout,
            rows: 3 * self.info.frame_count,
            record: self.layout.record(self.work, cluster as usize),
        })
    }

    /// Calls `f(output_index, cluster, coefficients)` for every vertex, cluster
    /// by cluster; `coefficients` has the cluster's basis size of values.
    pub fn for_each_vertex(&self, mut f: impl FnMut(u32, u32, &[i32])) {
        let l = &self.layout;
        let mut values = [0i32; MAX_BASIS as usize];
        for c in 0..self.info.cluster_count {
            let r = l.record(self.work, c as usize);
            let n = r.basis_size as usize;
            let first = r.first_slot as usize;
            let pm = r.slots as usize;
            let coef = &self.work[l.coef.start + r.coefs as usize..];
            for j in 0..r.vertices as usize {
                for (k, v) in values[..n].iter_mut().enumerate() {
                    *v = half(coef[(k / 2) * pm + j], k);
                }
                let out = self.work[l.output.start + first + j] as u32;
                f(out, c, &values[..n]);
            }
        }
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
            self.info.chunk(self.file, Chunk::Conn)?,
            &self.info.connectivity,
            &mut rest[..l.border.len()],
            &mut sink,
        )?;
        if sink.next != needed {
            return Err(Chunk::Conn.corrupt());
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

    /// Decodes frame `frame` as positions: `origin + step * grid`, in `f32`
    /// (exactly [`Info::grid_to_f32`] of [`Decoder::decode_frame`]'s).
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
            let rec = l.record(w, c);
            let used = (rec.basis_size as usize).min(components);
            let pairs = (used + 1) / 2;
            for (axis, row) in rows.iter_mut().enumerate() {
                let r = 3 * f + axis;
                for (p, word) in row[..pairs].iter_mut().enumerate() {
                    let low = component_value(w, l, &rec, 2 * p, r);
                    let high = if 2 * p + 1 < used {
                        component_value(w, l, &rec, 2 * p + 1, r)
                    } else {
                        0
                    };
                    *word = pair(low, high);
                }
            }
            let means = &w[l.means.start + rec.means as usize..][3 * f..3 * f + 3];
            let mean = [means[0], means[1], means[2]];
            let shift = rec.shift;
            let m = rec.vertices as usize;
            let pm = rec.slots as usize;
            let coef = &w[l.coef.start + rec.coefs as usize..];
            let output = &w[l.output.start + rec.first_slot as usize..][..pm];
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

/// Basis value `B[row][k]` of the cluster with record `rec`: the packed
/// value times the component's step.
#[inline(always)]
fn component_value(work: &[i32], l: &Layout, rec: &ClusterRecord, k: usize, row: usize) -> i32 {
    let c = l.component(work, rec.components as usize + k);
    let bit = row * rec.row_bits as usize + c.at as usize;
    unpack(&work[l.basis.start + rec.basis_at as usize..], bit, c.width) * c.step
}

/// One cluster's PCA model, from [`Decoder::cluster`]: in frame `f`, axis
/// `a` (row `3 f + a`), a vertex with coefficients `C` is at
/// `mean[row] + (sum_k C[k] * basis_value(row, k) + 2^(S-1)) >> S` on the grid,
/// with `S` the [`Cluster::shift`] (FORMAT.md section 8).
#[derive(Clone, Copy)]
pub struct Cluster<'d> {
    work: &'d [i32],
    layout: &'d Layout,
    rows: u32,
    record: ClusterRecord,
}

impl<'d> Cluster<'d> {
    /// Number of basis vectors `N_c`.
    pub fn basis_size(&self) -> u32 {
        self.record.basis_size
    }

    /// The reconstruction shift `S_c`.
    pub fn shift(&self) -> u32 {
        self.record.shift
    }

    /// Number of vertices in the cluster.
    pub fn vertex_count(&self) -> u32 {
        self.record.vertices
    }

    /// The mean trajectory in grid units: `3F` values, row `3 f + axis`.
    pub fn mean(&self) -> &'d [i32] {
        &self.work[self.layout.means.start + self.record.means as usize..][..self.rows as usize]
    }

    /// The fixed-point basis value `B[row][k]` (`row = 3 f + axis`), or
    /// `None` if `row >= 3F` or `k >= basis_size()`.
    pub fn basis_value(&self, row: u32, k: u32) -> Option<i32> {
        if row >= self.rows || k >= self.record.basis_size {
            return None;
        }
        Some(component_value(
            self.work,
            self.layout,
            &self.record,
            k as usize,
            row as usize,
        ))
    }
}

impl<'d> fmt::Debug for Cluster<'d> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Cluster")
            .field("basis_size", &self.basis_size())
            .field("shift", &self.shift())
            .field("vertex_count", &self.vertex_count())
            .finish_non_exhaustive()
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
        let corrupt = Chunk::Conn.corrupt();
        let slot = self.out.get_mut(self.next).ok_or(corrupt)?;
        for (s, &c) in slot.iter_mut().zip(&corners) {
            let at = *self.slot.get(c as usize).ok_or(corrupt)?;
            *s = *self.output.get(at as usize).ok_or(corrupt)? as u32;
        }
        self.next += 1;
        Ok(())
    }
}
