//! Clustering never breaks a file: for every method and for hand-made
//! clusterings that repair would never produce (a one-vertex cluster, a
//! cluster spanning several mesh components, many separated parts), the file
//! decodes, with the input's triangles and vertex order, within the target.

use dymesh::canonical_triangles;
use dymesh_cli::synth::{generate, SynthParams};
use dymesh_encoder::cluster::Method;
use dymesh_encoder::metrics::kg_error;
use dymesh_encoder::model::Model;
use dymesh_encoder::Animation;
use dymesh_encoder::{decode_all, encode, ClusterCount, Options, Prepared, Target};

fn anim() -> Animation {
    // A tube and a cube: two mesh components moving differently.
    generate(&SynthParams {
        around: 10,
        along: 14,
        frames: 24,
    })
}

fn check(anim: &Animation, bytes: &[u8], target: f64) {
    let d = decode_all(bytes).expect("decodes");
    assert_eq!(
        canonical_triangles(&d.triangles),
        canonical_triangles(&anim.triangles)
    );
    let kg = kg_error(anim, &d.positions);
    assert!(kg <= target, "KG {kg} > {target}");
}

#[test]
fn every_method_at_several_counts_decodes_exactly() {
    let a = anim();
    for method in Method::ALL {
        for k in [2usize, 5, 40] {
            let opts = Options {
                clusters: ClusterCount::Fixed(k),
                method,
                refine_rounds: 1,
                ..Options::default()
            };
            let e = encode(&a, &opts).unwrap_or_else(|err| panic!("{method:?} K={k}: {err}"));
            assert!(e.basis_sizes.len() <= k && !e.basis_sizes.is_empty());
            assert_eq!(e.cluster_sizes.iter().sum::<usize>(), a.vertex_count);
            check(&a, &e.bytes, 0.1);
        }
    }
}

#[test]
fn auto_count_is_no_larger_than_one_cluster() {
    let a = anim();
    let one = encode(
        &a,
        &Options {
            clusters: ClusterCount::Fixed(1),
            ..Options::default()
        },
    )
    .unwrap();
    let auto = encode(&a, &Options::default()).unwrap();
    assert!(
        auto.bytes.len() <= one.bytes.len(),
        "auto {} > one {}",
        auto.bytes.len(),
        one.bytes.len()
    );
    check(&a, &auto.bytes, 0.1);
}

/// Encodes with exactly these labels (no clustering method, no repair).
fn encode_with_labels(a: &Animation, labels: Vec<u32>) -> Vec<u8> {
    let opts = Options::default();
    let prep = Prepared::new(a, &opts).unwrap();
    let e = Model::new(&prep, labels)
        .encode(Target::Kg(0.2), None)
        .unwrap();
    e.bytes
}

#[test]
fn a_cluster_of_one_vertex() {
    let a = anim();
    let mut labels = vec![0u32; a.vertex_count];
    labels[17] = 1;
    let bytes = encode_with_labels(&a, labels);
    check(&a, &bytes, 0.2);
}

#[test]
fn a_cluster_spanning_several_mesh_components() {
    let a = anim();
    let tube = a.vertex_count - 8;
    // Cluster 0: the first rings of the tube and the cube; cluster 1: the rest.
    let labels: Vec<u32> = (0..a.vertex_count)
        .map(|v| if v < 30 || v >= tube { 0 } else { 1 })
        .collect();
    let bytes = encode_with_labels(&a, labels);
    check(&a, &bytes, 0.2);
}

#[test]
fn many_separated_parts_and_tiny_parts() {
    let a = anim();
    // Stripes around the tube: each cluster falls into many separated parts,
    // some of one or two vertices (virtual bridges everywhere).
    let labels: Vec<u32> = (0..a.vertex_count as u32).map(|v| (v / 3) % 4).collect();
    let bytes = encode_with_labels(&a, labels);
    check(&a, &bytes, 0.2);
}

#[test]
fn reordered_clustered_files_decode() {
    let a = anim();
    let opts = Options {
        clusters: ClusterCount::Fixed(4),
        reorder: true,
        ..Options::default()
    };
    let e = encode(&a, &opts).unwrap();
    let d = decode_all(&e.bytes).unwrap();
    assert!(!d.info.keeps_order());
    assert_eq!(d.triangles.len(), a.triangles.len());
}
