//! Every OBJ + PC2 fixture of `tests/fixtures/` (manifest.json: bow-tie and
//! non-manifold edges, degenerate and duplicate triangles, flipped faces,
//! unused vertices, weld seams and an unindexed mesh, a morph-stress board)
//! encodes with the default options and decodes to the input's vertex
//! count, vertex order and triangles: per group, the same set of corner
//! cycles (each in its canonical rotation, the decoder's output form),
//! within the KG target.

use dymesh_decoder::{Decoder, Info};
use dymesh_encoder::animation::canonical_rotation;
use dymesh_encoder::metrics::kg_error;
use dymesh_encoder::{decode_all, encode, io, Animation, Options};
use std::path::{Path, PathBuf};

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

/// The fixtures with an OBJ and a PC2, from the manifest.
fn obj_pc2_fixtures() -> Vec<(String, serde_json::Value)> {
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(fixtures().join("manifest.json")).unwrap()).unwrap();
    let mut out = vec![];
    for (name, f) in manifest["fixtures"].as_object().unwrap() {
        let files: Vec<&str> = f["files"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_str().unwrap())
            .collect();
        if files.iter().any(|x| x.ends_with(".obj")) && files.iter().any(|x| x.ends_with(".pc2")) {
            out.push((name.clone(), f.clone()));
        }
    }
    out
}

fn load(name: &str) -> Animation {
    let d = fixtures();
    io::load_animation(&[d.join(format!("{name}.obj")), d.join(format!("{name}.pc2"))]).unwrap()
}

/// The canonical corner cycles of `triangles`, sorted.
fn cycles(triangles: &[[u32; 3]]) -> Vec<[u32; 3]> {
    let mut v: Vec<[u32; 3]> = triangles.iter().map(|&t| canonical_rotation(t)).collect();
    v.sort_unstable();
    v
}

#[test]
fn every_obj_pc2_fixture_comes_back_exactly() {
    let all = obj_pc2_fixtures();
    assert!(all.len() >= 7, "{} fixtures", all.len());
    for (name, manifest) in all {
        let anim = load(&name);
        assert_eq!(
            anim.vertex_count as u64,
            manifest["vertices"].as_u64().unwrap()
        );
        assert_eq!(
            anim.triangles.len() as u64,
            manifest["triangles"].as_u64().unwrap()
        );
        let encoded = encode(&anim, &Options::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
        let decoded = decode_all(&encoded.bytes).unwrap();
        assert_eq!(
            decoded.info.vertex_count as usize, anim.vertex_count,
            "{name}"
        );
        assert_eq!(decoded.triangles.len(), anim.triangles.len(), "{name}");
        // The decoder's output form: every triangle canonically rotated.
        for t in &decoded.triangles {
            assert_eq!(*t, canonical_rotation(*t), "{name}");
        }
        assert_eq!(
            cycles(&decoded.triangles),
            cycles(&anim.triangles),
            "{name}"
        );
        let kg = kg_error(&anim, &decoded.positions);
        assert!(kg <= 0.1, "{name}: KG {kg}");
        assert!(
            (kg - encoded.kg).abs() < 1e-9,
            "{name}: reported {}",
            encoded.kg
        );
        println!(
            "{name}: {} bytes, KG {kg:.4} %, {:?}",
            encoded.bytes.len(),
            encoded.mesh
        );
    }
}

#[test]
fn welding_finds_the_seams_and_the_unindexed_rock() {
    let anim = load("weld-seams");
    let encoded = encode(&anim, &Options::default()).unwrap();
    // manifest.json: welding by trajectory leaves 128 vertices.
    assert_eq!(encoded.mesh.welded, 128);
    let info = Info::parse(&encoded.bytes).unwrap();
    assert_eq!(info.geometry_vertex_count(), 128);
    assert_eq!(info.extra_member_count(), 355 - 128);
    // Welded copies come back with identical positions.
    let decoded = decode_all(&encoded.bytes).unwrap();
    let v = anim.vertex_count;
    let p = |f: usize, i: usize| &decoded.positions[(f * v + i) * 3..(f * v + i) * 3 + 3];
    for f in 0..anim.frame_count {
        assert_eq!(p(f, 12), p(f, 24));
        assert_eq!(p(f, 0), p(f, 11));
    }
}

#[test]
fn non_manifold_vertices_split_into_aliases_that_cost_no_coefficients() {
    let anim = load("bowtie");
    let encoded = encode(&anim, &Options::default()).unwrap();
    let info = Info::parse(&encoded.bytes).unwrap();
    // Vertices 0 and 256 are each two fans: two coded vertices more.
    assert_eq!(info.connectivity.vertex_count, 322);
    assert_eq!(info.alias_count, 2);
    assert_eq!(info.geometry_vertex_count(), 320);
    let mut work = vec![0i32; info.work_words()];
    let dec = Decoder::new(&encoded.bytes, &mut work).unwrap();
    let geometry: u32 = (0..info.cluster_count)
        .map(|c| dec.cluster(c).unwrap().vertex_count())
        .sum();
    assert_eq!(geometry, 320);
}

#[test]
fn degenerate_and_duplicate_triangles_keep_their_corners() {
    let anim = load("degenerate-duplicate");
    let encoded = encode(&anim, &Options::default()).unwrap();
    let decoded = decode_all(&encoded.bytes).unwrap();
    for t in [
        [95, 95, 96],
        [172, 190, 190],
        [219, 219, 219],
        [288, 289, 290],
    ] {
        let c = canonical_rotation(t);
        assert!(decoded.triangles.contains(&c), "{t:?}");
    }
    // Both copies of the same-order duplicate, and the reversed one.
    let twice = canonical_rotation([137, 138, 156]);
    assert_eq!(decoded.triangles.iter().filter(|&&t| t == twice).count(), 2);
    assert!(decoded
        .triangles
        .contains(&canonical_rotation([40, 59, 58])));
    assert!(decoded
        .triangles
        .contains(&canonical_rotation([40, 58, 59])));
}

/// Groups and the time base survive the file: the decoder's group table,
/// its triangles group by group, OBJ `o` lines written back and read again,
/// and the MDD frame times.
#[test]
fn groups_and_time_come_back() {
    use dymesh_encoder::{FrameRate, Group, TimeBase};
    let mut anim = load("weld-seams");
    // The sphere and the rock of weld-seams (manifest.json), named.
    anim.groups = vec![
        Group {
            name: "sphere".into(),
            vertices: 0..115,
            triangles: 0..168,
        },
        Group {
            name: "rock \u{1f5ff}".into(),
            vertices: 115..355,
            triangles: 168..248,
        },
    ];
    anim.time = Some(TimeBase {
        rate: FrameRate {
            numerator: 30000,
            denominator: 1001,
        },
        start: 1.25,
    });
    let encoded = encode(&anim, &Options::default()).unwrap();
    let decoded = decode_all(&encoded.bytes).unwrap();
    assert_eq!(decoded.groups, anim.groups);
    assert_eq!(decoded.time(), anim.time);
    assert_eq!(decoded.info.frame_rate(), Some((30000, 1001)));
    assert_eq!(decoded.info.start_time(), Some(1.25));
    for g in &anim.groups {
        let (t, r) = (g.triangles.start as usize, g.triangles.end as usize);
        assert_eq!(
            cycles(&decoded.triangles[t..r]),
            cycles(&anim.triangles[t..r]),
            "{}",
            g.name
        );
    }
    // OBJ with an `o` line per group, read back: the same groups.
    let v = anim.vertex_count;
    let obj = io::obj::to_bytes_grouped(
        &decoded.positions[..v * 3],
        &decoded.triangles,
        &decoded.groups,
    )
    .unwrap();
    let mesh = io::obj::parse(&obj, Path::new("back.obj")).unwrap();
    assert_eq!(mesh.groups, anim.groups);
    // MDD frame times carry the rate and the start back in.
    let mdd =
        io::mdd::to_bytes_timed(v, anim.frame_count, &decoded.positions, decoded.time()).unwrap();
    let cache = io::mdd::parse(&mdd, Path::new("back.mdd")).unwrap();
    let t = cache.time.time_base(None).unwrap();
    assert_eq!(t.rate, FrameRate::from_fps(30000.0 / 1001.0).unwrap());
    assert!((t.start - 1.25).abs() < 1e-6);
    // PC2 cannot hold the rate: its start frame, with the rate given.
    let pc2 = io::pc2::to_bytes_from(v, anim.frame_count, &decoded.positions, 37.5).unwrap();
    let cache = io::pc2::parse(&pc2, Path::new("back.pc2")).unwrap();
    assert_eq!(cache.time.time_base(None), None);
    let t = cache.time.time_base(Some(30.0)).unwrap();
    assert_eq!(t.start, 1.25);
}

/// Reordered files of the fixtures: the triangles are the input's up to the
/// decoder's vertex order, every vertex comes back once.
#[test]
fn reordered_fixtures_keep_their_triangles() {
    for name in ["bowtie", "degenerate-duplicate", "weld-seams"] {
        let anim = load(name);
        let opts = Options {
            reorder: true,
            ..Options::default()
        };
        let encoded = encode(&anim, &opts).unwrap();
        let decoded = decode_all(&encoded.bytes).unwrap();
        assert!(!decoded.info.keeps_order());
        let order = dymesh_encoder::mesh::code(&anim, false)
            .unwrap()
            .input_of_output;
        let back: Vec<[u32; 3]> = decoded
            .triangles
            .iter()
            .map(|t| t.map(|x| order[x as usize]))
            .collect();
        assert_eq!(cycles(&back), cycles(&anim.triangles), "{name}");
    }
}
