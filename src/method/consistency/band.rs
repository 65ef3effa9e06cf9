//! The width of the band where the masks disagree, in pixels of the frames.
//!
//! Masks of this render disagree only where noise puts the shore: in a band a few pixels wide
//! along the coastline (the masks' own boundary noise and the reconstruction's, seen from the
//! orbit). Masks shifted in the frame, or a part of the sequence listed some frames off, disagree
//! over a band as wide as their error. [`split_band`] turns the points with split votes into
//! that band's width: their area (points × area per point) over the coastline's length, in
//! metres and in pixels at the orbit's ground sampling distance. Unlike the share of split
//! points, the width does not grow with a thin island's boundary-to-area ratio: on the accuracy
//! matrix it is 0.5-10.4 px on every one of its 35 scenes (every island, condition and noise),
//! and 15.8 px and more on the 20 damaged copies (masks shifted by 3-25 % of the frame, a half
//! sequence rolled by 5 frames, reversed). Split points count only within the island's reach of
//! the orbit's centre (plus a margin), so a neighbour's or the mainland's coast does not widen
//! it. Pure computation.

use super::agreement::{split_vote, AgreementConfig};
use crate::method::vote::VoteCounts;

/// When the band is warned about or refused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplitBandConfig {
    /// Above this width the masks are warned about, pixels (default 12).
    pub warn_px: f64,
    /// Above this width the masks are refused, pixels (default 20: twice the widest band on
    /// the matrix's good scenes, so that twice their noise still passes; of the twenty damaged
    /// copies one, a half sequence rolled by 5 on the pier-rich island at 15.8 px, is warned
    /// about and not refused, the others are refused here or by the agreement gate).
    pub max_px: f64,
}

impl Default for SplitBandConfig {
    fn default() -> Self {
        SplitBandConfig {
            warn_px: 12.0,
            max_px: 20.0,
        }
    }
}

/// The band where the masks disagree.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SplitBand {
    /// Its mean width, metres.
    pub width_m: f64,
    /// Its mean width in pixels at the orbit's ground sampling distance.
    pub width_px: f64,
    /// The ground sampling distance used: the cameras' median distance over their focal
    /// length, metres per pixel.
    pub gsd_m: f64,
}

/// The masks disagree over a band too wide for noise.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "the masks disagree over a band {:.0} px ({:.1} m) wide along the coast, where masks of this \
     render disagree over a few pixels (at most {:.0} px accepted): they are shifted in the \
     frame, or part of the sequence is listed out of order; the masks must be this render's \
     frames, in frame order, unshifted",
    band.width_px,
    band.width_m,
    max_px
)]
pub struct WideSplitBand {
    /// What was measured.
    pub band: SplitBand,
    /// The widest band accepted, pixels.
    pub max_px: f64,
}

/// Points with split votes ([`split_vote`]) within `radius_m` of `centre` (ENU metres): the
/// island's, not a neighbour's or the mainland's (whose coast is not the island's coastline).
pub fn split_points_near(
    positions: &[[f32; 3]],
    counts: &VoteCounts,
    centre: [f64; 2],
    radius_m: f64,
    cfg: &AgreementConfig,
) -> usize {
    let r2 = radius_m * radius_m;
    positions
        .iter()
        .zip(counts.votes.iter().zip(&counts.visible))
        .filter(|(p, (&v, &n))| {
            let (dx, dy) = (f64::from(p[0]) - centre[0], f64::from(p[1]) - centre[1]);
            dx * dx + dy * dy <= r2 && split_vote(v, n, cfg) == Some(true)
        })
        .count()
}

/// The band's width from the points with split votes near the island, the area per island
/// point (m²), the coastline's length (m) and the ground sampling distance (m per pixel);
/// `None` when a figure is missing or not positive.
///
/// ```
/// use atoll::method::consistency::band::split_band;
/// // 600 split points of 0.25 m² each along 300 m of coast: a band 0.5 m, 1.25 px wide.
/// let band = split_band(600, 0.25, 300.0, 0.4).unwrap();
/// assert!((band.width_m - 0.5).abs() < 1e-12 && (band.width_px - 1.25).abs() < 1e-12);
/// ```
pub fn split_band(
    split_points: usize,
    area_per_point_m2: f64,
    coastline_m: f64,
    gsd_m: f64,
) -> Option<SplitBand> {
    let positive = |x: f64| x.is_finite() && x > 0.0;
    if !(positive(area_per_point_m2) && positive(coastline_m) && positive(gsd_m)) {
        return None;
    }
    let width_m = split_points as f64 * area_per_point_m2 / coastline_m;
    Some(SplitBand {
        width_m,
        width_px: width_m / gsd_m,
        gsd_m,
    })
}

/// Refuses a band wider than `config.max_px`.
pub fn check_split_band(band: &SplitBand, config: &SplitBandConfig) -> Result<(), WideSplitBand> {
    if band.width_px > config.max_px {
        return Err(WideSplitBand {
            band: *band,
            max_px: config.max_px,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wide_bands_are_refused_and_missing_figures_give_none() {
        let band = split_band(15_000, 0.9, 1300.0, 0.41).unwrap();
        assert!((band.width_px - 25.3).abs() < 0.1, "{band:?}");
        let e = check_split_band(&band, &SplitBandConfig::default()).unwrap_err();
        assert!(e.to_string().contains("25 px"), "{e}");
        let narrow = split_band(15_000, 0.9, 13_000.0, 0.41).unwrap();
        assert!(check_split_band(&narrow, &SplitBandConfig::default()).is_ok());
        assert!(split_band(15_000, 0.9, 0.0, 0.41).is_none());
        assert!(split_band(15_000, f64::NAN, 10.0, 0.41).is_none());
    }
}
