//! MDD point caches (LightWave Motion Designer, as written by Blender,
//! Maya and LightWave).
//!
//! Big-endian: int32 frame count F, int32 point count V, F float32 frame
//! times (seconds), then for each frame V x 3 float32 positions. There is no
//! signature. Positions are taken as stored (no axis swap).
//!
//! The file length must be exactly `8 + 4 F + 12 V F`, with one documented
//! exception: Blender's exporter writes a rest-pose frame before the F
//! animation frames (a copy of the first one) without counting it in the
//! header. A file exactly `12 V` bytes longer than the header says is read as
//! such a file, and its leading rest frame is skipped.

use super::cache::{check_finite, open_file, read_head, CacheFile, CacheTime, Layout, PointCache};
use super::error::InputError;
use super::file::{check_positions_len, invalid_input, read_file, write_atomic};
use crate::animation::TimeBase;
use std::io;
use std::path::Path;

/// Frame rate of the frame times [`to_bytes`] writes.
pub const WRITE_FPS: f32 = 25.0;

fn be_bytes(bytes: &[u8], offset: usize) -> Option<[u8; 4]> {
    bytes.get(offset..offset.checked_add(4)?)?.try_into().ok()
}

/// The layout an MDD header declares, checked against the file length
/// `file_len`; `head` holds the file's first bytes (at least 8 for a valid
/// header). Also gives where the frame times end.
fn layout(head: &[u8], file_len: u64, path: &Path) -> Result<(Layout, u128), InputError> {
    let field = |offset: usize| {
        be_bytes(head, offset).ok_or_else(|| InputError::LengthMismatch {
            path: path.to_path_buf(),
            expected: 8,
            actual: file_len,
        })
    };
    let frames = i32::from_be_bytes(field(0)?);
    let points = i32::from_be_bytes(field(4)?);
    if frames == 0 {
        return Err(InputError::NoFrames {
            path: path.to_path_buf(),
        });
    }
    if frames < 0 || points <= 0 {
        return Err(InputError::BadHeader {
            path: path.to_path_buf(),
            message: format!(
                "header declares {frames} frames of {points} points (both must be positive)"
            ),
        });
    }
    // Both counts are in 1..2^31: no overflow in u128.
    let frame_bytes = 12 * points as u128;
    let times_end = 8 + 4 * frames as u128;
    let expected = times_end + frame_bytes * frames as u128;
    let actual = u128::from(file_len);
    let data_start = if actual == expected {
        times_end
    } else if actual == expected + frame_bytes {
        times_end + frame_bytes // Blender's rest frame
    } else {
        return Err(InputError::LengthMismatch {
            path: path.to_path_buf(),
            expected,
            actual: file_len,
        });
    };
    Ok((
        Layout {
            vertex_count: points as usize,
            frame_count: frames as usize,
            // At most the file length.
            data_start: data_start as u64,
            big_endian: true,
        },
        times_end,
    ))
}

/// The frame times of `bytes` (big-endian f32s).
fn times_of(bytes: &[u8]) -> Vec<f32> {
    bytes
        .chunks_exact(4)
        .map(|c| c.try_into().map_or(f32::NAN, f32::from_be_bytes))
        .collect()
}

/// Parses and validates a whole MDD file; `path` is only used in error
/// messages.
pub fn parse(bytes: &[u8], path: &Path) -> Result<PointCache, InputError> {
    let (layout, times_end) = layout(bytes, bytes.len() as u64, path)?;
    let data_start = u128::from(layout.data_start);
    // `data_start` <= file length, so it fits in usize.
    let data = usize::try_from(data_start)
        .ok()
        .and_then(|s| bytes.get(s..))
        .unwrap_or_default();
    let positions: Vec<f32> = data
        .chunks_exact(4)
        .map(|c| c.try_into().map_or(f32::NAN, f32::from_be_bytes))
        .collect();
    let vertex_count = layout.vertex_count;
    check_finite(&positions, vertex_count, path)?;
    let times = times_of(
        bytes
            .get(8..usize::try_from(times_end).unwrap_or(8))
            .unwrap_or_default(),
    );
    Ok(PointCache {
        vertex_count,
        frame_count: layout.frame_count,
        positions,
        time: CacheTime::Times(times),
    })
}

/// Reads and validates an MDD file.
pub fn read(path: &Path) -> Result<PointCache, InputError> {
    let bytes = read_file(path)?;
    parse(&bytes, path)
}

/// Opens an MDD file for reading frame ranges ([`CacheFile`]): reads and
/// validates its header and frame times and checks its length, without
/// reading the positions.
pub fn open(path: &Path) -> Result<CacheFile, InputError> {
    let (file, file_len) = open_file(path)?;
    let head = read_head(&file, 8, file_len, path)?;
    let (layout, times_end) = layout(&head, file_len, path)?;
    // The length check proves the times are in the file.
    let times = read_head(&file, times_end as usize, file_len, path)?;
    let time = CacheTime::Times(times_of(&times[8..]));
    Ok(CacheFile::new(path, file, layout, time))
}

/// The MDD bytes of `frame_count` frames of `vertex_count` positions
/// (frame-major, flat); frame `f` gets the time `f / WRITE_FPS` seconds.
/// No rest frame is written.
pub fn to_bytes(vertex_count: usize, frame_count: usize, positions: &[f32]) -> io::Result<Vec<u8>> {
    to_bytes_timed(vertex_count, frame_count, positions, None)
}

/// [`to_bytes`] with frame `f` at `start + f / rate` seconds of `time`
/// (MDD stores every frame's time; without a time base, at `f / WRITE_FPS`,
/// as the format has no way to say "unknown").
pub fn to_bytes_timed(
    vertex_count: usize,
    frame_count: usize,
    positions: &[f32],
    time: Option<TimeBase>,
) -> io::Result<Vec<u8>> {
    check_positions_len(vertex_count, frame_count, positions.len())?;
    let points = i32::try_from(vertex_count)
        .map_err(|_| invalid_input(format!("{vertex_count} vertices is too many for MDD")))?;
    let frames = i32::try_from(frame_count)
        .map_err(|_| invalid_input(format!("{frame_count} frames is too many for MDD")))?;
    let len = positions
        .len()
        .checked_add(frame_count)
        .and_then(|n| n.checked_mul(4))
        .and_then(|n| n.checked_add(8))
        .ok_or_else(|| invalid_input("MDD file too large".into()))?;
    let mut out = Vec::with_capacity(len);
    out.extend_from_slice(&frames.to_be_bytes());
    out.extend_from_slice(&points.to_be_bytes());
    for f in 0..frame_count {
        let t = match time {
            Some(t) => (t.start + f as f64 / t.rate.fps()) as f32,
            None => f as f32 / WRITE_FPS,
        };
        out.extend_from_slice(&t.to_be_bytes());
    }
    for x in positions {
        out.extend_from_slice(&x.to_be_bytes());
    }
    Ok(out)
}

/// Writes an MDD file atomically (see [`write_atomic`]).
pub fn write(
    path: &Path,
    vertex_count: usize,
    frame_count: usize,
    positions: &[f32],
) -> io::Result<()> {
    write_atomic(path, &to_bytes(vertex_count, frame_count, positions)?)
}

/// Writes an MDD file with the frame times of `time` atomically (see
/// [`to_bytes_timed`]).
pub fn write_timed(
    path: &Path,
    vertex_count: usize,
    frame_count: usize,
    positions: &[f32],
    time: Option<TimeBase>,
) -> io::Result<()> {
    write_atomic(
        path,
        &to_bytes_timed(vertex_count, frame_count, positions, time)?,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn p() -> PathBuf {
        PathBuf::from("anim.mdd")
    }

    fn names_file(e: &InputError) {
        assert!(e.to_string().starts_with("anim.mdd"), "{e}");
    }

    fn header(frames: i32, points: i32) -> Vec<u8> {
        let mut h = frames.to_be_bytes().to_vec();
        h.extend_from_slice(&points.to_be_bytes());
        h
    }

    #[test]
    fn round_trip() {
        let positions: Vec<f32> = (0..3 * 4 * 3).map(|i| (i as f32).sin()).collect();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.mdd");
        write(&path, 4, 3, &positions).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(bytes.len(), 8 + 4 * 3 + 12 * 4 * 3);
        assert_eq!(&bytes[..8], &[0, 0, 0, 3, 0, 0, 0, 4]);
        let c = read(&path).unwrap();
        assert_eq!((c.vertex_count, c.frame_count), (4, 3));
        assert_eq!(c.positions, positions);
    }

    #[test]
    fn blender_rest_frame_is_skipped() {
        let positions: Vec<f32> = (0..2 * 2 * 3).map(|i| i as f32).collect();
        let mut b = header(2, 2);
        b.extend_from_slice(&0f32.to_be_bytes());
        b.extend_from_slice(&0.04f32.to_be_bytes());
        for x in positions.iter().take(6).chain(&positions) {
            b.extend_from_slice(&x.to_be_bytes());
        }
        let c = parse(&b, &p()).unwrap();
        assert_eq!(c.frame_count, 2);
        assert_eq!(c.positions, positions);
    }

    #[test]
    fn frame_ranges_read_from_disk() {
        use crate::source::FrameSource;
        let (v, frames) = (4, 6);
        let positions: Vec<f32> = (0..frames * v * 3).map(|i| i as f32 * 0.25 + 1.0).collect();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.mdd");
        write(&path, v, frames, &positions).unwrap();
        let c = open(&path).unwrap();
        assert_eq!((c.vertex_count(), c.frame_count()), (v, frames));
        assert_eq!(c.time(), &read(&path).unwrap().time);
        let mut out = Vec::new();
        for (a, b) in [(0, 6), (1, 4), (5, 6)] {
            c.read_frames(a..b, &mut out).unwrap();
            assert_eq!(out, positions[a * v * 3..b * v * 3], "{a}..{b}");
        }
        assert!(matches!(
            c.read_frames(0..7, &mut out),
            Err(InputError::FrameRange { .. })
        ));
        // Blender's rest frame is skipped here too.
        let mut b = header(2, 2);
        b.extend_from_slice(&0f32.to_be_bytes());
        b.extend_from_slice(&0.04f32.to_be_bytes());
        let two: Vec<f32> = (0..12).map(|i| i as f32).collect();
        for x in two
            .iter()
            .take(6)
            .map(|x| x + 100.0)
            .chain(two.iter().copied())
        {
            b.extend_from_slice(&x.to_be_bytes());
        }
        std::fs::write(&path, &b).unwrap();
        let c = open(&path).unwrap();
        c.read_frames(1..2, &mut out).unwrap();
        assert_eq!(out, two[6..]);
        // Header errors, and a file cut short after it was opened.
        std::fs::write(&path, &b[..5]).unwrap();
        assert!(matches!(
            open(&path),
            Err(InputError::LengthMismatch { actual: 5, .. })
        ));
        std::fs::write(&path, header(-1, 2)).unwrap();
        assert!(matches!(open(&path), Err(InputError::BadHeader { .. })));
        std::fs::write(&path, &b).unwrap();
        let c = open(&path).unwrap();
        std::fs::OpenOptions::new()
            .write(true)
            .open(&path)
            .unwrap()
            .set_len(40)
            .unwrap();
        assert!(matches!(
            c.read_frames(0..2, &mut out),
            Err(InputError::LengthMismatch { actual: 40, .. })
        ));
    }

    #[test]
    fn writer_rejects_wrong_length() {
        assert!(to_bytes(2, 2, &[0.0; 13]).is_err());
    }

    #[test]
    fn zero_frames() {
        let e = parse(&header(0, 3), &p()).unwrap_err();
        assert!(matches!(e, InputError::NoFrames { .. }), "{e:?}");
        names_file(&e);
    }

    #[test]
    fn bad_counts() {
        for h in [header(-1, 3), header(2, 0), header(2, -7)] {
            let e = parse(&h, &p()).unwrap_err();
            assert!(matches!(e, InputError::BadHeader { .. }), "{e:?}");
            names_file(&e);
        }
    }

    #[test]
    fn length_must_match() {
        let e = parse(&[0, 0, 0], &p()).unwrap_err();
        assert!(matches!(
            e,
            InputError::LengthMismatch {
                expected: 8,
                actual: 3,
                ..
            }
        ));
        let mut b = to_bytes(2, 2, &[1.0; 12]).unwrap();
        b.pop();
        let e = parse(&b, &p()).unwrap_err();
        assert!(
            matches!(
                e,
                InputError::LengthMismatch {
                    expected: 64,
                    actual: 63,
                    ..
                }
            ),
            "{e:?}"
        );
        names_file(&e);
        // A header claiming 2^31 - 1 of each must not allocate.
        let e = parse(&header(i32::MAX, i32::MAX), &p()).unwrap_err();
        assert!(matches!(e, InputError::LengthMismatch { .. }), "{e:?}");
    }

    #[test]
    fn non_finite_position_names_frame_and_vertex() {
        let mut positions = vec![1.0f32; 2 * 3 * 3];
        positions[(3 + 2) * 3] = f32::NAN;
        let e = parse(&to_bytes(3, 2, &positions).unwrap(), &p()).unwrap_err();
        assert!(
            matches!(
                e,
                InputError::NonFiniteCachePosition {
                    frame: 1,
                    vertex: 2,
                    ..
                }
            ),
            "{e:?}"
        );
        names_file(&e);
        assert!(e.to_string().contains("frame 1, vertex 2"), "{e}");
    }

    #[test]
    fn missing_file() {
        let e = read(Path::new("/nonexistent/anim.mdd")).unwrap_err();
        assert!(matches!(e, InputError::Io { .. }));
        assert!(e.to_string().contains("/nonexistent/anim.mdd"));
    }
}
