//! The `dymesh` command-line tool: encode, decode, inspect and evaluate
//! compressed dynamic meshes.

use clap::{Args, Parser, Subcommand};
use dymesh_cli::{plot, synth};
use dymesh_decoder::container::CHUNK_TAGS;
use dymesh_decoder::{Decoder, Info};
use dymesh_encoder::cluster::Method;
use dymesh_encoder::io::gltf_import;
use dymesh_encoder::io::{self, InputError};
use dymesh_encoder::metrics::{bpfv, frame_errors_percent, sted, ErrorAccumulator, StedParams};
use dymesh_encoder::{
    decode_all, encode_timed, ClusterCount, Decoded, EncodeError, OptionError, Options, Target,
};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde_json::json;
use std::fmt;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "dymesh",
    version,
    about = "Compress dynamic triangle meshes (clustered PCA, bit-exact decoding)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// No progress bars and no text report (errors, and JSON with --json, are still printed).
    #[arg(short, long, global = true)]
    quiet: bool,
}

/// `--quiet`, set once in `main`.
static QUIET: AtomicBool = AtomicBool::new(false);

fn quiet() -> bool {
    QUIET.load(Ordering::Relaxed)
}

/// Prints a text report line unless `--quiet`.
macro_rules! report {
    ($($t:tt)*) => {
        if !quiet() {
            println!($($t)*);
        }
    };
}

/// A progress spinner on stderr for one stage: shown only when stderr is a
/// terminal, without `--quiet`, and once the stage has lasted a second.
struct Stage {
    bar: Option<ProgressBar>,
}

impl Stage {
    fn new(message: &str) -> Stage {
        Stage::on(None, message)
    }

    fn on(multi: Option<&MultiProgress>, message: &str) -> Stage {
        if quiet() || !std::io::stderr().is_terminal() {
            return Stage { bar: None };
        }
        let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden());
        bar.set_style(
            ProgressStyle::with_template("{spinner} {elapsed:>4} {msg}").expect("valid template"),
        );
        bar.set_message(message.to_string());
        let bar = match multi {
            Some(m) => m.add(bar),
            None => {
                let b = bar.clone();
                // Show it only after a second.
                std::thread::spawn(move || {
                    std::thread::sleep(std::time::Duration::from_secs(1));
                    if !b.is_finished() {
                        b.set_draw_target(ProgressDrawTarget::stderr());
                    }
                });
                bar
            }
        };
        bar.enable_steady_tick(std::time::Duration::from_millis(120));
        Stage { bar: Some(bar) }
    }

    fn set(&self, message: &str) {
        if let Some(b) = &self.bar {
            b.set_message(message.to_string());
        }
    }

    fn done(self, message: Option<String>) {
        if let Some(b) = self.bar {
            match message {
                Some(m) => b.finish_with_message(m),
                None => b.finish_and_clear(),
            }
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Compress an animation: `MESH.obj ANIM.pc2`, `MESH.obj ANIM.mdd` or a directory of OBJ frames.
    Encode(EncodeArgs),
    /// Decompress to a PC2 point cache (`-o out.pc2`) or OBJ frames (`-o dir/`).
    Decode(DecodeArgs),
    /// Show a file's header, chunk sizes, basis sizes and decoder memory.
    Info(InfoArgs),
    /// Compare a file with the original animation: bytes, bpfv, KG error, STED, max error.
    Eval(EvalArgs),
    /// Generate a procedural animation, encode, decode and report (no files needed).
    Demo(DemoArgs),
    /// Write a glTF 2.0 file (.glb or .gltf) that plays the animation with morph targets.
    Export(ExportArgs),
    /// Measure decoding: setup time, all-frame throughput, one-frame latency, decoder memory.
    Bench(BenchArgs),
}

#[derive(Args)]
struct BenchArgs {
    /// The .dym file.
    input: PathBuf,
    /// Runs per figure (the best, or the median for one-frame latency, is reported).
    #[arg(long, default_value = "10")]
    repeats: usize,
    /// Print a JSON object instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Args, Clone)]
struct RateArgs {
    /// Target KG error in percent: the smallest file at most this far from the input (default 0.1).
    #[arg(long, conflicts_with = "error")]
    kg: Option<f64>,
    /// PCA error bound (thesis eq. 3.6, in average edge lengths) instead of a KG target.
    #[arg(long)]
    error: Option<f64>,
    /// Number of clusters, or `auto` for the count that gives the smallest file.
    #[arg(long, default_value = "auto", value_parser = parse_clusters)]
    clusters: ClusterCount,
    /// Clustering method: kmeans-l1, kmeans-l2, facility, edge-collapse, edge-collapse-zero, random.
    #[arg(long, default_value = "kmeans-l1", value_parser = parse_method)]
    clustering: Method,
    /// L_p norm of the trajectory distance (thesis eq. 3.1) for k-means and facility location.
    #[arg(long)]
    distance_norm: Option<f64>,
    /// Connected parts of a cluster with at most this many vertices are drowned into the surrounding cluster.
    #[arg(long, default_value = "10")]
    small_part: usize,
    /// Seed of the random clustering.
    #[arg(long, default_value = "1")]
    seed: u64,
    /// Rounds of k-subspace refinement of the clustering (0 keeps the method's clusters as they are).
    #[arg(long, default_value = "4")]
    refine: usize,
    /// Fix the number of basis vectors instead of choosing it.
    #[arg(long)]
    basis: Option<usize>,
    /// Drop the permutation back to the input's vertex order (smaller files, vertices in traversal order).
    #[arg(long)]
    reorder: bool,
    /// Bits of the quantisation grid over the animation's largest extent.
    #[arg(long, default_value = "20")]
    grid_bits: u32,
}

impl RateArgs {
    fn options(&self) -> Options {
        let target = match (self.kg, self.error) {
            (_, Some(e)) => Target::ErrorBound(e),
            (Some(k), None) => Target::Kg(k),
            (None, None) => Target::Kg(0.1),
        };
        Options {
            target,
            clusters: self.clusters,
            method: self.clustering,
            distance_norm: self.distance_norm,
            small_part: self.small_part,
            seed: self.seed,
            refine_rounds: self.refine,
            basis_size: self.basis,
            reorder: self.reorder,
            grid_bits: self.grid_bits,
        }
    }
}

fn parse_clusters(s: &str) -> Result<ClusterCount, String> {
    if s == "auto" {
        return Ok(ClusterCount::Auto);
    }
    match s.parse::<usize>() {
        Ok(n) if n >= 1 => Ok(ClusterCount::Fixed(n)),
        _ => Err(format!(
            "expected `auto` or a count of at least 1, got `{s}`"
        )),
    }
}

fn parse_method(s: &str) -> Result<Method, String> {
    Method::parse(s).ok_or_else(|| {
        let names: Vec<&str> = Method::ALL.iter().map(|m| m.name()).collect();
        format!("unknown clustering `{s}` (one of: {})", names.join(", "))
    })
}

#[derive(Args)]
struct EncodeArgs {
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
    /// Sampling rate of a glTF input (default: the file's own keyframe rate).
    #[arg(long)]
    fps: Option<f64>,
    /// Which animation of a glTF input to sample (default 0).
    #[arg(long)]
    animation: Option<usize>,
    #[command(flatten)]
    rate: RateArgs,
    /// Threads to encode with (default: one per core); the output is the same for every count.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    threads: Option<u32>,
    /// Print a JSON object instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct DecodeArgs {
    /// The .dym file.
    input: PathBuf,
    /// Output: a .pc2 file, or a directory (ending in `/` or existing) for OBJ frames.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Also write the connectivity with frame 0 as an OBJ file.
    #[arg(long)]
    mesh: Option<PathBuf>,
    /// Print a JSON object instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct InfoArgs {
    /// The .dym file.
    input: PathBuf,
    /// Print a JSON object instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct EvalArgs {
    /// The original animation's inputs (as for `encode`) followed by the .dym file.
    #[arg(required = true, num_args = 2..)]
    files: Vec<PathBuf>,
    /// Draw the rate-distortion curve (bpfv vs KG error and vs STED) of a sweep of --sweep-kg targets into this SVG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// KG targets (percent) of the --plot sweep, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "0.02,0.05,0.1,0.2,0.5")]
    sweep_kg: Vec<f64>,
    /// Cluster count of the --plot sweep (`auto` searches the best count for every point: slower).
    #[arg(long, default_value = "auto", value_parser = parse_clusters)]
    sweep_clusters: ClusterCount,
    /// Draw the file's error per frame (RMS and max distance, % of the bounding-box diagonal) into this SVG.
    #[arg(long)]
    plot_frames: Option<PathBuf>,
    /// Print a JSON object instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct DemoArgs {
    #[command(flatten)]
    rate: RateArgs,
    /// Frames of the procedural animation.
    #[arg(long, default_value = "120")]
    frames: usize,
    /// Approximate vertex count of the procedural animation.
    #[arg(long, default_value = "2048")]
    vertices: usize,
    /// Also write the compressed demo here.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Print a JSON object instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct ExportArgs {
    /// The .dym file.
    input: PathBuf,
    /// Output: .glb (binary) or .gltf (JSON with the buffer embedded).
    #[arg(short, long)]
    output: PathBuf,
    /// One morph target per frame instead of the PCA form (3 (N_c + 1) sparse targets per cluster).
    #[arg(long)]
    frames: bool,
    /// Frames per second of the animation.
    #[arg(long, default_value = "30")]
    fps: f32,
    /// Hold each frame (STEP) instead of blending linearly between frames.
    #[arg(long)]
    step: bool,
    /// Print a JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// A failure with its exit status: 2 for bad input, 1 for everything else.
enum Failure {
    BadInput(String),
    Other(String),
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Failure::BadInput(m) | Failure::Other(m) => f.write_str(m),
        }
    }
}

impl From<InputError> for Failure {
    fn from(e: InputError) -> Self {
        Failure::BadInput(e.to_string())
    }
}

impl From<EncodeError> for Failure {
    fn from(e: EncodeError) -> Self {
        match e {
            EncodeError::Internal(_) => Failure::Other(e.to_string()),
            EncodeError::Option(o) => {
                Failure::BadInput(format!("invalid option: {}", flag_message(o)))
            }
            EncodeError::Unreachable { .. } => {
                Failure::BadInput(format!("{e} (try a larger --grid-bits or --basis)"))
            }
            _ => Failure::BadInput(e.to_string()),
        }
    }
}

/// An option error in the words of the command line.
fn flag_message(e: OptionError) -> String {
    match e {
        OptionError::Kg(_) => "--kg must be a positive number".into(),
        OptionError::ErrorBound(_) => "--error must be a positive number".into(),
        OptionError::NoClusters => "--clusters must be at least 1".into(),
        OptionError::TooManyClusters { max, .. } => format!("--clusters must be at most {max}"),
        OptionError::DistanceNorm(_) => "--distance-norm must be a number >= 1".into(),
        OptionError::GridBits(_) => format!(
            "--grid-bits must be between {} and {}",
            Options::GRID_BITS.start(),
            Options::GRID_BITS.end()
        ),
    }
}

/// An encoder error about the animation (its mesh or its coordinates),
/// naming the input files it came from.
fn about_inputs(inputs: &[PathBuf], e: EncodeError) -> Failure {
    match e {
        EncodeError::Connectivity(_) | EncodeError::Animation(_) => {
            let names: Vec<String> = inputs.iter().map(|p| p.display().to_string()).collect();
            Failure::BadInput(format!("{}: {e}", names.join(" + ")))
        }
        _ => Failure::from(e),
    }
}

fn bad_file(path: &Path, e: dymesh_decoder::Error) -> Failure {
    Failure::BadInput(format!("{}: {e}", path.display()))
}

fn write_failed(path: &Path, e: std::io::Error) -> Failure {
    Failure::Other(format!("{}: cannot write: {e}", path.display()))
}

fn read_dym(path: &Path) -> Result<Vec<u8>, Failure> {
    std::fs::read(path)
        .map_err(|e| Failure::BadInput(format!("{}: cannot read: {e}", path.display())))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    QUIET.store(cli.quiet, Ordering::Relaxed);
    let result = match cli.command {
        Command::Encode(a) => encode(a),
        Command::Decode(a) => decode(a),
        Command::Info(a) => info(a),
        Command::Eval(a) => eval(a),
        Command::Demo(a) => demo(a),
        Command::Export(a) => export(a),
        Command::Bench(a) => bench(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("dymesh: error: {f}");
            ExitCode::from(match f {
                Failure::BadInput(_) => 2,
                Failure::Other(_) => 1,
            })
        }
    }
}

/// Reads an animation; glTF inputs honour `--fps` and `--animation`.
fn load(
    inputs: &[PathBuf],
    fps: Option<f64>,
    animation: Option<usize>,
) -> Result<dymesh_encoder::Animation, Failure> {
    let gltf = gltf_import::ImportOptions { fps, animation };
    Ok(io::load_animation_with(inputs, &gltf)?)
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
    let anim = load(inputs, a.fps, a.animation)?;
    let loaded = start.elapsed().as_secs_f64();
    stage.set(&format!(
        "{name}: encoding {} vertices x {} frames",
        anim.vertex_count, anim.frame_count
    ));
    let (encoded, stages) =
        encode_timed(&anim, &a.rate.options()).map_err(|e| about_inputs(inputs, e))?;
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
    let value = json!({
        "command": "encode",
        "output": output,
        "vertices": anim.vertex_count,
        "triangles": anim.triangles.len(),
        "frames": anim.frame_count,
        "bytes": encoded.bytes.len(),
        "bpfv": rate,
        "kg_percent": encoded.kg,
        "sted": sted_value,
        "clusters": encoded.basis_sizes.len(),
        "basis_sizes": encoded.basis_sizes,
        "cluster_sizes": encoded.cluster_sizes,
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
        "peak_memory_bytes": dymesh_cli::bench::peak_memory_bytes(),
    });
    let text = format!(
            "{}: {} vertices, {} triangles, {} frames -> {} bytes ({:.4} bpfv), KG error {:.4} %, STED {}, {} cluster(s), basis {:?}, {:.2} s",
            output.display(),
            anim.vertex_count,
            anim.triangles.len(),
            anim.frame_count,
            encoded.bytes.len(),
            rate,
            encoded.kg,
            sted_value.map_or("-".to_string(), |s| format!("{s:.5}")),
            encoded.basis_sizes.len(),
            encoded.basis_sizes,
            seconds
        );
    stage.done(multi.map(|_| {
        format!(
            "{name}: {} bytes, {:.4} bpfv, {seconds:.1} s",
            encoded.bytes.len(),
            rate
        )
    }));
    Ok((value, text))
}

fn encode(a: EncodeArgs) -> Result<(), Failure> {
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

fn encode_in_pool(a: EncodeArgs) -> Result<(), Failure> {
    if !a.batch {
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
                let inputs: Vec<String> = g.iter().map(|p| p.display().to_string()).collect();
                eprintln!("dymesh: error: {}: {f}", inputs.join(" "));
                failures.push(json!({"inputs": g, "error": f.to_string()}));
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

fn decode(a: DecodeArgs) -> Result<(), Failure> {
    let start = Instant::now();
    if a.output.is_none() && a.mesh.is_none() {
        return Err(Failure::BadInput(
            "nothing to write: give -o out.pc2, -o dir/ or --mesh out.obj".into(),
        ));
    }
    let bytes = read_dym(&a.input)?;
    let stage = Stage::new(&format!("{}: decoding", a.input.display()));
    let Decoded {
        info,
        triangles,
        positions,
    } = decode_all(&bytes).map_err(|e| bad_file(&a.input, e))?;
    stage.set("writing");
    let v = info.vertex_count as usize;
    let frames = info.frame_count as usize;
    let mut written = Vec::new();
    if let Some(out) = &a.output {
        let is_dir = out.as_os_str().to_string_lossy().ends_with('/') || out.is_dir();
        if is_dir {
            io::sequence::write(out, v, frames, &positions, &triangles)
                .map_err(|e| write_failed(out, e))?;
        } else {
            io::pc2::write(out, v, frames, &positions).map_err(|e| write_failed(out, e))?;
        }
        written.push(out.clone());
    }
    if let Some(mesh) = &a.mesh {
        io::obj::write(mesh, &positions[..v * 3], &triangles).map_err(|e| write_failed(mesh, e))?;
        written.push(mesh.clone());
    }
    stage.done(None);
    let seconds = start.elapsed().as_secs_f64();
    if a.json {
        println!(
            "{}",
            json!({"command": "decode", "input": a.input, "written": written, "vertices": v,
                   "triangles": triangles.len(), "frames": frames, "seconds": seconds})
        );
    } else {
        let names: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
        report!(
            "{}: {v} vertices, {frames} frames -> {} ({seconds:.2} s)",
            a.input.display(),
            names.join(", ")
        );
    }
    Ok(())
}

fn tag_name(tag: u32) -> String {
    String::from_utf8_lossy(&tag.to_le_bytes()).into_owned()
}

fn info(a: InfoArgs) -> Result<(), Failure> {
    let bytes = read_dym(&a.input)?;
    let info = Info::parse(&bytes).map_err(|e| bad_file(&a.input, e))?;
    let mut work = vec![0i32; info.work_words()];
    let dec = Decoder::new(&bytes, &mut work).map_err(|e| bad_file(&a.input, e))?;
    let basis: Vec<u32> = (0..info.cluster_count)
        .map(|c| dec.cluster_basis_size(c))
        .collect();
    let cluster_sizes: Vec<u32> = (0..info.cluster_count)
        .map(|c| dec.cluster_vertex_count(c))
        .collect();
    let chunks: Vec<(String, u32)> = info
        .chunks
        .iter()
        .map(|c| (tag_name(c.tag), c.length))
        .collect();
    let names = [
        "connectivity",
        "permutation",
        "cluster_table",
        "basis",
        "means",
        "coefficients",
    ];
    let memory = info.work_bytes();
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
                "triangles": info.triangle_count,
                "frames": info.frame_count,
                "clusters": info.cluster_count,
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
        for ((n, (t, l)), _) in names.iter().zip(&chunks).zip(CHUNK_TAGS) {
            report!("  {t} {n:<13} {l:>10} bytes");
        }
        report!("  decoder memory: {memory} bytes");
    }
    Ok(())
}

fn eval(a: EvalArgs) -> Result<(), Failure> {
    let (dym, originals) = a.files.split_last().expect("clap requires two files");
    let stage = Stage::new("reading the original");
    let anim = io::load_animation(originals)?;
    stage.set(&format!("decoding {}", dym.display()));
    let bytes = read_dym(dym)?;
    let Decoded {
        info,
        positions: decoded,
        ..
    } = decode_all(&bytes).map_err(|e| bad_file(dym, e))?;
    if info.vertex_count as usize != anim.vertex_count
        || info.frame_count as usize != anim.frame_count
    {
        return Err(Failure::BadInput(format!(
            "{} has {} vertices x {} frames, the original {} x {}",
            dym.display(),
            info.vertex_count,
            info.frame_count,
            anim.vertex_count,
            anim.frame_count
        )));
    }
    if !info.keeps_order() {
        return Err(Failure::BadInput(format!(
            "{} was encoded with --reorder: its vertices cannot be compared with the original's",
            dym.display()
        )));
    }
    stage.set("measuring");
    let report = ErrorAccumulator::new(&anim).compare(&decoded);
    let s = sted(&anim, &decoded, StedParams::default());
    stage.done(None);
    let rate = bpfv(bytes.len(), anim.vertex_count, anim.frame_count);
    let mut sweep = None;
    let mut plots = vec![];
    let file_name = dym
        .file_name()
        .map_or(String::new(), |n| n.to_string_lossy().into_owned());
    if let Some(path) = &a.plot {
        let mut points = vec![];
        let stage = Stage::new("sweep");
        for &kg in &a.sweep_kg {
            stage.set(&format!("sweep: encoding at KG {kg} %"));
            let opts = Options {
                target: Target::Kg(kg),
                clusters: a.sweep_clusters,
                ..Options::default()
            };
            let enc = dymesh_encoder::encode(&anim, &opts)?;
            let dec = decode_all(&enc.bytes)
                .map_err(|e| Failure::Other(format!("decoding own output: {e}")))?;
            let r = ErrorAccumulator::new(&anim).compare(&dec.positions);
            points.push(plot::RdPoint {
                label: format!("kg {kg}"),
                bpfv: bpfv(enc.bytes.len(), anim.vertex_count, anim.frame_count),
                kg_percent: r.kg_percent,
                sted: sted(&anim, &dec.positions, StedParams::default()),
            });
        }
        stage.done(None);
        let marked = plot::RdPoint {
            label: file_name.clone(),
            bpfv: rate,
            kg_percent: report.kg_percent,
            sted: s,
        };
        let title = format!(
            "{}: {} vertices x {} frames, rate-distortion",
            originals[0]
                .file_stem()
                .map_or(String::new(), |n| n.to_string_lossy().into_owned()),
            anim.vertex_count,
            anim.frame_count
        );
        plot::rd_svg(path, &title, &points, Some(&marked)).map_err(|e| write_failed(path, e))?;
        plots.push(path.clone());
        sweep = Some(points);
    }
    let mut frame_errors = None;
    if let Some(path) = &a.plot_frames {
        let (rms, max) = frame_errors_percent(&anim, &decoded);
        plot::frames_svg(
            path,
            &format!("{file_name}: error per frame"),
            "% of the bounding-box diagonal",
            &[("RMS distance", rms.clone()), ("max distance", max.clone())],
        )
        .map_err(|e| write_failed(path, e))?;
        plots.push(path.clone());
        frame_errors = Some(json!({"rms_percent": rms, "max_percent": max}));
    }
    if a.json {
        println!(
            "{}",
            json!({"command": "eval", "input": dym, "bytes": bytes.len(), "bpfv": rate,
            "kg_percent": report.kg_percent, "sted": s, "mse": report.mse, "max_abs": report.max_abs,
            "sweep": sweep, "frame_errors": frame_errors, "plots": plots})
        );
    } else {
        report!(
            "{}: {} bytes, {:.4} bpfv, KG error {:.4} %, STED {:.6}, max error {:.3e}, MSE {:.3e}",
            dym.display(),
            bytes.len(),
            rate,
            report.kg_percent,
            s,
            report.max_abs,
            report.mse
        );
        for p in sweep.iter().flatten() {
            report!(
                "  sweep {}: {:.4} bpfv, KG error {:.4} %, STED {:.6}",
                p.label,
                p.bpfv,
                p.kg_percent,
                p.sted
            );
        }
        for p in &plots {
            report!("  wrote {}", p.display());
        }
    }
    Ok(())
}

fn bench(a: BenchArgs) -> Result<(), Failure> {
    let bytes = read_dym(&a.input)?;
    let report = dymesh_cli::bench::bench_file(&bytes, a.repeats.max(1))
        .map_err(|e| bad_file(&a.input, e))?;
    if a.json {
        println!(
            "{}",
            serde_json::to_string(&report).map_err(|e| Failure::Other(e.to_string()))?
        );
    } else {
        print!("{}", dymesh_cli::bench::render_text(&report));
    }
    Ok(())
}

fn demo(a: DemoArgs) -> Result<(), Failure> {
    let anim = synth::generate(&synth::SynthParams::with_size(a.vertices, a.frames));
    let start = Instant::now();
    let stage = Stage::new("encoding the demo");
    let encoded = dymesh_encoder::encode(&anim, &a.rate.options())?;
    stage.done(None);
    let encode_s = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let decoded = decode_all(&encoded.bytes)
        .map_err(|e| Failure::Other(format!("decoding the demo: {e}")))?
        .positions;
    let decode_s = start.elapsed().as_secs_f64();
    let report = ErrorAccumulator::new(&anim).compare(&decoded);
    let raw = anim.positions.len() * 4;
    let rate = bpfv(encoded.bytes.len(), anim.vertex_count, anim.frame_count);
    if let Some(out) = &a.output {
        io::write_atomic(out, &encoded.bytes).map_err(|e| write_failed(out, e))?;
    }
    if a.json {
        println!(
            "{}",
            json!({"command": "demo", "vertices": anim.vertex_count, "triangles": anim.triangles.len(),
            "frames": anim.frame_count, "raw_bytes": raw, "bytes": encoded.bytes.len(), "bpfv": rate,
            "kg_percent": report.kg_percent, "max_abs": report.max_abs, "basis_sizes": encoded.basis_sizes,
            "encode_seconds": encode_s, "decode_seconds": decode_s})
        );
    } else {
        report!("dymesh demo: procedural swimming tube + orbiting cube, {} vertices, {} triangles, {} frames",
            anim.vertex_count, anim.triangles.len(), anim.frame_count);
        report!(
            "  raw f32 {} bytes -> {} bytes ({:.1}:1, {:.4} bpfv)",
            raw,
            encoded.bytes.len(),
            raw as f64 / encoded.bytes.len() as f64,
            rate
        );
        report!(
            "  KG error {:.4} % (measured on the decoded frames), basis {:?}",
            report.kg_percent,
            encoded.basis_sizes
        );
        report!(
            "  encode {:.2} s, decode all frames {:.3} s",
            encode_s,
            decode_s
        );
    }
    Ok(())
}

fn export(a: ExportArgs) -> Result<(), Failure> {
    use dymesh_encoder::io::gltf_export::{
        self as export, Container, ExportError, ExportOptions, Form, Interpolation,
    };
    let start = Instant::now();
    let bytes = read_dym(&a.input)?;
    let opts = ExportOptions {
        form: if a.frames { Form::Frames } else { Form::Pca },
        fps: a.fps,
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
                   "morph_targets": out.targets, "bytes": out.bytes.len(), "fps": a.fps,
                   "seconds": seconds})
        );
    } else {
        report!(
            "{} -> {}: {} vertices, {} triangles, {} frames, {} morph targets ({form}), {} bytes ({seconds:.2} s)",
            a.input.display(),
            a.output.display(),
            out.vertices,
            out.triangles,
            out.frames,
            out.targets,
            out.bytes.len()
        );
    }
    Ok(())
}
