//! glTF 2.0 input (`.gltf` / `.glb`): meshes animated by morph-target
//! weights, by a skin, by node transforms, or any mix, sampled into an
//! [`Animation`].
//!
//! # What is read
//!
//! Every mesh node of the default scene (or of the first scene), depth
//! first, and in each node every triangle primitive in order: vertices are
//! concatenated in that order, which is also the order in which three.js
//! lists them. A mesh used by several nodes is read once per node.
//!
//! - TRIANGLES (mode 4) primitives are taken as they are, every triangle kept.
//! - TRIANGLE_STRIP (mode 5) and TRIANGLE_FAN (mode 6) primitives are turned
//!   into triangles by the glTF rule: strip triangle `i` is
//!   `(v[i], v[i + 1 + i % 2], v[i + 2 - i % 2])` (the winding alternates),
//!   fan triangle `i` is `(v[i + 1], v[i + 2], v[0])`. A strip or fan
//!   triangle that uses one vertex twice (the joins between strip rows,
//!   restarts) has no area and is not drawn; it is dropped, and
//!   [`Report::dropped_degenerate`] counts them. The vertices stay.
//! - POINTS and LINES / LINE_LOOP / LINE_STRIP primitives, and primitives
//!   without POSITION, are skipped (their vertices are not part of the
//!   animation), each listed in [`Report::skipped`].
//!
//! # Groups
//!
//! Every triangle primitive of every mesh node becomes one
//! [`Group`] of [`Animation::groups`]: its vertices and
//! triangles, consecutive in the concatenated animation. Its name is the
//! mesh's name, or if the mesh has none the node's, or if neither has one
//! `mesh N` (N: the mesh's index in the file); when the mesh has several
//! primitives, `/` and the primitive's material name (or, without one, its
//! index in the mesh) follow: `Body/Skin`, `Body/Cloth`, `Eyes`, `Rock/1`. A
//! name already given to an earlier group (a mesh used by two nodes, two
//! primitives with one material) gets `#2`, `#3`, ... appended.
//!
//! # Which animation, and when its frames are
//!
//! One animation (clip) of the file is sampled: [`ImportOptions::animation`],
//! by default the first (index 0); [`Report`] says which one was taken and
//! lists every clip of the file. A file without any animation is refused
//! ([`InputError::NoAnimation`]): there is nothing to encode as a dynamic
//! mesh. Frame `i` is at `start + i / rate`, with `start` the clip's first
//! keyframe time, for `i = 0 ..= floor((end - start) * rate + 1e-6)`, `end`
//! its last keyframe time (three.js's `AnimationClip` span, and the rule of
//! `shared/tools/threeref`); [`Animation::time`] holds the rate and start.
//!
//! The rate is [`ImportOptions::fps`] if given. Otherwise it is the clip's
//! key rate (one over the smallest spacing of its keyframes, as an exact
//! fraction: 24.00009 fps from float32 key times is 24/1, 29.97 is
//! 30000/1001; at most [`MAX_FPS`]) when that is at least [`MIN_KEY_FPS`]
//! (20 fps), or, when the clip has a CUBICSPLINE sampler, at least
//! [`DEFAULT_FPS`] (30 fps). Sparser keys are sampled at [`DEFAULT_FPS`], so
//! that the motion between them (a slerp, a skin, a cubic curve) is kept: a
//! cubic-spline clip with 2 keys over 10.4 s gives 312 frames at 30 fps, not
//! 2. [`Clip::sampling`] applies the rule; [`RateRule`] says which case held.
//!
//! # Sampling
//!
//! Sampling follows the glTF rules: STEP, LINEAR (spherical for rotations)
//! and CUBICSPLINE samplers; a skinned mesh's vertices are
//! `sum_j weight_j * global(joint_j) * inverse_bind_j * position`, with the
//! morph targets applied first; an unskinned mesh moves with its node.

use super::error::InputError;
use super::file::read_file;
use crate::source::{check_range, FrameSource};
use crate::{Animation, FrameRate, Group, TimeBase};
use gltf::animation::{Interpolation, Property};
use gltf::mesh::Mode;
use rayon::prelude::*;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// The highest frame rate inferred from keyframe times.
pub const MAX_FPS: f64 = 240.0;

/// The lowest key rate (frames per second) sampled as it is; sparser keys
/// are sampled at [`DEFAULT_FPS`].
pub const MIN_KEY_FPS: f64 = 20.0;

/// The rate of clips whose keys are sparse (below [`MIN_KEY_FPS`], or below
/// this rate for a clip with a CUBICSPLINE sampler): 30 fps.
pub const DEFAULT_FPS: FrameRate = FrameRate {
    numerator: 30,
    denominator: 1,
};

/// Most frames an import produces: the format's.
pub use dymesh_decoder::limits::MAX_FRAMES;

/// Import settings.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ImportOptions {
    /// Sampling rate; `None` for the rule of the module doc. Taken as an
    /// exact fraction ([`FrameRate::from_fps`]).
    pub fps: Option<f64>,
    /// Index of the glTF animation to sample (default 0).
    pub animation: Option<usize>,
}

/// Why a clip is sampled at its rate (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RateRule {
    /// The rate was given ([`ImportOptions::fps`]).
    Given,
    /// The clip's own key rate.
    KeyRate,
    /// Keys sparser than [`MIN_KEY_FPS`] (or a single key time):
    /// [`DEFAULT_FPS`].
    SparseKeys,
    /// A CUBICSPLINE clip keyed sparser than [`DEFAULT_FPS`]: [`DEFAULT_FPS`].
    CubicSpline,
}

impl RateRule {
    /// The rule in a few words, for reports.
    pub fn describe(self) -> &'static str {
        match self {
            RateRule::Given => "as asked",
            RateRule::KeyRate => "the key rate",
            RateRule::SparseKeys => "keys sparser than 20 fps: the default rate",
            RateRule::CubicSpline => "cubic-spline keys sparser than 30 fps: the default rate",
        }
    }

    /// A short name, for JSON: `given`, `key_rate`, `sparse_keys`, `cubic_spline`.
    pub fn name(self) -> &'static str {
        match self {
            RateRule::Given => "given",
            RateRule::KeyRate => "key_rate",
            RateRule::SparseKeys => "sparse_keys",
            RateRule::CubicSpline => "cubic_spline",
        }
    }
}

/// One animation (clip) of a glTF file, as its keyframes describe it.
#[derive(Debug, Clone, PartialEq)]
pub struct Clip {
    /// Its index in the file.
    pub index: usize,
    /// Its name (empty if it has none).
    pub name: String,
    /// First keyframe time, seconds.
    pub start: f64,
    /// Last keyframe time, seconds.
    pub end: f64,
    /// Channels (animated node properties).
    pub channels: usize,
    /// The most keyframes of one channel.
    pub keys: usize,
    /// The interpolations its samplers use, each once: `STEP`, `LINEAR`,
    /// `CUBICSPLINE`.
    pub interpolations: Vec<&'static str>,
    /// One over the smallest spacing of its keyframes, as an exact fraction
    /// (see the module doc); `None` if all keys are at one time.
    pub key_rate: Option<FrameRate>,
}

impl Clip {
    /// `end - start`, seconds.
    pub fn duration(&self) -> f64 {
        if self.end > self.start {
            self.end - self.start
        } else {
            0.0
        }
    }

    fn cubic(&self) -> bool {
        self.interpolations.contains(&"CUBICSPLINE")
    }

    /// The rate the clip is sampled at, with `fps` given or not, and why;
    /// `None` if `fps` is not a positive rate of at most 2^20.
    pub fn sampling(&self, fps: Option<f64>) -> Option<(FrameRate, RateRule)> {
        if let Some(f) = fps {
            return FrameRate::from_fps(f).map(|r| (r, RateRule::Given));
        }
        let floor = if self.cubic() {
            DEFAULT_FPS.fps()
        } else {
            MIN_KEY_FPS
        };
        Some(match self.key_rate {
            Some(k) if k.fps() >= floor => (k, RateRule::KeyRate),
            _ if self.cubic() && self.key_rate.is_some() => (DEFAULT_FPS, RateRule::CubicSpline),
            _ => (DEFAULT_FPS, RateRule::SparseKeys),
        })
    }

    /// The frames at `rate`: `floor(duration * rate + 1e-6) + 1` (as a
    /// float, so that a huge count can be refused before it is allocated).
    pub fn frames_at(&self, rate: FrameRate) -> f64 {
        if self.end > self.start {
            (self.duration() * rate.fps() + 1e-6).floor() + 1.0
        } else {
            1.0
        }
    }
}

/// A primitive the import left out.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SkippedPrimitive {
    /// The name its group would have had (see the module doc).
    pub name: String,
    /// Why: `POINTS`, `LINES`, `LINE_LOOP`, `LINE_STRIP` or `no POSITION`.
    pub reason: &'static str,
}

/// What an import read and chose beside the animation.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// The clip sampled.
    pub clip: Clip,
    /// Its sampling rate.
    pub rate: FrameRate,
    /// Why that rate.
    pub rate_rule: RateRule,
    /// Frames sampled.
    pub frames: usize,
    /// Every clip of the file, in file order (the sampled one included).
    pub clips: Vec<Clip>,
    /// Primitives left out (points, lines, no positions).
    pub skipped: Vec<SkippedPrimitive>,
    /// Index-degenerate strip and fan triangles dropped.
    pub dropped_degenerate: usize,
    /// Where each group of the animation comes from, by group index.
    pub sources: Vec<GroupSource>,
}

/// The glTF primitive a group of the animation was read from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GroupSource {
    /// The node that instantiates the mesh (index into `nodes`).
    pub node: usize,
    /// Index into `meshes`.
    pub mesh: usize,
    /// Index into that mesh's `primitives`.
    pub primitive: usize,
}

/// One mesh of a glTF file, for [`summary`].
#[derive(Debug, Clone, PartialEq)]
pub struct MeshSummary {
    /// Its index in the file.
    pub index: usize,
    /// Its name (empty if it has none).
    pub name: String,
    /// The scene nodes that show it (empty: not in the scene, not read).
    pub nodes: Vec<String>,
    /// Primitives of every mode.
    pub primitives: usize,
    /// Vertices of its triangle primitives (once, not per node).
    pub vertices: usize,
    /// Triangles of its triangle primitives, strips and fans converted.
    pub triangles: usize,
    /// Morph targets (the most of one primitive).
    pub morph_targets: usize,
    /// Whether a scene node showing it has a skin.
    pub skinned: bool,
    /// The modes of its primitives that are not triangles (`POINTS`, ...).
    pub skipped_modes: Vec<&'static str>,
}

/// A glTF file's meshes and animations, as `dymesh info` lists them.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Every mesh of the file.
    pub meshes: Vec<MeshSummary>,
    /// Every animation of the file.
    pub clips: Vec<Clip>,
    /// Vertices an import reads (every mesh node of the scene).
    pub vertices: usize,
    /// Triangles an import reads.
    pub triangles: usize,
    /// `asset.copyright`: the credit the file carries.
    pub copyright: Option<String>,
    /// `asset.generator`.
    pub generator: Option<String>,
}

fn bad(path: &Path, message: impl Into<String>) -> InputError {
    InputError::BadHeader {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// A parsed glTF with its buffers.
pub(crate) struct Source {
    pub(crate) doc: gltf::Document,
    pub(crate) buffers: Vec<gltf::buffer::Data>,
}

impl Source {
    pub(crate) fn parse(
        bytes: &[u8],
        base: Option<&Path>,
        path: &Path,
    ) -> Result<Source, InputError> {
        let gltf = gltf::Gltf::from_slice(bytes)
            .map_err(|e| bad(path, format!("not a valid glTF: {e}")))?;
        let buffers = gltf::import_buffers(&gltf.document, base, gltf.blob.clone())
            .map_err(|e| bad(path, format!("glTF buffers: {e}")))?;
        Ok(Source {
            doc: gltf.document,
            buffers,
        })
    }

    fn read(path: &Path) -> Result<Source, InputError> {
        Source::parse(&read_file(path)?, path.parent(), path)
    }

    pub(crate) fn data(&self) -> Vec<&[u8]> {
        self.buffers.iter().map(|b| &b.0[..]).collect()
    }
}

/// Reads a glTF or GLB file (with its external buffers) into an animation.
///
/// ```no_run
/// use dymesh_encoder::{encode, io::gltf_import, Options};
/// let opts = gltf_import::ImportOptions { fps: Some(30.0), animation: None };
/// let anim = gltf_import::read("walk.glb".as_ref(), &opts).unwrap();
/// let dym = encode(&anim, &Options::default()).unwrap();
/// std::fs::write("walk.dym", &dym.bytes).unwrap();
/// ```
pub fn read(path: &Path, opts: &ImportOptions) -> Result<Animation, InputError> {
    import(path, opts).map(|(anim, _)| anim)
}

/// [`read`], with the [`Report`] of what was sampled and skipped.
pub fn import(path: &Path, opts: &ImportOptions) -> Result<(Animation, Report), InputError> {
    let src = Source::read(path)?;
    sample(&src.doc, &src.data(), opts, path)
}

/// Opens one clip of a glTF or GLB file for sampling by frame range (see
/// [`ClipFrames`]), as [`import`] reads it but without sampling it: the
/// clip's frames, the animation without positions (`frame_count` 0:
/// triangles, groups, time base) and the [`Report`]. What the streaming
/// encoder reads a long clip with.
pub fn open(
    path: &Path,
    opts: &ImportOptions,
) -> Result<(ClipFrames, Animation, Report), InputError> {
    let src = Source::read(path)?;
    open_clip(&src.doc, &src.data(), opts, path)
}

/// Reads a glTF or GLB held in memory (buffers must be embedded: GLB blob or
/// `data:` URIs).
pub fn read_slice(bytes: &[u8], opts: &ImportOptions) -> Result<Animation, InputError> {
    import_slice(bytes, opts).map(|(anim, _)| anim)
}

/// [`read_slice`], with the [`Report`].
pub fn import_slice(bytes: &[u8], opts: &ImportOptions) -> Result<(Animation, Report), InputError> {
    let path = Path::new("<memory>");
    let src = Source::parse(bytes, None, path)?;
    sample(&src.doc, &src.data(), opts, path)
}

/// The meshes and animations of a glTF or GLB file, without sampling.
pub fn summary(path: &Path) -> Result<Summary, InputError> {
    let src = Source::read(path)?;
    let data = src.data();
    let doc = &src.doc;
    let get = |b: gltf::Buffer<'_>| data.get(b.index()).copied();
    let order = scene_nodes(doc);
    let nodes: Vec<gltf::Node<'_>> = doc.nodes().collect();
    let mut meshes = vec![];
    for mesh in doc.meshes() {
        let mut m = MeshSummary {
            index: mesh.index(),
            name: mesh.name().unwrap_or("").to_string(),
            nodes: vec![],
            primitives: mesh.primitives().len(),
            vertices: 0,
            triangles: 0,
            morph_targets: 0,
            skinned: false,
            skipped_modes: vec![],
        };
        for p in mesh.primitives() {
            let Some(kind) = triangle_mode(p.mode()) else {
                let name = mode_name(p.mode());
                if !m.skipped_modes.contains(&name) {
                    m.skipped_modes.push(name);
                }
                continue;
            };
            let r = p.reader(get);
            let Some(pos) = r.read_positions() else {
                continue;
            };
            let n = pos.len();
            let idx = indices(&r, n);
            m.vertices += n;
            m.triangles += triangles_of(kind, &idx).0.len();
            m.morph_targets = m.morph_targets.max(p.morph_targets().len());
        }
        for &ni in &order {
            let node = &nodes[ni];
            if node.mesh().map(|x| x.index()) == Some(mesh.index()) {
                m.nodes.push(node_name(node));
                m.skinned |= node.skin().is_some();
            }
        }
        meshes.push(m);
    }
    let mut vertices = 0;
    let mut triangles = 0;
    for &ni in &order {
        if let Some(mi) = nodes[ni].mesh().map(|m| m.index()) {
            vertices += meshes[mi].vertices;
            triangles += meshes[mi].triangles;
        }
    }
    let asset = &doc.as_json().asset;
    Ok(Summary {
        meshes,
        clips: clips(doc, &data),
        vertices,
        triangles,
        copyright: asset.copyright.clone(),
        generator: asset.generator.clone(),
    })
}

fn node_name(node: &gltf::Node<'_>) -> String {
    match node.name() {
        Some(n) if !n.is_empty() => n.to_string(),
        _ => format!("node {}", node.index()),
    }
}

/// The nodes of the default scene (or the first), depth first.
fn scene_nodes(doc: &gltf::Document) -> Vec<usize> {
    let Some(scene) = doc.default_scene().or_else(|| doc.scenes().next()) else {
        return vec![];
    };
    let mut order = vec![];
    let mut seen = vec![false; doc.nodes().count()];
    let mut stack: Vec<gltf::Node<'_>> = scene.nodes().collect();
    stack.reverse();
    while let Some(n) = stack.pop() {
        // A node reached twice (not a tree: invalid glTF) is read once.
        if std::mem::replace(&mut seen[n.index()], true) {
            continue;
        }
        order.push(n.index());
        let mut children: Vec<_> = n.children().collect();
        children.reverse();
        stack.extend(children);
    }
    order
}

/// How a primitive's indices make triangles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum TriangleMode {
    List,
    Strip,
    Fan,
}

fn triangle_mode(mode: Mode) -> Option<TriangleMode> {
    match mode {
        Mode::Triangles => Some(TriangleMode::List),
        Mode::TriangleStrip => Some(TriangleMode::Strip),
        Mode::TriangleFan => Some(TriangleMode::Fan),
        _ => None,
    }
}

fn mode_name(mode: Mode) -> &'static str {
    match mode {
        Mode::Points => "POINTS",
        Mode::Lines => "LINES",
        Mode::LineLoop => "LINE_LOOP",
        Mode::LineStrip => "LINE_STRIP",
        Mode::Triangles => "TRIANGLES",
        Mode::TriangleStrip => "TRIANGLE_STRIP",
        Mode::TriangleFan => "TRIANGLE_FAN",
    }
}

/// A primitive's index list (`0..n` when it has none).
fn indices<'a, 's, F>(r: &gltf::mesh::Reader<'a, 's, F>, n: usize) -> Vec<u32>
where
    F: Clone + Fn(gltf::Buffer<'a>) -> Option<&'s [u8]>,
{
    match r.read_indices() {
        Some(i) => i.into_u32().collect(),
        None => (0..n as u32).collect(),
    }
}

/// The triangles that `indices` make in `mode` (glTF 2.0, section 3.7.2.1),
/// and how many index-degenerate strip or fan triangles were dropped (none
/// are dropped from a triangle list). Incomplete trailing indices are
/// ignored.
fn triangles_of(mode: TriangleMode, indices: &[u32]) -> (Vec<[u32; 3]>, usize) {
    let n = indices.len();
    let all: Vec<[u32; 3]> = match mode {
        TriangleMode::List => {
            let t = indices
                .chunks_exact(3)
                .map(|t| [t[0], t[1], t[2]])
                .collect();
            return (t, 0);
        }
        TriangleMode::Strip => (0..n.saturating_sub(2))
            .map(|i| {
                let o = i % 2;
                [indices[i], indices[i + 1 + o], indices[i + 2 - o]]
            })
            .collect(),
        TriangleMode::Fan => (0..n.saturating_sub(2))
            .map(|i| [indices[i + 1], indices[i + 2], indices[0]])
            .collect(),
    };
    let before = all.len();
    let kept: Vec<[u32; 3]> = all
        .into_iter()
        .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
        .collect();
    let dropped = before - kept.len();
    (kept, dropped)
}

/// The group name of primitive `prim` of `mesh` shown by `node` (module
/// doc), before it is made unique.
fn group_name(mesh: &gltf::Mesh<'_>, node: &gltf::Node<'_>, prim: &gltf::Primitive<'_>) -> String {
    let base = match (mesh.name(), node.name()) {
        (Some(m), _) if !m.is_empty() => m.to_string(),
        (_, Some(n)) if !n.is_empty() => n.to_string(),
        _ => format!("mesh {}", mesh.index()),
    };
    if mesh.primitives().len() > 1 {
        match prim.material().name() {
            Some(m) if !m.is_empty() => format!("{base}/{m}"),
            _ => format!("{base}/{}", prim.index()),
        }
    } else {
        base
    }
}

/// `name`, or `name#2`, `name#3`, ... if it is taken.
fn unique_name(name: String, taken: &[Group]) -> String {
    let used = |n: &str| taken.iter().any(|g| g.name == n);
    if !used(&name) {
        return name;
    }
    (2..)
        .map(|k| format!("{name}#{k}"))
        .find(|n| !used(n))
        .expect("a free name")
}

fn interpolation_name(i: Interpolation) -> &'static str {
    match i {
        Interpolation::Step => "STEP",
        Interpolation::Linear => "LINEAR",
        Interpolation::CubicSpline => "CUBICSPLINE",
    }
}

/// One over the smallest keyframe spacing, as an exact fraction: within
/// 1e-4 of a whole or an NTSC (n * 1000/1001) rate it is that rate (float32
/// key times are not exact), else to a thousandth; at most [`MAX_FPS`].
fn key_rate(min_dt: f64) -> Option<FrameRate> {
    if !(min_dt.is_finite() && min_dt > 0.0) {
        return None;
    }
    let raw = 1.0 / min_dt;
    if raw >= MAX_FPS {
        return FrameRate::from_fps(MAX_FPS);
    }
    let near = |x: f64| x.round() >= 1.0 && (x - x.round()).abs() <= 1e-4 * x;
    let fps = if near(raw) {
        raw.round()
    } else if near(raw * 1.001) {
        (raw * 1.001).round() / 1.001
    } else {
        raw
    };
    FrameRate::from_fps(fps)
}

/// Every animation of the file, from its channels' keyframe times (a
/// channel whose times or values cannot be read is not counted).
fn clips(doc: &gltf::Document, data: &[&[u8]]) -> Vec<Clip> {
    let get = |b: gltf::Buffer<'_>| data.get(b.index()).copied();
    doc.animations()
        .map(|anim| {
            let mut clip = Clip {
                index: anim.index(),
                name: anim.name().unwrap_or("").to_string(),
                start: f64::INFINITY,
                end: f64::NEG_INFINITY,
                channels: anim.channels().count(),
                keys: 0,
                interpolations: vec![],
                key_rate: None,
            };
            let mut min_dt = f64::INFINITY;
            for ch in anim.channels() {
                let r = ch.reader(get);
                let (Some(inputs), Some(_)) = (r.read_inputs(), r.read_outputs()) else {
                    continue;
                };
                let times: Vec<f64> = inputs.map(f64::from).collect();
                let (Some(&first), Some(&last)) = (times.first(), times.last()) else {
                    continue;
                };
                clip.start = clip.start.min(first);
                clip.end = clip.end.max(last);
                clip.keys = clip.keys.max(times.len());
                let name = interpolation_name(ch.sampler().interpolation());
                if !clip.interpolations.contains(&name) {
                    clip.interpolations.push(name);
                }
                for w in times.windows(2) {
                    let dt = w[1] - w[0];
                    if dt > 1e-6 {
                        min_dt = min_dt.min(dt);
                    }
                }
            }
            if !clip.start.is_finite() {
                (clip.start, clip.end) = (0.0, 0.0);
            }
            clip.key_rate = key_rate(min_dt);
            clip
        })
        .collect()
}

fn clip_list(clips: &[Clip]) -> String {
    let names: Vec<String> = clips
        .iter()
        .map(|c| {
            if c.name.is_empty() {
                c.index.to_string()
            } else {
                format!("{} {}", c.index, c.name)
            }
        })
        .collect();
    names.join(", ")
}

type Mat4 = [[f64; 4]; 4]; // column-major: m[col][row]

const IDENTITY: Mat4 = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
    [0.0, 0.0, 0.0, 1.0],
];

fn mul(a: &Mat4, b: &Mat4) -> Mat4 {
    let mut m = [[0.0; 4]; 4];
    for (c, col) in m.iter_mut().enumerate() {
        for (r, x) in col.iter_mut().enumerate() {
            *x = (0..4).map(|k| a[k][r] * b[c][k]).sum();
        }
    }
    m
}

fn transform(m: &Mat4, p: [f64; 3]) -> [f64; 3] {
    let mut o = [0.0; 3];
    for (r, x) in o.iter_mut().enumerate() {
        *x = m[0][r] * p[0] + m[1][r] * p[1] + m[2][r] * p[2] + m[3][r];
    }
    o
}

/// `T * R * S` from translation, unit quaternion (x, y, z, w) and scale.
fn trs(t: [f64; 3], q: [f64; 4], s: [f64; 3]) -> Mat4 {
    let [x, y, z, w] = q;
    let r = [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y + z * w),
            2.0 * (x * z - y * w),
        ],
        [
            2.0 * (x * y - z * w),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z + x * w),
        ],
        [
            2.0 * (x * z + y * w),
            2.0 * (y * z - x * w),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ];
    let mut m = IDENTITY;
    for c in 0..3 {
        for row in 0..3 {
            m[c][row] = r[c][row] * s[c];
        }
    }
    m[3] = [t[0], t[1], t[2], 1.0];
    m
}

/// One sampler: keyframe times and values (`width` numbers per keyframe;
/// three times that for CUBICSPLINE: in-tangent, value, out-tangent).
struct Sampler {
    times: Vec<f64>,
    values: Vec<f64>,
    width: usize,
    interpolation: Interpolation,
    rotation: bool,
}

impl Sampler {
    fn value(&self, key: usize, part: usize) -> &[f64] {
        let w = self.width;
        match self.interpolation {
            Interpolation::CubicSpline => &self.values[(3 * key + part) * w..][..w],
            _ => &self.values[key * w..][..w],
        }
    }

    fn at(&self, t: f64) -> Vec<f64> {
        let n = self.times.len();
        // Sampling times are computed in f64, keyframe times are f32: a
        // sample this close to a keyframe is taken at the keyframe.
        let eps = 1e-6 * t.abs().max(1.0);
        if t <= self.times[0] + eps || n == 1 {
            return self.value(0, 1).to_vec();
        }
        if t >= self.times[n - 1] - eps {
            return self.value(n - 1, 1).to_vec();
        }
        let i = self.times.partition_point(|&x| x <= t + eps) - 1;
        let (t0, t1) = (self.times[i], self.times[i + 1]);
        let dt = t1 - t0;
        let s = if dt > 0.0 {
            ((t - t0) / dt).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let mut out = match self.interpolation {
            Interpolation::Step => self.value(i, 1).to_vec(),
            Interpolation::Linear => {
                let (a, b) = (self.value(i, 1), self.value(i + 1, 1));
                if self.rotation {
                    return slerp(a, b, s);
                }
                a.iter().zip(b).map(|(x, y)| x + (y - x) * s).collect()
            }
            Interpolation::CubicSpline => {
                let (p0, m0) = (self.value(i, 1), self.value(i, 2));
                let (p1, m1) = (self.value(i + 1, 1), self.value(i + 1, 0));
                let (s2, s3) = (s * s, s * s * s);
                (0..self.width)
                    .map(|j| {
                        (2.0 * s3 - 3.0 * s2 + 1.0) * p0[j]
                            + (s3 - 2.0 * s2 + s) * dt * m0[j]
                            + (-2.0 * s3 + 3.0 * s2) * p1[j]
                            + (s3 - s2) * dt * m1[j]
                    })
                    .collect()
            }
        };
        if self.rotation {
            normalize(&mut out);
        }
        out
    }
}

fn normalize(q: &mut [f64]) {
    let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    if n > 0.0 {
        q.iter_mut().for_each(|x| *x /= n);
    }
}

fn slerp(a: &[f64], b: &[f64], s: f64) -> Vec<f64> {
    let mut d: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
    let sign = if d < 0.0 { -1.0 } else { 1.0 };
    d *= sign;
    let (wa, wb) = if d > 0.9995 {
        (1.0 - s, s)
    } else {
        let theta = d.clamp(-1.0, 1.0).acos();
        let sin = theta.sin();
        (((1.0 - s) * theta).sin() / sin, (s * theta).sin() / sin)
    };
    let mut q: Vec<f64> = a
        .iter()
        .zip(b)
        .map(|(x, y)| wa * x + wb * sign * y)
        .collect();
    normalize(&mut q);
    q
}

/// A node's animatable state.
#[derive(Clone)]
struct NodeState {
    t: [f64; 3],
    r: [f64; 4],
    s: [f64; 3],
    weights: Option<Vec<f64>>,
}

/// One triangle primitive as read: positions, morph targets, skin.
struct Prim {
    node: usize,
    mesh: usize,
    primitive: usize,
    first_vertex: usize,
    positions: Vec<[f64; 3]>,
    targets: Vec<Vec<[f64; 3]>>,
    /// Per vertex, its (joint slot, weight) pairs with nonzero weight.
    skin: Option<Vec<Vec<(usize, f64)>>>,
    /// Inverse bind matrices by joint slot.
    inverse_bind: Vec<Mat4>,
    /// The skin's joint nodes by slot.
    joints: Vec<usize>,
}

/// The triangle primitives of the scene's mesh nodes, concatenated.
struct Geometry {
    prims: Vec<Prim>,
    triangles: Vec<[u32; 3]>,
    groups: Vec<Group>,
    skipped: Vec<SkippedPrimitive>,
    dropped_degenerate: usize,
    vertex_count: usize,
    /// Mesh nodes of the scene.
    mesh_nodes: usize,
}

fn geometry(doc: &gltf::Document, data: &[&[u8]], path: &Path) -> Result<Geometry, InputError> {
    let get = |b: gltf::Buffer<'_>| data.get(b.index()).copied();
    if doc.scenes().next().is_none() {
        return Err(bad(path, "the glTF has no scene"));
    }
    let nodes: Vec<gltf::Node<'_>> = doc.nodes().collect();
    let mut g = Geometry {
        prims: vec![],
        triangles: vec![],
        groups: vec![],
        skipped: vec![],
        dropped_degenerate: 0,
        vertex_count: 0,
        mesh_nodes: 0,
    };
    for ni in scene_nodes(doc) {
        let node = &nodes[ni];
        let Some(mesh) = node.mesh() else { continue };
        g.mesh_nodes += 1;
        for p in mesh.primitives() {
            let name = group_name(&mesh, node, &p);
            let Some(kind) = triangle_mode(p.mode()) else {
                g.skipped.push(SkippedPrimitive {
                    name,
                    reason: mode_name(p.mode()),
                });
                continue;
            };
            let r = p.reader(get);
            let Some(pos) = r.read_positions() else {
                g.skipped.push(SkippedPrimitive {
                    name,
                    reason: "no POSITION",
                });
                continue;
            };
            let positions: Vec<[f64; 3]> = pos.map(|q| q.map(f64::from)).collect();
            let n = positions.len();
            let idx = indices(&r, n);
            if idx.iter().any(|&i| i as usize >= n) {
                return Err(bad(
                    path,
                    format!("{name}: a triangle index is out of range"),
                ));
            }
            let (tris, dropped) = triangles_of(kind, &idx);
            g.dropped_degenerate += dropped;
            let first_triangle = g.triangles.len();
            let offset = g.vertex_count as u32;
            g.triangles
                .extend(tris.iter().map(|t| t.map(|i| i + offset)));
            let targets: Vec<Vec<[f64; 3]>> = r
                .read_morph_targets()
                .map(|(p, _, _)| match p {
                    Some(p) => p.map(|q| q.map(f64::from)).collect(),
                    None => vec![[0.0; 3]; n],
                })
                .collect();
            if targets.iter().any(|t| t.len() != n) {
                return Err(bad(
                    path,
                    format!("{name}: a morph target's length differs from POSITION's"),
                ));
            }
            let mut prim = Prim {
                node: ni,
                mesh: mesh.index(),
                primitive: p.index(),
                first_vertex: g.vertex_count,
                positions,
                targets,
                skin: None,
                inverse_bind: vec![],
                joints: vec![],
            };
            if let Some(skin) = node.skin() {
                let joints: Vec<usize> = skin.joints().map(|j| j.index()).collect();
                let ibm: Vec<Mat4> = match skin.reader(get).read_inverse_bind_matrices() {
                    Some(m) => m.map(|m| m.map(|c| c.map(f64::from))).collect(),
                    None => vec![IDENTITY; joints.len()],
                };
                if ibm.len() < joints.len() {
                    return Err(bad(
                        path,
                        "a skin has fewer inverse bind matrices than joints",
                    ));
                }
                let mut influence = vec![vec![]; n];
                let mut set = 0;
                while let (Some(j), Some(w)) = (r.read_joints(set), r.read_weights(set)) {
                    for ((inf, j), w) in influence.iter_mut().zip(j.into_u16()).zip(w.into_f32()) {
                        for k in 0..4 {
                            if w[k] != 0.0 {
                                let slot = j[k] as usize;
                                if slot >= joints.len() {
                                    return Err(bad(
                                        path,
                                        format!("{name}: a joint index is out of range"),
                                    ));
                                }
                                inf.push((slot, f64::from(w[k])));
                            }
                        }
                    }
                    set += 1;
                }
                if set > 0 {
                    prim.skin = Some(influence);
                    prim.inverse_bind = ibm[..joints.len()].to_vec();
                    prim.joints = joints;
                }
            }
            let name = unique_name(name, &g.groups);
            g.groups.push(Group {
                name,
                vertices: offset..offset + n as u32,
                triangles: first_triangle as u32..g.triangles.len() as u32,
            });
            g.prims.push(prim);
            g.vertex_count += n;
            if g.vertex_count > u32::MAX as usize / 2 {
                return Err(bad(path, "too many vertices"));
            }
        }
    }
    if g.vertex_count == 0 || g.triangles.is_empty() {
        if g.skipped.is_empty() {
            return Err(InputError::NoTriangles {
                path: path.to_path_buf(),
            });
        }
        let what: Vec<String> = g
            .skipped
            .iter()
            .map(|s| format!("{} ({})", s.name, s.reason))
            .collect();
        return Err(bad(
            path,
            format!(
                "no triangles to encode: the scene's primitives are not triangles: {}",
                what.join(", ")
            ),
        ));
    }
    Ok(g)
}

/// The channels of animation `which`, checked.
fn channels(
    anim: &gltf::Animation<'_>,
    data: &[&[u8]],
    path: &Path,
) -> Result<Vec<(usize, Property, Sampler)>, InputError> {
    let get = |b: gltf::Buffer<'_>| data.get(b.index()).copied();
    let which = anim.index();
    let mut channels = vec![];
    for ch in anim.channels() {
        let r = ch.reader(get);
        let (Some(inputs), Some(outputs)) = (r.read_inputs(), r.read_outputs()) else {
            continue;
        };
        let times: Vec<f64> = inputs.map(f64::from).collect();
        use gltf::animation::util::ReadOutputs;
        let cubic = ch.sampler().interpolation() == Interpolation::CubicSpline;
        let (values, width, rotation): (Vec<f64>, usize, bool) = match outputs {
            ReadOutputs::Translations(v) | ReadOutputs::Scales(v) => {
                (v.flatten().map(f64::from).collect(), 3, false)
            }
            ReadOutputs::Rotations(v) => (v.into_f32().flatten().map(f64::from).collect(), 4, true),
            ReadOutputs::MorphTargetWeights(v) => {
                let v: Vec<f64> = v.into_f32().map(f64::from).collect();
                let keys = times.len().max(1);
                let per = if cubic { 3 * keys } else { keys };
                let w = v.len() / per;
                (v, w, false)
            }
        };
        let per_key = if cubic { 3 * width } else { width };
        if times.is_empty()
            || width == 0
            || values.len() != times.len() * per_key
            || times.iter().any(|t| !t.is_finite())
            || times.windows(2).any(|w| w[1] < w[0])
        {
            return Err(bad(
                path,
                format!("animation {which}: a sampler's keyframes are inconsistent"),
            ));
        }
        channels.push((
            ch.target().node().index(),
            ch.target().property(),
            Sampler {
                times,
                values,
                width,
                interpolation: ch.sampler().interpolation(),
                rotation,
            },
        ));
    }
    if channels.is_empty() {
        return Err(bad(
            path,
            format!("animation {which} has no channel that can be read"),
        ));
    }
    Ok(channels)
}

/// Opens one clip of a parsed document for sampling (the [`import`] of the
/// module doc, its frames left unsampled): the clip's frames, the
/// animation without positions (`frame_count` 0: triangles, groups, time
/// base) and the report. `path` names the file in errors.
pub(crate) fn open_clip(
    doc: &gltf::Document,
    data: &[&[u8]],
    opts: &ImportOptions,
    path: &Path,
) -> Result<(ClipFrames, Animation, Report), InputError> {
    let geo = geometry(doc, data, path)?;
    let all = clips(doc, data);
    if all.is_empty() {
        return Err(InputError::NoAnimation {
            path: path.to_path_buf(),
            meshes: geo.mesh_nodes,
            vertices: geo.vertex_count,
            triangles: geo.triangles.len(),
        });
    }
    let which = opts.animation.unwrap_or(0);
    let (Some(clip), Some(anim)) = (all.get(which), doc.animations().nth(which)) else {
        return Err(InputError::Usage {
            message: format!(
                "{}: no animation {which} (the file has {}: {})",
                path.display(),
                all.len(),
                clip_list(&all)
            ),
        });
    };
    let channels = channels(&anim, data, path)?;
    let Some((rate, rate_rule)) = clip.sampling(opts.fps) else {
        return Err(InputError::Usage {
            message: format!(
                "{}: frame rate {} is not a positive number of at most 2^20 frames per second",
                path.display(),
                opts.fps.unwrap_or(f64::NAN)
            ),
        });
    };
    let frames = clip.frames_at(rate);
    if frames > MAX_FRAMES as f64 {
        return Err(bad(
            path,
            format!(
                "animation {which}: {frames} frames at {} fps exceed the limit of {MAX_FRAMES}",
                rate.fps()
            ),
        ));
    }
    let frame_count = frames as usize;
    let fps = rate.fps();
    let t0 = clip.start;
    let nodes: Vec<gltf::Node<'_>> = doc.nodes().collect();
    let node_count = nodes.len();
    let mut parent = vec![None; node_count];
    for n in doc.nodes() {
        for c in n.children() {
            parent[c.index()] = Some(n.index());
        }
    }

    // Rest state of every node.
    let rest: Vec<NodeState> = nodes
        .iter()
        .map(|n| {
            let (t, r, s) = n.transform().decomposed();
            NodeState {
                t: t.map(f64::from),
                r: r.map(f64::from),
                s: s.map(f64::from),
                weights: n
                    .weights()
                    .or_else(|| n.mesh().and_then(|m| m.weights()))
                    .map(|w| w.iter().map(|&x| f64::from(x)).collect()),
            }
        })
        .collect();
    // Nodes with a matrix keep it unless animated (glTF forbids animating them).
    let matrices: Vec<Option<Mat4>> = nodes
        .iter()
        .map(|n| match n.transform() {
            gltf::scene::Transform::Matrix { matrix } => Some(matrix.map(|c| c.map(f64::from))),
            _ => None,
        })
        .collect();

    let sources = geo
        .prims
        .iter()
        .map(|p| GroupSource {
            node: p.node,
            mesh: p.mesh,
            primitive: p.primitive,
        })
        .collect();
    let report = Report {
        sources,
        clip: clip.clone(),
        rate,
        rate_rule,
        frames: frame_count,
        clips: all.clone(),
        skipped: geo.skipped,
        dropped_degenerate: geo.dropped_degenerate,
    };
    let shape = Animation {
        vertex_count: geo.vertex_count,
        frame_count: 0,
        positions: Vec::new(),
        triangles: geo.triangles,
        groups: geo.groups,
        time: Some(TimeBase { rate, start: t0 }),
    };
    let frames = ClipFrames {
        prims: geo.prims,
        channels,
        rest,
        matrices,
        parent,
        t0,
        fps,
        vertex_count: geo.vertex_count,
        frame_count,
        path: path.to_path_buf(),
    };
    Ok((frames, shape, report))
}

/// Samples one clip of a parsed document whole (the [`import`] of the
/// module doc); `path` names the file in errors.
pub(crate) fn sample(
    doc: &gltf::Document,
    data: &[&[u8]],
    opts: &ImportOptions,
    path: &Path,
) -> Result<(Animation, Report), InputError> {
    let (frames, mut anim, report) = open_clip(doc, data, opts, path)?;
    frames.read_frames(0..frames.frame_count, &mut anim.positions)?;
    anim.frame_count = frames.frame_count;
    Ok((anim, report))
}

/// One clip of a glTF, ready to sample any frame: the primitives' rest
/// positions, morph targets and skins, the clip's channels and the node
/// hierarchy, with the document itself no longer needed. A
/// [`FrameSource`]: the streaming encoder ([`crate::encode_source`])
/// samples a long clip a few segments at a time, never whole.
pub struct ClipFrames {
    prims: Vec<Prim>,
    channels: Vec<(usize, Property, Sampler)>,
    /// Every node's rest state.
    rest: Vec<NodeState>,
    /// Nodes given by a matrix keep it unless animated (glTF forbids
    /// animating them).
    matrices: Vec<Option<Mat4>>,
    parent: Vec<Option<usize>>,
    t0: f64,
    fps: f64,
    vertex_count: usize,
    frame_count: usize,
    path: PathBuf,
}

impl std::fmt::Debug for ClipFrames {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ClipFrames")
            .field("path", &self.path)
            .field("vertex_count", &self.vertex_count)
            .field("frame_count", &self.frame_count)
            .field("fps", &self.fps)
            .finish_non_exhaustive()
    }
}

impl ClipFrames {
    /// The glTF file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Samples frame `f` into `out` (`3 x vertex_count` values).
    fn frame(&self, f: usize, out: &mut [f32]) -> Result<(), InputError> {
        let t = self.t0 + f as f64 / self.fps;
        let mut state = self.rest.clone();
        let mut animated = vec![false; self.parent.len()];
        for (node, prop, s) in &self.channels {
            let v = s.at(t);
            let st = &mut state[*node];
            match prop {
                Property::Translation => st.t = [v[0], v[1], v[2]],
                Property::Rotation => st.r = [v[0], v[1], v[2], v[3]],
                Property::Scale => st.s = [v[0], v[1], v[2]],
                Property::MorphTargetWeights => st.weights = Some(v),
            }
            animated[*node] = true;
        }
        let local: Vec<Mat4> = (0..self.parent.len())
            .map(|i| match self.matrices[i] {
                Some(m) if !animated[i] => m,
                _ => trs(state[i].t, state[i].r, state[i].s),
            })
            .collect();
        let mut global: Vec<Option<Mat4>> = vec![None; self.parent.len()];
        fn resolve(
            i: usize,
            parent: &[Option<usize>],
            local: &[Mat4],
            global: &mut [Option<Mat4>],
            depth: usize,
        ) -> Mat4 {
            if let Some(m) = global[i] {
                return m;
            }
            let m = match parent[i] {
                Some(p) if depth < 1024 => {
                    mul(&resolve(p, parent, local, global, depth + 1), &local[i])
                }
                _ => local[i],
            };
            global[i] = Some(m);
            m
        }
        for i in 0..self.parent.len() {
            resolve(i, &self.parent, &local, &mut global, 0);
        }
        let global: Vec<Mat4> = global.into_iter().map(|m| m.unwrap_or(IDENTITY)).collect();
        for p in &self.prims {
            let weights = state[p.node].weights.clone().unwrap_or_default();
            let joint_mats: Vec<Mat4> = p
                .joints
                .iter()
                .zip(&p.inverse_bind)
                .map(|(&j, ib)| mul(&global[j], ib))
                .collect();
            for (i, &base) in p.positions.iter().enumerate() {
                let mut q = base;
                for (w, t) in weights.iter().zip(&p.targets) {
                    for a in 0..3 {
                        q[a] += w * t[i][a];
                    }
                }
                let world = match &p.skin {
                    Some(skin) if !skin[i].is_empty() => {
                        let mut acc = [0.0; 3];
                        for &(slot, w) in &skin[i] {
                            let x = transform(&joint_mats[slot], q);
                            for a in 0..3 {
                                acc[a] += w * x[a];
                            }
                        }
                        acc
                    }
                    _ => transform(&global[p.node], q),
                };
                let o = &mut out[(p.first_vertex + i) * 3..][..3];
                for a in 0..3 {
                    if !world[a].is_finite() || world[a].abs() > f64::from(f32::MAX) {
                        return Err(InputError::NonFiniteCachePosition {
                            path: self.path.clone(),
                            frame: f,
                            vertex: p.first_vertex + i,
                            value: world[a] as f32,
                        });
                    }
                    o[a] = world[a] as f32;
                }
            }
        }
        Ok(())
    }
}

impl FrameSource for ClipFrames {
    fn vertex_count(&self) -> usize {
        self.vertex_count
    }

    fn frame_count(&self) -> usize {
        self.frame_count
    }

    /// Samples the range's frames in parallel; the error reported is the
    /// one of the earliest frame, whatever the thread count.
    fn read_frames(&self, range: Range<usize>, out: &mut Vec<f32>) -> Result<(), InputError> {
        check_range(&range, self.frame_count)?;
        let per_frame = 3 * self.vertex_count;
        out.clear();
        out.resize(per_frame * range.len(), 0f32);
        let results: Vec<Result<(), InputError>> = out
            .par_chunks_mut(per_frame.max(1))
            .enumerate()
            .map(|(i, chunk)| self.frame(range.start + i, chunk))
            .collect();
        results.into_iter().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slerp_halfway_and_trs() {
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let q = slerp(&[0.0, 0.0, 0.0, 1.0], &[0.0, 0.0, 1.0, 0.0], 0.5);
        let s = (std::f64::consts::PI / 4.0).sin();
        assert!((q[2] - s).abs() < 1e-12 && (q[3] - s).abs() < 1e-12);
        // 90 degrees about z maps x to y.
        let m = trs([1.0, 0.0, 0.0], [0.0, 0.0, h, h], [2.0; 3]);
        let p = transform(&m, [1.0, 0.0, 0.0]);
        assert!((p[0] - 1.0).abs() < 1e-12 && (p[1] - 2.0).abs() < 1e-12);
    }

    #[test]
    fn garbage_is_an_error() {
        assert!(read_slice(b"not gltf", &ImportOptions::default()).is_err());
        assert!(read_slice(b"{}", &ImportOptions::default()).is_err());
    }

    // The fixtures of tests/fixtures (README.md there; counts from manifest.json).

    fn fixture(name: &str) -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../tests/fixtures")
            .join(name)
    }

    fn manifest() -> serde_json::Value {
        let text = std::fs::read_to_string(fixture("manifest.json")).unwrap();
        serde_json::from_str(&text).unwrap()
    }

    fn import_default(name: &str) -> (Animation, Report) {
        import(&fixture(name), &ImportOptions::default()).unwrap()
    }

    fn groups(anim: &Animation) -> Vec<(&str, u32, u32)> {
        anim.groups
            .iter()
            .map(|g| {
                (
                    g.name.as_str(),
                    g.vertices.len() as u32,
                    g.triangles.len() as u32,
                )
            })
            .collect()
    }

    /// The groups cover every vertex and triangle, in order.
    fn assert_groups_cover(anim: &Animation) {
        let (mut v, mut t) = (0, 0);
        for g in &anim.groups {
            assert_eq!((g.vertices.start, g.triangles.start), (v, t), "{g:?}");
            (v, t) = (g.vertices.end, g.triangles.end);
        }
        assert_eq!(v as usize, anim.vertex_count);
        assert_eq!(t as usize, anim.triangles.len());
        for (i, g) in anim.groups.iter().enumerate() {
            for tri in &anim.triangles[g.triangles.start as usize..g.triangles.end as usize] {
                assert!(
                    tri.iter().all(|c| g.vertices.contains(c)),
                    "group {i}: {tri:?}"
                );
            }
        }
    }

    #[test]
    fn strip_winding_alternates_and_fan_turns_about_its_first_vertex() {
        let (t, dropped) = triangles_of(TriangleMode::Strip, &[0, 1, 2, 3, 4]);
        assert_eq!(t, [[0, 1, 2], [1, 3, 2], [2, 3, 4]]);
        assert_eq!(dropped, 0);
        let (t, _) = triangles_of(TriangleMode::Fan, &[0, 1, 2, 3]);
        assert_eq!(t, [[1, 2, 0], [2, 3, 0]]);
        // Two rows joined by repeating 3 and 4: the 4 join triangles go.
        let (t, dropped) = triangles_of(TriangleMode::Strip, &[0, 1, 2, 3, 3, 4, 4, 5, 6, 7]);
        assert_eq!(dropped, 4);
        assert_eq!(t, [[0, 1, 2], [1, 3, 2], [4, 5, 6], [5, 7, 6]]);
        // A triangle list keeps its degenerate triangles; too few indices make none.
        let (t, dropped) = triangles_of(TriangleMode::List, &[0, 0, 1, 2, 3, 4, 5]);
        assert_eq!((t, dropped), (vec![[0, 0, 1], [2, 3, 4]], 0));
        assert_eq!(
            triangles_of(TriangleMode::Fan, &[0, 1]).0,
            Vec::<[u32; 3]>::new()
        );
    }

    /// strips-fans.glb: the strip's triangles are the glTF rule's on its raw
    /// indices less the 36 row joins manifest.json lists; the fan's are
    /// (v[i+1], v[i+2], v[0]) of its unindexed vertices.
    #[test]
    fn strips_and_fans_become_triangles() {
        let (anim, report) = import_default("strips-fans.glb");
        assert_eq!(
            groups(&anim),
            [
                ("Flag/Pole", 89, 168),
                ("Flag/Flag", 187, 320),
                ("Flag/Finial", 14, 12)
            ]
        );
        assert_eq!((anim.vertex_count, anim.triangles.len()), (290, 500));
        assert_eq!(report.dropped_degenerate, 36);
        assert!(report.skipped.is_empty());
        assert_groups_cover(&anim);
        let m = manifest();
        let prim = &m["fixtures"]["strips-fans"]["details"]["meshes"]["Flag"][1];
        let joins: Vec<usize> = prim["degenerate_triangles"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_u64().unwrap() as usize)
            .collect();
        let (doc, buffers, _) = gltf::import(fixture("strips-fans.glb")).unwrap();
        let p = doc.meshes().next().unwrap().primitives().nth(1).unwrap();
        assert_eq!(p.mode(), Mode::TriangleStrip);
        let raw: Vec<u32> = p
            .reader(|b| Some(&buffers[b.index()].0[..]))
            .read_indices()
            .unwrap()
            .into_u32()
            .collect();
        assert_eq!(raw.len(), prim["indices"].as_u64().unwrap() as usize);
        let want: Vec<[u32; 3]> = (0..raw.len() - 2)
            .filter(|i| !joins.contains(i))
            .map(|i| {
                let (b, c) = if i % 2 == 0 {
                    (i + 1, i + 2)
                } else {
                    (i + 2, i + 1)
                };
                [raw[i] + 89, raw[b] + 89, raw[c] + 89]
            })
            .collect();
        assert_eq!(&anim.triangles[168..488], &want[..]);
        let fan: Vec<[u32; 3]> = (0..12).map(|i| [277 + i, 278 + i, 276]).collect();
        assert_eq!(&anim.triangles[488..], &fan[..]);
        // 30 fps keys over 2 s.
        assert_eq!(
            (report.rate, report.frames),
            (
                FrameRate {
                    numerator: 30,
                    denominator: 1
                },
                61
            )
        );
    }

    /// Points and lines are skipped and listed; names follow the module
    /// doc's rule (mesh, node, `mesh N`; `/material` or `/index`; `#2`).
    #[test]
    fn names_of_groups_and_skipped_primitives() {
        use serde_json::json;
        let mut bin = vec![];
        for x in [
            0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0,
        ] {
            bin.extend_from_slice(&x.to_le_bytes());
        }
        for t in [0.0f32, 1.0] {
            bin.extend_from_slice(&t.to_le_bytes());
        }
        for x in [0.0f32, 0.0, 0.0, 0.0, 0.0, 1.0] {
            bin.extend_from_slice(&x.to_le_bytes());
        }
        let tri = json!({"attributes": {"POSITION": 0}});
        let json = json!({
            "asset": {"version": "2.0"},
            "scene": 0,
            "scenes": [{"nodes": [0, 1, 2, 3, 4, 5]}],
            "nodes": [
                {"name": "Left", "mesh": 0},
                {"name": "Right", "mesh": 0},
                {"mesh": 1}, {"name": "Again", "mesh": 1},
                {"mesh": 2},
                {"mesh": 0},
            ],
            "materials": [{"name": "Bark"}],
            "meshes": [
                {"primitives": [tri]},
                {"name": "Wheel", "primitives": [tri]},
                {"name": "Tree", "primitives": [
                    {"attributes": {"POSITION": 0}, "material": 0},
                    {"attributes": {"POSITION": 0}, "mode": 1},
                    tri,
                    {"attributes": {"POSITION": 0}, "mode": 0},
                    {"attributes": {"POSITION": 0}, "material": 0},
                ]},
            ],
            "animations": [{"name": "Slide",
                "samplers": [{"input": 1, "output": 2}],
                "channels": [{"sampler": 0, "target": {"node": 4, "path": "translation"}}]}],
            "accessors": [
                {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
                 "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0]},
                {"bufferView": 1, "componentType": 5126, "count": 2, "type": "SCALAR",
                 "min": [0.0], "max": [1.0]},
                {"bufferView": 2, "componentType": 5126, "count": 2, "type": "VEC3"},
            ],
            "bufferViews": [
                {"buffer": 0, "byteOffset": 0, "byteLength": 48},
                {"buffer": 0, "byteOffset": 48, "byteLength": 8},
                {"buffer": 0, "byteOffset": 56, "byteLength": 24},
            ],
            "buffers": [{"byteLength": bin.len()}],
        });
        let (anim, report) = import_slice(&glb(&json, &bin), &ImportOptions::default()).unwrap();
        let names: Vec<&str> = anim.groups.iter().map(|g| g.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "Left",
                "Right",
                "Wheel",
                "Wheel#2",
                "Tree/Bark",
                "Tree/2",
                "Tree/Bark#2",
                "mesh 0"
            ]
        );
        assert_groups_cover(&anim);
        assert_eq!(anim.vertex_count, 8 * 4);
        assert_eq!(anim.triangles.len(), 8);
        let skipped: Vec<(&str, &str)> = report
            .skipped
            .iter()
            .map(|s| (s.name.as_str(), s.reason))
            .collect();
        assert_eq!(skipped, [("Tree/1", "LINES"), ("Tree/3", "POINTS")]);
        // Two keys 1 s apart: sparse, 30 fps; the last group slides by 1 in z.
        assert_eq!(
            (report.rate_rule, anim.frame_count),
            (RateRule::SparseKeys, 31)
        );
        assert_eq!(anim.position(30, 27), [1.0, 1.0, 1.0]);
        assert_eq!(anim.position(15, 27)[2], 0.5);
    }

    fn glb(json: &serde_json::Value, bin: &[u8]) -> Vec<u8> {
        let mut j = serde_json::to_vec(json).unwrap();
        while !j.len().is_multiple_of(4) {
            j.push(b' ');
        }
        let mut b = bin.to_vec();
        while !b.len().is_multiple_of(4) {
            b.push(0);
        }
        let total = 12 + 8 + j.len() + 8 + b.len();
        let mut out = b"glTF".to_vec();
        for x in [2, total as u32, j.len() as u32] {
            out.extend_from_slice(&x.to_le_bytes());
        }
        out.extend_from_slice(b"JSON");
        out.extend_from_slice(&j);
        out.extend_from_slice(&(b.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&b);
        out
    }

    /// three-primitives.glb: Body's two primitives and Eyes stay distinct,
    /// in scene order (manifest.json's scene_vertex_order); either clip.
    #[test]
    fn primitives_are_groups_and_either_clip_is_sampled() {
        let (anim, report) = import_default("three-primitives.glb");
        assert_eq!(
            groups(&anim),
            [
                ("Body/Skin", 405, 712),
                ("Body/Cloth", 401, 736),
                ("Eyes", 122, 160)
            ]
        );
        assert_groups_cover(&anim);
        let names: Vec<&str> = report.clips.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["Idle", "Wave"]);
        assert_eq!((report.clip.name.as_str(), report.frames), ("Idle", 61));
        let opts = ImportOptions {
            animation: Some(1),
            fps: None,
        };
        let (wave, report) = import(&fixture("three-primitives.glb"), &opts).unwrap();
        assert_eq!((report.clip.name.as_str(), wave.frame_count), ("Wave", 106));
        assert_eq!(wave.groups, anim.groups);
        let opts = ImportOptions {
            animation: Some(2),
            fps: None,
        };
        let err = import(&fixture("three-primitives.glb"), &opts).unwrap_err();
        assert!(
            err.to_string()
                .contains("no animation 2 (the file has 2: 0 Idle, 1 Wave)"),
            "{err}"
        );
    }

    /// clip-24fps.glb: 83 keys at i/24 s: 83 frames at exactly 24/1, each at a key.
    #[test]
    fn a_24_fps_clip_keeps_its_rate() {
        let (anim, report) = import_default("clip-24fps.glb");
        let rate = FrameRate {
            numerator: 24,
            denominator: 1,
        };
        assert_eq!(anim.time, Some(TimeBase { rate, start: 0.0 }));
        assert_eq!(
            (anim.frame_count, report.rate_rule),
            (83, RateRule::KeyRate)
        );
        assert!((report.clip.duration() - 82.0 / 24.0).abs() < 1e-6);
        // --fps 30 overrides: 3.4167 s at 30 fps.
        let opts = ImportOptions {
            fps: Some(30.0),
            animation: None,
        };
        let (anim, report) = import(&fixture("clip-24fps.glb"), &opts).unwrap();
        assert_eq!((anim.frame_count, report.rate_rule), (103, RateRule::Given));
        assert_eq!(anim.time.unwrap().rate.numerator, 30);
    }

    /// sparse-cubic.glb: 2 CUBICSPLINE keys over 10.4 s are sampled at 30
    /// fps, floor(10.4 x 30) + 1 frames (10.4 is the float32 10.3999996, so
    /// the floor is 311), and the cubic motion between the keys is kept.
    #[test]
    fn sparse_cubic_keys_are_sampled_at_30_fps() {
        let (anim, report) = import_default("sparse-cubic.glb");
        let end = f64::from(10.4f32);
        assert_eq!(report.clip.end, end);
        assert_eq!(report.clip.keys, 2);
        assert_eq!(report.clip.interpolations, ["CUBICSPLINE"]);
        assert_eq!(report.rate, DEFAULT_FPS);
        assert_eq!(report.rate_rule, RateRule::CubicSpline);
        let want = (end * 30.0 + 1e-6).floor() as usize + 1;
        assert_eq!((anim.frame_count, want), (312, 312));
        assert_eq!(groups(&anim), [("Post", 62, 120), ("Arm", 202, 400)]);
        // Mid-clip the arm is far from the mean of the end frames (a 2-frame
        // file would interpolate to that mean): the turn and the droop's
        // 0.93 peak are there.
        let (first, last, mid) = (0, anim.frame_count - 1, 156);
        let off = (62..264)
            .map(|v| {
                let (a, b, c) = (
                    anim.position(first, v),
                    anim.position(last, v),
                    anim.position(mid, v),
                );
                (0..3)
                    .map(|k| (c[k] - (a[k] + b[k]) / 2.0).powi(2))
                    .sum::<f32>()
                    .sqrt()
            })
            .fold(0.0f32, f32::max);
        assert!(off > 0.2, "largest distance from the chord midpoint {off}");
        // The static post does not move.
        assert_eq!(anim.position(0, 0), anim.position(mid, 0));
    }

    #[test]
    fn the_rate_rule() {
        let clip = |dt: f64, keys: usize, interpolation: &'static str| Clip {
            index: 0,
            name: String::new(),
            start: 0.0,
            end: dt * (keys - 1) as f64,
            channels: 1,
            keys,
            interpolations: vec![interpolation],
            key_rate: key_rate(dt),
        };
        let r = |n, d| FrameRate {
            numerator: n,
            denominator: d,
        };
        let rule = |c: &Clip| {
            let (rate, rule) = c.sampling(None).unwrap();
            (rate, rule, c.frames_at(rate) as usize)
        };
        // Linear, 2 keys over 10.4 s: 30 fps, not 2 frames.
        let sparse = clip(10.4, 2, "LINEAR");
        assert_eq!(rule(&sparse), (r(30, 1), RateRule::SparseKeys, 313));
        assert_eq!(
            rule(&clip(1.0 / 12.0, 13, "LINEAR")),
            (r(30, 1), RateRule::SparseKeys, 31)
        );
        assert_eq!(
            rule(&clip(1.0 / 24.0, 25, "LINEAR")),
            (r(24, 1), RateRule::KeyRate, 25)
        );
        assert_eq!(
            rule(&clip(1.0 / 20.0, 21, "STEP")),
            (r(20, 1), RateRule::KeyRate, 21)
        );
        assert_eq!(
            rule(&clip(1.0 / 24.0, 25, "CUBICSPLINE")),
            (r(30, 1), RateRule::CubicSpline, 31)
        );
        assert_eq!(
            rule(&clip(1.0 / 60.0, 61, "CUBICSPLINE")),
            (r(60, 1), RateRule::KeyRate, 61)
        );
        // One key time: one frame.
        assert_eq!(rule(&clip(1.0, 1, "LINEAR")).2, 1);
        // --fps wins; a bad one is refused.
        assert_eq!(
            sparse.sampling(Some(10.0)),
            Some((r(10, 1), RateRule::Given))
        );
        assert_eq!(sparse.sampling(Some(0.0)), None);
        // Key rates from float32 spacings are exact fractions.
        assert_eq!(
            key_rate(f64::from(1.0f32 / 24.0) * (1.0 + 4e-6)),
            Some(r(24, 1))
        );
        assert_eq!(
            key_rate(1001.0 / 30000.0 * (1.0 - 3e-6)),
            Some(r(30000, 1001))
        );
        assert_eq!(key_rate(1.0 / 12.5), Some(r(25, 2)));
        assert_eq!(key_rate(1e-5), Some(r(240, 1)));
        assert_eq!(key_rate(f64::INFINITY), None);
    }

    /// static.glb has no animation: refused, naming the file and its mesh.
    #[test]
    fn a_file_without_animation_is_refused() {
        let err = import(&fixture("static.glb"), &ImportOptions::default()).unwrap_err();
        assert!(matches!(
            err,
            InputError::NoAnimation {
                meshes: 1,
                vertices: 162,
                triangles: 320,
                ..
            }
        ));
        let msg = err.to_string();
        assert!(
            msg.contains("static.glb: the glTF has no animation (1 mesh, 162 vertices"),
            "{msg}"
        );
        assert_eq!(msg.matches("static.glb").count(), 1, "{msg}");
        let s = summary(&fixture("static.glb")).unwrap();
        assert!(s.clips.is_empty());
        assert_eq!((s.vertices, s.triangles), (162, 320));
    }

    /// summary() agrees with manifest.json on every glTF fixture.
    #[test]
    fn summaries_of_the_fixtures() {
        let m = manifest();
        for name in [
            "strips-fans",
            "three-primitives",
            "clip-24fps",
            "sparse-cubic",
            "morph-stress",
            "static",
        ] {
            let f = &m["fixtures"][name];
            let s = summary(&fixture(&format!("{name}.glb"))).unwrap();
            let anims = f["details"]["animations"].as_array().unwrap();
            assert_eq!(s.clips.len(), anims.len(), "{name}");
            for (c, a) in s.clips.iter().zip(anims) {
                assert_eq!(c.name, a["name"].as_str().unwrap(), "{name}");
                assert_eq!(c.channels as u64, a["channels"].as_u64().unwrap(), "{name}");
                assert!(
                    (c.duration() - a["duration"].as_f64().unwrap()).abs() < 1e-4,
                    "{name}"
                );
                assert_eq!(
                    c.interpolations,
                    [a["interpolation"].as_str().unwrap()],
                    "{name}"
                );
            }
            // Vertices as the manifest counts them; triangles less the strip joins.
            assert_eq!(s.vertices as u64, f["vertices"].as_u64().unwrap(), "{name}");
            let joins = if name == "strips-fans" { 36 } else { 0 };
            assert_eq!(
                s.triangles as u64 + joins,
                f["triangles"].as_u64().unwrap(),
                "{name}"
            );
            let meshes = f["details"]["meshes"].as_object().unwrap();
            let names: Vec<&str> = s.meshes.iter().map(|m| m.name.as_str()).collect();
            assert_eq!(names.len(), meshes.len(), "{name}");
            for mesh in &s.meshes {
                assert_eq!(
                    mesh.primitives,
                    meshes[&mesh.name].as_array().unwrap().len(),
                    "{name}"
                );
                assert_eq!(mesh.nodes.len(), 1, "{name}");
            }
        }
        let s = summary(&fixture("clip-24fps.glb")).unwrap();
        assert!(s.meshes[0].skinned);
        let s = summary(&fixture("three-primitives.glb")).unwrap();
        assert_eq!((s.meshes[0].vertices, s.meshes[0].morph_targets), (806, 2));
        assert!(!s.meshes[0].skinned);
    }

    /// Fox.glb (../shared/data; CC BY 4.0, credits in its README): its three
    /// clips, each sampled at its 24 fps keys for the duration the file has.
    #[test]
    fn an_opened_clip_samples_any_range_as_the_whole_import() {
        for name in [
            "clip-24fps.glb",
            "morph-animal.glb",
            "sparse-cubic.glb",
            "three-primitives.glb",
        ] {
            let (whole, report) = import_default(name);
            let (clip, shape, opened) = open(&fixture(name), &ImportOptions::default()).unwrap();
            assert_eq!(opened.frames, report.frames, "{name}");
            assert_eq!(shape.triangles, whole.triangles, "{name}");
            assert_eq!(shape.groups, whole.groups, "{name}");
            assert_eq!(shape.time, whole.time, "{name}");
            assert_eq!(shape.frame_count, 0, "{name}");
            let f = clip.frame_count();
            assert_eq!(
                (clip.vertex_count(), f),
                (whole.vertex_count, whole.frame_count)
            );
            let per = 3 * whole.vertex_count;
            let mut out = Vec::new();
            for range in [0..f, 0..1, f / 3..f / 2 + 1, f - 1..f] {
                clip.read_frames(range.clone(), &mut out).unwrap();
                assert_eq!(
                    out,
                    whole.positions[range.start * per..range.end * per],
                    "{name} {range:?}"
                );
            }
            assert!(clip.read_frames(f..f + 1, &mut out).is_err());
        }
    }

    #[test]
    fn a_clip_sampled_by_range_encodes_as_the_clip_sampled_whole() {
        let (whole, _) = import_default("morph-animal.glb");
        let (clip, shape, _) =
            open(&fixture("morph-animal.glb"), &ImportOptions::default()).unwrap();
        let opts = crate::Options {
            segment_frames: whole.frame_count.div_ceil(3),
            ..crate::Options::default()
        };
        let (streamed, _) = crate::encode_source(crate::Shape::of(&shape), &clip, &opts).unwrap();
        assert_eq!(streamed.segments.len(), 3);
        assert_eq!(streamed.bytes, crate::encode(&whole, &opts).unwrap().bytes);
    }

    #[test]
    fn fox_has_three_clips_at_24_fps() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/Fox.glb");
        if !path.exists() {
            assert!(
                std::env::var("CI").as_deref() != Ok("true"),
                "CI=true but {} is missing",
                path.display()
            );
            println!("skipped: ../shared/data not found");
            return;
        }
        let s = summary(&path).unwrap();
        assert!(s.copyright.as_deref().unwrap_or("").contains("PixelMannen"));
        let want = [
            ("Survey", f64::from(3.4166667f32), 83),
            ("Walk", f64::from(0.708_333_3_f32), 18),
            ("Run", f64::from(1.1583333f32), 28),
        ];
        for (i, (name, end, frames)) in want.into_iter().enumerate() {
            let opts = ImportOptions {
                animation: Some(i),
                fps: None,
            };
            let (anim, r) = import(&path, &opts).unwrap();
            assert_eq!(r.clip.name, name);
            assert_eq!((r.clip.start, r.clip.end), (0.0, end), "{name}");
            assert_eq!((r.rate.numerator, r.rate.denominator), (24, 1), "{name}");
            assert_eq!(
                (anim.frame_count, anim.vertex_count),
                (frames, 1728),
                "{name}"
            );
            assert_eq!(groups(&anim), [("fox1", 1728, 576)]);
        }
    }
}
