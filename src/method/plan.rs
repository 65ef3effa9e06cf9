//! Planning a Google Earth Studio orbit round an island: `atoll plan`.
//!
//! From an island's centre (WGS 84 degrees) and approximate size (metres), [`plan_orbit`] lays
//! out one camera per rendered frame, evenly round a horizontal circle at a constant altitude,
//! every camera looking at the island centre. Without an explicit radius or altitude the orbit is
//! the closest one, along the configured view angle, at which the island (modelled as a disc of
//! diameter `extent_m` at sea level) fills `fill` of the half-frame in every frame: the same
//! framing `atoll synth` uses ([`framing`]).
//!
//! Conventions: altitudes are metres above sea level as Google Earth Studio states them (taken as
//! heights on the WGS 84 ellipsoid for the local frame; the datum is unconfirmed, see
//! `formats.md`); the local frame is East-North-Up at the island centre at height 0; cameras are
//! camera-to-ENU poses in OpenCV axes. Pan and tilt are Google Earth Studio's: pan 0 = north, 90 =
//! east; tilt 0 = straight down, 90 = the horizon.

pub mod framing;
pub mod preview;
pub mod site;

use crate::method::camera::{Camera, Intrinsics, Pose};
use crate::method::geodesy::{ecef_to_enu_rotation, Geodetic, LocalFrame};
use framing::{closest_framing, look_at, ring_cameras, worst_extent};
use nalgebra::Vector3;

/// An island to fly round.
#[derive(Debug, Clone, PartialEq)]
pub struct Site {
    /// Name, used as the project name.
    pub name: String,
    /// Centre latitude, degrees north (WGS 84).
    pub latitude_deg: f64,
    /// Centre longitude, degrees east (WGS 84).
    pub longitude_deg: f64,
    /// Approximate island size, metres (for example the diagonal of its bounding box).
    pub extent_m: f64,
}

/// Tuning of the planned orbit.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanConfig {
    /// Horizontal distance of the cameras from the island centre, metres; `None` = automatic.
    pub radius_m: Option<f64>,
    /// Camera altitude above sea level, metres; `None` = automatic.
    pub altitude_m: Option<f64>,
    /// Number of rendered frames, evenly round one full circle (at least 2).
    pub frames: usize,
    /// Vertical field of view, degrees (as the tracking export's `fovVertical`).
    pub fov_deg: f64,
    /// Render width, pixels.
    pub width: u32,
    /// Render height, pixels.
    pub height: u32,
    /// Frames per second.
    pub frame_rate: f64,
    /// View angle to the island centre off nadir, degrees (used unless both radius and altitude
    /// are given).
    pub tilt_deg: f64,
    /// Automatic framing: the island's edge reaches this fraction of the half-frame.
    pub fill: f64,
    /// Altitude of the point every camera looks at (the island centre), metres above sea level.
    pub target_altitude_m: f64,
    /// Warn when the cameras fly lower than this, metres above sea level.
    pub min_safe_altitude_m: f64,
    /// Warn when the island's bounding box covers less than this fraction of some frame.
    pub min_coverage: f64,
}

impl Default for PlanConfig {
    fn default() -> Self {
        PlanConfig {
            radius_m: None,
            altitude_m: None,
            frames: 90,
            fov_deg: 40.0,
            width: 1920,
            height: 1080,
            frame_rate: 30.0,
            tilt_deg: 55.0,
            fill: 0.8,
            target_altitude_m: 0.0,
            min_safe_altitude_m: 100.0,
            min_coverage: 0.10,
        }
    }
}

/// Largest render size Google Earth Studio offers, pixels.
pub const GES_MAX_SIZE: (u32, u32) = (4096, 2304);

/// One planned frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannedFrame {
    /// Camera position, WGS 84; `height_m` is the altitude above sea level.
    pub position: Geodetic,
    /// Heading of the view, degrees: 0 = north, 90 = east (GES `rotationX`).
    pub pan_deg: f64,
    /// View angle off nadir, degrees: 0 = straight down, 90 = horizon (GES `rotationY`).
    pub tilt_deg: f64,
    /// Roll, degrees (always 0: the horizon stays level).
    pub roll_deg: f64,
    /// The camera in the local ENU frame of [`OrbitPlan::local_frame`], OpenCV axes.
    pub camera: Camera,
}

/// A planned orbit.
#[derive(Debug, Clone, PartialEq)]
pub struct OrbitPlan {
    /// The island.
    pub site: Site,
    /// The point every camera looks at: the island centre at the target altitude.
    pub target: Geodetic,
    /// Horizontal distance of the cameras from the island centre, metres.
    pub radius_m: f64,
    /// Camera altitude above sea level, metres.
    pub altitude_m: f64,
    /// Straight-line distance from a camera to the target, metres.
    pub distance_m: f64,
    /// View angle to the target off nadir, degrees.
    pub view_tilt_deg: f64,
    /// Vertical field of view, degrees.
    pub fov_deg: f64,
    /// Render width, pixels.
    pub width: u32,
    /// Render height, pixels.
    pub height: u32,
    /// Frames per second.
    pub frame_rate: f64,
    /// One entry per rendered frame, in order.
    pub frames: Vec<PlannedFrame>,
    /// Largest normalised image coordinate of the island's edge over all frames (1 = frame
    /// edge, above 1 = cut off).
    pub worst_extent: f64,
    /// Smallest fraction of a frame covered by the island's projected bounding box.
    pub min_coverage: f64,
    /// Things the user should know: the orbit is too low, too far, or inside the island.
    pub warnings: Vec<String>,
}

impl OrbitPlan {
    /// The local ENU frame of the cameras: at the island centre, height 0.
    pub fn local_frame(&self) -> LocalFrame {
        LocalFrame::new(Geodetic {
            latitude_deg: self.site.latitude_deg,
            longitude_deg: self.site.longitude_deg,
            height_m: 0.0,
        })
    }

    /// Duration of the flight, seconds (frame `i` is shown at `i / frame_rate`).
    pub fn duration_s(&self) -> f64 {
        self.frames.len() as f64 / self.frame_rate
    }

    /// The plan in three lines of text: frames and view; radius, altitude and tilt (metres,
    /// degrees); centre (WGS 84 degrees), island size and framing.
    pub fn summary(&self) -> Vec<String> {
        vec![
            format!(
                "orbit: {} frames at {} fps ({:.1} s), {}x{} px, vertical fov {}°",
                self.frames.len(),
                self.frame_rate,
                self.duration_s(),
                self.width,
                self.height,
                self.fov_deg
            ),
            format!(
                "       radius {:.1} m, altitude {:.1} m, {:.1} m from the centre at {:.1}° off \
                 nadir",
                self.radius_m, self.altitude_m, self.distance_m, self.view_tilt_deg
            ),
            format!(
                "       centre {:.6}, {:.6}; island {:.0} m across, edge at {:.0}% of the \
                 half-frame, covering at least {:.1}% of each frame",
                self.target.latitude_deg,
                self.target.longitude_deg,
                self.site.extent_m,
                self.worst_extent * 100.0,
                self.min_coverage * 100.0
            ),
        ]
    }
}

/// Why no orbit could be planned.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PlanError {
    /// The island's position or size is not valid.
    #[error("invalid site: {0}")]
    InvalidSite(String),
    /// An option is out of range.
    #[error("invalid orbit option: {0}")]
    InvalidConfig(String),
}

fn check_site(site: &Site) -> Result<(), PlanError> {
    let bad = |m: &str| Err(PlanError::InvalidSite(m.to_string()));
    if !(-90.0..=90.0).contains(&site.latitude_deg) {
        return bad("latitude must be between -90 and 90 degrees");
    }
    if site.latitude_deg.abs() > 89.0 {
        return bad("latitude beyond ±89°: an orbit so close to a pole is not supported");
    }
    if !(-180.0..=180.0).contains(&site.longitude_deg) {
        return bad("longitude must be between -180 and 180 degrees");
    }
    if !(site.extent_m > 0.0 && site.extent_m < 1e6) {
        return bad("island extent must be a positive number of metres below 1000 km");
    }
    Ok(())
}

fn check_config(cfg: &PlanConfig) -> Result<(), PlanError> {
    let bad = |m: String| Err(PlanError::InvalidConfig(m));
    if !(2..=100_000).contains(&cfg.frames) {
        return bad(format!(
            "frames must be between 2 and 100000, not {}",
            cfg.frames
        ));
    }
    if cfg.width < 2 || cfg.height < 2 || cfg.width > 16_384 || cfg.height > 16_384 {
        return bad("image size must be between 2x2 and 16384x16384 pixels".into());
    }
    if !(1.0..=150.0).contains(&cfg.fov_deg) {
        return bad("field of view must be between 1 and 150 degrees".into());
    }
    if !(5.0..=85.0).contains(&cfg.tilt_deg) {
        return bad("tilt must be between 5 and 85 degrees off nadir".into());
    }
    if !(cfg.frame_rate > 0.0 && cfg.frame_rate <= 240.0) {
        return bad("frame rate must be in (0, 240] frames per second".into());
    }
    if !(cfg.fill > 0.0 && cfg.fill <= 1.0) {
        return bad("fill must be in (0, 1]".into());
    }
    if !cfg.target_altitude_m.is_finite() || !cfg.min_safe_altitude_m.is_finite() {
        return bad("target and safe altitudes must be finite".into());
    }
    if !(0.0..=1.0).contains(&cfg.min_coverage) {
        return bad("min coverage must be in [0, 1]".into());
    }
    for (name, v) in [("radius", cfg.radius_m), ("altitude", cfg.altitude_m)] {
        if let Some(v) = v {
            if !(v > 0.0 && v < 1e7) {
                return bad(format!(
                    "{name} must be a positive number of metres below 10000 km, not {v}"
                ));
            }
        }
    }
    Ok(())
}

/// Points on the island's modelled edge: a circle of diameter `extent_m` at sea level (ENU).
fn island_edge(extent_m: f64) -> Vec<Vector3<f64>> {
    let r = extent_m / 2.0;
    (0..64)
        .map(|i| {
            let a = std::f64::consts::TAU * f64::from(i) / 64.0;
            Vector3::new(r * a.cos(), r * a.sin(), 0.0)
        })
        .collect()
}

/// Fraction of the image covered by the projected bounding box of `points` (clipped to the
/// image); 1 when a point is behind the camera (the island spills past the frame).
fn coverage(cam: &Camera, points: &[Vector3<f64>]) -> f64 {
    let k = &cam.intrinsics;
    let (w, h) = (f64::from(k.width), f64::from(k.height));
    let (mut u0, mut u1, mut v0, mut v1) = (w, 0.0f64, h, 0.0f64);
    for p in points {
        let c = cam.pose.world_to_camera(p);
        if c.z <= 1e-6 {
            return 1.0;
        }
        let u = (k.fx * c.x / c.z + k.cx).clamp(0.0, w);
        let v = (k.fy * c.y / c.z + k.cy).clamp(0.0, h);
        (u0, u1, v0, v1) = (u0.min(u), u1.max(u), v0.min(v), v1.max(v));
    }
    ((u1 - u0).max(0.0) * (v1 - v0).max(0.0)) / (w * h)
}

/// Plans the orbit round `site`: one camera per frame, all looking at the island centre.
///
/// Radius and altitude come from `cfg` or, when absent, from the view angle `cfg.tilt_deg` and the
/// closest distance that frames the island. Geometric problems that still give a usable project
/// (too low, too far, inside the island) are returned as `warnings`; invalid input is an error.
///
/// ```
/// use atoll::method::plan::{plan_orbit, PlanConfig, Site};
/// // Liberty Island, about 500 m across (WGS 84 degrees, metres).
/// let site = Site { name: "Liberty Island".into(), latitude_deg: 40.6892,
///                   longitude_deg: -74.0445, extent_m: 500.0 };
/// let plan = plan_orbit(&site, &PlanConfig::default()).unwrap();
/// assert_eq!(plan.frames.len(), 90);
/// assert!((plan.view_tilt_deg - 55.0).abs() < 1e-6);
/// assert!(plan.altitude_m > 100.0); // metres above sea level
/// ```
pub fn plan_orbit(site: &Site, cfg: &PlanConfig) -> Result<OrbitPlan, PlanError> {
    check_site(site)?;
    check_config(cfg)?;
    let k = Intrinsics::from_vertical_fov(cfg.fov_deg, cfg.width, cfg.height);
    let target = Vector3::new(0.0, 0.0, cfg.target_altitude_m);
    let tilt = cfg.tilt_deg.to_radians();
    let edge = island_edge(site.extent_m);
    let ring = |r: f64, h: f64| ring_cameras(k, &target, r, h, cfg.frames, |_| 1.0);
    let (radius, height) = match (cfg.radius_m, cfg.altitude_m) {
        (Some(r), Some(a)) => (r, a - target.z),
        (Some(r), None) => (r, r / tilt.tan()),
        (None, Some(a)) => ((a - target.z) * tilt.tan(), a - target.z),
        (None, None) => {
            closest_framing(&edge, (site.extent_m / 2.0).max(1.0), cfg.fill, tilt, ring)
        }
    };
    if !(height > 0.0 && radius > 0.0) {
        return Err(PlanError::InvalidConfig(format!(
            "the cameras ({:.1} m) must fly above the target ({:.1} m); raise the camera altitude",
            target.z + height,
            target.z
        )));
    }
    let origin = Geodetic {
        latitude_deg: site.latitude_deg,
        longitude_deg: site.longitude_deg,
        height_m: 0.0,
    };
    let local = LocalFrame::new(origin);
    let target_geo = Geodetic {
        height_m: cfg.target_altitude_m,
        ..origin
    };
    let target_ecef = target_geo.to_ecef();
    let altitude = target.z + height;
    let nominal = ring(radius, height).ok_or_else(|| {
        PlanError::InvalidConfig("a camera would look straight down; use a radius > 0".into())
    })?;
    let mut frames = Vec::with_capacity(nominal.len());
    for cam in &nominal {
        // Constant altitude above the ellipsoid, not above the tangent plane.
        let position = Geodetic {
            height_m: altitude,
            ..local.enu_to_geodetic(&cam.pose.centre)
        };
        let centre = local.geodetic_to_enu(&position);
        let rotation = look_at(&centre, &target).ok_or_else(|| {
            PlanError::InvalidConfig("a camera would look straight down; use a radius > 0".into())
        })?;
        let d = ecef_to_enu_rotation(position.latitude_deg, position.longitude_deg)
            * (target_ecef - position.to_ecef());
        frames.push(PlannedFrame {
            position,
            pan_deg: d.x.atan2(d.y).to_degrees().rem_euclid(360.0),
            tilt_deg: d.x.hypot(d.y).atan2(-d.z).to_degrees(),
            roll_deg: 0.0,
            camera: Camera {
                intrinsics: k,
                pose: Pose { rotation, centre },
            },
        });
    }
    let cams: Vec<Camera> = frames.iter().map(|f| f.camera).collect();
    let extent = worst_extent(&cams, &edge);
    let min_coverage = cams
        .iter()
        .map(|c| coverage(c, &edge))
        .fold(f64::INFINITY, f64::min);
    let mut plan = OrbitPlan {
        site: site.clone(),
        target: target_geo,
        radius_m: radius,
        altitude_m: altitude,
        distance_m: radius.hypot(height),
        view_tilt_deg: radius.atan2(height).to_degrees(),
        fov_deg: cfg.fov_deg,
        width: cfg.width,
        height: cfg.height,
        frame_rate: cfg.frame_rate,
        frames,
        worst_extent: extent,
        min_coverage,
        warnings: Vec::new(),
    };
    plan.warnings = warnings(&plan, cfg);
    Ok(plan)
}

fn warnings(plan: &OrbitPlan, cfg: &PlanConfig) -> Vec<String> {
    let mut w = Vec::new();
    if plan.worst_extent.is_infinite() {
        w.push(format!(
            "too close: parts of the island ({:.0} m across) are behind the cameras; raise \
             the altitude or the radius",
            plan.site.extent_m
        ));
    } else if plan.worst_extent > 1.0 {
        w.push(format!(
            "too close: the island ({:.0} m across) does not fit the frame (its edge reaches \
             {:.0}% of the half-frame); raise the altitude or the radius, or widen the field of view",
            plan.site.extent_m,
            plan.worst_extent * 100.0
        ));
    }
    if plan.altitude_m < cfg.min_safe_altitude_m {
        w.push(format!(
            "too low: the cameras fly at {:.0} m, below {:.0} m, where terrain, buildings and \
             Google Earth's 3D mesh distort the views; raise the altitude",
            plan.altitude_m, cfg.min_safe_altitude_m
        ));
    }
    if plan.min_coverage < cfg.min_coverage {
        w.push(format!(
            "too far: the island covers only {:.1}% of some frames (under {:.0}%); lower \
             the radius or the altitude, or narrow the field of view",
            plan.min_coverage * 100.0,
            cfg.min_coverage * 100.0
        ));
    }
    if plan.radius_m < plan.site.extent_m / 2.0 {
        w.push(format!(
            "the orbit radius ({:.0} m) is smaller than the island's half-size ({:.0} m): the \
             cameras fly over land, and their centres are not a clean ring round the coast",
            plan.radius_m,
            plan.site.extent_m / 2.0
        ));
    }
    if plan.width > GES_MAX_SIZE.0 || plan.height > GES_MAX_SIZE.1 {
        w.push(format!(
            "{}x{} is larger than Google Earth Studio renders ({}x{})",
            plan.width, plan.height, GES_MAX_SIZE.0, GES_MAX_SIZE.1
        ));
    }
    w
}

#[cfg(test)]
mod tests;
