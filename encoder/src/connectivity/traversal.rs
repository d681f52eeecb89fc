//! The EdgeBreaker traversal (the cut-border walk that the decoder undoes):
//! takes a [`CornerTable`], gives the CONN stream's symbols (C, L, E, R, S,
//! M with their offsets, coded with the decoder's own models) and the order
//! in which the vertices are first reached.
//!
//! Each component starts on a triangle of its own; each step codes the
//! triangle across the current *gate* (a border edge) by what it shares
//! with the coded region: a new tip vertex (C), its left or right edge (L,
//! R), both (E: the loop is done; the next loop comes off the stack), or a
//! tip already on the border: on the current loop (S, a split: the loop's
//! rest is stacked) or on a stacked loop (M, a merge, as handles make).

use super::mesh::{next, prev, CornerTable};
use super::ConnectivityError;
use crate::bitstream::range::RangeEncoder;
use dymesh_decoder::codec::connectivity::{
    ConnectivityModels, Offset, SYMBOL_C, SYMBOL_E, SYMBOL_L, SYMBOL_M, SYMBOL_R, SYMBOL_S,
};

/// Symbol counts and border walk length of one encoding.
#[derive(Debug, Clone, Default)]
pub(super) struct Stats {
    /// Per symbol, indexed by `SYMBOL_*`.
    pub symbols: [u32; 6],
    /// Border steps walked by `S` and `M` offsets.
    pub walked: u64,
}

/// What the traversal gives.
pub(super) struct Traversed {
    /// The CONN chunk.
    pub bytes: Vec<u8>,
    /// `order[id]`: input vertex first reached as the `id`-th (isolated
    /// vertices last, in input order).
    pub order: Vec<u32>,
    /// Per real triangle in the order the decoder outputs them, its corners
    /// in the order of the decoder's corner cycle.
    pub corners: Vec<[u32; 3]>,
    /// What it coded.
    pub stats: Stats,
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
    fn new(corners: usize) -> Border {
        Border {
            vertex: Vec::new(),
            next: Vec::new(),
            prev: Vec::new(),
            across: Vec::new(),
            element_of: vec![usize::MAX; corners],
            stack_pos: Vec::new(),
            stack: Vec::new(),
        }
    }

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

    /// The next live stacked loop's gate and length.
    fn pop(&mut self) -> Option<(usize, u32)> {
        while let Some((g, l, alive)) = self.stack.pop() {
            if alive {
                self.stack_pos[g] = usize::MAX;
                return Some((g, l));
            }
        }
        None
    }
}

fn internal(reason: &str) -> ConnectivityError {
    ConnectivityError::Internal {
        reason: reason.into(),
    }
}

/// Runs the traversal over every component of `mesh`.
pub(super) fn traverse(mesh: &CornerTable) -> Result<Traversed, ConnectivityError> {
    let mut t = Traversal {
        mesh,
        enc: RangeEncoder::new(),
        models: ConnectivityModels::new(),
        tri_done: vec![false; mesh.corners.len() / 3],
        vertex_done: vec![false; mesh.all_vertices()],
        order: Vec::with_capacity(mesh.real_vertices),
        corners: Vec::with_capacity(mesh.real_triangles),
        border: Border::new(mesh.corners.len()),
        stats: Stats::default(),
        gate: 0,
        len: 0,
    };
    for start in 0..mesh.real_triangles {
        if t.tri_done[start] {
            continue;
        }
        t.start_component(start);
        while t.step()? {}
    }
    if t.tri_done.iter().any(|&d| !d) {
        return Err(internal("triangles left uncoded"));
    }
    // Isolated vertices last, in input order.
    let vertex_done = &t.vertex_done;
    t.order
        .extend((0..mesh.real_vertices as u32).filter(|&v| !vertex_done[v as usize]));
    Ok(Traversed {
        bytes: t.enc.finish(),
        order: t.order,
        corners: t.corners,
        stats: t.stats,
    })
}

/// The traversal's state.
struct Traversal<'m> {
    mesh: &'m CornerTable,
    enc: RangeEncoder,
    models: ConnectivityModels,
    tri_done: Vec<bool>,
    vertex_done: Vec<bool>,
    order: Vec<u32>,
    corners: Vec<[u32; 3]>,
    border: Border,
    stats: Stats,
    /// The border element whose edge leads to the next triangle.
    gate: usize,
    /// Elements of the current loop.
    len: u32,
}

impl Traversal<'_> {
    fn is_real(&self, v: u32) -> bool {
        (v as usize) < self.mesh.real_vertices
    }

    fn symbol(&mut self, symbol: u32) {
        let s = self.models.symbol(&mut self.enc, symbol);
        self.stats.symbols[s as usize] += 1;
    }

    /// Codes triangle `start` as the first of a component: its three
    /// vertices make the first loop.
    fn start_component(&mut self, start: usize) {
        let mesh = self.mesh;
        let (corners, opp) = (&mesh.corners, &mesh.opp);
        self.models.start_component();
        self.tri_done[start] = true;
        // Start on a gate with a real triangle across it, if there is one:
        // the first tip then gets a parallelogram prediction.
        let c0 = (0..3)
            .map(|r| 3 * start + r)
            .find(|&c| opp[prev(c)] < 3 * self.mesh.real_triangles)
            .unwrap_or(3 * start);
        let (c1, c2) = (next(c0), prev(c0));
        self.corners.push([c0 as u32, c1 as u32, c2 as u32]);
        for c in [c0, c1, c2] {
            self.vertex_done[corners[c] as usize] = true;
            self.order.push(corners[c]);
        }
        // Element i sits on corner ci; its edge ci -> ci+1 is opposite ci+2.
        let b = &mut self.border;
        let e0 = b.element(corners[c0], opp[c2]);
        let e1 = b.element(corners[c1], opp[c0]);
        let e2 = b.element(corners[c2], opp[c1]);
        b.join(e0, e1);
        b.join(e1, e2);
        b.join(e2, e0);
        self.gate = e0;
        self.len = 3;
    }

    /// Codes the triangle across the gate; `false` once the component is done.
    fn step(&mut self) -> Result<bool, ConnectivityError> {
        let mesh = self.mesh;
        let (corners, opp) = (&mesh.corners, &mesh.opp);
        let c = self.border.across[self.gate];
        if self.tri_done[c / 3] {
            return Err(internal("gate leads to a coded triangle"));
        }
        self.tri_done[c / 3] = true;
        if c / 3 < mesh.real_triangles {
            // The decoder's (u, x, w): u -> w is the gate, x the tip.
            self.corners
                .push([prev(c) as u32, c as u32, next(c) as u32]);
        }
        let x = corners[c];
        let left_done = self.tri_done[opp[next(c)] / 3];
        let right_done = self.tri_done[opp[prev(c)] / 3];
        match (left_done, right_done) {
            (true, true) => return Ok(self.end()),
            (true, false) => self.left(c),
            (false, true) => self.right(c),
            (false, false) if !self.vertex_done[x as usize] => self.create(c),
            (false, false) => self.split_or_merge(c)?,
        }
        Ok(true)
    }

    /// E: the loop is done; carries on with the next stacked loop, if any.
    fn end(&mut self) -> bool {
        self.symbol(SYMBOL_E);
        match self.border.pop() {
            Some((g, l)) => {
                self.gate = g;
                self.len = l;
                true
            }
            None => false,
        }
    }

    /// L: the triangle's left edge was on the border.
    fn left(&mut self, c: usize) {
        self.symbol(SYMBOL_L);
        let b = &mut self.border;
        let (ue, we) = (self.gate, b.next[self.gate]);
        let pe = b.prev[ue];
        b.set_across(pe, self.mesh.opp[prev(c)]);
        b.join(pe, we);
        self.gate = pe;
        self.len -= 1;
    }

    /// R: the triangle's right edge was on the border.
    fn right(&mut self, c: usize) {
        self.symbol(SYMBOL_R);
        let b = &mut self.border;
        let (ue, we) = (self.gate, b.next[self.gate]);
        let ne = b.next[we];
        b.set_across(ue, self.mesh.opp[next(c)]);
        b.join(ue, ne);
        self.len -= 1;
    }

    /// C: a new tip vertex, which joins the loop.
    fn create(&mut self, c: usize) {
        self.symbol(SYMBOL_C);
        let mesh = self.mesh;
        let (x, opp) = (mesh.corners[c], &mesh.opp);
        let (ue, we) = (self.gate, self.border.next[self.gate]);
        let (u, w) = (self.border.vertex[ue], self.border.vertex[we]);
        if self.is_real(u) && self.is_real(w) {
            let virtual_tip = !self.is_real(x);
            self.models.virtual_tip(&mut self.enc, virtual_tip);
        }
        self.vertex_done[x as usize] = true;
        if self.is_real(x) {
            self.order.push(x);
        }
        let b = &mut self.border;
        let xe = b.element(x, opp[prev(c)]);
        b.set_across(ue, opp[next(c)]);
        b.join(ue, xe);
        b.join(xe, we);
        self.gate = xe;
        self.len += 1;
    }

    /// S or M: the tip is on the border already, on the current loop (a
    /// split) or on a stacked one (a merge).
    fn split_or_merge(&mut self, c: usize) -> Result<(), ConnectivityError> {
        let mesh = self.mesh;
        let (x, opp) = (mesh.corners[c], &mesh.opp);
        let xe = self.tip_element(c)?;
        let ue = self.gate;
        let we = self.border.next[ue];
        let split = match self.offset_on_current_loop(xe) {
            Some(offset) => {
                self.symbol(SYMBOL_S);
                self.models.split_offset(&mut self.enc, offset);
                self.stats.walked += u64::from(offset.distance);
                Some(if offset.backward {
                    self.len - offset.distance
                } else {
                    offset.distance
                })
            }
            None => {
                self.merge(xe)?;
                None
            }
        };
        let b = &mut self.border;
        let ye = b.prev[xe];
        let xe2 = b.element(x, opp[prev(c)]);
        b.set_across(ue, opp[next(c)]);
        b.join(ye, xe2);
        b.join(xe2, we);
        b.join(ue, xe);
        if let Some(k) = split {
            b.stack_pos[ue] = b.stack.len();
            b.stack.push((ue, self.len - k + 1, true));
            self.len = k;
        }
        self.gate = xe2;
        Ok(())
    }

    /// The tip's border element: turning around the tip from triangle `c`
    /// across the edge u-x until a coded triangle.
    fn tip_element(&self, c: usize) -> Result<usize, ConnectivityError> {
        let mesh = self.mesh;
        let (corners, opp) = (&mesh.corners, &mesh.opp);
        let mut cx = c;
        let mut turns = 0usize;
        let xe = loop {
            let e = next(cx);
            let o = opp[e];
            if self.tri_done[o / 3] {
                break self.border.element_of[e];
            }
            cx = next(o);
            turns += 1;
            if turns > corners.len() {
                return Err(internal("fan walk does not end"));
            }
        };
        if xe == usize::MAX || self.border.vertex[xe] != corners[c] {
            return Err(internal("tip not on the border"));
        }
        Ok(xe)
    }

    /// Where element `xe` is on the current loop from the gate (both ways,
    /// at most half the loop), if it is on it.
    fn offset_on_current_loop(&self, xe: usize) -> Option<Offset> {
        let b = &self.border;
        let (mut f, mut r) = (self.gate, self.gate);
        for distance in 1..=self.len / 2 {
            f = b.next[f];
            r = b.prev[r];
            if f == xe {
                return Some(Offset {
                    backward: false,
                    distance,
                });
            }
            if r == xe {
                return Some(Offset {
                    backward: true,
                    distance,
                });
            }
        }
        None
    }

    /// M: element `xe` is on a stacked loop, which joins the current one.
    fn merge(&mut self, xe: usize) -> Result<(), ConnectivityError> {
        // Find the stacked loop's gate.
        let b = &self.border;
        let mut e = xe;
        let mut d = 0u32;
        while b.stack_pos[e] == usize::MAX {
            e = b.next[e];
            d += 1;
            if d as usize > b.vertex.len() {
                return Err(internal("tip on no loop"));
            }
        }
        let at = b.stack_pos[e];
        let (g, l2, alive) = b.stack[at];
        if g != e || !alive {
            return Err(internal("stale loop stack"));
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
        let depth = (b.stack.len() - 1 - at) as u32;
        self.symbol(SYMBOL_M);
        self.models.merge(&mut self.enc, depth, offset);
        self.stats.walked += u64::from(offset.distance);
        let b = &mut self.border;
        b.stack[at].2 = false;
        b.stack_pos[g] = usize::MAX;
        self.len += l2 + 1;
        Ok(())
    }
}
