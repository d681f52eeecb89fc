//! Rate control: the smallest file whose KG error, measured by decoding it,
//! is at most the target (`--kg P`), and the cluster count that makes it
//! smallest (`--clusters auto`).
//!
//! For a clustering, the search runs over *truncation levels* (one global
//! threshold on each component's energy per coded value, see
//! [`Model::levels`], so that every cluster's basis size follows from one
//! number) and, for each level, over the coefficient step that spends the
//! rest of the error budget on quantisation.

use crate::codec::{EncodeError, Encoded, Model};
use rayon::prelude::*;
use std::collections::BTreeMap;

/// One evaluated candidate.
#[derive(Debug, Clone)]
struct Candidate {
    sizes: Vec<usize>,
    step: f64,
    bytes: Vec<u8>,
    kg: f64,
}

/// For the basis sizes `sizes`, the coarsest coefficient step whose decoded
/// KG error is at most `target`; `None` if truncation alone misses it.
fn best_for_sizes(
    model: &Model,
    sizes: &[usize],
    target: f64,
) -> Result<Option<Candidate>, EncodeError> {
    let kg_pca = model.truncation_kg(sizes);
    if kg_pca >= target * 0.995 {
        return Ok(None);
    }
    let budget = (target * target - kg_pca * kg_pca).sqrt();
    let mut step = model.step_for_quantization_kg(sizes, budget * 0.97);
    let mut best: Option<Candidate> = None;
    for round in 0..12 {
        let bytes = model.build(&model.params(sizes, step));
        let kg = model.measure(&bytes)?;
        let feasible = kg <= target;
        if feasible && best.as_ref().is_none_or(|b| bytes.len() < b.bytes.len()) {
            best = Some(Candidate {
                sizes: sizes.to_vec(),
                step,
                bytes,
                kg,
            });
        }
        // Quantisation error grows about linearly with the step: aim the
        // next step at 99.5% of the target from this measurement.
        let q_now = (kg * kg - kg_pca * kg_pca).max(1e-12).sqrt();
        let q_goal = ((target * 0.995).powi(2) - kg_pca * kg_pca)
            .max(1e-12)
            .sqrt();
        let ratio = (q_goal / q_now).clamp(0.5, 2.0);
        if feasible && (ratio < 1.02 || round >= 3) {
            break;
        }
        step *= if feasible { ratio } else { ratio.min(0.98) };
    }
    Ok(best)
}

/// The `--kg` search for one clustering. `fixed_n` pins every cluster's
/// basis size (capped by what the cluster has).
pub fn search_kg(
    model: &Model,
    target: f64,
    fixed_n: Option<usize>,
) -> Result<Encoded, EncodeError> {
    let mut evaluated: BTreeMap<usize, Option<Candidate>> = BTreeMap::new();
    let levels = model.levels();
    let sizes_of = |level: usize| model.sizes_at(levels[level.min(levels.len().saturating_sub(1))]);
    let eval_many = |ls: &[usize],
                     evaluated: &mut BTreeMap<usize, Option<Candidate>>|
     -> Result<(), EncodeError> {
        let todo: Vec<usize> = ls
            .iter()
            .copied()
            .filter(|l| !evaluated.contains_key(l))
            .collect();
        let results: Vec<Result<Option<Candidate>, EncodeError>> = todo
            .par_iter()
            .map(|&l| best_for_sizes(model, &sizes_of(l), target))
            .collect();
        for (l, r) in todo.into_iter().zip(results) {
            evaluated.insert(l, r?);
        }
        Ok(())
    };
    let size = |c: &Option<Candidate>| c.as_ref().map_or(usize::MAX, |c| c.bytes.len());
    if let Some(n) = fixed_n {
        let sizes: Vec<usize> = model.max_sizes().iter().map(|&m| n.min(m)).collect();
        evaluated.insert(0, best_for_sizes(model, &sizes, target)?);
    } else if levels.is_empty() {
        evaluated.insert(
            0,
            best_for_sizes(model, &vec![0; model.cluster_count()], target)?,
        );
    } else {
        let last = levels.len() - 1;
        let trunc = |l: usize| model.truncation_kg(&sizes_of(l));
        // The coarsest level that leaves room for quantisation, then a
        // geometric scan, then a unit-step descent around the best.
        let first = (0..=last)
            .find(|&l| trunc(l) < target * 0.9)
            .unwrap_or(last);
        let far = (first..=last)
            .find(|&l| trunc(l) < target * 0.25)
            .unwrap_or(last);
        let mut coarse = vec![first];
        let mut l = first as f64;
        while (l as usize) < far {
            l = (l * 1.12).max(l + 1.0);
            coarse.push((l as usize).min(far));
        }
        coarse.dedup();
        eval_many(&coarse, &mut evaluated)?;
        loop {
            let best = evaluated
                .iter()
                .min_by_key(|(l, c)| (size(c), **l))
                .map(|(l, _)| *l)
                .unwrap_or(first);
            let around: Vec<usize> = [best.saturating_sub(1), best + 1]
                .into_iter()
                .filter(|&l| l >= first && l <= last)
                .collect();
            let before = evaluated.len();
            eval_many(&around, &mut evaluated)?;
            if evaluated.len() == before {
                break;
            }
        }
    }
    let best = evaluated
        .into_values()
        .flatten()
        .min_by(|a, b| {
            a.bytes
                .len()
                .cmp(&b.bytes.len())
                .then(a.sizes.iter().sum::<usize>().cmp(&b.sizes.iter().sum()))
        })
        .ok_or_else(|| {
            EncodeError::InvalidOption(format!(
                "no setting reaches KG {target}% (try a larger --grid-bits or --basis)"
            ))
        })?;
    Ok(Encoded {
        bytes: best.bytes,
        basis_sizes: best.sizes,
        cluster_sizes: model.cluster_sizes(),
        labels: model.labels().to_vec(),
        coef_step: best.step,
        kg: best.kg,
    })
}

/// `--clusters auto`: a descent over the cluster count on the compressed
/// size (thesis 3.4, 4.1). Counts grow geometrically (1, 2, 3, 4, 6, 8, 11,
/// 16, ...) until two in a row are larger than the best, then unit steps
/// refine around the best. `at(k)` encodes with `k` clusters.
pub fn descend_cluster_count(
    vertex_count: usize,
    at: impl Fn(usize) -> Result<Encoded, EncodeError>,
) -> Result<(Encoded, usize), EncodeError> {
    let max_k = vertex_count.clamp(1, 256);
    let mut results: BTreeMap<usize, Encoded> = BTreeMap::new();
    let eval = |k: usize, results: &mut BTreeMap<usize, Encoded>| -> Result<usize, EncodeError> {
        if let Some(e) = results.get(&k) {
            return Ok(e.bytes.len());
        }
        let e = at(k)?;
        let n = e.bytes.len();
        results.insert(k, e);
        Ok(n)
    };
    let mut best = (eval(1, &mut results)?, 1usize);
    let mut worse = 0;
    let mut k = 1usize;
    while worse < 2 && k < max_k {
        k = ((k as f64 * 1.4).round() as usize).max(k + 1).min(max_k);
        let n = eval(k, &mut results)?;
        if n < best.0 {
            best = (n, k);
            worse = 0;
        } else {
            worse += 1;
        }
    }
    // Unit steps around the best, while they improve.
    for dir in [-1i64, 1] {
        let mut k = best.1 as i64;
        loop {
            k += dir;
            if k < 1 || k as usize > max_k {
                break;
            }
            let n = eval(k as usize, &mut results)?;
            if n < best.0 {
                best = (n, k as usize);
            } else {
                break;
            }
        }
    }
    let chosen = results
        .remove(&best.1)
        .expect("the best count was evaluated");
    Ok((chosen, best.1))
}
