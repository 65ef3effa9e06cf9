//! Rings into polygons: exteriors, their holes, specks dropped.

use super::boxindex::BoxIndex;
use geo::{Coord, LineString, Polygon};

/// Signed area of an open ring (first point not repeated), positive when counter-clockwise.
pub fn signed_area(ring: &[[f64; 2]]) -> f64 {
    let n = ring.len();
    if n < 3 {
        return 0.0;
    }
    let [ox, oy] = ring[0];
    let mut a = 0.0;
    for k in 0..n {
        let [x0, y0] = ring[k];
        let [x1, y1] = ring[(k + 1) % n];
        a += (x0 - ox) * (y1 - oy) - (x1 - ox) * (y0 - oy);
    }
    0.5 * a
}

/// Whether `p` lies inside the open ring (even-odd rule).
pub fn point_in_ring(p: [f64; 2], ring: &[[f64; 2]]) -> bool {
    let n = ring.len();
    let mut inside = false;
    let mut j = n.wrapping_sub(1);
    for i in 0..n {
        let [xi, yi] = ring[i];
        let [xj, yj] = ring[j];
        if (yi > p[1]) != (yj > p[1]) && p[0] < xj + (p[1] - yj) / (yj - yi) * (xj - xi) {
            inside = !inside;
        }
        j = i;
    }
    inside
}

/// A closed geo ring from an open one.
pub fn to_linestring(ring: &[[f64; 2]]) -> LineString<f64> {
    let mut coords: Vec<Coord<f64>> = ring.iter().map(|&[x, y]| Coord { x, y }).collect();
    if let Some(&first) = coords.first() {
        coords.push(first);
    }
    LineString(coords)
}

/// Polygons from rings with land on the left (counter-clockwise exteriors, clockwise holes, as
/// [`march`](super::march::march) makes them). Each hole goes to the smallest exterior holding
/// it; rings enclosing less than `min_area_m2` are dropped (a dropped hole is filled).
///
/// ```
/// use atoll::method::coastline::assemble::assemble;
/// let outer = vec![[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]];
/// let hole = vec![[2.0, 2.0], [2.0, 8.0], [8.0, 8.0], [8.0, 2.0]];
/// let polys = assemble(vec![outer, hole], 1.0);
/// assert_eq!(polys.len(), 1);
/// assert_eq!(polys[0].interiors().len(), 1);
/// ```
pub fn assemble(rings: Vec<Vec<[f64; 2]>>, min_area_m2: f64) -> Vec<Polygon<f64>> {
    let mut exteriors = Vec::new();
    let mut holes = Vec::new();
    for ring in rings {
        let a = signed_area(&ring);
        if a.abs() < min_area_m2 || a == 0.0 {
            continue;
        }
        let bb = bbox(&ring);
        if a > 0.0 {
            exteriors.push((ring, a, bb));
        } else {
            holes.push((ring, bb));
        }
    }
    let mut owned: Vec<Vec<Vec<[f64; 2]>>> = vec![Vec::new(); exteriors.len()];
    let boxes: Vec<[f64; 4]> = exteriors.iter().map(|e| e.2).collect();
    let index = BoxIndex::new(&boxes);
    for (hole, hb) in holes {
        let p = hole[0];
        let owner = index
            .candidates(p)
            .filter(|&k| contains_bbox(&exteriors[k].2, &hb))
            .filter(|&k| point_in_ring(p, &exteriors[k].0))
            .min_by(|&a, &b| exteriors[a].1.total_cmp(&exteriors[b].1));
        if let Some(k) = owner {
            owned[k].push(hole);
        }
    }
    exteriors
        .into_iter()
        .zip(owned)
        .map(|((ring, _, _), holes)| {
            Polygon::new(
                to_linestring(&ring),
                holes.iter().map(|h| to_linestring(h)).collect(),
            )
        })
        .collect()
}

/// `[min_x, min_y, max_x, max_y]`.
pub fn bbox(ring: &[[f64; 2]]) -> [f64; 4] {
    ring.iter().fold(
        [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ],
        |b, &[x, y]| [b[0].min(x), b[1].min(y), b[2].max(x), b[3].max(y)],
    )
}

fn contains_bbox(outer: &[f64; 4], inner: &[f64; 4]) -> bool {
    outer[0] <= inner[0] && outer[1] <= inner[1] && outer[2] >= inner[2] && outer[3] >= inner[3]
}
