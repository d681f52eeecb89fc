//! Hostile files: truncations, bit flips, and random chunk bodies behind a
//! valid header and valid CRCs must give a typed error or a valid decode,
//! never a panic, an out-of-bounds access or an endless loop.

use dymesh::reseal;
use dymesh_cli::synth::{generate, SynthParams};
use dymesh_decoder::container::{FIXED_HEADER_BYTES, HEADER_BYTES};
use dymesh_decoder::{Decoder, Error, Info};
use dymesh_encoder::{encode, Options};

fn sample_file() -> Vec<u8> {
    let anim = generate(&SynthParams {
        around: 6,
        along: 5,
        frames: 8,
    });
    encode(&anim, &Options::default()).unwrap().bytes
}

/// Decodes everything a player would: info, setup, triangles, every frame.
fn decode_everything(bytes: &[u8]) -> Result<(), Error> {
    let info = Info::parse(bytes)?;
    if info.work_words() > 1 << 24 {
        return Ok(()); // a caller would refuse this from the header
    }
    let mut work = vec![0i32; info.work_words()];
    let mut dec = Decoder::new(bytes, &mut work)?;
    let mut tris = vec![[0u32; 3]; info.triangle_count as usize];
    dec.triangles(&mut tris)?;
    let mut frame = vec![[0i32; 3]; info.vertex_count as usize];
    let mut framef = vec![[0f32; 3]; info.vertex_count as usize];
    for f in 0..info.frame_count.min(64) {
        dec.decode_frame(f, &mut frame)?;
        dec.decode_frame_f32(f, &mut framef)?;
    }
    Ok(())
}

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

#[test]
fn the_sample_decodes() {
    decode_everything(&sample_file()).unwrap();
}

#[test]
fn every_truncation_is_an_error() {
    let bytes = sample_file();
    for cut in 0..bytes.len() {
        assert!(
            decode_everything(&bytes[..cut]).is_err(),
            "prefix of {cut} bytes decoded"
        );
    }
    let mut longer = bytes.clone();
    longer.push(0);
    assert_eq!(decode_everything(&longer), Err(Error::TrailingBytes));
}

#[test]
fn every_bit_flip_is_detected() {
    let bytes = sample_file();
    for bit in 0..bytes.len() * 8 {
        let mut b = bytes.clone();
        b[bit / 8] ^= 1 << (bit % 8);
        assert!(
            decode_everything(&b).is_err(),
            "flip of bit {bit} went unnoticed"
        );
    }
}

#[test]
fn random_chunk_bodies_behind_valid_crcs_never_panic() {
    let bytes = sample_file();
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let mut outcomes = [0usize; 2];
    for round in 0..4000 {
        let mut b = bytes.clone();
        let edits = 1 + rng.below(4);
        for _ in 0..edits {
            let at = HEADER_BYTES + rng.below(b.len() - HEADER_BYTES);
            match rng.below(3) {
                0 => b[at] ^= 1 << rng.below(8),
                1 => b[at] = rng.next() as u8,
                _ => b[at] = 0,
            }
        }
        reseal(&mut b);
        let result = std::panic::catch_unwind(|| decode_everything(&b));
        match result {
            Ok(r) => outcomes[r.is_ok() as usize] += 1,
            Err(_) => panic!("round {round}: decoder panicked on {b:?}"),
        }
    }
    // Most random edits are caught as corrupt data.
    assert!(outcomes[0] > outcomes[1], "{outcomes:?}");
}

#[test]
fn random_header_fields_never_panic() {
    let bytes = sample_file();
    let mut rng = Rng(12345);
    for round in 0..4000 {
        let mut b = bytes.clone();
        let at = 5 + rng.below(FIXED_HEADER_BYTES - 5);
        b[at] = rng.next() as u8;
        if rng.below(2) == 0 {
            let at = 5 + rng.below(FIXED_HEADER_BYTES - 5);
            b[at] ^= 1 << rng.below(8);
        }
        reseal(&mut b);
        if std::panic::catch_unwind(|| decode_everything(&b)).is_err() {
            panic!("round {round}: decoder panicked");
        }
    }
}

#[test]
fn a_header_claiming_2_pow_31_vertices_is_refused_from_the_header() {
    let mut b = sample_file();
    b[8..12].copy_from_slice(&(1u32 << 31).to_le_bytes());
    reseal(&mut b);
    assert_eq!(Info::parse(&b), Err(Error::InvalidHeader));
}
