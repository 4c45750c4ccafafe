//! Where an OBJ file that tobj refused goes wrong. tobj says what kind of statement failed
//! (`position parse error`) but not where; this reads the file's statements of that kind as tobj
//! does and names the first one that fails, with its line.
//!
//! Rules, per statement (after `#` comments are cut and whitespace split):
//! - `v X Y Z [W | R G B]`: the first three are numbers;
//! - `vn X Y Z`: three numbers; `vt U [V [W]]`: at least one number, all numbers;
//! - `f A B C ...` (and `l A B ...`): every corner `I`, `I/T`, `I//N` or `I/T/N` with `I` a
//!   nonzero integer naming a vertex read so far (negative counts back from the last); a face
//!   needs three corners, a line two.

/// The first statement of the kind tobj's error names that breaks the rules above: its line
/// number (from 1) and its text. `None` when the error is of another kind, or no line breaks them
/// (then the error stands without a line).
pub(super) fn first_bad_line(text: &str, error: &tobj::LoadError) -> Option<(usize, String)> {
    use tobj::LoadError as E;
    let kinds: &[&str] = match error {
        E::PositionParseError => &["v"],
        E::NormalParseError => &["vn"],
        E::TexcoordParseError => &["vt"],
        E::FaceParseError | E::InvalidPolygon | E::FaceVertexOutOfBounds => &["f", "l"],
        _ => return None,
    };
    let mut vertices: i64 = 0;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("");
        let mut words = line.split_whitespace();
        let Some(keyword) = words.next() else {
            continue;
        };
        let fields: Vec<&str> = words.collect();
        let bad = match keyword {
            "v" => {
                vertices += 1;
                fields.len() < 3 || !all_numbers(&fields[..3])
            }
            "vn" => fields.len() < 3 || !all_numbers(&fields[..3]),
            "vt" => fields.is_empty() || !all_numbers(&fields),
            "f" | "l" => {
                let least = if keyword == "f" { 3 } else { 2 };
                fields.len() < least || !fields.iter().all(|c| corner_ok(c, vertices))
            }
            _ => false,
        };
        if bad && kinds.contains(&keyword) {
            return Some((i + 1, raw.trim().to_string()));
        }
    }
    None
}

fn all_numbers(fields: &[&str]) -> bool {
    fields.iter().all(|f| f.parse::<f32>().is_ok())
}

/// A face corner whose vertex index names one of the `vertices` read so far.
fn corner_ok(corner: &str, vertices: i64) -> bool {
    let index = corner.split('/').next().unwrap_or("");
    match index.parse::<i64>() {
        Ok(i) if i > 0 => i <= vertices,
        Ok(i) if i < 0 => -i <= vertices,
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each kind of error is placed on the line a reader counting by hand finds.
    #[test]
    fn each_kind_names_its_line() {
        let text =
            "# a triangle\nv 0 0 0\nv 1 0 0\nv 0 1 oops\nvn 0 0\nvt x\nf 1 2 3\nf 1 2 9\nf 1 2\n";
        let at = |e| first_bad_line(text, &e).map(|(n, _)| n);
        assert_eq!(at(tobj::LoadError::PositionParseError), Some(4));
        assert_eq!(at(tobj::LoadError::NormalParseError), Some(5));
        assert_eq!(at(tobj::LoadError::TexcoordParseError), Some(6));
        // Line 7 names vertices 1..3 of the three read; line 8 names a ninth.
        assert_eq!(at(tobj::LoadError::FaceVertexOutOfBounds), Some(8));
        assert_eq!(
            first_bad_line(
                "v 0 0 0\nf 1 -1 1\nf 1 1\n",
                &tobj::LoadError::InvalidPolygon
            ),
            Some((3, "f 1 1".to_string()))
        );
        assert_eq!(at(tobj::LoadError::MaterialParseError), None);
    }
}
