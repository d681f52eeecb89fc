//! A valid header and chunk table around fuzzer-provided chunk bodies, with
//! the CRCs recomputed, so that the fuzzer reaches the chunk decoders.
//!
//! An input starting with "DYMS" is a whole file (the seeds are the
//! conformance vectors): its container is resealed (`dymesh_fuzz::reseal`:
//! tags, lengths adding up, CRCs), its counts kept. Any other input is
//! `[which, bodies...]`: the header of conformance vector `which` around
//! `bodies`, split with that vector's chunk lengths (the last chunk takes
//! the rest).
#![no_main]

use dymesh_decoder::Info;
use dymesh_fuzz::{decode_everything, reseal, VECTORS};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let file = if data.starts_with(b"DYMS") {
        reseal(data)
    } else {
        let Some((&which, bodies)) = data.split_first() else {
            return;
        };
        let vector = VECTORS[which as usize % VECTORS.len()];
        let head = Info::parse(vector).expect("a conformance vector").header_bytes();
        let mut file = vector[..head].to_vec();
        file.extend_from_slice(bodies);
        reseal(&file)
    };
    let _ = decode_everything(&file);
});
