//! Pinhole cameras: intrinsics, the camera's pose in the world, projection and back-projection.
//!
//! Camera axes as in OpenCV: x right, y down, z forward (the optical axis). Pixel (u, v) has its
//! centre at integer coordinates: u = fx * x / z + cx, v = fy * y / z + cy. Depth is camera-frame Z
//! in metres. The world is Z-up, metres.

use nalgebra::{Isometry3, Point3, Vector3};
use serde::{Deserialize, Serialize};

/// Pinhole intrinsics of an image `width` x `height` pixels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Intrinsics {
    /// Focal length along x, pixels.
    pub fx: f64,
    /// Focal length along y, pixels.
    pub fy: f64,
    /// Principal point column, pixels.
    pub cx: f64,
    /// Principal point row, pixels.
    pub cy: f64,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
}

impl Intrinsics {
    /// The pixel (u, v) where a camera-frame point lands, or `None` behind the camera.
    pub fn project(&self, point_camera: &Point3<f64>) -> Option<(f64, f64)> {
        if point_camera.z <= 0.0 {
            return None;
        }
        Some((
            self.fx * point_camera.x / point_camera.z + self.cx,
            self.fy * point_camera.y / point_camera.z + self.cy,
        ))
    }

    /// The camera-frame point at pixel (u, v) and camera-frame depth `depth_m`.
    pub fn back_project(&self, u: f64, v: f64, depth_m: f64) -> Point3<f64> {
        Point3::new(
            (u - self.cx) * depth_m / self.fx,
            (v - self.cy) * depth_m / self.fy,
            depth_m,
        )
    }

    /// True when (u, v) lies inside the image (pixel centres at integers, edges at -0.5).
    pub fn contains(&self, u: f64, v: f64) -> bool {
        u >= -0.5 && v >= -0.5 && u < self.width as f64 - 0.5 && v < self.height as f64 - 0.5
    }
}

/// A camera: intrinsics and where it is in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Pinhole intrinsics.
    pub intrinsics: Intrinsics,
    /// The camera's pose: maps camera-frame points (OpenCV axes) to world points.
    pub world_from_camera: Isometry3<f64>,
}

impl Camera {
    /// The pixel where a world point lands, or `None` behind the camera.
    pub fn project_world(&self, point_world: &Point3<f64>) -> Option<(f64, f64)> {
        let point_camera = self.world_from_camera.inverse_transform_point(point_world);
        self.intrinsics.project(&point_camera)
    }

    /// The world point at pixel (u, v) and camera-frame depth `depth_m`.
    pub fn back_project_world(&self, u: f64, v: f64, depth_m: f64) -> Point3<f64> {
        self.world_from_camera * self.intrinsics.back_project(u, v, depth_m)
    }

    /// The optical axis (camera +Z) in the world frame, unit length.
    pub fn optical_axis_world(&self) -> Vector3<f64> {
        self.world_from_camera.rotation * Vector3::z()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    fn kinect_like() -> Intrinsics {
        Intrinsics {
            fx: 525.0,
            fy: 525.0,
            cx: 319.5,
            cy: 239.5,
            width: 640,
            height: 480,
        }
    }

    #[test]
    fn principal_point_is_on_the_optical_axis() {
        let k = kinect_like();
        let (u, v) = k.project(&Point3::new(0.0, 0.0, 2.0)).unwrap();
        assert_eq!((u, v), (319.5, 239.5));
        assert!(k.project(&Point3::new(0.0, 0.0, -1.0)).is_none());
    }

    #[test]
    fn world_round_trip() {
        // A camera 1 m above the origin looking straight down: camera z = world -z.
        let down = UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0);
        let camera = Camera {
            intrinsics: kinect_like(),
            world_from_camera: Isometry3::from_parts(Translation3::new(0.0, 0.0, 1.0), down),
        };
        let p = Point3::new(0.1, -0.05, 0.02);
        let (u, v) = camera.project_world(&p).unwrap();
        // x right stays world x; camera y (down in the image) is world -y.
        assert!((u - (319.5 + 525.0 * 0.1 / 0.98)).abs() < 1e-9);
        assert!((v - (239.5 + 525.0 * 0.05 / 0.98)).abs() < 1e-9);
        let back = camera.back_project_world(u, v, 0.98);
        assert!((back - p).norm() < 1e-12);
        assert!((camera.optical_axis_world() + Vector3::z()).norm() < 1e-12);
        assert!(camera.intrinsics.contains(u, v));
        assert!(!camera.intrinsics.contains(640.0, 10.0));
    }
}
