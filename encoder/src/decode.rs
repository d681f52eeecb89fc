//! Decoding a whole .dym file to `f32` frames with the decoder crate: what
//! the encoder measures its candidates with, and what a caller checks a
//! file with.

use crate::animation::{FrameRate, Group, TimeBase};
use dymesh_decoder::{Decoder, Error, Info};
use rayon::prelude::*;

/// A whole decoded file.
#[derive(Debug, Clone)]
pub struct Decoded {
    /// Its header.
    pub info: Info,
    /// Triangles (input vertex indices when the file keeps the order),
    /// grouped, each in its canonical rotation.
    pub triangles: Vec<[u32; 3]>,
    /// Frame-major `f32` positions.
    pub positions: Vec<f32>,
    /// The file's groups, as [`crate::Animation::groups`] (empty for a
    /// file without a group table).
    pub groups: Vec<Group>,
}

impl Decoded {
    /// The file's time base, if it has one.
    pub fn time(&self) -> Option<TimeBase> {
        time_base(&self.info)
    }
}

/// The time base of a file's header, if it has one.
pub fn time_base(info: &Info) -> Option<TimeBase> {
    let (numerator, denominator) = info.frame_rate()?;
    Some(TimeBase {
        rate: FrameRate {
            numerator,
            denominator,
        },
        start: info.start_time()?,
    })
}

/// Decodes a whole file with the decoder crate (frames in parallel).
pub fn decode_all(bytes: &[u8]) -> Result<Decoded, Error> {
    let info = Info::parse(bytes)?;
    let mut work = vec![0i32; info.work_words()];
    let mut dec = Decoder::new(bytes, &mut work)?;
    let mut tris = vec![[0u32; 3]; info.triangle_count as usize];
    dec.triangles(&mut tris)?;
    let groups = if info.named_groups == 0 {
        Vec::new()
    } else {
        (0..info.group_count())
            .filter_map(|g| dec.group(g))
            .map(|g| Group {
                name: g.name().to_string(),
                vertices: g.vertices(),
                triangles: g.triangles(),
            })
            .collect()
    };
    let v = info.vertex_count as usize;
    let mut positions = vec![0f32; v * 3 * info.frame_count as usize];
    // Segment by segment, each one's frames in parallel.
    for s in 0..info.segment_count {
        dec.load_segment(s)?;
        let frames = dec.segment().frames();
        let dec = &dec;
        positions[frames.start as usize * v * 3..frames.end as usize * v * 3]
            .par_chunks_mut(v * 3)
            .enumerate()
            .try_for_each(|(i, out)| {
                let mut frame = vec![[0f32; 3]; v];
                dec.decode_frame_f32(frames.start + i as u32, &mut frame)?;
                for (o, p) in out.chunks_exact_mut(3).zip(&frame) {
                    o.copy_from_slice(p);
                }
                Ok::<(), Error>(())
            })?;
    }
    Ok(Decoded {
        info,
        triangles: tris,
        positions,
        groups,
    })
}
