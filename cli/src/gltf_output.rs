//! `dymesh encode IN.glb -o OUT.glb`: the flags wired to
//! `gltf_extension::encode_asset`, and its report in text and JSON.

use crate::args::{InputArgs, RateArgs};
use crate::failure::{about_inputs, Failure};
use crate::gltf_report::{rate_fraction, rate_text, seconds};
use dymesh_encoder::io::gltf_extension::{
    encode_asset, AssetError, AssetOptions, AssetReport, ClipReport, EXTENSION,
};
use dymesh_encoder::io::gltf_fallback::{
    add_fallback, FallbackError, FallbackOptions, FallbackReport,
};
use dymesh_encoder::metrics::bpfv;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The morph-target fallback's flags.
#[derive(clap::Args, Clone, Default)]
pub(crate) struct FallbackArgs {
    /// glTF output: also write each clip as morph targets and a weights animation (`morph`) that clients
    /// without the extension play, at most 255 targets per mesh (docs/gltf-extension.md, Fallback).
    #[arg(long, value_parser = ["morph"])]
    fallback: Option<String>,
    /// Largest KG error (percent) of the morph-target fallback against the decoded stream, per mesh and
    /// clip (default 0.1).
    #[arg(long)]
    fallback_kg: Option<f64>,
}

impl FallbackArgs {
    /// The fallback's options if one is asked for.
    pub(crate) fn options(&self) -> Option<FallbackOptions> {
        self.fallback.as_ref()?;
        Some(fallback_options(self.fallback_kg))
    }

    /// Whether a fallback flag is given (they apply to a glTF output only).
    pub(crate) fn given(&self) -> bool {
        self.fallback.is_some() || self.fallback_kg.is_some()
    }

    /// `--fallback-kg` without `--fallback`.
    pub(crate) fn kg_alone(&self) -> bool {
        self.fallback.is_none() && self.fallback_kg.is_some()
    }
}

/// The options of `--fallback-kg` (0.1 % without it).
pub(crate) fn fallback_options(kg: Option<f64>) -> FallbackOptions {
    match kg {
        Some(kg) => FallbackOptions { kg },
        None => FallbackOptions::default(),
    }
}

/// A fallback error in the words of the command line: a target that
/// cannot be met is exit status 1, the rest bad input.
pub(crate) fn fallback_failure(e: FallbackError) -> Failure {
    match e {
        FallbackError::TooManyTargets { .. } => Failure::Other(e.to_string()),
        _ => Failure::BadInput(e.to_string()),
    }
}

/// The fallback's part of a JSON report.
pub(crate) fn fallback_json(opts: &FallbackOptions, r: &FallbackReport) -> Value {
    json!({
        "kg_target": opts.kg,
        "bytes": r.bytes,
        "animations": r.animations,
        "meshes": r.meshes.iter().map(|m| json!({"mesh": m.mesh, "targets": m.targets,
            "frames": m.frames, "vertices": m.vertices, "kg_percent": m.kg_percent,
            "max_abs": m.max_abs})).collect::<Vec<_>>(),
    })
}

/// The fallback's report line.
pub(crate) fn fallback_line(opts: &FallbackOptions, r: &FallbackReport) -> String {
    let meshes: Vec<String> = r
        .meshes
        .iter()
        .map(|m| {
            format!(
                "mesh {}: {} targets over {} frames, KG {:.4} % (max {:.3e}) against the stream",
                m.mesh, m.targets, m.frames, m.kg_percent, m.max_abs
            )
        })
        .collect();
    format!(
        "  morph-target fallback (--fallback-kg {}): {}; {} bytes",
        opts.kg,
        meshes.join("; "),
        r.bytes
    )
}

/// Encodes `inputs` (one glTF) into the glTF `output`, with the
/// morph-target fallback when `fallback` says so; returns the JSON report
/// and the text.
pub(crate) fn encode(
    inputs: &[PathBuf],
    output: &Path,
    input: &InputArgs,
    rate: &RateArgs,
    keep_skin: bool,
    fallback: Option<FallbackOptions>,
) -> Result<(Value, String), Failure> {
    let start = Instant::now();
    let [source] = inputs else {
        return Err(Failure::BadInput(format!(
            "a .glb/.gltf output is made from one .glb or .gltf input, not {} inputs",
            inputs.len()
        )));
    };
    let ext = source
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    if !matches!(ext.as_deref(), Some("glb" | "gltf")) || source.is_dir() {
        return Err(Failure::BadInput(format!(
            "{}: a .glb/.gltf output is made from a .glb or .gltf input",
            source.display()
        )));
    }
    if rate.reorder {
        return Err(Failure::BadInput(
            "--reorder cannot be used for a glTF output: the extension binds vertices by their order"
                .into(),
        ));
    }
    let opts = AssetOptions {
        encode: rate.options(),
        animations: input.animations(),
        fps: input.fps(),
        keep_skin,
    };
    let (mut asset, report) = encode_asset(source, &opts).map_err(|e| failure(inputs, e))?;
    let fell = match &fallback {
        Some(f) => Some((f, add_fallback(&mut asset, f).map_err(fallback_failure)?)),
        None => None,
    };
    let written = asset.write(output).map_err(|e| failure(inputs, e))?;
    let elapsed = start.elapsed().as_secs_f64();
    let mut value = report_json(source, output, &report, written, keep_skin, elapsed);
    value["fallback"] = fell
        .as_ref()
        .map_or(Value::Null, |(o, r)| fallback_json(o, r));
    let mut lines = report_lines(source, output, &report, written, elapsed);
    if let Some((o, r)) = fell {
        lines.push(fallback_line(o, &r));
    }
    Ok((value, lines.join("\n")))
}

fn failure(inputs: &[PathBuf], e: AssetError) -> Failure {
    match e {
        AssetError::Input(e) => Failure::from(e),
        AssetError::Encode {
            animation,
            name,
            error,
        } => match about_inputs(inputs, error) {
            Failure::BadInput(m) => {
                Failure::BadInput(format!("animation {animation} \"{name}\": {m}"))
            }
            Failure::Other(m) => Failure::Other(format!("animation {animation} \"{name}\": {m}")),
        },
        AssetError::Unsupported { .. } => Failure::BadInput(e.to_string()),
        AssetError::Write { .. } => Failure::Other(e.to_string()),
    }
}

fn clip_json(c: &ClipReport) -> Value {
    let bytes = c.encoded.bytes.len();
    json!({
        "index": c.index,
        "name": c.name,
        "frames": c.frames,
        "rate": rate_fraction(c.rate),
        "fps": c.rate.fps(),
        "rate_rule": c.rate_rule.name(),
        "start": c.start,
        "duration": c.duration,
        "vertices": c.vertices,
        "bytes": bytes,
        "bpfv": bpfv(bytes, c.vertices, c.frames),
        "kg_percent": c.encoded.kg,
        "edge_error": c.encoded.edge_error,
        "clusters": c.encoded.clusters(),
        "buffer_view": c.buffer_view,
        "primitives": c.bindings.iter().map(|b| json!({"mesh": b.mesh, "primitive": b.primitive,
            "group": b.group, "node": b.node})).collect::<Vec<_>>(),
    })
}

fn report_json(
    input: &Path,
    output: &Path,
    r: &AssetReport,
    written: usize,
    keep_skin: bool,
    elapsed: f64,
) -> Value {
    let d = &r.dropped;
    json!({
        "command": "encode_gltf",
        "input": input,
        "output": output,
        "input_bytes": r.input_bytes,
        "output_bytes": written,
        "clips": r.clips.iter().map(clip_json).collect::<Vec<_>>(),
        "dropped": {
            "channels": d.channels.iter().map(|c| json!({"animation": c.animation, "node": c.node,
                "path": c.path, "reason": c.reason})).collect::<Vec<_>>(),
            "animations": d.animations.iter().map(|(i, n)| json!({"index": i, "name": n}))
                .collect::<Vec<_>>(),
            "skinned_nodes": d.skinned_nodes,
            "skins": d.skins,
            "attributes": d.attributes.iter().map(|a| json!({"mesh": a.mesh,
                "primitive": a.primitive, "attribute": a.attribute})).collect::<Vec<_>>(),
            "morph_targets": d.morph_targets.iter().map(|&(mesh, targets)| json!({"mesh": mesh,
                "targets": targets})).collect::<Vec<_>>(),
            "accessors": d.accessors,
            "buffer_views": d.buffer_views,
            "bytes": d.bytes,
        },
        "keep_skin": keep_skin,
        "compacted": r.compacted,
        "seconds": elapsed,
        "threads": rayon::current_num_threads(),
    })
}

fn plural(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

fn report_lines(
    input: &Path,
    output: &Path,
    r: &AssetReport,
    written: usize,
    elapsed: f64,
) -> Vec<String> {
    let mut lines = vec![format!(
        "{} -> {}: {} in {EXTENSION}, {} -> {} bytes, {elapsed:.2} s",
        input.display(),
        output.display(),
        plural(r.clips.len(), "clip", "clips"),
        r.input_bytes,
        written
    )];
    for c in &r.clips {
        let bytes = c.encoded.bytes.len();
        let prims: Vec<String> = c
            .bindings
            .iter()
            .map(|b| {
                format!(
                    "mesh {} primitive {} (node {})",
                    b.mesh, b.primitive, b.node
                )
            })
            .collect();
        lines.push(format!(
            "  clip {} \"{}\": {} frames at {} ({}), {} from {}, {} vertices -> {bytes} bytes ({:.4} bpfv), KG error {:.4} %, {}, bufferView {}, bound to {}",
            c.index,
            c.name,
            c.frames,
            rate_text(c.rate),
            c.rate_rule.describe(),
            seconds(c.duration),
            seconds(c.start),
            c.vertices,
            bpfv(bytes, c.vertices, c.frames),
            c.encoded.kg,
            plural(c.encoded.clusters(), "cluster", "clusters"),
            c.buffer_view,
            prims.join(", ")
        ));
    }
    let d = &r.dropped;
    if !d.channels.is_empty() {
        let mut by: Vec<(usize, &str, usize)> = vec![];
        for c in &d.channels {
            match by
                .iter_mut()
                .find(|(a, why, _)| *a == c.animation && *why == c.reason)
            {
                Some(x) => x.2 += 1,
                None => by.push((c.animation, c.reason, 1)),
            }
        }
        let parts: Vec<String> = by
            .iter()
            .map(|(a, why, n)| {
                format!(
                    "animation {a}: {} ({why})",
                    plural(*n, "channel", "channels")
                )
            })
            .collect();
        lines.push(format!("  dropped channels: {}", parts.join("; ")));
    }
    if !d.animations.is_empty() {
        let names: Vec<String> = d
            .animations
            .iter()
            .map(|(i, n)| format!("{i} \"{n}\""))
            .collect();
        lines.push(format!(
            "  dropped animations (no channel left): {}",
            names.join(", ")
        ));
    }
    if !d.skinned_nodes.is_empty() || !d.skins.is_empty() || !d.attributes.is_empty() {
        let attrs: Vec<String> = d
            .attributes
            .iter()
            .map(|a| {
                format!(
                    "{} of mesh {} primitive {}",
                    a.attribute, a.mesh, a.primitive
                )
            })
            .collect();
        lines.push(format!(
            "  dropped skins: `skin` of nodes {:?}, skins {:?}, attributes {} (--keep-skin keeps them)",
            d.skinned_nodes,
            d.skins,
            if attrs.is_empty() {
                "none".to_string()
            } else {
                attrs.join(", ")
            }
        ));
    }
    if !d.morph_targets.is_empty() {
        let m: Vec<String> = d
            .morph_targets
            .iter()
            .map(|&(mesh, targets)| format!("{targets} of mesh {mesh}"))
            .collect();
        lines.push(format!(
            "  dropped morph targets (the streams replace them): {}",
            m.join(", ")
        ));
    }
    if d.accessors > 0 || d.buffer_views > 0 {
        lines.push(format!(
            "  removed unused data: {}, {}, {} bytes of binary data nothing reads any more",
            plural(d.accessors, "accessor", "accessors"),
            plural(d.buffer_views, "buffer view", "buffer views"),
            d.bytes
        ));
    }
    if !r.compacted {
        lines.push(
            "  unused accessors and buffer views kept: the input uses extensions that may refer to them"
                .into(),
        );
    }
    lines
}
