//! Grasp rectangle files (`pcdNNNNcpos.txt`, `pcdNNNNcneg.txt`, and simgrasp's `pcdNNNNpred.txt`):
//! four lines of `x y` per rectangle, x = column, y = row, in pixels.
//!
//! Reading accepts the real files' quirks: CRLF line endings, trailing spaces, blank lines, integer
//! and float tokens mixed, empty files. A rectangle with a non-finite vertex (`NaN NaN` in the
//! original release) is dropped and counted, and so is one of zero area (its sides shorter than
//! [`MIN_SIDE_PX`]: it can neither be hit nor hit anything). A coordinate beyond [`MAX_COORD_PX`]
//! is an error (no image is that large, and the metric's arithmetic would overflow), as is anything
//! else that is not two numbers; errors name the file and line.

use crate::grasp::{Grasp5, PointPx};
use crate::util::error::{Error, Result};
use crate::util::fsutil::write_atomic;
use std::fmt::Write as _;
use std::path::Path;

/// The rectangles of one label file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RectangleFile {
    /// The usable rectangles, in file order.
    pub rectangles: Vec<Grasp5>,
    /// Rectangles left out because a vertex was not a finite number.
    pub dropped_non_finite: usize,
    /// Rectangles left out because they have zero area.
    pub dropped_zero_area: usize,
}

/// The largest pixel coordinate a rectangle vertex may have, either sign.
pub const MAX_COORD_PX: f64 = 1e6;
/// A rectangle whose opening or plate side is shorter than this has zero area, px.
pub const MIN_SIDE_PX: f64 = 1e-3;

/// Parses the text of a rectangle file; `path` is only used to name errors.
pub fn parse_rectangles(text: &str, path: &Path) -> Result<RectangleFile> {
    let mut out = RectangleFile::default();
    let mut vertices: Vec<PointPx> = Vec::with_capacity(4);
    let mut first_line_of_rect = 0;
    for (index, raw) in text.lines().enumerate() {
        let line_no = index + 1;
        let line = raw.trim();
        if line.is_empty() {
            continue;
        }
        let mut tokens = line.split_whitespace();
        let (Some(xs), Some(ys), None) = (tokens.next(), tokens.next(), tokens.next()) else {
            return Err(Error::parse(
                path,
                line_no,
                format!("expected two numbers `x y` (one rectangle vertex), found `{line}`"),
            ));
        };
        let number = |token: &str, axis: &str| {
            let value = token.parse::<f64>().map_err(|_| {
                Error::parse(
                    path,
                    line_no,
                    format!("the {axis} coordinate `{token}` is not a number (expected `x y`)"),
                )
            })?;
            if value.abs() > MAX_COORD_PX {
                return Err(Error::parse(
                    path,
                    line_no,
                    format!(
                        "the {axis} coordinate {value:e} is not a pixel (expected at most {MAX_COORD_PX:e} either way)"
                    ),
                ));
            }
            Ok(value)
        };
        if vertices.is_empty() {
            first_line_of_rect = line_no;
        }
        vertices.push(PointPx::new(number(xs, "x")?, number(ys, "y")?));
        if vertices.len() == 4 {
            if vertices.iter().all(|p| p.x.is_finite() && p.y.is_finite()) {
                let quad = [vertices[0], vertices[1], vertices[2], vertices[3]];
                let rectangle = Grasp5::from_vertices(&quad);
                if rectangle.opening_px < MIN_SIDE_PX || rectangle.plate_px < MIN_SIDE_PX {
                    out.dropped_zero_area += 1;
                } else {
                    out.rectangles.push(rectangle);
                }
            } else {
                out.dropped_non_finite += 1;
            }
            vertices.clear();
        }
    }
    if !vertices.is_empty() {
        return Err(Error::parse(
            path,
            first_line_of_rect,
            format!(
                "the rectangle starting here has {} vertex line(s) before the file ends; each rectangle needs 4",
                vertices.len()
            ),
        ));
    }
    Ok(out)
}

/// Reads and parses a rectangle file.
pub fn read_rectangles(path: &Path) -> Result<RectangleFile> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        let line = 1 + e.as_bytes()[..e.utf8_error().valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        Error::parse(path, line, "not UTF-8 text (expected lines of `x y`)")
    })?;
    parse_rectangles(&text, path)
}

/// The text of a rectangle file holding `rectangles` in order (LF line endings, 3 decimals).
pub fn format_rectangles(rectangles: &[Grasp5]) -> String {
    let mut text = String::new();
    for rect in rectangles {
        for p in rect.vertices() {
            let _ = writeln!(text, "{:.3} {:.3}", p.x, p.y);
        }
    }
    text
}

/// Writes `rectangles` to `path` atomically in the rectangle file format.
pub fn write_rectangles(path: &Path, rectangles: &[Grasp5]) -> Result<()> {
    write_atomic(path, format_rectangles(rectangles).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<RectangleFile> {
        parse_rectangles(text, Path::new("t.txt"))
    }

    #[test]
    fn reads_crlf_trailing_spaces_and_mixed_tokens() {
        let text = "310 269.716 \r\n313 301 \r\n341 298 \r\n338 266.716\r\n";
        let file = parse(text).unwrap();
        assert_eq!(file.rectangles.len(), 1);
        assert_eq!(file.dropped_non_finite, 0);
        let g = file.rectangles[0];
        assert!((g.opening_px - (3f64.hypot(31.284))).abs() < 1e-9);
    }

    #[test]
    fn empty_file_has_no_rectangles() {
        assert_eq!(parse("").unwrap(), RectangleFile::default());
        assert_eq!(parse("\r\n \n").unwrap(), RectangleFile::default());
    }

    #[test]
    fn nan_rectangle_is_dropped_and_counted() {
        let text = "1 1\n5 1\n5 3\n1 3\nNaN NaN \n300 305\n321 305\nNaN NaN\n";
        let file = parse(text).unwrap();
        assert_eq!(file.rectangles.len(), 1);
        assert_eq!(file.dropped_non_finite, 1);
    }

    #[test]
    fn zero_area_rectangles_are_dropped_and_huge_coordinates_refused() {
        // A point (all four vertices equal) and a segment (two pairs equal), then a real one.
        let text = "5 5\n5 5\n5 5\n5 5\n0 0\n10 0\n10 0\n0 0\n0 0\n10 0\n10 5\n0 5\n";
        let file = parse(text).unwrap();
        assert_eq!(file.dropped_zero_area, 2);
        assert_eq!(file.rectangles.len(), 1);
        assert_eq!(file.rectangles[0].opening_px, 10.0);
        assert_eq!(file.rectangles[0].plate_px, 5.0);
        let err = parse("0 0\n1e300 0\n1 1\n0 1\n").unwrap_err().to_string();
        assert!(
            err.starts_with("t.txt:2:") && err.contains("1e300 is not a pixel"),
            "{err}"
        );
    }

    #[test]
    fn bad_line_names_file_and_line() {
        let err = parse("1 1\n2 x\n").unwrap_err().to_string();
        assert!(err.starts_with("t.txt:2:"), "{err}");
        assert!(err.contains("`x`"), "{err}");
        let err = parse("1 1\n2\n").unwrap_err().to_string();
        assert!(
            err.starts_with("t.txt:2:") && err.contains("two numbers"),
            "{err}"
        );
        let err = parse("1 1 1\n").unwrap_err().to_string();
        assert!(err.starts_with("t.txt:1:"), "{err}");
    }

    #[test]
    fn truncated_rectangle_is_an_error_at_its_first_line() {
        let err = parse("1 1\n5 1\n5 3\n1 3\n\n7 7\n8 8\n")
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("t.txt:6:"), "{err}");
        assert!(err.contains("2 vertex line"), "{err}");
    }

    #[test]
    fn format_round_trips() {
        let rects = vec![
            Grasp5::new(100.0, 120.0, 0.4, 50.0, 20.0),
            Grasp5::new(10.5, 20.25, -1.2, 30.0, 12.0),
        ];
        let back = parse(&format_rectangles(&rects)).unwrap();
        for (a, b) in rects.iter().zip(&back.rectangles) {
            assert!((a.x_px - b.x_px).abs() < 1e-3 && (a.y_px - b.y_px).abs() < 1e-3);
            assert!((a.angle_rad - b.angle_rad).abs() < 1e-4);
            assert!((a.opening_px - b.opening_px).abs() < 2e-3);
        }
    }
}
