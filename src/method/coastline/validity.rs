//! OGC validity of a polygon set, with this crate's winding convention.
//!
//! # Why not geo's `Validation`
//!
//! Issue 12 asked to use geo's `Validation` trait (geo 0.30 and later) and keep only the
//! winding check here. It is not adopted, for three reasons:
//!
//! 1. **Another rule.** `Validation` follows OGC in letting two rings touch at a point. The
//!    tracer's check ([`check_valid`]) refuses touching rings outright.
//! 2. **Other figures.** The smoother's fallback ([`problem_rings`]) re-smooths every ring that
//!    touches *or* crosses another. Under `Validation`'s rule the rings that only touch at a
//!    point would drop out of that set, which changes the coastline's figures in `report.json`.
//! 3. **Another geo.** atoll is on geo 0.29; `Validation` needs 0.30, an upgrade that touches
//!    every module using geo and is no reason in itself to change the figures.
//!
//! Reconsider when geo is upgraded for its own sake: `Validation` could then replace the
//! degenerate-ring and hole-placement checks while the crossing and winding checks stay.
//!
//! A set is valid when every ring is closed, finite and has no repeated consecutive point; no
//! two segments of any rings meet except consecutive segments of one ring at their shared vertex
//! (without folding back on each other); every hole lies inside its exterior and outside its
//! sibling holes; no polygon lies inside another's interior; and, the convention of this crate,
//! exteriors are counter-clockwise and holes clockwise. Segment pairs are found with a uniform
//! bucket grid, so the check is about linear in the number of vertices.

use super::assemble::{bbox, point_in_ring};
use super::boxindex::BoxIndex;
use geo::kernels::{Kernel, Orientation, RobustKernel};
use geo::{Coord, LineString, Polygon};
use std::collections::BTreeSet;
use std::fmt;

/// A ring of a polygon set: `(polygon, ring)` with ring 0 the exterior and `k ≥ 1` hole `k − 1`.
pub type RingId = (usize, usize);

/// The first reason a polygon set is invalid.
#[derive(Debug, Clone, PartialEq)]
pub enum Invalidity {
    /// A ring is not closed, has fewer than four coordinates, a non-finite or repeated point.
    Degenerate(RingId),
    /// Two rings (or one with itself) cross or touch.
    Crossing(RingId, RingId),
    /// A hole is not inside its exterior, or inside another hole.
    HolePlacement(RingId),
    /// A polygon lies inside another's interior.
    Overlap(usize, usize),
    /// An exterior is not counter-clockwise or a hole not clockwise.
    Winding(RingId),
}

impl fmt::Display for Invalidity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Invalidity::Degenerate(r) => write!(f, "ring {r:?} is degenerate"),
            Invalidity::Crossing(a, b) => write!(f, "rings {a:?} and {b:?} cross or touch"),
            Invalidity::HolePlacement(r) => write!(f, "hole {r:?} is outside its exterior"),
            Invalidity::Overlap(a, b) => write!(f, "polygon {a} lies inside polygon {b}"),
            Invalidity::Winding(r) => write!(f, "ring {r:?} has the wrong winding"),
        }
    }
}

/// `Ok` when `polygons` form a valid set (see the module documentation).
///
/// ```
/// use atoll::method::coastline::check_valid;
/// use geo::polygon;
/// let square = polygon![(x: 0.0, y: 0.0), (x: 4.0, y: 0.0), (x: 4.0, y: 4.0), (x: 0.0, y: 4.0)];
/// assert!(check_valid(&[square]).is_ok());
/// let bow = polygon![(x: 0.0, y: 0.0), (x: 4.0, y: 4.0), (x: 4.0, y: 0.0), (x: 0.0, y: 4.0)];
/// assert!(check_valid(&[bow]).is_err());
/// ```
pub fn check_valid(polygons: &[Polygon<f64>]) -> Result<(), Invalidity> {
    match problems(polygons).into_iter().next() {
        Some(p) => Err(p),
        None => Ok(()),
    }
}

/// The rings involved in any problem (for the smoother's fallback).
pub fn problem_rings(polygons: &[Polygon<f64>]) -> BTreeSet<RingId> {
    let mut out = BTreeSet::new();
    for p in problems(polygons) {
        match p {
            Invalidity::Degenerate(r) | Invalidity::HolePlacement(r) | Invalidity::Winding(r) => {
                out.insert(r);
            }
            Invalidity::Crossing(a, b) => {
                out.insert(a);
                out.insert(b);
            }
            Invalidity::Overlap(a, b) => {
                out.insert((a, 0));
                out.insert((b, 0));
            }
        }
    }
    out
}

fn rings_of(p: &Polygon<f64>) -> impl Iterator<Item = &LineString<f64>> {
    std::iter::once(p.exterior()).chain(p.interiors())
}

fn open(ring: &LineString<f64>) -> Vec<[f64; 2]> {
    let n = ring.0.len().saturating_sub(1);
    ring.0[..n].iter().map(|c| [c.x, c.y]).collect()
}

/// Every problem found.
pub fn problems(polygons: &[Polygon<f64>]) -> Vec<Invalidity> {
    let mut out = Vec::new();
    let mut rings: Vec<(RingId, Vec<[f64; 2]>)> = Vec::new();
    for (pi, p) in polygons.iter().enumerate() {
        for (ri, ring) in rings_of(p).enumerate() {
            let id = (pi, ri);
            let c = &ring.0;
            let closed = c.len() >= 4 && c.first() == c.last();
            let finite = c.iter().all(|q| q.x.is_finite() && q.y.is_finite());
            let repeated = c.windows(2).any(|w| w[0] == w[1]);
            if !closed || !finite || repeated {
                out.push(Invalidity::Degenerate(id));
                continue;
            }
            let o = open(ring);
            let a = super::assemble::signed_area(&o);
            if (ri == 0) != (a > 0.0) {
                out.push(Invalidity::Winding(id));
            }
            rings.push((id, o));
        }
    }
    crossings(&rings, &mut out);
    placement(polygons, &mut out);
    out
}

fn placement(polygons: &[Polygon<f64>], out: &mut Vec<Invalidity>) {
    let opened: Vec<Vec<Vec<[f64; 2]>>> = polygons
        .iter()
        .map(|p| rings_of(p).map(open).collect())
        .collect();
    let ext_boxes: Vec<[f64; 4]> = opened
        .iter()
        .map(|r| bbox(r.first().map_or(&[][..], |v| v)))
        .collect();
    let exteriors = BoxIndex::new(&ext_boxes);
    for (pi, rings) in opened.iter().enumerate() {
        let Some(ext) = rings.first() else { continue };
        let holes = &rings[1..];
        let hole_boxes: Vec<[f64; 4]> = holes.iter().map(|h| bbox(h)).collect();
        let hole_index = BoxIndex::new(&hole_boxes);
        for (hi, hole) in holes.iter().enumerate() {
            let Some(&p) = hole.first() else { continue };
            let nested = hole_index
                .candidates(p)
                .any(|k| k != hi && point_in_ring(p, &holes[k]));
            if !point_in_ring(p, ext) || nested {
                out.push(Invalidity::HolePlacement((pi, hi + 1)));
            }
        }
        let Some(&p) = ext.first() else { continue };
        for qi in exteriors.candidates(p) {
            let other = &opened[qi];
            let Some(oext) = other.first() else { continue };
            if qi != pi
                && point_in_ring(p, oext)
                && !other.iter().skip(1).any(|h| point_in_ring(p, h))
            {
                out.push(Invalidity::Overlap(pi, qi));
            }
        }
    }
}

/// A segment: ring index in `rings`, its first vertex index.
type Seg = (u32, u32);

fn crossings(rings: &[(RingId, Vec<[f64; 2]>)], out: &mut Vec<Invalidity>) {
    let nseg: usize = rings.iter().map(|(_, r)| r.len()).sum();
    if nseg == 0 {
        return;
    }
    let seg_ends = |(ri, k): Seg| -> ([f64; 2], [f64; 2]) {
        let r = &rings[ri as usize].1;
        let k = k as usize;
        (r[k], r[(k + 1) % r.len()])
    };
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    let mut total_len = 0.0;
    for (_, r) in rings {
        for (k, p) in r.iter().enumerate() {
            let q = r[(k + 1) % r.len()];
            total_len += ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt();
            for d in 0..2 {
                lo[d] = lo[d].min(p[d]);
                hi[d] = hi[d].max(p[d]);
            }
        }
    }
    let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(f64::MIN_POSITIVE);
    let area = (hi[0] - lo[0]).max(1e-300) * (hi[1] - lo[1]).max(1e-300);
    let bucket = (2.0 * total_len / nseg as f64)
        .max((area / (4.0 * nseg as f64)).sqrt())
        .max(span / 4096.0);
    let nx = (((hi[0] - lo[0]) / bucket) as usize + 1).min(4097);
    let ny = (((hi[1] - lo[1]) / bucket) as usize + 1).min(4097);
    let cell = |x: f64, d: usize, n: usize| (((x - lo[d]) / bucket) as usize).min(n - 1);
    // Two passes (count, fill) into one flat array of segments per bucket.
    let mut starts = vec![0u32; nx * ny + 1];
    let each = |f: &mut dyn FnMut(usize, Seg)| {
        for (ri, (_, r)) in rings.iter().enumerate() {
            for k in 0..r.len() {
                let s = (ri as u32, k as u32);
                let (p, q) = seg_ends(s);
                let (x0, x1) = (cell(p[0].min(q[0]), 0, nx), cell(p[0].max(q[0]), 0, nx));
                let (y0, y1) = (cell(p[1].min(q[1]), 1, ny), cell(p[1].max(q[1]), 1, ny));
                for y in y0..=y1 {
                    for x in x0..=x1 {
                        f(y * nx + x, s);
                    }
                }
            }
        }
    };
    each(&mut |b, _| starts[b + 1] += 1);
    for b in 0..nx * ny {
        starts[b + 1] += starts[b];
    }
    let mut fill = starts.clone();
    let mut segs = vec![(0u32, 0u32); starts[nx * ny] as usize];
    each(&mut |b, s| {
        segs[fill[b] as usize] = s;
        fill[b] += 1;
    });
    let mut found = BTreeSet::new();
    for b in 0..nx * ny {
        let list = &segs[starts[b] as usize..starts[b + 1] as usize];
        for (i, &s) in list.iter().enumerate() {
            for &t in &list[i + 1..] {
                if segments_conflict(s, t, rings[s.0 as usize].1.len(), &seg_ends) {
                    let (a, b) = (rings[s.0 as usize].0, rings[t.0 as usize].0);
                    found.insert((a.min(b), a.max(b)));
                }
            }
        }
    }
    out.extend(found.into_iter().map(|(a, b)| Invalidity::Crossing(a, b)));
}

fn coord(p: [f64; 2]) -> Coord<f64> {
    Coord { x: p[0], y: p[1] }
}

fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> Orientation {
    RobustKernel::orient2d(coord(a), coord(b), coord(c))
}

/// `c`, collinear with `a b`, within their bounding box.
fn on_segment(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> bool {
    c[0] >= a[0].min(b[0])
        && c[0] <= a[0].max(b[0])
        && c[1] >= a[1].min(b[1])
        && c[1] <= a[1].max(b[1])
}

/// Whether two segments of the set meet where they must not.
fn segments_conflict(
    s: Seg,
    t: Seg,
    len_s_ring: usize,
    ends: &dyn Fn(Seg) -> ([f64; 2], [f64; 2]),
) -> bool {
    let (p1, p2) = ends(s);
    let (q1, q2) = ends(t);
    if s.0 == t.0 {
        let n = len_s_ring as u32;
        if s.1 == t.1 {
            return false;
        }
        let (a, b) = (s.1.min(t.1), s.1.max(t.1));
        let adjacent = b == a + 1 || (a == 0 && b == n - 1);
        if adjacent {
            if n <= 2 {
                return true;
            }
            // Shared vertex: fold-back if the far ends are collinear and on the same side.
            let (shared, far1, far2) = if s.1 + 1 == t.1 || (s.1 == n - 1 && t.1 == 0) {
                (p2, p1, q2)
            } else {
                (p1, p2, q1)
            };
            let dot = (far1[0] - shared[0]) * (far2[0] - shared[0])
                + (far1[1] - shared[1]) * (far2[1] - shared[1]);
            return orient(far1, shared, far2) == Orientation::Collinear && dot > 0.0;
        }
    }
    let o1 = orient(p1, p2, q1);
    let o2 = orient(p1, p2, q2);
    let o3 = orient(q1, q2, p1);
    let o4 = orient(q1, q2, p2);
    use Orientation::Collinear;
    if o1 != o2
        && o3 != o4
        && o1 != Collinear
        && o2 != Collinear
        && o3 != Collinear
        && o4 != Collinear
    {
        return true;
    }
    (o1 == Collinear && on_segment(p1, p2, q1))
        || (o2 == Collinear && on_segment(p1, p2, q2))
        || (o3 == Collinear && on_segment(q1, q2, p1))
        || (o4 == Collinear && on_segment(q1, q2, p2))
}
