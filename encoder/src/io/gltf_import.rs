//! glTF 2.0 input (`.gltf` / `.glb`): a mesh animated by morph-target
//! weights, by a skin, by node transforms, or any mix, sampled into an
//! [`Animation`].
//!
//! Every triangle primitive of every mesh node of the default scene becomes
//! part of one animation (vertices in the order of the nodes, depth first,
//! then of the primitives). One animation of the file (the first by
//! default) is sampled at a constant frame rate, by default the file's own:
//! the inverse of the smallest spacing of its keyframes (at most
//! [`MAX_FPS`]). Sampling follows the glTF rules: STEP, LINEAR (spherical
//! for rotations) and CUBICSPLINE samplers; a skinned mesh's vertices are
//! `sum_j weight_j * global(joint_j) * inverse_bind_j * position`, with the
//! morph targets applied first; an unskinned mesh moves with its node.

use super::error::InputError;
use super::file::read_file;
use crate::Animation;
use gltf::animation::{Interpolation, Property};
use std::path::Path;

/// The highest frame rate inferred from keyframe times.
pub const MAX_FPS: f64 = 240.0;

/// Most frames an import produces: the format's.
pub use dymesh_decoder::limits::MAX_FRAMES;

/// Import settings.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ImportOptions {
    /// Sampling rate; `None` for the file's own (see the module doc).
    pub fps: Option<f64>,
    /// Index of the glTF animation to sample (default 0).
    pub animation: Option<usize>,
}

fn bad(path: &Path, message: impl Into<String>) -> InputError {
    InputError::BadHeader {
        path: path.to_path_buf(),
        message: message.into(),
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
    let bytes = read_file(path)?;
    let base = path.parent();
    let gltf =
        gltf::Gltf::from_slice(&bytes).map_err(|e| bad(path, format!("not a valid glTF: {e}")))?;
    let buffers = gltf::import_buffers(&gltf.document, base, gltf.blob.clone())
        .map_err(|e| bad(path, format!("glTF buffers: {e}")))?;
    let data: Vec<&[u8]> = buffers.iter().map(|b| &b.0[..]).collect();
    sample(&gltf.document, &data, opts, path)
}

/// Reads a glTF or GLB held in memory (buffers must be embedded: GLB blob or
/// `data:` URIs).
pub fn read_slice(bytes: &[u8], opts: &ImportOptions) -> Result<Animation, InputError> {
    let path = Path::new("<memory>");
    let gltf =
        gltf::Gltf::from_slice(bytes).map_err(|e| bad(path, format!("not a valid glTF: {e}")))?;
    let buffers = gltf::import_buffers(&gltf.document, None, gltf.blob.clone())
        .map_err(|e| bad(path, format!("glTF buffers: {e}")))?;
    let data: Vec<&[u8]> = buffers.iter().map(|b| &b.0[..]).collect();
    sample(&gltf.document, &data, opts, path)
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
    first_vertex: usize,
    positions: Vec<[f64; 3]>,
    targets: Vec<Vec<[f64; 3]>>,
    /// Per vertex, its (joint slot, weight) pairs with nonzero weight.
    skin: Option<Vec<Vec<(usize, f64)>>>,
    /// Inverse bind matrices by joint slot.
    inverse_bind: Vec<Mat4>,
}

fn sample(
    doc: &gltf::Document,
    data: &[&[u8]],
    opts: &ImportOptions,
    path: &Path,
) -> Result<Animation, InputError> {
    let get = |b: gltf::Buffer<'_>| data.get(b.index()).copied();
    let scene = doc
        .default_scene()
        .or_else(|| doc.scenes().next())
        .ok_or_else(|| bad(path, "the glTF has no scene"))?;
    let node_count = doc.nodes().count();
    let mut parent = vec![None; node_count];
    for n in doc.nodes() {
        for c in n.children() {
            parent[c.index()] = Some(n.index());
        }
    }
    // Mesh nodes of the scene, depth first.
    let mut order = vec![];
    let mut stack: Vec<gltf::Node<'_>> = scene.nodes().collect();
    stack.reverse();
    while let Some(n) = stack.pop() {
        order.push(n.index());
        let mut children: Vec<_> = n.children().collect();
        children.reverse();
        stack.extend(children);
    }
    let nodes: Vec<gltf::Node<'_>> = doc.nodes().collect();
    let mut prims = vec![];
    let mut triangles = vec![];
    let mut vertex_count = 0usize;
    for &ni in &order {
        let node = &nodes[ni];
        let Some(mesh) = node.mesh() else { continue };
        for p in mesh.primitives() {
            if p.mode() != gltf::mesh::Mode::Triangles {
                continue;
            }
            let r = p.reader(get);
            let Some(pos) = r.read_positions() else {
                continue;
            };
            let positions: Vec<[f64; 3]> = pos.map(|q| q.map(f64::from)).collect();
            let n = positions.len();
            let idx: Vec<u32> = match r.read_indices() {
                Some(i) => i.into_u32().collect(),
                None => (0..n as u32).collect(),
            };
            if idx.iter().any(|&i| i as usize >= n) {
                return Err(bad(path, "a triangle index is out of range"));
            }
            for t in idx.chunks_exact(3) {
                triangles.push([
                    t[0] + vertex_count as u32,
                    t[1] + vertex_count as u32,
                    t[2] + vertex_count as u32,
                ]);
            }
            let targets: Vec<Vec<[f64; 3]>> = r
                .read_morph_targets()
                .map(|(p, _, _)| match p {
                    Some(p) => p.map(|q| q.map(f64::from)).collect(),
                    None => vec![[0.0; 3]; n],
                })
                .collect();
            if targets.iter().any(|t| t.len() != n) {
                return Err(bad(path, "a morph target's length differs from POSITION's"));
            }
            let (skin, inverse_bind) = match node.skin() {
                Some(skin) => {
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
                        for ((inf, j), w) in
                            influence.iter_mut().zip(j.into_u16()).zip(w.into_f32())
                        {
                            for k in 0..4 {
                                if w[k] != 0.0 {
                                    let slot = j[k] as usize;
                                    if slot >= joints.len() {
                                        return Err(bad(path, "a joint index is out of range"));
                                    }
                                    inf.push((slot, f64::from(w[k])));
                                }
                            }
                        }
                        set += 1;
                    }
                    if set == 0 {
                        (None, vec![])
                    } else {
                        let ib: Vec<Mat4> = ibm[..joints.len()].to_vec();
                        (Some((influence, joints)), ib)
                    }
                }
                None => (None, vec![]),
            };
            let (skin, joints) = match skin {
                Some((s, j)) => (Some(s), j),
                None => (None, vec![]),
            };
            prims.push((
                Prim {
                    node: ni,
                    first_vertex: vertex_count,
                    positions,
                    targets,
                    skin,
                    inverse_bind,
                },
                joints,
            ));
            vertex_count += n;
        }
    }
    if vertex_count == 0 || triangles.is_empty() {
        return Err(InputError::NoTriangles {
            path: path.to_path_buf(),
        });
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

    // The animation's channels.
    let mut channels: Vec<(usize, Property, Sampler)> = vec![];
    let anim_count = doc.animations().count();
    let which = opts.animation.unwrap_or(0);
    if let Some(anim) = doc.animations().nth(which) {
        for ch in anim.channels() {
            let r = ch.reader(get);
            let (Some(inputs), Some(outputs)) = (r.read_inputs(), r.read_outputs()) else {
                continue;
            };
            let times: Vec<f64> = inputs.map(f64::from).collect();
            use gltf::animation::util::ReadOutputs;
            let (values, width, rotation): (Vec<f64>, usize, bool) = match outputs {
                ReadOutputs::Translations(v) | ReadOutputs::Scales(v) => {
                    (v.flatten().map(f64::from).collect(), 3, false)
                }
                ReadOutputs::Rotations(v) => {
                    (v.into_f32().flatten().map(f64::from).collect(), 4, true)
                }
                ReadOutputs::MorphTargetWeights(v) => {
                    let v: Vec<f64> = v.into_f32().map(f64::from).collect();
                    let keys = times.len().max(1);
                    let per = if ch.sampler().interpolation() == Interpolation::CubicSpline {
                        3 * keys
                    } else {
                        keys
                    };
                    let w = v.len() / per;
                    (v, w, false)
                }
            };
            let per_key = if ch.sampler().interpolation() == Interpolation::CubicSpline {
                3 * width
            } else {
                width
            };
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
    } else if opts.animation.is_some() {
        return Err(InputError::Usage {
            message: format!(
                "{}: no animation {which} (the file has {anim_count})",
                path.display()
            ),
        });
    }

    // Frame times.
    let (start, end, min_dt) = channels.iter().fold(
        (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY),
        |(a, b, d), (_, _, s)| {
            let dt = s
                .times
                .windows(2)
                .map(|w| w[1] - w[0])
                .filter(|&x| x > 1e-6)
                .fold(f64::INFINITY, f64::min);
            (
                a.min(s.times[0]),
                b.max(s.times[s.times.len() - 1]),
                d.min(dt),
            )
        },
    );
    let fps = match opts.fps {
        Some(f) if f.is_finite() && f > 0.0 => f,
        Some(f) => return Err(bad(path, format!("frame rate {f} is not positive"))),
        None if min_dt.is_finite() => (1.0 / min_dt).min(MAX_FPS),
        None => 30.0,
    };
    let frame_count = if start.is_finite() && end > start {
        let n = ((end - start) * fps + 1e-6).floor() + 1.0;
        if n > MAX_FRAMES as f64 {
            return Err(bad(
                path,
                format!("{n} frames at {fps} fps exceed the limit of {MAX_FRAMES}"),
            ));
        }
        n as usize
    } else {
        1
    };
    let t0 = if start.is_finite() { start } else { 0.0 };

    let mut positions = vec![0f32; frame_count * vertex_count * 3];
    for f in 0..frame_count {
        let t = t0 + f as f64 / fps;
        let mut state = rest.clone();
        let mut animated = vec![false; node_count];
        for (node, prop, s) in &channels {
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
        let local: Vec<Mat4> = (0..node_count)
            .map(|i| match matrices[i] {
                Some(m) if !animated[i] => m,
                _ => trs(state[i].t, state[i].r, state[i].s),
            })
            .collect();
        let mut global: Vec<Option<Mat4>> = vec![None; node_count];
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
        for i in 0..node_count {
            resolve(i, &parent, &local, &mut global, 0);
        }
        let global: Vec<Mat4> = global.into_iter().map(|m| m.unwrap_or(IDENTITY)).collect();
        let out = &mut positions[f * vertex_count * 3..(f + 1) * vertex_count * 3];
        for (p, joints) in &prims {
            let weights = state[p.node].weights.clone().unwrap_or_default();
            let joint_mats: Vec<Mat4> = joints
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
                            path: path.to_path_buf(),
                            frame: f,
                            vertex: p.first_vertex + i,
                            value: world[a] as f32,
                        });
                    }
                    o[a] = world[a] as f32;
                }
            }
        }
    }
    Ok(Animation {
        vertex_count,
        frame_count,
        positions,
        triangles,
        ..Default::default()
    })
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
}
