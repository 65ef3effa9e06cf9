//! A static, implicit, balanced k-d tree: exact k-nearest neighbour queries over
//! points of `D` coordinates, for the outlier filter ([`crate::method::cloud::outliers`]) and for the
//! mean spacing of the area rule where its cell grid would not pay ([`crate::method::cloud::cell_grid`]).
//!
//! Why hand-written rather than `rstar` or `kiddo`: the outlier filter's eight neighbours of each
//! of the 0.98 M island points of the 10 M-point bench scene took 5.3 s through `rstar`'s
//! `nearest_neighbor_iter_with_distance_2` (a binary heap of tree nodes and points per query) and
//! take a tenth of that here (docs/performance.md); `kiddo` 6 would add a dozen crates for two
//! queries. A tree built by median splits stays O(n log n) whatever the distribution (dense
//! clusters and exact duplicates happen in merged reconstructions), where a uniform grid hash goes
//! quadratic in the points of one cell.
//!
//! Distances are squared and computed in the points' own scalar type, adding the coordinates'
//! squared differences in axis order from zero, so they are the same numbers `rstar` computes.
//! Units are the points' (local ENU metres in atoll).

use rayon::prelude::*;
use std::cmp::Ordering;
use std::ops::{Add, Mul, Sub};

/// Points per leaf: small leaves prune well, large ones save recursion.
const LEAF_POINTS: usize = 12;

/// Subtrees larger than this are built in parallel.
const PARALLEL_BUILD_POINTS: usize = 1 << 16;

/// A coordinate type of the tree: `f32` or `f64`.
pub trait Scalar:
    Copy + PartialOrd + Send + Sync + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self>
{
    /// Zero.
    const ZERO: Self;
    /// Positive infinity.
    const INFINITY: Self;
    /// IEEE 754 total order (as `f64::total_cmp`).
    fn total_order(&self, other: &Self) -> Ordering;
}

impl Scalar for f32 {
    const ZERO: Self = 0.0;
    const INFINITY: Self = f32::INFINITY;
    fn total_order(&self, other: &Self) -> Ordering {
        self.total_cmp(other)
    }
}

impl Scalar for f64 {
    const ZERO: Self = 0.0;
    const INFINITY: Self = f64::INFINITY;
    fn total_order(&self, other: &Self) -> Ordering {
        self.total_cmp(other)
    }
}

/// One stored point and its index in the input.
#[derive(Debug, Clone, Copy)]
struct Entry<T, const D: usize> {
    p: [T; D],
    id: u32,
}

/// An implicit balanced k-d tree: the points are reordered so that every range `lo..hi` of more
/// than twelve points has its pivot at `mid = lo + (hi - lo) / 2`, splitting on axis
/// `depth % D`: `pts[lo..mid]` are not above and `pts[mid + 1..hi]` not below the pivot's
/// coordinate. The pivot stays in place while the two sides are arranged.
///
/// Coordinates must be finite (callers filter the rest out).
///
/// ```
/// use atoll::method::cloud::kdtree::KdTree;
/// // Four points in local ENU metres; the two nearest to the origin are 1 m and 2 m away.
/// let pts = vec![[3.0f32, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 2.0], [5.0, 5.0, 5.0]];
/// let tree = KdTree::build(pts);
/// let mut d2 = Vec::new();
/// tree.k_nearest_sq([0.0, 0.0, 0.0], 2, &mut d2);
/// assert_eq!(d2, [1.0, 4.0]);
/// ```
#[derive(Debug, Clone)]
pub struct KdTree<T, const D: usize> {
    pts: Vec<Entry<T, D>>,
}

impl<T: Scalar, const D: usize> KdTree<T, D> {
    /// Builds the tree (in parallel above 65,536 points). At most `u32::MAX` points.
    pub fn build(points: Vec<[T; D]>) -> Self {
        let mut pts: Vec<Entry<T, D>> = points
            .into_iter()
            .enumerate()
            .map(|(i, p)| Entry { p, id: i as u32 })
            .collect();
        arrange(&mut pts, 0);
        KdTree { pts }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.pts.len()
    }

    /// True when the tree holds no point.
    pub fn is_empty(&self) -> bool {
        self.pts.is_empty()
    }

    /// The point stored at tree position `i` (`0..len()`) and its index in the input.
    pub fn point(&self, i: usize) -> ([T; D], usize) {
        let e = &self.pts[i];
        (e.p, e.id as usize)
    }

    /// The `k` smallest squared distances from `q` to the tree's points (a stored point equal
    /// to `q` counts, at 0), ascending, in `out` (cleared first; fewer when the tree is smaller).
    pub fn k_nearest_sq(&self, q: [T; D], k: usize, out: &mut Vec<T>) {
        out.clear();
        if k > 0 {
            self.k_nearest(0, self.pts.len(), 0, &q, k, out);
        }
    }

    fn k_nearest(
        &self,
        lo: usize,
        hi: usize,
        depth: usize,
        q: &[T; D],
        k: usize,
        out: &mut Vec<T>,
    ) {
        if hi - lo <= LEAF_POINTS {
            for e in &self.pts[lo..hi] {
                offer(out, k, dist_sq(q, &e.p));
            }
            return;
        }
        let mid = lo + (hi - lo) / 2;
        let pivot = self.pts[mid].p;
        let axis = depth % D;
        let gap = q[axis] - pivot[axis];
        let (near, far) = halves(gap, lo, mid, hi);
        self.k_nearest(near.0, near.1, depth + 1, q, k, out);
        // The pivot after the near side: offered on the way down, the pivots of every level
        // filled `out` with far distances before the first leaf, and pruned nothing.
        offer(out, k, dist_sq(q, &pivot));
        // A point on the far side is at least `gap` away along this axis (rounding keeps that
        // order), so none there can beat the k-th distance unless `gap²` is below it.
        if out.len() < k || gap * gap < out[k - 1] {
            self.k_nearest(far.0, far.1, depth + 1, q, k, out);
        }
    }
}

/// The side of the pivot `q` is on first, then the other, as index ranges.
#[inline]
fn halves<T: Scalar>(gap: T, lo: usize, mid: usize, hi: usize) -> ((usize, usize), (usize, usize)) {
    if gap < T::ZERO {
        ((lo, mid), (mid + 1, hi))
    } else {
        ((mid + 1, hi), (lo, mid))
    }
}

/// Keeps `d` among the `k` smallest in the ascending `out` (a distance equal to the k-th one
/// changes no value kept, so it is not taken).
#[inline]
pub(crate) fn offer<T: Scalar>(out: &mut Vec<T>, k: usize, d: T) {
    if out.len() == k {
        if d.partial_cmp(&out[k - 1]) != Some(Ordering::Less) {
            return;
        }
        out.pop();
    }
    let at = out.partition_point(|x| *x <= d);
    out.insert(at, d);
}

/// Squared distance, the squares added in axis order from zero (as `rstar` does).
#[inline]
pub(crate) fn dist_sq<T: Scalar, const D: usize>(a: &[T; D], b: &[T; D]) -> T {
    let mut s = T::ZERO;
    for c in 0..D {
        let d = a[c] - b[c];
        s = d * d + s;
    }
    s
}

/// Reorders `pts` into the implicit tree layout described on [`KdTree`].
fn arrange<T: Scalar, const D: usize>(pts: &mut [Entry<T, D>], depth: usize) {
    if pts.len() <= LEAF_POINTS {
        return;
    }
    let mid = pts.len() / 2;
    let axis = depth % D;
    pts.select_nth_unstable_by(mid, |a, b| a.p[axis].total_order(&b.p[axis]));
    let (left, rest) = pts.split_at_mut(mid);
    let right = &mut rest[1..];
    if left.len() + right.len() > PARALLEL_BUILD_POINTS {
        rayon::join(|| arrange(left, depth + 1), || arrange(right, depth + 1));
    } else {
        arrange(left, depth + 1);
        arrange(right, depth + 1);
    }
}

/// For every point of `tree`, in input order, `f` of its `k` smallest squared distances to the
/// tree's points (itself included, at 0), ascending; the queries run in parallel in tree order.
///
/// ```
/// use atoll::method::cloud::kdtree::{for_each_k_nearest, KdTree};
/// let tree = KdTree::build(vec![[0.0f64, 0.0], [1.0, 0.0], [3.0, 0.0]]);
/// let second: Vec<f64> = for_each_k_nearest(&tree, 2, |d2| d2[1]);
/// assert_eq!(second, [1.0, 1.0, 4.0]);
/// ```
pub fn for_each_k_nearest<T: Scalar, const D: usize, R, F>(
    tree: &KdTree<T, D>,
    k: usize,
    f: F,
) -> Vec<R>
where
    R: Send + Copy + Default,
    F: Fn(&[T]) -> R + Sync,
{
    let in_tree_order: Vec<(u32, R)> = tree
        .pts
        .par_iter()
        .map_init(Vec::new, |d2, e| {
            tree.k_nearest_sq(e.p, k, d2);
            (e.id, f(d2))
        })
        .collect();
    let mut out = vec![R::default(); tree.len()];
    for (id, r) in in_tree_order {
        out[id as usize] = r;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn brute_k(points: &[[f32; 3]], q: [f32; 3], k: usize) -> Vec<f32> {
        let mut d: Vec<f32> = points.iter().map(|p| dist_sq(&q, p)).collect();
        d.sort_by(f32::total_cmp);
        d.truncate(k);
        d
    }

    /// Clusters of very different sizes, a thin line and exact copies (merged reconstructions).
    fn awkward_cloud(seed: u64) -> Vec<[f32; 3]> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut pts = Vec::new();
        for c in 0..5 {
            let centre = [rng.gen_range(0.0..500.0f32), rng.gen_range(0.0..500.0), 5.0];
            let r = 10f32.powi(c - 2);
            for _ in 0..(80 * (c + 1)) {
                pts.push([
                    centre[0] + r * rng.gen_range(-1.0..1.0f32),
                    centre[1] + r * rng.gen_range(-1.0..1.0f32),
                    centre[2] + r * rng.gen_range(-1.0..1.0f32),
                ]);
            }
        }
        for k in 0..150 {
            pts.push([250.0, k as f32 * 0.37, 1.0]);
        }
        for k in 0..60 {
            let copy = pts[k * 13];
            pts.push(copy);
        }
        pts
    }

    #[test]
    fn k_nearest_matches_brute_force_bit_for_bit() {
        for seed in [1, 2, 3] {
            let pts = awkward_cloud(seed);
            let tree = KdTree::build(pts.clone());
            let mut rng = ChaCha8Rng::seed_from_u64(seed + 100);
            let mut out = Vec::new();
            for k in [1, 2, 9, 40, pts.len() + 5] {
                for i in (0..pts.len()).step_by(7) {
                    // Stored points (with their copies) and points between them.
                    let jitter = if i % 2 == 0 {
                        0.0
                    } else {
                        rng.gen_range(-3.0..3.0f32)
                    };
                    let q = pts[i].map(|v| v + jitter);
                    tree.k_nearest_sq(q, k, &mut out);
                    assert_eq!(out, brute_k(&pts, q, k), "seed {seed}, k {k}, point {i}");
                }
            }
        }
    }

    #[test]
    fn nearest_other_matches_brute_force_and_ids_map_back() {
        let pts = awkward_cloud(9);
        let tree = KdTree::build(pts.clone());
        for i in 0..tree.len() {
            let (p, id) = tree.point(i);
            assert_eq!(p, pts[id]);
        }
        // The second of each point's two nearest stored points is its nearest other point.
        let firsts = for_each_k_nearest(&tree, 2, |d2| d2[1]);
        for (id, d) in firsts.iter().enumerate() {
            let brute = pts
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != id)
                .map(|(_, o)| dist_sq(&pts[id], o))
                .fold(f32::INFINITY, f32::min);
            assert_eq!(*d, brute, "point {id}");
            assert_eq!(*d, brute_k(&pts, pts[id], 2)[1], "point {id}");
        }
    }

    #[test]
    fn empty_and_single_point() {
        let tree: KdTree<f64, 2> = KdTree::build(Vec::new());
        let mut out = vec![1.0];
        tree.k_nearest_sq([0.0, 0.0], 3, &mut out);
        assert!(out.is_empty() && tree.is_empty());
        let one = KdTree::build(vec![[2.0f64, 0.0]]);
        one.k_nearest_sq([0.0, 0.0], 3, &mut out);
        assert_eq!(out, [4.0]);
    }
}
