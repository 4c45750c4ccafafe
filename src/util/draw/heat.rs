//! Per-pixel values as pictures: a value on viridis (a perceptually uniform map whose green
//! channel rises with the value, so dark is low and yellow high, in grey print too), and an angle
//! as a hue whose brightness is a second value.

use image::{Rgb, RgbImage};

/// Viridis sampled at 0, 1/8, ..., 1 (matplotlib's table); linear between.
const VIRIDIS: [[f32; 3]; 9] = [
    [68.0, 1.0, 84.0],
    [71.0, 44.0, 122.0],
    [59.0, 81.0, 139.0],
    [44.0, 113.0, 142.0],
    [33.0, 144.0, 141.0],
    [39.0, 173.0, 129.0],
    [92.0, 200.0, 99.0],
    [170.0, 220.0, 50.0],
    [253.0, 231.0, 37.0],
];

/// Not-a-number: mid grey.
const MISSING: Rgb<u8> = Rgb([128, 128, 128]);

/// The viridis colour of `t` in [0, 1] (clamped; NaN is grey).
pub fn viridis(t: f32) -> Rgb<u8> {
    if t.is_nan() {
        return MISSING;
    }
    let x = t.clamp(0.0, 1.0) * 8.0;
    let i = (x.floor() as usize).min(7);
    let f = x - i as f32;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    Rgb([0, 1, 2].map(|c| (a[c] + (b[c] - a[c]) * f).round() as u8))
}

/// `values` (row-major, `width` x `height`) on viridis from `lo` (dark) to `hi` (yellow).
pub fn heat_image(values: &[f32], width: u32, height: u32, lo: f32, hi: f32) -> RgbImage {
    let span = if hi > lo { hi - lo } else { 1.0 };
    RgbImage::from_fn(width, height, |x, y| {
        let v = values[(y * width + x) as usize];
        viridis((v - lo) / span)
    })
}

/// Angles in radians (period pi: a grasp's closing direction) as hues, -90 degrees red through
/// yellow, green, cyan and blue to +90 degrees red again, each as bright as its `strength` in
/// [0, 1] (clamped; NaN is grey).
pub fn angle_image(angle_rad: &[f32], strength: &[f32], width: u32, height: u32) -> RgbImage {
    RgbImage::from_fn(width, height, |x, y| {
        let i = (y * width + x) as usize;
        let (a, v) = (angle_rad[i], strength[i]);
        if a.is_nan() || v.is_nan() {
            return MISSING;
        }
        let turn = (a / std::f32::consts::PI + 0.5).rem_euclid(1.0);
        hsv(turn * 6.0, v.clamp(0.0, 1.0))
    })
}

/// Full saturation at hue `h6` in [0, 6) (sixths of a turn) and value `v`.
fn hsv(h6: f32, v: f32) -> Rgb<u8> {
    let f = h6 - h6.floor();
    let (p, q, t) = (0.0, v * (1.0 - f), v * f);
    let (r, g, b) = match h6 as u32 % 6 {
        0 => (v, t, p),
        1 => (q, v, p),
        2 => (p, v, t),
        3 => (p, q, v),
        4 => (t, p, v),
        _ => (v, p, q),
    };
    Rgb([r, g, b].map(|c| (c * 255.0).round() as u8))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viridis_interpolates_its_table_and_greens_rise() {
        assert_eq!(viridis(0.0), Rgb([68, 1, 84]));
        assert_eq!(viridis(1.0), Rgb([253, 231, 37]));
        // 0.4 is a fifth of the way from 0.375 to 0.5: 44 + 0.2 (33 - 44) = 41.8, ...
        assert_eq!(viridis(0.4), Rgb([42, 119, 142]));
        assert_eq!(viridis(f32::NAN), MISSING);
        let greens: Vec<u8> = (0..=100).map(|i| viridis(i as f32 / 100.0)[1]).collect();
        assert!(greens.windows(2).all(|w| w[0] <= w[1]));
    }

    #[test]
    fn angles_wrap_with_their_period() {
        let a = [
            -std::f32::consts::FRAC_PI_2,
            0.0,
            std::f32::consts::FRAC_PI_2,
        ];
        let img = angle_image(&a, &[1.0, 1.0, 0.5], 3, 1);
        // -90 and +90 degrees are one closing direction: both red, the second at half value.
        assert_eq!(img.get_pixel(0, 0), &Rgb([255, 0, 0]));
        assert_eq!(img.get_pixel(2, 0), &Rgb([128, 0, 0]));
        // 0 degrees is half a turn round: cyan.
        assert_eq!(img.get_pixel(1, 0), &Rgb([0, 255, 255]));
    }
}
