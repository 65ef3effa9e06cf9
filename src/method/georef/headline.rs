//! The run's headline: the one area, interval and method that report.json, report.html,
//! stac.json and the coastline GeoJSON all state. Worked out once, here; the writers only
//! encode it.

use crate::method::measure::Measurement;
use crate::method::shore::ShoreInterval;

/// Which estimate the headline area is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AreaMethod {
    /// The area of the coastline whose shore band the masks decided ([`crate::method::shore`]).
    Shore,
    /// The island points' density-normalised estimate ([`crate::method::area`]).
    Points,
}

impl AreaMethod {
    /// Its name in report.json's `area_method`: `"shore"` or `"points"`.
    pub fn name(self) -> &'static str {
        match self {
            AreaMethod::Shore => "shore",
            AreaMethod::Points => "points",
        }
    }
}

/// The headline area of a run, planar in local ENU metres.
///
/// ```
/// use atoll::method::georef::headline::{AreaMethod, Headline};
/// use atoll::method::shore::ShoreInterval;
/// let shore = ShoreInterval {
///     interval_m2: [58_000.0, 61_000.0],
///     confidence: 0.95,
///     frames_rel_sd: 0.004,
///     segmentation_rel_sd: 0.006,
///     sea_level_rel_sd: 0.003,
///     total_rel_sd: 0.008,
/// };
/// let h = Headline::from_parts(62_000.0, ([55_000.0, 69_000.0], 0.95), Some((59_469.0, &shore)));
/// assert_eq!((h.area_m2, h.method), (59_469.0, AreaMethod::Shore)); // m², the shore's
/// assert_eq!(h.interval_m2, [58_000.0, 61_000.0]);
/// let points = Headline::from_parts(62_000.0, ([55_000.0, 69_000.0], 0.95), None);
/// assert_eq!((points.area_m2, points.method), (62_000.0, AreaMethod::Points));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Headline {
    /// The area, m².
    pub area_m2: f64,
    /// Its interval `[low, high]`, m².
    pub interval_m2: [f64; 2],
    /// The interval's coverage (0.95 for a 95 % interval).
    pub confidence: f64,
    /// Which estimate it is.
    pub method: AreaMethod,
}

impl Headline {
    /// The shore's area and interval when the shore was refined (`shore`: the coastline's
    /// area, m², and its interval), else the points' estimate `points_m2` with its interval
    /// `(interval_m2, confidence)`.
    pub fn from_parts(
        points_m2: f64,
        (interval_m2, confidence): ([f64; 2], f64),
        shore: Option<(f64, &ShoreInterval)>,
    ) -> Headline {
        match shore {
            Some((area_m2, i)) => Headline {
                area_m2,
                interval_m2: i.interval_m2,
                confidence: i.confidence,
                method: AreaMethod::Shore,
            },
            None => Headline {
                area_m2: points_m2,
                interval_m2,
                confidence,
                method: AreaMethod::Points,
            },
        }
    }

    /// The points' headline of `m`, for a run that traced no coastline.
    pub fn of_points(m: &Measurement) -> Headline {
        Headline::from_parts(
            m.robust.area_m2,
            (m.interval.interval_m2, m.interval.confidence),
            None,
        )
    }
}
