//! WGS 84 Universal Transverse Mercator (UTM), EPSG 326zz (north) and 327zz (south).
//!
//! The projection is the ellipsoidal transverse Mercator by Krüger's series in the third
//! flattening `n`, carried to 6th order as in Karney (2011), "Transverse Mercator with an accuracy
//! of a few nanometers", J. Geodesy 85:475–485 (the method of GeographicLib's
//! `TransverseMercator` and of PROJ's `tmerc`). Its error is a few nanometres within 3900 km of the
//! central meridian, so it is exact for any practical purpose within a zone and well beyond it.
//! Written here in pure Rust (≈100 lines) rather than through a projection crate: the series is
//! short, fully specified in the paper and checked below against PROJ values.
//!
//! ```
//! use atoll::method::utm::{from_utm, to_utm, zone_for};
//! // Liberty Island, New York (WGS 84 degrees) → WGS 84 / UTM zone 18N (EPSG:32618), metres.
//! let zone = zone_for(40.6892, -74.0445);
//! assert_eq!(zone.epsg(), 32618);
//! let (e, n) = to_utm(40.6892, -74.0445, zone);
//! assert!((e - 580_735.870_703).abs() < 1e-4 && (n - 4_504_695.165_219).abs() < 1e-4);
//! let (lat, lon) = from_utm(e, n, zone);
//! assert!((lat - 40.6892).abs() < 1e-11 && (lon + 74.0445).abs() < 1e-11);
//! ```

use crate::method::geodesy::{WGS84_A_M, WGS84_F};

/// UTM central scale factor.
pub const UTM_K0: f64 = 0.9996;
/// UTM false easting, metres.
pub const UTM_FALSE_EASTING_M: f64 = 500_000.0;
/// UTM false northing of the southern zones, metres.
pub const UTM_FALSE_NORTHING_SOUTH_M: f64 = 10_000_000.0;

/// A UTM zone on WGS 84: number 1..=60 and hemisphere.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub struct UtmZone {
    /// Zone number, 1..=60.
    pub number: u8,
    /// True for the northern hemisphere (false northing 0), false for the southern (10 000 km).
    pub north: bool,
}

impl UtmZone {
    /// The EPSG code of "WGS 84 / UTM zone NNx": 32600 + zone (north) or 32700 + zone (south).
    ///
    /// ```
    /// use atoll::method::utm::UtmZone;
    /// assert_eq!(UtmZone { number: 60, north: false }.epsg(), 32760);
    /// ```
    pub fn epsg(&self) -> u32 {
        (if self.north { 32600 } else { 32700 }) + u32::from(self.number)
    }

    /// The zone of a WGS 84 / UTM EPSG code (32601..=32660, 32701..=32760), or `None`.
    ///
    /// ```
    /// use atoll::method::utm::UtmZone;
    /// assert_eq!(UtmZone::from_epsg(32618), Some(UtmZone { number: 18, north: true }));
    /// assert_eq!(UtmZone::from_epsg(4326), None);
    /// ```
    pub fn from_epsg(epsg: u32) -> Option<UtmZone> {
        let (base, north) = match epsg {
            32601..=32660 => (32600, true),
            32701..=32760 => (32700, false),
            _ => return None,
        };
        u8::try_from(epsg - base)
            .ok()
            .map(|number| UtmZone { number, north })
    }

    /// Longitude of the zone's central meridian, degrees east.
    ///
    /// ```
    /// use atoll::method::utm::UtmZone;
    /// assert_eq!(UtmZone { number: 18, north: true }.central_meridian_deg(), -75.0);
    /// ```
    pub fn central_meridian_deg(&self) -> f64 {
        f64::from(self.number) * 6.0 - 183.0
    }

    /// The CRS name, e.g. "WGS 84 / UTM zone 18N".
    ///
    /// ```
    /// use atoll::method::utm::UtmZone;
    /// assert_eq!(UtmZone { number: 60, north: false }.name(), "WGS 84 / UTM zone 60S");
    /// ```
    pub fn name(&self) -> String {
        format!(
            "WGS 84 / UTM zone {}{}",
            self.number,
            if self.north { 'N' } else { 'S' }
        )
    }
}

impl UtmZone {
    /// The CRS as OGC WKT 1 (the form GDAL writes for EPSG 326zz / 327zz), for LAS WKT VLRs and
    /// `.prj` files. Horizontal only; heights stay ellipsoidal.
    ///
    /// ```
    /// use atoll::method::utm::UtmZone;
    /// let wkt = UtmZone { number: 18, north: true }.wkt();
    /// assert!(wkt.starts_with("PROJCS[\"WGS 84 / UTM zone 18N\""));
    /// assert!(wkt.ends_with("AUTHORITY[\"EPSG\",\"32618\"]]"));
    /// ```
    pub fn wkt(&self) -> String {
        format!(
            concat!(
                "PROJCS[\"{name}\",GEOGCS[\"WGS 84\",DATUM[\"WGS_1984\",",
                "SPHEROID[\"WGS 84\",6378137,298.257223563,AUTHORITY[\"EPSG\",\"7030\"]],",
                "AUTHORITY[\"EPSG\",\"6326\"]],PRIMEM[\"Greenwich\",0,AUTHORITY[\"EPSG\",\"8901\"]],",
                "UNIT[\"degree\",0.0174532925199433,AUTHORITY[\"EPSG\",\"9122\"]],",
                "AUTHORITY[\"EPSG\",\"4326\"]],PROJECTION[\"Transverse_Mercator\"],",
                "PARAMETER[\"latitude_of_origin\",0],PARAMETER[\"central_meridian\",{cm}],",
                "PARAMETER[\"scale_factor\",0.9996],PARAMETER[\"false_easting\",500000],",
                "PARAMETER[\"false_northing\",{fnorth}],UNIT[\"metre\",1,AUTHORITY[\"EPSG\",\"9001\"]],",
                "AXIS[\"Easting\",EAST],AXIS[\"Northing\",NORTH],AUTHORITY[\"EPSG\",\"{epsg}\"]]"
            ),
            name = self.name(),
            cm = self.central_meridian_deg(),
            fnorth = if self.north { 0 } else { 10_000_000 },
            epsg = self.epsg()
        )
    }
}

/// The UTM zone of a WGS 84 position (degrees), with the Norway (32V) and Svalbard (31X–37X)
/// exceptions. Latitude ≥ 0 is north. Longitudes outside [-180, 180) are wrapped. Beyond the UTM
/// latitude limits (80° S, 84° N) the regular 6° zone is still returned (UPS is not handled).
///
/// ```
/// use atoll::method::utm::{zone_for, UtmZone};
/// assert_eq!(zone_for(-41.2583, 174.8676), UtmZone { number: 60, north: false });
/// assert_eq!(zone_for(60.0, 5.0).number, 32); // Bergen, Norway exception
/// ```
pub fn zone_for(latitude_deg: f64, longitude_deg: f64) -> UtmZone {
    let lon = wrap_deg(longitude_deg);
    let north = latitude_deg >= 0.0 || latitude_deg.is_nan();
    let mut number = (((lon + 180.0) / 6.0).floor() as i64 + 1).clamp(1, 60) as u8;
    if (56.0..64.0).contains(&latitude_deg) && (3.0..12.0).contains(&lon) {
        number = 32;
    } else if (72.0..84.0).contains(&latitude_deg) && (0.0..42.0).contains(&lon) {
        number = if lon < 9.0 {
            31
        } else if lon < 21.0 {
            33
        } else if lon < 33.0 {
            35
        } else {
            37
        };
    }
    UtmZone { number, north }
}

/// WGS 84 latitude and longitude (degrees) → UTM easting and northing (metres) in `zone`.
/// Works outside the zone's 6° strip too (accuracy stays far below a millimetre for thousands
/// of kilometres). Non-finite input gives non-finite output.
///
/// ```
/// use atoll::method::utm::{to_utm, UtmZone};
/// // On the central meridian at the equator: the false origin.
/// let (e, n) = to_utm(0.0, -75.0, UtmZone { number: 18, north: true });
/// assert!((e - 500_000.0).abs() < 1e-9 && n.abs() < 1e-9);
/// ```
pub fn to_utm(latitude_deg: f64, longitude_deg: f64, zone: UtmZone) -> (f64, f64) {
    let f = forward(latitude_deg, longitude_deg, zone);
    (f.easting_m, f.northing_m)
}

/// UTM easting and northing (metres) in `zone` → WGS 84 latitude and longitude (degrees),
/// the exact inverse of [`to_utm`].
///
/// ```
/// use atoll::method::utm::{from_utm, UtmZone};
/// let (lat, lon) = from_utm(500_000.0, 0.0, UtmZone { number: 18, north: true });
/// assert!(lat.abs() < 1e-12 && (lon + 75.0).abs() < 1e-12);
/// ```
pub fn from_utm(easting_m: f64, northing_m: f64, zone: UtmZone) -> (f64, f64) {
    let s = series();
    let y = northing_m
        - if zone.north {
            0.0
        } else {
            UTM_FALSE_NORTHING_SOUTH_M
        };
    let xi = y / (UTM_K0 * s.a1);
    let eta = (easting_m - UTM_FALSE_EASTING_M) / (UTM_K0 * s.a1);
    let (mut xip, mut etap) = (xi, eta);
    for (j, b) in s.beta.iter().enumerate() {
        let m = 2.0 * (j as f64 + 1.0);
        xip -= b * (m * xi).sin() * (m * eta).cosh();
        etap -= b * (m * xi).cos() * (m * eta).sinh();
    }
    let (sxi, cxi) = xip.sin_cos();
    let she = etap.sinh();
    let taup = sxi / she.hypot(cxi);
    let lam = she.atan2(cxi);
    let tau = tau_from_taup(taup);
    let lat = tau.atan().to_degrees();
    let lon = wrap_deg(zone.central_meridian_deg() + lam.to_degrees());
    (lat, lon)
}

/// Grid convergence at a WGS 84 position in `zone`, degrees: the angle from true north to grid
/// north, clockwise positive (positive east of the central meridian in the north).
///
/// ```
/// use atoll::method::utm::{convergence_deg, UtmZone};
/// let g = convergence_deg(40.6892, -74.0445, UtmZone { number: 18, north: true });
/// assert!((g - 0.622_977_059).abs() < 1e-8); // PROJ 9 meridian convergence
/// ```
pub fn convergence_deg(latitude_deg: f64, longitude_deg: f64, zone: UtmZone) -> f64 {
    forward(latitude_deg, longitude_deg, zone).convergence_deg
}

/// Point scale factor of UTM at a WGS 84 position in `zone` (0.9996 on the central meridian).
///
/// ```
/// use atoll::method::utm::{scale_factor, UtmZone};
/// let k = scale_factor(40.0, -72.0, UtmZone { number: 18, north: true });
/// assert!((k - 1.000_407_496_809).abs() < 1e-11); // PROJ 9
/// ```
pub fn scale_factor(latitude_deg: f64, longitude_deg: f64, zone: UtmZone) -> f64 {
    forward(latitude_deg, longitude_deg, zone).scale
}

/// Everything the forward projection gives at one point.
struct Forward {
    easting_m: f64,
    northing_m: f64,
    convergence_deg: f64,
    scale: f64,
}

/// Constants of the 6th-order Krüger series for WGS 84.
struct Series {
    /// Eccentricity.
    e: f64,
    /// Rectifying radius A (metres).
    a1: f64,
    /// Forward coefficients α1..α6 (Karney 2011, eq. 35).
    alpha: [f64; 6],
    /// Inverse coefficients β1..β6 (Karney 2011, eq. 36).
    beta: [f64; 6],
}

fn series() -> Series {
    let f = WGS84_F;
    let n = f / (2.0 - f);
    let (n2, n3) = (n * n, n * n * n);
    let (n4, n5, n6) = (n3 * n, n3 * n2, n3 * n3);
    let a1 = WGS84_A_M / (1.0 + n) * (1.0 + n2 / 4.0 + n4 / 64.0 + n6 / 256.0);
    let alpha = [
        n / 2.0 - 2.0 / 3.0 * n2 + 5.0 / 16.0 * n3 + 41.0 / 180.0 * n4 - 127.0 / 288.0 * n5
            + 7891.0 / 37800.0 * n6,
        13.0 / 48.0 * n2 - 3.0 / 5.0 * n3 + 557.0 / 1440.0 * n4 + 281.0 / 630.0 * n5
            - 1_983_433.0 / 1_935_360.0 * n6,
        61.0 / 240.0 * n3 - 103.0 / 140.0 * n4
            + 15061.0 / 26880.0 * n5
            + 167_603.0 / 181_440.0 * n6,
        49561.0 / 161_280.0 * n4 - 179.0 / 168.0 * n5 + 6_601_661.0 / 7_257_600.0 * n6,
        34729.0 / 80640.0 * n5 - 3_418_889.0 / 1_995_840.0 * n6,
        212_378_941.0 / 319_334_400.0 * n6,
    ];
    let beta = [
        n / 2.0 - 2.0 / 3.0 * n2 + 37.0 / 96.0 * n3 - 1.0 / 360.0 * n4 - 81.0 / 512.0 * n5
            + 96199.0 / 604_800.0 * n6,
        1.0 / 48.0 * n2 + 1.0 / 15.0 * n3 - 437.0 / 1440.0 * n4 + 46.0 / 105.0 * n5
            - 1_118_711.0 / 3_870_720.0 * n6,
        17.0 / 480.0 * n3 - 37.0 / 840.0 * n4 - 209.0 / 4480.0 * n5 + 5569.0 / 90720.0 * n6,
        4397.0 / 161_280.0 * n4 - 11.0 / 504.0 * n5 - 830_251.0 / 7_257_600.0 * n6,
        4583.0 / 161_280.0 * n5 - 108_847.0 / 3_991_680.0 * n6,
        20_648_693.0 / 638_668_800.0 * n6,
    ];
    Series {
        e: (f * (2.0 - f)).sqrt(),
        a1,
        alpha,
        beta,
    }
}

/// τ' (tangent of the conformal latitude) from τ (tangent of the geodetic latitude).
fn taup_from_tau(tau: f64, e: f64) -> f64 {
    let tau1 = tau.hypot(1.0);
    let sig = (e * (e * tau / tau1).atanh()).sinh();
    tau * sig.hypot(1.0) - sig * tau1
}

/// τ from τ' by Newton's method (Karney 2011, eqs. 19–21); converges in 2–3 steps.
fn tau_from_taup(taup: f64) -> f64 {
    let e2 = WGS84_F * (2.0 - WGS84_F);
    let e = e2.sqrt();
    let mut tau = taup / (1.0 - e2);
    if !tau.is_finite() {
        return tau;
    }
    for _ in 0..8 {
        let tp = taup_from_tau(tau, e);
        let dtau = (taup - tp) * (1.0 + (1.0 - e2) * tau * tau)
            / ((1.0 - e2) * tau.hypot(1.0) * tp.hypot(1.0));
        tau += dtau;
        if dtau.abs() <= 1e-15 * tau.abs().max(1.0) {
            break;
        }
    }
    tau
}

fn forward(latitude_deg: f64, longitude_deg: f64, zone: UtmZone) -> Forward {
    let s = series();
    let e2 = s.e * s.e;
    let phi = latitude_deg.to_radians();
    let lam = wrap_deg(longitude_deg - zone.central_meridian_deg()).to_radians();
    let tau = phi.tan();
    let taup = taup_from_tau(tau, s.e);
    let (slam, clam) = lam.sin_cos();
    let xip = taup.atan2(clam);
    let etap = (slam / taup.hypot(clam)).asinh();
    let (mut xi, mut eta) = (xip, etap);
    // p' and q' of Karney eq. 11 for the convergence and scale.
    let (mut p, mut q) = (1.0, 0.0);
    for (j, a) in s.alpha.iter().enumerate() {
        let m = 2.0 * (j as f64 + 1.0);
        let (sx, cx) = (m * xip).sin_cos();
        let (sh, ch) = ((m * etap).sinh(), (m * etap).cosh());
        xi += a * sx * ch;
        eta += a * cx * sh;
        p += m * a * cx * ch;
        q += m * a * sx * sh;
    }
    let gamma = (taup * slam).atan2(taup.hypot(1.0) * clam) + q.atan2(p);
    let sphi = phi.sin();
    let k = UTM_K0 * s.a1 / WGS84_A_M
        * p.hypot(q)
        * ((1.0 - e2 * sphi * sphi).sqrt() * tau.hypot(1.0) / taup.hypot(clam));
    let false_northing = if zone.north {
        0.0
    } else {
        UTM_FALSE_NORTHING_SOUTH_M
    };
    Forward {
        easting_m: UTM_FALSE_EASTING_M + UTM_K0 * s.a1 * eta,
        northing_m: false_northing + UTM_K0 * s.a1 * xi,
        convergence_deg: gamma.to_degrees(),
        scale: k,
    }
}

/// Wraps an angle in degrees to [-180, 180).
fn wrap_deg(x: f64) -> f64 {
    let r = (x + 180.0).rem_euclid(360.0) - 180.0;
    if r.is_finite() {
        r
    } else {
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference values from PROJ 9 (pyproj 3.7.2), `Transformer.from_crs(4326, EPSG)` and
    /// `Proj(EPSG).get_factors` (meridional_scale, meridian_convergence).
    const PROJ: [(f64, f64, u32, f64, f64, f64, f64); 9] = [
        (
            40.6892,
            -74.0445,
            32618,
            580735.870703,
            4504695.165219,
            0.999680230002,
            0.622977059441,
        ),
        (
            -41.2583,
            174.8676,
            32760,
            321358.393580,
            5430375.782410,
            0.999992765117,
            1.406592436942,
        ),
        (0.0, -75.0, 32618, 500000.0, 0.0, 0.999600000051, 0.0),
        (
            40.0,
            -72.0,
            32618,
            756099.647970,
            4432069.056899,
            1.000407496809,
            1.929409692356,
        ),
        (
            40.0,
            -78.0,
            32618,
            243900.352030,
            4432069.056899,
            1.000407496809,
            -1.929409692346,
        ),
        (
            60.0,
            -69.0,
            32618,
            834359.667892,
            6666593.572147,
            1.000970303506,
            5.200922216477,
        ),
        (
            -10.0,
            179.999,
            32760,
            828818.998328,
            8893092.144277,
            1.000938167820,
            -0.521241725287,
        ),
        (
            35.0,
            -84.0,
            32618,
            -322423.299237,
            3910273.105051,
            1.007947009702,
            -5.191210915519,
        ),
        (
            65.0,
            -60.0,
            32618,
            1202107.938275,
            7292400.082452,
            1.005640490129,
            13.649923468637,
        ),
    ];

    #[test]
    fn matches_proj_known_values() {
        for &(lat, lon, epsg, e, n, k, g) in &PROJ {
            let zone = UtmZone::from_epsg(epsg).unwrap();
            let (ee, nn) = to_utm(lat, lon, zone);
            // PROJ prints to 1 µm; agreement to 10 µm even 9° and 15° off the central meridian.
            assert!((ee - e).abs() < 1e-5, "{lat} {lon}: E {ee} vs {e}");
            assert!((nn - n).abs() < 1e-5, "{lat} {lon}: N {nn} vs {n}");
            let kk = scale_factor(lat, lon, zone);
            assert!((kk - k).abs() < 1e-10, "{lat} {lon}: k {kk} vs {k}");
            let gg = convergence_deg(lat, lon, zone);
            assert!((gg - g).abs() < 1e-9, "{lat} {lon}: gamma {gg} vs {g}");
        }
    }

    #[test]
    fn zones_and_exceptions() {
        assert_eq!(
            zone_for(40.6892, -74.0445),
            UtmZone {
                number: 18,
                north: true
            }
        );
        assert_eq!(
            zone_for(-41.2583, 174.8676),
            UtmZone {
                number: 60,
                north: false
            }
        );
        assert_eq!(zone_for(0.0, -180.0).number, 1);
        assert_eq!(zone_for(0.0, 180.0).number, 1); // wraps to -180
        assert_eq!(zone_for(0.0, 179.9999).number, 60);
        assert!(!zone_for(-0.0001, 0.0).north);
        assert_eq!(
            zone_for(0.0, 0.0),
            UtmZone {
                number: 31,
                north: true
            }
        );
        assert_eq!(zone_for(56.5, 3.5).number, 32);
        assert_eq!(zone_for(56.5, 2.9).number, 31);
        assert_eq!(zone_for(64.0, 5.0).number, 31);
        assert_eq!(zone_for(78.0, 8.9).number, 31);
        assert_eq!(zone_for(78.0, 9.0).number, 33);
        assert_eq!(zone_for(78.0, 20.9).number, 33);
        assert_eq!(zone_for(78.0, 21.0).number, 35);
        assert_eq!(zone_for(78.0, 33.0).number, 37);
        assert_eq!(zone_for(78.0, 42.0).number, 38);
        assert_eq!(zone_for(71.9, 10.0).number, 32);
        assert_eq!(zone_for(f64::NAN, 10.0).number, 32);
        for z in 1..=60u8 {
            for north in [true, false] {
                let zone = UtmZone { number: z, north };
                assert_eq!(UtmZone::from_epsg(zone.epsg()), Some(zone));
            }
        }
    }

    #[test]
    fn round_trips_in_and_beyond_the_zone() {
        for z in [1u8, 18, 31, 60] {
            for north in [true, false] {
                let zone = UtmZone { number: z, north };
                let cm = zone.central_meridian_deg();
                for dlon in [-9.0, -3.0, -2.999, 0.0, 1.5, 3.0, 3.0001, 9.0] {
                    for lat in [0.0, 0.0001, 10.0, 45.0, 70.0, 83.9] {
                        let lat = if north { lat } else { -lat };
                        let lon = wrap_deg(cm + dlon);
                        let (e, n) = to_utm(lat, lon, zone);
                        let (la, lo) = from_utm(e, n, zone);
                        // 1e-10 degree is 11 µm.
                        assert!((la - lat).abs() < 1e-10, "{z} {lat} {lon}: {la}");
                        let dl = wrap_deg(lo - lon).abs();
                        assert!(dl < 1e-10, "{z} {lat} {lon}: {lo}");
                        let (e2, n2) = to_utm(la, lo, zone);
                        assert!((e2 - e).abs() < 1e-6 && (n2 - n).abs() < 1e-6);
                    }
                }
            }
        }
        let zone = UtmZone {
            number: 18,
            north: true,
        };
        assert!(to_utm(f64::NAN, 0.0, zone).0.is_nan());
    }
}
