//! The binary segmenter: one float image 1×3×H×W in, one float logit map out (1×1×H×W, 1×H×W or
//! H×W; positive = island).

use super::session::Model;
use super::{InferError, SessionConfig};
use std::path::Path;

/// Logits at the model's input size, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmenterLogits {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// One logit per pixel.
    pub data: Vec<f32>,
}

/// A loaded segmenter, its signature checked.
#[derive(Debug)]
pub struct Segmenter {
    model: Model,
    input: String,
    output: String,
    dims: Vec<i64>,
}

impl Segmenter {
    /// Loads and checks the model: one float32 input of rank 4 (1×3×H×W) and a float32 first
    /// output (the logits).
    ///
    /// ```no_run
    /// use atoll::infer::{Segmenter, SessionConfig};
    /// let s = Segmenter::load("sam_island.onnx".as_ref(), &SessionConfig::default()).unwrap();
    /// println!("fixed input size: {:?}", s.fixed_size());
    /// ```
    pub fn load(path: &Path, config: &SessionConfig) -> Result<Segmenter, InferError> {
        let model = Model::load(path, config)?;
        let [input] = model.inputs() else {
            return Err(model.signature_error(format!(
                "a segmenter takes exactly one input (an image 1×3×H×W), this one takes {}",
                model.inputs().len()
            )));
        };
        let dims = input.dims.clone();
        if dims.len() != 4
            || !(dims[0] == 1 || dims[0] < 0)
            || !(dims[1] == 3 || dims[1] < 0)
            || input.element_type != "f32"
        {
            return Err(model.signature_error(format!(
                "input {:?} is {} {:?}; a segmenter takes one float32 image of rank 4, 1×3×H×W",
                input.name, input.element_type, dims
            )));
        }
        let input = input.name.clone();
        let Some(out) = model.outputs().first() else {
            return Err(model.signature_error("the model has no output".to_string()));
        };
        if out.element_type != "f32" {
            return Err(model.signature_error(format!(
                "output {:?} is {}, expected float32 logits",
                out.name, out.element_type
            )));
        }
        let output = out.name.clone();
        Ok(Segmenter {
            model,
            input,
            output,
            dims,
        })
    }

    /// The underlying session.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// `(width, height)` when the model was exported with a fixed image size.
    pub fn fixed_size(&self) -> Option<(usize, usize)> {
        let (h, w) = (self.dims[2], self.dims[3]);
        (h > 0 && w > 0).then_some((w as usize, h as usize))
    }

    /// Runs one image, 3×H×W row-major, already normalised.
    pub fn logits(
        &mut self,
        image: Vec<f32>,
        width: usize,
        height: usize,
    ) -> Result<SegmenterLogits, InferError> {
        let input = self.input.clone();
        let output = self.output.clone();
        let mut out = self
            .model
            .run(&input, &[1, 3, height, width], image, &[&output])?;
        let Some(t) = out.pop() else {
            return Err(self.model.signature_error("no output".to_string()));
        };
        let rank = t.dims.len();
        let ok = rank >= 2
            && t.dims[rank - 2] == height as i64
            && t.dims[rank - 1] == width as i64
            && t.dims[..rank - 2].iter().all(|&d| d == 1)
            && t.data.len() == width * height;
        if !ok {
            return Err(self.model.signature_error(format!(
                "output {output:?} has shape {:?} for a {width}×{height} input; expected \
                 1×1×H×W, 1×H×W or H×W logits",
                t.dims
            )));
        }
        Ok(SegmenterLogits {
            width,
            height,
            data: t.data,
        })
    }
}
