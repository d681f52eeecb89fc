//! The decoder: set up once over a file and the caller's working memory
//! ([`crate::setup`]), it gives the triangles, any frame on its own, and the
//! PCA model of each cluster.

use crate::codec::connectivity::{self, ConnectivitySink, Prediction};
use crate::codec::entropy::RangeDecoder;
use crate::codec::format::limits::MAX_BASIS;
use crate::codec::format::{Arrival, Chunk, Header, Segment};
use crate::codec::packing::unpack;
use crate::codec::triangles::{canonical, MemberCursor, TriangleModels};
use crate::kernel::{self, coef_word, half, pair, Block, FEW_PAIRS, LANES, MAX_PAIRS};
use crate::layout::{regions, ClusterRecord, Layout, GROUP_WORDS};
use crate::setup::{cluster_of_slot, slot_value, Setup};
use crate::{Error, Info};
use core::fmt;
use core::ops::Range;

/// A decoder set up over a file and the caller's working memory: gives the
/// triangles and decodes any frame on its own.
pub struct Decoder<'a> {
    pub(crate) info: Header,
    /// The file, or the prefix of it fed so far (progressive decoding).
    pub(crate) file: &'a [u8],
    pub(crate) work: &'a mut [i32],
    pub(crate) layout: Layout,
    /// The segment whose model the working memory holds (frame count 0:
    /// none).
    pub(crate) segment: Segment,
    /// Where a [`crate::Progressive`] keeps the segment held, told of each
    /// load.
    pub(crate) home: Option<&'a mut Segment>,
}

impl<'a> Decoder<'a> {
    /// Checks the header and the global chunks' CRCs, then decodes the
    /// vertex map and the first segment's cluster table, bases, means and
    /// coefficients (after checking their CRCs) into `work`, which must
    /// hold at least `Info::work_words()` words. A file of one segment
    /// (every file before format 5, and every file of at most
    /// `--segment-frames` frames) is then decoded whole.
    pub fn new(file: &'a [u8], work: &'a mut [i32]) -> Result<Decoder<'a>, Error> {
        Decoder::with_segment(file, work, 0)
    }

    /// [`Decoder::new`] with segment `segment` loaded instead of the first:
    /// reads the header, the global chunks, the segment table and that
    /// segment's bytes only (FORMAT.md section 1.1).
    pub fn with_segment(
        file: &'a [u8],
        work: &'a mut [i32],
        segment: u32,
    ) -> Result<Decoder<'a>, Error> {
        let info = Header::parse(file)?;
        let layout = info.layout().ok_or(Error::InvalidHeader)?;
        if work.len() < layout.total {
            return Err(Error::WorkTooSmall {
                needed: layout.total,
                given: work.len(),
            });
        }
        info.check_chunks(file)?;
        let segment = info.segment(file, segment)?;
        let mut decoder = Decoder {
            info,
            file,
            work,
            layout,
            segment,
            home: None,
        };
        decoder.load(segment)?;
        Ok(decoder)
    }

    /// Progressive decoding (FORMAT.md section 1.2): a decoder over a
    /// *prefix* of a file, the bytes arrived so far. The prefix must hold
    /// the header, the global chunks and the segment table
    /// ([`Info::bytes_to_open`] tells how many bytes that is; fewer are
    /// [`Error::Truncated`]); their CRCs are checked, and the first segment
    /// is loaded if it has arrived. A frame decodes once its segment has
    /// arrived whole and is loaded ([`Decoder::seek`]); before, frames give
    /// [`Error::SegmentNotArrived`]. [`Decoder::feed`] hands in a longer
    /// prefix of the same file. The triangles, groups and clusters need a
    /// segment loaded: they come with the first segment.
    ///
    /// A file of one segment (without temporal segments) is one segment:
    /// it decodes once it is whole.
    ///
    /// With a buffer that grows (a `Vec` being appended to), the borrow of
    /// the prefix stops the buffer from growing while this decoder lives:
    /// [`crate::Progressive`] keeps the working memory and the state
    /// between arrivals instead.
    pub fn open_prefix(prefix: &'a [u8], work: &'a mut [i32]) -> Result<Decoder<'a>, Error> {
        let info = Header::parse_prefix(prefix)?;
        let layout = info.layout().ok_or(Error::InvalidHeader)?;
        if work.len() < layout.total {
            return Err(Error::WorkTooSmall {
                needed: layout.total,
                given: work.len(),
            });
        }
        info.check_global_chunks(prefix)?;
        let first = info.segment(prefix, 0)?;
        let mut decoder = Decoder {
            info,
            file: prefix,
            work,
            layout,
            segment: Segment {
                frame_count: 0,
                cluster_count: 0,
                ..first
            },
            home: None,
        };
        if first.byte_range().end <= prefix.len() {
            decoder.load(first)?;
        }
        Ok(decoder)
    }

    /// Progressive decoding: hands in `longer`, a longer prefix of the
    /// same file (the bytes arrived so far, which may have moved: a
    /// reallocated buffer), in place of the one held; returns what has
    /// arrived. The segment held stays loaded; the first segment is loaded
    /// once it has arrived, if none is held.
    ///
    /// Checks that `longer` continues the stream: at least as long as the
    /// prefix held ([`Error::StreamChanged`]), no longer than the file
    /// ([`Error::TrailingBytes`]), with the same header and segment table
    /// (their CRCs are checked again, and the header must read the same:
    /// [`Error::StreamChanged`]). Each segment's CRCs are checked when it
    /// is loaded, the global chunks' when the decoder opened.
    pub fn feed(&mut self, longer: &'a [u8]) -> Result<Arrival, Error> {
        let arrival = continuation(&self.info, self.file.len(), longer)?;
        self.file = longer;
        self.hold_first();
        Ok(arrival)
    }

    /// Loads the first segment if it has arrived and the decoder has never
    /// held one (so that the triangles, groups and clusters are there). A
    /// failure is not reported here: the next call that needs the segment
    /// (`seek`, `triangles`, a frame) loads it again and reports it.
    pub(crate) fn hold_first(&mut self) {
        if self.segment.frame_count != 0 || self.segment.index != 0 {
            return;
        }
        if let Ok(s) = self.info.segment(self.file, 0) {
            if s.byte_range().end <= self.file.len() {
                let _ = self.load(s);
            }
        }
    }

    /// What the bytes held (the file, or the prefix fed so far) hold whole:
    /// the segments and frames that decode ([`Arrival`]).
    pub fn arrival(&self) -> Arrival {
        self.info.arrival(self.file)
    }

    /// Progressive decoding: the stream has ended. Fails with
    /// [`Error::Truncated`] if the bytes fed are fewer than the file the
    /// header declares (the last segment, or more, is missing or cut).
    pub fn finish(&self) -> Result<(), Error> {
        finished(&self.info, self.file.len())
    }

    /// Sets the working memory up for `segment`: checks its chunks' CRCs
    /// and decodes the vertex map, the group table and its model.
    fn load(&mut self, segment: Segment) -> Result<(), Error> {
        let end = segment.byte_range().end;
        if end > self.file.len() {
            return Err(Error::SegmentNotArrived {
                segment: segment.index,
                needed: end as u64,
            });
        }
        segment.check_chunks(self.file)?;
        let setup = Setup {
            header: &self.info,
            segment: &segment,
            file: self.file,
            layout: &self.layout,
            work: &mut *self.work,
        };
        let done = setup.run();
        // A failed load leaves no segment that decodes.
        self.segment = if done.is_ok() {
            segment
        } else {
            Segment {
                frame_count: 0,
                cluster_count: 0,
                ..segment
            }
        };
        if let Some(home) = self.home.as_deref_mut() {
            *home = self.segment;
        }
        done
    }

    /// Loads segment `segment` (`segment < Info::segment_count`) into the
    /// working memory, in place of the one held: the frames
    /// [`Segment::frames`] then decode. Reads the segment table and that
    /// segment's bytes only.
    pub fn load_segment(&mut self, segment: u32) -> Result<(), Error> {
        if segment == self.segment.index && self.segment.frame_count > 0 {
            return Ok(());
        }
        let s = self.info.segment(self.file, segment)?;
        self.load(s)
    }

    /// Makes frame `frame` decodable: loads its segment if the decoder
    /// holds another one (nothing to do in a file of one segment).
    pub fn seek(&mut self, frame: u32) -> Result<(), Error> {
        if self.segment.frames().contains(&frame) {
            return Ok(());
        }
        let s = self.info.segment_of_frame(self.file, frame)?;
        self.load(s)
    }

    /// The segment the working memory holds: the frames that decode now.
    pub fn segment(&self) -> &Segment {
        &self.segment
    }

    /// The header's information.
    pub fn info(&self) -> &Info {
        &self.info
    }

    /// The PCA model of cluster `cluster` of the segment held, or `None` if
    /// it has no such cluster (`cluster >= Segment::cluster_count`; a file
    /// of one segment has `Info::cluster_count`).
    pub fn cluster(&self, cluster: u32) -> Option<Cluster<'_>> {
        if cluster >= self.segment.cluster_count {
            return None;
        }
        Some(Cluster {
            work: self.work,
            layout: &self.layout,
            rows: 3 * self.segment.frame_count,
            record: self.layout.record(self.work, cluster as usize),
        })
    }

    /// Calls `f(output_index, cluster, coefficients)` for every output
    /// vertex: the geometry vertices cluster by cluster, then the output
    /// vertices that repeat one (welded members), each with its geometry
    /// vertex's cluster and coefficients; `coefficients` has the cluster's
    /// basis size of values.
    ///
    /// Nothing is called while the decoder holds no segment.
    pub fn for_each_vertex(&self, mut f: impl FnMut(u32, u32, &[i32])) {
        if self.segment.frame_count == 0 {
            return;
        }
        let l = &self.layout;
        let mut values = [0i32; MAX_BASIS as usize];
        let coefficients = |slot: usize, values: &mut [i32; MAX_BASIS as usize]| {
            let c = cluster_of_slot(self.work, l, self.segment.cluster_count, slot as i32);
            let r = l.record(self.work, c as usize);
            let n = r.basis_size as usize;
            let j = slot - r.first_slot as usize;
            let coef = &self.work[l.coef.start + r.coefs as usize..];
            for (k, v) in values[..n].iter_mut().enumerate() {
                *v = half(coef[coef_word((n + 1) / 2, k / 2, j)], k);
            }
            (c, n)
        };
        for c in 0..self.segment.cluster_count {
            let r = l.record(self.work, c as usize);
            for j in 0..r.vertices as usize {
                let slot = r.first_slot as usize + j;
                let (_, n) = coefficients(slot, &mut values);
                let out = self.work[l.output.start + slot] as u32;
                f(out, c, &values[..n]);
            }
        }
        for pair in self.work[l.duplicates.clone()].chunks_exact(2) {
            let (c, n) = coefficients(pair[1] as usize, &mut values);
            f(pair[0] as u32, c, &values[..n]);
        }
    }

    /// Group `group` of the file (`group < Info::group_count()`), or `None`:
    /// its name (from the file, empty for a file without a group table),
    /// its output vertices and its triangles, which [`Decoder::triangles`]
    /// writes to `out[group.triangles()]`.
    ///
    /// A file's named groups need a segment's setup: `None` while the
    /// decoder holds none (a progressive decoder before its first segment
    /// arrived, or after a failed load).
    pub fn group(&self, group: u32) -> Option<Group<'_>> {
        let info = &self.info;
        if group >= info.group_count() {
            return None;
        }
        if info.named_groups != 0 && self.segment.frame_count == 0 {
            return None;
        }
        if info.named_groups == 0 {
            return Some(Group {
                name: "",
                vertices: 0..info.vertex_count,
                triangles: 0..info.triangle_count,
            });
        }
        let table = &self.work[self.layout.groups.clone()];
        let w = &table[group as usize * GROUP_WORDS..][..GROUP_WORDS];
        // The next group's start, or the end for the last group.
        let next = (group as usize + 1) * GROUP_WORDS;
        let end = |k: usize, last: u32| table.get(next + k).map_or(last, |&n| n as u32);
        let chunk = info.chunk(self.file, Chunk::Grup).unwrap_or(&[]);
        let name = chunk
            .get(w[0] as usize..w[0] as usize + w[1] as usize)
            .and_then(|b| core::str::from_utf8(b).ok())
            .unwrap_or("");
        let first_vertex = w[2] as u32;
        // A reordered file's groups have empty vertex ranges.
        let last_vertex = if first_vertex == 0 && end(2, 0) == 0 && !info.keeps_order() {
            0
        } else {
            end(2, info.vertex_count)
        };
        Some(Group {
            name,
            vertices: first_vertex..last_vertex,
            triangles: w[3] as u32..end(3, info.triangle_count),
        })
    }

    /// Writes the triangles, as output vertex indices (the input's, or
    /// the decoder's own order if the file was reordered), into `out`,
    /// which needs `Info::triangle_count` entries: grouped (group `g`'s are
    /// `out[group(g).triangles()]`), each with its input corner cycle
    /// rotated to start at its smallest index.
    ///
    /// They need a segment's setup (the vertex map and the slots): a
    /// decoder that holds none (a progressive one opened before the first
    /// segment arrived, or after a failed load) loads it first, and
    /// gives [`Error::SegmentNotArrived`] while it has not arrived.
    pub fn triangles(&mut self, out: &mut [[u32; 3]]) -> Result<(), Error> {
        if self.segment.frame_count == 0 {
            // None held (a progressive decoder opened before the first
            // segment arrived, or a failed load): load one.
            let s = self.info.segment(self.file, self.segment.index)?;
            self.load(s)?;
        }
        let info = &self.info;
        let needed = info.triangle_count as usize;
        if out.len() < needed {
            return Err(Error::OutputTooSmall {
                needed,
                given: out.len(),
            });
        }
        let l = &self.layout;
        let [output, slot, border, duplicates, cursors, groups] = regions(
            self.work,
            [
                &l.output,
                &l.slot,
                &l.border,
                &l.duplicates,
                &l.member_cursors,
                &l.groups,
            ],
        );
        cursors.fill(0);
        for g in groups.chunks_exact_mut(GROUP_WORDS) {
            g[4] = 0;
        }
        let tris = info.chunk(self.file, Chunk::Tris)?;
        let group_count = info.group_count();
        let codes_members = info.extra_member_count() > 0;
        let mut sink = TriangleSink {
            slot,
            output,
            duplicates,
            cursors,
            groups,
            triangle_count: info.triangle_count,
            group_count,
            codes_members,
            stream: if tris_codes_anything(info) {
                Some(RangeDecoder::new(tris))
            } else if tris.is_empty() {
                None
            } else {
                return Err(Chunk::Tris.corrupt());
            },
            models: TriangleModels::default(),
            previous_group: None,
            out,
            next: 0,
        };
        connectivity::decode(
            info.chunk(self.file, Chunk::Conn)?,
            &info.connectivity,
            border,
            &mut sink,
        )?;
        if sink.next != info.connectivity.triangle_count as usize {
            return Err(Chunk::Conn.corrupt());
        }
        for _ in 0..info.side_triangle_count {
            let t = match sink.stream.as_mut() {
                Some(rd) => sink.models.side(rd, info.vertex_count, [0; 3]),
                None => None,
            };
            let t = t.ok_or(Chunk::Tris.corrupt())?;
            sink.emit(t)?;
        }
        let complete = match &sink.stream {
            Some(rd) => rd.finish(),
            None => true,
        };
        let groups_full = sink
            .groups
            .chunks_exact(GROUP_WORDS)
            .enumerate()
            .all(|(g, w)| {
                let count = sink.group_range(g as u32).map_or(0, |r| r.end - r.start);
                w[4] as u32 == count
            });
        if !complete || !groups_full || sink.next != needed {
            return Err(Chunk::Tris.corrupt());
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
        let f = self.check_frame(frame, out.len())?;
        self.reconstruct(f, components as usize, |block, slots| {
            kernel::scatter(out, slots, &block.grid())
        });
        self.copy_duplicates(out);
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
        let f = self.check_frame(frame, out.len())?;
        let grid = (self.info.grid_origin, self.info.grid_step);
        self.reconstruct(f, components as usize, |block, slots| {
            block.write_f32(out, slots, grid)
        });
        self.copy_duplicates(out);
        Ok(())
    }

    /// Gives every output vertex that repeats a geometry vertex (a welded
    /// member) that vertex's position, once the kernel has written the
    /// geometry vertices: a plain copy per extra member.
    #[inline]
    fn copy_duplicates<T: Copy>(&self, out: &mut [[T; 3]]) {
        let l = &self.layout;
        let output = &self.work[l.output.clone()];
        for pair in self.work[l.duplicates.clone()].chunks_exact(2) {
            let src = output[pair[1] as usize] as usize;
            out[pair[0] as usize] = out[src];
        }
    }

    /// Checks a frame request; returns the frame's index in the segment
    /// held.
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
        if !self.segment.frames().contains(&frame) {
            // Not the segment held: one that has not arrived yet (a
            // progressive decoder's), or another one.
            if let Ok(s) = info.segment_of_frame(self.file, frame) {
                let end = s.byte_range().end;
                if end > self.file.len() {
                    return Err(Error::SegmentNotArrived {
                        segment: s.index,
                        needed: end as u64,
                    });
                }
            }
            return Err(Error::SegmentNotLoaded {
                frame,
                loaded: self.segment.index,
            });
        }
        Ok((frame - self.segment.first_frame) as usize)
    }

    /// Reconstructs every vertex of frame `f` with at most `components`
    /// basis vectors per cluster, cluster by cluster, `LANES` vertices at a
    /// time: `write(output indices, grid positions per axis)` for each block
    /// (the last block of a cluster has fewer indices than lanes).
    #[inline(always)]
    fn reconstruct(&self, f: usize, components: usize, mut write: impl FnMut(Block<'_>, &[i32])) {
        let l = &self.layout;
        let w = &*self.work;
        // The frame's basis rows of a cluster, per axis: of the size that the
        // largest basis needs (setup checked every basis against the
        // header's), zeroed once a frame; most files need the small size.
        let mut few = [[0i32; FEW_PAIRS]; 3];
        let mut many;
        let mut rows: [&mut [i32]; 3] = if self.segment.max_basis as usize <= 2 * FEW_PAIRS {
            let [x, y, z] = &mut few;
            [x, y, z]
        } else {
            many = [[0i32; MAX_PAIRS]; 3];
            let [x, y, z] = &mut many;
            [x, y, z]
        };
        for c in 0..self.segment.cluster_count as usize {
            let rec = l.record(w, c);
            let used = (rec.basis_size as usize).min(components);
            let pairs = ((used + 1) / 2).min(rows[0].len());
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
            let all_pairs = (rec.basis_size as usize + 1) / 2;
            let coef = &w[l.coef.start + rec.coefs as usize..];
            let output = &w[l.output.start + rec.first_slot as usize..][..rec.slots as usize];
            let block_rows = [&rows[0][..pairs], &rows[1][..pairs], &rows[2][..pairs]];
            let mut first = 0;
            while first < m {
                let block = Block {
                    coef: &coef[coef_word(all_pairs, 0, first)..],
                    rows: block_rows,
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

/// One group of a file ([`Decoder::group`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Group<'d> {
    name: &'d str,
    vertices: Range<u32>,
    triangles: Range<u32>,
}

impl<'d> Group<'d> {
    /// Its name as the input named it (UTF-8, from the file; may be empty).
    pub fn name(&self) -> &'d str {
        self.name
    }

    /// Its output vertices (empty in a reordered file).
    pub fn vertices(&self) -> Range<u32> {
        self.vertices.clone()
    }

    /// Its triangles: where [`Decoder::triangles`] writes them.
    pub fn triangles(&self) -> Range<u32> {
        self.triangles.clone()
    }
}

/// The run of slot `slot`'s extra members in `duplicates` ((output index,
/// slot) pairs sorted by slot): its first entry and its length (0 for a
/// geometry vertex of one member). A binary search: the triangles are not
/// on the per-frame path.
fn extra_members(duplicates: &[i32], slot: i32) -> (usize, usize) {
    let n = duplicates.len() / 2;
    let first_at_least = |s: i32| {
        let (mut lo, mut hi) = (0, n);
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if duplicates[2 * mid + 1] < s {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        lo
    };
    let first = first_at_least(slot);
    (first, first_at_least(slot + 1) - first)
}

/// True if the file's TRIS chunk is a coded stream.
fn tris_codes_anything(info: &Header) -> bool {
    crate::codec::triangles::is_coded(
        info.side_triangle_count,
        info.named_groups,
        info.triangle_count,
        info.extra_member_count(),
        info.connectivity.triangle_count,
    )
}

/// Decodes the TRIS stream along the connectivity and writes the triangles
/// in output vertex indices, group by group.
struct TriangleSink<'a, 'f> {
    slot: &'a [i32],
    output: &'a [i32],
    /// (output index, slot) per extra member, sorted by slot.
    duplicates: &'a [i32],
    /// Per run of a slot's extra members, at its first: members named,
    /// last named.
    cursors: &'a mut [i32],
    /// The group table's words (empty without one).
    groups: &'a mut [i32],
    triangle_count: u32,
    group_count: u32,
    codes_members: bool,
    stream: Option<RangeDecoder<'f>>,
    models: TriangleModels,
    previous_group: Option<u32>,
    out: &'a mut [[u32; 3]],
    next: usize,
}

impl<'a, 'f> TriangleSink<'a, 'f> {
    /// The triangles of group `g` (all of them without a group table).
    fn group_range(&self, g: u32) -> Option<Range<u32>> {
        if self.groups.is_empty() {
            return Some(0..self.triangle_count);
        }
        let w = self.groups.get(g as usize * GROUP_WORDS..)?;
        let end = self
            .groups
            .get((g as usize + 1) * GROUP_WORDS + 3)
            .map_or(self.triangle_count, |&e| e as u32);
        Some(w[3] as u32..end)
    }

    /// Decodes the next triangle's group and writes `t` (output indices)
    /// in its group's next place, canonically rotated.
    fn emit(&mut self, t: [u32; 3]) -> Result<(), Error> {
        let corrupt = Chunk::Tris.corrupt();
        let group = match self.stream.as_mut() {
            Some(rd) if self.group_count > 1 => {
                self.models
                    .group(rd, self.group_count, self.previous_group, 0)
            }
            _ => 0,
        };
        self.previous_group = Some(group);
        let range = self.group_range(group).ok_or(corrupt)?;
        let at = if self.groups.is_empty() {
            self.next as u32
        } else {
            let cursor = &mut self.groups[group as usize * GROUP_WORDS + 4];
            let at = range.start + *cursor as u32;
            *cursor += 1;
            at
        };
        if at >= range.end {
            return Err(corrupt);
        }
        *self.out.get_mut(at as usize).ok_or(corrupt)? = canonical(t);
        self.next += 1;
        Ok(())
    }
}

impl<'a, 'f> ConnectivitySink for TriangleSink<'a, 'f> {
    fn vertex(&mut self, _prediction: Prediction) -> Result<(), Error> {
        Ok(())
    }

    fn triangle(&mut self, corners: [u32; 3]) -> Result<(), Error> {
        // Each corner's member first, then (in `emit`) the group.
        let corrupt = Chunk::Conn.corrupt();
        let mut t = [0u32; 3];
        for (o, &c) in t.iter_mut().zip(&corners) {
            let s = slot_value(*self.slot.get(c as usize).ok_or(corrupt)?);
            let primary = *self.output.get(s as usize).ok_or(corrupt)? as u32;
            let (first, extra) = if self.codes_members {
                extra_members(self.duplicates, s)
            } else {
                (0, 0)
            };
            *o = if extra > 0 {
                let mut cursor = MemberCursor {
                    named: self.cursors[2 * first] as u32,
                    last: self.cursors[2 * first + 1] as u32,
                };
                let rd = self.stream.as_mut().ok_or(Chunk::Tris.corrupt())?;
                let k = self.models.member(rd, extra as u32 + 1, &mut cursor, 0) as usize;
                self.cursors[2 * first] = cursor.named as i32;
                self.cursors[2 * first + 1] = cursor.last as i32;
                if k == 0 {
                    primary
                } else {
                    self.duplicates[2 * (first + k - 1)] as u32
                }
            } else {
                primary
            };
        }
        // Distinct coded vertices that come out as one output vertex (two
        // aliases of one geometry vertex, or a repeated member): no encoder
        // writes that.
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            return Err(Chunk::Tris.corrupt());
        }
        self.emit(t)
    }
}

/// Checks that `longer` continues a stream whose header is `info` and of
/// which `fed` bytes were fed: what has arrived in it.
pub(crate) fn continuation(info: &Header, fed: usize, longer: &[u8]) -> Result<Arrival, Error> {
    if longer.len() < fed {
        return Err(Error::StreamChanged);
    }
    if longer.len() as u64 > info.file_size {
        return Err(Error::TrailingBytes);
    }
    // The header and the table again (a few hundred bytes and 56 per
    // segment): a buffer of other bytes is refused here.
    match Header::parse_prefix(longer) {
        Ok(h) if h == *info => Ok(info.arrival(longer)),
        Ok(_) | Err(Error::ChecksumMismatch { .. }) => Err(Error::StreamChanged),
        Err(e) => Err(e),
    }
}

/// [`Error::Truncated`] unless `fed` bytes are the whole file.
pub(crate) fn finished(info: &Header, fed: usize) -> Result<(), Error> {
    if (fed as u64) < info.file_size {
        Err(Error::Truncated)
    } else {
        Ok(())
    }
}
