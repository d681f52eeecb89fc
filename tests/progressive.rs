//! Progressive decoding of encoder-made files (issue 14 item 3): a file of
//! several temporal segments fed a byte at a time decodes, segment by
//! segment as they arrive, exactly the frames of the whole file; a frame
//! whose segment has not arrived is `SegmentNotArrived`; the segment table
//! edits a stream can bring (lengths past the end, entries or segments
//! swapped, emptied segments) give the same verdict fed as whole. The
//! decoder's `tests/progressive.rs` does the same on the conformance
//! vector.

#[path = "../decoder/tests/common/mod.rs"]
mod common;

use common::sweep::{self, Rng};
use common::{fed, fed_agrees, whole};
use dymesh_cli::synth::{generate, SynthParams};
use dymesh_decoder::{Decoder, Error, Info, Progressive};
use dymesh_encoder::{encode, ClusterCount, Options, Target};
use std::sync::OnceLock;

/// Four segments of 12 frames (48 frames, at most 12 a segment).
fn segmented() -> &'static [u8] {
    static FILE: OnceLock<Vec<u8>> = OnceLock::new();
    FILE.get_or_init(|| {
        let anim = generate(&SynthParams {
            around: 10,
            along: 6,
            frames: 48,
        });
        let options = Options {
            target: Target::Kg(0.5),
            clusters: ClusterCount::Fixed(2),
            refine_rounds: 1,
            segment_frames: 12,
            ..Options::default()
        };
        let e = encode(&anim, &options).expect("encodes");
        assert_eq!(e.segment_frames, vec![12; 4]);
        e.bytes
    })
}

#[test]
fn fed_a_byte_at_a_time_it_decodes_as_the_whole_file() {
    let bytes = segmented();
    let info = Info::parse(bytes).unwrap();
    assert_eq!(info.segment_count, 4);
    let cuts: Vec<usize> = (0..=bytes.len()).collect();
    let want = whole(bytes).unwrap().unwrap();
    assert_eq!(want.frames.len(), 48);
    assert_eq!(fed(bytes, &cuts).unwrap().unwrap(), want);
}

/// Around each segment's end (one byte short, exactly, one more) a decoder
/// opened afresh decodes every frame of the segments held, bit for bit,
/// and refuses the others with the bytes they need.
#[test]
fn at_each_segment_border_exactly_the_held_frames_decode() {
    let bytes = segmented();
    let info = Info::parse(bytes).unwrap();
    let want = whole(bytes).unwrap().unwrap();
    let mut work = vec![0i32; info.work_words()];
    let mut grid = vec![[0i32; 3]; info.vertex_count as usize];
    for s in 0..info.segment_count {
        let end = info.segment(bytes, s).unwrap().byte_range().end;
        for len in [end - 1, end, (end + 1).min(bytes.len())] {
            let mut stream = Progressive::open(&bytes[..len], &mut work).unwrap();
            let held = stream.arrival().segments;
            assert_eq!(held, if len < end { s } else { s + 1 }, "{len}");
            let mut dec = stream.decoder(&bytes[..len]).unwrap();
            for f in 0..info.frame_count {
                let seg = info.segment_of_frame(bytes, f).unwrap();
                if seg.index < held {
                    dec.seek(f).unwrap();
                    dec.decode_frame(f, &mut grid).unwrap();
                    assert_eq!(grid, want.frames[f as usize], "frame {f} at {len}");
                } else {
                    assert_eq!(
                        dec.decode_frame(f, &mut grid),
                        Err(Error::SegmentNotArrived {
                            segment: seg.index,
                            needed: seg.byte_range().end as u64
                        })
                    );
                }
            }
        }
    }
}

/// The prefix a frame needs is the header, the global chunks, the table
/// and the segments up to its own: what `Decoder::with_segment` reads.
#[test]
fn a_frame_needs_the_bytes_up_to_its_segment_only() {
    let bytes = segmented();
    let info = Info::parse(bytes).unwrap();
    let mut work = vec![0i32; info.work_words()];
    let last = info.segment(bytes, info.segment_count - 1).unwrap();
    let prefix = &bytes[..last.byte_range().start];
    let mut dec = Decoder::open_prefix(prefix, &mut work).unwrap();
    assert_eq!(dec.arrival().segments, info.segment_count - 1);
    assert_eq!(dec.seek(last.first_frame - 1), Ok(()));
    assert!(matches!(
        dec.seek(last.first_frame),
        Err(Error::SegmentNotArrived { .. })
    ));
    assert_eq!(dec.finish(), Err(Error::Truncated));
}

#[test]
fn segment_table_edits_agree_fed_and_whole() {
    sweep::segment_tables("segmented", segmented(), 300, &mut Rng(77));
}

#[test]
fn cut_streams_are_refused_and_random_splits_agree() {
    let bytes = segmented();
    let mut rng = Rng(0xC0FF_EE00_1234_5678);
    for cut in (0..bytes.len()).step_by(41) {
        assert!(fed(&bytes[..cut], &[cut / 3, cut]).is_err(), "{cut}");
    }
    for round in 0..40 {
        let cuts = sweep::random_cuts(bytes.len(), &mut rng);
        assert!(fed_agrees(bytes, &cuts, &|| format!(
            "round {round}: {cuts:?}"
        )));
    }
}
