//! The hand-made vectors of `vectors/`: files that `vectors/make.rs` built
//! syntax element by syntax element to reach decoder paths the encoder
//! never takes. Each is decoded and compared, value for value, with
//! `vectors/expected.txt`, which the generator computed from the values it
//! coded with FORMAT.md's arithmetic; `vectors/manifest.txt` holds the same
//! outputs as SHA-256 for the cross-target harnesses (`tests/cross/run.sh`).
//!
//! Rerun the generator after a format change:
//! `cargo run -p dymesh --example make-decoder-vectors`.

mod common;
#[path = "../../tests/cross/harness/sha256.rs"]
#[allow(clippy::all, dead_code)]
mod sha256;

use common::{checked, read, reseal};
use dymesh_decoder::codec::format::tag;
use dymesh_decoder::{Decoder, Error, Info};
use std::collections::BTreeSet;

const EXPECTED: &str = include_str!("vectors/expected.txt");
const MANIFEST: &str = include_str!("vectors/manifest.txt");

/// One vector's entry of `expected.txt`.
#[derive(Default, Debug)]
struct Expected {
    name: String,
    paths: Vec<String>,
    counts: Vec<u32>,
    triangles: Vec<u32>,
    frames: Vec<(u32, Vec<i32>)>,
    lods: Vec<(u32, u32, Vec<i32>)>,
    positions: Vec<(u32, Vec<f32>)>,
    /// `(cluster, basis size, shift, vertices)`.
    clusters: Vec<[u32; 4]>,
    means: Vec<(u32, Vec<i32>)>,
    bases: Vec<(u32, u32, Vec<i32>)>,
    /// `(output index, cluster, coefficients)`.
    vertices: Vec<(u32, u32, Vec<i32>)>,
}

fn numbers<T: std::str::FromStr>(words: &[&str]) -> Vec<T>
where
    T::Err: std::fmt::Debug,
{
    words.iter().map(|w| w.parse().unwrap()).collect()
}

fn expected() -> Vec<Expected> {
    let mut out: Vec<Expected> = Vec::new();
    for line in EXPECTED.lines() {
        let w: Vec<&str> = line.split(' ').collect();
        if line.starts_with('#') || w[0] == "format" {
            continue;
        }
        if w[0] == "vector" {
            out.push(Expected {
                name: w[1].to_string(),
                ..Expected::default()
            });
            continue;
        }
        let e = out.last_mut().expect("a vector line first");
        let n = |i: usize| w[i].parse::<u32>().unwrap();
        match w[0] {
            "about" => {}
            "paths" => e.paths = w[1..].iter().map(|s| s.to_string()).collect(),
            "counts" => e.counts = numbers(&w[1..]),
            "triangles" => e.triangles = numbers(&w[1..]),
            "frame" => e.frames.push((n(1), numbers(&w[2..]))),
            "lod" => e.lods.push((n(1), n(2), numbers(&w[3..]))),
            "f32" => e.positions.push((n(1), numbers(&w[2..]))),
            "cluster" => e.clusters.push([n(1), n(2), n(3), n(4)]),
            "mean" => e.means.push((n(1), numbers(&w[2..]))),
            "basis" => e.bases.push((n(1), n(2), numbers(&w[3..]))),
            "vertex" => e.vertices.push((n(1), n(2), numbers(&w[3..]))),
            other => panic!("expected.txt: unknown line {other}"),
        }
    }
    out
}

fn flat(g: &[[i32; 3]]) -> Vec<i32> {
    g.iter().flatten().copied().collect()
}

/// Decodes vector `name` and compares every output with `expected.txt`.
fn check(name: &str) {
    let all = expected();
    let e = all
        .iter()
        .find(|e| e.name == name)
        .unwrap_or_else(|| panic!("{name} is not in expected.txt"));
    let bytes = read(name);
    let info = Info::parse(&bytes).unwrap_or_else(|err| panic!("{name}: {err}"));
    let counts = [
        info.vertex_count,
        info.triangle_count,
        info.frame_count,
        info.cluster_count,
        u32::from(info.keeps_order()),
    ];
    assert_eq!(counts[..], e.counts[..], "{name}: counts");
    // Exactly the declared working memory is enough, one word less is not.
    let words = info.work_words();
    let mut work = vec![0i32; words];
    assert_eq!(
        Decoder::new(&bytes, &mut work[..words - 1]).err(),
        Some(Error::WorkTooSmall {
            needed: words,
            given: words - 1
        }),
        "{name}"
    );
    let mut d = Decoder::new(&bytes, &mut work).unwrap_or_else(|err| panic!("{name}: {err}"));
    let v = info.vertex_count as usize;
    let mut t = vec![[0u32; 3]; info.triangle_count as usize];
    d.triangles(&mut t).unwrap();
    let t: Vec<u32> = t.iter().flatten().copied().collect();
    assert_eq!(t, e.triangles, "{name}: triangles");
    let mut g = vec![[0i32; 3]; v];
    assert_eq!(e.frames.len(), info.frame_count as usize, "{name}");
    for (f, want) in &e.frames {
        d.decode_frame(*f, &mut g).unwrap();
        assert_eq!(&flat(&g), want, "{name}: frame {f}");
    }
    for (n, f, want) in &e.lods {
        d.decode_frame_lod(*f, *n, &mut g).unwrap();
        assert_eq!(&flat(&g), want, "{name}: frame {f} with {n} components");
    }
    let mut p = vec![[0f32; 3]; v];
    for (f, want) in &e.positions {
        d.decode_frame_f32(*f, &mut p).unwrap();
        let got: Vec<u32> = p.iter().flatten().map(|x| x.to_bits()).collect();
        let want: Vec<u32> = want.iter().map(|x| x.to_bits()).collect();
        assert_eq!(got, want, "{name}: frame {f} as f32");
    }
    assert_eq!(e.clusters.len(), info.cluster_count as usize, "{name}");
    for &[c, n, s, count] in &e.clusters {
        let cl = d.cluster(c).unwrap();
        assert_eq!(
            (cl.basis_size(), cl.shift(), cl.vertex_count()),
            (n, s, count),
            "{name}: cluster {c}"
        );
        let mean = &e.means.iter().find(|m| m.0 == c).unwrap().1;
        assert_eq!(cl.mean(), &mean[..], "{name}: mean of cluster {c}");
        for (_, k, column) in e.bases.iter().filter(|b| b.0 == c) {
            let got: Vec<i32> = (0..column.len() as u32)
                .map(|row| cl.basis_value(row, *k).unwrap())
                .collect();
            assert_eq!(&got, column, "{name}: cluster {c} component {k}");
            assert_eq!(cl.basis_value(column.len() as u32, *k), None);
        }
        assert_eq!(cl.basis_value(0, n), None, "{name}");
    }
    assert!(d.cluster(info.cluster_count).is_none());
    let mut seen = Vec::new();
    d.for_each_vertex(|o, c, values| seen.push((o, c, values.to_vec())));
    seen.sort();
    assert_eq!(seen, e.vertices, "{name}: for_each_vertex");
}

/// The hand-checked tetrahedron (see `hand_checked.rs` for its values
/// worked out by hand): start triangle, a parallelogram tip, R and E, two
/// components of which only one is predicted.
#[test]
fn tetra_the_hand_checked_file() {
    check("tetra.dym");
}

/// FORMAT.md 9.5.3: a `C` whose gate has neither end real takes
/// `after_previous`; `C` tips predicted from `w` only and from `u` only;
/// an `R` to a virtual tip; a second component.
#[test]
fn virtual_gate_a_c_between_two_virtual_vertices_is_predicted_after_the_previous() {
    check("virtual-gate.dym");
}

/// `S` forwards and backwards, `M` with distance 0 into the loop below the
/// top of the stack, the popping of that merged (dead) entry, `M`
/// backwards and forwards; the permutation in mode 1.
#[test]
fn split_merge_splits_both_ways_and_merges_at_distance_0() {
    check("split-merge.dym");
}

/// Holes (virtual vertices and triangles), an `Average` tip across a
/// virtual opposite vertex, two components, isolated vertices, two
/// clusters; the permutation in mode 0.
#[test]
fn holes_components_and_isolated_vertices_with_a_mode_0_permutation() {
    check("holes.dym");
}

/// No triangles at all: isolated vertices only (the first predicted from
/// nothing), clusters without bases (every position a mean).
#[test]
fn points_without_triangles_or_bases() {
    check("points.dym");
}

/// Section 7's predictors 0 to 4 reaching orders 0 to 4, for means and
/// bases, with steps above 1; labels without a reference, the same as it,
/// below and above it.
#[test]
fn predictors_of_every_order_for_means_and_bases() {
    check("predictors.dym");
}

/// Every case of section 8 step 2: `Average` and `Delta` references, each
/// reduction of a parallelogram, the last vertex decoded in the cluster
/// and nothing as the fallback, an odd negative average rounded down;
/// clusters of more than one kernel block.
#[test]
fn references_every_case_of_section_8() {
    check("references.dym");
}

/// Clusters without vertices first, in the middle and last (the last with
/// the largest basis), a cluster without a basis.
#[test]
fn empty_clusters_and_a_cluster_without_basis() {
    check("empty-clusters.dym");
}

/// The reconstruction's 32-bit arithmetic at its limits: coefficients and
/// basis values of +-32767, sums that wrap, the rounding addition wrapping
/// (shift 30), the mean's addition wrapping (shift 0, means +-2^30).
#[test]
fn wrap_32_bit_arithmetic_at_its_limits() {
    check("wrap.dym");
}

/// 66 components: `predicted` flags beyond 64, residual contexts
/// `min(k, 15)` and `min(k, 23)`, columns of every width from 1 to 16 bits,
/// levels of detail at every boundary.
#[test]
fn wide_66_components_over_22_frames() {
    check("wide.dym");
}

/// Every path that the set of vectors exists for, by FORMAT.md section. A
/// change of the generator that loses one fails here.
const REQUIRED: &[&str] = &[
    // 9.5.2 and 9.5.3: connectivity.
    "C-parallelogram",
    "C-average-opposite-virtual",
    "C-delta-w",
    "C-delta-u",
    "C-after-previous",
    "C-virtual-tip",
    "L",
    "R",
    "E",
    "E-pops-a-loop",
    "E-skips-a-merged-entry",
    "S-forward",
    "S-backward",
    "M-distance-0",
    "M-distance-0-backward-bit-ignored",
    "M-forward",
    "M-backward",
    "M-below-the-top",
    "components-several",
    "isolated-vertices",
    "no-triangles",
    // 5: the permutation.
    "VMAP-absent",
    "VMAP-mode-0",
    "VMAP-mode-1",
    // 6: labels.
    "labels-one-cluster",
    "label-without-reference",
    "label-same-as-reference",
    "label-other-below-reference",
    "label-other-above-reference",
    // 7: series.
    "MEAN-predictor-0",
    "MEAN-predictor-1",
    "MEAN-predictor-2",
    "MEAN-predictor-3",
    "MEAN-predictor-4",
    "MEAN-order-4",
    "MEAN-lag",
    "MEAN-lagged",
    "MEAN-step-above-1",
    "BASI-predictor-0",
    "BASI-predictor-1",
    "BASI-predictor-2",
    "BASI-predictor-3",
    "BASI-predictor-4",
    "BASI-order-4",
    "BASI-lag",
    "BASI-lagged",
    "BASI-step-above-1",
    "BASI-context-3",
    "BASI-bucket-0",
    "BASI-bucket-1",
    "BASI-bucket-2",
    "BASI-bucket-3",
    "BASI-bucket-4",
    "BASI-bucket-5",
    // 8: coefficients and reconstruction.
    "predicted-0",
    "predicted-1",
    "predicted-beyond-64",
    "COEF-context-23",
    "COEF-bucket-0",
    "COEF-bucket-1",
    "COEF-bucket-2",
    "COEF-bucket-3",
    "COEF-bucket-4",
    "COEF-bucket-5",
    "refs-none-zero",
    "refs-delta-one",
    "refs-average",
    "refs-average-one-a",
    "refs-average-one-b",
    "refs-average-rounds-down",
    "refs-parallelogram",
    "refs-parallelogram-average",
    "refs-parallelogram-one-left",
    "refs-parallelogram-one-right",
    "refs-parallelogram-one-opposite",
    "refs-fallback-last-in-cluster",
    "refs-fallback-zero",
    "cluster-without-vertices",
    "cluster-without-vertices-first",
    "cluster-without-vertices-last",
    "cluster-with-no-basis",
    "cluster-of-more-than-8-vertices",
    "odd-basis-size",
    "coefficient-32767",
    "shift-0",
    "shift-30",
    "reconstruction-sum-wraps",
    "reconstruction-rounding-wraps",
    "reconstruction-mean-add-wraps",
    "LOD-0-means-only",
    "LOD-partial",
];

#[test]
fn the_vectors_reach_every_required_path() {
    let all = expected();
    let reached: BTreeSet<&str> = all
        .iter()
        .flat_map(|e| e.paths.iter().map(String::as_str))
        .collect();
    let missing: Vec<&&str> = REQUIRED.iter().filter(|p| !reached.contains(**p)).collect();
    assert!(missing.is_empty(), "paths no vector reaches: {missing:?}");
}

/// The vectors of `manifest.txt` are those of `expected.txt` and the
/// `*.dym` files of the directory.
#[test]
fn the_manifest_lists_every_vector() {
    let manifest: Vec<&str> = MANIFEST
        .lines()
        .filter_map(|l| l.strip_prefix("vector "))
        .map(|l| l.split(' ').next().unwrap())
        .collect();
    let expected: Vec<String> = expected().into_iter().map(|e| e.name).collect();
    assert_eq!(manifest, expected);
    let mut files: Vec<String> = std::fs::read_dir(common::vectors(""))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".dym"))
        .collect();
    files.sort();
    let mut listed: Vec<&str> = manifest.clone();
    listed.sort();
    assert_eq!(files, listed);
    assert!(MANIFEST.contains(&format!("\nformat {}\n", dymesh_decoder::FORMAT_VERSION)));
}

fn sha(words: impl Iterator<Item = u32>) -> String {
    let mut h = sha256::Sha256::new();
    for w in words {
        h.update(&w.to_le_bytes());
    }
    sha256::hex(&h.finish())
}

/// `manifest.txt` checked as the cross-target harnesses check it (the file,
/// the counts, the hashes of every decoded output), and its hashes are
/// those of `expected.txt`'s literal values: the two files say the same.
#[test]
fn the_manifest_hashes_are_the_decoded_and_the_expected_outputs() {
    let all = expected();
    let mut vector: Option<(&Expected, Vec<u8>)> = None;
    for line in MANIFEST.lines().filter(|l| !l.starts_with('#')) {
        let w: Vec<&str> = line.split(' ').collect();
        if w[0] == "format" {
            continue;
        }
        if w[0] == "vector" {
            let bytes = read(w[1]);
            let mut h = sha256::Sha256::new();
            h.update(&bytes);
            assert_eq!(sha256::hex(&h.finish()), w[2], "{}: file hash", w[1]);
            let e = all.iter().find(|e| e.name == w[1]).unwrap();
            assert_eq!(numbers::<u32>(&w[3..]), e.counts, "{}: counts", w[1]);
            vector = Some((e, bytes));
            continue;
        }
        let (e, bytes) = vector.as_ref().expect("a vector line first");
        let info = Info::parse(bytes).unwrap();
        let mut work = vec![0i32; info.work_words()];
        let mut d = Decoder::new(bytes, &mut work).unwrap();
        let v = info.vertex_count as usize;
        let n = |i: usize| w[i].parse::<u32>().unwrap();
        let grid = |g: &[i32]| sha(g.iter().map(|&x| x as u32));
        let (decoded, literal, hash) = match w[0] {
            "triangles" => {
                let mut t = vec![[0u32; 3]; info.triangle_count as usize];
                d.triangles(&mut t).unwrap();
                (
                    sha(t.iter().flatten().copied()),
                    sha(e.triangles.iter().copied()),
                    w[1],
                )
            }
            "frame" => {
                let mut g = vec![[0i32; 3]; v];
                d.decode_frame(n(1), &mut g).unwrap();
                let want = &e.frames.iter().find(|x| x.0 == n(1)).unwrap().1;
                (grid(&flat(&g)), grid(want), w[2])
            }
            "lod" => {
                let mut g = vec![[0i32; 3]; v];
                d.decode_frame_lod(n(2), n(1), &mut g).unwrap();
                let want = &e
                    .lods
                    .iter()
                    .find(|x| x.0 == n(1) && x.1 == n(2))
                    .unwrap()
                    .2;
                (grid(&flat(&g)), grid(want), w[3])
            }
            "f32" => {
                let mut p = vec![[0f32; 3]; v];
                d.decode_frame_f32(n(1), &mut p).unwrap();
                let want = &e.positions.iter().find(|x| x.0 == n(1)).unwrap().1;
                (
                    sha(p.iter().flatten().map(|x| x.to_bits())),
                    sha(want.iter().map(|x| x.to_bits())),
                    w[2],
                )
            }
            other => panic!("manifest.txt: unknown line {other}"),
        };
        assert_eq!(decoded, hash, "{}: {line}: decoded", e.name);
        assert_eq!(literal, hash, "{}: {line}: expected.txt", e.name);
    }
}

/// Every truncation of every hand-made vector is `Truncated`, a byte more
/// `TrailingBytes`; every bit flip is caught (magic, version, header CRC,
/// or the CRC of the chunk it hits); with the CRCs recomputed, every flip
/// gives a typed error or a decode within bounds, never a panic.
#[test]
fn truncations_and_flips_of_the_hand_made_vectors() {
    for e in expected() {
        let name = e.name.as_str();
        let bytes = read(name);
        for cut in 0..bytes.len() {
            let r = checked(&bytes[..cut], &|| format!("{name} cut to {cut} bytes"));
            assert_eq!(r, Err(Error::Truncated), "{name} cut to {cut}");
        }
        let mut longer = bytes.clone();
        longer.push(0);
        assert_eq!(
            common::decode_everything(&longer),
            Err(Error::TrailingBytes)
        );
        let info = Info::parse(&bytes).unwrap();
        // All bits of the small vectors, every 7th of the large one.
        let stride = if bytes.len() > 1024 { 7 } else { 1 };
        let mut outcomes = [0usize; 2];
        for bit in (0..bytes.len() * 8).step_by(stride) {
            let at = bit / 8;
            let mut b = bytes.clone();
            b[at] ^= 1 << (bit % 8);
            let r = checked(&b, &|| format!("{name} with bit {bit} flipped"));
            let want = if at < 4 {
                Error::BadMagic
            } else if at == 4 {
                Error::UnsupportedVersion { version: b[4] }
            } else if at == 5 && b[5] & !0x3f != 0 {
                // An unknown flag, before the CRC is looked at.
                Error::InvalidHeader
            } else if at < info.header_bytes() {
                // (A known flag moves the blocks and the table: the CRC
                // then covers other bytes.)
                Error::ChecksumMismatch {
                    chunk: tag(b"HEAD"),
                }
            } else {
                let c = info
                    .chunks
                    .iter()
                    .find(|c| (c.offset as usize..(c.offset + c.length) as usize).contains(&at))
                    .unwrap();
                Error::ChecksumMismatch { chunk: c.tag }
            };
            assert_eq!(r, Err(want), "{name} with bit {bit} flipped");
            reseal(&mut b);
            let r = checked(&b, &|| format!("{name} with bit {bit} flipped, resealed"));
            outcomes[usize::from(r.is_ok())] += 1;
        }
        println!(
            "{name}: resealed flips: {} errors, {} decodes",
            outcomes[0], outcomes[1]
        );
    }
}
