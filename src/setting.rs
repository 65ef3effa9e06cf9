//! Checking a configuration before a run: each setting has an allowed range, and a value outside
//! it is a [`ConfigError`] naming the [`Setting`] (not a command-line flag: a front end maps the
//! setting to its own option once, as it does a [`Remedy`](crate::remedy::Remedy)).
//!
//! Each configuration checks itself beside its type (`MeasureConfig::validate` in `measure`,
//! `VoteConfig::validate` in `vote`, …) with the helpers here, so that every range is written
//! once and every refusal reads the same.

#[cfg(test)]
use crate::method::georef::GeorefConfig;
#[cfg(test)]
use crate::method::measure::MeasureConfig;
#[cfg(test)]
use crate::method::vote::{VoteRule, ZBufferCell};
#[cfg(test)]
use crate::pipeline::reconstruct::ReconstructRunConfig;

/// A tunable setting with an allowed range, of any configuration: measuring (vote, alignment,
/// area), georeferencing, reconstruction (model, chunks, cloud), segmentation, prompts and the
/// model session.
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
    /// `vote.zbuffer` `Auto { points_per_cell }`: points a z-buffer cell is sized to hold.
    ZBufferPointsPerCell,
    /// `align.min_outlier_residual_m`: residuals at or below it are never outliers, metres.
    MinOutlierResidual,
    /// `align.max_dropped_fraction`: the largest share of frames alignment may drop.
    MaxDroppedFraction,
    /// `SegmentConfig::input_size`: the segmenter's input size, pixels.
    SegmentInputSize,
    /// `SegmentConfig::mean` and `std`: the segmenter's input normalisation.
    Normalisation,
    /// `threshold_logit` of a segmenter or a prompted decoder: the mask threshold, a logit.
    Threshold,
    /// `PromptConfig::min_score`: a prompted frame scoring below it is flagged.
    PromptMinScore,
    /// `MergeConfig::chunk_frames`: frames a reconstruction chunk holds.
    ChunkFrames,
    /// `MergeConfig::overlap_frames`: frames two chunks share.
    OverlapFrames,
    /// `MergeConfig::huber_threshold_frac`: the chunk merge's Huber threshold, a fraction.
    HuberThreshold,
    /// `MergeConfig::convergence_frac`: the chunk merge's convergence tolerance.
    Convergence,
    /// `CloudConfig::conf_filter_factor`: the confidence filter's factor.
    ConfFilter,
    /// `CloudConfig::sample_ratio`: the share of confident points kept.
    SampleRatio,
    /// A parameter of the synthetic scene generator, by its field path in `SynthConfig`
    /// (`"orbit.frames"`, `"world.piers"`, …).
    Synth(&'static str),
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
            Setting::ZBufferPointsPerCell => "vote.zbuffer.points_per_cell",
            Setting::MinOutlierResidual => "align.min_outlier_residual_m",
            Setting::MaxDroppedFraction => "align.max_dropped_fraction",
            Setting::SegmentInputSize => "input_size",
            Setting::Normalisation => "mean/std",
            Setting::Threshold => "threshold_logit",
            Setting::PromptMinScore => "min_score",
            Setting::ChunkFrames => "merge.chunk_frames",
            Setting::OverlapFrames => "merge.overlap_frames",
            Setting::HuberThreshold => "merge.huber_threshold_frac",
            Setting::Convergence => "merge.convergence_frac",
            Setting::ConfFilter => "cloud.conf_filter_factor",
            Setting::SampleRatio => "cloud.sample_ratio",
            Setting::Synth(field) => field,
        }
    }
}

/// A setting outside its allowed range.
///
/// ```
/// use atoll::method::measure::MeasureConfig;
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

/// `v` finite and at least 0.
pub(crate) fn non_negative(setting: Setting, v: f64) -> Result<(), ConfigError> {
    check(
        setting,
        v.is_finite() && v >= 0.0,
        "a non-negative number",
        v,
    )
}

/// `v`, when given, finite and above 0.
pub(crate) fn positive(setting: Setting, v: Option<f64>) -> Result<(), ConfigError> {
    match v {
        Some(x) => check(setting, x.is_finite() && x > 0.0, "a positive number", x),
        None => Ok(()),
    }
}

/// A mask threshold ([`Setting::Threshold`]) that is a finite logit.
pub(crate) fn threshold_logit(v: f32) -> Result<(), ConfigError> {
    check(Setting::Threshold, v.is_finite(), "a finite logit", v)
}

/// `ok`, else the setting with its allowed range and the value given.
pub(crate) fn check(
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
