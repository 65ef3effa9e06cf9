//! The measurement stage chain: tracked cameras + reconstruction + masks → island area.
//!
//! ```text
//! Tracking ─ENU→ real camera centres ─┐
//! Reconstruction poses ───────────────┴─align→ Sim(3) ─apply→ aligned cloud and poses
//! aligned cloud + masks ─vote→ island points ─area→ paper estimate, robust estimate
//! ```
//!
//! Pure computation: masks arrive through the [`MaskSource`] trait, so this module never touches
//! a file. Everything is in local ENU metres at a recorded WGS 84 origin.

use crate::method::align::{align, AlignConfig, AlignError, Alignment};
use crate::method::area::{
    paper_area, paper_area_with_spacing, robust_area, AreaConfig, AreaError, PaperArea,
    PaperAreaConfig, RobustArea,
};
use crate::method::camera::{Camera, Intrinsics, Pose};
use crate::method::cloud::PointCloud;
use crate::method::consistency::agreement::{check_agreement, mask_agreement};
use crate::method::consistency::placement::{check_placement, cloud_placement};
use crate::method::consistency::polarity::{check_polarity, mask_shape};
use crate::method::consistency::{
    check_alignment, check_fov, Consistency, ConsistencyConfig, ConsistencyError,
};
use crate::method::drift::{
    correct_points, local_similarities_without, residuals, DriftConfig, DriftReport,
};
use crate::method::geodesy::{Geodetic, LocalFrame};
use crate::method::interval::{
    combine, scale_jackknife, AreaInterval, IntervalConfig, IntervalParts,
};
use crate::method::mask::Mask;
use crate::method::stage::Stage;
use crate::method::vote::{
    vote_frames_in_place, FrameStats, FramesError, FramesVote, FramesVoteConfig, VoteConfig,
    VoteCounts, VoteError, VoteRule,
};
use crate::setting::{check, ConfigError, Setting};
use nalgebra::Vector3;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// Where the cameras used for back-projection come from.
///
/// The masks were computed on the frames GES rendered, so the GES cameras project a point into
/// each mask where that frame saw the place the point stands for: a point is island when its
/// position is over the island in most views. Through the reconstruction's own poses the votes
/// follow the reconstruction's drift instead. On the accuracy matrix (tools/accuracy_matrix.py)
/// the GES cameras with the drift correction ([`crate::method::drift`]) give the better coastline on
/// every scene; the measured figures are in docs/method.md, which the matrix re-runs update.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ProjectWith {
    /// The reconstruction's own poses after the global Sim(3) alignment (the paper's choice):
    /// consistent with the frames' own points, drift included.
    Reconstruction,
    /// The true GES cameras (default): exact in ENU, the cameras that rendered the masks.
    #[default]
    Tracking,
}

/// Tuning of the whole measurement.
#[derive(Debug, Clone)]
pub struct MeasureConfig {
    /// Sim(3) alignment.
    pub align: AlignConfig,
    /// Back-projection voting; its `rule` decides the headline island points.
    pub vote: VoteConfig,
    /// The paper's grid estimate.
    pub paper_area: PaperAreaConfig,
    /// atoll's robust estimate.
    pub area: AreaConfig,
    /// ENU origin; `None` takes the mean camera latitude and longitude at height 0.
    pub origin: Option<Geodetic>,
    /// Which cameras project the cloud into the masks.
    pub project_with: ProjectWith,
    /// Also vote with the paper's own settings (per-pixel z-buffer, fixed tolerance, votes ≥ 3)
    /// for `area_paper_m2`. Shares the projection of the main pass, but costs a second
    /// z-buffer and visibility test per point and frame. Default true.
    pub paper_pass: bool,
    /// How many frames are voted at once, within what scratch memory.
    pub frames: FramesVoteConfig,
    /// Cross-checks of tracking and reconstruction.
    pub consistency: ConsistencyConfig,
    /// The headline interval (sampling, scale and segmentation).
    pub interval: IntervalConfig,
    /// Drift correction of the cloud by local fits to the GES cameras.
    pub drift: DriftConfig,
}

impl Default for MeasureConfig {
    fn default() -> MeasureConfig {
        MeasureConfig {
            align: AlignConfig::default(),
            vote: VoteConfig::default(),
            paper_area: PaperAreaConfig::default(),
            area: AreaConfig::default(),
            origin: None,
            project_with: ProjectWith::default(),
            paper_pass: true,
            frames: FramesVoteConfig::default(),
            consistency: ConsistencyConfig::default(),
            interval: IntervalConfig::default(),
            drift: DriftConfig::default(),
        }
    }
}

impl MeasureConfig {
    /// Checks the tunable settings' ranges: the vote's, the alignment's and the area's (the
    /// first one outside names itself).
    ///
    /// ```
    /// use atoll::method::measure::MeasureConfig;
    /// use atoll::setting::Setting;
    /// let mut cfg = MeasureConfig::default();
    /// cfg.area.target_points_per_cell = 0.5;
    /// assert_eq!(cfg.validate().unwrap_err().setting, Setting::PointsPerCell);
    /// ```
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.vote.validate()?;
        self.align.validate()?;
        let n = self.area.target_points_per_cell;
        check(
            Setting::PointsPerCell,
            n.is_finite() && n >= 1.0,
            "at least 1",
            n,
        )
    }

    /// The paper's voting settings, sharing this configuration's depth cut-off and tolerance.
    pub fn paper_vote(&self) -> VoteConfig {
        VoteConfig {
            min_depth_m: self.vote.min_depth_m,
            depth_tolerance_m: self.vote.depth_tolerance_m,
            ..VoteConfig::paper()
        }
    }
}

/// The real cameras of a render: what a GES tracking export gives, in geodetic terms.
#[derive(Debug, Clone)]
pub struct TrackedCamera {
    /// Camera centre, WGS 84.
    pub position: Geodetic,
    /// Camera-to-ECEF rotation (OpenCV axes).
    pub rotation_ecef: nalgebra::Matrix3<f64>,
    /// Intrinsics at the render size.
    pub intrinsics: Intrinsics,
}

/// A mask that could not be had from the [`MaskSource`].
#[derive(Debug)]
struct MaskLoadError(Box<dyn std::error::Error + Send + Sync>);

impl std::fmt::Display for MaskLoadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl std::error::Error for MaskLoadError {}

/// What can go wrong while measuring.
#[derive(Debug, thiserror::Error)]
pub enum MeasureError {
    /// The three inputs disagree on the number of frames.
    #[error(
        "frame counts disagree: tracking has {tracked}, reconstruction has {reconstructed} poses, \
         masks folder has {masks} masks; all three must come from the same render"
    )]
    FrameCounts {
        /// Frames in the tracking export.
        tracked: usize,
        /// Poses in the reconstruction.
        reconstructed: usize,
        /// Mask files.
        masks: usize,
    },
    /// The reconstruction has no points.
    #[error("the reconstruction's point cloud is empty")]
    EmptyCloud,
    /// Alignment failed.
    #[error("aligning the reconstruction to the tracked cameras")]
    Align(#[from] AlignError),
    /// A mask could not be loaded.
    #[error("mask of frame {frame}")]
    Mask {
        /// Frame index.
        frame: usize,
        /// Why.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// Voting failed on a frame.
    #[error("voting on frame {frame}")]
    Vote {
        /// Frame index.
        frame: usize,
        /// Why.
        #[source]
        source: VoteError,
    },
    /// Every mask is empty: no frame marks any island pixel.
    #[error(
        "no frame's mask marks any island pixel: check the segmentation (prompt, threshold) or \
         the masks folder"
    )]
    NoIslandInMasks,
    /// The masks do not agree with each other through the cloud.
    #[error(transparent)]
    PoorMasks(crate::method::consistency::agreement::PoorMasks),
    /// The ENU origin given lies far from the cameras.
    #[error(
        "the ENU origin lies {distance_km:.1} km from the cameras (their mean position is \
         {:.5}, {:.5}); it must lie within 20 km of the scene, or be left to its default",
        cameras[0],
        cameras[1]
    )]
    OriginFar {
        /// Horizontal distance from the cameras' mean position, kilometres.
        distance_km: f64,
        /// The cameras' mean latitude and longitude, degrees.
        cameras: [f64; 2],
    },
    /// The masks disagree over a band too wide for noise.
    #[error(transparent)]
    WideSplitBand(crate::method::consistency::band::WideSplitBand),
    /// The aligned cloud lies away from where the cameras look.
    #[error(transparent)]
    CloudOffView(crate::method::consistency::placement::CloudOffView),
    /// The masks look inverted (island and sea swapped).
    #[error(transparent)]
    InvertedMasks(#[from] crate::method::consistency::polarity::InvertedMasks),
    /// Every mask is full: every frame marks every pixel as island.
    #[error("every mask marks every pixel as island: the segmenter found no sea; check the masks")]
    AllMasksFull,
    /// An area estimate failed.
    #[error("estimating the area")]
    Area(#[from] AreaError),
    /// Tracking and reconstruction do not fit together.
    #[error(transparent)]
    Inconsistent(#[from] ConsistencyError),
    /// No point of the cloud projects into any frame.
    #[error(
        "no point of the cloud is in view of any aligned camera ({points} points, {frames} \
         frames): the cloud lies far from the cameras or behind them; camera_poses.txt must \
         hold the camera-to-world poses of this very cloud"
    )]
    NotInView {
        /// Points in the cloud.
        points: usize,
        /// Frames.
        frames: usize,
    },
}

/// The tracked cameras in the ENU `frame` (metres, OpenCV axes), intrinsics at the render
/// size.
pub fn enu_cameras(tracked: &[TrackedCamera], frame: &LocalFrame) -> Vec<Camera> {
    tracked
        .iter()
        .map(|t| Camera {
            intrinsics: t.intrinsics,
            pose: Pose {
                rotation: frame.ecef_to_enu_rotation() * t.rotation_ecef,
                centre: frame.geodetic_to_enu(&t.position),
            },
        })
        .collect()
}

/// Wall-clock seconds per stage.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct StageTimings {
    /// Sim(3) fit and its application to cloud and poses.
    pub align_s: f64,
    /// Loading masks and voting.
    pub vote_s: f64,
    /// Both area estimates.
    pub area_s: f64,
}

/// Everything the measurement found.
#[derive(Debug, Clone)]
pub struct Measurement {
    /// The ENU origin used.
    pub origin: Geodetic,
    /// The alignment of reconstruction onto tracked cameras.
    pub alignment: Alignment,
    /// Number of points in the reconstruction.
    pub points_total: usize,
    /// Island flags per point under the configured rule.
    pub island: Vec<bool>,
    /// Island flags per point under the paper's voting (per-pixel z-buffer, votes ≥ 3); the
    /// configured counts classified by votes ≥ 3 when the paper pass is off.
    pub island_paper: Vec<bool>,
    /// Votes and visibility counts per point.
    pub counts: VoteCounts,
    /// Per-frame voting statistics.
    pub frame_stats: Vec<FrameStats>,
    /// The paper's grid estimate on the paper's island points: `area_paper_m2`.
    pub paper: PaperArea,
    /// atoll's robust estimate on atoll's island points: the headline.
    pub robust: RobustArea,
    /// The paper's grid estimate on atoll's island points (isolates the grid effect).
    pub paper_grid_on_robust_votes: Option<PaperArea>,
    /// The aligned cloud, ENU metres.
    pub aligned_cloud: PointCloud,
    /// The aligned reconstruction poses, ENU metres.
    pub aligned_poses: Vec<Pose>,
    /// What the cross-checks of the inputs measured.
    pub consistency: Consistency,
    /// The headline area's interval with every source's share: `area_interval_m2`.
    pub interval: AreaInterval,
    /// What the drift correction did.
    pub drift: DriftReport,
    /// The cameras the votes projected through ([`MeasureConfig::project_with`]), ENU metres,
    /// intrinsics at the tracking's render size.
    pub cameras: Vec<Camera>,
    /// Stage timings.
    pub timings: StageTimings,
}

/// Progress callback: (stage, steps done, steps in all). The stages, in order, are
/// [`Stage::Align`] (one step), [`Stage::Vote`] (one step per frame) and [`Stage::Grid`] (one
/// step).
pub type Progress<'a> = &'a (dyn Fn(Stage, u64, u64) + Sync);

/// Measures the island.
///
/// `tracked` are the real cameras in frame order, `poses` and `cloud` the reconstruction in its
/// own similarity frame (the cloud is taken by value and aligned in place: it becomes
/// `Measurement::aligned_cloud`, so a large cloud is held once), `intrinsics` the reconstruction's own per-frame `[fx, fy, cx, cy]` when
/// it has them (for the field-of-view check), `masks` one per frame. Distances in the result are
/// metres in local ENU at `Measurement::origin` (WGS 84).
///
/// Refuses inputs that do not fit together ([`ConsistencyError`], [`MeasureError::NotInView`]).
pub fn measure(
    tracked: &[TrackedCamera],
    poses: &[Pose],
    intrinsics: Option<&[[f64; 4]]>,
    cloud: PointCloud,
    masks: &dyn MaskSource,
    config: &MeasureConfig,
    progress: Progress<'_>,
) -> Result<Measurement, MeasureError> {
    let (origin, frame, fov_vertical_deg) =
        phases::checked_frame(tracked, poses, intrinsics, &cloud, masks, config)?;
    let mut aligned = phases::align_scene(
        tracked,
        poses,
        cloud,
        &frame,
        fov_vertical_deg,
        config,
        progress,
    )?;
    let voted = phases::vote_scene(&mut aligned, tracked.len(), masks, config, progress)?;
    let areas = phases::estimate_areas(&aligned, &voted, config, progress)?;
    let phases::Aligned {
        real_cameras,
        alignment,
        aligned_poses,
        aligned_cloud,
        consistency,
        drift,
        align_s,
        ..
    } = aligned;
    let phases::Voted {
        counts,
        frame_stats,
        island,
        island_paper,
        vote_s,
    } = voted;
    let phases::Areas {
        paper,
        robust,
        paper_grid_on_robust_votes,
        interval,
        area_s,
    } = areas;
    let cameras: Vec<Camera> = match config.project_with {
        ProjectWith::Reconstruction => real_cameras
            .iter()
            .zip(&aligned_poses)
            .map(|(c, p)| Camera {
                intrinsics: c.intrinsics,
                pose: *p,
            })
            .collect(),
        ProjectWith::Tracking => real_cameras.clone(),
    };

    Ok(Measurement {
        origin,
        alignment,
        points_total: aligned_cloud.len(),
        island,
        island_paper,
        counts,
        frame_stats,
        paper,
        robust,
        paper_grid_on_robust_votes,
        aligned_cloud,
        aligned_poses,
        consistency,
        interval,
        drift,
        cameras,
        timings: StageTimings {
            align_s,
            vote_s,
            area_s,
        },
    })
}

/// The cross-checks of tracking and reconstruction ([`crate::method::consistency`]); failures of the
/// alignment checks are recorded instead of refused when the configuration accepts them.
fn cross_check(
    alignment: &Alignment,
    aligned: &[Pose],
    tracked: &[Pose],
    cfg: &ConsistencyConfig,
) -> Result<Consistency, ConsistencyError> {
    let mut accepted_failures = Vec::new();
    let mut accept = |e: ConsistencyError| {
        if cfg.accept_poor_alignment {
            log::warn!("accepted on request: {e}");
            accepted_failures.push(e.to_string());
            Ok(())
        } else {
            Err(e)
        }
    };
    let centres: Vec<Vector3<f64>> = tracked.iter().map(|p| p.centre).collect();
    let orbit_radius_m = crate::method::consistency::orbit_radius_m(&centres);
    if let Err(e) = check_alignment(
        alignment.rmse_m,
        &alignment.residuals_m,
        &centres,
        cfg.max_rmse_fraction,
    ) {
        accept(e)?;
    }
    let rotations = crate::method::consistency::RotationAngles::measure(aligned, tracked);
    if let Err(e) = rotations.check(cfg) {
        accept(e)?;
    }
    Ok(Consistency {
        orbit_radius_m,
        alignment_rmse_fraction: alignment.rmse_m / orbit_radius_m,
        rotation_deg: rotations.angles_deg,
        rotation_median_deg: rotations.median_deg,
        rotation_max_deg: rotations.worst_deg,
        fov_vertical_deg: None,
        accepted_failures,
        masks: None,
        cloud: None,
        project: None,
        split_band: None,
    })
}

/// Takes the reconstruction's drift out of the aligned cloud ([`crate::method::drift`]): local Sim(3)s
/// from the aligned poses onto the real cameras, applied to each point through the frames that
/// see it.
fn correct_drift(
    positions: &mut [[f32; 3]],
    aligned: &[Pose],
    real: &[Camera],
    cfg: &DriftConfig,
) -> Result<DriftReport, AlignError> {
    let tracked: Vec<Pose> = real.iter().map(|c| c.pose).collect();
    // Outlying poses (an inverted one, one of another reconstruction) are in no local fit and
    // correct no point: through them a point would move by hundreds of metres.
    let before: Vec<f64> = aligned
        .iter()
        .zip(&tracked)
        .map(|(a, t)| (a.centre - t.centre).norm())
        .collect();
    let median_before = {
        let mut b: Vec<f64> = before.iter().copied().filter(|d| d.is_finite()).collect();
        b.sort_by(f64::total_cmp);
        b.get(b.len() / 2).copied().unwrap_or(0.0)
    };
    let left_out: Vec<bool> = (0..aligned.len())
        .map(|i| before[i].is_nan() || before[i] > 10.0 * median_before + 1e-6)
        .collect();
    let frames_left_out: Vec<usize> = (0..left_out.len()).filter(|&i| left_out[i]).collect();
    if !frames_left_out.is_empty() {
        log::warn!(
            "drift correction: frame(s) {frames_left_out:?} left out (their reconstructed poses \
             are outliers)"
        );
    }
    // The viewing distance: cameras to the cloud's centre (a sample of it is enough).
    let step = (positions.len() / 10_000).max(1);
    let (sum, k) = positions
        .iter()
        .step_by(step)
        .fold((Vector3::zeros(), 0usize), |(s, k), p| {
            (
                s + Vector3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2])),
                k + 1,
            )
        });
    let centre = sum / k.max(1) as f64;
    let look_m = tracked
        .iter()
        .map(|p| (p.centre - centre).norm())
        .sum::<f64>()
        / tracked.len().max(1) as f64;
    let sims = local_similarities_without(aligned, &tracked, look_m, cfg.window_frames, &left_out)?;
    let r = residuals(aligned, &tracked, &sims);
    let (points_moved, mean_shift_m, max_shift_m) = if cfg.enabled {
        let kept: Vec<usize> = (0..aligned.len()).filter(|&i| !left_out[i]).collect();
        let cameras: Vec<Camera> = kept
            .iter()
            .map(|&i| Camera {
                intrinsics: real[i].intrinsics,
                pose: aligned[i],
            })
            .collect();
        let kept_sims: Vec<_> = kept.iter().map(|&i| sims[i]).collect();
        correct_points(positions, &cameras, &kept_sims, cfg.max_frames_per_point)
    } else {
        (0, 0.0, 0.0)
    };
    Ok(DriftReport {
        applied: cfg.enabled,
        window_frames: cfg.window_frames,
        frames_left_out,
        residual_before_m: r.before_m,
        residual_after_m: r.after_m,
        rotation_before_deg: r.rotation_before_deg,
        rotation_after_deg: r.rotation_after_deg,
        points_moved,
        mean_shift_m,
        max_shift_m,
    })
}

/// The rule loosened and tightened by `margin`: the vote fraction moved by ± `margin`, or for a
/// votes-only rule one vote fewer and one more.
fn rule_bounds(rule: &VoteRule, margin: f64) -> [VoteRule; 2] {
    match *rule {
        VoteRule::Visibility {
            min_fraction,
            min_votes,
        } => [-margin, margin].map(|d| VoteRule::Visibility {
            min_fraction: (min_fraction + d).clamp(0.0, 1.0),
            min_votes,
        }),
        VoteRule::MinVotes { min_votes } => [
            VoteRule::MinVotes {
                min_votes: min_votes.saturating_sub(1).max(1),
            },
            VoteRule::MinVotes {
                min_votes: min_votes.saturating_add(1),
            },
        ],
    }
}

/// Farthest an ENU origin given by the caller may lie from the cameras' mean position, metres
/// (the Earth's curvature drops the frame's plane 31 m below the sea 20 km out).
const MAX_ORIGIN_DISTANCE_M: f64 = 20_000.0;

/// Mean camera latitude and longitude at height 0: the default ENU origin.
pub fn mean_origin(tracked: &[TrackedCamera]) -> Geodetic {
    // Average unit vectors rather than angles so that the antimeridian is handled.
    let mut sum = Vector3::zeros();
    for t in tracked {
        let (lat, lon) = (
            t.position.latitude_deg.to_radians(),
            t.position.longitude_deg.to_radians(),
        );
        sum += Vector3::new(lat.cos() * lon.cos(), lat.cos() * lon.sin(), lat.sin());
    }
    if sum.norm() == 0.0 {
        return Geodetic {
            latitude_deg: 0.0,
            longitude_deg: 0.0,
            height_m: 0.0,
        };
    }
    let n = sum.normalize();
    Geodetic {
        latitude_deg: n.z.asin().to_degrees(),
        longitude_deg: n.y.atan2(n.x).to_degrees(),
        height_m: 0.0,
    }
}

mod phases;
mod source;

use source::island_extent;
pub use source::MaskSource;

#[cfg(test)]
mod tests;
