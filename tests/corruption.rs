//! Corruption sweep over every conformance vector (tests/vectors/manifest.txt):
//! every truncated prefix and every single-bit flip (all bits of vectors up
//! to 4 kB, a fixed sample of 5,000 positions plus the whole header of larger
//! ones) gives a typed error, never a panic; with the CRCs, each flip is
//! reported as exactly the error of the region it hits. The same flips with
//! the CRCs recomputed ("resealed", so that the chunk decoders see them)
//! give a typed error or a decode whose output is within bounds.
//!
//! Also the regression tests of the findings of the fuzz targets (fuzz/,
//! docs/robustness.md), each named after its finding; those that need a
//! hand-made file are decoder tests (decoder/tests/hostile_files.rs).

use dymesh::reseal;
use dymesh_decoder::codec::format::{
    header_bytes, table_offset, tag, Chunk, FLAG_GROUPS, FLAG_MESH, FLAG_SEGMENTS,
};
use dymesh_decoder::{Decoder, Error, Info};
use rayon::prelude::*;
use std::path::PathBuf;

/// Vectors up to this size get every bit flipped; larger ones a sample.
const ALL_BITS_UP_TO: usize = 4096;
/// Flipped positions sampled in larger vectors (besides every header bit).
const SAMPLE: usize = 5000;
/// Working memory a caller would hand out at most (64 MiB).
const MAX_WORK_WORDS: usize = 1 << 24;

fn vectors() -> Vec<(String, Vec<u8>)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/vectors");
    let manifest = std::fs::read_to_string(dir.join("manifest.txt")).expect("manifest.txt");
    let out: Vec<(String, Vec<u8>)> = manifest
        .lines()
        .filter_map(|l| l.strip_prefix("vector "))
        .map(|l| {
            let name = l
                .split_whitespace()
                .next()
                .expect("vector name")
                .to_string();
            let bytes = std::fs::read(dir.join(&name)).expect("vector file");
            (name, bytes)
        })
        .collect();
    assert!(out.len() >= 18, "expected the conformance vectors");
    out
}

/// Decodes everything a player would (setup, triangles, every frame as
/// grid and f32 positions, the coarsest level of detail) and checks that a
/// successful decode is within bounds: triangle corners below the vertex
/// count and distinct, clusters and basis sizes within the header's, f32
/// positions exactly the grid's. Files needing more than
/// [`MAX_WORK_WORDS`] are refused as a caller would (`Ok(false)`).
fn decode_everything(bytes: &[u8]) -> Result<bool, Error> {
    let info = Info::parse(bytes)?;
    if info.work_words() > MAX_WORK_WORDS {
        return Ok(false);
    }
    let mut work = vec![0i32; info.work_words()];
    let mut dec = Decoder::new(bytes, &mut work)?;
    let v = info.vertex_count as usize;
    let mut tris = vec![[0u32; 3]; info.triangle_count as usize];
    dec.triangles(&mut tris)?;
    // Corners are vertex indices; only side triangles may repeat one; every
    // triangle is in its canonical rotation.
    let distinct = tris
        .iter()
        .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
        .count();
    assert!(distinct >= info.connectivity.triangle_count as usize);
    for t in &tris {
        assert!(
            t.iter().all(|&c| (c as usize) < v),
            "corner out of range: {t:?}"
        );
        assert_eq!(*t, dymesh_decoder::codec::triangles::canonical(*t));
    }
    for g in 0..info.group_count() {
        let group = dec.group(g).expect("every group below the count");
        assert!(group.vertices().end <= info.vertex_count);
        assert!(group.triangles().end <= info.triangle_count);
    }
    let frames = if info.frame_count as usize * v <= 1 << 20 {
        info.frame_count
    } else {
        1
    };
    let mut grid = vec![[0i32; 3]; v];
    let mut coarse = vec![[0i32; 3]; v];
    let mut pos = vec![[0f32; 3]; v];
    for f in 0..frames {
        // Each temporal segment's model, as it is loaded (format 5).
        let first = !dec.segment().frames().contains(&f) || f == 0;
        dec.seek(f)?;
        if first {
            let clusters = dec.segment().cluster_count;
            assert!(clusters <= info.cluster_count);
            for c in 0..clusters {
                assert!(dec.cluster(c).unwrap().basis_size() <= info.max_basis);
            }
            let mut seen = vec![false; v];
            dec.for_each_vertex(|out, c, values| {
                let n = dec.cluster(c).map(|c| c.basis_size() as usize);
                assert!(c < clusters && Some(values.len()) == n);
                assert!(!std::mem::replace(&mut seen[out as usize], true));
            });
            assert!(seen.iter().all(|&s| s));
        }
        dec.decode_frame(f, &mut grid)?;
        dec.decode_frame_f32(f, &mut pos)?;
        dec.decode_frame_lod(f, 0, &mut coarse)?;
        for (g, p) in grid.iter().zip(&pos) {
            assert_eq!(info.grid_to_f32(*g).map(f32::to_bits), p.map(f32::to_bits));
        }
    }
    Ok(true)
}

/// Runs `decode_everything`, turning a panic into a message naming `what`.
fn checked(bytes: &[u8], what: &dyn Fn() -> String) -> Result<bool, Error> {
    std::panic::catch_unwind(|| decode_everything(bytes))
        .unwrap_or_else(|_| panic!("decoder panicked on {}", what()))
}

/// The bit positions to flip in a file: all of them, or every header bit
/// plus a fixed sample of `SAMPLE` positions (a deterministic xorshift
/// sequence, the same on every run).
fn flip_positions(file: &[u8]) -> Vec<usize> {
    let (len, head) = (file.len(), header_len(file));
    let bits = len * 8;
    if len <= ALL_BITS_UP_TO {
        return (0..bits).collect();
    }
    let mut out: Vec<usize> = (0..head * 8).collect();
    let mut x = 0x9E37_79B9_7F4A_7C15u64;
    for _ in 0..SAMPLE {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        out.push(head * 8 + (x % (bits - head * 8) as u64) as usize);
    }
    out
}

/// The header's length as its flags, group count and chunk count say
/// (without checking them).
fn header_len(file: &[u8]) -> usize {
    let flags = file[5];
    let groups = if flags & FLAG_GROUPS != 0 {
        let at = table_offset(flags)
            - 4
            - if flags & 8 != 0 { 16 } else { 0 }
            - if flags & FLAG_SEGMENTS != 0 { 8 } else { 0 };
        file.get(at..at + 4)
            .map_or(0, |b| u32::from_le_bytes(b.try_into().unwrap()))
    } else {
        0
    };
    let count = Chunk::ALL
        .iter()
        .filter(|c| c.is_present(flags, groups))
        .count();
    let _ = FLAG_MESH;
    header_bytes(flags, count)
}

/// The error a flip of byte `at` must give, by the region it lies in.
fn expected_error(file: &[u8], at: usize, flipped: &[u8]) -> Error {
    if at < 4 {
        return Error::BadMagic;
    }
    if at == 4 {
        return Error::UnsupportedVersion {
            version: flipped[4],
        };
    }
    if at == 5 && flipped[5] & !0x3f != 0 {
        return Error::InvalidHeader;
    }
    if at < header_len(file) {
        // A flip of the flags moves the table: the header is longer than
        // the file, or its CRC covers other bytes.
        if at == 5 && header_len(flipped) > file.len() {
            return Error::Truncated;
        }
        return Error::ChecksumMismatch {
            chunk: tag(b"HEAD"),
        };
    }
    let info = Info::parse(file).unwrap();
    // The global chunks, then each temporal segment's (format 5), whose
    // CRCs are checked when the segment is loaded.
    let segments = (0..info.segment_count).flat_map(|s| info.segment(file, s).unwrap().chunks);
    let chunk = info
        .chunks
        .into_iter()
        .chain(segments)
        .find(|c| (c.offset as usize..(c.offset + c.length) as usize).contains(&at))
        .expect("every byte after the header is in a chunk");
    Error::ChecksumMismatch { chunk: chunk.tag }
}

#[test]
fn every_vector_decodes_within_bounds() {
    for (name, bytes) in vectors() {
        assert_eq!(decode_everything(&bytes), Ok(true), "{name}");
        let info = Info::parse(&bytes).unwrap();
        assert_eq!(
            info.chunks.map(|c| c.tag),
            Chunk::ALL.map(Chunk::tag),
            "{name}"
        );
    }
}

#[test]
fn every_truncated_prefix_is_truncated() {
    vectors().par_iter().for_each(|(name, bytes)| {
        for cut in 0..bytes.len() {
            let r = checked(&bytes[..cut], &|| format!("{name} cut to {cut} bytes"));
            assert_eq!(r, Err(Error::Truncated), "{name} cut to {cut} bytes");
        }
        let mut longer = bytes.clone();
        longer.push(0);
        assert_eq!(
            decode_everything(&longer),
            Err(Error::TrailingBytes),
            "{name}"
        );
    });
}

#[test]
fn every_bit_flip_is_reported_as_the_error_of_its_region() {
    let total: usize = vectors()
        .par_iter()
        .map(|(name, bytes)| {
            let positions = flip_positions(bytes);
            positions.par_iter().for_each(|&bit| {
                let mut b = bytes.clone();
                b[bit / 8] ^= 1 << (bit % 8);
                let r = checked(&b, &|| format!("{name} with bit {bit} flipped"));
                let want = expected_error(bytes, bit / 8, &b);
                assert_eq!(r, Err(want), "{name} with bit {bit} flipped");
            });
            positions.len()
        })
        .sum();
    assert!(total >= 9 * 2000, "only {total} flips");
}

#[test]
fn every_resealed_bit_flip_is_an_error_or_a_decode_within_bounds() {
    let outcomes: Vec<[usize; 3]> = vectors()
        .par_iter()
        .map(|(name, bytes)| {
            flip_positions(bytes)
                .par_iter()
                .map(|&bit| {
                    let mut b = bytes.clone();
                    b[bit / 8] ^= 1 << (bit % 8);
                    reseal(&mut b);
                    let mut count = [0usize; 3];
                    match checked(&b, &|| format!("{name} with bit {bit} flipped, resealed")) {
                        Err(_) => count[0] += 1,
                        Ok(true) => count[1] += 1,
                        Ok(false) => count[2] += 1,
                    }
                    count
                })
                .reduce(|| [0; 3], |a, b| [a[0] + b[0], a[1] + b[1], a[2] + b[2]])
        })
        .collect();
    // Most flips of a compressed stream are caught by the chunks' own
    // consistency checks even without the CRCs.
    for ((name, _), [errors, decoded, refused]) in vectors().iter().zip(&outcomes) {
        println!("{name}: {errors} errors, {decoded} decodes, {refused} refused from the header");
        assert!(
            errors > decoded,
            "{name}: {errors} errors, {decoded} decodes, {refused} refused"
        );
    }
}

// ---- regression tests of findings ----------------------------------------

/// Format 2's header fields that size the working memory (border elements,
/// stack depth, packed basis words) are enforced: smaller or larger values
/// than the file needs give a typed error, never a panic or an overrun.
#[test]
fn declared_scratch_and_basis_words_are_enforced() {
    let field = |bytes: &[u8], at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap());
    let mut checked = 0;
    for (name, bytes) in vectors() {
        let info = Info::parse(&bytes).unwrap();
        assert_eq!(
            field(&bytes, 44),
            info.connectivity.border_elements,
            "{name}"
        );
        assert_eq!(field(&bytes, 48), info.connectivity.stack_depth, "{name}");
        assert_eq!(field(&bytes, 52), info.basis_words, "{name}");
        for (at, delta) in [(44usize, -1i64), (48, -1), (52, -1), (52, 1)] {
            let declared = i64::from(field(&bytes, at));
            if declared + delta < 0 {
                continue;
            }
            let mut edited = bytes.clone();
            edited[at..at + 4].copy_from_slice(&((declared + delta) as u32).to_le_bytes());
            reseal(&mut edited);
            let r = match Info::parse(&edited) {
                Err(e) => Err(e),
                Ok(info) => {
                    let mut work = vec![0i32; info.work_words()];
                    Decoder::new(&edited, &mut work).map(|_| ())
                }
            };
            // A segmented file's basis_words is a maximum over the segment
            // table's (format 5): below a segment's is a corrupt table,
            // above all of them only more memory.
            let expected_chunk = match (at, info.is_segmented()) {
                (52, true) => tag(b"SEGT"),
                (52, false) => tag(b"BASI"),
                _ => tag(b"CONN"),
            };
            match r {
                Err(Error::InvalidHeader) => {}
                Err(Error::Corrupt { chunk }) if chunk == expected_chunk => {}
                Ok(()) if at == 52 && delta > 0 && info.is_segmented() => {}
                other => panic!("{name}: field at {at} {delta:+}: {other:?}"),
            }
            checked += 1;
        }
    }
    assert!(checked >= 27, "{checked}");
}
