//! Exact medians of heights in groups, without holding the heights: two counting passes over the
//! values' bit patterns (the upper sixteen bits, then the lower sixteen within the bin that holds
//! the median). The sea surface's median over 90 M open-water points of a 100 M-point cloud held
//! every height twice (per sector and concatenated, 720 MB); this holds two histograms (5 MB).
//!
//! "Median" is the element of rank `n / 2` in `f32::total_cmp` order (the upper middle value for
//! an even count), the value `select_nth_unstable_by(n / 2, f32::total_cmp)` returns, bit for bit.

use rayon::prelude::*;

/// Values per parallel chunk.
const CHUNK: usize = 1 << 20;

/// Bins of one pass (sixteen bits).
const BINS: usize = 1 << 16;

/// One group's median and count.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct GroupMedian {
    /// Values in the group.
    pub count: usize,
    /// Their median (`None` when the group is empty).
    pub median: Option<f32>,
}

/// The medians of `value(i)` over the `i` whose `group[i]` is `g`, for each `g < groups`, and
/// over all of them together (the last entry); `group[i] >= groups` leaves `i` out. Values must
/// be finite (callers filter the rest out by their group).
pub(crate) fn grouped_medians(
    group: &[u8],
    groups: usize,
    value: impl Fn(usize) -> f32 + Sync,
) -> Vec<GroupMedian> {
    let targets = groups + 1;
    let keys = |lo: usize, hi: usize, f: &mut dyn FnMut(usize, u32)| {
        for (i, &g) in group[lo..hi].iter().enumerate() {
            if usize::from(g) < groups {
                f(usize::from(g), key(value(lo + i)));
            }
        }
    };
    // Pass 1: counts of the upper sixteen bits, per group and over all.
    let upper = histogram(group.len(), targets, |lo, hi, h| {
        keys(lo, hi, &mut |g, k| {
            let b = (k >> 16) as usize;
            h[g * BINS + b] += 1;
            h[groups * BINS + b] += 1;
        });
    });
    // The bin holding each target's median and the median's rank inside it.
    let chosen: Vec<Option<(usize, u64, u64)>> = (0..targets)
        .map(|t| {
            let h = &upper[t * BINS..(t + 1) * BINS];
            let n: u64 = h.iter().sum();
            (n > 0).then(|| {
                let (bin, below) = rank_bin(h, n / 2);
                (bin, n / 2 - below, n)
            })
        })
        .collect();
    let bin_of = |t: usize| chosen[t].map_or(usize::MAX, |c| c.0);
    // Pass 2: counts of the lower sixteen bits of the values in each target's chosen bin.
    let lower = histogram(group.len(), targets, |lo, hi, h| {
        keys(lo, hi, &mut |g, k| {
            let (b, low) = ((k >> 16) as usize, (k & 0xFFFF) as usize);
            if b == bin_of(g) {
                h[g * BINS + low] += 1;
            }
            if b == bin_of(groups) {
                h[groups * BINS + low] += 1;
            }
        });
    });
    chosen
        .iter()
        .enumerate()
        .map(|(t, c)| match *c {
            None => GroupMedian {
                count: 0,
                median: None,
            },
            Some((bin, rank, n)) => {
                let (low, _) = rank_bin(&lower[t * BINS..(t + 1) * BINS], rank);
                GroupMedian {
                    count: n as usize,
                    median: Some(unkey(((bin as u32) << 16) | low as u32)),
                }
            }
        })
        .collect()
}

/// `targets` histograms of [`BINS`] bins filled by `fill(lo, hi, bins)` over chunks of
/// `0..len` in parallel, summed.
fn histogram(
    len: usize,
    targets: usize,
    fill: impl Fn(usize, usize, &mut [u64]) + Sync,
) -> Vec<u64> {
    (0..len.div_ceil(CHUNK))
        .into_par_iter()
        .fold(
            || vec![0u64; targets * BINS],
            |mut h, c| {
                fill(c * CHUNK, ((c + 1) * CHUNK).min(len), &mut h);
                h
            },
        )
        .reduce(
            || vec![0u64; targets * BINS],
            |mut a, b| {
                for (x, y) in a.iter_mut().zip(b) {
                    *x += y;
                }
                a
            },
        )
}

/// The bin holding the element of rank `rank` (0-based) and the count of the bins below it.
fn rank_bin(h: &[u64], rank: u64) -> (usize, u64) {
    let mut below = 0;
    for (b, &c) in h.iter().enumerate() {
        if below + c > rank {
            return (b, below);
        }
        below += c;
    }
    unreachable!("rank {rank} is below the histogram's total")
}

/// The bit pattern of `v` as an unsigned key in `f32::total_cmp` order.
fn key(v: f32) -> u32 {
    let b = v.to_bits();
    if b >> 31 == 1 {
        !b
    } else {
        b | 0x8000_0000
    }
}

/// The value of a [`key`].
fn unkey(k: u32) -> f32 {
    if k >> 31 == 1 {
        f32::from_bits(k & 0x7FFF_FFFF)
    } else {
        f32::from_bits(!k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn select_median(v: &mut [f32]) -> f32 {
        let mid = v.len() / 2;
        *v.select_nth_unstable_by(mid, f32::total_cmp).1
    }

    /// Against `select_nth_unstable_by` per group and over all, bit for bit, on seeded values
    /// with negatives, both zeros, duplicates, one dominant bin and groups left out or empty.
    #[test]
    fn matches_selection_bit_for_bit() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
        for (n, groups) in [(0usize, 3usize), (1, 1), (7, 2), (5000, 8), (2_500_000, 8)] {
            let values: Vec<f32> = (0..n)
                .map(|i| match i % 5 {
                    0 => rng.gen_range(-40.0..40.0),
                    1 => -31.25 + rng.gen_range(-0.01..0.01f32),
                    2 => [0.0, -0.0, 1e-30, -1e-30][rng.gen_range(0..4)],
                    3 => f32::from(rng.gen_range(-3i16..3)),
                    _ => rng.gen_range(-1e6..1e6),
                })
                .collect();
            // Group `groups - 1` stays empty; `groups` and above are left out.
            let group: Vec<u8> = (0..n)
                .map(|_| {
                    let g = rng.gen_range(0..groups + 2) as u8;
                    if usize::from(g) == groups - 1 {
                        0
                    } else {
                        g
                    }
                })
                .collect();
            let got = grouped_medians(&group, groups, |i| values[i]);
            assert_eq!(got.len(), groups + 1);
            for (t, g) in got.iter().enumerate() {
                let mut v: Vec<f32> = (0..n)
                    .filter(|&i| {
                        let g = usize::from(group[i]);
                        g < groups && (t == groups || g == t)
                    })
                    .map(|i| values[i])
                    .collect();
                let want = (!v.is_empty()).then(|| select_median(&mut v));
                assert_eq!(g.count, v.len(), "n {n}, target {t}");
                assert_eq!(
                    g.median.map(f32::to_bits),
                    want.map(f32::to_bits),
                    "n {n}, target {t}"
                );
            }
        }
    }

    #[test]
    fn keys_keep_the_total_order() {
        let v = [f32::NEG_INFINITY, -2.5, -0.0, 0.0, 1e-40, 3.0, f32::MAX];
        for w in v.windows(2) {
            assert!(key(w[0]) < key(w[1]), "{} {}", w[0], w[1]);
        }
        for x in v {
            assert_eq!(unkey(key(x)).to_bits(), x.to_bits());
        }
    }
}
