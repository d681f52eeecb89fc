//! The animation that command-line style inputs describe: which reader
//! each combination of files goes to.

use super::cache::{CacheFile, CacheTime};
use super::error::InputError;
use super::file::{has_extension, read_file};
use super::gltf_import::{self, ImportOptions};
use super::sequence::{self, ObjSequence};
use super::{mdd, obj, pc2};
use crate::source::{FrameSource, Shape};
use crate::Animation;
use std::io;
use std::ops::Range;
use std::path::{Path, PathBuf};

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
/// - one `.gltf` or `.glb` file: its first animation, at its key rate or,
///   for sparse keys, at 30 fps ([`gltf_import::read`] says the rule).
///
/// Anything else is an [`InputError::Usage`].
pub fn load_animation(inputs: &[PathBuf]) -> Result<Animation, InputError> {
    load_animation_with(inputs, &ImportOptions::default())
}

/// [`load_animation`], sampling a glTF input as `gltf` says (frame rate,
/// which animation). For the other inputs `gltf.fps` is the frame rate of
/// the frames (overriding an MDD cache's times; a PC2 cache's start frame
/// is then its start); without it an OBJ sequence or a PC2 cache has no
/// time base.
pub fn load_animation_with(
    inputs: &[PathBuf],
    gltf: &ImportOptions,
) -> Result<Animation, InputError> {
    load_input(inputs, gltf).map(|l| l.animation)
}

/// What [`load_input`] read.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The animation.
    pub animation: Animation,
    /// For a glTF input, which clip was sampled at which rate, and what was
    /// skipped.
    pub gltf: Option<gltf_import::Report>,
}

/// [`load_animation_with`], with the glTF import's [`gltf_import::Report`].
pub fn load_input(inputs: &[PathBuf], gltf: &ImportOptions) -> Result<Loaded, InputError> {
    if let [single] = inputs {
        if !single.is_dir() && (has_extension(single, "gltf") || has_extension(single, "glb")) {
            let (animation, report) = gltf_import::import(single, gltf)?;
            return Ok(Loaded {
                animation,
                gltf: Some(report),
            });
        }
    }
    load_other(inputs, gltf).map(|animation| Loaded {
        animation,
        gltf: None,
    })
}

/// Every input but a glTF.
fn load_other(inputs: &[PathBuf], gltf: &ImportOptions) -> Result<Animation, InputError> {
    match inputs {
        [] => Err(InputError::Usage {
            message: format!("no input given; {USAGE}"),
        }),
        [single] => {
            if single.is_dir() {
                let mut anim = sequence::read(single)?;
                anim.time = CacheTime::Unknown.time_base(gltf.fps);
                Ok(anim)
            } else if has_extension(single, "obj") {
                let mesh = obj::read(single)?;
                Ok(Animation {
                    vertex_count: mesh.vertex_count(),
                    frame_count: 1,
                    positions: mesh.positions,
                    triangles: mesh.triangles,
                    groups: mesh.groups,
                    time: CacheTime::Unknown.time_base(gltf.fps),
                })
            } else if !single.exists() {
                Err(InputError::io(
                    single,
                    io::Error::new(io::ErrorKind::NotFound, "no such file or directory"),
                ))
            } else {
                Err(InputError::Usage {
                    message: format!(
                        "{}: not a directory, an .obj, a .gltf or a .glb file; {USAGE}",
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
            load_mesh_and_cache(mesh_path, cache_path, gltf.fps)
        }
        _ => Err(InputError::Usage {
            message: format!("{} inputs given; {USAGE}", inputs.len()),
        }),
    }
}

/// An OBJ mesh whose positions stay in a PC2 or MDD file, read by frame
/// range: what [`open_stream`] gives for the streaming encoder
/// ([`crate::encode::encode_source`]).
#[derive(Debug)]
pub struct Streamed {
    /// The mesh's triangles, named groups and the frames' time base, with
    /// no positions (`frame_count` 0).
    pub shape: Animation,
    /// The frames, read by range.
    pub frames: StreamedFrames,
    /// For a glTF input, which clip is sampled at which rate, and what was
    /// skipped.
    pub gltf: Option<gltf_import::Report>,
}

impl Streamed {
    /// The [`Shape`] to encode the frames with.
    pub fn shape(&self) -> Shape<'_> {
        Shape::of(&self.shape)
    }
}

/// Where a [`Streamed`] input's frames are read from.
#[derive(Debug)]
pub enum StreamedFrames {
    /// A PC2 or MDD point cache, its header read and checked against the
    /// mesh.
    Cache(CacheFile),
    /// An OBJ sequence, its first frame read.
    Sequence(ObjSequence),
    /// A glTF clip, sampled frame by frame as the frames are asked for.
    Clip(gltf_import::ClipFrames),
}

impl StreamedFrames {
    /// The cache file or the sequence's directory.
    pub fn path(&self) -> &Path {
        match self {
            StreamedFrames::Cache(c) => c.path(),
            StreamedFrames::Sequence(s) => s.path(),
            StreamedFrames::Clip(c) => c.path(),
        }
    }

    fn source(&self) -> &dyn FrameSource {
        match self {
            StreamedFrames::Cache(c) => c,
            StreamedFrames::Sequence(s) => s,
            StreamedFrames::Clip(c) => c,
        }
    }
}

impl FrameSource for StreamedFrames {
    fn vertex_count(&self) -> usize {
        self.source().vertex_count()
    }

    fn frame_count(&self) -> usize {
        self.source().frame_count()
    }

    fn read_frames(&self, range: Range<usize>, out: &mut Vec<f32>) -> Result<(), InputError> {
        self.source().read_frames(range, out)
    }
}

/// For inputs that are an `.obj` mesh and a point cache (as
/// [`load_animation`] takes them, in either order), one directory of OBJ
/// frames or one glTF: the mesh read and the frames opened for reading by
/// frame range, their positions left on disk (or, for a glTF clip, not yet
/// sampled). `None` for any other inputs. `import` as for
/// [`load_animation_with`].
pub fn open_stream(
    inputs: &[PathBuf],
    import: &ImportOptions,
) -> Result<Option<Streamed>, InputError> {
    let fps = import.fps;
    if let [single] = inputs {
        if !single.is_dir() && (has_extension(single, "gltf") || has_extension(single, "glb")) {
            let (clip, shape, report) = gltf_import::open(single, import)?;
            return Ok(Some(Streamed {
                shape,
                frames: StreamedFrames::Clip(clip),
                gltf: Some(report),
            }));
        }
    }
    if let [dir] = inputs {
        if !dir.is_dir() {
            return Ok(None);
        }
        let sequence = sequence::open(dir)?;
        let shape = Animation {
            vertex_count: sequence.vertex_count(),
            frame_count: 0,
            positions: Vec::new(),
            time: CacheTime::Unknown.time_base(fps),
            triangles: sequence.triangles().to_vec(),
            groups: sequence.groups().to_vec(),
        };
        return Ok(Some(Streamed {
            shape,
            frames: StreamedFrames::Sequence(sequence),
            gltf: None,
        }));
    }
    let [a, b] = inputs else {
        return Ok(None);
    };
    let (mesh_path, cache_path) = match (has_extension(a, "obj"), has_extension(b, "obj")) {
        (true, false) => (a, b),
        (false, true) => (b, a),
        _ => return Ok(None),
    };
    if cache_path.is_dir() {
        return Ok(None);
    }
    let head = {
        use std::io::Read;
        let mut head = Vec::with_capacity(pc2::MAGIC.len());
        std::fs::File::open(cache_path)
            .and_then(|f| f.take(pc2::MAGIC.len() as u64).read_to_end(&mut head))
            .map_err(|e| InputError::io(cache_path, e))?;
        head
    };
    let cache = if head.starts_with(pc2::MAGIC) || has_extension(cache_path, "pc2") {
        pc2::open(cache_path)?
    } else if has_extension(cache_path, "mdd") {
        mdd::open(cache_path)?
    } else {
        return Ok(None);
    };
    let mesh = obj::read(mesh_path)?;
    if cache.vertex_count() != mesh.vertex_count() {
        return Err(InputError::VertexCountMismatch {
            path: cache_path.to_path_buf(),
            mesh_path: mesh_path.to_path_buf(),
            cache_vertices: cache.vertex_count(),
            mesh_vertices: mesh.vertex_count(),
        });
    }
    let shape = Animation {
        vertex_count: cache.vertex_count(),
        frame_count: 0,
        positions: Vec::new(),
        time: cache.time().time_base(fps),
        triangles: mesh.triangles,
        groups: mesh.groups,
    };
    Ok(Some(Streamed {
        shape,
        frames: StreamedFrames::Cache(cache),
        gltf: None,
    }))
}

/// An OBJ mesh with a PC2 or MDD cache; `fps` is the frame rate the user
/// gave (see [`CacheTime::time_base`]).
fn load_mesh_and_cache(
    mesh_path: &Path,
    cache_path: &Path,
    fps: Option<f64>,
) -> Result<Animation, InputError> {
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
        time: cache.time.time_base(fps),
        positions: cache.positions,
        triangles: mesh.triangles,
        groups: mesh.groups,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error as _;
    use std::fs;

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
    fn a_streamed_cache_reads_as_the_loaded_one() {
        let dir = tempfile::tempdir().unwrap();
        let obj = dir.path().join("m.obj");
        fs::write(&obj, TRI_OBJ).unwrap();
        let positions: Vec<f32> = (0..4 * 9).map(|i| i as f32).collect();
        for (name, write) in [
            (
                "a.pc2",
                pc2::write as fn(&Path, usize, usize, &[f32]) -> io::Result<()>,
            ),
            ("a.mdd", mdd::write),
        ] {
            let cache = dir.path().join(name);
            write(&cache, 3, 4, &positions).unwrap();
            let inputs = [cache.clone(), obj.clone()];
            let loaded = load_animation_with(&inputs, &ImportOptions::default()).unwrap();
            let s = open_stream(&inputs, &ImportOptions::default())
                .unwrap()
                .expect("a mesh and a cache");
            assert_eq!(s.shape.triangles, loaded.triangles);
            assert_eq!(s.shape.time, loaded.time);
            let mut out = Vec::new();
            s.frames.read_frames(0..4, &mut out).unwrap();
            assert_eq!(out, loaded.positions);
        }
        assert!(
            open_stream(std::slice::from_ref(&obj), &ImportOptions::default())
                .unwrap()
                .is_none()
        );
        let short = dir.path().join("short.pc2");
        pc2::write(&short, 2, 4, &positions[..24]).unwrap();
        assert!(matches!(
            open_stream(&[obj, short], &ImportOptions::default()),
            Err(InputError::VertexCountMismatch { .. })
        ));
    }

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

    /// A glTF input comes with the import's report (which clip, which
    /// rate); other inputs without.
    #[test]
    fn gltf_inputs_carry_their_report() {
        let glb = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/clip-24fps.glb");
        let opts = ImportOptions {
            fps: Some(12.0),
            animation: Some(0),
        };
        let loaded = load_input(std::slice::from_ref(&glb), &opts).unwrap();
        let report = loaded.gltf.expect("a glTF report");
        assert_eq!((report.clip.name.as_str(), report.frames), ("Sway", 42));
        assert_eq!(loaded.animation.frame_count, 42);
        assert_eq!(
            load_animation_with(&[glb], &opts).unwrap(),
            loaded.animation
        );
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("tri.obj");
        fs::write(&p, TRI_OBJ).unwrap();
        assert!(load_input(&[p], &opts).unwrap().gltf.is_none());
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
