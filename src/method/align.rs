//! Umeyama Sim(3) alignment of reconstructed camera centres onto real (tracked) centres.
//!
//! The reconstruction lives in an arbitrary similarity frame; the Google Earth Studio tracking
//! export gives the real camera centres, which atoll expresses in local ENU metres. Fitting
//! `y ≈ c·R·x + t` from reconstructed centres `x` to real centres `y` (Umeyama 1991) recovers the
//! scale that turns the reconstruction into metres:
//!
//! ```text
//! σx² = mean ‖x − μx‖²     Σ = mean (y − μy)(x − μx)ᵀ     U D Vᵀ = svd(Σ)
//! S = diag(1, 1, −1) if det U · det V < 0 else I
//! R = U S Vᵀ     c = tr(D S) / σx²     t = μy − c R μx
//! ```
//!
//! [`umeyama`] is the plain least-squares fit; [`align`] adds a robust refit that drops frames
//! whose residual is far out of line (see [`AlignConfig`]), per-frame residuals, and a report of
//! how well the camera path constrains the fit ([`Conditioning`]).
//!
//! Degenerate paths are refused with a typed [`AlignError`]: cameras that did not move
//! (coincident centres) and straight-line paths (collinear centres: the rotation about the line
//! is undetermined). A constant-altitude orbit puts the centres in a plane: that is still
//! solvable and is reported as [`Conditioning::coplanar`].

mod sim3;
#[cfg(test)]
mod tests;

pub use sim3::Sim3;

use crate::setting::{check, non_negative, ConfigError, Setting};
use nalgebra::{Matrix3, Vector3};
use std::fmt;

/// Centres whose spread across the main direction is below this fraction of the spread along
/// it (second over largest principal standard deviation) are refused as collinear: the
/// rotation about that line would be fixed only by sideways wiggles under 0.1 % of the path,
/// which reconstruction noise swamps.
pub const COLLINEAR_SPREAD_RATIO: f64 = 1e-3;

/// Centres whose smallest principal spread is below this fraction of the largest are flagged
/// [`Conditioning::coplanar`] (a constant-altitude orbit; Earth curvature over a few km keeps
/// its ENU centres within about 1e-4 of a plane). Still solvable.
pub const COPLANAR_SPREAD_RATIO: f64 = 1e-2;

/// Centres whose largest principal spread is below this fraction of their coordinate magnitude
/// (or exactly zero) are refused as coincident.
pub const COINCIDENT_RELATIVE_SPREAD: f64 = 1e-12;

/// Which set of camera centres a diagnostic is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Centres {
    /// The reconstruction's camera centres (source of the fit).
    Reconstructed,
    /// The tracking export's camera centres (destination of the fit).
    Tracked,
}

impl fmt::Display for Centres {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Centres::Reconstructed => "reconstructed",
            Centres::Tracked => "tracked",
        })
    }
}

/// Why an alignment could not be fitted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AlignError {
    /// The two centre lists have different lengths.
    #[error(
        "the reconstruction has {reconstructed} camera poses but the tracking export has \
         {tracked} frames: they must come from the same render (same frames, same order)"
    )]
    CountMismatch {
        /// Number of reconstructed camera centres.
        reconstructed: usize,
        /// Number of tracked camera centres.
        tracked: usize,
    },
    /// Fewer than three frames.
    #[error(
        "only {n} frame(s): a similarity alignment needs at least 3 camera centres not on a line; \
         render more frames"
    )]
    TooFewFrames {
        /// Number of frames given.
        n: usize,
    },
    /// A centre has a NaN or infinite coordinate.
    #[error(
        "the {which} camera centre of frame {frame} is not finite (NaN or infinity): \
         check that file for corrupt or missing values"
    )]
    NonFinite {
        /// Frame index.
        frame: usize,
        /// Which centres.
        which: Centres,
    },
    /// All centres at one point.
    #[error(
        "all {which} camera centres are at one point: the cameras did not move; \
         alignment needs a moving camera (an orbit around the island)"
    )]
    Coincident {
        /// Which centres.
        which: Centres,
    },
    /// Centres on a line.
    #[error(
        "the {which} camera centres lie on a line (spread across it is {ratio:.1e} of the spread \
         along it, below {COLLINEAR_SPREAD_RATIO:.0e}): the rotation about that line is \
         undetermined; use a camera path that turns, such as an orbit"
    )]
    Collinear {
        /// Which centres.
        which: Centres,
        /// Second over largest principal spread.
        ratio: f64,
    },
    /// The fit has no meaningful solution for another reason.
    #[error("the alignment is degenerate: {reason}")]
    Degenerate {
        /// What went wrong.
        reason: String,
    },
    /// A setting is out of range.
    #[error("invalid alignment configuration: {0}")]
    Config(#[from] ConfigError),
}

/// Tuning of [`align`].
///
/// Robust rule (when `robust`): fit on all frames; compute every frame's residual
/// `‖c·R·xᵢ + t − yᵢ‖`; with `m` the median and `MAD` the median absolute deviation of those
/// residuals, drop the frames whose residual exceeds
/// `max(m + outlier_mads · 1.4826 · MAD, min_outlier_residual_m)`; refit on the kept frames and
/// repeat (a dropped frame comes back if the new fit explains it) until the kept set no longer
/// changes or `max_iterations` refits were made. At most `max_dropped_fraction` of the frames
/// are ever dropped (the worst ones) and at least 3 are kept; if a refit on the kept frames is
/// degenerate, the previous fit stands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlignConfig {
    /// Drop outlier frames and refit (default `true`).
    pub robust: bool,
    /// Outlier threshold in robust standard deviations (1.4826·MAD) above the median residual.
    /// Default 3.5: the usual cut-off for MAD-based outlier tests (Iglewicz and Hoaglin), which
    /// a Gaussian inlier exceeds with probability ≈ 2e-4.
    pub outlier_mads: f64,
    /// Residuals at or below this never count as outliers, in destination units (metres).
    /// Default 0.5 m: residual norms of a very good fit are skewed (a 3-D norm) and their MAD can
    /// be tiny, so without a floor good frames in the tail would be dropped; half a metre at
    /// orbit ranges of kilometres is ~1e-4 relative, far below what changes an area.
    pub min_outlier_residual_m: f64,
    /// Largest fraction of frames that may be dropped. Default 0.2: a render where more than a
    /// fifth of the poses are wrong is a failed reconstruction, not a few glitches, and should be
    /// seen in the residuals rather than hidden.
    pub max_dropped_fraction: f64,
    /// Most refits. Default 10 (the kept set is usually stable after 2).
    pub max_iterations: usize,
}

impl Default for AlignConfig {
    fn default() -> AlignConfig {
        AlignConfig {
            robust: true,
            outlier_mads: 3.5,
            min_outlier_residual_m: 0.5,
            max_dropped_fraction: 0.2,
            max_iterations: 10,
        }
    }
}

impl AlignConfig {
    /// Checks the settings' ranges (the first one outside names itself).
    ///
    /// ```
    /// use atoll::method::align::AlignConfig;
    /// use atoll::setting::Setting;
    /// let cfg = AlignConfig { max_dropped_fraction: 2.0, ..AlignConfig::default() };
    /// assert_eq!(cfg.validate().unwrap_err().setting, Setting::MaxDroppedFraction);
    /// ```
    pub fn validate(&self) -> Result<(), ConfigError> {
        non_negative(Setting::OutlierMads, self.outlier_mads)?;
        non_negative(Setting::MinOutlierResidual, self.min_outlier_residual_m)?;
        check(
            Setting::MaxDroppedFraction,
            (0.0..=1.0).contains(&self.max_dropped_fraction),
            "in [0, 1]",
            self.max_dropped_fraction,
        )
    }
}

/// How well a camera path constrains the fit: principal spreads of the centres used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conditioning {
    /// Principal standard deviations of the reconstructed centres, descending, in
    /// reconstruction units.
    pub reconstructed_spread: [f64; 3],
    /// Principal standard deviations of the tracked centres, descending, metres.
    pub tracked_spread_m: [f64; 3],
    /// Smallest over largest principal spread, the lower of the two sides (0 = coplanar).
    pub min_spread_ratio: f64,
    /// Middle over largest principal spread, the lower of the two sides (0 = collinear).
    pub mid_spread_ratio: f64,
    /// True when `min_spread_ratio` < [`COPLANAR_SPREAD_RATIO`]: the centres lie in a plane, as
    /// for a constant-altitude orbit. Solvable, but the fit rests on in-plane geometry alone, so
    /// a reconstruction that bends out of the plane is not corrected; check the residuals.
    pub coplanar: bool,
}

/// A fitted alignment with its diagnostics.
#[derive(Debug, Clone, PartialEq)]
pub struct Alignment {
    /// Reconstruction frame → destination frame (local ENU metres).
    pub sim3: Sim3,
    /// Residual `‖sim3(xᵢ) − yᵢ‖` of every frame (used or dropped), destination units (metres).
    pub residuals_m: Vec<f64>,
    /// Root mean square residual over the frames used, metres.
    pub rmse_m: f64,
    /// Largest residual over the frames used, metres.
    pub max_residual_m: f64,
    /// Frame indices used by the final fit, ascending.
    pub frames_used: Vec<usize>,
    /// Frame indices dropped as outliers, ascending.
    pub frames_dropped: Vec<usize>,
    /// Spread of the centres used.
    pub conditioning: Conditioning,
}

/// Principal spreads of one set of centres.
#[derive(Debug, Clone, Copy)]
struct Spread {
    mean: Vector3<f64>,
    sigmas: [f64; 3],
}

impl Spread {
    fn min_ratio(&self) -> f64 {
        ratio(self.sigmas[2], self.sigmas[0])
    }
    fn mid_ratio(&self) -> f64 {
        ratio(self.sigmas[1], self.sigmas[0])
    }
}

fn ratio(a: f64, b: f64) -> f64 {
    if b > 0.0 {
        a / b
    } else {
        0.0
    }
}

/// Mean and principal spreads of `points`, refusing non-finite, coincident and collinear sets.
fn spread(points: &[Vector3<f64>], which: Centres) -> Result<Spread, AlignError> {
    if let Some(frame) = points.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
        return Err(AlignError::NonFinite { frame, which });
    }
    let n = points.len() as f64;
    let mean = points.iter().fold(Vector3::zeros(), |a, p| a + p) / n;
    let cov = points.iter().fold(Matrix3::zeros(), |a, p| {
        let d = p - mean;
        a + d * d.transpose()
    }) / n;
    if !cov.iter().all(|v| v.is_finite()) {
        return Err(AlignError::Degenerate {
            reason: format!("the {which} camera centres are too large to square in f64"),
        });
    }
    let svd = cov
        .try_svd(false, false, f64::EPSILON, 1000)
        .ok_or_else(|| AlignError::Degenerate {
            reason: format!("the spread of the {which} camera centres did not decompose"),
        })?;
    let ev = svd.singular_values;
    let sigmas = [
        ev[0].max(0.0).sqrt(),
        ev[1].max(0.0).sqrt(),
        ev[2].max(0.0).sqrt(),
    ];
    let magnitude = points.iter().map(|p| p.amax()).fold(0.0, f64::max);
    if sigmas[0] == 0.0 || sigmas[0] <= COINCIDENT_RELATIVE_SPREAD * magnitude {
        return Err(AlignError::Coincident { which });
    }
    let mid = ratio(sigmas[1], sigmas[0]);
    if mid < COLLINEAR_SPREAD_RATIO {
        return Err(AlignError::Collinear { which, ratio: mid });
    }
    Ok(Spread { mean, sigmas })
}

fn check_counts(src: &[Vector3<f64>], dst: &[Vector3<f64>]) -> Result<(), AlignError> {
    if src.len() != dst.len() {
        return Err(AlignError::CountMismatch {
            reconstructed: src.len(),
            tracked: dst.len(),
        });
    }
    if src.len() < 3 {
        return Err(AlignError::TooFewFrames { n: src.len() });
    }
    Ok(())
}

/// The fit together with the spreads it saw.
fn fit(src: &[Vector3<f64>], dst: &[Vector3<f64>]) -> Result<(Sim3, Spread, Spread), AlignError> {
    check_counts(src, dst)?;
    let sx = spread(src, Centres::Reconstructed)?;
    let sy = spread(dst, Centres::Tracked)?;
    let n = src.len() as f64;
    let (mut var_x, mut sigma) = (0.0, Matrix3::zeros());
    for (x, y) in src.iter().zip(dst) {
        let dx = x - sx.mean;
        var_x += dx.norm_squared();
        sigma += (y - sy.mean) * dx.transpose();
    }
    var_x /= n;
    sigma /= n;
    let degenerate = |reason: &str| AlignError::Degenerate {
        reason: reason.to_string(),
    };
    let svd = sigma
        .try_svd(true, true, f64::EPSILON, 1000)
        .ok_or_else(|| degenerate("the cross-covariance did not decompose"))?;
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return Err(degenerate("the cross-covariance did not decompose"));
    };
    let d = svd.singular_values;
    let mut s = Matrix3::identity();
    if u.determinant() * v_t.determinant() < 0.0 {
        s[(2, 2)] = -1.0;
    }
    let rotation = u * s * v_t;
    let scale = (d[0] * s[(0, 0)] + d[1] * s[(1, 1)] + d[2] * s[(2, 2)]) / var_x;
    if !(scale.is_finite() && scale > 0.0) {
        return Err(degenerate(
            "the reconstructed and tracked centres are uncorrelated (no positive scale fits); \
             check that both lists are in the same frame order",
        ));
    }
    let translation = sy.mean - scale * (rotation * sx.mean);
    Ok((
        Sim3 {
            scale,
            rotation,
            translation,
        },
        sx,
        sy,
    ))
}

/// Least-squares similarity `dst ≈ c·R·src + t` (Umeyama), on all frames.
///
/// `src` are reconstructed camera centres (any units), `dst` the real centres in local ENU
/// metres, in the same frame order. The result has a positive scale and a proper rotation.
///
/// ```
/// use atoll::method::align::umeyama;
/// use nalgebra::Vector3;
/// let src = vec![Vector3::new(0.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0), Vector3::new(0.0, 1.0, 0.0)];
/// // The real centres: 100 m per reconstruction unit, 500 m up (ENU metres).
/// let dst: Vec<_> = src.iter().map(|p| p * 100.0 + Vector3::new(0.0, 0.0, 500.0)).collect();
/// let s = umeyama(&src, &dst).unwrap();
/// assert!((s.scale - 100.0).abs() < 1e-9);
/// assert!((s.translation - Vector3::new(0.0, 0.0, 500.0)).norm() < 1e-9);
/// ```
pub fn umeyama(src: &[Vector3<f64>], dst: &[Vector3<f64>]) -> Result<Sim3, AlignError> {
    fit(src, dst).map(|(s, _, _)| s)
}

/// Median of a non-empty list (NaN-free by construction).
fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    match n {
        0 => 0.0,
        _ if n % 2 == 1 => v[n / 2],
        _ => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

fn residuals(sim: &Sim3, src: &[Vector3<f64>], dst: &[Vector3<f64>]) -> Vec<f64> {
    src.iter()
        .zip(dst)
        .map(|(x, y)| (sim.apply(x) - y).norm())
        .collect()
}

/// Which frames the robust rule keeps under the residuals of the current fit.
fn inliers(res: &[f64], config: &AlignConfig) -> Vec<bool> {
    let n = res.len();
    let m = median(res);
    let deviations: Vec<f64> = res.iter().map(|r| (r - m).abs()).collect();
    let mad = median(&deviations);
    let threshold = (m + config.outlier_mads * 1.4826 * mad).max(config.min_outlier_residual_m);
    let max_drop = ((config.max_dropped_fraction * n as f64).floor() as usize).min(n - 3);
    let mut worst: Vec<usize> = (0..n).filter(|&i| res[i] > threshold).collect();
    worst.sort_by(|&a, &b| res[b].total_cmp(&res[a]));
    let mut keep = vec![true; n];
    for &i in worst.iter().take(max_drop) {
        keep[i] = false;
    }
    keep
}

fn pick(points: &[Vector3<f64>], keep: &[bool]) -> Vec<Vector3<f64>> {
    points
        .iter()
        .zip(keep)
        .filter(|(_, k)| **k)
        .map(|(p, _)| *p)
        .collect()
}

/// Robust Sim(3) alignment of reconstructed centres `src` onto real centres `dst` (local ENU
/// metres), with per-frame residuals and conditioning; see [`AlignConfig`] for the robust rule.
///
/// ```
/// use atoll::method::align::{align, AlignConfig};
/// use nalgebra::Vector3;
/// // 12 cameras on a tilted circle, reconstruction at 1/50 scale; frame 5 is a bad pose.
/// let src: Vec<_> = (0..12)
///     .map(|i| {
///         let a = i as f64 * std::f64::consts::TAU / 12.0;
///         Vector3::new(a.cos(), a.sin(), 0.3 * a.cos())
///     })
///     .collect();
/// let mut dst: Vec<_> = src.iter().map(|p| p * 50.0).collect(); // ENU metres
/// dst[5].z += 20.0;
/// let a = align(&src, &dst, &AlignConfig::default()).unwrap();
/// assert_eq!(a.frames_dropped, vec![5]);
/// assert!((a.sim3.scale - 50.0).abs() < 1e-9 && a.rmse_m < 1e-9);
/// ```
pub fn align(
    src: &[Vector3<f64>],
    dst: &[Vector3<f64>],
    config: &AlignConfig,
) -> Result<Alignment, AlignError> {
    config.validate()?;
    let n = src.len();
    let (mut sim, mut sx, mut sy) = fit(src, dst)?;
    let mut keep = vec![true; n];
    if config.robust {
        for _ in 0..config.max_iterations {
            let next = inliers(&residuals(&sim, src, dst), config);
            if next == keep {
                break;
            }
            match fit(&pick(src, &next), &pick(dst, &next)) {
                Ok(f) => {
                    (sim, sx, sy) = f;
                    keep = next;
                }
                Err(_) => break,
            }
        }
    }
    let residuals_m = residuals(&sim, src, dst);
    let frames_used: Vec<usize> = (0..n).filter(|&i| keep[i]).collect();
    let frames_dropped: Vec<usize> = (0..n).filter(|&i| !keep[i]).collect();
    let used: Vec<f64> = frames_used.iter().map(|&i| residuals_m[i]).collect();
    let rmse_m = (used.iter().map(|r| r * r).sum::<f64>() / used.len() as f64).sqrt();
    let max_residual_m = used.iter().copied().fold(0.0, f64::max);
    let min_spread_ratio = sx.min_ratio().min(sy.min_ratio());
    let conditioning = Conditioning {
        reconstructed_spread: sx.sigmas,
        tracked_spread_m: sy.sigmas,
        min_spread_ratio,
        mid_spread_ratio: sx.mid_ratio().min(sy.mid_ratio()),
        coplanar: min_spread_ratio < COPLANAR_SPREAD_RATIO,
    };
    Ok(Alignment {
        sim3: sim,
        residuals_m,
        rmse_m,
        max_residual_m,
        frames_used,
        frames_dropped,
        conditioning,
    })
}
