//! Wavefront OBJ meshes: reader (positions and faces) and writer.
//!
//! Read: `v x y z [w]` lines (also the `v x y z r g b` vertex-colour
//! extension; only x, y, z are kept) and `f` lines whose corners are `a`,
//! `a/b`, `a//c` or `a/b/c` (only the vertex index `a` is used). Negative
//! indices are relative to the vertices defined so far (`-1` is the last
//! one); positive indices may refer to vertices defined further down the
//! file. `#` starts a comment anywhere on a line; blank lines, CRLF line ends
//! and a UTF-8 byte order mark are accepted. `o NAME` lines (or, in a file
//! without any, `g NAME` lines) start a named group ([`ObjMesh::groups`]).
//! Every other statement (`vn`, `vt`, `s`, `usemtl`, `mtllib`, `l`, `p`,
//! free-form geometry ...) is ignored. Line continuations (`\` at the end of
//! a line) are not supported.
//!
//! A face with n > 3 vertices `a b c d ...` is fan-triangulated into
//! `a b c`, `a c d`, ... which keeps its orientation.
//!
//! Every triangle is taken as it is: degenerate ones (a vertex used twice),
//! duplicates, non-manifold and inconsistently oriented ones (the encoder
//! codes any triangle mesh). Malformed lines are refused, naming the line;
//! meshes without any face are refused too (an animation needs triangles),
//! and so are files with a NUL byte (binary data, not an OBJ).

use super::error::InputError;
use super::file::{invalid_input, read_file, write_atomic};
use crate::animation::Group;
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
    /// The file's parts: each `o` line (or, in a file without one, each
    /// `g` line) starts a group of the vertices and faces that follow it;
    /// vertices and faces before the first are an unnamed group of their
    /// own, groups with neither are left out. Empty for a file without `o`
    /// or `g` lines.
    pub groups: Vec<Group>,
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
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    // `o` lines name the groups if there are any, else `g` lines.
    let has_objects = bytes
        .split(|&b| b == b'\n')
        .any(|l| l.split(|b| b.is_ascii_whitespace()).find(|t| !t.is_empty()) == Some(b"o"));
    let group_keyword: &[u8] = if has_objects { b"o" } else { b"g" };
    // (name, first vertex, first triangle) of each group started so far.
    let mut starts: Vec<(String, u32, u32)> = Vec::new();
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
        if keyword == group_keyword {
            let name = content
                .trim_ascii()
                .get(keyword.len()..)
                .unwrap_or_default()
                .trim_ascii();
            starts.push((lossy(name), vertex_count as u32, triangles.len() as u32));
            continue;
        }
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
    }
    if triangles.is_empty() {
        return Err(InputError::NoTriangles {
            path: path.to_path_buf(),
        });
    }
    Ok(ObjMesh {
        groups: groups_of(&starts, vertex_count as u32, triangles.len() as u32),
        positions,
        triangles,
        triangle_lines,
    })
}

/// The groups that the group lines (name, first vertex, first triangle)
/// start, in a file of `vertices` and `triangles`.
fn groups_of(starts: &[(String, u32, u32)], vertices: u32, triangles: u32) -> Vec<Group> {
    if starts.is_empty() {
        return Vec::new();
    }
    let mut groups = Vec::new();
    let (mut v, mut t) = (0, 0);
    let names = std::iter::once(String::new()).chain(starts.iter().map(|s| s.0.clone()));
    let ends = starts
        .iter()
        .map(|s| (s.1, s.2))
        .chain(std::iter::once((vertices, triangles)));
    for (name, (ve, te)) in names.zip(ends) {
        if ve > v || te > t {
            groups.push(Group {
                name,
                vertices: v..ve,
                triangles: t..te,
            });
        }
        (v, t) = (ve, te);
    }
    groups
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
    to_bytes_grouped(positions, triangles, &[])
}

/// [`to_bytes`] with `groups` (consecutive vertex and triangle ranges, as
/// [`ObjMesh::groups`]): each group an `o NAME` line, its `v` lines and its
/// `f` lines, so that reading the file back gives the same groups; vertices
/// before or between the groups' ranges (a reordered file's) come first.
pub fn to_bytes_grouped(
    positions: &[f32],
    triangles: &[[u32; 3]],
    groups: &[Group],
) -> io::Result<Vec<u8>> {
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
    let ordered = groups.windows(2).all(|w| {
        w[0].vertices.end <= w[1].vertices.start && w[0].triangles.end <= w[1].triangles.start
    });
    let in_range = groups.iter().all(|g| {
        g.vertices.start <= g.vertices.end
            && g.vertices.end as usize <= vertex_count
            && g.triangles.start <= g.triangles.end
            && g.triangles.end as usize <= triangles.len()
    });
    if !ordered || !in_range {
        return Err(invalid_input(
            "groups are not consecutive ranges of the vertices and triangles".into(),
        ));
    }
    let mut out = String::with_capacity(positions.len() * 10 + triangles.len() * 20);
    let vertex = |out: &mut String, p: &[f32]| {
        out.push('v');
        for &x in p {
            out.push(' ');
            push_f32(out, x);
        }
        out.push('\n');
    };
    let face = |out: &mut String, &[a, b, c]: &[u32; 3]| {
        let _ = writeln!(
            out,
            "f {} {} {}",
            u64::from(a) + 1,
            u64::from(b) + 1,
            u64::from(c) + 1
        );
    };
    let points: Vec<&[f32]> = positions.chunks_exact(3).collect();
    let (mut v, mut t) = (0usize, 0usize);
    for g in groups {
        // What lies before the group: vertices, and triangles of no group.
        for p in &points[v..g.vertices.start as usize] {
            vertex(&mut out, p);
        }
        for tri in &triangles[t..g.triangles.start as usize] {
            face(&mut out, tri);
        }
        // A name is the rest of its line: no line breaks or control
        // characters in it.
        let name: String = g
            .name
            .chars()
            .map(|c| if c.is_control() { '_' } else { c })
            .collect();
        let _ = writeln!(out, "o {}", name.trim());
        for p in &points[g.vertices.start as usize..g.vertices.end as usize] {
            vertex(&mut out, p);
        }
        for tri in &triangles[g.triangles.start as usize..g.triangles.end as usize] {
            face(&mut out, tri);
        }
        v = g.vertices.end as usize;
        t = g.triangles.end as usize;
    }
    for p in &points[v..] {
        vertex(&mut out, p);
    }
    for tri in &triangles[t..] {
        face(&mut out, tri);
    }
    Ok(out.into_bytes())
}

/// Writes one frame as an OBJ file, atomically (see [`write_atomic`]).
pub fn write(path: &Path, positions: &[f32], triangles: &[[u32; 3]]) -> io::Result<()> {
    write_atomic(path, &to_bytes(positions, triangles)?)
}

/// Writes one frame as an OBJ file with `groups` (see
/// [`to_bytes_grouped`]), atomically.
pub fn write_grouped(
    path: &Path,
    positions: &[f32],
    triangles: &[[u32; 3]],
    groups: &[Group],
) -> io::Result<()> {
    write_atomic(path, &to_bytes_grouped(positions, triangles, groups)?)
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

    /// Degenerate, duplicate and reversed triangles are taken as they are
    /// (the encoder codes any triangle mesh).
    #[test]
    fn degenerate_and_duplicate_triangles_are_kept() {
        let m = parse_str(&format!(
            "{QUAD}f 1 2 3\nf 1 2 2\nf 2 3 1\nf 1 2 3\nf 3 2 1\nf 1 2 3 1\n"
        ))
        .unwrap();
        assert_eq!(
            m.triangles,
            vec![
                [0, 1, 2],
                [0, 1, 1],
                [1, 2, 0],
                [0, 1, 2],
                [2, 1, 0],
                [0, 1, 2],
                [0, 2, 0]
            ]
        );
    }

    #[test]
    fn objects_are_groups_and_round_trip() {
        let text = format!(
            "v 9 9 9\no Body\n{QUAD}f 2 3 4\nf 2 4 5\ng ignored\no Eyes\nv 0 0 1\nf 2 3 6\n"
        );
        let m = parse_str(&text).unwrap();
        let g = |name: &str, v: std::ops::Range<u32>, t: std::ops::Range<u32>| Group {
            name: name.into(),
            vertices: v,
            triangles: t,
        };
        assert_eq!(
            m.groups,
            vec![
                g("", 0..1, 0..0),
                g("Body", 1..5, 0..2),
                g("Eyes", 5..6, 2..3)
            ]
        );
        let again = parse(
            &to_bytes_grouped(&m.positions, &m.triangles, &m.groups).unwrap(),
            &p(),
        )
        .unwrap();
        // The same mesh (the writer's lines are its own: not triangle_lines).
        assert_eq!(
            (again.positions, again.triangles, again.groups),
            (m.positions.clone(), m.triangles.clone(), m.groups.clone())
        );
        // Without `o` lines, `g` lines name the groups; a name is the rest
        // of its line.
        let m = parse_str(&format!("g left side\n{QUAD}f 1 2 3\ng right\nf 1 3 4\n")).unwrap();
        assert_eq!(
            m.groups,
            vec![g("left side", 0..4, 0..1), g("right", 4..4, 1..2)]
        );
        assert!(parse_str(&format!("{QUAD}f 1 2 3\n"))
            .unwrap()
            .groups
            .is_empty());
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
