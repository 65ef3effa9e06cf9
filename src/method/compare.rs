//! Comparison of a measured coastline with a reference (official) outline.
//!
//! Everything is planar in one local East-North-Up frame ([`LocalFrame`]) whose origin is the
//! reference's centroid: both outlines go there from WGS 84 lon/lat exactly
//! ([`lonlat_polygon_to_enu`]); within a few kilometres of the origin the plane differs from the
//! ellipsoid by far less than any coastline's uncertainty (see [`crate::io::coastline_geojson`]).
//!
//! Metrics (all metres or square metres):
//! - areas of both and the relative error `(result − reference) / reference`;
//! - intersection over union (IoU) and the symmetric-difference area, from geo's `BooleanOps`;
//! - the Hausdorff distance between the two boundaries, each densified to
//!   [`CompareConfig::densify_step_m`] and measured to the other's exact segments (so it
//!   underestimates the continuous value by at most half a step);
//! - the mean and 95th percentile of the offset from the reference boundary (sampled every
//!   step) to the result boundary;
//! - the distance between the area centroids;
//! - Richardson divider lengths of both boundaries at the same rulers
//!   ([`CompareConfig::rulers_m`]): a coastline length is only comparable at a common ruler.
//!
//! Invalid outlines (a self-intersecting ring, a polygon listed twice or overlapping another, a
//! hole outside its exterior, no area, a non-finite coordinate) are refused, not repaired:
//! a repaired official outline is no longer the official one. Outlines that do not overlap are
//! compared with a warning ([`Comparison::warnings`]); outlines further apart than
//! [`CompareConfig::max_separation_m`] or [`CompareConfig::max_separation_diameters`] are
//! refused, with a hint when swapping the reference's longitude and latitude would fix it.

mod checks;
mod figure;
mod nearest;

pub use checks::{Outline, OutlineProblem};
pub use figure::{overlay_svg, OverlayStyle};

use crate::method::coastline::richardson;
use crate::method::geodesy::lonlat_polygon_to_enu;
use crate::method::geodesy::{Geodetic, LocalFrame};
use geo::{Area, BooleanOps, Centroid, Coord, LineString, MultiPolygon, Polygon};

/// Smallest boundary sample spacing accepted, metres: finer steps only cost time.
pub const MIN_DENSIFY_STEP_M: f64 = 0.01;
/// Most boundary samples of one outline after densifying (bounds time and memory: 16 bytes and
/// one nearest-segment query each).
pub const MAX_BOUNDARY_SAMPLES: u64 = 20_000_000;
use nearest::SegmentIndex;
use serde::{Deserialize, Serialize};

/// Tuning of [`compare`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CompareConfig {
    /// Spacing of boundary samples for the Hausdorff distance and the boundary offsets, metres.
    pub densify_step_m: f64,
    /// Divider openings at which both coastline lengths are measured, metres.
    pub rulers_m: Vec<f64>,
    /// Largest distance between the two outlines' centroids accepted, metres.
    pub max_separation_m: f64,
    /// Largest distance between the centroids accepted, in diameters (bounding-box diagonals)
    /// of the larger outline.
    pub max_separation_diameters: f64,
}

impl Default for CompareConfig {
    fn default() -> Self {
        CompareConfig {
            densify_step_m: 1.0,
            rulers_m: vec![1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0],
            max_separation_m: 100_000.0,
            max_separation_diameters: 10.0,
        }
    }
}

/// Both coastline lengths at one ruler.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RulerPair {
    /// Divider opening, metres.
    pub ruler_m: f64,
    /// Length of the result's boundary at this ruler, metres.
    pub result_m: f64,
    /// Length of the reference's boundary at this ruler, metres.
    pub reference_m: f64,
}

/// How a result outline compares with a reference outline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// Origin of the ENU frame every figure is computed in (the reference's centroid, WGS 84).
    pub origin: Geodetic,
    /// Planar area of the result, m².
    pub area_result_m2: f64,
    /// Planar area of the reference, m².
    pub area_reference_m2: f64,
    /// `(area_result − area_reference) / area_reference`.
    pub area_relative_error: f64,
    /// Area of the intersection over area of the union, 0..=1.
    pub iou: f64,
    /// Area inside exactly one of the two outlines, m².
    pub symmetric_difference_m2: f64,
    /// Hausdorff distance between the densified boundaries, metres.
    pub hausdorff_m: f64,
    /// Mean distance from reference boundary samples to the result boundary, metres.
    pub boundary_offset_mean_m: f64,
    /// 95th percentile (nearest rank) of those distances, metres.
    pub boundary_offset_p95_m: f64,
    /// Distance between the two area centroids, metres.
    pub centroid_offset_m: f64,
    /// Both lengths at each ruler of [`CompareConfig::rulers_m`].
    pub lengths: Vec<RulerPair>,
    /// What makes these figures doubtful, in words (e.g. outlines that do not overlap).
    #[serde(default)]
    pub warnings: Vec<String>,
}

/// Why two outlines could not be compared.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CompareError {
    /// An outline without any polygon of positive area.
    #[error("the {0} outline has no polygon of positive area")]
    Empty(Outline),
    /// A non-finite coordinate.
    #[error("the {outline} outline's polygon {polygon} has a NaN or infinite coordinate")]
    NonFinite {
        /// Which outline.
        outline: Outline,
        /// The polygon, from 0.
        polygon: usize,
    },
    /// An outline is not a valid polygon set.
    #[error(
        "the {outline} outline is not a valid polygon set: {problem}; fix it (e.g. QGIS's \
         \"Check validity\" and \"Fix geometries\", or shapely's make_valid) and compare again"
    )]
    Invalid {
        /// Which outline.
        outline: Outline,
        /// What is wrong, with the polygon indices of the outline as given.
        problem: OutlineProblem,
    },
    /// The outlines are so far apart that no figure would mean anything.
    #[error(
        "the outlines' centres are {distance_m:.0} m apart, {diameters:.0} times the larger \
         outline's diameter of {diameter_m:.0} m: they are not the same island{}",
        if *axes_swapped_would_overlap {
            "; with the reference's longitude and latitude swapped the two would overlap, so its \
             coordinates are probably written as (latitude, longitude): swap them"
        } else {
            "; check that the reference and its CRS are the right ones"
        }
    )]
    TooFarApart {
        /// Distance between the centroids, metres.
        distance_m: f64,
        /// The larger bounding-box diagonal, metres.
        diameter_m: f64,
        /// `distance_m / diameter_m`.
        diameters: f64,
        /// Whether the reference with x and y exchanged overlaps the result.
        axes_swapped_would_overlap: bool,
    },
    /// Densifying would give too many boundary samples.
    #[error(
        "sampling the {outline} boundary every {step_m} m would give {samples} samples, more \
         than {max}; use a larger sample spacing"
    )]
    TooManySamples {
        /// Which outline.
        outline: Outline,
        /// The spacing, metres.
        step_m: f64,
        /// Samples it would give.
        samples: u64,
        /// The bound, [`MAX_BOUNDARY_SAMPLES`].
        max: u64,
    },
    /// A tuning value out of range.
    #[error("{name} = {value} is invalid: {hint}")]
    BadConfig {
        /// The field.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        hint: &'static str,
    },
    /// The polygon overlay failed (geo's BooleanOps panicked on degenerate geometry).
    #[error("the polygon overlay failed on these outlines ({0}); check them for self-intersections, e.g. with QGIS's \"Check validity\"")]
    Overlay(String),
}

/// Compares two outlines given in WGS 84 lon/lat degrees (x = longitude, y = latitude), in the
/// ENU frame at the reference's centroid.
///
/// ```
/// use atoll::method::compare::{compare, CompareConfig};
/// use geo::{polygon, MultiPolygon};
/// // Two ≈111 m × 111 m squares near the equator, the result shifted by 1e-4° (≈ 11 m) east.
/// let reference = MultiPolygon(vec![polygon![(x: 0.0, y: 0.0), (x: 0.001, y: 0.0), (x: 0.001, y: 0.001), (x: 0.0, y: 0.001)]]);
/// let result = MultiPolygon(vec![polygon![(x: 0.0001, y: 0.0), (x: 0.0011, y: 0.0), (x: 0.0011, y: 0.001), (x: 0.0001, y: 0.001)]]);
/// let c = compare(&result, &reference, &CompareConfig::default()).unwrap();
/// assert!((c.iou - 0.9 / 1.1).abs() < 1e-3);
/// assert!((c.centroid_offset_m - 11.13).abs() < 0.01); // metres
/// ```
pub fn compare(
    result_lonlat: &MultiPolygon<f64>,
    reference_lonlat: &MultiPolygon<f64>,
    cfg: &CompareConfig,
) -> Result<Comparison, CompareError> {
    check_finite(result_lonlat, Outline::Result)?;
    check_finite(reference_lonlat, Outline::Reference)?;
    let c = reference_lonlat
        .centroid()
        .ok_or(CompareError::Empty(Outline::Reference))?;
    let origin = Geodetic {
        latitude_deg: c.y(),
        longitude_deg: c.x(),
        height_m: 0.0,
    };
    let frame = LocalFrame::new(origin);
    let to_enu = |mp: &MultiPolygon<f64>| {
        MultiPolygon(
            mp.0.iter()
                .map(|p| lonlat_polygon_to_enu(p, &frame))
                .collect(),
        )
    };
    match compare_enu(
        &to_enu(result_lonlat),
        &to_enu(reference_lonlat),
        origin,
        cfg,
    ) {
        Err(CompareError::TooFarApart {
            distance_m,
            diameter_m,
            diameters,
            ..
        }) => Err(CompareError::TooFarApart {
            distance_m,
            diameter_m,
            diameters,
            axes_swapped_would_overlap: checks::boxes_overlap(
                result_lonlat,
                &checks::swap_axes(reference_lonlat),
            ),
        }),
        other => other,
    }
}

/// Compares two outlines already in one planar frame (metres); `origin` is only recorded.
///
/// ```
/// use atoll::method::compare::{compare_enu, CompareConfig};
/// use atoll::method::geodesy::Geodetic;
/// use geo::{polygon, MultiPolygon};
/// let origin = Geodetic { latitude_deg: 0.0, longitude_deg: 0.0, height_m: 0.0 };
/// let a = MultiPolygon(vec![polygon![(x: 0.0, y: 0.0), (x: 100.0, y: 0.0), (x: 100.0, y: 100.0), (x: 0.0, y: 100.0)]]);
/// let b = MultiPolygon(vec![polygon![(x: 0.0, y: 0.0), (x: 100.0, y: 0.0), (x: 100.0, y: 110.0), (x: 0.0, y: 110.0)]]);
/// let c = compare_enu(&a, &b, origin, &CompareConfig::default()).unwrap();
/// assert!((c.area_relative_error + 1.0 / 11.0).abs() < 1e-12);
/// assert!((c.hausdorff_m - 10.0).abs() < 1e-9); // metres
/// ```
pub fn compare_enu(
    result: &MultiPolygon<f64>,
    reference: &MultiPolygon<f64>,
    origin: Geodetic,
    cfg: &CompareConfig,
) -> Result<Comparison, CompareError> {
    check_config(cfg)?;
    check_finite(result, Outline::Result)?;
    check_finite(reference, Outline::Reference)?;
    let result = checked(result, Outline::Result)?;
    let reference = checked(reference, Outline::Reference)?;
    let area_result_m2 = result.unsigned_area();
    let area_reference_m2 = reference.unsigned_area();
    check_separation(&result, &reference, cfg)?;
    let result_segments = segments(&result);
    let reference_segments = segments(&reference);
    let step = cfg.densify_step_m;
    check_samples(&result_segments, step, Outline::Result)?;
    check_samples(&reference_segments, step, Outline::Reference)?;
    let (inter_m2, union_m2) = overlay_areas(&result, &reference)?;
    let mut warnings = Vec::new();
    // A reference that is a sliver (a collinear or nearly collinear ring) or tiny beside the
    // result is no outline of this island: its figures say nothing.
    let sliver = |mp: &MultiPolygon<f64>, area_m2: f64| {
        use geo::{Euclidean, Length};
        let perimeter: f64 =
            mp.0.iter()
                .map(|p| p.exterior().length::<Euclidean>())
                .sum();
        perimeter > 0.0 && 4.0 * std::f64::consts::PI * area_m2 / (perimeter * perimeter) < 1e-3
    };
    if sliver(&reference, area_reference_m2) || area_reference_m2 < 1e-3 * area_result_m2 {
        warnings.push(format!(
            "the reference is a sliver or a speck ({area_reference_m2:.1} m² against \
             {area_result_m2:.0} m² measured): it is no outline of this island, so every figure \
             compares the island with a line (is the reference the right file and feature?)"
        ));
    }
    if inter_m2 <= 0.0 {
        warnings.push(
            "the two outlines do not overlap at all: every figure compares two different \
             places (is the reference the right island, and its CRS right?)"
                .to_string(),
        );
    }
    let to_result = SegmentIndex::new(result_segments.clone());
    let to_reference = SegmentIndex::new(reference_segments.clone());
    let offsets: Vec<f64> = densify(&reference_segments, step)
        .into_iter()
        .map(|p| to_result.distance(p))
        .collect();
    let back = densify(&result_segments, step)
        .into_iter()
        .map(|p| to_reference.distance(p))
        .fold(0.0f64, f64::max);
    let hausdorff_m = offsets.iter().copied().fold(back, f64::max);
    let boundary_offset_mean_m = offsets.iter().sum::<f64>() / offsets.len().max(1) as f64;
    let boundary_offset_p95_m = percentile(offsets, 0.95);
    let centroid_offset_m = match (result.centroid(), reference.centroid()) {
        (Some(a), Some(b)) => (a.x() - b.x()).hypot(a.y() - b.y()),
        _ => f64::NAN,
    };
    let rings = |mp: &MultiPolygon<f64>| -> Vec<LineString<f64>> {
        mp.0.iter()
            .flat_map(|p| std::iter::once(p.exterior()).chain(p.interiors()))
            .cloned()
            .collect()
    };
    let (rr, fr) = (rings(&result), rings(&reference));
    // The rulers were checked above; richardson cannot fail on them.
    let bad_ruler = |_| CompareError::BadConfig {
        name: "rulers_m",
        value: f64::NAN,
        hint: "every ruler must be a positive number of metres",
    };
    let lr = richardson(&rr, &cfg.rulers_m).map_err(bad_ruler)?;
    let lf = richardson(&fr, &cfg.rulers_m).map_err(bad_ruler)?;
    let lengths = lr
        .iter()
        .zip(&lf)
        .map(|(a, b)| RulerPair {
            ruler_m: a.ruler_m,
            result_m: a.length_m,
            reference_m: b.length_m,
        })
        .collect();
    Ok(Comparison {
        origin,
        area_result_m2,
        area_reference_m2,
        area_relative_error: (area_result_m2 - area_reference_m2) / area_reference_m2,
        iou: inter_m2 / union_m2,
        symmetric_difference_m2: (union_m2 - inter_m2).max(0.0),
        hausdorff_m,
        boundary_offset_mean_m,
        boundary_offset_p95_m,
        centroid_offset_m,
        lengths,
        warnings,
    })
}

/// `mp` cleaned (see [`clean`]) and checked: some area, and a valid polygon set.
fn checked(mp: &MultiPolygon<f64>, outline: Outline) -> Result<MultiPolygon<f64>, CompareError> {
    let (clean, kept) = clean(mp);
    let area = clean.unsigned_area();
    if area <= 0.0 || area.is_nan() {
        return Err(CompareError::Empty(outline));
    }
    match checks::first_problem(&clean) {
        Some(problem) => Err(CompareError::Invalid {
            outline,
            problem: problem.renumbered(&kept),
        }),
        None => Ok(clean),
    }
}

/// Refuses outlines whose centroids are further apart than the config allows.
fn check_separation(
    result: &MultiPolygon<f64>,
    reference: &MultiPolygon<f64>,
    cfg: &CompareConfig,
) -> Result<(), CompareError> {
    let (Some(a), Some(b)) = (result.centroid(), reference.centroid()) else {
        return Ok(());
    };
    let distance_m = (a.x() - b.x()).hypot(a.y() - b.y());
    let diameter_m = checks::diameter(result).max(checks::diameter(reference));
    let diameters = distance_m / diameter_m;
    if distance_m > cfg.max_separation_m || diameters > cfg.max_separation_diameters {
        return Err(CompareError::TooFarApart {
            distance_m,
            diameter_m,
            diameters,
            axes_swapped_would_overlap: false,
        });
    }
    Ok(())
}

/// Refuses a spacing that would sample `segments` more than [`MAX_BOUNDARY_SAMPLES`] times.
fn check_samples(segments: &[[f64; 4]], step_m: f64, outline: Outline) -> Result<(), CompareError> {
    let samples: f64 = segments
        .iter()
        .map(|s| ((s[2] - s[0]).hypot(s[3] - s[1]) / step_m).ceil().max(1.0) + 1.0)
        .sum();
    if samples > MAX_BOUNDARY_SAMPLES as f64 {
        return Err(CompareError::TooManySamples {
            outline,
            step_m,
            samples: samples as u64,
            max: MAX_BOUNDARY_SAMPLES,
        });
    }
    Ok(())
}

fn check_config(cfg: &CompareConfig) -> Result<(), CompareError> {
    if !(cfg.densify_step_m.is_finite() && cfg.densify_step_m >= MIN_DENSIFY_STEP_M) {
        return Err(CompareError::BadConfig {
            name: "densify_step_m",
            value: cfg.densify_step_m,
            hint: "must be a number of metres of at least 0.01 (1 cm), e.g. 1",
        });
    }
    for (name, value) in [
        ("max_separation_m", cfg.max_separation_m),
        ("max_separation_diameters", cfg.max_separation_diameters),
    ] {
        if value.is_nan() || value <= 0.0 {
            return Err(CompareError::BadConfig {
                name,
                value,
                hint: "must be positive",
            });
        }
    }
    if let Some(&r) = cfg.rulers_m.iter().find(|r| !(r.is_finite() && **r > 0.0)) {
        return Err(CompareError::BadConfig {
            name: "rulers_m",
            value: r,
            hint: "every ruler must be a positive number of metres",
        });
    }
    Ok(())
}

fn check_finite(mp: &MultiPolygon<f64>, outline: Outline) -> Result<(), CompareError> {
    let bad = mp.0.iter().position(|p| {
        !std::iter::once(p.exterior())
            .chain(p.interiors())
            .all(|r| r.coords().all(|c| c.x.is_finite() && c.y.is_finite()))
    });
    match bad {
        None => Ok(()),
        Some(polygon) => Err(CompareError::NonFinite { outline, polygon }),
    }
}

/// Drops repeated vertices, rings of fewer than 3 distinct vertices or all on one line, and
/// polygons without an exterior: the degenerate input on which geo's overlay can fail. Returns the polygons kept
/// and the index in `mp` of each.
fn clean(mp: &MultiPolygon<f64>) -> (MultiPolygon<f64>, Vec<usize>) {
    let ring = |r: &LineString<f64>| -> Option<LineString<f64>> {
        let mut pts: Vec<Coord<f64>> = Vec::with_capacity(r.0.len());
        for &c in &r.0 {
            if pts.last() != Some(&c) {
                pts.push(c);
            }
        }
        while pts.len() > 1 && pts.first() == pts.last() {
            pts.pop();
        }
        if pts.len() < 3 {
            return None;
        }
        let first = pts[0];
        pts.push(first);
        let ls = LineString(pts);
        // A ring whose vertices all lie on one line has no area; a bowtie's signed area may be
        // zero too, but it is kept (and refused as self-intersecting).
        let (o, d) = (ls.0[0], ls.0[1]);
        let flat =
            ls.0.iter()
                .all(|c| (d.x - o.x) * (c.y - o.y) - (d.y - o.y) * (c.x - o.x) == 0.0);
        (!flat).then_some(ls)
    };
    let (polygons, kept) =
        mp.0.iter()
            .enumerate()
            .filter_map(|(i, p)| {
                let ext = ring(p.exterior())?;
                let holes = p.interiors().iter().filter_map(ring).collect();
                Some((Polygon::new(ext, holes), i))
            })
            .unzip();
    (MultiPolygon(polygons), kept)
}

/// Areas of the intersection and the union, m². geo 0.29's overlay may panic on degenerate
/// geometry; the panic is caught and reported.
fn overlay_areas(a: &MultiPolygon<f64>, b: &MultiPolygon<f64>) -> Result<(f64, f64), CompareError> {
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        (
            a.intersection(b).unsigned_area(),
            a.union(b).unsigned_area(),
        )
    }));
    std::panic::set_hook(hook);
    out.map_err(|e| {
        let msg = e
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_else(|| "panic".to_string());
        CompareError::Overlay(msg)
    })
}

/// Every boundary segment `[ax, ay, bx, by]` of every ring.
fn segments(mp: &MultiPolygon<f64>) -> Vec<[f64; 4]> {
    mp.0.iter()
        .flat_map(|p| std::iter::once(p.exterior()).chain(p.interiors()))
        .flat_map(|r| r.lines().map(|l| [l.start.x, l.start.y, l.end.x, l.end.y]))
        .collect()
}

/// Points along every segment, at most `step_m` apart, ends included.
fn densify(segments: &[[f64; 4]], step_m: f64) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    for s in segments {
        let len = (s[2] - s[0]).hypot(s[3] - s[1]);
        let n = ((len / step_m).ceil() as usize).clamp(1, 10_000_000);
        for i in 0..n {
            let t = i as f64 / n as f64;
            out.push([s[0] + t * (s[2] - s[0]), s[1] + t * (s[3] - s[1])]);
        }
        out.push([s[2], s[3]]);
    }
    out
}

/// Nearest-rank percentile `q` (0..=1) of `values`; NaN when empty.
fn percentile(mut values: Vec<f64>, q: f64) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    values.sort_by(f64::total_cmp);
    let rank = ((q * values.len() as f64).ceil() as usize).clamp(1, values.len());
    values[rank - 1]
}

#[cfg(test)]
mod tests;
