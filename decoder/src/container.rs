//! The .dym container: a fixed header, a chunk table with a CRC-32 per
//! chunk, and the chunk bodies. [`Info::parse`] reads and checks the header
//! alone; nothing is decoded before its declared sizes are validated.

use crate::connectivity::ConnectivityCounts;
use crate::crc::crc32;
use crate::reader::Reader;
use crate::{Error, FORMAT_VERSION};

/// A chunk's four-character tag as a little-endian `u32`.
pub const fn tag(name: &[u8; 4]) -> u32 {
    u32::from_le_bytes(*name)
}

/// Connectivity (EdgeBreaker) chunk.
pub const TAG_CONN: u32 = tag(b"CONN");
/// Vertex permutation chunk (empty when the file is reordered).
pub const TAG_PERM: u32 = tag(b"PERM");
/// Cluster table chunk.
pub const TAG_CLUS: u32 = tag(b"CLUS");
/// PCA basis chunk.
pub const TAG_BASI: u32 = tag(b"BASI");
/// Mean trajectories chunk.
pub const TAG_MEAN: u32 = tag(b"MEAN");
/// PCA coefficients chunk.
pub const TAG_COEF: u32 = tag(b"COEF");

/// The chunks of a version-1 file, in the order they are stored.
pub const CHUNK_TAGS: [u32; CHUNK_COUNT] =
    [TAG_CONN, TAG_PERM, TAG_CLUS, TAG_BASI, TAG_MEAN, TAG_COEF];
/// Number of chunks in a version-1 file.
pub const CHUNK_COUNT: usize = 6;

/// The four magic bytes at the start of every file.
pub const MAGIC: [u8; 4] = *b"DYMS";
/// Bytes of the fixed header before the chunk table.
pub const FIXED_HEADER_BYTES: usize = 72;
/// Bytes of the whole header: fixed part, chunk table, header CRC.
pub const HEADER_BYTES: usize = FIXED_HEADER_BYTES + CHUNK_COUNT * 12 + 4;

/// Header flag: the file carries the permutation back to the input's vertex order.
pub const FLAG_KEEPS_ORDER: u8 = 1;

/// Documented limits on declared sizes (FORMAT.md, "Limits").
pub mod limits {
    /// Most vertices.
    pub const MAX_VERTICES: u32 = 1 << 24;
    /// Most triangles.
    pub const MAX_TRIANGLES: u32 = 1 << 25;
    /// Most frames.
    pub const MAX_FRAMES: u32 = 1 << 16;
    /// Most clusters.
    pub const MAX_CLUSTERS: u32 = 4096;
    /// Most basis vectors in one cluster.
    pub const MAX_BASIS: u32 = 1024;
    /// Most working-memory words (1 GiB).
    pub const MAX_WORK_WORDS: u64 = 1 << 28;
}

/// Where one chunk lies in the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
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

/// Everything the header tells, read without decoding anything.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Info {
    /// Format version of the file.
    pub version: u8,
    /// Header flags ([`FLAG_KEEPS_ORDER`]).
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
    /// The connectivity chunk's counts.
    pub connectivity: ConnectivityCounts,
    /// Quantisation grid: position = origin + step * grid value, per axis.
    pub grid_origin: [f32; 3],
    /// Quantisation grid step.
    pub grid_step: f32,
    /// The chunk table.
    pub chunks: [ChunkEntry; CHUNK_COUNT],
    /// Total file size the header declares.
    pub file_size: u64,
}

impl Info {
    /// Reads and validates the header of a .dym file: magic, version, header
    /// CRC, declared counts against [`limits`] and against each other, chunk
    /// table against the length of `bytes`. Chunk CRCs are checked by
    /// [`Info::check_chunks`].
    pub fn parse(bytes: &[u8]) -> Result<Info, Error> {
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
        let version = bytes[4];
        // Version 1 (before 16-bit bases and coefficients) is not read.
        if version != FORMAT_VERSION {
            return Err(Error::UnsupportedVersion { version });
        }
        if bytes.len() < HEADER_BYTES {
            return Err(Error::Truncated);
        }
        let stored_crc = {
            let mut r = Reader::new(&bytes[HEADER_BYTES - 4..HEADER_BYTES]);
            r.u32()?
        };
        if crc32(&bytes[..HEADER_BYTES - 4]) != stored_crc {
            return Err(Error::ChecksumMismatch {
                chunk: tag(b"HEAD"),
            });
        }
        let mut r = Reader::new(&bytes[5..HEADER_BYTES - 4]);
        let flags = r.u8()?;
        let chunk_count = r.u16()?;
        let vertex_count = r.u32()?;
        let triangle_count = r.u32()?;
        let frame_count = r.u32()?;
        let cluster_count = r.u32()?;
        let basis_total = r.u32()?;
        let coefficient_count = r.u32()?;
        let max_basis = r.u32()?;
        let connectivity = ConnectivityCounts {
            vertex_count,
            triangle_count,
            virtual_vertex_count: r.u32()?,
            virtual_triangle_count: r.u32()?,
            border_elements: r.u32()?,
            stack_depth: r.u32()?,
        };
        let basis_words = r.u32()?;
        let grid_origin = [
            f32::from_bits(r.u32()?),
            f32::from_bits(r.u32()?),
            f32::from_bits(r.u32()?),
        ];
        let grid_step = f32::from_bits(r.u32()?);
        if flags & !FLAG_KEEPS_ORDER != 0 || usize::from(chunk_count) != CHUNK_COUNT {
            return Err(Error::InvalidHeader);
        }
        let mut chunks = [ChunkEntry::default(); CHUNK_COUNT];
        let mut offset = HEADER_BYTES as u64;
        for (i, entry) in chunks.iter_mut().enumerate() {
            let t = r.u32()?;
            let length = r.u32()?;
            let crc = r.u32()?;
            if t != CHUNK_TAGS[i] {
                return Err(Error::MissingChunk {
                    chunk: CHUNK_TAGS[i],
                });
            }
            *entry = ChunkEntry {
                tag: t,
                offset: offset as u32,
                length,
                crc,
            };
            offset += u64::from(length);
            if offset > u64::from(u32::MAX) {
                return Err(Error::InvalidHeader);
            }
        }
        let info = Info {
            version,
            flags,
            vertex_count,
            triangle_count,
            frame_count,
            cluster_count,
            basis_total,
            coefficient_count,
            max_basis,
            basis_words,
            connectivity,
            grid_origin,
            grid_step,
            chunks,
            file_size: offset,
        };
        info.validate()?;
        if (bytes.len() as u64) < info.file_size {
            return Err(Error::Truncated);
        }
        if (bytes.len() as u64) > info.file_size {
            return Err(Error::TrailingBytes);
        }
        Ok(info)
    }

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

    /// The bytes of chunk `index` (in [`CHUNK_TAGS`] order) of `file`.
    pub fn chunk<'a>(&self, file: &'a [u8], index: usize) -> Result<&'a [u8], Error> {
        let e = self.chunks.get(index).ok_or(Error::InvalidHeader)?;
        let start = e.offset as usize;
        let end = start
            .checked_add(e.length as usize)
            .ok_or(Error::Truncated)?;
        file.get(start..end).ok_or(Error::Truncated)
    }

    /// Checks every chunk's CRC-32.
    pub fn check_chunks(&self, file: &[u8]) -> Result<(), Error> {
        for (i, e) in self.chunks.iter().enumerate() {
            if crc32(self.chunk(file, i)?) != e.crc {
                return Err(Error::ChecksumMismatch { chunk: e.tag });
            }
        }
        Ok(())
    }

    /// Where each array lives in the working memory, or `None` if the sizes
    /// overflow. The coefficients share their region with the setup's
    /// temporaries (permutation, Fenwick tree, one basis column), which are
    /// dead before the first coefficient is written.
    pub(crate) fn layout(&self) -> Option<Layout> {
        let v = self.vertex_count as usize;
        let k = self.cluster_count as usize;
        let frames = self.frame_count as usize;
        let rows = frames.checked_mul(3)?;
        let mut at = 0usize;
        let mut take = |n: usize| -> Option<core::ops::Range<usize>> {
            let start = at;
            at = at.checked_add(n)?;
            Some(start..at)
        };
        let clusters = take(k.checked_mul(CLUSTER_WORDS)?)?;
        let components = take((self.basis_total as usize).checked_mul(COMPONENT_WORDS)?)?;
        let slots = v.checked_add(k.checked_mul(LANES - 1)?)?;
        let output = take(slots)?;
        let slot = take(v)?;
        let means = take(rows.checked_mul(k)?)?;
        let basis = take(self.basis_words as usize)?;
        let border = take(crate::connectivity::scratch_words(&self.connectivity)?)?;
        // Coefficient words: sum over clusters of ceil(n / 2) * (m rounded up
        // to LANES) <= (coefficients + (LANES - 1) * basis_total + V
        // + (LANES - 1) * K) / 2.
        let coef_bound = (self.coefficient_count as usize)
            .checked_add((LANES - 1).checked_mul(self.basis_total as usize)?)?
            .checked_add(slots)?
            / 2
            + 1;
        // Setup temporaries: permutation (V) then the Fenwick tree (V + 1)
        // or one basis column (3F) with its history (F).
        let temporaries = v.checked_add((v + 1).max(rows.checked_add(frames)?))?;
        let coef = take(coef_bound.max(temporaries))?;
        Some(Layout {
            clusters,
            components,
            output,
            slot,
            means,
            basis,
            border,
            coef,
            total: at,
        })
    }
}

/// Words per cluster record in the working memory (see `decoder::Record`).
pub(crate) const CLUSTER_WORDS: usize = 11;

/// Words per basis component in the working memory: its bit offset within
/// its cluster's packed rows, and `width << 16 | step`.
pub(crate) const COMPONENT_WORDS: usize = 2;

/// Each cluster's vertices are padded to a multiple of this many slots, the
/// width of the reconstruction kernel.
pub(crate) const LANES: usize = 8;

/// The working-memory layout (ranges of `i32` words).
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    /// Cluster records.
    pub clusters: core::ops::Range<usize>,
    /// Per basis component: column offset, width and step.
    pub components: core::ops::Range<usize>,
    /// Per slot: the output index of the vertex in it.
    pub output: core::ops::Range<usize>,
    /// Per vertex id (traversal order): its slot.
    pub slot: core::ops::Range<usize>,
    /// Mean trajectories, `3F` words per cluster.
    pub means: core::ops::Range<usize>,
    /// Bit-packed basis rows, cluster by cluster.
    pub basis: core::ops::Range<usize>,
    /// The connectivity decoder's border and stack.
    pub border: core::ops::Range<usize>,
    /// Coefficients as 16-bit pairs, cluster by cluster (and, during setup,
    /// the temporaries).
    pub coef: core::ops::Range<usize>,
    /// Words in all.
    pub total: usize,
}
