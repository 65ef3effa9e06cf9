//! Pass 2 of a frame: visibility and votes of every cached point.
//!
//! After pass 1 each z-buffer cell holds a threshold ([`ZBuffer::make_thresholds`]), so a
//! point's test is: in frame, and its depth bits at most its cell's threshold. The scalar loop
//! is branch-free; on CPUs with AVX2 the same arithmetic runs eight points at a time, with
//! gathers for the cell thresholds and the mask words (the counters of consecutive points are
//! contiguous). Both give the same counts bit for bit: `tests::avx2_matches_scalar` checks it.

use super::culling::{culled, BlockBox, BLOCK};
use super::zbuffer::{Projector, ZBuffer};
use crate::method::mask::Mask;
use std::ops::Range;

/// Cache entry of a point outside the frame (no valid pixel packs to it: columns are < 65 535).
pub(crate) const OUTSIDE: u32 = u32::MAX;

/// One configuration's side of pass 2.
pub(crate) struct Test<'a> {
    /// Z-buffer turned into thresholds.
    pub(crate) zbuf: &'a ZBuffer,
    /// Packed counters `visible | votes << 16`, one per cached point.
    pub(crate) packed: &'a mut [u32],
    pub(crate) visible_n: usize,
    pub(crate) voted_n: usize,
}

/// A mask packed one bit a pixel, row-major, in 32-bit words (the width of an AVX2 gather).
#[derive(Debug, Default, Clone)]
pub(crate) struct BitMask {
    words: Vec<u32>,
    width: u32,
    pixels: u32,
}

impl BitMask {
    /// Packs `mask` (at most 2³² − 1 pixels, checked by the caller through the side limit).
    pub(crate) fn fill_from(&mut self, mask: &Mask) {
        let bits = mask.bits();
        self.width = mask.width();
        self.pixels = u32::try_from(bits.len()).unwrap_or(u32::MAX);
        self.words.clear();
        // Eight flags (bytes of 0 or 1) become eight bits with one multiply: the product
        // gathers byte i's low bit into bit 56 + i.
        self.words.extend(bits.chunks(32).map(|chunk| {
            chunk.chunks(8).enumerate().fold(0u32, |w, (g, eight)| {
                let mut bytes = [0u8; 8];
                for (b, &flag) in bytes.iter_mut().zip(eight) {
                    *b = u8::from(flag);
                }
                let packed = u64::from_le_bytes(bytes).wrapping_mul(0x0102_0408_1020_4080) >> 56;
                w | (packed as u32) << (8 * g)
            })
        }));
    }

    /// The bit (0 or 1) of an in-image pixel; a pixel outside the image reads some pixel (the
    /// caller masks it out). Branch-free.
    #[inline(always)]
    fn bit(&self, u: u32, v: u32) -> u32 {
        let p = v
            .wrapping_mul(self.width)
            .wrapping_add(u)
            .min(self.pixels.saturating_sub(1));
        self.words
            .get((p >> 5) as usize)
            .map_or(0, |w| (w >> (p & 31)) & 1)
    }
}

/// Pass 2 of the points `range` of the `N` tests' counters, whose cache entries are `slots`
/// (as long as `range`): their counts are added to each test's totals.
pub(crate) fn pass2_range<const N: usize>(
    slots: &[[u32; 2]],
    mask: &BitMask,
    tests: &mut [&mut Test<'_>; N],
    range: Range<usize>,
) {
    let mut sub: [Test<'_>; N] = tests.each_mut().map(|t| Test {
        zbuf: t.zbuf,
        packed: &mut t.packed[range.clone()],
        visible_n: 0,
        voted_n: 0,
    });
    pass2(slots, mask, sub.each_mut());
    let totals = sub.map(|s| (s.visible_n, s.voted_n));
    for (t, (seen, voted)) in tests.iter_mut().zip(totals) {
        t.visible_n += seen;
        t.voted_n += voted;
    }
}

/// Pass 2 without a cache: every block of [`BLOCK`] points that pass 1 did not cull is
/// projected again, with the same arithmetic, into a block's scratch, and `test` gets its
/// entries and the block's range of points, once a block whatever the configurations; so the
/// counts are those of pass 1's cache.
pub(crate) fn reproject_blocks<F: FnMut(&[[u32; 2]], Range<usize>)>(
    proj: &Projector,
    points: &[[f32; 3]],
    boxes: &[BlockBox],
    test: F,
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { reproject_blocks_avx2(proj, points, boxes, test) };
    }
    reproject_blocks_portable(proj, points, boxes, test);
}

/// [`reproject_blocks`] compiled for AVX2.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn reproject_blocks_avx2<F: FnMut(&[[u32; 2]], Range<usize>)>(
    proj: &Projector,
    points: &[[f32; 3]],
    boxes: &[BlockBox],
    test: F,
) {
    reproject_blocks_portable(proj, points, boxes, test);
}

/// [`reproject_blocks`] for any CPU.
#[inline(always)]
fn reproject_blocks_portable<F: FnMut(&[[u32; 2]], Range<usize>)>(
    proj: &Projector,
    points: &[[f32; 3]],
    boxes: &[BlockBox],
    mut test: F,
) {
    let mut scratch = [[OUTSIDE, 0]; BLOCK];
    for (b, pts) in points.chunks(BLOCK).enumerate() {
        if culled(proj, boxes, b) {
            continue;
        }
        let slots = &mut scratch[..pts.len()];
        proj.project_block(pts, slots, OUTSIDE);
        test(slots, b * BLOCK..b * BLOCK + pts.len());
    }
}

/// Pass 2 of one frame over `cache` (packed pixel `u | v << 16` or [`OUTSIDE`], and depth bits
/// rounded up) under the `N` tests, whose counters are as long as `cache`.
pub(crate) fn pass2<const N: usize>(
    cache: &[[u32; 2]],
    mask: &BitMask,
    mut tests: [&mut Test<'_>; N],
) {
    let mut done = 0;
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        done = unsafe { pass2_avx2(cache, mask, &mut tests) };
    }
    pass2_scalar(cache, mask, &mut tests, done);
}

/// The scalar pass 2 of the points from `start` on.
#[inline(always)]
fn pass2_scalar<const N: usize>(
    cache: &[[u32; 2]],
    mask: &BitMask,
    tests: &mut [&mut Test<'_>; N],
    start: usize,
) {
    for (i, &[uv, zb]) in cache.iter().enumerate().skip(start) {
        let inside = u32::from(uv != OUTSIDE);
        let (u, v) = (uv & 0xffff, uv >> 16);
        let island = mask.bit(u, v);
        for t in tests.iter_mut() {
            let seen = inside & u32::from(zb <= t.zbuf.threshold(u, v));
            let voted = seen & island;
            t.visible_n += seen as usize;
            t.voted_n += voted as usize;
            if let Some(c) = t.packed.get_mut(i) {
                *c += seen | (voted << 16);
            }
        }
    }
}

/// Pass 2 of the leading multiple of eight points with AVX2; returns how many it did (the rest
/// is left to [`pass2_scalar`]). Does nothing when a buffer is empty or a counter slice is
/// shorter than the cache.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn pass2_avx2<const N: usize>(
    cache: &[[u32; 2]],
    mask: &BitMask,
    tests: &mut [&mut Test<'_>; N],
) -> usize {
    use std::arch::x86_64::*;
    let n = cache.len() / 8 * 8;
    if n == 0
        || mask.pixels == 0
        || (mask.pixels as usize - 1) >> 5 >= mask.words.len()
        || tests
            .iter()
            .any(|t| t.zbuf.layout().0.is_empty() || t.packed.len() < n)
    {
        return 0;
    }
    // Every gather index below is clamped to its slice's last element, so reads stay inside.
    let layouts: [(&[u32], u32, f32); N] = std::array::from_fn(|k| tests[k].zbuf.layout());
    let cells_last: [__m256i; N] =
        std::array::from_fn(|k| _mm256_set1_epi32(layouts[k].0.len() as i32 - 1));
    let cols: [__m256i; N] = std::array::from_fn(|k| _mm256_set1_epi32(layouts[k].1 as i32));
    let inv: [__m256; N] = std::array::from_fn(|k| _mm256_set1_ps(layouts[k].2));
    let (outside, low16, one, half) = (
        _mm256_set1_epi32(OUTSIDE as i32),
        _mm256_set1_epi32(0xffff),
        _mm256_set1_epi32(1),
        _mm256_set1_ps(0.5),
    );
    let (width, pixel_last, bit_index) = (
        _mm256_set1_epi32(mask.width as i32),
        _mm256_set1_epi32((mask.pixels - 1) as i32),
        _mm256_set1_epi32(31),
    );
    let mut seen_sum = [_mm256_setzero_si256(); N];
    let mut voted_sum = [_mm256_setzero_si256(); N];
    let base = cache.as_ptr().cast::<__m256i>();
    for block in 0..n / 8 {
        // Eight entries [uv, z]: two loads, then de-interleaved into uv and z in point order.
        let a = _mm256_castsi256_ps(_mm256_loadu_si256(base.add(2 * block)));
        let b = _mm256_castsi256_ps(_mm256_loadu_si256(base.add(2 * block + 1)));
        let uv =
            _mm256_permute4x64_epi64::<0b11_01_10_00>(_mm256_castps_si256(_mm256_shuffle_ps::<
                0b10_00_10_00,
            >(a, b)));
        let z =
            _mm256_permute4x64_epi64::<0b11_01_10_00>(_mm256_castps_si256(_mm256_shuffle_ps::<
                0b11_01_11_01,
            >(a, b)));
        let inside = _mm256_andnot_si256(_mm256_cmpeq_epi32(uv, outside), one);
        if _mm256_testz_si256(inside, inside) == 1 {
            // Eight points out of frame (a quarter of a typical orbit frame's, in runs, as
            // the points are spatially sorted): nothing to count.
            continue;
        }
        let u = _mm256_and_si256(uv, low16);
        let v = _mm256_srli_epi32::<16>(uv);
        // Mask bit: word p >> 5, bit p & 31, of pixel p = v·width + u.
        let p = _mm256_min_epu32(
            _mm256_add_epi32(_mm256_mullo_epi32(v, width), u),
            pixel_last,
        );
        let words =
            _mm256_i32gather_epi32::<4>(mask.words.as_ptr().cast(), _mm256_srli_epi32::<5>(p));
        let island = _mm256_and_si256(
            _mm256_srlv_epi32(words, _mm256_and_si256(p, bit_index)),
            one,
        );
        let uf = _mm256_add_ps(_mm256_cvtepi32_ps(u), half);
        let vf = _mm256_add_ps(_mm256_cvtepi32_ps(v), half);
        for k in 0..N {
            let col = _mm256_cvttps_epi32(_mm256_mul_ps(uf, inv[k]));
            let row = _mm256_cvttps_epi32(_mm256_mul_ps(vf, inv[k]));
            let cell = _mm256_min_epu32(
                _mm256_add_epi32(_mm256_mullo_epi32(row, cols[k]), col),
                cells_last[k],
            );
            let threshold = _mm256_i32gather_epi32::<4>(layouts[k].0.as_ptr().cast(), cell);
            // Depth and threshold bits are below 2³¹ (non-negative floats up to +∞), so the
            // signed comparison orders them as the floats.
            let seen = _mm256_andnot_si256(_mm256_cmpgt_epi32(z, threshold), inside);
            let voted = _mm256_and_si256(seen, island);
            seen_sum[k] = _mm256_add_epi32(seen_sum[k], seen);
            voted_sum[k] = _mm256_add_epi32(voted_sum[k], voted);
            let counters = tests[k]
                .packed
                .as_mut_ptr()
                .add(8 * block)
                .cast::<__m256i>();
            let add = _mm256_or_si256(seen, _mm256_slli_epi32::<16>(voted));
            _mm256_storeu_si256(
                counters,
                _mm256_add_epi32(_mm256_loadu_si256(counters), add),
            );
        }
    }
    for (k, t) in tests.iter_mut().enumerate() {
        t.visible_n += lane_sum(seen_sum[k]);
        t.voted_n += lane_sum(voted_sum[k]);
    }
    n
}

/// Sum of the eight 32-bit lanes (each at most `n / 8`).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn lane_sum(x: std::arch::x86_64::__m256i) -> usize {
    let mut lanes = [0u32; 8];
    std::arch::x86_64::_mm256_storeu_si256(lanes.as_mut_ptr().cast(), x);
    lanes.iter().map(|&l| l as usize).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::vote::zbuffer::depth_bits_up;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The packed bits are the mask's, for widths that do not divide into words.
    #[test]
    fn packs_every_pixel() {
        let mut rng = ChaCha8Rng::seed_from_u64(32);
        for _ in 0..20 {
            let (w, h) = (rng.gen_range(1..100u32), rng.gen_range(1..40u32));
            let bits: Vec<bool> = (0..w * h).map(|_| rng.gen_bool(0.5)).collect();
            let mask = Mask::new(w, h, bits).unwrap();
            let mut packed = BitMask::default();
            packed.fill_from(&mask);
            for v in 0..h {
                for u in 0..w {
                    assert_eq!(
                        packed.bit(u, v) == 1,
                        mask.get(u, v),
                        "({u}, {v}) of {w}x{h}"
                    );
                }
            }
        }
    }

    /// Random caches, masks and z-buffers of several cell sides: the AVX2 path and the scalar
    /// path give the same counters and totals.
    #[test]
    fn avx2_matches_scalar() {
        let mut rng = ChaCha8Rng::seed_from_u64(31);
        for round in 0..40 {
            let (w, h) = (rng.gen_range(1..300u32), rng.gen_range(1..200u32));
            let bits: Vec<bool> = (0..w * h).map(|_| rng.gen_bool(0.4)).collect();
            let mut mask = BitMask::default();
            mask.fill_from(&Mask::new(w, h, bits).unwrap());
            let n = rng.gen_range(0..2000);
            // Scattered points out of frame, and stretches of them (whole groups of eight).
            let cache: Vec<[u32; 2]> = (0..n)
                .map(|i| {
                    if (i / 16) % 3 == 0 || rng.gen_bool(0.2) {
                        [OUTSIDE, 0]
                    } else {
                        let (u, v) = (rng.gen_range(0..w), rng.gen_range(0..h));
                        [u | v << 16, depth_bits_up(rng.gen_range(0.1..50.0))]
                    }
                })
                .collect();
            let mut zbufs: Vec<ZBuffer> = [1, rng.gen_range(2..70)]
                .iter()
                .map(|&side| {
                    let mut z = ZBuffer::default();
                    z.reset(w, h, side);
                    let mut run = Default::default();
                    for &[uv, d] in cache.iter().filter(|e| e[0] != OUTSIDE) {
                        z.lower(&mut run, uv & 0xffff, uv >> 16, d);
                    }
                    z.flush(&mut run);
                    z.make_thresholds(1.0 + rng.gen_range(0.0..0.1), rng.gen_range(0.0..3.0));
                    z
                })
                .collect();
            let run = |avx: bool, zbufs: &mut Vec<ZBuffer>| {
                let mut packed = vec![vec![round as u32; n]; 2];
                let [p0, p1] = packed.as_mut_slice() else {
                    unreachable!()
                };
                let [z0, z1] = zbufs.as_mut_slice() else {
                    unreachable!()
                };
                let mut a = Test {
                    zbuf: z0,
                    packed: p0,
                    visible_n: 0,
                    voted_n: 0,
                };
                let mut b = Test {
                    zbuf: z1,
                    packed: p1,
                    visible_n: 0,
                    voted_n: 0,
                };
                let mut tests = [&mut a, &mut b];
                let mut done = 0;
                #[cfg(target_arch = "x86_64")]
                if avx && std::arch::is_x86_feature_detected!("avx2") {
                    done = unsafe { pass2_avx2(&cache, &mask, &mut tests) };
                }
                pass2_scalar(&cache, &mask, &mut tests, done);
                let totals = [a.visible_n, a.voted_n, b.visible_n, b.voted_n];
                (packed, totals)
            };
            let scalar = run(false, &mut zbufs);
            assert_eq!(run(true, &mut zbufs), scalar, "round {round}");
            assert!(n < 100 || scalar.1[0] > 0, "round {round}: nothing seen");
        }
    }
}
