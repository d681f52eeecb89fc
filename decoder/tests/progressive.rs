//! Progressive decoding (FORMAT.md section 1.2): a file fed in pieces. At
//! every prefix length exactly the frames of the segments held whole
//! decode, bit for bit as from the whole file, and the others give
//! `SegmentNotArrived`; what a stream can throw at the decoder (a table
//! locating segments past the end of the stream, segments out of order, a
//! cut last segment, a prefix too short for the header or the table, bytes
//! of another file) is a typed error.
//!
//! The multi-segment file is the workspace's conformance vector
//! `tube-cube-segments3.dym` (when the crate is built inside its
//! repository); `tests/progressive.rs` of the workspace does the same on a
//! file it encodes.

mod common;

use common::{fed, read, reseal, whole, Decoded};
use dymesh_decoder::codec::format::{table_offset, Chunk, SEGT_TAG};
use dymesh_decoder::{Arrival, Decoder, Error, Info, Progressive};
use std::path::Path;

/// The workspace's segmented conformance vector, if the workspace is here.
fn segmented() -> Option<Vec<u8>> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/vectors/tube-cube-segments3.dym");
    if !p.is_file() {
        eprintln!("note: {} is not here (a published crate)", p.display());
        return None;
    }
    let bytes = std::fs::read(&p).unwrap();
    let info = Info::parse(&bytes).unwrap();
    assert!(info.is_segmented() && info.segment_count == 3);
    Some(bytes)
}

/// The whole file's triangles and frames (every frame).
fn reference(bytes: &[u8]) -> Decoded {
    let info = Info::parse(bytes).unwrap();
    assert!(info.frame_count <= common::FRAMES, "every frame compared");
    whole(bytes).unwrap().unwrap()
}

/// What a prefix of `len` bytes holds, from the segment table as the test
/// reads it: segments whose bytes end within it.
fn expected_arrival(info: &Info, bytes: &[u8], len: usize) -> Arrival {
    let mut a = Arrival {
        segments: 0,
        frames: 0,
        held: len as u64,
        needed: info.file_size,
    };
    for s in 0..info.segment_count {
        let seg = info.segment(bytes, s).unwrap();
        if seg.byte_range().end > len {
            a.needed = seg.byte_range().end as u64;
            break;
        }
        a.segments = s + 1;
        a.frames = seg.frames().end;
    }
    a
}

/// Opens a fresh decoder on every prefix of `bytes` and checks, for each:
/// fewer than `bytes_to_open` bytes do not open (`Truncated`), and the
/// count never decreases; once open, the arrival is the table's, the
/// triangles are the whole file's, every frame of a held segment decodes
/// bit for bit as from the whole file and every other frame gives
/// `SegmentNotArrived` with the bytes it needs.
fn every_prefix_opened_afresh(name: &str, bytes: &[u8]) {
    let info = Info::parse(bytes).unwrap();
    let want = reference(bytes);
    let v = info.vertex_count as usize;
    let mut work = vec![0i32; info.work_words()];
    let mut previous = 0;
    for len in 0..=bytes.len() {
        let prefix = &bytes[..len];
        let needed = Info::bytes_to_open(prefix).unwrap();
        assert!(needed >= previous, "{name}: {len}: {needed} < {previous}");
        previous = needed;
        if len < needed {
            assert!(needed <= info.open_bytes(), "{name}: {len}");
            assert_eq!(
                Decoder::open_prefix(prefix, &mut work).err(),
                Some(Error::Truncated),
                "{name}: {len} of {needed}"
            );
            assert_eq!(
                Progressive::open(prefix, &mut work).err(),
                Some(Error::Truncated)
            );
            continue;
        }
        assert_eq!(needed, info.open_bytes(), "{name}: {len}");
        assert_eq!(Info::parse_prefix(prefix), Ok(info), "{name}: {len}");
        let mut dec = Decoder::open_prefix(prefix, &mut work).unwrap();
        let arrival = dec.arrival();
        assert_eq!(
            arrival,
            expected_arrival(&info, bytes, len),
            "{name}: {len}"
        );
        assert_eq!(arrival.is_complete(), len == bytes.len());
        assert_eq!(dec.finish().is_ok(), len == bytes.len());
        let mut tris = vec![[0u32; 3]; info.triangle_count as usize];
        let first = info.segment(bytes, 0).unwrap().byte_range().end;
        if len < first {
            assert_eq!(
                dec.triangles(&mut tris),
                Err(Error::SegmentNotArrived {
                    segment: 0,
                    needed: first as u64
                })
            );
        } else {
            dec.triangles(&mut tris).unwrap();
            assert_eq!(tris, want.triangles, "{name}: {len}");
        }
        let mut grid = vec![[0i32; 3]; v];
        for f in 0..info.frame_count {
            let s = info.segment_of_frame(bytes, f).unwrap();
            let end = s.byte_range().end;
            if end <= len {
                dec.seek(f).unwrap();
                dec.decode_frame(f, &mut grid).unwrap();
                assert_eq!(grid, want.frames[f as usize], "{name}: {len}, frame {f}");
            } else {
                let refused = Err(Error::SegmentNotArrived {
                    segment: s.index,
                    needed: end as u64,
                });
                assert_eq!(dec.decode_frame(f, &mut grid), refused, "{name}: {len}");
                assert_eq!(dec.seek(f), refused, "{name}: {len}");
            }
        }
    }
}

#[test]
fn every_prefix_of_the_segmented_vector() {
    if let Some(bytes) = segmented() {
        every_prefix_opened_afresh("segments3", &bytes);
    }
}

#[test]
fn a_file_of_one_segment_decodes_once_whole() {
    for name in ["wrap.dym", "wide.dym", "tetra.dym"] {
        let bytes = read(name);
        every_prefix_opened_afresh(name, &bytes);
        let info = Info::parse(&bytes).unwrap();
        assert!(!info.is_segmented());
        // Open after the global chunks.
        assert_eq!(
            info.open_bytes(),
            info.chunks[Chunk::Clus.index()].offset as usize
        );
    }
}

/// One stream fed a byte at a time: every prefix length, the frames of each
/// segment decoded when it arrives and equal to the whole file's.
#[test]
fn the_segmented_vector_fed_a_byte_at_a_time() {
    if let Some(bytes) = segmented() {
        let cuts: Vec<usize> = (0..=bytes.len()).collect();
        assert_eq!(fed(&bytes, &cuts).unwrap().unwrap(), reference(&bytes));
    }
}

/// A segment's frames decode from the header, the global chunks, the
/// table and its own bytes: the bytes before it are enough, the ones after
/// it never needed.
#[test]
fn a_segment_decodes_from_the_bytes_up_to_its_end() {
    let Some(bytes) = segmented() else { return };
    let info = Info::parse(&bytes).unwrap();
    let want = reference(&bytes);
    let mut work = vec![0i32; info.work_words()];
    for s in 0..info.segment_count {
        let seg = info.segment(&bytes, s).unwrap();
        let end = seg.byte_range().end;
        let mut stream = Progressive::open(&bytes[..info.open_bytes()], &mut work).unwrap();
        assert_eq!(stream.arrival().segments, 0);
        let arrival = stream.feed(&bytes[..end]).unwrap();
        assert_eq!(arrival.segments, s + 1);
        let mut dec = stream.decoder(&bytes[..end]).unwrap();
        let f = seg.frames().end - 1;
        dec.seek(f).unwrap();
        let mut grid = vec![[0i32; 3]; info.vertex_count as usize];
        dec.decode_frame(f, &mut grid).unwrap();
        assert_eq!(grid, want.frames[f as usize]);
        // The segment loaded stays held by the stream.
        assert_eq!(stream.segment().index, s);
        assert_eq!(stream.segment().frame_count, seg.frame_count);
    }
}

#[test]
fn a_prefix_too_short_for_the_header_or_the_table_says_how_many_bytes() {
    let Some(bytes) = segmented() else { return };
    let info = Info::parse(&bytes).unwrap();
    let fixed = table_offset(bytes[5]);
    assert_eq!(Info::bytes_to_open(&[]), Ok(8));
    assert_eq!(Info::bytes_to_open(&bytes[..7]), Ok(8));
    assert_eq!(Info::bytes_to_open(&bytes[..8]), Ok(fixed));
    assert_eq!(
        Info::bytes_to_open(&bytes[..fixed]),
        Ok(info.header_bytes())
    );
    let open = info.open_bytes();
    let segt = info.chunks[Chunk::Segt.index()];
    assert_eq!(open, (segt.offset + segt.length) as usize);
    assert_eq!(Info::bytes_to_open(&bytes[..info.header_bytes()]), Ok(open));
    assert_eq!(Info::bytes_to_open(&bytes[..open]), Ok(open));
    // Cut in the table: not open.
    assert_eq!(
        Info::parse_prefix(&bytes[..open - 1]),
        Err(Error::Truncated)
    );
    // Wrong first bytes are known at once.
    assert_eq!(Info::bytes_to_open(b"DX"), Err(Error::BadMagic));
    assert_eq!(
        Info::bytes_to_open(b"DYMS\x04"),
        Err(Error::UnsupportedVersion { version: 4 })
    );
    let mut bad = bytes[..open].to_vec();
    bad[5] |= 0x80;
    assert_eq!(Info::bytes_to_open(&bad), Err(Error::InvalidHeader));
    // A table whose CRC fails, once the table is there.
    let mut bad = bytes[..open].to_vec();
    bad[open - 1] ^= 1;
    assert_eq!(Info::bytes_to_open(&bad[..open - 1]), Ok(open));
    assert_eq!(
        Info::bytes_to_open(&bad),
        Err(Error::ChecksumMismatch { chunk: SEGT_TAG })
    );
}

/// The stream ends early: the table locates segments past the end of the
/// bytes that came, or the last segment is cut. `finish` says so; the
/// frames held decode all the same.
#[test]
fn a_stream_that_ends_early_is_truncated() {
    let Some(bytes) = segmented() else { return };
    let info = Info::parse(&bytes).unwrap();
    let mut work = vec![0i32; info.work_words()];
    let last = info.segment(&bytes, info.segment_count - 1).unwrap();
    for len in [
        info.open_bytes(),
        last.byte_range().start,
        last.byte_range().end - 1,
    ] {
        let mut stream = Progressive::open(&bytes[..len], &mut work).unwrap();
        assert_eq!(stream.finish(), Err(Error::Truncated), "{len}");
        let mut dec = stream.decoder(&bytes[..len]).unwrap();
        assert_eq!(
            dec.seek(last.first_frame),
            Err(Error::SegmentNotArrived {
                segment: last.index,
                needed: bytes.len() as u64
            })
        );
        assert_eq!(dec.finish(), Err(Error::Truncated));
    }
    let stream = Progressive::open(&bytes, &mut work).unwrap();
    assert_eq!(stream.finish(), Ok(()));
}

/// A table whose last segment runs past the stream's end: as a whole file
/// it is `Truncated` (FORMAT.md 1.1); fed, the segments before it decode,
/// it never arrives and the stream's end is `Truncated`.
#[test]
fn a_table_pointing_past_the_end_of_the_stream() {
    let Some(bytes) = segmented() else { return };
    let info = Info::parse(&bytes).unwrap();
    let mut b = bytes.clone();
    // The last entry's COEF length, 100 bytes longer.
    let segt = info.chunks[Chunk::Segt.index()].offset as usize;
    let at = segt + 56 * (info.segment_count as usize - 1) + 48;
    let n = u32::from_le_bytes(b[at..at + 4].try_into().unwrap());
    b[at..at + 4].copy_from_slice(&(n + 100).to_le_bytes());
    reseal(&mut b);
    assert_eq!(Info::parse(&b).err(), Some(Error::Truncated));
    let cuts: Vec<usize> = (0..=b.len()).step_by(97).chain([b.len()]).collect();
    assert_eq!(fed(&b, &cuts).err(), Some(Error::Truncated));
    let mut work = vec![0i32; info.work_words()];
    let stream = Progressive::open(&b, &mut work).unwrap();
    let a = stream.arrival();
    assert_eq!(
        (a.segments, a.needed),
        (info.segment_count - 1, b.len() as u64 + 100)
    );
    assert_eq!(stream.finish(), Err(Error::Truncated));
}

/// Segments in another order than the table's: their CRCs fail when they
/// are loaded (the table locates a segment by the lengths before it, so
/// bytes in another order are another file); the segments still in place
/// decode.
#[test]
fn segments_out_of_order_are_refused_when_loaded() {
    let Some(bytes) = segmented() else { return };
    let info = Info::parse(&bytes).unwrap();
    let s1 = info.segment(&bytes, 1).unwrap().byte_range();
    let s2 = info.segment(&bytes, 2).unwrap().byte_range();
    let mut b = bytes[..s1.start].to_vec();
    b.extend_from_slice(&bytes[s2.clone()]);
    b.extend_from_slice(&bytes[s1.clone()]);
    assert_eq!(b.len(), bytes.len());
    let want = reference(&bytes);
    let mut work = vec![0i32; info.work_words()];
    let mut stream = Progressive::open(&b, &mut work).unwrap();
    let mut dec = stream.decoder(&b).unwrap();
    let mut grid = vec![[0i32; 3]; info.vertex_count as usize];
    dec.decode_frame(0, &mut grid).unwrap();
    assert_eq!(grid, want.frames[0]);
    for s in [1, 2] {
        let f = info.segment(&bytes, s).unwrap().first_frame;
        assert!(
            matches!(dec.seek(f), Err(Error::ChecksumMismatch { .. })),
            "segment {s}"
        );
    }
    // The table's entries swapped to match the bytes' order (resealed):
    // each segment's counts then follow the other segment's bytes.
    let segt = info.chunks[Chunk::Segt.index()].offset as usize;
    let mut t = bytes.clone();
    t.copy_within(segt + 56..segt + 112, segt + 112);
    t[segt + 112..segt + 168].copy_from_slice(&bytes[segt + 56..segt + 112]);
    t[segt + 56..segt + 112].copy_from_slice(&bytes[segt + 112..segt + 168]);
    t[s1.start..].copy_from_slice(&b[s1.start..]);
    reseal(&mut t);
    let fed_result = fed(&t, &[t.len()]);
    assert_eq!(whole(&t).is_ok(), fed_result.is_ok());
    if let Ok(Some(d)) = fed_result {
        // Equal-length segments swapped whole: frames in the other order.
        assert_ne!(d.frames, want.frames);
    }
}

/// Bytes that do not continue the stream: fewer than before, another
/// header, a segment table edited, more than the file.
#[test]
fn bytes_that_do_not_continue_the_stream_are_refused() {
    let Some(bytes) = segmented() else { return };
    let info = Info::parse(&bytes).unwrap();
    let mut work = vec![0i32; info.work_words()];
    let half = info.segment(&bytes, 1).unwrap().byte_range().end;
    let mut stream = Progressive::open(&bytes[..half], &mut work).unwrap();
    assert_eq!(stream.arrival().segments, 2);
    assert_eq!(
        stream.feed(&bytes[..half - 1]).err(),
        Some(Error::StreamChanged)
    );
    let mut other = bytes.clone();
    other[10] ^= 1; // the triangle count
    assert_eq!(stream.feed(&other).err(), Some(Error::StreamChanged));
    reseal(&mut other);
    assert_eq!(stream.feed(&other).err(), Some(Error::StreamChanged));
    let mut other = bytes.clone();
    let segt = info.chunks[Chunk::Segt.index()].offset as usize;
    other[segt] ^= 1; // a segment's frame count, the CRC as it was
    assert_eq!(stream.feed(&other).err(), Some(Error::StreamChanged));
    let mut longer = bytes.clone();
    longer.push(0);
    assert_eq!(stream.feed(&longer).err(), Some(Error::TrailingBytes));
    assert_eq!(stream.decoder(&longer).err(), Some(Error::TrailingBytes));
    // A refused feed changes nothing: the stream goes on.
    let a = stream.feed(&bytes).unwrap();
    assert!(a.is_complete());
    assert_eq!(stream.finish(), Ok(()));
}

#[test]
fn the_new_errors_say_what_to_do() {
    let e = Error::SegmentNotArrived {
        segment: 2,
        needed: 3909,
    };
    assert_eq!(
        e.to_string(),
        "segment 2 has not arrived: it needs the first 3909 bytes of the file"
    );
    assert!(Error::StreamChanged.to_string().contains("continuation"));
}

/// A decoder opened on the whole file with `open_prefix` is the one
/// `Decoder::new` gives.
#[test]
fn open_prefix_on_a_whole_file_is_new() {
    for bytes in segmented().into_iter().chain([read("wrap.dym")]) {
        let info = Info::parse(&bytes).unwrap();
        let mut w1 = vec![0i32; info.work_words()];
        let mut w2 = vec![0i32; info.work_words()];
        let a = Decoder::new(&bytes, &mut w1).unwrap();
        let b = Decoder::open_prefix(&bytes, &mut w2).unwrap();
        assert_eq!(a.segment(), b.segment());
        assert!(b.arrival().is_complete());
        assert_eq!(w1, w2);
    }
}

/// The groups come with the first segment: none before it arrives (a
/// named group is `None`), the file's once `feed` has handed it in (which
/// loads it), and `for_each_vertex` calls nothing before.
#[test]
fn groups_come_with_the_first_segment() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/vectors/parts-groups-24fps.dym");
    let Ok(bytes) = std::fs::read(&p) else { return };
    let info = Info::parse(&bytes).unwrap();
    assert!(info.named_groups > 1);
    let mut w1 = vec![0i32; info.work_words()];
    let whole_decoder = Decoder::new(&bytes, &mut w1).unwrap();
    let want: Vec<_> = (0..info.group_count())
        .map(|g| whole_decoder.group(g).unwrap())
        .collect();
    let mut work = vec![0i32; info.work_words()];
    let mut dec = Decoder::open_prefix(&bytes[..info.open_bytes()], &mut work).unwrap();
    assert!(dec.group(0).is_none());
    let mut called = false;
    dec.for_each_vertex(|_, _, _| called = true);
    assert!(!called);
    dec.feed(&bytes).unwrap();
    let got: Vec<_> = (0..info.group_count())
        .map(|g| dec.group(g).unwrap())
        .collect();
    assert_eq!(got, want);
}
