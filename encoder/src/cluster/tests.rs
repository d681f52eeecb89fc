use super::*;
use crate::pca::Pca;
use crate::test_util::grid_triangles;

/// PCA coefficients of trajectories (`V x dim`) on at most `max` components.
fn features(traj: &[f64], v: usize, dim: usize, max: usize) -> (Vec<f64>, usize) {
    let pca = Pca::fit(traj, dim, max);
    let d = pca.basis.len();
    let mut f = Vec::with_capacity(v * d);
    for row in traj.chunks_exact(dim) {
        for b in &pca.basis {
            f.push(
                row.iter()
                    .zip(&pca.mean)
                    .zip(b)
                    .map(|((x, m), b)| (x - m) * b)
                    .sum(),
            );
        }
    }
    (f, d)
}

/// A 20 x 10 grid, left half translating, right half rotating about its
/// centre; returns (trajectories, triangles, truth, frames).
struct Halves {
    v: usize,
    frames: usize,
    traj: Vec<f64>,
    tris: Vec<[u32; 3]>,
    truth: Vec<u32>,
    feat: Vec<f64>,
    dim: usize,
}

fn halves_with(extra_isolated: bool) -> Halves {
    let (nx, ny, frames) = (20usize, 10usize, 24usize);
    let mut v = nx * ny;
    let mut traj = Vec::new();
    let mut truth = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let (x, y) = (i as f64, j as f64);
            let right = i >= nx / 2;
            truth.push(right as u32);
            for f in 0..frames {
                let t = f as f64 / (frames - 1) as f64;
                let p = if right {
                    let (cx, cy) = (14.5, 4.5);
                    let a = t * std::f64::consts::FRAC_PI_2;
                    let (s, c) = a.sin_cos();
                    [
                        cx + c * (x - cx) - s * (y - cy),
                        cy + s * (x - cx) + c * (y - cy),
                        0.0,
                    ]
                } else {
                    [x - 6.0 * t, y + 2.0 * t, 5.0 * t]
                };
                traj.extend_from_slice(&p);
            }
        }
    }
    if extra_isolated {
        // An isolated vertex moving like the right half's vertex (15, 5).
        let src = 5 * nx + 15;
        let row = traj[src * frames * 3..(src + 1) * frames * 3].to_vec();
        traj.extend_from_slice(&row);
        truth.push(1);
        v += 1;
    }
    let (feat, dim) = features(&traj, v, frames * 3, 16);
    Halves {
        v,
        frames,
        traj,
        tris: grid_triangles(nx, ny, 0),
        truth,
        feat,
        dim,
    }
}

fn halves() -> Halves {
    halves_with(false)
}

impl Halves {
    fn input(&self) -> ClusterInput<'_> {
        ClusterInput {
            vertex_count: self.v,
            frames: self.frames,
            trajectories: &self.traj,
            features: &self.feat,
            feature_dim: self.dim,
            triangles: &self.tris,
        }
    }
}

/// Labels are `0..K'`, contiguous, `K' <= k`, one per vertex.
fn check_valid(labels: &[u32], v: usize, k: usize) -> usize {
    assert_eq!(labels.len(), v);
    let kk = labels.iter().map(|&l| l as usize + 1).max().unwrap_or(0);
    assert!(kk >= 1 || v == 0);
    assert!(kk <= k.max(1), "{kk} clusters > {k}");
    let mut seen = vec![false; kk];
    let mut next = 0;
    for &l in labels {
        let l = l as usize;
        if !seen[l] {
            assert_eq!(l, next, "labels not in order of first appearance");
            seen[l] = true;
            next += 1;
        }
    }
    kk
}

/// Fraction of vertices agreeing with a two-class truth, best of both
/// relabellings.
fn agreement(labels: &[u32], truth: &[u32]) -> f64 {
    let same = labels.iter().zip(truth).filter(|(a, b)| a == b).count();
    let n = labels.len();
    let swapped = labels
        .iter()
        .zip(truth)
        .filter(|(a, b)| **a == 1 - **b)
        .count();
    same.max(swapped) as f64 / n as f64
}

#[test]
fn names_round_trip() {
    for m in Method::ALL {
        assert_eq!(Method::parse(m.name()), Some(m));
    }
    assert_eq!(Method::parse("KMEANS-L2"), Some(Method::KMeansL2));
    assert_eq!(Method::parse("nope"), None);
    assert_eq!(ClusterOptions::default().method, Method::KMeansL1);
    assert_eq!(ClusterOptions::default().norm(), 1.0);
    assert_eq!(ClusterOptions::for_method(Method::KMeansL2).norm(), 2.0);
}

#[test]
fn every_method_gives_valid_labels() {
    let h = halves();
    for m in Method::ALL {
        for k in [1, 2, 5, 12] {
            let opts = ClusterOptions {
                clusters: k,
                ..ClusterOptions::for_method(m)
            };
            let l = cluster(&h.input(), &opts);
            check_valid(&l, h.v, k);
        }
    }
}

#[test]
fn methods_separate_the_halves() {
    let h = halves();
    for m in [
        Method::KMeansL1,
        Method::KMeansL2,
        Method::Facility,
        Method::EdgeCollapse,
    ] {
        let opts = ClusterOptions {
            clusters: 2,
            ..ClusterOptions::for_method(m)
        };
        let l = cluster(&h.input(), &opts);
        assert_eq!(check_valid(&l, h.v, 2), 2, "{m}");
        let a = agreement(&l, &h.truth);
        println!("{m}: agreement {a}");
        assert!(a > 0.95, "{m}: agreement {a}");
    }
}

#[test]
fn general_lp_kmeans_separates_the_halves() {
    let h = halves();
    for p in [1.5, 3.0] {
        let opts = ClusterOptions {
            clusters: 2,
            distance_norm: p,
            ..ClusterOptions::default()
        };
        let l = cluster(&h.input(), &opts);
        assert!(agreement(&l, &h.truth) > 0.95, "p = {p}");
    }
}

#[test]
fn deterministic_across_runs_and_thread_counts() {
    let h = halves();
    for m in Method::ALL {
        let opts = ClusterOptions {
            clusters: 5,
            seed: 7,
            ..ClusterOptions::for_method(m)
        };
        let a = cluster(&h.input(), &opts);
        let b = cluster(&h.input(), &opts);
        assert_eq!(a, b, "{m}");
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let c = pool.install(|| cluster(&h.input(), &opts));
            assert_eq!(a, c, "{m} with {threads} threads");
        }
    }
}

#[test]
fn random_depends_on_seed_and_covers_components() {
    let h = halves();
    let run = |seed| {
        cluster(
            &h.input(),
            &ClusterOptions {
                clusters: 6,
                seed,
                small_part: 0,
                ..ClusterOptions::for_method(Method::Random)
            },
        )
    };
    let (a, b) = (run(1), run(2));
    assert_ne!(a, b);
    // Grown clusters are connected: every cluster is one part.
    for l in [a, b] {
        let k = check_valid(&l, h.v, 6);
        assert!(k >= 2);
        let mut r = l.clone();
        repair(&mut r, h.v, &h.tris, 0);
        assert_eq!(r, l);
    }
}

#[test]
fn degenerate_inputs_do_not_panic() {
    let traj = [1.0, 2.0, 3.0, 1.5, 2.5, 3.5];
    let feat = [0.5];
    for m in Method::ALL {
        for k in [0, 1, 3] {
            let opts = ClusterOptions {
                clusters: k,
                ..ClusterOptions::for_method(m)
            };
            // V = 1, T = 0.
            let one = ClusterInput {
                vertex_count: 1,
                frames: 2,
                trajectories: &traj,
                features: &feat,
                feature_dim: 1,
                triangles: &[],
            };
            assert_eq!(cluster(&one, &opts), vec![0]);
            // V = 0.
            let none = ClusterInput {
                vertex_count: 0,
                frames: 0,
                trajectories: &[],
                features: &[],
                feature_dim: 0,
                triangles: &[],
            };
            assert!(cluster(&none, &opts).is_empty());
            // No features, no trajectories, out-of-range triangle.
            let bare = ClusterInput {
                vertex_count: 4,
                frames: 3,
                trajectories: &[],
                features: &[],
                feature_dim: 5,
                triangles: &[[0, 1, 2], [1, 2, 9], [2, 2, 3]],
            };
            let l = cluster(&bare, &opts);
            check_valid(&l, 4, k.max(1));
            // Coincident vertices, K > V.
            let twins = ClusterInput {
                vertex_count: 3,
                frames: 1,
                trajectories: &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
                features: &[0.0, 0.0, 0.0],
                feature_dim: 1,
                triangles: &[[0, 1, 2]],
            };
            let l = cluster(&twins, &opts);
            check_valid(&l, 3, k.max(1));
        }
    }
}

#[test]
fn isolated_vertex_joins_the_nearest_cluster_in_feature_space() {
    let h = halves_with(true);
    for m in [Method::KMeansL1, Method::EdgeCollapse, Method::Random] {
        let l = cluster(
            &h.input(),
            &ClusterOptions {
                clusters: 2,
                ..ClusterOptions::for_method(m)
            },
        );
        check_valid(&l, h.v, 2);
        let iso = h.v - 1;
        if m != Method::Random {
            // Same label as the vertex it copies.
            assert_eq!(l[iso], l[5 * 20 + 15], "{m}");
        }
    }
}

// ---- repair ----

/// A `n x n` grid, all label 0, with `ones` labelled 1.
fn grid_labels(n: usize, ones: &[(usize, usize)]) -> (Vec<u32>, Vec<[u32; 3]>) {
    let mut l = vec![0u32; n * n];
    for &(i, j) in ones {
        l[j * n + i] = 1;
    }
    (l, grid_triangles(n, n, 0))
}

#[test]
fn repair_drowns_a_two_vertex_part() {
    let (mut l, t) = grid_labels(6, &[(2, 2), (3, 2)]);
    repair(&mut l, 36, &t, 10);
    assert!(l.iter().all(|&x| x == 0));
    // Even with a threshold of 0 (fewer than 3 vertices always drown).
    let (mut l, t) = grid_labels(6, &[(2, 2), (3, 2)]);
    repair(&mut l, 36, &t, 0);
    assert!(l.iter().all(|&x| x == 0));
}

#[test]
fn repair_drowns_a_single_vertex() {
    let (mut l, t) = grid_labels(5, &[(2, 2)]);
    repair(&mut l, 25, &t, 0);
    assert!(l.iter().all(|&x| x == 0));
}

#[test]
fn repair_drowns_into_the_majority_and_ties_to_the_smallest_label() {
    // 1 x 5 strip of vertices 0..5 (two rows), labels: part {2,7} with
    // label 9 has neighbours labelled 5 (left) and 3 (right).
    let nx = 5;
    let t = grid_triangles(nx, 2, 0);
    let mut l = vec![5, 5, 9, 3, 3, 5, 5, 9, 3, 3];
    repair(&mut l, 10, &t, 0);
    // Both sides tie at 2-3 neighbours; count them: left neighbours of
    // {2, 7}: 1, 6 (and 1's diagonal); right: 3, 8.
    let mut counts = std::collections::BTreeMap::new();
    for v in [2usize, 7] {
        for w in Adjacency::new(10, &t).of(v) {
            let lab = [5, 5, 9, 3, 3, 5, 5, 9, 3, 3][*w as usize];
            if lab != 9 {
                counts
                    .entry(lab)
                    .or_insert(std::collections::BTreeSet::new())
                    .insert(*w);
            }
        }
    }
    let best = counts
        .iter()
        .max_by(|a, b| a.1.len().cmp(&b.1.len()).then(b.0.cmp(a.0)))
        .map(|(lab, _)| *lab)
        .unwrap();
    // The drowned part took `best`; the result is relabelled, so compare
    // with the vertex that had that label.
    let witness = if best == 5 { 0 } else { 4 };
    assert_eq!(l[2], l[witness]);
    assert_eq!(l[7], l[witness]);
    assert_eq!(best, 3, "a 2-2 tie goes to the smaller label");
    assert_eq!(l.iter().max(), Some(&1));
}

#[test]
fn repair_keeps_a_large_split_cluster() {
    // 20 x 10 grid: columns 0..5 and 15..20 label 0, middle label 1.
    let (nx, ny) = (20, 10);
    let t = grid_triangles(nx, ny, 0);
    let mut l: Vec<u32> = (0..nx * ny)
        .map(|v| u32::from((5..15).contains(&(v % nx))))
        .collect();
    let before = l.clone();
    repair(&mut l, nx * ny, &t, 10);
    assert_eq!(l, before);
    assert_eq!(l[0], l[19]);
    assert_ne!(l[0], l[10]);
}

#[test]
fn repair_keeps_a_cluster_spanning_several_components() {
    // Grid A (4x4, label 0), grid B (3x3, label 0), grid C (3x3, label 1):
    // all separate; B and C are small but have no other-label neighbour.
    let mut t = grid_triangles(4, 4, 0);
    t.extend(grid_triangles(3, 3, 16));
    t.extend(grid_triangles(3, 3, 25));
    let mut l = vec![0u32; 34];
    for x in &mut l[25..] {
        *x = 1;
    }
    let before = l.clone();
    repair(&mut l, 34, &t, 10);
    assert_eq!(l, before);
    // Relabelling follows first appearance.
    let mut l2: Vec<u32> = before.iter().map(|&x| 7 - 3 * x).collect();
    repair(&mut l2, 34, &t, 10);
    assert_eq!(l2, before);
}

#[test]
fn repair_respects_the_small_part_threshold() {
    // A 2 x 4 block (8 vertices) inside a 10 x 10 grid.
    let ones: Vec<(usize, usize)> = (3..7).flat_map(|i| [(i, 4), (i, 5)]).collect();
    let (l0, t) = grid_labels(10, &ones);
    let mut l = l0.clone();
    repair(&mut l, 100, &t, 10);
    assert!(l.iter().all(|&x| x == 0), "part of 8 drowned at 10");
    let mut l = l0.clone();
    repair(&mut l, 100, &t, 5);
    assert_eq!(l, l0, "part of 8 kept at 5");
    let mut l = l0.clone();
    repair(&mut l, 100, &t, 8);
    assert!(l.iter().all(|&x| x == 0), "at most small_part: drowned");
}

#[test]
fn repair_handles_isolated_vertices() {
    // 4x4 grid (labels 0 and 2 in halves) plus isolated vertices 16 (label
    // 2: kept), 17 (label 5: unique, joins the first connected vertex's).
    let t = grid_triangles(4, 4, 0);
    let mut l: Vec<u32> = (0..16).map(|v| if v % 4 < 2 { 0 } else { 2 }).collect();
    l.extend([2, 5]);
    repair(&mut l, 18, &t, 3);
    assert_eq!(l[16], l[3]);
    assert_eq!(l[17], l[0]);
    assert_eq!(check_valid(&l, 18, 2), 2);
    // Every vertex isolated: labels kept, relabelled.
    let mut l = vec![4, 4, 1];
    repair(&mut l, 3, &[], 10);
    assert_eq!(l, vec![0, 0, 1]);
    // Wrong length: resized.
    let mut l = vec![3];
    repair(&mut l, 3, &[[0, 1, 2]], 10);
    assert_eq!(l, vec![0, 0, 0]);
}

#[test]
fn repair_is_idempotent_on_cluster_output() {
    let h = halves();
    for m in Method::ALL {
        let opts = ClusterOptions {
            clusters: 7,
            ..ClusterOptions::for_method(m)
        };
        let l = cluster(&h.input(), &opts);
        let mut r = l.clone();
        repair(&mut r, h.v, &h.tris, opts.small_part);
        assert_eq!(r, l, "{m}");
    }
}

#[test]
fn merge_to_count_merges_smallest_into_nearest() {
    let feat = [0.0, 0.1, 10.0, 10.1, 10.2, 5.0];
    let pts = Points::new(&feat, 6, 1);
    let mut l = vec![0, 0, 1, 1, 1, 2];
    merge_to_count(&mut l, 2, &pts);
    // Cluster 2 (mean 5) is nearer to cluster 0 (mean 0.05)? No: 5 - 0.05 =
    // 4.95 < 10.1 - 5 = 5.1, so it joins cluster 0.
    assert_eq!(l, vec![0, 0, 1, 1, 1, 0]);
}

// ---- corpus ----

#[test]
fn corpus_chicken_every_method() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/data");
    let obj = std::path::Path::new(dir).join("chicken.obj");
    let pc2 = std::path::Path::new(dir).join("chicken.pc2");
    if !obj.exists() || !pc2.exists() {
        println!("skipped: shared data not found");
        return;
    }
    let anim = crate::io::load_animation(&[obj, pc2]).expect("chicken loads");
    let (v, f) = (anim.vertex_count, anim.frame_count);
    let mut traj = vec![0.0f64; v * 3 * f];
    for fr in 0..f {
        for i in 0..v {
            let p = anim.position(fr, i);
            for a in 0..3 {
                traj[i * 3 * f + fr * 3 + a] = p[a] as f64;
            }
        }
    }
    let t0 = std::time::Instant::now();
    let (feat, dim) = features(&traj, v, 3 * f, 32);
    println!(
        "chicken: V={v} F={f} T={} features D={dim} in {:.2?}",
        anim.triangles.len(),
        t0.elapsed()
    );
    let input = ClusterInput {
        vertex_count: v,
        frames: f,
        trajectories: &traj,
        features: &feat,
        feature_dim: dim,
        triangles: &anim.triangles,
    };
    for m in Method::ALL {
        let opts = ClusterOptions {
            clusters: 8,
            ..ClusterOptions::for_method(m)
        };
        let t = std::time::Instant::now();
        let l = cluster(&input, &opts);
        let el = t.elapsed();
        let k = check_valid(&l, v, 8);
        let mut sizes = vec![0usize; k];
        for &x in &l {
            sizes[x as usize] += 1;
        }
        println!(
            "chicken {:>18}: {:.3?} K'={k} sizes {:?}",
            m.name(),
            el,
            sizes
        );
        let mut r = l.clone();
        repair(&mut r, v, &anim.triangles, opts.small_part);
        assert_eq!(r, l, "{m}: repair is stable");
    }
}

/// A ~100k-vertex run of every method (validity only; prints times). Run
/// with `cargo test --release -p dymesh-encoder large_mesh -- --ignored
/// --nocapture`.
#[test]
#[ignore]
fn large_mesh_all_methods() {
    let (nx, ny, frames, dim) = (316usize, 316usize, 40usize, 24usize);
    let v = nx * ny;
    let tris = grid_triangles(nx, ny, 0);
    let mut traj = Vec::with_capacity(v * frames * 3);
    let mut feat = Vec::with_capacity(v * dim);
    for j in 0..ny {
        for i in 0..nx {
            let (x, y) = (i as f64 / nx as f64, j as f64 / ny as f64);
            for f in 0..frames {
                let t = f as f64 / frames as f64;
                let w = (3.0 * x + t).sin() * (2.0 * y - t).cos();
                traj.extend_from_slice(&[x + 0.1 * w, y, 0.2 * w * t]);
            }
            for d in 0..dim {
                let s = 1.0 / (1 + d) as f64;
                feat.push(s * ((d + 1) as f64 * x + (d as f64 * 0.7) * y).sin());
            }
        }
    }
    let input = ClusterInput {
        vertex_count: v,
        frames,
        trajectories: &traj,
        features: &feat,
        feature_dim: dim,
        triangles: &tris,
    };
    for m in Method::ALL {
        let t = std::time::Instant::now();
        let l = cluster(
            &input,
            &ClusterOptions {
                clusters: 10,
                ..ClusterOptions::for_method(m)
            },
        );
        let k = check_valid(&l, v, 10);
        println!("V={v} {:>18}: {:.3?} K'={k}", m.name(), t.elapsed());
    }
}

#[test]
fn a_bounded_distance_is_the_full_one_or_over_the_bound() {
    use super::distance::{lp_pow, lp_pow_within};
    let a: Vec<f64> = (0..37)
        .map(|i| ((i * 7919) % 101) as f64 / 13.0 - 3.0)
        .collect();
    let b: Vec<f64> = (0..37)
        .map(|i| ((i * 104_729) % 97) as f64 / 11.0 - 4.0)
        .collect();
    for p in [1.0, 1.5, 2.0, 3.0] {
        let full = lp_pow(&a, &b, p);
        for bound in [
            0.0,
            full * 0.25,
            full * 0.999,
            full,
            full * 1.001,
            f64::INFINITY,
        ] {
            match lp_pow_within(&a, &b, p, bound) {
                Some(d) => {
                    assert!(full <= bound, "p {p}: {full} given over {bound}");
                    assert_eq!(d.to_bits(), full.to_bits(), "p {p}");
                }
                None => assert!(full > bound, "p {p}: {full} refused under {bound}"),
            }
        }
    }
}

#[test]
fn the_bounded_assignment_is_the_full_one() {
    // Every distance summed in full, ties to the smallest cluster: what
    // the assignment, which starts from the current label and stops
    // distances over the best, must reproduce.
    use super::distance::lp_pow;
    let (n, dim) = (300, 7);
    let data: Vec<f64> = (0..n * dim)
        .map(|i| (((i * 2_654_435_761usize) >> 7) % 50) as f64 / 10.0)
        .collect();
    let points = input::Points {
        data: std::borrow::Cow::Borrowed(&data[..]),
        n,
        dim,
    };
    for p in [1.0, 2.0, 1.5] {
        for k in [1, 4, 9] {
            // Centres on points (exact ties with those points' neighbours
            // happen: the values are on a coarse grid).
            let centres: Vec<f64> = (0..k)
                .flat_map(|c| data[(c * 31 % n) * dim..][..dim].to_vec())
                .collect();
            for start in [u32::MAX, 0, 3] {
                let mut labels: Vec<u32> = (0..n as u32)
                    .map(|v| {
                        if start == u32::MAX {
                            start
                        } else {
                            (v + start) % k as u32
                        }
                    })
                    .collect();
                kmeans::assign(&points, &centres, k, p, &mut labels);
                for v in 0..n {
                    let x = &data[v * dim..(v + 1) * dim];
                    let mut best = (f64::INFINITY, 0u32);
                    for c in 0..k {
                        let d = lp_pow(x, &centres[c * dim..(c + 1) * dim], p);
                        if d < best.0 {
                            best = (d, c as u32);
                        }
                    }
                    assert_eq!(labels[v], best.1, "p {p}, k {k}, start {start}, vertex {v}");
                }
            }
        }
    }
}

#[test]
fn pruned_kmeans_gives_the_labels_of_searching_every_vertex() {
    // Clumps of points (so that the bounds prune) and coarse values (so
    // that exact ties happen), L1 and L2 (pruned) and L1.5 (not).
    for (n, dim, seed) in [(500, 6, 1usize), (2000, 24, 2), (300, 3, 3)] {
        let mut rng = super::rng::SplitMix64::new(seed as u64);
        let mut uniform = move || rng.below(1 << 20) as f64 / (1 << 20) as f64;
        let clumps: Vec<f64> = (0..8 * dim).map(|_| uniform() * 20.0).collect();
        let data: Vec<f64> = (0..n)
            .flat_map(|i| {
                let c = i * 7 % 8;
                let noise: Vec<f64> = (0..dim).map(|_| (uniform() * 8.0).round() / 2.0).collect();
                (0..dim)
                    .map(|j| clumps[c * dim + j] + noise[j])
                    .collect::<Vec<_>>()
            })
            .collect();
        let points = input::Points::new(&data, n, dim);
        for p in [1.0, 2.0, 1.5] {
            for k in [1, 2, 5, 12, 40] {
                let pruned = kmeans::kmeans_with(&points, k, p, true);
                let searched = kmeans::kmeans_with(&points, k, p, false);
                assert_eq!(pruned, searched, "n {n}, dim {dim}, p {p}, k {k}");
                assert_eq!(kmeans::kmeans(&points, k, p), pruned);
            }
        }
    }
}
