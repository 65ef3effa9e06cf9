//! Any CRS through PROJ (cargo feature `proj`): an EPSG code or a WKT (1 or 2, ESRI or OGC) that
//! PROJ's database resolves, converted to and from WGS 84 longitude/latitude by PROJ's own
//! operation ("EPSG:4326", axes normalised to easting/northing and longitude/latitude).
//!
//! A [`ProjCrs`] is a plain description (its definition, EPSG code, name, WKT 1, kind and unit),
//! read once from PROJ when it is created, so it can be cloned, compared and sent between
//! threads; a PROJ object is not `Send`, so each thread keeps its own transformations, created
//! on first use and cached by definition ([`convert`]).

use std::cell::RefCell;
use std::collections::HashMap;

use ::proj::wkt::WktVersion;
use ::proj::Proj;

/// A CRS PROJ resolved, described for the rest of atoll.
#[derive(Debug, Clone, PartialEq)]
pub struct ProjCrs {
    /// What PROJ was given: `EPSG:N` or the WKT as read.
    pub definition: String,
    /// The EPSG code, where the CRS has one in its definition.
    pub epsg: Option<u32>,
    /// The CRS's name as PROJ gives it, e.g. `NAD83 / New York Long Island`.
    pub name: String,
    /// Its WKT 1 (GDAL flavour), as PROJ writes it.
    pub wkt: String,
    /// Degrees of longitude/latitude (a geographic CRS) rather than a projection.
    pub geographic: bool,
    /// Metres per unit of the projected axes (1 for metres, 1200/3937 for US survey feet);
    /// `None` for a geographic CRS.
    pub unit_m: Option<f64>,
}

/// PROJ could not make sense of a CRS, or of a conversion to WGS 84.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("PROJ cannot use {definition}: {reason}")]
pub struct ProjCrsError {
    /// The definition given (shortened when it is a long WKT).
    pub definition: String,
    /// PROJ's reason.
    pub reason: String,
}

fn error(definition: &str, reason: impl ToString) -> ProjCrsError {
    let short: String = definition.chars().take(80).collect();
    let definition = if short.len() < definition.len() {
        format!("{short}…")
    } else {
        short
    };
    ProjCrsError {
        definition,
        reason: reason.to_string(),
    }
}

impl ProjCrs {
    /// Resolves `definition` (`EPSG:N`, a WKT, anything `proj_create` takes) with PROJ's
    /// database, and checks that PROJ can convert it to WGS 84.
    pub fn new(definition: &str) -> Result<ProjCrs, ProjCrsError> {
        let crs = Proj::new(definition).map_err(|e| error(definition, e))?;
        let json = crs
            .to_projjson(Some(false), None, None)
            .map_err(|e| error(definition, e))?;
        let json: serde_json::Value =
            serde_json::from_str(&json).map_err(|e| error(definition, e))?;
        // A BoundCRS (a WKT with TOWGS84) describes its source CRS.
        let body = json.get("source_crs").unwrap_or(&json);
        let kind = body.get("type").and_then(|t| t.as_str()).unwrap_or("");
        let geographic = matches!(kind, "GeographicCRS" | "GeodeticCRS");
        if !(geographic || kind == "ProjectedCRS") {
            return Err(error(
                definition,
                format!("it is a {kind}, not a geographic or projected CRS"),
            ));
        }
        let epsg = [&json, body]
            .iter()
            .filter_map(|v| v.get("id"))
            .find(|id| id.get("authority").and_then(|a| a.as_str()) == Some("EPSG"))
            .and_then(|id| id.get("code"))
            .and_then(|c| {
                c.as_u64()
                    .or_else(|| c.as_str().and_then(|s| s.parse().ok()))
            })
            .and_then(|c| u32::try_from(c).ok());
        let name = body
            .get("name")
            .and_then(|n| n.as_str())
            .unwrap_or("unnamed CRS")
            .to_string();
        let unit_m = if geographic {
            None
        } else {
            let unit = body.pointer("/coordinate_system/axis/0/unit");
            Some(unit.map_or(Ok(1.0), unit_in_metres).map_err(|u| {
                error(
                    definition,
                    format!("its axis unit {u} is not a length PROJ describes"),
                )
            })?)
        };
        let wkt = crs
            .as_wkt(Some(WktVersion::Wkt1_Gdal), None)
            .map(|w| one_line(&w))
            .map_err(|e| error(definition, e))?;
        let described = ProjCrs {
            definition: definition.to_string(),
            epsg,
            name,
            wkt,
            geographic,
            unit_m,
        };
        // Fail here, not at the first point, when no operation to WGS 84 exists.
        with_transform(&described.definition, Direction::ToLonLat, |_| ())?;
        Ok(described)
    }

    /// Coordinates in this CRS's units → WGS 84 longitude and latitude, degrees; NaN where PROJ
    /// cannot convert the point (outside the projection's domain).
    pub fn to_lonlat(&self, x: f64, y: f64) -> (f64, f64) {
        convert(&self.definition, Direction::ToLonLat, x, y)
    }

    /// WGS 84 longitude and latitude (degrees) → coordinates in this CRS's units; NaN where PROJ
    /// cannot convert the point.
    pub fn from_lonlat(&self, lon_deg: f64, lat_deg: f64) -> (f64, f64) {
        convert(&self.definition, Direction::FromLonLat, lon_deg, lat_deg)
    }
}

/// PROJ's multi-line WKT on one line: line breaks and their indentation outside quoted names
/// removed (the crate cannot ask PROJ for `MULTILINE=NO`).
fn one_line(wkt: &str) -> String {
    let mut out = String::with_capacity(wkt.len());
    let mut quoted = false;
    let mut chars = wkt.chars().peekable();
    while let Some(c) = chars.next() {
        if c == '"' {
            quoted = !quoted;
        }
        if c == '\n' && !quoted {
            while chars.next_if(|n| *n == ' ').is_some() {}
            continue;
        }
        out.push(c);
    }
    out
}

/// Metres per unit of a PROJJSON `unit` (a name or an object with a conversion factor).
fn unit_in_metres(unit: &serde_json::Value) -> Result<f64, String> {
    match unit {
        serde_json::Value::String(s) => match s.as_str() {
            "metre" => Ok(1.0),
            "US survey foot" => Ok(super::US_SURVEY_FOOT_M),
            "foot" => Ok(0.3048),
            other => Err(format!("{other:?}")),
        },
        obj => {
            let linear = obj.get("type").and_then(|t| t.as_str()) == Some("LinearUnit");
            obj.get("conversion_factor")
                .and_then(|f| f.as_f64())
                .filter(|_| linear)
                .ok_or_else(|| obj.to_string())
        }
    }
}

/// Which way a cached transformation goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Direction {
    ToLonLat,
    FromLonLat,
}

thread_local! {
    /// This thread's PROJ transformations, by CRS definition and direction.
    static TRANSFORMS: RefCell<HashMap<(String, Direction), Proj>> = RefCell::new(HashMap::new());
}

/// Runs `f` on this thread's transformation of `definition` (created on first use).
fn with_transform<R>(
    definition: &str,
    direction: Direction,
    f: impl FnOnce(&Proj) -> R,
) -> Result<R, ProjCrsError> {
    TRANSFORMS.with(|cache| {
        let mut cache = cache.borrow_mut();
        let key = (definition.to_string(), direction);
        if !cache.contains_key(&key) {
            let p = match direction {
                Direction::ToLonLat => Proj::new_known_crs(definition, "EPSG:4326", None),
                Direction::FromLonLat => Proj::new_known_crs("EPSG:4326", definition, None),
            }
            .map_err(|e| error(definition, format!("no conversion to WGS 84 ({e})")))?;
            cache.insert(key.clone(), p);
        }
        Ok(f(&cache[&key]))
    })
}

/// One point through this thread's transformation; NaN where PROJ fails.
fn convert(definition: &str, direction: Direction, x: f64, y: f64) -> (f64, f64) {
    let nan = (f64::NAN, f64::NAN);
    with_transform(definition, direction, |p| p.convert((x, y)).unwrap_or(nan)).unwrap_or(nan)
}
