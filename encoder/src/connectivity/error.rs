//! [`ConnectivityError`]: why a mesh cannot be coded.

use dymesh_decoder::limits::{
    CONNECTIVITY_MAX_TRIANGLES as MAX_TRIANGLES, CONNECTIVITY_MAX_VERTICES as MAX_VERTICES,
};
use std::fmt;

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
