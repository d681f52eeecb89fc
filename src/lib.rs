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

/// Recomputes every chunk CRC and the header CRC of an edited file (the
/// decoder's own definition, shared with its tests).
pub use dymesh_decoder::codec::format::reseal;
