//! LAS 1.4 / LAZ writer for the island points in UTM, for QGIS's point-cloud layer and PDAL.
//!
//! Points are written as LAS 1.4 point format 7 (with RGB) or 6 (without), coordinates in metres
//! of a WGS 84 / UTM zone (EPSG 326zz / 327zz) with scale 0.001 (1 mm) and offsets at the data's
//! centre rounded to whole metres; z is the ellipsoidal height in metres. The CRS is recorded as
//! an OGC WKT VLR (LASF_Projection, record 2112), the form LAS 1.4 requires for formats 6–10.
//! Colours (8-bit sRGB) are scaled to LAS's 16 bits (× 257). With [`LasCompression::Laz`] the
//! points are compressed with the pure-Rust `laz` crate.
//!
//! ```
//! use atoll::io::las::{encode_las, LasCompression};
//! // Two points in WGS 84 / UTM zone 18N (EPSG:32618), metres.
//! let pts = [[580_735.871, 4_504_695.165, 3.2], [580_736.5, 4_504_696.0, 4.0]];
//! let bytes = encode_las(&pts, None, 32618, LasCompression::None).unwrap();
//! assert_eq!(&bytes[..4], b"LASF");
//! ```

use crate::utm::UtmZone;
use las::{Builder, Color, Point, Transform, Vector, Version, Writer};
use std::fmt::Debug;
use std::io::{Cursor, Seek, Write};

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
    /// The EPSG code is not a WGS 84 / UTM zone.
    #[error(
        "EPSG {0} is not a WGS 84 / UTM zone (32601–32660, 32701–32760); only UTM is supported"
    )]
    NotUtm(u32),
    /// Colours and points differ in number.
    #[error("{colors} colours for {points} points; pass one colour per point or none")]
    ColorCount {
        /// Points.
        points: usize,
        /// Colours.
        colors: usize,
    },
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

/// Encodes points as LAS or LAZ in memory (for writers without `Seek`).
///
/// ```
/// use atoll::io::las::{encode_las, LasCompression};
/// let pts = [[321_358.394, 5_430_375.782, 12.0]]; // WGS 84 / UTM zone 60S, metres
/// let bytes = encode_las(&pts, Some(&[[200, 180, 90]]), 32760, LasCompression::Laz).unwrap();
/// assert_eq!(&bytes[..4], b"LASF");
/// ```
pub fn encode_las(
    points_utm: &[[f64; 3]],
    colors: Option<&[[u8; 3]]>,
    epsg: u32,
    compression: LasCompression,
) -> Result<Vec<u8>, LasError> {
    Ok(write_las(
        Cursor::new(Vec::new()),
        points_utm,
        colors,
        epsg,
        compression,
    )?
    .into_inner())
}

/// Writes points (UTM easting, northing, ellipsoidal height, metres, in the zone of `epsg`) with
/// optional colours to `w` and returns `w`.
///
/// ```
/// use atoll::io::las::{write_las, LasCompression};
/// let out = std::io::Cursor::new(Vec::new());
/// let pts = [[580_735.871, 4_504_695.165, 3.2]]; // EPSG:32618, metres
/// let out = write_las(out, &pts, None, 32618, LasCompression::None).unwrap();
/// assert!(out.into_inner().len() > 375);
/// ```
pub fn write_las<W>(
    w: W,
    points_utm: &[[f64; 3]],
    colors: Option<&[[u8; 3]]>,
    epsg: u32,
    compression: LasCompression,
) -> Result<W, LasError>
where
    W: Write + Seek + Send + Sync + Debug + 'static,
{
    let zone = UtmZone::from_epsg(epsg).ok_or(LasError::NotUtm(epsg))?;
    if let Some(c) = colors {
        if c.len() != points_utm.len() {
            return Err(LasError::ColorCount {
                points: points_utm.len(),
                colors: c.len(),
            });
        }
    }
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for (index, p) in points_utm.iter().enumerate() {
        if p.iter().any(|v| !v.is_finite()) {
            return Err(LasError::NonFinite { index, value: *p });
        }
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let offset = |k: usize| {
        if points_utm.is_empty() {
            0.0
        } else {
            ((lo[k] + hi[k]) / 2.0).round()
        }
    };
    let offsets = [offset(0), offset(1), offset(2)];
    let limit_m = f64::from(i32::MAX) * LAS_SCALE_M;
    if (0..3)
        .any(|k| !points_utm.is_empty() && (hi[k] - offsets[k]).max(offsets[k] - lo[k]) > limit_m)
    {
        return Err(LasError::TooWide);
    }

    let mut builder = Builder::from(Version::new(1, 4));
    let mut format = las::point::Format::new(if colors.is_some() { 7 } else { 6 })?;
    format.is_compressed = compression == LasCompression::Laz;
    builder.point_format = format;
    builder.generating_software = format!("atoll {}", env!("CARGO_PKG_VERSION"));
    builder.system_identifier = "atoll island points".to_string();
    let t = |k: usize| Transform {
        scale: LAS_SCALE_M,
        offset: offsets[k],
    };
    builder.transforms = Vector {
        x: t(0),
        y: t(1),
        z: t(2),
    };
    let mut header = builder.into_header()?;
    header.set_wkt_crs(zone.wkt().into_bytes())?;

    let mut writer = Writer::new(w, header)?;
    for (i, p) in points_utm.iter().enumerate() {
        let color = colors.and_then(|c| c.get(i)).map(|c| Color {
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
            ..Default::default()
        })?;
    }
    Ok(writer.into_inner()?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use las::Reader;
    use rand::{Rng, SeedableRng};

    fn cloud(n: usize) -> (Vec<[f64; 3]>, Vec<[u8; 3]>) {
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
        (pts, cols)
    }

    fn check(bytes: Vec<u8>, pts: &[[f64; 3]], cols: Option<&[[u8; 3]]>, compressed: bool) {
        let mut reader = Reader::new(Cursor::new(bytes)).unwrap();
        let header = reader.header().clone();
        assert_eq!(header.version(), Version::new(1, 4));
        assert_eq!(header.point_format().is_compressed, compressed);
        assert_eq!(header.number_of_points(), pts.len() as u64);
        let wkt = String::from_utf8(header.get_wkt_crs_bytes().unwrap().to_vec()).unwrap();
        assert!(wkt.contains("WGS 84 / UTM zone 60S"), "{wkt}");
        assert!(wkt.contains("AUTHORITY[\"EPSG\",\"32760\"]]"));
        assert!(header.has_wkt_crs());
        let data = reader.read_all().unwrap();
        let back: Vec<Point> = data.points().map(|p| p.unwrap()).collect();
        assert_eq!(back.len(), pts.len());
        for (i, (b, p)) in back.iter().zip(pts).enumerate() {
            // 1 mm quantisation: within half a millimetre.
            assert!((b.x - p[0]).abs() <= 0.0005 + 1e-9, "{} {}", b.x, p[0]);
            assert!((b.y - p[1]).abs() <= 0.0005 + 1e-9);
            assert!((b.z - p[2]).abs() <= 0.0005 + 1e-9);
            match cols {
                Some(c) => {
                    let col = b.color.unwrap();
                    assert_eq!(
                        [col.red / 257, col.green / 257, col.blue / 257],
                        [u16::from(c[i][0]), u16::from(c[i][1]), u16::from(c[i][2])]
                    );
                }
                None => assert!(b.color.is_none()),
            }
        }
    }

    #[test]
    fn las_and_laz_round_trip() {
        let (pts, cols) = cloud(3000);
        let plain = encode_las(&pts, Some(&cols), 32760, LasCompression::None).unwrap();
        check(plain.clone(), &pts, Some(&cols), false);
        let laz = encode_las(&pts, Some(&cols), 32760, LasCompression::Laz).unwrap();
        assert!(laz.len() < plain.len());
        check(laz, &pts, Some(&cols), true);
        let grey = encode_las(&pts, None, 32760, LasCompression::Laz).unwrap();
        check(grey, &pts, None, true);
        let empty = encode_las(&[], None, 32760, LasCompression::None).unwrap();
        check(empty, &[], None, false);
    }

    #[test]
    fn bad_input_is_an_error() {
        let (pts, cols) = cloud(3);
        assert!(matches!(
            encode_las(&pts, Some(&cols[..2]), 32760, LasCompression::None),
            Err(LasError::ColorCount {
                points: 3,
                colors: 2
            })
        ));
        assert!(matches!(
            encode_las(&pts, None, 4326, LasCompression::None),
            Err(LasError::NotUtm(4326))
        ));
        let mut bad = pts.clone();
        bad[1][2] = f64::NAN;
        assert!(matches!(
            encode_las(&bad, None, 32760, LasCompression::None),
            Err(LasError::NonFinite { index: 1, .. })
        ));
        let wide = [[0.0, 0.0, 0.0], [5_000_000.0, 0.0, 0.0]];
        assert!(matches!(
            encode_las(&wide, None, 32760, LasCompression::None),
            Err(LasError::TooWide)
        ));
    }
}
