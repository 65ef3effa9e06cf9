//! Regular grids shared by the area, coastline and product stages.
//!
//! Convention, used everywhere: cell `(col, row)` covers
//! `[origin_x_m + col·s, origin_x_m + (col+1)·s) × [origin_y_m + row·s, origin_y_m + (row+1)·s)`
//! with `s = cell_size_m`; row 0 is the southern-most row (y grows north), data are row-major
//! (`index = row·cols + col`). Coordinates are metres in whatever planar frame the grid states
//! (local ENU for the measurement grids, UTM for the GIS products).

/// Geometry of a regular grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridSpec {
    /// x (east) of the grid's south-west corner, metres.
    pub origin_x_m: f64,
    /// y (north) of the grid's south-west corner, metres.
    pub origin_y_m: f64,
    /// Side of a square cell, metres.
    pub cell_size_m: f64,
    /// Number of columns.
    pub cols: usize,
    /// Number of rows.
    pub rows: usize,
}

impl GridSpec {
    /// Number of cells.
    pub fn len(&self) -> usize {
        self.cols * self.rows
    }

    /// True when the grid has no cell.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The cell holding (x, y), metres, or `None` outside the grid.
    ///
    /// ```
    /// use atoll::method::raster::GridSpec;
    /// let g = GridSpec { origin_x_m: 0.0, origin_y_m: 0.0, cell_size_m: 2.0, cols: 3, rows: 2 };
    /// assert_eq!(g.cell_of(5.9, 0.1), Some((2, 0)));
    /// assert_eq!(g.cell_of(6.0, 0.1), None);
    /// ```
    pub fn cell_of(&self, x_m: f64, y_m: f64) -> Option<(usize, usize)> {
        let c = ((x_m - self.origin_x_m) / self.cell_size_m).floor();
        let r = ((y_m - self.origin_y_m) / self.cell_size_m).floor();
        if c >= 0.0 && r >= 0.0 && (c as usize) < self.cols && (r as usize) < self.rows {
            Some((c as usize, r as usize))
        } else {
            None
        }
    }

    /// Centre of cell (col, row), metres.
    pub fn cell_centre(&self, col: usize, row: usize) -> [f64; 2] {
        [
            self.origin_x_m + (col as f64 + 0.5) * self.cell_size_m,
            self.origin_y_m + (row as f64 + 0.5) * self.cell_size_m,
        ]
    }

    /// Row-major index of (col, row).
    pub fn index(&self, col: usize, row: usize) -> usize {
        row * self.cols + col
    }
}

/// A grid of values.
#[derive(Debug, Clone, PartialEq)]
pub struct Raster<T> {
    /// The geometry.
    pub spec: GridSpec,
    /// Row-major values, `spec.len()` of them, row 0 south.
    pub data: Vec<T>,
}

impl<T: Clone> Raster<T> {
    /// A raster filled with `value`.
    pub fn filled(spec: GridSpec, value: T) -> Raster<T> {
        Raster {
            spec,
            data: vec![value; spec.len()],
        }
    }

    /// The value at (col, row), or `None` outside the grid.
    pub fn get(&self, col: usize, row: usize) -> Option<&T> {
        if col < self.spec.cols && row < self.spec.rows {
            self.data.get(self.spec.index(col, row))
        } else {
            None
        }
    }
}

/// The lower and upper quantile of the display range: the 2nd and 98th percentiles.
pub const DISPLAY_QUANTILES: [f64; 2] = [0.02, 0.98];

/// The height range the ramp spans, metres: the 2nd and 98th percentile of the finite heights
/// (nearest rank), so a few floaters or noisy cells do not wash the island out; `None` when
/// there is none. A single value `v` gives `[v, v + 1]` so the ramp still has a width.
///
/// ```
/// let v: Vec<f32> = (0..=100).map(|i| i as f32).chain([f32::NAN, 1e4]).collect();
/// // 0, 1, ..., 100 m and a 10 km spike: the spike does not stretch the range.
/// assert_eq!(atoll::method::raster::display_range(&v), Some([2.0, 99.0]));
/// ```
pub fn display_range(heights_m: &[f32]) -> Option<[f64; 2]> {
    let mut v: Vec<f32> = heights_m
        .iter()
        .copied()
        .filter(|x| x.is_finite())
        .collect();
    if v.is_empty() {
        return None;
    }
    v.sort_unstable_by(f32::total_cmp);
    let at = |q: f64| f64::from(v[((q * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)]);
    let (lo, hi) = (at(DISPLAY_QUANTILES[0]), at(DISPLAY_QUANTILES[1]));
    Some(if hi > lo { [lo, hi] } else { [lo, lo + 1.0] })
}
