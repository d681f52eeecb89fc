//! Round trips through the decoder, refusals and reference vectors of the
//! connectivity encoder. (The decoder's hostile-input tests are in
//! `decoder/tests/hostile_connectivity.rs`, on streams captured from this
//! encoder by `decoder/tests/vectors/make.rs`.)

use super::encode::{encode, encode_with_stats, EncodedConnectivity};
use super::traversal::Stats;
use super::ConnectivityError;
use crate::animation::canonical_triangles as canonical;
use dymesh_decoder::codec::connectivity::{decode, walk_budget, ConnectivitySink, Prediction};
use dymesh_decoder::codec::format::{scratch_words, ConnectivityCounts};
use dymesh_decoder::limits::CONNECTIVITY_MAX_VERTICES as MAX_VERTICES;
use dymesh_decoder::Error;
use std::collections::BTreeMap;

// ---------- mesh builders ----------

pub(super) fn tetrahedron() -> (usize, Vec<[u32; 3]>) {
    (4, vec![[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]])
}

/// Orients the faces of a convex polyhedron (centred on the origin)
/// outwards.
fn orient_outwards(p: &[[f64; 3]], faces: &mut [[u32; 3]]) {
    for f in faces.iter_mut() {
        let (a, b, c) = (p[f[0] as usize], p[f[1] as usize], p[f[2] as usize]);
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let n = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        if n[0] * a[0] + n[1] * a[1] + n[2] * a[2] < 0.0 {
            f.swap(1, 2);
        }
    }
}

fn octahedron() -> (usize, Vec<[u32; 3]>) {
    let p = [
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ];
    let mut f = Vec::new();
    for x in [0u32, 1] {
        for y in [2u32, 3] {
            for z in [4u32, 5] {
                f.push([x, y, z]);
            }
        }
    }
    orient_outwards(&p, &mut f);
    (6, f)
}

fn icosphere(levels: usize) -> (usize, Vec<[u32; 3]>) {
    let g = (1.0 + 5f64.sqrt()) / 2.0;
    let mut p: Vec<[f64; 3]> = Vec::new();
    for &(a, b) in &[(-1.0, g), (1.0, g), (-1.0, -g), (1.0, -g)] {
        p.push([a, b, 0.0]);
    }
    for &(a, b) in &[(-1.0, g), (1.0, g), (-1.0, -g), (1.0, -g)] {
        p.push([0.0, a, b]);
    }
    for &(a, b) in &[(-1.0, g), (1.0, g), (-1.0, -g), (1.0, -g)] {
        p.push([b, 0.0, a]);
    }
    // Faces: all triples at mutual distance 2.
    let d2 = |a: [f64; 3], b: [f64; 3]| {
        (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
    };
    let mut f = Vec::new();
    for i in 0..12 {
        for j in i + 1..12 {
            for k in j + 1..12 {
                if (d2(p[i], p[j]) - 4.0).abs() < 1e-9
                    && (d2(p[j], p[k]) - 4.0).abs() < 1e-9
                    && (d2(p[i], p[k]) - 4.0).abs() < 1e-9
                {
                    f.push([i as u32, j as u32, k as u32]);
                }
            }
        }
    }
    assert_eq!(f.len(), 20);
    orient_outwards(&p, &mut f);
    let mut n = p.len() as u32;
    for _ in 0..levels {
        let mut mid: BTreeMap<(u32, u32), u32> = BTreeMap::new();
        let mut m = |a: u32, b: u32, n: &mut u32| {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                *n += 1;
                *n - 1
            })
        };
        let mut g = Vec::new();
        for &[a, b, c] in &f {
            let (ab, bc, ca) = (m(a, b, &mut n), m(b, c, &mut n), m(c, a, &mut n));
            g.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = g;
    }
    (n as usize, f)
}

/// An nx x ny quad grid, optionally wrapped in x and / or y.
pub(super) fn grid(nx: u32, ny: u32, wrap_x: bool, wrap_y: bool) -> (usize, Vec<[u32; 3]>) {
    let vx = if wrap_x { nx } else { nx + 1 };
    let vy = if wrap_y { ny } else { ny + 1 };
    let id = |i: u32, j: u32| (i % vx) + (j % vy) * vx;
    let mut f = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if (i + j) % 2 == 0 {
                f.push([a, b, c]);
                f.push([a, c, d]);
            } else {
                f.push([a, b, d]);
                f.push([b, c, d]);
            }
        }
    }
    ((vx * vy) as usize, f)
}

/// Removes unused vertices, renumbering in order.
fn compact(v: usize, f: &[[u32; 3]]) -> (usize, Vec<[u32; 3]>) {
    let mut map = vec![u32::MAX; v];
    let mut n = 0;
    for t in f {
        for &x in t {
            if map[x as usize] == u32::MAX {
                map[x as usize] = n;
                n += 1;
            }
        }
    }
    (
        n as usize,
        f.iter()
            .map(|t| [map[t[0] as usize], map[t[1] as usize], map[t[2] as usize]])
            .collect(),
    )
}

/// The vertices of the only boundary loop, in boundary order.
fn boundary_loop(f: &[[u32; 3]]) -> Vec<u32> {
    let mut half: BTreeMap<(u32, u32), ()> = BTreeMap::new();
    for t in f {
        for k in 0..3 {
            half.insert((t[k], t[(k + 1) % 3]), ());
        }
    }
    let mut next = BTreeMap::new();
    for &(a, b) in half.keys() {
        if !half.contains_key(&(b, a)) {
            next.insert(a, b);
        }
    }
    let start = *next.keys().next().unwrap();
    let mut out = vec![start];
    let mut v = next[&start];
    while v != start {
        out.push(v);
        v = next[&v];
    }
    assert_eq!(out.len(), next.len(), "one boundary loop expected");
    out
}

/// Connected sum of `a` and `b`, each with one quad removed.
fn connected_sum(a: (usize, Vec<[u32; 3]>), b: (usize, Vec<[u32; 3]>)) -> (usize, Vec<[u32; 3]>) {
    let (va, mut fa) = a;
    let (vb, mut fb) = b;
    fa.drain(0..2);
    fb.drain(0..2);
    let la = boundary_loop(&fa);
    let lb = boundary_loop(&fb);
    assert_eq!(la.len(), lb.len());
    let n = la.len();
    let mut map: Vec<u32> = (0..vb as u32).map(|x| x + va as u32).collect();
    for i in 0..n {
        map[lb[i] as usize] = la[(n - i) % n];
    }
    let mut f = fa;
    f.extend(
        fb.iter()
            .map(|t| [map[t[0] as usize], map[t[1] as usize], map[t[2] as usize]]),
    );
    compact(va + vb, &f)
}

pub(super) fn torus() -> (usize, Vec<[u32; 3]>) {
    grid(8, 6, true, true)
}

pub(super) fn double_torus() -> (usize, Vec<[u32; 3]>) {
    connected_sum(grid(8, 6, true, true), grid(6, 5, true, true))
}

pub(super) fn torus_with_holes() -> (usize, Vec<[u32; 3]>) {
    let (v, f) = grid(10, 8, true, true);
    // Remove quads (0,0), (4,3) and (2,6) together with (3,6): three holes.
    let drop = |q: usize| {
        [0usize, 2 * (3 * 10 + 4), 2 * (6 * 10 + 2), 2 * (6 * 10 + 3)].contains(&(q & !1))
    };
    let f: Vec<[u32; 3]> = f
        .iter()
        .enumerate()
        .filter(|(q, _)| !drop(*q))
        .map(|(_, t)| *t)
        .collect();
    (v, f)
}

pub(super) fn combine(parts: &[(usize, Vec<[u32; 3]>)]) -> (usize, Vec<[u32; 3]>) {
    let mut v = 0u32;
    let mut f = Vec::new();
    for (pv, pf) in parts {
        f.extend(pf.iter().map(|t| [t[0] + v, t[1] + v, t[2] + v]));
        v += *pv as u32;
    }
    (v as usize, f)
}

pub(super) struct Lcg(pub(super) u64);

impl Lcg {
    pub(super) fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        self.0 >> 33
    }

    pub(super) fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Random vertex renumbering, triangle order and corner rotation.
pub(super) fn scramble(mesh: &(usize, Vec<[u32; 3]>), seed: u64) -> (usize, Vec<[u32; 3]>) {
    let (v, f) = mesh;
    let mut rng = Lcg(seed);
    let mut perm: Vec<u32> = (0..*v as u32).collect();
    for i in (1..perm.len()).rev() {
        perm.swap(i, rng.below(i + 1));
    }
    let mut g: Vec<[u32; 3]> = f
        .iter()
        .map(|t| {
            let t = [
                perm[t[0] as usize],
                perm[t[1] as usize],
                perm[t[2] as usize],
            ];
            let r = rng.below(3);
            [t[r], t[(r + 1) % 3], t[(r + 2) % 3]]
        })
        .collect();
    for i in (1..g.len()).rev() {
        g.swap(i, rng.below(i + 1));
    }
    (*v, g)
}

// ---------- checking ----------

#[derive(Default)]
pub(super) struct Collect {
    pub(super) predictions: Vec<Prediction>,
    pub(super) triangles: Vec<[u32; 3]>,
}

impl ConnectivitySink for Collect {
    fn vertex(&mut self, p: Prediction) -> Result<(), Error> {
        self.predictions.push(p);
        Ok(())
    }

    fn triangle(&mut self, t: [u32; 3]) -> Result<(), Error> {
        assert!(
            t.iter().all(|&x| (x as usize) < self.predictions.len()),
            "triangle before its vertices"
        );
        self.triangles.push(t);
        Ok(())
    }
}

pub(super) fn decode_all(bytes: &[u8], counts: &ConnectivityCounts) -> Result<Collect, Error> {
    let mut scratch = vec![0i32; scratch_words(counts).unwrap()];
    let mut sink = Collect::default();
    decode(bytes, counts, &mut scratch, &mut sink)?;
    Ok(sink)
}

fn round_trip(name: &str, mesh: &(usize, Vec<[u32; 3]>)) -> (EncodedConnectivity, Stats) {
    let (v, f) = mesh;
    let (enc, stats) = encode_with_stats(*v, f).unwrap_or_else(|e| panic!("{}: {}", name, e));
    assert!(stats.walked <= walk_budget(&enc.counts));
    let again = encode(*v, f).unwrap();
    assert_eq!(enc.bytes, again.bytes, "{}: not deterministic", name);
    let got = decode_all(&enc.bytes, &enc.counts).unwrap_or_else(|e| panic!("{}: {}", name, e));
    assert_eq!(got.predictions, enc.predictions, "{}", name);
    assert_eq!(got.predictions.len(), *v, "{}", name);
    assert_eq!(got.triangles.len(), f.len(), "{}", name);
    // order is a permutation.
    let mut seen = vec![false; *v];
    for &o in &enc.order {
        assert!(!seen[o as usize], "{}: vertex {} twice", name, o);
        seen[o as usize] = true;
    }
    assert!(seen.iter().all(|&s| s), "{}", name);
    // Predictions name earlier ids only.
    for (id, p) in got.predictions.iter().enumerate() {
        let refs: Vec<u32> = match *p {
            Prediction::None => vec![],
            Prediction::Delta(a) => vec![a],
            Prediction::Average(a, b) => vec![a, b],
            Prediction::Parallelogram {
                left,
                right,
                opposite,
            } => vec![left, right, opposite],
        };
        assert!(
            refs.iter().all(|&r| (r as usize) < id),
            "{}: vertex {} predicted by {:?}",
            name,
            id,
            p
        );
    }
    let mapped: Vec<[u32; 3]> = got
        .triangles
        .iter()
        .map(|t| {
            [
                enc.order[t[0] as usize],
                enc.order[t[1] as usize],
                enc.order[t[2] as usize],
            ]
        })
        .collect();
    assert_eq!(canonical(&mapped), canonical(f), "{}", name);
    (enc, stats)
}

fn bits_per_triangle(e: &EncodedConnectivity) -> f64 {
    e.bytes.len() as f64 * 8.0 / e.counts.triangle_count.max(1) as f64
}

// ---------- round trips ----------

#[test]
fn connectivity_round_trip_closed_genus_0() {
    round_trip("tetrahedron", &tetrahedron());
    round_trip("octahedron", &octahedron());
    let (e, _) = round_trip("icosphere", &icosphere(4));
    assert_eq!(e.counts.virtual_vertex_count, 0);
    let bpt = bits_per_triangle(&e);
    println!(
        "icosphere(4): {} triangles, {} bytes, {:.3} bits/triangle",
        e.counts.triangle_count,
        e.bytes.len(),
        bpt
    );
    assert!(bpt < 2.2, "{} bits per triangle", bpt);
    // Parallelograms dominate on a regular mesh.
    let para = e
        .predictions
        .iter()
        .filter(|p| matches!(p, Prediction::Parallelogram { .. }))
        .count();
    assert!(
        para + 3 >= e.predictions.len(),
        "{} of {}",
        para,
        e.predictions.len()
    );
}

#[test]
fn connectivity_round_trip_open() {
    let (e, _) = round_trip("grid", &grid(12, 9, false, false));
    assert_eq!(e.counts.virtual_vertex_count, 1);
    assert_eq!(e.counts.virtual_triangle_count, 2 * (12 + 9));
    let (e, _) = round_trip("cylinder", &grid(10, 7, true, false));
    assert_eq!(e.counts.virtual_vertex_count, 2);
    round_trip("single triangle", &(3, vec![[0, 1, 2]]));
    round_trip("two triangles", &(4, vec![[0, 1, 2], [2, 1, 3]]));
    round_trip("pillow", &(3, vec![[0, 1, 2], [0, 2, 1]]));
    let (e, _) = round_trip("big grid", &grid(60, 50, false, false));
    println!(
        "grid 60x50: {} bytes, {:.3} bits/triangle",
        e.bytes.len(),
        bits_per_triangle(&e)
    );
}

#[test]
fn connectivity_round_trip_handles() {
    let (e, _) = round_trip("torus", &torus());
    assert_eq!(e.counts.virtual_vertex_count, 0);
    round_trip("double torus", &double_torus());
    let (e, _) = round_trip("torus with holes", &torus_with_holes());
    assert_eq!(e.counts.virtual_vertex_count, 3);
    round_trip("big torus", &grid(40, 30, true, true));
    round_trip(
        "triple torus",
        &connected_sum(double_torus(), grid(5, 7, true, true)),
    );
}

#[test]
fn connectivity_round_trip_components_and_isolated() {
    let parts = [
        tetrahedron(),
        grid(4, 3, false, false),
        (2, vec![]),
        torus(),
        (3, vec![[0, 1, 2]]),
        grid(6, 4, true, false),
        (1, vec![]),
        icosphere(1),
        torus_with_holes(),
    ];
    let mesh = combine(&parts);
    let (e, _) = round_trip("components", &mesh);
    // Isolated vertices come last.
    let isolated: Vec<u32> = e.order[e.order.len() - 3..].to_vec();
    let base = (4 + 20) as u32;
    assert_eq!(isolated, vec![base, base + 1, base + 2 + 48 + 3 + 30]);
    round_trip("only isolated", &(5, vec![]));
    round_trip("empty", &(0, vec![]));
}

#[test]
fn connectivity_round_trip_scrambled() {
    let mesh = combine(&[
        icosphere(2),
        torus_with_holes(),
        double_torus(),
        grid(7, 5, false, false),
        (4, vec![]),
    ]);
    for seed in 1..6 {
        round_trip("scrambled", &scramble(&mesh, seed));
    }
}

fn load_obj(name: &str) -> Option<(usize, Vec<[u32; 3]>)> {
    let path = format!("{}/../../shared/data/{}", env!("CARGO_MANIFEST_DIR"), name);
    let text = std::fs::read_to_string(path).ok()?;
    let mut v = 0;
    let mut f = Vec::new();
    for line in text.lines() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => v += 1,
            Some("f") => {
                let idx: Vec<u32> = it
                    .map(|s| s.split('/').next().unwrap().parse::<u32>().unwrap() - 1)
                    .collect();
                for k in 1..idx.len() - 1 {
                    f.push([idx[0], idx[k], idx[k + 1]]);
                }
            }
            _ => {}
        }
    }
    Some((v, f))
}

#[test]
fn connectivity_round_trip_shared_data() {
    let (chicken, horse) = match (load_obj("chicken.obj"), load_obj("horse-gallop.obj")) {
        (Some(c), Some(h)) => (c, h),
        _ => {
            println!("skipped: shared data not found");
            return;
        }
    };
    for (name, mesh, loops) in [("chicken", &chicken, 31), ("horse-gallop", &horse, 2)] {
        let (e, s) = round_trip(name, mesh);
        assert_eq!(e.counts.virtual_vertex_count, loops);
        // The decoder's scratch follows the border, far below O(T).
        let t_all = (e.counts.triangle_count + e.counts.virtual_triangle_count) as usize;
        assert!(
            scratch_words(&e.counts).unwrap() * 4 < t_all,
            "{:?}",
            e.counts
        );
        println!(
            "{}: {} vertices, {} triangles, CONN {} bytes, {:.3} bits/triangle; \
             symbols C L E R S M = {:?}; walked {} of budget {}; border {}, stack {}",
            name,
            mesh.0,
            mesh.1.len(),
            e.bytes.len(),
            bits_per_triangle(&e),
            s.symbols,
            s.walked,
            walk_budget(&e.counts),
            e.counts.border_elements,
            e.counts.stack_depth
        );
    }
    round_trip("chicken scrambled", &scramble(&chicken, 7));
}

// ---------- refusals ----------

#[test]
fn connectivity_refuses_bad_input() {
    let err = |v: usize, f: &[[u32; 3]]| encode(v, f).unwrap_err();
    assert_eq!(
        err(3, &[[0, 1, 2], [0, 2, 3]]),
        ConnectivityError::IndexOutOfRange {
            triangle: 1,
            index: 3,
            vertex_count: 3
        }
    );
    assert_eq!(
        err(4, &[[0, 1, 2], [0, 3, 3]]),
        ConnectivityError::DegenerateTriangle { triangle: 1 }
    );
    assert_eq!(
        err(5, &[[0, 1, 2], [1, 0, 3], [0, 1, 4]]),
        ConnectivityError::NonManifoldEdge { a: 0, b: 1 }
    );
    assert_eq!(
        err(4, &[[0, 1, 2], [0, 1, 3]]),
        ConnectivityError::InconsistentOrientation { a: 0, b: 1 }
    );
    assert_eq!(
        err(3, &[[0, 1, 2], [0, 1, 2]]),
        ConnectivityError::InconsistentOrientation { a: 0, b: 1 }
    );
    // Two triangles touching at a vertex (two boundary fans).
    assert_eq!(
        err(5, &[[0, 1, 2], [0, 3, 4]]),
        ConnectivityError::NonManifoldVertex { vertex: 0 }
    );
    // Two closed tetrahedra sharing vertex 0 (two closed fans).
    let (_, t) = tetrahedron();
    let mut f = t.clone();
    f.extend(
        t.iter()
            .map(|x| [x[0], x[1], x[2]].map(|i| if i == 0 { 0 } else { i + 3 })),
    );
    assert_eq!(
        err(7, &f),
        ConnectivityError::NonManifoldVertex { vertex: 0 }
    );
    assert!(matches!(
        err(MAX_VERTICES as usize + 1, &[[0, 1, 2]]),
        ConnectivityError::TooLarge { .. }
    ));
    // Messages name the indices.
    let msg = ConnectivityError::NonManifoldEdge { a: 7, b: 9 }.to_string();
    assert!(msg.contains('7') && msg.contains('9'), "{}", msg);
    let msg = ConnectivityError::NonManifoldVertex { vertex: 42 }.to_string();
    assert!(msg.contains("42"), "{}", msg);
    for e in [
        ConnectivityError::IndexOutOfRange {
            triangle: 1,
            index: 3,
            vertex_count: 3,
        },
        ConnectivityError::DegenerateTriangle { triangle: 5 },
        ConnectivityError::InconsistentOrientation { a: 1, b: 2 },
        ConnectivityError::TooLarge {
            vertices: 1,
            triangles: 2,
        },
        ConnectivityError::TooComplex,
        ConnectivityError::Internal { reason: "x".into() },
    ] {
        assert!(!e.to_string().is_empty());
    }
}

/// Reference vectors: the exact CONN bytes of small meshes. A change here
/// is a bitstream change (FORMAT.md, format version, conformance vectors).
#[test]
fn connectivity_reference_vectors() {
    let (v, f) = tetrahedron();
    let e = encode(v, &f).unwrap();
    assert_eq!(e.bytes, [0, 136, 127, 192, 0, 0]);
    assert_eq!(e.order, [0, 1, 2, 3]);
    assert_eq!(
        e.predictions,
        [
            Prediction::None,
            Prediction::Delta(0),
            Prediction::Average(0, 1),
            Prediction::Parallelogram {
                left: 1,
                right: 0,
                opposite: 2
            }
        ]
    );
    // An open fan of four triangles: one hole, the start avoids the hole.
    let e = encode(5, &[[0, 1, 2], [2, 1, 3], [0, 2, 4], [4, 2, 3]]).unwrap();
    assert_eq!(e.bytes, [0, 148, 103, 36, 0, 0, 0]);
    assert_eq!(
        e.counts,
        ConnectivityCounts {
            vertex_count: 5,
            triangle_count: 4,
            virtual_vertex_count: 1,
            virtual_triangle_count: 4,
            border_elements: 5,
            stack_depth: 0,
        }
    );
    assert_eq!(e.order, [1, 2, 0, 3, 4]);
    // A 4 x 3 torus (uniform diagonals): C L E R S and M all occur.
    let mut f = Vec::new();
    let id = |i: u32, j: u32| (i % 4) + (j % 3) * 4;
    for j in 0..3 {
        for i in 0..4 {
            f.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            f.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    let (e, s) = encode_with_stats(12, &f).unwrap();
    assert_eq!(s.symbols, [9, 1, 3, 6, 3, 1]);
    assert_eq!(
        e.bytes,
        [0, 152, 73, 21, 222, 189, 102, 80, 171, 252, 250, 64, 0, 0]
    );
    assert_eq!(e.order, [0, 1, 5, 8, 9, 2, 6, 10, 4, 3, 11, 7]);
}
