//! Chunked reconstruction, Pi-Long style: plan overlapping chunks of frames, merge each chunk's
//! pointmaps into the first chunk's similarity frame by a confidence-weighted Sim(3) fitted on
//! the overlapping frames' points with an IRLS Huber refinement, then filter and thin the cloud.
//!
//! Pure computation: the model's outputs come in as [`ChunkPrediction`]s (running the model is
//! [`crate::infer`]'s job, files are `atoll reconstruct`'s). Lengths are in the reconstruction's
//! own arbitrary units; pixels are at the model's input size.

use crate::method::align::Sim3;
use crate::method::camera::Pose;
use crate::setting::{check, non_negative, positive, ConfigError, Setting};
use nalgebra::Vector3;
use std::ops::Range;

mod cloud;
mod fit;
#[cfg(test)]
mod tests;
mod vggt;

pub use cloud::{estimate_intrinsics, select_points, sigmoid, CloudConfig};
pub use fit::{fit_sim3_huber, weighted_umeyama, FitReport};
pub use vggt::{
    decode_pose_encoding, encode_pose, unproject_depth, vggt_conf_logit, DecodedCamera,
    POSE_ENCODING_LEN,
};

/// Why chunks could not be planned or merged.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MergeError {
    /// A setting is out of range.
    #[error("invalid reconstruction setting: {0}")]
    Config(#[from] ConfigError),
    /// Too few usable correspondences between two chunks.
    #[error(
        "only {found} overlapping points with positive confidence between two chunks (at least \
         3 needed); increase the chunks' overlap or check the model's confidence output"
    )]
    TooFewCorrespondences {
        /// Usable correspondences found.
        found: usize,
    },
    /// The overlapping points do not determine a similarity.
    #[error(
        "the overlapping frames' points are degenerate (coincident or collinear), so the \
         chunk-to-chunk similarity is undetermined; increase the chunks' overlap"
    )]
    Degenerate,
    /// Two consecutive chunks share no frame.
    #[error("chunk of frames {next:?} does not overlap the previous chunk {previous:?}")]
    NoOverlap {
        /// The previous chunk's frames.
        previous: Range<usize>,
        /// The new chunk's frames.
        next: Range<usize>,
    },
    /// A prediction's arrays disagree with its frame count and size.
    #[error("a chunk prediction holds {found} {what}, expected {expected}")]
    BadPrediction {
        /// What was counted.
        what: &'static str,
        /// Found.
        found: usize,
        /// Expected.
        expected: usize,
    },
}

/// How chunks are cut and merged.
///
/// ```
/// use atoll::method::reconstruct::MergeConfig;
/// let c = MergeConfig::default();
/// assert_eq!((c.chunk_frames, c.overlap_frames), (60, 30)); // Pi-Long's defaults
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct MergeConfig {
    /// Frames per chunk (one model run).
    pub chunk_frames: usize,
    /// Frames shared by consecutive chunks.
    pub overlap_frames: usize,
    /// Huber threshold as a fraction of the overlap points' RMS spread (unitless).
    pub huber_threshold_frac: f64,
    /// IRLS iterations after the first weighted fit.
    pub irls_iterations: usize,
    /// IRLS stops early when the fit moves less than this fraction of the spread.
    pub convergence_frac: f64,
}

impl Default for MergeConfig {
    fn default() -> Self {
        MergeConfig {
            chunk_frames: 60,
            overlap_frames: 30,
            huber_threshold_frac: 0.02,
            irls_iterations: 10,
            convergence_frac: 1e-9,
        }
    }
}

impl MergeConfig {
    /// Checks every value; the error names the setting.
    ///
    /// ```
    /// use atoll::method::reconstruct::MergeConfig;
    /// use atoll::setting::Setting;
    /// let cfg = MergeConfig { overlap_frames: 60, ..MergeConfig::default() };
    /// assert_eq!(cfg.validate().unwrap_err().setting, Setting::OverlapFrames);
    /// ```
    pub fn validate(&self) -> Result<(), ConfigError> {
        check(
            Setting::ChunkFrames,
            self.chunk_frames >= 2,
            "at least 2 frames",
            self.chunk_frames,
        )?;
        check(
            Setting::OverlapFrames,
            self.overlap_frames >= 1 && self.overlap_frames < self.chunk_frames,
            "between 1 frame and the chunk's frames less one",
            self.overlap_frames,
        )?;
        positive(Setting::HuberThreshold, Some(self.huber_threshold_frac))?;
        non_negative(Setting::Convergence, self.convergence_frac)
    }
}

/// One chunk of the plan.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChunkPlan {
    /// Frames the model sees together.
    pub frames: Range<usize>,
    /// Frames whose poses and points this chunk contributes: each frame belongs to exactly one
    /// chunk, the overlaps being split in the middle.
    pub owned: Range<usize>,
}

/// Pi-Long's chunk plan for `frames` frames: chunks start every `chunk − overlap` frames, the
/// last one ends at the last frame, and every chunk but the first shares `overlap` frames with
/// the one before (the last may be shorter than `chunk`, never shorter than `overlap + 1`).
///
/// ```
/// use atoll::method::reconstruct::{plan_chunks, MergeConfig};
/// let cfg = MergeConfig { chunk_frames: 60, overlap_frames: 30, ..MergeConfig::default() };
/// let plan = plan_chunks(150, &cfg).unwrap();
/// let frames: Vec<_> = plan.iter().map(|c| c.frames.clone()).collect();
/// assert_eq!(frames, vec![0..60, 30..90, 60..120, 90..150]);
/// assert_eq!(plan[1].owned, 45..75);
/// ```
pub fn plan_chunks(frames: usize, config: &MergeConfig) -> Result<Vec<ChunkPlan>, MergeError> {
    config.validate()?;
    if frames == 0 {
        return Ok(Vec::new());
    }
    let (chunk, overlap) = (config.chunk_frames, config.overlap_frames);
    if frames <= chunk {
        return Ok(vec![ChunkPlan {
            frames: 0..frames,
            owned: 0..frames,
        }]);
    }
    let step = chunk - overlap;
    let count = (frames - overlap).div_ceil(step);
    let ranges: Vec<Range<usize>> = (0..count)
        .map(|k| k * step..(k * step + chunk).min(frames))
        .collect();
    let mut plan = Vec::with_capacity(count);
    for (k, r) in ranges.iter().enumerate() {
        let start = match k {
            0 => 0,
            _ => r.start + overlap / 2,
        };
        let end = ranges
            .get(k + 1)
            .map_or(frames, |next| next.start + overlap / 2);
        plan.push(ChunkPlan {
            frames: r.clone(),
            owned: start..end,
        });
    }
    Ok(plan)
}

/// Pi3's patch size: model input sides are multiples of this many pixels.
pub const PATCH_PX: usize = 14;

/// The model input size for frames of `width × height` pixels at `model_width` pixels wide
/// (rounded down to a multiple of 14, at least 14): the height keeps the aspect ratio, rounded
/// to the nearest multiple of 14 (at least 14). Pi-Long's 1920×1080 at 504 gives 504×280.
///
/// ```
/// use atoll::method::reconstruct::model_input_size;
/// assert_eq!(model_input_size(1920, 1080, 504), (504, 280)); // pixels
/// assert_eq!(model_input_size(224, 112, 56), (56, 28));
/// ```
pub fn model_input_size(width: u32, height: u32, model_width: usize) -> (usize, usize) {
    let w = (model_width / PATCH_PX).max(1) * PATCH_PX;
    let h = if width == 0 {
        w as f64
    } else {
        w as f64 * f64::from(height) / f64::from(width)
    };
    let h = ((h / PATCH_PX as f64).round() as usize).max(1) * PATCH_PX;
    (w, h)
}

/// A model's output for one chunk: frame-major pointmaps at the model's input size.
#[derive(Debug, Clone, PartialEq)]
pub struct ChunkPrediction {
    /// Pointmap width, pixels.
    pub width: usize,
    /// Pointmap height, pixels.
    pub height: usize,
    /// World points, `frames × height × width`, row-major per frame.
    pub points: Vec<[f32; 3]>,
    /// Confidence logits, same layout (apply [`sigmoid`]).
    pub conf_logits: Vec<f32>,
    /// Camera-to-world pose per frame (OpenCV axes), same frame as `points`.
    pub poses: Vec<Pose>,
}

impl ChunkPrediction {
    /// Frames in the chunk.
    pub fn frames(&self) -> usize {
        self.poses.len()
    }

    /// Pixels per frame.
    pub fn pixels(&self) -> usize {
        self.width * self.height
    }

    /// Checks that the arrays agree with the frame count and size.
    pub fn check(&self) -> Result<(), MergeError> {
        let expected = self.frames() * self.pixels();
        for (what, found) in [
            ("points", self.points.len()),
            ("confidence values", self.conf_logits.len()),
        ] {
            if found != expected {
                return Err(MergeError::BadPrediction {
                    what,
                    found,
                    expected,
                });
            }
        }
        Ok(())
    }

    /// Moves points and poses by `sim`.
    pub fn transform(&mut self, sim: &Sim3) {
        sim.apply_f32_in_place(&mut self.points);
        for p in &mut self.poses {
            *p = sim.apply_pose(p);
        }
    }
}

/// What merging one chunk did.
#[derive(Debug, Clone, PartialEq)]
pub struct MergeStep {
    /// The chunk's frames.
    pub frames: Range<usize>,
    /// Chunk frame → merged frame (identity for the first chunk).
    pub sim3: Sim3,
    /// The robust fit, for every chunk but the first.
    pub fit: Option<FitReport>,
}

/// The tail of the last merged chunk, kept to fit the next one.
#[derive(Debug, Clone)]
struct Tail {
    frames: Range<usize>,
    points: Vec<[f32; 3]>,
    conf: Vec<f32>,
}

/// Merges chunks one after the other into the first chunk's frame, keeping only the previous
/// chunk's overlap frames in memory.
///
/// ```
/// use atoll::method::align::Sim3;
/// use atoll::method::camera::Pose;
/// use atoll::method::reconstruct::{ChunkMerger, ChunkPrediction, MergeConfig};
/// // Two 2-frame chunks of a 2×2 pointmap sharing frame 1; the second is at half scale.
/// let pts = |s: f32| (0..8).map(|i| [s * i as f32, s * (i * i % 5) as f32, s * (i % 3) as f32]).collect();
/// let chunk = |s: f32| ChunkPrediction {
///     width: 2, height: 2, points: pts(s), conf_logits: vec![3.0; 8],
///     poses: vec![Pose::from_matrix(&nalgebra::Matrix4::identity()); 2],
/// };
/// let mut merger = ChunkMerger::new(MergeConfig { chunk_frames: 2, overlap_frames: 1, ..Default::default() }).unwrap();
/// merger.push(0..2, &mut chunk(1.0)).unwrap();
/// let mut second = chunk(0.5);
/// // Shift so that its frame 0 holds the first chunk's frame 1 points.
/// for i in 0..4 { second.points[i] = [0.5 * (i + 4) as f32, 0.5 * ((i + 4) * (i + 4) % 5) as f32, 0.5 * ((i + 4) % 3) as f32]; }
/// let step = merger.push(1..3, &mut second).unwrap();
/// assert!((step.sim3.scale - 2.0).abs() < 1e-5);
/// ```
#[derive(Debug, Clone)]
pub struct ChunkMerger {
    config: MergeConfig,
    tail: Option<Tail>,
}

impl ChunkMerger {
    /// A merger with nothing merged yet.
    pub fn new(config: MergeConfig) -> Result<ChunkMerger, MergeError> {
        config.validate()?;
        Ok(ChunkMerger { config, tail: None })
    }

    /// Merges the next chunk (frames `frames`, in order): fits its frame onto the merged frame
    /// on the frames it shares with the previous chunk and moves `chunk` there in place.
    pub fn push(
        &mut self,
        frames: Range<usize>,
        chunk: &mut ChunkPrediction,
    ) -> Result<MergeStep, MergeError> {
        chunk.check()?;
        if chunk.frames() != frames.len() {
            return Err(MergeError::BadPrediction {
                what: "poses",
                found: chunk.frames(),
                expected: frames.len(),
            });
        }
        let px = chunk.pixels();
        let (sim3, fit) = match &self.tail {
            None => (Sim3::identity(), None),
            Some(tail) => {
                let shared = frames.start.max(tail.frames.start)..frames.end.min(tail.frames.end);
                if shared.is_empty() || tail.points.len() != tail.frames.len() * px {
                    return Err(MergeError::NoOverlap {
                        previous: tail.frames.clone(),
                        next: frames.clone(),
                    });
                }
                let a = (shared.start - frames.start) * px..(shared.end - frames.start) * px;
                let b =
                    (shared.start - tail.frames.start) * px..(shared.end - tail.frames.start) * px;
                let src = to_f64(&chunk.points[a.clone()]);
                let dst = to_f64(&tail.points[b.clone()]);
                let weights: Vec<f64> = chunk.conf_logits[a]
                    .iter()
                    .zip(&tail.conf[b])
                    .map(|(&c1, &c2)| (f64::from(sigmoid(c1)) * f64::from(sigmoid(c2))).sqrt())
                    .collect();
                let report = fit_sim3_huber(&src, &dst, &weights, &self.config)?;
                (report.sim3, Some(report))
            }
        };
        chunk.transform(&sim3);
        let keep = self.config.overlap_frames.min(frames.len());
        let tail_frames = frames.end - keep..frames.end;
        let from = (tail_frames.start - frames.start) * px;
        self.tail = Some(Tail {
            frames: tail_frames,
            points: chunk.points[from..].to_vec(),
            conf: chunk.conf_logits[from..].to_vec(),
        });
        Ok(MergeStep { frames, sim3, fit })
    }
}

fn to_f64(points: &[[f32; 3]]) -> Vec<Vector3<f64>> {
    points
        .iter()
        .map(|p| Vector3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2])))
        .collect()
}
