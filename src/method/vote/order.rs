//! A locality-preserving order of the cloud for voting.
//!
//! Reconstructions list points frame by frame in pixel order, so the same ground comes back
//! once per source frame and consecutive rows are a whole image row apart. Voting walks the
//! points and touches, per point, a z-buffer cell and a mask pixel at its projection: in that
//! order the z-buffers' working set outgrows the L2 cache. Sorted along a Z-order (Morton)
//! curve of their ENU x and y, points that are near in space are near in the list, so their
//! projections are near in every frame and the cells stay cached. Measured on a 10 M-point,
//! full-HD scene: docs/performance.md.

use rayon::prelude::*;

/// Bits of each axis in the Z-order code: a 2048 × 2048 grid over the bounding box (1.5 m
/// cells on a 3 km scene), fine enough that a cell's points project close together.
const AXIS_BITS: u32 = 11;

/// Clouds smaller than this are voted in their own order: sorting would cost more than it saves.
const SORT_MIN_POINTS: usize = 1 << 16;

/// The order to vote `points` in: [`spatial_order`] when `spatial` and the cloud is large
/// enough to gain from it, otherwise `None` (the cloud's own order).
pub(crate) fn vote_order(points: &[[f32; 3]], spatial: bool) -> Option<Vec<u32>> {
    if spatial && points.len() >= SORT_MIN_POINTS {
        spatial_order(points)
    } else {
        None
    }
}

/// The indices of `points` (ENU metres) sorted along a Z-order curve of their x and y on a
/// 2¹¹ × 2¹¹ grid over their bounding box (ties in cloud order; a non-finite coordinate counts
/// as the box's low edge). `None` when the cloud has more than `u32::MAX` points.
pub(crate) fn spatial_order(points: &[[f32; 3]]) -> Option<Vec<u32>> {
    u32::try_from(points.len()).ok()?;
    let finite = |v: f32| if v.is_finite() { Some(v) } else { None };
    let (lo, hi) = points
        .par_iter()
        .fold(
            || ([f32::INFINITY; 2], [f32::NEG_INFINITY; 2]),
            |(mut lo, mut hi), p| {
                for k in 0..2 {
                    if let Some(v) = finite(p[k]) {
                        lo[k] = lo[k].min(v);
                        hi[k] = hi[k].max(v);
                    }
                }
                (lo, hi)
            },
        )
        .reduce(
            || ([f32::INFINITY; 2], [f32::NEG_INFINITY; 2]),
            |a, b| {
                (
                    [a.0[0].min(b.0[0]), a.0[1].min(b.0[1])],
                    [a.1[0].max(b.1[0]), a.1[1].max(b.1[1])],
                )
            },
        );
    let scale = |k: usize| {
        let span = f64::from(hi[k]) - f64::from(lo[k]);
        if span > 0.0 {
            f64::from((1u32 << AXIS_BITS) - 1) / span
        } else {
            0.0
        }
    };
    let (sx, sy) = (scale(0), scale(1));
    let cell = |v: f32, lo: f32, s: f64| -> u32 {
        // Saturating casts: NaN and values off the box land on an edge.
        ((f64::from(v) - f64::from(lo)) * s).clamp(0.0, f64::from((1u32 << AXIS_BITS) - 1)) as u32
    };
    let keys: Vec<u64> = points
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            let code = interleave(cell(p[0], lo[0], sx)) | (interleave(cell(p[1], lo[1], sy)) << 1);
            (u64::from(code) << 32) | i as u64
        })
        .collect();
    let sorted = radix_sort_by_code(keys);
    Some(sorted.into_iter().map(|k| k as u32).collect())
}

/// Puts `sorted` back in the cloud's order: afterwards `sorted[order[j]]` is what `sorted[j]`
/// was (`order` as [`spatial_order`] gives it, consumed). Scratch is half a copy, not a whole
/// one: the upper half of the result goes to a buffer; the elements bound for the lower half
/// are packed at the front, stored to their places in the upper half of `sorted`'s own memory
/// and moved down; the buffer is appended. Every pass reads in order and stores independently,
/// so it runs at memory speed (a cycle-following permutation in place, with no scratch at all,
/// waits for one cache miss after another: over 15 times slower on 10 M points).
pub(crate) fn restore_order<T: Copy + Default>(sorted: &mut Vec<T>, mut order: Vec<u32>) {
    let n = sorted.len();
    debug_assert_eq!(order.len(), n);
    let low = n / 2;
    let mut high = vec![T::default(); n - low];
    for (&i, &v) in order.iter().zip(sorted.iter()) {
        if let Some(slot) = (i as usize).checked_sub(low).and_then(|k| high.get_mut(k)) {
            *slot = v;
        }
    }
    let mut kept = 0;
    for j in 0..n {
        let i = order[j];
        if (i as usize) < low {
            sorted[kept] = sorted[j];
            order[kept] = i;
            kept += 1;
        }
    }
    debug_assert_eq!(kept, low);
    // n - low >= low, so the lower half's places in the upper half never overlap its sources.
    for k in 0..low {
        sorted[low + order[k] as usize] = sorted[k];
    }
    sorted.copy_within(low..2 * low, 0);
    sorted.truncate(low);
    sorted.extend_from_slice(&high);
}

/// Stable LSD radix sort of `code << 32 | index` keys by their 2·[`AXIS_BITS`]-bit code, in
/// two passes of one axis width each. Written here because a comparison sort of 10 M keys took
/// 6.5 G instructions (callgrind), a third of the whole run; this takes about 20 a key.
fn radix_sort_by_code(mut keys: Vec<u64>) -> Vec<u64> {
    const BUCKETS: usize = 1 << AXIS_BITS;
    let mut other = vec![0u64; keys.len()];
    for pass in 0..2 {
        let shift = 32 + pass * AXIS_BITS;
        let digit = |k: u64| ((k >> shift) as usize) & (BUCKETS - 1);
        let mut start = vec![0usize; BUCKETS + 1];
        for &k in &keys {
            start[digit(k) + 1] += 1;
        }
        for b in 0..BUCKETS {
            start[b + 1] += start[b];
        }
        for &k in &keys {
            let d = digit(k);
            other[start[d]] = k;
            start[d] += 1;
        }
        std::mem::swap(&mut keys, &mut other);
    }
    keys
}

/// Spreads the low 16 bits of `x` to the even bits of the result.
fn interleave(x: u32) -> u32 {
    let mut x = x & 0xffff;
    x = (x | (x << 8)) & 0x00ff_00ff;
    x = (x | (x << 4)) & 0x0f0f_0f0f;
    x = (x | (x << 2)) & 0x3333_3333;
    (x | (x << 1)) & 0x5555_5555
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radix_sort_matches_a_stable_sort() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let keys: Vec<u64> = (0..10_000u64)
            .map(|i| (u64::from(rng.gen_range(0u32..1 << (2 * AXIS_BITS))) << 32) | i)
            .collect();
        let mut expected = keys.clone();
        expected.sort_by_key(|k| k >> 32); // stable: ties keep index order
        assert_eq!(radix_sort_by_code(keys), expected);
    }

    #[test]
    fn restores_the_clouds_order() {
        use rand::seq::SliceRandom;
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        for n in [0usize, 1, 2, 3, 64, 65, 1001] {
            let mut order: Vec<u32> = (0..n as u32).collect();
            order.shuffle(&mut rng);
            let own: Vec<[f32; 3]> = (0..n).map(|i| [i as f32, -(i as f32), 0.5]).collect();
            let mut sorted: Vec<[f32; 3]> = order.iter().map(|&i| own[i as usize]).collect();
            restore_order(&mut sorted, order);
            assert_eq!(sorted, own, "{n} points");
        }
    }

    #[test]
    fn interleaves_bits() {
        assert_eq!(interleave(0b1011), 0b100_0101);
        assert_eq!(interleave(0xffff), 0x5555_5555);
    }

    #[test]
    fn orders_a_permutation_along_z() {
        // A 4 × 4 grid listed row by row comes out in Z order, and every index once.
        let points: Vec<[f32; 3]> = (0..16)
            .map(|i| [(i % 4) as f32, (i / 4) as f32, 0.0])
            .collect();
        let order = spatial_order(&points).unwrap();
        assert_eq!(&order[..4], &[0, 1, 4, 5]);
        let mut seen = order.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..16).collect::<Vec<u32>>());
        // Degenerate and non-finite clouds still give a permutation.
        let odd = [[f32::NAN, 1.0, 0.0], [2.0, 2.0, 0.0], [2.0, 2.0, 5.0]];
        let mut o = spatial_order(&odd).unwrap();
        o.sort_unstable();
        assert_eq!(o, vec![0, 1, 2]);
    }
}
