//! Pass 1 of the vote: every point projected once into each frame, its pixel and depth cached,
//! and each configuration's z-buffer lowered ([`lower_zbuffers`]).

use super::blocks::{Reach, SUB};
use super::culling::{culled, BlockBox, BLOCK};
use super::pass2::OUTSIDE;
use super::zbuffer::{Projector, Run, ZBuffer};

/// Pass 1 into every configuration's z-buffer; returns the points in frame.
///
/// A cell's minimum is the minimum of its pixels' minima: with a per-pixel buffer among
/// several (the paper's pass beside atoll's), the points are lowered into that one only and
/// the coarser buffers are reduced from it, one pass over the pixels instead of the points.
pub(super) fn lower_zbuffers(
    proj: &Projector,
    points: &[[f32; 3]],
    boxes: &[BlockBox],
    cache: &mut [[u32; 2]],
    reach: &mut [Reach],
    zbufs: &mut [ZBuffer],
) -> usize {
    let fine = zbufs.iter().position(|zb| zb.side() == 1);
    match (fine, zbufs) {
        (_, [a]) => pass1(proj, points, boxes, cache, reach, [a]),
        (Some(f), many) => {
            let mut fine = std::mem::take(&mut many[f]);
            let n = pass1(proj, points, boxes, cache, reach, [&mut fine]);
            for zb in many.iter_mut() {
                zb.lower_from_pixels(&fine);
            }
            many[f] = fine;
            n
        }
        (None, [a, b]) => pass1(proj, points, boxes, cache, reach, [a, b]),
        (None, many) => {
            let mut n = 0;
            for zb in many {
                n = pass1(proj, points, boxes, cache, reach, [zb]);
            }
            n
        }
    }
}

/// Pass 1 of one frame: projects every point once, caches pixel and depth (in `cache`, as long
/// as `points`; empty: no cache, each block projected into a block's scratch), and lowers each
/// of the `N` z-buffers. Returns the number of points in frame.
///
/// The projection of a block is branch-free, so it vectorises: two points an instruction on
/// baseline x86-64 (SSE2), four where the CPU has AVX2, chosen at run time. Both paths compute
/// the same IEEE operations in the same order (no fused multiply-add), so the results agree bit
/// for bit.
fn pass1<const N: usize>(
    proj: &Projector,
    points: &[[f32; 3]],
    boxes: &[BlockBox],
    cache: &mut [[u32; 2]],
    reach: &mut [Reach],
    zbufs: [&mut ZBuffer; N],
) -> usize {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { pass1_avx2(proj, points, boxes, cache, reach, zbufs) };
    }
    pass1_portable(proj, points, boxes, cache, reach, zbufs)
}

/// [`pass1`] compiled for AVX2.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn pass1_avx2<const N: usize>(
    proj: &Projector,
    points: &[[f32; 3]],
    boxes: &[BlockBox],
    cache: &mut [[u32; 2]],
    reach: &mut [Reach],
    zbufs: [&mut ZBuffer; N],
) -> usize {
    pass1_portable(proj, points, boxes, cache, reach, zbufs)
}

/// [`pass1`] for any CPU.
#[inline(always)]
fn pass1_portable<const N: usize>(
    proj: &Projector,
    points: &[[f32; 3]],
    boxes: &[BlockBox],
    cache: &mut [[u32; 2]],
    reach: &mut [Reach],
    mut zbufs: [&mut ZBuffer; N],
) -> usize {
    let mut in_frame = 0usize;
    let mut runs = [Run::default(); N];
    let mut scratch = [[OUTSIDE, 0]; BLOCK];
    for (b, pts) in points.chunks(BLOCK).enumerate() {
        let slots = match cache.get_mut(b * BLOCK..b * BLOCK + pts.len()) {
            Some(slots) => slots,
            None => &mut scratch[..pts.len()],
        };
        if culled(proj, boxes, b) {
            slots.fill([OUTSIDE, 0]);
            continue;
        }
        proj.project_block(pts, slots, OUTSIDE);
        // Reach of each decision block (the culled ones stay `Reach::None`).
        if let Some(reach) = reach.get_mut(b * (BLOCK / SUB)..) {
            for (r, sub) in reach.iter_mut().zip(slots.chunks(SUB)) {
                *r = Reach::of(sub);
            }
        }
        for &[uv, bits] in slots.iter() {
            if uv != OUTSIDE {
                let (u, v) = (uv & 0xffff, uv >> 16);
                for (zb, run) in zbufs.iter_mut().zip(runs.iter_mut()) {
                    zb.lower(run, u, v, bits);
                }
                in_frame += 1;
            }
        }
    }
    for (zb, run) in zbufs.iter_mut().zip(runs.iter_mut()) {
        zb.flush(run);
    }
    in_frame
}
