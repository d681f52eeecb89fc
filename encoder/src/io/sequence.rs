//! OBJ frame sequences: a directory holding one OBJ file per frame.
//!
//! The frames are the directory's `.obj` files (extension compared
//! case-insensitively; other files and subdirectories are ignored), ordered
//! by the last number in their names (`frame2.obj` before `frame10.obj`,
//! `walk_v2_0007.obj` is frame 7). Every frame must have the first frame's
//! vertex count and exactly its triangle list. Frames are parsed in parallel;
//! the result (and which error is reported, the one of the earliest frame)
//! does not depend on the thread count. [`read`] reads every frame;
//! [`open`] gives an [`ObjSequence`] that reads them by frame range, for the
//! streaming encoder.

use super::error::{FrameDifference, InputError};
use super::file::{check_positions_len, has_extension, invalid_input, read_file};
use super::obj;
use crate::source::{check_range, FrameSource};
use crate::Animation;
use rayon::prelude::*;
use std::cmp::Ordering;
use std::fs;
use std::io;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// The last run of ASCII digits in the file stem, without leading zeros
/// (`"0"` for all zeros); `None` if there is none.
fn frame_number(path: &Path) -> Option<String> {
    let stem = path.file_stem()?.to_string_lossy();
    let bytes = stem.as_bytes();
    let end = bytes.iter().rposition(|b| b.is_ascii_digit())? + 1;
    let start = bytes
        .get(..end)?
        .iter()
        .rposition(|b| !b.is_ascii_digit())
        .map_or(0, |i| i + 1);
    let digits = stem.get(start..end)?;
    let trimmed = digits.trim_start_matches('0');
    Some(if trimmed.is_empty() { "0" } else { trimmed }.to_string())
}

/// Numeric order of two digit strings without leading zeros.
fn cmp_numbers(a: &str, b: &str) -> Ordering {
    a.len().cmp(&b.len()).then_with(|| a.cmp(b))
}

/// The frame files of `dir`, in frame order.
///
/// Errors: the directory cannot be listed, holds no `.obj` file, an `.obj`
/// file has no number in its name, or two files have the same number (`1.obj`
/// and `01.obj`).
pub fn frame_files(dir: &Path) -> Result<Vec<PathBuf>, InputError> {
    let entries = fs::read_dir(dir).map_err(|e| InputError::io(dir, e))?;
    let mut numbered: Vec<(String, PathBuf)> = Vec::new();
    let mut unnumbered: Vec<PathBuf> = Vec::new();
    for entry in entries {
        let path = entry.map_err(|e| InputError::io(dir, e))?.path();
        if !has_extension(&path, "obj") || !path.is_file() {
            continue;
        }
        match frame_number(&path) {
            Some(n) => numbered.push((n, path)),
            None => unnumbered.push(path),
        }
    }
    unnumbered.sort();
    if let Some(path) = unnumbered.into_iter().next() {
        return Err(InputError::UnnumberedFrame { path });
    }
    if numbered.is_empty() {
        return Err(InputError::EmptyDirectory {
            path: dir.to_path_buf(),
        });
    }
    numbered.sort_by(|(na, pa), (nb, pb)| cmp_numbers(na, nb).then_with(|| pa.cmp(pb)));
    for pair in numbered.windows(2) {
        if let [(na, pa), (nb, pb)] = pair {
            if na == nb {
                return Err(InputError::DuplicateFrameNumber {
                    path: pb.clone(),
                    other: pa.clone(),
                });
            }
        }
    }
    Ok(numbered.into_iter().map(|(_, p)| p).collect())
}

fn compare_frames(first: &obj::ObjMesh, this: &obj::ObjMesh) -> Option<FrameDifference> {
    if first.vertex_count() != this.vertex_count() {
        return Some(FrameDifference::VertexCount {
            first: first.vertex_count(),
            this: this.vertex_count(),
        });
    }
    if first.triangles.len() != this.triangles.len() {
        return Some(FrameDifference::TriangleCount {
            first: first.triangles.len(),
            this: this.triangles.len(),
        });
    }
    first
        .triangles
        .iter()
        .zip(&this.triangles)
        .enumerate()
        .find(|(_, (a, b))| a != b)
        .map(|(index, (&a, &b))| FrameDifference::Triangle {
            index,
            first: a,
            this: b,
        })
}

/// An OBJ sequence opened for reading by frame range (a [`FrameSource`]):
/// the frame files listed and the first one read (its triangles, groups and
/// vertex count, which every frame must share), the other files parsed only
/// when their frames are asked for. What the streaming encoder
/// ([`crate::encode_source`]) reads a long sequence with, a few segments at
/// a time.
#[derive(Debug)]
pub struct ObjSequence {
    dir: PathBuf,
    files: Vec<PathBuf>,
    first: obj::ObjMesh,
}

/// Opens the OBJ sequence in `dir` (see the module documentation): lists
/// its frames and reads the first. The other frames' errors (a file that
/// cannot be parsed, another vertex count or triangle list) come when they
/// are read.
pub fn open(dir: &Path) -> Result<ObjSequence, InputError> {
    let files = frame_files(dir)?;
    let Some(first_path) = files.first() else {
        return Err(InputError::EmptyDirectory {
            path: dir.to_path_buf(),
        });
    };
    let first = obj::read(first_path)?;
    if first.vertex_count() == 0 {
        // obj::read refuses meshes without faces, and faces need vertices.
        return Err(InputError::NoTriangles {
            path: first_path.clone(),
        });
    }
    Ok(ObjSequence {
        dir: dir.to_path_buf(),
        files,
        first,
    })
}

impl ObjSequence {
    /// The directory.
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// The triangles every frame has.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.first.triangles
    }

    /// The first frame's named parts (see [`obj::ObjMesh::groups`]).
    pub fn groups(&self) -> &[crate::animation::Group] {
        &self.first.groups
    }
}

impl FrameSource for ObjSequence {
    fn vertex_count(&self) -> usize {
        self.first.vertex_count()
    }

    fn frame_count(&self) -> usize {
        self.files.len()
    }

    /// Parses the range's files in parallel; the error reported is the one
    /// of the earliest frame, whatever the thread count.
    fn read_frames(&self, range: Range<usize>, out: &mut Vec<f32>) -> Result<(), InputError> {
        check_range(&range, self.files.len())?;
        let frame_len = 3 * self.vertex_count();
        let total = frame_len.checked_mul(range.len()).ok_or_else(|| {
            InputError::io(
                &self.dir,
                io::Error::new(io::ErrorKind::OutOfMemory, "animation too large"),
            )
        })?;
        out.clear();
        out.resize(total, 0f32);
        let first_path = &self.files[0];
        let results: Vec<Result<(), InputError>> = out
            .par_chunks_mut(frame_len)
            .zip(self.files[range.clone()].par_iter())
            .enumerate()
            .map(|(i, (chunk, path))| {
                let frame = range.start + i;
                if frame == 0 {
                    chunk.copy_from_slice(&self.first.positions);
                    return Ok(());
                }
                let bytes = read_file(path)?;
                let mesh = obj::parse(&bytes, path)?;
                if let Some(difference) = compare_frames(&self.first, &mesh) {
                    return Err(InputError::FrameMismatch {
                        path: path.clone(),
                        frame,
                        first: first_path.clone(),
                        difference,
                    });
                }
                chunk.copy_from_slice(&mesh.positions);
                Ok(())
            })
            .collect();
        results.into_iter().collect()
    }
}

/// Reads the OBJ sequence in `dir` whole (see the module documentation).
pub fn read(dir: &Path) -> Result<Animation, InputError> {
    let sequence = open(dir)?;
    let mut positions = Vec::new();
    sequence.read_frames(0..sequence.frame_count(), &mut positions)?;
    Ok(Animation {
        vertex_count: sequence.vertex_count(),
        frame_count: sequence.frame_count(),
        positions,
        triangles: sequence.first.triangles,
        groups: sequence.first.groups,
        ..Default::default()
    })
}

/// The name [`write()`] gives frame `frame` of `frame_count`:
/// `frame_0000.obj`, with more digits if needed so that names also sort
/// alphabetically.
pub fn frame_file_name(frame: usize, frame_count: usize) -> String {
    let digits = frame_count.saturating_sub(1).to_string().len().max(4);
    format!("frame_{frame:0digits$}.obj")
}

/// Writes an animation as an OBJ sequence in `dir` (created if missing):
/// `frame_0000.obj`, `frame_0001.obj`, ... each with the frame's positions
/// and all triangles. Each file is written atomically.
pub fn write(
    dir: &Path,
    vertex_count: usize,
    frame_count: usize,
    positions: &[f32],
    triangles: &[[u32; 3]],
) -> io::Result<()> {
    check_positions_len(vertex_count, frame_count, positions.len())?;
    if vertex_count == 0 {
        return Err(invalid_input("an OBJ sequence needs vertices".into()));
    }
    fs::create_dir_all(dir)
        .map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", dir.display())))?;
    let results: Vec<io::Result<()>> = positions
        .par_chunks(vertex_count * 3)
        .enumerate()
        .map(|(f, frame)| {
            let path = dir.join(frame_file_name(f, frame_count));
            obj::write(&path, frame, triangles)
                .map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", path.display())))
        })
        .collect();
    results.into_iter().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const TRIS: [[u32; 3]; 2] = [[0, 1, 2], [0, 2, 3]];

    fn quad_frame(dir: &Path, name: &str, z: f32) {
        let pos = [0.0, 0.0, z, 1.0, 0.0, z, 1.0, 1.0, z, 0.0, 1.0, z];
        obj::write(&dir.join(name), &pos, &TRIS).unwrap();
    }

    #[test]
    fn frames_sorted_by_last_number() {
        let dir = tempfile::tempdir().unwrap();
        // z = frame number, so the order is visible in the positions.
        for (name, z) in [
            ("frame10.obj", 10.0),
            ("frame2.obj", 2.0),
            ("v3_frame1.OBJ", 1.0),
            ("frame0.obj", 0.0),
            ("frame0100.obj", 100.0),
        ] {
            quad_frame(dir.path(), name, z);
        }
        std::fs::write(dir.path().join("notes.txt"), "ignored").unwrap();
        std::fs::write(dir.path().join("material.mtl"), "ignored").unwrap();
        std::fs::create_dir(dir.path().join("sub9.obj")).unwrap();
        let anim = read(dir.path()).unwrap();
        assert_eq!(anim.frame_count, 5);
        assert_eq!(anim.vertex_count, 4);
        assert_eq!(anim.triangles, TRIS.to_vec());
        let zs: Vec<f32> = (0..5).map(|f| anim.position(f, 0)[2]).collect();
        assert_eq!(zs, vec![0.0, 1.0, 2.0, 10.0, 100.0]);
    }

    #[test]
    fn write_then_read_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("new").join("frames");
        let positions: Vec<f32> = (0..3 * 4 * 3).map(|i| i as f32 / 7.0).collect();
        write(&out, 4, 3, &positions, &TRIS).unwrap();
        assert!(out.join("frame_0000.obj").exists() && out.join("frame_0002.obj").exists());
        let anim = read(&out).unwrap();
        assert_eq!(anim.positions, positions);
        assert_eq!((anim.vertex_count, anim.frame_count), (4, 3));
        // Also through load_animation.
        assert_eq!(crate::io::load_animation(&[out]).unwrap(), anim);
        assert!(write(dir.path(), 4, 3, &positions[1..], &TRIS).is_err());
    }

    #[test]
    fn an_opened_sequence_reads_any_range_as_the_whole_read() {
        let dir = tempfile::tempdir().unwrap();
        let positions: Vec<f32> = (0..5 * 4 * 3).map(|i| i as f32 / 3.0).collect();
        write(dir.path(), 4, 5, &positions, &TRIS).unwrap();
        let opened = open(dir.path()).unwrap();
        assert_eq!((opened.vertex_count(), opened.frame_count()), (4, 5));
        assert_eq!(opened.triangles(), &TRIS[..]);
        let mut out = vec![9.0];
        for range in [0..5, 0..1, 2..4, 4..5, 3..3] {
            opened.read_frames(range.clone(), &mut out).unwrap();
            assert_eq!(
                out,
                positions[range.start * 12..range.end * 12],
                "{range:?}"
            );
        }
        assert!(matches!(
            opened.read_frames(4..6, &mut out),
            Err(InputError::FrameRange { end: 6, .. })
        ));
    }

    #[test]
    fn a_bad_frame_of_an_opened_sequence_is_refused_when_it_is_read() {
        let dir = tempfile::tempdir().unwrap();
        for (f, z) in [0.0, 1.0, 2.0, 3.0].into_iter().enumerate() {
            quad_frame(dir.path(), &format!("f{f}.obj"), z);
        }
        std::fs::write(
            dir.path().join("f2.obj"),
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
        )
        .unwrap();
        // Opening reads the first frame only.
        let opened = open(dir.path()).unwrap();
        let mut out = Vec::new();
        opened.read_frames(0..2, &mut out).unwrap();
        match opened.read_frames(1..4, &mut out) {
            Err(InputError::FrameMismatch { frame, path, .. }) => {
                assert_eq!(frame, 2);
                assert!(path.ends_with("f2.obj"));
            }
            other => panic!("expected a frame mismatch, got {other:?}"),
        }
        assert!(read(dir.path()).is_err());
    }

    #[test]
    fn frame_names() {
        assert_eq!(frame_file_name(7, 400), "frame_0007.obj");
        assert_eq!(frame_file_name(7, 100_001), "frame_000007.obj");
    }

    #[test]
    fn vertex_count_mismatch() {
        let dir = tempfile::tempdir().unwrap();
        quad_frame(dir.path(), "f1.obj", 0.0);
        quad_frame(dir.path(), "f2.obj", 0.0);
        let pos = [0.0; 15];
        obj::write(&dir.path().join("f3.obj"), &pos, &TRIS).unwrap();
        let e = read(dir.path()).unwrap_err();
        assert!(
            matches!(
                &e,
                InputError::FrameMismatch {
                    frame: 2,
                    difference: FrameDifference::VertexCount { first: 4, this: 5 },
                    ..
                }
            ),
            "{e:?}"
        );
        let msg = e.to_string();
        assert!(
            msg.contains("f3.obj") && msg.contains("f1.obj") && msg.contains("frame 2"),
            "{msg}"
        );
    }

    #[test]
    fn triangle_mismatch() {
        let dir = tempfile::tempdir().unwrap();
        quad_frame(dir.path(), "a_1.obj", 0.0);
        let pos = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.0];
        obj::write(&dir.path().join("a_2.obj"), &pos, &[[0, 1, 2], [0, 3, 2]]).unwrap();
        obj::write(&dir.path().join("a_3.obj"), &pos, &[[0, 1, 2]]).unwrap();
        let e = read(dir.path()).unwrap_err();
        assert!(
            matches!(
                &e,
                InputError::FrameMismatch {
                    frame: 1,
                    difference: FrameDifference::Triangle {
                        index: 1,
                        first: [0, 2, 3],
                        this: [0, 3, 2]
                    },
                    ..
                }
            ),
            "{e:?}"
        );
        assert!(e.to_string().contains("a_2.obj"), "{e}");
        std::fs::remove_file(dir.path().join("a_2.obj")).unwrap();
        let e = read(dir.path()).unwrap_err();
        assert!(
            matches!(
                &e,
                InputError::FrameMismatch {
                    frame: 1,
                    difference: FrameDifference::TriangleCount { first: 2, this: 1 },
                    ..
                }
            ),
            "{e:?}"
        );
    }

    #[test]
    fn error_inside_a_frame_names_that_file() {
        let dir = tempfile::tempdir().unwrap();
        quad_frame(dir.path(), "f1.obj", 0.0);
        std::fs::write(
            dir.path().join("f2.obj"),
            "v 0 0 0\nv 1 0 0\nv 0 1 nan\nf 1 2 3\n",
        )
        .unwrap();
        let e = read(dir.path()).unwrap_err();
        assert!(
            matches!(e, InputError::NonFiniteCoordinate { line: 3, .. }),
            "{e:?}"
        );
        assert!(e.to_string().contains("f2.obj:3:"), "{e}");
    }

    #[test]
    fn empty_directory() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("readme.txt"), "no frames").unwrap();
        let e = read(dir.path()).unwrap_err();
        assert!(matches!(e, InputError::EmptyDirectory { .. }), "{e:?}");
        assert!(e.to_string().contains(&dir.path().display().to_string()));
    }

    #[test]
    fn unnumbered_file() {
        let dir = tempfile::tempdir().unwrap();
        quad_frame(dir.path(), "f1.obj", 0.0);
        quad_frame(dir.path(), "rest.obj", 0.0);
        let e = read(dir.path()).unwrap_err();
        assert!(matches!(e, InputError::UnnumberedFrame { .. }), "{e:?}");
        assert!(e.to_string().contains("rest.obj"), "{e}");
    }

    #[test]
    fn duplicate_number() {
        let dir = tempfile::tempdir().unwrap();
        quad_frame(dir.path(), "f1.obj", 0.0);
        quad_frame(dir.path(), "f01.obj", 0.0);
        let e = read(dir.path()).unwrap_err();
        assert!(
            matches!(e, InputError::DuplicateFrameNumber { .. }),
            "{e:?}"
        );
        let msg = e.to_string();
        assert!(msg.contains("f1.obj") && msg.contains("f01.obj"), "{msg}");
    }

    #[test]
    fn missing_directory() {
        let e = read(Path::new("/nonexistent/frames")).unwrap_err();
        assert!(matches!(e, InputError::Io { .. }));
        assert!(e.to_string().contains("/nonexistent/frames"));
    }

    #[test]
    fn numbers() {
        let n = |s: &str| frame_number(Path::new(s));
        assert_eq!(n("frame_0012.obj").as_deref(), Some("12"));
        assert_eq!(n("a1b22.obj").as_deref(), Some("22"));
        assert_eq!(n("000.obj").as_deref(), Some("0"));
        assert_eq!(n("x.obj"), None);
        assert_eq!(
            cmp_numbers("99999999999999999999999", "100000000000000000000000"),
            Ordering::Less
        );
    }
}
