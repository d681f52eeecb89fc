//! Setup: one pass over the chunks into the caller's working memory, one
//! function per step, in the order the data depends on: the vertex map, the
//! group table, the cluster table, the means, the bases (two passes: the
//! packed rows need every column's width first), the labels (a first
//! connectivity traversal), the slots, and the coefficients (a second
//! traversal). Each step checks its chunk to its end. The TRIS chunk is
//! decoded with the triangles ([`crate::Decoder::triangles`]).
//!
//! The first members, each geometry vertex's label, the member lists'
//! starts, the Fenwick tree and one basis column live in the coefficient
//! region until the coefficients are decoded ([`crate::layout::Temporaries`]).

use crate::codec::clusters::{code_label, label_reference, ClusterModels, MAX_SHIFT};
use crate::codec::coefficients::{code_coefficients, CoefficientModels, References};
use crate::codec::connectivity::{self, ConnectivitySink, Prediction};
use crate::codec::entropy::{BitModel, RangeDecoder};
use crate::codec::format::limits::MAX_BASIS;
use crate::codec::format::{Chunk, Header, Segment};
use crate::codec::groups;
use crate::codec::packing::{pack, packed_words, value_width};
use crate::codec::series::{code_series, Series, SeriesModels, TimePrediction, MAX_BASIS_VALUE};
use crate::codec::vertex_map::{self, VertexMapCounts, VertexMapOut};
use crate::kernel::{coef_word, half, pair, LANES};
use crate::layout::{regions, ClusterRecord, Component, Layout, GROUP_WORDS};
use crate::Error;

/// Words of the per-component "predicted" flags (shared by all clusters).
const FLAG_WORDS: usize = (MAX_BASIS as usize + 63) / 64;

/// A file being set up into working memory laid out by `layout` (at least
/// `layout.total` words).
pub(crate) struct Setup<'a> {
    pub header: &'a Header,
    /// The segment whose model is set up (the file's one, or one of its
    /// temporal segments): its frames, counts and chunks.
    pub segment: &'a Segment,
    pub file: &'a [u8],
    pub layout: &'a Layout,
    pub work: &'a mut [i32],
}

impl<'a> Setup<'a> {
    /// Decodes every chunk into the working memory.
    pub fn run(mut self) -> Result<(), Error> {
        self.vertex_map()?;
        self.groups()?;
        let (mut clus, mut models) = self.cluster_table()?;
        self.means()?;
        self.basis_widths()?;
        self.pack_bases()?;
        self.labels(&mut clus, &mut models.same_label)?;
        if !clus.finish() {
            return Err(Chunk::Clus.corrupt());
        }
        self.slots()?;
        self.output_order();
        self.coefficients()
    }

    /// VMAP: per coded vertex its geometry vertex (in the slot array for
    /// now), every geometry vertex's members, and the duplicates.
    fn vertex_map(&mut self) -> Result<(), Error> {
        let (h, l) = (self.header, self.layout);
        let counts = VertexMapCounts {
            vertices: h.vertex_count,
            coded: h.connectivity.vertex_count,
            aliases: h.alias_count,
            keeps_order: h.keeps_order(),
        };
        let chunk = h.chunk(self.file, Chunk::Vmap)?;
        let t = &l.temp;
        let [geometry, duplicates, members, starts, fenwick] = regions(
            self.work,
            [
                &l.slot,
                &l.duplicates,
                &t.members,
                &t.member_starts,
                &t.scratch,
            ],
        );
        let extras = counts.extras() > 0;
        vertex_map::decode(
            chunk,
            &counts,
            VertexMapOut {
                geometry,
                members,
                starts: if extras { starts } else { &mut [] },
                duplicates,
                fenwick,
            },
        )
    }

    /// GRUP: checks the group table and keeps where each group is.
    fn groups(&mut self) -> Result<(), Error> {
        let (h, l) = (self.header, self.layout);
        if h.named_groups == 0 {
            return Ok(());
        }
        let chunk = h.chunk(self.file, Chunk::Grup)?;
        let table = &mut self.work[l.groups.clone()];
        groups::parse(
            chunk,
            h.named_groups,
            h.vertex_count,
            h.triangle_count,
            h.keeps_order(),
            |g, e| {
                let w = &mut table[g as usize * GROUP_WORDS..][..GROUP_WORDS];
                w[0] = e.name_at as i32;
                w[1] = e.name_len as i32;
                w[2] = e.first_vertex as i32;
                w[3] = e.first_triangle as i32;
                w[4] = 0;
            },
        )
    }

    /// CLUS, first part: each cluster's basis size and shift into its
    /// record, with where its means and components go. Returns the stream,
    /// whose labels follow during the first traversal.
    fn cluster_table(&mut self) -> Result<(RangeDecoder<'a>, ClusterModels), Error> {
        let (g, l) = (self.segment, self.layout);
        let rows = 3 * g.frame_count as usize;
        let mut clus = RangeDecoder::new(g.chunk(self.file, Chunk::Clus)?);
        let mut models = ClusterModels::default();
        let mut components = 0usize;
        let mut max_basis = 0u32;
        let component_words = g.basis_total as usize * Component::WORDS;
        for c in 0..g.cluster_count as usize {
            let (n, shift) = models.record(&mut clus, 0, 0);
            if n > g.max_basis || shift > MAX_SHIFT {
                return Err(Chunk::Clus.corrupt());
            }
            max_basis = max_basis.max(n);
            let record = ClusterRecord {
                basis_size: n,
                shift,
                means: (c * rows) as u32,
                components: components as u32,
                ..ClusterRecord::default()
            };
            l.set_record(self.work, c, record);
            // Checked at every cluster: the sum may not pass basis_total.
            components += n as usize;
            if components * Component::WORDS > component_words {
                return Err(Chunk::Clus.corrupt());
            }
        }
        if components * Component::WORDS != component_words || max_basis != g.max_basis {
            return Err(Chunk::Clus.corrupt());
        }
        Ok((clus, models))
    }

    /// The memory before the coefficient region, in the temporaries'
    /// scratch one series' history (F words) and one basis column (3F
    /// words), and the model region.
    fn column_scratch(&mut self) -> (&mut [i32], &mut [i32], &mut [i32], &mut [i32]) {
        let frames = self.segment.frame_count as usize;
        let l = self.layout;
        let (head, temp) = self.work.split_at_mut(l.coef.start);
        let (temp, models) = temp.split_at_mut(l.models.start - l.coef.start);
        let at = l.temp.scratch.start - l.coef.start;
        let (history, column) = temp[at..].split_at_mut(frames);
        (
            head,
            history,
            &mut column[..3 * frames],
            &mut models[..l.models.len()],
        )
    }

    /// MEAN: each cluster's mean trajectory, in grid units.
    fn means(&mut self) -> Result<(), Error> {
        let (g, l) = (self.segment, self.layout);
        let frames = g.frame_count as usize;
        let mut mean = RangeDecoder::new(g.chunk(self.file, Chunk::Mean)?);
        let (head, history, _, models) = self.column_scratch();
        let mut models = SeriesModels::new(models);
        for c in 0..g.cluster_count as usize {
            let at = l.means.start + l.record(head, c).means as usize;
            let series = Series {
                values: &mut head[at..][..3 * frames],
                stride: 1,
                frames,
            };
            let zero = (0, TimePrediction::ZERO);
            if code_series(&mut mean, &mut models, 0, zero, series, history).is_none() {
                return Err(Chunk::Mean.corrupt());
            }
        }
        if !mean.finish() {
            return Err(Chunk::Mean.corrupt());
        }
        Ok(())
    }

    /// BASI, first pass: each component's width and place in its cluster's
    /// rows, and each cluster's row size and place in the basis region,
    /// which is zeroed for packing.
    fn basis_widths(&mut self) -> Result<(), Error> {
        let (g, l) = (self.segment, self.layout);
        let rows = 3 * g.frame_count as usize;
        let basis_words = g.basis_words as usize;
        let chunk = g.chunk(self.file, Chunk::Basi)?;
        let (head, history, column, models) = self.column_scratch();
        let mut bases = Bases::new(chunk, models);
        let mut packed = 0usize;
        for c in 0..g.cluster_count as usize {
            let mut record = l.record(head, c);
            let mut row_bits = 0u32;
            for k in 0..record.basis_size as usize {
                let step = bases.column(k, column, history)?;
                let width = value_width(column.iter().map(|&b| b / step));
                let component = Component {
                    at: row_bits,
                    width,
                    step,
                };
                l.set_component(head, record.components as usize + k, component);
                row_bits += width;
            }
            // The cluster's rows follow the previous cluster's.
            let words = packed_words(rows, row_bits as usize);
            if packed + words > basis_words {
                return Err(Chunk::Basi.corrupt());
            }
            head[l.basis.start + packed..][..words].fill(0);
            record.row_bits = row_bits;
            record.basis_at = packed as u32;
            l.set_record(head, c, record);
            packed += words;
        }
        if packed != basis_words || !bases.finish() {
            return Err(Chunk::Basi.corrupt());
        }
        Ok(())
    }

    /// BASI, second pass: every column's values, divided by its step, into
    /// its cluster's rows, so that one frame's row of a cluster is a few
    /// adjacent words.
    fn pack_bases(&mut self) -> Result<(), Error> {
        let (g, l) = (self.segment, self.layout);
        let rows = 3 * g.frame_count as usize;
        let chunk = g.chunk(self.file, Chunk::Basi)?;
        let (head, history, column, models) = self.column_scratch();
        let mut bases = Bases::new(chunk, models);
        for c in 0..g.cluster_count as usize {
            let record = l.record(head, c);
            let row_bits = record.row_bits as usize;
            for k in 0..record.basis_size as usize {
                let step = bases.column(k, column, history)?;
                let component = l.component(head, record.components as usize + k);
                let words = &mut head[l.basis.start + record.basis_at as usize..]
                    [..packed_words(rows, row_bits)];
                for (r, &b) in column.iter().enumerate() {
                    let bit = r * row_bits + component.at as usize;
                    pack(words, bit, component.width, b / step);
                }
            }
        }
        if !bases.finish() {
            return Err(Chunk::Basi.corrupt());
        }
        Ok(())
    }

    /// CLUS, second part: the first traversal decodes each geometry
    /// vertex's label (kept in the temporaries) and counts each cluster's
    /// geometry vertices; aliases have none of their own.
    fn labels(&mut self, clus: &mut RangeDecoder<'a>, same: &mut BitModel) -> Result<(), Error> {
        let (h, l) = (self.header, self.layout);
        let conn = h.chunk(self.file, Chunk::Conn)?;
        let [records, geometry, border, labels] = regions(
            self.work,
            [&l.clusters, &l.slot, &l.border, &l.temp.geometry],
        );
        let mut sink = LabelSink {
            records,
            layout: l,
            geometry,
            labels,
            clus,
            same,
            cluster_count: self.segment.cluster_count,
            next_id: 0,
            next_geometry: 0,
        };
        connectivity::decode(conn, &h.connectivity, border, &mut sink)?;
        if sink.next_id != h.connectivity.vertex_count
            || sink.next_geometry != h.geometry_vertex_count()
        {
            return Err(Chunk::Conn.corrupt());
        }
        Ok(())
    }

    /// Each cluster's slots (its vertices padded to `LANES`) and
    /// coefficient words, cluster after cluster. The sums are checked
    /// against the header in 64 bits, so that no count wraps on a 32-bit
    /// target.
    fn slots(&mut self) -> Result<(), Error> {
        let l = self.layout;
        let mut slot = 0u64;
        let mut coef_words = 0u64;
        let mut coefficients = 0u64;
        for c in 0..self.segment.cluster_count as usize {
            let mut record = l.record(self.work, c);
            let (n, m) = (u64::from(record.basis_size), u64::from(record.cursor));
            let slots = (m + LANES as u64 - 1) / LANES as u64 * LANES as u64;
            record.vertices = m as u32;
            record.first_slot = slot as u32;
            record.coefs = coef_words as u32;
            record.slots = slots as u32;
            record.cursor = 0;
            l.set_record(self.work, c, record);
            slot += slots;
            coef_words += (n + 1) / 2 * slots;
            coefficients += n * m;
        }
        if coefficients != u64::from(self.segment.coefficient_count)
            || slot > l.output.len() as u64
            || coef_words > l.coef.len() as u64
        {
            return Err(Chunk::Clus.corrupt());
        }
        Ok(())
    }

    /// Each slot's output index and each coded vertex's slot (negated for
    /// an alias). Within a cluster, slots follow the output order of the
    /// geometry vertices' first members, so that a block of consecutive
    /// vertices is written with plain stores. Then, with extra members,
    /// each slot's member list and each duplicate's slot. The temporaries
    /// (first members or member starts, labels that become slots, and per
    /// output index its geometry vertex) are dead afterwards.
    fn output_order(&mut self) {
        let (h, l) = (self.header, self.layout);
        let v = h.vertex_count as usize;
        let extras = h.extra_member_count() > 0;
        let t = &l.temp;
        let [records, output, slot, duplicates, members, labels, starts, by_output] = regions(
            self.work,
            [
                &l.clusters,
                &l.output,
                &l.slot,
                &l.duplicates,
                &t.members,
                &t.geometry,
                &t.member_starts,
                &t.scratch,
            ],
        );
        let geometry_count = labels.len();
        let first_of = |g: usize| {
            if extras {
                members[starts[g] as usize]
            } else {
                members[g]
            }
        };
        let by_output = &mut by_output[..v];
        by_output.fill(-1);
        for g in 0..geometry_count {
            by_output[first_of(g) as usize] = g as i32;
        }
        for (o, &g) in by_output.iter().enumerate() {
            if g < 0 {
                continue;
            }
            let c = labels[g as usize] as usize;
            let mut record = l.record(records, c);
            let s = record.first_slot + record.cursor;
            record.cursor += 1;
            l.set_record(records, c, record);
            output[s as usize] = o as i32;
            labels[g as usize] = s as i32;
        }
        // Coded vertices in order: the first of each geometry vertex is its
        // primary, the others aliases.
        let mut next = 0i32;
        for x in slot.iter_mut() {
            let g = *x;
            let s = labels[g as usize];
            *x = if g == next {
                next += 1;
                s
            } else {
                !s
            };
        }
        for pair in duplicates.chunks_exact_mut(2) {
            pair[1] = labels[pair[1] as usize];
        }
        for c in 0..self.segment.cluster_count as usize {
            let mut record = l.record(records, c);
            record.cursor = 0;
            l.set_record(records, c, record);
        }
        // The temporaries are dead: sort the duplicates by slot in them.
        let [duplicates, coef] = regions(self.work, [&l.duplicates, &l.coef]);
        sort_pairs_by_slot(duplicates, coef);
        // Odd components' high halves and padding slots must read as zero.
        self.work[l.coef.clone()].fill(0);
    }

    /// COEF: the second traversal decodes each vertex's coefficients into
    /// its slot.
    fn coefficients(&mut self) -> Result<(), Error> {
        let (h, l) = (self.header, self.layout);
        let conn = h.chunk(self.file, Chunk::Conn)?;
        let (head, rest) = self.work.split_at_mut(l.border.start);
        let (border, rest) = rest.split_at_mut(l.coef.start - l.border.start);
        let (coef, models) = rest.split_at_mut(l.models.start - l.coef.start);
        let mut sink = CoefficientSink {
            head,
            coef,
            layout: l,
            decoder: RangeDecoder::new(self.segment.chunk(self.file, Chunk::Coef)?),
            models: CoefficientModels::new(models, self.segment.max_basis as usize),
            cluster_count: self.segment.cluster_count,
            next_id: 0,
            predicted: [0u64; FLAG_WORDS],
            values: [0i32; MAX_BASIS as usize],
        };
        for comp in 0..self.segment.max_basis as usize {
            let bit = sink.models.code_predicted(&mut sink.decoder, false);
            sink.predicted[comp / 64] |= u64::from(bit) << (comp % 64);
        }
        connectivity::decode(conn, &h.connectivity, border, &mut sink)?;
        if sink.next_id != h.connectivity.vertex_count || !sink.decoder.finish() {
            return Err(Chunk::Coef.corrupt());
        }
        Ok(())
    }
}

/// Sorts `pairs` (output index, slot) by slot, keeping the order of pairs
/// of one slot (a stable bottom-up merge sort, `buffer` at least as long as
/// `pairs`): every slot's extra members become one run, in member order.
fn sort_pairs_by_slot(pairs: &mut [i32], buffer: &mut [i32]) {
    let n = pairs.len() / 2;
    let buffer = &mut buffer[..pairs.len()];
    let mut width = 1;
    let mut in_buffer = false;
    while width < n {
        let (src, dst): (&[i32], &mut [i32]) = if in_buffer {
            (&*buffer, &mut *pairs)
        } else {
            (&*pairs, &mut *buffer)
        };
        let mut lo = 0;
        while lo < n {
            let mid = (lo + width).min(n);
            let hi = (lo + 2 * width).min(n);
            let (mut a, mut b, mut k) = (lo, mid, lo);
            while k < hi {
                let take_a = b >= hi || (a < mid && src[2 * a + 1] <= src[2 * b + 1]);
                let from = if take_a { a } else { b };
                dst[2 * k] = src[2 * from];
                dst[2 * k + 1] = src[2 * from + 1];
                if take_a {
                    a += 1;
                } else {
                    b += 1;
                }
                k += 1;
            }
            lo = hi;
        }
        in_buffer = !in_buffer;
        width *= 2;
    }
    if in_buffer {
        pairs.copy_from_slice(buffer);
    }
}

/// The BASI stream, one basis column at a time.
struct Bases<'f, 'w> {
    decoder: RangeDecoder<'f>,
    models: SeriesModels<'w>,
}

impl<'f, 'w> Bases<'f, 'w> {
    /// Starts decoding `chunk`, with fresh models in `models`.
    fn new(chunk: &'f [u8], models: &'w mut [i32]) -> Self {
        Bases {
            decoder: RangeDecoder::new(chunk),
            models: SeriesModels::new(models),
        }
    }

    /// Decodes component `k`'s column into `column` (values times their
    /// step) with `history` (F words) as scratch; returns the step.
    fn column(&mut self, k: usize, column: &mut [i32], history: &mut [i32]) -> Result<i32, Error> {
        let series = Series {
            values: &mut *column,
            stride: 1,
            frames: history.len(),
        };
        let zero = (0, TimePrediction::ZERO);
        let step = code_series(
            &mut self.decoder,
            &mut self.models,
            k,
            zero,
            series,
            history,
        )
        .ok_or(Chunk::Basi.corrupt())?;
        // Bases are 16-bit, and so is every step (FORMAT.md section 7).
        if step > MAX_BASIS_VALUE as u32 || column.iter().any(|b| b.abs() > MAX_BASIS_VALUE) {
            return Err(Chunk::Basi.corrupt());
        }
        Ok(step as i32)
    }

    fn finish(&self) -> bool {
        self.decoder.finish()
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
        Err(Chunk::Conn.corrupt())
    }
}

/// First traversal: decodes each geometry vertex's cluster label (in the
/// temporaries) and counts the geometry vertices of each cluster (in its
/// record's cursor).
struct LabelSink<'f, 'w, 'm> {
    records: &'w mut [i32],
    layout: &'w Layout,
    /// Per coded vertex its geometry vertex.
    geometry: &'w [i32],
    /// Per geometry vertex its label.
    labels: &'w mut [i32],
    clus: &'m mut RangeDecoder<'f>,
    same: &'m mut BitModel,
    cluster_count: u32,
    next_id: u32,
    next_geometry: u32,
}

impl<'f, 'w, 'm> ConnectivitySink for LabelSink<'f, 'w, 'm> {
    fn vertex(&mut self, prediction: Prediction) -> Result<(), Error> {
        let l = self.layout;
        let id = self.next_id;
        let corrupt = Chunk::Conn.corrupt();
        let g = *self.geometry.get(id as usize).ok_or(corrupt)?;
        check_prediction(prediction, id)?;
        self.next_id = id + 1;
        if g as u32 != self.next_geometry {
            // An alias: the geometry vertex has its label already.
            return Ok(());
        }
        let labels = &*self.labels;
        let geometry = self.geometry;
        let reference =
            label_reference(prediction).map(|r| labels[geometry[r as usize] as usize] as u32);
        let label = code_label(self.clus, self.same, 0, reference, self.cluster_count);
        if label >= self.cluster_count {
            return Err(Chunk::Clus.corrupt());
        }
        self.labels[g as usize] = label as i32;
        let mut record = l.record(self.records, label as usize);
        record.cursor += 1;
        l.set_record(self.records, label as usize, record);
        self.next_geometry += 1;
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
    models: CoefficientModels<'w>,
    cluster_count: u32,
    next_id: u32,
    predicted: [u64; FLAG_WORDS],
    /// One vertex's coefficients: scratch that the decoding overwrites
    /// (zeroed once, not per vertex).
    values: [i32; MAX_BASIS as usize],
}

/// The slot of a coded vertex from its slot word (an alias's is negated).
#[inline(always)]
pub(crate) fn slot_value(word: i32) -> i32 {
    if word < 0 {
        !word
    } else {
        word
    }
}

/// The cluster whose slots hold slot `slot`: the last with its first slot
/// at or before it (empty clusters share their successor's first slot).
pub(crate) fn cluster_of_slot(head: &[i32], l: &Layout, clusters: u32, slot: i32) -> u32 {
    let first = |c: u32| l.record(head, c as usize).first_slot as i32;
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
            return Err(Chunk::Coef.corrupt());
        }
        check_prediction(prediction, id)?;
        let head = &mut *self.head;
        let k = self.cluster_count;
        let own = head[l.slot.start + id as usize];
        if own < 0 {
            // An alias: its geometry vertex's coefficients are decoded.
            self.next_id = id + 1;
            return Ok(());
        }
        let slot_of = |head: &[i32], x: u32| slot_value(head[l.slot.start + x as usize]);
        let c = cluster_of_slot(head, l, k, own);
        let mut record = l.record(head, c as usize);
        let (n, first, base) = (
            record.basis_size as usize,
            record.first_slot as i32,
            record.coefs as usize,
        );
        let pairs = (n + 1) / 2;
        let last = record.cursor;
        let refs = References::resolve(
            prediction,
            c,
            |x| cluster_of_slot(head, l, k, slot_of(head, x)),
            if last > 0 { Some(last - 1) } else { None },
        );
        let coef = &mut *self.coef;
        let values = &mut self.values;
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
                    half(coef[base + coef_word(pairs, k / 2, j)], k)
                },
                &mut values[..n],
            );
            if !ok {
                return Err(Chunk::Coef.corrupt());
            }
        }
        let j = (own - first) as usize;
        for p in 0..pairs {
            let high = if 2 * p + 1 < n { values[2 * p + 1] } else { 0 };
            coef[base + coef_word(pairs, p, j)] = pair(values[2 * p], high);
        }
        record.cursor = id + 1;
        l.set_record(head, c as usize, record);
        self.next_id = id + 1;
        Ok(())
    }

    fn triangle(&mut self, _corners: [u32; 3]) -> Result<(), Error> {
        Ok(())
    }
}
