//! `dymesh info`: a .dym file's header (vertices as output, welded and
//! coded; triangles; groups; frame rate and duration), chunk sizes, basis
//! sizes and decoder memory; or a glTF's meshes and animations, with what
//! `encode` would sample.

use crate::failure::{bad_file, read_dym, Failure};
use crate::gltf_report::{clip_json, clip_label, rate_fraction, rate_text, seconds};
use crate::progress::report;
use clap::Args;
use dymesh_decoder::codec::format::Chunk;
use dymesh_decoder::{Decoder, Info};
use dymesh_encoder::io::gltf_import;
use dymesh_encoder::metrics::bpfv;
use serde_json::json;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct InfoArgs {
    /// The .dym file, or a .gltf/.glb file (its meshes and animations).
    input: PathBuf,
    /// Print a JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// A chunk tag as its four characters. The decoder's error messages name
/// tags the same way (its `error.rs`); until it exports that helper, this is
/// the tool's one copy.
fn tag_name(tag: u32) -> String {
    String::from_utf8_lossy(&tag.to_le_bytes()).into_owned()
}

/// A glTF by its extension, or a GLB by its signature.
fn is_gltf(path: &Path, bytes: &[u8]) -> bool {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    matches!(ext.as_deref(), Some("gltf" | "glb")) || bytes.starts_with(b"glTF")
}

fn plural(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// `dymesh info FILE.glb`: meshes, animations and what encode samples.
fn gltf_info(a: &InfoArgs) -> Result<(), Failure> {
    let s = gltf_import::summary(&a.input)?;
    let sampled: Vec<_> = s
        .clips
        .iter()
        .map(|c| {
            let (rate, rule) = c.sampling(None).expect("the default rate is valid");
            (rate, rule, c.frames_at(rate))
        })
        .collect();
    if a.json {
        let meshes: Vec<_> = s
            .meshes
            .iter()
            .map(|m| {
                json!({"index": m.index, "name": m.name, "nodes": m.nodes, "primitives": m.primitives,
                       "vertices": m.vertices, "triangles": m.triangles,
                       "morph_targets": m.morph_targets, "skinned": m.skinned,
                       "skipped_modes": m.skipped_modes})
            })
            .collect();
        let animations: Vec<_> = s
            .clips
            .iter()
            .zip(&sampled)
            .map(|(c, (rate, rule, frames))| {
                let mut v = clip_json(c);
                let o = v.as_object_mut().expect("an object");
                o.insert("frames".into(), json!(*frames as u64));
                o.insert("rate".into(), json!(rate_fraction(*rate)));
                o.insert("fps".into(), json!(rate.fps()));
                o.insert("rate_rule".into(), json!(rule.name()));
                v
            })
            .collect();
        println!(
            "{}",
            json!({"command": "info_gltf", "input": a.input, "meshes": meshes,
                   "animations": animations, "vertices": s.vertices, "triangles": s.triangles,
                   "copyright": s.copyright, "generator": s.generator})
        );
        return Ok(());
    }
    report!(
        "{}: glTF, {}, {}; encode reads {} vertices, {} triangles",
        a.input.display(),
        plural(s.meshes.len(), "mesh", "meshes"),
        plural(s.clips.len(), "animation", "animations"),
        s.vertices,
        s.triangles
    );
    if let Some(c) = &s.copyright {
        report!("  copyright: {c}");
    }
    for m in &s.meshes {
        let name = if m.name.is_empty() {
            String::new()
        } else {
            format!(" \"{}\"", m.name)
        };
        let nodes = if m.nodes.is_empty() {
            "not in the scene (not read)".to_string()
        } else {
            let word = if m.nodes.len() == 1 { "node" } else { "nodes" };
            format!("{word} {}", m.nodes.join(", "))
        };
        let skipped = if m.skipped_modes.is_empty() {
            String::new()
        } else {
            format!(", skipped: {}", m.skipped_modes.join(", "))
        };
        report!(
            "  mesh {}{name}: {}, {} vertices, {} triangles, {}, {}{skipped}; {nodes}",
            m.index,
            plural(m.primitives, "primitive", "primitives"),
            m.vertices,
            m.triangles,
            plural(m.morph_targets, "morph target", "morph targets"),
            if m.skinned { "skinned" } else { "not skinned" },
        );
    }
    if s.clips.is_empty() {
        report!("  no animation: encode refuses this file (nothing moves)");
    }
    for (c, (rate, rule, frames)) in s.clips.iter().zip(&sampled) {
        report!(
            "  animation {}: {} ({} to {}), {}, {} keys, {}; encode samples {frames} frames at {} ({})",
            clip_label(c),
            seconds(c.duration()),
            seconds(c.start),
            seconds(c.end),
            plural(c.channels, "channel", "channels"),
            c.keys,
            c.interpolations.join("+"),
            rate_text(*rate),
            rule.describe()
        );
    }
    Ok(())
}

pub fn run(a: InfoArgs) -> Result<(), Failure> {
    let bytes = read_dym(&a.input)?;
    if is_gltf(&a.input, &bytes) {
        return gltf_info(&a);
    }
    let info = Info::parse(&bytes).map_err(|e| bad_file(&a.input, e))?;
    let mut work = vec![0i32; info.work_words()];
    let dec = Decoder::new(&bytes, &mut work).map_err(|e| bad_file(&a.input, e))?;
    let clusters = (0..info.cluster_count).filter_map(|c| dec.cluster(c));
    let basis: Vec<u32> = clusters.clone().map(|c| c.basis_size()).collect();
    let cluster_sizes: Vec<u32> = clusters.map(|c| c.vertex_count()).collect();
    // Each chunk's bytes in the whole file: a segmented file's CLUS, BASI,
    // MEAN and COEF summed over the segments that store them (a segment
    // sharing the file's model stores its BASI and MEAN only).
    let mut lengths: Vec<u64> = info.chunks.iter().map(|c| u64::from(c.length)).collect();
    if info.is_segmented() {
        for s in 0..info.segment_count {
            let seg = info.segment(&bytes, s).map_err(|e| bad_file(&a.input, e))?;
            for (e, c) in seg.chunks.iter().zip(Chunk::SEGMENT) {
                if !(seg.shared && matches!(c, Chunk::Clus | Chunk::Coef)) {
                    lengths[c.index()] += u64::from(e.length);
                }
            }
        }
    }
    let chunks: Vec<(String, u64)> = info
        .chunks
        .iter()
        .zip(lengths)
        .map(|(c, l)| (tag_name(c.tag), l))
        .collect();
    let names = [
        "connectivity",
        "vertex_map",
        "triangles",
        "groups",
        "cluster_table",
        "basis",
        "means",
        "coefficients",
        "segment_table",
    ];
    let memory = info.work_bytes();
    let groups: Vec<(String, std::ops::Range<u32>, std::ops::Range<u32>)> = (0..info.group_count())
        .filter_map(|g| dec.group(g))
        .map(|g| (g.name().to_string(), g.vertices(), g.triangles()))
        .collect();
    let fps = info.frame_rate().map(|(n, d)| f64::from(n) / f64::from(d));
    if a.json {
        let chunk_map: serde_json::Map<String, serde_json::Value> = names
            .iter()
            .zip(&chunks)
            .map(|(n, (_, l))| (n.to_string(), json!(l)))
            .collect();
        println!(
            "{}",
            json!({
                "command": "info",
                "input": a.input,
                "format_version": info.version,
                "bytes": bytes.len(),
                "vertices": info.vertex_count,
                "geometry_vertices": info.geometry_vertex_count(),
                "coded_vertices": info.connectivity.vertex_count,
                "aliases": info.alias_count,
                "triangles": info.triangle_count,
                "side_triangles": info.side_triangle_count,
                "groups": groups.iter().map(|(n, v, t)| json!({
                    "name": n, "vertices": [v.start, v.end], "triangles": [t.start, t.end],
                })).collect::<Vec<_>>(),
                "frames": info.frame_count,
                "frame_rate": info.frame_rate().map(|(n, d)| [n, d]),
                "fps": fps,
                "start_seconds": info.start_time(),
                "duration_seconds": info.duration(),
                "clusters": info.cluster_count,
                "segments": info.segment_count,
                "shared_model": info.is_shared(),
                "keeps_order": info.keeps_order(),
                "basis_sizes": basis,
                "cluster_sizes": cluster_sizes,
                "coefficients": info.coefficient_count,
                "grid_origin": info.grid_origin,
                "grid_step": info.grid_step,
                "bpfv": bpfv(bytes.len(), info.vertex_count as usize, info.frame_count as usize),
                "chunk_bytes": chunk_map,
                "decoder_memory_bytes": memory,
            })
        );
    } else {
        report!(
            "{}: dymesh format {}, {} bytes ({:.4} bpfv)",
            a.input.display(),
            info.version,
            bytes.len(),
            bpfv(
                bytes.len(),
                info.vertex_count as usize,
                info.frame_count as usize
            )
        );
        report!(
            "  {} vertices, {} triangles, {} frames, {} cluster(s), basis sizes {:?}, vertices per cluster {:?}",
            info.vertex_count, info.triangle_count, info.frame_count, info.cluster_count, basis, cluster_sizes
        );
        if info.is_shared() {
            report!(
                "  temporal segments: {} of at most {} frames sharing one model (clusters and coefficients stored once, each segment its bases and means)",
                info.segment_count, info.segment_frames
            );
        } else if info.is_segmented() {
            report!(
                "  temporal segments: {} of at most {} frames (the cluster count is the largest segment's; basis sizes and vertices per cluster are the first segment's)",
                info.segment_count, info.segment_frames
            );
        }
        if info.extra_member_count() > 0 || info.alias_count > 0 || info.side_triangle_count > 0 {
            report!(
                "  mesh: {} vertices welded to {} where their trajectories are identical, cut into {} coded vertices ({} aliases); {} coded triangles, {} side triangles",
                info.vertex_count,
                info.geometry_vertex_count(),
                info.connectivity.vertex_count,
                info.alias_count,
                info.connectivity.triangle_count,
                info.side_triangle_count
            );
        }
        match (info.frame_rate(), fps) {
            (Some((n, d)), Some(fps)) => report!(
                "  time: {n}/{d} frames per second ({fps:.3} fps), frame 0 at {} s, {:.4} s long",
                info.start_time().unwrap_or(0.0),
                info.duration().unwrap_or(0.0)
            ),
            _ => report!("  time: no frame rate in the file"),
        }
        if info.named_groups > 0 {
            report!("  {} group(s):", groups.len());
            for (n, v, t) in &groups {
                report!(
                    "    {n:?}: vertices {}..{}, triangles {}..{}",
                    v.start,
                    v.end,
                    t.start,
                    t.end
                );
            }
        }
        report!(
            "  vertex order: {}",
            if info.keeps_order() {
                "input order (permutation stored)"
            } else {
                "traversal order (--reorder)"
            }
        );
        report!(
            "  grid: origin {:?}, step {:e}",
            info.grid_origin,
            info.grid_step
        );
        for (n, (t, l)) in names.iter().zip(&chunks) {
            report!("  {t} {n:<13} {l:>10} bytes");
        }
        report!("  decoder memory: {memory} bytes");
    }
    Ok(())
}
