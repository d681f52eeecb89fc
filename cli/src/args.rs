//! The rate options every encoding command shares (`--kg`, `--clusters`,
//! ...), and the parsers of their values.

use clap::Args;
use dymesh_encoder::cluster::Method;
use dymesh_encoder::{ClusterCount, Options, Target};

#[derive(Args, Clone)]
pub(crate) struct RateArgs {
    /// Target KG error in percent: the smallest file at most this far from the input (default 0.1).
    #[arg(long, conflicts_with = "error")]
    kg: Option<f64>,
    /// PCA error bound (thesis eq. 3.6, in average edge lengths) instead of a KG target.
    #[arg(long)]
    error: Option<f64>,
    /// Number of clusters, or `auto` for the count that gives the smallest file.
    #[arg(long, default_value = "auto", value_parser = parse_clusters)]
    clusters: ClusterCount,
    /// Clustering method: kmeans-l1, kmeans-l2, facility, edge-collapse, edge-collapse-zero, random.
    #[arg(long, default_value = "kmeans-l1", value_parser = parse_method)]
    clustering: Method,
    /// L_p norm of the trajectory distance (thesis eq. 3.1) for k-means and facility location.
    #[arg(long)]
    distance_norm: Option<f64>,
    /// Connected parts of a cluster with at most this many vertices are drowned into the surrounding cluster.
    #[arg(long, default_value = "10")]
    small_part: usize,
    /// Seed of the random clustering.
    #[arg(long, default_value = "1")]
    seed: u64,
    /// Rounds of k-subspace refinement of the clustering (0 keeps the method's clusters as they are).
    #[arg(long, default_value = "4")]
    refine: usize,
    /// Fix the number of basis vectors instead of choosing it.
    #[arg(long)]
    basis: Option<usize>,
    /// Drop the permutation back to the input's vertex order (smaller files, vertices in traversal order).
    #[arg(long)]
    pub(crate) reorder: bool,
    /// Bits of the quantisation grid over the animation's largest extent.
    #[arg(long, default_value = "20")]
    grid_bits: u32,
}

impl RateArgs {
    pub(crate) fn options(&self) -> Options {
        let target = match (self.kg, self.error) {
            (_, Some(e)) => Target::ErrorBound(e),
            (Some(k), None) => Target::Kg(k),
            (None, None) => Target::Kg(0.1),
        };
        Options {
            target,
            clusters: self.clusters,
            method: self.clustering,
            distance_norm: self.distance_norm,
            small_part: self.small_part,
            seed: self.seed,
            refine_rounds: self.refine,
            basis_size: self.basis,
            reorder: self.reorder,
            grid_bits: self.grid_bits,
        }
    }
}

pub(crate) fn parse_clusters(s: &str) -> Result<ClusterCount, String> {
    if s == "auto" {
        return Ok(ClusterCount::Auto);
    }
    match s.parse::<usize>() {
        Ok(n) if n >= 1 => Ok(ClusterCount::Fixed(n)),
        _ => Err(format!(
            "expected `auto` or a count of at least 1, got `{s}`"
        )),
    }
}

pub(crate) fn parse_method(s: &str) -> Result<Method, String> {
    Method::parse(s).ok_or_else(|| {
        let names: Vec<&str> = Method::ALL.iter().map(|m| m.name()).collect();
        format!("unknown clustering `{s}` (one of: {})", names.join(", "))
    })
}
