//! Facility location (thesis 3.1.3): cluster centres ("facilities") are
//! vertices; the total cost of eq. 3.2 is `N_F * C_F + sum over vertices of
//! the L_p distance to their facility`.
//!
//! - Features: the same columns as k-means ([`super::kmeans::used_dims`]).
//! - Candidate facilities: the `K` k-means initial centres (extremal vertices
//!   of the leading components), then vertices drawn with SplitMix64 from the
//!   seed, `min(V, max(64, 16K), 512)` candidates in all.
//! - Clients (whose connection costs are summed): every vertex if `V <=`
//!   [`MAX_CLIENTS`], else that many drawn with SplitMix64.
//! - For a facility cost `C_F`, a greedy local search: open the candidate
//!   with the smallest total connection cost, then repeatedly make the best
//!   improving move among "open a closed candidate" (gain = connection cost
//!   saved - `C_F`) and "close an open facility" (gain = `C_F` - connection
//!   cost added when its clients go to their second-nearest facility), until
//!   no move improves (bounded number of moves).
//! - `C_F` is bisected (geometrically, between `1e-9` and `1` times the cost
//!   of connecting everything to the best single facility, which opens
//!   exactly one) until `K` facilities open; if no cost gives exactly `K`,
//!   the smallest solution with more than `K` is taken and its facilities
//!   closed one at a time (the one whose closing costs least) down to `K`,
//!   or, when every solution has fewer, the largest of them.
//! - Finally every vertex goes to its nearest open facility (ties: smallest
//!   candidate index), facilities ordered by candidate index.
//!
//! The connection-cost sums run sequentially over the clients for each
//! candidate (candidates in parallel), so the result does not depend on the
//! thread count.

use rayon::prelude::*;

use super::distance::lp_dist;
use super::input::Points;
use super::kmeans::{initial_centres, used_dims};
use super::rng::SplitMix64;

/// Largest number of clients whose costs are evaluated.
pub const MAX_CLIENTS: usize = 8192;

/// Facility-location labels (`0..k'`, `k' <= k`).
pub fn facility(points: &Points, k: usize, p: f64, seed: u64) -> Vec<u32> {
    let n = points.n;
    if n == 0 {
        return Vec::new();
    }
    let k = k.clamp(1, n);
    let pts = points.truncated(used_dims(points.dim, k));

    // Candidates.
    let want = n.min((16 * k).max(64)).min(512).max(k);
    let mut cands = initial_centres(&pts, k, p);
    let mut is_cand = vec![false; n];
    for &c in &cands {
        is_cand[c] = true;
    }
    let mut rng = SplitMix64::new(seed ^ 0xFAC1_1175);
    if cands.len() < want {
        for v in rng.sample(n, n.min(want * 2)) {
            if cands.len() >= want {
                break;
            }
            if !is_cand[v] {
                is_cand[v] = true;
                cands.push(v);
            }
        }
    }
    let m = cands.len();
    let clients: Vec<usize> = if n <= MAX_CLIENTS {
        (0..n).collect()
    } else {
        let mut c = rng.sample(n, MAX_CLIENTS);
        c.sort_unstable();
        c
    };
    let nc = clients.len();
    // dist[c * nc + j]: candidate c to client j.
    let mut dist = vec![0.0f64; m * nc];
    dist.par_chunks_mut(nc).enumerate().for_each(|(c, row)| {
        let f = pts.row(cands[c]);
        for (d, &j) in row.iter_mut().zip(&clients) {
            *d = lp_dist(f, pts.row(j), p);
        }
    });
    let solver = Solver { dist: &dist, m, nc };

    let single: f64 = (0..m)
        .map(|c| dist[c * nc..(c + 1) * nc].iter().sum::<f64>())
        .fold(f64::INFINITY, f64::min);
    let mut open = if k == 1 || single.is_nan() || single <= 0.0 {
        solver.solve(f64::INFINITY, k)
    } else {
        let (mut lo, mut hi) = (single * 1e-9, single);
        let mut best_over: Option<Vec<usize>> = None;
        let mut best_under: Option<Vec<usize>> = None;
        let mut exact = None;
        for _ in 0..40 {
            let cost = (lo * hi).sqrt();
            let sol = solver.solve(cost, k);
            let count = sol.len();
            if count == k {
                exact = Some(sol);
                break;
            }
            if count > k {
                lo = cost;
                if best_over.as_ref().is_none_or(|b| count < b.len()) {
                    best_over = Some(sol);
                }
            } else {
                hi = cost;
                if best_under.as_ref().is_none_or(|b| count > b.len()) {
                    best_under = Some(sol);
                }
            }
            if hi / lo < 1.0 + 1e-9 {
                break;
            }
        }
        match (exact, best_over, best_under) {
            (Some(s), _, _) => s,
            (None, Some(mut over), _) => {
                solver.close_down_to(&mut over, k);
                over
            }
            (None, None, Some(under)) => under,
            (None, None, None) => solver.solve(f64::INFINITY, k),
        }
    };
    open.sort_unstable();
    let centres: Vec<usize> = open.iter().map(|&c| cands[c]).collect();
    (0..n)
        .into_par_iter()
        .map(|v| {
            let x = pts.row(v);
            let mut best = (f64::INFINITY, 0u32);
            for (i, &c) in centres.iter().enumerate() {
                let d = lp_dist(x, pts.row(c), p);
                if d < best.0 {
                    best = (d, i as u32);
                }
            }
            best.1
        })
        .collect()
}

struct Solver<'a> {
    dist: &'a [f64],
    m: usize,
    nc: usize,
}

impl Solver<'_> {
    fn row(&self, c: usize) -> &[f64] {
        &self.dist[c * self.nc..(c + 1) * self.nc]
    }

    /// Nearest and second-nearest open facility distance, and the nearest's
    /// index, of every client.
    fn nearest(&self, open: &[usize]) -> (Vec<f64>, Vec<f64>, Vec<usize>) {
        let mut d1 = vec![f64::INFINITY; self.nc];
        let mut d2 = vec![f64::INFINITY; self.nc];
        let mut at = vec![usize::MAX; self.nc];
        for &o in open {
            for (j, &d) in self.row(o).iter().enumerate() {
                if d < d1[j] {
                    d2[j] = d1[j];
                    d1[j] = d;
                    at[j] = o;
                } else if d < d2[j] {
                    d2[j] = d;
                }
            }
        }
        (d1, d2, at)
    }

    /// For each open facility (in `open` order), the connection cost added by
    /// closing it.
    fn close_costs(&self, open: &[usize], d1: &[f64], d2: &[f64], at: &[usize]) -> Vec<f64> {
        open.iter()
            .map(|&o| {
                (0..self.nc)
                    .filter(|&j| at[j] == o)
                    .map(|j| d2[j] - d1[j])
                    .sum()
            })
            .collect()
    }

    /// The open facilities (candidate indices) for facility cost `cost`.
    /// Gives up early (returning the current, larger set) once clearly more
    /// than `k` are open, which is all the bisection needs to know.
    fn solve(&self, cost: f64, k: usize) -> Vec<usize> {
        let first = (0..self.m)
            .map(|c| (self.row(c).iter().sum::<f64>(), c))
            .fold((f64::INFINITY, 0), |a, b| if b.0 < a.0 { b } else { a })
            .1;
        let mut open = vec![first];
        let mut is_open = vec![false; self.m];
        is_open[first] = true;
        let give_up = 2 * k + 8;
        for _ in 0..(4 * self.m + 16) {
            let (d1, d2, at) = self.nearest(&open);
            // Best opening.
            let add = (0..self.m)
                .into_par_iter()
                .map(|c| {
                    if is_open[c] {
                        return f64::NEG_INFINITY;
                    }
                    self.row(c)
                        .iter()
                        .zip(&d1)
                        .map(|(&d, &cur)| (cur - d).max(0.0))
                        .sum::<f64>()
                        - cost
                })
                .collect::<Vec<f64>>();
            let (mut best_gain, mut best_move) = (0.0f64, None);
            for (c, &g) in add.iter().enumerate() {
                if g > best_gain {
                    best_gain = g;
                    best_move = Some((true, c));
                }
            }
            if open.len() > 1 {
                let closing = self.close_costs(&open, &d1, &d2, &at);
                for (i, &inc) in closing.iter().enumerate() {
                    let g = cost - inc;
                    if g > best_gain {
                        best_gain = g;
                        best_move = Some((false, i));
                    }
                }
            }
            match best_move {
                None => break,
                Some((true, c)) => {
                    is_open[c] = true;
                    open.push(c);
                    if open.len() > give_up {
                        break;
                    }
                }
                Some((false, i)) => {
                    is_open[open[i]] = false;
                    open.remove(i);
                }
            }
        }
        open
    }

    /// Closes facilities, the cheapest to close first, until `k` remain.
    fn close_down_to(&self, open: &mut Vec<usize>, k: usize) {
        while open.len() > k.max(1) {
            let (d1, d2, at) = self.nearest(open);
            let costs = self.close_costs(open, &d1, &d2, &at);
            let mut best = 0;
            for (i, &c) in costs.iter().enumerate() {
                if c < costs[best] {
                    best = i;
                }
            }
            open.remove(best);
        }
    }
}
