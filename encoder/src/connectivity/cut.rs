//! Cutting any triangle mesh into a manifold one that EdgeBreaker codes:
//! takes the input triangles over welded vertex classes, gives the *coded*
//! triangles over *cut* vertices, with each corner's opposite, and the
//! *side* triangles that cannot be coded.
//!
//! 1. A triangle with two equal corners once welded (degenerate in the
//!    input, or made so by welding) is a side triangle.
//! 2. Every other triangle is coded. The uses of each undirected edge are
//!    paired greedily in triangle order, one use in each direction per pair;
//!    the uses left over are cut open (boundary). This takes edges in three
//!    or more triangles, duplicate triangles and inconsistent orientation
//!    as they are, without changing any triangle's corner cycle.
//! 3. The corners of a welded vertex that paired edges connect form fans;
//!    each fan is one cut vertex. A class that no coded triangle uses is one
//!    isolated cut vertex.
//!
//! The result is an oriented manifold with boundary in the sense of its
//! pairing: every edge use has at most one partner, in the other direction,
//! and every cut vertex's corners form one fan. Two cut vertices may still
//! share two distinct edges (where a cut did not separate them), which the
//! traversal, working on the pairing rather than on vertex pairs, handles.

/// A corner with no partner across its opposite edge.
pub const NONE: u32 = u32::MAX;

/// The mesh as EdgeBreaker codes it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Cut {
    /// Per cut vertex, its class.
    pub class_of: Vec<u32>,
    /// The coded triangles over cut vertices, in input order.
    pub triangles: Vec<[u32; 3]>,
    /// Per coded triangle, the input triangle it is.
    pub source: Vec<u32>,
    /// Per corner (`3 t + k`), the corner across the edge opposite it, or
    /// [`NONE`] on a boundary.
    pub opp: Vec<u32>,
    /// The input triangles that are side triangles, in input order.
    pub side: Vec<u32>,
}

impl Cut {
    /// Cut vertices.
    pub fn vertex_count(&self) -> usize {
        self.class_of.len()
    }
}

fn next(c: usize) -> usize {
    if c % 3 == 2 {
        c - 2
    } else {
        c + 1
    }
}

fn prev(c: usize) -> usize {
    if c % 3 == 0 {
        c + 2
    } else {
        c - 1
    }
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let p = parent[x as usize];
        parent[x as usize] = parent[p as usize];
        x = p;
    }
    x
}

fn union(parent: &mut [u32], a: u32, b: u32) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    // The smaller corner is the root: deterministic fan numbering.
    if ra < rb {
        parent[rb as usize] = ra;
    } else if rb < ra {
        parent[ra as usize] = rb;
    }
}

/// Cuts `triangles` (input vertex indices, all below `class_of.len()`)
/// over the classes `class_of` (`classes` of them).
pub fn cut(class_of: &[u32], classes: usize, triangles: &[[u32; 3]]) -> Cut {
    let mut corners: Vec<u32> = Vec::with_capacity(3 * triangles.len());
    let mut source = Vec::with_capacity(triangles.len());
    let mut side = Vec::new();
    for (t, tri) in triangles.iter().enumerate() {
        let w = tri.map(|i| class_of[i as usize]);
        if w[0] == w[1] || w[1] == w[2] || w[0] == w[2] {
            side.push(t as u32);
        } else {
            corners.extend_from_slice(&w);
            source.push(t as u32);
        }
    }
    let n = corners.len();
    // Pairing: the edge opposite corner c runs next(c) -> prev(c).
    let mut uses: Vec<(u32, u32, u32)> = (0..n)
        .map(|c| {
            let (a, b) = (corners[next(c)], corners[prev(c)]);
            (a.min(b), a.max(b), c as u32)
        })
        .collect();
    uses.sort_unstable();
    let mut opp = vec![NONE; n];
    let mut forward = Vec::new();
    let mut backward = Vec::new();
    let mut i = 0;
    while i < uses.len() {
        let mut j = i;
        forward.clear();
        backward.clear();
        while j < uses.len() && uses[j].0 == uses[i].0 && uses[j].1 == uses[i].1 {
            let c = uses[j].2 as usize;
            if corners[next(c)] == uses[j].0 {
                forward.push(c);
            } else {
                backward.push(c);
            }
            j += 1;
        }
        for (&c, &d) in forward.iter().zip(&backward) {
            opp[c] = d as u32;
            opp[d] = c as u32;
        }
        i = j;
    }
    // Fans: corners at one vertex joined through paired edges.
    let mut parent: Vec<u32> = (0..n as u32).collect();
    for c in 0..n {
        let d = opp[c];
        if d == NONE || (d as usize) < c {
            continue;
        }
        let d = d as usize;
        // Edge a -> b opposite c, b -> a opposite d.
        union(&mut parent, next(c) as u32, prev(d) as u32);
        union(&mut parent, prev(c) as u32, next(d) as u32);
    }
    let mut vertex_of_root = vec![NONE; n];
    let mut class_of_cut = Vec::new();
    let mut used = vec![false; classes];
    let mut cut_corners = vec![0u32; n];
    for c in 0..n {
        let r = find(&mut parent, c as u32) as usize;
        if vertex_of_root[r] == NONE {
            vertex_of_root[r] = class_of_cut.len() as u32;
            class_of_cut.push(corners[c]);
            used[corners[c] as usize] = true;
        }
        cut_corners[c] = vertex_of_root[r];
    }
    for (class, &u) in used.iter().enumerate() {
        if !u {
            class_of_cut.push(class as u32);
        }
    }
    Cut {
        class_of: class_of_cut,
        triangles: cut_corners
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect(),
        source,
        opp,
        side,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn identity(v: usize) -> Vec<u32> {
        (0..v as u32).collect()
    }

    #[test]
    fn a_manifold_mesh_is_not_cut() {
        let tris = [[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]];
        let c = cut(&identity(4), 4, &tris);
        assert_eq!(c.class_of, vec![0, 1, 2, 3]);
        assert_eq!(c.triangles, tris.to_vec());
        assert!(c.opp.iter().all(|&o| o != NONE));
        assert!(c.side.is_empty());
    }

    #[test]
    fn a_bowtie_vertex_becomes_two() {
        // Two triangles meeting at vertex 0 only.
        let tris = [[0, 1, 2], [0, 3, 4]];
        let c = cut(&identity(5), 5, &tris);
        assert_eq!(c.vertex_count(), 6);
        assert_eq!(c.class_of.iter().filter(|&&k| k == 0).count(), 2);
    }

    #[test]
    fn a_fin_edge_pairs_two_uses_and_cuts_the_third() {
        let tris = [[0, 1, 2], [1, 0, 3], [0, 1, 4]];
        let c = cut(&identity(5), 5, &tris);
        // Triangles 0 and 1 share edge 0-1; the fin (2) is cut off along it.
        assert_eq!(c.opp[2], 5);
        assert_eq!(c.opp[8], NONE);
        assert_eq!(c.vertex_count(), 7);
    }

    #[test]
    fn degenerate_and_welded_degenerate_triangles_go_to_the_side() {
        let tris = [[0, 0, 1], [1, 2, 3], [2, 3, 4]];
        // Vertices 3 and 4 are one class: triangle 2 becomes (2, 3, 3).
        let c = cut(&[0, 1, 2, 3, 3], 4, &tris);
        assert_eq!(c.side, vec![0, 2]);
        assert_eq!(c.source, vec![1]);
    }
}
