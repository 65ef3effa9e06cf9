//! Cross-checks of the inputs against each other: a measuring tool refuses inputs that do not
//! fit together instead of printing a number that looks fine.
//!
//! - **Alignment**: the Sim(3) RMSE of the camera centres against the orbit's radius (a
//!   reconstruction of another render, or poses shuffled between frames, leave residuals of the
//!   orbit's own size).
//! - **Rotations**: after the Sim(3), each reconstructed camera must look where the tracked
//!   camera of the same frame looks (frames reversed, or another render's poses, leave cameras
//!   turned by tens of degrees even where the centres fit).
//! - **Field of view**: the tracking export's vertical field of view against the one the
//!   reconstruction's intrinsics imply.
//!
//! What cannot be seen: on a uniform circular orbit around its point of interest, tracking
//! frames shifted by k frames against the images are a rotation of the whole scene about the
//! vertical axis, which the Sim(3) absorbs exactly (centres and rotations agree, the coastline
//! comes out rotated on the map). No geometric check on these inputs can tell the two apart;
//! only the frames' content (an image feature at a known place) could.
//!
//! Pure computation: angles in degrees at the edges, lengths in metres.

pub mod agreement;
pub mod band;
pub mod frames;
pub mod placement;
pub mod polarity;
pub mod project;

use crate::method::camera::{Intrinsics, Pose};
use nalgebra::{Matrix3, Vector3};

/// Thresholds of the cross-checks. `None` switches a check off (its figures are still
/// reported).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConsistencyConfig {
    /// Largest accepted alignment RMSE as a fraction of the orbit radius (RMS distance of the
    /// tracked centres from their mean). Default 0.05: a realistic Pi-Long reconstruction of the
    /// right render stays under 0.01.
    pub max_rmse_fraction: Option<f64>,
    /// A frame disagrees when its aligned reconstructed camera is turned by more than this
    /// from the tracked camera, degrees. Default 5 (pose drift is a fraction of a degree).
    pub max_rotation_deg: Option<f64>,
    /// Largest fraction of the frames allowed to disagree in rotation. Default 0.1.
    pub max_disagreeing_fraction: f64,
    /// Largest accepted relative difference of `tan(fov/2)` between the tracking export and the
    /// reconstruction's intrinsics. Default 0.25 (a model's focal estimate is within a few
    /// per cent; a wrong export is off by far more).
    pub max_fov_mismatch: Option<f64>,
    /// Go on when the alignment checks (RMSE, rotations) fail, recording the failure in
    /// [`Consistency::accepted_failures`] instead of refusing. Default false.
    pub accept_poor_alignment: bool,
    /// When masks are refused as inverted ([`polarity::check_polarity`]).
    pub polarity: polarity::PolarityConfig,
    /// When masks are refused as not agreeing through the cloud ([`agreement::check_agreement`]).
    pub agreement: agreement::AgreementConfig,
    /// When the aligned cloud is refused as lying away from the view
    /// ([`placement::check_placement`]; accepted with the alignment's failures).
    pub placement: placement::PlacementConfig,
    /// How the tracking is compared with the project beside it ([`project::check_project`]).
    pub project: project::ProjectCheckConfig,
    /// When the band where the masks disagree is too wide ([`band::check_split_band`];
    /// accepted with `agreement.accept_poor_masks`).
    pub split_band: band::SplitBandConfig,
}

impl Default for ConsistencyConfig {
    fn default() -> Self {
        ConsistencyConfig {
            max_rmse_fraction: Some(0.05),
            max_rotation_deg: Some(5.0),
            max_disagreeing_fraction: 0.1,
            max_fov_mismatch: Some(0.25),
            accept_poor_alignment: false,
            polarity: polarity::PolarityConfig::default(),
            agreement: agreement::AgreementConfig::default(),
            placement: placement::PlacementConfig::default(),
            project: project::ProjectCheckConfig::default(),
            split_band: band::SplitBandConfig::default(),
        }
    }
}

/// Inputs that do not fit together.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConsistencyError {
    /// The Sim(3) leaves residuals too large for the orbit.
    #[error(
        "the reconstruction does not fit the tracked cameras: alignment RMSE {rmse_m:.2} m is \
         {:.1} % of the orbit radius {orbit_radius_m:.1} m (at most {:.1} % is accepted; largest \
         residual {worst_residual_m:.2} m at frame {worst_frame}); the reconstruction and the \
         tracking export must come from the same render, with the frames in the same order",
        100.0 * rmse_m / orbit_radius_m,
        100.0 * max_fraction
    )]
    PoorAlignment {
        /// RMSE over the frames used, metres.
        rmse_m: f64,
        /// RMS distance of the tracked centres from their mean, metres.
        orbit_radius_m: f64,
        /// The configured limit, fraction of the radius.
        max_fraction: f64,
        /// The frame with the largest residual.
        worst_frame: usize,
        /// Its residual, metres.
        worst_residual_m: f64,
    },
    /// Aligned reconstructed cameras look elsewhere than the tracked ones.
    #[error(
        "after alignment the reconstruction's cameras are turned against the tracked cameras \
         by more than {max_deg}° in {} of {frames} frames (median {median_deg:.1}°, {worst_deg:.1}° \
         at frame {worst_frame}; frames {}): the tracking export's frames are in another order \
         than the reconstruction's (reversed or shuffled) or belong to another render, or \
         camera_poses.txt holds world-to-camera instead of camera-to-world poses",
        disagreeing.len(),
        list_frames(disagreeing)
    )]
    RotationsDisagree {
        /// Frames turned by more than the limit.
        disagreeing: Vec<usize>,
        /// Frames compared.
        frames: usize,
        /// The limit, degrees.
        max_deg: f64,
        /// Median angle over all frames, degrees.
        median_deg: f64,
        /// The most turned frame.
        worst_frame: usize,
        /// Its angle, degrees.
        worst_deg: f64,
    },
    /// The fields of view disagree.
    #[error(
        "the tracking export's vertical field of view {tracking_deg:.2}° (frame {frame}) \
         disagrees with the {reconstruction_deg:.2}° of the reconstruction's intrinsics; both \
         must describe the same camera (check fovVertical in the export, or the intrinsics)"
    )]
    FieldOfView {
        /// Frame compared.
        frame: usize,
        /// Vertical field of view of the tracking export, degrees.
        tracking_deg: f64,
        /// Vertical field of view implied by the reconstruction's intrinsics, degrees.
        reconstruction_deg: f64,
    },
}

/// What the cross-checks measured.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct Consistency {
    /// RMS distance of the tracked camera centres from their mean, metres.
    pub orbit_radius_m: f64,
    /// Alignment RMSE as a fraction of `orbit_radius_m`.
    pub alignment_rmse_fraction: f64,
    /// Angle between each aligned reconstructed camera and its tracked camera, degrees.
    pub rotation_deg: Vec<f64>,
    /// Median of `rotation_deg`.
    pub rotation_median_deg: f64,
    /// Largest of `rotation_deg`.
    pub rotation_max_deg: f64,
    /// Vertical field of view of the tracking export and of the reconstruction's intrinsics,
    /// first frame, degrees, when the reconstruction has intrinsics (every frame is checked).
    pub fov_vertical_deg: Option<[f64; 2]>,
    /// Checks that failed but were accepted on request, each as its message.
    pub accepted_failures: Vec<String>,
    /// How far the masks agree with each other through the cloud ([`agreement`]).
    pub masks: Option<agreement::MaskAgreement>,
    /// Where the aligned cloud lies against the cameras ([`placement`]).
    pub cloud: Option<placement::CloudPlacement>,
    /// How the tracking fits the project (`.esp`) beside it, when there is one ([`project`]).
    pub project: Option<project::ProjectMatch>,
    /// The width of the band where the masks disagree ([`band`]).
    pub split_band: Option<band::SplitBand>,
}

/// The upper median of `v` (reordered in place; the middle value, the upper of the middle two
/// for an even count); NaN for an empty slice.
pub(crate) fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mid = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable_by(mid, f64::total_cmp);
    *m
}

/// RMS distance of points from their mean.
pub fn orbit_radius_m(centres: &[Vector3<f64>]) -> f64 {
    if centres.is_empty() {
        return 0.0;
    }
    let n = centres.len() as f64;
    let mean = centres.iter().sum::<Vector3<f64>>() / n;
    (centres
        .iter()
        .map(|c| (c - mean).norm_squared())
        .sum::<f64>()
        / n)
        .sqrt()
}

/// Checks the alignment's RMSE against the orbit radius of `tracked_centres` (ENU metres).
///
/// ```
/// use atoll::method::consistency::{orbit_radius_m, check_alignment};
/// use nalgebra::Vector3;
/// let orbit: Vec<Vector3<f64>> = (0..36)
///     .map(|i| { let a = f64::from(i) * 10f64.to_radians(); Vector3::new(400.0 * a.cos(), 400.0 * a.sin(), 300.0) })
///     .collect();
/// assert!((orbit_radius_m(&orbit) - 400.0).abs() < 1e-9); // metres
/// assert!(check_alignment(2.0, &[1.0, 3.0], &orbit, Some(0.05)).is_ok());
/// assert!(check_alignment(150.0, &[100.0, 200.0], &orbit, Some(0.05)).is_err());
/// ```
pub fn check_alignment(
    rmse_m: f64,
    residuals_m: &[f64],
    tracked_centres: &[Vector3<f64>],
    max_fraction: Option<f64>,
) -> Result<f64, ConsistencyError> {
    let radius = orbit_radius_m(tracked_centres);
    let fraction = if radius > 0.0 {
        rmse_m / radius
    } else {
        f64::INFINITY
    };
    match max_fraction {
        Some(max) if fraction.is_nan() || fraction > max => {
            let (worst_frame, worst_residual_m) = residuals_m
                .iter()
                .copied()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap_or((0, rmse_m));
            Err(ConsistencyError::PoorAlignment {
                rmse_m,
                orbit_radius_m: radius,
                max_fraction: max,
                worst_frame,
                worst_residual_m,
            })
        }
        _ => Ok(fraction),
    }
}

/// The angle of the rotation taking `a` to `b`, degrees.
pub fn rotation_angle_deg(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    let r = a.transpose() * b;
    ((r.trace() - 1.0) / 2.0)
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

/// The per-frame angles between aligned reconstructed and tracked cameras, with their median
/// and worst, degrees.
#[derive(Debug, Clone, PartialEq)]
pub struct RotationAngles {
    /// Angle of each frame, degrees.
    pub angles_deg: Vec<f64>,
    /// Median of `angles_deg`.
    pub median_deg: f64,
    /// The frame of the largest angle.
    pub worst_frame: usize,
    /// Largest of `angles_deg`.
    pub worst_deg: f64,
}

impl RotationAngles {
    /// Measures the angles between aligned reconstructed and tracked cameras (both
    /// camera-to-ENU).
    pub fn measure(aligned: &[Pose], tracked: &[Pose]) -> RotationAngles {
        let angles_deg: Vec<f64> = aligned
            .iter()
            .zip(tracked)
            .map(|(a, t)| rotation_angle_deg(&a.rotation, &t.rotation))
            .collect();
        let mut sorted = angles_deg.clone();
        sorted.sort_by(f64::total_cmp);
        let median_deg = sorted.get(sorted.len() / 2).copied().unwrap_or(0.0);
        let (worst_frame, worst_deg) = angles_deg
            .iter()
            .copied()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, 0.0));
        RotationAngles {
            angles_deg,
            median_deg,
            worst_frame,
            worst_deg,
        }
    }

    /// An error when more than the allowed fraction of frames is turned by more than the limit.
    pub fn check(&self, cfg: &ConsistencyConfig) -> Result<(), ConsistencyError> {
        let Some(max_deg) = cfg.max_rotation_deg else {
            return Ok(());
        };
        let disagreeing: Vec<usize> = self
            .angles_deg
            .iter()
            .enumerate()
            .filter(|(_, a)| a.is_nan() || **a > max_deg)
            .map(|(i, _)| i)
            .collect();
        if disagreeing.len() as f64 > cfg.max_disagreeing_fraction * self.angles_deg.len() as f64 {
            return Err(ConsistencyError::RotationsDisagree {
                frames: self.angles_deg.len(),
                disagreeing,
                max_deg,
                median_deg: self.median_deg,
                worst_frame: self.worst_frame,
                worst_deg: self.worst_deg,
            });
        }
        Ok(())
    }
}

/// The per-frame angles between aligned reconstructed and tracked cameras (both camera-to-ENU),
/// with their median and maximum; an error when more than the allowed fraction of frames is
/// turned by more than the limit ([`RotationAngles::measure`] then [`RotationAngles::check`]).
pub fn check_rotations(
    aligned: &[Pose],
    tracked: &[Pose],
    cfg: &ConsistencyConfig,
) -> Result<(Vec<f64>, f64, f64), ConsistencyError> {
    let r = RotationAngles::measure(aligned, tracked);
    r.check(cfg)?;
    Ok((r.angles_deg, r.median_deg, r.worst_deg))
}

/// The vertical field of view of intrinsics `[fx, fy, cx, cy]` whose principal point is at the
/// image centre (Pi-Long's `intrinsic.txt`: the image height is `2·cy`), degrees.
pub fn intrinsics_fov_vertical_deg(k: &[f64; 4]) -> f64 {
    2.0 * (k[3] / k[1]).atan().to_degrees()
}

/// Compares the tracking export's field of view of `frame` (`tracked`) with the one of the
/// reconstruction's intrinsics for that frame; returns both, degrees.
///
/// ```
/// use atoll::method::camera::Intrinsics;
/// use atoll::method::consistency::check_fov;
/// let ges = Intrinsics::from_vertical_fov(40.0, 1920, 1080);
/// let pilong = [384.6, 384.6, 252.0, 140.0]; // fx fy cx cy at 504×280
/// let [t, r] = check_fov(0, &ges, &pilong, Some(0.25)).unwrap();
/// assert!((t - 40.0).abs() < 1e-9 && (r - 40.0).abs() < 0.01);
/// assert!(check_fov(3, &Intrinsics::from_vertical_fov(179.0, 1920, 1080), &pilong, Some(0.25)).is_err());
/// ```
pub fn check_fov(
    frame: usize,
    tracked: &Intrinsics,
    reconstruction: &[f64; 4],
    max_mismatch: Option<f64>,
) -> Result<[f64; 2], ConsistencyError> {
    let t_half = f64::from(tracked.height) / (2.0 * tracked.fy);
    let r_half = reconstruction[3] / reconstruction[1];
    let tracking_deg = 2.0 * t_half.atan().to_degrees();
    let reconstruction_deg = intrinsics_fov_vertical_deg(reconstruction);
    if let Some(max) = max_mismatch {
        let mismatch = (t_half / r_half - 1.0).abs();
        if mismatch.is_nan() || mismatch > max {
            return Err(ConsistencyError::FieldOfView {
                frame,
                tracking_deg,
                reconstruction_deg,
            });
        }
    }
    Ok([tracking_deg, reconstruction_deg])
}

/// Whether an image of `size` (pixels) has the aspect ratio of a render of `render` pixels: the
/// cross products of the sides differ by at most the render's longer side (one pixel of
/// rounding when an image is scaled).
///
/// ```
/// use atoll::method::consistency::aspect_matches;
/// assert!(aspect_matches((960, 540), (1920, 1080)));
/// assert!(aspect_matches((641, 360), (1920, 1080))); // rounded when scaled
/// assert!(!aspect_matches((1080, 1920), (1920, 1080)));
/// ```
pub fn aspect_matches(size: (u32, u32), render: (u32, u32)) -> bool {
    let (w_t, h_t) = (u64::from(render.0), u64::from(render.1));
    let skew = (u64::from(size.0) * h_t).abs_diff(u64::from(size.1) * w_t);
    skew <= w_t.max(h_t)
}

/// Up to ten frame numbers, then how many more.
fn list_frames(frames: &[usize]) -> String {
    let shown: Vec<String> = frames.iter().take(10).map(usize::to_string).collect();
    let more = frames.len().saturating_sub(10);
    if more > 0 {
        format!("{} and {more} more", shown.join(", "))
    } else {
        shown.join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    fn orbit(n: usize) -> Vec<Pose> {
        (0..n)
            .map(|i| {
                let a = i as f64 / n as f64 * std::f64::consts::TAU;
                let centre = Vector3::new(400.0 * a.cos(), 400.0 * a.sin(), 300.0);
                // Camera z looks at the origin, x along the orbit's tangent.
                let z = (-centre).normalize();
                let x = Vector3::new(-a.sin(), a.cos(), 0.0);
                let y = z.cross(&x);
                Pose {
                    rotation: Matrix3::from_columns(&[x, y, z]),
                    centre,
                }
            })
            .collect()
    }

    #[test]
    fn reversed_frames_are_refused_and_small_drift_is_not() {
        let cams = orbit(90);
        let drift: Vec<Pose> = cams
            .iter()
            .enumerate()
            .map(|(i, p)| Pose {
                rotation: Rotation3::from_euler_angles(0.0, 0.0015 * i as f64 / 90.0, 0.001)
                    .matrix()
                    * p.rotation,
                centre: p.centre,
            })
            .collect();
        let cfg = ConsistencyConfig::default();
        let (angles, median, worst) = check_rotations(&drift, &cams, &cfg).unwrap();
        assert_eq!(angles.len(), 90);
        assert!(median < 0.2 && worst < 0.2, "{median} {worst}");
        // Reversed order: the best Sim(3) of the centres maps the circle onto itself turned
        // over, which turns every camera upside down.
        let flip = Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
        let reversed: Vec<Pose> = cams
            .iter()
            .rev()
            .map(|p| Pose {
                rotation: flip.matrix() * p.rotation,
                centre: flip * p.centre,
            })
            .collect();
        let err = check_rotations(&reversed, &cams, &cfg).unwrap_err();
        let ConsistencyError::RotationsDisagree { disagreeing, .. } = &err else {
            panic!("{err}")
        };
        assert!(disagreeing.len() > 80, "{err}");
        assert!(err.to_string().contains("frames 0, 1, 2"), "{err}");
    }

    #[test]
    fn a_few_bad_frames_are_tolerated() {
        let cams = orbit(50);
        let mut bad = cams.clone();
        for p in bad.iter_mut().take(4) {
            p.rotation = Rotation3::from_euler_angles(0.3, 0.0, 0.0).matrix() * p.rotation;
        }
        assert!(check_rotations(&bad, &cams, &ConsistencyConfig::default()).is_ok());
        for p in bad.iter_mut().take(6) {
            p.rotation = Rotation3::from_euler_angles(0.3, 0.0, 0.0).matrix() * p.rotation;
        }
        assert!(check_rotations(&bad, &cams, &ConsistencyConfig::default()).is_err());
        let off = ConsistencyConfig {
            max_rotation_deg: None,
            ..ConsistencyConfig::default()
        };
        assert!(check_rotations(&bad, &cams, &off).is_ok());
    }

    #[test]
    fn alignment_gate_compares_with_the_orbit() {
        let centres: Vec<Vector3<f64>> = orbit(36).iter().map(|p| p.centre).collect();
        assert!((check_alignment(4.0, &[4.0], &centres, Some(0.05)).unwrap() - 0.01).abs() < 1e-9);
        let err = check_alignment(6900.0, &[1.0, 9000.0], &centres, Some(0.05)).unwrap_err();
        assert!(matches!(
            err,
            ConsistencyError::PoorAlignment { worst_frame: 1, .. }
        ));
        assert!(
            err.to_string()
                .contains("1725.0 % of the orbit radius 400.0 m"),
            "{err}"
        );
        assert!(check_alignment(6900.0, &[], &centres, None).is_ok());
        assert!(check_alignment(f64::NAN, &[], &centres, Some(0.05)).is_err());
    }
}
