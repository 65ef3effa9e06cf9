//! Scan-line rasterisation of polygons onto a grid: a cell is inside when its centre is, by the
//! even-odd rule over every ring (exteriors and holes), so holes come out empty.
//!
//! Each edge is visited once and gives the x of its crossing with every row-centre line it spans
//! (half-open in y, so a vertex on a centre line is counted once); each row then fills between
//! sorted crossing pairs. Cost: O(edges + crossings + cells).

use crate::method::raster::{GridSpec, Raster};
use geo::{LineString, MultiPolygon};
use rayon::prelude::*;

/// 1 for each cell whose centre lies inside `polygons` (same planar frame as `grid`), 0 elsewhere.
///
/// ```
/// use atoll::method::georef::rasters::footprint::rasterize;
/// use atoll::method::raster::GridSpec;
/// use geo::{polygon, MultiPolygon};
/// // A 4 m × 2 m rectangle on a 1 m grid (metres, any planar CRS).
/// let sq = polygon![(x: 1.0, y: 1.0), (x: 5.0, y: 1.0), (x: 5.0, y: 3.0), (x: 1.0, y: 3.0)];
/// let grid = GridSpec { origin_x_m: 0.0, origin_y_m: 0.0, cell_size_m: 1.0, cols: 6, rows: 4 };
/// let fp = rasterize(&MultiPolygon(vec![sq]), grid);
/// assert_eq!(fp.data.iter().filter(|v| **v == 1).count(), 8);
/// ```
pub fn rasterize(polygons: &MultiPolygon<f64>, grid: GridSpec) -> Raster<u8> {
    let mut out = Raster::filled(grid, 0u8);
    if grid.is_empty() {
        return out;
    }
    let mut crossings: Vec<Vec<f64>> = vec![Vec::new(); grid.rows];
    let s = grid.cell_size_m;
    let rings = polygons
        .0
        .iter()
        .flat_map(|p| std::iter::once(p.exterior()).chain(p.interiors()));
    for ring in rings {
        add_ring(ring, grid, &mut crossings);
    }
    out.data
        .par_chunks_mut(grid.cols)
        .zip(crossings.par_iter_mut())
        .for_each(|(row, xs)| {
            xs.sort_by(f64::total_cmp);
            for pair in xs.chunks_exact(2) {
                let c0 = first_col_at_or_after(pair[0], grid.origin_x_m, s);
                let c1 = first_col_at_or_after(pair[1], grid.origin_x_m, s);
                let (c0, c1) = (c0.min(grid.cols), c1.min(grid.cols));
                for v in row.get_mut(c0..c1).into_iter().flatten() {
                    *v ^= 1;
                }
            }
        });
    out
}

/// Index of the first cell whose centre is at or after `x_m` (0 when before the grid).
fn first_col_at_or_after(x_m: f64, origin_m: f64, s: f64) -> usize {
    let c = ((x_m - origin_m) / s - 0.5).ceil();
    if c > 0.0 {
        c as usize
    } else {
        0
    }
}

fn add_ring(ring: &LineString<f64>, grid: GridSpec, crossings: &mut [Vec<f64>]) {
    let s = grid.cell_size_m;
    for line in ring.lines() {
        let (a, b) = (line.start, line.end);
        if !(a.x.is_finite() && a.y.is_finite() && b.x.is_finite() && b.y.is_finite()) {
            continue;
        }
        let (lo, hi) = if a.y <= b.y { (a, b) } else { (b, a) };
        // Rows whose centre y satisfies lo.y <= y < hi.y.
        let r0 = first_col_at_or_after(lo.y, grid.origin_y_m, s).min(grid.rows);
        let r1 = first_col_at_or_after(hi.y, grid.origin_y_m, s).min(grid.rows);
        for (r, xs) in crossings.iter_mut().enumerate().take(r1).skip(r0) {
            let y = grid.origin_y_m + (r as f64 + 0.5) * s;
            let t = (y - lo.y) / (hi.y - lo.y);
            xs.push(lo.x + t * (hi.x - lo.x));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geo::{Contains, Coord, Point, Polygon};
    use rand::{Rng, SeedableRng};

    /// A star-shaped random ring around (cx, cy).
    fn star(rng: &mut impl Rng, cx: f64, cy: f64, r: f64, n: usize) -> LineString<f64> {
        let mut pts: Vec<Coord<f64>> = (0..n)
            .map(|i| {
                let a = i as f64 / n as f64 * std::f64::consts::TAU;
                let rr = r * rng.gen_range(0.5..1.0);
                Coord {
                    x: cx + rr * a.cos(),
                    y: cy + rr * a.sin(),
                }
            })
            .collect();
        pts.push(pts[0]);
        LineString(pts)
    }

    #[test]
    fn matches_brute_force_point_in_polygon() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for trial in 0..5 {
            let outer = star(&mut rng, 50.3, 40.7, 35.0, 40 + trial * 7);
            let hole = star(&mut rng, 50.3, 40.7, 9.0, 12);
            let islet = star(&mut rng, 95.0, 85.0, 8.0, 9);
            let mp = MultiPolygon(vec![
                Polygon::new(outer, vec![hole]),
                Polygon::new(islet, vec![]),
            ]);
            let grid = GridSpec {
                origin_x_m: 3.0,
                origin_y_m: -1.5,
                cell_size_m: 0.75 + trial as f64 * 0.1,
                cols: 150,
                rows: 140,
            };
            let fp = rasterize(&mp, grid);
            for row in 0..grid.rows {
                for col in 0..grid.cols {
                    let c = grid.cell_centre(col, row);
                    let want = mp.contains(&Point::new(c[0], c[1])) as u8;
                    assert_eq!(fp.data[grid.index(col, row)], want, "{trial} {col} {row}");
                }
            }
        }
    }
}
