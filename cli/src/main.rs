//! The `dymesh` command-line tool: encode, decode, inspect, evaluate, export,
//! demo and bench compressed dynamic meshes. Each command is a module of [`commands`];
//! what they share is in `args` (input and rate options), `failure` (errors
//! and exit statuses), `gltf_report` (what a glTF import chose, in words and
//! JSON) and `progress` (`--quiet`, spinners).

mod args;
mod commands;
mod failure;
mod gltf_output;
mod gltf_report;
mod progress;

use clap::{Parser, Subcommand};
use failure::Failure;
use std::process::ExitCode;
use std::sync::atomic::Ordering;

#[derive(Parser)]
#[command(
    name = "dymesh",
    version,
    about = "Compress dynamic triangle meshes (clustered PCA, bit-exact decoding)",
    after_help = "\
Inputs of `encode` and `eval`:
  MESH.obj ANIM.pc2, MESH.obj ANIM.mdd   an OBJ mesh and a point cache
  FRAMES/                                a directory of OBJ frames
  ANIM.glb, ANIM.gltf                    glTF 2.0 animated by skins, morph-target weights or node transforms
                                         (LINEAR, STEP, CUBICSPLINE keys): one animation sampled
                                         (--animation N, --fps RATE); `dymesh info ANIM.glb` lists them
  MESH.obj                               one static frame
Outputs: `decode` writes .pc2, .mdd, NAME.obj (NAME_0000.obj, ... one per frame) or DIR/ (OBJ frames);
`export` writes .glb or .gltf. See `dymesh COMMAND --help`."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// No progress bars and no text report (errors, and JSON with --json, are still printed).
    #[arg(short, long, global = true)]
    quiet: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Compress an animation: OBJ + PC2, OBJ + MDD, a directory of OBJ frames, or an animated glTF/GLB.
    Encode(commands::encode::EncodeArgs),
    /// Decompress to a PC2 or MDD point cache (`-o out.pc2`, `-o out.mdd`) or OBJ frames (`-o out.obj`, `-o dir/`).
    Decode(commands::decode::DecodeArgs),
    /// Show a .dym file's header, chunk sizes, basis sizes and decoder memory, or a glTF's meshes and animations.
    Info(commands::info::InfoArgs),
    /// Compare a file with the original animation: bytes, bpfv, KG error, STED, max error.
    Eval(commands::eval::EvalArgs),
    /// Generate a procedural animation, encode, decode and report (no files needed).
    Demo(commands::demo::DemoArgs),
    /// Write a glTF 2.0 file (.glb or .gltf) that plays the animation with morph targets.
    Export(commands::export::ExportArgs),
    /// Measure decoding: setup time, all-frame throughput, one-frame latency, decoder memory.
    Bench(commands::bench::BenchArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    progress::QUIET.store(cli.quiet, Ordering::Relaxed);
    let result = match cli.command {
        Command::Encode(a) => commands::encode::run(a),
        Command::Decode(a) => commands::decode::run(a),
        Command::Info(a) => commands::info::run(a),
        Command::Eval(a) => commands::eval::run(a),
        Command::Demo(a) => commands::demo::run(a),
        Command::Export(a) => commands::export::run(a),
        Command::Bench(a) => commands::bench::run(a),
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
