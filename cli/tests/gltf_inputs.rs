//! glTF inputs and output names through the real binary (issue 12): which
//! clip `encode` samples and at which rate, `info` on a glTF, `eval` with
//! encode's input options, strips and fans, a file without animation, the
//! output extensions of `decode` and `export`, `-o` checks, batch messages
//! and `--help`. On the fixtures of tests/fixtures (README.md there) and on
//! `../shared/data/Fox.glb` (CC BY 4.0: low poly fox by PixelMannen, rigging
//! and animation by @tomkranis, glTF conversion by @AsoboStudio and
//! @scurest; see ../shared/data/README.md), skipped with a message when
//! ../shared/data is missing, a failure under CI=true.

use serde_json::Value;
use std::path::Path;
mod common;

use common::*;

fn json(args: &[&str]) -> Value {
    let mut a = args.to_vec();
    a.push("--json");
    serde_json::from_str(&ok(&a)).expect("valid JSON")
}

/// A refused command: exit status 2 and its stderr.
fn refused(args: &[&str]) -> String {
    let out = dymesh(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "dymesh {args:?}: {err}");
    assert!(out.stdout.is_empty(), "dymesh {args:?} printed a result");
    err
}

fn fixture(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/fixtures")
        .join(name)
        .to_str()
        .unwrap()
        .to_string()
}

fn fox() -> Option<String> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/Fox.glb");
    if p.exists() {
        return Some(p.to_str().unwrap().to_string());
    }
    assert!(
        std::env::var("CI").as_deref() != Ok("true"),
        "CI=true but {} is missing",
        p.display()
    );
    println!("skipped: ../shared/data not found");
    None
}

struct Tmp(tempfile::TempDir);

impl Tmp {
    fn new() -> Tmp {
        Tmp(tempfile::tempdir().unwrap())
    }
    fn p(&self, name: &str) -> String {
        self.0.path().join(name).to_str().unwrap().to_string()
    }
}

/// PC2 vertex and frame counts.
fn pc2_shape(path: &str) -> (i32, i32) {
    let b = std::fs::read(path).unwrap();
    assert!(b.starts_with(b"POINTCACHE2\0"), "{path} is not a PC2");
    let i = |o: usize| i32::from_le_bytes(b[o..o + 4].try_into().unwrap());
    (i(16), i(28))
}

/// Encodes with defaults: exit 0, the clip and rate reported, decoded to
/// the vertex and frame counts, and `eval` (same input options) within KG 0.1 %.
fn encode_decode_eval(input: &str, extra: &[&str], t: &Tmp, name: &str) -> Value {
    let dym = t.p(&format!("{name}.dym"));
    let mut args = vec!["encode", input, "-o", &dym];
    args.extend_from_slice(extra);
    let v = json(&args);
    let pc2 = t.p(&format!("{name}.pc2"));
    ok(&["decode", &dym, "-o", &pc2]);
    assert_eq!(
        pc2_shape(&pc2),
        (
            v["vertices"].as_i64().unwrap() as i32,
            v["frames"].as_i64().unwrap() as i32
        ),
        "{name}"
    );
    let mut args = vec!["eval", input, &dym];
    args.extend_from_slice(extra);
    let e = json(&args);
    let kg = e["kg_percent"].as_f64().unwrap();
    assert!(kg <= 0.1, "{name}: KG {kg} % by eval");
    v
}

/// Every animated glTF fixture encodes with defaults; the report names the
/// clip, its frames and rate (text and JSON).
#[test]
fn every_animated_fixture_encodes_and_reports_its_clip() {
    let t = Tmp::new();
    // (file, clip, frames, rate, rule, vertices, triangles)
    let cases = [
        ("strips-fans", "Flutter", 61, "30/1", "key_rate", 290, 500),
        (
            "three-primitives",
            "Idle",
            61,
            "30/1",
            "key_rate",
            928,
            1608,
        ),
        ("clip-24fps", "Sway", 83, "24/1", "key_rate", 398, 792),
        (
            "sparse-cubic",
            "Swing",
            312,
            "30/1",
            "cubic_spline",
            264,
            520,
        ),
        (
            "morph-stress",
            "Individuals",
            61,
            "24/1",
            "key_rate",
            1000,
            1872,
        ),
    ];
    for (file, clip, frames, rate, rule, v, tri) in cases {
        let input = fixture(&format!("{file}.glb"));
        let r = encode_decode_eval(&input, &[], &t, file);
        let a = &r["gltf"]["animation"];
        assert_eq!(a["name"], clip, "{file}");
        assert_eq!(a["index"], 0, "{file}");
        assert_eq!(a["frames"], frames, "{file}");
        assert_eq!(r["frames"], frames, "{file}");
        assert_eq!(a["rate"], rate, "{file}");
        assert_eq!(a["rate_rule"], rule, "{file}");
        assert_eq!(
            (r["vertices"].as_i64(), r["triangles"].as_i64()),
            (Some(v), Some(tri))
        );
        // The text report says the same.
        let text = ok(&["encode", &input, "-o", &t.p("text.dym"), "--clusters", "1"]);
        let fps = rate.trim_end_matches("/1");
        let line = format!("animation 0 \"{clip}\" (");
        assert!(text.contains(&line), "{file}: {text}");
        assert!(
            text.contains(&format!("{frames} frames at {fps} fps")),
            "{file}: {text}"
        );
    }
}

/// A clip longer than one segment is sampled a segment at a time (streamed),
/// with the same report; the file decodes to every frame within the target.
#[test]
fn a_long_clip_is_sampled_a_segment_at_a_time() {
    let t = Tmp::new();
    let input = fixture("sparse-cubic.glb");
    let dym = t.p("long.dym");
    let r = json(&["encode", &input, "-o", &dym, "--segment-frames", "100"]);
    assert_eq!(r["streamed"], true, "{r}");
    let kg = json(&["eval", &input, &dym])["kg_percent"]
        .as_f64()
        .unwrap();
    assert!(kg <= 0.1, "KG {kg} % by eval");
    assert_eq!(r["segments"].as_array().unwrap().len(), 4, "{r}");
    assert_eq!(r["gltf"]["animation"]["name"], "Swing", "{r}");
    assert_eq!(r["gltf"]["animation"]["frames"], 312, "{r}");
    let text = ok(&[
        "encode",
        &input,
        "-o",
        &t.p("long-text.dym"),
        "--segment-frames",
        "100",
    ]);
    assert!(text.contains("animation 0 \"Swing\" ("), "{text}");
    assert!(text.contains("(streamed)"), "{text}");
    // The short clip of the same file is encoded in memory.
    let short = json(&["encode", &input, "-o", &t.p("short.dym")]);
    assert_eq!(short["streamed"], false, "{short}");
}

/// three-primitives.glb: Body's two primitives and Eyes are three named
/// groups; --animation 1 samples "Wave" and the report lists "Idle".
#[test]
fn groups_and_the_choice_of_animation() {
    let t = Tmp::new();
    let input = fixture("three-primitives.glb");
    let r = encode_decode_eval(&input, &["--animation", "1"], &t, "wave");
    let g = &r["gltf"];
    assert_eq!(g["animation"]["name"], "Wave");
    assert_eq!(g["animation"]["frames"], 106);
    let others: Vec<&str> = g["other_animations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["name"].as_str().unwrap())
        .collect();
    assert_eq!(others, ["Idle"]);
    let groups: Vec<(String, Value, Value)> = g["groups"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| {
            (
                x["name"].as_str().unwrap().to_string(),
                x["vertices"].clone(),
                x["triangles"].clone(),
            )
        })
        .collect();
    use serde_json::json;
    assert_eq!(
        groups,
        [
            ("Body/Skin".to_string(), json!([0, 405]), json!([0, 712])),
            (
                "Body/Cloth".to_string(),
                json!([405, 806]),
                json!([712, 1448])
            ),
            ("Eyes".to_string(), json!([806, 928]), json!([1448, 1608])),
        ]
    );
    let text = ok(&["encode", &input, "-o", &t.p("idle.dym"), "--clusters", "1"]);
    assert!(text.contains("animation 0 \"Idle\" (of 2)"), "{text}");
    assert!(
        text.contains("other animations: 1 \"Wave\" (3.5000 s)"),
        "{text}"
    );
    assert!(
        text.contains("3 groups: Body/Skin (405 vertices, 712 triangles)"),
        "{text}"
    );
    // An animation the file does not have.
    let err = refused(&["encode", &input, "--animation", "2", "-o", &t.p("no.dym")]);
    assert!(
        err.contains("no animation 2 (the file has 2: 0 Idle, 1 Wave)"),
        "{err}"
    );
}

/// strips-fans.glb: the strip and the fan are triangles now (the release
/// encoder dropped them without a word); the 36 row joins are dropped and
/// said so.
#[test]
fn strips_and_fans_are_encoded() {
    let t = Tmp::new();
    let input = fixture("strips-fans.glb");
    let r = json(&["encode", &input, "-o", &t.p("f.dym")]);
    assert_eq!(r["gltf"]["dropped_degenerate_triangles"], 36);
    let names: Vec<&str> = r["gltf"]["groups"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["Flag/Pole", "Flag/Flag", "Flag/Finial"]);
    let text = ok(&["encode", &input, "-o", &t.p("f.dym")]);
    assert!(
        text.contains("36 degenerate strip/fan triangle(s) dropped"),
        "{text}"
    );
}

/// sparse-cubic.glb: 2 CUBICSPLINE keys over 10.4 s give 312 frames at 30
/// fps (floor(10.3999996 x 30) + 1: the end key is a float32), not 2;
/// --fps overrides.
#[test]
fn sparse_keys_are_sampled_at_30_fps() {
    let t = Tmp::new();
    let input = fixture("sparse-cubic.glb");
    let r = json(&["encode", &input, "-o", &t.p("s.dym")]);
    let a = &r["gltf"]["animation"];
    let duration = a["duration"].as_f64().unwrap();
    // (serde_json reads floats to within an ulp)
    assert!((duration - f64::from(10.4f32)).abs() < 1e-12, "{duration}");
    let want = (duration * 30.0 + 1e-6).floor() as i64 + 1;
    assert_eq!((a["frames"].as_i64(), want), (Some(312), 312));
    assert_eq!(a["interpolation"], serde_json::json!(["CUBICSPLINE"]));
    let text = ok(&["encode", &input, "-o", &t.p("s.dym")]);
    assert!(
        text.contains("312 frames at 30 fps (cubic-spline keys sparser than 30 fps"),
        "{text}"
    );
    let r = json(&["encode", &input, "--fps", "10", "-o", &t.p("s10.dym")]);
    // floor(10.3999996 x 10 + 1e-6) + 1 = 104 (three.js's count too).
    assert_eq!(r["frames"], 104);
    assert_eq!(r["gltf"]["animation"]["rate_rule"], "given");
}

/// clip-24fps.glb: 83 frames at 24/1; `--fps 25` gives 86 frames, and
/// eval reads the original with the same flag. (`--fps 30` meets issue
/// 12's rate-control refusal, "no setting reaches KG 0.1%": branch `rate`.)
#[test]
fn a_24_fps_clip_and_fps_in_eval() {
    let t = Tmp::new();
    let input = fixture("clip-24fps.glb");
    let r = json(&["encode", &input, "-o", &t.p("c.dym")]);
    assert_eq!(r["gltf"]["animation"]["rate"], "24/1");
    assert_eq!(r["gltf"]["animation"]["fps"], 24.0);
    assert_eq!(r["frames"], 83);
    let r = encode_decode_eval(&input, &["--fps", "25"], &t, "c25");
    assert_eq!(r["frames"], 86);
    // Without --fps, eval reads 83 frames and says which flag fits.
    let err = refused(&["eval", &input, &t.p("c25.dym")]);
    assert!(
        err.contains("has 398 vertices x 86 frames, but")
            && err.contains("gives 398 x 83")
            && err.contains("--animation 0 --fps 25"),
        "{err}"
    );
}

/// static.glb: refused, exit 2, naming the file once and saying it has no
/// animation and one mesh; no output written.
#[test]
fn a_file_without_animation_is_refused() {
    let t = Tmp::new();
    let input = fixture("static.glb");
    let out = t.p("static.dym");
    let err = refused(&["encode", &input, "-o", &out]);
    assert!(
        err.contains("static.glb: the glTF has no animation (1 mesh, 162 vertices"),
        "{err}"
    );
    assert_eq!(err.matches("static.glb").count(), 1, "{err}");
    assert!(!Path::new(&out).exists());
    // info says so too.
    let text = ok(&["info", &input]);
    assert!(text.contains("0 animations"), "{text}");
    assert!(
        text.contains("no animation: encode refuses this file"),
        "{text}"
    );
}

/// `info FILE.glb`: meshes and animations instead of "bad magic".
#[test]
fn info_lists_a_gltf() {
    let text = ok(&["info", &fixture("three-primitives.glb")]);
    for needle in [
        "glTF, 2 meshes, 2 animations; encode reads 928 vertices, 1608 triangles",
        "mesh 0 \"Body\": 2 primitives, 806 vertices, 1448 triangles, 2 morph targets, not skinned; node Body",
        "mesh 1 \"Eyes\": 1 primitive, 122 vertices, 160 triangles",
        "animation 0 \"Idle\": 2.0000 s (0.0000 s to 2.0000 s), 4 channels, 61 keys, LINEAR; encode samples 61 frames at 30 fps",
        "animation 1 \"Wave\": 3.5000 s",
    ] {
        assert!(text.contains(needle), "lacks {needle:?}: {text}");
    }
    let v = json(&["info", &fixture("clip-24fps.glb")]);
    assert_eq!(v["command"], "info_gltf");
    assert_eq!(v["meshes"][0]["skinned"], true);
    assert_eq!(v["animations"][0]["frames"], 83);
    let v = json(&["info", &fixture("sparse-cubic.glb")]);
    assert_eq!(v["animations"][0]["rate_rule"], "cubic_spline");
    assert_eq!(v["animations"][0]["keys"], 2);
    // A .gltf name that is not a glTF: an error naming it, not "bad magic".
    let t = Tmp::new();
    std::fs::write(t.p("x.gltf"), "not json").unwrap();
    let err = refused(&["info", &t.p("x.gltf")]);
    assert!(err.contains("x.gltf: not a valid glTF"), "{err}");
}

/// Fox.glb's three clips: each encodes with --animation N and reports its
/// name, frames and rate; the durations are the file's last key times;
/// eval with the same --animation is within the target; info shows the
/// credit the file carries.
#[test]
fn fox_three_animations() {
    let Some(fox) = fox() else { return };
    let t = Tmp::new();
    let want = [
        ("Survey", f64::from(3.4166667f32), 83),
        ("Walk", f64::from(0.708_333_3_f32), 18),
        ("Run", f64::from(1.1583333f32), 28),
    ];
    for (i, (name, duration, frames)) in want.into_iter().enumerate() {
        let n = i.to_string();
        let r = encode_decode_eval(&fox, &["--animation", &n], &t, name);
        let a = &r["gltf"]["animation"];
        assert_eq!(a["name"], name);
        let d = a["duration"].as_f64().unwrap();
        assert!((d - duration).abs() < 1e-12, "{name}: {d}");
        assert_eq!(a["frames"], frames, "{name}");
        assert_eq!(a["rate"], "24/1", "{name}");
        assert_eq!(r["vertices"], 1728);
        assert_eq!(r["gltf"]["other_animations"].as_array().unwrap().len(), 2);
    }
    // The "has 1728 vertices x 28 frames, the original 1728 x 83".
    let err = refused(&["eval", &fox, &t.p("Run.dym")]);
    assert!(err.contains("--animation 2"), "{err}");
    let text = ok(&["info", &fox]);
    assert!(
        text.contains("copyright: CC-BY 4.0 Model by PixelMannen"),
        "{text}"
    );
    assert!(text.contains("animation 2 \"Run\": 1.1583 s"), "{text}");
}

/// decode honours -o's extension: .pc2, .mdd, NAME.obj (one OBJ per
/// frame), a directory; anything else is refused listing those.
#[test]
fn decode_output_names() {
    let t = Tmp::new();
    let dym = t.p("c.dym");
    ok(&[
        "encode",
        &fixture("clip-24fps.glb"),
        "-o",
        &dym,
        "--clusters",
        "1",
    ]);
    let v = json(&["decode", &dym, "-o", &t.p("frames.obj")]);
    let written: Vec<&str> = v["written"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    assert_eq!(written.len(), 83);
    assert_eq!(written[0], t.p("frames_0000.obj"));
    assert_eq!(written[82], t.p("frames_0082.obj"));
    assert!(!Path::new(&t.p("frames.obj")).exists());
    for f in [&written[0], &written[82]] {
        let text = std::fs::read_to_string(f).unwrap();
        assert_eq!(text.lines().filter(|l| l.starts_with("v ")).count(), 398);
        assert_eq!(text.lines().filter(|l| l.starts_with("f ")).count(), 792);
    }
    let text = ok(&["decode", &dym, "-o", &t.p("frames.obj")]);
    assert!(text.contains("frames_0000.obj ... "), "{text}");
    // MDD: big-endian frame and vertex counts.
    ok(&["decode", &dym, "-o", &t.p("c.MDD")]);
    let b = std::fs::read(t.p("c.MDD")).unwrap();
    let be = |o: usize| u32::from_be_bytes(b[o..o + 4].try_into().unwrap());
    assert_eq!((be(0), be(4)), (83, 398));
    ok(&["decode", &dym, "-o", &t.p("c.pc2")]);
    assert_eq!(pc2_shape(&t.p("c.pc2")), (398, 83));
    ok(&["decode", &dym, "-o", &format!("{}/", t.p("dir"))]);
    assert!(Path::new(&t.p("dir/frame_0000.obj")).exists());
    for bad in ["x.fbx", "x", "x.abc"] {
        let err = refused(&["decode", &dym, "-o", &t.p(bad)]);
        assert!(
            err.contains(".pc2") && err.contains(".mdd") && err.contains("NAME.obj"),
            "{err}"
        );
        assert_eq!(err.matches(&t.p(bad)).count(), 1, "{err}");
        assert!(!Path::new(&t.p(bad)).exists());
    }
}

/// export writes .glb or .gltf only.
#[test]
fn export_output_names() {
    let t = Tmp::new();
    let dym = t.p("c.dym");
    ok(&[
        "encode",
        &fixture("clip-24fps.glb"),
        "-o",
        &dym,
        "--clusters",
        "1",
    ]);
    let err = refused(&["export", &dym, "-o", &t.p("fox.fbx")]);
    assert!(
        err.contains("fox.fbx: export writes glTF 2.0 only"),
        "{err}"
    );
    assert!(err.contains(".glb") && err.contains(".gltf"), "{err}");
    assert!(!Path::new(&t.p("fox.fbx")).exists());
    let v = json(&["export", &dym, "-o", &t.p("c.GLB")]);
    assert_eq!(v["container"], "glb");
    let v = json(&["export", &dym, "-o", &t.p("c.gltf")]);
    assert_eq!(v["container"], "gltf");
}

/// -o of a single encode must be a file name; batch messages name the
/// path once (they said "a.glb: a.glb: ...").
#[test]
fn output_checks_and_batch_messages() {
    let t = Tmp::new();
    let input = fixture("clip-24fps.glb");
    std::fs::create_dir(t.p("out")).unwrap();
    let err = refused(&["encode", &input, "-o", &t.p("out")]);
    assert!(
        err.contains("out is a directory; give a file name, or use --batch"),
        "{err}"
    );
    let err = refused(&["encode", &input, "-o", &format!("{}/", t.p("new"))]);
    assert!(err.contains("names a directory; give a file name"), "{err}");
    assert!(!Path::new(&t.p("new")).exists());
    std::fs::write(t.p("file"), "x").unwrap();
    let err = refused(&["encode", "--batch", &input, "-o", &t.p("file")]);
    assert!(err.contains("is a file; with --batch"), "{err}");
    // A batch with a file without animation and a good one.
    let stat = fixture("static.glb");
    let out = dymesh(&["encode", "--batch", &stat, &input, "-o", &t.p("batch")]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    let line = err
        .lines()
        .find(|l| l.contains("no animation"))
        .unwrap_or_else(|| panic!("{err}"));
    assert_eq!(line.matches("static.glb").count(), 1, "{line}");
    assert!(err.contains("1 of 2 animations failed"), "{err}");
    assert!(Path::new(&t.p("batch/clip-24fps.dym")).exists());
    let v: Value = serde_json::from_slice(
        &dymesh(&[
            "encode",
            "--batch",
            &stat,
            &input,
            "-o",
            &t.p("batch"),
            "--json",
        ])
        .stdout,
    )
    .unwrap();
    let e = v["failures"][0]["error"].as_str().unwrap();
    assert_eq!(e.matches("static.glb").count(), 1, "{e}");
    // A batch error that does not name its file gets it once.
    let bad_obj = t.p("flat.obj");
    std::fs::write(&bad_obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let out = dymesh(&["encode", "--batch", &bad_obj, "-o", &t.p("b2"), "--kg", "0"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("flat.obj: invalid option"), "{err}");
}

/// `dymesh --help` and `encode --help` list every input format.
#[test]
fn help_lists_every_input_format() {
    let top = ok(&["--help"]);
    let encode = ok(&["encode", "--help"]);
    for (name, text) in [("dymesh --help", &top), ("encode --help", &encode)] {
        for needle in [
            "MESH.obj ANIM.pc2",
            "ANIM.mdd",
            "FRAMES/",
            "ANIM.glb",
            "ANIM.gltf",
            "skins",
            "morph-target weights",
            "node transforms",
            "--animation N",
            "--fps RATE",
        ] {
            assert!(text.contains(needle), "{name} lacks {needle:?}:\n{text}");
        }
    }
    assert!(
        encode.contains("CUBICSPLINE") && encode.contains("30 fps"),
        "{encode}"
    );
    let eval = ok(&["eval", "--help"]);
    assert!(
        eval.contains("--animation") && eval.contains("--fps"),
        "{eval}"
    );
}

/// `encode IN.glb -o OUT.glb`: the report names the clip, its frames and
/// what was dropped; --keep-skin keeps the skin; a non-glTF input, a list
/// of animations for a .dym output and --keep-skin without a glTF output
/// are refused.
#[test]
fn gltf_output_reports_clips_and_drops() {
    let t = Tmp::new();
    let input = fixture("clip-24fps.glb");
    let out = dymesh(&["encode", &input, "-o", &t.p("sway.glb"), "--clusters", "1"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text =
        String::from_utf8_lossy(&out.stderr).to_string() + &String::from_utf8_lossy(&out.stdout);
    for needle in [
        "1 clip in DYMESH_mesh_animation",
        "clip 0 \"Sway\": 83 frames at 24 fps (the key rate), 3.4167 s",
        "bound to mesh 0 primitive 0 (node 0)",
        "dropped channels: animation 0: 5 channels (skin joint)",
        "dropped animations (no channel left): 0 \"Sway\"",
        "attributes JOINTS_0 of mesh 0 primitive 0, WEIGHTS_0 of mesh 0 primitive 0",
    ] {
        assert!(text.contains(needle), "lacks {needle:?}: {text}");
    }
    let v = json(&[
        "encode",
        &input,
        "-o",
        &t.p("keep.gltf"),
        "--clusters",
        "1",
        "--keep-skin",
    ]);
    assert_eq!(v["keep_skin"], true);
    assert!(v["dropped"]["attributes"].as_array().unwrap().is_empty());
    assert!(Path::new(&t.p("keep.bin")).exists());
    let err = refused(&[
        "encode",
        &fixture("bowtie.obj"),
        &fixture("bowtie.pc2"),
        "-o",
        &t.p("b.glb"),
    ]);
    assert!(
        err.contains("a .glb/.gltf output is made from one .glb or .gltf input"),
        "{err}"
    );
    let err = refused(&[
        "encode",
        &input,
        "--animation",
        "0,0",
        "-o",
        &t.p("two.dym"),
    ]);
    assert!(
        err.contains("one animation is encoded into a .dym file"),
        "{err}"
    );
    let err = refused(&["encode", &input, "--keep-skin", "-o", &t.p("k.dym")]);
    assert!(
        err.contains("--keep-skin applies to a .glb or .gltf output"),
        "{err}"
    );
    let err = refused(&["encode", &input, "--fallback", "morph", "-o", &t.p("f.dym")]);
    assert!(
        err.contains("--fallback and --fallback-kg apply to a .glb or .gltf output"),
        "{err}"
    );
    let err = refused(&["encode", &input, "--fallback-kg", "1", "-o", &t.p("f.glb")]);
    assert!(
        err.contains("--fallback-kg applies with --fallback morph"),
        "{err}"
    );
    let err = refused(&["export", &input, "-o", &t.p("plain.glb")]);
    assert!(err.contains("does not use the extension"), "{err}");
    let err = refused(&[
        "export",
        &t.p("a.dym"),
        "--fallback-kg",
        "1",
        "-o",
        &t.p("a.glb"),
    ]);
    assert!(
        err.contains("--fallback-kg applies to a .glb/.gltf input"),
        "{err}"
    );
}
