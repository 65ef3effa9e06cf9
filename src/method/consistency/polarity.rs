//! Mask polarity: masks whose island and sea are swapped (island 0, sea 255, a common export
//! mistake) are refused before any stage runs on them.
//!
//! A GES orbit keeps its point of interest in view, near the image centre, and frames the island
//! inside the picture: the sea runs round the frame's border. An inverted mask shows the
//! opposite in most frames: island along most of the border, sea where the orbit looks. Each
//! frame's [`MaskShape`] is measured while the masks are loaded for the vote (the border's pixels
//! and a window round the point of interest's projection), and [`check_polarity`] refuses when
//! most frames look inverted. Pure computation.

use crate::method::camera::Camera;
use crate::method::mask::Mask;
use nalgebra::Vector3;

/// What one mask shows where the orbit looks and along the frame's border.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MaskShape {
    /// Share of the frame's border pixels marked island.
    pub border_share: f64,
    /// Share of the pixels marked island in a window round the point of interest's projection
    /// (a twentieth of the frame's smaller side; the image centre when it does not project).
    pub centre_share: f64,
}

/// The [`MaskShape`] of `mask` seen by `camera` (intrinsics at any size), with the orbit's point
/// of interest `poi` (ENU metres) or the image centre when there is none or it does not project.
///
/// ```
/// use atoll::method::consistency::polarity::mask_shape;
/// use atoll::method::mask::Mask;
/// // An island disc in the middle of a 200 × 100 mask: the border is sea, the centre island.
/// let mut m = Mask::empty(200, 100);
/// for v in 30..70 { for u in 80..120 { m.set(u, v, true); } }
/// let s = mask_shape(&m, None, None);
/// assert_eq!((s.border_share, s.centre_share), (0.0, 1.0));
/// ```
pub fn mask_shape(mask: &Mask, camera: Option<&Camera>, poi: Option<Vector3<f64>>) -> MaskShape {
    let (w, h) = (mask.width(), mask.height());
    if w == 0 || h == 0 {
        return MaskShape {
            border_share: 0.0,
            centre_share: 0.0,
        };
    }
    let mut border = 0u64;
    let mut island = 0u64;
    let mut count = |u: u32, v: u32| {
        border += 1;
        island += u64::from(mask.get(u, v));
    };
    for u in 0..w {
        count(u, 0);
        if h > 1 {
            count(u, h - 1);
        }
    }
    for v in 1..h.saturating_sub(1) {
        count(0, v);
        if w > 1 {
            count(w - 1, v);
        }
    }
    let border_share = island as f64 / border.max(1) as f64;
    let centre = camera
        .zip(poi)
        .and_then(|(c, p)| {
            let cam = Camera {
                intrinsics: c.intrinsics.scaled_to(w, h),
                pose: c.pose,
            };
            cam.project(&p, 0.0).map(|(u, v, _)| (u, v))
        })
        .unwrap_or((w / 2, h / 2));
    let half = (w.min(h) / 40).max(1);
    let (u0, u1) = (centre.0.saturating_sub(half), (centre.0 + half + 1).min(w));
    let (v0, v1) = (centre.1.saturating_sub(half), (centre.1 + half + 1).min(h));
    let (mut inside, mut all) = (0u64, 0u64);
    for v in v0..v1 {
        for u in u0..u1 {
            all += 1;
            inside += u64::from(mask.get(u, v));
        }
    }
    MaskShape {
        border_share,
        centre_share: inside as f64 / all.max(1) as f64,
    }
}

/// Tuning of [`check_polarity`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolarityConfig {
    /// A frame looks inverted when more than this share of its border is island and less than
    /// `1 -` it of the window where the orbit looks (default 0.5).
    pub border_share: f64,
    /// The masks are refused when more than this share of the frames look inverted (default 0.5).
    pub frames_share: f64,
}

impl Default for PolarityConfig {
    fn default() -> Self {
        PolarityConfig {
            border_share: 0.5,
            frames_share: 0.5,
        }
    }
}

/// Masks that look inverted in most frames.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "the masks look inverted: in {inverted} of {frames} frames the island runs along most of the \
     frame's border while the point the orbit looks at is sea (frames {examples}); the masks must \
     mark the island non-zero and the sea 0"
)]
pub struct InvertedMasks {
    /// Frames that look inverted.
    pub inverted: usize,
    /// Frames in all.
    pub frames: usize,
    /// The first few of them, in words.
    pub examples: String,
}

/// Refuses masks whose shapes (one per frame, `None` for a frame not measured) look inverted in
/// most frames.
///
/// ```
/// use atoll::method::consistency::polarity::{check_polarity, MaskShape, PolarityConfig};
/// let good = MaskShape { border_share: 0.02, centre_share: 1.0 };
/// let inverted = MaskShape { border_share: 0.98, centre_share: 0.0 };
/// assert!(check_polarity(&[Some(good); 10], &PolarityConfig::default()).is_ok());
/// let e = check_polarity(&[Some(inverted); 10], &PolarityConfig::default()).unwrap_err();
/// assert_eq!(e.inverted, 10);
/// ```
pub fn check_polarity(
    shapes: &[Option<MaskShape>],
    cfg: &PolarityConfig,
) -> Result<(), InvertedMasks> {
    let inverted: Vec<usize> = shapes
        .iter()
        .enumerate()
        .filter_map(|(i, s)| s.map(|s| (i, s)))
        .filter(|(_, s)| {
            s.border_share > cfg.border_share && s.centre_share < 1.0 - cfg.border_share
        })
        .map(|(i, _)| i)
        .collect();
    let frames = shapes.iter().flatten().count();
    if frames == 0 || (inverted.len() as f64) <= cfg.frames_share * frames as f64 {
        return Ok(());
    }
    let mut examples: Vec<String> = inverted.iter().take(5).map(|i| i.to_string()).collect();
    if inverted.len() > 5 {
        examples.push("...".into());
    }
    Err(InvertedMasks {
        inverted: inverted.len(),
        frames,
        examples: examples.join(", "),
    })
}
