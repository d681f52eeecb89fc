//! Decoding a whole .dym file to `f32` frames with the decoder crate: what
//! the encoder measures its candidates with, and what a caller checks a
//! file with.

use crate::animation::{FrameRate, Group, TimeBase};
use dymesh_decoder::{Decoder, Error, Info};
use rayon::prelude::*;
use std::ops::Range;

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
    let mut positions = vec![[0f32; 3]; v * info.frame_count as usize];
    // Segment by segment, each one's frames in parallel, straight into place.
    for s in 0..info.segment_count {
        dec.load_segment(s)?;
        let frames = dec.segment().frames();
        let dec = &dec;
        positions[frames.start as usize * v..frames.end as usize * v]
            .par_chunks_mut(v.max(1))
            .enumerate()
            .try_for_each(|(i, out)| dec.decode_frame_f32(frames.start + i as u32, out))?;
    }
    let positions = positions.into_flattened();
    Ok(Decoded {
        info,
        triangles: tris,
        positions,
        groups,
    })
}

/// Bytes of decoded frames [`for_each_batch`] keeps at once: enough frames
/// to keep every thread busy, few enough that the buffer is reused from the
/// allocator's pool rather than mapped (and faulted in) anew for each file
/// measured.
const BATCH_BYTES: usize = 8 << 20;

/// Decodes every frame of `bytes`, a batch of frames at a time into one
/// buffer (each batch's frames in parallel), and hands the batches to
/// `each` in frame order: the batch's frame range and its frame-major `f32`
/// positions. With `order` (a file without the permutation, `--reorder`),
/// each frame is put back in the input's order: `order[id]` names the input
/// vertex of decoded vertex `id`. A batch never spans two segments, and
/// holds at most `batch` frames (`None`: as many as [`BATCH_BYTES`] hold,
/// from 1 to 256).
///
/// What the encoder measures its candidates with: memory stays at one
/// batch whatever the frame count, where [`decode_all`] holds every frame.
pub(crate) fn for_each_batch<E: From<Error>>(
    bytes: &[u8],
    order: Option<&[u32]>,
    batch: Option<usize>,
    mut each: impl FnMut(Range<usize>, &[f32]) -> Result<(), E>,
) -> Result<(), E> {
    let info = Info::parse(bytes)?;
    let mut work = vec![0i32; info.work_words()];
    let mut dec = Decoder::new(bytes, &mut work)?;
    let v = info.vertex_count as usize;
    let batch = batch.unwrap_or(BATCH_BYTES / (12 * v).max(1)).clamp(1, 256);
    let mut buffer: Vec<[f32; 3]> = Vec::new();
    for s in 0..info.segment_count {
        dec.load_segment(s)?;
        let frames = dec.segment().frames();
        let (start, end) = (frames.start as usize, frames.end as usize);
        for first in (start..end).step_by(batch) {
            let last = (first + batch).min(end);
            buffer.resize((last - first) * v, [0f32; 3]);
            let dec = &dec;
            buffer
                .par_chunks_mut(v.max(1))
                .enumerate()
                .try_for_each_init(
                    || order.map(|_| vec![[0f32; 3]; v]),
                    |scratch, (i, out)| {
                        let frame = (first + i) as u32;
                        match (order, scratch) {
                            (Some(order), Some(decoded)) => {
                                dec.decode_frame_f32(frame, decoded)?;
                                for (p, &input) in decoded.iter().zip(order) {
                                    out[input as usize] = *p;
                                }
                                Ok(())
                            }
                            _ => dec.decode_frame_f32(frame, out),
                        }
                    },
                )?;
            each(first..last, buffer.as_flattened())?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{encode, Animation, ClusterCount, Options, Target};

    /// A wavy 8 x 8 sheet over `frames` frames.
    fn sheet(frames: usize) -> Animation {
        let n = 8;
        let triangles = crate::test_util::grid_triangles(n, n, 0);
        let mut positions = Vec::new();
        for f in 0..frames {
            let t = f as f32 * 0.1;
            for j in 0..n {
                for i in 0..n {
                    let (x, y) = (i as f32 / n as f32, j as f32 / n as f32);
                    positions.extend([x, y, 0.2 * (3.0 * x + t).sin() * (2.0 * y - t).cos()]);
                }
            }
        }
        Animation {
            vertex_count: n * n,
            frame_count: frames,
            positions,
            triangles,
            ..Default::default()
        }
    }

    #[test]
    fn batches_are_the_whole_decode_in_frame_order() {
        let anim = sheet(40);
        let opts = Options {
            target: Target::Kg(0.5),
            clusters: ClusterCount::Fixed(1),
            segment_frames: 16,
            ..Options::default()
        };
        let bytes = encode(&anim, &opts).unwrap().bytes;
        let whole = decode_all(&bytes).unwrap();
        assert_eq!(whole.info.segment_count, 3);
        let v = anim.vertex_count;
        // Any permutation: the batches put each decoded vertex where it names.
        let order: Vec<u32> = (0..v as u32).map(|i| (i * 29 + 5) % v as u32).collect();
        let mut back = vec![0f32; whole.positions.len()];
        for (out, frame) in back
            .chunks_exact_mut(3 * v)
            .zip(whole.positions.chunks_exact(3 * v))
        {
            for (id, &input) in order.iter().enumerate() {
                out[3 * input as usize..][..3].copy_from_slice(&frame[3 * id..][..3]);
            }
        }
        for (order, expected) in [(None, &whole.positions), (Some(&order[..]), &back)] {
            for batch in [None, Some(1), Some(5), Some(16)] {
                let mut got = Vec::new();
                let mut ranges = Vec::new();
                for_each_batch(&bytes, order, batch, |frames, decoded| {
                    assert_eq!(decoded.len(), frames.len() * 3 * v);
                    ranges.push(frames);
                    got.extend_from_slice(decoded);
                    Ok::<(), Error>(())
                })
                .unwrap();
                assert_eq!(&got, expected, "batch {batch:?}");
                // In order, within segments, each at most `batch` frames.
                assert_eq!(ranges.first().unwrap().start, 0);
                assert!(ranges.windows(2).all(|w| w[0].end == w[1].start));
                assert_eq!(ranges.last().unwrap().end, 40);
                let most = batch.unwrap_or(256);
                assert!(ranges.iter().all(|r| r.len() <= most));
                let segments = crate::encode::segment_ranges(40, 16);
                assert!(ranges.iter().all(|r| segments
                    .iter()
                    .any(|s| s.start <= r.start && r.end <= s.end)));
            }
        }
    }
}
