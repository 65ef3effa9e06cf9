//! Which SAM-family export a pair of graphs is, from their input and output names: samexporter's
//! SAM, a SAM 2 export, or EfficientSAM's own. Pure: works on the declared tensors.

use super::geometry::{ImageSpec, Letterbox, IMAGENET};
use crate::infer::TensorInfo;

/// A promptable segmenter's family, which fixes its tensors and preprocessing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    /// Segment Anything as samexporter (or SAM's own `export_onnx_model`) writes it.
    Sam,
    /// Segment Anything 2 (samexporter's SAM 2 export and those with its tensor names).
    Sam2,
    /// EfficientSAM's `efficient_sam_vit{t,s}_encoder.onnx` / `_decoder.onnx`.
    EfficientSam,
}

impl Family {
    /// `sam`, `sam2` or `efficientsam`, as `inference.json` names it.
    pub fn name(self) -> &'static str {
        match self {
            Family::Sam => "sam",
            Family::Sam2 => "sam2",
            Family::EfficientSam => "efficientsam",
        }
    }

    /// The tensors this family's graphs must have (inputs and outputs by name), as one line.
    pub fn expects(self) -> &'static str {
        match self {
            Family::Sam => {
                "SAM (samexporter): encoder input input_image (H×W×3) or images (1×3×1024×1024), \
                 output image_embeddings; decoder inputs image_embeddings, point_coords, \
                 point_labels, mask_input, has_mask_input, orig_im_size, outputs masks, \
                 iou_predictions"
            }
            Family::Sam2 => {
                "SAM 2: encoder input image (1×3×1024×1024), outputs high_res_feats_0, \
                 high_res_feats_1, image_embed; decoder inputs image_embed, high_res_feats_0, \
                 high_res_feats_1, point_coords, point_labels, mask_input, has_mask_input, \
                 outputs masks, iou_predictions"
            }
            Family::EfficientSam => {
                "EfficientSAM: encoder input batched_images (1×3×H×W), output \
                 image_embeddings; decoder inputs image_embeddings, batched_point_coords, \
                 batched_point_labels, orig_im_size, outputs output_masks, iou_predictions"
            }
        }
    }

    /// The tensors that identify the family: encoder inputs (any one of), encoder outputs,
    /// decoder inputs, decoder outputs (all of).
    fn names(self) -> [&'static [&'static str]; 4] {
        match self {
            Family::Sam => [
                &["input_image", "images"],
                &["image_embeddings"],
                &[
                    "image_embeddings",
                    "point_coords",
                    "point_labels",
                    "mask_input",
                    "has_mask_input",
                    "orig_im_size",
                ],
                &["masks", "iou_predictions"],
            ],
            Family::Sam2 => [
                &["image"],
                &["high_res_feats_0", "high_res_feats_1", "image_embed"],
                &[
                    "image_embed",
                    "high_res_feats_0",
                    "high_res_feats_1",
                    "point_coords",
                    "point_labels",
                    "mask_input",
                    "has_mask_input",
                ],
                &["masks", "iou_predictions"],
            ],
            Family::EfficientSam => [
                &["batched_images"],
                &["image_embeddings"],
                &[
                    "image_embeddings",
                    "batched_point_coords",
                    "batched_point_labels",
                    "orig_im_size",
                ],
                &["output_masks", "iou_predictions"],
            ],
        }
    }
}

/// The declared tensors of one graph.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Signature {
    /// Inputs.
    pub inputs: Vec<TensorInfo>,
    /// Outputs.
    pub outputs: Vec<TensorInfo>,
}

impl Signature {
    fn has_input(&self, name: &str) -> bool {
        self.inputs.iter().any(|t| t.name == name)
    }
    fn has_output(&self, name: &str) -> bool {
        self.outputs.iter().any(|t| t.name == name)
    }
    /// The input called `name`.
    pub fn input(&self, name: &str) -> Option<&TensorInfo> {
        self.inputs.iter().find(|t| t.name == name)
    }
    fn describe(&self) -> String {
        let names = |v: &[TensorInfo]| {
            v.iter()
                .map(|t| format!("{} {:?}", t.name, t.dims))
                .collect::<Vec<_>>()
                .join(", ")
        };
        format!(
            "inputs [{}], outputs [{}]",
            names(&self.inputs),
            names(&self.outputs)
        )
    }
}

/// A detected pair of graphs: the family and how the encoder wants its image.
#[derive(Debug, Clone, PartialEq)]
pub struct Detected {
    /// The family.
    pub family: Family,
    /// The encoder's image input name.
    pub image_input: String,
    /// Whether that input is samexporter's preprocessing `input_image` (H×W×3, 0..255, padded
    /// in the graph).
    pub hwc: bool,
}

impl Detected {
    /// The encoder's image layout for a frame of `width × height` pixels.
    ///
    /// ```
    /// use atoll::method::prompt::{Detected, Family};
    /// let d = Detected { family: Family::Sam2, image_input: "image".into(), hwc: false };
    /// let spec = d.image_spec(1920, 1080);
    /// assert_eq!(spec.letterbox.scaled, (1024, 1024)); // SAM 2 stretches to the square
    /// ```
    pub fn image_spec(&self, width: u32, height: u32) -> ImageSpec {
        match self.family {
            Family::Sam => ImageSpec {
                letterbox: Letterbox::long_side(width, height, SAM_SIDE),
                hwc: self.hwc,
                scale_255: self.hwc,
                // With `input_image` the graph normalises (0..255 units) and pads.
                normalise: (!self.hwc).then_some(IMAGENET),
                pad: !self.hwc,
            },
            Family::Sam2 => ImageSpec {
                letterbox: Letterbox::square(width, height, SAM_SIDE),
                hwc: false,
                scale_255: false,
                normalise: Some(IMAGENET),
                pad: false,
            },
            Family::EfficientSam => ImageSpec {
                letterbox: Letterbox::native(width, height),
                hwc: false,
                scale_255: false,
                normalise: None,
                pad: false,
            },
        }
    }

    /// A frame point (continuous pixels) as the decoder's `point_coords` want it. SAM and
    /// SAM 2 take the input image's pixel index (their prompt encoders add 0.5); EfficientSAM
    /// takes frame pixels (it rescales by `orig_im_size` itself).
    ///
    /// ```
    /// use atoll::method::prompt::{Detected, Family};
    /// let d = Detected { family: Family::Sam, image_input: "images".into(), hwc: false };
    /// let p = d.point_coords([112.5, 56.5], 224, 112);
    /// assert!((p[0] - 513.786).abs() < 1e-3 && (p[1] - 257.786).abs() < 1e-3);
    /// let back = d.frame_point(p, 224, 112);
    /// assert!((back[0] - 112.5).abs() < 1e-9 && (back[1] - 56.5).abs() < 1e-9);
    /// ```
    pub fn point_coords(&self, frame_xy: [f64; 2], width: u32, height: u32) -> [f64; 2] {
        let m = self.image_spec(width, height).letterbox.to_model(frame_xy);
        match self.family {
            Family::Sam | Family::Sam2 => [m[0] - 0.5, m[1] - 0.5],
            Family::EfficientSam => m,
        }
    }

    /// The inverse of [`Detected::point_coords`].
    pub fn frame_point(&self, coords: [f64; 2], width: u32, height: u32) -> [f64; 2] {
        let m = match self.family {
            Family::Sam | Family::Sam2 => [coords[0] + 0.5, coords[1] + 0.5],
            Family::EfficientSam => coords,
        };
        self.image_spec(width, height).letterbox.to_frame(m)
    }
}

/// The input side of SAM's and SAM 2's image encoders, pixels.
pub const SAM_SIDE: u32 = 1024;

/// Finds the family whose tensor names both graphs have; the error is one line listing what
/// was found and what each family expects.
///
/// ```
/// use atoll::infer::TensorInfo;
/// use atoll::method::prompt::{detect_family, Family, Signature};
/// let t = |n: &str| TensorInfo { name: n.into(), element_type: "f32".into(), dims: vec![] };
/// let enc = Signature { inputs: vec![t("batched_images")], outputs: vec![t("image_embeddings")] };
/// let dec = Signature {
///     inputs: ["image_embeddings", "batched_point_coords", "batched_point_labels", "orig_im_size"]
///         .map(t).to_vec(),
///     outputs: vec![t("output_masks"), t("iou_predictions")],
/// };
/// assert_eq!(detect_family(&enc, &dec).unwrap().family, Family::EfficientSam);
/// let swapped = detect_family(&dec, &enc).unwrap_err();
/// assert!(swapped.contains("fit no SAM-family signature"), "{swapped}");
/// ```
pub fn detect_family(encoder: &Signature, decoder: &Signature) -> Result<Detected, String> {
    for family in [Family::Sam, Family::Sam2, Family::EfficientSam] {
        let [image, enc_out, dec_in, dec_out] = family.names();
        let Some(input) = image.iter().find_map(|n| encoder.input(n)) else {
            continue;
        };
        if enc_out.iter().all(|n| encoder.has_output(n))
            && dec_in.iter().all(|n| decoder.has_input(n))
            && dec_out.iter().all(|n| decoder.has_output(n))
        {
            return Ok(Detected {
                family,
                image_input: input.name.clone(),
                hwc: family == Family::Sam && input.dims.len() == 3,
            });
        }
    }
    let expected = [Family::Sam, Family::Sam2, Family::EfficientSam]
        .map(Family::expects)
        .join("; ");
    Err(format!(
        "the encoder and decoder fit no SAM-family signature: the encoder has {}, the decoder \
         has {}; expected {expected}",
        encoder.describe(),
        decoder.describe()
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sig(inputs: &[&str], outputs: &[&str]) -> Signature {
        let t = |n: &&str| TensorInfo {
            name: n.to_string(),
            element_type: "f32".into(),
            dims: vec![1, 3, 1024, 1024],
        };
        Signature {
            inputs: inputs.iter().map(t).collect(),
            outputs: outputs.iter().map(t).collect(),
        }
    }

    #[test]
    fn each_family_is_found_by_its_names() {
        let sam_dec = sig(
            &[
                "image_embeddings",
                "point_coords",
                "point_labels",
                "mask_input",
                "has_mask_input",
                "orig_im_size",
            ],
            &["masks", "iou_predictions", "low_res_masks"],
        );
        let d = detect_family(&sig(&["images"], &["image_embeddings"]), &sam_dec).unwrap();
        assert_eq!((d.family, d.hwc), (Family::Sam, false));
        let sam2_enc = sig(
            &["image"],
            &["high_res_feats_0", "high_res_feats_1", "image_embed"],
        );
        let sam2_dec = sig(
            &[
                "image_embed",
                "high_res_feats_0",
                "high_res_feats_1",
                "point_coords",
                "point_labels",
                "mask_input",
                "has_mask_input",
            ],
            &["masks", "iou_predictions"],
        );
        assert_eq!(
            detect_family(&sam2_enc, &sam2_dec).unwrap().family,
            Family::Sam2
        );
        // A SAM encoder with a SAM 2 decoder fits neither.
        let e = detect_family(&sig(&["images"], &["image_embeddings"]), &sam2_dec).unwrap_err();
        assert!(e.contains("inputs [images [1, 3, 1024, 1024]]"), "{e}");
        for f in [Family::Sam, Family::Sam2, Family::EfficientSam] {
            assert!(e.contains(f.expects()));
        }
    }

    #[test]
    fn point_coords_round_trip_for_every_family() {
        for family in [Family::Sam, Family::Sam2, Family::EfficientSam] {
            let d = Detected {
                family,
                image_input: String::new(),
                hwc: false,
            };
            for (w, h) in [(224, 112), (1920, 1080), (333, 517)] {
                let p = [f64::from(w) * 0.37 + 0.5, f64::from(h) * 0.61 + 0.5];
                let back = d.frame_point(d.point_coords(p, w, h), w, h);
                assert!((back[0] - p[0]).abs() < 1e-9 && (back[1] - p[1]).abs() < 1e-9);
            }
        }
    }
}
