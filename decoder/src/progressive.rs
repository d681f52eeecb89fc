//! Progressive decoding (FORMAT.md section 1.2): a file fed in pieces as
//! it arrives, each frame decoding once its segment is held whole.
//!
//! The caller owns the growing buffer. [`crate::Decoder`] borrows its file
//! for as long as it lives, which a `Vec` being appended to cannot give, so
//! [`Progressive`] keeps what must survive between arrivals — the working
//! memory, the validated header and the segment loaded — without holding
//! the bytes, and each call takes the prefix arrived so far.

use crate::codec::format::{Arrival, Header, Segment};
use crate::decoder::{continuation, finished};
use crate::layout::Layout;
use crate::{Decoder, Error, Info};

/// A decoder of a file that arrives in pieces, over the caller's working
/// memory and growing buffer.
///
/// ```
/// # fn demo(file: &[u8]) -> Result<(), dymesh_decoder::Error> {
/// use dymesh_decoder::{Error, Info, Progressive};
/// let mut buffer = Vec::new();
/// let mut pieces = file.chunks(1000);
/// // Wait for the header, the global chunks and the segment table.
/// while buffer.len() < Info::bytes_to_open(&buffer)? {
///     buffer.extend_from_slice(pieces.next().ok_or(Error::Truncated)?);
/// }
/// let info = Info::parse_prefix(&buffer)?;
/// let mut work = vec![0i32; info.work_words()];
/// let mut stream = Progressive::open(&buffer, &mut work)?;
/// let mut frame = vec![[0f32; 3]; info.vertex_count as usize];
/// for piece in pieces {
///     buffer.extend_from_slice(piece);
///     let arrived = stream.feed(&buffer)?;
///     if arrived.frames > 0 {
///         // Frames 0..arrived.frames decode.
///         let mut decoder = stream.decoder(&buffer)?;
///         decoder.seek(arrived.frames - 1)?;
///         decoder.decode_frame_f32(arrived.frames - 1, &mut frame)?;
///     }
/// }
/// stream.finish()?;
/// # Ok(()) }
/// ```
pub struct Progressive<'w> {
    info: Header,
    layout: Layout,
    work: &'w mut [i32],
    /// The segment the working memory holds (frame count 0: none).
    segment: Segment,
    /// Bytes of the longest prefix fed.
    fed: usize,
    arrival: Arrival,
}

impl<'w> Progressive<'w> {
    /// Opens on `prefix`, the bytes arrived so far, which must hold the
    /// header, the global chunks and the segment table
    /// ([`Info::bytes_to_open`]): as [`Decoder::open_prefix`], whose checks
    /// and errors it shares (the first segment is loaded if it has
    /// arrived). `work` holds at least `Info::work_words()` words.
    pub fn open(prefix: &[u8], work: &'w mut [i32]) -> Result<Progressive<'w>, Error> {
        let (info, layout, segment) = {
            let d = Decoder::open_prefix(prefix, &mut *work)?;
            (d.info, d.layout.clone(), d.segment)
        };
        let arrival = info.arrival(prefix);
        Ok(Progressive {
            info,
            layout,
            work,
            segment,
            fed: prefix.len(),
            arrival,
        })
    }

    /// The header's information.
    pub fn info(&self) -> &Info {
        &self.info
    }

    /// Tells the decoder that more bytes have arrived: `prefix` is the
    /// longer prefix of the same file (the buffer may have moved). Returns
    /// which segments and frames are held whole. Checks as
    /// [`Decoder::feed`]: [`Error::StreamChanged`] for a prefix shorter
    /// than the last or with another header or segment table,
    /// [`Error::TrailingBytes`] past the file's end.
    pub fn feed(&mut self, prefix: &[u8]) -> Result<Arrival, Error> {
        self.arrival = continuation(&self.info, self.fed, prefix)?;
        self.fed = prefix.len();
        Ok(self.arrival)
    }

    /// What the last prefix fed holds whole.
    pub fn arrival(&self) -> Arrival {
        self.arrival
    }

    /// The segment the working memory holds (frame count 0 before the
    /// first has arrived or after a load failed).
    pub fn segment(&self) -> &Segment {
        &self.segment
    }

    /// The stream has ended: [`Error::Truncated`] if the bytes fed are
    /// fewer than the file the header declares (a cut last segment, or
    /// segments the table locates past the end of the bytes).
    pub fn finish(&self) -> Result<(), Error> {
        finished(&self.info, self.fed)
    }

    /// Feeds `prefix` ([`Progressive::feed`]), then gives a [`Decoder`]
    /// over it and this working memory, with the segment held loaded (no
    /// setup is redone; the first segment is loaded once it has arrived,
    /// if none is held): the triangles, the groups, [`Decoder::seek`] to
    /// a frame whose segment has arrived ([`Error::SegmentNotArrived`]
    /// before), the frames. A segment it loads stays held here after it is
    /// dropped.
    pub fn decoder<'s>(&'s mut self, prefix: &'s [u8]) -> Result<Decoder<'s>, Error> {
        self.feed(prefix)?;
        let Progressive {
            info,
            layout,
            work,
            segment,
            ..
        } = self;
        let mut decoder = Decoder {
            info: *info,
            file: prefix,
            work,
            layout: layout.clone(),
            segment: *segment,
            home: Some(segment),
        };
        decoder.hold_first();
        Ok(decoder)
    }
}
