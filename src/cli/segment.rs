//! `atoll segment --frames DIR --model MODEL.onnx --out DIR`: a binary segmentation ONNX model
//! run on every frame, one island mask PNG per frame (named after the frame) in `--out`.

use super::reconstruct::DeviceArg;
use super::ui::Ui;
use super::{parse_size, UsageError};
use anyhow::{Context, Result};
use atoll::infer::{Segmenter, SessionConfig};
use atoll::io::frames::{frames_size, list_frames, read_frame, to_tensor};
use atoll::io::masks::write_mask;
use atoll::io::output::StagedOutput;
use atoll::io::report::{write_inference, InferenceRecord, INFERENCE_FILE};
use atoll::segment::{logits_to_mask, SegmentConfig};
use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::time::Instant;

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
    #[arg(long, default_value = "0,0,0", value_name = "R,G,B")]
    pub mean: String,
    /// Per-channel divisor after the mean, `R,G,B` (ImageNet: 0.229,0.224,0.225).
    #[arg(long, default_value = "1,1,1", value_name = "R,G,B")]
    pub std: String,
    /// Island where the logit exceeds this.
    #[arg(
        long,
        default_value_t = 0.0,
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
            mean: "0,0,0".to_string(),
            std: "1,1,1".to_string(),
            threshold: 0.0,
            device: DeviceArg::Cpu,
            threads: None,
        }
    }
}

fn parse_triple(s: &str, name: &str) -> Result<[f32; 3], UsageError> {
    let bad = || UsageError(format!("--{name} must be three numbers R,G,B, got {s:?}"));
    let v: Vec<f32> = s
        .split(',')
        .map(|t| t.trim().parse::<f32>().map_err(|_| bad()))
        .collect::<Result<_, _>>()?;
    <[f32; 3]>::try_from(v).map_err(|_| bad())
}

impl SegmentOptions {
    fn config(&self) -> Result<SegmentConfig, UsageError> {
        let cfg = SegmentConfig {
            input_size: self.input_size.map(|(w, h)| (w as usize, h as usize)),
            mean: parse_triple(&self.mean, "mean")?,
            std: parse_triple(&self.std, "std")?,
            threshold_logit: self.threshold,
        };
        cfg.validate().map_err(|e| UsageError(e.to_string()))?;
        if self.threads == Some(0) {
            return Err(UsageError("--threads must be at least 1".to_string()));
        }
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

/// Segments every frame of `frames` with `model` into mask PNGs in `out` (one per frame, at
/// the frame's size, named after it); returns the inference record also written there as
/// `inference.json`. The masks land together or not at all.
pub fn segment_to(
    frames: &Path,
    model_path: &Path,
    out: &Path,
    options: &SegmentOptions,
    ui: &Ui,
) -> Result<InferenceRecord> {
    let cfg = options.config()?;
    let paths = list_frames(frames)?;
    let (fw, fh) = frames_size(&paths)?;
    let mut names = HashSet::new();
    let mut mask_names = Vec::with_capacity(paths.len());
    for p in &paths {
        let stem = p
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let name = format!("{stem}.png");
        if !names.insert(name.clone()) {
            anyhow::bail!(
                "{}: two frames share the name {stem:?} (e.g. .png and .jpg); keep one",
                p.display()
            );
        }
        mask_names.push(name);
    }
    let session = SessionConfig {
        device: options.device.device(),
        threads: options.threads,
    };
    let mut model = Segmenter::load(model_path, &session)?;
    let (mw, mh) = cfg
        .input_size
        .or(model.fixed_size())
        .unwrap_or((fw as usize, fh as usize));
    let mut output = StagedOutput::create(out).context("creating the mask folder")?;
    let bar = ui.progress(paths.len() as u64, "segmenting");
    let mut model_s = 0.0;
    for (i, (path, name)) in paths.iter().zip(&mask_names).enumerate() {
        let img = read_frame(path)?;
        let mut t = to_tensor(&img, mw, mh);
        cfg.normalise(&mut t.chw);
        let start = Instant::now();
        let logits = model.logits(t.chw, mw, mh)?;
        model_s += start.elapsed().as_secs_f64();
        let mask = logits_to_mask(
            &logits.data,
            logits.width,
            logits.height,
            fw,
            fh,
            cfg.threshold_logit,
        )
        .with_context(|| format!("{}: reading the model's logits", path.display()))?;
        output.write(name, |w| {
            write_mask(w, &mask).map_err(|e| std::io::Error::other(e.to_string()))
        })?;
        bar.set_position(i as u64 + 1);
    }
    bar.finish_and_clear();
    let frames_n = paths.len() as u64;
    let total_ms = model_s * 1e3;
    let record = InferenceRecord {
        stage: "segment".to_string(),
        model: model_path.display().to_string(),
        device: session.device.name().to_string(),
        onnxruntime: model.model().runtime().version.clone(),
        frames: frames_n,
        runs: frames_n,
        input_width: mw as u32,
        input_height: mh as u32,
        total_ms,
        per_frame_ms: total_ms / frames_n.max(1) as f64,
        chunks: None,
    };
    output.write(INFERENCE_FILE, |w| write_inference(w, &record))?;
    output.commit()?;
    Ok(record)
}
