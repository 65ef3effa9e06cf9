//! GeoTIFF writer for the raster products: one band of Float32 (with a nodata value), one band of
//! uint8, or 8-bit RGB with an optional alpha band, on a projected CRS given by its EPSG code
//! (WGS 84 / UTM here), written as a Cloud Optimized GeoTIFF (COG).
//!
//! Layout (module `layout`, hand-written: see there why): every image file directory first (the main
//! image at byte 8, then the overviews), then the tile data, smallest overview first. Tiles of
//! 256 × 256 pixels, chunky, deflate (zlib, TIFF compression 8) with predictor 3 (floating
//! point) for Float32 and 2 (horizontal differencing) for uint8. Rasters wider or taller than
//! 512 px get internal overviews (NewSubfileType 1), each half the size of the one before, until
//! one fits a tile: the mean of the valid values for heights and colours, nearest for classes.
//!
//! Georeferencing (GeoTIFF 1.0 keys): ModelPixelScaleTag (33550) = (s, s, 0), ModelTiepointTag
//! (33922) tying raster corner (0, 0) to the grid's north-west corner, and GeoKeyDirectoryTag
//! (34735) with GTModelTypeGeoKey = 1 (projected), GTRasterTypeGeoKey = 1 (PixelIsArea),
//! GTCitationGeoKey, ProjectedCSTypeGeoKey = EPSG and ProjLinearUnitsGeoKey = 9001 (metre);
//! for heights ([`Vertical`]) also VerticalGeoKey (e.g. 5773, EGM96 height) and
//! VerticalUnitsGeoKey = 9001, which GDAL reads as a compound CRS.
//! The nodata value goes in GDAL_NODATA (42113) as ASCII ("nan" for NaN); band descriptions and
//! units in GDAL_METADATA (42112, GDAL's XML: roles `description` and `unittype`). An alpha band
//! is marked ExtraSamples = 2 (unassociated alpha), so GDAL and QGIS show 0 as transparent.
//!
//! Rows: in memory row 0 is the southern-most ([`crate::method::raster`]); the first TIFF row is the
//! northern-most, so rows are flipped on writing.
//!
//! ```
//! use atoll::io::geotiff::{encode_geotiff, GeoRaster};
//! use atoll::method::raster::{GridSpec, Raster};
//! // A 2 × 2 height map (metres) on WGS 84 / UTM zone 18N (EPSG:32618), 1 m cells.
//! let spec = GridSpec { origin_x_m: 580_000.0, origin_y_m: 4_504_000.0, cell_size_m: 1.0, cols: 2, rows: 2 };
//! let heights = Raster { spec, data: vec![1.0, 2.0, f32::NAN, 4.0] };
//! let bytes = encode_geotiff(&GeoRaster::heights(&heights, 32618)).unwrap();
//! assert_eq!(&bytes[..8], b"II*\0\x08\0\0\0"); // little-endian, main IFD at byte 8
//! ```

mod layout;
#[cfg(test)]
mod tests;
mod tiles;

use crate::method::raster::{GridSpec, Raster};
use layout::{write_cog, Image, Value};
use std::collections::BTreeMap;
use std::io::Write;
use tiles::{Plane, Samples, TILE_PX};

/// Rasters with more columns or rows than this get internal overviews, pixels.
pub const OVERVIEW_ABOVE_PX: usize = 512;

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
    /// 8-bit sRGB colour, e.g. an orthophoto, with an optional alpha band: opaque (255) where
    /// `alpha` is non-zero, transparent (0) where it is zero.
    Rgb8 {
        /// One colour per cell.
        data: &'a [[u8; 3]],
        /// One value per cell, non-zero for opaque (e.g. a 0/1 footprint); `None`: no alpha band.
        alpha: Option<&'a [u8]>,
    },
}

/// A raster ready to be written as GeoTIFF: its grid in the CRS's metres, the CRS, the pixels
/// and what they mean.
#[derive(Debug, Clone, Copy)]
pub struct GeoRaster<'a> {
    /// The grid, in metres of the projected CRS (easting, northing).
    pub grid: GridSpec,
    /// EPSG code of the projected CRS (e.g. 32618 for WGS 84 / UTM zone 18N).
    pub epsg: u32,
    /// The pixels.
    pub band: Band<'a>,
    /// One description per band (GDAL's band description; none written when empty).
    pub descriptions: &'a [&'a str],
    /// The unit of every band's values (GDAL's unit type, e.g. "m"), if they have one.
    pub unit: Option<&'a str>,
    /// The vertical CRS of the values, when they are heights (vertical GeoKeys); `None` for
    /// values that are no heights (a footprint, colours).
    pub vertical: Option<Vertical<'a>>,
}

/// The vertical CRS of a raster's heights, in metres, written as the GeoTIFF vertical GeoKeys
/// (VerticalGeoKey 4096, VerticalCitationGeoKey 4097, VerticalUnitsGeoKey 4099 = 9001, metre),
/// so that GDAL reads a compound CRS: the projected CRS and this one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Vertical<'a> {
    /// A vertical CRS by its EPSG code, e.g. 5773 (EGM96 height, heights above mean sea level).
    Epsg(u16),
    /// A vertical CRS EPSG does not list (a water level some metres above mean sea level),
    /// named by its citation: VerticalGeoKey = 32767 (user-defined).
    UserDefined(&'a str),
}

impl<'a> GeoRaster<'a> {
    /// A Float32 raster with NaN as nodata, described as heights in metres.
    pub fn heights(raster: &'a Raster<f32>, epsg: u32) -> GeoRaster<'a> {
        GeoRaster {
            grid: raster.spec,
            epsg,
            band: Band::F32 {
                data: &raster.data,
                nodata: f32::NAN,
            },
            descriptions: &["height"],
            unit: Some("m"),
            vertical: None,
        }
    }

    /// A uint8 raster without nodata (e.g. a 0/1 footprint), without a unit.
    pub fn mask(raster: &'a Raster<u8>, epsg: u32) -> GeoRaster<'a> {
        GeoRaster {
            grid: raster.spec,
            epsg,
            band: Band::U8 {
                data: &raster.data,
                nodata: None,
            },
            descriptions: &["mask"],
            unit: None,
            vertical: None,
        }
    }

    /// An RGB raster (e.g. an orthophoto) without alpha.
    pub fn rgb(raster: &'a Raster<[u8; 3]>, epsg: u32) -> GeoRaster<'a> {
        GeoRaster {
            grid: raster.spec,
            epsg,
            band: Band::Rgb8 {
                data: &raster.data,
                alpha: None,
            },
            descriptions: &["red", "green", "blue"],
            unit: None,
            vertical: None,
        }
    }

    /// An RGBA raster: `raster`'s colours, transparent where `opaque` is 0 (e.g. outside a
    /// footprint on the same grid).
    pub fn rgba(raster: &'a Raster<[u8; 3]>, opaque: &'a Raster<u8>, epsg: u32) -> GeoRaster<'a> {
        GeoRaster {
            grid: raster.spec,
            epsg,
            band: Band::Rgb8 {
                data: &raster.data,
                alpha: Some(&opaque.data),
            },
            descriptions: &["red", "green", "blue", "alpha"],
            unit: None,
            vertical: None,
        }
    }

    /// The same raster with other band descriptions.
    pub fn described(self, descriptions: &'a [&'a str]) -> GeoRaster<'a> {
        GeoRaster {
            descriptions,
            ..self
        }
    }

    /// The same raster with its values' vertical CRS (for heights).
    ///
    /// ```
    /// use atoll::io::geotiff::{encode_geotiff, GeoRaster, Vertical};
    /// use atoll::method::raster::{GridSpec, Raster};
    /// let spec = GridSpec { origin_x_m: 580_000.0, origin_y_m: 4_504_000.0, cell_size_m: 1.0, cols: 1, rows: 1 };
    /// let heights = Raster { spec, data: vec![2.5f32] }; // metres above mean sea level
    /// // WGS 84 / UTM zone 18N + EGM96 height (EPSG:32618 + EPSG:5773).
    /// let r = GeoRaster::heights(&heights, 32618).with_vertical(Vertical::Epsg(5773));
    /// assert!(encode_geotiff(&r).is_ok());
    /// ```
    pub fn with_vertical(self, vertical: Vertical<'a>) -> GeoRaster<'a> {
        GeoRaster {
            vertical: Some(vertical),
            ..self
        }
    }

    /// Values held and values expected for every band.
    fn data_lens(&self) -> Vec<usize> {
        match self.band {
            Band::F32 { data, .. } => vec![data.len()],
            Band::U8 { data, .. } => vec![data.len()],
            Band::Rgb8 { data, alpha } => std::iter::once(data.len())
                .chain(alpha.map(|a| a.len()))
                .collect(),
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
    /// Writing failed (including a file over 4 GiB).
    #[error("cannot write the GeoTIFF: {0}")]
    Io(#[from] std::io::Error),
}

/// Encodes `raster` as a Cloud Optimized GeoTIFF in memory.
///
/// ```
/// use atoll::io::geotiff::{encode_geotiff, GeoRaster};
/// use atoll::method::raster::{GridSpec, Raster};
/// let spec = GridSpec { origin_x_m: 321_000.0, origin_y_m: 5_430_000.0, cell_size_m: 0.5, cols: 3, rows: 1 };
/// let fp = Raster { spec, data: vec![0u8, 1, 1] };
/// assert!(encode_geotiff(&GeoRaster::mask(&fp, 32760)).unwrap().len() > 100); // UTM 60S
/// ```
pub fn encode_geotiff(raster: &GeoRaster) -> Result<Vec<u8>, GeoTiffError> {
    let mut bytes = Vec::new();
    write_geotiff(&mut bytes, raster)?;
    Ok(bytes)
}

/// Writes `raster` as a Cloud Optimized GeoTIFF to `w` (no seeking needed).
///
/// ```
/// use atoll::io::geotiff::{write_geotiff, GeoRaster};
/// use atoll::method::raster::{GridSpec, Raster};
/// let spec = GridSpec { origin_x_m: 580_000.0, origin_y_m: 4_504_000.0, cell_size_m: 1.0, cols: 2, rows: 1 };
/// let rgb = Raster { spec, data: vec![[10u8, 20, 30], [0, 0, 0]] };
/// let inside = Raster { spec, data: vec![1u8, 0] }; // the second pixel is transparent
/// let mut out = Vec::new();
/// write_geotiff(&mut out, &GeoRaster::rgba(&rgb, &inside, 32618)).unwrap(); // UTM 18N, metres
/// ```
pub fn write_geotiff<W: Write>(w: W, raster: &GeoRaster) -> Result<(), GeoTiffError> {
    let g = raster.grid;
    let (cols, rows) = (g.cols, g.rows);
    let (Ok(_), Ok(_)) = (u32::try_from(cols), u32::try_from(rows)) else {
        return Err(GeoTiffError::BadDimensions { cols, rows });
    };
    if cols == 0 || rows == 0 {
        return Err(GeoTiffError::BadDimensions { cols, rows });
    }
    if let Some(&found) = raster.data_lens().iter().find(|&&n| n != g.len()) {
        return Err(GeoTiffError::LengthMismatch {
            found,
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

    let mut planes = vec![tiff_plane(raster)];
    if cols.max(rows) > OVERVIEW_ABOVE_PX {
        while let Some(last) = planes.last().filter(|p| p.width.max(p.height) > TILE_PX) {
            let next = last.half();
            planes.push(next);
        }
    }
    let nodata = match raster.band {
        Band::F32 { nodata, .. } => Some(if nodata.is_nan() {
            "nan".to_string()
        } else {
            format!("{nodata}")
        }),
        Band::U8 { nodata, .. } => nodata.map(|v| v.to_string()),
        Band::Rgb8 { .. } => None,
    };
    let mut images = Vec::with_capacity(planes.len());
    for (level, plane) in planes.iter().enumerate() {
        let mut tags = base_tags(plane, level > 0);
        if let Some(nodata) = &nodata {
            tags.insert(42113, Value::Ascii(nodata.clone())); // GDAL_NODATA
        }
        images.push(Image {
            tags,
            tiles: plane.tiles()?,
        });
    }
    let main = &mut images[0].tags;
    main.insert(
        33550,
        Value::Double(vec![g.cell_size_m, g.cell_size_m, 0.0]),
    ); // ModelPixelScale
    let north_m = g.origin_y_m + rows as f64 * g.cell_size_m;
    main.insert(
        33922, // ModelTiepoint
        Value::Double(vec![0.0, 0.0, 0.0, g.origin_x_m, north_m, 0.0]),
    );
    let (keys, ascii) = geo_keys(raster, epsg);
    main.insert(34735, Value::Short(keys)); // GeoKeyDirectory
    main.insert(34737, Value::Ascii(ascii)); // GeoAsciiParams
    if let Some(xml) = gdal_metadata(raster) {
        main.insert(42112, Value::Ascii(xml)); // GDAL_METADATA
    }
    write_cog(w, &images)?;
    Ok(())
}

/// The GeoKeyDirectory of `raster` (projected CRS `epsg`, and its vertical CRS if any) and the
/// GeoAsciiParams its citations point into (each citation ends with `|`).
fn geo_keys(raster: &GeoRaster, epsg: u16) -> (Vec<u16>, String) {
    // GeoAsciiParams holds 7-bit ASCII; `|` ends a citation.
    let ascii_of = |s: &str| -> String {
        s.chars()
            .map(|c| if c.is_ascii() && c != '|' { c } else { '?' })
            .collect()
    };
    let mut ascii = String::new();
    let mut cite = |text: &str| -> [u16; 2] {
        let offset = u16::try_from(ascii.len()).unwrap_or(u16::MAX);
        ascii.push_str(&ascii_of(text));
        ascii.push('|');
        let len = u16::try_from(ascii.len())
            .unwrap_or(u16::MAX)
            .saturating_sub(offset);
        [len, offset]
    };
    // The CRS's name (readers take the CRS from ProjectedCSTypeGeoKey; the citation is for people).
    let name = crate::method::crs::Crs::from_epsg(raster.epsg)
        .map(|c| c.name())
        .unwrap_or_else(|_| format!("EPSG:{}", raster.epsg));
    // With a vertical CRS GDAL names the compound CRS by this citation: both names.
    let name = match raster.vertical {
        Some(Vertical::Epsg(5773)) => format!("{name} + EGM96 height"),
        Some(Vertical::Epsg(code)) => format!("{name} + EPSG:{code}"),
        Some(Vertical::UserDefined(v)) => format!("{name} + {v}"),
        None => name,
    };
    let [len, offset] = cite(&name);
    // (key, tag location, count, value or offset), sorted by key.
    let mut entries: Vec<[u16; 4]> = vec![
        [1024, 0, 1, 1],            // GTModelTypeGeoKey: projected
        [1025, 0, 1, 1],            // GTRasterTypeGeoKey: PixelIsArea
        [1026, 34737, len, offset], // GTCitationGeoKey in GeoAsciiParamsTag
        [3072, 0, 1, epsg],         // ProjectedCSTypeGeoKey
        [3076, 0, 1, 9001],         // ProjLinearUnitsGeoKey: metre
    ];
    match raster.vertical {
        Some(Vertical::Epsg(code)) => entries.push([4096, 0, 1, code]), // VerticalGeoKey
        Some(Vertical::UserDefined(citation)) => {
            let [len, offset] = cite(citation);
            entries.push([4096, 0, 1, 32767]); // VerticalGeoKey: user-defined
            entries.push([4097, 34737, len, offset]); // VerticalCitationGeoKey
        }
        None => {}
    }
    if raster.vertical.is_some() {
        entries.push([4099, 0, 1, 9001]); // VerticalUnitsGeoKey: metre
    }
    // Header: version 1, revision 1.0, the number of keys.
    let count = u16::try_from(entries.len()).unwrap_or(u16::MAX);
    let mut keys = vec![1, 1, 0, count];
    keys.extend(entries.concat());
    (keys, ascii)
}

/// The raster's pixels in TIFF order (north row first).
fn tiff_plane(raster: &GeoRaster) -> Plane {
    let g = raster.grid;
    let north_first = |row: usize| g.rows - 1 - row;
    let cells = (0..g.rows).flat_map(|r| (0..g.cols).map(move |c| g.index(c, north_first(r))));
    let samples = match raster.band {
        Band::F32 { data, nodata } => Samples::F32 {
            data: cells.map(|i| data[i]).collect(),
            nodata,
        },
        Band::U8 { data, nodata } => Samples::U8 {
            data: cells.map(|i| data[i]).collect(),
            spp: 1,
            nodata,
        },
        Band::Rgb8 { data, alpha } => {
            let spp = if alpha.is_some() { 4 } else { 3 };
            let mut out = Vec::with_capacity(g.len() * spp);
            for i in cells {
                out.extend_from_slice(&data[i]);
                if let Some(a) = alpha {
                    out.push(if a[i] != 0 { 255 } else { 0 });
                }
            }
            Samples::U8 {
                data: out,
                spp,
                nodata: None,
            }
        }
    };
    Plane {
        width: g.cols,
        height: g.rows,
        samples,
    }
}

/// The tags every image (full resolution or overview) of `plane` carries, but its tiles.
fn base_tags(plane: &Plane, overview: bool) -> BTreeMap<u16, Value> {
    let (spp, bits, format, photometric, predictor) = match &plane.samples {
        Samples::F32 { .. } => (1u16, 32u16, 3u16, 1u16, 3u16),
        Samples::U8 { spp: 1, .. } => (1, 8, 1, 1, 2),
        Samples::U8 { spp, .. } => (*spp as u16, 8, 1, 2, 2),
    };
    let n = usize::from(spp);
    let mut tags = BTreeMap::from([
        (254, Value::Long(vec![u32::from(overview)])), // NewSubfileType: 1 = reduced resolution
        (256, Value::Long(vec![plane.width as u32])),  // ImageWidth
        (257, Value::Long(vec![plane.height as u32])), // ImageLength
        (258, Value::Short(vec![bits; n])),            // BitsPerSample
        (259, Value::Short(vec![8])),                  // Compression: Adobe deflate
        (262, Value::Short(vec![photometric])),        // PhotometricInterpretation
        (277, Value::Short(vec![spp])),                // SamplesPerPixel
        (284, Value::Short(vec![1])),                  // PlanarConfiguration: chunky
        (317, Value::Short(vec![predictor])),          // Predictor
        (322, Value::Long(vec![TILE_PX as u32])),      // TileWidth
        (323, Value::Long(vec![TILE_PX as u32])),      // TileLength
        (339, Value::Short(vec![format; n])),          // SampleFormat
    ]);
    if spp == 4 {
        tags.insert(338, Value::Short(vec![2])); // ExtraSamples: unassociated alpha
    }
    tags
}

/// GDAL's metadata XML with each band's description and unit, `None` when there is neither.
fn gdal_metadata(raster: &GeoRaster) -> Option<String> {
    let bands = match raster.band {
        Band::F32 { .. } | Band::U8 { .. } => 1,
        Band::Rgb8 { alpha, .. } => 3 + usize::from(alpha.is_some()),
    };
    let mut items = String::new();
    for band in 0..bands {
        if let Some(d) = raster.descriptions.get(band) {
            items.push_str(&format!(
                "<Item name=\"DESCRIPTION\" sample=\"{band}\" role=\"description\">{}</Item>",
                xml_escape(d)
            ));
        }
        if let Some(u) = raster.unit {
            items.push_str(&format!(
                "<Item name=\"UNITTYPE\" sample=\"{band}\" role=\"unittype\">{}</Item>",
                xml_escape(u)
            ));
        }
    }
    (!items.is_empty()).then(|| format!("<GDALMetadata>{items}</GDALMetadata>"))
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}
