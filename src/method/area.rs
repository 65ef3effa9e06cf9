//! Island area from the island points' horizontal coordinates.
//!
//! Input everywhere is `&[[f64; 2]]`: east and north in local ENU metres (see
//! [`xy_of_positions`] for an aligned [`PointCloud`](crate::method::cloud::PointCloud)). Two estimates:
//!
//! - [`paper_area`]: the published rule (Wu et al.), reported exactly for comparison: rasterise
//!   the points on a grid of cell size `max(2 · d_avg, 0.05 m)`, where `d_avg` is the mean
//!   nearest-neighbour spacing ([`mean_nn_spacing_m`]), and count occupied cells. On randomly
//!   thinned clouds (Poisson-like density) a cell of that size expects about one point, so about
//!   `e^-1 ≈ 37 %` of land cells stay empty and the estimate comes out roughly a third too small.
//! - [`robust_area`]: atoll's headline, density-normalised counting: every point stands for
//!   `1 / ρ̂(x)` of land, with the local density `ρ̂` measured on interior cells of a grid sized so
//!   a full land cell holds about 20 points. It does not change when the cloud is thinned, follows
//!   smooth density gradients, and comes with a Poisson-bootstrap interval. Its
//!   [`DensityGrid`] is the coverage raster the coastline is traced on.

mod bootstrap;
mod density;
mod paper;
mod refine;
mod robust;
mod spacing;

#[cfg(test)]
mod accuracy_tests;
#[cfg(test)]
mod testkit;

pub use density::DensityGrid;
pub use paper::{paper_area, paper_area_with_spacing, PaperArea, PaperAreaConfig};
pub use robust::{robust_area, AreaConfig, RobustArea};
pub use spacing::mean_nn_spacing_m;

use thiserror::Error;

/// Fewest island points either estimator accepts.
pub const MIN_ISLAND_POINTS: usize = 10;

/// Why an area could not be estimated.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AreaError {
    /// Too few island points for any estimate.
    #[error(
        "segmentation kept only {found} island points (at least {needed} are needed); check the \
         masks, or ask for fewer votes per island point"
    )]
    TooFewPoints {
        /// Points given.
        found: usize,
        /// Points required ([`MIN_ISLAND_POINTS`]).
        needed: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error(
        "island point {index} has a non-finite coordinate ({x}, {y}); check the reconstruction \
         and the alignment"
    )]
    NonFiniteCoordinate {
        /// Index of the first bad point.
        index: usize,
        /// Its east coordinate, metres.
        x: f64,
        /// Its north coordinate, metres.
        y: f64,
    },
    /// All points coincide horizontally, so there is no spacing or density to measure.
    #[error(
        "all {count} island points share one horizontal position; the cloud is degenerate \
         (check the alignment scale)"
    )]
    ZeroSpacing {
        /// Points given.
        count: usize,
    },
    /// The points spread over so large an extent that the grid would not fit in memory.
    #[error(
        "the area grid would need {cols} × {rows} cells of {cell_size_m} m (limit {limit} cells); \
         the island points span an implausible extent: remove far outliers from the island points"
    )]
    GridTooLarge {
        /// Columns needed.
        cols: u64,
        /// Rows needed.
        rows: u64,
        /// Cell size, metres.
        cell_size_m: f64,
        /// Largest number of cells allowed.
        limit: u64,
    },
    /// A configuration value is out of range.
    #[error("invalid area configuration: {0}")]
    InvalidConfig(String),
}

/// East and north of each position, as the estimators take them.
///
/// ```
/// use atoll::method::area::xy_of_positions;
/// // Local ENU metres: x east, y north, z up (dropped).
/// assert_eq!(xy_of_positions(&[[1.5, -2.0, 7.0]]), vec![[1.5, -2.0]]);
/// ```
pub fn xy_of_positions(positions: &[[f32; 3]]) -> Vec<[f64; 2]> {
    positions
        .iter()
        .map(|p| [f64::from(p[0]), f64::from(p[1])])
        .collect()
}

/// Axis-aligned bounds of a checked point set, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Extent {
    min: [f64; 2],
    max: [f64; 2],
}

/// Checks the count and finiteness of the points and returns their bounds.
fn checked_extent(points: &[[f64; 2]]) -> Result<Extent, AreaError> {
    if points.len() < MIN_ISLAND_POINTS {
        return Err(AreaError::TooFewPoints {
            found: points.len(),
            needed: MIN_ISLAND_POINTS,
        });
    }
    let mut extent = Extent {
        min: [f64::INFINITY; 2],
        max: [f64::NEG_INFINITY; 2],
    };
    for (index, p) in points.iter().enumerate() {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return Err(AreaError::NonFiniteCoordinate {
                index,
                x: p[0],
                y: p[1],
            });
        }
        extent.min = [extent.min[0].min(p[0]), extent.min[1].min(p[1])];
        extent.max = [extent.max[0].max(p[0]), extent.max[1].max(p[1])];
    }
    Ok(extent)
}

/// Number of cells of size `cell_size_m` needed to cover `span_m` starting at its low end (the
/// point at the high end falls in the last cell).
fn cells_spanning(span_m: f64, cell_size_m: f64) -> f64 {
    (span_m / cell_size_m).floor() + 1.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn too_few_and_non_finite_points_are_refused_with_the_reason() {
        let few = vec![[0.0, 0.0]; 9];
        let e = checked_extent(&few).unwrap_err();
        assert_eq!(
            e,
            AreaError::TooFewPoints {
                found: 9,
                needed: 10
            }
        );
        assert!(e.to_string().contains("only 9 island points"));
        assert!(e.to_string().contains("fewer votes per island point"));

        let mut bad: Vec<[f64; 2]> = (0..12).map(|i| [f64::from(i), 0.0]).collect();
        bad[5][1] = f64::NAN;
        assert!(matches!(
            checked_extent(&bad),
            Err(AreaError::NonFiniteCoordinate { index: 5, .. })
        ));

        let ok: Vec<[f64; 2]> = (0..12).map(|i| [f64::from(i), -f64::from(i)]).collect();
        let e = checked_extent(&ok).unwrap();
        assert_eq!(
            e,
            Extent {
                min: [0.0, -11.0],
                max: [11.0, 0.0]
            }
        );
    }

    #[test]
    fn both_estimators_refuse_tiny_and_degenerate_input() {
        let tiny = vec![[1.0, 1.0], [2.0, 2.0]];
        assert!(matches!(
            paper_area(&tiny, &PaperAreaConfig::default()),
            Err(AreaError::TooFewPoints { found: 2, .. })
        ));
        assert!(matches!(
            robust_area(&tiny, &AreaConfig::default()),
            Err(AreaError::TooFewPoints { found: 2, .. })
        ));
        let same = vec![[3.0, 4.0]; 50];
        assert!(matches!(
            robust_area(&same, &AreaConfig::default()),
            Err(AreaError::ZeroSpacing { count: 50 })
        ));
        let mut inf: Vec<[f64; 2]> = (0..20).map(|i| [f64::from(i), 0.0]).collect();
        inf[19][0] = f64::INFINITY;
        assert!(matches!(
            robust_area(&inf, &AreaConfig::default()),
            Err(AreaError::NonFiniteCoordinate { index: 19, .. })
        ));
        assert!(matches!(
            paper_area(&inf, &PaperAreaConfig::default()),
            Err(AreaError::NonFiniteCoordinate { index: 19, .. })
        ));
    }

    #[test]
    fn positions_keep_east_and_north() {
        let xy = xy_of_positions(&[[1.0, 2.0, 3.0], [-4.0, 5.5, 0.0]]);
        assert_eq!(xy, vec![[1.0, 2.0], [-4.0, 5.5]]);
    }
}
