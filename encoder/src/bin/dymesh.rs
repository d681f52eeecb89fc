//! The `dymesh` command-line tool: encode, decode, inspect and evaluate
//! compressed dynamic meshes.

use clap::{Args, Parser, Subcommand};
use dymesh_decoder::container::CHUNK_TAGS;
use dymesh_decoder::{Decoder, Info};
use dymesh_encoder::cluster::Method;
use dymesh_encoder::codec::{self, ClusterCount, EncodeError, Options, Target};
use dymesh_encoder::io::{self, InputError};
use dymesh_encoder::metrics::{bpfv, sted, ErrorAccumulator, StedParams};
use dymesh_encoder::synth;
use serde_json::json;
use std::fmt;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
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
    /// Input files: MESH.obj with ANIM.pc2 or ANIM.mdd, or one directory of OBJ frames.
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// Output .dym file.
    #[arg(short, long)]
    output: PathBuf,
    #[command(flatten)]
    rate: RateArgs,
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
            _ => Failure::BadInput(e.to_string()),
        }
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
    let result = match cli.command {
        Command::Encode(a) => encode(a),
        Command::Decode(a) => decode(a),
        Command::Info(a) => info(a),
        Command::Eval(a) => eval(a),
        Command::Demo(a) => demo(a),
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

fn encode(a: EncodeArgs) -> Result<(), Failure> {
    let start = Instant::now();
    let anim = io::load_animation(&a.inputs)?;
    let loaded = start.elapsed().as_secs_f64();
    let encoded = codec::encode(&anim, &a.rate.options())?;
    io::write_atomic(&a.output, &encoded.bytes).map_err(|e| write_failed(&a.output, e))?;
    let seconds = start.elapsed().as_secs_f64();
    // STED of the result (thesis 2.6.3): it sees cracks at cluster borders that KG misses.
    let sted_value = if a.rate.reorder {
        None
    } else {
        let decoded = codec::decode_all(&encoded.bytes)
            .map_err(|e| Failure::Other(format!("decoding own output: {e}")))?;
        Some(sted(&anim, &decoded.positions, StedParams::default()))
    };
    let rate = bpfv(encoded.bytes.len(), anim.vertex_count, anim.frame_count);
    if a.json {
        println!(
            "{}",
            json!({
                "command": "encode",
                "output": a.output,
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
            })
        );
    } else {
        println!(
            "{}: {} vertices, {} triangles, {} frames -> {} bytes ({:.4} bpfv), KG error {:.4} %, STED {}, {} cluster(s), basis {:?}, {:.2} s",
            a.output.display(),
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
    }
    Ok(())
}

fn decode(a: DecodeArgs) -> Result<(), Failure> {
    let start = Instant::now();
    if a.output.is_none() && a.mesh.is_none() {
        return Err(Failure::BadInput(
            "nothing to write: give -o out.pc2, -o dir/ or --mesh out.obj".into(),
        ));
    }
    let bytes = read_dym(&a.input)?;
    let codec::Decoded {
        info,
        triangles,
        positions,
    } = codec::decode_all(&bytes).map_err(|e| bad_file(&a.input, e))?;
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
    let seconds = start.elapsed().as_secs_f64();
    if a.json {
        println!(
            "{}",
            json!({"command": "decode", "input": a.input, "written": written, "vertices": v,
                   "triangles": triangles.len(), "frames": frames, "seconds": seconds})
        );
    } else {
        let names: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
        println!(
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
    let mut cluster_sizes = vec![0u32; info.cluster_count as usize];
    for v in 0..info.vertex_count {
        cluster_sizes[dec.vertex_cluster(v) as usize] += 1;
    }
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
        println!(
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
        println!(
            "  {} vertices, {} triangles, {} frames, {} cluster(s), basis sizes {:?}, vertices per cluster {:?}",
            info.vertex_count, info.triangle_count, info.frame_count, info.cluster_count, basis, cluster_sizes
        );
        println!(
            "  vertex order: {}",
            if info.keeps_order() {
                "input order (permutation stored)"
            } else {
                "traversal order (--reorder)"
            }
        );
        println!(
            "  grid: origin {:?}, step {:e}",
            info.grid_origin, info.grid_step
        );
        for ((n, (t, l)), _) in names.iter().zip(&chunks).zip(CHUNK_TAGS) {
            println!("  {t} {n:<13} {l:>10} bytes");
        }
        println!("  decoder memory: {memory} bytes");
    }
    Ok(())
}

fn eval(a: EvalArgs) -> Result<(), Failure> {
    let (dym, originals) = a.files.split_last().expect("clap requires two files");
    let anim = io::load_animation(originals)?;
    let bytes = read_dym(dym)?;
    let codec::Decoded {
        info,
        positions: decoded,
        ..
    } = codec::decode_all(&bytes).map_err(|e| bad_file(dym, e))?;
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
    let report = ErrorAccumulator::new(&anim).compare(&decoded);
    let s = sted(&anim, &decoded, StedParams::default());
    let rate = bpfv(bytes.len(), anim.vertex_count, anim.frame_count);
    if a.json {
        println!(
            "{}",
            json!({"command": "eval", "input": dym, "bytes": bytes.len(), "bpfv": rate,
            "kg_percent": report.kg_percent, "sted": s, "mse": report.mse, "max_abs": report.max_abs})
        );
    } else {
        println!(
            "{}: {} bytes, {:.4} bpfv, KG error {:.4} %, STED {:.6}, max error {:.3e}, MSE {:.3e}",
            dym.display(),
            bytes.len(),
            rate,
            report.kg_percent,
            s,
            report.max_abs,
            report.mse
        );
    }
    Ok(())
}

fn demo(a: DemoArgs) -> Result<(), Failure> {
    let anim = synth::generate(&synth::SynthParams::with_size(a.vertices, a.frames));
    let start = Instant::now();
    let encoded = codec::encode(&anim, &a.rate.options())?;
    let encode_s = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let decoded = codec::decode_all(&encoded.bytes)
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
        println!("dymesh demo: procedural swimming tube + orbiting cube, {} vertices, {} triangles, {} frames",
            anim.vertex_count, anim.triangles.len(), anim.frame_count);
        println!(
            "  raw f32 {} bytes -> {} bytes ({:.1}:1, {:.4} bpfv)",
            raw,
            encoded.bytes.len(),
            raw as f64 / encoded.bytes.len() as f64,
            rate
        );
        println!(
            "  KG error {:.4} % (measured on the decoded frames), basis {:?}",
            report.kg_percent, encoded.basis_sizes
        );
        println!(
            "  encode {:.2} s, decode all frames {:.3} s",
            encode_s, decode_s
        );
    }
    Ok(())
}
