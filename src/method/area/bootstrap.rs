//! Poisson bootstrap on cell counts: fast Poisson draws and percentile intervals.
//!
//! Weighting every point by an independent Poisson(1) draw is the Poisson bootstrap; the weights
//! of the `n` points of a cell sum to a Poisson(`n`) draw, so resampling cell counts is the same
//! bootstrap at a cost per cell instead of per point.

use rand::Rng;
use rand_distr::{Distribution, Poisson};

/// Counts up to this use a cumulative table (exact inversion); larger ones `rand_distr`.
const TABLE_MAX_MEAN: usize = 256;

/// Draws Poisson(`n`) for integer means `n`.
#[derive(Debug, Clone)]
pub(super) struct PoissonCounts {
    /// `cdf[n][k] = P(X ≤ k)` for `X ~ Poisson(n)`, up to where the tail is below 1e-16.
    cdf: Vec<Vec<f64>>,
    /// `guide[n][j]`: the first `k` with `cdf[n][k] > j / cdf[n].len()`, where the inversion's
    /// search starts (a guide table: a step or two instead of a binary search, the same draw).
    guide: Vec<Vec<u32>>,
}

impl PoissonCounts {
    /// Tables for means `0..=max_mean.min(TABLE_MAX_MEAN)`.
    pub fn new(max_mean: u32) -> PoissonCounts {
        let top = (max_mean as usize).min(TABLE_MAX_MEAN);
        let cdf = (0..=top)
            .map(|n| {
                let mean = n as f64;
                let mut pmf = (-mean).exp();
                let mut acc = pmf;
                let mut table = vec![acc];
                let mut k = 0.0;
                while 1.0 - acc > 1e-16 && (k < mean || pmf > 1e-300) {
                    k += 1.0;
                    pmf *= mean / k;
                    acc += pmf;
                    table.push(acc);
                }
                table
            })
            .collect::<Vec<_>>();
        let guide = cdf
            .iter()
            .map(|table| {
                let len = table.len() as f64;
                (0..table.len())
                    .map(|j| table.partition_point(|&c| c <= j as f64 / len) as u32)
                    .collect()
            })
            .collect();
        PoissonCounts { cdf, guide }
    }

    /// One Poisson(`n`) draw (inlined: it runs once a cell and replicate).
    #[inline]
    pub fn sample<R: Rng>(&self, n: u32, rng: &mut R) -> u32 {
        if n == 0 {
            return 0;
        }
        match self.cdf.get(n as usize) {
            Some(table) => {
                let u: f64 = rng.gen();
                (inverse(table, &self.guide[n as usize], u) as u32).min(table.len() as u32 - 1)
            }
            None => match Poisson::new(f64::from(n)) {
                Ok(d) => d.sample(rng).min(f64::from(u32::MAX)) as u32,
                Err(_) => n,
            },
        }
    }
}

/// The first `k` with `table[k] > u` (`table.len()` when none), as `partition_point` finds it,
/// starting from the guide entry of `u`'s slice of `[0, 1)`.
#[inline]
fn inverse(table: &[f64], guide: &[u32], u: f64) -> usize {
    let j = ((u * table.len() as f64) as usize).min(guide.len() - 1);
    let mut k = guide[j] as usize;
    // `u * len` may round up into the next slice, whose guide can be one step too far.
    while k > 0 && table[k - 1] > u {
        k -= 1;
    }
    while k < table.len() && table[k] <= u {
        k += 1;
    }
    k
}

/// The central percentile interval at `confidence` of `values` (sorted in place), moved so that
/// the replicates' median sits on `estimate`: `[estimate − (median − q_lo), estimate + (q_hi −
/// median)]`, with linear interpolation between order statistics. `None` for no values.
///
/// Why moved: resampling counts that are already noisy shifts the replicates of the robust area
/// slightly (measured: up by about a third of the interval's half-width near coasts under density
/// gradients) while the estimator itself is unbiased there, so the bootstrap is used for the
/// spread and shape of the error only.
pub(super) fn centred_percentile_interval(
    values: &mut [f64],
    confidence: f64,
    estimate: f64,
) -> Option<[f64; 2]> {
    if values.is_empty() {
        return None;
    }
    values.sort_unstable_by(f64::total_cmp);
    let tail = (1.0 - confidence) / 2.0;
    let at = |q: f64| {
        let h = q * (values.len() - 1) as f64;
        let lo = h.floor() as usize;
        let hi = (lo + 1).min(values.len() - 1);
        values[lo] + (h - lo as f64) * (values[hi] - values[lo])
    };
    let median = at(0.5);
    Some([
        estimate - (median - at(tail)),
        estimate + (at(1.0 - tail) - median),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn draws_have_poisson_mean_and_variance() {
        let table = PoissonCounts::new(300);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for n in [1u32, 3, 20, 100, 256, 300] {
            let draws: Vec<f64> = (0..40_000)
                .map(|_| f64::from(table.sample(n, &mut rng)))
                .collect();
            let mean = draws.iter().sum::<f64>() / draws.len() as f64;
            let var = draws.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / draws.len() as f64;
            let nf = f64::from(n);
            // Standard error of the mean is sqrt(n / 40000); allow 5 of them.
            assert!(
                (mean - nf).abs() < 5.0 * (nf / 40_000.0).sqrt(),
                "n={n}: mean {mean}"
            );
            assert!((var / nf - 1.0).abs() < 0.05, "n={n}: variance {var}");
        }
        assert_eq!(table.sample(0, &mut rng), 0);
    }

    #[test]
    fn guided_inversion_finds_what_a_binary_search_finds() {
        let table = PoissonCounts::new(256);
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        for (cdf, guide) in table.cdf.iter().zip(&table.guide) {
            let len = cdf.len() as f64;
            // Random draws, every table value and its neighbours, the slices' edges, 0 and 1⁻.
            let mut us: Vec<f64> = (0..2000).map(|_| rng.gen()).collect();
            // Neighbouring doubles of a positive value (f64::next_up is newer than our MSRV).
            let around = |v: f64| {
                let b = v.to_bits();
                [
                    v,
                    f64::from_bits(b.saturating_sub(1)),
                    f64::from_bits(b + 1),
                ]
            };
            for &c in cdf {
                us.extend(around(c));
            }
            us.extend((0..cdf.len()).flat_map(|j| around(j as f64 / len)));
            us.extend([0.0, f64::from_bits(1.0f64.to_bits() - 1)]);
            for u in us.into_iter().filter(|u| (0.0..1.0).contains(u)) {
                assert_eq!(
                    inverse(cdf, guide, u),
                    cdf.partition_point(|&c| c <= u),
                    "u {u}"
                );
            }
        }
    }

    #[test]
    fn zero_probability_matches_exp_minus_n() {
        let table = PoissonCounts::new(2);
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let zeros = (0..100_000)
            .filter(|_| table.sample(1, &mut rng) == 0)
            .count();
        let p = zeros as f64 / 100_000.0;
        assert!((p - (-1f64).exp()).abs() < 0.006, "{p}");
    }

    #[test]
    fn percentiles_interpolate_order_statistics_around_the_estimate() {
        let mut v: Vec<f64> = (0..=100).rev().map(f64::from).collect();
        let [lo, hi] = centred_percentile_interval(&mut v, 0.9, 50.0).unwrap();
        assert!(
            (lo - 5.0).abs() < 1e-9 && (hi - 95.0).abs() < 1e-9,
            "{lo} {hi}"
        );
        // Skewed replicates keep their shape around a different estimate.
        let mut w = vec![4.0, 1.0, 2.0];
        assert_eq!(
            centred_percentile_interval(&mut w, 0.5, 10.0),
            Some([9.5, 11.0])
        );
        assert_eq!(centred_percentile_interval(&mut [], 0.9, 1.0), None);
    }
}
