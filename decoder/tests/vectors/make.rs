//! Makes the decoder's hand-made vectors (`decoder/tests/vectors/`): files
//! built syntax element by syntax element from FORMAT.md, reaching decoder
//! paths that the encoder never takes, with what a decoder must make of
//! them computed here from the values put in. Also the connectivity
//! streams and files of the decoder's hostile-input tests
//! (`decoder/tests/vectors/hostile/`).
//!
//!     cargo run -p dymesh --example make-decoder-vectors            # rewrite
//!     cargo run -p dymesh --example make-decoder-vectors -- --check # compare
//!
//! (`bash tests/vectors/make-vectors.sh` runs it too.) Writes, beside this
//! file: every `*.dym`; `manifest.txt`, the SHA-256 of each vector's decoded
//! output in the format of `tests/vectors/manifest.txt` (which the
//! cross-target harnesses of `tests/cross/run.sh` read); `expected.txt`, the
//! same outputs as literal values with the FORMAT.md paths each vector
//! reaches (which `decoder/tests/hand_made_vectors.rs` reads); and
//! `hostile/`. The test `tests/decoder_vectors.rs` fails when the committed
//! files are not what this makes.
//!
//! The vectors are listed in `cases.rs`; `spec.rs` codes them and computes
//! the expected outputs without calling the decoder.

#[path = "cases.rs"]
mod cases;
#[path = "../../../tests/cross/harness/sha256.rs"]
#[allow(clippy::all)]
mod sha256;
#[path = "spec.rs"]
mod spec;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Where the files go: this file's directory.
pub fn directory() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("decoder/tests/vectors")
}

const MANIFEST_HEAD: &str = "\
# dymesh hand-made decoder vectors: the SHA-256 of each vector's decoded output,
# computed by decoder/tests/vectors/make.rs from the values it coded (not by a decoder).
# Made by: cargo run -p dymesh --example make-decoder-vectors (changes with the format).
# vector NAME FILE_SHA256 VERTICES TRIANGLES FRAMES CLUSTERS KEEPS_ORDER
# triangles SHA256   of the triangles as little-endian u32 triples, decoded order
# frame F SHA256     of frame F's int32 grid positions, little-endian x,y,z per vertex
# lod C F SHA256     the same for frame F decoded with C components per cluster
# f32 F SHA256       of frame F's float positions, little-endian IEEE single x,y,z
";

const EXPECTED_HEAD: &str = "\
# dymesh hand-made decoder vectors: what a decoder must output, as literal values,
# computed by decoder/tests/vectors/make.rs from the values it coded (not by a decoder).
# Made by: cargo run -p dymesh --example make-decoder-vectors (changes with the format).
# vector NAME / about TEXT / paths FORMAT.md paths the vector reaches
# counts V T F K KEEPS_ORDER
# triangles a b c a b c ...         output indices, decoded order
# frame F x y z x y z ...           int32 grid positions in output order
# lod C F x y z ...                 frame F with C components per cluster
# f32 F x y z ...                   float positions (shortest exact decimals)
# cluster C N S VERTICES            Decoder::cluster(C): basis size, shift, vertices
# mean C m m m ...                  its 3F mean values, row 3f + axis
# basis C K b b b ...               its component K's 3F basis values
# vertex O C c c ...                output vertex O: its cluster and coefficients
";

fn hash(values: impl Iterator<Item = u32>) -> String {
    let mut h = sha256::Sha256::new();
    for v in values {
        h.update(&v.to_le_bytes());
    }
    sha256::hex(&h.finish())
}

fn grid_words(g: &[[i32; 3]]) -> impl Iterator<Item = u32> + '_ {
    g.iter().flatten().map(|&x| x as u32)
}

fn float_words(p: &[[f32; 3]]) -> impl Iterator<Item = u32> + '_ {
    p.iter().flatten().map(|x| x.to_bits())
}

fn join<T: ToString>(values: impl Iterator<Item = T>) -> String {
    values.map(|v| format!(" {}", v.to_string())).collect()
}

/// Every file this makes, as (path relative to [`directory`], bytes).
pub fn outputs() -> Vec<(String, Vec<u8>)> {
    let version = dymesh_decoder::FORMAT_VERSION;
    let mut files = Vec::new();
    let mut manifest = format!("{MANIFEST_HEAD}format {version}\n");
    let mut expected = format!("{EXPECTED_HEAD}format {version}\n");
    for vector in cases::vectors() {
        let m = vector.make();
        let [v, t, f, k, keeps] = m.counts;
        let mut h = sha256::Sha256::new();
        h.update(&m.bytes);
        let file_hash = sha256::hex(&h.finish());
        writeln!(
            manifest,
            "vector {} {file_hash} {v} {t} {f} {k} {keeps}",
            m.name
        )
        .unwrap();
        writeln!(
            manifest,
            "triangles {}",
            hash(m.triangles.iter().flatten().copied())
        )
        .unwrap();
        writeln!(expected, "vector {}", m.name).unwrap();
        writeln!(expected, "about {}", m.about).unwrap();
        writeln!(expected, "paths{}", join(m.paths.iter())).unwrap();
        writeln!(expected, "counts {v} {t} {f} {k} {keeps}").unwrap();
        writeln!(expected, "triangles{}", join(m.triangles.iter().flatten())).unwrap();
        for (fr, g) in m.frames.iter().enumerate() {
            writeln!(manifest, "frame {fr} {}", hash(grid_words(g))).unwrap();
            writeln!(expected, "frame {fr}{}", join(g.iter().flatten())).unwrap();
        }
        for (n, fr, g) in &m.lods {
            writeln!(manifest, "lod {n} {fr} {}", hash(grid_words(g))).unwrap();
            writeln!(expected, "lod {n} {fr}{}", join(g.iter().flatten())).unwrap();
        }
        for (fr, p) in m.positions.iter().enumerate() {
            writeln!(manifest, "f32 {fr} {}", hash(float_words(p))).unwrap();
            writeln!(expected, "f32 {fr}{}", join(p.iter().flatten())).unwrap();
        }
        for (c, cl) in m.clusters.iter().enumerate() {
            let (n, s, count) = (cl.basis_size, cl.shift, cl.vertex_count);
            writeln!(expected, "cluster {c} {n} {s} {count}").unwrap();
            writeln!(expected, "mean {c}{}", join(cl.mean.iter())).unwrap();
            for (kk, b) in cl.basis.iter().enumerate() {
                writeln!(expected, "basis {c} {kk}{}", join(b.iter())).unwrap();
            }
        }
        for (o, (c, coef)) in m.vertices.iter().enumerate() {
            writeln!(expected, "vertex {o} {c}{}", join(coef.iter())).unwrap();
        }
        files.push((m.name.to_string(), m.bytes));
    }
    files.push(("manifest.txt".to_string(), manifest.into_bytes()));
    files.push(("expected.txt".to_string(), expected.into_bytes()));

    let mut streams = String::from(
        "# Connectivity (CONN) streams of decoder/tests/hostile_connectivity.rs, made by make.rs:\n\
         # stream FILE V T VV VT BE SD [fails-after TRIANGLES]\n",
    );
    for s in cases::streams() {
        let c = s.counts;
        write!(
            streams,
            "stream {} {} {} {} {} {} {}",
            s.name,
            c.vertex_count,
            c.triangle_count,
            c.virtual_vertex_count,
            c.virtual_triangle_count,
            c.border_elements,
            c.stack_depth
        )
        .unwrap();
        if let Some(n) = s.fails_after {
            write!(streams, " fails-after {n}").unwrap();
        }
        streams.push('\n');
        files.push((format!("hostile/{}", s.name), s.bytes));
    }
    files.push(("hostile/streams.txt".to_string(), streams.into_bytes()));
    let mut hostile = String::from(
        "# Hostile files of decoder/tests/hostile_files.rs, made by make.rs:\n\
         # file FILE ERROR (as the error displays) / about TEXT\n",
    );
    for h in cases::hostile_files() {
        writeln!(hostile, "file {} {}", h.name, h.error).unwrap();
        writeln!(hostile, "about {}", h.about).unwrap();
        files.push((format!("hostile/{}", h.name), h.bytes));
    }
    files.push(("hostile/files.txt".to_string(), hostile.into_bytes()));
    files
}

/// The made files that differ from the committed ones, and committed
/// vector files this does not make (`*.dym`, `*.conn`).
pub fn stale() -> Vec<String> {
    let dir = directory();
    let outputs = outputs();
    let mut out: Vec<String> = outputs
        .iter()
        .filter(|(name, bytes)| std::fs::read(dir.join(name)).ok().as_ref() != Some(bytes))
        .map(|(name, _)| name.clone())
        .collect();
    for sub in ["", "hostile/"] {
        for entry in std::fs::read_dir(dir.join(sub)).expect("the vector directory") {
            let name = format!("{sub}{}", entry.unwrap().file_name().to_string_lossy());
            let ours = name.ends_with(".dym") || name.ends_with(".conn");
            if ours && !outputs.iter().any(|(n, _)| *n == name) {
                out.push(format!("{name} (not made any more)"));
            }
        }
    }
    out
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let dir = directory();
    match args.as_slice() {
        [] => {
            std::fs::create_dir_all(dir.join("hostile")).unwrap();
            for name in stale() {
                if let Some(old) = name.strip_suffix(" (not made any more)") {
                    std::fs::remove_file(dir.join(old)).unwrap();
                }
            }
            for (name, bytes) in outputs() {
                std::fs::write(dir.join(&name), &bytes).unwrap();
                println!("{name}: {} bytes", bytes.len());
            }
        }
        [check] if check == "--check" => {
            let stale = stale();
            if !stale.is_empty() {
                eprintln!("not what make.rs makes (rerun it): {}", stale.join(", "));
                std::process::exit(1);
            }
            println!("the committed decoder vectors are what make.rs makes");
        }
        _ => {
            eprintln!("usage: make-decoder-vectors [--check]");
            std::process::exit(2);
        }
    }
}
