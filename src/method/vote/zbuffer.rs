//! The per-point primitives of the hot path: projection and the cell z-buffer.

use crate::method::camera::Camera;

/// Largest z-buffer cell side, pixels.
pub(crate) const MAX_CELL_PX: u32 = 64;

/// Bit pattern of an empty cell: `f32` +∞, above every positive finite depth.
const EMPTY: u32 = 0x7f80_0000;

/// A camera reduced to the numbers the hot loop needs, in `f64`.
///
/// The arithmetic is the same as [`Camera::project`] (`R`ᵀ·(p − C), then
/// `floor(fx·X/Z + cx)`, `floor(fy·Y/Z + cy)`), operation for operation; the floor is taken as a
/// truncation after the range test (`0 ≤ x < W` ⟺ `0 ≤ floor(x) < W` for integer `W`, and
/// truncation is floor for `x ≥ 0`), which avoids a libm call on baseline x86-64.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Projector {
    /// Columns of the camera-to-world rotation: rows of world-to-camera.
    axes: [[f64; 3]; 3],
    centre: [f64; 3],
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
    width: f64,
    height: f64,
    min_depth_m: f64,
}

impl Projector {
    pub(crate) fn new(camera: &Camera, min_depth_m: f64) -> Projector {
        let r = &camera.pose.rotation;
        let c = &camera.pose.centre;
        let k = &camera.intrinsics;
        Projector {
            axes: [
                [r[(0, 0)], r[(1, 0)], r[(2, 0)]],
                [r[(0, 1)], r[(1, 1)], r[(2, 1)]],
                [r[(0, 2)], r[(1, 2)], r[(2, 2)]],
            ],
            centre: [c.x, c.y, c.z],
            fx: k.fx,
            fy: k.fy,
            cx: k.cx,
            cy: k.cy,
            width: f64::from(k.width),
            height: f64::from(k.height),
            min_depth_m,
        }
    }

    /// Pixel column, row and depth (metres along the optical axis) of a world point, or `None`
    /// when it is not deeper than `min_depth_m` or falls outside the image (NaN never passes).
    #[cfg(test)]
    pub(crate) fn project(&self, p: &[f32; 3]) -> Option<(u32, u32, f64)> {
        let d = [
            f64::from(p[0]) - self.centre[0],
            f64::from(p[1]) - self.centre[1],
            f64::from(p[2]) - self.centre[2],
        ];
        let a = &self.axes;
        let z = a[2][0] * d[0] + a[2][1] * d[1] + a[2][2] * d[2];
        if z.is_nan() || z <= self.min_depth_m {
            return None;
        }
        let x = a[0][0] * d[0] + a[0][1] * d[1] + a[0][2] * d[2];
        let u = self.fx * x / z + self.cx;
        if !(u >= 0.0 && u < self.width) {
            return None;
        }
        let y = a[1][0] * d[0] + a[1][1] * d[1] + a[1][2] * d[2];
        let v = self.fy * y / z + self.cy;
        if !(v >= 0.0 && v < self.height) {
            return None;
        }
        Some((u as u32, v as u32, z))
    }

    /// True when no point of the finite axis-aligned box `lo..=hi` (world metres) can be in
    /// frame:
    /// the whole box lies beyond the near plane or beyond one side of the image.
    ///
    /// Each frustum side is an affine function of the point (left: `fx·x + cx·z`, which has the
    /// sign of `u` where `z > 0`), so its extremes over the box are at corners. The box counts
    /// as outside only by a margin of 0.01 px (1 µm at the near plane), far beyond rounding, so
    /// a point that [`Projector::project`] puts in frame never sits in a culled box.
    pub(crate) fn box_outside(&self, lo: &[f32; 3], hi: &[f32; 3]) -> bool {
        let a = &self.axes;
        let (mut z_hi, mut left, mut right, mut top, mut bottom) = (
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
        );
        for corner in 0..8 {
            let pick = |k: usize| f64::from(if corner >> k & 1 == 0 { lo[k] } else { hi[k] });
            let d = [
                pick(0) - self.centre[0],
                pick(1) - self.centre[1],
                pick(2) - self.centre[2],
            ];
            let x = a[0][0] * d[0] + a[0][1] * d[1] + a[0][2] * d[2];
            let y = a[1][0] * d[0] + a[1][1] * d[1] + a[1][2] * d[2];
            let z = a[2][0] * d[0] + a[2][1] * d[1] + a[2][2] * d[2];
            z_hi = z_hi.max(z);
            left = left.max(self.fx * x + self.cx * z);
            right = right.min(self.fx * x + (self.cx - self.width) * z);
            top = top.max(self.fy * y + self.cy * z);
            bottom = bottom.min(self.fy * y + (self.cy - self.height) * z);
        }
        if z_hi.is_nan() || z_hi <= self.min_depth_m - 1e-6 {
            return true;
        }
        let margin = 0.01 * z_hi;
        left < -margin || top < -margin || right > margin || bottom > margin
    }

    /// [`Projector::project`] of a block of points without branches, so that the compiler can
    /// vectorise it: writes each point's packed pixel `u | v << 16` and depth bits (rounded up,
    /// [`depth_bits_up`]) into `out`, or `[outside, 0]` when it is not in frame. Same arithmetic
    /// and same results as `project` (a NaN fails every comparison, as there).
    #[inline(always)]
    pub(crate) fn project_block(&self, points: &[[f32; 3]], out: &mut [[u32; 2]], outside: u32) {
        // Two stages over 128 points: camera coordinates first (12 constants live), then
        // pixels and depths (7 constants). In one loop the 19 constants did not fit the 16
        // vector registers and spilled: measured 0.4 s of 8.9 s on 10 M points × 150 frames.
        const STAGE: usize = 128;
        let a = &self.axes;
        let mut xyz = [[0f64; STAGE]; 3];
        for (points, out) in points.chunks(STAGE).zip(out.chunks_mut(STAGE)) {
            let [xs, ys, zs] = &mut xyz;
            for (((p, x), y), z) in points
                .iter()
                .zip(xs.iter_mut())
                .zip(ys.iter_mut())
                .zip(zs.iter_mut())
            {
                let d0 = f64::from(p[0]) - self.centre[0];
                let d1 = f64::from(p[1]) - self.centre[1];
                let d2 = f64::from(p[2]) - self.centre[2];
                *z = a[2][0] * d0 + a[2][1] * d1 + a[2][2] * d2;
                *x = a[0][0] * d0 + a[0][1] * d1 + a[0][2] * d2;
                *y = a[1][0] * d0 + a[1][1] * d1 + a[1][2] * d2;
            }
            for (((o, &x), &y), &z) in out.iter_mut().zip(xs.iter()).zip(ys.iter()).zip(zs.iter()) {
                let u = self.fx * x / z + self.cx;
                let v = self.fy * y / z + self.cy;
                let inside = (z > self.min_depth_m)
                    & (u >= 0.0)
                    & (u < self.width)
                    & (v >= 0.0)
                    & (v < self.height);
                // Out-of-frame lanes convert 0 instead (and are dropped below), so every conversion
                // is of a value in 0 ≤ x < 2¹⁶ and needs no saturation.
                let (u, v) = if inside { (u, v) } else { (0.0, 0.0) };
                // SAFETY: `u` and `v` are finite and in 0 ≤ x < side ≤ u32::MAX (inside the image
                // of u32 sides, or the 0 just chosen), so they truncate to a representable `u32`.
                let packed =
                    unsafe { u.to_int_unchecked::<u32>() | (v.to_int_unchecked::<u32>() << 16) };
                let bits = depth_bits_up(z);
                *o = if inside { [packed, bits] } else { [outside, 0] };
            }
        }
    }
}

/// The z-buffer of one frame: the nearest depth per square cell of `side` pixels, owned by one
/// worker (plain loads and stores).
///
/// Depths are stored as the bit patterns of positive `f32` (positive floats order like their
/// bit patterns), each rounded up to the next `f32` by [`depth_bits_up`], so the cell's nearest
/// point always passes its own test; [`EMPTY`] (+∞) marks an empty cell. Half the memory of
/// `f64` depths, which matters for the random access of a per-pixel buffer at 1920×1080.
///
/// The cell of pixel (u, v) is `(v / side)·cols + u / side`. The scalar paths divide by a
/// multiply and a shift by `ceil(2³² / side)`, exact for `u < 2¹⁶` (the error term
/// `u·e / 2³²` stays below `1 / side`). The AVX2 pass 2 has no 64-bit multiply of eight lanes,
/// so it computes `trunc((u + 0.5) · (1 / side))` in `f32` (`cell_of_f32`), also exact for
/// `u < 2¹⁶`: `(u + 0.5) / side` is at least `0.5 / side` from an integer, and the two roundings
/// move it by at most `2¹⁶ / side · 2⁻²³ < 0.008 / side`. The index stays below 2³² (at most
/// 65 534² cells, [`super::frames::MAX_SIDE_PX`]).
///
/// After pass 1, [`ZBuffer::make_thresholds`] turns each cell's minimum into the largest depth
/// that passes its visibility test, so pass 2 is one integer comparison a point.
#[derive(Debug, Default)]
pub(crate) struct ZBuffer {
    cells: Vec<u32>,
    cols: u32,
    magic: u64,
    inv_side: f32,
    side: u32,
    width: u32,
}

impl Clone for ZBuffer {
    /// Scratch is not worth copying: a clone starts empty.
    fn clone(&self) -> ZBuffer {
        ZBuffer::default()
    }
}

impl ZBuffer {
    /// Lays out cells of `side` pixels (at least 1) over a `width` × `height` image (sides below
    /// 2¹⁶) and empties them.
    pub(crate) fn reset(&mut self, width: u32, height: u32, side: u32) {
        let side = side.max(1);
        self.cols = width.div_ceil(side);
        let n = self.cols as usize * height.div_ceil(side) as usize;
        self.magic = (1u64 << 32).div_ceil(u64::from(side));
        self.inv_side = 1.0 / side as f32;
        (self.side, self.width) = (side, width);
        self.cells.clear();
        self.cells.resize(n, EMPTY);
    }

    /// Index of the cell holding pixel (u, v) (`u, v < 2¹⁶`; out of range when the pixel is
    /// outside the image).
    #[inline(always)]
    fn index(&self, u: u32, v: u32) -> u32 {
        let col = ((u64::from(u) * self.magic) >> 32) as u32;
        let row = ((u64::from(v) * self.magic) >> 32) as u32;
        row.wrapping_mul(self.cols).wrapping_add(col)
    }

    /// Lowers the minimum of the cell holding the in-image pixel (u, v) to `bits` (a depth from
    /// [`depth_bits_up`]), through `run`: consecutive points of one cell are reduced in a
    /// register and written once when the cell changes ([`ZBuffer::flush`] writes the last).
    ///
    /// Spatially sorted points arrive in runs of one cell; lowering each in memory chained
    /// every load to the previous store of the same cell (store forwarding, several cycles a
    /// point).
    #[inline(always)]
    pub(crate) fn lower(&mut self, run: &mut Run, u: u32, v: u32, bits: u32) {
        let i = self.index(u, v) as usize;
        if i == run.cell {
            run.bits = run.bits.min(bits);
        } else {
            self.flush(run);
            *run = Run { cell: i, bits };
        }
    }

    /// Writes the pending minimum of `run` and empties it.
    #[inline(always)]
    pub(crate) fn flush(&mut self, run: &mut Run) {
        if let Some(cell) = self.cells.get_mut(run.cell) {
            *cell = (*cell).min(run.bits);
        }
        *run = Run::default();
    }

    /// Cell side, pixels (0 before the first [`ZBuffer::reset`]).
    pub(crate) fn side(&self) -> u32 {
        self.side
    }

    /// Lowers every cell to the minimum of its pixels in `fine`, a per-pixel buffer (side 1)
    /// of the same image: the same minima as lowering every point into both. Does nothing when
    /// `fine` is not per-pixel, is of another width or `self` is empty (so `fine` itself, taken
    /// out of its slot, may be passed).
    pub(crate) fn lower_from_pixels(&mut self, fine: &ZBuffer) {
        let (w, s) = (fine.width as usize, self.side as usize);
        if self.cells.is_empty() || fine.side != 1 || fine.width != self.width || w == 0 {
            return;
        }
        let cols = self.cols as usize;
        for (v, row) in fine.cells.chunks_exact(w).enumerate() {
            let coarse = self
                .cells
                .chunks_exact_mut(cols)
                .nth(v / s)
                .unwrap_or_default();
            if s == 2 {
                // The common side, in pairs the compiler vectorises.
                for (cell, pair) in coarse.iter_mut().zip(row.chunks_exact(2)) {
                    *cell = (*cell).min(pair[0]).min(pair[1]);
                }
                if let (Some(cell), [.., last]) = (coarse.get_mut(w / 2), row) {
                    if w % 2 == 1 {
                        *cell = (*cell).min(*last);
                    }
                }
                continue;
            }
            for (cell, pixels) in coarse.iter_mut().zip(row.chunks(s)) {
                let m = pixels.iter().copied().fold(EMPTY, u32::min);
                *cell = (*cell).min(m);
            }
        }
    }

    /// Turns every cell's minimum `zmin` into the bits of the largest `f32` that passes the
    /// visibility test `z ≤ zmin·growth + tolerance_m` (computed in `f64`). A cached depth is an
    /// `f32`, so it passes exactly when its bits are at most the cell's: the same test, one
    /// integer comparison. Empty cells stay +∞ (everything passes).
    pub(crate) fn make_thresholds(&mut self, growth: f64, tolerance_m: f64) {
        for c in &mut self.cells {
            *c = depth_bits_down(f64::from(f32::from_bits(*c)) * growth + tolerance_m);
        }
    }

    /// The threshold bits of the cell holding pixel (u, v) after [`ZBuffer::make_thresholds`];
    /// a pixel outside the image reads some cell (the caller masks it out). Branch-free.
    #[inline(always)]
    pub(crate) fn threshold(&self, u: u32, v: u32) -> u32 {
        let last = self.cells.len().saturating_sub(1);
        self.cells
            .get((self.index(u, v) as usize).min(last))
            .copied()
            .unwrap_or(EMPTY)
    }

    /// The cells, the cells per row and `1 / side`, for a vectorised lookup that computes
    /// [`ZBuffer::threshold`]'s index itself.
    pub(crate) fn layout(&self) -> (&[u32], u32, f32) {
        (&self.cells, self.cols, self.inv_side)
    }
}

/// `trunc((x + 0.5) · inv_side)`: the cell of pixel coordinate `x < 2¹⁶` as the AVX2 pass 2
/// computes it, see [`ZBuffer`].
#[cfg(test)]
fn cell_of_f32(x: u32, inv_side: f32) -> u32 {
    ((x as f32 + 0.5) * inv_side) as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A coarse buffer reduced from a per-pixel one holds the minima of lowering every point
    /// into it directly, for image sizes that are not multiples of the side.
    #[test]
    fn coarse_minima_from_pixels_match_direct_lowering() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for _ in 0..30 {
            let (w, h) = (rng.gen_range(1..90u32), rng.gen_range(1..70u32));
            let side = if rng.gen_bool(0.3) {
                2
            } else {
                rng.gen_range(1..12u32)
            };
            let pts: Vec<(u32, u32, u32)> = (0..rng.gen_range(0..3000))
                .map(|_| {
                    let d = depth_bits_up(rng.gen_range(0.1..100.0));
                    (rng.gen_range(0..w), rng.gen_range(0..h), d)
                })
                .collect();
            let lowered = |side: u32| {
                let mut z = ZBuffer::default();
                z.reset(w, h, side);
                let mut run = Run::default();
                for &(u, v, d) in &pts {
                    z.lower(&mut run, u, v, d);
                }
                z.flush(&mut run);
                z
            };
            let (fine, direct) = (lowered(1), lowered(side));
            let mut derived = ZBuffer::default();
            derived.reset(w, h, side);
            derived.lower_from_pixels(&fine);
            assert_eq!(derived.cells, direct.cells, "{w}x{h}, side {side}");
        }
    }

    /// The scalar multiply-shift and the AVX2 `f32` cell of every coordinate below 2¹⁶ agree
    /// with exact division, for small, odd and large sides.
    #[test]
    fn both_cell_divisions_are_exact() {
        let sides = (1..=70).chain([97, 255, 256, 1000, 4097, 65_533, 65_535, 65_536, 1 << 20]);
        for side in sides {
            let mut z = ZBuffer::default();
            z.reset(1, 1, side);
            for x in (0..1u32 << 16).step_by(if side > 70 { 1 } else { 3 }) {
                let magic = ((u64::from(x) * z.magic) >> 32) as u32;
                assert_eq!(magic, x / side, "multiply-shift, x {x}, side {side}");
                assert_eq!(
                    cell_of_f32(x, z.inv_side),
                    x / side,
                    "f32, x {x}, side {side}"
                );
            }
        }
    }
}

/// The pending minimum of consecutive points in one z-buffer cell, see [`ZBuffer::lower`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Run {
    cell: usize,
    bits: u32,
}

impl Default for Run {
    /// No cell.
    fn default() -> Run {
        Run {
            cell: usize::MAX,
            bits: EMPTY,
        }
    }
}

/// Bit pattern of the smallest `f32` ≥ the positive depth `z` (+∞ beyond `f32::MAX`).
#[inline(always)]
pub(crate) fn depth_bits_up(z: f64) -> u32 {
    let d = z as f32;
    // Branch-free; no overflow: only a NaN has the bit pattern u32::MAX, and NaN < z is false.
    d.to_bits() + u32::from(f64::from(d) < z)
}

/// Bit pattern of the largest `f32` ≤ the non-negative threshold `t` (+∞ stays +∞).
#[inline(always)]
pub(crate) fn depth_bits_down(t: f64) -> u32 {
    let d = t as f32;
    // Rounded up past `t` (never at 0, as `t ≥ 0`): the float below it.
    d.to_bits() - u32::from(f64::from(d) > t)
}
