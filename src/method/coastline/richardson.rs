//! Richardson divider lengths and the fractal dimension of a coastline.
//!
//! A divider of opening `r` walks each closed ring from its first vertex: the next point is the
//! first point further along the ring at straight distance `r` from the current one (an
//! intersection of the circle with the ring). When the ring's end is reached, the straight
//! remainder back to the start is added: `L(r) = n·r + remainder`. Lengths of several rings add.
//! A ring that no step of `r` fits (smaller than the ruler) contributes nothing at that ruler.
//!
//! For a fractal coastline `L(r) ∝ r^(1−D)`: [`fractal_dimension`] fits the least-squares line
//! of `ln L` on `ln r` over the rulers that made at least [`MIN_FIT_STEPS`] steps, and returns
//! `D = 1 − slope` (1 for smooth curves, log 4 / log 3 ≈ 1.26 for the Koch curve).

use super::CoastlineError;
use geo::LineString;
use serde::{Deserialize, Serialize};

/// Fewest divider steps (over all rings) for a ruler to enter the fractal fit.
pub const MIN_FIT_STEPS: usize = 10;

/// Most steps one ring walk may make (bounds the work for absurdly small rulers).
const MAX_STEPS: usize = 100_000_000;

/// A coastline length at one ruler.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RulerLength {
    /// Divider opening, metres.
    pub ruler_m: f64,
    /// `n · ruler + remainder`, summed over rings, metres.
    pub length_m: f64,
    /// Whole divider steps `n`, summed over rings.
    pub steps: usize,
}

/// Divider steps and length of one closed ring (coordinates in metres) at `ruler_m` (> 0).
///
/// ```
/// use atoll::method::coastline::divider_length;
/// use geo::line_string;
/// // A 10 m square (ENU metres): a 2 m divider walks it exactly.
/// let sq = line_string![(x: 0.0, y: 0.0), (x: 10.0, y: 0.0), (x: 10.0, y: 10.0), (x: 0.0, y: 10.0), (x: 0.0, y: 0.0)];
/// let (steps, len) = divider_length(&sq, 2.0);
/// assert_eq!(steps, 20);
/// assert!((len - 40.0).abs() < 1e-9);
/// ```
pub fn divider_length(ring: &LineString<f64>, ruler_m: f64) -> (usize, f64) {
    let pts: Vec<[f64; 2]> = ring.0.iter().map(|c| [c.x, c.y]).collect();
    if pts.len() < 2 || !(ruler_m > 0.0 && ruler_m.is_finite()) {
        return (0, 0.0);
    }
    let r2 = ruler_m * ruler_m;
    let mut p = pts[0];
    let (mut k, mut t) = (0usize, 0.0f64);
    let mut steps = 0usize;
    // Whether `p` lies on segment `k` (else it lies before it, within the ruler).
    let mut on_segment = true;
    while k + 1 < pts.len() && steps < MAX_STEPS {
        let a = pts[k];
        let b = pts[k + 1];
        let d = [b[0] - a[0], b[1] - a[1]];
        let f = [a[0] - p[0], a[1] - p[1]];
        let qa = d[0] * d[0] + d[1] * d[1];
        let qb = 2.0 * (f[0] * d[0] + f[1] * d[1]);
        let qc = f[0] * f[0] + f[1] * f[1] - r2;
        if !on_segment && qc >= 0.0 {
            // The previous segment ended at the ruler up to rounding: step to this vertex.
            p = a;
            t = 0.0;
            steps += 1;
            on_segment = true;
            continue;
        }
        let disc = qb * qb - 4.0 * qa * qc;
        if qa > 0.0 && disc >= 0.0 {
            let s2 = (-qb + disc.sqrt()) / (2.0 * qa);
            if s2 > t && s2 <= 1.0 {
                p = [a[0] + s2 * d[0], a[1] + s2 * d[1]];
                t = s2;
                steps += 1;
                on_segment = true;
                continue;
            }
        }
        k += 1;
        t = 0.0;
        on_segment = false;
    }
    let end = pts[pts.len() - 1];
    let remainder = (end[0] - p[0]).hypot(end[1] - p[1]);
    let length = if steps == 0 {
        0.0
    } else {
        steps as f64 * ruler_m + remainder
    };
    (steps, length)
}

/// Divider lengths of all `rings` (closed, metres) at each ruler (metres, in the given order).
///
/// ```
/// use atoll::method::coastline::richardson;
/// use geo::line_string;
/// let sq = line_string![(x: 0.0, y: 0.0), (x: 10.0, y: 0.0), (x: 10.0, y: 10.0), (x: 0.0, y: 10.0), (x: 0.0, y: 0.0)];
/// let l = richardson([&sq], &[1.0, 5.0]).unwrap();
/// assert!((l[0].length_m - 40.0).abs() < 1e-9 && (l[1].length_m - 40.0).abs() < 1e-9);
/// ```
pub fn richardson<'a>(
    rings: impl IntoIterator<Item = &'a LineString<f64>>,
    rulers_m: &[f64],
) -> Result<Vec<RulerLength>, CoastlineError> {
    if let Some(&r) = rulers_m.iter().find(|r| !(r.is_finite() && **r > 0.0)) {
        return Err(CoastlineError::BadConfig {
            name: "rulers_m",
            value: r,
            hint: "every ruler must be positive and finite",
        });
    }
    let rings: Vec<&LineString<f64>> = rings.into_iter().collect();
    Ok(rulers_m
        .iter()
        .map(|&ruler_m| {
            let (steps, length_m) = rings
                .iter()
                .map(|r| divider_length(r, ruler_m))
                .fold((0, 0.0), |(n, l), (dn, dl)| (n + dn, l + dl));
            RulerLength {
                ruler_m,
                length_m,
                steps,
            }
        })
        .collect())
}

/// Fractal dimension `D = 1 − slope` of `ln L` against `ln r` (least squares) over the rulers
/// with at least [`MIN_FIT_STEPS`] steps; `None` with fewer than two distinct such rulers.
///
/// ```
/// use atoll::method::coastline::{fractal_dimension, RulerLength};
/// let l = |r: f64| RulerLength { ruler_m: r, length_m: 1000.0 * r.powf(-0.25), steps: 100 };
/// let d = fractal_dimension(&[l(1.0), l(2.0), l(4.0)]).unwrap();
/// assert!((d - 1.25).abs() < 1e-12);
/// ```
pub fn fractal_dimension(lengths: &[RulerLength]) -> Option<f64> {
    let pts: Vec<(f64, f64)> = lengths
        .iter()
        .filter(|l| l.steps >= MIN_FIT_STEPS && l.length_m > 0.0 && l.ruler_m > 0.0)
        .map(|l| (l.ruler_m.ln(), l.length_m.ln()))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let d = 1.0 - sxy / sxx;
    d.is_finite().then_some(d)
}
