//! The atlas manifest: a TOML (`[[island]]` tables) or CSV (header row) list of islands.
//!
//! Each island has a `name` and one of: `scene` (a scene folder with footage/, reconstruction/
//! and masks/, relative to the manifest), `lat` + `lon` (degrees, WGS 84), or a gazetteer
//! `query`; the last two are planned only (no footage to measure yet). `reference` (an official
//! outline, relative to the manifest) and `extent_m` (island size for planning, metres) are
//! optional.

use serde::Deserialize;
use std::collections::HashSet;
use std::path::{Path, PathBuf};

/// What is wrong with a manifest.
#[derive(Debug, thiserror::Error)]
pub enum ManifestError {
    /// TOML syntax or types.
    #[error("manifest is not valid TOML with [[island]] tables: {0}")]
    Toml(#[from] toml::de::Error),
    /// CSV structure.
    #[error("manifest CSV line {line}: {message}")]
    Csv {
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// CSV syntax.
    #[error("manifest CSV line {line}")]
    CsvRecords {
        /// 1-based line.
        line: usize,
        /// What is wrong.
        #[source]
        source: crate::csv_records::CsvRecordsError,
    },
    /// One island's fields.
    #[error("manifest island {position} ({name:?}): {message}")]
    Island {
        /// 1-based position in the manifest.
        position: usize,
        /// Its name, as given.
        name: String,
        /// What is wrong and what to do.
        message: String,
    },
    /// No islands.
    #[error("the manifest lists no islands (add [[island]] tables, or CSV rows under a header with a name column)")]
    Empty,
}

/// Which syntax a manifest uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ManifestFormat {
    /// `[[island]]` tables.
    Toml,
    /// A header row (`name,scene,lat,lon,query,reference,extent_m`, any order, any subset with
    /// `name`) and one row per island; fields may be double-quoted.
    Csv,
}

impl ManifestFormat {
    /// The format of a manifest file by its extension (`.csv` is CSV, anything else TOML).
    pub fn from_path(path: &Path) -> ManifestFormat {
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("csv") => ManifestFormat::Csv,
            _ => ManifestFormat::Toml,
        }
    }
}

/// Where an island's data comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// A scene folder to measure.
    Scene(PathBuf),
    /// Planned only: a centre in degrees (WGS 84).
    Coordinates {
        /// Degrees north.
        latitude_deg: f64,
        /// Degrees east.
        longitude_deg: f64,
    },
    /// Planned only: a place to look up in the gazetteer.
    Query(String),
}

/// One island of the manifest.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// 0-based position in the manifest (the shard key).
    pub position: usize,
    /// Name as given.
    pub name: String,
    /// Unique folder name derived from the name (`islands/<slug>/`).
    pub slug: String,
    /// Where the data comes from.
    pub source: Source,
    /// Official outline, if any.
    pub reference: Option<PathBuf>,
    /// Island size for planning, metres.
    pub extent_m: Option<f64>,
}

/// A parsed manifest.
#[derive(Debug, Clone, PartialEq)]
pub struct Manifest {
    /// The islands, in manifest order.
    pub islands: Vec<Entry>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEntry {
    name: Option<String>,
    scene: Option<String>,
    lat: Option<f64>,
    lon: Option<f64>,
    query: Option<String>,
    reference: Option<String>,
    extent_m: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawToml {
    #[serde(default)]
    island: Vec<RawEntry>,
}

/// Parses a manifest; relative paths are resolved against `base` (the manifest's folder).
///
/// ```
/// use atoll::atlas::{parse_manifest, ManifestFormat, Source};
/// use std::path::Path;
/// let text = "[[island]]\nname = \"Liberty Island\"\nscene = \"scenes/liberty\"\n\n\
///             [[island]]\nname = \"Matiu\"\nlat = -41.26\nlon = 174.87\n";
/// let m = parse_manifest(text, ManifestFormat::Toml, Path::new("/data")).unwrap();
/// assert_eq!(m.islands[0].slug, "liberty-island");
/// assert_eq!(m.islands[0].source, Source::Scene("/data/scenes/liberty".into()));
/// assert!(matches!(m.islands[1].source, Source::Coordinates { .. }));
/// ```
pub fn parse_manifest(
    text: &str,
    format: ManifestFormat,
    base: &Path,
) -> Result<Manifest, ManifestError> {
    let raw = match format {
        ManifestFormat::Toml => toml::from_str::<RawToml>(text)?.island,
        ManifestFormat::Csv => parse_csv(text)?,
    };
    if raw.is_empty() {
        return Err(ManifestError::Empty);
    }
    let mut names = HashSet::new();
    let mut slugs = HashSet::new();
    let mut islands = Vec::with_capacity(raw.len());
    for (position, r) in raw.into_iter().enumerate() {
        let name = r.name.clone().unwrap_or_default().trim().to_string();
        let fail = |message: &str| ManifestError::Island {
            position: position + 1,
            name: name.clone(),
            message: message.to_string(),
        };
        if name.is_empty() {
            return Err(fail("every island needs a name"));
        }
        if !names.insert(name.clone()) {
            return Err(fail(
                "the name is used twice; give each island its own name",
            ));
        }
        let empty = |s: &Option<String>| s.as_deref().is_none_or(|s| s.trim().is_empty());
        let source = match (empty(&r.scene), r.lat, r.lon, empty(&r.query)) {
            (false, None, None, true) => {
                Source::Scene(base.join(r.scene.unwrap_or_default().trim()))
            }
            (true, Some(lat), Some(lon), true) => {
                if !(-90.0..=90.0).contains(&lat) || !(-180.0..=180.0).contains(&lon) {
                    return Err(fail(
                        "lat must be in [-90, 90] and lon in [-180, 180] degrees",
                    ));
                }
                Source::Coordinates {
                    latitude_deg: lat,
                    longitude_deg: lon,
                }
            }
            (true, None, None, false) => Source::Query(r.query.unwrap_or_default().trim().into()),
            (true, None, None, true) => {
                return Err(fail(
                    "give a scene folder, lat and lon, or a gazetteer query",
                ))
            }
            _ => return Err(fail("give only one of: scene, lat + lon, query")),
        };
        if let Some(e) = r.extent_m {
            if !(e.is_finite() && e > 0.0) {
                return Err(fail("extent_m must be a positive number of metres"));
            }
        }
        let mut slug = slugify(&name);
        let stem = slug.clone();
        let mut n = 2;
        while !slugs.insert(slug.clone()) {
            slug = format!("{stem}-{n}");
            n += 1;
        }
        islands.push(Entry {
            position,
            name,
            slug,
            source,
            reference: r
                .reference
                .filter(|s| !s.trim().is_empty())
                .map(|s| base.join(s.trim())),
            extent_m: r.extent_m,
        });
    }
    Ok(Manifest { islands })
}

/// A folder name for an island: lower-case ASCII letters and digits joined by `-`.
///
/// ```
/// assert_eq!(atoll::atlas::manifest::slugify("Île d'Yeu (west)"), "le-d-yeu-west");
/// assert_eq!(atoll::atlas::manifest::slugify("..."), "island");
/// ```
pub fn slugify(name: &str) -> String {
    let mut out = String::new();
    for c in name.chars() {
        if c.is_ascii_alphanumeric() {
            out.push(c.to_ascii_lowercase());
        } else if !out.is_empty() && !out.ends_with('-') {
            out.push('-');
        }
    }
    while out.ends_with('-') {
        out.pop();
    }
    if out.is_empty() {
        "island".to_string()
    } else {
        out
    }
}

fn parse_csv(text: &str) -> Result<Vec<RawEntry>, ManifestError> {
    let rows = crate::csv_records::records(text).map_err(|source| ManifestError::CsvRecords {
        line: source.line(),
        source,
    })?;
    let Some(((_, header), body)) = rows.split_first() else {
        return Ok(Vec::new());
    };
    let columns: Vec<String> = header
        .iter()
        .map(|h| h.trim().to_ascii_lowercase())
        .collect();
    const KNOWN: [&str; 7] = [
        "name",
        "scene",
        "lat",
        "lon",
        "query",
        "reference",
        "extent_m",
    ];
    if let Some(c) = columns.iter().find(|c| !KNOWN.contains(&c.as_str())) {
        return Err(ManifestError::Csv {
            line: 1,
            message: format!(
                "unknown column {c:?}; known columns are {}",
                KNOWN.join(", ")
            ),
        });
    }
    if !columns.iter().any(|c| c == "name") {
        return Err(ManifestError::Csv {
            line: 1,
            message: "the header row needs a name column".into(),
        });
    }
    let mut out = Vec::with_capacity(body.len());
    for (line, fields) in body {
        if fields.len() > columns.len() {
            return Err(ManifestError::Csv {
                line: *line,
                message: format!("{} fields but {} columns", fields.len(), columns.len()),
            });
        }
        let mut e = RawEntry::default();
        for (col, value) in columns.iter().zip(fields) {
            let v = value.trim();
            if v.is_empty() {
                continue;
            }
            let number = |v: &str| {
                v.parse::<f64>().map_err(|_| ManifestError::Csv {
                    line: *line,
                    message: format!("{col} must be a number, got {v:?}"),
                })
            };
            match col.as_str() {
                "name" => e.name = Some(v.to_string()),
                "scene" => e.scene = Some(v.to_string()),
                "query" => e.query = Some(v.to_string()),
                "reference" => e.reference = Some(v.to_string()),
                "lat" => e.lat = Some(number(v)?),
                "lon" => e.lon = Some(number(v)?),
                _ => e.extent_m = Some(number(v)?),
            }
        }
        out.push(e);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_and_toml_agree() {
        let csv = "name,scene,lat,lon,query,reference\n\
                   \"Liberty, NY\",scenes/liberty,,,,ref/liberty.shp\n\
                   Matiu,,-41.26,174.87,,\n\
                   \"Somes \"\"the\"\" isle\",,,,Matiu/Somes Island,\n";
        let toml = "[[island]]\nname = \"Liberty, NY\"\nscene = \"scenes/liberty\"\nreference = \"ref/liberty.shp\"\n\
                    [[island]]\nname = \"Matiu\"\nlat = -41.26\nlon = 174.87\n\
                    [[island]]\nname = 'Somes \"the\" isle'\nquery = \"Matiu/Somes Island\"\n";
        let base = Path::new("/m");
        let a = parse_manifest(csv, ManifestFormat::Csv, base).unwrap();
        let b = parse_manifest(toml, ManifestFormat::Toml, base).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.islands.len(), 3);
        assert_eq!(a.islands[0].slug, "liberty-ny");
        assert_eq!(
            a.islands[0].reference,
            Some(PathBuf::from("/m/ref/liberty.shp"))
        );
        assert_eq!(a.islands[2].name, "Somes \"the\" isle");
        assert_eq!(
            a.islands[2].source,
            Source::Query("Matiu/Somes Island".into())
        );
    }

    #[test]
    fn slugs_are_unique() {
        let toml = "[[island]]\nname = \"A b\"\nscene = \"x\"\n[[island]]\nname = \"a-b\"\nscene = \"y\"\n";
        let m = parse_manifest(toml, ManifestFormat::Toml, Path::new(".")).unwrap();
        assert_eq!(m.islands[1].slug, "a-b-2");
    }

    #[test]
    fn bad_manifests_say_what_is_wrong() {
        let cases = [
            ("[[island]]\nscene = \"x\"\n", "needs a name"),
            ("[[island]]\nname = \"a\"\n", "give a scene"),
            ("[[island]]\nname = \"a\"\nscene = \"x\"\nlat = 1.0\nlon = 2.0\n", "only one"),
            ("[[island]]\nname = \"a\"\nlat = 91.0\nlon = 2.0\n", "lat must"),
            ("[[island]]\nname = \"a\"\nscene = \"x\"\n[[island]]\nname = \"a\"\nscene = \"y\"\n", "twice"),
            ("[[island]]\nname = \"a\"\nsceen = \"x\"\n", "TOML"),
            ("", "no islands"),
        ];
        for (text, want) in cases {
            let err = parse_manifest(text, ManifestFormat::Toml, Path::new(".")).unwrap_err();
            assert!(err.to_string().contains(want), "{text:?}: {err}");
        }
        let csv_cases = [
            ("name,color\na,red\n", "unknown column"),
            ("scene\nx\n", "name column"),
            ("name,lat,lon\na,north,2\n", "must be a number"),
            ("name,scene\n\"a,x\n", "not closed"),
            ("name\na,b\n", "2 fields"),
        ];
        for (text, want) in csv_cases {
            let err = parse_manifest(text, ManifestFormat::Csv, Path::new(".")).unwrap_err();
            let chain = crate::pipeline::error_chain(&err);
            assert!(chain.contains(want), "{text:?}: {chain}");
        }
    }
}
