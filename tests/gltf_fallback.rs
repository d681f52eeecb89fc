//! The morph-target fallback of the DYMESH_mesh_animation extension
//! (`gltf_fallback`, docs/gltf-extension.md "Fallback") and `dymesh export`
//! of an extension glTF (`plain_asset`): at most 255 targets per mesh, the
//! weights animations reproduce each clip's decoded stream within the KG
//! target (read back with the gltf crate, summed in f32 as a client does),
//! the asset's attributes, material and textures stay, and the Khronos
//! validator (when viewer/node_modules is installed) reports no error.
//! tests/fixtures/morph-animal.glb always; Fox.glb (../shared/data, CC BY
//! 4.0: low poly fox by PixelMannen, rigging and animation by @tomkranis,
//! glTF conversion by @AsoboStudio and @scurest) when present.

mod common;

use dymesh_encoder::io::gltf_extension::{encode_asset, AssetOptions, EncodedAsset, EXTENSION};
use dymesh_encoder::io::gltf_fallback::{
    add_fallback, plain_asset, FallbackOptions, FallbackReport, MAX_TARGETS,
};
use dymesh_encoder::{decode_all, Options, Target};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

fn encoded(path: &Path) -> EncodedAsset {
    let opts = AssetOptions {
        encode: Options {
            target: Target::Kg(0.1),
            ..Options::default()
        },
        ..AssetOptions::default()
    };
    encode_asset(path, &opts).unwrap().0
}

/// A node and the frames of its mesh's positions.
type NodeFrames = (usize, Vec<Vec<f32>>);

/// One glTF animation as a client plays it at its keyframes: per node, the
/// positions `POSITION + sum_k w_k T_k` (f32) of its mesh's primitives, back to back.
struct Played {
    name: String,
    duration: f32,
    nodes: Vec<NodeFrames>,
}

fn play(glb: &[u8]) -> Vec<Played> {
    let gltf = gltf::Gltf::from_slice(glb).expect("the output parses and validates");
    let blob = gltf.blob.clone().unwrap();
    let doc = gltf.document;
    let get = |_: gltf::Buffer<'_>| Some(&blob[..]);
    let mut out = vec![];
    for anim in doc.animations() {
        let mut played = Played {
            name: anim.name().unwrap_or("").into(),
            duration: 0.0,
            nodes: vec![],
        };
        for ch in anim.channels() {
            assert_eq!(
                ch.target().property(),
                gltf::animation::Property::MorphTargetWeights
            );
            let r = ch.reader(get);
            let times: Vec<f32> = r.read_inputs().unwrap().collect();
            played.duration = played.duration.max(*times.last().unwrap());
            let gltf::animation::util::ReadOutputs::MorphTargetWeights(w) =
                r.read_outputs().unwrap()
            else {
                panic!("weights")
            };
            let w: Vec<f32> = w.into_f32().collect();
            let node = ch.target().node();
            let mesh = node.mesh().unwrap();
            let k = w.len() / times.len();
            assert!(k <= MAX_TARGETS, "{k} targets");
            let mut frames = vec![vec![]; times.len()];
            for prim in mesh.primitives() {
                let pr = prim.reader(get);
                let rest: Vec<[f32; 3]> = pr.read_positions().unwrap().collect();
                let targets: Vec<Vec<[f32; 3]>> = pr
                    .read_morph_targets()
                    .map(|(p, _, _)| p.unwrap().collect())
                    .collect();
                assert_eq!(targets.len(), k, "every primitive has the mesh's targets");
                for (f, frame) in frames.iter_mut().enumerate() {
                    for (i, r) in rest.iter().enumerate() {
                        for a in 0..3 {
                            let mut p = r[a];
                            for (t, target) in targets.iter().enumerate() {
                                p += w[f * k + t] * target[i][a];
                            }
                            frame.push(p);
                        }
                    }
                }
            }
            played.nodes.push((node.index(), frames));
        }
        out.push(played);
    }
    out
}

/// KG error (percent) of `got` against `want` (frames of one mesh's positions).
fn kg(want: &[Vec<f32>], got: &[Vec<f32>]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for (w, g) in want.iter().zip(got) {
        let n = (w.len() / 3) as f64;
        let mut c = [0.0; 3];
        for p in w.chunks_exact(3) {
            for a in 0..3 {
                c[a] += f64::from(p[a]) / n;
            }
        }
        for (i, (x, y)) in w.iter().zip(g).enumerate() {
            num += (f64::from(*x) - f64::from(*y)).powi(2);
            den += (f64::from(*x) - c[i % 3]).powi(2);
        }
    }
    100.0 * num.sqrt() / den.sqrt()
}

/// Each clip of `ext` (the extension's JSON and buffer) decoded: name and,
/// per binding node, the frames of its primitives' vertices.
fn streams(ext: &EncodedAsset) -> Vec<(String, Vec<NodeFrames>)> {
    let clips = ext.json["extensions"][EXTENSION]["clips"]
        .as_array()
        .unwrap();
    clips
        .iter()
        .map(|c| {
            let view = &ext.json["bufferViews"][c["bufferView"].as_u64().unwrap() as usize];
            let at = view["byteOffset"].as_u64().unwrap_or(0) as usize;
            let len = view["byteLength"].as_u64().unwrap() as usize;
            let d = decode_all(&ext.bin[at..at + len]).unwrap();
            let v = d.info.vertex_count as usize;
            let mut nodes: Vec<NodeFrames> = vec![];
            let mut bindings: Vec<&Value> = c["primitives"].as_array().unwrap().iter().collect();
            bindings.sort_by_key(|b| (b["node"].as_u64(), b["primitive"].as_u64()));
            for b in bindings {
                let node = b["node"].as_u64().unwrap() as usize;
                let range = match d.groups.get(b["group"].as_u64().unwrap() as usize) {
                    Some(g) => g.vertices.start as usize..g.vertices.end as usize,
                    None => 0..v,
                };
                if nodes.last().map(|n| n.0) != Some(node) {
                    nodes.push((node, vec![vec![]; d.info.frame_count as usize]));
                }
                let frames = &mut nodes.last_mut().unwrap().1;
                for (f, frame) in frames.iter_mut().enumerate() {
                    frame.extend_from_slice(
                        &d.positions[(f * v + range.start) * 3..(f * v + range.end) * 3],
                    );
                }
            }
            (c["name"].as_str().unwrap_or("").to_string(), nodes)
        })
        .collect()
}

/// Every played clip matches its stream within `target` (and the report's figure).
fn check_played(ext: &EncodedAsset, glb: &[u8], report: &FallbackReport, target: f64) -> usize {
    let played = play(glb);
    let streams = streams(ext);
    let mut checked = 0;
    for (name, nodes) in &streams {
        let p = played
            .iter()
            .find(|p| &p.name == name)
            .unwrap_or_else(|| panic!("no fallback animation {name}"));
        for (node, frames) in nodes {
            let (_, got) = p.nodes.iter().find(|n| n.0 == *node).unwrap();
            let e = kg(frames, got);
            println!("{name}: node {node}: fallback KG {e:.5} % against the stream");
            assert!(e <= target * 1.001 + 1e-9, "{name}: {e} > {target}");
            let reported = report
                .meshes
                .iter()
                .map(|m| m.kg_percent)
                .fold(0.0, f64::max);
            assert!(
                e <= reported * 1.001 + 1e-9,
                "{e} above the reported {reported}"
            );
            checked += 1;
        }
    }
    checked
}

fn targets_of(json: &Value, mesh: usize) -> usize {
    json["meshes"][mesh]["primitives"][0]["targets"]
        .as_array()
        .map_or(0, Vec::len)
}

#[test]
fn morph_animal_fallback_within_its_target() {
    let dir = tempfile::tempdir().unwrap();
    let ext = encoded(&fixture("morph-animal.glb"));
    let mut loose = ext.clone();
    let mut tight = ext.clone();
    let r = add_fallback(&mut loose, &FallbackOptions { kg: 0.1 }).unwrap();
    let rt = add_fallback(&mut tight, &FallbackOptions { kg: 0.01 }).unwrap();
    let k = r.meshes[0].targets;
    println!(
        "targets: {k} at KG 0.1 %, {} at 0.01 %",
        rt.meshes[0].targets
    );
    assert!((1..=MAX_TARGETS).contains(&k));
    assert!(
        rt.meshes[0].targets > k,
        "a tighter target needs more targets"
    );
    assert_eq!(targets_of(&loose.json, 0), k);
    assert_eq!(
        loose.json["meshes"][0]["weights"].as_array().unwrap().len(),
        k
    );
    // The extension stays, and each clip names its fallback animation.
    assert!(loose.json["extensionsUsed"]
        .as_array()
        .unwrap()
        .contains(&EXTENSION.into()));
    let clip = &loose.json["extensions"][EXTENSION]["clips"][0];
    let a = clip["fallbackAnimation"].as_u64().unwrap() as usize;
    assert_eq!(Some(a), r.animations[0]);
    assert_eq!(loose.json["animations"][a]["name"], clip["name"]);
    let glb = loose.to_glb().unwrap();
    let played = play(&glb);
    assert!((played[a].duration - clip["duration"].as_f64().unwrap() as f32).abs() < 1e-5);
    assert_eq!(check_played(&loose, &glb, &r, 0.1), 1);
    assert_eq!(check_played(&tight, &tight.to_glb().unwrap(), &rt, 0.01), 1);
    let files = [dir.path().join("loose.glb"), dir.path().join("tight.gltf")];
    loose.write(&files[0]).unwrap();
    tight.write(&files[1]).unwrap();
    common::validate(&files, true);
}

#[test]
fn a_second_fallback_or_an_asset_without_the_extension_is_refused() {
    let mut ext = encoded(&fixture("morph-animal.glb"));
    add_fallback(&mut ext, &FallbackOptions::default()).unwrap();
    let before = ext.clone();
    let e = add_fallback(&mut ext, &FallbackOptions::default()).unwrap_err();
    assert!(e.to_string().contains("morph targets"), "{e}");
    assert_eq!(ext, before, "a refusal leaves the asset as it was");
    let e = add_fallback(&mut ext, &FallbackOptions { kg: f64::NAN }).unwrap_err();
    assert!(e.to_string().contains("KG target"), "{e}");
    let e = plain_asset(&fixture("morph-animal.glb"), &FallbackOptions::default()).unwrap_err();
    assert!(e.to_string().contains("does not use the extension"), "{e}");
    // A kept skin would move the baked positions again.
    let opts = AssetOptions {
        keep_skin: true,
        ..AssetOptions::default()
    };
    let (mut skinned, _) = encode_asset(&fixture("clip-24fps.glb"), &opts).unwrap();
    let e = add_fallback(&mut skinned, &FallbackOptions::default()).unwrap_err();
    assert!(e.to_string().contains("keeps its skin"), "{e}");
}

/// `dymesh export` of an extension file: the asset whole, the extension
/// and its streams gone, the clips as morph targets within the target.
fn check_plain(source: &Path, durations: &[(&str, f32)], attributes: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let ext = encoded(source);
    let ext_path = dir.path().join("ext.glb");
    ext.write(&ext_path).unwrap();
    let (plain, report) = plain_asset(&ext_path, &FallbackOptions::default()).unwrap();
    let out = dir.path().join("plain.glb");
    plain.write(&out).unwrap();
    let glb = std::fs::read(&out).unwrap();
    let j = &plain.json;
    assert!(j
        .get("extensionsUsed")
        .is_none_or(|u| !u.as_array().unwrap().contains(&EXTENSION.into())));
    assert!(j["extensions"].get(EXTENSION).is_none());
    let stream_bytes: usize = (0..durations.len())
        .map(|c| {
            let v = ext.json["extensions"][EXTENSION]["clips"][c]["bufferView"]
                .as_u64()
                .unwrap() as usize;
            ext.json["bufferViews"][v]["byteLength"].as_u64().unwrap() as usize
        })
        .sum();
    assert!(report.removed_bytes >= stream_bytes, "the streams are gone");
    for key in ["materials", "textures", "samplers"] {
        assert_eq!(j[key], ext.json[key], "{key} kept");
    }
    let images = j["images"].as_array().unwrap();
    assert_eq!(images.len(), ext.json["images"].as_array().unwrap().len());
    let (_, _, decoded_images) = gltf::import_slice(&glb).expect("the images decode");
    assert_eq!(decoded_images.len(), images.len());
    for a in attributes {
        assert!(
            j["meshes"][0]["primitives"][0]["attributes"]
                .get(*a)
                .is_some(),
            "{a} kept"
        );
    }
    let played = play(&glb);
    assert_eq!(played.len(), durations.len());
    for (p, (name, d)) in played.iter().zip(durations) {
        assert_eq!(&p.name, name);
        assert!((p.duration - d).abs() < 1e-3, "{name}: {} s", p.duration);
    }
    assert!(report
        .fallback
        .meshes
        .iter()
        .all(|m| m.targets <= MAX_TARGETS));
    // The positions at the keyframes against the streams of the input.
    assert_eq!(
        check_played(&ext, &glb, &report.fallback, 0.1),
        durations.len()
    );
    common::validate(&[out], true);
}

#[test]
fn morph_animal_export_keeps_the_asset() {
    check_plain(
        &fixture("morph-animal.glb"),
        &[("Gallop", 1.1667)],
        &["NORMAL", "COLOR_0", "TEXCOORD_0"],
    );
}

#[test]
fn fox_export_keeps_texture_material_uvs_and_three_clips() {
    let Some(dir) = dymesh::corpus_dir() else {
        eprintln!("skipped: no corpus");
        return;
    };
    let fox = dir.join("Fox.glb");
    if !fox.is_file() {
        eprintln!("skipped: {} not found", fox.display());
        return;
    }
    check_plain(
        &fox,
        &[("Survey", 3.4167), ("Walk", 0.7083), ("Run", 1.125)],
        &["TEXCOORD_0"],
    );
}
