//! PC2 point caches (3ds Max / Blender / Houdini "POINTCACHE2").
//!
//! Little-endian: a 32-byte header (`POINTCACHE2\0`, int32 version = 1,
//! int32 point count, float32 start frame, float32 sample rate, int32 sample
//! count), then `samples x points x 3` float32 positions, sample-major.
//! The file length must be exactly `32 + 12 x points x samples`.

use super::cache::{check_finite, open_file, read_head, CacheFile, CacheTime, Layout, PointCache};
use super::error::InputError;
use super::file::{check_positions_len, invalid_input, read_file, write_atomic};
use std::io;
use std::path::Path;

/// The 12-byte signature a PC2 file starts with.
pub const MAGIC: &[u8; 12] = b"POINTCACHE2\0";
/// Header length in bytes.
pub const HEADER_LEN: usize = 32;
/// The only file version there is.
pub const VERSION: i32 = 1;

/// A validated PC2 header.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Header {
    pub vertex_count: usize,
    pub frame_count: usize,
    pub start_frame: f32,
    pub sample_rate: f32,
}

fn le_bytes(bytes: &[u8], offset: usize) -> Option<[u8; 4]> {
    bytes.get(offset..offset.checked_add(4)?)?.try_into().ok()
}

/// Parses and validates the header of `bytes` (the whole file, so that the
/// length can be checked): signature, version, counts > 0 and the exact file
/// length. `path` is only used in error messages.
pub fn parse_header(bytes: &[u8], path: &Path) -> Result<Header, InputError> {
    parse_header_of(bytes, bytes.len() as u64, path)
}

/// [`parse_header`] from the file's first bytes `head` (at least
/// [`HEADER_LEN`] of them for a valid header) and its length `file_len`:
/// what [`open`] reads instead of the whole file.
pub fn parse_header_of(head: &[u8], file_len: u64, path: &Path) -> Result<Header, InputError> {
    let bytes = head;
    if !bytes.starts_with(MAGIC) {
        return Err(InputError::BadMagic {
            path: path.to_path_buf(),
            format: "PC2",
        });
    }
    let field = |offset: usize| {
        le_bytes(bytes, offset).ok_or_else(|| InputError::LengthMismatch {
            path: path.to_path_buf(),
            expected: HEADER_LEN as u128,
            actual: file_len,
        })
    };
    let version = i32::from_le_bytes(field(12)?);
    let points = i32::from_le_bytes(field(16)?);
    let start_frame = f32::from_le_bytes(field(20)?);
    let sample_rate = f32::from_le_bytes(field(24)?);
    let samples = i32::from_le_bytes(field(28)?);
    let bad_header = |message: String| InputError::BadHeader {
        path: path.to_path_buf(),
        message,
    };
    if version != VERSION {
        return Err(bad_header(format!(
            "unsupported PC2 version {version} (expected {VERSION})"
        )));
    }
    if points <= 0 {
        return Err(bad_header(format!(
            "point count {points} in the header (must be positive)"
        )));
    }
    if samples == 0 {
        return Err(InputError::NoFrames {
            path: path.to_path_buf(),
        });
    }
    if samples < 0 {
        return Err(bad_header(format!(
            "sample count {samples} in the header (must be positive)"
        )));
    }
    // Both counts are in 1..2^31, so this cannot overflow u128.
    let expected = HEADER_LEN as u128 + 12 * points as u128 * samples as u128;
    if expected != u128::from(file_len) {
        return Err(InputError::LengthMismatch {
            path: path.to_path_buf(),
            expected,
            actual: file_len,
        });
    }
    Ok(Header {
        // Positive i32 values fit in usize on every supported target, and the
        // length check proves the product fits too.
        vertex_count: points as usize,
        frame_count: samples as usize,
        start_frame,
        sample_rate,
    })
}

/// Parses and validates a whole PC2 file (also: every position finite).
pub fn parse(bytes: &[u8], path: &Path) -> Result<PointCache, InputError> {
    let header = parse_header(bytes, path)?;
    let data = bytes.get(HEADER_LEN..).unwrap_or_default();
    let positions: Vec<f32> = data
        .chunks_exact(4)
        .map(|c| c.try_into().map_or(f32::NAN, f32::from_le_bytes))
        .collect();
    check_finite(&positions, header.vertex_count, path)?;
    Ok(PointCache {
        vertex_count: header.vertex_count,
        frame_count: header.frame_count,
        positions,
        time: CacheTime::StartFrame(header.start_frame),
    })
}

/// Reads and validates a PC2 file.
pub fn read(path: &Path) -> Result<PointCache, InputError> {
    let bytes = read_file(path)?;
    parse(&bytes, path)
}

/// Opens a PC2 file for reading frame ranges ([`CacheFile`]): reads and
/// validates its header and checks its length, without reading the
/// positions.
pub fn open(path: &Path) -> Result<CacheFile, InputError> {
    let (file, file_len) = open_file(path)?;
    let head = read_head(&file, HEADER_LEN, file_len, path)?;
    let h = parse_header_of(&head, file_len, path)?;
    Ok(CacheFile::new(
        path,
        file,
        Layout {
            vertex_count: h.vertex_count,
            frame_count: h.frame_count,
            data_start: HEADER_LEN as u64,
            big_endian: false,
        },
        CacheTime::StartFrame(h.start_frame),
    ))
}

/// The PC2 bytes of `frame_count` frames of `vertex_count` positions
/// (frame-major, flat), with start frame 0 and sample rate 1.
pub fn to_bytes(vertex_count: usize, frame_count: usize, positions: &[f32]) -> io::Result<Vec<u8>> {
    to_bytes_from(vertex_count, frame_count, positions, 0.0)
}

/// [`to_bytes`] with the first sample at frame `start_frame`. PC2 counts
/// in frames (sample rate 1: one sample per frame) and cannot hold the
/// frame rate itself: a time base's start `s` at `r` frames per second is
/// `start_frame = s * r`.
pub fn to_bytes_from(
    vertex_count: usize,
    frame_count: usize,
    positions: &[f32],
    start_frame: f32,
) -> io::Result<Vec<u8>> {
    check_positions_len(vertex_count, frame_count, positions.len())?;
    let points = i32::try_from(vertex_count)
        .map_err(|_| invalid_input(format!("{vertex_count} vertices is too many for PC2")))?;
    let samples = i32::try_from(frame_count)
        .map_err(|_| invalid_input(format!("{frame_count} frames is too many for PC2")))?;
    let len = positions
        .len()
        .checked_mul(4)
        .and_then(|n| n.checked_add(HEADER_LEN))
        .ok_or_else(|| invalid_input("PC2 file too large".into()))?;
    let mut out = Vec::with_capacity(len);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&points.to_le_bytes());
    out.extend_from_slice(&start_frame.to_le_bytes());
    out.extend_from_slice(&1f32.to_le_bytes());
    out.extend_from_slice(&samples.to_le_bytes());
    for x in positions {
        out.extend_from_slice(&x.to_le_bytes());
    }
    Ok(out)
}

/// Writes a PC2 file atomically (see [`write_atomic`]).
pub fn write(
    path: &Path,
    vertex_count: usize,
    frame_count: usize,
    positions: &[f32],
) -> io::Result<()> {
    write_atomic(path, &to_bytes(vertex_count, frame_count, positions)?)
}

/// Writes a PC2 file starting at frame `start_frame` atomically (see
/// [`to_bytes_from`]).
pub fn write_from(
    path: &Path,
    vertex_count: usize,
    frame_count: usize,
    positions: &[f32],
    start_frame: f32,
) -> io::Result<()> {
    write_atomic(
        path,
        &to_bytes_from(vertex_count, frame_count, positions, start_frame)?,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn p() -> PathBuf {
        PathBuf::from("anim.pc2")
    }

    fn header(version: i32, points: i32, samples: i32) -> Vec<u8> {
        let mut h = MAGIC.to_vec();
        h.extend_from_slice(&version.to_le_bytes());
        h.extend_from_slice(&points.to_le_bytes());
        h.extend_from_slice(&0f32.to_le_bytes());
        h.extend_from_slice(&1f32.to_le_bytes());
        h.extend_from_slice(&samples.to_le_bytes());
        h
    }

    fn names_file(e: &InputError) {
        assert!(e.to_string().starts_with("anim.pc2"), "{e}");
    }

    #[test]
    fn round_trip() {
        let positions: Vec<f32> = (0..2 * 5 * 3).map(|i| i as f32 * 0.25 - 3.0).collect();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.pc2");
        write(&path, 5, 2, &positions).unwrap();
        assert_eq!(std::fs::metadata(&path).unwrap().len(), 32 + 12 * 5 * 2);
        let c = read(&path).unwrap();
        assert_eq!((c.vertex_count, c.frame_count), (5, 2));
        assert_eq!(c.positions, positions);
        let h = parse_header(&to_bytes(5, 2, &positions).unwrap(), &p()).unwrap();
        assert_eq!((h.start_frame, h.sample_rate), (0.0, 1.0));
    }

    #[test]
    fn writer_rejects_wrong_length() {
        assert!(to_bytes(2, 2, &[0.0; 11]).is_err());
        assert!(to_bytes(usize::MAX, 3, &[]).is_err());
    }

    #[test]
    fn bad_magic() {
        let mut b = to_bytes(1, 1, &[0.0; 3]).unwrap();
        b[0] = b'X';
        let e = parse(&b, &p()).unwrap_err();
        assert!(matches!(e, InputError::BadMagic { .. }), "{e:?}");
        names_file(&e);
        assert!(matches!(parse(b"", &p()), Err(InputError::BadMagic { .. })));
    }

    #[test]
    fn truncated_header() {
        let e = parse(&header(1, 1, 1)[..20], &p()).unwrap_err();
        assert!(matches!(e, InputError::LengthMismatch { .. }), "{e:?}");
    }

    #[test]
    fn bad_header_fields() {
        for h in [
            header(2, 1, 1),
            header(1, 0, 1),
            header(1, -5, 1),
            header(1, 1, -1),
        ] {
            let e = parse(&h, &p()).unwrap_err();
            assert!(matches!(e, InputError::BadHeader { .. }), "{e:?}");
            names_file(&e);
        }
    }

    #[test]
    fn zero_frames() {
        let e = parse(&header(1, 3, 0), &p()).unwrap_err();
        assert!(matches!(e, InputError::NoFrames { .. }), "{e:?}");
        names_file(&e);
    }

    #[test]
    fn length_must_match_exactly() {
        let mut b = to_bytes(2, 3, &[1.0; 18]).unwrap();
        b.push(0);
        let e = parse(&b, &p()).unwrap_err();
        assert!(
            matches!(
                e,
                InputError::LengthMismatch {
                    expected: 104,
                    actual: 105,
                    ..
                }
            ),
            "{e:?}"
        );
        names_file(&e);
        b.truncate(100);
        assert!(matches!(
            parse(&b, &p()),
            Err(InputError::LengthMismatch {
                expected: 104,
                actual: 100,
                ..
            })
        ));
    }

    #[test]
    fn huge_header_does_not_allocate() {
        let e = parse(&header(1, i32::MAX, i32::MAX), &p()).unwrap_err();
        match e {
            InputError::LengthMismatch { expected, .. } => {
                assert_eq!(expected, 32 + 12 * (i32::MAX as u128) * (i32::MAX as u128))
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn non_finite_position_names_frame_and_vertex() {
        let mut positions = vec![0.5f32; 3 * 4 * 3];
        positions[(2 * 4 + 1) * 3 + 2] = f32::INFINITY;
        let e = parse(&to_bytes(4, 3, &positions).unwrap(), &p()).unwrap_err();
        assert!(
            matches!(
                e,
                InputError::NonFiniteCachePosition {
                    frame: 2,
                    vertex: 1,
                    ..
                }
            ),
            "{e:?}"
        );
        names_file(&e);
        assert!(e.to_string().contains("frame 2, vertex 1"), "{e}");
        positions[5] = f32::NAN;
        let e = parse(&to_bytes(4, 3, &positions).unwrap(), &p()).unwrap_err();
        assert!(matches!(
            e,
            InputError::NonFiniteCachePosition {
                frame: 0,
                vertex: 1,
                ..
            }
        ));
    }

    #[test]
    fn frame_ranges_read_from_disk() {
        use crate::source::FrameSource;
        let (v, frames) = (5, 7);
        let positions: Vec<f32> = (0..frames * v * 3).map(|i| i as f32 * 0.5 - 9.0).collect();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.pc2");
        write_from(&path, v, frames, &positions, 12.0).unwrap();
        let c = open(&path).unwrap();
        assert_eq!((c.vertex_count(), c.frame_count()), (v, frames));
        assert_eq!(c.time(), &CacheTime::StartFrame(12.0));
        let mut out = vec![1.0; 3];
        for (a, b) in [(0, 7), (2, 5), (6, 7), (3, 3)] {
            c.read_frames(a..b, &mut out).unwrap();
            assert_eq!(out, positions[a * v * 3..b * v * 3], "{a}..{b}");
        }
        let e = c.read_frames(5..8, &mut out).unwrap_err();
        assert!(
            matches!(
                e,
                InputError::FrameRange {
                    start: 5,
                    end: 8,
                    frame_count: 7
                }
            ),
            "{e:?}"
        );
        // A non-finite position names its frame in the file.
        let mut bad = positions.clone();
        bad[(4 * v + 3) * 3 + 1] = f32::NAN;
        write(&path, v, frames, &bad).unwrap();
        let c = open(&path).unwrap();
        c.read_frames(0..4, &mut out).unwrap();
        let e = c.read_frames(3..6, &mut out).unwrap_err();
        assert!(
            matches!(
                e,
                InputError::NonFiniteCachePosition {
                    frame: 4,
                    vertex: 3,
                    ..
                }
            ),
            "{e:?}"
        );
        // A file cut short after it was opened.
        std::fs::OpenOptions::new()
            .write(true)
            .open(&path)
            .unwrap()
            .set_len(32 + 12 * 5 * 3 + 7)
            .unwrap();
        let e = c.read_frames(2..5, &mut out).unwrap_err();
        assert!(
            matches!(
                e,
                InputError::LengthMismatch {
                    expected: 452,
                    actual: 219,
                    ..
                }
            ),
            "{e:?}"
        );
        c.read_frames(0..3, &mut out).unwrap();
    }

    #[test]
    fn open_checks_the_header_and_length() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.pc2");
        type Check = fn(&InputError) -> bool;
        let cases: [(Vec<u8>, Check); 5] = [
            (b"POINT".to_vec(), |e| {
                matches!(e, InputError::BadMagic { .. })
            }),
            (header(1, 1, 1)[..20].to_vec(), |e| {
                matches!(e, InputError::LengthMismatch { actual: 20, .. })
            }),
            (header(2, 1, 1), |e| {
                matches!(e, InputError::BadHeader { .. })
            }),
            (header(1, 3, 0), |e| {
                matches!(e, InputError::NoFrames { .. })
            }),
            (header(1, i32::MAX, i32::MAX), |e| {
                matches!(e, InputError::LengthMismatch { actual: 32, .. })
            }),
        ];
        for (bytes, ok) in cases {
            std::fs::write(&path, &bytes).unwrap();
            let e = open(&path).unwrap_err();
            assert!(ok(&e), "{e:?}");
            assert_eq!(e.path(), Some(path.as_path()));
        }
        let e = open(&dir.path().join("missing.pc2")).unwrap_err();
        assert!(matches!(e, InputError::Io { .. }));
    }

    #[test]
    fn missing_file() {
        let e = read(Path::new("/nonexistent/anim.pc2")).unwrap_err();
        assert!(matches!(e, InputError::Io { .. }));
        assert!(e.to_string().contains("/nonexistent/anim.pc2"));
    }

    #[test]
    fn chicken_pc2() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/chicken.pc2");
        if !path.exists() {
            println!("skipped: ../shared/data not found");
            return;
        }
        let c = read(&path).unwrap();
        assert_eq!((c.vertex_count, c.frame_count), (3030, 400));
    }
}
