//! Growing the shore's band where the masks call its outer edge land: a pier, a breakwater or a
//! stretch of shore that the island points missed lies beyond the band round the traced
//! coastline, and the masks, not the band, decide how far the land goes.
//!
//! Seeds are the decided probes on the traced coastline's water side, at the band's outer edge,
//! that the masks call land. Lattice nodes within one band width of a seed become probes and are
//! voted like the band's; the new probes at the new outer edge that the masks call land seed the
//! next round, until none is left, the growth reaches [`ShoreConfig::max_growth_m`] or the
//! lattice would pass a quarter of [`ShoreConfig::max_nodes`]. Water stops it: a neighbour
//! across open water is never reached.

use super::{probe_at, Probe, Segment, ShoreConfig, ShoreError, Tally};
use crate::method::raster::GridSpec;
use rayon::prelude::*;
use rstar::RTree;
use std::collections::HashSet;

/// What the growth needs of the lattice and the coastline.
pub(super) struct Frontier<'a> {
    /// The probes' lattice.
    pub spec: &'a GridSpec,
    /// The traced coastline's segments with their outward normals.
    pub tree: &'a RTree<Segment>,
    /// Half-width of the band, metres.
    pub band_m: f64,
    /// Whether a point is on the traced coastline's land side.
    pub traced_land: &'a (dyn Fn(f64, f64) -> bool + Sync),
    /// The sea surface's ENU z at a point.
    pub sea_z: &'a (dyn Fn(f64, f64) -> f64 + Sync),
}

/// What the growth added.
pub(super) struct Growth {
    /// Probes added beyond the band.
    pub probes: usize,
    /// How far beyond the band it reached, metres.
    pub reach_m: f64,
}

/// Grows `probes` (and their votes in `tally`) beyond the band of `f` where the masks call its
/// outer edge land, voting each new ring of probes with `tally_of`.
pub(super) fn grow_band(
    probes: &mut Vec<Probe>,
    tally: &mut Tally,
    f: &Frontier<'_>,
    tally_of: impl Fn(&[Probe]) -> Result<Tally, ShoreError>,
    cfg: &ShoreConfig,
) -> Result<Growth, ShoreError> {
    let none = Growth {
        probes: 0,
        reach_m: 0.0,
    };
    if probes.is_empty() || cfg.max_growth_m <= 0.0 {
        return Ok(none);
    }
    let width = tally.votes.len() / probes.len();
    let step = f.spec.cell_size_m;
    let min_seeds = (cfg.min_growth_edge_m / step).ceil().max(1.0) as usize;
    let land = |v: &[u32]| v[1] >= cfg.min_views && 2 * v[0] >= v[1];
    let edge = f.band_m - 1.5 * step;
    let mut seeds: Vec<[f64; 2]> = probes
        .iter()
        .zip(tally.votes.chunks_exact(width))
        .filter(|(p, v)| !p.traced_land && land(v))
        .filter(|(p, _)| {
            f.tree
                .nearest_neighbor_iter_with_distance_2(&[p.x, p.y])
                .next()
                .is_some_and(|(_, d2)| d2.sqrt() > edge)
        })
        .map(|(p, _)| [p.x, p.y])
        .collect();
    let ring_m = f.band_m.max(4.0 * step);
    let mut known: HashSet<usize> = probes.iter().map(|p| p.node).collect();
    let (mut reach_m, mut added) = (0.0, 0usize);
    while seeds.len() >= min_seeds && reach_m + ring_m <= cfg.max_growth_m + 1e-9 {
        let nodes = nodes_near(&thin(&seeds, 0.5 * ring_m), ring_m, f.spec, &mut known);
        if nodes.is_empty() || probes.len() + nodes.len() > cfg.max_nodes / 4 {
            break;
        }
        let new: Vec<Probe> = nodes
            .into_par_iter()
            .filter_map(|n| probe_at(n, f.spec, f.tree, f.traced_land, f.sea_z))
            .collect();
        let t = tally_of(&new)?;
        let seed_tree = RTree::bulk_load(seeds);
        seeds = new
            .iter()
            .zip(t.votes.chunks_exact(width))
            .filter(|(p, v)| !p.traced_land && land(v))
            .filter(|(p, _)| {
                seed_tree
                    .nearest_neighbor_iter_with_distance_2(&[p.x, p.y])
                    .next()
                    .is_none_or(|(_, d2)| d2.sqrt() > ring_m - 1.5 * step)
            })
            .map(|(p, _)| [p.x, p.y])
            .collect();
        tally.votes.extend_from_slice(&t.votes);
        for (a, b) in tally.cot.iter_mut().zip(&t.cot) {
            a.0 += b.0;
            a.1 += b.1;
        }
        added += new.len();
        probes.extend(new);
        reach_m += ring_m;
    }
    if added == 0 {
        return Ok(none);
    }
    Ok(Growth {
        probes: added,
        reach_m,
    })
}

/// One of `points` per square of side `cell_m` (the first in each), so that the discs round
/// them cover nearly what the discs round all of them do.
fn thin(points: &[[f64; 2]], cell_m: f64) -> Vec<[f64; 2]> {
    let mut seen = HashSet::new();
    points
        .iter()
        .filter(|p| {
            seen.insert((
                (p[0] / cell_m).floor() as i64,
                (p[1] / cell_m).floor() as i64,
            ))
        })
        .copied()
        .collect()
}

/// The lattice nodes within `radius_m` of some of `centres` not yet in `known` (added to it),
/// sorted.
fn nodes_near(
    centres: &[[f64; 2]],
    radius_m: f64,
    spec: &GridSpec,
    known: &mut HashSet<usize>,
) -> Vec<usize> {
    let s = spec.cell_size_m;
    let mut out = Vec::new();
    for c in centres {
        let c0 = ((c[0] - radius_m - spec.origin_x_m) / s).floor().max(0.0) as usize;
        let c1 = ((c[0] + radius_m - spec.origin_x_m) / s).ceil().max(0.0) as usize;
        let r0 = ((c[1] - radius_m - spec.origin_y_m) / s).floor().max(0.0) as usize;
        let r1 = ((c[1] + radius_m - spec.origin_y_m) / s).ceil().max(0.0) as usize;
        for r in r0..r1.min(spec.rows) {
            for col in c0..c1.min(spec.cols) {
                let [x, y] = spec.cell_centre(col, r);
                if (x - c[0]).hypot(y - c[1]) <= radius_m && known.insert(spec.index(col, r)) {
                    out.push(spec.index(col, r));
                }
            }
        }
    }
    out.sort_unstable();
    out
}
