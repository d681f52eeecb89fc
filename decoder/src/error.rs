//! The decoder's one error type, with `Display` in core.

use core::fmt;

/// Every way decoding can fail. Each variant maps to one C error code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Error {
    /// The first bytes are not the dymesh magic.
    BadMagic,
    /// The file's format version is not the one this decoder reads
    /// ([`crate::FORMAT_VERSION`]): an older or a newer one.
    UnsupportedVersion {
        /// The version found in the file.
        version: u8,
    },
    /// The data ends before a structure it declares.
    Truncated,
    /// Bytes remain after the last chunk or after a chunk's coded stream.
    TrailingBytes,
    /// A chunk's CRC-32 does not match its bytes.
    ChecksumMismatch {
        /// The chunk whose checksum failed.
        chunk: u32,
    },
    /// A header field or declared count is outside the documented limits or
    /// inconsistent with another.
    InvalidHeader,
    /// A required chunk is missing or a chunk appears twice.
    MissingChunk {
        /// The four-character tag of the chunk.
        chunk: u32,
    },
    /// The coded data inside a chunk is inconsistent.
    Corrupt {
        /// The chunk in which the inconsistency was found.
        chunk: u32,
    },
    /// The caller's working memory is smaller than `Info::work_words()`.
    WorkTooSmall {
        /// Words needed.
        needed: usize,
        /// Words given.
        given: usize,
    },
    /// An output buffer is smaller than needed.
    OutputTooSmall {
        /// Elements needed.
        needed: usize,
        /// Elements given.
        given: usize,
    },
    /// The frame index is not below the frame count.
    FrameOutOfRange {
        /// The requested frame.
        frame: u32,
        /// The number of frames.
        frame_count: u32,
    },
    /// The frame is in a temporal segment other than the one the decoder
    /// holds: [`crate::Decoder::seek`] loads it.
    SegmentNotLoaded {
        /// The requested frame.
        frame: u32,
        /// The segment the decoder holds.
        loaded: u32,
    },
    /// Progressive decoding: the frame's segment (or the segment asked
    /// for) is not wholly in the bytes fed so far; it decodes once
    /// `needed` bytes of the file have arrived ([`crate::Decoder::feed`],
    /// [`crate::Progressive::feed`]).
    SegmentNotArrived {
        /// The segment.
        segment: u32,
        /// Bytes of the file that hold it (the end of its last chunk).
        needed: u64,
    },
    /// Progressive decoding: the bytes fed are not a longer prefix of the
    /// file opened: shorter than the bytes fed before, or with another
    /// header or segment table.
    StreamChanged,
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::BadMagic => write!(f, "not a dymesh file (bad magic)"),
            Error::UnsupportedVersion { version } => {
                write!(f, "unsupported dymesh format version {}", version)
            }
            Error::Truncated => write!(f, "the data is truncated"),
            Error::TrailingBytes => write!(f, "unexpected bytes after the end of the data"),
            Error::ChecksumMismatch { chunk } => {
                write!(f, "checksum mismatch in chunk {}", TagName(chunk))
            }
            Error::InvalidHeader => write!(f, "invalid or out-of-limits header"),
            Error::MissingChunk { chunk } => {
                write!(f, "chunk {} is missing or duplicated", TagName(chunk))
            }
            Error::Corrupt { chunk } => write!(f, "corrupt data in chunk {}", TagName(chunk)),
            Error::WorkTooSmall { needed, given } => write!(
                f,
                "working memory too small: {} words needed, {} given",
                needed, given
            ),
            Error::OutputTooSmall { needed, given } => write!(
                f,
                "output buffer too small: {} elements needed, {} given",
                needed, given
            ),
            Error::FrameOutOfRange { frame, frame_count } => write!(
                f,
                "frame {} out of range (the file has {} frames)",
                frame, frame_count
            ),
            Error::SegmentNotLoaded { frame, loaded } => write!(
                f,
                "frame {} is not in the segment loaded (segment {}): seek to it first",
                frame, loaded
            ),
            Error::SegmentNotArrived { segment, needed } => write!(
                f,
                "segment {} has not arrived: it needs the first {} bytes of the file",
                segment, needed
            ),
            Error::StreamChanged => write!(
                f,
                "the bytes fed are not a continuation of the stream opened"
            ),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for Error {}

/// Shows a chunk tag as its four characters when they are printable.
pub(crate) struct TagName(pub u32);

impl fmt::Display for TagName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let bytes = self.0.to_le_bytes();
        if bytes.iter().all(|b| b.is_ascii_alphanumeric()) {
            for &b in &bytes {
                write!(f, "{}", b as char)?;
            }
            Ok(())
        } else {
            write!(f, "0x{:08x}", self.0)
        }
    }
}
