//! Rate control: the smallest file whose error, measured by decoding it,
//! is at most the target (`--kg P`: the KG error; `--error D`: the mean
//! absolute error over the average edge length), and the cluster count that
//! makes it smallest (`--clusters auto`).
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
//! Levels are planned in KG terms (truncation error and the quantisation
//! noise model are energies). An [`Goal::Edge`] target is planned at the KG
//! error that a file meeting it is expected to have (a prior of the model,
//! then the ratio measured on the files the search decodes); every decision
//! to keep a file is taken on the measured figure of the goal itself.
//!
//! Decoding a candidate to measure its error costs about twice as much as
//! building it, so levels are first compared on built but undecoded files
//! whose step comes from the quantisation noise model
//! ([`RateModel::step_for_quantization_kg`]) corrected by a *step scale* that
//! earlier measurements calibrated ([`Hint`]). Only the level that wins is
//! decoded and its step tuned until the measured error sits just under the
//! target; [`Effort::Full`] then also walks the neighbouring levels with
//! every candidate decoded. Every file a search returns was decoded and
//! measured within the goal, and a search that finds none says so
//! ([`Outcome::Missed`]) with the closest file it measured. [`planned`]
//! gives the sizes and step a search would build first, without building
//! anything (what a clustering's first refinement starts from). All parallel
//! evaluations are collected in a fixed order, so the result does not
//! depend on the number of threads.

use rayon::prelude::*;
use std::collections::BTreeMap;

/// The error figures of a decoded file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measured {
    /// KG error in percent (thesis eq. 2.54).
    pub kg: f64,
    /// Mean absolute coordinate error over the average edge length (thesis
    /// eq. 3.6, applied to the decoded file).
    pub edge: f64,
}

/// What a search aims for: an error measure and the most it may be.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Goal {
    /// KG error (percent) at most this.
    Kg(f64),
    /// Mean absolute error over the average edge length at most this.
    Edge(f64),
}

impl Goal {
    /// The most the error may be.
    pub fn limit(self) -> f64 {
        match self {
            Goal::Kg(x) | Goal::Edge(x) => x,
        }
    }

    /// The goal's figure of a measured file.
    pub fn error(self, m: &Measured) -> f64 {
        match self {
            Goal::Kg(_) => m.kg,
            Goal::Edge(_) => m.edge,
        }
    }

    /// Whether a measured file meets the goal (a NaN figure does not).
    pub fn met(self, m: &Measured) -> bool {
        self.error(m) <= self.limit()
    }
}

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

    /// A prior for the KG error (percent) per unit of [`Measured::edge`]
    /// of a file: what an [`Goal::Edge`] search plans with before it has
    /// measured anything.
    fn kg_per_edge_error(&self) -> f64;

    /// The file that basis sizes `sizes` and coefficient step `step` give;
    /// `None` if the format cannot hold it at any step (the search then
    /// takes these sizes as missing the goal).
    fn build(&self, sizes: &[usize], step: f64) -> Option<Vec<u8>>;

    /// The error figures of a built file, measured by decoding it.
    fn measure(&self, bytes: &[u8]) -> Result<Measured, Self::Error>;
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
    /// Truncation KG error of the chosen level over the (KG) target: where
    /// the next search starts its scan.
    pub truncation: f64,
    /// KG error per unit of edge error measured on the chosen file (`None`:
    /// not measured yet, [`RateModel::kg_per_edge_error`] is used).
    pub kg_per_edge: Option<f64>,
}

impl Default for Hint {
    fn default() -> Self {
        Hint {
            step_scale: 1.03,
            truncation: 0.4,
            kg_per_edge: None,
        }
    }
}

/// One built, decoded and measured file.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// Basis size per cluster.
    pub sizes: Vec<usize>,
    /// Coefficient step asked of the quantiser (a cluster may use a
    /// coarser one, the finest its 16-bit coefficients hold).
    pub step: f64,
    /// The file.
    pub bytes: Vec<u8>,
    /// Its measured errors.
    pub measured: Measured,
}

/// What a search returns when it meets the goal.
#[derive(Debug, Clone)]
pub struct Searched {
    /// The chosen file.
    pub candidate: Candidate,
    /// For the next search.
    pub hint: Hint,
    /// The truncation level of the chosen file (`None` with fixed sizes).
    pub level: Option<usize>,
}

/// The file with the smallest error (in the goal's measure) that a search
/// built and measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Closest {
    /// Basis size per cluster.
    pub sizes: Vec<usize>,
    /// Coefficient step.
    pub step: f64,
    /// Its size in bytes.
    pub len: usize,
    /// Its measured errors.
    pub measured: Measured,
}

impl Closest {
    /// The closer of two (smaller error in `goal`'s measure, then smaller file).
    fn closer(a: Option<Closest>, b: Option<Closest>, goal: Goal) -> Option<Closest> {
        match (a, b) {
            (Some(a), Some(b)) => {
                let key = |c: &Closest| (goal.error(&c.measured), c.len);
                // NaN errors sort last.
                let ka = key(&a);
                let kb = key(&b);
                let b_closer = kb.0 < ka.0
                    || (kb.0 == ka.0 && kb.1 < ka.1)
                    || (ka.0.is_nan() && !kb.0.is_nan());
                if b_closer {
                    Some(b)
                } else {
                    Some(a)
                }
            }
            (a, b) => a.or(b),
        }
    }
}

/// How a search ended.
#[derive(Debug, Clone)]
pub enum Outcome {
    /// A file meeting the goal.
    Met(Searched),
    /// None meets it; the closest file measured, if any was.
    Missed(Option<Closest>),
}

impl Outcome {
    /// The file found, if any.
    pub fn met(self) -> Option<Searched> {
        match self {
            Outcome::Met(s) => Some(s),
            Outcome::Missed(_) => None,
        }
    }
}

/// A candidate with the step scale its measurement calibrated.
#[derive(Debug, Clone)]
struct Tuned {
    candidate: Candidate,
    step_scale: f64,
}

/// What tuning one set of sizes gave: the best file meeting the goal, and
/// the closest file measured.
#[derive(Debug, Clone, Default)]
struct Tune {
    best: Option<Tuned>,
    closest: Option<Closest>,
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

/// The KG error a file meeting `goal` is planned at: the KG target itself,
/// or the edge target times the KG error per edge error measured (or the
/// model's prior).
fn planned_kg<M: RateModel>(model: &M, goal: Goal, hint: &Hint) -> f64 {
    match goal {
        Goal::Kg(kg) => kg,
        Goal::Edge(e) => {
            e * hint
                .kg_per_edge
                .unwrap_or_else(|| model.kg_per_edge_error())
        }
    }
}

/// KG error per edge error of a measured file, if both are usable.
fn kg_per_edge(m: &Measured) -> Option<f64> {
    let r = m.kg / m.edge;
    (r.is_finite() && r > 0.0).then_some(r)
}

/// For the basis sizes `sizes`, the coarsest coefficient step whose decoded
/// error meets `goal`, starting from the noise model's step for the KG
/// error `plan` times `step_scale`. For a KG goal, nothing is built if
/// truncation alone misses the target; an edge goal is measured at least
/// once (its KG plan is an estimate), and the KG error it steers by follows
/// each measurement. `built` is a file of these sizes already built, with
/// its step (an [`estimate`]'s): taken instead of building it again when
/// the first step is that one.
fn tune<M: RateModel>(
    model: &M,
    sizes: &[usize],
    goal: Goal,
    plan: f64,
    step_scale: f64,
    mut built: Option<(f64, Vec<u8>)>,
) -> Result<Tune, M::Error> {
    let kg_pca = model.truncation_kg(sizes);
    let mut out = Tune::default();
    let mut aim = plan;
    let mut q_goal = match (quantization_goal(kg_pca, aim), goal) {
        (Some(q), _) => q,
        (None, Goal::Kg(_)) => return Ok(out),
        (None, Goal::Edge(_)) => 0.5 * aim,
    };
    let mut step = model.step_for_quantization_kg(sizes, q_goal) * step_scale;
    let mut last: Option<Vec<u8>> = None;
    for round in 0..12 {
        let reused = match built.take() {
            Some((at, bytes)) if round == 0 && at.to_bits() == step.to_bits() => Some(bytes),
            _ => None,
        };
        let Some(bytes) = reused.or_else(|| model.build(sizes, step)) else {
            break;
        };
        if last.as_ref() == Some(&bytes) {
            // A finer step gave the same file: the quantiser is at the
            // finest step its 16-bit coefficients hold, nothing finer exists.
            break;
        }
        let measured = model.measure(&bytes)?;
        let closest = Closest {
            sizes: sizes.to_vec(),
            step,
            len: bytes.len(),
            measured,
        };
        out.closest = Closest::closer(out.closest.take(), Some(closest), goal);
        let feasible = goal.met(&measured);
        if let (Goal::Edge(e), Some(r)) = (goal, kg_per_edge(&measured)) {
            aim = e * r;
        }
        let kg = measured.kg;
        // Quantisation error grows about linearly with the step: aim the
        // next step at the goal from this measurement.
        let q_now = (kg * kg - kg_pca * kg_pca).max(1e-12).sqrt();
        if feasible
            && out
                .best
                .as_ref()
                .is_none_or(|b| bytes.len() < b.candidate.bytes.len())
        {
            let scale = step / model.step_for_quantization_kg(sizes, q_now).max(1e-300);
            out.best = Some(Tuned {
                candidate: Candidate {
                    sizes: sizes.to_vec(),
                    step,
                    bytes: bytes.clone(),
                    measured,
                },
                step_scale: scale.clamp(0.5, 2.0),
            });
        }
        match quantization_goal(kg_pca, aim) {
            Some(q) => q_goal = q,
            // Truncation alone takes what the measurement leaves.
            None if !feasible => break,
            None => {}
        }
        let ratio = (q_goal / q_now).clamp(0.5, 2.0);
        if feasible && (ratio < 1.02 || round >= 3) {
            break;
        }
        step *= if feasible { ratio } else { ratio.min(0.98) };
        last = Some(bytes);
    }
    Ok(out)
}

/// The file that basis sizes `sizes` give at the step the calibrated noise
/// model picks for the KG error `plan`, not decoded, with that step; `None`
/// if truncation alone misses `plan` or the format cannot hold the file.
fn estimate<M: RateModel>(
    model: &M,
    sizes: &[usize],
    plan: f64,
    step_scale: f64,
) -> Option<(f64, Vec<u8>)> {
    let kg_pca = model.truncation_kg(sizes);
    let q_goal = quantization_goal(kg_pca, plan)?;
    let step = model.step_for_quantization_kg(sizes, q_goal) * step_scale;
    model.build(sizes, step).map(|b| (step, b))
}

/// The size of an [`estimate`]'s file (`usize::MAX` for none).
fn estimated_len(e: &Option<(f64, Vec<u8>)>) -> usize {
    e.as_ref().map_or(usize::MAX, |(_, b)| b.len())
}

fn finish<M: RateModel>(
    model: &M,
    t: Tuned,
    level: Option<usize>,
    plan: f64,
    hint: Hint,
) -> Searched {
    let truncation = model.truncation_kg(&t.candidate.sizes) / plan;
    Searched {
        hint: Hint {
            step_scale: t.step_scale,
            truncation,
            kg_per_edge: kg_per_edge(&t.candidate.measured).or(hint.kg_per_edge),
        },
        level,
        candidate: t.candidate,
    }
}

/// The search for one clustering with the given effort, starting from what
/// an earlier search learned. `fixed_n` pins every cluster's basis size
/// (capped by what the cluster has). [`Outcome::Missed`] if no setting
/// meets the goal; every file returned was decoded and measured within it.
pub fn search<M: RateModel>(
    model: &M,
    goal: Goal,
    fixed_n: Option<usize>,
    effort: Effort,
    hint: Hint,
) -> Result<Outcome, M::Error> {
    let plan = planned_kg(model, goal, &hint);
    let mut closest: Option<Closest> = None;
    let levels = model.levels();
    let finest: Vec<usize>;
    if fixed_n.is_some() || levels.is_empty() {
        let sizes: Vec<usize> = match fixed_n {
            Some(n) => model.max_sizes().iter().map(|&m| n.min(m)).collect(),
            None => vec![0; model.cluster_count()],
        };
        let t = tune(model, &sizes, goal, plan, hint.step_scale, None)?;
        if let Some(best) = t.best {
            return Ok(Outcome::Met(finish(model, best, None, plan, hint)));
        }
        closest = t.closest;
        finest = sizes;
    } else {
        let last = levels.len() - 1;
        let sizes_of = |level: usize| model.sizes_at(levels[level.min(last)]);
        match search_levels(model, goal, plan, &levels, effort, hint)? {
            (Some((level, best)), _) => {
                return Ok(Outcome::Met(finish(model, best, Some(level), plan, hint)))
            }
            (None, c) => closest = Closest::closer(closest, c, goal),
        }
        finest = sizes_of(last);
    }
    if closest.is_none() {
        // Nothing was measured (truncation alone was estimated to miss
        // everywhere): the finest setting at a fine step, for the record.
        let step = model.step_for_quantization_kg(&finest, 0.1 * plan) * hint.step_scale;
        if let Some(bytes) = model.build(&finest, step) {
            let measured = model.measure(&bytes)?;
            if goal.met(&measured) {
                let t = Tuned {
                    candidate: Candidate {
                        sizes: finest,
                        step,
                        bytes,
                        measured,
                    },
                    step_scale: hint.step_scale,
                };
                let level = (fixed_n.is_none() && !levels.is_empty()).then(|| levels.len() - 1);
                return Ok(Outcome::Met(finish(model, t, level, plan, hint)));
            }
            closest = Some(Closest {
                sizes: finest,
                step,
                len: bytes.len(),
                measured,
            });
        }
    }
    Ok(Outcome::Missed(closest))
}

/// The coarsest level that leaves room for quantisation (what a level
/// search goes no coarser than), and the level a search starts from: where
/// the last search ended, by its truncation error over the target
/// ([`Hint::truncation`]; truncation decreases with the level).
fn first_and_start<M: RateModel>(
    model: &M,
    plan: f64,
    levels: &[f64],
    hint: &Hint,
) -> (usize, usize) {
    let last = levels.len() - 1;
    let trunc = |l: usize| model.truncation_kg(&model.sizes_at(levels[l]));
    let first = (0..=last).find(|&l| trunc(l) < plan * 0.9).unwrap_or(last);
    let start = (first..=last)
        .find(|&l| trunc(l) <= hint.truncation * plan)
        .unwrap_or(last);
    (first, start)
}

/// The basis sizes and coefficient step that a search with `hint` would
/// build its first file at, without building it: the level it starts from
/// ([`Hint::truncation`]; the sizes `fixed_n` gives if set) and the step
/// the calibrated noise model picks for what truncation leaves of the
/// target. What the k-subspace refinement of a clustering can start from
/// before any of its files is built. `None` if the clustering has no
/// component or truncation alone takes the whole target at those sizes.
pub fn planned<M: RateModel>(
    model: &M,
    goal: Goal,
    fixed_n: Option<usize>,
    hint: Hint,
) -> Option<(Vec<usize>, f64)> {
    let plan = planned_kg(model, goal, &hint);
    let sizes = match fixed_n {
        Some(n) => model.max_sizes().iter().map(|&m| n.min(m)).collect(),
        None => {
            let levels = model.levels();
            if levels.is_empty() {
                return None;
            }
            let (_, start) = first_and_start(model, plan, &levels, &hint);
            model.sizes_at(levels[start])
        }
    };
    let q_goal = quantization_goal(model.truncation_kg(&sizes), plan)?;
    let step = model.step_for_quantization_kg(&sizes, q_goal) * hint.step_scale;
    Some((sizes, step))
}

/// The level search of [`search`]: the chosen level and its file, or the
/// closest file measured.
#[allow(clippy::type_complexity)]
fn search_levels<M: RateModel>(
    model: &M,
    goal: Goal,
    plan: f64,
    levels: &[f64],
    effort: Effort,
    hint: Hint,
) -> Result<(Option<(usize, Tuned)>, Option<Closest>), M::Error> {
    let mut closest: Option<Closest> = None;
    let last = levels.len() - 1;
    let sizes_of = |level: usize| model.sizes_at(levels[level.min(last)]);
    let (first, start) = first_and_start(model, plan, levels, &hint);

    // Compass search on the estimated size: steps of `d` levels, halved
    // when neither neighbour improves.
    // The estimated sizes, and the files behind them (the first file the
    // tuning of a level builds is its estimate's: it is not built twice).
    let mut estimated: BTreeMap<usize, usize> = BTreeMap::new();
    let mut files: BTreeMap<usize, (f64, Vec<u8>)> = BTreeMap::new();
    let mut estimate_many = |ls: Vec<usize>, estimated: &mut BTreeMap<usize, usize>| {
        let todo: Vec<usize> = ls
            .into_iter()
            .filter(|l| !estimated.contains_key(l))
            .collect();
        let built: Vec<Option<(f64, Vec<u8>)>> = todo
            .par_iter()
            .map(|&l| estimate(model, &sizes_of(l), plan, hint.step_scale))
            .collect();
        for (l, e) in todo.into_iter().zip(built) {
            estimated.insert(l, estimated_len(&e));
            if let Some(e) = e {
                files.insert(l, e);
            }
        }
    };
    let best_estimated = |estimated: &BTreeMap<usize, usize>| {
        estimated
            .iter()
            .min_by_key(|(l, n)| (**n, **l))
            .map(|(l, _)| *l)
            .unwrap_or(start)
    };
    // A full search starts with long steps; an estimate (what judges a
    // clustering, from the level the last search chose) with unit steps,
    // which reach the best estimated level in fewer builds when it is near.
    let mut d = match effort {
        Effort::Full => (start / 24).max(1),
        Effort::Estimate => 1,
    };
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
        let t = tune(
            model,
            &sizes_of(l),
            goal,
            plan,
            hint.step_scale,
            files.remove(&l),
        )?;
        closest = Closest::closer(closest, t.closest, goal);
        if let Some(c) = t.best {
            chosen = Some((l, c));
            break;
        }
    }
    let (mut level, mut best) = match chosen {
        Some(x) => x,
        None => {
            // Nothing estimated can reach the target: the finest level.
            let t = tune(model, &sizes_of(last), goal, plan, hint.step_scale, None)?;
            closest = Closest::closer(closest, t.closest, goal);
            match t.best {
                Some(t) => (last, t),
                None => return Ok((None, closest)),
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
            let results: Vec<Result<Tune, M::Error>> = around
                .par_iter()
                .map(|&l| tune(model, &sizes_of(l), goal, plan, scale, None))
                .collect();
            let mut moved = false;
            for (l, r) in around.into_iter().zip(results) {
                tried.insert(l, ());
                if let Some(c) = r?.best {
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
    debug_assert!(goal.met(&best.candidate.measured));
    Ok((Some((level, best)), closest))
}

/// `--clusters auto`: a descent over the cluster count on the compressed
/// size (thesis 3.4, 4.1). Counts grow geometrically (1, 2, 3, 4, 6, 8, 11,
/// 15, ...) until two in a row are larger than the best or miss the target,
/// then unit steps refine around the best: both of its neighbours, then on
/// in the direction that improved while it improves.
///
/// The counts are judged in batches: the growth two counts at a time
/// ([`COUNTS_JUDGED_TOGETHER`]), one when one more could end it (after a
/// count larger than the best), then the best's two neighbours together,
/// then one count at a time. `at(ks)` encodes with each count of `ks`
/// (`Ok(None)` for a count with which no setting meets the target: that
/// count is skipped, it is no answer and no reason to stop) and returns
/// their results in the order of `ks`. The counts of one batch do not
/// depend on each other's results, so `at` may judge them at the same time;
/// it may carry state from one batch to the next. The results are taken in
/// the order of the counts, so the counts tried and the result are those of
/// the batches, whatever `at` runs at the same time. A batch may judge one
/// count more than one at a time would have (the second neighbour of a
/// best whose first one improves). `size` is what is minimised. Only the
/// best result is kept (the smaller count on a tie); `None` if no count
/// tried meets the target (the growth then goes on for
/// [`MISSES_BEFORE_GIVING_UP`] counts).
pub fn descend_cluster_count<T, E>(
    vertex_count: usize,
    mut at: impl FnMut(&[usize]) -> Result<Vec<Option<T>>, E>,
    size: impl Fn(&T) -> usize,
) -> Result<Option<(T, usize)>, E> {
    let max_k = vertex_count.clamp(1, 256);
    let mut sizes: BTreeMap<usize, Option<usize>> = BTreeMap::new();
    let mut best: Option<(usize, usize, T)> = None;
    // Judges the counts of `ks` not judged yet, as one batch; the sizes of
    // all of `ks`.
    let mut eval = |ks: &[usize]| -> Result<Vec<Option<usize>>, E> {
        let mut todo: Vec<usize> = Vec::with_capacity(ks.len());
        for &k in ks {
            if !sizes.contains_key(&k) && !todo.contains(&k) {
                todo.push(k);
            }
        }
        if !todo.is_empty() {
            let results = at(&todo)?;
            debug_assert_eq!(results.len(), todo.len());
            for (k, r) in todo.into_iter().zip(results) {
                let n = r.map(|t| {
                    let n = size(&t);
                    if best.as_ref().is_none_or(|b| n < b.0) {
                        best = Some((n, k, t));
                    }
                    n
                });
                sizes.insert(k, n);
            }
        }
        Ok(ks.iter().map(|k| sizes[k]).collect())
    };
    let better = |n: Option<usize>, best: Option<(usize, usize)>| match (n, best) {
        (Some(n), Some(b)) => n < b.0,
        (Some(_), None) => true,
        (None, _) => false,
    };
    let grow = |k: usize| ((k as f64 * 1.4).round() as usize).max(k + 1).min(max_k);
    let mut best_n: Option<(usize, usize)> = None;
    let mut worse = 0;
    let mut misses = 0;
    // The last count of the growth judged (0: none yet).
    let mut k = 0usize;
    while k < max_k {
        let done = match best_n {
            Some(_) => worse >= 2,
            None => misses >= MISSES_BEFORE_GIVING_UP,
        };
        if done {
            break;
        }
        // No more counts than could end the growth: after one larger than
        // the best, the next alone (horse-gallop: 41 without 57, judged for
        // nothing, the costliest count of the descent).
        let ending = match best_n {
            Some(_) => 2 - worse,
            None => MISSES_BEFORE_GIVING_UP - misses,
        };
        let mut batch = Vec::with_capacity(COUNTS_JUDGED_TOGETHER);
        while batch.len() < COUNTS_JUDGED_TOGETHER.min(ending) && k < max_k {
            k = if k == 0 { 1 } else { grow(k) };
            batch.push(k);
        }
        for (j, n) in batch.iter().copied().zip(eval(&batch)?) {
            if better(n, best_n) {
                best_n = n.map(|n| (n, j));
                worse = 0;
            } else if best_n.is_some() {
                worse += 1;
            } else {
                misses += 1;
            }
        }
    }
    let Some(mut best_n) = best_n else {
        return Ok(None);
    };
    // Unit steps around the best: both neighbours at once, then on in the
    // direction that improved, while it improves.
    let centre = best_n.1;
    let around: Vec<usize> = [centre.checked_sub(1), Some(centre + 1)]
        .into_iter()
        .flatten()
        .filter(|&j| j >= 1 && j <= max_k)
        .collect();
    let mut dir = 0i64;
    for (j, n) in around.iter().copied().zip(eval(&around)?) {
        if let Some(n) = n {
            if n < best_n.0 {
                best_n = (n, j);
                dir = if j < centre { -1 } else { 1 };
            }
        }
    }
    if dir != 0 {
        loop {
            let j = best_n.1 as i64 + dir;
            if j < 1 || j as usize > max_k {
                break;
            }
            let j = j as usize;
            match eval(&[j])?[0] {
                Some(n) if n < best_n.0 => best_n = (n, j),
                _ => break,
            }
        }
    }
    let (_, k, t) = best.expect("the best count was evaluated");
    debug_assert_eq!(k, best_n.1);
    Ok(Some((t, k)))
}

/// Counts of the geometric growth that [`descend_cluster_count`] judges in
/// one batch.
pub const COUNTS_JUDGED_TOGETHER: usize = 2;

/// Counts the descent tries, while none meets the target, before it gives
/// up (1, 2, 3, 4, 6, 8 clusters).
pub const MISSES_BEFORE_GIVING_UP: usize = 6;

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
    /// The fake's prior of KG error per edge error.
    const KG_PER_EDGE: f64 = 40.0;

    /// A closed-form model: cluster `c` has `members[c]` vertices and
    /// eigenvalues `scale[c] * DECAY^k`; truncation leaves the root of the
    /// energy left out; quantisation adds `NOISE * Q * step * sqrt(values)`
    /// in quadrature, and `floor` stands for an error no setting removes.
    /// A file is its sizes and step followed by zeros up to a length that
    /// grows with the coded values and the fineness of the step. Steps
    /// below `finest` are built as `finest` (a quantiser at the finest step
    /// its 16-bit values hold). The edge error is the KG error over a ratio
    /// that drifts with the step, near `KG_PER_EDGE`.
    struct Fake {
        members: Vec<usize>,
        /// `eigen[c][k]`, computed once (so that every use sees the same bits).
        eigen: Vec<Vec<f64>>,
        floor: f64,
        finest: f64,
        /// Measured errors times a factor in `1 - noise ..= 1 + noise` that
        /// jumps with the file (a measurement the noise model cannot follow).
        noise: f64,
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
                finest: 0.0,
                noise: 0.0,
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
            let kg = (t * t + q * q + self.floor * self.floor).sqrt();
            if self.noise == 0.0 {
                return kg;
            }
            // A deterministic jump from the file's sizes and step bits.
            let mut h = step.to_bits() ^ 0x9e37_79b9_7f4a_7c15;
            for &n in sizes {
                h = (h ^ n as u64).wrapping_mul(0x100_0000_01b3);
            }
            h ^= h >> 29;
            let u = (h % 10_000) as f64 / 10_000.0;
            kg * (1.0 + self.noise * (2.0 * u - 1.0))
        }

        fn edge(&self, kg: f64, step: f64) -> f64 {
            kg / (KG_PER_EDGE * (1.0 + 0.3 / (1.0 + step)))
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

        fn kg_per_edge_error(&self) -> f64 {
            KG_PER_EDGE
        }

        fn build(&self, sizes: &[usize], step: f64) -> Option<Vec<u8>> {
            let step = step.max(self.finest);
            let mut bytes = vec![sizes.len() as u8];
            bytes.extend(sizes.iter().map(|&n| n as u8));
            bytes.extend_from_slice(&step.to_le_bytes());
            bytes.resize(self.len(sizes, step).max(bytes.len()), 0);
            Some(bytes)
        }

        fn measure(&self, bytes: &[u8]) -> Result<Measured, String> {
            let k = *bytes.first().ok_or("empty file")? as usize;
            let sizes: Vec<usize> = bytes[1..=k].iter().map(|&n| n as usize).collect();
            let step = f64::from_le_bytes(bytes[1 + k..9 + k].try_into().unwrap());
            let kg = self.kg(&sizes, step);
            Ok(Measured {
                kg,
                edge: self.edge(kg, step),
            })
        }
    }

    fn search_fake(m: &Fake, goal: Goal, fixed: Option<usize>, effort: Effort) -> Outcome {
        search(m, goal, fixed, effort, Hint::default()).expect("the fake never fails")
    }

    fn met(m: &Fake, target: f64, fixed: Option<usize>, effort: Effort) -> Option<Searched> {
        search_fake(m, Goal::Kg(target), fixed, effort).met()
    }

    /// A returned file is the one measured, and within the goal.
    fn check_honest(m: &Fake, goal: Goal, s: &Searched) {
        let c = &s.candidate;
        assert!(goal.met(&c.measured), "{goal:?}: {:?}", c.measured);
        assert_eq!(
            m.measure(&c.bytes),
            Ok(c.measured),
            "the file is the one measured"
        );
        assert_eq!(Some(c.bytes.clone()), m.build(&c.sizes, c.step));
    }

    #[test]
    fn search_finds_the_smallest_file_meeting_the_target() {
        let m = Fake::new(0.0);
        for target in [0.05, 0.1, 0.3, 1.0] {
            let best = m.best_len(target);
            for effort in [Effort::Estimate, Effort::Full] {
                let s = met(&m, target, None, effort).expect("reachable");
                check_honest(&m, Goal::Kg(target), &s);
                let c = &s.candidate;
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
        let s = met(&m, 0.5, Some(N + 5), Effort::Full).expect("reachable");
        assert_eq!(s.candidate.sizes, vec![N; 3]);
        assert_eq!(s.level, None);
        assert!(s.candidate.measured.kg <= 0.5);
        // Too few components: truncation alone misses the target, and the
        // closest file is measured all the same.
        match search_fake(&m, Goal::Kg(0.5), Some(1), Effort::Full) {
            Outcome::Missed(Some(c)) => {
                assert_eq!(c.sizes, vec![1; 3]);
                assert!(c.measured.kg > 0.5);
                assert!(m.truncation_kg(&c.sizes) <= c.measured.kg);
            }
            o => panic!("{o:?}"),
        }
    }

    #[test]
    fn search_refuses_when_nothing_reaches_the_target() {
        let m = Fake::new(0.2);
        for fixed in [None, Some(N)] {
            for effort in [Effort::Estimate, Effort::Full] {
                match search_fake(&m, Goal::Kg(0.1), fixed, effort) {
                    Outcome::Missed(Some(c)) => {
                        // The closest measured is at the floor, no lower.
                        assert!(c.measured.kg >= 0.2 && c.measured.kg < 0.3, "{c:?}");
                    }
                    o => panic!("{fixed:?} {effort:?}: {o:?}"),
                }
            }
        }
        // Above the floor: what is returned is honest, and a loose target
        // is reached.
        for target in [0.21, 0.25, 0.4, 1.0] {
            if let Some(s) = met(&m, target, None, Effort::Full) {
                check_honest(&m, Goal::Kg(target), &s);
            }
        }
        assert!(met(&m, 1.0, None, Effort::Full).is_some());
    }

    #[test]
    fn a_step_below_what_the_format_holds_ends_the_tuning() {
        // Every step below `finest` builds the same file: the search stops
        // refining it and says that the target is missed.
        let mut m = Fake::new(0.0);
        m.finest = 5.0;
        for fixed in [None, Some(N)] {
            match search_fake(&m, Goal::Kg(0.01), fixed, Effort::Full) {
                Outcome::Missed(Some(c)) => assert!(c.measured.kg > 0.01, "{c:?}"),
                o => panic!("{o:?}"),
            }
        }
        let s = met(&m, 2.0, None, Effort::Full).expect("a loose target");
        check_honest(&m, Goal::Kg(2.0), &s);
    }

    #[test]
    fn the_search_never_returns_an_infeasible_candidate() {
        // Measurements the noise model cannot predict (jumps of up to 30 %
        // from one file to the next, a floor, steps the format cuts off):
        // whatever the search returns was measured within the target.
        let mut met_count = 0;
        for (noise, floor, finest) in [(0.3, 0.0, 0.0), (0.3, 0.05, 0.0), (0.15, 0.0, 20.0)] {
            let mut m = Fake::new(floor);
            m.noise = noise;
            m.finest = finest;
            for i in 0..24 {
                let target = 0.02 * 1.25f64.powi(i);
                for goal in [Goal::Kg(target), Goal::Edge(target / KG_PER_EDGE)] {
                    for fixed in [None, Some(4), Some(N)] {
                        for effort in [Effort::Estimate, Effort::Full] {
                            match search_fake(&m, goal, fixed, effort) {
                                Outcome::Met(s) => {
                                    check_honest(&m, goal, &s);
                                    met_count += 1;
                                }
                                Outcome::Missed(c) => {
                                    let c = c.expect("the closest file is measured");
                                    assert!(!goal.met(&c.measured), "{goal:?}: {c:?}");
                                }
                            }
                        }
                    }
                }
            }
        }
        assert!(met_count > 300, "{met_count}");
    }

    #[test]
    fn edge_goals_are_met_by_measurement() {
        let m = Fake::new(0.0);
        for edge in [0.001, 0.003, 0.01, 0.03] {
            let kg_best = m.best_len(edge * KG_PER_EDGE);
            for effort in [Effort::Estimate, Effort::Full] {
                let s = match search_fake(&m, Goal::Edge(edge), None, effort) {
                    Outcome::Met(s) => s,
                    o => panic!("{edge}: {o:?}"),
                };
                check_honest(&m, Goal::Edge(edge), &s);
                // Close to the goal (the ratio of the two errors drifts
                // with the step, and the search follows it).
                let e = s.candidate.measured.edge;
                assert!(e > 0.9 * edge, "{edge} {effort:?}: {e} far below");
                // The edge error is below KG / KG_PER_EDGE: files no larger
                // than for the KG target that prior gives.
                assert!(s.candidate.bytes.len() <= kg_best * 11 / 10, "{edge}");
                let r = s.hint.kg_per_edge.expect("calibrated");
                assert!(r > KG_PER_EDGE && r < KG_PER_EDGE * 1.3, "{r}");
            }
        }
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
            fn kg_per_edge_error(&self) -> f64 {
                self.0.kg_per_edge_error()
            }
            fn build(&self, sizes: &[usize], step: f64) -> Option<Vec<u8>> {
                self.0.build(sizes, step)
            }
            fn measure(&self, _: &[u8]) -> Result<Measured, String> {
                Err("does not decode".into())
            }
        }
        let r = search(
            &Broken(Fake::new(0.0)),
            Goal::Kg(0.1),
            None,
            Effort::Full,
            Hint::default(),
        );
        assert_eq!(r.err().as_deref(), Some("does not decode"));
    }

    /// A [`Fake`] that records every file it builds.
    struct Counting {
        fake: Fake,
        built: std::sync::Mutex<Vec<(Vec<usize>, u64)>>,
    }

    impl RateModel for Counting {
        type Error = String;
        fn cluster_count(&self) -> usize {
            self.fake.cluster_count()
        }
        fn max_sizes(&self) -> Vec<usize> {
            self.fake.max_sizes()
        }
        fn levels(&self) -> Vec<f64> {
            self.fake.levels()
        }
        fn sizes_at(&self, threshold: f64) -> Vec<usize> {
            self.fake.sizes_at(threshold)
        }
        fn truncation_kg(&self, sizes: &[usize]) -> f64 {
            self.fake.truncation_kg(sizes)
        }
        fn step_for_quantization_kg(&self, sizes: &[usize], kg: f64) -> f64 {
            self.fake.step_for_quantization_kg(sizes, kg)
        }
        fn kg_per_edge_error(&self) -> f64 {
            self.fake.kg_per_edge_error()
        }
        fn build(&self, sizes: &[usize], step: f64) -> Option<Vec<u8>> {
            self.built
                .lock()
                .unwrap()
                .push((sizes.to_vec(), step.to_bits()));
            self.fake.build(sizes, step)
        }
        fn measure(&self, bytes: &[u8]) -> Result<Measured, String> {
            self.fake.measure(bytes)
        }
    }

    #[test]
    fn an_estimate_search_builds_no_file_twice() {
        // The tuning of the chosen level starts from its estimate's file.
        for target in [0.05, 0.1, 0.3] {
            let m = Counting {
                fake: Fake::new(0.0),
                built: Default::default(),
            };
            let s = search(
                &m,
                Goal::Kg(target),
                None,
                Effort::Estimate,
                Hint::default(),
            )
            .unwrap()
            .met()
            .expect("reachable");
            let mut built = m.built.into_inner().unwrap();
            let all = built.len();
            built.sort();
            built.dedup();
            assert_eq!(built.len(), all, "{target}: a file built twice");
            assert!(s.candidate.measured.kg <= target);
        }
    }

    #[test]
    fn planned_is_what_a_search_builds_first() {
        let fake = Fake::new(0.0);
        let first = met(&fake, 0.1, None, Effort::Full).unwrap().hint;
        for (target, fixed) in [(0.1, None), (0.3, None), (0.05, None), (0.3, Some(N))] {
            for hint in [Hint::default(), first] {
                let m = Counting {
                    fake: Fake::new(0.0),
                    built: Default::default(),
                };
                let (sizes, step) =
                    planned(&m, Goal::Kg(target), fixed, hint).expect("room for quantisation");
                assert!(m.built.lock().unwrap().is_empty(), "planned builds nothing");
                search(&m, Goal::Kg(target), fixed, Effort::Estimate, hint).unwrap();
                // (The first files of a level search are built in parallel.)
                let built = m.built.into_inner().unwrap();
                assert!(
                    built.contains(&(sizes, step.to_bits())),
                    "{target} {fixed:?}"
                );
            }
        }
        // Truncation alone misses the target: nothing is planned.
        let m = Fake::new(0.0);
        assert_eq!(planned(&m, Goal::Kg(0.5), Some(1), Hint::default()), None);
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
                let s = met(&m, 0.1, None, Effort::Full).unwrap();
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
        let first = met(&m, 0.1, None, Effort::Full).unwrap();
        // The fake's quantisation error is NOISE times the model's: the
        // step scale learned is about 1 / NOISE.
        assert!(
            (first.hint.step_scale * NOISE - 1.0).abs() < 0.05,
            "{:?}",
            first.hint
        );
        let next = search(&m, Goal::Kg(0.1), None, Effort::Full, first.hint)
            .unwrap()
            .met()
            .unwrap();
        assert!(next.candidate.measured.kg <= 0.1);
        assert!(next.candidate.bytes.len() <= first.candidate.bytes.len() + 2);
    }

    /// Sizes over the cluster count (`None`: the count misses the target),
    /// the count chosen and the calls.
    fn descend(
        vertex_count: usize,
        size: impl Fn(usize) -> Option<usize>,
    ) -> (Option<usize>, Vec<usize>) {
        let mut calls = vec![];
        let r = descend_cluster_count(
            vertex_count,
            |ks: &[usize]| {
                assert!(!ks.is_empty() && ks.len() <= COUNTS_JUDGED_TOGETHER);
                calls.extend_from_slice(ks);
                Ok::<_, ()>(ks.iter().map(|&k| size(k).map(|n| (k, n))).collect())
            },
            |t: &(usize, usize)| t.1,
        )
        .unwrap();
        if let Some((t, k)) = r {
            assert_eq!(t.0, k, "the result kept is the best count's");
        }
        let mut unique = calls.clone();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), calls.len(), "a count tried twice: {calls:?}");
        (r.map(|(_, k)| k), calls)
    }

    #[test]
    fn cluster_count_descent_stops_at_the_minimum() {
        for best in [1usize, 2, 7, 9, 23, 60] {
            let (k, calls) = descend(10_000, |k| Some(1000 + 10 * k.abs_diff(best).pow(2)));
            assert_eq!(k, Some(best), "calls {calls:?}");
            // Geometric growth: two worse counts past the minimum, then
            // unit steps around it; never the whole range.
            assert!(
                calls.len() <= 2 * best.ilog2() as usize + 12,
                "{best}: {calls:?}"
            );
            assert!(
                calls.iter().all(|&c| c <= best * 3 + 3),
                "{best}: {calls:?}"
            );
        }
    }

    /// The batches the descent judges over a bowl whose minimum is at
    /// `best` (size 1000 there), and the count it chose.
    fn batches_over_a_bowl(best: usize) -> (Vec<Vec<usize>>, usize) {
        let mut batches: Vec<Vec<usize>> = vec![];
        let bowl = |k: usize| 1000 + 10 * k.abs_diff(best).pow(2);
        let (t, k) = descend_cluster_count(
            1000,
            |ks: &[usize]| {
                batches.push(ks.to_vec());
                Ok::<_, ()>(ks.iter().map(|&k| Some(bowl(k))).collect())
            },
            |&n: &usize| n,
        )
        .unwrap()
        .unwrap();
        assert_eq!(t, 1000);
        (batches, k)
    }

    #[test]
    fn cluster_count_descent_judges_the_growth_in_pairs_then_both_neighbours() {
        // 8 is the best of the growth (11 and 15 larger); then 7 and 9
        // together, 9 improves: on to 10, larger.
        let (batches, k) = batches_over_a_bowl(9);
        assert_eq!(k, 9);
        assert_eq!(
            batches,
            vec![
                vec![1, 2],
                vec![3, 4],
                vec![6, 8],
                vec![11, 15],
                vec![7, 9],
                vec![10]
            ]
        );
        // A pair whose second is larger than the best: the next count
        // alone, which ends the growth (6 best, 8 then 11 larger).
        let (batches, k) = batches_over_a_bowl(6);
        assert_eq!(k, 6);
        assert_eq!(
            batches,
            vec![vec![1, 2], vec![3, 4], vec![6, 8], vec![11], vec![5, 7]]
        );
        // Equal sizes: the smaller count is kept.
        let (_, k) = descend_cluster_count(
            1000,
            |ks: &[usize]| {
                Ok::<_, ()>(
                    ks.iter()
                        .map(|&k| Some(if k >= 3 { 5 } else { 9 }))
                        .collect(),
                )
            },
            |&n: &usize| n,
        )
        .unwrap()
        .unwrap();
        assert_eq!(k, 3);
    }

    #[test]
    fn cluster_count_descent_is_capped() {
        // Smaller with every cluster: the count stops at the vertex count,
        // and at 256 whatever the vertex count.
        let (k, calls) = descend(5, |k| Some(1000 - k));
        assert_eq!((k, calls.iter().max().copied()), (Some(5), Some(5)));
        let (k, _) = descend(100_000, |k| Some(100_000 - k));
        assert_eq!(k, Some(256));
        // A failing count fails the descent.
        let r = descend_cluster_count(
            100,
            |ks: &[usize]| {
                ks.iter()
                    .map(|&k| if k == 3 { Err("no") } else { Ok(Some(k)) })
                    .collect()
            },
            |_| 1,
        );
        assert_eq!(r.err(), Some("no"));
    }

    #[test]
    fn cluster_count_descent_skips_counts_that_miss_the_target() {
        let bowl = |best: usize| move |k: usize| 1000 + 10 * k.abs_diff(best).pow(2);
        // The best count's neighbour misses: the best is still found (the
        // clip-24fps case: 2 clusters best, 3 missing the target).
        let (k, calls) = descend(1000, |k| (k != 3).then(|| bowl(2)(k)));
        assert_eq!(k, Some(2), "{calls:?}");
        // Counts on the way miss: skipped, the descent goes on past them.
        let (k, calls) = descend(1000, |k| (k != 2 && k != 4).then(|| bowl(7)(k)));
        assert_eq!(k, Some(7), "{calls:?}");
        assert!(calls.contains(&2) && calls.contains(&4));
        // The unit steps stop at a count that misses, keeping the best.
        let (k, _) = descend(1000, |k| (k != 8).then(|| bowl(9)(k)));
        assert_eq!(k, Some(9));
        // One cluster misses, more reach it.
        let (k, calls) = descend(1000, |k| (k >= 3).then(|| bowl(5)(k)));
        assert_eq!(k, Some(5), "{calls:?}");
        // None reaches it: the growth gives up after a few counts.
        let (k, calls) = descend(1000, |_| None);
        assert_eq!(k, None);
        assert_eq!(
            calls,
            vec![1, 2, 3, 4, 6, 8][..MISSES_BEFORE_GIVING_UP].to_vec()
        );
    }
}
