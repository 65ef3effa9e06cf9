//! ESRI Shapefile polygons and attributes, through the `shapefile` crate.

use super::{RawFeature, ReferenceError};
use crate::crs::Crs;
use geo::{Contains, Coord, LineString, Point, Polygon};
use std::path::Path;

/// The polygon features of a `.shp` (with its `.dbf`), and the CRS of its `.prj` (an error when
/// the `.prj` is missing or unrecognised, to be replaced by `--reference-crs`).
pub(super) fn read(
    path: &Path,
) -> Result<(Vec<RawFeature>, Result<Crs, ReferenceError>), ReferenceError> {
    let shp_err = |e: ::shapefile::Error| ReferenceError::Shapefile(e.to_string());
    let mut reader = ::shapefile::Reader::from_path(path).map_err(shp_err)?;
    let mut features = Vec::new();
    for item in reader.iter_shapes_and_records() {
        let (shape, record) = item.map_err(shp_err)?;
        let rings: Vec<(bool, Vec<Coord<f64>>)> = match shape {
            ::shapefile::Shape::Polygon(p) => rings_of(p.rings(), |q| (q.x, q.y)),
            ::shapefile::Shape::PolygonM(p) => rings_of(p.rings(), |q| (q.x, q.y)),
            ::shapefile::Shape::PolygonZ(p) => rings_of(p.rings(), |q| (q.x, q.y)),
            _ => continue,
        };
        let polygons = assemble(rings);
        if polygons.is_empty() {
            continue;
        }
        let mut attributes: Vec<(String, String)> = record
            .into_iter()
            .map(|(k, v)| (k, field_text(&v)))
            .collect();
        attributes.sort();
        features.push(RawFeature {
            polygons,
            attributes,
        });
    }
    let prj = path.with_extension("prj");
    let crs = match std::fs::read_to_string(&prj) {
        Ok(wkt) => Crs::from_prj_wkt(&wkt).map_err(ReferenceError::from),
        Err(_) => Err(ReferenceError::Shapefile(format!(
            "no readable {} next to it, so its CRS is unknown; give --reference-crs EPSG:N",
            prj.display()
        ))),
    };
    Ok((features, crs))
}

fn rings_of<P>(
    rings: &[::shapefile::PolygonRing<P>],
    xy: impl Fn(&P) -> (f64, f64),
) -> Vec<(bool, Vec<Coord<f64>>)> {
    rings
        .iter()
        .map(|r| {
            let outer = matches!(r, ::shapefile::PolygonRing::Outer(_));
            let pts = r
                .points()
                .iter()
                .map(|p| {
                    let (x, y) = xy(p);
                    Coord { x, y }
                })
                .collect();
            (outer, pts)
        })
        .collect()
}

/// Groups rings into polygons: each inner ring goes to the first outer ring that contains its
/// first vertex, else to the outer ring before it.
fn assemble(rings: Vec<(bool, Vec<Coord<f64>>)>) -> Vec<Polygon<f64>> {
    let mut outers: Vec<(LineString<f64>, Vec<LineString<f64>>)> = Vec::new();
    let mut inners = Vec::new();
    for (outer, pts) in rings {
        if pts.len() < 4 {
            continue;
        }
        if outer {
            outers.push((LineString(pts), Vec::new()));
        } else {
            inners.push((outers.len(), LineString(pts)));
        }
    }
    for (before, ring) in inners {
        let first = ring.0.first().map(|&c| Point::from(c));
        let host = first
            .and_then(|p| {
                outers
                    .iter()
                    .position(|(o, _)| Polygon::new(o.clone(), vec![]).contains(&p))
            })
            .or_else(|| before.checked_sub(1));
        if let Some((_, holes)) = host.and_then(|i| outers.get_mut(i)) {
            holes.push(ring);
        }
    }
    outers
        .into_iter()
        .map(|(o, holes)| Polygon::new(o, holes))
        .collect()
}

fn field_text(v: &::shapefile::dbase::FieldValue) -> String {
    use ::shapefile::dbase::FieldValue as F;
    match v {
        F::Character(Some(s)) | F::Memo(s) => s.trim().to_string(),
        F::Numeric(Some(x)) | F::Double(x) | F::Currency(x) => x.to_string(),
        F::Float(Some(x)) => x.to_string(),
        F::Integer(i) => i.to_string(),
        F::Logical(Some(b)) => b.to_string(),
        F::Date(Some(d)) => format!("{:04}-{:02}-{:02}", d.year(), d.month(), d.day()),
        _ => String::new(),
    }
}
