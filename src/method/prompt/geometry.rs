//! Frame ↔ model coordinates of a SAM-family encoder, the encoder's input image, and a mask
//! grid read back at the frame's size. Pure computation.

use crate::method::mask::Mask;
use image::imageops::FilterType;
use image::RgbImage;

/// How a frame is placed in a model's input image: resized to `scaled` pixels, laid at the top
/// left of an `input`-sized image (the rest padding).
///
/// Coordinates are continuous pixels: pixel `(u, v)` covers `[u, u + 1) × [v, v + 1)`, its
/// centre is `(u + 0.5, v + 0.5)`, in the frame as in the model's input.
///
/// ```
/// use atoll::method::prompt::Letterbox;
/// // SAM: the long side to 1024, the short side scaled alike and padded to 1024.
/// let b = Letterbox::long_side(1920, 1080, 1024);
/// assert_eq!((b.scaled, b.input), ((1024, 576), (1024, 1024)));
/// let m = b.to_model([960.0, 540.0]);
/// assert!((m[0] - 512.0).abs() < 1e-9 && (m[1] - 288.0).abs() < 1e-9);
/// let f = b.to_frame(m);
/// assert!((f[0] - 960.0).abs() < 1e-9 && (f[1] - 540.0).abs() < 1e-9);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Letterbox {
    /// The frame's `(width, height)`, pixels.
    pub frame: (u32, u32),
    /// The frame's size once resized into the model input, pixels.
    pub scaled: (u32, u32),
    /// The model input's `(width, height)`, pixels (padding right and below the frame).
    pub input: (u32, u32),
}

impl Letterbox {
    /// SAM's `ResizeLongestSide`: the long side becomes `side`, the short one
    /// `round(short · side / long)`, padded to `side × side`.
    pub fn long_side(width: u32, height: u32, side: u32) -> Letterbox {
        let (w, h) = (width.max(1), height.max(1));
        let scale = f64::from(side) / f64::from(w.max(h));
        let round = |x: u32| ((f64::from(x) * scale + 0.5).floor() as u32).clamp(1, side);
        Letterbox {
            frame: (w, h),
            scaled: (round(w), round(h)),
            input: (side, side),
        }
    }

    /// SAM 2's transform: the frame stretched to `side × side`, no padding.
    pub fn square(width: u32, height: u32, side: u32) -> Letterbox {
        Letterbox {
            frame: (width.max(1), height.max(1)),
            scaled: (side, side),
            input: (side, side),
        }
    }

    /// The frame as it is (EfficientSAM's encoder resizes inside the graph).
    pub fn native(width: u32, height: u32) -> Letterbox {
        let frame = (width.max(1), height.max(1));
        Letterbox {
            frame,
            scaled: frame,
            input: frame,
        }
    }

    fn scale(&self) -> (f64, f64) {
        (
            f64::from(self.scaled.0) / f64::from(self.frame.0),
            f64::from(self.scaled.1) / f64::from(self.frame.1),
        )
    }

    /// A frame point (continuous pixels) in the model input's continuous pixels.
    pub fn to_model(&self, frame_xy: [f64; 2]) -> [f64; 2] {
        let (sx, sy) = self.scale();
        [frame_xy[0] * sx, frame_xy[1] * sy]
    }

    /// A model-input point (continuous pixels) in the frame's continuous pixels.
    pub fn to_frame(&self, model_xy: [f64; 2]) -> [f64; 2] {
        let (sx, sy) = self.scale();
        [model_xy[0] / sx, model_xy[1] / sy]
    }
}

/// How an encoder wants its image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImageSpec {
    /// Where the frame goes in the input.
    pub letterbox: Letterbox,
    /// `H×W×3` (samexporter's `input_image`, padded in the graph) instead of `1×3×H×W`.
    pub hwc: bool,
    /// Values 0..255 instead of 0..1 (before any normalisation).
    pub scale_255: bool,
    /// `(mean, std)` per channel, in the units of the values, applied before padding.
    pub normalise: Option<([f32; 3], [f32; 3])>,
    /// Pad to `letterbox.input` (zeros after normalisation); else the tensor is `scaled`.
    pub pad: bool,
}

/// ImageNet mean and std of RGB in [0, 1], which SAM and SAM 2 normalise with.
pub const IMAGENET: ([f32; 3], [f32; 3]) = ([0.485, 0.456, 0.406], [0.229, 0.224, 0.225]);

/// The encoder's input tensor for `img`: values and dimensions.
///
/// ```
/// use atoll::method::prompt::{encoder_image, ImageSpec, Letterbox};
/// let img = image::RgbImage::from_pixel(4, 2, image::Rgb([255, 0, 0]));
/// let spec = ImageSpec { letterbox: Letterbox::long_side(4, 2, 8), hwc: false,
///     scale_255: false, normalise: None, pad: true };
/// let (values, dims) = encoder_image(&img, &spec);
/// assert_eq!(dims, vec![1, 3, 8, 8]);
/// assert_eq!((values[0], values[8 * 4]), (1.0, 0.0)); // red frame above, padding below
/// ```
pub fn encoder_image(img: &RgbImage, spec: &ImageSpec) -> (Vec<f32>, Vec<usize>) {
    let (sw, sh) = spec.letterbox.scaled;
    let resized;
    let src = if (img.width(), img.height()) == (sw, sh) {
        img
    } else {
        resized = image::imageops::resize(img, sw, sh, FilterType::Triangle);
        &resized
    };
    let (w, h) = if spec.pad {
        (
            spec.letterbox.input.0 as usize,
            spec.letterbox.input.1 as usize,
        )
    } else {
        (sw as usize, sh as usize)
    };
    let unit = if spec.scale_255 { 255.0 } else { 1.0 };
    let mut values = vec![0.0f32; 3 * w * h];
    for (x, y, px) in src.enumerate_pixels() {
        let (x, y) = (x as usize, y as usize);
        if x >= w || y >= h {
            continue;
        }
        for c in 0..3 {
            let mut v = f32::from(px.0[c]) / 255.0 * unit;
            if let Some((mean, std)) = spec.normalise {
                v = (v - mean[c]) / std[c];
            }
            let i = if spec.hwc {
                (y * w + x) * 3 + c
            } else {
                c * w * h + y * w + x
            };
            values[i] = v;
        }
    }
    let dims = if spec.hwc {
        vec![h, w, 3]
    } else {
        vec![1, 3, h, w]
    };
    (values, dims)
}

/// What a decoder's mask grid spans.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GridCover {
    /// The frame (a decoder that resizes to `orig_im_size`).
    Frame,
    /// The model input, padding included (SAM's `low_res_masks`, SAM 2's 256×256 masks).
    Input,
}

/// The island mask at the frame's size from a `grid_w × grid_h` logit grid covering the frame
/// or the model input: each frame pixel centre samples the grid bilinearly (edges clamped),
/// island where above `threshold_logit`. `None` when the logits disagree with the grid.
///
/// ```
/// use atoll::method::prompt::{grid_to_mask, GridCover, Letterbox};
/// // A 4×4 grid over a 4×4 input holding a 4×2 frame (padding below): the frame is the top half.
/// let b = Letterbox::long_side(4, 2, 4);
/// let mut logits = vec![-1.0; 16];
/// logits[1] = 1.0; // grid pixel (1, 0)
/// let m = grid_to_mask(&logits, 4, 4, GridCover::Input, &b, 0.0).unwrap();
/// assert_eq!((m.width(), m.height()), (4, 2));
/// assert!(m.get(1, 0) && !m.get(1, 1));
/// ```
pub fn grid_to_mask(
    logits: &[f32],
    grid_w: usize,
    grid_h: usize,
    cover: GridCover,
    letterbox: &Letterbox,
    threshold_logit: f32,
) -> Option<Mask> {
    if grid_w == 0 || grid_h == 0 || logits.len() != grid_w * grid_h {
        return None;
    }
    let (fw, fh) = letterbox.frame;
    let at = |x: usize, y: usize| logits[y.min(grid_h - 1) * grid_w + x.min(grid_w - 1)];
    let (kx, ky) = match cover {
        GridCover::Frame => (grid_w as f64 / f64::from(fw), grid_h as f64 / f64::from(fh)),
        GridCover::Input => {
            let (sx, sy) = letterbox.scale();
            (
                sx * grid_w as f64 / f64::from(letterbox.input.0),
                sy * grid_h as f64 / f64::from(letterbox.input.1),
            )
        }
    };
    let mut bits = Vec::with_capacity(fw as usize * fh as usize);
    for v in 0..fh {
        let gy = ((f64::from(v) + 0.5) * ky - 0.5).max(0.0);
        let (y0, ty) = (gy.floor() as usize, (gy - gy.floor()) as f32);
        for u in 0..fw {
            let gx = ((f64::from(u) + 0.5) * kx - 0.5).max(0.0);
            let (x0, tx) = (gx.floor() as usize, (gx - gx.floor()) as f32);
            let top = at(x0, y0) * (1.0 - tx) + at(x0 + 1, y0) * tx;
            let bottom = at(x0, y0 + 1) * (1.0 - tx) + at(x0 + 1, y0 + 1) * tx;
            bits.push(top * (1.0 - ty) + bottom * ty > threshold_logit);
        }
    }
    Mask::new(fw, fh, bits)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A frame with one white pixel at `(u, v)`: its brightness centroid in the encoder image,
    /// mapped back to the frame, is the pixel's centre within half a pixel.
    fn round_trip(b: Letterbox, u: u32, v: u32) -> [f64; 2] {
        let mut img = RgbImage::new(b.frame.0, b.frame.1);
        img.put_pixel(u, v, image::Rgb([255, 255, 255]));
        let spec = ImageSpec {
            letterbox: b,
            hwc: false,
            scale_255: false,
            normalise: None,
            pad: true,
        };
        let (values, dims) = encoder_image(&img, &spec);
        let (h, w) = (dims[2], dims[3]);
        let (mut sx, mut sy, mut s) = (0.0, 0.0, 0.0);
        for y in 0..h {
            for x in 0..w {
                let g = f64::from(values[w * h + y * w + x]);
                sx += g * (x as f64 + 0.5);
                sy += g * (y as f64 + 0.5);
                s += g;
            }
        }
        assert!(s > 0.0);
        b.to_frame([sx / s, sy / s])
    }

    #[test]
    fn the_encoder_image_and_the_coordinates_agree_within_half_a_pixel() {
        for b in [
            Letterbox::long_side(224, 112, 1024),
            Letterbox::long_side(97, 203, 1024),
            Letterbox::long_side(1920, 1080, 256),
            Letterbox::square(224, 112, 1024),
            Letterbox::square(300, 170, 128),
            Letterbox::native(64, 48),
        ] {
            for (u, v) in [(0, 0), (17, 9), (b.frame.0 - 1, b.frame.1 - 1), (40, 30)] {
                let (u, v) = (u.min(b.frame.0 - 1), v.min(b.frame.1 - 1));
                let got = round_trip(b, u, v);
                let want = [f64::from(u) + 0.5, f64::from(v) + 0.5];
                // Half a frame pixel, or half a model pixel where the model's are coarser (a
                // shrunk frame cannot place one pixel finer than that).
                let (sx, sy) = b.scale();
                assert!(
                    (got[0] - want[0]).abs() * sx.min(1.0) < 0.5
                        && (got[1] - want[1]).abs() * sy.min(1.0) < 0.5,
                    "{b:?} ({u}, {v}) came back at {got:?}"
                );
                let m = b.to_frame(b.to_model(want));
                assert!((m[0] - want[0]).abs() < 1e-9 && (m[1] - want[1]).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn a_low_res_grid_over_a_padded_input_lands_on_the_frame() {
        // A disc of radius 20 frame pixels at (60, 30) drawn on a 256 grid over SAM's padded
        // 1024 input of a 224×112 frame, read back at the frame: the disc is where it was.
        let b = Letterbox::long_side(224, 112, 1024);
        let n = 256;
        let k = n as f64 / 1024.0;
        let centre = b.to_model([60.0, 30.0]);
        let r = b.to_model([20.0, 0.0])[0];
        let logits: Vec<f32> = (0..n * n)
            .map(|i| {
                let (x, y) = ((i % n) as f64 + 0.5, (i / n) as f64 + 0.5);
                (r * k - (x - centre[0] * k).hypot(y - centre[1] * k)) as f32
            })
            .collect();
        let m = grid_to_mask(&logits, n, n, GridCover::Input, &b, 0.0).unwrap();
        let mut wrong = 0;
        for v in 0..112u32 {
            for u in 0..224u32 {
                let d = (f64::from(u) + 0.5 - 60.0).hypot(f64::from(v) + 0.5 - 30.0);
                if (d < 19.5 && !m.get(u, v)) || (d > 20.5 && m.get(u, v)) {
                    wrong += 1;
                }
            }
        }
        assert_eq!(wrong, 0);
        assert!(grid_to_mask(&logits[1..], n, n, GridCover::Input, &b, 0.0).is_none());
    }

    #[test]
    fn hwc_and_normalised_layouts() {
        let img = RgbImage::from_pixel(2, 1, image::Rgb([255, 128, 0]));
        let spec = ImageSpec {
            letterbox: Letterbox::long_side(2, 1, 2),
            hwc: true,
            scale_255: true,
            normalise: Some(([123.675, 116.28, 103.53], [58.395, 57.12, 57.375])),
            pad: false,
        };
        let (values, dims) = encoder_image(&img, &spec);
        assert_eq!(dims, vec![1, 2, 3]);
        assert!((values[0] - (255.0 - 123.675) / 58.395).abs() < 1e-5);
        assert!((values[5] - (0.0 - 103.53) / 57.375).abs() < 1e-5);
    }
}
