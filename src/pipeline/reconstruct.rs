//! `atoll reconstruct` as one library call: a Pi3-style or VGGT ONNX model run on overlapping chunks of
//! frames, the chunks merged into one similarity frame ([`crate::method::reconstruct`]), written as the
//! Pi-Long folder that [`super::measure_scene`] reads.

use crate::infer::{InferError, ModelKind, Reconstructor, SessionConfig};
use crate::io::frames::{frames_size, list_frames, read_frame, to_tensor, FrameError, FrameTensor};
use crate::io::output::{OutputError, StagedOutput};
use crate::io::pilong::{write_reconstruction, Reconstruction};
use crate::io::ply::write_ply;
use crate::io::report::{ChunkRecord, InferenceRecord};
use crate::method::camera::Pose;
use crate::method::cloud::PointCloud;
use crate::method::reconstruct::{
    estimate_intrinsics, model_input_size, plan_chunks, select_points, ChunkMerger, ChunkPlan,
    ChunkPrediction, CloudConfig, MergeConfig, MergeError, MergeStep,
};
use crate::pipeline::{commit_model_run, ModelRun};
use crate::setting::{check, ConfigError, Setting};
use std::ops::Range;
use std::path::Path;
use std::time::Instant;

/// Tuning of [`reconstruct_folder`].
#[derive(Debug, Clone)]
pub struct ReconstructRunConfig {
    /// Chunk plan and merging.
    pub merge: MergeConfig,
    /// Confidence filter and thinning of each chunk's points.
    pub cloud: CloudConfig,
    /// Model input width in pixels, a multiple of 14 (the height keeps the frames' aspect
    /// ratio); ignored when the model has a fixed size.
    pub model_width: usize,
    /// Where and how the model runs.
    pub session: SessionConfig,
    /// Also write each chunk's own cloud as `pcd/{i}_pcd.ply`.
    pub chunk_clouds: bool,
    /// The model's kind; `None` tells it from the graph's outputs.
    pub model_kind: Option<ModelKind>,
}

impl Default for ReconstructRunConfig {
    /// Pi-Long's chunks, confidence filter and thinning, a 504 px wide model input, the CPU.
    fn default() -> Self {
        ReconstructRunConfig {
            merge: MergeConfig::default(),
            cloud: CloudConfig::default(),
            model_width: DEFAULT_MODEL_WIDTH,
            session: SessionConfig::default(),
            chunk_clouds: false,
            model_kind: None,
        }
    }
}

impl ReconstructRunConfig {
    /// Checks the model width, the chunk plan, the cloud filter and the session's settings.
    ///
    /// ```
    /// use atoll::pipeline::reconstruct::ReconstructRunConfig;
    /// let cfg = ReconstructRunConfig { model_width: 500, ..ReconstructRunConfig::default() };
    /// assert!(cfg.validate().is_err());
    /// ```
    pub fn validate(&self) -> Result<(), ConfigError> {
        let w = self.model_width;
        check(
            Setting::ModelWidth,
            (14..=8190).contains(&w) && w % 14 == 0,
            "a multiple of 14 pixels between 14 and 8190",
            w,
        )?;
        self.merge.validate()?;
        self.cloud.validate()?;
        self.session.validate()
    }
}

/// The model input width Pi3 is run at by default, pixels.
pub const DEFAULT_MODEL_WIDTH: usize = 504;

/// Why a reconstruction failed.
#[derive(Debug, thiserror::Error)]
pub enum ReconstructRunError {
    /// A setting is out of range.
    #[error(transparent)]
    Config(#[from] crate::setting::ConfigError),
    /// A frame could not be listed or read (the error names it).
    #[error(transparent)]
    Frames(#[from] FrameError),
    /// The model could not be loaded or run.
    #[error(transparent)]
    Infer(#[from] InferError),
    /// The chunk plan or a chunk's points are unusable.
    #[error(transparent)]
    Merge(#[from] MergeError),
    /// A chunk could not be merged into the previous ones.
    #[error("merging the chunk of frames {frames:?}")]
    MergeChunk {
        /// The chunk's frames.
        frames: Range<usize>,
        /// Why.
        #[source]
        source: MergeError,
    },
    /// The Pi-Long folder could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// Reconstructs `frames` with `model_path` into the Pi-Long folder `out` (written whole or not
/// at all); returns the inference record also written there as `inference.json`. `progress`
/// gets (chunks done, chunks in all).
pub fn reconstruct_folder(
    frames: &Path,
    model_path: &Path,
    out: &Path,
    cfg: &ReconstructRunConfig,
    progress: &dyn Fn(u64, u64),
) -> Result<InferenceRecord, ReconstructRunError> {
    cfg.validate()?;
    let paths = list_frames(frames)?;
    let (fw, fh) = frames_size(&paths)?;
    let mut model = Reconstructor::load(model_path, &cfg.session, cfg.model_kind)?;
    let (mw, mh) = model
        .fixed_size()
        .unwrap_or_else(|| model_input_size(fw, fh, cfg.model_width));
    let plan = plan_chunks(paths.len(), &cfg.merge)?;
    check_fixed_frames(&model, &plan, paths.len(), &cfg.merge)?;
    log::info!(
        "{} frames of {fw}×{fh} at {mw}×{mh} in {} chunks with a {} model, ONNX Runtime {} ({}) \
         on {}",
        paths.len(),
        plan.len(),
        model.kind().name(),
        model.model().runtime().version,
        model.model().runtime().path.display(),
        cfg.session.device.name()
    );
    // Every file is staged and lands only when all are written.
    let mut output = StagedOutput::create(out)?;
    let mut merger = ChunkMerger::new(cfg.merge.clone())?;
    let mut kept = Kept::with_capacity(paths.len(), plan.len());
    let mut model_s = 0.0;
    progress(0, plan.len() as u64);
    for (k, c) in plan.iter().enumerate() {
        let (input, colors) = chunk_input(&paths[c.frames.clone()], mw, mh)?;
        let t = Instant::now();
        let out = model.predict(input, c.frames.len(), mw, mh)?;
        let (mut pred, model_k) = (out.prediction, out.intrinsics);
        model_s += t.elapsed().as_secs_f64();
        let step = merger.push(c.frames.clone(), &mut pred).map_err(|source| {
            ReconstructRunError::MergeChunk {
                frames: c.frames.clone(),
                source,
            }
        })?;
        let local = c.owned.start - c.frames.start..c.owned.end - c.frames.start;
        kept.cameras(&pred, local.clone(), model_k.as_deref(), (mw, mh));
        let part = select_points(&pred, local, Some(&colors), &cfg.cloud, k)?;
        kept.points(part);
        if cfg.chunk_clouds {
            let whole = select_points(&pred, 0..pred.frames(), Some(&colors), &cfg.cloud, k)?;
            output.write(&format!("pcd/{k}_pcd.ply"), |w| write_ply(w, &whole))?;
        }
        kept.chunks.push(chunk_record(k, c, &step));
        progress(k as u64 + 1, plan.len() as u64);
    }
    let chunks = std::mem::take(&mut kept.chunks);
    write_reconstruction(&mut output, &kept.into_reconstruction())?;
    let run = ModelRun {
        stage: "reconstruct",
        model: model_path,
        device: cfg.session.device.name(),
        onnxruntime: model.model().runtime().version.clone(),
        frames: paths.len() as u64,
        runs: plan.len() as u64,
        input_size: (mw, mh),
        model_s,
        model_kind: Some(model.kind().name()),
    };
    Ok(commit_model_run(output, run, Some(chunks), None)?)
}

/// Refuses a chunk plan a graph with a fixed frame count cannot run.
fn check_fixed_frames(
    model: &Reconstructor,
    plan: &[ChunkPlan],
    frames: usize,
    merge: &MergeConfig,
) -> Result<(), ReconstructRunError> {
    match model.fixed_frames() {
        Some(n) if plan.iter().any(|c| c.frames.len() != n) => Err(model
            .model()
            .signature_error(format!(
                "the model takes exactly {n} frames per run, which this chunk plan of {frames} \
                 frames (chunks of {}, overlapping by {}) does not give; export the model \
                 with a dynamic frame axis",
                merge.chunk_frames, merge.overlap_frames
            ))
            .into()),
        _ => Ok(()),
    }
}

/// One chunk's frames as the model's input (frames × 3 × h × w) and their colours per pixel.
fn chunk_input(
    paths: &[std::path::PathBuf],
    mw: usize,
    mh: usize,
) -> Result<(Vec<f32>, Vec<[u8; 3]>), ReconstructRunError> {
    let tensors = paths
        .iter()
        .map(|p| read_frame(p).map(|img| to_tensor(&img, mw, mh)))
        .collect::<Result<Vec<FrameTensor>, _>>()?;
    let mut input = Vec::with_capacity(tensors.len() * 3 * mw * mh);
    let mut colors = Vec::with_capacity(tensors.len() * mw * mh);
    for t in tensors {
        input.extend_from_slice(&t.chw);
        colors.extend_from_slice(&t.rgb);
    }
    Ok((input, colors))
}

/// The chunk's merge step as `inference.json` records it (and as the log says it).
fn chunk_record(k: usize, c: &ChunkPlan, step: &MergeStep) -> ChunkRecord {
    if let Some(fit) = &step.fit {
        log::info!(
            "chunk {k} {:?}: scale {:.6}, {} points, {:.1} % within the Huber threshold, \
             median residual {:.3e}",
            c.frames,
            fit.sim3.scale,
            fit.correspondences,
            100.0 * fit.inlier_fraction,
            fit.median_residual
        );
    }
    ChunkRecord {
        frames: [c.frames.start, c.frames.end],
        scale: step.sim3.scale,
        correspondences: step.fit.map_or(0, |f| f.correspondences),
        inlier_fraction: step.fit.map(|f| f.inlier_fraction),
        median_residual: step.fit.map(|f| f.median_residual),
        huber_threshold: step.fit.map(|f| f.huber_threshold),
    }
}

/// What the chunks contribute to the reconstruction: each frame's camera once (from the chunk
/// that owns it), the owned frames' points, and the chunk records.
struct Kept {
    poses: Vec<Pose>,
    intrinsics: Vec<Option<[f64; 4]>>,
    cloud: PointCloud,
    chunks: Vec<ChunkRecord>,
}

impl Kept {
    fn with_capacity(frames: usize, chunks: usize) -> Kept {
        Kept {
            poses: Vec::with_capacity(frames),
            intrinsics: Vec::with_capacity(frames),
            cloud: PointCloud {
                positions: Vec::new(),
                colors: Some(Vec::new()),
            },
            chunks: Vec::with_capacity(chunks),
        }
    }

    /// The poses and intrinsics of the chunk's `local` frames: VGGT's intrinsics come from
    /// its field of view (`model_k`), Pi3's from the points.
    fn cameras(
        &mut self,
        pred: &ChunkPrediction,
        local: Range<usize>,
        model_k: Option<&[[f64; 4]]>,
        (mw, mh): (usize, usize),
    ) {
        let px = mw * mh;
        for i in local {
            let (Some(pose), Some(points), Some(conf)) = (
                pred.poses.get(i),
                pred.points.get(i * px..(i + 1) * px),
                pred.conf_logits.get(i * px..(i + 1) * px),
            ) else {
                continue;
            };
            self.poses.push(*pose);
            let k = match model_k {
                Some(ks) => ks.get(i).copied(),
                None => estimate_intrinsics(points, conf, pose, mw, mh),
            };
            self.intrinsics.push(k);
        }
    }

    fn points(&mut self, part: PointCloud) {
        self.cloud.positions.extend_from_slice(&part.positions);
        if let (Some(all), Some(c)) = (self.cloud.colors.as_mut(), part.colors) {
            all.extend(c);
        }
    }

    fn into_reconstruction(self) -> Reconstruction {
        let intrinsics: Option<Vec<[f64; 4]>> = self.intrinsics.into_iter().collect();
        if intrinsics.is_none() {
            log::warn!(
                "intrinsics could not be recovered for every frame; intrinsic.txt not written"
            );
        }
        Reconstruction {
            poses: self.poses,
            cloud: self.cloud,
            intrinsics,
        }
    }
}
