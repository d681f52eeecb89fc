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

/// FNV-1a's offset basis: the hash of an empty trajectory.
const FNV_START: u64 = 0xcbf2_9ce4_8422_2325;

/// One FNV-1a step.
fn fnv(h: u64, b: u32) -> u64 {
    (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
}

/// [`weld`] over frames that arrive a block at a time (the streaming
/// encoder's): the same classes as [`weld`] on the whole animation, with
/// memory for one block and a few words per vertex.
///
/// [`WeldStream::hash`] takes every block of frames in order: it hashes
/// each vertex's trajectory. Vertices whose hashes are equal are
/// candidates; [`WeldStream::candidates`] says whether there are any. If
/// there are, [`WeldStream::compare`] takes every block again, in order,
/// and splits the candidates' sets wherever their bits differ, so that
/// [`WeldStream::finish`] joins exactly the vertices whose trajectories
/// are bit-identical (a hash collision joins nothing).
#[derive(Debug, Clone)]
pub struct WeldStream {
    vertices: usize,
    hashes: Vec<u64>,
    /// Sets of vertices not told apart yet, each in index order.
    sets: Vec<Vec<u32>>,
}

impl WeldStream {
    /// For `vertices` vertices per frame.
    pub fn new(vertices: usize) -> WeldStream {
        WeldStream {
            vertices,
            hashes: vec![FNV_START; vertices],
            sets: Vec::new(),
        }
    }

    /// Hashes the next block of frames (frame-major positions).
    pub fn hash(&mut self, block: &[f32]) {
        let v = self.vertices;
        let frames = block.len() / (3 * v).max(1);
        self.hashes
            .par_iter_mut()
            .enumerate()
            .for_each(|(vert, h)| {
                for f in 0..frames {
                    let i = (f * v + vert) * 3;
                    for x in &block[i..i + 3] {
                        *h = fnv(*h, x.to_bits());
                    }
                }
            });
    }

    /// After every block was hashed: whether any two vertices have equal
    /// hashes (only then is a second pass, [`WeldStream::compare`], needed).
    pub fn candidates(&mut self) -> bool {
        let mut order: Vec<u32> = (0..self.vertices as u32).collect();
        order.sort_unstable_by_key(|&i| (self.hashes[i as usize], i));
        self.sets = order
            .chunk_by(|&a, &b| self.hashes[a as usize] == self.hashes[b as usize])
            .filter(|run| run.len() > 1)
            .map(|run| {
                let mut set = run.to_vec();
                set.sort_unstable();
                set
            })
            .collect();
        !self.sets.is_empty()
    }

    /// Splits the candidate sets on the next block of frames (every block
    /// again, in any order).
    pub fn compare(&mut self, block: &[f32]) {
        let v = self.vertices;
        let frames = block.len() / (3 * v).max(1);
        let bits = |vert: u32| {
            (0..frames).flat_map(move |f| {
                let i = (f * v + vert as usize) * 3;
                block[i..i + 3].iter().map(|x| x.to_bits())
            })
        };
        let split: Vec<Vec<u32>> = std::mem::take(&mut self.sets)
            .into_par_iter()
            .flat_map_iter(|set| {
                let mut parts: Vec<Vec<u32>> = Vec::new();
                for x in set {
                    match parts.iter_mut().find(|p| bits(p[0]).eq(bits(x))) {
                        Some(p) => p.push(x),
                        None => parts.push(vec![x]),
                    }
                }
                parts.into_iter().filter(|p| p.len() > 1)
            })
            .collect();
        self.sets = split;
    }

    /// The classes: each candidate set left is one, the other vertices are
    /// each their own, numbered as [`weld`] numbers them.
    pub fn finish(self) -> Weld {
        let mut root: Vec<u32> = (0..self.vertices as u32).collect();
        for set in &self.sets {
            for &x in &set[1..] {
                root[x as usize] = set[0];
            }
        }
        classes_of_roots(&root)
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
        .map(|vert| bits(vert).fold(FNV_START, fnv))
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
    classes_of_roots(&root)
}

/// The classes of vertices joined to roots (`root[x]`: the smallest index
/// of `x`'s class), numbered in the order of their smallest index.
fn classes_of_roots(root: &[u32]) -> Weld {
    let v = root.len();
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
        assert_eq!(streamed(&anim, 1), w);
    }

    /// [`WeldStream`] over blocks of `frames` frames.
    fn streamed(anim: &Animation, frames: usize) -> Weld {
        let per = 3 * anim.vertex_count * frames;
        let mut s = WeldStream::new(anim.vertex_count);
        for b in anim.positions.chunks(per) {
            s.hash(b);
        }
        if s.candidates() {
            for b in anim.positions.chunks(per) {
                s.compare(b);
            }
        }
        s.finish()
    }

    #[test]
    fn streamed_weld_is_the_whole_weld() {
        // 12 vertices x 5 frames: copies of 0 at 3 and 7 (7 differs in the
        // last frame only), 1 = 5 = 9, the rest apart; and the same with
        // every vertex equal up to its last frame.
        let (v, frames) = (12, 5);
        let mut positions = Vec::new();
        for f in 0..frames {
            for i in 0..v {
                let src = match i {
                    3 => 0,
                    7 if f + 1 < frames => 0,
                    5 | 9 => 1,
                    _ => i,
                };
                positions.extend([src as f32, (f * src) as f32, 1.0]);
            }
        }
        let anim = Animation {
            vertex_count: v,
            frame_count: frames,
            positions,
            ..Default::default()
        };
        let w = weld(&anim);
        assert_eq!(w.classes, 9);
        for block in 1..=frames {
            assert_eq!(streamed(&anim, block), w, "blocks of {block}");
        }
        let mut same = anim.clone();
        for f in 0..frames - 1 {
            for i in 0..v {
                same.positions[(f * v + i) * 3..][..3].copy_from_slice(&[1.0, 2.0, 3.0]);
            }
        }
        let w = weld(&same);
        for block in 1..=frames {
            assert_eq!(streamed(&same, block), w, "blocks of {block}");
        }
        // Hashes that collide everywhere (none taken: every vertex is a
        // candidate): the comparison alone splits the sets exactly.
        for block in 1..=frames {
            let per = 3 * v * block;
            let mut s = WeldStream::new(v);
            assert!(s.candidates());
            for b in anim.positions.chunks(per) {
                s.compare(b);
            }
            assert_eq!(s.finish(), weld(&anim), "blocks of {block}");
        }
    }
}
