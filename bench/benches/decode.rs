//! Criterion benchmarks of the decoder: setup (`Decoder::new`) and the
//! decoding of all frames to `f32`, on the corpus (when `shared/data` is
//! there) and on a procedural animation.
//!
//! `cargo bench -p dymesh-bench`

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use dymesh_bench::{corpus_files, data_dir};
use dymesh_cli::synth::{generate, SynthParams};
use dymesh_decoder::{Decoder, Info};
use dymesh_encoder::io;
use dymesh_encoder::{encode, ClusterCount, Options};
use std::hint::black_box;

fn bench_bytes(c: &mut Criterion, name: &str, bytes: &[u8]) {
    let info = Info::parse(bytes).expect("valid file");
    let (v, f) = (info.vertex_count as usize, info.frame_count as usize);
    let mut work = vec![0i32; info.work_words()];
    let mut group = c.benchmark_group(name);
    group.sample_size(20);
    group.throughput(Throughput::Bytes(bytes.len() as u64));
    group.bench_function("setup", |b| {
        b.iter(|| {
            let dec = Decoder::new(black_box(bytes), &mut work).expect("decodes");
            black_box(dec.info().frame_count);
        })
    });
    let dec = Decoder::new(bytes, &mut work).expect("decodes");
    let mut out = vec![[0f32; 3]; v * f];
    // Elements = vertex-frames: criterion's "elem/s" is vertex-frames/s.
    group.throughput(Throughput::Elements((v * f) as u64));
    group.bench_function("all_frames_f32", |b| {
        b.iter(|| {
            for (frame, o) in out.chunks_exact_mut(v.max(1)).enumerate() {
                dec.decode_frame_f32(frame as u32, o).expect("decodes");
            }
            black_box(&out);
        })
    });
    let mut one = vec![[0f32; 3]; v];
    group.throughput(Throughput::Elements(v as u64));
    group.bench_function("one_frame_f32", |b| {
        let mut frame = 0u32;
        b.iter(|| {
            frame = (frame.wrapping_mul(1_103_515_245).wrapping_add(12_345)) % f.max(1) as u32;
            dec.decode_frame_f32(frame, &mut one).expect("decodes");
            black_box(&one);
        })
    });
    group.finish();
}

fn corpus(c: &mut Criterion) {
    for name in ["chicken", "horse-gallop"] {
        let Some(files) = corpus_files(name) else {
            eprintln!(
                "skipping corpus benchmark {name}: {}/{name}.{{obj,pc2}} not found",
                data_dir().display()
            );
            continue;
        };
        let anim = io::load_animation(&files).expect("corpus loads");
        // One cluster keeps the set-up of the benchmark short; the peers
        // binary measures the defaults.
        let opts = Options {
            clusters: ClusterCount::Fixed(1),
            ..Options::default()
        };
        let bytes = encode(&anim, &opts).expect("encodes").bytes;
        bench_bytes(c, &format!("{name}_kg0.1_k1"), &bytes);
    }
}

fn procedural(c: &mut Criterion) {
    let anim = generate(&SynthParams::with_size(5_000, 200));
    let opts = Options {
        clusters: ClusterCount::Fixed(1),
        ..Options::default()
    };
    let bytes = encode(&anim, &opts).expect("encodes").bytes;
    bench_bytes(c, "synth_5k_x200_kg0.1_k1", &bytes);
}

criterion_group!(benches, procedural, corpus);
criterion_main!(benches);
