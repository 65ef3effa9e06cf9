//! The per-frame hot path: projection, the cell z-buffer (pass 1) and visibility tests (pass 2).

use crate::camera::Camera;
use std::sync::atomic::{AtomicU32, Ordering::Relaxed};

/// Largest z-buffer cell side, pixels.
pub(crate) const MAX_CELL_PX: u32 = 64;

/// Bit pattern of an empty cell: `f32` +∞, above every positive finite depth.
const EMPTY: u32 = 0x7f80_0000;

/// Points per rayon task.
pub(crate) const CHUNK: usize = 1 << 14;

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
    #[inline(always)]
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
}

/// Reusable per-frame scratch: the z-buffer and the pixel → cell tables.
#[derive(Default)]
pub(crate) struct ZBuffer {
    /// Minimum depth per cell as the bit pattern of a positive `f32` (positive floats order like
    /// their bit patterns), each depth rounded up to the next `f32` (so the cell's nearest point
    /// always passes its own test; the threshold is at most one `f32` ulp lenient, 0.25 mm at
    /// 3 km); [`EMPTY`] (+∞) when the cell is empty. Half the memory of `f64` depths, which
    /// matters for the random access of a per-pixel buffer at 1920×1080.
    cells: Vec<AtomicU32>,
    /// Cell column of each pixel column.
    col_of_u: Vec<u32>,
    /// Cell row × cells per row, for each pixel row.
    row_base_of_v: Vec<u32>,
}

impl std::fmt::Debug for ZBuffer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ZBuffer")
            .field("cells", &self.cells.len())
            .finish()
    }
}

impl Clone for ZBuffer {
    /// Scratch is not worth copying: a clone starts empty.
    fn clone(&self) -> ZBuffer {
        ZBuffer::default()
    }
}

impl ZBuffer {
    /// Lays out cells of `side` pixels over a `width` × `height` image and empties them.
    pub(crate) fn reset(&mut self, width: u32, height: u32, side: u32) {
        let side = side.max(1);
        let cols = width.div_ceil(side);
        let rows = height.div_ceil(side);
        let n = cols as usize * rows as usize;
        self.col_of_u.clear();
        self.col_of_u.extend((0..width).map(|u| u / side));
        self.row_base_of_v.clear();
        self.row_base_of_v
            .extend((0..height).map(|v| (v / side) * cols));
        if self.cells.len() < n {
            self.cells.resize_with(n, || AtomicU32::new(EMPTY));
        }
        self.cells.truncate(n);
        use rayon::prelude::*;
        self.cells
            .par_iter_mut()
            .with_min_len(1 << 16)
            .for_each(|c| *c.get_mut() = EMPTY);
    }

    /// The cell of an in-image pixel.
    #[inline(always)]
    fn cell(&self, u: u32, v: u32) -> Option<&AtomicU32> {
        let col = *self.col_of_u.get(u as usize)?;
        let base = *self.row_base_of_v.get(v as usize)?;
        self.cells.get((base + col) as usize)
    }

    /// Pass 1 for one chunk: lower each cell's minimum depth.
    #[inline]
    pub(crate) fn splat(&self, proj: &Projector, points: &[[f32; 3]]) {
        for p in points {
            if let Some((u, v, z)) = proj.project(p) {
                if let Some(cell) = self.cell(u, v) {
                    let bits = depth_bits_up(z);
                    if bits < cell.load(Relaxed) {
                        cell.fetch_min(bits, Relaxed);
                    }
                }
            }
        }
    }

    /// Minimum depth of the cell holding pixel (u, v), metres (infinite when empty).
    #[inline(always)]
    pub(crate) fn zmin(&self, u: u32, v: u32) -> f64 {
        self.cell(u, v).map_or(f64::INFINITY, |c| {
            f64::from(f32::from_bits(c.load(Relaxed)))
        })
    }
}

/// Bit pattern of the smallest `f32` ≥ the positive depth `z` (+∞ beyond `f32::MAX`).
#[inline(always)]
fn depth_bits_up(z: f64) -> u32 {
    let d = z as f32;
    let bits = d.to_bits();
    if f64::from(d) < z {
        bits + 1
    } else {
        bits
    }
}
