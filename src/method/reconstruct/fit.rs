//! Weighted Umeyama similarity and its IRLS refinement under a Huber loss: the fit that merges
//! one chunk into the previous one (Pi-Long's method).

use crate::method::align::Sim3;
use nalgebra::{Matrix3, Vector3};

use super::{MergeConfig, MergeError};

/// A robust chunk-to-chunk fit and how well it explains the correspondences.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitReport {
    /// `dst ≈ c·R·src + t`.
    pub sim3: Sim3,
    /// Correspondences with a positive weight.
    pub correspondences: usize,
    /// IRLS iterations run after the first weighted fit.
    pub iterations: usize,
    /// Huber threshold used, in `dst` units.
    pub huber_threshold: f64,
    /// Fraction of the weighted correspondences within the Huber threshold at the end.
    pub inlier_fraction: f64,
    /// Median residual at the end, in `dst` units.
    pub median_residual: f64,
    /// Weighted RMS spread of `dst` about its weighted mean (the scene size), `dst` units.
    pub scene_scale: f64,
}

/// Weighted least-squares similarity `dst ≈ c·R·src + t` (Umeyama with weights): minimises
/// `Σ wᵢ‖dstᵢ − (c·R·srcᵢ + t)‖²`. Returns `None` when the total weight is not positive or the
/// weighted `src` points have no spread (all equal) or are collinear.
///
/// ```
/// use atoll::method::reconstruct::weighted_umeyama;
/// use nalgebra::Vector3;
/// let src = [Vector3::new(0.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0),
///            Vector3::new(0.0, 1.0, 0.0), Vector3::new(9.0, 9.0, 9.0)];
/// // 2 units per source unit, shifted 5 up; the last pair is wrong but weighs nothing.
/// let mut dst: Vec<_> = src.iter().map(|p| p * 2.0 + Vector3::new(0.0, 0.0, 5.0)).collect();
/// dst[3].x += 100.0;
/// let s = weighted_umeyama(&src, &dst, &[1.0, 1.0, 1.0, 0.0]).unwrap();
/// assert!((s.scale - 2.0).abs() < 1e-12);
/// ```
pub fn weighted_umeyama(
    src: &[Vector3<f64>],
    dst: &[Vector3<f64>],
    weights: &[f64],
) -> Option<Sim3> {
    let mut total = 0.0;
    let mut mu_x = Vector3::zeros();
    let mut mu_y = Vector3::zeros();
    for ((x, y), &w) in src.iter().zip(dst).zip(weights) {
        if w > 0.0 && w.is_finite() {
            total += w;
            mu_x += w * x;
            mu_y += w * y;
        }
    }
    if !(total > 0.0 && total.is_finite()) {
        return None;
    }
    mu_x /= total;
    mu_y /= total;
    let mut var_x = 0.0;
    let mut sigma = Matrix3::zeros();
    for ((x, y), &w) in src.iter().zip(dst).zip(weights) {
        if w > 0.0 && w.is_finite() {
            let dx = x - mu_x;
            var_x += w * dx.norm_squared();
            sigma += w * (y - mu_y) * dx.transpose();
        }
    }
    var_x /= total;
    sigma /= total;
    if var_x.is_nan() || var_x <= 0.0 || !sigma.iter().all(|v| v.is_finite()) {
        return None;
    }
    let svd = sigma.try_svd(true, true, f64::EPSILON, 1000)?;
    let (u, v_t) = (svd.u?, svd.v_t?);
    let d = svd.singular_values;
    // Rank below 2 (collinear or coincident points) leaves the rotation undetermined.
    if d[1].is_nan() || d[1] <= 1e-12 * d[0].max(f64::MIN_POSITIVE) {
        return None;
    }
    let mut s = Vector3::new(1.0, 1.0, 1.0);
    if u.determinant() * v_t.determinant() < 0.0 {
        s.z = -1.0;
    }
    let rotation = u * Matrix3::from_diagonal(&s) * v_t;
    let scale = d.dot(&s) / var_x;
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    Some(Sim3 {
        scale,
        rotation,
        translation: mu_y - scale * (rotation * mu_x),
    })
}

/// Robust similarity `dst ≈ c·R·src + t`: a weighted Umeyama fit with the prior weights, then
/// iteratively reweighted least squares under a Huber loss, whose threshold is
/// `config.huber_threshold_frac` of the weighted RMS spread of `dst` (so it has `dst`'s units
/// whatever the chunk's arbitrary scale). A correspondence with residual `r` above the
/// threshold `δ` gets weight `prior · δ / r`.
///
/// ```
/// use atoll::method::reconstruct::{fit_sim3_huber, MergeConfig};
/// use nalgebra::Vector3;
/// let src: Vec<_> = (0..50)
///     .map(|i| Vector3::new(i as f64 % 7.0, (i * 3) as f64 % 11.0, (i * 5) as f64 % 13.0))
///     .collect();
/// let mut dst: Vec<_> = src.iter().map(|p| p * 0.5).collect(); // any units
/// dst[7] += Vector3::new(40.0, 0.0, 0.0); // one gross outlier
/// let fit = fit_sim3_huber(&src, &dst, &vec![1.0; 50], &MergeConfig::default()).unwrap();
/// assert!((fit.sim3.scale - 0.5).abs() < 1e-3);
/// ```
pub fn fit_sim3_huber(
    src: &[Vector3<f64>],
    dst: &[Vector3<f64>],
    prior: &[f64],
    config: &MergeConfig,
) -> Result<FitReport, MergeError> {
    config.validate()?;
    let n = src.len().min(dst.len()).min(prior.len());
    let (src, dst, prior) = (&src[..n], &dst[..n], &prior[..n]);
    let correspondences = prior.iter().filter(|w| **w > 0.0 && w.is_finite()).count();
    if correspondences < 3 {
        return Err(MergeError::TooFewCorrespondences {
            found: correspondences,
        });
    }
    let mut sim = weighted_umeyama(src, dst, prior).ok_or(MergeError::Degenerate)?;
    let scene_scale = weighted_spread(dst, prior);
    let delta = config.huber_threshold_frac * scene_scale;
    let mut weights = prior.to_vec();
    let mut iterations = 0;
    for _ in 0..config.irls_iterations {
        for ((w, &p), (x, y)) in weights.iter_mut().zip(prior).zip(src.iter().zip(dst)) {
            let r = (sim.apply(x) - y).norm();
            *w = if r <= delta { p } else { p * delta / r };
        }
        let Some(next) = weighted_umeyama(src, dst, &weights) else {
            break;
        };
        iterations += 1;
        let change = (next.apply(&Vector3::zeros()) - sim.apply(&Vector3::zeros())).norm()
            + scene_scale * ((next.scale / sim.scale).ln().abs())
            + scene_scale * (next.rotation - sim.rotation).norm();
        sim = next;
        if change <= config.convergence_frac * scene_scale {
            break;
        }
    }
    let mut residuals: Vec<f64> = Vec::with_capacity(correspondences);
    let (mut inlier_w, mut total_w) = (0.0, 0.0);
    for ((x, y), &p) in src.iter().zip(dst).zip(prior) {
        if p > 0.0 && p.is_finite() {
            let r = (sim.apply(x) - y).norm();
            residuals.push(r);
            total_w += p;
            if r <= delta {
                inlier_w += p;
            }
        }
    }
    residuals.sort_by(f64::total_cmp);
    Ok(FitReport {
        sim3: sim,
        correspondences,
        iterations,
        huber_threshold: delta,
        inlier_fraction: if total_w > 0.0 {
            inlier_w / total_w
        } else {
            0.0
        },
        median_residual: residuals.get(residuals.len() / 2).copied().unwrap_or(0.0),
        scene_scale,
    })
}

/// Weighted RMS distance of `points` from their weighted mean.
fn weighted_spread(points: &[Vector3<f64>], weights: &[f64]) -> f64 {
    let mut total = 0.0;
    let mut mean = Vector3::zeros();
    for (p, &w) in points.iter().zip(weights) {
        if w > 0.0 && w.is_finite() {
            total += w;
            mean += w * p;
        }
    }
    if total <= 0.0 {
        return 0.0;
    }
    mean /= total;
    let var: f64 = points
        .iter()
        .zip(weights)
        .filter(|(_, w)| **w > 0.0 && w.is_finite())
        .map(|(p, &w)| w * (p - mean).norm_squared())
        .sum::<f64>()
        / total;
    var.sqrt()
}
