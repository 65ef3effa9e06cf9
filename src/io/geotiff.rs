//! GeoTIFF writer for the raster products: one band of Float32 (with a nodata value), one band of
//! uint8, or 8-bit RGB, on a projected CRS given by its EPSG code (WGS 84 / UTM here).
//!
//! Layout: tiled, 256 × 256 tiles, deflate (zlib, TIFF compression 8), chunky planar
//! configuration. The `tiff` crate's image encoder only writes strips, so the tiles are laid out,
//! deflated (flate2) and indexed here through its low-level directory encoder.
//!
//! Georeferencing (GeoTIFF 1.0 keys): ModelPixelScaleTag (33550) = (s, s, 0), ModelTiepointTag
//! (33922) tying raster corner (0, 0) to the grid's north-west corner, and GeoKeyDirectoryTag
//! (34735) with GTModelTypeGeoKey = 1 (projected), GTRasterTypeGeoKey = 1 (PixelIsArea),
//! GTCitationGeoKey, ProjectedCSTypeGeoKey = EPSG and ProjLinearUnitsGeoKey = 9001 (metre).
//! The nodata value goes in GDAL_NODATA (42113) as ASCII ("nan" for NaN).
//!
//! Rows: in memory row 0 is the southern-most ([`crate::raster`]); the first TIFF row is the
//! northern-most, so rows are flipped on writing.
//!
//! ```
//! use atoll::io::geotiff::{encode_geotiff, GeoRaster};
//! use atoll::raster::{GridSpec, Raster};
//! // A 2 × 2 height map (metres) on WGS 84 / UTM zone 18N (EPSG:32618), 1 m cells.
//! let spec = GridSpec { origin_x_m: 580_000.0, origin_y_m: 4_504_000.0, cell_size_m: 1.0, cols: 2, rows: 2 };
//! let heights = Raster { spec, data: vec![1.0, 2.0, f32::NAN, 4.0] };
//! let bytes = encode_geotiff(&GeoRaster::heights(&heights, 32618)).unwrap();
//! assert_eq!(&bytes[..2], b"II");
//! ```

use crate::raster::{GridSpec, Raster};
use std::io::{Cursor, Seek, Write};
use tiff::encoder::{DirectoryEncoder, TiffEncoder, TiffKind};
use tiff::tags::Tag;

/// Side of the square tiles, pixels (a multiple of 16 as TIFF requires).
const TILE_PX: usize = 256;

/// The pixel values of one GeoTIFF, borrowed from a raster (row 0 south, row-major).
#[derive(Debug, Clone, Copy)]
pub enum Band<'a> {
    /// 32-bit floats with a nodata value (NaN allowed), e.g. heights in metres.
    F32 {
        /// One value per cell.
        data: &'a [f32],
        /// The value that means "no data".
        nodata: f32,
    },
    /// 8-bit unsigned integers, e.g. a 0/1 footprint.
    U8 {
        /// One value per cell.
        data: &'a [u8],
        /// The value that means "no data", if any.
        nodata: Option<u8>,
    },
    /// 8-bit sRGB colour, e.g. an orthophoto.
    Rgb8 {
        /// One colour per cell.
        data: &'a [[u8; 3]],
    },
}

/// A raster ready to be written as GeoTIFF: its grid in the CRS's metres, the CRS and the pixels.
#[derive(Debug, Clone, Copy)]
pub struct GeoRaster<'a> {
    /// The grid, in metres of the projected CRS (easting, northing).
    pub grid: GridSpec,
    /// EPSG code of the projected CRS (e.g. 32618 for WGS 84 / UTM zone 18N).
    pub epsg: u32,
    /// The pixels.
    pub band: Band<'a>,
}

impl<'a> GeoRaster<'a> {
    /// A Float32 raster with NaN as nodata (heights in metres).
    pub fn heights(raster: &'a Raster<f32>, epsg: u32) -> GeoRaster<'a> {
        GeoRaster {
            grid: raster.spec,
            epsg,
            band: Band::F32 {
                data: &raster.data,
                nodata: f32::NAN,
            },
        }
    }

    /// A uint8 raster without nodata (e.g. a 0/1 footprint).
    pub fn mask(raster: &'a Raster<u8>, epsg: u32) -> GeoRaster<'a> {
        GeoRaster {
            grid: raster.spec,
            epsg,
            band: Band::U8 {
                data: &raster.data,
                nodata: None,
            },
        }
    }

    /// An RGB raster (e.g. an orthophoto).
    pub fn rgb(raster: &'a Raster<[u8; 3]>, epsg: u32) -> GeoRaster<'a> {
        GeoRaster {
            grid: raster.spec,
            epsg,
            band: Band::Rgb8 { data: &raster.data },
        }
    }

    fn data_len(&self) -> usize {
        match self.band {
            Band::F32 { data, .. } => data.len(),
            Band::U8 { data, .. } => data.len(),
            Band::Rgb8 { data } => data.len(),
        }
    }
}

/// Why a GeoTIFF could not be written.
#[derive(Debug, thiserror::Error)]
pub enum GeoTiffError {
    /// The grid has no cells or more rows or columns than TIFF allows.
    #[error(
        "cannot write a {cols} × {rows} GeoTIFF: the grid must have 1 to 2^32 − 1 columns and rows"
    )]
    BadDimensions {
        /// Columns.
        cols: usize,
        /// Rows.
        rows: usize,
    },
    /// The pixel buffer does not match the grid.
    #[error(
        "the band has {found} values but the grid has {expected} cells; pass the raster's own grid"
    )]
    LengthMismatch {
        /// Values found.
        found: usize,
        /// Cells in the grid.
        expected: usize,
    },
    /// The grid's origin or cell size is not a finite positive number.
    #[error("grid origin ({x}, {y}) or cell size {s} m is not finite and positive")]
    BadGrid {
        /// Origin x, metres.
        x: f64,
        /// Origin y, metres.
        y: f64,
        /// Cell size, metres.
        s: f64,
    },
    /// The EPSG code does not fit a GeoKey (1..=65535).
    #[error("EPSG code {0} does not fit a GeoTIFF key (1 to 65535)")]
    BadEpsg(u32),
    /// The TIFF encoder failed (including a file over 4 GiB).
    #[error("TIFF encoding failed: {0}")]
    Tiff(#[from] tiff::TiffError),
    /// Writing failed.
    #[error("cannot write the GeoTIFF: {0}")]
    Io(#[from] std::io::Error),
}

/// Encodes `raster` as a GeoTIFF in memory (for writers without `Seek`).
///
/// ```
/// use atoll::io::geotiff::{encode_geotiff, GeoRaster};
/// use atoll::raster::{GridSpec, Raster};
/// let spec = GridSpec { origin_x_m: 321_000.0, origin_y_m: 5_430_000.0, cell_size_m: 0.5, cols: 3, rows: 1 };
/// let fp = Raster { spec, data: vec![0u8, 1, 1] };
/// assert!(encode_geotiff(&GeoRaster::mask(&fp, 32760)).unwrap().len() > 100); // UTM 60S
/// ```
pub fn encode_geotiff(raster: &GeoRaster) -> Result<Vec<u8>, GeoTiffError> {
    let mut cursor = Cursor::new(Vec::new());
    write_geotiff(&mut cursor, raster)?;
    Ok(cursor.into_inner())
}

/// Writes `raster` as a tiled, deflated GeoTIFF to `w`.
///
/// ```
/// use atoll::io::geotiff::{write_geotiff, GeoRaster};
/// use atoll::raster::{GridSpec, Raster};
/// let spec = GridSpec { origin_x_m: 580_000.0, origin_y_m: 4_504_000.0, cell_size_m: 1.0, cols: 1, rows: 1 };
/// let rgb = Raster { spec, data: vec![[10u8, 20, 30]] };
/// let mut out = std::io::Cursor::new(Vec::new());
/// write_geotiff(&mut out, &GeoRaster::rgb(&rgb, 32618)).unwrap(); // UTM 18N, metres
/// ```
pub fn write_geotiff<W: Write + Seek>(w: W, raster: &GeoRaster) -> Result<(), GeoTiffError> {
    let g = raster.grid;
    let (cols, rows) = (g.cols, g.rows);
    let (Ok(width), Ok(height)) = (u32::try_from(cols), u32::try_from(rows)) else {
        return Err(GeoTiffError::BadDimensions { cols, rows });
    };
    if cols == 0 || rows == 0 {
        return Err(GeoTiffError::BadDimensions { cols, rows });
    }
    if raster.data_len() != g.len() {
        return Err(GeoTiffError::LengthMismatch {
            found: raster.data_len(),
            expected: g.len(),
        });
    }
    let grid_ok = g.origin_x_m.is_finite()
        && g.origin_y_m.is_finite()
        && g.cell_size_m.is_finite()
        && g.cell_size_m > 0.0;
    if !grid_ok {
        return Err(GeoTiffError::BadGrid {
            x: g.origin_x_m,
            y: g.origin_y_m,
            s: g.cell_size_m,
        });
    }
    let epsg = u16::try_from(raster.epsg)
        .ok()
        .filter(|e| *e > 0)
        .ok_or(GeoTiffError::BadEpsg(raster.epsg))?;

    let mut encoder = TiffEncoder::new(w)?;
    let mut dir = encoder.image_directory()?;
    let (samples, bits, sample_format, photometric) = match raster.band {
        Band::F32 { .. } => (1u16, 32u16, 3u16, 1u16),
        Band::U8 { .. } => (1, 8, 1, 1),
        Band::Rgb8 { .. } => (3, 8, 1, 2),
    };
    let (offsets, counts) = write_tiles(&mut dir, raster)?;

    dir.write_tag(Tag::ImageWidth, width)?;
    dir.write_tag(Tag::ImageLength, height)?;
    dir.write_tag(Tag::BitsPerSample, &vec![bits; usize::from(samples)][..])?;
    dir.write_tag(Tag::Compression, 8u16)?; // Adobe deflate
    dir.write_tag(Tag::PhotometricInterpretation, photometric)?;
    dir.write_tag(Tag::SamplesPerPixel, samples)?;
    dir.write_tag(Tag::PlanarConfiguration, 1u16)?;
    dir.write_tag(Tag::TileWidth, TILE_PX as u32)?;
    dir.write_tag(Tag::TileLength, TILE_PX as u32)?;
    dir.write_tag(Tag::TileOffsets, &offsets[..])?;
    dir.write_tag(Tag::TileByteCounts, &counts[..])?;
    dir.write_tag(
        Tag::SampleFormat,
        &vec![sample_format; usize::from(samples)][..],
    )?;
    dir.write_tag(
        Tag::ModelPixelScaleTag,
        &[g.cell_size_m, g.cell_size_m, 0.0][..],
    )?;
    let north_m = g.origin_y_m + rows as f64 * g.cell_size_m;
    dir.write_tag(
        Tag::ModelTiepointTag,
        &[0.0, 0.0, 0.0, g.origin_x_m, north_m, 0.0][..],
    )?;
    let citation = crate::utm::UtmZone::from_epsg(raster.epsg)
        .map(|z| z.name())
        .unwrap_or_else(|| format!("EPSG:{}", raster.epsg));
    let citation = format!("{citation}|");
    let citation_len = u16::try_from(citation.len()).unwrap_or(u16::MAX);
    // Header (version 1, revision 1.0, 5 keys), then keys sorted by id:
    // (key, tag location, count, value or offset).
    let keys: [u16; 24] = [
        1,
        1,
        0,
        5,
        1024,
        0,
        1,
        1, // GTModelTypeGeoKey: projected
        1025,
        0,
        1,
        1, // GTRasterTypeGeoKey: PixelIsArea
        1026,
        34737,
        citation_len,
        0, // GTCitationGeoKey in GeoAsciiParamsTag
        3072,
        0,
        1,
        epsg, // ProjectedCSTypeGeoKey
        3076,
        0,
        1,
        9001, // ProjLinearUnitsGeoKey: metre
    ];
    dir.write_tag(Tag::GeoKeyDirectoryTag, &keys[..])?;
    dir.write_tag(Tag::GeoAsciiParamsTag, citation.as_str())?;
    let nodata = match raster.band {
        Band::F32 { nodata, .. } => Some(if nodata.is_nan() {
            "nan".to_string()
        } else {
            format!("{nodata}")
        }),
        Band::U8 { nodata, .. } => nodata.map(|v| v.to_string()),
        Band::Rgb8 { .. } => None,
    };
    if let Some(nodata) = nodata {
        dir.write_tag(Tag::GdalNodata, nodata.as_str())?;
    }
    dir.finish()?;
    Ok(())
}

/// Deflates and writes every tile (row-major over tiles, north first); returns their offsets and
/// byte counts. Edge tiles are padded with the nodata value (or zero).
fn write_tiles<W: Write + Seek, K: TiffKind>(
    dir: &mut DirectoryEncoder<'_, W, K>,
    raster: &GeoRaster,
) -> Result<(Vec<u32>, Vec<u32>), GeoTiffError> {
    let g = raster.grid;
    let tiles_across = g.cols.div_ceil(TILE_PX);
    let tiles_down = g.rows.div_ceil(TILE_PX);
    let mut offsets = Vec::with_capacity(tiles_across * tiles_down);
    let mut counts = Vec::with_capacity(tiles_across * tiles_down);
    let mut bytes = Vec::new();
    for ty in 0..tiles_down {
        for tx in 0..tiles_across {
            bytes.clear();
            for r in 0..TILE_PX {
                // TIFF row (north first) → grid row (south first).
                let tiff_row = ty * TILE_PX + r;
                let grid_row = g.rows.checked_sub(tiff_row + 1);
                for c in 0..TILE_PX {
                    let col = tx * TILE_PX + c;
                    let cell = grid_row.filter(|_| col < g.cols).map(|gr| g.index(col, gr));
                    push_pixel(&mut bytes, &raster.band, cell);
                }
            }
            let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::new(6));
            z.write_all(&bytes)?;
            let packed = z.finish()?;
            let offset = dir.write_data(&packed[..])?;
            offsets.push(u32::try_from(offset).map_err(|_| too_big())?);
            counts.push(u32::try_from(packed.len()).map_err(|_| too_big())?);
        }
    }
    Ok((offsets, counts))
}

fn too_big() -> GeoTiffError {
    GeoTiffError::Io(std::io::Error::other(
        "the GeoTIFF would exceed 4 GiB; use a coarser cell size",
    ))
}

/// Appends the native-endian bytes of one pixel (`cell` = None: padding).
fn push_pixel(out: &mut Vec<u8>, band: &Band, cell: Option<usize>) {
    match *band {
        Band::F32 { data, nodata } => {
            let v = cell.and_then(|i| data.get(i)).copied().unwrap_or(nodata);
            out.extend_from_slice(&v.to_ne_bytes()); // the encoder writes native byte order
        }
        Band::U8 { data, nodata } => {
            let v = cell.and_then(|i| data.get(i)).copied();
            out.push(v.unwrap_or(nodata.unwrap_or(0)));
        }
        Band::Rgb8 { data } => {
            let v = cell.and_then(|i| data.get(i)).copied();
            out.extend_from_slice(&v.unwrap_or([0, 0, 0]));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use tiff::decoder::{Decoder, DecodingResult};

    fn spec(cols: usize, rows: usize) -> GridSpec {
        GridSpec {
            origin_x_m: 580_123.0,
            origin_y_m: 4_504_001.5,
            cell_size_m: 0.5,
            cols,
            rows,
        }
    }

    /// Grid row-major (south first) → TIFF order (north first).
    fn flip<T: Copy>(data: &[T], cols: usize, rows: usize) -> Vec<T> {
        (0..rows)
            .rev()
            .flat_map(|r| data[r * cols..(r + 1) * cols].iter().copied())
            .collect()
    }

    #[test]
    fn float_round_trip_with_geo_tags() {
        // 300 × 270: two tiles across and down, with padded edges.
        let (cols, rows) = (300, 270);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        let data: Vec<f32> = (0..cols * rows)
            .map(|_| {
                if rng.gen_bool(0.1) {
                    f32::NAN
                } else {
                    rng.gen_range(-2.0..30.0)
                }
            })
            .collect();
        let r = Raster {
            spec: spec(cols, rows),
            data,
        };
        let bytes = encode_geotiff(&GeoRaster::heights(&r, 32618)).unwrap();
        let mut d = Decoder::new(Cursor::new(&bytes)).unwrap();
        assert_eq!(d.dimensions().unwrap(), (300, 270));
        assert_eq!(d.get_tag_u32(Tag::TileWidth).unwrap(), 256);
        assert_eq!(d.get_tag_u32(Tag::Compression).unwrap(), 8);
        let scale = d.get_tag_f64_vec(Tag::ModelPixelScaleTag).unwrap();
        assert_eq!(scale, vec![0.5, 0.5, 0.0]);
        let tie = d.get_tag_f64_vec(Tag::ModelTiepointTag).unwrap();
        assert_eq!(
            tie,
            vec![0.0, 0.0, 0.0, 580_123.0, 4_504_001.5 + 135.0, 0.0]
        );
        let keys = d.get_tag_u16_vec(Tag::GeoKeyDirectoryTag).unwrap();
        assert_eq!(&keys[..4], &[1, 1, 0, 5]);
        let key = |id: u16| {
            keys[4..]
                .chunks(4)
                .find(|k| k[0] == id)
                .map(|k| (k[1], k[3]))
        };
        assert_eq!(key(1024), Some((0, 1)));
        assert_eq!(key(1025), Some((0, 1)));
        assert_eq!(key(3072), Some((0, 32618)));
        assert_eq!(key(3076), Some((0, 9001)));
        let citation = d.get_tag_ascii_string(Tag::GeoAsciiParamsTag).unwrap();
        assert_eq!(citation, "WGS 84 / UTM zone 18N|");
        assert_eq!(d.get_tag_ascii_string(Tag::GdalNodata).unwrap(), "nan");
        let DecodingResult::F32(back) = d.read_image().unwrap() else {
            panic!("not f32");
        };
        let want = flip(&r.data, cols, rows);
        assert_eq!(back.len(), want.len());
        for (a, b) in back.iter().zip(&want) {
            assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()));
        }
        // First TIFF row is the northern-most grid row.
        assert_eq!(back[0].to_bits(), r.data[(rows - 1) * cols].to_bits());
    }

    #[test]
    fn u8_and_rgb_round_trip() {
        let (cols, rows) = (7, 5);
        let fp = Raster {
            spec: spec(cols, rows),
            data: (0..35).map(|i| (i % 3 == 0) as u8).collect::<Vec<u8>>(),
        };
        let bytes = encode_geotiff(&GeoRaster::mask(&fp, 32760)).unwrap();
        let mut d = Decoder::new(Cursor::new(&bytes)).unwrap();
        let keys = d.get_tag_u16_vec(Tag::GeoKeyDirectoryTag).unwrap();
        assert!(keys.chunks(4).any(|k| k == [3072, 0, 1, 32760]));
        assert!(d.get_tag_ascii_string(Tag::GdalNodata).is_err());
        let DecodingResult::U8(back) = d.read_image().unwrap() else {
            panic!("not u8");
        };
        assert_eq!(back, flip(&fp.data, cols, rows));

        let rgb = Raster {
            spec: spec(cols, rows),
            data: (0..35u8).map(|i| [i, 2 * i, 255 - i]).collect(),
        };
        let bytes = encode_geotiff(&GeoRaster::rgb(&rgb, 32618)).unwrap();
        let mut d = Decoder::new(Cursor::new(&bytes)).unwrap();
        assert_eq!(d.colortype().unwrap(), tiff::ColorType::RGB(8));
        let DecodingResult::U8(back) = d.read_image().unwrap() else {
            panic!("not u8");
        };
        let want: Vec<u8> = flip(&rgb.data, cols, rows).concat();
        assert_eq!(back, want);
    }

    #[test]
    fn bad_input_is_an_error() {
        let r = Raster {
            spec: spec(3, 2),
            data: vec![0.0f32; 5],
        };
        assert!(matches!(
            encode_geotiff(&GeoRaster::heights(&r, 32618)),
            Err(GeoTiffError::LengthMismatch {
                found: 5,
                expected: 6
            })
        ));
        let empty = Raster {
            spec: spec(0, 2),
            data: vec![],
        };
        assert!(matches!(
            encode_geotiff(&GeoRaster::heights(&empty, 32618)),
            Err(GeoTiffError::BadDimensions { .. })
        ));
        let mut bad = Raster {
            spec: spec(1, 1),
            data: vec![1.0f32],
        };
        assert!(matches!(
            encode_geotiff(&GeoRaster::heights(&bad, 70000)),
            Err(GeoTiffError::BadEpsg(70000))
        ));
        bad.spec.cell_size_m = 0.0;
        assert!(matches!(
            encode_geotiff(&GeoRaster::heights(&bad, 32618)),
            Err(GeoTiffError::BadGrid { .. })
        ));
    }
}
