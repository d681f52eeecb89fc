//! `dymesh.wasm`: the `no_std` dymesh decoder as a wasm32 module for
//! `web/dymesh.js`, with plain `extern "C"` exports and no allocator, no
//! imports and no wasm-bindgen.
//!
//! One instance decodes one file. The module's linear memory is its arena:
//! [`dym_file`] grows the memory by the file's size and returns where the
//! caller writes the bytes; [`dym_open`] reads the header, grows the memory
//! by the working memory it states (`Info::work_words`) and by the outputs
//! (one frame of positions, the triangles), and sets the decoder up. The
//! other exports read the header, decode the triangles, a group or a frame
//! into those outputs, whose addresses [`dym_output`] gives; a failing call
//! returns a negative code and leaves the decoder's message at
//! `dym_output(OUT_MESSAGE)` ([`dym_message_len`] bytes of UTF-8). The
//! memory only grows, so the caller must make new views of it after
//! [`dym_file`], [`dym_open`] and [`dym_decode`] (which may grow it once
//! for integer output).
//!
//! Built by `web/build.sh` with Debian's rustc 1.63, the decoder's
//! toolchain floor, with and without `-C target-feature=+simd128` (the
//! decoder's SIMD128 kernel):
//! `rustc --target wasm32-unknown-unknown --crate-type cdylib`.
//!
//! Progressive decoding: [`dym_stream_reserve`] grows a buffer where the
//! host appends the file's bytes as they arrive; [`dym_stream_open`] sets
//! the decoder up once the header, the global chunks and the segment table
//! are there (it tells how many bytes that takes), [`dym_stream_feed`]
//! hands it each longer prefix, and frames decode once their segment has
//! arrived (code 13, `DYMESH_SEGMENT_NOT_ARRIVED`, before).
//!
//! The decoder keeps `forbid(unsafe_code)`; this glue has three `unsafe`
//! blocks: [`fresh`], which makes slices of freshly grown memory,
//! [`stream_prefix`], which makes the stream's prefix a slice, and
//! [`glue`], which gives the exports the module's one state. The host sees
//! the whole memory, as with any wasm module: it is trusted to write only the
//! file's bytes, and only between [`dym_file`] and [`dym_open`] (no export
//! reads them before), and to read the outputs; the untrusted input is the
//! file, which the decoder checks.
#![no_std]
#![warn(missing_docs)]

use core::arch::wasm32;
use core::fmt::{self, Write};
use dymesh_decoder::{Decoder, Error, Info};

/// Bytes per wasm page.
const PAGE: usize = 65536;

/// A call that needs an open decoder came before a successful [`dym_open`],
/// or [`dym_file`] / [`dym_open`] came twice (the C ABI's
/// `DYMESH_NOT_INITIALISED`).
pub const NOT_INITIALISED: i32 = 102;
/// No such group or output (the C ABI's `DYMESH_OUT_OF_RANGE`).
pub const OUT_OF_RANGE: i32 = 104;
/// The memory cannot grow to what the file needs (wasm only).
pub const OUT_OF_MEMORY: i32 = 105;
/// A decoder error the module does not know (the C ABI's
/// `DYMESH_UNKNOWN_ERROR`).
pub const UNKNOWN_ERROR: i32 = 198;

/// [`dym_output`]: the triangles, as `u32` triples.
pub const OUT_TRIANGLES: u32 = 0;
/// [`dym_output`]: one frame's `f32` positions, x, y, z per vertex.
pub const OUT_POSITIONS: u32 = 1;
/// [`dym_output`]: one frame's integer grid positions (`i32` triples).
pub const OUT_GRID: u32 = 2;
/// [`dym_output`]: the last group's six `u32`s (see [`dym_group`]).
pub const OUT_GROUP: u32 = 3;
/// [`dym_output`]: the last error's message (UTF-8).
pub const OUT_MESSAGE: u32 = 4;

/// The module's state: the file, the decoder over it and the outputs, all
/// in memory grown once for them.
struct Glue {
    /// The file's bytes, from [`dym_file`] until [`dym_open`] hands them to
    /// the decoder.
    file: Option<&'static mut [u8]>,
    /// Whether [`dym_file`] has been called (it may be called once).
    file_given: bool,
    decoder: Option<Decoder<'static>>,
    triangles: &'static mut [[u32; 3]],
    positions: &'static mut [[f32; 3]],
    /// Integer output, grown on first use.
    grid: Option<&'static mut [[i32; 3]]>,
    group: [u32; 6],
    message: [u8; 160],
    message_len: usize,
    /// The last error's code ([`dym_last_code`]).
    last_code: i32,
    /// Progressive decoding: the stream's buffer ([`dym_stream_reserve`]).
    stream: Option<StreamBuffer>,
}

/// The buffer a stream's bytes arrive in: the last region of the memory
/// until [`dym_stream_open`], so that it grows in place; the file's size
/// from then on.
#[derive(Clone, Copy)]
struct StreamBuffer {
    /// Its address (a multiple of a page).
    base: usize,
    /// Bytes it holds (whole pages until it opens, then the file's size).
    capacity: usize,
    /// True once [`dym_stream_open`] has set the decoder up over it.
    open: bool,
}

static mut GLUE: Glue = Glue {
    last_code: 0,
    stream: None,
    file: None,
    file_given: false,
    decoder: None,
    triangles: &mut [],
    positions: &mut [],
    grid: None,
    group: [0; 6],
    message: [0; 160],
    message_len: 0,
};

/// The module's one state.
fn glue() -> &'static mut Glue {
    // SAFETY: wasm32-unknown-unknown without the atomics feature runs one
    // thread, and no export calls back into the host or into another
    // export: each export takes this reference once, at its start, and it
    // ends with the export, so no two references to GLUE are alive at once.
    unsafe { &mut *core::ptr::addr_of_mut!(GLUE) }
}

/// Element types of the arena: plain integers and floats, for which every
/// bit pattern (zero included) is a value and whose alignment (at most 4)
/// divides a page.
trait Plain: Copy {}
impl Plain for u8 {}
impl Plain for i32 {}
impl Plain for [u32; 3] {}
impl Plain for [f32; 3] {}
impl Plain for [i32; 3] {}

/// `count` zeroed `T`s in memory grown for them, or [`OUT_OF_MEMORY`].
fn fresh<T: Plain>(count: usize) -> Result<&'static mut [T], i32> {
    let bytes = count
        .checked_mul(core::mem::size_of::<T>())
        .ok_or(OUT_OF_MEMORY)?;
    if bytes == 0 {
        return Ok(&mut []);
    }
    let pages = bytes / PAGE + usize::from(bytes % PAGE != 0);
    let old = wasm32::memory_grow(0, pages);
    if old == usize::MAX {
        return Err(OUT_OF_MEMORY);
    }
    // The memory holds at most 65536 pages, so `old` is below that and the
    // base address fits.
    let base = old * PAGE;
    // SAFETY: memory.grow has just added `pages` pages, zeroed, at `base`:
    // past everything the module placed itself (its data and its stack lie
    // in its initial memory; it has no allocator), and each grown range is
    // handed out once, here. So the `count` elements at `base` are in
    // bounds, initialised (zeros are a `T`), aligned (`base` is a multiple
    // of a page) and referenced by nothing else, for the instance's life.
    Ok(unsafe { core::slice::from_raw_parts_mut(base as *mut T, count) })
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    // The decoder turns every input into a value or an `Error`; a panic
    // would be a bug, and traps (a RuntimeError in JS) instead of going on.
    wasm32::unreachable()
}

/// A message in the state's fixed buffer, cut at the buffer's end.
struct Message<'a> {
    buf: &'a mut [u8],
    len: usize,
}

impl Write for Message<'_> {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        for c in s.chars() {
            let mut bytes = [0u8; 4];
            let bytes = c.encode_utf8(&mut bytes).as_bytes();
            let end = self.len + bytes.len();
            let dst = self.buf.get_mut(self.len..end).ok_or(fmt::Error)?;
            dst.copy_from_slice(bytes);
            self.len = end;
        }
        Ok(())
    }
}

impl Glue {
    /// Records `text` as the last error's message and returns `-code`.
    fn fail(&mut self, code: i32, text: fmt::Arguments<'_>) -> i32 {
        let mut m = Message {
            buf: &mut self.message,
            len: 0,
        };
        let _ = m.write_fmt(text);
        self.message_len = m.len;
        self.last_code = code;
        -code
    }

    /// [`Glue::fail`] with a decoder error's code (the C ABI's) and text.
    fn error(&mut self, e: Error) -> i32 {
        self.fail(code(e), format_args!("{}", e))
    }

    fn not_open(&mut self) -> i32 {
        self.fail(NOT_INITIALISED, format_args!("no file is open"))
    }

    fn out_of_memory(&mut self, what: &str, bytes: usize) -> i32 {
        self.fail(
            OUT_OF_MEMORY,
            format_args!("out of memory: {} needs {} bytes", what, bytes),
        )
    }
}

/// The C ABI's code of a decoder error (include/dymesh.h).
fn code(e: Error) -> i32 {
    match e {
        Error::BadMagic => 1,
        Error::UnsupportedVersion { .. } => 2,
        Error::Truncated => 3,
        Error::TrailingBytes => 4,
        Error::ChecksumMismatch { .. } => 5,
        Error::InvalidHeader => 6,
        Error::MissingChunk { .. } => 7,
        Error::Corrupt { .. } => 8,
        Error::WorkTooSmall { .. } => 9,
        Error::OutputTooSmall { .. } => 10,
        Error::FrameOutOfRange { .. } => 11,
        Error::SegmentNotLoaded { .. } => 12,
        Error::SegmentNotArrived { .. } => 13,
        Error::StreamChanged => 14,
        _ => UNKNOWN_ERROR,
    }
}

/// The format version this module decodes.
#[no_mangle]
pub extern "C" fn dym_format_version() -> u32 {
    u32::from(dymesh_decoder::FORMAT_VERSION)
}

/// 1 if the module was built with the SIMD128 kernel, else 0.
#[no_mangle]
pub extern "C" fn dym_simd() -> u32 {
    u32::from(cfg!(target_feature = "simd128"))
}

/// Grows the memory by `len` bytes for the file and returns their address,
/// where the caller writes the file before [`dym_open`]; 0 if the memory
/// cannot grow or the module already has a file (the message says which).
#[no_mangle]
pub extern "C" fn dym_file(len: usize) -> usize {
    let g = glue();
    if g.file_given {
        g.fail(
            NOT_INITIALISED,
            format_args!("the module already has a file"),
        );
        return 0;
    }
    match fresh::<u8>(len) {
        Ok(file) => {
            g.file_given = true;
            // An empty file gets a valid, non-zero address.
            let at = if file.is_empty() {
                PAGE
            } else {
                file.as_ptr() as usize
            };
            g.file = Some(file);
            at
        }
        Err(_) => {
            g.out_of_memory("the file", len);
            0
        }
    }
}

/// Reads the header of the file written at [`dym_file`]'s address, checks
/// its chunks, grows the memory for the working memory and the outputs and
/// sets the decoder up. Returns 0 or a negative error code. The file must
/// not change afterwards.
#[no_mangle]
pub extern "C" fn dym_open() -> i32 {
    let g = glue();
    let file: &'static [u8] = match g.file.take() {
        Some(file) => file,
        None => return g.not_open(),
    };
    let info = match Info::parse(file).and_then(|i| i.check_chunks(file).map(|_| i)) {
        Ok(info) => info,
        Err(e) => return g.error(e),
    };
    let work = match buffers(g, &info) {
        Ok(work) => work,
        Err(code) => return code,
    };
    match Decoder::new(file, work) {
        Ok(d) => {
            g.decoder = Some(d);
            0
        }
        Err(e) => g.error(e),
    }
}

/// Grows the memory at its end by whole pages, at least `bytes`; returns
/// the old end (the address of the new pages) or [`OUT_OF_MEMORY`].
fn grow(bytes: usize) -> Result<usize, i32> {
    let pages = bytes / PAGE + usize::from(bytes % PAGE != 0);
    let old = wasm32::memory_grow(0, pages);
    if old == usize::MAX {
        return Err(OUT_OF_MEMORY);
    }
    Ok(old * PAGE)
}

/// The first `len` bytes of the stream's buffer (`len <= capacity`).
fn stream_prefix(s: &StreamBuffer, len: usize) -> &'static [u8] {
    let len = len.min(s.capacity);
    // SAFETY: the buffer's `capacity` bytes at `base` were grown for it
    // (zeroed, in bounds, handed out to nothing else: `fresh` grows past
    // them, and the buffer grows only while it is the memory's last
    // region); Rust code never writes them (only the host does, past the
    // bytes fed, as the exports' contract says), so shared slices of them
    // may live for the instance's life.
    unsafe { core::slice::from_raw_parts(s.base as *const u8, len) }
}

/// Progressive decoding: makes the stream's buffer hold at least `len`
/// bytes (growing it in place, the memory's last region until
/// [`dym_stream_open`]) and returns its address, where the host writes the
/// file's bytes in order as they arrive; 0 on failure (the message says
/// why): no memory, a module given a whole file ([`dym_file`]), or once
/// open, `len` past the file's size (`DYMESH_TRAILING_BYTES`). The memory
/// may grow: make new views of it.
#[no_mangle]
pub extern "C" fn dym_stream_reserve(len: usize) -> usize {
    reserve(glue(), len)
}

/// [`dym_stream_reserve`] on the state `g`.
/// The buffers a file's decoding needs, from its header: the working memory
/// (returned), one frame's positions and the triangles (kept in `g`); or
/// the negated error code, already recorded.
fn buffers(g: &mut Glue, info: &Info) -> Result<&'static mut [i32], i32> {
    // An overflowing layout is the header error Decoder::new would report.
    let words = info.work_words();
    if words == usize::MAX {
        return Err(g.error(Error::InvalidHeader));
    }
    let work = fresh::<i32>(words)
        .map_err(|_| g.out_of_memory("the working memory", info.work_bytes()))?;
    let v = info.vertex_count as usize;
    let t = info.triangle_count as usize;
    g.positions =
        fresh::<[f32; 3]>(v).map_err(|_| g.out_of_memory("a frame", v.saturating_mul(12)))?;
    g.triangles =
        fresh::<[u32; 3]>(t).map_err(|_| g.out_of_memory("the triangles", t.saturating_mul(12)))?;
    Ok(work)
}

fn reserve(g: &mut Glue, len: usize) -> usize {
    if g.file_given && g.stream.is_none() {
        g.fail(
            NOT_INITIALISED,
            format_args!("the module already has a whole file"),
        );
        return 0;
    }
    let mut s = match g.stream {
        Some(s) => s,
        None => match grow(len.max(1)) {
            Ok(base) => {
                g.file_given = true;
                StreamBuffer {
                    base,
                    capacity: 0,
                    open: false,
                }
            }
            Err(_) => {
                g.out_of_memory("the stream", len);
                return 0;
            }
        },
    };
    if s.capacity == 0 {
        // Just grown: whole pages.
        s.capacity = (len.max(1) + PAGE - 1) / PAGE * PAGE;
    }
    if len > s.capacity {
        if s.open {
            g.error(Error::TrailingBytes);
            return 0;
        }
        let end = s.base + s.capacity;
        match grow(len - s.capacity) {
            Ok(at) if at == end => {
                s.capacity = (len + PAGE - 1) / PAGE * PAGE;
            }
            _ => {
                g.out_of_memory("the stream", len);
                return 0;
            }
        }
    }
    g.stream = Some(s);
    s.base
}

/// Progressive decoding: opens the stream once its first `len` bytes
/// (written at [`dym_stream_reserve`]'s address) hold the header, the
/// global chunks and the segment table. Returns 0 once open; a positive
/// count, the bytes needed before it can say more or open (call again with
/// that many); or a negative error code. Opening sizes the buffer to the
/// file, grows the memory for the working memory and the outputs, checks
/// the global chunks and loads the first segment if it has arrived.
#[no_mangle]
pub extern "C" fn dym_stream_open(len: usize) -> i32 {
    let g = glue();
    let s = match g.stream {
        Some(s) if !s.open && g.decoder.is_none() => s,
        _ => return g.not_open(),
    };
    let prefix = stream_prefix(&s, len);
    let needed = match Info::bytes_to_open(prefix) {
        Ok(n) => n,
        Err(e) => return g.error(e),
    };
    if prefix.len() < needed {
        return i32::try_from(needed).unwrap_or(i32::MAX);
    }
    let info = match Info::parse_prefix(prefix) {
        Ok(info) => info,
        Err(e) => return g.error(e),
    };
    // The whole file's buffer, while the stream's is the last region.
    let size = info.file_size as usize;
    if reserve(g, size) == 0 {
        return -g.last_code;
    }
    let s = match g.stream {
        Some(s) => s,
        None => return g.not_open(),
    };
    let work = match buffers(g, &info) {
        Ok(work) => work,
        Err(code) => return code,
    };
    g.stream = Some(StreamBuffer {
        capacity: size,
        open: true,
        ..s
    });
    match Decoder::open_prefix(stream_prefix(&s, len), work) {
        Ok(d) => {
            g.decoder = Some(d);
            0
        }
        Err(e) => g.error(e),
    }
}

/// Progressive decoding: the stream's first `len` bytes have arrived (more
/// than before). Returns the frames that decode (frames `0 ..` the
/// result: their segments are held) or a negative error code
/// (`DYMESH_STREAM_CHANGED` for fewer bytes than before or another
/// header or table; `DYMESH_TRAILING_BYTES` past the file).
#[no_mangle]
pub extern "C" fn dym_stream_feed(len: usize) -> i32 {
    let g = glue();
    let s = match g.stream {
        Some(s) if s.open => s,
        _ => return g.not_open(),
    };
    if len > s.capacity {
        return g.error(Error::TrailingBytes);
    }
    let r = match g.decoder.as_mut() {
        Some(d) => d.feed(stream_prefix(&s, len)),
        None => return g.not_open(),
    };
    match r {
        Ok(a) => i32::try_from(a.frames).unwrap_or(i32::MAX),
        Err(e) => g.error(e),
    }
}

/// What the open decoder's bytes hold (0 before it opens): `what` 0 =
/// segments held whole, 1 = frames that decode (`0 ..` this), 2 = bytes
/// held, 3 = bytes the next segment needs (the file's size once every
/// segment is held), 4 = 1 once the whole file is held, 5 = the file's
/// segments, 6 = the file's size.
#[no_mangle]
pub extern "C" fn dym_arrival(what: u32) -> u32 {
    let d = match glue().decoder.as_ref() {
        Some(d) => d,
        None => return 0,
    };
    let a = d.arrival();
    let bytes = |n: u64| u32::try_from(n).unwrap_or(u32::MAX);
    match what {
        0 => a.segments,
        1 => a.frames,
        2 => bytes(a.held),
        3 => bytes(a.needed),
        4 => u32::from(a.is_complete()),
        5 => d.info().segment_count,
        6 => bytes(d.info().file_size),
        _ => 0,
    }
}

/// Progressive decoding: the stream has ended. Returns 0 if the whole file
/// arrived, else `-DYMESH_TRUNCATED` (a segment is cut or missing).
#[no_mangle]
pub extern "C" fn dym_stream_finish() -> i32 {
    let g = glue();
    let r = match g.decoder.as_ref() {
        Some(d) => d.finish(),
        None => return g.not_open(),
    };
    match r {
        Ok(()) => 0,
        Err(e) => g.error(e),
    }
}

/// A header count of the open file (0 before [`dym_open`]): `what` 0 =
/// vertices, 1 = triangles, 2 = frames, 3 = groups, 4 = clusters, 5 = keeps
/// the input's vertex order (1/0), 6 = has a time base (1/0), 7 and 8 = the
/// frame rate's numerator and denominator (0 without a time base), 9 = the
/// most basis vectors of a cluster, 10 = bytes of working memory, 11 =
/// coded vertices, 12 = geometry vertices, 13 = side triangles.
#[no_mangle]
pub extern "C" fn dym_info(what: u32) -> u32 {
    let i = match glue().decoder.as_ref() {
        Some(d) => d.info(),
        None => return 0,
    };
    let (num, den) = i.frame_rate().unwrap_or((0, 0));
    match what {
        0 => i.vertex_count,
        1 => i.triangle_count,
        2 => i.frame_count,
        3 => i.group_count(),
        4 => i.cluster_count,
        5 => u32::from(i.keeps_order()),
        6 => u32::from(i.time.is_some()),
        7 => num,
        8 => den,
        9 => i.max_basis,
        10 => u32::try_from(i.work_bytes()).unwrap_or(u32::MAX),
        11 => i.connectivity.vertex_count,
        12 => i.geometry_vertex_count(),
        13 => i.side_triangle_count,
        _ => 0,
    }
}

/// A time of the open file in seconds, NaN without a time base or before
/// [`dym_open`]: `what` 0 = the start (frame 0's time), 1 = the duration
/// (first to last frame), 2 = frame `frame`'s time.
#[no_mangle]
pub extern "C" fn dym_time(what: u32, frame: u32) -> f64 {
    let i = match glue().decoder.as_ref() {
        Some(d) => d.info(),
        None => return f64::NAN,
    };
    let t = match what {
        0 => i.start_time(),
        1 => i.duration(),
        2 => i.frame_time(frame),
        _ => None,
    };
    t.unwrap_or(f64::NAN)
}

/// Decodes the triangles into `dym_output(OUT_TRIANGLES)` (`u32` triples,
/// grouped). Returns 0 or a negative error code.
#[no_mangle]
pub extern "C" fn dym_triangles() -> i32 {
    let g = glue();
    let r = match g.decoder.as_mut() {
        Some(d) => d.triangles(g.triangles),
        None => return g.not_open(),
    };
    match r {
        Ok(()) => 0,
        Err(e) => g.error(e),
    }
}

/// Writes group `group`'s first and end vertex, first and end triangle,
/// name address and name length (UTF-8 bytes in the file) to
/// `dym_output(OUT_GROUP)`. Returns 0 or a negative error code.
#[no_mangle]
pub extern "C" fn dym_group(group: u32) -> i32 {
    let g = glue();
    let d = match g.decoder.as_ref() {
        Some(d) => d,
        None => return g.not_open(),
    };
    match d.group(group) {
        Some(gr) => {
            let (v, t, name) = (gr.vertices(), gr.triangles(), gr.name());
            g.group = [
                v.start,
                v.end,
                t.start,
                t.end,
                name.as_ptr() as u32,
                name.len() as u32,
            ];
            0
        }
        None => {
            let count = d.info().group_count();
            g.fail(
                OUT_OF_RANGE,
                format_args!("group {} out of range (the file has {})", group, count),
            )
        }
    }
}

/// Decodes frame `frame` with at most `components` basis vectors per
/// cluster (`u32::MAX`: all of them) into `dym_output(OUT_POSITIONS)` as
/// `f32` positions if `grid` is 0, else into `dym_output(OUT_GRID)` as
/// integer grid positions. In a file of several temporal segments, a frame
/// of another segment than the one held first loads its segment into the
/// same working memory (`Decoder::seek`). Returns 0 or a negative error code.
#[no_mangle]
pub extern "C" fn dym_decode(frame: u32, components: u32, grid: u32) -> i32 {
    let g = glue();
    let d = match g.decoder.as_mut() {
        Some(d) => d,
        None => return g.not_open(),
    };
    if let Err(e) = d.seek(frame) {
        return g.error(e);
    }
    let r = if grid == 0 {
        d.decode_frame_f32_lod(frame, components, g.positions)
    } else {
        if g.grid.is_none() {
            let v = d.info().vertex_count as usize;
            match fresh::<[i32; 3]>(v) {
                Ok(out) => g.grid = Some(out),
                Err(_) => return g.out_of_memory("a frame", v.saturating_mul(12)),
            }
        }
        match g.grid.as_mut() {
            Some(out) => d.decode_frame_lod(frame, components, out),
            None => return g.not_open(),
        }
    };
    match r {
        Ok(()) => 0,
        Err(e) => g.error(e),
    }
}

/// The address of an output (`OUT_TRIANGLES`, `OUT_POSITIONS`, `OUT_GRID`,
/// `OUT_GROUP`, `OUT_MESSAGE`), or 0 for any other `what` or an output not
/// made yet.
#[no_mangle]
pub extern "C" fn dym_output(what: u32) -> usize {
    let g = glue();
    match what {
        OUT_TRIANGLES => g.triangles.as_ptr() as usize,
        OUT_POSITIONS => g.positions.as_ptr() as usize,
        OUT_GRID => g.grid.as_ref().map_or(0, |o| o.as_ptr() as usize),
        OUT_GROUP => g.group.as_ptr() as usize,
        OUT_MESSAGE => g.message.as_ptr() as usize,
        _ => 0,
    }
}

/// The last error's code (positive; 0 before any error): for the exports
/// that return an address, 0 on failure.
#[no_mangle]
pub extern "C" fn dym_last_code() -> i32 {
    glue().last_code
}

/// Bytes of the last error's message at `dym_output(OUT_MESSAGE)`.
#[no_mangle]
pub extern "C" fn dym_message_len() -> usize {
    glue().message_len
}
