//! Wavefront OBJ meshes: reader (positions and faces) and writer.
//!
//! Read: `v x y z [w]` lines (also the `v x y z r g b` vertex-colour
//! extension; only x, y, z are kept) and `f` lines whose corners are `a`,
//! `a/b`, `a//c` or `a/b/c` (only the vertex index `a` is used). Negative
//! indices are relative to the vertices defined so far (`-1` is the last
//! one); positive indices may refer to vertices defined further down the
//! file. `#` starts a comment anywhere on a line; blank lines, CRLF line ends
//! and a UTF-8 byte order mark are accepted. Every other statement (`vn`,
//! `vt`, `g`, `o`, `s`, `usemtl`, `mtllib`, `l`, `p`, free-form geometry ...)
//! is ignored. Line continuations (`\` at the end of a line) are not
//! supported.
//!
//! A face with n > 3 vertices `a b c d ...` is fan-triangulated into
//! `a b c`, `a c d`, ... which keeps its orientation.
//!
//! # Rejected meshes
//!
//! Besides malformed lines, the reader refuses (naming the face's line):
//! - degenerate triangles, which use one vertex twice (also those a fan
//!   triangulation of a polygon with a repeated vertex produces);
//! - exact duplicate triangles: the same three vertices in the same cyclic
//!   order as an earlier triangle (the same face listed twice).
//!
//! Both make the mesh non-manifold, and the connectivity coder downstream
//! (EdgeBreaker on a corner table) needs a manifold mesh; refusing them here
//! gives the user a message pointing at the offending line instead of a
//! failure deep inside the encoder. A triangle with the same vertices in the
//! opposite orientation is accepted (each edge is then still used once in
//! each direction). Meshes without any face are refused too (an animation needs
//! triangles), and so are files with a NUL byte (binary data, not an OBJ).

use super::error::InputError;
use super::file::{invalid_input, read_file, write_atomic};
use crate::animation::canonical_rotation;
use std::fmt::Write as _;
use std::io;
use std::path::Path;

/// A mesh read from an OBJ file.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjMesh {
    /// Vertex positions, flat `[x, y, z, x, y, z, ...]`, in `v` line order.
    pub positions: Vec<f32>,
    /// Triangles (0-based vertex indices), in file order, polygons
    /// fan-triangulated.
    pub triangles: Vec<[u32; 3]>,
    /// For each triangle, the (1-based) line of the `f` statement it comes
    /// from, so later stages can point at the input.
    pub triangle_lines: Vec<usize>,
}

impl ObjMesh {
    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len() / 3
    }
}

/// Reads and validates an OBJ file.
pub fn read(path: &Path) -> Result<ObjMesh, InputError> {
    let bytes = read_file(path)?;
    parse(&bytes, path)
}

/// Parses and validates OBJ text; `path` is only used in error messages.
pub fn parse(bytes: &[u8], path: &Path) -> Result<ObjMesh, InputError> {
    parse_with(bytes, path, true)
}

/// Like [`parse`]; the duplicate-triangle check can be skipped when the
/// caller compares the triangles with an already validated list.
pub(crate) fn parse_with(
    bytes: &[u8],
    path: &Path,
    check_duplicates: bool,
) -> Result<ObjMesh, InputError> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let mut positions: Vec<f32> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut triangle_lines: Vec<usize> = Vec::new();
    let mut corners: Vec<u32> = Vec::new();
    // The first positive index too large for u32 (always out of range),
    // reported once the vertex count is known.
    let mut huge_index: Option<(usize, i64)> = None;
    let mut vertex_count: usize = 0;

    let syntax = |line: usize, message: String| InputError::Syntax {
        path: path.to_path_buf(),
        line,
        message,
    };

    for (i, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        let line = i + 1;
        // OBJ is text: a NUL byte means some binary file was given.
        if raw.contains(&0) {
            return Err(syntax(line, "not an OBJ file (binary data)".to_string()));
        }
        let content = raw.split(|&b| b == b'#').next().unwrap_or(raw);
        let mut tokens = content
            .split(|b| b.is_ascii_whitespace())
            .filter(|t| !t.is_empty());
        let Some(keyword) = tokens.next() else {
            continue;
        };
        match keyword {
            b"v" => {
                let mut xyz = [0f32; 3];
                let mut n = 0usize;
                for tok in tokens {
                    let value = parse_f32(tok).ok_or_else(|| InputError::BadNumber {
                        path: path.to_path_buf(),
                        line,
                        token: lossy(tok),
                        what: "coordinate",
                    })?;
                    if let Some(slot) = xyz.get_mut(n) {
                        if !value.is_finite() {
                            return Err(InputError::NonFiniteCoordinate {
                                path: path.to_path_buf(),
                                line,
                                token: lossy(tok),
                            });
                        }
                        *slot = value;
                    }
                    n += 1;
                }
                if n < 3 {
                    return Err(syntax(
                        line,
                        format!("vertex with {n} coordinates (expected `v x y z`)"),
                    ));
                }
                if n > 7 {
                    return Err(syntax(
                        line,
                        format!("vertex with {n} values (expected `v x y z [w]`)"),
                    ));
                }
                if vertex_count >= u32::MAX as usize {
                    return Err(syntax(line, format!("more than {} vertices", u32::MAX)));
                }
                positions.extend_from_slice(&xyz);
                vertex_count += 1;
            }
            b"f" => {
                corners.clear();
                for tok in tokens {
                    let index_tok = tok.split(|&b| b == b'/').next().unwrap_or(tok);
                    if index_tok.is_empty() {
                        return Err(syntax(
                            line,
                            format!("face corner `{}` has no vertex index", lossy(tok)),
                        ));
                    }
                    let index = parse_i64(index_tok).ok_or_else(|| InputError::BadNumber {
                        path: path.to_path_buf(),
                        line,
                        token: lossy(index_tok),
                        what: "vertex index",
                    })?;
                    let resolved = if index > 0 {
                        match u32::try_from(index - 1) {
                            Ok(v) => v,
                            Err(_) => {
                                huge_index.get_or_insert((line, index));
                                u32::MAX
                            }
                        }
                    } else if index < 0 {
                        // `vertex_count` < u32::MAX, so this fits in i64 and
                        // a non-negative result fits in u32.
                        let r = (vertex_count as i64).checked_add(index).unwrap_or(-1);
                        match u32::try_from(r) {
                            Ok(v) => v,
                            Err(_) => {
                                return Err(InputError::FaceIndexOutOfRange {
                                    path: path.to_path_buf(),
                                    line,
                                    index,
                                    vertex_count,
                                })
                            }
                        }
                    } else {
                        return Err(InputError::FaceIndexZero {
                            path: path.to_path_buf(),
                            line,
                        });
                    };
                    corners.push(resolved);
                }
                let Some((&first, rest)) = corners.split_first() else {
                    return Err(InputError::FaceTooFewVertices {
                        path: path.to_path_buf(),
                        line,
                        count: 0,
                    });
                };
                if corners.len() < 3 {
                    return Err(InputError::FaceTooFewVertices {
                        path: path.to_path_buf(),
                        line,
                        count: corners.len(),
                    });
                }
                for pair in rest.windows(2) {
                    if let [b, c] = *pair {
                        triangles.push([first, b, c]);
                        triangle_lines.push(line);
                    }
                }
            }
            _ => {}
        }
    }

    // Checks that need the whole file, in triangle (file) order.
    for (t, &line) in triangles.iter().zip(&triangle_lines) {
        if let Some((huge_line, index)) = huge_index {
            if huge_line <= line {
                return Err(InputError::FaceIndexOutOfRange {
                    path: path.to_path_buf(),
                    line: huge_line,
                    index,
                    vertex_count,
                });
            }
        }
        if let Some(&bad) = t.iter().find(|&&v| v as usize >= vertex_count) {
            return Err(InputError::FaceIndexOutOfRange {
                path: path.to_path_buf(),
                line,
                index: i64::from(bad) + 1,
                vertex_count,
            });
        }
        let [a, b, c] = *t;
        if a == b || b == c || a == c {
            return Err(InputError::DegenerateFace {
                path: path.to_path_buf(),
                line,
                triangle: *t,
            });
        }
    }
    if triangles.is_empty() {
        return Err(InputError::NoTriangles {
            path: path.to_path_buf(),
        });
    }
    if check_duplicates {
        check_no_duplicates(&triangles, &triangle_lines, path)?;
    }
    Ok(ObjMesh {
        positions,
        triangles,
        triangle_lines,
    })
}

/// Refuses a triangle equal, up to rotation, to an earlier one. Reports the
/// duplicate with the smallest index (the first one met reading the file).
fn check_no_duplicates(
    triangles: &[[u32; 3]],
    lines: &[usize],
    path: &Path,
) -> Result<(), InputError> {
    let mut keyed: Vec<([u32; 3], usize)> = triangles
        .iter()
        .enumerate()
        .map(|(i, &t)| (canonical_rotation(t), i))
        .collect();
    keyed.sort_unstable();
    let mut worst: Option<(usize, usize)> = None; // (later, earlier) triangle index
    for pair in keyed.windows(2) {
        if let [(ka, ia), (kb, ib)] = *pair {
            if ka == kb && worst.is_none_or(|(later, _)| ib < later) {
                worst = Some((ib, ia));
            }
        }
    }
    // Within a run of equal keys, indices are sorted, so `ia` of the pair
    // whose `ib` is smallest is the first occurrence.
    match worst {
        None => Ok(()),
        Some((later, earlier)) => {
            let line_of = |i: usize| lines.get(i).copied().unwrap_or(0);
            Err(InputError::DuplicateFace {
                path: path.to_path_buf(),
                line: line_of(later),
                first_line: line_of(earlier),
                triangle: triangles.get(later).copied().unwrap_or_default(),
            })
        }
    }
}

fn parse_f32(tok: &[u8]) -> Option<f32> {
    std::str::from_utf8(tok).ok()?.parse().ok()
}

fn parse_i64(tok: &[u8]) -> Option<i64> {
    std::str::from_utf8(tok).ok()?.parse().ok()
}

fn lossy(tok: &[u8]) -> String {
    String::from_utf8_lossy(tok).into_owned()
}

/// Appends `x` as the shortest decimal that reads back as the same f32
/// (plain notation for ordinary magnitudes, exponent notation otherwise).
fn push_f32(out: &mut String, x: f32) {
    let a = x.abs();
    let _ = if a == 0.0 || (1e-5..1e16).contains(&a) || !a.is_finite() {
        write!(out, "{x}")
    } else {
        write!(out, "{x:e}")
    };
}

/// The OBJ text of one frame: `v` lines for `positions` (flat x, y, z), then
/// `f` lines (1-based). Fails if `positions` is not a multiple of 3 or a
/// triangle refers to a missing vertex.
pub fn to_bytes(positions: &[f32], triangles: &[[u32; 3]]) -> io::Result<Vec<u8>> {
    if !positions.len().is_multiple_of(3) {
        return Err(invalid_input(format!(
            "{} position values is not a whole number of vertices",
            positions.len()
        )));
    }
    let vertex_count = positions.len() / 3;
    if let Some(t) = triangles
        .iter()
        .find(|t| t.iter().any(|&v| v as usize >= vertex_count))
    {
        return Err(invalid_input(format!(
            "triangle {t:?} refers to a vertex beyond the {vertex_count} given"
        )));
    }
    let mut out = String::with_capacity(positions.len() * 10 + triangles.len() * 20);
    for p in positions.chunks_exact(3) {
        out.push('v');
        for &x in p {
            out.push(' ');
            push_f32(&mut out, x);
        }
        out.push('\n');
    }
    for &[a, b, c] in triangles {
        let _ = writeln!(
            out,
            "f {} {} {}",
            u64::from(a) + 1,
            u64::from(b) + 1,
            u64::from(c) + 1
        );
    }
    Ok(out.into_bytes())
}

/// Writes one frame as an OBJ file, atomically (see [`write_atomic`]).
pub fn write(path: &Path, positions: &[f32], triangles: &[[u32; 3]]) -> io::Result<()> {
    write_atomic(path, &to_bytes(positions, triangles)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn p() -> PathBuf {
        PathBuf::from("mesh.obj")
    }

    fn parse_str(s: &str) -> Result<ObjMesh, InputError> {
        parse(s.as_bytes(), &p())
    }

    fn err(s: &str) -> InputError {
        parse_str(s).unwrap_err()
    }

    /// The message names the file and the line.
    fn assert_names_line(e: &InputError, line: usize) {
        let msg = e.to_string();
        assert!(msg.starts_with(&format!("mesh.obj:{line}: ")), "{msg}");
    }

    const QUAD: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";

    #[test]
    fn triangles_and_ignored_statements() {
        let text = "# header comment\r\n\
                    mtllib a.mtl\r\n\
                    o thing\r\n\
                    v 0 0 0 1.0\r\n\
                    v 1.5 -2e-3 +3   # trailing comment\r\n\
                    \tv\t0 1 0\r\n\
                    v 9 9 9 0.1 0.2 0.3\r\n\
                    vn 0 0 1\r\n\
                    vt 0.5 0.5\r\n\
                    g group\r\n\
                    s off\r\n\
                    usemtl red\r\n\
                    \r\n\
                    l 1 2\r\n\
                    p 3\r\n\
                    f 1 2 3\r\n\
                    f 1/1 3/2 4/3\r\n\
                    f 2//1 4//1 3//1 # comment\r\n\
                    f 4/1/1 2/1/1 1/1/1\r\n";
        let m = parse_str(text).unwrap();
        assert_eq!(m.vertex_count(), 4);
        assert_eq!(
            m.positions,
            vec![0.0, 0.0, 0.0, 1.5, -2e-3, 3.0, 0.0, 1.0, 0.0, 9.0, 9.0, 9.0]
        );
        assert_eq!(
            m.triangles,
            vec![[0, 1, 2], [0, 2, 3], [1, 3, 2], [3, 1, 0]]
        );
        assert_eq!(m.triangle_lines, vec![16, 17, 18, 19]);
    }

    #[test]
    fn byte_order_mark_and_no_final_newline() {
        let m = parse(
            "\u{feff}v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3".as_bytes(),
            &p(),
        )
        .unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2]]);
    }

    #[test]
    fn polygon_fan_triangulation_keeps_orientation() {
        let text = format!("{QUAD}v 0.5 2 0\nf 1 2 3 4 5\n");
        let m = parse_str(&text).unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 3, 4]]);
        assert_eq!(m.triangle_lines, vec![6, 6, 6]);
    }

    #[test]
    fn negative_indices_are_relative() {
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 1 1 0\nf -3/1 -1//2 -2/3/4\n";
        let m = parse_str(text).unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2], [1, 3, 2]]);
    }

    #[test]
    fn forward_references_are_allowed() {
        let m = parse_str("f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n").unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2]]);
    }

    #[test]
    fn round_trip_is_exact() {
        let positions = vec![
            0.1f32,
            -0.0,
            1e-7,
            3.4028235e38,
            -f32::MIN_POSITIVE,
            25.951234,
            1.0 / 3.0,
            123456.79,
            -2.5,
            f32::MIN_POSITIVE / 4.0,
            7.0,
            1e16,
        ];
        let triangles = vec![[0, 1, 2], [0, 2, 3], [3, 2, 1]];
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.obj");
        write(&path, &positions, &triangles).unwrap();
        let m = read(&path).unwrap();
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&m.positions), bits(&positions));
        assert_eq!(m.triangles, triangles);
    }

    #[test]
    fn writer_rejects_inconsistent_arguments() {
        assert!(to_bytes(&[0.0; 4], &[]).is_err());
        assert!(to_bytes(&[0.0; 9], &[[0, 1, 3]]).is_err());
    }

    #[test]
    fn missing_file() {
        let e = read(Path::new("/nonexistent/dir/mesh.obj")).unwrap_err();
        assert!(matches!(e, InputError::Io { .. }));
        assert!(e.to_string().contains("/nonexistent/dir/mesh.obj"), "{e}");
    }

    #[test]
    fn unparsable_coordinate() {
        let e = err("v 0 0 0\nv 1 x 0\n");
        assert!(
            matches!(&e, InputError::BadNumber { line: 2, token, .. } if token == "x"),
            "{e:?}"
        );
        assert_names_line(&e, 2);
        let e = parse(b"v 0 0 0\xff\n", &p()).unwrap_err();
        assert!(matches!(e, InputError::BadNumber { line: 1, .. }), "{e:?}");
    }

    #[test]
    fn unparsable_index() {
        let e = err(&format!("{QUAD}f 1 2 3x\n"));
        assert!(
            matches!(&e, InputError::BadNumber { line: 5, token, what: "vertex index", .. } if token == "3x"),
            "{e:?}"
        );
        assert_names_line(&e, 5);
        let e = err(&format!("{QUAD}f 1 2 99999999999999999999999\n"));
        assert!(matches!(e, InputError::BadNumber { line: 5, .. }), "{e:?}");
    }

    #[test]
    fn malformed_statements() {
        let e = err("v 1 2\n");
        assert!(matches!(e, InputError::Syntax { line: 1, .. }), "{e:?}");
        assert_names_line(&e, 1);
        let e = err("v 1 2 3 4 5 6 7 8\n");
        assert!(matches!(e, InputError::Syntax { line: 1, .. }), "{e:?}");
        let e = err(&format!("{QUAD}f 1 /2 3\n"));
        assert!(matches!(e, InputError::Syntax { line: 5, .. }), "{e:?}");
        assert_names_line(&e, 5);
    }

    #[test]
    fn non_finite_coordinates() {
        for bad in ["nan", "NaN", "inf", "-infinity", "1e39"] {
            let e = err(&format!("v 0 0 0\n\nv 0 {bad} 0\n"));
            assert!(
                matches!(&e, InputError::NonFiniteCoordinate { line: 3, token, .. } if token == bad),
                "{e:?}"
            );
            assert_names_line(&e, 3);
        }
    }

    #[test]
    fn face_with_too_few_vertices() {
        for (face, count) in [("f", 0), ("f 1", 1), ("f 1 2", 2), ("f 1 2 # 3", 2)] {
            let e = err(&format!("{QUAD}{face}\n"));
            assert!(
                matches!(e, InputError::FaceTooFewVertices { line: 5, count: c, .. } if c == count),
                "{e:?}"
            );
            assert_names_line(&e, 5);
        }
    }

    #[test]
    fn face_index_zero() {
        let e = err(&format!("{QUAD}f 1 2 3\nf 0 1 2\n"));
        assert!(
            matches!(e, InputError::FaceIndexZero { line: 6, .. }),
            "{e:?}"
        );
        assert_names_line(&e, 6);
    }

    #[test]
    fn face_index_out_of_range() {
        let e = err(&format!("{QUAD}f 1 2 3\nf 1 2 5\n"));
        assert!(
            matches!(
                e,
                InputError::FaceIndexOutOfRange {
                    line: 6,
                    index: 5,
                    vertex_count: 4,
                    ..
                }
            ),
            "{e:?}"
        );
        assert_names_line(&e, 6);
        assert!(e
            .to_string()
            .contains("face index 5 out of range (the file has 4 vertices)"));
        // Relative index reaching before the first vertex.
        let e = err("v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 0 1 0\n");
        assert!(
            matches!(
                e,
                InputError::FaceIndexOutOfRange {
                    line: 3,
                    index: -3,
                    vertex_count: 2,
                    ..
                }
            ),
            "{e:?}"
        );
        assert_names_line(&e, 3);
        // Larger than any u32, reported in file order.
        let e = err(&format!("{QUAD}f 1 2 3\nf 1 2 99999999999\nf 1 2 9\n"));
        assert!(
            matches!(
                e,
                InputError::FaceIndexOutOfRange {
                    line: 6,
                    index: 99999999999,
                    ..
                }
            ),
            "{e:?}"
        );
    }

    #[test]
    fn degenerate_triangle() {
        let e = err(&format!("{QUAD}f 1 2 3\nf 1 2 2\n"));
        assert!(
            matches!(
                e,
                InputError::DegenerateFace {
                    line: 6,
                    triangle: [0, 1, 1],
                    ..
                }
            ),
            "{e:?}"
        );
        assert_names_line(&e, 6);
        assert!(e.to_string().contains("1 2 2"), "{e}");
        // A polygon whose fan produces a degenerate triangle.
        let e = err(&format!("{QUAD}f 1 2 3 1\n"));
        assert!(
            matches!(e, InputError::DegenerateFace { line: 5, .. }),
            "{e:?}"
        );
    }

    #[test]
    fn duplicate_triangle() {
        let e = err(&format!("{QUAD}f 1 2 3\nf 1 3 4\nf 2 3 1\nf 1 2 3\n"));
        assert!(
            matches!(
                e,
                InputError::DuplicateFace {
                    line: 7,
                    first_line: 5,
                    ..
                }
            ),
            "{e:?}"
        );
        assert_names_line(&e, 7);
        assert!(e.to_string().contains("line 5"), "{e}");
        // Opposite orientation is accepted.
        let m = parse_str(&format!("{QUAD}f 1 2 3\nf 3 2 1\n")).unwrap();
        assert_eq!(m.triangles.len(), 2);
    }

    #[test]
    fn no_triangles() {
        let e = err(QUAD);
        assert!(matches!(e, InputError::NoTriangles { .. }), "{e:?}");
        assert!(e.to_string().starts_with("mesh.obj: "), "{e}");
        let e = err("");
        assert!(matches!(e, InputError::NoTriangles { .. }), "{e:?}");
    }

    #[test]
    fn chicken_parses() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/chicken.obj");
        if !path.exists() {
            println!("skipped: ../shared/data not found");
            return;
        }
        let m = read(&path).unwrap();
        assert_eq!(m.vertex_count(), 3030);
        assert_eq!(m.triangles.len(), 5664);
    }

    #[test]
    fn large_generated_grid() {
        // A 317 x 317 grid: ~100k vertices, ~200k triangles.
        let n = 317u32;
        let mut positions = Vec::new();
        for y in 0..n {
            for x in 0..n {
                positions.extend_from_slice(&[x as f32 * 0.01, y as f32 * 0.01, 0.0]);
            }
        }
        let mut triangles = Vec::new();
        for y in 0..n - 1 {
            for x in 0..n - 1 {
                let a = y * n + x;
                triangles.push([a, a + 1, a + n + 1]);
                triangles.push([a, a + n + 1, a + n]);
            }
        }
        let bytes = to_bytes(&positions, &triangles).unwrap();
        let m = parse(&bytes, &p()).unwrap();
        assert_eq!(m.positions, positions);
        assert_eq!(m.triangles, triangles);
    }
}
