//! The CLUS chunk: the cluster records (basis size and shift per cluster),
//! then every vertex's label in traversal order, each coded against the
//! label of the vertex its connectivity prediction names.

use super::coefficients::Traversal;
use super::range::{BitModel, RangeEncoder, UIntModel};
use crate::quantize::QuantCluster;
use dymesh_decoder::codec::clusters::{code_label, label_reference};

/// The CLUS chunk: the records of `clusters`, then the label of every
/// geometry vertex along `t` (aliases have none), exactly as the decoder's
/// setup reads them.
pub fn chunk(clusters: &[QuantCluster], t: Traversal<'_>) -> Vec<u8> {
    let mut enc = RangeEncoder::new();
    let mut sizes = UIntModel::new();
    let mut shifts = UIntModel::new();
    for c in clusters {
        sizes.code(&mut enc, c.n as u32);
        shifts.code(&mut enc, c.shift);
    }
    let mut same_label = BitModel::new();
    for ((&row, &prediction), &alias) in t.order.iter().zip(t.predictions).zip(t.alias) {
        if alias {
            continue;
        }
        let reference = label_reference(prediction).map(|id| t.label_of(id));
        code_label(
            &mut enc,
            &mut same_label,
            t.labels[row as usize],
            reference,
            t.cluster_count,
        );
    }
    enc.finish()
}
