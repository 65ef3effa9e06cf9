//! Drift-aware georeferencing: the reconstruction's pose drift taken out of the cloud.
//!
//! One global Sim(3) ([`crate::method::align`]) leaves the cloud carrying the reconstruction's own drift:
//! Pi-Long chunks disagree a little in scale, and the poses wander smoothly round the orbit, so
//! each part of the cloud sits where the frames that made it put it. The GES cameras are exact,
//! so the disagreement between each aligned reconstruction pose and its GES pose measures the
//! drift frame by frame.
//!
//! 1. [`local_similarities`]: for every frame, a Sim(3) fitted (Umeyama) on the frames of a
//!    window round it, each giving two correspondences: its centre, and the point one viewing
//!    distance along its optical axis (so the fit sees the camera's orientation, not only an arc
//!    of centres). A window rather than the frame alone, because a single pose is noisy and the
//!    drift is smooth.
//! 2. [`correct_points`]: every point is moved by the mean of the corrections of the frames whose
//!    image it falls in (a subset of frames spread evenly round the orbit when there are many).
//!    The frame a point came from is not recorded in a Pi-Long cloud; the frames that see it are
//!    the ones that can have made it, and their corrections, being smooth, differ little.
//!
//! The residual of every frame before (global Sim(3)) and after (its local Sim(3)) is reported,
//! with how far points moved.

mod correct;

pub use correct::correct_points;

use crate::method::align::{align, AlignConfig, AlignError, Sim3};
use crate::method::camera::Pose;
use crate::method::consistency::rotation_angle_deg;
use serde::Serialize;

/// Tuning of the drift correction.
///
/// ```
/// use atoll::method::drift::DriftConfig;
/// let c = DriftConfig::default();
/// assert_eq!(c.window_frames, 7); // frames either side of each frame in its local fit
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriftConfig {
    /// Correct the cloud at all. Default true.
    pub enabled: bool,
    /// Frames either side of a frame in its local fit (the window is `2·w + 1` frames, shifted
    /// inward at the ends of the sequence). Default 7.
    pub window_frames: usize,
    /// At most this many frames, evenly spread, are tried for each point. Default 48.
    pub max_frames_per_point: usize,
}

impl Default for DriftConfig {
    fn default() -> Self {
        DriftConfig {
            enabled: true,
            window_frames: 7,
            max_frames_per_point: 48,
        }
    }
}

/// What the correction did (metres, ENU).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DriftReport {
    /// Whether the cloud was corrected.
    pub applied: bool,
    /// Frames either side in each local fit.
    pub window_frames: usize,
    /// Frames whose reconstructed pose is a gross outlier (over ten times the median distance
    /// from its GES camera under the global Sim(3): an inverted pose, a frame of another
    /// reconstruction): in no local fit, and no point is corrected through them.
    pub frames_left_out: Vec<usize>,
    /// Per frame: distance of the aligned reconstruction centre from the GES centre under the
    /// global Sim(3), metres.
    pub residual_before_m: Vec<f64>,
    /// Per frame: the same under the frame's local Sim(3), metres.
    pub residual_after_m: Vec<f64>,
    /// Per frame: angle between the aligned reconstruction's and the GES camera's rotation,
    /// under the global Sim(3), degrees.
    pub rotation_before_deg: Vec<f64>,
    /// Per frame: the same under the frame's local Sim(3), degrees.
    pub rotation_after_deg: Vec<f64>,
    /// Points moved (those in view of at least one frame).
    pub points_moved: usize,
    /// Mean distance a point moved, metres.
    pub mean_shift_m: f64,
    /// Largest distance a point moved, metres.
    pub max_shift_m: f64,
}

/// One local Sim(3) per frame, taking the aligned reconstruction poses onto the GES poses
/// (both camera-to-world, ENU metres). `look_distance_m` is the distance along each optical
/// axis of the second correspondence (the cameras' distance to what they look at).
///
/// ```
/// use atoll::method::camera::Pose;
/// use atoll::method::drift::local_similarities;
/// use nalgebra::{Matrix3, Vector3};
/// // Twelve cameras on a 500 m circle; the reconstruction's are 3 m east of them.
/// let real: Vec<Pose> = (0..12).map(|i| {
///     let a = i as f64 * std::f64::consts::TAU / 12.0;
///     Pose { rotation: Matrix3::identity(), centre: Vector3::new(500.0 * a.cos(), 500.0 * a.sin(), 300.0) }
/// }).collect();
/// let rec: Vec<Pose> = real.iter().map(|p| Pose { centre: p.centre + Vector3::x() * 3.0, ..*p }).collect();
/// let sims = local_similarities(&rec, &real, 600.0, 2).unwrap();
/// let fixed = sims[4].apply(&rec[4].centre);
/// assert!((fixed - real[4].centre).norm() < 1e-6); // metres
/// ```
pub fn local_similarities(
    aligned: &[Pose],
    tracked: &[Pose],
    look_distance_m: f64,
    window_frames: usize,
) -> Result<Vec<Sim3>, AlignError> {
    local_similarities_without(aligned, tracked, look_distance_m, window_frames, &[])
}

/// [`local_similarities`] with the frames flagged in `left_out` (an outlying pose: one inverted,
/// one of another reconstruction) in no frame's window; a window left with fewer than two
/// frames keeps them all.
pub fn local_similarities_without(
    aligned: &[Pose],
    tracked: &[Pose],
    look_distance_m: f64,
    window_frames: usize,
    left_out: &[bool],
) -> Result<Vec<Sim3>, AlignError> {
    let n = aligned.len().min(tracked.len());
    let out = |j: usize| left_out.get(j).copied().unwrap_or(false);
    let w = window_frames.max(1);
    let fit = AlignConfig {
        robust: false,
        ..AlignConfig::default()
    };
    let correspondences = |p: &Pose| [p.centre, p.centre + look_distance_m * p.rotation.column(2)];
    (0..n)
        .map(|i| {
            let span = (2 * w + 1).min(n);
            let lo = i.saturating_sub(w).min(n - span);
            let (mut src, mut dst) = (Vec::with_capacity(2 * span), Vec::with_capacity(2 * span));
            let kept = (lo..lo + span).filter(|&j| !out(j)).count();
            for j in (lo..lo + span).filter(|&j| kept < 2 || !out(j)) {
                src.extend(correspondences(&aligned[j]));
                dst.extend(correspondences(&tracked[j]));
            }
            align(&src, &dst, &fit).map(|a| a.sim3)
        })
        .collect()
}

/// The per-frame residuals of the aligned poses against the GES poses, before and after the
/// local similarities.
pub fn residuals(aligned: &[Pose], tracked: &[Pose], sims: &[Sim3]) -> DriftResiduals {
    let mut r = DriftResiduals::default();
    for ((a, t), s) in aligned.iter().zip(tracked).zip(sims) {
        let fixed = s.apply_pose(a);
        r.before_m.push((a.centre - t.centre).norm());
        r.after_m.push((fixed.centre - t.centre).norm());
        r.rotation_before_deg
            .push(rotation_angle_deg(&a.rotation, &t.rotation));
        r.rotation_after_deg
            .push(rotation_angle_deg(&fixed.rotation, &t.rotation));
    }
    r
}

/// Per-frame residuals (metres, degrees).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DriftResiduals {
    /// Centre distance under the global Sim(3).
    pub before_m: Vec<f64>,
    /// Centre distance under the local Sim(3).
    pub after_m: Vec<f64>,
    /// Rotation angle under the global Sim(3).
    pub rotation_before_deg: Vec<f64>,
    /// Rotation angle under the local Sim(3).
    pub rotation_after_deg: Vec<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::camera::{Camera, Intrinsics};
    use nalgebra::{Matrix3, Rotation3, Vector3};

    /// Cameras on a 600 m circle at 400 m, looking at the origin.
    fn orbit(n: usize) -> Vec<Camera> {
        (0..n)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / n as f64;
                let centre = Vector3::new(600.0 * a.cos(), 600.0 * a.sin(), 400.0);
                let z = (-centre).normalize();
                let x = z.cross(&Vector3::z()).normalize();
                let y = z.cross(&x);
                Camera {
                    intrinsics: Intrinsics {
                        fx: 800.0,
                        fy: 800.0,
                        cx: 480.0,
                        cy: 270.0,
                        width: 960,
                        height: 540,
                    },
                    pose: Pose {
                        rotation: Matrix3::from_columns(&[x, y, z]),
                        centre,
                    },
                }
            })
            .collect()
    }

    #[test]
    fn a_smooth_drift_is_taken_out_of_points_and_poses() {
        let real = orbit(60);
        // Drift: a rotation about the vertical and a shift growing round the orbit, so each
        // frame's points and pose are moved alike (as a drifting reconstruction does).
        let drift = |i: usize| Sim3 {
            scale: 1.0 + 0.002 * (i as f64 / 60.0),
            rotation: Rotation3::from_axis_angle(&Vector3::z_axis(), 0.002 * i as f64 / 60.0)
                .into_inner(),
            translation: Vector3::new(3.0, -2.0, 1.0) * (i as f64 / 60.0),
        };
        let aligned: Vec<Pose> = (0..60)
            .map(|i| drift(i).apply_pose(&real[i].pose))
            .collect();
        let tracked: Vec<Pose> = real.iter().map(|c| c.pose).collect();
        let sims = local_similarities(&aligned, &tracked, 700.0, 3).unwrap();
        let r = residuals(&aligned, &tracked, &sims);
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        assert!(mean(&r.after_m) < 0.05 * mean(&r.before_m), "{r:?}");
        // A point at the origin, made by frame 30: the correction takes it back near the origin.
        let mut pts = vec![{
            let p = drift(30).apply(&Vector3::zeros());
            [p.x as f32, p.y as f32, p.z as f32]
        }];
        let before = Vector3::new(
            f64::from(pts[0][0]),
            f64::from(pts[0][1]),
            f64::from(pts[0][2]),
        )
        .norm();
        let cams: Vec<Camera> = real
            .iter()
            .zip(&aligned)
            .map(|(c, p)| Camera {
                intrinsics: c.intrinsics,
                pose: *p,
            })
            .collect();
        let (moved, _, _) = correct_points(&mut pts, &cams, &sims, 48);
        assert_eq!(moved, 1);
        let after = Vector3::new(
            f64::from(pts[0][0]),
            f64::from(pts[0][1]),
            f64::from(pts[0][2]),
        )
        .norm();
        // Seen from the whole orbit, the point gets the mean of all corrections: the drift's
        // mean (half of frame 30's), so it moves much nearer the truth but not all the way.
        assert!(after < 0.5 * before, "{before} -> {after}");
    }

    #[test]
    fn points_out_of_every_view_stay() {
        let real = orbit(12);
        let tracked: Vec<Pose> = real.iter().map(|c| c.pose).collect();
        let sims = local_similarities(&tracked, &tracked, 700.0, 2).unwrap();
        let mut pts = vec![[0.0f32, 0.0, 5000.0]];
        assert_eq!(correct_points(&mut pts, &real, &sims, 48).0, 0);
        assert_eq!(pts[0], [0.0, 0.0, 5000.0]);
    }
}
