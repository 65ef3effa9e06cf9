//! Writing the GIS products of a run: coastline.geojson, GeoTIFFs, the PNG preview, the LAZ
//! cloud and report.html, all through the staged output folder.

use anyhow::{Context, Result};
use atoll::coastline::divider_length;
use atoll::export::GisProducts;
use atoll::io::coastline_geojson::{
    write_coastline_geojson, CoastlineCollectionMeta, CoastlineFeature, CoastlineGeojsonConfig,
};
use atoll::io::geotiff::{encode_geotiff, GeoRaster};
use atoll::io::html::{
    default_method_notes, write_report_html, HtmlConfig, HtmlMap, HtmlReport, MapExtent,
};
use atoll::io::las::{encode_las, LasCompression};
use atoll::io::output::StagedOutput;
use atoll::io::report::{ProductsReport, Report, ATOLL_VERSION};
use atoll::measure::Measurement;
use atoll::products::{heightmap_png, preview_range};
use atoll::raster::Raster;
use atoll::utm::to_utm;
use geo::{Coord, CoordsIter};

/// The product files, in the order they are written.
pub const PRODUCT_FILES: [&str; 7] = [
    "coastline.geojson",
    "heightmap.tif",
    "footprint.tif",
    "orthophoto.tif",
    "heightmap.png",
    "island.laz",
    "report.html",
];

/// Writes every product but report.json; returns what report.json says of them.
pub fn write_products(
    output: &mut StagedOutput,
    m: &Measurement,
    gis: &GisProducts,
    report: &Report,
    name: &str,
    scene: &str,
) -> Result<ProductsReport> {
    let p = &gis.products;
    let epsg = p.zone.epsg();
    let frame = atoll::geodesy::LocalFrame::new(m.origin);
    let coast = &gis.coastline;
    let features: Vec<CoastlineFeature> = coast
        .islands
        .iter()
        .enumerate()
        .map(|(i, island)| CoastlineFeature {
            name: if coast.islands.len() == 1 {
                name.to_string()
            } else {
                format!("{name} ({})", i + 1)
            },
            polygon_enu: island.polygon.clone(),
            area_m2: island.area_m2,
            // The feature's length at the headline ruler, like report.json's coastline length.
            perimeter_m: std::iter::once(island.polygon.exterior())
                .chain(island.polygon.interiors())
                .map(|ring| divider_length(ring, coast.headline.ruler_m).1)
                .sum(),
            ruler_m: coast.headline.ruler_m,
            cell_size_m: coast.cell_size_m,
        })
        .collect();
    let meta = CoastlineCollectionMeta {
        name: "coastline".to_string(),
        source_scene: scene.to_string(),
        atoll_version: ATOLL_VERSION.to_string(),
    };
    output.write("coastline.geojson", |w| {
        write_coastline_geojson(
            w,
            &features,
            &frame,
            &meta,
            &CoastlineGeojsonConfig::default(),
        )
    })?;
    let heights_tif = encode_geotiff(&GeoRaster::heights(&p.height_m, epsg))?;
    output.write("heightmap.tif", |w| w.write_all(&heights_tif))?;
    let footprint_tif = encode_geotiff(&GeoRaster::mask(&p.footprint, epsg))?;
    output.write("footprint.tif", |w| w.write_all(&footprint_tif))?;
    let ortho_png = match &p.ortho_rgb {
        Some(rgb) => {
            let tif = encode_geotiff(&GeoRaster::rgb(rgb, epsg))?;
            output.write("orthophoto.tif", |w| w.write_all(&tif))?;
            Some(rgb_png(rgb).context("encoding the orthophoto preview")?)
        }
        None => None,
    };
    let height_png = heightmap_png(&p.height_m)?;
    output.write("heightmap.png", |w| w.write_all(&height_png))?;
    let island_utm: Vec<[f64; 3]> = p
        .points_utm
        .iter()
        .map(|q| [q[0], q[1], q[2] - gis.datum.offset_m])
        .collect();
    let laz = encode_las(
        &island_utm,
        gis.island_colors.as_deref(),
        epsg,
        LasCompression::Laz,
    )?;
    output.write("island.laz", |w| w.write_all(&laz))?;

    let g = &p.grid;
    let extent = MapExtent {
        min_x_m: g.origin_x_m,
        min_y_m: g.origin_y_m,
        max_x_m: g.origin_x_m + g.cols as f64 * g.cell_size_m,
        max_y_m: g.origin_y_m + g.rows as f64 * g.cell_size_m,
    };
    let mut rings_m = Vec::new();
    for poly in &gis.islands_lonlat {
        for ring in std::iter::once(poly.exterior()).chain(poly.interiors()) {
            rings_m.push(
                ring.coords_iter()
                    .map(|c: Coord<f64>| {
                        let (e, n) = to_utm(c.y, c.x, p.zone);
                        [e, n]
                    })
                    .collect(),
            );
        }
    }
    let html = HtmlReport {
        island_name: name.to_string(),
        source_scene: scene.to_string(),
        atoll_version: ATOLL_VERSION.to_string(),
        area_m2: report.area_m2,
        area_interval_m2: Some(report.area_interval_m2),
        area_interval_level: Some(report.robust.confidence),
        paper_area_m2: Some(report.area_paper_m2),
        coastline_length_m: Some(coast.headline.length_m),
        coastline_ruler_m: Some(coast.headline.ruler_m),
        geodesic_area_m2: Some(gis.geodesic_area_m2),
        geodesic_perimeter_m: Some(gis.geodesic_perimeter_m),
        alignment_rmse_m: Some(report.alignment.rmse_m),
        map: Some(HtmlMap {
            extent,
            rings_m,
            orthophoto_png: ortho_png,
            frame_label: format!("{} (EPSG:{epsg})", p.zone.name()),
        }),
        heightmap_png: Some(height_png),
        height_range_m: preview_range(&p.height_m).map(|[lo, hi]| [f64::from(lo), f64::from(hi)]),
        height_datum: "metres above the observed sea surface".to_string(),
        residuals_m: report.alignment.residuals_m.clone(),
        dropped_frames: report.alignment.frames_dropped.clone(),
        ruler_table: coast
            .lengths
            .iter()
            .map(|r| (r.ruler_m, r.length_m))
            .collect(),
        fractal_dimension: coast.fractal_dimension,
        notes: default_method_notes(),
    };
    output.write("report.html", |w| {
        write_report_html(w, &html, &HtmlConfig::default())
    })?;
    Ok(ProductsReport {
        crs: format!("EPSG:{epsg}"),
        utm_zone: p.zone.name(),
        cell_size_m: g.cell_size_m,
        cols: g.cols,
        rows: g.rows,
        height_datum: "observed sea surface (median height of open-water points)".to_string(),
        height_datum_offset_m: gis.datum.offset_m,
        cells_occupied: p.occupied_cells,
        cells_filled: p.filled_cells,
        files: PRODUCT_FILES
            .iter()
            .filter(|f| **f != "orthophoto.tif" || p.ortho_rgb.is_some())
            .map(|f| f.to_string())
            .collect(),
    })
}

/// An RGB raster as an 8-bit PNG, north up.
fn rgb_png(rgb: &Raster<[u8; 3]>) -> Result<Vec<u8>, png::EncodingError> {
    let (w, h) = (rgb.spec.cols, rgb.spec.rows);
    let mut data = Vec::with_capacity(w * h * 3);
    for row in (0..h).rev() {
        for px in &rgb.data[row * w..(row + 1) * w] {
            data.extend_from_slice(px);
        }
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w as u32, h as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header()?;
        writer.write_image_data(&data)?;
    }
    Ok(out)
}
