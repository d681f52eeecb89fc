//! The mesh as the file codes it: takes an [`Animation`] (any triangle
//! mesh, with its groups), gives the [`CodedMesh`]: the vertices welded
//! where their trajectories are identical ([`crate::weld`]), the triangles
//! cut into a manifold ([`crate::connectivity::cut()`]) and coded
//! (CONN), and what maps the coded mesh back to the input exactly: the
//! vertex map (VMAP), the triangles' side data (TRIS) and the group table
//! (GRUP). Everything here depends on the animation and the vertex-order
//! option only, so it is computed once.
//!
//! Terms (FORMAT.md section 5): a *class* is a set of welded input
//! vertices; a *coded vertex* is one fan of a class, as the connectivity
//! traverses it; the first coded vertex of a class is its *geometry vertex*
//! (whose position is coded), the others are *aliases*; a geometry vertex's
//! *members* are its class's input vertices, listed in the order the
//! decoded corners first name them.

use crate::animation::{Animation, Group};
use crate::bitstream::groups::{self, GroupEntry};
use crate::bitstream::triangles::{self as tris, Corner, TriangleData};
use crate::bitstream::vertex_map::{self, VertexMap};
use crate::connectivity::{self, ConnectivityError, EncodedConnectivity};
use crate::error::AnimationError;
use crate::weld::{weld, Weld};
use dymesh_decoder::codec::triangles::{canonical, is_coded};
use dymesh_decoder::codec::vertex_map::VertexMapCounts;
use dymesh_decoder::limits::MAX_GROUPS;
use std::borrow::Cow;

const NONE: u32 = u32::MAX;

/// What welding and cutting did, for reports.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct MeshStats {
    /// Input vertices.
    pub vertices: usize,
    /// Classes after welding (geometry vertices).
    pub welded: usize,
    /// Coded vertices (classes cut into fans, isolated ones included).
    pub coded: usize,
    /// Coded triangles.
    pub coded_triangles: usize,
    /// Side triangles.
    pub side_triangles: usize,
}

/// The coded mesh and its chunks.
#[derive(Debug, Clone)]
pub struct CodedMesh {
    /// The CONN chunk and the traversal, over coded vertices.
    pub conn: EncodedConnectivity,
    /// The input vertices' classes.
    pub weld: Weld,
    /// Per coded vertex (decoding order): its class.
    pub class_of_coded: Vec<u32>,
    /// Per coded vertex: true for an alias.
    pub alias: Vec<bool>,
    /// Per output index, its input vertex (the identity when the order is
    /// kept).
    pub input_of_output: Vec<u32>,
    /// Aliases among the coded vertices.
    pub alias_count: u32,
    /// Side triangles.
    pub side_triangle_count: u32,
    /// Entries of the group table (0 for none).
    pub named_groups: u32,
    /// The VMAP chunk.
    pub vmap: Vec<u8>,
    /// The TRIS chunk (empty when it codes nothing).
    pub tris: Vec<u8>,
    /// The GRUP chunk (empty without a group table).
    pub grup: Vec<u8>,
    /// What was welded and cut.
    pub stats: MeshStats,
}

impl CodedMesh {
    /// The animation the geometry is coded from: one vertex per class (its
    /// smallest input vertex's trajectory), the coded triangles over
    /// classes; `anim` itself when nothing was welded or set aside.
    pub fn geometry<'a>(&self, anim: &'a Animation) -> Cow<'a, Animation> {
        let w = &self.weld;
        if w.classes == anim.vertex_count && self.side_triangle_count == 0 {
            return Cow::Borrowed(anim);
        }
        let mut first = vec![NONE; w.classes];
        for (v, &c) in w.class_of.iter().enumerate() {
            if first[c as usize] == NONE {
                first[c as usize] = v as u32;
            }
        }
        let (v, k) = (anim.vertex_count, w.classes);
        let mut positions = Vec::with_capacity(k * anim.frame_count * 3);
        for f in 0..anim.frame_count {
            for &i in &first {
                let at = (f * v + i as usize) * 3;
                positions.extend_from_slice(&anim.positions[at..at + 3]);
            }
        }
        let triangles = anim
            .triangles
            .iter()
            .map(|t| t.map(|i| w.class_of[i as usize]))
            .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
            .collect();
        Cow::Owned(Animation {
            vertex_count: k,
            frame_count: anim.frame_count,
            positions,
            triangles,
            groups: Vec::new(),
            time: None,
        })
    }
}

/// Checks that `groups` are consecutive ranges covering `anim` (or none).
pub fn check_groups(anim: &Animation) -> Result<(), AnimationError> {
    let bad = |reason: String| AnimationError::Groups { reason };
    if anim.groups.is_empty() {
        return Ok(());
    }
    if anim.groups.len() > MAX_GROUPS as usize {
        return Err(bad(format!(
            "{} groups, at most {MAX_GROUPS}",
            anim.groups.len()
        )));
    }
    let (mut v, mut t) = (0u32, 0u32);
    for (i, g) in anim.groups.iter().enumerate() {
        if g.vertices.start != v
            || g.triangles.start != t
            || g.vertices.end < v
            || g.triangles.end < t
        {
            return Err(bad(format!(
                "group {i} ({:?}) does not start where group {} ends",
                g.name,
                i as i64 - 1
            )));
        }
        v = g.vertices.end;
        t = g.triangles.end;
    }
    if v as usize != anim.vertex_count || t as usize != anim.triangles.len() {
        return Err(bad(format!(
            "the groups cover {v} vertices and {t} triangles of {} and {}",
            anim.vertex_count,
            anim.triangles.len()
        )));
    }
    Ok(())
}

/// The groups the file stores: none for no group or one unnamed group.
fn stored_groups(anim: &Animation) -> &[Group] {
    match anim.groups.as_slice() {
        [one] if one.name.is_empty() => &[],
        g => g,
    }
}

/// Welds, cuts and codes the mesh of `anim` (its groups checked by
/// [`check_groups`]); `keeps_order`: the output keeps the input's vertex
/// order.
pub fn code(anim: &Animation, keeps_order: bool) -> Result<CodedMesh, ConnectivityError> {
    code_welded(anim, weld(anim), keeps_order)
}

/// [`code`] with the vertices already welded (`weld`, as [`weld()`] gives
/// it for `anim`'s frames): reads nothing of `anim` but its vertex count,
/// triangles and groups, so that the streaming encoder, which welds frame
/// block by frame block ([`crate::weld::WeldStream`]), needs no positions.
pub fn code_welded(
    anim: &Animation,
    weld: Weld,
    keeps_order: bool,
) -> Result<CodedMesh, ConnectivityError> {
    let v = anim.vertex_count;
    for (t, tri) in anim.triangles.iter().enumerate() {
        if let Some(&index) = tri.iter().find(|&&i| i as usize >= v) {
            return Err(ConnectivityError::IndexOutOfRange {
                triangle: t,
                index,
                vertex_count: v,
            });
        }
    }
    let cut = connectivity::cut(&weld.class_of, weld.classes, &anim.triangles);
    let conn = connectivity::encode_cut(&cut)?;
    let class_of_coded: Vec<u32> = conn
        .order
        .iter()
        .map(|&x| cut.class_of[x as usize])
        .collect();
    // Geometry vertices: the first coded vertex of each class.
    let mut geometry_of_class = vec![NONE; weld.classes];
    let mut alias = Vec::with_capacity(class_of_coded.len());
    let mut geometry_of_coded = Vec::with_capacity(class_of_coded.len());
    let mut geometry = 0u32;
    for &c in &class_of_coded {
        let g = &mut geometry_of_class[c as usize];
        alias.push(*g != NONE);
        if *g == NONE {
            *g = geometry;
            geometry += 1;
        }
        geometry_of_coded.push(*g);
    }
    // Members in the order the decoded corners first name them, then the
    // input vertices no coded corner names.
    let mut members: Vec<Vec<u32>> = vec![Vec::new(); geometry as usize];
    let mut member_index = vec![NONE; v];
    let input_vertex = |c: u32| {
        let (i, k) = (c as usize / 3, c as usize % 3);
        anim.triangles[cut.source[i] as usize][k]
    };
    let mut name = |iv: u32, members: &mut Vec<Vec<u32>>| {
        let g = geometry_of_class[weld.class_of[iv as usize] as usize] as usize;
        if member_index[iv as usize] == NONE {
            member_index[iv as usize] = members[g].len() as u32;
            members[g].push(iv);
        }
        (g as u32, member_index[iv as usize])
    };
    let mut coded_corners = Vec::with_capacity(conn.corners.len());
    for t in &conn.corners {
        let corners = t.map(|c| {
            let (geometry, member) = name(input_vertex(c), &mut members);
            Corner { geometry, member }
        });
        coded_corners.push(corners);
    }
    for iv in 0..v as u32 {
        name(iv, &mut members);
    }
    // Output indices.
    let output_of_input: Vec<u32> = if keeps_order {
        (0..v as u32).collect()
    } else {
        let mut o = vec![0u32; v];
        for (i, &iv) in members.iter().flatten().enumerate() {
            o[iv as usize] = i as u32;
        }
        o
    };
    let mut input_of_output = vec![0u32; v];
    for (iv, &o) in output_of_input.iter().enumerate() {
        input_of_output[o as usize] = iv as u32;
    }
    let alias_count = alias.iter().filter(|&&a| a).count() as u32;
    let counts = VertexMapCounts {
        vertices: v as u32,
        coded: class_of_coded.len() as u32,
        aliases: alias_count,
        keeps_order,
    };
    let output_members: Vec<Vec<u32>> = members
        .iter()
        .map(|m| m.iter().map(|&iv| output_of_input[iv as usize]).collect())
        .collect();
    let vmap = vertex_map::chunk(&VertexMap {
        counts,
        geometry_of: &geometry_of_coded,
        members: &output_members,
    });
    // Groups, and each input triangle's.
    let stored = stored_groups(anim);
    let named_groups = stored.len() as u32;
    let mut group_of = vec![0u32; anim.triangles.len()];
    for (g, group) in stored.iter().enumerate() {
        for t in group.triangles.clone() {
            group_of[t as usize] = g as u32;
        }
    }
    let grup = groups::chunk(
        &stored
            .iter()
            .map(|g| GroupEntry {
                name: &g.name,
                vertices: if keeps_order {
                    g.vertices.end - g.vertices.start
                } else {
                    0
                },
                triangles: g.triangles.end - g.triangles.start,
            })
            .collect::<Vec<_>>(),
    );
    let coded: Vec<([Corner; 3], u32)> = conn
        .corners
        .iter()
        .zip(&coded_corners)
        .map(|(t, &corners)| (corners, group_of[cut.source[t[0] as usize / 3] as usize]))
        .collect();
    let mut side: Vec<([u32; 3], u32)> = cut
        .side
        .iter()
        .map(|&t| {
            let out = anim.triangles[t as usize].map(|i| output_of_input[i as usize]);
            (canonical(out), group_of[t as usize])
        })
        .collect();
    // Grouped, so that the group labels cost little.
    side.sort_by_key(|&(_, g)| g);
    let member_counts: Vec<u32> = members.iter().map(|m| m.len() as u32).collect();
    let extras = counts.extras();
    let groups_in_stream = named_groups.max(1);
    let tris = if is_coded(
        cut.side.len() as u32,
        named_groups,
        anim.triangles.len() as u32,
        extras,
        conn.corners.len() as u32,
    ) {
        tris::chunk(&TriangleData {
            vertices: v as u32,
            groups: groups_in_stream,
            member_counts: &member_counts,
            coded: &coded,
            side: &side,
        })
    } else {
        Vec::new()
    };
    let stats = MeshStats {
        vertices: v,
        welded: weld.classes,
        coded: class_of_coded.len(),
        coded_triangles: conn.corners.len(),
        side_triangles: cut.side.len(),
    };
    Ok(CodedMesh {
        conn,
        weld,
        class_of_coded,
        alias,
        input_of_output,
        alias_count,
        side_triangle_count: cut.side.len() as u32,
        named_groups,
        vmap,
        tris,
        grup,
        stats,
    })
}
