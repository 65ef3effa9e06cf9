//! atoll's robust area: density-normalised counting with a Poisson-bootstrap interval.
//!
//! Every island point stands for `1 / ρ(x)` of land, where `ρ` is the local point density:
//! `A = Σ_i 1 / ρ(x_i)` is unbiased for the land area whatever the density field, as long as
//! `ρ` is known. It is estimated on a grid:
//!
//! 1. The cell size `s` is chosen so a full land cell holds about `target_points_per_cell`
//!    points: first from the mean nearest-neighbour spacing `d` through the Poisson relation
//!    `d ≈ 0.5 / √ρ`, then refined from the mean count of interior cells until it holds (so
//!    clouds that are not Poisson-like, such as lattices, get the right cell too).
//! 2. Points are counted per cell (`n_c`). Interior cells (all eight neighbours occupied) are
//!    full land cells; their counts around each cell give its full-cell expectation `λ̂_c`
//!    (window mean, or a local plane near the coast; thin features and the sea take their
//!    neighbourhood's; see [`DensityGrid`]).
//! 3. `A = Σ_c n_c / λ̂_c × s²`: interior cells count about one cell each, coastal cells the
//!    fraction their points say.
//!
//! Why it is stable under random thinning: thinning scales `n_c` and `λ̂_c` together, and the
//! cell size adapts so a full cell always holds about the same number of points. Why it is
//! accurate: partial coastal cells are counted by their fraction, not as whole cells, and no
//! land cell is lost because its few points happened to miss it (the `e^-1` loss of the paper's
//! rule). In the interior the per-cell errors cancel (each count appears once in the numerator
//! and, averaged, once in the denominators), so the sampling error is that of the coastal cells:
//! about `√((1 − p) / (p N))` relative for `N` points of which a share `p` is interior.
//!
//! Measured on Poisson samples of a disc, an L with a lagoon and a disc with a 15 m × 300 m
//! pier (30,000–60,000 m²), with uniform density, a 4 × east–west ramp and a radial fall to half
//! at the coast, three seeds each (`accuracy_tests::tuning`): at 20 points/m² (0.5–1.2 million
//! points) mean error within ±0.01 %, r.m.s. ≤ 0.03 %; at 2 points/m² within ±0.07 %,
//! r.m.s. ≤ 0.22 %; at 0.2 points/m² (5,000–12,000 points) +0.1 % (uniform), −0.2 % (ramp),
//! −1.0 % (radial), r.m.s. 0.5–1.9 %. The defaults (20 points per cell, window half-width 2)
//! were the best of 8–40 points per cell and half-widths 1–6: fewer points per cell leave the
//! sparse side of a gradient with 2–3 points per cell, wider windows reach across the curvature
//! of the density field on sparse clouds. The paper's rule on the same samples: −37 % to −40 %.
//!
//! Limits: points outside the true coast (segmentation noise) each add `1 / ρ` of area; a thin
//! feature far from any interior cell takes an extrapolated density; water features narrower
//! than about two cells are partly counted as land.
//!
//! The interval is a Poisson bootstrap: each cell's count is redrawn as Poisson(`n_c`) (every
//! point weighted Poisson(1)), `λ̂` and the area recomputed, and the percentile interval of the
//! replicates taken, moved so their median sits on the estimate (resampling already-noisy counts
//! shifts the replicates a little where the estimator itself is unbiased). It is the sampling
//! uncertainty of the point cloud only; segmentation and alignment (scale)
//! errors are not in it.

use super::bootstrap::{centred_percentile_interval, PoissonCounts};
use super::density::{expected_counts, interior_mask, Expectation, Layout, Scratch};
use super::{checked_extent, mean_nn_spacing_m, AreaError, DensityGrid};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Rounds of cell-size refinement at most.
const MAX_REFINEMENTS: usize = 8;

/// Refinement stops once the cell size changes by less than this fraction.
const CELL_SIZE_TOLERANCE: f64 = 0.02;

/// Tuning of [`robust_area`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AreaConfig {
    /// Points a full land cell should hold on average (the density grid's cell size follows).
    /// More points per cell: steadier local density; fewer: finer coverage raster. Default 20.
    pub target_points_per_cell: f64,
    /// Half-width, in cells, of the window whose interior cells give each cell's expectation
    /// (window `2 r + 1` cells wide, doubled where it holds fewer than 9 interior cells).
    /// Default 2.
    pub window_cells: usize,
    /// Poisson-bootstrap replicates for the interval; 0 gives the interval `[area, area]`.
    /// Default 200.
    pub bootstrap_replicates: usize,
    /// Coverage of the interval, in (0, 1). Default 0.95.
    pub confidence: f64,
    /// Seed of the bootstrap (results are reproducible, whatever the thread count). Default 1.
    pub seed: u64,
    /// Fit a local plane to the interior counts near the coast instead of taking their mean
    /// (removes the bias of density gradients at the coast). Default true.
    pub linear_trend: bool,
    /// Largest density grid, cells (about 20 bytes each while estimating). Default 50 million.
    pub max_grid_cells: usize,
}

impl Default for AreaConfig {
    fn default() -> Self {
        AreaConfig {
            target_points_per_cell: 20.0,
            window_cells: 2,
            bootstrap_replicates: 200,
            confidence: 0.95,
            seed: 1,
            linear_trend: true,
            max_grid_cells: 50_000_000,
        }
    }
}

impl AreaConfig {
    fn check(&self) -> Result<(), AreaError> {
        let bad = |what: String| Err(AreaError::InvalidConfig(what));
        if !(self.target_points_per_cell.is_finite() && self.target_points_per_cell >= 1.0) {
            return bad(format!(
                "target_points_per_cell must be at least 1, got {}",
                self.target_points_per_cell
            ));
        }
        if self.window_cells == 0 {
            return bad("window_cells must be at least 1".into());
        }
        if !(self.confidence > 0.0 && self.confidence < 1.0) {
            return bad(format!(
                "confidence must be between 0 and 1, got {}",
                self.confidence
            ));
        }
        if self.max_grid_cells < 9 {
            return bad(format!(
                "max_grid_cells must be at least 9, got {}",
                self.max_grid_cells
            ));
        }
        Ok(())
    }
}

/// atoll's area estimate, its interval, and the density grid behind it.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustArea {
    /// Land area, square metres.
    pub area_m2: f64,
    /// Poisson-bootstrap percentile interval of the area at `confidence`, centred on the
    /// estimate by the replicates' median, square metres
    /// (sampling uncertainty only).
    pub interval_m2: [f64; 2],
    /// Coverage of `interval_m2`.
    pub confidence: f64,
    /// Density grid cell size, metres.
    pub cell_size_m: f64,
    /// Mean points per interior (full land) cell.
    pub points_per_cell: f64,
    /// Mean horizontal nearest-neighbour spacing of the points, metres.
    pub mean_spacing_m: f64,
    /// Interior cells that measured the density (0: the grid fell back to the mean count of
    /// occupied cells, and the area is only rough).
    pub interior_cells: usize,
    /// Counts, expectations and coverage per cell.
    pub grid: DensityGrid,
}

/// atoll's robust island area: density-normalised counting on an adaptive grid, with a
/// Poisson-bootstrap interval (see the module documentation of `area::robust` for the method).
///
/// Points are `[east, north]` in local ENU metres (one per island point); the area is in square
/// metres of that plane. The same island thinned at random to any fraction of its points gives
/// the same area up to sampling noise.
///
/// ```
/// use atoll::method::area::{robust_area, AreaConfig};
/// use rand::{Rng, SeedableRng};
/// // A 40 m × 25 m rectangle (1000 m²) sampled at random, about 5 points per m², ENU metres.
/// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
/// let pts: Vec<[f64; 2]> =
///     (0..5000).map(|_| [rng.gen_range(0.0..40.0), rng.gen_range(0.0..25.0)]).collect();
/// let a = robust_area(&pts, &AreaConfig::default()).unwrap();
/// assert!((a.area_m2 / 1000.0 - 1.0).abs() < 0.03);
/// assert!(a.interval_m2[0] <= a.area_m2 && a.area_m2 <= a.interval_m2[1]);
/// ```
pub fn robust_area(points: &[[f64; 2]], config: &AreaConfig) -> Result<RobustArea, AreaError> {
    config.check()?;
    let extent = checked_extent(points)?;
    let span = [extent.max[0] - extent.min[0], extent.max[1] - extent.min[1]];
    if span[0] <= 0.0 && span[1] <= 0.0 {
        return Err(AreaError::ZeroSpacing {
            count: points.len(),
        });
    }
    let mean_spacing_m = mean_nn_spacing_m(points).unwrap_or(0.0);
    let target = config.target_points_per_cell;
    // Seed: Poisson relation d = 0.5 / sqrt(rho) and s = sqrt(target / rho); without spacing
    // (every point duplicated), the cell a bounding-box-filling cloud would need.
    let mut cell_size_m = if mean_spacing_m > 0.0 {
        2.0 * mean_spacing_m * target.sqrt()
    } else {
        span[0].max(span[1]) * (target / points.len() as f64).sqrt()
    };
    // Keep the grid within bounds: coarser cells only make refinement take another round.
    while Layout::covering(extent, cell_size_m, config.max_grid_cells).is_err() {
        cell_size_m *= 2.0;
    }

    let mut scratch_mask = Vec::new();
    let (mut layout, mut counts);
    let mut round = 0;
    loop {
        layout = Layout::covering(extent, cell_size_m, config.max_grid_cells)?;
        counts = layout.count(points);
        round += 1;
        if round >= MAX_REFINEMENTS {
            break;
        }
        let cells = interior_mask(&counts, layout.cols, layout.rows, &mut scratch_mask);
        let interior_points: u64 = counts
            .iter()
            .zip(&scratch_mask)
            .filter(|(_, inside)| **inside)
            .map(|(&n, _)| u64::from(n))
            .sum();
        let next = if cells == 0 {
            // Too fine to fill cells, or a thin feature: try coarser cells.
            cell_size_m * 2.0
        } else {
            let per_cell = interior_points as f64 / cells as f64;
            cell_size_m * (target / per_cell).sqrt()
        };
        if (next / cell_size_m - 1.0).abs() < CELL_SIZE_TOLERANCE {
            break;
        }
        cell_size_m = next;
    }

    let occupied = counts.iter().filter(|&&n| n > 0).count().max(1);
    let how = Expectation {
        window_cells: config.window_cells,
        fallback_per_cell: points.len() as f64 / occupied as f64,
        linear_trend: config.linear_trend,
    };
    let mut expected = Vec::new();
    let stats = expected_counts(
        &counts,
        layout.cols,
        layout.rows,
        &how,
        false,
        &mut Scratch::default(),
        &mut expected,
    );
    let grid = DensityGrid {
        origin_x_m: layout.origin[0],
        origin_y_m: layout.origin[1],
        cell_size_m: layout.cell_size_m,
        cols: layout.cols,
        rows: layout.rows,
        counts,
        expected,
    };
    let area_m2 = grid.area_m2();
    let interval_m2 = bootstrap_interval(&grid, &how, config).unwrap_or([area_m2, area_m2]);
    Ok(RobustArea {
        area_m2,
        interval_m2,
        confidence: config.confidence,
        cell_size_m: grid.cell_size_m,
        points_per_cell: stats.mean_count().unwrap_or(how.fallback_per_cell),
        mean_spacing_m,
        interior_cells: stats.cells,
        grid,
    })
}

/// Percentile interval of the area over Poisson-bootstrap replicates of the cell counts.
fn bootstrap_interval(
    grid: &DensityGrid,
    how: &Expectation,
    config: &AreaConfig,
) -> Option<[f64; 2]> {
    let max_count = grid.counts.iter().copied().max().unwrap_or(0);
    let draws = PoissonCounts::new(max_count);
    let mut areas: Vec<f64> = (0..config.bootstrap_replicates)
        .into_par_iter()
        .map_init(
            || (Scratch::default(), Vec::new(), Vec::new()),
            |(scratch, counts, expected), replicate| {
                let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
                rng.set_stream(replicate as u64);
                counts.clear();
                counts.extend(grid.counts.iter().map(|&n| draws.sample(n, &mut rng)));
                expected_counts(counts, grid.cols, grid.rows, how, true, scratch, expected);
                super::density::weighted_area_m2(counts, expected, grid.cols, grid.cell_size_m)
            },
        )
        .collect();
    centred_percentile_interval(&mut areas, config.confidence, grid.area_m2())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invalid_configs_are_refused() {
        let pts: Vec<[f64; 2]> = (0..100)
            .map(|i| [f64::from(i % 10), f64::from(i / 10)])
            .collect();
        for config in [
            AreaConfig {
                target_points_per_cell: 0.5,
                ..Default::default()
            },
            AreaConfig {
                target_points_per_cell: f64::INFINITY,
                ..Default::default()
            },
            AreaConfig {
                window_cells: 0,
                ..Default::default()
            },
            AreaConfig {
                confidence: 1.0,
                ..Default::default()
            },
            AreaConfig {
                confidence: f64::NAN,
                ..Default::default()
            },
            AreaConfig {
                max_grid_cells: 4,
                ..Default::default()
            },
        ] {
            assert!(matches!(
                robust_area(&pts, &config),
                Err(AreaError::InvalidConfig(_))
            ));
        }
    }

    #[test]
    fn results_are_reproducible_and_the_seed_matters() {
        let pts: Vec<[f64; 2]> = (0..3000)
            .map(|i| {
                let t = f64::from(i) * 2.399_963;
                let r = 30.0 * (f64::from(i) / 3000.0).sqrt();
                [r * t.cos(), r * t.sin()]
            })
            .collect();
        let config = AreaConfig {
            bootstrap_replicates: 50,
            ..Default::default()
        };
        let a = robust_area(&pts, &config).unwrap();
        let b = robust_area(&pts, &config).unwrap();
        assert_eq!(a, b);
        let c = robust_area(&pts, &AreaConfig { seed: 9, ..config }).unwrap();
        assert_eq!(a.area_m2, c.area_m2);
        assert_ne!(a.interval_m2, c.interval_m2);
        let none = robust_area(
            &pts,
            &AreaConfig {
                bootstrap_replicates: 0,
                ..config
            },
        )
        .unwrap();
        assert_eq!(none.interval_m2, [none.area_m2, none.area_m2]);
    }

    #[test]
    fn a_line_of_points_is_rough_but_not_a_panic() {
        let pts: Vec<[f64; 2]> = (0..50).map(|i| [f64::from(i), 0.0]).collect();
        let a = robust_area(&pts, &AreaConfig::default()).unwrap();
        assert_eq!(a.interior_cells, 0);
        assert!(a.area_m2.is_finite() && a.area_m2 > 0.0);
    }
}
