//! `stac.json` read back: a STAC 1.0.0 Item whose every asset is a file of the folder, with its
//! checksum, CRS and (rasters) bands, and a `self` link; checked field by field without network
//! (no schema is fetched).

use super::{clean_run, gdal};
use crate::common::{self, external, read_json};
use serde_json::Value;
use std::path::Path;

#[test]
fn stac_item_lists_every_file_with_its_checksum() {
    let (_, out) = clean_run();
    let report = read_json(&out.join("report.json"));

    // stac.json: STAC 1.0.0 with the projection extension; every product is an asset whose
    // checksum is the SHA2-256 multihash of the file.
    let stac = read_json(&out.join("stac.json"));
    assert_eq!(stac["stac_version"], "1.0.0");
    assert_eq!(stac["type"], "Feature");
    assert!(stac["stac_extensions"]
        .as_array()
        .unwrap()
        .iter()
        .any(|e| e.as_str().unwrap().contains("/projection/")));
    assert_eq!(stac["properties"]["proj:epsg"], 32618);
    assert!(stac["properties"]["datetime"]
        .as_str()
        .unwrap()
        .ends_with('Z'));
    let assets = stac["assets"].as_object().unwrap();
    let mut described: Vec<String> = assets
        .values()
        .map(|a| {
            a["href"]
                .as_str()
                .unwrap()
                .trim_start_matches("./")
                .to_string()
        })
        .collect();
    described.sort();
    let mut files: Vec<String> = common::files_below(out)
        .into_iter()
        .filter(|f| f != "stac.json")
        .collect();
    files.sort();
    assert_eq!(
        described, files,
        "every file but stac.json itself is an asset"
    );
    for a in assets.values() {
        let file = out.join(a["href"].as_str().unwrap().trim_start_matches("./"));
        let bytes = std::fs::read(&file).unwrap();
        let want = format!("1220{}", hex_sha256(&bytes));
        assert_eq!(a["file:checksum"], want.as_str(), "{}", file.display());
        assert_eq!(a["file:size"], bytes.len());
        assert!(a["type"].as_str().is_some_and(|t| !t.is_empty()));
        assert!(!a["roles"].as_array().unwrap().is_empty());
    }
    assert_eq!(assets["heightmap"]["proj:epsg"], 32618);
    assert_eq!(assets["coastline"]["proj:epsg"], 4326);
    let rows = report["products"]["rows"].as_u64().unwrap();
    assert_eq!(assets["heightmap"]["proj:shape"][0], rows);
    // An independent checksum where sha256sum is installed.
    let laz = out.join("island.laz");
    if let Some(text) = external("sha256sum", &[laz.to_str().unwrap()], "GNU coreutils") {
        let digest = text.split_whitespace().next().unwrap();
        assert_eq!(
            assets["points"]["file:checksum"],
            format!("1220{digest}").as_str()
        );
    }
}

fn hex_sha256(bytes: &[u8]) -> String {
    atoll::io::stac::sha256(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// An RFC 3339 UTC time as `stac.json` writes it, `YYYY-MM-DDTHH:MM:SSZ`.
fn is_rfc3339_utc(t: &str) -> bool {
    let b = t.as_bytes();
    b.len() == 20
        && b.iter().enumerate().all(|(i, c)| match i {
            4 | 7 => *c == b'-',
            10 => *c == b'T',
            13 | 16 => *c == b':',
            19 => *c == b'Z',
            _ => c.is_ascii_digit(),
        })
}

/// The checks of a STAC 1.0.0 Item that need no schema: the required fields and their types,
/// links with `rel` and `href`, assets whose hrefs are files in `dir`, and every extension whose
/// fields are used listed in `stac_extensions`. Returns the problems found.
fn item_problems(stac: &Value, dir: &Path) -> Vec<String> {
    let mut problems = Vec::new();
    let mut check = |ok: bool, what: &str| {
        if !ok {
            problems.push(what.to_string());
        }
    };
    check(stac["type"] == "Feature", "type is Feature");
    check(stac["stac_version"] == "1.0.0", "stac_version is 1.0.0");
    check(
        stac["id"].as_str().is_some_and(|id| !id.is_empty()),
        "id is a non-empty string",
    );
    let geometry_ok =
        stac["geometry"]["type"].is_string() && stac["geometry"]["coordinates"].is_array();
    check(geometry_ok, "geometry is a GeoJSON geometry");
    let bbox: Vec<f64> = stac["bbox"]
        .as_array()
        .map(|b| b.iter().filter_map(Value::as_f64).collect())
        .unwrap_or_default();
    check(
        bbox.len() == 4
            && (-180.0..=180.0).contains(&bbox[0])
            && (-90.0..=90.0).contains(&bbox[1])
            && bbox[0] < bbox[2]
            && bbox[1] < bbox[3],
        "bbox is [west, south, east, north] in degrees",
    );
    if bbox.len() == 4 {
        let mut inside = true;
        let mut stack = vec![&stac["geometry"]["coordinates"]];
        while let Some(v) = stack.pop() {
            match v.as_array() {
                Some(a) if a.first().is_some_and(Value::is_number) => {
                    let (x, y) = (a[0].as_f64().unwrap(), a[1].as_f64().unwrap());
                    inside &= bbox[0] <= x && x <= bbox[2] && bbox[1] <= y && y <= bbox[3];
                }
                Some(a) => stack.extend(a),
                None => inside = false,
            }
        }
        check(inside, "the geometry lies in the bbox");
    }
    let p = &stac["properties"];
    let datetime = p["datetime"].as_str().is_some_and(is_rfc3339_utc)
        || (p["datetime"].is_null()
            && p["start_datetime"].as_str().is_some_and(is_rfc3339_utc)
            && p["end_datetime"].as_str().is_some_and(is_rfc3339_utc));
    check(
        datetime,
        "properties.datetime (or start and end) is RFC 3339",
    );
    let links = stac["links"].as_array();
    check(links.is_some(), "links is an array");
    for l in links.into_iter().flatten() {
        check(
            l["rel"].as_str().is_some_and(|r| !r.is_empty())
                && l["href"].as_str().is_some_and(|h| !h.is_empty()),
            &format!("link {l} has rel and href"),
        );
    }
    let assets = stac["assets"].as_object();
    check(
        assets.is_some_and(|a| !a.is_empty()),
        "assets is a non-empty object",
    );
    for (key, a) in assets.into_iter().flatten() {
        let href = a["href"].as_str().unwrap_or_default();
        let relative = href.starts_with("./") && !href.contains("..");
        check(relative, &format!("asset {key}: href {href:?} is relative"));
        check(
            dir.join(href.trim_start_matches("./")).is_file(),
            &format!("asset {key}: {href} is a file beside stac.json"),
        );
    }
    // Every prefix used (`proj:`, `file:`, `raster:`) names an extension listed.
    let extensions: Vec<&str> = stac["stac_extensions"]
        .as_array()
        .map(|e| e.iter().filter_map(Value::as_str).collect())
        .unwrap_or_default();
    let mut used = std::collections::BTreeSet::new();
    let objects = std::iter::once(p).chain(assets.into_iter().flatten().map(|(_, a)| a));
    for o in objects {
        for k in o.as_object().into_iter().flatten().map(|(k, _)| k) {
            if let Some((prefix, _)) = k.split_once(':') {
                used.insert(prefix.to_string());
            }
        }
    }
    for prefix in used.iter().filter(|p| *p != "atoll") {
        // The projection extension's fields are `proj:`.
        let name = if prefix == "proj" {
            "projection"
        } else {
            prefix
        };
        check(
            extensions
                .iter()
                .any(|e| e.starts_with(&format!("https://stac-extensions.github.io/{name}/v"))),
            &format!("the {prefix} extension is listed in stac_extensions"),
        );
    }
    problems
}

#[test]
fn stac_item_is_a_valid_item_with_bands_and_a_self_link() {
    let (_, out) = clean_run();
    let stac = read_json(&out.join("stac.json"));
    let problems = item_problems(&stac, out);
    assert!(problems.is_empty(), "{problems:#?}");
    // The checks can fail: an item missing a field, an asset off the folder, an unlisted prefix.
    let mut broken = stac.clone();
    broken["links"] = Value::Null;
    broken["assets"]["heightmap"]["href"] = "/elsewhere/heightmap.tif".into();
    broken["stac_extensions"] = serde_json::json!([]);
    broken["properties"]["datetime"] = "yesterday".into();
    assert_eq!(
        item_problems(&broken, out).len(),
        7,
        "{:#?}",
        item_problems(&broken, out)
    );

    let extensions = stac["stac_extensions"].as_array().unwrap();
    assert!(
        extensions.contains(&"https://stac-extensions.github.io/raster/v1.1.0/schema.json".into())
    );
    // A lone run's item links to itself, relatively; no catalog holds it.
    let links = stac["links"].as_array().unwrap();
    let rels: Vec<&str> = links.iter().map(|l| l["rel"].as_str().unwrap()).collect();
    assert_eq!(rels, ["self"], "{links:?}");
    assert_eq!(links[0]["href"], "./stac.json");
    assert_eq!(links[0]["type"], "application/geo+json");

    // Heights: one float32 band in metres, NaN as nodata; the bands as GDAL reads the files.
    let bands = &stac["assets"]["heightmap"]["raster:bands"];
    assert_eq!(
        bands,
        &serde_json::json!([{ "data_type": "float32", "nodata": "nan", "unit": "m" }])
    );
    for (key, a) in stac["assets"].as_object().unwrap() {
        let href = a["href"].as_str().unwrap().trim_start_matches("./");
        let is_tiff = href.ends_with(".tif");
        assert_eq!(
            a.get("raster:bands").is_some(),
            is_tiff,
            "{key}: bands only for GeoTIFFs"
        );
        if !is_tiff {
            continue;
        }
        let path = out.join(href);
        let Some(text) = gdal("gdalinfo", &["-json", path.to_str().unwrap()]) else {
            return;
        };
        let info: Value = serde_json::from_str(&text).unwrap();
        let theirs = info["bands"].as_array().unwrap();
        let ours = a["raster:bands"].as_array().unwrap();
        assert_eq!(ours.len(), theirs.len(), "{key}: band count");
        for (o, t) in ours.iter().zip(theirs) {
            // GDAL's Byte is STAC's uint8; the other names are the same in lower case.
            let gdal_type = match t["type"].as_str().unwrap() {
                "Byte" => "uint8".to_string(),
                other => other.to_ascii_lowercase(),
            };
            assert_eq!(o["data_type"], gdal_type.as_str(), "{key}");
            let nodata = match &t["noDataValue"] {
                Value::String(s) if s == "NaN" => Value::from("nan"),
                other => other.clone(),
            };
            assert_eq!(
                o.get("nodata").cloned().unwrap_or(Value::Null),
                nodata,
                "{key}"
            );
            let unit = t.get("unit").cloned().unwrap_or(Value::Null);
            assert_eq!(o.get("unit").cloned().unwrap_or(Value::Null), unit, "{key}");
        }
    }
}

/// `stac.json` read by stac-pydantic (the STAC Item model of the stac-utils project: core
/// fields, GeoJSON geometry, bbox, datetime, assets, links), as a STAC tool of the user's would
/// read it; and the same item with its datetime removed refused, so that the check can fail.
#[test]
fn stac_item_validates_with_stac_pydantic() {
    let (_, out) = clean_run();
    let item = out.join("stac.json");
    let script = "import json, sys\n\
                  from stac_pydantic import Item\n\
                  d = json.load(open(sys.argv[1]))\n\
                  Item.model_validate(d)\n\
                  del d['properties']['datetime']\n\
                  try:\n    Item.model_validate(d)\n    print('broken item accepted')\n\
                  except Exception:\n    print('valid')\n";
    if let Some(text) = external(
        "python3",
        &["-c", script, item.to_str().unwrap()],
        "PyPI stac-pydantic",
    ) {
        assert_eq!(text.trim(), "valid");
    }
}
