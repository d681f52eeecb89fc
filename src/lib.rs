//! Support code for the cross-crate tests in `tests/`: where the corpus is,
//! and triangle-set comparison.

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

/// Triangles as a sorted list of corner cycles, each rotated so that its
/// smallest index comes first (orientation kept).
pub fn canonical_triangles(tris: &[[u32; 3]]) -> Vec<[u32; 3]> {
    let mut out: Vec<[u32; 3]> = tris
        .iter()
        .map(|t| {
            let r = (0..3).min_by_key(|&i| t[i]).unwrap_or(0);
            [t[r], t[(r + 1) % 3], t[(r + 2) % 3]]
        })
        .collect();
    out.sort_unstable();
    out
}
