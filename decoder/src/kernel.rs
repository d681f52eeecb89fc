//! The per-frame reconstruction kernel: [`LANES`] vertices of one cluster at
//! a time, `mean + (sum_k C_k * B_k + 2^(S-1)) >> S` per axis.
//!
//! Coefficients are stored as 16-bit pairs, one 32-bit word per vertex and
//! pair of components (`C_2p` in the low half, `C_2p+1` in the high half),
//! pair-major within a cluster: word `p * pm + slot`. A frame's basis row is
//! laid out the same way, one word per pair. Every product of two 16-bit
//! values is exact in 32 bits and the sum wraps in two's complement, so any
//! order of summation gives the same bits: the SSE2 path (`pmaddwd`, through
//! the safe wrappers of `safe_arch`) and the portable path agree exactly,
//! which the conformance vectors check across targets.

use crate::container::LANES;

/// Most pairs of components in one cluster (`MAX_BASIS / 2`).
pub const MAX_PAIRS: usize = (crate::container::limits::MAX_BASIS as usize + 1) / 2;

/// One frame's basis rows of one cluster, per axis, as 16-bit pairs.
pub type Rows = [[i32; MAX_PAIRS]; 3];

/// `lo(a) * lo(b) + hi(a) * hi(b)` of two words of 16-bit pairs.
#[inline(always)]
pub fn madd(a: i32, b: i32) -> i32 {
    let (a0, a1) = (i32::from(a as i16), a >> 16);
    let (b0, b1) = (i32::from(b as i16), b >> 16);
    (a0 * b0).wrapping_add(a1 * b1)
}

/// Packs two 16-bit values into a pair word.
#[inline(always)]
pub fn pair(low: i32, high: i32) -> i32 {
    (low & 0xffff) | (high << 16)
}

/// The grid positions of slots `first..first + LANES` of a cluster whose
/// coefficient pairs are `coef` (`pairs` of them per slot, `pm` slots per
/// pair), from the frame's `rows`.
#[inline]
pub fn block(
    coef: &[i32],
    pm: usize,
    first: usize,
    pairs: usize,
    rows: &Rows,
    mean: [i32; 3],
    shift: u32,
) -> [[i32; LANES]; 3] {
    #[cfg(all(feature = "simd", target_arch = "x86_64"))]
    {
        sse2::block(coef, pm, first, pairs, rows, mean, shift)
    }
    #[cfg(not(all(feature = "simd", target_arch = "x86_64")))]
    {
        portable_block(coef, pm, first, pairs, rows, mean, shift)
    }
}

/// [`block`] followed by [`to_f32`], fused where the kernel is SIMD.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn block_f32(
    coef: &[i32],
    pm: usize,
    first: usize,
    pairs: usize,
    rows: &Rows,
    mean: [i32; 3],
    shift: u32,
    (origin, step): ([f32; 3], f32),
) -> [[f32; LANES]; 3] {
    #[cfg(all(feature = "simd", target_arch = "x86_64"))]
    {
        sse2::block_f32(coef, pm, first, pairs, rows, mean, shift, origin, step)
    }
    #[cfg(not(all(feature = "simd", target_arch = "x86_64")))]
    {
        to_f32(
            &portable_block(coef, pm, first, pairs, rows, mean, shift),
            origin,
            step,
        )
    }
}

/// [`block`]'s grid positions as `origin + step * grid` in `f32`, exactly
/// as [`crate::decoder::grid_to_f32`] computes them (one rounding for the
/// conversion, one for the product, one for the sum).
#[inline]
pub fn to_f32(g: &[[i32; LANES]; 3], origin: [f32; 3], step: f32) -> [[f32; LANES]; 3] {
    let mut out = [[0f32; LANES]; 3];
    for ((o, g), origin) in out.iter_mut().zip(g).zip(origin) {
        for (o, &g) in o.iter_mut().zip(g) {
            *o = origin + step * g as f32;
        }
    }
    out
}

/// The portable kernel, the definition the SIMD path must match.
pub fn portable_block(
    coef: &[i32],
    pm: usize,
    first: usize,
    pairs: usize,
    rows: &Rows,
    mean: [i32; 3],
    shift: u32,
) -> [[i32; LANES]; 3] {
    let mut acc = [[0i32; LANES]; 3];
    for (p, words) in coef[first..].chunks(pm).take(pairs).enumerate() {
        let words = &words[..LANES];
        for (axis, acc) in acc.iter_mut().enumerate() {
            let b = rows[axis][p];
            for (a, &w) in acc.iter_mut().zip(words) {
                *a = a.wrapping_add(madd(w, b));
            }
        }
    }
    let round = ((1u32 << shift) >> 1) as i32;
    for (axis, acc) in acc.iter_mut().enumerate() {
        for a in acc.iter_mut() {
            *a = mean[axis].wrapping_add(a.wrapping_add(round) >> shift);
        }
    }
    acc
}

#[cfg(all(feature = "simd", target_arch = "x86_64"))]
mod sse2 {
    use super::{Rows, LANES};
    use safe_arch::*;

    /// The sums of [`super::portable_block`] with `pmaddwd`, eight slots as
    /// two vectors per axis, shifted and offset by the mean.
    #[inline(always)]
    fn grid(
        coef: &[i32],
        pm: usize,
        first: usize,
        pairs: usize,
        rows: &Rows,
        mean: [i32; 3],
        shift: u32,
    ) -> [m128i; 6] {
        let mut acc = [zeroed_m128i(); 6];
        let pairs = pairs.min(rows[0].len());
        for p in 0..pairs {
            let w = &coef[p * pm + first..][..LANES];
            let c0 = m128i::from([w[0], w[1], w[2], w[3]]);
            let c1 = m128i::from([w[4], w[5], w[6], w[7]]);
            for axis in 0..3 {
                let b = set_splat_i32_m128i(rows[axis][p]);
                acc[2 * axis] = add_i32_m128i(acc[2 * axis], mul_i16_horizontal_add_m128i(c0, b));
                acc[2 * axis + 1] =
                    add_i32_m128i(acc[2 * axis + 1], mul_i16_horizontal_add_m128i(c1, b));
            }
        }
        let round = set_splat_i32_m128i(((1u32 << shift) >> 1) as i32);
        let count = set_i32_m128i_s(shift as i32);
        for (i, a) in acc.iter_mut().enumerate() {
            let m = set_splat_i32_m128i(mean[i / 2]);
            *a = add_i32_m128i(m, shr_all_i32_m128i(add_i32_m128i(*a, round), count));
        }
        acc
    }

    /// [`super::portable_block`] on SSE2.
    #[inline]
    pub fn block(
        coef: &[i32],
        pm: usize,
        first: usize,
        pairs: usize,
        rows: &Rows,
        mean: [i32; 3],
        shift: u32,
    ) -> [[i32; LANES]; 3] {
        let g = grid(coef, pm, first, pairs, rows, mean, shift);
        let mut out = [[0i32; LANES]; 3];
        for (i, v) in g.iter().enumerate() {
            let v: [i32; 4] = (*v).into();
            out[i / 2][4 * (i % 2)..4 * (i % 2) + 4].copy_from_slice(&v);
        }
        out
    }

    /// [`super::block_f32`] on SSE2: `cvtdq2ps`, `mulps`, `addps` round
    /// exactly as the scalar conversion, product and sum.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn block_f32(
        coef: &[i32],
        pm: usize,
        first: usize,
        pairs: usize,
        rows: &Rows,
        mean: [i32; 3],
        shift: u32,
        origin: [f32; 3],
        step: f32,
    ) -> [[f32; LANES]; 3] {
        let g = grid(coef, pm, first, pairs, rows, mean, shift);
        let s = set_splat_m128(step);
        let mut out = [[0f32; LANES]; 3];
        for (i, v) in g.iter().enumerate() {
            let o = set_splat_m128(origin[i / 2]);
            let f = add_m128(o, mul_m128(s, convert_to_m128_from_i32_m128i(*v)));
            let f: [f32; 4] = f.into();
            out[i / 2][4 * (i % 2)..4 * (i % 2) + 4].copy_from_slice(&f);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The kernel in use (SIMD on x86_64) gives the portable kernel's bits,
    /// including sums that wrap and the extreme 16-bit values.
    #[test]
    fn kernel_matches_portable_definition() {
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        let pm = 2 * LANES;
        for pairs in [0usize, 1, 2, 7, 40, MAX_PAIRS] {
            let mut coef = std::vec![0i32; pairs.max(1) * pm];
            for w in coef.iter_mut() {
                let r = next();
                let lo = (r % 65535) as i32 - 32767;
                let hi = ((r >> 20) % 65535) as i32 - 32767;
                *w = pair(lo, hi);
            }
            let mut rows = [[0i32; MAX_PAIRS]; 3];
            for row in rows.iter_mut() {
                for b in row.iter_mut().take(pairs) {
                    let r = next();
                    *b = pair(
                        (r % 65535) as i32 - 32767,
                        ((r >> 24) % 65535) as i32 - 32767,
                    );
                }
            }
            for shift in [0u32, 1, 9, 30] {
                for first in [0, LANES] {
                    let mean = [next() as i32, -5, 1 << 20];
                    let expect = portable_block(&coef, pm, first, pairs, &rows, mean, shift);
                    assert_eq!(
                        block(&coef, pm, first, pairs, &rows, mean, shift),
                        expect,
                        "pairs {pairs} shift {shift}"
                    );
                    let grid = ([-1.5e3, 0.25, 7.0], 3.1e-4);
                    let f = block_f32(&coef, pm, first, pairs, &rows, mean, shift, grid);
                    let e = to_f32(&expect, grid.0, grid.1);
                    for (f, e) in f.iter().flatten().zip(e.iter().flatten()) {
                        assert_eq!(f.to_bits(), e.to_bits());
                    }
                }
            }
        }
    }

    #[test]
    fn madd_is_exact_at_the_limits() {
        let m = 32767;
        assert_eq!(madd(pair(m, m), pair(m, m)), 2 * m * m);
        assert_eq!(madd(pair(-m, m), pair(m, -m)), -2 * m * m);
        assert_eq!(madd(pair(3, -2), pair(-4, 5)), -22);
    }
}
