//! `dymesh export`: a .dym file as a glTF 2.0 asset that plays it with
//! morph targets, or a glTF with the `DYMESH_mesh_animation` extension as
//! the same asset with the extension replaced by its morph-target fallback.

use crate::failure::{bad_file, read_dym, write_failed, Failure};
use crate::gltf_output;
use crate::progress::report;
use clap::Args;
use dymesh_encoder::io;
use dymesh_encoder::io::gltf_export::{
    self as export, Container, ExportError, ExportOptions, Form, Interpolation,
};
use dymesh_encoder::io::gltf_extension::EXTENSION;
use dymesh_encoder::io::gltf_fallback::{plain_asset, PlainError};
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args)]
pub struct ExportArgs {
    /// The .dym file, or a .glb/.gltf with the DYMESH_mesh_animation extension (`dymesh encode IN.glb -o
    /// OUT.glb`): written back whole with each clip as morph targets (at most 255 per mesh) instead.
    input: PathBuf,
    /// Output: .glb (binary) or .gltf (JSON with the buffer embedded).
    #[arg(short, long)]
    output: PathBuf,
    /// One morph target per frame instead of the PCA form (3 (N_c + 1) sparse targets per cluster).
    #[arg(long)]
    frames: bool,
    /// Frames per second of the clip (default: the file's own rate; 30 for a file without one).
    #[arg(long)]
    fps: Option<f32>,
    /// Hold each frame (STEP) instead of blending linearly between frames.
    #[arg(long)]
    step: bool,
    /// glTF input: largest KG error (percent) of the morph targets against the decoded streams, per mesh
    /// and clip (default 0.1).
    #[arg(long)]
    fallback_kg: Option<f64>,
    /// Print a JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// Whether `path` names a glTF (`.glb`, `.gltf`, any case).
fn is_gltf(path: &std::path::Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("glb") || e.eq_ignore_ascii_case("gltf"))
}

/// `dymesh export IN.glb -o OUT.glb`: the asset with its extension replaced
/// by the morph-target fallback.
fn export_asset(a: &ExportArgs, start: Instant) -> Result<(), Failure> {
    if a.frames || a.fps.is_some() || a.step {
        return Err(Failure::BadInput(
            "--frames, --fps and --step apply to a .dym input (a glTF input keeps its clips' times)"
                .into(),
        ));
    }
    let opts = gltf_output::fallback_options(a.fallback_kg);
    let (asset, report) = plain_asset(&a.input, &opts).map_err(|e| match e {
        PlainError::Input(e) => Failure::from(e),
        PlainError::Fallback(e) => gltf_output::fallback_failure(e),
    })?;
    let written = asset
        .write(&a.output)
        .map_err(|e| Failure::Other(e.to_string()))?;
    let seconds = start.elapsed().as_secs_f64();
    if a.json {
        println!(
            "{}",
            json!({"command": "export_gltf", "input": a.input, "output": a.output,
                   "container": if Container::for_path(&a.output) == Container::Glb { "glb" } else { "gltf" },
                   "bytes": written, "fallback": gltf_output::fallback_json(&opts, &report.fallback),
                   "removed_bytes": report.removed_bytes, "compacted": report.compacted,
                   "seconds": seconds})
        );
    } else {
        report!(
            "{} -> {}: the asset with its {} clip(s) as morph targets instead of {EXTENSION}, {} bytes ({seconds:.2} s)\n{}",
            a.input.display(),
            a.output.display(),
            report.fallback.animations.len(),
            written,
            gltf_output::fallback_line(&opts, &report.fallback)
        );
    }
    Ok(())
}

pub fn run(a: ExportArgs) -> Result<(), Failure> {
    let start = Instant::now();
    let ext = a.output.extension().and_then(|e| e.to_str());
    if !ext.is_some_and(|e| e.eq_ignore_ascii_case("glb") || e.eq_ignore_ascii_case("gltf")) {
        return Err(Failure::BadInput(format!(
            "{}: export writes glTF 2.0 only: give a .glb (binary) or .gltf (JSON) name",
            a.output.display()
        )));
    }
    if is_gltf(&a.input) {
        return export_asset(&a, start);
    }
    if a.fallback_kg.is_some() {
        return Err(Failure::BadInput(
            "--fallback-kg applies to a .glb/.gltf input".into(),
        ));
    }
    let bytes = read_dym(&a.input)?;
    let info = dymesh_decoder::Info::parse(&bytes).map_err(|e| bad_file(&a.input, e))?;
    let opts = ExportOptions {
        form: if a.frames { Form::Frames } else { Form::Pca },
        fps: 30.0,
        interpolation: if a.step {
            Interpolation::Step
        } else {
            Interpolation::Linear
        },
        container: Container::for_path(&a.output),
        name: a
            .input
            .file_stem()
            .map_or("dymesh".into(), |s| s.to_string_lossy().into_owned()),
        ..ExportOptions::default()
    };
    let opts = match opts.clone().with_time(&info, a.fps) {
        Some(o) => o,
        None => {
            if !crate::progress::quiet() {
                eprintln!(
                    "dymesh: warning: {}: the file has no frame rate: exported at 30 fps (give --fps)",
                    a.input.display()
                );
            }
            opts
        }
    };
    let out = export::export(&bytes, &opts).map_err(|e| match e {
        ExportError::Decode(d) => bad_file(&a.input, d),
        ExportError::Options(m) => Failure::BadInput(m),
        ExportError::Model(m) => Failure::Other(m),
    })?;
    io::write_atomic(&a.output, &out.bytes).map_err(|e| write_failed(&a.output, e))?;
    let seconds = start.elapsed().as_secs_f64();
    let form = if a.frames { "frames" } else { "pca" };
    if a.json {
        println!(
            "{}",
            json!({"command": "export", "input": a.input, "output": a.output, "form": form,
                   "container": if opts.container == Container::Glb { "glb" } else { "gltf" },
                   "vertices": out.vertices, "triangles": out.triangles, "frames": out.frames,
                   "morph_targets": out.targets, "bytes": out.bytes.len(), "fps": opts.fps,
                   "meshes": out.meshes, "duration_seconds": out.duration, "seconds": seconds})
        );
    } else {
        report!(
            "{} -> {}: {} vertices, {} triangles in {} mesh(es), {} frames at {} fps ({:.4} s), {} morph targets ({form}), {} bytes ({seconds:.2} s)",
            a.input.display(),
            a.output.display(),
            out.vertices,
            out.triangles,
            out.meshes,
            out.frames,
            opts.fps,
            out.duration,
            out.targets,
            out.bytes.len()
        );
    }
    Ok(())
}
