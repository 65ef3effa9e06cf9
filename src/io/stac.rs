//! STAC Item (`stac.json`, STAC 1.0.0) describing a run's products: the island's footprint in
//! lon/lat, and one asset per file with its media type, roles, CRS (projection extension
//! `proj:epsg`, plus `proj:shape` and `proj:transform` for the rasters) and size and checksum
//! (file extension: `file:size` in bytes, `file:checksum` as a SHA2-256 multihash, hex: "1220"
//! then the 64 hex digits of the digest, `sha256sum` prints the same digest).
//!
//! Raster assets describe their bands (raster extension `raster:bands`: data type, nodata,
//! unit). The item links to itself (`self`, `./stac.json`, relative: the folder can be moved);
//! a lone run's item has no `root` or `parent`, no catalog holding it.
//!
//! `datetime` is when the products were made: Google Earth Studio exports carry no capture date
//! of the imagery.

use serde_json::{json, Map, Value};
use sha2::{Digest, Sha256};
use std::io::Write;

/// STAC projection extension schema.
pub const PROJECTION_EXTENSION: &str =
    "https://stac-extensions.github.io/projection/v1.1.0/schema.json";
/// STAC file extension schema.
pub const FILE_EXTENSION: &str = "https://stac-extensions.github.io/file/v2.1.0/schema.json";
/// STAC raster extension schema (`raster:bands`).
pub const RASTER_EXTENSION: &str = "https://stac-extensions.github.io/raster/v1.1.0/schema.json";

/// One band of a raster asset, as the raster extension's `raster:bands` describes it.
#[derive(Debug, Clone, PartialEq)]
pub struct RasterBand {
    /// The sample type the file stores: "float32", "uint8".
    pub data_type: String,
    /// The value meaning no data, if any (NaN is written "nan").
    pub nodata: Option<f64>,
    /// The unit of the values ("m" for heights in metres), if any.
    pub unit: Option<String>,
}

/// A link of the item (`rel` and a relative `href`).
#[derive(Debug, Clone, PartialEq)]
pub struct StacLink {
    /// The relation: "self", "root", "parent".
    pub rel: String,
    /// Where it points, relative to `stac.json` (e.g. "./stac.json").
    pub href: String,
    /// IANA media type of the target.
    pub media_type: String,
}

/// One file of the item.
#[derive(Debug, Clone, PartialEq)]
pub struct StacAsset {
    /// Asset key (e.g. "heightmap").
    pub key: String,
    /// File name beside `stac.json` (its href, relative).
    pub file: String,
    /// Human title.
    pub title: String,
    /// IANA media type, e.g. "image/tiff; application=geotiff; profile=cloud-optimized".
    pub media_type: String,
    /// STAC roles ("data", "overview", "metadata", "visual").
    pub roles: Vec<String>,
    /// EPSG code of the file's CRS; `None` for files without one (a local frame, a web page).
    pub epsg: Option<u32>,
    /// For rasters: rows, columns and the GDAL geotransform as STAC's 6-term `proj:transform`
    /// `[a, b, c, d, e, f]` (x = a·col + b·row + c, y = d·col + e·row + f, metres).
    pub raster: Option<([usize; 2], [f64; 6])>,
    /// For rasters: each band's data type, nodata and unit (`raster:bands`); empty otherwise.
    pub bands: Vec<RasterBand>,
    /// File length, bytes.
    pub size: u64,
    /// SHA2-256 digest of the file.
    pub sha256: [u8; 32],
}

/// The SHA2-256 digest of `bytes`.
///
/// ```
/// let d = atoll::io::stac::sha256(b"abc");
/// assert_eq!(d[..4], [0xba, 0x78, 0x16, 0xbf]);
/// ```
pub fn sha256(bytes: &[u8]) -> [u8; 32] {
    Sha256::digest(bytes).into()
}

/// `file:checksum` of a SHA2-256 digest: multihash code 0x12, length 0x20, digest, in hex.
///
/// ```
/// let m = atoll::io::stac::multihash_hex(&atoll::io::stac::sha256(b""));
/// assert_eq!(m, "1220e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
/// ```
pub fn multihash_hex(digest: &[u8; 32]) -> String {
    let mut s = String::from("1220");
    for b in digest {
        s.push_str(&format!("{b:02x}"));
    }
    s
}

/// The item as a whole.
#[derive(Debug, Clone, PartialEq)]
pub struct StacItem {
    /// Item id (the island's name, made safe for a file or URL).
    pub id: String,
    /// Human title.
    pub title: String,
    /// RFC 3339 UTC time the products were made.
    pub datetime: String,
    /// The island footprint: lon/lat polygons (WGS 84 degrees), rings of `[lon, lat]`.
    pub polygons: Vec<Vec<Vec<[f64; 2]>>>,
    /// EPSG code of the item's main CRS (the rasters' CRS: the UTM zone unless another was asked for).
    pub epsg: u32,
    /// Free properties (e.g. `atoll:area_m2`).
    pub properties: Map<String, Value>,
    /// The files.
    pub assets: Vec<StacAsset>,
    /// The links (see [`self_link`]).
    pub links: Vec<StacLink>,
}

/// The `self` link of an item written as `file` (e.g. `stac.json`): `./FILE`, relative, so the
/// folder can be moved.
///
/// ```
/// let l = atoll::io::stac::self_link("stac.json");
/// assert_eq!((l.rel.as_str(), l.href.as_str()), ("self", "./stac.json"));
/// ```
pub fn self_link(file: &str) -> StacLink {
    StacLink {
        rel: "self".into(),
        href: format!("./{file}"),
        media_type: "application/geo+json".into(),
    }
}

/// `raster:bands` of an asset: data type, nodata (`"nan"`, `"inf"`, `"-inf"` or the number) and
/// unit of each band.
fn bands_json(bands: &[RasterBand]) -> Value {
    let bands: Vec<Value> = bands
        .iter()
        .map(|b| {
            let mut v = json!({ "data_type": b.data_type });
            if let Some(n) = b.nodata {
                v["nodata"] = match n {
                    n if n.is_nan() => json!("nan"),
                    n if n == f64::INFINITY => json!("inf"),
                    n if n == f64::NEG_INFINITY => json!("-inf"),
                    n => json!(n),
                };
            }
            if let Some(u) = &b.unit {
                v["unit"] = json!(u);
            }
            v
        })
        .collect();
    Value::Array(bands)
}

/// Writes `item` as STAC 1.0.0 JSON (lon/lat with 7 decimals).
///
/// ```
/// use atoll::io::stac::{write_stac_item, StacItem};
/// let item = StacItem {
///     id: "liberty".into(), title: "Liberty Island".into(), datetime: "2026-01-01T00:00:00Z".into(),
///     polygons: vec![vec![vec![[-74.05, 40.69], [-74.04, 40.69], [-74.04, 40.70], [-74.05, 40.69]]]],
///     epsg: 32618, properties: Default::default(), assets: vec![],
///     links: vec![atoll::io::stac::self_link("stac.json")],
/// };
/// let mut out = Vec::new();
/// write_stac_item(&mut out, &item).unwrap();
/// let v: serde_json::Value = serde_json::from_slice(&out).unwrap();
/// assert_eq!(v["stac_version"], "1.0.0");
/// assert_eq!(v["properties"]["proj:epsg"], 32618); // WGS 84 / UTM zone 18N
/// assert_eq!(v["links"][0]["href"], "./stac.json");
/// ```
pub fn write_stac_item<W: Write>(mut w: W, item: &StacItem) -> std::io::Result<()> {
    let round = |v: f64| (v * 1e7).round() / 1e7;
    let mut bbox = [
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    for c in item.polygons.iter().flatten().flatten() {
        bbox = [
            bbox[0].min(c[0]),
            bbox[1].min(c[1]),
            bbox[2].max(c[0]),
            bbox[3].max(c[1]),
        ];
    }
    let coordinates: Vec<Vec<Vec<[f64; 2]>>> = item
        .polygons
        .iter()
        .map(|p| {
            p.iter()
                .map(|r| r.iter().map(|c| [round(c[0]), round(c[1])]).collect())
                .collect()
        })
        .collect();
    let mut properties = item.properties.clone();
    properties.insert("title".into(), json!(item.title));
    properties.insert("datetime".into(), json!(item.datetime));
    properties.insert("created".into(), json!(item.datetime));
    properties.insert("proj:epsg".into(), json!(item.epsg));
    let mut assets = Map::new();
    for a in &item.assets {
        let mut v = json!({
            "href": format!("./{}", a.file),
            "title": a.title,
            "type": a.media_type,
            "roles": a.roles,
            "proj:epsg": a.epsg,
            "file:size": a.size,
            "file:checksum": multihash_hex(&a.sha256),
        });
        if let Some((shape, transform)) = a.raster {
            v["proj:shape"] = json!(shape);
            v["proj:transform"] = json!(transform);
        }
        if !a.bands.is_empty() {
            v["raster:bands"] = bands_json(&a.bands);
        }
        assets.insert(a.key.clone(), v);
    }
    let mut extensions = vec![PROJECTION_EXTENSION, FILE_EXTENSION];
    if item.assets.iter().any(|a| !a.bands.is_empty()) {
        extensions.push(RASTER_EXTENSION);
    }
    let links: Vec<Value> = item
        .links
        .iter()
        .map(|l| json!({ "rel": l.rel, "href": l.href, "type": l.media_type }))
        .collect();
    let doc = json!({
        "type": "Feature",
        "stac_version": "1.0.0",
        "stac_extensions": extensions,
        "id": item.id,
        "bbox": bbox.map(round),
        "geometry": { "type": "MultiPolygon", "coordinates": coordinates },
        "properties": properties,
        "links": links,
        "assets": assets,
    });
    serde_json::to_writer_pretty(&mut w, &doc)?;
    writeln!(w)
}

/// RFC 3339 UTC (`YYYY-MM-DDTHH:MM:SSZ`) of a time in seconds since the Unix epoch.
///
/// ```
/// assert_eq!(atoll::io::stac::rfc3339_utc(1_700_000_000), "2023-11-14T22:13:20Z");
/// ```
pub fn rfc3339_utc(unix_s: u64) -> String {
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let days = (unix_s / 86_400) as i64;
    let secs = unix_s % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        secs / 3600,
        secs / 60 % 60,
        secs % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn item_round_trip_in_memory() {
        let asset = StacAsset {
            key: "heightmap".into(),
            file: "heightmap.tif".into(),
            title: "Heights".into(),
            media_type: "image/tiff; application=geotiff; profile=cloud-optimized".into(),
            roles: vec!["data".into()],
            epsg: Some(32618),
            raster: Some((
                [252, 376],
                [1.16, 0.0, 580_465.16, 0.0, -1.16, 4_504_907.56],
            )),
            bands: vec![RasterBand {
                data_type: "float32".into(),
                nodata: Some(f64::NAN),
                unit: Some("m".into()),
            }],
            size: 3,
            sha256: sha256(b"abc"),
        };
        let page = StacAsset {
            key: "report_html".into(),
            file: "report.html".into(),
            media_type: "text/html".into(),
            epsg: None,
            raster: None,
            bands: vec![],
            ..asset.clone()
        };
        let item = StacItem {
            id: "liberty".into(),
            title: "Liberty".into(),
            datetime: rfc3339_utc(0),
            polygons: vec![vec![vec![
                [-74.046_123_456_78, 40.689],
                [-74.04, 40.689],
                [-74.04, 40.7],
                [-74.046_123_456_78, 40.689],
            ]]],
            epsg: 32618,
            properties: Map::new(),
            assets: vec![asset, page],
            links: vec![self_link("stac.json")],
        };
        let mut out = Vec::new();
        write_stac_item(&mut out, &item).unwrap();
        let v: Value = serde_json::from_slice(&out).unwrap();
        assert_eq!(v["type"], "Feature");
        assert_eq!(v["properties"]["datetime"], "1970-01-01T00:00:00Z");
        assert_eq!(v["bbox"], json!([-74.0461235, 40.689, -74.04, 40.7]));
        assert_eq!(
            v["geometry"]["coordinates"][0][0][0],
            json!([-74.0461235, 40.689])
        );
        let a = &v["assets"]["heightmap"];
        assert_eq!(a["href"], "./heightmap.tif");
        assert_eq!(a["proj:epsg"], 32618);
        assert_eq!(a["proj:shape"], json!([252, 376]));
        assert_eq!(a["file:size"], 3);
        assert_eq!(
            a["file:checksum"],
            "1220ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert_eq!(
            a["raster:bands"],
            json!([{ "data_type": "float32", "nodata": "nan", "unit": "m" }])
        );
        assert!(v["assets"]["report_html"].get("raster:bands").is_none());
        assert!(v["stac_extensions"]
            .as_array()
            .unwrap()
            .contains(&json!(RASTER_EXTENSION)));
        assert_eq!(
            v["links"],
            json!([{ "rel": "self", "href": "./stac.json", "type": "application/geo+json" }])
        );
        assert_eq!(rfc3339_utc(951_782_400), "2000-02-29T00:00:00Z");
    }
}
