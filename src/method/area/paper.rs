//! The published grid-occupancy area rule (Wu et al.), reproduced exactly.

use super::{cells_spanning, checked_extent, mean_nn_spacing_m, AreaError};
use rayon::prelude::*;

/// Parameters of the published rule: cell size `max(spacing_factor · d_avg, min_cell_size_m)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperAreaConfig {
    /// Multiple of the mean nearest-neighbour spacing used as cell size (the paper: 2).
    pub spacing_factor: f64,
    /// Smallest cell size, metres (the paper: 0.05 m).
    pub min_cell_size_m: f64,
}

impl Default for PaperAreaConfig {
    fn default() -> Self {
        PaperAreaConfig {
            spacing_factor: 2.0,
            min_cell_size_m: 0.05,
        }
    }
}

/// The paper's estimate and the figures behind it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperArea {
    /// Grid cell size, metres.
    pub cell_size_m: f64,
    /// Mean horizontal nearest-neighbour spacing of the points, metres.
    pub mean_spacing_m: f64,
    /// Cells holding at least one point.
    pub occupied_cells: u64,
    /// `occupied_cells × cell_size_m²`, square metres.
    pub area_m2: f64,
}

/// Largest index along one axis (cell keys pack column and row in 32 bits each).
const MAX_CELLS_PER_AXIS: f64 = 4_294_967_295.0;

/// The published area rule: grid cell size `s = max(2 · d_avg, 0.05 m)`, where `d_avg` is the
/// mean 2-D nearest-neighbour spacing ([`mean_nn_spacing_m`], duplicates counting 0), and area
/// `A = occupied cells × s²`.
///
/// Points are `[east, north]` in local ENU metres. The grid is anchored at the smallest east and
/// north coordinate of the points: the point `(x, y)` lies in column
/// `floor((x − min x) / s)` and row `floor((y − min y) / s)`. The paper does not state its
/// anchoring; the result moves by a fraction of a boundary cell with it. Occupied cells are
/// counted exactly (sorted cell keys), so no dense raster is allocated.
///
/// On Poisson-like (randomly thinned) clouds `d_avg ≈ 0.5 / √ρ`, so a cell expects `ρ s² ≈ 1`
/// point and about `e^-1 ≈ 37 %` of land cells stay empty: this estimate is biased low by about a
/// third, which is why atoll's headline is [`robust_area`](super::robust_area).
///
/// ```
/// use atoll::method::area::{paper_area, PaperAreaConfig};
/// // A 10 × 10 lattice with 1 m spacing, ENU metres: d_avg = 1 m, cell 2 m, 5 × 5 cells.
/// let pts: Vec<[f64; 2]> =
///     (0..100).map(|i| [f64::from(i % 10), f64::from(i / 10)]).collect();
/// let a = paper_area(&pts, &PaperAreaConfig::default()).unwrap();
/// assert_eq!(a.cell_size_m, 2.0);
/// assert_eq!(a.occupied_cells, 25);
/// assert_eq!(a.area_m2, 100.0);
/// ```
pub fn paper_area(points: &[[f64; 2]], config: &PaperAreaConfig) -> Result<PaperArea, AreaError> {
    paper_area_with_spacing(points, None, config)
}

/// [`paper_area`] with the points' mean nearest-neighbour spacing, metres, already known
/// (`Some`, e.g. from [`robust_area`](super::robust_area) of the same points, which saves the
/// nearest-neighbour search), or computed here (`None`).
///
/// ```
/// use atoll::method::area::{mean_nn_spacing_m, paper_area, paper_area_with_spacing, PaperAreaConfig};
/// // A 10 × 10 lattice with 1 m spacing, ENU metres.
/// let pts: Vec<[f64; 2]> =
///     (0..100).map(|i| [f64::from(i % 10), f64::from(i / 10)]).collect();
/// let cfg = PaperAreaConfig::default();
/// let known = paper_area_with_spacing(&pts, mean_nn_spacing_m(&pts), &cfg).unwrap();
/// assert_eq!(known, paper_area(&pts, &cfg).unwrap());
/// ```
pub fn paper_area_with_spacing(
    points: &[[f64; 2]],
    mean_spacing_m: Option<f64>,
    config: &PaperAreaConfig,
) -> Result<PaperArea, AreaError> {
    if !(config.spacing_factor.is_finite() && config.spacing_factor > 0.0) {
        return Err(AreaError::InvalidConfig(format!(
            "spacing_factor must be a positive number, got {}",
            config.spacing_factor
        )));
    }
    if !(config.min_cell_size_m.is_finite() && config.min_cell_size_m >= 0.0) {
        return Err(AreaError::InvalidConfig(format!(
            "min_cell_size_m must be zero or a positive number of metres, got {}",
            config.min_cell_size_m
        )));
    }
    let extent = checked_extent(points)?;
    let mean_spacing_m = mean_spacing_m
        .or_else(|| mean_nn_spacing_m(points))
        .unwrap_or(0.0);
    let cell_size_m = (config.spacing_factor * mean_spacing_m).max(config.min_cell_size_m);
    if cell_size_m <= 0.0 {
        return Err(AreaError::ZeroSpacing {
            count: points.len(),
        });
    }
    let cols = cells_spanning(extent.max[0] - extent.min[0], cell_size_m);
    let rows = cells_spanning(extent.max[1] - extent.min[1], cell_size_m);
    // Defensive: d_avg ≥ (extent / points), so the grid has at most about points / 2 columns.
    if cols.is_nan() || rows.is_nan() || cols > MAX_CELLS_PER_AXIS || rows > MAX_CELLS_PER_AXIS {
        return Err(AreaError::GridTooLarge {
            cols: cols as u64,
            rows: rows as u64,
            cell_size_m,
            limit: u64::MAX,
        });
    }
    let mut keys: Vec<u64> = points
        .par_iter()
        .map(|p| {
            // Both quotients are in 0..=MAX_CELLS_PER_AXIS by the check above.
            let col = ((p[0] - extent.min[0]) / cell_size_m).floor() as u64;
            let row = ((p[1] - extent.min[1]) / cell_size_m).floor() as u64;
            (col << 32) | row
        })
        .collect();
    keys.par_sort_unstable();
    let occupied_cells = 1 + keys.windows(2).filter(|w| w[0] != w[1]).count() as u64;
    Ok(PaperArea {
        cell_size_m,
        mean_spacing_m,
        occupied_cells,
        area_m2: occupied_cells as f64 * cell_size_m * cell_size_m,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::collections::HashSet;

    #[test]
    fn counts_occupied_cells_like_a_hash_set() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let pts: Vec<[f64; 2]> = (0..5000)
            .map(|_| {
                let r: f64 = rng.gen_range(0.0..30.0);
                let t: f64 = rng.gen_range(0.0..std::f64::consts::TAU);
                [100.0 + r * t.cos(), -40.0 + r * t.sin()]
            })
            .collect();
        let a = paper_area(&pts, &PaperAreaConfig::default()).unwrap();
        let d = mean_nn_spacing_m(&pts).unwrap();
        let min_x = pts.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min);
        let min_y = pts.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min);
        let s = 2.0 * d;
        let cells: HashSet<(i64, i64)> = pts
            .iter()
            .map(|p| {
                (
                    ((p[0] - min_x) / s).floor() as i64,
                    ((p[1] - min_y) / s).floor() as i64,
                )
            })
            .collect();
        assert_eq!(a.mean_spacing_m, d);
        assert_eq!(a.cell_size_m, s);
        assert_eq!(a.occupied_cells, cells.len() as u64);
        assert_eq!(a.area_m2, cells.len() as f64 * s * s);
    }

    #[test]
    fn the_minimum_cell_size_applies_to_dense_clouds() {
        // 1 cm lattice: 2 · d_avg = 2 cm < 5 cm.
        let pts: Vec<[f64; 2]> = (0..400)
            .map(|i| [0.01 * f64::from(i % 20), 0.01 * f64::from(i / 20)])
            .collect();
        let a = paper_area(&pts, &PaperAreaConfig::default()).unwrap();
        assert_eq!(a.cell_size_m, 0.05);
        // Columns 0..=3 (0.19 / 0.05 = 3.8) in both directions.
        assert_eq!(a.occupied_cells, 16);
    }

    #[test]
    fn bad_configs_and_degenerate_clouds_are_errors() {
        let pts: Vec<[f64; 2]> = (0..20).map(|i| [f64::from(i), 0.0]).collect();
        for config in [
            PaperAreaConfig {
                spacing_factor: 0.0,
                ..Default::default()
            },
            PaperAreaConfig {
                spacing_factor: f64::NAN,
                ..Default::default()
            },
            PaperAreaConfig {
                min_cell_size_m: -1.0,
                ..Default::default()
            },
        ] {
            assert!(matches!(
                paper_area(&pts, &config),
                Err(AreaError::InvalidConfig(_))
            ));
        }
        let same = vec![[1.0, 1.0]; 20];
        let zero_min = PaperAreaConfig {
            min_cell_size_m: 0.0,
            ..Default::default()
        };
        assert_eq!(
            paper_area(&same, &zero_min),
            Err(AreaError::ZeroSpacing { count: 20 })
        );
        // With the 5 cm floor, coincident points still make one occupied cell.
        let a = paper_area(&same, &PaperAreaConfig::default()).unwrap();
        assert_eq!(a.occupied_cells, 1);
    }
}
