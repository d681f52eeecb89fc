//! wasm32 conformance harness: the decoder as a `no_std` module with no
//! allocator. Static buffers hold the file, the working memory and the
//! outputs; `run.js` (Node.js) writes a vector at `file_ptr()`, calls
//! `decode` and hashes the output it reads at `out_ptr(what)`.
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

/// Sets up a decoder over the `len`-byte file and writes group `g`'s
/// first and end vertex, first and end triangle and name length to
/// `out_ptr(10)`, its name to `out_ptr(11)`. Returns 0 or a negative error
/// code (-104: no such group, -105: a name longer than the buffer).
#[no_mangle]
pub extern "C" fn group(len: u32, g: u32) -> i32 {
    let work = unsafe { &mut WORK[..] };
    let d = match Decoder::new(file(len), work) {
        Ok(d) => d,
        Err(e) => return code(e),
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

/// Sets up a decoder over the `len`-byte file and decodes into
/// `out_ptr(what)`: `what` 0 = the triangles, 1 = frame `frame` as int32
/// grid positions, 2 = the same with `components` components per cluster,
/// 3 = frame `frame` as f32 positions. Returns the number of 32-bit values
/// written, or a negative error code.
#[no_mangle]
pub extern "C" fn decode(len: u32, what: u32, frame: u32, components: u32) -> i32 {
    let work = unsafe { &mut WORK[..] };
    let mut d = match Decoder::new(file(len), work) {
        Ok(d) => d,
        Err(e) => return code(e),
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
