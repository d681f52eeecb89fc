//! Error measures between an animation and a decoded one (thesis 2.6): KG
//! error, the mean absolute error over the average edge length, MSE,
//! maximum error, STED and the error per frame, and bits per frame and
//! vertex. Takes the original [`Animation`] and decoded `f32`
//! positions (or a file, decoded with [`crate::decode`]); never calls back
//! into the encoding pipeline.

use crate::animation::Animation;
use crate::decode::for_each_batch;
use dymesh_decoder::Error as DecodeError;
use rayon::prelude::*;
use serde::Serialize;

/// Error figures of one decoded animation against the original.
///
/// With `B` every original coordinate (V vertices x F frames x 3 axes,
/// world units), `B~` the decoded one and `E(B)` each vertex position
/// replaced by the centroid of its frame:
///
/// - `kg_percent = 100 ||B - B~||_F / ||B - E(B)||_F` (Karni and Gotsman;
///   thesis eq. 2.54);
/// - `mean_abs = sum |B - B~| / (3 V F)`, the mean absolute coordinate
///   error;
/// - `edge_error = mean_abs / e`, with `e` the average edge length of the
///   original: the length of every distinct edge of its triangles in every
///   frame, averaged (thesis eq. 3.6, the PCA error bound, applied to the
///   decoded file). It is what `--error D` bounds. 0 when nothing differs;
///   infinite when the edges have no length and something differs.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct ErrorReport {
    /// KG error in percent (thesis eq. 2.54).
    pub kg_percent: f64,
    /// Mean squared error per coordinate.
    pub mse: f64,
    /// Largest absolute coordinate error.
    pub max_abs: f64,
    /// Mean absolute error per coordinate.
    pub mean_abs: f64,
    /// `mean_abs` over the average edge length (thesis eq. 3.6).
    pub edge_error: f64,
}

/// Holds what the error measures need of the original: computed once,
/// used for every candidate file.
pub struct ErrorAccumulator<'a> {
    anim: &'a Animation,
    denominator: f64,
    average_edge: f64,
}

impl<'a> ErrorAccumulator<'a> {
    /// Prepares the original.
    pub fn new(anim: &'a Animation) -> Self {
        ErrorAccumulator {
            anim,
            denominator: kg_denominator(anim),
            average_edge: average_edge_length(anim),
        }
    }

    /// `||B - E(B)||_F`: deviation of the original from its per-frame centroids.
    pub fn kg_denominator(&self) -> f64 {
        self.denominator
    }

    /// The average edge length of the original (world units), what
    /// [`ErrorReport::edge_error`] is in units of.
    pub fn average_edge(&self) -> f64 {
        self.average_edge
    }

    /// Decodes `bytes` and compares. For a file without the permutation
    /// (`--reorder`), `order[id]` names the input vertex of decoded vertex `id`.
    pub fn measure(&self, bytes: &[u8], order: Option<&[u32]>) -> Result<ErrorReport, DecodeError> {
        let per_frame = 3 * self.anim.vertex_count;
        let mut sums = ErrorSums::default();
        for_each_batch(bytes, order, None, |frames, decoded| {
            let original = &self.anim.positions[frames.start * per_frame..frames.end * per_frame];
            sums.add(original, decoded);
            Ok::<(), DecodeError>(())
        })?;
        Ok(sums.report(self.denominator, self.average_edge))
    }

    /// Compares frame-major decoded positions with the original.
    pub fn compare(&self, decoded: &[f32]) -> ErrorReport {
        let mut sums = ErrorSums::default();
        sums.add(&self.anim.positions, decoded);
        sums.report(self.denominator, self.average_edge)
    }
}

/// Values per block of the error sums: per-block sums are added up in
/// block order (not rayon's reduction tree, whose shape follows the thread
/// count), giving the same figure for every number of threads, so that
/// decisions taken on it are too.
const SUM_BLOCK: usize = 4096;
const _: () = assert!(
    SUM_BLOCK.is_multiple_of(LANES),
    "a block holds whole lane rows"
);

/// The sums behind an [`ErrorReport`], over original and decoded values
/// that arrive a stretch at a time (the streaming encoder's check of a
/// whole file, frame range by frame range): the figures are the same bits
/// as [`ErrorAccumulator::compare`] on the whole arrays, however the
/// values are split into stretches.
#[derive(Debug, Clone, Copy, Default)]
pub struct ErrorSums {
    /// Values added so far.
    values: usize,
    /// Sums of the blocks completed, in block order.
    done: (f64, f64, f64),
    /// Sums of the block under way.
    open: Lanes,
}

/// Independent partial sums of a block: value `i` of a block goes to lane
/// `i % LANES`, wherever the stretches it arrives in begin, and the lanes
/// are added up in lane order when the block closes. Eight chains of
/// additions instead of one: the loop is vectorised rather than bound by
/// the latency of one floating-point sum.
const LANES: usize = 8;

/// Squared, absolute and largest differences, per lane.
#[derive(Debug, Clone, Copy, Default)]
struct Lanes {
    sq: [f64; LANES],
    abs: [f64; LANES],
    max: [f64; LANES],
}

impl Lanes {
    #[inline(always)]
    fn one(&mut self, lane: usize, x: f32, y: f32) {
        let d = (x as f64 - y as f64).abs();
        self.sq[lane] += d * d;
        self.abs[lane] += d;
        self.max[lane] = self.max[lane].max(d);
    }

    /// Adds a stretch whose first value falls in lane `lane`.
    fn add(&mut self, lane: usize, a: &[f32], b: &[f32]) {
        let head = ((LANES - lane) % LANES).min(a.len());
        for (i, (x, y)) in a[..head].iter().zip(&b[..head]).enumerate() {
            self.one(lane + i, *x, *y);
        }
        let (mut ca, mut cb) = (a[head..].chunks_exact(LANES), b[head..].chunks_exact(LANES));
        // In locals, so that the lanes stay in registers through the loop.
        let (mut sq, mut abs, mut max) = (self.sq, self.abs, self.max);
        for (x, y) in (&mut ca).zip(&mut cb) {
            let (x, y): (&[f32; LANES], &[f32; LANES]) = (
                x.try_into().expect("lane chunk"),
                y.try_into().expect("lane chunk"),
            );
            for l in 0..LANES {
                let d = (x[l] as f64 - y[l] as f64).abs();
                sq[l] += d * d;
                abs[l] += d;
                // As `f64::max` (a NaN never replaces the largest so far),
                // without its NaN test.
                if d > max[l] {
                    max[l] = d;
                }
            }
        }
        (self.sq, self.abs, self.max) = (sq, abs, max);
        for (l, (x, y)) in ca.remainder().iter().zip(cb.remainder()).enumerate() {
            self.one(l, *x, *y);
        }
    }

    /// The block's sums: the lanes added in lane order.
    fn total(&self) -> (f64, f64, f64) {
        let mut t = (0.0, 0.0, 0.0f64);
        for l in 0..LANES {
            t = (t.0 + self.sq[l], t.1 + self.abs[l], t.2.max(self.max[l]));
        }
        t
    }
}

fn add_sums(a: (f64, f64, f64), b: (f64, f64, f64)) -> (f64, f64, f64) {
    (a.0 + b.0, a.1 + b.1, a.2.max(b.2))
}

impl ErrorSums {
    /// Adds the next stretch of values: `original` and `decoded`, equally
    /// long.
    pub fn add(&mut self, original: &[f32], decoded: &[f32]) {
        let n = original.len().min(decoded.len());
        let (original, decoded) = (&original[..n], &decoded[..n]);
        // The rest of the block under way.
        let head = ((SUM_BLOCK - self.values % SUM_BLOCK) % SUM_BLOCK).min(n);
        self.open
            .add(self.values % LANES, &original[..head], &decoded[..head]);
        self.values += head;
        if head > 0 && self.values.is_multiple_of(SUM_BLOCK) {
            self.done = add_sums(self.done, self.open.total());
            self.open = Lanes::default();
        }
        let (a, b) = (&original[head..], &decoded[head..]);
        let whole = a.len() / SUM_BLOCK * SUM_BLOCK;
        let parts: Vec<(f64, f64, f64)> = a[..whole]
            .par_chunks(SUM_BLOCK)
            .zip(b[..whole].par_chunks(SUM_BLOCK))
            .map(|(a, b)| {
                let mut block = Lanes::default();
                block.add(0, a, b);
                block.total()
            })
            .collect();
        self.done = parts.iter().fold(self.done, |s, p| add_sums(s, *p));
        self.open.add(0, &a[whole..], &b[whole..]);
        self.values += a.len();
    }

    /// The figures, with `denominator` the KG error's (`||B - E(B)||_F`)
    /// and `average_edge` the original's average edge length.
    pub fn report(&self, denominator: f64, average_edge: f64) -> ErrorReport {
        let (sq, abs, max) = if self.values.is_multiple_of(SUM_BLOCK) {
            self.done
        } else {
            add_sums(self.done, self.open.total())
        };
        let values = self.values.max(1) as f64;
        let mean_abs = abs / values;
        let edge_error = if mean_abs == 0.0 {
            0.0
        } else {
            mean_abs / average_edge
        };
        ErrorReport {
            kg_percent: 100.0 * sq.sqrt() / denominator.max(1e-300),
            mse: sq / values,
            max_abs: max,
            mean_abs,
            edge_error,
        }
    }
}

/// What the error measures need of an original whose frames arrive a
/// block at a time: each frame's share of the KG denominator and of the
/// average edge length, kept per frame and added up in frame order at the
/// end, so that [`FrameTotals::kg_denominator`] and
/// [`FrameTotals::average_edge`] are the same bits as
/// [`ErrorAccumulator`]'s on the whole animation.
#[derive(Debug, Clone)]
pub struct FrameTotals {
    vertices: usize,
    edges: Vec<(u32, u32)>,
    deviation: Vec<f64>,
    edge_sums: Vec<f64>,
}

impl FrameTotals {
    /// For frames of `vertices` vertices with these triangles.
    pub fn new(vertices: usize, triangles: &[[u32; 3]]) -> FrameTotals {
        let shape = Animation {
            vertex_count: vertices,
            triangles: triangles.to_vec(),
            ..Default::default()
        };
        FrameTotals {
            vertices,
            edges: shape.edges(),
            deviation: Vec::new(),
            edge_sums: Vec::new(),
        }
    }

    /// Adds the next block of frames (frame-major positions).
    pub fn add(&mut self, block: &[f32]) {
        let per_frame = (3 * self.vertices).max(1);
        let edges = &self.edges;
        let (dev, len): (Vec<f64>, Vec<f64>) = block
            .par_chunks(per_frame)
            .map(|frame| (centroid_deviation_sq(frame), frame_edge_sum(frame, edges)))
            .unzip();
        self.deviation.extend(dev);
        self.edge_sums.extend(len);
    }

    /// `||B - E(B)||_F` of the frames added.
    pub fn kg_denominator(&self) -> f64 {
        self.deviation.iter().sum::<f64>().sqrt()
    }

    /// `||B - E(B)||_F` of the frames `frames` of those added (a temporal
    /// segment's).
    pub fn kg_denominator_of(&self, frames: std::ops::Range<usize>) -> f64 {
        self.deviation
            .get(frames)
            .map_or(0.0, |d| d.iter().sum::<f64>().sqrt())
    }

    /// Average edge length of the frames added (world units).
    pub fn average_edge(&self) -> f64 {
        let total: f64 = self.edge_sums.iter().sum();
        total / (self.edges.len() * self.edge_sums.len()).max(1) as f64
    }
}

/// The lengths of `edges` in one frame of xyz positions, added up.
fn frame_edge_sum(frame: &[f32], edges: &[(u32, u32)]) -> f64 {
    let at = |i: u32| &frame[i as usize * 3..i as usize * 3 + 3];
    edges
        .iter()
        .map(|&(a, b)| {
            let (p, q) = (at(a), at(b));
            (0..3)
                .map(|i| ((p[i] - q[i]) as f64).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .sum::<f64>()
}

fn kg_denominator(anim: &Animation) -> f64 {
    (0..anim.frame_count)
        .into_par_iter()
        .map(|f| centroid_deviation_sq(anim.frame(f)))
        .collect::<Vec<f64>>()
        // In frame order, whatever the thread count.
        .iter()
        .sum::<f64>()
        .sqrt()
}

/// `||X - E(X)||^2` of one frame of xyz positions: the squared distance of
/// every position from the frame's centroid, the frame's share of the KG
/// error's denominator (`||B - E(B)||_F^2` summed over frames).
pub fn centroid_deviation_sq<T: Copy + Into<f64>>(frame: &[T]) -> f64 {
    let n = (frame.len() / 3).max(1) as f64;
    let mut c = [0.0f64; 3];
    for p in frame.chunks_exact(3) {
        for a in 0..3 {
            c[a] += p[a].into();
        }
    }
    for x in &mut c {
        *x /= n;
    }
    frame
        .chunks_exact(3)
        .map(|p| (0..3).map(|a| (p[a].into() - c[a]).powi(2)).sum::<f64>())
        .sum()
}

/// Average edge length over all frames (world units): every distinct edge
/// of the triangles (an edge of a degenerate triangle too) in every frame.
pub fn average_edge_length(anim: &Animation) -> f64 {
    let edges = anim.edges();
    let total: f64 = (0..anim.frame_count)
        .into_par_iter()
        .map(|f| frame_edge_sum(anim.frame(f), &edges))
        .collect::<Vec<f64>>()
        // In frame order, whatever the thread count.
        .iter()
        .sum();
    total / (edges.len() * anim.frame_count).max(1) as f64
}

/// KG error (percent) between two frame-major position arrays of the same animation.
pub fn kg_error(original: &Animation, decoded: &[f32]) -> f64 {
    ErrorAccumulator::new(original).compare(decoded).kg_percent
}

/// Bits per frame and vertex of a file of `bytes` bytes.
pub fn bpfv(bytes: usize, vertices: usize, frames: usize) -> f64 {
    8.0 * bytes as f64 / (vertices * frames).max(1) as f64
}

/// Per frame: RMS and largest vertex distance between the original and the
/// decoded positions (same vertex order), in percent of the original's
/// bounding-box diagonal.
pub fn frame_errors_percent(original: &Animation, decoded: &[f32]) -> (Vec<f64>, Vec<f64>) {
    let (lo, hi) = original.bounding_box();
    let diag = (0..3)
        .map(|k| (f64::from(hi[k]) - f64::from(lo[k])).powi(2))
        .sum::<f64>()
        .sqrt()
        .max(1e-300);
    let v = original.vertex_count;
    (0..original.frame_count)
        .map(|f| {
            let (mut sq, mut max) = (0f64, 0f64);
            for i in 0..v {
                let j = (f * v + i) * 3;
                let d: f64 = (0..3)
                    .map(|k| {
                        (f64::from(original.positions[j + k]) - f64::from(decoded[j + k])).powi(2)
                    })
                    .sum();
                sq += d;
                max = max.max(d.sqrt());
            }
            (
                100.0 * (sq / v.max(1) as f64).sqrt() / diag,
                100.0 * max / diag,
            )
        })
        .unzip()
}

/// STED parameters (Vasa & Skala 2011; thesis 2.6.3).
#[derive(Debug, Clone, Copy)]
pub struct StedParams {
    /// Topological radius of the spatial neighbourhood.
    pub d: usize,
    /// Temporal window half-width (frames).
    pub w: usize,
    /// Temporal distance between frames.
    pub dt: f64,
    /// Weight of the temporal part.
    pub c: f64,
}

impl Default for StedParams {
    fn default() -> Self {
        StedParams {
            d: 1,
            w: 1,
            dt: 0.3,
            c: 0.5,
        }
    }
}

/// STED between the original and a decoded animation (same vertex order).
/// Edges of zero original length are skipped (relative differences are
/// undefined there).
pub fn sted(original: &Animation, decoded: &[f32], p: StedParams) -> f64 {
    let v = original.vertex_count;
    let frames = original.frame_count;
    let edges = original.edges();
    // Edges around each vertex within topological distance d (d = 1: its own edges).
    let mut incident: Vec<Vec<u32>> = vec![Vec::new(); v];
    for (i, &(a, b)) in edges.iter().enumerate() {
        incident[a as usize].push(i as u32);
        incident[b as usize].push(i as u32);
    }
    let neighbourhood: Vec<Vec<u32>> = if p.d <= 1 {
        incident.clone()
    } else {
        (0..v)
            .map(|s| {
                let mut seen = vec![s as u32];
                let mut frontier = vec![s as u32];
                for _ in 1..p.d {
                    let mut next = Vec::new();
                    for &x in &frontier {
                        for &e in &incident[x as usize] {
                            let (a, b) = edges[e as usize];
                            let y = if a == x { b } else { a };
                            if !seen.contains(&y) {
                                seen.push(y);
                                next.push(y);
                            }
                        }
                    }
                    frontier = next;
                }
                let mut es: Vec<u32> = seen
                    .iter()
                    .flat_map(|&x| incident[x as usize].iter().copied())
                    .collect();
                es.sort_unstable();
                es.dedup();
                es
            })
            .collect()
    };
    let pos = |data: &[f32], f: usize, i: usize| {
        let o = (f * v + i) * 3;
        [data[o] as f64, data[o + 1] as f64, data[o + 2] as f64]
    };
    let dist = |a: [f64; 3], b: [f64; 3]| {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    };
    // Spatial part.
    let spatial: f64 = (0..frames)
        .into_par_iter()
        .map(|f| {
            let el: Vec<(f64, f64)> = edges
                .iter()
                .map(|&(a, b)| {
                    let o = dist(
                        pos(&original.positions, f, a as usize),
                        pos(&original.positions, f, b as usize),
                    );
                    let d = dist(pos(decoded, f, a as usize), pos(decoded, f, b as usize));
                    (o, d)
                })
                .collect();
            let mut sum = 0.0;
            for nb in &neighbourhood {
                let (mut wsum, mut esum) = (0.0, 0.0);
                for &e in nb {
                    let (o, d) = el[e as usize];
                    if o > 0.0 {
                        wsum += o;
                        esum += (o - d) / o * o;
                    }
                }
                if wsum <= 0.0 {
                    continue;
                }
                let avg = esum / wsum;
                let mut var = 0.0;
                for &e in nb {
                    let (o, d) = el[e as usize];
                    if o > 0.0 {
                        var += ((o - d) / o - avg).powi(2) * o;
                    }
                }
                sum += (var / wsum).sqrt();
            }
            sum
        })
        .sum::<f64>()
        / (v * frames) as f64;
    if frames < 2 {
        return spatial;
    }
    // Temporal part; ld from the first frame's diameter.
    let ld = diameter(&original.positions[..v * 3]).max(1e-300);
    let tel = |data: &[f32], i: usize, f: usize| {
        let a = pos(data, f, i);
        let b = pos(data, f + 1, i);
        let d = [(b[0] - a[0]) / ld, (b[1] - a[1]) / ld, (b[2] - a[2]) / ld];
        (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] + p.dt * p.dt).sqrt()
    };
    let temporal: f64 = (0..v)
        .into_par_iter()
        .map(|i| {
            let t_orig: Vec<f64> = (0..frames - 1)
                .map(|f| tel(&original.positions, i, f))
                .collect();
            let mut sum = 0.0;
            for f in 0..frames - 1 {
                let lo = f.saturating_sub(p.w);
                let hi = (f + p.w).min(frames - 2);
                let s: f64 = t_orig[lo..=hi].iter().sum::<f64>() / (hi - lo + 1) as f64;
                sum += (t_orig[f] - tel(decoded, i, f)).abs() / s;
            }
            sum
        })
        .sum::<f64>()
        / (v * (frames - 1)) as f64;
    (spatial * spatial + p.c * p.c * temporal * temporal).sqrt()
}

/// Largest distance between two points of a frame (exact up to 20,000
/// points; beyond, the bounding-box diagonal, which bounds it from above).
///
/// No point lies farther from `a` than `a`'s farthest bounding-box corner
/// (per axis the larger of its distances to the box's faces, and the
/// rounded squares and sums keep that order), so only the points whose
/// corner reaches past the farthest pair found so far are searched against
/// all others, farthest-reaching first, a batch at a time in parallel: the
/// same maximum as searching every pair, for a fraction of the pairs
/// (horse-gallop: 8431 points, the STED's 5 % of the encoder's time).
fn diameter(frame: &[f32]) -> f64 {
    let pts: Vec<[f64; 3]> = frame
        .chunks_exact(3)
        .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64])
        .collect();
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in &pts {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let squared = |d: [f64; 3]| d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    if pts.len() > 20_000 {
        return squared([hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]]).sqrt();
    }
    let reach = |p: &[f64; 3]| squared([0, 1, 2].map(|a| (p[a] - lo[a]).max(hi[a] - p[a])));
    let mut order: Vec<(f64, usize)> = pts.iter().map(reach).zip(0..).collect();
    order.sort_unstable_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
    let farthest = |a: &[f64; 3]| {
        pts.iter()
            .map(|b| squared([a[0] - b[0], a[1] - b[1], a[2] - b[2]]))
            .fold(0.0f64, f64::max)
    };
    const BATCH: usize = 64;
    let mut best = 0.0f64;
    for batch in order.chunks(BATCH) {
        let open: Vec<usize> = batch
            .iter()
            .take_while(|(r, _)| *r > best)
            .map(|&(_, i)| i)
            .collect();
        if open.is_empty() {
            break;
        }
        best = open
            .par_iter()
            .map(|&i| farthest(&pts[i]))
            .reduce(|| best, f64::max);
    }
    best.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn values(n: usize, seed: u32) -> Vec<f32> {
        let mut x = seed;
        (0..n)
            .map(|_| {
                x = x.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                (x >> 8) as f32 / (1 << 20) as f32 - 8.0
            })
            .collect()
    }

    fn sums(s: &ErrorSums) -> (u64, u64, u64) {
        let (sq, abs, max) = if s.values.is_multiple_of(SUM_BLOCK) {
            s.done
        } else {
            add_sums(s.done, s.open.total())
        };
        (sq.to_bits(), abs.to_bits(), max.to_bits())
    }

    /// The largest distance of every pair, as the pruned search must find.
    fn every_pair(frame: &[f32]) -> f64 {
        let p: Vec<[f64; 3]> = frame
            .chunks_exact(3)
            .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64])
            .collect();
        let mut best = 0.0f64;
        for (i, a) in p.iter().enumerate() {
            for b in &p[i + 1..] {
                best =
                    best.max((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2));
            }
        }
        best.sqrt()
    }

    #[test]
    fn the_pruned_diameter_is_that_of_every_pair() {
        // Points in a cube, on a sphere (where every bounding-box corner
        // reaches past the diameter: nothing is pruned), one point, two.
        let cube = values(3 * 3000, 7);
        let sphere: Vec<f32> = (0..2000)
            .flat_map(|i| {
                let t = i as f32 * 0.618_034 * std::f32::consts::TAU;
                let z = 1.0 - 2.0 * (i as f32 + 0.5) / 2000.0;
                let r = (1.0 - z * z).sqrt();
                [r * t.cos(), r * t.sin(), z]
            })
            .collect();
        for frame in [&cube[..], &sphere[..], &cube[..3], &cube[..6], &[]] {
            assert_eq!(diameter(frame).to_bits(), every_pair(frame).to_bits());
        }
    }

    #[test]
    fn error_sums_do_not_depend_on_the_stretches() {
        let n = 3 * SUM_BLOCK + 1_234;
        let (a, b) = (values(n, 1), values(n, 2));
        let mut whole = ErrorSums::default();
        whole.add(&a, &b);
        for cuts in [
            vec![1, 2, 3],
            vec![7, SUM_BLOCK - 1, SUM_BLOCK + 5],
            vec![SUM_BLOCK, 2 * SUM_BLOCK + 3],
            (1..40).map(|i| i * 331).collect(),
        ] {
            let mut parts = ErrorSums::default();
            let mut from = 0;
            for &to in cuts.iter().chain([n].iter()) {
                parts.add(&a[from..to], &b[from..to]);
                from = to;
            }
            assert_eq!(parts.values, n);
            assert_eq!(sums(&parts), sums(&whole), "cuts {cuts:?}");
        }
    }

    #[test]
    fn error_sums_are_the_plain_sums() {
        for n in [0, 5, LANES, SUM_BLOCK - 3, 2 * SUM_BLOCK + 77] {
            let (a, b) = (values(n, 3), values(n, 4));
            let mut s = ErrorSums::default();
            s.add(&a, &b);
            let (sq, abs, max) = a
                .iter()
                .zip(&b)
                .fold((0.0f64, 0.0f64, 0.0f64), |t, (x, y)| {
                    let d = (*x as f64 - *y as f64).abs();
                    (t.0 + d * d, t.1 + d, t.2.max(d))
                });
            let (gsq, gabs, gmax) = (
                f64::from_bits(sums(&s).0),
                f64::from_bits(sums(&s).1),
                f64::from_bits(sums(&s).2),
            );
            assert!((gsq - sq).abs() <= 1e-12 * sq.max(1.0), "{gsq} vs {sq}");
            assert!(
                (gabs - abs).abs() <= 1e-12 * abs.max(1.0),
                "{gabs} vs {abs}"
            );
            assert_eq!(gmax, max);
        }
    }
}
