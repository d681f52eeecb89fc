//! The clustering methods and their parameters.

/// A vertex clustering method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// k-means with the L1 distance (thesis' recommendation; the default).
    KMeansL1,
    /// k-means with the Euclidean distance.
    KMeansL2,
    /// Facility location (thesis 3.1.3).
    Facility,
    /// Edge collapses driven by the FAMC motion-compensation error (3.1.4).
    EdgeCollapse,
    /// Edge collapses driven by thresholded feature vectors (eq. 3.5).
    EdgeCollapseZero,
    /// Random seeds grown over the mesh (4.2).
    Random,
}

impl Method {
    /// Every method, in the order of the thesis.
    pub const ALL: [Method; 6] = [
        Method::KMeansL1,
        Method::KMeansL2,
        Method::Facility,
        Method::EdgeCollapse,
        Method::EdgeCollapseZero,
        Method::Random,
    ];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Method::KMeansL1 => "kmeans-l1",
            Method::KMeansL2 => "kmeans-l2",
            Method::Facility => "facility",
            Method::EdgeCollapse => "edge-collapse",
            Method::EdgeCollapseZero => "edge-collapse-zero",
            Method::Random => "random",
        }
    }

    /// The method of a command-line name (ASCII case-insensitive).
    pub fn parse(s: &str) -> Option<Method> {
        Method::ALL
            .into_iter()
            .find(|m| m.name().eq_ignore_ascii_case(s.trim()))
    }

    /// The L_p exponent used when [`ClusterOptions::distance_norm`] is "auto"
    /// (not a positive finite number): 2 for kmeans-l2, 1 otherwise.
    pub fn default_norm(self) -> f64 {
        match self {
            Method::KMeansL2 => 2.0,
            _ => 1.0,
        }
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Clustering parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct ClusterOptions {
    /// The method.
    pub method: Method,
    /// Requested number of clusters `K` (0 is treated as 1; at most `V`).
    pub clusters: usize,
    /// The `p` of the L_p distance (eq. 3.1) used by k-means and facility
    /// location. A value that is not a positive finite number (the default,
    /// 0) means the method's own: 1 for kmeans-l1 and facility, 2 for
    /// kmeans-l2 ([`Method::default_norm`]). An explicit value overrides the
    /// method's (kmeans-l1 with `distance_norm = 3` is L3 k-means).
    pub distance_norm: f64,
    /// Repair threshold: separated parts of a cluster with at most this many
    /// vertices are drowned (parts of fewer than 3 vertices always are).
    pub small_part: usize,
    /// Seed of the random method (and of the candidate sampling of facility
    /// location).
    pub seed: u64,
    /// Threshold of edge-collapse-zero, relative: a feature coefficient is
    /// "zero" when its magnitude is below `zero_threshold` times the
    /// root-mean-square of the first (largest) feature column.
    pub zero_threshold: f64,
}

impl Default for ClusterOptions {
    fn default() -> Self {
        ClusterOptions {
            method: Method::KMeansL1,
            clusters: 8,
            distance_norm: 0.0,
            small_part: 10,
            seed: 0,
            zero_threshold: 0.02,
        }
    }
}

impl ClusterOptions {
    /// The default options with another method.
    pub fn for_method(method: Method) -> Self {
        ClusterOptions {
            method,
            ..ClusterOptions::default()
        }
    }

    /// The L_p exponent actually used.
    pub fn norm(&self) -> f64 {
        if self.distance_norm.is_finite() && self.distance_norm > 0.0 {
            self.distance_norm
        } else {
            self.method.default_norm()
        }
    }
}
