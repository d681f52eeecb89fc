//! Decoder speed and memory of one .dym file, as `dymesh bench` reports them.
//!
//! Every figure is taken on one thread (the decoder is single-threaded; a
//! player that wants more decodes frames on several threads itself):
//!
//! - setup: [`Decoder::new`] (header, chunk CRCs, connectivity, permutation,
//!   basis, means, coefficients), best of `repeats`;
//! - all frames: [`Decoder::decode_frame_f32`] of every frame into one
//!   frame-major buffer, best of `repeats`;
//! - one random frame: a fixed pseudo-random sequence of frames, each timed on
//!   its own, median; compared with the per-frame average of the all-frame run.
//!
//! Timings are wall-clock (`std::time::Instant`); they mean something only on
//! a quiet machine.

use dymesh_decoder::{Decoder, Error, Info};
use serde::Serialize;
use std::fmt::Write as _;
use std::hint::black_box;
use std::time::{Duration, Instant};

/// What [`bench_file`] measured.
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    /// Size of the .dym file.
    pub file_bytes: usize,
    /// Vertices per frame.
    pub vertices: u32,
    /// Triangles.
    pub triangles: u32,
    /// Frames.
    pub frames: u32,
    /// Clusters.
    pub clusters: u32,
    /// Runs of each measurement (the best, or for latency the median, is reported).
    pub repeats: usize,
    /// Best `Decoder::new` time, milliseconds.
    pub setup_ms: f64,
    /// File bytes per second of setup, MB/s (10^6 bytes).
    pub setup_mb_per_s: f64,
    /// Best time to decode all frames to `f32`, milliseconds.
    pub decode_all_ms: f64,
    /// Million vertex-frames per second of the all-frame decode.
    pub decode_mvf_per_s: f64,
    /// GB/s (10^9 bytes) of `f32` output (12 bytes per vertex-frame).
    pub decode_gb_per_s: f64,
    /// Per-frame average of the best all-frame decode, microseconds.
    pub frame_average_us: f64,
    /// Median latency of decoding one random frame, microseconds.
    pub frame_decode_us: f64,
    /// Largest latency of the random frames, microseconds.
    pub frame_decode_max_us: f64,
    /// Random frames timed.
    pub frame_samples: usize,
    /// `frame_decode_us / frame_average_us`.
    pub frame_latency_ratio: f64,
    /// Working memory the decoder needs (`Info::work_bytes`).
    pub decoder_memory_bytes: usize,
    /// One frame of `f32` output (12 x vertices).
    pub frame_output_bytes: usize,
    /// `decoder_memory_bytes / (file_bytes + frame_output_bytes)`.
    pub memory_ratio: f64,
}

/// Measures the decoder on `bytes` (a .dym file), `repeats` runs of each
/// measurement (at least 1). Fails if the file does not decode.
pub fn bench_file(bytes: &[u8], repeats: usize) -> Result<BenchReport, Error> {
    let repeats = repeats.max(1);
    let info = Info::parse(bytes)?;
    let mut work = vec![0i32; info.work_words()];
    let (v, f) = (info.vertex_count as usize, info.frame_count as usize);

    let mut setup = Duration::MAX;
    for _ in 0..repeats {
        let t = Instant::now();
        let dec = Decoder::new(black_box(bytes), &mut work)?;
        let dt = t.elapsed();
        black_box(&dec);
        setup = setup.min(dt);
    }

    let mut dec = Decoder::new(bytes, &mut work)?;
    let mut all = vec![[0f32; 3]; v * f];
    let mut decode_all = Duration::MAX;
    for _ in 0..repeats {
        let t = Instant::now();
        for (frame, out) in all.chunks_exact_mut(v.max(1)).enumerate() {
            dec.seek(frame as u32)?;
            dec.decode_frame_f32(frame as u32, out)?;
        }
        let dt = t.elapsed();
        black_box(&all);
        decode_all = decode_all.min(dt);
    }
    drop(all);

    // A fixed pseudo-random sequence of frames (xorshift64*), so that runs
    // and files are comparable; enough samples for a stable median.
    let samples = (4 * f).clamp(64, 2000);
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut one = vec![[0f32; 3]; v];
    let mut latencies = Vec::with_capacity(samples);
    for _ in 0..samples {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        let frame = (state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 32) % f.max(1) as u64;
        let t = Instant::now();
        // A frame of another segment loads it first (the latency counts it).
        dec.seek(frame as u32)?;
        dec.decode_frame_f32(frame as u32, &mut one)?;
        let dt = t.elapsed();
        black_box(&one);
        latencies.push(dt.as_secs_f64());
    }
    latencies.sort_by(f64::total_cmp);
    let median = if latencies.is_empty() {
        0.0
    } else if latencies.len() % 2 == 1 {
        latencies[latencies.len() / 2]
    } else {
        0.5 * (latencies[latencies.len() / 2 - 1] + latencies[latencies.len() / 2])
    };
    let max = latencies.last().copied().unwrap_or(0.0);

    let setup_s = setup.as_secs_f64().max(1e-12);
    let all_s = decode_all.as_secs_f64().max(1e-12);
    let vf = (v * f) as f64;
    let frame_average = all_s / f.max(1) as f64;
    let memory = info.work_bytes();
    let frame_output = 12 * v;
    Ok(BenchReport {
        file_bytes: bytes.len(),
        vertices: info.vertex_count,
        triangles: info.triangle_count,
        frames: info.frame_count,
        clusters: info.cluster_count,
        repeats,
        setup_ms: setup_s * 1e3,
        setup_mb_per_s: bytes.len() as f64 / setup_s / 1e6,
        decode_all_ms: all_s * 1e3,
        decode_mvf_per_s: vf / all_s / 1e6,
        decode_gb_per_s: 12.0 * vf / all_s / 1e9,
        frame_average_us: frame_average * 1e6,
        frame_decode_us: median * 1e6,
        frame_decode_max_us: max * 1e6,
        frame_samples: samples,
        frame_latency_ratio: median / frame_average.max(1e-12),
        decoder_memory_bytes: memory,
        frame_output_bytes: frame_output,
        memory_ratio: memory as f64 / (bytes.len() + frame_output).max(1) as f64,
    })
}

/// The peak resident memory of this process so far (`VmHWM` of
/// `/proc/self/status`, in bytes): Linux only, `None` elsewhere or if it
/// cannot be read. It is never reset, so for a process that did several
/// things it is the largest of them.
pub fn peak_memory_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line
        .trim_start_matches("VmHWM:")
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some(kb * 1024)
}

/// The report as aligned text lines.
pub fn render_text(r: &BenchReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "file              {} bytes, {} vertices, {} triangles, {} frames, {} clusters",
        r.file_bytes, r.vertices, r.triangles, r.frames, r.clusters
    );
    let _ = writeln!(
        s,
        "setup             {:.3} ms ({:.1} MB/s of input), best of {}",
        r.setup_ms, r.setup_mb_per_s, r.repeats
    );
    let _ = writeln!(
        s,
        "all frames        {:.3} ms: {:.1} M vertex-frames/s, {:.3} GB/s of f32, best of {}",
        r.decode_all_ms, r.decode_mvf_per_s, r.decode_gb_per_s, r.repeats
    );
    let _ = writeln!(
        s,
        "one random frame  {:.2} us median (max {:.2} us, {} samples); average {:.2} us; ratio {:.2}",
        r.frame_decode_us,
        r.frame_decode_max_us,
        r.frame_samples,
        r.frame_average_us,
        r.frame_latency_ratio
    );
    let _ = writeln!(
        s,
        "decoder memory    {} bytes ({:.2} x (file + one frame of {} bytes))",
        r.decoder_memory_bytes, r.memory_ratio, r.frame_output_bytes
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::{generate, SynthParams};
    use dymesh_encoder::{encode, ClusterCount, Options};

    #[test]
    fn bench_small_synthetic_file() {
        let anim = generate(&SynthParams::with_size(300, 12));
        let opts = Options {
            clusters: ClusterCount::Fixed(1),
            ..Options::default()
        };
        let bytes = encode(&anim, &opts).unwrap().bytes;
        let r = bench_file(&bytes, 2).unwrap();
        assert_eq!(r.file_bytes, bytes.len());
        assert_eq!(r.vertices as usize, anim.vertex_count);
        assert_eq!(r.frames as usize, anim.frame_count);
        assert!(r.decoder_memory_bytes > 0);
        assert!(r.decode_mvf_per_s > 0.0 && r.setup_ms > 0.0);
        let text = render_text(&r);
        assert!(text.contains("setup") && text.contains("decoder memory"));
        let json = serde_json::to_value(&r).unwrap();
        for key in [
            "decode_mvf_per_s",
            "frame_decode_us",
            "setup_ms",
            "decoder_memory_bytes",
        ] {
            assert!(json.get(key).is_some(), "{key}");
        }
    }

    #[test]
    fn bench_rejects_garbage() {
        assert!(bench_file(b"not a dym file", 1).is_err());
    }
}
