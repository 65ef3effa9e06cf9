//! Which reconstructor a graph is, told from its outputs, and one type that runs either.

use super::session::{Model, TensorInfo};
use super::vggt::{VggtModel, VGGT_DEPTH_OUTPUTS, VGGT_POINT_OUTPUTS, VGGT_POSE_OUTPUT};
use super::{InferError, Pi3Model, SessionConfig, PI3_OUTPUTS};
use crate::method::reconstruct::ChunkPrediction;
use std::path::Path;

/// A reconstruction model family.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelKind {
    /// Pi3 (and Pi-Long): `points`, `conf`, `camera_poses`.
    Pi3,
    /// VGGT: `pose_enc` with `world_points` and `world_points_conf` (or `depth`, `depth_conf`).
    Vggt,
}

impl ModelKind {
    /// `pi3` or `vggt`, as `inference.json` records it.
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Pi3 => "pi3",
            ModelKind::Vggt => "vggt",
        }
    }

    /// Whether a graph with these outputs has every output this kind reads.
    pub fn fits(self, outputs: &[TensorInfo]) -> bool {
        let has = |n: &str| outputs.iter().any(|o| o.name == n);
        match self {
            ModelKind::Pi3 => PI3_OUTPUTS.iter().all(|n| has(n)),
            ModelKind::Vggt => {
                has(VGGT_POSE_OUTPUT)
                    && (VGGT_POINT_OUTPUTS.iter().all(|n| has(n))
                        || VGGT_DEPTH_OUTPUTS.iter().all(|n| has(n)))
            }
        }
    }
}

/// The kinds a graph's outputs fit.
///
/// ```
/// use atoll::infer::{detect_kinds, ModelKind, TensorInfo};
/// let out = |n: &str| TensorInfo { name: n.into(), element_type: "f32".into(), dims: vec![] };
/// let vggt = ["pose_enc", "depth", "depth_conf", "world_points", "world_points_conf"].map(out);
/// assert_eq!(detect_kinds(&vggt), vec![ModelKind::Vggt]);
/// assert_eq!(detect_kinds(&["points", "conf", "camera_poses"].map(out)), vec![ModelKind::Pi3]);
/// ```
pub fn detect_kinds(outputs: &[TensorInfo]) -> Vec<ModelKind> {
    [ModelKind::Pi3, ModelKind::Vggt]
        .into_iter()
        .filter(|k| k.fits(outputs))
        .collect()
}

/// What each kind expects, for error messages.
fn expectations() -> String {
    format!(
        "a Pi3 model returns {PI3_OUTPUTS:?}, a VGGT model returns {VGGT_POSE_OUTPUT:?} with \
         {VGGT_POINT_OUTPUTS:?} or {VGGT_DEPTH_OUTPUTS:?}"
    )
}

/// One chunk's result from a [`Reconstructor`].
#[derive(Debug, Clone, PartialEq)]
pub struct ChunkOutput {
    /// Poses, points and confidences.
    pub prediction: ChunkPrediction,
    /// VGGT's per-frame `[fx, fy, cx, cy]` from the pose encoding (pixels at the model input
    /// size); `None` for Pi3, whose are recovered from the points by
    /// [`crate::method::reconstruct::estimate_intrinsics`].
    pub intrinsics: Option<Vec<[f64; 4]>>,
}

/// A loaded reconstruction model of either kind.
#[derive(Debug)]
pub enum Reconstructor {
    /// A Pi3-style model.
    Pi3(Pi3Model),
    /// A VGGT model.
    Vggt(VggtModel),
}

impl Reconstructor {
    /// Loads `path` and picks its kind: `kind` when given (refused when the outputs do not fit
    /// it), else the one kind its outputs fit (refused when none or both fit, the message
    /// listing the outputs and what each kind expects).
    ///
    /// ```no_run
    /// use atoll::infer::{Reconstructor, SessionConfig};
    /// let m = Reconstructor::load("vggt.onnx".as_ref(), &SessionConfig::default(), None).unwrap();
    /// println!("{}", m.kind().name());
    /// ```
    pub fn load(
        path: &Path,
        config: &SessionConfig,
        kind: Option<ModelKind>,
    ) -> Result<Reconstructor, InferError> {
        let model = Model::load(path, config)?;
        let names: Vec<&str> = model.outputs().iter().map(|o| o.name.as_str()).collect();
        let found = detect_kinds(model.outputs());
        let kind = match (kind, found.as_slice()) {
            (Some(k), _) if found.contains(&k) => k,
            (Some(k), _) => {
                return Err(model.signature_error(format!(
                    "--model-kind {} but the graph's outputs are {names:?}; {}",
                    k.name(),
                    expectations()
                )))
            }
            (None, [k]) => *k,
            (None, []) => {
                return Err(model.signature_error(format!(
                    "neither a Pi3 nor a VGGT graph: its outputs are {names:?}; {}",
                    expectations()
                )))
            }
            (None, _) => {
                return Err(model.signature_error(format!(
                    "the outputs {names:?} fit both Pi3 and VGGT; pass --model-kind pi3 or \
                     --model-kind vggt"
                )))
            }
        };
        Ok(match kind {
            ModelKind::Pi3 => Reconstructor::Pi3(Pi3Model::from_model(model)?),
            ModelKind::Vggt => Reconstructor::Vggt(VggtModel::from_model(model)?),
        })
    }

    /// The model's kind.
    pub fn kind(&self) -> ModelKind {
        match self {
            Reconstructor::Pi3(_) => ModelKind::Pi3,
            Reconstructor::Vggt(_) => ModelKind::Vggt,
        }
    }

    /// The underlying session.
    pub fn model(&self) -> &Model {
        match self {
            Reconstructor::Pi3(m) => m.model(),
            Reconstructor::Vggt(m) => m.model(),
        }
    }

    /// `(width, height)` when the model was exported with a fixed image size.
    pub fn fixed_size(&self) -> Option<(usize, usize)> {
        match self {
            Reconstructor::Pi3(m) => m.fixed_size(),
            Reconstructor::Vggt(m) => m.fixed_size(),
        }
    }

    /// The frame count when the model was exported with a fixed one.
    pub fn fixed_frames(&self) -> Option<usize> {
        match self {
            Reconstructor::Pi3(m) => m.fixed_frames(),
            Reconstructor::Vggt(m) => m.fixed_frames(),
        }
    }

    /// Runs one chunk (`frames` N×3×H×W row-major, values in [0, 1]).
    pub fn predict(
        &mut self,
        frames: Vec<f32>,
        n: usize,
        width: usize,
        height: usize,
    ) -> Result<ChunkOutput, InferError> {
        Ok(match self {
            Reconstructor::Pi3(m) => ChunkOutput {
                prediction: m.predict(frames, n, width, height)?,
                intrinsics: None,
            },
            Reconstructor::Vggt(m) => {
                let (prediction, k) = m.predict(frames, n, width, height)?;
                ChunkOutput {
                    prediction,
                    intrinsics: Some(k),
                }
            }
        })
    }
}
