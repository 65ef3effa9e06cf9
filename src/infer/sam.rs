//! A promptable SAM-family segmenter: an image encoder run once per frame and a mask decoder
//! run on its embeddings with point prompts. The family (SAM, SAM 2, EfficientSAM) is detected
//! from the graphs' tensor names ([`crate::method::prompt::detect_family`]).

use super::session::{InputValues, Model, NamedInput, OutputTensor};
use super::{InferError, SessionConfig};
use crate::method::prompt::{encoder_image, Detected, Family, Signature};
use image::RgbImage;
use std::path::Path;

/// One frame's encoder outputs, by name.
#[derive(Debug, Clone)]
pub struct Embeddings {
    outputs: Vec<(String, OutputTensor)>,
    /// The frame's `(width, height)`, pixels.
    pub frame: (u32, u32),
}

/// The decoder's candidate masks for one prompt: `count` logit grids of `width × height`
/// (row-major, one after another) and one predicted IoU each.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidates {
    /// Grid width, pixels.
    pub width: usize,
    /// Grid height, pixels.
    pub height: usize,
    /// All grids' logits.
    pub logits: Vec<f32>,
    /// One score per grid.
    pub scores: Vec<f32>,
}

impl Candidates {
    /// The logits of candidate `k`.
    pub fn grid(&self, k: usize) -> &[f32] {
        let n = self.width * self.height;
        &self.logits[k * n..(k + 1) * n]
    }
}

/// A loaded encoder and decoder pair, its family detected.
#[derive(Debug)]
pub struct PromptedSegmenter {
    encoder: Model,
    decoder: Model,
    detected: Detected,
}

fn signature(m: &Model) -> Signature {
    Signature {
        inputs: m.inputs().to_vec(),
        outputs: m.outputs().to_vec(),
    }
}

impl PromptedSegmenter {
    /// Loads both graphs and detects their family; a pair fitting none is an
    /// [`InferError::Signature`] naming what was found and what each family expects.
    ///
    /// ```no_run
    /// use atoll::infer::{PromptedSegmenter, SessionConfig};
    /// let s = PromptedSegmenter::load("sam_vit_b.encoder.onnx".as_ref(),
    ///     "sam_vit_b.decoder.onnx".as_ref(), &SessionConfig::default()).unwrap();
    /// println!("{}", s.detected().family.name());
    /// ```
    pub fn load(
        encoder: &Path,
        decoder: &Path,
        config: &SessionConfig,
    ) -> Result<PromptedSegmenter, InferError> {
        let encoder = Model::load(encoder, config)?;
        let decoder = Model::load(decoder, config)?;
        let detected = detect_family_of(&encoder, &decoder)?;
        Ok(PromptedSegmenter {
            encoder,
            decoder,
            detected,
        })
    }

    /// The detected family and image input.
    pub fn detected(&self) -> &Detected {
        &self.detected
    }

    /// The encoder session.
    pub fn encoder(&self) -> &Model {
        &self.encoder
    }

    /// Runs the encoder on one frame.
    pub fn encode(&mut self, img: &RgbImage) -> Result<Embeddings, InferError> {
        let spec = self.detected.image_spec(img.width(), img.height());
        let (values, dims) = encoder_image(img, &spec);
        let names: Vec<String> = self
            .encoder
            .outputs()
            .iter()
            .map(|t| t.name.clone())
            .collect();
        let wanted: Vec<&str> = names.iter().map(String::as_str).collect();
        let outputs = self.encoder.run_inputs(
            vec![NamedInput {
                name: self.detected.image_input.clone(),
                dims,
                values: InputValues::F32(values),
            }],
            &wanted,
        )?;
        Ok(Embeddings {
            outputs: names.into_iter().zip(outputs).collect(),
            frame: (img.width(), img.height()),
        })
    }

    /// Runs the decoder on a frame's embeddings with points in frame pixels (continuous) and
    /// labels (1 positive, 0 negative).
    pub fn decode(
        &mut self,
        emb: &Embeddings,
        points: &[[f64; 2]],
        labels: &[f32],
    ) -> Result<Candidates, InferError> {
        let (fw, fh) = emb.frame;
        let family = self.detected.family;
        let mut coords: Vec<f32> = Vec::new();
        let mut labs: Vec<f32> = labels.to_vec();
        let mut pts: Vec<[f64; 2]> = points.to_vec();
        if family == Family::EfficientSam {
            // The public export fixes one point per query (1×Q×1×2): keep the positive only.
            let fixed_one = self
                .decoder
                .inputs()
                .iter()
                .find(|t| t.name == "batched_point_coords")
                .is_some_and(|t| t.dims.get(2) == Some(&1));
            if fixed_one {
                pts.truncate(1);
                labs.truncate(1);
            }
        }
        for p in &pts {
            let c = self.detected.point_coords(*p, fw, fh);
            coords.extend([c[0] as f32, c[1] as f32]);
        }
        if family == Family::Sam {
            // SAM's ONNX decoder wants a padding point (label −1) when no box is given.
            coords.extend([0.0, 0.0]);
            labs.push(-1.0);
        }
        let n = labs.len();
        let mut feed = Vec::new();
        let embed = |name: &str| -> Result<NamedInput, InferError> {
            let t = emb
                .outputs
                .iter()
                .find(|(n, _)| n == name)
                .map(|(_, t)| t)
                .ok_or_else(|| {
                    self.encoder
                        .signature_error(format!("the encoder gives no output named {name:?}"))
                })?;
            Ok(NamedInput {
                name: name.to_string(),
                dims: t.dims.iter().map(|&d| d.max(0) as usize).collect(),
                values: InputValues::F32(t.data.clone()),
            })
        };
        let f32_input = |name: &str, dims: Vec<usize>, v: Vec<f32>| NamedInput {
            name: name.to_string(),
            dims,
            values: InputValues::F32(v),
        };
        match family {
            Family::Sam | Family::Sam2 => {
                if family == Family::Sam {
                    feed.push(embed("image_embeddings")?);
                } else {
                    for name in ["image_embed", "high_res_feats_0", "high_res_feats_1"] {
                        feed.push(embed(name)?);
                    }
                }
                feed.push(f32_input("point_coords", vec![1, n, 2], coords));
                feed.push(f32_input("point_labels", vec![1, n], labs));
                let side = self.mask_input_side();
                feed.push(f32_input(
                    "mask_input",
                    vec![1, 1, side, side],
                    vec![0.0; side * side],
                ));
                feed.push(f32_input("has_mask_input", vec![1], vec![0.0]));
                if self
                    .decoder
                    .inputs()
                    .iter()
                    .any(|t| t.name == "orig_im_size")
                {
                    feed.push(self.orig_im_size(fw, fh));
                }
            }
            Family::EfficientSam => {
                feed.push(embed("image_embeddings")?);
                feed.push(f32_input("batched_point_coords", vec![1, 1, n, 2], coords));
                feed.push(f32_input("batched_point_labels", vec![1, 1, n], labs));
                feed.push(self.orig_im_size(fw, fh));
            }
        }
        let (masks, scores) = match family {
            Family::EfficientSam => ("output_masks", "iou_predictions"),
            _ => ("masks", "iou_predictions"),
        };
        let mut out = self.decoder.run_inputs(feed, &[masks, scores])?;
        let (Some(s), Some(m)) = (out.pop(), out.pop()) else {
            return Err(self.decoder.signature_error("no outputs".to_string()));
        };
        let rank = m.dims.len();
        let (h, w) = if rank >= 2 {
            (
                m.dims[rank - 2].max(0) as usize,
                m.dims[rank - 1].max(0) as usize,
            )
        } else {
            (0, 0)
        };
        if h == 0 || w == 0 || m.data.len() != s.data.len() * h * w {
            return Err(self.decoder.signature_error(format!(
                "output {masks:?} has shape {:?} and {scores:?} {:?}; expected one H×W logit \
                 grid per score",
                m.dims, s.dims
            )));
        }
        Ok(Candidates {
            width: w,
            height: h,
            logits: m.data,
            scores: s.data,
        })
    }

    /// `mask_input`'s side: the declared one, else 256 (4 × the 64×64 embedding).
    fn mask_input_side(&self) -> usize {
        self.decoder
            .inputs()
            .iter()
            .find(|t| t.name == "mask_input")
            .and_then(|t| t.dims.last().copied())
            .filter(|&d| d > 0)
            .map_or(256, |d| d as usize)
    }

    /// `orig_im_size` = `[height, width]` in the element type the decoder declares.
    fn orig_im_size(&self, width: u32, height: u32) -> NamedInput {
        let ty = self
            .decoder
            .inputs()
            .iter()
            .find(|t| t.name == "orig_im_size")
            .map(|t| t.element_type.clone())
            .unwrap_or_default();
        let values = match ty.as_str() {
            "i64" => InputValues::I64(vec![i64::from(height), i64::from(width)]),
            "i32" => InputValues::I32(vec![height as i32, width as i32]),
            _ => InputValues::F32(vec![height as f32, width as f32]),
        };
        NamedInput {
            name: "orig_im_size".to_string(),
            dims: vec![2],
            values,
        }
    }
}

fn detect_family_of(encoder: &Model, decoder: &Model) -> Result<Detected, InferError> {
    crate::method::prompt::detect_family(&signature(encoder), &signature(decoder)).map_err(
        |problem| InferError::Signature {
            path: decoder.path().to_path_buf(),
            problem: format!("with encoder {}: {problem}", encoder.path().display()),
        },
    )
}
