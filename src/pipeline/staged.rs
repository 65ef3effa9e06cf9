//! A scene's inputs as a run measures them: the scene's own `reconstruction/` and `masks/`, or,
//! where one is missing and the scene has frames and a model, the same made into the run's
//! output folder first ([`stage_inputs`]). `atoll run` and `atoll atlas` both go through it.

use super::prompted::{segment_prompted_folder, PromptedModels, PromptedRunError};
use super::reconstruct::{reconstruct_folder, ReconstructRunConfig, ReconstructRunError};
use super::scene::{find_tracking, input_source, InputSource, SceneError, SceneInput};
use super::segment::{segment_folder, SegmentRunError};
use super::ScenePaths;
use crate::infer::SessionConfig;
use crate::method::prompt::PromptConfig;
use crate::method::segment::SegmentConfig;
use std::path::{Path, PathBuf};

/// How a run makes the inputs a scene lacks from its frames.
///
/// ```
/// use atoll::pipeline::staged::{InputModels, Segmenter};
/// let models = InputModels::default();
/// // The scene's own models/reconstruct.onnx and models/segment.onnx, on the CPU.
/// assert!(models.reconstruct.is_none());
/// assert!(matches!(models.segmenter, Segmenter::Single { model: None, .. }));
/// ```
#[derive(Debug, Clone, Default)]
pub struct InputModels {
    /// The reconstruction model; `None`: `SCENE/models/reconstruct.onnx`.
    pub reconstruct: Option<PathBuf>,
    /// How the reconstruction runs.
    pub reconstruct_config: ReconstructRunConfig,
    /// How the masks are made.
    pub segmenter: Segmenter,
}

/// The model that makes a scene's masks.
#[derive(Debug, Clone)]
pub enum Segmenter {
    /// A single-graph binary segmenter ([`segment_folder`]).
    Single {
        /// The model; `None`: `SCENE/models/segment.onnx`.
        model: Option<PathBuf>,
        /// Threshold and input size.
        config: SegmentConfig,
        /// Where the model runs.
        session: SessionConfig,
    },
    /// A SAM-family encoder and decoder prompted at the orbit's point of interest
    /// ([`segment_prompted_folder`]).
    Prompted {
        /// The image encoder.
        encoder: PathBuf,
        /// The promptable mask decoder.
        decoder: PathBuf,
        /// Prompts and score threshold.
        config: PromptConfig,
        /// Where the models run.
        session: SessionConfig,
    },
}

impl Default for Segmenter {
    /// The scene's `models/segment.onnx` with the default threshold, on the CPU.
    fn default() -> Self {
        Segmenter::Single {
            model: None,
            config: SegmentConfig::default(),
            session: SessionConfig::default(),
        }
    }
}

impl Segmenter {
    /// The model given for the masks (the encoder of a prompted pair), if any.
    fn model(&self) -> Option<&Path> {
        match self {
            Segmenter::Single { model, .. } => model.as_deref(),
            Segmenter::Prompted { encoder, .. } => Some(encoder),
        }
    }
}

/// What a model stage of [`stage_inputs`] is doing, for a progress display.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StageStep {
    /// Reconstructing the cloud from the frames.
    Reconstruct,
    /// Segmenting the frames with a single-graph segmenter.
    Segment,
    /// Segmenting the frames with a prompted SAM-family pair.
    SegmentPrompted,
}

impl StageStep {
    /// A short label ("reconstructing", "segmenting", "segmenting (prompted)").
    pub fn label(self) -> &'static str {
        match self {
            StageStep::Reconstruct => "reconstructing",
            StageStep::Segment => "segmenting",
            StageStep::SegmentPrompted => "segmenting (prompted)",
        }
    }
}

/// Why a scene's inputs could not be staged.
#[derive(Debug, thiserror::Error)]
pub enum StageError {
    /// The scene is not laid out as one, or an input is missing with no model to make it.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The reconstruction could not be made.
    #[error("making reconstruction/ for scene {}", scene.display())]
    Reconstruct {
        /// The scene folder.
        scene: PathBuf,
        /// Why.
        #[source]
        source: Box<ReconstructRunError>,
    },
    /// The masks could not be made with a single-graph segmenter.
    #[error("making masks/ for scene {}", scene.display())]
    Segment {
        /// The scene folder.
        scene: PathBuf,
        /// Why.
        #[source]
        source: Box<SegmentRunError>,
    },
    /// The masks could not be made with a prompted pair.
    #[error("making masks/ for scene {}", scene.display())]
    Prompted {
        /// The scene folder.
        scene: PathBuf,
        /// Why.
        #[source]
        source: Box<PromptedRunError>,
    },
}

/// The inputs of `scene` for a run into `out`: its tracking, and its `reconstruction/` and
/// `masks/`, each made from the scene's frames into `out` first when the scene lacks it
/// ([`input_source`]). `progress(step, done, total)` follows the model stages. Nothing is
/// written into the scene.
///
/// ```
/// use atoll::pipeline::staged::{stage_inputs, InputModels};
/// use std::path::Path;
/// let scene = Path::new("samples/liberty");
/// let paths = stage_inputs(scene, Path::new("out"), &InputModels::default(), &|_, _, _| {})
///     .unwrap();
/// assert_eq!(paths.masks, scene.join("masks")); // the scene has masks: nothing is made
/// ```
pub fn stage_inputs(
    scene: &Path,
    out: &Path,
    models: &InputModels,
    progress: &dyn Fn(StageStep, u64, u64),
) -> Result<ScenePaths, StageError> {
    if !scene.is_dir() {
        return Err(SceneError::NotAScene(scene.to_path_buf()).into());
    }
    let tracking = find_tracking(&scene.join("footage"))?;
    let reconstruction = match input_source(
        scene,
        SceneInput::Reconstruction,
        models.reconstruct.as_deref(),
        out,
    )? {
        InputSource::InScene(dir) => dir,
        InputSource::Make { frames, model, out } => {
            log_making(scene, SceneInput::Reconstruction, &frames, &model);
            let step = |d, t| progress(StageStep::Reconstruct, d, t);
            reconstruct_folder(&frames, &model, &out, &models.reconstruct_config, &step).map_err(
                |source| StageError::Reconstruct {
                    scene: scene.to_path_buf(),
                    source: Box::new(source),
                },
            )?;
            out
        }
    };
    let masks = match input_source(scene, SceneInput::Masks, models.segmenter.model(), out)? {
        InputSource::InScene(dir) => dir,
        InputSource::Make { frames, model, out } => {
            log_making(scene, SceneInput::Masks, &frames, &model);
            make_masks(scene, &frames, &model, &out, &tracking, models, progress)?;
            out
        }
    };
    Ok(ScenePaths {
        tracking,
        reconstruction,
        masks,
    })
}

fn make_masks(
    scene: &Path,
    frames: &Path,
    model: &Path,
    out: &Path,
    tracking: &Path,
    models: &InputModels,
    progress: &dyn Fn(StageStep, u64, u64),
) -> Result<(), StageError> {
    let scene = scene.to_path_buf();
    match &models.segmenter {
        Segmenter::Single {
            config, session, ..
        } => {
            let step = |d, t| progress(StageStep::Segment, d, t);
            segment_folder(frames, model, out, config, session, &step).map_err(|source| {
                StageError::Segment {
                    scene,
                    source: Box::new(source),
                }
            })?;
        }
        Segmenter::Prompted {
            decoder,
            config,
            session,
            ..
        } => {
            let pair = PromptedModels {
                encoder: model,
                decoder,
                tracking,
            };
            let step = |d, t| progress(StageStep::SegmentPrompted, d, t);
            segment_prompted_folder(frames, &pair, out, config, session, &step).map_err(
                |source| StageError::Prompted {
                    scene,
                    source: Box::new(source),
                },
            )?;
        }
    }
    Ok(())
}

fn log_making(scene: &Path, input: SceneInput, frames: &Path, model: &Path) {
    log::info!(
        "{} has no {}/: making it from {} with {}",
        scene.display(),
        input.folder(),
        frames.display(),
        model.display()
    );
}
