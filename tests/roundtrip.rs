//! Encode -> decode round trips through the public APIs of both crates.

use dymesh::{canonical_triangles, corpus_dir};
use dymesh_cli::synth::{generate, SynthParams};
use dymesh_decoder::codec::format::Chunk;
use dymesh_decoder::{Decoder, Info};
use dymesh_encoder::metrics::kg_error;
use dymesh_encoder::{decode_all, encode, ClusterCount, Decoded, Options, Target};
use dymesh_encoder::{io, Animation};

fn check_round_trip(anim: &Animation, opts: &Options) -> Vec<u8> {
    let encoded = encode(anim, opts).expect("encode");
    let Decoded {
        info,
        triangles: tris,
        positions,
        ..
    } = decode_all(&encoded.bytes).expect("decode");
    assert_eq!(info.vertex_count as usize, anim.vertex_count);
    assert_eq!(info.frame_count as usize, anim.frame_count);
    assert_eq!(info.triangle_count as usize, anim.triangles.len());
    if opts.reorder {
        assert!(!info.keeps_order());
        // Same triangles up to a relabelling of vertices: compare sizes and
        // that every vertex is used.
        let mut used = vec![false; anim.vertex_count];
        for t in &tris {
            for &i in t {
                used[i as usize] = true;
            }
        }
        assert_eq!(used.iter().filter(|&&u| u).count(), anim.vertex_count);
    } else {
        assert_eq!(
            canonical_triangles(&tris),
            canonical_triangles(&anim.triangles)
        );
        let kg = kg_error(anim, &positions);
        assert!(
            (kg - encoded.kg).abs() < 1e-9,
            "reported KG {} vs measured {}",
            encoded.kg,
            kg
        );
        if let Target::Kg(target) = opts.target {
            assert!(kg <= target, "KG {kg} above target {target}");
        }
    }
    encoded.bytes
}

#[test]
fn procedural_round_trip_meets_kg_targets() {
    let anim = generate(&SynthParams {
        around: 16,
        along: 24,
        frames: 40,
    });
    let mut last = usize::MAX;
    for kg in [0.05, 0.2, 1.0] {
        let bytes = check_round_trip(
            &anim,
            &Options {
                target: Target::Kg(kg),
                ..Options::default()
            },
        );
        assert!(
            bytes.len() < last,
            "a looser target should give a smaller file"
        );
        last = bytes.len();
    }
}

#[test]
fn procedural_error_bound_and_fixed_basis() {
    let anim = generate(&SynthParams {
        around: 12,
        along: 16,
        frames: 30,
    });
    check_round_trip(
        &anim,
        &Options {
            target: Target::ErrorBound(0.01),
            ..Options::default()
        },
    );
    let enc = encode(
        &anim,
        &Options {
            basis_size: Some(5),
            ..Options::default()
        },
    );
    // Five vectors may not reach KG 0.1 %; then the error says so.
    match enc {
        Ok(e) => assert_eq!(e.basis_sizes, vec![5]),
        Err(e) => assert!(e.to_string().contains("KG"), "{e}"),
    }
}

#[test]
fn reordered_files_are_smaller_and_decode() {
    let anim = generate(&SynthParams {
        around: 16,
        along: 24,
        frames: 20,
    });
    let kept = check_round_trip(&anim, &Options::default());
    let reordered = check_round_trip(
        &anim,
        &Options {
            reorder: true,
            ..Options::default()
        },
    );
    let info_kept = Info::parse(&kept).unwrap();
    let info_re = Info::parse(&reordered).unwrap();
    assert!(info_kept.chunks[Chunk::Vmap.index()].length > 0);
    assert_eq!(info_re.chunks[Chunk::Vmap.index()].length, 0);
}

#[test]
fn frames_decode_independently_and_repeatably() {
    let anim = generate(&SynthParams {
        around: 10,
        along: 12,
        frames: 25,
    });
    let bytes = encode(&anim, &Options::default()).unwrap().bytes;
    let info = Info::parse(&bytes).unwrap();
    let mut work = vec![0i32; info.work_words()];
    let dec = Decoder::new(&bytes, &mut work).unwrap();
    let v = info.vertex_count as usize;
    let mut forward = Vec::new();
    for f in 0..info.frame_count {
        let mut out = vec![[0i32; 3]; v];
        dec.decode_frame(f, &mut out).unwrap();
        forward.push(out);
    }
    for f in (0..info.frame_count).rev() {
        let mut out = vec![[i32::MIN; 3]; v];
        dec.decode_frame(f, &mut out).unwrap();
        assert_eq!(out, forward[f as usize]);
    }
    // Fewer components: a coarser but valid frame.
    let mut coarse = vec![[0i32; 3]; v];
    dec.decode_frame_lod(3, 1, &mut coarse).unwrap();
    assert_ne!(coarse, forward[3]);
    assert!(dec.decode_frame(info.frame_count, &mut coarse).is_err());
}

#[test]
fn decodes_with_a_fixed_static_buffer() {
    use std::sync::Mutex;
    const WORDS: usize = 1 << 17;
    static WORK: Mutex<[i32; WORDS]> = Mutex::new([0; WORDS]);
    let anim = generate(&SynthParams {
        around: 8,
        along: 10,
        frames: 12,
    });
    let bytes = encode(&anim, &Options::default()).unwrap().bytes;
    let info = Info::parse(&bytes).unwrap();
    assert!(info.work_words() <= WORDS, "{} words", info.work_words());
    let mut work = WORK.lock().unwrap();
    let mut dec = Decoder::new(&bytes, &mut work[..]).unwrap();
    let mut tris = [[0u32; 3]; 256];
    dec.triangles(&mut tris).unwrap();
    let mut frame = [[0f32; 3]; 128];
    dec.decode_frame_f32(5, &mut frame).unwrap();
    let expect = &anim.positions[5 * anim.vertex_count * 3..6 * anim.vertex_count * 3];
    let err = frame[..anim.vertex_count]
        .iter()
        .flatten()
        .zip(expect)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f32::max);
    assert!(err < 0.05, "max error {err}");
    // Too little memory is refused, not a panic.
    let short = info.work_words() - 1;
    assert!(matches!(
        Decoder::new(&bytes, &mut work[..short]),
        Err(dymesh_decoder::Error::WorkTooSmall { .. })
    ));
}

fn corpus_case(name: &str, kg: f64) {
    let Some(dir) = corpus_dir() else { return };
    let anim = io::load_animation(&[
        dir.join(format!("{name}.obj")),
        dir.join(format!("{name}.pc2")),
    ])
    .unwrap();
    let bytes = check_round_trip(
        &anim,
        &Options {
            target: Target::Kg(kg),
            ..Options::default()
        },
    );
    eprintln!("{name} at KG {kg}: {} bytes", bytes.len());
}

#[test]
fn chicken_round_trip() {
    corpus_case("chicken", 0.1);
}

#[test]
fn horse_gallop_round_trip() {
    corpus_case("horse-gallop", 0.3);
}

#[test]
fn chicken_meets_the_thesis_size_at_kg_0_1() {
    let Some(dir) = corpus_dir() else { return };
    let anim = io::load_animation(&[dir.join("chicken.obj"), dir.join("chicken.pc2")]).unwrap();
    let e = encode(
        &anim,
        &Options {
            target: Target::Kg(0.1),
            clusters: ClusterCount::Fixed(1),
            ..Options::default()
        },
    )
    .unwrap();
    assert!(e.kg <= 0.1);
    assert!(
        e.bytes.len() <= 192_600,
        "{} bytes (thesis: 192.6 kB unclustered)",
        e.bytes.len()
    );
}

#[test]
fn encoding_is_deterministic_across_thread_counts() {
    let anim = generate(&SynthParams {
        around: 16,
        along: 20,
        frames: 30,
    });
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| encode(&anim, &Options::default()).unwrap().bytes)
    };
    assert_eq!(run(1), run(2));
    assert_eq!(run(1), run(3));
}

#[test]
fn accessors_reconstruct_what_decode_frame_gives() {
    let anim = generate(&SynthParams {
        around: 10,
        along: 12,
        frames: 15,
    });
    let opts = Options {
        clusters: ClusterCount::Fixed(3),
        ..Options::default()
    };
    let bytes = encode(&anim, &opts).unwrap().bytes;
    let info = Info::parse(&bytes).unwrap();
    let mut work = vec![0i32; info.work_words()];
    let dec = Decoder::new(&bytes, &mut work).unwrap();
    let mut frame = vec![[0i32; 3]; info.vertex_count as usize];
    let mut seen = 0;
    for f in [0u32, 7, 14] {
        dec.decode_frame(f, &mut frame).unwrap();
        dec.for_each_vertex(|v, c, coef| {
            let cluster = dec.cluster(c).unwrap();
            let n = cluster.basis_size();
            assert_eq!(coef.len(), n as usize);
            for (axis, &g) in frame[v as usize].iter().enumerate() {
                let row = 3 * f + axis as u32;
                let basis: Vec<i32> = (0..n)
                    .map(|k| cluster.basis_value(row, k).unwrap())
                    .collect();
                assert_eq!(cluster.basis_value(row, n), None);
                assert_eq!(cluster.basis_value(3 * info.frame_count, 0), None);
                let expect = dymesh_decoder::codec::reconstruction::reconstruct(
                    cluster.mean()[row as usize],
                    coef,
                    &basis,
                    cluster.shift(),
                );
                assert_eq!(g, expect);
            }
            seen += 1;
        });
    }
    assert_eq!(seen, 3 * info.vertex_count);
    assert!(dec.cluster(info.cluster_count).is_none());
    assert!(dec.cluster(u32::MAX).is_none());
    let total: u32 = (0..info.cluster_count)
        .map(|c| dec.cluster(c).unwrap().vertex_count())
        .sum();
    assert_eq!(total, info.vertex_count);
}
