//! `atoll run SCENE --out DIR`: the main job on a scene folder laid out as `footage/` (the
//! tracking JSON and optionally frames), `reconstruction/` and `masks/`.
//!
//! A scene with frames (`footage/frames/`) and ONNX models but no `reconstruction/` or no
//! `masks/` gets them made first: `atoll reconstruct` into `DIR/reconstruction/` and `atoll
//! segment` into `DIR/masks/` (never into the scene). Models come from `--reconstruct-model` and
//! `--segment-model`, else `SCENE/models/reconstruct.onnx` and `SCENE/models/segment.onnx`; with
//! `--segment-encoder` and `--segment-decoder` the masks come from a SAM-family pair prompted at
//! the orbit's point of interest (from the scene's tracking).

use super::measure::{measure_to, MeasureOptions};
use super::reconstruct::{DeviceArg, ModelKindArg, ReconstructOptions};
use super::segment::{session_config, PromptOptions, SegmentOptions};
use super::ui::Ui;
use anyhow::{Context, Result};
use atoll::pipeline::staged::{stage_inputs, InputModels, Segmenter, StageError, StageStep};
use atoll::pipeline::{SceneError, SceneInput};
use std::path::PathBuf;

/// Arguments of `atoll run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Scene folder with footage/, reconstruction/ and masks/.
    #[arg(value_name = "SCENE")]
    pub scene: PathBuf,
    /// Output folder (created when missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Pi3-style or VGGT ONNX model, used when the scene has frames but no reconstruction/
    /// (default: SCENE/models/reconstruct.onnx).
    #[arg(long, value_name = "MODEL.onnx")]
    pub reconstruct_model: Option<PathBuf>,
    /// Segmentation ONNX model, used when the scene has frames but no masks/
    /// (default: SCENE/models/segment.onnx).
    #[arg(long, value_name = "MODEL.onnx")]
    pub segment_model: Option<PathBuf>,
    /// SAM-family image encoder, used instead of --segment-model when the scene has frames
    /// but no masks/ (with --segment-decoder).
    #[arg(
        long,
        value_name = "ENC.onnx",
        conflicts_with = "segment_model",
        requires = "segment_decoder"
    )]
    pub segment_encoder: Option<PathBuf>,
    /// SAM-family mask decoder, prompted at the orbit's point of interest.
    #[arg(long, value_name = "DEC.onnx", requires = "segment_encoder")]
    pub segment_decoder: Option<PathBuf>,
    #[command(flatten)]
    pub prompt: PromptOptions,
    /// Where the models run.
    #[arg(long, value_enum, default_value_t = DeviceArg::Cpu)]
    pub device: DeviceArg,
    /// Reconstruction model input width, pixels (multiple of 14).
    #[arg(long, default_value_t = atoll::pipeline::reconstruct::DEFAULT_MODEL_WIDTH, value_name = "PX")]
    pub model_width: usize,
    /// Reconstruction model's kind, when its outputs do not tell.
    #[arg(long, value_enum, default_value_t = ModelKindArg::Auto)]
    pub model_kind: ModelKindArg,
    /// Reconstruction: fraction of the confident points kept (Pi-Long's sample_ratio).
    #[arg(long, default_value_t = atoll::method::reconstruct::CloudConfig::default().sample_ratio, value_name = "F")]
    pub sample_ratio: f64,
    /// Replace --out even when it holds files atoll did not write (all of its content).
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub options: MeasureOptions,
}

/// Runs `atoll run`.
pub fn run(args: RunArgs, ui: &Ui) -> Result<()> {
    let mut config = args.options.to_run_config()?;
    if !args.scene.is_dir() {
        return Err(SceneError::NotAScene(args.scene.clone()).into());
    }
    let inputs = ["footage", "reconstruction", "masks"].map(|d| args.scene.join(d));
    config.replace = super::check_out(
        &args.out,
        args.force,
        &inputs.each_ref().map(PathBuf::as_path),
    )?;
    let name = args
        .scene
        .file_name()
        .map(|n| n.to_string_lossy().into_owned());
    let models = input_models(&args)?;
    let inputs = ui
        .with_labelled_progress(|progress| {
            let step = |s: StageStep, done, total| progress(s.label(), done, total);
            stage_inputs(&args.scene, &args.out, &models, &step)
        })
        .map_err(|e| match e {
            StageError::Scene(e @ SceneError::NoModel { input, .. }) => {
                let flag = match input {
                    SceneInput::Masks => "segment",
                    SceneInput::Reconstruction => "reconstruct",
                };
                anyhow::anyhow!(
                    "{e}; give --{flag}-model MODEL.onnx or add {}/",
                    input.folder()
                )
            }
            e => e.into(),
        })?;
    measure_to(&inputs, &args.out, name.as_deref(), &config, ui)
        .map(|_| ())
        .with_context(|| format!("running scene {}", args.scene.display()))
}

/// How the run makes a missing reconstruction or missing masks, from the flags.
fn input_models(args: &RunArgs) -> Result<InputModels> {
    let reconstruct = ReconstructOptions {
        width: args.model_width,
        sample_ratio: args.sample_ratio,
        device: args.device,
        model_kind: args.model_kind,
        ..ReconstructOptions::default()
    };
    let segment = SegmentOptions {
        device: args.device,
        ..SegmentOptions::default()
    };
    let session = session_config(&segment)?;
    let segmenter = match (&args.segment_encoder, &args.segment_decoder) {
        (Some(encoder), Some(decoder)) => Segmenter::Prompted {
            encoder: encoder.clone(),
            decoder: decoder.clone(),
            config: args.prompt.config(segment.threshold)?,
            session,
        },
        _ => Segmenter::Single {
            model: args.segment_model.clone(),
            config: segment.config()?,
            session,
        },
    };
    Ok(InputModels {
        reconstruct: args.reconstruct_model.clone(),
        reconstruct_config: reconstruct.run_config()?,
        segmenter,
    })
}
