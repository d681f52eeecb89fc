//! Rate control: the smallest file whose KG error, measured by decoding it,
//! is at most the target (`--kg P`), and the cluster count that makes it
//! smallest (`--clusters auto`).
//!
//! For a clustering, the search runs over *truncation levels* (one global
//! threshold on each component's energy per coded value, see
//! [`Model::levels`], so that every cluster's basis size follows from one
//! number) and, for each level, over the coefficient step that spends the
//! rest of the error budget on quantisation.
//!
//! Decoding a candidate to measure its KG error costs about twice as much as
//! building it, so levels are first compared on built but undecoded files
//! whose step comes from the quantisation noise model
//! ([`Model::step_for_quantization_kg`]) corrected by a *step scale* that
//! earlier measurements calibrated ([`Hint`]). Only the level that wins is
//! decoded and its step tuned until the measured error sits just under the
//! target; [`Effort::Full`] then also walks the neighbouring levels with
//! every candidate decoded. Every file a search returns was decoded and
//! measured. All parallel evaluations are collected in a fixed order, so the
//! result does not depend on the number of threads.

use crate::codec::{EncodeError, Encoded, Model};
use rayon::prelude::*;
use std::collections::BTreeMap;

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
    /// [`Model::step_for_quantization_kg`] gives for `q` (the model is a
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

/// What a search returns.
#[derive(Debug, Clone)]
pub struct Searched {
    /// The chosen file (decoded and measured).
    pub encoded: Encoded,
    /// For the next search.
    pub hint: Hint,
    /// The truncation level of the chosen file (`None` with fixed sizes).
    pub level: Option<usize>,
}

/// One decoded and measured candidate.
#[derive(Debug, Clone)]
struct Candidate {
    sizes: Vec<usize>,
    step: f64,
    bytes: Vec<u8>,
    kg: f64,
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
fn tune(
    model: &Model,
    sizes: &[usize],
    target: f64,
    step_scale: f64,
) -> Result<Option<Candidate>, EncodeError> {
    let kg_pca = model.truncation_kg(sizes);
    let Some(q_goal) = quantization_goal(kg_pca, target) else {
        return Ok(None);
    };
    let mut step = model.step_for_quantization_kg(sizes, q_goal) * step_scale;
    let mut best: Option<Candidate> = None;
    for round in 0..12 {
        let bytes = model.build(&model.params(sizes, step));
        let kg = model.measure(&bytes)?;
        let feasible = kg <= target;
        // Quantisation error grows about linearly with the step: aim the
        // next step at the goal from this measurement.
        let q_now = (kg * kg - kg_pca * kg_pca).max(1e-12).sqrt();
        if feasible && best.as_ref().is_none_or(|b| bytes.len() < b.bytes.len()) {
            let scale = step / model.step_for_quantization_kg(sizes, q_now).max(1e-300);
            best = Some(Candidate {
                sizes: sizes.to_vec(),
                step,
                bytes,
                kg,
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
fn estimate(model: &Model, sizes: &[usize], target: f64, step_scale: f64) -> usize {
    let kg_pca = model.truncation_kg(sizes);
    match quantization_goal(kg_pca, target) {
        None => usize::MAX,
        Some(q_goal) => {
            let step = model.step_for_quantization_kg(sizes, q_goal) * step_scale;
            model.build(&model.params(sizes, step)).len()
        }
    }
}

fn no_setting(target: f64) -> EncodeError {
    EncodeError::InvalidOption(format!(
        "no setting reaches KG {target}% (try a larger --grid-bits or --basis)"
    ))
}

fn finish(model: &Model, c: Candidate, level: Option<usize>, target: f64) -> Searched {
    let truncation = model.truncation_kg(&c.sizes) / target;
    Searched {
        hint: Hint {
            step_scale: c.step_scale,
            truncation,
        },
        level,
        encoded: Encoded {
            bytes: c.bytes,
            basis_sizes: c.sizes,
            cluster_sizes: model.cluster_sizes(),
            labels: model.labels().to_vec(),
            coef_step: c.step,
            kg: c.kg,
        },
    }
}

/// The `--kg` search for one clustering. `fixed_n` pins every cluster's
/// basis size (capped by what the cluster has).
pub fn search_kg(
    model: &Model,
    target: f64,
    fixed_n: Option<usize>,
) -> Result<Encoded, EncodeError> {
    Ok(search(model, target, fixed_n, Effort::Full, Hint::default())?.encoded)
}

/// The `--kg` search for one clustering with the given effort, starting
/// from what an earlier search learned.
pub fn search(
    model: &Model,
    target: f64,
    fixed_n: Option<usize>,
    effort: Effort,
    hint: Hint,
) -> Result<Searched, EncodeError> {
    let levels = model.levels();
    if fixed_n.is_some() || levels.is_empty() {
        let sizes: Vec<usize> = match fixed_n {
            Some(n) => model.max_sizes().iter().map(|&m| n.min(m)).collect(),
            None => vec![0; model.cluster_count()],
        };
        let c = tune(model, &sizes, target, hint.step_scale)?.ok_or_else(|| no_setting(target))?;
        return Ok(finish(model, c, None, target));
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
            let c = tune(model, &sizes_of(last), target, hint.step_scale)?
                .ok_or_else(|| no_setting(target))?;
            (last, c)
        }
    };
    if effort == Effort::Full {
        // Unit descent over the levels around it, every candidate measured.
        let better = |a: &Candidate, b: &Candidate| {
            (a.bytes.len(), a.sizes.iter().sum::<usize>())
                < (b.bytes.len(), b.sizes.iter().sum::<usize>())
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
            let results: Vec<Result<Option<Candidate>, EncodeError>> = around
                .par_iter()
                .map(|&l| tune(model, &sizes_of(l), target, scale))
                .collect();
            let mut moved = false;
            for (l, r) in around.into_iter().zip(results) {
                tried.insert(l, ());
                if let Some(c) = r? {
                    if better(&c, &best) {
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
    Ok(finish(model, best, Some(level), target))
}

/// `--clusters auto`: a descent over the cluster count on the compressed
/// size (thesis 3.4, 4.1). Counts grow geometrically (1, 2, 3, 4, 6, 8, 11,
/// 16, ...) until two in a row are larger than the best, then unit steps
/// refine around the best. `at(k)` encodes with `k` clusters (counts are
/// tried one after the other, so `at` may carry state from one to the
/// next); `size` is what is minimised. Only the best result is kept.
pub fn descend_cluster_count<T>(
    vertex_count: usize,
    mut at: impl FnMut(usize) -> Result<T, EncodeError>,
    size: impl Fn(&T) -> usize,
) -> Result<(T, usize), EncodeError> {
    let max_k = vertex_count.clamp(1, 256);
    let mut sizes: BTreeMap<usize, usize> = BTreeMap::new();
    let mut best: Option<(usize, usize, T)> = None;
    let mut eval = |k: usize| -> Result<usize, EncodeError> {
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
