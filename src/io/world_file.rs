//! ESRI world file (`.pgw` beside a PNG): six lines placing a north-up picture of a grid in its
//! CRS, so GDAL and QGIS put `heightmap.png` where `heightmap.tif` is. A world file holds no CRS,
//! and GDAL reads no `.prj` beside a PNG: the CRS goes in GDAL's auxiliary file
//! (`heightmap.png.aux.xml`, a PAM dataset holding the CRS's WKT), which GDAL, QGIS and rasterio
//! read with the world file.
//!
//! Lines: pixel width (A), rotation (D = 0), rotation (B = 0), pixel height (E, negative: rows go
//! south), then the easting (C) and northing (F) of the centre of the upper-left pixel, metres.

use crate::method::raster::GridSpec;
use std::io::Write;

/// Writes the world file of a north-up picture of `grid` (first image row = northern-most grid
/// row, one pixel per cell), coordinates in the grid's metres.
///
/// ```
/// use atoll::io::world_file::write_world_file;
/// use atoll::method::raster::GridSpec;
/// // 2 m cells, south-west corner at (580000, 4504000) in UTM 18N metres, 3 rows.
/// let grid = GridSpec { origin_x_m: 580_000.0, origin_y_m: 4_504_000.0, cell_size_m: 2.0, cols: 4, rows: 3 };
/// let mut out = Vec::new();
/// write_world_file(&mut out, &grid).unwrap();
/// assert_eq!(String::from_utf8(out).unwrap(), "2\n0\n0\n-2\n580001\n4504005\n");
/// ```
pub fn write_world_file<W: Write>(mut w: W, grid: &GridSpec) -> std::io::Result<()> {
    let s = grid.cell_size_m;
    let centre_x = grid.origin_x_m + s / 2.0;
    let centre_y = grid.origin_y_m + grid.rows as f64 * s - s / 2.0;
    for v in [s, 0.0, 0.0, -s, centre_x, centre_y] {
        writeln!(w, "{}", v + 0.0)?; // + 0.0: no "-0"
    }
    Ok(())
}

/// Writes GDAL's auxiliary file (`NAME.png.aux.xml`, a PAM dataset) naming the CRS of the
/// picture beside it by its WKT (`wkt`, e.g. [`crate::method::crs::Crs::wkt`]), easting then northing.
/// The world file places the picture; this file holds nothing else, so GDAL takes the
/// geotransform from the world file and the CRS from here.
///
/// ```
/// use atoll::method::crs::Crs;
/// use atoll::io::world_file::write_pam_srs;
/// let mut out = Vec::new();
/// write_pam_srs(&mut out, &Crs::from_epsg(32618).unwrap().wkt()).unwrap(); // WGS 84 / UTM 18N
/// let xml = String::from_utf8(out).unwrap();
/// assert!(xml.starts_with("<PAMDataset>"));
/// assert!(xml.contains(r#"AUTHORITY["EPSG","32618"]]</SRS>"#));
/// ```
pub fn write_pam_srs<W: Write>(mut w: W, wkt: &str) -> std::io::Result<()> {
    let text = wkt
        .replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;");
    writeln!(w, "<PAMDataset>")?;
    writeln!(w, "  <SRS dataAxisToSRSAxisMapping=\"1,2\">{text}</SRS>")?;
    writeln!(w, "</PAMDataset>")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn world_file_round_trips_the_corners() {
        let grid = GridSpec {
            origin_x_m: 580_465.16,
            origin_y_m: 4_504_615.24,
            cell_size_m: 1.16,
            cols: 376,
            rows: 252,
        };
        let mut out = Vec::new();
        write_world_file(&mut out, &grid).unwrap();
        let v: Vec<f64> = String::from_utf8(out)
            .unwrap()
            .lines()
            .map(|l| l.parse().unwrap())
            .collect();
        assert_eq!(v.len(), 6);
        // The upper-left corner is half a pixel up-left of the first pixel's centre.
        let (west, north) = (v[4] - v[0] / 2.0, v[5] - v[3] / 2.0);
        assert!((west - grid.origin_x_m).abs() < 1e-6);
        assert!((north - (grid.origin_y_m + 252.0 * 1.16)).abs() < 1e-6);
        assert_eq!(v[3], -1.16);
    }
}
