//! Welding: input vertices whose trajectories are bit-identical in every
//! frame (the copies a glTF exporter writes at UV seams and hard edges, or
//! every vertex of an unindexed mesh) are one *class*, coded once. Takes an
//! [`Animation`], gives each input vertex its class.
//!
//! Identical means the same `f32` bits on every axis of every frame (`0.0`
//! and `-0.0` differ): two vertices that merely meet in some frames stay
//! apart. Classes are numbered in the order of their smallest input index.

use crate::animation::Animation;
use rayon::prelude::*;

/// The classes of an animation's vertices.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Weld {
    /// Per input vertex, its class.
    pub class_of: Vec<u32>,
    /// Number of classes.
    pub classes: usize,
}

impl Weld {
    /// Every vertex its own class.
    pub fn identity(vertices: usize) -> Weld {
        Weld {
            class_of: (0..vertices as u32).collect(),
            classes: vertices,
        }
    }
}

/// Welds the vertices of `anim` whose trajectories are bit-identical.
pub fn weld(anim: &Animation) -> Weld {
    let v = anim.vertex_count;
    let bits = |vert: usize| {
        (0..anim.frame_count).flat_map(move |f| {
            let i = (f * v + vert) * 3;
            anim.positions[i..i + 3].iter().map(|x| x.to_bits())
        })
    };
    // FNV-1a over the trajectory's bits: equal trajectories, equal hashes.
    let hashes: Vec<u64> = (0..v)
        .into_par_iter()
        .map(|vert| {
            bits(vert).fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
                (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
            })
        })
        .collect();
    let mut order: Vec<u32> = (0..v as u32).collect();
    order.sort_unstable_by_key(|&i| (hashes[i as usize], i));
    // Within a run of equal hashes, each vertex joins the first earlier one
    // with the same trajectory (a hash collision starts a class of its own).
    let mut root: Vec<u32> = (0..v as u32).collect();
    let mut run = 0;
    while run < order.len() {
        let mut end = run + 1;
        while end < order.len() && hashes[order[end] as usize] == hashes[order[run] as usize] {
            end += 1;
        }
        for i in run + 1..end {
            let x = order[i] as usize;
            if let Some(&r) = order[run..i]
                .iter()
                .find(|&&r| root[r as usize] == r && bits(r as usize).eq(bits(x)))
            {
                root[x] = r;
            }
        }
        run = end;
    }
    // Classes in the order of their smallest index (each root is the
    // smallest index of its class: `order` is sorted by index within a run).
    let mut class_of = vec![0u32; v];
    let mut classes = 0u32;
    for x in 0..v {
        let r = root[x] as usize;
        class_of[x] = if r == x {
            classes += 1;
            classes - 1
        } else {
            class_of[r]
        };
    }
    Weld {
        class_of,
        classes: classes as usize,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_trajectories_weld_and_others_do_not() {
        // Vertices 0 and 2 identical; 1 meets 0 in frame 0 only; 3 is -0.0.
        let positions = vec![
            0.0, 1.0, 2.0, 0.0, 1.0, 2.0, 0.0, 1.0, 2.0, -0.0, 1.0, 2.0, // frame 0
            5.0, 1.0, 2.0, 6.0, 1.0, 2.0, 5.0, 1.0, 2.0, 5.0, 1.0, 2.0, // frame 1
        ];
        let anim = Animation {
            vertex_count: 4,
            frame_count: 2,
            positions,
            ..Default::default()
        };
        let w = weld(&anim);
        assert_eq!(w.class_of, vec![0, 1, 0, 2]);
        assert_eq!(w.classes, 3);
    }
}
