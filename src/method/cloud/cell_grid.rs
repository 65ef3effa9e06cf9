//! Exact nearest-other-point distances of every point of a 2-d set, on a uniform grid of cells,
//! for the mean spacing of the area rule ([`crate::method::area::mean_nn_spacing_m`]).
//!
//! Why a grid beside the k-d tree of [`crate::method::cloud::kdtree`]: the area stage takes the mean
//! spacing of four island point sets (the paper's, the headline's and the two rule bounds') of
//! about a million points each. On one core, through the tree (its median splits, then a descent
//! from the root per point) a set of the 10 M-point bench scene took 0.37 s; sorted by cell, with
//! a search of the 3 × 3 cells around each point, it takes 0.16-0.19 s (docs/performance.md).
//! The grid alone goes quadratic where many points share a cell (dense clusters, exact copies)
//! and slow where a point is far from every other, so both cases go to the tree: the whole set
//! when the cells are crowded, and single points when their search would compare more than
//! [`MAX_SCANNED`] points. Either way every distance is the exact minimum, computed as the tree
//! computes it.

use crate::method::cloud::kdtree::{dist_sq, for_each_k_nearest, offer, KdTree};
use rayon::prelude::*;
use std::sync::OnceLock;

/// Mean points per cell of the bounding box the cell size aims at.
const POINTS_PER_CELL: f64 = 2.0;

/// Above this mean of the squared cell counts per point the cells are too crowded (a point
/// compares itself with about nine cells' worth of points) and the tree takes the whole set.
const MAX_CROWDING: f64 = 48.0;

/// At most this many cells a point when the cells are refined to the occupied part of the box.
const MAX_CELLS_PER_POINT: f64 = 8.0;

/// Points a single search may compare before the tree takes that point (a stray far from every
/// other point, or one beside a crowd).
pub const MAX_SCANNED: usize = 1 << 14;

/// Every this many points are counted to choose the cell size.
const SAMPLE_STRIDE: usize = 16;

/// Points per parallel task.
const CHUNK: usize = 4096;

/// Relative margin on a square's lower bound, far above the rounding of cell assignment and of
/// squared distances, so that stopping early never loses a nearer point.
const BOUND_SLACK: f64 = 1e-9;

/// Squared distance from every point to its nearest other point, in input order, in the points'
/// units squared (m² for local ENU metres): 0 for a point with an exact copy, infinite for a
/// lone point. Coordinates must be finite.
///
/// ```
/// use atoll::method::cloud::cell_grid::nearest_other_sq;
/// // Three points on the east axis, local ENU metres: 1 m, 1 m and 3 m from their nearest.
/// let d2 = nearest_other_sq(&[[0.0, 0.0], [1.0, 0.0], [4.0, 0.0]]);
/// assert_eq!(d2, [1.0, 1.0, 9.0]);
/// ```
pub fn nearest_other_sq(points: &[[f64; 2]]) -> Vec<f64> {
    match CellGrid::build(points) {
        Some(grid) => grid.nearest_other_sq(points),
        None => by_tree(points),
    }
}

/// Every point's nearest other point through the k-d tree, in input order: the second of its two
/// nearest stored points (the first is itself, at 0).
fn by_tree(points: &[[f64; 2]]) -> Vec<f64> {
    let tree = KdTree::build(points.to_vec());
    for_each_k_nearest(&tree, 2, |d2| d2.get(1).copied().unwrap_or(f64::INFINITY))
}

/// The mean over every `stride`-th point of its cell's count among those points, with cells
/// `sqrt(stride)` times wider than `cell_m` (the same points a cell as the whole set at
/// `cell_m`): the crowding the whole set would have, at a sixteenth of the work.
fn sampled_crowding(
    points: &[[f64; 2]],
    stride: usize,
    min: [f64; 2],
    span: [f64; 2],
    cell_m: f64,
) -> f64 {
    let wide_m = cell_m * (stride as f64).sqrt();
    let cols = (span[0] / wide_m) as usize + 1;
    let rows = (span[1] / wide_m) as usize + 1;
    let mut counts = vec![0u32; cols * rows];
    let mut sampled = 0usize;
    for p in points.iter().step_by(stride) {
        counts[cell_index(p, min, wide_m, cols, rows)] += 1;
        sampled += 1;
    }
    counts
        .iter()
        .map(|&k| f64::from(k) * f64::from(k))
        .sum::<f64>()
        / sampled as f64
}

/// The row-major cell of `p` (the same expression wherever a cell is taken).
#[inline]
fn cell_index(p: &[f64; 2], min: [f64; 2], cell_m: f64, cols: usize, rows: usize) -> usize {
    let cx = (((p[0] - min[0]) / cell_m) as usize).min(cols - 1);
    let cy = (((p[1] - min[1]) / cell_m) as usize).min(rows - 1);
    cy * cols + cx
}

/// Points sorted by cell, row by row.
struct CellGrid {
    min: [f64; 2],
    cell_m: f64,
    cols: usize,
    rows: usize,
    /// `start[c]..start[c + 1]` are cell `c`'s points in `sorted`.
    start: Vec<u32>,
    /// The points in cell order, with their input index.
    sorted: Vec<([f64; 2], u32)>,
    /// Points a search may compare before the tree takes its point ([`MAX_SCANNED`]).
    max_scanned: usize,
}

impl CellGrid {
    /// `None` when the grid would not pay: fewer than three points, all points in one place, or
    /// cells too crowded.
    fn build(points: &[[f64; 2]]) -> Option<CellGrid> {
        let n = points.len();
        if n < 3 || n > u32::MAX as usize {
            return None;
        }
        let mut min = [f64::INFINITY; 2];
        let mut max = [f64::NEG_INFINITY; 2];
        for p in points {
            for a in 0..2 {
                min[a] = min[a].min(p[a]);
                max[a] = max[a].max(p[a]);
            }
        }
        let span = [max[0] - min[0], max[1] - min[1]];
        // About POINTS_PER_CELL points a cell of the box, and never more cells than points along
        // a thin box's long side.
        let mut cell_m = (span[0] * span[1] * POINTS_PER_CELL / n as f64)
            .sqrt()
            .max(span[0].max(span[1]) * POINTS_PER_CELL / n as f64);
        if !(cell_m > 0.0 && cell_m.is_finite()) {
            return None;
        }
        // An island fills only part of its box: aim at POINTS_PER_CELL in the occupied cells
        // (a Poisson count of mean m has a mean square per point of 1 + m), within
        // MAX_CELLS_PER_POINT.
        let stride = if n >= 64 * SAMPLE_STRIDE {
            SAMPLE_STRIDE
        } else {
            1
        };
        let occupancy = sampled_crowding(points, stride, min, span, cell_m) - 1.0;
        if occupancy > 2.0 * POINTS_PER_CELL {
            let finer = cell_m * (POINTS_PER_CELL / occupancy).sqrt();
            if (span[0] / finer + 1.0) * (span[1] / finer + 1.0) <= MAX_CELLS_PER_POINT * n as f64 {
                cell_m = finer;
            }
        }
        let cols = (span[0] / cell_m) as usize + 1;
        let rows = (span[1] / cell_m) as usize + 1;
        let cells: Vec<u32> = points
            .par_iter()
            .map(|p| cell_index(p, min, cell_m, cols, rows) as u32)
            .collect();
        // Counts, then their running sum: `start[c]` ends cell c, and after the points are
        // placed from the last one down, begins it.
        let mut start = vec![0u32; cols * rows + 1];
        for &c in &cells {
            start[c as usize] += 1;
        }
        let mut crowding = 0.0;
        let mut sum = 0;
        for s in &mut start {
            crowding += f64::from(*s) * f64::from(*s);
            sum += *s;
            *s = sum;
        }
        if crowding > MAX_CROWDING * n as f64 {
            return None;
        }
        let mut sorted = vec![([0.0; 2], 0u32); n];
        for (i, (&c, p)) in cells.iter().zip(points).enumerate().rev() {
            let at = &mut start[c as usize];
            *at -= 1;
            sorted[*at as usize] = (*p, i as u32);
        }
        Some(CellGrid {
            min,
            cell_m,
            cols,
            rows,
            start,
            sorted,
            max_scanned: MAX_SCANNED,
        })
    }

    /// Every point's nearest other point, in input order.
    fn nearest_other_sq(&self, points: &[[f64; 2]]) -> Vec<f64> {
        let tree: OnceLock<KdTree<f64, 2>> = OnceLock::new();
        let in_cell_order: Vec<f64> = self
            .sorted
            .par_chunks(CHUNK)
            .enumerate()
            .flat_map_iter(|(k, chunk)| {
                let tree = &tree;
                chunk.iter().enumerate().map(move |(j, (q, _))| {
                    self.search(k * CHUNK + j, *q).unwrap_or_else(|| {
                        let mut d2 = Vec::with_capacity(2);
                        tree.get_or_init(|| KdTree::build(points.to_vec()))
                            .k_nearest_sq(*q, 2, &mut d2);
                        // The query itself is among the stored points, at 0.
                        d2[1]
                    })
                })
            })
            .collect();
        let mut out = vec![0.0; points.len()];
        for (d2, (_, id)) in in_cell_order.into_iter().zip(&self.sorted) {
            out[*id as usize] = d2;
        }
        out
    }

    /// The cell `(cx, cy)` holding `q` (x, y), how far `q` is inside it (in cells: the nearest
    /// cell side) and the most rings of cells around it the grid has.
    fn locate(&self, q: [f64; 2]) -> (usize, usize, f64, usize) {
        let fx = (q[0] - self.min[0]) / self.cell_m;
        let fy = (q[1] - self.min[1]) / self.cell_m;
        let cx = (fx as usize).min(self.cols - 1);
        let cy = (fy as usize).min(self.rows - 1);
        let inner = (fx - cx as f64)
            .min(cx as f64 + 1.0 - fx)
            .min(fy - cy as f64)
            .min(cy as f64 + 1.0 - fy)
            .max(0.0);
        let whole = cx.max(self.cols - 1 - cx).max(cy).max(self.rows - 1 - cy);
        (cx, cy, inner, whole)
    }

    /// The nearest other point of the point at `skip` in `sorted`, `q`, through squares of
    /// cells around its own, doubling in radius; `None` when that would compare more than
    /// [`MAX_SCANNED`] points without a certain answer.
    fn search(&self, skip: usize, q: [f64; 2]) -> Option<f64> {
        let (cx, cy, inner, whole) = self.locate(q);
        let mut best = f64::INFINITY;
        let mut scanned = 0;
        let mut r = 1;
        loop {
            let x0 = cx.saturating_sub(r);
            let x1 = (cx + r).min(self.cols - 1);
            for y in cy.saturating_sub(r)..=(cy + r).min(self.rows - 1) {
                // A row of the square: its cells are contiguous in `sorted`.
                let row = y * self.cols;
                scanned += self.scan(row + x0, row + x1 + 1, skip, q, &mut best);
            }
            // Points outside the square are at least this far from q.
            let bound = (r as f64 + inner) * self.cell_m * (1.0 - BOUND_SLACK);
            if best <= bound * bound || r >= whole {
                return Some(best);
            }
            if scanned > self.max_scanned {
                return None;
            }
            r *= 2;
        }
    }

    /// Offers the points of cells `c0..c1`; returns how many there were.
    #[inline]
    fn scan(&self, c0: usize, c1: usize, skip: usize, q: [f64; 2], best: &mut f64) -> usize {
        let (lo, hi) = (self.start[c0] as usize, self.start[c1] as usize);
        for (j, (p, _)) in self.sorted[lo..hi].iter().enumerate() {
            // The squares added in axis order from zero, as the tree does.
            let dx = q[0] - p[0];
            let dy = q[1] - p[1];
            let d2 = dy * dy + (dx * dx + 0.0);
            if d2 < *best && lo + j != skip {
                *best = d2;
            }
        }
        hi - lo
    }
}

/// For every point of `points` (finite 3-d coordinates), in input order, `f` of its `k`
/// smallest squared distances to the points (itself included, at 0), ascending: the same
/// numbers as [`for_each_k_nearest`] over a [`KdTree`] of the points (the outlier filter's
/// neighbours, [`crate::method::cloud::outliers`]), found through columns of cells over x and y.
///
/// Each point searches rings of cells around its own, one ring wider at a time, until the k-th
/// distance is no farther than the nearest cell side outside them (a horizontal distance, never
/// more than the 3-d one). Where the cells are crowded (tall structures, exact copies) the
/// whole set goes to the tree, and a search that would compare more than [`MAX_SCANNED`]
/// points sends its point to the tree.
///
/// ```
/// use atoll::method::cloud::cell_grid::for_each_k_nearest_3d;
/// // Three points on the east axis, local ENU metres: each one's two nearest (itself first).
/// let second = for_each_k_nearest_3d(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [3.0, 0.0, 0.0]], 2, |d2| d2[1]);
/// assert_eq!(second, [1.0, 1.0, 4.0]);
/// ```
pub fn for_each_k_nearest_3d<R, F>(points: &[[f32; 3]], k: usize, f: F) -> Vec<R>
where
    R: Send + Copy + Default,
    F: Fn(&[f32]) -> R + Sync,
{
    let xy: Vec<[f64; 2]> = points
        .par_iter()
        .map(|p| [f64::from(p[0]), f64::from(p[1])])
        .collect();
    let grid = (k > 0).then(|| CellGrid::build(&xy)).flatten();
    drop(xy);
    let Some(grid) = grid else {
        return for_each_k_nearest(&KdTree::build(points.to_vec()), k, f);
    };
    // The points in cell order, so that a row of cells is one contiguous run.
    let in_cells: Vec<[f32; 3]> = grid
        .sorted
        .par_iter()
        .map(|(_, id)| points[*id as usize])
        .collect();
    let tree: OnceLock<KdTree<f32, 3>> = OnceLock::new();
    let in_cell_order: Vec<R> = in_cells
        .par_chunks(CHUNK)
        .flat_map_iter(|chunk| {
            let (tree, f, grid, in_cells) = (&tree, &f, &grid, &in_cells);
            let mut d2 = Vec::with_capacity(k + 1);
            chunk.iter().map(move |&q| {
                if !grid.search_k(in_cells, q, k, &mut d2) {
                    tree.get_or_init(|| KdTree::build(points.to_vec()))
                        .k_nearest_sq(q, k, &mut d2);
                }
                f(&d2)
            })
        })
        .collect();
    let mut out = vec![R::default(); points.len()];
    for (r, (_, id)) in in_cell_order.into_iter().zip(&grid.sorted) {
        out[*id as usize] = r;
    }
    out
}

/// Relative margin on a ring's lower bound for `f32` distances: far above their rounding
/// (a few units of 2⁻²⁴) and that of cell assignment.
const BOUND_SLACK_F32: f64 = 1e-5;

impl CellGrid {
    /// The `k` smallest squared 3-d distances from `q` to `in_cells` (the points the grid was
    /// built on, by their x and y, in its cell order), ascending, in `out`, through rings of
    /// cells around `q`'s; false (and `out` unfinished) when that would compare more than
    /// [`MAX_SCANNED`] points without a certain answer.
    fn search_k(&self, in_cells: &[[f32; 3]], q: [f32; 3], k: usize, out: &mut Vec<f32>) -> bool {
        out.clear();
        let (cx, cy, inner, whole) = self.locate([f64::from(q[0]), f64::from(q[1])]);
        let mut scanned = 0;
        let offer_cells = |c0: usize, c1: usize, out: &mut Vec<f32>| {
            let (lo, hi) = (self.start[c0] as usize, self.start[c1] as usize);
            for p in &in_cells[lo..hi] {
                offer(out, k, dist_sq(&q, p));
            }
            hi - lo
        };
        for r in 0..=whole {
            // Ring r: the rows cy ± r whole, and the columns cx ± r of the rows between.
            let (x0, x1) = (cx.saturating_sub(r), (cx + r).min(self.cols - 1));
            let (y0, y1) = (cy.saturating_sub(r), (cy + r).min(self.rows - 1));
            for y in y0..=y1 {
                let row = y * self.cols;
                if r == 0 || y == cy.wrapping_sub(r) || y == cy + r {
                    scanned += offer_cells(row + x0, row + x1 + 1, out);
                } else {
                    if let Some(x) = cx.checked_sub(r) {
                        scanned += offer_cells(row + x, row + x + 1, out);
                    }
                    if cx + r < self.cols {
                        scanned += offer_cells(row + cx + r, row + cx + r + 1, out);
                    }
                }
            }
            // Points outside the rings so far are at least this far from q.
            let bound = (r as f64 + inner) * self.cell_m * (1.0 - BOUND_SLACK_F32);
            if out.len() == k && f64::from(out[k - 1]) <= bound * bound {
                return true;
            }
            if scanned > self.max_scanned {
                return false;
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn brute(points: &[[f64; 2]]) -> Vec<f64> {
        (0..points.len())
            .map(|i| {
                let q = points[i];
                points
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| *j != i)
                    .map(|(_, p)| {
                        let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
                        dy * dy + (dx * dx + 0.0)
                    })
                    .fold(f64::INFINITY, f64::min)
            })
            .collect()
    }

    /// Uniform points, a dense blob, a thin line, far strays and exact copies.
    fn awkward(seed: u64, n: usize) -> Vec<[f64; 2]> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut pts: Vec<[f64; 2]> = (0..n)
            .map(|_| [rng.gen_range(-300.0..500.0), rng.gen_range(1000.0..1400.0)])
            .collect();
        for _ in 0..n / 10 {
            pts.push([
                40.0 + 1e-3 * rng.gen::<f64>(),
                1200.0 + 1e-3 * rng.gen::<f64>(),
            ]);
        }
        for k in 0..n / 20 {
            pts.push([-250.0 + 0.01 * k as f64, 1100.0]);
        }
        for _ in 0..8 {
            pts.push([
                rng.gen_range(-5000.0..5000.0),
                rng.gen_range(-5000.0..5000.0),
            ]);
        }
        for k in 0..n / 50 {
            let copy = pts[k * 7];
            pts.push(copy);
        }
        pts
    }

    #[test]
    fn matches_brute_force_bit_for_bit() {
        for (seed, n) in [(1, 3), (2, 40), (3, 700), (4, 3000)] {
            let pts = awkward(seed, n);
            assert_eq!(nearest_other_sq(&pts), brute(&pts), "seed {seed}, n {n}");
            // Uniform only: the grid answers (almost) every point itself.
            let uniform = &pts[..n];
            assert!(CellGrid::build(uniform).is_some() || n < 3);
            assert_eq!(
                nearest_other_sq(uniform),
                brute(uniform),
                "seed {seed}, n {n}"
            );
        }
    }

    #[test]
    fn density_gradients_match_brute_force() {
        // Density falling a thousandfold across the box: most sparse points search several
        // squares, and the squares' bounds decide.
        for seed in [6, 7, 8] {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let pts: Vec<[f64; 2]> = (0..4000)
                .map(|_| {
                    let u: f64 = rng.gen();
                    [500.0 * u.powi(4), rng.gen_range(-50.0..50.0)]
                })
                .collect();
            assert_eq!(nearest_other_sq(&pts), brute(&pts), "seed {seed}");
        }
    }

    #[test]
    fn lattices_lines_and_crowds() {
        // A lattice: many ties, points on cell sides.
        let lattice: Vec<[f64; 2]> = (0..900)
            .map(|i| [0.5 * f64::from(i % 30), 0.5 * f64::from(i / 30)])
            .collect();
        assert_eq!(nearest_other_sq(&lattice), brute(&lattice));
        // A vertical line (zero width) and a diagonal one.
        let line: Vec<[f64; 2]> = (0..500).map(|i| [7.0, f64::from(i).powf(1.3)]).collect();
        assert_eq!(nearest_other_sq(&line), brute(&line));
        let diagonal: Vec<[f64; 2]> = (0..500).map(|i| [f64::from(i); 2]).collect();
        assert_eq!(nearest_other_sq(&diagonal), brute(&diagonal));
        // All in one place, then crowded: the tree takes the whole set.
        let same = vec![[3.0, 4.0]; 50];
        assert_eq!(nearest_other_sq(&same), vec![0.0; 50]);
        let mut crowd = vec![[0.0, 0.0]; 400];
        crowd.extend((0..20).map(|i| [f64::from(i) * 10.0, 100.0]));
        assert!(CellGrid::build(&crowd).is_none());
        assert_eq!(nearest_other_sq(&crowd), brute(&crowd));
        // A lone point whose nearest is in the grid's far column, at many grid widths (about
        // half a column a point): its squares must grow to cover the whole grid.
        for crowd in 4..46 {
            let mut pts: Vec<[f64; 2]> = (0..crowd)
                .map(|i| [0.05 * f64::from(i % 5), 0.05 * f64::from(i / 5)])
                .collect();
            pts.push([370.0, 0.1]);
            assert_eq!(nearest_other_sq(&pts), brute(&pts), "crowd {crowd}");
        }
        // Two points, one point, none.
        assert_eq!(nearest_other_sq(&[[0.0, 0.0], [3.0, 4.0]]), [25.0, 25.0]);
        assert_eq!(nearest_other_sq(&[[1.0, 1.0]]), [f64::INFINITY]);
        assert!(nearest_other_sq(&[]).is_empty());
    }

    #[test]
    fn searches_over_budget_go_to_the_tree_and_still_match() {
        // A density gradient; with a budget of 4 points many searches end without a certain
        // answer and go to the tree.
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let pts: Vec<[f64; 2]> = (0..3000)
            .map(|_| {
                let u: f64 = rng.gen();
                [500.0 * u.powi(3), rng.gen_range(0.0..100.0)]
            })
            .collect();
        let mut grid = CellGrid::build(&pts).expect("sparse enough for the grid");
        let expected = brute(&pts);
        assert_eq!(grid.nearest_other_sq(&pts), expected);
        grid.max_scanned = 4;
        let to_tree = (0..pts.len())
            .filter(|&i| grid.search(i, grid.sorted[i].0).is_none())
            .count();
        assert!(to_tree > 20, "only {to_tree} searches over budget");
        assert_eq!(grid.nearest_other_sq(&pts), expected);
    }

    /// The `k` smallest squared 3-d distances of every point by brute force (the same
    /// arithmetic as the tree's), ascending.
    fn brute_k(points: &[[f32; 3]], k: usize) -> Vec<Vec<f32>> {
        points
            .iter()
            .map(|q| {
                let mut d: Vec<f32> = points.iter().map(|p| dist_sq(q, p)).collect();
                d.sort_by(f32::total_cmp);
                d.truncate(k);
                d
            })
            .collect()
    }

    /// Terrain with relief and noise, a tower (a crowd of points over few cells), floaters,
    /// a density gradient and exact copies.
    fn terrain_3d(seed: u64, n: usize, tower: usize) -> Vec<[f32; 3]> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut pts: Vec<[f32; 3]> = (0..n)
            .map(|_| {
                let u: f32 = rng.gen();
                let (x, y) = (300.0 * u * u, rng.gen_range(-40.0..40.0f32));
                [x, y, 0.05 * x.sin() * y + rng.gen_range(-0.1..0.1)]
            })
            .collect();
        for _ in 0..tower {
            pts.push([
                150.0 + rng.gen_range(0.0..0.5),
                rng.gen_range(0.0..0.5),
                rng.gen_range(0.0..60.0),
            ]);
        }
        for _ in 0..n / 100 + 1 {
            pts.push([
                rng.gen_range(-100.0..400.0),
                rng.gen_range(-100.0..100.0),
                rng.gen_range(20.0..300.0),
            ]);
        }
        for i in 0..n / 50 {
            let copy = pts[i * 13 % n.max(1)];
            pts.push(copy);
        }
        pts
    }

    #[test]
    fn k_nearest_3d_matches_brute_force_and_the_tree_bit_for_bit() {
        for (seed, n, tower, k) in [
            (11, 4, 0, 3),
            (12, 500, 0, 9),
            (13, 3000, 0, 9),
            (14, 3000, 40, 5),
            (15, 2000, 2000, 9),
            (16, 3000, 0, 1),
        ] {
            let pts = terrain_3d(seed, n, tower);
            let want = brute_k(&pts, k);
            let got: Vec<Vec<f32>> = {
                let flat = for_each_k_nearest_3d(&pts, k, |d2| {
                    let mut a = [f32::NAN; 16];
                    a[..d2.len()].copy_from_slice(d2);
                    (a, d2.len())
                });
                flat.into_iter().map(|(a, len)| a[..len].to_vec()).collect()
            };
            let same = |a: &Vec<f32>, b: &Vec<f32>| {
                a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
            };
            for (i, (g, w)) in got.iter().zip(&want).enumerate() {
                assert!(same(g, w), "seed {seed}, point {i}: {g:?} against {w:?}");
            }
            let tree = KdTree::build(pts.clone());
            let by_tree: Vec<f32> = for_each_k_nearest(&tree, k, |d2| d2[d2.len() - 1]);
            let by_grid: Vec<f32> = for_each_k_nearest_3d(&pts, k, |d2| d2[d2.len() - 1]);
            assert_eq!(by_grid, by_tree, "seed {seed}");
        }
        // Rows of ties on a lattice, and sets smaller than k.
        let lattice: Vec<[f32; 3]> = (0..900)
            .map(|i| [0.5 * (i % 30) as f32, 0.5 * (i / 30) as f32, 1.0])
            .collect();
        let last = |d2: &[f32]| (d2.len(), d2[d2.len() - 1].to_bits());
        let want: Vec<_> = brute_k(&lattice, 9).iter().map(|d| last(d)).collect();
        assert_eq!(for_each_k_nearest_3d(&lattice, 9, last), want);
        let two = [[0.0, 0.0, 0.0], [3.0, 0.0, 4.0]];
        assert_eq!(
            for_each_k_nearest_3d(&two, 9, last),
            [(2, 25f32.to_bits()); 2]
        );
    }

    #[test]
    fn k_nearest_3d_searches_over_budget_say_so_and_the_rest_match() {
        let pts = terrain_3d(17, 3000, 0);
        let xy: Vec<[f64; 2]> = pts.iter().map(|p| [p[0].into(), p[1].into()]).collect();
        let mut grid = CellGrid::build(&xy).expect("sparse enough for the grid");
        let in_cells: Vec<[f32; 3]> = grid
            .sorted
            .iter()
            .map(|(_, id)| pts[*id as usize])
            .collect();
        let want = brute_k(&in_cells, 9);
        grid.max_scanned = 20;
        let mut d2 = Vec::new();
        let mut over = 0;
        for (q, w) in in_cells.iter().zip(&want) {
            if grid.search_k(&in_cells, *q, 9, &mut d2) {
                assert_eq!(&d2, w);
            } else {
                over += 1;
            }
        }
        assert!(
            over > 20 && over < in_cells.len(),
            "{over} searches over budget"
        );
    }
}
