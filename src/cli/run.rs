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
use super::reconstruct::{reconstruct_to, DeviceArg, ModelKindArg, ReconstructOptions};
use super::segment::{segment_prompted_to, segment_to, PromptOptions, SegmentOptions};
use super::ui::Ui;
use anyhow::{bail, Context, Result};
use atoll::pipeline::prompted::PromptedModels;
use atoll::pipeline::{
    find_tracking, input_source, InputSource, SceneError, SceneInput, ScenePaths,
};
use std::path::{Path, PathBuf};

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
    #[arg(long, default_value_t = atoll::reconstruct::CloudConfig::default().sample_ratio, value_name = "F")]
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
    let footage = args.scene.join("footage");
    let inputs = ["footage", "reconstruction", "masks"].map(|d| args.scene.join(d));
    config.replace = super::check_out(
        &args.out,
        args.force,
        &inputs.each_ref().map(PathBuf::as_path),
    )?;
    let tracking = find_tracking(&footage)?;
    let name = args
        .scene
        .file_name()
        .map(|n| n.to_string_lossy().into_owned());
    let reconstruction = stage_input(
        &args,
        SceneInput::Reconstruction,
        args.reconstruct_model.as_deref(),
        |frames, model, out| {
            let options = ReconstructOptions {
                width: args.model_width,
                sample_ratio: args.sample_ratio,
                device: args.device,
                model_kind: args.model_kind,
                ..ReconstructOptions::default()
            };
            reconstruct_to(frames, model, out, &options, ui).map(|_| ())
        },
    )?;
    let masks = stage_input(
        &args,
        SceneInput::Masks,
        args.segment_encoder
            .as_deref()
            .or(args.segment_model.as_deref()),
        |frames, model, out| {
            let options = SegmentOptions {
                device: args.device,
                ..SegmentOptions::default()
            };
            match &args.segment_decoder {
                Some(decoder) => {
                    let models = PromptedModels {
                        encoder: model,
                        decoder,
                        tracking: &tracking,
                    };
                    segment_prompted_to(frames, &models, out, &options, &args.prompt, ui)
                        .map(|_| ())
                }
                None => segment_to(frames, model, out, &options, ui).map(|_| ()),
            }
        },
    )?;
    let inputs = ScenePaths {
        tracking,
        reconstruction,
        masks,
    };
    measure_to(&inputs, &args.out, name.as_deref(), &config, ui)
        .map(|_| ())
        .with_context(|| format!("running scene {}", args.scene.display()))
}

/// The scene's input when it is there, else the same made by `make` from the scene's frames
/// and model into `OUT/NAME`.
fn stage_input(
    args: &RunArgs,
    input: SceneInput,
    model: Option<&Path>,
    make: impl FnOnce(&Path, &Path, &Path) -> Result<()>,
) -> Result<PathBuf> {
    match input_source(&args.scene, input, model, &args.out) {
        Ok(InputSource::InScene(dir)) => Ok(dir),
        Ok(InputSource::Make { frames, model, out }) => {
            let what = input.folder();
            log::info!(
                "{} has no {what}/: making it from {} with {}",
                args.scene.display(),
                frames.display(),
                model.display()
            );
            make(&frames, &model, &out)
                .with_context(|| format!("making {what} for scene {}", args.scene.display()))?;
            Ok(out)
        }
        Err(e @ SceneError::NoModel { .. }) => {
            let flag = match input {
                SceneInput::Masks => "segment",
                SceneInput::Reconstruction => "reconstruct",
            };
            bail!(
                "{e}; give --{flag}-model MODEL.onnx or add {}/",
                input.folder()
            )
        }
        Err(e) => Err(e.into()),
    }
}
