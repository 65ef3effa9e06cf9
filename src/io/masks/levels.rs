//! Mask pixel values to island flags: soft masks (probabilities, JPEG noise), 0/1 and instance
//! masks, and a threshold the user may set.
//!
//! Each pixel's level is the largest of its colour channels on a 16-bit scale (an 8-bit value
//! `v` is `257·v`; alpha is ignored). [`MaskThreshold`] turns levels into island flags.

use super::MaskError;
use crate::method::mask::Mask;
use std::io::{BufRead, Seek};

/// How a mask's pixel levels become island flags.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum MaskThreshold {
    /// Half the value range (128 of 255), the threshold of a soft mask or a probability map,
    /// unless no pixel of the mask reaches it: then every non-zero pixel is island (0/1 masks and
    /// instance-id masks, whose values are small). A 0/255 mask reads the same either way.
    #[default]
    Auto,
    /// Every non-zero pixel is island, whatever its value.
    NonZero,
    /// Island where the level is at least this fraction of the range (0 < fraction ≤ 1).
    Fraction(f64),
}

impl MaskThreshold {
    /// Whether the threshold can be used: a fraction must lie in (0, 1].
    ///
    /// ```
    /// use atoll::io::masks::MaskThreshold;
    /// assert!(MaskThreshold::Fraction(0.5).is_valid());
    /// assert!(!MaskThreshold::Fraction(0.0).is_valid());
    /// ```
    pub fn is_valid(&self) -> bool {
        match self {
            MaskThreshold::Fraction(f) => f.is_finite() && *f > 0.0 && *f <= 1.0,
            _ => true,
        }
    }
}

/// Half of the 16-bit range: 128 of 255 on the 8-bit scale.
const HALF: u16 = 128 * 257;

/// The island flags of `levels` (one per pixel, 16-bit scale) under `t`.
///
/// ```
/// use atoll::io::masks::{island_flags, MaskThreshold};
/// // A soft mask: 0.02, 0.4 and 0.9 of the range.
/// let soft = [1310u16, 26214, 58982];
/// assert_eq!(island_flags(&soft, MaskThreshold::Auto), [false, false, true]);
/// // A 0/1 mask stays a 0/1 mask.
/// assert_eq!(island_flags(&[0, 257, 257], MaskThreshold::Auto), [false, true, true]);
/// assert_eq!(island_flags(&soft, MaskThreshold::Fraction(0.3)), [false, true, true]);
/// ```
pub fn island_flags(levels: &[u16], t: MaskThreshold) -> Vec<bool> {
    let cut = match t {
        MaskThreshold::NonZero => 1,
        MaskThreshold::Fraction(f) => ((f * 65535.0).ceil() as u32).clamp(1, 65535) as u16,
        MaskThreshold::Auto => {
            if levels.iter().any(|&l| l >= HALF) {
                HALF
            } else {
                1
            }
        }
    };
    levels.iter().map(|&l| l >= cut).collect()
}

/// Appends the levels of one decoded row: `samples` values per pixel of `bytes` bytes each
/// (big-endian when 2), of which the first `colours` are colour channels.
pub(super) fn push_levels(
    row: &[u8],
    width: usize,
    layout: (usize, usize, usize),
    levels: &mut Vec<u16>,
) {
    let (samples, colours, bytes) = layout;
    let pixel = samples * bytes;
    let level = |p: &[u8]| -> u16 {
        if bytes == 2 {
            p.chunks_exact(2)
                .take(colours)
                .map(|b| u16::from_be_bytes([b[0], b[1]]))
                .max()
                .unwrap_or(0)
        } else {
            p.iter()
                .take(colours)
                .copied()
                .max()
                .map_or(0, |v| 257 * u16::from(v))
        }
    };
    levels.extend(row.chunks_exact(pixel).take(width).map(level));
}

/// Whether the stream starts as a JPEG does (SOI marker), without consuming it.
pub(super) fn is_jpeg<R: BufRead>(r: &mut R) -> std::io::Result<bool> {
    let head = r.fill_buf()?;
    Ok(head.len() >= 3 && head[..3] == [0xFF, 0xD8, 0xFF])
}

/// Reads a JPEG mask (grey or colour; a pixel's level is its largest channel) under `t`.
pub(super) fn read_jpeg<R: BufRead + Seek>(r: R, t: MaskThreshold) -> Result<Mask, MaskError> {
    let reader = image::ImageReader::with_format(r, image::ImageFormat::Jpeg);
    let mut decoder = reader.into_decoder().map_err(MaskError::Jpeg)?;
    let (width, height) = image::ImageDecoder::dimensions(&decoder);
    if u64::from(width) * u64::from(height) > super::MAX_MASK_PIXELS {
        return Err(MaskError::TooLarge { width, height });
    }
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(super::MAX_MASK_PIXELS * 3 + (1 << 20));
    image::ImageDecoder::set_limits(&mut decoder, limits).map_err(MaskError::Jpeg)?;
    let img = image::DynamicImage::from_decoder(decoder).map_err(MaskError::Jpeg)?;
    let rgb = img.into_rgb8();
    let mut levels = Vec::with_capacity(rgb.len() / 3);
    push_levels(rgb.as_raw(), rgb.len() / 3, (3, 3, 1), &mut levels);
    let rows = levels.len() / (width as usize).max(1);
    Mask::new(width, height, island_flags(&levels, t)).ok_or(MaskError::Truncated { rows, height })
}

/// The width and height of a JPEG, from its header.
pub(super) fn jpeg_size<R: BufRead + Seek>(r: R) -> Result<(u32, u32), MaskError> {
    image::ImageReader::with_format(r, image::ImageFormat::Jpeg)
        .into_dimensions()
        .map_err(MaskError::Jpeg)
}
