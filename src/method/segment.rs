//! Binary segmentation around a model: input normalisation and logits → island mask at the
//! frame's size. Pure computation; running the model is [`crate::infer::Segmenter`]'s job.

use crate::method::mask::Mask;
use crate::setting::{check, threshold_logit, ConfigError, Setting};

/// Why a segmentation setting or logit map is unusable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SegmentError {
    /// A setting is out of range.
    #[error("invalid segmentation setting: {0}")]
    Config(#[from] ConfigError),
    /// The logits disagree with their size.
    #[error("{found} logits for a {width}×{height} map")]
    BadLogits {
        /// Values found.
        found: usize,
        /// Width, pixels.
        width: usize,
        /// Height, pixels.
        height: usize,
    },
}

/// How images are fed to the segmenter and its logits read.
///
/// ```
/// use atoll::method::segment::SegmentConfig;
/// let c = SegmentConfig::default();
/// assert_eq!((c.mean, c.std, c.threshold_logit), ([0.0; 3], [1.0; 3], 0.0)); // [0, 1] input
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentConfig {
    /// Model input `(width, height)` in pixels; `None`: the model's fixed size, else the
    /// frame's own size.
    pub input_size: Option<(usize, usize)>,
    /// Per-channel mean subtracted from RGB in [0, 1] (ImageNet: 0.485, 0.456, 0.406).
    pub mean: [f32; 3],
    /// Per-channel divisor after the mean (ImageNet: 0.229, 0.224, 0.225).
    pub std: [f32; 3],
    /// Island where the logit (bilinearly resampled to the frame) exceeds this.
    pub threshold_logit: f32,
}

impl Default for SegmentConfig {
    fn default() -> Self {
        SegmentConfig {
            input_size: None,
            mean: [0.0; 3],
            std: [1.0; 3],
            threshold_logit: 0.0,
        }
    }
}

impl SegmentConfig {
    /// Checks every value; the error names the setting.
    ///
    /// ```
    /// use atoll::method::segment::SegmentConfig;
    /// use atoll::setting::Setting;
    /// let cfg = SegmentConfig { std: [0.0; 3], ..SegmentConfig::default() };
    /// assert_eq!(cfg.validate().unwrap_err().setting, Setting::Normalisation);
    /// ```
    pub fn validate(&self) -> Result<(), ConfigError> {
        if let Some((w, h)) = self.input_size {
            check(
                Setting::SegmentInputSize,
                (1..=16_384).contains(&w) && (1..=16_384).contains(&h),
                "between 1x1 and 16384x16384 pixels",
                format!("{w}x{h}"),
            )?;
        }
        check(
            Setting::Normalisation,
            self.std.iter().all(|s| s.is_finite() && *s > 0.0)
                && self.mean.iter().all(|m| m.is_finite()),
            "a finite mean and a positive std per channel",
            format!("mean {:?}, std {:?}", self.mean, self.std),
        )?;
        threshold_logit(self.threshold_logit)
    }

    /// Normalises a 3×H×W image with values in [0, 1] in place: `(x − mean) / std` per channel.
    ///
    /// ```
    /// use atoll::method::segment::SegmentConfig;
    /// let cfg = SegmentConfig { mean: [0.5; 3], std: [0.5; 3], ..SegmentConfig::default() };
    /// let mut img = vec![1.0, 0.0, 0.5]; // a 1×1 image, R G B in [0, 1]
    /// cfg.normalise(&mut img);
    /// assert_eq!(img, vec![1.0, -1.0, 0.0]);
    /// ```
    pub fn normalise(&self, chw: &mut [f32]) {
        let plane = chw.len() / 3;
        if plane == 0 {
            return;
        }
        for (c, values) in chw.chunks_mut(plane).take(3).enumerate() {
            let (m, s) = (self.mean[c], self.std[c]);
            for v in values {
                *v = (*v - m) / s;
            }
        }
    }
}

/// The island mask at `width × height` from a logit map of another size: each output pixel
/// centre samples the logits bilinearly (edges clamped), island where above `threshold_logit`.
///
/// ```
/// use atoll::method::segment::logits_to_mask;
/// // A 2×1 logit map, left negative, right positive, read at 4×2 pixels.
/// let m = logits_to_mask(&[-5.0, 5.0], 2, 1, 4, 2, 0.0).unwrap();
/// assert_eq!(m.bits(), &[false, false, true, true, false, false, true, true]);
/// ```
pub fn logits_to_mask(
    logits: &[f32],
    logit_width: usize,
    logit_height: usize,
    width: u32,
    height: u32,
    threshold_logit: f32,
) -> Result<Mask, SegmentError> {
    if logit_width == 0 || logit_height == 0 || logits.len() != logit_width * logit_height {
        return Err(SegmentError::BadLogits {
            found: logits.len(),
            width: logit_width,
            height: logit_height,
        });
    }
    let at =
        |x: usize, y: usize| logits[y.min(logit_height - 1) * logit_width + x.min(logit_width - 1)];
    let sx = logit_width as f64 / f64::from(width.max(1));
    let sy = logit_height as f64 / f64::from(height.max(1));
    let mut bits = Vec::with_capacity(width as usize * height as usize);
    for v in 0..height {
        let fy = ((f64::from(v) + 0.5) * sy - 0.5).max(0.0);
        let (y0, ty) = (fy.floor() as usize, (fy - fy.floor()) as f32);
        for u in 0..width {
            let fx = ((f64::from(u) + 0.5) * sx - 0.5).max(0.0);
            let (x0, tx) = (fx.floor() as usize, (fx - fx.floor()) as f32);
            let top = at(x0, y0) * (1.0 - tx) + at(x0 + 1, y0) * tx;
            let bottom = at(x0, y0 + 1) * (1.0 - tx) + at(x0 + 1, y0 + 1) * tx;
            bits.push(top * (1.0 - ty) + bottom * ty > threshold_logit);
        }
    }
    Mask::new(width, height, bits).ok_or(SegmentError::BadLogits {
        found: logits.len(),
        width: logit_width,
        height: logit_height,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn same_size_is_a_plain_threshold() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let (w, h) = (37, 23);
        let logits: Vec<f32> = (0..w * h).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let m = logits_to_mask(&logits, w, h, w as u32, h as u32, 0.25).unwrap();
        let want: Vec<bool> = logits.iter().map(|&l| l > 0.25).collect();
        assert_eq!(m.bits(), &want[..]);
    }

    #[test]
    fn upsampling_keeps_a_disc_and_bad_sizes_fail() {
        // A disc of logits 1 − r/10 at 40×40 read at 120×120: island exactly inside r < 10
        // up to interpolation at the rim.
        let n = 40;
        let logits: Vec<f32> = (0..n * n)
            .map(|i| {
                let (x, y) = ((i % n) as f32 + 0.5 - 20.0, (i / n) as f32 + 0.5 - 20.0);
                1.0 - x.hypot(y) / 10.0
            })
            .collect();
        let m = logits_to_mask(&logits, n, n, 120, 120, 0.0).unwrap();
        let area = m.bits().iter().filter(|b| **b).count() as f64 / 9.0;
        let want = std::f64::consts::PI * 100.0;
        assert!((area - want).abs() < 0.02 * want, "{area} vs {want}");
        assert!(logits_to_mask(&logits[1..], n, n, 10, 10, 0.0).is_err());
        assert!(logits_to_mask(&[], 0, 0, 10, 10, 0.0).is_err());
        let bad = SegmentConfig {
            std: [1.0, 0.0, 1.0],
            ..SegmentConfig::default()
        };
        assert!(bad.validate().is_err());
    }
}
