//! Helpers shared by the decoder's integration tests: the vector
//! directory, resealing edited files, and decoding everything a player
//! would with every output checked to be within bounds.
#![allow(dead_code)]

#[allow(unused_imports)] // not every test binary reseals
pub use dymesh_decoder::codec::format::reseal;
use dymesh_decoder::{Decoder, Error, Info, Progressive};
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

/// What a player decodes of a file: the triangles and the grid positions
/// of the first [`FRAMES`] frames (at most).
#[derive(Debug, PartialEq)]
pub struct Decoded {
    pub triangles: Vec<[u32; 3]>,
    pub frames: Vec<Vec<[i32; 3]>>,
}

/// Frames [`whole`] and [`fed`] decode at most.
pub const FRAMES: u32 = 64;

/// The whole-file decode of [`Decoded`] (`Ok(None)` past [`MAX_WORK_WORDS`]).
pub fn whole(bytes: &[u8]) -> Result<Option<Decoded>, Error> {
    let info = Info::parse(bytes)?;
    if info.work_words() > MAX_WORK_WORDS {
        return Ok(None);
    }
    let mut work = vec![0i32; info.work_words()];
    let mut dec = Decoder::new(bytes, &mut work)?;
    let mut triangles = vec![[0u32; 3]; info.triangle_count as usize];
    dec.triangles(&mut triangles)?;
    let mut frames = Vec::new();
    for f in 0..info.frame_count.min(FRAMES) {
        dec.seek(f)?;
        let mut grid = vec![[0i32; 3]; info.vertex_count as usize];
        dec.decode_frame(f, &mut grid)?;
        frames.push(grid);
    }
    Ok(Some(Decoded { triangles, frames }))
}

/// Feeds `bytes` to a [`Progressive`] decoder as a stream would, in pieces
/// ending at `cuts` (increasing; the bytes after the last cut never
/// arrive), and decodes as a player does: it opens as soon as
/// [`Info::bytes_to_open`] allows, decodes the triangles, then after each
/// piece every frame (below [`FRAMES`]) that has arrived, and checks that
/// the first frame not arrived is refused with `SegmentNotArrived`, and
/// that what arrived only grows. Ends the stream with `finish`. Checks the
/// bounds as [`decode_everything`] does.
pub fn fed(bytes: &[u8], cuts: &[usize]) -> Result<Option<Decoded>, Error> {
    let mut cuts = cuts.iter().map(|&c| c.min(bytes.len()));
    let mut buf: &[u8] = &[];
    while buf.len() < Info::bytes_to_open(buf)? {
        match cuts.next() {
            Some(c) => buf = &bytes[..c.max(buf.len())],
            None => return Err(Error::Truncated),
        }
    }
    let info = Info::parse_prefix(buf)?;
    assert_eq!(Info::bytes_to_open(buf), Ok(info.open_bytes()));
    if info.work_words() > MAX_WORK_WORDS {
        return Ok(None);
    }
    let v = info.vertex_count as usize;
    let mut work = vec![0i32; info.work_words()];
    let mut stream = Progressive::open(buf, &mut work)?;
    assert_eq!(*stream.info(), info);
    let mut triangles = vec![[0u32; 3]; info.triangle_count as usize];
    let mut have_triangles = false;
    let mut frames: Vec<Vec<[i32; 3]>> = Vec::new();
    let mut last = stream.arrival();
    loop {
        let arrival = stream.feed(buf)?;
        assert!(arrival.segments >= last.segments && arrival.frames >= last.frames);
        assert!(arrival.frames <= info.frame_count && arrival.held == buf.len() as u64);
        assert_eq!(arrival, info.arrival(buf));
        last = arrival;
        let mut dec = stream.decoder(buf)?;
        // The triangles come with the first segment.
        if !have_triangles {
            let r = dec.triangles(&mut triangles);
            if arrival.segments == 0 {
                assert!(
                    matches!(r, Err(Error::SegmentNotArrived { segment: 0, .. })),
                    "triangles before the first segment: {r:?}"
                );
            } else {
                r?;
                for t in &triangles {
                    assert!(t.iter().all(|&c| (c as usize) < v), "corner out of range");
                }
                have_triangles = true;
            }
        }
        for f in frames.len() as u32..arrival.frames.min(FRAMES) {
            dec.seek(f)?;
            let mut grid = vec![[0i32; 3]; v];
            dec.decode_frame(f, &mut grid)?;
            frames.push(grid);
        }
        let next = arrival.frames;
        if next < info.frame_count.min(FRAMES) {
            let mut grid = vec![[0i32; 3]; v];
            let refused = dec.decode_frame(next, &mut grid);
            assert!(
                matches!(refused, Err(Error::SegmentNotArrived { needed, .. }) if needed == arrival.needed),
                "frame {next} not arrived: {refused:?} ({arrival:?})"
            );
            assert_eq!(dec.seek(next), refused);
        }
        match cuts.next() {
            Some(c) => buf = &bytes[..c.max(buf.len())],
            None => break,
        }
    }
    stream.finish()?;
    assert!(stream.arrival().is_complete() && have_triangles);
    Ok(Some(Decoded { triangles, frames }))
}

/// [`whole`] and [`fed`] (with `cuts`, then the whole length) agree: both
/// fail, or both decode the same; a panic is a failure naming `what`.
pub fn fed_agrees(bytes: &[u8], cuts: &[usize], what: &dyn Fn() -> String) -> bool {
    let mut all = cuts.to_vec();
    all.push(bytes.len());
    let w = std::panic::catch_unwind(|| whole(bytes))
        .unwrap_or_else(|_| panic!("decoder panicked on {}", what()));
    let f = std::panic::catch_unwind(|| fed(bytes, &all))
        .unwrap_or_else(|_| panic!("progressive decoder panicked on {}", what()));
    match (&w, &f) {
        (Ok(a), Ok(b)) => assert_eq!(a, b, "{}", what()),
        (Err(_), Err(_)) => {}
        _ => panic!(
            "{}: whole {:?}, fed {:?}",
            what(),
            w.map(|_| ()),
            f.map(|_| ())
        ),
    }
    w.is_ok()
}
