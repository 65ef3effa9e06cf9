//! A finer coverage field for tracing the coastline than the density grid's own.
//!
//! The density grid's cells hold about 20 points each, so that the local density `λ̂` is
//! measured well; its coverage `n / λ̂` is then a coarse field, and the coastline traced on it
//! wanders by a good part of a cell across the coast. Here the island points are counted again on
//! cells `1/k` the size, and each fine cell's count is divided by the expectation of the density
//! cell it lies in, scaled by `1/k²`. The density, measured on the coarse cells, is unchanged; only
//! the place where coverage crosses the coastline's level is resolved `k` times finer (with the
//! Poisson noise of `k²` times fewer points a cell, which the polygon smoothing averages along the
//! coast).

use super::DensityGrid;
use crate::method::raster::{GridSpec, Raster};

impl DensityGrid {
    /// Coverage (land fraction, about 1 inland and 0 at sea) of cells `factor` times finer than
    /// this grid's, from the island points' east/north positions (local ENU metres, the points the
    /// grid was built from), each fine cell's count over its density cell's expectation scaled by
    /// `1 / factor²`, smoothed by the 3 × 3 binomial filter when `factor > 1`. The fine grid has this grid's origin and extent (so its outer `factor` rings of
    /// cells are empty, as the coarse grid's outer ring is); `factor` 1 gives
    /// [`coverage`](Self::coverage) on this grid itself. Points outside the grid are ignored.
    ///
    /// ```
    /// use atoll::method::area::DensityGrid;
    /// // A 3 × 3 grid of 2 m cells, its middle cell expecting 8 points.
    /// let g = DensityGrid {
    ///     origin_x_m: 0.0, origin_y_m: 0.0, cell_size_m: 2.0, cols: 3, rows: 3,
    ///     counts: vec![0, 0, 0, 0, 8, 0, 0, 0, 0], expected: vec![8.0; 9],
    /// };
    /// // Eight points in the middle cell's south-west quarter (metres east, north).
    /// let pts = vec![[2.5, 2.5]; 8];
    /// let fine = g.fine_coverage(&pts, 2);
    /// assert_eq!((fine.spec.cols, fine.spec.rows, fine.spec.cell_size_m), (6, 6, 1.0));
    /// // 8 points where 8 / 4 = 2 were expected: coverage 4 in that fine cell, spread by the
    /// // 3 × 3 binomial filter over it (1.0) and its neighbours (0.5 beside, 0.25 diagonally).
    /// assert_eq!(fine.data[2 * 6 + 2], 1.0);
    /// assert_eq!((fine.data[2 * 6 + 3], fine.data[3 * 6 + 3]), (0.5, 0.25));
    /// assert_eq!(fine.data[4 * 6 + 4], 0.0);
    /// ```
    pub fn fine_coverage(&self, points_xy: &[[f64; 2]], factor: usize) -> Raster<f32> {
        let k = factor.max(1);
        let spec = GridSpec {
            origin_x_m: self.origin_x_m,
            origin_y_m: self.origin_y_m,
            cell_size_m: self.cell_size_m / k as f64,
            cols: self.cols * k,
            rows: self.rows * k,
        };
        let mut counts = vec![0u32; spec.cols * spec.rows];
        for p in points_xy {
            let c = ((p[0] - spec.origin_x_m) / spec.cell_size_m).floor();
            let r = ((p[1] - spec.origin_y_m) / spec.cell_size_m).floor();
            if c >= 0.0 && r >= 0.0 && c < spec.cols as f64 && r < spec.rows as f64 {
                counts[r as usize * spec.cols + c as usize] += 1;
            }
        }
        let scale = 1.0 / (k * k) as f32;
        let data = counts
            .iter()
            .enumerate()
            .map(|(i, &n)| {
                let (c, r) = (i % spec.cols, i / spec.cols);
                let coarse = (r / k) * self.cols + c / k;
                let e = self.expected.get(coarse).copied().unwrap_or(0.0) * scale;
                if n == 0 || e <= 0.0 {
                    0.0
                } else {
                    n as f32 / e
                }
            })
            .collect();
        let data = if k > 1 {
            binomial_blur(data, spec.cols, spec.rows)
        } else {
            data
        };
        Raster { spec, data }
    }
}

/// The 3 × 3 binomial filter (`[1 2 1] / 4` along rows, then columns), zero outside the grid: it
/// keeps the sum of a field whose border cells are zero, and spreads each fine cell's Poisson noise
/// over its neighbours (the noise of about 36 cells' worth of points instead of one, at a blur of
/// 0.7 fine cells).
fn binomial_blur(data: Vec<f32>, cols: usize, rows: usize) -> Vec<f32> {
    let at = |v: &[f32], c: isize, r: isize| -> f32 {
        if c < 0 || r < 0 || c >= cols as isize || r >= rows as isize {
            0.0
        } else {
            v[r as usize * cols + c as usize]
        }
    };
    let mut across = vec![0f32; data.len()];
    for r in 0..rows as isize {
        for c in 0..cols as isize {
            across[r as usize * cols + c as usize] =
                0.25 * at(&data, c - 1, r) + 0.5 * at(&data, c, r) + 0.25 * at(&data, c + 1, r);
        }
    }
    let mut out = vec![0f32; data.len()];
    for r in 0..rows as isize {
        for c in 0..cols as isize {
            out[r as usize * cols + c as usize] = 0.25 * at(&across, c, r - 1)
                + 0.5 * at(&across, c, r)
                + 0.25 * at(&across, c, r + 1);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Factor 1 is the grid's own coverage; any factor keeps the total `Σ coverage × cell area`
    /// (the density-weighted area) of the coarse grid, cell by cell.
    #[test]
    fn fine_coverage_keeps_the_coarse_weighted_area() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let pts: Vec<[f64; 2]> = (0..4000)
            .map(|_| [rng.gen_range(3.0..37.0), rng.gen_range(3.0..27.0)])
            .collect();
        let robust =
            crate::method::area::robust_area(&pts, &crate::method::area::AreaConfig::default())
                .unwrap();
        let g = &robust.grid;
        let own = g.fine_coverage(&pts, 1);
        assert_eq!(own.data, g.coverage());
        for k in [2usize, 3, 4] {
            let fine = g.fine_coverage(&pts, k);
            let cell_m2 = fine.spec.cell_size_m * fine.spec.cell_size_m;
            let total: f64 = fine.data.iter().map(|&v| f64::from(v) * cell_m2).sum();
            assert!(
                (total - g.area_m2()).abs() < 1e-3 * g.area_m2(),
                "k = {k}: {total} against {}",
                g.area_m2()
            );
        }
    }
}
