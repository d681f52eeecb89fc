//! The rate-distortion sweep of `dymesh eval --plot`: an animation encoded
//! at a list of KG targets, each file decoded and measured (bpfv, KG error,
//! STED).

use crate::plot::RdPoint;
use dymesh_encoder::metrics::{bpfv, sted, ErrorAccumulator, StedParams};
use dymesh_encoder::{decode_all, encode, Animation, ClusterCount, EncodeError, Options, Target};

/// One point per KG target (percent) of `targets`, encoded with `clusters`
/// and the default options otherwise; `progress(kg)` is called before each.
pub fn rd_sweep(
    anim: &Animation,
    targets: &[f64],
    clusters: ClusterCount,
    mut progress: impl FnMut(f64),
) -> Result<Vec<RdPoint>, EncodeError> {
    let errors = ErrorAccumulator::new(anim);
    targets
        .iter()
        .map(|&kg| {
            progress(kg);
            let opts = Options {
                target: Target::Kg(kg),
                clusters,
                ..Options::default()
            };
            let enc = encode(anim, &opts)?;
            let dec = decode_all(&enc.bytes).map_err(EncodeError::Internal)?;
            Ok(RdPoint {
                label: format!("kg {kg}"),
                bpfv: bpfv(enc.bytes.len(), anim.vertex_count, anim.frame_count),
                kg_percent: errors.compare(&dec.positions).kg_percent,
                sted: sted(anim, &dec.positions, StedParams::default()),
            })
        })
        .collect()
}
