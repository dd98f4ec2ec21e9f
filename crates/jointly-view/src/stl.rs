//! STL meshes (binary and ASCII) to a flat triangle list.
//!
//! Only what a viewer needs: vertex positions, three per triangle, nine
//! `f32` per triangle. Normals in the file are ignored (the page computes
//! flat normals from the vertices, which is what most exporters wrote anyway).

/// Reads an STL file's bytes (binary or ASCII) into vertex positions,
/// `x, y, z` per vertex, three vertices per triangle.
///
/// Binary is recognised by its size (`84 + 50 · n` bytes for the `n`
/// triangles its header announces), so a binary file whose 80-byte header
/// happens to start with `solid` is still read as binary.
///
/// # Errors
/// A message naming the problem (too short, a size that matches neither
/// form, a malformed `vertex` line, a non-finite coordinate, no triangle).
///
/// # Examples
/// ```
/// let ascii = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
/// let v = jointly_view::stl::parse_stl(ascii.as_bytes())?;
/// assert_eq!(v, vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
/// # Ok::<(), String>(())
/// ```
pub fn parse_stl(bytes: &[u8]) -> Result<Vec<f32>, String> {
    if let Some(v) = parse_binary(bytes)? {
        return Ok(v);
    }
    let text = std::str::from_utf8(bytes).map_err(|_| {
        "neither a binary STL (size does not match its triangle count) nor ASCII text".to_string()
    })?;
    if !text.trim_start().starts_with("solid") {
        return Err("neither a binary STL (size does not match its triangle count) nor an ASCII STL (no 'solid')".into());
    }
    parse_ascii(text)
}

/// A binary STL, or `None` when the size does not match the binary layout.
fn parse_binary(bytes: &[u8]) -> Result<Option<Vec<f32>>, String> {
    if bytes.len() < 84 {
        return Ok(None);
    }
    let count = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
    let expected = count.checked_mul(50).and_then(|n| n.checked_add(84));
    if expected != Some(bytes.len()) {
        return Ok(None);
    }
    if count == 0 {
        return Err("binary STL with no triangle".into());
    }
    let mut out = Vec::with_capacity(count * 9);
    for tri in bytes[84..].chunks_exact(50) {
        // 12 bytes of normal, then three vertices of 12 bytes, then 2 bytes.
        for c in tri[12..48].chunks_exact(4) {
            let v = f32::from_le_bytes([c[0], c[1], c[2], c[3]]);
            if !v.is_finite() {
                return Err(format!(
                    "binary STL: non-finite coordinate in triangle {}",
                    out.len() / 9 + 1
                ));
            }
            out.push(v);
        }
    }
    Ok(Some(out))
}

fn parse_ascii(text: &str) -> Result<Vec<f32>, String> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        if words.next() != Some("vertex") {
            continue;
        }
        for _ in 0..3 {
            let w = words
                .next()
                .ok_or_else(|| format!("ASCII STL line {}: a vertex needs three numbers", i + 1))?;
            let v: f32 = w
                .parse()
                .map_err(|_| format!("ASCII STL line {}: '{w}' is not a number", i + 1))?;
            if !v.is_finite() {
                return Err(format!(
                    "ASCII STL line {}: non-finite coordinate '{w}'",
                    i + 1
                ));
            }
            out.push(v);
        }
    }
    if out.is_empty() {
        return Err("ASCII STL with no vertex".into());
    }
    if out.len() % 9 != 0 {
        return Err(format!(
            "ASCII STL: {} vertices is not a whole number of triangles",
            out.len() / 3
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn binary(tris: &[[f32; 9]]) -> Vec<u8> {
        let mut b = vec![0u8; 80];
        b[..5].copy_from_slice(b"solid"); // a header that lies
        b.extend_from_slice(&(tris.len() as u32).to_le_bytes());
        for t in tris {
            b.extend_from_slice(&[0u8; 12]);
            for v in t {
                b.extend_from_slice(&v.to_le_bytes());
            }
            b.extend_from_slice(&[0u8; 2]);
        }
        b
    }

    #[test]
    fn binary_with_a_solid_header_is_read_as_binary() {
        let t = [[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.5]; 2];
        let v = parse_stl(&binary(&t)).unwrap();
        assert_eq!(v.len(), 18);
        assert_eq!(v[8], 0.5);
    }

    #[test]
    fn bad_files_are_errors_not_panics() {
        assert!(parse_stl(b"").is_err());
        assert!(parse_stl(b"solid x\nendsolid x\n").is_err());
        assert!(parse_stl(b"solid x\nvertex 1 2\n").is_err());
        assert!(parse_stl(b"solid x\nvertex 1 2 nan\n").is_err());
        assert!(parse_stl(b"solid x\nvertex 1 2 3\n").is_err());
        let mut b = binary(&[[1.0; 9]]);
        b.pop();
        assert!(parse_stl(&b).is_err());
        assert!(parse_stl(&binary(&[])).is_err());
        assert!(parse_stl(&binary(&[[f32::INFINITY; 9]])).is_err());
        assert!(parse_stl(&[0xff; 200]).is_err());
    }
}
