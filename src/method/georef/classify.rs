//! ASPRS point classes for the island points (LAS 1.4 R15, table 17), so that PDAL's and
//! QGIS's classification filters work on `island.laz`.
//!
//! What the products stage knows decides the class:
//!
//! - inside the coastline footprint, **ground (2)** is found by the progressive morphological
//!   filter of Zhang et al. (2003, IEEE TGRS 41(4)), made robust to photogrammetric noise: a grid
//!   of the median height per cell (cells large enough to hold
//!   [`ClassifyConfig::min_points_per_cell`] points on average) is opened (erosion then
//!   dilation) with square windows of growing size; a cell the opening lowers by more than the
//!   slope-dependent threshold `dh0 + slope · Δw` (at most `dh_max`, both raised by the noise of
//!   a cell median) holds an object, and the opened surface is the ground under it. A point
//!   within the tolerance of its cell's ground is ground, one above stays **unclassified (1)**
//!   (buildings, trees, the statue: not told apart), one below is **low noise (7)**. The
//!   tolerance is [`ClassifyConfig::noise_factor`] times the points' scatter about their cell
//!   medians (1.4826 · MAD), at least [`ClassifyConfig::ground_tolerance_m`];
//! - outside the footprint, a point within the tolerance (at least
//!   [`ClassifyConfig::water_tolerance_m`]) of the observed sea surface is **water (9)**, one
//!   further below is **low noise (7)** and one above **unclassified (1)**.
//!
//! Hand-written: no Rust crate offers a ground filter for point clouds. The window filters are
//! separable (a square window's minimum is the row minimum of column minima).
//!
//! ```
//! use atoll::method::georef::classify::{classify_points, ClassifyConfig, PointClass};
//! use atoll::method::raster::{GridSpec, Raster};
//! // A 20 m square footprint (UTM metres) on a 1 m grid; heights above the sea surface.
//! let spec = GridSpec { origin_x_m: 0.0, origin_y_m: 0.0, cell_size_m: 1.0, cols: 20, rows: 20 };
//! let footprint = Raster::filled(spec, 1u8);
//! let mut pts: Vec<[f64; 3]> = (0..400).map(|i| [(i % 20) as f64 + 0.5, (i / 20) as f64 + 0.5, 2.0]).collect();
//! pts.push([10.5, 10.5, 9.0]); // a pole 7 m above the ground
//! pts.push([30.0, 5.0, 0.1]); // outside the footprint, at sea level
//! let classes = classify_points(&pts, &footprint, &ClassifyConfig::default());
//! assert_eq!(classes[0], PointClass::Ground);
//! assert_eq!(classes[400], PointClass::Unclassified);
//! assert_eq!(classes[401], PointClass::Water);
//! ```

use crate::method::raster::{GridSpec, Raster};

/// An ASPRS standard point class (LAS 1.4 R15, table 17); the discriminant is the LAS value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum PointClass {
    /// 1: processed, but neither ground nor water (objects above the ground, points outside
    /// the coastline above the sea).
    Unclassified = 1,
    /// 2: bare ground of the island.
    Ground = 2,
    /// 7: low point (noise), below the sea surface.
    LowNoise = 7,
    /// 9: water, outside the coastline at sea level.
    Water = 9,
}

impl PointClass {
    /// The LAS classification value.
    ///
    /// ```
    /// assert_eq!(atoll::method::georef::classify::PointClass::Ground.asprs(), 2);
    /// ```
    pub fn asprs(self) -> u8 {
        self as u8
    }
}

/// Tuning of [`classify_points`]; lengths in metres (UTM), heights above the sea surface.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassifyConfig {
    /// Smallest cell side of the median-height grid, metres.
    pub ground_cell_m: f64,
    /// Points a grid cell should hold on average; sparser clouds get larger cells.
    pub min_points_per_cell: f64,
    /// Largest opening window side, metres: objects up to this size are lifted off the ground.
    pub max_window_m: f64,
    /// Steepest terrain slope kept as ground (rise over run).
    pub slope: f64,
    /// Elevation threshold of the smallest window (`dh0`), metres, before the noise allowance.
    pub initial_threshold_m: f64,
    /// Largest elevation threshold (`dh_max`), metres, before the noise allowance.
    pub max_threshold_m: f64,
    /// Tolerances are this many times the points' scatter (robust standard deviation).
    pub noise_factor: f64,
    /// Smallest tolerance about the ground, metres.
    pub ground_tolerance_m: f64,
    /// Smallest tolerance about the sea surface outside the coastline, metres.
    pub water_tolerance_m: f64,
}

impl Default for ClassifyConfig {
    fn default() -> Self {
        ClassifyConfig {
            ground_cell_m: 1.0,
            min_points_per_cell: 8.0,
            max_window_m: 65.0,
            slope: 0.3,
            initial_threshold_m: 0.5,
            max_threshold_m: 2.5,
            noise_factor: 3.0,
            ground_tolerance_m: 0.5,
            water_tolerance_m: 0.5,
        }
    }
}

/// One class per point (`points_xy`: easting, northing, height above the sea surface, metres;
/// `footprint`: 1 inside the coastline, on a UTM grid of the same zone).
///
/// ```
/// use atoll::method::georef::classify::{classify_points, ClassifyConfig, PointClass};
/// use atoll::method::raster::{GridSpec, Raster};
/// let spec = GridSpec { origin_x_m: 0.0, origin_y_m: 0.0, cell_size_m: 1.0, cols: 4, rows: 4 };
/// let outside = Raster::filled(spec, 0u8);
/// let classes = classify_points(&[[1.0, 1.0, -3.0]], &outside, &ClassifyConfig::default());
/// assert_eq!(classes, vec![PointClass::LowNoise]); // 3 m under the sea surface
/// ```
pub fn classify_points(
    points_xy: &[[f64; 3]],
    footprint: &Raster<u8>,
    cfg: &ClassifyConfig,
) -> Vec<PointClass> {
    let inside = |p: &[f64; 3]| {
        footprint
            .spec
            .cell_of(p[0], p[1])
            .and_then(|(c, r)| footprint.get(c, r))
            == Some(&1)
    };
    let land: Vec<usize> = (0..points_xy.len())
        .filter(|&i| inside(&points_xy[i]))
        .collect();
    let (ground, sigma_m) = ground_heights(points_xy, &land, footprint, cfg);
    let ground_tol = (cfg.noise_factor * sigma_m).max(cfg.ground_tolerance_m);
    let water_tol = (cfg.noise_factor * sigma_m).max(cfg.water_tolerance_m);
    let mut classes: Vec<PointClass> = points_xy
        .iter()
        .map(|p| {
            if p[2] < -water_tol {
                PointClass::LowNoise
            } else if p[2] <= water_tol {
                PointClass::Water
            } else {
                PointClass::Unclassified
            }
        })
        .collect();
    for (&i, g) in land.iter().zip(ground) {
        let dz = points_xy[i][2] - g;
        classes[i] = if dz < -ground_tol {
            PointClass::LowNoise
        } else if dz <= ground_tol {
            PointClass::Ground
        } else {
            PointClass::Unclassified
        };
    }
    classes
}

/// The ground height under each point `land[k]` (NaN-free) and the points' robust scatter about
/// their cell medians, metres.
fn ground_heights(
    points_xy: &[[f64; 3]],
    land: &[usize],
    footprint: &Raster<u8>,
    cfg: &ClassifyConfig,
) -> (Vec<f64>, f64) {
    if land.is_empty() {
        return (Vec::new(), 0.0);
    }
    let fp = footprint.spec;
    let inside_cells = footprint.data.iter().filter(|&&v| v == 1).count().max(1);
    let density_per_m2 = land.len() as f64 / (inside_cells as f64 * fp.cell_size_m.powi(2));
    let cell = (cfg.min_points_per_cell / density_per_m2)
        .sqrt()
        .max(cfg.ground_cell_m)
        .max(fp.cell_size_m);
    let spec = GridSpec {
        origin_x_m: fp.origin_x_m,
        origin_y_m: fp.origin_y_m,
        cell_size_m: cell,
        cols: ((fp.cols as f64 * fp.cell_size_m / cell).ceil() as usize).max(1),
        rows: ((fp.rows as f64 * fp.cell_size_m / cell).ceil() as usize).max(1),
    };
    // Land points lie inside the footprint, hence inside this grid.
    let cell_of: Vec<usize> = land
        .iter()
        .map(|&i| {
            let p = points_xy[i];
            let (c, r) = spec.cell_of(p[0], p[1]).unwrap_or((0, 0));
            spec.index(c, r)
        })
        .collect();
    let mut by_cell: Vec<Vec<f64>> = vec![Vec::new(); spec.len()];
    for (&i, &k) in land.iter().zip(&cell_of) {
        by_cell[k].push(points_xy[i][2]);
    }
    let mut median = vec![f64::NAN; spec.len()];
    for (k, zs) in by_cell.iter_mut().enumerate() {
        if !zs.is_empty() {
            median[k] = median_of(zs);
        }
    }
    let mut deviations: Vec<f64> = land
        .iter()
        .zip(&cell_of)
        .map(|(&i, &k)| (points_xy[i][2] - median[k]).abs())
        .collect();
    let sigma_m = 1.4826 * median_of(&mut deviations);
    let mut counts: Vec<f64> = by_cell
        .iter()
        .filter(|z| !z.is_empty())
        .map(|z| z.len() as f64)
        .collect();
    // Three standard deviations of a cell median (1.2533 σ / √n for normal noise).
    let median_noise_m = 3.0 * 1.2533 * sigma_m / median_of(&mut counts).sqrt();
    let surface = ground_surface(
        &Raster { spec, data: median },
        &ClassifyConfig {
            initial_threshold_m: cfg.initial_threshold_m + median_noise_m,
            max_threshold_m: cfg.max_threshold_m + median_noise_m,
            ..cfg.clone()
        },
    );
    (cell_of.iter().map(|&k| surface[k]).collect(), sigma_m)
}

/// The median of a non-empty slice (reordered).
fn median_of(v: &mut [f64]) -> f64 {
    let mid = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable_by(mid, f64::total_cmp);
    *m
}

/// The ground height of every cell of `heights` (NaN where empty) by the progressive
/// morphological filter: the cell's own height where it is ground, the opened surface where an
/// object stands on it.
fn ground_surface(heights: &Raster<f64>, cfg: &ClassifyConfig) -> Vec<f64> {
    let (cols, rows) = (heights.spec.cols, heights.spec.rows);
    let cell = heights.spec.cell_size_m;
    let max_half = ((cfg.max_window_m / cell - 1.0) / 2.0).floor().max(1.0) as usize;
    let mut surface = heights.data.clone();
    let mut object = vec![false; surface.len()];
    let mut prev_window_m = 0.0;
    let mut half = 1usize;
    loop {
        let window_m = (2 * half + 1) as f64 * cell;
        let threshold_m = if half == 1 {
            cfg.initial_threshold_m
        } else {
            (cfg.initial_threshold_m + cfg.slope * (window_m - prev_window_m))
                .min(cfg.max_threshold_m)
        };
        let eroded = window_filter(&surface, cols, rows, half, f64::min);
        let opened = window_filter(&eroded, cols, rows, half, f64::max);
        for k in 0..surface.len() {
            if surface[k] - opened[k] > threshold_m {
                object[k] = true;
            }
        }
        surface = opened;
        prev_window_m = window_m;
        if half >= max_half {
            break;
        }
        half = (half * 2).min(max_half);
    }
    heights
        .data
        .iter()
        .zip(&surface)
        .zip(&object)
        .map(|((&own, &opened), &obj)| if obj { opened } else { own })
        .collect()
}

/// The `pick` (min or max) of every `(2·half + 1)²` window of a row-major grid, NaN cells
/// ignored (NaN where the window holds no value), by a row pass and a column pass.
fn window_filter(
    data: &[f64],
    cols: usize,
    rows: usize,
    half: usize,
    pick: fn(f64, f64) -> f64,
) -> Vec<f64> {
    let fold = |values: &mut dyn Iterator<Item = f64>| {
        values.filter(|v| !v.is_nan()).fold(
            f64::NAN,
            |acc, v| if acc.is_nan() { v } else { pick(acc, v) },
        )
    };
    let mut by_rows = vec![f64::NAN; data.len()];
    for r in 0..rows {
        let row = &data[r * cols..(r + 1) * cols];
        for c in 0..cols {
            let (a, b) = (c.saturating_sub(half), (c + half).min(cols - 1));
            by_rows[r * cols + c] = fold(&mut row[a..=b].iter().copied());
        }
    }
    let mut out = vec![f64::NAN; data.len()];
    for c in 0..cols {
        for r in 0..rows {
            let (a, b) = (r.saturating_sub(half), (r + half).min(rows - 1));
            out[r * cols + c] = fold(&mut (a..=b).map(|rr| by_rows[rr * cols + c]));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn window_filter_matches_brute_force() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for (cols, rows, half) in [(17, 9, 1), (9, 23, 3), (30, 30, 8), (5, 4, 6)] {
            let data: Vec<f64> = (0..cols * rows)
                .map(|_| {
                    if rng.gen_bool(0.3) {
                        f64::NAN
                    } else {
                        rng.gen_range(-5.0..5.0)
                    }
                })
                .collect();
            for pick in [f64::min as fn(f64, f64) -> f64, f64::max] {
                let fast = window_filter(&data, cols, rows, half, pick);
                for r in 0..rows {
                    for c in 0..cols {
                        let mut best = f64::NAN;
                        for rr in r.saturating_sub(half)..=(r + half).min(rows - 1) {
                            for cc in c.saturating_sub(half)..=(c + half).min(cols - 1) {
                                let v = data[rr * cols + cc];
                                if !v.is_nan() {
                                    best = if best.is_nan() { v } else { pick(best, v) };
                                }
                            }
                        }
                        let got = fast[r * cols + c];
                        assert!(
                            got == best || (got.is_nan() && best.is_nan()),
                            "{cols}x{rows} half {half} at ({c},{r}): {got} vs {best}"
                        );
                    }
                }
            }
        }
    }

    /// Sloping noisy ground (5 %), a 20 m × 30 m building 8 m high, a tree, water and noise.
    #[test]
    fn ground_buildings_water_and_noise() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let spec = GridSpec {
            origin_x_m: 500_000.0,
            origin_y_m: 4_000_000.0,
            cell_size_m: 0.5,
            cols: 240,
            rows: 240,
        };
        // The island: x, y in 10..110 m of the grid.
        let mut footprint = Raster::filled(spec, 0u8);
        for r in 20..220 {
            for c in 20..220 {
                footprint.data[spec.index(c, r)] = 1;
            }
        }
        let ground_z = |x: f64| 2.0 + 0.05 * x;
        let mut pts = Vec::new();
        let mut truth = Vec::new();
        for _ in 0..40_000 {
            let (x, y) = (rng.gen_range(10.0..110.0), rng.gen_range(10.0..110.0));
            let on_building = (40.0..60.0).contains(&x) && (30.0..60.0).contains(&y);
            let on_tree = (80.0..84.0).contains(&x) && (80.0..84.0).contains(&y);
            let (z, class) = if on_building {
                (ground_z(x) + 8.0 + rng.gen_range(-0.1..0.1), 1)
            } else if on_tree {
                (ground_z(x) + rng.gen_range(3.0..6.0), 1)
            } else {
                (ground_z(x) + rng.gen_range(-0.15..0.15), 2)
            };
            pts.push([spec.origin_x_m + x, spec.origin_y_m + y, z]);
            truth.push(class);
        }
        for _ in 0..500 {
            let x = rng.gen_range(112.0..119.0);
            pts.push([
                spec.origin_x_m + x,
                spec.origin_y_m + rng.gen_range(0.0..120.0),
                rng.gen_range(-0.2..0.2),
            ]);
            truth.push(9);
        }
        pts.push([spec.origin_x_m + 70.0, spec.origin_y_m + 70.0, -4.0]);
        truth.push(7);
        pts.push([spec.origin_x_m + 115.0, spec.origin_y_m + 5.0, 30.0]);
        truth.push(1);

        let classes = classify_points(&pts, &footprint, &ClassifyConfig::default());
        let wrong = classes
            .iter()
            .zip(&truth)
            .filter(|(c, t)| c.asprs() != **t)
            .count();
        // Only the few points at the building's walls and the tree's edge may be wrong.
        assert!(
            wrong * 200 < pts.len(),
            "{wrong} of {} misclassified",
            pts.len()
        );
        for (k, want) in [(pts.len() - 2, 7), (pts.len() - 1, 1), (pts.len() - 3, 9)] {
            assert_eq!(classes[k].asprs(), want, "point {k}");
        }
        let roof_as_ground = classes
            .iter()
            .zip(&pts)
            .filter(|(c, p)| {
                **c == PointClass::Ground && p[2] > ground_z(p[0] - spec.origin_x_m) + 4.0
            })
            .count();
        assert_eq!(roof_as_ground, 0, "no roof point is ground");
    }

    /// Photogrammetric noise (σ = 1.5 m) on flat ground 1 point per m², a 30 m square building
    /// 15 m high: the noise is ground, the roof is not.
    #[test]
    fn noisy_ground_stays_ground() {
        use rand_distr::{Distribution, Normal};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
        let noise = Normal::new(0.0, 1.5).unwrap();
        let spec = GridSpec {
            origin_x_m: 0.0,
            origin_y_m: 0.0,
            cell_size_m: 1.0,
            cols: 200,
            rows: 200,
        };
        let footprint = Raster::filled(spec, 1u8);
        let on_roof = |x: f64, y: f64| (80.0..110.0).contains(&x) && (80.0..110.0).contains(&y);
        let pts: Vec<[f64; 3]> = (0..40_000)
            .map(|_| {
                let (x, y) = (rng.gen_range(0.0..200.0), rng.gen_range(0.0..200.0));
                let z = 6.0 + if on_roof(x, y) { 15.0 } else { 0.0 } + noise.sample(&mut rng);
                [x, y, z]
            })
            .collect();
        let classes = classify_points(&pts, &footprint, &ClassifyConfig::default());
        let (mut ground, mut bare, mut roof_ground) = (0, 0, 0);
        for (p, c) in pts.iter().zip(&classes) {
            if on_roof(p[0], p[1]) {
                roof_ground += usize::from(*c == PointClass::Ground);
            } else {
                bare += 1;
                ground += usize::from(*c == PointClass::Ground);
            }
        }
        assert!(
            ground as f64 > 0.97 * bare as f64,
            "{ground} of {bare} ground"
        );
        let roof = pts.len() - bare;
        assert!(
            roof_ground * 50 < roof,
            "{roof_ground} of {roof} roof points are ground"
        );
    }

    #[test]
    fn empty_and_all_outside() {
        let spec = GridSpec {
            origin_x_m: 0.0,
            origin_y_m: 0.0,
            cell_size_m: 1.0,
            cols: 3,
            rows: 3,
        };
        let fp = Raster::filled(spec, 0u8);
        assert!(classify_points(&[], &fp, &ClassifyConfig::default()).is_empty());
        let c = classify_points(
            &[[1.0, 1.0, 0.2], [1.0, 1.0, 3.0]],
            &fp,
            &ClassifyConfig::default(),
        );
        assert_eq!(c, vec![PointClass::Water, PointClass::Unclassified]);
    }
}
