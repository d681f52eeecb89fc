//! Vertex clustering (thesis 3.1) and the repair of split clusters (3.4).
//!
//! Every method returns one label per vertex; [`cluster`] then passes the
//! labels through the same post-processing:
//!
//! 1. if a method produced more than the requested `K` clusters (only
//!    possible with the mesh-driven methods when the mesh has more connected
//!    components than `K`), the smallest cluster is merged into the cluster
//!    whose mean feature vector is nearest (Euclidean), repeatedly, until `K`
//!    remain ([`merge_to_count`]);
//! 2. [`repair`] drowns small separated parts of clusters;
//! 3. isolated vertices (in no triangle) join the cluster whose mean feature
//!    vector (over the vertices that are in triangles) is nearest;
//! 4. labels are made contiguous, `0..K'`, in order of first appearance by
//!    vertex index.
//!
//! Every step is deterministic: the parallel parts (rayon) compute values
//! independently per item and never reduce floating-point values in an order
//! that depends on the scheduling, so the labels do not depend on the thread
//! count.
//!
//! The methods (one file each):
//! - [`Method::KMeansL1`] / [`Method::KMeansL2`]: k-means on the PCA
//!   features ([`kmeans`]);
//! - [`Method::Facility`]: facility location ([`facility`]);
//! - [`Method::EdgeCollapse`] / [`Method::EdgeCollapseZero`]: hierarchical
//!   clustering by edge collapses with the FAMC cost or the thresholded-vector
//!   cost ([`edge_collapse`]);
//! - [`Method::Random`]: random seeds grown over the mesh ([`random`]).

mod adjacency;
mod distance;
pub mod edge_collapse;
pub mod facility;
mod input;
pub mod kmeans;
mod labels;
mod method;
pub mod random;
mod repair;
mod rng;

pub use adjacency::Adjacency;
pub use input::{ClusterInput, Points};
pub use labels::merge_to_count;
pub use method::{ClusterOptions, Method};
pub use repair::repair;

use labels::{assign_isolated, relabel_contiguous};

/// Labels in `0..K'` (contiguous, `1 <= K' <= clusters requested`), one per
/// vertex, after repair. Empty when `vertex_count` is 0.
pub fn cluster(input: &ClusterInput, opts: &ClusterOptions) -> Vec<u32> {
    let v = input.vertex_count;
    if v == 0 {
        return Vec::new();
    }
    let k = opts.clusters.clamp(1, v);
    let adj = Adjacency::new(v, input.triangles);
    let points = Points::of_input(input);
    let mut labels = match opts.method {
        Method::KMeansL1 | Method::KMeansL2 => kmeans::kmeans(&points, k, opts.norm()),
        Method::Facility => facility::facility(&points, k, opts.norm(), opts.seed),
        Method::EdgeCollapse => edge_collapse::famc(input, &points, &adj, k),
        Method::EdgeCollapseZero => edge_collapse::zero(&points, &adj, k, opts.zero_threshold),
        Method::Random => random::random(&adj, k, opts.seed),
    };
    labels.resize(v, 0);
    merge_to_count(&mut labels, k, &points);
    repair::repair_with(&mut labels, &adj, opts.small_part);
    assign_isolated(&mut labels, &adj, &points);
    relabel_contiguous(&mut labels);
    labels
}

#[cfg(test)]
mod tests;
