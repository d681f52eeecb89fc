//! The morph-target fallback of the `DYMESH_mesh_animation` extension
//! (`docs/gltf-extension.md`, "Fallback"): each clip of the extension also
//! as morph targets and a weights animation that any glTF client plays,
//! within [`MAX_TARGETS`] targets per mesh.
//!
//! Per glTF mesh bound by the extension, [`add_fallback`] decodes every
//! clip's stream and stacks the displacements from the mesh's `POSITION`
//! (its rest pose) of every frame of every instance (a clip and the node it
//! binds the mesh through) into a matrix `D` (rows: frames, columns: `3 V`
//! coordinates of the mesh's bound primitives). The first `K` principal
//! directions of `D` (its best rank-`K` fit, from the eigenvectors of the
//! smaller Gram matrix `D D^T` or `D^T D`) become the mesh's `K` targets,
//! shared by every clip and node, and each instance gets a weights sampler
//! with the projections of its frames (LINEAR, one keyframe per frame, at
//! the clip's times). `K` is the smallest count for which every instance's
//! KG error against the decoded stream (over the mesh's vertices, per-frame
//! centroids) is at most [`FallbackOptions::kg`]; when even
//! `min(255, frames)` targets cannot meet it, [`add_fallback`] fails with
//! [`FallbackError::TooManyTargets`] and writes nothing.
//!
//! [`plain_asset`] is `dymesh export` of a glTF with the extension: the
//! fallback added, then the extension and its streams removed.

use super::error::InputError;
use super::file::read_file;
use super::gltf_extension::{self, EncodedAsset, EXTENSION};
use super::gltf_import::Source;
use crate::decode::decode_all;
use crate::metrics::centroid_deviation_sq;
use nalgebra::{DMatrix, SymmetricEigen};
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

/// The most morph targets a fallback mesh gets: three.js keeps morph
/// targets in a WebGL2 array texture, of which 256 layers are guaranteed.
pub const MAX_TARGETS: usize = 255;

/// What [`add_fallback`] aims at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FallbackOptions {
    /// The largest KG error (percent) of the fallback of each mesh in each
    /// clip against the decoded stream.
    pub kg: f64,
}

impl Default for FallbackOptions {
    /// 0.1 %, the default `--kg` of the streams themselves.
    fn default() -> Self {
        FallbackOptions { kg: 0.1 }
    }
}

/// The fallback of one mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshFallback {
    /// Index into `meshes`.
    pub mesh: usize,
    /// Morph targets written (0 for a mesh that does not move).
    pub targets: usize,
    /// Rows of the PCA: frames over all its instances.
    pub frames: usize,
    /// Vertices of its bound primitives.
    pub vertices: usize,
    /// The largest KG error (percent) of an instance, measured on the
    /// `f32` targets and weights as written.
    pub kg_percent: f64,
    /// The largest coordinate difference to the decoded stream.
    pub max_abs: f64,
}

/// What [`add_fallback`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct FallbackReport {
    /// The meshes, by index.
    pub meshes: Vec<MeshFallback>,
    /// Per extension clip, the index of the glTF animation that plays its
    /// fallback (`None` when none of its meshes moves).
    pub animations: Vec<Option<usize>>,
    /// Bytes added to the binary buffer.
    pub bytes: usize,
}

/// Why a fallback cannot be written.
#[derive(Debug, Clone, PartialEq)]
pub enum FallbackError {
    /// The asset has no extension, or it breaks a rule of the spec.
    Extension(String),
    /// The asset is valid but outside what the fallback supports.
    Unsupported(String),
    /// A clip's stream does not decode.
    Decode {
        /// Index of the clip.
        clip: usize,
        /// The decoder's error.
        error: dymesh_decoder::Error,
    },
    /// Even [`MAX_TARGETS`] targets (or one per frame) cannot meet the KG target.
    TooManyTargets {
        /// Index into `meshes`.
        mesh: usize,
        /// Frames over all the mesh's instances.
        frames: usize,
        /// The targets tried: `min(255, rank)`.
        targets: usize,
        /// The KG error (percent) those targets give.
        kg_percent: f64,
        /// The KG error asked for.
        target_kg: f64,
    },
}

impl fmt::Display for FallbackError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FallbackError::Extension(m) => write!(f, "{EXTENSION}: {m}"),
            FallbackError::Unsupported(m) => write!(f, "morph-target fallback: {m}"),
            FallbackError::Decode { clip, error } => {
                write!(f, "{EXTENSION}: clip {clip}: the stream does not decode: {error}")
            }
            FallbackError::TooManyTargets {
                mesh,
                frames,
                targets,
                kg_percent,
                target_kg,
            } => write!(
                f,
                "morph-target fallback: mesh {mesh} moves through {frames} frames that {targets} morph targets \
                 (at most {MAX_TARGETS}: the most a WebGL2 client is guaranteed to show) reproduce only within \
                 KG {} %, above the {target_kg} % asked for: give a larger --fallback-kg (at least {}), fewer \
                 clips (--animation), or no fallback",
                significant(*kg_percent),
                significant(*kg_percent)
            ),
        }
    }
}

impl std::error::Error for FallbackError {}

/// `x` with 3 significant digits (at least 4 decimals), rounded up so that
/// a target of that value is met.
fn significant(x: f64) -> String {
    if !(x.is_finite() && x > 0.0) {
        return format!("{x}");
    }
    let decimals = (2 - x.log10().floor() as i32).max(4) as usize;
    let scale = 10f64.powi(decimals as i32);
    format!("{:.*}", decimals, (x * scale).ceil() / scale)
}

fn ext_err(m: impl Into<String>) -> FallbackError {
    FallbackError::Extension(m.into())
}

fn index(v: &Value, key: &str) -> Option<usize> {
    v.get(key).and_then(Value::as_u64).map(|x| x as usize)
}

/// A bound primitive and its vertices in the stream's output.
type PrimitiveRows = (usize, std::ops::Range<usize>);

/// One clip and node through which a mesh moves: its frames are rows of the mesh's PCA.
struct Instance {
    clip: usize,
    node: usize,
    /// The decoded positions, frame-major, over the mesh's bound primitives in order.
    frames: Vec<f64>,
}

/// A mesh bound by the extension.
struct BoundMesh {
    /// Its bound primitives (sorted) and their vertex counts.
    primitives: Vec<(usize, usize)>,
    /// `POSITION` of those primitives, back to back.
    rest: Vec<f64>,
    instances: Vec<Instance>,
}

/// Adds the morph-target fallback of every clip of the asset's extension
/// (module doc) and sets each clip's `fallbackAnimation`. The asset is
/// unchanged when it fails.
pub fn add_fallback(
    asset: &mut EncodedAsset,
    opts: &FallbackOptions,
) -> Result<FallbackReport, FallbackError> {
    if !(opts.kg.is_finite() && opts.kg >= 0.0) {
        return Err(FallbackError::Unsupported(format!(
            "the KG target {} is not a number >= 0",
            opts.kg
        )));
    }
    let clips: Vec<Value> = asset
        .json
        .get("extensions")
        .and_then(|e| e.get(EXTENSION))
        .and_then(|e| e.get("clips"))
        .and_then(Value::as_array)
        .cloned()
        .ok_or_else(|| ext_err("the asset has no extension object with `clips`"))?;
    let glb = asset
        .to_glb()
        .ok_or_else(|| FallbackError::Unsupported("the asset exceeds 4 GiB".into()))?;
    let doc = gltf::Gltf::from_slice(&glb)
        .map_err(|e| ext_err(format!("the asset is not valid glTF: {e}")))?
        .document;
    let bin = &asset.bin[..];
    let mut meshes: BTreeMap<usize, BoundMesh> = BTreeMap::new();
    let mut times: Vec<Vec<f32>> = vec![];
    for (c, clip) in clips.iter().enumerate() {
        let view = index(clip, "bufferView")
            .and_then(|v| doc.views().nth(v))
            .ok_or_else(|| ext_err(format!("clip {c}: no such bufferView")))?;
        let stream = bin
            .get(view.offset()..view.offset() + view.length())
            .filter(|_| view.buffer().index() == 0)
            .ok_or_else(|| ext_err(format!("clip {c}: its bufferView lies outside the buffer")))?;
        let decoded =
            decode_all(stream).map_err(|error| FallbackError::Decode { clip: c, error })?;
        let rate = clip
            .get("frameRate")
            .and_then(Value::as_array)
            .and_then(|r| Some((r.first()?.as_u64()?, r.get(1)?.as_u64()?)))
            .filter(|&(n, d)| n >= 1 && d >= 1)
            .ok_or_else(|| ext_err(format!("clip {c}: `frameRate` is not two integers >= 1")))?;
        let start = clip.get("start").and_then(Value::as_f64).unwrap_or(0.0);
        let frames = decoded.info.frame_count as usize;
        times.push(
            (0..frames)
                .map(|f| (start + f as f64 * rate.1 as f64 / rate.0 as f64) as f32)
                .collect(),
        );
        let v_all = decoded.info.vertex_count as usize;
        // This clip's bindings, by (mesh, node).
        let mut by: BTreeMap<(usize, usize), Vec<PrimitiveRows>> = BTreeMap::new();
        for b in clip
            .get("primitives")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
        {
            let (Some(m), Some(p), Some(g), Some(n)) = (
                index(b, "mesh"),
                index(b, "primitive"),
                index(b, "group"),
                index(b, "node"),
            ) else {
                return Err(ext_err(format!("clip {c}: a binding lacks an index")));
            };
            let range = if decoded.groups.is_empty() && g == 0 {
                0..v_all
            } else {
                let r = decoded
                    .groups
                    .get(g)
                    .ok_or_else(|| ext_err(format!("clip {c}: the stream has no group {g}")))?
                    .vertices
                    .clone();
                r.start as usize..r.end as usize
            };
            by.entry((m, n)).or_default().push((p, range));
        }
        if by.is_empty() {
            return Err(ext_err(format!("clip {c}: no `primitives`")));
        }
        for ((m, n), mut prims) in by {
            prims.sort_by_key(|x| x.0);
            let node = doc
                .nodes()
                .nth(n)
                .ok_or_else(|| ext_err(format!("clip {c}: no node {n}")))?;
            if node.mesh().map(|x| x.index()) != Some(m) {
                return Err(ext_err(format!(
                    "clip {c}: node {n} does not hold mesh {m}"
                )));
            }
            if node.skin().is_some() {
                return Err(FallbackError::Unsupported(format!(
                    "node {n} keeps its skin, which would move the fallback's baked positions again \
                     (encode without --keep-skin)"
                )));
            }
            let mesh = node.mesh().expect("checked");
            let entry = match meshes.entry(m) {
                std::collections::btree_map::Entry::Occupied(o) => o.into_mut(),
                std::collections::btree_map::Entry::Vacant(e) => {
                    let mut primitives = vec![];
                    let mut rest = vec![];
                    for &(p, _) in &prims {
                        let prim = mesh.primitives().nth(p).ok_or_else(|| {
                            ext_err(format!("clip {c}: mesh {m} has no primitive {p}"))
                        })?;
                        if prim.morph_targets().next().is_some() {
                            return Err(FallbackError::Unsupported(format!(
                                "mesh {m} keeps morph targets that another animation uses"
                            )));
                        }
                        let pos: Vec<[f32; 3]> = prim
                            .reader(|_| Some(bin))
                            .read_positions()
                            .ok_or_else(|| {
                                ext_err(format!("mesh {m} primitive {p}: no readable POSITION"))
                            })?
                            .collect();
                        primitives.push((p, pos.len()));
                        rest.extend(pos.iter().flatten().map(|&x| f64::from(x)));
                    }
                    e.insert(BoundMesh {
                        primitives,
                        rest,
                        instances: vec![],
                    })
                }
            };
            let ps: Vec<usize> = prims.iter().map(|x| x.0).collect();
            if ps != entry.primitives.iter().map(|x| x.0).collect::<Vec<_>>() {
                return Err(FallbackError::Unsupported(format!(
                    "clip {c} binds other primitives of mesh {m} than another clip does"
                )));
            }
            let mut rows = Vec::with_capacity(frames * entry.rest.len());
            for f in 0..frames {
                for ((_, range), &(p, count)) in prims.iter().zip(&entry.primitives) {
                    if range.len() != count {
                        return Err(ext_err(format!(
                            "clip {c}: mesh {m} primitive {p} has {count} vertices, its group {}",
                            range.len()
                        )));
                    }
                    let at = (f * v_all + range.start) * 3;
                    rows.extend(
                        decoded.positions[at..at + 3 * count]
                            .iter()
                            .map(|&x| f64::from(x)),
                    );
                }
            }
            entry.instances.push(Instance {
                clip: c,
                node: n,
                frames: rows,
            });
        }
    }

    // Every mesh's PCA before anything is written (a refusal leaves the asset as it was).
    let mut fits = vec![];
    for (&m, mesh) in &meshes {
        fits.push((m, fit(m, mesh, opts.kg)?));
    }

    let json = &mut asset.json;
    let bin = &mut asset.bin;
    let before = bin.len();
    let mut report = FallbackReport {
        meshes: vec![],
        animations: vec![None; clips.len()],
        bytes: 0,
    };
    // Per clip: its channels (node, weights accessor).
    let mut channels: Vec<Vec<(usize, usize)>> = vec![vec![]; clips.len()];
    for (m, fit) in &fits {
        let mesh = &meshes[m];
        let k = fit.targets.len();
        report.meshes.push(MeshFallback {
            mesh: *m,
            targets: k,
            frames: fit.weights.len() / k.max(1),
            vertices: mesh.rest.len() / 3,
            kg_percent: fit.kg_percent,
            max_abs: fit.max_abs,
        });
        if k == 0 {
            continue;
        }
        // The targets of each bound primitive; zero targets (no bufferView)
        // for the mesh's other primitives, as every primitive of a mesh has
        // the same number of targets.
        let mut per_prim: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
        let mut first = 0;
        for &(p, count) in &mesh.primitives {
            let list = (0..k)
                .map(|t| {
                    let values = &fit.targets[t][3 * first..3 * (first + count)];
                    push_accessor(json, bin, values, "VEC3", true)
                })
                .collect();
            per_prim.insert(p, list);
            first += count;
        }
        let prims = json["meshes"][*m]["primitives"]
            .as_array()
            .map_or(0, Vec::len);
        for p in 0..prims {
            let list = match per_prim.remove(&p) {
                Some(l) => l,
                None => {
                    let count = json["meshes"][*m]["primitives"][p]["attributes"]["POSITION"]
                        .as_u64()
                        .and_then(|a| json["accessors"][a as usize]["count"].as_u64())
                        .unwrap_or(0);
                    (0..k)
                        .map(|_| {
                            push_item(
                                json,
                                "accessors",
                                json!({"componentType": 5126, "count": count, "type": "VEC3",
                                       "min": [0.0, 0.0, 0.0], "max": [0.0, 0.0, 0.0]}),
                            )
                        })
                        .collect()
                }
            };
            json["meshes"][*m]["primitives"][p]["targets"] = list
                .iter()
                .map(|&a| json!({ "POSITION": a }))
                .collect::<Vec<_>>()
                .into();
        }
        json["meshes"][*m]["weights"] = json!(vec![0.0; k]);
        let mut row = 0;
        for inst in &mesh.instances {
            let frames = inst.frames.len() / mesh.rest.len().max(1);
            let w = &fit.weights[row * k..(row + frames) * k];
            row += frames;
            let accessor = push_accessor(json, bin, w, "SCALAR", false);
            channels[inst.clip].push((inst.node, accessor));
            if let Some(node) = json["nodes"][inst.node].as_object_mut() {
                node.remove("weights");
            }
        }
    }
    for (c, list) in channels.iter().enumerate() {
        if list.is_empty() {
            continue;
        }
        let input = push_accessor(json, bin, &times[c], "SCALAR", true);
        let samplers: Vec<Value> = list
            .iter()
            .map(
                |&(_, output)| json!({"input": input, "output": output, "interpolation": "LINEAR"}),
            )
            .collect();
        let chans: Vec<Value> = list
            .iter()
            .enumerate()
            .map(|(s, &(node, _))| json!({"sampler": s, "target": {"node": node, "path": "weights"}}))
            .collect();
        let mut anim = json!({"channels": chans, "samplers": samplers});
        if let Some(name) = clips[c].get("name") {
            anim["name"] = name.clone();
        }
        let a = push_item(json, "animations", anim);
        json["extensions"][EXTENSION]["clips"][c]["fallbackAnimation"] = json!(a);
        report.animations[c] = Some(a);
    }
    json["buffers"][0]["byteLength"] = json!(bin.len());
    report.bytes = bin.len() - before;
    Ok(report)
}

/// Appends `item` to `json[key]` and returns its index.
fn push_item(json: &mut Value, key: &str, item: Value) -> usize {
    gltf_extension::push(json, key, item);
    json[key].as_array().map_or(1, Vec::len) - 1
}

/// Appends `values` (f32) to the buffer in a view of their own and returns
/// the accessor reading them as `kind` (with `min`/`max` when `bounds`).
fn push_accessor(
    json: &mut Value,
    bin: &mut Vec<u8>,
    values: &[f32],
    kind: &str,
    bounds: bool,
) -> usize {
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let view = push_item(
        json,
        "bufferViews",
        json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": 4 * values.len()}),
    );
    for x in values {
        bin.extend_from_slice(&x.to_le_bytes());
    }
    let width = if kind == "VEC3" { 3 } else { 1 };
    let mut a = json!({"bufferView": view, "componentType": 5126,
                       "count": values.len() / width, "type": kind});
    if bounds {
        let mut lo = vec![f32::INFINITY; width];
        let mut hi = vec![f32::NEG_INFINITY; width];
        for e in values.chunks_exact(width) {
            for i in 0..width {
                lo[i] = lo[i].min(e[i]);
                hi[i] = hi[i].max(e[i]);
            }
        }
        a["min"] = json!(lo);
        a["max"] = json!(hi);
    }
    push_item(json, "accessors", a)
}

/// A mesh's targets and weights.
struct Fit {
    /// `K` targets of `3 V` values.
    targets: Vec<Vec<f32>>,
    /// Rows (instances' frames in order) of `K` weights.
    weights: Vec<f32>,
    kg_percent: f64,
    max_abs: f64,
}

/// The smallest `K` principal directions of the mesh's displacements that
/// meet `kg` on every instance (module doc).
fn fit(m: usize, mesh: &BoundMesh, kg: f64) -> Result<Fit, FallbackError> {
    let cols = mesh.rest.len();
    let rows: usize = mesh
        .instances
        .iter()
        .map(|i| i.frames.len() / cols.max(1))
        .sum();
    let mut d = DMatrix::<f64>::zeros(rows, cols);
    let mut r = 0;
    for inst in &mesh.instances {
        for frame in inst.frames.chunks_exact(cols.max(1)) {
            for (j, (x, rest)) in frame.iter().zip(&mesh.rest).enumerate() {
                d[(r, j)] = x - rest;
            }
            r += 1;
        }
    }
    // Components as (target, weights column): D ~ sum_k w_k t_k^T.
    let wide = rows <= cols;
    let gram = if wide {
        &d * d.transpose()
    } else {
        d.transpose() * &d
    };
    let eig = SymmetricEigen::new(gram);
    let mut order: Vec<usize> = (0..eig.eigenvalues.len()).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let largest = order.first().map_or(0.0, |&i| eig.eigenvalues[i]);
    let rank = order
        .iter()
        .take_while(|&&i| eig.eigenvalues[i] > 1e-13 * largest && largest > 0.0)
        .count();
    let most = rank.min(MAX_TARGETS);
    let mut targets: Vec<Vec<f64>> = vec![];
    let mut weights: Vec<Vec<f64>> = vec![];
    for &i in order.iter().take(most) {
        let u = eig.eigenvectors.column(i);
        if wide {
            targets.push((d.transpose() * u).iter().copied().collect());
            weights.push(u.iter().copied().collect());
        } else {
            weights.push((&d * u).iter().copied().collect());
            targets.push(u.iter().copied().collect());
        }
    }
    // Per instance: the KG denominator and, per K, the residual energy.
    let mut spans = vec![];
    let mut r = 0;
    for inst in &mesh.instances {
        let frames = inst.frames.len() / cols.max(1);
        spans.push((r..r + frames, kg_denominator(&inst.frames, cols)));
        r += frames;
    }
    let norm2: Vec<f64> = targets
        .iter()
        .map(|t| t.iter().map(|x| x * x).sum())
        .collect();
    let row_energy: Vec<f64> = (0..rows).map(|r| d.row(r).norm_squared()).collect();
    let error_at = |k: usize| -> f64 {
        spans
            .iter()
            .map(|(span, den)| {
                let res: f64 = span
                    .clone()
                    .map(|r| {
                        let kept: f64 = (0..k).map(|c| weights[c][r].powi(2) * norm2[c]).sum();
                        (row_energy[r] - kept).max(0.0)
                    })
                    .sum();
                kg_percent(res.sqrt(), *den)
            })
            .fold(0.0, f64::max)
    };
    let k =
        (0..=most)
            .find(|&k| error_at(k) <= kg)
            .ok_or_else(|| FallbackError::TooManyTargets {
                mesh: m,
                frames: rows,
                targets: most,
                kg_percent: error_at(most),
                target_kg: kg,
            })?;
    let targets: Vec<Vec<f32>> = targets[..k]
        .iter()
        .map(|t| t.iter().map(|&x| x as f32).collect())
        .collect();
    let mut w = vec![0f32; rows * k];
    for r in 0..rows {
        for c in 0..k {
            w[r * k + c] = weights[c][r] as f32;
        }
    }
    // The error of what is written, in f32 as a client computes it.
    let mut kg_max: f64 = 0.0;
    let mut max_abs: f64 = 0.0;
    for (span, den) in &spans {
        let mut res = 0.0;
        for r in span.clone() {
            for j in 0..cols {
                let mut p = mesh.rest[j] as f32;
                for c in 0..k {
                    p += w[r * k + c] * targets[c][j];
                }
                let e = f64::from(p) - (mesh.rest[j] + d[(r, j)]);
                res += e * e;
                max_abs = max_abs.max(e.abs());
            }
        }
        kg_max = kg_max.max(kg_percent(res.sqrt(), *den));
    }
    Ok(Fit {
        targets,
        weights: w,
        kg_percent: kg_max,
        max_abs,
    })
}

fn kg_percent(residual: f64, denominator: f64) -> f64 {
    if residual == 0.0 {
        0.0
    } else if denominator > 0.0 {
        100.0 * residual / denominator
    } else {
        f64::INFINITY
    }
}

/// `||X - E(X)||_F` of frame-major positions of `cols / 3` vertices: each
/// position replaced by its frame's centroid.
fn kg_denominator(frames: &[f64], cols: usize) -> f64 {
    frames
        .chunks_exact(cols.max(3))
        .map(centroid_deviation_sq)
        .sum::<f64>()
        .sqrt()
}

/// Removes a fallback [`add_fallback`] wrote before (each clip's
/// `fallbackAnimation`, and the morph targets and default weights of the
/// meshes those animations move), so that [`plain_asset`] writes its own
/// at the KG asked for. Their accessors stay until the buffer is compacted.
fn strip_fallback(json: &mut Value) {
    let Some(clips) = json
        .pointer_mut(&format!("/extensions/{EXTENSION}/clips"))
        .and_then(Value::as_array_mut)
    else {
        return;
    };
    let mut gone: Vec<usize> = clips
        .iter_mut()
        .filter_map(|c| c.as_object_mut()?.remove("fallbackAnimation")?.as_u64())
        .map(|a| a as usize)
        .collect();
    gone.sort_unstable();
    gone.dedup();
    let mut meshes = vec![];
    if let Some(anims) = json.get_mut("animations").and_then(Value::as_array_mut) {
        let count = anims.len();
        for &a in gone.iter().rev().filter(|&&a| a < count) {
            let anim = anims.remove(a);
            for ch in anim["channels"].as_array().into_iter().flatten() {
                if ch["target"]["path"] == "weights" {
                    meshes.extend(ch["target"]["node"].as_u64());
                }
            }
        }
    }
    let meshes: Vec<u64> = meshes
        .iter()
        .filter_map(|&n| json["nodes"][n as usize]["mesh"].as_u64())
        .collect();
    for m in meshes {
        if let Some(mesh) = json["meshes"].get_mut(m as usize) {
            if let Some(o) = mesh.as_object_mut() {
                o.remove("weights");
            }
            for prim in mesh["primitives"].as_array_mut().into_iter().flatten() {
                if let Some(p) = prim.as_object_mut() {
                    p.remove("targets");
                }
            }
        }
    }
}

/// What [`plain_asset`] wrote and removed.
#[derive(Debug, Clone, PartialEq)]
pub struct PlainReport {
    /// The fallback.
    pub fallback: FallbackReport,
    /// Binary bytes of the streams (and anything else nothing used) removed.
    pub removed_bytes: usize,
    /// Whether unused accessors and views were removed (no unknown extension).
    pub compacted: bool,
}

/// Why [`plain_asset`] failed.
#[derive(Debug)]
pub enum PlainError {
    /// The file cannot be read or parsed.
    Input(InputError),
    /// The fallback cannot be written.
    Fallback(FallbackError),
}

impl fmt::Display for PlainError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlainError::Input(e) => e.fmt(f),
            PlainError::Fallback(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for PlainError {}

/// Reads a glTF or GLB with the extension and returns it as a plain glTF
/// asset: everything it had, each clip as its morph-target fallback
/// ([`add_fallback`]), without the extension, its streams and its name in
/// `extensionsUsed` / `extensionsRequired` (`dymesh export in.glb`).
pub fn plain_asset(
    path: &Path,
    opts: &FallbackOptions,
) -> Result<(EncodedAsset, PlainReport), PlainError> {
    let bytes = read_file(path).map_err(PlainError::Input)?;
    let src = Source::parse(&bytes, path.parent(), path).map_err(PlainError::Input)?;
    let mut json = gltf_extension::read_json(&bytes, path).map_err(PlainError::Input)?;
    let used = gltf_extension::string_list(&json, "extensionsUsed");
    if !used.iter().any(|e| e == EXTENSION) {
        return Err(PlainError::Fallback(ext_err(format!(
            "{}: the asset does not use the extension (export a .dym, or encode the asset first)",
            path.display()
        ))));
    }
    let (bin, _) = gltf_extension::one_buffer(&mut json, &src.data(), false, path)
        .map_err(PlainError::Input)?;
    strip_fallback(&mut json);
    let mut asset = EncodedAsset { json, bin };
    let fallback = add_fallback(&mut asset, opts).map_err(PlainError::Fallback)?;
    let json = &mut asset.json;
    if let Some(root) = json.as_object_mut() {
        if let Some(ext) = root.get_mut("extensions").and_then(Value::as_object_mut) {
            ext.remove(EXTENSION);
            if ext.is_empty() {
                root.remove("extensions");
            }
        }
        for key in ["extensionsUsed", "extensionsRequired"] {
            if let Some(list) = root.get_mut(key).and_then(Value::as_array_mut) {
                list.retain(|e| e.as_str() != Some(EXTENSION));
                if list.is_empty() {
                    root.remove(key);
                }
            }
        }
    }
    let compact = gltf_extension::compactable(json);
    let before = asset.bin.len();
    let (bin, _) = gltf_extension::one_buffer(json, &[&asset.bin], compact, path)
        .map_err(PlainError::Input)?;
    asset.bin = bin;
    let removed_bytes = before.saturating_sub(asset.bin.len());
    Ok((
        asset,
        PlainReport {
            fallback,
            removed_bytes,
            compacted: compact,
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A mesh of `v` vertices at rest at the origin whose frames are `f(frame, coordinate)`.
    fn mesh(frames: usize, v: usize, f: impl Fn(usize, usize) -> f64) -> BoundMesh {
        BoundMesh {
            primitives: vec![(0, v)],
            rest: vec![0.0; 3 * v],
            instances: vec![Instance {
                clip: 0,
                node: 0,
                frames: (0..frames * 3 * v)
                    .map(|i| f(i / (3 * v), i % (3 * v)))
                    .collect(),
            }],
        }
    }

    /// A pseudo-random number in [-1, 1) (splitmix64: the test is deterministic).
    fn noise(i: usize) -> f64 {
        let mut z = (i as u64)
            .wrapping_add(1)
            .wrapping_mul(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    #[test]
    fn a_rank_3_motion_takes_3_targets_and_is_reproduced() {
        let m = mesh(40, 50, |f, j| {
            let t = f as f64 / 7.0;
            t.sin() * noise(j)
                + (2.0 * t).cos() * noise(j + 1000)
                + (t / 3.0).cos() * noise(j + 2000)
        });
        let fit = fit(0, &m, 0.1).unwrap();
        assert_eq!(fit.targets.len(), 3);
        assert!(fit.kg_percent < 1e-4, "{}", fit.kg_percent);
        // The weights times the targets give the frames back.
        let k = 3;
        for (r, frame) in m.instances[0].frames.chunks_exact(150).enumerate() {
            for (j, x) in frame.iter().enumerate() {
                let p: f32 = (0..k)
                    .map(|c| fit.weights[r * k + c] * fit.targets[c][j])
                    .sum();
                assert!((f64::from(p) - x).abs() < 1e-4, "frame {r} coordinate {j}");
            }
        }
    }

    #[test]
    fn a_still_mesh_takes_no_target() {
        let fit = fit(0, &mesh(10, 4, |_, _| 0.0), 0.1).unwrap();
        assert!(fit.targets.is_empty());
        assert_eq!(fit.kg_percent, 0.0);
    }

    #[test]
    fn noise_over_300_frames_is_refused_with_the_reason() {
        // 300 independent frames of 100 vertices: rank 300, of which 255
        // targets leave the 45 smallest singular values out: a few percent.
        let m = mesh(300, 100, |f, j| noise(f * 1000 + j));
        let e = match fit(7, &m, 0.1) {
            Err(e) => e,
            Ok(fit) => panic!("{} targets", fit.targets.len()),
        };
        let FallbackError::TooManyTargets {
            mesh,
            frames,
            targets,
            kg_percent,
            target_kg,
        } = e.clone()
        else {
            panic!("{e}")
        };
        assert_eq!(
            (mesh, frames, targets, target_kg),
            (7, 300, MAX_TARGETS, 0.1)
        );
        assert!(kg_percent > 1.0 && kg_percent < 100.0, "{kg_percent}");
        let text = e.to_string();
        assert!(
            text.contains("mesh 7") && text.contains("255") && text.contains("--fallback-kg"),
            "{text}"
        );
        // A target above what 255 targets give is met with at most 255.
        let ok = fit(7, &m, kg_percent * 1.01).unwrap();
        assert!(ok.targets.len() <= MAX_TARGETS && ok.kg_percent <= kg_percent * 1.01);
    }
}
