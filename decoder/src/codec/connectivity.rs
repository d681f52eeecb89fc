//! EdgeBreaker connectivity decoding: the CONN chunk (see
//! FORMAT.md section 9 for the normative description).
//!
//! The decoder is a *cut-border machine* in the style of Rossignac's original
//! EdgeBreaker (1999): it keeps the border between decoded and undecoded
//! triangles as explicit loops of border elements (a doubly linked list in the
//! caller's scratch memory) and a stack of loops waiting to be finished. Each
//! CLERS symbol adds one triangle on the gate edge of the current loop:
//!
//! - `C`: the tip is a new vertex (a context-coded bit says whether it is the
//!   virtual vertex closing a hole);
//! - `L` / `R`: the tip is the previous / next-but-one border vertex;
//! - `E`: the loop (three elements) closes; the next loop is popped;
//! - `S`: the tip is further along the current loop; its offset is coded
//!   explicitly (direction bit + distance, always the shorter way round), and
//!   the loop splits in two;
//! - `M`: the tip lies on a loop waiting on the stack (a handle); the stack
//!   position and the offset in that loop are coded, and the loops merge.
//!
//! Holes are closed by the encoder with one virtual vertex per boundary loop
//! (Rossignac's extension), so every component is decoded as a closed
//! orientable manifold; virtual vertices and the triangles touching them never
//! reach the [`ConnectivitySink`]. Coding split offsets explicitly makes the
//! decoder a single forward pass whose walks are bounded by a budget
//! ([`walk_budget`]), so any input terminates in O(T log T) steps.

use crate::codec::entropy::{BitCoder, BitModel, RangeDecoder, UIntModel};
use crate::codec::format::{scratch_words, Chunk, ConnectivityCounts};
use crate::Error;

const CORRUPT: Error = Chunk::Conn.corrupt();

/// What a decoding used of its scratch: the encoder writes these into the
/// header as [`ConnectivityCounts::border_elements`] and
/// [`ConnectivityCounts::stack_depth`] (the counts are the header's, in
/// [`crate::codec::format`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Usage {
    /// Most border elements alive at once.
    pub border_elements: u32,
    /// Most loops on the stack at once.
    pub stack_depth: u32,
}

/// The most border steps that `S` and `M` offsets may walk in total:
/// `T' * (bitlen(T') + 16)` with `T'` real plus virtual triangles. Walking
/// the shorter way round keeps an encoder of a real mesh far below it.
pub fn walk_budget(counts: &ConnectivityCounts) -> u64 {
    let t_all = u64::from(counts.triangle_count) + u64::from(counts.virtual_triangle_count);
    t_all * (u64::from(64 - t_all.leading_zeros()) + 16)
}

/// How a new vertex's data is predicted from earlier vertices (thesis eq.
/// 2.44). Ids are decoded vertex ids, always smaller than the new one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Prediction {
    /// No earlier vertex: predict zero.
    None,
    /// The value of one earlier vertex.
    Delta(u32),
    /// The mean of two earlier vertices.
    Average(u32, u32),
    /// The parallelogram rule: `left + right - opposite`.
    Parallelogram {
        /// One end of the gate edge.
        left: u32,
        /// The other end of the gate edge.
        right: u32,
        /// The far vertex of the decoded triangle on the gate.
        opposite: u32,
    },
}

/// Receives the decoded connectivity.
pub trait ConnectivitySink {
    /// Called once per real vertex, in traversal order: the k-th call is
    /// vertex id k. `prediction` names only earlier ids. Isolated vertices (in
    /// no triangle) come last, with `Prediction::None` or `Delta(prev)`.
    fn vertex(&mut self, prediction: Prediction) -> Result<(), Error>;
    /// Called once per real (non-virtual) triangle, corners as vertex ids, in
    /// the input's orientation (corner cycle preserved). Its vertices have
    /// all been reported before.
    fn triangle(&mut self, corners: [u32; 3]) -> Result<(), Error>;
}

/// CLERS symbol `C`: the tip is a new vertex.
pub const SYMBOL_C: u32 = 0;
/// CLERS symbol `L`: the tip is the border vertex before the gate.
pub const SYMBOL_L: u32 = 1;
/// CLERS symbol `E`: the triangle closes the current loop.
pub const SYMBOL_E: u32 = 2;
/// CLERS symbol `R`: the tip is the border vertex after the gate.
pub const SYMBOL_R: u32 = 3;
/// CLERS symbol `S`: the tip is elsewhere on the current loop (split).
pub const SYMBOL_S: u32 = 4;
/// Symbol `M`: the tip is on a loop waiting on the stack (merge, handle).
pub const SYMBOL_M: u32 = 5;
const SYMBOLS: usize = 6;
/// Symbol contexts: the three previous symbols.
const CONTEXTS: usize = SYMBOLS * SYMBOLS * SYMBOLS;

/// Where the tip of an `S` or `M` triangle lies on a loop: `distance` border
/// steps from the loop's gate element, forwards (along the border direction)
/// or backwards.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Offset {
    /// Walk backwards (towards the previous elements).
    pub backward: bool,
    /// Number of steps.
    pub distance: u32,
}

/// The adaptive models of the CONN chunk and its syntax elements, shared by
/// the encoder (which passes values) and the decoder (which gets them back).
#[derive(Debug, Clone)]
pub struct ConnectivityModels {
    /// Binarised symbol decisions, by the three previous symbols.
    decision: [[BitModel; 5]; CONTEXTS],
    history: [u32; 3],
    virtual_tip: BitModel,
    split_backward: BitModel,
    split_distance: [UIntModel; 2],
    merge_loop: UIntModel,
    merge_backward: BitModel,
    merge_distance: UIntModel,
}

impl Default for ConnectivityModels {
    fn default() -> Self {
        Self::new()
    }
}

impl ConnectivityModels {
    /// Fresh models (the state at the start of the chunk).
    pub const fn new() -> Self {
        ConnectivityModels {
            decision: [[BitModel::new(); 5]; CONTEXTS],
            history: [SYMBOL_C; 3],
            virtual_tip: BitModel::new(),
            split_backward: BitModel::new(),
            split_distance: [UIntModel::new(), UIntModel::new()],
            merge_loop: UIntModel::new(),
            merge_backward: BitModel::new(),
            merge_distance: UIntModel::new(),
        }
    }

    /// Starts a component: the symbol history becomes `C C C`.
    pub fn start_component(&mut self) {
        self.history = [SYMBOL_C; 3];
    }

    /// Codes one CLERS(M) symbol: the decisions "C?", "R?", "L?", "E?",
    /// "M (else S)?" in that order, each with a context per triple of previous
    /// symbols, stopping at the first 1.
    pub fn symbol<C: BitCoder>(&mut self, c: &mut C, symbol: u32) -> u32 {
        let ctx = &mut self.decision[((self.history[0] * SYMBOLS as u32 + self.history[1])
            * SYMBOLS as u32
            + self.history[2]) as usize];
        const ORDER: [u32; 4] = [SYMBOL_C, SYMBOL_R, SYMBOL_L, SYMBOL_E];
        let mut out = SYMBOL_S;
        let mut decided = false;
        for (i, &s) in ORDER.iter().enumerate() {
            if c.bit(&mut ctx[i], (symbol == s) as u32) != 0 {
                out = s;
                decided = true;
                break;
            }
        }
        if !decided && c.bit(&mut ctx[4], (symbol == SYMBOL_M) as u32) != 0 {
            out = SYMBOL_M;
        }
        self.history = [self.history[1], self.history[2], out];
        out
    }

    /// Codes whether the new tip of a `C` is a virtual vertex (only coded when
    /// both gate vertices are real).
    pub fn virtual_tip<C: BitCoder>(&mut self, c: &mut C, is_virtual: bool) -> bool {
        c.bit(&mut self.virtual_tip, is_virtual as u32) != 0
    }

    /// Codes the tip offset of an `S`: the direction bit, then the distance
    /// minus its minimum (3 forwards, 2 backwards) with a model per direction.
    pub fn split_offset<C: BitCoder>(&mut self, c: &mut C, offset: Offset) -> Offset {
        let backward = c.bit(&mut self.split_backward, offset.backward as u32) != 0;
        let min = if backward { 2 } else { 3 };
        let d = self.split_distance[backward as usize].code(c, offset.distance.wrapping_sub(min));
        Offset {
            backward,
            distance: d.saturating_add(min),
        }
    }

    /// Codes the loop of an `M` (its position on the stack counted from the
    /// top, 0 = top) and the tip offset in it from that loop's gate.
    pub fn merge<C: BitCoder>(&mut self, c: &mut C, depth: u32, offset: Offset) -> (u32, Offset) {
        let depth = self.merge_loop.code(c, depth);
        let backward = c.bit(&mut self.merge_backward, offset.backward as u32) != 0;
        let distance = self.merge_distance.code(c, offset.distance);
        (depth, Offset { backward, distance })
    }
}

/// Vertex references in the border: real ids are `>= 0`, the i-th virtual
/// vertex is `-1 - i`.
fn real(v: i32) -> Option<u32> {
    if v >= 0 {
        Some(v as u32)
    } else {
        None
    }
}

/// The border: elements in a doubly linked list, and the stack of loops.
struct Border<'a> {
    vertex: &'a mut [i32],
    next: &'a mut [i32],
    prev: &'a mut [i32],
    /// Far vertex of the decoded triangle across the edge `e -> next(e)`.
    opp: &'a mut [i32],
    used: usize,
    /// Head of the list of removed elements (linked through `next`), -1 if empty.
    free: i32,
    live: usize,
    most_live: usize,
    stack_gate: &'a mut [i32],
    /// Element count of each stacked loop; -1 once merged away.
    stack_len: &'a mut [i32],
    stack_top: usize,
    most_stacked: usize,
    budget: u64,
}

impl<'a> Border<'a> {
    /// Takes a removed element if there is one, else a fresh one; fails when
    /// more elements are alive than the header declared.
    fn new_element(&mut self, vertex: i32, opp: i32) -> Result<usize, Error> {
        let e = if self.free >= 0 {
            let e = self.free as usize;
            self.free = self.next[e];
            e
        } else {
            let e = self.used;
            if e >= self.vertex.len() {
                return Err(CORRUPT);
            }
            self.used += 1;
            e
        };
        self.live += 1;
        self.most_live = self.most_live.max(self.live);
        self.vertex[e] = vertex;
        self.opp[e] = opp;
        self.next[e] = e as i32;
        self.prev[e] = e as i32;
        Ok(e)
    }

    /// Returns an element that left the border to the free list.
    fn remove(&mut self, e: usize) {
        self.next[e] = self.free;
        self.prev[e] = -1;
        self.free = e as i32;
        self.live = self.live.saturating_sub(1);
    }

    /// Reads a link; every stored link is below `used`, but check anyway.
    fn link(list: &[i32], e: usize) -> Result<usize, Error> {
        match list.get(e) {
            Some(&n) if n >= 0 => Ok(n as usize),
            _ => Err(CORRUPT),
        }
    }

    fn next_of(&self, e: usize) -> Result<usize, Error> {
        Self::link(self.next, e)
    }

    fn prev_of(&self, e: usize) -> Result<usize, Error> {
        Self::link(self.prev, e)
    }

    fn join(&mut self, a: usize, b: usize) {
        self.next[a] = b as i32;
        self.prev[b] = a as i32;
    }

    /// Walks `offset` from `from` on a loop of `len` elements; the walk must
    /// be the shorter way round (`2 * distance <= len`) and stay in budget.
    fn walk(&mut self, from: usize, len: u32, offset: Offset) -> Result<usize, Error> {
        let d = offset.distance;
        if d == 0 || u64::from(d) * 2 > u64::from(len) || u64::from(d) > self.budget {
            return Err(CORRUPT);
        }
        self.budget -= u64::from(d);
        let mut e = from;
        for _ in 0..d {
            e = if offset.backward {
                self.prev_of(e)?
            } else {
                self.next_of(e)?
            };
        }
        Ok(e)
    }

    fn push(&mut self, gate: usize, len: u32) -> Result<(), Error> {
        if self.stack_top >= self.stack_gate.len() || len > i32::MAX as u32 {
            return Err(CORRUPT);
        }
        self.stack_gate[self.stack_top] = gate as i32;
        self.stack_len[self.stack_top] = len as i32;
        self.stack_top += 1;
        self.most_stacked = self.most_stacked.max(self.stack_top);
        Ok(())
    }

    /// Pops the next live loop: `(gate, len)`, or `None` when the component
    /// is finished.
    fn pop(&mut self) -> Option<(usize, u32)> {
        while self.stack_top > 0 {
            self.stack_top -= 1;
            let len = self.stack_len[self.stack_top];
            if len > 0 {
                return Some((self.stack_gate[self.stack_top] as usize, len as u32));
            }
        }
        None
    }
}

/// Counters and the sink: what comes out of the decoder.
struct Output<'s, S: ConnectivitySink> {
    sink: &'s mut S,
    real_vertices: u32,
    virtual_vertices: u32,
    real_triangles: u32,
    virtual_triangles: u32,
    counts: ConnectivityCounts,
}

impl<'s, S: ConnectivitySink> Output<'s, S> {
    fn real_vertex(&mut self, prediction: Prediction) -> Result<i32, Error> {
        if self.real_vertices >= self.counts.vertex_count {
            return Err(CORRUPT);
        }
        self.sink.vertex(prediction)?;
        self.real_vertices += 1;
        Ok((self.real_vertices - 1) as i32)
    }

    fn virtual_vertex(&mut self) -> Result<i32, Error> {
        if self.virtual_vertices >= self.counts.virtual_vertex_count {
            return Err(CORRUPT);
        }
        self.virtual_vertices += 1;
        Ok(-(self.virtual_vertices as i32))
    }

    /// The prediction for the first vertex of a component or an isolated one.
    fn after_previous(&self) -> Prediction {
        if self.real_vertices == 0 {
            Prediction::None
        } else {
            Prediction::Delta(self.real_vertices - 1)
        }
    }

    fn triangle(&mut self, a: i32, b: i32, c: i32) -> Result<(), Error> {
        match (real(a), real(b), real(c)) {
            (Some(a), Some(b), Some(c)) => {
                if self.real_triangles >= self.counts.triangle_count || a == b || b == c || a == c {
                    return Err(CORRUPT);
                }
                self.real_triangles += 1;
                self.sink.triangle([a, b, c])
            }
            _ => {
                if self.virtual_triangles >= self.counts.virtual_triangle_count {
                    return Err(CORRUPT);
                }
                self.virtual_triangles += 1;
                Ok(())
            }
        }
    }
}

/// The prediction of a new real tip entered through the gate `right -> left`
/// of the decoded triangle `(right, left, opposite)`.
fn tip_prediction(left: i32, right: i32, opposite: i32, fallback: Prediction) -> Prediction {
    match (real(left), real(right), real(opposite)) {
        (Some(left), Some(right), Some(opposite)) => Prediction::Parallelogram {
            left,
            right,
            opposite,
        },
        (Some(l), Some(r), None) => Prediction::Average(l, r),
        (Some(v), None, _) | (None, Some(v), _) => Prediction::Delta(v),
        (None, None, _) => fallback,
    }
}

/// Decodes the CONN chunk, reporting vertices and triangles to `sink`, and
/// returns how much of its scratch the traversal used.
///
/// `scratch` must hold at least [`scratch_words`] words. Fails with
/// `Error::Corrupt { chunk: CONN }` on any inconsistency, including a
/// stream that does not end exactly at the chunk's end or a border or stack
/// larger than `counts` declares, and passes on the sink's errors.
pub fn decode<S: ConnectivitySink>(
    chunk: &[u8],
    counts: &ConnectivityCounts,
    scratch: &mut [i32],
    sink: &mut S,
) -> Result<Usage, Error> {
    counts.validate()?;
    let needed = scratch_words(counts).ok_or(Error::InvalidHeader)?;
    if scratch.len() < needed {
        return Err(Error::WorkTooSmall {
            needed,
            given: scratch.len(),
        });
    }
    let t_all = counts.all_triangles().ok_or(Error::InvalidHeader)?;
    let elements = counts.border_elements as usize;
    let stack = counts.stack_depth as usize;
    let (vertex, rest) = scratch.split_at_mut(elements);
    let (next, rest) = rest.split_at_mut(elements);
    let (prev, rest) = rest.split_at_mut(elements);
    let (opp, rest) = rest.split_at_mut(elements);
    let (stack_gate, rest) = rest.split_at_mut(stack);
    let (stack_len, _) = rest.split_at_mut(stack);
    let mut b = Border {
        vertex,
        next,
        prev,
        opp,
        used: 0,
        free: -1,
        live: 0,
        most_live: 0,
        stack_gate,
        stack_len,
        stack_top: 0,
        most_stacked: 0,
        budget: walk_budget(counts),
    };
    let mut out = Output {
        sink,
        real_vertices: 0,
        virtual_vertices: 0,
        real_triangles: 0,
        virtual_triangles: 0,
        counts: *counts,
    };
    let mut dec = RangeDecoder::new(chunk);
    let mut m = ConnectivityModels::new();
    let mut steps = 0usize;

    while steps < t_all {
        // A component starts with a real triangle of three new vertices.
        m.start_component();
        let first = out.after_previous();
        let v0 = out.real_vertex(first)?;
        let v1 = out.real_vertex(Prediction::Delta(v0 as u32))?;
        let v2 = out.real_vertex(Prediction::Average(v0 as u32, v1 as u32))?;
        out.triangle(v0, v1, v2)?;
        steps += 1;
        let e0 = b.new_element(v0, v2)?;
        let e1 = b.new_element(v1, v0)?;
        let e2 = b.new_element(v2, v1)?;
        b.join(e0, e1);
        b.join(e1, e2);
        b.join(e2, e0);
        let mut gate = e0;
        let mut len: u32 = 3;
        loop {
            if steps >= t_all {
                return Err(CORRUPT);
            }
            steps += 1;
            let symbol = m.symbol(&mut dec, 0);
            if dec.is_corrupt() {
                return Err(CORRUPT);
            }
            let ue = gate;
            let we = b.next_of(ue)?;
            let u = b.vertex[ue];
            let w = b.vertex[we];
            match symbol {
                SYMBOL_C => {
                    let is_virtual = if u >= 0 && w >= 0 {
                        m.virtual_tip(&mut dec, false)
                    } else {
                        false
                    };
                    let x = if is_virtual {
                        out.virtual_vertex()?
                    } else {
                        let fallback = out.after_previous();
                        out.real_vertex(tip_prediction(w, u, b.opp[ue], fallback))?
                    };
                    out.triangle(u, x, w)?;
                    let xe = b.new_element(x, u)?;
                    b.opp[ue] = w;
                    b.join(ue, xe);
                    b.join(xe, we);
                    gate = xe;
                    len += 1;
                }
                SYMBOL_L => {
                    if len < 4 {
                        return Err(CORRUPT);
                    }
                    let pe = b.prev_of(ue)?;
                    out.triangle(u, b.vertex[pe], w)?;
                    b.opp[pe] = u;
                    b.join(pe, we);
                    b.remove(ue);
                    gate = pe;
                    len -= 1;
                }
                SYMBOL_R => {
                    if len < 4 {
                        return Err(CORRUPT);
                    }
                    let ne = b.next_of(we)?;
                    out.triangle(u, b.vertex[ne], w)?;
                    b.opp[ue] = w;
                    b.join(ue, ne);
                    b.remove(we);
                    len -= 1;
                }
                SYMBOL_E => {
                    if len != 3 {
                        return Err(CORRUPT);
                    }
                    let pe = b.prev_of(ue)?;
                    out.triangle(u, b.vertex[pe], w)?;
                    b.remove(pe);
                    b.remove(ue);
                    b.remove(we);
                    match b.pop() {
                        Some((g, l)) => {
                            gate = g;
                            len = l;
                        }
                        None => break,
                    }
                }
                SYMBOL_S | SYMBOL_M => {
                    // `split`: the forward position of the tip on the current
                    // loop; `merged`: the length of the loop merged in.
                    let (xe, split, merged) = if symbol == SYMBOL_S {
                        let offset = m.split_offset(
                            &mut dec,
                            Offset {
                                backward: false,
                                distance: 0,
                            },
                        );
                        // The tip is neither a gate end nor an L / R tip.
                        let min = if offset.backward { 2 } else { 3 };
                        if dec.is_corrupt() || offset.distance < min || len < 5 {
                            return Err(CORRUPT);
                        }
                        // The walk checks 2 * distance <= len.
                        let xe = b.walk(ue, len, offset)?;
                        let k = if offset.backward {
                            len - offset.distance
                        } else {
                            offset.distance
                        };
                        (xe, k, 0)
                    } else {
                        let (depth, offset) = m.merge(
                            &mut dec,
                            0,
                            Offset {
                                backward: false,
                                distance: 0,
                            },
                        );
                        if dec.is_corrupt() || depth as usize >= b.stack_top {
                            return Err(CORRUPT);
                        }
                        let at = b.stack_top - 1 - depth as usize;
                        let other_len = b.stack_len[at];
                        if other_len <= 0 {
                            return Err(CORRUPT);
                        }
                        let g = b.stack_gate[at] as usize;
                        let xe = if offset.distance == 0 {
                            g
                        } else {
                            b.walk(g, other_len as u32, offset)?
                        };
                        b.stack_len[at] = -1;
                        (xe, 0, other_len as u32)
                    };
                    let x = b.vertex[xe];
                    if x == u || x == w {
                        return Err(CORRUPT);
                    }
                    out.triangle(u, x, w)?;
                    // u -> x ... (x's old successors); x' -> w ... (x's old
                    // predecessor) -> x'.
                    let ye = b.prev_of(xe)?;
                    let xe2 = b.new_element(x, u)?;
                    b.opp[ue] = w;
                    b.join(ye, xe2);
                    b.join(xe2, we);
                    b.join(ue, xe);
                    if symbol == SYMBOL_S {
                        b.push(ue, len - split + 1)?;
                        len = split;
                    } else {
                        len = len.checked_add(merged + 1).ok_or(CORRUPT)?;
                    }
                    gate = xe2;
                }
                _ => return Err(CORRUPT),
            }
        }
    }
    if !dec.finish()
        || out.real_triangles != counts.triangle_count
        || out.virtual_triangles != counts.virtual_triangle_count
        || out.virtual_vertices != counts.virtual_vertex_count
    {
        return Err(CORRUPT);
    }
    while out.real_vertices < counts.vertex_count {
        let p = out.after_previous();
        out.real_vertex(p)?;
    }
    Ok(Usage {
        border_elements: b.most_live as u32,
        stack_depth: b.most_stacked as u32,
    })
}
