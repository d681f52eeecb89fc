//! The hostile-input sweeps, shared by the decoder's `hostile_sweep.rs` (over
//! the vectors) and the workspace's `tests/hostile.rs` (over encoder-made
//! files): each edit gives a typed error or a decode within bounds
//! ([`super::checked`]), never a panic.

use super::{checked, reseal};
use dymesh_decoder::codec::format::{table_offset, FIXED_HEADER_BYTES};
use dymesh_decoder::{Error, Info};

/// A xorshift generator: the same edits on every run and target.
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Every prefix of `bytes` is an error, and one byte more is `TrailingBytes`.
pub fn truncations(name: &str, bytes: &[u8]) {
    for cut in 0..bytes.len() {
        assert!(
            checked(&bytes[..cut], &|| format!("{name} cut at {cut}")).is_err(),
            "{name}: prefix of {cut} bytes decoded"
        );
    }
    let mut longer = bytes.to_vec();
    longer.push(0);
    assert_eq!(
        checked(&longer, &|| format!("{name} + 1 byte")),
        Err(Error::TrailingBytes),
        "{name}"
    );
}

/// Every single bit flip of `bytes` is an error (a CRC or the header's checks).
pub fn bit_flips(name: &str, bytes: &[u8]) {
    let mut b = bytes.to_vec();
    for bit in 0..bytes.len() * 8 {
        b[bit / 8] ^= 1 << (bit % 8);
        let what = || format!("{name} with bit {bit} flipped");
        assert!(checked(&b, &what).is_err(), "{}: went unnoticed", what());
        b[bit / 8] ^= 1 << (bit % 8);
    }
}

/// `rounds` files with one to four bytes of the chunk bodies edited and every
/// CRC recomputed; adds to `outcomes` the count refused (`[0]`) and decoded
/// (`[1]`).
pub fn random_bodies(
    name: &str,
    bytes: &[u8],
    rounds: usize,
    rng: &mut Rng,
    outcomes: &mut [usize; 2],
) {
    let head = Info::parse(bytes).unwrap().header_bytes();
    for round in 0..rounds {
        let mut b = bytes.to_vec();
        for _ in 0..1 + rng.below(4) {
            let at = head + rng.below(b.len() - head);
            match rng.below(3) {
                0 => b[at] ^= 1 << rng.below(8),
                1 => b[at] = rng.next() as u8,
                _ => b[at] = 0,
            }
        }
        reseal(&mut b);
        let r = checked(&b, &|| format!("{name}, round {round}: {b:?}"));
        outcomes[r.is_ok() as usize] += 1;
    }
}

/// `rounds` files with one or two bytes of the header's fields and blocks
/// edited and every CRC recomputed.
pub fn random_header_fields(name: &str, bytes: &[u8], rounds: usize, rng: &mut Rng) {
    let fields = table_offset(bytes[5]).max(FIXED_HEADER_BYTES);
    for round in 0..rounds {
        let mut b = bytes.to_vec();
        let at = 5 + rng.below(fields - 5);
        b[at] = rng.next() as u8;
        if rng.below(2) == 0 {
            let at = 5 + rng.below(fields - 5);
            b[at] ^= 1 << rng.below(8);
        }
        reseal(&mut b);
        let _ = checked(&b, &|| format!("{name}, round {round}: {b:?}"));
    }
}
