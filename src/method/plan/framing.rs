//! Orbit framing shared by `atoll plan` and `atoll synth`: a ring of cameras looking at one
//! target, and the closest distance at which a set of points fits the frame in every view.
//!
//! Everything here works in a local East-North-Up frame (metres, z up) with cameras in OpenCV
//! axes (x right, y down, z forward), as [`crate::method::camera`] defines them.

use crate::method::camera::{Camera, Intrinsics, Pose};
use nalgebra::{Matrix3, Vector3};

/// Camera-to-world rotation of a camera at `centre` looking at `target` with the world's z up:
/// columns x right, y down, z forward (OpenCV), no roll. `None` when looking straight up or
/// down (the heading is then undefined) or when `centre == target`.
///
/// ```
/// use atoll::method::plan::framing::look_at;
/// use nalgebra::Vector3;
/// // South of the target, level (ENU metres): looking north, right is east, down is −up.
/// let r = look_at(&Vector3::new(0.0, -100.0, 0.0), &Vector3::zeros()).unwrap();
/// assert!((r.column(0) - Vector3::x()).norm() < 1e-12);
/// assert!((r.column(1) + Vector3::z()).norm() < 1e-12);
/// ```
pub fn look_at(centre: &Vector3<f64>, target: &Vector3<f64>) -> Option<Matrix3<f64>> {
    let forward = (target - centre).try_normalize(1e-12)?;
    let right = forward.cross(&Vector3::z()).try_normalize(1e-9)?;
    let down = forward.cross(&right);
    Some(Matrix3::from_columns(&[right, down, forward]))
}

/// `frames` cameras evenly round a horizontal circle of `radius_m` about `target` (ENU metres),
/// frame `i` at azimuth `φ = 2π·i/frames` counted from south towards east (south, east, north,
/// west: counter-clockwise seen from above), at `height_m · altitude_factor(i)` above the
/// target, each looking at the target. `None` when a camera would look straight down.
///
/// ```
/// use atoll::method::camera::Intrinsics;
/// use atoll::method::plan::framing::ring_cameras;
/// use nalgebra::Vector3;
/// let k = Intrinsics::from_vertical_fov(40.0, 1920, 1080);
/// let cams = ring_cameras(k, &Vector3::zeros(), 500.0, 300.0, 4, |_| 1.0).unwrap();
/// // Frame 0 is 500 m south of the target, 300 m up (ENU metres).
/// assert!((cams[0].pose.centre - Vector3::new(0.0, -500.0, 300.0)).norm() < 1e-9);
/// ```
pub fn ring_cameras(
    intrinsics: Intrinsics,
    target: &Vector3<f64>,
    radius_m: f64,
    height_m: f64,
    frames: usize,
    altitude_factor: impl Fn(usize) -> f64,
) -> Option<Vec<Camera>> {
    (0..frames)
        .map(|i| {
            let phi = 2.0 * std::f64::consts::PI * i as f64 / frames as f64;
            let f = altitude_factor(i);
            let centre =
                target + Vector3::new(radius_m * phi.sin(), -radius_m * phi.cos(), height_m * f);
            let rotation = look_at(&centre, target)?;
            Some(Camera {
                intrinsics,
                pose: Pose { rotation, centre },
            })
        })
        .collect()
}

/// Largest normalised image coordinate of `points` over all cameras: `max |x/z| / (cx/fx)` and
/// `max |y/z| / (cy/fy)`, so 1 means a point touches the frame edge. `∞` when a point is not in
/// front of a camera.
///
/// ```
/// use atoll::method::camera::Intrinsics;
/// use atoll::method::plan::framing::{ring_cameras, worst_extent};
/// use nalgebra::Vector3;
/// let k = Intrinsics::from_vertical_fov(40.0, 1920, 1080);
/// let cams = ring_cameras(k, &Vector3::zeros(), 500.0, 300.0, 8, |_| 1.0).unwrap();
/// assert!(worst_extent(&cams, &[Vector3::zeros()]) < 1e-12); // the target is at the centre
/// ```
pub fn worst_extent(cams: &[Camera], points: &[Vector3<f64>]) -> f64 {
    let mut worst: f64 = 0.0;
    for cam in cams {
        let k = &cam.intrinsics;
        let (hx, hy) = (k.cx / k.fx, k.cy / k.fy);
        for p in points {
            let c = cam.pose.world_to_camera(p);
            if c.z <= 1e-6 {
                return f64::INFINITY;
            }
            worst = worst
                .max((c.x / c.z / hx).abs())
                .max((c.y / c.z / hy).abs());
        }
    }
    worst
}

/// The closest orbit, along a fixed view angle `tilt_rad` off nadir, at which every one of
/// `points` stays within `fill` of the half-frame in every camera that `cameras(radius_m,
/// height_m)` builds. `scale_m` is the scene's size (it seeds the search). Returns
/// `(radius_m, height_m)`: horizontal and vertical offsets of the orbit from its target.
///
/// Bisection on a logarithmic scale, 50 steps: the result is the fitting distance to far below a
/// millimetre for any island-sized scene.
///
/// ```
/// use atoll::method::camera::Intrinsics;
/// use atoll::method::plan::framing::{closest_framing, ring_cameras, worst_extent};
/// use nalgebra::Vector3;
/// let k = Intrinsics::from_vertical_fov(40.0, 1920, 1080);
/// let target = Vector3::zeros();
/// // A 200 m disc at sea level (ENU metres).
/// let disc: Vec<_> = (0..32)
///     .map(|i| { let a = i as f64 * std::f64::consts::TAU / 32.0;
///                Vector3::new(200.0 * a.cos(), 200.0 * a.sin(), 0.0) })
///     .collect();
/// let ring = |r: f64, h: f64| ring_cameras(k, &target, r, h, 12, |_| 1.0);
/// let (r, h) = closest_framing(&disc, 200.0, 0.9, 55f64.to_radians(), ring);
/// let e = worst_extent(&ring(r, h).unwrap(), &disc);
/// assert!((e - 0.9).abs() < 1e-6);
/// ```
pub fn closest_framing(
    points: &[Vector3<f64>],
    scale_m: f64,
    fill: f64,
    tilt_rad: f64,
    cameras: impl Fn(f64, f64) -> Option<Vec<Camera>>,
) -> (f64, f64) {
    let (s, c) = tilt_rad.sin_cos();
    let fits = |dist: f64| {
        cameras(dist * s, dist * c)
            .map(|cams| worst_extent(&cams, points) <= fill)
            .unwrap_or(false)
    };
    let base = scale_m;
    let (mut lo, mut hi) = (base * 0.05, base * 2.0);
    while !fits(hi) && hi < base * 1e4 {
        lo = hi;
        hi *= 2.0;
    }
    for _ in 0..50 {
        let mid = (lo * hi).sqrt();
        if fits(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    (hi * s, hi * c)
}
