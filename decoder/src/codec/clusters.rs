//! The CLUS chunk (FORMAT.md section 6): the cluster table (each cluster's
//! basis size and reconstruction shift), then, along the connectivity
//! traversal, each vertex's cluster label, predicted from an earlier vertex.

use crate::codec::connectivity::Prediction;
use crate::codec::entropy::{code_uniform, BitCoder, BitModel, UIntModel};

/// Most bits of a cluster's reconstruction shift `S_c`.
pub const MAX_SHIFT: u32 = 30;

/// The adaptive models of the CLUS stream: one set for the whole chunk.
#[derive(Debug, Clone, Default)]
pub struct ClusterModels {
    /// Basis sizes `N_c` of the cluster table.
    pub basis_size: UIntModel,
    /// Reconstruction shifts `S_c` of the cluster table.
    pub shift: UIntModel,
    /// "Same label as the reference vertex" of the labels.
    pub same_label: BitModel,
}

impl ClusterModels {
    /// Codes one cluster's entry of the table: its basis size, then its
    /// shift. Returns `(N_c, S_c)` (unchecked).
    pub fn record<C: BitCoder>(&mut self, c: &mut C, basis_size: u32, shift: u32) -> (u32, u32) {
        let n = self.basis_size.code(c, basis_size);
        let s = self.shift.code(c, shift);
        (n, s)
    }
}

/// Codes the cluster label of a vertex: "same as the reference vertex's"
/// with an adaptive bit, else uniformly among the other clusters.
pub fn code_label<C: BitCoder>(
    c: &mut C,
    same: &mut BitModel,
    label: u32,
    reference: Option<u32>,
    clusters: u32,
) -> u32 {
    if clusters <= 1 {
        return 0;
    }
    match reference {
        Some(r) => {
            if c.bit(same, (label != r) as u32) == 0 {
                return r;
            }
            let other = if label > r { label - 1 } else { label };
            let x = code_uniform(c, other, clusters - 1);
            if x >= r {
                x + 1
            } else {
                x
            }
        }
        None => code_uniform(c, label, clusters),
    }
}

/// The vertex whose label predicts a new vertex's label: the first one its
/// prediction names.
pub fn label_reference(p: Prediction) -> Option<u32> {
    match p {
        Prediction::None => None,
        Prediction::Delta(a) | Prediction::Average(a, _) => Some(a),
        Prediction::Parallelogram { left, .. } => Some(left),
    }
}
