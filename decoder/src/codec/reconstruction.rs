//! The reconstruction of a position from a cluster's mean, basis row and a
//! vertex's coefficients (FORMAT.md section 8), for one coordinate: the
//! definition that the decoder's kernel computes many vertices at a time,
//! and that the encoder and the exporters use, so that there is one
//! reconstruction.

/// One coordinate: `mean + ((sum_k coef[k] * basis_row[k]) + 2^(shift-1)) >> shift`
/// in wrapping 32-bit arithmetic (FORMAT.md section 8). With 16-bit
/// coefficients and basis values each product is exact; the sum wraps the
/// same way on every target, in any order. The decoder's kernel computes
/// the same, many vertices at a time.
#[inline]
pub fn reconstruct(mean: i32, coef: &[i32], basis_row: &[i32], shift: u32) -> i32 {
    let mut acc: i32 = 0;
    for (&c, &b) in coef.iter().zip(basis_row) {
        acc = acc.wrapping_add(c.wrapping_mul(b));
    }
    let rounding = ((1u32 << shift) >> 1) as i32;
    mean.wrapping_add(acc.wrapping_add(rounding) >> shift)
}
