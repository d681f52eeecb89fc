//! Integer-only adaptive binary range coding (the LZMA range coder) and the
//! binarisations built on it.
//!
//! Every model is written once, generically over [`BitCoder`]: the encoder's
//! range encoder passes the value and writes it, the [`RangeDecoder`] ignores
//! the value it is given and returns what it decodes. So the encoder and the
//! decoder cannot disagree on a binarisation or on a context update.

/// Bits of precision of a [`BitModel`] probability.
pub const PROB_BITS: u32 = 15;
const PROB_ONE: u32 = 1 << PROB_BITS;
/// The slowest adaptation rate (shift) a [`BitModel`] reaches.
pub const MAX_SHIFT: u32 = 6;
const TOP: u32 = 1 << 24;

/// An adaptive estimate of the probability that a bit is 0.
///
/// The adaptation shift starts at 1 and grows to [`MAX_SHIFT`] as
/// `floor(log2(n + 2))` after `n` coded bits, so that a fresh context learns
/// quickly and a busy one settles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BitModel {
    p0: u16,
    count: u8,
}

impl Default for BitModel {
    fn default() -> Self {
        Self::new()
    }
}

impl BitModel {
    /// Probability one half.
    pub const fn new() -> Self {
        BitModel {
            p0: (PROB_ONE / 2) as u16,
            count: 0,
        }
    }

    /// The probability of a 0, in units of 2^-15, in 1..=32767.
    pub fn p0(&self) -> u32 {
        u32::from(self.p0)
    }

    /// The model as one word: `p0 | count << 16`.
    #[inline(always)]
    pub const fn to_word(self) -> i32 {
        self.p0 as i32 | (self.count as i32) << 16
    }

    /// The model stored by [`BitModel::to_word`]. Any word gives a model
    /// that codes without overflow (`p0` masked to 15 bits, the count to 6).
    #[inline(always)]
    pub fn from_word(w: i32) -> BitModel {
        BitModel {
            p0: (w & 0x7fff) as u16,
            count: ((w >> 16) & 0x3f) as u8,
        }
    }

    /// Learns from one coded bit.
    pub fn update(&mut self, bit: u32) {
        let m = PackedBit {
            p0: u32::from(self.p0),
            count: u32::from(self.count),
        }
        .adapted(bit);
        self.p0 = m.p0 as u16;
        self.count = m.count as u8;
    }
}

/// A [`BitModel`] read straight from its word ([`BitModel::to_word`]):
/// the one adaptation rule, which both range coders apply to the models
/// they keep as words without taking them apart through memory.
#[derive(Debug, Clone, Copy)]
pub struct PackedBit {
    p0: u32,
    count: u32,
}

impl PackedBit {
    /// The model word `w` holds (as [`BitModel::from_word`] reads it).
    #[inline(always)]
    pub fn of(w: i32) -> PackedBit {
        let w = w as u32;
        PackedBit {
            p0: w & (PROB_ONE - 1),
            count: (w >> 16) & 0x3f,
        }
    }

    /// The probability of a 0, in units of 2^-15.
    #[inline(always)]
    pub fn p0(self) -> u32 {
        self.p0
    }

    /// The model after coding `bit`: the probability moves toward it by a
    /// shift of `min(floor(log2(count + 2)), MAX_SHIFT)`, the count grows
    /// to at most 62.
    #[inline(always)]
    pub fn adapted(self, bit: u32) -> PackedBit {
        let (p, n) = (self.p0, self.count);
        let shift = (31 - (n + 2).leading_zeros()).min(MAX_SHIFT);
        let p = if bit == 0 {
            p + ((PROB_ONE - p) >> shift)
        } else {
            p - (p >> shift)
        };
        PackedBit {
            p0: p,
            count: n + u32::from(n < 62),
        }
    }

    /// The model as its word.
    #[inline(always)]
    pub fn word(self) -> i32 {
        (self.p0 | self.count << 16) as i32
    }
}

/// One direction of range coding: the encoder writes the given bit, the
/// decoder returns the decoded one and ignores the argument.
pub trait BitCoder {
    /// True for the decoder, which ignores the values it is given: a shared
    /// coding function may skip computing them (so that their cost does not
    /// depend on what the optimiser can prove).
    const DECODES: bool = false;
    /// Codes one bit with an adaptive model, which is updated.
    fn bit(&mut self, model: &mut BitModel, bit: u32) -> u32;
    /// Codes one bit with the adaptive model kept as `word`
    /// ([`BitModel::to_word`]), which is updated: [`BitCoder::bit`] on the
    /// model the word holds.
    #[inline(always)]
    fn bit_word(&mut self, word: &mut i32, bit: u32) -> u32 {
        let mut m = BitModel::from_word(*word);
        let b = self.bit(&mut m, bit);
        *word = m.to_word();
        b
    }
    /// Codes `value` in `0..n` with equal probabilities, `1 <= n <= 65536`.
    fn uniform16(&mut self, value: u32, n: u32) -> u32;
    /// Marks the stream as corrupt (a decoded value outside its range).
    /// The encoder never calls it with valid input.
    fn corrupt(&mut self);
}

/// Codes `value` in `0..n` (`n >= 1`) with equal probabilities: exactly
/// `log2(n)` bits.
pub fn code_uniform<C: BitCoder>(c: &mut C, value: u32, n: u32) -> u32 {
    if n <= 1 {
        return 0;
    }
    if n <= 1 << 16 {
        return c.uniform16(value, n);
    }
    // High part first, then the low 16 bits within what is left.
    let hi_n = ((n - 1) >> 16) + 1;
    let hi = c.uniform16(value >> 16, hi_n);
    let lo_n = (n - (hi << 16)).min(1 << 16);
    let lo = c.uniform16(value & 0xFFFF, lo_n);
    (hi << 16) | lo
}

/// Codes `bits <= 32` raw bits.
pub fn code_raw<C: BitCoder>(c: &mut C, value: u32, bits: u32) -> u32 {
    if bits == 0 {
        return 0;
    }
    let value = if bits >= 32 {
        value
    } else {
        value & ((1 << bits) - 1)
    };
    if bits <= 16 {
        c.uniform16(value, 1 << bits)
    } else {
        let hi = c.uniform16(value >> 16, 1 << (bits - 16));
        let lo = c.uniform16(value & 0xFFFF, 1 << 16);
        (hi << 16) | lo
    }
}

/// Where the adaptive bits of a [`UIntModel`] or [`SIntModel`] are kept: in
/// the model's own arrays, or as one `i32` word per bit in a slice (the
/// decoder's working memory, [`WordModel`]). Both codings go through the
/// same functions ([`code_uint_in`], [`code_sint_in`]), so they cannot
/// differ.
pub trait BitStore {
    /// Codes one bit with adaptive bit number `i` of the model.
    fn bit<C: BitCoder>(&mut self, c: &mut C, i: usize, bit: u32) -> u32;
}

/// Adaptive bits of a [`UIntModel`]: `len[0..31]`, then `mant[l][node]` at
/// `31 + 3 l + node`.
pub const UINT_BITS: usize = 31 + 3 * 32;
/// Adaptive bits of a [`SIntModel`]: the magnitude's, then the sign at
/// [`UINT_BITS`].
pub const SINT_BITS: usize = UINT_BITS + 1;

/// Codes `value` with the UInt model whose bits are in `s` (adaptive
/// Exp-Golomb, FORMAT.md section 3).
#[inline(always)]
pub fn code_uint_in<C: BitCoder, S: BitStore + ?Sized>(c: &mut C, s: &mut S, value: u32) -> u32 {
    let u = value.wrapping_add(1).max(1);
    let len = 32 - u.leading_zeros(); // 1..=32
    let mut l = 1u32;
    while l < 32 {
        if s.bit(c, (l - 1) as usize, (len > l) as u32) == 0 {
            break;
        }
        l += 1;
    }
    let ctx = 31 + 3 * (l - 1) as usize;
    let rest = l - 1; // bits below the leading one
    let mut out = 1u32;
    let modelled = rest.min(2);
    let mut node = 0usize;
    for i in 0..modelled {
        let bit = (u >> (rest - 1 - i)) & 1;
        let b = s.bit(c, ctx + node, bit);
        node = 1 + b as usize;
        out = (out << 1) | b;
    }
    let raw = rest - modelled;
    let low = code_raw(c, u, raw);
    let out = if raw == 0 { out } else { (out << raw) | low };
    out - 1
}

/// Codes `value` with the SInt model whose bits are in `s`: the magnitude,
/// then a sign bit (bit [`UINT_BITS`]).
#[inline(always)]
pub fn code_sint_in<C: BitCoder, S: BitStore + ?Sized>(c: &mut C, s: &mut S, value: i32) -> i32 {
    let m = code_uint_in(c, s, value.unsigned_abs());
    if m == 0 {
        return 0;
    }
    if m > 1 << 31 {
        c.corrupt();
        return 0;
    }
    let negative = s.bit(c, UINT_BITS, (value < 0) as u32);
    if negative != 0 {
        (m as i32).wrapping_neg()
    } else if m == 1 << 31 {
        c.corrupt();
        0
    } else {
        m as i32
    }
}

/// Adaptive Exp-Golomb code for unsigned integers up to `u32::MAX - 1`:
/// the bit length `L` of `value + 1` in adaptive unary, then the two bits
/// below its leading one with contexts per `L`, then the rest raw.
#[derive(Debug, Clone, Copy)]
pub struct UIntModel {
    len: [BitModel; 31],
    mant: [[BitModel; 3]; 32],
}

impl Default for UIntModel {
    fn default() -> Self {
        Self::new()
    }
}

impl BitStore for UIntModel {
    #[inline(always)]
    fn bit<C: BitCoder>(&mut self, c: &mut C, i: usize, bit: u32) -> u32 {
        let m = if i < 31 {
            &mut self.len[i]
        } else {
            &mut self.mant[(i - 31) / 3][(i - 31) % 3]
        };
        c.bit(m, bit)
    }
}

impl UIntModel {
    /// A fresh model.
    pub const fn new() -> Self {
        UIntModel {
            len: [BitModel::new(); 31],
            mant: [[BitModel::new(); 3]; 32],
        }
    }

    /// Codes `value` (encoder) or decodes one (decoder).
    pub fn code<C: BitCoder>(&mut self, c: &mut C, value: u32) -> u32 {
        code_uint_in(c, self, value)
    }
}

/// Signed integers: the magnitude with a [`UIntModel`], then a sign bit.
#[derive(Debug, Clone, Copy, Default)]
pub struct SIntModel {
    magnitude: UIntModel,
    sign: BitModel,
}

impl BitStore for SIntModel {
    #[inline(always)]
    fn bit<C: BitCoder>(&mut self, c: &mut C, i: usize, bit: u32) -> u32 {
        if i == UINT_BITS {
            c.bit(&mut self.sign, bit)
        } else {
            self.magnitude.bit(c, i, bit)
        }
    }
}

impl SIntModel {
    /// A fresh model.
    pub const fn new() -> Self {
        SIntModel {
            magnitude: UIntModel::new(),
            sign: BitModel::new(),
        }
    }

    /// Codes `value` (encoder) or decodes one (decoder).
    pub fn code<C: BitCoder>(&mut self, c: &mut C, value: i32) -> i32 {
        code_sint_in(c, self, value)
    }
}

/// A model kept as one `i32` word per adaptive bit ([`BitModel::to_word`]):
/// a UInt model takes [`UINT_BITS`] words, a SInt model [`SINT_BITS`]. The
/// decoder keeps its large model tables so, in its working memory.
pub struct WordModel<'a>(pub &'a mut [i32]);

impl BitStore for WordModel<'_> {
    #[inline(always)]
    fn bit<C: BitCoder>(&mut self, c: &mut C, i: usize, bit: u32) -> u32 {
        c.bit_word(&mut self.0[i], bit)
    }
}

/// The words of one SInt model ([`SINT_BITS`] of them, [`WordModel`]'s
/// layout) as a fixed-size table: the bit index is masked into the table
/// (every index a SInt coding uses is below [`SINT_BITS`], a power of two),
/// so no bit of a residual pays a bounds check.
pub struct SIntWords<'a>(pub &'a mut [i32; SINT_BITS]);

impl<'a> SIntWords<'a> {
    /// Model `ctx` of a table of SInt models laid end to end, or `None` past
    /// its end.
    #[inline(always)]
    pub fn of(table: &'a mut [i32], ctx: usize) -> Option<Self> {
        let start = ctx.checked_mul(SINT_BITS)?;
        let words = table.get_mut(start..start.checked_add(SINT_BITS)?)?;
        words.try_into().ok().map(SIntWords)
    }
}

impl BitStore for SIntWords<'_> {
    #[inline(always)]
    fn bit<C: BitCoder>(&mut self, c: &mut C, i: usize, bit: u32) -> u32 {
        c.bit_word(&mut self.0[i % SINT_BITS], bit)
    }
}

const _: () = assert!(SINT_BITS.is_power_of_two());

/// Resets `words` to fresh models (every adaptive bit at probability one
/// half).
pub fn fresh_words(words: &mut [i32]) {
    words.fill(BitModel::new().to_word());
}

/// Residual magnitude buckets of a context ([`RecentMagnitudes`]).
pub const MAGNITUDE_BUCKETS: usize = 6;

/// The residual context of formats 4 and later: the magnitude of the two
/// residuals just coded in the same run (a series' axis along time, a
/// vertex's components), `m = |r(i-1)| + |r(i-2)|`, with `m = 0` before the
/// first residual and `m = 2 |r(0)|` before the second. Its bucket is the
/// bit length of `m`, at most 5: `0`, `1`, `2..=3`, `4..=7`, `8..=15`,
/// `16..` (FORMAT.md section 3).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RecentMagnitudes {
    last: u32,
    before: u32,
}

impl RecentMagnitudes {
    /// At the start of a run: `m = 0`.
    pub const fn new() -> Self {
        RecentMagnitudes { last: 0, before: 0 }
    }

    /// The bucket of `m`, in `0..MAGNITUDE_BUCKETS`.
    #[inline(always)]
    pub fn bucket(&self) -> usize {
        let m = u64::from(self.last) + u64::from(self.before);
        ((64 - m.leading_zeros()) as usize).min(MAGNITUDE_BUCKETS - 1)
    }

    /// Learns the residual just coded. The first of a run stands for both
    /// (so that `m = 2 |r(0)|` next).
    #[inline(always)]
    pub fn push(&mut self, first: bool, residual: i32) {
        let r = residual.unsigned_abs();
        self.before = if first { r } else { self.last };
        self.last = r;
    }
}

/// The decoding side of the range coder, over one chunk's bytes.
///
/// Reading past the end feeds zeros and marks the stream corrupt;
/// [`RangeDecoder::finish`] reports that, a decoded value out of range, and
/// bytes left over.
#[derive(Debug)]
pub struct RangeDecoder<'a> {
    data: &'a [u8],
    pos: usize,
    range: u32,
    code: u32,
    corrupt: bool,
}

impl<'a> RangeDecoder<'a> {
    /// Starts decoding `data` (which begins with the encoder's zero byte).
    pub fn new(data: &'a [u8]) -> Self {
        let mut d = RangeDecoder {
            data,
            pos: 0,
            range: u32::MAX,
            code: 0,
            corrupt: false,
        };
        if d.next_byte() != 0 {
            d.corrupt = true;
        }
        for _ in 0..4 {
            d.code = (d.code << 8) | u32::from(d.next_byte());
        }
        d
    }

    fn next_byte(&mut self) -> u8 {
        match self.data.get(self.pos) {
            Some(&b) => {
                self.pos += 1;
                b
            }
            None => {
                self.corrupt = true;
                0
            }
        }
    }

    fn normalize(&mut self) {
        while self.range < TOP {
            self.range <<= 8;
            self.code = (self.code << 8) | u32::from(self.next_byte());
        }
    }

    /// True once the stream is known to be corrupt or overrun.
    pub fn is_corrupt(&self) -> bool {
        self.corrupt
    }

    /// Ends decoding: the stream must be intact and fully consumed.
    /// Returns `false` if it is not.
    pub fn finish(&self) -> bool {
        !self.corrupt && self.pos == self.data.len()
    }
}

impl<'a> BitCoder for RangeDecoder<'a> {
    const DECODES: bool = true;

    fn bit(&mut self, model: &mut BitModel, _bit: u32) -> u32 {
        let bound = (self.range >> PROB_BITS) * model.p0();
        let bit = if self.code < bound {
            self.range = bound;
            0
        } else {
            self.code -= bound;
            self.range -= bound;
            1
        };
        model.update(bit);
        self.normalize();
        bit
    }

    /// [`BitModel::update`] on the word itself, without building the model
    /// (the same probabilities and counts: `p0` in the low 15 bits, the count
    /// in bits 16..22).
    #[inline(always)]
    fn bit_word(&mut self, word: &mut i32, _bit: u32) -> u32 {
        let m = PackedBit::of(*word);
        let bound = (self.range >> PROB_BITS) * m.p0();
        // Each branch adapts with its constant bit (one branch, as before
        // the rule was shared).
        let bit = if self.code < bound {
            self.range = bound;
            *word = m.adapted(0).word();
            0
        } else {
            self.code -= bound;
            self.range -= bound;
            *word = m.adapted(1).word();
            1
        };
        self.normalize();
        bit
    }

    fn uniform16(&mut self, _value: u32, n: u32) -> u32 {
        let n = n.clamp(1, 1 << 16);
        let r = self.range / n;
        let mut v = self.code / r;
        if v >= n {
            self.corrupt = true;
            v = n - 1;
        }
        self.code -= v * r;
        self.range = r;
        self.normalize();
        v
    }

    fn corrupt(&mut self) {
        self.corrupt = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The worked example of FORMAT.md section 3 (*Recent magnitude*).
    #[test]
    fn recent_magnitude_buckets_follow_the_example() {
        let mut recent = RecentMagnitudes::new();
        let mut buckets = [0usize; 6];
        for (i, &r) in [0, -3, 1, 0, 20].iter().enumerate() {
            buckets[i] = recent.bucket();
            recent.push(i == 0, r);
        }
        buckets[5] = recent.bucket();
        assert_eq!(buckets, [0, 0, 2, 3, 1, 5]);
        // The first residual stands for both: m = 2 |r(0)|.
        let mut recent = RecentMagnitudes::new();
        recent.push(true, -4);
        assert_eq!(recent.bucket(), 4); // m = 8
                                        // Extreme magnitudes do not overflow.
        recent.push(false, i32::MIN);
        recent.push(false, i32::MIN);
        assert_eq!(recent.bucket(), MAGNITUDE_BUCKETS - 1);
    }

    /// The decoder's word update ([`RangeDecoder::bit_word`]) decodes the
    /// same bits and leaves the same words as the model it stands for, from
    /// any word (valid or not).
    #[test]
    fn word_coding_is_the_model_coding() {
        let data: [u8; 64] = core::array::from_fn(|i| if i == 0 { 0 } else { (i * 37 + 11) as u8 });
        let mut a = RangeDecoder::new(&data);
        let mut b = RangeDecoder::new(&data);
        let mut words = [
            BitModel::new().to_word(),
            0,
            -1,
            0x3f_7fff,
            0x0040_0001,
            12345,
        ];
        let mut models = words.map(BitModel::from_word);
        for i in 0..400 {
            let j = i % words.len();
            let x = a.bit_word(&mut words[j], 0);
            let y = b.bit(&mut models[j], 0);
            assert_eq!(x, y, "bit {i}");
            assert_eq!(BitModel::from_word(words[j]), models[j], "bit {i}");
            assert_eq!(words[j], models[j].to_word(), "bit {i}");
        }
        assert_eq!((a.range, a.code, a.pos), (b.range, b.code, b.pos));
    }

    /// A model survives its word form, and any word decodes to a usable
    /// model.
    #[test]
    fn bit_models_round_trip_through_words() {
        let mut m = BitModel::new();
        for bit in [0, 0, 1, 0, 1, 1, 1, 0, 0, 0, 0, 0] {
            m.update(bit);
            assert_eq!(BitModel::from_word(m.to_word()), m);
        }
        for w in [0, -1, i32::MIN, i32::MAX, 0x7fff_0000] {
            let m = BitModel::from_word(w);
            assert!(m.p0() < 1 << PROB_BITS);
        }
    }
}
