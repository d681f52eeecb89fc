//! The driver: takes an [`Animation`] and [`Options`], gives the [`Encoded`]
//! file. It prepares the animation once, then for each cluster count tried
//! clusters the vertices, fits the [`Model`], runs the rate control on it
//! and refines the clustering while the file shrinks; `ClusterCount::Auto`
//! descends over the count (thesis 3.4, 4.1).

use crate::animation::Animation;
use crate::cluster::{self, ClusterInput, ClusterOptions, Method};
use crate::error::EncodeError;
use crate::model::{Encoded, Model};
use crate::options::{ClusterCount, Options, Target};
use crate::prepare::Prepared;
use crate::ratecontrol::{self, Effort, Hint, Searched};
use crate::refine::refine;
use crate::timing::{Stage, StageTimes};

/// Encodes `anim` as `opts` asks.
pub fn encode(anim: &Animation, opts: &Options) -> Result<Encoded, EncodeError> {
    Ok(encode_timed(anim, opts)?.0)
}

/// [`encode`], and where it spent its time.
pub fn encode_timed(
    anim: &Animation,
    opts: &Options,
) -> Result<(Encoded, StageTimes), EncodeError> {
    let prep = Prepared::new(anim, opts)?;
    let encoded = encode_prepared(&prep, opts)?;
    Ok((encoded, prep.stage_times()))
}

/// Clusters the vertices as `opts` asks (`clusters` of them, before repair),
/// on the prepared trajectories and their global subspace coordinates.
pub fn cluster_vertices(prep: &Prepared, opts: &Options, clusters: usize) -> Vec<u32> {
    prep.clock.timed(Stage::Clustering, || {
        if clusters <= 1 {
            return vec![0; prep.anim.vertex_count];
        }
        let dim = (2 * clusters).clamp(16, 64);
        let features = prep.cluster_features(dim);
        let input = ClusterInput {
            vertex_count: prep.anim.vertex_count,
            frames: prep.anim.frame_count,
            trajectories: &prep.trajectories,
            features: &features,
            feature_dim: dim.min(prep.subspace_rank()),
            triangles: &prep.anim.triangles,
        };
        let mut copts = ClusterOptions {
            method: opts.method,
            clusters,
            small_part: opts.small_part,
            seed: opts.seed,
            ..Default::default()
        };
        if let Some(p) = opts.distance_norm {
            copts.distance_norm = p;
        } else if opts.method == Method::KMeansL2 {
            copts.distance_norm = 2.0;
        }
        cluster::cluster(&input, &copts)
    })
}

/// A clustering, its model and the best file the rate control found for it.
struct Trial<'p> {
    model: Model<'p>,
    searched: Searched,
}

impl Trial<'_> {
    fn len(&self) -> usize {
        self.searched.candidate.bytes.len()
    }
}

/// The rate control for one clustering at `effort`.
fn search_model<'p>(
    prep: &'p Prepared,
    model: Model<'p>,
    opts: &Options,
    effort: Effort,
    hint: Hint,
) -> Result<Trial<'p>, EncodeError> {
    let searched = prep.clock.timed(Stage::RateSearch, || match opts.target {
        Target::Kg(kg) => ratecontrol::search(&model, kg, opts.basis_size, effort, hint)?
            .ok_or(EncodeError::Unreachable { kg }),
        Target::ErrorBound(bound) => Ok(Searched {
            candidate: model.bound_candidate(bound, opts.basis_size)?,
            hint,
            level: None,
        }),
    })?;
    Ok(Trial { model, searched })
}

/// Encodes with a prepared animation: a fixed cluster count, or the descent
/// over the count that `ClusterCount::Auto` asks for.
///
/// Every clustering tried is judged by an [`Effort::Estimate`] search (the
/// levels compared on undecoded files, the winner decoded); the clustering
/// that is kept in the end gets an [`Effort::Full`] search. Each search
/// starts from what the one before learned ([`Hint`]), in the fixed order
/// the counts are tried in.
pub fn encode_prepared(prep: &Prepared, opts: &Options) -> Result<Encoded, EncodeError> {
    // Each count is judged after one refinement round (refined clusterings
    // favour other counts than raw ones); the winner gets the remaining rounds.
    let during_descent = opts.refine_rounds.min(1);
    let mut hint = Hint::default();
    let mut at = |k: usize| -> Result<Trial, EncodeError> {
        let model = Model::new(prep, cluster_vertices(prep, opts, k));
        let first = search_model(prep, model, opts, Effort::Estimate, hint)?;
        let trial = refine_while_smaller(prep, opts, first, during_descent)?;
        hint = trial.searched.hint;
        Ok(trial)
    };
    let best = match opts.clusters {
        ClusterCount::Fixed(k) => at(k.min(prep.anim.vertex_count))?,
        ClusterCount::Auto => {
            ratecontrol::descend_cluster_count(prep.anim.vertex_count, &mut at, Trial::len)?.0
        }
    };
    let best = refine_while_smaller(prep, opts, best, opts.refine_rounds - during_descent)?;
    if !matches!(opts.target, Target::Kg(_)) {
        return Ok(best.model.encoded(best.searched.candidate));
    }
    let Trial { model, searched } = best;
    let last = search_model(prep, model, opts, Effort::Full, searched.hint)?;
    // The full search starts over from the estimates; keep the smaller.
    let candidate = if last.len() <= searched.candidate.bytes.len() {
        last.searched.candidate
    } else {
        searched.candidate
    };
    Ok(last.model.encoded(candidate))
}

/// Up to `rounds` rounds of k-subspace refinement, kept while the file
/// shrinks. A round is two assignment steps (each vertex to the cluster
/// whose subspace codes it cheapest, see [`refine`], then the cluster PCAs
/// again) and one rate search.
fn refine_while_smaller<'p>(
    prep: &'p Prepared,
    opts: &Options,
    mut best: Trial<'p>,
    rounds: usize,
) -> Result<Trial<'p>, EncodeError> {
    for _ in 0..rounds {
        let c = &best.searched.candidate;
        if c.sizes.len() < 2 {
            break;
        }
        let labels = refine(&best.model, &c.sizes, c.step, opts.small_part);
        if labels == best.model.labels() {
            break;
        }
        // A second assignment step against the moved clusters' own PCAs
        // (same sizes and step): a round gets closer to a fixed point of
        // the k-subspace iteration before the rate control judges it.
        let mut model = Model::new(prep, labels);
        let again = refine(&model, &c.sizes, c.step, opts.small_part);
        if again != model.labels() {
            model = Model::new(prep, again);
        }
        let hint = best.searched.hint;
        let next = search_model(prep, model, opts, Effort::Estimate, hint)?;
        if next.len() >= best.len() {
            break;
        }
        best = next;
    }
    Ok(best)
}
