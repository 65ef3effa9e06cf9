//! Reference (official) island outlines: GeoJSON, ESRI Shapefile or GeoPackage polygons in any
//! supported CRS ([`Crs`]), reprojected exactly to WGS 84 lon/lat.
//!
//! - **GeoJSON**: RFC 7946 lon/lat, or a legacy `"crs"` member naming an EPSG code
//!   (`"EPSG:2263"`, `"urn:ogc:def:crs:EPSG::2193"`, `"urn:ogc:def:crs:OGC:1.3:CRS84"`), which is
//!   honoured. Polygon and MultiPolygon features are read, others ignored.
//! - **Shapefile**: `.shp` with its `.dbf` (attributes) and `.prj` (CRS, recognised by
//!   [`Crs::from_prj_wkt`]); Polygon, PolygonM and PolygonZ shapes. Holes are assigned to the
//!   outer ring that contains them.
//! - **GeoPackage**: `.gpkg` Polygon and MultiPolygon features of every feature table, the CRS
//!   from `gpkg_spatial_ref_sys` (the `gpkg` module: SQLite through `rusqlite`, WKB through
//!   the `wkb` crate).
//!
//! [`ReferenceSelection`] picks features by name or by one attribute; `crs_override`
//! (`--reference-crs`) replaces whatever CRS the file declares (or lacks).

mod gpkg;
mod shp;

use crate::method::crs::{Crs, CrsError};
use geo::{Coord, LineString, MultiPolygon, Polygon};
use std::path::{Path, PathBuf};

/// Which features of a reference file to use.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum ReferenceSelection {
    /// Every polygon feature.
    #[default]
    All,
    /// Features whose name attribute (`name`, `NAME`, `Name`, …; case-insensitive field, exact
    /// value up to surrounding blanks and case) equals this.
    Feature(String),
    /// Features whose attribute `field` (case-insensitive) equals `value` (as text, or as a
    /// number when both parse as numbers).
    Where {
        /// Attribute name.
        field: String,
        /// Wanted value.
        value: String,
    },
}

impl ReferenceSelection {
    /// Parses `FIELD=VALUE` of `--where`.
    ///
    /// ```
    /// use atoll::io::reference::ReferenceSelection;
    /// let s = ReferenceSelection::parse_where("BoroCode=1").unwrap();
    /// assert_eq!(s, ReferenceSelection::Where { field: "BoroCode".into(), value: "1".into() });
    /// ```
    pub fn parse_where(text: &str) -> Result<ReferenceSelection, ReferenceError> {
        match text.split_once('=') {
            Some((f, v)) if !f.trim().is_empty() => Ok(ReferenceSelection::Where {
                field: f.trim().to_string(),
                value: v.trim().to_string(),
            }),
            _ => Err(ReferenceError::BadWhere(text.to_string())),
        }
    }

    fn matches(&self, attributes: &[(String, String)]) -> bool {
        let same = |a: &str, b: &str| {
            let (a, b) = (a.trim(), b.trim());
            a.eq_ignore_ascii_case(b)
                || matches!((a.parse::<f64>(), b.parse::<f64>()), (Ok(x), Ok(y)) if x == y)
        };
        match self {
            ReferenceSelection::All => true,
            ReferenceSelection::Feature(name) => attributes
                .iter()
                .any(|(k, v)| k.eq_ignore_ascii_case("name") && same(v, name)),
            ReferenceSelection::Where { field, value } => attributes
                .iter()
                .any(|(k, v)| k.eq_ignore_ascii_case(field) && same(v, value)),
        }
    }

    fn describe(&self) -> String {
        match self {
            ReferenceSelection::All => "any feature".to_string(),
            ReferenceSelection::Feature(n) => format!("a feature named {n:?}"),
            ReferenceSelection::Where { field, value } => {
                format!("a feature with {field} = {value:?}")
            }
        }
    }
}

/// How to read a reference file.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReferenceOptions {
    /// Which features to take.
    pub selection: ReferenceSelection,
    /// CRS to use instead of the file's own (`--reference-crs`).
    pub crs_override: Option<Crs>,
}

/// A reference outline in WGS 84 lon/lat.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceOutline {
    /// The selected polygons, x = longitude, y = latitude, degrees.
    pub polygons_lonlat: MultiPolygon<f64>,
    /// The CRS the file's coordinates were read in.
    pub crs: Crs,
    /// Number of features selected.
    pub features: usize,
    /// Their name attributes, where they have one.
    pub names: Vec<String>,
    /// For each polygon of [`ReferenceOutline::polygons_lonlat`], the feature it comes from in
    /// words: `feature 3 ("Liberty Island")`, numbered from 1 among the file's polygon features.
    pub polygon_features: Vec<String>,
}

/// Why a reference outline could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReferenceError {
    /// The bytes could not be read.
    #[error("cannot read: {0}")]
    Io(#[from] std::io::Error),
    /// Not JSON.
    #[error("not valid GeoJSON: {0}")]
    Json(#[source] serde_json::Error),
    /// JSON, but not GeoJSON.
    #[error("not valid GeoJSON: {0}")]
    GeoJson(#[source] Box<geojson::Error>),
    /// Not a valid Shapefile (as atoll's own checks found).
    #[error("not a valid Shapefile: {0}")]
    Shapefile(String),
    /// Not a valid Shapefile (as the `shapefile` crate found).
    #[error("not a valid Shapefile: {0}")]
    ShapefileRead(#[source] ::shapefile::Error),
    /// Not a readable GeoPackage (as atoll's own checks found).
    #[error("not a readable GeoPackage: {0}")]
    GeoPackage(String),
    /// Not a readable GeoPackage (as SQLite found).
    #[error("not a readable GeoPackage: {what}{source}")]
    Sqlite {
        /// Where, e.g. `SRS 2193: ` (empty or ending in ": ").
        what: String,
        /// SQLite's error.
        #[source]
        source: rusqlite::Error,
    },
    /// The CRS is not supported.
    #[error(transparent)]
    Crs(#[from] CrsError),
    /// No feature matched the selection.
    #[error("no polygon feature matches {wanted} (the file has {available} polygon features{names}); choose another feature name or attribute value")]
    NoMatch {
        /// The selection, in words.
        wanted: String,
        /// Polygon features in the file.
        available: usize,
        /// Some names, for the message.
        names: String,
    },
    /// `--where` without `=`.
    #[error("{0:?} is not FIELD=VALUE")]
    BadWhere(String),
    /// Coordinates outside lon/lat after conversion: probably a projected file read as lon/lat.
    #[error("position ({x}, {y}) is not a longitude/latitude in degrees after reading the file as {crs}; the file is probably projected: name its CRS by its EPSG code (or put a .prj next to the .shp)")]
    NotLonLat {
        /// First coordinate as read.
        x: f64,
        /// Second coordinate as read.
        y: f64,
        /// The CRS assumed.
        crs: String,
    },
    /// A NaN or infinite coordinate.
    #[error("{feature} has a NaN or infinite coordinate")]
    NonFinite {
        /// The feature, in words (`feature 3 ("Liberty Island")`).
        feature: String,
    },
    /// A Shapefile without a readable `.prj`.
    #[error("no readable {} next to it, so its CRS is unknown; name the CRS by its EPSG code", prj.display())]
    UnknownCrs {
        /// The `.prj` looked for.
        prj: PathBuf,
    },
    /// A file type that is not read.
    #[error("unsupported reference format {0:?}; give a .geojson/.json, a .shp (with .dbf and .prj) or a .gpkg")]
    UnsupportedFormat(String),
}

/// A reference file that could not be read, with its path.
#[derive(Debug, thiserror::Error)]
#[error("{}: {kind}", path.display())]
pub struct ReferenceFileError {
    /// The file.
    pub path: PathBuf,
    /// What went wrong.
    pub kind: ReferenceError,
}

/// One polygon feature as read: rings in the file's CRS and its attributes as text.
struct RawFeature {
    polygons: Vec<Polygon<f64>>,
    attributes: Vec<(String, String)>,
}

/// Reads a reference outline file, by extension: `.geojson`/`.json`, `.shp` or `.gpkg`.
///
/// ```no_run
/// use atoll::io::reference::{read_reference_file, ReferenceOptions, ReferenceSelection};
/// let opts = ReferenceOptions { selection: ReferenceSelection::Feature("Liberty Island".into()), crs_override: None };
/// let r = read_reference_file(std::path::Path::new("nybb.shp"), &opts).unwrap();
/// println!("{} polygons in lon/lat degrees", r.polygons_lonlat.0.len());
/// ```
pub fn read_reference_file(
    path: &Path,
    opts: &ReferenceOptions,
) -> Result<ReferenceOutline, ReferenceFileError> {
    let err = |kind| ReferenceFileError {
        path: path.to_path_buf(),
        kind,
    };
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    match ext.as_str() {
        "geojson" | "json" => {
            let text = std::fs::read_to_string(path).map_err(|e| err(e.into()))?;
            parse_reference_geojson(&text, opts).map_err(err)
        }
        "shp" | "gpkg" => {
            let (features, file_crs) = if ext == "shp" {
                shp::read(path).map_err(err)?
            } else {
                gpkg::read(path).map_err(err)?
            };
            let crs = match &opts.crs_override {
                Some(c) => c.clone(),
                None => file_crs.map_err(err)?,
            };
            select(features, crs, &opts.selection).map_err(err)
        }
        other => Err(err(ReferenceError::UnsupportedFormat(other.to_string()))),
    }
}

/// Reads a reference outline from GeoJSON text.
///
/// ```
/// use atoll::io::reference::{parse_reference_geojson, ReferenceOptions};
/// // A triangle in EPSG:2263 (US survey feet), declared by a legacy "crs" member.
/// let text = r#"{"type": "FeatureCollection",
///   "crs": {"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::2263"}},
///   "features": [{"type": "Feature", "properties": {"name": "A"}, "geometry": {"type": "Polygon",
///   "coordinates": [[[971900, 190370], [971950, 190370], [971900, 190420], [971900, 190370]]]}}]}"#;
/// let r = parse_reference_geojson(text, &ReferenceOptions::default()).unwrap();
/// assert_eq!(r.crs.epsg(), Some(2263));
/// assert!((r.polygons_lonlat.0[0].exterior().0[0].x + 74.0445).abs() < 1e-4); // degrees
/// ```
pub fn parse_reference_geojson(
    text: &str,
    opts: &ReferenceOptions,
) -> Result<ReferenceOutline, ReferenceError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let value: serde_json::Value = serde_json::from_str(text).map_err(ReferenceError::Json)?;
    let declared = match value.get("crs") {
        Some(c) => Some(legacy_crs(c)?),
        None => None,
    };
    let gj = geojson::GeoJson::from_json_value(value)
        .map_err(|e| ReferenceError::GeoJson(Box::new(e)))?;
    let features: Vec<geojson::Feature> = match gj {
        geojson::GeoJson::FeatureCollection(fc) => fc.features,
        geojson::GeoJson::Feature(f) => vec![f],
        geojson::GeoJson::Geometry(g) => vec![geojson::Feature {
            geometry: Some(g),
            ..Default::default()
        }],
    };
    let raw = features
        .into_iter()
        .filter_map(|f| {
            let polygons = f.geometry.as_ref().map(|g| geojson_polygons(&g.value))?;
            let attributes = f
                .properties
                .iter()
                .flatten()
                .map(|(k, v)| {
                    let text = match v {
                        serde_json::Value::String(s) => s.clone(),
                        other => other.to_string(),
                    };
                    (k.clone(), text)
                })
                .collect();
            (!polygons.is_empty()).then_some(RawFeature {
                polygons,
                attributes,
            })
        })
        .collect();
    let crs = opts
        .crs_override
        .clone()
        .or(declared)
        .unwrap_or(Crs::Wgs84LonLat);
    select(raw, crs, &opts.selection)
}

/// The CRS of a legacy GeoJSON (2008) `crs` member of type `name`.
fn legacy_crs(crs: &serde_json::Value) -> Result<Crs, ReferenceError> {
    let name = crs
        .pointer("/properties/name")
        .and_then(|n| n.as_str())
        .unwrap_or("");
    let upper = name.to_ascii_uppercase();
    if upper.contains("CRS84") {
        return Ok(Crs::Wgs84LonLat);
    }
    let digits: String = upper
        .chars()
        .rev()
        .take_while(char::is_ascii_digit)
        .collect::<Vec<_>>()
        .into_iter()
        .rev()
        .collect();
    match digits.parse::<u32>() {
        Ok(code) if upper.contains("EPSG") => Ok(Crs::from_epsg(code)?),
        _ => Err(CrsError::UnrecognisedWkt(name.to_string()).into()),
    }
}

fn geojson_polygons(value: &geojson::Value) -> Vec<Polygon<f64>> {
    let ring = |r: &Vec<Vec<f64>>| {
        LineString(
            r.iter()
                .filter(|p| p.len() >= 2)
                .map(|p| Coord { x: p[0], y: p[1] })
                .collect(),
        )
    };
    let polygon = |rings: &Vec<Vec<Vec<f64>>>| {
        let mut it = rings.iter().map(ring);
        it.next().map(|ext| Polygon::new(ext, it.collect()))
    };
    match value {
        geojson::Value::Polygon(rings) => polygon(rings).into_iter().collect(),
        geojson::Value::MultiPolygon(polys) => polys.iter().filter_map(polygon).collect(),
        geojson::Value::GeometryCollection(gs) => {
            gs.iter().flat_map(|g| geojson_polygons(&g.value)).collect()
        }
        _ => Vec::new(),
    }
}

/// Applies the selection and converts the kept polygons to lon/lat.
fn select(
    features: Vec<RawFeature>,
    crs: Crs,
    selection: &ReferenceSelection,
) -> Result<ReferenceOutline, ReferenceError> {
    let available = features.len();
    let name_of = |f: &RawFeature| {
        f.attributes
            .iter()
            .find(|(k, _)| k.eq_ignore_ascii_case("name"))
            .map(|(_, v)| v.trim().to_string())
    };
    let some_names: Vec<String> = features.iter().filter_map(name_of).take(8).collect();
    let chosen: Vec<(usize, RawFeature)> = features
        .into_iter()
        .enumerate()
        .filter(|(_, f)| selection.matches(&f.attributes))
        .collect();
    if chosen.is_empty() {
        return Err(ReferenceError::NoMatch {
            wanted: selection.describe(),
            available,
            names: if some_names.is_empty() {
                String::new()
            } else {
                format!(", named e.g. {}", some_names.join(", "))
            },
        });
    }
    let names = chosen.iter().filter_map(|(_, f)| name_of(f)).collect();
    let mut polygons = Vec::new();
    let mut polygon_features = Vec::new();
    for (i, f) in &chosen {
        let label = match name_of(f) {
            Some(name) => format!("feature {} ({name:?})", i + 1),
            None => format!("feature {}", i + 1),
        };
        for p in &f.polygons {
            polygons.push(reproject(p, &crs).map_err(|e| match e {
                ReferenceError::NonFinite { .. } => ReferenceError::NonFinite {
                    feature: label.clone(),
                },
                other => other,
            })?);
            polygon_features.push(label.clone());
        }
    }
    Ok(ReferenceOutline {
        polygons_lonlat: MultiPolygon(polygons),
        crs,
        features: chosen.len(),
        names,
        polygon_features,
    })
}

fn reproject(p: &Polygon<f64>, crs: &Crs) -> Result<Polygon<f64>, ReferenceError> {
    let ring = |r: &LineString<f64>| -> Result<LineString<f64>, ReferenceError> {
        r.0.iter()
            .map(|c| {
                if !(c.x.is_finite() && c.y.is_finite()) {
                    return Err(ReferenceError::NonFinite {
                        feature: String::new(),
                    });
                }
                let (lon, lat) = crs.to_lonlat(c.x, c.y);
                if (-180.0..=180.0).contains(&lon) && (-90.0..=90.0).contains(&lat) {
                    Ok(Coord { x: lon, y: lat })
                } else {
                    Err(ReferenceError::NotLonLat {
                        x: c.x,
                        y: c.y,
                        crs: crs.label(),
                    })
                }
            })
            .collect::<Result<Vec<_>, _>>()
            .map(LineString)
    };
    Ok(Polygon::new(
        ring(p.exterior())?,
        p.interiors().iter().map(ring).collect::<Result<_, _>>()?,
    ))
}

#[cfg(test)]
mod tests;
