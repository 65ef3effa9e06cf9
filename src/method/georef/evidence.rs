//! Which holes and separate parts of the coastline the masks support, judged by the votes of
//! the cloud's points inside each ring ([`crate::method::coastline::Coastline::retain_rings`]).
//!
//! A hole stands when the masks call its inside water: points that several views see and most
//! of those views put outside the island mask. A gap in the points (ground hidden behind
//! buildings from every view, a sparse patch) has none, and is filled. A separate part stands
//! when enough island points lie in it and they outnumber the water points there.

use crate::method::coastline::{Coastline, RingEvidence, RingKind};
use crate::method::vote::VoteCounts;
use geo::{BoundingRect, Contains, Point, Polygon, Rect};
use rayon::prelude::*;

/// Judges every ring of `coastline` ([`Coastline::rings_to_judge`]) by the points inside it.
pub fn judge_rings(
    coastline: &Coastline,
    points: &PointEvidence<'_>,
    cfg: &RingEvidenceConfig,
) -> Vec<RingEvidence> {
    let rings = coastline.rings_to_judge();
    let polygons: Vec<Polygon<f64>> = rings.iter().map(|(_, p)| p.clone()).collect();
    count_inside(points, &polygons, cfg.min_views)
        .into_iter()
        .zip(&rings)
        .map(|(counts, (kind, _))| verdict_from_counts(*kind, counts, cfg))
        .collect()
}

/// Tuning of [`judge_rings`].
///
/// ```
/// use atoll::method::georef::RingEvidenceConfig;
/// let c = RingEvidenceConfig::default();
/// assert_eq!(c.min_water_points, 3); // points, in a hole (ENU metres)
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RingEvidenceConfig {
    /// A point is evidence at all when at least this many views see it. Default 3.
    pub min_views: u16,
    /// A hole stays with at least this many water points inside. Default 3.
    pub min_water_points: usize,
    /// ... and water at least this share of the evidence points inside. Default 0.5.
    pub min_water_share: f64,
    /// A separate part stays with at least this many island points inside. Default 5.
    pub min_part_points: usize,
    /// ... and island points at least this share of the evidence points inside. Default 0.5.
    pub min_part_share: f64,
    /// Off: every hole and part stands, as traced. Default true.
    pub enabled: bool,
}

impl Default for RingEvidenceConfig {
    fn default() -> Self {
        RingEvidenceConfig {
            min_views: 3,
            min_water_points: 3,
            min_water_share: 0.5,
            min_part_points: 5,
            min_part_share: 0.5,
            enabled: true,
        }
    }
}

/// Points of the cloud as evidence: ENU x, y and whether the masks call each land (the island
/// flags) or water (seen by `min_views` views, most of them outside the mask).
pub struct PointEvidence<'a> {
    /// Aligned cloud, ENU metres.
    pub positions: &'a [[f32; 3]],
    /// The headline island flags.
    pub island: &'a [bool],
    /// Votes and views per point.
    pub counts: &'a VoteCounts,
}

/// Counts land and water points inside each polygon (ENU metres), in one parallel pass.
pub fn count_inside(
    points: &PointEvidence<'_>,
    polygons: &[Polygon<f64>],
    min_views: u16,
) -> Vec<[usize; 2]> {
    let boxes: Vec<Option<Rect<f64>>> = polygons.iter().map(|p| p.bounding_rect()).collect();
    let n = polygons.len();
    if n == 0 {
        return Vec::new();
    }
    (0..points.positions.len())
        .into_par_iter()
        .fold(
            || vec![[0usize; 2]; n],
            |mut acc, i| {
                let (votes, visible) = (points.counts.votes[i], points.counts.visible[i]);
                let land = points.island[i];
                let water =
                    !land && visible >= min_views && 2 * u32::from(votes) < u32::from(visible);
                if !(land || water) {
                    return acc;
                }
                let p = points.positions[i];
                let (x, y) = (f64::from(p[0]), f64::from(p[1]));
                for (k, b) in boxes.iter().enumerate() {
                    let Some(b) = b else { continue };
                    if x < b.min().x || x > b.max().x || y < b.min().y || y > b.max().y {
                        continue;
                    }
                    if polygons[k].contains(&Point::new(x, y)) {
                        acc[k][usize::from(water)] += 1;
                    }
                }
                acc
            },
        )
        .reduce(
            || vec![[0usize; 2]; n],
            |mut a, b| {
                for (x, y) in a.iter_mut().zip(b) {
                    x[0] += y[0];
                    x[1] += y[1];
                }
                a
            },
        )
}

/// The verdict on one ring from its land and water point counts.
///
/// ```
/// use atoll::method::coastline::RingKind;
/// use atoll::method::georef::{verdict_from_counts, RingEvidenceConfig};
/// let cfg = RingEvidenceConfig::default();
/// assert!(!verdict_from_counts(RingKind::Hole, [0, 0], &cfg).keep); // a gap: filled
/// assert!(verdict_from_counts(RingKind::Hole, [2, 40], &cfg).keep); // a pond: stays
/// assert!(!verdict_from_counts(RingKind::Part, [3, 20], &cfg).keep); // strays on the sea: go
/// ```
pub fn verdict_from_counts(
    kind: RingKind,
    [land, water]: [usize; 2],
    cfg: &RingEvidenceConfig,
) -> RingEvidence {
    let total = (land + water).max(1) as f64;
    let keep = !cfg.enabled
        || match kind {
            RingKind::Hole => {
                water >= cfg.min_water_points && water as f64 >= cfg.min_water_share * total
            }
            RingKind::Part => {
                land >= cfg.min_part_points && land as f64 >= cfg.min_part_share * total
            }
        };
    RingEvidence {
        land_points: land,
        water_points: water,
        keep,
    }
}
