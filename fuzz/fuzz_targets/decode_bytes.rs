//! Arbitrary bytes through `Info::parse`, `Decoder::new`, the triangles and
//! every frame: a typed error or a decode within bounds, never a panic, an
//! out-of-bounds access, an overflow or a hang.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = dymesh_fuzz::decode_everything(data);
});
