//! `atoll run SCENE --out DIR`: the main job on a scene folder laid out as `footage/` (the
//! tracking JSON and optionally frames), `reconstruction/` and `masks/`.
//!
//! A scene with frames (`footage/frames/`) and ONNX models but no `reconstruction/` or no
//! `masks/` gets them made first: `atoll reconstruct` into `DIR/reconstruction/` and `atoll
//! segment` into `DIR/masks/` (never into the scene). Models come from `--reconstruct-model` and
//! `--segment-model`, else `SCENE/models/reconstruct.onnx` and `SCENE/models/segment.onnx`.

use super::measure::{measure_to, MeasureOptions};
use super::reconstruct::{reconstruct_to, DeviceArg, ReconstructOptions};
use super::segment::{segment_to, SegmentOptions};
use super::ui::Ui;
use anyhow::{bail, Context, Result};
use atoll::io::frames::FRAME_EXTENSIONS;
use atoll::io::pilong::POSES_FILE;
use atoll::pipeline::{find_tracking, SceneError, ScenePaths};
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
    /// Pi3-style ONNX model, used when the scene has frames but no reconstruction/
    /// (default: SCENE/models/reconstruct.onnx).
    #[arg(long, value_name = "MODEL.onnx")]
    pub reconstruct_model: Option<PathBuf>,
    /// Segmentation ONNX model, used when the scene has frames but no masks/
    /// (default: SCENE/models/segment.onnx).
    #[arg(long, value_name = "MODEL.onnx")]
    pub segment_model: Option<PathBuf>,
    /// Where the models run.
    #[arg(long, value_enum, default_value_t = DeviceArg::Cpu)]
    pub device: DeviceArg,
    /// Reconstruction model input width, pixels (multiple of 14).
    #[arg(long, default_value_t = atoll::pipeline::reconstruct::DEFAULT_MODEL_WIDTH, value_name = "PX")]
    pub model_width: usize,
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
    let config = args.options.to_run_config()?;
    if !args.scene.is_dir() {
        return Err(SceneError::NotAScene(args.scene.clone()).into());
    }
    let footage = args.scene.join("footage");
    let inputs = ["footage", "reconstruction", "masks"].map(|d| args.scene.join(d));
    super::check_out(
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
        "reconstruction",
        args.scene.join("reconstruction").join(POSES_FILE).is_file(),
        args.reconstruct_model.as_deref(),
        "reconstruct.onnx",
        |frames, model, out| {
            let options = ReconstructOptions {
                width: args.model_width,
                sample_ratio: args.sample_ratio,
                device: args.device,
                ..ReconstructOptions::default()
            };
            reconstruct_to(frames, model, out, &options, ui).map(|_| ())
        },
    )?;
    let masks = stage_input(
        &args,
        "masks",
        has_files(&args.scene.join("masks"), &["png"]),
        args.segment_model.as_deref(),
        "segment.onnx",
        |frames, model, out| {
            let options = SegmentOptions {
                device: args.device,
                ..SegmentOptions::default()
            };
            segment_to(frames, model, out, &options, ui).map(|_| ())
        },
    )?;
    let inputs = ScenePaths {
        tracking,
        reconstruction,
        masks,
    };
    measure_to(&inputs, &args.out, name.as_deref(), &config, ui, None)
        .map(|_| ())
        .with_context(|| format!("running scene {}", args.scene.display()))
}

/// The scene's folder `what` when it is there, else the same made by `make` from the scene's
/// frames and model into `OUT/what`.
fn stage_input(
    args: &RunArgs,
    what: &str,
    present: bool,
    model: Option<&Path>,
    default_model: &str,
    make: impl FnOnce(&Path, &Path, &Path) -> Result<()>,
) -> Result<PathBuf> {
    let in_scene = args.scene.join(what);
    if present {
        return Ok(in_scene);
    }
    let model = model
        .map(Path::to_path_buf)
        .unwrap_or_else(|| args.scene.join("models").join(default_model));
    let frames = scene_frames(&args.scene);
    match frames {
        Some(frames) if model.is_file() => {
            let out = args.out.join(what);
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
        Some(_) => bail!(
            "{}: no {what}/ and no model {} to make it from the frames; give \
             --{}-model MODEL.onnx or add {what}/",
            args.scene.display(),
            model.display(),
            if what == "masks" {
                "segment"
            } else {
                "reconstruct"
            }
        ),
        // Without frames there is nothing to infer from: the measurement names what is missing.
        None => Ok(in_scene),
    }
}

/// `footage/frames/`, else `footage/` itself, when it holds images.
fn scene_frames(scene: &Path) -> Option<PathBuf> {
    let footage = scene.join("footage");
    [footage.join("frames"), footage]
        .into_iter()
        .find(|d| has_files(d, &FRAME_EXTENSIONS))
}

fn has_files(dir: &Path, extensions: &[&str]) -> bool {
    std::fs::read_dir(dir).is_ok_and(|entries| {
        entries.flatten().any(|e| {
            let p = e.path();
            p.is_file()
                && p.extension()
                    .and_then(|x| x.to_str())
                    .is_some_and(|x| extensions.iter().any(|e| x.eq_ignore_ascii_case(e)))
        })
    })
}
