//! Shared pieces of the dymesh benchmarks: the corpus location, 16-bit
//! quantisation of an animation, and the peer codecs (meshoptimizer's vertex
//! codec, zstd, and the two chained as a glTF user ships them) run on it.
//!
//! The peers see the same animation as dymesh: each frame quantised to
//! `bits` bits per axis over the whole animation's bounding box (16 in the
//! peer table), vertices in the input's order, frame-major like PC2. Their
//! decoders write `f32` positions like dymesh's `decode_frame_f32`, so the
//! throughputs compare the same output; the codec-only time (to 16-bit
//! integers) is reported as well.

use dymesh_encoder::Animation;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// `shared/data` beside the workspace (`/work/shared/data` for `/work/main`),
/// or `$DYMESH_DATA` when set.
pub fn data_dir() -> PathBuf {
    match std::env::var_os("DYMESH_DATA") {
        Some(d) => PathBuf::from(d),
        None => PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/data")),
    }
}

/// The OBJ and PC2 paths of corpus sequence `name`, if both exist.
pub fn corpus_files(name: &str) -> Option<[PathBuf; 2]> {
    let dir = data_dir();
    let obj = dir.join(format!("{name}.obj"));
    let pc2 = dir.join(format!("{name}.pc2"));
    (obj.is_file() && pc2.is_file()).then_some([obj, pc2])
}

/// An animation quantised to `bits` bits per axis over its bounding box.
#[derive(Debug, Clone)]
pub struct Quantised {
    /// Bits per axis (at most 16).
    pub bits: u32,
    /// Vertices per frame.
    pub vertices: usize,
    /// Frames.
    pub frames: usize,
    /// Bounding-box minimum.
    pub origin: [f32; 3],
    /// Grid step per axis.
    pub step: [f32; 3],
    /// Frame-major grid values, 3 per vertex.
    pub q: Vec<u16>,
}

impl Quantised {
    /// Quantises `anim` (rounding to the nearest grid value).
    pub fn new(anim: &Animation, bits: u32) -> Quantised {
        let bits = bits.clamp(1, 16);
        let (lo, hi) = anim.bounding_box();
        let levels = ((1u32 << bits) - 1) as f64;
        let mut step = [1f32; 3];
        for a in 0..3 {
            let extent = (hi[a] - lo[a]) as f64;
            if extent > 0.0 {
                step[a] = (extent / levels) as f32;
            }
        }
        Quantised::on_grid(anim, bits, lo, step, levels)
    }

    /// Quantises `anim` to one grid step on every axis (a cube grid, as the
    /// KG error weighs every axis alike), which must span the bounding box
    /// in at most 65,536 values; `bits` reports how many bits the widest
    /// axis needs.
    pub fn uniform(anim: &Animation, step: f32) -> Quantised {
        let (lo, hi) = anim.bounding_box();
        let extent = (0..3).map(|a| hi[a] - lo[a]).fold(0f32, f32::max);
        let step = step.max(extent / 65535.0).max(f32::MIN_POSITIVE);
        let levels = (extent as f64 / step as f64).ceil().min(65535.0);
        let bits = (levels + 1.0).log2().ceil().max(1.0) as u32;
        Quantised::on_grid(anim, bits, lo, [step; 3], levels)
    }

    /// `anim` rounded to the grid `origin + step * g`, `g` in `0..=levels`.
    fn on_grid(
        anim: &Animation,
        bits: u32,
        origin: [f32; 3],
        step: [f32; 3],
        levels: f64,
    ) -> Quantised {
        let q = anim
            .positions
            .chunks_exact(3)
            .flat_map(|p| {
                let mut g = [0u16; 3];
                for a in 0..3 {
                    let t = ((p[a] - origin[a]) as f64 / step[a] as f64).round();
                    g[a] = t.clamp(0.0, levels) as u16;
                }
                g
            })
            .collect();
        Quantised {
            bits,
            vertices: anim.vertex_count,
            frames: anim.frame_count,
            origin,
            step,
            q,
        }
    }

    /// The coarsest cube grid ([`Quantised::uniform`]) whose KG error, by
    /// `kg`, is at most `target` (bisection on the step, 30 rounds); `None`
    /// if even the finest 16-bit grid misses it.
    pub fn coarsest_within(
        anim: &Animation,
        target: f64,
        kg: impl Fn(&Quantised) -> f64,
    ) -> Option<Quantised> {
        let (lo, hi) = anim.bounding_box();
        let extent = (0..3).map(|a| hi[a] - lo[a]).fold(0f32, f32::max) as f64;
        let (mut fine, mut coarse) = (extent / 65535.0, extent / 15.0);
        let finest = Quantised::uniform(anim, fine as f32);
        if kg(&finest) > target {
            return None;
        }
        let mut best = finest;
        for _ in 0..30 {
            let mid = (fine * coarse).sqrt();
            let q = Quantised::uniform(anim, mid as f32);
            if kg(&q) <= target {
                fine = mid;
                best = q;
            } else {
                coarse = mid;
            }
        }
        Some(best)
    }

    /// Frame `f`'s grid values.
    pub fn frame(&self, f: usize) -> &[u16] {
        &self.q[f * self.vertices * 3..(f + 1) * self.vertices * 3]
    }

    /// Writes dequantised positions of one frame's grid values.
    #[inline]
    pub fn dequantise(&self, q: &[[u16; 4]], out: &mut [f32]) {
        for (o, g) in out.chunks_exact_mut(3).zip(q) {
            o[0] = self.origin[0] + self.step[0] * g[0] as f32;
            o[1] = self.origin[1] + self.step[1] * g[1] as f32;
            o[2] = self.origin[2] + self.step[2] * g[2] as f32;
        }
    }

    /// All frames dequantised, frame-major (what a lossless coder of the
    /// grid values decodes).
    pub fn dequantised(&self) -> Vec<f32> {
        self.q
            .chunks_exact(3)
            .flat_map(|g| {
                [
                    self.origin[0] + self.step[0] * g[0] as f32,
                    self.origin[1] + self.step[1] * g[1] as f32,
                    self.origin[2] + self.step[2] * g[2] as f32,
                ]
            })
            .collect()
    }

    /// Frame `f` as a meshopt vertex buffer: `[x, y, z, 0]` (8-byte stride,
    /// the codec wants a multiple of 4), or as wrapping differences to
    /// frame `f - 1` when `delta` (frame 0 stays plain).
    pub fn vertex_buffer(&self, f: usize, delta: bool) -> Vec<[u16; 4]> {
        let cur = self.frame(f);
        let prev = (delta && f > 0).then(|| self.frame(f - 1));
        cur.chunks_exact(3)
            .enumerate()
            .map(|(i, g)| match prev {
                Some(p) => [
                    g[0].wrapping_sub(p[3 * i]),
                    g[1].wrapping_sub(p[3 * i + 1]),
                    g[2].wrapping_sub(p[3 * i + 2]),
                    0,
                ],
                None => [g[0], g[1], g[2], 0],
            })
            .collect()
    }

    /// Frame-major wrapping differences to the previous frame (frame 0
    /// plain), as little-endian bytes: the zstd peer's input.
    pub fn delta_bytes(&self) -> Vec<u8> {
        let n = self.vertices * 3;
        let mut out = Vec::with_capacity(self.q.len() * 2);
        for (i, &g) in self.q.iter().enumerate() {
            let d = if i >= n {
                g.wrapping_sub(self.q[i - n])
            } else {
                g
            };
            out.extend_from_slice(&d.to_le_bytes());
        }
        out
    }
}

/// A peer codec's encoded animation.
#[derive(Debug, Clone)]
pub enum PeerData {
    /// meshopt vertex buffers, one per frame.
    Meshopt {
        /// Frames are deltas to the previous frame.
        delta: bool,
        /// Encoded frames.
        frames: Vec<Vec<u8>>,
    },
    /// One zstd frame of all the quantised deltas.
    Zstd {
        /// Compression level used.
        level: i32,
        /// The compressed bytes.
        data: Vec<u8>,
    },
    /// meshopt vertex buffers of the frame deltas, each behind its `u32`
    /// little-endian length, all in one zstd frame: what a glTF user gets
    /// from EXT_meshopt_compression morph frames served with zstd.
    MeshoptZstd {
        /// Compression level used.
        level: i32,
        /// Bytes the zstd frame decompresses to (a player's header field).
        raw_len: u32,
        /// The compressed bytes.
        data: Vec<u8>,
    },
}

impl PeerData {
    /// Total encoded bytes.
    pub fn bytes(&self) -> usize {
        match self {
            PeerData::Meshopt { frames, .. } => frames.iter().map(Vec::len).sum(),
            PeerData::Zstd { data, .. } => data.len(),
            // The decompressed length travels beside the stream.
            PeerData::MeshoptZstd { data, .. } => data.len() + 4,
        }
    }
}

/// meshopt `encode_vertex_buffer` of every frame (plain or deltas).
pub fn meshopt_encode(q: &Quantised, delta: bool) -> PeerData {
    let frames = (0..q.frames)
        .map(|f| {
            meshopt::encode_vertex_buffer(&q.vertex_buffer(f, delta))
                .expect("meshopt encodes any vertex buffer")
        })
        .collect();
    PeerData::Meshopt { delta, frames }
}

/// zstd at `level` of the quantised frame deltas.
pub fn zstd_encode(q: &Quantised, level: i32) -> PeerData {
    let data = zstd::bulk::compress(&q.delta_bytes(), level).expect("zstd compresses");
    PeerData::Zstd { level, data }
}

/// meshopt `encode_vertex_buffer` of every frame delta, the frames
/// length-prefixed and compressed together by zstd at `level`.
pub fn meshopt_zstd_encode(q: &Quantised, level: i32) -> PeerData {
    let mut raw = Vec::new();
    for f in 0..q.frames {
        let frame = meshopt::encode_vertex_buffer(&q.vertex_buffer(f, true))
            .expect("meshopt encodes any vertex buffer");
        raw.extend_from_slice(&(frame.len() as u32).to_le_bytes());
        raw.extend_from_slice(&frame);
    }
    let data = zstd::bulk::compress(&raw, level).expect("zstd compresses");
    PeerData::MeshoptZstd {
        level,
        raw_len: raw.len() as u32,
        data,
    }
}

/// `meshopt_decodeVertexBuffer` into a buffer the caller keeps, as
/// dymesh's decoder writes into the caller's buffer (the crate's safe
/// `decode_vertex_buffer` allocates and zeroes a fresh `Vec` per call).
fn meshopt_decode_into(encoded: &[u8], out: &mut [[u16; 4]]) -> bool {
    // SAFETY: `out` holds `out.len()` vertices of `size_of::<[u16; 4]>()`
    // bytes, exactly what the call writes; `encoded` is a valid slice.
    let rc = unsafe {
        meshopt::ffi::meshopt_decodeVertexBuffer(
            out.as_mut_ptr().cast(),
            out.len(),
            std::mem::size_of::<[u16; 4]>(),
            encoded.as_ptr(),
            encoded.len(),
        )
    };
    rc == 0
}

/// Buffers a peer decoder keeps between calls (as a player would).
#[derive(Debug, Default)]
pub struct Scratch {
    frame: Vec<[u16; 4]>,
    acc: Vec<[u16; 4]>,
    raw: Vec<u8>,
    grid: Vec<u16>,
}

/// Decodes `data` completely. With `out`, writes frame-major `f32`
/// positions (`vertices x frames x 3`); without, stops at the grid values
/// (codec-only time).
pub fn peer_decode(q: &Quantised, data: &PeerData, s: &mut Scratch, mut out: Option<&mut [f32]>) {
    let v = q.vertices;
    match data {
        PeerData::Meshopt { delta, frames } => {
            s.frame.resize(v, [0; 4]);
            s.acc.resize(v, [0; 4]);
            for (f, enc) in frames.iter().enumerate() {
                meshopt_frame(q, enc, f, *delta, s, out.as_deref_mut());
            }
        }
        PeerData::MeshoptZstd { raw_len, data, .. } => {
            s.frame.resize(v, [0; 4]);
            s.acc.resize(v, [0; 4]);
            let mut raw = std::mem::take(&mut s.raw);
            raw.resize(*raw_len as usize, 0);
            let n = zstd::bulk::decompress_to_buffer(data, &mut raw[..]).expect("zstd decodes");
            assert_eq!(n, raw.len(), "zstd decoded a wrong size");
            let mut rest = &raw[..];
            for f in 0..q.frames {
                let (len, tail) = rest.split_at(4);
                let len = u32::from_le_bytes([len[0], len[1], len[2], len[3]]) as usize;
                let (enc, tail) = tail.split_at(len);
                meshopt_frame(q, enc, f, true, s, out.as_deref_mut());
                rest = tail;
            }
            s.raw = raw;
        }
        PeerData::Zstd { data, .. } => {
            let total = q.q.len();
            s.raw.resize(total * 2, 0);
            s.grid.resize(total, 0);
            let n = zstd::bulk::decompress_to_buffer(data, &mut s.raw[..]).expect("zstd decodes");
            assert_eq!(n, total * 2, "zstd decoded a wrong size");
            for (g, b) in s.grid.iter_mut().zip(s.raw.chunks_exact(2)) {
                *g = u16::from_le_bytes([b[0], b[1]]);
            }
            // Prefix sum over frames.
            let n = v * 3;
            for i in n..total {
                s.grid[i] = s.grid[i].wrapping_add(s.grid[i - n]);
            }
            match out {
                Some(o) => {
                    for (o, g) in o.chunks_exact_mut(3).zip(s.grid.chunks_exact(3)) {
                        o[0] = q.origin[0] + q.step[0] * g[0] as f32;
                        o[1] = q.origin[1] + q.step[1] * g[1] as f32;
                        o[2] = q.origin[2] + q.step[2] * g[2] as f32;
                    }
                }
                None => {
                    black_box(&s.grid);
                }
            }
        }
    }
}

/// Decodes meshopt-encoded frame `f` into `s.frame`, adds it to the running
/// sum when `delta`, and writes its `f32` positions to `out` (or only
/// touches the integers without).
fn meshopt_frame(
    q: &Quantised,
    enc: &[u8],
    f: usize,
    delta: bool,
    s: &mut Scratch,
    out: Option<&mut [f32]>,
) {
    let v = q.vertices;
    assert!(
        meshopt_decode_into(enc, &mut s.frame),
        "meshopt decode failed"
    );
    let cur = if delta {
        if f == 0 {
            s.acc.copy_from_slice(&s.frame);
        } else {
            for (a, d) in s.acc.iter_mut().zip(&s.frame) {
                a[0] = a[0].wrapping_add(d[0]);
                a[1] = a[1].wrapping_add(d[1]);
                a[2] = a[2].wrapping_add(d[2]);
            }
        }
        &s.acc
    } else {
        &s.frame
    };
    match out {
        Some(o) => q.dequantise(cur, &mut o[f * v * 3..(f + 1) * v * 3]),
        None => {
            black_box(cur);
        }
    }
}

/// Best wall time of `repeats` runs of `f`.
pub fn best_of(repeats: usize, mut f: impl FnMut()) -> Duration {
    (0..repeats.max(1))
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed()
        })
        .min()
        .unwrap_or_default()
}

/// Least-squares slope of `ln y` against `ln x`.
pub fn log_log_slope(points: &[(f64, f64)]) -> Option<f64> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0)
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// Peak resident memory of this process since the last [`reset_peak_rss`]
/// (Linux `VmHWM`), bytes: the figure `dymesh encode --json` reports.
pub use dymesh_cli::bench::peak_memory_bytes as peak_rss_bytes;

/// CPU time (user and system, every thread) this process has used so far,
/// seconds (Linux `/proc/self/stat`, in the kernel's `USER_HZ` = 100 ticks
/// per second); `None` elsewhere. On a shared machine it says what work an
/// encode did where its wall time says how long it waited.
pub fn process_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The fields after the command name (which may hold spaces), from
    // field 3 (state): utime and stime are fields 14 and 15.
    let rest = &stat[stat.rfind(')')? + 2..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| fields.get(i)?.parse::<u64>().ok();
    Some((ticks(11)? + ticks(12)?) as f64 / 100.0)
}

/// Resets the peak resident memory (`VmHWM`) to the current one (Linux).
pub fn reset_peak_rss() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(target_os = "linux")]
    #[test]
    fn process_cpu_time_is_read_and_grows_with_work() {
        let before = process_cpu_seconds().expect("/proc/self/stat");
        let t = Instant::now();
        let mut x = 0u64;
        while t.elapsed() < Duration::from_millis(300) {
            x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
        }
        let after = process_cpu_seconds().unwrap();
        assert!(after >= before + 0.05, "{before} -> {after}");
    }
    use dymesh_cli::synth::{generate, SynthParams};
    use dymesh_encoder::metrics::kg_error;

    #[test]
    fn peers_are_lossless_on_the_grid() {
        let anim = generate(&SynthParams::with_size(200, 6));
        let q = Quantised::new(&anim, 16);
        let expect = q.dequantised();
        assert!(kg_error(&anim, &expect) < 0.01);
        for data in [
            meshopt_encode(&q, false),
            meshopt_encode(&q, true),
            zstd_encode(&q, 3),
            meshopt_zstd_encode(&q, 3),
        ] {
            assert!(data.bytes() > 0);
            let mut out = vec![0f32; expect.len()];
            let mut scratch = Scratch::default();
            peer_decode(&q, &data, &mut scratch, Some(&mut out));
            assert_eq!(out, expect);
            peer_decode(&q, &data, &mut scratch, None);
        }
    }

    #[test]
    fn coarsest_grid_meets_the_target_and_a_coarser_one_misses() {
        let anim = generate(&SynthParams::with_size(200, 6));
        let kg = |q: &Quantised| kg_error(&anim, &q.dequantised());
        let target = 0.1;
        let q = Quantised::coarsest_within(&anim, target, kg).expect("reachable");
        assert!(kg(&q) <= target);
        assert!(q.bits < 16, "0.1 % needs far fewer than 16 bits");
        let coarser = Quantised::uniform(&anim, q.step[0] * 1.05);
        assert!(kg(&coarser) > target * 0.9, "the bisection stopped early");
        assert!(Quantised::coarsest_within(&anim, 0.0, kg).is_none());
    }

    #[test]
    fn slope_of_a_power_law() {
        let pts: Vec<(f64, f64)> = [1.0, 10.0, 100.0]
            .iter()
            .map(|&x| (x, 3.0 * x * x))
            .collect();
        assert!((log_log_slope(&pts).unwrap() - 2.0).abs() < 1e-9);
        assert!(log_log_slope(&pts[..1]).is_none());
    }
}
