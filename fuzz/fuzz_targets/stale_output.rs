//! No stale output: decoding into working memory and output buffers
//! pre-filled with two different sentinels must give identical results
//! (the same error, or the same triangles and frames), and a successful call
//! must leave the buffer beyond what it needs untouched. Also: frames decode
//! the same before and after `triangles()` (which reuses the scratch part of
//! the working memory), and in any order.
//!
//! Input: `[components, frame selector, file...]`; a file starting with
//! "DYMS" is resealed (`dymesh_fuzz::reseal`) so that mutations reach the
//! chunk decoders.
#![no_main]

use dymesh_decoder::{Decoder, Info};
use dymesh_fuzz::{frames_to_decode, reseal, MAX_WORK_WORDS};
use libfuzzer_sys::fuzz_target;

/// Slack after each output buffer, which must stay as it was.
const SLACK: usize = 3;

fuzz_target!(|data: &[u8]| {
    if data.len() < 2 {
        return;
    }
    let components = match data[0] {
        255 => u32::MAX,
        c => u32::from(c % 8),
    };
    let selector = data[1];
    let file = if data[2..].starts_with(b"DYMS") {
        reseal(&data[2..])
    } else {
        data[2..].to_vec()
    };
    let Ok(info) = Info::parse(&file) else {
        return;
    };
    if info.work_words() > MAX_WORK_WORDS {
        return;
    }
    let words = info.work_words();
    let mut work_a = vec![0i32; words];
    let mut work_b = vec![0x5A5A_5A5Ai32; words + SLACK];
    let a = Decoder::new(&file, &mut work_a);
    let b = Decoder::new(&file, &mut work_b);
    let (mut a, mut b) = match (a, b) {
        (Ok(a), Ok(b)) => (a, b),
        (Err(ea), Err(eb)) => {
            assert_eq!(ea, eb, "setup errors differ with different working memory");
            return;
        }
        (a, b) => panic!(
            "setup depends on the working memory's old contents: {:?} vs {:?}",
            a.err(),
            b.err()
        ),
    };
    let v = info.vertex_count as usize;
    let frames = frames_to_decode(&info);
    // The frame to decode twice around the triangles.
    let probe = frames[selector as usize % frames.len()];

    let frame_pair = |a: &Decoder, b: &Decoder, f: u32| -> Option<Vec<[i32; 3]>> {
        let mut out_a = vec![[0i32; 3]; v + SLACK];
        let mut out_b = vec![[i32::MIN; 3]; v + SLACK];
        let ra = a.decode_frame_lod(f, components, &mut out_a);
        let rb = b.decode_frame_lod(f, components, &mut out_b[..v + (f as usize % 2) * SLACK]);
        assert_eq!(ra, rb, "frame {f}: results differ");
        ra.ok()?;
        assert_eq!(out_a[..v], out_b[..v], "frame {f}: stale output");
        assert!(
            out_a[v..].iter().all(|p| *p == [0; 3]),
            "frame {f}: wrote past the frame"
        );
        assert!(
            out_b[v..].iter().all(|p| *p == [i32::MIN; 3]),
            "frame {f}: wrote past the frame"
        );
        let mut fa = vec![[0f32; 3]; v + SLACK];
        let mut fb = vec![[f32::NAN; 3]; v + SLACK];
        let ra = a.decode_frame_f32_lod(f, components, &mut fa);
        let rb = b.decode_frame_f32_lod(f, components, &mut fb);
        assert_eq!(ra, rb, "frame {f}: f32 results differ");
        let bits =
            |p: &[[f32; 3]]| -> Vec<[u32; 3]> { p.iter().map(|x| x.map(f32::to_bits)).collect() };
        assert_eq!(
            bits(&fa[..v]),
            bits(&fb[..v]),
            "frame {f}: stale f32 output"
        );
        assert!(
            fa[v..].iter().all(|p| *p == [0.0; 3]),
            "frame {f}: wrote past the frame"
        );
        assert!(
            fb[v..].iter().all(|p| p.iter().all(|x| x.is_nan())),
            "frame {f}: wrote past"
        );
        Some(out_a[..v].to_vec())
    };

    let before = frame_pair(&a, &b, probe);

    let t = info.triangle_count as usize;
    let mut tri_a = vec![[0u32; 3]; t + SLACK];
    let mut tri_b = vec![[u32::MAX; 3]; t + SLACK];
    let ra = a.triangles(&mut tri_a);
    let rb = b.triangles(&mut tri_b);
    assert_eq!(ra, rb, "triangle results differ");
    if ra.is_ok() {
        assert_eq!(tri_a[..t], tri_b[..t], "stale triangles");
        assert!(
            tri_a[t..].iter().all(|x| *x == [0; 3]),
            "wrote past the triangles"
        );
        assert!(
            tri_b[t..].iter().all(|x| *x == [u32::MAX; 3]),
            "wrote past the triangles"
        );
        // A second call gives the same triangles.
        let mut again = vec![[7u32; 3]; t];
        a.triangles(&mut again).expect("triangles decode twice");
        assert_eq!(again[..], tri_a[..t], "triangles differ on a second call");
    }

    // Every frame, in reverse order, then the probe again: the same as before
    // the triangles.
    for &f in frames.iter().rev() {
        frame_pair(&a, &b, f);
    }
    let after = frame_pair(&a, &b, probe);
    assert_eq!(before, after, "frame {probe} changed after triangles()");
});
