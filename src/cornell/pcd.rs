//! Cornell point clouds (`pcdNNNN.txt`: PCD v.7 ASCII, usually without a VERSION line) turned into
//! depth images.
//!
//! Each point carries `x y z` in millimetres in the robot-base frame and, in an unorganised cloud, an
//! `index` field that encodes its pixel: row = floor(index / width), column = index mod width
//! (0-based). An organised cloud (HEIGHT > 1, no index) gives pixels in row-major order instead.
//!
//! Depth follows the derived `pcdNNNNd.tiff` definition the field uses: the point's distance from
//! the robot base, |xyz| / 1000 (so roughly metres). Where two points fall on one pixel the nearer
//! wins. Holes are then filled by [`fill_holes`]: repeatedly, every empty pixel with at least one
//! filled 8-neighbour takes the mean of those neighbours (as they were before that sweep), until
//! no hole is left, which grows the surroundings into each hole from its rim inward.

use crate::perception::rgbd::DepthImage;
use crate::util::error::{Error, Result};
use std::path::Path;

/// What a PCD header says about the data that follows.
struct Header {
    /// Column offset of x, y, z and, if present, index within a data line.
    x: usize,
    y: usize,
    z: usize,
    index: Option<usize>,
    /// Numbers per data line.
    columns: usize,
    width: Option<usize>,
    height: Option<usize>,
    points: Option<usize>,
    /// Lines the header took (the data begins after).
    lines: usize,
}

/// The most numbers one point may carry (the sum of COUNT; feature histograms such as FPFH's 33
/// fit many times over). A header past it is refused before anything is allocated.
pub const MAX_NUMBERS_PER_POINT: usize = 4096;
/// The most points a header may announce (WIDTH x HEIGHT or POINTS): 16 times a 640x480 image's
/// pixels are far beyond any Cornell cloud.
pub const MAX_POINTS: usize = 1 << 24;

/// The header keywords read so far, before the `DATA` line.
#[derive(Default)]
struct HeaderLines {
    fields: Option<Vec<String>>,
    counts: Option<Vec<usize>>,
    count_line: usize,
    width: Option<usize>,
    height: Option<usize>,
    points: Option<usize>,
}

fn parse_header(text: &str, path: &Path) -> Result<Header> {
    let mut seen = HeaderLines::default();
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let mut tokens = line.split_whitespace();
        let key = tokens.next().unwrap_or_default().to_ascii_uppercase();
        let rest: Vec<&str> = tokens.collect();
        let int = |s: &str| {
            s.parse::<usize>().map_err(|_| {
                Error::parse(
                    path,
                    line_no,
                    format!("{key} expects whole numbers, found `{s}`"),
                )
            })
        };
        match key.as_str() {
            "VERSION" | "SIZE" | "TYPE" | "VIEWPOINT" => {}
            "FIELDS" => seen.fields = Some(rest.iter().map(|s| s.to_ascii_lowercase()).collect()),
            "COUNT" => {
                seen.counts = Some(rest.iter().map(|s| int(s)).collect::<Result<_>>()?);
                seen.count_line = line_no;
            }
            "WIDTH" => seen.width = rest.first().map(|s| int(s)).transpose()?,
            "HEIGHT" => seen.height = rest.first().map(|s| int(s)).transpose()?,
            "POINTS" => seen.points = rest.first().map(|s| int(s)).transpose()?,
            "DATA" => {
                let kind = rest.first().copied().unwrap_or("");
                return seen.finish(kind, path, line_no);
            }
            _ => {
                return Err(Error::parse(
                    path,
                    line_no,
                    format!(
                        "`{key}` is not a PCD header keyword (expected FIELDS, COUNT, WIDTH, HEIGHT, POINTS, DATA ...)"
                    ),
                ));
            }
        }
    }
    Err(Error::parse(
        path,
        text.lines().count().max(1),
        "the file ends before a `DATA ascii` line: not a PCD point cloud",
    ))
}

impl HeaderLines {
    /// The header, at the `DATA kind` line `line_no`: checked for a readable layout and sizes.
    fn finish(self, kind: &str, path: &Path, line_no: usize) -> Result<Header> {
        if !kind.eq_ignore_ascii_case("ascii") {
            return Err(Error::parse(
                path,
                line_no,
                format!("DATA `{kind}` is not supported; simgrasp reads `DATA ascii` point clouds"),
            ));
        }
        let fields = self.fields.ok_or_else(|| {
            Error::parse(path, line_no, "the header has no FIELDS line before DATA")
        })?;
        let counts = self.counts.unwrap_or_else(|| vec![1; fields.len()]);
        let columns = counts
            .iter()
            .try_fold(0usize, |sum, &c| sum.checked_add(c))
            .filter(|&n| n <= MAX_NUMBERS_PER_POINT)
            .ok_or_else(|| {
                Error::parse(
                    path,
                    self.count_line,
                    format!(
                        "COUNT asks for more than {MAX_NUMBERS_PER_POINT} numbers per point: not a point cloud simgrasp reads"
                    ),
                )
            })?;
        let (width, height, points) = (self.width, self.height, self.points);
        let announced = match (width, height) {
            (Some(w), Some(h)) => w.checked_mul(h),
            (Some(w), None) => Some(w),
            _ => Some(0),
        };
        if announced.is_none_or(|n| n > MAX_POINTS) || points.is_some_and(|n| n > MAX_POINTS) {
            return Err(Error::parse(
                path,
                line_no,
                format!(
                    "WIDTH x HEIGHT or POINTS announce more than {MAX_POINTS} points (found WIDTH {} HEIGHT {} POINTS {})",
                    show(width),
                    show(height),
                    show(points)
                ),
            ));
        }
        if counts.len() != fields.len() {
            let (c, f) = (counts.len(), fields.len());
            let message = format!("COUNT has {c} entries but FIELDS has {f}");
            return Err(Error::parse(path, line_no, message));
        }
        let offset = |name: &str| {
            let pos = fields.iter().position(|f| f == name)?;
            (counts[pos] == 1).then(|| counts[..pos].iter().sum::<usize>())
        };
        let need = |name: &str| {
            offset(name).ok_or_else(|| {
                let found = fields.join(" ");
                let message = format!("the FIELDS need a single `{name}` (found: {found})");
                Error::parse(path, line_no, message)
            })
        };
        Ok(Header {
            x: need("x")?,
            y: need("y")?,
            z: need("z")?,
            index: offset("index"),
            columns,
            width,
            height,
            points,
            lines: line_no,
        })
    }
}

fn show(value: Option<usize>) -> String {
    value.map_or_else(|| "-".to_string(), |v| v.to_string())
}

/// One point's numbers into `row` (exactly `row.len()` of them, as FIELDS and COUNT say).
fn read_row(line: &str, row: &mut [f64], path: &Path, line_no: usize) -> Result<()> {
    let columns = row.len();
    let mut n = 0;
    for token in line.split_whitespace() {
        if n == columns {
            n += 1;
            break;
        }
        row[n] = token
            .parse::<f64>()
            .map_err(|_| Error::parse(path, line_no, format!("`{token}` is not a number")))?;
        n += 1;
    }
    if n != columns {
        return Err(Error::parse(
            path,
            line_no,
            format!(
                "expected {columns} numbers per point (from FIELDS/COUNT), found {}",
                line.split_whitespace().count()
            ),
        ));
    }
    Ok(())
}

/// Parses PCD text into a `width` x `height` depth image (|xyz| / 1000 per pixel, holes left NaN).
pub fn parse_pcd_depth(text: &str, path: &Path, width: u32, height: u32) -> Result<DepthImage> {
    let header = parse_header(text, path)?;
    let pixels = width as usize * height as usize;
    let organised = header.height.is_some_and(|h| h > 1);
    if header.index.is_none() {
        // Both at most MAX_POINTS (checked with the header): the product cannot overflow.
        let cloud = header.width.unwrap_or(0) * header.height.unwrap_or(0);
        if !organised || cloud != pixels {
            return Err(Error::parse(
                path,
                header.lines,
                format!(
                    "an unorganised cloud needs an `index` field to place points in the {width}x{height} image"
                ),
            ));
        }
    }
    let mut depth = DepthImage::empty(width, height);
    let values = depth.as_mut_slice();
    let mut row = vec![0f64; header.columns];
    let mut seen = 0usize;
    for (i, raw) in text.lines().enumerate().skip(header.lines) {
        let line_no = i + 1;
        let line = raw.trim();
        if line.is_empty() {
            continue;
        }
        read_row(line, &mut row, path, line_no)?;
        let pixel = match header.index {
            Some(col) => {
                let index = row[col];
                if !(index >= 0.0 && index.fract() == 0.0 && (index as usize) < pixels) {
                    return Err(Error::parse(
                        path,
                        line_no,
                        format!(
                            "index {index} is not a pixel of the {width}x{height} image (expected a whole number below {pixels})"
                        ),
                    ));
                }
                index as usize
            }
            None => seen,
        };
        seen += 1;
        let (x, y, z) = (row[header.x], row[header.y], row[header.z]);
        let range_m = ((x * x + y * y + z * z).sqrt() / 1000.0) as f32;
        if pixel < pixels
            && range_m.is_finite()
            && (values[pixel].is_nan() || range_m < values[pixel])
        {
            values[pixel] = range_m;
        }
    }
    if let Some(points) = header.points
        && seen < points
    {
        return Err(Error::parse(
            path,
            text.lines().count(),
            format!(
                "the header promises {points} points but the file ends after {seen}: truncated?"
            ),
        ));
    }
    Ok(depth)
}

/// Reads a PCD file into a depth image of the given size with holes filled (see the module docs).
pub fn read_pcd_depth(path: &Path, width: u32, height: u32) -> Result<DepthImage> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut depth = parse_pcd_depth(&text, path, width, height)?;
    if depth.valid_count() == 0 {
        return Err(Error::NoDepth {
            path: path.to_path_buf(),
        });
    }
    fill_holes(&mut depth);
    Ok(depth)
}

/// Fills NaN pixels from their filled neighbours, rim inward (see the module docs). Returns how many
/// pixels were filled. An image with no finite pixel is left as it is.
pub fn fill_holes(depth: &mut DepthImage) -> usize {
    let (w, h) = (depth.width() as usize, depth.height() as usize);
    let mut filled = 0;
    let mut frontier: Vec<usize> = (0..w * h)
        .filter(|&i| depth.as_slice()[i].is_nan())
        .collect();
    let mut updates: Vec<(usize, f32)> = Vec::new();
    while !frontier.is_empty() {
        let values = depth.as_slice();
        updates.clear();
        let mut still_empty = Vec::new();
        for &i in &frontier {
            let (x, y) = (i % w, i / w);
            let (mut sum, mut n) = (0f64, 0u32);
            for ny in y.saturating_sub(1)..(y + 2).min(h) {
                for nx in x.saturating_sub(1)..(x + 2).min(w) {
                    let v = values[ny * w + nx];
                    if v.is_finite() {
                        sum += f64::from(v);
                        n += 1;
                    }
                }
            }
            if n > 0 {
                updates.push((i, (sum / f64::from(n)) as f32));
            } else {
                still_empty.push(i);
            }
        }
        if updates.is_empty() {
            break;
        }
        let values = depth.as_mut_slice();
        for &(i, v) in &updates {
            values[i] = v;
        }
        filled += updates.len();
        frontier = still_empty;
    }
    filled
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "# .PCD v.7 - Point Cloud Data file format\r\nFIELDS x y z rgb index\r\nSIZE 4 4 4 4 4\r\nTYPE F F F F U\r\nCOUNT 1 1 1 1 1\r\nWIDTH 3\r\nHEIGHT 1\r\nPOINTS 3\r\nDATA ascii\r\n";

    #[test]
    fn places_points_by_index_and_measures_range() {
        let text = format!(
            "{HEADER}300 400 0 4.2108e+06 0\r\n0 0 1000 4.2108e+06 5\r\n600 800 0 1.0e+06 11\r\n"
        );
        let depth = parse_pcd_depth(&text, Path::new("c.txt"), 4, 3).unwrap();
        assert_eq!(depth.get(0, 0), 0.5);
        assert_eq!(depth.get(1, 1), 1.0);
        assert_eq!(depth.get(3, 2), 1.0);
        assert_eq!(depth.valid_count(), 3);
    }

    #[test]
    fn nearer_point_wins_a_shared_pixel() {
        let text = format!("{HEADER}0 0 900 0 2\n0 0 700 0 2\n0 0 800 0 2\n");
        let depth = parse_pcd_depth(&text, Path::new("c.txt"), 4, 1).unwrap();
        assert!((depth.get(2, 0) - 0.7).abs() < 1e-6);
    }

    #[test]
    fn errors_name_the_line() {
        let p = Path::new("c.txt");
        let bad_number = format!("{HEADER}1 2 three 0 0\n");
        let err = parse_pcd_depth(&bad_number, p, 4, 1)
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with("c.txt:10:") && err.contains("three"),
            "{err}"
        );
        let short = format!("{HEADER}1 2 3 0\n");
        let err = parse_pcd_depth(&short, p, 4, 1).unwrap_err().to_string();
        assert!(
            err.starts_with("c.txt:10:") && err.contains("expected 5"),
            "{err}"
        );
        let outside = format!("{HEADER}1 2 3 0 99\n");
        let err = parse_pcd_depth(&outside, p, 4, 1).unwrap_err().to_string();
        assert!(err.contains("index 99"), "{err}");
        let truncated = format!("{HEADER}1 2 3 0 0\n");
        let err = parse_pcd_depth(&truncated, p, 4, 1)
            .unwrap_err()
            .to_string();
        assert!(err.contains("truncated"), "{err}");
        let binary = "FIELDS x y z\nDATA binary\n";
        let err = parse_pcd_depth(binary, p, 4, 1).unwrap_err().to_string();
        assert!(
            err.starts_with("c.txt:2:") && err.contains("binary"),
            "{err}"
        );
        let not_pcd = "hello world\n";
        assert!(parse_pcd_depth(not_pcd, p, 4, 1).is_err());
    }

    #[test]
    fn headers_that_ask_for_huge_allocations_are_refused() {
        let p = Path::new("c.txt");
        // 90 bytes asking for 1e11 numbers per point (an 800 GB row buffer).
        let huge = "FIELDS x y z index rgb\nCOUNT 1 1 1 1 100000000000\nDATA ascii\n0 0 1 0 0\n";
        let err = parse_pcd_depth(huge, p, 4, 1).unwrap_err().to_string();
        assert!(
            err.starts_with("c.txt:2:") && err.contains("more than 4096 numbers"),
            "{err}"
        );
        // Counts whose sum wraps a u64.
        let wrap = format!("FIELDS x y z a b\nCOUNT 1 1 1 {} 2\nDATA ascii\n", u64::MAX);
        let err = parse_pcd_depth(&wrap, p, 4, 1).unwrap_err().to_string();
        assert!(err.contains("more than 4096 numbers"), "{err}");
        let many = format!(
            "FIELDS x y z\nWIDTH {}\nHEIGHT {}\nDATA ascii\n",
            u64::MAX / 2,
            3
        );
        let err = parse_pcd_depth(&many, p, 4, 1).unwrap_err().to_string();
        assert!(err.contains("more than 16777216 points"), "{err}");
    }

    #[test]
    fn organised_cloud_without_index_fills_row_major() {
        let text = "FIELDS x y z\nWIDTH 2\nHEIGHT 2\nDATA ascii\n0 0 1000\n0 0 2000\nnan nan nan\n0 0 4000\n";
        let depth = parse_pcd_depth(text, Path::new("o.txt"), 2, 2).unwrap();
        assert_eq!(depth.as_slice()[..2], [1.0, 2.0]);
        assert!(depth.get(0, 1).is_nan());
        assert_eq!(depth.get(1, 1), 4.0);
    }

    #[test]
    fn fill_holes_grows_inward_from_the_rim() {
        // A 5x1 strip: known at both ends, a hole of three between.
        let mut depth =
            DepthImage::from_vec(5, 1, vec![1.0, f32::NAN, f32::NAN, f32::NAN, 3.0]).unwrap();
        assert_eq!(fill_holes(&mut depth), 3);
        let v = depth.as_slice();
        assert_eq!(v[1], 1.0);
        assert_eq!(v[3], 3.0);
        assert_eq!(v[2], 2.0);
        let mut none = DepthImage::empty(3, 3);
        assert_eq!(fill_holes(&mut none), 0);
    }
}
