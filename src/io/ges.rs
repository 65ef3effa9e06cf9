//! Google Earth Studio "3D Camera Tracking (JSON)" export, Coordinate Space: Global.
//!
//! The file is read into spec-shaped serde structs ([`RawTracking`], [`RawFrame`]) and then
//! checked into a [`Tracking`]: camera centres come from `coordinate` (WGS 84 latitude and
//! longitude in degrees, altitude in metres; the altitude datum is unconfirmed, see
//! `formats.md`), orientations from `rotation` (intrinsic XYZ Euler angles in degrees giving the
//! camera-to-ECEF rotation in OpenCV axes), intrinsics from `fovVertical`. The ECEF-like
//! `position` is never read.

use std::io::{Read, Write};
use std::path::Path;

use nalgebra::Matrix3;
use serde::{Deserialize, Serialize};

use crate::io::InputError;
use crate::method::camera::{Camera, Intrinsics, Pose};
use crate::method::geodesy::{Geodetic, LocalFrame};

/// Sphere radius, metres, that one public generator uses for the `position` field; atoll writes
/// `position` the same way and never reads it.
pub const GES_POSITION_SPHERE_RADIUS_M: f64 = 6_371_010.0;

/// The top level of a tracking export, exactly as Google Earth Studio writes it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct RawTracking {
    /// Project name.
    #[serde(default)]
    pub name: String,
    /// Rendered image width, pixels.
    pub width: u32,
    /// Rendered image height, pixels.
    pub height: u32,
    /// Frames per second.
    pub frame_rate: f64,
    /// Frame count as stated; converters disagree on whether it is off by one, so atoll counts
    /// `camera_frames` instead.
    #[serde(default)]
    pub num_frames: Option<u64>,
    /// Duration, seconds.
    #[serde(default)]
    pub duration_seconds: Option<f64>,
    /// One entry per rendered frame.
    pub camera_frames: Vec<RawFrame>,
    /// Tracked points (unused by atoll, kept as raw JSON).
    #[serde(default)]
    pub track_points: Vec<serde_json::Value>,
}

/// One camera frame of a tracking export.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct RawFrame {
    /// ECEF-like position, metres; not WGS 84 for every generator, so atoll ignores it.
    #[serde(default)]
    pub position: Option<RawXyz>,
    /// Intrinsic XYZ Euler angles, degrees, of the camera-to-ECEF rotation.
    pub rotation: RawXyz,
    /// WGS 84 geodetic position of the camera.
    pub coordinate: RawCoordinate,
    /// Vertical field of view, degrees.
    pub fov_vertical: f64,
}

/// A `{x, y, z}` triple.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RawXyz {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// A `{latitude, longitude, altitude}` triple: degrees, degrees, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RawCoordinate {
    /// Latitude, degrees north.
    pub latitude: f64,
    /// Longitude, degrees east.
    pub longitude: f64,
    /// Altitude, metres (datum unconfirmed: ellipsoid or sea level).
    pub altitude: f64,
}

/// A checked tracking export.
#[derive(Debug, Clone, PartialEq)]
pub struct Tracking {
    /// Project name.
    pub name: String,
    /// Rendered image width, pixels.
    pub width: u32,
    /// Rendered image height, pixels.
    pub height: u32,
    /// Frames per second.
    pub frame_rate: f64,
    /// The camera of each rendered frame, in frame order (never empty after reading).
    pub frames: Vec<TrackedFrame>,
}

/// The camera of one rendered frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackedFrame {
    /// Camera centre, WGS 84 (the height is GES's altitude, datum unconfirmed).
    pub coordinate: Geodetic,
    /// Intrinsic XYZ Euler angles, degrees, of the camera-to-ECEF rotation.
    pub rotation_deg: [f64; 3],
    /// Vertical field of view, degrees.
    pub fov_vertical_deg: f64,
}

/// Why a tracking export could not be read.
#[derive(Debug, thiserror::Error)]
pub enum GesError {
    /// The bytes are not JSON of the export's shape.
    #[error("{0} (expected the \"3D Camera Tracking (JSON)\" export, Coordinate Space: Global)")]
    Json(#[from] serde_json::Error),
    /// The bytes could not be read.
    #[error("cannot read: {0}")]
    Io(#[from] std::io::Error),
    /// `cameraFrames` is empty.
    #[error("cameraFrames is empty; re-export with 3D camera tracking enabled for every frame")]
    NoFrames,
    /// The image size is zero.
    #[error("image size {width}×{height} pixels is empty; width and height must be positive")]
    ImageSize {
        /// Stated width, pixels.
        width: u32,
        /// Stated height, pixels.
        height: u32,
    },
    /// The frame rate is not a positive finite number.
    #[error("frameRate = {0} is not a positive finite number of frames per second")]
    FrameRate(f64),
    /// One field of one camera frame is out of range.
    #[error("cameraFrames[{index}].{field} = {value} is {problem}")]
    Frame {
        /// Index of the frame in `cameraFrames`, from 0.
        index: usize,
        /// The field, e.g. `coordinate.latitude`.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What is wrong with it.
        problem: &'static str,
    },
}

/// The rotation `Rx(x) · Ry(y) · Rz(z)` for angles in degrees: intrinsic XYZ Euler angles,
/// as scipy's `Rotation.from_euler("XYZ", [x, y, z], degrees=True)`.
///
/// ```
/// use atoll::io::ges::euler_xyz_deg_to_matrix;
/// // A quarter turn about z (degrees): x goes to y.
/// let r = euler_xyz_deg_to_matrix([0.0, 0.0, 90.0]);
/// let v = r * nalgebra::Vector3::new(1.0, 0.0, 0.0);
/// assert!((v.y - 1.0).abs() < 1e-12);
/// ```
pub fn euler_xyz_deg_to_matrix(angles_deg: [f64; 3]) -> Matrix3<f64> {
    let [x, y, z] = angles_deg.map(f64::to_radians);
    let (sx, cx) = x.sin_cos();
    let (sy, cy) = y.sin_cos();
    let (sz, cz) = z.sin_cos();
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cx, -sx, 0.0, sx, cx);
    let ry = Matrix3::new(cy, 0.0, sy, 0.0, 1.0, 0.0, -sy, 0.0, cy);
    let rz = Matrix3::new(cz, -sz, 0.0, sz, cz, 0.0, 0.0, 0.0, 1.0);
    rx * ry * rz
}

/// Intrinsic XYZ Euler angles, degrees, of a rotation matrix: the inverse of
/// [`euler_xyz_deg_to_matrix`], with y in [−90, 90] and x, z in (−180, 180]. At gimbal lock
/// (y = ±90°) only x ± z is defined; z is set to 0.
///
/// ```
/// use atoll::io::ges::{euler_xyz_deg_to_matrix, matrix_to_euler_xyz_deg};
/// let a = matrix_to_euler_xyz_deg(&euler_xyz_deg_to_matrix([180.0, -56.0835, -90.0]));
/// assert!((a[1] + 56.0835).abs() < 1e-9 && (a[2] + 90.0).abs() < 1e-9); // degrees
/// ```
pub fn matrix_to_euler_xyz_deg(r: &Matrix3<f64>) -> [f64; 3] {
    // R = Rx(a) Ry(b) Rz(c): R02 = sin b, R12 = -sin a cos b, R22 = cos a cos b,
    // R01 = -cos b sin c, R00 = cos b cos c.
    let cos_b = r[(0, 0)].hypot(r[(0, 1)]);
    let b = r[(0, 2)].atan2(cos_b);
    let (a, c) = if cos_b > 1e-12 {
        ((-r[(1, 2)]).atan2(r[(2, 2)]), (-r[(0, 1)]).atan2(r[(0, 0)]))
    } else {
        // With c = 0, R = Rx(a) Ry(±90°): R21 = sin a, R11 = cos a.
        (r[(2, 1)].atan2(r[(1, 1)]), 0.0)
    };
    [a.to_degrees(), b.to_degrees(), c.to_degrees()]
}

impl TrackedFrame {
    /// Camera-to-ECEF rotation: its columns are the camera's x (right), y (down) and z
    /// (forward) axes in ECEF (EPSG:4978) axes.
    ///
    /// ```
    /// use atoll::method::geodesy::Geodetic;
    /// use atoll::io::ges::TrackedFrame;
    /// let f = TrackedFrame {
    ///     coordinate: Geodetic { latitude_deg: 0.0, longitude_deg: 0.0, height_m: 1000.0 },
    ///     rotation_deg: [0.0, 0.0, 0.0],
    ///     fov_vertical_deg: 40.0,
    /// };
    /// assert_eq!(f.camera_to_ecef(), nalgebra::Matrix3::identity());
    /// ```
    pub fn camera_to_ecef(&self) -> Matrix3<f64> {
        euler_xyz_deg_to_matrix(self.rotation_deg)
    }
}

impl Tracking {
    /// Pinhole intrinsics of frame `i` at the rendered size, in pixels, from its vertical field
    /// of view. Panics when `i >= self.frames.len()`, like slice indexing.
    ///
    /// ```
    /// # use atoll::io::ges::{Tracking, TrackedFrame};
    /// # use atoll::method::geodesy::Geodetic;
    /// let t = Tracking {
    ///     name: "orbit".into(), width: 1920, height: 1080, frame_rate: 30.0,
    ///     frames: vec![TrackedFrame {
    ///         coordinate: Geodetic { latitude_deg: 0.0, longitude_deg: 0.0, height_m: 500.0 },
    ///         rotation_deg: [0.0; 3],
    ///         fov_vertical_deg: 90.0,
    ///     }],
    /// };
    /// assert!((t.intrinsics(0).fy - 540.0).abs() < 1e-9); // pixels
    /// ```
    pub fn intrinsics(&self, i: usize) -> Intrinsics {
        Intrinsics::from_vertical_fov(self.frames[i].fov_vertical_deg, self.width, self.height)
    }

    /// Every frame's camera in the local ENU frame `frame` (metres, OpenCV camera axes):
    /// centre = ENU of `coordinate`, rotation = `R_ecef→enu(origin) · camera_to_ecef`.
    ///
    /// ```
    /// # use atoll::io::ges::{Tracking, TrackedFrame};
    /// # use atoll::method::geodesy::{Geodetic, LocalFrame};
    /// let lat = 33.9165;
    /// let t = Tracking {
    ///     name: "nadir".into(), width: 1920, height: 1080, frame_rate: 30.0,
    ///     frames: vec![TrackedFrame {
    ///         coordinate: Geodetic { latitude_deg: lat, longitude_deg: 0.0, height_m: 800.0 },
    ///         rotation_deg: [180.0, lat - 90.0, -90.0],
    ///         fov_vertical_deg: 40.0,
    ///     }],
    /// };
    /// let origin = t.centroid_origin();
    /// let cams = t.cameras_enu(&LocalFrame::new(origin));
    /// assert!((cams[0].pose.centre.z - 800.0).abs() < 1e-6); // metres up
    /// assert!((cams[0].pose.rotation[(2, 2)] + 1.0).abs() < 1e-9); // looks straight down
    /// ```
    pub fn cameras_enu(&self, frame: &LocalFrame) -> Vec<Camera> {
        let to_enu = frame.ecef_to_enu_rotation();
        self.frames
            .iter()
            .map(|f| Camera {
                intrinsics: Intrinsics::from_vertical_fov(
                    f.fov_vertical_deg,
                    self.width,
                    self.height,
                ),
                pose: Pose {
                    rotation: to_enu * f.camera_to_ecef(),
                    centre: frame.geodetic_to_enu(&f.coordinate),
                },
            })
            .collect()
    }

    /// A sensible ENU origin for the orbit: the mean camera latitude, the circular mean camera
    /// longitude (correct across the antimeridian), height 0 m.
    ///
    /// ```
    /// # use atoll::io::ges::{Tracking, TrackedFrame};
    /// # use atoll::method::geodesy::Geodetic;
    /// let frame = |lon: f64| TrackedFrame {
    ///     coordinate: Geodetic { latitude_deg: -17.0, longitude_deg: lon, height_m: 900.0 },
    ///     rotation_deg: [0.0; 3],
    ///     fov_vertical_deg: 40.0,
    /// };
    /// let t = Tracking {
    ///     name: String::new(), width: 1920, height: 1080, frame_rate: 30.0,
    ///     frames: vec![frame(179.0), frame(-179.0)],
    /// };
    /// let o = t.centroid_origin();
    /// assert!((o.longitude_deg.abs() - 180.0).abs() < 1e-9); // degrees
    /// assert_eq!(o.height_m, 0.0);
    /// ```
    pub fn centroid_origin(&self) -> Geodetic {
        crate::method::geodesy::mean_position(self.frames.iter().map(|f| &f.coordinate))
    }

    /// Checks a raw export: at least one frame, a positive image size and frame rate, finite
    /// numbers, latitude in [−90°, 90°], field of view in (0°, 180°).
    pub fn from_raw(raw: RawTracking) -> Result<Tracking, GesError> {
        if raw.width == 0 || raw.height == 0 {
            return Err(GesError::ImageSize {
                width: raw.width,
                height: raw.height,
            });
        }
        if !(raw.frame_rate.is_finite() && raw.frame_rate > 0.0) {
            return Err(GesError::FrameRate(raw.frame_rate));
        }
        if raw.camera_frames.is_empty() {
            return Err(GesError::NoFrames);
        }
        let frames = raw
            .camera_frames
            .iter()
            .enumerate()
            .map(|(index, f)| check_frame(index, f))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Tracking {
            name: raw.name,
            width: raw.width,
            height: raw.height,
            frame_rate: raw.frame_rate,
            frames,
        })
    }

    /// The raw export Google Earth Studio would write for this tracking: `numFrames` is the
    /// frame count minus 1 (GES counts from frame 0 to the last frame's index),
    /// `durationSeconds` = numFrames / frameRate, `position` on a sphere of radius
    /// [`GES_POSITION_SPHERE_RADIUS_M`], no track points.
    pub fn to_raw(&self) -> RawTracking {
        let camera_frames = self
            .frames
            .iter()
            .map(|f| {
                let g = &f.coordinate;
                let (sl, cl) = g.latitude_deg.to_radians().sin_cos();
                let (so, co) = g.longitude_deg.to_radians().sin_cos();
                let r = GES_POSITION_SPHERE_RADIUS_M + g.height_m;
                let [x, y, z] = f.rotation_deg;
                RawFrame {
                    position: Some(RawXyz {
                        x: r * cl * co,
                        y: r * cl * so,
                        z: r * sl,
                    }),
                    rotation: RawXyz { x, y, z },
                    coordinate: RawCoordinate {
                        latitude: g.latitude_deg,
                        longitude: g.longitude_deg,
                        altitude: g.height_m,
                    },
                    fov_vertical: f.fov_vertical_deg,
                }
            })
            .collect();
        RawTracking {
            name: self.name.clone(),
            width: self.width,
            height: self.height,
            frame_rate: self.frame_rate,
            // As Google Earth Studio writes them: the index of the last frame, and its time.
            num_frames: Some(self.frames.len().saturating_sub(1) as u64),
            duration_seconds: Some(self.frames.len().saturating_sub(1) as f64 / self.frame_rate),
            camera_frames,
            track_points: Vec::new(),
        }
    }
}

fn check_frame(index: usize, f: &RawFrame) -> Result<TrackedFrame, GesError> {
    let bad = |field, value, problem| {
        Err(GesError::Frame {
            index,
            field,
            value,
            problem,
        })
    };
    let c = &f.coordinate;
    let finite: [(&'static str, f64); 7] = [
        ("coordinate.latitude", c.latitude),
        ("coordinate.longitude", c.longitude),
        ("coordinate.altitude", c.altitude),
        ("rotation.x", f.rotation.x),
        ("rotation.y", f.rotation.y),
        ("rotation.z", f.rotation.z),
        ("fovVertical", f.fov_vertical),
    ];
    for (field, value) in finite {
        if !value.is_finite() {
            return bad(field, value, "not a finite number");
        }
    }
    if !(-90.0..=90.0).contains(&c.latitude) {
        return bad(
            "coordinate.latitude",
            c.latitude,
            "outside [-90, 90] degrees",
        );
    }
    if !(f.fov_vertical > 0.0 && f.fov_vertical < 180.0) {
        return bad("fovVertical", f.fov_vertical, "outside (0, 180) degrees");
    }
    Ok(TrackedFrame {
        coordinate: Geodetic {
            latitude_deg: c.latitude,
            longitude_deg: c.longitude,
            height_m: c.altitude,
        },
        rotation_deg: [f.rotation.x, f.rotation.y, f.rotation.z],
        fov_vertical_deg: f.fov_vertical,
    })
}

/// Reads and checks a tracking export (degrees, metres, WGS 84; see the module docs).
///
/// ```
/// use atoll::io::ges::read_tracking;
/// let json = r#"{"name": "p", "width": 1920, "height": 1080, "frameRate": 30,
///   "numFrames": 1, "durationSeconds": 0.033,
///   "cameraFrames": [{"position": {"x": 0, "y": 0, "z": 0},
///     "rotation": {"x": 180, "y": -56.0835, "z": -90},
///     "coordinate": {"latitude": 33.9165, "longitude": 0, "altitude": 800},
///     "fovVertical": 40}],
///   "trackPoints": []}"#;
/// let t = read_tracking(json.as_bytes()).unwrap();
/// assert_eq!(t.frames.len(), 1);
/// assert_eq!(t.frames[0].coordinate.height_m, 800.0); // metres
/// ```
pub fn read_tracking<R: Read>(mut r: R) -> Result<Tracking, GesError> {
    let mut bytes = Vec::new();
    r.read_to_end(&mut bytes)?;
    let raw: RawTracking = serde_json::from_slice(without_bom(&bytes))?;
    Tracking::from_raw(raw)
}

/// `bytes` without a leading UTF-8 byte order mark (which some editors and Windows tools write,
/// and JSON parsers refuse).
fn without_bom(bytes: &[u8]) -> &[u8] {
    bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes)
}

/// Reads and checks the tracking export at `path`; errors name the path.
///
/// ```
/// use atoll::io::ges::read_tracking_file;
/// let err = read_tracking_file(std::path::Path::new("no/such/orbit.json")).unwrap_err();
/// assert!(err.to_string().starts_with("no/such/orbit.json: cannot read"));
/// ```
pub fn read_tracking_file(path: &Path) -> Result<Tracking, InputError> {
    let bytes = std::fs::read(path).map_err(|e| InputError::new(path, e))?;
    let raw: RawTracking = serde_json::from_slice(without_bom(&bytes))
        .map_err(|e| InputError::new(path, GesError::from(e)))?;
    Tracking::from_raw(raw).map_err(|e| InputError::new(path, e))
}

/// Writes `tracking` in Google Earth Studio's export shape (pretty JSON, shortest round-trip
/// numbers, so the same tracking always gives the same bytes and reads back exactly).
///
/// ```
/// # use atoll::io::ges::{read_tracking, write_tracking, Tracking, TrackedFrame};
/// # use atoll::method::geodesy::Geodetic;
/// let t = Tracking {
///     name: "orbit".into(), width: 1920, height: 1080, frame_rate: 30.0,
///     frames: vec![TrackedFrame {
///         coordinate: Geodetic { latitude_deg: -17.5, longitude_deg: -149.8, height_m: 950.0 },
///         rotation_deg: [12.0, -30.0, 45.0],
///         fov_vertical_deg: 34.5,
///     }],
/// };
/// let mut out = Vec::new();
/// write_tracking(&mut out, &t).unwrap();
/// assert_eq!(read_tracking(&out[..]).unwrap(), t);
/// ```
pub fn write_tracking<W: Write>(mut w: W, tracking: &Tracking) -> std::io::Result<()> {
    serde_json::to_writer_pretty(&mut w, &tracking.to_raw())?;
    w.write_all(b"\n")?;
    w.flush()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn frame(lat: f64, lon: f64, rot: [f64; 3]) -> TrackedFrame {
        TrackedFrame {
            coordinate: Geodetic {
                latitude_deg: lat,
                longitude_deg: lon,
                height_m: 750.0,
            },
            rotation_deg: rot,
            fov_vertical_deg: 35.0,
        }
    }

    fn tracking(frames: Vec<TrackedFrame>) -> Tracking {
        Tracking {
            name: "test".into(),
            width: 1920,
            height: 1080,
            frame_rate: 30.0,
            frames,
        }
    }

    #[test]
    fn nadir_camera_looks_down_with_north_up() {
        // formats.md's check holds at longitude 0 for any latitude; elsewhere the same camera
        // is the longitude-0 one turned about the Earth's axis.
        for (lat, lon) in [
            (33.9165f64, 0.0f64),
            (-41.25, 0.0),
            (-41.25, 174.87),
            (12.0, -60.0),
        ] {
            let at_greenwich = euler_xyz_deg_to_matrix([180.0, lat - 90.0, -90.0]);
            let spin = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), lon.to_radians());
            let rot = if lon == 0.0 {
                [180.0, lat - 90.0, -90.0]
            } else {
                matrix_to_euler_xyz_deg(&(spin.into_inner() * at_greenwich))
            };
            let t = tracking(vec![frame(lat, lon, rot)]);
            let origin = Geodetic {
                latitude_deg: lat,
                longitude_deg: lon,
                height_m: 0.0,
            };
            let cam = t.cameras_enu(&LocalFrame::new(origin))[0];
            let r = cam.pose.rotation;
            let close = |v: Vector3<f64>, want: [f64; 3]| (v - Vector3::from(want)).norm() < 1e-9;
            assert!(
                close(r.column(0).into_owned(), [1.0, 0.0, 0.0]),
                "x east: {r}"
            );
            assert!(
                close(r.column(1).into_owned(), [0.0, -1.0, 0.0]),
                "y south: {r}"
            );
            assert!(
                close(r.column(2).into_owned(), [0.0, 0.0, -1.0]),
                "z down: {r}"
            );
            assert!((cam.pose.centre - Vector3::new(0.0, 0.0, 750.0)).norm() < 1e-6);
        }
    }

    #[test]
    fn other_euler_order_is_wrong() {
        // Rz·Ry·Rx differs from Rx·Ry·Rz for the nadir check, so the order matters.
        let lat: f64 = 33.9165;
        let [x, y, z] = [180.0f64, lat - 90.0, -90.0].map(f64::to_radians);
        let rz = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), z);
        let ry = nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), y);
        let rx = nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), x);
        let ours = euler_xyz_deg_to_matrix([180.0, lat - 90.0, -90.0]);
        assert!(((rx * ry * rz).into_inner() - ours).norm() < 1e-12);
        assert!(((rz * ry * rx).into_inner() - ours).norm() > 0.5);
    }

    #[test]
    fn euler_round_trip_random_and_gimbal_lock() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..2000 {
            let a = [
                rng.gen_range(-179.9..180.0),
                rng.gen_range(-89.9..89.9),
                rng.gen_range(-179.9..180.0),
            ];
            let m = euler_xyz_deg_to_matrix(a);
            let b = matrix_to_euler_xyz_deg(&m);
            for k in 0..3 {
                assert!((a[k] - b[k]).abs() < 1e-7, "{a:?} -> {b:?}");
            }
        }
        for y in [90.0, -90.0] {
            for (x, z) in [(30.0, 0.0), (10.0, 50.0), (-120.0, 170.0)] {
                let m = euler_xyz_deg_to_matrix([x, y, z]);
                let b = matrix_to_euler_xyz_deg(&m);
                assert!(b.iter().all(|v| v.is_finite()));
                assert!(
                    (euler_xyz_deg_to_matrix(b) - m).norm() < 1e-9,
                    "{x} {y} {z}: {b:?}"
                );
                assert_eq!(b[2], 0.0);
            }
        }
    }

    #[test]
    fn json_round_trip_is_exact_and_deterministic() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let frames = (0..50)
            .map(|_| {
                frame(
                    rng.gen_range(-80.0..80.0),
                    rng.gen_range(-180.0..180.0),
                    [rng.gen_range(-180.0..180.0), rng.gen_range(-90.0..0.0), 0.1],
                )
            })
            .collect();
        let t = tracking(frames);
        let (mut a, mut b) = (Vec::new(), Vec::new());
        write_tracking(&mut a, &t).unwrap();
        write_tracking(&mut b, &t).unwrap();
        assert_eq!(a, b);
        assert_eq!(read_tracking(&a[..]).unwrap(), t);
        let v: serde_json::Value = serde_json::from_slice(&a).unwrap();
        // GES writes the last frame's index and time, not the count.
        assert_eq!(v["numFrames"], 49);
        assert!((v["durationSeconds"].as_f64().unwrap() - 49.0 / 30.0).abs() < 1e-12);
        assert_eq!(v["trackPoints"], serde_json::json!([]));
        let p = &v["cameraFrames"][0]["position"];
        let r = (p["x"].as_f64().unwrap().powi(2)
            + p["y"].as_f64().unwrap().powi(2)
            + p["z"].as_f64().unwrap().powi(2))
        .sqrt();
        assert!((r - GES_POSITION_SPHERE_RADIUS_M - 750.0).abs() < 1e-6);
    }

    #[test]
    fn counts_camera_frames_not_num_frames() {
        let mut raw = tracking(vec![frame(1.0, 2.0, [0.0; 3]); 3]).to_raw();
        raw.num_frames = Some(4);
        let json = serde_json::to_vec(&raw).unwrap();
        assert_eq!(read_tracking(&json[..]).unwrap().frames.len(), 3);
    }

    fn read_str(s: &str) -> Result<Tracking, GesError> {
        read_tracking(s.as_bytes())
    }

    #[test]
    fn a_byte_order_mark_is_skipped() {
        let good =
            serde_json::to_string(&tracking(vec![frame(10.0, 20.0, [0.0; 3])]).to_raw()).unwrap();
        let t = read_str(&format!("\u{feff}{good}")).unwrap();
        assert_eq!(t, read_str(&good).unwrap());
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bom.json");
        std::fs::write(&path, format!("\u{feff}{good}")).unwrap();
        assert_eq!(read_tracking_file(&path).unwrap(), t);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let good =
            serde_json::to_string(&tracking(vec![frame(10.0, 20.0, [0.0; 3])]).to_raw()).unwrap();
        assert!(read_str(&good).is_ok());
        // Missing field: serde names it.
        let e = read_str(&good.replace("\"fovVertical\"", "\"fov\"")).unwrap_err();
        assert!(e.to_string().contains("fovVertical"), "{e}");
        // NaN is not JSON; null is not a number; 1e999 is out of range.
        for bad in ["NaN", "null", "1e999", "\"7\""] {
            let s = good.replace("\"fovVertical\":35.0", &format!("\"fovVertical\":{bad}"));
            assert_ne!(s, good);
            assert!(matches!(read_str(&s), Err(GesError::Json(_))), "{bad}");
        }
        let e = read_str(&good.replace("\"latitude\":10.0", "\"latitude\":91.5")).unwrap_err();
        assert!(
            e.to_string()
                .contains("cameraFrames[0].coordinate.latitude = 91.5"),
            "{e}"
        );
        let e = read_str(&good.replace("\"fovVertical\":35.0", "\"fovVertical\":0")).unwrap_err();
        assert!(
            matches!(
                e,
                GesError::Frame {
                    index: 0,
                    field: "fovVertical",
                    ..
                }
            ),
            "{e}"
        );
        let mut empty = tracking(vec![frame(0.0, 0.0, [0.0; 3])]).to_raw();
        empty.camera_frames.clear();
        let e = read_str(&serde_json::to_string(&empty).unwrap()).unwrap_err();
        assert!(matches!(e, GesError::NoFrames));
        let e = read_str(&good.replace("\"width\":1920", "\"width\":0")).unwrap_err();
        assert!(matches!(e, GesError::ImageSize { .. }));
        assert!(read_str("").is_err());
        assert!(read_str("[1, 2]").is_err());
        assert!(read_str(&good[..good.len() / 2]).is_err());
    }

    #[test]
    fn file_errors_name_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("orbit.json");
        std::fs::write(&path, "{\"width\": 5}").unwrap();
        let e = read_tracking_file(&path).unwrap_err();
        let msg = e.to_string();
        assert!(msg.starts_with(&path.display().to_string()), "{msg}");
        assert!(msg.contains("missing field"), "{msg}");
    }
}
