//! The Pi3-style reconstructor: `imgs` B×N×3×H×W float in [0, 1] → `points` B×N×H×W×3 (world),
//! `conf` B×N×H×W×1 (logits), `camera_poses` B×N×4×4 (camera-to-world, OpenCV axes).

use super::session::{Model, OutputTensor};
use super::{InferError, SessionConfig};
use crate::method::camera::Pose;
use crate::method::reconstruct::ChunkPrediction;
use nalgebra::Matrix4;
use std::path::Path;

/// The outputs atoll reads, by name; others (`local_points`, ...) are ignored.
pub const PI3_OUTPUTS: [&str; 3] = ["points", "conf", "camera_poses"];

/// A loaded Pi3-style model, its signature checked.
#[derive(Debug)]
pub struct Pi3Model {
    model: Model,
    input: String,
    dims: Vec<i64>,
}

impl Pi3Model {
    /// Loads and checks the model: one float input of rank 5 with 3 channels at axis 2, and
    /// float outputs `points`, `conf` and `camera_poses`.
    ///
    /// ```no_run
    /// use atoll::infer::{Pi3Model, SessionConfig};
    /// let m = Pi3Model::load("pi3.onnx".as_ref(), &SessionConfig::default()).unwrap();
    /// println!("fixed input size: {:?}", m.fixed_size());
    /// ```
    pub fn load(path: &Path, config: &SessionConfig) -> Result<Pi3Model, InferError> {
        Pi3Model::from_model(Model::load(path, config)?)
    }

    /// Checks a loaded model's signature, as [`Pi3Model::load`] does.
    pub fn from_model(model: Model) -> Result<Pi3Model, InferError> {
        let [input] = model.inputs() else {
            return Err(model.signature_error(format!(
                "a Pi3-style model takes exactly one input (frames B×N×3×H×W), this one takes {}",
                model.inputs().len()
            )));
        };
        let (name, dims) = (input.name.clone(), input.dims.clone());
        if dims.len() != 5 || !(dims[2] == 3 || dims[2] < 0) || input.element_type != "f32" {
            return Err(model.signature_error(format!(
                "input {name:?} is {} {:?}; a Pi3-style model takes float32 frames of rank 5, \
                 B×N×3×H×W",
                input.element_type, dims
            )));
        }
        for want in PI3_OUTPUTS {
            match model.outputs().iter().find(|o| o.name == want) {
                Some(o) if o.element_type == "f32" => {}
                Some(o) => {
                    return Err(model.signature_error(format!(
                        "output {want:?} is {}, expected float32",
                        o.element_type
                    )))
                }
                None => {
                    let names: Vec<&str> =
                        model.outputs().iter().map(|o| o.name.as_str()).collect();
                    return Err(model.signature_error(format!(
                        "no output named {want:?}; the model's outputs are {names:?} and atoll \
                         needs {PI3_OUTPUTS:?}"
                    )));
                }
            }
        }
        Ok(Pi3Model {
            model,
            input: name,
            dims,
        })
    }

    /// The underlying session.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// `(width, height)` when the model was exported with a fixed image size.
    pub fn fixed_size(&self) -> Option<(usize, usize)> {
        let (h, w) = (self.dims[3], self.dims[4]);
        (h > 0 && w > 0).then_some((w as usize, h as usize))
    }

    /// The frame count when the model was exported with a fixed one.
    pub fn fixed_frames(&self) -> Option<usize> {
        (self.dims[1] > 0).then_some(self.dims[1] as usize)
    }

    /// Runs one chunk: `frames` is N×3×H×W row-major, values in [0, 1].
    pub fn predict(
        &mut self,
        frames: Vec<f32>,
        n: usize,
        width: usize,
        height: usize,
    ) -> Result<ChunkPrediction, InferError> {
        let dims = [1, n, 3, height, width];
        let input = self.input.clone();
        let out = self.model.run(&input, &dims, frames, &PI3_OUTPUTS)?;
        let [points, conf, poses] = <[OutputTensor; 3]>::try_from(out).map_err(|_| {
            self.model
                .signature_error("the model returned too few outputs".to_string())
        })?;
        let (n64, h64, w64) = (n as i64, height as i64, width as i64);
        let px = n * width * height;
        let check = |what: &str, t: &OutputTensor, ok: bool| {
            if ok && t.data.len() == t.dims.iter().product::<i64>().max(0) as usize {
                Ok(())
            } else {
                Err(self.model.signature_error(format!(
                    "output {what:?} has shape {:?} for {n} frames of {width}×{height}",
                    t.dims
                )))
            }
        };
        check(
            "points",
            &points,
            points.dims == [1, n64, h64, w64, 3] && points.data.len() == px * 3,
        )?;
        check(
            "conf",
            &conf,
            (conf.dims == [1, n64, h64, w64, 1] || conf.dims == [1, n64, h64, w64])
                && conf.data.len() == px,
        )?;
        check(
            "camera_poses",
            &poses,
            poses.dims == [1, n64, 4, 4] && poses.data.len() == n * 16,
        )?;
        let mut cam = Vec::with_capacity(n);
        for (i, m) in poses.data.chunks_exact(16).enumerate() {
            if !m.iter().all(|v| v.is_finite()) {
                return Err(self.model.signature_error(format!(
                    "camera_poses of frame {i} of the chunk is not finite"
                )));
            }
            let m: Vec<f64> = m.iter().map(|&v| f64::from(v)).collect();
            cam.push(Pose::from_matrix(&Matrix4::from_row_slice(&m)));
        }
        Ok(ChunkPrediction {
            width,
            height,
            points: points
                .data
                .chunks_exact(3)
                .map(|p| [p[0], p[1], p[2]])
                .collect(),
            conf_logits: conf.data,
            poses: cam,
        })
    }
}
