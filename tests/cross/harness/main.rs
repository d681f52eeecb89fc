//! Cross-target conformance harness: decodes every vector in the directory
//! given on the command line with the Rust decoder and compares the SHA-256
//! of the file, its triangles and every frame with `manifest.txt`.
//!
//! Built by tests/cross/run.sh with plain `rustc` (no cargo, no crates):
//! natively for x86_64, and with Debian's rustc 1.63 for
//! armv7-unknown-linux-gnueabihf (run under qemu-arm). Keep it 1.63-clean.
//!
//! Every other vector goes through progressive decoding (`open_prefix` on
//! the bytes it needs to open, a frame refused before its segment arrives,
//! then `feed` with the whole file), as the C harness does through the C
//! ABI: the feeding API decodes bit for bit the same on every target.
//!
//! Usage: harness TARGET_NAME VECTOR_DIR. Prints `TARGET: N vectors
//! bit-exact`, or the first difference and exits 1.

mod sha256;

use dymesh_decoder::{Decoder, Error, Info};
use sha256::{hex, Sha256};
use std::process::exit;

fn fail(target: &str, what: String) -> ! {
    eprintln!("{}: MISMATCH {}", target, what);
    exit(1)
}

fn hash_i32(v: &[[i32; 3]]) -> String {
    let mut h = Sha256::new();
    for p in v {
        for x in p {
            h.update(&x.to_le_bytes());
        }
    }
    hex(&h.finish())
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 3 {
        eprintln!("usage: harness TARGET_NAME VECTOR_DIR");
        exit(2);
    }
    let (target, dir) = (args[1].as_str(), args[2].as_str());
    let manifest = std::fs::read_to_string(format!("{}/manifest.txt", dir))
        .unwrap_or_else(|e| fail(target, format!("cannot read {}/manifest.txt: {}", dir, e)));
    let mut count = 0u32;
    let mut name = String::new();
    let mut bytes: Vec<u8> = Vec::new();
    let mut work: Vec<i32> = Vec::new();
    let mut info: Option<Info> = None;
    for line in manifest.lines() {
        let f: Vec<&str> = line.split(' ').collect();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        match f[0] {
            "format" => {
                if f[1] != dymesh_decoder::FORMAT_VERSION.to_string() {
                    fail(target, format!("manifest is for format {}", f[1]));
                }
            }
            "vector" if f.len() == 8 => {
                name = f[1].to_string();
                bytes = std::fs::read(format!("{}/{}", dir, name))
                    .unwrap_or_else(|e| fail(target, format!("{}: cannot read: {}", name, e)));
                let mut h = Sha256::new();
                h.update(&bytes);
                if hex(&h.finish()) != f[2] {
                    fail(
                        target,
                        format!("{}: the file's bytes differ from the manifest", name),
                    );
                }
                let i = Info::parse(&bytes)
                    .unwrap_or_else(|e| fail(target, format!("{}: {}", name, e)));
                let counts = format!(
                    "{} {} {} {} {}",
                    i.vertex_count,
                    i.triangle_count,
                    i.frame_count,
                    i.cluster_count,
                    u8::from(i.keeps_order())
                );
                if counts != f[3..].join(" ") {
                    fail(
                        target,
                        format!("{}: counts {} != {}", name, counts, f[3..].join(" ")),
                    );
                }
                work = vec![0; i.work_words()];
                info = Some(i);
                count += 1;
            }
            kind => {
                let i = info.unwrap_or_else(|| fail(target, format!("bad line {}", line)));
                let head: Vec<u8>;
                let opened = if count % 2 == 0 {
                    head = bytes_to_open(&bytes).map(|n| bytes[..n].to_vec()).unwrap_or_default();
                    open_progressive(&head, &bytes, &mut work, &i)
                } else {
                    Decoder::new(&bytes, &mut work).map_err(|e| e.to_string())
                };
                let d = opened.unwrap_or_else(|e| fail(target, format!("{}: {}", name, e)));
                let (what, got, expected) = decode(kind, &f, d, &i)
                    .unwrap_or_else(|| fail(target, format!("{}: bad line {}", name, line)));
                if got != expected {
                    fail(
                        target,
                        format!("{} {}: expected {}, decoded {}", name, what, expected, got),
                    );
                }
            }
        }
    }
    if count == 0 {
        fail(target, "no vectors in the manifest".to_string());
    }
    println!("{}: {} vectors bit-exact", target, count);
}

/// The bytes a progressive decoder of `bytes` needs to open, as
/// `Info::bytes_to_open` tells them step by step.
fn bytes_to_open(bytes: &[u8]) -> Result<usize, String> {
    let mut need = 0;
    loop {
        let more = Info::bytes_to_open(&bytes[..need]).map_err(|e| e.to_string())?;
        if more <= need {
            return Ok(need);
        }
        if more > bytes.len() {
            return Err(format!("needs {} bytes to open, past the file", more));
        }
        need = more;
    }
}

/// A decoder of `bytes` through progressive decoding, opened on `head` (a
/// copy of the bytes it needs to open, so that feeding the whole file
/// moves the bytes): frame 0 is refused and `finish` fails before the
/// first segment has arrived; then it is fed the whole file.
fn open_progressive<'a>(
    head: &'a [u8],
    bytes: &'a [u8],
    work: &'a mut [i32],
    info: &Info,
) -> Result<Decoder<'a>, String> {
    let mut d = Decoder::open_prefix(head, work).map_err(|e| format!("open_prefix: {}", e))?;
    let early = d.arrival();
    if early.frames != 0 || early.is_complete() {
        return Err("frames arrived before the first segment".to_string());
    }
    let mut frame = vec![[0i32; 3]; info.vertex_count as usize];
    if !matches!(
        d.decode_frame(0, &mut frame),
        Err(Error::SegmentNotArrived { .. })
    ) {
        return Err("frame 0 decoded before its segment arrived".to_string());
    }
    if d.finish().is_ok() {
        return Err("a short stream finished".to_string());
    }
    let all = d.feed(bytes).map_err(|e| format!("feed: {}", e))?;
    if !all.is_complete() || all.frames != info.frame_count {
        return Err("the whole file is not complete".to_string());
    }
    d.finish().map_err(|e| format!("finish: {}", e))?;
    Ok(d)
}

/// Decodes what a manifest line names: (description, decoded hash, expected).
fn decode(kind: &str, f: &[&str], mut d: Decoder, info: &Info) -> Option<(String, String, String)> {
    let v = info.vertex_count as usize;
    let num = |k: usize| f.get(k).and_then(|s| s.parse::<u32>().ok());
    let result = match (kind, f.len()) {
        ("triangles", 2) => {
            let mut t = vec![[0u32; 3]; info.triangle_count as usize];
            let got = match d.triangles(&mut t) {
                Ok(()) => {
                    let mut h = Sha256::new();
                    for x in t.iter().flatten() {
                        h.update(&x.to_le_bytes());
                    }
                    hex(&h.finish())
                }
                Err(e) => format!("error {}", e),
            };
            ("triangles".to_string(), got, f[1].to_string())
        }
        ("frame", 3) => {
            let mut g = vec![[0i32; 3]; v];
            let frame = num(1)?;
            let got = match d.seek(frame).and_then(|_| d.decode_frame(frame, &mut g)) {
                Ok(()) => hash_i32(&g),
                Err(e) => format!("error {}", e),
            };
            (format!("frame {}", f[1]), got, f[2].to_string())
        }
        ("lod", 4) => {
            let mut g = vec![[0i32; 3]; v];
            let (components, frame) = (num(1)?, num(2)?);
            let got = match d
                .seek(frame)
                .and_then(|_| d.decode_frame_lod(frame, components, &mut g))
            {
                Ok(()) => hash_i32(&g),
                Err(e) => format!("error {}", e),
            };
            (format!("frame {} at {} components", f[2], f[1]), got, f[3].to_string())
        }
        ("mesh", 5) => (
            "mesh counts".to_string(),
            format!(
                "{} {} {} {}",
                info.connectivity.vertex_count,
                info.geometry_vertex_count(),
                info.side_triangle_count,
                info.group_count()
            ),
            f[1..].join(" "),
        ),
        ("time", _) => (
            "time base".to_string(),
            match info.time {
                Some(t) => format!(
                    "{} {} {:016x}",
                    t.rate_numerator,
                    t.rate_denominator,
                    t.start.to_bits()
                ),
                None => "none".to_string(),
            },
            f[1..].join(" "),
        ),
        ("group", 7) => {
            let g = num(1)?;
            let got = match d.group(g) {
                Some(group) => {
                    let (v, t) = (group.vertices(), group.triangles());
                    let name = if group.name().is_empty() {
                        "-".to_string()
                    } else {
                        hex(group.name().as_bytes())
                    };
                    format!("{} {} {} {} {}", v.start, v.end, t.start, t.end, name)
                }
                None => "no such group".to_string(),
            };
            (format!("group {}", g), got, f[2..].join(" "))
        }
        ("f32", 3) => {
            let mut p = vec![[0f32; 3]; v];
            let frame = num(1)?;
            let got = match d.seek(frame).and_then(|_| d.decode_frame_f32(frame, &mut p)) {
                Ok(()) => {
                    let mut h = Sha256::new();
                    for x in p.iter().flatten() {
                        h.update(&x.to_bits().to_le_bytes());
                    }
                    hex(&h.finish())
                }
                Err(e) => format!("error {}", e),
            };
            (format!("frame {} as float", f[1]), got, f[2].to_string())
        }
        _ => return None,
    };
    Some((result.0, result.1, result.2))
}
