//! Animated GIF encoding for replays: one fixed 252-colour palette (6 red x 7 green x 6 blue levels;
//! the renderer's flat-shaded faces map to single palette entries, so no dithering is needed), and
//! every frame after the first stored as the rectangle that changed, with unchanged pixels
//! transparent over the previous frame, so a replay whose camera stands still costs little more
//! than its first frame and the moving gripper.

use crate::util::error::{Error, Result};
use image::RgbImage;

const LEVELS: [u32; 3] = [6, 7, 6];
/// The palette index of "unchanged" in delta frames.
const TRANSPARENT: u8 = 252;

/// The global palette: index (r 7 + g) 6 + b for level indices r, g, b; then four black entries,
/// the first of which is the transparent one.
fn palette() -> Vec<u8> {
    let mut p = Vec::with_capacity(256 * 3);
    for r in 0..LEVELS[0] {
        for g in 0..LEVELS[1] {
            for b in 0..LEVELS[2] {
                for (v, n) in [(r, LEVELS[0]), (g, LEVELS[1]), (b, LEVELS[2])] {
                    p.push((v * 255 / (n - 1)) as u8);
                }
            }
        }
    }
    p.resize(256 * 3, 0);
    p
}

/// The nearest palette entry of an RGB colour (per channel rounding).
fn index_of(rgb: [u8; 3]) -> u8 {
    let level = |c: u8, n: u32| (u32::from(c) * (n - 1) + 127) / 255;
    let (r, g, b) = (
        level(rgb[0], LEVELS[0]),
        level(rgb[1], LEVELS[1]),
        level(rgb[2], LEVELS[2]),
    );
    ((r * LEVELS[1] + g) * LEVELS[2] + b) as u8
}

fn gif_error(e: impl std::fmt::Display) -> Error {
    Error::Render {
        message: format!("encoding the replay GIF: {e}"),
    }
}

/// Encodes `frames` (all the same size), frame k shown from `times_s[k]` until `times_s[k + 1]`
/// (the last for the mean interval), looping forever.
pub fn encode_gif(frames: &[RgbImage], times_s: &[f64]) -> Result<Vec<u8>> {
    let Some(first) = frames.first() else {
        return Err(gif_error("a replay needs at least one frame"));
    };
    let (w, h) = first.dimensions();
    if frames.iter().any(|f| f.dimensions() != (w, h)) || times_s.len() != frames.len() {
        return Err(gif_error(
            "frames of different sizes, or not one time per frame",
        ));
    }
    let (w16, h16) = (
        u16::try_from(w).map_err(gif_error)?,
        u16::try_from(h).map_err(gif_error)?,
    );
    let mean_interval = if frames.len() > 1 {
        (times_s[times_s.len() - 1] - times_s[0]) / (frames.len() - 1) as f64
    } else {
        0.1
    };
    let centis = |t: f64| (t * 100.0).round() as i64;
    let mut out = Vec::new();
    {
        let mut encoder = gif::Encoder::new(&mut out, w16, h16, &palette()).map_err(gif_error)?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(gif_error)?;
        let mut previous: Option<Vec<u8>> = None;
        for (k, frame) in frames.iter().enumerate() {
            let indexed: Vec<u8> = frame.pixels().map(|p| index_of(p.0)).collect();
            let next_t = times_s
                .get(k + 1)
                .copied()
                .unwrap_or(times_s[k] + mean_interval);
            let delay = (centis(next_t) - centis(times_s[k])).clamp(1, 65535) as u16;
            let mut f = match &previous {
                None => gif::Frame {
                    width: w16,
                    height: h16,
                    buffer: std::borrow::Cow::Borrowed(&indexed),
                    ..Default::default()
                },
                Some(prev) => delta_frame(prev, &indexed, w as usize, h as usize),
            };
            f.delay = delay;
            f.dispose = gif::DisposalMethod::Keep;
            encoder.write_frame(&f).map_err(gif_error)?;
            previous = Some(indexed);
        }
    }
    Ok(out)
}

/// The smallest rectangle holding every changed pixel (one pixel when nothing changed), with
/// unchanged pixels transparent.
fn delta_frame(prev: &[u8], next: &[u8], w: usize, h: usize) -> gif::Frame<'static> {
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for y in 0..h {
        for x in 0..w {
            if prev[y * w + x] != next[y * w + x] {
                x0 = x0.min(x);
                y0 = y0.min(y);
                x1 = x1.max(x + 1);
                y1 = y1.max(y + 1);
            }
        }
    }
    if x1 == 0 {
        (x0, y0, x1, y1) = (0, 0, 1, 1);
    }
    let mut buffer = Vec::with_capacity((x1 - x0) * (y1 - y0));
    for y in y0..y1 {
        for x in x0..x1 {
            let i = y * w + x;
            buffer.push(if prev[i] == next[i] {
                TRANSPARENT
            } else {
                next[i]
            });
        }
    }
    gif::Frame {
        left: x0 as u16,
        top: y0 as u16,
        width: (x1 - x0) as u16,
        height: (y1 - y0) as u16,
        buffer: std::borrow::Cow::Owned(buffer),
        transparent: Some(TRANSPARENT),
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Decodes a GIF into full RGB frames (composited as a viewer does) and their delays.
    fn decode(bytes: &[u8]) -> (Vec<RgbImage>, Vec<u16>) {
        let mut options = gif::DecodeOptions::new();
        options.set_color_output(gif::ColorOutput::RGBA);
        let mut decoder = options.read_info(bytes).unwrap();
        let (w, h) = (u32::from(decoder.width()), u32::from(decoder.height()));
        let mut canvas = RgbImage::new(w, h);
        let (mut frames, mut delays) = (Vec::new(), Vec::new());
        while let Some(f) = decoder.read_next_frame().unwrap() {
            for y in 0..u32::from(f.height) {
                for x in 0..u32::from(f.width) {
                    let i = ((y * u32::from(f.width) + x) * 4) as usize;
                    if f.buffer[i + 3] > 0 {
                        canvas.put_pixel(
                            x + u32::from(f.left),
                            y + u32::from(f.top),
                            image::Rgb([f.buffer[i], f.buffer[i + 1], f.buffer[i + 2]]),
                        );
                    }
                }
            }
            frames.push(canvas.clone());
            delays.push(f.delay);
        }
        (frames, delays)
    }

    #[test]
    fn frames_come_back_as_their_palette_colours_with_their_delays() {
        // Palette colours survive exactly; a moving square over a still background.
        let background = image::Rgb([51, 85, 204]);
        let square = image::Rgb([255, 0, 0]);
        let frames: Vec<RgbImage> = (0..4)
            .map(|k| {
                let mut img = RgbImage::from_pixel(40, 30, background);
                for y in 10..20 {
                    for x in 5 * k..5 * k + 10 {
                        img.put_pixel(x, y, square);
                    }
                }
                img
            })
            .collect();
        let times: Vec<f64> = (0..4).map(|k| f64::from(k) / 30.0).collect();
        let bytes = encode_gif(&frames, &times).unwrap();
        let (decoded, delays) = decode(&bytes);
        assert_eq!(decoded, frames);
        // 1/30 s in centiseconds: 3, 4, 3 (rounded times 0, 3, 7, 10), then the mean for the last.
        assert_eq!(delays, vec![3, 4, 3, 3]);
        assert!(encode_gif(&[], &[]).is_err());
    }

    #[test]
    fn the_nearest_palette_entry_is_within_half_a_level() {
        let p = palette();
        for rgb in [[0u8, 0, 0], [255, 255, 255], [200, 100, 30], [17, 240, 128]] {
            let i = usize::from(index_of(rgb));
            assert!(i < 252);
            for c in 0..3 {
                let step = 255.0 / f64::from(LEVELS[c] - 1);
                let d = (f64::from(p[3 * i + c]) - f64::from(rgb[c])).abs();
                assert!(d <= step / 2.0 + 0.5, "{rgb:?} channel {c}: {d}");
            }
        }
    }
}
