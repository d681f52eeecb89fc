//! The working memory of every conformance vector is FORMAT.md section 8's
//! formula, and the figure it has always been (the decoder memory that
//! `dymesh info` and BENCHMARKS.md report): a change to the layout shows
//! here.

use dymesh_decoder::{Decoder, Info};

/// Each vector and its `Info::work_words()`.
const VECTORS: [(&str, &[u8], usize); 9] = [
    v(
        "parts-clusters5",
        include_bytes!("../../tests/vectors/parts-clusters5.dym"),
        1163,
    ),
    v(
        "parts-coarse",
        include_bytes!("../../tests/vectors/parts-coarse.dym"),
        894,
    ),
    v(
        "parts-one-frame",
        include_bytes!("../../tests/vectors/parts-one-frame.dym"),
        216,
    ),
    v(
        "torus-basis3",
        include_bytes!("../../tests/vectors/torus-basis3.dym"),
        582,
    ),
    v(
        "torus-clusters6-reorder",
        include_bytes!("../../tests/vectors/torus-clusters6-reorder.dym"),
        1810,
    ),
    v(
        "torus-fine-reorder",
        include_bytes!("../../tests/vectors/torus-fine-reorder.dym"),
        676,
    ),
    v(
        "tube-cube-clusters4",
        include_bytes!("../../tests/vectors/tube-cube-clusters4.dym"),
        1520,
    ),
    v(
        "tube-cube-keep",
        include_bytes!("../../tests/vectors/tube-cube-keep.dym"),
        1289,
    ),
    v(
        "tube-cube-reorder",
        include_bytes!("../../tests/vectors/tube-cube-reorder.dym"),
        1289,
    ),
];

const fn v(
    name: &'static str,
    bytes: &'static [u8],
    words: usize,
) -> (&'static str, &'static [u8], usize) {
    (name, bytes, words)
}

/// FORMAT.md section 8, "Working memory", with `L = 8`.
fn formula(i: &Info) -> u64 {
    let l = 8;
    let (v, k, f) = (
        u64::from(i.vertex_count),
        u64::from(i.cluster_count),
        u64::from(i.frame_count),
    );
    let n = u64::from(i.basis_total);
    let c = &i.connectivity;
    let coef = (u64::from(i.coefficient_count) + (l - 1) * n + v + (l - 1) * k) / 2 + 1;
    11 * k
        + 2 * n
        + (v + (l - 1) * k)
        + v
        + 3 * f * k
        + u64::from(i.basis_words)
        + 4 * u64::from(c.border_elements)
        + 2 * u64::from(c.stack_depth)
        + coef.max(v + (v + 1).max(4 * f))
}

#[test]
fn every_vector_needs_the_documented_working_memory() {
    for (name, bytes, words) in VECTORS {
        let info = Info::parse(bytes).unwrap();
        assert_eq!(info.work_words(), words, "{name}");
        assert_eq!(formula(&info), words as u64, "{name}");
        assert_eq!(info.work_bytes(), 4 * words, "{name}");
        // Exactly that much is enough, one word less is not.
        let mut work = vec![0i32; words];
        assert!(
            Decoder::new(bytes, &mut work[..words - 1]).is_err(),
            "{name}"
        );
        let dec = Decoder::new(bytes, &mut work).unwrap();
        assert!(dec.cluster(info.cluster_count).is_none(), "{name}");
    }
}
