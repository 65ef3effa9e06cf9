//! The coordinate reference systems a reference outline may come in, and their exact conversion
//! to WGS 84 longitude/latitude.
//!
//! Supported: WGS 84 geographic (EPSG:4326, and NAD83 EPSG:4269 / NZGD2000 EPSG:4167 read as
//! WGS 84), WGS 84 / UTM (EPSG:326zz, 327zz), NZGD2000 / New Zealand Transverse Mercator 2000
//! (EPSG:2193) and NAD83 / New York Long Island (ftUS) (EPSG:2263).
//!
//! **Datums.** NAD83 and NZGD2000 are taken as WGS 84. PROJ does the same for these codes (its
//! default operations "NAD83 to WGS 84 (1)" and "NZGD2000 to WGS 84 (1)" are null
//! transformations); the true difference today is about 1–2 m for NAD83(2011) and well under a
//! metre for NZGD2000, which is below the accuracy of any reconstructed coastline. GRS 80 and
//! WGS 84 differ by 0.1 mm in their semi-minor axes, so the projections below are exact to
//! that level.
//!
//! **Projections.** UTM and NZTM are the ellipsoidal transverse Mercator of [`crate::method::utm`]
//! (Krüger series to 6th order, nanometre accuracy); NZTM uses the same series shifted to its
//! central meridian 173° E and false origin (1 600 000 m, 10 000 000 m), k0 = 0.9996. EPSG:2263
//! is the Lambert Conformal Conic (2SP) of [`lcc`] in US survey feet (1 ft = 1200/3937 m).
//!
//! **Any other CRS** needs PROJ: built with the cargo feature `proj`
//! (`cargo build --release --features proj`; PROJ is compiled from source, which needs cmake, a
//! C++ compiler, sqlite3 and libsqlite3-dev), [`Crs::from_epsg`] and [`Crs::from_prj_wkt`] hand
//! every code or WKT the list above lacks to PROJ (`Crs::Proj`, module `proj`), and the
//! conversions go through PROJ's database. The CRSs above keep their pure-Rust conversion in
//! both builds; the two agree to well under a millimetre (tests/crs_proj.rs). Without the
//! feature such a CRS is refused with [`CrsError::UnsupportedEpsg`] or
//! [`CrsError::UnrecognisedWkt`], which say so.
//!
//! **Products.** The rasters and the point cloud are written in a projected CRS in metres with
//! an EPSG code ([`Crs::for_products`]); geographic CRSs and feet are refused there.
//!
//! ```
//! use atoll::method::crs::Crs;
//! // Liberty Island in EPSG:2263 (US survey feet) → WGS 84 degrees (PROJ 9.4 / pyproj 3.7).
//! let crs = Crs::from_epsg(2263).unwrap();
//! let (lon, lat) = crs.to_lonlat(971_909.004_806, 190_373.715_116);
//! assert!((lon + 74.0445).abs() < 1e-8 && (lat - 40.6892).abs() < 1e-8);
//! ```

pub mod lcc;
#[cfg(feature = "proj")]
pub mod proj;
pub mod wkt;

use crate::method::utm::{self, UtmZone};
use lcc::Lcc2sp;

/// One US survey foot, metres.
pub const US_SURVEY_FOOT_M: f64 = 1200.0 / 3937.0;

/// The cone of NAD83 / New York Long Island: EPSG:2263's projection with its offsets in metres
/// (EPSG:2263 is it in US survey feet, EPSG:32118 in metres).
pub const NY_LONG_ISLAND: Lcc2sp = Lcc2sp {
    lat1_deg: 41.0 + 2.0 / 60.0,
    lat2_deg: 40.0 + 40.0 / 60.0,
    lat0_deg: 40.0 + 10.0 / 60.0,
    lon0_deg: -74.0,
    false_easting_m: 300_000.0,
    false_northing_m: 0.0,
};

/// NZTM central meridian, degrees east.
const NZTM_LON0_DEG: f64 = 173.0;
/// NZTM false easting, metres.
const NZTM_FALSE_EASTING_M: f64 = 1_600_000.0;
/// The UTM zone whose series NZTM borrows (59 S: central meridian 171° E, false northing 10 000 km
/// as NZTM's); only the central meridian and false easting differ.
const NZTM_CARRIER: UtmZone = UtmZone {
    number: 59,
    north: false,
};

/// A supported coordinate reference system.
#[derive(Debug, Clone, PartialEq)]
pub enum Crs {
    /// WGS 84 longitude/latitude in degrees (EPSG:4326 in x = longitude order, OGC CRS84).
    Wgs84LonLat,
    /// WGS 84 / UTM, metres.
    Utm(UtmZone),
    /// NZGD2000 / New Zealand Transverse Mercator 2000 (EPSG:2193), metres.
    Nztm2193,
    /// NAD83 / New York Long Island (ftUS) (EPSG:2263), US survey feet.
    NyLongIsland2263,
    /// Any other CRS, through PROJ (cargo feature `proj`).
    #[cfg(feature = "proj")]
    Proj(Box<proj::ProjCrs>),
}

/// What building atoll with PROJ takes, for messages.
const NEEDS_PROJ: &str = "build atoll with the `proj` feature for any CRS (cargo build --release --features proj; it compiles PROJ, which needs cmake, a C++ compiler, sqlite3 and libsqlite3-dev)";

/// A CRS that is not supported, or a `.prj` that names none.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CrsError {
    /// An EPSG code outside the pure-Rust set, in a build without PROJ.
    #[error("EPSG:{0} is not one of the CRSs this build converts without PROJ (EPSG:4326, also 4269, 4167; 326zz/327zz, WGS 84 / UTM; 2193, NZTM; 2263, NY Long Island ftUS): {NEEDS_PROJ}, or reproject the file to EPSG:4326 (ogr2ogr -t_srs EPSG:4326)")]
    UnsupportedEpsg(u32),
    /// WKT that names no supported CRS (in a build without PROJ).
    #[error("the CRS {0:?} is not one this build recognises without PROJ; name the CRS by its EPSG code instead, {NEEDS_PROJ}, or reproject the file to EPSG:4326 (ogr2ogr -t_srs EPSG:4326)")]
    UnrecognisedWkt(String),
    /// PROJ could not resolve or convert the CRS.
    #[cfg(feature = "proj")]
    #[error(transparent)]
    Proj(#[from] proj::ProjCrsError),
    /// A geographic CRS where the products need a projection.
    #[error("{0} is geographic (degrees); the rasters and the point cloud need a projected CRS in metres, e.g. the site's UTM zone or a national grid such as EPSG:32118")]
    Geographic(String),
    /// A projected CRS whose unit is not the metre.
    #[error("{crs} is in units of {unit_m} m, not metres; the rasters and the point cloud are written in metres: choose a metre CRS (e.g. EPSG:32118 instead of 2263)")]
    NotMetres {
        /// The CRS, in words.
        crs: String,
        /// Metres per unit.
        unit_m: f64,
    },
    /// A CRS without an EPSG code where one is needed (the GeoTIFF keys name it).
    #[error("{0} has no EPSG code; the products name their CRS by EPSG code: give one as EPSG:N")]
    NoEpsg(String),
    /// Text that is not `EPSG:N`.
    #[error("{0:?} is not a CRS code; write EPSG:N, e.g. EPSG:2193")]
    BadCode(String),
}

impl Crs {
    /// The CRS of an EPSG code.
    ///
    /// ```
    /// use atoll::method::crs::Crs;
    /// assert_eq!(Crs::from_epsg(2193), Ok(Crs::Nztm2193));
    /// assert!(Crs::from_epsg(999_999).is_err()); // no such code, with or without PROJ
    /// ```
    ///
    /// Codes outside the pure-Rust list go to PROJ with the `proj` feature and are refused
    /// ([`CrsError::UnsupportedEpsg`]) without it.
    pub fn from_epsg(epsg: u32) -> Result<Crs, CrsError> {
        match epsg {
            4326 | 4269 | 4167 | 4979 => Ok(Crs::Wgs84LonLat),
            2193 => Ok(Crs::Nztm2193),
            2263 => Ok(Crs::NyLongIsland2263),
            _ => match UtmZone::from_epsg(epsg) {
                Some(zone) => Ok(Crs::Utm(zone)),
                None => {
                    Crs::through_proj(&format!("EPSG:{epsg}"), || CrsError::UnsupportedEpsg(epsg))
                }
            },
        }
    }

    /// `definition` resolved by PROJ (feature `proj`); without the feature, `refused()`.
    #[cfg(feature = "proj")]
    fn through_proj(
        definition: &str,
        _refused: impl FnOnce() -> CrsError,
    ) -> Result<Crs, CrsError> {
        Ok(Crs::Proj(Box::new(proj::ProjCrs::new(definition)?)))
    }

    /// `definition` resolved by PROJ (feature `proj`); without the feature, `refused()`.
    #[cfg(not(feature = "proj"))]
    fn through_proj(
        _definition: &str,
        refused: impl FnOnce() -> CrsError,
    ) -> Result<Crs, CrsError> {
        Err(refused())
    }

    /// The CRS of an EPSG code in the pure-Rust list.
    fn builtin_epsg(epsg: u32) -> Option<Crs> {
        match UtmZone::from_epsg(epsg) {
            Some(zone) => Some(Crs::Utm(zone)),
            None => match epsg {
                4326 | 4269 | 4167 | 4979 | 2193 | 2263 => Crs::from_epsg(epsg).ok(),
                _ => None,
            },
        }
    }

    /// Parses `EPSG:N` (case-insensitive; a bare number is accepted too).
    ///
    /// ```
    /// use atoll::method::crs::Crs;
    /// assert_eq!(Crs::parse_code("epsg:2263"), Ok(Crs::NyLongIsland2263));
    /// ```
    pub fn parse_code(code: &str) -> Result<Crs, CrsError> {
        let t = code.trim();
        let digits = t
            .get(..5)
            .filter(|p| p.eq_ignore_ascii_case("epsg:"))
            .map_or(t, |_| &t[5..]);
        let n: u32 = digits
            .parse()
            .map_err(|_| CrsError::BadCode(code.to_string()))?;
        Crs::from_epsg(n)
    }

    /// The EPSG code (4326 for [`Crs::Wgs84LonLat`]); `None` for a WKT without one.
    ///
    /// ```
    /// use atoll::method::crs::Crs;
    /// assert_eq!(Crs::NyLongIsland2263.epsg(), Some(2263));
    /// ```
    pub fn epsg(&self) -> Option<u32> {
        match self {
            Crs::Wgs84LonLat => Some(4326),
            Crs::Utm(z) => Some(z.epsg()),
            Crs::Nztm2193 => Some(2193),
            Crs::NyLongIsland2263 => Some(2263),
            #[cfg(feature = "proj")]
            Crs::Proj(p) => p.epsg,
        }
    }

    /// The CRS in words for messages and reports: `EPSG:2193 (NZGD2000 / …)`, or its name alone
    /// when it has no EPSG code.
    ///
    /// ```
    /// use atoll::method::crs::Crs;
    /// assert_eq!(Crs::Wgs84LonLat.label(), "EPSG:4326 (WGS 84)");
    /// ```
    pub fn label(&self) -> String {
        match self.epsg() {
            Some(code) => format!("EPSG:{code} ({})", self.name()),
            None => format!("{} (no EPSG code)", self.name()),
        }
    }

    /// Its WKT 1 (GDAL flavour), for a LAS WKT VLR or a QGIS project.
    ///
    /// ```
    /// use atoll::method::crs::Crs;
    /// assert!(Crs::Nztm2193.wkt().ends_with(r#"AUTHORITY["EPSG","2193"]]"#));
    /// ```
    pub fn wkt(&self) -> String {
        match self {
            Crs::Wgs84LonLat => wkt::WGS84_WKT.to_string(),
            Crs::Utm(z) => z.wkt(),
            Crs::Nztm2193 => wkt::NZTM_2193_WKT.to_string(),
            Crs::NyLongIsland2263 => wkt::NY_LONG_ISLAND_2263_WKT.to_string(),
            #[cfg(feature = "proj")]
            Crs::Proj(p) => p.wkt.clone(),
        }
    }

    /// Its PROJ string where atoll knows one without PROJ (for QGIS, which reads the WKT first);
    /// `None` for a CRS resolved by PROJ.
    pub fn proj4(&self) -> Option<String> {
        match self {
            Crs::Wgs84LonLat => Some(wkt::WGS84_PROJ4.to_string()),
            Crs::Utm(z) => Some(format!(
                "+proj=utm +zone={}{} +datum=WGS84 +units=m +no_defs",
                z.number,
                if z.north { "" } else { " +south" }
            )),
            Crs::Nztm2193 => Some(wkt::NZTM_2193_PROJ4.to_string()),
            Crs::NyLongIsland2263 => Some(wkt::NY_LONG_ISLAND_2263_PROJ4.to_string()),
            #[cfg(feature = "proj")]
            Crs::Proj(_) => None,
        }
    }

    /// Whether its coordinates are longitude/latitude degrees.
    pub fn is_geographic(&self) -> bool {
        match self {
            Crs::Wgs84LonLat => true,
            #[cfg(feature = "proj")]
            Crs::Proj(p) => p.geographic,
            _ => false,
        }
    }

    /// Metres per unit of its projected axes; `None` for a geographic CRS.
    ///
    /// ```
    /// use atoll::method::crs::{Crs, US_SURVEY_FOOT_M};
    /// assert_eq!(Crs::NyLongIsland2263.unit_m(), Some(US_SURVEY_FOOT_M));
    /// ```
    pub fn unit_m(&self) -> Option<f64> {
        match self {
            Crs::Wgs84LonLat => None,
            Crs::Utm(_) | Crs::Nztm2193 => Some(1.0),
            Crs::NyLongIsland2263 => Some(US_SURVEY_FOOT_M),
            #[cfg(feature = "proj")]
            Crs::Proj(p) => p.unit_m,
        }
    }

    /// This CRS if the products (rasters, point cloud) can be written in it: projected, in
    /// metres, with an EPSG code.
    ///
    /// ```
    /// use atoll::method::crs::{Crs, CrsError};
    /// assert!(Crs::Nztm2193.for_products().is_ok());
    /// assert!(matches!(Crs::Wgs84LonLat.for_products(), Err(CrsError::Geographic(_))));
    /// assert!(matches!(Crs::NyLongIsland2263.for_products(), Err(CrsError::NotMetres { .. })));
    /// ```
    pub fn for_products(self) -> Result<Crs, CrsError> {
        let unit_m = self
            .unit_m()
            .ok_or_else(|| CrsError::Geographic(self.label()))?;
        if (unit_m - 1.0).abs() > 1e-12 {
            return Err(CrsError::NotMetres {
                crs: self.label(),
                unit_m,
            });
        }
        if self.epsg().is_none() {
            return Err(CrsError::NoEpsg(self.label()));
        }
        Ok(self)
    }

    /// The CRS's name as EPSG spells it.
    ///
    /// ```
    /// use atoll::method::crs::Crs;
    /// assert_eq!(Crs::Nztm2193.name(), "NZGD2000 / New Zealand Transverse Mercator 2000");
    /// ```
    pub fn name(&self) -> String {
        match self {
            Crs::Wgs84LonLat => "WGS 84".to_string(),
            Crs::Utm(z) => z.name(),
            Crs::Nztm2193 => "NZGD2000 / New Zealand Transverse Mercator 2000".to_string(),
            Crs::NyLongIsland2263 => "NAD83 / New York Long Island (ftUS)".to_string(),
            #[cfg(feature = "proj")]
            Crs::Proj(p) => p.name.clone(),
        }
    }

    /// Recognises the CRS of a `.prj` file (ESRI or OGC WKT 1, or WKT 2) by its EPSG authority
    /// or by the names ESRI and GDAL write, e.g. `NZGD_2000_New_Zealand_Transverse_Mercator`,
    /// `NAD_1983_StatePlane_New_York_Long_Island_FIPS_3104_Feet`, `WGS_1984_UTM_Zone_18N` or a
    /// bare `GEOGCS["GCS_WGS_1984", …]`.
    ///
    /// ```
    /// use atoll::method::crs::Crs;
    /// let prj = r#"PROJCS["WGS_1984_UTM_Zone_18N",GEOGCS["GCS_WGS_1984",DATUM["D_WGS_1984",SPHEROID["WGS_1984",6378137.0,298.257223563]],PRIMEM["Greenwich",0.0],UNIT["Degree",0.0174532925199433]],PROJECTION["Transverse_Mercator"],PARAMETER["False_Easting",500000.0],PARAMETER["False_Northing",0.0],PARAMETER["Central_Meridian",-75.0],PARAMETER["Scale_Factor",0.9996],PARAMETER["Latitude_Of_Origin",0.0],UNIT["Meter",1.0]]"#;
    /// assert_eq!(Crs::from_prj_wkt(prj).unwrap().epsg(), Some(32618));
    /// ```
    ///
    /// A WKT none of these match goes to PROJ with the `proj` feature (any projection PROJ reads)
    /// and is refused ([`CrsError::UnrecognisedWkt`]) without it.
    pub fn from_prj_wkt(wkt: &str) -> Result<Crs, CrsError> {
        match Crs::recognise_wkt(wkt) {
            Ok(crs) => Ok(crs),
            Err(refused) => Crs::through_proj(wkt.trim(), || refused),
        }
    }

    /// [`Crs::from_prj_wkt`] without PROJ.
    fn recognise_wkt(wkt: &str) -> Result<Crs, CrsError> {
        let upper = wkt.to_ascii_uppercase();
        let flat: String = upper
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect();
        let projected =
            upper.trim_start().starts_with("PROJCS") || upper.trim_start().starts_with("PROJCRS");
        let head = leading_name(wkt).unwrap_or_default();
        let unrecognised = || CrsError::UnrecognisedWkt(head.clone());
        // An outermost EPSG authority names the CRS itself (inner ones name datum, units…).
        if let Some(code) = outer_epsg(&upper) {
            if let Some(crs) = Crs::builtin_epsg(code) {
                return Ok(crs);
            }
        }
        if !projected {
            let geographic = [
                "WGS_1984",
                "WGS_84",
                "WGS84",
                "NAD83",
                "NAD_1983",
                "NZGD2000",
                "NZGD_2000",
                "GRS_1980",
                "GRS80",
            ];
            return if geographic.iter().any(|g| flat.contains(g)) {
                Ok(Crs::Wgs84LonLat)
            } else {
                Err(unrecognised())
            };
        }
        if flat.contains("NEW_ZEALAND_TRANSVERSE_MERCATOR") {
            return Ok(Crs::Nztm2193);
        }
        if flat.contains("NEW_YORK_LONG_ISLAND") {
            let feet = flat.contains("FEET") || flat.contains("FOOT") || flat.contains("FTUS");
            return if feet {
                Ok(Crs::NyLongIsland2263)
            } else {
                Err(unrecognised())
            };
        }
        if let Some(pos) = flat.find("UTM_ZONE_") {
            let rest = &flat[pos + 9..];
            let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
            let hemi = rest[digits.len()..].chars().next();
            let wgs =
                flat.contains("WGS_1984") || flat.contains("WGS_84") || flat.contains("WGS84");
            if let (Ok(number), Some(h @ ('N' | 'S')), true) = (digits.parse::<u8>(), hemi, wgs) {
                if (1..=60).contains(&number) {
                    return Ok(Crs::Utm(UtmZone {
                        number,
                        north: h == 'N',
                    }));
                }
            }
        }
        Err(unrecognised())
    }

    /// Projected (or geographic) coordinates in this CRS's units → WGS 84 longitude and latitude,
    /// degrees. For [`Crs::Wgs84LonLat`] the input is returned as is. Through PROJ, a point PROJ
    /// cannot convert gives NaN.
    ///
    /// ```
    /// use atoll::method::crs::Crs;
    /// // Matiu/Somes Island, Wellington, in NZTM metres (PROJ 9.4 / pyproj 3.7).
    /// let (lon, lat) = Crs::Nztm2193.to_lonlat(1_756_456.900_611, 5_430_886.669_093);
    /// assert!((lon - 174.8676).abs() < 1e-8 && (lat + 41.2583).abs() < 1e-8);
    /// ```
    pub fn to_lonlat(&self, x: f64, y: f64) -> (f64, f64) {
        match self {
            Crs::Wgs84LonLat => (x, y),
            Crs::Utm(zone) => {
                let (lat, lon) = utm::from_utm(x, y, *zone);
                (lon, lat)
            }
            Crs::Nztm2193 => {
                let carrier_e = x - NZTM_FALSE_EASTING_M + utm::UTM_FALSE_EASTING_M;
                let (lat, lon) = utm::from_utm(carrier_e, y, NZTM_CARRIER);
                let shift = NZTM_LON0_DEG - NZTM_CARRIER.central_meridian_deg();
                (lon + shift, lat)
            }
            Crs::NyLongIsland2263 => {
                NY_LONG_ISLAND.inverse(x * US_SURVEY_FOOT_M, y * US_SURVEY_FOOT_M)
            }
            #[cfg(feature = "proj")]
            Crs::Proj(p) => p.to_lonlat(x, y),
        }
    }

    /// WGS 84 longitude and latitude (degrees) → coordinates in this CRS's units: the inverse of
    /// [`Crs::to_lonlat`].
    ///
    /// ```
    /// use atoll::method::crs::Crs;
    /// let (x, y) = Crs::NyLongIsland2263.from_lonlat(-74.0445, 40.6892); // US survey feet
    /// assert!((x - 971_909.004_806).abs() < 0.003 && (y - 190_373.715_116).abs() < 0.003);
    /// ```
    pub fn from_lonlat(&self, lon_deg: f64, lat_deg: f64) -> (f64, f64) {
        match self {
            Crs::Wgs84LonLat => (lon_deg, lat_deg),
            Crs::Utm(zone) => utm::to_utm(lat_deg, lon_deg, *zone),
            Crs::Nztm2193 => {
                let shift = NZTM_LON0_DEG - NZTM_CARRIER.central_meridian_deg();
                let (e, n) = utm::to_utm(lat_deg, lon_deg - shift, NZTM_CARRIER);
                (e - utm::UTM_FALSE_EASTING_M + NZTM_FALSE_EASTING_M, n)
            }
            Crs::NyLongIsland2263 => {
                let (e, n) = NY_LONG_ISLAND.forward(lon_deg, lat_deg);
                (e / US_SURVEY_FOOT_M, n / US_SURVEY_FOOT_M)
            }
            #[cfg(feature = "proj")]
            Crs::Proj(p) => p.from_lonlat(lon_deg, lat_deg),
        }
    }
}

/// The first quoted string of a WKT (the CRS name), for messages.
fn leading_name(wkt: &str) -> Option<String> {
    let start = wkt.find('"')? + 1;
    let len = wkt[start..].find('"')?;
    Some(wkt[start..start + len].to_string())
}

/// The EPSG code of the outermost `AUTHORITY["EPSG","N"]` (WKT 1) or `ID["EPSG",N]` (WKT 2):
/// the one just before the final closing bracket.
fn outer_epsg(upper: &str) -> Option<u32> {
    let body = upper.trim_end().strip_suffix(']')?;
    let pos = body.rfind("AUTHORITY[").or_else(|| body.rfind("ID["))?;
    let tail = &body[pos..];
    // Only the outermost if nothing but the closing of this authority follows.
    if tail.matches(']').count() != 1 {
        return None;
    }
    let code: String = tail
        .split(',')
        .nth(1)?
        .chars()
        .filter(char::is_ascii_digit)
        .collect();
    if !tail.contains("EPSG") {
        return None;
    }
    code.parse().ok()
}

#[cfg(test)]
mod tests;
