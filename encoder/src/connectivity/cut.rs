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
//! and every cut vertex's corners form one fan.
//! 4. Where two cut vertices would still be joined by two distinct edges
//!    (an edge with three or more uses, paired once and cut once), the
//!    triangles of the later edge are cut off from their neighbours: the
//!    cut-border decoder cannot code two edges between the same vertices.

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
    if c.is_multiple_of(3) {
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

/// The cut vertex of every corner: corners of one class joined through
/// paired edges share one, numbered in order of their first corner.
fn fans(corners: &[u32], opp: &[u32]) -> Vec<u32> {
    let n = corners.len();
    let mut parent: Vec<u32> = (0..n as u32).collect();
    for (c, &d) in opp.iter().enumerate() {
        if d == NONE || (d as usize) < c {
            continue;
        }
        let d = d as usize;
        // Edge a -> b opposite c, b -> a opposite d.
        union(&mut parent, next(c) as u32, prev(d) as u32);
        union(&mut parent, prev(c) as u32, next(d) as u32);
    }
    let mut vertex_of_root = vec![NONE; n];
    let mut count = 0;
    (0..n)
        .map(|c| {
            let r = find(&mut parent, c as u32) as usize;
            if vertex_of_root[r] == NONE {
                vertex_of_root[r] = count;
                count += 1;
            }
            vertex_of_root[r]
        })
        .collect()
}

/// One corner of every edge (a paired couple of uses, or one unpaired use)
/// whose two cut vertices an earlier edge already joins, in corner order.
fn doubled_edges(cut_corners: &[u32], opp: &[u32]) -> Vec<usize> {
    let mut edges: Vec<(u32, u32, usize)> = (0..cut_corners.len())
        .filter(|&c| opp[c] == NONE || (opp[c] as usize) > c)
        .map(|c| {
            let (a, b) = (cut_corners[next(c)], cut_corners[prev(c)]);
            (a.min(b), a.max(b), c)
        })
        .collect();
    edges.sort_unstable();
    edges
        .windows(2)
        .filter(|w| (w[0].0, w[0].1) == (w[1].0, w[1].1))
        .map(|w| w[1].2)
        .collect()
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
    // Fans: corners at one vertex joined through paired edges. Where two
    // cut vertices end up joined by two distinct edges (only possible where
    // an input edge has three or more uses), the cut-border decoder cannot
    // tell them apart: such an edge's triangles are cut off from their
    // neighbours, and the fans are found again. Each round cuts off at least
    // one triangle into cut vertices of its own, so this ends; a mesh whose
    // edges have at most two uses never enters it.
    let mut cut_corners = fans(&corners, &opp);
    loop {
        let doubled = doubled_edges(&cut_corners, &opp);
        if doubled.is_empty() {
            break;
        }
        for c in doubled {
            let partner = (opp[c] != NONE).then(|| opp[c] as usize);
            for t in std::iter::once(c / 3).chain(partner.map(|d| d / 3)) {
                for k in 3 * t..3 * t + 3 {
                    let d = opp[k];
                    if d != NONE {
                        opp[d as usize] = NONE;
                        opp[k] = NONE;
                    }
                }
            }
        }
        cut_corners = fans(&corners, &opp);
    }
    let cut_vertices = cut_corners
        .iter()
        .map(|&v| v as usize + 1)
        .max()
        .unwrap_or(0);
    let mut class_of_cut = vec![NONE; cut_vertices];
    let mut used = vec![false; classes];
    for c in 0..n {
        class_of_cut[cut_corners[c] as usize] = corners[c];
        used[corners[c] as usize] = true;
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

    /// Found by the rate control's property test (case 421, "far from the
    /// origin": f32 rounding welded 464 vertices into 144): an edge with
    /// three uses whose pairing left two cut vertices joined by two edges,
    /// one interior and one on the boundary. The CONN stream of that cut did
    /// not decode. Its triangles are cut off now, and every cut decodes.
    #[test]
    fn doubled_edge_from_welding_is_cut_apart() {
        let tris = [
            [0, 1, 4],
            [1, 5, 4],
            [1, 3, 6],
            [1, 6, 5],
            [3, 2, 7],
            [3, 7, 6],
            [2, 3, 6],
            [2, 6, 7],
        ];
        let c = cut(&identity(8), 8, &tris);
        assert!(doubled_edges(&c.triangles.concat(), &c.opp).is_empty());
        assert_eq!(c.triangles.len(), 8);
        let e = crate::connectivity::encode_cut(&c).expect("the cut codes and decodes");
        assert_eq!(e.counts.triangle_count, 8);
    }

    /// Random triangle soups over few vertices (every kind of non-manifold
    /// edge and vertex, duplicates, both orientations): every cut codes and
    /// decodes to its own triangles.
    #[test]
    fn random_soups_cut_into_decodable_meshes() {
        let mut x: u64 = 0x243f_6a88_85a3_08d3;
        let mut below = |n: u32| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x % n as u64) as u32
        };
        for case in 0..2000 {
            let v = 3 + below(10);
            let t = 1 + below(40);
            let tris: Vec<[u32; 3]> = (0..t)
                .map(|_| {
                    let a = below(v);
                    let b = (a + 1 + below(v - 1)) % v;
                    let mut c = below(v);
                    while c == a || c == b {
                        c = (c + 1) % v;
                    }
                    [a, b, c]
                })
                .collect();
            let c = cut(&identity(v as usize), v as usize, &tris);
            let e = crate::connectivity::encode_cut(&c)
                .unwrap_or_else(|e| panic!("case {case}: {tris:?}: {e}"));
            assert_eq!(e.counts.triangle_count as usize, tris.len(), "case {case}");
        }
    }
}
