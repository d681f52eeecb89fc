//! k-means on the PCA features (thesis 3.1.1, 3.1.2), with any L_p distance.
//!
//! - Dimensions: the first `min(D, max(3K, 24))` feature columns (the PCA
//!   coefficients are ordered by importance, so the trailing ones carry little
//!   of the distances and cost time).
//! - Initial centres (3.1.2): for each of the first `K` principal components
//!   (feature columns), the vertex with the largest `|coefficient|` in that
//!   column (ties: smallest index), skipping vertices already picked; when
//!   `K` exceeds the number of columns, the remaining centres are chosen by
//!   farthest-point selection (the vertex whose L_p distance to its nearest
//!   centre is largest, ties: smallest index).
//! - Assignment: nearest centre by L_p distance (ties: smallest cluster),
//!   computed in parallel, one vertex per item. For the metrics (`p = 1`,
//!   and `p = 2` on the root) a vertex whose bounds prove that its centre
//!   is still the nearest (Hamerly's: its distance to its centre and to
//!   any other one, carried across the centres' moves by the triangle
//!   inequality, and half the distance from its centre to the next) is not
//!   searched, and a searched one skips the centres more than twice as far
//!   from its centre as it is: the labels are those of searching every
//!   vertex and centre.
//! - Update: the centre minimising the sum of L_p distances^p, which is
//!   separable by dimension: per-dimension median for `p <= 1` (the L1
//!   optimum; for `p < 1` an approximation), mean for `p = 2`, otherwise the
//!   1-D minimiser of `sum |x - c|^p` by golden-section search (convex for
//!   `p > 1`). Each centre is computed sequentially over its members in
//!   vertex order, centres in parallel. An empty cluster keeps its centre,
//!   and so does one whose members did not change.
//! - Stop when no label changes, or after [`MAX_ITERATIONS`].

use rayon::prelude::*;

use super::distance::{lp_pow, lp_pow_or_over, lp_pow_within};
use super::input::Points;

/// Iteration cap.
pub const MAX_ITERATIONS: usize = 50;

/// The number of feature columns the distance-based methods use for `k`
/// clusters.
pub fn used_dims(dim: usize, k: usize) -> usize {
    dim.min((3 * k).max(24))
}

/// k-means labels (`0..k`, possibly with empty clusters) of the points.
pub fn kmeans(points: &Points, k: usize, p: f64) -> Vec<u32> {
    kmeans_with(points, k, p, true)
}

/// [`kmeans`], its assignments pruned by bounds (`prune`, for the metrics)
/// or not: the same labels either way.
pub(super) fn kmeans_with(points: &Points, k: usize, p: f64, prune: bool) -> Vec<u32> {
    let n = points.n;
    if n == 0 {
        return Vec::new();
    }
    let k = k.clamp(1, n);
    let pts = points.truncated(used_dims(points.dim, k));
    let dim = pts.dim;
    let init = initial_centres(&pts, k, p);
    let mut centres: Vec<f64> = init.iter().flat_map(|&v| pts.row(v).to_vec()).collect();
    let mut labels = vec![u32::MAX; n];
    let mut bounds = (metric(p) && prune).then(|| vec![Bounds::NONE; n]);
    let mut before = labels.clone();
    for _ in 0..MAX_ITERATIONS {
        let changed = match bounds.as_mut() {
            Some(b) => assign_pruned(&pts, &centres, k, p, &mut labels, b),
            None => assign(&pts, &centres, k, p, &mut labels),
        };
        if changed == 0 {
            break;
        }
        // A cluster that no vertex entered or left keeps its centre (the
        // same members would give the same one).
        let mut touched = vec![false; k];
        for (&was, &is) in before.iter().zip(&labels) {
            if was != is {
                for l in [was, is] {
                    if let Some(t) = touched.get_mut(l as usize) {
                        *t = true;
                    }
                }
            }
        }
        before.copy_from_slice(&labels);
        let members = members_of(&labels, k);
        let new: Vec<Option<Vec<f64>>> = (0..k)
            .into_par_iter()
            .map(|c| {
                let m = &members[c];
                if m.is_empty() || !touched[c] {
                    return None;
                }
                // The members' values column by column, each column's in
                // vertex order, `STRIP` columns at a time (a member's row
                // read once a strip), as keys in `f64::total_cmp`'s order.
                const STRIP: usize = 8;
                let len = m.len();
                let mut cols = vec![0i64; len * STRIP.min(dim)];
                let mut centre = Vec::with_capacity(dim);
                for j0 in (0..dim).step_by(STRIP) {
                    let width = STRIP.min(dim - j0);
                    for (i, &v) in m.iter().enumerate() {
                        let row = &pts.row(v as usize)[j0..j0 + width];
                        for (j, &x) in row.iter().enumerate() {
                            cols[j * len + i] = key(x);
                        }
                    }
                    for column in cols.chunks_exact_mut(len).take(width) {
                        centre.push(centre_1d(column, p));
                    }
                }
                Some(centre)
            })
            .collect();
        // How far each centre moved (true distances).
        let mut moved = vec![0.0; k];
        for (c, nc) in new.into_iter().enumerate() {
            if let Some(nc) = nc {
                let old = &mut centres[c * dim..(c + 1) * dim];
                if bounds.is_some() {
                    moved[c] = root(lp_pow(old, &nc, p), p);
                }
                old.copy_from_slice(&nc);
            }
        }
        if let Some(b) = bounds.as_mut() {
            widen(b, &labels, &moved);
        }
    }
    labels
}

/// Relative slack of the pruning's comparisons (of the scale of the
/// distances and moves that went into a bound): far above the rounding of
/// a distance summed over the feature columns and of the bounds' updates,
/// so that a vertex is passed over only when its centre is surely the
/// nearest.
const SLACK: f64 = 1e-9;

/// Whether the `p`-th root of [`lp_pow`] is a metric the pruning may use.
fn metric(p: f64) -> bool {
    p == 1.0 || p == 2.0
}

/// The distance of an [`lp_pow`] sum (`p` 1 or 2).
fn root(s: f64, p: f64) -> f64 {
    if p == 2.0 {
        s.sqrt()
    } else {
        s
    }
}

/// A vertex's bounds between assignments (true distances).
#[derive(Debug, Clone, Copy)]
struct Bounds {
    /// At least the distance to its centre.
    upper: f64,
    /// At most the distance to any other centre.
    lower: f64,
    /// The size of the distances and moves that went into both, for the
    /// slack of their rounding.
    scale: f64,
}

impl Bounds {
    /// Nothing known.
    const NONE: Bounds = Bounds {
        upper: f64::INFINITY,
        lower: 0.0,
        scale: 0.0,
    };
}

/// The bounds after the centres moved by `moved`: a vertex's centre may
/// be that much farther, any other as much nearer as the farthest moved.
fn widen(bounds: &mut [Bounds], labels: &[u32], moved: &[f64]) {
    let (mut first, mut at, mut second) = (0.0f64, usize::MAX, 0.0f64);
    for (c, &m) in moved.iter().enumerate() {
        if m > first {
            (second, first, at) = (first, m, c);
        } else if m > second {
            second = m;
        }
    }
    bounds.par_iter_mut().zip(labels).for_each(|(b, &l)| {
        let own = moved.get(l as usize).copied().unwrap_or(f64::INFINITY);
        let other = if l as usize == at { second } else { first };
        b.upper += own;
        b.lower -= other;
        b.scale += own + other;
    });
}

/// [`assign`] that passes over the vertices whose bounds prove their
/// centre the nearest, and keeps the bounds (`p` 1 or 2): the same labels.
///
/// A vertex is passed over when its upper bound is below both its lower
/// bound and half the distance from its centre to the next (then every
/// other centre is farther by the triangle inequality), first as carried,
/// then with the distance to its centre computed. Otherwise it is searched
/// as by [`assign`] (the same sums, so the same label), passing over the
/// centres at more than twice its distance from its own centre (Elkan's
/// test: they are farther than its own), and its bounds are the distance
/// found and the least of the other centres' distances, partial sums that
/// passed the best, or triangle-inequality bounds of those passed over.
fn assign_pruned(
    pts: &Points,
    centres: &[f64],
    k: usize,
    p: f64,
    labels: &mut [u32],
    bounds: &mut [Bounds],
) -> usize {
    let dim = pts.dim;
    let centre = |c: usize| &centres[c * dim..(c + 1) * dim];
    // The distances between the centres, and half of each centre's to its nearest other.
    let between: Vec<f64> = (0..k * k)
        .into_par_iter()
        .map(|i| {
            let (a, c) = (i / k, i % k);
            if a == c {
                0.0
            } else {
                root(lp_pow(centre(a), centre(c), p), p)
            }
        })
        .collect();
    let half: Vec<f64> = (0..k)
        .map(|a| {
            let nearest = (0..k)
                .filter(|&c| c != a)
                .map(|c| between[a * k + c])
                .fold(f64::INFINITY, f64::min);
            0.5 * nearest
        })
        .collect();
    labels
        .par_iter_mut()
        .zip(bounds.par_iter_mut())
        .enumerate()
        .map(|(v, (l, b))| {
            let x = pts.row(v);
            let a = *l as usize;
            let mut best = (f64::INFINITY, 0u32);
            // Its centre's distances to the others, and its own to it.
            let mut own = None;
            if a < k {
                let far = b.lower.max(half[a]);
                if b.upper + SLACK * (b.scale + half[a]) < far {
                    return 0;
                }
                best = (lp_pow(x, centre(a), p), *l);
                let upper = root(best.0, p);
                if upper + SLACK * (upper + b.scale + half[a]) < far {
                    b.upper = upper;
                    return 0;
                }
                own = Some((&between[a * k..(a + 1) * k], upper));
            }
            // Lower bound of every other centre's sum.
            let mut second = f64::INFINITY;
            // A centre at least twice the distance to the vertex's own from
            // it is farther than the own (the triangle inequality), so it is
            // not searched and its bound is that difference; the margin
            // keeps that true of the sums as rounded, ties included.
            for c in 0..k {
                if c as u32 == best.1 && best.0.is_finite() {
                    continue;
                }
                if let Some((from_own, upper)) = own {
                    let lower = from_own[c] - upper - SLACK * (from_own[c] + upper);
                    if lower > upper {
                        second = second.min(if p == 2.0 { lower * lower } else { lower });
                        continue;
                    }
                }
                match lp_pow_or_over(x, centre(c), p, best.0) {
                    Ok(d) if d < best.0 || (d == best.0 && (c as u32) < best.1) => {
                        second = second.min(best.0);
                        best = (d, c as u32);
                    }
                    Ok(d) | Err(d) => second = second.min(d),
                }
            }
            let (upper, lower) = (root(best.0, p), root(second, p));
            *b = Bounds {
                upper,
                lower,
                scale: if lower.is_finite() {
                    upper + lower
                } else {
                    upper
                },
            };
            let changed = *l != best.1;
            *l = best.1;
            changed as usize
        })
        .sum()
}

/// The initial centres (vertex indices, distinct when the points allow).
pub fn initial_centres(pts: &Points, k: usize, p: f64) -> Vec<usize> {
    let n = pts.n;
    let k = k.min(n);
    let mut chosen: Vec<usize> = Vec::with_capacity(k);
    let mut taken = vec![false; n];
    for col in 0..k.min(pts.dim) {
        let mut best: Option<(f64, usize)> = None;
        for (v, _) in taken.iter().enumerate().filter(|(_, t)| !**t) {
            let a = pts.row(v)[col].abs();
            if best.is_none_or(|(b, _)| a > b) {
                best = Some((a, v));
            }
        }
        if let Some((_, v)) = best {
            taken[v] = true;
            chosen.push(v);
        }
    }
    if chosen.len() < k {
        // Farthest-point selection for the rest.
        let mut nearest: Vec<f64> = (0..n)
            .into_par_iter()
            .map(|v| {
                chosen
                    .iter()
                    .map(|&c| lp_pow(pts.row(v), pts.row(c), p))
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        while chosen.len() < k {
            let mut best: Option<(f64, usize)> = None;
            for v in 0..n {
                if !taken[v] && best.is_none_or(|(b, _)| nearest[v] > b) {
                    best = Some((nearest[v], v));
                }
            }
            let Some((_, c)) = best else { break };
            taken[c] = true;
            chosen.push(c);
            nearest.par_iter_mut().enumerate().for_each(|(v, d)| {
                *d = d.min(lp_pow(pts.row(v), pts.row(c), p));
            });
        }
    }
    chosen
}

/// Nearest-centre assignment; returns the number of labels changed.
///
/// The nearest centre (ties: the smallest cluster) is found with the
/// vertex's current centre as the first bound: another centre's distance
/// stops being summed once it exceeds the best so far ([`lp_pow_within`]).
/// The sums that finish are [`lp_pow`]'s bits, so the labels are those of
/// computing every distance in full.
pub(super) fn assign(pts: &Points, centres: &[f64], k: usize, p: f64, labels: &mut [u32]) -> usize {
    let dim = pts.dim;
    let centre = |c: usize| &centres[c * dim..(c + 1) * dim];
    labels
        .par_iter_mut()
        .enumerate()
        .map(|(v, l)| {
            let x = pts.row(v);
            let mut best = match (*l as usize) < k {
                true => (lp_pow(x, centre(*l as usize), p), *l),
                false => (f64::INFINITY, 0u32),
            };
            for c in 0..k {
                if c as u32 == best.1 && best.0.is_finite() {
                    continue;
                }
                if let Some(d) = lp_pow_within(x, centre(c), p, best.0) {
                    if d < best.0 || (d == best.0 && (c as u32) < best.1) {
                        best = (d, c as u32);
                    }
                }
            }
            let changed = *l != best.1;
            *l = best.1;
            changed as usize
        })
        .sum()
}

/// The members of each cluster, in vertex order.
pub(crate) fn members_of(labels: &[u32], k: usize) -> Vec<Vec<u32>> {
    let mut m = vec![Vec::new(); k];
    for (v, &l) in labels.iter().enumerate() {
        if let Some(list) = m.get_mut(l as usize) {
            list.push(v as u32);
        }
    }
    m
}

/// The 1-D minimiser of `sum |x - c|^p` over the values of `keys`
/// (non-empty; reordered).
fn centre_1d(keys: &mut [i64], p: f64) -> f64 {
    if p <= 1.0 {
        return median(keys);
    }
    let vals = || keys.iter().map(|&k| value(k));
    let n = keys.len() as f64;
    if p == 2.0 {
        return vals().sum::<f64>() / n;
    }
    let (mut lo, mut hi) = vals().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    let f = |c: f64| vals().map(|x| (x - c).abs().powf(p)).sum::<f64>();
    let g = 0.618_033_988_749_894_9;
    let mut a = hi - g * (hi - lo);
    let mut b = lo + g * (hi - lo);
    let (mut fa, mut fb) = (f(a), f(b));
    for _ in 0..60 {
        if hi - lo <= 1e-12 * (hi.abs() + lo.abs()).max(1e-300) {
            break;
        }
        if fa <= fb {
            hi = b;
            b = a;
            fb = fa;
            a = hi - g * (hi - lo);
            fa = f(a);
        } else {
            lo = a;
            a = b;
            fa = fb;
            b = lo + g * (hi - lo);
            fb = f(b);
        }
    }
    0.5 * (lo + hi)
}

/// `x` as a key whose integer order is `f64::total_cmp`'s: the magnitude
/// bits of a negative value flipped (an involution). The columns are
/// gathered as keys and the medians selected on them: integer comparisons
/// (horse-gallop's encode, one thread: 31.13 G instructions with the
/// floats selected by `total_cmp`, 30.79 G with keys).
#[inline]
fn key(x: f64) -> i64 {
    flip_negative(x.to_bits() as i64)
}

/// The value of a [`key`].
#[inline]
fn value(k: i64) -> f64 {
    f64::from_bits(flip_negative(k) as u64)
}

/// The bits below the sign flipped if the sign is set.
#[inline]
fn flip_negative(b: i64) -> i64 {
    b ^ (((b >> 63) as u64) >> 1) as i64
}

/// The median of the values of `keys` (the mean of the two middle values
/// for an even count; non-empty, reordered).
fn median(keys: &mut [i64]) -> f64 {
    let n = keys.len();
    let mid = n / 2;
    let (lower, m, _) = keys.select_nth_unstable(mid);
    let m = value(*m);
    if n % 2 == 1 {
        return m;
    }
    let below = lower.iter().copied().max().map_or(f64::NEG_INFINITY, value);
    0.5 * (below + m)
}

#[cfg(test)]
mod tests {
    use super::{key, median, value};

    #[test]
    fn the_median_of_keys_is_that_of_sorted_floats() {
        let mut x = 12345u64;
        let mut keys = Vec::new();
        for n in [1usize, 2, 3, 10, 11, 200, 201] {
            let vals: Vec<f64> = (0..n)
                .map(|i| {
                    x = x
                        .wrapping_mul(6_364_136_223_846_793_005)
                        .wrapping_add(1_442_695_040_888_963_407);
                    match i % 7 {
                        0 => 0.0,
                        1 => -0.0,
                        _ => ((x >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 1e3,
                    }
                })
                .collect();
            let mut sorted = vals.clone();
            sorted.sort_by(f64::total_cmp);
            let want = if n % 2 == 1 {
                sorted[n / 2]
            } else {
                0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
            };
            assert!(vals.iter().all(|&x| value(key(x)).to_bits() == x.to_bits()));
            keys.clear();
            keys.extend(vals.iter().map(|&x| key(x)));
            assert_eq!(median(&mut keys), want, "{n} values");
        }
    }
}
