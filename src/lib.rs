//! Support code for the cross-crate tests in `tests/`: where the corpus is,
//! triangle-set comparison, and resealing edited files.

use std::path::PathBuf;

/// The corpus directory (`../shared/data` beside the checkout), or `None`
/// after printing why the calling test is skipped. Under `CI=true` a missing
/// corpus is a failure, not a skip.
pub fn corpus_dir() -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data");
    if dir.join("chicken.pc2").is_file() && dir.join("horse-gallop.pc2").is_file() {
        return Some(dir);
    }
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!(
            "CI=true but the corpus is missing: expected {}",
            dir.display()
        );
    }
    eprintln!(
        "skipped: corpus not found at {} (tests needing chicken/horse-gallop do not run)",
        dir.display()
    );
    None
}

pub use dymesh_encoder::animation::canonical_triangles;

/// Recomputes every chunk CRC and the header CRC of a .dym file whose bodies
/// were edited, so that the chunk decoders (not the CRC checks) see the edit.
/// The header's layout follows its flags (byte 5) and chunk count (bytes 6
/// and 7), as edited.
pub fn reseal(bytes: &mut [u8]) {
    use dymesh_decoder::codec::crc::crc32;
    use dymesh_decoder::codec::format::{header_bytes, table_offset};
    if bytes.len() < 8 {
        return;
    }
    let flags = bytes[5];
    let count = u16::from_le_bytes([bytes[6], bytes[7]]) as usize;
    let (table, end) = (table_offset(flags), header_bytes(flags, count));
    if bytes.len() < end {
        return;
    }
    let mut offset = end;
    for i in 0..count {
        let e = table + 12 * i;
        let len = u32::from_le_bytes(bytes[e + 4..e + 8].try_into().unwrap()) as usize;
        let stop = offset.saturating_add(len).min(bytes.len());
        let crc = crc32(&bytes[offset.min(stop)..stop]);
        bytes[e + 8..e + 12].copy_from_slice(&crc.to_le_bytes());
        offset = stop;
    }
    let crc = crc32(&bytes[..end - 4]);
    bytes[end - 4..end].copy_from_slice(&crc.to_le_bytes());
}
