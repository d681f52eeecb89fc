//! `encode_asset` (glTF in, glTF out with the DYMESH_mesh_animation
//! extension, docs/gltf-extension.md): each clip's bufferView decodes to the
//! bound primitives' vertices and the clip's frames and rate, in the binding
//! node's space, within the KG target of the importer's own samples; the
//! rest of the asset stays; the skin goes unless kept. Fox.glb
//! (../shared/data, CC BY 4.0: low poly fox by PixelMannen, rigging and
//! animation by @tomkranis, glTF conversion by @AsoboStudio and @scurest)
//! when present; tests/fixtures always. The Khronos validator runs on the
//! outputs when viewer/node_modules is installed (viewer/test.sh).

mod common;

use dymesh_encoder::io::gltf_extension::{self, encode_asset, AssetError, AssetOptions, EXTENSION};
use dymesh_encoder::io::gltf_import::{self, ImportOptions};
use dymesh_encoder::{decode_all, metrics, Animation, Options, Target};
use serde_json::Value;
use std::path::{Path, PathBuf};

const KG: f64 = 0.1;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

fn options(animations: Option<Vec<usize>>, keep_skin: bool) -> AssetOptions {
    AssetOptions {
        encode: Options {
            target: Target::Kg(KG),
            ..Options::default()
        },
        animations,
        fps: None,
        keep_skin,
    }
}

/// The JSON and BIN chunks of a GLB, read with the gltf crate's GLB parser.
fn chunks(glb: &[u8]) -> (Value, Vec<u8>) {
    let g = gltf::binary::Glb::from_slice(glb).expect("a GLB");
    assert_eq!(g.header.length as usize, glb.len());
    assert_eq!(glb.len() % 4, 0);
    let json = serde_json::from_slice(&g.json).unwrap();
    (json, g.bin.expect("a BIN chunk").into_owned())
}

type Mat = [[f64; 4]; 4]; // column-major

fn mul(a: &Mat, b: &Mat) -> Mat {
    let mut m = [[0.0; 4]; 4];
    for (c, col) in m.iter_mut().enumerate() {
        for (r, x) in col.iter_mut().enumerate() {
            *x = (0..4).map(|k| a[k][r] * b[c][k]).sum();
        }
    }
    m
}

/// Each node's world matrix at rest, from the output file's node transforms.
fn world_matrices(doc: &gltf::Document) -> Vec<Mat> {
    let n = doc.nodes().count();
    let mut parent = vec![None; n];
    for node in doc.nodes() {
        for c in node.children() {
            parent[c.index()] = Some(node.index());
        }
    }
    let local: Vec<Mat> = doc
        .nodes()
        .map(|x| x.transform().matrix().map(|c| c.map(f64::from)))
        .collect();
    (0..n)
        .map(|i| {
            let (mut m, mut at) = (local[i], i);
            while let Some(p) = parent[at] {
                m = mul(&local[p], &m);
                at = p;
            }
            m
        })
        .collect()
}

/// What one check of an output found, for the caller's own assertions.
struct Checked {
    json: Value,
    doc: gltf::Document,
    /// (name, duration, frames, bytes, KG) per clip.
    clips: Vec<(String, f64, usize, usize, f64)>,
}

/// Decodes every clip of `glb` and compares it, moved to world space by the
/// binding nodes' matrices, with the importer's samples of `input`.
fn check_output(input: &Path, glb: &[u8], fps: Option<f64>) -> Checked {
    let (json, bin) = chunks(glb);
    let gltf = gltf::Gltf::from_slice(glb).expect("the output parses and validates");
    let doc = gltf.document;
    let used: Vec<&str> = json["extensionsUsed"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert!(used.contains(&EXTENSION));
    let required = json.get("extensionsRequired").and_then(Value::as_array);
    assert!(required.is_none_or(|r| !r.iter().any(|v| v == EXTENSION)));
    let world = world_matrices(&doc);
    let mut out = vec![];
    for clip in json["extensions"][EXTENSION]["clips"].as_array().unwrap() {
        let view = &json["bufferViews"][clip["bufferView"].as_u64().unwrap() as usize];
        assert!(view.get("byteStride").is_none() && view.get("target").is_none());
        let off = view["byteOffset"].as_u64().unwrap() as usize;
        let len = view["byteLength"].as_u64().unwrap() as usize;
        let dym = &bin[off..off + len];
        let decoded = decode_all(dym).expect("the clip's stream decodes");
        let name = clip["name"].as_str().unwrap_or("").to_string();
        // The output's animations may be gone: the clip is found by name in the input.
        let (src, _, _) = gltf::import(input).unwrap();
        let which = src
            .animations()
            .position(|a| a.name().unwrap_or("") == name)
            .expect("the clip names a source animation");
        let (anim, report) = gltf_import::import(
            input,
            &ImportOptions {
                fps,
                animation: Some(which),
            },
        )
        .unwrap();
        let info = decoded.info;
        let rate = anim.time.unwrap().rate;
        assert_eq!(
            clip["frameRate"],
            serde_json::json!([rate.numerator, rate.denominator])
        );
        let frames = clip["frameCount"].as_u64().unwrap() as usize;
        assert_eq!(
            (info.frame_count as usize, frames),
            (anim.frame_count, anim.frame_count)
        );
        let tb = decoded.time().expect("the stream has a time base");
        assert_eq!(tb.rate, rate);
        let duration = clip["duration"].as_f64().unwrap();
        let want = (frames - 1) as f64 * f64::from(rate.denominator) / f64::from(rate.numerator);
        assert!((duration - want).abs() < 1e-9, "{name}: {duration}");
        assert_eq!(info.vertex_count as usize, anim.vertex_count);
        // Each binding: the group holds exactly the primitive's POSITION count;
        // the importer's world-space samples, moved into the node's space by
        // the inverse of the node's world matrix, are what the stream holds
        // (within the KG target: the rate control works in that space).
        let mut local = anim.clone();
        let bindings = clip["primitives"].as_array().unwrap();
        assert_eq!(bindings.len(), report.sources.len());
        for b in bindings {
            let g = b["group"].as_u64().unwrap() as usize;
            let node = b["node"].as_u64().unwrap() as usize;
            let mesh = doc
                .meshes()
                .nth(b["mesh"].as_u64().unwrap() as usize)
                .unwrap();
            let prim = mesh
                .primitives()
                .nth(b["primitive"].as_u64().unwrap() as usize)
                .unwrap();
            let count = prim.get(&gltf::Semantic::Positions).unwrap().count();
            let range = anim.groups[g].vertices.clone();
            assert_eq!(range.len(), count, "group {g}");
            if !decoded.groups.is_empty() {
                assert_eq!(decoded.groups[g].vertices, range);
            }
            assert_eq!(
                doc.nodes().nth(node).unwrap().mesh().unwrap().index(),
                mesh.index()
            );
            let m = &world[node];
            let inv = inverse3([
                [m[0][0], m[1][0], m[2][0]],
                [m[0][1], m[1][1], m[2][1]],
                [m[0][2], m[1][2], m[2][2]],
            ]);
            for f in 0..anim.frame_count {
                for v in range.clone() {
                    let at = (f * anim.vertex_count + v as usize) * 3;
                    let d: Vec<f64> = (0..3)
                        .map(|a| f64::from(anim.positions[at + a]) - m[3][a])
                        .collect();
                    for (r, row) in inv.iter().enumerate() {
                        let l = row[0] * d[0] + row[1] * d[1] + row[2] * d[2];
                        local.positions[at + r] = l as f32;
                    }
                }
            }
        }
        let kg = metrics::kg_error(&local, &decoded.positions);
        assert!(
            kg <= KG * 1.001,
            "{name}: KG {kg} of the importer's samples"
        );
        out.push((name, duration, frames, len, kg));
    }
    Checked {
        json,
        doc,
        clips: out,
    }
}

/// The inverse of a 3 x 3 matrix (rows), by cofactors.
fn inverse3(m: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let c = |r: usize, k: usize| {
        let (r1, r2, k1, k2) = ((r + 1) % 3, (r + 2) % 3, (k + 1) % 3, (k + 2) % 3);
        m[r1][k1] * m[r2][k2] - m[r1][k2] * m[r2][k1]
    };
    let det = m[0][0] * c(0, 0) + m[0][1] * c(0, 1) + m[0][2] * c(0, 2);
    assert!(det.abs() > 1e-12, "a singular node matrix");
    let mut out = [[0.0; 3]; 3];
    for (r, row) in out.iter_mut().enumerate() {
        for (k, x) in row.iter_mut().enumerate() {
            *x = c(k, r) / det;
        }
    }
    out
}

fn attributes(doc: &gltf::Document) -> Vec<Vec<String>> {
    doc.meshes()
        .flat_map(|m| m.primitives())
        .map(|p| p.attributes().map(|(s, _)| s.to_string()).collect())
        .collect()
}

fn fox() -> Option<PathBuf> {
    let path = dymesh::corpus_dir()?.join("Fox.glb");
    if !path.is_file() {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "CI=true but {} is missing",
            path.display()
        );
        eprintln!("skipped: {} not found", path.display());
        return None;
    }
    Some(path)
}

/// Fox.glb: smaller than the input, texture, material and TEXCOORD_0 kept,
/// no skin, three clips of the source's durations at 24 fps, each within
/// the KG target; valid.
#[test]
fn fox_keeps_its_look_and_gets_three_clips() {
    let Some(path) = fox() else { return };
    let input = std::fs::read(&path).unwrap();
    let (asset, report) = encode_asset(&path, &options(None, false)).unwrap();
    let glb = asset.to_glb().unwrap();
    println!("Fox.glb {} bytes -> {} bytes", input.len(), glb.len());
    assert!(glb.len() < input.len(), "{} >= {}", glb.len(), input.len());
    let c = check_output(&path, &glb, None);
    for (name, duration, frames, bytes, kg) in &c.clips {
        println!("  {name}: {frames} frames, {duration:.4} s, {bytes} bytes, KG {kg:.4} %");
    }
    let got: Vec<(&str, usize)> = c.clips.iter().map(|x| (x.0.as_str(), x.2)).collect();
    assert_eq!(got, [("Survey", 83), ("Walk", 18), ("Run", 28)]);
    for ((_, d, ..), want) in c.clips.iter().zip([82.0 / 24.0, 17.0 / 24.0, 27.0 / 24.0]) {
        assert!((d - want).abs() < 1e-9);
    }
    assert_eq!(report.clips.len(), 3);
    for (r, x) in report.clips.iter().zip(&c.clips) {
        assert_eq!((r.encoded.bytes.len(), r.frames), (x.3, x.2));
        assert!(r.encoded.kg <= KG);
    }
    let b = &c.json["extensions"][EXTENSION]["clips"][0]["primitives"][0];
    assert_eq!(
        *b,
        serde_json::json!({"mesh": 0, "primitive": 0, "group": 0, "node": 1})
    );
    // The look stays; the skin and the three (all-joint) animations go.
    let doc = &c.doc;
    assert_eq!(doc.materials().count(), 1);
    assert!(doc
        .materials()
        .next()
        .unwrap()
        .pbr_metallic_roughness()
        .base_color_texture()
        .is_some());
    assert_eq!((doc.textures().count(), doc.images().count()), (1, 1));
    assert_eq!(attributes(doc), [vec!["POSITION", "TEXCOORD_0"]]);
    assert_eq!(doc.skins().count(), 0);
    assert!(doc.nodes().all(|n| n.skin().is_none()));
    assert_eq!(doc.animations().count(), 0);
    assert_eq!(report.dropped.skins, [0]);
    assert_eq!(report.dropped.skinned_nodes, [1]);
    assert_eq!(report.dropped.animations.len(), 3);
    assert!(c.json["asset"]["copyright"]
        .as_str()
        .unwrap()
        .contains("PixelMannen"));
    // The image's bytes are the input's.
    let (_, _, src_images) = gltf::import(&path).unwrap();
    let (_, _, images) = gltf::import_slice(&glb).unwrap();
    assert_eq!(images[0].pixels, src_images[0].pixels);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fox.glb");
    asset.write(&out).unwrap();
    common::validate(&[out], false);
}

/// --keep-skin: one clip baked (Walk); skin, JOINTS/WEIGHTS and the joints'
/// channels stay, and the other clips are untouched.
#[test]
fn fox_keep_skin_keeps_the_skin_and_the_other_clips() {
    let Some(path) = fox() else { return };
    let (asset, report) = encode_asset(&path, &options(Some(vec![1]), true)).unwrap();
    let glb = asset.to_glb().unwrap();
    let c = check_output(&path, &glb, None);
    assert_eq!(c.clips.len(), 1);
    assert_eq!(c.clips[0].0, "Walk");
    assert_eq!(c.doc.skins().count(), 1);
    assert_eq!(c.doc.nodes().nth(1).unwrap().skin().unwrap().index(), 0);
    assert_eq!(
        attributes(&c.doc),
        [vec!["POSITION", "TEXCOORD_0", "JOINTS_0", "WEIGHTS_0"]]
    );
    let names: Vec<&str> = c.doc.animations().map(|a| a.name().unwrap()).collect();
    assert_eq!(names, ["Survey", "Walk", "Run"]);
    assert!(c.doc.animations().all(|a| a.channels().count() == 21));
    assert!(report.dropped.channels.is_empty() && report.dropped.skins.is_empty());
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fox-keep.glb");
    asset.write(&out).unwrap();
    common::validate(&[out], false);
}

/// three-primitives.glb: nodes with translation and rotation (Character >
/// Body > Eyes). The streams are in each node's space (not world: moving
/// them by the node's matrix changes them), all clips are baked, their
/// channels (bound nodes and their ancestor) and then both animations are
/// dropped, materials and TEXCOORD_0 stay. Written as .gltf + .bin too.
#[test]
fn transformed_nodes_get_node_space_streams() {
    let path = fixture("three-primitives.glb");
    let (asset, report) = encode_asset(&path, &options(None, false)).unwrap();
    let glb = asset.to_glb().unwrap();
    let c = check_output(&path, &glb, None);
    let names: Vec<&str> = c.clips.iter().map(|x| x.0.as_str()).collect();
    assert_eq!(names, ["Idle", "Wave"]);
    let b: Vec<(u64, u64, u64, u64)> = c.json["extensions"][EXTENSION]["clips"][1]["primitives"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| {
            let g = |k: &str| b[k].as_u64().unwrap();
            (g("mesh"), g("primitive"), g("group"), g("node"))
        })
        .collect();
    assert_eq!(b, [(0, 0, 0, 1), (0, 1, 1, 1), (1, 0, 2, 2)]);
    // The nodes are not at the origin: node space differs from world space.
    let world = world_matrices(&c.doc);
    assert!((world[2][3][1] - 1.6).abs() < 1e-6 && world[1][3][0] != 0.0);
    let (anim, _) = gltf_import::import(&path, &ImportOptions::default()).unwrap();
    let (json, bin) = chunks(&glb);
    let clip = &json["extensions"][EXTENSION]["clips"][0];
    let view = &json["bufferViews"][clip["bufferView"].as_u64().unwrap() as usize];
    let off = view["byteOffset"].as_u64().unwrap() as usize;
    let len = view["byteLength"].as_u64().unwrap() as usize;
    let local = decode_all(&bin[off..off + len]).unwrap();
    let far = far_apart(&anim, &local.positions);
    assert!(far > 0.5, "node space is world space: {far}");
    assert_eq!(c.doc.animations().count(), 0);
    assert_eq!(report.dropped.channels.len(), 6);
    assert!(report
        .dropped
        .channels
        .iter()
        .any(|d| d.node == 0 && d.reason == "ancestor of a bound node"));
    assert_eq!(c.doc.materials().count(), 3);
    for a in attributes(&c.doc) {
        assert_eq!(a, ["POSITION", "NORMAL", "TEXCOORD_0"]);
    }
    // The morph targets the streams replace are gone (no channel animates
    // the weights any more), and the report says so.
    assert_eq!(
        c.doc
            .meshes()
            .next()
            .unwrap()
            .primitives()
            .next()
            .unwrap()
            .morph_targets()
            .count(),
        0
    );
    assert_eq!(report.dropped.morph_targets, vec![(0, 2)]);
    // .gltf with a side .bin: the same asset.
    let dir = tempfile::tempdir().unwrap();
    let gltf_path = dir.path().join("three.gltf");
    asset.write(&gltf_path).unwrap();
    let (doc, buffers, _) = gltf::import(&gltf_path).expect("the .gltf and its .bin read back");
    assert_eq!(buffers.len(), 1);
    assert_eq!(&buffers[0].0[..asset.bin.len()], &asset.bin[..]);
    assert_eq!(doc.meshes().count(), 2);
    let glb_path = dir.path().join("three.glb");
    asset.write(&glb_path).unwrap();
    assert_eq!(std::fs::read(&glb_path).unwrap(), glb);
    common::validate(&[glb_path, gltf_path], false);
}

/// A clip longer than one segment is sampled and put in node space a
/// segment at a time: each stream is the file of the clip sampled whole,
/// put in node space and encoded, byte for byte.
#[test]
fn long_clips_stream_into_node_space() {
    let path = fixture("three-primitives.glb");
    let mut opts = options(None, false);
    opts.encode.segment_frames = 20;
    let (asset, report) = encode_asset(&path, &opts).unwrap();
    let src = gltf::Gltf::open(&path).unwrap();
    let globals = gltf_extension::rest_globals(&src.document);
    for (i, clip) in report.clips.iter().enumerate() {
        assert_eq!(
            clip.encoded.segments.len(),
            clip.frames.div_ceil(20),
            "clip {i}"
        );
        assert!(clip.frames > 20, "clip {i}");
        let import = ImportOptions {
            fps: None,
            animation: Some(clip.index),
        };
        let (world, r) = gltf_import::import(&path, &import).unwrap();
        let local = gltf_extension::to_node_space(&world, &r.sources, &globals).unwrap();
        let whole = dymesh_encoder::encode(&local, &opts.encode).unwrap();
        assert_eq!(clip.encoded.bytes, whole.bytes, "clip {i}");
    }
    let glb = asset.to_glb().unwrap();
    check_output(&path, &glb, None);
}

/// The largest distance between a world-space sample and the stream's
/// node-space position of the same vertex.
fn far_apart(world: &Animation, local: &[f32]) -> f64 {
    world
        .positions
        .iter()
        .zip(local)
        .map(|(a, b)| f64::from((a - b).abs()))
        .fold(0.0, f64::max)
}

/// clip-24fps.glb: a skinned mesh beside a translated armature; the skin
/// and its rotation channels go, the clip keeps 83 frames at 24/1.
#[test]
fn a_skinned_fixture_loses_its_skin() {
    let path = fixture("clip-24fps.glb");
    let (asset, report) = encode_asset(&path, &options(None, false)).unwrap();
    let glb = asset.to_glb().unwrap();
    let c = check_output(&path, &glb, None);
    assert_eq!(c.clips[0].2, 83);
    assert_eq!(c.doc.skins().count(), 0);
    assert_eq!(
        attributes(&c.doc),
        [vec!["POSITION", "NORMAL", "TEXCOORD_0"]]
    );
    let dropped: Vec<&str> = report
        .dropped
        .attributes
        .iter()
        .map(|a| a.attribute.as_str())
        .collect();
    assert_eq!(dropped, ["JOINTS_0", "WEIGHTS_0"]);
    assert_eq!(report.dropped.channels.len(), 5);
    assert!(report
        .dropped
        .channels
        .iter()
        .all(|d| d.reason == "skin joint"));
    assert!(glb.len() < std::fs::read(&path).unwrap().len());
}

/// Bad inputs and options are typed errors.
#[test]
fn bad_inputs_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let junk = dir.path().join("junk.glb");
    std::fs::write(&junk, b"glTF\x02\0\0\0garbage").unwrap();
    assert!(matches!(
        encode_asset(&junk, &options(None, false)),
        Err(AssetError::Input(_))
    ));
    let bytes = std::fs::read(fixture("three-primitives.glb")).unwrap();
    for cut in [12, 20, 100, bytes.len() / 2, bytes.len() - 1] {
        let t = dir.path().join("cut.glb");
        std::fs::write(&t, &bytes[..cut]).unwrap();
        assert!(
            encode_asset(&t, &options(None, false)).is_err(),
            "cut at {cut}"
        );
    }
    assert!(matches!(
        encode_asset(&fixture("static.glb"), &options(None, false)),
        Err(AssetError::Input(_))
    ));
    let e = encode_asset(
        &fixture("three-primitives.glb"),
        &options(Some(vec![2]), false),
    )
    .unwrap_err();
    assert!(e.to_string().contains("no animation 2"), "{e}");
    let mut reorder = options(None, false);
    reorder.encode.reorder = true;
    assert!(matches!(
        encode_asset(&fixture("three-primitives.glb"), &reorder),
        Err(AssetError::Unsupported { .. })
    ));
    // An output fed back in: it already has the extension.
    let (asset, _) = encode_asset(&fixture("clip-24fps.glb"), &options(None, false)).unwrap();
    let again = dir.path().join("again.glb");
    asset.write(&again).unwrap();
    assert!(matches!(
        encode_asset(&again, &options(None, false)),
        Err(AssetError::Unsupported { .. })
    ));
}

/// A `.gltf` input with its buffer in a side file (three-primitives.glb
/// split into JSON and .bin here) gives the same output as the GLB.
#[test]
fn a_gltf_input_with_a_side_bin() {
    let glb_path = fixture("three-primitives.glb");
    let (mut json, bin) = chunks(&std::fs::read(&glb_path).unwrap());
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("three side.bin"), &bin).unwrap();
    // A URI is percent-encoded; the gltf crate decodes it.
    json["buffers"][0]["uri"] = Value::from("three%20side.bin");
    let path = dir.path().join("three.gltf");
    std::fs::write(&path, serde_json::to_vec(&json).unwrap()).unwrap();
    let opts = options(Some(vec![1]), false);
    let (from_gltf, _) = encode_asset(&path, &opts).unwrap();
    let (from_glb, _) = encode_asset(&glb_path, &opts).unwrap();
    assert_eq!(from_gltf, from_glb);
    let c = check_output(&path, &from_gltf.to_glb().unwrap(), None);
    assert_eq!(c.clips[0].0, "Wave");
    // Idle was not baked: it stays, whole.
    let names: Vec<&str> = c.doc.animations().map(|a| a.name().unwrap()).collect();
    assert_eq!(names, ["Idle"]);
    assert_eq!(c.doc.animations().next().unwrap().channels().count(), 4);
}
