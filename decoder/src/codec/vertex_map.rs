//! The VMAP chunk (FORMAT.md section 5.1): for every coded vertex in
//! traversal order, whether it is an *alias* (a further fan of a vertex the
//! connectivity had to cut, sharing an earlier geometry vertex's position)
//! and, for every other one, the *members* of its geometry vertex: the
//! output vertices it stands for (several where input vertices were welded),
//! as ranks among the output indices not used yet when the file keeps the
//! input's order.
//!
//! Every syntax element is gated by the header: without aliases no alias bit
//! is coded, without extra members no member count, and a file that codes
//! nothing here (reordered, manifold, indexed) has an empty chunk.

use crate::codec::entropy::{code_uniform, BitCoder, BitModel, RangeDecoder, SIntModel, UIntModel};
use crate::codec::format::Chunk;
use crate::codec::permutation::{code_rank, Fenwick};
use crate::Error;

/// What the header says about the vertex map.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct VertexMapCounts {
    /// Output vertices (V).
    pub vertices: u32,
    /// Coded vertices (C).
    pub coded: u32,
    /// Aliases among them (A).
    pub aliases: u32,
    /// Members carry output indices (the file keeps the input's order).
    pub keeps_order: bool,
}

impl VertexMapCounts {
    /// Geometry vertices (G = C - A).
    pub fn geometry(&self) -> u32 {
        self.coded.saturating_sub(self.aliases)
    }

    /// Output vertices beyond each geometry vertex's first member (E = V - G).
    pub fn extras(&self) -> u32 {
        self.vertices.saturating_sub(self.geometry())
    }

    /// True if the chunk codes anything (else it is empty).
    pub fn codes_anything(&self) -> bool {
        self.keeps_order || self.aliases > 0 || self.extras() > 0
    }
}

/// The adaptive models of the VMAP stream.
#[derive(Debug, Clone)]
pub struct VertexMapModels {
    /// Mode 0 (uniform ranks) or 1 (predicted ranks), once per chunk.
    pub mode: BitModel,
    /// "This coded vertex is an alias".
    pub alias: BitModel,
    /// Members beyond the first, per geometry vertex.
    pub extra: UIntModel,
    /// Rank differences of first members (mode 1).
    pub first: SIntModel,
    /// Rank differences of further members (mode 1).
    pub member: SIntModel,
}

impl Default for VertexMapModels {
    fn default() -> Self {
        VertexMapModels {
            mode: BitModel::new(),
            alias: BitModel::new(),
            extra: UIntModel::new(),
            first: SIntModel::new(),
            member: SIntModel::new(),
        }
    }
}

impl VertexMapModels {
    /// Codes whether a coded vertex is an alias and, if it is, the geometry
    /// vertex it shares (uniform among the `geometry_so_far` ones decoded
    /// before it). Nothing is coded when the file has no alias or no
    /// geometry vertex precedes.
    pub fn alias<C: BitCoder>(
        &mut self,
        c: &mut C,
        any: bool,
        geometry_so_far: u32,
        owner: Option<u32>,
    ) -> Option<u32> {
        if !any || geometry_so_far == 0 {
            return None;
        }
        if c.bit(&mut self.alias, owner.is_some() as u32) == 0 {
            return None;
        }
        Some(code_uniform(c, owner.unwrap_or(0), geometry_so_far))
    }

    /// Codes a geometry vertex's member count (at least 1): nothing when
    /// the file has no extra member.
    pub fn member_count<C: BitCoder>(&mut self, c: &mut C, any: bool, count: u32) -> u32 {
        if !any {
            return 1;
        }
        self.extra.code(c, count.wrapping_sub(1)).saturating_add(1)
    }

    /// Codes a member's rank among the `remaining` unused output indices
    /// (`first`: the geometry vertex's first member), predicted as in
    /// [`code_rank`].
    pub fn rank<C: BitCoder>(
        &mut self,
        c: &mut C,
        mode: u32,
        first: bool,
        rank: u32,
        predicted: u32,
        remaining: u32,
    ) -> u32 {
        let delta = if first {
            &mut self.first
        } else {
            &mut self.member
        };
        code_rank(c, delta, mode, rank, predicted, remaining)
    }
}

/// Where [`decode`] writes.
pub struct VertexMapOut<'a> {
    /// Per coded vertex (C words): its geometry vertex.
    pub geometry: &'a mut [i32],
    /// Every geometry vertex's members, back to back in geometry order (V
    /// words).
    pub members: &'a mut [i32],
    /// Per geometry vertex where its members start, and V at the end (G + 1
    /// words); empty when the file has no extra member.
    pub starts: &'a mut [i32],
    /// Per extra member: its output index and its geometry vertex (2 E
    /// words).
    pub duplicates: &'a mut [i32],
    /// Scratch for the Fenwick tree (V + 1 words).
    pub fenwick: &'a mut [i32],
}

/// Decodes the VMAP chunk.
pub fn decode(chunk: &[u8], counts: &VertexMapCounts, out: VertexMapOut<'_>) -> Result<(), Error> {
    let corrupt = Chunk::Vmap.corrupt();
    let v = counts.vertices as usize;
    let total = counts.geometry() as usize;
    let extras = counts.extras() > 0;
    let too_small = Error::WorkTooSmall {
        needed: v,
        given: 0,
    };
    if out.geometry.len() < counts.coded as usize
        || out.members.len() < v
        || (extras && out.starts.len() <= total)
        || out.duplicates.len() < 2 * counts.extras() as usize
    {
        return Err(too_small);
    }
    if !counts.codes_anything() {
        // Manifold, indexed and reordered: coded vertex i is output i.
        if !chunk.is_empty() {
            return Err(corrupt);
        }
        for (i, (g, m)) in out
            .geometry
            .iter_mut()
            .zip(out.members.iter_mut())
            .enumerate()
            .take(v)
        {
            *g = i as i32;
            *m = i as i32;
        }
        return Ok(());
    }
    let mut fen = Fenwick::new_full(out.fenwick, v).ok_or(too_small)?;
    let mut rd = RangeDecoder::new(chunk);
    let mut models = VertexMapModels::default();
    let mode = if counts.keeps_order {
        rd.bit(&mut models.mode, 0)
    } else {
        0
    };
    let mut geometry = 0usize;
    let mut n = 0usize;
    let mut duplicates = 0usize;
    let mut prev = 0usize;
    for x in 0..counts.coded as usize {
        let any_alias = counts.aliases > 0;
        if let Some(owner) = models.alias(&mut rd, any_alias, geometry as u32, None) {
            out.geometry[x] = owner as i32;
            continue;
        }
        if geometry >= total {
            return Err(corrupt);
        }
        out.geometry[x] = geometry as i32;
        let m = models.member_count(&mut rd, extras, 0) as usize;
        // Every geometry vertex after this one needs a member of its own.
        if m > v - n - (total - geometry - 1) {
            return Err(corrupt);
        }
        if extras {
            out.starts[geometry] = n as i32;
        }
        for j in 0..m {
            let index = if counts.keeps_order {
                let remaining = (v - n) as u32;
                let predicted = if n == 0 { 0 } else { fen.rank(prev) as u32 };
                let rank = models.rank(&mut rd, mode, j == 0, 0, predicted, remaining);
                let index = fen.select(rank as usize).ok_or(corrupt)?;
                fen.remove(index);
                index
            } else {
                n
            };
            out.members[n] = index as i32;
            if j > 0 {
                out.duplicates[2 * duplicates] = index as i32;
                out.duplicates[2 * duplicates + 1] = geometry as i32;
                duplicates += 1;
            }
            n += 1;
            prev = index;
        }
        geometry += 1;
    }
    if geometry != total || n != v || !rd.finish() {
        return Err(corrupt);
    }
    if extras {
        out.starts[total] = v as i32;
    }
    Ok(())
}
