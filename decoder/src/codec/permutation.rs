//! Output indices coded as ranks among the indices not used yet (the VMAP
//! chunk's order, FORMAT.md section 5.1): a Fenwick tree over the unused
//! indices, and the rank coding.
//!
//! An index is stored as its rank among the indices not used yet, so a
//! permutation costs at most `log2(V!)` bits (mode 0, ranks coded
//! uniformly). Mode 1 codes the rank's difference to the rank of the
//! previous index plus one with an adaptive model, which is far cheaper
//! when the input order follows the surface. The encoder picks the smaller.

use crate::codec::entropy::{code_uniform, BitCoder, SIntModel};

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

/// Codes the rank of one output index among the `remaining` unused ones:
/// uniformly in mode 0; in mode 1 as its difference, with the adaptive
/// `delta` model, to `predicted` (the rank that the successor of the
/// previous index would have).
pub fn code_rank<C: BitCoder>(
    c: &mut C,
    delta: &mut SIntModel,
    mode: u32,
    rank: u32,
    predicted: u32,
    remaining: u32,
) -> u32 {
    if mode == 0 {
        code_uniform(c, rank, remaining)
    } else {
        let d = delta.code(c, (rank as i64 - predicted as i64) as i32);
        (predicted as i64 + d as i64) as u32
    }
}
