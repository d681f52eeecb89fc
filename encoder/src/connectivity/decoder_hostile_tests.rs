//! Tests of the *decoder's* connectivity coding against hostile input:
//! corrupted and truncated streams, hostile border walks, scratch and count
//! checks, and its build with the decoder's toolchain floor. They live here
//! only because they build their streams with the encoder; they are to move
//! to `decoder/tests/` (with the encoder-made streams as committed bytes).

use super::encode::encode;
use super::tests::{
    combine, decode_all, double_torus, grid, tetrahedron, torus, torus_with_holes, Collect, Lcg,
};
use crate::bitstream::range::RangeEncoder;
use dymesh_decoder::codec::connectivity::{
    decode, walk_budget, ConnectivityModels, Offset, SYMBOL_C, SYMBOL_M, SYMBOL_S,
};
use dymesh_decoder::codec::format::Chunk;
use dymesh_decoder::codec::format::{scratch_words, ConnectivityCounts};
use dymesh_decoder::limits::{
    CONNECTIVITY_MAX_TRIANGLES as MAX_TRIANGLES, CONNECTIVITY_MAX_VERTICES as MAX_VERTICES,
};
use dymesh_decoder::Error;

// ---------- decoder robustness ----------

/// Decodes hostile bytes: an error, or a result with exactly the counts.
fn decode_hostile(bytes: &[u8], counts: &ConnectivityCounts) {
    let mut scratch = vec![0i32; scratch_words(counts).unwrap()];
    let mut sink = Collect::default();
    if decode(bytes, counts, &mut scratch, &mut sink).is_ok() {
        assert_eq!(sink.predictions.len(), counts.vertex_count as usize);
        assert_eq!(sink.triangles.len(), counts.triangle_count as usize);
        for t in &sink.triangles {
            assert!(t.iter().all(|&x| x < counts.vertex_count));
        }
    }
}

#[test]
fn connectivity_decoder_survives_corruption() {
    let meshes = [
        torus(),
        grid(5, 4, false, false),
        combine(&[tetrahedron(), torus_with_holes(), (2, vec![])]),
        double_torus(),
    ];
    let mut rng = Lcg(99);
    for mesh in &meshes {
        let e = encode(mesh.0, &mesh.1).unwrap();
        for cut in 0..e.bytes.len() {
            decode_hostile(&e.bytes[..cut], &e.counts);
            assert!(
                decode_all(&e.bytes[..cut], &e.counts).is_err(),
                "truncation at {} accepted",
                cut
            );
        }
        let mut longer = e.bytes.clone();
        longer.push(0);
        assert!(decode_all(&longer, &e.counts).is_err());
        for bit in 0..e.bytes.len() * 8 {
            let mut b = e.bytes.clone();
            b[bit / 8] ^= 1 << (bit % 8);
            decode_hostile(&b, &e.counts);
        }
        for _ in 0..200 {
            let n = rng.below(2 * e.bytes.len() + 8);
            let b: Vec<u8> = (0..n)
                .map(|i| if i == 0 { 0 } else { rng.next() as u8 })
                .collect();
            decode_hostile(&b, &e.counts);
        }
        // Wrong counts.
        let mut c = e.counts;
        c.virtual_triangle_count += 3;
        c.virtual_vertex_count += 1;
        decode_hostile(&e.bytes, &c);
        let mut c = e.counts;
        c.vertex_count += 1;
        let got = decode_all(&e.bytes, &c).unwrap();
        assert_eq!(got.predictions.len(), mesh.0 + 1);
        if e.counts.triangle_count > 1 {
            let mut c = e.counts;
            c.triangle_count -= 1;
            assert!(decode_all(&e.bytes, &c).is_err());
        }
    }
}

/// A hostile stream that alternates long splits and merges (quadratic
/// walking without a bound) is stopped by the walk budget.
#[test]
fn connectivity_decoder_bounds_hostile_walks() {
    let n = 30_000u32;
    let counts = ConnectivityCounts {
        vertex_count: n,
        triangle_count: n,
        virtual_vertex_count: 0,
        virtual_triangle_count: 0,
        border_elements: 0,
        stack_depth: 0,
    }
    .with_worst_case_scratch();
    let mut enc = RangeEncoder::new();
    let mut m = ConnectivityModels::new();
    m.start_component();
    // A plain model of the current loop (vertex ids from the gate on),
    // to pick tips that are not gate vertices.
    let mut current: Vec<u32> = vec![0, 1, 2];
    for x in 3..5003 {
        m.symbol(&mut enc, SYMBOL_C);
        m.virtual_tip(&mut enc, false);
        // x goes between the gate ends and becomes the gate.
        let mut next = vec![x];
        next.extend_from_slice(&current[1..]);
        next.push(current[0]);
        current = next;
    }
    let budget = walk_budget(&counts);
    let mut walked = 0u64;
    let mut stop_at = None;
    for pair in 0..1000u32 {
        let len = current.len();
        let mut k = len / 2;
        while current[k] == current[0] || current[k] == current[1] {
            k -= 1;
        }
        m.symbol(&mut enc, SYMBOL_S);
        m.split_offset(
            &mut enc,
            Offset {
                backward: false,
                distance: k as u32,
            },
        );
        let x = current[k];
        let mut b = vec![x];
        b.extend_from_slice(&current[1..k]);
        let mut a = vec![current[0]];
        a.extend_from_slice(&current[k..]);
        let mut j = a.len() / 2;
        while a[j] == b[0] || a[j] == b[1] {
            j -= 1;
        }
        m.symbol(&mut enc, SYMBOL_M);
        m.merge(
            &mut enc,
            0,
            Offset {
                backward: false,
                distance: j as u32,
            },
        );
        let mut merged = vec![a[j]];
        merged.extend_from_slice(&b[1..]);
        merged.push(b[0]);
        merged.extend_from_slice(&a[j..]);
        merged.extend_from_slice(&a[..j]);
        if stop_at.is_none() && walked + k as u64 > budget {
            stop_at = Some(5001 + 2 * pair);
        } else if stop_at.is_none() && walked + (k + j) as u64 > budget {
            stop_at = Some(5001 + 2 * pair + 1);
        }
        walked += (k + j) as u64;
        current = merged;
    }
    assert!(walked > 2 * budget, "{} {}", walked, budget);
    let bytes = enc.finish();
    let start = std::time::Instant::now();
    let mut scratch = vec![0i32; scratch_words(&counts).unwrap()];
    let mut sink = Collect::default();
    assert_eq!(
        decode(&bytes, &counts, &mut scratch, &mut sink),
        Err(Error::Corrupt {
            chunk: Chunk::Conn.tag()
        })
    );
    // It is the budget that stopped it.
    assert_eq!(Some(sink.triangles.len() as u32), stop_at);
    println!("hostile walks rejected in {:?}", start.elapsed());
}

#[test]
fn connectivity_decoder_checks_scratch_and_counts() {
    let e = encode(torus().0, &torus().1).unwrap();
    let words = scratch_words(&e.counts).unwrap();
    let mut scratch = vec![0i32; words - 1];
    let mut sink = Collect::default();
    assert_eq!(
        decode(&e.bytes, &e.counts, &mut scratch, &mut sink),
        Err(Error::WorkTooSmall {
            needed: words,
            given: words - 1
        })
    );
    assert!(sink.predictions.is_empty());
    // Stale scratch contents do not matter.
    let mut scratch = vec![-7i32; words + 5];
    let mut sink = Collect::default();
    decode(&e.bytes, &e.counts, &mut scratch, &mut sink).unwrap();
    assert_eq!(sink.predictions, e.predictions);
    // Implausible counts.
    let bad = [
        ConnectivityCounts {
            vertex_count: 3,
            triangle_count: 1,
            virtual_vertex_count: 1,
            virtual_triangle_count: 4,
            border_elements: 0,
            stack_depth: 0,
        },
        ConnectivityCounts {
            vertex_count: 3,
            triangle_count: 1,
            virtual_vertex_count: 2,
            virtual_triangle_count: 3,
            border_elements: 0,
            stack_depth: 0,
        },
        ConnectivityCounts {
            vertex_count: 3,
            triangle_count: 1,
            virtual_vertex_count: 0,
            virtual_triangle_count: 3,
            border_elements: 0,
            stack_depth: 0,
        },
        ConnectivityCounts {
            vertex_count: 2,
            triangle_count: 1,
            virtual_vertex_count: 0,
            virtual_triangle_count: 0,
            border_elements: 0,
            stack_depth: 0,
        },
        ConnectivityCounts {
            vertex_count: MAX_VERTICES + 1,
            triangle_count: 1,
            virtual_vertex_count: 0,
            virtual_triangle_count: 0,
            border_elements: 0,
            stack_depth: 0,
        },
        ConnectivityCounts {
            vertex_count: 3,
            triangle_count: MAX_TRIANGLES + 1,
            virtual_vertex_count: 0,
            virtual_triangle_count: 0,
            border_elements: 0,
            stack_depth: 0,
        },
    ];
    for c in &bad {
        assert_eq!(c.validate(), Err(Error::InvalidHeader), "{:?}", c);
        let mut sink = Collect::default();
        assert!(decode(&e.bytes, c, &mut [], &mut sink).is_err());
    }
    let huge = ConnectivityCounts {
        vertex_count: u32::MAX,
        triangle_count: u32::MAX,
        virtual_vertex_count: u32::MAX,
        virtual_triangle_count: u32::MAX,
        border_elements: 0,
        stack_depth: 0,
    };
    let _ = scratch_words(&huge);
}
