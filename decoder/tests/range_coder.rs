//! Known-answer tests of the range decoder and its binarisations (FORMAT.md
//! section 3) and of the CRC-32: literal bytes decode to literal values.
//!
//! The expected values come from FORMAT.md, never from the decoder: the
//! smallest cases are worked out by hand in the comments, and the longer
//! literal stream is checked against `spec`, an encoder written in this
//! file from the section's formulas (LZMA's range encoder with the same
//! models), which knows nothing of the decoder's code.

use dymesh_decoder::codec::crc::crc32;
use dymesh_decoder::codec::entropy::{
    code_raw, code_uniform, BitCoder, BitModel, RangeDecoder, SIntModel, UIntModel,
};

/// FORMAT.md section 3 from the encoding side.
mod spec {
    /// An adaptive bit model `(p0, n)`.
    #[derive(Clone, Copy, Debug)]
    pub struct Bit {
        pub p0: u32,
        n: u32,
    }

    impl Bit {
        pub const NEW: Bit = Bit { p0: 16384, n: 0 };

        /// `shift = min(6, floor(log2(n + 2)))`; bit 0: `p0 += (32768 -
        /// p0) >> shift`; bit 1: `p0 -= p0 >> shift`; `n = min(n + 1, 62)`.
        pub fn update(&mut self, bit: u32) {
            let shift = (31 - (self.n + 2).leading_zeros()).min(6);
            if bit == 0 {
                self.p0 += (32768 - self.p0) >> shift;
            } else {
                self.p0 -= self.p0 >> shift;
            }
            self.n = (self.n + 1).min(62);
        }
    }

    /// The UInt model: 31 length bits, then mantissa bits by length.
    pub struct UInt {
        len: [Bit; 31],
        mant: [[Bit; 3]; 32],
    }

    impl UInt {
        pub fn new() -> UInt {
            UInt {
                len: [Bit::NEW; 31],
                mant: [[Bit::NEW; 3]; 32],
            }
        }
    }

    /// The SInt model: a UInt for the magnitude, a bit for the sign.
    pub struct SInt {
        magnitude: UInt,
        sign: Bit,
    }

    impl SInt {
        pub fn new() -> SInt {
            SInt {
                magnitude: UInt::new(),
                sign: Bit::NEW,
            }
        }
    }

    /// LZMA's range encoder: the stream starts with the zero byte the
    /// decoder checks, then the carries resolved byte by byte.
    pub struct Encoder {
        low: u64,
        range: u32,
        cache: u8,
        pending: u64,
        out: Vec<u8>,
    }

    impl Encoder {
        pub fn new() -> Encoder {
            Encoder {
                low: 0,
                range: u32::MAX,
                cache: 0,
                pending: 1,
                out: Vec::new(),
            }
        }

        fn shift_low(&mut self) {
            if self.low < 0xFF00_0000 || self.low >= 1 << 32 {
                let carry = (self.low >> 32) as u8;
                let mut byte = self.cache;
                while self.pending > 0 {
                    self.out.push(byte.wrapping_add(carry));
                    byte = 0xFF;
                    self.pending -= 1;
                }
                self.cache = (self.low >> 24) as u8;
            }
            self.pending += 1;
            self.low = (self.low & 0x00FF_FFFF) << 8;
        }

        /// While `range < 2^24`: one byte out.
        fn normalize(&mut self) {
            while self.range < 1 << 24 {
                self.range <<= 8;
                self.shift_low();
            }
        }

        pub fn finish(mut self) -> Vec<u8> {
            for _ in 0..5 {
                self.shift_low();
            }
            self.out
        }

        /// `bound = (range >> 15) * p0`: 0 keeps the low part, 1 the high.
        pub fn bit(&mut self, m: &mut Bit, bit: u32) {
            let bound = (self.range >> 15) * m.p0;
            if bit == 0 {
                self.range = bound;
            } else {
                self.low += u64::from(bound);
                self.range -= bound;
            }
            m.update(bit);
            self.normalize();
        }

        /// `r = range / n`, the value's part is `[v r, (v + 1) r)`.
        fn uniform16(&mut self, v: u32, n: u32) {
            let r = self.range / n;
            self.low += u64::from(r) * u64::from(v);
            self.range = r;
            self.normalize();
        }

        /// A uniform value in `0..n`: nothing for `n <= 1`, a high and a low
        /// part above 65536.
        pub fn uniform(&mut self, v: u32, n: u32) {
            if n <= 1 {
            } else if n <= 1 << 16 {
                self.uniform16(v, n);
            } else {
                let high = v >> 16;
                self.uniform16(high, ((n - 1) >> 16) + 1);
                let low_n = (n - (high << 16)).min(1 << 16);
                if low_n > 1 {
                    self.uniform16(v & 0xFFFF, low_n);
                }
            }
        }

        /// `k <= 16` raw bits: a uniform value in `0..2^k`; more: the high
        /// `k - 16` bits, then the low 16.
        pub fn raw(&mut self, v: u32, k: u32) {
            if k <= 16 {
                self.uniform(v, 1 << k);
            } else {
                self.uniform(v >> 16, 1 << (k - 16));
                self.uniform(v & 0xFFFF, 1 << 16);
            }
        }

        /// `u = x + 1` of bit length `L`: `L` in unary with `len[l - 1]`,
        /// then the bits below the leading one, the first two modelled.
        pub fn uint(&mut self, m: &mut UInt, x: u32) {
            let u = u64::from(x) + 1;
            let l = 64 - u.leading_zeros();
            let mut i = 1;
            while i < 32 {
                let b = u32::from(l > i);
                self.bit(&mut m.len[i as usize - 1], b);
                if b == 0 {
                    break;
                }
                i += 1;
            }
            let rest = l - 1;
            let mut node = 0;
            for t in 0..rest.min(2) {
                let b = ((u >> (rest - 1 - t)) & 1) as u32;
                self.bit(&mut m.mant[l as usize - 1][node], b);
                node = 1 + b as usize;
            }
            let raw = rest - rest.min(2);
            self.raw((u & ((1 << raw) - 1)) as u32, raw);
        }

        /// A magnitude and a sign as the SInt model codes them (also those
        /// a decoder must refuse).
        pub fn sint_parts(&mut self, m: &mut SInt, magnitude: u32, negative: bool) {
            self.uint(&mut m.magnitude, magnitude);
            if magnitude != 0 {
                self.bit(&mut m.sign, u32::from(negative));
            }
        }

        pub fn sint(&mut self, m: &mut SInt, x: i32) {
            self.sint_parts(m, x.unsigned_abs(), x < 0);
        }
    }
}

/// One coded value of the literal stream.
#[derive(Clone, Copy, Debug)]
enum Op {
    /// `(model, bit)`: an adaptive bit with one of two models.
    Bit(usize, u32),
    /// `(n, value)`: a uniform value in `0..n`.
    Uniform(u32, u32),
    /// `(k, value)`: k raw bits.
    Raw(u32, u32),
    /// `(model, value)` with one of two UInt models.
    UInt(usize, u32),
    /// `(model, value)` with one of two SInt models.
    SInt(usize, i32),
}

use Op::*;

/// Every binarisation of section 3, including its edges: uniform `n = 1`
/// (nothing coded), `n = 65536`, `n > 65536` (two parts, and a low part of
/// one value), 0, 16, 23 and 32 raw bits, UInt lengths 1 to 32 (0, 1, 2,
/// 3: no raw bits, 6 and 7, larger with raw bits, `2^32 - 2`), SInt zero
/// (no sign bit), both signs and both ends of `i32`.
const SCRIPT: &[Op] = &[
    Bit(0, 0),
    Bit(0, 0),
    Bit(0, 1),
    Bit(1, 1),
    Bit(0, 0),
    Bit(1, 1),
    Bit(1, 0),
    Bit(0, 1),
    Uniform(7, 5),
    Uniform(1, 0),
    Uniform(65536, 65535),
    Uniform(65537, 65536),
    Uniform(100_003, 70_001),
    Uniform(2, 1),
    Raw(0, 0),
    Raw(1, 1),
    Raw(16, 0xBEEF),
    Raw(23, 0x5A_5A5A),
    Raw(32, 0xDEAD_BEEF),
    UInt(0, 0),
    UInt(0, 1),
    UInt(0, 2),
    UInt(0, 3),
    UInt(0, 6),
    UInt(0, 7),
    UInt(1, 1000),
    UInt(1, 65535),
    UInt(0, u32::MAX - 1),
    UInt(0, 0),
    SInt(0, 0),
    SInt(0, -1),
    SInt(0, 1),
    SInt(0, 7),
    SInt(0, -300),
    SInt(1, i32::MIN),
    SInt(1, i32::MAX),
    SInt(0, -1),
];

/// `SCRIPT` coded: the literal answer.
const STREAM: &[u8] = &[
    0x00, 0x5b, 0x56, 0x94, 0xff, 0x3e, 0x1c, 0xaa, 0x8a, 0x60, 0xbb, 0xa6, 0x13, 0x1b, 0xb1, 0x65,
    0x80, 0xea, 0xd8, 0x7a, 0xb9, 0x20, 0x35, 0xe2, 0x04, 0x0e, 0xfd, 0xff, 0xff, 0xff, 0xff, 0xff,
    0xff, 0xd3, 0xe6, 0x27, 0x8a, 0x1f, 0x86, 0xe3, 0xff, 0xff, 0xd3, 0x40, 0x00, 0x00, 0xb2, 0xfe,
    0x76, 0xc0, 0x00, 0x00, 0x9c, 0x17, 0x67, 0x00,
];

fn spec_encode(script: &[Op]) -> Vec<u8> {
    let mut e = spec::Encoder::new();
    let mut bits = [spec::Bit::NEW; 2];
    let mut uints = [spec::UInt::new(), spec::UInt::new()];
    let mut sints = [spec::SInt::new(), spec::SInt::new()];
    for &op in script {
        match op {
            Bit(m, b) => e.bit(&mut bits[m], b),
            Uniform(n, v) => e.uniform(v, n),
            Raw(k, v) => e.raw(v, k),
            UInt(m, v) => e.uint(&mut uints[m], v),
            SInt(m, v) => e.sint(&mut sints[m], v),
        }
    }
    e.finish()
}

#[test]
fn the_literal_stream_is_what_format_md_s_encoder_writes() {
    assert_eq!(spec_encode(SCRIPT), STREAM);
}

#[test]
fn the_literal_stream_decodes_to_the_literal_values() {
    let mut d = RangeDecoder::new(STREAM);
    let mut bits = [BitModel::new(); 2];
    let mut uints = [UIntModel::new(); 2];
    let mut sints = [SIntModel::new(); 2];
    for (i, &op) in SCRIPT.iter().enumerate() {
        let (got, want) = match op {
            Bit(m, b) => (i64::from(d.bit(&mut bits[m], 0)), i64::from(b)),
            Uniform(n, v) => (i64::from(code_uniform(&mut d, 0, n)), i64::from(v)),
            Raw(k, v) => (i64::from(code_raw(&mut d, 0, k)), i64::from(v)),
            UInt(m, v) => (i64::from(uints[m].code(&mut d, 0)), i64::from(v)),
            SInt(m, v) => (i64::from(sints[m].code(&mut d, 0)), i64::from(v)),
        };
        assert_eq!(got, want, "value {i}: {op:?}");
        assert!(!d.is_corrupt(), "value {i}: {op:?}");
    }
    assert!(d.finish());
}

/// Worked out by hand from section 3. Initialisation reads the zero byte
/// and `code` = the next four bytes big-endian, `range = 2^32 - 1`. The
/// first bit: `bound = (0xFFFFFFFF >> 15) * 16384 = 0x1FFFF * 0x4000 =
/// 0x7FFFC000`.
/// - Stream `00 00 00 00 00`: `code = 0 < bound`, bit 0; `p0 += (32768 -
///   16384) >> 1` = 24576.
/// - Stream `00 FF FF FF FF`: `code = 0xFFFFFFFF >= bound`, bit 1, `code =
///   range = 0x80003FFF`, `p0 = 16384 - 8192 = 8192`. Second bit: `bound
///   = 0x10000 * 8192 = 0x20000000 <= code`, 1, `code = range =
///   0x60003FFF`, `p0 = 8192 - 4096` (shift `floor(log2 3)` = 1) = 4096.
///   Third: `bound = 0xC000 * 4096 = 0x0C000000`, 1, `p0 = 4096 - 1024`
///   (shift 2) = 3072. `range` never fell below 2^24, so no byte was read
///   after the first five: the stream is consumed exactly.
#[test]
fn adaptive_bits_by_hand() {
    let mut d = RangeDecoder::new(&[0, 0, 0, 0, 0]);
    let mut m = BitModel::new();
    assert_eq!(d.bit(&mut m, 0), 0);
    assert_eq!(m.p0(), 24576);
    assert!(d.finish());

    let mut d = RangeDecoder::new(&[0, 0xFF, 0xFF, 0xFF, 0xFF]);
    let mut m = BitModel::new();
    let mut p0 = vec![];
    for _ in 0..3 {
        assert_eq!(d.bit(&mut m, 0), 1);
        p0.push(m.p0());
    }
    assert_eq!(p0, [8192, 4096, 3072]);
    assert!(d.finish());
}

/// Stream `00 80 00 00 00`: `code = 0x80000000`. A uniform value in 0..3:
/// `r = 0xFFFFFFFF / 3 = 0x55555555`, `v = code / r = 1`; `code = 0x2AAAAAAB`,
/// `range = 0x55555555`. A uniform value in 0..1 reads nothing; a UInt
/// from a zero `code` is 0 (its first length bit is 0), and an SInt of
/// magnitude 0 has no sign bit.
#[test]
fn uniform_values_by_hand() {
    let mut d = RangeDecoder::new(&[0, 0x80, 0, 0, 0]);
    assert_eq!(code_uniform(&mut d, 0, 3), 1);
    assert_eq!(code_uniform(&mut d, 0, 1), 0);
    assert!(d.finish());
    let mut d = RangeDecoder::new(&[0, 0, 0, 0, 0]);
    assert_eq!(UIntModel::new().code(&mut d, 0), 0);
    assert_eq!(SIntModel::new().code(&mut d, 0), 0);
    assert!(d.finish());
}

/// The adaptation of section 3: the shift is `floor(log2(n + 2))` up to 6
/// (1, 1, 2, 2, 2, 2, 3, ...), and `n` stops at 62.
#[test]
fn bit_models_adapt_as_specified() {
    // By hand: zeros from 16384 with shifts 1, 1, 2, 2.
    let mut m = BitModel::new();
    let mut seen = vec![];
    for _ in 0..4 {
        m.update(0);
        seen.push(m.p0());
    }
    assert_eq!(seen, [24576, 28672, 29696, 30464]);
    // A long pattern against the formula of `spec`.
    let mut ours = BitModel::new();
    let mut theirs = spec::Bit::NEW;
    for i in 0..1000u32 {
        let bit = u32::from(i % 7 == 3 || (i / 64) % 2 == 1);
        ours.update(bit);
        theirs.update(bit);
        assert_eq!(ours.p0(), theirs.p0, "after {} bits", i + 1);
    }
    // p0 stays within 1..=32767 however long the run.
    let mut m = BitModel::new();
    for _ in 0..200 {
        m.update(1);
    }
    assert!((1..=32767).contains(&m.p0()), "{}", m.p0());
    for _ in 0..200 {
        m.update(0);
    }
    assert!((1..=32767).contains(&m.p0()), "{}", m.p0());
}

/// Random scripts through FORMAT.md's encoder and the decoder.
#[test]
fn random_scripts_round_trip() {
    let mut x = 0x2545_F491_4F6C_DD1Du64;
    let mut next = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    for round in 0..50 {
        let script: Vec<Op> = (0..300)
            .map(|_| {
                let r = next();
                let v = (r >> 8) as u32;
                match r % 5 {
                    0 => Bit((r >> 3) as usize % 2, u32::from(r % 3 == 0)),
                    1 => {
                        let n = 1 + (v >> (v % 32)).max(1) % 200_000;
                        Uniform(n, (next() % u64::from(n)) as u32)
                    }
                    2 => {
                        let k = v % 33;
                        Raw(k, if k == 32 { v } else { v & ((1 << k) - 1) })
                    }
                    3 => UInt((r >> 3) as usize % 2, (v >> (v % 32)).min(u32::MAX - 1)),
                    _ => SInt((r >> 3) as usize % 2, (next() as i32) >> (v % 32)),
                }
            })
            .collect();
        let bytes = spec_encode(&script);
        let mut d = RangeDecoder::new(&bytes);
        let mut bits = [BitModel::new(); 2];
        let mut uints = [UIntModel::new(); 2];
        let mut sints = [SIntModel::new(); 2];
        for (i, &op) in script.iter().enumerate() {
            let ok = match op {
                Bit(m, b) => d.bit(&mut bits[m], 0) == b,
                Uniform(n, v) => code_uniform(&mut d, 0, n) == v,
                Raw(k, v) => code_raw(&mut d, 0, k) == v,
                UInt(m, v) => uints[m].code(&mut d, 0) == v,
                SInt(m, v) => sints[m].code(&mut d, 0) == v,
            };
            assert!(ok, "round {round}, value {i}: {op:?}");
        }
        assert!(d.finish(), "round {round}");
    }
}

/// What section 3 makes corrupt: a first byte other than 0, reading past
/// the end, a uniform value `>= n`, bytes left over, an SInt magnitude
/// above 2^31 or of 2^31 with a positive sign.
#[test]
fn corrupt_streams_are_reported() {
    // The first byte must be 0.
    let d = RangeDecoder::new(&[1, 0, 0, 0, 0]);
    assert!(d.is_corrupt() && !d.finish());
    // Fewer than five bytes: reading past the end.
    let d = RangeDecoder::new(&[0, 0, 0]);
    assert!(d.is_corrupt());
    // `code = 0xFFFFFFFF`, `r = 0x55555555`: `v = 3`, not below 3.
    let mut d = RangeDecoder::new(&[0, 0xFF, 0xFF, 0xFF, 0xFF]);
    code_uniform(&mut d, 0, 3);
    assert!(d.is_corrupt());
    // A byte left over.
    let d = RangeDecoder::new(&[0, 0, 0, 0, 0, 0]);
    assert!(!d.is_corrupt() && !d.finish());
    // Reading on past the end of a valid stream.
    // (Each uniform value in 0..65536 takes two bytes.)
    let mut d = RangeDecoder::new(&[0, 0, 0, 0, 0]);
    for _ in 0..8 {
        code_uniform(&mut d, 0, 1 << 16);
    }
    assert!(d.is_corrupt() && !d.finish());
    // SInt magnitudes: 2^31 negative is i32::MIN; positive, or more, is not.
    for (magnitude, negative, valid) in [
        (1u32 << 31, true, Some(i32::MIN)),
        (1 << 31, false, None),
        ((1 << 31) + 1, true, None),
        (u32::MAX - 1, false, None),
        ((1 << 31) - 1, false, Some(i32::MAX)),
    ] {
        let mut e = spec::Encoder::new();
        e.sint_parts(&mut spec::SInt::new(), magnitude, negative);
        let bytes = e.finish();
        let mut d = RangeDecoder::new(&bytes);
        let got = SIntModel::new().code(&mut d, 0);
        match valid {
            Some(v) => {
                assert_eq!(got, v);
                assert!(d.finish());
            }
            None => assert!(d.is_corrupt(), "magnitude {magnitude} negative {negative}"),
        }
    }
}

/// CRC-32/ISO-HDLC (zlib's): the check value and a few more, computed by
/// zlib.
#[test]
fn crc32_known_values() {
    assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    assert_eq!(crc32(b""), 0);
    assert_eq!(crc32(b"a"), 0xE8B7_BE43);
    assert_eq!(
        crc32(b"The quick brown fox jumps over the lazy dog"),
        0x414F_A339
    );
    let all: Vec<u8> = (0..=255).collect();
    assert_eq!(crc32(&all), 0x2905_8C73);
}

/// The encoder side's `BitCoder` is the trait the decoder implements too.
#[test]
fn the_decoder_is_a_bit_coder_that_decodes() {
    fn decodes<C: BitCoder>(_: &C) -> bool {
        C::DECODES
    }
    assert!(decodes(&RangeDecoder::new(&[0; 5])));
}
