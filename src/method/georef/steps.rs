//! Steps of [`super::georeference_with_views`] that have a name of their own: the neighbours set
//! apart, the frames left out of the shore's vote, the island points kept for the products, and
//! the outlines in WGS 84 with their geodesic figures.

use super::{keep_parts, IslandOutline, Neighbour};
use crate::method::cloud::outliers::{find_outliers, OutlierConfig, OutlierStats};
use crate::method::cloud::PointCloud;
use crate::method::coastline::{divider_length, Coastline};
use crate::method::consistency::frames::FrameAgreement;
use crate::method::geodesy::{enu_polygon_to_lonlat, LocalFrame};
use crate::method::measure::Measurement;
use crate::method::raster::Raster;
use geo::orient::{Direction, Orient};
use geo::{GeodesicArea, MultiPolygon, Polygon};

/// Sets the coastline's parts other than `keep` apart as neighbours: their cells leave the
/// coverage `field`, their polygons the coastline, and the points on their cells the island.
/// Returns the field and the island flags (`None`: unchanged, no part was set apart).
pub(super) fn set_apart(
    m: &Measurement,
    mut field: Raster<f32>,
    coastline: &mut Coastline,
    keep: &[usize],
    neighbours: &[Neighbour],
) -> (Raster<f32>, Option<Vec<bool>>) {
    if neighbours.is_empty() {
        return (field, None);
    }
    let apart = MultiPolygon(
        (0..coastline.islands.len())
            .filter(|i| !keep.contains(i))
            .map(|i| coastline.islands[i].polygon.clone())
            .collect(),
    );
    let cells = super::parts::part_cells(&field, &apart, 2);
    for (v, out) in field.data.iter_mut().zip(&cells) {
        if *out {
            *v = 0.0;
        }
    }
    let spec = field.spec;
    let flags = m
        .aligned_cloud
        .positions
        .iter()
        .zip(&m.island)
        .map(|(p, f)| {
            *f && spec
                .cell_of(f64::from(p[0]), f64::from(p[1]))
                .is_none_or(|(c, r)| !cells[spec.index(c, r)])
        })
        .collect();
    keep_parts(coastline, keep);
    log::info!(
        "{} part(s) of the masks' land set apart as neighbours ({:.0} m² in all)",
        neighbours.len(),
        neighbours.iter().map(|n| n.area_m2).sum::<f64>()
    );
    (field, Some(flags))
}

/// Says which frames' masks are left out of the shore's vote, and why.
pub(super) fn warn_frames_left_out(frames: &[FrameAgreement]) {
    log::warn!(
        "{} frame(s) whose masks disagree with the others left out of the shore's vote: {}",
        frames.len(),
        frames
            .iter()
            .map(|f| format!(
                "{} ({:.0} % of its island points sea)",
                f.frame,
                100.0 * f.contradiction_share
            ))
            .collect::<Vec<_>>()
            .join(", ")
    );
}

/// The island points the products are made of (floaters removed when `outliers` is on), each
/// with its share of the frames seeing it that vote it island (the orthophoto takes its colours
/// from the well-voted points only), and what the outlier removal did.
pub(super) fn island_points(
    m: &Measurement,
    island_flags: &[bool],
    outliers: Option<&OutlierConfig>,
) -> (PointCloud, Vec<f32>, Option<(OutlierConfig, OutlierStats)>) {
    let island = m.aligned_cloud.select(island_flags);
    let shares: Vec<f32> = island_flags
        .iter()
        .zip(m.counts.votes.iter().zip(&m.counts.visible))
        .filter(|(f, _)| **f)
        .map(|(_, (&v, &s))| f32::from(v) / f32::from(s.max(1)))
        .collect();
    match outliers {
        Some(oc) => {
            let (keep, stats) = find_outliers(&island.positions, oc);
            let shares = shares
                .iter()
                .zip(&keep)
                .filter(|(_, k)| **k)
                .map(|(s, _)| *s);
            (
                island.select(&keep),
                shares.collect(),
                Some((oc.clone(), stats)),
            )
        }
        None => (island, shares, None),
    }
}

/// Each island of `coastline` in lon/lat (`frame`'s ENU to WGS 84) and in the products' CRS
/// (`projected`, in the coastline's order), with its length at the headline ruler and its
/// geodesic area and perimeter on the WGS 84 ellipsoid.
pub(super) fn outlines(
    coastline: &Coastline,
    projected: &[Polygon<f64>],
    frame: &LocalFrame,
) -> Vec<IslandOutline> {
    let ruler_m = coastline.headline.ruler_m;
    coastline
        .islands
        .iter()
        .zip(projected)
        .map(|(i, projected)| {
            let lonlat = enu_polygon_to_lonlat(&i.polygon, frame);
            let (geodesic_perimeter_m, geodesic_area_m2) =
                lonlat.geodesic_perimeter_area_unsigned();
            IslandOutline {
                lonlat: lonlat.orient(Direction::Default),
                projected: projected.clone(),
                ruler_length_m: std::iter::once(i.polygon.exterior())
                    .chain(i.polygon.interiors())
                    .map(|ring| divider_length(ring, ruler_m).1)
                    .sum(),
                geodesic_area_m2,
                geodesic_perimeter_m,
            }
        })
        .collect()
}
