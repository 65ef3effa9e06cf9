//! What [`super::compare`] refuses before measuring: invalid outlines (self-intersecting rings,
//! a polygon listed twice or overlapping another, holes outside their exterior) and outlines so
//! far apart that no figure would mean anything; and the warning for outlines that do not touch.

use crate::method::coastline::validity::problems;
use crate::method::coastline::Invalidity;
use geo::{BoundingRect, MultiPolygon, Rect};

/// Which of the two outlines a problem is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Outline {
    /// The measured outline.
    Result,
    /// The reference (official) outline.
    Reference,
}

impl std::fmt::Display for Outline {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Outline::Result => "result",
            Outline::Reference => "reference",
        })
    }
}

/// Why an outline is not a valid polygon set, with the polygons involved (indices into the
/// outline as given, from 0).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum OutlineProblem {
    /// One ring crosses or touches itself (a bowtie).
    SelfIntersection {
        /// The polygon.
        polygon: usize,
    },
    /// A hole crosses its polygon's exterior or another hole, or lies outside the exterior.
    BadHole {
        /// The polygon.
        polygon: usize,
    },
    /// Two polygons cross, share an edge, or one lies inside the other (a polygon listed twice,
    /// or overlapping parts).
    Overlap {
        /// The first polygon.
        first: usize,
        /// The second polygon.
        second: usize,
    },
    /// A ring without three distinct vertices or with a non-finite one.
    Degenerate {
        /// The polygon.
        polygon: usize,
    },
}

impl OutlineProblem {
    /// The polygons involved, first one first.
    pub fn polygons(&self) -> Vec<usize> {
        match *self {
            OutlineProblem::SelfIntersection { polygon }
            | OutlineProblem::BadHole { polygon }
            | OutlineProblem::Degenerate { polygon } => vec![polygon],
            OutlineProblem::Overlap { first, second } => vec![first, second],
        }
    }

    /// The same problem with polygon indices mapped through `map`.
    pub(super) fn renumbered(self, map: &[usize]) -> OutlineProblem {
        let m = |i: usize| map.get(i).copied().unwrap_or(i);
        match self {
            OutlineProblem::SelfIntersection { polygon } => OutlineProblem::SelfIntersection {
                polygon: m(polygon),
            },
            OutlineProblem::BadHole { polygon } => OutlineProblem::BadHole {
                polygon: m(polygon),
            },
            OutlineProblem::Degenerate { polygon } => OutlineProblem::Degenerate {
                polygon: m(polygon),
            },
            OutlineProblem::Overlap { first, second } => OutlineProblem::Overlap {
                first: m(first),
                second: m(second),
            },
        }
    }
}

impl std::fmt::Display for OutlineProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            OutlineProblem::SelfIntersection { polygon } => write!(
                f,
                "polygon {polygon}'s boundary crosses itself (a bowtie or figure-of-eight)"
            ),
            OutlineProblem::BadHole { polygon } => write!(
                f,
                "polygon {polygon} has a hole that crosses or lies outside its exterior"
            ),
            OutlineProblem::Overlap { first, second } => write!(
                f,
                "polygons {first} and {second} overlap, share an edge or lie one inside the \
                 other (a polygon listed twice?)"
            ),
            OutlineProblem::Degenerate { polygon } => {
                write!(f, "polygon {polygon} has a degenerate ring")
            }
        }
    }
}

/// The first validity problem of `mp` (winding is not checked: either orientation is fine).
pub(super) fn first_problem(mp: &MultiPolygon<f64>) -> Option<OutlineProblem> {
    problems(&mp.0).into_iter().find_map(|p| match p {
        Invalidity::Winding(_) => None,
        Invalidity::Degenerate((polygon, _)) => Some(OutlineProblem::Degenerate { polygon }),
        Invalidity::HolePlacement((polygon, _)) => Some(OutlineProblem::BadHole { polygon }),
        Invalidity::Overlap(a, b) => Some(OutlineProblem::Overlap {
            first: a.min(b),
            second: a.max(b),
        }),
        Invalidity::Crossing(a, b) if a.0 != b.0 => Some(OutlineProblem::Overlap {
            first: a.0.min(b.0),
            second: a.0.max(b.0),
        }),
        Invalidity::Crossing(a, b) if a == b => {
            Some(OutlineProblem::SelfIntersection { polygon: a.0 })
        }
        Invalidity::Crossing(a, _) => Some(OutlineProblem::BadHole { polygon: a.0 }),
    })
}

/// Bounding-box diagonal of `mp`, in its units (0 when empty).
pub(super) fn diameter(mp: &MultiPolygon<f64>) -> f64 {
    mp.bounding_rect()
        .map_or(0.0, |r| r.width().hypot(r.height()))
}

/// `mp` with x and y exchanged (longitude and latitude swapped).
pub(super) fn swap_axes(mp: &MultiPolygon<f64>) -> MultiPolygon<f64> {
    use geo::MapCoords;
    mp.map_coords(|c| geo::Coord { x: c.y, y: c.x })
}

/// Whether the bounding boxes of `a` and `b` overlap.
pub(super) fn boxes_overlap(a: &MultiPolygon<f64>, b: &MultiPolygon<f64>) -> bool {
    match (a.bounding_rect(), b.bounding_rect()) {
        (Some(a), Some(b)) => intersects(&a, &b),
        _ => false,
    }
}

fn intersects(a: &Rect<f64>, b: &Rect<f64>) -> bool {
    a.min().x <= b.max().x
        && b.min().x <= a.max().x
        && a.min().y <= b.max().y
        && b.min().y <= a.max().y
}
