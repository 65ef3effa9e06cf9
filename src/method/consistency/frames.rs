//! Single frames whose mask disagrees with the others: a failed segmentation, a frame of another
//! take, a mask listed out of order.
//!
//! The points that most of their views call island ([`island_majority`]) are land in every
//! frame that sees them: land is never hidden behind water, so a frame's mask must call them
//! island wherever they project into it (a hidden one lies behind other land, island too). A
//! frame whose mask calls many of them sea disagrees with the others. [`frame_disagreement`]
//! measures each frame's share of such contradictions on a sample of those points, and
//! [`disagreeing_frames`] names the frames far above the rest, to be left out of the shore's
//! vote. Pure computation: masks arrive through [`MaskSource`].

use crate::method::camera::Camera;
use crate::method::measure::MaskSource;
use crate::method::vote::VoteCounts;
use nalgebra::Vector3;
use rayon::prelude::*;

/// Tuning of [`disagreeing_frames`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameAgreementConfig {
    /// Views a point needs to be in the sample (default 5).
    pub min_views: u16,
    /// Share of its views calling it island a point needs (default 0.8).
    pub island_fraction: f64,
    /// Most points sampled (default 20,000).
    pub max_points: usize,
    /// A frame disagrees when its contradiction share is above this (default 0.25)…
    pub min_share: f64,
    /// …and above this many times the frames' median share (default 3).
    pub median_factor: f64,
}

impl Default for FrameAgreementConfig {
    fn default() -> Self {
        FrameAgreementConfig {
            min_views: 5,
            island_fraction: 0.8,
            max_points: 20_000,
            min_share: 0.25,
            median_factor: 3.0,
        }
    }
}

/// One frame's agreement with the others.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct FrameAgreement {
    /// Frame index.
    pub frame: usize,
    /// Sampled island points that project into the frame.
    pub points: usize,
    /// Share of them its mask calls sea.
    pub contradiction_share: f64,
}

/// Indices of up to `cfg.max_points` points (an even stride) that at least `cfg.min_views`
/// views see and at least `cfg.island_fraction` of them call island.
pub fn island_majority(counts: &VoteCounts, cfg: &FrameAgreementConfig) -> Vec<usize> {
    let all: Vec<usize> = (0..counts.votes.len())
        .filter(|&i| {
            let (v, n) = (counts.votes[i], counts.visible[i]);
            n >= cfg.min_views.max(1) && f64::from(v) >= cfg.island_fraction * f64::from(n)
        })
        .collect();
    let stride = all.len().div_ceil(cfg.max_points.max(1)).max(1);
    all.into_iter().step_by(stride).collect()
}

/// Each frame's contradictions: of the `points` (ENU metres) that project into it through
/// `cameras[k]` (intrinsics at any size), the share its mask calls sea. A mask that cannot be
/// read is an error with its frame.
pub fn frame_disagreement(
    points: &[Vector3<f64>],
    cameras: &[Camera],
    masks: &dyn MaskSource,
) -> Result<Vec<FrameAgreement>, (usize, Box<dyn std::error::Error + Send + Sync>)> {
    (0..cameras.len().min(masks.len()))
        .into_par_iter()
        .map(|k| {
            let mask = masks.mask(k).map_err(|e| (k, e))?;
            let cam = Camera {
                intrinsics: cameras[k].intrinsics.scaled_to(mask.width(), mask.height()),
                pose: cameras[k].pose,
            };
            let (mut seen, mut sea) = (0usize, 0usize);
            for p in points {
                if let Some((u, v, _)) = cam.project(p, 0.0) {
                    seen += 1;
                    sea += usize::from(!mask.get(u, v));
                }
            }
            Ok(FrameAgreement {
                frame: k,
                points: seen,
                contradiction_share: if seen > 0 {
                    sea as f64 / seen as f64
                } else {
                    0.0
                },
            })
        })
        .collect()
}

/// The frames of `agreement` whose contradiction share is far above the others'.
///
/// ```
/// use atoll::method::consistency::frames::{disagreeing_frames, FrameAgreement, FrameAgreementConfig};
/// let mut a: Vec<FrameAgreement> = (0..10)
///     .map(|frame| FrameAgreement { frame, points: 1000, contradiction_share: 0.03 })
///     .collect();
/// a[4].contradiction_share = 0.6; // a frame of another take
/// let out = disagreeing_frames(&a, &FrameAgreementConfig::default());
/// assert_eq!(out.iter().map(|f| f.frame).collect::<Vec<_>>(), [4]);
/// ```
pub fn disagreeing_frames(
    agreement: &[FrameAgreement],
    cfg: &FrameAgreementConfig,
) -> Vec<FrameAgreement> {
    let mut shares: Vec<f64> = agreement
        .iter()
        .filter(|a| a.points > 0)
        .map(|a| a.contradiction_share)
        .collect();
    if shares.len() < 3 {
        return Vec::new();
    }
    shares.sort_by(f64::total_cmp);
    let median = shares[shares.len() / 2];
    let limit = cfg.min_share.max(cfg.median_factor * median);
    agreement
        .iter()
        .filter(|a| a.points > 0 && a.contradiction_share > limit)
        .copied()
        .collect()
}

/// The masks of `inner` without the frames left out: frame `i` here is `inner`'s `kept[i]`.
pub struct KeptMasks<'a> {
    /// All the masks.
    pub inner: &'a dyn MaskSource,
    /// The frames kept, in order.
    pub kept: Vec<usize>,
}

impl MaskSource for KeptMasks<'_> {
    fn len(&self) -> usize {
        self.kept.len()
    }

    fn mask(
        &self,
        index: usize,
    ) -> Result<crate::method::mask::Mask, Box<dyn std::error::Error + Send + Sync>> {
        let frame = *self
            .kept
            .get(index)
            .ok_or_else(|| format!("no mask for kept frame {index}"))?;
        self.inner.mask(frame)
    }
}
