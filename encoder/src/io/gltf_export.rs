//! glTF 2.0 export of a .dym file (`dymesh export`).
//!
//! Two forms, both standard glTF that any viewer plays (three.js, Babylon.js,
//! Godot, Blender):
//!
//! * [`Form::Pca`] (the default): the clustered PCA model itself as morph
//!   targets, so the GPU reconstructs every frame with the usual morph sum
//!   `position = base + sum_t weight_t * target_t`. For cluster `c` with basis
//!   size `N_c`, shift `S_c`, means `M_c` and basis `B_c` (FORMAT.md section 8)
//!   and vertex `v` of `c` with coefficients `C[v]`:
//!   - the base position is frame 0 of the model (before the decoder's
//!     rounding): `origin + step * (M_c[a] + sum_k C[v][k] B_c[a][k] / 2^S_c)`;
//!   - 3 targets per component `k` (axes x, y, z), sparse over the cluster's
//!     vertices: target `(c, k, a)` moves vertex `v` by `step * C[v][k]` along
//!     axis `a`; its weight in frame `f` is
//!     `(B_c[3f + a][k] - B_c[a][k]) / 2^S_c`;
//!   - 3 targets for the cluster's mean (a unit move of its vertices along each
//!     axis) weighted by `step * (M_c[3f + a] - M_c[a])`.
//!
//!   That is `3 (N_c + 1)` targets per cluster, and a weights animation with
//!   one keyframe per frame. A file of several temporal segments has each
//!   segment's targets (named `s{segment}.c{cluster}...`), weighted as above
//!   relative to the segment's first frame in its own frames and 0 elsewhere,
//!   and for each segment after the first one dense target
//!   (`s{segment}.start`) that moves the base to the segment's first frame,
//!   at weight 1 in its frames. At a keyframe the sum equals the decoder's `f32`
//!   output up to the decoder's final rounding to the grid (half a grid step)
//!   and `f32` rounding.
//! * [`Form::Frames`]: frame 0 as the base and one dense target per later
//!   frame (its displacement from frame 0), one weight at 1 per keyframe.
//!
//! Vertex order and triangles are as decoded, one glTF mesh (and node) per
//! group with its name, all sharing the positions and the targets; the clip
//! runs at the file's frame rate from its start time (duration `start +
//! (F - 1) / fps`). The output is a binary `.glb` or a `.gltf` with the
//! buffer embedded as a `data:` URI.

use dymesh_decoder::codec::reconstruction::reconstruct;
use dymesh_decoder::{Cluster, Decoder, Error as DecodeError, Info};
use serde_json::{json, Value};
use std::fmt;

/// Which morph-target form to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Form {
    /// The PCA model as `3 (N_c + 1)` sparse targets per cluster.
    #[default]
    Pca,
    /// One dense target per frame after the first.
    Frames,
}

/// How the weights animation interpolates between frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Interpolation {
    /// Linear blend between frames (smooth playback; exact at keyframes).
    #[default]
    Linear,
    /// Hold each frame until the next.
    Step,
}

/// The container of the output.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Container {
    /// Binary glTF (`.glb`).
    #[default]
    Glb,
    /// JSON glTF with the buffer embedded as a base64 `data:` URI (`.gltf`).
    Gltf,
}

impl Container {
    /// The container for a file name: `.gltf` is JSON, anything else binary.
    pub fn for_path(path: &std::path::Path) -> Container {
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("gltf") => Container::Gltf,
            _ => Container::Glb,
        }
    }
}

/// Export settings.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportOptions {
    /// Morph-target form.
    pub form: Form,
    /// Frames per second of the animation (keyframe `f` at `start + f /
    /// fps` s): the file's own rate where it has one ([`ExportOptions::with_time`]).
    pub fps: f32,
    /// Time of the first keyframe, in seconds.
    pub start: f32,
    /// Interpolation of the weights animation.
    pub interpolation: Interpolation,
    /// Output container.
    pub container: Container,
    /// Name of the mesh, node and animation.
    pub name: String,
}

impl Default for ExportOptions {
    fn default() -> Self {
        ExportOptions {
            form: Form::Pca,
            fps: 30.0,
            start: 0.0,
            interpolation: Interpolation::Linear,
            container: Container::Glb,
            name: "dymesh".into(),
        }
    }
}

impl ExportOptions {
    /// These options with the file's time base where it has one (its frame
    /// rate and start) and `fps` is not given; `None` if the file has no
    /// rate and none is given (the caller then chooses one).
    pub fn with_time(mut self, info: &Info, fps: Option<f32>) -> Option<ExportOptions> {
        match (fps, info.frame_rate()) {
            (Some(f), _) => {
                self.fps = f;
                self.start = info.start_time().unwrap_or(0.0) as f32;
            }
            (None, Some((n, d))) => {
                self.fps = (f64::from(n) / f64::from(d)) as f32;
                self.start = info.start_time().unwrap_or(0.0) as f32;
            }
            (None, None) => return None,
        }
        Some(self)
    }
}

/// What export produced, for reports.
#[derive(Debug, Clone, PartialEq)]
pub struct Exported {
    /// The file's bytes.
    pub bytes: Vec<u8>,
    /// Number of morph targets.
    pub targets: usize,
    /// Vertices, triangles and frames of the mesh.
    pub vertices: usize,
    pub triangles: usize,
    pub frames: usize,
    /// glTF meshes written: one per group.
    pub meshes: usize,
    /// The clip's duration in seconds (the last keyframe's time).
    pub duration: f32,
}

/// Why an export failed.
#[derive(Debug)]
pub enum ExportError {
    /// The .dym file does not decode.
    Decode(DecodeError),
    /// The settings are unusable (e.g. a non-positive frame rate).
    Options(String),
    /// The PCA model read from the decoder does not reproduce its output
    /// (an internal error: please report it).
    Model(String),
}

impl fmt::Display for ExportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ExportError::Decode(e) => write!(f, "{e}"),
            ExportError::Options(m) => write!(f, "{m}"),
            ExportError::Model(m) => write!(f, "internal error: {m}"),
        }
    }
}

impl std::error::Error for ExportError {}

impl From<DecodeError> for ExportError {
    fn from(e: DecodeError) -> Self {
        ExportError::Decode(e)
    }
}

/// The clustered PCA model of one temporal segment of a file (the whole
/// file when it has one segment), as the decoder holds it.
///
/// This is the interface the exporter needs from the decoder.
/// [`SegmentModel`] implements it with the decoder's accessors (and
/// [`PcaModel`] checks the copy against the decoder's own output on every
/// frame). `F` below is the segment's frame count.
pub trait PcaSource {
    /// The header.
    fn info(&self) -> &Info;
    /// The frames of the file this model codes.
    fn frames(&self) -> std::ops::Range<u32>;
    /// Cluster of vertex `v` (output order).
    fn vertex_cluster(&self, v: u32) -> u32;
    /// Basis size `N_c`.
    fn cluster_basis_size(&self, c: u32) -> u32;
    /// Reconstruction shift `S_c`.
    fn cluster_shift(&self, c: u32) -> u32;
    /// Means `M_c`: `3 F` values, row `3 f + axis`.
    fn cluster_means(&self, c: u32) -> &[i32];
    /// Basis `B_c`: `3 F` rows of `N_c` values, row-major (row `3 f + axis`).
    fn cluster_basis(&self, c: u32) -> &[i32];
    /// Coefficients `C[v]` of vertex `v`: `N_c` values.
    fn vertex_coefficients(&self, v: u32) -> &[i32];
}

/// A decoded file: the PCA model of each temporal segment (copied out of
/// the decoder through its accessors), the triangles and the decoder's grid
/// positions of every frame.
pub struct PcaModel {
    info: Info,
    triangles: Vec<[u32; 3]>,
    /// Per group (one for a file without a group table): its name and
    /// triangle range.
    groups: Vec<(String, std::ops::Range<u32>)>,
    /// Frame-major grid positions as the decoder outputs them.
    grid: Vec<[i32; 3]>,
    /// One model per segment, in frame order.
    segments: Vec<SegmentModel>,
}

/// The clustered PCA model of one temporal segment ([`PcaSource`]).
pub struct SegmentModel {
    info: Info,
    frames: std::ops::Range<u32>,
    labels: Vec<u32>,
    /// Per cluster: basis size and shift.
    clusters: Vec<(u32, u32)>,
    /// Per cluster: means `M_c`.
    means: Vec<Vec<i32>>,
    /// Per cluster: basis `B_c`.
    bases: Vec<Vec<i32>>,
    /// Coefficients of every vertex, back to back; `coef_offsets[v]` is where `v`'s start.
    coefs: Vec<i32>,
    coef_offsets: Vec<usize>,
}

impl SegmentModel {
    /// The model of the segment `dec` holds.
    fn read(dec: &Decoder<'_>) -> SegmentModel {
        let info = *dec.info();
        let frames = dec.segment().frames();
        let models: Vec<Cluster<'_>> = (0..dec.segment().cluster_count)
            .filter_map(|c| dec.cluster(c))
            .collect();
        let clusters = models.iter().map(|c| (c.basis_size(), c.shift())).collect();
        let means = models.iter().map(|c| c.mean().to_vec()).collect();
        let rows = 3 * frames.len();
        let bases = models
            .iter()
            .map(|c| {
                let n = c.basis_size() as usize;
                (0..rows * n)
                    .filter_map(|i| c.basis_value((i / n) as u32, (i % n) as u32))
                    .collect()
            })
            .collect();
        let v = info.vertex_count as usize;
        let mut labels = vec![0u32; v];
        let mut coefs = Vec::new();
        let mut coef_offsets = vec![0usize; v];
        dec.for_each_vertex(|out, c, values| {
            labels[out as usize] = c;
            coef_offsets[out as usize] = coefs.len();
            coefs.extend_from_slice(values);
        });
        SegmentModel {
            info,
            frames,
            labels,
            clusters,
            means,
            bases,
            coefs,
            coef_offsets,
        }
    }

    /// The model's grid position of vertex `i` at the segment's frame `f`
    /// (before the decoder's final rounding), world units, in `f64`.
    fn position(&self, f: usize, i: u32) -> [f64; 3] {
        let step = f64::from(self.info.grid_step);
        let origin = self.info.grid_origin.map(f64::from);
        let c = self.vertex_cluster(i);
        let n = self.cluster_basis_size(c) as usize;
        let scale = 0.5f64.powi(self.cluster_shift(c) as i32);
        let (means, basis) = (self.cluster_means(c), self.cluster_basis(c));
        let coef = self.vertex_coefficients(i);
        let mut p = [0f64; 3];
        for a in 0..3 {
            let acc: f64 = coef
                .iter()
                .zip(&basis[(3 * f + a) * n..][..n])
                .map(|(&cv, &bv)| f64::from(cv) * f64::from(bv))
                .sum();
            p[a] = origin[a] + step * (f64::from(means[3 * f + a]) + acc * scale);
        }
        p
    }
}

impl PcaModel {
    /// Decodes `bytes` and reads the model of each segment out of the
    /// decoder.
    pub fn new(bytes: &[u8]) -> Result<PcaModel, ExportError> {
        let info = Info::parse(bytes)?;
        let mut work = vec![0i32; info.work_words()];
        let v = info.vertex_count as usize;
        let frames = info.frame_count as usize;
        let mut triangles = vec![[0u32; 3]; info.triangle_count as usize];
        let mut grid = vec![[0i32; 3]; v * frames];
        let mut dec = Decoder::new(bytes, &mut work)?;
        dec.triangles(&mut triangles)?;
        let groups = (0..info.group_count())
            .filter_map(|g| dec.group(g))
            .map(|g| (g.name().to_string(), g.triangles()))
            .collect();
        let mut segments = Vec::with_capacity(info.segment_count as usize);
        for s in 0..info.segment_count {
            dec.load_segment(s)?;
            let range = dec.segment().frames();
            for f in range.clone() {
                let at = f as usize * v;
                dec.decode_frame(f, &mut grid[at..at + v])?;
            }
            segments.push(SegmentModel::read(&dec));
        }
        let model = PcaModel {
            info,
            triangles,
            groups,
            grid,
            segments,
        };
        model.check()?;
        Ok(model)
    }

    /// Recomputes every frame from the model with the decoder's
    /// reconstruction and compares with the decoder's output.
    fn check(&self) -> Result<(), ExportError> {
        let v = self.info.vertex_count as usize;
        for m in &self.segments {
            for f in m.frames.clone() {
                let own = (f - m.frames.start) as usize;
                for i in 0..v {
                    let c = m.labels[i];
                    let (means, basis) = (m.cluster_means(c), m.cluster_basis(c));
                    let n = m.cluster_basis_size(c) as usize;
                    let coef = m.vertex_coefficients(i as u32);
                    for a in 0..3 {
                        let row = 3 * own + a;
                        let g = reconstruct(
                            means[row],
                            coef,
                            &basis[row * n..][..n],
                            m.cluster_shift(c),
                        );
                        if g != self.grid[f as usize * v + i][a] {
                            return Err(ExportError::Model(format!(
                                "model does not reproduce frame {f}, vertex {i}"
                            )));
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// The header.
    pub fn info(&self) -> &Info {
        &self.info
    }

    /// The model of each temporal segment, in frame order (one for a file
    /// without segments).
    pub fn segments(&self) -> &[SegmentModel] {
        &self.segments
    }

    /// Triangles as decoded.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// The decoder's `f32` position of vertex `v` in frame `f`.
    pub fn position(&self, f: usize, v: usize) -> [f32; 3] {
        let g = self.grid[f * self.info.vertex_count as usize + v];
        self.info.grid_to_f32(g)
    }
}

impl PcaSource for SegmentModel {
    fn info(&self) -> &Info {
        &self.info
    }
    fn frames(&self) -> std::ops::Range<u32> {
        self.frames.clone()
    }
    fn vertex_cluster(&self, v: u32) -> u32 {
        self.labels[v as usize]
    }
    fn cluster_basis_size(&self, c: u32) -> u32 {
        self.clusters[c as usize].0
    }
    fn cluster_shift(&self, c: u32) -> u32 {
        self.clusters[c as usize].1
    }
    fn cluster_means(&self, c: u32) -> &[i32] {
        &self.means[c as usize]
    }
    fn cluster_basis(&self, c: u32) -> &[i32] {
        &self.bases[c as usize]
    }
    fn vertex_coefficients(&self, v: u32) -> &[i32] {
        let n = self.clusters[self.labels[v as usize] as usize].0 as usize;
        &self.coefs[self.coef_offsets[v as usize]..][..n]
    }
}

/// Exports a .dym file as glTF.
///
/// ```
/// use dymesh_encoder::io::gltf_export::{export, ExportOptions};
/// use dymesh_encoder::{encode, Animation, Options};
/// // A tetrahedron whose apex rises over 8 frames.
/// let mut positions = vec![];
/// for f in 0..8 {
///     positions.extend([0., 0., 0., 1., 0., 0., 0., 1., 0., 0., 0., 1. + f as f32 / 8.]);
/// }
/// let triangles = vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]];
/// let anim = Animation { vertex_count: 4, frame_count: 8, positions, triangles, ..Default::default() };
/// let dym = encode(&anim, &Options::default()).unwrap().bytes;
/// let glb = export(&dym, &ExportOptions::default()).unwrap();
/// assert_eq!(&glb.bytes[..4], b"glTF");
/// ```
pub fn export(dym: &[u8], opts: &ExportOptions) -> Result<Exported, ExportError> {
    if !(opts.fps.is_finite() && opts.fps > 0.0) {
        return Err(ExportError::Options(format!(
            "frame rate {} is not a positive number",
            opts.fps
        )));
    }
    let model = PcaModel::new(dym)?;
    Ok(export_model(&model, opts))
}

/// Exports an already decoded model.
pub fn export_model(model: &PcaModel, opts: &ExportOptions) -> Exported {
    let info = *model.info();
    let v = info.vertex_count as usize;
    let frames = info.frame_count as usize;
    let mut b = Builder::default();
    let (base, targets, weights, names) = match opts.form {
        Form::Pca => pca_targets(model, &mut b),
        Form::Frames => frame_targets(model, &mut b),
    };
    let base_acc = b.vec3_dense(&base, Some(ARRAY_BUFFER));
    let times: Vec<f32> = (0..frames)
        .map(|f| opts.start + f as f32 / opts.fps)
        .collect();
    let n_targets = targets.len();
    // One mesh (and node) per group, with the group's name and triangles,
    // all sharing the positions and the morph targets; a file without a
    // group table is one mesh with the export's name.
    let named = model.info.named_groups > 0;
    let mut meshes = vec![];
    let mut nodes = vec![];
    for (g, (name, range)) in model.groups.iter().enumerate() {
        let name = if named {
            name.clone()
        } else {
            opts.name.clone()
        };
        let tris = &model.triangles()[range.start as usize..range.end as usize];
        let mut primitive = json!({
            "attributes": {"POSITION": base_acc},
            "indices": b.indices(tris, v),
            "mode": 4,
        });
        let mut mesh = json!({"name": name, "primitives": []});
        let mut node = json!({"name": name, "mesh": g});
        if n_targets > 0 {
            primitive["targets"] =
                Value::Array(targets.iter().map(|&a| json!({ "POSITION": a })).collect());
            mesh["extras"] = json!({ "targetNames": names });
            node["weights"] = json!(vec![0.0; n_targets]);
        }
        mesh["primitives"] = json!([primitive]);
        meshes.push(mesh);
        nodes.push(node);
    }
    let mut animations = vec![];
    if n_targets > 0 {
        let input = b.scalars(&times, true);
        let output = b.scalars(&weights, false);
        let interpolation = match opts.interpolation {
            Interpolation::Linear => "LINEAR",
            Interpolation::Step => "STEP",
        };
        let channels: Vec<Value> = (0..nodes.len())
            .map(|n| json!({"sampler": 0, "target": {"node": n, "path": "weights"}}))
            .collect();
        animations.push(json!({
            "name": opts.name,
            "samplers": [{"input": input, "output": output, "interpolation": interpolation}],
            "channels": channels,
        }));
    }
    let form = match opts.form {
        Form::Pca => "pca",
        Form::Frames => "frames",
    };
    let mut doc = json!({
        "asset": {"version": "2.0", "generator": concat!("dymesh ", env!("CARGO_PKG_VERSION"))},
        "scene": 0,
        "scenes": [{"nodes": (0..nodes.len()).collect::<Vec<_>>()}],
        "nodes": nodes,
        "meshes": meshes,
        "accessors": b.accessors,
        "bufferViews": b.views,
        "buffers": [{"byteLength": b.bin.len()}],
        "extras": {"dymesh": {"form": form, "frames": frames, "fps": opts.fps, "start": opts.start}},
    });
    if !animations.is_empty() {
        doc["animations"] = Value::Array(animations);
    }
    let bytes = match opts.container {
        Container::Glb => glb(&doc, &b.bin),
        Container::Gltf => {
            doc["buffers"][0]["uri"] = json!(format!(
                "data:application/octet-stream;base64,{}",
                base64(&b.bin)
            ));
            serde_json::to_vec_pretty(&doc).expect("JSON of plain values")
        }
    };
    Exported {
        bytes,
        targets: n_targets,
        vertices: v,
        triangles: model.triangles().len(),
        frames,
        meshes: model.groups.len(),
        duration: times.last().copied().unwrap_or(opts.start),
    }
}

/// `(base positions, target accessors, weights frame-major, target names)`.
type Targets = (Vec<[f32; 3]>, Vec<usize>, Vec<f32>, Vec<String>);

fn pca_targets(m: &PcaModel, b: &mut Builder) -> Targets {
    let info = *m.info();
    let v = info.vertex_count as usize;
    let frames = info.frame_count as usize;
    let step = f64::from(info.grid_step);
    let several = m.segments.len() > 1;
    let mut base = vec![[0f32; 3]; v];
    let mut targets = vec![];
    // Per target: its weight in every frame.
    let mut series: Vec<Vec<f32>> = vec![];
    let mut names = vec![];
    for (s, seg) in m.segments.iter().enumerate() {
        let own = seg.frames.start as usize..seg.frames.end as usize;
        // A target's weight in frame `f`: `w(f - own.start)` in the
        // segment's frames, 0 elsewhere.
        let weights = |w: &dyn Fn(usize) -> f32| -> Vec<f32> {
            (0..frames)
                .map(|f| {
                    if own.contains(&f) {
                        w(f - own.start)
                    } else {
                        0.0
                    }
                })
                .collect()
        };
        let prefix = if several {
            format!("s{s}.")
        } else {
            String::new()
        };
        // The segment's first frame from its model: the base for the
        // first segment; for a later one, a dense target moving the base
        // there, at weight 1 during the segment.
        let start: Vec<[f64; 3]> = (0..v as u32).map(|i| seg.position(0, i)).collect();
        if s == 0 {
            for (b, p) in base.iter_mut().zip(&start) {
                *b = p.map(|x| x as f32);
            }
        } else {
            let d: Vec<[f32; 3]> = start
                .iter()
                .zip(&base)
                .map(|(p, b)| [0, 1, 2].map(|a| (p[a] - f64::from(b[a])) as f32))
                .collect();
            targets.push(b.vec3_dense(&d, Some(ARRAY_BUFFER)));
            series.push(weights(&|_| 1.0));
            names.push(format!("{prefix}start"));
        }
        let mut members: Vec<Vec<u32>> = vec![vec![]; seg.clusters.len()];
        for i in 0..v as u32 {
            members[seg.vertex_cluster(i) as usize].push(i);
        }
        for (c, verts) in members.iter().enumerate() {
            if verts.is_empty() {
                continue;
            }
            let c32 = c as u32;
            let n = seg.cluster_basis_size(c32) as usize;
            let scale = 0.5f64.powi(seg.cluster_shift(c32) as i32);
            let means = seg.cluster_means(c32);
            let basis = seg.cluster_basis(c32);
            let indices = b.sparse_indices(verts, v);
            for comp in 0..n {
                for a in 0..3 {
                    let values: Vec<f32> = verts
                        .iter()
                        .map(|&i| (step * f64::from(seg.vertex_coefficients(i)[comp])) as f32)
                        .collect();
                    targets.push(b.vec3_sparse(v, indices, verts.len(), a, &values));
                    series.push(weights(&|f| {
                        let d = i64::from(basis[(3 * f + a) * n + comp])
                            - i64::from(basis[a * n + comp]);
                        (d as f64 * scale) as f32
                    }));
                    names.push(format!("{prefix}c{c}.k{comp}.{}", AXES[a]));
                }
            }
            for a in 0..3 {
                let ones = vec![1f32; verts.len()];
                targets.push(b.vec3_sparse(v, indices, verts.len(), a, &ones));
                series.push(weights(&|f| {
                    let d = i64::from(means[3 * f + a]) - i64::from(means[a]);
                    (step * d as f64) as f32
                }));
                names.push(format!("{prefix}c{c}.mean.{}", AXES[a]));
            }
        }
    }
    let t = targets.len();
    let mut weights = vec![0f32; frames * t];
    for (j, s) in series.iter().enumerate() {
        for (f, &w) in s.iter().enumerate() {
            weights[f * t + j] = w;
        }
    }
    (base, targets, weights, names)
}

fn frame_targets(m: &PcaModel, b: &mut Builder) -> Targets {
    let info = *m.info();
    let v = info.vertex_count as usize;
    let frames = info.frame_count as usize;
    let base: Vec<[f32; 3]> = (0..v).map(|i| m.position(0, i)).collect();
    let mut targets = vec![];
    let mut names = vec![];
    for f in 1..frames {
        let d: Vec<[f32; 3]> = (0..v)
            .map(|i| {
                let p = m.position(f, i);
                [p[0] - base[i][0], p[1] - base[i][1], p[2] - base[i][2]]
            })
            .collect();
        targets.push(b.vec3_dense(&d, Some(ARRAY_BUFFER)));
        names.push(format!("frame{f}"));
    }
    let t = targets.len();
    let mut weights = vec![0f32; frames * t];
    for f in 1..frames {
        weights[f * t + f - 1] = 1.0;
    }
    (base, targets, weights, names)
}

const AXES: [&str; 3] = ["x", "y", "z"];
const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
const FLOAT: u32 = 5126;
const UNSIGNED_SHORT: u32 = 5123;
const UNSIGNED_INT: u32 = 5125;

/// Accumulates the binary buffer, buffer views and accessors.
#[derive(Default)]
struct Builder {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

/// A sparse-index buffer view: its index and component type.
#[derive(Clone, Copy)]
struct SparseIndices {
    view: usize,
    component_type: u32,
}

impl Builder {
    /// Appends `bytes` as a new buffer view (4-byte aligned).
    fn view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let mut view =
            json!({"buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len()});
        if let Some(t) = target {
            view["target"] = json!(t);
        }
        self.bin.extend_from_slice(bytes);
        self.views.push(view);
        self.views.len() - 1
    }

    fn accessor(&mut self, a: Value) -> usize {
        self.accessors.push(a);
        self.accessors.len() - 1
    }

    fn vec3_dense(&mut self, values: &[[f32; 3]], target: Option<u32>) -> usize {
        let mut bytes = Vec::with_capacity(values.len() * 12);
        for p in values {
            for x in p {
                bytes.extend_from_slice(&x.to_le_bytes());
            }
        }
        let (min, max) = min_max(values.iter().copied(), false);
        let view = self.view(&bytes, target);
        self.accessor(json!({
            "bufferView": view, "componentType": FLOAT, "count": values.len(),
            "type": "VEC3", "min": min, "max": max,
        }))
    }

    fn sparse_indices(&mut self, verts: &[u32], vertex_count: usize) -> SparseIndices {
        let mut bytes = vec![];
        let component_type = if vertex_count <= usize::from(u16::MAX) {
            for &i in verts {
                bytes.extend_from_slice(&(i as u16).to_le_bytes());
            }
            UNSIGNED_SHORT
        } else {
            for &i in verts {
                bytes.extend_from_slice(&i.to_le_bytes());
            }
            UNSIGNED_INT
        };
        SparseIndices {
            view: self.view(&bytes, None),
            component_type,
        }
    }

    /// A VEC3 accessor of `count` zeros but for `values` on axis `axis` at
    /// the sparse indices.
    fn vec3_sparse(
        &mut self,
        count: usize,
        indices: SparseIndices,
        n: usize,
        axis: usize,
        values: &[f32],
    ) -> usize {
        let mut bytes = Vec::with_capacity(n * 12);
        let mut vec3 = Vec::with_capacity(n);
        for &x in values {
            let mut p = [0f32; 3];
            p[axis] = x;
            vec3.push(p);
            for y in p {
                bytes.extend_from_slice(&y.to_le_bytes());
            }
        }
        let (min, max) = min_max(vec3.into_iter(), n < count);
        let view = self.view(&bytes, None);
        self.accessor(json!({
            "componentType": FLOAT, "count": count, "type": "VEC3", "min": min, "max": max,
            "sparse": {
                "count": n,
                "indices": {"bufferView": indices.view, "componentType": indices.component_type},
                "values": {"bufferView": view},
            },
        }))
    }

    fn scalars(&mut self, values: &[f32], with_bounds: bool) -> usize {
        let bytes: Vec<u8> = values.iter().flat_map(|x| x.to_le_bytes()).collect();
        let view = self.view(&bytes, None);
        let mut a = json!({"bufferView": view, "componentType": FLOAT, "count": values.len(), "type": "SCALAR"});
        if with_bounds {
            let min = values.iter().copied().fold(f32::INFINITY, f32::min);
            let max = values.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            a["min"] = json!([min]);
            a["max"] = json!([max]);
        }
        self.accessor(a)
    }

    fn indices(&mut self, triangles: &[[u32; 3]], vertex_count: usize) -> usize {
        let mut bytes = vec![];
        let component_type = if vertex_count <= usize::from(u16::MAX) {
            for i in triangles.iter().flatten() {
                bytes.extend_from_slice(&(*i as u16).to_le_bytes());
            }
            UNSIGNED_SHORT
        } else {
            for i in triangles.iter().flatten() {
                bytes.extend_from_slice(&i.to_le_bytes());
            }
            UNSIGNED_INT
        };
        let max = triangles.iter().flatten().copied().max().unwrap_or(0);
        let min = triangles.iter().flatten().copied().min().unwrap_or(0);
        let view = self.view(&bytes, Some(ELEMENT_ARRAY_BUFFER));
        self.accessor(json!({
            "bufferView": view, "componentType": component_type,
            "count": triangles.len() * 3, "type": "SCALAR", "min": [min], "max": [max],
        }))
    }
}

/// Per-component minimum and maximum (with 0 included if `with_zero`), as
/// JSON numbers that read back as the same `f32`.
fn min_max(values: impl Iterator<Item = [f32; 3]>, with_zero: bool) -> (Vec<f64>, Vec<f64>) {
    let init = if with_zero { 0.0 } else { f32::INFINITY };
    let mut min = [init; 3];
    let mut max = [if with_zero { 0.0 } else { f32::NEG_INFINITY }; 3];
    for p in values {
        for a in 0..3 {
            min[a] = min[a].min(p[a]);
            max[a] = max[a].max(p[a]);
        }
    }
    let fix = |x: f32| if x.is_finite() { f64::from(x) } else { 0.0 };
    (min.map(fix).to_vec(), max.map(fix).to_vec())
}

/// A binary glTF: header, JSON chunk (space-padded), BIN chunk (zero-padded).
fn glb(doc: &Value, bin: &[u8]) -> Vec<u8> {
    let mut json = serde_json::to_vec(doc).expect("JSON of plain values");
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let mut bin = bin.to_vec();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    if !bin.is_empty() {
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
    }
    out
}

/// Standard base64 with padding.
fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(ALPHABET[(n >> (18 - 6 * i)) as usize & 63] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_known_values() {
        assert_eq!(base64(b""), "");
        assert_eq!(base64(b"f"), "Zg==");
        assert_eq!(base64(b"fo"), "Zm8=");
        assert_eq!(base64(b"foo"), "Zm9v");
        assert_eq!(base64(b"foobar"), "Zm9vYmFy");
    }

    #[test]
    fn container_from_extension() {
        use std::path::Path;
        assert_eq!(Container::for_path(Path::new("a.GLTF")), Container::Gltf);
        assert_eq!(Container::for_path(Path::new("a.glb")), Container::Glb);
    }
}
