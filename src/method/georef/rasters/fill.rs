//! Gap filling by natural-neighbour (Sibson) interpolation on a Delaunay triangulation (spade) of
//! the occupied cells' centres. Sibson's interpolant reproduces linear fields exactly; queries
//! outside the occupied cells' convex hull take the nearest occupied cell's values.

use crate::method::raster::GridSpec;
use rayon::prelude::*;
use spade::{DelaunayTriangulation, HasPosition, HierarchyHintGenerator, Point2, Triangulation};

/// One occupied cell in the triangulation: its centre and where its values are in `known`
/// (an index rather than the values: 24 bytes a vertex instead of 48, which at 100 M points is
/// a few hundred MB of the gap filling's peak).
#[derive(Debug, Clone, Copy)]
struct Site {
    /// Cell centre in cell units (col + 0.5, row + 0.5): well conditioned for spade.
    position: Point2<f64>,
    /// Index into `known`.
    known: u32,
}

impl HasPosition for Site {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.position
    }
}

/// Interpolated values at the `gaps` (cell indices) from the `known` cells (index, height,
/// colour). Returns, for each gap in order, (height, colour), or `None` when `known` is empty
/// or the triangulation cannot be built.
pub(crate) fn natural_neighbour(
    grid: GridSpec,
    known: &[(usize, f64, [f64; 3])],
    gaps: &[usize],
) -> Option<Vec<(f64, [f64; 3])>> {
    // `RastersConfig::max_cells` (200 M by default) keeps the count far below `u32::MAX`.
    if known.is_empty() || u32::try_from(known.len()).is_err() {
        return None;
    }
    let sites: Vec<Site> = known
        .iter()
        .enumerate()
        .map(|(k, &(i, _, _))| Site {
            position: centre(grid, i),
            known: k as u32,
        })
        .collect();
    let values = |s: &Site| {
        let (_, h, c) = known[s.known as usize];
        (h, c)
    };
    // A hierarchy of coarser triangulations locates each query in O(log n); the default
    // last-used-vertex hint is shared by the threads, so parallel queries walked far.
    let tri: DelaunayTriangulation<Site, (), (), (), HierarchyHintGenerator<f64>> =
        DelaunayTriangulation::bulk_load(sites).ok()?;
    let out = gaps
        .par_iter()
        .map_init(
            || (tri.natural_neighbor(), Vec::new()),
            |(nn, weights), &gap| {
                let q = centre(grid, gap);
                nn.get_weights(q, weights);
                let (mut h, mut c) = (0.0, [0.0; 3]);
                if weights.is_empty() {
                    if let Some(v) = tri.nearest_neighbor(q) {
                        return values(v.data());
                    }
                }
                for &(v, w) in weights.iter() {
                    let (height_m, color) = values(tri.vertex(v).data());
                    h += w * height_m;
                    for (ck, dk) in c.iter_mut().zip(color) {
                        *ck += w * dk;
                    }
                }
                (h, c)
            },
        )
        .collect();
    Some(out)
}

fn centre(grid: GridSpec, index: usize) -> Point2<f64> {
    let cols = grid.cols.max(1);
    Point2::new((index % cols) as f64 + 0.5, (index / cols) as f64 + 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproduces_a_plane_and_falls_back_outside_the_hull() {
        let grid = GridSpec {
            origin_x_m: 0.0,
            origin_y_m: 0.0,
            cell_size_m: 1.0,
            cols: 20,
            rows: 20,
        };
        let plane = |i: usize| 3.0 + 0.25 * (i % 20) as f64 - 0.5 * (i / 20) as f64;
        let gaps: Vec<usize> = vec![5 * 20 + 5, 5 * 20 + 6, 10 * 20 + 12, 19 * 20 + 19];
        // Known: everything in rows/cols 0..=15 except the gaps.
        let known: Vec<(usize, f64, [f64; 3])> = (0..400)
            .filter(|i| i % 20 <= 15 && i / 20 <= 15 && !gaps.contains(i))
            .map(|i| (i, plane(i), [plane(i); 3]))
            .collect();
        let out = natural_neighbour(grid, &known, &gaps).unwrap();
        for (g, (h, c)) in gaps.iter().zip(&out).take(3) {
            assert!((h - plane(*g)).abs() < 1e-9, "{g}: {h}");
            assert!((c[1] - plane(*g)).abs() < 1e-9);
        }
        // (19, 19) is outside the hull of 0..=15: nearest known cell is (15, 15).
        assert!((out[3].0 - plane(15 * 20 + 15)).abs() < 1e-12);
        assert!(natural_neighbour(grid, &[], &gaps).is_none());
    }
}
