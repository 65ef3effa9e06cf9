//! The density grid: points per cell, the local full-cell expectation, coverage.
//!
//! A cell whose eight neighbours all hold points is *interior*. For a coastline that is straight
//! at the scale of a cell, a partly covered cell always has a neighbour wholly in water (the
//! diagonal one on the water side of both axes), so its inland neighbours are not interior
//! because of it, and it is not interior itself: interior cells are full land cells, and their
//! counts measure the local density without edge loss. (Only water features narrower than about
//! two cells, such as a one-cell channel, can make a partly covered cell interior.) The cell's own
//! count is deliberately not part of the test: requiring it to be non-zero would bias the mean
//! interior count up by the factor `1 / (1 − e^-λ)`, 5 % at 3 points per cell, which happens on
//! the sparse side of a 4 × density gradient.
//!
//! The full-cell expectation `λ̂` of a cell comes from the interior cells of a square window
//! around it (`2 r + 1` cells wide; where it holds fewer than 9 interior cells, as on piers and
//! in the sea, `r` doubles until it does):
//! - where the window is all interior: their mean count;
//! - elsewhere (near the coast, on thin features): the least-squares plane through their counts,
//!   evaluated at the cell (held within a factor two of their mean). A coastal cell's interior
//!   cells lie inland of it, so their plain mean is the density half a window inland: under a
//!   2–4 × gradient across a 30,000–60,000 m² island that biased the area by −0.1 to −0.3 % at
//!   2 points/m² and −0.7 to −3.6 % at 0.2 points/m²; the plane removes the first-order part
//!   (measured mean errors within 0.1 % and 1 % respectively). The plane is also used on
//!   widened windows (up to [`PLANE_MAX_WIDENING`] times), so a pier far from interior cells
//!   follows the gradient instead of taking the density of the island's middle (a long pier
//!   under a 4 × ramp at 0.2 points/m²: +1.4 % → −0.2 %). Where the interior cells lie nearly
//!   on a line, the mean.
//!
//! `Σ n / λ̂` is unbiased only if `1 / λ̂` is: for a cell that is not interior, the estimate's
//! noise makes `E[1 / λ̂] ≈ (1 + v) / λ` (relative variance `v`: `1 / points` for the mean, the
//! fit's leverage over `λ̂` for the plane), so its stored expectation is `λ̂ / (1 − v)`. Interior
//! cells need no correction: their own count is part of `λ̂`, and that covariance cancels the
//! same term.

use super::{cells_spanning, AreaError, Extent};
use rayon::prelude::*;

/// Fewest interior cells a window must hold before it is used (about 180 points at 20 points per
/// cell: a 7 % standard error, on cells that are a small share of the area).
const MIN_WINDOW_INTERIOR_CELLS: u32 = 9;

/// Widest window, in multiples of the base window, on which a plane is still fitted.
const PLANE_MAX_WIDENING: usize = 8;

/// Smallest determinant of the interior cells' position covariance (cells⁴) for a plane fit:
/// below it the cells lie nearly on a line and the mean is used.
const MIN_PLANE_SPREAD: f64 = 1.0;

/// Points per cell and the local full-cell expectation on a square grid in local ENU metres.
///
/// Cells are square, `cell_size_m` wide, stored row-major from the south-west: cell
/// `(col, row)` is at index `row * cols + col` and covers east
/// `origin_x_m + col · s .. origin_x_m + (col + 1) · s` and north
/// `origin_y_m + row · s .. origin_y_m + (row + 1) · s`. The grid is anchored one cell west and
/// south of the smallest point coordinates and reaches at least one cell past the largest, so
/// the outermost ring of cells is empty (closed contours for tracing).
#[derive(Debug, Clone, PartialEq)]
pub struct DensityGrid {
    /// East of the grid's west edge, metres.
    pub origin_x_m: f64,
    /// North of the grid's south edge, metres.
    pub origin_y_m: f64,
    /// Cell edge length, metres.
    pub cell_size_m: f64,
    /// Cells west to east.
    pub cols: usize,
    /// Cells south to north.
    pub rows: usize,
    /// Island points in each cell.
    pub counts: Vec<u32>,
    /// Points a fully covered cell at this place is expected to hold (`λ̂`, always > 0; for cells
    /// that are not interior it includes the small noise correction described in the module
    /// documentation, so that `Σ counts / expected` is unbiased).
    pub expected: Vec<f32>,
}

impl DensityGrid {
    /// Index of cell `(col, row)` in [`counts`](Self::counts), `None` outside the grid.
    pub fn index(&self, col: usize, row: usize) -> Option<usize> {
        (col < self.cols && row < self.rows).then_some(row * self.cols + col)
    }

    /// The cell `(col, row)` holding the ENU position (`x_m` east, `y_m` north), `None` outside.
    ///
    /// ```
    /// use atoll::method::area::DensityGrid;
    /// let g = DensityGrid {
    ///     origin_x_m: -2.0, origin_y_m: 10.0, cell_size_m: 2.0, cols: 3, rows: 2,
    ///     counts: vec![0; 6], expected: vec![1.0; 6],
    /// };
    /// assert_eq!(g.cell_of(3.9, 13.0), Some((2, 1)));
    /// assert_eq!(g.cell_of(4.1, 13.0), None);
    /// ```
    pub fn cell_of(&self, x_m: f64, y_m: f64) -> Option<(usize, usize)> {
        let c = ((x_m - self.origin_x_m) / self.cell_size_m).floor();
        let r = ((y_m - self.origin_y_m) / self.cell_size_m).floor();
        let inside = c >= 0.0 && r >= 0.0 && c < self.cols as f64 && r < self.rows as f64;
        inside.then_some((c as usize, r as usize))
    }

    /// ENU position (east, north, metres) of the centre of cell `(col, row)`.
    pub fn cell_centre(&self, col: usize, row: usize) -> [f64; 2] {
        [
            self.origin_x_m + (col as f64 + 0.5) * self.cell_size_m,
            self.origin_y_m + (row as f64 + 0.5) * self.cell_size_m,
        ]
    }

    /// Estimated land fraction of each cell, `counts / expected` (about 1 inside the island,
    /// 0 in the sea, between on the coast; Poisson noise of about `1 / √expected`). This is the
    /// field to trace the coastline on, at level 0.5.
    pub fn coverage(&self) -> Vec<f32> {
        self.counts
            .iter()
            .zip(&self.expected)
            .map(|(&n, &e)| n as f32 / e)
            .collect()
    }

    /// Cells judged land: [`coverage`](Self::coverage) at least 0.5.
    ///
    /// ```
    /// use atoll::method::area::DensityGrid;
    /// let g = DensityGrid {
    ///     origin_x_m: 0.0, origin_y_m: 0.0, cell_size_m: 1.0, cols: 3, rows: 1,
    ///     counts: vec![20, 9, 11], expected: vec![20.0; 3],
    /// };
    /// assert_eq!(g.occupied(), vec![true, false, true]);
    /// ```
    pub fn occupied(&self) -> Vec<bool> {
        self.occupied_above(0.5)
    }

    /// Cells whose coverage is at least `min_coverage`.
    pub fn occupied_above(&self, min_coverage: f32) -> Vec<bool> {
        self.coverage()
            .into_iter()
            .map(|f| f >= min_coverage)
            .collect()
    }

    /// Cells whose 3 × 3 neighbourhood holds points in every cell (the cells that measure the
    /// density).
    pub fn interior(&self) -> Vec<bool> {
        let mut out = Vec::new();
        interior_mask(&self.counts, self.cols, self.rows, &mut out);
        out
    }

    /// `Σ counts / expected × cell_size_m²`: the robust area, square metres.
    pub fn area_m2(&self) -> f64 {
        weighted_area_m2(&self.counts, &self.expected, self.cols, self.cell_size_m)
    }
}

/// Placement and size of a grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Layout {
    pub origin: [f64; 2],
    pub cell_size_m: f64,
    pub cols: usize,
    pub rows: usize,
}

impl Layout {
    /// A grid of `cell_size_m` covering `extent` with one empty cell on every side.
    pub fn covering(
        extent: Extent,
        cell_size_m: f64,
        max_cells: usize,
    ) -> Result<Layout, AreaError> {
        let cols = cells_spanning(extent.max[0] - extent.min[0], cell_size_m) + 2.0;
        let rows = cells_spanning(extent.max[1] - extent.min[1], cell_size_m) + 2.0;
        let cells = cols * rows;
        if cells.is_nan() || cells > max_cells as f64 {
            return Err(AreaError::GridTooLarge {
                cols: cols as u64,
                rows: rows as u64,
                cell_size_m,
                limit: max_cells as u64,
            });
        }
        Ok(Layout {
            origin: [extent.min[0] - cell_size_m, extent.min[1] - cell_size_m],
            cell_size_m,
            cols: cols as usize,
            rows: rows as usize,
        })
    }

    /// Points per cell, row-major.
    pub fn count(&self, points: &[[f64; 2]]) -> Vec<u32> {
        let mut counts = vec![0u32; self.cols * self.rows];
        for p in points {
            // Non-negative by construction of the origin; `as` saturates, `min` keeps the
            // rounding of the far edge inside the grid.
            let c = (((p[0] - self.origin[0]) / self.cell_size_m) as usize).min(self.cols - 1);
            let r = (((p[1] - self.origin[1]) / self.cell_size_m) as usize).min(self.rows - 1);
            if let Some(n) = counts.get_mut(r * self.cols + c) {
                *n = n.saturating_add(1);
            }
        }
        counts
    }
}

/// Marks the interior cells (all eight neighbours occupied; the border ring is never interior)
/// into `out`, returning how many there are.
pub(super) fn interior_mask(
    counts: &[u32],
    cols: usize,
    rows: usize,
    out: &mut Vec<bool>,
) -> usize {
    out.clear();
    out.resize(cols * rows, false);
    if cols < 3 || rows < 3 || counts.len() != cols * rows {
        return 0;
    }
    let occupied = |i: usize| counts[i] > 0;
    let mut total = 0;
    for r in 1..rows - 1 {
        for c in 1..cols - 1 {
            // The cell's own count is not looked at (see the module documentation).
            let (i, up, down) = (r * cols + c, (r + 1) * cols + c, (r - 1) * cols + c);
            let ring = occupied(i - 1)
                && occupied(i + 1)
                && (up - 1..=up + 1).all(occupied)
                && (down - 1..=down + 1).all(occupied);
            if ring {
                out[i] = true;
                total += 1;
            }
        }
    }
    total
}

/// Sums of interior counts and of interior cells over rectangles, from summed-area tables.
#[derive(Debug, Default)]
pub(super) struct Scratch {
    interior: Vec<bool>,
    /// `(cols + 1) × (rows + 1)` prefix sums of interior counts.
    sat_points: Vec<u64>,
    /// `(cols + 1) × (rows + 1)` prefix sums of interior cells.
    sat_cells: Vec<u32>,
}

/// How the full-cell expectation is formed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Expectation {
    /// Half-width of the averaging window, cells (window `2 r + 1` wide).
    pub window_cells: usize,
    /// Points per full cell used when the grid has no interior cell at all.
    pub fallback_per_cell: f64,
    /// Fit a plane to the window's interior counts where the window is not all interior.
    pub linear_trend: bool,
}

/// Interior statistics of one grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct InteriorStats {
    pub cells: usize,
    pub points: u64,
}

impl InteriorStats {
    /// Mean points per interior cell, `None` without interior cells.
    pub fn mean_count(&self) -> Option<f64> {
        (self.cells > 0).then(|| self.points as f64 / self.cells as f64)
    }
}

/// Fills `expected` with the full-cell expectation of every cell (or only of the occupied ones
/// when `only_occupied`, the others left at 0) as the module documentation describes, and
/// returns the interior statistics.
pub(super) fn expected_counts(
    counts: &[u32],
    cols: usize,
    rows: usize,
    how: &Expectation,
    only_occupied: bool,
    scratch: &mut Scratch,
    expected: &mut Vec<f32>,
) -> InteriorStats {
    let cells = interior_mask(counts, cols, rows, &mut scratch.interior);
    let w = cols + 1;
    scratch.sat_points.clear();
    scratch.sat_points.resize(w * (rows + 1), 0);
    scratch.sat_cells.clear();
    scratch.sat_cells.resize(w * (rows + 1), 0);
    for r in 0..rows {
        let (mut run_points, mut run_cells) = (0u64, 0u32);
        for c in 0..cols {
            let i = r * cols + c;
            if scratch.interior[i] {
                run_points += u64::from(counts[i]);
                run_cells += 1;
            }
            let k = (r + 1) * w + c + 1;
            scratch.sat_points[k] = scratch.sat_points[k - w] + run_points;
            scratch.sat_cells[k] = scratch.sat_cells[k - w] + run_cells;
        }
    }
    let points = scratch.sat_points.last().copied().unwrap_or(0);
    let stats = InteriorStats { cells, points };
    let fallback = stats.mean_count().unwrap_or(how.fallback_per_cell) as f32;
    let base = how.window_cells.max(1);
    let sat_points = &scratch.sat_points;
    let sat_cells = &scratch.sat_cells;
    let interior = &scratch.interior;
    let rect = |c0: usize, c1: usize, r0: usize, r1: usize| -> (u64, u32) {
        let p = sat_points[r1 * w + c1] + sat_points[r0 * w + c0]
            - sat_points[r0 * w + c1]
            - sat_points[r1 * w + c0];
        let k = sat_cells[r1 * w + c1] + sat_cells[r0 * w + c0]
            - sat_cells[r0 * w + c1]
            - sat_cells[r1 * w + c0];
        (p, k)
    };
    // The expectation of a cell and the relative variance of that estimate.
    let cell_expectation = |c: usize, r: usize| -> (f64, f64) {
        let mut radius = base;
        loop {
            let (c0, c1) = (c.saturating_sub(radius), (c + radius + 1).min(cols));
            let (r0, r1) = (r.saturating_sub(radius), (r + radius + 1).min(rows));
            let (p, k) = rect(c0, c1, r0, r1);
            let whole = c0 == 0 && r0 == 0 && c1 == cols && r1 == rows;
            if k >= MIN_WINDOW_INTERIOR_CELLS || (whole && k > 0) {
                let mean = p as f64 / f64::from(k);
                let full = k as usize == (c1 - c0) * (r1 - r0);
                if how.linear_trend && radius <= PLANE_MAX_WIDENING * base && !full {
                    let window = Window { c0, c1, r0, r1 };
                    if let Some((value, leverage)) =
                        plane_at(counts, interior, cols, window, [c, r], mean)
                    {
                        return (value, leverage / value);
                    }
                }
                return (mean, 1.0 / p as f64);
            }
            if whole {
                return (f64::from(fallback), 0.0);
            }
            radius *= 2;
        }
    };
    expected.clear();
    expected.resize(cols * rows, 0.0);
    expected
        .par_chunks_mut(cols.max(1))
        .enumerate()
        .for_each(|(r, row)| {
            for (c, e) in row.iter_mut().enumerate() {
                let i = r * cols + c;
                if only_occupied && counts[i] == 0 {
                    continue;
                }
                if cells == 0 {
                    *e = fallback;
                    continue;
                }
                let (value, rel_var) = cell_expectation(c, r);
                // A cell outside its own window's interior set gets E[1 / λ̂] ≈ (1 + var) / λ:
                // divide that noise bias out. Interior cells need no correction: their own count is
                // in λ̂, and the covariance cancels the same term.
                *e = if interior[i] {
                    value
                } else {
                    value / (1.0 - rel_var.min(0.5))
                } as f32;
            }
        });
    stats
}

/// Cell ranges `c0..c1` × `r0..r1` of a window.
#[derive(Debug, Clone, Copy)]
struct Window {
    c0: usize,
    c1: usize,
    r0: usize,
    r1: usize,
}

/// The least-squares plane through the counts of the interior cells of `window`, evaluated at
/// cell `at`, with the leverage of that prediction (its variance over the count variance);
/// `None` when the interior cells do not span two directions. Held within a factor two of the
/// window `mean` so a noisy fit never extrapolates wildly.
///
/// A coastal cell's interior neighbours lie on its landward side, so their plain mean is the
/// density about half a window inland; the plane removes that first-order bias under density
/// gradients (for a full, symmetric window it equals the mean).
fn plane_at(
    counts: &[u32],
    interior: &[bool],
    cols: usize,
    window: Window,
    at: [usize; 2],
    mean: f64,
) -> Option<(f64, f64)> {
    // Moments about the evaluated cell: k, Σx, Σy, Σx², Σxy, Σy², Σn, Σnx, Σny.
    let mut m = [0.0f64; 9];
    for r in window.r0..window.r1 {
        let dy = r as f64 - at[1] as f64;
        for c in window.c0..window.c1 {
            let i = r * cols + c;
            if !interior[i] {
                continue;
            }
            let dx = c as f64 - at[0] as f64;
            let n = f64::from(counts[i]);
            m[0] += 1.0;
            m[1] += dx;
            m[2] += dy;
            m[3] += dx * dx;
            m[4] += dx * dy;
            m[5] += dy * dy;
            m[6] += n;
            m[7] += n * dx;
            m[8] += n * dy;
        }
    }
    let k = m[0];
    let (mx, my, mn) = (m[1] / k, m[2] / k, m[6] / k);
    let (vxx, vxy, vyy) = (m[3] / k - mx * mx, m[4] / k - mx * my, m[5] / k - my * my);
    let (cx, cy) = (m[7] / k - mx * mn, m[8] / k - my * mn);
    let det = vxx * vyy - vxy * vxy;
    if det.is_nan() || det < MIN_PLANE_SPREAD {
        return None;
    }
    let bx = (cx * vyy - cy * vxy) / det;
    let by = (vxx * cy - vxy * cx) / det;
    // Prediction at the cell: offset d = -centroid; leverage (1 + dᵀ V⁻¹ d) / k.
    let spread = (vyy * mx * mx - 2.0 * vxy * mx * my + vxx * my * my) / det;
    let value = (mn - bx * mx - by * my).clamp(0.5 * mean, 2.0 * mean);
    Some((value, (1.0 + spread) / k))
}

/// `Σ n / λ̂ × s²` over the occupied cells, summed row by row so the result is reproducible.
pub(super) fn weighted_area_m2(
    counts: &[u32],
    expected: &[f32],
    cols: usize,
    cell_size_m: f64,
) -> f64 {
    let rows: Vec<f64> = counts
        .par_chunks(cols.max(1))
        .zip(expected.par_chunks(cols.max(1)))
        .map(|(n, e)| {
            n.iter()
                .zip(e)
                .filter(|(&n, &e)| n > 0 && e > 0.0)
                .map(|(&n, &e)| f64::from(n) / f64::from(e))
                .sum::<f64>()
        })
        .collect();
    rows.iter().sum::<f64>() * cell_size_m * cell_size_m
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute_interior(counts: &[u32], cols: usize, rows: usize) -> Vec<bool> {
        (0..cols * rows)
            .map(|i| {
                let (c, r) = ((i % cols) as i64, (i / cols) as i64);
                (-1..=1).all(|dr| {
                    (-1..=1).all(|dc| {
                        let (cc, rr) = (c + dc, r + dr);
                        (dc == 0 && dr == 0 && cc > 0 && rr > 0)
                            || cc >= 0
                                && rr >= 0
                                && (cc as usize) < cols
                                && (rr as usize) < rows
                                && counts[rr as usize * cols + cc as usize] > 0
                    })
                })
            })
            .collect()
    }

    #[test]
    fn interior_mask_matches_brute_force() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        for (cols, rows) in [(1, 1), (3, 3), (7, 5), (20, 13)] {
            let counts: Vec<u32> = (0..cols * rows)
                .map(|_| if rng.gen_bool(0.8) { 3 } else { 0 })
                .collect();
            let mut out = Vec::new();
            let n = interior_mask(&counts, cols, rows, &mut out);
            let brute = brute_interior(&counts, cols, rows);
            assert_eq!(out, brute);
            assert_eq!(n, brute.iter().filter(|b| **b).count());
        }
    }

    #[test]
    fn expectation_is_the_window_mean_of_interior_cells() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let (cols, rows) = (30, 22);
        let counts: Vec<u32> = (0..cols * rows)
            .map(|i| {
                let (c, r) = (i % cols, i / cols);
                let land = (3..25).contains(&c) && (2..19).contains(&r) || (c == 27 && r > 3);
                if land {
                    rng.gen_range(10..30)
                } else {
                    0
                }
            })
            .collect();
        let how = Expectation {
            window_cells: 2,
            fallback_per_cell: 1.0,
            linear_trend: false,
        };
        let mut expected = Vec::new();
        let stats = expected_counts(
            &counts,
            cols,
            rows,
            &how,
            false,
            &mut Scratch::default(),
            &mut expected,
        );
        let interior = brute_interior(&counts, cols, rows);
        assert_eq!(stats.cells, interior.iter().filter(|b| **b).count());
        for i in 0..cols * rows {
            let (c, r) = (i % cols, i / cols);
            // Brute force: grow the window from radius 2 until it holds 9 interior cells.
            let mut radius = 2;
            let want = loop {
                let (mut p, mut k) = (0u64, 0u32);
                for rr in r.saturating_sub(radius)..(r + radius + 1).min(rows) {
                    for cc in c.saturating_sub(radius)..(c + radius + 1).min(cols) {
                        if interior[rr * cols + cc] {
                            p += u64::from(counts[rr * cols + cc]);
                            k += 1;
                        }
                    }
                }
                if k >= MIN_WINDOW_INTERIOR_CELLS {
                    let mean = p as f64 / f64::from(k);
                    // Cells outside the interior carry the 1 / λ̂ noise correction.
                    break if interior[i] {
                        mean
                    } else {
                        mean / (1.0 - 1.0 / p as f64)
                    };
                }
                radius *= 2;
            };
            assert!(
                (f64::from(expected[i]) - want).abs() < 1e-4 * want,
                "cell {c},{r}"
            );
        }
    }

    #[test]
    fn without_interior_cells_the_fallback_applies() {
        let counts = vec![0, 5, 0, 5, 0, 5, 0, 5, 0];
        let how = Expectation {
            window_cells: 1,
            fallback_per_cell: 2.5,
            linear_trend: true,
        };
        let mut expected = Vec::new();
        let stats = expected_counts(
            &counts,
            3,
            3,
            &how,
            true,
            &mut Scratch::default(),
            &mut expected,
        );
        assert_eq!(
            stats,
            InteriorStats {
                cells: 0,
                points: 0
            }
        );
        assert_eq!(expected, vec![0.0, 2.5, 0.0, 2.5, 0.0, 2.5, 0.0, 2.5, 0.0]);
        assert_eq!(
            weighted_area_m2(&counts, &expected, 3, 2.0),
            4.0 * 2.0 * 4.0
        );
    }
}
