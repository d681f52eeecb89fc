//! Rate control: the smallest file whose KG error, measured by decoding it,
//! is at most the target (`--kg P`), and the cluster count that makes it
//! smallest (`--clusters auto`).
//!
//! It works on any [`RateModel`] (the encoder's is `crate::model::Model`,
//! one clustering with its PCAs) and imports nothing from the pipeline, so
//! that it can be tested against a closed-form model (see the tests).
//!
//! For a clustering, the search runs over *truncation levels* (one global
//! threshold on each component's energy per coded value, see
//! [`RateModel::levels`], so that every cluster's basis size follows from one
//! number) and, for each level, over the coefficient step that spends the
//! rest of the error budget on quantisation.
//!
//! Decoding a candidate to measure its KG error costs about twice as much as
//! building it, so levels are first compared on built but undecoded files
//! whose step comes from the quantisation noise model
//! ([`RateModel::step_for_quantization_kg`]) corrected by a *step scale* that
//! earlier measurements calibrated ([`Hint`]). Only the level that wins is
//! decoded and its step tuned until the measured error sits just under the
//! target; [`Effort::Full`] then also walks the neighbouring levels with
//! every candidate decoded. Every file a search returns was decoded and
//! measured. All parallel evaluations are collected in a fixed order, so the
//! result does not depend on the number of threads.

use rayon::prelude::*;
use std::collections::BTreeMap;

/// What the rate control needs of a clustering: its truncation levels, the
/// error they and the quantisation step cause, and candidate files built
/// and measured. Implementations must be deterministic: the same call gives
/// the same answer, from any thread.
pub trait RateModel: Sync {
    /// What [`RateModel::measure`] may fail with.
    type Error: Send;

    /// Number of clusters.
    fn cluster_count(&self) -> usize;

    /// Largest basis size each cluster has.
    fn max_sizes(&self) -> Vec<usize>;

    /// Truncation thresholds, from coarse to fine (see
    /// [`RateModel::sizes_at`]); empty if no cluster has a component.
    fn levels(&self) -> Vec<f64>;

    /// Basis size per cluster at truncation threshold `threshold`.
    fn sizes_at(&self, threshold: f64) -> Vec<usize>;

    /// The KG error (percent) that truncation alone causes with `sizes[c]`
    /// basis vectors in cluster `c`.
    fn truncation_kg(&self, sizes: &[usize]) -> f64;

    /// The coefficient step that gives a quantisation KG error of about
    /// `kg` percent with basis sizes `sizes` (a noise model: the search
    /// calibrates it by measurement).
    fn step_for_quantization_kg(&self, sizes: &[usize], kg: f64) -> f64;

    /// The file that basis sizes `sizes` and coefficient step `step` give.
    fn build(&self, sizes: &[usize], step: f64) -> Vec<u8>;

    /// The KG error (percent) of a built file, measured by decoding it.
    fn measure(&self, bytes: &[u8]) -> Result<f64, Self::Error>;
}

/// How much work a search spends on a clustering.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Effort {
    /// Levels compared on undecoded files, the winner decoded and tuned:
    /// what the cluster-count descent and the refinement rounds use.
    Estimate,
    /// As [`Effort::Estimate`], then a unit descent over the levels around
    /// the winner with every candidate decoded and tuned.
    Full,
}

/// What a search learned about the noise model, for the next search to
/// start from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hint {
    /// The step that measured a quantisation error `q`, over the step that
    /// [`RateModel::step_for_quantization_kg`] gives for `q` (the model is a
    /// little pessimistic: about 1.03).
    pub step_scale: f64,
    /// Truncation KG error of the chosen level over the target: where the
    /// next search starts its scan.
    pub truncation: f64,
}

impl Default for Hint {
    fn default() -> Self {
        Hint {
            step_scale: 1.03,
            truncation: 0.4,
        }
    }
}

/// One built, decoded and measured file.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// Basis size per cluster.
    pub sizes: Vec<usize>,
    /// Coefficient step.
    pub step: f64,
    /// The file.
    pub bytes: Vec<u8>,
    /// Its measured KG error (percent).
    pub kg: f64,
}

/// What a search returns.
#[derive(Debug, Clone)]
pub struct Searched {
    /// The chosen file.
    pub candidate: Candidate,
    /// For the next search.
    pub hint: Hint,
    /// The truncation level of the chosen file (`None` with fixed sizes).
    pub level: Option<usize>,
}

/// A candidate with the step scale its measurement calibrated.
#[derive(Debug, Clone)]
struct Tuned {
    candidate: Candidate,
    step_scale: f64,
}

/// The quantisation error (KG percent) a level is aimed at: what is left
/// of 99.5% of the target after truncation; `None` if truncation alone
/// takes it.
fn quantization_goal(kg_pca: f64, target: f64) -> Option<f64> {
    // Written so that a NaN (an animation that does not move: the KG
    // denominator is zero) goes on to be built and measured.
    let aim = target * 0.995;
    if kg_pca >= aim {
        None
    } else {
        Some((aim * aim - kg_pca * kg_pca).sqrt())
    }
}

/// For the basis sizes `sizes`, the coarsest coefficient step whose decoded
/// KG error is at most `target`, starting from the noise model's step times
/// `step_scale`; `None` if truncation alone misses the target.
fn tune<M: RateModel>(
    model: &M,
    sizes: &[usize],
    target: f64,
    step_scale: f64,
) -> Result<Option<Tuned>, M::Error> {
    let kg_pca = model.truncation_kg(sizes);
    let Some(q_goal) = quantization_goal(kg_pca, target) else {
        return Ok(None);
    };
    let mut step = model.step_for_quantization_kg(sizes, q_goal) * step_scale;
    let mut best: Option<Tuned> = None;
    for round in 0..12 {
        let bytes = model.build(sizes, step);
        let kg = model.measure(&bytes)?;
        let feasible = kg <= target;
        // Quantisation error grows about linearly with the step: aim the
        // next step at the goal from this measurement.
        let q_now = (kg * kg - kg_pca * kg_pca).max(1e-12).sqrt();
        if feasible
            && best
                .as_ref()
                .is_none_or(|b| bytes.len() < b.candidate.bytes.len())
        {
            let scale = step / model.step_for_quantization_kg(sizes, q_now).max(1e-300);
            best = Some(Tuned {
                candidate: Candidate {
                    sizes: sizes.to_vec(),
                    step,
                    bytes,
                    kg,
                },
                step_scale: scale.clamp(0.5, 2.0),
            });
        }
        let ratio = (q_goal / q_now).clamp(0.5, 2.0);
        if feasible && (ratio < 1.02 || round >= 3) {
            break;
        }
        step *= if feasible { ratio } else { ratio.min(0.98) };
    }
    Ok(best)
}

/// The size of the file that basis sizes `sizes` give at the step the
/// calibrated noise model picks for the target, without decoding it;
/// `usize::MAX` if truncation alone misses the target.
fn estimate<M: RateModel>(model: &M, sizes: &[usize], target: f64, step_scale: f64) -> usize {
    let kg_pca = model.truncation_kg(sizes);
    match quantization_goal(kg_pca, target) {
        None => usize::MAX,
        Some(q_goal) => {
            let step = model.step_for_quantization_kg(sizes, q_goal) * step_scale;
            model.build(sizes, step).len()
        }
    }
}

fn finish<M: RateModel>(model: &M, t: Tuned, level: Option<usize>, target: f64) -> Searched {
    let truncation = model.truncation_kg(&t.candidate.sizes) / target;
    Searched {
        hint: Hint {
            step_scale: t.step_scale,
            truncation,
        },
        level,
        candidate: t.candidate,
    }
}

/// The `--kg` search for one clustering with the given effort, starting
/// from what an earlier search learned. `fixed_n` pins every cluster's
/// basis size (capped by what the cluster has). `None` if no setting
/// reaches the target; every file returned was decoded and measured at
/// most `target`.
pub fn search<M: RateModel>(
    model: &M,
    target: f64,
    fixed_n: Option<usize>,
    effort: Effort,
    hint: Hint,
) -> Result<Option<Searched>, M::Error> {
    let levels = model.levels();
    if fixed_n.is_some() || levels.is_empty() {
        let sizes: Vec<usize> = match fixed_n {
            Some(n) => model.max_sizes().iter().map(|&m| n.min(m)).collect(),
            None => vec![0; model.cluster_count()],
        };
        let tuned = tune(model, &sizes, target, hint.step_scale)?;
        return Ok(tuned.map(|t| finish(model, t, None, target)));
    }
    let last = levels.len() - 1;
    let sizes_of = |level: usize| model.sizes_at(levels[level.min(last)]);
    let trunc = |l: usize| model.truncation_kg(&sizes_of(l));
    // The coarsest level that leaves room for quantisation.
    let first = (0..=last)
        .find(|&l| trunc(l) < target * 0.9)
        .unwrap_or(last);
    // Start where the last search ended (truncation decreases with the level).
    let start = (first..=last)
        .find(|&l| trunc(l) <= hint.truncation * target)
        .unwrap_or(last);

    // Compass search on the estimated size: steps of `d` levels, halved
    // when neither neighbour improves.
    let mut estimated: BTreeMap<usize, usize> = BTreeMap::new();
    let estimate_many = |ls: Vec<usize>, estimated: &mut BTreeMap<usize, usize>| {
        let todo: Vec<usize> = ls
            .into_iter()
            .filter(|l| !estimated.contains_key(l))
            .collect();
        let sizes: Vec<usize> = todo
            .par_iter()
            .map(|&l| estimate(model, &sizes_of(l), target, hint.step_scale))
            .collect();
        estimated.extend(todo.into_iter().zip(sizes));
    };
    let best_estimated = |estimated: &BTreeMap<usize, usize>| {
        estimated
            .iter()
            .min_by_key(|(l, n)| (**n, **l))
            .map(|(l, _)| *l)
            .unwrap_or(start)
    };
    let mut d = (start / 24).max(1);
    let neighbours = |at: usize, d: usize| -> Vec<usize> {
        [at.saturating_sub(d).max(first), (at + d).min(last)]
            .into_iter()
            .filter(|&l| l != at)
            .collect()
    };
    estimate_many(
        std::iter::once(start).chain(neighbours(start, d)).collect(),
        &mut estimated,
    );
    loop {
        let at = best_estimated(&estimated);
        let before = estimated.len();
        estimate_many(neighbours(at, d), &mut estimated);
        if best_estimated(&estimated) != at {
            continue;
        }
        if estimated.len() == before {
            if d == 1 {
                break;
            }
            d = d.div_ceil(2);
        }
    }

    // Decode and tune the best estimated level (the next if it cannot reach
    // the target).
    let mut order: Vec<(usize, usize)> = estimated
        .iter()
        .filter(|(_, n)| **n != usize::MAX)
        .map(|(l, n)| (*n, *l))
        .collect();
    order.sort_unstable();
    let mut chosen = None;
    for &(_, l) in &order {
        if let Some(c) = tune(model, &sizes_of(l), target, hint.step_scale)? {
            chosen = Some((l, c));
            break;
        }
    }
    let (mut level, mut best) = match chosen {
        Some(x) => x,
        None => {
            // Nothing estimated can reach the target: the finest level.
            match tune(model, &sizes_of(last), target, hint.step_scale)? {
                Some(t) => (last, t),
                None => return Ok(None),
            }
        }
    };
    if effort == Effort::Full {
        // Unit descent over the levels around it, every candidate measured.
        let key = |t: &Tuned| {
            (
                t.candidate.bytes.len(),
                t.candidate.sizes.iter().sum::<usize>(),
            )
        };
        let mut tried: BTreeMap<usize, ()> = BTreeMap::new();
        tried.insert(level, ());
        loop {
            let around: Vec<usize> = [level.saturating_sub(1), level + 1]
                .into_iter()
                .filter(|&l| l >= first && l <= last && !tried.contains_key(&l))
                .collect();
            if around.is_empty() {
                break;
            }
            let scale = best.step_scale;
            let results: Vec<Result<Option<Tuned>, M::Error>> = around
                .par_iter()
                .map(|&l| tune(model, &sizes_of(l), target, scale))
                .collect();
            let mut moved = false;
            for (l, r) in around.into_iter().zip(results) {
                tried.insert(l, ());
                if let Some(c) = r? {
                    if key(&c) < key(&best) {
                        best = c;
                        level = l;
                        moved = true;
                    }
                }
            }
            if !moved {
                break;
            }
        }
    }
    Ok(Some(finish(model, best, Some(level), target)))
}

/// `--clusters auto`: a descent over the cluster count on the compressed
/// size (thesis 3.4, 4.1). Counts grow geometrically (1, 2, 3, 4, 6, 8, 11,
/// 16, ...) until two in a row are larger than the best, then unit steps
/// refine around the best. `at(k)` encodes with `k` clusters (counts are
/// tried one after the other, so `at` may carry state from one to the
/// next); `size` is what is minimised. Only the best result is kept.
pub fn descend_cluster_count<T, E>(
    vertex_count: usize,
    mut at: impl FnMut(usize) -> Result<T, E>,
    size: impl Fn(&T) -> usize,
) -> Result<(T, usize), E> {
    let max_k = vertex_count.clamp(1, 256);
    let mut sizes: BTreeMap<usize, usize> = BTreeMap::new();
    let mut best: Option<(usize, usize, T)> = None;
    let mut eval = |k: usize| -> Result<usize, E> {
        if let Some(&n) = sizes.get(&k) {
            return Ok(n);
        }
        let t = at(k)?;
        let n = size(&t);
        sizes.insert(k, n);
        if best.as_ref().is_none_or(|b| n < b.0) {
            best = Some((n, k, t));
        }
        Ok(n)
    };
    let mut best_n = (eval(1)?, 1usize);
    let mut worse = 0;
    let mut k = 1usize;
    while worse < 2 && k < max_k {
        k = ((k as f64 * 1.4).round() as usize).max(k + 1).min(max_k);
        let n = eval(k)?;
        if n < best_n.0 {
            best_n = (n, k);
            worse = 0;
        } else {
            worse += 1;
        }
    }
    // Unit steps around the best, while they improve.
    for dir in [-1i64, 1] {
        let mut k = best_n.1 as i64;
        loop {
            k += dir;
            if k < 1 || k as usize > max_k {
                break;
            }
            let n = eval(k as usize)?;
            if n < best_n.0 {
                best_n = (n, k as usize);
            } else {
                break;
            }
        }
    }
    let (_, k, t) = best.expect("the best count was evaluated");
    debug_assert_eq!(k, best_n.1);
    Ok((t, k))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Components per cluster.
    const N: usize = 12;
    /// Eigenvalue decay from one component to the next.
    const DECAY: f64 = 0.6;
    /// Measured quantisation error over the noise model's (the model is a
    /// little optimistic, as the real one can be).
    const NOISE: f64 = 1.1;
    /// Quantisation KG error per unit step and root coded value.
    const Q: f64 = 0.001;

    /// A closed-form model: cluster `c` has `members[c]` vertices and
    /// eigenvalues `scale[c] * DECAY^k`; truncation leaves the root of the
    /// energy left out; quantisation adds `NOISE * Q * step * sqrt(values)`
    /// in quadrature, and `floor` stands for an error no setting removes.
    /// A file is its sizes and step followed by zeros up to a length that
    /// grows with the coded values and the fineness of the step.
    struct Fake {
        members: Vec<usize>,
        /// `eigen[c][k]`, computed once (so that every use sees the same bits).
        eigen: Vec<Vec<f64>>,
        floor: f64,
    }

    impl Fake {
        fn new(floor: f64) -> Fake {
            let eigen = [4.0, 9.0, 1.0]
                .iter()
                .map(|s| (0..N).map(|k| s * DECAY.powi(k as i32)).collect())
                .collect();
            Fake {
                members: vec![50, 200, 20],
                eigen,
                floor,
            }
        }

        fn cost(&self, c: usize) -> f64 {
            (self.members[c] + 30) as f64
        }

        fn eigen(&self, c: usize, k: usize) -> f64 {
            self.eigen[c][k]
        }

        fn values(&self, sizes: &[usize]) -> f64 {
            1.0 + (0..sizes.len())
                .map(|c| sizes[c] as f64 * self.cost(c))
                .sum::<f64>()
        }

        fn len(&self, sizes: &[usize], step: f64) -> usize {
            let bits = self.values(sizes) * (1.0 + 100.0 / step).log2();
            16 + (bits / 8.0).ceil() as usize
        }

        fn kg(&self, sizes: &[usize], step: f64) -> f64 {
            let t = self.truncation_kg(sizes);
            let q = NOISE * Q * step * self.values(sizes).sqrt();
            (t * t + q * q + self.floor * self.floor).sqrt()
        }

        /// The smallest file meeting `target` over every level, each at the
        /// coarsest step that meets it: what the search should find.
        fn best_len(&self, target: f64) -> usize {
            self.levels()
                .iter()
                .filter_map(|&th| {
                    let sizes = self.sizes_at(th);
                    let t = self.truncation_kg(&sizes);
                    let room = target * target - t * t - self.floor * self.floor;
                    (room > 0.0).then(|| {
                        let step = room.sqrt() / (NOISE * Q * self.values(&sizes).sqrt());
                        self.len(&sizes, step)
                    })
                })
                .min()
                .expect("some level reaches the target")
        }
    }

    impl RateModel for Fake {
        type Error = String;

        fn cluster_count(&self) -> usize {
            self.members.len()
        }

        fn max_sizes(&self) -> Vec<usize> {
            vec![N; self.members.len()]
        }

        fn levels(&self) -> Vec<f64> {
            let mut all: Vec<f64> = (0..self.members.len())
                .flat_map(|c| (0..N).map(move |k| (c, k)))
                .map(|(c, k)| self.eigen(c, k) / self.cost(c))
                .collect();
            all.sort_by(|a, b| b.total_cmp(a));
            all
        }

        fn sizes_at(&self, threshold: f64) -> Vec<usize> {
            (0..self.members.len())
                .map(|c| {
                    (0..N)
                        .take_while(|&k| self.eigen(c, k) / self.cost(c) >= threshold)
                        .count()
                })
                .collect()
        }

        fn truncation_kg(&self, sizes: &[usize]) -> f64 {
            (0..sizes.len())
                .flat_map(|c| (sizes[c]..N).map(move |k| (c, k)))
                .map(|(c, k)| self.eigen(c, k))
                .sum::<f64>()
                .sqrt()
        }

        fn step_for_quantization_kg(&self, sizes: &[usize], kg: f64) -> f64 {
            kg / (Q * self.values(sizes).sqrt())
        }

        fn build(&self, sizes: &[usize], step: f64) -> Vec<u8> {
            let mut bytes = vec![sizes.len() as u8];
            bytes.extend(sizes.iter().map(|&n| n as u8));
            bytes.extend_from_slice(&step.to_le_bytes());
            bytes.resize(self.len(sizes, step).max(bytes.len()), 0);
            bytes
        }

        fn measure(&self, bytes: &[u8]) -> Result<f64, String> {
            let k = *bytes.first().ok_or("empty file")? as usize;
            let sizes: Vec<usize> = bytes[1..=k].iter().map(|&n| n as usize).collect();
            let step = f64::from_le_bytes(bytes[1 + k..9 + k].try_into().unwrap());
            Ok(self.kg(&sizes, step))
        }
    }

    fn search_fake(
        m: &Fake,
        target: f64,
        fixed: Option<usize>,
        effort: Effort,
    ) -> Option<Searched> {
        search(m, target, fixed, effort, Hint::default()).expect("the fake never fails")
    }

    #[test]
    fn search_finds_the_smallest_file_meeting_the_target() {
        let m = Fake::new(0.0);
        for target in [0.05, 0.1, 0.3, 1.0] {
            let best = m.best_len(target);
            for effort in [Effort::Estimate, Effort::Full] {
                let s = search_fake(&m, target, None, effort).expect("reachable");
                let c = &s.candidate;
                assert!(c.kg <= target, "{target} {effort:?}: KG {}", c.kg);
                assert_eq!(
                    m.measure(&c.bytes),
                    Ok(c.kg),
                    "the file is the one measured"
                );
                assert_eq!(c.bytes, m.build(&c.sizes, c.step));
                assert_eq!(m.sizes_at(m.levels()[s.level.unwrap()]), c.sizes);
                // Within the search's step tolerance (2 %) of the optimum.
                let len = c.bytes.len();
                assert!(len >= best, "{target}: {len} below the optimum {best}?");
                let slack = if effort == Effort::Full { 1.02 } else { 1.10 };
                assert!(
                    len as f64 <= best as f64 * slack,
                    "{target} {effort:?}: {len} bytes, optimum {best}"
                );
            }
        }
    }

    #[test]
    fn search_with_fixed_sizes_caps_them_and_tunes_the_step() {
        let m = Fake::new(0.0);
        let s = search_fake(&m, 0.5, Some(N + 5), Effort::Full).expect("reachable");
        assert_eq!(s.candidate.sizes, vec![N; 3]);
        assert_eq!(s.level, None);
        assert!(s.candidate.kg <= 0.5);
        // Too few components: truncation alone misses the target.
        assert!(search_fake(&m, 0.5, Some(1), Effort::Full).is_none());
    }

    #[test]
    fn search_refuses_when_nothing_reaches_the_target() {
        let m = Fake::new(0.2);
        for fixed in [None, Some(N)] {
            for effort in [Effort::Estimate, Effort::Full] {
                assert!(search_fake(&m, 0.1, fixed, effort).is_none());
            }
        }
        // Above the floor: what is returned is honest, and a loose target
        // is reached.
        for target in [0.21, 0.25, 0.4, 1.0] {
            if let Some(s) = search_fake(&m, target, None, Effort::Full) {
                assert!(s.candidate.kg <= target, "{target}: {}", s.candidate.kg);
            }
        }
        assert!(search_fake(&m, 1.0, None, Effort::Full).is_some());
    }

    #[test]
    fn measurement_errors_are_passed_on() {
        struct Broken(Fake);
        impl RateModel for Broken {
            type Error = String;
            fn cluster_count(&self) -> usize {
                self.0.cluster_count()
            }
            fn max_sizes(&self) -> Vec<usize> {
                self.0.max_sizes()
            }
            fn levels(&self) -> Vec<f64> {
                self.0.levels()
            }
            fn sizes_at(&self, threshold: f64) -> Vec<usize> {
                self.0.sizes_at(threshold)
            }
            fn truncation_kg(&self, sizes: &[usize]) -> f64 {
                self.0.truncation_kg(sizes)
            }
            fn step_for_quantization_kg(&self, sizes: &[usize], kg: f64) -> f64 {
                self.0.step_for_quantization_kg(sizes, kg)
            }
            fn build(&self, sizes: &[usize], step: f64) -> Vec<u8> {
                self.0.build(sizes, step)
            }
            fn measure(&self, _: &[u8]) -> Result<f64, String> {
                Err("does not decode".into())
            }
        }
        let r = search(
            &Broken(Fake::new(0.0)),
            0.1,
            None,
            Effort::Full,
            Hint::default(),
        );
        assert_eq!(r.err().as_deref(), Some("does not decode"));
    }

    #[test]
    fn search_is_the_same_for_any_thread_count() {
        let m = Fake::new(0.0);
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let s = search_fake(&m, 0.1, None, Effort::Full).unwrap();
                (s.candidate, s.level, s.hint)
            })
        };
        let one = run(1);
        for threads in [2, 3, 4] {
            assert_eq!(run(threads), one, "{threads} threads");
        }
    }

    #[test]
    fn the_hint_carries_the_calibration_to_the_next_search() {
        let m = Fake::new(0.0);
        let first = search_fake(&m, 0.1, None, Effort::Full).unwrap();
        // The fake's quantisation error is NOISE times the model's: the
        // step scale learned is about 1 / NOISE.
        assert!(
            (first.hint.step_scale * NOISE - 1.0).abs() < 0.05,
            "{:?}",
            first.hint
        );
        let next = search(&m, 0.1, None, Effort::Full, first.hint)
            .unwrap()
            .unwrap();
        assert!(next.candidate.kg <= 0.1);
        assert!(next.candidate.bytes.len() <= first.candidate.bytes.len() + 2);
    }

    /// Sizes over the cluster count with a minimum at `best`, and the calls.
    fn descend(vertex_count: usize, size: impl Fn(usize) -> usize) -> (usize, Vec<usize>) {
        let mut calls = vec![];
        let (t, k) = descend_cluster_count(
            vertex_count,
            |k| {
                calls.push(k);
                Ok::<_, ()>((k, size(k)))
            },
            |t: &(usize, usize)| t.1,
        )
        .unwrap();
        assert_eq!(t.0, k, "the result kept is the best count's");
        (k, calls)
    }

    #[test]
    fn cluster_count_descent_stops_at_the_minimum() {
        for best in [1usize, 2, 7, 9, 23, 60] {
            let (k, calls) = descend(10_000, |k| 1000 + 10 * k.abs_diff(best).pow(2));
            assert_eq!(k, best, "calls {calls:?}");
            let mut unique = calls.clone();
            unique.sort_unstable();
            unique.dedup();
            assert_eq!(unique.len(), calls.len(), "a count tried twice: {calls:?}");
            // Geometric growth: two worse counts past the minimum, then unit
            // steps around it; never the whole range.
            assert!(
                calls.len() <= 2 * best.ilog2() as usize + 12,
                "{best}: {calls:?}"
            );
            assert!(
                calls.iter().all(|&c| c <= best * 2 + 3),
                "{best}: {calls:?}"
            );
        }
    }

    #[test]
    fn cluster_count_descent_is_capped() {
        // Smaller with every cluster: the count stops at the vertex count,
        // and at 256 whatever the vertex count.
        let (k, calls) = descend(5, |k| 1000 - k);
        assert_eq!((k, calls.iter().max().copied()), (5, Some(5)));
        let (k, _) = descend(100_000, |k| 100_000 - k);
        assert_eq!(k, 256);
        // A failing count fails the descent.
        let r = descend_cluster_count(100, |k| if k == 3 { Err("no") } else { Ok(k) }, |_| 1);
        assert_eq!(r.err(), Some("no"));
    }
}
