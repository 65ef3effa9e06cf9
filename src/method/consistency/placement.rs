//! Cloud placement: after the Sim(3), the reconstruction's cloud must lie where the tracked
//! cameras look. A GES orbit looks at its point of interest; the cloud it reconstructs (island
//! and the sea round it) is centred near that point and near sea level. A cloud moved off it (a
//! cloud of another chunk or run beside these poses, a cloud exported in another frame than
//! `camera_poses.txt`) is refused here, by name, before the masks are blamed for what the
//! cloud does. Pure computation, ENU metres.

use super::median;
use crate::method::camera::{median_distance_m, orbit_centre, Camera};

/// When the cloud counts as off the view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlacementConfig {
    /// Largest accepted horizontal distance of the cloud's median point from the orbit's centre,
    /// as a fraction of the cameras' median distance from that centre. Default 0.75: on the
    /// accuracy matrix (islands, neighbours, mainland 600 m off, wide orbits) it stays under 0.25.
    pub max_offset_fraction: f64,
    /// Largest accepted height of the cloud's median point above (or depth below) sea level, as
    /// a fraction of the cameras' median height. Default 0.5 (the matrix: under 0.05).
    pub max_height_fraction: f64,
    /// At most this many points are looked at (an even stride through the cloud). Default
    /// 1,000,000.
    pub max_samples: usize,
}

impl Default for PlacementConfig {
    fn default() -> Self {
        PlacementConfig {
            max_offset_fraction: 0.75,
            max_height_fraction: 0.5,
            max_samples: 1_000_000,
        }
    }
}

/// Where the aligned cloud lies against the cameras.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CloudPlacement {
    /// The cloud's median point (per axis), ENU metres.
    pub median_enu_m: [f64; 3],
    /// The orbit's centre at sea level ([`orbit_centre`]), ENU metres.
    pub orbit_centre_enu_m: [f64; 2],
    /// Horizontal distance of the median point from the orbit's centre, metres.
    pub offset_m: f64,
    /// The cameras' median distance from the orbit's centre, metres.
    pub camera_distance_m: f64,
    /// The cameras' median height above the ENU plane, metres.
    pub camera_height_m: f64,
}

/// The cloud lies away from where the cameras look.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "the aligned point cloud does not lie where the cameras look: its median point is {:.0} m \
     from the orbit's centre and at a height of {:.0} m (cameras {:.0} m \
     from the centre, {:.0} m high); the cloud and camera_poses.txt must come from the same \
     reconstruction run, in the same frame",
    placement.offset_m,
    placement.median_enu_m[2],
    placement.camera_distance_m,
    placement.camera_height_m
)]
pub struct CloudOffView {
    /// What was measured.
    pub placement: CloudPlacement,
}

/// Measures where the cloud `positions` (ENU metres) lies against `cameras`; `None` when the
/// cameras give no orbit centre (none looks down) or the cloud is empty.
///
/// ```
/// use atoll::method::camera::{Camera, Intrinsics, Pose};
/// use atoll::method::consistency::placement::cloud_placement;
/// use nalgebra::{Rotation3, Vector3};
/// // Four cameras 400 m out and 300 m up, looking down at the origin.
/// let cams: Vec<Camera> = (0..4).map(|k| {
///     let a = k as f64 * std::f64::consts::FRAC_PI_2;
///     let c = Vector3::new(400.0 * a.cos(), 400.0 * a.sin(), 300.0);
///     let z = (-c).normalize();
///     let x = Vector3::z().cross(&z).normalize();
///     let rot = Rotation3::from_basis_unchecked(&[x, z.cross(&x), z]).into_inner();
///     Camera { intrinsics: Intrinsics::from_vertical_fov(40.0, 64, 36),
///              pose: Pose { rotation: rot, centre: c } }
/// }).collect();
/// let cloud = vec![[10.0f32, -5.0, 1.0], [-10.0, 5.0, 2.0], [0.0, 0.0, 0.0]];
/// let p = cloud_placement(&cloud, &cams, 1000).unwrap();
/// assert!(p.offset_m < 1.0 && (p.camera_distance_m - 500.0).abs() < 1e-6);
/// ```
pub fn cloud_placement(
    positions: &[[f32; 3]],
    cameras: &[Camera],
    max_samples: usize,
) -> Option<CloudPlacement> {
    if positions.is_empty() {
        return None;
    }
    let centre = orbit_centre(cameras, 0.0)?;
    let camera_distance_m = median_distance_m(cameras, centre)?;
    let mut heights: Vec<f64> = cameras.iter().map(|c| c.pose.centre.z).collect();
    let camera_height_m = median(&mut heights);
    let stride = positions.len().div_ceil(max_samples.max(1));
    let mut axes: [Vec<f64>; 3] = Default::default();
    for p in positions.iter().step_by(stride) {
        if p.iter().all(|v| v.is_finite()) {
            for (axis, v) in axes.iter_mut().zip(p) {
                axis.push(f64::from(*v));
            }
        }
    }
    if axes[0].is_empty() {
        return None;
    }
    let median_enu_m = axes.map(|mut a| median(&mut a));
    let offset_m = (median_enu_m[0] - centre[0]).hypot(median_enu_m[1] - centre[1]);
    Some(CloudPlacement {
        median_enu_m,
        orbit_centre_enu_m: centre,
        offset_m,
        camera_distance_m,
        camera_height_m,
    })
}

/// Refuses a cloud placed away from the view under `config`.
pub fn check_placement(
    placement: &CloudPlacement,
    config: &PlacementConfig,
) -> Result<(), CloudOffView> {
    let off = placement.offset_m > config.max_offset_fraction * placement.camera_distance_m;
    let height = placement.median_enu_m[2].abs()
        > config.max_height_fraction * placement.camera_height_m.abs();
    if off || height || !placement.offset_m.is_finite() {
        return Err(CloudOffView {
            placement: *placement,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn placement(offset_m: f64, z: f64) -> CloudPlacement {
        CloudPlacement {
            median_enu_m: [offset_m, 0.0, z],
            orbit_centre_enu_m: [0.0, 0.0],
            offset_m,
            camera_distance_m: 1000.0,
            camera_height_m: 600.0,
        }
    }

    #[test]
    fn a_cloud_off_centre_or_off_the_sea_is_refused() {
        let c = PlacementConfig::default();
        assert!(check_placement(&placement(200.0, 5.0), &c).is_ok());
        let e = check_placement(&placement(900.0, 5.0), &c).unwrap_err();
        assert!(
            e.to_string().contains("900 m from the orbit's centre"),
            "{e}"
        );
        assert!(check_placement(&placement(10.0, -400.0), &c).is_err());
        assert!(check_placement(&placement(f64::NAN, 0.0), &c).is_err());
    }
}
