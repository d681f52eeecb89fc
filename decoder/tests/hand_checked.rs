//! A small file checked by hand: `vectors/tetra.dym`, a tetrahedron over
//! three frames with one cluster of two components (made by
//! `vectors/make.rs` from the values below). Every expected number here was
//! worked out by hand from FORMAT.md; none comes from a decoder.
//!
//! **Connectivity** (section 9): symbols `C R E` after the start triangle.
//! Start: vertices 0, 1, 2 (predicted None, Delta(0), Average(0, 1)),
//! triangle (0, 1, 2), loop 0 -> 1 -> 2 with the gate 0 -> 1 and opposite
//! vertex 2. `C`: both gate ends real, the virtual-tip bit 0, tip 3 with
//! Parallelogram(left 1, right 0, opposite 2), triangle (u, x, w) = (0, 3,
//! 1), loop 3 -> 1 -> 2 -> 0. `R`: tip = next(next(g)) = 2, triangle (3, 2,
//! 1), loop 3 -> 2 -> 0. `E`: tip = prev(g) = 0, triangle (3, 0, 2).
//!
//! **Model** (sections 7 and 8), rows `j = 3 f + a`, shift S = 4 (rounding
//! `2^4 / 2 = 8`):
//!
//! | frame | mean M      | basis B0 (q times step 2) | basis B1     |
//! |-------|-------------|---------------------------|--------------|
//! | 0     | 100 200 -50 | 16 0 -8                   | 3 -5 7       |
//! | 1     | 104 198 -47 | 20 4 -6                   | -2 6 1       |
//! | 2     | 110 195 -45 | 24 8 -4                   | 0 9 -16      |
//!
//! Coefficients: vertex 0 (5, -3), 1 (-2, 4), 2 (7, 0), 3 (-6, -1).
//! `g = M + ((C0 B0 + C1 B1 + 8) >> 4)`, the shift rounding down: vertex 0
//! in frame 0, x: 5 * 16 - 3 * 3 = 71, (71 + 8) >> 4 = 4, 100 + 4 = 104;
//! z: -40 - 21 = -61, (-61 + 8) >> 4 = floor(-3.31) = -4, -50 - 4 = -54.
//! Positions in space: origin (0.5, -1, 2) + 0.25 g, exact in `f32`.

use dymesh_decoder::{Decoder, Info};

const FILE: &[u8] = include_bytes!("vectors/tetra.dym");

/// CONN's triangles in its output order, each in its canonical rotation
/// (FORMAT.md 5.2, smallest corner first): (3, 2, 1) is output as (1, 3, 2)
/// and (3, 0, 2) as (0, 2, 3).
const TRIANGLES: [[u32; 3]; 4] = [[0, 1, 2], [0, 3, 1], [1, 3, 2], [0, 2, 3]];

/// Per frame, per vertex, the grid position (worked out as in the module
/// documentation).
const FRAMES: [[[i32; 3]; 4]; 3] = [
    [
        [104, 201, -54],
        [99, 199, -47],
        [107, 200, -53],
        [94, 200, -47],
    ],
    [
        [111, 198, -49],
        [101, 199, -46],
        [113, 200, -50],
        [97, 196, -45],
    ],
    [
        [118, 196, -43],
        [107, 196, -48],
        [121, 199, -47],
        [101, 191, -42],
    ],
];

/// Frames 0 and 2 with the first component only: `M + ((C0 B0 + 8) >> 4)`.
const LOD_1: [[[i32; 3]; 4]; 2] = [
    [
        [105, 200, -52],
        [98, 200, -49],
        [107, 200, -53],
        [94, 200, -47],
    ],
    [
        [118, 198, -46],
        [107, 194, -44],
        [121, 199, -47],
        [101, 192, -43],
    ],
];

const MEAN: [i32; 9] = [100, 200, -50, 104, 198, -47, 110, 195, -45];
const BASIS: [[i32; 9]; 2] = [
    [16, 0, -8, 20, 4, -6, 24, 8, -4],
    [3, -5, 7, -2, 6, 1, 0, 9, -16],
];
const COEFFICIENTS: [[i32; 2]; 4] = [[5, -3], [-2, 4], [7, 0], [-6, -1]];

fn decoder(work: &mut Vec<i32>) -> Decoder<'_> {
    let info = Info::parse(FILE).unwrap();
    *work = vec![0; info.work_words()];
    Decoder::new(FILE, work).unwrap()
}

#[test]
fn tetrahedron_header() {
    let i = Info::parse(FILE).unwrap();
    assert_eq!(
        [
            i.vertex_count,
            i.triangle_count,
            i.frame_count,
            i.cluster_count
        ],
        [4, 4, 3, 1]
    );
    assert_eq!([i.basis_total, i.coefficient_count, i.max_basis], [2, 8, 2]);
    // No holes; at most four border elements (after the C), no stack.
    let c = i.connectivity;
    assert_eq!(
        [
            c.virtual_vertex_count,
            c.virtual_triangle_count,
            c.border_elements,
            c.stack_depth
        ],
        [0, 0, 4, 0]
    );
    // Column widths (section 7): B0's q (8 0 -4 10 2 -3 12 4 -2) needs 5
    // bits (-16..=15), so does B1's (down to -16): 10 bits a row, 9 rows,
    // ceil(90 / 32) = 3 words.
    assert_eq!(i.basis_words, 3);
    assert!(!i.keeps_order());
    assert_eq!((i.grid_origin, i.grid_step), ([0.5, -1.0, 2.0], 0.25));
}

#[test]
fn tetrahedron_triangles() {
    let mut work = Vec::new();
    let mut d = decoder(&mut work);
    let mut t = [[0u32; 3]; 4];
    d.triangles(&mut t).unwrap();
    assert_eq!(t, TRIANGLES);
}

#[test]
fn tetrahedron_frames() {
    let mut work = Vec::new();
    let d = decoder(&mut work);
    for (f, expected) in FRAMES.iter().enumerate() {
        let mut g = [[0i32; 3]; 4];
        d.decode_frame(f as u32, &mut g).unwrap();
        assert_eq!(&g, expected, "frame {f}");
        let mut p = [[0f32; 3]; 4];
        d.decode_frame_f32(f as u32, &mut p).unwrap();
        for (p, g) in p.iter().zip(expected) {
            let want = [
                0.5 + 0.25 * g[0] as f32,
                -1.0 + 0.25 * g[1] as f32,
                2.0 + 0.25 * g[2] as f32,
            ];
            assert_eq!(*p, want, "frame {f}");
        }
    }
    // Vertex 0 in frame 0, written out: (26.5, 49.25, -11.5).
    let mut p = [[0f32; 3]; 4];
    d.decode_frame_f32(0, &mut p).unwrap();
    assert_eq!(p[0], [26.5, 49.25, -11.5]);
}

#[test]
fn tetrahedron_levels_of_detail() {
    let mut work = Vec::new();
    let d = decoder(&mut work);
    let mut g = [[0i32; 3]; 4];
    for (f, expected) in [(0u32, &LOD_1[0]), (2, &LOD_1[1])] {
        d.decode_frame_lod(f, 1, &mut g).unwrap();
        assert_eq!(&g, expected, "frame {f}, one component");
        // No component: the mean, whatever the rounding (8 >> 4 = 0).
        d.decode_frame_lod(f, 0, &mut g).unwrap();
        let m = &MEAN[3 * f as usize..][..3];
        assert!(g.iter().all(|p| p[..] == *m), "frame {f}, means only");
        // Two or more components: the full frame.
        for n in [2, 3, u32::MAX] {
            d.decode_frame_lod(f, n, &mut g).unwrap();
            assert_eq!(g, FRAMES[f as usize], "frame {f}, {n} components");
        }
    }
}

#[test]
fn tetrahedron_model() {
    let mut work = Vec::new();
    let d = decoder(&mut work);
    let c = d.cluster(0).unwrap();
    assert_eq!((c.basis_size(), c.shift(), c.vertex_count()), (2, 4, 4));
    assert_eq!(c.mean(), MEAN);
    for (k, column) in BASIS.iter().enumerate() {
        for (row, &b) in column.iter().enumerate() {
            assert_eq!(c.basis_value(row as u32, k as u32), Some(b));
        }
    }
    assert_eq!(c.basis_value(9, 0), None);
    assert_eq!(c.basis_value(0, 2), None);
    assert!(d.cluster(1).is_none());
    let mut seen = vec![];
    d.for_each_vertex(|v, cluster, values| seen.push((v, cluster, values.to_vec())));
    seen.sort();
    let want: Vec<(u32, u32, Vec<i32>)> = COEFFICIENTS
        .iter()
        .enumerate()
        .map(|(v, c)| (v as u32, 0, c.to_vec()))
        .collect();
    assert_eq!(seen, want);
}
