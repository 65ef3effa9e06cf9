//! Checking a configuration before a run: each setting has an allowed range, and a value outside
//! it is a [`ConfigError`] naming the [`Setting`] (not a command-line flag: a front end maps the
//! setting to its own option once, as it does a [`Remedy`](crate::remedy::Remedy)).

use crate::georef::GeorefConfig;
use crate::infer::SessionConfig;
use crate::measure::MeasureConfig;
use crate::pipeline::reconstruct::ReconstructRunConfig;
use crate::vote::{VoteRule, ZBufferCell};

/// A tunable setting of [`MeasureConfig`], [`GeorefConfig`], [`ReconstructRunConfig`] or
/// [`SessionConfig`] that has an allowed range.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Setting {
    /// `vote.depth_tolerance_m`: z-buffer depth tolerance, metres.
    DepthTolerance,
    /// `vote.min_depth_m`: points nearer a camera are culled, metres.
    MinDepth,
    /// `vote.slope_tolerance`: extra depth margin per metre of cell footprint.
    SlopeTolerance,
    /// The visibility rule's `min_fraction` of the views that see a point.
    MinFraction,
    /// `vote.zbuffer`: a fixed z-buffer cell side, pixels.
    ZBufferCell,
    /// `align.outlier_mads`: robust alignment's outlier threshold, MADs.
    OutlierMads,
    /// `area.target_points_per_cell`: expected points in a full density cell.
    PointsPerCell,
    /// `GeorefConfig::raster_cell_size_m`: raster cell side of the products, metres.
    RasterCell,
    /// `coastline.min_area_m2`: smallest island or lagoon kept, m².
    MinIslandArea,
    /// `coastline.headline_ruler_m`: ruler of the headline coastline length, metres.
    Ruler,
    /// `GeorefConfig::trace_refinement`: coverage field refinement over the density grid.
    TraceRefinement,
    /// `ReconstructRunConfig::model_width`: model input width, pixels.
    ModelWidth,
    /// `SessionConfig::threads`: ONNX Runtime intra-op threads.
    Threads,
}

impl Setting {
    /// The setting's field path in its configuration, for messages.
    pub fn field(self) -> &'static str {
        match self {
            Setting::DepthTolerance => "vote.depth_tolerance_m",
            Setting::MinDepth => "vote.min_depth_m",
            Setting::SlopeTolerance => "vote.slope_tolerance",
            Setting::MinFraction => "vote.rule.min_fraction",
            Setting::ZBufferCell => "vote.zbuffer",
            Setting::OutlierMads => "align.outlier_mads",
            Setting::PointsPerCell => "area.target_points_per_cell",
            Setting::RasterCell => "raster_cell_size_m",
            Setting::MinIslandArea => "coastline.min_area_m2",
            Setting::Ruler => "coastline.headline_ruler_m",
            Setting::TraceRefinement => "trace_refinement",
            Setting::ModelWidth => "model_width",
            Setting::Threads => "session.threads",
        }
    }
}

/// A setting outside its allowed range.
///
/// ```
/// use atoll::measure::MeasureConfig;
/// use atoll::setting::Setting;
/// let mut cfg = MeasureConfig::default();
/// cfg.vote.depth_tolerance_m = -1.0;
/// let err = cfg.validate().unwrap_err();
/// assert_eq!(err.setting, Setting::DepthTolerance);
/// assert_eq!(err.to_string(), "vote.depth_tolerance_m must be a non-negative number, got -1");
/// ```
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{} must be {allowed}, got {value}", setting.field())]
pub struct ConfigError {
    /// Which setting.
    pub setting: Setting,
    /// Its allowed range, in words ("a positive number", "between 1 and 8").
    pub allowed: &'static str,
    /// The value given, as text.
    pub value: String,
}

fn non_negative(setting: Setting, v: f64) -> Result<(), ConfigError> {
    check(
        setting,
        v.is_finite() && v >= 0.0,
        "a non-negative number",
        v,
    )
}

fn positive(setting: Setting, v: Option<f64>) -> Result<(), ConfigError> {
    match v {
        Some(x) => check(setting, x.is_finite() && x > 0.0, "a positive number", x),
        None => Ok(()),
    }
}

fn check(
    setting: Setting,
    ok: bool,
    allowed: &'static str,
    value: impl std::fmt::Display,
) -> Result<(), ConfigError> {
    if ok {
        Ok(())
    } else {
        Err(ConfigError {
            setting,
            allowed,
            value: value.to_string(),
        })
    }
}

impl MeasureConfig {
    /// Checks the tunable settings' ranges (the first one outside names itself).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let vote = &self.vote;
        non_negative(Setting::DepthTolerance, vote.depth_tolerance_m)?;
        non_negative(Setting::MinDepth, vote.min_depth_m)?;
        non_negative(Setting::SlopeTolerance, vote.slope_tolerance)?;
        if let VoteRule::Visibility { min_fraction, .. } = vote.rule {
            check(
                Setting::MinFraction,
                (0.0..=1.0).contains(&min_fraction),
                "in [0, 1]",
                min_fraction,
            )?;
        }
        if let ZBufferCell::Fixed(px) = vote.zbuffer {
            check(
                Setting::ZBufferCell,
                (1..=256).contains(&px),
                "auto or 1..256 pixels",
                format!("{:?}", px.to_string()),
            )?;
        }
        non_negative(Setting::OutlierMads, self.align.outlier_mads)?;
        let n = self.area.target_points_per_cell;
        check(
            Setting::PointsPerCell,
            n.is_finite() && n >= 1.0,
            "at least 1",
            n,
        )
    }
}

impl GeorefConfig {
    /// Checks the tunable settings' ranges (the first one outside names itself).
    ///
    /// ```
    /// use atoll::georef::GeorefConfig;
    /// let cfg = GeorefConfig { trace_refinement: 9, ..GeorefConfig::default() };
    /// assert_eq!(
    ///     cfg.validate().unwrap_err().to_string(),
    ///     "trace_refinement must be between 1 and 8, got 9"
    /// );
    /// ```
    pub fn validate(&self) -> Result<(), ConfigError> {
        positive(Setting::RasterCell, self.raster_cell_size_m)?;
        positive(Setting::MinIslandArea, Some(self.coastline.min_area_m2))?;
        positive(Setting::Ruler, self.coastline.headline_ruler_m)?;
        check(
            Setting::TraceRefinement,
            (1..=8).contains(&self.trace_refinement),
            "between 1 and 8",
            self.trace_refinement,
        )
    }
}

impl ReconstructRunConfig {
    /// Checks the model width and the session's settings (the chunk plan and cloud filter
    /// check themselves: [`MergeConfig::validate`](crate::reconstruct::MergeConfig::validate)).
    ///
    /// ```
    /// use atoll::pipeline::reconstruct::ReconstructRunConfig;
    /// let cfg = ReconstructRunConfig { model_width: 500, ..ReconstructRunConfig::default() };
    /// assert!(cfg.validate().is_err());
    /// ```
    pub fn validate(&self) -> Result<(), ConfigError> {
        let w = self.model_width;
        check(
            Setting::ModelWidth,
            (14..=8190).contains(&w) && w % 14 == 0,
            "a multiple of 14 pixels between 14 and 8190",
            w,
        )?;
        self.session.validate()
    }
}

impl SessionConfig {
    /// Checks the thread count (at least 1 when given).
    ///
    /// ```
    /// use atoll::infer::{Device, SessionConfig};
    /// let cfg = SessionConfig { device: Device::Cpu, threads: Some(0) };
    /// assert_eq!(cfg.validate().unwrap_err().to_string(), "session.threads must be at least 1, got 0");
    /// ```
    pub fn validate(&self) -> Result<(), ConfigError> {
        match self.threads {
            Some(n) => check(Setting::Threads, n >= 1, "at least 1", n),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        assert_eq!(MeasureConfig::default().validate(), Ok(()));
        assert_eq!(GeorefConfig::default().validate(), Ok(()));
    }

    #[test]
    fn each_bad_setting_names_itself() {
        let mut m = MeasureConfig::default();
        m.vote.rule = VoteRule::Visibility {
            min_fraction: 1.5,
            min_votes: 1,
        };
        assert_eq!(m.validate().unwrap_err().setting, Setting::MinFraction);
        let mut m = MeasureConfig::default();
        m.vote.zbuffer = ZBufferCell::Fixed(0);
        assert_eq!(m.validate().unwrap_err().setting, Setting::ZBufferCell);
        let mut m = MeasureConfig::default();
        m.area.target_points_per_cell = 0.5;
        assert_eq!(m.validate().unwrap_err().setting, Setting::PointsPerCell);
        let mut m = MeasureConfig::default();
        m.align.outlier_mads = f64::NAN;
        assert_eq!(m.validate().unwrap_err().setting, Setting::OutlierMads);
        let mut g = GeorefConfig::default();
        g.coastline.min_area_m2 = 0.0;
        assert_eq!(g.validate().unwrap_err().setting, Setting::MinIslandArea);
        let g = GeorefConfig {
            raster_cell_size_m: Some(-2.0),
            ..GeorefConfig::default()
        };
        let e = g.validate().unwrap_err();
        assert_eq!(e.setting, Setting::RasterCell);
        assert_eq!(e.value, "-2");
        assert_eq!(ReconstructRunConfig::default().validate(), Ok(()));
        for w in [0, 13, 500, 8204] {
            let r = ReconstructRunConfig {
                model_width: w,
                ..ReconstructRunConfig::default()
            };
            assert_eq!(
                r.validate().unwrap_err().setting,
                Setting::ModelWidth,
                "{w}"
            );
        }
    }
}
