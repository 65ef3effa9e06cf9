//! Promptable (SAM-family) segmentation around the models: where to prompt, how frames and
//! points map into the model, which graphs are which family, and the best mask per frame.
//! Pure computation; running the encoder and decoder is [`crate::infer::PromptedSegmenter`]'s
//! job, the folder run [`crate::pipeline::prompted`]'s.
//!
//! The positive prompt of every frame is the projection of the orbit's point of interest: the
//! point where the tracked cameras' optical axes meet sea level ([`crate::method::camera::orbit_centre`]).
//! Google Earth Studio orbits keep it in view, and on an island orbit it is on the island.

mod family;
mod geometry;

pub use family::{detect_family, Detected, Family, Signature, SAM_SIDE};
pub use geometry::{encoder_image, grid_to_mask, GridCover, ImageSpec, Letterbox, IMAGENET};

use crate::method::camera::{orbit_centre, Camera};
use crate::setting::{check, threshold_logit, ConfigError, Setting};
use nalgebra::Vector3;

/// Why prompting is impossible or a setting unusable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PromptError {
    /// A setting is out of range.
    #[error("invalid prompt setting: {0}")]
    Config(#[from] ConfigError),
    /// No tracked camera looks down at sea level.
    #[error(
        "no tracked camera's optical axis meets sea level, so the orbit has no point of \
         interest to prompt at; check that the tracking is this orbit's"
    )]
    NoPointOfInterest,
    /// The point of interest is not in one frame's view.
    #[error(
        "frame {frame}: the orbit's point of interest (ENU {x:.1} m, {y:.1} m) is not in the \
         camera's view; check that the frames are this tracking's, in order"
    )]
    NotInView {
        /// Frame index.
        frame: usize,
        /// ENU east, metres.
        x: f64,
        /// ENU north, metres.
        y: f64,
    },
}

/// How the promptable segmenter is prompted and its masks judged.
///
/// ```
/// use atoll::method::prompt::PromptConfig;
/// let c = PromptConfig::default();
/// assert_eq!((c.min_score, c.border_negatives, c.threshold_logit), (0.5, false, 0.0));
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct PromptConfig {
    /// A frame whose best mask scores below this predicted IoU is flagged and warned about.
    pub min_score: f32,
    /// Add negative points near the frame's four corners (sea in an island orbit).
    pub border_negatives: bool,
    /// Island where the mask logit exceeds this.
    pub threshold_logit: f32,
}

impl Default for PromptConfig {
    fn default() -> Self {
        PromptConfig {
            min_score: 0.5,
            border_negatives: false,
            threshold_logit: 0.0,
        }
    }
}

impl PromptConfig {
    /// Checks every value; the error names the setting.
    ///
    /// ```
    /// use atoll::method::prompt::PromptConfig;
    /// use atoll::setting::Setting;
    /// let cfg = PromptConfig { min_score: 1.5, ..PromptConfig::default() };
    /// assert_eq!(cfg.validate().unwrap_err().setting, Setting::PromptMinScore);
    /// ```
    pub fn validate(&self) -> Result<(), ConfigError> {
        check(
            Setting::PromptMinScore,
            (0.0..=1.0).contains(&self.min_score),
            "between 0 and 1",
            self.min_score,
        )?;
        threshold_logit(self.threshold_logit)
    }
}

/// One frame's prompt: points in frame pixels (continuous, pixel centres at +0.5) and labels
/// (1 positive, 0 negative).
#[derive(Debug, Clone, PartialEq)]
pub struct FramePrompt {
    /// The positive point: the point of interest's projection.
    pub positive: [f64; 2],
    /// Negative points, if any.
    pub negatives: Vec<[f64; 2]>,
}

impl FramePrompt {
    /// All points, the positive first, and their labels.
    pub fn points(&self) -> (Vec<[f64; 2]>, Vec<f32>) {
        let mut points = vec![self.positive];
        points.extend(&self.negatives);
        let mut labels = vec![1.0];
        labels.extend(self.negatives.iter().map(|_| 0.0));
        (points, labels)
    }
}

/// Where a camera sees an ENU point, in continuous pixels of a `width × height` frame (the
/// camera's intrinsics rescaled to it); `None` behind the camera or outside the frame.
pub fn project_continuous(
    camera: &Camera,
    point: &Vector3<f64>,
    width: u32,
    height: u32,
) -> Option<[f64; 2]> {
    let c = camera.pose.world_to_camera(point);
    if c.z <= 0.0 {
        return None;
    }
    let k = camera.intrinsics.scaled_to(width, height);
    let (u, v) = (k.fx * c.x / c.z + k.cx, k.fy * c.y / c.z + k.cy);
    (u >= 0.0 && v >= 0.0 && u < f64::from(width) && v < f64::from(height)).then_some([u, v])
}

/// The orbit's point of interest at sea level `sea_z_m` and every frame's prompt at it, for
/// frames of `width × height` pixels.
///
/// ```
/// use atoll::method::camera::{Camera, Intrinsics, Pose};
/// use atoll::method::prompt::{frame_prompts, PromptConfig};
/// use nalgebra::{Matrix3, Vector3};
/// // Four cameras 400 m out and 300 m up, looking at (50, 0, 0).
/// let target = Vector3::new(50.0, 0.0, 0.0);
/// let cams: Vec<Camera> = (0..4).map(|k| {
///     let a = k as f64 * std::f64::consts::FRAC_PI_2;
///     let centre = target + Vector3::new(400.0 * a.cos(), 400.0 * a.sin(), 300.0);
///     let f = (target - centre).normalize();
///     let r = f.cross(&Vector3::z()).normalize();
///     Camera { intrinsics: Intrinsics::from_vertical_fov(40.0, 640, 360),
///              pose: Pose { rotation: Matrix3::from_columns(&[r, f.cross(&r), f]), centre } }
/// }).collect();
/// let (poi, prompts) = frame_prompts(&cams, 0.0, 320, 180, &PromptConfig::default()).unwrap();
/// assert!((poi[0] - 50.0).abs() < 1e-6);
/// let p = prompts[0].positive; // the frame centre, in 320×180 pixels
/// assert!((p[0] - 160.0).abs() < 1e-6 && (p[1] - 90.0).abs() < 1e-6);
/// ```
pub fn frame_prompts(
    cameras: &[Camera],
    sea_z_m: f64,
    width: u32,
    height: u32,
    cfg: &PromptConfig,
) -> Result<([f64; 2], Vec<FramePrompt>), PromptError> {
    let poi = orbit_centre(cameras, sea_z_m).ok_or(PromptError::NoPointOfInterest)?;
    let point = Vector3::new(poi[0], poi[1], sea_z_m);
    let prompts = cameras
        .iter()
        .enumerate()
        .map(|(i, cam)| {
            let positive =
                project_continuous(cam, &point, width, height).ok_or(PromptError::NotInView {
                    frame: i,
                    x: poi[0],
                    y: poi[1],
                })?;
            let negatives = if cfg.border_negatives {
                border_points(width, height)
            } else {
                Vec::new()
            };
            Ok(FramePrompt {
                positive,
                negatives,
            })
        })
        .collect::<Result<_, PromptError>>()?;
    Ok((poi, prompts))
}

/// Four points 3 % of the frame in from its corners, where an island orbit sees sea.
///
/// ```
/// let p = atoll::method::prompt::border_points(200, 100);
/// assert_eq!(p[0], [6.0, 3.0]);
/// assert_eq!(p[3], [194.0, 97.0]);
/// ```
pub fn border_points(width: u32, height: u32) -> Vec<[f64; 2]> {
    let (w, h) = (f64::from(width), f64::from(height));
    let (dx, dy) = (0.03 * w, 0.03 * h);
    vec![[dx, dy], [w - dx, dy], [dx, h - dy], [w - dx, h - dy]]
}

/// The index and score of the best-scored candidate mask; `None` without a finite score.
///
/// ```
/// assert_eq!(atoll::method::prompt::best_candidate(&[0.2, 0.9, f32::NAN, 0.5]), Some((1, 0.9)));
/// assert_eq!(atoll::method::prompt::best_candidate(&[]), None);
/// ```
pub fn best_candidate(scores: &[f32]) -> Option<(usize, f32)> {
    scores
        .iter()
        .copied()
        .enumerate()
        .filter(|(_, s)| s.is_finite())
        .max_by(|a, b| a.1.total_cmp(&b.1))
}
