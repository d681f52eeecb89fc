//! Encode small random meshes and animations, decode, and check that the
//! connectivity comes back exactly (as sets of rotated triangles, through
//! the permutation or the encoder's traversal order for `--reorder`) and
//! that the decoded KG error is within the encoder's own target. Encoder
//! errors for meshes it cannot code (non-manifold, inconsistent
//! orientation, no reachable target) are fine; panics and internal errors
//! (`EncodeError::Internal` and `Unverified`, "a bug") are findings.
//!
//! Meshes: grid patches (open, tube, torus), optionally with triangles
//! removed, optionally two components, or a random triangle soup; a few
//! dozen vertices, one to five frames of rigid motion plus per-vertex
//! jitter, at a random scale and offset.
#![no_main]

use dymesh_encoder::cluster::Method;
use dymesh_encoder::metrics::kg_error;
use dymesh_encoder::Animation;
use dymesh_encoder::{decode_all, encode, ClusterCount, EncodeError, Options, Target};
use dymesh_fuzz::Cursor;
use libfuzzer_sys::fuzz_target;

/// A `w x h` grid of quads, each split along a diagonal the input picks;
/// `wrap_u` / `wrap_v` close it into a tube or a torus. Returns the
/// triangles and the rest positions.
fn grid(
    c: &mut Cursor,
    w: usize,
    h: usize,
    wrap_u: bool,
    wrap_v: bool,
) -> (Vec<[u32; 3]>, Vec<[f32; 3]>) {
    let (cols, rows) = (
        if wrap_u { w } else { w - 1 },
        if wrap_v { h } else { h - 1 },
    );
    let id = |i: usize, j: usize| ((j % h) * w + (i % w)) as u32;
    let mut tris = Vec::new();
    let mut flips = c.u32();
    for j in 0..rows {
        for i in 0..cols {
            let (a, b, cc, d) = (id(i, j), id(i + 1, j), id(i, j + 1), id(i + 1, j + 1));
            if flips & 1 == 0 {
                tris.push([a, b, d]);
                tris.push([a, d, cc]);
            } else {
                tris.push([a, b, cc]);
                tris.push([b, d, cc]);
            }
            flips = flips.rotate_right(1);
        }
    }
    let tau = std::f32::consts::TAU;
    let mut pos = Vec::with_capacity(w * h);
    for j in 0..h {
        for i in 0..w {
            let (u, v) = (i as f32 / w as f32, j as f32 / h as f32);
            pos.push(match (wrap_u, wrap_v) {
                (false, false) => [i as f32, j as f32, 0.0],
                (true, false) => [(tau * u).cos() * 2.0, (tau * u).sin() * 2.0, j as f32],
                (_, true) => {
                    let r = 3.0 + (tau * u).cos();
                    [r * (tau * v).cos(), r * (tau * v).sin(), (tau * u).sin()]
                }
            });
        }
    }
    (tris, pos)
}

fn mesh(c: &mut Cursor) -> (Vec<[u32; 3]>, Vec<[f32; 3]>) {
    let w = 3 + c.below(6);
    let h = 2 + c.below(7);
    match c.below(6) {
        0 | 1 => grid(c, w, h, false, false),
        2 => grid(c, w, h, true, false),
        3 => grid(c, w, h.max(3), true, true),
        4 => {
            // Two components.
            let tube = c.bool();
            let (mut t, mut p) = grid(c, w, h, tube, false);
            let (w2, h2) = (3 + c.below(3), 2 + c.below(3));
            let (t2, p2) = grid(c, w2, h2, false, false);
            let base = p.len() as u32;
            t.extend(t2.iter().map(|t| t.map(|x| x + base)));
            p.extend(p2.iter().map(|q| [q[0] + 20.0, q[1], q[2]]));
            (t, p)
        }
        _ => {
            // A random soup: mostly not manifold, which the encoder refuses.
            let v = 3 + c.below(40);
            let n = 1 + c.below(40);
            let t = (0..n)
                .map(|_| [c.below(v) as u32, c.below(v) as u32, c.below(v) as u32])
                .collect();
            let p = (0..v)
                .map(|i| [(i % 7) as f32, (i / 7) as f32, (i % 3) as f32])
                .collect();
            (t, p)
        }
    }
}

/// Sorted canonical rotations: the format's one definition (a local copy
/// that rotated to the first smallest corner disagreed with the decoder on
/// a triangle with two equal corners, such as (13, 14, 13)).
fn canonical(tris: impl Iterator<Item = [u32; 3]>) -> Vec<[u32; 3]> {
    dymesh_encoder::animation::canonical_triangles(&tris.collect::<Vec<_>>())
}

fuzz_target!(|data: &[u8]| {
    let mut c = Cursor::new(data);
    let (mut triangles, rest) = mesh(&mut c);
    // Holes: remove a few triangles.
    for _ in 0..c.below(4) {
        if triangles.len() > 1 {
            let at = c.below(triangles.len());
            triangles.remove(at);
        }
    }
    let v = rest.len();
    let frames = 1 + c.below(5);
    let scale = 2f32.powi(c.below(41) as i32 - 20);
    let offset = [0.0, 1.0, -7.5, 1e3, 1e5][c.below(5)];
    let jitter = [0.0, 0.01, 0.1, 1.0][c.below(4)];
    let mut positions = Vec::with_capacity(v * frames * 3);
    for f in 0..frames {
        let angle = f as f32 * (c.u8() as f32 / 255.0);
        let shift = [c.u8() as f32 / 32.0, c.u8() as f32 / 32.0, f as f32 * 0.1];
        let (s, co) = angle.sin_cos();
        for p in &rest {
            let q = [co * p[0] - s * p[1], s * p[0] + co * p[1], p[2]];
            for a in 0..3 {
                let noise = (c.u8() as i8) as f32 / 128.0 * jitter;
                positions.push((q[a] + shift[a] + noise) * scale + offset);
            }
        }
    }
    let anim = Animation {
        vertex_count: v,
        frame_count: frames,
        positions,
        triangles,
        ..Default::default()
    };
    let kg = [0.05, 0.1, 0.5, 1.0, 3.0][c.below(5)];
    let opts = Options {
        target: Target::Kg(kg),
        clusters: ClusterCount::Fixed(1 + c.below(4)),
        method: Method::ALL[c.below(Method::ALL.len())],
        refine_rounds: 0,
        basis_size: if c.below(4) == 0 {
            Some(c.below(6))
        } else {
            None
        },
        reorder: c.bool(),
        grid_bits: 8 + c.below(17) as u32,
        ..Options::default()
    };
    let encoded = match encode(&anim, &opts) {
        Ok(e) => e,
        Err(EncodeError::Internal(m)) => panic!("internal encoder error: {m}"),
        Err(e @ EncodeError::Unverified { .. }) => panic!("{e}"),
        Err(_) => return,
    };
    assert!(
        encoded.kg <= kg,
        "encoder reports KG {} over its target {kg}",
        encoded.kg
    );
    let decoded = decode_all(&encoded.bytes).expect("the encoder's output decodes");
    assert_eq!(decoded.info.vertex_count as usize, v);
    assert_eq!(decoded.info.frame_count as usize, frames);
    assert_eq!(decoded.info.keeps_order(), !opts.reorder);
    assert!(decoded.info.cluster_count as usize <= 4);
    // Decoded id -> input vertex.
    let order: Vec<u32> = if opts.reorder {
        dymesh_encoder::mesh::code(&anim, false)
            .expect("the encoder coded this mesh")
            .input_of_output
    } else {
        (0..v as u32).collect()
    };
    assert_eq!(
        canonical(
            decoded
                .triangles
                .iter()
                .map(|t| t.map(|x| order[x as usize]))
        ),
        canonical(anim.triangles.iter().copied()),
        "connectivity differs"
    );
    let mut back = vec![0f32; decoded.positions.len()];
    for f in 0..frames {
        for (id, &input) in order.iter().enumerate() {
            let (o, i) = ((f * v + input as usize) * 3, (f * v + id) * 3);
            back[o..o + 3].copy_from_slice(&decoded.positions[i..i + 3]);
        }
    }
    let measured = kg_error(&anim, &back);
    assert!(
        measured <= kg * (1.0 + 1e-9),
        "decoded KG {measured} over the target {kg} (encoder said {})",
        encoded.kg
    );
});
