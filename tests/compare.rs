//! `atoll compare`: end to end against a Shapefile reference in EPSG:2263, and its metrics and
//! projections against shapely and pyproj (`tests/compare_check.py`, run when python3 with
//! shapely and pyproj is installed; required when `ATOLL_REQUIRE_TOOLS=1`).

mod common;

use atoll::io::outline::read_outline_file;
use atoll::method::compare::{compare_enu, CompareConfig};
use atoll::method::crs::Crs;
use atoll::method::geodesy::lonlat_polygon_to_enu;
use atoll::method::geodesy::{Geodetic, LocalFrame};
use common::{external, read_json, repo_root, Harness, NY_32118_PRJ};
use geo::{Centroid, LineString, MultiPolygon, Polygon};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

const NY_PRJ: &str = r#"PROJCS["NAD_1983_StatePlane_New_York_Long_Island_FIPS_3104_Feet",GEOGCS["GCS_North_American_1983",DATUM["D_North_American_1983",SPHEROID["GRS_1980",6378137.0,298.257222101]],PRIMEM["Greenwich",0.0],UNIT["Degree",0.0174532925199433]],PROJECTION["Lambert_Conformal_Conic"],PARAMETER["False_Easting",984250.0],PARAMETER["False_Northing",0.0],PARAMETER["Central_Meridian",-74.0],PARAMETER["Standard_Parallel_1",40.66666666666666],PARAMETER["Standard_Parallel_2",41.03333333333333],PARAMETER["Latitude_Of_Origin",40.16666666666666],UNIT["Foot_US",0.3048006096012192]]"#;

fn liberty() -> MultiPolygon<f64> {
    read_outline_file(&repo_root().join("samples/liberty/outline.geojson")).unwrap()
}

/// Writes `mp` (lon/lat) through `project` (lon, lat → x, y) as a Shapefile with a NAME
/// attribute and a .prj.
fn write_shapefile(
    path: &Path,
    mp: &MultiPolygon<f64>,
    project: impl Fn(f64, f64) -> (f64, f64),
    name: &str,
    prj: &str,
) {
    let ring = |r: &LineString<f64>, clockwise: bool| {
        let mut pts: Vec<shapefile::Point> = r
            .coords()
            .map(|c| {
                let (x, y) = project(c.x, c.y);
                shapefile::Point::new(x, y)
            })
            .collect();
        // Shapefile outer rings are clockwise; GeoJSON's are counter-clockwise.
        let signed: f64 = pts
            .windows(2)
            .map(|w| w[0].x * w[1].y - w[1].x * w[0].y)
            .sum();
        if (signed < 0.0) != clockwise {
            pts.reverse();
        }
        pts
    };
    let table = shapefile::dbase::TableWriterBuilder::new()
        .add_character_field("NAME".try_into().unwrap(), 40);
    let mut w = shapefile::Writer::from_path(path, table).unwrap();
    for p in &mp.0 {
        let mut rings = vec![shapefile::PolygonRing::Outer(ring(p.exterior(), true))];
        rings.extend(
            p.interiors()
                .iter()
                .map(|r| shapefile::PolygonRing::Inner(ring(r, false))),
        );
        let mut rec = shapefile::dbase::Record::default();
        rec.insert(
            "NAME".into(),
            shapefile::dbase::FieldValue::Character(Some(name.into())),
        );
        w.write_shape_and_record(&shapefile::Polygon::with_rings(rings), &rec)
            .unwrap();
    }
    drop(w);
    std::fs::write(path.with_extension("prj"), prj).unwrap();
}

#[test]
fn liberty_against_itself_in_ny_state_plane_feet() {
    let h = Harness::new();
    let shp = h.path("nybb.shp");
    write_shapefile(
        &shp,
        &liberty(),
        |lon, lat| Crs::NyLongIsland2263.from_lonlat(lon, lat),
        "Liberty Island",
        NY_PRJ,
    );
    let outline = repo_root().join("samples/liberty/outline.geojson");
    let run = h
        .atoll([
            "compare".as_ref(),
            outline.as_os_str(),
            shp.as_os_str(),
            "--feature".as_ref(),
            "Liberty Island".as_ref(),
            "--out".as_ref(),
            h.path("cmp").as_os_str(),
        ])
        .success();
    assert!(run.stderr().contains("IoU") || run.stdout().contains("IoU"));
    let j = read_json(&h.path("cmp/comparison.json"));
    assert_eq!(
        j["reference_crs"].as_str().unwrap(),
        "EPSG:2263 (NAD83 / New York Long Island (ftUS))"
    );
    let f = |k: &str| j[k].as_f64().unwrap();
    assert!(f("iou") > 1.0 - 1e-7, "{}", f("iou"));
    assert!(f("area_relative_error").abs() < 1e-7);
    assert!(f("hausdorff_m") < 1e-3, "{}", f("hausdorff_m")); // millimetre round trip
    assert!(f("area_reference_m2") > 50_000.0 && f("area_reference_m2") < 70_000.0);
    let lengths = j["lengths"].as_array().unwrap();
    assert!(!lengths.is_empty());
    for l in lengths {
        let (a, b) = (
            l["result_m"].as_f64().unwrap(),
            l["reference_m"].as_f64().unwrap(),
        );
        assert!((a - b).abs() < 1e-2, "{l}");
    }
    let html = std::fs::read_to_string(h.path("cmp/comparison.html")).unwrap();
    assert!(html.contains("<svg") && html.contains("class=\"reference\""));
    // The same file read with the wrong CRS forced: a clear error, not a comparison.
    let bad = h.atoll([
        "compare".as_ref(),
        outline.as_os_str(),
        shp.as_os_str(),
        "--reference-crs".as_ref(),
        "EPSG:4326".as_ref(),
    ]);
    assert_ne!(bad.code(), 0);
    assert!(
        bad.stderr().contains("nybb.shp") && bad.stderr().contains("--reference-crs"),
        "{}",
        bad.stderr()
    );
    // A selection that matches nothing names what there is.
    let none = h.atoll([
        "compare".as_ref(),
        outline.as_os_str(),
        shp.as_os_str(),
        "--where".as_ref(),
        "NAME=Ellis Island".as_ref(),
    ]);
    assert_ne!(none.code(), 0);
    assert!(
        none.stderr().contains("Liberty Island"),
        "{}",
        none.stderr()
    );
}

/// A Shapefile in EPSG:32118 (projected without PROJ: EPSG:2263's cone in metres).
fn ny_metres_shapefile(h: &Harness) -> std::path::PathBuf {
    let shp = h.path("ny_m.shp");
    let (lcc, ft) = (
        atoll::method::crs::NY_LONG_ISLAND,
        atoll::method::crs::US_SURVEY_FOOT_M,
    );
    // The same cone as EPSG:2263's.
    let (x, y) = Crs::NyLongIsland2263.from_lonlat(-74.0445, 40.6892);
    let (mx, my) = lcc.forward(-74.0445, 40.6892);
    assert!((x * ft - mx).abs() < 1e-6 && (y * ft - my).abs() < 1e-6);
    write_shapefile(
        &shp,
        &liberty(),
        |lon, lat| lcc.forward(lon, lat),
        "Liberty Island",
        NY_32118_PRJ,
    );
    shp
}

#[cfg(feature = "proj")]
#[test]
fn with_proj_a_prj_of_any_crs_is_read() {
    let h = Harness::new();
    let shp = ny_metres_shapefile(&h);
    let outline = repo_root().join("samples/liberty/outline.geojson");
    h.atoll([
        "compare".as_ref(),
        outline.as_os_str(),
        shp.as_os_str(),
        "--out".as_ref(),
        h.path("cmp").as_os_str(),
    ])
    .success();
    let j = read_json(&h.path("cmp/comparison.json"));
    let f = |k: &str| j[k].as_f64().unwrap();
    assert!(f("iou") > 1.0 - 1e-7 && f("hausdorff_m") < 1e-3, "{j}");
    assert_eq!(
        j["reference_crs"].as_str().unwrap(),
        // PROJ takes the EPSG name for the ESRI one; the .prj carries no code.
        "NAD83 / New York Long Island (no EPSG code)"
    );
}

#[cfg(not(feature = "proj"))]
#[test]
fn without_proj_other_crss_are_refused_naming_the_feature() {
    let h = Harness::new();
    let shp = ny_metres_shapefile(&h);
    let outline = repo_root().join("samples/liberty/outline.geojson");
    for extra in [&[][..], &["--reference-crs", "EPSG:3857"][..]] {
        let mut args: Vec<&std::ffi::OsStr> =
            vec!["compare".as_ref(), outline.as_os_str(), shp.as_os_str()];
        args.extend(extra.iter().map(|a| std::ffi::OsStr::new(*a)));
        let run = h.atoll(args);
        assert_ne!(run.code(), 0);
        let e = run.stderr();
        assert!(e.contains("--features proj") && e.contains("cmake"), "{e}");
    }
    // `--crs` of the products: only what the pure-Rust code writes.
    let scene = repo_root().join("samples/liberty");
    for (code, why) in [
        ("EPSG:32118", "--features proj"),
        ("EPSG:4326", "geographic"),
        ("EPSG:2263", "not metres"),
    ] {
        let out = h.path(&format!("out{}", &code[5..]));
        let run = h.atoll([
            "run".as_ref(),
            scene.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
            "--crs".as_ref(),
            code.as_ref(),
        ]);
        assert_eq!(run.code(), 2, "{}", run.stderr());
        assert!(run.stderr().contains(why), "{code}: {}", run.stderr());
        assert!(!out.exists());
    }
}

#[test]
fn run_folder_result_is_shifted_and_measured() {
    // A "run folder" whose coastline is Liberty Island shifted 2 m east, against NZTM-free lon/lat.
    let h = Harness::new();
    let run_dir = h.path("run");
    std::fs::create_dir(&run_dir).unwrap();
    let lib = liberty();
    let c = lib.centroid().unwrap();
    let frame = LocalFrame::new(Geodetic {
        latitude_deg: c.y(),
        longitude_deg: c.x(),
        height_m: 0.0,
    });
    let shifted: Vec<Polygon<f64>> = lib
        .0
        .iter()
        .map(|p| {
            use geo::Translate;
            let enu = lonlat_polygon_to_enu(p, &frame).translate(2.0, 0.0);
            atoll::method::geodesy::enu_polygon_to_lonlat(&enu, &frame)
        })
        .collect();
    let gj = geojson::GeoJson::Geometry(geojson::Geometry::new(geojson::Value::from(
        &MultiPolygon(shifted),
    )));
    std::fs::write(run_dir.join("coastline.geojson"), gj.to_string()).unwrap();
    let outline = repo_root().join("samples/liberty/outline.geojson");
    h.atoll(["compare".as_ref(), run_dir.as_os_str(), outline.as_os_str()])
        .success();
    let j = read_json(&run_dir.join("comparison.json"));
    let f = |k: &str| j[k].as_f64().unwrap();
    assert!(
        (f("centroid_offset_m") - 2.0).abs() < 0.01,
        "{}",
        f("centroid_offset_m")
    );
    assert!(
        f("hausdorff_m") > 1.9 && f("hausdorff_m") < 2.01,
        "{}",
        f("hausdorff_m")
    );
    assert!(f("iou") < 0.99 && f("iou") > 0.9);
    assert!(f("area_relative_error").abs() < 1e-5);
}

/// Runs a Python check; `None` (with a note) when python3 or its modules are missing, unless
/// `ATOLL_REQUIRE_TOOLS=1`.
fn python(script: &Path, arg: &Path) -> Option<serde_json::Value> {
    let args = [script.to_str().unwrap(), arg.to_str().unwrap()];
    let text = external("python3", &args, "PyPI shapely and pyproj")?;
    Some(serde_json::from_str(&text).unwrap())
}

#[test]
fn metrics_and_projections_agree_with_shapely_and_pyproj() {
    let mut rng = ChaCha8Rng::seed_from_u64(2263);
    let blob = |rng: &mut ChaCha8Rng, r0: f64, dx: f64| -> Vec<[f64; 2]> {
        let n = 80;
        let mut pts: Vec<[f64; 2]> = (0..n)
            .map(|i| {
                let t = i as f64 / n as f64 * std::f64::consts::TAU;
                let r = r0 * (1.0 + rng.gen_range(-0.08..0.08));
                [dx + r * t.cos(), r * t.sin()]
            })
            .collect();
        pts.push(pts[0]);
        pts
    };
    let result = blob(&mut rng, 300.0, 4.0);
    let reference = blob(&mut rng, 310.0, 0.0);
    let poly = |p: &[[f64; 2]]| {
        MultiPolygon(vec![Polygon::new(
            LineString::from(p.iter().map(|&[x, y]| (x, y)).collect::<Vec<_>>()),
            vec![],
        )])
    };
    let cfg = CompareConfig::default();
    let origin = Geodetic {
        latitude_deg: 0.0,
        longitude_deg: 0.0,
        height_m: 0.0,
    };
    let ours = compare_enu(&poly(&result), &poly(&reference), origin, &cfg).unwrap();
    let lonlat: Vec<[f64; 2]> = liberty().0[0]
        .exterior()
        .coords()
        .map(|c| [c.x, c.y])
        .collect();
    let h = Harness::new();
    let input = h.path("input.json");
    let body = serde_json::json!({
        "result": result, "reference": reference, "step_m": cfg.densify_step_m,
        "lonlat": lonlat, "epsg": 2263,
    });
    std::fs::write(&input, body.to_string()).unwrap();
    let Some(theirs) = python(&repo_root().join("tests/compare_check.py"), &input) else {
        return;
    };
    let t = |k: &str| theirs[k].as_f64().unwrap();
    let close = |a: f64, b: f64, tol: f64, what: &str| {
        assert!((a - b).abs() <= tol, "{what}: atoll {a} vs shapely {b}");
    };
    close(
        ours.area_result_m2,
        t("area_result_m2"),
        1e-6,
        "area result",
    );
    close(
        ours.area_reference_m2,
        t("area_reference_m2"),
        1e-6,
        "area reference",
    );
    close(ours.iou, t("iou"), 1e-9, "IoU");
    close(
        ours.symmetric_difference_m2,
        t("symmetric_difference_m2"),
        1e-3,
        "symmetric difference",
    ); // overlay rounding, ~1e-8 relative
    close(ours.hausdorff_m, t("hausdorff_m"), 1e-9, "Hausdorff");
    // The densified Hausdorff is never below shapely's vertex-only one.
    assert!(ours.hausdorff_m >= t("hausdorff_vertices_m") - 1e-9);
    close(
        ours.boundary_offset_mean_m,
        t("boundary_offset_mean_m"),
        1e-9,
        "offset mean",
    );
    close(
        ours.boundary_offset_p95_m,
        t("boundary_offset_p95_m"),
        1e-9,
        "offset p95",
    );
    close(
        ours.centroid_offset_m,
        t("centroid_offset_m"),
        1e-9,
        "centroid offset",
    );
    // EPSG:2263 projection of every Liberty Island vertex: pyproj vs atoll, under 1 mm.
    let projected = theirs["projected"].as_array().unwrap();
    assert_eq!(projected.len(), lonlat.len());
    for (p, [lon, lat]) in projected.iter().zip(&lonlat) {
        let (x, y) = Crs::NyLongIsland2263.from_lonlat(*lon, *lat);
        let (px, py) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
        let ft = atoll::method::crs::US_SURVEY_FOOT_M;
        assert!(
            ((x - px) * ft).abs() < 1e-3 && ((y - py) * ft).abs() < 1e-3,
            "{x} {y} vs {px} {py}"
        );
    }
}

/// A GeoJSON FeatureCollection of named polygon features, each `(name, rings)` in lon/lat.
fn feature_collection(features: &[(&str, Vec<Vec<[f64; 2]>>)]) -> String {
    let features: Vec<serde_json::Value> = features
        .iter()
        .map(|(name, rings)| {
            serde_json::json!({"type": "Feature", "properties": {"name": name},
                "geometry": {"type": "Polygon", "coordinates": rings}})
        })
        .collect();
    serde_json::json!({"type": "FeatureCollection", "features": features}).to_string()
}

/// Liberty Island's exterior ring, lon/lat, optionally with the axes swapped.
fn liberty_ring(swap: bool) -> Vec<[f64; 2]> {
    liberty().0[0]
        .exterior()
        .coords()
        .map(|c| if swap { [c.y, c.x] } else { [c.x, c.y] })
        .collect()
}

#[test]
fn invalid_far_and_disjoint_references_are_refused_or_flagged() {
    let h = Harness::new();
    let outline = repo_root().join("samples/liberty/outline.geojson");
    let compare = |reference: &Path, extra: &[&str]| {
        let out = h.path("cmp");
        let mut args = vec![
            "compare".as_ref(),
            outline.as_os_str(),
            reference.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ];
        args.extend(extra.iter().map(std::ffi::OsStr::new));
        h.atoll(args)
    };
    let (x, y) = (-74.0245, 40.6892);
    let d = 0.001;
    let bowtie = vec![vec![[x, y], [x + d, y + d], [x + d, y], [x, y + d], [x, y]]];
    let cases: [(&str, String, &[&str]); 4] = [
        (
            "bowtie.geojson",
            feature_collection(&[("Liberty", vec![liberty_ring(false)]), ("Bow", bowtie)]),
            &["feature 2 (\"Bow\")", "crosses itself"],
        ),
        (
            "twice.geojson",
            feature_collection(&[
                ("Liberty", vec![liberty_ring(false)]),
                ("Liberty again", vec![liberty_ring(false)]),
            ]),
            &[
                "feature 1 (\"Liberty\") and feature 2 (\"Liberty again\")",
                "listed twice",
            ],
        ),
        (
            "swapped.geojson",
            feature_collection(&[("Liberty", vec![liberty_ring(true)])]),
            &["not the same island", "(latitude, longitude): swap them"],
        ),
        (
            "far.geojson",
            feature_collection(&[(
                "Elsewhere",
                vec![liberty_ring(false)
                    .into_iter()
                    .map(|[x, y]| [x + 12.0, y])
                    .collect()],
            )]),
            &["not the same island", "check that the reference"],
        ),
    ];
    for (name, text, needles) in cases {
        let reference = h.path(name);
        std::fs::write(&reference, text).unwrap();
        let run = compare(&reference, &[]);
        let err = run.stderr();
        assert_eq!(run.code(), 1, "{name}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains(name) && !err.contains("panicked"), "{err}");
        for needle in needles {
            assert!(err.contains(needle), "{name}: {needle:?} not in {err}");
        }
        assert!(!h.path("cmp").exists(), "{name} left output");
    }

    // Disjoint but near (680 m east), with a byte order mark: compared, with a warning in
    // stderr and in comparison.json.
    let near: Vec<[f64; 2]> = liberty_ring(false)
        .into_iter()
        .map(|[x, y]| [x + 0.008, y])
        .collect();
    let reference = h.path("near.geojson");
    let text = format!("\u{feff}{}", feature_collection(&[("Near", vec![near])]));
    std::fs::write(&reference, text).unwrap();
    let run = compare(&reference, &[]).success();
    assert!(
        run.stderr()
            .contains("warning: the two outlines do not overlap"),
        "{}",
        run.stderr()
    );
    let j = read_json(&h.path("cmp/comparison.json"));
    assert_eq!(j["iou"].as_f64(), Some(0.0));
    assert!(j["warnings"][0]
        .as_str()
        .unwrap()
        .contains("do not overlap"));

    // A sample spacing that would never end is refused, naming the flag.
    let run = compare(&outline, &["--densify-step-m", "1e-5"]);
    assert_eq!(run.code(), 1, "{}", run.stderr());
    assert!(
        run.stderr().contains("--densify-step-m") && run.stderr().contains("0.01"),
        "{}",
        run.stderr()
    );
}
