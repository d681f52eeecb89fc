//! The .dym file format's one definition of its container (FORMAT.md section
//! 1): the magic and version, the chunk list, the [`limits`] and the
//! [`Header`], whose fields are read by [`Header::parse`] and written by
//! [`Header::write_into`] through a single list (`Header::fields`), so that
//! the encoder and the decoder cannot disagree on the layout.
//!
//! The decoder's public [`crate::Info`] is this header: nothing is decoded
//! before its declared sizes are validated.

pub mod limits;

use crate::codec::crc::crc32;
use crate::error::TagName;
use crate::layout::{Layout, Sizes};
use crate::reader::Reader;
use crate::Error;
use core::fmt;

/// The format version this decoder reads; files of any other version, older
/// or newer, are refused with [`Error::UnsupportedVersion`].
pub const FORMAT_VERSION: u8 = 2;

/// The four magic bytes at the start of every file.
pub const MAGIC: [u8; 4] = *b"DYMS";

/// A four-character tag as a little-endian `u32` (how chunk tags are stored).
pub const fn tag(name: &[u8; 4]) -> u32 {
    u32::from_le_bytes(*name)
}

/// The tag that [`Error::ChecksumMismatch`] names for the header's own CRC.
pub const HEADER_TAG: u32 = tag(b"HEAD");

/// Number of chunks in a file.
pub const CHUNK_COUNT: usize = 6;

/// The chunks of a file, in the order they are stored. Every file carries
/// all six (PERM is empty when the file does not keep the input's order).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Chunk {
    /// Connectivity (EdgeBreaker, section 9).
    Conn,
    /// Permutation back to the input's vertex order (section 5).
    Perm,
    /// Cluster table and labels (section 6).
    Clus,
    /// PCA bases (section 7).
    Basi,
    /// Mean trajectories (section 7).
    Mean,
    /// PCA coefficients (section 8).
    Coef,
}

impl Chunk {
    /// Every chunk, in file order.
    pub const ALL: [Chunk; CHUNK_COUNT] = [
        Chunk::Conn,
        Chunk::Perm,
        Chunk::Clus,
        Chunk::Basi,
        Chunk::Mean,
        Chunk::Coef,
    ];

    /// Its position in the chunk table.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// Its four characters.
    pub const fn name(self) -> &'static [u8; 4] {
        match self {
            Chunk::Conn => b"CONN",
            Chunk::Perm => b"PERM",
            Chunk::Clus => b"CLUS",
            Chunk::Basi => b"BASI",
            Chunk::Mean => b"MEAN",
            Chunk::Coef => b"COEF",
        }
    }

    /// Its tag as stored in the chunk table.
    pub const fn tag(self) -> u32 {
        tag(self.name())
    }

    /// The error for inconsistent coded data in this chunk.
    pub const fn corrupt(self) -> Error {
        Error::Corrupt { chunk: self.tag() }
    }
}

/// Bytes of the fixed header before the chunk table.
pub const FIXED_HEADER_BYTES: usize = 72;
/// Bytes of the whole header: fixed part, chunk table, header CRC.
pub const HEADER_BYTES: usize = FIXED_HEADER_BYTES + CHUNK_COUNT * 12 + 4;

/// Header flag: the file carries the permutation back to the input's vertex order.
pub const FLAG_KEEPS_ORDER: u8 = 1;

/// The connectivity's counts (FORMAT.md section 9.2), the header's
/// [`Info::connectivity`](crate::Info::connectivity): the real and virtual
/// vertices and triangles of the CONN chunk, and the border and stack sizes
/// that size the connectivity decoder's scratch (part of
/// [`Info::work_words`](crate::Info::work_words)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ConnectivityCounts {
    /// Real vertices, isolated ones included.
    pub vertex_count: u32,
    /// Real triangles.
    pub triangle_count: u32,
    /// Virtual vertices: one per boundary loop.
    pub virtual_vertex_count: u32,
    /// Virtual triangles: one per boundary edge.
    pub virtual_triangle_count: u32,
    /// Most border elements alive at once during decoding (the encoder
    /// measures it by decoding its own chunk); sizes the scratch.
    pub border_elements: u32,
    /// Most loops on the stack at once; sizes the scratch.
    pub stack_depth: u32,
}

impl ConnectivityCounts {
    /// Checks the counts for plausibility (section 9.2): each within its
    /// limit, at most three boundary edges per triangle, at least three
    /// boundary edges per boundary loop, holes only in meshes with
    /// triangles, and border and stack sizes that a traversal of this many
    /// triangles can reach.
    pub fn validate(&self) -> Result<(), Error> {
        use limits::{CONNECTIVITY_MAX_TRIANGLES, CONNECTIVITY_MAX_VERTICES};
        let t = u64::from(self.triangle_count);
        let vt = u64::from(self.virtual_triangle_count);
        let vv = u64::from(self.virtual_vertex_count);
        let all = t + vt;
        let border = u64::from(self.border_elements);
        let ok = self.vertex_count <= CONNECTIVITY_MAX_VERTICES
            && self.triangle_count <= CONNECTIVITY_MAX_TRIANGLES
            && vt <= 3 * t
            && 3 * vv <= vt
            && (vv == 0) == (vt == 0)
            && (t == 0 || self.vertex_count >= 3)
            && border <= 3 * all + 3
            && (all == 0 || border >= 3)
            && u64::from(self.stack_depth) <= all + 1;
        if ok {
            Ok(())
        } else {
            Err(Error::InvalidHeader)
        }
    }

    /// Real plus virtual triangles: the number of CLERS steps.
    pub fn all_triangles(&self) -> Option<usize> {
        (self.triangle_count as usize).checked_add(self.virtual_triangle_count as usize)
    }

    /// The same counts with the largest border and stack any traversal of
    /// them can need: what an encoder decodes its own chunk with to measure
    /// the real usage.
    #[doc(hidden)]
    pub fn with_worst_case_scratch(mut self) -> ConnectivityCounts {
        let all = self
            .triangle_count
            .saturating_add(self.virtual_triangle_count);
        self.border_elements = all.saturating_mul(3).saturating_add(3);
        self.stack_depth = all.saturating_add(1);
        self
    }
}

/// Words of `i32` scratch the connectivity decoder needs (section 9.2):
/// four per border element and two per stack entry (O(border), not O(T));
/// `None` on overflow.
pub fn scratch_words(counts: &ConnectivityCounts) -> Option<usize> {
    let elements = counts.border_elements as usize;
    let stack = counts.stack_depth as usize;
    elements.checked_mul(4)?.checked_add(stack.checked_mul(2)?)
}

/// Where one chunk lies in the file: an entry of the header's chunk table,
/// [`Info::chunks`](crate::Info::chunks), whose order is CONN, PERM, CLUS,
/// BASI, MEAN, COEF. Its `Debug` shows the tag as its four characters and
/// the CRC in hex.
#[derive(Clone, Copy, PartialEq, Eq, Default)]
pub struct ChunkEntry {
    /// The chunk's tag.
    pub tag: u32,
    /// Offset of its first byte from the start of the file.
    pub offset: u32,
    /// Its length in bytes.
    pub length: u32,
    /// CRC-32 of its bytes.
    pub crc: u32,
}

impl fmt::Debug for ChunkEntry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ChunkEntry")
            .field("tag", &format_args!("{}", TagName(self.tag)))
            .field("offset", &self.offset)
            .field("length", &self.length)
            .field("crc", &format_args!("{:#010x}", self.crc))
            .finish()
    }
}

/// Everything the header tells, read without decoding anything: the fields
/// of FORMAT.md section 1 and the chunk table, checked against the limits,
/// and what follows from them (the file size, the working memory needed).
///
/// This is the decoder's public `Info`. The encoder builds one from
/// `Header::default()` and writes it with `write_into`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Header {
    /// Format version of the file.
    pub version: u8,
    /// Header flags (bit 0: the file keeps the input's vertex order, see
    /// `keeps_order`; the other bits are 0).
    pub flags: u8,
    /// Vertices per frame.
    pub vertex_count: u32,
    /// Triangles.
    pub triangle_count: u32,
    /// Frames.
    pub frame_count: u32,
    /// Clusters (each with its own PCA basis).
    pub cluster_count: u32,
    /// Sum of the clusters' basis sizes.
    pub basis_total: u32,
    /// Sum over vertices of their cluster's basis size.
    pub coefficient_count: u32,
    /// Largest basis size of a cluster.
    pub max_basis: u32,
    /// Words of the bit-packed bases in working memory (FORMAT.md section 7).
    pub basis_words: u32,
    /// The connectivity chunk's counts (its vertex and triangle counts are
    /// the two above).
    pub connectivity: ConnectivityCounts,
    /// Quantisation grid: position = origin + step * grid value, per axis.
    pub grid_origin: [f32; 3],
    /// Quantisation grid step.
    pub grid_step: f32,
    /// The chunk table, in file order: CONN, PERM, CLUS, BASI, MEAN, COEF.
    pub chunks: [ChunkEntry; CHUNK_COUNT],
    /// Total file size the header declares.
    pub file_size: u64,
}

// Encoder-side: not part of the decoder's public `Info`.
#[doc(hidden)]
impl Default for Header {
    /// A header of this format version with every count zero and empty
    /// chunks: the start from which an encoder fills in its fields.
    fn default() -> Header {
        let mut h = Header {
            version: FORMAT_VERSION,
            flags: 0,
            vertex_count: 0,
            triangle_count: 0,
            frame_count: 0,
            cluster_count: 0,
            basis_total: 0,
            coefficient_count: 0,
            max_basis: 0,
            basis_words: 0,
            connectivity: ConnectivityCounts::default(),
            grid_origin: [0.0; 3],
            grid_step: 0.0,
            chunks: [ChunkEntry::default(); CHUNK_COUNT],
            file_size: 0,
        };
        let empty: [&[u8]; CHUNK_COUNT] = [&[]; CHUNK_COUNT];
        // Empty chunks always fit.
        let _ = h.set_chunks(empty);
        h
    }
}

/// One direction of the header's byte layout: reading fills the fields,
/// writing stores them. Both go through [`Header::fields`].
trait HeaderBytes {
    fn byte(&mut self, v: &mut u8) -> Result<(), Error>;
    fn short(&mut self, v: &mut u16) -> Result<(), Error>;
    fn word(&mut self, v: &mut u32) -> Result<(), Error>;
    fn float(&mut self, v: &mut f32) -> Result<(), Error> {
        let mut bits = v.to_bits();
        self.word(&mut bits)?;
        *v = f32::from_bits(bits);
        Ok(())
    }
}

impl<'a> HeaderBytes for Reader<'a> {
    fn byte(&mut self, v: &mut u8) -> Result<(), Error> {
        *v = self.u8()?;
        Ok(())
    }
    fn short(&mut self, v: &mut u16) -> Result<(), Error> {
        *v = self.u16()?;
        Ok(())
    }
    fn word(&mut self, v: &mut u32) -> Result<(), Error> {
        *v = self.u32()?;
        Ok(())
    }
}

/// Little-endian writes into a caller's buffer.
struct Writer<'a> {
    out: &'a mut [u8],
    at: usize,
}

impl<'a> Writer<'a> {
    fn put(&mut self, bytes: &[u8]) -> Result<(), Error> {
        let given = self.out.len();
        let end = self.at + bytes.len();
        self.out
            .get_mut(self.at..end)
            .ok_or(Error::OutputTooSmall { needed: end, given })?
            .copy_from_slice(bytes);
        self.at = end;
        Ok(())
    }
}

impl<'a> HeaderBytes for Writer<'a> {
    fn byte(&mut self, v: &mut u8) -> Result<(), Error> {
        self.put(&[*v])
    }
    fn short(&mut self, v: &mut u16) -> Result<(), Error> {
        self.put(&v.to_le_bytes())
    }
    fn word(&mut self, v: &mut u32) -> Result<(), Error> {
        self.put(&v.to_le_bytes())
    }
}

impl Header {
    /// The header's fields after the magic, in file order: the one list that
    /// both [`Header::parse`] and [`Header::write_into`] follow.
    fn fields(&mut self, chunk_count: &mut u16, io: &mut impl HeaderBytes) -> Result<(), Error> {
        io.byte(&mut self.version)?;
        io.byte(&mut self.flags)?;
        io.short(chunk_count)?;
        let c = &mut self.connectivity;
        for x in [
            &mut self.vertex_count,
            &mut self.triangle_count,
            &mut self.frame_count,
            &mut self.cluster_count,
            &mut self.basis_total,
            &mut self.coefficient_count,
            &mut self.max_basis,
            &mut c.virtual_vertex_count,
            &mut c.virtual_triangle_count,
            &mut c.border_elements,
            &mut c.stack_depth,
            &mut self.basis_words,
        ] {
            io.word(x)?;
        }
        for x in &mut self.grid_origin {
            io.float(x)?;
        }
        io.float(&mut self.grid_step)?;
        for e in &mut self.chunks {
            io.word(&mut e.tag)?;
            io.word(&mut e.length)?;
            io.word(&mut e.crc)?;
        }
        Ok(())
    }

    /// Reads and validates the header of a .dym file: magic, version, header
    /// CRC, declared counts against [`limits`] and against each other, chunk
    /// table against the length of `bytes`. Chunk CRCs are checked by
    /// [`Self::check_chunks`].
    pub fn parse(bytes: &[u8]) -> Result<Self, Error> {
        if bytes.len() < 5 {
            return Err(if bytes.len() >= 4 && bytes[..4] != MAGIC {
                Error::BadMagic
            } else {
                Error::Truncated
            });
        }
        if bytes[..4] != MAGIC {
            return Err(Error::BadMagic);
        }
        // Version 1 (before 16-bit bases and coefficients) is not read.
        let version = bytes[4];
        if version != FORMAT_VERSION {
            return Err(Error::UnsupportedVersion { version });
        }
        if bytes.len() < HEADER_BYTES {
            return Err(Error::Truncated);
        }
        let stored_crc = Reader::new(&bytes[HEADER_BYTES - 4..HEADER_BYTES]).u32()?;
        if crc32(&bytes[..HEADER_BYTES - 4]) != stored_crc {
            return Err(Error::ChecksumMismatch { chunk: HEADER_TAG });
        }
        let mut h = Header::default();
        let mut chunk_count = 0;
        h.fields(
            &mut chunk_count,
            &mut Reader::new(&bytes[4..HEADER_BYTES - 4]),
        )?;
        h.connectivity.vertex_count = h.vertex_count;
        h.connectivity.triangle_count = h.triangle_count;
        if h.flags & !FLAG_KEEPS_ORDER != 0 || usize::from(chunk_count) != CHUNK_COUNT {
            return Err(Error::InvalidHeader);
        }
        let mut offset = HEADER_BYTES as u64;
        for (entry, chunk) in h.chunks.iter_mut().zip(Chunk::ALL) {
            if entry.tag != chunk.tag() {
                return Err(Error::MissingChunk { chunk: chunk.tag() });
            }
            entry.offset = offset as u32;
            offset += u64::from(entry.length);
            if offset > u64::from(u32::MAX) {
                return Err(Error::InvalidHeader);
            }
        }
        h.file_size = offset;
        h.validate()?;
        if (bytes.len() as u64) < h.file_size {
            return Err(Error::Truncated);
        }
        if (bytes.len() as u64) > h.file_size {
            return Err(Error::TrailingBytes);
        }
        Ok(h)
    }

    /// Writes the [`HEADER_BYTES`] bytes of the header (magic, fields, chunk
    /// table, header CRC) to the start of `out`, without allocating; returns
    /// how many bytes it wrote. The chunk bodies follow, in table order
    /// ([`Header::set_chunks`] makes the table describe them).
    #[doc(hidden)]
    pub fn write_into(&self, out: &mut [u8]) -> Result<usize, Error> {
        let given = out.len();
        let out = out.get_mut(..HEADER_BYTES).ok_or(Error::OutputTooSmall {
            needed: HEADER_BYTES,
            given,
        })?;
        let (body, crc) = out.split_at_mut(HEADER_BYTES - 4);
        body[..4].copy_from_slice(&MAGIC);
        let mut fields = *self;
        let mut chunk_count = CHUNK_COUNT as u16;
        fields.fields(
            &mut chunk_count,
            &mut Writer {
                out: &mut body[4..],
                at: 0,
            },
        )?;
        crc.copy_from_slice(&crc32(body).to_le_bytes());
        Ok(HEADER_BYTES)
    }

    /// Makes the chunk table and the file size describe `bodies` (in
    /// [`Chunk::ALL`] order) stored back to back after the header: tags,
    /// offsets, lengths and CRCs. Fails with [`Error::InvalidHeader`] if the
    /// file would pass 4 GiB.
    #[doc(hidden)]
    pub fn set_chunks(&mut self, bodies: [&[u8]; CHUNK_COUNT]) -> Result<(), Error> {
        let mut offset = HEADER_BYTES as u64;
        for ((entry, chunk), body) in self.chunks.iter_mut().zip(Chunk::ALL).zip(bodies) {
            let length = u32::try_from(body.len()).map_err(|_| Error::InvalidHeader)?;
            *entry = ChunkEntry {
                tag: chunk.tag(),
                offset: u32::try_from(offset).map_err(|_| Error::InvalidHeader)?,
                length,
                crc: crc32(body),
            };
            offset += u64::from(length);
        }
        if offset > u64::from(u32::MAX) {
            return Err(Error::InvalidHeader);
        }
        self.file_size = offset;
        Ok(())
    }

    /// The limits of FORMAT.md section 1 and the connectivity's own.
    fn validate(&self) -> Result<(), Error> {
        use limits::*;
        let ok = self.vertex_count >= 1
            && self.vertex_count <= MAX_VERTICES
            && self.triangle_count <= MAX_TRIANGLES
            && self.frame_count >= 1
            && self.frame_count <= MAX_FRAMES
            && self.cluster_count >= 1
            && self.cluster_count <= MAX_CLUSTERS
            && self.cluster_count <= self.vertex_count
            && self.max_basis <= MAX_BASIS
            && self.max_basis <= 3 * self.frame_count
            && u64::from(self.basis_total)
                <= u64::from(self.max_basis) * u64::from(self.cluster_count)
            && u64::from(self.coefficient_count)
                <= u64::from(self.max_basis) * u64::from(self.vertex_count)
            && u64::from(self.basis_words)
                <= u64::from(self.basis_total) * (u64::from(self.frame_count) * 3 / 2 + 1)
            && self.grid_step.is_finite()
            && self.grid_step > 0.0
            && self.grid_origin.iter().all(|x| x.is_finite());
        if !ok {
            return Err(Error::InvalidHeader);
        }
        self.connectivity.validate()?;
        match self.layout() {
            Some(l) if (l.total as u64) <= MAX_WORK_WORDS => Ok(()),
            _ => Err(Error::InvalidHeader),
        }
    }

    /// True if decoded vertices come back in the input's order.
    pub fn keeps_order(&self) -> bool {
        self.flags & FLAG_KEEPS_ORDER != 0
    }

    /// Words (`i32`) of working memory [`crate::Decoder::new`] needs.
    pub fn work_words(&self) -> usize {
        self.layout().map(|l| l.total).unwrap_or(usize::MAX)
    }

    /// Bytes of working memory [`crate::Decoder::new`] needs.
    pub fn work_bytes(&self) -> usize {
        self.work_words().saturating_mul(4)
    }

    /// The position of a grid point, `origin + step * g` per axis in `f32`
    /// (FORMAT.md section 2), exactly as every decoder computes it.
    pub fn grid_to_f32(&self, g: [i32; 3]) -> [f32; 3] {
        let s = self.grid_step;
        [
            self.grid_origin[0] + s * g[0] as f32,
            self.grid_origin[1] + s * g[1] as f32,
            self.grid_origin[2] + s * g[2] as f32,
        ]
    }

    /// Where the reference decoder keeps each array in the working memory,
    /// or `None` if the sizes overflow. Its total is a limit of the format.
    pub(crate) fn layout(&self) -> Option<Layout> {
        Layout::new(&Sizes {
            vertices: self.vertex_count as usize,
            clusters: self.cluster_count as usize,
            frames: self.frame_count as usize,
            components: self.basis_total as usize,
            coefficients: self.coefficient_count as usize,
            basis_words: self.basis_words as usize,
            scratch_words: scratch_words(&self.connectivity)?,
        })
    }

    /// The bytes of chunk `chunk` of `file`.
    pub(crate) fn chunk<'a>(&self, file: &'a [u8], chunk: Chunk) -> Result<&'a [u8], Error> {
        let e = &self.chunks[chunk.index()];
        let start = e.offset as usize;
        let end = start
            .checked_add(e.length as usize)
            .ok_or(Error::Truncated)?;
        file.get(start..end).ok_or(Error::Truncated)
    }

    /// Checks every chunk's CRC-32 against the bytes of `file`.
    pub fn check_chunks(&self, file: &[u8]) -> Result<(), Error> {
        for (e, chunk) in self.chunks.iter().zip(Chunk::ALL) {
            if crc32(self.chunk(file, chunk)?) != e.crc {
                return Err(Error::ChecksumMismatch { chunk: e.tag });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A header whose every field has its own non-trivial value, within the
    /// limits, written and parsed back: one field list, both directions.
    #[test]
    fn header_round_trips_through_its_bytes() {
        let mut h = Header {
            flags: FLAG_KEEPS_ORDER,
            vertex_count: 70_001,
            triangle_count: 139_003,
            frame_count: 301,
            cluster_count: 17,
            basis_total: 411,
            coefficient_count: 1_234_567,
            max_basis: 57,
            basis_words: 98_765,
            connectivity: ConnectivityCounts {
                vertex_count: 70_001,
                triangle_count: 139_003,
                virtual_vertex_count: 29,
                virtual_triangle_count: 613,
                border_elements: 4_097,
                stack_depth: 83,
            },
            grid_origin: [-12.5, 0.375, 1.0e-3],
            grid_step: 3.0517578e-5,
            ..Header::default()
        };
        let bodies: [std::vec::Vec<u8>; CHUNK_COUNT] =
            [7, 0, 19, 1, 300, 5].map(|n| (0..n).map(|i| (i * 31 + n) as u8).collect());
        h.set_chunks(bodies.each_ref().map(|b| b.as_slice()))
            .unwrap();
        let mut file = std::vec![0u8; HEADER_BYTES];
        assert_eq!(h.write_into(&mut file), Ok(HEADER_BYTES));
        for b in &bodies {
            file.extend_from_slice(b);
        }
        let parsed = Header::parse(&file).unwrap();
        assert_eq!(parsed, h);
        assert_eq!(parsed.file_size, file.len() as u64);
        assert_eq!(
            parsed.chunks[Chunk::Mean.index()].offset,
            HEADER_BYTES as u32 + 27
        );
        assert_eq!(parsed.check_chunks(&file), Ok(()));
        // Byte for byte where FORMAT.md puts the fields.
        let word = |at: usize| u32::from_le_bytes(file[at..at + 4].try_into().unwrap());
        assert_eq!(&file[..6], b"DYMS\x02\x01");
        assert_eq!(
            [word(8), word(36), word(48), word(52)],
            [70_001, 29, 83, 98_765]
        );
        assert_eq!(word(68), 3.0517578e-5f32.to_bits());
        assert_eq!([word(72), word(76)], [Chunk::Conn.tag(), 7]);
        // Too small a buffer is an error, not a panic.
        assert_eq!(
            h.write_into(&mut [0u8; HEADER_BYTES - 1]),
            Err(Error::OutputTooSmall {
                needed: HEADER_BYTES,
                given: HEADER_BYTES - 1
            })
        );
    }

    /// `Info`'s `Debug` names each chunk by its tag.
    #[test]
    fn chunk_entries_show_their_tags() {
        let e = ChunkEntry {
            tag: Chunk::Basi.tag(),
            offset: 148,
            length: 7,
            crc: 0xdead_beef,
        };
        assert_eq!(
            std::format!("{:?}", e),
            "ChunkEntry { tag: BASI, offset: 148, length: 7, crc: 0xdeadbeef }"
        );
        let odd = ChunkEntry { tag: 7, ..e };
        assert!(std::format!("{:?}", odd).contains("tag: 0x00000007"));
    }

    #[test]
    fn chunks_know_their_tags_and_places() {
        for (i, c) in Chunk::ALL.iter().enumerate() {
            assert_eq!(c.index(), i);
            assert_eq!(c.tag().to_le_bytes(), *c.name());
        }
        assert_eq!(Chunk::Coef.tag(), tag(b"COEF"));
    }
}
