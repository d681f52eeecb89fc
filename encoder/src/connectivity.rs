//! EdgeBreaker connectivity encoding: the CONN chunk.
//!
//! The encoder builds a corner table, closes every boundary loop with a
//! virtual vertex (Rossignac's extension), refuses non-manifold input, and
//! runs the cut-border traversal that `dymesh_decoder::connectivity` undoes:
//! CLERS symbols plus `S` (split) and `M` (merge, for handles) offsets, all
//! coded with the decoder's own models. The decoded vertex order and the
//! vertex predictions are then taken from the decoder itself, run on the
//! bytes just written, and the decoded triangles are checked against the
//! input.

use std::fmt;

use dymesh_decoder::connectivity::{
    decode, scratch_words, walk_budget, ConnectivityCounts, ConnectivityModels, ConnectivitySink,
    Offset, Prediction, MAX_TRIANGLES, MAX_VERTICES, SYMBOL_C, SYMBOL_E, SYMBOL_L, SYMBOL_M,
    SYMBOL_R, SYMBOL_S,
};

use crate::bitstream::range::RangeEncoder;

/// The coded connectivity and what the rest of the encoder needs from it.
#[derive(Debug, Clone)]
pub struct EncodedConnectivity {
    /// The CONN chunk.
    pub bytes: Vec<u8>,
    /// The counts to store in the file header.
    pub counts: ConnectivityCounts,
    /// `order[id]` = input vertex index of decoded vertex id.
    pub order: Vec<u32>,
    /// `predictions[id]`, exactly as the decoder reports them.
    pub predictions: Vec<Prediction>,
}

/// Why a mesh cannot be coded.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ConnectivityError {
    /// A triangle names a vertex index not below the vertex count.
    IndexOutOfRange {
        /// The triangle (0-based).
        triangle: usize,
        /// The offending index.
        index: u32,
        /// The vertex count.
        vertex_count: usize,
    },
    /// A triangle uses one vertex twice.
    DegenerateTriangle {
        /// The triangle (0-based).
        triangle: usize,
    },
    /// The edge `a`-`b` belongs to more than two triangles.
    NonManifoldEdge {
        /// One end (0-based vertex index).
        a: u32,
        /// The other end.
        b: u32,
    },
    /// The directed edge `a -> b` is used by two triangles: their
    /// orientations disagree (or a triangle is duplicated).
    InconsistentOrientation {
        /// Start of the directed edge.
        a: u32,
        /// End of the directed edge.
        b: u32,
    },
    /// The triangles around a vertex do not form one disk or half-disk
    /// (several fans meet at it).
    NonManifoldVertex {
        /// The vertex (0-based).
        vertex: u32,
    },
    /// More vertices or triangles than the format allows.
    TooLarge {
        /// The vertex count.
        vertices: usize,
        /// The triangle count.
        triangles: usize,
    },
    /// The traversal's border walks exceed the decoder's budget
    /// (`walk_budget`); not expected for any real mesh.
    TooComplex,
    /// A bug: the decoder does not reproduce the input.
    Internal {
        /// What went wrong.
        reason: String,
    },
}

impl fmt::Display for ConnectivityError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ConnectivityError::IndexOutOfRange { triangle, index, vertex_count } => write!(
                f,
                "triangle {} uses vertex index {}, but the mesh has only {} vertices (indices are 0-based here); \
                 fix the face list",
                triangle, index, vertex_count
            ),
            ConnectivityError::DegenerateTriangle { triangle } => write!(
                f,
                "triangle {} uses the same vertex twice; remove degenerate triangles before encoding",
                triangle
            ),
            ConnectivityError::NonManifoldEdge { a, b } => write!(
                f,
                "the edge between vertices {} and {} belongs to more than two triangles (non-manifold); \
                 split the mesh along it (duplicate its vertices) before encoding",
                a, b
            ),
            ConnectivityError::InconsistentOrientation { a, b } => write!(
                f,
                "the directed edge from vertex {} to vertex {} is used by two triangles: the triangles around it \
                 are oriented inconsistently or duplicated; make the orientation consistent or remove duplicates",
                a, b
            ),
            ConnectivityError::NonManifoldVertex { vertex } => write!(
                f,
                "the triangles around vertex {} form several separate fans (non-manifold vertex); \
                 duplicate the vertex once per fan before encoding",
                vertex
            ),
            ConnectivityError::TooLarge { vertices, triangles } => write!(
                f,
                "mesh too large: {} vertices and {} triangles (limits: {} vertices, {} triangles); \
                 split the mesh into several files",
                vertices, triangles, MAX_VERTICES, MAX_TRIANGLES
            ),
            ConnectivityError::TooComplex => write!(
                f,
                "the mesh's connectivity traversal exceeds the decoder's work budget; \
                 split the mesh into several parts"
            ),
            ConnectivityError::Internal { reason } => {
                write!(f, "internal error in connectivity coding (please report): {}", reason)
            }
        }
    }
}

impl std::error::Error for ConnectivityError {}

fn next(c: usize) -> usize {
    if c % 3 == 2 {
        c - 2
    } else {
        c + 1
    }
}

fn prev(c: usize) -> usize {
    if c.is_multiple_of(3) {
        c + 2
    } else {
        c - 1
    }
}

const NONE: u32 = u32::MAX;

/// Opposite corners of a triangle list (`NONE` on boundary edges).
fn opposites(corners: &[u32]) -> Result<Vec<u32>, ConnectivityError> {
    // (min, max, corner) of the edge opposite each corner.
    let mut edges: Vec<(u32, u32, u32)> = (0..corners.len())
        .map(|c| {
            let (a, b) = (corners[next(c)], corners[prev(c)]);
            (a.min(b), a.max(b), c as u32)
        })
        .collect();
    edges.sort_unstable();
    let mut opp = vec![NONE; corners.len()];
    let mut i = 0;
    while i < edges.len() {
        let mut j = i + 1;
        while j < edges.len() && edges[j].0 == edges[i].0 && edges[j].1 == edges[i].1 {
            j += 1;
        }
        let (lo, hi) = (edges[i].0, edges[i].1);
        match j - i {
            1 => {}
            2 => {
                let (c, d) = (edges[i].2 as usize, edges[i + 1].2 as usize);
                let from = corners[next(c)];
                if from == corners[next(d)] {
                    return Err(ConnectivityError::InconsistentOrientation {
                        a: from,
                        b: corners[prev(c)],
                    });
                }
                opp[c] = d as u32;
                opp[d] = c as u32;
            }
            _ => return Err(ConnectivityError::NonManifoldEdge { a: lo, b: hi }),
        }
        i = j;
    }
    Ok(opp)
}

/// Border state of the encoder's traversal: the same loops as the decoder's,
/// with, per element, the corner of the undecoded triangle across its edge.
struct Border {
    vertex: Vec<u32>,
    next: Vec<usize>,
    prev: Vec<usize>,
    /// Corner opposite the edge `e -> next(e)` in the triangle not yet coded.
    across: Vec<usize>,
    /// Element whose border edge is opposite this corner.
    element_of: Vec<usize>,
    /// Stack position of a stacked loop's gate element.
    stack_pos: Vec<usize>,
    /// (gate, element count, alive)
    stack: Vec<(usize, u32, bool)>,
}

impl Border {
    fn element(&mut self, vertex: u32, across: usize) -> usize {
        let e = self.vertex.len();
        self.vertex.push(vertex);
        self.next.push(e);
        self.prev.push(e);
        self.across.push(across);
        self.stack_pos.push(usize::MAX);
        self.element_of[across] = e;
        e
    }

    fn set_across(&mut self, e: usize, c: usize) {
        self.across[e] = c;
        self.element_of[c] = e;
    }

    fn join(&mut self, a: usize, b: usize) {
        self.next[a] = b;
        self.prev[b] = a;
    }
}

/// Encodes the connectivity of `triangles` over `vertex_count` vertices.
pub fn encode(
    vertex_count: usize,
    triangles: &[[u32; 3]],
) -> Result<EncodedConnectivity, ConnectivityError> {
    encode_with_stats(vertex_count, triangles).map(|(e, _)| e)
}

/// Symbol counts and border walk length of one encoding.
#[derive(Debug, Clone, Default)]
struct Stats {
    /// Per symbol, indexed by `SYMBOL_*`.
    symbols: [u32; 6],
    /// Border steps walked by `S` and `M` offsets.
    walked: u64,
}

fn encode_with_stats(
    vertex_count: usize,
    triangles: &[[u32; 3]],
) -> Result<(EncodedConnectivity, Stats), ConnectivityError> {
    let too_large = ConnectivityError::TooLarge {
        vertices: vertex_count,
        triangles: triangles.len(),
    };
    if vertex_count > MAX_VERTICES as usize || triangles.len() > MAX_TRIANGLES as usize {
        return Err(too_large);
    }
    let v_real = vertex_count;
    let t_real = triangles.len();
    for (t, tri) in triangles.iter().enumerate() {
        for &index in tri {
            if index as usize >= v_real {
                return Err(ConnectivityError::IndexOutOfRange {
                    triangle: t,
                    index,
                    vertex_count,
                });
            }
        }
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
            return Err(ConnectivityError::DegenerateTriangle { triangle: t });
        }
    }
    let mut corners: Vec<u32> = triangles.iter().flatten().copied().collect();
    let opp = opposites(&corners)?;

    // Boundary loops: at most one outgoing boundary edge per vertex.
    let mut out_edge = vec![NONE; v_real];
    for c in 0..corners.len() {
        if opp[c] == NONE {
            let a = corners[next(c)] as usize;
            if out_edge[a] != NONE {
                return Err(ConnectivityError::NonManifoldVertex { vertex: a as u32 });
            }
            out_edge[a] = c as u32;
        }
    }
    let mut closed = vec![false; corners.len()];
    let mut virtual_vertices = 0u32;
    for start in 0..opp.len() {
        if opp[start] != NONE || closed[start] {
            continue;
        }
        let hole = (v_real as u32) + virtual_vertices;
        virtual_vertices += 1;
        let mut c = start;
        loop {
            closed[c] = true;
            let (a, b) = (corners[next(c)], corners[prev(c)]);
            corners.extend_from_slice(&[b, a, hole]);
            let n = out_edge[b as usize];
            if n == NONE {
                return Err(ConnectivityError::NonManifoldVertex { vertex: b });
            }
            c = n as usize;
            if c == start {
                break;
            }
            if closed[c] {
                return Err(ConnectivityError::NonManifoldVertex { vertex: b });
            }
        }
    }
    let v_all = v_real + virtual_vertices as usize;
    let t_all = corners.len() / 3;
    let virtual_triangles = t_all - t_real;
    if virtual_triangles > 3 * MAX_TRIANGLES as usize {
        return Err(too_large);
    }
    let opp: Vec<usize> = opposites(&corners)?
        .into_iter()
        .map(|o| if o == NONE { usize::MAX } else { o as usize })
        .collect();
    if opp.contains(&usize::MAX) {
        return Err(ConnectivityError::Internal {
            reason: "a closed hole still has a boundary".into(),
        });
    }
    // Every vertex's corners must form a single fan.
    let mut corner_seen = vec![false; corners.len()];
    let mut fans = vec![0u8; v_all];
    for start in 0..corners.len() {
        if corner_seen[start] {
            continue;
        }
        let v = corners[start] as usize;
        if fans[v] != 0 {
            let vertex = if v < v_real {
                v as u32
            } else {
                first_vertex_of_hole(&corners, t_real, v as u32)
            };
            return Err(ConnectivityError::NonManifoldVertex { vertex });
        }
        fans[v] = 1;
        let mut c = start;
        loop {
            corner_seen[c] = true;
            c = next(opp[next(c)]);
            if c == start {
                break;
            }
            if corner_seen[c] || corners[c] as usize != v {
                return Err(ConnectivityError::Internal {
                    reason: "fan walk left its vertex".into(),
                });
            }
        }
    }

    let mut counts = ConnectivityCounts {
        vertex_count: v_real as u32,
        triangle_count: t_real as u32,
        virtual_vertex_count: virtual_vertices,
        virtual_triangle_count: virtual_triangles as u32,
        border_elements: 0,
        stack_depth: 0,
    }
    .with_worst_case_scratch();
    counts.validate().map_err(|_| too_large.clone())?;

    // The traversal.
    let mut enc = RangeEncoder::new();
    let mut m = ConnectivityModels::new();
    let mut tri_done = vec![false; t_all];
    let mut vertex_done = vec![false; v_all];
    let mut order: Vec<u32> = Vec::with_capacity(v_real);
    let mut b = Border {
        vertex: Vec::new(),
        next: Vec::new(),
        prev: Vec::new(),
        across: Vec::new(),
        element_of: vec![usize::MAX; corners.len()],
        stack_pos: Vec::new(),
        stack: Vec::new(),
    };
    let budget = walk_budget(&counts);
    let mut walked = 0u64;
    let mut stats = Stats::default();
    let is_real = |v: u32| (v as usize) < v_real;

    for start in 0..t_real {
        if tri_done[start] {
            continue;
        }
        m.start_component();
        tri_done[start] = true;
        // Start on a gate with a real triangle across it, if there is one:
        // the first tip then gets a parallelogram prediction.
        let c0 = (0..3)
            .map(|r| 3 * start + r)
            .find(|&c| opp[prev(c)] < 3 * t_real)
            .unwrap_or(3 * start);
        let (c1, c2) = (next(c0), prev(c0));
        for c in [c0, c1, c2] {
            vertex_done[corners[c] as usize] = true;
            order.push(corners[c]);
        }
        // Element i sits on corner ci; its edge ci -> ci+1 is opposite ci+2.
        let e0 = b.element(corners[c0], opp[c2]);
        let e1 = b.element(corners[c1], opp[c0]);
        let e2 = b.element(corners[c2], opp[c1]);
        b.join(e0, e1);
        b.join(e1, e2);
        b.join(e2, e0);
        let mut gate = e0;
        let mut len: u32 = 3;
        loop {
            let c = b.across[gate];
            let t = c / 3;
            if tri_done[t] {
                return Err(ConnectivityError::Internal {
                    reason: "gate leads to a coded triangle".into(),
                });
            }
            tri_done[t] = true;
            let x = corners[c];
            let (cw, cu) = (next(c), prev(c));
            let (ue, we) = (gate, b.next[gate]);
            let (u, w) = (b.vertex[ue], b.vertex[we]);
            let left_done = tri_done[opp[cw] / 3];
            let right_done = tri_done[opp[cu] / 3];
            match (left_done, right_done) {
                (true, true) => {
                    stats.symbols[m.symbol(&mut enc, SYMBOL_E) as usize] += 1;
                    match pop(&mut b) {
                        Some((g, l)) => {
                            gate = g;
                            len = l;
                        }
                        None => break,
                    }
                }
                (true, false) => {
                    stats.symbols[m.symbol(&mut enc, SYMBOL_L) as usize] += 1;
                    let pe = b.prev[ue];
                    b.set_across(pe, opp[cu]);
                    b.join(pe, we);
                    gate = pe;
                    len -= 1;
                }
                (false, true) => {
                    stats.symbols[m.symbol(&mut enc, SYMBOL_R) as usize] += 1;
                    let ne = b.next[we];
                    b.set_across(ue, opp[cw]);
                    b.join(ue, ne);
                    len -= 1;
                }
                (false, false) if !vertex_done[x as usize] => {
                    stats.symbols[m.symbol(&mut enc, SYMBOL_C) as usize] += 1;
                    if is_real(u) && is_real(w) {
                        m.virtual_tip(&mut enc, !is_real(x));
                    }
                    vertex_done[x as usize] = true;
                    if is_real(x) {
                        order.push(x);
                    }
                    let xe = b.element(x, opp[cu]);
                    b.set_across(ue, opp[cw]);
                    b.join(ue, xe);
                    b.join(xe, we);
                    gate = xe;
                    len += 1;
                }
                (false, false) => {
                    // The tip's border element: turn around x from this
                    // triangle across the edge u-x until a coded triangle.
                    let mut cx = c;
                    let mut turns = 0usize;
                    let xe = loop {
                        let e = next(cx);
                        let o = opp[e];
                        if tri_done[o / 3] {
                            break b.element_of[e];
                        }
                        cx = next(o);
                        turns += 1;
                        if turns > corners.len() {
                            return Err(ConnectivityError::Internal {
                                reason: "fan walk does not end".into(),
                            });
                        }
                    };
                    if xe == usize::MAX || b.vertex[xe] != x {
                        return Err(ConnectivityError::Internal {
                            reason: "tip not on the border".into(),
                        });
                    }
                    // On the current loop? Walk both ways, at most len / 2.
                    let mut found = None;
                    let (mut f, mut r) = (ue, ue);
                    for d in 1..=len / 2 {
                        f = b.next[f];
                        r = b.prev[r];
                        if f == xe {
                            found = Some(Offset {
                                backward: false,
                                distance: d,
                            });
                            break;
                        }
                        if r == xe {
                            found = Some(Offset {
                                backward: true,
                                distance: d,
                            });
                            break;
                        }
                    }
                    let split = match found {
                        Some(offset) => {
                            stats.symbols[m.symbol(&mut enc, SYMBOL_S) as usize] += 1;
                            m.split_offset(&mut enc, offset);
                            walked += u64::from(offset.distance);
                            Some(if offset.backward {
                                len - offset.distance
                            } else {
                                offset.distance
                            })
                        }
                        None => {
                            // On a stacked loop: find its gate.
                            let mut e = xe;
                            let mut d = 0u32;
                            while b.stack_pos[e] == usize::MAX {
                                e = b.next[e];
                                d += 1;
                                if d as usize > b.vertex.len() {
                                    return Err(ConnectivityError::Internal {
                                        reason: "tip on no loop".into(),
                                    });
                                }
                            }
                            let at = b.stack_pos[e];
                            let (g, l2, alive) = b.stack[at];
                            if g != e || !alive {
                                return Err(ConnectivityError::Internal {
                                    reason: "stale loop stack".into(),
                                });
                            }
                            let j = (l2 - d % l2) % l2;
                            let offset = if 2 * j <= l2 {
                                Offset {
                                    backward: false,
                                    distance: j,
                                }
                            } else {
                                Offset {
                                    backward: true,
                                    distance: l2 - j,
                                }
                            };
                            stats.symbols[m.symbol(&mut enc, SYMBOL_M) as usize] += 1;
                            m.merge(&mut enc, (b.stack.len() - 1 - at) as u32, offset);
                            walked += u64::from(offset.distance);
                            b.stack[at].2 = false;
                            b.stack_pos[g] = usize::MAX;
                            len += l2 + 1;
                            None
                        }
                    };
                    let ye = b.prev[xe];
                    let xe2 = b.element(x, opp[cu]);
                    b.set_across(ue, opp[cw]);
                    b.join(ye, xe2);
                    b.join(xe2, we);
                    b.join(ue, xe);
                    if let Some(k) = split {
                        b.stack_pos[ue] = b.stack.len();
                        b.stack.push((ue, len - k + 1, true));
                        len = k;
                    }
                    gate = xe2;
                }
            }
        }
    }
    stats.walked = walked;
    if walked > budget {
        return Err(ConnectivityError::TooComplex);
    }
    if tri_done.iter().any(|&d| !d) {
        return Err(ConnectivityError::Internal {
            reason: "triangles left uncoded".into(),
        });
    }
    // Isolated vertices last, in input order.
    order.extend((0..v_real as u32).filter(|&v| !vertex_done[v as usize]));
    let bytes = enc.finish();

    // What the decoder makes of it.
    let mut sink = CollectSink {
        predictions: Vec::with_capacity(v_real),
        triangles: Vec::with_capacity(t_real),
    };
    // Decoded with the worst-case scratch, the stream tells the border and
    // stack sizes the header declares; a second decoding checks they suffice.
    let words = scratch_words(&counts).ok_or_else(|| too_large.clone())?;
    let mut scratch = vec![0i32; words];
    let usage = decode(&bytes, &counts, &mut scratch, &mut NullSink).map_err(|e| {
        ConnectivityError::Internal {
            reason: format!("own stream does not decode: {}", e),
        }
    })?;
    counts.border_elements = usage.border_elements;
    counts.stack_depth = usage.stack_depth;
    scratch.truncate(scratch_words(&counts).ok_or_else(|| too_large.clone())?);
    decode(&bytes, &counts, &mut scratch, &mut sink).map_err(|e| ConnectivityError::Internal {
        reason: format!(
            "own stream does not decode with its declared scratch: {}",
            e
        ),
    })?;
    if sink.predictions.len() != v_real || order.len() != v_real {
        return Err(ConnectivityError::Internal {
            reason: "vertex count differs".into(),
        });
    }
    let mapped: Vec<[u32; 3]> = sink
        .triangles
        .iter()
        .map(|t| {
            [
                order[t[0] as usize],
                order[t[1] as usize],
                order[t[2] as usize],
            ]
        })
        .collect();
    if canonical(&mapped) != canonical(triangles) {
        return Err(ConnectivityError::Internal {
            reason: "decoded triangles differ from the input".into(),
        });
    }
    Ok((
        EncodedConnectivity {
            bytes,
            counts,
            order,
            predictions: sink.predictions,
        },
        stats,
    ))
}

/// A real vertex of the hole closed by virtual vertex `hole`, for error
/// messages.
fn first_vertex_of_hole(corners: &[u32], t_real: usize, hole: u32) -> u32 {
    corners[3 * t_real..]
        .chunks(3)
        .find(|t| t[2] == hole)
        .map(|t| t[0])
        .unwrap_or(0)
}

fn pop(b: &mut Border) -> Option<(usize, u32)> {
    while let Some((g, l, alive)) = b.stack.pop() {
        if alive {
            b.stack_pos[g] = usize::MAX;
            return Some((g, l));
        }
    }
    None
}

/// Triangles as a sorted list of corner cycles rotated to start at their
/// smallest index.
fn canonical(triangles: &[[u32; 3]]) -> Vec<[u32; 3]> {
    let mut v: Vec<[u32; 3]> = triangles
        .iter()
        .map(|&[a, b, c]| {
            if a <= b && a <= c {
                [a, b, c]
            } else if b <= a && b <= c {
                [b, c, a]
            } else {
                [c, a, b]
            }
        })
        .collect();
    v.sort_unstable();
    v
}

struct NullSink;

impl ConnectivitySink for NullSink {
    fn vertex(&mut self, _prediction: Prediction) -> Result<(), dymesh_decoder::Error> {
        Ok(())
    }

    fn triangle(&mut self, _corners: [u32; 3]) -> Result<(), dymesh_decoder::Error> {
        Ok(())
    }
}

struct CollectSink {
    predictions: Vec<Prediction>,
    triangles: Vec<[u32; 3]>,
}

impl ConnectivitySink for CollectSink {
    fn vertex(&mut self, prediction: Prediction) -> Result<(), dymesh_decoder::Error> {
        self.predictions.push(prediction);
        Ok(())
    }

    fn triangle(&mut self, corners: [u32; 3]) -> Result<(), dymesh_decoder::Error> {
        self.triangles.push(corners);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dymesh_decoder::Error;
    use std::collections::BTreeMap;

    // ---------- mesh builders ----------

    fn tetrahedron() -> (usize, Vec<[u32; 3]>) {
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
    fn grid(nx: u32, ny: u32, wrap_x: bool, wrap_y: bool) -> (usize, Vec<[u32; 3]>) {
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
    fn connected_sum(
        a: (usize, Vec<[u32; 3]>),
        b: (usize, Vec<[u32; 3]>),
    ) -> (usize, Vec<[u32; 3]>) {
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

    fn torus() -> (usize, Vec<[u32; 3]>) {
        grid(8, 6, true, true)
    }

    fn double_torus() -> (usize, Vec<[u32; 3]>) {
        connected_sum(grid(8, 6, true, true), grid(6, 5, true, true))
    }

    fn torus_with_holes() -> (usize, Vec<[u32; 3]>) {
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

    fn combine(parts: &[(usize, Vec<[u32; 3]>)]) -> (usize, Vec<[u32; 3]>) {
        let mut v = 0u32;
        let mut f = Vec::new();
        for (pv, pf) in parts {
            f.extend(pf.iter().map(|t| [t[0] + v, t[1] + v, t[2] + v]));
            v += *pv as u32;
        }
        (v as usize, f)
    }

    struct Lcg(u64);

    impl Lcg {
        fn next(&mut self) -> u64 {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            self.0 >> 33
        }

        fn below(&mut self, n: usize) -> usize {
            (self.next() % n as u64) as usize
        }
    }

    /// Random vertex renumbering, triangle order and corner rotation.
    fn scramble(mesh: &(usize, Vec<[u32; 3]>), seed: u64) -> (usize, Vec<[u32; 3]>) {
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
    struct Collect {
        predictions: Vec<Prediction>,
        triangles: Vec<[u32; 3]>,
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

    fn decode_all(bytes: &[u8], counts: &ConnectivityCounts) -> Result<Collect, Error> {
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

    // ---------- decoder robustness ----------

    /// Decodes hostile bytes: an error, or a result with exactly the counts.
    fn decode_hostile(bytes: &[u8], counts: &ConnectivityCounts) {
        let mut scratch = vec![0i32; scratch_words(counts).unwrap()];
        let mut sink = Collect::default();
        if decode(bytes, counts, &mut scratch, &mut sink).is_ok() {
            assert_eq!(sink.predictions.len(), counts.vertex_count as usize);
            assert_eq!(sink.triangles.len(), counts.triangle_count as usize);
            for t in &sink.triangles {
                assert!(t.iter().all(|&x| x < counts.vertex_count));
            }
        }
    }

    #[test]
    fn connectivity_decoder_survives_corruption() {
        let meshes = [
            torus(),
            grid(5, 4, false, false),
            combine(&[tetrahedron(), torus_with_holes(), (2, vec![])]),
            double_torus(),
        ];
        let mut rng = Lcg(99);
        for mesh in &meshes {
            let e = encode(mesh.0, &mesh.1).unwrap();
            for cut in 0..e.bytes.len() {
                decode_hostile(&e.bytes[..cut], &e.counts);
                assert!(
                    decode_all(&e.bytes[..cut], &e.counts).is_err(),
                    "truncation at {} accepted",
                    cut
                );
            }
            let mut longer = e.bytes.clone();
            longer.push(0);
            assert!(decode_all(&longer, &e.counts).is_err());
            for bit in 0..e.bytes.len() * 8 {
                let mut b = e.bytes.clone();
                b[bit / 8] ^= 1 << (bit % 8);
                decode_hostile(&b, &e.counts);
            }
            for _ in 0..200 {
                let n = rng.below(2 * e.bytes.len() + 8);
                let b: Vec<u8> = (0..n)
                    .map(|i| if i == 0 { 0 } else { rng.next() as u8 })
                    .collect();
                decode_hostile(&b, &e.counts);
            }
            // Wrong counts.
            let mut c = e.counts;
            c.virtual_triangle_count += 3;
            c.virtual_vertex_count += 1;
            decode_hostile(&e.bytes, &c);
            let mut c = e.counts;
            c.vertex_count += 1;
            let got = decode_all(&e.bytes, &c).unwrap();
            assert_eq!(got.predictions.len(), mesh.0 + 1);
            if e.counts.triangle_count > 1 {
                let mut c = e.counts;
                c.triangle_count -= 1;
                assert!(decode_all(&e.bytes, &c).is_err());
            }
        }
    }

    /// A hostile stream that alternates long splits and merges (quadratic
    /// walking without a bound) is stopped by the walk budget.
    #[test]
    fn connectivity_decoder_bounds_hostile_walks() {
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
        let mut m = ConnectivityModels::new();
        m.start_component();
        // A plain model of the current loop (vertex ids from the gate on),
        // to pick tips that are not gate vertices.
        let mut current: Vec<u32> = vec![0, 1, 2];
        for x in 3..5003 {
            m.symbol(&mut enc, SYMBOL_C);
            m.virtual_tip(&mut enc, false);
            // x goes between the gate ends and becomes the gate.
            let mut next = vec![x];
            next.extend_from_slice(&current[1..]);
            next.push(current[0]);
            current = next;
        }
        let budget = walk_budget(&counts);
        let mut walked = 0u64;
        let mut stop_at = None;
        for pair in 0..1000u32 {
            let len = current.len();
            let mut k = len / 2;
            while current[k] == current[0] || current[k] == current[1] {
                k -= 1;
            }
            m.symbol(&mut enc, SYMBOL_S);
            m.split_offset(
                &mut enc,
                Offset {
                    backward: false,
                    distance: k as u32,
                },
            );
            let x = current[k];
            let mut b = vec![x];
            b.extend_from_slice(&current[1..k]);
            let mut a = vec![current[0]];
            a.extend_from_slice(&current[k..]);
            let mut j = a.len() / 2;
            while a[j] == b[0] || a[j] == b[1] {
                j -= 1;
            }
            m.symbol(&mut enc, SYMBOL_M);
            m.merge(
                &mut enc,
                0,
                Offset {
                    backward: false,
                    distance: j as u32,
                },
            );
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
        assert!(walked > 2 * budget, "{} {}", walked, budget);
        let bytes = enc.finish();
        let start = std::time::Instant::now();
        let mut scratch = vec![0i32; scratch_words(&counts).unwrap()];
        let mut sink = Collect::default();
        assert_eq!(
            decode(&bytes, &counts, &mut scratch, &mut sink),
            Err(Error::Corrupt {
                chunk: dymesh_decoder::container::TAG_CONN
            })
        );
        // It is the budget that stopped it.
        assert_eq!(Some(sink.triangles.len() as u32), stop_at);
        println!("hostile walks rejected in {:?}", start.elapsed());
    }

    #[test]
    fn connectivity_decoder_checks_scratch_and_counts() {
        let e = encode(torus().0, &torus().1).unwrap();
        let words = scratch_words(&e.counts).unwrap();
        let mut scratch = vec![0i32; words - 1];
        let mut sink = Collect::default();
        assert_eq!(
            decode(&e.bytes, &e.counts, &mut scratch, &mut sink),
            Err(Error::WorkTooSmall {
                needed: words,
                given: words - 1
            })
        );
        assert!(sink.predictions.is_empty());
        // Stale scratch contents do not matter.
        let mut scratch = vec![-7i32; words + 5];
        let mut sink = Collect::default();
        decode(&e.bytes, &e.counts, &mut scratch, &mut sink).unwrap();
        assert_eq!(sink.predictions, e.predictions);
        // Implausible counts.
        let bad = [
            ConnectivityCounts {
                vertex_count: 3,
                triangle_count: 1,
                virtual_vertex_count: 1,
                virtual_triangle_count: 4,
                border_elements: 0,
                stack_depth: 0,
            },
            ConnectivityCounts {
                vertex_count: 3,
                triangle_count: 1,
                virtual_vertex_count: 2,
                virtual_triangle_count: 3,
                border_elements: 0,
                stack_depth: 0,
            },
            ConnectivityCounts {
                vertex_count: 3,
                triangle_count: 1,
                virtual_vertex_count: 0,
                virtual_triangle_count: 3,
                border_elements: 0,
                stack_depth: 0,
            },
            ConnectivityCounts {
                vertex_count: 2,
                triangle_count: 1,
                virtual_vertex_count: 0,
                virtual_triangle_count: 0,
                border_elements: 0,
                stack_depth: 0,
            },
            ConnectivityCounts {
                vertex_count: MAX_VERTICES + 1,
                triangle_count: 1,
                virtual_vertex_count: 0,
                virtual_triangle_count: 0,
                border_elements: 0,
                stack_depth: 0,
            },
            ConnectivityCounts {
                vertex_count: 3,
                triangle_count: MAX_TRIANGLES + 1,
                virtual_vertex_count: 0,
                virtual_triangle_count: 0,
                border_elements: 0,
                stack_depth: 0,
            },
        ];
        for c in &bad {
            assert_eq!(c.validate(), Err(Error::InvalidHeader), "{:?}", c);
            let mut sink = Collect::default();
            assert!(decode(&e.bytes, c, &mut [], &mut sink).is_err());
        }
        let huge = ConnectivityCounts {
            vertex_count: u32::MAX,
            triangle_count: u32::MAX,
            virtual_vertex_count: u32::MAX,
            virtual_triangle_count: u32::MAX,
            border_elements: 0,
            stack_depth: 0,
        };
        let _ = scratch_words(&huge);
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

    /// The decoder's connectivity coding builds with Debian's rustc 1.63 (the
    /// decoder's toolchain floor), checked on the modules it needs alone.
    #[test]
    fn connectivity_decoder_builds_with_rust_1_63() {
        let rustc = std::path::Path::new("/usr/bin/rustc");
        if !rustc.exists() {
            println!("skipped: /usr/bin/rustc not found");
            return;
        }
        let src = concat!(env!("CARGO_MANIFEST_DIR"), "/../decoder/src");
        let dir = tempfile::tempdir().unwrap();
        let lib = dir.path().join("lib.rs");
        std::fs::write(
            &lib,
            format!(
                "#![no_std]\n#![forbid(unsafe_code)]\n\
                 #[path = \"{src}/connectivity.rs\"] pub mod connectivity;\n\
                 #[path = \"{src}/entropy.rs\"] pub mod entropy;\n\
                 #[path = \"{src}/error.rs\"] mod error;\n\
                 pub use error::Error;\n\
                 pub mod container {{ pub const TAG_CONN: u32 = u32::from_le_bytes(*b\"CONN\"); }}\n",
                src = src
            ),
        )
        .unwrap();
        let out = std::process::Command::new(rustc)
            .args([
                "--edition",
                "2021",
                "--crate-type",
                "lib",
                "--crate-name",
                "conn163",
            ])
            .arg(&lib)
            .arg("-o")
            .arg(dir.path().join("libconn163.rlib"))
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "rustc 1.63 failed:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}
