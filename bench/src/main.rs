//! `dymesh-bench`: dymesh against its peers on the corpus, and a scaling study.
//!
//! ```text
//! cargo run --release -p dymesh-bench -- peers [--json] [--out FILE.json] [--repeats N] [--kg P] [--save-dir DIR]
//! cargo run --release -p dymesh-bench -- scaling [--json] [--out FILE.json] [--clusters 1|auto|both] [--repeats N] [--budget-s S]
//! cargo run --release -p dymesh-bench -- scaling --sizes VxF[,VxF...] [--dir DIR] [--clusters 1|auto|both] [--json] [--out FILE.json]
//! ```
//!
//! With `--sizes`, each point's animation is written to a PC2 file in
//! `DIR` (default: the system's temporary directory) a frame at a time,
//! encoded by the streaming encoder reading it by frame range (as `dymesh
//! encode MESH.obj ANIM.pc2` does), and deleted.

use dymesh_bench::{
    best_of, corpus_files, data_dir, log_log_slope, meshopt_encode, meshopt_zstd_encode,
    peak_rss_bytes, peer_decode, process_cpu_seconds, reset_peak_rss, zstd_encode, PeerData,
    Quantised, Scratch,
};
use dymesh_cli::bench::bench_file;
use dymesh_cli::synth::{generate, SynthParams};
use dymesh_encoder::metrics::{bpfv, kg_error};
use dymesh_encoder::{decode_all, encode, encode_timed, ClusterCount, Options, Target};
use dymesh_encoder::{io, Animation};
use serde::Serialize;
use serde_json::json;
use std::process::ExitCode;
use std::time::Instant;

const ZSTD_LEVEL: i32 = 19;

fn usage() -> ExitCode {
    eprintln!(
        "usage: dymesh-bench peers [--json] [--out FILE.json] [--repeats N] [--kg P] [--save-dir DIR]\n       \
         dymesh-bench scaling [--json] [--out FILE.json] [--clusters 1|auto|both] [--repeats N] [--budget-s S] [--memory-gb G]\n       \
         dymesh-bench scaling --sizes VxF[,VxF...] [--dir DIR] [--clusters 1|auto|both] [--json] [--out FILE.json]"
    );
    ExitCode::from(2)
}

struct Flags {
    json: bool,
    clusters: String,
    out: Option<std::path::PathBuf>,
    save_dir: Option<std::path::PathBuf>,
    repeats: usize,
    kg: f64,
    budget_s: f64,
    /// Peak memory (GB) a scaling point may be predicted to need.
    memory_gb: f64,
    /// Streamed scaling points (vertices about, frames).
    sizes: Vec<(usize, usize)>,
    /// Where the streamed points' PC2 files are written.
    dir: Option<std::path::PathBuf>,
}

/// `V x F` pairs: `10000x1000,30000x800`.
fn parse_sizes(s: &str) -> Option<Vec<(usize, usize)>> {
    s.split(',')
        .map(|p| {
            let (v, f) = p.split_once('x')?;
            Some((v.trim().parse().ok()?, f.trim().parse().ok()?))
        })
        .collect()
}

fn parse_flags(args: &[String]) -> Option<Flags> {
    let mut f = Flags {
        json: false,
        clusters: "1".into(),
        out: None,
        save_dir: None,
        repeats: 10,
        kg: 0.1,
        budget_s: 120.0,
        memory_gb: 8.0,
        sizes: Vec::new(),
        dir: None,
    };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--json" => f.json = true,
            "--clusters" => f.clusters = it.next()?.clone(),
            "--out" => f.out = Some(it.next()?.into()),
            "--save-dir" => f.save_dir = Some(it.next()?.into()),
            "--repeats" => f.repeats = it.next()?.parse().ok()?,
            "--kg" => f.kg = it.next()?.parse().ok()?,
            "--budget-s" => f.budget_s = it.next()?.parse().ok()?,
            "--memory-gb" => f.memory_gb = it.next()?.parse().ok()?,
            "--sizes" => f.sizes = parse_sizes(it.next()?)?,
            "--dir" => f.dir = Some(it.next()?.into()),
            _ => return None,
        }
    }
    Some(f)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some((cmd, rest)) = args.split_first() else {
        return usage();
    };
    let Some(flags) = parse_flags(rest) else {
        return usage();
    };
    match cmd.as_str() {
        "peers" => peers(&flags),
        "scaling" if !flags.sizes.is_empty() => streamed_scaling(&flags),
        "scaling" => scaling(&flags),
        _ => usage(),
    }
}

/// Prints `doc` with `--json`, writes it to `--out`; false if writing failed.
fn emit_json(flags: &Flags, doc: &serde_json::Value) -> bool {
    let text = serde_json::to_string_pretty(doc).expect("serialisable");
    if flags.json {
        println!("{text}");
    }
    if let Some(path) = &flags.out {
        if let Err(e) = std::fs::write(path, text + "\n") {
            eprintln!("{}: {e}", path.display());
            return false;
        }
    }
    true
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "?".into())
}

/// One row of the peer table.
#[derive(Serialize)]
struct Row {
    sequence: String,
    codec: String,
    bytes: usize,
    bpfv: f64,
    kg_percent: f64,
    encode_s: f64,
    /// All frames to f32, single thread, best of `repeats`.
    decode_ms: f64,
    decode_mvf_per_s: f64,
    decode_gb_per_s: f64,
    /// All frames to the codec's own integers (peers only; dymesh: same as decode).
    codec_only_mvf_per_s: f64,
    /// dymesh bytes / this codec's bytes.
    size_ratio_dymesh_over_peer: f64,
    /// dymesh decode_mvf_per_s / this codec's.
    speed_ratio_dymesh_over_peer: f64,
}

fn peers(flags: &Flags) -> ExitCode {
    let mut rows = Vec::new();
    let mut extra = Vec::new();
    let load_before = load_average();
    for name in ["chicken", "horse-gallop"] {
        let Some(files) = corpus_files(name) else {
            eprintln!(
                "skipping {name}: {}/{name}.{{obj,pc2}} not found",
                data_dir().display()
            );
            continue;
        };
        let anim = match io::load_animation(&files) {
            Ok(a) => a,
            Err(e) => {
                eprintln!("{name}: {e}");
                return ExitCode::FAILURE;
            }
        };
        eprintln!(
            "{name}: {} vertices, {} frames; encoding with dymesh --kg {} ...",
            anim.vertex_count, anim.frame_count, flags.kg
        );
        let opts = Options {
            target: Target::Kg(flags.kg),
            ..Options::default()
        };
        let t = Instant::now();
        let (enc, stages) = match encode_timed(&anim, &opts) {
            Ok(e) => e,
            Err(e) => {
                eprintln!("{name}: encode: {e}");
                return ExitCode::FAILURE;
            }
        };
        let dymesh_encode_s = t.elapsed().as_secs_f64();
        if let Some(dir) = &flags.save_dir {
            let path = dir.join(format!("{name}.dym"));
            if let Err(e) =
                std::fs::create_dir_all(dir).and_then(|_| std::fs::write(&path, &enc.bytes))
            {
                eprintln!("{}: {e}", path.display());
                return ExitCode::FAILURE;
            }
        }
        let decoded = decode_all(&enc.bytes).expect("own output decodes");
        let dymesh_kg = kg_error(&anim, &decoded.positions);
        drop(decoded);
        let report = bench_file(&enc.bytes, flags.repeats).expect("own output decodes");
        let (v, f) = (anim.vertex_count, anim.frame_count);
        let dy = Row {
            sequence: name.into(),
            codec: format!("dymesh --kg {}", flags.kg),
            bytes: enc.bytes.len(),
            bpfv: bpfv(enc.bytes.len(), v, f),
            kg_percent: dymesh_kg,
            encode_s: dymesh_encode_s,
            decode_ms: report.decode_all_ms,
            decode_mvf_per_s: report.decode_mvf_per_s,
            decode_gb_per_s: report.decode_gb_per_s,
            codec_only_mvf_per_s: report.decode_mvf_per_s,
            size_ratio_dymesh_over_peer: 1.0,
            speed_ratio_dymesh_over_peer: 1.0,
        };
        let (dy_bytes, dy_speed) = (dy.bytes as f64, dy.decode_mvf_per_s);
        rows.push(dy);
        // VmHWM so far: the encoder's peak plus what the process held before.
        let peak = dymesh_cli::bench::peak_memory_bytes();
        extra.push(json!({
            "sequence": name,
            "dymesh_bench": report,
            "dymesh_encode_s": dymesh_encode_s,
            "dymesh_encode_stages": stages,
            "process_peak_memory_bytes": peak,
        }));

        // The peers: 16 bits per axis, and meshopt also at the coarsest grid
        // whose KG error is still at least dymesh's (equal or larger error).
        // The practical peer, as glTF users run it (meshopt on frame deltas,
        // then zstd -19), at the coarsest grid whose KG error is at most
        // dymesh's (equal or smaller error).
        let grid_kg = |b: u32| kg_error(&anim, &Quantised::new(&anim, b).dequantised());
        let mut grids = vec![16u32];
        if let Some(b) = (8..16u32).rev().find(|&b| grid_kg(b) >= dymesh_kg) {
            grids.push(b);
        }
        let practical =
            Quantised::coarsest_within(&anim, dymesh_kg, |q| kg_error(&anim, &q.dequantised()));
        let mut grids: Vec<(String, Quantised)> = grids
            .into_iter()
            .map(|b| (format!("{b}-bit"), Quantised::new(&anim, b)))
            .collect();
        if let Some(q) = practical {
            grids.push((format!("step {:.3e} ({} bits)", q.step[0], q.bits), q));
        }
        for (grid, q) in &grids {
            let practical = !grid.ends_with("-bit");
            let kg = kg_error(&anim, &q.dequantised());
            let mut codecs: Vec<(String, Box<dyn Fn() -> PeerData>)> = Vec::new();
            if practical {
                codecs.push((
                    format!("meshopt+zstd -{ZSTD_LEVEL} delta, {grid}"),
                    Box::new(|| meshopt_zstd_encode(q, ZSTD_LEVEL)),
                ));
            } else {
                codecs.push((
                    format!("meshopt {grid} plain"),
                    Box::new(|| meshopt_encode(q, false)),
                ));
                codecs.push((
                    format!("meshopt {grid} delta"),
                    Box::new(|| meshopt_encode(q, true)),
                ));
            }
            if q.bits == 16 && !practical {
                codecs.push((
                    format!("zstd -{ZSTD_LEVEL} {grid} delta"),
                    Box::new(|| zstd_encode(q, ZSTD_LEVEL)),
                ));
            }
            for (label, encode) in codecs {
                eprintln!("{name}: {label} ...");
                let t = Instant::now();
                let data = encode();
                let encode_s = t.elapsed().as_secs_f64();
                let mut out = vec![0f32; v * f * 3];
                let mut scratch = Scratch::default();
                peer_decode(q, &data, &mut scratch, Some(&mut out));
                let decoded_kg = kg_error(&anim, &out);
                debug_assert!((decoded_kg - kg).abs() < 1e-9);
                let full = best_of(flags.repeats, || {
                    peer_decode(q, &data, &mut scratch, Some(&mut out))
                });
                let codec_only =
                    best_of(flags.repeats, || peer_decode(q, &data, &mut scratch, None));
                let vf = (v * f) as f64;
                let mvf = vf / full.as_secs_f64() / 1e6;
                rows.push(Row {
                    sequence: name.into(),
                    codec: label,
                    bytes: data.bytes(),
                    bpfv: bpfv(data.bytes(), v, f),
                    kg_percent: decoded_kg,
                    encode_s,
                    decode_ms: full.as_secs_f64() * 1e3,
                    decode_mvf_per_s: mvf,
                    decode_gb_per_s: 12.0 * vf / full.as_secs_f64() / 1e9,
                    codec_only_mvf_per_s: vf / codec_only.as_secs_f64() / 1e6,
                    size_ratio_dymesh_over_peer: dy_bytes / data.bytes() as f64,
                    speed_ratio_dymesh_over_peer: dy_speed / mvf,
                });
            }
        }
    }
    let load_after = load_average();
    let doc = json!({
        "command": "peers",
        "repeats": flags.repeats,
        "load_average_before": load_before,
        "load_average_after": load_after,
        "rows": rows,
        "dymesh": extra,
    });
    if !emit_json(flags, &doc) {
        return ExitCode::FAILURE;
    }
    if !flags.json {
        println!(
            "load average before {load_before}, after {load_after}; best of {} runs, one thread\n",
            flags.repeats
        );
        println!("| sequence | codec | bytes | bpfv | KG % | encode s | decode ms | M vf/s (f32 out) | GB/s f32 | M vf/s codec only | dymesh/peer bytes | dymesh/peer speed |");
        println!("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
        for r in &rows {
            println!(
                "| {} | {} | {} | {:.4} | {:.4} | {:.2} | {:.3} | {:.1} | {:.3} | {:.1} | {:.3} | {:.2} |",
                r.sequence,
                r.codec,
                r.bytes,
                r.bpfv,
                r.kg_percent,
                r.encode_s,
                r.decode_ms,
                r.decode_mvf_per_s,
                r.decode_gb_per_s,
                r.codec_only_mvf_per_s,
                r.size_ratio_dymesh_over_peer,
                r.speed_ratio_dymesh_over_peer
            );
        }
        for r in rows.iter().filter(|r| r.codec.starts_with("meshopt+zstd")) {
            println!(
                "\n{}: {} (KG {:.4} %): {} bytes, {:.1} x dymesh's",
                r.sequence,
                r.codec,
                r.kg_percent,
                r.bytes,
                1.0 / r.size_ratio_dymesh_over_peer
            );
        }
        for e in &extra {
            let st = &e["dymesh_encode_stages"];
            let sec = |k: &str| st[k].as_f64().unwrap_or(0.0);
            println!(
                "\n{}: dymesh encode {:.2} s: global PCA {:.2}, clustering {:.2}, cluster PCA {:.2}, rate search {:.2} (building {:.2}, decoding {:.2} over threads), connectivity {:.3}; process peak memory {} MB",
                e["sequence"].as_str().unwrap_or("?"),
                e["dymesh_encode_s"].as_f64().unwrap_or(0.0),
                sec("global_pca"),
                sec("clustering"),
                sec("cluster_pca"),
                sec("rate_search"),
                sec("entropy_coding"),
                sec("decoding"),
                sec("connectivity"),
                e["process_peak_memory_bytes"].as_u64().unwrap_or(0) >> 20
            );
            if let Ok(r) = serde_json::from_value::<serde_json::Value>(e["dymesh_bench"].clone()) {
                println!(
                    "\n{}: dymesh setup {:.3} ms ({:.1} MB/s), random frame {:.2} us median vs {:.2} us average (ratio {:.2}), decoder memory {} bytes ({:.2} x (file + one frame))",
                    e["sequence"].as_str().unwrap_or("?"),
                    r["setup_ms"].as_f64().unwrap_or(0.0),
                    r["setup_mb_per_s"].as_f64().unwrap_or(0.0),
                    r["frame_decode_us"].as_f64().unwrap_or(0.0),
                    r["frame_average_us"].as_f64().unwrap_or(0.0),
                    r["frame_latency_ratio"].as_f64().unwrap_or(0.0),
                    r["decoder_memory_bytes"].as_u64().unwrap_or(0),
                    r["memory_ratio"].as_f64().unwrap_or(0.0),
                );
            }
        }
    }
    ExitCode::SUCCESS
}

/// One point of the scaling study.
#[derive(Serialize)]
struct Point {
    clusters: String,
    vertices: usize,
    frames: usize,
    vertex_frames: usize,
    bytes: usize,
    bpfv: f64,
    kg_percent: f64,
    basis_sizes: Vec<usize>,
    encode_s: f64,
    encoder_peak_rss_bytes: Option<u64>,
    setup_ms: f64,
    decode_all_ms: f64,
    decode_mvf_per_s: f64,
    frame_decode_us: f64,
    decoder_memory_bytes: usize,
}

/// A skipped point and why.
#[derive(Serialize)]
struct Skipped {
    clusters: String,
    vertices: usize,
    frames: usize,
    reason: String,
}

/// The cluster counts `--clusters` asks the scaling study for (`1`,
/// `auto` or `both`), each with its name; `None` for anything else.
fn cluster_modes(flags: &Flags) -> Option<Vec<(&'static str, ClusterCount)>> {
    match flags.clusters.as_str() {
        "1" => Some(vec![("1", ClusterCount::Fixed(1))]),
        "auto" => Some(vec![("auto", ClusterCount::Auto)]),
        "both" => Some(vec![
            ("1", ClusterCount::Fixed(1)),
            ("auto", ClusterCount::Auto),
        ]),
        _ => None,
    }
}

fn scaling(flags: &Flags) -> ExitCode {
    let load_before = load_average();
    let Some(modes) = cluster_modes(flags) else {
        return usage();
    };
    let mut sizes: Vec<(usize, usize)> = [1_000, 10_000, 100_000]
        .iter()
        .flat_map(|&v| [100, 1000].map(|f| (v, f)))
        .collect();
    sizes.sort_by_key(|&(v, f)| v * f);
    let memory_limit = (flags.memory_gb * (1u64 << 30) as f64) as u64;
    let mut points = Vec::new();
    let mut skipped = Vec::new();
    for (mode, clusters) in modes {
        let mut done: Vec<(f64, f64, f64, usize)> = Vec::new(); // (V x F, encode s, peak rss, F)
        for &(v_target, f) in &sizes {
            let p = SynthParams::with_size(v_target, f);
            let vf = ((p.around * p.along + 8) * f) as f64;
            // Predict from the nearest measured point (same F and the
            // largest V, else the largest V x F) with the slope seen so far,
            // at least linear.
            let base = done.iter().rfind(|d| d.3 == f).or(done.last()).copied();
            if let Some((vf0, s0, m0, _)) = base {
                let slope = log_log_slope(&done.iter().map(|d| (d.0, d.1)).collect::<Vec<_>>())
                    .unwrap_or(1.0)
                    .max(1.0);
                let predicted_s = s0 * (vf / vf0).powf(slope);
                let predicted_mem = m0 * vf / vf0;
                if predicted_s > flags.budget_s || predicted_mem > memory_limit as f64 {
                    let reason = format!(
                        "predicted encode {predicted_s:.0} s, peak memory {:.1} GB (limits {:.0} s, {} GB)",
                        predicted_mem / 1e9,
                        flags.budget_s,
                        flags.memory_gb
                    );
                    eprintln!("skipping clusters {mode}, V ~ {v_target}, F = {f}: {reason}");
                    skipped.push(Skipped {
                        clusters: mode.into(),
                        vertices: v_target,
                        frames: f,
                        reason,
                    });
                    continue;
                }
            }
            eprintln!("clusters {mode}, V ~ {v_target}, F = {f} ...");
            reset_peak_rss();
            let anim: Animation = generate(&p);
            let opts = Options {
                clusters,
                ..Options::default()
            };
            let t = Instant::now();
            let enc = match encode(&anim, &opts) {
                Ok(e) => e,
                Err(e) => {
                    eprintln!("encode failed: {e}");
                    return ExitCode::FAILURE;
                }
            };
            let encode_s = t.elapsed().as_secs_f64();
            let rss = peak_rss_bytes();
            let report = bench_file(&enc.bytes, flags.repeats).expect("own output decodes");
            let vertices = anim.vertex_count;
            done.push(((vertices * f) as f64, encode_s, rss.unwrap_or(0) as f64, f));
            points.push(Point {
                clusters: mode.into(),
                vertices,
                frames: f,
                vertex_frames: vertices * f,
                bytes: enc.bytes.len(),
                bpfv: bpfv(enc.bytes.len(), vertices, f),
                kg_percent: enc.kg,
                basis_sizes: enc.basis_sizes.clone(),
                encode_s,
                encoder_peak_rss_bytes: rss,
                setup_ms: report.setup_ms,
                decode_all_ms: report.decode_all_ms,
                decode_mvf_per_s: report.decode_mvf_per_s,
                frame_decode_us: report.frame_decode_us,
                decoder_memory_bytes: report.decoder_memory_bytes,
            });
        }
    }
    let load_after = load_average();
    let slope = |mode: &str, y: fn(&Point) -> f64| {
        log_log_slope(
            &points
                .iter()
                .filter(|p| p.clusters == mode)
                .map(|p| (p.vertex_frames as f64, y(p)))
                .collect::<Vec<_>>(),
        )
    };
    let mut slopes = Vec::new();
    for mode in ["1", "auto"] {
        if points.iter().any(|p| p.clusters == mode) {
            slopes.push(json!({
                "clusters": mode,
                "encode_s": slope(mode, |p| p.encode_s),
                "encoder_peak_rss_bytes": slope(mode, |p| p.encoder_peak_rss_bytes.unwrap_or(0) as f64),
                "setup_ms": slope(mode, |p| p.setup_ms),
                "decode_all_ms": slope(mode, |p| p.decode_all_ms),
                "decoder_memory_bytes": slope(mode, |p| p.decoder_memory_bytes as f64),
            }));
        }
    }
    // Encode-time slopes along one axis: against V at each F, against F at each V.
    let mut axis_slopes = Vec::new();
    for mode in ["1", "auto"] {
        let pts: Vec<&Point> = points.iter().filter(|p| p.clusters == mode).collect();
        for f in [100usize, 1000] {
            let xy: Vec<(f64, f64)> = pts
                .iter()
                .filter(|p| p.frames == f)
                .map(|p| (p.vertices as f64, p.encode_s))
                .collect();
            if let Some(s) = log_log_slope(&xy) {
                axis_slopes
                    .push(json!({"clusters": mode, "against": "V", "frames": f, "encode_s": s}));
            }
        }
        for v in [1_000usize, 10_000, 100_000] {
            let xy: Vec<(f64, f64)> = pts
                .iter()
                .filter(|p| p.vertices.abs_diff(v) * 10 < v)
                .map(|p| (p.frames as f64, p.encode_s))
                .collect();
            if let Some(s) = log_log_slope(&xy) {
                axis_slopes.push(
                    json!({"clusters": mode, "against": "F", "vertices_about": v, "encode_s": s}),
                );
            }
        }
    }
    let doc = json!({
        "command": "scaling",
        "encode_slopes_along_one_axis": axis_slopes,
        "repeats": flags.repeats,
        "load_average_before": load_before,
        "load_average_after": load_after,
        "points": points,
        "skipped": skipped,
        "log_log_slopes_against_vertex_frames": slopes,
    });
    if !emit_json(flags, &doc) {
        return ExitCode::FAILURE;
    }
    if !flags.json {
        println!("load average before {load_before}, after {load_after}; encoder on all cores, decoder one thread, best of {}\n", flags.repeats);
        println!("| clusters | V | F | V x F | bytes | bpfv | KG % | basis | encode s | encoder peak RSS MB | setup ms | decode all ms | M vf/s | frame us | decoder memory bytes |");
        println!("|---|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|");
        for p in &points {
            let basis = if p.basis_sizes.len() <= 4 {
                p.basis_sizes
                    .iter()
                    .map(|b| b.to_string())
                    .collect::<Vec<_>>()
                    .join(",")
            } else {
                format!(
                    "{} clusters, max {}",
                    p.basis_sizes.len(),
                    p.basis_sizes.iter().max().unwrap_or(&0)
                )
            };
            println!(
                "| {} | {} | {} | {} | {} | {:.4} | {:.4} | {} | {:.2} | {:.0} | {:.3} | {:.3} | {:.1} | {:.2} | {} |",
                p.clusters,
                p.vertices,
                p.frames,
                p.vertex_frames,
                p.bytes,
                p.bpfv,
                p.kg_percent,
                basis,
                p.encode_s,
                p.encoder_peak_rss_bytes.unwrap_or(0) as f64 / 1e6,
                p.setup_ms,
                p.decode_all_ms,
                p.decode_mvf_per_s,
                p.frame_decode_us,
                p.decoder_memory_bytes
            );
        }
        for s in &skipped {
            println!(
                "\nskipped: clusters {}, V ~ {}, F = {}: {}",
                s.clusters, s.vertices, s.frames, s.reason
            );
        }
        println!("\nlog-log slopes against V x F:");
        for s in &slopes {
            let f = |k: &str| {
                s[k].as_f64()
                    .map(|x| format!("{x:.2}"))
                    .unwrap_or_else(|| "-".into())
            };
            println!(
                "- clusters {}: encode time {}, encoder peak RSS {}, setup {}, all-frame decode {}, decoder memory {}",
                s["clusters"].as_str().unwrap_or("?"),
                f("encode_s"),
                f("encoder_peak_rss_bytes"),
                f("setup_ms"),
                f("decode_all_ms"),
                f("decoder_memory_bytes")
            );
        }
        for a in &axis_slopes {
            println!(
                "- clusters {}: encode time against {} ({}): {:.2}",
                a["clusters"].as_str().unwrap_or("?"),
                a["against"].as_str().unwrap_or("?"),
                if a["against"] == "V" {
                    format!("F = {}", a["frames"])
                } else {
                    format!("V ~ {}", a["vertices_about"])
                },
                a["encode_s"].as_f64().unwrap_or(0.0)
            );
        }
    }
    ExitCode::SUCCESS
}

/// One streamed point of the scaling study.
#[derive(Serialize)]
struct StreamedPoint {
    clusters: String,
    vertices: usize,
    frames: usize,
    vertex_frames: usize,
    pc2_bytes: u64,
    generate_s: f64,
    bytes: usize,
    bpfv: f64,
    kg_percent: f64,
    segments: usize,
    segment_frames: usize,
    most_clusters: usize,
    encode_s: f64,
    encode_cpu_s: Option<f64>,
    encoder_peak_rss_bytes: Option<u64>,
    decoder_memory_bytes: usize,
    one_frame_decode_ms: f64,
}

/// Writes the synthetic animation `p` as a PC2 file at `path`, a frame at
/// a time (never the whole animation in memory); gives the file's length.
fn write_pc2_streaming(p: &SynthParams, path: &std::path::Path) -> std::io::Result<u64> {
    use std::io::Write;
    let v = dymesh_cli::synth::vertex_count(p);
    let mut w = std::io::BufWriter::with_capacity(1 << 20, std::fs::File::create(path)?);
    let too_many = || std::io::Error::other("too many vertices or frames for PC2");
    w.write_all(io::pc2::MAGIC)?;
    w.write_all(&io::pc2::VERSION.to_le_bytes())?;
    w.write_all(&i32::try_from(v).map_err(|_| too_many())?.to_le_bytes())?;
    w.write_all(&0f32.to_le_bytes())?;
    w.write_all(&1f32.to_le_bytes())?;
    w.write_all(
        &i32::try_from(p.frames)
            .map_err(|_| too_many())?
            .to_le_bytes(),
    )?;
    let mut frame = Vec::with_capacity(3 * v);
    let mut bytes = Vec::with_capacity(12 * v);
    for f in 0..p.frames {
        frame.clear();
        dymesh_cli::synth::frame(p, f, &mut frame);
        bytes.clear();
        bytes.extend(frame.iter().flat_map(|x| x.to_le_bytes()));
        w.write_all(&bytes)?;
    }
    w.flush()?;
    Ok(std::fs::metadata(path)?.len())
}

/// `scaling --sizes`: each point generated on disk, streamed, deleted.
fn streamed_scaling(flags: &Flags) -> ExitCode {
    use dymesh_encoder::{encode_source, Shape};
    let load_before = load_average();
    let Some(modes) = cluster_modes(flags) else {
        return usage();
    };
    let dir = flags.dir.clone().unwrap_or_else(std::env::temp_dir);
    if let Err(e) = std::fs::create_dir_all(&dir) {
        eprintln!(
            "{}: cannot create the directory for the generated point caches: {e}",
            dir.display()
        );
        return ExitCode::FAILURE;
    }
    let mut points = Vec::new();
    for (mode, clusters) in modes {
        for &(v_target, f) in &flags.sizes {
            let p = SynthParams::with_size(v_target, f);
            let path = dir.join(format!(
                "dymesh-scaling-{v_target}x{f}-{}.pc2",
                std::process::id()
            ));
            eprintln!(
                "clusters {mode}, V ~ {v_target}, F = {f}: writing {} ...",
                path.display()
            );
            let t = Instant::now();
            let written = write_pc2_streaming(&p, &path);
            let generate_s = t.elapsed().as_secs_f64();
            let result = written
                .map_err(|e| format!("cannot write {}: {e}", path.display()))
                .and_then(|pc2_bytes| {
                    let cache = io::pc2::open(&path).map_err(|e| e.to_string())?;
                    let anim_shape = Animation {
                        vertex_count: dymesh_cli::synth::vertex_count(&p),
                        triangles: dymesh_cli::synth::triangles(&p),
                        ..Default::default()
                    };
                    let opts = Options {
                        clusters,
                        ..Options::default()
                    };
                    eprintln!("  {pc2_bytes} bytes in {generate_s:.1} s; encoding ...");
                    reset_peak_rss();
                    let cpu_before = process_cpu_seconds();
                    let t = Instant::now();
                    let (enc, _) = encode_source(Shape::of(&anim_shape), &cache, &opts)
                        .map_err(|e| e.to_string())?;
                    let encode_s = t.elapsed().as_secs_f64();
                    let encode_cpu_s = cpu_before.zip(process_cpu_seconds()).map(|(a, b)| b - a);
                    let rss = peak_rss_bytes();
                    let info =
                        dymesh_decoder::Info::parse(&enc.bytes).map_err(|e| e.to_string())?;
                    let mut work = vec![0i32; info.work_words()];
                    let mut dec = dymesh_decoder::Decoder::new(&enc.bytes, &mut work)
                        .map_err(|e| e.to_string())?;
                    let mut out = vec![[0f32; 3]; info.vertex_count as usize];
                    let last = info.frame_count - 1;
                    let t = Instant::now();
                    dec.seek(last).map_err(|e| e.to_string())?;
                    dec.decode_frame_f32(last, &mut out)
                        .map_err(|e| e.to_string())?;
                    let one_frame_decode_ms = t.elapsed().as_secs_f64() * 1e3;
                    let vertices = anim_shape.vertex_count;
                    Ok(StreamedPoint {
                        clusters: mode.into(),
                        vertices,
                        frames: f,
                        vertex_frames: vertices * f,
                        pc2_bytes,
                        generate_s,
                        bytes: enc.bytes.len(),
                        bpfv: bpfv(enc.bytes.len(), vertices, f),
                        kg_percent: enc.kg,
                        segments: enc.segments.len(),
                        segment_frames: enc.segment_frames.iter().copied().max().unwrap_or(0),
                        most_clusters: enc.clusters(),
                        encode_s,
                        encode_cpu_s,
                        encoder_peak_rss_bytes: rss,
                        decoder_memory_bytes: info.work_bytes(),
                        one_frame_decode_ms,
                    })
                });
            let removed = std::fs::remove_file(&path);
            let point = match result {
                Ok(pt) => pt,
                Err(e) => {
                    eprintln!("V ~ {v_target}, F = {f}: {e}");
                    return ExitCode::FAILURE;
                }
            };
            if let Err(e) = removed {
                eprintln!("{}: cannot delete: {e}", path.display());
                return ExitCode::FAILURE;
            }
            eprintln!(
                "  {} bytes, KG {:.4} %, {:.1} s ({:.1} s CPU), peak RSS {:.0} MB ({} deleted)",
                point.bytes,
                point.kg_percent,
                point.encode_s,
                point.encode_cpu_s.unwrap_or(f64::NAN),
                point.encoder_peak_rss_bytes.unwrap_or(0) as f64 / 1e6,
                path.display()
            );
            points.push(point);
        }
    }
    let load_after = load_average();
    let doc = json!({
        "command": "scaling --sizes",
        "load_average_before": load_before,
        "load_average_after": load_after,
        "threads": std::thread::available_parallelism().map_or(1, |n| n.get()),
        "points": points,
    });
    if !emit_json(flags, &doc) {
        return ExitCode::FAILURE;
    }
    if !flags.json {
        println!("load average before {load_before}, after {load_after}; encoder on {} threads, streamed from a PC2 file\n", std::thread::available_parallelism().map_or(1, |n| n.get()));
        println!("| clusters | V | F | PC2 MB | bytes | bpfv | KG % | segments x frames | most clusters | encode s | encode CPU s | encoder peak RSS MB | decoder memory bytes | one frame ms |");
        println!("|---|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|");
        for p in &points {
            println!(
                "| {} | {} | {} | {:.0} | {} | {:.4} | {:.4} | {} x {} | {} | {:.1} | {:.1} | {:.0} | {} | {:.2} |",
                p.clusters,
                p.vertices,
                p.frames,
                p.pc2_bytes as f64 / 1e6,
                p.bytes,
                p.bpfv,
                p.kg_percent,
                p.segments,
                p.segment_frames,
                p.most_clusters,
                p.encode_s,
                p.encode_cpu_s.unwrap_or(f64::NAN),
                p.encoder_peak_rss_bytes.unwrap_or(0) as f64 / 1e6,
                p.decoder_memory_bytes,
                p.one_frame_decode_ms
            );
        }
    }
    ExitCode::SUCCESS
}
