//! ESRI Shapefile polygons and attributes, through the `shapefile` crate.

use super::{RawFeature, ReferenceError};
use crate::method::crs::Crs;
use geo::{Contains, Coord, LineString, Point, Polygon};
use std::fs::File;
use std::io::{BufReader, Read, Seek};
use std::path::Path;

/// Bytes of a `.shp` or `.shx` file header.
const HEADER_BYTES: u64 = 100;

/// The polygon features of a `.shp` (with its `.dbf`), and the CRS of its `.prj` (an error when
/// the `.prj` is missing or unrecognised, to be replaced by `--reference-crs`).
pub(super) fn read(
    path: &Path,
) -> Result<(Vec<RawFeature>, Result<Crs, ReferenceError>), ReferenceError> {
    let shp_err = ReferenceError::ShapefileRead;
    // The `shapefile` crate sizes its buffers from the counts in the files; check them against
    // the files' real lengths first, so a lying header cannot ask for gigabytes.
    check_shp(path)?;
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
        Err(_) => Err(ReferenceError::UnknownCrs { prj: prj.clone() }),
    };
    Ok((features, crs))
}

fn invalid(what: String) -> ReferenceError {
    ReferenceError::Shapefile(what)
}

/// Reads a 100-byte `.shp`/`.shx` header and returns the file length it declares, bytes,
/// checked against the real length `actual`.
fn declared_length(r: &mut impl Read, actual: u64, name: &str) -> Result<u64, ReferenceError> {
    let mut header = [0u8; HEADER_BYTES as usize];
    r.read_exact(&mut header)
        .map_err(|_| invalid(format!("the {name} is shorter than its 100-byte header")))?;
    if header[0..4] != 9994i32.to_be_bytes() {
        return Err(invalid(format!(
            "the {name} does not start with the file code 9994"
        )));
    }
    let words = i32::from_be_bytes([header[24], header[25], header[26], header[27]]);
    let declared = u64::try_from(words).unwrap_or(0) * 2;
    if declared < HEADER_BYTES || declared > actual {
        return Err(invalid(format!(
            "the {name} header states a length of {declared} bytes but the file has {actual}; \
             it is truncated or not a shapefile"
        )));
    }
    Ok(declared)
}

/// Checks the records of a `.shp` before the `shapefile` crate reads them: each lies within
/// the file, and the part and point counts of each multi-point shape fit in its record (the
/// crate sizes its buffers from them). With a `.shx` the records are where it says, as the
/// crate reads them; without, one after the other.
fn check_shp(path: &Path) -> Result<(), ReferenceError> {
    let file = File::open(path)?;
    let actual = file.metadata()?.len();
    let mut r = BufReader::new(file);
    let end = declared_length(&mut r, actual, ".shp")?;
    let shx = path.with_extension("shx");
    if shx.exists() {
        // The crate seeks to each listed offset, wherever it points.
        for (i, at) in shx_offsets(&shx)?.into_iter().enumerate() {
            r.seek(std::io::SeekFrom::Start(at))?;
            check_record(&mut r, at, actual, i + 1)?;
        }
        return Ok(());
    }
    let mut at = HEADER_BYTES;
    let mut record = 0;
    while at + 8 <= end {
        record += 1;
        let content = check_record(&mut r, at, end, record)?;
        at += 8 + content;
    }
    Ok(())
}

/// The byte offsets of the records listed in a `.shx` index.
fn shx_offsets(path: &Path) -> Result<Vec<u64>, ReferenceError> {
    let file = File::open(path)?;
    let actual = file.metadata()?.len();
    let mut r = BufReader::new(file);
    let declared = declared_length(&mut r, actual, ".shx")?;
    let entries = (declared - HEADER_BYTES) / 8;
    let mut offsets = Vec::new();
    for _ in 0..entries {
        let mut entry = [0u8; 8];
        r.read_exact(&mut entry)?;
        let words = i32::from_be_bytes([entry[0], entry[1], entry[2], entry[3]]);
        offsets.push(u64::try_from(words).unwrap_or(u64::MAX / 4) * 2);
    }
    Ok(offsets)
}

/// Checks the record at byte `at` (the reader is there) and skips to its end; returns its
/// content length, bytes.
fn check_record<R: Read + Seek>(
    r: &mut R,
    at: u64,
    end: u64,
    record: usize,
) -> Result<u64, ReferenceError> {
    let bad = |why: String| invalid(format!("record {record} (byte {at}): {why}"));
    let mut head = [0u8; 8];
    r.read_exact(&mut head)
        .map_err(|_| bad("the record header is cut off".into()))?;
    let words = i32::from_be_bytes([head[4], head[5], head[6], head[7]]);
    let content = u64::try_from(words).unwrap_or(0) * 2;
    if words < 2 || at + 8 + content > end {
        return Err(bad(format!(
            "a content length of {words} words does not fit in the file"
        )));
    }
    let mut body = [0u8; 44];
    let mut n = usize::try_from(content).map_or(44, |c| c.min(44));
    r.read_exact(&mut body[..n])?;
    let int = |o: usize| i32::from_le_bytes([body[o], body[o + 1], body[o + 2], body[o + 3]]);
    let shape_type = int(0);
    // Bytes before the arrays, bytes per part, and where the counts are.
    let layout = match shape_type {
        3 | 5 | 13 | 15 | 23 | 25 => Some((44u64, 4u64, Some(36), 40)),
        31 => Some((44, 8, Some(36), 40)),
        8 | 18 | 28 => Some((40, 0, None, 36)),
        _ => None,
    };
    if let Some((fixed, per_part, parts_at, points_at)) = layout {
        if content < fixed {
            return Err(bad(format!(
                "a shape of type {shape_type} needs at least {fixed} bytes, the record has \
                 {content}"
            )));
        }
        let count = |o: usize| u64::try_from(int(o)).ok();
        let parts = parts_at.map_or(Some(0), count);
        let (Some(parts), Some(points)) = (parts, count(points_at)) else {
            return Err(bad("a negative part or point count".into()));
        };
        let needed = fixed + per_part * parts + 16 * points;
        if needed > content {
            return Err(bad(format!(
                "{parts} parts and {points} points need {needed} bytes, the record has {content}"
            )));
        }
        // Each part starts at a point index, in order, within the points (the crate sizes each
        // part's buffer from the difference).
        let mut previous = 0u64;
        for part in 0..parts {
            let mut b = [0u8; 4];
            r.read_exact(&mut b)?;
            let start = u64::try_from(i32::from_le_bytes(b)).unwrap_or(u64::MAX);
            if start < previous || start > points || (part == 0 && start != 0) {
                return Err(bad(format!(
                    "part {part} starts at point {} (parts must start in order within the {points} \
                     points, the first at 0)",
                    i32::from_le_bytes(b)
                )));
            }
            previous = start;
        }
        n += 4 * usize::try_from(parts).unwrap_or(0);
    }
    let skip = i64::try_from(content).unwrap_or(i64::MAX) - n as i64;
    r.seek_relative(skip)?;
    Ok(content)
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
