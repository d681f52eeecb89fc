//! The hand-made vectors, the connectivity streams of the hostile-input
//! tests and the hostile files: what `make.rs` writes. To add a vector,
//! add a function returning a [`Vector`] and list it in [`vectors`]; to
//! make a vector reach a new FORMAT.md path, record the path in `spec.rs`
//! where it is taken and require it in `decoder/tests/hand_made_vectors.rs`.

use super::spec::{Cluster, Mesh, Perm, Series, Vector};
use dymesh_decoder::codec::entropy::UIntModel;
use dymesh_decoder::{ConnectivityCounts, Info};
use dymesh_encoder::bitstream::container::write;
use dymesh_encoder::bitstream::range::RangeEncoder;

/// Every hand-made vector, in manifest order.
pub fn vectors() -> Vec<Vector> {
    vec![
        tetra(),
        virtual_gate(),
        split_merge(),
        holes(),
        points(),
        predictors(),
        references(),
        empty_clusters(),
        wrap(),
        wide(),
    ]
}

/// A small deterministic generator for the values nobody needs to read.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        self.0 >> 33
    }

    /// A value in `lo..=hi`.
    fn range(&mut self, lo: i64, hi: i64) -> i64 {
        lo + (self.next() % (hi - lo + 1) as u64) as i64
    }
}

/// A series of `frames` frames with `q(f, axis)`.
fn series(frames: usize, step: u32, predictor: u32, q: impl Fn(usize, usize) -> i64) -> Series {
    Series {
        step,
        predictor,
        lag: 0,
        q: (0..3 * frames).map(|j| q(j / 3, j % 3)).collect(),
    }
}

/// A smooth trajectory (a cubic in time per axis) plus a little noise.
fn trajectory(frames: usize, step: u32, predictor: u32, seed: u64, scale: i64) -> Series {
    let mut rng = Lcg(seed);
    let c: Vec<[i64; 4]> = (0..3)
        .map(|_| {
            [
                rng.range(-scale, scale),
                rng.range(-scale / 4, scale / 4),
                rng.range(-scale / 16, scale / 16),
                rng.range(-scale / 64, scale / 64),
            ]
        })
        .collect();
    let noise: Vec<i64> = (0..3 * frames).map(|_| rng.range(-2, 2)).collect();
    series(frames, step, predictor, |f, a| {
        let t = f as i64;
        let [c0, c1, c2, c3] = c[a];
        c0 + c1 * t + c2 * t * t + c3 * t * t * t + noise[3 * f + a]
    })
}

/// Coefficients for every vertex: `n_of(label)` values in `-r..=r`.
fn coefficients(labels: &[u32], n_of: &[usize], r: i64, seed: u64) -> Vec<Vec<i64>> {
    let mut rng = Lcg(seed);
    labels
        .iter()
        .map(|&c| (0..n_of[c as usize]).map(|_| rng.range(-r, r)).collect())
        .collect()
}

/// The hand-checked file: a tetrahedron (`C R E`), three frames, one
/// cluster with two components. `decoder/tests/hand_checked.rs` holds its
/// triangles and positions as literals, worked out by hand.
fn tetra() -> Vector {
    Vector {
        name: "tetra.dym",
        about: "the hand-checked file: a tetrahedron, 3 frames, one cluster of 2 components",
        frames: 3,
        mesh: Mesh::new(&["C R E"], 0),
        clusters: vec![Cluster {
            shift: 4,
            mean: Series {
                step: 1,
                predictor: 1,
                lag: 0,
                q: vec![100, 200, -50, 104, 198, -47, 110, 195, -45],
            },
            basis: vec![
                Series {
                    step: 2,
                    predictor: 2,
                    lag: 0,
                    q: vec![8, 0, -4, 10, 2, -3, 12, 4, -2],
                },
                Series {
                    step: 1,
                    predictor: 0,
                    lag: 0,
                    q: vec![3, -5, 7, -2, 6, 1, 0, 9, -16],
                },
            ],
        }],
        labels: vec![],
        coefficients: vec![vec![5, -3], vec![-2, 4], vec![7, 0], vec![-6, -1]],
        predicted: vec![true, false],
        perm: Perm::Traversal,
        origin: [0.5, -1.0, 2.0],
        step: 0.25,
        lods: vec![1],
    }
}

/// Two virtual vertices brought side by side (`V C V R R R`), so that the
/// next `C` has a gate with neither end real: its tip is predicted
/// `after_previous` (FORMAT.md 9.5.3, never produced by an encoder). Also
/// `C` tips predicted from `w` alone and from `u` alone, and a second
/// component (a tetrahedron) for the real triangles the counts need.
fn virtual_gate() -> Vector {
    let mesh = Mesh::new(&["V C V R R R C C R R E", "C R E"], 0);
    let v = mesh.vertex_count();
    Vector {
        name: "virtual-gate.dym",
        about: "a C whose gate has two virtual ends (after_previous), C tips from w or u alone",
        frames: 2,
        mesh,
        clusters: vec![Cluster {
            shift: 2,
            mean: trajectory(2, 1, 1, 11, 4000),
            basis: vec![trajectory(2, 1, 0, 12, 600)],
        }],
        labels: vec![],
        coefficients: coefficients(&vec![0; v], &[1], 200, 13),
        predicted: vec![true],
        perm: Perm::Traversal,
        origin: [-3.0, 0.125, 7.5],
        step: 0.001,
        lods: vec![],
    }
}

/// Splits forwards and backwards, a merge with distance 0 into the loop
/// below the top of the stack (which is later skipped when popped), and
/// merges walking backwards and forwards, in three components; the output
/// order is a permutation coded in mode 1.
fn split_merge() -> Vector {
    let mesh = Mesh::new(
        &[
            "C C C C S+3 C C S-2 M1+0 R R L R R R E E",
            "C C C C S+3 C M0-2 R R R L R R R E",
            "C C C C S+3 C M0+2 R R R L R R R E",
            // Distance 0 with the direction bit set: ignored.
            "C C C C S+3 C M0-0 R R R L R R R E",
        ],
        0,
    );
    let v = mesh.vertex_count();
    Vector {
        name: "split-merge.dym",
        about: "S forwards and backwards, M with distance 0 below the top, M backwards and forwards, VMAP (PERM) mode 1",
        frames: 2,
        mesh,
        clusters: vec![Cluster {
            shift: 5,
            mean: trajectory(2, 2, 2, 21, 30_000),
            basis: (0..3)
                .map(|k| trajectory(2, 1 + k, k, 22 + u64::from(k), 3000))
                .collect(),
        }],
        labels: vec![],
        coefficients: coefficients(&vec![0; v], &[3], 1000, 23),
        predicted: vec![true, false, true],
        perm: Perm::Delta((0..v as u32).map(|i| (7 * i + 3) % v as u32).collect()),
        origin: [0.0, 0.0, 0.0],
        step: 0.01,
        lods: vec![1, 2],
    }
}

/// Holes: a quad with its boundary closed by one virtual vertex (`V R C R
/// E`), a component whose second `C` has a virtual opposite vertex (an
/// `Average` tip), two isolated vertices; two clusters; the output order a
/// permutation coded in mode 0.
fn holes() -> Vector {
    let mesh = Mesh::new(&["V R C R E", "V L C R E"], 2);
    let labels = vec![0, 0, 1, 0, 1, 1, 1, 0, 1, 0];
    assert_eq!(mesh.vertex_count(), labels.len());
    Vector {
        name: "holes.dym",
        about: "holes (virtual vertices), an Average tip, two components, isolated vertices, VMAP (PERM) mode 0",
        frames: 3,
        mesh,
        clusters: vec![
            Cluster {
                shift: 7,
                mean: trajectory(3, 1, 2, 31, 50_000),
                basis: vec![
                    trajectory(3, 4, 1, 32, 2000),
                    trajectory(3, 1, 3, 33, 9000),
                ],
            },
            Cluster {
                shift: 3,
                mean: trajectory(3, 7, 3, 34, 5000),
                basis: vec![trajectory(3, 1, 4, 35, 300)],
            },
        ],
        coefficients: coefficients(&labels, &[2, 1], 500, 36),
        labels,
        predicted: vec![true, true],
        perm: Perm::Uniform(vec![9, 4, 7, 0, 2, 8, 1, 6, 3, 5]),
        origin: [1.0e3, -2.5e-3, 0.0],
        step: 3.0e-4,
        lods: vec![1],
    }
}

/// No triangles: three isolated vertices (the first predicted from
/// nothing), two clusters without bases: every position is a mean.
fn points() -> Vector {
    Vector {
        name: "points.dym",
        about: "no triangles, only isolated vertices; clusters without bases (means only)",
        frames: 2,
        mesh: Mesh::new(&[], 3),
        clusters: vec![
            Cluster {
                shift: 0,
                mean: trajectory(2, 1, 1, 41, 1 << 20),
                basis: vec![],
            },
            Cluster {
                shift: 9,
                mean: trajectory(2, 3, 0, 42, 1000),
                basis: vec![],
            },
        ],
        labels: vec![0, 0, 1],
        coefficients: vec![vec![], vec![], vec![]],
        predicted: vec![],
        perm: Perm::Traversal,
        origin: [0.5, 0.5, 0.5],
        step: 2.0,
        lods: vec![],
    }
}

/// Every time predictor of section 7, orders 0 to 4, for means and bases:
/// six frames, five clusters whose means use predictors 0..4, and basis
/// components using each predictor too; labels with and without a
/// reference, the same as it, below and above it.
fn predictors() -> Vector {
    let frames = 6;
    let mesh = Mesh::new(&["C C C C C C R R R R R R E"], 0);
    let labels = vec![2, 2, 0, 1, 3, 4, 2, 0, 1];
    assert_eq!(mesh.vertex_count(), labels.len());
    let sizes = [1usize, 2, 3, 2, 1];
    let mean_steps = [1u32, 3, 1, 2, 5];
    let shifts = [6u32, 8, 10, 3, 12];
    let clusters = (0..5u32)
        .map(|c| Cluster {
            shift: shifts[c as usize],
            mean: Series {
                // Format 7: cluster 3's mean from frame 4 on by the
                // frame 4 before.
                lag: if c == 3 { 4 } else { 0 },
                ..trajectory(
                    frames,
                    mean_steps[c as usize],
                    c,
                    50 + u64::from(c),
                    100_000,
                )
            },
            basis: (0..sizes[c as usize] as u32)
                .map(|k| {
                    let step = [1u32, 2, 7, 100][((c + k) % 4) as usize];
                    let seed = 60 + u64::from(10 * c + k);
                    Series {
                        // Format 7: lags 1 and 3 on two components.
                        lag: [0, 1, 0, 3][((c + 2 * k) % 4) as usize],
                        ..trajectory(
                            frames,
                            step,
                            (c + k + 1) % 5,
                            seed,
                            32_000 / i64::from(step) / 6,
                        )
                    }
                })
                .collect(),
        })
        .collect();
    Vector {
        name: "predictors.dym",
        about: "MEAN and BASI predictors 0..4 reaching orders 0..4, lags (format 7), steps above 1, five clusters, labels of every kind",
        frames,
        mesh,
        clusters,
        coefficients: coefficients(&labels, &sizes, 1000, 70),
        labels,
        predicted: vec![true, false, true],
        perm: Perm::Traversal,
        origin: [-1.0, -2.0, -3.0],
        step: 1.0 / 64.0,
        lods: vec![1, 2],
    }
}

/// Every case of section 8's references: four components (each `C C C R R
/// R E`, so that every kind of prediction comes up) and two isolated
/// vertices, with labels chosen so that each case of step 2 is taken,
/// including the last vertex decoded in the cluster and nothing; an
/// average whose sum is odd and negative (rounded down).
fn references() -> Vector {
    let c = "C C C R R R E";
    let mesh = Mesh::new(&[c, c, c, c], 2);
    // Vertex ids: component b has 6b .. 6b + 5; predictions: 6b after
    // the previous vertex, 6b + 1 Delta(6b), 6b + 2 Average(6b, 6b + 1),
    // 6b + 3 Parallelogram(6b + 1, 6b, 6b + 2), 6b + 4 Parallelogram(6b +
    // 1, 6b + 3, 6b), 6b + 5 Parallelogram(6b + 1, 6b + 4, 6b + 3); 24 and
    // 25 are isolated (Delta of the previous id).
    let labels = vec![
        0, 0, 0, 0, 0, 1, // all references in the cluster; 5: none, nothing yet
        0, 1, 0, 0, 1,
        1, // 6, 7: fallback to the last; 8: Average -> a; 9: -> right; 10: -> left; 11: -> Average
        2, 1, 1, 0, 2, 2, // 12: nothing yet; 14: Average -> b; 15: fallback; 16: -> opposite
        0, 1, 2, 2, 1, 1, // 20: Average, fallback; 21: -> opposite; 23: -> Average
        1, 2, // isolated: 24 the same; 25 fallback
    ];
    assert_eq!(mesh.vertex_count(), labels.len());
    let sizes = [2usize, 3, 1];
    let mut coef = coefficients(&labels, &sizes, 300, 80);
    // 11 averages 7 and 10: an odd negative sum, rounded down.
    coef[7][0] = -5;
    coef[10][0] = 2;
    Vector {
        name: "references.dym",
        about: "every case of section 8 step 2 (Average, Delta, the last vertex of the cluster, zero), clusters of more than 8 vertices",
        frames: 2,
        mesh,
        clusters: (0..3)
            .map(|c| Cluster {
                shift: 4 + c,
                mean: trajectory(2, 1, 1, 81 + u64::from(c), 20_000),
                basis: (0..sizes[c as usize] as u32)
                    .map(|k| trajectory(2, 1, 2, 90 + u64::from(4 * c + k), 5000))
                    .collect(),
            })
            .collect(),
        coefficients: coef,
        labels,
        predicted: vec![true, true, false],
        perm: Perm::Traversal,
        origin: [0.0, 1.0, 2.0],
        step: 0.0625,
        lods: vec![1, 2],
    }
}

/// Five clusters: without vertices first, in the middle and last (the
/// last with the largest basis), and one with vertices but no basis.
fn empty_clusters() -> Vector {
    let mesh = Mesh::new(&["C C C R R R E"], 1);
    let labels = vec![1, 3, 1, 3, 1, 3, 1];
    assert_eq!(mesh.vertex_count(), labels.len());
    let sizes = [1usize, 2, 1, 0, 3];
    Vector {
        name: "empty-clusters.dym",
        about: "clusters without vertices (first, in the middle, last with the largest basis), a cluster without basis",
        frames: 2,
        mesh,
        clusters: (0..5)
            .map(|c| Cluster {
                shift: [1, 5, 6, 0, 11][c as usize],
                mean: trajectory(2, 1, 1, 101 + u64::from(c), 40_000),
                basis: (0..sizes[c as usize] as u32)
                    .map(|k| trajectory(2, 1 + k, 0, 110 + u64::from(4 * c + k), 8000))
                    .collect(),
            })
            .collect(),
        coefficients: coefficients(&labels, &sizes, 700, 120),
        labels,
        predicted: vec![true, false, true],
        perm: Perm::Traversal,
        origin: [5.0, 5.0, 5.0],
        step: 0.5,
        lods: vec![1, 2],
    }
}

/// The 32-bit arithmetic of section 8 at its limits: coefficients and basis
/// values of +-32767, sums of products that wrap, a shift of 0 with means
/// of +-2^30 (the final addition wraps) and a shift of 30 (the rounding
/// addition wraps).
fn wrap() -> Vector {
    let frames = 2;
    const X: i64 = 32767;
    let big = |v: [i64; 6]| Series {
        step: 1,
        predictor: 0,
        lag: 0,
        q: v.to_vec(),
    };
    Vector {
        name: "wrap.dym",
        about: "coefficients and bases of +-32767, wrapping sums, shifts 0 and 30, means of +-2^30",
        frames,
        mesh: Mesh::new(&["C R E"], 0),
        clusters: vec![
            Cluster {
                shift: 0,
                mean: big([1 << 30, -(1 << 30), 1 << 30, -(1 << 30), 12345, 1 << 30]),
                basis: vec![
                    big([X, X, -X, X, 1, X]),
                    big([X, -X, -X, X, 2, X]),
                    big([X, X, -X, -X, 3, X]),
                    big([X, -X, X, X, -4, X]),
                ],
            },
            Cluster {
                shift: 30,
                mean: big([-(1 << 30), 1 << 30, 0, 7, -7, 1 << 29]),
                basis: vec![
                    big([X, -X, X, X, X, -X]),
                    Series {
                        step: 3,
                        predictor: 1,
                        lag: 0,
                        q: vec![10922, -10922, 10922, 10922, 0, -10922],
                    },
                    big([X, X, X, -X, X, -X]),
                ],
            },
        ],
        labels: vec![0, 1, 0, 1],
        coefficients: vec![
            vec![X, X, X, X],
            vec![X, -X, X],
            vec![-X, X, -X, X],
            vec![X, X, X],
        ],
        predicted: vec![true, true, true, true],
        perm: Perm::Traversal,
        origin: [0.0, 0.0, 0.0],
        step: 1.0e-6,
        lods: vec![1, 3],
    }
}

/// 66 components in one cluster over 22 frames: `predicted` flags beyond
/// the first 64, the residual contexts `min(k, 15)` of BASI and
/// `min(k, 23)` of COEF, columns of every width from 1 to 16 bits (rows
/// that cross words when packed), many levels of detail.
fn wide() -> Vector {
    let (frames, n) = (22usize, 66usize);
    let mut rng = Lcg(130);
    let basis = (0..n)
        .map(|k| {
            let w = 1 + (k % 16) as u32;
            let step = if w <= 8 { 1 + (k % 3) as u32 } else { 1 };
            let top = ((1i64 << (w - 1)) - 1).min(32767 / i64::from(step));
            let low = (-(1i64 << (w - 1))).max(-32767 / i64::from(step));
            let mut q: Vec<i64> = (0..3 * frames).map(|_| rng.range(low, top)).collect();
            // The extremes, so that the column takes exactly `w` bits.
            q[k % (3 * frames)] = low;
            q[(k + 7) % (3 * frames)] = top;
            Series {
                step,
                predictor: (k % 5) as u32,
                lag: 0,
                q,
            }
        })
        .collect();
    let mut coef = coefficients(&[0; 4], &[n], 1, 131);
    for (i, c) in coef.iter_mut().enumerate() {
        for (k, x) in c.iter_mut().enumerate() {
            let r = 1i64 << (k % 12);
            *x = Lcg(1000 + 100 * i as u64 + k as u64).range(-r, r);
        }
    }
    Vector {
        name: "wide.dym",
        about: "66 components over 22 frames: predicted flags past 64, contexts 15 and 23, every column width 1..16",
        frames,
        mesh: Mesh::new(&["C R E"], 0),
        clusters: vec![Cluster {
            shift: 16,
            mean: trajectory(frames, 1, 3, 132, 1 << 22),
            basis,
        }],
        labels: vec![],
        coefficients: coef,
        predicted: (0..n).map(|k| k % 3 != 1).collect(),
        perm: Perm::Traversal,
        origin: [-0.5, 0.25, 100.0],
        step: 1.0 / 3.0,
        lods: vec![1, 15, 16, 17, 64, 65, 66, 1000],
    }
}

// ---- connectivity streams for the hostile-input tests -----------------------

/// A connectivity stream of the hostile-input tests: its CONN chunk, the
/// counts to decode it with and, for a stream that must fail, the real
/// triangles decoded before it does.
pub struct Stream {
    /// File name.
    pub name: &'static str,
    /// The CONN chunk.
    pub bytes: Vec<u8>,
    /// The counts it is decoded with.
    pub counts: ConnectivityCounts,
    /// For a stream that must fail: the triangles reported before.
    pub fails_after: Option<u32>,
}

type Triangles = (usize, Vec<[u32; 3]>);

fn tetrahedron() -> Triangles {
    (4, vec![[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]])
}

/// An `nx x ny` quad grid, optionally wrapped in x and / or y.
fn grid(nx: u32, ny: u32, wrap_x: bool, wrap_y: bool) -> Triangles {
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
fn compact(v: usize, f: &[[u32; 3]]) -> Triangles {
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
        f.iter().map(|t| t.map(|x| map[x as usize])).collect(),
    )
}

/// The vertices of the only boundary loop, in boundary order.
fn boundary_loop(f: &[[u32; 3]]) -> Vec<u32> {
    use std::collections::{BTreeMap, BTreeSet};
    let half: BTreeSet<(u32, u32)> = f
        .iter()
        .flat_map(|t| (0..3).map(move |k| (t[k], t[(k + 1) % 3])))
        .collect();
    let next: BTreeMap<u32, u32> = half
        .iter()
        .filter(|&&(a, b)| !half.contains(&(b, a)))
        .copied()
        .collect();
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

/// The connected sum of `a` and `b`, each with one quad removed.
fn connected_sum(a: Triangles, b: Triangles) -> Triangles {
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
    f.extend(fb.iter().map(|t| t.map(|x| map[x as usize])));
    compact(va + vb, &f)
}

/// A 10 x 8 torus with three holes.
fn torus_with_holes() -> Triangles {
    let (v, f) = grid(10, 8, true, true);
    // Remove quads (0,0), (4,3) and (2,6) together with (3,6): three holes.
    let drop = |q: usize| {
        [0usize, 2 * (3 * 10 + 4), 2 * (6 * 10 + 2), 2 * (6 * 10 + 3)].contains(&(q & !1))
    };
    let f = f
        .iter()
        .enumerate()
        .filter(|(q, _)| !drop(*q))
        .map(|(_, t)| *t)
        .collect();
    (v, f)
}

fn combine(parts: &[Triangles]) -> Triangles {
    let mut v = 0u32;
    let mut f = Vec::new();
    for (pv, pf) in parts {
        f.extend(pf.iter().map(|t| t.map(|x| x + v)));
        v += *pv as u32;
    }
    (v as usize, f)
}

/// The CONN chunks the encoder makes of four meshes (captured: the
/// encoder's traversal is not restated here) and a hostile stream.
pub fn streams() -> Vec<Stream> {
    let encoded = |name, (v, f): Triangles| {
        let e = dymesh_encoder::connectivity::encode(v, &f).expect("the encoder codes the mesh");
        Stream {
            name,
            bytes: e.bytes,
            counts: e.counts,
            fails_after: None,
        }
    };
    vec![
        encoded("torus.conn", grid(8, 6, true, true)),
        encoded("grid-5x4.conn", grid(5, 4, false, false)),
        encoded(
            "parts.conn",
            combine(&[tetrahedron(), torus_with_holes(), (2, vec![])]),
        ),
        encoded(
            "double-torus.conn",
            connected_sum(grid(8, 6, true, true), grid(6, 5, true, true)),
        ),
        hostile_walks(),
    ]
}

/// A hostile stream that alternates long splits and merges (quadratic
/// walking without a bound): 5000 `C`, then pairs of an `S` half-way round
/// the loop and an `M` half-way round the loop just split off, written
/// with FORMAT.md's models. The walk budget stops it: the stream records
/// how many triangles come out before.
fn hostile_walks() -> Stream {
    let n = 30_000u32;
    let counts = ConnectivityCounts {
        vertex_count: n,
        triangle_count: n,
        virtual_vertex_count: 0,
        virtual_triangle_count: 0,
        border_elements: 0,
        stack_depth: 0,
    }
    .with_worst_case_scratch();
    let mut enc = RangeEncoder::new();
    let mut m = super::spec::HostileConn::new();
    // A plain model of the current loop (vertex ids from the gate on), to
    // pick tips that are not gate vertices.
    let mut current: Vec<u32> = vec![0, 1, 2];
    for x in 3..5003 {
        m.c(&mut enc);
        let mut next = vec![x];
        next.extend_from_slice(&current[1..]);
        next.push(current[0]);
        current = next;
    }
    let t_all = u64::from(n);
    let budget = t_all * (u64::from(64 - t_all.leading_zeros()) + 16);
    let mut walked = 0u64;
    let mut stop_at = None;
    for pair in 0..1000u32 {
        let len = current.len();
        let mut k = len / 2;
        while current[k] == current[0] || current[k] == current[1] {
            k -= 1;
        }
        m.split_forward(&mut enc, k as u32);
        let x = current[k];
        let mut b = vec![x];
        b.extend_from_slice(&current[1..k]);
        let mut a = vec![current[0]];
        a.extend_from_slice(&current[k..]);
        let mut j = a.len() / 2;
        while a[j] == b[0] || a[j] == b[1] {
            j -= 1;
        }
        m.merge_top_forward(&mut enc, j as u32);
        let mut merged = vec![a[j]];
        merged.extend_from_slice(&b[1..]);
        merged.push(b[0]);
        merged.extend_from_slice(&a[j..]);
        merged.extend_from_slice(&a[..j]);
        if stop_at.is_none() && walked + k as u64 > budget {
            stop_at = Some(5001 + 2 * pair);
        } else if stop_at.is_none() && walked + (k + j) as u64 > budget {
            stop_at = Some(5001 + 2 * pair + 1);
        }
        walked += (k + j) as u64;
        current = merged;
    }
    assert!(walked > 2 * budget, "{walked} {budget}");
    Stream {
        name: "hostile-walks.conn",
        bytes: enc.finish(),
        counts,
        fails_after: stop_at,
    }
}

// ---- hostile files ---------------------------------------------------------

/// A file that must be refused, and the error it must be refused with.
pub struct HostileFile {
    /// File name.
    pub name: &'static str,
    /// Why it exists.
    pub about: &'static str,
    /// The file.
    pub bytes: Vec<u8>,
    /// The error `Decoder::new` must give, as it displays.
    pub error: &'static str,
}

/// The hostile files.
pub fn hostile_files() -> Vec<HostileFile> {
    vec![cluster_sizes_overflowing_32_bits()]
}

/// The sum of the cluster table's basis sizes (times 3F) was accumulated in
/// `usize` and checked only after the loop: on 32-bit targets this table
/// wrapped it to exactly the header's basis size. F = 2^16 frames (3F =
/// 196608 rows), 65 clusters: 64 of 1024 basis vectors and one of 1, so
/// that 3F x sum N_c = 3F x (2^16 + 1) wraps modulo 2^32 to 3F x
/// basis_total with basis_total = 1.
fn cluster_sizes_overflowing_32_bits() -> HostileFile {
    let (frames, clusters, max_basis) = (1u32 << 16, 65u32, 1024u32);
    let mut clus = RangeEncoder::new();
    let (mut sizes, mut shifts) = (UIntModel::new(), UIntModel::new());
    for c in 0..clusters {
        sizes.code(&mut clus, if c + 1 < clusters { max_basis } else { 1 });
        shifts.code(&mut clus, 0);
    }
    let empty = RangeEncoder::new().finish();
    let header = Info {
        vertex_count: clusters,
        triangle_count: 0,
        frame_count: frames,
        cluster_count: clusters,
        basis_total: 1,
        coefficient_count: 0,
        max_basis,
        basis_words: 0,
        connectivity: ConnectivityCounts {
            vertex_count: clusters,
            ..ConnectivityCounts::default()
        },
        grid_origin: [0.0; 3],
        grid_step: 1.0,
        ..Info::default()
    };
    let chunks = [
        empty.clone(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
        clus.finish(),
        empty.clone(),
        empty.clone(),
        empty,
        Vec::new(), // SEGT: not stored (one segment)
    ];
    HostileFile {
        name: "clus-sum-overflow.dym",
        about: "cluster basis sizes whose sum times 3F wraps 32 bits to the header's",
        bytes: write(&header, &chunks),
        error: "corrupt data in chunk CLUS",
    }
}
