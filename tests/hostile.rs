//! Hostile files: truncations, bit flips, and random chunk bodies behind a
//! valid header and valid CRCs must give a typed error or a valid decode,
//! never a panic, an out-of-bounds access or an endless loop.

// The decoder's test helpers: its `decode_everything` (every output checked
// within bounds) and the sweeps its own `hostile_sweep.rs` runs on the vectors.
#[path = "../decoder/tests/common/mod.rs"]
mod common;

use common::decode_everything;
use common::sweep::{self, Rng};
use dymesh::reseal;
use dymesh_cli::synth::{generate, SynthParams};
use dymesh_decoder::{Decoder, Error, Info};
use dymesh_encoder::{encode, Options};

fn sample_file() -> Vec<u8> {
    let anim = generate(&SynthParams {
        around: 6,
        along: 5,
        frames: 8,
    });
    encode(&anim, &Options::default()).unwrap().bytes
}

/// A small animation with every part of format 3's mesh coding: two fans
/// at one vertex (an alias), welded copies (extra members), a degenerate
/// and a duplicate triangle (side triangles, a cut edge), an unused vertex,
/// two named groups and a time base.
fn mesh_sample_file() -> Vec<u8> {
    use dymesh_encoder::{FrameRate, Group, TimeBase};
    // Two square pyramids (apex 0 shared: a bow-tie), vertex 9 a copy of
    // vertex 1, vertex 10 unused.
    let base = [
        [0.0f32, 0.0, 0.0],
        [1.0, 1.0, 1.0],
        [-1.0, 1.0, 1.0],
        [-1.0, -1.0, 1.0],
        [1.0, -1.0, 1.0],
        [1.0, 1.0, -1.0],
        [-1.0, 1.0, -1.0],
        [-1.0, -1.0, -1.0],
        [1.0, -1.0, -1.0],
        [1.0, 1.0, 1.0],
        [0.0, 0.0, 3.0],
    ];
    let frames = 6;
    let mut positions = vec![];
    for f in 0..frames {
        let s = 1.0 + 0.1 * f as f32;
        for p in base {
            positions.extend([p[0] * s, p[1], p[2] + 0.05 * f as f32]);
        }
    }
    let triangles = vec![
        [0, 9, 2],
        [0, 2, 3],
        [0, 3, 4],
        [0, 4, 1],
        [1, 2, 3],
        [1, 3, 4],
        [0, 6, 5],
        [0, 7, 6],
        [0, 8, 7],
        [0, 5, 8],
        [5, 6, 7],
        [5, 7, 8],
        [3, 3, 4],
        [0, 6, 5],
    ];
    let anim = dymesh_encoder::Animation {
        vertex_count: base.len(),
        frame_count: frames,
        positions,
        triangles,
        groups: vec![
            Group {
                name: "upper".into(),
                vertices: 0..5,
                triangles: 0..6,
            },
            Group {
                name: "lower".into(),
                vertices: 5..11,
                triangles: 6..14,
            },
        ],
        time: Some(TimeBase {
            rate: FrameRate {
                numerator: 24,
                denominator: 1,
            },
            start: 0.5,
        }),
    };
    let bytes = encode(&anim, &Options::default()).unwrap().bytes;
    let info = Info::parse(&bytes).unwrap();
    assert!(info.alias_count > 0 && info.side_triangle_count > 0);
    assert!(info.extra_member_count() > 0 && info.named_groups == 2);
    assert_eq!(info.frame_rate(), Some((24, 1)));
    bytes
}

/// Both samples.
fn samples() -> [Vec<u8>; 2] {
    [sample_file(), mesh_sample_file()]
}

#[test]
fn the_samples_decode() {
    for s in samples() {
        decode_everything(&s).unwrap();
    }
}

#[test]
fn every_truncation_is_an_error() {
    for (i, bytes) in samples().iter().enumerate() {
        sweep::truncations(&format!("sample {i}"), bytes);
    }
}

#[test]
fn every_bit_flip_is_detected() {
    for (i, bytes) in samples().iter().enumerate() {
        sweep::bit_flips(&format!("sample {i}"), bytes);
    }
}

#[test]
fn random_chunk_bodies_behind_valid_crcs_never_panic() {
    for (i, bytes) in samples().iter().enumerate() {
        let mut outcomes = [0usize; 2];
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        sweep::random_bodies(&format!("sample {i}"), bytes, 4000, &mut rng, &mut outcomes);
        // Most random edits are caught as corrupt data.
        assert!(outcomes[0] > outcomes[1], "{outcomes:?}");
    }
}

#[test]
fn random_header_fields_never_panic() {
    for (i, bytes) in samples().iter().enumerate() {
        sweep::random_header_fields(&format!("sample {i}"), bytes, 4000, &mut Rng(12345));
    }
}

#[test]
fn a_header_claiming_2_pow_31_vertices_is_refused_from_the_header() {
    let mut b = sample_file();
    b[8..12].copy_from_slice(&(1u32 << 31).to_le_bytes());
    reseal(&mut b);
    assert_eq!(Info::parse(&b), Err(Error::InvalidHeader));
}

/// A basis step of 2^31 or more over an all-zero column (no encoder writes
/// one: steps are 16-bit) passed the 16-bit check as a negative `i32`, and
/// the width stored beside it came back as nearly 2^32: with overflow checks
/// a panic when the rows were packed, without them garbage widths. Every
/// step above 32767 is now `Corrupt { BASI }`, like 32768 always was.
#[test]
fn basis_steps_beyond_16_bits_are_corrupt() {
    for step in [1u32 << 31, u32::MAX, 32768] {
        assert_basi_corrupt(&with_zero_basis_columns(step, 0), &format!("step {step}"));
    }
}

/// `file` decodes, without a panic, to `Corrupt { BASI }`.
fn assert_basi_corrupt(file: &[u8], what: &str) {
    let r = std::panic::catch_unwind(|| decode_everything(file));
    assert_eq!(
        r.unwrap_or_else(|_| panic!("{what}: decoder panicked")),
        Err(Error::Corrupt {
            chunk: dymesh_decoder::codec::format::tag(b"BASI")
        }),
        "{what}"
    );
}

/// Format 7's series lag (FORMAT.md section 7) names a frame before the
/// one it predicts: a lag of the frame count or more is `Corrupt { BASI }`,
/// and one below it decodes.
#[test]
fn a_series_lag_past_the_frames_is_corrupt() {
    let frames = Info::parse(&sample_file()).unwrap().frame_count;
    for lag in [frames, frames + 1, 1 << 20] {
        assert_basi_corrupt(&with_zero_basis_columns(1, lag), &format!("lag {lag}"));
    }
    assert!(decode_everything(&with_zero_basis_columns(1, frames - 1)).is_ok());
}

/// [`sample_file`] with every basis column zero, each coded with step
/// multiplier `step` and lag `lag`.
fn with_zero_basis_columns(step: u32, lag: u32) -> Vec<u8> {
    use dymesh_decoder::codec::format::Chunk;
    use dymesh_decoder::codec::packing::packed_words;
    use dymesh_decoder::codec::series::{
        code_series, Series, SeriesModels, TemporalPredictor, TimePrediction, SERIES_MODEL_WORDS,
    };
    use dymesh_encoder::bitstream::range::RangeEncoder;
    let bytes = sample_file();
    let info = Info::parse(&bytes).unwrap();
    let sizes: Vec<u32> = {
        let mut work = vec![0i32; info.work_words()];
        let dec = Decoder::new(&bytes, &mut work).unwrap();
        (0..info.cluster_count)
            .map(|c| dec.cluster(c).unwrap().basis_size())
            .collect()
    };
    assert!(sizes.iter().any(|&n| n > 0));
    let frames = info.frame_count as usize;
    let body = |c: Chunk| {
        let e = info.chunks[c.index()];
        bytes[e.offset as usize..][..e.length as usize].to_vec()
    };
    // Every column zero: one bit per column and row.
    let mut basi = RangeEncoder::new();
    let mut model_words = vec![0i32; SERIES_MODEL_WORDS];
    let mut models = SeriesModels::new(&mut model_words);
    let mut history = vec![0i32; frames];
    let mut words = 0;
    let prediction = TimePrediction {
        predictor: TemporalPredictor::Zero,
        lag,
    };
    for &n in &sizes {
        for k in 0..n as usize {
            let series = Series {
                values: &mut vec![0i32; 3 * frames],
                stride: 1,
                frames,
            };
            code_series(
                &mut basi,
                &mut models,
                k,
                (step, prediction),
                series,
                &mut history,
            );
        }
        words += packed_words(3 * frames, n as usize) as u32;
    }
    let mut bodies = Chunk::ALL.map(body);
    bodies[Chunk::Basi.index()] = basi.finish();
    let mut header = info;
    header.basis_words = words;
    header
        .set_chunks(bodies.each_ref().map(Vec::as_slice))
        .unwrap();
    let mut file = vec![0u8; header.header_bytes()];
    header.write_into(&mut file).unwrap();
    file.extend(bodies.concat());
    file
}
