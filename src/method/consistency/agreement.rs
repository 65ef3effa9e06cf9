//! Mask agreement: do the masks agree with each other through the cloud?
//!
//! With the poses checked, the masks are the one input that can still silently decide the result.
//! Masks of this render, seen through its cameras, agree: a point of the island is inside the
//! mask in most frames that see it, a point of the sea in few. Masks of another render, masks
//! shifted in the frame, a listing one frame off for part of the sequence: each frame then marks
//! other points, and the points some mask calls island get split votes. [`mask_agreement`]
//! measures that on the vote's counts, and [`check_agreement`] refuses masks that do not fit the
//! cloud. Pure computation.

use crate::method::vote::VoteCounts;

/// How far the masks agree through the cloud.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MaskAgreement {
    /// Points seen by at least the configured number of views that some mask calls island.
    pub points: usize,
    /// Share of them whose vote fraction (island votes over views) lies in the ambiguous middle,
    /// between [`AgreementConfig::ambiguous`]'s bounds.
    pub ambiguous_share: f64,
    /// Share of them that most of their views call island.
    pub island_share: f64,
}

/// Tuning of [`check_agreement`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AgreementConfig {
    /// Views a point needs to count (default 5).
    pub min_views: u16,
    /// The ambiguous vote fractions, exclusive bounds (default 0.25 and 0.75).
    pub ambiguous: [f64; 2],
    /// Largest ambiguous share accepted (default 0.30; on the accuracy matrix's 35 scenes it
    /// is 0.01-0.20, with masks shifted by 3 % or 10 % of the frame width 0.27-0.62 and in
    /// reverse order 0.27-0.34; docs/robustness.md).
    pub max_ambiguous_share: f64,
    /// Above this ambiguous share the masks are warned about (default 0.22).
    pub warn_ambiguous_share: f64,
    /// Smallest share of the points some mask calls island that most of their views call
    /// island (default 0.5; 0.71-0.98 on the matrix's scenes, 0.01-0.05 with masks shifted by a
    /// quarter of the frame, where few points get split votes because no two masks agree).
    pub min_island_share: f64,
    /// Go on with masks that do not fit, and record it (default false).
    pub accept_poor_masks: bool,
}

impl Default for AgreementConfig {
    fn default() -> Self {
        AgreementConfig {
            min_views: 5,
            ambiguous: [0.25, 0.75],
            max_ambiguous_share: 0.30,
            warn_ambiguous_share: 0.22,
            min_island_share: 0.5,
            accept_poor_masks: false,
        }
    }
}

/// Masks that do not agree with each other through the cloud.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "the masks do not agree with each other through the cloud: of the {points} points that \
     some mask calls island, {:.0} % get split votes and {:.0} % are island in most of their \
     views (accepted: at most {:.0} % split, at least {:.0} % island); the masks must be this \
     render's frames, in frame order, unshifted",
    100.0 * ambiguous_share,
    100.0 * island_share,
    100.0 * max_ambiguous,
    100.0 * min_island
)]
pub struct PoorMasks {
    /// The ambiguous share measured.
    pub ambiguous_share: f64,
    /// The island share measured.
    pub island_share: f64,
    /// The largest ambiguous share accepted.
    pub max_ambiguous: f64,
    /// The smallest island share accepted.
    pub min_island: f64,
    /// Points it was measured on.
    pub points: usize,
}

/// The masks' agreement on the vote's `counts`.
///
/// ```
/// use atoll::method::consistency::agreement::{mask_agreement, AgreementConfig};
/// use atoll::method::vote::VoteCounts;
/// let mut c = VoteCounts::new(4);
/// // Two island points seen 10 times, voted 10 and 9 times; one split 5 of 10; one sea point.
/// c.visible = vec![10, 10, 10, 10];
/// c.votes = vec![10, 9, 5, 0];
/// let a = mask_agreement(&c, &AgreementConfig::default());
/// assert_eq!(a.points, 3); // the sea point no mask calls island is not counted
/// assert!((a.ambiguous_share - 1.0 / 3.0).abs() < 1e-12);
/// ```
pub fn mask_agreement(counts: &VoteCounts, cfg: &AgreementConfig) -> MaskAgreement {
    let (mut points, mut ambiguous, mut island) = (0usize, 0usize, 0usize);
    for (&v, &n) in counts.votes.iter().zip(&counts.visible) {
        let Some(split) = split_vote(v, n, cfg) else {
            continue;
        };
        points += 1;
        ambiguous += usize::from(split);
        island += usize::from(f64::from(v) >= 0.5 * f64::from(n));
    }
    let share = |k: usize| {
        if points > 0 {
            k as f64 / points as f64
        } else {
            0.0
        }
    };
    MaskAgreement {
        points,
        ambiguous_share: share(ambiguous),
        island_share: share(island),
    }
}

/// Whether a point with `votes` island votes of `visible` views has a split vote (its fraction
/// in the ambiguous middle); `None` when it does not count (too few views, or no mask calls it
/// island).
pub fn split_vote(votes: u16, visible: u16, cfg: &AgreementConfig) -> Option<bool> {
    if visible < cfg.min_views.max(1) || votes == 0 {
        return None;
    }
    let f = f64::from(votes) / f64::from(visible);
    Some(f > cfg.ambiguous[0] && f < cfg.ambiguous[1])
}

/// Refuses masks whose agreement `a` is below what `cfg` accepts: too many split votes, or too
/// few points that most views call island.
///
/// ```
/// use atoll::method::consistency::agreement::{check_agreement, AgreementConfig, MaskAgreement};
/// let cfg = AgreementConfig::default();
/// let good = MaskAgreement { points: 50_000, ambiguous_share: 0.07, island_share: 0.92 };
/// assert!(check_agreement(&good, &cfg).is_ok());
/// // Masks shifted by a quarter of the frame: no two agree, so few votes split either.
/// let shifted = MaskAgreement { points: 50_000, ambiguous_share: 0.21, island_share: 0.01 };
/// assert!(check_agreement(&shifted, &cfg).is_err());
/// ```
pub fn check_agreement(a: &MaskAgreement, cfg: &AgreementConfig) -> Result<(), PoorMasks> {
    if a.points == 0
        || (a.ambiguous_share <= cfg.max_ambiguous_share && a.island_share >= cfg.min_island_share)
    {
        return Ok(());
    }
    Err(PoorMasks {
        ambiguous_share: a.ambiguous_share,
        island_share: a.island_share,
        max_ambiguous: cfg.max_ambiguous_share,
        min_island: cfg.min_island_share,
        points: a.points,
    })
}
