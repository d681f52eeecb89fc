//! The working memory of every conformance vector is FORMAT.md section 8's
//! formula (the decoder memory that `dymesh info` and BENCHMARKS.md
//! report): exactly that much decodes, one word less does not. A change to
//! the layout shows here.

use dymesh_decoder::{Decoder, Info};
use std::path::PathBuf;

/// FORMAT.md section 8, "Working memory", with `L = 8`; `F` is the most
/// frames of a segment (section 1.1: the frame count for one segment).
fn formula(i: &Info) -> u64 {
    let l = 8;
    let (v, k, f) = (
        u64::from(i.vertex_count),
        u64::from(i.cluster_count),
        u64::from(i.segment_frames),
    );
    let c = &i.connectivity;
    let (coded, g) = (
        u64::from(c.vertex_count),
        u64::from(i.geometry_vertex_count()),
    );
    let e = v - g;
    let n = u64::from(i.basis_total);
    let slots = g + (l - 1) * k;
    let coef = (u64::from(i.coefficient_count) + (l - 1) * n + slots) / 2 + 1;
    let temporaries = v + 2 * g + 1 + (v + 1).max(4 * f);
    // The models (format 4): a series chunk's (step and 24 residual
    // models) or COEF's (`predicted` and 6 per component context).
    let models = (2 * 127 + 24 * 128).max(1 + u64::from(i.max_basis).min(24) * 6 * 128);
    11 * k
        + 2 * n
        + slots
        + coded
        + 3 * f * k
        + u64::from(i.basis_words)
        + 4 * u64::from(c.border_elements)
        + 2 * u64::from(c.stack_depth)
        + 4 * e
        + 5 * u64::from(i.named_groups)
        + coef.max(temporaries)
        + models
}

#[test]
fn every_vector_needs_the_documented_working_memory() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tests/vectors");
    let manifest = std::fs::read_to_string(dir.join("manifest.txt")).unwrap();
    let mut count = 0;
    for name in manifest
        .lines()
        .filter_map(|l| l.strip_prefix("vector "))
        .filter_map(|l| l.split(' ').next())
    {
        let bytes = std::fs::read(dir.join(name)).unwrap();
        let info = Info::parse(&bytes).unwrap();
        let words = info.work_words();
        assert_eq!(formula(&info), words as u64, "{name}");
        assert_eq!(info.work_bytes(), 4 * words, "{name}");
        // Exactly that much is enough, one word less is not.
        let mut work = vec![0i32; words];
        assert!(
            Decoder::new(&bytes, &mut work[..words - 1]).is_err(),
            "{name}"
        );
        let dec = Decoder::new(&bytes, &mut work).unwrap();
        assert!(dec.cluster(info.cluster_count).is_none(), "{name}");
        count += 1;
    }
    assert!(count >= 16, "{count} vectors");
}
