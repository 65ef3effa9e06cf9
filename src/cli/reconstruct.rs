//! `atoll reconstruct --frames DIR --model MODEL.onnx --out DIR`: a Pi3-style ONNX model run on
//! overlapping chunks of frames, the chunks merged into one similarity frame, written as a
//! Pi-Long folder that `atoll measure` reads.

use super::ui::Ui;
use super::UsageError;
use anyhow::{Context, Result};
use atoll::camera::Pose;
use atoll::cloud::PointCloud;
use atoll::infer::{Device, Pi3Model, SessionConfig};
use atoll::io::frames::{frames_size, list_frames, read_frame, to_tensor, FrameTensor};
use atoll::io::output::StagedOutput;
use atoll::io::pilong::{write_reconstruction, Reconstruction};
use atoll::io::ply::write_ply;
use atoll::io::report::{write_inference, ChunkRecord, InferenceRecord, INFERENCE_FILE};
use atoll::reconstruct::{
    estimate_intrinsics, model_input_size, plan_chunks, select_points, ChunkMerger, CloudConfig,
    MergeConfig,
};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Where the model runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DeviceArg {
    /// ONNX Runtime's CPU execution provider.
    Cpu,
    /// The CUDA execution provider (needs the onnxruntime-gpu library; an error otherwise).
    Cuda,
}

impl DeviceArg {
    /// The library's device.
    pub fn device(self) -> Device {
        match self {
            DeviceArg::Cpu => Device::Cpu,
            DeviceArg::Cuda => Device::Cuda,
        }
    }
}

/// Arguments of `atoll reconstruct`.
#[derive(Debug, clap::Args)]
pub struct ReconstructArgs {
    /// Folder of rendered frames (PNG or JPEG), one per frame, in natural name order.
    #[arg(long, value_name = "DIR")]
    pub frames: PathBuf,
    /// Pi3-style ONNX model (docs/inference.md).
    #[arg(long, value_name = "MODEL.onnx")]
    pub model: PathBuf,
    /// Output Pi-Long folder (created when missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    #[command(flatten)]
    pub options: ReconstructOptions,
}

/// Tuning of `atoll reconstruct`.
#[derive(Debug, Clone, clap::Args)]
pub struct ReconstructOptions {
    /// Model input width, pixels (a multiple of 14; the height keeps the aspect ratio).
    #[arg(long, default_value_t = 504, value_name = "PX")]
    pub width: usize,
    /// Frames per chunk.
    #[arg(long, default_value_t = 60, value_name = "N")]
    pub chunk: usize,
    /// Frames shared by consecutive chunks.
    #[arg(long, default_value_t = 30, value_name = "N")]
    pub overlap: usize,
    /// Huber threshold of the chunk merge, as a fraction of the overlap points' spread.
    #[arg(long, default_value_t = 0.02, value_name = "F")]
    pub huber_threshold: f64,
    /// Drop points below this factor times the chunk's mean confidence (0 keeps all).
    #[arg(long, default_value_t = 0.75, value_name = "F")]
    pub conf_filter: f64,
    /// Fraction of the remaining points kept at random (Pi-Long's sample_ratio).
    #[arg(long, default_value_t = 0.015, value_name = "F")]
    pub sample_ratio: f64,
    /// Seed of the random thinning.
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub thin_seed: u64,
    /// Also write each chunk's cloud as pcd/{i}_pcd.ply.
    #[arg(long)]
    pub chunk_clouds: bool,
    /// Where the model runs.
    #[arg(long, value_enum, default_value_t = DeviceArg::Cpu)]
    pub device: DeviceArg,
    /// ONNX Runtime intra-op threads (default: one per core).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

impl Default for ReconstructOptions {
    fn default() -> Self {
        let m = MergeConfig::default();
        let c = CloudConfig::default();
        ReconstructOptions {
            width: 504,
            chunk: m.chunk_frames,
            overlap: m.overlap_frames,
            huber_threshold: m.huber_threshold_frac,
            conf_filter: c.conf_filter_factor,
            sample_ratio: c.sample_ratio,
            thin_seed: c.seed,
            chunk_clouds: false,
            device: DeviceArg::Cpu,
            threads: None,
        }
    }
}

impl ReconstructOptions {
    fn configs(&self) -> Result<(MergeConfig, CloudConfig), UsageError> {
        let merge = MergeConfig {
            chunk_frames: self.chunk,
            overlap_frames: self.overlap,
            huber_threshold_frac: self.huber_threshold,
            ..MergeConfig::default()
        };
        let cloud = CloudConfig {
            conf_filter_factor: self.conf_filter,
            sample_ratio: self.sample_ratio,
            seed: self.thin_seed,
        };
        let bad = |e: atoll::reconstruct::MergeError| UsageError(e.to_string());
        merge.validate().map_err(bad)?;
        cloud.validate().map_err(bad)?;
        if self.width < 14 || self.width % 14 != 0 || self.width > 8190 {
            return Err(UsageError(format!(
                "--width must be a multiple of 14 pixels between 14 and 8190, got {}",
                self.width
            )));
        }
        if self.threads == Some(0) {
            return Err(UsageError("--threads must be at least 1".to_string()));
        }
        Ok((merge, cloud))
    }
}

/// Runs `atoll reconstruct`.
pub fn run(args: ReconstructArgs, ui: &Ui) -> Result<()> {
    let record = reconstruct_to(&args.frames, &args.model, &args.out, &args.options, ui)?;
    ui.say(&format!(
        "reconstructed {} frames in {} chunks: {:.1} ms per frame on {}; Pi-Long folder in {}",
        record.frames,
        record.runs,
        record.per_frame_ms,
        record.device,
        args.out.display()
    ));
    Ok(())
}

/// Reconstructs `frames` with `model` into the Pi-Long folder `out`; returns the inference
/// record also written there as `inference.json`.
pub fn reconstruct_to(
    frames: &Path,
    model_path: &Path,
    out: &Path,
    options: &ReconstructOptions,
    ui: &Ui,
) -> Result<InferenceRecord> {
    let (merge_cfg, cloud_cfg) = options.configs()?;
    let paths = list_frames(frames)?;
    let (fw, fh) = frames_size(&paths)?;
    let session = SessionConfig {
        device: options.device.device(),
        threads: options.threads,
    };
    let mut model = Pi3Model::load(model_path, &session)?;
    let (mw, mh) = model
        .fixed_size()
        .unwrap_or_else(|| model_input_size(fw, fh, options.width));
    let plan = plan_chunks(paths.len(), &merge_cfg)?;
    if let Some(n) = model.fixed_frames() {
        if plan.iter().any(|c| c.frames.len() != n) {
            return Err(model
                .model()
                .signature_error(format!(
                    "the model takes exactly {n} frames per run, which this chunk plan of {} \
                     frames (--chunk {}, --overlap {}) does not give; export the model with a \
                     dynamic frame axis",
                    paths.len(),
                    options.chunk,
                    options.overlap
                ))
                .into());
        }
    }
    log::info!(
        "{} frames of {fw}×{fh} at {mw}×{mh} in {} chunks, ONNX Runtime {} ({}) on {}",
        paths.len(),
        plan.len(),
        model.model().runtime().version,
        model.model().runtime().path.display(),
        session.device.name()
    );
    // Every file is staged and lands only when all are written.
    let mut output = StagedOutput::create(out)?;

    let mut merger = ChunkMerger::new(merge_cfg)?;
    let mut poses: Vec<Pose> = Vec::with_capacity(paths.len());
    let mut intrinsics: Vec<Option<[f64; 4]>> = Vec::with_capacity(paths.len());
    let mut cloud = PointCloud {
        positions: Vec::new(),
        colors: Some(Vec::new()),
    };
    let mut chunks = Vec::with_capacity(plan.len());
    let mut model_s = 0.0;
    let bar = ui.progress(plan.len() as u64, "reconstructing");
    for (k, c) in plan.iter().enumerate() {
        let tensors = paths[c.frames.clone()]
            .iter()
            .map(|p| read_frame(p).map(|img| to_tensor(&img, mw, mh)))
            .collect::<Result<Vec<FrameTensor>, _>>()?;
        let mut input = Vec::with_capacity(tensors.len() * 3 * mw * mh);
        let mut colors = Vec::with_capacity(tensors.len() * mw * mh);
        for t in tensors {
            input.extend_from_slice(&t.chw);
            colors.extend_from_slice(&t.rgb);
        }
        let t = Instant::now();
        let mut pred = model.predict(input, c.frames.len(), mw, mh)?;
        model_s += t.elapsed().as_secs_f64();
        let step = merger
            .push(c.frames.clone(), &mut pred)
            .with_context(|| format!("merging the chunk of frames {:?}", c.frames))?;
        let local = c.owned.start - c.frames.start..c.owned.end - c.frames.start;
        for i in local.clone() {
            let px = mw * mh;
            let (Some(pose), Some(points), Some(conf)) = (
                pred.poses.get(i),
                pred.points.get(i * px..(i + 1) * px),
                pred.conf_logits.get(i * px..(i + 1) * px),
            ) else {
                continue;
            };
            poses.push(*pose);
            intrinsics.push(estimate_intrinsics(points, conf, pose, mw, mh));
        }
        let part = select_points(&pred, local, Some(&colors), &cloud_cfg, k)?;
        cloud.positions.extend_from_slice(&part.positions);
        if let (Some(all), Some(c)) = (cloud.colors.as_mut(), part.colors) {
            all.extend(c);
        }
        if options.chunk_clouds {
            let whole = select_points(&pred, 0..pred.frames(), Some(&colors), &cloud_cfg, k)?;
            output.write(&format!("pcd/{k}_pcd.ply"), |w| write_ply(w, &whole))?;
        }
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
        chunks.push(ChunkRecord {
            frames: [c.frames.start, c.frames.end],
            scale: step.sim3.scale,
            correspondences: step.fit.map_or(0, |f| f.correspondences),
            inlier_fraction: step.fit.map(|f| f.inlier_fraction),
            median_residual: step.fit.map(|f| f.median_residual),
            huber_threshold: step.fit.map(|f| f.huber_threshold),
        });
        bar.set_position(k as u64 + 1);
    }
    bar.finish_and_clear();
    let intrinsics: Option<Vec<[f64; 4]>> = intrinsics.into_iter().collect();
    if intrinsics.is_none() {
        log::warn!("intrinsics could not be recovered for every frame; intrinsic.txt not written");
    }
    let rec = Reconstruction {
        poses,
        cloud,
        intrinsics,
    };
    write_reconstruction(&mut output, &rec)?;
    let frames_n = paths.len() as u64;
    let total_ms = model_s * 1e3;
    let record = InferenceRecord {
        stage: "reconstruct".to_string(),
        model: model_path.display().to_string(),
        device: session.device.name().to_string(),
        onnxruntime: model.model().runtime().version.clone(),
        frames: frames_n,
        runs: plan.len() as u64,
        input_width: mw as u32,
        input_height: mh as u32,
        total_ms,
        per_frame_ms: total_ms / frames_n.max(1) as f64,
        chunks: Some(chunks),
    };
    output.write(INFERENCE_FILE, |w| write_inference(w, &record))?;
    output.commit()?;
    Ok(record)
}
