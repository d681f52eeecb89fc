//! `dymesh-ffi`: the C ABI of the dymesh decoder.
//!
//! The header `include/dymesh.h` is generated from this file by cbindgen
//! (`ffi/generate-header.sh`); every doc comment here reaches it.
//!
//! Memory: the library never allocates. The caller owns three blocks: the
//! file's bytes, the working memory (`dymesh_info::work_words` `int32_t`
//! words) and the decoder handle's own storage (`dymesh_decoder_size()`
//! bytes, aligned to `dymesh_decoder_align()`, at most
//! `DYMESH_DECODER_MAX_SIZE` bytes and `DYMESH_DECODER_MAX_ALIGN` alignment so
//! it can be a static or stack buffer). All three must stay valid and
//! unmodified while the handle is used.
//!
//! Every function returns a `dymesh_result` (`DYMESH_OK` = 0) except the
//! version, size and message functions, which cannot fail. No panic crosses
//! the boundary: one would be reported as `DYMESH_PANIC`.
#![warn(missing_docs)]

use core::mem::{align_of, size_of};
use core::panic::AssertUnwindSafe;
use core::{ptr, slice};
use dymesh_decoder::codec::format::CHUNK_COUNT;
use dymesh_decoder::{Arrival, Decoder, Error, Group, Info, FORMAT_VERSION};
// `std::os::raw::c_char` rather than `core::ffi::c_char` (Rust 1.64): the
// crate builds with its declared rust-version, 1.63.
use std::os::raw::c_char;

/// The library's major version (`dymesh_version() >> 16`).
pub const DYMESH_VERSION_MAJOR: u32 = 0;

/// The library's minor version (`(dymesh_version() >> 8) & 0xff`).
pub const DYMESH_VERSION_MINOR: u32 = 3;

/// The library's patch version (`dymesh_version() & 0xff`).
pub const DYMESH_VERSION_PATCH: u32 = 0;

/// The .dym format version this library decodes (`dymesh_format_version()`).
pub const DYMESH_FORMAT_VERSION: u32 = 7;

/// Number of chunks a file may have (the length of `dymesh_info::chunk_tags`
/// and `dymesh_info::chunk_sizes`; a chunk the file does not store has size 0).
pub const DYMESH_CHUNK_COUNT: usize = 9;

/// Largest value `dymesh_decoder_size()` returns on any target: a buffer of
/// this many bytes always holds a decoder handle.
pub const DYMESH_DECODER_MAX_SIZE: usize = 1024;

/// Largest value `dymesh_decoder_align()` returns on any target.
pub const DYMESH_DECODER_MAX_ALIGN: usize = 8;

/// The result of every fallible function: `DYMESH_OK` (0) or why it failed.
///
/// Codes 1 to 14 are the decoder's errors (bad data), one per variant of the
/// Rust decoder's `Error`; codes from 100 are the caller's mistakes.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
// The variants carry the prefix so that the header's constants read
// `DYMESH_OK`, `DYMESH_BAD_MAGIC`, ...
#[allow(clippy::enum_variant_names)]
pub enum DymeshResult {
    /// Success.
    DymeshOk = 0,
    /// The first bytes are not the dymesh magic ("DYMS").
    DymeshBadMagic = 1,
    /// The file's format version is not the one this library decodes
    /// (`DYMESH_FORMAT_VERSION`): an older or a newer one.
    DymeshUnsupportedVersion = 2,
    /// The data ends before a structure it declares.
    DymeshTruncated = 3,
    /// Bytes remain after the last chunk or after a chunk's coded stream.
    DymeshTrailingBytes = 4,
    /// A chunk's CRC-32 (or the header's) does not match its bytes.
    DymeshChecksumMismatch = 5,
    /// A header field or declared count is outside the documented limits or
    /// inconsistent with another.
    DymeshInvalidHeader = 6,
    /// A required chunk is missing or a chunk appears twice.
    DymeshMissingChunk = 7,
    /// The coded data inside a chunk is inconsistent.
    DymeshCorrupt = 8,
    /// The working memory is smaller than `dymesh_info::work_words` words.
    DymeshWorkTooSmall = 9,
    /// An output array is smaller than needed (3 values per triangle or per
    /// vertex).
    DymeshOutputTooSmall = 10,
    /// The frame index is not below the frame count.
    DymeshFrameOutOfRange = 11,
    /// The frame is in a temporal segment other than the one the decoder
    /// holds (format 5): `dymesh_decoder_seek` loads it.
    DymeshSegmentNotLoaded = 12,
    /// Progressive decoding: the frame's segment has not arrived whole in
    /// the bytes fed so far (`dymesh_decoder_feed` hands in more;
    /// `dymesh_arrival::needed` tells how many bytes it needs).
    DymeshSegmentNotArrived = 13,
    /// Progressive decoding: the bytes fed are not a longer prefix of the
    /// file opened (shorter than before, or another header or segment
    /// table).
    DymeshStreamChanged = 14,
    /// A required pointer argument is NULL.
    DymeshNullPointer = 100,
    /// A caller buffer other than an output array is too small: the decoder
    /// handle's storage (`dymesh_decoder_size()` bytes needed).
    DymeshBufferTooSmall = 101,
    /// The decoder handle was not initialised by `dymesh_decoder_init` (or
    /// was released by `dymesh_decoder_deinit`, or its init failed).
    DymeshNotInitialised = 102,
    /// A pointer is not aligned for its type (handle storage to
    /// `dymesh_decoder_align()`, `int32_t`/`uint32_t`/`float` arrays to 4).
    DymeshMisaligned = 103,
    /// An index argument other than a frame (a cluster, a group) is out of
    /// range.
    DymeshOutOfRange = 104,
    /// The decoder reported an error this version of the C ABI does not
    /// know (a newer decoder crate); never returned by a consistent build.
    DymeshUnknownError = 198,
    /// Internal error: a panic was caught at the boundary (a bug: please
    /// report it with the file).
    DymeshPanic = 199,
}

/// Every result code, in order.
const ALL_RESULTS: [DymeshResult; 22] = [
    DymeshResult::DymeshOk,
    DymeshResult::DymeshBadMagic,
    DymeshResult::DymeshUnsupportedVersion,
    DymeshResult::DymeshTruncated,
    DymeshResult::DymeshTrailingBytes,
    DymeshResult::DymeshChecksumMismatch,
    DymeshResult::DymeshInvalidHeader,
    DymeshResult::DymeshMissingChunk,
    DymeshResult::DymeshCorrupt,
    DymeshResult::DymeshWorkTooSmall,
    DymeshResult::DymeshOutputTooSmall,
    DymeshResult::DymeshFrameOutOfRange,
    DymeshResult::DymeshSegmentNotLoaded,
    DymeshResult::DymeshSegmentNotArrived,
    DymeshResult::DymeshStreamChanged,
    DymeshResult::DymeshNullPointer,
    DymeshResult::DymeshBufferTooSmall,
    DymeshResult::DymeshNotInitialised,
    DymeshResult::DymeshMisaligned,
    DymeshResult::DymeshOutOfRange,
    DymeshResult::DymeshUnknownError,
    DymeshResult::DymeshPanic,
];

impl DymeshResult {
    /// Every code, in order.
    pub fn all() -> &'static [DymeshResult] {
        &ALL_RESULTS
    }

    /// The fixed, human-readable message of a code.
    pub fn message(self) -> &'static str {
        match self {
            DymeshResult::DymeshOk => "success",
            DymeshResult::DymeshBadMagic => "not a dymesh file (bad magic)",
            DymeshResult::DymeshUnsupportedVersion => "unsupported dymesh format version",
            DymeshResult::DymeshTruncated => "the data is truncated",
            DymeshResult::DymeshTrailingBytes => "unexpected bytes after the end of the data",
            DymeshResult::DymeshChecksumMismatch => "checksum mismatch in a chunk or the header",
            DymeshResult::DymeshInvalidHeader => "invalid or out-of-limits header",
            DymeshResult::DymeshMissingChunk => "a chunk is missing or duplicated",
            DymeshResult::DymeshCorrupt => "corrupt data in a chunk",
            DymeshResult::DymeshWorkTooSmall => "working memory too small",
            DymeshResult::DymeshOutputTooSmall => "output buffer too small",
            DymeshResult::DymeshFrameOutOfRange => "frame index out of range",
            DymeshResult::DymeshSegmentNotLoaded => {
                "frame not in the segment loaded (dymesh_decoder_seek loads it)"
            }
            DymeshResult::DymeshSegmentNotArrived => {
                "the frame's segment has not arrived (dymesh_decoder_feed hands in more bytes)"
            }
            DymeshResult::DymeshStreamChanged => {
                "the bytes fed are not a continuation of the stream opened"
            }
            DymeshResult::DymeshNullPointer => "a required pointer argument is NULL",
            DymeshResult::DymeshBufferTooSmall => "decoder handle storage too small",
            DymeshResult::DymeshNotInitialised => "decoder handle not initialised",
            DymeshResult::DymeshMisaligned => "pointer not aligned for its type",
            DymeshResult::DymeshOutOfRange => "index out of range",
            DymeshResult::DymeshUnknownError => "unknown decoder error",
            DymeshResult::DymeshPanic => "internal error (panic caught at the C boundary)",
        }
    }

    /// The code of a numeric value, if it is one.
    pub fn from_u32(code: u32) -> Option<DymeshResult> {
        ALL_RESULTS.iter().copied().find(|r| *r as u32 == code)
    }
}

impl From<Error> for DymeshResult {
    fn from(e: Error) -> DymeshResult {
        match e {
            Error::BadMagic => DymeshResult::DymeshBadMagic,
            Error::UnsupportedVersion { .. } => DymeshResult::DymeshUnsupportedVersion,
            Error::Truncated => DymeshResult::DymeshTruncated,
            Error::TrailingBytes => DymeshResult::DymeshTrailingBytes,
            Error::ChecksumMismatch { .. } => DymeshResult::DymeshChecksumMismatch,
            Error::InvalidHeader => DymeshResult::DymeshInvalidHeader,
            Error::MissingChunk { .. } => DymeshResult::DymeshMissingChunk,
            Error::Corrupt { .. } => DymeshResult::DymeshCorrupt,
            Error::WorkTooSmall { .. } => DymeshResult::DymeshWorkTooSmall,
            Error::OutputTooSmall { .. } => DymeshResult::DymeshOutputTooSmall,
            Error::FrameOutOfRange { .. } => DymeshResult::DymeshFrameOutOfRange,
            Error::SegmentNotLoaded { .. } => DymeshResult::DymeshSegmentNotLoaded,
            Error::SegmentNotArrived { .. } => DymeshResult::DymeshSegmentNotArrived,
            Error::StreamChanged => DymeshResult::DymeshStreamChanged,
            _ => DymeshResult::DymeshUnknownError,
        }
    }
}

/// What a file's header tells, read without decoding anything
/// (`dymesh_info_read`, `dymesh_decoder_info`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DymeshInfo {
    /// Format version of the file.
    pub version: u32,
    /// Header flags (bit 0: keeps the input's vertex order; bits 1 to 3:
    /// the file has the mesh, group and time blocks).
    pub flags: u32,
    /// Vertices per frame: the input's vertex count (output vertices).
    pub vertex_count: u32,
    /// Triangles (all of them, coded and side triangles).
    pub triangle_count: u32,
    /// Frames.
    pub frame_count: u32,
    /// Clusters (each with its own PCA basis).
    pub cluster_count: u32,
    /// Sum of the clusters' basis sizes.
    pub basis_total: u32,
    /// Sum over geometry vertices of their cluster's basis size.
    pub coefficient_count: u32,
    /// Largest basis size of a cluster: the most components a level of
    /// detail can use.
    pub max_basis: u32,
    /// 1 if decoded vertices come back in the input's order, 0 if the file
    /// was reordered (vertices in traversal order).
    pub keeps_order: u32,
    /// Virtual vertices of the connectivity (one per boundary loop).
    pub virtual_vertex_count: u32,
    /// Virtual triangles of the connectivity (one per boundary edge).
    pub virtual_triangle_count: u32,
    /// Vertices the connectivity codes: the output vertices welded where
    /// their trajectories are identical, cut into one per fan of triangles.
    pub coded_vertex_count: u32,
    /// Vertices whose positions are coded: coded vertices less the aliases.
    pub geometry_vertex_count: u32,
    /// Coded vertices sharing an earlier one's geometry (the further fans of
    /// a non-manifold vertex).
    pub alias_count: u32,
    /// Triangles coded beside the connectivity (two equal corners once
    /// welded).
    pub side_triangle_count: u32,
    /// Groups (1 for a file without a group table:
    /// `dymesh_decoder_group`).
    pub group_count: u32,
    /// 1 if the file has a time base (frame rate and start time), else 0.
    pub has_time: u32,
    /// Frame rate as the exact fraction `frame_rate_numerator /
    /// frame_rate_denominator` frames per second; 0 / 0 if unknown.
    pub frame_rate_numerator: u32,
    /// See `frame_rate_numerator`.
    pub frame_rate_denominator: u32,
    /// Quantisation grid origin: position = grid_origin + grid_step * grid
    /// value, per axis.
    pub grid_origin: [f32; 3],
    /// Quantisation grid step.
    pub grid_step: f32,
    /// Time of frame 0 in seconds (0 if the file has no time base); frame
    /// `f` is at `start_time + f * frame_rate_denominator /
    /// frame_rate_numerator`.
    pub start_time: f64,
    /// `int32_t` words of working memory `dymesh_decoder_init` needs
    /// (FORMAT.md section 8), the adaptive models of the entropy decoder
    /// included (up to 73 kB from format 4), so that decoding keeps a small
    /// stack.
    pub work_words: u64,
    /// The same in bytes (`4 * work_words`).
    pub work_bytes: u64,
    /// Size of the whole file in bytes.
    pub file_size: u64,
    /// Each chunk's four-character tag as a little-endian `uint32_t`, in
    /// file order ("CONN", "VMAP", "TRIS", "GRUP", "CLUS", "BASI", "MEAN",
    /// "COEF", "SEGT"; a file of several segments stores SEGT and its
    /// segments' CLUS, BASI, MEAN and COEF after it, length 0 here).
    pub chunk_tags: [u32; DYMESH_CHUNK_COUNT],
    /// Each chunk's length in bytes, in the same order (0 for a chunk the
    /// file does not store).
    pub chunk_sizes: [u32; DYMESH_CHUNK_COUNT],
    /// Temporal segments (format 5): 1 for a file of one segment. In a
    /// file of several, `cluster_count`, `basis_total`,
    /// `coefficient_count` and `max_basis` are maxima over the segments,
    /// and a frame decodes once its segment is loaded
    /// (`dymesh_decoder_seek`).
    pub segment_count: u32,
    /// Most frames of a segment (the frame count for one segment).
    pub segment_frames: u32,
}

impl From<&Info> for DymeshInfo {
    fn from(i: &Info) -> DymeshInfo {
        let mut chunk_tags = [0u32; DYMESH_CHUNK_COUNT];
        let mut chunk_sizes = [0u32; DYMESH_CHUNK_COUNT];
        for (k, c) in i.chunks.iter().enumerate() {
            chunk_tags[k] = c.tag;
            chunk_sizes[k] = c.length;
        }
        let work_words = i.work_words() as u64;
        let rate = i.frame_rate().unwrap_or((0, 0));
        DymeshInfo {
            version: u32::from(i.version),
            flags: u32::from(i.flags),
            vertex_count: i.vertex_count,
            triangle_count: i.triangle_count,
            frame_count: i.frame_count,
            cluster_count: i.cluster_count,
            basis_total: i.basis_total,
            coefficient_count: i.coefficient_count,
            max_basis: i.max_basis,
            keeps_order: u32::from(i.keeps_order()),
            virtual_vertex_count: i.connectivity.virtual_vertex_count,
            virtual_triangle_count: i.connectivity.virtual_triangle_count,
            coded_vertex_count: i.connectivity.vertex_count,
            geometry_vertex_count: i.geometry_vertex_count(),
            alias_count: i.alias_count,
            side_triangle_count: i.side_triangle_count,
            group_count: i.group_count(),
            has_time: u32::from(i.time.is_some()),
            frame_rate_numerator: rate.0,
            frame_rate_denominator: rate.1,
            grid_origin: i.grid_origin,
            grid_step: i.grid_step,
            start_time: i.start_time().unwrap_or(0.0),
            work_words,
            work_bytes: work_words.saturating_mul(4),
            file_size: i.file_size,
            chunk_tags,
            chunk_sizes,
            segment_count: i.segment_count,
            segment_frames: i.segment_frames,
        }
    }
}

/// One group of a file (`dymesh_decoder_group`): a named part (a glTF
/// primitive, an OBJ object) with its ranges of output vertices and of
/// triangles (`dymesh_decoder_triangles` writes group `g`'s triangles at
/// triangles `first_triangle .. first_triangle + triangle_count`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DymeshGroup {
    /// The name's UTF-8 bytes, inside the file's bytes (not NUL-terminated:
    /// `name_len` bytes; valid while the file is). Never NULL.
    pub name: *const c_char,
    /// Bytes of the name (0 for an unnamed group).
    pub name_len: usize,
    /// First output vertex of the group.
    pub first_vertex: u32,
    /// Its output vertices (0 in a reordered file).
    pub vertex_count: u32,
    /// First triangle of the group.
    pub first_triangle: u32,
    /// Its triangles.
    pub triangle_count: u32,
}

impl From<&Group<'_>> for DymeshGroup {
    fn from(g: &Group<'_>) -> DymeshGroup {
        let (v, t) = (g.vertices(), g.triangles());
        DymeshGroup {
            name: g.name().as_ptr() as *const c_char,
            name_len: g.name().len(),
            first_vertex: v.start,
            vertex_count: v.end - v.start,
            first_triangle: t.start,
            triangle_count: t.end - t.start,
        }
    }
}

/// What the bytes fed so far hold (progressive decoding:
/// `dymesh_decoder_feed`, `dymesh_decoder_arrival`). Segments arrive in
/// their order: frames `0 .. frames` decode.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DymeshArrival {
    /// Segments held whole: segments `0 .. segments`.
    pub segments: u32,
    /// Frames that decode: frames `0 .. frames`.
    pub frames: u32,
    /// Bytes held (the length of the prefix fed).
    pub held: u64,
    /// Bytes the next segment needs to be held whole (the end of its last
    /// chunk), or the file size once every segment is held.
    pub needed: u64,
    /// 1 once the whole file is held, else 0.
    pub complete: u32,
}

impl From<Arrival> for DymeshArrival {
    fn from(a: Arrival) -> DymeshArrival {
        DymeshArrival {
            segments: a.segments,
            frames: a.frames,
            held: a.held,
            needed: a.needed,
            complete: u32::from(a.is_complete()),
        }
    }
}

/// A decoder set up over a file and working memory, living in caller
/// storage. Opaque: made by `dymesh_decoder_init`, used through a pointer.
pub struct DymeshDecoder {
    magic: u64,
    decoder: Decoder<'static>,
}

/// Marks an initialised handle ("dymesh" and a version byte).
const HANDLE_MAGIC: u64 = 0x0164_6873_656d_7964;

const _: () = assert!(CHUNK_COUNT == DYMESH_CHUNK_COUNT);
const _: () = assert!(FORMAT_VERSION as u32 == DYMESH_FORMAT_VERSION);
// The version macros are literals (cbindgen writes them to the header);
// these make a version bump that forgets them a compile error.
const _: () = assert!(parse_u32(env!("CARGO_PKG_VERSION_MAJOR")) == DYMESH_VERSION_MAJOR);
const _: () = assert!(parse_u32(env!("CARGO_PKG_VERSION_MINOR")) == DYMESH_VERSION_MINOR);
const _: () = assert!(parse_u32(env!("CARGO_PKG_VERSION_PATCH")) == DYMESH_VERSION_PATCH);

/// A decimal number (a version component) at compile time.
// Used by the assertions above only, which rustc 1.63 does not count as a use.
#[allow(dead_code)]
const fn parse_u32(s: &str) -> u32 {
    let b = s.as_bytes();
    let mut n = 0u32;
    let mut i = 0;
    while i < b.len() {
        n = n * 10 + (b[i] - b'0') as u32;
        i += 1;
    }
    n
}
const _: () = assert!(size_of::<DymeshDecoder>() <= DYMESH_DECODER_MAX_SIZE);
const _: () = assert!(align_of::<DymeshDecoder>() <= DYMESH_DECODER_MAX_ALIGN);

/// Runs `f`, turning a panic into `DymeshResult::DymeshPanic`.
fn guard(f: impl FnOnce() -> Result<(), DymeshResult>) -> DymeshResult {
    match std::panic::catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => DymeshResult::DymeshOk,
        Ok(Err(e)) => e,
        Err(_) => DymeshResult::DymeshPanic,
    }
}

/// Fails with `NullPointer` if `p` is null and `Misaligned` if it is not
/// aligned for `T`.
fn check_ptr<T>(p: *const T) -> Result<(), DymeshResult> {
    if p.is_null() {
        Err(DymeshResult::DymeshNullPointer)
    } else if (p as usize) & (align_of::<T>() - 1) != 0 {
        Err(DymeshResult::DymeshMisaligned)
    } else {
        Ok(())
    }
}

/// The file's bytes as a slice.
///
/// # Safety
/// `file` must point to `len` readable bytes that outlive the slice's use.
unsafe fn file_slice<'a>(file: *const u8, len: usize) -> Result<&'a [u8], DymeshResult> {
    check_ptr(file)?;
    if len > isize::MAX as usize {
        return Err(DymeshResult::DymeshTruncated);
    }
    Ok(slice::from_raw_parts(file, len))
}

/// The handle behind `decoder`, if it is initialised.
///
/// # Safety
/// `decoder` must be null or point to `dymesh_decoder_size()` readable bytes.
unsafe fn handle<'a>(decoder: *const DymeshDecoder) -> Result<&'a DymeshDecoder, DymeshResult> {
    check_ptr(decoder)?;
    // Read the magic alone first, as a plain integer (any bit pattern is
    // valid), before the handle is looked at as a whole.
    if ptr::addr_of!((*decoder).magic).read() != HANDLE_MAGIC {
        return Err(DymeshResult::DymeshNotInitialised);
    }
    Ok(&*decoder)
}

/// The library's version as `major << 16 | minor << 8 | patch`: the
/// `DYMESH_VERSION_*` values of the library linked, which may differ from
/// those of the header compiled against.
#[no_mangle]
pub extern "C" fn dymesh_version() -> u32 {
    (DYMESH_VERSION_MAJOR << 16) | (DYMESH_VERSION_MINOR << 8) | DYMESH_VERSION_PATCH
}

/// The library's version as a static NUL-terminated string ("0.3.0").
#[no_mangle]
pub extern "C" fn dymesh_version_string() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr() as *const c_char
}

/// The .dym format version this library decodes (`DYMESH_FORMAT_VERSION`
/// of the library linked); files of any other version, older or newer, are
/// refused with `DYMESH_UNSUPPORTED_VERSION`.
#[no_mangle]
pub extern "C" fn dymesh_format_version() -> u32 {
    u32::from(FORMAT_VERSION)
}

/// Copies the message of result code `code` into `buf` as a NUL-terminated
/// string and returns the buffer size the whole message needs, NUL included.
///
/// If `buf` is NULL or `buf_len` is smaller than the returned value, the
/// message is cut to fit (still NUL-terminated when `buf_len` > 0): a return
/// value greater than `buf_len` means the buffer was too short. An unknown
/// code gives "unknown dymesh result code". Never fails.
///
/// # Safety
/// `buf` must be NULL or point to `buf_len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn dymesh_error_message(
    code: u32,
    buf: *mut c_char,
    buf_len: usize,
) -> usize {
    let message = match DymeshResult::from_u32(code) {
        Some(r) => r.message(),
        None => "unknown dymesh result code",
    };
    let needed = message.len() + 1;
    if !buf.is_null() && buf_len > 0 {
        let n = message.len().min(buf_len - 1);
        ptr::copy_nonoverlapping(message.as_ptr(), buf as *mut u8, n);
        *buf.add(n) = 0;
    }
    needed
}

/// Reads and validates the header of a .dym file (`file`, `file_len` bytes)
/// into `*out_info`. Chunk checksums are checked later, by
/// `dymesh_decoder_init`.
///
/// Errors: `DYMESH_NULL_POINTER` if `file` or `out_info` is NULL, `DYMESH_MISALIGNED` if
/// `out_info` is misaligned, or the decoder's error for bad data.
///
/// # Safety
/// `file` must point to `file_len` readable bytes and `out_info` to a
/// writable `dymesh_info`.
#[no_mangle]
pub unsafe extern "C" fn dymesh_info_read(
    file: *const u8,
    file_len: usize,
    out_info: *mut DymeshInfo,
) -> DymeshResult {
    read_info(file, file_len, out_info, Info::parse)
}

/// `dymesh_info_read` and `dymesh_info_read_prefix`: the header `parse`
/// reads from the bytes, written into `*out_info`.
///
/// # Safety
/// As `dymesh_info_read`.
unsafe fn read_info(
    bytes: *const u8,
    len: usize,
    out_info: *mut DymeshInfo,
    parse: fn(&[u8]) -> Result<Info, Error>,
) -> DymeshResult {
    guard(|| {
        check_ptr(out_info)?;
        let info = parse(file_slice(bytes, len)?)?;
        ptr::write(out_info, DymeshInfo::from(&info));
        Ok(())
    })
}

/// Writes into `*out_words` the number of `int32_t` words of working memory
/// `dymesh_decoder_init` needs for the file (`dymesh_info::work_words`).
///
/// Errors: as `dymesh_info_read`.
///
/// # Safety
/// `file` must point to `file_len` readable bytes and `out_words` to a
/// writable `size_t`.
#[no_mangle]
pub unsafe extern "C" fn dymesh_work_words(
    file: *const u8,
    file_len: usize,
    out_words: *mut usize,
) -> DymeshResult {
    guard(|| {
        check_ptr(out_words)?;
        let bytes = file_slice(file, file_len)?;
        let info = Info::parse(bytes)?;
        ptr::write(out_words, info.work_words());
        Ok(())
    })
}

/// Bytes of storage a decoder handle needs on this target (at most
/// `DYMESH_DECODER_MAX_SIZE`).
#[no_mangle]
pub extern "C" fn dymesh_decoder_size() -> usize {
    size_of::<DymeshDecoder>()
}

/// Alignment in bytes the decoder handle's storage needs on this target (at
/// most `DYMESH_DECODER_MAX_ALIGN`; `malloc` memory always has it).
#[no_mangle]
pub extern "C" fn dymesh_decoder_align() -> usize {
    align_of::<DymeshDecoder>()
}

/// Starts a decoder: checks the header and every chunk's CRC, decodes the
/// vertex map, group table, cluster table, bases, means and coefficients
/// into `work`,
/// and builds the handle in `mem`. On success `*out_decoder` is `mem` as a
/// handle; on failure it is NULL and `mem` is marked uninitialised.
///
/// - `mem`, `mem_size`: storage for the handle, at least
///   `dymesh_decoder_size()` bytes aligned to `dymesh_decoder_align()`
///   (`DYMESH_BUFFER_TOO_SMALL`, `DYMESH_MISALIGNED` otherwise).
/// - `file`, `file_len`: the whole .dym file.
/// - `work`, `work_words`: working memory of at least
///   `dymesh_info::work_words` words (`DYMESH_WORK_TOO_SMALL` otherwise).
///
/// The file, the working memory and `mem` must stay valid and unchanged
/// until the handle is no longer used; nothing needs freeing (call
/// `dymesh_decoder_deinit` to make later use of `mem` an error).
///
/// Errors: `DYMESH_NULL_POINTER` for any NULL pointer, the above, or the decoder's
/// error for bad data.
///
/// # Safety
/// Each pointer must be NULL or point to the number of bytes or words given
/// with it, `mem` and `work` writable; `out_decoder` must be NULL or point
/// to a writable pointer.
#[no_mangle]
pub unsafe extern "C" fn dymesh_decoder_init(
    mem: *mut core::ffi::c_void,
    mem_size: usize,
    file: *const u8,
    file_len: usize,
    work: *mut i32,
    work_words: usize,
    out_decoder: *mut *mut DymeshDecoder,
) -> DymeshResult {
    init(
        mem,
        mem_size,
        file,
        file_len,
        work,
        work_words,
        out_decoder,
        false,
    )
}

/// Progressive decoding: `dymesh_decoder_init` on a *prefix* of a file,
/// the bytes arrived so far (`prefix`, `prefix_len`), which must hold at
/// least `dymesh_bytes_to_open` bytes: the header, the global chunks and
/// the segment table (`DYMESH_TRUNCATED` otherwise). Checks their CRCs and
/// loads the first segment if it has arrived. A frame decodes once its
/// segment has arrived and is loaded (`dymesh_decoder_seek`); before, it is
/// `DYMESH_SEGMENT_NOT_ARRIVED`. The triangles, groups and clusters come
/// with the first segment. `dymesh_decoder_feed` hands in longer prefixes
/// as bytes arrive; `dymesh_decoder_finish` tells the stream has ended.
/// A file of one segment decodes once whole.
///
/// `dymesh_info_read_prefix` gives `dymesh_info::work_words` from the same
/// prefix. The prefix must stay valid and unchanged until the next
/// `dymesh_decoder_feed` (or the handle's last use).
///
/// Errors: as `dymesh_decoder_init`.
///
/// # Safety
/// As `dymesh_decoder_init`, with `prefix` pointing to `prefix_len`
/// readable bytes.
#[no_mangle]
pub unsafe extern "C" fn dymesh_decoder_init_prefix(
    mem: *mut core::ffi::c_void,
    mem_size: usize,
    prefix: *const u8,
    prefix_len: usize,
    work: *mut i32,
    work_words: usize,
    out_decoder: *mut *mut DymeshDecoder,
) -> DymeshResult {
    init(
        mem,
        mem_size,
        prefix,
        prefix_len,
        work,
        work_words,
        out_decoder,
        true,
    )
}

/// `dymesh_decoder_init` (`prefix` false) and
/// `dymesh_decoder_init_prefix` (true).
///
/// # Safety
/// As `dymesh_decoder_init`.
#[allow(clippy::too_many_arguments)]
unsafe fn init(
    mem: *mut core::ffi::c_void,
    mem_size: usize,
    file: *const u8,
    file_len: usize,
    work: *mut i32,
    work_words: usize,
    out_decoder: *mut *mut DymeshDecoder,
    prefix: bool,
) -> DymeshResult {
    guard(|| {
        check_ptr(out_decoder)?;
        ptr::write(out_decoder, ptr::null_mut());
        let mem = mem as *mut DymeshDecoder;
        check_ptr(mem)?;
        if mem_size < size_of::<DymeshDecoder>() {
            return Err(DymeshResult::DymeshBufferTooSmall);
        }
        // Whatever happens next, a failed init leaves no valid handle.
        ptr::addr_of_mut!((*mem).magic).write(0);
        let bytes: &'static [u8] = file_slice(file, file_len)?;
        check_ptr(work)?;
        if work_words > isize::MAX as usize / 4 {
            return Err(DymeshResult::DymeshWorkTooSmall);
        }
        let work: &'static mut [i32] = slice::from_raw_parts_mut(work, work_words);
        let decoder = if prefix {
            Decoder::open_prefix(bytes, work)?
        } else {
            Decoder::new(bytes, work)?
        };
        ptr::write(
            mem,
            DymeshDecoder {
                magic: HANDLE_MAGIC,
                decoder,
            },
        );
        ptr::write(out_decoder, mem);
        Ok(())
    })
}

/// Marks a handle uninitialised: later calls with it return
/// `DYMESH_NOT_INITIALISED`. Its memory, the file and the working memory may then
/// be reused. Nothing is freed.
///
/// Errors: `DYMESH_NULL_POINTER`, `DYMESH_MISALIGNED`, `DYMESH_NOT_INITIALISED`.
///
/// # Safety
/// `decoder` must be NULL or point to handle storage.
#[no_mangle]
pub unsafe extern "C" fn dymesh_decoder_deinit(decoder: *mut DymeshDecoder) -> DymeshResult {
    guard(|| {
        handle(decoder)?;
        ptr::addr_of_mut!((*decoder).magic).write(0);
        Ok(())
    })
}

/// Writes the header information of the decoder's file into `*out_info`.
///
/// Errors: `DYMESH_NULL_POINTER`, `DYMESH_MISALIGNED`, `DYMESH_NOT_INITIALISED`.
///
/// # Safety
/// `decoder` must be NULL or a handle from `dymesh_decoder_init`;
/// `out_info` must be NULL or point to a writable `dymesh_info`.
#[no_mangle]
pub unsafe extern "C" fn dymesh_decoder_info(
    decoder: *const DymeshDecoder,
    out_info: *mut DymeshInfo,
) -> DymeshResult {
    guard(|| {
        let h = handle(decoder)?;
        check_ptr(out_info)?;
        ptr::write(out_info, DymeshInfo::from(h.decoder.info()));
        Ok(())
    })
}

/// Writes the number of basis vectors (PCA components) of cluster `cluster`
/// into `*out_size`.
///
/// Errors: `DYMESH_NULL_POINTER`, `DYMESH_MISALIGNED`, `DYMESH_NOT_INITIALISED`, `DYMESH_OUT_OF_RANGE`
/// if `cluster` is not below `dymesh_info::cluster_count`.
///
/// # Safety
/// `decoder` must be NULL or a handle from `dymesh_decoder_init`;
/// `out_size` must be NULL or point to a writable `uint32_t`.
#[no_mangle]
pub unsafe extern "C" fn dymesh_decoder_cluster_basis_size(
    decoder: *const DymeshDecoder,
    cluster: u32,
    out_size: *mut u32,
) -> DymeshResult {
    guard(|| {
        let h = handle(decoder)?;
        check_ptr(out_size)?;
        let cluster = h
            .decoder
            .cluster(cluster)
            .ok_or(DymeshResult::DymeshOutOfRange)?;
        ptr::write(out_size, cluster.basis_size());
        Ok(())
    })
}

/// Writes group `group` of the decoder's file into `*out_group`: its name
/// (a pointer into the file's bytes and a length) and its vertex and
/// triangle ranges. A file without a group table is one unnamed group of
/// every vertex and triangle.
///
/// Errors: `DYMESH_NULL_POINTER`, `DYMESH_MISALIGNED`, `DYMESH_NOT_INITIALISED`,
/// `DYMESH_OUT_OF_RANGE` if `group` is not below `dymesh_info::group_count`,
/// `DYMESH_SEGMENT_NOT_ARRIVED` for a named group of a progressive decoder
/// that holds no segment yet (the groups come with the first segment).
///
/// # Safety
/// `decoder` must be NULL or a handle from `dymesh_decoder_init`;
/// `out_group` must be NULL or point to a writable `dymesh_group`.
#[no_mangle]
pub unsafe extern "C" fn dymesh_decoder_group(
    decoder: *const DymeshDecoder,
    group: u32,
    out_group: *mut DymeshGroup,
) -> DymeshResult {
    guard(|| {
        let h = handle(decoder)?;
        check_ptr(out_group)?;
        let g = match h.decoder.group(group) {
            Some(g) => g,
            None if group < h.decoder.info().group_count() => {
                return Err(DymeshResult::DymeshSegmentNotArrived)
            }
            None => return Err(DymeshResult::DymeshOutOfRange),
        };
        ptr::write(out_group, DymeshGroup::from(&g));
        Ok(())
    })
}

/// `out_len` values at `out` as an array of triples (the last partial triple
/// left out). An empty array may be NULL (as a C++ `std::vector`'s `data()`
/// of no elements is): the decoder then finds it too small, unless there is
/// nothing to write (the triangles of a file without triangles).
///
/// # Safety
/// `out` must point to `out_len` writable `T` (checked non-null and aligned
/// when `out_len > 0`).
unsafe fn triples<'a, T>(out: *mut T, out_len: usize) -> Result<&'a mut [[T; 3]], DymeshResult> {
    if out.is_null() && out_len == 0 {
        return Ok(&mut []);
    }
    check_ptr(out)?;
    Ok(slice::from_raw_parts_mut(out as *mut [T; 3], out_len / 3))
}

/// Writes the triangles into `out` as `3 * triangle_count` vertex indices
/// (three per triangle, in the input's corner order rotated to start at the
/// smallest index): indices into the input's vertex order, or into the
/// decoder's order if the file was reordered; grouped (see
/// `dymesh_decoder_group`).
/// `out_len` is the number of `uint32_t` values `out` holds.
///
/// Needs exclusive use of the handle (it uses the working memory's
/// scratch); frames may be decoded before and after.
///
/// Errors: `DYMESH_NULL_POINTER` (`out` may be NULL only with `out_len`
/// 0, which suffices for a file without triangles), `DYMESH_MISALIGNED`,
/// `DYMESH_NOT_INITIALISED`, `DYMESH_OUTPUT_TOO_SMALL`, or the decoder's
/// error for bad data.
///
/// # Safety
/// `decoder` must be NULL or a handle from `dymesh_decoder_init`; `out`
/// must be NULL or point to `out_len` writable `uint32_t`.
#[no_mangle]
pub unsafe extern "C" fn dymesh_decoder_triangles(
    decoder: *mut DymeshDecoder,
    out: *mut u32,
    out_len: usize,
) -> DymeshResult {
    guard(|| {
        handle(decoder)?;
        let out = triples(out, out_len)?;
        (*decoder).decoder.triangles(out)?;
        Ok(())
    })
}

/// Decodes frame `frame` as integer grid positions into `out`:
/// `3 * vertex_count` values (x, y, z per vertex). These integers are
/// bit-exact on every target. `out_len` is the number of `int32_t` values
/// `out` holds.
///
/// Reads the handle only: several threads may decode frames of one handle
/// at once (but not while `dymesh_decoder_triangles` runs).
///
/// In a file of several temporal segments the frame must be in the
/// segment loaded (`dymesh_decoder_seek`; the first after init).
///
/// Errors: `DYMESH_NULL_POINTER` (a NULL `out` with `out_len` 0 is
/// `DYMESH_OUTPUT_TOO_SMALL`), `DYMESH_MISALIGNED`, `DYMESH_NOT_INITIALISED`,
/// `DYMESH_FRAME_OUT_OF_RANGE`, `DYMESH_OUTPUT_TOO_SMALL`,
/// `DYMESH_SEGMENT_NOT_LOADED`, `DYMESH_SEGMENT_NOT_ARRIVED` (progressive
/// decoding: the frame's segment is not in the bytes fed yet).
///
/// # Safety
/// `decoder` must be NULL or a handle from `dymesh_decoder_init`; `out`
/// must be NULL or point to `out_len` writable `int32_t`.
#[no_mangle]
pub unsafe extern "C" fn dymesh_decoder_frame(
    decoder: *const DymeshDecoder,
    frame: u32,
    out: *mut i32,
    out_len: usize,
) -> DymeshResult {
    dymesh_decoder_frame_lod(decoder, frame, u32::MAX, out, out_len)
}

/// `dymesh_decoder_frame` at a coarser level of detail: each cluster uses
/// only its first `components` basis vectors (all of them if it has fewer;
/// `UINT32_MAX` or `dymesh_info::max_basis` gives the full quality, 0 the
/// mean trajectory).
///
/// Errors: as `dymesh_decoder_frame`.
///
/// # Safety
/// As `dymesh_decoder_frame`.
#[no_mangle]
pub unsafe extern "C" fn dymesh_decoder_frame_lod(
    decoder: *const DymeshDecoder,
    frame: u32,
    components: u32,
    out: *mut i32,
    out_len: usize,
) -> DymeshResult {
    guard(|| {
        let h = handle(decoder)?;
        let out = triples(out, out_len)?;
        h.decoder.decode_frame_lod(frame, components, out)?;
        Ok(())
    })
}

/// Loads the temporal segment that holds frame `frame` into the decoder's
/// working memory (format 5), if it holds another: then that segment's
/// frames decode. Reads the segment table and that segment's bytes only.
/// Nothing to do in a file of one segment. Needs exclusive use of the
/// handle; the frames of the segment held may be decoded concurrently
/// between seeks. A segment that fails to load (its checksum, its data)
/// leaves no frame decodable until a seek succeeds, unless its checksum
/// failed (then the segment held stays).
///
/// Errors: `DYMESH_NULL_POINTER`, `DYMESH_MISALIGNED`,
/// `DYMESH_NOT_INITIALISED`, `DYMESH_FRAME_OUT_OF_RANGE`,
/// `DYMESH_SEGMENT_NOT_ARRIVED` (a progressive decoder's segment not fed yet), or the decoder's
/// error for bad data.
///
/// # Safety
/// `decoder` must be NULL or a handle from `dymesh_decoder_init`.
#[no_mangle]
pub unsafe extern "C" fn dymesh_decoder_seek(
    decoder: *mut DymeshDecoder,
    frame: u32,
) -> DymeshResult {
    guard(|| {
        handle(decoder)?;
        (*decoder).decoder.seek(frame)?;
        Ok(())
    })
}

/// Decodes frame `frame` as positions `grid_origin + grid_step * grid`, in
/// `float`: `3 * vertex_count` values. `out_len` is the number of `float`
/// values `out` holds.
///
/// Errors: as `dymesh_decoder_frame`.
///
/// # Safety
/// `decoder` must be NULL or a handle from `dymesh_decoder_init`; `out`
/// must be NULL or point to `out_len` writable `float`.
#[no_mangle]
pub unsafe extern "C" fn dymesh_decoder_frame_f32(
    decoder: *const DymeshDecoder,
    frame: u32,
    out: *mut f32,
    out_len: usize,
) -> DymeshResult {
    dymesh_decoder_frame_f32_lod(decoder, frame, u32::MAX, out, out_len)
}

/// `dymesh_decoder_frame_f32` at a coarser level of detail, as in
/// `dymesh_decoder_frame_lod`.
///
/// Errors: as `dymesh_decoder_frame`.
///
/// # Safety
/// As `dymesh_decoder_frame_f32`.
#[no_mangle]
pub unsafe extern "C" fn dymesh_decoder_frame_f32_lod(
    decoder: *const DymeshDecoder,
    frame: u32,
    components: u32,
    out: *mut f32,
    out_len: usize,
) -> DymeshResult {
    guard(|| {
        let h = handle(decoder)?;
        let out = triples(out, out_len)?;
        h.decoder.decode_frame_f32_lod(frame, components, out)?;
        Ok(())
    })
}

/// Progressive decoding: how many bytes of the start of a file
/// `dymesh_decoder_init_prefix` needs, as far as `prefix` (`prefix_len`
/// bytes, the bytes arrived so far) tells, into `*out_bytes`: a prefix of
/// `*out_bytes` bytes or more opens (if the file is valid). While the
/// header is not whole the value is the next size that tells more (8, then
/// the fixed fields, then the whole header); after, the final count (the
/// header, the global chunks and the segment table). It never decreases as
/// the prefix grows. `prefix` may be NULL when `prefix_len` is 0.
///
/// Errors: `DYMESH_NULL_POINTER`, `DYMESH_MISALIGNED`, or the decoder's
/// error as soon as the prefix shows the file invalid (`DYMESH_BAD_MAGIC`
/// from its first bytes, a version, header field or CRC, a bad segment
/// table).
///
/// # Safety
/// `prefix` must be NULL (with `prefix_len` 0) or point to `prefix_len`
/// readable bytes; `out_bytes` to a writable `size_t`.
#[no_mangle]
pub unsafe extern "C" fn dymesh_bytes_to_open(
    prefix: *const u8,
    prefix_len: usize,
    out_bytes: *mut usize,
) -> DymeshResult {
    guard(|| {
        check_ptr(out_bytes)?;
        let bytes = if prefix.is_null() && prefix_len == 0 {
            &[]
        } else {
            file_slice(prefix, prefix_len)?
        };
        ptr::write(out_bytes, Info::bytes_to_open(bytes)?);
        Ok(())
    })
}

/// `dymesh_info_read` on a prefix of a file that holds at least
/// `dymesh_bytes_to_open` bytes (`DYMESH_TRUNCATED` otherwise):
/// `dymesh_info::file_size` is then the size of the whole file.
///
/// Errors: as `dymesh_info_read`.
///
/// # Safety
/// As `dymesh_info_read`.
#[no_mangle]
pub unsafe extern "C" fn dymesh_info_read_prefix(
    prefix: *const u8,
    prefix_len: usize,
    out_info: *mut DymeshInfo,
) -> DymeshResult {
    read_info(prefix, prefix_len, out_info, Info::parse_prefix)
}

/// Progressive decoding: hands the decoder a longer prefix of its file
/// (`prefix`, `prefix_len`: the bytes arrived so far; the buffer may have
/// moved, a `realloc`) in place of the one it holds, and writes what has
/// arrived into `*out_arrival` (which may be NULL). The segment loaded
/// stays loaded; the first segment is loaded once it has arrived, if none
/// is held (so that the groups are there; a failure to load it is
/// reported by the next call that needs it). The old buffer may be freed once this returns
/// `DYMESH_OK`; the new one must stay valid and unchanged until the next
/// feed (or the handle's last use). After a failed feed the handle keeps
/// the bytes it held.
///
/// Errors: `DYMESH_NULL_POINTER`, `DYMESH_MISALIGNED`,
/// `DYMESH_NOT_INITIALISED`, `DYMESH_STREAM_CHANGED` (fewer bytes than
/// before, another header or segment table), `DYMESH_TRAILING_BYTES`
/// (more bytes than the file), or the decoder's error for bad data.
///
/// # Safety
/// `decoder` must be NULL or a handle from `dymesh_decoder_init` or
/// `dymesh_decoder_init_prefix`; `prefix` must point to `prefix_len`
/// readable bytes; `out_arrival` must be NULL or point to a writable
/// `dymesh_arrival`.
#[no_mangle]
pub unsafe extern "C" fn dymesh_decoder_feed(
    decoder: *mut DymeshDecoder,
    prefix: *const u8,
    prefix_len: usize,
    out_arrival: *mut DymeshArrival,
) -> DymeshResult {
    guard(|| {
        handle(decoder)?;
        if !out_arrival.is_null() {
            check_ptr(out_arrival)?;
        }
        let bytes: &'static [u8] = file_slice(prefix, prefix_len)?;
        let a = (*decoder).decoder.feed(bytes)?;
        if !out_arrival.is_null() {
            ptr::write(out_arrival, DymeshArrival::from(a));
        }
        Ok(())
    })
}

/// Writes what the decoder's bytes hold into `*out_arrival`: the segments
/// and frames that decode, the bytes held and needed next.
///
/// Errors: `DYMESH_NULL_POINTER`, `DYMESH_MISALIGNED`,
/// `DYMESH_NOT_INITIALISED`.
///
/// # Safety
/// `decoder` must be NULL or a handle; `out_arrival` must be NULL or point
/// to a writable `dymesh_arrival`.
#[no_mangle]
pub unsafe extern "C" fn dymesh_decoder_arrival(
    decoder: *const DymeshDecoder,
    out_arrival: *mut DymeshArrival,
) -> DymeshResult {
    guard(|| {
        let h = handle(decoder)?;
        check_ptr(out_arrival)?;
        ptr::write(out_arrival, DymeshArrival::from(h.decoder.arrival()));
        Ok(())
    })
}

/// Progressive decoding: the stream has ended. `DYMESH_TRUNCATED` if the
/// bytes fed are fewer than the file's (its last segment, or more, is cut
/// or missing: the segment table locates bytes past the end of the
/// stream); `DYMESH_OK` once the whole file is held.
///
/// Errors: `DYMESH_NULL_POINTER`, `DYMESH_MISALIGNED`,
/// `DYMESH_NOT_INITIALISED`, `DYMESH_TRUNCATED`.
///
/// # Safety
/// `decoder` must be NULL or a handle.
#[no_mangle]
pub unsafe extern "C" fn dymesh_decoder_finish(decoder: *const DymeshDecoder) -> DymeshResult {
    guard(|| {
        let h = handle(decoder)?;
        h.decoder.finish()?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_are_distinct_and_have_messages() {
        for (i, a) in ALL_RESULTS.iter().enumerate() {
            assert_eq!(DymeshResult::from_u32(*a as u32), Some(*a));
            assert!(!a.message().is_empty());
            for b in &ALL_RESULTS[i + 1..] {
                assert_ne!(*a as u32, *b as u32);
            }
        }
    }

    #[test]
    fn every_decoder_error_has_its_own_code() {
        let errors = [
            Error::BadMagic,
            Error::UnsupportedVersion { version: 9 },
            Error::Truncated,
            Error::TrailingBytes,
            Error::ChecksumMismatch { chunk: 1 },
            Error::InvalidHeader,
            Error::MissingChunk { chunk: 1 },
            Error::Corrupt { chunk: 1 },
            Error::WorkTooSmall {
                needed: 2,
                given: 1,
            },
            Error::OutputTooSmall {
                needed: 2,
                given: 1,
            },
            Error::FrameOutOfRange {
                frame: 2,
                frame_count: 1,
            },
            Error::SegmentNotLoaded {
                frame: 2,
                loaded: 0,
            },
            Error::SegmentNotArrived {
                segment: 1,
                needed: 100,
            },
            Error::StreamChanged,
        ];
        for (i, e) in errors.iter().enumerate() {
            assert_eq!(DymeshResult::from(*e) as u32, i as u32 + 1, "{:?}", e);
        }
    }
}
