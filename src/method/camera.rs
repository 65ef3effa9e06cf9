//! Pinhole cameras in OpenCV axes (x right, y down, z forward).
//!
//! Pixel convention, used everywhere in atoll: a point at camera coordinates (X, Y, Z) falls in
//! pixel column `u = floor(fx·X/Z + cx)` and row `v = floor(fy·Y/Z + cy)` (the paper's rule), so
//! the centre of pixel (u, v) is at (u + 0.5, v + 0.5).

use nalgebra::{Matrix3, Matrix4, Vector3};
use serde::{Deserialize, Serialize};

/// Pinhole intrinsics in pixels, for an image of `width` × `height` pixels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Intrinsics {
    /// Focal length along x, pixels.
    pub fx: f64,
    /// Focal length along y, pixels.
    pub fy: f64,
    /// Principal point x, pixels.
    pub cx: f64,
    /// Principal point y, pixels.
    pub cy: f64,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
}

impl Intrinsics {
    /// Intrinsics from a vertical field of view in degrees, as Google Earth Studio states it:
    /// `fy = H / (2·tan(fov/2))`, `fx = fy`, principal point at the image centre.
    ///
    /// ```
    /// use atoll::method::camera::Intrinsics;
    /// let k = Intrinsics::from_vertical_fov(90.0, 1920, 1080);
    /// assert!((k.fy - 540.0).abs() < 1e-9); // pixels
    /// assert_eq!((k.cx, k.cy), (960.0, 540.0));
    /// ```
    pub fn from_vertical_fov(fov_vertical_deg: f64, width: u32, height: u32) -> Intrinsics {
        let fy = f64::from(height) / (2.0 * (fov_vertical_deg.to_radians() / 2.0).tan());
        Intrinsics {
            fx: fy,
            fy,
            cx: f64::from(width) / 2.0,
            cy: f64::from(height) / 2.0,
            width,
            height,
        }
    }

    /// The same camera seen through an image resized to `width` × `height` pixels.
    ///
    /// ```
    /// use atoll::method::camera::Intrinsics;
    /// let k = Intrinsics::from_vertical_fov(40.0, 1920, 1080).scaled_to(960, 540);
    /// assert_eq!((k.cx, k.cy, k.width), (480.0, 270.0, 960));
    /// ```
    pub fn scaled_to(&self, width: u32, height: u32) -> Intrinsics {
        let sx = f64::from(width) / f64::from(self.width);
        let sy = f64::from(height) / f64::from(self.height);
        Intrinsics {
            fx: self.fx * sx,
            fy: self.fy * sy,
            cx: self.cx * sx,
            cy: self.cy * sy,
            width,
            height,
        }
    }

    /// Vertical field of view, degrees.
    pub fn vertical_fov_deg(&self) -> f64 {
        (2.0 * (f64::from(self.height) / (2.0 * self.fy)).atan()).to_degrees()
    }
}

/// A camera-to-world rigid pose: world = rotation · camera + centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Camera-to-world rotation; its columns are the camera's x, y, z axes in world axes.
    pub rotation: Matrix3<f64>,
    /// Camera centre in world coordinates.
    pub centre: Vector3<f64>,
}

impl Pose {
    /// From a row-major 4×4 camera-to-world matrix (Pi-Long's `camera_poses.txt` rows).
    /// The rotation block may carry a uniform scale (a similarity); it is kept as is.
    pub fn from_matrix(m: &Matrix4<f64>) -> Pose {
        Pose {
            rotation: m.fixed_view::<3, 3>(0, 0).into_owned(),
            centre: m.fixed_view::<3, 1>(0, 3).into_owned(),
        }
    }

    /// The 4×4 camera-to-world matrix.
    pub fn to_matrix(&self) -> Matrix4<f64> {
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rotation);
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.centre);
        m
    }

    /// World point → camera coordinates (metres in the world's unit).
    pub fn world_to_camera(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation.transpose() * (p - self.centre)
    }

    /// Camera coordinates → world point.
    pub fn camera_to_world(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p + self.centre
    }
}

/// A calibrated camera: intrinsics and pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Pinhole intrinsics.
    pub intrinsics: Intrinsics,
    /// Camera-to-world pose.
    pub pose: Pose,
}

impl Camera {
    /// Pixel (u, v) by the floor rule and the depth Z along the optical axis, or `None` when the
    /// point is not in front of the camera by more than `min_depth` or falls outside the image.
    ///
    /// ```
    /// use atoll::method::camera::{Camera, Intrinsics, Pose};
    /// use nalgebra::{Matrix3, Vector3};
    /// let cam = Camera {
    ///     intrinsics: Intrinsics::from_vertical_fov(90.0, 200, 100),
    ///     pose: Pose { rotation: Matrix3::identity(), centre: Vector3::zeros() },
    /// };
    /// // 10 m ahead on the optical axis: the pixel right of and below the centre.
    /// assert_eq!(cam.project(&Vector3::new(0.0, 0.0, 10.0), 0.1), Some((100, 50, 10.0)));
    /// ```
    pub fn project(&self, world: &Vector3<f64>, min_depth: f64) -> Option<(u32, u32, f64)> {
        let c = self.pose.world_to_camera(world);
        if c.z <= min_depth {
            return None;
        }
        let k = &self.intrinsics;
        let u = (k.fx * c.x / c.z + k.cx).floor();
        let v = (k.fy * c.y / c.z + k.cy).floor();
        if u < 0.0 || v < 0.0 || u >= f64::from(k.width) || v >= f64::from(k.height) {
            return None;
        }
        Some((u as u32, v as u32, c.z))
    }
}

/// The point the cameras look at: the median, in x and in y, of where their optical axes meet
/// the plane `z = sea_z_m` (ENU metres); `None` when no axis points down to it.
///
/// ```
/// use atoll::method::camera::{Camera, Intrinsics, Pose};
/// use atoll::method::camera::orbit_centre;
/// use nalgebra::{Matrix3, Vector3};
/// // Eight cameras on a 500 m circle round (30, -20), 300 m up, looking at it.
/// let target = Vector3::new(30.0, -20.0, 0.0);
/// let cams: Vec<Camera> = (0..8).map(|k| {
///     let a = k as f64 * std::f64::consts::FRAC_PI_4;
///     let centre = target + Vector3::new(500.0 * a.cos(), 500.0 * a.sin(), 300.0);
///     let f = (target - centre).normalize();
///     let r = f.cross(&Vector3::z()).normalize();
///     Camera { intrinsics: Intrinsics::from_vertical_fov(40.0, 640, 360),
///              pose: Pose { rotation: Matrix3::from_columns(&[r, f.cross(&r), f]), centre } }
/// }).collect();
/// let c = orbit_centre(&cams, 0.0).unwrap();
/// assert!((c[0] - 30.0).abs() < 1e-6 && (c[1] + 20.0).abs() < 1e-6); // ENU metres
/// ```
pub fn orbit_centre(cameras: &[Camera], sea_z_m: f64) -> Option<[f64; 2]> {
    let (mut xs, mut ys): (Vec<f64>, Vec<f64>) = cameras
        .iter()
        .filter_map(|c| {
            let axis = c.pose.rotation.column(2).into_owned();
            let t = (sea_z_m - c.pose.centre.z) / axis.z;
            (axis.z < 0.0 && t.is_finite() && t > 0.0).then(|| {
                let p = c.pose.centre + axis * t;
                (p.x, p.y)
            })
        })
        .unzip();
    if xs.is_empty() {
        return None;
    }
    Some([median(&mut xs), median(&mut ys)])
}

/// Median distance of `cameras` from the point `(x, y, 0)` (ENU metres); `None` without cameras.
///
/// ```
/// use atoll::method::camera::{median_distance_m, Camera, Intrinsics, Pose};
/// let cam = |x: f64| Camera { intrinsics: Intrinsics::from_vertical_fov(40.0, 64, 36),
///     pose: Pose { rotation: nalgebra::Matrix3::identity(), centre: nalgebra::Vector3::new(x, 0.0, 0.0) } };
/// assert_eq!(median_distance_m(&[cam(3.0), cam(5.0), cam(9.0)], [0.0, 0.0]), Some(5.0));
/// ```
pub fn median_distance_m(cameras: &[Camera], centre: [f64; 2]) -> Option<f64> {
    let mut d: Vec<f64> = cameras
        .iter()
        .map(|c| (c.pose.centre - Vector3::new(centre[0], centre[1], 0.0)).norm())
        .filter(|d| d.is_finite())
        .collect();
    (!d.is_empty()).then(|| median(&mut d))
}

/// The median of `v` (sorted in place; the mean of the middle two for an even count).
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}
