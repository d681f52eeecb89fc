//! The hostile-input sweeps, shared by the decoder's `hostile_sweep.rs` (over
//! the vectors) and the workspace's `tests/hostile.rs` (over encoder-made
//! files): each edit gives a typed error or a decode within bounds
//! ([`super::checked`]), never a panic.

use super::{checked, fed, fed_agrees, reseal};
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
        // The stream ends there: fed in two pieces, it is refused too.
        let r = std::panic::catch_unwind(|| fed(&bytes[..cut], &[cut / 2, cut]))
            .unwrap_or_else(|_| panic!("progressive decoder panicked on {name} cut at {cut}"));
        assert!(r.is_err(), "{name}: stream of {cut} bytes decoded");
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
        // One flip a byte through the feeding API, in three pieces.
        if bit % 8 == (bit / 8) % 8 {
            let n = b.len();
            assert!(!fed_agrees(&b, &[n / 3, 2 * n / 3], &what));
        }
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
        let cuts = random_cuts(b.len(), rng);
        fed_agrees(&b, &cuts, &|| {
            format!("{name}, round {round} fed at {cuts:?}: {b:?}")
        });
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
        // One round in four also fed (a header edit that declares large
        // counts makes each decode slow).
        if round % 4 == 0 {
            let cuts = random_cuts(b.len(), rng);
            fed_agrees(&b, &cuts, &|| {
                format!("{name}, round {round} fed at {cuts:?}: {b:?}")
            });
        }
    }
}

/// One to four increasing split points of a stream of `len` bytes.
pub fn random_cuts(len: usize, rng: &mut Rng) -> Vec<usize> {
    let mut cuts: Vec<usize> = (0..1 + rng.below(4)).map(|_| rng.below(len + 1)).collect();
    cuts.sort_unstable();
    cuts
}

/// `rounds` edits of a segmented file's segment table (SEGT), every CRC
/// recomputed: a chunk length or a count changed, two entries swapped, a
/// segment's chunks emptied, or two segments' bytes swapped. Each is
/// decoded whole and fed in pieces, and the two agree (both refuse it, or
/// both decode the same); none panics. Nothing to do for a file of one
/// segment.
pub fn segment_tables(name: &str, bytes: &[u8], rounds: usize, rng: &mut Rng) {
    use dymesh_decoder::codec::format::{Chunk, SEGMENT_ENTRY_WORDS};
    let info = Info::parse(bytes).unwrap();
    if !info.is_segmented() {
        return;
    }
    let table = info.chunks[Chunk::Segt.index()].offset as usize;
    let s = info.segment_count as usize;
    let entry = |i: usize| table + 4 * SEGMENT_ENTRY_WORDS * i;
    let word = |b: &[u8], at: usize| u32::from_le_bytes(b[at..at + 4].try_into().unwrap());
    for round in 0..rounds {
        let mut b = bytes.to_vec();
        let i = rng.below(s);
        // Swaps need two segments.
        let kind = if s < 2 {
            2 * rng.below(2)
        } else {
            rng.below(4)
        };
        match kind {
            0 => {
                // A count or a chunk length off by a little or a lot.
                let w = entry(i) + 4 * rng.below(SEGMENT_ENTRY_WORDS);
                let v = word(&b, w);
                let v = match rng.below(3) {
                    0 => v.wrapping_add(1 + rng.below(3) as u32),
                    1 => v.wrapping_sub(1 + rng.below(3) as u32),
                    _ => rng.next() as u32,
                };
                b[w..w + 4].copy_from_slice(&v.to_le_bytes());
            }
            1 => {
                // Two entries swapped: the table no longer matches the
                // order of the bytes.
                let j = (i + 1 + rng.below(s - 1)) % s;
                let n = 4 * SEGMENT_ENTRY_WORDS;
                let (a, c) = (entry(i.min(j)), entry(i.max(j)));
                let first = b[a..a + n].to_vec();
                b.copy_within(c..c + n, a);
                b[c..c + n].copy_from_slice(&first);
            }
            2 => {
                // A segment's chunks emptied, the file shortened to match.
                let seg = info.segment(bytes, i as u32).unwrap();
                let r = seg.byte_range();
                for k in 0..4 {
                    let w = entry(i) + 4 * (6 + 2 * k);
                    b[w..w + 4].copy_from_slice(&0u32.to_le_bytes());
                }
                b.drain(r);
            }
            _ => {
                // Two segments' bytes in the other order, the table as it was.
                let j = (i + 1 + rng.below(s - 1)) % s;
                let (x, y) = (i.min(j) as u32, i.max(j) as u32);
                let rx = info.segment(bytes, x).unwrap().byte_range();
                let ry = info.segment(bytes, y).unwrap().byte_range();
                let mut out = bytes[..rx.start].to_vec();
                out.extend_from_slice(&bytes[ry.clone()]);
                out.extend_from_slice(&bytes[rx.end..ry.start]);
                out.extend_from_slice(&bytes[rx.clone()]);
                out.extend_from_slice(&bytes[ry.end..]);
                b = out;
            }
        }
        if rng.below(2) == 0 {
            reseal(&mut b);
        }
        let cuts = random_cuts(b.len(), rng);
        fed_agrees(&b, &cuts, &|| {
            format!("{name}, table edit {round} fed at {cuts:?}")
        });
    }
}
