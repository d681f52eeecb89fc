//! The rate control never lies (issue 12, point 4): every file `encode`
//! returns, decoded by the decoder crate and measured here (independently
//! of the encoder's own metrics), is within the target it was given; every
//! refusal is the typed "unreachable" error, and the change of options it
//! suggests does reach the target.
//!
//! - `morph_stress_collapse_*`: a generated MorphStressTest-like animation
//!   (a board with eight large sparse morph targets and four near-empty
//!   ones, 1e-3 to 1e-6 of its size), which `--clusters 1 --error 0.003`
//!   used to collapse into a blob (KG 99 %, exit 0).
//! - `adversarial_animations_*`: a seeded generator of animations at
//!   scales from 1e-6 to 1e6, static, with one moving vertex, of 1 and 2
//!   frames, with repeated frames, with near-degenerate bases, far from the
//!   origin, at random `--kg` and `--error` targets.

use dymesh_decoder::{Decoder, Info};
use dymesh_encoder::error::{Change, Unreachable};
use dymesh_encoder::{encode, Animation, ClusterCount, EncodeError, Options, Target};

// ---------------------------------------------------------------------------
// Independent measures (FORMAT.md / thesis eq. 2.54 and eq. 3.6), in f64 on
// the decoded f32 positions.

/// Every frame of a file, decoded by the decoder crate, frame-major.
fn decode(bytes: &[u8]) -> Vec<f32> {
    let info = Info::parse(bytes).expect("a valid header");
    let mut work = vec![0i32; info.work_words()];
    let dec = Decoder::new(bytes, &mut work).expect("decodes");
    let v = info.vertex_count as usize;
    let mut out = Vec::with_capacity(v * 3 * info.frame_count as usize);
    let mut frame = vec![[0f32; 3]; v];
    for f in 0..info.frame_count {
        dec.decode_frame_f32(f, &mut frame).expect("frame decodes");
        out.extend(frame.iter().flatten());
    }
    out
}

/// KG error in percent: `100 ||B - B~|| / ||B - E(B)||`, `E(B)` each
/// vertex replaced by its frame's centroid. 0 for an exact file.
fn kg_percent(a: &Animation, decoded: &[f32]) -> f64 {
    let v = a.vertex_count;
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for f in 0..a.frame_count {
        let frame = &a.positions[f * v * 3..(f + 1) * v * 3];
        let mut c = [0.0f64; 3];
        for p in frame.chunks_exact(3) {
            for k in 0..3 {
                c[k] += f64::from(p[k]) / v as f64;
            }
        }
        for (i, p) in frame.chunks_exact(3).enumerate() {
            for k in 0..3 {
                let x = f64::from(p[k]);
                let d = x - f64::from(decoded[(f * v + i) * 3 + k]);
                num += d * d;
                den += (x - c[k]) * (x - c[k]);
            }
        }
    }
    if num == 0.0 {
        0.0
    } else {
        100.0 * num.sqrt() / den.sqrt()
    }
}

/// Mean absolute coordinate error over the average length of the distinct
/// edges over all frames (thesis eq. 3.6 on the decoded file).
fn edge_error(a: &Animation, decoded: &[f32]) -> f64 {
    let abs: f64 = a
        .positions
        .iter()
        .zip(decoded)
        .map(|(x, y)| (f64::from(*x) - f64::from(*y)).abs())
        .sum();
    if abs == 0.0 {
        return 0.0;
    }
    let mut edges: Vec<(u32, u32)> = a
        .triangles
        .iter()
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .map(|(x, y)| (x.min(y), x.max(y)))
        .collect();
    edges.sort_unstable();
    edges.dedup();
    let v = a.vertex_count;
    let mut length = 0.0;
    for f in 0..a.frame_count {
        for &(x, y) in &edges {
            let p = |i: u32| &a.positions[(f * v + i as usize) * 3..][..3];
            let (p, q) = (p(x), p(y));
            length += (0..3)
                .map(|k| (f64::from(p[k]) - f64::from(q[k])).powi(2))
                .sum::<f64>()
                .sqrt();
        }
    }
    let average = length / (edges.len() * a.frame_count) as f64;
    abs / a.positions.len() as f64 / average
}

/// The target's figure of a decoded file, measured here.
fn measured(a: &Animation, bytes: &[u8], target: Target) -> f64 {
    let decoded = decode(bytes);
    assert_eq!(decoded.len(), a.positions.len());
    match target {
        Target::Kg(_) => kg_percent(a, &decoded),
        Target::ErrorBound(_) => edge_error(a, &decoded),
    }
}

/// Encodes, and checks what comes back: a file within the target (by the
/// measures above, which must also agree with the figures the encoder
/// reports), or the unreachable error whose suggestion, applied, gives a
/// file within the target. Returns the refusal, if it was one.
fn encode_honestly(a: &Animation, opts: &Options, what: &str) -> Option<Unreachable> {
    let t = opts.target;
    match encode(a, opts) {
        Ok(e) => {
            let m = measured(a, &e.bytes, t);
            assert!(m <= t.limit(), "{what}: {t:?} but the file measures {m}");
            let reported = match t {
                Target::Kg(_) => e.kg,
                Target::ErrorBound(_) => e.edge_error,
            };
            assert!(
                (m - reported).abs() <= 1e-6 * m.max(1e-12) + 1e-12,
                "{what}: reported {reported}, measured {m}"
            );
            None
        }
        Err(EncodeError::Unreachable(u)) => {
            assert_eq!(u.target, t);
            if let Some(c) = &u.closest {
                assert!(c.error(t) > t.limit(), "{what}: closest {c:?} meets {t:?}?");
            }
            if let Some(s) = &u.suggestion {
                let mut o = opts.clone();
                for c in &s.changes {
                    match *c {
                        Change::GridBits(b) => o.grid_bits = b,
                        Change::Clusters(k) => o.clusters = k,
                        Change::BasisSize(n) => o.basis_size = n,
                    }
                }
                let e = encode(a, &o)
                    .unwrap_or_else(|e| panic!("{what}: the suggestion {s:?} fails: {e}"));
                let m = measured(a, &e.bytes, t);
                assert!(m <= t.limit(), "{what}: suggestion {s:?} measures {m}");
            }
            Some(*u)
        }
        Err(e) => panic!("{what}: {e}"),
    }
}

// ---------------------------------------------------------------------------
// Generators.

/// xorshift64*: a small seeded generator (the cases are the same on every
/// machine and every run).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    /// Log-uniform in [lo, hi].
    fn log(&mut self, lo: f64, hi: f64) -> f64 {
        (self.range(lo.ln(), hi.ln())).exp()
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// A grid of `nx x ny` vertices, two triangles per cell.
fn grid_triangles(nx: usize, ny: usize) -> Vec<[u32; 3]> {
    let mut t = Vec::new();
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let a = (j * nx + i) as u32;
            let b = a + 1;
            let c = a + nx as u32;
            let d = c + 1;
            t.push([a, b, d]);
            t.push([a, d, c]);
        }
    }
    t
}

fn animation(
    nx: usize,
    ny: usize,
    frames: usize,
    position: impl Fn(usize, usize, usize) -> [f64; 3],
) -> Animation {
    let v = nx * ny;
    let mut positions = Vec::with_capacity(v * frames * 3);
    for f in 0..frames {
        for j in 0..ny {
            for i in 0..nx {
                positions.extend(position(f, i, j).map(|x| x as f32));
            }
        }
    }
    Animation {
        vertex_count: v,
        frame_count: frames,
        positions,
        triangles: grid_triangles(nx, ny),
        ..Animation::default()
    }
}

/// Like Khronos MorphStressTest (and `tests/fixtures/morph-stress.*`): a
/// 4 x 2.5 m board of 40 x 25 vertices with 12 sparse morph targets, 8
/// bumps of 0.28 to 1.37 m and 4 near-empty ones (4e-3 to 4e-6 m), switched
/// on and off in turn over 61 frames, the first two faint ones riding on
/// the curves of the first two bumps, and all bumps up together at the end.
fn morph_stress() -> Animation {
    let (nx, ny, frames) = (40, 25, 61);
    // (centre x, centre z, radius, height) of each target, metres.
    let targets: [(f64, f64, f64, f64); 12] = [
        (0.6, 0.6, 0.45, 0.9),
        (1.6, 1.8, 0.4, 0.6),
        (2.8, 0.7, 0.32, 1.37),
        (3.4, 1.9, 0.35, 0.283),
        (1.2, 1.3, 0.34, 0.894),
        (2.2, 1.2, 0.5, 0.5),
        (3.0, 1.6, 0.5, 1.18),
        (0.5, 2.0, 0.38, 0.3),
        (0.7, 0.5, 0.3, 4e-3),
        (1.5, 1.7, 0.3, 4e-4),
        (2.6, 2.0, 0.3, 4e-5),
        (3.6, 0.5, 0.3, 4e-6),
    ];
    let ramp = |key: f64, start: f64| -> f64 {
        if key <= start || key >= start + 9.0 {
            0.0
        } else if key < start + 3.0 {
            (key - start) / 3.0
        } else if key <= start + 6.0 {
            1.0
        } else {
            (start + 9.0 - key) / 3.0
        }
    };
    let weight = |k: usize, f: usize| -> f64 {
        let key = f as f64;
        // The first two faint targets follow the first two bumps' curves.
        let own = if k == 8 || k == 9 { k - 8 } else { k };
        let w = ramp(key, 2.0 + 4.0 * own as f64);
        if own < 8 {
            w.max(((key - 52.0) / 8.0).clamp(0.0, 1.0))
        } else {
            w
        }
    };
    animation(nx, ny, frames, |f, i, j| {
        let x = 4.0 * i as f64 / (nx - 1) as f64;
        let z = 2.5 * j as f64 / (ny - 1) as f64;
        let mut y = 0.0;
        for (k, &(cx, cz, r, h)) in targets.iter().enumerate() {
            let d2 = ((x - cx).powi(2) + (z - cz).powi(2)) / (r * r);
            // Sparse: exactly zero outside the radius.
            if d2 < 1.0 {
                y += weight(k, f) * h * (1.0 - d2).powi(2);
            }
        }
        [x - 1.5, 0.2 + y, z - 3.0]
    })
}

// ---------------------------------------------------------------------------
// The MorphStressTest collapse.

#[test]
fn morph_stress_collapse_one_cluster_error_bound() {
    let a = morph_stress();
    let opts = Options {
        target: Target::ErrorBound(0.003),
        clusters: ClusterCount::Fixed(1),
        ..Options::default()
    };
    let refused = encode_honestly(&a, &opts, "--clusters 1 --error 0.003");
    assert!(refused.is_none(), "{refused:?}");
    // The board keeps its bumps: a KG error far from the 99 % of the collapse.
    let e = encode(&a, &opts).unwrap();
    assert!(e.kg < 1.0, "KG {} %", e.kg);
}

#[test]
fn morph_stress_collapse_defaults() {
    let a = morph_stress();
    for opts in [
        Options::default(),
        Options {
            target: Target::ErrorBound(0.003),
            ..Options::default()
        },
        Options {
            target: Target::ErrorBound(1e-5),
            clusters: ClusterCount::Fixed(1),
            ..Options::default()
        },
    ] {
        let what = format!("{:?} {:?}", opts.target, opts.clusters);
        // A 20-bit grid is far finer than these targets: a refusal is a bug,
        // except for 1e-5 edge lengths, which is near the grid (its
        // suggestion is then checked).
        let refused = encode_honestly(&a, &opts, &what);
        if opts.target != Target::ErrorBound(1e-5) {
            assert!(refused.is_none(), "{what}: {refused:?}");
        }
    }
}

// ---------------------------------------------------------------------------
// The property test.

/// The kinds of adversarial animation generated, in turn.
const KINDS: [&str; 9] = [
    "a waving sheet",
    "static frames",
    "one moving vertex",
    "one frame",
    "two frames",
    "repeated frames",
    "near-degenerate basis",
    "far from the origin",
    "morph targets",
];

/// One adversarial animation of kind `kind` (an index into [`KINDS`]).
fn adversarial(kind: usize, rng: &mut Rng) -> Animation {
    // Mostly small (many cases), one in eight larger.
    let big = rng.below(8) == 0;
    let nx = 3 + rng.below(if big { 30 } else { 10 });
    let ny = 3 + rng.below(if big { 30 } else { 10 });
    let mut frames = 2 + rng.below(if big { 80 } else { 30 });
    let scale = rng.log(1e-6, 1e6);
    let offset = [
        rng.range(-3.0, 3.0),
        rng.range(-3.0, 3.0),
        rng.range(-3.0, 3.0),
    ]
    .map(|o| o * scale);
    let (w1, w2) = (rng.range(0.2, 1.5), rng.range(0.2, 2.5));
    let amp = rng.range(0.05, 0.5);
    let mover = rng.below(nx * ny);
    let faint: Vec<f64> = (0..4).map(|k| 10f64.powi(-3 - 3 * k)).collect();
    match kind {
        3 => frames = 1,
        4 => frames = 2,
        _ => {}
    }
    let wave = move |f: usize, i: usize, j: usize| -> [f64; 3] {
        let (x, z) = (i as f64 / nx as f64, j as f64 / ny as f64);
        let t = f as f64 / 10.0;
        [
            x,
            amp * (w1 * x * 6.0 + t).sin() * (w2 * z * 4.0 - t).cos(),
            z,
        ]
    };
    let base = move |i: usize, j: usize| -> [f64; 3] {
        [
            i as f64 / nx as f64,
            0.1 * ((i * 7 + j * 3) % 5) as f64 / 5.0,
            j as f64 / ny as f64,
        ]
    };
    let shape: Box<dyn Fn(usize, usize, usize) -> [f64; 3]> = match kind {
        1 => Box::new(move |_, i, j| wave(3, i, j)),
        2 => Box::new(move |f, i, j| {
            let mut p = base(i, j);
            if j * nx + i == mover {
                p[1] += 0.8 * (f as f64 * 0.4).sin();
            }
            p
        }),
        5 => Box::new(move |f, i, j| wave(f / 3, i, j)),
        6 => Box::new(move |f, i, j| {
            // One strong motion and motions of 1e-3, 1e-6, 1e-9 and 1e-12
            // of it: eigenvalues down to 1e-24 of the first.
            let mut p = base(i, j);
            let t = f as f64 * 0.3;
            p[1] += 0.5 * (t + i as f64).sin();
            for (k, a) in faint.iter().enumerate() {
                p[(k % 3 + 1) % 3] += a * ((k + 2) as f64 * t + j as f64).cos();
            }
            p
        }),
        7 => {
            // 1e6 away from the origin, moving by 1e-2 over a shape of 1:
            // f32 holds the motion only to its spacing there (1/16).
            let far = rng.range(0.5, 2.0) * 1e6;
            let motion = 1e-2 * scale.clamp(1e-2, 1e2);
            return animation(nx, ny, frames, |f, i, j| {
                let p = base(i, j);
                let t = f as f64 * 0.5;
                [
                    far + p[0],
                    far * 0.5 + p[1] + motion * (t + i as f64).sin(),
                    -far + p[2],
                ]
            });
        }
        8 => Box::new(move |f, i, j| {
            // Sparse bumps switched on in turn, plus near-empty ones.
            let mut p = base(i, j);
            let k = (i + 2 * j) % 6;
            let w = ((f as f64 - 3.0 * k as f64) / 3.0).clamp(0.0, 1.0);
            p[1] += w * if k < 3 { 0.4 } else { faint[k - 3] };
            p
        }),
        _ => Box::new(wave),
    };
    animation(nx, ny, frames, |f, i, j| {
        let p = shape(f, i, j);
        [0, 1, 2].map(|k| offset[k] + scale * p[k])
    })
}

fn random_options(rng: &mut Rng) -> Options {
    let target = if rng.below(3) < 2 {
        Target::Kg(rng.log(0.01, 2.0))
    } else {
        Target::ErrorBound(rng.log(1e-3, 0.1))
    };
    let clusters = match rng.below(4) {
        0 => ClusterCount::Fixed(1),
        1 => ClusterCount::Fixed(1 + rng.below(6)),
        _ => ClusterCount::Auto,
    };
    Options {
        target,
        clusters,
        basis_size: (rng.below(6) == 0).then(|| 1 + rng.below(4)),
        refine_rounds: rng.below(3),
        ..Options::default()
    }
}

/// Runs `cases` cases from `seed` (only case N with `CASE=N` in the
/// environment), and returns the refusals.
fn run_cases(seed: u64, cases: usize) -> Vec<(String, Unreachable)> {
    let mut refusals = Vec::new();
    for case in 0..cases {
        if let Ok(only) = std::env::var("CASE") {
            if only.parse::<usize>().ok() != Some(case) {
                continue;
            }
        }
        let mut rng = Rng(seed ^ (case as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15));
        let kind = case % KINDS.len();
        let a = adversarial(kind, &mut rng);
        let opts = random_options(&mut rng);
        let what = format!(
            "case {case} ({}, {} x {} frames): {:?} {:?} basis {:?}",
            KINDS[kind], a.vertex_count, a.frame_count, opts.target, opts.clusters, opts.basis_size
        );
        if std::env::var("CASE").is_ok() {
            eprintln!("{what}");
        }
        if let Some(u) = encode_honestly(&a, &opts, &what) {
            refusals.push((what, u));
        }
    }
    refusals
}

/// Every refusal of the generated cases comes with a verified suggestion
/// (checked by `encode_honestly`), with one exception: a fixed `--basis N`
/// too small for the target, where dropping it is the suggestion. None of
/// these animations is genuinely beyond the format at these targets.
fn check_refusals(refusals: &[(String, Unreachable)]) {
    for (what, u) in refusals {
        assert!(
            u.suggestion.is_some(),
            "{what}: refused without a suggestion: {u}"
        );
    }
}

#[test]
fn adversarial_animations_kg_and_error_targets() {
    let cases: usize = std::env::var("CASES")
        .ok()
        .and_then(|c| c.parse().ok())
        .unwrap_or(3000);
    let seed: u64 = std::env::var("SEED")
        .ok()
        .and_then(|c| c.parse().ok())
        .unwrap_or(0x5eed_0001);
    let refusals = run_cases(seed, cases);
    let mut kinds: std::collections::BTreeMap<String, usize> = Default::default();
    for (_, u) in &refusals {
        let key = format!("{:?}", u.suggestion.as_ref().map(|s| s.changes.clone()));
        *kinds.entry(key).or_default() += 1;
    }
    eprintln!("refusals by suggestion: {kinds:?}");
    check_refusals(&refusals);
    // The generator does make the rate control work: some targets are not
    // reachable with the options drawn (a fixed basis of 1 to 4 vectors).
    eprintln!(
        "{} refusals, each with a verified suggestion",
        refusals.len()
    );
}
