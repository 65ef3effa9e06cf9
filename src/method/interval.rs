//! The headline area's interval: sampling, alignment scale and segmentation together.
//!
//! The robust area's Poisson bootstrap ([`crate::method::area::robust_area`]) holds the sampling
//! uncertainty of the cloud only. Two larger errors come from elsewhere:
//!
//! - **Scale.** The Sim(3) scale enters the area squared. Its uncertainty is taken from a
//!   delete-one-block jackknife of the alignment over contiguous blocks of frames
//!   ([`scale_jackknife`]): blocks, because a reconstruction's pose errors drift smoothly from frame
//!   to frame, so single frames are not independent.
//! - **Segmentation.** How much of the area rests on points whose votes are split. The island
//!   rule is applied with its vote fraction moved by ± `rule_margin` and the area estimated again;
//!   half the difference is taken as one standard deviation. It is a sensitivity, not a derived
//!   variance: where masks are clean and the cameras exact the split band is thin and so is this
//!   part; with biased masks, drift or points behind a seawall it widens. The default margin,
//!   0.08 (the standard deviation of a vote fraction near 0.5 over about 40 independent views,
//!   `0.5 / √40`), was calibrated on the accuracy matrix of docs/method.md: of the margins 0.06
//!   to 0.16 it is the widest whose median half-width stays within 3 %, and it covers the
//!   truth on 18 of 19 noisy scenes (0.16: 19 of 19, median half-width 5.2 %).
//!
//! The three relative standard deviations add in quadrature, and the interval is
//! `area · (1 ± z · σ)` at the configured confidence (normal quantile `z`).

use crate::method::align::{align, AlignConfig, AlignError};
use nalgebra::Vector3;
use serde::Serialize;

/// Tuning of the interval.
///
/// ```
/// use atoll::method::interval::IntervalConfig;
/// let c = IntervalConfig::default();
/// assert_eq!(c.scale_blocks, 10); // contiguous frame blocks for the jackknife
/// assert_eq!(c.rule_margin, 0.08); // vote fraction ± this for the segmentation part
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntervalConfig {
    /// Coverage of the interval, in (0, 1). Default 0.95.
    pub confidence: f64,
    /// Blocks of consecutive frames left out in turn for the scale jackknife (at least 2;
    /// fewer frames than blocks: one block a frame). Default 10.
    pub scale_blocks: usize,
    /// Shift of the rule's vote fraction (or, for a votes-only rule, of the votes as a share of
    /// its minimum) for the segmentation part. Default 0.08.
    pub rule_margin: f64,
}

impl Default for IntervalConfig {
    fn default() -> Self {
        IntervalConfig {
            confidence: 0.95,
            scale_blocks: 10,
            rule_margin: 0.08,
        }
    }
}

/// The headline interval and what each source contributes (relative standard deviations of
/// the area, dimensionless).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AreaInterval {
    /// The interval, square metres.
    pub interval_m2: [f64; 2],
    /// Its coverage.
    pub confidence: f64,
    /// Point sampling (the Poisson bootstrap's half-width over `z`).
    pub sampling_rel_sd: f64,
    /// Alignment scale: twice the scale's jackknife relative standard deviation.
    pub scale_rel_sd: f64,
    /// Segmentation: half the area change between the looser and the stricter rule.
    pub segmentation_rel_sd: f64,
    /// All three in quadrature.
    pub total_rel_sd: f64,
    /// Area under the looser rule, square metres.
    pub area_looser_rule_m2: f64,
    /// Area under the stricter rule, square metres.
    pub area_stricter_rule_m2: f64,
}

/// Relative standard deviation of the Sim(3) scale by a delete-one-block jackknife over
/// `blocks` contiguous blocks of frames: `src` are the reconstruction's camera centres, `dst`
/// the real ones (ENU metres), fitted with `config` as the measurement does.
///
/// ```
/// use atoll::method::align::AlignConfig;
/// use atoll::method::interval::scale_jackknife;
/// use nalgebra::Vector3;
/// // A circle of 40 cameras (500 m radius) seen at half scale, with 1 m of noise on two axes.
/// let dst: Vec<Vector3<f64>> = (0..40).map(|i| {
///     let a = i as f64 * std::f64::consts::TAU / 40.0;
///     Vector3::new(500.0 * a.cos(), 500.0 * a.sin(), 300.0)
/// }).collect();
/// let src: Vec<Vector3<f64>> = dst.iter().enumerate()
///     .map(|(i, d)| 0.5 * (d + Vector3::new((i as f64).sin(), (i as f64).cos(), 0.0))).collect();
/// let sd = scale_jackknife(&src, &dst, 10, &AlignConfig::default()).unwrap();
/// assert!(sd > 0.0 && sd < 0.01); // well under 1 % of the scale
/// ```
pub fn scale_jackknife(
    src: &[Vector3<f64>],
    dst: &[Vector3<f64>],
    blocks: usize,
    config: &AlignConfig,
) -> Result<f64, AlignError> {
    let n = src.len().min(dst.len());
    let blocks = blocks.clamp(2, n.max(2));
    let full = align(src, dst, config)?.sim3.scale;
    let mut scales = Vec::with_capacity(blocks);
    for b in 0..blocks {
        let (lo, hi) = (b * n / blocks, (b + 1) * n / blocks);
        let keep = |i: &usize| *i < lo || *i >= hi;
        let s: Vec<Vector3<f64>> = (0..n).filter(keep).map(|i| src[i]).collect();
        let d: Vec<Vector3<f64>> = (0..n).filter(keep).map(|i| dst[i]).collect();
        // Too few frames left to fit is no information, not an error of the measurement.
        if let Ok(a) = align(&s, &d, config) {
            scales.push(a.sim3.scale);
        }
    }
    if scales.len() < 2 || full <= 0.0 {
        return Ok(0.0);
    }
    let k = scales.len() as f64;
    let mean = scales.iter().sum::<f64>() / k;
    let var = (k - 1.0) / k * scales.iter().map(|s| (s - mean).powi(2)).sum::<f64>();
    Ok(var.sqrt() / full)
}

/// What [`combine`] needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntervalParts {
    /// The headline area, square metres.
    pub area_m2: f64,
    /// The bootstrap's sampling interval at `sampling_confidence`, square metres.
    pub sampling_interval_m2: [f64; 2],
    /// Its coverage.
    pub sampling_confidence: f64,
    /// Relative standard deviation of the alignment scale.
    pub scale_rel_sd: f64,
    /// Areas under the looser and the stricter rule, square metres.
    pub rule_areas_m2: [f64; 2],
}

/// Adds sampling, scale and segmentation in quadrature into an interval at `cfg.confidence`.
///
/// ```
/// use atoll::method::interval::{combine, IntervalConfig, IntervalParts};
/// let i = combine(&IntervalParts {
///     area_m2: 10_000.0,
///     sampling_interval_m2: [9_900.0, 10_100.0], // ±1 % at 95 %
///     sampling_confidence: 0.95,
///     scale_rel_sd: 0.004,
///     rule_areas_m2: [10_200.0, 9_800.0],          // ±2 %: segmentation sd 2 %
/// }, &IntervalConfig::default());
/// assert!((i.segmentation_rel_sd - 0.02).abs() < 1e-12);
/// assert!(i.interval_m2[0] < 9_600.0 && i.interval_m2[1] > 10_400.0);
/// ```
pub fn combine(p: &IntervalParts, cfg: &IntervalConfig) -> AreaInterval {
    let a = p.area_m2.max(f64::MIN_POSITIVE);
    let z_s = normal_quantile(0.5 + 0.5 * p.sampling_confidence);
    let [lo, hi] = p.sampling_interval_m2;
    let sampling = if z_s > 0.0 {
        (0.5 * (hi - lo) / a / z_s).max(0.0)
    } else {
        0.0
    };
    let segmentation = (0.5 * (p.rule_areas_m2[0] - p.rule_areas_m2[1]) / a).abs();
    let scale = 2.0 * p.scale_rel_sd.abs();
    let total = (sampling.powi(2) + scale.powi(2) + segmentation.powi(2)).sqrt();
    let z = normal_quantile(0.5 + 0.5 * cfg.confidence);
    // The sampling interval may sit off-centre (the bootstrap's percentiles): keep it inside.
    let interval_m2 = [
        (a * (1.0 - z * total)).min(lo),
        (a * (1.0 + z * total)).max(hi),
    ];
    AreaInterval {
        interval_m2,
        confidence: cfg.confidence,
        sampling_rel_sd: sampling,
        scale_rel_sd: scale,
        segmentation_rel_sd: segmentation,
        total_rel_sd: total,
        area_looser_rule_m2: p.rule_areas_m2[0],
        area_stricter_rule_m2: p.rule_areas_m2[1],
    }
}

/// The standard normal quantile (Acklam's rational approximation, relative error < 1.2e-9):
/// no statistics crate is needed for one function.
///
/// ```
/// use atoll::method::interval::normal_quantile;
/// assert!((normal_quantile(0.975) - 1.959964).abs() < 1e-6);
/// ```
pub fn normal_quantile(p: f64) -> f64 {
    if !(p > 0.0 && p < 1.0) {
        return if p >= 1.0 {
            f64::INFINITY
        } else {
            f64::NEG_INFINITY
        };
    }
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantile_matches_known_values_and_is_symmetric() {
        for (p, z) in [
            (0.5, 0.0),
            (0.841_344_746, 1.0),
            (0.977_249_868, 2.0),
            (0.001, -3.090_232),
        ] {
            assert!((normal_quantile(p) - z).abs() < 1e-5, "{p}");
            assert!((normal_quantile(p) + normal_quantile(1.0 - p)).abs() < 1e-8);
        }
    }

    #[test]
    fn jackknife_grows_with_scale_noise_between_blocks() {
        let dst: Vec<Vector3<f64>> = (0..90)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / 90.0;
                Vector3::new(
                    800.0 * a.cos(),
                    800.0 * a.sin(),
                    400.0 + 30.0 * (2.0 * a).sin(),
                )
            })
            .collect();
        // Each 30-frame chunk at its own scale: 0.4 % apart.
        let sd = |step: f64| {
            let src: Vec<Vector3<f64>> = dst
                .iter()
                .enumerate()
                .map(|(i, d)| d * (1.0 + step * ((i / 30) as f64 - 1.0)))
                .collect();
            scale_jackknife(
                &src,
                &dst,
                10,
                &AlignConfig {
                    robust: false,
                    ..AlignConfig::default()
                },
            )
            .unwrap()
        };
        assert!(sd(0.0) < 1e-12);
        let (a, b) = (sd(0.004), sd(0.008));
        assert!(a > 1e-4, "{a}");
        assert!((b / a - 2.0).abs() < 0.2, "{a} {b}");
    }
}
