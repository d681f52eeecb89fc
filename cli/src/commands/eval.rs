//! `dymesh eval`: a file against the original animation (bytes, bpfv, KG
//! error, STED, max error), with rate-distortion and per-frame plots.

use crate::args::{parse_clusters, InputArgs};
use crate::failure::{bad_file, read_dym, write_failed, Failure};
use crate::gltf_report::{clip_label, rate_text};
use crate::progress::{report, Stage};
use clap::Args;
use dymesh_cli::plot;
use dymesh_cli::sweep::rd_sweep;
use dymesh_encoder::io::gltf_import::Report;
use dymesh_encoder::metrics::{bpfv, frame_errors_percent, sted, ErrorAccumulator, StedParams};
use dymesh_encoder::{decode_all, io, ClusterCount, Decoded, FrameRate};
use serde_json::json;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct EvalArgs {
    /// The original animation's inputs (as for `encode`) followed by the .dym file.
    #[arg(required = true, num_args = 2..)]
    files: Vec<PathBuf>,
    /// Read a glTF original as `encode` did: give eval the `--animation` and `--fps` the file was encoded with.
    #[command(flatten)]
    input: InputArgs,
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

pub fn run(a: EvalArgs) -> Result<(), Failure> {
    let (dym, originals) = a.files.split_last().expect("clap requires two files");
    let stage = Stage::new("reading the original");
    let io::Loaded {
        animation: anim,
        gltf,
    } = io::load_input(originals, &a.input.import_options()?)?;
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
        return Err(Failure::BadInput(mismatch(
            dym,
            (info.vertex_count as usize, info.frame_count as usize),
            originals,
            (anim.vertex_count, anim.frame_count),
            gltf.as_ref(),
            &a.input,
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
        let stage = Stage::new("sweep");
        let points = rd_sweep(&anim, &a.sweep_kg, a.sweep_clusters, |kg| {
            stage.set(&format!("sweep: encoding at KG {kg} %"))
        })?;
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
            "kg_percent": report.kg_percent, "edge_error": report.edge_error, "sted": s, "mse": report.mse, "max_abs": report.max_abs,
            "sweep": sweep, "frame_errors": frame_errors, "plots": plots})
        );
    } else {
        report!(
            "{}: {} bytes, {:.4} bpfv, KG error {:.4} %, mean error {:.3e} edge lengths, STED {:.6}, max error {:.3e}, MSE {:.3e}",
            dym.display(),
            bytes.len(),
            rate,
            report.kg_percent,
            report.edge_error,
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

/// Why the .dym and the original differ in size, and, for a glTF original,
/// which `--animation` / `--fps` would read it as the file was encoded.
fn mismatch(
    dym: &Path,
    (v, f): (usize, usize),
    originals: &[PathBuf],
    (ov, of): (usize, usize),
    gltf: Option<&Report>,
    input: &InputArgs,
) -> String {
    let names: Vec<String> = originals.iter().map(|p| p.display().to_string()).collect();
    let mut m = format!(
        "{} has {v} vertices x {f} frames, but {} {}gives {ov} x {of}",
        dym.display(),
        names.join(" + "),
        if input.given().is_empty() {
            String::new()
        } else {
            format!("read with {} ", input.given())
        }
    );
    let Some(r) = gltf else {
        return m;
    };
    m.push_str(&format!(
        " (animation {} at {})",
        clip_label(&r.clip),
        rate_text(r.rate)
    ));
    if v != ov {
        return m;
    }
    // Which clip at its own rate, or at a common rate, gives f frames.
    let mut hints: Vec<String> = vec![];
    for c in &r.clips {
        let Some((own, _)) = c.sampling(None) else {
            continue;
        };
        let common = [24.0, 25.0, 30.0, 50.0, 60.0].map(FrameRate::from_fps);
        for rate in std::iter::once(Some(own)).chain(common).flatten() {
            if c.frames_at(rate) != f as f64 {
                continue;
            }
            let mut h = format!("--animation {}", c.index);
            if rate != own {
                h.push_str(&format!(" --fps {}", rate.fps()));
            }
            if !hints.contains(&h) {
                hints.push(h);
            }
        }
    }
    hints.truncate(3);
    if hints.is_empty() {
        m.push_str("; give eval the --animation and --fps the file was encoded with");
    } else {
        m.push_str(&format!(
            "; {f} frames is what {} give{}: eval takes encode's --animation and --fps",
            hints.join(" or "),
            if hints.len() == 1 { "s" } else { "" }
        ));
    }
    m
}
