//! Decoding a whole .dym file to `f32` frames with the decoder crate: what
//! the encoder measures its candidates with, and what a caller checks a
//! file with.

use dymesh_decoder::{Decoder, Error, Info};
use rayon::prelude::*;

/// A whole decoded file.
#[derive(Debug, Clone)]
pub struct Decoded {
    /// Its header.
    pub info: Info,
    /// Triangles (input vertex indices when the file keeps the order).
    pub triangles: Vec<[u32; 3]>,
    /// Frame-major `f32` positions.
    pub positions: Vec<f32>,
}

/// Decodes a whole file with the decoder crate (frames in parallel).
pub fn decode_all(bytes: &[u8]) -> Result<Decoded, Error> {
    let info = Info::parse(bytes)?;
    let mut work = vec![0i32; info.work_words()];
    let mut dec = Decoder::new(bytes, &mut work)?;
    let mut tris = vec![[0u32; 3]; info.triangle_count as usize];
    dec.triangles(&mut tris)?;
    let v = info.vertex_count as usize;
    let mut positions = vec![0f32; v * 3 * info.frame_count as usize];
    let dec = &dec;
    positions
        .par_chunks_mut(v * 3)
        .enumerate()
        .try_for_each(|(f, out)| {
            let mut frame = vec![[0f32; 3]; v];
            dec.decode_frame_f32(f as u32, &mut frame)?;
            for (o, p) in out.chunks_exact_mut(3).zip(&frame) {
                o.copy_from_slice(p);
            }
            Ok::<(), Error>(())
        })?;
    Ok(Decoded {
        info,
        triangles: tris,
        positions,
    })
}
