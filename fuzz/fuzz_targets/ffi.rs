//! The C ABI of dymesh-ffi with random lengths, buffer sizes, misaligned
//! and null pointers (every non-null pointer is a real buffer of at least
//! the length passed with it): never a panic (`DYMESH_PANIC`), never an
//! unknown code, the documented codes for caller mistakes, and the same
//! results as the Rust decoder for the same file.
//!
//! The feeding functions too (`dymesh_bytes_to_open`,
//! `dymesh_decoder_init_prefix`, `_feed`, `_arrival`, `_finish`): a
//! decoder opened on a prefix and fed prefixes of random lengths (shorter,
//! longer, past the end) gives result for result what the Rust decoder fed
//! the same prefixes gives, and the same frames.
//!
//! Input: 32 control bytes (24 for the calls above, 8 for the feeding),
//! then the file (resealed if it starts with "DYMS", so that mutations
//! reach the chunk decoders).
#![no_main]

use core::ffi::{c_char, c_void};
use core::ptr::{null, null_mut};
use dymesh_decoder::{Decoder, Info};
use dymesh_ffi::DymeshResult::{self, *};
use dymesh_ffi::*;
use dymesh_fuzz::{reseal, Cursor, MAX_WORK_WORDS};
use libfuzzer_sys::fuzz_target;

const CONTROL: usize = 32;
/// The control bytes of the feeding calls: the last of [`CONTROL`].
const FEEDING: usize = 8;

/// Neither a panic caught at the boundary nor an unknown code.
fn sane(r: DymeshResult) -> DymeshResult {
    assert_ne!(r, DymeshPanic, "panic caught at the C boundary");
    assert_ne!(r, DymeshUnknownError);
    r
}

/// A length in `0..=max`, mostly near `want` (exact, a little short, a
/// little long), sometimes anything.
fn length(c: &mut Cursor, want: usize, max: usize) -> usize {
    let n = match c.below(8) {
        0..=3 => want,
        4 => want.saturating_sub(1 + c.below(4)),
        5 => want + c.below(4),
        6 => 0,
        _ => c.u32() as usize,
    };
    n.min(max)
}

fuzz_target!(|data: &[u8]| {
    if data.len() < CONTROL {
        return;
    }
    let mut c = Cursor::new(&data[..CONTROL - FEEDING]);
    let file = if data[CONTROL..].starts_with(b"DYMS") {
        reseal(&data[CONTROL..])
    } else {
        data[CONTROL..].to_vec()
    };
    feed_in_pieces(&mut Cursor::new(&data[CONTROL - FEEDING..CONTROL]), &file);

    // Messages: any code, any buffer length, NULL or not.
    let code = match c.below(4) {
        0 => c.u32(),
        _ => c.below(210) as u32,
    };
    let mut msg = vec![0u8; 64];
    let msg_len = c.below(msg.len() + 1);
    let msg_ptr = if c.bool() {
        msg.as_mut_ptr() as *mut c_char
    } else {
        null_mut()
    };
    let needed = unsafe { dymesh_error_message(code, msg_ptr, msg_len) };
    assert!(needed >= 2);
    if !msg_ptr.is_null() && msg_len > 0 {
        let end = msg[..msg_len]
            .iter()
            .position(|&b| b == 0)
            .expect("NUL-terminated");
        assert_eq!(end, (needed - 1).min(msg_len - 1));
    }

    // Header: the file's real length or a shorter prefix, NULL pointers.
    let file_len = match c.below(4) {
        0 => c.below(file.len() + 1),
        _ => file.len(),
    };
    let rust_info = Info::parse(&file[..file_len]);
    let mut info = DymeshInfo::default();
    let null_file = c.below(16) == 0;
    let null_info = c.below(16) == 0;
    let r = sane(unsafe {
        dymesh_info_read(
            if null_file { null() } else { file.as_ptr() },
            file_len,
            if null_info { null_mut() } else { &mut info },
        )
    });
    if null_file || null_info {
        assert_eq!(r, DymeshNullPointer);
    } else {
        assert_eq!(r, rust_info.map_or_else(DymeshResult::from, |_| DymeshOk));
    }
    let mut words = usize::MAX;
    let r = sane(unsafe { dymesh_work_words(file.as_ptr(), file_len, &mut words) });
    match &rust_info {
        Ok(i) => {
            assert_eq!(r, DymeshOk);
            assert_eq!(words, i.work_words());
        }
        Err(e) => assert_eq!(r, DymeshResult::from(*e)),
    }

    // Decoder handle: storage of random size and alignment, working memory
    // capped as a caller would, sometimes misaligned or too small.
    let want_words = rust_info
        .as_ref()
        .map_or(0, |i| i.work_words())
        .min(MAX_WORK_WORDS);
    let work_words = length(&mut c, want_words, MAX_WORK_WORDS);
    let mut work = vec![0x1234_5678i32; work_words + 1];
    let misalign_work = c.below(16) == 0;
    let work_ptr = if misalign_work {
        (work.as_mut_ptr() as *mut u8).wrapping_add(1) as *mut i32
    } else {
        work.as_mut_ptr()
    };
    let mut mem = vec![0u64; DYMESH_DECODER_MAX_SIZE / 8 + 1];
    let mem_offset = if c.below(8) == 0 { 1 + c.below(7) } else { 0 };
    let mem_size = length(&mut c, dymesh_decoder_size(), DYMESH_DECODER_MAX_SIZE);
    let mem_ptr = (mem.as_mut_ptr() as *mut u8).wrapping_add(mem_offset) as *mut c_void;
    let null_out = c.below(16) == 0;
    let mut handle: *mut DymeshDecoder = 8 as *mut DymeshDecoder; // must be overwritten
    let r = sane(unsafe {
        dymesh_decoder_init(
            mem_ptr,
            mem_size,
            file.as_ptr(),
            file_len,
            work_ptr,
            work_words,
            if null_out { null_mut() } else { &mut handle },
        )
    });
    if null_out {
        assert_eq!(r, DymeshNullPointer);
        return;
    }
    if r != DymeshOk {
        assert!(handle.is_null(), "failed init left a handle");
        // The handle storage is marked uninitialised.
        if mem_offset == 0 && mem_size >= dymesh_decoder_size() {
            let mut i = DymeshInfo::default();
            let r2 = unsafe { dymesh_decoder_info(mem_ptr as *const DymeshDecoder, &mut i) };
            assert_eq!(r2, DymeshNotInitialised);
        }
        let expect = if mem_offset != 0 {
            DymeshMisaligned
        } else if mem_size < dymesh_decoder_size() {
            DymeshBufferTooSmall
        } else if misalign_work {
            DymeshMisaligned
        } else {
            let mut w = vec![0i32; work_words];
            match Decoder::new(&file[..file_len], &mut w) {
                Ok(_) => panic!("init failed with {r:?} but the Rust decoder succeeds"),
                Err(e) => DymeshResult::from(e),
            }
        };
        assert_eq!(r, expect);
        return;
    }
    assert_eq!(handle as usize, mem_ptr as usize);
    let info = rust_info.expect("init succeeded on a file Info refuses");
    let mut w = vec![0i32; work_words];
    let rust = Decoder::new(&file[..file_len], &mut w).expect("the Rust decoder agrees");

    let mut i = DymeshInfo::default();
    assert_eq!(
        sane(unsafe { dymesh_decoder_info(handle, &mut i) }),
        DymeshOk
    );
    assert_eq!(i.vertex_count, info.vertex_count);
    assert_eq!(i.work_words, info.work_words() as u64);
    assert_eq!(
        sane(unsafe { dymesh_decoder_info(handle, null_mut()) }),
        DymeshNullPointer
    );

    let cluster = c.below(info.cluster_count as usize + 2) as u32;
    let mut size = u32::MAX;
    let r = sane(unsafe { dymesh_decoder_cluster_basis_size(handle, cluster, &mut size) });
    if cluster < info.cluster_count {
        assert_eq!(r, DymeshOk);
        assert_eq!(Some(size), rust.cluster(cluster).map(|c| c.basis_size()));
    } else {
        assert_eq!(r, DymeshOutOfRange);
    }

    // Triangles into a random-length buffer.
    let t3 = info.triangle_count as usize * 3;
    let tri_len = length(&mut c, t3, t3 + 8);
    let mut tris = vec![0u32; tri_len + 1];
    let tri_ptr = if c.below(16) == 0 {
        null_mut()
    } else {
        tris.as_mut_ptr()
    };
    let r = sane(unsafe { dymesh_decoder_triangles(handle, tri_ptr, tri_len) });
    if tri_ptr.is_null() {
        assert_eq!(r, DymeshNullPointer);
    } else if tri_len < t3 {
        assert_eq!(r, DymeshOutputTooSmall);
    } else {
        let mut rust_tris = vec![[0u32; 3]; info.triangle_count as usize];
        let mut w2 = vec![0i32; work_words];
        let mut d2 = Decoder::new(&file[..file_len], &mut w2).expect("decodes");
        let expect = d2.triangles(&mut rust_tris);
        assert_eq!(r, expect.map_or_else(DymeshResult::from, |()| DymeshOk));
        if r == DymeshOk {
            let flat: Vec<u32> = rust_tris.iter().flatten().copied().collect();
            assert_eq!(tris[..t3], flat[..]);
        }
    }

    // A few frames: random index, level of detail and buffer length.
    let v3 = info.vertex_count as usize * 3;
    if v3 > 3 << 20 {
        return;
    }
    for _ in 0..2 {
        let frame = match c.below(4) {
            0 => c.u32(),
            _ => c.below(info.frame_count as usize + 1) as u32,
        };
        let components = match c.below(4) {
            0 => u32::MAX,
            _ => c.below(info.max_basis as usize + 2) as u32,
        };
        let len = length(&mut c, v3, v3 + 8);
        let mut out = vec![0i32; len + 1];
        let r = sane(unsafe {
            dymesh_decoder_frame_lod(handle, frame, components, out.as_mut_ptr(), len)
        });
        let mut expect = vec![[0i32; 3]; len / 3];
        let e = rust.decode_frame_lod(frame, components, &mut expect);
        assert_eq!(r, e.map_or_else(DymeshResult::from, |()| DymeshOk));
        if r == DymeshOk {
            let flat: Vec<i32> = expect.iter().flatten().copied().collect();
            assert_eq!(out[..v3], flat[..v3]);
        }
        let mut outf = vec![0f32; len + 1];
        let r = sane(unsafe {
            dymesh_decoder_frame_f32_lod(handle, frame, components, outf.as_mut_ptr(), len)
        });
        assert_eq!(r, e.map_or_else(DymeshResult::from, |()| DymeshOk));
        // Misaligned and NULL output arrays.
        let bad = (out.as_mut_ptr() as *mut u8).wrapping_add(2) as *mut i32;
        assert_eq!(
            sane(unsafe { dymesh_decoder_frame(handle, frame, bad, len.saturating_sub(1)) }),
            DymeshMisaligned
        );
        assert_eq!(
            sane(unsafe { dymesh_decoder_frame_f32(handle, frame, null_mut(), len) }),
            DymeshNullPointer
        );
    }

    // After deinit the handle is refused everywhere.
    assert_eq!(sane(unsafe { dymesh_decoder_deinit(handle) }), DymeshOk);
    assert_eq!(
        sane(unsafe { dymesh_decoder_deinit(handle) }),
        DymeshNotInitialised
    );
    let mut out = vec![0i32; v3.max(3)];
    assert_eq!(
        sane(unsafe { dymesh_decoder_frame(handle, 0, out.as_mut_ptr(), out.len()) }),
        DymeshNotInitialised
    );
    assert_eq!(
        sane(unsafe { dymesh_decoder_triangles(handle, tris.as_mut_ptr(), tri_len) }),
        DymeshNotInitialised
    );
});

/// The file as a progressive decoder gets it: `dymesh_bytes_to_open` on a
/// random prefix, a decoder opened on a prefix (`dymesh_decoder_init_prefix`)
/// and fed up to four prefixes of random lengths, then finished; after each
/// step the codes, the arrival and one frame are those of the Rust decoder
/// fed the same bytes.
fn feed_in_pieces(c: &mut Cursor, file: &[u8]) {
    // Bytes past the file's end are real memory: feeding a length past
    // the end is the caller's mistake the decoder must refuse, not a read
    // out of bounds.
    let mut buf = file.to_vec();
    buf.extend_from_slice(&[0u8; 16]);
    let cut = c.below(file.len() + 1);
    let mut need = usize::MAX;
    let r = sane(unsafe { dymesh_bytes_to_open(buf.as_ptr(), cut, &mut need) });
    match Info::bytes_to_open(&file[..cut]) {
        Ok(n) => {
            assert_eq!(r, DymeshOk);
            assert_eq!(need, n);
        }
        Err(e) => {
            assert_eq!(r, DymeshResult::from(e));
            return;
        }
    }
    let start = if need <= file.len() && c.below(4) != 0 {
        need + c.below(file.len() - need + 1)
    } else {
        c.below(file.len() + 1)
    };
    let words = Info::parse_prefix(&file[..start])
        .map_or(0, |i| i.work_words())
        .min(MAX_WORK_WORDS);
    let mut work = vec![0i32; words];
    let mut mem = vec![0u64; DYMESH_DECODER_MAX_SIZE / 8 + 1];
    let mut handle: *mut DymeshDecoder = null_mut();
    let r = sane(unsafe {
        dymesh_decoder_init_prefix(
            mem.as_mut_ptr() as *mut c_void,
            dymesh_decoder_size(),
            buf.as_ptr(),
            start,
            work.as_mut_ptr(),
            words,
            &mut handle,
        )
    });
    let mut w = vec![0i32; words];
    let mut rust = match Decoder::open_prefix(&buf[..start], &mut w) {
        Ok(d) => {
            assert_eq!(r, DymeshOk);
            d
        }
        Err(e) => {
            assert_eq!(r, DymeshResult::from(e));
            assert!(handle.is_null(), "failed init left a handle");
            return;
        }
    };
    let frames = rust.info().frame_count;
    let v = rust.info().vertex_count as usize;
    let mut held = start;
    for _ in 0..4 {
        let next = match c.below(4) {
            0 => held.saturating_sub(1 + c.below(8)),
            1 => file.len() + c.below(3),
            _ => held + c.below(file.len().saturating_sub(held) + 1),
        };
        let mut arrival = DymeshArrival::default();
        let r = sane(unsafe { dymesh_decoder_feed(handle, buf.as_ptr(), next, &mut arrival) });
        match rust.feed(&buf[..next]) {
            Ok(a) => {
                assert_eq!(r, DymeshOk);
                assert_eq!(arrival, DymeshArrival::from(a));
                held = next;
            }
            Err(e) => assert_eq!(r, DymeshResult::from(e)),
        }
        let mut now = DymeshArrival::default();
        assert_eq!(
            sane(unsafe { dymesh_decoder_arrival(handle, &mut now) }),
            DymeshOk
        );
        assert_eq!(now, DymeshArrival::from(rust.arrival()));
        // One frame, the segment it needs loaded first (or refused).
        let frame = c.below(frames as usize + 1) as u32;
        let seek = sane(unsafe { dymesh_decoder_seek(handle, frame) });
        let mut grid = vec![0i32; 3 * v];
        let r = sane(unsafe { dymesh_decoder_frame(handle, frame, grid.as_mut_ptr(), 3 * v) });
        let mut want = vec![[0i32; 3]; v];
        match rust.seek(frame) {
            Ok(()) => assert_eq!(seek, DymeshOk),
            Err(e) => assert_eq!(seek, DymeshResult::from(e)),
        }
        match rust.decode_frame(frame, &mut want) {
            Ok(()) => {
                assert_eq!(r, DymeshOk);
                assert!(grid.chunks_exact(3).zip(&want).all(|(g, w)| g == w));
            }
            Err(e) => assert_eq!(r, DymeshResult::from(e)),
        }
    }
    let r = sane(unsafe { dymesh_decoder_finish(handle) });
    assert_eq!(
        r,
        rust.finish().map_or_else(DymeshResult::from, |()| DymeshOk)
    );
}
