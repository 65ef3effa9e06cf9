//! Polygons between local ENU metres and WGS 84 longitude/latitude, vertex by vertex and
//! exactly (through ECEF, no linearisation): the geometry shared by the georeferencing stage,
//! the GeoJSON writer and the comparison with official outlines.

use super::{Geodetic, LocalFrame};
use geo::{Coord, MapCoords, Polygon};
use nalgebra::Vector3;

/// The polygon converted vertex by vertex from local ENU metres to WGS 84 (x = longitude,
/// y = latitude, degrees), exactly through ECEF, at ENU height 0. Longitudes are unwrapped
/// around the frame origin's, so an island near ±180° stays continuous (and may step just
/// past ±180°). Winding is kept as it comes (ENU → lon/lat preserves orientation); the writer
/// re-orients anyway.
///
/// ```
/// use atoll::method::geodesy::{Geodetic, LocalFrame};
/// use atoll::method::geodesy::enu_polygon_to_lonlat;
/// use geo::{polygon, GeodesicArea};
/// let frame = LocalFrame::new(Geodetic { latitude_deg: 40.6892, longitude_deg: -74.0445, height_m: 0.0 });
/// // A 100 m × 100 m square in ENU metres.
/// let square = polygon![(x: 0.0, y: 0.0), (x: 100.0, y: 0.0), (x: 100.0, y: 100.0), (x: 0.0, y: 100.0)];
/// let lonlat = enu_polygon_to_lonlat(&square, &frame);
/// assert!((lonlat.geodesic_area_signed() - 10_000.0).abs() < 10.0); // m², counter-clockwise
/// ```
pub fn enu_polygon_to_lonlat(polygon_enu: &Polygon<f64>, frame: &LocalFrame) -> Polygon<f64> {
    let lon0 = frame.origin.longitude_deg;
    polygon_enu.map_coords(|c| {
        let g = frame.enu_to_geodetic(&Vector3::new(c.x, c.y, 0.0));
        Coord {
            x: lon0 + wrap_deg(g.longitude_deg - lon0),
            y: g.latitude_deg,
        }
    })
}

/// The exact inverse of [`enu_polygon_to_lonlat`]: each lon/lat vertex (degrees, WGS 84) goes to
/// the point of the frame's horizontal plane (ENU up = 0) that lies on the ellipsoid normal
/// through it, in local ENU metres. Heights play no part: the normal line is the same for every
/// height.
///
/// ```
/// use atoll::method::geodesy::{Geodetic, LocalFrame};
/// use atoll::method::geodesy::lonlat_polygon_to_enu;
/// use geo::polygon;
/// let frame = LocalFrame::new(Geodetic { latitude_deg: 0.0, longitude_deg: 0.0, height_m: 0.0 });
/// let p = polygon![(x: 0.0, y: 0.0), (x: 0.001, y: 0.0), (x: 0.0, y: 0.001)];
/// let enu = lonlat_polygon_to_enu(&p, &frame);
/// assert!((enu.exterior().0[1].x - 111.319).abs() < 0.01); // metres east
/// ```
pub fn lonlat_polygon_to_enu(polygon_lonlat: &Polygon<f64>, frame: &LocalFrame) -> Polygon<f64> {
    polygon_lonlat.map_coords(|c| {
        let at = |height_m| {
            frame.geodetic_to_enu(&Geodetic {
                latitude_deg: c.y,
                longitude_deg: c.x,
                height_m,
            })
        };
        // The normal is a straight line, affine in height: intersect it with up = 0.
        let p0 = at(0.0);
        let normal = at(1.0) - p0;
        let h = if normal.z.abs() > 1e-12 {
            -p0.z / normal.z
        } else {
            0.0
        };
        let p = p0 + normal * h;
        Coord { x: p.x, y: p.y }
    })
}

/// Angle wrapped into [-180, 180), degrees.
fn wrap_deg(a: f64) -> f64 {
    (a + 180.0).rem_euclid(360.0) - 180.0
}
