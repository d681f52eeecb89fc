//! The GRUP chunk (FORMAT.md section 5.3): the group table, raw
//! little-endian bytes (not range coded). Per group, in output order: its
//! name's length (`u16`) and UTF-8 bytes, its vertex count and its triangle
//! count (`u32` each). Groups are consecutive ranges: group `g`'s vertices
//! and triangles follow group `g - 1`'s.

use crate::codec::format::limits::MAX_GROUP_NAME_BYTES;
use crate::codec::format::Chunk;
use crate::reader::Reader;
use crate::Error;

/// One entry of the table, as [`parse`] reads it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Entry {
    /// Offset of the name's first byte in the chunk.
    pub name_at: u32,
    /// Bytes of the name.
    pub name_len: u32,
    /// Its first vertex.
    pub first_vertex: u32,
    /// Its vertices.
    pub vertices: u32,
    /// Its first triangle.
    pub first_triangle: u32,
    /// Its triangles.
    pub triangles: u32,
}

/// Reads and checks the table of `count` groups, calling `entry(g, e)` for
/// each: names valid UTF-8 of at most [`MAX_GROUP_NAME_BYTES`], triangle
/// counts adding up to `triangles`, vertex counts adding up to `vertices`
/// (or all zero in a file that does not keep the order, whose vertex ranges
/// mean nothing), and not a byte more.
pub fn parse(
    chunk: &[u8],
    count: u32,
    vertices: u32,
    triangles: u32,
    keeps_order: bool,
    mut entry: impl FnMut(u32, Entry),
) -> Result<(), Error> {
    let corrupt = Chunk::Grup.corrupt();
    let mut r = Reader::new(chunk);
    let (mut v, mut t) = (0u64, 0u64);
    for g in 0..count {
        let len = usize::from(r.u16().map_err(|_| corrupt)?);
        let name_at = chunk.len() - r.remaining();
        let name = r.bytes(len).map_err(|_| corrupt)?;
        if len > MAX_GROUP_NAME_BYTES || core::str::from_utf8(name).is_err() {
            return Err(corrupt);
        }
        let nv = r.u32().map_err(|_| corrupt)?;
        let nt = r.u32().map_err(|_| corrupt)?;
        let e = Entry {
            name_at: name_at as u32,
            name_len: len as u32,
            first_vertex: v as u32,
            vertices: nv,
            first_triangle: t as u32,
            triangles: nt,
        };
        v += u64::from(nv);
        t += u64::from(nt);
        if v > u64::from(vertices) || t > u64::from(triangles) {
            return Err(corrupt);
        }
        entry(g, e);
    }
    let vertices_ok = v == u64::from(vertices) || (v == 0 && !keeps_order);
    if !vertices_ok || t != u64::from(triangles) || r.remaining() != 0 {
        return Err(corrupt);
    }
    Ok(())
}
