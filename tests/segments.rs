//! Temporal segments (formats 5 and 6): an animation longer than
//! `--segment-frames` is split into segments of near-equal length, which
//! share one clustering and one set of coefficients (the shared model, by
//! default) or each have a model of their own; any frame decodes from the
//! header, the global chunks, the segment table and its own segment; every
//! malformed table is a typed error.

use dymesh::reseal;
use dymesh_cli::synth::{generate, SynthParams};
use dymesh_decoder::codec::format::{
    Chunk, FLAG_SEGMENTS, FLAG_SHARED_MODEL, SEGMENT_ENTRY_WORDS, SEGT_TAG,
};
use dymesh_decoder::{Decoder, Error, Info};
use dymesh_encoder::encode::segment_ranges;
use dymesh_encoder::metrics::{centroid_deviation_sq, kg_error};
use dymesh_encoder::{decode_all, encode, Animation, ClusterCount, Options, Target};
use std::sync::OnceLock;

const TARGET: f64 = 0.5;

fn animation() -> &'static Animation {
    static ANIM: OnceLock<Animation> = OnceLock::new();
    ANIM.get_or_init(|| {
        generate(&SynthParams {
            around: 16,
            along: 10,
            frames: 90,
        })
    })
}

fn options() -> Options {
    Options {
        target: Target::Kg(TARGET),
        clusters: ClusterCount::Fixed(2),
        refine_rounds: 1,
        segment_frames: 32,
        ..Options::default()
    }
}

/// The three-segment file of [`animation`] (90 frames, at most 32 a
/// segment: 30 + 30 + 30), each segment with its own model.
fn segmented() -> &'static (Vec<u8>, f64) {
    static FILE: OnceLock<(Vec<u8>, f64)> = OnceLock::new();
    FILE.get_or_init(|| three_segments(false))
}

/// The same three segments sharing one model (the default).
fn shared() -> &'static (Vec<u8>, f64) {
    static FILE: OnceLock<(Vec<u8>, f64)> = OnceLock::new();
    FILE.get_or_init(|| three_segments(true))
}

fn three_segments(shared_model: bool) -> (Vec<u8>, f64) {
    let opts = Options {
        shared_model,
        ..options()
    };
    let e = encode(animation(), &opts).expect("encodes");
    assert_eq!(e.segment_frames, vec![30, 30, 30]);
    (e.bytes, e.kg)
}

/// Both layouts of the three segments: own models, then the shared one.
fn both() -> [&'static (Vec<u8>, f64); 2] {
    [segmented(), shared()]
}

#[test]
fn segments_are_near_equal() {
    let lens = |f, n| {
        segment_ranges(f, n)
            .iter()
            .map(|r| r.len())
            .collect::<Vec<_>>()
    };
    assert_eq!(lens(1000, 512), vec![500, 500]);
    assert_eq!(lens(400, 512), vec![400]);
    assert_eq!(lens(1025, 512), vec![342, 342, 341]);
    assert_eq!(lens(7, 1), vec![1; 7]);
    let r = segment_ranges(2003, 500);
    assert_eq!(r.first().unwrap().start, 0);
    assert_eq!(r.last().unwrap().end, 2003);
    assert!(r.windows(2).all(|w| w[0].end == w[1].start));
}

/// The written file meets the KG target over all its frames (each segment
/// met it against its own denominator), measured independently here.
#[test]
fn segmented_file_decodes_within_its_target() {
    for (bytes, kg) in both() {
        decodes_within_target(bytes, *kg);
    }
}

fn decodes_within_target(bytes: &[u8], kg: f64) {
    let info = Info::parse(bytes).unwrap();
    assert!(info.is_segmented());
    assert_eq!(info.flags & FLAG_SEGMENTS, FLAG_SEGMENTS);
    assert_eq!((info.segment_count, info.segment_frames), (3, 30));
    assert_eq!(info.frame_count, 90);
    let decoded = decode_all(bytes).unwrap();
    let measured = kg_error(animation(), &decoded.positions);
    assert!((measured - kg).abs() < 1e-9, "{measured} vs {kg}");
    assert!(measured <= TARGET, "{measured}");
    assert_eq!(
        dymesh::canonical_triangles(&decoded.triangles),
        dymesh::canonical_triangles(&animation().triangles)
    );
    // Segments have their own frames and models, or the shared one.
    let mut first = 0;
    for s in 0..3 {
        let seg = info.segment(bytes, s).unwrap();
        assert_eq!(seg.frames(), first..first + 30);
        assert!(seg.cluster_count <= info.cluster_count);
        assert!(seg.max_basis <= info.max_basis);
        assert_eq!(seg.shared, info.is_shared());
        if seg.shared {
            assert_eq!(seg.cluster_count, info.cluster_count);
            assert_eq!(seg.chunks[0], info.chunks[Chunk::Clus.index()]);
        }
        first += 30;
    }
    // The memory is one segment's: the same file as one segment needs more.
    let whole = encode(
        animation(),
        &Options {
            segment_frames: 90,
            ..options()
        },
    )
    .unwrap();
    let one = Info::parse(&whole.bytes).unwrap();
    assert!(!one.is_segmented());
    assert_eq!(one.segment_count, 1);
    assert!(info.work_words() < one.work_words());
}

/// Every frame decodes from the header, the global chunks, the segment
/// table and its own segment: in a copy of the file whose other segments
/// are garbage, each segment's frames decode exactly as in the clean file.
#[test]
fn a_frame_reads_only_its_segment() {
    for (bytes, _) in both() {
        reads_only_its_segment(bytes);
    }
}

fn reads_only_its_segment(bytes: &[u8]) {
    let info = Info::parse(bytes).unwrap();
    let v = info.vertex_count as usize;
    let reference = decode_all(bytes).unwrap().positions;
    let segt = info.chunks[Chunk::Segt.index()];
    let globals_end = (segt.offset + segt.length) as usize;
    for s in 0..info.segment_count {
        let seg = info.segment(bytes, s).unwrap();
        let mine = seg.byte_range();
        let mut garbled = bytes.to_vec();
        let mut touched = 0usize;
        for (i, b) in garbled.iter_mut().enumerate() {
            if i >= globals_end && !mine.contains(&i) {
                *b ^= 0x5a ^ (i as u8);
            } else {
                touched += 1;
            }
        }
        // Header + globals + table + this segment only.
        assert_eq!(touched, globals_end + mine.len());
        assert!(touched < bytes.len());
        let mut work = vec![0i32; info.work_words()];
        let dec = Decoder::with_segment(&garbled, &mut work, s).unwrap();
        let mut frame = vec![[0f32; 3]; v];
        for f in seg.frames() {
            dec.decode_frame_f32(f, &mut frame).unwrap();
            assert!(same_as_reference(&frame, &reference, f));
        }
        // Loading a garbled segment is a typed error.
        let other = (s + 1) % info.segment_count;
        let mut work = vec![0i32; info.work_words()];
        let mut dec = Decoder::with_segment(&garbled, &mut work, s).unwrap();
        assert!(matches!(
            dec.load_segment(other),
            Err(Error::ChecksumMismatch { .. })
        ));
        // The CRCs are checked before the memory is touched: the segment
        // held still decodes.
        assert_eq!(dec.segment().index, s);
        dec.decode_frame_f32(seg.first_frame, &mut frame).unwrap();
    }
}

/// A frame of another segment is refused until the decoder seeks to it;
/// seeking switches the segment in the same working memory.
#[test]
fn seek_switches_segments() {
    for (bytes, _) in both() {
        seeks(bytes);
    }
}

fn seeks(bytes: &[u8]) {
    let info = Info::parse(bytes).unwrap();
    let v = info.vertex_count as usize;
    let reference = decode_all(bytes).unwrap().positions;
    let mut work = vec![0i32; info.work_words()];
    let mut dec = Decoder::new(bytes, &mut work).unwrap();
    let mut frame = vec![[0f32; 3]; v];
    assert_eq!(
        dec.decode_frame_f32(75, &mut frame),
        Err(Error::SegmentNotLoaded {
            frame: 75,
            loaded: 0
        })
    );
    for f in [75u32, 3, 89, 30, 29, 60, 0] {
        dec.seek(f).unwrap();
        assert_eq!(dec.segment().index, f / 30);
        dec.decode_frame_f32(f, &mut frame).unwrap();
        assert!(same_as_reference(&frame, &reference, f));
    }
    assert_eq!(
        dec.seek(90),
        Err(Error::FrameOutOfRange {
            frame: 90,
            frame_count: 90
        })
    );
    assert!(dec.load_segment(3).is_err());
}

/// Word `w` of segment table entry `s`.
/// Whether `frame` has the bits of frame `f` of `reference` (every frame's
/// positions, x, y, z per vertex).
fn same_as_reference(frame: &[[f32; 3]], reference: &[f32], f: u32) -> bool {
    let want = &reference[f as usize * frame.len() * 3..][..frame.len() * 3];
    frame
        .iter()
        .flatten()
        .zip(want)
        .all(|(a, b)| a.to_bits() == b.to_bits())
}

fn entry_at(info: &Info, s: usize, w: usize) -> usize {
    info.chunks[Chunk::Segt.index()].offset as usize + 4 * (s * SEGMENT_ENTRY_WORDS + w)
}

fn set_word(bytes: &mut [u8], at: usize, value: u32) {
    bytes[at..at + 4].copy_from_slice(&value.to_le_bytes());
}

fn word(bytes: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap())
}

/// The header parse of `bytes` with word `w` of segment table entry `s`
/// replaced by `f` of it, resealed (so that the table's checks and not its
/// CRC see the edit).
fn edit_entry(
    bytes: &[u8],
    info: &Info,
    s: usize,
    w: usize,
    f: &dyn Fn(u32) -> u32,
) -> Result<(), Error> {
    let mut b = bytes.to_vec();
    let at = entry_at(info, s, w);
    let v = f(word(&b, at));
    set_word(&mut b, at, v);
    reseal(&mut b);
    Info::parse(&b).map(|_| ())
}

/// Every malformed segment table is a typed error from the header parse
/// (resealed, so that the table's checks and not its CRC see the edit).
#[test]
fn malformed_segment_tables_are_refused() {
    let (bytes, _) = segmented();
    let info = Info::parse(bytes).unwrap();
    let corrupt = Err(Error::Corrupt { chunk: SEGT_TAG });
    let edited = |s: usize, w: usize, f: &dyn Fn(u32) -> u32| edit_entry(bytes, &info, s, w, f);
    // Frame counts: zero, not summing to the header's, above the maximum.
    assert_eq!(edited(1, 0, &|_| 0), corrupt);
    assert_eq!(edited(1, 0, &|f| f - 1), corrupt);
    assert_eq!(edited(2, 0, &|f| f + 1), corrupt);
    // Counts above the header's maxima.
    assert_eq!(edited(0, 1, &|_| info.cluster_count + 1), corrupt);
    assert_eq!(edited(0, 2, &|_| info.basis_total + 1), corrupt);
    assert_eq!(edited(0, 3, &|_| info.coefficient_count + 1), corrupt);
    assert_eq!(edited(0, 4, &|_| info.max_basis + 1), corrupt);
    assert_eq!(edited(0, 5, &|_| info.basis_words + 1), corrupt);
    assert_eq!(edited(0, 1, &|_| 0), corrupt);
    // A length past the end of the file, or short of it.
    assert_eq!(edited(2, 12, &|n| n + 1), Err(Error::Truncated));
    assert_eq!(edited(2, 12, &|n| n - 1), Err(Error::TrailingBytes));
    assert_eq!(edited(1, 6, &|_| u32::MAX), corrupt);
    // The table's own CRC, unsealed.
    let mut b = bytes.clone();
    let at = entry_at(&info, 0, 0);
    b[at] ^= 1;
    assert_eq!(
        Info::parse(&b).map(|_| ()),
        Err(Error::ChecksumMismatch { chunk: SEGT_TAG })
    );
    // A segment count that does not match the table's entries.
    let count_at = 72 + dymesh_decoder::codec::format::block_bytes(info.flags) - 8;
    for n in [2u32, 4] {
        let mut b = bytes.clone();
        set_word(&mut b, count_at, n);
        reseal(&mut b);
        assert_eq!(Info::parse(&b).map(|_| ()), corrupt, "count {n}");
    }
    // Zero segments, or more than frames: the header's limits.
    for n in [0u32, 91] {
        let mut b = bytes.clone();
        set_word(&mut b, count_at, n);
        reseal(&mut b);
        assert_eq!(Info::parse(&b).map(|_| ()), Err(Error::InvalidHeader));
    }
    // A segment chunk's CRC is checked when the segment is loaded.
    let seg = info.segment(bytes, 1).unwrap();
    let mut b = bytes.clone();
    b[seg.chunks[2].offset as usize] ^= 0x40;
    assert!(Info::parse(&b).is_ok());
    let mut work = vec![0i32; info.work_words()];
    assert_eq!(
        Decoder::with_segment(&b, &mut work, 1).map(|_| ()),
        Err(Error::ChecksumMismatch {
            chunk: Chunk::Mean.tag()
        })
    );
    // Resealed, its decoder sees the edit: a typed error, or a decode.
    reseal(&mut b);
    let mut work = vec![0i32; info.work_words()];
    let _ = Decoder::with_segment(&b, &mut work, 1).map(|_| ());
    // Other versions are refused.
    let mut b = bytes.clone();
    b[4] = 4;
    assert_eq!(
        Info::parse(&b).map(|_| ()),
        Err(Error::UnsupportedVersion { version: 4 })
    );
}

/// A shared model's segment table repeats the model's counts and stores no
/// CLUS or COEF of its own: any other entry is corrupt; a segment's BASI is
/// checked when it is loaded, the shared chunks when the file opens.
#[test]
fn malformed_shared_tables_are_refused() {
    let (bytes, _) = shared();
    let info = Info::parse(bytes).unwrap();
    assert_eq!(info.flags & FLAG_SHARED_MODEL, FLAG_SHARED_MODEL);
    let corrupt = Err(Error::Corrupt { chunk: SEGT_TAG });
    let edited = |s: usize, w: usize, f: &dyn Fn(u32) -> u32| edit_entry(bytes, &info, s, w, f);
    // Counts other than the shared model's (fewer is corrupt here, unlike
    // for a segment of its own).
    for w in 1..5 {
        assert_eq!(edited(1, w, &|n| n - 1), corrupt, "word {w}");
    }
    // A CLUS or COEF of its own (its CRC, resealed, follows its length).
    for w in [6, 12] {
        assert_eq!(edited(2, w, &|n| n + 1), corrupt, "word {w}");
    }
    // BASI and MEAN lengths past the end or short of it.
    assert_eq!(edited(2, 10, &|n| n + 1), Err(Error::Truncated));
    assert_eq!(edited(2, 10, &|n| n - 1), Err(Error::TrailingBytes));
    // The flag without segments is an invalid header.
    let mut b = bytes.clone();
    b[5] &= !FLAG_SEGMENTS;
    reseal(&mut b);
    assert!(Info::parse(&b).is_err());
    // The shared COEF is a global chunk: checked when the file opens.
    let coef = info.chunks[Chunk::Coef.index()];
    let mut b = bytes.clone();
    b[coef.offset as usize] ^= 0x10;
    let mut work = vec![0i32; info.work_words()];
    assert_eq!(
        Decoder::new(&b, &mut work).map(|_| ()),
        Err(Error::ChecksumMismatch {
            chunk: Chunk::Coef.tag()
        })
    );
    // A segment's BASI when it is loaded.
    let seg = info.segment(bytes, 2).unwrap();
    let mut b = bytes.clone();
    b[seg.chunks[1].offset as usize] ^= 0x10;
    let mut work = vec![0i32; info.work_words()];
    let mut dec = Decoder::new(&b, &mut work).unwrap();
    assert_eq!(
        dec.load_segment(2),
        Err(Error::ChecksumMismatch {
            chunk: Chunk::Basi.tag()
        })
    );
    // Resealed, its decoder sees the edit: a typed error, or a decode.
    reseal(&mut b);
    let mut work = vec![0i32; info.work_words()];
    let _ = Decoder::with_segment(&b, &mut work, 2).map(|_| ());
}

/// The shared model codes the coefficients once: the same three segments
/// are smaller than with a model each, within the same target.
#[test]
fn shared_model_is_smaller_than_own_models() {
    let (own, own_kg) = segmented();
    let (shared, shared_kg) = shared();
    eprintln!(
        "own models {} B (KG {own_kg:.4}), shared {} B (KG {shared_kg:.4})",
        own.len(),
        shared.len()
    );
    assert!(shared.len() < own.len());
    assert!(*shared_kg <= TARGET && *own_kg <= TARGET);
}

/// A file of at most `segment_frames` frames is one segment in the
/// layout of format 4 (flag clear, no table).
#[test]
fn short_animations_stay_one_segment() {
    let anim = generate(&SynthParams {
        around: 16,
        along: 6,
        frames: 20,
    });
    let e = encode(&anim, &options()).unwrap();
    let info = Info::parse(&e.bytes).unwrap();
    assert!(!info.is_segmented());
    assert_eq!(info.chunk_count(), 6);
    assert_eq!(info.segment_frames, 20);
    assert_eq!(e.segment_frames, vec![20]);
}

/// Per-frame KG error (percent) of `decoded` against `anim`:
/// `100 ||B_f - B~_f|| / ||B_f - E(B_f)||`.
fn per_frame_kg(anim: &Animation, decoded: &[f32]) -> Vec<f64> {
    let n = 3 * anim.vertex_count;
    anim.positions
        .chunks_exact(n)
        .zip(decoded.chunks_exact(n))
        .map(|(a, d)| {
            let err: f64 = a
                .iter()
                .zip(d)
                .map(|(x, y)| (f64::from(*x) - f64::from(*y)).powi(2))
                .sum();
            100.0 * (err / centroid_deviation_sq(a)).sqrt()
        })
        .collect()
}

/// No pop where segments meet: a frame at a border between two segments
/// is coded about as well as its segment's average (the segments are
/// fitted past their borders and weigh their border frames up; without
/// that, the frames at the ends of a segment have its largest errors).
#[test]
fn border_frames_are_coded_like_inner_ones() {
    for (bytes, _) in both() {
        borders_like_inner(bytes);
    }
}

fn borders_like_inner(bytes: &[u8]) {
    let decoded = decode_all(bytes).unwrap();
    let kg = per_frame_kg(animation(), &decoded.positions);
    let mut ratios = Vec::new();
    for (s, seg) in segment_ranges(90, 32).iter().enumerate() {
        let mean = kg[seg.clone()].iter().sum::<f64>() / seg.len() as f64;
        if s > 0 {
            ratios.push(kg[seg.start] / mean);
        }
        if seg.end < 90 {
            ratios.push(kg[seg.end - 1] / mean);
        }
    }
    let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
    let most = ratios.iter().fold(0.0f64, |m, r| m.max(*r));
    eprintln!("border frames / their segment's mean KG: {ratios:.3?}");
    // Own models weigh their borders up (below 1 on average, 1.47 without);
    // a shared model fits each frame's basis rows alone, so a border frame
    // is coded like any other: within a few percent of its segment's mean,
    // as the content varies.
    let info = Info::parse(bytes).unwrap();
    let allowed = if info.is_shared() { 1.05 } else { 1.0 };
    assert!(mean <= allowed, "{ratios:?}");
    assert!(most <= 1.2, "{ratios:?}");
}

/// Regression (`decoding own output: invalid or out-of-limits header`): a
/// segment of 2 frames fitted on 4 got more basis vectors than its own 6
/// values allow; the cut keeps at most as many as the frames have values.
#[test]
fn segments_of_two_frames_keep_at_most_six_basis_vectors() {
    let anim = generate(&SynthParams {
        around: 16,
        along: 6,
        frames: 12,
    });
    let opts = Options {
        segment_frames: 2,
        ..options()
    };
    let e = encode(&anim, &opts).expect("encodes");
    assert_eq!(e.segment_frames, vec![2; 6]);
    let info = Info::parse(&e.bytes).unwrap();
    assert!(info.max_basis <= 6, "{}", info.max_basis);
    let decoded = decode_all(&e.bytes).unwrap();
    assert!(kg_error(&anim, &decoded.positions) <= TARGET);
}

/// Regression (session 26): chicken played forward then backward (800
/// frames, two segments of 400) lost the shared model. A segment's
/// least-squares basis row passed 16 bits by 0.4 % at the subsample's
/// shift, so every step factor failed and the file fell back to
/// independent segments, 35 % larger (146,956 B against 109,258). The
/// value now saturates, its error measured with the rest.
#[test]
fn shared_model_saturates_a_basis_value_a_segment_pushes_past_16_bits() {
    let Some(dir) = dymesh::corpus_dir() else {
        return;
    };
    let anim =
        dymesh_encoder::io::load_animation(&[dir.join("chicken.obj"), dir.join("chicken.pc2")])
            .unwrap();
    let per_frame = 3 * anim.vertex_count;
    let mut positions = anim.positions.clone();
    for f in (0..anim.frame_count).rev() {
        positions.extend_from_slice(&anim.positions[f * per_frame..(f + 1) * per_frame]);
    }
    let there_and_back = Animation {
        frame_count: 2 * anim.frame_count,
        positions,
        ..anim.clone()
    };
    let e = encode(&there_and_back, &Options::default()).unwrap();
    let info = Info::parse(&e.bytes).unwrap();
    assert_eq!(info.segment_count, 2);
    assert!(
        info.is_shared(),
        "{} bytes, independent segments",
        e.bytes.len()
    );
    let decoded = decode_all(&e.bytes).unwrap();
    let measured = kg_error(&there_and_back, &decoded.positions);
    assert!(measured <= 0.1, "{measured}");
    // Smaller than the independent segments that met the target before.
    assert!(e.bytes.len() < 120_000, "{} bytes", e.bytes.len());
}
