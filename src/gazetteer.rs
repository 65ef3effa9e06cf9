//! An offline gazetteer of islands: from a place name to its position and approximate extent.
//!
//! The embedded places come from the LINZ NZ Coastlines and Islands Polygons (Topo 1:50k)
//! layer (CC BY 4.0, Toitū Te Whenua Land Information New Zealand), a curated list (Liberty
//! Island from the NYC Department of City Planning outline) and a curated world list of islands
//! on every inhabited continent with names in several languages, framed by their GSHHG 2.3.7
//! outlines (LGPL-3); see
//! `data/gazetteer/README.md` and `docs/gazetteer.md`. Users add their own places from CSV or
//! GeoJSON. All coordinates are WGS 84 degrees (latitude north, longitude east).
//!
//! Not a pure module: lookups are computation over the embedded data, but the user's own
//! gazetteers (CSV, GeoJSON, GeoNames dumps) are read from their files here; it lives beside the
//! measurement's layers, not in [`crate::method`].
//!
//! Matching folds case, accents (macrons: ā → a) and punctuation (`/`, `-`, parentheses) and ranks
//! candidates by kind: [`MatchKind::Exact`] on a folded name or alternate, then
//! [`MatchKind::Prefix`], [`MatchKind::Token`] (every significant word of the query is a word of
//! the name; generic words such as "island" do not count) and [`MatchKind::Fuzzy`] (normalised
//! Levenshtein similarity). A query may name the region after a comma:
//! `"Rabbit Island, Southland"`.
//!
//! From coordinates, [`coast`] finds the GSHHG land polygon that holds a point, or the one whose
//! coastline is nearest.

pub mod coast;
pub mod describe;
mod features;
mod fold;
pub mod geonames;
mod table;

pub use fold::fold_name;

use fold::significant_tokens;
use serde::Serialize;
use std::io::Read;
use std::path::Path;
use std::sync::OnceLock;

/// The LINZ islands, built by `tools/build_gazetteer.py`.
const ISLANDS_CSV: &str = include_str!("../data/gazetteer/islands.csv");
/// The curated places (Liberty Island), built by the same script.
const CURATED_CSV: &str = include_str!("../data/gazetteer/curated.csv");
/// The curated world islands, built by `tools/build_world_gazetteer.py`.
const WORLD_CSV: &str = include_str!("../data/gazetteer/world.csv");
/// Mean Earth radius (m) for the approximate extent.
const EARTH_RADIUS_M: f64 = 6_371_008.8;

/// One named place.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Place {
    /// The official name, as the source spells it (diacritics kept).
    pub name: String,
    /// Alternate names: the ASCII form, each half of a dual name ("Matiu", "Somes Island"), …
    pub alt_names: Vec<String>,
    /// Where it is, for people telling places of the same name apart ("Mayne Islands, Auckland").
    pub region: Option<String>,
    /// Representative point latitude (degrees north, WGS 84): on the island.
    pub latitude_deg: f64,
    /// Representative point longitude (degrees east, WGS 84).
    pub longitude_deg: f64,
    /// Bounding box in degrees: west, south, east, north (a point's box is the point).
    pub bbox_deg: [f64; 4],
    /// Land area (m²) when the source has an outline.
    pub area_m2: Option<f64>,
    /// Where the place comes from (dataset and licence, or the user file).
    pub source: String,
}

impl Place {
    /// Approximate extent (m): the great-circle length of the bounding box's diagonal; for a
    /// point with a known area, the diameter of the circle of that area; 0 for a bare point.
    ///
    /// ```
    /// use atoll::gazetteer::Gazetteer;
    /// let g = Gazetteer::embedded();
    /// let liberty = g.locate("Liberty Island").unwrap();
    /// let extent_m = liberty.extent_m();
    /// assert!(extent_m > 300.0 && extent_m < 600.0, "{extent_m}");
    /// ```
    pub fn extent_m(&self) -> f64 {
        let [west, south, east, north] = self.bbox_deg;
        let dlon = (east - west).rem_euclid(360.0).to_radians();
        let (phi1, phi2) = (south.to_radians(), north.to_radians());
        let h = ((phi2 - phi1) / 2.0).sin().powi(2)
            + phi1.cos() * phi2.cos() * (dlon / 2.0).sin().powi(2);
        let diagonal_m = 2.0 * EARTH_RADIUS_M * h.clamp(0.0, 1.0).sqrt().asin();
        match self.area_m2 {
            Some(a) if diagonal_m < 1.0 && a > 0.0 => 2.0 * (a / std::f64::consts::PI).sqrt(),
            _ => diagonal_m,
        }
    }

    /// Centre of the bounding box (across the antimeridian too), or the place's point when the
    /// box is degenerate or wider than half the globe: (latitude, longitude), degrees.
    ///
    /// ```
    /// use atoll::gazetteer::Gazetteer;
    /// let g = Gazetteer::embedded();
    /// let liberty = g.locate("Liberty Island").unwrap();
    /// let (lat, lon) = liberty.centre_deg();
    /// let [west, south, east, north] = liberty.bbox_deg;
    /// assert!(lat > south && lat < north && lon > west && lon < east);
    /// ```
    pub fn centre_deg(&self) -> (f64, f64) {
        let [west, south, east, north] = self.bbox_deg;
        let width = (east - west).rem_euclid(360.0);
        if !(width > 0.0 && north > south) || width > 180.0 {
            return (self.latitude_deg, self.longitude_deg);
        }
        let lon = west + width / 2.0;
        let lon = if lon > 180.0 { lon - 360.0 } else { lon };
        ((south + north) / 2.0, lon)
    }

    /// Every name of the place: the official one first, then the alternates.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        std::iter::once(self.name.as_str()).chain(self.alt_names.iter().map(String::as_str))
    }

    /// A one-line description that tells same-named places apart:
    /// `"Rabbit Island (Southland, 46.5679 S 168.3305 E)"`.
    ///
    /// ```
    /// use atoll::gazetteer::Gazetteer;
    /// let g = Gazetteer::embedded();
    /// let text = g.locate("liberty").unwrap().describe();
    /// assert!(text.starts_with("Liberty Island (New York"), "{text}");
    /// assert!(text.contains("40.6899 N 74.0453 W"), "{text}");
    /// ```
    pub fn describe(&self) -> String {
        let ns = if self.latitude_deg < 0.0 { 'S' } else { 'N' };
        let ew = if self.longitude_deg < 0.0 { 'W' } else { 'E' };
        let coords = format!(
            "{:.4} {ns} {:.4} {ew}",
            self.latitude_deg.abs(),
            self.longitude_deg.abs()
        );
        match &self.region {
            Some(region) => format!("{} ({region}, {coords})", self.name),
            None => format!("{} ({coords})", self.name),
        }
    }
}

/// How a query matched a name (best first).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MatchKind {
    /// The folded query is the folded name.
    Exact,
    /// The folded name starts with the folded query.
    Prefix,
    /// Every significant word of the query is a word of the name, in any order.
    Token,
    /// Similar spelling (normalised Levenshtein similarity).
    Fuzzy,
}

/// One ranked search result.
#[derive(Debug, Clone)]
pub struct Candidate<'a> {
    /// The place.
    pub place: &'a Place,
    /// Score in [0, 1]: exact 1 (0.97 on an alternate name), prefix 0.8–0.9, token 0.6–0.7,
    /// fuzzy up to 0.5.
    pub score: f64,
    /// Which of the place's names matched.
    pub matched: String,
    /// How it matched.
    pub kind: MatchKind,
}

/// Matching and disambiguation tuning.
#[derive(Debug, Clone, PartialEq)]
pub struct LocateConfig {
    /// Smallest normalised Levenshtein similarity (0–1) of a fuzzy candidate.
    pub fuzzy_min_similarity: f64,
    /// Shortest query (characters, folded) that may match as a prefix.
    pub min_prefix_len: usize,
    /// Most suggestions or candidates an error lists.
    pub max_listed: usize,
    /// Suggestions are the fuzzy matches within this score of the best one (fuzzy scores are
    /// half the similarity, so 0.075 keeps similarities within 0.15 of the best).
    pub suggestion_margin: f64,
    /// Several exact matches resolve to the largest when its area is at least this many times
    /// the next one's ("Stewart Island": Rakiura, 1,686 km², over a 7,085 m² rock).
    pub dominance_area_ratio: f64,
}

impl Default for LocateConfig {
    fn default() -> Self {
        LocateConfig {
            fuzzy_min_similarity: 0.6,
            min_prefix_len: 3,
            max_listed: 8,
            suggestion_margin: 0.075,
            dominance_area_ratio: 1000.0,
        }
    }
}

/// Why a name did not resolve to one place.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LocateError {
    /// Nothing matches well enough.
    #[error("no island named '{query}' in the gazetteer; {}add the island from your own gazetteer file (CSV with name,lat,lon columns, or GeoJSON with a \"name\" property), or give its coordinates", did_you_mean(.suggestions))]
    NotFound {
        /// The query as given.
        query: String,
        /// Similar places, described, best first.
        suggestions: Vec<String>,
    },
    /// Several places match equally well.
    #[error("'{query}' is ambiguous: it matches several places: {}. Name the region after a comma (e.g. '{query}, REGION'), type the full name, or use the coordinates", .candidates.join("; "))]
    Ambiguous {
        /// The query as given.
        query: String,
        /// The matching places, described, best first.
        candidates: Vec<String>,
    },
}

fn did_you_mean(suggestions: &[String]) -> String {
    if suggestions.is_empty() {
        "nothing similar either: ".to_string()
    } else {
        format!("did you mean: {}? If not, ", suggestions.join("; "))
    }
}

/// Why a user gazetteer file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum GazetteerError {
    /// The file could not be read.
    #[error("cannot read gazetteer file {path}")]
    Io {
        /// The file.
        path: String,
        /// The system error.
        #[source]
        source: std::io::Error,
    },
    /// The text is not valid UTF-8.
    #[error("the gazetteer file is not UTF-8 text: save it as UTF-8 CSV or GeoJSON")]
    NotUtf8,
    /// Malformed CSV.
    #[error("gazetteer CSV line {line} cannot be read")]
    Csv {
        /// 1-based line.
        line: usize,
        /// The CSV reader's error.
        #[source]
        source: crate::csv_records::CsvRecordsError,
    },
    /// The CSV has no header.
    #[error("the gazetteer CSV is empty: it needs a header with name, lat and lon")]
    Empty,
    /// A required CSV column is missing.
    #[error("gazetteer CSV has no {column} column (header: {found}); it needs name, lat and lon")]
    MissingColumn {
        /// The column (with its accepted spellings).
        column: String,
        /// The header as found.
        found: String,
    },
    /// A CSV value is out of range or not a number.
    #[error("gazetteer CSV line {line}, column {column}: '{value}' is not {expected}")]
    BadValue {
        /// 1-based line.
        line: usize,
        /// The column.
        column: String,
        /// The value as found.
        value: String,
        /// What was expected.
        expected: String,
    },
    /// The GeoJSON does not parse.
    #[error("gazetteer GeoJSON does not parse")]
    GeoJson {
        /// The parser's error.
        #[source]
        source: Box<geojson::Error>,
    },
    /// A bare geometry has no name.
    #[error("gazetteer GeoJSON is a bare geometry without a name: wrap it in a Feature with a \"name\" property")]
    BareGeometry,
    /// A GeoNames dump line is malformed.
    #[error("GeoNames gazetteer {path} line {line}: {message}")]
    GeoNames {
        /// The file.
        path: String,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A zipped file: no zip reader is built in.
    #[error("gazetteer file {path} is a zip archive: unzip it (GeoNames: allCountries.txt or XX.txt) and give the .txt")]
    Zipped {
        /// The file.
        path: String,
    },
    /// A GeoJSON feature is not a usable place.
    #[error("gazetteer GeoJSON feature {index}: {message}")]
    BadFeature {
        /// 0-based feature index.
        index: usize,
        /// What is wrong.
        message: String,
    },
}

/// One searchable name.
#[derive(Debug, Clone)]
struct NameKey {
    place: usize,
    /// 0 for the official name.
    name_index: usize,
    folded: String,
    /// The significant words, joined by spaces.
    significant: String,
}

/// A searchable set of places.
#[derive(Debug, Clone, Default)]
pub struct Gazetteer {
    places: Vec<Place>,
    keys: Vec<NameKey>,
    config: LocateConfig,
}

impl Gazetteer {
    /// An empty gazetteer.
    pub fn new() -> Gazetteer {
        Gazetteer::default()
    }

    /// The embedded gazetteer (LINZ islands and the curated list), parsed once per process.
    ///
    /// ```
    /// use atoll::gazetteer::Gazetteer;
    /// let g = Gazetteer::embedded();
    /// assert!(g.len() > 900);
    /// let matiu = g.locate("somes").unwrap();
    /// assert_eq!(matiu.name, "Matiu / Somes Island");
    /// assert!((matiu.latitude_deg + 41.258).abs() < 0.01); // degrees, WGS 84
    /// ```
    pub fn embedded() -> Gazetteer {
        static EMBEDDED: OnceLock<Gazetteer> = OnceLock::new();
        EMBEDDED
            .get_or_init(|| {
                let mut g = Gazetteer::new();
                for (label, text) in [
                    ("islands.csv", ISLANDS_CSV),
                    ("curated.csv", CURATED_CSV),
                    ("world.csv", WORLD_CSV),
                ] {
                    match table::parse_places(text, label) {
                        Ok(places) => g.add_places(places),
                        Err(e) => log::error!("embedded gazetteer {label}: {e}"),
                    }
                }
                g
            })
            .clone()
    }

    /// The embedded gazetteer plus a user file (CSV, GeoJSON when the name ends in
    /// `.geojson`/`.json` or the text starts with `{`, or a GeoNames dump, recognised by its 19
    /// tab-separated columns and read line by line: [`geonames`]).
    pub fn with_user_file(path: impl AsRef<Path>) -> Result<Gazetteer, GazetteerError> {
        let mut g = Gazetteer::embedded();
        g.add_user_file(path)?;
        Ok(g)
    }

    /// Adds a user file (see [`Gazetteer::with_user_file`]); returns the number of places added.
    pub fn add_user_file(&mut self, path: impl AsRef<Path>) -> Result<usize, GazetteerError> {
        let path = path.as_ref();
        let shown = path.display().to_string();
        let io = |source| GazetteerError::Io {
            path: shown.clone(),
            source,
        };
        // A GeoNames dump (19 tab-separated columns) is streamed, never read whole.
        let mut file = std::io::BufReader::new(std::fs::File::open(path).map_err(io)?);
        let head = std::io::BufRead::fill_buf(&mut file).map_err(io)?;
        if head.starts_with(b"PK\x03\x04") {
            return Err(GazetteerError::Zipped { path: shown });
        }
        let first_line = head.split(|b| *b == b'\n').next().unwrap_or_default();
        if geonames::is_geonames_line(&String::from_utf8_lossy(first_line)) {
            let label = path
                .file_name()
                .map_or_else(|| shown.clone(), |n| n.to_string_lossy().into_owned());
            let places = geonames::read_geonames(file, &label).map_err(|e| match e {
                GazetteerError::GeoNames { line, message, .. } => GazetteerError::GeoNames {
                    path: shown.clone(),
                    line,
                    message,
                },
                e => e,
            })?;
            let n = places.len();
            self.add_places(places);
            return Ok(n);
        }
        let mut bytes = Vec::new();
        std::io::Read::read_to_end(&mut file, &mut bytes).map_err(io)?;
        let text = String::from_utf8(bytes).map_err(|_| GazetteerError::NotUtf8)?;
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let label = format!("user gazetteer {shown}");
        let is_json = matches!(ext.as_deref(), Some("geojson" | "json"))
            || text
                .trim_start_matches('\u{feff}')
                .trim_start()
                .starts_with('{');
        let places = if is_json {
            features::parse_places(&text, &label)?
        } else {
            table::parse_places(&text, &label)?
        };
        let n = places.len();
        self.add_places(places);
        Ok(n)
    }

    /// Adds places from gazetteer CSV (header names case-insensitive: `name`, `lat`, `lon`
    /// required; `alt_names`, `region`, `west`/`south`/`east`/`north` or `bbox`, `area_m2`,
    /// `source` optional; degrees WGS 84, m²). `source` labels rows without a source.
    ///
    /// ```
    /// use atoll::gazetteer::Gazetteer;
    /// let mut g = Gazetteer::new();
    /// let csv = "Name,Lat,Lon,alt_names\nMotu Iti,-27.2,-109.45,Islote Motu Iti|Motuiti\n";
    /// assert_eq!(g.add_csv(csv.as_bytes(), "my list").unwrap(), 1);
    /// assert_eq!(g.locate("motuiti").unwrap().longitude_deg, -109.45);
    /// ```
    pub fn add_csv<R: Read>(&mut self, reader: R, source: &str) -> Result<usize, GazetteerError> {
        let places = table::parse_places(&read_text(reader)?, source)?;
        let n = places.len();
        self.add_places(places);
        Ok(n)
    }

    /// Adds places from GeoJSON (a FeatureCollection or a Feature; lon/lat WGS 84): Points, and
    /// Polygons/MultiPolygons that also give the bounding box and geodesic area (m²), each with a
    /// `name` property (optional `alt_names`, `region`, `source`).
    ///
    /// ```
    /// use atoll::gazetteer::Gazetteer;
    /// let mut g = Gazetteer::new();
    /// let json = r#"{"type":"Feature","properties":{"name":"Tiny"},
    ///   "geometry":{"type":"Polygon","coordinates":[[[0,0],[0.001,0],[0.001,0.001],[0,0.001],[0,0]]]}}"#;
    /// g.add_geojson(json.as_bytes(), "mine").unwrap();
    /// let area_m2 = g.locate("tiny").unwrap().area_m2.unwrap();
    /// assert!((area_m2 - 12_308.0).abs() < 50.0, "{area_m2}");
    /// ```
    pub fn add_geojson<R: Read>(
        &mut self,
        reader: R,
        source: &str,
    ) -> Result<usize, GazetteerError> {
        let places = features::parse_places(&read_text(reader)?, source)?;
        let n = places.len();
        self.add_places(places);
        Ok(n)
    }

    /// Adds places and indexes their names.
    pub fn add_places(&mut self, places: impl IntoIterator<Item = Place>) {
        for place in places {
            let index = self.places.len();
            for (name_index, name) in place.names().enumerate() {
                let folded = fold_name(name);
                if folded.is_empty() {
                    continue;
                }
                let significant = significant_tokens(&folded).join(" ");
                self.keys.push(NameKey {
                    place: index,
                    name_index,
                    folded,
                    significant,
                });
            }
            self.places.push(place);
        }
    }

    /// Replaces the matching tuning.
    pub fn with_config(mut self, config: LocateConfig) -> Gazetteer {
        self.config = config;
        self
    }

    /// Every place.
    pub fn places(&self) -> &[Place] {
        &self.places
    }

    /// The number of places.
    pub fn len(&self) -> usize {
        self.places.len()
    }

    /// Whether there is no place.
    pub fn is_empty(&self) -> bool {
        self.places.is_empty()
    }

    /// The named place that stands for a GSHHG polygon: a place whose point lies in the polygon's
    /// box and whose area is within `area_factor` of the polygon's (the closest such area).
    ///
    /// ```
    /// use atoll::gazetteer::{coast, Gazetteer};
    /// let hit = coast::index().unwrap().locate(40.6990, -74.0400, 5_000.0).unwrap();
    /// let g = Gazetteer::embedded();
    /// assert_eq!(g.name_of(&hit.polygon, 4.0).unwrap().name, "Ellis Island");
    /// ```
    pub fn name_of(&self, polygon: &coast::CoastPolygon, area_factor: f64) -> Option<&Place> {
        let ratio = |p: &Place| {
            p.area_m2
                .filter(|a| *a > 0.0 && polygon.area_m2 > 0.0)
                .map(|a| (a / polygon.area_m2).ln().abs())
        };
        self.places
            .iter()
            .filter(|p| polygon.box_contains(p.latitude_deg, p.longitude_deg))
            .filter_map(|p| ratio(p).map(|r| (r, p)))
            .filter(|(r, _)| *r <= area_factor.max(1.0).ln())
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, p)| p)
    }

    /// Ranked candidates for a query, best first, at most `limit`, one per place.
    ///
    /// ```
    /// use atoll::gazetteer::{Gazetteer, MatchKind};
    /// let g = Gazetteer::embedded();
    /// let c = g.search("Rabbit Island", 20);
    /// assert!(c.iter().filter(|c| c.kind == MatchKind::Exact).count() >= 7);
    /// assert_eq!(g.search("Libety Island", 1)[0].place.name, "Liberty Island");
    /// ```
    pub fn search(&self, query: &str, limit: usize) -> Vec<Candidate<'_>> {
        let (name_part, region) = split_region(query);
        let q = fold_name(name_part);
        if q.is_empty() || limit == 0 {
            return Vec::new();
        }
        let q_significant = significant_tokens(&q);
        let q_sig_joined = q_significant.join(" ");
        // Best (score, key) per place.
        let mut best: Vec<Option<(f64, MatchKind, usize)>> = vec![None; self.places.len()];
        for (k, key) in self.keys.iter().enumerate() {
            let Some((score, kind)) = self.score(&q, &q_significant, &q_sig_joined, key) else {
                continue;
            };
            if let Some(slot) = best.get_mut(key.place) {
                if slot.is_none_or(|(s, _, _)| score > s) {
                    *slot = Some((score, kind, k));
                }
            }
        }
        let region = region.map(fold_name).filter(|r| !r.is_empty());
        let mut out: Vec<Candidate<'_>> = best
            .iter()
            .enumerate()
            .filter_map(|(p, b)| {
                let (score, kind, k) = (*b)?;
                let place = self.places.get(p)?;
                let key = self.keys.get(k)?;
                if let Some(r) = &region {
                    let in_region = place
                        .region
                        .as_deref()
                        .is_some_and(|pr| fold_name(pr).contains(r.as_str()));
                    if !in_region {
                        return None;
                    }
                }
                let matched = place.names().nth(key.name_index)?.to_string();
                Some(Candidate {
                    place,
                    score,
                    matched,
                    kind,
                })
            })
            .collect();
        out.sort_by(|a, b| {
            b.score
                .total_cmp(&a.score)
                .then(
                    b.place
                        .area_m2
                        .unwrap_or(-1.0)
                        .total_cmp(&a.place.area_m2.unwrap_or(-1.0)),
                )
                .then_with(|| a.place.name.cmp(&b.place.name))
                .then(a.place.latitude_deg.total_cmp(&b.place.latitude_deg))
                .then(a.place.longitude_deg.total_cmp(&b.place.longitude_deg))
        });
        out.truncate(limit);
        out
    }

    /// How well the folded query matches one name.
    fn score(
        &self,
        q: &str,
        q_sig: &[&str],
        q_sig_joined: &str,
        key: &NameKey,
    ) -> Option<(f64, MatchKind)> {
        if key.folded == q {
            let score = if key.name_index == 0 { 1.0 } else { 0.97 };
            return Some((score, MatchKind::Exact));
        }
        let q_len = q.chars().count();
        let key_len = key.folded.chars().count().max(1);
        if q_len >= self.config.min_prefix_len && key.folded.starts_with(q) {
            return Some((0.8 + 0.1 * q_len as f64 / key_len as f64, MatchKind::Prefix));
        }
        if !q_sig.is_empty() {
            let words: Vec<&str> = key.folded.split(' ').collect();
            if q_sig.iter().all(|t| words.contains(t)) {
                let name_sig = key
                    .significant
                    .split(' ')
                    .filter(|w| !w.is_empty())
                    .count()
                    .max(1);
                let covered = (q_sig.len() as f64 / name_sig as f64).min(1.0);
                return Some((0.6 + 0.1 * covered, MatchKind::Token));
            }
        }
        let mut similarity = strsim::normalized_levenshtein(q, &key.folded);
        if !q_sig_joined.is_empty() && !key.significant.is_empty() {
            similarity = similarity.max(strsim::normalized_levenshtein(
                q_sig_joined,
                &key.significant,
            ));
        }
        (similarity >= self.config.fuzzy_min_similarity)
            .then_some((0.5 * similarity, MatchKind::Fuzzy))
    }

    /// The one place a name means: an exact match (the largest by far of several exact
    /// matches), or the only prefix or token match. Several equally good matches give
    /// [`LocateError::Ambiguous`]; only fuzzy matches (or none) give [`LocateError::NotFound`]
    /// with suggestions.
    ///
    /// ```
    /// use atoll::gazetteer::{Gazetteer, LocateError};
    /// let g = Gazetteer::embedded();
    /// assert_eq!(g.locate("MOTITI ISLAND").unwrap().name, "Mōtītī Island");
    /// assert!(matches!(g.locate("Rabbit Island"), Err(LocateError::Ambiguous { .. })));
    /// assert_eq!(g.locate("Rabbit Island, Southland").unwrap().region.as_deref(), Some("Southland"));
    /// match g.locate("Libety Island") {
    ///     Err(LocateError::NotFound { suggestions, .. }) => assert!(suggestions[0].starts_with("Liberty Island")),
    ///     other => panic!("{other:?}"),
    /// }
    /// ```
    pub fn locate(&self, query: &str) -> Result<&Place, LocateError> {
        let candidates = self.search(query, usize::MAX);
        let listed = self.config.max_listed.max(1);
        let Some(best) = candidates.first() else {
            return Err(LocateError::NotFound {
                query: query.to_string(),
                suggestions: Vec::new(),
            });
        };
        if best.kind == MatchKind::Fuzzy {
            return Err(LocateError::NotFound {
                query: query.to_string(),
                suggestions: self
                    .suggestions(&candidates, listed)
                    .iter()
                    .map(|c| c.place.describe())
                    .collect(),
            });
        }
        let same_kind: Vec<&Candidate<'_>> =
            candidates.iter().filter(|c| c.kind == best.kind).collect();
        if best.kind == MatchKind::Exact {
            // One exact match far larger than every other wins ("North Island" is the mainland,
            // not the 7.5 ha rock); otherwise the best-scoring exact matches must be unique.
            let mut by_area: Vec<f64> = same_kind
                .iter()
                .map(|c| c.place.area_m2.unwrap_or(0.0))
                .collect();
            by_area.sort_by(|a, b| b.total_cmp(a));
            if let [largest, next, ..] = by_area.as_slice() {
                if *largest >= self.config.dominance_area_ratio * *next {
                    if let Some(c) = same_kind.iter().find(|c| c.place.area_m2 == Some(*largest)) {
                        return Ok(c.place);
                    }
                }
            }
            let top: Vec<&&Candidate<'_>> = same_kind
                .iter()
                .filter(|c| c.score >= best.score - 1e-12)
                .collect();
            if let [only] = top.as_slice() {
                return Ok(only.place);
            }
        } else if let [only] = same_kind.as_slice() {
            return Ok(only.place);
        }
        Err(LocateError::Ambiguous {
            query: query.to_string(),
            candidates: same_kind
                .iter()
                .take(listed)
                .map(|c| c.place.describe())
                .collect(),
        })
    }
}

impl Gazetteer {
    /// The fuzzy candidates worth suggesting: within [`LocateConfig::suggestion_margin`] of the
    /// best score, ranked by name similarity (to the percent) and then by island size, largest
    /// first, at most `listed`.
    fn suggestions<'a, 'b>(
        &self,
        candidates: &'b [Candidate<'a>],
        listed: usize,
    ) -> Vec<&'b Candidate<'a>> {
        let Some(best) = candidates.first() else {
            return Vec::new();
        };
        let floor = best.score - self.config.suggestion_margin - 1e-12;
        let mut kept: Vec<&Candidate<'_>> =
            candidates.iter().filter(|c| c.score >= floor).collect();
        // Fuzzy scores are half the similarity: 200 × score is the similarity in percent.
        kept.sort_by(|a, b| {
            let percent = |c: &Candidate<'_>| (200.0 * c.score).round() as i64;
            percent(b).cmp(&percent(a)).then(
                b.place
                    .area_m2
                    .unwrap_or(-1.0)
                    .total_cmp(&a.place.area_m2.unwrap_or(-1.0)),
            )
        });
        kept.truncate(listed);
        kept
    }
}

/// `"Rabbit Island, Southland"` → (`"Rabbit Island"`, `Some("Southland")`).
fn split_region(query: &str) -> (&str, Option<&str>) {
    match query.split_once(',') {
        Some((name, region)) if !region.trim().is_empty() => (name, Some(region.trim())),
        Some((name, _)) => (name, None),
        None => (query, None),
    }
}

fn read_text<R: Read>(mut reader: R) -> Result<String, GazetteerError> {
    let mut bytes = Vec::new();
    reader
        .read_to_end(&mut bytes)
        .map_err(|source| GazetteerError::Io {
            path: "(reader)".into(),
            source,
        })?;
    String::from_utf8(bytes).map_err(|_| GazetteerError::NotUtf8)
}

#[cfg(test)]
mod tests;
