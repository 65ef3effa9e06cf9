//! Round trips of the COG writer in memory, read back by the `tiff` crate's decoder.

use super::*;
use rand::{Rng, SeedableRng};
use std::io::Cursor;
use tiff::decoder::{Decoder, DecodingResult};
use tiff::tags::Tag;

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
    assert_eq!(d.get_tag_u32(Tag::Predictor).unwrap(), 3, "floating point");
    let xml = d.get_tag_ascii_string(Tag::Unknown(42112)).unwrap();
    assert!(
        xml.contains(r#"sample="0" role="description">height</Item>"#),
        "{xml}"
    );
    assert!(xml.contains(r#"role="unittype">m</Item>"#), "{xml}");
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
fn heights_carry_their_vertical_crs_and_nothing_else_does() {
    let r = Raster {
        spec: spec(3, 2),
        data: vec![1.0f32; 6],
    };
    let keys_of = |raster: &GeoRaster| {
        let bytes = encode_geotiff(raster).unwrap();
        let mut d = Decoder::new(Cursor::new(&bytes)).unwrap();
        let keys = d.get_tag_u16_vec(Tag::GeoKeyDirectoryTag).unwrap();
        let ascii = d.get_tag_ascii_string(Tag::GeoAsciiParamsTag).unwrap();
        assert_eq!(usize::from(keys[3]) * 4 + 4, keys.len(), "header count");
        let entries: Vec<[u16; 4]> = keys[4..]
            .chunks(4)
            .map(|k| [k[0], k[1], k[2], k[3]])
            .collect();
        assert!(entries.windows(2).all(|w| w[0][0] < w[1][0]), "sorted");
        (entries, ascii)
    };
    let (keys, ascii) = keys_of(&GeoRaster::heights(&r, 32618).with_vertical(Vertical::Epsg(5773)));
    assert_eq!(keys.len(), 7);
    assert!(keys.contains(&[4096, 0, 1, 5773]), "{keys:?}");
    assert!(keys.contains(&[4099, 0, 1, 9001]), "{keys:?}");
    assert_eq!(ascii, "WGS 84 / UTM zone 18N + EGM96 height|");
    assert!(keys.contains(&[1026, 34737, ascii.len() as u16, 0]));

    // A water level EPSG does not list: user-defined, named by its citation after the CRS's.
    let level = "height above the water level +0.80 m";
    let (keys, ascii) =
        keys_of(&GeoRaster::heights(&r, 32618).with_vertical(Vertical::UserDefined(level)));
    assert!(keys.contains(&[4096, 0, 1, 32767]), "{keys:?}");
    let cite = keys
        .iter()
        .find(|k| k[0] == 4097)
        .expect("VerticalCitationGeoKey");
    let (offset, len) = (usize::from(cite[3]), usize::from(cite[2]));
    assert_eq!(&ascii[offset..offset + len], format!("{level}|"));
    assert!(keys.contains(&[4099, 0, 1, 9001]));

    // Heights without one, a footprint and colours: the five projected keys alone.
    let fp = Raster {
        spec: spec(3, 2),
        data: vec![1u8; 6],
    };
    let rgb = Raster {
        spec: spec(3, 2),
        data: vec![[1u8, 2, 3]; 6],
    };
    for raster in [
        GeoRaster::heights(&r, 32618),
        GeoRaster::mask(&fp, 32618),
        GeoRaster::rgba(&rgb, &fp, 32618),
    ] {
        let (keys, ascii) = keys_of(&raster);
        assert_eq!(keys.len(), 5, "{keys:?}");
        assert!(keys.iter().all(|k| k[0] < 4096), "{keys:?}");
        assert_eq!(ascii, "WGS 84 / UTM zone 18N|");
    }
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
    // With alpha from the footprint: RGBA, alpha 255 inside and 0 outside.
    let bytes = encode_geotiff(&GeoRaster::rgba(&rgb, &fp, 32618)).unwrap();
    let mut d = Decoder::new(Cursor::new(&bytes)).unwrap();
    assert_eq!(d.colortype().unwrap(), tiff::ColorType::RGBA(8));
    assert_eq!(d.get_tag_u32(Tag::ExtraSamples).unwrap(), 2);
    assert_eq!(d.get_tag_u32(Tag::Predictor).unwrap(), 2);
    let DecodingResult::U8(back) = d.read_image().unwrap() else {
        panic!("not u8");
    };
    let alpha: Vec<u8> = fp
        .data
        .iter()
        .map(|&v| if v == 1 { 255 } else { 0 })
        .collect();
    let want: Vec<u8> = flip(&rgb.data, cols, rows)
        .iter()
        .zip(flip(&alpha, cols, rows))
        .flat_map(|(c, a)| [c[0], c[1], c[2], a])
        .collect();
    assert_eq!(back, want);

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

#[test]
fn cog_layout_with_overviews() {
    // 1100 × 600: over 512 px, so overviews halving until one fits a 256 px tile.
    let (cols, rows) = (1100, 600);
    let data: Vec<f32> = (0..cols * rows)
        .map(|i| {
            if i % 7 == 0 {
                f32::NAN
            } else {
                (i % cols) as f32 * 0.01
            }
        })
        .collect();
    let r = Raster {
        spec: spec(cols, rows),
        data,
    };
    let bytes = encode_geotiff(&GeoRaster::heights(&r, 32618)).unwrap();
    assert_eq!(u32::from_le_bytes(bytes[4..8].try_into().unwrap()), 8);
    let mut d = Decoder::new(Cursor::new(&bytes)).unwrap();
    let mut sizes = vec![d.dimensions().unwrap()];
    let mut first_tile = vec![d.get_tag_u32_vec(Tag::TileOffsets).unwrap()[0]];
    let DecodingResult::F32(main) = d.read_image().unwrap() else {
        panic!("not f32")
    };
    let want = flip(&r.data, cols, rows);
    assert!(main
        .iter()
        .zip(&want)
        .all(|(a, b)| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())));
    while d.more_images() {
        d.next_image().unwrap();
        assert_eq!(d.get_tag_u32(Tag::NewSubfileType).unwrap(), 1);
        assert_eq!(d.get_tag_u32(Tag::TileWidth).unwrap(), 256);
        sizes.push(d.dimensions().unwrap());
        first_tile.push(d.get_tag_u32_vec(Tag::TileOffsets).unwrap()[0]);
        let DecodingResult::F32(ovr) = d.read_image().unwrap() else {
            panic!("not f32")
        };
        assert_eq!(
            ovr.len() as u32,
            sizes.last().unwrap().0 * sizes.last().unwrap().1
        );
    }
    assert_eq!(sizes, vec![(1100, 600), (550, 300), (275, 150), (138, 75)]);
    // Data: the smallest overview first, the full image last.
    assert!(first_tile.windows(2).all(|w| w[0] > w[1]), "{first_tile:?}");
    // Small rasters have no overview.
    let small = Raster {
        spec: spec(512, 300),
        data: vec![1.0f32; 512 * 300],
    };
    let bytes = encode_geotiff(&GeoRaster::heights(&small, 32618)).unwrap();
    assert!(!Decoder::new(Cursor::new(&bytes)).unwrap().more_images());
}

#[test]
fn overview_of_a_ramp_is_its_block_mean() {
    let (cols, rows) = (600, 2);
    let r = Raster {
        spec: spec(cols, rows),
        data: (0..cols * rows).map(|i| (i % cols) as f32).collect(),
    };
    let bytes = encode_geotiff(&GeoRaster::heights(&r, 32618)).unwrap();
    let mut d = Decoder::new(Cursor::new(&bytes)).unwrap();
    d.next_image().unwrap();
    let DecodingResult::F32(ovr) = d.read_image().unwrap() else {
        panic!("not f32")
    };
    assert_eq!(ovr.len(), 300);
    assert!(ovr
        .iter()
        .enumerate()
        .all(|(i, &v)| v == 2.0 * i as f32 + 0.5));
}
