//! wasm32 conformance harness: the decoder as a `no_std` module with no
//! allocator. Static buffers hold the file, the working memory and the
//! outputs; `run.js` (Node.js) writes a vector at `file_ptr()`, calls
//! `decode` and hashes the output it reads at `out_ptr(what)`. Every other
//! vector is opened through progressive decoding (`set_progressive`).
//!
//! Built by tests/cross/run.sh with Debian's rustc 1.63:
//! `rustc --target wasm32-unknown-unknown --crate-type cdylib`.
#![no_std]

use dymesh_decoder::{Decoder, Error, Info};

/// Largest vector file in bytes.
const FILE_BYTES: usize = 1 << 20;
/// Largest working memory in words.
const WORK_WORDS: usize = 1 << 20;
/// Most vertices or triangles of an output.
const OUT_TRIPLES: usize = 1 << 16;

static mut FILE: [u8; FILE_BYTES] = [0; FILE_BYTES];
static mut WORK: [i32; WORK_WORDS] = [0; WORK_WORDS];
static mut TRIANGLES: [[u32; 3]; OUT_TRIPLES] = [[0; 3]; OUT_TRIPLES];
static mut GRID: [[i32; 3]; OUT_TRIPLES] = [[0; 3]; OUT_TRIPLES];
static mut POSITIONS: [[f32; 3]; OUT_TRIPLES] = [[0.0; 3]; OUT_TRIPLES];
static mut INFO: [u32; 15] = [0; 15];
static mut GROUP: [u32; 5] = [0; 5];
static mut NAME: [u8; 1024] = [0; 1024];

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    core::arch::wasm32::unreachable()
}

/// Where the caller writes the file (`file_capacity()` bytes).
/// The format version this decoder reads (the manifest must be for it).
#[no_mangle]
pub extern "C" fn format_version() -> u32 {
    u32::from(dymesh_decoder::FORMAT_VERSION)
}

#[no_mangle]
pub extern "C" fn file_ptr() -> *mut u8 {
    unsafe { FILE.as_mut_ptr() }
}

/// Bytes the file buffer holds.
#[no_mangle]
pub extern "C" fn file_capacity() -> u32 {
    FILE_BYTES as u32
}

/// Where `decode(_, what, ..)` leaves its output (little-endian 32-bit
/// values), where `info` leaves its counts (`what` = 9), and where `group`
/// leaves its ranges (10) and name (11).
#[no_mangle]
pub extern "C" fn out_ptr(what: u32) -> *const u8 {
    unsafe {
        match what {
            0 => TRIANGLES.as_ptr() as *const u8,
            1 | 2 => GRID.as_ptr() as *const u8,
            3 => POSITIONS.as_ptr() as *const u8,
            10 => GROUP.as_ptr() as *const u8,
            11 => NAME.as_ptr(),
            _ => INFO.as_ptr() as *const u8,
        }
    }
}

/// The C ABI's code of a decoder error, negated.
fn code(e: Error) -> i32 {
    -(match e {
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
        _ => 198,
    })
}

fn file(len: u32) -> &'static [u8] {
    unsafe { &FILE[..(len as usize).min(FILE_BYTES)] }
}

/// Whether [`open`] goes through progressive decoding.
static mut PROGRESSIVE: bool = false;

/// Makes [`group`] and [`decode`] open their decoder through progressive
/// decoding (`on` != 0) or at once: run.js sends every other vector through
/// it, as the native and C harnesses do.
#[no_mangle]
pub extern "C" fn set_progressive(on: u32) {
    unsafe { PROGRESSIVE = on != 0 }
}

/// A decoder over the `len`-byte file. Progressive: opened on the bytes it
/// needs to open (as `Info::bytes_to_open` tells them step by step), frame
/// 0 refused and `finish` failing before the first segment has arrived,
/// then fed the whole file. Errors: the decoder's codes, or -106 (needs
/// bytes past the file), -107 (frames before the first segment), -108 (the
/// whole file fed is not complete).
fn open(len: u32) -> Result<Decoder<'static>, i32> {
    let work = unsafe { &mut WORK[..] };
    let bytes = file(len);
    if !unsafe { PROGRESSIVE } {
        return Decoder::new(bytes, work).map_err(code);
    }
    let mut need = 0;
    loop {
        let more = Info::bytes_to_open(&bytes[..need]).map_err(code)?;
        if more <= need {
            break;
        }
        if more > bytes.len() {
            return Err(-106);
        }
        need = more;
    }
    let mut d = Decoder::open_prefix(&bytes[..need], work).map_err(code)?;
    let early = d.arrival();
    let refused = unsafe {
        matches!(
            d.decode_frame(0, &mut GRID[..]),
            Err(Error::SegmentNotArrived { .. })
        )
    };
    if early.frames != 0 || early.is_complete() || !refused || d.finish().is_ok() {
        return Err(-107);
    }
    let all = d.feed(bytes).map_err(code)?;
    if !all.is_complete() || all.frames != d.info().frame_count {
        return Err(-108);
    }
    d.finish().map_err(code)?;
    Ok(d)
}

/// Reads the header of the `len`-byte file into `out_ptr(9)`: vertex,
/// triangle, frame and cluster counts, keeps_order, work words, coded and
/// geometry vertices, side triangles, groups, has a time base, the rate's
/// numerator and denominator, the start time's bits (low, high). Returns 0
/// or a negative error code.
#[no_mangle]
pub extern "C" fn info(len: u32) -> i32 {
    match Info::parse(file(len)) {
        Ok(i) => {
            unsafe {
                let (num, den) = i.frame_rate().unwrap_or((0, 0));
                let start = i.start_time().unwrap_or(0.0).to_bits();
                INFO = [
                    i.vertex_count,
                    i.triangle_count,
                    i.frame_count,
                    i.cluster_count,
                    u32::from(i.keeps_order()),
                    i.work_words() as u32,
                    i.connectivity.vertex_count,
                    i.geometry_vertex_count(),
                    i.side_triangle_count,
                    i.group_count(),
                    u32::from(i.time.is_some()),
                    num,
                    den,
                    start as u32,
                    (start >> 32) as u32,
                ];
            }
            0
        }
        Err(e) => code(e),
    }
}

/// Opens a decoder over the `len`-byte file ([`open`]) and writes group `g`'s
/// first and end vertex, first and end triangle and name length to
/// `out_ptr(10)`, its name to `out_ptr(11)`. Returns 0 or a negative error
/// code (-104: no such group, -105: a name longer than the buffer).
#[no_mangle]
pub extern "C" fn group(len: u32, g: u32) -> i32 {
    let d = match open(len) {
        Ok(d) => d,
        Err(e) => return e,
    };
    let group = match d.group(g) {
        Some(group) => group,
        None => return -104,
    };
    let name = group.name().as_bytes();
    unsafe {
        if name.len() > NAME.len() {
            return -105;
        }
        NAME[..name.len()].copy_from_slice(name);
        let (v, t) = (group.vertices(), group.triangles());
        GROUP = [v.start, v.end, t.start, t.end, name.len() as u32];
    }
    0
}

/// Opens a decoder over the `len`-byte file ([`open`]) and decodes into
/// `out_ptr(what)`: `what` 0 = the triangles, 1 = frame `frame` as int32
/// grid positions, 2 = the same with `components` components per cluster,
/// 3 = frame `frame` as f32 positions. Returns the number of 32-bit values
/// written, or a negative error code.
#[no_mangle]
pub extern "C" fn decode(len: u32, what: u32, frame: u32, components: u32) -> i32 {
    let mut d = match open(len) {
        Ok(d) => d,
        Err(e) => return e,
    };
    let info = *d.info();
    let (t, v) = (info.triangle_count as usize, info.vertex_count as usize);
    // A file of several temporal segments: load the frame's.
    if what != 0 {
        if let Err(e) = d.seek(frame) {
            return code(e);
        }
    }
    let r = unsafe {
        match what {
            0 => d.triangles(&mut TRIANGLES[..]).map(|_| 3 * t),
            1 => d.decode_frame(frame, &mut GRID[..]).map(|_| 3 * v),
            2 => d
                .decode_frame_lod(frame, components, &mut GRID[..])
                .map(|_| 3 * v),
            3 => d.decode_frame_f32(frame, &mut POSITIONS[..]).map(|_| 3 * v),
            _ => return -100,
        }
    };
    match r {
        Ok(n) => n as i32,
        Err(e) => code(e),
    }
}
