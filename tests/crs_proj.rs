//! The `proj` cargo feature: any CRS through PROJ (`cargo test --release --features proj --test
//! crs_proj`). References in CRSs the pure-Rust code lacks (EPSG:32118 by `.prj`, EPSG:3857 by
//! a legacy GeoJSON `crs` member) compare as well as the pure-Rust ones; PROJ and the pure-Rust
//! conversions agree to well under a millimetre where both exist; and `run --crs EPSG:32118`
//! writes every raster and island.laz in that CRS (checked with gdalinfo and laspy/pyproj where
//! installed; required with `ATOLL_REQUIRE_TOOLS=1`).
//!
//! The fixtures are projected without PROJ, so the test is independent of it: EPSG:32118 is the
//! Lambert Conformal Conic of EPSG:2263 with its offsets in metres ([`atoll::method::crs::NY_LONG_ISLAND`]), EPSG:3857 the
//! spherical Mercator in closed form.
#![cfg(feature = "proj")]

mod common;

use atoll::io::outline::read_outline_file;
use atoll::method::crs::proj::ProjCrs;
use atoll::method::crs::{Crs, NY_LONG_ISLAND};
use common::{external, read_json, repo_root, Harness, NY_32118_PRJ};
use geo::{Centroid, MultiPolygon};

fn liberty() -> MultiPolygon<f64> {
    read_outline_file(&repo_root().join("samples/liberty/outline.geojson")).unwrap()
}

/// Web Mercator (EPSG:3857) of WGS 84 degrees, metres, in closed form.
fn web_mercator(lon_deg: f64, lat_deg: f64) -> (f64, f64) {
    let r = 6_378_137.0;
    let lat = lat_deg.to_radians();
    (
        r * lon_deg.to_radians(),
        r * (std::f64::consts::FRAC_PI_4 + lat / 2.0).tan().ln(),
    )
}

/// A GeoJSON FeatureCollection of `mp` with every position through `f`, and a legacy `crs`
/// member naming `crs` (none for `None`).
fn geojson_in(
    mp: &MultiPolygon<f64>,
    f: impl Fn(f64, f64) -> (f64, f64),
    crs: Option<&str>,
) -> String {
    let rings: Vec<serde_json::Value> =
        mp.0.iter()
            .map(|p| {
                let ring = |r: &geo::LineString<f64>| {
                    r.coords()
                        .map(|c| {
                            let (x, y) = f(c.x, c.y);
                            serde_json::json!([x, y])
                        })
                        .collect::<Vec<_>>()
                };
                let mut rs = vec![ring(p.exterior())];
                rs.extend(p.interiors().iter().map(ring));
                serde_json::json!(rs)
            })
            .collect();
    let mut fc = serde_json::json!({
        "type": "FeatureCollection",
        "features": [{
            "type": "Feature",
            "properties": {"name": "Liberty Island"},
            "geometry": {"type": "MultiPolygon", "coordinates": rings},
        }],
    });
    if let Some(name) = crs {
        fc["crs"] = serde_json::json!({"type": "name", "properties": {"name": name}});
    }
    fc.to_string()
}

/// Runs `atoll compare` of the sample outline against `reference` and returns comparison.json.
fn compare(
    h: &Harness,
    reference: &std::path::Path,
    extra: &[&str],
    out: &str,
) -> serde_json::Value {
    let outline = repo_root().join("samples/liberty/outline.geojson");
    let mut args: Vec<&std::ffi::OsStr> = vec![
        "compare".as_ref(),
        outline.as_os_str(),
        reference.as_os_str(),
    ];
    args.extend(extra.iter().map(|a| std::ffi::OsStr::new(*a)));
    let out = h.path(out);
    args.extend(["--out".as_ref(), out.as_os_str()]);
    h.atoll(args).success();
    read_json(&out.join("comparison.json"))
}

fn assert_identical(j: &serde_json::Value) {
    let f = |k: &str| j[k].as_f64().unwrap();
    assert!(f("iou") > 1.0 - 1e-7, "{j}");
    assert!(f("area_relative_error").abs() < 1e-7, "{j}");
    assert!(f("hausdorff_m") < 1e-3, "{j}"); // a millimetre
}

#[test]
fn a_crs_only_proj_knows_compares_to_the_millimetre() {
    let h = Harness::new();
    let lcc = |lon, lat| NY_LONG_ISLAND.forward(lon, lat);
    // GeoJSON naming EPSG:32118 in a legacy crs member.
    let named = h.path("named.geojson");
    let crs_urn = Some("urn:ogc:def:crs:EPSG::32118");
    std::fs::write(&named, geojson_in(&liberty(), lcc, crs_urn)).unwrap();
    let j = compare(&h, &named, &[], "by_code");
    assert_identical(&j);
    assert_eq!(
        j["reference_crs"].as_str().unwrap(),
        "EPSG:32118 (NAD83 / New York Long Island)"
    );
    // The same coordinates without a crs member, the CRS given on the command line.
    let plain = h.path("plain.geojson");
    std::fs::write(&plain, geojson_in(&liberty(), lcc, None)).unwrap();
    let forced = compare(&h, &plain, &["--reference-crs", "EPSG:32118"], "forced");
    assert_identical(&forced);
    // ESRI's .prj WKT of it resolves through PROJ (tests/compare.rs reads it from a Shapefile).
    let crs = Crs::from_prj_wkt(NY_32118_PRJ).unwrap();
    assert!(matches!(crs, Crs::Proj(_)), "{crs:?}");
    let (lon, lat) = crs.to_lonlat(296_238.457_142, 58_026.024_419); // pyproj 3.7
    assert!((lon + 74.0445).abs() < 1e-8 && (lat - 40.6892).abs() < 1e-8);
}

#[test]
fn web_mercator_by_legacy_geojson_crs() {
    let h = Harness::new();
    let path = h.path("merc.geojson");
    std::fs::write(
        &path,
        geojson_in(&liberty(), web_mercator, Some("urn:ogc:def:crs:EPSG::3857")),
    )
    .unwrap();
    let j = compare(&h, &path, &[], "merc");
    assert_identical(&j);
    assert!(j["reference_crs"]
        .as_str()
        .unwrap()
        .starts_with("EPSG:3857 ("));
}

/// An EPSG code, its pure-Rust CRS and three (lon, lat) points in its area, degrees.
type Case = (&'static str, Crs, [(f64, f64); 3]);

#[test]
fn proj_and_pure_rust_agree_below_a_millimetre() {
    // Points over each CRS's area, degrees.
    let cases: [Case; 4] = [
        (
            "EPSG:2263",
            Crs::NyLongIsland2263,
            [(-74.0445, 40.6892), (-73.2, 40.8), (-72.0, 41.1)],
        ),
        (
            "EPSG:2193",
            Crs::Nztm2193,
            [(174.8676, -41.2583), (166.5, -46.0), (178.4, -37.6)],
        ),
        (
            "EPSG:32618",
            Crs::from_epsg(32618).unwrap(),
            [(-74.0445, 40.6892), (-77.9, 10.0), (-72.1, 70.0)],
        ),
        (
            "EPSG:32760",
            Crs::from_epsg(32760).unwrap(),
            [(174.8676, -41.2583), (179.9, -1.0), (176.0, -79.0)],
        ),
    ];
    for (code, rust, points) in cases {
        let proj = ProjCrs::new(code).unwrap();
        let unit_m = rust.unit_m().unwrap();
        assert!((proj.unit_m.unwrap() - unit_m).abs() < 1e-12, "{code}");
        assert!(!proj.geographic);
        assert_eq!(proj.epsg, rust.epsg());
        for (lon, lat) in points {
            let (rx, ry) = rust.from_lonlat(lon, lat);
            let (px, py) = proj.from_lonlat(lon, lat);
            let d_m = (rx - px).hypot(ry - py) * unit_m;
            assert!(d_m < 1e-3, "{code} at {lon},{lat}: {d_m} m");
            let (rlon, rlat) = rust.to_lonlat(rx, ry);
            let (plon, plat) = proj.to_lonlat(rx, ry);
            // 1e-8° is about a millimetre.
            assert!(
                (rlon - plon).abs() < 1e-8 && (rlat - plat).abs() < 1e-8,
                "{code}: {rlon},{rlat} vs {plon},{plat}"
            );
        }
    }
    // The pure-Rust list stays pure Rust in this build.
    assert_eq!(Crs::from_epsg(2263), Ok(Crs::NyLongIsland2263));
}

#[test]
fn any_projected_metre_crs_for_products_geographic_and_feet_refused() {
    let state_plane = Crs::parse_code("EPSG:32118").unwrap();
    assert_eq!(state_plane.epsg(), Some(32118));
    assert_eq!(state_plane.unit_m(), Some(1.0));
    let wkt = state_plane.wkt();
    assert!(
        wkt.starts_with(r#"PROJCS["NAD83 / New York Long Island",GEOGCS["NAD83","#),
        "{wkt}"
    );
    assert!(
        wkt.ends_with(r#"AUTHORITY["EPSG","32118"]]"#) && !wkt.contains('\n'),
        "{wkt}"
    );
    assert!(state_plane.clone().for_products().is_ok());
    let e = Crs::parse_code("EPSG:4269").unwrap().for_products(); // NAD83, degrees
    assert!(e.unwrap_err().to_string().contains("geographic"));
    let e = Crs::parse_code("EPSG:6539").unwrap().for_products(); // NY Long Island (ftUS), 2011
    assert!(e.unwrap_err().to_string().contains("not metres"));
    let e = Crs::parse_code("EPSG:999999").unwrap_err().to_string();
    assert!(e.contains("PROJ"), "{e}");
}

#[test]
fn run_with_crs_writes_rasters_and_laz_in_it() {
    let h = Harness::new();
    let out = h.path("out");
    h.run_scene(
        &repo_root().join("samples/liberty"),
        &out,
        &["--crs", "EPSG:32118"],
    );
    let report = read_json(&out.join("report.json"));
    assert_eq!(report["products"]["crs"], "EPSG:32118");
    assert_eq!(
        report["products"]["crs_name"],
        "NAD83 / New York Long Island"
    );
    assert!(report["products"]["utm_zone"].is_null());
    let stac = read_json(&out.join("stac.json"));
    assert_eq!(stac["properties"]["proj:epsg"], 32118);
    let qgs = std::fs::read_to_string(out.join("atoll.qgs")).unwrap();
    assert!(qgs.contains("<authid>EPSG:32118</authid>"));
    // The island's centroid, projected without PROJ, lies inside every raster.
    let c = liberty().centroid().unwrap();
    let (cx, cy) = NY_LONG_ISLAND.forward(c.x(), c.y());
    let pgw = std::fs::read_to_string(out.join("heightmap.pgw")).unwrap();
    let v: Vec<f64> = pgw.lines().map(|l| l.trim().parse().unwrap()).collect();
    assert!(
        v[4] < cx && v[5] > cy && cx - v[4] < 1000.0 && v[5] - cy < 1000.0,
        "{v:?}"
    );
    for tif in ["heightmap.tif", "footprint.tif", "orthophoto.tif"] {
        let path = out.join(tif);
        let Some(text) = external(
            "gdalinfo",
            &["-json", path.to_str().unwrap()],
            "Debian gdal-bin",
        ) else {
            break;
        };
        let info: serde_json::Value = serde_json::from_str(&text).unwrap();
        let wkt = info["coordinateSystem"]["wkt"].as_str().unwrap();
        assert!(
            wkt.contains("NAD83 / New York Long Island") && wkt.contains("ID[\"EPSG\",32118]]"),
            "{tif}: {wkt}"
        );
        let corners = &info["cornerCoordinates"];
        let (x0, y1) = (
            corners["upperLeft"][0].as_f64().unwrap(),
            corners["upperLeft"][1].as_f64().unwrap(),
        );
        let (x1, y0) = (
            corners["lowerRight"][0].as_f64().unwrap(),
            corners["lowerRight"][1].as_f64().unwrap(),
        );
        assert!(x0 < cx && cx < x1 && y0 < cy && cy < y1, "{tif}: {corners}");
    }
    let Some(info) = common::laspy_info(&out.join("island.laz")) else {
        return;
    };
    assert_eq!(info["crs_is_compound"], true, "{info}");
    assert_eq!(info["crs_horizontal_epsg"], 32118, "{info}");
    let (mins, maxs) = (&info["mins"], &info["maxs"]);
    let inside = |i: usize, v: f64| mins[i].as_f64().unwrap() < v && v < maxs[i].as_f64().unwrap();
    assert!(inside(0, cx) && inside(1, cy), "{info}");
}
