//! Mean horizontal nearest-neighbour spacing, exact, through the cell grid of
//! [`crate::method::cloud::cell_grid`] (the k-d tree of [`crate::method::cloud::kdtree`] where cells are
//! crowded; why: there). Queries run in parallel with rayon; the sum is taken in fixed chunks of
//! the input order so the result does not depend on the thread count.

use crate::method::cloud::cell_grid::nearest_other_sq;
use rayon::prelude::*;

/// Points per summation chunk (fixed, so the floating-point sum is reproducible).
const SUM_CHUNK: usize = 8192;

/// Mean distance from each point to its nearest other point, in the points' units (metres for
/// local ENU coordinates), exact.
///
/// Points are horizontal coordinates `[x, y]` (east, north) in local ENU metres. Duplicate points
/// count: a point with an exact copy has nearest-neighbour distance 0, which pulls the mean down
/// (the published area rule uses the raw mean, so this is deliberate).
///
/// Returns `None` when there are fewer than two points or any coordinate is not finite.
///
/// ```
/// use atoll::method::area::mean_nn_spacing_m;
/// // A 3 × 3 lattice with 2 m spacing: every point's nearest neighbour is 2 m away.
/// let pts: Vec<[f64; 2]> =
///     (0..9).map(|i| [2.0 * f64::from(i % 3), 2.0 * f64::from(i / 3)]).collect();
/// assert!((mean_nn_spacing_m(&pts).unwrap() - 2.0).abs() < 1e-12);
/// assert_eq!(mean_nn_spacing_m(&pts[..1]), None);
/// ```
pub fn mean_nn_spacing_m(points: &[[f64; 2]]) -> Option<f64> {
    if points.len() < 2
        || points
            .iter()
            .any(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        return None;
    }
    let partial: Vec<f64> = nearest_other_sq(points)
        .par_chunks(SUM_CHUNK)
        .map(|chunk| chunk.iter().map(|d2| d2.sqrt()).sum::<f64>())
        .collect();
    let sum: f64 = partial.iter().sum();
    Some(sum / points.len() as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn dist_sq(a: [f64; 2], b: [f64; 2]) -> f64 {
        (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)
    }

    fn brute_force_mean(points: &[[f64; 2]]) -> f64 {
        let sum: f64 = points
            .iter()
            .enumerate()
            .map(|(i, p)| {
                points
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| *j != i)
                    .map(|(_, q)| dist_sq(*p, *q))
                    .fold(f64::INFINITY, f64::min)
                    .sqrt()
            })
            .sum();
        sum / points.len() as f64
    }

    #[test]
    fn matches_brute_force_on_uniform_points() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for n in [2, 3, 13, 100, 2000] {
            let pts: Vec<[f64; 2]> = (0..n)
                .map(|_| [rng.gen_range(-50.0..50.0), rng.gen_range(0.0..20.0)])
                .collect();
            let fast = mean_nn_spacing_m(&pts).unwrap();
            let slow = brute_force_mean(&pts);
            assert!(
                (fast - slow).abs() <= 1e-12 * slow.max(1.0),
                "n={n}: {fast} vs {slow}"
            );
        }
    }

    #[test]
    fn matches_brute_force_on_clustered_points_with_duplicates() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut pts = Vec::new();
        // Tight Gaussian-ish clusters of very different sizes, a thin line, and exact copies.
        for c in 0..6 {
            let centre = [rng.gen_range(0.0..1000.0), rng.gen_range(0.0..1000.0)];
            let radius = 10f64.powi(c - 3);
            for _ in 0..(50 * (c + 1)) {
                pts.push([
                    centre[0] + radius * (rng.gen::<f64>() - rng.gen::<f64>()),
                    centre[1] + radius * (rng.gen::<f64>() - rng.gen::<f64>()),
                ]);
            }
        }
        for k in 0..200 {
            pts.push([500.0, f64::from(k) * 0.37]);
        }
        for k in 0..40 {
            let copy = pts[k * 17];
            pts.push(copy);
        }
        let fast = mean_nn_spacing_m(&pts).unwrap();
        let slow = brute_force_mean(&pts);
        assert!((fast - slow).abs() <= 1e-12 * slow, "{fast} vs {slow}");
    }

    #[test]
    fn duplicates_count_as_zero_and_bad_input_is_none() {
        assert_eq!(mean_nn_spacing_m(&[[1.0, 2.0], [1.0, 2.0]]), Some(0.0));
        // Three points: two copies (distance 0 each) and one 3 m away from them.
        let m = mean_nn_spacing_m(&[[0.0, 0.0], [0.0, 0.0], [3.0, 0.0]]).unwrap();
        assert!((m - 1.0).abs() < 1e-12);
        assert_eq!(mean_nn_spacing_m(&[]), None);
        assert_eq!(mean_nn_spacing_m(&[[0.0, 0.0], [f64::NAN, 1.0]]), None);
        assert_eq!(mean_nn_spacing_m(&[[0.0, 0.0], [f64::INFINITY, 1.0]]), None);
    }

    #[test]
    fn poisson_points_follow_the_half_over_root_density_law() {
        // For a Poisson process of intensity rho the mean NN distance is 0.5 / sqrt(rho).
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let rho = 4.0;
        let side = 100.0;
        let pts: Vec<[f64; 2]> = (0..(rho * side * side) as usize)
            .map(|_| [rng.gen_range(0.0..side), rng.gen_range(0.0..side)])
            .collect();
        let m = mean_nn_spacing_m(&pts).unwrap();
        let expected = 0.5 / f64::sqrt(rho);
        assert!((m / expected - 1.0).abs() < 0.02, "{m} vs {expected}");
    }
}
