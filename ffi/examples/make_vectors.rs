//! Makes the conformance vectors in `tests/vectors/`: small procedural
//! animations, encoded by the `dymesh encode` CLI, and `manifest.txt` with
//! the SHA-256 of every vector's decoded triangles and frames.
//!
//! Run through `bash tests/vectors/make-vectors.sh` (which builds the CLI),
//! or: `cargo run --release -p dymesh-ffi --example make_vectors -- DYMESH_BIN OUT_DIR`.
//! `--check` instead of writing only verifies the committed vectors against
//! the committed manifest with the Rust decoder.
//!
//! Vectors change only with the format version: regenerate them, and commit
//! them with FORMAT.md, when the bitstream changes.

use dymesh_decoder::{Decoder, Info};
use sha2::{Digest, Sha256};
use std::f64::consts::TAU;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A procedural animation: positions frame-major (`[f][v][axis]`).
struct Anim {
    vertices: usize,
    frames: usize,
    positions: Vec<f32>,
    triangles: Vec<[u32; 3]>,
}

/// The shapes the vectors are made of.
#[derive(Clone, Copy)]
enum Shape {
    /// An open tube (two boundary loops) that bends and breathes, and a
    /// rigid closed cube orbiting it: open and closed, two components.
    TubeCube { around: usize, along: usize },
    /// A closed torus (genus 1) that wobbles.
    Torus { major: usize, minor: usize },
    /// Several components: an open sheet waving and `cubes` tumbling cubes.
    Parts { cubes: usize, sheet: usize },
    /// The torus' wobble of `cycle` frames played over and over (a loop
    /// exported several times: format 7's series lag).
    TorusLoop {
        major: usize,
        minor: usize,
        cycle: usize,
    },
}

/// One vector: its file name, shape, frames and `dymesh encode` options.
struct Case {
    name: &'static str,
    shape: Shape,
    frames: usize,
    args: &'static [&'static str],
    /// Why the case is not made yet (kept listed so it is not forgotten).
    skip: Option<&'static str>,
}

/// A vector made from a fixture of `tests/fixtures/` (an OBJ and a PC2 of
/// that name), encoded with `args`.
struct FixtureCase {
    name: &'static str,
    fixture: &'static str,
    args: &'static [&'static str],
}

/// The fixtures' oddities, one vector each: non-manifold vertices and
/// edges, degenerate and duplicate triangles, flipped faces, unused
/// vertices, welded seams and an unindexed mesh.
const FIXTURE_CASES: &[FixtureCase] = &[
    FixtureCase {
        name: "bowtie.dym",
        fixture: "bowtie",
        args: &["--clusters", "2"],
    },
    FixtureCase {
        name: "nonmanifold-edge.dym",
        fixture: "nonmanifold-edge",
        args: &["--clusters", "1", "--fps", "24"],
    },
    FixtureCase {
        name: "degenerate-duplicate.dym",
        fixture: "degenerate-duplicate",
        args: &["--clusters", "1"],
    },
    FixtureCase {
        name: "flipped.dym",
        fixture: "flipped",
        args: &["--clusters", "1", "--kg", "0.5"],
    },
    FixtureCase {
        name: "unused-vertices.dym",
        fixture: "unused-vertices",
        args: &["--clusters", "2"],
    },
    FixtureCase {
        name: "weld-seams.dym",
        fixture: "weld-seams",
        args: &["--clusters", "2", "--fps", "29.97002997002997"],
    },
    FixtureCase {
        name: "weld-seams-reorder.dym",
        fixture: "weld-seams",
        args: &["--clusters", "1", "--reorder"],
    },
];

/// Every conformance vector, in manifest order.
const CASES: &[Case] = &[
    Case {
        name: "tube-cube-keep.dym",
        shape: Shape::TubeCube {
            around: 10,
            along: 8,
        },
        frames: 16,
        args: &["--clusters", "1"],
        skip: None,
    },
    Case {
        name: "tube-cube-reorder.dym",
        shape: Shape::TubeCube {
            around: 10,
            along: 8,
        },
        frames: 16,
        args: &["--clusters", "1", "--reorder"],
        skip: None,
    },
    Case {
        name: "torus-basis3.dym",
        shape: Shape::Torus {
            major: 12,
            minor: 8,
        },
        frames: 12,
        args: &["--clusters", "1", "--basis", "3", "--error", "1"],
        skip: None,
    },
    Case {
        name: "parts-coarse.dym",
        shape: Shape::Parts { cubes: 4, sheet: 6 },
        frames: 10,
        args: &["--clusters", "1", "--grid-bits", "8", "--kg", "5"],
        skip: None,
    },
    Case {
        name: "torus-fine-reorder.dym",
        shape: Shape::Torus {
            major: 10,
            minor: 6,
        },
        frames: 8,
        args: &[
            "--clusters",
            "1",
            "--grid-bits",
            "24",
            "--reorder",
            "--kg",
            "0.02",
        ],
        skip: None,
    },
    Case {
        name: "parts-one-frame.dym",
        shape: Shape::Parts { cubes: 2, sheet: 4 },
        frames: 1,
        args: &["--clusters", "1"],
        skip: None,
    },
    Case {
        name: "tube-cube-clusters4.dym",
        shape: Shape::TubeCube {
            around: 12,
            along: 10,
        },
        frames: 16,
        // Four requested; cluster repair joins one into its neighbours.
        args: &["--clusters", "4"],
        skip: None,
    },
    Case {
        name: "torus-clusters6-reorder.dym",
        shape: Shape::Torus {
            major: 16,
            minor: 8,
        },
        frames: 12,
        args: &["--clusters", "6", "--reorder", "--kg", "0.5"],
        skip: None,
    },
    Case {
        name: "parts-clusters5.dym",
        shape: Shape::Parts { cubes: 4, sheet: 8 },
        frames: 12,
        args: &["--clusters", "5", "--reorder"],
        skip: None,
    },
    // Named groups (OBJ `o` lines: the sheet and each cube) and a frame rate.
    Case {
        name: "parts-groups-24fps.dym",
        shape: Shape::Parts { cubes: 3, sheet: 6 },
        frames: 10,
        args: &["--clusters", "2", "--fps", "24"],
        skip: None,
    },
    // Temporal segments (format 5): three segments of 12 frames, each with
    // its own clustering and PCA, over one mesh and grid.
    Case {
        name: "tube-cube-segments3.dym",
        shape: Shape::TubeCube {
            around: 10,
            along: 8,
        },
        frames: 36,
        args: &[
            "--clusters",
            "2",
            "--segment-frames",
            "12",
            "--fps",
            "24",
            "--independent-segments",
        ],
        skip: None,
    },
    // The shared model (format 6): three segments of 12 frames with one
    // clustering and one set of coefficients, each its own bases and means.
    Case {
        name: "tube-cube-shared3.dym",
        shape: Shape::TubeCube {
            around: 10,
            along: 8,
        },
        frames: 36,
        args: &["--clusters", "2", "--segment-frames", "12"],
        skip: None,
    },
    // A loop played twice and a half (format 7): the basis and mean
    // series predict their repeats from the frames one cycle before.
    Case {
        name: "torus-loop.dym",
        shape: Shape::TorusLoop {
            major: 12,
            minor: 8,
            cycle: 8,
        },
        frames: 20,
        args: &["--clusters", "2", "--kg", "0.3"],
        skip: None,
    },
    Case {
        name: "parts-groups-reorder.dym",
        shape: Shape::Parts { cubes: 2, sheet: 5 },
        frames: 6,
        args: &["--clusters", "1", "--reorder"],
        skip: None,
    },
];

/// The groups a case's OBJ names (`o` lines), as (name, first vertex,
/// first triangle): the parts' sheet and cubes.
fn groups_of(case: &Case) -> Vec<(String, usize, usize)> {
    match case.shape {
        Shape::Parts { cubes, sheet } if case.name.contains("groups") => {
            let mut g = vec![("sheet \u{2014} waving".to_string(), 0, 0)];
            let tris = 2 * (sheet - 1) * (sheet - 1);
            for q in 0..cubes {
                g.push((
                    format!("cube {}", q + 1),
                    sheet * sheet + 8 * q,
                    tris + 12 * q,
                ));
            }
            g
        }
        _ => Vec::new(),
    }
}

fn tube_cube(around: usize, along: usize, frames: usize) -> Anim {
    let (m, n) = (around, along);
    let tube = m * n;
    let mut triangles = Vec::new();
    for j in 0..n - 1 {
        for i in 0..m {
            let a = (j * m + i) as u32;
            let b = (j * m + (i + 1) % m) as u32;
            triangles.push([a, b, b + m as u32]);
            triangles.push([a, b + m as u32, a + m as u32]);
        }
    }
    cube_triangles(tube as u32, &mut triangles);
    let mut positions = Vec::new();
    for f in 0..frames {
        let t = f as f64 / frames as f64 * TAU;
        for j in 0..n {
            let s = j as f64 / (n - 1) as f64;
            let x = (s - 0.5) * 4.0 + 0.8 * t.sin();
            let bend = 0.35 * (TAU * s * 0.75 - 2.0 * t).sin() * (0.3 + s);
            let radius = 0.3 * (1.0 + 0.15 * (3.0 * t + 4.0 * s).sin());
            for i in 0..m {
                let a = i as f64 / m as f64 * TAU + 0.5 * s * t.sin();
                positions.extend([x, bend + radius * a.cos(), radius * a.sin()]);
            }
        }
        let c = [1.5 * t.cos(), 0.9, 1.5 * t.sin()];
        cube_positions(c, 0.2, 3.0 * t, &mut positions);
    }
    finish(tube + 8, frames, positions, triangles)
}

fn torus(major: usize, minor: usize, frames: usize) -> Anim {
    let (m, n) = (major, minor);
    let mut triangles = Vec::new();
    for j in 0..m {
        for i in 0..n {
            let a = (j * n + i) as u32;
            let b = (j * n + (i + 1) % n) as u32;
            let c = (((j + 1) % m) * n + i) as u32;
            let d = (((j + 1) % m) * n + (i + 1) % n) as u32;
            triangles.push([a, c, d]);
            triangles.push([a, d, b]);
        }
    }
    let mut positions = Vec::new();
    for f in 0..frames {
        let t = f as f64 / frames as f64 * TAU;
        for j in 0..m {
            let u = j as f64 / m as f64 * TAU;
            let big = 1.0 + 0.1 * (2.0 * u + t).sin();
            for i in 0..n {
                let v = i as f64 / n as f64 * TAU;
                let r = 0.35 * (1.0 + 0.2 * (3.0 * u - t).cos());
                let w = big + r * v.cos();
                positions.extend([w * u.cos(), w * u.sin(), r * v.sin() + 0.2 * (u + t).sin()]);
            }
        }
    }
    finish(m * n, frames, positions, triangles)
}

fn parts(cubes: usize, sheet: usize, frames: usize) -> Anim {
    let k = sheet;
    let mut triangles = Vec::new();
    for j in 0..k - 1 {
        for i in 0..k - 1 {
            let a = (j * k + i) as u32;
            let b = a + 1;
            let c = a + k as u32;
            triangles.push([a, b, c + 1]);
            triangles.push([a, c + 1, c]);
        }
    }
    for q in 0..cubes {
        cube_triangles((k * k + 8 * q) as u32, &mut triangles);
    }
    let mut positions = Vec::new();
    for f in 0..frames {
        let t = f as f64 / frames.max(2) as f64 * TAU;
        for j in 0..k {
            for i in 0..k {
                let (x, y) = (i as f64 / (k - 1) as f64, j as f64 / (k - 1) as f64);
                positions.extend([2.0 * x - 1.0, 2.0 * y - 1.0, 0.2 * (3.0 * x + t).sin() * y]);
            }
        }
        for q in 0..cubes {
            let a = q as f64 / cubes as f64 * TAU;
            let c = [1.4 * (a + 0.5 * t).cos(), 1.4 * (a + 0.5 * t).sin(), 0.6];
            cube_positions(
                c,
                0.15 + 0.05 * q as f64,
                t * (1.0 + q as f64),
                &mut positions,
            );
        }
    }
    finish(k * k + 8 * cubes, frames, positions, triangles)
}

fn cube_triangles(base: u32, triangles: &mut Vec<[u32; 3]>) {
    for f in [
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ] {
        triangles.push([base + f[0], base + f[1], base + f[2]]);
    }
}

fn cube_positions(c: [f64; 3], half: f64, angle: f64, positions: &mut Vec<f64>) {
    let (sa, ca) = angle.sin_cos();
    for k in 0..8 {
        let l = |bit: usize| if k & bit != 0 { half } else { -half };
        let (lx, ly, lz) = (l(1), l(2), l(4));
        positions.extend([
            c[0] + ca * lx - sa * lz,
            c[1] + ly,
            c[2] + sa * lx + ca * lz,
        ]);
    }
}

fn finish(vertices: usize, frames: usize, positions: Vec<f64>, triangles: Vec<[u32; 3]>) -> Anim {
    assert_eq!(positions.len(), vertices * frames * 3);
    Anim {
        vertices,
        frames,
        positions: positions.into_iter().map(|x| x as f32).collect(),
        triangles,
    }
}

fn make(shape: Shape, frames: usize) -> Anim {
    match shape {
        Shape::TubeCube { around, along } => tube_cube(around, along, frames),
        Shape::Torus { major, minor } => torus(major, minor, frames),
        Shape::Parts { cubes, sheet } => parts(cubes, sheet, frames),
        Shape::TorusLoop {
            major,
            minor,
            cycle,
        } => {
            let once = torus(major, minor, cycle);
            let per_frame = 3 * once.vertices;
            let positions = (0..frames)
                .flat_map(|f| once.positions[f % cycle * per_frame..][..per_frame].to_vec())
                .collect();
            Anim {
                frames,
                positions,
                ..once
            }
        }
    }
}

/// Writes the first frame and the triangles as OBJ (with an `o` line
/// before each group's vertices, `groups` as (name, first vertex, first
/// triangle)), all frames as PC2.
fn write_inputs(a: &Anim, groups: &[(String, usize, usize)], dir: &Path) -> (PathBuf, PathBuf) {
    let mut obj = String::from("# dymesh conformance vector input\n");
    let mut ends: Vec<(usize, usize)> = groups.iter().skip(1).map(|g| (g.1, g.2)).collect();
    ends.push((a.vertices, a.triangles.len()));
    // (name, first (vertex, triangle), end (vertex, triangle)) per group.
    type Section = (String, (usize, usize), (usize, usize));
    let sections: Vec<Section> = if groups.is_empty() {
        vec![(String::new(), (0, 0), (a.vertices, a.triangles.len()))]
    } else {
        groups
            .iter()
            .zip(ends)
            .map(|(g, e)| (g.0.clone(), (g.1, g.2), e))
            .collect()
    };
    for (name, (v0, t0), (v1, t1)) in sections {
        if !groups.is_empty() {
            writeln!(obj, "o {}", name).unwrap();
        }
        for p in a.positions[v0 * 3..v1 * 3].chunks(3) {
            writeln!(obj, "v {} {} {}", p[0], p[1], p[2]).unwrap();
        }
        for t in &a.triangles[t0..t1] {
            writeln!(obj, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1).unwrap();
        }
    }
    let mut pc2 = b"POINTCACHE2\0".to_vec();
    pc2.extend(1i32.to_le_bytes());
    pc2.extend((a.vertices as i32).to_le_bytes());
    pc2.extend(0f32.to_le_bytes());
    pc2.extend(1f32.to_le_bytes());
    pc2.extend((a.frames as i32).to_le_bytes());
    for x in &a.positions {
        pc2.extend(x.to_le_bytes());
    }
    let (o, p) = (dir.join("mesh.obj"), dir.join("anim.pc2"));
    std::fs::write(&o, obj).unwrap();
    std::fs::write(&p, pc2).unwrap();
    (o, p)
}

/// A vector to encode: its name and options.
struct Job<'a> {
    name: &'a str,
    args: &'a [&'a str],
}

fn hex(d: impl AsRef<[u8]>) -> String {
    d.as_ref().iter().map(|b| format!("{:02x}", b)).collect()
}

/// The manifest entry of one vector: its header line and hash lines.
fn describe(name: &str, bytes: &[u8]) -> String {
    let info = Info::parse(bytes).unwrap_or_else(|e| panic!("{}: {}", name, e));
    let mut work = vec![0i32; info.work_words()];
    let mut d = Decoder::new(bytes, &mut work).unwrap_or_else(|e| panic!("{}: {}", name, e));
    let mut s = format!(
        "vector {} {} {} {} {} {} {}\n",
        name,
        hex(Sha256::digest(bytes)),
        info.vertex_count,
        info.triangle_count,
        info.frame_count,
        info.cluster_count,
        u8::from(info.keeps_order())
    );
    writeln!(
        s,
        "mesh {} {} {} {}",
        info.connectivity.vertex_count,
        info.geometry_vertex_count(),
        info.side_triangle_count,
        info.group_count()
    )
    .unwrap();
    match info.time {
        Some(t) => writeln!(
            s,
            "time {} {} {:016x}",
            t.rate_numerator,
            t.rate_denominator,
            t.start.to_bits()
        )
        .unwrap(),
        None => writeln!(s, "time none").unwrap(),
    }
    for g in 0..info.group_count() {
        let group = d.group(g).unwrap();
        let (v, t) = (group.vertices(), group.triangles());
        let name = if group.name().is_empty() {
            "-".to_string()
        } else {
            hex(group.name())
        };
        writeln!(
            s,
            "group {} {} {} {} {} {}",
            g, v.start, v.end, t.start, t.end, name
        )
        .unwrap();
    }
    let mut tri = vec![[0u32; 3]; info.triangle_count as usize];
    d.triangles(&mut tri).unwrap();
    let mut h = Sha256::new();
    for t in &tri {
        for x in t {
            h.update(x.to_le_bytes());
        }
    }
    writeln!(s, "triangles {}", hex(h.finalize())).unwrap();
    let mut grid = vec![[0i32; 3]; info.vertex_count as usize];
    let hash_grid = |g: &[[i32; 3]]| {
        let mut h = Sha256::new();
        for p in g {
            for x in p {
                h.update(x.to_le_bytes());
            }
        }
        hex(h.finalize())
    };
    for f in 0..info.frame_count {
        // A file of several temporal segments loads each one in turn.
        d.seek(f).unwrap();
        d.decode_frame(f, &mut grid).unwrap();
        writeln!(s, "frame {} {}", f, hash_grid(&grid)).unwrap();
    }
    // A coarser level of detail (one component) of the last frame.
    let last = info.frame_count - 1;
    d.decode_frame_lod(last, 1, &mut grid).unwrap();
    writeln!(s, "lod 1 {} {}", last, hash_grid(&grid)).unwrap();
    // The float positions of the last frame (IEEE single, little-endian).
    let mut pos = vec![[0f32; 3]; info.vertex_count as usize];
    d.decode_frame_f32(last, &mut pos).unwrap();
    let mut h = Sha256::new();
    for p in &pos {
        for x in p {
            h.update(x.to_bits().to_le_bytes());
        }
    }
    writeln!(s, "f32 {} {}", last, hex(h.finalize())).unwrap();
    s
}

const MANIFEST_HEAD: &str = "\
# dymesh conformance vectors: the SHA-256 of each vector's decoded output.
# Made by: bash tests/vectors/make-vectors.sh (changes only with the format version).
# vector NAME FILE_SHA256 VERTICES TRIANGLES FRAMES CLUSTERS KEEPS_ORDER
# mesh CODED_VERTICES GEOMETRY_VERTICES SIDE_TRIANGLES GROUPS   header counts
# time NUM DEN START   frame rate NUM/DEN fps, frame 0 at START (f64 bits, 16 hex digits); or: time none
# group G FIRST_VERTEX END_VERTEX FIRST_TRIANGLE END_TRIANGLE NAME   NAME as hex UTF-8 bytes, - if empty
# triangles SHA256   of the triangles as little-endian u32 triples, in output order (grouped, each rotated to its smallest index)
# frame F SHA256     of frame F's int32 grid positions, little-endian x,y,z per vertex
# lod C F SHA256     the same for frame F decoded with C components per cluster
# f32 F SHA256       of frame F's float positions, little-endian IEEE single x,y,z
";

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() == 2 && args[0] == "--check" {
        return check(Path::new(&args[1]));
    }
    if args.len() != 2 {
        eprintln!("usage: make_vectors DYMESH_BIN OUT_DIR | make_vectors --check DIR");
        std::process::exit(2);
    }
    let (bin, out) = (PathBuf::from(&args[0]), PathBuf::from(&args[1]));
    std::fs::create_dir_all(&out).unwrap();
    let tmp = std::env::temp_dir().join(format!("dymesh-vectors-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    let mut manifest = format!(
        "{}format {}\n",
        MANIFEST_HEAD,
        dymesh_decoder::FORMAT_VERSION
    );
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures");
    let mut jobs: Vec<(&str, &[&str], PathBuf, PathBuf)> = Vec::new();
    for case in CASES {
        if let Some(why) = case.skip {
            println!("SKIP {}: {}", case.name, why);
            continue;
        }
        let anim = make(case.shape, case.frames);
        let dir = tmp.join(case.name);
        std::fs::create_dir_all(&dir).unwrap();
        let (obj, pc2) = write_inputs(&anim, &groups_of(case), &dir);
        jobs.push((case.name, case.args, obj, pc2));
    }
    for case in FIXTURE_CASES {
        jobs.push((
            case.name,
            case.args,
            fixtures.join(format!("{}.obj", case.fixture)),
            fixtures.join(format!("{}.pc2", case.fixture)),
        ));
    }
    for (name, args, obj, pc2) in jobs {
        let case = Job { name, args };
        let target = out.join(case.name);
        let status = Command::new(&bin)
            .arg("encode")
            .args(case.args)
            .arg("-o")
            .arg(&target)
            .arg(&obj)
            .arg(&pc2)
            .output()
            .expect("run dymesh");
        if !status.status.success() {
            panic!(
                "dymesh encode {:?} failed for {}: {}",
                case.args,
                case.name,
                String::from_utf8_lossy(&status.stderr)
            );
        }
        let bytes = std::fs::read(&target).unwrap();
        manifest.push_str(&describe(case.name, &bytes));
        let info = Info::parse(&bytes).unwrap();
        println!(
            "{}: {} bytes, {} vertices, {} frames, options {:?}",
            case.name,
            bytes.len(),
            info.vertex_count,
            info.frame_count,
            case.args
        );
    }
    if std::env::var_os("KEEP_INPUTS").is_none() {
        std::fs::remove_dir_all(&tmp).ok();
    }
    std::fs::write(out.join("manifest.txt"), manifest).unwrap();
}

/// Recomputes every committed vector's entry and compares with the manifest.
fn check(dir: &Path) {
    let manifest = std::fs::read_to_string(dir.join("manifest.txt")).unwrap();
    let mut expected = String::new();
    let mut count = 0;
    for line in manifest.lines() {
        if let Some(rest) = line.strip_prefix("vector ") {
            let name = rest.split(' ').next().unwrap();
            let bytes = std::fs::read(dir.join(name)).unwrap();
            expected.push_str(&describe(name, &bytes));
            count += 1;
        }
    }
    let body: String = manifest
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("format "))
        .map(|l| format!("{}\n", l))
        .collect();
    if body != expected {
        for (a, b) in body.lines().zip(expected.lines()) {
            if a != b {
                eprintln!("first difference:\n  manifest: {}\n  decoded:  {}", a, b);
                break;
            }
        }
        std::process::exit(1);
    }
    println!("{} vectors match the manifest", count);
}
