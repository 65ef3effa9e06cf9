//! Smoothing of the height map within its own noise: a robust local plane fit over a small
//! window of island cells, the change of every cell capped at a few times the noise.
//!
//! The raw height map (each cell the median height of its points) is as noisy as the
//! reconstruction's depths: on the Liberty Island sample neighbouring cells differ by a median
//! 0.99 m, so slope and hillshade drawn from it show the noise, not the ground. Here:
//!
//! 1. the noise of a cell, σ, is estimated from the raw cells themselves: the median absolute
//!    difference of 4-neighbouring measured cells over `0.6745·√2` (for independent Gaussian
//!    noise of σ the difference of two cells has median absolute value `0.6745·√2·σ`);
//!    [`height_noise_m`];
//! 2. each island cell gets the value at its centre of a plane fitted by iteratively reweighted
//!    least squares to the island cells of the `(2r + 1)²` window round it: tricube weights by
//!    distance, times Tukey's biweight `(1 − (residual / c·σ)²)²` (0 beyond `c·σ`) so that a
//!    building or a cliff beside the cell does not pull the fit (starting from the window's
//!    median, a level plane, and refitted a few times); a window whose
//!    cells lie on a line (a pier one cell wide) fits that line;
//! 3. the change is capped: `smoothed = raw + clamp(fit − raw, −c·σ, c·σ)`, so no cell moves
//!    further than the noise can explain, and real steps larger than that survive in part.
//!
//! Only island cells (finite values) enter a window and only they get a value: cells outside the
//! island stay NaN (nodata) and never lend their value, so nothing is blurred across the
//! coastline. Pure computation on a [`Raster`]: heights in metres, on whatever projected grid the
//! raster has (the products' UTM zone in atoll).
//!
//! ```
//! use atoll::method::georef::rasters::smooth::{neighbour_differences, smooth_heights, HeightSmoothConfig};
//! use atoll::method::raster::{GridSpec, Raster};
//! // A 40 × 40 m slope of 0.1 (heights in metres on a 1 m grid of, say, WGS 84 / UTM zone 18N)
//! // with ±1 m of chequered noise, and sea (NaN) in the first column.
//! let spec = GridSpec { origin_x_m: 580_000.0, origin_y_m: 4_504_000.0, cell_size_m: 1.0, cols: 40, rows: 40 };
//! let data = (0..1600).map(|i| {
//!     let (c, r) = (i % 40, i / 40);
//!     if c == 0 { f32::NAN } else { 0.1 * c as f32 + if (c + r) % 2 == 0 { 1.0 } else { -1.0 } }
//! }).collect();
//! let raw = Raster { spec, data };
//! let s = smooth_heights(&raw, None, &HeightSmoothConfig::default()).unwrap();
//! assert!(s.height_m.data[0].is_nan()); // the sea stays nodata
//! let before = neighbour_differences(&raw).unwrap();
//! let after = neighbour_differences(&s.height_m).unwrap();
//! assert!(before.median_m > 1.8 && after.median_m < 0.3, "{before:?} {after:?}");
//! assert!(s.summary.mean_change_m.abs() < 0.05); // no bias
//! ```

use crate::method::raster::Raster;
use rayon::prelude::*;
use serde::Serialize;

/// Above this many cells the neighbour differences are taken from every k-th cell only (k the
/// cells over this), to bound their memory.
const MAX_PAIR_CELLS: usize = 2_000_000;

/// Tuning of [`smooth_heights`]; lengths in cells, thresholds in multiples of the noise σ.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightSmoothConfig {
    /// Half side of the square window, cells: the window is `(2r + 1)²` cells (default 2: 5 × 5).
    pub radius_cells: usize,
    /// Tukey biweight threshold, in σ: residuals beyond `c·σ` weigh nothing (default 4.685,
    /// 95 % efficiency on Gaussian noise).
    pub tukey_c: f64,
    /// Largest change of a cell, in σ (default 2.5).
    pub max_change_sigma: f64,
    /// Reweighting passes of the plane fit (default 4).
    pub iterations: usize,
    /// Island cells a window must hold for a fit (default 4); fewer keep the raw value.
    pub min_cells: usize,
}

impl Default for HeightSmoothConfig {
    fn default() -> Self {
        HeightSmoothConfig {
            radius_cells: 2,
            tukey_c: 4.685,
            max_change_sigma: 2.5,
            iterations: 4,
            min_cells: 4,
        }
    }
}

/// Why the height map could not be smoothed.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SmoothError {
    /// The window radius is 0 or larger than 16 cells.
    #[error("smoothing window radius {0} cells is not 1 to 16")]
    BadRadius(usize),
    /// A threshold is not a positive finite number.
    #[error("smoothing threshold {name} = {value} is not a positive finite number")]
    BadThreshold {
        /// Which threshold.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// The measured-cell mask does not match the raster.
    #[error("{found} measured flags for a raster of {expected} cells")]
    MaskLength {
        /// Flags passed.
        found: usize,
        /// Cells of the raster.
        expected: usize,
    },
}

/// The smoothed height map of [`smooth_heights`] and what the smoothing did.
#[derive(Debug, Clone, PartialEq)]
pub struct SmoothedHeights {
    /// The smoothed heights, metres, on the raw raster's grid; NaN where the raw one is NaN.
    pub height_m: Raster<f32>,
    /// What the smoothing did.
    pub summary: HeightSmoothing,
}

/// What [`smooth_heights`] did, in figures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HeightSmoothing {
    /// The noise σ of a raw cell, metres ([`height_noise_m`]; 0 when it could not be estimated,
    /// and then nothing changes).
    pub noise_m: f64,
    /// Island cells (finite values).
    pub cells: usize,
    /// The largest change allowed a cell (`max_change_sigma · σ`), metres.
    pub max_change_m: f64,
    /// Island cells whose change reached that cap.
    pub capped_cells: usize,
    /// Mean of smoothed − raw over the island cells, metres (the bias: about 0).
    pub mean_change_m: f64,
    /// How much neighbouring raw cells differ (`None` without a pair).
    pub raw: Option<NeighbourDifferences>,
    /// How much neighbouring smoothed cells differ.
    pub smoothed: Option<NeighbourDifferences>,
}

/// How much neighbouring cells of a height map differ: the absolute differences of every pair
/// of finite 4-neighbours (each horizontal and vertical pair once), metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NeighbourDifferences {
    /// Pairs of finite neighbours.
    pub pairs: usize,
    /// Median absolute difference, metres.
    pub median_m: f64,
    /// 90th percentile of the absolute differences, metres.
    pub p90_m: f64,
}

/// The absolute differences of `heights`' finite 4-neighbours: median and 90th percentile
/// (`None` without a pair).
///
/// ```
/// use atoll::method::georef::rasters::smooth::neighbour_differences;
/// use atoll::method::raster::{GridSpec, Raster};
/// let spec = GridSpec { origin_x_m: 0.0, origin_y_m: 0.0, cell_size_m: 1.0, cols: 3, rows: 1 };
/// let d = neighbour_differences(&Raster { spec, data: vec![1.0, 2.0, 4.0] }).unwrap();
/// assert_eq!((d.pairs, d.median_m), (2, 1.5)); // metres
/// ```
pub fn neighbour_differences(heights: &Raster<f32>) -> Option<NeighbourDifferences> {
    let mut d = pair_differences(heights, None);
    if d.is_empty() {
        return None;
    }
    d.sort_by(f64::total_cmp);
    Some(NeighbourDifferences {
        pairs: d.len(),
        median_m: quantile_sorted(&d, 0.5),
        p90_m: quantile_sorted(&d, 0.9),
    })
}

/// The noise σ of one raw cell, metres: the median absolute difference of 4-neighbouring cells
/// that are both finite (and both `measured`, when given: cells holding points rather than
/// interpolated ones) over `0.6745·√2`; `None` without such a pair.
///
/// ```
/// use atoll::method::georef::rasters::smooth::height_noise_m;
/// use atoll::method::raster::{GridSpec, Raster};
/// let spec = GridSpec { origin_x_m: 0.0, origin_y_m: 0.0, cell_size_m: 1.0, cols: 4, rows: 1 };
/// let raw = Raster { spec, data: vec![0.0, 1.0, 0.0, 1.0] };
/// let sigma = height_noise_m(&raw, None).unwrap();
/// assert!((sigma - 1.0 / (0.6745 * 2f64.sqrt())).abs() < 1e-3); // metres
/// ```
pub fn height_noise_m(raw: &Raster<f32>, measured: Option<&[bool]>) -> Option<f64> {
    let mut d = pair_differences(raw, measured);
    if d.is_empty() {
        return None;
    }
    let n = d.len();
    let (_, mid, _) = d.select_nth_unstable_by(n / 2, f64::total_cmp);
    Some(*mid / (0.6745 * std::f64::consts::SQRT_2))
}

/// Smooths `raw` (heights in metres, NaN outside the island) within its noise (module docs);
/// `measured` flags the cells holding points, whose differences estimate the noise (all finite
/// cells when `None`).
///
/// ```
/// use atoll::method::georef::rasters::smooth::{smooth_heights, HeightSmoothConfig};
/// use atoll::method::raster::{GridSpec, Raster};
/// // A 10 m step (a quay wall) between two flat halves, metres on a 1 m grid, a little noise.
/// let spec = GridSpec { origin_x_m: 0.0, origin_y_m: 0.0, cell_size_m: 1.0, cols: 20, rows: 20 };
/// let data = (0..400).map(|i| {
///     let (c, r) = (i % 20, i / 20);
///     (if c < 10 { 0.0 } else { 10.0 }) + if (c + r) % 2 == 0 { 0.2 } else { -0.2 }
/// }).collect();
/// let s = smooth_heights(&Raster { spec, data }, None, &HeightSmoothConfig::default()).unwrap();
/// // The wall stays: the cells beside it keep their side's height within a few σ (σ ≈ 0.42 m).
/// assert!(s.height_m.data[5 * 20 + 9] < 1.5 && s.height_m.data[5 * 20 + 10] > 8.5);
/// ```
pub fn smooth_heights(
    raw: &Raster<f32>,
    measured: Option<&[bool]>,
    cfg: &HeightSmoothConfig,
) -> Result<SmoothedHeights, SmoothError> {
    check_config(cfg)?;
    if let Some(m) = measured {
        if m.len() != raw.data.len() {
            return Err(SmoothError::MaskLength {
                found: m.len(),
                expected: raw.data.len(),
            });
        }
    }
    let noise_m = height_noise_m(raw, measured).unwrap_or(0.0);
    let spec = raw.spec;
    let data: Vec<f32> = if noise_m > 0.0 {
        (0..raw.data.len())
            .into_par_iter()
            .map(|i| {
                let z = raw.data[i];
                if !z.is_finite() {
                    return z;
                }
                let (c, r) = (i % spec.cols, i / spec.cols);
                match window_fit(raw, c, r, noise_m, cfg) {
                    Some(fit) => {
                        let cap = cfg.max_change_sigma * noise_m;
                        let z = f64::from(z);
                        (z + (fit - z).clamp(-cap, cap)) as f32
                    }
                    None => z,
                }
            })
            .collect()
    } else {
        raw.data.clone()
    };
    let cap = cfg.max_change_sigma * noise_m;
    let (mut cells, mut capped, mut change) = (0usize, 0usize, 0.0f64);
    for (a, b) in raw.data.iter().zip(&data) {
        if a.is_finite() {
            cells += 1;
            let d = f64::from(*b) - f64::from(*a);
            change += d;
            capped += usize::from(noise_m > 0.0 && d.abs() >= cap * (1.0 - 1e-6));
        }
    }
    let height_m = Raster { spec, data };
    let summary = HeightSmoothing {
        noise_m,
        cells,
        max_change_m: cap,
        capped_cells: capped,
        mean_change_m: if cells > 0 {
            change / cells as f64
        } else {
            0.0
        },
        raw: neighbour_differences(raw),
        smoothed: neighbour_differences(&height_m),
    };
    Ok(SmoothedHeights { height_m, summary })
}

fn check_config(cfg: &HeightSmoothConfig) -> Result<(), SmoothError> {
    if !(1..=16).contains(&cfg.radius_cells) {
        return Err(SmoothError::BadRadius(cfg.radius_cells));
    }
    for (name, value) in [
        ("tukey_c", cfg.tukey_c),
        ("max_change_sigma", cfg.max_change_sigma),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(SmoothError::BadThreshold { name, value });
        }
    }
    Ok(())
}

/// The robust plane fit's value at cell (`c`, `r`) from the island cells of its window, `None`
/// when the window holds fewer than `min_cells` of them.
fn window_fit(
    raw: &Raster<f32>,
    c: usize,
    r: usize,
    noise_m: f64,
    cfg: &HeightSmoothConfig,
) -> Option<f64> {
    let spec = raw.spec;
    let rad = cfg.radius_cells;
    let reach = (rad + 1) as f64;
    // (dx, dy, z, distance weight) of the window's island cells.
    let mut cells: Vec<[f64; 4]> = Vec::with_capacity((2 * rad + 1).pow(2));
    for rr in r.saturating_sub(rad)..=(r + rad).min(spec.rows - 1) {
        for cc in c.saturating_sub(rad)..=(c + rad).min(spec.cols - 1) {
            let z = raw.data[spec.index(cc, rr)];
            if !z.is_finite() {
                continue;
            }
            let (dx, dy) = (cc as f64 - c as f64, rr as f64 - r as f64);
            let u = (dx.hypot(dy) / reach).min(1.0);
            let w = (1.0 - u.powi(3)).powi(3);
            cells.push([dx, dy, f64::from(z), w]);
        }
    }
    if cells.len() < cfg.min_cells.max(1) {
        return None;
    }
    let mut zs: Vec<f64> = cells.iter().map(|p| p[2]).collect();
    let n = zs.len();
    let (_, mid, _) = zs.select_nth_unstable_by(n / 2, f64::total_cmp);
    let mut plane = [*mid, 0.0, 0.0];
    let threshold = cfg.tukey_c * noise_m;
    for _ in 0..cfg.iterations.max(1) {
        let weights = cells.iter().map(|&[dx, dy, z, w]| {
            let u = (z - (plane[0] + plane[1] * dx + plane[2] * dy)) / threshold;
            if u.abs() < 1.0 {
                w * (1.0 - u * u).powi(2)
            } else {
                0.0
            }
        });
        let next = weighted_plane(&cells, weights);
        if !next[0].is_finite() {
            // Every cell beyond the threshold: keep the last plane.
            break;
        }
        plane = next;
    }
    Some(plane[0])
}

/// The weighted least-squares plane `z = a + b·dx + c·dy` through `cells` (`[dx, dy, z, _]`)
/// (the weighted mean, `b = c = 0`, should the system not solve).
fn weighted_plane(cells: &[[f64; 4]], weights: impl Iterator<Item = f64>) -> [f64; 3] {
    let (mut s, mut sx, mut sy, mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut sz, mut sxz, mut syz) = (0.0, 0.0, 0.0);
    for (&[x, y, z, _], w) in cells.iter().zip(weights) {
        s += w;
        sx += w * x;
        sy += w * y;
        sxx += w * x * x;
        sxy += w * x * y;
        syy += w * y * y;
        sz += w * z;
        sxz += w * x * z;
        syz += w * y * z;
    }
    if s <= 0.0 {
        return [f64::NAN, 0.0, 0.0];
    }
    // A ridge of 1e-6 on the slopes: a window whose cells lie on a line (a pier one cell wide)
    // fits the line, its slope across the line 0, instead of failing.
    let ridge = 1e-6 * s;
    let m = nalgebra::Matrix3::new(s, sx, sy, sx, sxx + ridge, sxy, sy, sxy, syy + ridge);
    let rhs = nalgebra::Vector3::new(sz, sxz, syz);
    if let Some(p) = m.lu().solve(&rhs) {
        if p.iter().all(|v| v.is_finite()) {
            return [p[0], p[1], p[2]];
        }
    }
    [sz / s, 0.0, 0.0]
}

/// The absolute differences of the finite (and `measured`) horizontal and vertical neighbours
/// (of every k-th cell only above [`MAX_PAIR_CELLS`] cells).
fn pair_differences(r: &Raster<f32>, measured: Option<&[bool]>) -> Vec<f64> {
    let spec = r.spec;
    let ok = |i: usize| r.data[i].is_finite() && measured.is_none_or(|m| m[i]);
    let stride = spec.len().div_ceil(MAX_PAIR_CELLS).max(1);
    let mut out = Vec::new();
    for row in 0..spec.rows {
        for col in 0..spec.cols {
            let i = spec.index(col, row);
            if i % stride != 0 || !ok(i) {
                continue;
            }
            let z = f64::from(r.data[i]);
            if col + 1 < spec.cols && ok(i + 1) {
                out.push((f64::from(r.data[i + 1]) - z).abs());
            }
            if row + 1 < spec.rows && ok(i + spec.cols) {
                out.push((f64::from(r.data[i + spec.cols]) - z).abs());
            }
        }
    }
    out
}

/// The `q` quantile of sorted values (linear between the nearest ranks).
fn quantile_sorted(v: &[f64], q: f64) -> f64 {
    let pos = q * (v.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    v[lo] + (v[hi] - v[lo]) * (pos - lo as f64)
}

#[cfg(test)]
mod tests;
