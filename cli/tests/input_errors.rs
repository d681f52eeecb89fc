//! Every bad input of issue 5 through the real `dymesh` binary: exit status
//! 2, a message on stderr naming the file (and the line or frame where it
//! applies), and no output file nor temporary left behind. Other failures
//! (an output that cannot be written) exit with status 1. The cases that
//! `tests/cli.rs` already covers (missing mesh, bad OBJ coordinate, face
//! index past the end, truncated PC2, cache/mesh vertex count, junk PC2,
//! non-manifold mesh) are not repeated here.

use dymesh_encoder::io::{mdd, pc2};
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A closed tetrahedron: 4 vertices, 4 triangles.
const TETRA: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n";
const FRAMES: usize = 3;

struct Dir {
    _tmp: tempfile::TempDir,
    root: PathBuf,
}

impl Dir {
    fn new() -> Dir {
        let tmp = tempfile::tempdir().unwrap();
        let root = tmp.path().to_path_buf();
        fs::write(root.join("mesh.obj"), TETRA).unwrap();
        Dir { _tmp: tmp, root }
    }

    fn p(&self, name: &str) -> PathBuf {
        self.root.join(name)
    }

    fn write(&self, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
        let p = self.p(name);
        if let Some(parent) = p.parent() {
            fs::create_dir_all(parent).unwrap();
        }
        fs::write(&p, bytes).unwrap();
        p
    }

    /// The output directory, separate from the inputs so that leftovers
    /// are easy to see.
    fn out(&self) -> PathBuf {
        let d = self.p("out");
        fs::create_dir_all(&d).unwrap();
        d.join("never.dym")
    }
}

/// `FRAMES` frames of the tetrahedron moving along x, frame-major.
fn positions(vertices: usize) -> Vec<f32> {
    (0..FRAMES * vertices * 3)
        .map(|i| {
            let (f, v, a) = (i / (vertices * 3), i / 3 % vertices, i % 3);
            let base = [[0., 0., 0.], [1., 0., 0.], [0., 1., 0.], [0., 0., 1.]];
            base[v % 4][a] + if a == 0 { 0.1 * f as f32 } else { 0.0 }
        })
        .collect()
}

fn good_pc2() -> Vec<u8> {
    pc2::to_bytes(4, FRAMES, &positions(4)).unwrap()
}

fn good_mdd() -> Vec<u8> {
    mdd::to_bytes(4, FRAMES, &positions(4)).unwrap()
}

fn dymesh(args: &[&Path]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dymesh"))
        .args(args)
        .output()
        .expect("run dymesh")
}

/// Runs `dymesh encode INPUTS... -o OUT` and checks the refusal: exit
/// status 2, every one of `needles` in the message on stderr, and nothing
/// left in the output directory.
fn refused(d: &Dir, inputs: &[&Path], needles: &[&str]) -> String {
    let out = d.out();
    let mut args: Vec<&Path> = vec![Path::new("encode")];
    args.extend_from_slice(inputs);
    args.extend_from_slice(&[Path::new("-o"), &out]);
    let o = dymesh(&args);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "encode {inputs:?}: {err}");
    assert!(err.starts_with("dymesh: error: "), "{err}");
    for n in needles {
        assert!(
            err.contains(n),
            "stderr of encode {inputs:?} lacks {n:?}: {err}"
        );
    }
    assert!(!out.exists(), "{} was written", out.display());
    let left: Vec<_> = fs::read_dir(out.parent().unwrap()).unwrap().collect();
    assert!(left.is_empty(), "left behind: {left:?}");
    err
}

#[test]
fn the_fixture_itself_encodes() {
    let d = Dir::new();
    let pc2 = d.write("a.pc2", good_pc2());
    let mdd = d.write("a.mdd", good_mdd());
    for cache in [&pc2, &mdd] {
        let out = d.out();
        let o = dymesh(&[
            Path::new("encode"),
            &d.p("mesh.obj"),
            cache,
            Path::new("-o"),
            &out,
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(out.is_file());
        // Only the output: the temporary file was renamed, not left.
        assert_eq!(fs::read_dir(out.parent().unwrap()).unwrap().count(), 1);
        fs::remove_file(&out).unwrap();
    }
}

#[test]
fn missing_cache_or_directory() {
    let d = Dir::new();
    let mesh = d.p("mesh.obj");
    refused(
        &d,
        &[&mesh, &d.p("nope.pc2")],
        &["nope.pc2", "No such file"],
    );
    refused(
        &d,
        &[&mesh, &d.p("nope.mdd")],
        &["nope.mdd", "No such file"],
    );
    refused(
        &d,
        &[&d.p("no-frames-here")],
        &["no-frames-here", "no such file"],
    );
}

#[test]
fn unreadable_file() {
    let d = Dir::new();
    // A directory where the mesh file should be: it cannot be read as one.
    fs::create_dir(d.p("dir.obj")).unwrap();
    let pc2 = d.write("a.pc2", good_pc2());
    refused(&d, &[&d.p("dir.obj"), &pc2], &["dir.obj", "directory"]);
    // A file without read permission (not testable as root, who may read anything).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let locked = d.write("locked.pc2", good_pc2());
        fs::set_permissions(&locked, fs::Permissions::from_mode(0o000)).unwrap();
        if fs::read(&locked).is_err() {
            refused(
                &d,
                &[&d.p("mesh.obj"), &locked],
                &["locked.pc2", "ermission"],
            );
        }
        fs::set_permissions(&locked, fs::Permissions::from_mode(0o600)).unwrap();
    }
}

/// Finding: a binary file named `.obj` was read as an OBJ without faces
/// ("the mesh has no faces"); it is now refused as not an OBJ, naming the
/// line of the first NUL byte.
#[test]
fn binary_data_in_an_obj_is_not_an_obj() {
    let d = Dir::new();
    let pc2 = d.write("a.pc2", good_pc2());
    // A PNG signature and some bytes: the NUL bytes start on line 3.
    let png = d.write("picture.obj", b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR\0\0\0\x10");
    refused(&d, &[&png, &pc2], &["picture.obj:3", "not an OBJ file"]);
    // A PC2 cache given where the mesh should be.
    let cache = d.write("cache.obj", good_pc2());
    refused(&d, &[&cache, &pc2], &["cache.obj:1", "not an OBJ file"]);
}

#[test]
fn text_that_is_not_an_obj() {
    let d = Dir::new();
    let pc2 = d.write("a.pc2", good_pc2());
    // No `v` or `f` statements at all.
    let txt = d.write("notes.obj", "Dear diary,\nno geometry today.\n");
    refused(&d, &[&txt, &pc2], &["notes.obj", "no faces"]);
}

#[test]
fn not_a_pc2_or_mdd() {
    let d = Dir::new();
    let mesh = d.p("mesh.obj");
    // PC2 signature but a wrong version.
    let mut b = good_pc2();
    b[12..16].copy_from_slice(&7i32.to_le_bytes());
    let v7 = d.write("v7.pc2", b);
    refused(&d, &[&mesh, &v7], &["v7.pc2", "version 7"]);
    // An .mdd that is text: its "header" is nonsense for its length.
    let txt = d.write("notes.mdd", "this is not a point cache\n");
    refused(&d, &[&mesh, &txt], &["notes.mdd", "header"]);
    // An .mdd with negative counts.
    let mut b = good_mdd();
    b[4..8].copy_from_slice(&(-4i32).to_be_bytes());
    let neg = d.write("neg.mdd", b);
    refused(&d, &[&mesh, &neg], &["neg.mdd", "-4 points"]);
    // A file of an unknown cache type.
    let xyz = d.write("a.xyz", &good_pc2()[12..]);
    refused(&d, &[&mesh, &xyz], &["a.xyz", "unknown point cache format"]);
}

#[test]
fn non_finite_coordinates() {
    let d = Dir::new();
    let pc2 = d.write("a.pc2", good_pc2());
    for (i, bad) in ["nan", "inf", "-inf", "1e39"].iter().enumerate() {
        let name = format!("nonfinite{i}.obj");
        let obj = d.write(&name, TETRA.replace("v 0 1 0", &format!("v 0 {bad} 0")));
        refused(&d, &[&obj, &pc2], &[&format!("{name}:3"), "not a finite"]);
    }
    // In the caches: frame 2, vertex 1, axis y.
    let mut p = positions(4);
    p[(2 * 4 + 1) * 3 + 1] = f32::NAN;
    let nan_pc2 = d.write("nan.pc2", pc2::to_bytes(4, FRAMES, &p).unwrap());
    refused(
        &d,
        &[&d.p("mesh.obj"), &nan_pc2],
        &["nan.pc2", "frame 2, vertex 1", "not finite"],
    );
    p[(2 * 4 + 1) * 3 + 1] = f32::INFINITY;
    let inf_mdd = d.write("inf.mdd", mdd::to_bytes(4, FRAMES, &p).unwrap());
    refused(
        &d,
        &[&d.p("mesh.obj"), &inf_mdd],
        &["inf.mdd", "frame 2, vertex 1", "not finite"],
    );
}

#[test]
fn cache_vertex_count_differs_from_the_mesh_mdd() {
    let d = Dir::new();
    let mdd5 = d.write("five.mdd", mdd::to_bytes(5, FRAMES, &positions(5)).unwrap());
    refused(
        &d,
        &[&d.p("mesh.obj"), &mdd5],
        &["five.mdd", "5 vertices", "mesh.obj", "has 4"],
    );
}

#[test]
fn cache_header_disagrees_with_the_file_length() {
    let d = Dir::new();
    let mesh = d.p("mesh.obj");
    // PC2: one byte too many; a header claiming more frames than stored.
    let mut b = good_pc2();
    b.push(0);
    let long = d.write("long.pc2", b);
    refused(
        &d,
        &[&mesh, &long],
        &["long.pc2", "bytes but its header implies"],
    );
    let mut b = good_pc2();
    b[28..32].copy_from_slice(&i32::MAX.to_le_bytes());
    let huge = d.write("huge.pc2", b);
    refused(
        &d,
        &[&mesh, &huge],
        &["huge.pc2", "bytes but its header implies"],
    );
    // MDD: truncated, and a header claiming 2^31 - 1 points.
    let mut b = good_mdd();
    b.truncate(b.len() - 4);
    let short = d.write("short.mdd", b);
    refused(
        &d,
        &[&mesh, &short],
        &["short.mdd", "bytes but its header implies"],
    );
    let mut b = good_mdd();
    b[4..8].copy_from_slice(&i32::MAX.to_be_bytes());
    let huge = d.write("huge.mdd", b);
    refused(
        &d,
        &[&mesh, &huge],
        &["huge.mdd", "bytes but its header implies"],
    );
}

#[test]
fn zero_frames() {
    let d = Dir::new();
    let mesh = d.p("mesh.obj");
    let mut b = good_pc2();
    b[28..32].copy_from_slice(&0i32.to_le_bytes());
    b.truncate(pc2::HEADER_LEN);
    let p = d.write("empty.pc2", b);
    refused(&d, &[&mesh, &p], &["empty.pc2", "no frames"]);
    let m = d.write("empty.mdd", [0u8, 0, 0, 0, 0, 0, 0, 4]);
    refused(&d, &[&mesh, &m], &["empty.mdd", "no frames"]);
}

#[test]
fn zero_triangles() {
    let d = Dir::new();
    let pc2 = d.write("a.pc2", good_pc2());
    let obj = d.write("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n");
    refused(&d, &[&obj, &pc2], &["points.obj", "no faces"]);
    // Alone, as a one-frame animation, and as a frame sequence.
    refused(&d, &[&obj], &["points.obj", "no faces"]);
    d.write("seq/frame_0.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
    refused(&d, &[&d.p("seq")], &["frame_0.obj", "no faces"]);
}

#[test]
fn bad_face_indices() {
    let d = Dir::new();
    let pc2 = d.write("a.pc2", good_pc2());
    let cases: [(&str, &str, &str); 6] = [
        ("zero.obj", "f 1 2 0", "face index 0"),
        ("negative.obj", "f 1 2 -9", "face index -9 out of range"),
        ("past.obj", "f 1 2 5", "face index 5 out of range"),
        ("two.obj", "f 1 2", "face with 2 vertices"),
        ("one.obj", "f 4", "face with 1 vertices"),
        ("none.obj", "f", "face with 0 vertices"),
    ];
    for (name, face, message) in cases {
        // The bad face on line 6, after the four vertices and one good face.
        let text = format!("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\n{face}\nf 1 2 4\n");
        let obj = d.write(name, text);
        refused(&d, &[&obj, &pc2], &[&format!("{name}:6"), message]);
    }
}

#[test]
fn unparsable_numbers() {
    let d = Dir::new();
    let pc2 = d.write("a.pc2", good_pc2());
    let cases = [
        (
            "coord.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1,5\nf 1 2 3\n",
            4,
            "`1,5`",
        ),
        (
            "index.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3x\n",
            4,
            "`3x`",
        ),
        (
            "slash.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 /3\n",
            4,
            "no vertex index",
        ),
        (
            "short.obj",
            "v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n",
            2,
            "2 coordinates",
        ),
        (
            "hex.obj",
            "v 0 0 0\nv 0x1 0 0\nv 0 1 0\nf 1 2 3\n",
            2,
            "`0x1`",
        ),
    ];
    for (name, text, line, message) in cases {
        let obj = d.write(name, text);
        refused(&d, &[&obj, &pc2], &[&format!("{name}:{line}"), message]);
    }
}

#[test]
fn obj_frames_whose_connectivity_or_vertex_count_changes() {
    let d = Dir::new();
    let frame = |dx: f32| TETRA.replace("v 1 0 0", &format!("v {} 0 0", 1.0 + dx));
    // A vertex more in frame 2.
    for f in 0..3 {
        let mut text = frame(0.1 * f as f32);
        if f == 2 {
            text.push_str("v 5 5 5\n");
        }
        d.write(&format!("grow/f{f}.obj"), text);
    }
    refused(
        &d,
        &[&d.p("grow")],
        &["f2.obj", "frame 2", "5 vertices", "has 4"],
    );
    // A triangle turned around in frame 1.
    for f in 0..3 {
        let text = frame(0.1 * f as f32);
        let text = if f == 1 {
            text.replace("f 2 3 4", "f 2 4 3")
        } else {
            text
        };
        d.write(&format!("flip/f{f}.obj"), text);
    }
    refused(
        &d,
        &[&d.p("flip")],
        &[
            "f1.obj",
            "frame 1",
            "triangle 2",
            "connectivity must be identical",
        ],
    );
    // A triangle fewer in frame 2.
    for f in 0..3 {
        let text = frame(0.1 * f as f32);
        let text = if f == 2 {
            text.replace("f 1 4 3\n", "")
        } else {
            text
        };
        d.write(&format!("drop/f{f}.obj"), text);
    }
    refused(&d, &[&d.p("drop")], &["f2.obj", "frame 2", "3 triangles"]);
    // A bad number in frame 1 names that frame's file and line.
    for f in 0..3 {
        let text = frame(0.1 * f as f32);
        let text = if f == 1 {
            text.replace("v 0 0 1", "v 0 0 one")
        } else {
            text
        };
        d.write(&format!("typo/f{f}.obj"), text);
    }
    refused(&d, &[&d.p("typo")], &["f1.obj:4", "`one`"]);
}

#[test]
fn empty_frame_directory() {
    let d = Dir::new();
    fs::create_dir(d.p("empty")).unwrap();
    refused(&d, &[&d.p("empty")], &["empty", "no .obj frames"]);
    // Files, but no .obj among them.
    d.write("others/readme.txt", "frames go here");
    d.write("others/anim.pc2", good_pc2());
    refused(&d, &[&d.p("others")], &["others", "no .obj frames"]);
    // An unnumbered .obj frame and two files of one frame number.
    d.write("unnumbered/frame.obj", TETRA);
    refused(&d, &[&d.p("unnumbered")], &["frame.obj", "no number"]);
    d.write("twice/f1.obj", TETRA);
    d.write("twice/f01.obj", TETRA);
    refused(
        &d,
        &[&d.p("twice")],
        &["f1.obj", "f01.obj", "same frame number"],
    );
}

/// Degenerate and duplicate triangles are no bad input: they are encoded
/// and come back as they are (see the `obj` module documentation).
#[test]
fn degenerate_and_duplicate_triangles_are_encoded() {
    let d = Dir::new();
    let pc2 = d.write("a.pc2", good_pc2());
    let degenerate = d.write("degenerate.obj", TETRA.replace("f 2 3 4", "f 2 3 3"));
    // A polygon whose fan triangulation makes a degenerate triangle.
    let poly = d.write("poly.obj", TETRA.replace("f 2 3 4", "f 2 3 4 4"));
    let duplicate = d.write("duplicate.obj", format!("{TETRA}f 3 4 2\n"));
    for (mesh, extra) in [(&degenerate, 0), (&poly, 1), (&duplicate, 1)] {
        let out = d.out();
        let o = dymesh(&[Path::new("encode"), mesh, &pc2, Path::new("-o"), &out]);
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(o.status.success(), "{}: {err}", mesh.display());
        let file = dymesh_encoder::decode_all(&fs::read(&out).unwrap()).unwrap();
        let read = dymesh_encoder::io::obj::read(mesh).unwrap();
        assert_eq!(file.triangles.len(), read.triangles.len());
        assert_eq!(read.triangles.len(), 4 + extra);
        fs::remove_file(&out).unwrap();
    }
}

/// Failures that are not the input's fault exit with status 1.
#[test]
fn other_failures_exit_with_status_1() {
    let d = Dir::new();
    let pc2 = d.write("a.pc2", good_pc2());
    let out = d.p("missing-dir").join("a.dym");
    let o = dymesh(&[
        Path::new("encode"),
        &d.p("mesh.obj"),
        &pc2,
        Path::new("-o"),
        &out,
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("missing-dir") && err.contains("cannot write"),
        "{err}"
    );
    assert!(!d.p("missing-dir").exists());
    // The output path is an existing directory: refused before anything is
    // read or written (a usage error, status 2: issue 12 found "Not a
    // directory" from the rename), no temporary file left.
    let out = d.p("out");
    fs::create_dir_all(out.join("busy")).unwrap();
    fs::write(out.join("busy/keep"), "x").unwrap();
    let target = out.join("busy");
    let o = dymesh(&[
        Path::new("encode"),
        &d.p("mesh.obj"),
        &pc2,
        Path::new("-o"),
        &target,
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("busy is a directory; give a file name, or use --batch"),
        "{err}"
    );
    let names: Vec<_> = fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        names,
        vec![std::ffi::OsString::from("busy")],
        "temporary left behind"
    );
}

/// Finding: finite coordinates spanning more than f32 holds (-3e38 to 3e38)
/// gave an infinite grid step, which the encoder's own decoding check
/// refused: "internal error (please report)", exit status 1. Now refused
/// as bad input.
#[test]
fn coordinates_spanning_more_than_f32_are_refused() {
    let d = Dir::new();
    let obj = d.write(
        "huge.obj",
        TETRA
            .replace("v 0 0 0", "v -3e38 0 0")
            .replace("v 1 0 0", "v 3e38 0 0"),
    );
    refused(&d, &[&obj], &["huge.obj", "too large or too small a range"]);
}

/// Finding: coordinates spanning a subnormal range (1e-40) gave a grid step
/// of 0 and a panic ("attempt to multiply with overflow" in the
/// quantisation; exit status 101). Now refused as bad input.
#[test]
fn coordinates_spanning_a_subnormal_range_are_refused() {
    let d = Dir::new();
    let obj = d.write(
        "tiny.obj",
        TETRA
            .replace("v 1 0 0", "v 1e-40 0 0")
            .replace("v 0 1 0", "v 0 1e-40 0")
            .replace("v 0 0 1", "v 0 0 1e-40"),
    );
    refused(&d, &[&obj], &["tiny.obj", "too large or too small a range"]);
}

/// Errors the encoder finds in the animation (here: coordinates spanning
/// more than f32 holds) name the input files too. (A non-manifold mesh is
/// no error: any triangle mesh is encoded.)
#[test]
fn animation_errors_from_the_encoder_name_the_input_files() {
    let d = Dir::new();
    let fin = d.write("fin.obj", format!("{TETRA}v 1 1 1\nf 1 2 5\n"));
    let mut p = positions(5);
    p[0] = 3e38;
    p[3] = -3e38;
    let mdd = d.write("fin.mdd", mdd::to_bytes(5, FRAMES, &p).unwrap());
    refused(&d, &[&fin, &mdd], &["fin.obj + ", "fin.mdd: ", "range"]);
}
