//! The observed sea surface: the datum of the products' heights and the height of the shore's
//! probes ([`crate::shore`]).
//!
//! It is the median height of the reconstruction's points over open water: points at least
//! [`SeaSurfaceConfig::clearance_m`] from the traced coastline and outside it. The points are
//! chosen by where they are, not by what the views saw of them: an earlier rule took the points
//! no view marks as island but at least three views see, and the z-buffer lets through mostly the
//! points whose depth error brings them nearer the camera, hence higher. On the accuracy matrix's
//! noisy scenes (1.2–2 % depth noise on the sea) that put the datum 1–12 m above the true sea
//! level; by position the depth noise, symmetric along each ray, cancels in the median.

use super::HeightDatum;
use crate::coastline::Coastline;
use crate::measure::Measurement;
use crate::raster::Raster;
use geo::{BoundingRect, Centroid};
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
/// coastline traced on `field` at `coast.iso_level`) and at least `cfg.clearance_m` from it, in ENU
/// metres at the origin (≈ ellipsoidal height). Falls back to the ellipsoid (0 m) when no point
/// qualifies.
///
/// ```no_run
/// # fn demo(m: &atoll::measure::Measurement, f: &atoll::raster::Raster<f32>, c: &atoll::coastline::Coastline) {
/// use atoll::georef::{sea_surface, SeaSurfaceConfig};
/// let sea = sea_surface(m, f, c, &SeaSurfaceConfig::default());
/// println!("sea surface {:.2} m above the ellipsoid, from {} points", sea.offset_m, sea.points);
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
        (
            r.min().x - clearance,
            r.min().y - clearance,
            r.max().x + clearance,
            r.max().y + clearance,
        )
    });
    let open_water = |x: f64, y: f64| -> bool {
        match near {
            Some((x0, y0, x1, y1)) if x >= x0 && x <= x1 && y >= y0 && y <= y1 => {
                water_cell(x, y)
                    && tree
                        .nearest_neighbor_iter_with_distance_2(&[x, y])
                        .next()
                        .is_none_or(|(_, d2)| d2 >= clearance * clearance)
            }
            _ => true,
        }
    };
    let centre = shape.centroid().map_or([0.0, 0.0], |c| [c.x(), c.y()]);
    let mut sectors: Vec<Vec<f32>> = vec![Vec::new(); SECTORS];
    for (p, island) in m.aligned_cloud.positions.iter().zip(&m.island) {
        let (x, y) = (f64::from(p[0]), f64::from(p[1]));
        if !*island && p[2].is_finite() && open_water(x, y) {
            let a = (y - centre[1]).atan2(x - centre[0]) + std::f64::consts::PI;
            let s = ((a / std::f64::consts::TAU * SECTORS as f64) as usize).min(SECTORS - 1);
            sectors[s].push(p[2]);
        }
    }
    let medians: Vec<f64> = sectors
        .iter_mut()
        .filter(|z| z.len() >= MIN_SECTOR_POINTS)
        .map(|z| median(z))
        .collect();
    let sector_sd_m = if medians.len() >= 2 {
        let n = medians.len() as f64;
        let mean = medians.iter().sum::<f64>() / n;
        (medians.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    let mut z: Vec<f32> = sectors.concat();
    if z.is_empty() {
        return HeightDatum {
            offset_m: 0.0,
            points: 0,
            sector_sd_m: 0.0,
        };
    }
    HeightDatum {
        offset_m: median(&mut z),
        points: z.len(),
        sector_sd_m,
    }
}

/// Sectors round the island for the sea surface's spread.
const SECTORS: usize = 8;

/// Points a sector needs for its median to count.
const MIN_SECTOR_POINTS: usize = 20;

fn median(z: &mut [f32]) -> f64 {
    let mid = z.len() / 2;
    let (_, m, _) = z.select_nth_unstable_by(mid, f32::total_cmp);
    f64::from(*m)
}
