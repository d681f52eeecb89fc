//! The per-frame reconstruction kernel: [`LANES`] vertices of one cluster at
//! a time, `mean + (sum_k C_k * B_k + 2^(S-1)) >> S` per axis.
//!
//! Coefficients are stored as 16-bit pairs, one 32-bit word per vertex and
//! pair of components (`C_2p` in the low half, `C_2p+1` in the high half),
//! block-major within a cluster ([`coef_word`]): each block of [`LANES`]
//! slots holds its pairs one after the other, `LANES` words each, so a
//! kernel step reads one contiguous run of words. A frame's basis row is
//! laid out the same way, one word per pair. Every product of two 16-bit
//! values is exact in 32 bits and the sum wraps in two's complement, so any
//! order of summation gives the same bits: the SSE2 path (`pmaddwd`, through
//! the safe wrappers of `safe_arch`), the wasm32 SIMD128 path
//! (`i32x4.dot_i16x8_s`, with `-C target-feature=+simd128`) and the portable
//! path agree exactly, which the conformance vectors check across targets.
//!
//! [`crate::codec::reconstruction::reconstruct`] is the same sum for one
//! coordinate.

use crate::codec::format::limits::MAX_BASIS;

/// Vertices per kernel step: each cluster's vertices are padded to a
/// multiple of this many slots.
pub const LANES: usize = 8;

/// Most pairs of components in one cluster (`MAX_BASIS / 2`).
pub const MAX_PAIRS: usize = (MAX_BASIS as usize + 1) / 2;

/// Pairs of components that a small basis has at most: a file whose
/// largest basis has at most `2 * FEW_PAIRS` vectors (most files) decodes
/// with basis rows of this size, which a frame zeroes in a few stores,
/// instead of [`MAX_PAIRS`] (6 kB a frame).
pub const FEW_PAIRS: usize = 32;

/// Where pair `p` of slot `slot` lies among the coefficient words of a
/// cluster with `pairs` pairs per slot (its basis size, halved up): block
/// after block of `LANES` slots, and within a block pair after pair.
#[inline(always)]
pub fn coef_word(pairs: usize, p: usize, slot: usize) -> usize {
    (slot / LANES) * (pairs * LANES) + p * LANES + slot % LANES
}

/// `lo(a) * lo(b) + hi(a) * hi(b)` of two words of 16-bit pairs.
// With a SIMD kernel only the tests call the portable definitions.
#[cfg_attr(
    any(
        all(feature = "simd", target_arch = "x86_64"),
        all(target_arch = "wasm32", target_feature = "simd128")
    ),
    allow(dead_code)
)]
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

/// Component `k`'s half of a pair word (the low half for even `k`).
#[inline(always)]
pub fn half(word: i32, k: usize) -> i32 {
    if k % 2 == 0 {
        i32::from(word as i16)
    } else {
        word >> 16
    }
}

/// One kernel step: a block of `LANES` slots of a cluster, whose first
/// `pairs` coefficient pairs (`pairs` the length of the rows) are `coef`'s
/// first `pairs * LANES` words, in the frame whose basis rows are `rows`.
#[derive(Clone, Copy)]
pub struct Block<'a> {
    /// The block's coefficient pair words, `LANES` per pair ([`coef_word`]),
    /// and anything after them.
    pub coef: &'a [i32],
    /// The frame's basis rows of the cluster, per axis, as 16-bit pairs:
    /// one word per pair of components in use (the level of detail).
    pub rows: [&'a [i32]; 3],
    /// The cluster's mean in this frame.
    pub mean: [i32; 3],
    /// The cluster's reconstruction shift.
    pub shift: u32,
}

impl<'a> Block<'a> {
    /// The coefficient words in use (`LANES` per pair) and the basis rows,
    /// per axis, all of one length: the pairs in use.
    #[inline(always)]
    pub fn words(&self) -> (&'a [i32], [&'a [i32]; 3]) {
        let [x, y, z] = self.rows;
        let n = x.len().min(y.len()).min(z.len());
        (&self.coef[..n * LANES], [&x[..n], &y[..n], &z[..n]])
    }

    /// The grid positions of the block's slots, per axis.
    #[inline]
    pub fn grid(&self) -> [[i32; LANES]; 3] {
        #[cfg(all(feature = "simd", target_arch = "x86_64"))]
        {
            sse2::lanes(sse2::grid(self))
        }
        #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
        {
            simd128::lanes(simd128::grid(self), simd128::i32s)
        }
        #[cfg(not(any(
            all(feature = "simd", target_arch = "x86_64"),
            all(target_arch = "wasm32", target_feature = "simd128")
        )))]
        {
            self.portable_grid()
        }
    }

    /// [`Block::grid`] as `f32` positions ([`to_f32`]), fused where the
    /// kernel is SIMD.
    #[cfg_attr(
        any(
            all(feature = "simd", target_arch = "x86_64"),
            all(target_arch = "wasm32", target_feature = "simd128")
        ),
        allow(dead_code)
    )]
    #[inline]
    pub fn f32(&self, grid: ([f32; 3], f32)) -> [[f32; LANES]; 3] {
        #[cfg(all(feature = "simd", target_arch = "x86_64"))]
        {
            sse2::lanes(sse2::positions(self, grid))
        }
        #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
        {
            simd128::lanes(simd128::positions(self, grid), simd128::f32s)
        }
        #[cfg(not(any(
            all(feature = "simd", target_arch = "x86_64"),
            all(target_arch = "wasm32", target_feature = "simd128")
        )))]
        {
            to_f32(&self.portable_grid(), grid.0, grid.1)
        }
    }

    /// [`Block::f32`] written to `out` at the output indices `slots` (as
    /// many as the block has vertices, at most `LANES`): where they are
    /// consecutive, the SSE2 kernel interleaves x, y, z in registers and
    /// stores whole vectors.
    #[inline]
    pub fn write_f32(&self, out: &mut [[f32; 3]], slots: &[i32], grid: ([f32; 3], f32)) {
        #[cfg(all(feature = "simd", target_arch = "x86_64"))]
        {
            sse2::write_f32(self, out, slots, grid)
        }
        #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
        {
            simd128::write_f32(self, out, slots, grid)
        }
        #[cfg(not(any(
            all(feature = "simd", target_arch = "x86_64"),
            all(target_arch = "wasm32", target_feature = "simd128")
        )))]
        {
            scatter(out, slots, &self.f32(grid))
        }
    }

    /// The portable kernel, the definition the SIMD paths must match.
    #[cfg_attr(
        any(
            all(feature = "simd", target_arch = "x86_64"),
            all(target_arch = "wasm32", target_feature = "simd128")
        ),
        allow(dead_code)
    )]
    pub fn portable_grid(&self) -> [[i32; LANES]; 3] {
        let mut acc = [[0i32; LANES]; 3];
        let (words, rows) = self.words();
        for (p, words) in words.chunks_exact(LANES).enumerate() {
            for (axis, acc) in acc.iter_mut().enumerate() {
                let b = rows[axis][p];
                for (a, &w) in acc.iter_mut().zip(words) {
                    *a = a.wrapping_add(madd(w, b));
                }
            }
        }
        let round = ((1u32 << self.shift) >> 1) as i32;
        for (axis, acc) in acc.iter_mut().enumerate() {
            for a in acc.iter_mut() {
                *a = self.mean[axis].wrapping_add(a.wrapping_add(round) >> self.shift);
            }
        }
        acc
    }
}

/// Writes a block of positions (per axis) to the output indices `slots`:
/// with plain stores when they are consecutive, else one by one.
#[inline(always)]
pub fn scatter<T: Copy>(out: &mut [[T; 3]], slots: &[i32], p: &[[T; LANES]; 3]) {
    if let Some(dst) = consecutive(out, slots) {
        for (j, d) in dst.iter_mut().enumerate() {
            *d = [p[0][j], p[1][j], p[2][j]];
        }
        return;
    }
    for (j, &o) in slots.iter().enumerate() {
        out[o as usize] = [p[0][j], p[1][j], p[2][j]];
    }
}

/// The `LANES` outputs at `slots` when they are a full, consecutive block.
#[inline(always)]
fn consecutive<'o, T>(out: &'o mut [[T; 3]], slots: &[i32]) -> Option<&'o mut [[T; 3]; LANES]> {
    let first = *slots.first()? as usize;
    if slots.len() != LANES || slots[LANES - 1] as usize != first + LANES - 1 {
        return None;
    }
    out.get_mut(first..first + LANES)?.try_into().ok()
}

/// Stores four vertices given as three vectors of consecutive xyz triples
/// (`x0 y0 z0 x1`, `y1 z1 x2 y2`, `z2 x3 y3 z3`: what the SIMD kernels'
/// `interleave` makes of three axis vectors) to `d[0..4]`.
#[cfg(any(
    all(feature = "simd", target_arch = "x86_64"),
    all(target_arch = "wasm32", target_feature = "simd128")
))]
#[inline(always)]
fn store_triples(d: &mut [[f32; 3]], [a, b, c]: [[f32; 4]; 3]) {
    d[0] = [a[0], a[1], a[2]];
    d[1] = [a[3], b[0], b[1]];
    d[2] = [b[2], b[3], c[0]];
    d[3] = [c[1], c[2], c[3]];
}

/// Grid positions as `origin + step * grid` in `f32`, exactly as
/// [`crate::Info::grid_to_f32`] computes them (one rounding for the
/// conversion, one for the product, one for the sum).
#[cfg_attr(
    any(
        all(feature = "simd", target_arch = "x86_64"),
        all(target_arch = "wasm32", target_feature = "simd128")
    ),
    allow(dead_code)
)]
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

#[cfg(all(feature = "simd", target_arch = "x86_64"))]
mod sse2 {
    use super::{Block, LANES};
    use safe_arch::*;

    /// The sums of [`Block::portable_grid`] with `pmaddwd`, eight slots as
    /// two vectors per axis (x of slots 0-3, x of 4-7, y, y, z, z), shifted
    /// and offset by the mean.
    #[inline(always)]
    pub fn grid(b: &Block<'_>) -> [m128i; 6] {
        let mut acc = [zeroed_m128i(); 6];
        let (words, [rx, ry, rz]) = b.words();
        let rows = rx.iter().zip(ry).zip(rz);
        for (w, ((&x, &y), &z)) in words.chunks_exact(LANES).zip(rows) {
            let c0 = m128i::from([w[0], w[1], w[2], w[3]]);
            let c1 = m128i::from([w[4], w[5], w[6], w[7]]);
            for (axis, &row) in [x, y, z].iter().enumerate() {
                let r = set_splat_i32_m128i(row);
                acc[2 * axis] = add_i32_m128i(acc[2 * axis], mul_i16_horizontal_add_m128i(c0, r));
                acc[2 * axis + 1] =
                    add_i32_m128i(acc[2 * axis + 1], mul_i16_horizontal_add_m128i(c1, r));
            }
        }
        let round = set_splat_i32_m128i(((1u32 << b.shift) >> 1) as i32);
        let count = set_i32_m128i_s(b.shift as i32);
        for (i, a) in acc.iter_mut().enumerate() {
            let m = set_splat_i32_m128i(b.mean[i / 2]);
            *a = add_i32_m128i(m, shr_all_i32_m128i(add_i32_m128i(*a, round), count));
        }
        acc
    }

    /// The `f32` positions as vectors, in [`grid`]'s order: `cvtdq2ps`,
    /// `mulps`, `addps` round exactly as the scalar conversion, product and
    /// sum.
    #[inline(always)]
    pub fn positions(b: &Block<'_>, (origin, step): ([f32; 3], f32)) -> [m128; 6] {
        let g = grid(b);
        let s = set_splat_m128(step);
        let mut f = [zeroed_m128(); 6];
        for (i, (f, v)) in f.iter_mut().zip(&g).enumerate() {
            let o = set_splat_m128(origin[i / 2]);
            *f = add_m128(o, mul_m128(s, convert_to_m128_from_i32_m128i(*v)));
        }
        f
    }

    /// Six vectors in [`grid`]'s order as lanes per axis.
    #[inline(always)]
    pub fn lanes<V: Into<[T; 4]> + Copy, T: Copy + Default>(v: [V; 6]) -> [[T; LANES]; 3] {
        let mut out = [[T::default(); LANES]; 3];
        for (i, v) in v.iter().enumerate() {
            let v: [T; 4] = (*v).into();
            out[i / 2][4 * (i % 2)..4 * (i % 2) + 4].copy_from_slice(&v);
        }
        out
    }

    /// Four vertices' x, y, z as three vectors of consecutive xyz triples.
    #[inline(always)]
    fn interleave(x: m128, y: m128, z: m128) -> [[f32; 4]; 3] {
        // _MM_SHUFFLE-style masks: lanes 0, 1 from the first operand, 2, 3
        // from the second, two bits each.
        let lo = unpack_low_m128(x, y); // x0 y0 x1 y1
        let hi = unpack_high_m128(x, y); // x2 y2 x3 y3
        let u = shuffle_abi_f32_all_m128::<0b10_10_00_00>(z, lo); // z0 z0 x1 x1
        let a = shuffle_abi_f32_all_m128::<0b10_00_01_00>(lo, u); // x0 y0 z0 x1
        let v = shuffle_abi_f32_all_m128::<0b01_01_11_11>(lo, z); // y1 y1 z1 z1
        let b = shuffle_abi_f32_all_m128::<0b01_00_10_00>(v, hi); // y1 z1 x2 y2
        let w1 = shuffle_abi_f32_all_m128::<0b10_10_10_10>(z, hi); // z2 z2 x3 x3
        let w2 = shuffle_abi_f32_all_m128::<0b11_11_11_11>(hi, z); // y3 y3 z3 z3
        let c = shuffle_abi_f32_all_m128::<0b10_00_10_00>(w1, w2); // z2 x3 y3 z3
        [a.into(), b.into(), c.into()]
    }

    /// [`Block::write_f32`] on SSE2.
    #[inline]
    pub fn write_f32(b: &Block<'_>, out: &mut [[f32; 3]], slots: &[i32], grid: ([f32; 3], f32)) {
        let f = positions(b, grid);
        if let Some(dst) = super::consecutive(out, slots) {
            for half in 0..2 {
                let triples = interleave(f[half], f[2 + half], f[4 + half]);
                super::store_triples(&mut dst[4 * half..4 * half + 4], triples);
            }
            return;
        }
        super::scatter(out, slots, &lanes(f))
    }
}

/// The wasm32 SIMD128 kernel (built with `-C target-feature=+simd128`): the
/// SSE2 kernel's steps with `i32x4.dot_i16x8_s`, which, like `pmaddwd`,
/// multiplies the signed 16-bit halves exactly and adds the two products
/// with a wrapping 32-bit add, as [`madd`] does. The intrinsics of
/// `core::arch::wasm32` are safe functions, so `forbid(unsafe_code)` holds.
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
mod simd128 {
    use super::{Block, LANES};
    use core::arch::wasm32::*;

    /// The sums of [`Block::portable_grid`], eight slots as two vectors per
    /// axis (x of slots 0-3, x of 4-7, y, y, z, z), rounded, shifted
    /// (`i32x4.shr_s` is arithmetic, as `>>` on `i32`) and offset by the
    /// mean with wrapping adds.
    #[inline(always)]
    pub fn grid(b: &Block<'_>) -> [v128; 6] {
        let mut acc = [i32x4_splat(0); 6];
        let (words, [rx, ry, rz]) = b.words();
        let rows = rx.iter().zip(ry).zip(rz);
        for (w, ((&x, &y), &z)) in words.chunks_exact(LANES).zip(rows) {
            let c0 = i32x4(w[0], w[1], w[2], w[3]);
            let c1 = i32x4(w[4], w[5], w[6], w[7]);
            for (axis, &row) in [x, y, z].iter().enumerate() {
                let r = i32x4_splat(row);
                acc[2 * axis] = i32x4_add(acc[2 * axis], i32x4_dot_i16x8(c0, r));
                acc[2 * axis + 1] = i32x4_add(acc[2 * axis + 1], i32x4_dot_i16x8(c1, r));
            }
        }
        let round = i32x4_splat(((1u32 << b.shift) >> 1) as i32);
        for a in acc.iter_mut() {
            *a = i32x4_add(*a, round);
        }
        let acc = shift_right(acc, b.shift);
        let mut out = acc;
        for (i, (o, a)) in out.iter_mut().zip(&acc).enumerate() {
            *o = i32x4_add(i32x4_splat(b.mean[i / 2]), *a);
        }
        out
    }

    /// Each lane of `v` shifted right (arithmetic) by `shift`, as `>>` on
    /// `i32` (both take the amount modulo 32; the decoder's are at most 30).
    /// By a constant for each possible shift: LLVM 14's wasm backend splits
    /// a vector shift whose amount it does not see as a splat in the same
    /// block (a cluster's shift is hoisted out of the block loop) into four
    /// scalar shifts, which made the kernel 1.5 x slower on chicken; a
    /// constant amount stays one `i32x4.shr_s`.
    #[inline(always)]
    fn shift_right(v: [v128; 6], shift: u32) -> [v128; 6] {
        macro_rules! by {
            ($($s:literal)*) => {
                match shift {
                    $($s => v.map(|x| i32x4_shr(x, $s)),)*
                    _ => v.map(|x| i32x4_shr(x, shift)),
                }
            };
        }
        by!(0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30)
    }

    /// The `f32` positions in [`grid`]'s order: `f32x4.convert_i32x4_s`,
    /// `f32x4.mul` and `f32x4.add` round to nearest as the scalar
    /// conversion, product and sum do.
    #[inline(always)]
    pub fn positions(b: &Block<'_>, (origin, step): ([f32; 3], f32)) -> [v128; 6] {
        let g = grid(b);
        let s = f32x4_splat(step);
        let mut f = g;
        for (i, (f, v)) in f.iter_mut().zip(&g).enumerate() {
            let o = f32x4_splat(origin[i / 2]);
            *f = f32x4_add(o, f32x4_mul(s, f32x4_convert_i32x4(*v)));
        }
        f
    }

    /// The four `i32` lanes of a vector.
    #[inline(always)]
    pub fn i32s(v: v128) -> [i32; 4] {
        [
            i32x4_extract_lane::<0>(v),
            i32x4_extract_lane::<1>(v),
            i32x4_extract_lane::<2>(v),
            i32x4_extract_lane::<3>(v),
        ]
    }

    /// The four `f32` lanes of a vector.
    #[inline(always)]
    pub fn f32s(v: v128) -> [f32; 4] {
        [
            f32x4_extract_lane::<0>(v),
            f32x4_extract_lane::<1>(v),
            f32x4_extract_lane::<2>(v),
            f32x4_extract_lane::<3>(v),
        ]
    }

    /// Six vectors in [`grid`]'s order as lanes per axis.
    #[inline(always)]
    pub fn lanes<T: Copy + Default>(v: [v128; 6], get: fn(v128) -> [T; 4]) -> [[T; LANES]; 3] {
        let mut out = [[T::default(); LANES]; 3];
        for (i, v) in v.iter().enumerate() {
            out[i / 2][4 * (i % 2)..4 * (i % 2) + 4].copy_from_slice(&get(*v));
        }
        out
    }

    /// Four vertices' x, y, z as three vectors of consecutive xyz triples
    /// (`x0 y0 z0 x1`, `y1 z1 x2 y2`, `z2 x3 y3 z3`): a lane permutation of
    /// each axis, so that every output lane sits where its value is, then
    /// blends. Every intermediate vector is used whole (LLVM would mark an
    /// unused lane undefined and emit an `i8x16.shuffle` that V8 lowers to
    /// byte shuffles instead of one `pshufd` or `pblendw`).
    #[inline(always)]
    fn interleave(x: v128, y: v128, z: v128) -> [v128; 3] {
        let x = i32x4_shuffle::<0, 3, 2, 1>(x, x); // x0 x3 x2 x1
        let y = i32x4_shuffle::<1, 0, 3, 2>(y, y); // y1 y0 y3 y2
        let z = i32x4_shuffle::<2, 1, 0, 3>(z, z); // z2 z1 z0 z3
        let p = i32x4_shuffle::<0, 5, 2, 3>(x, y); // x0 y0 x2 x1
        let q = i32x4_shuffle::<0, 5, 2, 3>(y, z); // y1 z1 y3 y2
        let r = i32x4_shuffle::<0, 5, 2, 3>(z, x); // z2 x3 z0 z3
        [
            i32x4_shuffle::<0, 1, 6, 3>(p, r), // x0 y0 z0 x1
            i32x4_shuffle::<0, 1, 6, 3>(q, p), // y1 z1 x2 y2
            i32x4_shuffle::<0, 1, 6, 3>(r, q), // z2 x3 y3 z3
        ]
    }

    /// [`Block::write_f32`] on SIMD128.
    #[inline(always)]
    pub fn write_f32(b: &Block<'_>, out: &mut [[f32; 3]], slots: &[i32], grid: ([f32; 3], f32)) {
        let f = positions(b, grid);
        if let Some(dst) = super::consecutive(out, slots) {
            for half in 0..2 {
                let [a, b, c] = interleave(f[half], f[2 + half], f[4 + half]);
                super::store_triples(
                    &mut dst[4 * half..4 * half + 4],
                    [f32s(a), f32s(b), f32s(c)],
                );
            }
            return;
        }
        super::scatter(out, slots, &lanes(f, f32s))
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
        let slots = 2 * LANES;
        for pairs in [0usize, 1, 2, 7, 40, MAX_PAIRS] {
            let mut coef = std::vec![0i32; pairs.max(1) * slots];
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
                    let block = Block {
                        coef: &coef[coef_word(pairs, 0, first)..],
                        rows: [&rows[0][..pairs], &rows[1][..pairs], &rows[2][..pairs]],
                        mean,
                        shift,
                    };
                    let expect = block.portable_grid();
                    assert_eq!(block.grid(), expect, "pairs {pairs} shift {shift}");
                    let grid = ([-1.5e3, 0.25, 7.0], 3.1e-4);
                    let f = block.f32(grid);
                    let e = to_f32(&expect, grid.0, grid.1);
                    for (f, e) in f.iter().flatten().zip(e.iter().flatten()) {
                        assert_eq!(f.to_bits(), e.to_bits());
                    }
                    // Written to consecutive and to scattered outputs.
                    let scattered = [9, 2, 11, 4, 0, 6, 15, 8];
                    for slots in [[3, 4, 5, 6, 7, 8, 9, 10], scattered] {
                        for lanes in [LANES, 5] {
                            let mut got = [[f32::NAN; 3]; 16];
                            let mut want = got;
                            let slots = &slots[..lanes];
                            block.write_f32(&mut got, slots, grid);
                            scatter(&mut want, slots, &e);
                            assert_eq!(
                                got.iter()
                                    .flatten()
                                    .map(|x| x.to_bits())
                                    .collect::<std::vec::Vec<_>>(),
                                want.iter()
                                    .flatten()
                                    .map(|x| x.to_bits())
                                    .collect::<std::vec::Vec<_>>()
                            );
                        }
                    }
                }
            }
        }
    }

    /// Each lane of the kernel is the one reconstruction that the encoder
    /// and the exporters use, coordinate by coordinate.
    #[test]
    fn kernel_is_the_shared_reconstruction() {
        use crate::codec::reconstruction::reconstruct;
        let pairs = 3;
        let coef: std::vec::Vec<i32> = (0..pairs * LANES)
            .map(|i| pair(i as i32 * 977 - 9000, 32767 - i as i32 * 1231))
            .collect();
        let mut rows = [[0i32; MAX_PAIRS]; 3];
        for (a, row) in rows.iter_mut().enumerate() {
            for (p, b) in row.iter_mut().take(pairs).enumerate() {
                *b = pair(-32767 + (a * 7 + p) as i32 * 4099, 1 << (a + p));
            }
        }
        let block = Block {
            coef: &coef,
            rows: [&rows[0][..pairs], &rows[1][..pairs], &rows[2][..pairs]],
            mean: [5, -70_000, 1 << 24],
            shift: 13,
        };
        let grid = block.grid();
        for j in 0..LANES {
            let c: std::vec::Vec<i32> = (0..2 * pairs)
                .map(|k| half(coef[coef_word(pairs, k / 2, j)], k))
                .collect();
            for a in 0..3 {
                let b: std::vec::Vec<i32> =
                    (0..2 * pairs).map(|k| half(rows[a][k / 2], k)).collect();
                assert_eq!(grid[a][j], reconstruct(block.mean[a], &c, &b, block.shift));
            }
        }
    }

    /// The block-major coefficient layout puts each of a cluster's
    /// `pairs * slots` words in one place, a block's pairs one contiguous run.
    #[test]
    fn coef_words_are_a_block_major_bijection() {
        for pairs in [1usize, 2, 5] {
            let slots = 3 * LANES;
            let mut seen = std::vec![false; pairs * slots];
            for slot in 0..slots {
                for p in 0..pairs {
                    let w = coef_word(pairs, p, slot);
                    assert!(!seen[w], "pairs {pairs} slot {slot} pair {p}");
                    seen[w] = true;
                    let block = slot - slot % LANES;
                    assert_eq!(w, coef_word(pairs, 0, block) + p * LANES + slot % LANES);
                }
            }
            assert!(seen.iter().all(|&s| s));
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
