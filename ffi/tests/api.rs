//! Calls every exported function of the C ABI with null pointers, too-small
//! buffers, misaligned pointers and uninitialised handles, and checks the
//! documented result codes; the header must declare exactly these functions.

use dymesh_ffi::*;
use std::ffi::CStr;
use std::ptr::{null, null_mut};

const VECTOR: &[u8] = include_bytes!("../../tests/vectors/tube-cube-clusters4.dym");

use DymeshResult::*;

/// Handle storage aligned to 8 bytes.
fn handle_mem() -> Vec<u64> {
    vec![0u64; (dymesh_decoder_size() + 7) / 8]
}

fn info() -> DymeshInfo {
    let mut info = DymeshInfo::default();
    assert_eq!(
        unsafe { dymesh_info_read(VECTOR.as_ptr(), VECTOR.len(), &mut info) },
        DymeshOk
    );
    info
}

/// A started decoder over `VECTOR` in `mem` and `work`.
fn start(mem: &mut [u64], work: &mut [i32]) -> *mut DymeshDecoder {
    let mut d = null_mut();
    let r = unsafe {
        dymesh_decoder_init(
            mem.as_mut_ptr().cast(),
            mem.len() * 8,
            VECTOR.as_ptr(),
            VECTOR.len(),
            work.as_mut_ptr(),
            work.len(),
            &mut d,
        )
    };
    assert_eq!(r, DymeshOk);
    assert_eq!(d as usize, mem.as_ptr() as usize);
    d
}

#[test]
fn header_declares_exactly_the_tested_functions() {
    let header = include_str!("../../include/dymesh.h");
    let mut declared: Vec<&str> = header
        .lines()
        // Declarations start a line: not comments, not indented, not macros.
        .filter(|l| !l.starts_with(['/', ' ', '#', '}']) && l.contains('('))
        .filter_map(|l| {
            let name_end = l.find('(')?;
            let start = l[..name_end].rfind(|c: char| !(c.is_alphanumeric() || c == '_'))? + 1;
            Some(&l[start..name_end])
        })
        .collect();
    declared.sort_unstable();
    let mut tested = vec![
        "dymesh_version",
        "dymesh_version_string",
        "dymesh_format_version",
        "dymesh_error_message",
        "dymesh_info_read",
        "dymesh_work_words",
        "dymesh_decoder_size",
        "dymesh_decoder_align",
        "dymesh_decoder_init",
        "dymesh_decoder_deinit",
        "dymesh_decoder_info",
        "dymesh_decoder_cluster_basis_size",
        "dymesh_decoder_group",
        "dymesh_decoder_triangles",
        "dymesh_decoder_frame",
        "dymesh_decoder_frame_lod",
        "dymesh_decoder_frame_f32",
        "dymesh_decoder_frame_f32_lod",
        "dymesh_decoder_seek",
        "dymesh_bytes_to_open",
        "dymesh_info_read_prefix",
        "dymesh_decoder_init_prefix",
        "dymesh_decoder_feed",
        "dymesh_decoder_arrival",
        "dymesh_decoder_finish",
    ];
    tested.sort_unstable();
    assert_eq!(declared, tested);
}

#[test]
fn versions_and_sizes() {
    assert_eq!(dymesh_version(), 0x0000_0300); // 0.3.0
    let s = unsafe { CStr::from_ptr(dymesh_version_string()) };
    assert_eq!(s.to_str().unwrap(), env!("CARGO_PKG_VERSION"));
    assert_eq!(dymesh_format_version(), 7);
    assert!(dymesh_decoder_size() <= DYMESH_DECODER_MAX_SIZE);
    assert!(dymesh_decoder_align() <= DYMESH_DECODER_MAX_ALIGN);
    assert!(dymesh_decoder_align().is_power_of_two());
}

/// The header's version macros are the crates' versions, and the header
/// defines them.
#[test]
fn version_macros_match_the_crates() {
    let num = |s: &str| s.parse::<u32>().unwrap();
    assert_eq!(DYMESH_VERSION_MAJOR, num(env!("CARGO_PKG_VERSION_MAJOR")));
    assert_eq!(DYMESH_VERSION_MINOR, num(env!("CARGO_PKG_VERSION_MINOR")));
    assert_eq!(DYMESH_VERSION_PATCH, num(env!("CARGO_PKG_VERSION_PATCH")));
    assert_eq!(
        DYMESH_FORMAT_VERSION,
        u32::from(dymesh_decoder::FORMAT_VERSION)
    );
    let packed = DYMESH_VERSION_MAJOR << 16 | DYMESH_VERSION_MINOR << 8 | DYMESH_VERSION_PATCH;
    assert_eq!(dymesh_version(), packed);
    assert_eq!(dymesh_format_version(), DYMESH_FORMAT_VERSION);
    let header = include_str!("../../include/dymesh.h");
    for (name, value) in [
        ("DYMESH_VERSION_MAJOR", DYMESH_VERSION_MAJOR),
        ("DYMESH_VERSION_MINOR", DYMESH_VERSION_MINOR),
        ("DYMESH_VERSION_PATCH", DYMESH_VERSION_PATCH),
        ("DYMESH_FORMAT_VERSION", DYMESH_FORMAT_VERSION),
    ] {
        let line = format!("#define {name} {value}\n");
        assert!(header.contains(&line), "include/dymesh.h lacks {line:?}");
    }
}

#[test]
fn error_message_copies_truncates_and_tells_the_length() {
    let full = DymeshNullPointer.message();
    let code = DymeshNullPointer as u32;
    // NULL buffer: only the length (NUL included).
    assert_eq!(
        unsafe { dymesh_error_message(code, null_mut(), 100) },
        full.len() + 1
    );
    // Exact fit.
    let mut buf = vec![0x55 as std::ffi::c_char; full.len() + 1];
    let n = unsafe { dymesh_error_message(code, buf.as_mut_ptr(), buf.len()) };
    assert_eq!(n, buf.len());
    let got = unsafe { CStr::from_ptr(buf.as_ptr()) };
    assert_eq!(got.to_str().unwrap(), full);
    // Too small: cut, NUL-terminated, and the return value is larger than the buffer.
    let mut small = [0x55 as std::ffi::c_char; 8];
    let n = unsafe { dymesh_error_message(code, small.as_mut_ptr(), small.len()) };
    assert!(n > small.len());
    let got = unsafe { CStr::from_ptr(small.as_ptr()) };
    assert_eq!(got.to_str().unwrap(), &full[..7]);
    // Zero length: nothing written.
    let mut one = [0x55 as std::ffi::c_char; 1];
    unsafe { dymesh_error_message(code, one.as_mut_ptr(), 0) };
    assert_eq!(one[0], 0x55);
    // Unknown codes have a message too; every code has its own.
    let mut buf = [0 as std::ffi::c_char; 128];
    unsafe { dymesh_error_message(12345, buf.as_mut_ptr(), buf.len()) };
    let unknown = unsafe { CStr::from_ptr(buf.as_ptr()) }.to_owned();
    assert_eq!(unknown.to_str().unwrap(), "unknown dymesh result code");
    for r in DymeshResult::all() {
        unsafe { dymesh_error_message(*r as u32, buf.as_mut_ptr(), buf.len()) };
        let m = unsafe { CStr::from_ptr(buf.as_ptr()) };
        assert_eq!(m.to_str().unwrap(), r.message());
        assert_ne!(m.to_owned(), unknown);
    }
}

#[test]
fn info_read_and_work_words() {
    let mut info = DymeshInfo::default();
    let mut words = 0usize;
    unsafe {
        assert_eq!(dymesh_info_read(null(), 100, &mut info), DymeshNullPointer);
        assert_eq!(
            dymesh_info_read(VECTOR.as_ptr(), VECTOR.len(), null_mut()),
            DymeshNullPointer
        );
        assert_eq!(
            dymesh_info_read(VECTOR.as_ptr(), 10, &mut info),
            DymeshTruncated
        );
        assert_eq!(
            dymesh_info_read(VECTOR.as_ptr(), VECTOR.len() - 1, &mut info),
            DymeshTruncated
        );
        assert_eq!(
            dymesh_info_read(b"NOPE and more".as_ptr(), 13, &mut info),
            DymeshBadMagic
        );
        assert_eq!(
            dymesh_work_words(null(), 100, &mut words),
            DymeshNullPointer
        );
        assert_eq!(
            dymesh_work_words(VECTOR.as_ptr(), VECTOR.len(), null_mut()),
            DymeshNullPointer
        );
        assert_eq!(
            dymesh_work_words(VECTOR.as_ptr(), 3, &mut words),
            DymeshTruncated
        );
        assert_eq!(
            dymesh_work_words(VECTOR.as_ptr(), VECTOR.len(), &mut words),
            DymeshOk
        );
    }
    let info = self::info();
    assert_eq!(info.work_words, words as u64);
    assert_eq!(info.work_bytes, 4 * words as u64);
    assert_eq!(info.file_size, VECTOR.len() as u64);
    assert_eq!(info.version, 7);
    assert!(info.cluster_count > 1);
    assert_eq!(info.keeps_order, 1);
    assert_eq!(&info.chunk_tags[0].to_le_bytes(), b"CONN");
    // A manifold, indexed file without groups or time: format 2's header of
    // 72 bytes, six chunk entries and the CRC.
    assert_eq!(
        info.chunk_sizes.iter().map(|&s| u64::from(s)).sum::<u64>() + 72 + 6 * 12 + 4,
        info.file_size
    );
}

/// `dymesh_decoder_group`: the groups of a file with a group table, in
/// order and covering every vertex and triangle; one unnamed group for a
/// file without one; and the caller's mistakes.
#[test]
fn groups() {
    const GROUPED: &[u8] = include_bytes!("../../tests/vectors/parts-groups-24fps.dym");
    for (file, named) in [(GROUPED, true), (VECTOR, false)] {
        let mut info = DymeshInfo::default();
        assert_eq!(
            unsafe { dymesh_info_read(file.as_ptr(), file.len(), &mut info) },
            DymeshOk
        );
        let mut mem = handle_mem();
        let mut work = vec![0i32; info.work_words as usize];
        let mut d = null_mut();
        unsafe {
            assert_eq!(
                dymesh_decoder_init(
                    mem.as_mut_ptr().cast(),
                    mem.len() * 8,
                    file.as_ptr(),
                    file.len(),
                    work.as_mut_ptr(),
                    work.len(),
                    &mut d,
                ),
                DymeshOk
            );
            let (mut vertices, mut triangles) = (0, 0);
            for i in 0..info.group_count {
                let mut g = std::mem::MaybeUninit::<DymeshGroup>::uninit();
                assert_eq!(dymesh_decoder_group(d, i, g.as_mut_ptr()), DymeshOk);
                let g = g.assume_init();
                assert_eq!((g.first_vertex, g.first_triangle), (vertices, triangles));
                vertices += g.vertex_count;
                triangles += g.triangle_count;
                let name = std::slice::from_raw_parts(g.name.cast::<u8>(), g.name_len);
                assert!(std::str::from_utf8(name).is_ok());
                assert_eq!(!name.is_empty(), named, "group {i}");
            }
            assert_eq!(
                (vertices, triangles),
                (info.vertex_count, info.triangle_count)
            );
            assert_eq!(named, info.group_count > 1);
            let mut g = std::mem::MaybeUninit::<DymeshGroup>::uninit();
            assert_eq!(
                dymesh_decoder_group(d, info.group_count, g.as_mut_ptr()),
                DymeshOutOfRange
            );
            assert_eq!(dymesh_decoder_group(d, 0, null_mut()), DymeshNullPointer);
            assert_eq!(
                dymesh_decoder_group(null(), 0, g.as_mut_ptr()),
                DymeshNullPointer
            );
            assert_eq!(dymesh_decoder_deinit(d), DymeshOk);
            assert_eq!(
                dymesh_decoder_group(d, 0, g.as_mut_ptr()),
                DymeshNotInitialised
            );
        }
    }
}

#[test]
fn init_rejects_bad_arguments() {
    let info = info();
    let mut mem = handle_mem();
    let mut work = vec![0i32; info.work_words as usize];
    let m = mem.as_mut_ptr().cast::<core::ffi::c_void>();
    let size = mem.len() * 8;
    let (f, fl) = (VECTOR.as_ptr(), VECTOR.len());
    let (w, wl) = (work.as_mut_ptr(), work.len());
    let mut d: *mut DymeshDecoder = std::ptr::dangling_mut();
    unsafe {
        assert_eq!(
            dymesh_decoder_init(m, size, f, fl, w, wl, null_mut()),
            DymeshNullPointer
        );
        let cases: [(
            DymeshResult,
            *mut core::ffi::c_void,
            usize,
            *const u8,
            *mut i32,
            usize,
        ); 7] = [
            (DymeshNullPointer, null_mut(), size, f, w, wl),
            (DymeshBufferTooSmall, m, dymesh_decoder_size() - 1, f, w, wl),
            (
                DymeshMisaligned,
                m.cast::<u8>().add(1).cast(),
                size - 1,
                f,
                w,
                wl,
            ),
            (DymeshNullPointer, m, size, null(), w, wl),
            (DymeshNullPointer, m, size, f, null_mut(), wl),
            (
                DymeshMisaligned,
                m,
                size,
                f,
                w.cast::<u8>().add(2).cast(),
                wl - 1,
            ),
            (DymeshWorkTooSmall, m, size, f, w, wl - 1),
        ];
        for (i, (expected, m2, s2, f2, w2, wl2)) in cases.iter().enumerate() {
            d = std::ptr::dangling_mut();
            let r = dymesh_decoder_init(*m2, *s2, *f2, fl, *w2, *wl2, &mut d);
            assert_eq!(r, *expected, "case {}", i);
            assert!(
                d.is_null(),
                "case {}: out_decoder must be NULL on failure",
                i
            );
        }
        // A failed init leaves the storage uninitialised.
        let h = m.cast::<DymeshDecoder>();
        let mut basis = 0u32;
        assert_eq!(
            dymesh_decoder_cluster_basis_size(h, 0, &mut basis),
            DymeshNotInitialised
        );
        // Bad data: a flipped byte in the last chunk fails its CRC.
        let mut bad = VECTOR.to_vec();
        *bad.last_mut().unwrap() ^= 0x40;
        assert_eq!(
            dymesh_decoder_init(m, size, bad.as_ptr(), bad.len(), w, wl, &mut d),
            DymeshChecksumMismatch
        );
        assert!(d.is_null());
        assert_eq!(
            dymesh_decoder_init(m, size, f, fl - 1, w, wl, &mut d),
            DymeshTruncated
        );
        assert_eq!(dymesh_decoder_init(m, size, f, fl, w, wl, &mut d), DymeshOk);
        assert_eq!(d.cast::<core::ffi::c_void>(), m);
    }
}

#[test]
fn calls_on_a_handle_check_their_arguments() {
    let info = info();
    let mut mem = handle_mem();
    let mut work = vec![0i32; info.work_words as usize];
    let d = start(&mut mem, &mut work);
    let (v, t) = (
        3 * info.vertex_count as usize,
        3 * info.triangle_count as usize,
    );
    let mut tri = vec![0u32; t + 1];
    let mut grid = vec![0i32; v + 1];
    let mut pos = vec![0f32; v + 1];
    let mut zeroed = handle_mem();
    let uninit = zeroed.as_mut_ptr().cast::<DymeshDecoder>();
    let last = info.frame_count - 1;
    unsafe {
        // dymesh_decoder_info
        let mut i2 = DymeshInfo::default();
        assert_eq!(dymesh_decoder_info(null(), &mut i2), DymeshNullPointer);
        assert_eq!(dymesh_decoder_info(d, null_mut()), DymeshNullPointer);
        assert_eq!(dymesh_decoder_info(uninit, &mut i2), DymeshNotInitialised);
        assert_eq!(dymesh_decoder_info(d, &mut i2), DymeshOk);
        assert_eq!(i2, info);

        // dymesh_decoder_cluster_basis_size
        let mut n = 0u32;
        assert_eq!(
            dymesh_decoder_cluster_basis_size(null(), 0, &mut n),
            DymeshNullPointer
        );
        assert_eq!(
            dymesh_decoder_cluster_basis_size(d, 0, null_mut()),
            DymeshNullPointer
        );
        assert_eq!(
            dymesh_decoder_cluster_basis_size(uninit, 0, &mut n),
            DymeshNotInitialised
        );
        assert_eq!(
            dymesh_decoder_cluster_basis_size(d, info.cluster_count, &mut n),
            DymeshOutOfRange
        );
        let mut total = 0;
        for c in 0..info.cluster_count {
            assert_eq!(dymesh_decoder_cluster_basis_size(d, c, &mut n), DymeshOk);
            assert!(n <= info.max_basis);
            total += n;
        }
        assert_eq!(total, info.basis_total);

        // dymesh_decoder_triangles
        let tp = tri.as_mut_ptr();
        assert_eq!(
            dymesh_decoder_triangles(null_mut(), tp, t),
            DymeshNullPointer
        );
        assert_eq!(
            dymesh_decoder_triangles(d, null_mut(), t),
            DymeshNullPointer
        );
        assert_eq!(
            dymesh_decoder_triangles(uninit, tp, t),
            DymeshNotInitialised
        );
        assert_eq!(dymesh_decoder_triangles(d, tp, t - 1), DymeshOutputTooSmall);
        assert_eq!(dymesh_decoder_triangles(d, tp, 0), DymeshOutputTooSmall);
        assert_eq!(
            dymesh_decoder_triangles(d, tp.cast::<u8>().add(1).cast(), t),
            DymeshMisaligned
        );
        assert_eq!(dymesh_decoder_triangles(d, tp, t), DymeshOk);
        assert!(tri[..t].iter().all(|&i| i < info.vertex_count));
    }
    // The four frame functions, int32 and float, full and level of detail.
    type Frame<T> = unsafe extern "C" fn(*const DymeshDecoder, u32, *mut T, usize) -> DymeshResult;
    unsafe extern "C" fn grid_lod1(
        d: *const DymeshDecoder,
        f: u32,
        o: *mut i32,
        n: usize,
    ) -> DymeshResult {
        dymesh_decoder_frame_lod(d, f, 1, o, n)
    }
    unsafe extern "C" fn f32_lod1(
        d: *const DymeshDecoder,
        f: u32,
        o: *mut f32,
        n: usize,
    ) -> DymeshResult {
        dymesh_decoder_frame_f32_lod(d, f, 1, o, n)
    }
    fn check<T>(
        name: &str,
        call: Frame<T>,
        d: *const DymeshDecoder,
        uninit: *const DymeshDecoder,
        out: &mut [T],
        v: usize,
        frames: u32,
    ) {
        let o = out.as_mut_ptr();
        unsafe {
            assert_eq!(call(null(), 0, o, v), DymeshNullPointer, "{}", name);
            assert_eq!(call(d, 0, null_mut(), v), DymeshNullPointer, "{}", name);
            assert_eq!(call(uninit, 0, o, v), DymeshNotInitialised, "{}", name);
            assert_eq!(call(d, 0, o, v - 1), DymeshOutputTooSmall, "{}", name);
            assert_eq!(call(d, 0, o, 2), DymeshOutputTooSmall, "{}", name);
            assert_eq!(call(d, frames, o, v), DymeshFrameOutOfRange, "{}", name);
            assert_eq!(call(d, u32::MAX, o, v), DymeshFrameOutOfRange, "{}", name);
            assert_eq!(
                call(d, 0, o.cast::<u8>().add(1).cast(), v),
                DymeshMisaligned,
                "{}",
                name
            );
            assert_eq!(call(d, frames - 1, o, v), DymeshOk, "{}", name);
            assert_eq!(call(d, 0, o, v + 1), DymeshOk, "{}", name);
        }
    }
    check(
        "frame",
        dymesh_decoder_frame,
        d,
        uninit,
        &mut grid,
        v,
        info.frame_count,
    );
    check(
        "frame_lod",
        grid_lod1,
        d,
        uninit,
        &mut grid,
        v,
        info.frame_count,
    );
    check(
        "frame_f32",
        dymesh_decoder_frame_f32,
        d,
        uninit,
        &mut pos,
        v,
        info.frame_count,
    );
    check(
        "frame_f32_lod",
        f32_lod1,
        d,
        uninit,
        &mut pos,
        v,
        info.frame_count,
    );

    // Floats are origin + step * grid, and a full level of detail is the frame.
    let mut full = vec![0i32; v];
    let mut lod = vec![0i32; v];
    unsafe {
        assert_eq!(
            dymesh_decoder_frame(d, last, full.as_mut_ptr(), v),
            DymeshOk
        );
        assert_eq!(
            dymesh_decoder_frame_lod(d, last, info.max_basis, lod.as_mut_ptr(), v),
            DymeshOk
        );
        assert_eq!(full, lod);
        assert_eq!(
            dymesh_decoder_frame_f32(d, last, pos.as_mut_ptr(), v),
            DymeshOk
        );
    }
    for (k, (&g, &p)) in full.iter().zip(&pos).enumerate() {
        assert_eq!(p, info.grid_origin[k % 3] + info.grid_step * g as f32);
    }

    // dymesh_decoder_deinit
    unsafe {
        assert_eq!(dymesh_decoder_deinit(null_mut()), DymeshNullPointer);
        assert_eq!(dymesh_decoder_deinit(uninit), DymeshNotInitialised);
        assert_eq!(dymesh_decoder_deinit(d), DymeshOk);
        assert_eq!(dymesh_decoder_deinit(d), DymeshNotInitialised);
        assert_eq!(
            dymesh_decoder_frame(d, 0, grid.as_mut_ptr(), v),
            DymeshNotInitialised
        );
        assert_eq!(
            dymesh_decoder_triangles(d, tri.as_mut_ptr(), t),
            DymeshNotInitialised
        );
    }
}

/// Finding (the decoder's hand-made vector `points.dym`, through the C++
/// cross harness): a file without triangles could not give its triangles
/// into an empty array. A C++ `std::vector` of no elements has a NULL
/// `data()`, and `dymesh_decoder_triangles(d, NULL, 0)` was
/// `DYMESH_NULL_POINTER` for a valid file. An empty output array may be
/// NULL: nothing to write is `DYMESH_OK`, something to write is
/// `DYMESH_OUTPUT_TOO_SMALL`, as for any array too small.
#[test]
fn a_file_without_triangles_takes_an_empty_null_triangle_array() {
    const POINTS: &[u8] = include_bytes!("../../decoder/tests/vectors/points.dym");
    let mut info = DymeshInfo::default();
    let mut mem = handle_mem();
    unsafe {
        assert_eq!(
            dymesh_info_read(POINTS.as_ptr(), POINTS.len(), &mut info),
            DymeshOk
        );
        assert_eq!(info.triangle_count, 0);
        let mut work = vec![0i32; info.work_words as usize];
        let mut d = null_mut();
        assert_eq!(
            dymesh_decoder_init(
                mem.as_mut_ptr().cast(),
                mem.len() * 8,
                POINTS.as_ptr(),
                POINTS.len(),
                work.as_mut_ptr(),
                work.len(),
                &mut d,
            ),
            DymeshOk
        );
        assert_eq!(dymesh_decoder_triangles(d, null_mut(), 0), DymeshOk);
        let mut none = [0u32; 0];
        assert_eq!(dymesh_decoder_triangles(d, none.as_mut_ptr(), 0), DymeshOk);
        // Frames always have vertices to write.
        assert_eq!(
            dymesh_decoder_frame(d, 0, null_mut(), 0),
            DymeshOutputTooSmall
        );
        assert_eq!(dymesh_decoder_deinit(d), DymeshOk);
    }
    // A file with triangles: an empty array is too small, NULL or not.
    let mut mem = handle_mem();
    let mut work = vec![0i32; info_words()];
    let d = start(&mut mem, &mut work);
    unsafe {
        assert_eq!(
            dymesh_decoder_triangles(d, null_mut(), 0),
            DymeshOutputTooSmall
        );
        assert_eq!(dymesh_decoder_deinit(d), DymeshOk);
    }
}

fn info_words() -> usize {
    info().work_words as usize
}

/// Format 5: a file of three temporal segments decodes every frame once
/// `dymesh_decoder_seek` has loaded its segment; a frame of another
/// segment is `DYMESH_SEGMENT_NOT_LOADED`, and a bad handle or frame is
/// refused.
#[test]
fn seek_loads_the_segment_of_a_frame() {
    const SEGMENTED: &[u8] = include_bytes!("../../tests/vectors/tube-cube-segments3.dym");
    let mut info = DymeshInfo::default();
    let r = unsafe { dymesh_info_read(SEGMENTED.as_ptr(), SEGMENTED.len(), &mut info) };
    assert_eq!(r, DymeshOk);
    assert_eq!(
        (info.segment_count, info.segment_frames, info.frame_count),
        (3, 12, 36)
    );
    let mut mem = handle_mem();
    let mut work = vec![0i32; info.work_words as usize];
    let mut d = null_mut();
    let r = unsafe {
        dymesh_decoder_init(
            mem.as_mut_ptr().cast(),
            mem.len() * 8,
            SEGMENTED.as_ptr(),
            SEGMENTED.len(),
            work.as_mut_ptr(),
            work.len(),
            &mut d,
        )
    };
    assert_eq!(r, DymeshOk);
    let n = 3 * info.vertex_count as usize;
    let mut out = vec![0i32; n];
    assert_eq!(
        unsafe { dymesh_decoder_frame(d, 11, out.as_mut_ptr(), n) },
        DymeshOk
    );
    assert_eq!(
        unsafe { dymesh_decoder_frame(d, 12, out.as_mut_ptr(), n) },
        DymeshSegmentNotLoaded
    );
    for f in [12u32, 35, 0, 24] {
        assert_eq!(unsafe { dymesh_decoder_seek(d, f) }, DymeshOk);
        assert_eq!(
            unsafe { dymesh_decoder_frame(d, f, out.as_mut_ptr(), n) },
            DymeshOk
        );
    }
    assert_eq!(unsafe { dymesh_decoder_seek(d, 36) }, DymeshFrameOutOfRange);
    assert_eq!(
        unsafe { dymesh_decoder_seek(null_mut(), 0) },
        DymeshNullPointer
    );
    assert_eq!(unsafe { dymesh_decoder_deinit(d) }, DymeshOk);
    assert_eq!(unsafe { dymesh_decoder_seek(d, 0) }, DymeshNotInitialised);
}

/// Progressive decoding through the C ABI: the three-segment vector fed in
/// pieces into a buffer that moves (a new copy each time), every frame
/// decoding once its segment has arrived, bit for bit as from the whole
/// file, `DYMESH_SEGMENT_NOT_ARRIVED` before; shorter or other bytes are
/// `DYMESH_STREAM_CHANGED`, the end of a short stream `DYMESH_TRUNCATED`.
#[test]
fn a_stream_fed_in_pieces() {
    const SEGMENTED: &[u8] = include_bytes!("../../tests/vectors/tube-cube-segments3.dym");
    let mut need = 0usize;
    assert_eq!(
        unsafe { dymesh_bytes_to_open(null(), 0, &mut need) },
        DymeshOk
    );
    assert_eq!(need, 8);
    let mut len = 0;
    while len < need {
        len = need;
        let r = unsafe { dymesh_bytes_to_open(SEGMENTED.as_ptr(), len, &mut need) };
        assert_eq!(r, DymeshOk);
    }
    assert_eq!(
        unsafe { dymesh_bytes_to_open(b"DX".as_ptr(), 2, &mut need) },
        DymeshBadMagic
    );
    let mut info = DymeshInfo::default();
    let r = unsafe { dymesh_info_read_prefix(SEGMENTED.as_ptr(), len - 1, &mut info) };
    assert_eq!(r, DymeshTruncated);
    let r = unsafe { dymesh_info_read_prefix(SEGMENTED.as_ptr(), len, &mut info) };
    assert_eq!(r, DymeshOk);
    assert_eq!(info.file_size, SEGMENTED.len() as u64);
    // The whole file's frames.
    let n = 3 * info.vertex_count as usize;
    let mut work = vec![0i32; info.work_words as usize];
    let mut mem = handle_mem();
    let mut whole = Vec::new();
    {
        let mut d = null_mut();
        let r = unsafe {
            dymesh_decoder_init(
                mem.as_mut_ptr().cast(),
                mem.len() * 8,
                SEGMENTED.as_ptr(),
                SEGMENTED.len(),
                work.as_mut_ptr(),
                work.len(),
                &mut d,
            )
        };
        assert_eq!(r, DymeshOk);
        for f in 0..info.frame_count {
            let mut out = vec![0i32; n];
            assert_eq!(unsafe { dymesh_decoder_seek(d, f) }, DymeshOk);
            assert_eq!(
                unsafe { dymesh_decoder_frame(d, f, out.as_mut_ptr(), n) },
                DymeshOk
            );
            whole.push(out);
        }
        assert_eq!(unsafe { dymesh_decoder_deinit(d) }, DymeshOk);
    }
    let mut buffer = SEGMENTED[..len].to_vec();
    let mut d = null_mut();
    let r = unsafe {
        dymesh_decoder_init_prefix(
            mem.as_mut_ptr().cast(),
            mem.len() * 8,
            buffer.as_ptr(),
            buffer.len(),
            work.as_mut_ptr(),
            work.len(),
            &mut d,
        )
    };
    assert_eq!(r, DymeshOk);
    let mut arrival = DymeshArrival::default();
    assert_eq!(unsafe { dymesh_decoder_arrival(d, &mut arrival) }, DymeshOk);
    assert_eq!(
        (arrival.segments, arrival.frames, arrival.complete),
        (0, 0, 0)
    );
    assert_eq!(unsafe { dymesh_decoder_finish(d) }, DymeshTruncated);
    let mut out = vec![0i32; n];
    assert_eq!(
        unsafe { dymesh_decoder_frame(d, 0, out.as_mut_ptr(), n) },
        DymeshSegmentNotArrived
    );
    while len < SEGMENTED.len() {
        len = (len + 500).min(SEGMENTED.len());
        // A new buffer each time, as a realloc may give.
        let next = SEGMENTED[..len].to_vec();
        let r = unsafe { dymesh_decoder_feed(d, next.as_ptr(), next.len(), &mut arrival) };
        assert_eq!(r, DymeshOk);
        buffer = next;
        assert_eq!(arrival.held, len as u64);
        for f in 0..info.frame_count {
            let seek = unsafe { dymesh_decoder_seek(d, f) };
            let frame = unsafe { dymesh_decoder_frame(d, f, out.as_mut_ptr(), n) };
            if f < arrival.frames {
                assert_eq!((seek, frame), (DymeshOk, DymeshOk), "frame {f} at {len}");
                assert_eq!(out, whole[f as usize]);
            } else {
                assert_eq!(seek, DymeshSegmentNotArrived, "frame {f} at {len}");
                assert_eq!(frame, DymeshSegmentNotArrived);
            }
        }
    }
    assert_eq!(arrival.complete, 1);
    assert_eq!(unsafe { dymesh_decoder_finish(d) }, DymeshOk);
    let r = unsafe { dymesh_decoder_feed(d, buffer.as_ptr(), buffer.len() - 1, null_mut()) };
    assert_eq!(r, DymeshStreamChanged);
    let mut other = buffer.clone();
    other[12] ^= 1;
    let r = unsafe { dymesh_decoder_feed(d, other.as_ptr(), other.len(), null_mut()) };
    assert_eq!(r, DymeshStreamChanged);
    other = buffer.clone();
    other.push(0);
    let r = unsafe { dymesh_decoder_feed(d, other.as_ptr(), other.len(), null_mut()) };
    assert_eq!(r, DymeshTrailingBytes);
    let r = unsafe { dymesh_decoder_feed(d, null(), 0, null_mut()) };
    assert_eq!(r, DymeshNullPointer);
    assert_eq!(
        unsafe { dymesh_decoder_arrival(d, null_mut()) },
        DymeshNullPointer
    );
    assert_eq!(unsafe { dymesh_decoder_deinit(d) }, DymeshOk);
    let r = unsafe { dymesh_decoder_feed(d, buffer.as_ptr(), buffer.len(), null_mut()) };
    assert_eq!(r, DymeshNotInitialised);
    assert_eq!(unsafe { dymesh_decoder_finish(d) }, DymeshNotInitialised);
}
