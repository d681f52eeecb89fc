//! Every input and output file format of the encoder.
//!
//! Inputs are read into an [`Animation`]:
//!
//! | command-line inputs       | reader                                    |
//! |---------------------------|-------------------------------------------|
//! | `frames/` (a directory)   | [`sequence::read`]: one OBJ per frame     |
//! | `mesh.obj anim.pc2`       | [`obj::read`] + [`pc2::read`]             |
//! | `mesh.obj anim.mdd`       | [`obj::read`] + [`mdd::read`]             |
//! | `mesh.obj`                | [`obj::read`], a one-frame animation      |
//! | `anim.gltf` / `anim.glb`  | [`crate::import_gltf::read`]              |
//!
//! Every failure is an [`InputError`] naming the file and, where it applies,
//! the line (OBJ) or the frame and vertex (caches). No reader panics on any
//! input, and sizes declared in file headers are checked against the file's
//! actual length before anything is allocated.
//!
//! The writers ([`pc2::write`], [`obj::write`], [`mdd::write`],
//! [`sequence::write`]) replace their output atomically (see [`write_atomic`]),
//! so an interrupted `dymesh decode` never leaves a half-written file behind.

pub mod mdd;
pub mod obj;
pub mod pc2;
pub mod sequence;

use crate::Animation;
use std::fmt;
use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// What differs between a frame of an OBJ sequence and the first frame.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FrameDifference {
    /// The frames have different vertex counts.
    VertexCount { first: usize, this: usize },
    /// The frames have different triangle counts (after fan triangulation).
    TriangleCount { first: usize, this: usize },
    /// Triangle `index` (0-based, after fan triangulation) differs; the
    /// triangles hold 0-based vertex indices.
    Triangle {
        index: usize,
        first: [u32; 3],
        this: [u32; 3],
    },
}

/// Everything that can go wrong while reading an input.
///
/// Line numbers are 1-based, frame and vertex numbers 0-based (as `dymesh`
/// prints them everywhere else).
#[derive(Debug)]
pub enum InputError {
    /// The command-line inputs do not match any supported combination.
    Usage { message: String },
    /// A file or directory could not be opened, listed or read.
    Io { path: PathBuf, source: io::Error },
    /// A malformed OBJ statement (e.g. a `v` line with fewer than three
    /// coordinates, a face corner without a vertex index).
    Syntax {
        path: PathBuf,
        line: usize,
        message: String,
    },
    /// A token that should be a number is not one. `what` says which kind
    /// of number was expected ("coordinate", "vertex index").
    BadNumber {
        path: PathBuf,
        line: usize,
        token: String,
        what: &'static str,
    },
    /// An OBJ coordinate is NaN or infinite (also after rounding to f32).
    NonFiniteCoordinate {
        path: PathBuf,
        line: usize,
        token: String,
    },
    /// A point-cache position is NaN or infinite.
    NonFiniteCachePosition {
        path: PathBuf,
        frame: usize,
        vertex: usize,
        value: f32,
    },
    /// A face with fewer than three vertices.
    FaceTooFewVertices {
        path: PathBuf,
        line: usize,
        count: usize,
    },
    /// A face vertex index of 0 (OBJ indices start at 1).
    FaceIndexZero { path: PathBuf, line: usize },
    /// A face vertex index outside the vertices of the file. For a negative
    /// (relative) index, `vertex_count` is the number of vertices defined
    /// before the face's line.
    FaceIndexOutOfRange {
        path: PathBuf,
        line: usize,
        index: i64,
        vertex_count: usize,
    },
    /// A triangle that uses one vertex twice (0-based indices).
    DegenerateFace {
        path: PathBuf,
        line: usize,
        triangle: [u32; 3],
    },
    /// A triangle identical (same vertices, same orientation) to an earlier one.
    DuplicateFace {
        path: PathBuf,
        line: usize,
        first_line: usize,
        triangle: [u32; 3],
    },
    /// A mesh without any face.
    NoTriangles { path: PathBuf },
    /// The file does not start with the signature of its format.
    BadMagic { path: PathBuf, format: &'static str },
    /// A header field is invalid (negative or zero count, unknown version).
    BadHeader { path: PathBuf, message: String },
    /// A cache holding zero frames.
    NoFrames { path: PathBuf },
    /// The file length does not match what its header declares.
    LengthMismatch {
        path: PathBuf,
        expected: u128,
        actual: u64,
    },
    /// A point cache whose vertex count differs from its mesh's.
    VertexCountMismatch {
        path: PathBuf,
        mesh_path: PathBuf,
        cache_vertices: usize,
        mesh_vertices: usize,
    },
    /// A frame directory without any `.obj` file.
    EmptyDirectory { path: PathBuf },
    /// An `.obj` file in a frame directory whose name has no number.
    UnnumberedFrame { path: PathBuf },
    /// Two files of a frame directory carry the same frame number.
    DuplicateFrameNumber { path: PathBuf, other: PathBuf },
    /// A frame of an OBJ sequence differs in connectivity from the first.
    FrameMismatch {
        path: PathBuf,
        frame: usize,
        first: PathBuf,
        difference: FrameDifference,
    },
}

/// `[a, b, c]` 0-based as the OBJ's 1-based `a b c`.
struct ObjTriangle([u32; 3]);

impl fmt::Display for ObjTriangle {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [a, b, c] = self.0;
        write!(
            f,
            "{} {} {}",
            u64::from(a) + 1,
            u64::from(b) + 1,
            u64::from(c) + 1
        )
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use InputError::*;
        match self {
            Usage { message } => write!(f, "{message}"),
            Io { path, source } => write!(f, "{}: {source}", path.display()),
            Syntax {
                path,
                line,
                message,
            } => write!(f, "{}:{line}: {message}", path.display()),
            BadNumber {
                path,
                line,
                token,
                what,
            } => write!(
                f,
                "{}:{line}: `{token}` is not a valid {what}",
                path.display()
            ),
            NonFiniteCoordinate { path, line, token } => write!(
                f,
                "{}:{line}: coordinate `{token}` is not a finite float32",
                path.display()
            ),
            NonFiniteCachePosition {
                path,
                frame,
                vertex,
                value,
            } => write!(
                f,
                "{}: frame {frame}, vertex {vertex}: position {value} is not finite",
                path.display()
            ),
            FaceTooFewVertices { path, line, count } => write!(
                f,
                "{}:{line}: face with {count} vertices (a face needs at least 3)",
                path.display()
            ),
            FaceIndexZero { path, line } => write!(
                f,
                "{}:{line}: face index 0 (OBJ vertex indices start at 1)",
                path.display()
            ),
            FaceIndexOutOfRange {
                path,
                line,
                index,
                vertex_count,
            } => {
                if *index < 0 {
                    write!(
                        f,
                        "{}:{line}: face index {index} out of range \
                         (only {vertex_count} vertices are defined before this line)",
                        path.display()
                    )
                } else {
                    write!(
                        f,
                        "{}:{line}: face index {index} out of range \
                         (the file has {vertex_count} vertices)",
                        path.display()
                    )
                }
            }
            DegenerateFace {
                path,
                line,
                triangle,
            } => write!(
                f,
                "{}:{line}: degenerate triangle {} (a vertex is repeated); \
                 the mesh must be manifold",
                path.display(),
                ObjTriangle(*triangle)
            ),
            DuplicateFace {
                path,
                line,
                first_line,
                triangle,
            } => write!(
                f,
                "{}:{line}: triangle {} duplicates the face on line {first_line}; \
                 the mesh must be manifold",
                path.display(),
                ObjTriangle(*triangle)
            ),
            NoTriangles { path } => write!(
                f,
                "{}: the mesh has no faces (an animation needs triangles)",
                path.display()
            ),
            BadMagic { path, format } => {
                write!(f, "{}: not a {format} file (bad signature)", path.display())
            }
            BadHeader { path, message } => write!(f, "{}: {message}", path.display()),
            NoFrames { path } => write!(f, "{}: the cache holds no frames", path.display()),
            LengthMismatch {
                path,
                expected,
                actual,
            } => write!(
                f,
                "{}: file is {actual} bytes but its header implies {expected} bytes",
                path.display()
            ),
            VertexCountMismatch {
                path,
                mesh_path,
                cache_vertices,
                mesh_vertices,
            } => write!(
                f,
                "{}: the cache has {cache_vertices} vertices but the mesh {} has {mesh_vertices}",
                path.display(),
                mesh_path.display()
            ),
            EmptyDirectory { path } => write!(
                f,
                "{}: the directory contains no .obj frames",
                path.display()
            ),
            UnnumberedFrame { path } => write!(
                f,
                "{}: frame file name has no number (frames are ordered by the last \
                 number in their names)",
                path.display()
            ),
            DuplicateFrameNumber { path, other } => write!(
                f,
                "{}: same frame number as {}",
                path.display(),
                other.display()
            ),
            FrameMismatch {
                path,
                frame,
                first,
                difference,
            } => {
                write!(f, "{} (frame {frame}): ", path.display())?;
                match difference {
                    FrameDifference::VertexCount { first: a, this: b } => write!(
                        f,
                        "{b} vertices, but the first frame {} has {a}",
                        first.display()
                    ),
                    FrameDifference::TriangleCount { first: a, this: b } => write!(
                        f,
                        "{b} triangles, but the first frame {} has {a}",
                        first.display()
                    ),
                    FrameDifference::Triangle {
                        index,
                        first: a,
                        this: b,
                    } => write!(
                        f,
                        "triangle {index} is {}, but in the first frame {} it is {} \
                         (connectivity must be identical in every frame)",
                        ObjTriangle(*b),
                        first.display(),
                        ObjTriangle(*a)
                    ),
                }
            }
        }
    }
}

impl std::error::Error for InputError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            InputError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

impl InputError {
    /// The file (or directory) the error is about, if any.
    pub fn path(&self) -> Option<&Path> {
        use InputError::*;
        match self {
            Usage { .. } => None,
            Io { path, .. }
            | Syntax { path, .. }
            | BadNumber { path, .. }
            | NonFiniteCoordinate { path, .. }
            | NonFiniteCachePosition { path, .. }
            | FaceTooFewVertices { path, .. }
            | FaceIndexZero { path, .. }
            | FaceIndexOutOfRange { path, .. }
            | DegenerateFace { path, .. }
            | DuplicateFace { path, .. }
            | NoTriangles { path }
            | BadMagic { path, .. }
            | BadHeader { path, .. }
            | NoFrames { path }
            | LengthMismatch { path, .. }
            | VertexCountMismatch { path, .. }
            | EmptyDirectory { path }
            | UnnumberedFrame { path }
            | DuplicateFrameNumber { path, .. }
            | FrameMismatch { path, .. } => Some(path),
        }
    }

    pub(crate) fn io(path: &Path, source: io::Error) -> Self {
        InputError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Reads a whole file, naming it in the error.
pub(crate) fn read_file(path: &Path) -> Result<Vec<u8>, InputError> {
    fs::read(path).map_err(|e| InputError::io(path, e))
}

/// The first non-finite value of `positions` (flat, `vertex_count` x 3 per
/// frame) as an error naming the frame and vertex.
pub(crate) fn check_finite(
    positions: &[f32],
    vertex_count: usize,
    path: &Path,
) -> Result<(), InputError> {
    match positions.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => {
            let v = i / 3;
            let per_frame = vertex_count.max(1);
            Err(InputError::NonFiniteCachePosition {
                path: path.to_path_buf(),
                frame: v / per_frame,
                vertex: v % per_frame,
                value: positions.get(i).copied().unwrap_or(f32::NAN),
            })
        }
    }
}

/// Whether `path` has extension `ext` (ASCII case-insensitive).
pub(crate) fn has_extension(path: &Path, ext: &str) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

const USAGE: &str = "expected one of: a directory of OBJ frames; mesh.obj; \
                     mesh.obj plus a .pc2 or .mdd point cache; an animated .gltf or .glb";

/// Reads the animation the command-line `inputs` describe:
///
/// - one directory: an OBJ frame sequence ([`sequence::read`]);
/// - one `.obj` file: a one-frame animation;
/// - an `.obj` file and a point cache, in either order: the mesh's triangles
///   and the cache's positions (the OBJ's own positions are not used). The
///   cache is read as PC2 if it starts with the PC2 signature or has the
///   extension `.pc2`, as MDD if its extension is `.mdd` (extensions are
///   case-insensitive).
///
/// Anything else is an [`InputError::Usage`].
pub fn load_animation(inputs: &[PathBuf]) -> Result<Animation, InputError> {
    match inputs {
        [] => Err(InputError::Usage {
            message: format!("no input given; {USAGE}"),
        }),
        [single] => {
            if single.is_dir() {
                sequence::read(single)
            } else if has_extension(single, "gltf") || has_extension(single, "glb") {
                crate::import_gltf::read(single, &crate::import_gltf::ImportOptions::default())
            } else if has_extension(single, "obj") {
                let mesh = obj::read(single)?;
                Ok(Animation {
                    vertex_count: mesh.vertex_count(),
                    frame_count: 1,
                    positions: mesh.positions,
                    triangles: mesh.triangles,
                })
            } else if !single.exists() {
                Err(InputError::io(
                    single,
                    io::Error::new(io::ErrorKind::NotFound, "no such file or directory"),
                ))
            } else {
                Err(InputError::Usage {
                    message: format!(
                        "{}: not a directory or an .obj file; {USAGE}",
                        single.display()
                    ),
                })
            }
        }
        [a, b] => {
            let (mesh_path, cache_path) = match (has_extension(a, "obj"), has_extension(b, "obj")) {
                (true, false) => (a, b),
                (false, true) => (b, a),
                _ => {
                    return Err(InputError::Usage {
                        message: format!(
                            "{} {}: with two inputs, exactly one must be an .obj mesh \
                             and the other a .pc2 or .mdd cache; {USAGE}",
                            a.display(),
                            b.display()
                        ),
                    })
                }
            };
            load_mesh_and_cache(mesh_path, cache_path)
        }
        _ => Err(InputError::Usage {
            message: format!("{} inputs given; {USAGE}", inputs.len()),
        }),
    }
}

fn load_mesh_and_cache(mesh_path: &Path, cache_path: &Path) -> Result<Animation, InputError> {
    let is_pc2_ext = has_extension(cache_path, "pc2");
    let is_mdd_ext = has_extension(cache_path, "mdd");
    if cache_path.is_dir() {
        return Err(InputError::Usage {
            message: format!(
                "{}: is a directory, expected a .pc2 or .mdd cache; {USAGE}",
                cache_path.display()
            ),
        });
    }
    let mesh = obj::read(mesh_path)?;
    let bytes = read_file(cache_path)?;
    let cache = if bytes.starts_with(pc2::MAGIC) || is_pc2_ext {
        pc2::parse(&bytes, cache_path)?
    } else if is_mdd_ext {
        mdd::parse(&bytes, cache_path)?
    } else {
        return Err(InputError::Usage {
            message: format!(
                "{}: unknown point cache format (expected a .pc2 or .mdd file); {USAGE}",
                cache_path.display()
            ),
        });
    };
    if cache.vertex_count != mesh.vertex_count() {
        return Err(InputError::VertexCountMismatch {
            path: cache_path.to_path_buf(),
            mesh_path: mesh_path.to_path_buf(),
            cache_vertices: cache.vertex_count,
            mesh_vertices: mesh.vertex_count(),
        });
    }
    Ok(Animation {
        vertex_count: cache.vertex_count,
        frame_count: cache.frame_count,
        positions: cache.positions,
        triangles: mesh.triangles,
    })
}

/// Positions of a point cache (PC2 or MDD) as read.
#[derive(Debug, Clone, PartialEq)]
pub struct PointCache {
    pub vertex_count: usize,
    pub frame_count: usize,
    /// Frame-major, like [`Animation::positions`].
    pub positions: Vec<f32>,
}

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Writes `bytes` to `path` atomically: to a temporary file in the same
/// directory, flushed to disk (`fsync`), then renamed over `path`. Readers
/// see either the old file or the complete new one. On failure the
/// temporary file is removed and `path` is left untouched.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let file_name = path.file_name().ok_or_else(|| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{}: not a file path", path.display()),
        )
    })?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let (tmp_path, mut file) = create_temp(dir, file_name)?;
    let written = file.write_all(bytes).and_then(|()| file.sync_all());
    drop(file); // closed before the rename or the removal
    let result = written.and_then(|()| fs::rename(&tmp_path, path));
    match result {
        Ok(()) => {
            // Make the rename itself durable; not every platform or file
            // system can sync a directory, so this is best effort.
            #[cfg(unix)]
            if let Ok(d) = fs::File::open(dir) {
                let _ = d.sync_all();
            }
            Ok(())
        }
        Err(e) => {
            let _ = fs::remove_file(&tmp_path);
            Err(e)
        }
    }
}

fn create_temp(dir: &Path, file_name: &std::ffi::OsStr) -> io::Result<(PathBuf, fs::File)> {
    let pid = std::process::id();
    let mut last_err = None;
    for _ in 0..100 {
        let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
        let mut name = std::ffi::OsString::from(".");
        name.push(file_name);
        name.push(format!(".{pid}.{n}.tmp"));
        let tmp = dir.join(name);
        match fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
        {
            Ok(f) => return Ok((tmp, f)),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => last_err = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last_err.unwrap_or_else(|| io::Error::other("could not create a temporary file")))
}

/// An `InvalidInput` io error (writers given inconsistent arguments).
pub(crate) fn invalid_input(message: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, message)
}

/// `vertex_count * frame_count * 3`, or an error if it overflows or does not
/// match `len`.
pub(crate) fn check_positions_len(
    vertex_count: usize,
    frame_count: usize,
    len: usize,
) -> io::Result<()> {
    let expected = vertex_count
        .checked_mul(frame_count)
        .and_then(|n| n.checked_mul(3));
    if expected != Some(len) {
        return Err(invalid_input(format!(
            "{len} position values given for {vertex_count} vertices x {frame_count} frames"
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error as _;

    fn shared_data() -> Option<PathBuf> {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data");
        if dir.join("chicken.obj").exists() && dir.join("chicken.pc2").exists() {
            Some(dir)
        } else {
            None
        }
    }

    const TRI_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

    #[test]
    fn chicken_obj_plus_pc2() {
        let Some(dir) = shared_data() else {
            println!("skipped: ../shared/data not found");
            return;
        };
        let obj_path = dir.join("chicken.obj");
        let anim = load_animation(&[obj_path.clone(), dir.join("chicken.pc2")]).unwrap();
        assert_eq!(anim.vertex_count, 3030);
        assert_eq!(anim.frame_count, 400);
        assert_eq!(anim.triangles.len(), 5664);
        assert_eq!(anim.positions.len(), 3030 * 400 * 3);
        let mesh = obj::read(&obj_path).unwrap();
        // Exact equality, bit for bit.
        let a: Vec<u32> = mesh.positions.iter().map(|x| x.to_bits()).collect();
        let b: Vec<u32> = anim.frame(0).iter().map(|x| x.to_bits()).collect();
        assert_eq!(a, b);
        assert_eq!(mesh.triangles, anim.triangles);
        // Either order of the two inputs.
        let swapped = load_animation(&[dir.join("chicken.pc2"), obj_path]).unwrap();
        assert_eq!(swapped, anim);
    }

    #[test]
    fn horse_obj_alone_is_one_frame() {
        let Some(dir) = shared_data() else {
            println!("skipped: ../shared/data not found");
            return;
        };
        let anim = load_animation(&[dir.join("horse-gallop.obj")]).unwrap();
        assert_eq!(anim.vertex_count, 8431);
        assert_eq!(anim.frame_count, 1);
        assert_eq!(anim.triangles.len(), 16843);
    }

    #[test]
    fn single_obj_is_one_frame() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("tri.OBJ");
        fs::write(&p, TRI_OBJ).unwrap();
        let anim = load_animation(&[p]).unwrap();
        assert_eq!(anim.frame_count, 1);
        assert_eq!(anim.vertex_count, 3);
        assert_eq!(anim.triangles, vec![[0, 1, 2]]);
    }

    #[test]
    fn obj_plus_mdd_and_sniffed_pc2() {
        let dir = tempfile::tempdir().unwrap();
        let mesh = dir.path().join("m.obj");
        fs::write(&mesh, TRI_OBJ).unwrap();
        let pos: Vec<f32> = (0..18).map(|i| i as f32 * 0.5).collect();
        let mdd_path = dir.path().join("a.MDD");
        mdd::write(&mdd_path, 3, 2, &pos).unwrap();
        let anim = load_animation(&[mesh.clone(), mdd_path]).unwrap();
        assert_eq!(anim.frame_count, 2);
        assert_eq!(anim.positions, pos);
        // A PC2 file with an unusual extension is recognised by its signature.
        let cache = dir.path().join("a.cache");
        pc2::write(&cache, 3, 2, &pos).unwrap();
        let anim = load_animation(&[mesh.clone(), cache]).unwrap();
        assert_eq!(anim.positions, pos);
        // An unknown format with an unknown extension is a usage error.
        let junk = dir.path().join("a.bin");
        fs::write(&junk, b"hello").unwrap();
        let err = load_animation(&[mesh, junk]).unwrap_err();
        assert!(matches!(err, InputError::Usage { .. }), "{err}");
        assert!(err.to_string().contains("a.bin"), "{err}");
    }

    #[test]
    fn usage_errors() {
        let dir = tempfile::tempdir().unwrap();
        let mesh = dir.path().join("m.obj");
        fs::write(&mesh, TRI_OBJ).unwrap();
        let txt = dir.path().join("notes.txt");
        fs::write(&txt, "x").unwrap();
        for inputs in [
            vec![],
            vec![txt.clone()],
            vec![mesh.clone(), mesh.clone()],
            vec![txt.clone(), txt.clone()],
            vec![mesh.clone(), txt.clone(), txt.clone()],
            vec![mesh.clone(), dir.path().to_path_buf()],
        ] {
            let err = load_animation(&inputs).unwrap_err();
            assert!(matches!(err, InputError::Usage { .. }), "{err}");
            assert!(err.to_string().contains("expected"), "{err}");
        }
    }

    #[test]
    fn missing_file_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let mesh = dir.path().join("m.obj");
        fs::write(&mesh, TRI_OBJ).unwrap();
        let cache = dir.path().join("c.pc2");
        pc2::write(&cache, 3, 1, &[0.0; 9]).unwrap();
        for inputs in [
            vec![dir.path().join("nope.obj")],
            vec![dir.path().join("nope.xyz")],
            vec![mesh.clone(), dir.path().join("nope.pc2")],
            vec![cache.clone(), dir.path().join("nope.obj")],
        ] {
            let err = load_animation(&inputs).unwrap_err();
            assert!(matches!(err, InputError::Io { .. }), "{err}");
            assert!(err.to_string().contains("nope."), "{err}");
            assert!(err.source().is_some());
        }
    }

    #[test]
    fn cache_vertex_count_must_match_mesh() {
        let dir = tempfile::tempdir().unwrap();
        let mesh = dir.path().join("m.obj");
        fs::write(&mesh, TRI_OBJ).unwrap();
        let cache = dir.path().join("c.pc2");
        pc2::write(&cache, 4, 1, &[0.0; 12]).unwrap();
        let err = load_animation(&[mesh, cache]).unwrap_err();
        match &err {
            InputError::VertexCountMismatch {
                cache_vertices,
                mesh_vertices,
                ..
            } => assert_eq!((*cache_vertices, *mesh_vertices), (4, 3)),
            other => panic!("{other}"),
        }
        let msg = err.to_string();
        assert!(msg.contains("c.pc2") && msg.contains("m.obj"), "{msg}");
    }

    #[test]
    fn write_atomic_replaces_and_cleans_up() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.bin");
        write_atomic(&p, b"first").unwrap();
        write_atomic(&p, b"second").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"second");
        let names: Vec<_> = fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 1, "temporary files left behind");
        // Failure (missing directory): nothing is created.
        let bad = dir.path().join("missing").join("out.bin");
        assert!(write_atomic(&bad, b"x").is_err());
        // Failure at rename (target is a non-empty directory): temp removed.
        let target = dir.path().join("adir");
        fs::create_dir(&target).unwrap();
        fs::write(target.join("keep"), b"k").unwrap();
        assert!(write_atomic(&target, b"x").is_err());
        let names: Vec<_> = fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 2, "temporary files left behind");
    }

    /// Mutated and truncated valid files: every reader returns, never panics.
    #[test]
    fn no_panic_on_corrupt_input() {
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let pos: Vec<f32> = (0..4 * 3 * 3).map(|i| i as f32 * 0.1).collect();
        let samples: [(&str, Vec<u8>); 3] = [
            ("a.pc2", pc2::to_bytes(4, 3, &pos).unwrap()),
            ("a.mdd", mdd::to_bytes(4, 3, &pos).unwrap()),
            (
                "a.obj",
                b"v 0 0 0\nv 1 0 0 # c\nv 0 1 0\nv 1 1 0\nf 1/1 2//2 3/3/3\nf -1 -2 -3 4\n"
                    .to_vec(),
            ),
        ];
        let alphabet = b"vf/-#\n\r 0123456789.eE+naif\xff\x00";
        for (name, good) in &samples {
            let path = Path::new(name);
            for _ in 0..3000 {
                let mut b = good.clone();
                for _ in 0..(next() % 4 + 1) {
                    let r = next() as usize;
                    let i = r % (b.len() + 1);
                    match (r >> 32) % 3 {
                        0 if i < b.len() => b[i] = alphabet[(r >> 40) % alphabet.len()],
                        1 => b.insert(i, alphabet[(r >> 40) % alphabet.len()]),
                        _ => b.truncate(i),
                    }
                }
                let _ = pc2::parse(&b, path);
                let _ = mdd::parse(&b, path);
                let _ = obj::parse(&b, path);
            }
        }
    }
}
