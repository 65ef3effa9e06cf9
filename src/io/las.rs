//! LAS 1.4 / LAZ writer for the island points in a projected CRS, for QGIS's point-cloud layer
//! and PDAL.
//!
//! Points are written as LAS 1.4 R15 point format 7 (with RGB) or 6 (without), coordinates in
//! metres of a projected CRS with an EPSG code (the products' CRS: a WGS 84 / UTM zone, EPSG
//! 326zz / 327zz, unless another was asked for; its WKT from [`Crs::wkt`]) with scale 0.001 (1 mm) and offsets at the
//! data's centre rounded to whole metres. Colours (8-bit sRGB) are scaled to LAS's 16 bits
//! (× 257); each point carries its ASPRS class ([`LasCloud::classes`]; 0, "never classified",
//! without). With [`LasCompression::Laz`] the points are compressed with the pure-Rust `laz`
//! crate.
//!
//! The header follows R15 for formats 6–10: the legacy point counts are 0 (the 64-bit counts
//! hold them), the creation day and year are set ([`LasMeta::creation_date`]), and the CRS is an
//! OGC WKT VLR (`LASF_Projection`, record 2112, described "OGC WKT coordinate system").
//!
//! **Vertical reference.** z is the height in metres above [`LasMeta::vertical`]'s sea surface,
//! a level given in metres above mean sea level as Google Earth Studio's altitudes are (EGM96,
//! per Google); without one z is the tracking's own height. With a sea surface the WKT is a
//! `COMPD_CS` of the projected `PROJCS` and a `VERT_CS`: "EGM96 height" (EPSG:5773) when the sea
//! surface is mean sea level itself, else a local "height above the water level" whose datum's
//! name gives the level (datum type 2005, geoid-based). An `atoll` VLR (record
//! [`VERTICAL_VLR_RECORD_ID`], described "vertical reference (JSON)") holds the same as JSON:
//! `{"z": "height above mean sea level (Google Earth Studio altitude datum, EGM96 per Google)",
//! "unit": "metre", "sea_surface_above_mean_sea_level_m": 0.0, "latitude_deg": 40.69,
//! "longitude_deg": -74.05}` (height above mean sea level = z +
//! `sea_surface_above_mean_sea_level_m`).
//!
//! ```
//! use atoll::io::las::{encode_las, LasCloud, LasCompression, LasMeta};
//! // Two points in WGS 84 / UTM zone 18N (EPSG:32618), metres.
//! let pts = [[580_735.871, 4_504_695.165, 3.2], [580_736.5, 4_504_696.0, 4.0]];
//! let bytes = encode_las(&LasCloud::new(&pts), &LasMeta::new(32618), LasCompression::None).unwrap();
//! assert_eq!(&bytes[..4], b"LASF");
//! ```

use crate::method::crs::{Crs, CrsError};
use las::point::Classification;
use las::{Builder, Color, Point, Transform, Vector, Version, Vlr, Writer};
use std::fmt::Debug;
use std::io::{Cursor, Seek, SeekFrom, Write};

/// The user id of atoll's own VLRs.
pub const ATOLL_VLR_USER_ID: &str = "atoll";

/// The record id of the vertical-reference VLR (JSON, see the module documentation).
pub const VERTICAL_VLR_RECORD_ID: u16 = 1;

/// Byte offset of the legacy point count in a LAS header (followed by the five legacy counts by
/// return, 24 bytes in all).
const LEGACY_COUNTS_OFFSET: u64 = 107;

/// LAS coordinate resolution, metres.
pub const LAS_SCALE_M: f64 = 0.001;

/// Whether the point records are LAZ-compressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LasCompression {
    /// Plain LAS.
    #[default]
    None,
    /// LAZ (LASzip) compression.
    Laz,
}

impl LasCompression {
    /// LAZ for a path ending in `.laz` (any case), plain LAS otherwise.
    ///
    /// ```
    /// use atoll::io::las::LasCompression;
    /// assert_eq!(LasCompression::for_path("out/island.LAZ".as_ref()), LasCompression::Laz);
    /// ```
    pub fn for_path(path: &std::path::Path) -> LasCompression {
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("laz") => LasCompression::Laz,
            _ => LasCompression::None,
        }
    }
}

/// Why a LAS file could not be written.
#[derive(Debug, thiserror::Error)]
pub enum LasError {
    /// The EPSG code is not a projected CRS in metres this build knows.
    #[error("the point cloud's CRS")]
    Crs(#[from] CrsError),
    /// Colours and points differ in number.
    #[error("{colors} colours for {points} points; pass one colour per point or none")]
    ColorCount {
        /// Points.
        points: usize,
        /// Colours.
        colors: usize,
    },
    /// Classes and points differ in number.
    #[error("{classes} classes for {points} points; pass one class per point or none")]
    ClassCount {
        /// Points.
        points: usize,
        /// Classes.
        classes: usize,
    },
    /// A class LAS 1.4 cannot hold (12, "overlap", is a flag in point formats 6–10).
    #[error("point {index} has class {class}, which LAS 1.4 point formats 6–10 cannot hold")]
    BadClass {
        /// Index of the point.
        index: usize,
        /// The class.
        class: u8,
    },
    /// The creation date is not a day of a year.
    #[error("day {day_of_year} of year {year} is not a date")]
    BadDate {
        /// The year.
        year: u16,
        /// The day of the year, 1-based.
        day_of_year: u16,
    },
    /// The sea surface's offset or position is not finite.
    #[error("the sea surface's offset or position is not finite: {0:?}")]
    BadVertical(SeaSurface),
    /// A coordinate is NaN or infinite.
    #[error("point {index} has a non-finite coordinate {value:?}; drop such points first")]
    NonFinite {
        /// Index of the point.
        index: usize,
        /// Its coordinates.
        value: [f64; 3],
    },
    /// The points span more than 1 mm integers can hold around one offset (about ±2147 km).
    #[error(
        "the points span more than ±2147 km around their centre; LAS at 1 mm cannot hold them"
    )]
    TooWide,
    /// The las crate refused (including write errors).
    #[error("LAS encoding failed: {0}")]
    Las(#[from] las::Error),
}

/// The points to write: easting, northing and height (metres), with optional colours and
/// ASPRS classes, one per point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LasCloud<'a> {
    /// Easting, northing (metres of [`LasMeta::epsg`]) and height (metres above
    /// [`LasMeta::vertical`]).
    pub points_xy: &'a [[f64; 3]],
    /// 8-bit sRGB colours (point format 7), or none (format 6).
    pub colors: Option<&'a [[u8; 3]]>,
    /// ASPRS classes (LAS 1.4 table 17: 1 unclassified, 2 ground, 7 low noise, 9 water, ...),
    /// or none (every point 0, "never classified").
    pub classes: Option<&'a [u8]>,
}

impl<'a> LasCloud<'a> {
    /// Points alone, without colours or classes.
    ///
    /// ```
    /// let pts = [[580_735.871, 4_504_695.165, 3.2]]; // EPSG:32618, metres
    /// assert!(atoll::io::las::LasCloud::new(&pts).colors.is_none());
    /// ```
    pub fn new(points_xy: &'a [[f64; 3]]) -> LasCloud<'a> {
        LasCloud {
            points_xy,
            colors: None,
            classes: None,
        }
    }
}

/// The surface z is measured from: a water level at a height above mean sea level (the Google
/// Earth Studio altitude datum, EGM96 per Google), near a position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeaSurface {
    /// Height of the sea surface above mean sea level, metres (0: mean sea level itself).
    pub above_msl_m: f64,
    /// Latitude where it was measured (the scene's origin), degrees (WGS 84).
    pub latitude_deg: f64,
    /// Longitude where it was measured, degrees (WGS 84).
    pub longitude_deg: f64,
}

/// A file creation date, as the LAS header holds it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CreationDate {
    /// The year (Gregorian, e.g. 2026).
    pub year: u16,
    /// The day of the year, 1 = 1 January.
    pub day_of_year: u16,
}

impl CreationDate {
    /// The UTC day of `seconds` after 1970-01-01T00:00:00Z; `None` outside the years 0–65535.
    ///
    /// ```
    /// use atoll::io::las::CreationDate;
    /// // 2024-03-01T12:00:00Z is day 61 of the leap year 2024.
    /// assert_eq!(
    ///     CreationDate::from_unix_seconds(1_709_294_400),
    ///     Some(CreationDate { year: 2024, day_of_year: 61 })
    /// );
    /// ```
    pub fn from_unix_seconds(seconds: i64) -> Option<CreationDate> {
        use chrono::Datelike;
        let date = chrono::DateTime::from_timestamp(seconds, 0)?.date_naive();
        Some(CreationDate {
            year: u16::try_from(date.year()).ok()?,
            day_of_year: u16::try_from(date.ordinal()).ok()?,
        })
    }

    /// Today (UTC), or the day of `SOURCE_DATE_EPOCH` (seconds) when that is set, for
    /// reproducible files; `None` when neither can be read.
    ///
    /// ```
    /// assert!(atoll::io::las::CreationDate::today().unwrap().year >= 2024);
    /// ```
    pub fn today() -> Option<CreationDate> {
        let seconds = match std::env::var("SOURCE_DATE_EPOCH") {
            Ok(v) => v.trim().parse::<i64>().ok()?,
            Err(_) => std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .ok()
                .and_then(|d| i64::try_from(d.as_secs()).ok())?,
        };
        CreationDate::from_unix_seconds(seconds)
    }
}

/// What the header says of the points: their CRS, vertical reference and creation date.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LasMeta {
    /// The EPSG code of x and y: a projected CRS in metres (a WGS 84 / UTM zone, 326zz / 327zz,
    /// or any such code PROJ knows with the `proj` feature).
    pub epsg: u32,
    /// The surface z is measured from; `None`: the WGS 84 ellipsoid.
    pub vertical: Option<SeaSurface>,
    /// The creation date; `None` leaves it 0 (unknown).
    pub creation_date: Option<CreationDate>,
}

impl LasMeta {
    /// Points in `epsg` with ellipsoidal heights and no date.
    ///
    /// ```
    /// assert_eq!(atoll::io::las::LasMeta::new(32618).epsg, 32618);
    /// ```
    pub fn new(epsg: u32) -> LasMeta {
        LasMeta {
            epsg,
            vertical: None,
            creation_date: None,
        }
    }
}

/// The WKT of the CRS of `meta`: the UTM `PROJCS`, or with a sea surface a `COMPD_CS` of it and
/// the sea surface's `VERT_CS` (see the module documentation).
///
/// ```
/// use atoll::io::las::{las_wkt, LasMeta, SeaSurface};
/// let sea = SeaSurface { above_msl_m: 0.0, latitude_deg: 40.69, longitude_deg: -74.05 };
/// let wkt = las_wkt(&LasMeta { vertical: Some(sea), ..LasMeta::new(32618) }).unwrap();
/// assert!(wkt.starts_with("COMPD_CS["));
/// assert!(wkt.contains("VERT_CS[\"EGM96 height\"")); // EPSG:5773
/// let tide = SeaSurface { above_msl_m: 0.8, ..sea }; // a water level 0.8 m above it
/// let wkt = las_wkt(&LasMeta { vertical: Some(tide), ..LasMeta::new(32618) }).unwrap();
/// assert!(wkt.contains("+0.800 m above mean sea level"));
/// ```
pub fn las_wkt(meta: &LasMeta) -> Result<String, LasError> {
    let crs = Crs::from_epsg(meta.epsg)?.for_products()?;
    let Some(sea) = meta.vertical else {
        return Ok(crs.wkt());
    };
    if ![sea.above_msl_m, sea.latitude_deg, sea.longitude_deg]
        .iter()
        .all(|v| v.is_finite())
    {
        return Err(LasError::BadVertical(sea));
    }
    const UNIT_UP: &str = "UNIT[\"metre\",1,AUTHORITY[\"EPSG\",\"9001\"]],AXIS[\"Up\",UP]";
    if sea.above_msl_m == 0.0 {
        return Ok(format!(
            concat!(
                "COMPD_CS[\"{name} + EGM96 height\",{projcs},",
                "VERT_CS[\"EGM96 height\",",
                "VERT_DATUM[\"EGM96 geoid\",2005,AUTHORITY[\"EPSG\",\"5171\"]],",
                "{unit_up},AUTHORITY[\"EPSG\",\"5773\"]]]"
            ),
            name = crs.name(),
            projcs = crs.wkt(),
            unit_up = UNIT_UP,
        ));
    }
    Ok(format!(
        concat!(
            "COMPD_CS[\"{name} + height above the water level\",{projcs},",
            "VERT_CS[\"height above the water level\",",
            "VERT_DATUM[\"water level {off:+.3} m above mean sea level (EGM96 height) ",
            "at {lat:.6},{lon:.6}\",2005],{unit_up}]]"
        ),
        name = crs.name(),
        projcs = crs.wkt(),
        off = sea.above_msl_m,
        lat = sea.latitude_deg,
        lon = sea.longitude_deg,
        unit_up = UNIT_UP,
    ))
}

/// What z is, in words: the height above mean sea level, or above a water level given above it.
///
/// ```
/// assert_eq!(atoll::io::las::height_words(0.0),
///     "height above mean sea level (Google Earth Studio altitude datum, EGM96 per Google)");
/// ```
pub fn height_words(above_msl_m: f64) -> String {
    const DATUM: &str = "Google Earth Studio altitude datum, EGM96 per Google";
    if above_msl_m == 0.0 {
        format!("height above mean sea level ({DATUM})")
    } else {
        format!("height above the water level {above_msl_m:+.2} m above mean sea level ({DATUM})")
    }
}

/// The JSON of the vertical-reference VLR (see the module documentation).
fn vertical_json(sea: &SeaSurface) -> Vec<u8> {
    serde_json::json!({
        "z": height_words(sea.above_msl_m),
        "unit": "metre",
        "sea_surface_above_mean_sea_level_m": sea.above_msl_m,
        "latitude_deg": sea.latitude_deg,
        "longitude_deg": sea.longitude_deg,
    })
    .to_string()
    .into_bytes()
}

/// Encodes points as LAS or LAZ in memory (for writers without `Seek`).
///
/// ```
/// use atoll::io::las::{encode_las, LasCloud, LasCompression, LasMeta};
/// let pts = [[321_358.394, 5_430_375.782, 12.0]]; // WGS 84 / UTM zone 60S, metres
/// let cloud = LasCloud { colors: Some(&[[200, 180, 90]]), classes: Some(&[2]), ..LasCloud::new(&pts) };
/// let bytes = encode_las(&cloud, &LasMeta::new(32760), LasCompression::Laz).unwrap();
/// assert_eq!(&bytes[..4], b"LASF");
/// ```
pub fn encode_las(
    cloud: &LasCloud,
    meta: &LasMeta,
    compression: LasCompression,
) -> Result<Vec<u8>, LasError> {
    Ok(write_las(Cursor::new(Vec::new()), cloud, meta, compression)?.into_inner())
}

/// Writes `cloud` to `w` as LAS 1.4 (LAZ with [`LasCompression::Laz`]) and returns `w`,
/// positioned at the end of what was written.
///
/// ```
/// use atoll::io::las::{write_las, LasCloud, LasCompression, LasMeta};
/// let out = std::io::Cursor::new(Vec::new());
/// let pts = [[580_735.871, 4_504_695.165, 3.2]]; // EPSG:32618, metres
/// let out = write_las(out, &LasCloud::new(&pts), &LasMeta::new(32618), LasCompression::None).unwrap();
/// assert!(out.into_inner().len() > 375);
/// ```
pub fn write_las<W>(
    mut w: W,
    cloud: &LasCloud,
    meta: &LasMeta,
    compression: LasCompression,
) -> Result<W, LasError>
where
    W: Write + Seek + Send + Sync + Debug + 'static,
{
    let wkt = las_wkt(meta)?;
    let classes = checked_classes(cloud)?;
    let offsets = checked_offsets(cloud.points_xy)?;
    let header = las_header(meta, wkt, offsets, cloud.colors.is_some(), compression)?;
    let start = w.stream_position().map_err(las::Error::from)?;
    let mut writer = Writer::new(w, header)?;
    for (i, p) in cloud.points_xy.iter().enumerate() {
        let color = cloud.colors.and_then(|c| c.get(i)).map(|c| Color {
            red: u16::from(c[0]) * 257,
            green: u16::from(c[1]) * 257,
            blue: u16::from(c[2]) * 257,
        });
        writer.write_point(Point {
            x: p[0],
            y: p[1],
            z: p[2],
            return_number: 1,
            number_of_returns: 1,
            gps_time: Some(0.0),
            color,
            classification: classes
                .as_ref()
                .map_or(Classification::CreatedNeverClassified, |c| c[i]),
            ..Default::default()
        })?;
    }
    let mut w = writer.into_inner()?;
    zero_legacy_counts(&mut w, start).map_err(las::Error::from)?;
    Ok(w)
}

/// The cloud's classes as LAS classifications, after checking that colours and classes have
/// one entry per point.
fn checked_classes(cloud: &LasCloud) -> Result<Option<Vec<Classification>>, LasError> {
    let points = cloud.points_xy.len();
    if let Some(c) = cloud.colors {
        if c.len() != points {
            return Err(LasError::ColorCount {
                points,
                colors: c.len(),
            });
        }
    }
    match cloud.classes {
        Some(c) if c.len() != points => Err(LasError::ClassCount {
            points,
            classes: c.len(),
        }),
        Some(c) => c
            .iter()
            .enumerate()
            .map(|(index, &class)| {
                Classification::new(class).map_err(|_| LasError::BadClass { index, class })
            })
            .collect::<Result<Vec<_>, _>>()
            .map(Some),
        None => Ok(None),
    }
}

/// The header's offsets: the rounded middle of the points' extent per axis, after checking
/// that every coordinate is finite and fits the 32-bit integers at [`LAS_SCALE_M`].
fn checked_offsets(points_xy: &[[f64; 3]]) -> Result<[f64; 3], LasError> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for (index, p) in points_xy.iter().enumerate() {
        if p.iter().any(|v| !v.is_finite()) {
            return Err(LasError::NonFinite { index, value: *p });
        }
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    if points_xy.is_empty() {
        return Ok([0.0; 3]);
    }
    let offsets = [0, 1, 2].map(|k| ((lo[k] + hi[k]) / 2.0).round());
    let limit_m = f64::from(i32::MAX) * LAS_SCALE_M;
    if (0..3).any(|k| (hi[k] - offsets[k]).max(offsets[k] - lo[k]) > limit_m) {
        return Err(LasError::TooWide);
    }
    Ok(offsets)
}

/// The LAS 1.4 header: point format 6 (7 with colours), the WKT and vertical VLRs, scale and
/// offsets, the creation date.
fn las_header(
    meta: &LasMeta,
    wkt: String,
    offsets: [f64; 3],
    colors: bool,
    compression: LasCompression,
) -> Result<las::Header, LasError> {
    let date = match meta.creation_date {
        Some(d) => Some(
            chrono::NaiveDate::from_yo_opt(i32::from(d.year), u32::from(d.day_of_year)).ok_or(
                LasError::BadDate {
                    year: d.year,
                    day_of_year: d.day_of_year,
                },
            )?,
        ),
        None => None,
    };
    let mut builder = Builder::from(Version::new(1, 4));
    let mut format = las::point::Format::new(if colors { 7 } else { 6 })?;
    format.is_compressed = compression == LasCompression::Laz;
    builder.point_format = format;
    builder.generating_software = format!("atoll {}", env!("CARGO_PKG_VERSION"));
    builder.system_identifier = "atoll island points".to_string();
    builder.date = date;
    builder.has_wkt_crs = true;
    builder.vlrs.push(Vlr {
        user_id: "LASF_Projection".to_string(),
        record_id: 2112,
        description: "OGC WKT coordinate system".to_string(),
        data: wkt.into_bytes(),
    });
    if let Some(sea) = &meta.vertical {
        builder.vlrs.push(Vlr {
            user_id: ATOLL_VLR_USER_ID.to_string(),
            record_id: VERTICAL_VLR_RECORD_ID,
            description: "vertical reference (JSON)".to_string(),
            data: vertical_json(sea),
        });
    }
    let t = |k: usize| Transform {
        scale: LAS_SCALE_M,
        offset: offsets[k],
    };
    builder.transforms = Vector {
        x: t(0),
        y: t(1),
        z: t(2),
    };
    Ok(builder.into_header()?)
}

/// LAS 1.4 R15: with point formats 6–10 the legacy counts must be 0 (readers take the 64-bit
/// counts); the las crate 0.11 fills them whenever they fit, so they are zeroed here, in the
/// header written at `start`.
fn zero_legacy_counts<W: Write + Seek>(w: &mut W, start: u64) -> std::io::Result<()> {
    w.seek(SeekFrom::Start(start + LEGACY_COUNTS_OFFSET))?;
    w.write_all(&[0u8; 24])?;
    w.seek(SeekFrom::End(0))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use las::Reader;
    use rand::{Rng, SeedableRng};

    fn cloud(n: usize) -> (Vec<[f64; 3]>, Vec<[u8; 3]>, Vec<u8>) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let pts = (0..n)
            .map(|_| {
                [
                    321_000.0 + rng.gen_range(0.0..900.0),
                    5_430_000.0 + rng.gen_range(0.0..700.0),
                    rng.gen_range(-1.0..40.0),
                ]
            })
            .collect();
        let cols = (0..n).map(|_| [rng.gen(), rng.gen(), rng.gen()]).collect();
        let classes = (0..n).map(|_| [1, 2, 7, 9][rng.gen_range(0..4)]).collect();
        (pts, cols, classes)
    }

    const SEA: SeaSurface = SeaSurface {
        above_msl_m: 18.25,
        latitude_deg: -41.2583,
        longitude_deg: 174.8676,
    };

    fn meta() -> LasMeta {
        LasMeta {
            vertical: Some(SEA),
            creation_date: Some(CreationDate {
                year: 2024,
                day_of_year: 366,
            }),
            ..LasMeta::new(32760)
        }
    }

    fn check(bytes: Vec<u8>, c: &LasCloud, m: &LasMeta, compressed: bool) {
        let pts = c.points_xy;
        // R15: the legacy counts (bytes 107..131) are 0 for point formats 6-10.
        let format = if c.colors.is_some() { 7u8 } else { 6 };
        assert_eq!(bytes[104], format | (0x80 * u8::from(compressed)));
        assert!(bytes[107..131].iter().all(|&b| b == 0), "legacy counts");
        let mut reader = Reader::new(Cursor::new(bytes)).unwrap();
        let header = reader.header().clone();
        assert_eq!(header.version(), Version::new(1, 4));
        assert_eq!(header.point_format().is_compressed, compressed);
        assert_eq!(header.number_of_points(), pts.len() as u64);
        let date = header.date().map(|d| {
            use chrono::Datelike;
            (d.year(), d.ordinal())
        });
        assert_eq!(
            date,
            m.creation_date
                .map(|d| (i32::from(d.year), u32::from(d.day_of_year)))
        );
        let wkt_vlr = header
            .vlrs()
            .iter()
            .find(|v| v.user_id == "LASF_Projection" && v.record_id == 2112)
            .unwrap();
        assert_eq!(wkt_vlr.description, "OGC WKT coordinate system");
        let wkt = String::from_utf8(header.get_wkt_crs_bytes().unwrap().to_vec()).unwrap();
        assert_eq!(wkt, las_wkt(m).unwrap());
        assert!(wkt.contains("WGS 84 / UTM zone 60S"), "{wkt}");
        assert!(wkt.contains("AUTHORITY[\"EPSG\",\"32760\"]]"));
        let vertical = header
            .vlrs()
            .iter()
            .find(|v| v.user_id == ATOLL_VLR_USER_ID && v.record_id == VERTICAL_VLR_RECORD_ID);
        match m.vertical {
            Some(sea) => {
                assert!(wkt.starts_with("COMPD_CS[") && wkt.contains("+18.250 m above"));
                assert!(wkt.contains("height above the water level"), "{wkt}");
                let json: serde_json::Value =
                    serde_json::from_slice(&vertical.unwrap().data).unwrap();
                assert_eq!(
                    json["sea_surface_above_mean_sea_level_m"].as_f64(),
                    Some(sea.above_msl_m)
                );
                assert_eq!(json["latitude_deg"].as_f64(), Some(sea.latitude_deg));
            }
            None => {
                assert!(wkt.starts_with("PROJCS["));
                assert!(vertical.is_none());
            }
        }
        assert!(header.has_wkt_crs());
        let data = reader.read_all().unwrap();
        let back: Vec<Point> = data.points().map(|p| p.unwrap()).collect();
        assert_eq!(back.len(), pts.len());
        for (i, (b, p)) in back.iter().zip(pts).enumerate() {
            // 1 mm quantisation: within half a millimetre.
            assert!((b.x - p[0]).abs() <= 0.0005 + 1e-9, "{} {}", b.x, p[0]);
            assert!((b.y - p[1]).abs() <= 0.0005 + 1e-9);
            assert!((b.z - p[2]).abs() <= 0.0005 + 1e-9);
            match c.colors {
                Some(c) => {
                    let col = b.color.unwrap();
                    assert_eq!(
                        [col.red / 257, col.green / 257, col.blue / 257],
                        [u16::from(c[i][0]), u16::from(c[i][1]), u16::from(c[i][2])]
                    );
                }
                None => assert!(b.color.is_none()),
            }
            let class = u8::from(b.classification);
            assert_eq!(class, c.classes.map_or(0, |c| c[i]));
        }
    }

    #[test]
    fn las_and_laz_round_trip() {
        let (pts, cols, classes) = cloud(3000);
        let full = LasCloud {
            points_xy: &pts,
            colors: Some(&cols),
            classes: Some(&classes),
        };
        let m = meta();
        let plain = encode_las(&full, &m, LasCompression::None).unwrap();
        check(plain.clone(), &full, &m, false);
        let laz = encode_las(&full, &m, LasCompression::Laz).unwrap();
        assert!(laz.len() < plain.len());
        check(laz, &full, &m, true);
        let grey = LasCloud::new(&pts);
        let bare = LasMeta::new(32760);
        check(
            encode_las(&grey, &bare, LasCompression::Laz).unwrap(),
            &grey,
            &bare,
            true,
        );
        let empty = LasCloud::new(&[]);
        check(
            encode_las(&empty, &m, LasCompression::None).unwrap(),
            &empty,
            &m,
            false,
        );
    }

    #[test]
    fn creation_dates() {
        assert_eq!(
            CreationDate::from_unix_seconds(0),
            Some(CreationDate {
                year: 1970,
                day_of_year: 1
            })
        );
        // 2024-12-31T23:59:59Z: day 366 of a leap year.
        assert_eq!(
            CreationDate::from_unix_seconds(1_735_689_599),
            Some(CreationDate {
                year: 2024,
                day_of_year: 366
            })
        );
        assert_eq!(CreationDate::from_unix_seconds(-86_400 * 366 * 2000), None);
    }

    #[test]
    fn bad_input_is_an_error() {
        let (pts, cols, classes) = cloud(3);
        let m = LasMeta::new(32760);
        let enc = |c: &LasCloud, m: &LasMeta| encode_las(c, m, LasCompression::None);
        assert!(matches!(
            enc(
                &LasCloud {
                    colors: Some(&cols[..2]),
                    ..LasCloud::new(&pts)
                },
                &m
            ),
            Err(LasError::ColorCount {
                points: 3,
                colors: 2
            })
        ));
        assert!(matches!(
            enc(
                &LasCloud {
                    classes: Some(&classes[..1]),
                    ..LasCloud::new(&pts)
                },
                &m
            ),
            Err(LasError::ClassCount {
                points: 3,
                classes: 1
            })
        ));
        assert!(matches!(
            enc(
                &LasCloud {
                    classes: Some(&[1, 12, 2]),
                    ..LasCloud::new(&pts)
                },
                &m
            ),
            Err(LasError::BadClass {
                index: 1,
                class: 12
            })
        ));
        assert!(matches!(
            enc(&LasCloud::new(&pts), &LasMeta::new(4326)),
            Err(LasError::Crs(CrsError::Geographic(_)))
        ));
        let bad_date = LasMeta {
            creation_date: Some(CreationDate {
                year: 2023,
                day_of_year: 366,
            }),
            ..m
        };
        assert!(matches!(
            enc(&LasCloud::new(&pts), &bad_date),
            Err(LasError::BadDate { .. })
        ));
        let bad_sea = LasMeta {
            vertical: Some(SeaSurface {
                above_msl_m: f64::NAN,
                ..SEA
            }),
            ..m
        };
        assert!(matches!(
            enc(&LasCloud::new(&pts), &bad_sea),
            Err(LasError::BadVertical(_))
        ));
        let mut bad = pts.clone();
        bad[1][2] = f64::NAN;
        assert!(matches!(
            enc(&LasCloud::new(&bad), &m),
            Err(LasError::NonFinite { index: 1, .. })
        ));
        let wide = [[0.0, 0.0, 0.0], [5_000_000.0, 0.0, 0.0]];
        assert!(matches!(
            enc(&LasCloud::new(&wide), &m),
            Err(LasError::TooWide)
        ));
    }
}
