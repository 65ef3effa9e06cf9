//! Which surface is the sea: the height of the shore's probes ([`crate::method::shore`]) and the datum of
//! every published height.
//!
//! Google Earth Studio exports altitudes above mean sea level (EGM96, as Google documents its
//! absolute altitudes; `shared/formats.md` gives the Fiumicino export whose ground points lie at
//! 1–2 m where the ellipsoidal height is about +50 m). atoll converts the tracking's altitudes as
//! if they were ellipsoidal heights, so in its ENU frame (origin at height 0) the GES altitude-0
//! surface is the level surface of height 0: mean sea level, known from the footage alone and
//! followed with the Earth's curvature ([`LocalFrame::enu_z_at_height`]). The observed sea
//! surface ([`super::sea_surface`], the median of open-water points) carries the
//! reconstruction's vertical error (a 0.4 % scale disagreement is 8 m at 2 km) and stays as a
//! cross-check: when the two disagree by more than that error can explain, the report warns and
//! says which to trust.
//!
//! Not modelled: the tide at imaging time (Google's imagery is a mosaic of dates) and water that
//! Google's mesh draws off level; `SeaLevelSource::Fixed` takes a known water level instead.

use super::HeightDatum;
use crate::method::geodesy::LocalFrame;

/// Where the sea level comes from (in report.json: "ges", "observed" or "fixed").
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum SeaLevelSource {
    /// The GES altitude datum: altitude 0, mean sea level (default).
    #[default]
    Ges,
    /// The observed sea surface of the reconstruction ([`super::sea_surface`]).
    Observed,
    /// A water level given in metres above the GES altitude datum (a known tide, say).
    Fixed(f64),
}

impl SeaLevelSource {
    /// Its name in report.json.
    pub fn name(&self) -> &'static str {
        match self {
            SeaLevelSource::Ges => "ges",
            SeaLevelSource::Observed => "observed",
            SeaLevelSource::Fixed(_) => "fixed",
        }
    }
}

impl serde::Serialize for SeaLevelSource {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

/// Tuning of [`decide_sea_level`].
#[derive(Debug, Clone, PartialEq)]
pub struct SeaLevelConfig {
    /// Which surface is used.
    pub source: SeaLevelSource,
    /// Standard deviation of the GES datum's own water level, metres (default 0.1): how far the
    /// water in Google's mesh may sit off the altitude-0 surface over one island, beside the
    /// geoid model's own error over a few kilometres (centimetres). It is the sea-level part of
    /// the headline's interval when the datum (or a fixed level) is used. The tide is not in it.
    pub datum_sd_m: f64,
    /// Relative depth error of a reconstruction that no alignment figure shows (default 0.005,
    /// 0.5 %: the chunk-to-chunk scale disagreement of Pi-Long-like merges is 0.4 %), times the
    /// cameras' distance: part of the vertical error the observed sea may carry.
    pub depth_error_frac: f64,
}

impl Default for SeaLevelConfig {
    fn default() -> Self {
        SeaLevelConfig {
            source: SeaLevelSource::Ges,
            datum_sd_m: 0.1,
            depth_error_frac: 0.005,
        }
    }
}

/// The sea level decided, with both candidates (heights above the GES altitude datum, metres).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SeaLevel {
    /// Which one was used.
    pub used: SeaLevelSource,
    /// Height of the used sea level above the GES altitude datum, metres: the probes' height and
    /// the datum every published height is measured from.
    pub height_m: f64,
    /// The datum's own value, metres (0: the datum itself).
    pub datum_m: f64,
    /// The observed sea surface above the datum, metres (`None`: no open-water point).
    pub observed_m: Option<f64>,
    /// Open-water points the observed surface was measured on.
    pub observed_points: usize,
    /// Spread of the observed surface round the island (eight sectors' medians), metres.
    pub observed_sector_sd_m: f64,
    /// Observed minus datum, metres.
    pub difference_m: Option<f64>,
    /// The largest difference the reconstruction's vertical error explains, metres: three
    /// standard deviations of the alignment's scale uncertainty times the cameras' distance,
    /// its RMSE and the sectors' spread, plus [`SeaLevelConfig::depth_error_frac`] of the
    /// distance, plus three times the datum's own deviation.
    pub explainable_m: f64,
    /// Median distance of the cameras from the orbit's centre, metres.
    pub camera_distance_m: f64,
    /// Standard deviation of the used level, metres: the sea-level part of the interval.
    pub sd_m: f64,
    /// Whether the two agree within `explainable_m` (true when nothing was observed).
    pub agrees: bool,
    /// What to make of a disagreement, in words (`None` when they agree).
    pub warning: Option<String>,
}

/// What the reconstruction's vertical error is made of, for [`decide_sea_level`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VerticalError {
    /// Relative standard deviation of the alignment's scale (its jackknife).
    pub scale_rel_sd: f64,
    /// RMSE of the alignment, metres.
    pub rmse_m: f64,
    /// Median distance of the cameras from the orbit's centre, metres.
    pub camera_distance_m: f64,
}

/// Decides the sea level from the observed surface `observed` (its `offset_m` an ENU height
/// above the frame's level surface of height 0, which is the GES datum) and the reconstruction's
/// vertical error `err`, by `cfg.source`.
///
/// ```
/// use atoll::method::georef::{HeightDatum, SeaLevelConfig, SeaLevelSource, VerticalError, decide_sea_level};
/// let observed = HeightDatum { offset_m: 7.5, points: 5000, sector_sd_m: 0.8 };
/// // 1.8 km orbit, 0.01 % scale jackknife, 0.4 m alignment RMSE.
/// let err = VerticalError { scale_rel_sd: 1e-4, rmse_m: 0.4, camera_distance_m: 1800.0 };
/// let s = decide_sea_level(&observed, &err, &SeaLevelConfig::default());
/// assert_eq!(s.used, SeaLevelSource::Ges);
/// assert_eq!(s.height_m, 0.0); // probes at GES altitude 0, metres
/// assert!(s.agrees); // 7.5 m is within what 0.5 % of 1.8 km of depth error explains
/// let geoid = HeightDatum { offset_m: -33.0, ..observed }; // an ellipsoidal export at New York
/// let s = decide_sea_level(&geoid, &err, &SeaLevelConfig::default());
/// assert!(!s.agrees && s.warning.unwrap().contains("ellipsoid"));
/// ```
pub fn decide_sea_level(
    observed: &HeightDatum,
    err: &VerticalError,
    cfg: &SeaLevelConfig,
) -> SeaLevel {
    let d = err.camera_distance_m.max(0.0);
    let observed_m = (observed.points > 0).then_some(observed.offset_m);
    let explainable_m = 3.0
        * ((err.scale_rel_sd * d).powi(2) + err.rmse_m.powi(2) + observed.sector_sd_m.powi(2))
            .sqrt()
        + cfg.depth_error_frac * d
        + 3.0 * cfg.datum_sd_m;
    let difference_m = observed_m;
    let agrees = difference_m.is_none_or(|x| x.abs() <= explainable_m);
    let (height_m, sd_m) = match cfg.source {
        SeaLevelSource::Ges => (0.0, cfg.datum_sd_m),
        SeaLevelSource::Fixed(h) => (h, cfg.datum_sd_m),
        SeaLevelSource::Observed => (observed_m.unwrap_or(0.0), observed.sector_sd_m),
    };
    let warning = difference_m.filter(|_| !agrees).map(|x| {
        if x.abs() > 20.0 {
            format!(
                "the observed sea lies {x:+.1} m off the tracking's altitude 0, more than the \
                 reconstruction's vertical error explains ({explainable_m:.1} m): that is what \
                 tracking altitudes above the WGS 84 ellipsoid instead of GES's mean sea level \
                 would give (the geoid lies -107 to +85 m off it), so trust the observed sea if \
                 the tracking was not exported by Google Earth Studio"
            )
        } else {
            format!(
                "the observed sea lies {x:+.1} m off the tracking's altitude 0, more than the \
                 reconstruction's vertical error explains ({explainable_m:.1} m): trust the GES \
                 datum unless the water was imaged far off mean sea level (a tide, a lake)"
            )
        }
    });
    SeaLevel {
        used: cfg.source,
        height_m,
        datum_m: 0.0,
        observed_m,
        observed_points: observed.points,
        observed_sector_sd_m: observed.sector_sd_m,
        difference_m,
        explainable_m,
        camera_distance_m: d,
        sd_m,
        agrees,
        warning,
    }
}

impl SeaLevel {
    /// The ENU z (metres) of this sea level at `(x, y)` in `frame` (the frame's origin at the
    /// GES datum's height 0): the level surface of height [`SeaLevel::height_m`], curved with
    /// the Earth.
    pub fn z_at(&self, frame: &LocalFrame, x: f64, y: f64) -> f64 {
        frame.enu_z_at_height(x, y, self.height_m)
    }
}
