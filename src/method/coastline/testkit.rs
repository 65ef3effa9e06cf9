//! Shapes and rasterisation for the coastline tests.

use super::assemble::{point_in_ring, to_linestring};
use crate::method::raster::{GridSpec, Raster};
use geo::{Area, BooleanOps, MultiPolygon, Polygon};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Liberty Island's outline (NYC borough boundaries, nybb 16a), 47 vertices in metres east and
/// north of its vertex centroid (equirectangular at 40.6903° N, good to centimetres at this size),
/// counter-clockwise. Area about 59,530 m².
pub const LIBERTY_M: [[f64; 2]; 47] = [
    [163.3, -16.3],
    [194.6, -71.9],
    [259.7, -31.6],
    [255.6, -23.7],
    [262.3, -19.9],
    [275.0, -41.3],
    [267.8, -45.1],
    [263.2, -37.5],
    [197.9, -77.6],
    [193.8, -127.2],
    [183.3, -174.5],
    [155.1, -195.0],
    [120.4, -202.3],
    [86.8, -193.5],
    [-39.1, -112.0],
    [-83.6, -42.3],
    [-140.5, -80.4],
    [-161.9, -46.6],
    [-149.7, -39.1],
    [-136.7, -59.0],
    [-91.2, -30.6],
    [-117.2, 10.1],
    [-109.6, 15.2],
    [-110.0, 35.9],
    [-115.7, 46.0],
    [-116.7, 47.8],
    [-118.3, 50.9],
    [-119.3, 54.1],
    [-119.8, 57.5],
    [-119.8, 60.9],
    [-119.3, 64.2],
    [-118.2, 67.4],
    [-116.7, 70.5],
    [-114.6, 73.2],
    [-112.2, 75.3],
    [-109.4, 77.1],
    [-106.4, 78.4],
    [-103.3, 79.3],
    [-100.0, 79.7],
    [-30.4, 85.1],
    [-28.3, 87.8],
    [-23.9, 87.5],
    [-19.6, 86.9],
    [-15.4, 85.9],
    [-9.6, 83.4],
    [-4.1, 80.4],
    [101.8, 26.7],
];

/// Liberty as an open counter-clockwise ring.
pub fn liberty() -> Vec<[f64; 2]> {
    LIBERTY_M.iter().rev().copied().collect()
}

/// A grid of `cell_size_m` cells covering `[lo, hi]` plus `margin` cells.
pub fn grid_around(lo: [f64; 2], hi: [f64; 2], cell_size_m: f64, margin: usize) -> GridSpec {
    let m = margin as f64 * cell_size_m;
    GridSpec {
        origin_x_m: lo[0] - m,
        origin_y_m: lo[1] - m,
        cell_size_m,
        cols: ((hi[0] - lo[0] + 2.0 * m) / cell_size_m).ceil() as usize,
        rows: ((hi[1] - lo[1] + 2.0 * m) / cell_size_m).ceil() as usize,
    }
}

/// Land fraction of each cell from `ss × ss` samples (`ss = 1`: the cell centre only, a 0/1
/// occupancy).
pub fn rasterise(spec: GridSpec, ss: usize, inside: impl Fn(f64, f64) -> bool) -> Raster<f32> {
    let mut out = Raster::filled(spec, 0.0f32);
    let s = spec.cell_size_m;
    for r in 0..spec.rows {
        for c in 0..spec.cols {
            let mut n = 0;
            for a in 0..ss {
                for b in 0..ss {
                    let x = spec.origin_x_m + (c as f64 + (a as f64 + 0.5) / ss as f64) * s;
                    let y = spec.origin_y_m + (r as f64 + (b as f64 + 0.5) / ss as f64) * s;
                    n += usize::from(inside(x, y));
                }
            }
            out.data[spec.index(c, r)] = n as f32 / (ss * ss) as f32;
        }
    }
    out
}

/// Adds seeded uniform noise of ±`amplitude` to every cell.
pub fn add_noise(field: &mut Raster<f32>, amplitude: f32, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for v in &mut field.data {
        *v += rng.gen_range(-amplitude..=amplitude);
    }
}

/// Whether (x, y) is inside the open ring.
pub fn in_ring(ring: &[[f64; 2]]) -> impl Fn(f64, f64) -> bool + '_ {
    move |x, y| point_in_ring([x, y], ring)
}

/// Intersection over union of two polygon sets.
pub fn iou(a: &MultiPolygon<f64>, b: &MultiPolygon<f64>) -> f64 {
    let i = a.intersection(b).unsigned_area();
    let u = a.union(b).unsigned_area();
    i / u
}

/// A polygon from an open ring.
pub fn polygon(ring: &[[f64; 2]]) -> Polygon<f64> {
    Polygon::new(to_linestring(ring), vec![])
}

/// A wobbly blob: radius `r0 (1 + Σ a_k sin(k θ + φ_k))`, open, counter-clockwise.
pub fn blob(r0: f64, seed: u64, n: usize) -> Vec<[f64; 2]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let terms: Vec<(f64, f64, f64)> = (2..7)
        .map(|k| {
            (
                k as f64,
                rng.gen_range(0.0..0.06),
                rng.gen_range(0.0..std::f64::consts::TAU),
            )
        })
        .collect();
    (0..n)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / n as f64;
            let r = r0
                * (1.0
                    + terms
                        .iter()
                        .map(|(k, a, p)| a * (k * t + p).sin())
                        .sum::<f64>());
            [r * t.cos(), r * t.sin()]
        })
        .collect()
}

/// Koch snowflake of side `side_m` after `levels` subdivisions, open, counter-clockwise.
pub fn koch(side_m: f64, levels: usize) -> Vec<[f64; 2]> {
    let h = side_m * 3f64.sqrt() / 2.0;
    let mut pts = vec![[0.0, 0.0], [side_m, 0.0], [side_m / 2.0, h]];
    for _ in 0..levels {
        let n = pts.len();
        let mut next = Vec::with_capacity(4 * n);
        for i in 0..n {
            let a = pts[i];
            let b = pts[(i + 1) % n];
            let d = [(b[0] - a[0]) / 3.0, (b[1] - a[1]) / 3.0];
            let p1 = [a[0] + d[0], a[1] + d[1]];
            let p2 = [a[0] + 2.0 * d[0], a[1] + 2.0 * d[1]];
            // Outward bump: to the right of a counter-clockwise ring.
            let (c, s) = ((-60f64).to_radians().cos(), (-60f64).to_radians().sin());
            let peak = [p1[0] + c * d[0] - s * d[1], p1[1] + s * d[0] + c * d[1]];
            next.extend([a, p1, peak, p2]);
        }
        pts = next;
    }
    pts
}
