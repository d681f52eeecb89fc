//! FORMAT.md a second time, from the writing side: a hand-made vector is a
//! list of explicit syntax elements (CLERS symbols and offsets, labels,
//! coefficients, series of quantised values with their steps and
//! predictors, a permutation), and this module codes them chunk by chunk
//! and computes, with the plain `i64` arithmetic of FORMAT.md, what a
//! decoder must output: the triangles, every frame's grid positions, the
//! levels of detail, the `f32` positions and each cluster's model.
//!
//! Nothing here calls the decoder. The connectivity is followed with a
//! model of its own (each loop a `Vec` of border elements, gate first,
//! FORMAT.md 9.5.3 written out as `Vec` surgery), and every chunk's syntax
//! (symbol contexts, labels, predictors, references, residual contexts) is
//! written here from the text. Shared with the codec are only the entropy
//! primitives of section 3 (`BitModel`, `UIntModel`, `SIntModel`,
//! `code_uniform`, which `decoder/tests/range_coder.rs` checks against
//! literal bytes), the encoder's range encoder and the header writer
//! (checked by `decoder/tests/header.rs` against a literal header).
//!
//! Each step also records the FORMAT.md *paths* it takes (for example
//! `C-after-previous`, `M-distance-0`, `MEAN-predictor-4`): they are written
//! to `expected.txt`, and `decoder/tests/hand_made_vectors.rs` requires that
//! the set of vectors reaches every path it lists.

use dymesh_decoder::codec::entropy::{code_uniform, BitCoder, BitModel, SIntModel, UIntModel};
use dymesh_decoder::ConnectivityCounts;
use dymesh_encoder::bitstream::container::{write, Header};
use dymesh_encoder::bitstream::range::RangeEncoder;
use std::collections::BTreeSet;

/// The paths a vector reaches.
pub type Paths = BTreeSet<String>;

fn reach(paths: &mut Paths, path: &str) {
    paths.insert(path.to_string());
}

// ---- section 9: connectivity ------------------------------------------------

/// A CLERS(M) symbol as a vector spells it (FORMAT.md 9.5.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sym {
    /// `C` with a new real tip.
    C,
    /// `C` whose tip is a new virtual vertex (both gate ends must be real).
    Cv,
    /// `L`.
    L,
    /// `R`.
    R,
    /// `E`.
    E,
    /// `S` with its tip `d` steps forwards or (`back`) backwards.
    S { back: bool, d: u32 },
    /// `M` into the loop `depth` entries below the top of the stack, its tip
    /// `d` steps from that loop's gate (`d = 0`: the gate element itself).
    M { depth: u32, back: bool, d: u32 },
}

/// Parses a symbol string: `C`, `V` (a `C` with a virtual tip), `L`, `R`,
/// `E`, `S+3` / `S-2` (split forwards / backwards), `M1+0` / `M0-2` (merge
/// with the loop at depth 1, distance 0; depth 0, two steps backwards).
pub fn syms(text: &str) -> Vec<Sym> {
    text.split_whitespace()
        .map(|t| {
            let offset = |s: &str| -> (bool, u32) {
                let back = s.starts_with('-');
                assert!(back || s.starts_with('+'), "bad offset in {t}");
                (back, s[1..].parse().expect("distance"))
            };
            match t {
                "C" => Sym::C,
                "V" => Sym::Cv,
                "L" => Sym::L,
                "R" => Sym::R,
                "E" => Sym::E,
                _ if t.starts_with('S') => {
                    let (back, d) = offset(&t[1..]);
                    Sym::S { back, d }
                }
                _ if t.starts_with('M') => {
                    let at = t.find(['+', '-']).expect("M needs an offset");
                    let depth = t[1..at].parse().expect("depth");
                    let (back, d) = offset(&t[at..]);
                    Sym::M { depth, back, d }
                }
                _ => panic!("unknown symbol {t}"),
            }
        })
        .collect()
}

/// The connectivity of a vector: components (each a symbol list after its
/// start triangle) and the isolated vertices after them.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    /// One symbol list per component.
    pub components: Vec<Vec<Sym>>,
    /// Vertices in no triangle.
    pub isolated: u32,
}

impl Mesh {
    /// A mesh from one symbol string per component.
    pub fn new(components: &[&str], isolated: u32) -> Mesh {
        Mesh {
            components: components.iter().map(|c| syms(c)).collect(),
            isolated,
        }
    }

    /// Real vertices, counted from the symbols: three per component, one
    /// per real `C` tip, and the isolated ones.
    pub fn vertex_count(&self) -> usize {
        let tips: usize = self
            .components
            .iter()
            .map(|c| 3 + c.iter().filter(|s| **s == Sym::C).count())
            .sum();
        tips + self.isolated as usize
    }
}

/// How a vertex's data is predicted (FORMAT.md section 4), by ids.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pred {
    /// Nothing.
    None,
    /// One earlier vertex.
    Delta(u32),
    /// Two.
    Average(u32, u32),
    /// `(left, right, opposite)`.
    Parallelogram(u32, u32, u32),
}

/// A vertex reference on the border: real id or the i-th virtual vertex.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Vx {
    Real(u32),
    Virtual(u32),
}

impl Vx {
    fn real(self) -> Option<u32> {
        match self {
            Vx::Real(v) => Some(v),
            Vx::Virtual(_) => None,
        }
    }
}

/// A border element: its vertex, and the far vertex of the decoded
/// triangle on its edge.
#[derive(Clone, Copy, Debug)]
struct Element {
    v: Vx,
    opp: Vx,
}

const SYM_C: u32 = 0;
const SYM_L: u32 = 1;
const SYM_E: u32 = 2;
const SYM_R: u32 = 3;
const SYM_S: u32 = 4;
const SYM_M: u32 = 5;

/// The CONN models of FORMAT.md 9.3 and the binarisation of 9.5.1.
struct ConnModels {
    decision: Vec<[BitModel; 5]>,
    history: [u32; 3],
    virtual_tip: BitModel,
    split_backward: BitModel,
    split_distance: [UIntModel; 2],
    merge_loop: UIntModel,
    merge_backward: BitModel,
    merge_distance: UIntModel,
}

impl ConnModels {
    fn new() -> ConnModels {
        ConnModels {
            decision: vec![[BitModel::new(); 5]; 216],
            history: [SYM_C; 3],
            virtual_tip: BitModel::new(),
            split_backward: BitModel::new(),
            split_distance: [UIntModel::new(), UIntModel::new()],
            merge_loop: UIntModel::new(),
            merge_backward: BitModel::new(),
            merge_distance: UIntModel::new(),
        }
    }

    /// Decisions "C?", "R?", "L?", "E?", then "M (else S)?", stopping at
    /// the first 1, with context `36 h0 + 6 h1 + h2`.
    fn symbol(&mut self, e: &mut RangeEncoder, s: u32) {
        let [h0, h1, h2] = self.history;
        let ctx = &mut self.decision[(36 * h0 + 6 * h1 + h2) as usize];
        let mut decided = false;
        for (i, t) in [SYM_C, SYM_R, SYM_L, SYM_E].into_iter().enumerate() {
            e.bit(&mut ctx[i], u32::from(s == t));
            if s == t {
                decided = true;
                break;
            }
        }
        if !decided {
            e.bit(&mut ctx[4], u32::from(s == SYM_M));
        }
        self.history = [h1, h2, s];
    }
}

/// The CONN models for streams that are not meshes (the hostile-input
/// tests): symbols and offsets written one by one, without the loop model.
pub struct HostileConn(ConnModels);

impl HostileConn {
    /// Fresh models, the history at the start of a component.
    pub fn new() -> HostileConn {
        HostileConn(ConnModels::new())
    }

    /// A `C` with a real tip between two real gate ends.
    pub fn c(&mut self, e: &mut RangeEncoder) {
        self.0.symbol(e, SYM_C);
        e.bit(&mut self.0.virtual_tip, 0);
    }

    /// An `S` with its tip `d` steps forwards.
    pub fn split_forward(&mut self, e: &mut RangeEncoder, d: u32) {
        self.0.symbol(e, SYM_S);
        e.bit(&mut self.0.split_backward, 0);
        self.0.split_distance[0].code(e, d - 3);
    }

    /// An `M` into the top loop, its tip `d` steps forwards.
    pub fn merge_top_forward(&mut self, e: &mut RangeEncoder, d: u32) {
        self.0.symbol(e, SYM_M);
        self.0.merge_loop.code(e, 0);
        e.bit(&mut self.0.merge_backward, 0);
        self.0.merge_distance.code(e, d);
    }
}

/// What the decoder reports for the CONN chunk, and the chunk.
pub struct Conn {
    /// The CONN chunk.
    pub bytes: Vec<u8>,
    /// The header's connectivity counts (scratch sizes measured here).
    pub counts: ConnectivityCounts,
    /// Per vertex id, its prediction.
    pub predictions: Vec<Pred>,
    /// The real triangles, as ids, in decoding order.
    pub triangles: Vec<[u32; 3]>,
}

struct Walker<'p> {
    models: ConnModels,
    enc: RangeEncoder,
    predictions: Vec<Pred>,
    triangles: Vec<[u32; 3]>,
    virtual_vertices: u32,
    virtual_triangles: u32,
    budget: u64,
    paths: &'p mut Paths,
}

impl<'p> Walker<'p> {
    fn after_previous(&self) -> Pred {
        match self.predictions.len() {
            0 => Pred::None,
            n => Pred::Delta(n as u32 - 1),
        }
    }

    fn real(&mut self, p: Pred) -> Vx {
        self.predictions.push(p);
        Vx::Real(self.predictions.len() as u32 - 1)
    }

    fn triangle(&mut self, a: Vx, b: Vx, c: Vx) {
        match (a.real(), b.real(), c.real()) {
            (Some(a), Some(b), Some(c)) => {
                assert!(
                    a != b && b != c && a != c,
                    "degenerate triangle {a} {b} {c}"
                );
                self.triangles.push([a, b, c]);
            }
            _ => self.virtual_triangles += 1,
        }
    }

    fn walk(&mut self, d: u32, len: usize) {
        assert!(d > 0 && 2 * d as usize <= len, "a walk of {d} on {len}");
        assert!(u64::from(d) <= self.budget, "walk budget");
        self.budget -= u64::from(d);
    }
}

fn bitlen(x: u64) -> u64 {
    u64::from(64 - x.leading_zeros())
}

/// Codes `mesh` as a CONN chunk (FORMAT.md 9.5) and follows it as a
/// decoder would, with each loop a `Vec` of elements from its gate on.
pub fn connectivity(mesh: &Mesh, paths: &mut Paths) -> Conn {
    let steps: usize = mesh.components.iter().map(|c| 1 + c.len()).sum();
    let steps = steps as u64;
    let mut w = Walker {
        models: ConnModels::new(),
        enc: RangeEncoder::new(),
        predictions: Vec::new(),
        triangles: Vec::new(),
        virtual_vertices: 0,
        virtual_triangles: 0,
        budget: steps * (bitlen(steps) + 16),
        paths,
    };
    let (mut most_live, mut most_stacked) = (0usize, 0usize);
    if mesh.components.len() > 1 {
        reach(w.paths, "components-several");
    }
    if mesh.components.is_empty() {
        reach(w.paths, "no-triangles");
    }
    for symbols in &mesh.components {
        w.models.history = [SYM_C; 3];
        // 9.5.2: three new vertices and the first triangle.
        let first = w.after_previous();
        let v0 = w.real(first);
        let i0 = v0.real().unwrap();
        let v1 = w.real(Pred::Delta(i0));
        let v2 = w.real(Pred::Average(i0, i0 + 1));
        w.triangle(v0, v1, v2);
        let mut cur = vec![
            Element { v: v0, opp: v2 },
            Element { v: v1, opp: v0 },
            Element { v: v2, opp: v1 },
        ];
        let mut stack: Vec<Option<Vec<Element>>> = Vec::new();
        most_live = most_live.max(3);
        let mut finished = false;
        for (at, &sym) in symbols.iter().enumerate() {
            assert!(!finished, "symbols after the end of a component: {at}");
            let len = cur.len();
            let (u, wv) = (cur[0].v, cur[1].v);
            let mut gate = cur[0];
            gate.opp = wv;
            match sym {
                Sym::C | Sym::Cv => {
                    w.models.symbol(&mut w.enc, SYM_C);
                    let tip_virtual = sym == Sym::Cv;
                    if u.real().is_some() && wv.real().is_some() {
                        let bit = u32::from(tip_virtual);
                        w.enc.bit(&mut w.models.virtual_tip, bit);
                    } else {
                        assert!(!tip_virtual, "a virtual tip needs two real gate ends");
                    }
                    let x = if tip_virtual {
                        reach(w.paths, "C-virtual-tip");
                        w.virtual_vertices += 1;
                        Vx::Virtual(w.virtual_vertices - 1)
                    } else {
                        let o = cur[0].opp;
                        let p = match (wv.real(), u.real(), o.real()) {
                            (Some(l), Some(r), Some(o)) => {
                                reach(w.paths, "C-parallelogram");
                                Pred::Parallelogram(l, r, o)
                            }
                            (Some(l), Some(r), None) => {
                                reach(w.paths, "C-average-opposite-virtual");
                                Pred::Average(l, r)
                            }
                            (Some(l), None, _) => {
                                reach(w.paths, "C-delta-w");
                                Pred::Delta(l)
                            }
                            (None, Some(r), _) => {
                                reach(w.paths, "C-delta-u");
                                Pred::Delta(r)
                            }
                            (None, None, _) => {
                                reach(w.paths, "C-after-previous");
                                w.after_previous()
                            }
                        };
                        w.real(p)
                    };
                    w.triangle(u, x, wv);
                    let mut next = vec![Element { v: x, opp: u }];
                    next.extend_from_slice(&cur[1..]);
                    next.push(gate);
                    cur = next;
                }
                Sym::L => {
                    assert!(len >= 4, "L on a loop of {len}");
                    w.models.symbol(&mut w.enc, SYM_L);
                    reach(w.paths, "L");
                    let mut p = cur[len - 1];
                    w.triangle(u, p.v, wv);
                    p.opp = u;
                    let mut next = vec![p];
                    next.extend_from_slice(&cur[1..len - 1]);
                    cur = next;
                }
                Sym::R => {
                    assert!(len >= 4, "R on a loop of {len}");
                    w.models.symbol(&mut w.enc, SYM_R);
                    reach(w.paths, "R");
                    w.triangle(u, cur[2].v, wv);
                    let mut next = vec![gate];
                    next.extend_from_slice(&cur[2..]);
                    cur = next;
                }
                Sym::E => {
                    assert!(len == 3, "E on a loop of {len}");
                    w.models.symbol(&mut w.enc, SYM_E);
                    reach(w.paths, "E");
                    w.triangle(u, cur[2].v, wv);
                    cur = Vec::new();
                    while let Some(entry) = stack.pop() {
                        match entry {
                            Some(l) => {
                                reach(w.paths, "E-pops-a-loop");
                                cur = l;
                                break;
                            }
                            None => reach(w.paths, "E-skips-a-merged-entry"),
                        }
                    }
                    finished = cur.is_empty();
                }
                Sym::S { back, d } => {
                    w.models.symbol(&mut w.enc, SYM_S);
                    reach(w.paths, if back { "S-backward" } else { "S-forward" });
                    let min = if back { 2 } else { 3 };
                    assert!(len >= 5 && d >= min, "S {d} on a loop of {len}");
                    w.enc.bit(&mut w.models.split_backward, u32::from(back));
                    w.models.split_distance[usize::from(back)].code(&mut w.enc, d - min);
                    w.walk(d, len);
                    let k = if back { len - d as usize } else { d as usize };
                    let x = cur[k].v;
                    assert!(x != u && x != wv, "S tip on the gate");
                    w.triangle(u, x, wv);
                    let mut pushed = vec![gate];
                    pushed.extend_from_slice(&cur[k..]);
                    let mut next = vec![Element { v: x, opp: u }];
                    next.extend_from_slice(&cur[1..k]);
                    stack.push(Some(pushed));
                    most_stacked = most_stacked.max(stack.len());
                    cur = next;
                }
                Sym::M { depth, back, d } => {
                    w.models.symbol(&mut w.enc, SYM_M);
                    reach(
                        w.paths,
                        match (d, back) {
                            (0, _) => "M-distance-0",
                            (_, false) => "M-forward",
                            (_, true) => "M-backward",
                        },
                    );
                    if depth > 0 {
                        reach(w.paths, "M-below-the-top");
                    }
                    if d == 0 && back {
                        reach(w.paths, "M-distance-0-backward-bit-ignored");
                    }
                    w.models.merge_loop.code(&mut w.enc, depth);
                    w.enc.bit(&mut w.models.merge_backward, u32::from(back));
                    w.models.merge_distance.code(&mut w.enc, d);
                    let at = stack.len() - 1 - depth as usize;
                    let other = stack[at].take().expect("M into a merged entry");
                    let l2 = other.len();
                    let j = match (d, back) {
                        (0, _) => 0,
                        (_, false) => d as usize,
                        (_, true) => l2 - d as usize,
                    };
                    if d > 0 {
                        w.walk(d, l2);
                    }
                    let x = other[j].v;
                    assert!(x != u && x != wv, "M tip on the gate");
                    w.triangle(u, x, wv);
                    let mut next = vec![Element { v: x, opp: u }];
                    next.extend_from_slice(&cur[1..]);
                    next.push(gate);
                    next.extend_from_slice(&other[j..]);
                    next.extend_from_slice(&other[..j]);
                    cur = next;
                }
            }
            let stacked: usize = stack.iter().flatten().map(Vec::len).sum();
            most_live = most_live.max(cur.len() + stacked);
        }
        assert!(finished, "a component must end with an E on an empty stack");
    }
    if mesh.isolated > 0 {
        reach(w.paths, "isolated-vertices");
    }
    for _ in 0..mesh.isolated {
        let p = w.after_previous();
        w.real(p);
    }
    let counts = ConnectivityCounts {
        vertex_count: w.predictions.len() as u32,
        triangle_count: w.triangles.len() as u32,
        virtual_vertex_count: w.virtual_vertices,
        virtual_triangle_count: w.virtual_triangles,
        border_elements: most_live as u32,
        stack_depth: most_stacked as u32,
    };
    assert_eq!(
        u64::from(counts.triangle_count + counts.virtual_triangle_count),
        steps
    );
    Conn {
        bytes: w.enc.finish(),
        counts,
        predictions: w.predictions,
        triangles: w.triangles,
    }
}

// ---- section 7: series ------------------------------------------------------

/// A COBRA series (FORMAT.md section 7): the quantised values `q[3 f + a]`,
/// the step `m` (the series holds `q * m`) and the time predictor.
#[derive(Clone, Debug)]
pub struct Series {
    /// The step `m >= 1`.
    pub step: u32,
    /// The predictor code, `0..5`.
    pub predictor: u32,
    /// The lag `L < F` (0: none): frames `f >= L` are predicted by `q[f - L]`
    /// (format 7).
    pub lag: u32,
    /// `3F` quantised values, `j = 3 f + a`.
    pub q: Vec<i64>,
}

impl Series {
    /// The series' values, `q * m`.
    pub fn values(&self) -> Vec<i64> {
        self.q.iter().map(|&q| q * i64::from(self.step)).collect()
    }
}

/// The prediction table of section 7: order `min(p, f)` over the axis'
/// previous quantised values `x_i = q[f - i]`.
fn predict(p: u32, x: &[i64], f: usize) -> (usize, i64) {
    let order = (p as usize).min(f);
    let x = |i: usize| x[f - i];
    let value = match order {
        0 => 0,
        1 => x(1),
        2 => 2 * x(1) - x(2),
        3 => 3 * x(1) - 3 * x(2) + x(3),
        _ => 4 * x(1) - 6 * x(2) + 4 * x(3) - x(4),
    };
    (order, value)
}

/// The magnitude bucket of FORMAT.md section 3: `m` = 0, 1, 2..=3,
/// 4..=7, 8..=15, 16 and more give 0 to 5.
fn bucket(m: u64) -> usize {
    match m {
        0 => 0,
        1 => 1,
        2..=3 => 2,
        4..=7 => 3,
        8..=15 => 4,
        _ => 5,
    }
}

/// The magnitude `m` before residual `i` of a run whose earlier residuals
/// are `r[..i]`: 0, then `2 |r(0)|`, then `|r(i-1)| + |r(i-2)|`.
fn recent_magnitude(r: &[i64], i: usize) -> u64 {
    match i {
        0 => 0,
        1 => 2 * r[0].unsigned_abs(),
        _ => r[i - 1].unsigned_abs() + r[i - 2].unsigned_abs(),
    }
}

/// One chunk's series models: the step, the lag, then residuals by
/// context `min(k, 3) x 6 + bucket`.
struct SeriesModels {
    step: UIntModel,
    lag: UIntModel,
    residual: [SIntModel; 24],
}

impl SeriesModels {
    fn new() -> SeriesModels {
        SeriesModels {
            step: UIntModel::new(),
            lag: UIntModel::new(),
            residual: [SIntModel::new(); 24],
        }
    }

    /// Codes `s` with component context `ctx` (0 to 3); `chunk` names the
    /// chunk in the paths.
    fn code(
        &mut self,
        e: &mut RangeEncoder,
        s: &Series,
        ctx: usize,
        chunk: &str,
        paths: &mut Paths,
    ) {
        let frames = s.q.len() / 3;
        assert!(s.step >= 1 && s.predictor < 5 && (s.lag as usize) < frames.max(1));
        self.step.code(e, s.step - 1);
        code_uniform(e, s.predictor, 5);
        reach(paths, &format!("{chunk}-predictor-{}", s.predictor));
        self.lag.code(e, s.lag);
        if s.lag > 0 {
            reach(paths, &format!("{chunk}-lag"));
        }
        if s.step > 1 {
            reach(paths, &format!("{chunk}-step-above-1"));
        }
        for a in 0..3 {
            let x: Vec<i64> = (0..frames).map(|f| s.q[3 * f + a]).collect();
            let mut r = Vec::new();
            for f in 0..frames {
                let lag = s.lag as usize;
                let pred = if lag > 0 && f >= lag {
                    reach(paths, &format!("{chunk}-lagged"));
                    x[f - lag]
                } else {
                    let (order, pred) = predict(s.predictor, &x, f);
                    reach(paths, &format!("{chunk}-order-{order}"));
                    pred
                };
                let residual = i32::try_from(x[f] - pred).expect("residual fits 32 bits");
                let b = bucket(recent_magnitude(&r, f));
                reach(paths, &format!("{chunk}-bucket-{b}"));
                self.residual[ctx * 6 + b].code(e, residual);
                r.push(i64::from(residual));
            }
        }
    }
}

/// The width of a basis column: the smallest `w >= 1` with
/// `-2^(w-1) <= q <= 2^(w-1) - 1` for all its `q`.
fn width(q: &[i64]) -> u64 {
    (1..=32)
        .find(|&w| {
            q.iter()
                .all(|&q| -(1i64 << (w - 1)) <= q && q < (1i64 << (w - 1)))
        })
        .expect("a 32-bit column")
}

// ---- the vector -------------------------------------------------------------

/// One cluster: its reconstruction shift, mean trajectory and basis columns.
#[derive(Clone, Debug)]
pub struct Cluster {
    /// `S_c`.
    pub shift: u32,
    /// The mean trajectory `M_c` (grid units).
    pub mean: Series,
    /// Column `k` of `B_c`, one series per component.
    pub basis: Vec<Series>,
}

/// The VMAP chunk of a file without aliases or welded vertices: format
/// 2's permutation (PERM).
#[derive(Clone, Debug)]
pub enum Perm {
    /// No KEEPS_ORDER: output in traversal order, VMAP empty.
    Traversal,
    /// KEEPS_ORDER, mode 0 (uniform ranks); `perm[id]` = input index.
    Uniform(Vec<u32>),
    /// KEEPS_ORDER, mode 1 (rank differences with one SInt model).
    Delta(Vec<u32>),
}

/// A hand-made vector: every syntax element spelled out.
#[derive(Clone, Debug)]
pub struct Vector {
    /// File name.
    pub name: &'static str,
    /// One line: what it is for.
    pub about: &'static str,
    /// Frames `F`.
    pub frames: usize,
    /// The connectivity.
    pub mesh: Mesh,
    /// The clusters, in order.
    pub clusters: Vec<Cluster>,
    /// Per vertex id, its cluster label (all 0 if empty).
    pub labels: Vec<u32>,
    /// Per vertex id, its coefficients (as many as its cluster's basis).
    pub coefficients: Vec<Vec<i64>>,
    /// `predicted[k]` for `k < max_basis`.
    pub predicted: Vec<bool>,
    /// The permutation.
    pub perm: Perm,
    /// Grid origin.
    pub origin: [f32; 3],
    /// Grid step.
    pub step: f32,
    /// Levels of detail to record besides 0 (components per cluster).
    pub lods: Vec<u32>,
}

/// The model of one cluster as `Decoder::cluster` gives it.
#[derive(Clone, Debug)]
pub struct ClusterModel {
    /// `N_c`.
    pub basis_size: u32,
    /// `S_c`.
    pub shift: u32,
    /// Vertices labelled `c`.
    pub vertex_count: u32,
    /// `3F` mean values.
    pub mean: Vec<i64>,
    /// Per component, its `3F` basis values.
    pub basis: Vec<Vec<i64>>,
}

/// A vector's file and everything a decoder must make of it.
pub struct Made {
    /// File name.
    pub name: &'static str,
    /// What it is for.
    pub about: &'static str,
    /// The file.
    pub bytes: Vec<u8>,
    /// `V T F K KEEPS_ORDER` as the manifests write them.
    pub counts: [u32; 5],
    /// The triangles in output indices, decoding order.
    pub triangles: Vec<[u32; 3]>,
    /// Per frame, the grid positions in output order.
    pub frames: Vec<Vec<[i32; 3]>>,
    /// `(components, frame, positions)`.
    pub lods: Vec<(u32, usize, Vec<[i32; 3]>)>,
    /// Per frame, the `f32` positions.
    pub positions: Vec<Vec<[f32; 3]>>,
    /// Per cluster, its model.
    pub clusters: Vec<ClusterModel>,
    /// Per output index, its cluster and coefficients.
    pub vertices: Vec<(u32, Vec<i64>)>,
    /// The FORMAT.md paths the vector reaches.
    pub paths: Paths,
}

/// Which vertices a coefficient vector is predicted from (section 8, step 2).
#[derive(Clone, Copy, Debug)]
enum Refs {
    Zero,
    One(u32),
    Average(u32, u32),
    Parallelogram(u32, u32, u32),
}

/// Section 8, step 2, with the path each case takes.
fn resolve(p: Pred, label: &[u32], c: u32, last: Option<u32>, paths: &mut Paths) -> Refs {
    let same = |v: u32| label[v as usize] == c;
    let fallback = |paths: &mut Paths| match last {
        Some(v) => {
            reach(paths, "refs-fallback-last-in-cluster");
            Refs::One(v)
        }
        None => {
            reach(paths, "refs-fallback-zero");
            Refs::Zero
        }
    };
    let (name, refs) = match p {
        Pred::None => ("refs-none-zero", Refs::Zero),
        Pred::Delta(a) if same(a) => ("refs-delta-one", Refs::One(a)),
        Pred::Delta(_) => return fallback(paths),
        Pred::Average(a, b) => match (same(a), same(b)) {
            (true, true) => ("refs-average", Refs::Average(a, b)),
            (true, false) => ("refs-average-one-a", Refs::One(a)),
            (false, true) => ("refs-average-one-b", Refs::One(b)),
            (false, false) => return fallback(paths),
        },
        Pred::Parallelogram(l, r, o) => match (same(l), same(r), same(o)) {
            (true, true, true) => ("refs-parallelogram", Refs::Parallelogram(l, r, o)),
            (true, true, false) => ("refs-parallelogram-average", Refs::Average(l, r)),
            (true, false, _) => ("refs-parallelogram-one-left", Refs::One(l)),
            (false, true, _) => ("refs-parallelogram-one-right", Refs::One(r)),
            (false, false, true) => ("refs-parallelogram-one-opposite", Refs::One(o)),
            (false, false, false) => return fallback(paths),
        },
    };
    reach(paths, name);
    refs
}

/// FORMAT.md's 32-bit wrapping of an `i64`.
fn wrap(x: i64) -> i64 {
    let m = x.rem_euclid(1 << 32);
    if m >= 1 << 31 {
        m - (1 << 32)
    } else {
        m
    }
}

/// Section 8's reconstruction of one coordinate.
fn position(
    mean: i64,
    terms: impl Iterator<Item = (i64, i64)>,
    shift: u32,
    paths: &mut Paths,
) -> i32 {
    let acc: i64 = terms.map(|(c, b)| c * b).sum();
    let acc32 = wrap(acc);
    if acc32 != acc {
        reach(paths, "reconstruction-sum-wraps");
    }
    let rounding = (1i64 << shift) / 2;
    let t = wrap(acc32 + rounding);
    if t != acc32 + rounding {
        reach(paths, "reconstruction-rounding-wraps");
    }
    let g = wrap(mean + (t >> shift));
    if g != mean + (t >> shift) {
        reach(paths, "reconstruction-mean-add-wraps");
    }
    g as i32
}

impl Vector {
    /// Codes the vector and computes what a decoder must output.
    pub fn make(&self) -> Made {
        let mut paths = Paths::new();
        let f = self.frames;
        let k = self.clusters.len();
        let conn = connectivity(&self.mesh, &mut paths);
        let v = conn.predictions.len();
        let labels = if self.labels.is_empty() {
            vec![0; v]
        } else {
            self.labels.clone()
        };
        assert_eq!(labels.len(), v, "{}: labels", self.name);
        assert_eq!(self.coefficients.len(), v, "{}: coefficients", self.name);
        let n_of = |c: u32| self.clusters[c as usize].basis.len();
        let max_basis = self
            .clusters
            .iter()
            .map(|c| c.basis.len())
            .max()
            .unwrap_or(0);
        assert_eq!(self.predicted.len(), max_basis, "{}: predicted", self.name);
        for (id, (&c, coef)) in labels.iter().zip(&self.coefficients).enumerate() {
            assert!((c as usize) < k, "{}: label of {id}", self.name);
            assert_eq!(coef.len(), n_of(c), "{}: coefficients of {id}", self.name);
            assert!(
                coef.iter().all(|x| x.abs() <= 32767),
                "{}: |C| <= 32767",
                self.name
            );
            if coef.iter().any(|x| x.abs() == 32767) {
                reach(&mut paths, "coefficient-32767");
            }
        }
        let mut per_cluster = vec![0u32; k];
        for &c in &labels {
            per_cluster[c as usize] += 1;
        }
        if per_cluster.contains(&0) {
            reach(&mut paths, "cluster-without-vertices");
        }
        if k > 1 && per_cluster[0] == 0 {
            reach(&mut paths, "cluster-without-vertices-first");
        }
        if k > 1 && per_cluster[k - 1] == 0 {
            reach(&mut paths, "cluster-without-vertices-last");
        }
        if per_cluster.iter().any(|&n| n > 8) {
            reach(&mut paths, "cluster-of-more-than-8-vertices");
        }
        for (c, cl) in self.clusters.iter().enumerate() {
            if cl.basis.is_empty() && per_cluster[c] > 0 {
                reach(&mut paths, "cluster-with-no-basis");
            }
            if cl.basis.len() % 2 == 1 {
                reach(&mut paths, "odd-basis-size");
            }
            reach(
                &mut paths,
                &format!(
                    "shift-{}",
                    match cl.shift {
                        0 => "0",
                        30 => "30",
                        _ => "between",
                    }
                ),
            );
            for s in std::iter::once(&cl.mean).chain(&cl.basis) {
                assert_eq!(s.q.len(), 3 * f, "{}: series length", self.name);
            }
        }

        // VMAP (section 5.1): without aliases or welded vertices, the
        // output index of each coded vertex, as ranks (format 2's PERM).
        let (keeps, perm, perm_bytes) = match &self.perm {
            Perm::Traversal => {
                reach(&mut paths, "VMAP-absent");
                (false, (0..v as u32).collect::<Vec<_>>(), Vec::new())
            }
            Perm::Uniform(p) | Perm::Delta(p) => {
                let mode = u32::from(matches!(self.perm, Perm::Delta(_)));
                reach(&mut paths, &format!("VMAP-mode-{mode}"));
                assert_eq!(p.len(), v, "{}: permutation", self.name);
                let mut e = RangeEncoder::new();
                e.bit(&mut BitModel::new(), mode);
                let mut delta = SIntModel::new();
                let mut used = vec![false; v];
                let unused_below = |used: &[bool], x: u32| {
                    used[..x as usize].iter().filter(|u| !**u).count() as i64
                };
                for (i, &x) in p.iter().enumerate() {
                    assert!(!used[x as usize], "{}: not a permutation", self.name);
                    let rank = unused_below(&used, x);
                    if mode == 0 {
                        code_uniform(&mut e, rank as u32, (v - i) as u32);
                    } else {
                        let pred = if i == 0 {
                            0
                        } else {
                            unused_below(&used, p[i - 1])
                        };
                        delta.code(&mut e, (rank - pred) as i32);
                    }
                    used[x as usize] = true;
                }
                (true, p.clone(), e.finish())
            }
        };

        // CLUS (section 6): the table, then the labels along the traversal.
        let mut clus = RangeEncoder::new();
        let (mut sizes, mut shifts, mut same) =
            (UIntModel::new(), UIntModel::new(), BitModel::new());
        for c in &self.clusters {
            sizes.code(&mut clus, c.basis.len() as u32);
            shifts.code(&mut clus, c.shift);
        }
        if k == 1 {
            reach(&mut paths, "labels-one-cluster");
        }
        for (id, p) in conn.predictions.iter().enumerate() {
            if k == 1 {
                break;
            }
            let label = labels[id];
            let reference = match *p {
                Pred::None => None,
                Pred::Delta(a) | Pred::Average(a, _) | Pred::Parallelogram(a, _, _) => Some(a),
            };
            match reference.map(|r| labels[r as usize]) {
                None => {
                    reach(&mut paths, "label-without-reference");
                    code_uniform(&mut clus, label, k as u32);
                }
                Some(r) if r == label => {
                    reach(&mut paths, "label-same-as-reference");
                    clus.bit(&mut same, 0);
                }
                Some(r) => {
                    clus.bit(&mut same, 1);
                    let x = if label < r {
                        reach(&mut paths, "label-other-below-reference");
                        label
                    } else {
                        reach(&mut paths, "label-other-above-reference");
                        label - 1
                    };
                    code_uniform(&mut clus, x, k as u32 - 1);
                }
            }
        }

        // MEAN and BASI (section 7), with the bases' packed words.
        let mut mean = RangeEncoder::new();
        let mut mean_models = SeriesModels::new();
        for c in &self.clusters {
            let values = c.mean.values();
            assert!(c
                .mean
                .q
                .iter()
                .zip(&values)
                .all(|(q, m)| q.abs() <= 1 << 30 && m.abs() <= 1 << 30));
            mean_models.code(&mut mean, &c.mean, 0, "MEAN", &mut paths);
        }
        let mut basi = RangeEncoder::new();
        let mut basi_models = SeriesModels::new();
        let mut basis_words = 0u64;
        for c in &self.clusters {
            let mut row_bits = 0u64;
            for (kk, s) in c.basis.iter().enumerate() {
                assert!(
                    s.step <= 32767 && s.values().iter().all(|b| b.abs() <= 32767),
                    "{}: 16-bit basis",
                    self.name
                );
                if kk >= 3 {
                    reach(&mut paths, "BASI-context-3");
                }
                basi_models.code(&mut basi, s, kk.min(3), "BASI", &mut paths);
                row_bits += width(&s.q);
            }
            basis_words += (3 * f as u64 * row_bits).div_ceil(32);
        }

        // COEF (section 8).
        let mut coef = RangeEncoder::new();
        let mut predicted_model = BitModel::new();
        let mut residual = vec![SIntModel::new(); 24 * 6];
        for (kk, &p) in self.predicted.iter().enumerate() {
            coef.bit(&mut predicted_model, u32::from(p));
            reach(&mut paths, &format!("predicted-{}", u8::from(p)));
            if kk >= 64 {
                reach(&mut paths, "predicted-beyond-64");
            }
        }
        let mut last_in = vec![None::<u32>; k];
        for (id, p) in conn.predictions.iter().enumerate() {
            let c = labels[id];
            let refs = resolve(*p, &labels, c, last_in[c as usize], &mut paths);
            let value = |a: u32, kk: usize| self.coefficients[a as usize][kk];
            let mut r = Vec::new();
            for (kk, &x) in self.coefficients[id].iter().enumerate() {
                let pred = if self.predicted[kk] {
                    match refs {
                        Refs::Zero => 0,
                        Refs::One(a) => value(a, kk),
                        Refs::Average(a, b) => {
                            let s = value(a, kk) + value(b, kk);
                            if s < 0 && s % 2 != 0 {
                                reach(&mut paths, "refs-average-rounds-down");
                            }
                            s.div_euclid(2)
                        }
                        Refs::Parallelogram(l, r, o) => value(l, kk) + value(r, kk) - value(o, kk),
                    }
                } else {
                    0
                };
                if kk >= 23 {
                    reach(&mut paths, "COEF-context-23");
                }
                let b = bucket(recent_magnitude(&r, kk));
                reach(&mut paths, &format!("COEF-bucket-{b}"));
                residual[kk.min(23) * 6 + b].code(&mut coef, (x - pred) as i32);
                r.push(x - pred);
            }
            last_in[c as usize] = Some(id as u32);
        }

        // The header and the file.
        let counts = conn.counts;
        let header = Header {
            flags: u8::from(keeps),
            vertex_count: v as u32,
            triangle_count: counts.triangle_count,
            frame_count: f as u32,
            cluster_count: k as u32,
            basis_total: self.clusters.iter().map(|c| c.basis.len() as u32).sum(),
            coefficient_count: labels.iter().map(|&c| n_of(c) as u32).sum(),
            max_basis: max_basis as u32,
            basis_words: basis_words as u32,
            connectivity: counts,
            grid_origin: self.origin,
            grid_step: self.step,
            ..Header::default()
        };
        let bytes = write(
            &header,
            &[
                conn.bytes,
                perm_bytes,
                Vec::new(), // TRIS: not stored (a manifold, indexed file of one group)
                Vec::new(), // GRUP: not stored
                clus.finish(),
                basi.finish(),
                mean.finish(),
                coef.finish(),
                Vec::new(), // SEGT: not stored (one segment)
            ],
        );

        // What a decoder outputs: triangles through the permutation, each
        // rotated to its smallest rotation (section 5.2), and every position
        // by section 8's formula.
        let smallest_rotation = |t: [u32; 3]| {
            let rotations = [t, [t[1], t[2], t[0]], [t[2], t[0], t[1]]];
            rotations.into_iter().min().unwrap()
        };
        let triangles = conn
            .triangles
            .iter()
            .map(|t| smallest_rotation(t.map(|x| perm[x as usize])))
            .collect();
        let mut frames_out = Vec::new();
        let mut positions = Vec::new();
        let grid_of = |fr: usize, n: usize, paths: &mut Paths| {
            let mut out = vec![[0i32; 3]; v];
            for id in 0..v {
                let cl = &self.clusters[labels[id] as usize];
                let mut g = [0i32; 3];
                for (a, ga) in g.iter_mut().enumerate() {
                    let j = 3 * fr + a;
                    let terms = self.coefficients[id]
                        .iter()
                        .zip(&cl.basis)
                        .take(n)
                        .map(|(&c, b)| (c, b.q[j] * i64::from(b.step)));
                    let m = cl.mean.q[j] * i64::from(cl.mean.step);
                    *ga = position(m, terms, cl.shift, paths);
                }
                out[perm[id] as usize] = g;
            }
            out
        };
        for fr in 0..f {
            let g = grid_of(fr, usize::MAX, &mut paths);
            positions.push(
                g.iter()
                    .map(|p| {
                        let mut x = [0f32; 3];
                        for a in 0..3 {
                            x[a] = self.origin[a] + self.step * p[a] as f32;
                        }
                        x
                    })
                    .collect(),
            );
            frames_out.push(g);
        }
        let mut lods = Vec::new();
        for &n in std::iter::once(&0).chain(&self.lods) {
            if n == 0 {
                reach(&mut paths, "LOD-0-means-only");
            } else if (n as usize) < max_basis {
                reach(&mut paths, "LOD-partial");
            }
            for fr in [0, f - 1] {
                lods.push((n, fr, grid_of(fr, n as usize, &mut paths)));
                if f == 1 {
                    break;
                }
            }
        }
        let mut vertices = vec![(0u32, Vec::new()); v];
        for id in 0..v {
            vertices[perm[id] as usize] = (labels[id], self.coefficients[id].clone());
        }
        let clusters = self
            .clusters
            .iter()
            .enumerate()
            .map(|(c, cl)| ClusterModel {
                basis_size: cl.basis.len() as u32,
                shift: cl.shift,
                vertex_count: per_cluster[c],
                mean: cl.mean.values(),
                basis: cl.basis.iter().map(Series::values).collect(),
            })
            .collect();
        Made {
            name: self.name,
            about: self.about,
            bytes,
            counts: [
                v as u32,
                counts.triangle_count,
                f as u32,
                k as u32,
                u32::from(keeps),
            ],
            triangles,
            frames: frames_out,
            lods,
            positions,
            clusters,
            vertices,
            paths,
        }
    }
}
