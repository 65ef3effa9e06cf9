//! Lambert Conformal Conic with two standard parallels (EPSG method 9802) on GRS 80, in closed
//! form (forward) and by a fixed-point iteration on latitude converged below 1e-14 rad (inverse),
//! following IOGP Guidance Note 7-2, §3.1.1.1.

/// GRS 80 semi-major axis, metres.
const GRS80_A_M: f64 = 6_378_137.0;
/// GRS 80 flattening.
const GRS80_F: f64 = 1.0 / 298.257_222_101;

/// Parameters of one Lambert Conformal Conic (2SP) projection, angles in degrees, offsets in
/// metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lcc2sp {
    /// First standard parallel, degrees.
    pub lat1_deg: f64,
    /// Second standard parallel, degrees.
    pub lat2_deg: f64,
    /// Latitude of the false origin, degrees.
    pub lat0_deg: f64,
    /// Longitude of the false origin, degrees.
    pub lon0_deg: f64,
    /// False easting, metres.
    pub false_easting_m: f64,
    /// False northing, metres.
    pub false_northing_m: f64,
}

/// Derived constants of a projection.
struct Cone {
    e: f64,
    n: f64,
    af: f64,
    r0: f64,
}

fn m(lat: f64, e: f64) -> f64 {
    let s = lat.sin();
    lat.cos() / (1.0 - e * e * s * s).sqrt()
}

fn t(lat: f64, e: f64) -> f64 {
    let s = lat.sin();
    (std::f64::consts::FRAC_PI_4 - lat / 2.0).tan() / ((1.0 - e * s) / (1.0 + e * s)).powf(e / 2.0)
}

impl Lcc2sp {
    fn cone(&self) -> Cone {
        let e = (GRS80_F * (2.0 - GRS80_F)).sqrt();
        let (p1, p2, p0) = (
            self.lat1_deg.to_radians(),
            self.lat2_deg.to_radians(),
            self.lat0_deg.to_radians(),
        );
        let (m1, m2) = (m(p1, e), m(p2, e));
        let (t1, t2) = (t(p1, e), t(p2, e));
        let n = if (p1 - p2).abs() < 1e-12 {
            p1.sin()
        } else {
            (m1.ln() - m2.ln()) / (t1.ln() - t2.ln())
        };
        let af = GRS80_A_M * m1 / (n * t1.powf(n));
        Cone {
            e,
            n,
            af,
            r0: af * t(p0, e).powf(n),
        }
    }

    /// Longitude and latitude (degrees, GRS 80) → easting and northing (metres).
    ///
    /// ```
    /// use atoll::method::crs::lcc::Lcc2sp;
    /// let p = Lcc2sp { lat1_deg: 30.0, lat2_deg: 50.0, lat0_deg: 40.0, lon0_deg: -90.0,
    ///                  false_easting_m: 0.0, false_northing_m: 0.0 };
    /// let (e, n) = p.forward(-90.0, 40.0);
    /// assert!(e.abs() < 1e-9 && n.abs() < 1e-9); // the false origin, metres
    /// ```
    pub fn forward(&self, lon_deg: f64, lat_deg: f64) -> (f64, f64) {
        let c = self.cone();
        let r = c.af * t(lat_deg.to_radians(), c.e).powf(c.n);
        let theta = c.n * wrap_rad((lon_deg - self.lon0_deg).to_radians());
        (
            self.false_easting_m + r * theta.sin(),
            self.false_northing_m + c.r0 - r * theta.cos(),
        )
    }

    /// Easting and northing (metres) → longitude and latitude (degrees, GRS 80): the inverse of
    /// [`Lcc2sp::forward`].
    ///
    /// ```
    /// use atoll::method::crs::lcc::Lcc2sp;
    /// let p = Lcc2sp { lat1_deg: 30.0, lat2_deg: 50.0, lat0_deg: 40.0, lon0_deg: -90.0,
    ///                  false_easting_m: 0.0, false_northing_m: 0.0 };
    /// let (e, n) = p.forward(-85.5, 44.25);
    /// let (lon, lat) = p.inverse(e, n);
    /// assert!((lon + 85.5).abs() < 1e-11 && (lat - 44.25).abs() < 1e-11); // degrees
    /// ```
    pub fn inverse(&self, easting_m: f64, northing_m: f64) -> (f64, f64) {
        let c = self.cone();
        let dx = easting_m - self.false_easting_m;
        let dy = c.r0 - (northing_m - self.false_northing_m);
        let sign = c.n.signum();
        let r = sign * dx.hypot(dy);
        let tp = (r / c.af).powf(1.0 / c.n);
        let theta = (sign * dx).atan2(sign * dy);
        let lon = self.lon0_deg + (theta / c.n).to_degrees();
        let half_pi = std::f64::consts::FRAC_PI_2;
        let mut lat = half_pi - 2.0 * tp.atan();
        for _ in 0..20 {
            let s = lat.sin();
            let next =
                half_pi - 2.0 * (tp * ((1.0 - c.e * s) / (1.0 + c.e * s)).powf(c.e / 2.0)).atan();
            let done = (next - lat).abs() < 1e-15;
            lat = next;
            if done {
                break;
            }
        }
        (lon, lat.to_degrees())
    }
}

fn wrap_rad(x: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    x - two_pi * ((x + std::f64::consts::PI) / two_pi).floor()
}
