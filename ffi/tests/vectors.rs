//! The conformance vectors decoded through the C ABI (as a C caller would),
//! hashed with the `sha2` crate and compared with tests/vectors/manifest.txt.
//! tests/cross/run.sh repeats this on every target with its own SHA-256.

use dymesh_ffi::*;
use sha2::{Digest, Sha256};
use std::ptr::null_mut;

fn hash32<T: Copy>(values: &[T], bits: impl Fn(T) -> u32) -> String {
    let mut h = Sha256::new();
    for v in values {
        h.update(bits(*v).to_le_bytes());
    }
    h.finalize().iter().map(|b| format!("{:02x}", b)).collect()
}

#[test]
fn every_vector_matches_the_manifest_through_the_c_abi() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/vectors");
    let manifest = std::fs::read_to_string(format!("{}/manifest.txt", dir)).unwrap();
    let mut count = 0;
    // The current vector: its bytes, working memory, handle storage, handle.
    let mut file: Vec<u8> = Vec::new();
    let mut work: Vec<i32> = Vec::new();
    let mut mem = vec![0u64; dymesh_decoder_size().div_ceil(8)];
    let mut d: *mut DymeshDecoder = null_mut();
    let mut info = DymeshInfo::default();
    let mut name = String::new();
    for line in manifest.lines().filter(|l| !l.starts_with('#')) {
        let f: Vec<&str> = line.split(' ').collect();
        let num = |k: usize| f[k].parse::<u32>().unwrap();
        let v = 3 * info.vertex_count as usize;
        let (got, expected) = match f[0] {
            "format" => {
                assert_eq!(num(1), dymesh_format_version());
                continue;
            }
            "vector" => {
                name = f[1].to_string();
                file = std::fs::read(format!("{}/{}", dir, name)).unwrap();
                let h: String = Sha256::digest(&file)
                    .iter()
                    .map(|b| format!("{:02x}", b))
                    .collect();
                assert_eq!(h, f[2], "{}: file bytes", name);
                unsafe {
                    assert_eq!(
                        dymesh_info_read(file.as_ptr(), file.len(), &mut info),
                        DymeshResult::DymeshOk
                    );
                }
                let counts = [
                    info.vertex_count,
                    info.triangle_count,
                    info.frame_count,
                    info.cluster_count,
                    info.keeps_order,
                ];
                for (k, c) in counts.iter().enumerate() {
                    assert_eq!(*c, num(3 + k), "{}: counts", name);
                }
                work = vec![0; info.work_words as usize];
                let r = unsafe {
                    dymesh_decoder_init(
                        mem.as_mut_ptr().cast(),
                        mem.len() * 8,
                        file.as_ptr(),
                        file.len(),
                        work.as_mut_ptr(),
                        work.len(),
                        &mut d,
                    )
                };
                assert_eq!(r, DymeshResult::DymeshOk, "{}", name);
                count += 1;
                continue;
            }
            "mesh" => {
                let got = format!(
                    "{} {} {} {}",
                    info.coded_vertex_count,
                    info.geometry_vertex_count,
                    info.side_triangle_count,
                    info.group_count
                );
                assert_eq!(got, f[1..].join(" "), "{}: mesh counts", name);
                continue;
            }
            "time" => {
                let got = if info.has_time == 1 {
                    format!(
                        "{} {} {:016x}",
                        info.frame_rate_numerator,
                        info.frame_rate_denominator,
                        info.start_time.to_bits()
                    )
                } else {
                    "none".to_string()
                };
                assert_eq!(got, f[1..].join(" "), "{}: time base", name);
                continue;
            }
            "group" => {
                let mut g = std::mem::MaybeUninit::<DymeshGroup>::uninit();
                let r = unsafe { dymesh_decoder_group(d, num(1), g.as_mut_ptr()) };
                assert_eq!(r, DymeshResult::DymeshOk, "{}", name);
                let g = unsafe { g.assume_init() };
                let bytes = unsafe { std::slice::from_raw_parts(g.name as *const u8, g.name_len) };
                let hex: String = bytes.iter().map(|b| format!("{:02x}", b)).collect();
                let got = format!(
                    "{} {} {} {} {}",
                    g.first_vertex,
                    g.first_vertex + g.vertex_count,
                    g.first_triangle,
                    g.first_triangle + g.triangle_count,
                    if hex.is_empty() { "-".to_string() } else { hex }
                );
                assert_eq!(got, f[2..].join(" "), "{}: group {}", name, f[1]);
                continue;
            }
            "triangles" => {
                let mut t = vec![0u32; 3 * info.triangle_count as usize];
                let r = unsafe { dymesh_decoder_triangles(d, t.as_mut_ptr(), t.len()) };
                assert_eq!(r, DymeshResult::DymeshOk, "{}", name);
                (hash32(&t, |x| x), f[1])
            }
            "frame" => {
                let mut g = vec![0i32; v];
                // A file of several segments: load the frame's (format 5).
                assert_eq!(
                    unsafe { dymesh_decoder_seek(d, num(1)) },
                    DymeshResult::DymeshOk
                );
                let r = unsafe { dymesh_decoder_frame(d, num(1), g.as_mut_ptr(), v) };
                assert_eq!(r, DymeshResult::DymeshOk, "{}", name);
                (hash32(&g, |x| x as u32), f[2])
            }
            "lod" => {
                let mut g = vec![0i32; v];
                assert_eq!(
                    unsafe { dymesh_decoder_seek(d, num(2)) },
                    DymeshResult::DymeshOk
                );
                let r = unsafe { dymesh_decoder_frame_lod(d, num(2), num(1), g.as_mut_ptr(), v) };
                assert_eq!(r, DymeshResult::DymeshOk, "{}", name);
                (hash32(&g, |x| x as u32), f[3])
            }
            "f32" => {
                let mut p = vec![0f32; v];
                assert_eq!(
                    unsafe { dymesh_decoder_seek(d, num(1)) },
                    DymeshResult::DymeshOk
                );
                let r = unsafe { dymesh_decoder_frame_f32(d, num(1), p.as_mut_ptr(), v) };
                assert_eq!(r, DymeshResult::DymeshOk, "{}", name);
                (hash32(&p, f32::to_bits), f[2])
            }
            _ => panic!("bad manifest line {}", line),
        };
        assert_eq!(
            got,
            expected,
            "{}: {}",
            name,
            line.rsplit_once(' ').unwrap().0
        );
    }
    // Keep the buffers the handle points into alive until here.
    drop((file, work));
    assert!(count >= 5, "only {} vectors", count);
}
