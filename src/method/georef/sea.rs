//! The observed sea surface: the cross-check of the sea level ([`super::sea_level`]; the datum
//! of heights and the probes' height when `SeaLevelSource::Observed` is chosen).
//!
//! It is the median height of the reconstruction's points over open water: points at least
//! [`SeaSurfaceConfig::clearance_m`] from the traced coastline and outside it. The points are
//! chosen by where they are, not by what the views saw of them: an earlier rule took the points
//! no view marks as island but at least three views see, and the z-buffer lets through mostly the
//! points whose depth error brings them nearer the camera, hence higher. On the accuracy matrix's
//! noisy scenes (1.2–2 % depth noise on the sea) that put the datum 1–12 m above the true sea
//! level; by position the depth noise, symmetric along each ray, cancels in the median.

mod median;

/// Mean Earth radius, metres (IUGG).
const EARTH_RADIUS_M: f64 = 6_371_008.8;

use super::HeightDatum;
use crate::method::coastline::Coastline;
use crate::method::measure::Measurement;
use crate::method::raster::Raster;
use geo::{BoundingRect, Centroid};
use median::{grouped_medians, GroupMedian};
use rayon::prelude::*;
use rstar::primitives::Line;
use rstar::RTree;

/// Which points measure the sea surface ([`sea_surface`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SeaSurfaceConfig {
    /// Least horizontal distance of a sea point from the traced coastline, metres (default 30:
    /// beyond where the depth noise of land points scatters them, about three standard deviations
    /// of 1.2 % depth noise at 600 m and 40° elevation).
    pub clearance_m: f64,
}

impl Default for SeaSurfaceConfig {
    fn default() -> Self {
        SeaSurfaceConfig { clearance_m: 30.0 }
    }
}

/// The observed sea surface: the median height of the non-island points outside `coast` (the
/// coastline traced on `field` at `coast.iso_level`) and at least `cfg.clearance_m` from it,
/// metres above the frame's level surface through its origin (the GES altitude datum when the
/// origin is at height 0; the Earth's curvature taken out). 0 m with no point when none
/// qualifies.
///
/// ```no_run
/// # fn demo(m: &atoll::method::measure::Measurement, f: &atoll::method::raster::Raster<f32>, c: &atoll::method::coastline::Coastline) {
/// use atoll::method::georef::{sea_surface, SeaSurfaceConfig};
/// let sea = sea_surface(m, f, c, &SeaSurfaceConfig::default());
/// println!("sea surface {:.2} m above the GES datum, from {} points", sea.offset_m, sea.points);
/// # }
/// ```
pub fn sea_surface(
    m: &Measurement,
    field: &Raster<f32>,
    coast: &Coastline,
    cfg: &SeaSurfaceConfig,
) -> HeightDatum {
    let spec = field.spec;
    let water_cell = |x: f64, y: f64| {
        spec.cell_of(x, y)
            .is_none_or(|(c, r)| f64::from(field.data[spec.index(c, r)]) < coast.iso_level)
    };
    let shape = coast.multipolygon();
    let segments: Vec<Line<[f64; 2]>> = shape
        .0
        .iter()
        .flat_map(|p| std::iter::once(p.exterior()).chain(p.interiors()))
        .flat_map(|r| r.lines())
        .map(|l| Line::new([l.start.x, l.start.y], [l.end.x, l.end.y]))
        .collect();
    let tree = RTree::bulk_load(segments);
    let clearance = cfg.clearance_m.max(0.0);
    let near = shape.bounding_rect().map(|r| {
        let min = [r.min().x - clearance, r.min().y - clearance];
        let max = [r.max().x + clearance, r.max().y + clearance];
        ClearanceBlocks::new(min, max, &tree, clearance)
    });
    let far_enough = |x: f64, y: f64| {
        tree.nearest_neighbor_iter_with_distance_2(&[x, y])
            .next()
            .is_none_or(|(_, d2)| d2 >= clearance * clearance)
    };
    let open_water = |x: f64, y: f64| -> bool {
        match near.as_ref().and_then(|b| b.verdict(x, y)) {
            Some(verdict) => {
                water_cell(x, y)
                    && match verdict {
                        Clearance::Clear => true,
                        Clearance::Within => false,
                        Clearance::Check => far_enough(x, y),
                    }
            }
            None => true,
        }
    };
    let centre = shape.centroid().map_or([0.0, 0.0], |c| [c.x(), c.y()]);
    // Each point's sector (or none) in parallel, one byte a point; then the medians by counting.
    let sector_of: Vec<u8> = m
        .aligned_cloud
        .positions
        .par_iter()
        .zip(m.island.par_iter())
        .map(|(p, island)| {
            let (x, y) = (f64::from(p[0]), f64::from(p[1]));
            if !*island && p[2].is_finite() && open_water(x, y) {
                let a = (y - centre[1]).atan2(x - centre[0]) + std::f64::consts::PI;
                ((a / std::f64::consts::TAU * SECTORS as f64) as usize).min(SECTORS - 1) as u8
            } else {
                NO_SECTOR
            }
        })
        .collect();
    let positions = &m.aligned_cloud.positions;
    // Heights above the frame's level surface through the origin, not ENU z: a sea point 2 km
    // out lies 0.3 m below the frame's plane (d²/2R; the mean Earth radius is within 0.5 % of
    // the local one, a millimetre here).
    let height = |i: usize| {
        let [x, y, z] = positions[i];
        let r2 = f64::from(x).powi(2) + f64::from(y).powi(2);
        (f64::from(z) + r2 / (2.0 * EARTH_RADIUS_M)) as f32
    };
    let mut medians = grouped_medians(&sector_of, SECTORS, height);
    drop(sector_of);
    let all = medians.pop().unwrap_or(GroupMedian {
        count: 0,
        median: None,
    });
    let medians: Vec<f64> = medians
        .iter()
        .filter(|g| g.count >= MIN_SECTOR_POINTS)
        .filter_map(|g| g.median.map(f64::from))
        .collect();
    let sector_sd_m = if medians.len() >= 2 {
        let n = medians.len() as f64;
        let mean = medians.iter().sum::<f64>() / n;
        (medians.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    match all.median {
        Some(z) => HeightDatum {
            offset_m: f64::from(z),
            points: all.count,
            sector_sd_m,
        },
        None => HeightDatum {
            offset_m: 0.0,
            points: 0,
            sector_sd_m: 0.0,
        },
    }
}

/// Whether the points of one block are far enough from the coastline.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Clearance {
    /// Every point of the block is at least the clearance away.
    Clear,
    /// No point of the block is.
    Within,
    /// Some may be: each point is asked.
    Check,
}

/// The clearance decided once per square block round the coastline, from the distance of the
/// block's centre (a point of the block is within half its diagonal of the centre), so that only
/// the points of blocks the clearance's contour crosses need their own nearest-segment query: on
/// the 10 M-point bench scene that query for every sea point near the island took 3.4 s.
struct ClearanceBlocks {
    min: [f64; 2],
    max: [f64; 2],
    size_m: f64,
    cols: usize,
    rows: usize,
    verdicts: Vec<Clearance>,
}

impl ClearanceBlocks {
    /// Blocks a quarter of the clearance on a side, at most 8 m and at least 0.5 m, larger where
    /// that would make over about a million of them, over the rectangle `min`..`max`.
    fn new(min: [f64; 2], max: [f64; 2], tree: &RTree<Line<[f64; 2]>>, clearance: f64) -> Self {
        let (w, h) = ((max[0] - min[0]).max(0.0), (max[1] - min[1]).max(0.0));
        let size_m = (clearance / 4.0)
            .min(8.0)
            .max((w * h / 1e6).sqrt())
            .max(0.5);
        let cols = (w / size_m).floor() as usize + 1;
        let rows = (h / size_m).floor() as usize + 1;
        let half_diagonal = size_m * std::f64::consts::FRAC_1_SQRT_2;
        // A margin far above the rounding of the distances, far below a block.
        let margin = 1e-6 * (1.0 + clearance);
        let verdicts = (0..rows * cols)
            .into_par_iter()
            .map(|i| {
                let c = [
                    min[0] + ((i % cols) as f64 + 0.5) * size_m,
                    min[1] + ((i / cols) as f64 + 0.5) * size_m,
                ];
                let d = tree
                    .nearest_neighbor_iter_with_distance_2(&c)
                    .next()
                    .map_or(f64::INFINITY, |(_, d2)| d2.sqrt());
                if d - half_diagonal >= clearance + margin {
                    Clearance::Clear
                } else if d + half_diagonal < clearance - margin {
                    Clearance::Within
                } else {
                    Clearance::Check
                }
            })
            .collect();
        ClearanceBlocks {
            min,
            max,
            size_m,
            cols,
            rows,
            verdicts,
        }
    }

    /// The verdict of the block holding (`x`, `y`), `None` outside the rectangle.
    fn verdict(&self, x: f64, y: f64) -> Option<Clearance> {
        let inside = x >= self.min[0] && x <= self.max[0] && y >= self.min[1] && y <= self.max[1];
        if !inside {
            return None;
        }
        let c = (((x - self.min[0]) / self.size_m) as usize).min(self.cols - 1);
        let r = (((y - self.min[1]) / self.size_m) as usize).min(self.rows - 1);
        Some(self.verdicts[r * self.cols + c])
    }
}

/// Sectors round the island for the sea surface's spread.
const SECTORS: usize = 8;

/// A point that is not open water.
const NO_SECTOR: u8 = u8::MAX;

/// Points a sector needs for its median to count.
const MIN_SECTOR_POINTS: usize = 20;

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rstar::PointDistance;

    /// The blocks' verdicts against every point's own nearest-segment distance (brute force over
    /// the segments), on seeded random coastlines and points, for several clearances.
    #[test]
    fn block_verdicts_agree_with_each_points_distance() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for clearance in [0.0, 0.7, 5.0, 30.0, 250.0] {
            // A jagged closed ring round the origin, 40 to 60 m from it.
            let n = 64;
            let ring: Vec<[f64; 2]> = (0..n)
                .map(|i| {
                    let a = std::f64::consts::TAU * f64::from(i) / f64::from(n);
                    let r = rng.gen_range(40.0..60.0);
                    [r * a.cos(), r * a.sin()]
                })
                .collect();
            let segments: Vec<Line<[f64; 2]>> = (0..ring.len())
                .map(|i| Line::new(ring[i], ring[(i + 1) % ring.len()]))
                .collect();
            let tree = RTree::bulk_load(segments.clone());
            let (min, max) = ([-60.0 - clearance; 2], [60.0 + clearance; 2]);
            let blocks = ClearanceBlocks::new(min, max, &tree, clearance);
            let mut decided = 0;
            for _ in 0..20_000 {
                let p = [
                    rng.gen_range(min[0]..=max[0]),
                    rng.gen_range(min[1]..=max[1]),
                ];
                let d2 = segments
                    .iter()
                    .map(|s| s.distance_2(&p))
                    .fold(f64::INFINITY, f64::min);
                let far = d2 >= clearance * clearance;
                match blocks.verdict(p[0], p[1]).expect("inside the rectangle") {
                    Clearance::Clear => assert!(far, "{p:?} at {} m", d2.sqrt()),
                    Clearance::Within => assert!(!far, "{p:?} at {} m", d2.sqrt()),
                    Clearance::Check => continue,
                }
                decided += 1;
            }
            assert!(
                decided > 10_000,
                "clearance {clearance}: {decided} decided by block"
            );
            assert_eq!(blocks.verdict(max[0] + 1.0, 0.0), None);
            assert_eq!(blocks.verdict(f64::NAN, 0.0), None);
        }
    }
}
