//! `atoll segment --frames DIR --model MODEL.onnx --out DIR`: a binary segmentation ONNX model
//! run on every frame, one island mask PNG per frame (named after the frame) in `--out`; or
//! `--encoder ENC.onnx --decoder DEC.onnx --tracking TRACKING.json`: a SAM-family pair prompted
//! at the projection of the orbit's point of interest.

use super::reconstruct::DeviceArg;
use super::ui::Ui;
use super::{parse_size, UsageError};
use anyhow::Result;
use atoll::infer::SessionConfig;
use atoll::io::report::InferenceRecord;
use atoll::method::prompt::PromptConfig;
use atoll::method::segment::SegmentConfig;
use atoll::pipeline::prompted::{segment_prompted_folder, PromptedModels};
use atoll::pipeline::segment::segment_folder;
use std::path::{Path, PathBuf};

/// Arguments of `atoll segment`.
#[derive(Debug, clap::Args)]
pub struct SegmentArgs {
    /// Folder of rendered frames (PNG or JPEG), one per frame, in natural name order.
    #[arg(long, value_name = "DIR")]
    pub frames: PathBuf,
    /// Binary segmentation ONNX model: image 1×3×H×W in, logits out (docs/inference.md).
    #[arg(long, value_name = "MODEL.onnx", required_unless_present = "encoder")]
    pub model: Option<PathBuf>,
    /// SAM-family image encoder (SAM, SAM 2 or EfficientSAM export; docs/inference.md).
    #[arg(long, value_name = "ENC.onnx", conflicts_with = "model", requires_all = ["decoder", "tracking"])]
    pub encoder: Option<PathBuf>,
    /// SAM-family mask decoder, prompted at the orbit's point of interest.
    #[arg(long, value_name = "DEC.onnx", requires = "encoder")]
    pub decoder: Option<PathBuf>,
    /// GES tracking JSON of the frames, for the prompt (with --encoder).
    #[arg(long, value_name = "TRACKING.json", requires = "encoder")]
    pub tracking: Option<PathBuf>,
    /// Output mask folder (created when missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    #[command(flatten)]
    pub options: SegmentOptions,
    #[command(flatten)]
    pub prompt: PromptOptions,
}

/// Prompting of a SAM-family encoder and decoder (`atoll segment --encoder`, `atoll run
/// --segment-encoder`).
#[derive(Debug, Clone, clap::Args)]
pub struct PromptOptions {
    /// Flag and warn about frames whose best mask's predicted IoU is below this.
    #[arg(long, default_value_t = PromptConfig::default().min_score, value_name = "IOU")]
    pub prompt_min_score: f32,
    /// Also prompt negative points near the frame's corners (sea in an island orbit).
    #[arg(long)]
    pub prompt_border_negatives: bool,
}

impl Default for PromptOptions {
    fn default() -> Self {
        PromptOptions {
            prompt_min_score: PromptConfig::default().min_score,
            prompt_border_negatives: false,
        }
    }
}

impl PromptOptions {
    pub(super) fn config(&self, threshold_logit: f32) -> Result<PromptConfig, UsageError> {
        let cfg = PromptConfig {
            min_score: self.prompt_min_score,
            border_negatives: self.prompt_border_negatives,
            threshold_logit,
        };
        cfg.validate().map_err(super::bad_setting)?;
        Ok(cfg)
    }
}

/// Tuning of `atoll segment`.
#[derive(Debug, Clone, clap::Args)]
pub struct SegmentOptions {
    /// Model input size WIDTHxHEIGHT (default: the model's fixed size, else the frame size).
    #[arg(long, value_name = "WxH", value_parser = parse_size)]
    pub input_size: Option<(u32, u32)>,
    /// Per-channel mean subtracted from RGB in [0, 1], `R,G,B` (ImageNet: 0.485,0.456,0.406).
    #[arg(long, default_value_t = Rgb(SegmentConfig::default().mean), value_name = "R,G,B")]
    pub mean: Rgb,
    /// Per-channel divisor after the mean, `R,G,B` (ImageNet: 0.229,0.224,0.225).
    #[arg(long, default_value_t = Rgb(SegmentConfig::default().std), value_name = "R,G,B")]
    pub std: Rgb,
    /// Island where the logit exceeds this.
    #[arg(
        long,
        default_value_t = SegmentConfig::default().threshold_logit,
        value_name = "LOGIT",
        allow_hyphen_values = true
    )]
    pub threshold: f32,
    /// Where the model runs.
    #[arg(long = "device", value_enum, default_value_t = DeviceArg::Cpu)]
    pub device: DeviceArg,
    /// ONNX Runtime intra-op threads (default: one per core).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

impl Default for SegmentOptions {
    fn default() -> Self {
        SegmentOptions {
            input_size: None,
            mean: Rgb(SegmentConfig::default().mean),
            std: Rgb(SegmentConfig::default().std),
            threshold: SegmentConfig::default().threshold_logit,
            device: DeviceArg::Cpu,
            threads: None,
        }
    }
}

/// Three numbers `R,G,B`, as the command line spells them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rgb(pub [f32; 3]);

impl std::fmt::Display for Rgb {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let [r, g, b] = self.0;
        write!(f, "{r},{g},{b}")
    }
}

impl std::str::FromStr for Rgb {
    type Err = String;
    fn from_str(s: &str) -> Result<Rgb, String> {
        let bad = || format!("three numbers R,G,B are needed, got {s:?}");
        let v: Vec<f32> = s
            .split(',')
            .map(|t| t.trim().parse::<f32>().map_err(|_| bad()))
            .collect::<Result<_, _>>()?;
        <[f32; 3]>::try_from(v).map(Rgb).map_err(|_| bad())
    }
}

impl SegmentOptions {
    pub(super) fn config(&self) -> Result<SegmentConfig, UsageError> {
        let cfg = SegmentConfig {
            input_size: self.input_size.map(|(w, h)| (w as usize, h as usize)),
            mean: self.mean.0,
            std: self.std.0,
            threshold_logit: self.threshold,
        };
        cfg.validate().map_err(super::bad_setting)?;
        Ok(cfg)
    }
}

/// Runs `atoll segment`.
pub fn run(args: SegmentArgs, ui: &Ui) -> Result<()> {
    let record = match (&args.encoder, &args.decoder, &args.tracking, &args.model) {
        (Some(encoder), Some(decoder), Some(tracking), _) => {
            let models = PromptedModels {
                encoder,
                decoder,
                tracking,
            };
            segment_prompted_to(
                &args.frames,
                &models,
                &args.out,
                &args.options,
                &args.prompt,
                ui,
            )?
        }
        (_, _, _, Some(model)) => segment_to(&args.frames, model, &args.out, &args.options, ui)?,
        _ => {
            return Err(UsageError(
                "give --model MODEL.onnx, or --encoder, --decoder and --tracking".to_string(),
            )
            .into())
        }
    };
    ui.say(&format!(
        "segmented {} frames: {:.1} ms per frame on {}; masks in {}",
        record.frames,
        record.per_frame_ms,
        record.device,
        args.out.display()
    ));
    Ok(())
}

pub(super) fn session_config(options: &SegmentOptions) -> Result<SessionConfig> {
    let session = SessionConfig {
        device: options.device.device(),
        threads: options.threads,
    };
    session.validate().map_err(super::bad_setting)?;
    Ok(session)
}

/// Segments every frame of `frames` with `model` into mask PNGs in `out`, with a progress bar;
/// returns the inference record also written there as `inference.json`.
pub fn segment_to(
    frames: &Path,
    model_path: &Path,
    out: &Path,
    options: &SegmentOptions,
    ui: &Ui,
) -> Result<InferenceRecord> {
    let cfg = options.config()?;
    let session = session_config(options)?;
    Ok(ui.with_progress("segmenting", |progress| {
        segment_folder(frames, model_path, out, &cfg, &session, progress)
    })?)
}

/// Segments every frame of `frames` with a SAM-family encoder and decoder prompted at the
/// orbit's point of interest into mask PNGs in `out`, with a progress bar; returns the
/// inference record also written there as `inference.json`.
pub fn segment_prompted_to(
    frames: &Path,
    models: &PromptedModels<'_>,
    out: &Path,
    options: &SegmentOptions,
    prompt: &PromptOptions,
    ui: &Ui,
) -> Result<InferenceRecord> {
    let cfg = prompt.config(options.threshold)?;
    let session = session_config(options)?;
    Ok(ui.with_progress("segmenting (prompted)", |progress| {
        segment_prompted_folder(frames, models, out, &cfg, &session, progress)
    })?)
}
