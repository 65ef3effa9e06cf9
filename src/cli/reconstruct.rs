//! `atoll reconstruct --frames DIR --model MODEL.onnx --out DIR`: a Pi3-style or VGGT ONNX
//! model run on
//! overlapping chunks of frames, the chunks merged into one similarity frame, written as a
//! Pi-Long folder that `atoll measure` reads.

use super::ui::Ui;
use super::UsageError;
use anyhow::Result;
use atoll::infer::{Device, ModelKind, SessionConfig};
use atoll::io::report::InferenceRecord;
use atoll::method::reconstruct::{CloudConfig, MergeConfig};
use atoll::pipeline::reconstruct::{reconstruct_folder, ReconstructRunConfig, DEFAULT_MODEL_WIDTH};
use std::path::{Path, PathBuf};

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

/// Which reconstruction model a graph is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum ModelKindArg {
    /// Told from the graph's outputs (Pi3: points, conf, camera_poses; VGGT: pose_enc with
    /// world_points or depth).
    #[default]
    Auto,
    /// A Pi3-style model.
    Pi3,
    /// A VGGT model.
    Vggt,
}

impl ModelKindArg {
    /// The library's kind; `None` for auto.
    pub fn kind(self) -> Option<ModelKind> {
        match self {
            ModelKindArg::Auto => None,
            ModelKindArg::Pi3 => Some(ModelKind::Pi3),
            ModelKindArg::Vggt => Some(ModelKind::Vggt),
        }
    }
}

/// Arguments of `atoll reconstruct`.
#[derive(Debug, clap::Args)]
pub struct ReconstructArgs {
    /// Folder of rendered frames (PNG or JPEG), one per frame, in natural name order.
    #[arg(long, value_name = "DIR")]
    pub frames: PathBuf,
    /// Pi3-style or VGGT ONNX model (docs/inference.md).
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
    #[arg(long, default_value_t = DEFAULT_MODEL_WIDTH, value_name = "PX")]
    pub width: usize,
    /// Frames per chunk.
    #[arg(long, default_value_t = MergeConfig::default().chunk_frames, value_name = "N")]
    pub chunk: usize,
    /// Frames shared by consecutive chunks.
    #[arg(long, default_value_t = MergeConfig::default().overlap_frames, value_name = "N")]
    pub overlap: usize,
    /// Huber threshold of the chunk merge, as a fraction of the overlap points' spread.
    #[arg(long, default_value_t = MergeConfig::default().huber_threshold_frac, value_name = "F")]
    pub huber_threshold: f64,
    /// Drop points below this factor times the chunk's mean confidence (0 keeps all).
    #[arg(long, default_value_t = CloudConfig::default().conf_filter_factor, value_name = "F")]
    pub conf_filter: f64,
    /// Fraction of the remaining points kept at random (Pi-Long's sample_ratio).
    #[arg(long, default_value_t = CloudConfig::default().sample_ratio, value_name = "F")]
    pub sample_ratio: f64,
    /// Seed of the random thinning.
    #[arg(long, default_value_t = CloudConfig::default().seed, value_name = "N")]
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
    /// The model's kind, when its outputs do not tell.
    #[arg(long, value_enum, default_value_t = ModelKindArg::Auto)]
    pub model_kind: ModelKindArg,
}

impl Default for ReconstructOptions {
    fn default() -> Self {
        let m = MergeConfig::default();
        let c = CloudConfig::default();
        ReconstructOptions {
            width: DEFAULT_MODEL_WIDTH,
            chunk: m.chunk_frames,
            overlap: m.overlap_frames,
            huber_threshold: m.huber_threshold_frac,
            conf_filter: c.conf_filter_factor,
            sample_ratio: c.sample_ratio,
            thin_seed: c.seed,
            chunk_clouds: false,
            device: DeviceArg::Cpu,
            threads: None,
            model_kind: ModelKindArg::Auto,
        }
    }
}

impl ReconstructOptions {
    /// Checks the options and turns them into the library's configuration.
    pub fn run_config(&self) -> Result<ReconstructRunConfig, UsageError> {
        let (merge, cloud) = self.configs()?;
        let config = ReconstructRunConfig {
            merge,
            cloud,
            model_width: self.width,
            session: SessionConfig {
                device: self.device.device(),
                threads: self.threads,
            },
            chunk_clouds: self.chunk_clouds,
            model_kind: self.model_kind.kind(),
        };
        config.validate().map_err(super::bad_setting)?;
        Ok(config)
    }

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
        merge.validate().map_err(super::bad_setting)?;
        cloud.validate().map_err(super::bad_setting)?;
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

/// Reconstructs `frames` with `model` into the Pi-Long folder `out`, with a progress bar;
/// returns the inference record also written there as `inference.json`.
pub fn reconstruct_to(
    frames: &Path,
    model_path: &Path,
    out: &Path,
    options: &ReconstructOptions,
    ui: &Ui,
) -> Result<InferenceRecord> {
    let cfg = options.run_config()?;
    Ok(ui.with_progress("reconstructing", |progress| {
        reconstruct_folder(frames, model_path, out, &cfg, progress)
    })?)
}
