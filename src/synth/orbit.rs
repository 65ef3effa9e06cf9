//! A Google-Earth-Studio-like orbit round the island: N frames evenly round a circle, every
//! camera looking at the island centre, with automatic framing.

use super::world::World;
use super::{OrbitConfig, OrbitMode, SynthError};
use crate::method::camera::{Camera, Intrinsics};
use crate::method::plan::framing::{closest_framing, ring_cameras};
use nalgebra::Vector3;
use serde::Serialize;

/// The planned orbit: cameras in ENU (OpenCV axes) and the geometry that produced them.
#[derive(Debug, Clone)]
pub struct Orbit {
    /// One camera per frame, camera-to-ENU poses, intrinsics at the image size.
    pub cameras: Vec<Camera>,
    /// Summary for the truth file.
    pub geometry: OrbitGeometry,
}

/// Numbers that describe an orbit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct OrbitGeometry {
    /// Horizontal distance from the island centre, metres.
    pub radius_m: f64,
    /// Base altitude above the sea, metres.
    pub altitude_m: f64,
    /// The point every camera looks at, ENU metres.
    pub target_enu: [f64; 3],
    /// Angle of the view off nadir at the base altitude, degrees.
    pub tilt_deg: f64,
    /// Base distance from camera to target, metres.
    pub distance_m: f64,
    /// Lowest and highest camera altitude, metres.
    pub altitude_range_m: [f64; 2],
}

/// The look-at rotation (re-exported from [`crate::method::plan::framing`], where the framing shared
/// with `atoll plan` lives).
pub use crate::method::plan::framing::look_at;

/// Altitude factor of frame `i` of `n` (relative to the base height above the target).
fn altitude_factor(mode: OrbitMode, variation: f64, i: usize, n: usize) -> f64 {
    match mode {
        OrbitMode::Circle => 1.0,
        OrbitMode::Helix if n > 1 => 1.0 - variation + 2.0 * variation * i as f64 / (n - 1) as f64,
        OrbitMode::Helix => 1.0,
        OrbitMode::Wave => {
            1.0 + variation * (4.0 * std::f64::consts::PI * i as f64 / n as f64).sin()
        }
    }
}

/// Cameras for a given radius and base height above the target.
fn cameras(
    cfg: &OrbitConfig,
    target: &Vector3<f64>,
    radius: f64,
    height: f64,
) -> Option<Vec<Camera>> {
    let k = Intrinsics::from_vertical_fov(cfg.fov_vertical_deg, cfg.width, cfg.height);
    ring_cameras(k, target, radius, height, cfg.frames, |i| {
        altitude_factor(cfg.mode, cfg.altitude_variation, i, cfg.frames)
    })
}

/// Plans the orbit: radius and altitude from the configuration or, when absent, the closest
/// distance at which every outline vertex (at sea level and at shore height) and the island's top
/// stay within `fill` of the half-frame in every frame.
///
/// ```
/// use atoll::synth::{build_world, plan_orbit, OrbitConfig, WorldConfig};
/// use geo::{polygon, MultiPolygon};
/// let sq = polygon![(x: -74.046, y: 40.688), (x: -74.0434, y: 40.688),
///                   (x: -74.0434, y: 40.690), (x: -74.046, y: 40.690)];
/// let world = build_world(&MultiPolygon(vec![sq]), &WorldConfig::default(), 1).unwrap();
/// let orbit = plan_orbit(&world, &OrbitConfig { frames: 12, ..OrbitConfig::default() }).unwrap();
/// assert_eq!(orbit.cameras.len(), 12);
/// assert!(orbit.geometry.altitude_m > world.heightfield.max_height_m); // metres above the sea
/// ```
pub fn plan_orbit(world: &World, cfg: &OrbitConfig) -> Result<Orbit, SynthError> {
    let target = Vector3::new(0.0, 0.0, world.mean_land_height_m());
    let tilt = cfg.tilt_deg.to_radians();
    let (radius, height) = match (cfg.radius_m, cfg.altitude_m) {
        (Some(r), Some(a)) => (r, a - target.z),
        (Some(r), None) => (r, r / tilt.tan()),
        (None, Some(a)) => ((a - target.z) * tilt.tan(), a - target.z),
        (None, None) => auto_distance(world, cfg, &target, tilt),
    };
    let lowest = target.z
        + height
            * (1.0 - cfg.altitude_variation * f64::from(u8::from(cfg.mode != OrbitMode::Circle)));
    let clearance = world.heightfield.max_height_m + 1.0;
    if radius.is_nan() || radius <= 0.0 || lowest.is_nan() || lowest <= clearance {
        return Err(SynthError::InvalidConfig(format!(
            "the orbit (radius {radius:.1} m, lowest camera {lowest:.1} m) must stay above the \
             highest ground ({clearance:.1} m); raise the orbit's altitude"
        )));
    }
    let cams = cameras(cfg, &target, radius, height).ok_or_else(|| {
        SynthError::InvalidConfig("a camera looks straight down; use a radius > 0".into())
    })?;
    if let Some(m) = &world.heightfield.mainland {
        let low = cams.iter().map(|c| c.pose.centre).find(|p| {
            m.height_at(p.x, p.y)
                .is_some_and(|h| p.z.is_nan() || p.z <= h + 1.0)
        });
        if let Some(p) = low {
            return Err(SynthError::InvalidConfig(format!(
                "a camera at {:.1} m is not above the mainland under it ({:.1} m); raise the \
                 orbit's altitude or lower the mainland",
                p.z,
                m.height_at(p.x, p.y).unwrap_or(0.0) + 1.0
            )));
        }
    }
    let alts: Vec<f64> = cams.iter().map(|c| c.pose.centre.z).collect();
    let geometry = OrbitGeometry {
        radius_m: radius,
        altitude_m: target.z + height,
        target_enu: [target.x, target.y, target.z],
        tilt_deg: radius.atan2(height).to_degrees(),
        distance_m: radius.hypot(height),
        altitude_range_m: [
            alts.iter().copied().fold(f64::INFINITY, f64::min),
            alts.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        ],
    };
    Ok(Orbit {
        cameras: cams,
        geometry,
    })
}

/// (radius, height above target) at the closest distance that frames the island.
fn auto_distance(world: &World, cfg: &OrbitConfig, target: &Vector3<f64>, tilt: f64) -> (f64, f64) {
    let mut points = Vec::new();
    let coords: Vec<_> = world
        .outline_enu
        .iter()
        .flat_map(|p| p.exterior().coords().copied())
        .collect();
    let stride = coords.len().div_ceil(1000).max(1);
    for c in coords.iter().step_by(stride) {
        points.push(Vector3::new(c.x, c.y, 0.0));
        points.push(Vector3::new(c.x, c.y, world.shore_height_m));
    }
    // The island's own top: a neighbour or the mainland does not move the framing.
    points.push(Vector3::new(target.x, target.y, world.island_max_height_m));
    let base = world
        .island_radius_m
        .max(world.island_max_height_m)
        .max(1.0);
    closest_framing(&points, base, cfg.fill, tilt, |r, h| {
        cameras(cfg, target, r, h)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::plan::framing::worst_extent;
    use crate::synth::{build_world, WorldConfig};
    use geo::{polygon, MultiPolygon};
    use nalgebra::Matrix3;

    fn world() -> World {
        let sq = polygon![(x: -74.046, y: 40.688), (x: -74.0434, y: 40.688),
                          (x: -74.0434, y: 40.6895), (x: -74.046, y: 40.6895)];
        build_world(&MultiPolygon(vec![sq]), &WorldConfig::default(), 1).unwrap()
    }

    #[test]
    fn cameras_look_at_the_target_and_frame_the_island() {
        let w = world();
        for mode in [OrbitMode::Circle, OrbitMode::Helix, OrbitMode::Wave] {
            let cfg = OrbitConfig {
                frames: 24,
                mode,
                ..OrbitConfig::default()
            };
            let orbit = plan_orbit(&w, &cfg).unwrap();
            let t = Vector3::from(orbit.geometry.target_enu);
            for cam in &orbit.cameras {
                let r = cam.pose.rotation;
                assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-12);
                assert!((r.determinant() - 1.0).abs() < 1e-12);
                // The target projects to the principal point.
                let c = cam.pose.world_to_camera(&t);
                assert!(c.x.abs() < 1e-9 * c.z && c.y.abs() < 1e-9 * c.z);
                // The image's up (−y) has a positive ENU z component: no roll, horizon level.
                assert!(r.column(0).z.abs() < 1e-12);
            }
            let pts: Vec<_> = w.outline_enu.0[0]
                .exterior()
                .coords()
                .map(|c| Vector3::new(c.x, c.y, 0.0))
                .collect();
            let e = worst_extent(&orbit.cameras, &pts);
            assert!(e <= cfg.fill + 1e-9 && e > 0.5 * cfg.fill, "{mode:?}: {e}");
        }
    }

    #[test]
    fn circle_tilt_and_constant_altitude() {
        let w = world();
        let orbit = plan_orbit(
            &w,
            &OrbitConfig {
                frames: 8,
                ..OrbitConfig::default()
            },
        )
        .unwrap();
        let g = orbit.geometry;
        assert!((g.tilt_deg - 55.0).abs() < 1e-9);
        assert!((g.altitude_range_m[1] - g.altitude_range_m[0]).abs() < 1e-9);
        // Given radius and altitude are used as they are.
        let fixed = OrbitConfig {
            radius_m: Some(400.0),
            altitude_m: Some(300.0),
            frames: 4,
            ..OrbitConfig::default()
        };
        let o = plan_orbit(&w, &fixed).unwrap();
        assert!((o.cameras[0].pose.centre.z - 300.0).abs() < 1e-9);
        assert!((o.cameras[1].pose.centre.xy().norm() - 400.0).abs() < 1e-9);
        // Too low an orbit is refused.
        let low = OrbitConfig {
            altitude_m: Some(1.0),
            ..OrbitConfig::default()
        };
        assert!(plan_orbit(&w, &low).is_err());
    }
}
