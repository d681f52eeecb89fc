//! The permutation from traversal order back to the input's vertex order.
//!
//! Vertex `id` (in traversal order) is stored as the rank of its input index
//! among the input indices not used yet, so a permutation costs at most
//! `log2(V!)` bits (mode 0, ranks coded uniformly). Mode 1 codes the rank's
//! difference to the rank of the previous vertex's input index plus one with
//! an adaptive model, which is far cheaper when the input order follows the
//! surface. The encoder picks the smaller.

use crate::codec::entropy::{code_uniform, BitCoder, BitModel, RangeDecoder, SIntModel};
use crate::codec::format::Chunk;
use crate::Error;

/// A Fenwick tree over `n` slots, each 1 (unused) or 0 (used), kept in
/// `n + 1` words.
pub struct Fenwick<'a> {
    tree: &'a mut [i32],
    n: usize,
}

impl<'a> Fenwick<'a> {
    /// All `n` slots unused; `tree` needs `n + 1` words.
    pub fn new_full(tree: &'a mut [i32], n: usize) -> Option<Self> {
        let tree = tree.get_mut(..n + 1)?;
        tree[0] = 0;
        for (i, t) in tree.iter_mut().enumerate().skip(1) {
            *t = (i & i.wrapping_neg()) as i32;
        }
        Some(Fenwick { tree, n })
    }

    /// Number of unused slots below `x`.
    pub fn rank(&self, x: usize) -> usize {
        let mut i = x.min(self.n);
        let mut s = 0i64;
        while i > 0 {
            s += i64::from(self.tree[i]);
            i &= i - 1;
        }
        s as usize
    }

    /// Marks slot `x` used.
    pub fn remove(&mut self, x: usize) {
        let mut i = x + 1;
        while i <= self.n {
            self.tree[i] -= 1;
            i += i & i.wrapping_neg();
        }
    }

    /// The unused slot of rank `r` (0-based), if there is one.
    pub fn select(&self, r: usize) -> Option<usize> {
        let mut pos = 0usize;
        let mut rem = r as i64;
        let mut step = if self.n == 0 {
            0
        } else {
            1usize << (usize::BITS - 1 - self.n.leading_zeros())
        };
        while step > 0 {
            let next = pos + step;
            if next <= self.n && i64::from(self.tree[next]) <= rem {
                pos = next;
                rem -= i64::from(self.tree[next]);
            }
            step >>= 1;
        }
        if pos < self.n && rem == 0 {
            Some(pos)
        } else {
            None
        }
    }
}

/// The adaptive models of the permutation stream.
pub struct PermutationModels {
    /// Mode 0 (uniform ranks) or 1 (predicted ranks).
    pub mode: BitModel,
    /// Rank differences in mode 1.
    pub delta: SIntModel,
}

impl Default for PermutationModels {
    fn default() -> Self {
        PermutationModels {
            mode: BitModel::new(),
            delta: SIntModel::new(),
        }
    }
}

/// Codes the rank of one vertex among the `remaining` unused input indices;
/// `predicted` is the rank the previous vertex's successor would have.
pub fn code_rank<C: BitCoder>(
    c: &mut C,
    models: &mut PermutationModels,
    mode: u32,
    rank: u32,
    predicted: u32,
    remaining: u32,
) -> u32 {
    if mode == 0 {
        code_uniform(c, rank, remaining)
    } else {
        let d = models
            .delta
            .code(c, (rank as i64 - predicted as i64) as i32);
        (predicted as i64 + d as i64) as u32
    }
}

/// Decodes the PERM chunk into `perm[id] = input index` for `n` vertices,
/// with `fenwick` (at least `n + 1` words) as scratch.
pub fn decode(chunk: &[u8], perm: &mut [i32], fenwick: &mut [i32]) -> Result<(), Error> {
    let corrupt = Chunk::Perm.corrupt();
    let n = perm.len();
    let mut fen = Fenwick::new_full(fenwick, n).ok_or(Error::WorkTooSmall {
        needed: n + 1,
        given: 0,
    })?;
    let mut rd = RangeDecoder::new(chunk);
    let mut models = PermutationModels::default();
    let mode = rd.bit(&mut models.mode, 0);
    let mut prev: usize = 0;
    for (id, slot) in perm.iter_mut().enumerate() {
        let remaining = (n - id) as u32;
        let predicted = if id == 0 { 0 } else { fen.rank(prev) as u32 };
        let rank = code_rank(&mut rd, &mut models, mode, 0, predicted, remaining);
        let index = fen.select(rank as usize).ok_or(corrupt)?;
        fen.remove(index);
        *slot = index as i32;
        prev = index;
    }
    if rd.finish() {
        Ok(())
    } else {
        Err(corrupt)
    }
}
