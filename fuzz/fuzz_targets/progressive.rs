//! Progressive decoding: a file split at arbitrary points and fed in
//! order (`Progressive::open`, `feed`, `decoder`, `finish`). Nothing
//! panics; frames decode only once their segment has arrived (else
//! `SegmentNotArrived`); and the stream agrees with the whole file: both
//! refuse it, or both decode the same triangles and frames (a file a
//! careful caller refuses from its header is left at that).
//!
//! Input: `[flags, n, n cuts as u16, file...]`; with bit 0 of `flags` the
//! file's container is resealed (`dymesh_fuzz::reseal`) so that the fuzzer
//! gets past the CRCs. The seeds are the conformance vectors (the
//! three-segment one among them) with a few cuts.
#![no_main]

use dymesh_fuzz::{decode_everything, feed_in_pieces, reseal, Cursor};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut c = Cursor::new(data);
    let flags = c.u8();
    let n = c.u8() % 16;
    let mut cuts: Vec<usize> = (0..n).map(|_| c.u16() as usize).collect();
    let file = if flags & 1 != 0 {
        reseal(c.rest())
    } else {
        c.rest().to_vec()
    };
    cuts.sort_unstable();
    cuts.push(file.len());
    let whole = decode_everything(&file);
    let fed = feed_in_pieces(&file, &cuts);
    match (&whole, &fed) {
        (Ok(Some(a)), Ok(Some(b))) => {
            assert_eq!(a.triangles, b.triangles, "triangles differ");
            assert_eq!(a.frames, b.frames, "frames differ");
        }
        // Refused from the header by a careful caller (too much working
        // memory): the stream cannot know yet that the file is cut.
        (Ok(None) | Err(_), Ok(None)) | (Err(_), Err(_)) => {}
        _ => panic!(
            "whole {:?}, fed {:?}",
            whole.as_ref().map(|d| d.is_some()),
            fed.as_ref().map(|d| d.is_some())
        ),
    }
});
