//! `dymesh decode`: a .dym file to a PC2 or MDD point cache or OBJ frames,
//! and its mesh (frame 0, with its groups) as OBJ. The frame rate goes
//! where the format can hold it: MDD frame times in seconds; PC2 counts in
//! frames only (start frame = start time x fps, sample rate 1), so it
//! cannot hold the rate itself.

use crate::failure::{bad_file, read_dym, write_failed, Failure};
use crate::progress::{report, Stage};
use clap::Args;
use dymesh_encoder::{decode_all, io, Decoded};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What `-o` names, by its extension (case-insensitive).
enum Output {
    Pc2,
    Mdd,
    /// `NAME.obj`: one OBJ per frame, `NAME_0000.obj`, ...
    ObjFrames,
    /// A directory (ending in `/` or existing): `frame_0000.obj`, ...
    Directory,
}

impl Output {
    fn of(out: &Path) -> Result<Output, Failure> {
        if out.as_os_str().to_string_lossy().ends_with('/') || out.is_dir() {
            return Ok(Output::Directory);
        }
        let ext = out
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase());
        match ext.as_deref() {
            Some("pc2") => Ok(Output::Pc2),
            Some("mdd") => Ok(Output::Mdd),
            Some("obj") => Ok(Output::ObjFrames),
            _ => Err(Failure::BadInput(format!(
                "{}: decode writes a .pc2 or .mdd point cache, NAME.obj (one OBJ per frame: \
                 NAME_0000.obj, NAME_0001.obj, ...) or a directory (DIR/: frame_0000.obj, ...)",
                out.display()
            ))),
        }
    }
}

/// `NAME.obj` as the frame files `NAME_0000.obj`, ... (at least 4 digits,
/// more if the frame count needs them, so that the names sort).
fn obj_frame_paths(out: &Path, frames: usize) -> Vec<PathBuf> {
    let stem = out
        .file_stem()
        .map_or("frame".into(), |s| s.to_string_lossy().into_owned());
    let ext = out
        .extension()
        .map_or("obj".into(), |e| e.to_string_lossy().into_owned());
    let digits = frames.saturating_sub(1).to_string().len().max(4);
    (0..frames)
        .map(|f| out.with_file_name(format!("{stem}_{f:0digits$}.{ext}")))
        .collect()
}

#[derive(Args)]
pub struct DecodeArgs {
    /// The .dym file.
    input: PathBuf,
    /// Output: a .pc2 or .mdd point cache, NAME.obj for one OBJ per frame (NAME_0000.obj, NAME_0001.obj, ...),
    /// or a directory (ending in `/` or existing) for OBJ frames (frame_0000.obj, ...).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Also write the connectivity with frame 0 as an OBJ file (one `o NAME` per group).
    #[arg(long)]
    mesh: Option<PathBuf>,
    /// Print a JSON object instead of text.
    #[arg(long)]
    json: bool,
}

pub fn run(a: DecodeArgs) -> Result<(), Failure> {
    let start = Instant::now();
    if a.output.is_none() && a.mesh.is_none() {
        return Err(Failure::BadInput(
            "nothing to write: give -o out.pc2, -o dir/ or --mesh out.obj".into(),
        ));
    }
    let kind = a.output.as_deref().map(Output::of).transpose()?;
    let bytes = read_dym(&a.input)?;
    let stage = Stage::new(&format!("{}: decoding", a.input.display()));
    let decoded = decode_all(&bytes).map_err(|e| bad_file(&a.input, e))?;
    let time = decoded.time();
    let Decoded {
        info,
        triangles,
        positions,
        groups,
    } = decoded;
    stage.set("writing");
    let v = info.vertex_count as usize;
    let frames = info.frame_count as usize;
    let mut written = Vec::new();
    if let (Some(out), Some(kind)) = (&a.output, kind) {
        match kind {
            Output::Directory => io::sequence::write(out, v, frames, &positions, &triangles)
                .map_err(|e| write_failed(out, e))?,
            Output::Pc2 => {
                let start_frame = time.map_or(0.0, |t| (t.start * t.rate.fps()) as f32);
                io::pc2::write_from(out, v, frames, &positions, start_frame)
                    .map_err(|e| write_failed(out, e))?
            }
            Output::Mdd => io::mdd::write_timed(out, v, frames, &positions, time)
                .map_err(|e| write_failed(out, e))?,
            Output::ObjFrames => {
                let paths = obj_frame_paths(out, frames);
                for (path, frame) in paths.iter().zip(positions.chunks_exact((v * 3).max(1))) {
                    io::obj::write_grouped(path, frame, &triangles, &groups)
                        .map_err(|e| write_failed(path, e))?;
                }
                written.extend(paths);
            }
        }
        if !matches!(kind, Output::ObjFrames) {
            written.push(out.clone());
        }
    }
    if let Some(mesh) = &a.mesh {
        io::obj::write_grouped(mesh, &positions[..v * 3], &triangles, &groups)
            .map_err(|e| write_failed(mesh, e))?;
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
        let mut names: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
        if names.len() > 3 {
            let n = names.len();
            names = vec![format!("{} ... {} ({n} files)", names[0], names[n - 1])];
        }
        report!(
            "{}: {v} vertices, {frames} frames -> {} ({seconds:.2} s)",
            a.input.display(),
            names.join(", ")
        );
    }
    Ok(())
}
