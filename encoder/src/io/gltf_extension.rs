//! glTF in, glTF out: the `DYMESH_mesh_animation` extension
//! (`docs/gltf-extension.md`).
//!
//! [`encode_asset`] reads a glTF or GLB, samples each chosen clip as
//! [`gltf_import`] does (world space, one group per triangle primitive of
//! each mesh node, the rate rule of that module), moves the positions into
//! the local space of each group's node (the inverse of the node's rest
//! global matrix), encodes each clip into one `.dym` stream with the
//! caller's [`Options`](crate::Options) (so each clip meets the rate-control target on its
//! own), and writes the input asset back with everything it had, plus:
//!
//! - one `bufferView` per stream, appended to the one binary buffer of the
//!   output, and the root `extensions.DYMESH_mesh_animation` object that
//!   binds each stream to its primitives (`extensionsUsed`, not
//!   `extensionsRequired`);
//! - without what the streams replace (the spec's "Other animations"): in
//!   each baked animation, the channels of the bound nodes (weights and
//!   transforms), of their ancestors' transforms (the stream holds that
//!   motion too), and of the joints of the bound nodes' skins that no other
//!   skinned mesh uses; samplers no channel uses any more; an animation left
//!   without channels. Without [`AssetOptions::keep_skin`] the bound nodes
//!   lose `skin`, their meshes `JOINTS_n` / `WEIGHTS_n` (when no other node
//!   still skins that mesh), and skins no node uses are removed; with it
//!   the skins, those attributes and the joints' channels stay, for
//!   clients without the extension.
//!
//! The JSON is edited as a [`serde_json::Value`], so fields and extensions
//! this crate does not know stay as they were. Every buffer of the input
//! (GLB blob, `data:` URIs, side files) is merged into one buffer: the BIN
//! chunk of a GLB output, or the side file of a `.gltf` output
//! ([`EncodedAsset::write`]). Accessors and buffer views nothing refers to
//! any more are removed and the others renumbered, unless the input uses an
//! extension this module does not know (it might refer to them), in which
//! case every accessor and view keeps its index. Images with a `uri` keep
//! it as it was (relative to the output, for a `.gltf` input with side
//! image files: copy them beside the output).

use super::error::InputError;
use super::file::{read_file, write_atomic};
use super::gltf_import::{self, ClipFrames, GroupSource, ImportOptions, RateRule, Source};
use crate::source::{FrameSource, Shape};
use crate::{encode, encode_source, Animation, EncodeError, Encoded, FrameRate, Group};
use nalgebra::Matrix4;
use serde_json::{json, Map, Value};
use std::collections::BTreeSet;
use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// The extension's name.
pub const EXTENSION: &str = "DYMESH_mesh_animation";

/// Extensions whose objects refer to no accessor and no buffer view: with
/// only these (and [`EXTENSION`]'s absence), unused accessors and views are
/// removed.
const KNOWN_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_anisotropy",
    "KHR_materials_clearcoat",
    "KHR_materials_dispersion",
    "KHR_materials_emissive_strength",
    "KHR_materials_ior",
    "KHR_materials_iridescence",
    "KHR_materials_sheen",
    "KHR_materials_specular",
    "KHR_materials_transmission",
    "KHR_materials_unlit",
    "KHR_materials_volume",
    "KHR_mesh_quantization",
    "KHR_texture_basisu",
    "KHR_texture_transform",
    "EXT_texture_webp",
    "EXT_texture_avif",
];

/// What [`encode_asset`] does.
#[derive(Debug, Clone, Default)]
pub struct AssetOptions {
    /// How each clip is encoded (its rate target, clusters, ...). `reorder`
    /// must be off: the extension binds vertices by their order.
    pub encode: crate::Options,
    /// The animations to bake, by index, in this order (repeats are taken
    /// once); `None` for all of them.
    pub animations: Option<Vec<usize>>,
    /// Sampling rate, as [`ImportOptions::fps`]; `None` for the rate rule.
    pub fps: Option<f64>,
    /// Keep the skins, `JOINTS_n` / `WEIGHTS_n` and the joints' channels.
    pub keep_skin: bool,
}

/// A binding of a stream to a primitive, as written in the extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Binding {
    /// Index into `meshes`.
    pub mesh: usize,
    /// Index into that mesh's `primitives`.
    pub primitive: usize,
    /// The stream's group holding the primitive's vertices.
    pub group: usize,
    /// The node whose local space the positions are in.
    pub node: usize,
}

/// One clip written into the extension.
#[derive(Debug, Clone)]
pub struct ClipReport {
    /// Index of the source animation.
    pub index: usize,
    /// Its name (empty if it has none).
    pub name: String,
    /// Frame rate of the stream.
    pub rate: FrameRate,
    /// Why that rate.
    pub rate_rule: RateRule,
    /// Time of frame 0, seconds.
    pub start: f64,
    /// Frames.
    pub frames: usize,
    /// `(frames - 1) / rate`, seconds.
    pub duration: f64,
    /// Vertices per frame (all groups).
    pub vertices: usize,
    /// The output's `bufferView` holding the stream.
    pub buffer_view: usize,
    /// Its bindings, one per group.
    pub bindings: Vec<Binding>,
    /// The encoded stream: bytes, KG error, clusters, ...
    pub encoded: Encoded,
}

/// A channel removed from an animation.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DroppedChannel {
    /// Index of the animation in the input.
    pub animation: usize,
    /// The node it moved.
    pub node: usize,
    /// Its path: `translation`, `rotation`, `scale` or `weights`.
    pub path: String,
    /// Why: `bound node`, `ancestor of a bound node`, `skin joint`.
    pub reason: &'static str,
}

/// A vertex attribute removed from a primitive (a skin's).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DroppedAttribute {
    /// Index into `meshes`.
    pub mesh: usize,
    /// Index into its `primitives`.
    pub primitive: usize,
    /// `JOINTS_0`, `WEIGHTS_0`, ...
    pub attribute: String,
}

/// What the output no longer has.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Dropped {
    /// Channels removed from the baked animations.
    pub channels: Vec<DroppedChannel>,
    /// Animations removed (left without channels): index in the input and name.
    pub animations: Vec<(usize, String)>,
    /// Nodes whose `skin` was removed.
    pub skinned_nodes: Vec<usize>,
    /// Skins removed (no node uses them any more), input indices.
    pub skins: Vec<usize>,
    /// Skin attributes removed from primitives.
    pub attributes: Vec<DroppedAttribute>,
    /// Meshes whose morph targets were removed (no channel left animates
    /// their weights: the streams replace them), with the targets each
    /// primitive had.
    pub morph_targets: Vec<(usize, usize)>,
    /// Accessors removed (nothing referred to them any more).
    pub accessors: usize,
    /// Buffer views removed.
    pub buffer_views: usize,
    /// Binary bytes no longer stored (of the removed views, and the parts
    /// of kept views that no accessor reads any more).
    pub bytes: usize,
}

/// What [`encode_asset`] wrote and dropped.
#[derive(Debug, Clone)]
pub struct AssetReport {
    /// Size of the input file, bytes (without side files).
    pub input_bytes: usize,
    /// The clips, in the order written.
    pub clips: Vec<ClipReport>,
    /// What was removed.
    pub dropped: Dropped,
    /// Whether unused accessors and views were removed (no unknown extension).
    pub compacted: bool,
}

/// An asset with the extension: its JSON and its one binary buffer.
#[derive(Debug, Clone, PartialEq)]
pub struct EncodedAsset {
    /// The glTF JSON (`buffers[0]` has no `uri`; [`EncodedAsset::to_gltf`] sets one).
    pub json: Value,
    /// The binary buffer (`buffers[0]`).
    pub bin: Vec<u8>,
}

/// Why [`encode_asset`] or [`EncodedAsset::write`] failed.
#[derive(Debug)]
pub enum AssetError {
    /// The input cannot be read or sampled.
    Input(InputError),
    /// A clip cannot be encoded.
    Encode {
        /// Index of the animation.
        animation: usize,
        /// Its name.
        name: String,
        /// Why.
        error: EncodeError,
    },
    /// The input or the options are outside what the extension supports.
    Unsupported {
        /// The input.
        path: PathBuf,
        /// What and why.
        message: String,
    },
    /// The output cannot be written.
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        error: std::io::Error,
    },
}

impl fmt::Display for AssetError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AssetError::Input(e) => e.fmt(f),
            AssetError::Encode {
                animation,
                name,
                error,
            } => write!(f, "animation {animation} \"{name}\": {error}"),
            AssetError::Unsupported { path, message } => {
                write!(f, "{}: {message}", path.display())
            }
            AssetError::Write { path, error } => {
                write!(f, "{}: cannot write: {error}", path.display())
            }
        }
    }
}

impl std::error::Error for AssetError {}

impl From<InputError> for AssetError {
    fn from(e: InputError) -> Self {
        AssetError::Input(e)
    }
}

fn unsupported(path: &Path, message: impl Into<String>) -> AssetError {
    AssetError::Unsupported {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

fn bad(path: &Path, message: impl Into<String>) -> AssetError {
    AssetError::Input(bad_input(path, message))
}

fn bad_input(path: &Path, message: impl Into<String>) -> InputError {
    InputError::BadHeader {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// Reads `path` (`.glb` or `.gltf` with its buffers), bakes the clips
/// [`AssetOptions::animations`] names into the extension and returns the
/// new asset with the report. Nothing is written: see [`EncodedAsset::write`].
pub fn encode_asset(
    path: &Path,
    opts: &AssetOptions,
) -> Result<(EncodedAsset, AssetReport), AssetError> {
    let bytes = read_file(path)?;
    let src = Source::parse(&bytes, path.parent(), path)?;
    let mut json = read_json(&bytes, path)?;
    let used = string_list(&json, "extensionsUsed");
    if used.iter().any(|e| e == EXTENSION) {
        return Err(unsupported(
            path,
            format!("the asset already uses {EXTENSION}"),
        ));
    }
    if used.iter().any(|e| e == "EXT_meshopt_compression") {
        return Err(unsupported(
            path,
            "EXT_meshopt_compression inputs are not supported (their views refer to buffers)",
        ));
    }
    if opts.encode.reorder {
        return Err(unsupported(
            path,
            "the extension binds vertices by their order: reorder cannot be used",
        ));
    }
    let compact = compactable(&json);
    let data = src.data();
    let doc = &src.doc;

    // Which clips: the importer reports a file without animations, or a bad index.
    let count = doc.animations().count();
    let mut chosen: Vec<usize> = vec![];
    for i in opts
        .animations
        .clone()
        .unwrap_or_else(|| (0..count).collect())
    {
        if !chosen.contains(&i) {
            chosen.push(i);
        }
    }
    if chosen.is_empty() {
        chosen.push(0);
    }

    let globals = rest_globals(doc);
    let mut baked: Vec<(usize, Animation, gltf_import::Report, Encoded)> = vec![];
    for &which in &chosen {
        let import = ImportOptions {
            fps: opts.fps,
            animation: Some(which),
        };
        let (clip, shape, report) = gltf_import::open_clip(doc, &data, &import, path)?;
        let out_of_range = |node: usize| {
            unsupported(path, format!(
            "node {node}'s rest transform cannot be inverted, or its inverse takes positions out of the f32 range"
        ))
        };
        let failed = |error| AssetError::Encode {
            animation: which,
            name: report.clip.name.clone(),
            error,
        };
        let frames = clip.frame_count();
        let (local, encoded) = if frames > opts.encode.segment_length(clip.vertex_count()) {
            // A clip longer than one segment is sampled and converted a
            // segment at a time, never held whole.
            let node_space = NodeSpace::new(&clip, &shape, &report.sources, &globals, path)
                .map_err(out_of_range)?;
            let (encoded, _) =
                encode_source(Shape::of(&shape), &node_space, &opts.encode).map_err(failed)?;
            let mut local = shape;
            local.frame_count = frames;
            (local, encoded)
        } else {
            let mut anim = shape;
            clip.read_frames(0..frames, &mut anim.positions)?;
            anim.frame_count = frames;
            let local = to_node_space(&anim, &report.sources, &globals).map_err(out_of_range)?;
            let encoded = encode(&local, &opts.encode).map_err(failed)?;
            (local, encoded)
        };
        baked.push((which, local, report, encoded));
    }
    let sources = baked[0].2.sources.clone();
    let mut dropped = Dropped::default();
    let baked_indices: Vec<usize> = baked.iter().map(|b| b.0).collect();
    drop_replaced(
        doc,
        &mut json,
        &sources,
        &baked_indices,
        opts.keep_skin,
        &mut dropped,
    );

    let (mut bin, kept_views) = rebuild_buffer(&mut json, &data, compact, &mut dropped, path)?;
    let mut clips_json = vec![];
    let mut clips = vec![];
    for (which, anim, report, encoded) in baked {
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        let view = kept_views + clips.len();
        push(
            &mut json,
            "bufferViews",
            json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": encoded.bytes.len(),
                   "name": format!("{EXTENSION} {}", report.clip.name)}),
        );
        bin.extend_from_slice(&encoded.bytes);
        let time = anim
            .time
            .ok_or_else(|| bad(path, "a clip without a time base"))?;
        let rate = time.rate;
        let duration =
            (anim.frame_count - 1) as f64 * f64::from(rate.denominator) / f64::from(rate.numerator);
        let bindings: Vec<Binding> = sources
            .iter()
            .enumerate()
            .map(|(group, s)| Binding {
                mesh: s.mesh,
                primitive: s.primitive,
                group,
                node: s.node,
            })
            .collect();
        let mut clip = json!({
            "bufferView": view,
            "frameRate": [rate.numerator, rate.denominator],
            "start": time.start,
            "frameCount": anim.frame_count,
            "duration": duration,
            "primitives": bindings.iter().map(|b| json!({"mesh": b.mesh, "primitive": b.primitive,
                "group": b.group, "node": b.node})).collect::<Vec<_>>(),
        });
        if !report.clip.name.is_empty() {
            clip["name"] = json!(report.clip.name);
        }
        clips_json.push(clip);
        clips.push(ClipReport {
            index: which,
            name: report.clip.name.clone(),
            rate,
            rate_rule: report.rate_rule,
            start: time.start,
            frames: anim.frame_count,
            duration,
            vertices: anim.vertex_count,
            buffer_view: view,
            bindings,
            encoded,
        });
    }
    set_one_buffer(&mut json, bin.len());
    let root = json.as_object_mut().expect("checked to be an object");
    let extensions = root
        .entry("extensions")
        .or_insert_with(|| json!({}))
        .as_object_mut()
        .ok_or_else(|| bad(path, "`extensions` is not an object"))?;
    extensions.insert(EXTENSION.into(), json!({ "clips": clips_json }));
    let list = root.entry("extensionsUsed").or_insert_with(|| json!([]));
    match list.as_array_mut() {
        Some(a) => a.push(json!(EXTENSION)),
        None => return Err(bad(path, "`extensionsUsed` is not an array")),
    }
    let report = AssetReport {
        input_bytes: bytes.len(),
        clips,
        dropped,
        compacted: compact,
    };
    Ok((EncodedAsset { json, bin }, report))
}

/// The glTF JSON of a `.glb` or `.gltf` file's bytes, an object.
pub(crate) fn read_json(bytes: &[u8], path: &Path) -> Result<Value, InputError> {
    let json: Value = if bytes.starts_with(b"glTF") {
        let glb = gltf::binary::Glb::from_slice(bytes)
            .map_err(|e| bad_input(path, format!("not a valid GLB: {e}")))?;
        serde_json::from_slice(&glb.json)
    } else {
        serde_json::from_slice(bytes)
    }
    .map_err(|e| bad_input(path, format!("glTF JSON: {e}")))?;
    if !json.is_object() {
        return Err(bad_input(path, "the glTF JSON is not an object"));
    }
    Ok(json)
}

/// Whether every extension the asset uses is one of [`KNOWN_EXTENSIONS`]
/// (or [`EXTENSION`], whose views this crate knows), so that accessors and
/// views nothing refers to can be removed.
pub(crate) fn compactable(json: &Value) -> bool {
    string_list(json, "extensionsUsed")
        .iter()
        .all(|e| KNOWN_EXTENSIONS.contains(&e.as_str()))
}

/// Copies every buffer view of `json` (compacted when `compact`, see
/// [`rebuild_buffer`]) into one buffer, which becomes `buffers[0]` (no
/// `uri`); returns it and the number of views.
pub(crate) fn one_buffer(
    json: &mut Value,
    data: &[&[u8]],
    compact: bool,
    path: &Path,
) -> Result<(Vec<u8>, usize), InputError> {
    let (bin, views) = rebuild_buffer(json, data, compact, &mut Dropped::default(), path)?;
    set_one_buffer(json, bin.len());
    Ok((bin, views))
}

/// Makes `buffers` the one buffer of `len` bytes (the first buffer's other
/// fields kept, its `uri` removed: the GLB blob or the writer's side file).
fn set_one_buffer(json: &mut Value, len: usize) {
    let Some(root) = json.as_object_mut() else {
        return;
    };
    let mut buffer = match root.get("buffers").and_then(|b| b.get(0)) {
        Some(Value::Object(b)) => b.clone(),
        _ => Map::new(),
    };
    buffer.remove("uri");
    buffer.insert("byteLength".into(), json!(len));
    root.insert("buffers".into(), json!([buffer]));
}

pub(crate) fn string_list(json: &Value, key: &str) -> Vec<String> {
    json.get(key)
        .and_then(Value::as_array)
        .map(|a| {
            a.iter()
                .filter_map(|v| v.as_str().map(str::to_string))
                .collect()
        })
        .unwrap_or_default()
}

pub(crate) fn push(json: &mut Value, key: &str, item: Value) {
    if let Some(root) = json.as_object_mut() {
        let list = root.entry(key).or_insert_with(|| json!([]));
        if !list.is_array() {
            *list = json!([]);
        }
        if let Some(a) = list.as_array_mut() {
            a.push(item);
        }
    }
}

/// The rest global matrix of every node (its parents' matrices times its
/// own); a node reached through more than 1024 parents (a cycle: invalid
/// glTF) stops there.
pub fn rest_globals(doc: &gltf::Document) -> Vec<Matrix4<f64>> {
    let n = doc.nodes().count();
    let mut parent = vec![None; n];
    for node in doc.nodes() {
        for c in node.children() {
            parent[c.index()] = Some(node.index());
        }
    }
    let local: Vec<Matrix4<f64>> = doc
        .nodes()
        .map(|node| {
            let m = node.transform().matrix();
            Matrix4::from_fn(|r, c| f64::from(m[c][r]))
        })
        .collect();
    (0..n)
        .map(|i| {
            let mut m = local[i];
            let mut at = i;
            for _ in 0..1024 {
                match parent[at] {
                    Some(p) => {
                        m = local[p] * m;
                        at = p;
                    }
                    None => break,
                }
            }
            m
        })
        .collect()
}

/// A group's vertices, its node and the inverse of the node's matrix.
type GroupInverse = (Range<u32>, usize, Matrix4<f64>);

/// The [`GroupInverse`] of each group of `groups` (bound to nodes by
/// `sources`, matrices in `globals`); `Err(node)` if a matrix cannot be
/// inverted.
fn group_inverses(
    groups: &[Group],
    sources: &[GroupSource],
    globals: &[Matrix4<f64>],
) -> Result<Vec<GroupInverse>, usize> {
    groups
        .iter()
        .zip(sources)
        .map(|(g, s)| {
            let m = globals
                .get(s.node)
                .copied()
                .unwrap_or_else(Matrix4::identity);
            let inv = m.try_inverse().ok_or(s.node)?;
            Ok((g.vertices.clone(), s.node, inv))
        })
        .collect()
}

/// Puts the vertices `vertices` of one frame (`3 x V` values) into the
/// space whose inverse matrix is `inv`; `false` if a position leaves the
/// f32 range.
fn frame_to_node(frame: &mut [f32], vertices: Range<u32>, inv: &Matrix4<f64>) -> bool {
    for i in vertices {
        let p = &mut frame[3 * i as usize..][..3];
        let q =
            inv * nalgebra::Vector4::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]), 1.0);
        for a in 0..3 {
            if !q[a].is_finite() || q[a].abs() > f64::from(f32::MAX) {
                return false;
            }
            p[a] = q[a] as f32;
        }
    }
    true
}

/// `anim` with each group's positions in the local space of its node:
/// the inverse of the node's matrix in `globals` applied. `Err(node)` if
/// that matrix cannot be inverted or a position leaves the f32 range.
pub fn to_node_space(
    anim: &Animation,
    sources: &[GroupSource],
    globals: &[Matrix4<f64>],
) -> Result<Animation, usize> {
    let mut out = anim.clone();
    let per_frame = (3 * anim.vertex_count).max(1);
    for (vertices, node, inv) in group_inverses(&anim.groups, sources, globals)? {
        for frame in out.positions.chunks_exact_mut(per_frame) {
            if !frame_to_node(frame, vertices.clone(), &inv) {
                return Err(node);
            }
        }
    }
    Ok(out)
}

/// A glTF clip's frames in the space of each group's node (what
/// [`to_node_space`] gives), sampled and converted as they are read: the
/// streaming encoder reads a long clip through it a segment at a time.
struct NodeSpace<'c> {
    clip: &'c ClipFrames,
    groups: Vec<GroupInverse>,
    path: &'c Path,
}

impl<'c> NodeSpace<'c> {
    /// `clip` (with the groups of `shape`, bound to nodes by `sources`)
    /// converted by the inverses of `globals`; `Err(node)` if one cannot be
    /// inverted.
    fn new(
        clip: &'c ClipFrames,
        shape: &Animation,
        sources: &[GroupSource],
        globals: &[Matrix4<f64>],
        path: &'c Path,
    ) -> Result<NodeSpace<'c>, usize> {
        Ok(NodeSpace {
            clip,
            groups: group_inverses(&shape.groups, sources, globals)?,
            path,
        })
    }
}

impl FrameSource for NodeSpace<'_> {
    fn vertex_count(&self) -> usize {
        self.clip.vertex_count()
    }

    fn frame_count(&self) -> usize {
        self.clip.frame_count()
    }

    fn read_frames(&self, range: Range<usize>, out: &mut Vec<f32>) -> Result<(), InputError> {
        self.clip.read_frames(range.clone(), out)?;
        let per_frame = (3 * self.vertex_count()).max(1);
        for (f, frame) in out.chunks_exact_mut(per_frame).enumerate() {
            for (vertices, node, inv) in &self.groups {
                if !frame_to_node(frame, vertices.clone(), inv) {
                    return Err(bad_input(
                        self.path,
                        format!(
                            "frame {}: node {node}'s rest transform takes positions out of the f32 range",
                            range.start + f
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}

/// Removes from `json` what the baked clips replace (module doc).
fn drop_replaced(
    doc: &gltf::Document,
    json: &mut Value,
    sources: &[GroupSource],
    baked: &[usize],
    keep_skin: bool,
    dropped: &mut Dropped,
) {
    let n = doc.nodes().count();
    let mut bound = vec![false; n];
    for s in sources {
        bound[s.node] = true;
    }
    let mut parent = vec![None; n];
    for node in doc.nodes() {
        for c in node.children() {
            parent[c.index()] = Some(node.index());
        }
    }
    let mut ancestor = vec![false; n];
    for s in sources {
        let mut at = s.node;
        for _ in 0..1024 {
            match parent[at] {
                Some(p) => {
                    ancestor[p] = true;
                    at = p;
                }
                None => break,
            }
        }
    }
    // Joints of the bound nodes' skins that no other skinned node uses.
    let mut joint = vec![false; n];
    for node in doc.nodes().filter(|x| bound[x.index()]) {
        if let Some(skin) = node.skin() {
            for j in skin.joints() {
                joint[j.index()] = true;
            }
        }
    }
    for node in doc
        .nodes()
        .filter(|x| !bound[x.index()] && x.mesh().is_some())
    {
        if let Some(skin) = node.skin() {
            for j in skin.joints() {
                joint[j.index()] = false;
            }
        }
    }

    // Channels and samplers of the baked animations.
    let mut removed_animations = vec![];
    if let Some(anims) = json.get_mut("animations").and_then(Value::as_array_mut) {
        for &a in baked {
            let Some(anim) = anims.get_mut(a) else {
                continue;
            };
            let Some(channels) = anim.get_mut("channels").and_then(Value::as_array_mut) else {
                continue;
            };
            channels.retain(|ch| {
                let target = ch.get("target");
                let node = target
                    .and_then(|t| t.get("node"))
                    .and_then(Value::as_u64)
                    .map(|x| x as usize)
                    .filter(|&x| x < n);
                let path = target
                    .and_then(|t| t.get("path"))
                    .and_then(Value::as_str)
                    .unwrap_or("");
                let Some(node) = node else { return true };
                let transform = matches!(path, "translation" | "rotation" | "scale");
                let reason = if bound[node] && (transform || path == "weights") {
                    "bound node"
                } else if ancestor[node] && transform {
                    "ancestor of a bound node"
                } else if joint[node] && transform && !keep_skin {
                    "skin joint"
                } else {
                    return true;
                };
                dropped.channels.push(DroppedChannel {
                    animation: a,
                    node,
                    path: path.to_string(),
                    reason,
                });
                false
            });
            let used: BTreeSet<u64> = channels
                .iter()
                .filter_map(|c| c.get("sampler").and_then(Value::as_u64))
                .collect();
            let empty = channels.is_empty();
            if let Some(samplers) = anim.get_mut("samplers").and_then(Value::as_array_mut) {
                let map = retain_indexed(samplers, |i, _| used.contains(&(i as u64)));
                if let Some(channels) = anim.get_mut("channels").and_then(Value::as_array_mut) {
                    for c in channels {
                        remap_field(c, "sampler", &map);
                    }
                }
            }
            if empty {
                removed_animations.push(a);
            }
        }
        removed_animations.sort_unstable();
        for &a in removed_animations.iter().rev() {
            let name = anims[a]
                .get("name")
                .and_then(Value::as_str)
                .unwrap_or("")
                .to_string();
            anims.remove(a);
            dropped.animations.push((a, name));
        }
        dropped.animations.reverse();
    }
    if json
        .get("animations")
        .and_then(Value::as_array)
        .is_some_and(|a| a.is_empty())
    {
        if let Some(root) = json.as_object_mut() {
            root.remove("animations");
        }
    }
    drop_baked_morph_targets(json, sources, dropped);
    if keep_skin {
        return;
    }

    // Skins of the bound nodes.
    if let Some(nodes) = json.get_mut("nodes").and_then(Value::as_array_mut) {
        for (i, node) in nodes.iter_mut().enumerate() {
            if bound.get(i) == Some(&true) {
                if let Some(o) = node.as_object_mut() {
                    if o.remove("skin").is_some() {
                        dropped.skinned_nodes.push(i);
                    }
                }
            }
        }
    }
    // Meshes no node skins any more lose their skin attributes.
    let nodes: Vec<Value> = json
        .get("nodes")
        .and_then(Value::as_array)
        .cloned()
        .unwrap_or_default();
    let skinned_meshes: BTreeSet<u64> = nodes
        .iter()
        .filter(|x| x.get("skin").is_some())
        .filter_map(|x| x.get("mesh").and_then(Value::as_u64))
        .collect();
    let bound_meshes: BTreeSet<usize> = sources.iter().map(|s| s.mesh).collect();
    if let Some(meshes) = json.get_mut("meshes").and_then(Value::as_array_mut) {
        for &m in &bound_meshes {
            if skinned_meshes.contains(&(m as u64)) {
                continue;
            }
            let Some(prims) = meshes
                .get_mut(m)
                .and_then(|x| x.get_mut("primitives"))
                .and_then(Value::as_array_mut)
            else {
                continue;
            };
            for (p, prim) in prims.iter_mut().enumerate() {
                let Some(attrs) = prim.get_mut("attributes").and_then(Value::as_object_mut) else {
                    continue;
                };
                let names: Vec<String> = attrs
                    .keys()
                    .filter(|k| k.starts_with("JOINTS_") || k.starts_with("WEIGHTS_"))
                    .cloned()
                    .collect();
                for name in names {
                    attrs.remove(&name);
                    dropped.attributes.push(DroppedAttribute {
                        mesh: m,
                        primitive: p,
                        attribute: name,
                    });
                }
            }
        }
    }
    // Skins no node uses.
    let used: BTreeSet<u64> = nodes
        .iter()
        .filter_map(|x| x.get("skin").and_then(Value::as_u64))
        .collect();
    let Some(skins) = json.get_mut("skins").and_then(Value::as_array_mut) else {
        return;
    };
    let before = skins.len();
    let map = retain_indexed(skins, |i, _| used.contains(&(i as u64)));
    dropped.skins = (0..before).filter(|&i| map[i].is_none()).collect();
    let empty = skins.is_empty();
    if let Some(nodes) = json.get_mut("nodes").and_then(Value::as_array_mut) {
        for node in nodes {
            remap_field(node, "skin", &map);
        }
    }
    if empty {
        if let Some(root) = json.as_object_mut() {
            root.remove("skins");
        }
    }
}

/// Removes the morph targets (and default weights, and their names) of the
/// bound meshes whose weights no animation channel animates any more: the
/// streams hold that motion, and a viewer without the extension shows the
/// rest pose with the default weights of 0 (the targets are most of a
/// morph-animated file's bytes).
fn drop_baked_morph_targets(json: &mut Value, sources: &[GroupSource], dropped: &mut Dropped) {
    let nodes: Vec<Value> = json
        .get("nodes")
        .and_then(Value::as_array)
        .cloned()
        .unwrap_or_default();
    let animated: BTreeSet<u64> = json
        .get("animations")
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
        .filter_map(|a| a.get("channels").and_then(Value::as_array))
        .flatten()
        .filter_map(|c| c.get("target"))
        .filter(|t| t.get("path").and_then(Value::as_str) == Some("weights"))
        .filter_map(|t| t.get("node").and_then(Value::as_u64))
        .filter_map(|n| nodes.get(n as usize)?.get("mesh")?.as_u64())
        .collect();
    let bound_meshes: BTreeSet<usize> = sources.iter().map(|s| s.mesh).collect();
    let Some(meshes) = json.get_mut("meshes").and_then(Value::as_array_mut) else {
        return;
    };
    for &m in &bound_meshes {
        if animated.contains(&(m as u64)) {
            continue;
        }
        let Some(mesh) = meshes.get_mut(m).and_then(Value::as_object_mut) else {
            continue;
        };
        let mut count = 0;
        if let Some(prims) = mesh.get_mut("primitives").and_then(Value::as_array_mut) {
            for prim in prims.iter_mut().filter_map(Value::as_object_mut) {
                if let Some(t) = prim.remove("targets") {
                    count = count.max(t.as_array().map_or(0, Vec::len));
                }
            }
        }
        if count > 0 {
            mesh.remove("weights");
            if let Some(extras) = mesh.get_mut("extras").and_then(Value::as_object_mut) {
                extras.remove("targetNames");
            }
            dropped.morph_targets.push((m, count));
        }
    }
}

/// Keeps the items `keep` says, and returns each old index's new one.
fn retain_indexed(
    items: &mut Vec<Value>,
    keep: impl Fn(usize, &Value) -> bool,
) -> Vec<Option<usize>> {
    let mut map = vec![None; items.len()];
    let mut kept = vec![];
    for (i, item) in std::mem::take(items).into_iter().enumerate() {
        if keep(i, &item) {
            map[i] = Some(kept.len());
            kept.push(item);
        }
    }
    *items = kept;
    map
}

/// Replaces the index in `value[key]` by its new one (removes the field if
/// its target is gone).
fn remap_field(value: &mut Value, key: &str, map: &[Option<usize>]) {
    let Some(o) = value.as_object_mut() else {
        return;
    };
    let Some(old) = o.get(key).and_then(Value::as_u64) else {
        return;
    };
    match map.get(old as usize).copied().flatten() {
        Some(new) => {
            o.insert(key.into(), json!(new));
        }
        None => {
            o.remove(key);
        }
    }
}

/// Every place of the JSON that holds an accessor index, as mutable references.
fn accessor_refs(json: &mut Value) -> Vec<&mut Value> {
    let mut out = vec![];
    let Some(root) = json.as_object_mut() else {
        return out;
    };
    for (key, list) in root.iter_mut() {
        let Some(list) = list.as_array_mut() else {
            continue;
        };
        match key.as_str() {
            "meshes" => {
                for mesh in list {
                    let Some(prims) = mesh.get_mut("primitives").and_then(Value::as_array_mut)
                    else {
                        continue;
                    };
                    for prim in prims {
                        let Some(p) = prim.as_object_mut() else {
                            continue;
                        };
                        for (k, v) in p.iter_mut() {
                            match k.as_str() {
                                "indices" => out.push(v),
                                "attributes" => {
                                    if let Some(a) = v.as_object_mut() {
                                        out.extend(a.values_mut());
                                    }
                                }
                                "targets" => {
                                    if let Some(ts) = v.as_array_mut() {
                                        for t in ts.iter_mut().filter_map(Value::as_object_mut) {
                                            out.extend(t.values_mut());
                                        }
                                    }
                                }
                                _ => {}
                            }
                        }
                    }
                }
            }
            "skins" => {
                for skin in list {
                    if let Some(v) = skin.get_mut("inverseBindMatrices") {
                        out.push(v);
                    }
                }
            }
            "animations" => {
                for anim in list {
                    let Some(samplers) = anim.get_mut("samplers").and_then(Value::as_array_mut)
                    else {
                        continue;
                    };
                    for s in samplers.iter_mut().filter_map(Value::as_object_mut) {
                        for (k, v) in s.iter_mut() {
                            if k == "input" || k == "output" {
                                out.push(v);
                            }
                        }
                    }
                }
            }
            _ => {}
        }
    }
    out
}

/// Every place that holds a buffer view index: accessors (and their sparse
/// parts) and images.
fn view_refs(json: &mut Value) -> Vec<&mut Value> {
    let mut out = vec![];
    let Some(root) = json.as_object_mut() else {
        return out;
    };
    for (key, list) in root.iter_mut() {
        let Some(list) = list.as_array_mut() else {
            continue;
        };
        match key.as_str() {
            "accessors" => {
                for a in list.iter_mut().filter_map(Value::as_object_mut) {
                    for (k, v) in a.iter_mut() {
                        match k.as_str() {
                            "bufferView" => out.push(v),
                            "sparse" => {
                                let Some(s) = v.as_object_mut() else { continue };
                                for (part, p) in s.iter_mut() {
                                    if part == "indices" || part == "values" {
                                        if let Some(bv) = p.get_mut("bufferView") {
                                            out.push(bv);
                                        }
                                    }
                                }
                            }
                            _ => {}
                        }
                    }
                }
            }
            "images" => {
                for i in list {
                    if let Some(v) = i.get_mut("bufferView") {
                        out.push(v);
                    }
                }
            }
            _ => {}
        }
    }
    out
}

/// Removes the items of `json[key]` that no reference uses (when `compact`)
/// and renumbers the references; returns the old-to-new map.
fn compact_list(
    json: &mut Value,
    key: &str,
    refs: fn(&mut Value) -> Vec<&mut Value>,
    compact: bool,
) -> Vec<Option<usize>> {
    let used: BTreeSet<u64> = refs(json).iter().filter_map(|v| v.as_u64()).collect();
    let Some(list) = json.get_mut(key).and_then(Value::as_array_mut) else {
        return vec![];
    };
    let map = retain_indexed(list, |i, _| !compact || used.contains(&(i as u64)));
    for r in refs(json) {
        if let Some(old) = r.as_u64() {
            if let Some(Some(new)) = map.get(old as usize) {
                *r = json!(new);
            }
        }
    }
    map
}

/// Compacts accessors and views (when `compact`) and copies every kept
/// view's bytes into one new buffer, each at its old offset's residue
/// modulo 4 (so that every accessor stays aligned). Returns the buffer and
/// the number of views.
fn rebuild_buffer(
    json: &mut Value,
    data: &[&[u8]],
    compact: bool,
    dropped: &mut Dropped,
    path: &Path,
) -> Result<(Vec<u8>, usize), InputError> {
    let map = compact_list(json, "accessors", accessor_refs, compact);
    dropped.accessors = map.iter().filter(|m| m.is_none()).count();
    let before: Vec<Value> = json
        .get("bufferViews")
        .and_then(Value::as_array)
        .cloned()
        .unwrap_or_default();
    let map = compact_list(json, "bufferViews", view_refs, compact);
    for (old, new) in before.iter().zip(&map) {
        if new.is_none() {
            dropped.buffer_views += 1;
            dropped.bytes += old.get("byteLength").and_then(Value::as_u64).unwrap_or(0) as usize;
        }
    }
    let used = if compact { used_ranges(json) } else { vec![] };
    let mut bin = vec![];
    let mut shifts = vec![];
    let Some(views) = json.get_mut("bufferViews").and_then(Value::as_array_mut) else {
        return Ok((bin, 0));
    };
    for (i, view) in views.iter_mut().enumerate() {
        let get = |k: &str| view.get(k).and_then(Value::as_u64);
        let buffer = get("buffer").unwrap_or(0) as usize;
        let offset = get("byteOffset").unwrap_or(0) as usize;
        let length = get("byteLength").unwrap_or(0) as usize;
        let bytes = data
            .get(buffer)
            .and_then(|b| b.get(offset..offset.checked_add(length)?))
            .ok_or_else(|| bad_input(path, format!("bufferView {i} lies outside its buffer")))?;
        // Only the bytes its accessors still read (from a multiple of 4, so
        // that every accessor stays aligned).
        let (lo, hi) = match used.get(i).copied().flatten() {
            Some((lo, hi)) if hi <= length && lo < hi => (lo & !3, hi),
            _ => (0, length),
        };
        dropped.bytes += length - (hi - lo);
        shifts.push(lo);
        while bin.len() % 4 != (offset + lo) % 4 {
            bin.push(0);
        }
        if let Some(o) = view.as_object_mut() {
            o.insert("buffer".into(), json!(0));
            o.insert("byteOffset".into(), json!(bin.len()));
            o.insert("byteLength".into(), json!(hi - lo));
        }
        bin.extend_from_slice(&bytes[lo..hi]);
    }
    let count = views.len();
    if let Some(accessors) = json.get_mut("accessors").and_then(Value::as_array_mut) {
        for a in accessors.iter_mut().filter_map(Value::as_object_mut) {
            let Some(view) = a.get("bufferView").and_then(Value::as_u64) else {
                continue;
            };
            let shift = shifts.get(view as usize).copied().unwrap_or(0);
            if shift > 0 {
                let at = a.get("byteOffset").and_then(Value::as_u64).unwrap_or(0) as usize;
                a.insert("byteOffset".into(), json!(at.saturating_sub(shift)));
            }
        }
    }
    Ok((bin, count))
}

/// Bytes of one element of an accessor (matrix columns padded to 4 bytes).
fn element_size(component_type: u64, kind: &str) -> Option<usize> {
    let size = match component_type {
        5120 | 5121 => 1,
        5122 | 5123 => 2,
        5125 | 5126 => 4,
        _ => return None,
    };
    let (cols, rows) = match kind {
        "SCALAR" => (1, 1),
        "VEC2" => (1, 2),
        "VEC3" => (1, 3),
        "VEC4" => (1, 4),
        "MAT2" => (2, 2),
        "MAT3" => (3, 3),
        "MAT4" => (4, 4),
        _ => return None,
    };
    Some(if cols == 1 {
        rows * size
    } else {
        cols * (rows * size).div_ceil(4) * 4
    })
}

/// For each buffer view, the byte range its accessors read, or `None` when
/// it is read whole (an image, a sparse part, an accessor this cannot size)
/// or not by an accessor.
fn used_ranges(json: &Value) -> Vec<Option<(usize, usize)>> {
    let views = json.get("bufferViews").and_then(Value::as_array);
    let n = views.map_or(0, Vec::len);
    let mut range: Vec<Option<(usize, usize)>> = vec![None; n];
    let mut whole = vec![false; n];
    let as_index = |v: Option<&Value>| {
        v.and_then(Value::as_u64)
            .map(|x| x as usize)
            .filter(|&x| x < n)
    };
    for image in json
        .get("images")
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
    {
        if let Some(v) = as_index(image.get("bufferView")) {
            whole[v] = true;
        }
    }
    for a in json
        .get("accessors")
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
    {
        if let Some(sparse) = a.get("sparse") {
            for part in ["indices", "values"] {
                if let Some(v) = as_index(sparse.get(part).and_then(|p| p.get("bufferView"))) {
                    whole[v] = true;
                }
            }
        }
        let Some(v) = as_index(a.get("bufferView")) else {
            continue;
        };
        let get = |k: &str| a.get(k).and_then(Value::as_u64);
        let size = element_size(
            get("componentType").unwrap_or(0),
            a.get("type").and_then(Value::as_str).unwrap_or(""),
        );
        let stride = views
            .and_then(|vs| vs.get(v))
            .and_then(|x| x.get("byteStride"))
            .and_then(Value::as_u64)
            .map(|s| s as usize);
        let count = get("count").unwrap_or(0) as usize;
        let (Some(size), true) = (size, count > 0) else {
            whole[v] = true;
            continue;
        };
        let start = get("byteOffset").unwrap_or(0) as usize;
        let end = (count - 1)
            .checked_mul(stride.unwrap_or(size))
            .and_then(|x| x.checked_add(start)?.checked_add(size));
        let Some(end) = end else {
            whole[v] = true;
            continue;
        };
        range[v] = Some(match range[v] {
            Some((lo, hi)) => (lo.min(start), hi.max(end)),
            None => (start, end),
        });
    }
    range
        .into_iter()
        .zip(whole)
        .map(|(r, w)| if w { None } else { r })
        .collect()
}

impl EncodedAsset {
    /// The asset as a GLB: JSON chunk padded with spaces, BIN chunk with
    /// zeros, both to 4 bytes. `None` if it exceeds the 4 GiB a GLB holds.
    pub fn to_glb(&self) -> Option<Vec<u8>> {
        let mut j = serde_json::to_vec(&self.json).ok()?;
        while !j.len().is_multiple_of(4) {
            j.push(b' ');
        }
        let mut b = self.bin.clone();
        while !b.len().is_multiple_of(4) {
            b.push(0);
        }
        let total = 12 + 8 + j.len() + 8 + b.len();
        let total32 = u32::try_from(total).ok()?;
        let mut out = Vec::with_capacity(total);
        out.extend_from_slice(b"glTF");
        for x in [2, total32, j.len() as u32] {
            out.extend_from_slice(&x.to_le_bytes());
        }
        out.extend_from_slice(b"JSON");
        out.extend_from_slice(&j);
        out.extend_from_slice(&(b.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&b);
        Some(out)
    }

    /// The asset as `.gltf` JSON whose buffer is the side file `bin_uri`
    /// (relative to the JSON file; its bytes are [`EncodedAsset::bin`]).
    pub fn to_gltf(&self, bin_uri: &str) -> Vec<u8> {
        let mut json = self.json.clone();
        if let Some(b) = json
            .get_mut("buffers")
            .and_then(|b| b.get_mut(0))
            .and_then(Value::as_object_mut)
        {
            b.insert("uri".into(), json!(bin_uri));
        }
        serde_json::to_vec_pretty(&json).unwrap_or_default()
    }

    /// Writes the asset: `.gltf` (any case) as JSON with the side file
    /// `STEM.bin` beside it, anything else as GLB. Returns the bytes
    /// written (both files for `.gltf`).
    pub fn write(&self, path: &Path) -> Result<usize, AssetError> {
        let failed = |p: &Path, error| AssetError::Write {
            path: p.to_path_buf(),
            error,
        };
        let is_gltf = path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("gltf"));
        if is_gltf {
            let stem = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "asset".into());
            let bin_name = format!("{stem}.bin");
            let bin_path = path.with_file_name(&bin_name);
            let uri = bin_name.replace('%', "%25").replace(' ', "%20");
            let text = self.to_gltf(&uri);
            write_atomic(&bin_path, &self.bin).map_err(|e| failed(&bin_path, e))?;
            write_atomic(path, &text).map_err(|e| failed(path, e))?;
            Ok(text.len() + self.bin.len())
        } else {
            let glb = self.to_glb().ok_or_else(|| {
                failed(
                    path,
                    std::io::Error::other("the asset exceeds the 4 GiB a GLB holds"),
                )
            })?;
            write_atomic(path, &glb).map_err(|e| failed(path, e))?;
            Ok(glb.len())
        }
    }
}
