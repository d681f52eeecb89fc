//! The bit-packed basis rows (FORMAT.md section 7): each basis column in as
//! many bits as its largest value needs, a cluster's columns side by side in
//! rows, so that one frame's row of a cluster is a few adjacent words. The
//! widths fix the header's `basis_words`, which the encoder computes with
//! [`value_width`] and [`packed_words`] as the decoder does.

/// Bits of the two's-complement column that holds `values` (1 to 32): the
/// smallest `w` with `-2^(w-1) <= v < 2^(w-1)` for every value.
pub fn value_width(values: impl Iterator<Item = i32>) -> u32 {
    let most = values.fold(0u32, |m, v| m.max(if v < 0 { !v as u32 } else { v as u32 }));
    33 - most.leading_zeros()
}

/// Words of `rows` bit-packed rows of `row_bits` bits each.
pub fn packed_words(rows: usize, row_bits: usize) -> usize {
    (rows * row_bits + 31) / 32
}

/// Writes `value` (which must fit `width` bits) at bit `bit` of the
/// bit-packed words `words`, which start zeroed.
pub fn pack(words: &mut [i32], bit: usize, width: u32, value: i32) {
    let (word, offset) = (bit / 32, (bit % 32) as u32);
    let raw = (value as u32) & (u32::MAX >> (32 - width));
    words[word] |= (raw << offset) as i32;
    if offset + width > 32 {
        words[word + 1] |= (raw >> (32 - offset)) as i32;
    }
}

/// Reads the `width`-bit value at bit `bit` of bit-packed words.
#[inline]
pub fn unpack(words: &[i32], bit: usize, width: u32) -> i32 {
    let (word, offset) = (bit / 32, (bit % 32) as u32);
    let mut raw = (words[word] as u32) >> offset;
    if offset + width > 32 {
        raw |= (words[word + 1] as u32) << (32 - offset);
    }
    // Sign-extend the low `width` bits.
    ((raw << (32 - width)) as i32) >> (32 - width)
}
