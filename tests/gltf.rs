//! glTF export and import: the exported morph sum, evaluated here from the
//! written file, matches the decoder's output; both forms pass the Khronos
//! validator (when `viewer/node_modules` is installed: `viewer/test.sh`);
//! a skinned glTF made here encodes and decodes.
//!
//! `DYMESH_CHICKEN_DYM=path/chicken.dym` checks that file too (viewer/test.sh
//! sets it to the chicken encoded with `--kg 0.1`); without it, a 40-frame
//! excerpt of chicken is encoded here (when ../shared/data is present).

mod common;

use dymesh_cli::synth;
use dymesh_encoder::io::gltf_export::{
    self as export, Container, ExportOptions, Form, Interpolation, PcaSource,
};
use dymesh_encoder::io::gltf_import::{self, ImportOptions};
use dymesh_encoder::{decode_all, encode, io, metrics, Animation, ClusterCount, Options, Target};
use std::path::Path;

/// Frames of a glTF as the morph sum gives them at each keyframe, in f64,
/// read with the `gltf` crate from the file's bytes.
fn morph_frames(bytes: &[u8]) -> (Vec<Vec<[f64; 3]>>, Vec<[u32; 3]>) {
    let (doc, buffers, _) = gltf::import_slice(bytes).expect("glTF reads back");
    let get = |b: gltf::Buffer<'_>| Some(&buffers[b.index()].0[..]);
    let mesh = doc.meshes().next().unwrap();
    let prim = mesh.primitives().next().unwrap();
    let r = prim.reader(get);
    let base: Vec<[f64; 3]> = r
        .read_positions()
        .unwrap()
        .map(|p| p.map(f64::from))
        .collect();
    let tris: Vec<u32> = r.read_indices().unwrap().into_u32().collect();
    let tris = tris.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
    let targets: Vec<Vec<[f64; 3]>> = r
        .read_morph_targets()
        .map(|(p, _, _)| p.unwrap().map(|q| q.map(f64::from)).collect())
        .collect();
    let anim = doc.animations().next().unwrap();
    let ch = anim.channels().next().unwrap();
    assert_eq!(
        ch.target().property(),
        gltf::animation::Property::MorphTargetWeights
    );
    let cr = ch.reader(get);
    let times: Vec<f32> = cr.read_inputs().unwrap().collect();
    let weights: Vec<f64> = match cr.read_outputs().unwrap() {
        gltf::animation::util::ReadOutputs::MorphTargetWeights(w) => {
            w.into_f32().map(f64::from).collect()
        }
        _ => panic!("not a weights channel"),
    };
    let t = targets.len();
    assert_eq!(weights.len(), times.len() * t);
    let frames = times
        .iter()
        .enumerate()
        .map(|(f, _)| {
            let mut p = base.clone();
            for (j, target) in targets.iter().enumerate() {
                let w = weights[f * t + j];
                if w != 0.0 {
                    for (q, d) in p.iter_mut().zip(target) {
                        for a in 0..3 {
                            q[a] += w * d[a];
                        }
                    }
                }
            }
            p
        })
        .collect();
    (frames, tris)
}

fn diagonal(positions: &[f32]) -> f64 {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in positions.chunks_exact(3) {
        for a in 0..3 {
            lo[a] = lo[a].min(f64::from(p[a]));
            hi[a] = hi[a].max(f64::from(p[a]));
        }
    }
    (0..3).map(|a| (hi[a] - lo[a]).powi(2)).sum::<f64>().sqrt()
}

/// Largest distance of the glTF's keyframes from the decoder's output, as a
/// fraction of the decoded animation's bounding-box diagonal.
fn max_relative_error(dym: &[u8], gltf_bytes: &[u8]) -> f64 {
    let decoded = decode_all(dym).unwrap();
    let v = decoded.info.vertex_count as usize;
    let (frames, tris) = morph_frames(gltf_bytes);
    assert_eq!(frames.len(), decoded.info.frame_count as usize);
    assert_eq!(tris, decoded.triangles, "triangles as decoded");
    let mut worst = 0f64;
    for (f, frame) in frames.iter().enumerate() {
        assert_eq!(frame.len(), v);
        for (i, p) in frame.iter().enumerate() {
            let d = &decoded.positions[(f * v + i) * 3..][..3];
            let dist = (0..3)
                .map(|a| (p[a] - f64::from(d[a])).powi(2))
                .sum::<f64>()
                .sqrt();
            worst = worst.max(dist);
        }
    }
    worst / diagonal(&decoded.positions)
}

fn opts(form: Form, container: Container) -> ExportOptions {
    ExportOptions {
        form,
        container,
        ..ExportOptions::default()
    }
}

fn check_file(dym: &[u8], name: &str) {
    let dir = tempfile::tempdir().unwrap();
    let mut files = vec![];
    for (form, container, ext) in [
        (Form::Pca, Container::Glb, "glb"),
        (Form::Pca, Container::Gltf, "gltf"),
        (Form::Frames, Container::Glb, "frames.glb"),
    ] {
        let out = export::export(dym, &opts(form, container)).unwrap();
        let err = max_relative_error(dym, &out.bytes);
        println!(
            "{name} {form:?} {ext}: {} bytes, {} targets, max error {err:.3e} of the diagonal",
            out.bytes.len(),
            out.targets
        );
        assert!(err <= 1e-5, "{name} {form:?}: {err:e}");
        let path = dir.path().join(format!("{name}.{ext}"));
        std::fs::write(&path, &out.bytes).unwrap();
        files.push(path);
    }
    common::validate(&files, false);
}

#[test]
fn synthetic_export_is_exact_and_valid() {
    let anim = synth::generate(&synth::SynthParams::with_size(600, 24));
    for clusters in [1, 4] {
        let o = Options {
            clusters: ClusterCount::Fixed(clusters),
            ..Options::default()
        };
        let dym = encode(&anim, &o).unwrap().bytes;
        check_file(&dym, &format!("synth{clusters}"));
    }
}

#[test]
fn a_segmented_file_exports_each_segment_model() {
    let anim = synth::generate(&synth::SynthParams::with_size(600, 30));
    for clusters in [1, 3] {
        let o = Options {
            clusters: ClusterCount::Fixed(clusters),
            segment_frames: 10,
            ..Options::default()
        };
        let dym = encode(&anim, &o).unwrap().bytes;
        assert_eq!(decode_all(&dym).unwrap().info.segment_count, 3);
        check_file(&dym, &format!("segmented{clusters}"));
        // Each segment's targets, and one moving the base for each later one.
        let model = export::PcaModel::new(&dym).unwrap();
        let per_segment: usize = model
            .segments()
            .iter()
            .map(|s| {
                let mut used: Vec<u32> = (0..600).map(|v| s.vertex_cluster(v)).collect();
                used.sort_unstable();
                used.dedup();
                used.iter()
                    .map(|&c| 3 * (s.cluster_basis_size(c) as usize + 1))
                    .sum::<usize>()
            })
            .sum();
        let out = export::export(&dym, &opts(Form::Pca, Container::Glb)).unwrap();
        assert_eq!(out.targets, per_segment + 2, "{clusters} clusters");
    }
}

#[test]
fn conformance_vectors_export() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/vectors");
    for name in [
        "tube-cube-clusters4.dym",
        "torus-clusters6-reorder.dym",
        "parts-one-frame.dym",
    ] {
        let dym = std::fs::read(dir.join(name)).expect("a committed conformance vector");
        for form in [Form::Pca, Form::Frames] {
            let out = export::export(&dym, &opts(form, Container::Glb)).unwrap();
            if decode_all(&dym).unwrap().info.frame_count > 1 {
                let err = max_relative_error(&dym, &out.bytes);
                assert!(err <= 1e-5, "{name} {form:?}: {err:e}");
            }
        }
    }
}

fn chicken_excerpt() -> Option<Animation> {
    // The corpus, or None (a skip that fails under CI=true).
    let data = dymesh::corpus_dir()?;
    let full = io::load_animation(&[data.join("chicken.obj"), data.join("chicken.pc2")])
        .expect("the corpus's chicken loads");
    let v = full.vertex_count;
    let keep: Vec<usize> = (0..full.frame_count).step_by(10).collect();
    let mut positions = Vec::with_capacity(keep.len() * v * 3);
    for &f in &keep {
        positions.extend_from_slice(&full.positions[f * v * 3..(f + 1) * v * 3]);
    }
    Some(Animation {
        vertex_count: v,
        frame_count: keep.len(),
        positions,
        triangles: full.triangles,
        ..Default::default()
    })
}

#[test]
fn chicken_export_matches_decode() {
    if let Ok(path) = std::env::var("DYMESH_CHICKEN_DYM") {
        let dym = std::fs::read(&path).unwrap();
        check_file(&dym, "chicken");
        return;
    }
    let Some(anim) = chicken_excerpt() else {
        return;
    };
    let o = Options {
        target: Target::Kg(0.1),
        clusters: ClusterCount::Fixed(6),
        refine_rounds: 1,
        ..Options::default()
    };
    let dym = encode(&anim, &o).unwrap().bytes;
    check_file(&dym, "chicken-excerpt");
}

#[test]
fn import_of_export_gives_the_decoded_frames() {
    let anim = synth::generate(&synth::SynthParams::with_size(400, 12));
    let dym = encode(&anim, &Options::default()).unwrap().bytes;
    let decoded = decode_all(&dym).unwrap();
    for (form, interpolation) in [
        (Form::Pca, Interpolation::Linear),
        (Form::Frames, Interpolation::Step),
    ] {
        let o = ExportOptions {
            form,
            interpolation,
            fps: 24.0,
            ..ExportOptions::default()
        };
        let glb = export::export(&dym, &o).unwrap().bytes;
        let back = gltf_import::read_slice(&glb, &ImportOptions::default()).unwrap();
        assert_eq!(back.frame_count, anim.frame_count, "{form:?}");
        assert_eq!(back.triangles, decoded.triangles);
        let tol = 1e-5 * diagonal(&decoded.positions);
        for (a, b) in back.positions.iter().zip(&decoded.positions) {
            assert!(
                (f64::from(*a) - f64::from(*b)).abs() <= tol,
                "{form:?}: {a} vs {b}"
            );
        }
        // Twice the frame rate: the frames in between are interpolated.
        let o2 = ImportOptions {
            fps: Some(48.0),
            animation: None,
        };
        let fine = gltf_import::read_slice(&glb, &o2).unwrap();
        assert_eq!(fine.frame_count, 2 * anim.frame_count - 1);
    }
}

/// A skinned strip: two bones along x, the second rotating about z.
struct Skinned {
    json: serde_json::Value,
    bin: Vec<u8>,
}

fn push_f32(bin: &mut Vec<u8>, values: &[f32]) -> (usize, usize) {
    let start = bin.len();
    for v in values {
        bin.extend_from_slice(&v.to_le_bytes());
    }
    (start, bin.len() - start)
}

fn skinned_strip() -> Skinned {
    use serde_json::json;
    let segments = 10usize;
    let mut positions = vec![];
    let mut joints = vec![];
    let mut weights = vec![];
    for i in 0..=segments {
        let x = i as f32; // 0..10
        let w1 = (x / 10.0).clamp(0.0, 1.0);
        for (y, z) in [(0.0f32, 0.0f32), (1.0, 0.0), (0.5, 1.0)] {
            positions.extend_from_slice(&[x, y, z]);
            if w1 == 0.0 {
                joints.extend_from_slice(&[0u8, 0, 0, 0]);
                weights.extend_from_slice(&[1.0, 0.0, 0.0, 0.0]);
            } else if w1 == 1.0 {
                joints.extend_from_slice(&[1u8, 0, 0, 0]);
                weights.extend_from_slice(&[1.0, 0.0, 0.0, 0.0]);
            } else {
                joints.extend_from_slice(&[0u8, 1, 0, 0]);
                weights.extend_from_slice(&[1.0 - w1, w1, 0.0, 0.0]);
            }
        }
    }
    let mut indices: Vec<u16> = vec![];
    for i in 0..segments as u16 {
        let (a, b) = (3 * i, 3 * i + 3);
        for s in 0..3u16 {
            let t = (s + 1) % 3;
            indices.extend_from_slice(&[a + s, b + s, b + t, a + s, b + t, a + t]);
        }
    }
    let n = positions.len() / 3;
    let mut bin = vec![];
    let (p_off, p_len) = push_f32(&mut bin, &positions);
    let w_off = bin.len();
    let w_len = push_f32(&mut bin, &weights).1;
    let j_off = bin.len();
    bin.extend_from_slice(&joints);
    let i_off = bin.len();
    for i in &indices {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    let i_len = bin.len() - i_off;
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    // Inverse bind matrices: bone 0 at the origin, bone 1 at x = 5.
    let ibm: Vec<f32> = [0.0f32, -5.0]
        .iter()
        .flat_map(|&tx| {
            [
                1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, tx, 0.0, 0.0, 1.0,
            ]
        })
        .collect();
    let (m_off, m_len) = push_f32(&mut bin, &ibm);
    let times = [0.0f32, 0.5, 1.0];
    let (t_off, t_len) = push_f32(&mut bin, &times);
    let s = std::f32::consts::FRAC_PI_8.sin();
    let c = std::f32::consts::FRAC_PI_8.cos();
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let rotations = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, s, c, 0.0, 0.0, h, h];
    let (r_off, r_len) = push_f32(&mut bin, &rotations);
    let translations = [0.0f32, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0];
    let (tr_off, tr_len) = push_f32(&mut bin, &translations);
    let (mut pmin, mut pmax) = ([f32::MAX; 3], [f32::MIN; 3]);
    for p in positions.chunks_exact(3) {
        for a in 0..3 {
            pmin[a] = pmin[a].min(p[a]);
            pmax[a] = pmax[a].max(p[a]);
        }
    }
    let json = json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0, 1]}],
        "nodes": [
            {"name": "strip", "mesh": 0, "skin": 0},
            {"name": "root", "children": [2]},
            {"name": "bone", "translation": [5.0, 0.0, 0.0]},
        ],
        "skins": [{"joints": [1, 2], "inverseBindMatrices": 4, "skeleton": 1}],
        "meshes": [{"primitives": [{
            "attributes": {"POSITION": 0, "WEIGHTS_0": 1, "JOINTS_0": 2},
            "indices": 3
        }]}],
        "animations": [{
            "samplers": [
                {"input": 5, "output": 6, "interpolation": "LINEAR"},
                {"input": 5, "output": 7, "interpolation": "STEP"}
            ],
            "channels": [
                {"sampler": 0, "target": {"node": 2, "path": "rotation"}},
                {"sampler": 1, "target": {"node": 1, "path": "translation"}}
            ]
        }],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": n, "type": "VEC3", "min": pmin, "max": pmax},
            {"bufferView": 1, "componentType": 5126, "count": n, "type": "VEC4"},
            {"bufferView": 2, "componentType": 5121, "count": n, "type": "VEC4"},
            {"bufferView": 3, "componentType": 5123, "count": indices.len(), "type": "SCALAR"},
            {"bufferView": 4, "componentType": 5126, "count": 2, "type": "MAT4"},
            {"bufferView": 5, "componentType": 5126, "count": 3, "type": "SCALAR", "min": [0.0], "max": [1.0]},
            {"bufferView": 6, "componentType": 5126, "count": 3, "type": "VEC4"},
            {"bufferView": 7, "componentType": 5126, "count": 3, "type": "VEC3"},
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": p_off, "byteLength": p_len},
            {"buffer": 0, "byteOffset": w_off, "byteLength": w_len},
            {"buffer": 0, "byteOffset": j_off, "byteLength": n * 4},
            {"buffer": 0, "byteOffset": i_off, "byteLength": i_len},
            {"buffer": 0, "byteOffset": m_off, "byteLength": m_len},
            {"buffer": 0, "byteOffset": t_off, "byteLength": t_len},
            {"buffer": 0, "byteOffset": r_off, "byteLength": r_len},
            {"buffer": 0, "byteOffset": tr_off, "byteLength": tr_len},
        ],
        "buffers": [{"byteLength": bin.len()}],
    });
    Skinned { json, bin }
}

fn glb(json: &serde_json::Value, bin: &[u8]) -> Vec<u8> {
    let mut j = serde_json::to_vec(json).unwrap();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let total = 12 + 8 + j.len() + 8 + bin.len();
    let mut out = b"glTF".to_vec();
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(j.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&j);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(bin);
    out
}

#[test]
fn skinned_gltf_encodes_and_decodes() {
    let s = skinned_strip();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("strip.glb");
    std::fs::write(&path, glb(&s.json, &s.bin)).unwrap();
    common::validate(std::slice::from_ref(&path), false);
    // Keyframes every 0.5 s (2 fps) are sparse: sampled at 30 fps by
    // default, 31 frames over the second, so that the slerp between them is
    // kept; the frames at 0.5 s and 1 s are those at the keys.
    let anim = io::load_animation(std::slice::from_ref(&path)).unwrap();
    assert_eq!((anim.vertex_count, anim.frame_count), (33, 31));
    let keys = gltf_import::read(
        &path,
        &ImportOptions {
            fps: Some(2.0),
            animation: None,
        },
    )
    .unwrap();
    for (f, k) in [(0, 0), (15, 1), (30, 2)] {
        assert_eq!(anim.frame(f), keys.frame(k), "frame {f} is key {k}");
    }
    // At the key rate (--fps 2): 3 frames.
    let anim = keys;
    assert_eq!((anim.vertex_count, anim.frame_count), (33, 3));
    // Frame 0 is the rest pose.
    for v in 0..anim.vertex_count {
        let p = anim.position(0, v);
        let q = &s.bin[v * 12..][..12];
        let rest: Vec<f32> = q
            .chunks(4)
            .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
            .collect();
        for a in 0..3 {
            assert!(
                (p[a] - rest[a]).abs() < 1e-5,
                "vertex {v}: {p:?} vs {rest:?}"
            );
        }
    }
    // At 0.5 s the root is raised by 2 (STEP holds it until 1 s); at 1 s the tip
    // (weight 1 on the bone, rotated 90 degrees about z at x = 5) is at
    // (5, 5, 0) and the root is back.
    let mid = anim.position(1, 0);
    assert!((mid[1] - 2.0).abs() < 1e-5, "{mid:?}");
    let tip = anim.position(2, 30);
    assert!(
        (tip[0] - 5.0).abs() < 1e-4 && (tip[1] - 5.0).abs() < 1e-4,
        "{tip:?}"
    );

    // At 10 fps: 11 frames, and the codec round trip stays close.
    let fine = gltf_import::read(
        &path,
        &ImportOptions {
            fps: Some(10.0),
            animation: None,
        },
    )
    .unwrap();
    assert_eq!(fine.frame_count, 11);
    let dym = encode(&fine, &Options::default()).unwrap();
    let decoded = decode_all(&dym.bytes).unwrap();
    // The decoder gives the triangles in its traversal order.
    let canon = |t: &[[u32; 3]]| {
        let mut v: Vec<[u32; 3]> = t
            .iter()
            .map(|&[a, b, c]| {
                let m = a.min(b).min(c);
                if m == a {
                    [a, b, c]
                } else if m == b {
                    [b, c, a]
                } else {
                    [c, a, b]
                }
            })
            .collect();
        v.sort();
        v
    };
    assert_eq!(canon(&decoded.triangles), canon(&fine.triangles));
    let kg = metrics::kg_error(&fine, &decoded.positions);
    assert!(kg < 0.2, "KG {kg}");
}
