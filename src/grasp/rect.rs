//! `Grasp5`, the 5-D image grasp rectangle, and its one conversion to and from the Cornell dataset's
//! 4-vertex form.
//!
//! Convention (the field's; the Cornell readme words it differently, see docs/conventions.md):
//! x = column, y = row, origin top-left, y down. In the vertex form p0, p1, p2, p3 (counter-clockwise
//! on screen), the edge p0->p1 is the closing direction, |p0p1| is the opening and |p1p2| the plate
//! size. The angle is `atan2(-(y1 - y0), x1 - x0)`, so positive angles turn counter-clockwise on
//! screen, wrapped to [-pi/2, pi/2): a rectangle and its 180-degree turn are the same grasp.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// An image point in pixels: x = column, y = row (y down).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PointPx {
    /// Column, pixels.
    pub x: f64,
    /// Row, pixels (down).
    pub y: f64,
}

impl PointPx {
    /// The point (x, y).
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }
}

/// A 5-D grasp rectangle in an image.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Grasp5 {
    /// Centre column, pixels.
    pub x_px: f64,
    /// Centre row, pixels.
    pub y_px: f64,
    /// Closing direction, radians, counter-clockwise on screen from the +x axis, in [-pi/2, pi/2).
    pub angle_rad: f64,
    /// The distance the plates travel apart (|p0p1|), pixels.
    pub opening_px: f64,
    /// The size of each plate (|p1p2|), pixels.
    pub plate_px: f64,
}

/// Wraps an angle to [-pi/2, pi/2): the period of a parallel-plate grasp.
pub fn wrap_half_turn(angle_rad: f64) -> f64 {
    let wrapped = angle_rad - PI * ((angle_rad + PI / 2.0) / PI).floor();
    // Rounding can land exactly on +pi/2; that is the same grasp as -pi/2.
    if wrapped >= PI / 2.0 {
        wrapped - PI
    } else {
        wrapped
    }
}

impl Grasp5 {
    /// A text table of `grasps`, ranked from 1 (pixels and degrees), or `no rectangle`.
    pub fn table(grasps: &[Grasp5]) -> String {
        if grasps.is_empty() {
            return "rank  x_px     y_px     angle_deg  opening_px  plate_px\nno rectangle\n"
                .into();
        }
        let mut t = String::from("rank  x_px     y_px     angle_deg  opening_px  plate_px\n");
        for (i, g) in grasps.iter().enumerate() {
            t += &format!(
                "{:>4}  {:>7.1}  {:>7.1}  {:>9.1}  {:>10.1}  {:>8.1}\n",
                i + 1,
                g.x_px,
                g.y_px,
                g.angle_rad.to_degrees(),
                g.opening_px,
                g.plate_px
            );
        }
        t
    }

    /// A rectangle from its five parameters; the angle is wrapped to [-pi/2, pi/2).
    pub fn new(x_px: f64, y_px: f64, angle_rad: f64, opening_px: f64, plate_px: f64) -> Self {
        Self {
            x_px,
            y_px,
            angle_rad: wrap_half_turn(angle_rad),
            opening_px,
            plate_px,
        }
    }

    /// The rectangle of four dataset vertices p0..p3 (p0->p1 the closing direction). The centre is
    /// the mean of the vertices; opening and plate are the lengths of p0p1 and p1p2. Vertices that do
    /// not form an exact rectangle (hand labels rarely do) give the nearest reading of these rules.
    pub fn from_vertices(vertices: &[PointPx; 4]) -> Self {
        let [p0, p1, p2, p3] = *vertices;
        let x_px = (p0.x + p1.x + p2.x + p3.x) / 4.0;
        let y_px = (p0.y + p1.y + p2.y + p3.y) / 4.0;
        let opening_px = (p1.x - p0.x).hypot(p1.y - p0.y);
        let plate_px = (p2.x - p1.x).hypot(p2.y - p1.y);
        let angle_rad = (-(p1.y - p0.y)).atan2(p1.x - p0.x);
        Self::new(x_px, y_px, angle_rad, opening_px, plate_px)
    }

    /// The four vertices, counter-clockwise on screen, p0->p1 along the closing direction.
    pub fn vertices(&self) -> [PointPx; 4] {
        let (sin, cos) = self.angle_rad.sin_cos();
        // Closing direction in image coordinates (y down) and the plate direction, a quarter turn
        // counter-clockwise on screen from it.
        let (close_x, close_y) = (cos, -sin);
        let (plate_x, plate_y) = (close_y, -close_x);
        let (hw, hh) = (self.opening_px / 2.0, self.plate_px / 2.0);
        let corner = |a: f64, b: f64| {
            PointPx::new(
                self.x_px + a * hw * close_x + b * hh * plate_x,
                self.y_px + a * hw * close_y + b * hh * plate_y,
            )
        };
        [
            corner(-1.0, -1.0),
            corner(1.0, -1.0),
            corner(1.0, 1.0),
            corner(-1.0, 1.0),
        ]
    }

    /// Area in square pixels.
    pub fn area_px2(&self) -> f64 {
        self.opening_px * self.plate_px
    }

    /// True when every parameter is finite and both sides are positive.
    pub fn is_valid(&self) -> bool {
        [
            self.x_px,
            self.y_px,
            self.angle_rad,
            self.opening_px,
            self.plate_px,
        ]
        .iter()
        .all(|v| v.is_finite())
            && self.opening_px > 0.0
            && self.plate_px > 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    #[test]
    fn axis_aligned_rectangle_reads_as_expected() {
        // Closing along +x (opening 40), plate 20 tall, counter-clockwise on screen.
        let v = [
            PointPx::new(80.0, 110.0),
            PointPx::new(120.0, 110.0),
            PointPx::new(120.0, 90.0),
            PointPx::new(80.0, 90.0),
        ];
        let g = Grasp5::from_vertices(&v);
        assert!(close(g.x_px, 100.0) && close(g.y_px, 100.0));
        assert!(close(g.angle_rad, 0.0));
        assert!(close(g.opening_px, 40.0) && close(g.plate_px, 20.0));
        let back = g.vertices();
        for (a, b) in back.iter().zip(&v) {
            assert!(close(a.x, b.x) && close(a.y, b.y), "{back:?}");
        }
    }

    #[test]
    fn upward_closing_edge_is_a_positive_quarter_turn_wrapped() {
        // p0->p1 goes up the screen: angle +pi/2, which wraps to -pi/2.
        let v = [
            PointPx::new(10.0, 50.0),
            PointPx::new(10.0, 20.0),
            PointPx::new(0.0, 20.0),
            PointPx::new(0.0, 50.0),
        ];
        let g = Grasp5::from_vertices(&v);
        assert!(close(g.angle_rad, -PI / 2.0));
        assert!(close(g.opening_px, 30.0) && close(g.plate_px, 10.0));
    }

    #[test]
    fn round_trip_through_vertices() {
        for i in 0..40 {
            let angle = -1.5 + 0.075 * i as f64;
            let g = Grasp5::new(300.0, 200.0, angle, 55.0, 21.0);
            let h = Grasp5::from_vertices(&g.vertices());
            assert!(close(g.x_px, h.x_px) && close(g.y_px, h.y_px));
            assert!(close(g.angle_rad, h.angle_rad), "{g:?} {h:?}");
            assert!(close(g.opening_px, h.opening_px) && close(g.plate_px, h.plate_px));
        }
    }

    #[test]
    fn wrap_lands_in_the_half_open_interval() {
        assert!(close(wrap_half_turn(PI / 2.0), -PI / 2.0));
        assert!(close(wrap_half_turn(-PI / 2.0), -PI / 2.0));
        assert!(close(wrap_half_turn(PI), 0.0));
        assert!(close(wrap_half_turn(3.0 * PI / 4.0), -PI / 4.0));
        assert!(close(wrap_half_turn(-3.0 * PI / 4.0), PI / 4.0));
        for i in -100..100 {
            let w = wrap_half_turn(i as f64 * 0.1);
            assert!((-PI / 2.0..PI / 2.0).contains(&w));
        }
    }
}
