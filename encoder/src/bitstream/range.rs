//! The encoding side of the decoder's range coder, and a cost counter that
//! prices coding choices without output. The models and binarisations are
//! the decoder's own (re-exported here); only the byte output lives here.

pub use dymesh_decoder::codec::entropy::{
    code_raw, code_uniform, BitCoder, BitModel, SIntModel, UIntModel,
};
use dymesh_decoder::codec::entropy::{PackedBit, PROB_BITS};

const TOP: u32 = 1 << 24;
const PROB_ONE: u32 = 1 << PROB_BITS;

/// LZMA-style range encoder producing one chunk's bytes.
#[derive(Debug, Clone)]
pub struct RangeEncoder {
    low: u64,
    range: u32,
    cache: u8,
    cache_size: u64,
    out: Vec<u8>,
}

impl Default for RangeEncoder {
    fn default() -> Self {
        Self::new()
    }
}

impl RangeEncoder {
    /// An empty encoder.
    pub fn new() -> Self {
        RangeEncoder {
            low: 0,
            range: u32::MAX,
            cache: 0,
            cache_size: 1,
            out: Vec::new(),
        }
    }

    fn shift_low(&mut self) {
        if (self.low as u32) < 0xFF00_0000 || (self.low >> 32) != 0 {
            let carry = (self.low >> 32) as u8;
            let mut temp = self.cache;
            loop {
                self.out.push(temp.wrapping_add(carry));
                temp = 0xFF;
                self.cache_size -= 1;
                if self.cache_size == 0 {
                    break;
                }
            }
            self.cache = ((self.low >> 24) & 0xFF) as u8;
        }
        self.cache_size += 1;
        self.low = (self.low & 0x00FF_FFFF) << 8;
    }

    fn normalize(&mut self) {
        while self.range < TOP {
            self.range <<= 8;
            self.shift_low();
        }
    }

    /// Flushes and returns the coded bytes.
    pub fn finish(mut self) -> Vec<u8> {
        for _ in 0..5 {
            self.shift_low();
        }
        self.out
    }

    /// Bytes written so far plus the pending ones: the size if finished now,
    /// within a few bytes.
    pub fn len_estimate(&self) -> usize {
        self.out.len() + self.cache_size as usize + 4
    }
}

impl BitCoder for RangeEncoder {
    fn bit(&mut self, model: &mut BitModel, bit: u32) -> u32 {
        let bound = (self.range >> PROB_BITS) * model.p0();
        if bit == 0 {
            self.range = bound;
        } else {
            self.low += u64::from(bound);
            self.range -= bound;
        }
        model.update(bit);
        self.normalize();
        bit
    }

    /// [`BitCoder::bit`] on the model the word holds, with
    /// [`BitModel::update`] done on the word itself (`p0` in the low 15
    /// bits, the count in bits 16..22, as [`BitModel::from_word`] reads
    /// them): the same interval and the same word, without the model taken
    /// apart and put back together through memory. Every adaptive bit of a
    /// candidate file's BASI, MEAN and COEF chunks is coded here.
    #[inline(always)]
    fn bit_word(&mut self, word: &mut i32, bit: u32) -> u32 {
        let m = PackedBit::of(*word);
        let bound = (self.range >> PROB_BITS) * m.p0();
        if bit == 0 {
            self.range = bound;
        } else {
            self.low += u64::from(bound);
            self.range -= bound;
        }
        *word = m.adapted(bit).word();
        self.normalize();
        bit
    }

    fn uniform16(&mut self, value: u32, n: u32) -> u32 {
        debug_assert!((1..=1 << 16).contains(&n) && value < n);
        // Raw bits (`code_raw`, the low bits of every large residual) are
        // coded over a power of two: a shift, the same quotient as the
        // division.
        let r = if n.is_power_of_two() {
            self.range >> n.trailing_zeros()
        } else {
            self.range / n
        };
        self.low += u64::from(r) * u64::from(value);
        self.range = r;
        self.normalize();
        value
    }

    fn corrupt(&mut self) {
        debug_assert!(false, "encoder asked to code a value outside its range");
    }
}

/// Counts the cost in bits of coding with adaptive models, without output:
/// for choosing between coding options.
#[derive(Debug, Clone, Default)]
pub struct CostCounter {
    /// Accumulated cost in 1/65536 bits.
    pub cost: u64,
}

impl CostCounter {
    /// The accumulated cost in bits.
    pub fn bits(&self) -> f64 {
        self.cost as f64 / 65536.0
    }
}

impl BitCoder for CostCounter {
    fn bit(&mut self, model: &mut BitModel, bit: u32) -> u32 {
        let p0 = model.p0() as f64 / (1u32 << PROB_BITS) as f64;
        let p = if bit == 0 { p0 } else { 1.0 - p0 };
        self.cost += (-p.log2() * 65536.0) as u64;
        model.update(bit);
        bit
    }

    fn uniform16(&mut self, value: u32, n: u32) -> u32 {
        self.cost += ((n as f64).log2() * 65536.0) as u64;
        value
    }

    fn corrupt(&mut self) {}
}

/// Prices one coding with adaptive models at their current state, without
/// learning from it: each adaptive bit costs `-log2 p` of its model as it
/// stands (to about 0.003 bits), each raw bit one. Exact for one value of
/// the decoder's binarisations, which use no adaptive bit twice per value;
/// the models are left as they were.
#[derive(Debug, Clone, Default)]
pub struct PeekCost {
    /// Accumulated cost in bits.
    pub bits: f32,
}

/// `-log2` of a probability `(8 i + 4) / 2^15`: the cost of a bit whose
/// model gives it probability `p`, at `p >> 3`.
fn cost_table() -> &'static [f32; 1 << (PROB_BITS - 3)] {
    static TABLE: std::sync::OnceLock<[f32; 1 << (PROB_BITS - 3)]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        std::array::from_fn(|i| -((8 * i + 4) as f64 / f64::from(PROB_ONE)).log2() as f32)
    })
}

impl BitCoder for PeekCost {
    fn bit(&mut self, model: &mut BitModel, bit: u32) -> u32 {
        self.bit_word(&mut model.to_word(), bit)
    }

    #[inline(always)]
    fn bit_word(&mut self, word: &mut i32, bit: u32) -> u32 {
        let p0 = PackedBit::of(*word).p0();
        let p = if bit == 0 { p0 } else { PROB_ONE - p0 };
        self.bits += cost_table()[((p >> 3) as usize).min((1 << (PROB_BITS - 3)) - 1)];
        bit
    }

    fn uniform16(&mut self, value: u32, n: u32) -> u32 {
        self.bits += if n.is_power_of_two() {
            n.trailing_zeros() as f32
        } else {
            (n as f32).log2()
        };
        value
    }

    fn corrupt(&mut self) {}
}

/// Learns a coding into the adaptive models without output or cost: the
/// models end as a [`RangeEncoder`] coding the same values leaves them.
#[derive(Debug, Clone, Copy, Default)]
pub struct Learn;

impl BitCoder for Learn {
    fn bit(&mut self, model: &mut BitModel, bit: u32) -> u32 {
        model.update(bit);
        bit
    }

    fn uniform16(&mut self, value: u32, _n: u32) -> u32 {
        value
    }

    fn corrupt(&mut self) {}
}

#[cfg(test)]
mod tests {
    use super::*;
    use dymesh_decoder::codec::entropy::RangeDecoder;

    #[test]
    fn round_trip_mixed_symbols() {
        let values: Vec<i32> = (0..5000).map(|i| ((i * 7919) % 201) - 100).collect();
        let big: Vec<u32> = (0..300)
            .map(|i| (i as u32).wrapping_mul(2_654_435_761) >> (i % 32))
            .collect();
        let mut enc = RangeEncoder::new();
        let mut m = SIntModel::new();
        let mut u = UIntModel::new();
        for &v in &values {
            m.code(&mut enc, v);
        }
        for &v in &big {
            u.code(&mut enc, v.min(u32::MAX - 1));
            code_uniform(&mut enc, v % 100_003, 100_003);
            code_raw(&mut enc, v, 23);
        }
        let bytes = enc.finish();
        let mut dec = RangeDecoder::new(&bytes);
        let mut m = SIntModel::new();
        let mut u = UIntModel::new();
        for &v in &values {
            assert_eq!(m.code(&mut dec, 0), v);
        }
        for &v in &big {
            assert_eq!(u.code(&mut dec, 0), v.min(u32::MAX - 1));
            assert_eq!(code_uniform(&mut dec, 0, 100_003), v % 100_003);
            assert_eq!(code_raw(&mut dec, 0, 23), v & ((1 << 23) - 1));
        }
        assert!(dec.finish());
    }

    /// The word path ([`RangeEncoder::bit_word`]) writes the same bytes and
    /// leaves the same words as the model it stands for, from any word
    /// (fresh, settled, or not a valid model at all; a zero probability,
    /// which no update reaches, is left out) and either bit.
    #[test]
    fn word_coding_is_the_model_coding() {
        let starts = [
            BitModel::new().to_word(),
            -1,
            0x3f_7fff,
            0x003e_0001,
            0x0040_0001,
            12345,
            0x7fff_0001,
        ];
        let mut by_word = RangeEncoder::new();
        let mut by_model = RangeEncoder::new();
        let mut words = starts;
        let mut models = starts.map(BitModel::from_word);
        let mut state = 99u64;
        for i in 0..20_000 {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let j = (state >> 40) as usize % words.len();
            // Skewed towards 0 for some words, even for others; any nonzero
            // bit value is a 1.
            let bit = match (state >> 20) % 8 {
                0 => 0,
                1 => 7,
                _ if j.is_multiple_of(2) => u32::from((state >> 33).is_multiple_of(16)),
                _ => ((state >> 33) & 1) as u32,
            };
            assert_eq!(by_word.bit_word(&mut words[j], bit), bit, "bit {i}");
            by_model.bit(&mut models[j], bit);
            assert_eq!(words[j], models[j].to_word(), "bit {i}");
            assert_eq!(
                (by_word.low, by_word.range, by_word.cache_size),
                (by_model.low, by_model.range, by_model.cache_size),
                "bit {i}"
            );
        }
        assert_eq!(by_word.finish(), by_model.finish());
    }

    #[test]
    fn skewed_bits_compress() {
        let mut enc = RangeEncoder::new();
        let mut model = BitModel::new();
        for i in 0..10_000 {
            enc.bit(&mut model, (i % 50 == 0) as u32);
        }
        let bytes = enc.finish();
        // Entropy of p = 0.02 is 0.14 bits: about 177 bytes.
        assert!(bytes.len() < 260, "{} bytes", bytes.len());
        let mut dec = RangeDecoder::new(&bytes);
        let mut model = BitModel::new();
        for i in 0..10_000 {
            assert_eq!(dec.bit(&mut model, 0), (i % 50 == 0) as u32);
        }
        assert!(dec.finish());
    }

    #[test]
    fn truncated_stream_is_reported() {
        let mut enc = RangeEncoder::new();
        let mut m = SIntModel::new();
        for v in 0..1000 {
            m.code(&mut enc, v);
        }
        let bytes = enc.finish();
        let mut dec = RangeDecoder::new(&bytes[..bytes.len() / 2]);
        let mut m = SIntModel::new();
        for _ in 0..1000 {
            m.code(&mut dec, 0);
        }
        assert!(!dec.finish());
    }
}
