//! The decoder's working memory: where each array lives in the caller's
//! `i32` words (FORMAT.md section 8), and the typed records kept in it.
//!
//! After setup the memory holds the cluster records, each basis component's
//! place in its cluster's bit-packed rows, the means, the bases, the
//! coefficients as 16-bit pairs grouped by cluster (block-major within a
//! cluster, [`crate::kernel::coef_word`]), per coded vertex its
//! slot and per slot its output index; with welded vertices, the member
//! lists and the duplicates a frame copies; with a group table, where each
//! group is. Nothing of size O(T) is kept: the connectivity
//! decoder needs only the border and the loop stack, whose sizes the header
//! declares. The layout depends on the header's counts alone ([`Sizes`]), so
//! the caller can be told its size before decoding anything.

use crate::codec::contexts::{coef_model_words, SERIES_MODEL_WORDS};
use crate::kernel::LANES;
use core::ops::Range;

/// The header's counts that the layout depends on.
pub(crate) struct Sizes {
    /// Output vertices (V).
    pub vertices: usize,
    /// Coded vertices (C).
    pub coded: usize,
    /// Geometry vertices (G = C - aliases).
    pub geometry: usize,
    /// Output vertices beyond each geometry vertex's first member (E = V - G).
    pub extras: usize,
    /// Entries of the group table.
    pub groups: usize,
    /// Clusters.
    pub clusters: usize,
    /// Frames.
    pub frames: usize,
    /// Basis components of all clusters (`basis_total`).
    pub components: usize,
    /// Coefficients of all geometry vertices (`coefficient_count`).
    pub coefficients: usize,
    /// Words of the bit-packed bases (`basis_words`).
    pub basis_words: usize,
    /// Words of the connectivity decoder's border and stack.
    pub scratch_words: usize,
    /// Components of the largest basis (`max_basis`).
    pub max_basis: usize,
}

/// Words per group in [`Layout::groups`]: its name's offset in the GRUP
/// chunk, the name's length, its first vertex, its first triangle and the
/// triangle cursor of [`crate::Decoder::triangles`].
pub(crate) const GROUP_WORDS: usize = 5;

/// The working-memory layout (ranges of `i32` words).
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    /// Cluster records ([`ClusterRecord`]).
    pub clusters: Range<usize>,
    /// Per basis component: its place in the packed rows ([`Component`]).
    pub components: Range<usize>,
    /// Per slot: the output index of the geometry vertex in it (its first
    /// member).
    pub output: Range<usize>,
    /// Per coded vertex (traversal order): its slot, bitwise negated for
    /// an alias.
    pub slot: Range<usize>,
    /// Mean trajectories, `3F` words per cluster.
    pub means: Range<usize>,
    /// Bit-packed basis rows, cluster by cluster.
    pub basis: Range<usize>,
    /// The connectivity decoder's border and stack.
    pub border: Range<usize>,
    /// Per extra member (E of them; empty without): its output index and
    /// the slot whose position it repeats (2 words each), sorted by slot and,
    /// within a slot, in member order: a slot's extra members are one run.
    pub duplicates: Range<usize>,
    /// Per extra member, 2 words: at the first of each run, the run's
    /// cursor while the triangles are decoded (members named so far, last
    /// one named).
    pub member_cursors: Range<usize>,
    /// Per group table entry: [`GROUP_WORDS`] words.
    pub groups: Range<usize>,
    /// Coefficients as 16-bit pairs, cluster by cluster (and, during setup,
    /// the temporaries).
    pub coef: Range<usize>,
    /// The setup's temporaries, inside `coef`.
    pub temp: Temporaries,
    /// The adaptive models of the stream being decoded: MEAN's, then
    /// BASI's, then COEF's ([`model_words`]).
    pub models: Range<usize>,
    /// Words in all.
    pub total: usize,
}

/// Where the setup's temporaries live in the coefficient region (word
/// offsets from its start), before any coefficient is written.
#[derive(Debug, Clone)]
pub(crate) struct Temporaries {
    /// Every geometry vertex's members (output indices) in geometry order,
    /// first member first (V words).
    pub members: Range<usize>,
    /// Per geometry vertex: its label, then its slot (G words).
    pub geometry: Range<usize>,
    /// Per geometry vertex: where its members start in `members`, and the
    /// end (G + 1 words).
    pub member_starts: Range<usize>,
    /// The Fenwick tree (V + 1 words), later per output index its geometry
    /// vertex (V words), and during the series one column and its history
    /// (4F words).
    pub scratch: Range<usize>,
}

impl Layout {
    /// Where each array lives, or `None` if the sizes overflow. The
    /// coefficients share their region with the setup's temporaries
    /// ([`Temporaries`]), which are dead before the first coefficient is
    /// written.
    pub fn new(s: &Sizes) -> Option<Layout> {
        let (k, frames) = (s.clusters, s.frames);
        let rows = frames.checked_mul(3)?;
        let mut at = 0usize;
        let mut take = |n: usize| -> Option<Range<usize>> {
            let start = at;
            at = at.checked_add(n)?;
            Some(start..at)
        };
        let clusters = take(k.checked_mul(ClusterRecord::WORDS)?)?;
        let components = take(s.components.checked_mul(Component::WORDS)?)?;
        let slots = s.geometry.checked_add(k.checked_mul(LANES - 1)?)?;
        let output = take(slots)?;
        let slot = take(s.coded)?;
        let means = take(rows.checked_mul(k)?)?;
        let basis = take(s.basis_words)?;
        let border = take(s.scratch_words)?;
        let duplicates = take(s.extras.checked_mul(2)?)?;
        let member_cursors = take(s.extras.checked_mul(2)?)?;
        let groups = take(s.groups.checked_mul(GROUP_WORDS)?)?;
        // Coefficient words: sum over clusters of ceil(n / 2) * (m rounded up
        // to LANES) <= (coefficients + (LANES - 1) * basis_total + G
        // + (LANES - 1) * K) / 2.
        let coef_bound = s
            .coefficients
            .checked_add((LANES - 1).checked_mul(s.components)?)?
            .checked_add(slots)?
            / 2
            + 1;
        let t = Self::temporaries_of(s)?;
        let coef = take(coef_bound.max(t.scratch.end))?;
        let models = take(model_words(s.max_basis))?;
        let o = coef.start;
        let shift = |r: Range<usize>| o + r.start..o + r.end;
        let temp = Temporaries {
            members: shift(t.members),
            geometry: shift(t.geometry),
            member_starts: shift(t.member_starts),
            scratch: shift(t.scratch),
        };
        Some(Layout {
            clusters,
            components,
            output,
            slot,
            means,
            basis,
            border,
            duplicates,
            member_cursors,
            groups,
            coef,
            temp,
            models,
            total: at,
        })
    }

    /// The setup's temporaries for these sizes (offsets in the coefficient
    /// region): V + 2G + 1 + max(V + 1, 4F) words.
    fn temporaries_of(s: &Sizes) -> Option<Temporaries> {
        let first = s.vertices;
        let geometry = first.checked_add(s.geometry)?;
        let starts = geometry.checked_add(s.geometry)?.checked_add(1)?;
        let scratch = s.vertices.checked_add(1)?.max(s.frames.checked_mul(4)?);
        Some(Temporaries {
            members: 0..first,
            geometry: first..geometry,
            member_starts: geometry..starts,
            scratch: starts..starts.checked_add(scratch)?,
        })
    }

    /// The record of cluster `c` (which must be below the cluster count).
    #[inline(always)]
    pub fn record(&self, work: &[i32], c: usize) -> ClusterRecord {
        ClusterRecord::read(&work[self.clusters.start + c * ClusterRecord::WORDS..])
    }

    /// Stores the record of cluster `c`.
    pub fn set_record(&self, work: &mut [i32], c: usize, r: ClusterRecord) {
        r.write(&mut work[self.clusters.start + c * ClusterRecord::WORDS..]);
    }

    /// Component `k` of the component table.
    #[inline(always)]
    pub fn component(&self, work: &[i32], k: usize) -> Component {
        Component::read(&work[self.components.start + k * Component::WORDS..])
    }

    /// Stores component `k` of the component table.
    pub fn set_component(&self, work: &mut [i32], k: usize, c: Component) {
        c.write(&mut work[self.components.start + k * Component::WORDS..]);
    }
}

/// Words of the model region: the larger of a series' models (MEAN, BASI)
/// and the coefficients' for this `max_basis`.
pub(crate) fn model_words(max_basis: usize) -> usize {
    SERIES_MODEL_WORDS.max(coef_model_words(max_basis))
}

/// The words of `ranges` (sorted, not overlapping) as separate mutable
/// slices of `work`.
pub(crate) fn regions<'w, const N: usize>(
    work: &'w mut [i32],
    ranges: [&Range<usize>; N],
) -> [&'w mut [i32]; N] {
    let mut rest: &'w mut [i32] = work;
    let mut at = 0;
    core::array::from_fn(|i| {
        let r = ranges[i];
        let taken = core::mem::take(&mut rest);
        let (_, tail) = taken.split_at_mut(r.start - at);
        let (mine, tail) = tail.split_at_mut(r.end - r.start);
        rest = tail;
        at = r.end;
        mine
    })
}

/// What the decoder keeps of one cluster, stored as [`ClusterRecord::WORDS`]
/// `i32` words (every value is below 2^31). Offsets are relative to their
/// region of the [`Layout`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct ClusterRecord {
    /// Basis size `N_c`.
    pub basis_size: u32,
    /// Reconstruction shift `S_c`.
    pub shift: u32,
    /// First word of its means.
    pub means: u32,
    /// Its first component in the component table.
    pub components: u32,
    /// During setup: vertices seen so far, then last decoded id + 1.
    pub cursor: u32,
    /// Vertices in the cluster.
    pub vertices: u32,
    /// Its first slot.
    pub first_slot: u32,
    /// First word of its coefficient pairs.
    pub coefs: u32,
    /// Slots: the vertex count rounded up to `LANES`.
    pub slots: u32,
    /// Bits of one packed basis row (the sum of its components' widths).
    pub row_bits: u32,
    /// First word of its packed basis rows.
    pub basis_at: u32,
}

impl ClusterRecord {
    /// Words of a record in the working memory.
    pub const WORDS: usize = 11;

    /// The fields in storage order: the one list that reading and writing
    /// follow.
    #[inline(always)]
    fn fields(&mut self) -> [&mut u32; ClusterRecord::WORDS] {
        [
            &mut self.basis_size,
            &mut self.shift,
            &mut self.means,
            &mut self.components,
            &mut self.cursor,
            &mut self.vertices,
            &mut self.first_slot,
            &mut self.coefs,
            &mut self.slots,
            &mut self.row_bits,
            &mut self.basis_at,
        ]
    }

    /// The record stored at the start of `words`.
    #[inline(always)]
    fn read(words: &[i32]) -> ClusterRecord {
        let mut r = ClusterRecord::default();
        for (f, &w) in r.fields().into_iter().zip(&words[..Self::WORDS]) {
            *f = w as u32;
        }
        r
    }

    /// Stores the record at the start of `words`.
    fn write(mut self, words: &mut [i32]) {
        for (f, w) in self.fields().into_iter().zip(&mut words[..Self::WORDS]) {
            *w = *f as i32;
        }
    }
}

/// Where one basis component lies in its cluster's packed rows, stored as
/// [`Component::WORDS`] words: its bit offset within a row, then
/// `width << 16 | step`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct Component {
    /// Bit offset of its values within a row.
    pub at: u32,
    /// Bits of each value (1 to 16).
    pub width: u32,
    /// Quantisation step: a value is the packed one times this (at most 32767).
    pub step: i32,
}

impl Component {
    /// Words of an entry in the working memory.
    pub const WORDS: usize = 2;

    #[inline(always)]
    fn read(words: &[i32]) -> Component {
        let w = &words[..Self::WORDS];
        Component {
            at: w[0] as u32,
            width: (w[1] >> 16) as u32,
            step: w[1] & 0xffff,
        }
    }

    fn write(self, words: &mut [i32]) {
        let w = &mut words[..Self::WORDS];
        w[0] = self.at as i32;
        w[1] = (self.width << 16) as i32 | self.step;
    }
}
