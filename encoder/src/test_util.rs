//! Helpers shared by the crate's unit tests.

/// Triangles of an `nx x ny` grid whose vertex `(i, j)` is `base + j * nx + i`.
pub(crate) fn grid_triangles(nx: usize, ny: usize, base: usize) -> Vec<[u32; 3]> {
    let mut t = Vec::new();
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let a = (base + j * nx + i) as u32;
            let b = a + 1;
            let c = a + nx as u32;
            let d = c + 1;
            t.push([a, b, d]);
            t.push([a, d, c]);
        }
    }
    t
}
