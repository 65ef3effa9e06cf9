//! Marching squares with consistent saddles and land on the left.
//!
//! Accuracy on a coverage field: where the coast crosses a fractional cell next to a full or
//! empty one, linear interpolation puts the crossing up to 0.086 cell off along the edge
//! (`(a − ½)(1 − a) / a` for coverage `a`), with no bias over coast positions; coasts within
//! 25° of the edge's direction (many fractional cells in a row) stay within 0.015 cell (measured
//! on exact coverages). Perpendicular to the coast this is at most 0.086 cell. (A mass-conserving crossing
//! `t = a + b − ½` is exact for coasts across the edge but poor for coasts along it; not used.)
//!
//! The field is sampled at cell centres and padded with one ring of sea (value 0) so every
//! contour closes. Each square of four neighbouring centres gets directed segments from the
//! edge where land is left (walking the square counter-clockwise) to an edge where land is
//! entered, so land is always on the left of a segment: exteriors are counter-clockwise and holes
//! clockwise, and every crossed edge has exactly one incoming and one outgoing segment, so the
//! segments chain into closed rings without any search.
//!
//! Saddles (land on one diagonal only) are resolved by the average of the four corners: at or
//! above the level the land corners are joined through the square's centre, below it they are
//! separated. The rule depends only on the square, so neighbouring squares never disagree, and
//! two rings never cross or share a point (each crossing lies on its own edge, held a hair
//! ([`EDGE_T_MIN`]) away from the edge's ends). This is written here rather than taken from the
//! `contour` crate, which follows d3-contour's fixed saddle table (no centre test), returns
//! geo-types of its own version and assembles polygons with its own winding and hole rules.

use crate::method::raster::Raster;

/// Crossings are kept this fraction of an edge away from the lattice points, so that rings of a
/// field exactly at the level at a point stay apart.
pub const EDGE_T_MIN: f64 = 1e-4;

const NONE: u32 = u32::MAX;

/// Closed rings (first point not repeated) in the raster's frame, metres, land on the left.
///
/// `level` must lie strictly above 0 (the padding value); NaN cells count as sea.
///
/// ```
/// use atoll::method::coastline::march::march;
/// use atoll::method::raster::{GridSpec, Raster};
/// let spec = GridSpec { origin_x_m: 0.0, origin_y_m: 0.0, cell_size_m: 1.0, cols: 3, rows: 3 };
/// let mut f = Raster::filled(spec, 0.0f32);
/// f.data[4] = 1.0; // the middle cell, centre (1.5, 1.5) m
/// let rings = march(&f, 0.5);
/// assert_eq!(rings.len(), 1);
/// assert_eq!(rings[0].len(), 4); // a diamond through the mid-points to its neighbours
/// ```
pub fn march(field: &Raster<f32>, level: f64) -> Vec<Vec<[f64; 2]>> {
    let spec = field.spec;
    let (cols, rows) = (spec.cols, spec.rows);
    if cols == 0 || rows == 0 || field.data.len() != cols * rows {
        return Vec::new();
    }
    let w = cols + 2;
    let h = rows + 2;
    let Ok(_) = u32::try_from(2 * w * h) else {
        return Vec::new();
    };
    let mut v = vec![0.0f64; w * h];
    for r in 0..rows {
        let src = &field.data[r * cols..(r + 1) * cols];
        let dst = &mut v[(r + 1) * w + 1..(r + 1) * w + 1 + cols];
        for (d, &s) in dst.iter_mut().zip(src) {
            *d = if s.is_nan() { 0.0 } else { f64::from(s) };
        }
    }
    let inside = |k: usize| v[k] >= level;
    let hedge = |i: usize, j: usize| (j * w + i) as u32;
    let vedge = |i: usize, j: usize| (w * h + j * w + i) as u32;

    let mut next = vec![NONE; 2 * w * h];
    let mut starts = Vec::new();
    for j in 0..h - 1 {
        for i in 0..w - 1 {
            let ka = j * w + i;
            let kd = ka + w;
            let ins = [inside(ka), inside(ka + 1), inside(kd + 1), inside(kd)];
            let case = ins.iter().fold(0u8, |acc, &b| (acc << 1) | u8::from(b));
            if case == 0 || case == 0b1111 {
                continue;
            }
            // Edges in counter-clockwise order S (a→b), E (b→c), N (c→d), W (d→a).
            let edges = [hedge(i, j), vedge(i + 1, j), hedge(i, j + 1), vedge(i, j)];
            // kind: +1 exit (land → sea walking CCW), -1 entry, 0 no crossing.
            let mut kind = [0i8; 4];
            for e in 0..4 {
                let (p, q) = (ins[e], ins[(e + 1) % 4]);
                kind[e] = match (p, q) {
                    (true, false) => 1,
                    (false, true) => -1,
                    _ => 0,
                };
            }
            let crossings = kind.iter().filter(|&&k| k != 0).count();
            let joined = crossings == 4 && {
                let mean = 0.25 * (v[ka] + v[ka + 1] + v[kd + 1] + v[kd]);
                mean >= level
            };
            for e in 0..4 {
                if kind[e] != 1 {
                    continue;
                }
                let target = if crossings == 2 || joined {
                    (1..4).map(|d| (e + d) % 4).find(|&f| kind[f] == -1)
                } else {
                    (1..4).map(|d| (e + 4 - d) % 4).find(|&f| kind[f] == -1)
                };
                if let Some(f) = target {
                    next[edges[e] as usize] = edges[f];
                    starts.push(edges[e]);
                }
            }
        }
    }

    let s = spec.cell_size_m;
    let point = |edge: u32| -> [f64; 2] {
        let e = edge as usize;
        let (vertical, k) = if e >= w * h {
            (true, e - w * h)
        } else {
            (false, e)
        };
        let (i, j) = (k % w, k / w);
        let k1 = if vertical { k + w } else { k + 1 };
        let (v0, v1) = (v[k], v[k1]);
        let t = ((level - v0) / (v1 - v0)).clamp(EDGE_T_MIN, 1.0 - EDGE_T_MIN);
        let t = if t.is_finite() { t } else { 0.5 };
        let (gx, gy) = if vertical {
            (i as f64, j as f64 + t)
        } else {
            (i as f64 + t, j as f64)
        };
        [
            spec.origin_x_m + (gx - 0.5) * s,
            spec.origin_y_m + (gy - 0.5) * s,
        ]
    };

    let mut rings = Vec::new();
    for start in starts {
        if next[start as usize] == NONE {
            continue;
        }
        let mut ring = Vec::new();
        let mut e = start;
        loop {
            let n = next[e as usize];
            if n == NONE {
                break;
            }
            ring.push(point(e));
            next[e as usize] = NONE;
            e = n;
            if e == start {
                break;
            }
        }
        if ring.len() >= 3 {
            rings.push(ring);
        }
    }
    rings
}
