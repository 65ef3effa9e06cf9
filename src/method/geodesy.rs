//! WGS 84 geodesy: geodetic ↔ ECEF ↔ local East-North-Up (ENU).
//!
//! All conversions are exact closed forms or iterations converged far below a millimetre;
//! no linear (flat-earth) approximation is used anywhere.
//!
//! ```
//! use atoll::method::geodesy::{Geodetic, LocalFrame};
//! // A point 100 m north of the origin, at the origin's height (WGS 84, metres).
//! let origin = Geodetic { latitude_deg: 40.6892, longitude_deg: -74.0445, height_m: 0.0 };
//! let frame = LocalFrame::new(origin);
//! let back = frame.enu_to_geodetic(&nalgebra::Vector3::new(0.0, 100.0, 0.0));
//! assert!((back.latitude_deg - 40.6892 - 100.0 / 111_030.0).abs() < 1e-5);
//! ```

mod polygon;

pub use polygon::{enu_polygon_to_lonlat, lonlat_polygon_to_enu};

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// WGS 84 semi-major axis, metres.
pub const WGS84_A_M: f64 = 6_378_137.0;
/// WGS 84 flattening.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;
/// WGS 84 first eccentricity squared.
pub const WGS84_E2: f64 = WGS84_F * (2.0 - WGS84_F);

/// A WGS 84 geodetic position: degrees and metres above the ellipsoid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Geodetic {
    /// Latitude, degrees north (WGS 84).
    pub latitude_deg: f64,
    /// Longitude, degrees east (WGS 84).
    pub longitude_deg: f64,
    /// Height above the WGS 84 ellipsoid, metres.
    pub height_m: f64,
}

impl Geodetic {
    /// Earth-centred, Earth-fixed (ECEF, EPSG:4978) coordinates in metres.
    ///
    /// ```
    /// use atoll::method::geodesy::Geodetic;
    /// let p = Geodetic { latitude_deg: 0.0, longitude_deg: 0.0, height_m: 0.0 }.to_ecef();
    /// assert!((p.x - 6_378_137.0).abs() < 1e-6); // on the equator at Greenwich, metres
    /// ```
    pub fn to_ecef(&self) -> Vector3<f64> {
        let (lat, lon) = (
            self.latitude_deg.to_radians(),
            self.longitude_deg.to_radians(),
        );
        let (sl, cl) = lat.sin_cos();
        let n = WGS84_A_M / (1.0 - WGS84_E2 * sl * sl).sqrt();
        Vector3::new(
            (n + self.height_m) * cl * lon.cos(),
            (n + self.height_m) * cl * lon.sin(),
            (n * (1.0 - WGS84_E2) + self.height_m) * sl,
        )
    }

    /// Geodetic position of an ECEF point (metres), by fixed-point iteration on latitude
    /// (converges to < 1e-12 rad within a few steps for any point near the Earth's surface).
    ///
    /// ```
    /// use atoll::method::geodesy::Geodetic;
    /// let g = Geodetic { latitude_deg: -41.2583, longitude_deg: 174.8676, height_m: 35.0 };
    /// let back = Geodetic::from_ecef(&g.to_ecef());
    /// assert!((back.height_m - 35.0).abs() < 1e-6); // metres
    /// ```
    pub fn from_ecef(p: &Vector3<f64>) -> Geodetic {
        let lon = p.y.atan2(p.x);
        let r_xy = p.x.hypot(p.y);
        let mut lat = p.z.atan2(r_xy * (1.0 - WGS84_E2));
        for _ in 0..10 {
            let sl = lat.sin();
            let n = WGS84_A_M / (1.0 - WGS84_E2 * sl * sl).sqrt();
            let next = (p.z + WGS84_E2 * n * sl).atan2(r_xy);
            let done = (next - lat).abs() < 1e-14;
            lat = next;
            if done {
                break;
            }
        }
        let (sl, cl) = lat.sin_cos();
        // Height formula that stays well conditioned at every latitude.
        let height = r_xy * cl + p.z * sl - WGS84_A_M * (1.0 - WGS84_E2 * sl * sl).sqrt();
        Geodetic {
            latitude_deg: lat.to_degrees(),
            longitude_deg: lon.to_degrees(),
            height_m: height,
        }
    }
}

/// The mean of positions: mean latitude, circular mean longitude (correct across the
/// antimeridian), height 0 m; the origin (0°, 0°) for no positions.
///
/// ```
/// use atoll::method::geodesy::{mean_position, Geodetic};
/// let p = |lon: f64| Geodetic { latitude_deg: -17.0, longitude_deg: lon, height_m: 900.0 };
/// let m = mean_position([p(179.0), p(-179.0)].iter());
/// assert!((m.longitude_deg.abs() - 180.0).abs() < 1e-9); // degrees
/// assert_eq!((m.latitude_deg, m.height_m), (-17.0, 0.0));
/// ```
pub fn mean_position<'a>(positions: impl Iterator<Item = &'a Geodetic>) -> Geodetic {
    let (mut n, mut lat, mut s, mut c) = (0usize, 0.0, 0.0, 0.0);
    for p in positions {
        n += 1;
        lat += p.latitude_deg;
        let (so, co) = p.longitude_deg.to_radians().sin_cos();
        s += so;
        c += co;
    }
    Geodetic {
        latitude_deg: lat / n.max(1) as f64,
        longitude_deg: if s == 0.0 && c == 0.0 {
            0.0
        } else {
            s.atan2(c).to_degrees()
        },
        height_m: 0.0,
    }
}

/// Rotation that takes ECEF vectors into the ENU axes at a given latitude and longitude.
///
/// ```
/// use atoll::method::geodesy::ecef_to_enu_rotation;
/// let r = ecef_to_enu_rotation(0.0, 0.0);
/// // At (0°, 0°) the ECEF x axis points straight up.
/// let up = r * nalgebra::Vector3::new(1.0, 0.0, 0.0);
/// assert!((up.z - 1.0).abs() < 1e-12);
/// ```
pub fn ecef_to_enu_rotation(latitude_deg: f64, longitude_deg: f64) -> Matrix3<f64> {
    let (sl, cl) = latitude_deg.to_radians().sin_cos();
    let (so, co) = longitude_deg.to_radians().sin_cos();
    Matrix3::new(-so, co, 0.0, -sl * co, -sl * so, cl, cl * co, cl * so, sl)
}

/// A local East-North-Up frame (metres) tangent to WGS 84 at `origin`.
#[derive(Debug, Clone, PartialEq)]
pub struct LocalFrame {
    /// The frame's origin.
    pub origin: Geodetic,
    origin_ecef: Vector3<f64>,
    ecef_to_enu: Matrix3<f64>,
}

impl LocalFrame {
    /// The ENU frame at `origin`.
    pub fn new(origin: Geodetic) -> LocalFrame {
        LocalFrame {
            origin,
            origin_ecef: origin.to_ecef(),
            ecef_to_enu: ecef_to_enu_rotation(origin.latitude_deg, origin.longitude_deg),
        }
    }

    /// Rotation from ECEF axes to this frame's ENU axes.
    pub fn ecef_to_enu_rotation(&self) -> &Matrix3<f64> {
        &self.ecef_to_enu
    }

    /// ECEF metres → ENU metres.
    pub fn ecef_to_enu(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.ecef_to_enu * (p - self.origin_ecef)
    }

    /// ENU metres → ECEF metres.
    pub fn enu_to_ecef(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.ecef_to_enu.transpose() * p + self.origin_ecef
    }

    /// Geodetic → ENU metres.
    pub fn geodetic_to_enu(&self, g: &Geodetic) -> Vector3<f64> {
        self.ecef_to_enu(&g.to_ecef())
    }

    /// ENU metres → geodetic (exact, through ECEF).
    pub fn enu_to_geodetic(&self, p: &Vector3<f64>) -> Geodetic {
        Geodetic::from_ecef(&self.enu_to_ecef(p))
    }

    /// The ENU z (metres) of the surface at geodetic height `height_m` above the point `(x, y)`
    /// (ENU metres): the level surface follows the Earth's curvature, so it lies about
    /// `(x² + y²) / 2R` below the frame's horizontal plane (7.8 cm at 1 km, 0.7 m at 3 km) when
    /// the origin is at that height. Exact to well under a millimetre within 50 km of the origin
    /// (three fixed-point steps through ECEF).
    ///
    /// ```
    /// use atoll::method::geodesy::{Geodetic, LocalFrame};
    /// // ENU frame at 40.69° N, 74.04° W, height 0 (GES altitude 0: mean sea level).
    /// let f = LocalFrame::new(Geodetic { latitude_deg: 40.69, longitude_deg: -74.04, height_m: 0.0 });
    /// let z = f.enu_z_at_height(1000.0, 0.0, 0.0);
    /// assert!((z + 0.0785).abs() < 0.002, "{z}"); // the sea 1 km east is 7.8 cm below the plane
    /// let g = f.enu_to_geodetic(&nalgebra::Vector3::new(1000.0, 0.0, z));
    /// assert!(g.height_m.abs() < 1e-6);
    /// ```
    pub fn enu_z_at_height(&self, x: f64, y: f64, height_m: f64) -> f64 {
        let mut z = height_m - self.origin.height_m;
        for _ in 0..3 {
            z -= self.enu_to_geodetic(&Vector3::new(x, y, z)).height_m - height_m;
        }
        z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ecef_known_values() {
        // North pole: z = b = a(1 - f).
        let p = Geodetic {
            latitude_deg: 90.0,
            longitude_deg: 0.0,
            height_m: 0.0,
        }
        .to_ecef();
        assert!((p.z - WGS84_A_M * (1.0 - WGS84_F)).abs() < 1e-6);
        assert!(p.x.abs() < 1e-6);
        // 45° N, 90° E at 1000 m: published value (e.g. pymap3d) y = 4518297.985630 m.
        let q = Geodetic {
            latitude_deg: 45.0,
            longitude_deg: 90.0,
            height_m: 1000.0,
        }
        .to_ecef();
        assert!(q.x.abs() < 1e-6);
        assert!((q.y - 4_518_297.985_630).abs() < 1e-3, "{}", q.y);
        assert!((q.z - 4_488_055.515_647).abs() < 1e-3, "{}", q.z);
    }

    #[test]
    fn geodetic_round_trip_everywhere() {
        for lat in [-89.9, -60.0, -41.25, 0.0, 12.5, 40.69, 75.0, 89.99] {
            for lon in [-179.9, -74.04, 0.0, 33.3, 174.87] {
                for h in [-100.0, 0.0, 35.0, 500.0, 9000.0] {
                    let g = Geodetic {
                        latitude_deg: lat,
                        longitude_deg: lon,
                        height_m: h,
                    };
                    let b = Geodetic::from_ecef(&g.to_ecef());
                    assert!((b.latitude_deg - lat).abs() < 1e-10, "{lat} {lon} {h}");
                    assert!((b.longitude_deg - lon).abs() < 1e-10);
                    assert!((b.height_m - h).abs() < 1e-6);
                }
            }
        }
    }

    #[test]
    fn enu_round_trip_and_axes() {
        let frame = LocalFrame::new(Geodetic {
            latitude_deg: -41.2583,
            longitude_deg: 174.8676,
            height_m: 0.0,
        });
        let p = Vector3::new(1234.5, -678.25, 91.0);
        let back = frame.ecef_to_enu(&frame.enu_to_ecef(&p));
        assert!((back - p).norm() < 1e-8);
        // Up at the origin is the ellipsoid normal: a point straight up keeps lat/lon.
        let g = frame.enu_to_geodetic(&Vector3::new(0.0, 0.0, 500.0));
        assert!((g.latitude_deg + 41.2583).abs() < 1e-10);
        assert!((g.height_m - 500.0).abs() < 1e-6);
        // East is east: longitude grows.
        assert!(
            frame
                .enu_to_geodetic(&Vector3::new(100.0, 0.0, 0.0))
                .longitude_deg
                > 174.8676
        );
    }
}
