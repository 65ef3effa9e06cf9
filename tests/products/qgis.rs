//! `atoll.qgs` and the styles as a QGIS user meets them: opened with PyQGIS
//! (`tests/check_qgis.py`), the layer panel (order, groups, check boxes), opacities, the
//! orthophoto's stretch, the metadata, the print layout's items, and the map as it opens
//! rendered and looked at; and the one height range that `heightmap.qml`, `atoll.qgs`,
//! `report.html`, `heightmap.png`, `report.json` and `stac.json` share.

use super::clean_run;
use crate::common::{self, external, read_json, repo_root, Harness};
use serde_json::Value;

/// A Python that imports PyQGIS: Debian's `/usr/bin/python3` (python3-qgis), else `python3`.
fn qgis_python() -> &'static str {
    ["/usr/bin/python3", "python3"]
        .into_iter()
        .find(|py| {
            std::process::Command::new(py)
                .args(["-c", "import qgis.core"])
                .env("QT_QPA_PLATFORM", "offscreen")
                .output()
                .is_ok_and(|o| o.status.success())
        })
        .unwrap_or("/usr/bin/python3")
}

/// The number in `text` right after `key="`.
fn attr(text: &str, key: &str) -> f64 {
    let start = text
        .find(&format!("{key}=\""))
        .unwrap_or_else(|| panic!("{key}"))
        + key.len()
        + 2;
    let end = start + text[start..].find('"').unwrap();
    text[start..end].parse().unwrap()
}

#[test]
fn pyqgis_opens_the_project_on_the_orthophoto_and_coastline() {
    let (_, out) = clean_run();
    let script = repo_root().join("tests/check_qgis.py");
    // A copy elsewhere: the project's paths are relative, so it opens wherever it is moved.
    let h = Harness::new();
    let moved = h.path("moved");
    std::fs::create_dir_all(&moved).unwrap();
    for f in common::files_below(out) {
        std::fs::copy(out.join(&f), moved.join(&f)).unwrap();
    }
    let (png, layout_png) = (h.path("project.png"), h.path("layout.png"));
    let Some(text) = external(
        qgis_python(),
        &[
            script.to_str().unwrap(),
            moved.join("atoll.qgs").to_str().unwrap(),
            png.to_str().unwrap(),
            layout_png.to_str().unwrap(),
        ],
        "Debian python3-qgis",
    ) else {
        return;
    };
    let info: Value = serde_json::from_str(text.lines().last().unwrap()).unwrap();
    eprintln!("PyQGIS: {info}");
    assert_eq!(info["read"], true);
    assert_eq!(info["project_crs"], "EPSG:32618");
    assert_eq!(info["absolute_paths"], false);
    let layers = info["layers"].as_object().unwrap();
    let mut ids: Vec<&str> = layers.keys().map(String::as_str).collect();
    ids.sort_unstable();
    assert_eq!(
        ids,
        ["coastline", "footprint", "heightmap", "orthophoto"].map(|n| format!("{n}_atoll_layer"))
    );
    let report = read_json(&out.join("report.json"));
    let range = &report["products"]["height_display_range_m"];
    let (lo, hi) = (range[0].as_f64().unwrap(), range[1].as_f64().unwrap());
    for (id, l) in layers {
        assert_eq!(l["valid"], true, "{l}");
        assert!(
            l["source"]
                .as_str()
                .unwrap()
                .starts_with(moved.to_str().unwrap()),
            "relative path resolved beside the project: {l}"
        );
        let (crs, renderer, opacity) = match id.trim_end_matches("_atoll_layer") {
            "coastline" => ("EPSG:4326", "singleSymbol", 1.0),
            "footprint" => ("EPSG:32618", "paletted", 0.35),
            "heightmap" => ("EPSG:32618", "singlebandpseudocolor", 0.5),
            _ => ("EPSG:32618", "multibandcolor", 1.0),
        };
        assert_eq!(l["crs"], crs, "{l}");
        assert_eq!(l["renderer"], renderer, "{l}");
        assert!(
            (l["opacity"].as_f64().unwrap() - opacity).abs() < 1e-9,
            "{l}"
        );
        // Metadata: what it is, its units or datum, and where it comes from.
        let abs = l["abstract"].as_str().unwrap();
        assert!(abs.contains("Source: atoll"), "{id}: {abs}");
        assert!(
            abs.contains("EPSG:") || abs.contains("CRS84"),
            "{id}: {abs}"
        );
    }
    let heights = &layers["heightmap_atoll_layer"];
    assert!(heights["abstract"].as_str().unwrap().contains("metres"));
    assert!(heights["abstract"].as_str().unwrap().contains("EGM96"));
    // The legend names the ramp's range, and the ramp is viridis over it.
    assert_eq!(
        heights["name"].as_str().unwrap(),
        format!("height above mean sea level (m), {lo:.2}-{hi:.2}")
    );
    assert!(
        (heights["min"].as_f64().unwrap() - lo).abs() < 1e-6,
        "{heights}"
    );
    assert!(
        (heights["max"].as_f64().unwrap() - hi).abs() < 1e-6,
        "{heights}"
    );
    let ramp = heights["ramp"].as_array().unwrap();
    assert_eq!(ramp.first().unwrap(), &serde_json::json!([68, 1, 84]));
    assert_eq!(ramp.last().unwrap(), &serde_json::json!([253, 231, 37]));
    // The orthophoto is stretched band by band to values it holds (a dark picture's maximum is
    // well under 255), alpha from band 4.
    let ortho = &layers["orthophoto_atoll_layer"];
    assert_eq!(ortho["alpha_band"], 4);
    for band in ortho["stretch"].as_array().unwrap() {
        let (min, max) = (band["min"].as_f64().unwrap(), band["max"].as_f64().unwrap());
        assert!(min < max && max <= 255.0 && min >= 0.0, "{band}");
        assert_eq!(band["algorithm"], 1, "StretchToMinimumMaximum: {band}");
    }
    // The layer panel, top to bottom: the coastline in "Island", then "Rasters": height map
    // (off, half transparent when ticked), orthophoto, footprint (off).
    assert_eq!(info["groups"], serde_json::json!(["Island", "Rasters"]));
    let tree: Vec<(String, String, bool)> = info["tree"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| {
            (
                n["id"]
                    .as_str()
                    .unwrap()
                    .trim_end_matches("_atoll_layer")
                    .to_string(),
                n["group"].as_str().unwrap().to_string(),
                n["checked"].as_bool().unwrap(),
            )
        })
        .collect();
    let expect = [
        ("coastline", "Island", true),
        ("heightmap", "Rasters", false),
        ("orthophoto", "Rasters", true),
        ("footprint", "Rasters", false),
    ]
    .map(|(a, b, c)| (a.to_string(), b.to_string(), c));
    assert_eq!(tree, expect);
    // Dragged in alone, each layer takes the .qml beside it.
    assert_eq!(
        info["standalone"],
        serde_json::json!({
            "heightmap.tif": "singlebandpseudocolor",
            "orthophoto.tif": "multibandcolor",
            "footprint.tif": "paletted",
            "coastline.geojson": "singleSymbol",
        })
    );
    // What the user sees: the island drawn, not dark, and the orthophoto's picture (the map
    // follows the orthophoto's light and dark, and is near the orthophoto drawn alone, far from
    // the height ramp).
    let r = &info["render"];
    let f = |k: &str| r[k].as_f64().unwrap_or_else(|| panic!("{k}: {r}"));
    assert!(
        f("drawn_fraction") > 0.2,
        "the rendered map shows the island: {r}"
    );
    assert!(f("island_mean_luma") > 80.0, "the island is not dark: {r}");
    assert!(f("island_dark_fraction") < 0.2, "{r}");
    assert!(f("luma_correlation_with_ortho") > 0.5, "{r}");
    assert!(
        f("distance_to_ortho") * 4.0 < f("distance_to_heights"),
        "{r}"
    );
    assert!(png.metadata().unwrap().len() > 1000);
    // The print layout: one page, the map, a legend, a scale bar and a north arrow, all tied
    // to the map; exported, it draws something.
    let layout = &info["layout"];
    assert_eq!(layout["pages"], 1, "{layout}");
    let items = &layout["items"];
    for item in ["legend", "scalebar", "north_arrow"] {
        assert_eq!(items[item]["linked"], true, "{item}: {layout}");
    }
    assert_eq!(items["map"]["layers_follow_project"], true, "{layout}");
    assert_eq!(items["legend"]["auto_update"], true, "{layout}");
    assert!(items["scalebar"]["units_per_segment"].as_f64().unwrap() > 0.0);
    assert_eq!(layout["exported"], true, "{layout}");
    assert!(
        layout["non_white_fraction"].as_f64().unwrap() > 0.1,
        "{layout}"
    );
}

#[test]
fn one_height_range_in_the_style_the_report_the_legend_and_stac() {
    let (_, out) = clean_run();
    let report = read_json(&out.join("report.json"));
    let range = &report["products"]["height_display_range_m"];
    let (lo, hi) = (range[0].as_f64().unwrap(), range[1].as_f64().unwrap());
    assert!(lo < hi, "{range}");
    let stac = read_json(&out.join("stac.json"));
    assert_eq!(&stac["properties"]["atoll:height_display_range_m"], range);
    let qml = std::fs::read_to_string(out.join("heightmap.qml")).unwrap();
    assert_eq!(attr(&qml, "classificationMin"), lo);
    assert_eq!(attr(&qml, "classificationMax"), hi);
    assert_eq!(attr(&qml, "minimumValue"), lo);
    assert_eq!(attr(&qml, "maximumValue"), hi);
    let qgs = std::fs::read_to_string(out.join("atoll.qgs")).unwrap();
    assert_eq!(attr(&qgs, "classificationMin"), lo);
    assert_eq!(attr(&qgs, "classificationMax"), hi);
    // report.html's colour bar: viridis, the same legend text and end ticks.
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let legend = format!("height above mean sea level (m), {lo:.2}-{hi:.2}");
    assert!(html.contains(&legend), "{legend}");
    assert!(html.contains(&format!(">{lo:.2} m</text>")), "{lo:.2}");
    assert!(html.contains(&format!(">{hi:.2} m</text>")), "{hi:.2}");
    assert!(html.contains("stop-color=\"#440154\"") && html.contains("stop-color=\"#fde725\""));
    assert!(qgs.contains(&format!("<layername>{legend}</layername>")));
    // heightmap.png: viridis at the range's ends, transparent outside the island.
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(out.join("heightmap.png")).unwrap(),
    ));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let frame = reader.next_frame(&mut buf).unwrap();
    assert_eq!(frame.color_type, png::ColorType::Rgba);
    let opaque: Vec<[u8; 3]> = buf[..frame.buffer_size()]
        .chunks_exact(4)
        .filter(|p| p[3] == 255)
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    assert!(!opaque.is_empty());
    let (low, high) = (
        atoll::io::height_ramp::viridis(0.0),
        atoll::io::height_ramp::viridis(1.0),
    );
    // 2 % of the cells are at or below lo, 2 % at or above hi: both ends are drawn.
    assert!(opaque.contains(&low) && opaque.contains(&high));
    let ramp: Vec<[u8; 3]> = (0..=512)
        .map(|i| atoll::io::height_ramp::viridis(f64::from(i) / 512.0))
        .collect();
    let near = |a: &[u8; 3], b: &[u8; 3]| (0..3).all(|k| a[k].abs_diff(b[k]) <= 2);
    let on_ramp = opaque
        .iter()
        .filter(|c| ramp.iter().any(|r| near(r, c)))
        .count();
    assert!(
        on_ramp * 10 >= opaque.len() * 9,
        "{on_ramp} of {} on the ramp",
        opaque.len()
    );
}
