//! The TRIS chunk: along the decoding order of the coded triangles, each
//! corner's member (where its geometry vertex has several) and each
//! triangle's group; then the side triangles. Coded with the decoder's own
//! models ([`TriangleModels`]).

use super::range::RangeEncoder;
use dymesh_decoder::codec::triangles::{MemberCursor, TriangleModels};

/// A corner of a coded triangle: its geometry vertex and the member of it
/// that the corner names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Corner {
    /// Geometry vertex.
    pub geometry: u32,
    /// Index in that vertex's member list.
    pub member: u32,
}

/// What the TRIS chunk codes.
#[derive(Debug, Clone, Copy)]
pub struct TriangleData<'a> {
    /// Output vertices.
    pub vertices: u32,
    /// Groups (1 without a group table).
    pub groups: u32,
    /// Per geometry vertex, its member count.
    pub member_counts: &'a [u32],
    /// Per coded triangle in decoding order: its corners in the decoder's
    /// order, and its group.
    pub coded: &'a [([Corner; 3], u32)],
    /// The side triangles (output indices, canonical rotation) and their
    /// groups, in the order they are coded.
    pub side: &'a [([u32; 3], u32)],
}

/// The TRIS chunk.
pub fn chunk(d: &TriangleData<'_>) -> Vec<u8> {
    let mut enc = RangeEncoder::new();
    let mut models = TriangleModels::default();
    let mut cursors = vec![MemberCursor::default(); d.member_counts.len()];
    let mut previous = None;
    for (corners, group) in d.coded {
        for c in corners {
            let count = d.member_counts[c.geometry as usize];
            if count > 1 {
                let k = models.member(&mut enc, count, &mut cursors[c.geometry as usize], c.member);
                debug_assert_eq!(k, c.member, "members listed in the order corners name them");
            }
        }
        models.group(&mut enc, d.groups, previous, *group);
        previous = Some(*group);
    }
    for (t, group) in d.side {
        let coded = models.side(&mut enc, d.vertices, *t);
        debug_assert_eq!(coded, Some(*t));
        models.group(&mut enc, d.groups, previous, *group);
        previous = Some(*group);
    }
    enc.finish()
}
