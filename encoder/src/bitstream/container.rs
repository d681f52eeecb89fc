//! Writes the .dym container: header, chunk table and chunks (layout in
//! FORMAT.md; read by the decoder's [`Info::parse`](dymesh_decoder::Info::parse)).

use dymesh_decoder::connectivity::ConnectivityCounts;
use dymesh_decoder::container::{
    CHUNK_COUNT, CHUNK_TAGS, FIXED_HEADER_BYTES, FLAG_KEEPS_ORDER, HEADER_BYTES, MAGIC,
};
use dymesh_decoder::crc::crc32;
use dymesh_decoder::FORMAT_VERSION;

/// The header fields the encoder decides.
#[derive(Debug, Clone)]
pub struct Header {
    /// Vertices per frame.
    pub vertex_count: u32,
    /// Triangles.
    pub triangle_count: u32,
    /// Frames.
    pub frame_count: u32,
    /// Clusters.
    pub cluster_count: u32,
    /// Sum of the clusters' basis sizes.
    pub basis_total: u32,
    /// Sum over vertices of their cluster's basis size.
    pub coefficient_count: u32,
    /// Largest basis size.
    pub max_basis: u32,
    /// Words of the bit-packed bases in the decoder's working memory.
    pub basis_words: u32,
    /// Counts of the connectivity chunk.
    pub connectivity: ConnectivityCounts,
    /// Grid origin.
    pub grid_origin: [f32; 3],
    /// Grid step.
    pub grid_step: f32,
    /// Whether the permutation to the input order is stored.
    pub keeps_order: bool,
}

/// Assembles header, chunk table and chunks (`chunks` in
/// [`CHUNK_TAGS`] order) into a file.
pub fn write(h: &Header, chunks: &[Vec<u8>; CHUNK_COUNT]) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER_BYTES + chunks.iter().map(Vec::len).sum::<usize>());
    out.extend_from_slice(&MAGIC);
    out.push(FORMAT_VERSION);
    out.push(if h.keeps_order { FLAG_KEEPS_ORDER } else { 0 });
    out.extend_from_slice(&(CHUNK_COUNT as u16).to_le_bytes());
    for x in [
        h.vertex_count,
        h.triangle_count,
        h.frame_count,
        h.cluster_count,
        h.basis_total,
        h.coefficient_count,
        h.max_basis,
        h.connectivity.virtual_vertex_count,
        h.connectivity.virtual_triangle_count,
        h.connectivity.border_elements,
        h.connectivity.stack_depth,
        h.basis_words,
        h.grid_origin[0].to_bits(),
        h.grid_origin[1].to_bits(),
        h.grid_origin[2].to_bits(),
        h.grid_step.to_bits(),
    ] {
        out.extend_from_slice(&x.to_le_bytes());
    }
    debug_assert_eq!(out.len(), FIXED_HEADER_BYTES);
    for (tag, chunk) in CHUNK_TAGS.iter().zip(chunks) {
        out.extend_from_slice(&tag.to_le_bytes());
        out.extend_from_slice(&(chunk.len() as u32).to_le_bytes());
        out.extend_from_slice(&crc32(chunk).to_le_bytes());
    }
    let crc = crc32(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    debug_assert_eq!(out.len(), HEADER_BYTES);
    for chunk in chunks {
        out.extend_from_slice(chunk);
    }
    out
}
