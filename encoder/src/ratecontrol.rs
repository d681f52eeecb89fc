//! Rate control for `--kg P`: the smallest file whose KG error, measured by
//! decoding it, is at most P percent. The search runs over the basis size
//! (PCA truncation) and, for each size, the coefficient step that spends the
//! rest of the error budget on quantisation.

use crate::codec::{uniform_params, EncodeError, Encoded, Model};
use rayon::prelude::*;
use std::collections::BTreeMap;

/// One evaluated candidate: basis size, step, bytes, measured KG.
#[derive(Debug, Clone)]
struct Candidate {
    n: usize,
    step: f64,
    bytes: Vec<u8>,
    kg: f64,
}

/// Finds, for basis size `n`, the coarsest coefficient step whose decoded
/// KG error is at most `target`; `None` if even a fine step misses it.
fn best_for_basis(
    model: &Model,
    n: usize,
    target: f64,
    clusters: usize,
) -> Result<Option<Candidate>, EncodeError> {
    let kg_pca = model.truncation_kg(n);
    if kg_pca >= target * 0.995 {
        return Ok(None);
    }
    let budget = (target * target - kg_pca * kg_pca).sqrt();
    let mut step = model.step_for_quantization_kg(n, budget * 0.97);
    let mut best: Option<Candidate> = None;
    for round in 0..12 {
        let bytes = model.build(&uniform_params(clusters, n, step));
        let kg = model.measure(&bytes)?;
        let feasible = kg <= target;
        if feasible && best.as_ref().is_none_or(|b| bytes.len() < b.bytes.len()) {
            best = Some(Candidate { n, step, bytes, kg });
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

/// The `--kg` search. `fixed_n` pins the basis size.
pub fn search_kg(
    model: &Model,
    target: f64,
    fixed_n: Option<usize>,
    clusters: usize,
) -> Result<Encoded, EncodeError> {
    let max_n = model.max_basis();
    let mut evaluated: BTreeMap<usize, Option<Candidate>> = BTreeMap::new();
    let eval_many = |ns: &[usize],
                     evaluated: &mut BTreeMap<usize, Option<Candidate>>|
     -> Result<(), EncodeError> {
        let todo: Vec<usize> = ns
            .iter()
            .copied()
            .filter(|n| !evaluated.contains_key(n))
            .collect();
        let results: Vec<Result<Option<Candidate>, EncodeError>> = todo
            .par_iter()
            .map(|&n| best_for_basis(model, n, target, clusters))
            .collect();
        for (n, r) in todo.into_iter().zip(results) {
            evaluated.insert(n, r?);
        }
        Ok(())
    };
    let size = |c: &Option<Candidate>| c.as_ref().map_or(usize::MAX, |c| c.bytes.len());
    if let Some(n) = fixed_n {
        eval_many(&[n.min(max_n)], &mut evaluated)?;
    } else {
        // Smallest basis that leaves room for quantisation, then a coarse
        // geometric scan, then a unit-step descent around the best.
        let n_min = (0..=max_n)
            .find(|&n| model.truncation_kg(n) < target * 0.9)
            .unwrap_or(max_n);
        let n_far = (n_min..=max_n)
            .find(|&n| model.truncation_kg(n) < target * 0.25)
            .unwrap_or(max_n);
        let mut coarse = vec![n_min];
        let mut n = n_min as f64;
        while (n as usize) < n_far {
            n = (n * 1.12).max(n + 1.0);
            coarse.push((n as usize).min(n_far));
        }
        coarse.dedup();
        eval_many(&coarse, &mut evaluated)?;
        loop {
            let best = evaluated
                .iter()
                .min_by_key(|(n, c)| (size(c), **n))
                .map(|(n, _)| *n)
                .unwrap_or(n_min);
            let around: Vec<usize> = [best.saturating_sub(1), best + 1]
                .into_iter()
                .filter(|&n| n >= n_min && n <= max_n)
                .collect();
            let before = evaluated.len();
            eval_many(&around, &mut evaluated)?;
            // Fill the gap to the neighbouring coarse points step by step.
            if evaluated.len() == before {
                break;
            }
        }
    }
    let best = evaluated
        .into_values()
        .flatten()
        .min_by_key(|c| (c.bytes.len(), c.n))
        .ok_or_else(|| {
            EncodeError::InvalidOption(format!(
                "no setting reaches KG {target}% (try a larger --grid-bits)"
            ))
        })?;
    Ok(Encoded {
        bytes: best.bytes,
        basis_sizes: vec![best.n],
        coef_step: best.step,
        kg: best.kg,
    })
}
