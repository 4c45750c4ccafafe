//! Every picture simgrasp draws: lines and rectangles on images, per-pixel values in colour, text in
//! the embedded TrueType font
//! (DejaVu Sans, licence in `assets/fonts/`), and charts drawn with plotters (titled, with labelled
//! axes and units, legends and confidence-interval whiskers). It depends on nothing in the crate but
//! its error type, so any module may draw.

mod chart;
mod font;
mod heat;
mod raster;

pub use chart::{
    BarChart, LineChart, LineSeries, Proportion, agreement_table, bar_chart, box_plot, line_chart,
};
pub use font::{FONT_FAMILY, label_strip, text, text_width};
pub use heat::{angle_image, heat_image};
pub use raster::{fill_rect, line};

/// Series colours, in order (a colour-blind-safe set: blue, orange, green, vermilion, purple).
pub const SERIES: [[u8; 3]; 5] = [
    [0, 114, 178],
    [230, 159, 0],
    [0, 158, 115],
    [213, 94, 0],
    [204, 121, 167],
];

/// A drawing failure (the backend's or the font's), naming what was being drawn.
fn draw_error(what: &str, e: impl std::fmt::Display) -> crate::util::error::Error {
    crate::util::error::Error::Render {
        message: format!("drawing {what}: {e}"),
    }
}
