//! From merged pointmaps to the saved cloud (Pi-Long's confidence filter and random thinning),
//! and pinhole intrinsics recovered from a frame's pointmap and pose.

use super::{ChunkPrediction, MergeError};
use crate::method::camera::Pose;
use crate::method::cloud::PointCloud;
use crate::setting::{check, non_negative, ConfigError, Setting};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::ops::Range;

/// The confidence of a logit: `1 / (1 + e^(−x))`, in [0, 1].
///
/// ```
/// assert_eq!(atoll::method::reconstruct::sigmoid(0.0), 0.5);
/// ```
pub fn sigmoid(logit: f32) -> f32 {
    1.0 / (1.0 + (-logit).exp())
}

/// Which points of the pointmaps are saved.
///
/// ```
/// use atoll::method::reconstruct::CloudConfig;
/// let c = CloudConfig::default();
/// assert_eq!((c.conf_filter_factor, c.sample_ratio), (0.75, 0.015)); // Pi-Long's
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct CloudConfig {
    /// Points whose confidence (sigmoid of the logit) is below this factor times the chunk's
    /// mean confidence are dropped; 0 keeps every point.
    pub conf_filter_factor: f64,
    /// Fraction of the remaining points kept at random, in (0, 1].
    pub sample_ratio: f64,
    /// Seed of the thinning (each chunk draws from its own stream).
    pub seed: u64,
}

impl Default for CloudConfig {
    fn default() -> Self {
        CloudConfig {
            conf_filter_factor: 0.75,
            sample_ratio: 0.015,
            seed: 1,
        }
    }
}

impl CloudConfig {
    /// Checks every value; the error names the setting.
    ///
    /// ```
    /// use atoll::method::reconstruct::CloudConfig;
    /// use atoll::setting::Setting;
    /// let cfg = CloudConfig { sample_ratio: 0.0, ..CloudConfig::default() };
    /// assert_eq!(cfg.validate().unwrap_err().setting, Setting::SampleRatio);
    /// ```
    pub fn validate(&self) -> Result<(), ConfigError> {
        non_negative(Setting::ConfFilter, self.conf_filter_factor)?;
        check(
            Setting::SampleRatio,
            self.sample_ratio > 0.0 && self.sample_ratio <= 1.0,
            "in (0, 1]",
            self.sample_ratio,
        )
    }
}

/// The saved points of chunk number `chunk_index` for its frames `local` (indices into the
/// chunk): points with a finite position whose confidence passes the filter (the threshold is
/// taken over the whole chunk), then thinned at random. `colors`, when given, has one colour per
/// pointmap pixel (same layout as `chunk.points`). Deterministic for a given seed and chunk.
///
/// ```
/// use atoll::method::camera::Pose;
/// use atoll::method::reconstruct::{select_points, ChunkPrediction, CloudConfig};
/// let chunk = ChunkPrediction {
///     width: 2, height: 1,
///     points: vec![[0.0, 0.0, 1.0], [1.0, 0.0, 1.0]],
///     conf_logits: vec![4.0, -4.0], // confident, then not
///     poses: vec![Pose::from_matrix(&nalgebra::Matrix4::identity())],
/// };
/// let cfg = CloudConfig { sample_ratio: 1.0, ..CloudConfig::default() };
/// let cloud = select_points(&chunk, 0..1, None, &cfg, 0).unwrap();
/// assert_eq!(cloud.positions, vec![[0.0, 0.0, 1.0]]);
/// ```
pub fn select_points(
    chunk: &ChunkPrediction,
    local: Range<usize>,
    colors: Option<&[[u8; 3]]>,
    config: &CloudConfig,
    chunk_index: usize,
) -> Result<PointCloud, MergeError> {
    config.validate()?;
    chunk.check()?;
    if let Some(c) = colors {
        if c.len() != chunk.points.len() {
            return Err(MergeError::BadPrediction {
                what: "colours",
                found: c.len(),
                expected: chunk.points.len(),
            });
        }
    }
    let px = chunk.pixels();
    let range = local.start.min(chunk.frames()) * px..local.end.min(chunk.frames()) * px;
    let conf: Vec<f32> = chunk.conf_logits.iter().map(|&c| sigmoid(c)).collect();
    let mean = if conf.is_empty() {
        0.0
    } else {
        conf.iter().map(|&c| f64::from(c)).sum::<f64>() / conf.len() as f64
    };
    let threshold = config.conf_filter_factor * mean;
    let stream = config.seed ^ (chunk_index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    let mut rng = ChaCha8Rng::seed_from_u64(stream);
    let mut cloud = PointCloud {
        positions: Vec::new(),
        colors: colors.map(|_| Vec::new()),
    };
    for i in range {
        let (Some(p), Some(&c)) = (chunk.points.get(i), conf.get(i)) else {
            continue;
        };
        if !p.iter().all(|v| v.is_finite()) || f64::from(c) < threshold {
            continue;
        }
        if config.sample_ratio < 1.0 && rng.gen::<f64>() >= config.sample_ratio {
            continue;
        }
        cloud.positions.push(*p);
        if let (Some(out), Some(all)) = (cloud.colors.as_mut(), colors) {
            out.push(all.get(i).copied().unwrap_or([0, 0, 0]));
        }
    }
    Ok(cloud)
}

/// Pinhole intrinsics `[fx, fy, cx, cy]` (pixels at the pointmap's size, pixel centres at
/// `i + 0.5`) that best reproject one frame's world points through its camera-to-world pose:
/// two confidence-weighted line fits, `u = fx·x/z + cx` and `v = fy·y/z + cy`, on the points in
/// front of the camera. `None` when fewer than 3 such points or a degenerate spread.
///
/// ```
/// use atoll::method::camera::Pose;
/// use atoll::method::reconstruct::estimate_intrinsics;
/// // A 4×3 pointmap of a camera at the origin looking down +z with f = 2 px, centre (2, 1.5).
/// let mut pts = Vec::new();
/// for v in 0..3 { for u in 0..4 {
///     let z = 5.0 + u as f64;
///     pts.push([((u as f64 + 0.5 - 2.0) / 2.0 * z) as f32, ((v as f64 + 0.5 - 1.5) / 2.0 * z) as f32, z as f32]);
/// } }
/// let pose = Pose::from_matrix(&nalgebra::Matrix4::identity());
/// let k = estimate_intrinsics(&pts, &[1.0; 12], &pose, 4, 3).unwrap();
/// assert!((k[0] - 2.0).abs() < 1e-5 && (k[3] - 1.5).abs() < 1e-5); // pixels
/// ```
pub fn estimate_intrinsics(
    points: &[[f32; 3]],
    conf_logits: &[f32],
    pose: &Pose,
    width: usize,
    height: usize,
) -> Option<[f64; 4]> {
    let (mut sx, mut sy) = (LineFit::default(), LineFit::default());
    for (i, (p, &c)) in points
        .iter()
        .zip(conf_logits)
        .enumerate()
        .take(width * height)
    {
        let world = Vector3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
        let cam = pose.world_to_camera(&world);
        if cam.z.is_nan() || cam.z <= 0.0 || !cam.iter().all(|v| v.is_finite()) {
            continue;
        }
        let w = f64::from(sigmoid(c));
        let u = (i % width) as f64 + 0.5;
        let v = (i / width) as f64 + 0.5;
        sx.add(cam.x / cam.z, u, w);
        sy.add(cam.y / cam.z, v, w);
    }
    let (fx, cx) = sx.solve()?;
    let (fy, cy) = sy.solve()?;
    (fx > 0.0 && fy > 0.0).then_some([fx, fy, cx, cy])
}

/// Weighted least squares `y = a·x + b`.
#[derive(Debug, Default)]
struct LineFit {
    n: usize,
    w: f64,
    x: f64,
    y: f64,
    xx: f64,
    xy: f64,
}

impl LineFit {
    fn add(&mut self, x: f64, y: f64, w: f64) {
        if w > 0.0 && w.is_finite() {
            self.n += 1;
            self.w += w;
            self.x += w * x;
            self.y += w * y;
            self.xx += w * x * x;
            self.xy += w * x * y;
        }
    }

    fn solve(&self) -> Option<(f64, f64)> {
        if self.n < 3 {
            return None;
        }
        let mx = self.x / self.w;
        let my = self.y / self.w;
        let var = self.xx / self.w - mx * mx;
        if var.is_nan() || var <= 1e-15 {
            return None;
        }
        let a = (self.xy / self.w - mx * my) / var;
        let b = my - a * mx;
        (a.is_finite() && b.is_finite()).then_some((a, b))
    }
}
