//! The decoder's working memory: where each array lives in the caller's
//! `i32` words (FORMAT.md section 8), and the typed records kept in it.
//!
//! After setup the memory holds the cluster records, each basis component's
//! place in its cluster's bit-packed rows, the means, the bases, the
//! coefficients as 16-bit pairs grouped by cluster, per vertex its slot and
//! per slot its output index. Nothing of size O(T) is kept: the connectivity
//! decoder needs only the border and the loop stack, whose sizes the header
//! declares. The layout depends on the header's counts alone ([`Sizes`]), so
//! the caller can be told its size before decoding anything.

use crate::kernel::LANES;
use core::ops::Range;

/// The header's counts that the layout depends on.
pub(crate) struct Sizes {
    /// Vertices.
    pub vertices: usize,
    /// Clusters.
    pub clusters: usize,
    /// Frames.
    pub frames: usize,
    /// Basis components of all clusters (`basis_total`).
    pub components: usize,
    /// Coefficients of all vertices (`coefficient_count`).
    pub coefficients: usize,
    /// Words of the bit-packed bases (`basis_words`).
    pub basis_words: usize,
    /// Words of the connectivity decoder's border and stack.
    pub scratch_words: usize,
}

/// The working-memory layout (ranges of `i32` words).
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    /// Cluster records ([`ClusterRecord`]).
    pub clusters: Range<usize>,
    /// Per basis component: its place in the packed rows ([`Component`]).
    pub components: Range<usize>,
    /// Per slot: the output index of the vertex in it.
    pub output: Range<usize>,
    /// Per vertex id (traversal order): its slot.
    pub slot: Range<usize>,
    /// Mean trajectories, `3F` words per cluster.
    pub means: Range<usize>,
    /// Bit-packed basis rows, cluster by cluster.
    pub basis: Range<usize>,
    /// The connectivity decoder's border and stack.
    pub border: Range<usize>,
    /// Coefficients as 16-bit pairs, cluster by cluster (and, during setup,
    /// the temporaries).
    pub coef: Range<usize>,
    /// Words in all.
    pub total: usize,
}

impl Layout {
    /// Where each array lives, or `None` if the sizes overflow. The
    /// coefficients share their region with the setup's temporaries
    /// (permutation, Fenwick tree, one basis column), which are dead before
    /// the first coefficient is written.
    pub fn new(s: &Sizes) -> Option<Layout> {
        let (v, k, frames) = (s.vertices, s.clusters, s.frames);
        let rows = frames.checked_mul(3)?;
        let mut at = 0usize;
        let mut take = |n: usize| -> Option<Range<usize>> {
            let start = at;
            at = at.checked_add(n)?;
            Some(start..at)
        };
        let clusters = take(k.checked_mul(ClusterRecord::WORDS)?)?;
        let components = take(s.components.checked_mul(Component::WORDS)?)?;
        let slots = v.checked_add(k.checked_mul(LANES - 1)?)?;
        let output = take(slots)?;
        let slot = take(v)?;
        let means = take(rows.checked_mul(k)?)?;
        let basis = take(s.basis_words)?;
        let border = take(s.scratch_words)?;
        // Coefficient words: sum over clusters of ceil(n / 2) * (m rounded up
        // to LANES) <= (coefficients + (LANES - 1) * basis_total + V
        // + (LANES - 1) * K) / 2.
        let coef_bound = s
            .coefficients
            .checked_add((LANES - 1).checked_mul(s.components)?)?
            .checked_add(slots)?
            / 2
            + 1;
        // Setup temporaries: permutation (V) then the Fenwick tree (V + 1)
        // or one basis column (3F) with its history (F).
        let temporaries = v.checked_add((v + 1).max(rows.checked_add(frames)?))?;
        let coef = take(coef_bound.max(temporaries))?;
        Some(Layout {
            clusters,
            components,
            output,
            slot,
            means,
            basis,
            border,
            coef,
            total: at,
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
