//! PNG previews of the raster products: the height map in the products' height ramp (viridis
//! over [`crate::method::raster::display_range`], north up, nodata transparent) and the
//! orthophoto as RGB or RGBA (transparent outside the island).

use crate::method::raster::Raster;

/// Why a preview could not be encoded.
#[derive(Debug, thiserror::Error)]
pub enum PreviewError {
    /// The raster cannot be a PNG (empty, too large, or not matching its grid).
    #[error("a raster of {values} values on a {cols} × {rows} grid cannot be a PNG; it must be non-empty, match its grid and have sides under 2^32")]
    BadRaster {
        /// Values held.
        values: usize,
        /// Grid columns.
        cols: usize,
        /// Grid rows.
        rows: usize,
    },
    /// The PNG encoder failed.
    #[error("encoding the PNG preview")]
    Png(#[from] png::EncodingError),
}

/// PNG bytes (8-bit RGBA) of a height raster (metres, NaN = nodata) in the products' one
/// height ramp ([`crate::io::height_ramp`]): viridis from `range_m[0]` (dark violet, and every
/// height below it) to `range_m[1]` (yellow, and every height above it), nodata fully
/// transparent; the first image row is the northern-most. A range without width colours every
/// height mid-ramp.
///
/// ```
/// use atoll::io::preview::heightmap_png;
/// use atoll::method::raster::{GridSpec, Raster};
/// let spec = GridSpec { origin_x_m: 0.0, origin_y_m: 0.0, cell_size_m: 1.0, cols: 2, rows: 1 };
/// let png = heightmap_png(&Raster { spec, data: vec![0.0, f32::NAN] }, [0.0, 1.0]).unwrap();
/// assert_eq!(&png[1..4], b"PNG");
/// ```
pub fn heightmap_png(heights: &Raster<f32>, range_m: [f64; 2]) -> Result<Vec<u8>, PreviewError> {
    let (w, h) = png_size(heights)?;
    let g = heights.spec;
    let [lo, hi] = range_m;
    let mut pixels = Vec::with_capacity(g.len() * 4);
    for row in heights.data.chunks_exact(g.cols).rev() {
        for &v in row {
            if v.is_finite() {
                let t = if hi > lo {
                    (f64::from(v) - lo) / (hi - lo)
                } else {
                    0.5
                };
                pixels.extend_from_slice(&crate::io::height_ramp::viridis(t));
                pixels.push(255);
            } else {
                pixels.extend_from_slice(&[0, 0, 0, 0]);
            }
        }
    }
    encode_png(w, h, png::ColorType::Rgba, &pixels)
}

/// An 8-bit PNG of `w × h` pixels of `color`, rows top first.
fn encode_png(w: u32, h: u32, color: png::ColorType, data: &[u8]) -> Result<Vec<u8>, PreviewError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(color);
        enc.set_depth(png::BitDepth::Eight);
        // png 0.17's defaults (fdeflate, the Sub filter): the same bytes as before png 0.18.
        enc.set_compression(png::Compression::Fast);
        enc.set_filter(png::Filter::Sub);
        let mut writer = enc.write_header()?;
        writer.write_image_data(data)?;
    }
    Ok(out)
}

/// The PNG width and height of a raster, checked.
fn png_size<T>(r: &Raster<T>) -> Result<(u32, u32), PreviewError> {
    let g = r.spec;
    match (u32::try_from(g.cols), u32::try_from(g.rows)) {
        (Ok(w), Ok(h)) if !g.is_empty() && r.data.len() == g.len() => Ok((w, h)),
        _ => Err(PreviewError::BadRaster {
            values: r.data.len(),
            cols: g.cols,
            rows: g.rows,
        }),
    }
}

/// PNG bytes (8-bit RGB) of a colour raster such as the orthophoto, north up (the first image
/// row is the northern-most).
///
/// ```
/// use atoll::io::preview::rgb_png;
/// use atoll::method::raster::{GridSpec, Raster};
/// let spec = GridSpec { origin_x_m: 0.0, origin_y_m: 0.0, cell_size_m: 1.0, cols: 2, rows: 1 };
/// let png = rgb_png(&Raster { spec, data: vec![[255, 0, 0], [0, 0, 0]] }).unwrap();
/// assert_eq!(&png[1..4], b"PNG");
/// ```
pub fn rgb_png(rgb: &Raster<[u8; 3]>) -> Result<Vec<u8>, PreviewError> {
    let (w, h) = png_size(rgb)?;
    let cols = rgb.spec.cols;
    let mut data = Vec::with_capacity(rgb.data.len() * 3);
    for row in rgb.data.chunks_exact(cols).rev() {
        for px in row {
            data.extend_from_slice(px);
        }
    }
    encode_png(w, h, png::ColorType::Rgb, &data)
}

/// PNG bytes (8-bit RGBA) of a colour raster, transparent where `opaque` (same grid) is 0 and
/// opaque elsewhere, north up: the orthophoto with outside the island see-through, as the
/// alpha band of `orthophoto.tif`.
///
/// ```
/// use atoll::io::preview::rgba_png;
/// use atoll::method::raster::{GridSpec, Raster};
/// let spec = GridSpec { origin_x_m: 0.0, origin_y_m: 0.0, cell_size_m: 1.0, cols: 2, rows: 1 };
/// let inside = Raster { spec, data: vec![1u8, 0] };
/// let png = rgba_png(&Raster { spec, data: vec![[255, 0, 0], [0, 0, 0]] }, &inside).unwrap();
/// assert_eq!(&png[1..4], b"PNG");
/// ```
pub fn rgba_png(rgb: &Raster<[u8; 3]>, opaque: &Raster<u8>) -> Result<Vec<u8>, PreviewError> {
    let (w, h) = png_size(rgb)?;
    if opaque.spec != rgb.spec || opaque.data.len() != rgb.data.len() {
        return Err(PreviewError::BadRaster {
            values: opaque.data.len(),
            cols: rgb.spec.cols,
            rows: rgb.spec.rows,
        });
    }
    let cols = rgb.spec.cols;
    let mut data = Vec::with_capacity(rgb.data.len() * 4);
    let rows = rgb
        .data
        .chunks_exact(cols)
        .zip(opaque.data.chunks_exact(cols));
    for (row, alpha) in rows.rev() {
        for (px, a) in row.iter().zip(alpha) {
            data.extend_from_slice(px);
            data.push(if *a != 0 { 255 } else { 0 });
        }
    }
    encode_png(w, h, png::ColorType::Rgba, &data)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::raster::GridSpec;

    #[test]
    fn ramp_colours_flip_and_transparency() {
        let spec = GridSpec {
            origin_x_m: 0.0,
            origin_y_m: 0.0,
            cell_size_m: 1.0,
            cols: 3,
            rows: 2,
        };
        // Row 0 (south): 0, 5, NaN; row 1 (north): 10, 10, 2.5.
        let r = Raster {
            spec,
            data: vec![0.0, 5.0, f32::NAN, 10.0, 10.0, 2.5],
        };
        let bytes = heightmap_png(&r, [0.0, 10.0]).unwrap();
        let dec = png::Decoder::new(std::io::Cursor::new(bytes.clone()));
        let mut reader = dec.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (3, 2));
        assert_eq!(info.color_type, png::ColorType::Rgba);
        let px = |i: usize| -> [u8; 4] { buf[4 * i..4 * i + 4].try_into().unwrap() };
        let ramp = |t: f64| {
            let [r, g, b] = crate::io::height_ramp::viridis(t);
            [r, g, b, 255]
        };
        // First PNG row is the north row: 10, 10, 2.5 m; then 0, 5 m and nodata.
        assert_eq!([px(0), px(1), px(2)], [ramp(1.0), ramp(1.0), ramp(0.25)]);
        assert_eq!([px(3), px(4), px(5)], [ramp(0.0), ramp(0.5), [0, 0, 0, 0]]);
        // Below and above the range: the ramp's ends.
        let clamped = heightmap_png(&r, [1.0, 4.0]).unwrap();
        assert_ne!(clamped, bytes);
        let bad = Raster {
            spec,
            data: vec![0.0],
        };
        assert!(heightmap_png(&bad, [0.0, 1.0]).is_err());
    }

    #[test]
    fn rgba_is_transparent_where_not_opaque() {
        let spec = GridSpec {
            origin_x_m: 0.0,
            origin_y_m: 0.0,
            cell_size_m: 1.0,
            cols: 2,
            rows: 2,
        };
        let rgb = Raster {
            spec,
            data: vec![[1, 2, 3], [4, 5, 6], [7, 8, 9], [10, 11, 12]],
        };
        let opaque = Raster {
            spec,
            data: vec![1u8, 0, 0, 1],
        };
        let bytes = rgba_png(&rgb, &opaque).unwrap();
        let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
            .read_info()
            .unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(info.color_type, png::ColorType::Rgba);
        // North row first: [7, 8, 9] transparent, [10, 11, 12] opaque; then the south row.
        assert_eq!(
            buf,
            vec![7, 8, 9, 0, 10, 11, 12, 255, 1, 2, 3, 255, 4, 5, 6, 0]
        );
        let other = Raster {
            spec: GridSpec { cols: 1, ..spec },
            data: vec![1u8, 1],
        };
        assert!(rgba_png(&rgb, &other).is_err());
    }
}
