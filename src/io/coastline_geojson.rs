//! `coastline.geojson`: the island coastlines as an RFC 7946 FeatureCollection.
//!
//! RFC 7946 fixes the CRS to WGS 84 longitude/latitude in degrees (OGC CRS84), so the file has
//! no `crs` member. The writer only encodes: the georeferencing stage ([`crate::method::georef`]) has
//! already taken every vertex from local ENU metres to WGS 84 exactly, through ECEF
//! ([`crate::method::geodesy::LocalFrame::enu_to_geodetic`]), and measured the geodesic figures. One
//! Feature per island, with a Polygon geometry whose exterior ring is counter-clockwise and holes
//! clockwise *in lon/lat* (checked and fixed here), rings closed, coordinates written with a
//! fixed number of decimals (7 by default, ≈ 1 cm), a `bbox` on every feature and on the
//! collection, and deterministic output (same input, same bytes).

use geo::orient::{Direction, Orient};
use geo::{Coord, LineString, Polygon};
use std::fmt::Write as _;
use std::io::{self, Write};

/// One island's coastline in WGS 84 lon/lat, with its planar and geodesic figures.
#[derive(Debug, Clone, PartialEq)]
pub struct CoastlineFeature {
    /// Name written in the feature's `name` property.
    pub name: String,
    /// The coastline in WGS 84 degrees (x longitude, y latitude), exterior counter-clockwise,
    /// holes clockwise (any winding is accepted; the output is re-oriented).
    pub polygon_lonlat: Polygon<f64>,
    /// Planar area, m².
    pub area_m2: f64,
    /// Planar coastline length at the headline ruler (divider length), metres; written as
    /// `coastline_length_m`, the meaning of report.json's `coastline.length_m`.
    pub coastline_length_m: f64,
    /// Ruler (divider step) at which `coastline_length_m` is measured, metres.
    pub ruler_m: f64,
    /// Side of the occupancy grid cell the coastline was traced on, metres.
    pub cell_size_m: f64,
    /// Area on the WGS 84 ellipsoid, m².
    pub geodesic_area_m2: f64,
    /// Length of all rings on the WGS 84 ellipsoid, metres.
    pub geodesic_perimeter_m: f64,
}

/// Collection-level metadata of `coastline.geojson`.
#[derive(Debug, Clone, PartialEq)]
pub struct CoastlineCollectionMeta {
    /// Name of the collection (GDAL and QGIS use it as the layer name).
    pub name: String,
    /// Scene the coastline was measured from, written in every feature's `source_scene`.
    pub source_scene: String,
    /// Version of atoll that wrote the file, written in every feature's `atoll_version`.
    pub atoll_version: String,
}

/// Tuning of the GeoJSON writer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoastlineGeojsonConfig {
    /// Decimals of every coordinate, degrees; clamped to 7..=15 (7 ≈ 1 cm, 9 ≈ 0.1 mm).
    pub decimals: usize,
}

impl Default for CoastlineGeojsonConfig {
    fn default() -> Self {
        CoastlineGeojsonConfig { decimals: 7 }
    }
}

/// Why a coastline could not be written. Wrapped in an [`io::Error`] of kind `InvalidInput`
/// by [`write_coastline_geojson`]; get it back with `io::Error::get_ref` and `downcast_ref`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CoastlineGeojsonError {
    /// A vertex is NaN or infinite.
    #[error("island {feature} ({name:?}) has a non-finite vertex; check the coastline tracer's input grid")]
    NonFinite {
        /// Index of the feature.
        feature: usize,
        /// Its name.
        name: String,
    },
    /// A ring has fewer than 4 positions (3 distinct vertices plus the closing one).
    #[error("island {feature} ({name:?}) has a ring with {positions} positions, RFC 7946 needs at least 4; drop specks before writing")]
    DegenerateRing {
        /// Index of the feature.
        feature: usize,
        /// Its name.
        name: String,
        /// Number of positions of the ring, closing one included.
        positions: usize,
    },
    /// The island straddles the ±180° meridian, which RFC 7946 wants cut into a MultiPolygon.
    #[error("island {feature} ({name:?}) crosses the antimeridian (longitudes {west_deg}..{east_deg}); cutting at ±180° is not supported yet, write the ENU outline instead")]
    CrossesAntimeridian {
        /// Index of the feature.
        feature: usize,
        /// Its name.
        name: String,
        /// Western-most longitude, unwrapped, degrees.
        west_deg: f64,
        /// Eastern-most longitude, unwrapped, degrees.
        east_deg: f64,
    },
}

/// `[west, south, east, north]` of some coordinates, degrees.
fn bbox_of<'a>(coords: impl Iterator<Item = &'a Coord<f64>>) -> Option<[f64; 4]> {
    coords.fold(None, |acc, c| {
        Some(match acc {
            None => [c.x, c.y, c.x, c.y],
            Some([w, s, e, n]) => [w.min(c.x), s.min(c.y), e.max(c.x), n.max(c.y)],
        })
    })
}

/// A feature ready to write: the oriented lon/lat polygon and its bounding box.
struct LonLatFeature<'a> {
    source: &'a CoastlineFeature,
    polygon: Polygon<f64>,
    bbox: [f64; 4],
}

fn prepare(
    index: usize,
    feature: &CoastlineFeature,
) -> Result<LonLatFeature<'_>, CoastlineGeojsonError> {
    let lonlat = &feature.polygon_lonlat;
    let rings = || std::iter::once(lonlat.exterior()).chain(lonlat.interiors());
    if rings()
        .flat_map(|r| r.0.iter())
        .any(|c| !(c.x.is_finite() && c.y.is_finite()))
    {
        return Err(CoastlineGeojsonError::NonFinite {
            feature: index,
            name: feature.name.clone(),
        });
    }
    if let Some(r) = rings().find(|r| r.0.len() < 4) {
        return Err(CoastlineGeojsonError::DegenerateRing {
            feature: index,
            name: feature.name.clone(),
            positions: r.0.len(),
        });
    }
    // RFC 7946 §3.1.6: exterior counter-clockwise, holes clockwise, in lon/lat.
    let polygon = lonlat.orient(Direction::Default);
    let bbox = bbox_of(
        std::iter::once(polygon.exterior())
            .chain(polygon.interiors())
            .flat_map(|r| r.0.iter()),
    )
    .unwrap_or([0.0; 4]);
    if bbox[0] < -180.0 || bbox[2] > 180.0 {
        return Err(CoastlineGeojsonError::CrossesAntimeridian {
            feature: index,
            name: feature.name.clone(),
            west_deg: bbox[0],
            east_deg: bbox[2],
        });
    }
    Ok(LonLatFeature {
        source: feature,
        polygon,
        bbox,
    })
}

/// A JSON string literal.
fn json_str(s: &str) -> String {
    serde_json::Value::String(s.to_owned()).to_string()
}

/// A JSON number in shortest round-trip form, `null` when not finite.
fn json_num(x: f64) -> String {
    serde_json::to_string(&x).unwrap_or_else(|_| "null".to_owned())
}

fn push_bbox(out: &mut String, b: &[f64; 4], decimals: usize) {
    let _ = write!(
        out,
        "[{:.d$},{:.d$},{:.d$},{:.d$}]",
        b[0],
        b[1],
        b[2],
        b[3],
        d = decimals
    );
}

fn push_ring(out: &mut String, ring: &LineString<f64>, decimals: usize) {
    out.push('[');
    for (i, c) in ring.0.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        let _ = write!(out, "[{:.d$},{:.d$}]", c.x, c.y, d = decimals);
    }
    out.push(']');
}

fn push_feature(
    out: &mut String,
    f: &LonLatFeature,
    meta: &CoastlineCollectionMeta,
    decimals: usize,
) {
    let s = f.source;
    out.push_str("{\"type\":\"Feature\",\"bbox\":");
    push_bbox(out, &f.bbox, decimals);
    out.push_str(",\"properties\":{");
    let props: [(&str, String); 10] = [
        ("name", json_str(&s.name)),
        ("area_m2", json_num(s.area_m2)),
        ("coastline_length_m", json_num(s.coastline_length_m)),
        ("ruler_m", json_num(s.ruler_m)),
        ("cell_size_m", json_num(s.cell_size_m)),
        ("geodesic_area_m2", json_num(s.geodesic_area_m2)),
        ("geodesic_perimeter_m", json_num(s.geodesic_perimeter_m)),
        ("holes", f.polygon.interiors().len().to_string()),
        ("source_scene", json_str(&meta.source_scene)),
        ("atoll_version", json_str(&meta.atoll_version)),
    ];
    for (i, (k, v)) in props.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        let _ = write!(out, "\"{k}\":{v}");
    }
    out.push_str("},\"geometry\":{\"type\":\"Polygon\",\"coordinates\":[");
    for (i, ring) in std::iter::once(f.polygon.exterior())
        .chain(f.polygon.interiors())
        .enumerate()
    {
        if i > 0 {
            out.push(',');
        }
        push_ring(out, ring, decimals);
    }
    out.push_str("]}}");
}

/// Writes `coastline.geojson`: one Feature per island (Polygon, lon/lat degrees WGS 84),
/// properties `name`, `area_m2`, `coastline_length_m` (at `ruler_m`), `ruler_m`, `cell_size_m` (planar, metres, as
/// given), `geodesic_area_m2` and `geodesic_perimeter_m` (on the WGS 84 ellipsoid, as given;
/// the perimeter includes the holes), `holes`, `source_scene`,
/// `atoll_version`; a `bbox` on each feature and on the collection (the collection's is
/// `null`-free: an empty collection has no `bbox`). Non-finite planar figures are written as
/// `null`. Output is deterministic, one feature per line.
///
/// Errors: [`CoastlineGeojsonError`] wrapped in an `io::Error` of kind `InvalidInput` (nothing is
/// written then), or the writer's own errors.
///
/// ```
/// use atoll::method::geodesy::{enu_polygon_to_lonlat, Geodetic, LocalFrame};
/// use atoll::io::coastline_geojson::*;
/// use geo::polygon;
/// let frame = LocalFrame::new(Geodetic { latitude_deg: -17.5, longitude_deg: -149.8, height_m: 0.0 });
/// // ENU metres around the frame origin, to lon/lat.
/// let enu = polygon![(x: 0.0, y: 0.0), (x: 50.0, y: 0.0), (x: 50.0, y: 20.0), (x: 0.0, y: 20.0)];
/// let island = CoastlineFeature {
///     name: "motu".into(),
///     polygon_lonlat: enu_polygon_to_lonlat(&enu, &frame),
///     area_m2: 1000.0, coastline_length_m: 140.0, ruler_m: 1.0, cell_size_m: 0.5,
///     geodesic_area_m2: 1000.0, geodesic_perimeter_m: 140.0,
/// };
/// let meta = CoastlineCollectionMeta { name: "coastline".into(), source_scene: "demo".into(), atoll_version: "0.1.0".into() };
/// let mut out = Vec::new();
/// write_coastline_geojson(&mut out, &[island], &meta, &CoastlineGeojsonConfig::default()).unwrap();
/// let text = String::from_utf8(out).unwrap();
/// assert!(text.contains("\"type\":\"FeatureCollection\""));
/// assert!(text.contains("-149.8000000")); // 7 decimals (1 cm)
/// ```
pub fn write_coastline_geojson<W: Write>(
    mut w: W,
    features: &[CoastlineFeature],
    meta: &CoastlineCollectionMeta,
    config: &CoastlineGeojsonConfig,
) -> io::Result<()> {
    let decimals = config.decimals.clamp(7, 15);
    let prepared = features
        .iter()
        .enumerate()
        .map(|(i, f)| prepare(i, f))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| io::Error::new(io::ErrorKind::InvalidInput, e))?;
    let bbox = prepared.iter().fold(None::<[f64; 4]>, |acc, f| {
        let b = f.bbox;
        Some(match acc {
            None => b,
            Some(a) => [
                a[0].min(b[0]),
                a[1].min(b[1]),
                a[2].max(b[2]),
                a[3].max(b[3]),
            ],
        })
    });
    let mut out = String::new();
    out.push_str("{\"type\":\"FeatureCollection\",\"name\":");
    out.push_str(&json_str(&meta.name));
    if let Some(b) = bbox {
        out.push_str(",\"bbox\":");
        push_bbox(&mut out, &b, decimals);
    }
    out.push_str(",\"features\":[");
    for (i, f) in prepared.iter().enumerate() {
        out.push_str(if i > 0 { ",\n" } else { "\n" });
        push_feature(&mut out, f, meta, decimals);
    }
    out.push_str("\n]}\n");
    w.write_all(out.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::geodesy::{
        enu_polygon_to_lonlat, lonlat_polygon_to_enu, Geodetic, LocalFrame,
    };
    use geo::{polygon, Area, Winding};
    use geo::{GeodesicArea, MapCoords};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn frame(lat: f64, lon: f64) -> LocalFrame {
        LocalFrame::new(Geodetic {
            latitude_deg: lat,
            longitude_deg: lon,
            height_m: 12.0,
        })
    }

    fn meta() -> CoastlineCollectionMeta {
        CoastlineCollectionMeta {
            name: "coastline".into(),
            source_scene: "scene \"A\" <1>".into(),
            atoll_version: "0.1.0".into(),
        }
    }

    /// A feature of an ENU polygon in `frame`, georeferenced as the georef stage does.
    fn feature(name: &str, polygon_enu: Polygon<f64>, frame: &LocalFrame) -> CoastlineFeature {
        let polygon_lonlat = enu_polygon_to_lonlat(&polygon_enu, frame);
        // The stage measures correctly wound outlines; these may be wound wrongly on purpose,
        // or be broken on purpose (no figures then: `orient` needs finite coordinates).
        let well_formed = std::iter::once(polygon_lonlat.exterior())
            .chain(polygon_lonlat.interiors())
            .all(|r| r.0.len() >= 4 && r.0.iter().all(|c| c.x.is_finite() && c.y.is_finite()));
        let (geodesic_perimeter_m, geodesic_area_m2) = if well_formed {
            polygon_lonlat
                .orient(Direction::Default)
                .geodesic_perimeter_area_unsigned()
        } else {
            (0.0, 0.0)
        };
        CoastlineFeature {
            name: name.into(),
            area_m2: polygon_enu.unsigned_area(),
            coastline_length_m: 1.0,
            ruler_m: 1.0,
            cell_size_m: 0.5,
            polygon_lonlat,
            geodesic_area_m2,
            geodesic_perimeter_m,
        }
    }

    /// A square island with a square lagoon, wound the wrong way round on purpose.
    fn wrongly_wound_island() -> Polygon<f64> {
        let ext = LineString::from(vec![(0.0, 0.0), (0.0, 300.0), (300.0, 300.0), (300.0, 0.0)]);
        let hole = LineString::from(vec![
            (100.0, 100.0),
            (200.0, 100.0),
            (200.0, 200.0),
            (100.0, 200.0),
        ]);
        Polygon::new(ext, vec![hole])
    }

    fn write(features: &[CoastlineFeature]) -> String {
        let mut out = Vec::new();
        write_coastline_geojson(
            &mut out,
            features,
            &meta(),
            &CoastlineGeojsonConfig::default(),
        )
        .unwrap();
        String::from_utf8(out).unwrap()
    }

    fn parse(text: &str) -> geojson::FeatureCollection {
        match text.parse::<geojson::GeoJson>().unwrap() {
            geojson::GeoJson::FeatureCollection(fc) => fc,
            other => panic!("not a FeatureCollection: {other:?}"),
        }
    }

    fn ring_of(positions: &[Vec<f64>]) -> LineString<f64> {
        LineString::from(positions.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>())
    }

    #[test]
    fn parses_with_right_winding_closure_bbox_and_decimals() {
        let f = frame(-17.53, -149.83);
        let islands = vec![
            feature("main", wrongly_wound_island(), &f),
            feature(
                "islet <&>",
                polygon![(x: 500.0, y: -40.0), (x: 560.0, y: -40.0), (x: 530.0, y: 10.0)],
                &f,
            ),
        ];
        let text = write(&islands);
        if let Ok(path) = std::env::var("ATOLL_GEOJSON_OUT") {
            std::fs::write(path, &text).unwrap();
        }
        assert!(!text.contains("\"crs\""));
        let fc = parse(&text);
        assert_eq!(fc.features.len(), 2);
        let cb = fc.bbox.clone().expect("collection bbox");
        for (feat, island) in fc.features.iter().zip(&islands) {
            let props = feat.properties.as_ref().unwrap();
            assert_eq!(props["name"], island.name.as_str());
            assert_eq!(props["source_scene"], "scene \"A\" <1>");
            assert_eq!(props["atoll_version"], "0.1.0");
            for k in [
                "area_m2",
                "coastline_length_m",
                "ruler_m",
                "cell_size_m",
                "geodesic_area_m2",
                "geodesic_perimeter_m",
            ] {
                assert!(props[k].as_f64().is_some(), "{k}");
            }
            let fb = feat.bbox.clone().expect("feature bbox");
            let Some(geojson::Value::Polygon(rings)) =
                feat.geometry.as_ref().map(|g| g.value.clone())
            else {
                panic!("not a polygon")
            };
            assert_eq!(rings.len(), 1 + island.polygon_lonlat.interiors().len());
            for (i, r) in rings.iter().enumerate() {
                assert!(r.len() >= 4);
                assert_eq!(r.first(), r.last(), "ring {i} not closed");
                let ls = ring_of(r);
                if i == 0 {
                    assert!(ls.is_ccw(), "exterior must be counter-clockwise");
                } else {
                    assert!(ls.is_cw(), "hole must be clockwise");
                }
                for p in r {
                    assert!(p[0] >= fb[0] && p[1] >= fb[1] && p[0] <= fb[2] && p[1] <= fb[3]);
                    assert!(p[0] >= cb[0] && p[1] >= cb[1] && p[0] <= cb[2] && p[1] <= cb[3]);
                }
            }
            // Geodesic and planar areas agree (tangent-plane distortion ~ (d/R)²).
            let ga = props["geodesic_area_m2"].as_f64().unwrap();
            assert!(
                (ga / island.area_m2 - 1.0).abs() < 1e-4,
                "{ga} vs {}",
                island.area_m2
            );
        }
        // Every coordinate and bbox number has exactly 7 decimals.
        let mut count = 0;
        for part in text
            .split("\"coordinates\":")
            .skip(1)
            .chain(text.split("\"bbox\":").skip(1))
        {
            let end = part.find('}').unwrap_or(part.len());
            for tok in part[..end]
                .split(|c: char| "[],".contains(c))
                .filter(|t| !t.is_empty())
            {
                let tok = tok.split(',').next().unwrap();
                if tok.starts_with('"') {
                    break;
                }
                let dec = tok.split('.').nth(1).map_or(0, str::len);
                assert_eq!(dec, 7, "{tok}");
                count += 1;
            }
        }
        assert!(count > 30, "{count}");
    }

    #[test]
    fn square_of_100_m_has_geodesic_area_10000_m2() {
        let square = polygon![(x: -50.0, y: -50.0), (x: 50.0, y: -50.0), (x: 50.0, y: 50.0), (x: -50.0, y: 50.0)];
        for (lat, lon) in [
            (0.0, 0.0),
            (40.6892, -74.0445),
            (-41.26, 174.87),
            (69.6, 18.9),
            (-17.5, -149.8),
        ] {
            // Offset from the origin: far vertices still convert exactly.
            let moved = square.map_coords(|c| Coord {
                x: c.x + 800.0,
                y: c.y - 600.0,
            });
            let ll = enu_polygon_to_lonlat(&moved, &frame(lat, lon));
            let area = ll.geodesic_area_signed();
            assert!((area / 10_000.0 - 1.0).abs() < 1e-3, "{lat} {lon}: {area}");
            let perim = ll.geodesic_perimeter();
            assert!((perim / 400.0 - 1.0).abs() < 1e-3, "{perim}");
        }
    }

    #[test]
    fn lonlat_enu_round_trip_within_1e_9_degrees() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        for _ in 0..20 {
            let (lat0, lon0) = (rng.gen_range(-70.0..70.0), rng.gen_range(-179.0..179.0));
            let f = frame(lat0, lon0);
            let ring: Vec<(f64, f64)> = (0..50)
                .map(|_| {
                    (
                        lon0 + rng.gen_range(-0.03..0.03),
                        lat0 + rng.gen_range(-0.03..0.03),
                    )
                })
                .collect();
            let ll = Polygon::new(LineString::from(ring), vec![]);
            let back = enu_polygon_to_lonlat(&lonlat_polygon_to_enu(&ll, &f), &f);
            for (a, b) in ll.exterior().0.iter().zip(&back.exterior().0) {
                assert!(
                    (a.x - b.x).abs() < 1e-9 && (a.y - b.y).abs() < 1e-9,
                    "{a:?} {b:?}"
                );
            }
        }
    }

    #[test]
    fn deterministic_and_escaped() {
        let f = frame(10.0, 20.0);
        let islands = vec![feature(
            "a \"quoted\" \\ name\n",
            wrongly_wound_island(),
            &f,
        )];
        let a = write(&islands);
        assert_eq!(a, write(&islands));
        let fc = parse(&a);
        assert_eq!(
            fc.features[0].properties.as_ref().unwrap()["name"],
            "a \"quoted\" \\ name\n"
        );
        // Empty collection: valid, no bbox.
        let empty = parse(&write(&[]));
        assert!(empty.features.is_empty() && empty.bbox.is_none());
        // Non-finite figures become null, not invalid JSON.
        let mut nan = feature("nan", wrongly_wound_island(), &f);
        nan.coastline_length_m = f64::NAN;
        let fc = parse(&write(&[nan]));
        assert!(fc.features[0].properties.as_ref().unwrap()["coastline_length_m"].is_null());
    }

    fn error_of(features: &[CoastlineFeature]) -> CoastlineGeojsonError {
        let mut out = Vec::new();
        let e = write_coastline_geojson(
            &mut out,
            features,
            &meta(),
            &CoastlineGeojsonConfig::default(),
        )
        .unwrap_err();
        assert!(out.is_empty(), "nothing written on error");
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        e.get_ref()
            .and_then(|e| e.downcast_ref::<CoastlineGeojsonError>())
            .unwrap()
            .clone()
    }

    #[test]
    fn bad_input_is_a_typed_error() {
        let f = frame(0.0, 0.0);
        let nan = feature(
            "x",
            polygon![(x: 0.0, y: 0.0), (x: f64::NAN, y: 0.0), (x: 1.0, y: 1.0)],
            &f,
        );
        assert!(matches!(
            error_of(&[nan]),
            CoastlineGeojsonError::NonFinite { feature: 0, .. }
        ));
        let line = feature("x", polygon![(x: 0.0, y: 0.0), (x: 1.0, y: 0.0)], &f);
        assert!(matches!(
            error_of(&[line]),
            CoastlineGeojsonError::DegenerateRing { positions: 3, .. }
        ));
        // A 200 m square straddling 180°E.
        let am = frame(-16.8, 179.9995);
        let sq_enu = polygon![(x: -100.0, y: 0.0), (x: 100.0, y: 0.0), (x: 100.0, y: 100.0), (x: -100.0, y: 100.0)];
        let sq = feature("taveuni", sq_enu.clone(), &am);
        let e = error_of(std::slice::from_ref(&sq));
        assert!(
            matches!(e, CoastlineGeojsonError::CrossesAntimeridian { .. }),
            "{e}"
        );
        // Unwrapped longitudes keep the polygon continuous, so its geodesic area is right.
        let ll = enu_polygon_to_lonlat(&sq_enu, &am);
        assert!((ll.geodesic_area_signed() / 20_000.0 - 1.0).abs() < 1e-3);
    }
}
