//! The corner table the traversal walks: the input triangles, every boundary
//! loop closed with a virtual vertex (Rossignac's extension) and its fan of
//! virtual triangles, and each corner's opposite. Building it is where
//! non-manifold input is refused.

use super::error::ConnectivityError;
use dymesh_decoder::limits::{
    CONNECTIVITY_MAX_TRIANGLES as MAX_TRIANGLES, CONNECTIVITY_MAX_VERTICES as MAX_VERTICES,
};

/// The next corner of the same triangle.
pub(super) fn next(c: usize) -> usize {
    if c % 3 == 2 {
        c - 2
    } else {
        c + 1
    }
}

/// The previous corner of the same triangle.
pub(super) fn prev(c: usize) -> usize {
    if c.is_multiple_of(3) {
        c + 2
    } else {
        c - 1
    }
}

const NONE: u32 = u32::MAX;

/// A closed, manifold, consistently oriented corner table.
pub(super) struct CornerTable {
    /// Vertex of each corner: the input's triangles first, then the virtual
    /// triangles closing the holes.
    pub corners: Vec<u32>,
    /// Opposite corner of each corner (every edge has two triangles).
    pub opp: Vec<usize>,
    /// Input vertices (virtual ones are numbered from here on).
    pub real_vertices: usize,
    /// Input triangles (virtual ones follow).
    pub real_triangles: usize,
    /// Virtual vertices: one per boundary loop.
    pub virtual_vertices: u32,
    /// Virtual triangles: one per boundary edge.
    pub virtual_triangles: usize,
}

impl CornerTable {
    /// Checks `triangles` over `vertex_count` vertices (manifold, oriented)
    /// and closes their holes.
    pub fn new(
        vertex_count: usize,
        triangles: &[[u32; 3]],
    ) -> Result<CornerTable, ConnectivityError> {
        let too_large = ConnectivityError::TooLarge {
            vertices: vertex_count,
            triangles: triangles.len(),
        };
        if vertex_count > MAX_VERTICES as usize || triangles.len() > MAX_TRIANGLES as usize {
            return Err(too_large);
        }
        check_indices(vertex_count, triangles)?;
        let corners: Vec<u32> = triangles.iter().flatten().copied().collect();
        let opp = opposites(&corners)?;
        Self::from_pairing(vertex_count, corners, opp)
    }

    /// The corner table of triangles (`corners`, three per triangle, over
    /// `vertex_count` vertices) whose edge uses are paired by `opp` (the
    /// corner across each corner's opposite edge, `NONE` on a boundary),
    /// as [`super::cut::cut`] gives them: holes closed along the pairing,
    /// every vertex checked to be one fan.
    pub fn from_pairing(
        vertex_count: usize,
        mut corners: Vec<u32>,
        real_opp: Vec<u32>,
    ) -> Result<CornerTable, ConnectivityError> {
        let triangles = corners.len() / 3;
        let too_large = ConnectivityError::TooLarge {
            vertices: vertex_count,
            triangles,
        };
        if vertex_count > MAX_VERTICES as usize || triangles > MAX_TRIANGLES as usize {
            return Err(too_large);
        }
        let (virtual_vertices, opp) = close_holes(vertex_count, &mut corners, real_opp)?;
        let t_all = corners.len() / 3;
        let virtual_triangles = t_all - triangles;
        if virtual_triangles > 3 * MAX_TRIANGLES as usize {
            return Err(too_large);
        }
        if opp.contains(&NONE) {
            return Err(ConnectivityError::Internal {
                reason: "a closed hole still has a boundary".into(),
            });
        }
        let table = CornerTable {
            corners,
            opp: opp.into_iter().map(|o| o as usize).collect(),
            real_vertices: vertex_count,
            real_triangles: triangles,
            virtual_vertices,
            virtual_triangles,
        };
        table.check_fans()?;
        Ok(table)
    }

    /// Input and virtual vertices.
    pub fn all_vertices(&self) -> usize {
        self.real_vertices + self.virtual_vertices as usize
    }

    /// Every vertex's corners must form a single fan.
    fn check_fans(&self) -> Result<(), ConnectivityError> {
        let (corners, opp) = (&self.corners, &self.opp);
        let mut corner_seen = vec![false; corners.len()];
        let mut fans = vec![0u8; self.all_vertices()];
        for start in 0..corners.len() {
            if corner_seen[start] {
                continue;
            }
            let v = corners[start] as usize;
            if fans[v] != 0 {
                let vertex = if v < self.real_vertices {
                    v as u32
                } else {
                    self.first_vertex_of_hole(v as u32)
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
        Ok(())
    }

    /// A real vertex of the hole closed by virtual vertex `hole`, for error
    /// messages.
    fn first_vertex_of_hole(&self, hole: u32) -> u32 {
        self.corners[3 * self.real_triangles..]
            .chunks(3)
            .find(|t| t[2] == hole)
            .map(|t| t[0])
            .unwrap_or(0)
    }
}

/// Every index below the vertex count, no triangle using a vertex twice.
fn check_indices(vertex_count: usize, triangles: &[[u32; 3]]) -> Result<(), ConnectivityError> {
    for (t, tri) in triangles.iter().enumerate() {
        for &index in tri {
            if index as usize >= vertex_count {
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
    Ok(())
}

/// Closes every boundary loop of the triangles in `corners` (over
/// `vertex_count` vertices, paired by `opp`) with a virtual vertex and a
/// fan of virtual triangles appended to `corners`, in the order of each
/// loop's first boundary corner; the virtual triangle of boundary edge
/// `a -> b` is `(b, a, hole)`. Returns the number of virtual vertices and
/// the pairing of all corners.
fn close_holes(
    vertex_count: usize,
    corners: &mut Vec<u32>,
    mut opp: Vec<u32>,
) -> Result<(u32, Vec<u32>), ConnectivityError> {
    let real = corners.len();
    // Boundary loops: at most one outgoing boundary edge per vertex.
    let mut out_edge = vec![NONE; vertex_count];
    for c in 0..real {
        if opp[c] == NONE {
            let a = corners[next(c)] as usize;
            if out_edge[a] != NONE {
                return Err(ConnectivityError::NonManifoldVertex { vertex: a as u32 });
            }
            out_edge[a] = c as u32;
        }
    }
    let mut closed = vec![false; real];
    let mut virtual_vertices = 0u32;
    for start in 0..real {
        if opp[start] != NONE || closed[start] {
            continue;
        }
        let hole = (vertex_count as u32) + virtual_vertices;
        virtual_vertices += 1;
        let first = corners.len();
        let mut c = start;
        loop {
            closed[c] = true;
            let (a, b) = (corners[next(c)], corners[prev(c)]);
            // (b, a, hole): its corner at the hole faces b -> a, the
            // partner of the boundary edge a -> b; its corner at a faces
            // hole -> b, the partner of the next virtual triangle's b -> hole.
            let t = corners.len();
            corners.extend_from_slice(&[b, a, hole]);
            opp.extend_from_slice(&[NONE, NONE, c as u32]);
            opp[c] = (t + 2) as u32;
            if t > first {
                // The previous virtual triangle (a, ., hole) meets this one
                // along a -> hole / hole -> a.
                opp[t - 2] = t as u32;
                opp[t] = (t - 2) as u32;
            }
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
        // The last virtual triangle meets the first.
        let last = corners.len() - 3;
        opp[last + 1] = first as u32;
        opp[first] = (last + 1) as u32;
    }
    Ok((virtual_vertices, opp))
}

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
