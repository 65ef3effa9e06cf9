//! Coastline polygons from a land-coverage raster: tracing, smoothing, lengths.
//!
//! All geometry is planar, in the raster's frame (local ENU metres for the measurement grids).
//!
//! 1. [`march`]: marching squares on the field sampled at cell centres, at an iso
//!    level (0.5 by default), with the crossing interpolated linearly along each cell edge, so a
//!    fractional coverage field gives a line at sub-cell accuracy (a 0/1 occupancy gives the
//!    classic mid-edge staircase with 45° chamfers). Saddles are resolved by the average of the
//!    four corners, the same rule for every cell, and the directed segment table keeps land on the
//!    left: rings never cross or touch, exteriors come out counter-clockwise and holes clockwise.
//!    The grid is padded with sea all round so every ring closes.
//! 2. [`assemble`]: exteriors and holes into polygons (a hole belongs to the
//!    smallest exterior containing it), specks and small holes below `min_area_m2` dropped.
//! 3. With `target_area_m2`, the level is chosen by bisection in [`TARGET_LEVEL_RANGE`] so the
//!    traced area matches the target (atoll passes its robust area so the coastline and the
//!    headline area agree).
//! 4. [`smooth`]: Taubin smoothing under hard constraints, with a per-ring fallback
//!    to lighter smoothing (see the module for why not spade).
//! 5. [`richardson`](mod@self::richardson): divider lengths at a ladder of rulers and the fractal
//!    dimension. The headline length is the divider length at [`Coastline::headline`]'s ruler:
//!    `headline_ruler_m` if given, else the smallest ladder ruler of at least two cells.
//!
//! ```
//! use atoll::method::coastline::{trace, CoastlineConfig};
//! use atoll::method::raster::{GridSpec, Raster};
//! // A 3 m-cell grid (local ENU metres) holding a 20 × 10-cell block of land.
//! let spec = GridSpec { origin_x_m: 0.0, origin_y_m: 0.0, cell_size_m: 3.0, cols: 30, rows: 20 };
//! let mut field = Raster::filled(spec, 0.0f32);
//! for r in 5..15 { for c in 5..25 { field.data[spec.index(c, r)] = 1.0; } }
//! let coast = trace(&field, &CoastlineConfig::default()).unwrap();
//! assert_eq!(coast.islands.len(), 1);
//! assert!((coast.area_m2() - 200.0 * 9.0).abs() < 0.01 * 1800.0);
//! ```

use crate::method::raster::Raster;
use geo::{Area, Euclidean, Length, MultiPolygon, Polygon};
use thiserror::Error;

pub mod assemble;
mod boxindex;
pub mod march;
pub mod retain;
pub mod richardson;
pub mod smooth;
pub mod validity;

#[cfg(test)]
mod testkit;
#[cfg(test)]
mod tests;

pub use retain::{RingEvidence, RingKind, RingVerdict};
pub use richardson::{divider_length, fractal_dimension, richardson, RulerLength};
pub use smooth::{SmoothConfig, SmoothReport};
pub use validity::{check_valid, Invalidity};

/// The iso levels searched when matching a target area.
pub const TARGET_LEVEL_RANGE: (f64, f64) = (0.2, 0.8);

/// Bisection steps when matching a target area (the level to 0.6 / 2²⁰).
const TARGET_BISECTION_STEPS: usize = 20;

/// Relative area mismatch at which the bisection stops early.
const TARGET_AREA_TOLERANCE: f64 = 1e-5;

/// Tuning of [`trace`].
#[derive(Debug, Clone, PartialEq)]
pub struct CoastlineConfig {
    /// Field value of the coastline (land is `value >= iso_level`); 0.5 for a coverage field or a
    /// 0/1 occupancy. Must lie strictly between 0 and 1. Ignored when `target_area_m2` is set.
    pub iso_level: f64,
    /// When set, the iso level in [`TARGET_LEVEL_RANGE`] whose traced area is closest to this
    /// area, square metres (the robust area estimate).
    pub target_area_m2: Option<f64>,
    /// Islands and holes whose ring encloses less than this are dropped, square metres.
    pub min_area_m2: f64,
    /// Staircase removal.
    pub smoothing: SmoothConfig,
    /// Richardson ruler ladder, metres.
    pub rulers_m: Vec<f64>,
    /// Ruler of the headline length, metres; `None`: the smallest ladder ruler of at least two
    /// cells (two cells if the ladder has none).
    pub headline_ruler_m: Option<f64>,
}

impl Default for CoastlineConfig {
    fn default() -> Self {
        CoastlineConfig {
            iso_level: 0.5,
            target_area_m2: None,
            min_area_m2: 25.0,
            smoothing: SmoothConfig::default(),
            rulers_m: vec![1.0, 2.0, 5.0, 10.0, 20.0, 50.0],
            headline_ruler_m: None,
        }
    }
}

/// Why a coastline could not be traced.
#[derive(Debug, Error, PartialEq)]
pub enum CoastlineError {
    /// The raster has no cell.
    #[error("the field raster has no cells: trace a grid with at least one row and column")]
    EmptyField,
    /// The raster's data do not match its geometry.
    #[error("the field holds {found} values but its grid has {expected} cells")]
    DataLength {
        /// `cols · rows`.
        expected: usize,
        /// `data.len()`.
        found: usize,
    },
    /// Bad cell size or origin.
    #[error("cell size {cell_size_m} m / origin must be finite and the cell size positive")]
    BadGrid {
        /// The offending cell size, metres.
        cell_size_m: f64,
    },
    /// A configuration value is out of range.
    #[error("coastline setting {name} = {value} is out of range: {hint}")]
    BadConfig {
        /// Setting name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What is allowed.
        hint: &'static str,
    },
    /// Nothing above the minimum area.
    #[error(
        "no island of at least {min_area_m2} m² at iso level {iso_level}: the field is empty \
         or all specks; lower min_area_m2 or check the coverage grid"
    )]
    NoIsland {
        /// The minimum area used, square metres.
        min_area_m2: f64,
        /// The level traced.
        iso_level: f64,
    },
    /// Ring evidence given for a different number of rings than the coastline has.
    #[error("evidence for {evidence} rings given, but the coastline has {rings} rings to judge")]
    EvidenceCount {
        /// Rings to judge.
        rings: usize,
        /// Evidence entries given.
        evidence: usize,
    },
    /// The traced rings failed validation (a bug: marching squares should never do this).
    #[error("the traced coastline is not a valid polygon set ({0}); please report this field")]
    InvalidTrace(String),
}

/// One island: a polygon with its lagoons.
#[derive(Debug, Clone, PartialEq)]
pub struct Island {
    /// Smoothed outline in the raster frame (ENU metres): exterior counter-clockwise, holes
    /// clockwise, rings closed.
    pub polygon: Polygon<f64>,
    /// Area of the polygon (exterior less holes), square metres.
    pub area_m2: f64,
    /// Length of all its rings, metres.
    pub perimeter_m: f64,
}

impl Island {
    fn new(polygon: Polygon<f64>) -> Island {
        let area_m2 = polygon.unsigned_area();
        let perimeter_m = polygon.exterior().length::<Euclidean>()
            + polygon
                .interiors()
                .iter()
                .map(|r| r.length::<Euclidean>())
                .sum::<f64>();
        Island {
            polygon,
            area_m2,
            perimeter_m,
        }
    }
}

/// A traced, smoothed coastline with its lengths.
#[derive(Debug, Clone, PartialEq)]
pub struct Coastline {
    /// Islands, largest first.
    pub islands: Vec<Island>,
    /// The iso level traced (the chosen one when a target area was given).
    pub iso_level: f64,
    /// The target area, when one was given, square metres.
    pub target_area_m2: Option<f64>,
    /// `Σ max(value, 0) · cell²` over the field: the robust area for a coverage field, the cell
    /// count times the cell area for a 0/1 occupancy, square metres.
    pub grid_area_m2: f64,
    /// Area of the traced polygons before smoothing (after dropping specks), square metres.
    pub traced_area_m2: f64,
    /// Cell size of the field, metres.
    pub cell_size_m: f64,
    /// What smoothing did (displacements, fallbacks).
    pub smoothing: SmoothReport,
    /// Divider lengths of all rings at the configured rulers.
    pub lengths: Vec<RulerLength>,
    /// Fractal dimension fitted to `lengths`, when at least two rulers could walk.
    pub fractal_dimension: Option<f64>,
    /// The headline length and the ruler it was measured with.
    pub headline: RulerLength,
}

impl Coastline {
    /// All islands as one multipolygon (ENU metres).
    pub fn multipolygon(&self) -> MultiPolygon<f64> {
        MultiPolygon(self.islands.iter().map(|i| i.polygon.clone()).collect())
    }

    /// Area of the smoothed polygons, square metres.
    pub fn area_m2(&self) -> f64 {
        self.islands.iter().map(|i| i.area_m2).sum()
    }

    /// Length of the smoothed polygons' rings (no ruler: every vertex), metres.
    pub fn perimeter_m(&self) -> f64 {
        self.islands.iter().map(|i| i.perimeter_m).sum()
    }
}

/// Traces, smooths and measures the coastline of `field` (values at cell centres; land where
/// `value >= level`), in the raster's frame (ENU metres).
///
/// ```
/// use atoll::method::coastline::{trace, CoastlineConfig};
/// use atoll::method::raster::{GridSpec, Raster};
/// // A disc of radius 40 m on 2 m cells, as a 0/1 occupancy.
/// let spec = GridSpec { origin_x_m: -60.0, origin_y_m: -60.0, cell_size_m: 2.0, cols: 60, rows: 60 };
/// let mut field = Raster::filled(spec, 0.0f32);
/// for r in 0..60 { for c in 0..60 {
///     let [x, y] = spec.cell_centre(c, r);
///     if x * x + y * y < 1600.0 { field.data[spec.index(c, r)] = 1.0; }
/// } }
/// let coast = trace(&field, &CoastlineConfig::default()).unwrap();
/// let area = std::f64::consts::PI * 1600.0;
/// assert!((coast.area_m2() - area).abs() < 0.02 * area);
/// assert!(coast.islands[0].polygon.interiors().is_empty());
/// ```
pub fn trace(field: &Raster<f32>, cfg: &CoastlineConfig) -> Result<Coastline, CoastlineError> {
    check_input(field, cfg)?;
    let s = field.spec.cell_size_m;
    let min_area_m2 = cfg.min_area_m2.max(0.0);
    let (iso_level, traced) = match cfg.target_area_m2 {
        None => (
            cfg.iso_level,
            trace_level(field, cfg.iso_level, min_area_m2),
        ),
        Some(target) => level_for_area(field, target, min_area_m2),
    };
    if traced.is_empty() {
        return Err(CoastlineError::NoIsland {
            min_area_m2,
            iso_level,
        });
    }
    if let Err(e) = check_valid(&traced) {
        return Err(CoastlineError::InvalidTrace(e.to_string()));
    }
    let traced_area_m2: f64 = traced.iter().map(|p| p.unsigned_area()).sum();
    let (smoothed, smoothing) = smooth::smooth_polygons(&traced, s, &cfg.smoothing);
    let mut islands: Vec<Island> = smoothed.into_iter().map(Island::new).collect();
    islands.sort_by(|a, b| b.area_m2.total_cmp(&a.area_m2));

    let (lengths, headline) = measure_lengths(&islands, s, cfg)?;
    let grid_area_m2 = field
        .data
        .iter()
        .filter(|v| v.is_finite())
        .map(|&v| f64::from(v.max(0.0)))
        .sum::<f64>()
        * s
        * s;
    Ok(Coastline {
        islands,
        iso_level,
        target_area_m2: cfg.target_area_m2,
        grid_area_m2,
        traced_area_m2,
        cell_size_m: s,
        smoothing,
        fractal_dimension: fractal_dimension(&lengths),
        lengths,
        headline,
    })
}

/// Divider lengths of every ring at the configured rulers, and the headline length (at
/// `headline_ruler_m`, else the smallest ladder ruler of at least two cells of size `cell_m`).
fn measure_lengths(
    islands: &[Island],
    cell_m: f64,
    cfg: &CoastlineConfig,
) -> Result<(Vec<RulerLength>, RulerLength), CoastlineError> {
    let rings: Vec<_> = islands
        .iter()
        .flat_map(|i| std::iter::once(i.polygon.exterior()).chain(i.polygon.interiors()))
        .collect();
    let lengths = richardson(rings.iter().copied(), &cfg.rulers_m)?;
    let headline_ruler_m = cfg.headline_ruler_m.unwrap_or_else(|| {
        cfg.rulers_m
            .iter()
            .copied()
            .filter(|&r| r >= 2.0 * cell_m)
            .min_by(f64::total_cmp)
            .unwrap_or(2.0 * cell_m)
    });
    let headline = richardson(rings.iter().copied(), &[headline_ruler_m])?
        .pop()
        .unwrap_or(RulerLength {
            ruler_m: headline_ruler_m,
            length_m: 0.0,
            steps: 0,
        });
    Ok((lengths, headline))
}

/// Traced (unsmoothed) polygons at one level, specks dropped.
fn trace_level(field: &Raster<f32>, level: f64, min_area_m2: f64) -> Vec<Polygon<f64>> {
    let rings = march::march(field, level);
    assemble::assemble(rings, min_area_m2)
}

/// Bisection on the level so the traced area matches `target_m2`.
fn level_for_area(
    field: &Raster<f32>,
    target_m2: f64,
    min_area_m2: f64,
) -> (f64, Vec<Polygon<f64>>) {
    let area = |p: &[Polygon<f64>]| p.iter().map(|q| q.unsigned_area()).sum::<f64>();
    let (mut lo, mut hi) = TARGET_LEVEL_RANGE;
    // Area falls as the level rises.
    let lo_polys = trace_level(field, lo, min_area_m2);
    if area(&lo_polys) <= target_m2 {
        return (lo, lo_polys);
    }
    let hi_polys = trace_level(field, hi, min_area_m2);
    if area(&hi_polys) >= target_m2 {
        return (hi, hi_polys);
    }
    let mut best = (hi, hi_polys);
    let mut best_err = f64::INFINITY;
    for _ in 0..TARGET_BISECTION_STEPS {
        let mid = 0.5 * (lo + hi);
        let polys = trace_level(field, mid, min_area_m2);
        let a = area(&polys);
        let err = (a - target_m2).abs() / target_m2;
        if a > target_m2 {
            lo = mid;
        } else {
            hi = mid;
        }
        if err < best_err {
            best_err = err;
            best = (mid, polys);
        }
        if err < TARGET_AREA_TOLERANCE {
            break;
        }
    }
    best
}

fn check_input(field: &Raster<f32>, cfg: &CoastlineConfig) -> Result<(), CoastlineError> {
    let spec = &field.spec;
    if spec.is_empty() {
        return Err(CoastlineError::EmptyField);
    }
    if field.data.len() != spec.len() {
        return Err(CoastlineError::DataLength {
            expected: spec.len(),
            found: field.data.len(),
        });
    }
    let s = spec.cell_size_m;
    if !(s.is_finite() && s > 0.0 && spec.origin_x_m.is_finite() && spec.origin_y_m.is_finite()) {
        return Err(CoastlineError::BadGrid { cell_size_m: s });
    }
    let bad = |name, value, hint| Err(CoastlineError::BadConfig { name, value, hint });
    if cfg.target_area_m2.is_none() && !(cfg.iso_level > 0.0 && cfg.iso_level < 1.0) {
        return bad(
            "iso_level",
            cfg.iso_level,
            "use a level strictly between 0 and 1",
        );
    }
    if let Some(t) = cfg.target_area_m2 {
        if !(t.is_finite() && t > 0.0) {
            return bad("target_area_m2", t, "give a positive finite area or none");
        }
    }
    if cfg.min_area_m2.is_nan() {
        return bad(
            "min_area_m2",
            cfg.min_area_m2,
            "give a number, 0 to keep all",
        );
    }
    if let Some(r) = cfg.headline_ruler_m {
        if !(r.is_finite() && r > 0.0) {
            return bad("headline_ruler_m", r, "give a positive ruler in metres");
        }
    }
    if let Some(&r) = cfg.rulers_m.iter().find(|r| !(r.is_finite() && **r > 0.0)) {
        return bad("rulers_m", r, "every ruler must be positive and finite");
    }
    cfg.smoothing.check()
}
