//! The TRIS chunk (FORMAT.md section 5.2): what the connectivity does not
//! say about the output triangles. For every coded triangle in decoding
//! order, its group (when the file has several) and, at each corner whose
//! geometry vertex stands for several output vertices, which member; then
//! the *side triangles*, those with two equal corners once vertices are
//! welded, as output indices.
//!
//! Triangles are output with their corner cycle rotated to start at the
//! smallest output index (the lexicographically smallest rotation), so that
//! the rotation, which the connectivity does not keep, costs nothing
//! ([`canonical`]). The encoder lists each geometry vertex's members in the
//! order the corners first name them, so that a member named for the first
//! time is always the next one.

use crate::codec::entropy::{code_uniform, BitCoder, BitModel, SIntModel};

/// The lexicographically smallest rotation of a corner cycle (orientation
/// kept): the form in which every triangle is output.
pub fn canonical(t: [u32; 3]) -> [u32; 3] {
    let r1 = [t[1], t[2], t[0]];
    let r2 = [t[2], t[0], t[1]];
    let mut best = t;
    if r1 < best {
        best = r1;
    }
    if r2 < best {
        best = r2;
    }
    best
}

/// True if the TRIS chunk is a coded stream (else it is empty, or absent):
/// the file has side triangles, several groups with triangles, or extra
/// members and coded triangles whose corners may name them.
pub fn is_coded(
    side_triangles: u32,
    named_groups: u32,
    triangles: u32,
    extra_members: u32,
    coded_triangles: u32,
) -> bool {
    side_triangles > 0
        || (named_groups > 1 && triangles > 0)
        || (extra_members > 0 && coded_triangles > 0)
}

/// Per geometry vertex with several members, while the triangles are
/// decoded: how many members corners have named so far, and the last one
/// named.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MemberCursor {
    /// Members named so far (the next new one is member `named`).
    pub named: u32,
    /// The member the last corner named.
    pub last: u32,
}

/// The adaptive models of the TRIS stream: one set for the whole chunk.
#[derive(Debug, Clone)]
pub struct TriangleModels {
    /// "Same group as the previous triangle".
    pub same_group: BitModel,
    /// "The corner names a member not named before".
    pub new_member: BitModel,
    /// "The corner names the member its geometry vertex's last corner named".
    pub last_member: BitModel,
    /// A side triangle's second and third corners, as differences to its
    /// first.
    pub side: [SIntModel; 2],
}

impl Default for TriangleModels {
    fn default() -> Self {
        TriangleModels {
            same_group: BitModel::new(),
            new_member: BitModel::new(),
            last_member: BitModel::new(),
            side: [SIntModel::new(); 2],
        }
    }
}

impl TriangleModels {
    /// Codes a triangle's group among `groups` (nothing for one group):
    /// "same as the previous triangle's" (`previous`, none for the first)
    /// with an adaptive bit, else uniformly among the others.
    pub fn group<C: BitCoder>(
        &mut self,
        c: &mut C,
        groups: u32,
        previous: Option<u32>,
        group: u32,
    ) -> u32 {
        if groups <= 1 {
            return 0;
        }
        match previous {
            None => code_uniform(c, group, groups),
            Some(p) => {
                if c.bit(&mut self.same_group, (group != p) as u32) == 0 {
                    return p;
                }
                let other = if group > p { group - 1 } else { group };
                let x = code_uniform(c, other, groups - 1);
                if x >= p {
                    x + 1
                } else {
                    x
                }
            }
        }
    }

    /// Codes which of its `members` (more than one) a corner at a geometry
    /// vertex names, given and updating the vertex's cursor:
    /// - the first corner names member 0 (nothing coded);
    /// - else, while some member is not named yet, a bit "new": the next
    ///   member (`cursor.named`);
    /// - else member 0 if only it has been named; else a bit "the last one
    ///   named", else uniformly among the other named ones.
    ///
    /// Returns the member, below `members`.
    pub fn member<C: BitCoder>(
        &mut self,
        c: &mut C,
        members: u32,
        cursor: &mut MemberCursor,
        member: u32,
    ) -> u32 {
        let named = cursor.named.min(members);
        let k = if named == 0 {
            0
        } else {
            let new = named < members && c.bit(&mut self.new_member, (member == named) as u32) != 0;
            if new {
                named
            } else if named == 1 {
                0
            } else {
                let last = cursor.last.min(named - 1);
                if c.bit(&mut self.last_member, (member != last) as u32) == 0 {
                    last
                } else {
                    let other = if member > last { member - 1 } else { member };
                    let x = code_uniform(c, other, named - 1);
                    if x >= last {
                        x + 1
                    } else {
                        x
                    }
                }
            }
        };
        if k == named {
            cursor.named = named + 1;
        }
        cursor.last = k;
        k
    }

    /// Codes a side triangle (output indices below `vertices`): its first
    /// corner uniformly, the other two as differences to it. Returns the
    /// corners, `None` if one is out of range (a corrupt stream).
    pub fn side<C: BitCoder>(&mut self, c: &mut C, vertices: u32, t: [u32; 3]) -> Option<[u32; 3]> {
        let a = code_uniform(c, t[0], vertices);
        let mut out = [a, 0, 0];
        for k in 0..2 {
            let d = (i64::from(t[k + 1]) - i64::from(t[0])) as i32;
            let d = self.side[k].code(c, d);
            let x = i64::from(a) + i64::from(d);
            if x < 0 || x >= i64::from(vertices) {
                return None;
            }
            out[k + 1] = x as u32;
        }
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn canonical_rotation_is_the_smallest() {
        assert_eq!(canonical([3, 1, 2]), [1, 2, 3]);
        assert_eq!(canonical([2, 3, 1]), [1, 2, 3]);
        assert_eq!(canonical([1, 3, 2]), [1, 3, 2]);
        // Two equal corners: (a, a, b) is the smallest of its rotations.
        assert_eq!(canonical([5, 2, 2]), [2, 2, 5]);
        assert_eq!(canonical([2, 5, 2]), [2, 2, 5]);
        assert_eq!(canonical([7, 7, 7]), [7, 7, 7]);
    }
}
