//! What the projection needs to know about a parallel-plate gripper, in its tool frame (origin
//! midway between the fingertips, +Z the approach, +X the closing direction), free of any physics
//! engine: the fingers' size, where their tips are, the range of openings, and boxes bounding
//! everything else that comes down with them (the palm).
//!
//! `gripper_model::GripperModel::geometry` derives it from a URDF's collision shapes: each shape's
//! axis-aligned extent in the tool frame (boxes exactly; cylinders, spheres and capsules by their
//! bounding boxes; meshes by their vertices).

use serde::Serialize;

/// An axis-aligned box in the tool frame, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ToolBox {
    /// Smallest corner (x, y, z).
    pub min_m: [f64; 3],
    /// Largest corner (x, y, z).
    pub max_m: [f64; 3],
}

impl ToolBox {
    /// The box bounding `points` (tool frame, metres); `None` for no points.
    pub fn bounding(points: impl IntoIterator<Item = [f64; 3]>) -> Option<Self> {
        let mut min_m = [f64::INFINITY; 3];
        let mut max_m = [f64::NEG_INFINITY; 3];
        let mut any = false;
        for p in points {
            any = true;
            for k in 0..3 {
                min_m[k] = min_m[k].min(p[k]);
                max_m[k] = max_m[k].max(p[k]);
            }
        }
        any.then_some(Self { min_m, max_m })
    }

    /// Extent along axis `k` (0 = X, 1 = Y, 2 = Z), metres.
    pub fn extent_m(&self, k: usize) -> f64 {
        self.max_m[k] - self.min_m[k]
    }
}

/// One finger, described relative to its inner (gripping) face.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FingerGeometry {
    /// The finger link's name (for messages).
    pub name: String,
    /// Extent along the closing axis, outward from the inner face, metres.
    pub thickness_m: f64,
    /// Extent across the closing axis (tool Y), metres: (low, high).
    pub y_m: (f64, f64),
    /// Extent along the approach axis (tool Z), metres: (low, high); the high end is the tip.
    pub z_m: (f64, f64),
}

impl FingerGeometry {
    /// Length along the approach axis, metres.
    pub fn length_m(&self) -> f64 {
        self.z_m.1 - self.z_m.0
    }

    /// Width of the pad across the closing axis, metres.
    pub fn pad_width_m(&self) -> f64 {
        self.y_m.1 - self.y_m.0
    }
}

/// A parallel-plate gripper as the projection sees it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GripperGeometry {
    /// The two fingers: `fingers[0]` on the tool frame's -X side, `fingers[1]` on +X.
    pub fingers: [FingerGeometry; 2],
    /// Boxes bounding every other collision shape (palm and what is fixed to it), tool frame.
    pub palm_boxes: Vec<ToolBox>,
    /// Narrowest opening between the inner faces, metres.
    pub min_opening_m: f64,
    /// Widest opening between the inner faces, metres.
    pub max_opening_m: f64,
}

impl GripperGeometry {
    /// The shorter finger's length along the approach, metres (what the insertion depth is a
    /// fraction of).
    pub fn finger_length_m(&self) -> f64 {
        self.fingers[0].length_m().min(self.fingers[1].length_m())
    }

    /// The thicker finger's thickness along the closing axis, metres.
    pub fn finger_thickness_m(&self) -> f64 {
        self.fingers[0].thickness_m.max(self.fingers[1].thickness_m)
    }

    /// The narrower pad's width across the closing axis, metres.
    pub fn pad_width_m(&self) -> f64 {
        self.fingers[0]
            .pad_width_m()
            .min(self.fingers[1].pad_width_m())
    }

    /// Tool-frame Z of the fingertips (the furthest finger point along the approach), metres.
    pub fn tip_z_m(&self) -> f64 {
        self.fingers[0].z_m.1.max(self.fingers[1].z_m.1)
    }

    /// Every collider's box in the tool frame with the fingers' inner faces `opening_m` apart:
    /// (name, box), fingers first.
    pub fn boxes_at(&self, opening_m: f64) -> Vec<(String, ToolBox)> {
        let half = opening_m / 2.0;
        let finger = |f: &FingerGeometry, side: f64| {
            let (inner, outer) = (side * half, side * (half + f.thickness_m));
            ToolBox {
                min_m: [inner.min(outer), f.y_m.0, f.z_m.0],
                max_m: [inner.max(outer), f.y_m.1, f.z_m.1],
            }
        };
        let mut out = vec![
            (self.fingers[0].name.clone(), finger(&self.fingers[0], -1.0)),
            (self.fingers[1].name.clone(), finger(&self.fingers[1], 1.0)),
        ];
        out.extend(self.palm_boxes.iter().map(|b| ("palm".to_string(), *b)));
        out
    }
}

/// What a predictor that knows the gripper may size its rectangles by.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GraspLimits {
    /// The widest rectangle (object width) the gripper can execute: its widest opening less the
    /// projection's opening margin, m.
    pub widest_m: f64,
    /// The fingers' pad width across the closing direction, m.
    pub pad_width_m: f64,
    /// The thicker finger's thickness along the closing direction, m.
    pub finger_thickness_m: f64,
    /// The clearance the projection leaves each side of a rectangle, m (half its margin).
    pub clearance_per_side_m: f64,
}

impl GraspLimits {
    /// The limits of `gripper` under a projection that adds `opening_margin_m` to each width.
    pub fn new(gripper: &GripperGeometry, opening_margin_m: f64) -> Self {
        Self {
            widest_m: gripper.max_opening_m - opening_margin_m,
            pad_width_m: gripper.pad_width_m(),
            finger_thickness_m: gripper.finger_thickness_m(),
            clearance_per_side_m: opening_margin_m / 2.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn finger(name: &str) -> FingerGeometry {
        FingerGeometry {
            name: name.into(),
            thickness_m: 0.012,
            y_m: (-0.015, 0.015),
            z_m: (-0.06, 0.0),
        }
    }

    #[test]
    fn boxes_follow_the_opening() {
        let g = GripperGeometry {
            fingers: [finger("left"), finger("right")],
            palm_boxes: vec![ToolBox {
                min_m: [-0.07, -0.025, -0.09],
                max_m: [0.07, 0.025, -0.06],
            }],
            min_opening_m: 0.0,
            max_opening_m: 0.1,
        };
        assert_eq!(g.finger_length_m(), 0.06);
        assert_eq!(g.pad_width_m(), 0.03);
        let boxes = g.boxes_at(0.08);
        assert_eq!(boxes.len(), 3);
        // Inner faces at -+0.04, 12 mm thick outward.
        assert!((boxes[0].1.min_m[0] + 0.052).abs() < 1e-12);
        assert!((boxes[0].1.max_m[0] + 0.04).abs() < 1e-12);
        assert!((boxes[1].1.min_m[0] - 0.04).abs() < 1e-12);
        assert!((boxes[1].1.max_m[0] - 0.052).abs() < 1e-12);
        assert_eq!(boxes[2].0, "palm");
        let b = ToolBox::bounding([[1.0, 2.0, 3.0], [-1.0, 0.0, 5.0]]).unwrap();
        assert_eq!(
            (b.extent_m(0), b.extent_m(1), b.extent_m(2)),
            (2.0, 2.0, 2.0)
        );
        assert!(ToolBox::bounding([]).is_none());
    }
}
