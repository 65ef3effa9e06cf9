//! OGC GeoPackage polygon features (SQLite), through `rusqlite` with its bundled SQLite.
//!
//! Every feature table listed in `gpkg_contents` is read; its geometry column comes from
//! `gpkg_geometry_columns` and its CRS from `gpkg_spatial_ref_sys` (the EPSG code when the
//! organisation is EPSG, else the WKT definition). Geometries are GeoPackage binary: the `GP`
//! header (version, flags, SRS id, optional envelope), parsed here, followed by ISO or extended
//! WKB, read with the `wkb` crate.

use super::{RawFeature, ReferenceError};
use crate::method::crs::Crs;
use geo::{Coord, LineString, Polygon};
use geo_traits::{
    CoordTrait, GeometryTrait, GeometryType, LineStringTrait, MultiPolygonTrait, PolygonTrait,
};
use rusqlite::types::ValueRef;
use rusqlite::{Connection, OpenFlags};
use std::path::Path;

fn sql_err(source: rusqlite::Error) -> ReferenceError {
    ReferenceError::Sqlite {
        what: String::new(),
        source,
    }
}

/// The polygon features of every feature table, and the CRS of the first table that has any.
pub(super) fn read(
    path: &Path,
) -> Result<(Vec<RawFeature>, Result<Crs, ReferenceError>), ReferenceError> {
    let db =
        Connection::open_with_flags(path, OpenFlags::SQLITE_OPEN_READ_ONLY).map_err(sql_err)?;
    let mut tables: Vec<(String, i64, String)> = Vec::new();
    {
        let mut stmt = db
            .prepare(
                "SELECT c.table_name, c.srs_id, g.column_name FROM gpkg_contents c \
                 JOIN gpkg_geometry_columns g ON g.table_name = c.table_name \
                 WHERE c.data_type = 'features' ORDER BY c.table_name",
            )
            .map_err(|e| {
                ReferenceError::GeoPackage(format!(
                    "{e}; is this a GeoPackage (gpkg_contents, gpkg_geometry_columns)?"
                ))
            })?;
        let rows = stmt
            .query_map([], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)))
            .map_err(sql_err)?;
        for row in rows {
            tables.push(row.map_err(sql_err)?);
        }
    }
    let mut features = Vec::new();
    let mut crs: Option<Result<Crs, ReferenceError>> = None;
    for (table, srs_id, geom_col) in &tables {
        let before = features.len();
        read_table(&db, table, geom_col, &mut features)?;
        if crs.is_none() && features.len() > before {
            crs = Some(table_crs(&db, *srs_id));
        }
    }
    let crs = crs.unwrap_or_else(|| {
        Err(ReferenceError::GeoPackage(
            "no feature table holds polygons".to_string(),
        ))
    });
    Ok((features, crs))
}

fn quoted(name: &str) -> String {
    format!("\"{}\"", name.replace('"', "\"\""))
}

fn read_table(
    db: &Connection,
    table: &str,
    geom_col: &str,
    out: &mut Vec<RawFeature>,
) -> Result<(), ReferenceError> {
    let mut stmt = db
        .prepare(&format!("SELECT * FROM {}", quoted(table)))
        .map_err(sql_err)?;
    let names: Vec<String> = stmt.column_names().iter().map(|s| s.to_string()).collect();
    let geom_index = names
        .iter()
        .position(|n| n.eq_ignore_ascii_case(geom_col))
        .ok_or_else(|| {
            ReferenceError::GeoPackage(format!("table {table} has no column {geom_col}"))
        })?;
    let mut rows = stmt.query([]).map_err(sql_err)?;
    let mut row_number = 0usize;
    while let Some(row) = rows.next().map_err(sql_err)? {
        row_number += 1;
        let mut attributes = Vec::new();
        let mut polygons = Vec::new();
        for (i, name) in names.iter().enumerate() {
            let value = row.get_ref(i).map_err(sql_err)?;
            if i == geom_index {
                if let ValueRef::Blob(blob) = value {
                    polygons = parse_gpkg_geometry(blob).map_err(|why| {
                        ReferenceError::GeoPackage(format!("{table} row {row_number}: {why}"))
                    })?;
                }
                continue;
            }
            let text = match value {
                ValueRef::Null => String::new(),
                ValueRef::Integer(v) => v.to_string(),
                ValueRef::Real(v) => v.to_string(),
                ValueRef::Text(t) => String::from_utf8_lossy(t).into_owned(),
                ValueRef::Blob(_) => continue,
            };
            attributes.push((name.clone(), text));
        }
        if !polygons.is_empty() {
            attributes.sort();
            out.push(RawFeature {
                polygons,
                attributes,
            });
        }
    }
    Ok(())
}

fn table_crs(db: &Connection, srs_id: i64) -> Result<Crs, ReferenceError> {
    let row: (String, i64, String) = db
        .query_row(
            "SELECT organization, organization_coordsys_id, definition FROM gpkg_spatial_ref_sys \
             WHERE srs_id = ?1",
            [srs_id],
            |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)),
        )
        .map_err(|source| ReferenceError::Sqlite {
            what: format!("SRS {srs_id}: "),
            source,
        })?;
    let (org, code, wkt) = row;
    if org.eq_ignore_ascii_case("epsg") {
        if let Ok(code) = u32::try_from(code) {
            if let Ok(crs) = Crs::from_epsg(code) {
                return Ok(crs);
            }
        }
    }
    Crs::from_prj_wkt(&wkt).map_err(ReferenceError::from)
}

/// Polygons of a GeoPackage binary geometry (Polygon or MultiPolygon; other types give none).
fn parse_gpkg_geometry(blob: &[u8]) -> Result<Vec<Polygon<f64>>, String> {
    if blob.len() < 8 || &blob[0..2] != b"GP" {
        return Err("not a GeoPackage binary geometry (no GP header)".to_string());
    }
    let flags = blob[3];
    if flags & 0b0010_0000 != 0 {
        return Err("extended GeoPackage geometries are not read".to_string());
    }
    let envelope = match (flags >> 1) & 0b111 {
        0 => 0,
        1 => 32,
        2 | 3 => 48,
        4 => 64,
        e => return Err(format!("invalid envelope indicator {e}")),
    };
    if flags & 0b0001_0000 != 0 {
        return Ok(Vec::new()); // empty geometry
    }
    let wkb = &blob[8 + envelope..];
    // Other geometry types (points, lines, curves) hold no polygons: skipped, not refused.
    match wkb_base_type(wkb)? {
        3 | 6 => {}
        _ => return Ok(Vec::new()),
    }
    let geometry = wkb::reader::read_wkb(wkb).map_err(|e| format!("invalid WKB: {e}"))?;
    Ok(match geometry.as_type() {
        GeometryType::Polygon(p) => vec![to_polygon(p)],
        GeometryType::MultiPolygon(mp) => mp.polygons().map(|p| to_polygon(&p)).collect(),
        _ => Vec::new(),
    })
}

/// The base type (1 point … 7 collection, ISO Z/M codes and EWKB flags removed) of a WKB
/// geometry.
fn wkb_base_type(wkb: &[u8]) -> Result<u32, String> {
    let (Some(&order), Some(code)) = (wkb.first(), wkb.get(1..5)) else {
        return Err("WKB truncated at byte 0".to_string());
    };
    let code: [u8; 4] = code.try_into().map_err(|_| "WKB truncated at byte 1")?;
    let raw = if order == 1 {
        u32::from_le_bytes(code)
    } else {
        u32::from_be_bytes(code)
    };
    Ok((raw & 0x0FFF_FFFF) % 1000)
}

/// A `wkb` polygon as a `geo` polygon (x and y; z and m dropped).
fn to_polygon(p: &impl PolygonTrait<T = f64>) -> Polygon<f64> {
    let exterior = p
        .exterior()
        .map_or_else(|| LineString(Vec::new()), |r| line(&r));
    Polygon::new(exterior, p.interiors().map(|r| line(&r)).collect())
}

/// The x and y of a `wkb` ring.
fn line(r: &impl LineStringTrait<T = f64>) -> LineString<f64> {
    LineString(r.coords().map(|c| Coord { x: c.x(), y: c.y() }).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// GeoPackage binary of a WKB geometry, with an xy envelope when `envelope` is set.
    fn gp_blob(wkb: &[u8], srs_id: i32, envelope: Option<[f64; 4]>) -> Vec<u8> {
        let mut b = vec![b'G', b'P', 0, 1 | if envelope.is_some() { 0b10 } else { 0 }];
        b.extend_from_slice(&srs_id.to_le_bytes());
        if let Some(e) = envelope {
            for v in e {
                b.extend_from_slice(&v.to_le_bytes());
            }
        }
        b.extend_from_slice(wkb);
        b
    }

    /// WKB of a polygon (rings of xy), little or big endian, with a zero z when `z` is set.
    fn wkb_polygon(rings: &[&[(f64, f64)]], little: bool, z: bool) -> Vec<u8> {
        let u32b = |v: u32| {
            if little {
                v.to_le_bytes()
            } else {
                v.to_be_bytes()
            }
        };
        let f64b = |v: f64| {
            if little {
                v.to_le_bytes()
            } else {
                v.to_be_bytes()
            }
        };
        let mut b = vec![u8::from(little)];
        b.extend_from_slice(&u32b(if z { 1003 } else { 3 }));
        b.extend_from_slice(&u32b(rings.len() as u32));
        for ring in rings {
            b.extend_from_slice(&u32b(ring.len() as u32));
            for (x, y) in *ring {
                b.extend_from_slice(&f64b(*x));
                b.extend_from_slice(&f64b(*y));
                if z {
                    b.extend_from_slice(&f64b(0.0));
                }
            }
        }
        b
    }

    fn square(x0: f64, y0: f64, s: f64) -> Vec<(f64, f64)> {
        vec![
            (x0, y0),
            (x0 + s, y0),
            (x0 + s, y0 + s),
            (x0, y0 + s),
            (x0, y0),
        ]
    }

    #[test]
    fn reads_polygons_attributes_and_crs_of_a_geopackage() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("islands.gpkg");
        let db = Connection::open(&path).unwrap();
        db.execute_batch(
            "CREATE TABLE gpkg_spatial_ref_sys (srs_name TEXT, srs_id INTEGER PRIMARY KEY,
               organization TEXT, organization_coordsys_id INTEGER, definition TEXT, description TEXT);
             INSERT INTO gpkg_spatial_ref_sys VALUES ('NZTM', 2193, 'EPSG', 2193, 'undefined', '');
             CREATE TABLE gpkg_contents (table_name TEXT PRIMARY KEY, data_type TEXT, identifier TEXT,
               srs_id INTEGER);
             INSERT INTO gpkg_contents VALUES ('coast', 'features', 'coast', 2193);
             CREATE TABLE gpkg_geometry_columns (table_name TEXT, column_name TEXT,
               geometry_type_name TEXT, srs_id INTEGER, z INTEGER, m INTEGER);
             INSERT INTO gpkg_geometry_columns VALUES ('coast', 'geom', 'POLYGON', 2193, 0, 0);
             CREATE TABLE coast (fid INTEGER PRIMARY KEY, geom BLOB, name TEXT);",
        )
        .unwrap();
        // A lagoon island (little endian, envelope), a big-endian 3-D one, and a broken blob
        // in a row that must be reported.
        let outer = square(1_750_000.0, 5_430_000.0, 100.0);
        let hole = square(1_750_040.0, 5_430_040.0, 10.0);
        let a = gp_blob(
            &wkb_polygon(&[&outer, &hole], true, false),
            2193,
            Some([1_750_000.0, 1_750_100.0, 5_430_000.0, 5_430_100.0]),
        );
        let b = gp_blob(
            &wkb_polygon(&[&square(1_751_000.0, 5_431_000.0, 50.0)], false, true),
            2193,
            None,
        );
        db.execute(
            "INSERT INTO coast (geom, name) VALUES (?1, 'Lagoon Island')",
            [&a],
        )
        .unwrap();
        db.execute("INSERT INTO coast (geom, name) VALUES (?1, 'Rock')", [&b])
            .unwrap();
        drop(db);
        let (features, crs) = read(&path).unwrap();
        assert_eq!(crs.unwrap().epsg(), Some(2193));
        assert_eq!(features.len(), 2);
        assert_eq!(features[0].polygons[0].interiors().len(), 1);
        assert_eq!(
            features[0].polygons[0].exterior().0[2],
            Coord {
                x: 1_750_100.0,
                y: 5_430_100.0
            }
        );
        assert_eq!(
            features[1].polygons[0].exterior().0[1],
            Coord {
                x: 1_751_050.0,
                y: 5_431_000.0
            }
        );
        assert!(features[1]
            .attributes
            .contains(&("name".to_string(), "Rock".to_string())));

        let db = Connection::open(&path).unwrap();
        db.execute(
            "INSERT INTO coast (geom, name) VALUES (?1, 'Bad')",
            [&b"GP\0\x01\x91\x08\0\0\x01\x03"[..]],
        )
        .unwrap();
        drop(db);
        let err = read(&path).err().expect("a truncated geometry is an error");
        assert!(err.to_string().contains("coast row 3"), "{err}");
    }

    #[test]
    fn multipolygons_ewkb_and_other_types() {
        // A MultiPolygon Z of two squares (ISO, big endian).
        let mut multi = vec![0u8];
        multi.extend_from_slice(&1006u32.to_be_bytes());
        multi.extend_from_slice(&2u32.to_be_bytes());
        multi.extend(wkb_polygon(&[&square(0.0, 0.0, 1.0)], false, true));
        multi.extend(wkb_polygon(&[&square(5.0, 5.0, 2.0)], false, true));
        let polys = parse_gpkg_geometry(&gp_blob(&multi, 4326, None)).unwrap();
        assert_eq!(polys.len(), 2);
        assert_eq!(polys[1].exterior().0[2], Coord { x: 7.0, y: 7.0 });
        // EWKB: a polygon with the SRID flag and an SRID before its rings.
        let iso = wkb_polygon(&[&square(1.0, 2.0, 3.0)], true, false);
        let mut ewkb = vec![1u8];
        ewkb.extend_from_slice(&(3u32 | 0x2000_0000).to_le_bytes());
        ewkb.extend_from_slice(&4326u32.to_le_bytes());
        ewkb.extend_from_slice(&iso[5..]);
        let polys = parse_gpkg_geometry(&gp_blob(&ewkb, 4326, None)).unwrap();
        assert_eq!(polys[0].exterior().0[1], Coord { x: 4.0, y: 2.0 });
        // A point holds no polygon; a truncated ring is an error.
        let mut point = vec![1u8];
        point.extend_from_slice(&1u32.to_le_bytes());
        point.extend_from_slice(&1.0f64.to_le_bytes());
        point.extend_from_slice(&2.0f64.to_le_bytes());
        assert!(parse_gpkg_geometry(&gp_blob(&point, 4326, None))
            .unwrap()
            .is_empty());
        assert!(parse_gpkg_geometry(&gp_blob(&iso[..iso.len() - 8], 4326, None)).is_err());
    }

    #[test]
    fn a_plain_sqlite_file_is_not_a_geopackage() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.gpkg");
        Connection::open(&path)
            .unwrap()
            .execute_batch("CREATE TABLE t (a INTEGER);")
            .unwrap();
        let err = read(&path).err().expect("error");
        assert!(err.to_string().contains("GeoPackage"), "{err}");
    }
}
