//! Helpers shared by the decoder's integration tests: the vector
//! directory, resealing edited files, and decoding everything a player
//! would with every output checked to be within bounds.
#![allow(dead_code)]

#[allow(unused_imports)] // not every test binary reseals
pub use dymesh_decoder::codec::format::reseal;
use dymesh_decoder::{Decoder, Error, Info};
use std::path::PathBuf;

pub mod sweep;

/// `decoder/tests/vectors/`, or a file in it.
pub fn vectors(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/vectors")
        .join(name)
}

/// A file of `decoder/tests/vectors/`.
pub fn read(name: &str) -> Vec<u8> {
    let path = vectors(name);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Working memory a caller would hand out at most (64 MiB).
pub const MAX_WORK_WORDS: usize = 1 << 24;

/// Decodes everything a player or exporter would (setup, triangles, every
/// frame as grid and `f32` positions, every level of detail up to the
/// largest basis, the cluster models) and checks that a successful decode
/// is within bounds: triangle corners below the vertex count and distinct,
/// every vertex once in `for_each_vertex` with its cluster's basis size,
/// `f32` positions exactly the grid's. A file needing more than
/// [`MAX_WORK_WORDS`] is refused as a caller would (`Ok(false)`).
pub fn decode_everything(bytes: &[u8]) -> Result<bool, Error> {
    let info = Info::parse(bytes)?;
    if info.work_words() > MAX_WORK_WORDS {
        return Ok(false);
    }
    let mut work = vec![0i32; info.work_words()];
    let mut dec = Decoder::new(bytes, &mut work)?;
    let v = info.vertex_count as usize;
    let mut tris = vec![[0u32; 3]; info.triangle_count as usize];
    dec.triangles(&mut tris)?;
    // Corners are vertex indices; only side triangles may repeat one.
    let coded = info.connectivity.triangle_count as usize;
    let distinct = tris
        .iter()
        .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
        .count();
    assert!(distinct >= coded, "{distinct} distinct of {coded} coded");
    for t in &tris {
        assert!(
            t.iter().all(|&c| (c as usize) < v),
            "corner out of range: {t:?}"
        );
    }
    // The loaded segment's clusters: the header's count is the most of any
    // segment's.
    let clusters = dec.segment().cluster_count;
    assert!(clusters <= info.cluster_count);
    for c in 0..clusters {
        let cluster = dec.cluster(c).expect("every cluster below the count");
        assert!(cluster.basis_size() <= info.max_basis);
        assert_eq!(cluster.mean().len(), 3 * dec.segment().frame_count as usize);
        for k in 0..cluster.basis_size() {
            assert!(cluster.basis_value(0, k).is_some());
        }
    }
    assert!(dec.cluster(clusters).is_none());
    let mut seen = vec![false; v];
    dec.for_each_vertex(|out, c, values| {
        let n = dec.cluster(c).map(|c| c.basis_size() as usize);
        assert!(c < clusters && Some(values.len()) == n);
        assert!(!std::mem::replace(&mut seen[out as usize], true));
    });
    assert!(seen.iter().all(|&s| s));
    let frames = info.frame_count.min(64);
    let mut grid = vec![[0i32; 3]; v];
    let mut pos = vec![[0f32; 3]; v];
    for f in 0..frames {
        dec.seek(f)?;
        dec.decode_frame(f, &mut grid)?;
        dec.decode_frame_f32(f, &mut pos)?;
        for (g, p) in grid.iter().zip(&pos) {
            assert_eq!(info.grid_to_f32(*g).map(f32::to_bits), p.map(f32::to_bits));
        }
        for n in 0..=info.max_basis.min(4) {
            dec.decode_frame_lod(f, n, &mut grid)?;
        }
    }
    Ok(true)
}

/// Runs [`decode_everything`], turning a panic into a failure naming `what`.
pub fn checked(bytes: &[u8], what: &dyn Fn() -> String) -> Result<bool, Error> {
    std::panic::catch_unwind(|| decode_everything(bytes))
        .unwrap_or_else(|_| panic!("decoder panicked on {}", what()))
}
