//! The GIS products of `atoll run` read back: by atoll's own checks (IoU with the true outline,
//! validity, winding, area consistency) and, where installed, by GDAL's `gdalinfo` and `ogrinfo`
//! (`.ci/run` installs Debian's gdal-bin so they run in CI).

mod common;
#[path = "products/copc.rs"]
mod copc;
#[path = "products/files.rs"]
mod files;
#[path = "products/heights.rs"]
mod heights;
#[path = "products/leaks.rs"]
mod leaks;
#[path = "products/qgis.rs"]
mod qgis;
#[path = "products/stac.rs"]
mod stac;

use atoll::method::coastline::check_valid;
use atoll::method::geodesy::lonlat_polygon_to_enu;
use atoll::method::geodesy::{Geodetic, LocalFrame};
use common::{external, read_json, repo_root, Harness};
use geo::{Area, BooleanOps, MultiPolygon, Polygon, Winding};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// A clean, beach-shored Liberty Island scene and its products, made once per test run.
fn clean_run() -> &'static (PathBuf, PathBuf) {
    static CELL: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    CELL.get_or_init(|| {
        let root = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("products");
        let scene = root.join("scene");
        let out = root.join("out");
        let h = Harness::new();
        let outline = repo_root().join("samples/liberty/outline.geojson");
        h.atoll([
            "synth".as_ref(),
            outline.as_os_str(),
            "--out".as_ref(),
            scene.as_os_str(),
            "--force".as_ref(),
            "-q".as_ref(),
            "--clean".as_ref(),
            "--shore-height".as_ref(),
            "0.3".as_ref(),
            "--frames".as_ref(),
            "48".as_ref(),
            "--size".as_ref(),
            "960x540".as_ref(),
        ])
        .success();
        let _ = std::fs::remove_dir_all(&out);
        h.run_scene(&scene, &out, &[]);
        (scene, out)
    })
}

fn polygons_of(geojson_path: &Path) -> Vec<Polygon<f64>> {
    let text = std::fs::read_to_string(geojson_path).unwrap();
    let gj: geojson::GeoJson = text.parse().expect("coastline.geojson parses");
    let geojson::GeoJson::FeatureCollection(fc) = gj else {
        panic!("not a FeatureCollection")
    };
    fc.features
        .iter()
        .map(|f| {
            let g = f.geometry.as_ref().expect("geometry");
            Polygon::<f64>::try_from(g.value.clone()).expect("a Polygon")
        })
        .collect()
}

fn origin_frame(report: &serde_json::Value) -> LocalFrame {
    LocalFrame::new(Geodetic {
        latitude_deg: report["origin"]["latitude"].as_f64().unwrap(),
        longitude_deg: report["origin"]["longitude"].as_f64().unwrap(),
        height_m: report["origin"]["height_m"].as_f64().unwrap(),
    })
}

#[test]
fn coastline_matches_the_true_outline() {
    let (_, out) = clean_run();
    let report = read_json(&out.join("report.json"));
    let frame = origin_frame(&report);
    let lonlat = polygons_of(&out.join("coastline.geojson"));
    assert!(!lonlat.is_empty());
    for p in &lonlat {
        assert!(
            p.exterior().is_ccw(),
            "exterior rings are counter-clockwise (RFC 7946)"
        );
        for hole in p.interiors() {
            assert!(hole.is_cw(), "holes are clockwise");
        }
    }
    let measured: Vec<Polygon<f64>> = lonlat
        .iter()
        .map(|p| lonlat_polygon_to_enu(p, &frame))
        .collect();
    check_valid(&measured).expect("valid OGC polygons");
    let truth =
        atoll::io::outline::read_outline_file(&repo_root().join("samples/liberty/outline.geojson"))
            .expect("outline");
    let truth_enu = MultiPolygon(
        truth
            .0
            .iter()
            .map(|p| lonlat_polygon_to_enu(p, &frame))
            .collect(),
    );
    let measured = MultiPolygon(measured);
    let inter = measured.intersection(&truth_enu).unsigned_area();
    let union = measured.union(&truth_enu).unsigned_area();
    let iou = inter / union;
    eprintln!("IoU with the true outline: {iou:.4}");
    assert!(iou >= 0.95, "IoU with the true outline {iou:.4}");

    // Grid (headline), planar polygon and geodesic areas agree within 0.5 %.
    let grid = report["area_m2"].as_f64().unwrap();
    let planar = report["coastline"]["area_m2"].as_f64().unwrap();
    let geodesic = report["geodesic"]["area_m2"].as_f64().unwrap();
    assert!(
        (planar / grid - 1.0).abs() < 0.005,
        "planar {planar} vs grid {grid}"
    );
    assert!(
        (geodesic / grid - 1.0).abs() < 0.005,
        "geodesic {geodesic} vs grid {grid}"
    );
    // The headline length says its ruler, and lengths shrink as the ruler grows.
    let rulers = report["coastline"]["rulers"].as_array().unwrap();
    let lengths: Vec<f64> = rulers
        .iter()
        .map(|r| r["length_m"].as_f64().unwrap())
        .collect();
    assert!(
        lengths.windows(2).all(|w| w[1] <= w[0] * 1.001),
        "{lengths:?}"
    );
    assert!(report["coastline"]["headline_ruler_m"].as_f64().unwrap() > 0.0);
}

#[test]
fn report_with_products_matches_its_schema() {
    let (_, out) = clean_run();
    let report = read_json(&out.join("report.json"));
    let schema = read_json(&repo_root().join("schemas/report.schema.json"));
    let validator = jsonschema::validator_for(&schema).expect("schema compiles");
    let errors: Vec<String> = validator
        .iter_errors(&report)
        .map(|e| e.to_string())
        .collect();
    assert!(errors.is_empty(), "{errors:#?}");
    assert_eq!(
        report["products"]["crs"], "EPSG:32618",
        "Liberty Island is in UTM zone 18N"
    );
    for f in report["products"]["files"].as_array().unwrap() {
        let path = out.join(f.as_str().unwrap());
        assert!(
            path.metadata().map(|m| m.len() > 0).unwrap_or(false),
            "{}",
            path.display()
        );
    }
}

#[test]
fn report_html_is_self_contained() {
    let (_, out) = clean_run();
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("<svg"), "inline figures");
    assert!(
        !html.contains("http://") && !html.contains("https://"),
        "no network references"
    );
    assert!(html.contains("data:image/png;base64,"), "embedded images");
}

#[test]
fn no_products_writes_only_the_report() {
    let (scene, _) = clean_run();
    let h = Harness::new();
    let out = h.path("only-report");
    h.atoll([
        "run".as_ref(),
        scene.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "-q".as_ref(),
        "--no-products".as_ref(),
    ])
    .success();
    assert_eq!(common::files_below(&out), vec!["report.json".to_string()]);
    assert!(read_json(&out.join("report.json"))["products"].is_null());
}

fn gdal(tool: &str, args: &[&str]) -> Option<String> {
    external(tool, args, "Debian gdal-bin")
}

#[test]
fn shapely_and_pyproj_agree_on_iou_and_geodesic_area() {
    let (_, out) = clean_run();
    let report = read_json(&out.join("report.json"));
    let script = repo_root().join("tests/check_coastline.py");
    let outline = repo_root().join("samples/liberty/outline.geojson");
    let coast = out.join("coastline.geojson");
    let Some(text) = external(
        "python3",
        &[
            script.to_str().unwrap(),
            coast.to_str().unwrap(),
            outline.to_str().unwrap(),
        ],
        "PyPI shapely and pyproj",
    ) else {
        return;
    };
    let check: serde_json::Value = serde_json::from_str(text.trim()).unwrap();
    assert_eq!(check["valid"], true, "shapely finds the coastline valid");
    assert!(check["iou"].as_f64().unwrap() >= 0.95, "{check}");
    // The file's coordinates are rounded to 7 decimals: every vertex moves by at most 0.56 cm,
    // so the area can move by at most perimeter × 0.56 cm (plus a term in the square of it).
    let ours = report["geodesic"]["area_m2"].as_f64().unwrap();
    let theirs = check["geodesic_area_m2"].as_f64().unwrap();
    let bound_m2 = report["geodesic"]["perimeter_m"].as_f64().unwrap() * 0.006;
    assert!(
        (ours - theirs).abs() < bound_m2,
        "geodesic area {ours} vs pyproj {theirs} (rounding bound {bound_m2} m²)"
    );
    // The file's coordinates are rounded to 7 decimals (≤ 0.6 cm): a perimeter of ~1.3 km over
    // ~1000 vertices moves by well under 1e-4 of its length.
    let ours = report["geodesic"]["perimeter_m"].as_f64().unwrap();
    let theirs = check["geodesic_perimeter_m"].as_f64().unwrap();
    assert!(
        (ours / theirs - 1.0).abs() < 1e-4,
        "geodesic perimeter {ours} vs pyproj {theirs}"
    );
}

#[test]
fn gdal_reads_the_rasters_on_the_right_utm_grid() {
    let (_, out) = clean_run();
    let report = read_json(&out.join("report.json"));
    let products = &report["products"];
    for name in [
        "heightmap.tif",
        "heightmap_raw.tif",
        "footprint.tif",
        "orthophoto.tif",
    ] {
        let path = out.join(name);
        let Some(text) = gdal("gdalinfo", &["-json", path.to_str().unwrap()]) else {
            return;
        };
        let info: serde_json::Value = serde_json::from_str(&text).unwrap();
        let wkt = info["coordinateSystem"]["wkt"].as_str().unwrap_or_default();
        assert!(
            wkt.contains("ID[\"EPSG\",32618]"),
            "{name}: CRS is EPSG:32618: {wkt}"
        );
        let gt: Vec<f64> = info["geoTransform"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let cell = products["cell_size_m"].as_f64().unwrap();
        assert!(
            (gt[1] - cell).abs() < 1e-9 && (gt[5] + cell).abs() < 1e-9,
            "{name}: {gt:?}"
        );
        assert_eq!(gt[2], 0.0);
        assert_eq!(gt[4], 0.0);
        let size = info["size"].as_array().unwrap();
        assert_eq!(
            size[0].as_u64().unwrap(),
            products["cols"].as_u64().unwrap()
        );
        assert_eq!(
            size[1].as_u64().unwrap(),
            products["rows"].as_u64().unwrap()
        );
        let structure = &info["metadata"]["IMAGE_STRUCTURE"];
        assert_eq!(structure["COMPRESSION"], "DEFLATE", "{name}");
        let bands = info["bands"].as_array().unwrap();
        for band in bands {
            assert_eq!(
                band["block"],
                serde_json::json!([256, 256]),
                "{name}: tiled"
            );
            assert!(
                band["description"].as_str().is_some_and(|d| !d.is_empty()),
                "{name}: band description"
            );
        }
        // The heights' vertical CRS, EGM96 height (GDAL reports the compound CRS on request).
        let args = ["--config", "GTIFF_REPORT_COMPD_CS", "YES", "-json"];
        let text = gdal("gdalinfo", &[&args[..], &[path.to_str().unwrap()]].concat()).unwrap();
        let compound: serde_json::Value = serde_json::from_str(&text).unwrap();
        let wkt = compound["coordinateSystem"]["wkt"]
            .as_str()
            .unwrap_or_default();
        if name.starts_with("heightmap") {
            assert!(
                wkt.starts_with("COMPOUNDCRS[\"WGS 84 / UTM zone 18N + EGM96 height\"")
                    && wkt.contains("VERTCRS[\"EGM96 height\"")
                    && wkt.contains("ID[\"EPSG\",5773]"),
                "{name}: {wkt}"
            );
        } else {
            assert!(
                wkt.starts_with("PROJCRS[") && !wkt.contains("VERTCRS"),
                "{name}: no vertical CRS: {wkt}"
            );
        }
        match name {
            "heightmap.tif" | "heightmap_raw.tif" => {
                assert_eq!(structure["PREDICTOR"], "3", "floating-point predictor");
                let band = &bands[0];
                assert_eq!(band["type"], "Float32");
                assert_eq!(band["noDataValue"], "NaN");
                assert_eq!(band["unit"], "m");
                // Which is which, in the band's description.
                let d = band["description"].as_str().unwrap();
                let word = if name == "heightmap.tif" {
                    "; smoothed within"
                } else {
                    "; raw: the median"
                };
                assert!(d.contains(word), "{name}: {d}");
            }
            "footprint.tif" => assert_eq!(structure["PREDICTOR"], "2"),
            _ => {
                // RGBA: the fourth band is alpha and masks the other three.
                assert_eq!(structure["PREDICTOR"], "2");
                let interp: Vec<&str> = bands
                    .iter()
                    .map(|b| b["colorInterpretation"].as_str().unwrap())
                    .collect();
                assert_eq!(interp, ["Red", "Green", "Blue", "Alpha"]);
                assert!(bands[0]["mask"]["flags"]
                    .as_array()
                    .unwrap()
                    .contains(&"ALPHA".into()));
            }
        }
    }
}

/// `rio cogeo validate --strict` (warnings are errors) on each GeoTIFF in `dir`; false when
/// rio-cogeo is not installed (and not required).
fn cogeo_validates(dir: &Path) -> bool {
    for name in [
        "heightmap.tif",
        "heightmap_raw.tif",
        "footprint.tif",
        "orthophoto.tif",
    ] {
        let path = dir.join(name);
        let args = ["cogeo", "validate", "--strict", path.to_str().unwrap()];
        let Some(text) = external("rio", &args, "PyPI rio-cogeo") else {
            return false;
        };
        assert!(
            text.contains("is a valid cloud optimized GeoTIFF"),
            "{name}: {text}"
        );
    }
    true
}

#[test]
fn every_geotiff_is_a_valid_cog() {
    let (scene, out) = clean_run();
    if !cogeo_validates(out) {
        return;
    }
    // A finer cell makes rasters over 512 px, which must carry internal overviews.
    let h = Harness::new();
    let fine = h.path("fine");
    h.run_scene(scene, &fine, &["--raster-cell", "0.4"]);
    assert!(cogeo_validates(&fine));
    let path = fine.join("heightmap.tif");
    let Some(text) = gdal("gdalinfo", &["-json", path.to_str().unwrap()]) else {
        return;
    };
    let info: serde_json::Value = serde_json::from_str(&text).unwrap();
    let cols = info["size"][0].as_u64().unwrap();
    assert!(cols > 512, "{cols} columns");
    let overviews = info["bands"][0]["overviews"].as_array().unwrap();
    assert!(overviews.len() >= 2, "{overviews:?}");
    let last = overviews.last().unwrap()["size"].as_array().unwrap();
    assert!(last.iter().all(|v| v.as_u64().unwrap() <= 256), "{last:?}");
}

#[test]
fn ogr_reads_the_coastline_in_crs84() {
    let (_, out) = clean_run();
    let path = out.join("coastline.geojson");
    let Some(text) = gdal("ogrinfo", &["-al", "-so", path.to_str().unwrap()]) else {
        return;
    };
    assert!(text.contains("Geometry: Polygon"), "{text}");
    assert!(text.contains("Feature Count: 1"), "{text}");
    assert!(text.contains("ID[\"EPSG\",4326]"), "{text}");
    assert!(
        text.contains("Data axis to CRS axis mapping: 2,1"),
        "lon/lat order: {text}"
    );
    assert!(text.contains("area_m2: Real"), "{text}");
}

#[test]
fn names_and_world_file() {
    let (scene, out) = clean_run();
    let report = read_json(&out.join("report.json"));
    let coast = read_json(&out.join("coastline.geojson"));
    let props = &coast["features"][0]["properties"];
    // One meaning per name: the GeoJSON's length at the headline ruler is report.json's
    // coastline.length_m; no bare perimeter_m in the GeoJSON.
    assert!(props.get("perimeter_m").is_none(), "{props}");
    assert_eq!(props["ruler_m"], report["coastline"]["headline_ruler_m"]);
    let len = props["coastline_length_m"].as_f64().unwrap();
    assert!((len / report["coastline"]["length_m"].as_f64().unwrap() - 1.0).abs() < 1e-9);
    assert!(report["coastline"]["planar_perimeter_m"].as_f64().unwrap() > 0.0);
    // The scene folder's name, not its reconstruction subfolder's (nor its path: see leaks.rs).
    let name = scene.file_name().unwrap().to_str().unwrap();
    assert_eq!(props["source_scene"], name);
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let subtitle = format!("from scene <strong>{name}</strong>");
    assert!(
        html.contains(&subtitle),
        "report.html names the scene folder"
    );
    // 7 decimals (1 cm) in the coordinates.
    let lon = coast["features"][0]["geometry"]["coordinates"][0][0][0].to_string();
    assert!(lon.split('.').nth(1).is_some_and(|d| d.len() <= 7), "{lon}");

    // heightmap.pgw puts heightmap.png where heightmap.tif is.
    let pgw: Vec<f64> = std::fs::read_to_string(out.join("heightmap.pgw"))
        .unwrap()
        .lines()
        .map(|l| l.parse().unwrap())
        .collect();
    let cell = report["products"]["cell_size_m"].as_f64().unwrap();
    assert_eq!(pgw.len(), 6);
    assert!((pgw[0] - cell).abs() < 1e-12 && (pgw[3] + cell).abs() < 1e-12);
    let png = out.join("heightmap.png");
    if let Some(text) = gdal("gdalinfo", &["-json", png.to_str().unwrap()]) {
        let info: serde_json::Value = serde_json::from_str(&text).unwrap();
        let tif = out.join("heightmap.tif");
        let tif_info: serde_json::Value =
            serde_json::from_str(&gdal("gdalinfo", &["-json", tif.to_str().unwrap()]).unwrap())
                .unwrap();
        // Its CRS from heightmap.png.aux.xml (GDAL reads no .prj beside a PNG), the world file
        // placing it.
        let wkt = info["coordinateSystem"]["wkt"].as_str().unwrap_or_default();
        assert!(
            wkt.starts_with("PROJCRS[\"WGS 84 / UTM zone 18N\"")
                && wkt.contains("ID[\"EPSG\",32618]"),
            "heightmap.png has the products' CRS: {wkt:?}"
        );
        let read: Vec<&str> = info["files"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| f.as_str().unwrap().rsplit('/').next().unwrap())
            .collect();
        assert!(
            read.contains(&"heightmap.png.aux.xml") && read.contains(&"heightmap.pgw"),
            "{read:?}"
        );
        let (a, b) = (
            info["geoTransform"].clone(),
            tif_info["geoTransform"].clone(),
        );
        for k in 0..6 {
            let (x, y) = (a[k].as_f64().unwrap(), b[k].as_f64().unwrap());
            assert!(
                (x - y).abs() < 1e-6,
                "heightmap.png {a} vs heightmap.tif {b}"
            );
        }
    }
}

/// The shipped sample (with floaters and depth noise): outlier removal keeps the point cloud and
/// the height map to the island (before it, island.laz held a point 281 m up and 165 m outside
/// the coastline, and heightmap.tif reached 44 m).
#[test]
fn sample_products_hold_no_floaters() {
    let h = Harness::new();
    let out = h.path("liberty");
    h.run_scene(&repo_root().join("samples/liberty"), &out, &[]);
    let report = read_json(&out.join("report.json"));
    let outliers = &report["products"]["outliers"];
    let removed = outliers["removed"].as_u64().unwrap();
    assert!(removed > 0 && removed * 100 < outliers["points"].as_u64().unwrap());
    let p = &report["products"];
    let cell = p["cell_size_m"].as_f64().unwrap();
    let laz = las::Reader::from_path(out.join("island.laz")).unwrap();
    let b = laz.header().bounds();
    assert_eq!(
        laz.header().number_of_points(),
        outliers["points"].as_u64().unwrap() - removed
    );
    let tif = std::fs::read(out.join("heightmap.tif")).unwrap();
    let mut d = tiff::decoder::Decoder::new(std::io::Cursor::new(tif)).unwrap();
    let tiff::decoder::DecodingResult::F32(heights) = d.read_image().unwrap() else {
        panic!("Float32 heights")
    };
    let tie = d
        .get_tag_f64_vec(tiff::tags::Tag::ModelTiepointTag)
        .unwrap();
    let (west, north) = (tie[3], tie[4]);
    let east = west + p["cols"].as_f64().unwrap() * cell;
    let south = north - p["rows"].as_f64().unwrap() * cell;
    // Every point within a few cells of the raster (the coastline plus one cell).
    let margin = 5.0 * cell;
    assert!(
        b.min.x > west - margin && b.max.x < east + margin,
        "{b:?} vs {west}..{east}"
    );
    assert!(
        b.min.y > south - margin && b.max.y < north + margin,
        "{b:?} vs {south}..{north}"
    );
    // The sample's terrain rises 2 to 12.3 m (truth.json); noise remains, floaters do not.
    assert!(b.max.z - b.min.z < 40.0, "{b:?}");
    let finite: Vec<f32> = heights.into_iter().filter(|v| v.is_finite()).collect();
    let max = finite.iter().copied().fold(f32::MIN, f32::max);
    let min = finite.iter().copied().fold(f32::MAX, f32::min);
    eprintln!("heights {min}..{max} m, {removed} outliers removed");
    assert!(max < 25.0 && min > -8.0, "{min}..{max}");
}

#[test]
fn laspy_reads_the_laz_header_classes_and_vertical_reference() {
    let (_, out) = clean_run();
    let report = read_json(&out.join("report.json"));
    let Some(info) = common::laspy_info(&out.join("island.laz")) else {
        return;
    };
    eprintln!("laspy: {info}");
    assert_eq!(info["version"], "1.4");
    assert_eq!(info["point_format"], 7, "RGB points");
    let n = info["point_count"].as_u64().unwrap();
    assert!(n > 1000, "{info}");
    assert_eq!(info["points_read"].as_u64(), Some(n));
    // LAS 1.4 R15: legacy counts 0 for point formats 6-10.
    assert_eq!(info["legacy_point_count"], 0);
    assert_eq!(info["legacy_by_return"], serde_json::json!([0, 0, 0, 0, 0]));
    let date = info["creation_date"].as_str().expect("a creation date");
    assert!(date[..4].parse::<u32>().unwrap() >= 2024, "{date}");
    let vlrs = info["vlrs"].as_array().unwrap();
    assert!(vlrs.iter().any(|v| v["user_id"] == "LASF_Projection"
        && v["record_id"] == 2112
        && v["description"] == "OGC WKT coordinate system"));
    assert!(vlrs
        .iter()
        .any(|v| v["user_id"] == "atoll" && v["record_id"] == 1));
    // pyproj reads the WKT as UTM 18N + EGM96 height (the GES altitude datum).
    assert_eq!(info["crs_is_compound"], true, "{info}");
    assert_eq!(info["crs_horizontal_epsg"], 32618);
    assert_eq!(info["crs_vertical_name"], "EGM96 height");
    assert_eq!(info["crs_vertical_epsg"], 5773, "{info}");
    let offset = report["products"]["height_datum_offset_m"]
        .as_f64()
        .unwrap();
    let vlr_offset = info["vertical_vlr"]["sea_surface_above_mean_sea_level_m"]
        .as_f64()
        .unwrap();
    assert!(
        (vlr_offset - offset).abs() < 1e-9,
        "{vlr_offset} vs {offset}"
    );
    // Classes: only ASPRS 1, 2, 7, 9; on this clean scene without buildings most points are ground.
    let classes = info["classes"].as_object().unwrap();
    let count = |c: &str| classes.get(c).and_then(|v| v.as_u64()).unwrap_or(0);
    assert!(
        classes
            .keys()
            .all(|k| ["1", "2", "7", "9"].contains(&k.as_str())),
        "{classes:?}"
    );
    assert!(count("2") * 10 > n * 8, "ground {} of {n}", count("2"));
}
