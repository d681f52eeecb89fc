//! Every `dymesh` command through the real binary: outputs, `--json`, exit
//! statuses, messages, and no partial output on failure.

use std::path::{Path, PathBuf};
mod common;

use common::*;

fn json(args: &[&str]) -> serde_json::Value {
    serde_json::from_str(&ok(args)).expect("valid JSON")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A small animation written as OBJ + PC2, OBJ + MDD and OBJ frames.
struct Fixture {
    _dir: tempfile::TempDir,
    root: PathBuf,
}

impl Fixture {
    fn new() -> Fixture {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().to_path_buf();
        let anim = dymesh_cli::synth::generate(&dymesh_cli::synth::SynthParams {
            around: 8,
            along: 8,
            frames: 10,
        });
        dymesh_encoder::io::obj::write(&root.join("mesh.obj"), anim.frame(0), &anim.triangles)
            .unwrap();
        dymesh_encoder::io::pc2::write(
            &root.join("anim.pc2"),
            anim.vertex_count,
            anim.frame_count,
            &anim.positions,
        )
        .unwrap();
        dymesh_encoder::io::mdd::write(
            &root.join("anim.mdd"),
            anim.vertex_count,
            anim.frame_count,
            &anim.positions,
        )
        .unwrap();
        dymesh_encoder::io::sequence::write(
            &root.join("frames"),
            anim.vertex_count,
            anim.frame_count,
            &anim.positions,
            &anim.triangles,
        )
        .unwrap();
        Fixture { _dir: dir, root }
    }

    fn p(&self, name: &str) -> PathBuf {
        self.root.join(name)
    }
}

fn canon(t: &[[u32; 3]]) -> Vec<[u32; 3]> {
    let mut v: Vec<[u32; 3]> = t
        .iter()
        .map(|t| {
            let r = (0..3).min_by_key(|&i| t[i]).unwrap();
            [t[r], t[(r + 1) % 3], t[(r + 2) % 3]]
        })
        .collect();
    v.sort();
    v
}

#[test]
fn encode_decode_info_eval_with_json() {
    let fx = Fixture::new();
    let (mesh, pc2, dym) = (fx.p("mesh.obj"), fx.p("anim.pc2"), fx.p("a.dym"));
    let e = json(&[
        "encode",
        s(&mesh),
        s(&pc2),
        "-o",
        s(&dym),
        "--kg",
        "0.5",
        "--json",
    ]);
    assert_eq!(
        e["bytes"].as_u64().unwrap(),
        std::fs::metadata(&dym).unwrap().len()
    );
    assert!(e["kg_percent"].as_f64().unwrap() <= 0.5);

    let i = json(&["info", s(&dym), "--json"]);
    assert_eq!(i["vertices"], e["vertices"]);
    assert_eq!(i["keeps_order"], true);
    let chunks = i["chunk_bytes"].as_object().unwrap();
    for name in [
        "connectivity",
        "vertex_map",
        "triangles",
        "groups",
        "cluster_table",
        "basis",
        "means",
        "coefficients",
    ] {
        assert!(chunks.contains_key(name), "{name}");
    }
    assert!(i["decoder_memory_bytes"].as_u64().unwrap() > 0);
    assert!(ok(&["info", s(&dym)]).contains("decoder memory"));

    // Decode to PC2 and to OBJ frames, and the mesh.
    let (out_pc2, out_obj, out_dir) = (fx.p("out.pc2"), fx.p("out.obj"), fx.p("outframes/"));
    let d = json(&[
        "decode",
        s(&dym),
        "-o",
        s(&out_pc2),
        "--mesh",
        s(&out_obj),
        "--json",
    ]);
    assert_eq!(d["frames"].as_u64(), Some(10));
    ok(&["decode", s(&dym), "-o", s(&out_dir)]);
    assert_eq!(std::fs::read_dir(&out_dir).unwrap().count(), 10);

    // The mesh's triangles are the input's, in the input's vertex order.
    let orig = dymesh_encoder::io::obj::read(&mesh).unwrap();
    let back = dymesh_encoder::io::obj::read(&out_obj).unwrap();
    assert_eq!(canon(&orig.triangles), canon(&back.triangles));
    let worst = orig
        .positions
        .iter()
        .zip(&back.positions)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(worst < 0.05, "vertex order or positions differ: {worst}");

    // Eval agrees with encode's own measurement.
    let v = json(&["eval", s(&mesh), s(&pc2), s(&dym), "--json"]);
    assert!((v["kg_percent"].as_f64().unwrap() - e["kg_percent"].as_f64().unwrap()).abs() < 1e-9);
    assert!(v["sted"].as_f64().unwrap() >= 0.0);
    assert!(ok(&["eval", s(&mesh), s(&pc2), s(&dym)]).contains("STED"));
}

#[test]
fn encodes_mdd_and_obj_frames_alike() {
    let fx = Fixture::new();
    let a = json(&[
        "encode",
        s(&fx.p("mesh.obj")),
        s(&fx.p("anim.mdd")),
        "-o",
        s(&fx.p("m.dym")),
        "--json",
    ]);
    let b = json(&[
        "encode",
        s(&fx.p("frames")),
        "-o",
        s(&fx.p("f.dym")),
        "--json",
    ]);
    let c = json(&[
        "encode",
        s(&fx.p("mesh.obj")),
        s(&fx.p("anim.pc2")),
        "-o",
        s(&fx.p("p.dym")),
        "--json",
    ]);
    // The MDD's frame times (25 fps) are a time base: the PC2 with the
    // same rate gives the same file, the OBJ frames the same without one.
    let d = json(&[
        "encode",
        s(&fx.p("mesh.obj")),
        s(&fx.p("anim.pc2")),
        "--fps",
        "25",
        "-o",
        s(&fx.p("p25.dym")),
        "--json",
    ]);
    assert_eq!(a["bytes"], d["bytes"]);
    assert_eq!(b["bytes"], c["bytes"]);
    assert_eq!(
        std::fs::read(fx.p("m.dym")).unwrap(),
        std::fs::read(fx.p("p25.dym")).unwrap()
    );
    let info = json(&["info", s(&fx.p("m.dym")), "--json"]);
    assert_eq!(info["frame_rate"], serde_json::json!([25, 1]));
    let info = json(&["info", s(&fx.p("p.dym")), "--json"]);
    assert!(info["frame_rate"].is_null());
    assert_eq!(
        std::fs::read(fx.p("f.dym")).unwrap(),
        std::fs::read(fx.p("p.dym")).unwrap()
    );
    assert_eq!(c["streamed"], false);
    // In segments: the cache and the OBJ frames are both read from disk a
    // segment at a time, the same file.
    let mut files = Vec::new();
    for (inputs, out) in [
        (vec![fx.p("mesh.obj"), fx.p("anim.pc2")], "sp.dym"),
        (vec![fx.p("frames")], "sf.dym"),
    ] {
        let mut args = vec!["encode"];
        args.extend(inputs.iter().map(|p| s(p)));
        let out = fx.p(out);
        args.extend(["-o", s(&out), "--segment-frames", "2", "--json"]);
        let v = json(&args);
        assert_eq!(v["streamed"], true, "{v}");
        assert!(v["segments"].as_array().unwrap().len() >= 2, "{v}");
        files.push(std::fs::read(&out).unwrap());
    }
    assert_eq!(files[0], files[1]);
}

#[test]
fn reorder_and_error_bound_options() {
    let fx = Fixture::new();
    let (mesh, pc2) = (fx.p("mesh.obj"), fx.p("anim.pc2"));
    let kept = json(&[
        "encode",
        s(&mesh),
        s(&pc2),
        "-o",
        s(&fx.p("k.dym")),
        "--json",
    ]);
    let re = json(&[
        "encode",
        s(&mesh),
        s(&pc2),
        "-o",
        s(&fx.p("r.dym")),
        "--reorder",
        "--json",
    ]);
    assert!(re["bytes"].as_u64() < kept["bytes"].as_u64());
    let e = json(&[
        "encode",
        s(&mesh),
        s(&pc2),
        "-o",
        s(&fx.p("e.dym")),
        "--error",
        "0.02",
        "--clusters",
        "1",
        "--json",
    ]);
    assert!(e["bytes"].as_u64().unwrap() > 0);
}

#[test]
fn demo_runs_without_files() {
    let out = ok(&["demo", "--vertices", "300", "--frames", "20"]);
    assert!(out.contains("bpfv") && out.contains("KG error"), "{out}");
    let j = json(&["demo", "--vertices", "300", "--frames", "20", "--json"]);
    assert!(j["kg_percent"].as_f64().unwrap() <= 0.1);
}

/// Runs a failing command: exit status 2, a message naming `needle` on
/// stderr, and `output` not created (nor any temporary file beside it).
fn refuses(args: &[&str], needle: &str, output: &Path) {
    let out = dymesh(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "dymesh {args:?}: {err}");
    assert!(
        err.contains(needle),
        "stderr of {args:?} lacks {needle:?}: {err}"
    );
    assert!(!output.exists(), "{} was left behind", output.display());
    let leftovers: Vec<_> = std::fs::read_dir(output.parent().unwrap())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

#[test]
fn bad_inputs_are_refused_cleanly() {
    let fx = Fixture::new();
    let out = fx.p("never.dym");
    let o = s(&out);
    let (mesh, pc2) = (fx.p("mesh.obj"), fx.p("anim.pc2"));
    // Missing file.
    refuses(
        &["encode", s(&fx.p("nope.obj")), s(&pc2), "-o", o],
        "nope.obj",
        &out,
    );
    // Unparsable OBJ number.
    std::fs::write(fx.p("bad.obj"), "v 0 0 0\nv 1 0 0\nv 0 x 0\nf 1 2 3\n").unwrap();
    refuses(
        &["encode", s(&fx.p("bad.obj")), s(&pc2), "-o", o],
        "bad.obj:3",
        &out,
    );
    // Face index out of range.
    std::fs::write(fx.p("range.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n").unwrap();
    refuses(
        &["encode", s(&fx.p("range.obj")), s(&pc2), "-o", o],
        "range.obj:4",
        &out,
    );
    // PC2 whose header disagrees with its length.
    let mut bytes = std::fs::read(&pc2).unwrap();
    bytes.truncate(bytes.len() - 5);
    std::fs::write(fx.p("short.pc2"), &bytes).unwrap();
    refuses(
        &["encode", s(&mesh), s(&fx.p("short.pc2")), "-o", o],
        "short.pc2",
        &out,
    );
    // Cache vertex count differs from the mesh.
    std::fs::write(fx.p("small.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    refuses(
        &["encode", s(&fx.p("small.obj")), s(&pc2), "-o", o],
        "small.obj",
        &out,
    );
    // Not a PC2.
    std::fs::write(
        fx.p("junk.pc2"),
        b"hello world, this is not a point cache at all",
    )
    .unwrap();
    refuses(
        &["encode", s(&mesh), s(&fx.p("junk.pc2")), "-o", o],
        "junk.pc2",
        &out,
    );
    // A non-manifold mesh (an edge in three triangles) is no bad input: it
    // encodes, and its triangles come back.
    std::fs::write(
        fx.p("fin.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n",
    )
    .unwrap();
    let cache = dymesh_encoder::io::pc2::to_bytes(
        5,
        1,
        &[0., 0., 0., 1., 0., 0., 0., 1., 0., 0., -1., 0., 0., 0., 1.],
    )
    .unwrap();
    std::fs::write(fx.p("fin.pc2"), cache).unwrap();
    ok(&[
        "encode",
        s(&fx.p("fin.obj")),
        s(&fx.p("fin.pc2")),
        "-o",
        s(&fx.p("fin.dym")),
    ]);
    let fin = dymesh_encoder::decode_all(&std::fs::read(fx.p("fin.dym")).unwrap()).unwrap();
    assert_eq!(fin.triangles.len(), 3);
    // Decoding a file that is not a .dym, and a corrupted one.
    let pc2_out = fx.p("x.pc2");
    refuses(
        &["decode", s(&mesh), "-o", s(&pc2_out)],
        "not a dymesh file",
        &pc2_out,
    );
    ok(&["encode", s(&mesh), s(&pc2), "-o", s(&fx.p("good.dym"))]);
    let mut dym = std::fs::read(fx.p("good.dym")).unwrap();
    let at = dym.len() - 3;
    dym[at] ^= 0x10;
    std::fs::write(fx.p("flipped.dym"), &dym).unwrap();
    refuses(
        &["decode", s(&fx.p("flipped.dym")), "-o", s(&pc2_out)],
        "checksum",
        &pc2_out,
    );
    refuses(&["info", s(&fx.p("flipped.dym"))], "checksum", &pc2_out);
    // Bad option values.
    refuses(
        &["encode", s(&mesh), s(&pc2), "-o", o, "--kg=0"],
        "--kg",
        &out,
    );
    refuses(
        &["encode", s(&mesh), s(&pc2), "-o", o, "--clusters", "0"],
        "clusters",
        &out,
    );
    refuses(
        &[
            "encode",
            s(&mesh),
            s(&pc2),
            "-o",
            o,
            "--clustering",
            "spectral",
        ],
        "kmeans-l1",
        &out,
    );
    refuses(
        &[
            "encode",
            s(&mesh),
            s(&pc2),
            "-o",
            o,
            "--distance-norm",
            "0.5",
        ],
        "distance-norm",
        &out,
    );
}

/// `--threads N` runs the encoder on a pool of N threads: the file is the
/// same byte for byte for every N (single and batch mode), the JSON reports
/// the count and the stage times, and 0 is refused.
#[test]
fn thread_count_does_not_change_the_output() {
    let f = Fixture::new();
    let (mesh, pc2) = (f.p("mesh.obj"), f.p("anim.pc2"));
    let mut files = vec![];
    for n in ["1", "2", "3"] {
        let out = f.p(&format!("t{n}.dym"));
        let v = json(&[
            "encode",
            s(&mesh),
            s(&pc2),
            "-o",
            s(&out),
            "--kg",
            "0.5",
            "--threads",
            n,
            "--json",
        ]);
        assert_eq!(v["threads"].as_u64(), Some(n.parse().unwrap()));
        let stages = v["stage_seconds"].as_object().unwrap();
        for key in ["read", "connectivity", "clustering", "rate_search", "write"] {
            assert!(stages[key].as_f64().unwrap() >= 0.0, "{key}");
        }
        assert!(v["candidates_decoded"].as_u64().unwrap() >= 1);
        files.push(std::fs::read(&out).unwrap());
    }
    assert!(files.windows(2).all(|w| w[0] == w[1]));
    for n in ["1", "2"] {
        let dir = f.p(&format!("batch{n}"));
        ok(&[
            "encode",
            "--batch",
            s(&mesh),
            s(&pc2),
            "-o",
            s(&dir),
            "--kg",
            "0.5",
            "--threads",
            n,
            "--quiet",
        ]);
        assert_eq!(std::fs::read(dir.join("mesh.dym")).unwrap(), files[0]);
    }
    let out = dymesh(&[
        "encode",
        s(&mesh),
        s(&pc2),
        "-o",
        s(&f.p("t0.dym")),
        "--threads",
        "0",
    ]);
    assert_eq!(out.status.code(), Some(2));
}

/// The same on an animation large enough that the cluster PCAs take the
/// Lanczos path (subspaces beyond the dense solver's 48 dimensions) and
/// the refinement its blocked products (several blocks of 256 vertices).
#[test]
fn thread_count_does_not_change_a_larger_output() {
    let dir = tempfile::tempdir().unwrap();
    let anim = dymesh_cli::synth::generate(&dymesh_cli::synth::SynthParams {
        around: 16,
        along: 48,
        frames: 60,
    });
    let (mesh, pc2) = (dir.path().join("m.obj"), dir.path().join("m.pc2"));
    dymesh_encoder::io::obj::write(&mesh, anim.frame(0), &anim.triangles).unwrap();
    dymesh_encoder::io::pc2::write(&pc2, anim.vertex_count, anim.frame_count, &anim.positions)
        .unwrap();
    let files: Vec<Vec<u8>> = ["1", "2"]
        .iter()
        .map(|n| {
            let out = dir.path().join(format!("t{n}.dym"));
            ok(&[
                "encode",
                s(&mesh),
                s(&pc2),
                "-o",
                s(&out),
                "--kg",
                "0.1",
                "--threads",
                n,
                "--quiet",
            ]);
            std::fs::read(&out).unwrap()
        })
        .collect();
    assert_eq!(files[0], files[1]);
}
