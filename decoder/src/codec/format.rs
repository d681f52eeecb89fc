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
pub const FORMAT_VERSION: u8 = 7;

/// The four magic bytes at the start of every file.
pub const MAGIC: [u8; 4] = *b"DYMS";

/// A four-character tag as a little-endian `u32` (how chunk tags are stored).
pub const fn tag(name: &[u8; 4]) -> u32 {
    u32::from_le_bytes(*name)
}

/// The tag that [`Error::ChecksumMismatch`] names for the header's own CRC.
pub const HEADER_TAG: u32 = tag(b"HEAD");

/// Most chunk table entries: CONN, VMAP, TRIS, GRUP, CLUS, BASI, MEAN,
/// COEF and SEGT; which a file stores follows its flags
/// ([`Chunk::is_present`]).
pub const CHUNK_COUNT: usize = 9;

/// The tag of the segment table chunk (FORMAT.md section 1.1).
pub const SEGT_TAG: u32 = tag(b"SEGT");

/// Words of one segment table entry: frame count, cluster count, basis
/// total, coefficient count, max basis, basis words, then length and CRC of
/// its CLUS, BASI, MEAN and COEF.
pub const SEGMENT_ENTRY_WORDS: usize = 14;

/// The chunks of a file, in the order they are stored. CONN, VMAP, CLUS,
/// BASI, MEAN and COEF are in every file; TRIS and GRUP only where the
/// header says ([`Chunk::is_present`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Chunk {
    /// Connectivity (EdgeBreaker, section 9).
    Conn,
    /// Vertex map: which coded vertices share geometry, and which output
    /// vertices each geometry vertex stands for (section 5).
    Vmap,
    /// Triangle side data: group labels, corner members, side triangles
    /// (section 5.2).
    Tris,
    /// Group table: names and ranges (section 5.3).
    Grup,
    /// Cluster table and labels (section 6).
    Clus,
    /// PCA bases (section 7).
    Basi,
    /// Mean trajectories (section 7).
    Mean,
    /// PCA coefficients (section 8).
    Coef,
    /// Segment table (section 1.1): only in a file with [`FLAG_SEGMENTS`],
    /// whose CLUS, BASI, MEAN and COEF are then per segment, after it.
    Segt,
}

impl Chunk {
    /// Every chunk, in file order.
    pub const ALL: [Chunk; CHUNK_COUNT] = [
        Chunk::Conn,
        Chunk::Vmap,
        Chunk::Tris,
        Chunk::Grup,
        Chunk::Clus,
        Chunk::Basi,
        Chunk::Mean,
        Chunk::Coef,
        Chunk::Segt,
    ];

    /// The chunks a segment holds (one segment's model), in storage order.
    pub const SEGMENT: [Chunk; 4] = [Chunk::Clus, Chunk::Basi, Chunk::Mean, Chunk::Coef];

    /// Its position in [`Header::chunks`] (every chunk has one, present or not).
    pub const fn index(self) -> usize {
        self as usize
    }

    /// Its four characters.
    pub const fn name(self) -> &'static [u8; 4] {
        match self {
            Chunk::Conn => b"CONN",
            Chunk::Vmap => b"VMAP",
            Chunk::Tris => b"TRIS",
            Chunk::Grup => b"GRUP",
            Chunk::Clus => b"CLUS",
            Chunk::Basi => b"BASI",
            Chunk::Mean => b"MEAN",
            Chunk::Coef => b"COEF",
            Chunk::Segt => b"SEGT",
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

    /// Whether a file with these header `flags` and `named_groups` group
    /// table entries lists this chunk in its chunk table: TRIS with
    /// [`FLAG_MESH`] or more than one group, GRUP with [`FLAG_GROUPS`];
    /// with [`FLAG_SEGMENTS`] SEGT, and CLUS, BASI, MEAN and COEF not (they
    /// are in the segments) but for the shared model's CLUS and COEF with
    /// [`FLAG_SHARED_MODEL`]; CONN and VMAP always.
    pub const fn is_present(self, flags: u8, named_groups: u32) -> bool {
        let segmented = flags & FLAG_SEGMENTS != 0;
        let shared = flags & FLAG_SHARED_MODEL != 0;
        match self {
            Chunk::Tris => flags & FLAG_MESH != 0 || named_groups > 1,
            Chunk::Grup => flags & FLAG_GROUPS != 0,
            Chunk::Segt => segmented,
            Chunk::Clus | Chunk::Coef => !segmented || shared,
            Chunk::Basi | Chunk::Mean => !segmented,
            Chunk::Conn | Chunk::Vmap => true,
        }
    }
}

/// Bytes of the fixed header before the optional blocks and the chunk table.
pub const FIXED_HEADER_BYTES: usize = 72;

/// Header flag: the file carries the input's vertex order (VMAP codes
/// output indices).
pub const FLAG_KEEPS_ORDER: u8 = 1;
/// Header flag: the mesh block (coded vertex, alias and side triangle
/// counts) follows the fixed header, and the file has a TRIS chunk.
pub const FLAG_MESH: u8 = 2;
/// Header flag: the group block (the group table's length) follows, and
/// the file has a GRUP chunk.
pub const FLAG_GROUPS: u8 = 4;
/// Header flag: the time block (frame rate and start time) follows.
pub const FLAG_TIME: u8 = 8;
/// Header flag (format 5): the segment block (segment count, most frames
/// of a segment) follows, the chunk table ends with SEGT, and each
/// segment's CLUS, BASI, MEAN and COEF follow the chunks.
pub const FLAG_SEGMENTS: u8 = 16;
/// Header flag (format 6, only with [`FLAG_SEGMENTS`]): the segments share
/// one model's clusters and coefficients, the CLUS and COEF chunks stored
/// once among the global chunks; each segment stores its BASI and MEAN
/// only (FORMAT.md section 1.1).
pub const FLAG_SHARED_MODEL: u8 = 32;
const KNOWN_FLAGS: u8 =
    FLAG_KEEPS_ORDER | FLAG_MESH | FLAG_GROUPS | FLAG_TIME | FLAG_SEGMENTS | FLAG_SHARED_MODEL;

/// Bytes of the optional header blocks that `flags` switch on.
pub const fn block_bytes(flags: u8) -> usize {
    let mut n = 0;
    if flags & FLAG_MESH != 0 {
        n += 12;
    }
    if flags & FLAG_GROUPS != 0 {
        n += 4;
    }
    if flags & FLAG_TIME != 0 {
        n += 16;
    }
    if flags & FLAG_SEGMENTS != 0 {
        n += 8;
    }
    n
}

/// Offset of the chunk table in a file with these header flags.
pub const fn table_offset(flags: u8) -> usize {
    FIXED_HEADER_BYTES + block_bytes(flags)
}

/// Bytes of the whole header (fixed part, blocks, `chunk_count` table
/// entries, header CRC) of a file with these flags.
pub const fn header_bytes(flags: u8, chunk_count: usize) -> usize {
    table_offset(flags) + 12 * chunk_count + 4
}

/// Recomputes every chunk CRC and the header CRC of a file whose bytes
/// were edited, so that the chunk decoders (not the CRC checks) see the
/// edit (for tests: decoding never uses it). The header's layout follows its flags (byte 5) and chunk count
/// (bytes 6 and 7), as edited.
pub fn reseal(bytes: &mut [u8]) {
    if bytes.len() < 8 {
        return;
    }
    let flags = bytes[5];
    let count = u16::from_le_bytes([bytes[6], bytes[7]]) as usize;
    let (table, end) = (table_offset(flags), header_bytes(flags, count));
    if bytes.len() < end {
        return;
    }
    let mut offset = end;
    for i in 0..count {
        let e = table + 12 * i;
        let len = u32::from_le_bytes(bytes[e + 4..e + 8].try_into().unwrap()) as usize;
        let stop = offset.saturating_add(len).min(bytes.len());
        let tag = u32::from_le_bytes(bytes[e..e + 4].try_into().unwrap());
        if tag == SEGT_TAG && flags & FLAG_SEGMENTS != 0 {
            // The segments' chunks follow the table: their CRCs first.
            let (head, tail) = bytes.split_at_mut(stop);
            let table = &mut head[offset.min(stop)..];
            let mut at = 0usize;
            for entry in table.chunks_exact_mut(4 * SEGMENT_ENTRY_WORDS) {
                for k in 0..4 {
                    let w = 4 * (6 + 2 * k);
                    let n = u32::from_le_bytes(entry[w..w + 4].try_into().unwrap()) as usize;
                    let from = at.min(tail.len());
                    let to = at.saturating_add(n).min(tail.len());
                    let c = super::crc::crc32(&tail[from..to]);
                    entry[w + 4..w + 8].copy_from_slice(&c.to_le_bytes());
                    at = at.saturating_add(n);
                }
            }
        }
        let crc = super::crc::crc32(&bytes[offset.min(stop)..stop]);
        bytes[e + 8..e + 12].copy_from_slice(&crc.to_le_bytes());
        offset = stop;
    }
    let crc = super::crc::crc32(&bytes[..end - 4]);
    bytes[end - 4..end].copy_from_slice(&crc.to_le_bytes());
}

/// The connectivity's counts (FORMAT.md section 9.2), the header's
/// [`Info::connectivity`](crate::Info::connectivity): the real and virtual
/// vertices and triangles of the CONN chunk, and the border and stack sizes
/// that size the connectivity decoder's scratch (part of
/// [`Info::work_words`](crate::Info::work_words)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ConnectivityCounts {
    /// Real (coded) vertices, isolated ones included.
    pub vertex_count: u32,
    /// Real (coded) triangles.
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

/// When the frames are (the header's time block): frame `f` is at
/// `start + f * denominator / numerator` seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeBase {
    /// Frames ...
    pub rate_numerator: u32,
    /// ... per this many seconds.
    pub rate_denominator: u32,
    /// Time of frame 0, in seconds.
    pub start: f64,
}

/// Where one chunk lies in the file: an entry of the header's chunk table,
/// [`Info::chunks`](crate::Info::chunks), by [`Chunk::index`]: CONN,
/// VMAP, TRIS, GRUP, CLUS, BASI, MEAN, COEF (absent chunks have length 0). Its `Debug` shows the tag as its four characters and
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

/// One temporal segment of a file (format 5, FORMAT.md section 1.1): its
/// frames and its own cluster PCA model (CLUS, BASI, MEAN and COEF), which
/// the decoder loads into the working memory on its own. A file without
/// [`FLAG_SEGMENTS`] is one segment, its header's counts and chunks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Segment {
    /// Its place in the segment table.
    pub index: u32,
    /// Its first frame in the file.
    pub first_frame: u32,
    /// Its frames.
    pub frame_count: u32,
    /// Its clusters.
    pub cluster_count: u32,
    /// Sum of its clusters' basis sizes.
    pub basis_total: u32,
    /// Sum over geometry vertices of their cluster's basis size.
    pub coefficient_count: u32,
    /// Its largest basis.
    pub max_basis: u32,
    /// Words of its bit-packed bases.
    pub basis_words: u32,
    /// Its CLUS, BASI, MEAN and COEF chunks ([`Chunk::SEGMENT`] order),
    /// offsets from the start of the file: with [`Segment::shared`], CLUS
    /// and COEF are the file's global ones.
    pub chunks: [ChunkEntry; 4],
    /// True if it takes its clusters and coefficients from the file's
    /// shared model ([`FLAG_SHARED_MODEL`]) and stores only BASI and MEAN.
    pub shared: bool,
}

impl Segment {
    /// Its frames in the file.
    pub fn frames(&self) -> core::ops::Range<u32> {
        self.first_frame..self.first_frame + self.frame_count
    }

    /// Its bytes in the file: the chunks it stores, back to back (its
    /// four, or BASI and MEAN with [`Segment::shared`]).
    pub fn byte_range(&self) -> core::ops::Range<usize> {
        let (first, last) = if self.shared { (1, 2) } else { (0, 3) };
        let start = self.chunks[first].offset as usize;
        let end = self.chunks[last].offset as usize + self.chunks[last].length as usize;
        start..end
    }

    /// The entry of chunk `chunk` (one of [`Chunk::SEGMENT`]).
    pub(crate) fn entry(&self, chunk: Chunk) -> &ChunkEntry {
        let i = match chunk {
            Chunk::Clus => 0,
            Chunk::Basi => 1,
            Chunk::Mean => 2,
            _ => 3,
        };
        &self.chunks[i]
    }

    /// The bytes of its chunk `chunk` (one of [`Chunk::SEGMENT`]).
    pub(crate) fn chunk<'a>(&self, file: &'a [u8], chunk: Chunk) -> Result<&'a [u8], Error> {
        let e = self.entry(chunk);
        let start = e.offset as usize;
        let end = start
            .checked_add(e.length as usize)
            .ok_or(Error::Truncated)?;
        file.get(start..end).ok_or(Error::Truncated)
    }

    /// Checks its four chunks' CRC-32s against the bytes of `file` (the
    /// shared model's CLUS and COEF again with [`Segment::shared`]: they
    /// are global chunks, in every prefix that opens).
    pub fn check_chunks(&self, file: &[u8]) -> Result<(), Error> {
        for c in Chunk::SEGMENT {
            if crc32(self.chunk(file, c)?) != self.entry(c).crc {
                return Err(Error::ChecksumMismatch { chunk: c.tag() });
            }
        }
        Ok(())
    }
}

/// What the bytes of a file arrived so far hold (progressive decoding,
/// FORMAT.md section 1.2): [`Header::arrival`], [`crate::Decoder::feed`],
/// [`crate::Progressive::feed`]. Segments arrive in their order: segments
/// `0..segments`, frames `0..frames`, decode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Arrival {
    /// Segments held whole: segments `0..segments` can be loaded.
    pub segments: u32,
    /// Frames that decode: frames `0..frames` (the first frame of the first
    /// segment not held, or the frame count).
    pub frames: u32,
    /// Bytes held (the prefix's length).
    pub held: u64,
    /// Bytes needed for the next segment to be held whole (the end of its
    /// COEF chunk; before the file opens, [`Header::open_bytes`]), or the
    /// file size once every segment is held.
    pub needed: u64,
}

impl Arrival {
    /// True once the whole file is held.
    pub fn is_complete(&self) -> bool {
        self.held >= self.needed
    }
}

/// Everything the header tells, read without decoding anything: the fields
/// of FORMAT.md section 1 and the chunk table, checked against the limits,
/// and what follows from them (the file size, the working memory needed).
///
/// This is the decoder's public `Info`. Counts of three kinds of vertices
/// appear: the *output* vertices ([`Header::vertex_count`]: the input's,
/// what a frame holds), the *coded* vertices that the connectivity
/// traverses (`connectivity.vertex_count`: the output vertices welded where
/// their trajectories are identical, then cut into one per fan of
/// triangles) and the *geometry* vertices whose positions are coded
/// ([`Header::geometry_vertex_count`]: coded vertices less the aliases,
/// extra fans of a welded vertex). For a manifold, indexed input all three
/// are equal. The encoder builds one from `Header::default()` and writes it
/// with `write_into`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Header {
    /// Format version of the file.
    pub version: u8,
    /// Header flags (bit 0: the file keeps the input's vertex order, see
    /// `keeps_order`; bits 1 to 3: the mesh, group and time blocks). The
    /// encoder sets bit 0; [`Header::set_chunks`] derives the others from
    /// the counts.
    pub flags: u8,
    /// Output vertices per frame: the input's vertex count.
    pub vertex_count: u32,
    /// Output triangles: coded ones and side triangles.
    pub triangle_count: u32,
    /// Frames.
    pub frame_count: u32,
    /// Clusters (each with its own PCA basis).
    pub cluster_count: u32,
    /// Sum of the clusters' basis sizes.
    pub basis_total: u32,
    /// Sum over geometry vertices of their cluster's basis size.
    pub coefficient_count: u32,
    /// Largest basis size of a cluster.
    pub max_basis: u32,
    /// Words of the bit-packed bases in working memory (FORMAT.md section 7).
    pub basis_words: u32,
    /// The connectivity chunk's counts: its vertex count is the coded
    /// vertices', its triangle count the coded triangles'
    /// (`triangle_count - side_triangle_count`).
    pub connectivity: ConnectivityCounts,
    /// Coded vertices that share an earlier coded vertex's geometry (the
    /// second and later fans of a non-manifold vertex).
    pub alias_count: u32,
    /// Triangles coded in the TRIS chunk rather than by the connectivity:
    /// those with two equal corners once vertices are welded.
    pub side_triangle_count: u32,
    /// Entries of the group table (GRUP chunk); 0 if the file has none
    /// (then it is one unnamed group, see [`Header::group_count`]).
    pub named_groups: u32,
    /// When the frames are, if the file says.
    pub time: Option<TimeBase>,
    /// Quantisation grid: position = origin + step * grid value, per axis.
    pub grid_origin: [f32; 3],
    /// Quantisation grid step.
    pub grid_step: f32,
    /// Every chunk's entry, by [`Chunk::index`]: CONN, VMAP, TRIS, GRUP,
    /// CLUS, BASI, MEAN, COEF. A chunk the file does not store has length 0
    /// and sits where it would be.
    pub chunks: [ChunkEntry; CHUNK_COUNT],
    /// Total file size the header declares.
    pub file_size: u64,
    /// Temporal segments (format 5): 1 for a file without
    /// [`FLAG_SEGMENTS`], whose one segment is its CLUS, BASI, MEAN and COEF
    /// chunks.
    pub segment_count: u32,
    /// Most frames of a segment: what sizes the working memory (the frame
    /// count for a file of one segment).
    pub segment_frames: u32,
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
            alias_count: 0,
            side_triangle_count: 0,
            named_groups: 0,
            time: None,
            grid_origin: [0.0; 3],
            grid_step: 0.0,
            chunks: [ChunkEntry::default(); CHUNK_COUNT],
            file_size: 0,
            segment_count: 1,
            segment_frames: 0,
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
    /// both [`Header::parse`] and [`Header::write_into`] follow. The blocks
    /// and the table entries that the flags (read first) switch on are
    /// read or written; a missing block leaves its fields as they are.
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
        if self.flags & FLAG_MESH != 0 {
            io.word(&mut self.connectivity.vertex_count)?;
            io.word(&mut self.alias_count)?;
            io.word(&mut self.side_triangle_count)?;
        }
        if self.flags & FLAG_GROUPS != 0 {
            io.word(&mut self.named_groups)?;
        }
        if self.flags & FLAG_TIME != 0 {
            let mut t = self.time.unwrap_or(TimeBase {
                rate_numerator: 0,
                rate_denominator: 0,
                start: 0.0,
            });
            let bits = t.start.to_bits();
            let (mut lo, mut hi) = (bits as u32, (bits >> 32) as u32);
            io.word(&mut t.rate_numerator)?;
            io.word(&mut t.rate_denominator)?;
            io.word(&mut lo)?;
            io.word(&mut hi)?;
            t.start = f64::from_bits(u64::from(hi) << 32 | u64::from(lo));
            self.time = Some(t);
        }
        if self.flags & FLAG_SEGMENTS != 0 {
            io.word(&mut self.segment_count)?;
            io.word(&mut self.segment_frames)?;
        }
        let (flags, groups) = (self.flags, self.named_groups);
        for (e, chunk) in self.chunks.iter_mut().zip(Chunk::ALL) {
            if chunk.is_present(flags, groups) {
                io.word(&mut e.tag)?;
                io.word(&mut e.length)?;
                io.word(&mut e.crc)?;
            }
        }
        Ok(())
    }

    /// The flags that describe this header's counts: [`FLAG_KEEPS_ORDER`]
    /// as set, the block flags from what the blocks would hold.
    fn derived_flags(&self) -> u8 {
        let mut f = self.flags & (FLAG_KEEPS_ORDER | FLAG_SEGMENTS | FLAG_SHARED_MODEL);
        if self.connectivity.vertex_count != self.vertex_count
            || self.alias_count != 0
            || self.side_triangle_count != 0
        {
            f |= FLAG_MESH;
        }
        if self.named_groups != 0 {
            f |= FLAG_GROUPS;
        }
        if self.time.is_some() {
            f |= FLAG_TIME;
        }
        f
    }

    /// Chunks stored in the file (the table's length).
    pub fn chunk_count(&self) -> usize {
        Chunk::ALL
            .iter()
            .filter(|c| c.is_present(self.flags, self.named_groups))
            .count()
    }

    /// Bytes of this file's header: fixed part, blocks, chunk table, CRC.
    pub fn header_bytes(&self) -> usize {
        header_bytes(self.flags, self.chunk_count())
    }

    /// Reads and validates the header of a .dym file: magic, version, header
    /// CRC, declared counts against [`limits`] and against each other, chunk
    /// table against the length of `bytes`. Chunk CRCs are checked by
    /// [`Self::check_chunks`].
    pub fn parse(bytes: &[u8]) -> Result<Self, Error> {
        let h = Header::parse_prefix(bytes)?;
        if (bytes.len() as u64) < h.file_size {
            return Err(Error::Truncated);
        }
        Ok(h)
    }

    /// [`Header::parse`] of a *prefix* of a file (progressive decoding,
    /// FORMAT.md section 1.2): `prefix` must hold at least the
    /// [`Header::open_bytes`] bytes (the header, the global chunks and the
    /// segment table; [`Header::bytes_to_open`] tells how many before the
    /// header is whole), else [`Error::Truncated`]; bytes beyond the file
    /// the header declares are [`Error::TrailingBytes`]. Checks everything
    /// [`Header::parse`] does (the segment table whole) but the file's
    /// length; no chunk CRC but the header's and SEGT's.
    pub fn parse_prefix(prefix: &[u8]) -> Result<Self, Error> {
        let mut h = Header::parse_table(prefix)?;
        if h.flags & FLAG_SEGMENTS != 0 {
            h.file_size += h.check_segment_table(prefix)?;
            if h.file_size > u64::from(u32::MAX) {
                return Err(Chunk::Segt.corrupt());
            }
        }
        if prefix.len() < h.open_bytes() {
            return Err(Error::Truncated);
        }
        if (prefix.len() as u64) > h.file_size {
            return Err(Error::TrailingBytes);
        }
        Ok(h)
    }

    /// How many bytes of the start of a file a progressive decoder needs
    /// before it opens ([`crate::Progressive::open`],
    /// [`crate::Decoder::open_prefix`]), as far as `prefix` (the bytes
    /// arrived so far) tells: `n` such that a prefix of `n` bytes or more
    /// opens, if the file is valid. While the header is not whole the answer
    /// is the next size that tells more (8 bytes, then the fixed fields and
    /// blocks, then the whole header); once it is, it is
    /// [`Header::open_bytes`], final. So `prefix.len() >= n` means "open
    /// now", and the value never decreases as the prefix grows.
    ///
    /// Fails, with the error [`Header::parse`] would give, as soon as the
    /// prefix shows the file invalid: a wrong magic (even its first bytes),
    /// version or flags, a header CRC or field out of limits, and once it
    /// holds the segment table, a bad table.
    pub fn bytes_to_open(prefix: &[u8]) -> Result<usize, Error> {
        let n = prefix.len();
        let magic = n.min(4);
        if prefix[..magic] != MAGIC[..magic] {
            return Err(Error::BadMagic);
        }
        if n >= 5 && prefix[4] != FORMAT_VERSION {
            return Err(Error::UnsupportedVersion { version: prefix[4] });
        }
        if n < 8 {
            return Ok(8);
        }
        let flags = prefix[5];
        if flags & !KNOWN_FLAGS != 0 {
            return Err(Error::InvalidHeader);
        }
        let fixed = table_offset(flags);
        if n < fixed {
            return Ok(fixed);
        }
        let mut probe = Header::default();
        probe.fields_before_table(&mut 0, &mut Reader::new(&prefix[4..fixed]))?;
        let count = Chunk::ALL
            .iter()
            .filter(|c| c.is_present(flags, probe.named_groups))
            .count();
        let total = header_bytes(flags, count);
        if n < total {
            return Ok(total);
        }
        let open = Header::parse_table(prefix)?.open_bytes();
        if n >= open {
            Header::parse_prefix(prefix)?;
        }
        Ok(open)
    }

    /// Bytes a progressive decoder needs to open: the header, the global
    /// chunks (CONN, VMAP, TRIS, GRUP) and, in a file of several segments,
    /// the segment table (SEGT) — everything before the first segment's
    /// CLUS ([`Segment::byte_range`]).
    pub fn open_bytes(&self) -> usize {
        let e = if self.is_segmented() {
            &self.chunks[Chunk::Segt.index()]
        } else {
            &self.chunks[Chunk::Clus.index()]
        };
        e.offset as usize
            + if self.is_segmented() {
                e.length as usize
            } else {
                0
            }
    }

    /// The header and chunk table of `bytes`, validated against the limits
    /// (the segment table not read: [`Header::parse_prefix`]).
    fn parse_table(bytes: &[u8]) -> Result<Self, Error> {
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
        // Versions 1 and 2 are not read.
        let version = bytes[4];
        if version != FORMAT_VERSION {
            return Err(Error::UnsupportedVersion { version });
        }
        if bytes.len() < 8 {
            return Err(Error::Truncated);
        }
        let flags = bytes[5];
        if flags & !KNOWN_FLAGS != 0 {
            return Err(Error::InvalidHeader);
        }
        // The table's length depends on the group count, read before it;
        // the header's CRC covers it all, so read up to the table first.
        let fixed = table_offset(flags);
        if bytes.len() < fixed {
            return Err(Error::Truncated);
        }
        let mut h = Header::default();
        let mut chunk_count = 0u16;
        {
            // The fields before the table, from a copy whose table is absent.
            let mut probe = Header::default();
            let mut n = 0u16;
            let mut r = Reader::new(&bytes[4..fixed]);
            probe.fields_before_table(&mut n, &mut r)?;
            let count = Chunk::ALL
                .iter()
                .filter(|c| c.is_present(flags, probe.named_groups))
                .count();
            let total = header_bytes(flags, count);
            if bytes.len() < total {
                return Err(Error::Truncated);
            }
            let stored_crc = Reader::new(&bytes[total - 4..total]).u32()?;
            if crc32(&bytes[..total - 4]) != stored_crc {
                return Err(Error::ChecksumMismatch { chunk: HEADER_TAG });
            }
            h.fields(&mut chunk_count, &mut Reader::new(&bytes[4..total - 4]))?;
            if usize::from(chunk_count) != count {
                return Err(Error::InvalidHeader);
            }
        }
        if h.flags & FLAG_MESH == 0 {
            h.connectivity.vertex_count = h.vertex_count;
        }
        h.connectivity.triangle_count = h
            .triangle_count
            .checked_sub(h.side_triangle_count)
            .ok_or(Error::InvalidHeader)?;
        let mut offset = h.header_bytes() as u64;
        let (flags, groups) = (h.flags, h.named_groups);
        for (entry, chunk) in h.chunks.iter_mut().zip(Chunk::ALL) {
            if !chunk.is_present(flags, groups) {
                *entry = ChunkEntry {
                    tag: chunk.tag(),
                    offset: offset as u32,
                    length: 0,
                    crc: 0,
                };
                continue;
            }
            if entry.tag != chunk.tag() {
                return Err(Error::MissingChunk { chunk: chunk.tag() });
            }
            entry.offset = offset as u32;
            offset += u64::from(entry.length);
            if offset > u64::from(u32::MAX) {
                return Err(Error::InvalidHeader);
            }
        }
        if h.flags & FLAG_SEGMENTS == 0 {
            h.segment_count = 1;
            h.segment_frames = h.frame_count;
        }
        h.file_size = offset;
        h.validate()?;
        Ok(h)
    }

    /// [`Header::fields`] up to the chunk table (whose length depends on
    /// them).
    fn fields_before_table(
        &mut self,
        chunk_count: &mut u16,
        io: &mut Reader<'_>,
    ) -> Result<(), Error> {
        self.version = io.u8()?;
        self.flags = io.u8()?;
        *chunk_count = io.u16()?;
        io.bytes(FIXED_HEADER_BYTES - 8)?;
        if self.flags & FLAG_MESH != 0 {
            io.bytes(12)?;
        }
        if self.flags & FLAG_GROUPS != 0 {
            self.named_groups = io.u32()?;
        }
        Ok(())
    }

    /// Writes the [`Header::header_bytes`] bytes of the header (magic,
    /// fields, chunk table, header CRC) to the start of `out`, without
    /// allocating; returns how many bytes it wrote. The chunk bodies follow,
    /// in table order ([`Header::set_chunks`] makes the table describe them
    /// and sets the flags).
    #[doc(hidden)]
    pub fn write_into(&self, out: &mut [u8]) -> Result<usize, Error> {
        let n = self.header_bytes();
        let given = out.len();
        let out = out
            .get_mut(..n)
            .ok_or(Error::OutputTooSmall { needed: n, given })?;
        let (body, crc) = out.split_at_mut(n - 4);
        body[..4].copy_from_slice(&MAGIC);
        let mut fields = *self;
        let mut chunk_count = self.chunk_count() as u16;
        fields.fields(
            &mut chunk_count,
            &mut Writer {
                out: &mut body[4..],
                at: 0,
            },
        )?;
        crc.copy_from_slice(&crc32(body).to_le_bytes());
        Ok(n)
    }

    /// Sets the flags from the counts ([`FLAG_KEEPS_ORDER`] stays as set),
    /// and makes the chunk table and the file size describe `bodies` (in
    /// [`Chunk::ALL`] order, the absent chunks' empty) stored back to back
    /// after the header: tags, offsets, lengths and CRCs. Fails with
    /// [`Error::InvalidHeader`] if the file would pass 4 GiB or an absent
    /// chunk has a body.
    #[doc(hidden)]
    pub fn set_chunks(&mut self, bodies: [&[u8]; CHUNK_COUNT]) -> Result<(), Error> {
        self.flags = self.derived_flags();
        self.connectivity.triangle_count =
            self.triangle_count.saturating_sub(self.side_triangle_count);
        if self.flags & FLAG_MESH == 0 {
            self.connectivity.vertex_count = self.vertex_count;
        }
        let mut offset = self.header_bytes() as u64;
        let (flags, groups) = (self.flags, self.named_groups);
        for ((entry, chunk), body) in self.chunks.iter_mut().zip(Chunk::ALL).zip(bodies) {
            let present = chunk.is_present(flags, groups);
            if !present && !body.is_empty() {
                return Err(Error::InvalidHeader);
            }
            let length = u32::try_from(body.len()).map_err(|_| Error::InvalidHeader)?;
            *entry = ChunkEntry {
                tag: chunk.tag(),
                offset: u32::try_from(offset).map_err(|_| Error::InvalidHeader)?,
                length,
                crc: if present { crc32(body) } else { 0 },
            };
            offset += u64::from(length);
        }
        if self.flags & FLAG_SEGMENTS != 0 {
            let table = bodies[Chunk::Segt.index()];
            for entry in table.chunks(4 * SEGMENT_ENTRY_WORDS) {
                let word = |i: usize| {
                    entry
                        .get(4 * i..4 * i + 4)
                        .map_or(0, |b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                };
                for k in 0..4 {
                    offset += u64::from(word(6 + 2 * k));
                }
            }
        } else {
            self.segment_count = 1;
            self.segment_frames = self.frame_count;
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
        let c = &self.connectivity;
        let geometry = u64::from(c.vertex_count) - u64::from(self.alias_count.min(c.vertex_count));
        let time_ok = match self.time {
            None => true,
            Some(t) => t.rate_numerator >= 1 && t.rate_denominator >= 1 && t.start.is_finite(),
        };
        let ok = self.vertex_count >= 1
            && self.vertex_count <= MAX_VERTICES
            && self.triangle_count <= MAX_TRIANGLES
            && self.frame_count >= 1
            && self.frame_count <= MAX_FRAMES
            && self.alias_count < c.vertex_count
            && u64::from(self.alias_count) <= 3 * u64::from(c.triangle_count)
            && geometry <= u64::from(self.vertex_count)
            && self.side_triangle_count <= self.triangle_count
            && (self.flags & FLAG_GROUPS == 0
                || (self.named_groups >= 1 && self.named_groups <= MAX_GROUPS))
            && time_ok
            && self.cluster_count >= 1
            && self.cluster_count <= MAX_CLUSTERS
            && u64::from(self.cluster_count) <= geometry
            && self.segment_count >= 1
            && self.segment_count <= self.frame_count
            && self.segment_frames >= 1
            && self.segment_frames <= self.frame_count
            && (self.flags & FLAG_SEGMENTS != 0
                || (self.segment_count == 1 && self.segment_frames == self.frame_count))
            && (self.flags & FLAG_SHARED_MODEL == 0 || self.flags & FLAG_SEGMENTS != 0)
            && self.max_basis <= MAX_BASIS
            && self.max_basis <= 3 * self.segment_frames
            && u64::from(self.basis_total)
                <= u64::from(self.max_basis) * u64::from(self.cluster_count)
            && u64::from(self.coefficient_count) <= u64::from(self.max_basis) * geometry
            && u64::from(self.basis_words)
                <= u64::from(self.basis_total) * (u64::from(self.segment_frames) * 3 / 2 + 1)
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

    /// Geometry vertices: the coded vertices whose positions the file codes
    /// (welded output vertices, each once).
    pub fn geometry_vertex_count(&self) -> u32 {
        self.connectivity.vertex_count - self.alias_count
    }

    /// Output vertices that repeat a geometry vertex's position (the
    /// members of a welded vertex after its first).
    pub fn extra_member_count(&self) -> u32 {
        self.vertex_count - self.geometry_vertex_count()
    }

    /// Groups of the file: the group table's entries, or 1 (one unnamed
    /// group of every vertex and triangle) for a file without one.
    pub fn group_count(&self) -> u32 {
        self.named_groups.max(1)
    }

    /// The frame rate as an exact fraction `(numerator, denominator)`
    /// frames per second, or `None` if the file does not say (PC2 input,
    /// an OBJ sequence without `--fps`).
    pub fn frame_rate(&self) -> Option<(u32, u32)> {
        self.time.map(|t| (t.rate_numerator, t.rate_denominator))
    }

    /// The time of frame 0 in seconds, if the file has a time base.
    pub fn start_time(&self) -> Option<f64> {
        self.time.map(|t| t.start)
    }

    /// The time of frame `frame` in seconds, `start + frame / rate`, if the
    /// file has a time base.
    pub fn frame_time(&self, frame: u32) -> Option<f64> {
        self.time.map(|t| {
            t.start + f64::from(frame) * f64::from(t.rate_denominator) / f64::from(t.rate_numerator)
        })
    }

    /// The time from frame 0 to the last frame, `(F - 1) / rate` seconds,
    /// if the file has a time base.
    pub fn duration(&self) -> Option<f64> {
        Some(self.frame_time(self.frame_count.saturating_sub(1))? - self.start_time()?)
    }

    /// Words (`i32`) of working memory [`crate::Decoder::new`] needs
    /// (FORMAT.md section 8). It includes the adaptive models of the
    /// stream being decoded (from format 4: up to 73 kB for the coefficient
    /// contexts), so that the decoder's stack stays a few kB.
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
        let c = &self.connectivity;
        let geometry = c.vertex_count.checked_sub(self.alias_count)?;
        Layout::new(&Sizes {
            vertices: self.vertex_count as usize,
            coded: c.vertex_count as usize,
            geometry: geometry as usize,
            extras: self.vertex_count.checked_sub(geometry)? as usize,
            groups: self.named_groups as usize,
            clusters: self.cluster_count as usize,
            frames: self.segment_frames as usize,
            components: self.basis_total as usize,
            coefficients: self.coefficient_count as usize,
            basis_words: self.basis_words as usize,
            scratch_words: scratch_words(&self.connectivity)?,
            max_basis: self.max_basis as usize,
        })
    }

    /// The bytes of chunk `chunk` of `file` (empty for a chunk the file
    /// does not store).
    pub(crate) fn chunk<'a>(&self, file: &'a [u8], chunk: Chunk) -> Result<&'a [u8], Error> {
        let e = &self.chunks[chunk.index()];
        let start = e.offset as usize;
        let end = start
            .checked_add(e.length as usize)
            .ok_or(Error::Truncated)?;
        file.get(start..end).ok_or(Error::Truncated)
    }

    /// True for a file of several temporal segments ([`FLAG_SEGMENTS`]).
    pub fn is_segmented(&self) -> bool {
        self.flags & FLAG_SEGMENTS != 0
    }

    /// True for a file whose segments share one model's clusters and
    /// coefficients ([`FLAG_SHARED_MODEL`]): every segment has the
    /// header's cluster count, basis total, coefficient count and largest
    /// basis, and stores only its BASI and MEAN.
    pub fn is_shared(&self) -> bool {
        self.flags & FLAG_SHARED_MODEL != 0
    }

    /// The segment table's bytes (SEGT), empty for a file of one segment.
    fn segment_table<'a>(&self, file: &'a [u8]) -> Result<&'a [u8], Error> {
        if !self.is_segmented() {
            return Ok(&[]);
        }
        self.chunk(file, Chunk::Segt)
    }

    /// Reads the segment table of `file` (checked by [`Header::parse`]) up
    /// to segment `s`: segment `s` with its frames and where its chunks
    /// are, or `None` past the table. Reads only the table.
    pub(crate) fn walk_segments(
        &self,
        file: &[u8],
        mut stop: impl FnMut(&Segment) -> bool,
    ) -> Result<Segment, Error> {
        if !self.is_segmented() {
            let mut chunks = [ChunkEntry::default(); 4];
            for (e, c) in chunks.iter_mut().zip(Chunk::SEGMENT) {
                *e = self.chunks[c.index()];
            }
            let seg = Segment {
                index: 0,
                first_frame: 0,
                frame_count: self.frame_count,
                cluster_count: self.cluster_count,
                basis_total: self.basis_total,
                coefficient_count: self.coefficient_count,
                max_basis: self.max_basis,
                basis_words: self.basis_words,
                chunks,
                shared: false,
            };
            return if stop(&seg) {
                Ok(seg)
            } else {
                Err(Chunk::Segt.corrupt())
            };
        }
        let table = self.segment_table(file)?;
        let shared = self.is_shared();
        let segt = &self.chunks[Chunk::Segt.index()];
        let mut offset = u64::from(segt.offset) + u64::from(segt.length);
        let mut first = 0u32;
        for (i, entry) in table.chunks_exact(4 * SEGMENT_ENTRY_WORDS).enumerate() {
            let mut r = Reader::new(entry);
            let mut w = [0u32; SEGMENT_ENTRY_WORDS];
            for x in &mut w {
                *x = r.u32()?;
            }
            let mut chunks = [ChunkEntry::default(); 4];
            for (k, (e, c)) in chunks.iter_mut().zip(Chunk::SEGMENT).enumerate() {
                let (length, crc) = (w[6 + 2 * k], w[7 + 2 * k]);
                if shared && matches!(c, Chunk::Clus | Chunk::Coef) {
                    // The shared model's: stored once, among the globals.
                    if length != 0 || crc != 0 {
                        return Err(Chunk::Segt.corrupt());
                    }
                    *e = self.chunks[c.index()];
                    continue;
                }
                *e = ChunkEntry {
                    tag: c.tag(),
                    offset: u32::try_from(offset).map_err(|_| Chunk::Segt.corrupt())?,
                    length,
                    crc,
                };
                offset += u64::from(length);
            }
            let seg = Segment {
                index: i as u32,
                first_frame: first,
                frame_count: w[0],
                cluster_count: w[1],
                basis_total: w[2],
                coefficient_count: w[3],
                max_basis: w[4],
                basis_words: w[5],
                chunks,
                shared,
            };
            if stop(&seg) {
                return Ok(seg);
            }
            first = first.saturating_add(w[0]);
        }
        Err(Chunk::Segt.corrupt())
    }

    /// Segment `s` of `file` (`s < segment_count`), from the segment table
    /// alone; [`Error::Corrupt`] (SEGT) for a segment the table does not
    /// have.
    pub fn segment(&self, file: &[u8], s: u32) -> Result<Segment, Error> {
        self.walk_segments(file, |seg| seg.index == s)
    }

    /// The segment that holds frame `frame` (`frame < frame_count`).
    pub fn segment_of_frame(&self, file: &[u8], frame: u32) -> Result<Segment, Error> {
        if frame >= self.frame_count {
            return Err(Error::FrameOutOfRange {
                frame,
                frame_count: self.frame_count,
            });
        }
        self.walk_segments(file, |seg| seg.frames().contains(&frame))
    }

    /// Checks the segment table (SEGT) of a segmented file against the
    /// header: its CRC, its length (one entry per segment), every entry's
    /// counts within its own limits and the header's maxima, the frame
    /// counts summing to the file's. Returns the bytes of all segments.
    fn check_segment_table(&self, bytes: &[u8]) -> Result<u64, Error> {
        let e = &self.chunks[Chunk::Segt.index()];
        let table = self.chunk(bytes, Chunk::Segt)?;
        if crc32(table) != e.crc {
            return Err(Error::ChecksumMismatch { chunk: SEGT_TAG });
        }
        let corrupt = Chunk::Segt.corrupt();
        if table.len() as u64 != u64::from(self.segment_count) * 4 * SEGMENT_ENTRY_WORDS as u64 {
            return Err(corrupt);
        }
        let geometry = u64::from(self.geometry_vertex_count());
        let mut frames = 0u64;
        let mut total = 0u64;
        let mut bad = false;
        let last = self.walk_segments(bytes, |s| {
            let (k, n, f) = (
                u64::from(s.cluster_count),
                u64::from(s.max_basis),
                u64::from(s.frame_count),
            );
            let same_model = s.cluster_count == self.cluster_count
                && s.basis_total == self.basis_total
                && s.coefficient_count == self.coefficient_count
                && s.max_basis == self.max_basis;
            let ok = s.frame_count >= 1
                && s.frame_count <= self.segment_frames
                && (!s.shared || same_model)
                && s.cluster_count >= 1
                && s.cluster_count <= self.cluster_count
                && s.basis_total <= self.basis_total
                && s.coefficient_count <= self.coefficient_count
                && s.max_basis <= self.max_basis
                && s.basis_words <= self.basis_words
                // A shared model's basis sizes are bounded by the
                // header's `segment_frames`, not by a short segment's.
                && (s.shared || n <= 3 * f)
                && u64::from(s.basis_total) <= n * k
                && u64::from(s.coefficient_count) <= n * geometry
                && u64::from(s.basis_words) <= u64::from(s.basis_total) * (3 * f / 2 + 1);
            bad |= !ok;
            frames += f;
            total += s.byte_range().len() as u64;
            bad || s.index + 1 == self.segment_count
        })?;
        if bad || last.index + 1 != self.segment_count || frames != u64::from(self.frame_count) {
            return Err(corrupt);
        }
        Ok(total)
    }

    /// Checks the CRC-32s of the global chunks (CONN, VMAP, TRIS, GRUP, and
    /// SEGT in a file of several segments, with the shared model's CLUS and
    /// COEF) against the bytes of `file`: a prefix of
    /// [`Header::open_bytes`] bytes or more will do.
    pub fn check_global_chunks(&self, file: &[u8]) -> Result<(), Error> {
        for (e, chunk) in self.chunks.iter().zip(Chunk::ALL) {
            let in_segment = Chunk::SEGMENT.contains(&chunk) && !self.is_segmented();
            if !chunk.is_present(self.flags, self.named_groups) || in_segment {
                continue;
            }
            if crc32(self.chunk(file, chunk)?) != e.crc {
                return Err(Error::ChecksumMismatch { chunk: e.tag });
            }
        }
        Ok(())
    }

    /// Which segments and frames the first `prefix.len()` bytes of the file
    /// hold whole (progressive decoding): segments arrive in their order,
    /// so the answer is a count. `prefix` must hold the segment table
    /// ([`Header::open_bytes`]); with less, nothing has arrived.
    pub fn arrival(&self, prefix: &[u8]) -> Arrival {
        let held = (prefix.len() as u64).min(self.file_size);
        let mut a = Arrival {
            segments: 0,
            frames: 0,
            held,
            needed: self.file_size,
        };
        if prefix.len() < self.open_bytes() {
            a.needed = self.open_bytes() as u64;
            return a;
        }
        // The walk stops at the first segment not held (or runs to the end
        // of the table, then fails: every segment is held).
        let _ = self.walk_segments(prefix, |s| {
            let end = s.byte_range().end as u64;
            if end > held {
                a.needed = end;
                return true;
            }
            a.segments = s.index + 1;
            a.frames = s.first_frame.saturating_add(s.frame_count);
            false
        });
        a
    }

    /// Checks every stored chunk's CRC-32 against the bytes of `file`.
    pub fn check_chunks(&self, file: &[u8]) -> Result<(), Error> {
        for (e, chunk) in self.chunks.iter().zip(Chunk::ALL) {
            if !chunk.is_present(self.flags, self.named_groups) {
                continue;
            }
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

    fn sample() -> Header {
        Header {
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
        }
    }

    /// Writes `h` with chunk bodies of the given lengths (absent chunks
    /// empty) and parses it back.
    fn round_trip(mut h: Header, lengths: [usize; CHUNK_COUNT]) -> (Header, std::vec::Vec<u8>) {
        let bodies: [std::vec::Vec<u8>; CHUNK_COUNT] =
            lengths.map(|n| (0..n).map(|i| (i * 31 + n) as u8).collect());
        h.set_chunks(bodies.each_ref().map(|b| b.as_slice()))
            .unwrap();
        let mut file = std::vec![0u8; h.header_bytes()];
        assert_eq!(h.write_into(&mut file), Ok(h.header_bytes()));
        for b in &bodies {
            file.extend_from_slice(b);
        }
        let parsed = Header::parse(&file).unwrap();
        assert_eq!(parsed, h);
        assert_eq!(parsed.file_size, file.len() as u64);
        assert_eq!(parsed.check_chunks(&file), Ok(()));
        (parsed, file)
    }

    /// A header whose every field has its own non-trivial value, within the
    /// limits, written and parsed back: one field list, both directions.
    /// Without welding, groups or time it has no block and six chunks, the
    /// size of format 2's header.
    #[test]
    fn header_round_trips_through_its_bytes() {
        let (parsed, file) = round_trip(sample(), [7, 0, 0, 0, 19, 1, 300, 5, 0]);
        assert_eq!(parsed.header_bytes(), 72 + 6 * 12 + 4);
        assert_eq!(parsed.chunk_count(), 6);
        assert_eq!(
            parsed.chunks[Chunk::Mean.index()].offset,
            parsed.header_bytes() as u32 + 27
        );
        // Byte for byte where FORMAT.md puts the fields.
        let word = |at: usize| u32::from_le_bytes(file[at..at + 4].try_into().unwrap());
        assert_eq!(&file[..8], b"DYMS\x07\x01\x06\x00");
        assert_eq!(
            [word(8), word(36), word(48), word(52)],
            [70_001, 29, 83, 98_765]
        );
        assert_eq!(word(68), 3.0517578e-5f32.to_bits());
        assert_eq!([word(72), word(76)], [Chunk::Conn.tag(), 7]);
        assert_eq!(word(84), Chunk::Vmap.tag());
        // Too small a buffer is an error, not a panic.
        let n = parsed.header_bytes();
        assert_eq!(
            parsed.write_into(&mut [0u8; 200][..n - 1]),
            Err(Error::OutputTooSmall {
                needed: n,
                given: n - 1
            })
        );
        // A chunk body for a chunk the header leaves out is refused.
        let mut h = sample();
        let mut bodies: [&[u8]; CHUNK_COUNT] = [&[]; CHUNK_COUNT];
        bodies[Chunk::Grup.index()] = &[1];
        assert_eq!(h.set_chunks(bodies), Err(Error::InvalidHeader));
    }

    /// Every block: the mesh counts, the group table's length, the time
    /// base; eight chunks.
    #[test]
    fn blocks_round_trip() {
        let mut h = sample();
        h.connectivity.vertex_count = 60_017;
        h.alias_count = 13;
        h.side_triangle_count = 5;
        h.named_groups = 3;
        h.time = Some(TimeBase {
            rate_numerator: 30_000,
            rate_denominator: 1001,
            start: -0.125,
        });
        let (parsed, file) = round_trip(h, [7, 3, 2, 9, 19, 1, 300, 5, 0]);
        assert_eq!(
            parsed.flags,
            FLAG_KEEPS_ORDER | FLAG_MESH | FLAG_GROUPS | FLAG_TIME
        );
        assert_eq!(parsed.header_bytes(), 72 + 12 + 4 + 16 + 8 * 12 + 4);
        assert_eq!(parsed.connectivity.triangle_count, 139_003 - 5);
        assert_eq!(parsed.geometry_vertex_count(), 60_004);
        assert_eq!(parsed.extra_member_count(), 70_001 - 60_004);
        assert_eq!(parsed.frame_rate(), Some((30_000, 1001)));
        assert_eq!(parsed.start_time(), Some(-0.125));
        assert_eq!(parsed.group_count(), 3);
        let word = |at: usize| u32::from_le_bytes(file[at..at + 4].try_into().unwrap());
        assert_eq!([word(72), word(76), word(80), word(84)], [60_017, 13, 5, 3]);
        assert_eq!([word(88), word(92)], [30_000, 1001]);
        // Unknown flags and a zero rate are refused.
        // 0x20 alone is the shared model, which needs temporal segments.
        for (at, value) in [(5usize, 0x4fu8), (5, 0x2f), (88, 0)] {
            let mut bad = file.clone();
            bad[at] = value;
            if at == 88 {
                bad[89..92].fill(0);
            }
            let n = parsed.header_bytes();
            let crc = crc32(&bad[..n - 4]);
            bad[n - 4..n].copy_from_slice(&crc.to_le_bytes());
            assert_eq!(Header::parse(&bad), Err(Error::InvalidHeader));
        }
    }

    /// A file of `h` (with the segment flag) of CONN and VMAP, the chunks
    /// `more`, a segment table of `entries` (their CRCs filled in) and each
    /// segment's chunks of the lengths the entries give.
    fn segmented_file(
        mut h: Header,
        more: &[(Chunk, std::vec::Vec<u8>)],
        entries: &[[u32; SEGMENT_ENTRY_WORDS]],
    ) -> (Header, std::vec::Vec<u8>) {
        let mut bodies: std::vec::Vec<std::vec::Vec<u8>> =
            std::vec![std::vec![0u8; 0]; CHUNK_COUNT];
        bodies[Chunk::Conn.index()] = std::vec![1; 7];
        bodies[Chunk::Vmap.index()] = std::vec![2; 3];
        for (c, body) in more {
            bodies[c.index()] = body.clone();
        }
        let mut tail = std::vec::Vec::new();
        let mut table = std::vec::Vec::new();
        for e in entries {
            let mut e = *e;
            for k in 0..4 {
                let chunk: std::vec::Vec<u8> = (0..e[6 + 2 * k]).map(|i| i as u8 + 1).collect();
                e[7 + 2 * k] = crc32(&chunk);
                tail.extend_from_slice(&chunk);
            }
            table.extend(e.iter().flat_map(|w| w.to_le_bytes()));
        }
        bodies[Chunk::Segt.index()] = table;
        let refs: [&[u8]; CHUNK_COUNT] = core::array::from_fn(|i| bodies[i].as_slice());
        h.set_chunks(refs).unwrap();
        let mut file = std::vec![0u8; h.header_bytes()];
        h.write_into(&mut file).unwrap();
        for b in &bodies {
            file.extend_from_slice(b);
        }
        file.extend_from_slice(&tail);
        (h, file)
    }

    /// A file of two segments: the segment block, a chunk table of the
    /// globals and SEGT, each segment's counts and chunks where the table
    /// puts them, and a file size that counts the segments.
    #[test]
    fn segmented_header_round_trips() {
        let mut h = sample();
        h.flags |= FLAG_SEGMENTS;
        h.segment_count = 2;
        h.segment_frames = 251;
        let entries: [[u32; SEGMENT_ENTRY_WORDS]; 2] = [
            [251, 17, 411, 1_234_567, 57, 98_765, 3, 0, 4, 0, 5, 0, 6, 0],
            [50, 9, 200, 1_000_000, 40, 10_000, 1, 0, 1, 0, 2, 0, 2, 0],
        ];
        let segment_bytes: u32 = entries.iter().map(|e| e[6] + e[8] + e[10] + e[12]).sum();
        let (h, file) = segmented_file(h, &[], &entries);
        assert_eq!(h.header_bytes(), 72 + 8 + 3 * 12 + 4);
        assert_eq!(h.file_size, file.len() as u64);
        let parsed = Header::parse(&file).unwrap();
        assert_eq!(parsed, h);
        assert_eq!(
            parsed.file_size,
            parsed.header_bytes() as u64 + 10 + 112 + u64::from(segment_bytes)
        );
        let word = |at: usize| u32::from_le_bytes(file[at..at + 4].try_into().unwrap());
        assert_eq!(file[5], FLAG_KEEPS_ORDER | FLAG_SEGMENTS);
        assert_eq!([word(72), word(76)], [2, 251]);
        assert_eq!(word(80 + 24), SEGT_TAG);
        let s = parsed.segment(&file, 1).unwrap();
        assert_eq!(
            (s.first_frame, s.frame_count, s.cluster_count),
            (251, 50, 9)
        );
        assert_eq!(s.byte_range().end, file.len());
        assert_eq!(s.check_chunks(&file), Ok(()));
        assert_eq!(parsed.segment_of_frame(&file, 250).unwrap().index, 0);
        assert_eq!(parsed.segment_of_frame(&file, 251).unwrap().index, 1);
        assert_eq!(parsed.layout().unwrap().means.len(), 3 * 251 * 17);
        assert!(parsed.segment(&file, 2).is_err());
    }

    /// A file of two segments sharing one model (format 6): CLUS and COEF
    /// among the globals, each segment its BASI and MEAN only, both with the
    /// header's counts; a segment entry that stores a CLUS of its own, or
    /// other counts than the shared model's, is corrupt.
    #[test]
    fn shared_model_header_round_trips() {
        let mut h = sample();
        h.flags |= FLAG_SEGMENTS | FLAG_SHARED_MODEL;
        h.segment_count = 2;
        h.segment_frames = 251;
        let counts = [
            h.cluster_count,
            h.basis_total,
            h.coefficient_count,
            h.max_basis,
        ];
        let entry = |frames: u32, words: u32, basi: u32, mean: u32| {
            let mut e = [0u32; SEGMENT_ENTRY_WORDS];
            e[0] = frames;
            e[1..5].copy_from_slice(&counts);
            e[5] = words;
            e[8] = basi;
            e[10] = mean;
            e
        };
        let shared = [
            (Chunk::Clus, std::vec![3; 11]),
            (Chunk::Coef, std::vec![4; 13]),
        ];
        let build = |entries: &[[u32; SEGMENT_ENTRY_WORDS]]| segmented_file(h, &shared, entries);
        let (h, file) = build(&[entry(251, 90_000, 20, 5), entry(50, 9_000, 8, 2)]);
        assert_eq!(h.chunk_count(), 5);
        assert_eq!(h.file_size, file.len() as u64);
        let parsed = Header::parse(&file).unwrap();
        assert_eq!(parsed, h);
        assert!(parsed.is_shared());
        assert_eq!(
            file[5],
            FLAG_KEEPS_ORDER | FLAG_SEGMENTS | FLAG_SHARED_MODEL
        );
        // The shared model is opened with the globals.
        let segt = parsed.chunks[Chunk::Segt.index()];
        assert_eq!(parsed.open_bytes(), (segt.offset + segt.length) as usize);
        assert!(parsed.chunks[Chunk::Coef.index()].offset < segt.offset);
        assert_eq!(parsed.check_global_chunks(&file), Ok(()));
        let s = parsed.segment(&file, 1).unwrap();
        assert!(s.shared);
        assert_eq!(s.byte_range(), file.len() - 10..file.len());
        assert_eq!(s.chunk(&file, Chunk::Clus).unwrap(), &[3; 11]);
        assert_eq!(s.chunk(&file, Chunk::Coef).unwrap(), &[4; 13]);
        assert_eq!(s.chunk(&file, Chunk::Mean).unwrap(), &[1, 2]);
        assert_eq!(s.check_chunks(&file), Ok(()));
        assert_eq!(parsed.segment(&file, 0).unwrap().byte_range().len(), 25);
        // A segment storing a CLUS of its own, or a model of other counts.
        let mut own = entry(50, 9_000, 8, 2);
        own[6] = 3;
        let mut fewer = entry(50, 9_000, 8, 2);
        fewer[1] -= 1;
        for bad in [own, fewer] {
            let (_, file) = build(&[entry(251, 90_000, 20, 5), bad]);
            assert_eq!(Header::parse(&file), Err(Chunk::Segt.corrupt()));
        }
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
