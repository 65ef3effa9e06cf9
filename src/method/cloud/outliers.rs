//! Statistical outlier removal: floaters and isolated points, found by how far each point is from
//! its nearest neighbours compared with every other point.
//!
//! For each point, the mean 3-D distance to its `neighbours` nearest points (through the cell
//! grid of [`crate::method::cloud::cell_grid`], the same distances as the static k-d tree of
//! [`crate::method::cloud::kdtree`]); a point is an outlier when that mean exceeds the median
//! over all points by more than `max_deviations` robust standard deviations (1.4826 × the median
//! absolute deviation), and is also more than `min_ratio` times the median (by default 6
//! deviations and 3 times: a point must sit where the cloud is about ten times sparser than
//! usual). The median and MAD, unlike
//! the mean and standard deviation of PCL's filter, are not inflated by the floaters themselves
//! (one point 280 m up would otherwise raise the threshold for all). Points with a non-finite
//! coordinate are outliers too.
//!
//! Pure computation: any units, any frame (atoll passes local ENU metres); distances are in the
//! points' units.

use crate::method::cloud::cell_grid::for_each_k_nearest_3d;

/// Tuning of [`find_outliers`].
#[derive(Debug, Clone, PartialEq)]
pub struct OutlierConfig {
    /// Nearest neighbours each point's mean distance is taken over (at least 1).
    pub neighbours: usize,
    /// Robust standard deviations (1.4826 × MAD) above the median mean distance beyond which a
    /// point is an outlier.
    pub max_deviations: f64,
    /// Never an outlier within this multiple of the median mean distance (guards regular grids,
    /// whose MAD is near zero).
    pub min_ratio: f64,
}

impl Default for OutlierConfig {
    fn default() -> Self {
        OutlierConfig {
            neighbours: 8,
            max_deviations: 6.0,
            min_ratio: 3.0,
        }
    }
}

/// What [`find_outliers`] found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutlierStats {
    /// Points examined.
    pub points: usize,
    /// Outliers among them.
    pub removed: usize,
    /// Median over all points of the mean distance to the nearest neighbours, point units.
    pub median_distance: f64,
    /// Mean neighbour distance above which a point is an outlier, point units (infinite when
    /// too few points to judge).
    pub threshold: f64,
}

/// Flags the outliers of `points` (`true` = keep) and counts them. Fewer than `neighbours + 1`
/// points are all kept.
///
/// ```
/// use atoll::method::cloud::outliers::{find_outliers, OutlierConfig};
/// // A 20 × 20 grid of points 0.5 m apart (ENU metres) and one floater 100 m up.
/// let mut pts: Vec<[f32; 3]> = (0..400).map(|i| [(i % 20) as f32 * 0.5, (i / 20) as f32 * 0.5, 2.0]).collect();
/// pts.push([5.0, 5.0, 100.0]);
/// let (keep, stats) = find_outliers(&pts, &OutlierConfig::default());
/// assert_eq!(stats.removed, 1);
/// assert!(!keep[400] && keep[..400].iter().all(|k| *k));
/// ```
pub fn find_outliers(points: &[[f32; 3]], cfg: &OutlierConfig) -> (Vec<bool>, OutlierStats) {
    let k = cfg.neighbours.max(1);
    let finite: Vec<bool> = points
        .iter()
        .map(|p| p.iter().all(|v| v.is_finite()))
        .collect();
    let good: Vec<[f32; 3]> = points
        .iter()
        .zip(&finite)
        .filter(|(_, f)| **f)
        .map(|(p, _)| *p)
        .collect();
    if good.len() <= k {
        let removed = points.len() - good.len();
        let stats = OutlierStats {
            points: points.len(),
            removed,
            median_distance: f64::NAN,
            threshold: f64::INFINITY,
        };
        return (finite, stats);
    }
    let mean_distance: Vec<f64> = for_each_k_nearest_3d(&good, k + 1, |d2| {
        // d2[0] is the point itself (or an identical twin).
        let sum: f64 = d2.iter().skip(1).map(|&d| f64::from(d).sqrt()).sum();
        sum / k as f64
    });
    drop(good);
    let median_distance = median(&mut mean_distance.clone());
    let mad = median(
        &mut mean_distance
            .iter()
            .map(|d| (d - median_distance).abs())
            .collect::<Vec<_>>(),
    );
    let threshold =
        (median_distance + cfg.max_deviations * 1.4826 * mad).max(cfg.min_ratio * median_distance);
    let mut distances = mean_distance.into_iter();
    let keep: Vec<bool> = finite
        .iter()
        .map(|&f| f && distances.next().is_some_and(|d| d <= threshold))
        .collect();
    let stats = OutlierStats {
        points: points.len(),
        removed: keep.iter().filter(|k| !**k).count(),
        median_distance,
        threshold,
    };
    (keep, stats)
}

/// Median of a non-empty slice (the upper middle value for an even count); reorders it.
fn median(v: &mut [f64]) -> f64 {
    let mid = v.len() / 2;
    *v.select_nth_unstable_by(mid, f64::total_cmp).1
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// A noisy, uneven terrain of `n` points on 100 × 60 m, plus floaters in the air above it.
    fn terrain_with_floaters(n: usize, floaters: usize, seed: u64) -> Vec<[f32; 3]> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut pts: Vec<[f32; 3]> = Vec::with_capacity(n + floaters);
        while pts.len() < n {
            let (x, y) = (rng.gen_range(0.0..100.0f32), rng.gen_range(0.0..60.0f32));
            // Four times denser in the east than in the west, a hill, 5 cm noise.
            if rng.gen_range(0.0..1.0f32) > 0.25 + 0.75 * x / 100.0 {
                continue;
            }
            let z = 3.0 + 8.0 * (-((x - 50.0).powi(2) + (y - 30.0).powi(2)) / 400.0).exp();
            pts.push([x, y, z + rng.gen_range(-0.05..0.05)]);
        }
        for _ in 0..floaters {
            pts.push([
                rng.gen_range(-50.0..150.0),
                rng.gen_range(-50.0..110.0),
                rng.gen_range(20.0..300.0),
            ]);
        }
        pts
    }

    #[test]
    fn floaters_go_and_terrain_stays() {
        let (n, f) = (20_000, 60);
        let pts = terrain_with_floaters(n, f, 7);
        let (keep, stats) = find_outliers(&pts, &OutlierConfig::default());
        let floaters_kept = keep[n..].iter().filter(|k| **k).count();
        let terrain_lost = keep[..n].iter().filter(|k| !**k).count();
        eprintln!("{stats:?}: {floaters_kept} floaters kept, {terrain_lost} terrain points lost");
        assert_eq!(floaters_kept, 0);
        assert!(
            terrain_lost * 1000 < n,
            "{terrain_lost} of {n} terrain points lost"
        );
        assert_eq!(stats.removed, f + terrain_lost);
    }

    #[test]
    fn brute_force_oracle_on_a_small_cloud() {
        // The tree's neighbours against all pairs.
        let pts = terrain_with_floaters(300, 5, 11);
        let cfg = OutlierConfig {
            neighbours: 4,
            ..OutlierConfig::default()
        };
        let (keep, stats) = find_outliers(&pts, &cfg);
        let mean: Vec<f64> = pts
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let mut d: Vec<f64> = pts
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| *j != i)
                    .map(|(_, q)| {
                        (0..3)
                            .map(|c| f64::from(p[c] - q[c]).powi(2))
                            .sum::<f64>()
                            .sqrt()
                    })
                    .collect();
                d.sort_by(f64::total_cmp);
                d[..4].iter().sum::<f64>() / 4.0
            })
            .collect();
        let med = median(&mut mean.clone());
        assert!((med - stats.median_distance).abs() < 1e-4 * med);
        for (i, m) in mean.iter().enumerate() {
            if (m - stats.threshold).abs() > 1e-4 * stats.threshold {
                assert_eq!(keep[i], *m <= stats.threshold, "point {i}");
            }
        }
    }

    #[test]
    fn few_or_non_finite_points() {
        let (keep, stats) = find_outliers(&[[0.0; 3], [1.0, f32::NAN, 0.0]], &Default::default());
        assert_eq!(keep, vec![true, false]);
        assert_eq!(stats.removed, 1);
        let (keep, stats) = find_outliers(&[], &Default::default());
        assert!(keep.is_empty());
        assert_eq!(stats.removed, 0);
    }
}
