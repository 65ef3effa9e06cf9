//! The VGGT reconstructor (akretz/vggt-onnx's export): `input_images` S×3×H×W or 1×S×3×H×W
//! float in [0, 1] → `pose_enc` 1×S×9, `world_points` 1×S×H×W×3 with `world_points_conf`
//! 1×S×H×W, and `depth` 1×S×H×W×1 with `depth_conf` 1×S×H×W (the leading 1 optional).

use super::session::{Model, OutputTensor};
use super::InferError;
use crate::method::reconstruct::{
    decode_pose_encoding, unproject_depth, vggt_conf_logit, ChunkPrediction, POSE_ENCODING_LEN,
};

/// The pose output every VGGT graph has.
pub const VGGT_POSE_OUTPUT: &str = "pose_enc";
/// The point head's outputs (preferred).
pub const VGGT_POINT_OUTPUTS: [&str; 2] = ["world_points", "world_points_conf"];
/// The depth head's outputs (unprojected when the point head is absent).
pub const VGGT_DEPTH_OUTPUTS: [&str; 2] = ["depth", "depth_conf"];

/// Which head gives the points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Head {
    Points,
    Depth,
}

/// A loaded VGGT model, its signature checked.
#[derive(Debug)]
pub struct VggtModel {
    model: Model,
    input: String,
    dims: Vec<i64>,
    head: Head,
}

/// `t`'s dims with an optional leading batch 1 and, when `unit_tail`, an optional trailing 1
/// removed, compared with `core`.
fn fits(t: &OutputTensor, core: &[i64], unit_tail: bool) -> bool {
    let mut d: &[i64] = &t.dims;
    if d.len() > core.len() && d.first() == Some(&1) {
        d = &d[1..];
    }
    if unit_tail && d.len() == core.len() + 1 && d.last() == Some(&1) {
        d = &d[..d.len() - 1];
    }
    d == core && t.data.len() == core.iter().product::<i64>().max(0) as usize
}

impl VggtModel {
    /// Checks a loaded model's signature: one float input of rank 4 (S×3×H×W) or 5
    /// (1×S×3×H×W) with 3 channels, float `pose_enc` and either `world_points` with
    /// `world_points_conf` or `depth` with `depth_conf`.
    pub fn from_model(model: Model) -> Result<VggtModel, InferError> {
        let [input] = model.inputs() else {
            return Err(model.signature_error(format!(
                "a VGGT model takes exactly one input (frames S×3×H×W), this one takes {}",
                model.inputs().len()
            )));
        };
        let (name, dims) = (input.name.clone(), input.dims.clone());
        let rank_ok = dims.len() == 4 || (dims.len() == 5 && (dims[0] == 1 || dims[0] < 0));
        let ch = dims.len().wrapping_sub(3);
        if !rank_ok || !(dims[ch] == 3 || dims[ch] < 0) || input.element_type != "f32" {
            return Err(model.signature_error(format!(
                "input {name:?} is {} {dims:?}; a VGGT model takes float32 frames S×3×H×W or \
                 1×S×3×H×W",
                input.element_type
            )));
        }
        let float = |n: &str| {
            model
                .outputs()
                .iter()
                .any(|o| o.name == n && o.element_type == "f32")
        };
        let head = if VGGT_POINT_OUTPUTS.iter().all(|n| float(n)) {
            Head::Points
        } else if VGGT_DEPTH_OUTPUTS.iter().all(|n| float(n)) {
            Head::Depth
        } else {
            return Err(model.signature_error(format!(
                "no float32 {VGGT_POINT_OUTPUTS:?} or {VGGT_DEPTH_OUTPUTS:?} outputs"
            )));
        };
        if !float(VGGT_POSE_OUTPUT) {
            return Err(model.signature_error(format!("no float32 {VGGT_POSE_OUTPUT:?} output")));
        }
        Ok(VggtModel {
            model,
            input: name,
            dims,
            head,
        })
    }

    /// The underlying session.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// `(width, height)` when the model was exported with a fixed image size.
    pub fn fixed_size(&self) -> Option<(usize, usize)> {
        let n = self.dims.len();
        let (h, w) = (self.dims[n - 2], self.dims[n - 1]);
        (h > 0 && w > 0).then_some((w as usize, h as usize))
    }

    /// The frame count when the model was exported with a fixed one.
    pub fn fixed_frames(&self) -> Option<usize> {
        let s = self.dims[self.dims.len() - 4];
        (s > 0).then_some(s as usize)
    }

    /// Whether the points come from the depth head (no `world_points` output).
    pub fn uses_depth(&self) -> bool {
        self.head == Head::Depth
    }

    /// Runs one chunk (`frames` N×3×H×W row-major, values in [0, 1]); returns the chunk's
    /// poses and points in its first frame's camera frame and each frame's `[fx, fy, cx, cy]`
    /// from the field of view.
    pub fn predict(
        &mut self,
        frames: Vec<f32>,
        n: usize,
        width: usize,
        height: usize,
    ) -> Result<(ChunkPrediction, Vec<[f64; 4]>), InferError> {
        let dims: Vec<usize> = match self.dims.len() {
            4 => vec![n, 3, height, width],
            _ => vec![1, n, 3, height, width],
        };
        let [values, conf_name] = match self.head {
            Head::Points => VGGT_POINT_OUTPUTS,
            Head::Depth => VGGT_DEPTH_OUTPUTS,
        };
        let input = self.input.clone();
        let out = self.model.run(
            &input,
            &dims,
            frames,
            &[VGGT_POSE_OUTPUT, values, conf_name],
        )?;
        let [enc, vals, conf] = <[OutputTensor; 3]>::try_from(out).map_err(|_| {
            self.model
                .signature_error("the model returned too few outputs".to_string())
        })?;
        let (n64, h64, w64) = (n as i64, height as i64, width as i64);
        let shape_err = |what: &str, t: &OutputTensor| {
            self.model.signature_error(format!(
                "output {what:?} has shape {:?} for {n} frames of {width}×{height}",
                t.dims
            ))
        };
        if !fits(&enc, &[n64, POSE_ENCODING_LEN as i64], false) {
            return Err(shape_err(VGGT_POSE_OUTPUT, &enc));
        }
        let vals_ok = match self.head {
            Head::Points => fits(&vals, &[n64, h64, w64, 3], false),
            Head::Depth => fits(&vals, &[n64, h64, w64], true),
        };
        if !vals_ok {
            return Err(shape_err(values, &vals));
        }
        if !fits(&conf, &[n64, h64, w64], true) {
            return Err(shape_err(conf_name, &conf));
        }
        let mut poses = Vec::with_capacity(n);
        let mut intrinsics = Vec::with_capacity(n);
        for (i, e) in enc.data.chunks_exact(POSE_ENCODING_LEN).enumerate() {
            let mut e64 = [0.0; POSE_ENCODING_LEN];
            for (d, s) in e64.iter_mut().zip(e) {
                *d = f64::from(*s);
            }
            let cam = decode_pose_encoding(&e64, width, height).ok_or_else(|| {
                self.model.signature_error(format!(
                    "pose_enc of frame {i} of the chunk is not a camera (non-finite, zero \
                     quaternion or field of view outside (0, π)): {e:?}"
                ))
            })?;
            poses.push(cam.pose);
            intrinsics.push(cam.intrinsics);
        }
        let points = match self.head {
            Head::Points => vals
                .data
                .chunks_exact(3)
                .map(|p| [p[0], p[1], p[2]])
                .collect(),
            Head::Depth => {
                let px = width * height;
                let mut pts = Vec::with_capacity(n * px);
                for (i, d) in vals.data.chunks_exact(px).enumerate() {
                    pts.extend(unproject_depth(d, &poses[i], intrinsics[i], width, height));
                }
                pts
            }
        };
        let pred = ChunkPrediction {
            width,
            height,
            points,
            conf_logits: conf.data.iter().map(|&c| vggt_conf_logit(c)).collect(),
            poses,
        };
        Ok((pred, intrinsics))
    }
}
