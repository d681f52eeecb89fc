//! [`InputError`]: everything that can go wrong while reading an input.

use std::fmt;
use std::io;
use std::path::{Path, PathBuf};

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
    /// A mesh without any face.
    NoTriangles { path: PathBuf },
    /// A glTF file without any animation: nothing moves. `meshes` counts
    /// the scene's mesh nodes, `vertices` and `triangles` what they hold.
    NoAnimation {
        path: PathBuf,
        meshes: usize,
        vertices: usize,
        triangles: usize,
    },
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
    /// Frames `start..end` were asked of a source of `frame_count` frames
    /// ([`crate::source::FrameSource::read_frames`]).
    FrameRange {
        start: usize,
        end: usize,
        frame_count: usize,
    },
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
            NoTriangles { path } => write!(
                f,
                "{}: the mesh has no faces (an animation needs triangles)",
                path.display()
            ),
            NoAnimation {
                path,
                meshes,
                vertices,
                triangles,
            } => write!(
                f,
                "{}: the glTF has no animation ({meshes} mesh{}, {vertices} vertices, \
                 {triangles} triangles, nothing moves): dymesh encodes animated meshes \
                 (skins, morph-target weights or node transforms); for one static frame, \
                 give the mesh as an .obj",
                path.display(),
                if *meshes == 1 { "" } else { "es" }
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
            FrameRange {
                start,
                end,
                frame_count,
            } => write!(
                f,
                "frames {start}..{end} asked of an animation of {frame_count} frames"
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
            Usage { .. } | FrameRange { .. } => None,
            Io { path, .. }
            | Syntax { path, .. }
            | BadNumber { path, .. }
            | NonFiniteCoordinate { path, .. }
            | NonFiniteCachePosition { path, .. }
            | FaceTooFewVertices { path, .. }
            | FaceIndexZero { path, .. }
            | FaceIndexOutOfRange { path, .. }
            | NoTriangles { path }
            | NoAnimation { path, .. }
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
