//! Writes the .dym container: the decoder's own header ([`Header`], one
//! field list, [`Header::write_into`]) followed by the chunk bodies; for a
//! file of several temporal segments (format 5), the global chunks, the
//! segment table and the segments' chunks.

pub use dymesh_decoder::codec::format::Header;
use dymesh_decoder::codec::format::{
    Chunk, CHUNK_COUNT, FLAG_SEGMENTS, FLAG_SHARED_MODEL, SEGMENT_ENTRY_WORDS,
};

/// Assembles header, chunk table and chunks (`chunks` in
/// [`dymesh_decoder::codec::format::Chunk::ALL`] order, those the header's
/// counts leave out empty) into a file: the header's flags, chunk table and
/// file size are made to describe `chunks`.
pub fn write(h: &Header, chunks: &[Vec<u8>; CHUNK_COUNT]) -> Vec<u8> {
    let mut h = *h;
    h.set_chunks(chunks.each_ref().map(Vec::as_slice))
        .expect("chunks of a .dym file stay below 4 GiB, absent ones empty");
    let mut out = vec![0u8; h.header_bytes()];
    h.write_into(&mut out)
        .expect("header_bytes() bytes hold the header");
    for chunk in chunks {
        out.extend_from_slice(chunk);
    }
    out
}

/// One temporal segment's model: the counts of its segment table entry
/// and its CLUS, BASI, MEAN and COEF chunks.
#[derive(Debug, Clone)]
pub struct SegmentBody {
    /// Its frames.
    pub frames: u32,
    /// Its clusters.
    pub cluster_count: u32,
    /// Sum of its basis sizes.
    pub basis_total: u32,
    /// Its coefficients.
    pub coefficient_count: u32,
    /// Its largest basis.
    pub max_basis: u32,
    /// Words of its packed bases.
    pub basis_words: u32,
    /// CLUS, BASI, MEAN, COEF.
    pub chunks: [Vec<u8>; 4],
}

impl SegmentBody {
    /// The model of a file of one segment (as the encoder writes for each
    /// segment on its own), or `None` if `file` is not one.
    pub fn of_file(file: &[u8]) -> Option<SegmentBody> {
        let h = Header::parse(file).ok()?;
        let s = h.segment(file, 0).ok()?;
        if h.is_segmented() {
            return None;
        }
        let body = |c: Chunk| {
            let e = &h.chunks[c.index()];
            file[e.offset as usize..][..e.length as usize].to_vec()
        };
        Some(SegmentBody {
            frames: s.frame_count,
            cluster_count: s.cluster_count,
            basis_total: s.basis_total,
            coefficient_count: s.coefficient_count,
            max_basis: s.max_basis,
            basis_words: s.basis_words,
            chunks: Chunk::SEGMENT.map(body),
        })
    }

    /// Its segment table entry (FORMAT.md section 1.1).
    fn entry(&self) -> [u32; SEGMENT_ENTRY_WORDS] {
        let mut w = [0u32; SEGMENT_ENTRY_WORDS];
        w[..6].copy_from_slice(&[
            self.frames,
            self.cluster_count,
            self.basis_total,
            self.coefficient_count,
            self.max_basis,
            self.basis_words,
        ]);
        for (k, c) in self.chunks.iter().enumerate() {
            w[6 + 2 * k] = c.len() as u32;
            w[7 + 2 * k] = dymesh_decoder::codec::crc::crc32(c);
        }
        w
    }
}

/// Assembles a file of several temporal segments: `h`'s global fields
/// (mesh, grid, time, connectivity) and `globals` (CONN, VMAP, TRIS, GRUP,
/// as [`write()`] takes them), with `shared` the shared model's CLUS and
/// COEF (format 6: then each segment's CLUS and COEF are empty), the
/// segment table, then each segment's chunks. The header's frame count
/// becomes the segments' sum and its per-segment counts their maxima.
pub fn write_segmented(
    h: &Header,
    globals: [&[u8]; 4],
    shared: Option<[&[u8]; 2]>,
    segments: &[SegmentBody],
) -> Vec<u8> {
    let mut h = *h;
    h.flags |= FLAG_SEGMENTS;
    h.flags &= !FLAG_SHARED_MODEL;
    if shared.is_some() {
        h.flags |= FLAG_SHARED_MODEL;
    }
    h.segment_count = segments.len() as u32;
    let max = |f: fn(&SegmentBody) -> u32| segments.iter().map(f).max().unwrap_or(0);
    h.segment_frames = max(|s| s.frames);
    h.frame_count = segments.iter().map(|s| s.frames).sum();
    h.cluster_count = max(|s| s.cluster_count);
    h.basis_total = max(|s| s.basis_total);
    h.coefficient_count = max(|s| s.coefficient_count);
    h.max_basis = max(|s| s.max_basis);
    h.basis_words = max(|s| s.basis_words);
    let table: Vec<u8> = segments
        .iter()
        .flat_map(|s| s.entry())
        .flat_map(u32::to_le_bytes)
        .collect();
    let mut chunks: [Vec<u8>; CHUNK_COUNT] = Default::default();
    for (c, g) in [Chunk::Conn, Chunk::Vmap, Chunk::Tris, Chunk::Grup]
        .into_iter()
        .zip(globals)
    {
        chunks[c.index()] = g.to_vec();
    }
    if let Some([clus, coef]) = shared {
        chunks[Chunk::Clus.index()] = clus.to_vec();
        chunks[Chunk::Coef.index()] = coef.to_vec();
    }
    chunks[Chunk::Segt.index()] = table;
    let mut out = write(&h, &chunks);
    for s in segments {
        for c in &s.chunks {
            out.extend_from_slice(c);
        }
    }
    out
}
