//! `dymesh encode`: read, encode, write and measure one animation, or
//! several in parallel (`--batch`).

use crate::args::{InputArgs, RateArgs};
use crate::failure::{about_inputs, write_failed, Failure};
use crate::gltf_output;
use crate::gltf_report;
use crate::progress::{quiet, report, Stage};
use clap::Args;
use dymesh_cli::bench::peak_memory_bytes;
use dymesh_encoder::io;
use dymesh_encoder::metrics::{bpfv, sted, StedParams};
use dymesh_encoder::{decode_all, encode_source, encode_timed, Encoded, FrameSource, StageTimes};
use indicatif::MultiProgress;
use rayon::prelude::*;
use serde_json::json;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// `encode --help`'s list of inputs.
const INPUT_FORMATS: &str = "\
Inputs:
  MESH.obj ANIM.pc2     an OBJ mesh (its triangles) and a PC2 point cache (the positions of every frame)
  MESH.obj ANIM.mdd     the same with an MDD point cache
  FRAMES/               a directory of OBJ files, one per frame, ordered by the last number in their names
  ANIM.glb, ANIM.gltf   glTF 2.0: meshes animated by skins, morph-target weights or node transforms
                        (LINEAR, STEP and CUBICSPLINE keys); every triangle primitive (strips and fans
                        converted) of every mesh node is one named group; one animation is sampled:
                        --animation N (default 0) at --fps RATE (default: the clip's key rate if it is at
                        least 20 fps, or 30 fps for a CUBICSPLINE clip; sparser keys at 30 fps); a file
                        without animation is refused. `dymesh info FILE.glb` lists its meshes and animations.
  MESH.obj              one static frame

Outputs:
  OUT.dym               one animation (one clip of a glTF: --animation N)
  OUT.glb, OUT.gltf     from a .glb/.gltf input: the input asset with every clip chosen by --animation (default
                        all) baked into one .dym stream each, in the DYMESH_mesh_animation extension
                        (docs/gltf-extension.md); the skins and the channels the streams replace are dropped
                        (--keep-skin keeps the skins and the joints' channels). A .gltf output gets its buffer in
                        OUT.bin beside it. Each clip meets --kg (or --error) on its own.";

#[derive(Args)]
#[command(after_help = INPUT_FORMATS)]
pub struct EncodeArgs {
    /// Input files: MESH.obj with ANIM.pc2 or ANIM.mdd, one directory of OBJ frames, or an animated .gltf/.glb.
    /// With --batch: several animations, each an .obj followed by its .pc2/.mdd, a directory, a .gltf/.glb or a lone .obj.
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// Output .dym file (with --batch: a directory, one NAME.dym per animation).
    #[arg(short, long)]
    output: PathBuf,
    /// Encode several animations in parallel (see INPUTS), one progress line each.
    #[arg(long)]
    batch: bool,
    #[command(flatten)]
    input: InputArgs,
    #[command(flatten)]
    rate: RateArgs,
    /// Threads to encode with (default: one per core); the output is the same for every count.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    threads: Option<u32>,
    /// Print a JSON object instead of text.
    #[arg(long)]
    json: bool,
    /// glTF output: keep the skins, their JOINTS/WEIGHTS attributes and the joints' channels (for clients
    /// without the extension).
    #[arg(long)]
    keep_skin: bool,
    #[command(flatten)]
    fallback: gltf_output::FallbackArgs,
}

/// Whether `path` names a glTF (`.glb`, `.gltf`, any case).
fn is_gltf(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("glb") || e.eq_ignore_ascii_case("gltf"))
}

/// Splits `--batch` inputs into animations: an .obj followed by a .pc2 or
/// .mdd is one; a directory, a .gltf/.glb or a lone .obj is one.
fn batch_groups(inputs: &[PathBuf]) -> Vec<Vec<PathBuf>> {
    let ext = |p: &Path| {
        p.extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .unwrap_or_default()
    };
    let mut groups = vec![];
    let mut i = 0;
    while i < inputs.len() {
        let here = &inputs[i];
        let next = inputs.get(i + 1);
        if ext(here) == "obj" && next.is_some_and(|n| matches!(ext(n).as_str(), "pc2" | "mdd")) {
            groups.push(vec![here.clone(), next.unwrap().clone()]);
            i += 2;
        } else {
            groups.push(vec![here.clone()]);
            i += 1;
        }
    }
    groups
}

/// The output name of a batch animation: its first input's stem.
fn batch_name(group: &[PathBuf]) -> String {
    let p = &group[0];
    let stem = if p.is_dir() {
        p.file_name()
    } else {
        p.file_stem()
    };
    stem.map_or("animation".into(), |s| s.to_string_lossy().into_owned())
}

/// One encode: read, encode, write, measure. Returns the JSON report and the text line.
fn encode_one(
    inputs: &[PathBuf],
    output: &Path,
    a: &EncodeArgs,
    multi: Option<&MultiProgress>,
) -> Result<(serde_json::Value, String), Failure> {
    let start = Instant::now();
    let name = output.display().to_string();
    let stage = Stage::on(multi, &format!("{name}: reading"));
    let import = a.input.import_options()?;
    let opts = a.rate.options();
    // A mesh and a cache, an OBJ sequence or a glTF clip longer than one
    // segment stream: the frames are read (or sampled) a segment at a time
    // and never held whole.
    if let Some(s) = io::open_stream(inputs, &import)? {
        let (v, f) = (s.frames.vertex_count(), s.frames.frame_count());
        if f > opts.segment_length(v) {
            return encode_streamed(&s, inputs, output, a, (stage, multi), start);
        }
    }
    let io::Loaded {
        animation: anim,
        gltf,
    } = io::load_input(inputs, &import)?;
    let loaded = start.elapsed().as_secs_f64();
    stage.set(&format!(
        "{name}: encoding {} vertices x {} frames",
        anim.vertex_count, anim.frame_count
    ));
    let (encoded, stages) = encode_timed(&anim, &opts).map_err(|e| about_inputs(inputs, e))?;
    let written = Instant::now();
    io::write_atomic(output, &encoded.bytes).map_err(|e| write_failed(output, e))?;
    let write_seconds = written.elapsed().as_secs_f64();
    let seconds = start.elapsed().as_secs_f64();
    // STED of the result (thesis 2.6.3): it sees cracks at cluster borders that KG misses.
    stage.set(&format!("{name}: measuring STED"));
    let sted_value = if a.rate.reorder {
        None
    } else {
        let decoded = decode_all(&encoded.bytes)
            .map_err(|e| Failure::Other(format!("decoding own output: {e}")))?;
        Some(sted(&anim, &decoded.positions, StedParams::default()))
    };
    let rate = bpfv(encoded.bytes.len(), anim.vertex_count, anim.frame_count);
    let mut value = report_json(
        output,
        &encoded,
        &stages,
        [anim.vertex_count, anim.triangles.len(), anim.frame_count],
        [loaded, seconds, write_seconds],
    );
    value["sted"] = json!(sted_value);
    value["gltf"] = json!(gltf
        .as_ref()
        .map(|r| gltf_report::report_json(&inputs[0], r, &anim)));
    let m = encoded.mesh;
    let mesh_note = if m.welded != m.vertices || m.coded != m.welded || m.side_triangles > 0 {
        format!(
            " (welded to {}, cut into {} coded, {} side triangles)",
            m.welded, m.coded, m.side_triangles
        )
    } else {
        String::new()
    };
    let mut lines = gltf
        .as_ref()
        .map(|r| gltf_report::report_lines(&inputs[0], r, &anim))
        .unwrap_or_default();
    lines.push(format!(
            "{}: {} vertices{mesh_note}, {} triangles, {} frames -> {} bytes ({:.4} bpfv), KG error {:.4} %, mean error {:.3e} edge lengths, STED {}, {}, {:.2} s",
            output.display(),
            anim.vertex_count,
            anim.triangles.len(),
            anim.frame_count,
            encoded.bytes.len(),
            rate,
            encoded.kg,
            encoded.edge_error,
            sted_value.map_or("-".to_string(), |s| format!("{s:.5}")),
            model_note(&encoded),
            seconds
        ));
    let text = lines.join("\n");
    stage.done(multi.map(|_| {
        format!(
            "{name}: {} bytes, {:.4} bpfv, {seconds:.1} s",
            encoded.bytes.len(),
            rate
        )
    }));
    Ok((value, text))
}

/// The clusters and bases of a file, in words: per segment for a file of
/// several.
fn model_note(e: &Encoded) -> String {
    match &e.segments[..] {
        [_, _, ..] => format!(
            "{} segments of {}-{} frames, up to {} cluster(s) and basis {} a segment",
            e.segments.len(),
            e.segments.iter().map(|s| s.frames).min().unwrap_or(0),
            e.segments.iter().map(|s| s.frames).max().unwrap_or(0),
            e.clusters(),
            e.segments
                .iter()
                .flat_map(|s| s.basis_sizes.iter().copied())
                .max()
                .unwrap_or(0)
        ),
        _ => format!(
            "{} cluster(s), basis {:?}",
            e.basis_sizes.len(),
            e.basis_sizes
        ),
    }
}

/// The JSON report of an encode: `sizes` are vertices, triangles and
/// frames, `seconds` reading, the whole and writing.
fn report_json(
    output: &Path,
    encoded: &Encoded,
    stages: &StageTimes,
    [vertices, triangles, frames]: [usize; 3],
    [loaded, seconds, write_seconds]: [f64; 3],
) -> serde_json::Value {
    json!({
        "command": "encode",
        "output": output,
        "vertices": vertices,
        "triangles": triangles,
        "frames": frames,
        "bytes": encoded.bytes.len(),
        "bpfv": bpfv(encoded.bytes.len(), vertices, frames),
        "kg_percent": encoded.kg,
        "edge_error": encoded.edge_error,
        "sted": null,
        "clusters": encoded.clusters(),
        "basis_sizes": encoded.basis_sizes,
        "cluster_sizes": encoded.cluster_sizes,
        "segments": encoded.segments,
        "streamed": false,
        "mesh": encoded.mesh,
        "coef_step_grid": encoded.coef_step,
        "read_seconds": loaded,
        "seconds": seconds,
        "threads": rayon::current_num_threads(),
        "stage_seconds": {
            "read": loaded,
            "connectivity": stages.connectivity,
            "global_pca": stages.global_pca,
            "clustering": stages.clustering,
            "cluster_pca": stages.cluster_pca,
            "rate_search": stages.rate_search,
            "entropy_coding": stages.entropy_coding,
            "decoding": stages.decoding,
            "write": write_seconds,
        },
        "candidates_built": stages.files_built,
        "candidates_decoded": stages.files_decoded,
        "peak_memory_bytes": peak_memory_bytes(),
        "gltf": null,
    })
}

/// [`encode_one`] of a mesh and a cache, an OBJ sequence or a glTF clip
/// longer than one segment, read from disk (or sampled) a segment at a time ([`encode_source`]). STED is not measured (it
/// needs every frame in memory at once): `null` in the JSON, `-` in the text.
fn encode_streamed(
    s: &io::Streamed,
    inputs: &[PathBuf],
    output: &Path,
    a: &EncodeArgs,
    (stage, multi): (Stage, Option<&MultiProgress>),
    start: Instant,
) -> Result<(serde_json::Value, String), Failure> {
    let name = output.display().to_string();
    let (v, f) = (s.frames.vertex_count(), s.frames.frame_count());
    let loaded = start.elapsed().as_secs_f64();
    stage.set(&format!(
        "{name}: encoding {v} vertices x {f} frames, streamed from {}",
        s.frames.path().display()
    ));
    let (encoded, stages) = encode_source(s.shape(), &s.frames, &a.rate.options())
        .map_err(|e| about_inputs(inputs, e))?;
    let written = Instant::now();
    io::write_atomic(output, &encoded.bytes).map_err(|e| write_failed(output, e))?;
    let write_seconds = written.elapsed().as_secs_f64();
    let seconds = start.elapsed().as_secs_f64();
    let triangles = s.shape.triangles.len();
    let mut value = report_json(
        output,
        &encoded,
        &stages,
        [v, triangles, f],
        [loaded, seconds, write_seconds],
    );
    value["streamed"] = json!(true);
    value["gltf"] = json!(s
        .gltf
        .as_ref()
        .map(|r| gltf_report::report_json(&inputs[0], r, &s.shape)));
    let mut lines = s
        .gltf
        .as_ref()
        .map(|r| gltf_report::report_lines(&inputs[0], r, &s.shape))
        .unwrap_or_default();
    let m = encoded.mesh;
    lines.push(format!(
        "{}: {v} vertices (welded to {}), {triangles} triangles, {f} frames (streamed) -> {} bytes ({:.4} bpfv), KG error {:.4} %, mean error {:.3e} edge lengths, STED -, {}, {seconds:.2} s",
        output.display(),
        m.welded,
        encoded.bytes.len(),
        bpfv(encoded.bytes.len(), v, f),
        encoded.kg,
        encoded.edge_error,
        model_note(&encoded),
    ));
    let text = lines.join("\n");
    stage.done(multi.map(|_| format!("{name}: {} bytes, {seconds:.1} s", encoded.bytes.len())));
    Ok((value, text))
}

pub fn run(a: EncodeArgs) -> Result<(), Failure> {
    // A pool of our own (not rayon's global one), so that the count holds
    // for everything the encoder runs in parallel.
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = a.threads {
        pool = pool.num_threads(n as usize);
    }
    let pool = pool
        .build()
        .map_err(|e| Failure::Other(format!("cannot start threads: {e}")))?;
    pool.install(|| encode_in_pool(a))
}

/// `-o` of a single encode must name a file: an existing directory, or a
/// name ending in `/`, is refused before anything is read.
fn check_single_output(out: &Path) -> Result<(), Failure> {
    let slash = out.as_os_str().to_string_lossy().ends_with('/');
    if out.is_dir() || slash {
        let what = if out.is_dir() {
            "is a directory"
        } else {
            "names a directory"
        };
        return Err(Failure::BadInput(format!(
            "{} {what}; give a file name, or use --batch (one NAME.dym per animation in it)",
            out.display()
        )));
    }
    Ok(())
}

/// `--batch` writes into a directory: an existing file is refused.
fn check_batch_output(out: &Path) -> Result<(), Failure> {
    if out.exists() && !out.is_dir() {
        return Err(Failure::BadInput(format!(
            "{} is a file; with --batch, -o names the directory that gets one NAME.dym per animation",
            out.display()
        )));
    }
    Ok(())
}

/// A batch failure's message, naming the inputs once: the message of an
/// input error already names its file.
fn batch_message(group: &[PathBuf], f: &Failure) -> String {
    let message = f.to_string();
    if group
        .iter()
        .any(|p| message.contains(&p.display().to_string()))
    {
        message
    } else {
        let inputs: Vec<String> = group.iter().map(|p| p.display().to_string()).collect();
        format!("{}: {message}", inputs.join(" "))
    }
}

fn encode_in_pool(a: EncodeArgs) -> Result<(), Failure> {
    if !a.batch && is_gltf(&a.output) {
        check_single_output(&a.output)?;
        if a.fallback.kg_alone() {
            return Err(Failure::BadInput(
                "--fallback-kg applies with --fallback morph".into(),
            ));
        }
        let (value, text) = gltf_output::encode(
            &a.inputs,
            &a.output,
            &a.input,
            &a.rate,
            a.keep_skin,
            a.fallback.options(),
        )?;
        if a.json {
            println!("{value}");
        } else {
            report!("{text}");
        }
        return Ok(());
    }
    if a.keep_skin {
        return Err(Failure::BadInput(
            "--keep-skin applies to a .glb or .gltf output".into(),
        ));
    }
    if a.fallback.given() {
        return Err(Failure::BadInput(
            "--fallback and --fallback-kg apply to a .glb or .gltf output".into(),
        ));
    }
    if !a.batch {
        check_single_output(&a.output)?;
        let (value, text) = encode_one(&a.inputs, &a.output, &a, None)?;
        if a.json {
            println!("{value}");
        } else {
            report!("{text}");
        }
        return Ok(());
    }
    let groups = batch_groups(&a.inputs);
    let mut names: Vec<String> = groups.iter().map(|g| batch_name(g)).collect();
    // Same names (a/walk.obj, b/walk.obj): numbered.
    let original = names.clone();
    for (i, n) in names.iter_mut().enumerate() {
        if original.iter().filter(|&o| o == n).count() > 1 {
            *n = format!("{n}-{}", i + 1);
        }
    }
    check_batch_output(&a.output)?;
    std::fs::create_dir_all(&a.output).map_err(|e| write_failed(&a.output, e))?;
    let multi = MultiProgress::new();
    let multi_ref = if quiet() || !std::io::stderr().is_terminal() {
        None
    } else {
        Some(&multi)
    };
    let start = Instant::now();
    let results: Vec<Result<(serde_json::Value, String), Failure>> = groups
        .par_iter()
        .zip(&names)
        .map(|(g, n)| encode_one(g, &a.output.join(format!("{n}.dym")), &a, multi_ref))
        .collect();
    let mut values = vec![];
    let mut failures = vec![];
    for (r, g) in results.into_iter().zip(&groups) {
        match r {
            Ok((v, text)) => {
                if !a.json {
                    report!("{text}");
                }
                values.push(v);
            }
            Err(f) => {
                let message = batch_message(g, &f);
                eprintln!("dymesh: error: {message}");
                failures.push(json!({"inputs": g, "error": message}));
            }
        }
    }
    if a.json {
        println!(
            "{}",
            json!({"command": "encode_batch", "output": a.output, "results": values,
                   "failures": failures, "seconds": start.elapsed().as_secs_f64()})
        );
    }
    if failures.is_empty() {
        Ok(())
    } else {
        Err(Failure::BadInput(format!(
            "{} of {} animations failed",
            failures.len(),
            groups.len()
        )))
    }
}
