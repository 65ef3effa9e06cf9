//! The GIS product files of a run, encoded from the georeferencing stage's [`Products`]:
//! `coastline.geojson`, the projected GeoTIFFs (UTM zone by default), the PNG preview with its
//! world file and GDAL auxiliary file (its CRS), the LAZ cloud,
//! `report.html`, the QGIS styles beside the layers and the QGIS project `atoll.qgs`, and the
//! STAC Item `stac.json` describing them all (with `report.json`), written through a
//! [`StagedOutput`]. Nothing is computed here: every figure comes from the [`Measurement`] and
//! the [`Products`].

use crate::io::coastline_geojson::{
    write_coastline_geojson, CoastlineCollectionMeta, CoastlineFeature, CoastlineGeojsonConfig,
};
use crate::io::geotiff::{encode_geotiff, GeoRaster, GeoTiffError, Vertical};
use crate::io::height_ramp::legend_text;
use crate::io::html::{
    default_method_notes, write_report_html, HtmlConfig, HtmlMap, HtmlReport, MapExtent,
};
use crate::io::las::{
    encode_las, height_words, CreationDate, LasCloud, LasCompression, LasError, LasMeta, SeaSurface,
};
use crate::io::output::{OutputError, StagedOutput};
use crate::io::preview::{heightmap_png, rgba_png, PreviewError};
use crate::io::qgis::QgisError;
use crate::io::stac::{
    rfc3339_utc, self_link, sha256, write_stac_item, RasterBand, StacAsset, StacItem,
};
use crate::io::world_file::{write_pam_srs, write_world_file};
use crate::method::georef::Products;
use crate::method::measure::Measurement;
use crate::ATOLL_VERSION;
use geo::CoordsIter;
use project::write_qgis;

mod project;

/// Media type of a Cloud Optimized GeoTIFF.
const COG_TYPE: &str = "image/tiff; application=geotiff; profile=cloud-optimized";

/// What the product files say of where they come from.
#[derive(Debug, Clone, PartialEq)]
pub struct ProductsMeta {
    /// The island's name (feature names, page title).
    pub island_name: String,
    /// The scene measured, as the user named it.
    pub source_scene: String,
    /// When the products are made, seconds since the Unix epoch (UTC; `stac.json`'s datetime).
    pub created_unix_s: u64,
}

/// The files written so far, with their size and checksum, for `stac.json`.
#[derive(Debug, Clone, Default)]
pub struct WrittenProducts {
    assets: Vec<StacAsset>,
}

/// How `stac.json` describes one file: key, title, media type, roles, EPSG code, raster grid.
type AssetInfo = (
    &'static str,
    &'static str,
    &'static str,
    &'static [&'static str],
    Option<u32>,
    bool,
);

/// What `stac.json` says of each file.
fn asset_info(file: &str, epsg: u32) -> AssetInfo {
    let projected = Some(epsg);
    match file {
        "coastline.geojson" => (
            "coastline",
            "Coastline polygons (RFC 7946, CRS84)",
            "application/geo+json",
            &["data"],
            Some(4326),
            false,
        ),
        "heightmap.tif" => (
            "heightmap",
            "Heights above the sea level of atoll:height_datum, metres, smoothed within their \
             noise (atoll:height_smoothing; the raw cells are heightmap_raw) (COG)",
            COG_TYPE,
            &["data"],
            projected,
            true,
        ),
        "heightmap_raw.tif" => (
            "heightmap_raw",
            "Raw heights above the sea level of atoll:height_datum, metres: the median of the \
             points in each cell, gaps interpolated, not smoothed (COG)",
            COG_TYPE,
            &["data"],
            projected,
            true,
        ),
        "footprint.tif" => (
            "footprint",
            "Island footprint, 1 inside the coastline (COG)",
            COG_TYPE,
            &["data"],
            projected,
            true,
        ),
        "orthophoto.tif" => (
            "orthophoto",
            "Orthophoto, RGBA, transparent outside the island (COG)",
            COG_TYPE,
            &["data", "visual"],
            projected,
            true,
        ),
        "heightmap.png" => (
            "heightmap_preview",
            "Height preview in viridis over atoll:height_display_range_m (placed by heightmap.pgw, CRS in heightmap.png.aux.xml)",
            "image/png",
            &["overview"],
            projected,
            true,
        ),
        "heightmap.pgw" => (
            "heightmap_world_file",
            "World file of heightmap.png",
            "text/plain",
            &["metadata"],
            projected,
            false,
        ),
        "heightmap.png.aux.xml" => (
            "heightmap_preview_crs",
            "CRS of heightmap.png (GDAL auxiliary file, WKT)",
            "application/xml",
            &["metadata"],
            projected,
            false,
        ),
        "island.laz" => (
            "points",
            "Island points, LAS 1.4 LAZ",
            "application/vnd.laszip",
            &["data"],
            projected,
            false,
        ),
        "island.copc.laz" => (
            "points_copc",
            "Island points, Cloud Optimized Point Cloud (COPC 1.0, LAZ)",
            "application/vnd.laszip+copc",
            &["data"],
            projected,
            false,
        ),
        "report.html" => (
            "report_html",
            "Measurement report (web page)",
            "text/html",
            &["metadata", "overview"],
            None,
            false,
        ),
        "coastline.qml" => (
            "coastline_style",
            "QGIS style of coastline",
            "application/xml",
            &["metadata"],
            None,
            false,
        ),
        "heightmap.qml" => (
            "heightmap_style",
            "QGIS style of heightmap",
            "application/xml",
            &["metadata"],
            None,
            false,
        ),
        "orthophoto.qml" => (
            "orthophoto_style",
            "QGIS style of orthophoto",
            "application/xml",
            &["metadata"],
            None,
            false,
        ),
        "footprint.qml" => (
            "footprint_style",
            "QGIS style of footprint",
            "application/xml",
            &["metadata"],
            None,
            false,
        ),
        "atoll.qgs" => (
            "qgis_project",
            "QGIS project opening every layer styled",
            "application/xml",
            &["metadata"],
            None,
            false,
        ),
        "report.json" => (
            "report",
            "Measurement report (JSON, local ENU figures)",
            "application/json",
            &["metadata"],
            None,
            false,
        ),
        _ => (
            "other",
            "Other file",
            "application/octet-stream",
            &["data"],
            None,
            false,
        ),
    }
}

impl WrittenProducts {
    /// The files staged so far, in the order they were written.
    ///
    /// ```
    /// let written = atoll::io::products::WrittenProducts::default();
    /// assert_eq!(written.files().count(), 0);
    /// ```
    pub fn files(&self) -> impl Iterator<Item = &str> {
        self.assets.iter().map(|a| a.file.as_str())
    }

    /// Stages `bytes` as `file` and records it.
    fn put(
        &mut self,
        output: &mut StagedOutput,
        p: &Products,
        file: &str,
        bytes: &[u8],
    ) -> Result<(), OutputError> {
        self.put_with(output, p, file, |b| {
            b.extend_from_slice(bytes);
            Ok(())
        })
    }

    /// Stages as `file` the bytes `make` writes, and records them.
    fn put_with<F>(
        &mut self,
        output: &mut StagedOutput,
        p: &Products,
        file: &str,
        make: F,
    ) -> Result<(), OutputError>
    where
        F: FnOnce(&mut Vec<u8>) -> std::io::Result<()>,
    {
        let mut bytes = Vec::new();
        output.write(file, |w| {
            make(&mut bytes)?;
            w.write_all(&bytes)
        })?;
        self.record(p, file, &bytes);
        Ok(())
    }

    /// Records a file written elsewhere (`report.json`).
    pub fn record(&mut self, p: &Products, file: &str, bytes: &[u8]) {
        let (key, title, media_type, roles, epsg, raster) = asset_info(file, p.epsg());
        let g = p.rasters.grid;
        let north_m = g.origin_y_m + g.rows as f64 * g.cell_size_m;
        let transform = [
            g.cell_size_m,
            0.0,
            g.origin_x_m,
            0.0,
            -g.cell_size_m,
            north_m,
        ];
        self.assets.push(StacAsset {
            key: key.to_string(),
            file: file.to_string(),
            title: title.to_string(),
            media_type: media_type.to_string(),
            roles: roles.iter().map(|r| r.to_string()).collect(),
            epsg,
            raster: raster.then_some(([g.rows, g.cols], transform)),
            bands: raster_bands(file),
            size: bytes.len() as u64,
            sha256: sha256(bytes),
        });
    }
}

/// The bands of a GeoTIFF product as it is encoded (`encode_rasters`): Float32 heights in
/// metres with NaN as nodata, a uint8 footprint, uint8 red, green, blue and alpha; none for
/// other files (the PNG preview is a picture, not data).
fn raster_bands(file: &str) -> Vec<RasterBand> {
    let band = |data_type: &str, nodata: Option<f64>, unit: Option<&str>| RasterBand {
        data_type: data_type.into(),
        nodata,
        unit: unit.map(str::to_string),
    };
    match file {
        "heightmap.tif" | "heightmap_raw.tif" => {
            vec![band("float32", Some(f64::NAN), Some("m"))]
        }
        "footprint.tif" => vec![band("uint8", None, None)],
        "orthophoto.tif" => vec![band("uint8", None, None); 4],
        _ => Vec::new(),
    }
}

/// Writes `stac.json`: a STAC 1.0.0 Item of every file recorded in `written`, linking to
/// itself.
pub fn write_stac(
    output: &mut StagedOutput,
    p: &Products,
    meta: &ProductsMeta,
    written: &WrittenProducts,
) -> Result<(), OutputError> {
    let polygons = p
        .islands
        .iter()
        .map(|i| {
            std::iter::once(i.lonlat.exterior())
                .chain(i.lonlat.interiors())
                .map(|r| r.coords().map(|c| [c.x, c.y]).collect())
                .collect()
        })
        .collect();
    let id: String = meta
        .island_name
        .chars()
        .map(|c| {
            if c.is_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '-'
            }
        })
        .collect();
    let mut properties = serde_json::Map::new();
    let props = [
        ("atoll:version", serde_json::json!(ATOLL_VERSION)),
        ("atoll:source_scene", serde_json::json!(meta.source_scene)),
        ("atoll:area_m2", serde_json::json!(p.headline.area_m2)),
        (
            "atoll:geodesic_area_m2",
            serde_json::json!(p.geodesic_area_m2),
        ),
        (
            "atoll:coastline_length_m",
            serde_json::json!(p.coastline.headline.length_m),
        ),
        (
            "atoll:coastline_ruler_m",
            serde_json::json!(p.coastline.headline.ruler_m),
        ),
        (
            "atoll:height_datum",
            serde_json::json!(height_words(p.sea_level.height_m)),
        ),
        (
            "atoll:height_datum_offset_m",
            serde_json::json!(p.sea_level.height_m),
        ),
        ("atoll:sea_level", serde_json::json!(p.sea_level)),
        (
            "atoll:height_display_range_m",
            serde_json::json!(p.height_display_range_m()),
        ),
        (
            "atoll:height_smoothing",
            serde_json::json!(p.rasters.smoothing),
        ),
    ];
    for (k, v) in props {
        properties.insert(k.to_string(), v);
    }
    let item = StacItem {
        id,
        title: format!("{} (atoll products)", meta.island_name),
        datetime: rfc3339_utc(meta.created_unix_s),
        polygons,
        epsg: p.epsg(),
        properties,
        assets: written.assets.clone(),
        links: vec![self_link("stac.json")],
    };
    output.write("stac.json", |w| write_stac_item(w, &item))
}

/// Why a product could not be written.
#[derive(Debug, thiserror::Error)]
pub enum WriteProductsError {
    /// A GeoTIFF could not be encoded.
    #[error("encoding {file}")]
    GeoTiff {
        /// The product file.
        file: &'static str,
        /// Why.
        #[source]
        source: GeoTiffError,
    },
    /// A PNG preview could not be encoded.
    #[error("encoding {file}")]
    Preview {
        /// The product (file) the preview is of.
        file: &'static str,
        /// Why.
        #[source]
        source: PreviewError,
    },
    /// The LAZ point cloud could not be encoded.
    #[error("encoding island.laz")]
    Las(#[source] LasError),
    /// The COPC point cloud could not be encoded.
    #[error("encoding island.copc.laz")]
    Copc(#[source] crate::io::copc::CopcError),
    /// The QGIS project could not be written.
    #[error("writing atoll.qgs")]
    Qgis(#[source] QgisError),
    /// A file could not be staged.
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// Writes every product but `report.json` and `stac.json` into `output`; returns what it wrote
/// for [`write_stac`].
pub fn write_products(
    output: &mut StagedOutput,
    m: &Measurement,
    p: &Products,
    meta: &ProductsMeta,
) -> Result<WrittenProducts, WriteProductsError> {
    let mut written = WrittenProducts::default();
    let r = &p.rasters;
    let (features, collection) = coastline_features(p, meta);
    written.put_with(output, p, "coastline.geojson", |w| {
        write_coastline_geojson(
            w,
            &features,
            &collection,
            &CoastlineGeojsonConfig::default(),
        )
    })?;
    // The encoders are independent: the LAZ cloud (one thread, the longest) beside the rasters
    // and previews, each file's bytes the same as encoded one after another; the files are
    // staged below in a fixed order, and the first failure in that order is reported.
    // The height ramp's one range: heightmap.png, report.html, the QGIS styles, report.json and
    // stac.json all take it from `Products::height_display_range_m`.
    let range_m = p.height_display_range_m().unwrap_or([0.0, 1.0]);
    let (rasters, (laz, copc)) = rayon::join(
        || encode_rasters(p, range_m),
        || rayon::join(|| encode_laz(p), || encode_copc_points(p)),
    );
    let encoded = rasters?;
    written.put(output, p, "heightmap.tif", &encoded.heights_tif)?;
    written.put(output, p, "heightmap_raw.tif", &encoded.heights_raw_tif)?;
    written.put(output, p, "footprint.tif", &encoded.footprint_tif)?;
    if let Some(tif) = &encoded.ortho_tif {
        written.put(output, p, "orthophoto.tif", tif)?;
    }
    written.put(output, p, "heightmap.png", &encoded.height_png)?;
    written.put_with(output, p, "heightmap.pgw", |w| {
        write_world_file(w, &r.height_m.spec)
    })?;
    written.put_with(output, p, "heightmap.png.aux.xml", |w| {
        write_pam_srs(w, &p.crs().wkt())
    })?;
    let laz = laz.map_err(WriteProductsError::Las)?;
    written.put(output, p, "island.laz", &laz)?;
    if let Some(copc) = copc.map_err(WriteProductsError::Copc)? {
        written.put(output, p, "island.copc.laz", &copc)?;
    }
    let (ortho_png, height_png) = (encoded.ortho_png, encoded.height_png);

    let extent = map_extent(&r.grid);
    let html = html_report(m, p, meta, extent, (ortho_png, height_png), range_m);
    written.put_with(output, p, "report.html", |w| {
        write_report_html(w, &html, &HtmlConfig::default())
    })?;
    write_qgis(
        output,
        &mut written,
        p,
        meta,
        range_m,
        [
            extent.min_x_m,
            extent.min_y_m,
            extent.max_x_m,
            extent.max_y_m,
        ],
    )?;
    Ok(written)
}

/// The coastline GeoJSON's features (one per island, named after the island, numbered when
/// there are several) and its collection's metadata.
fn coastline_features(
    p: &Products,
    meta: &ProductsMeta,
) -> (Vec<CoastlineFeature>, CoastlineCollectionMeta) {
    let coast = &p.coastline;
    let name = &meta.island_name;
    let features = coast
        .islands
        .iter()
        .zip(&p.islands)
        .enumerate()
        .map(|(i, (island, outline))| CoastlineFeature {
            name: if coast.islands.len() == 1 {
                name.to_string()
            } else {
                format!("{name} ({})", i + 1)
            },
            polygon_lonlat: outline.lonlat.clone(),
            area_m2: island.area_m2,
            // The feature's length at the headline ruler, like report.json's coastline length.
            coastline_length_m: outline.ruler_length_m,
            ruler_m: coast.headline.ruler_m,
            cell_size_m: coast.cell_size_m,
            geodesic_area_m2: outline.geodesic_area_m2,
            geodesic_perimeter_m: outline.geodesic_perimeter_m,
        })
        .collect();
    let collection = CoastlineCollectionMeta {
        name: "coastline".to_string(),
        source_scene: meta.source_scene.clone(),
        atoll_version: ATOLL_VERSION.to_string(),
    };
    (features, collection)
}

/// The grid's extent in the products' CRS, metres.
fn map_extent(g: &crate::method::raster::GridSpec) -> MapExtent {
    MapExtent {
        min_x_m: g.origin_x_m,
        min_y_m: g.origin_y_m,
        max_x_m: g.origin_x_m + g.cols as f64 * g.cell_size_m,
        max_y_m: g.origin_y_m + g.rows as f64 * g.cell_size_m,
    }
}

/// What report.html shows: the headline, the map over the orthophoto (PNG bytes, if any) with
/// the coastline's rings, the height map preview over the one ramp `range_m`, the alignment's
/// residuals and the coastline's ruler table.
fn html_report(
    m: &Measurement,
    p: &Products,
    meta: &ProductsMeta,
    extent: MapExtent,
    (ortho_png, height_png): (Option<Vec<u8>>, Vec<u8>),
    range_m: [f64; 2],
) -> HtmlReport {
    let coast = &p.coastline;
    let epsg = p.epsg();
    let rings_m = p
        .islands
        .iter()
        .flat_map(|i| std::iter::once(i.projected.exterior()).chain(i.projected.interiors()))
        .map(|ring| ring.coords_iter().map(|c| [c.x, c.y]).collect())
        .collect();
    HtmlReport {
        island_name: meta.island_name.clone(),
        source_scene: meta.source_scene.clone(),
        atoll_version: ATOLL_VERSION.to_string(),
        area_m2: p.headline.area_m2,
        area_interval_m2: Some(p.headline.interval_m2),
        area_interval_level: Some(p.headline.confidence),
        paper_area_m2: Some(m.paper.area_m2),
        coastline_length_m: Some(coast.headline.length_m),
        coastline_ruler_m: Some(coast.headline.ruler_m),
        geodesic_area_m2: Some(p.geodesic_area_m2),
        geodesic_perimeter_m: Some(p.geodesic_perimeter_m),
        alignment_rmse_m: Some(m.alignment.rmse_m),
        map: Some(HtmlMap {
            extent,
            rings_m,
            orthophoto_png: ortho_png,
            frame_label: format!("{} (EPSG:{epsg})", p.crs().name()),
        }),
        heightmap_png: Some(height_png),
        height_range_m: Some(range_m),
        height_legend: legend_text(range_m, p.sea_level.height_m),
        height_datum: height_words(p.sea_level.height_m),
        residuals_m: m.alignment.residuals_m.clone(),
        dropped_frames: m.alignment.frames_dropped.clone(),
        ruler_table: coast
            .lengths
            .iter()
            .map(|l| (l.ruler_m, l.length_m))
            .collect(),
        fractal_dimension: coast.fractal_dimension,
        notes: default_method_notes(),
    }
}

/// The raster products and their previews, encoded.
struct EncodedRasters {
    heights_tif: Vec<u8>,
    heights_raw_tif: Vec<u8>,
    footprint_tif: Vec<u8>,
    /// `orthophoto.tif` and its PNG preview, when the cloud has colours.
    ortho_tif: Option<Vec<u8>>,
    ortho_png: Option<Vec<u8>>,
    height_png: Vec<u8>,
}

/// Encodes the GeoTIFFs and the PNG previews of `p`'s rasters (the GeoTIFFs' tiles in parallel,
/// the previews beside them).
fn encode_rasters(p: &Products, range_m: [f64; 2]) -> Result<EncodedRasters, WriteProductsError> {
    let r = &p.rasters;
    let epsg = p.epsg();
    let tiff = |file: &'static str, raster: GeoRaster| {
        encode_geotiff(&raster).map_err(|source| WriteProductsError::GeoTiff { file, source })
    };
    let preview = |file: &'static str| move |source| WriteProductsError::Preview { file, source };
    let (tiffs, previews) = rayon::join(
        || {
            let datum = height_words(p.sea_level.height_m);
            // EGM96 height (EPSG:5773) at the GES datum, else the water level it lies above.
            let vertical = if p.sea_level.height_m == 0.0 {
                Vertical::Epsg(5773)
            } else {
                Vertical::UserDefined(&datum)
            };
            let smoothed = match &r.smoothing {
                Some(s) => format!(
                    "{datum}; smoothed within the cells' noise ({:.2} m): robust local plane \
                     fit over island cells, no cell moved more than {:.2} m; the raw cells are \
                     in heightmap_raw.tif",
                    s.noise_m, s.max_change_m
                ),
                None => format!("{datum}; not smoothed"),
            };
            let raw = format!(
                "{datum}; raw: the median of the points in each cell, gaps interpolated, not \
                 smoothed"
            );
            let (smoothed, raw) = ([smoothed.as_str()], [raw.as_str()]);
            let heights = GeoRaster::heights(&r.height_m, epsg)
                .described(&smoothed)
                .with_vertical(vertical);
            let heights_tif = tiff("heightmap.tif", heights)?;
            let heights_raw = GeoRaster::heights(&r.height_raw_m, epsg)
                .described(&raw)
                .with_vertical(vertical);
            let heights_raw_tif = tiff("heightmap_raw.tif", heights_raw)?;
            let footprint = GeoRaster::mask(&r.footprint, epsg)
                .described(&["island footprint (1 inside the coastline, 0 outside)"]);
            let footprint_tif = tiff("footprint.tif", footprint)?;
            // Transparent outside the coastline, in the GeoTIFF and in report.html's map.
            let ortho_tif = r
                .ortho_rgb
                .as_ref()
                .map(|rgb| tiff("orthophoto.tif", GeoRaster::rgba(rgb, &r.footprint, epsg)))
                .transpose()?;
            Ok::<_, WriteProductsError>((heights_tif, heights_raw_tif, footprint_tif, ortho_tif))
        },
        || {
            let ortho_png = r
                .ortho_rgb
                .as_ref()
                .map(|rgb| rgba_png(rgb, &r.footprint).map_err(preview("orthophoto.tif")))
                .transpose();
            let height_png = heightmap_png(&r.height_m, range_m).map_err(preview("heightmap.png"));
            (ortho_png, height_png)
        },
    );
    let (heights_tif, heights_raw_tif, footprint_tif, ortho_tif) = tiffs?;
    let (ortho_png, height_png) = previews;
    Ok(EncodedRasters {
        heights_tif,
        heights_raw_tif,
        footprint_tif,
        ortho_tif,
        ortho_png: ortho_png?,
        height_png: height_png?,
    })
}

/// `island.laz`: the island points of `p` with their colours and ASPRS classes, in the
/// products' CRS with the sea level as vertical datum (EGM96 height at the GES datum).
fn encode_laz(p: &Products) -> Result<Vec<u8>, LasError> {
    let classes = point_classes(p);
    encode_las(
        &island_cloud(p, &classes),
        &las_meta(p),
        LasCompression::Laz,
    )
}

/// `island.copc.laz`: the points of `island.laz` as a COPC octree (`None` without points).
fn encode_copc_points(p: &Products) -> Result<Option<Vec<u8>>, crate::io::copc::CopcError> {
    let classes = point_classes(p);
    crate::io::copc::encode_copc(&island_cloud(p, &classes), &las_meta(p))
}

/// The island points' ASPRS classes.
fn point_classes(p: &Products) -> Vec<u8> {
    p.point_classes.iter().map(|c| c.asprs()).collect()
}

/// The island points of `p` with their colours and `classes`.
fn island_cloud<'a>(p: &'a Products, classes: &'a [u8]) -> LasCloud<'a> {
    LasCloud {
        points_xy: &p.rasters.points_xy,
        colors: p.island_colors.as_deref(),
        classes: Some(classes),
    }
}

/// The point clouds' CRS, vertical datum and date.
fn las_meta(p: &Products) -> LasMeta {
    LasMeta {
        epsg: p.epsg(),
        vertical: Some(SeaSurface {
            above_msl_m: p.sea_level.height_m,
            latitude_deg: p.frame.origin.latitude_deg,
            longitude_deg: p.frame.origin.longitude_deg,
        }),
        creation_date: CreationDate::today(),
    }
}
