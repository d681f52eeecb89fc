//! Encoding time against the animation's size (issue 6.4: about linear in
//! `V x F` at a fixed basis size). Prints a table; run with
//! `cargo test --release -p dymesh --test scaling -- --ignored --nocapture`.

use dymesh_cli::synth::{generate, SynthParams};
use dymesh_encoder::{encode_timed, ClusterCount, Options};
use std::time::Instant;

#[test]
#[ignore = "a timing study, not a check"]
fn encode_time_against_size() {
    println!(
        "V F clusters | bytes kg basis | seconds: total global cluster_pca clustering rate_search"
    );
    for (v, f) in [(1000, 100), (1000, 1000), (10000, 100), (10000, 1000)] {
        let anim = generate(&SynthParams::with_size(v, f));
        for clusters in [ClusterCount::Fixed(1), ClusterCount::Auto] {
            let opts = Options {
                clusters,
                ..Options::default()
            };
            let t = Instant::now();
            let (e, st) = encode_timed(&anim, &opts).unwrap();
            println!(
                "{} {} {:?} | {} {:.4} {:?} | {:.2} {:.2} {:.2} {:.2} {:.2}",
                anim.vertex_count,
                anim.frame_count,
                clusters,
                e.bytes.len(),
                e.kg,
                e.basis_sizes,
                t.elapsed().as_secs_f64(),
                st.global_pca,
                st.cluster_pca,
                st.clustering,
                st.rate_search
            );
        }
    }
}
