//! The sea level from the footage's own datum: the facts of a real GES export (shared/formats.md)
//! read as atoll reads tracking altitudes, and `--sea-level` end to end on the shipped sample.

mod common;

use atoll::method::geodesy::{Geodetic, LocalFrame};
use atoll::method::georef::{
    decide_sea_level, HeightDatum, SeaLevelConfig, SeaLevelSource, VerticalError,
};
use common::{read_json, repo_root, Harness};

/// The numbers of the sentence of `shared/formats.md` that follows `after`, up to `until`.
fn numbers_after(text: &str, after: &str, until: &str) -> Vec<f64> {
    let flat = text.split_whitespace().collect::<Vec<_>>().join(" ");
    let start = flat
        .find(after)
        .unwrap_or_else(|| panic!("formats.md: no {after:?}"))
        + after.len();
    let rest = &flat[start..];
    let end = rest.find(until).unwrap_or(rest.len());
    rest[..end]
        .split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == '+'))
        .filter_map(|t| t.trim_end_matches('.').parse::<f64>().ok())
        .collect()
}

#[test]
fn fiumicino_ground_points_stand_just_above_the_ges_datum() {
    // The project's shared/formats.md beside the checkout (as CI lays it), else the copy of its
    // paragraph in tests/.
    let shared = repo_root().join("../shared/formats.md");
    let path = if shared.is_file() {
        shared
    } else {
        eprintln!("note: no shared/ beside the checkout; reading tests/fiumicino_facts.md");
        repo_root().join("tests/fiumicino_facts.md")
    };
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let altitudes = numbers_after(&text, "exported at altitudes", "m (");
    assert_eq!(altitudes.len(), 7, "{altitudes:?}");
    let undulation = numbers_after(&text, "undulation there", "m;")[0];
    assert!((undulation - 48.2).abs() < 1e-9, "{undulation}");

    // atoll reads the altitudes as heights over its frame's level surface of height 0, which is
    // the GES datum: the ground points on Fiumicino's coast stand 1-2 m above the sea level it
    // uses by default, as ground by the shore does.
    let frame = LocalFrame::new(Geodetic {
        latitude_deg: 41.77,
        longitude_deg: 12.23,
        height_m: 0.0,
    });
    let observed_ok = HeightDatum {
        offset_m: 0.3,
        points: 10_000,
        sector_sd_m: 0.5,
    };
    let err = VerticalError {
        scale_rel_sd: 2e-4,
        rmse_m: 0.5,
        camera_distance_m: 900.0,
    };
    let sea = decide_sea_level(&observed_ok, &err, &SeaLevelConfig::default());
    assert_eq!(sea.used, SeaLevelSource::Ges);
    assert!(sea.agrees && sea.warning.is_none());
    for (k, a) in altitudes.iter().enumerate() {
        let (x, y) = (300.0 * k as f64, -150.0 * k as f64);
        let z = frame.enu_z_at_height(x, y, *a);
        let above_sea = z - sea.z_at(&frame, x, y);
        assert!((above_sea - a).abs() < 1e-6 && (0.5..3.0).contains(&above_sea));
        // Read as ellipsoidal heights, the same points would lie 46-47 m under the sea.
        assert!(a - undulation < -45.0);
    }

    // Had the export been ellipsoidal, the reconstruction's water would lie at the geoid, 48.2 m
    // above altitude 0: far beyond the reconstruction's vertical error, and said so.
    let ellipsoidal = HeightDatum {
        offset_m: undulation,
        ..observed_ok
    };
    let sea = decide_sea_level(&ellipsoidal, &err, &SeaLevelConfig::default());
    assert!(!sea.agrees);
    assert_eq!(sea.difference_m, Some(undulation));
    assert!(sea.warning.unwrap().contains("ellipsoid"));
}

fn sea_record(h: &Harness, extra: &[&str]) -> serde_json::Value {
    run_report(h, &repo_root().join("samples/liberty"), extra)
}

#[test]
fn the_report_holds_both_sea_levels_and_which_was_used() {
    let h = Harness::new();
    let ges = sea_record(&h, &[]);
    let s = &ges["sea_level"];
    assert_eq!(s["used"], "ges");
    assert_eq!(s["height_m"].as_f64(), Some(0.0));
    let observed = s["observed_m"].as_f64().unwrap();
    assert!(observed.abs() < 2.0, "{s}");
    assert_eq!(s["difference_m"].as_f64(), Some(observed));
    assert_eq!(s["agrees"], true);
    assert_eq!(
        ges["products"]["height_datum"],
        "height above mean sea level (Google Earth Studio altitude datum, EGM96 per Google)"
    );
    // The sea-level part of the interval is the datum's own 0.1 m, not the cloud's spread.
    let per_m = ges["coastline"]["shore"]["area_per_height_m2_per_m"]
        .as_f64()
        .unwrap();
    let rel = ges["shore_interval"]["sea_level_rel_sd"].as_f64().unwrap();
    assert!((rel - 0.1 * per_m / ges["area_m2"].as_f64().unwrap()).abs() < 1e-9);

    let obs = sea_record(&h, &["--sea-level", "observed"]);
    assert_eq!(obs["sea_level"]["used"], "observed");
    assert_eq!(obs["sea_level"]["height_m"].as_f64(), Some(observed));

    // A water level 0.5 m up: the probes rise, so the sea-side views see more land (the area
    // grows by about area_per_height × 0.5 m).
    let tide = sea_record(&h, &["--sea-level", "0.5"]);
    assert_eq!(tide["sea_level"]["used"], "fixed");
    assert_eq!(tide["sea_level"]["height_m"].as_f64(), Some(0.5));
    let grown = tide["area_m2"].as_f64().unwrap() - ges["area_m2"].as_f64().unwrap();
    assert!(
        grown > 0.25 * per_m && grown < 1.0 * per_m,
        "{grown} m² for 0.5 m at {per_m} m² per m"
    );

    let bad = h.atoll(["run", "nowhere", "--out", "o", "--sea-level", "high"]);
    assert_eq!(bad.code(), 2);
    assert!(bad.stderr().contains("--sea-level"), "{}", bad.stderr());
}

/// A realistic Liberty scene at the tests' size with `extra` synth options.
fn realistic_scene(name: &str, extra: &[&str]) -> std::path::PathBuf {
    let mut args = vec![
        "--frames",
        "48",
        "--size",
        "960x540",
        "--seed",
        "7",
        "--profile",
        "realistic",
    ];
    args.extend(extra);
    common::liberty_scene(name, &args)
}

fn run_report(h: &Harness, scene: &std::path::Path, extra: &[&str]) -> serde_json::Value {
    let out = h.path("out");
    let mut args = vec![
        "run".to_string(),
        scene.display().to_string(),
        "--out".into(),
        out.display().to_string(),
        "--force".into(),
        "-q".into(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    h.atoll(&args).success();
    read_json(&out.join("report.json"))
}

fn area_error(report: &serde_json::Value, scene: &std::path::Path) -> f64 {
    let truth = read_json(&scene.join("truth.json"));
    let t = truth["areas"]["outline_geodesic_area_m2"].as_f64().unwrap();
    report["area_m2"].as_f64().unwrap() / t - 1.0
}

#[test]
fn a_reconstruction_whose_sea_is_metres_off_leaves_the_headline_alone() {
    // A wide orbit (2.5 km) whose reconstructed depths are 0.5 % too long: the observed sea
    // comes out about 6 m low. The probes on the GES datum do not follow it (the observed sea's
    // probes put the shore metres inland: -12 % before the datum).
    let scene = realistic_scene(
        "datum-depth-bias",
        &[
            "--radius",
            "2000",
            "--altitude",
            "1500",
            "--depth-bias",
            "0.005",
        ],
    );
    let h = Harness::new();
    let r = run_report(&h, &scene, &[]);
    let s = &r["sea_level"];
    assert_eq!(s["used"], "ges");
    let observed = s["observed_m"].as_f64().unwrap();
    assert!(observed < -4.0, "{s}");
    let err = area_error(&r, &scene);
    assert!(err.abs() < 0.025, "datum: {:+.2} %", 100.0 * err);
    let obs = run_report(&h, &scene, &["--sea-level", "observed"]);
    let err_obs = area_error(&obs, &scene);
    assert!(err_obs < -0.05, "observed sea: {:+.2} %", 100.0 * err_obs);
}

#[test]
fn a_neighbour_in_view_and_in_the_masks_is_set_apart() {
    // A second island 300 m of water east, island in the masks and in the cloud (before: +86 %).
    let scene = realistic_scene("datum-neighbour", &["--neighbour-distance", "300"]);
    let h = Harness::new();
    let r = run_report(&h, &scene, &[]);
    let err = area_error(&r, &scene);
    assert!(err.abs() < 0.015, "{:+.2} %", 100.0 * err);
    let n = r["neighbours"].as_array().unwrap();
    let big = &n[0];
    assert!(
        (big["distance_m"].as_f64().unwrap() - 300.0).abs() < 30.0,
        "{big}"
    );
    assert!(big["centre_enu_m"][0].as_f64().unwrap() > 500.0, "{big}");
    assert!(big["area_m2"].as_f64().unwrap() > 10_000.0, "{big}");
    let orbit = r["orbit_centre_enu_m"].as_array().unwrap();
    assert!(orbit[0].as_f64().unwrap().hypot(orbit[1].as_f64().unwrap()) < 20.0);
    // The coastline products hold the island alone: its GeoJSON has one polygon.
    let gj = read_json(&h.path("out/coastline.geojson"));
    let kinds: Vec<&str> = gj["features"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|f| f["geometry"]["type"].as_str())
        .collect();
    assert!(
        !kinds.is_empty()
            && kinds
                .iter()
                .all(|k| *k == "Polygon" || *k == "MultiPolygon")
    );
    // Kept on request: the neighbour's land is measured too.
    let all = run_report(&h, &scene, &["--include-neighbours"]);
    assert!(area_error(&all, &scene) > 0.3);
    assert!(all["neighbours"].as_array().unwrap().is_empty());
}

#[test]
fn the_mainland_edge_in_the_masks_is_never_measured() {
    // Land beyond a straight coast 600 m north, across the top of half the frames (before:
    // +303 %).
    let scene = realistic_scene("datum-mainland", &["--mainland-distance", "600"]);
    let h = Harness::new();
    let r = run_report(&h, &scene, &[]);
    let err = area_error(&r, &scene);
    assert!(err.abs() < 0.015, "{:+.2} %", 100.0 * err);
    let n = r["neighbours"].as_array().unwrap();
    assert!(
        n.iter().any(|n| n["border_share"].as_f64().unwrap() > 0.5
            && n["centre_enu_m"][1].as_f64().unwrap() > 400.0),
        "{n:?}"
    );
}
