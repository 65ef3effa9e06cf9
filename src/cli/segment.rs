//! `atoll segment --frames DIR --model MODEL.onnx --out DIR`: a binary segmentation ONNX model
//! run on every frame, one island mask PNG per frame (named after the frame) in `--out`.

use super::reconstruct::DeviceArg;
use super::ui::Ui;
use super::{parse_size, UsageError};
use anyhow::Result;
use atoll::infer::SessionConfig;
use atoll::io::report::InferenceRecord;
use atoll::pipeline::segment::segment_folder;
use atoll::segment::SegmentConfig;
use std::path::{Path, PathBuf};

/// Arguments of `atoll segment`.
#[derive(Debug, clap::Args)]
pub struct SegmentArgs {
    /// Folder of rendered frames (PNG or JPEG), one per frame, in natural name order.
    #[arg(long, value_name = "DIR")]
    pub frames: PathBuf,
    /// Binary segmentation ONNX model: image 1×3×H×W in, logits out (docs/inference.md).
    #[arg(long, value_name = "MODEL.onnx")]
    pub model: PathBuf,
    /// Output mask folder (created when missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    #[command(flatten)]
    pub options: SegmentOptions,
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
    fn config(&self) -> Result<SegmentConfig, UsageError> {
        let cfg = SegmentConfig {
            input_size: self.input_size.map(|(w, h)| (w as usize, h as usize)),
            mean: self.mean.0,
            std: self.std.0,
            threshold_logit: self.threshold,
        };
        cfg.validate().map_err(|e| UsageError(e.to_string()))?;
        Ok(cfg)
    }
}

/// Runs `atoll segment`.
pub fn run(args: SegmentArgs, ui: &Ui) -> Result<()> {
    let record = segment_to(&args.frames, &args.model, &args.out, &args.options, ui)?;
    ui.say(&format!(
        "segmented {} frames: {:.1} ms per frame on {}; masks in {}",
        record.frames,
        record.per_frame_ms,
        record.device,
        args.out.display()
    ));
    Ok(())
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
    let session = SessionConfig {
        device: options.device.device(),
        threads: options.threads,
    };
    session.validate().map_err(super::bad_setting)?;
    Ok(ui.with_progress("segmenting", |progress| {
        segment_folder(frames, model_path, out, &cfg, &session, progress)
    })?)
}
