//! Google Earth Studio projects (`.esp`, JSON): a writer for planned orbits and a reader that
//! gives the keyframes back in physical units.
//!
//! The layout follows real projects as public generators reproduce them (modelVersion 18): a
//! `settings` block, one scene whose `attributes` tree holds `cameraGroup` →
//! `cameraPositionGroup` → `position` → `longitude`, `latitude`, `altitude`; `cameraTargetEffect`
//! → `poi` → `longitudePOI`, `latitudePOI`, `altitudePOI` (plus `enabled` and `influence`);
//! `cameraRotationGroup` → `rotationX` (pan), `rotationY` (tilt), `rotationZ` (roll);
//! `cameraLensGroup` → `fov`. Every value is stored normalised, `relative = (x − min)/(max −
//! min)` over the attribute's [`ValueRange`]; keyframe `time` is a fraction of the scene duration.
//! Projects saved by Google Earth Studio also show a logarithmic camera altitude (a scene's
//! `animationModel.logarithmic: true`: see [`Interpolation::Power`]), longitude ranges wider than
//! 360° (values wrap into [−180°, 180°]) and modelVersion 16 to 18; the reader takes all of them.
//! atoll writes linear scales.
//!
//! Frame count: a project of `duration` D frames renders D + 1 images (frames 0 to D); so a
//! project for N frames has `duration` N − 1 and frame `i` sits at time `i/(N − 1)` (two
//! independent generators agree; unverified here without Google Earth Studio).
//!
//! The reader parses spec-shaped serde structs ([`RawProject`], [`RawAttribute`], ...) and then
//! checks them into an [`EspProject`]; errors name the offending JSON path in the form
//! `scenes[0]/cameraGroup/cameraPositionGroup/position/longitude/keyframes[3]`.

use std::io::Write;

use crate::method::geodesy::Geodetic;
use crate::method::plan::OrbitPlan;

/// The project format version atoll writes (the newest seen in real files).
pub const MODEL_VERSION: u32 = 18;

/// The physical range that a normalised value `relative ∈ [0, 1]` spans.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValueRange {
    /// Value at `relative = 0`.
    pub min: f64,
    /// Value at `relative = 1`.
    pub max: f64,
}

impl ValueRange {
    /// `(x − min)/(max − min)`.
    ///
    /// ```
    /// use atoll::io::esp::LONGITUDE_RANGE;
    /// assert_eq!(LONGITUDE_RANGE.normalise(0.0), 0.5); // degrees east → relative
    /// ```
    pub fn normalise(&self, x: f64) -> f64 {
        (x - self.min) / (self.max - self.min)
    }

    /// `min + relative·(max − min)`.
    ///
    /// ```
    /// use atoll::io::esp::ALTITUDE_RANGE;
    /// let r = ALTITUDE_RANGE.normalise(350.0); // metres above sea level
    /// assert!((ALTITUDE_RANGE.denormalise(r) - 350.0).abs() < 1e-6);
    /// ```
    pub fn denormalise(&self, relative: f64) -> f64 {
        self.min + relative * (self.max - self.min)
    }
}

/// Longitude, degrees east.
pub const LONGITUDE_RANGE: ValueRange = ValueRange {
    min: -180.0,
    max: 180.0,
};
/// Latitude, degrees north.
pub const LATITUDE_RANGE: ValueRange = ValueRange {
    min: -90.0,
    max: 90.0,
};
/// Altitude (camera and point of interest), metres above sea level. Real projects state
/// `minValueRange: -500, maxValueRange: 65117481` in the file (`formats.md` quotes a minimum of
/// 1); atoll writes the range into every altitude it writes and reads the range the file states.
pub const ALTITUDE_RANGE: ValueRange = ValueRange {
    min: -500.0,
    max: 65_117_481.0,
};
/// Pan (`rotationX`), degrees: 0 = north, 90 = east.
pub const PAN_RANGE: ValueRange = ValueRange {
    min: 0.0,
    max: 360.0,
};
/// Tilt (`rotationY`), degrees: 0 = straight down, 90 = the horizon.
pub const TILT_RANGE: ValueRange = ValueRange {
    min: 0.0,
    max: 180.0,
};
/// Field of view (`fov`), degrees.
pub const FOV_RANGE: ValueRange = ValueRange {
    min: 1.0,
    max: 179.0,
};

mod raw;
mod read;
pub use raw::*;
pub use read::{from_raw, read_esp, read_esp_file, scene_logarithmic};

// ---------------------------------------------------------------------------------------------
// Checked types.

/// A keyframe in physical units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Keyframe {
    /// Fraction of the scene duration, [0, 1].
    pub time: f64,
    /// Value in the attribute's unit (degrees or metres).
    pub value: f64,
}

/// How a track's values are interpolated between keyframes.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Interpolation {
    /// Linear in the physical value.
    #[default]
    Linear,
    /// Google Earth Studio's logarithmic altitude (a scene's `animationModel.logarithmic`, or an
    /// attribute's `value.logarithmic`): the file stores `s = ((x − min)/(max − min))^(1/15)`
    /// and Google Earth Studio interpolates `s`, so a zoom slows down near the ground.
    Power {
        /// The attribute's value range, metres.
        range: ValueRange,
        /// The exponent (15 in every project seen).
        exponent: f64,
    },
    /// A longitude, interpolated as stored and then wrapped into [−180°, 180°] (projects whose
    /// longitude range is wider than 360° store values outside [−180°, 180°]).
    Longitude,
}

/// Exponent of Google Earth Studio's logarithmic altitude scale: `x = min + (max − min)·s^15`
/// for a stored `s ∈ [0, 1]` (fits projects saved by Google Earth Studio to 0.3 m over the
/// whole range).
pub const LOGARITHMIC_ALTITUDE_EXPONENT: f64 = 15.0;

/// `x` wrapped into [−180°, 180°] (values already there are kept, 180 included).
///
/// ```
/// use atoll::io::esp::wrap_longitude_deg;
/// assert_eq!(wrap_longitude_deg(190.0), -170.0); // degrees east
/// assert_eq!(wrap_longitude_deg(-540.0 + 12.5), -167.5);
/// assert_eq!(wrap_longitude_deg(180.0), 180.0);
/// ```
pub fn wrap_longitude_deg(x: f64) -> f64 {
    if (-180.0..=180.0).contains(&x) {
        x
    } else {
        (x + 180.0).rem_euclid(360.0) - 180.0
    }
}

impl Interpolation {
    /// Physical value → the space interpolated in.
    fn to_space(self, x: f64) -> f64 {
        match self {
            Interpolation::Power { range, exponent } => {
                range.normalise(x).max(0.0).powf(1.0 / exponent)
            }
            _ => x,
        }
    }

    /// Interpolated space → physical value.
    fn out_of_space(self, s: f64) -> f64 {
        match self {
            Interpolation::Power { range, exponent } => {
                range.denormalise(s.max(0.0).powf(exponent))
            }
            Interpolation::Longitude => wrap_longitude_deg(s),
            Interpolation::Linear => s,
        }
    }
}

/// One animated attribute in physical units.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    /// The static value (used when there are no keyframes).
    pub value: f64,
    /// Keyframes in increasing time; may be empty. Longitudes keep the file's value (possibly
    /// outside [−180°, 180°]) so that interpolation goes the way Google Earth Studio goes.
    pub keyframes: Vec<Keyframe>,
    /// How values between keyframes are found.
    pub interpolation: Interpolation,
}

impl Track {
    /// A value with no keyframes.
    pub fn constant(value: f64) -> Track {
        Track {
            value,
            keyframes: Vec::new(),
            interpolation: Interpolation::Linear,
        }
    }

    /// The value at scene time `t` (fraction of the duration): exact at keyframes, linear
    /// between them in the track's [`Interpolation`] space (Google Earth Studio may also ease
    /// between keyframes), held before the first and after the last; longitudes wrapped into
    /// [−180°, 180°].
    ///
    /// ```
    /// use atoll::io::esp::{Interpolation, Keyframe, Track};
    /// let t = Track { value: 0.0, keyframes: vec![Keyframe { time: 0.0, value: 10.0 },
    ///                                            Keyframe { time: 1.0, value: 20.0 }],
    ///                 interpolation: Interpolation::Linear };
    /// assert_eq!(t.value_at(0.25), 12.5); // in the attribute's unit
    /// ```
    pub fn value_at(&self, t: f64) -> f64 {
        let k = &self.keyframes;
        let f = self.interpolation;
        let (Some(first), Some(last)) = (k.first(), k.last()) else {
            return f.out_of_space(f.to_space(self.value));
        };
        if t <= first.time {
            return f.out_of_space(f.to_space(first.value));
        }
        if t >= last.time {
            return f.out_of_space(f.to_space(last.value));
        }
        let i = k.partition_point(|kf| kf.time <= t);
        let s = match (k.get(i.wrapping_sub(1)), k.get(i)) {
            (Some(a), Some(b)) if b.time > a.time => {
                let (sa, sb) = (f.to_space(a.value), f.to_space(b.value));
                sa + (sb - sa) * (t - a.time) / (b.time - a.time)
            }
            (Some(a), _) => f.to_space(a.value),
            _ => f.to_space(last.value),
        };
        f.out_of_space(s)
    }
}

/// The point of interest every camera looks at (`cameraTargetEffect`).
#[derive(Debug, Clone, PartialEq)]
pub struct PoiTracks {
    /// Longitude, degrees east.
    pub longitude_deg: Track,
    /// Latitude, degrees north.
    pub latitude_deg: Track,
    /// Altitude, metres above sea level.
    pub altitude_m: Track,
    /// How strongly the camera is turned towards the point (1 = fully).
    pub influence: f64,
}

/// The camera's animated attributes.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraTracks {
    /// Camera longitude, degrees east.
    pub longitude_deg: Track,
    /// Camera latitude, degrees north.
    pub latitude_deg: Track,
    /// Camera altitude, metres above sea level.
    pub altitude_m: Track,
    /// The point of interest, when the target effect is enabled.
    pub poi: Option<PoiTracks>,
    /// Pan, degrees (absent: Google Earth Studio's default).
    pub pan_deg: Option<Track>,
    /// Tilt off nadir, degrees (absent: default).
    pub tilt_deg: Option<Track>,
    /// Vertical field of view, degrees (absent: default).
    pub fov_deg: Option<Track>,
}

/// A checked Google Earth Studio project.
#[derive(Debug, Clone, PartialEq)]
pub struct EspProject {
    /// Format version.
    pub model_version: u32,
    /// Project name.
    pub name: String,
    /// Frames per second.
    pub frame_rate: f64,
    /// Render width, pixels.
    pub width: u32,
    /// Render height, pixels.
    pub height: u32,
    /// Duration in frames: the project renders `duration_frames + 1` images.
    pub duration_frames: u32,
    /// The camera.
    pub camera: CameraTracks,
}

/// The camera of one rendered frame, evaluated from the keyframes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EspFrame {
    /// Camera position; `height_m` is the altitude above sea level.
    pub position: Geodetic,
    /// The point looked at, when the target effect is on.
    pub poi: Option<Geodetic>,
    /// Pan, degrees, when stated.
    pub pan_deg: Option<f64>,
    /// Tilt, degrees, when stated.
    pub tilt_deg: Option<f64>,
    /// Vertical field of view, degrees, when stated.
    pub fov_deg: Option<f64>,
}

impl EspProject {
    /// Number of rendered images: `duration_frames + 1`.
    pub fn rendered_frames(&self) -> usize {
        self.duration_frames as usize + 1
    }

    /// Scene time (fraction of the duration) of rendered frame `i`.
    pub fn frame_time(&self, i: usize) -> f64 {
        if self.duration_frames == 0 {
            0.0
        } else {
            i as f64 / f64::from(self.duration_frames)
        }
    }

    /// The camera of rendered frame `i` (see [`Track::value_at`]).
    pub fn frame(&self, i: usize) -> EspFrame {
        let t = self.frame_time(i);
        let c = &self.camera;
        EspFrame {
            position: Geodetic {
                latitude_deg: c.latitude_deg.value_at(t),
                longitude_deg: c.longitude_deg.value_at(t),
                height_m: c.altitude_m.value_at(t),
            },
            poi: c.poi.as_ref().map(|p| Geodetic {
                latitude_deg: p.latitude_deg.value_at(t),
                longitude_deg: p.longitude_deg.value_at(t),
                height_m: p.altitude_m.value_at(t),
            }),
            pan_deg: c.pan_deg.as_ref().map(|tr| tr.value_at(t)),
            tilt_deg: c.tilt_deg.as_ref().map(|tr| tr.value_at(t)),
            fov_deg: c.fov_deg.as_ref().map(|tr| tr.value_at(t)),
        }
    }

    /// The project for a planned orbit: a keyframe at every rendered frame for the camera's
    /// longitude, latitude, altitude, pan and tilt (so no easing can bend the orbit between
    /// frames), the point of interest fixed at the island centre with influence 1, and the field
    /// of view constant.
    ///
    /// ```
    /// use atoll::io::esp::EspProject;
    /// use atoll::method::plan::{plan_orbit, PlanConfig, Site};
    /// let site = Site { name: "Liberty Island".into(), latitude_deg: 40.6892,
    ///                   longitude_deg: -74.0445, extent_m: 500.0 };
    /// let plan = plan_orbit(&site, &PlanConfig { frames: 12, ..PlanConfig::default() }).unwrap();
    /// let esp = EspProject::from_plan(&plan);
    /// assert_eq!(esp.rendered_frames(), 12);
    /// assert_eq!(esp.frame(3).position, plan.frames[3].position); // degrees, metres
    /// ```
    pub fn from_plan(plan: &OrbitPlan) -> EspProject {
        let n = plan.frames.len();
        let duration = u32::try_from(n.saturating_sub(1)).unwrap_or(u32::MAX);
        let time = |i: usize| {
            if duration == 0 {
                0.0
            } else {
                i as f64 / f64::from(duration)
            }
        };
        let track = |f: &dyn Fn(&crate::method::plan::PlannedFrame) -> f64| Track {
            value: plan.frames.first().map(f).unwrap_or(0.0),
            interpolation: Interpolation::Linear,
            keyframes: plan
                .frames
                .iter()
                .enumerate()
                .map(|(i, fr)| Keyframe {
                    time: time(i),
                    value: f(fr),
                })
                .collect(),
        };
        let pinned = |v: f64| Track {
            value: v,
            interpolation: Interpolation::Linear,
            keyframes: vec![Keyframe {
                time: 0.0,
                value: v,
            }],
        };
        EspProject {
            model_version: MODEL_VERSION,
            name: plan.site.name.clone(),
            frame_rate: plan.frame_rate,
            width: plan.width,
            height: plan.height,
            duration_frames: duration,
            camera: CameraTracks {
                longitude_deg: track(&|f| f.position.longitude_deg),
                latitude_deg: track(&|f| f.position.latitude_deg),
                altitude_m: track(&|f| f.position.height_m),
                poi: Some(PoiTracks {
                    longitude_deg: pinned(plan.target.longitude_deg),
                    latitude_deg: pinned(plan.target.latitude_deg),
                    altitude_m: pinned(plan.target.height_m),
                    influence: 1.0,
                }),
                pan_deg: Some(track(&|f| f.pan_deg)),
                tilt_deg: Some(track(&|f| f.tilt_deg)),
                fov_deg: Some(Track::constant(plan.fov_deg)),
            },
        }
    }
}

/// Why a `.esp` could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum EspError {
    /// The bytes are not JSON of a project's shape.
    #[error("not a Google Earth Studio project (.esp JSON): {0}")]
    Json(#[from] serde_json::Error),
    /// The file could not be written.
    #[error("cannot write the project: {0}")]
    Io(#[from] std::io::Error),
    /// A required attribute or field is absent.
    #[error("{path}: missing (save the project from Google Earth Studio with a camera animation)")]
    Missing {
        /// JSON path of the absent node.
        path: String,
    },
    /// A value lies outside its allowed range.
    #[error("{path}: {value} is outside [{min}, {max}]")]
    OutOfRange {
        /// JSON path of the value.
        path: String,
        /// The value found.
        value: f64,
        /// Smallest allowed.
        min: f64,
        /// Largest allowed.
        max: f64,
    },
    /// A value or structure that atoll cannot use.
    #[error("{path}: {reason}")]
    Invalid {
        /// JSON path of the node.
        path: String,
        /// What is wrong and what to do.
        reason: String,
    },
}

// ---------------------------------------------------------------------------------------------
// Writing.

fn linear() -> Option<RawTransition> {
    Some(RawTransition {
        x: 0.0,
        y: 0.0,
        influence: None,
        kind: "linear".into(),
    })
}

fn group(kind: &str, attributes: Vec<RawAttribute>) -> RawAttribute {
    RawAttribute {
        kind: kind.into(),
        value: None,
        keyframes: None,
        in_timeline: Some(true),
        attributes: Some(attributes),
    }
}

fn plain(kind: &str, value: RawValue) -> RawAttribute {
    RawAttribute {
        kind: kind.into(),
        value: Some(value),
        keyframes: None,
        in_timeline: None,
        attributes: None,
    }
}

/// A leaf for `track`; `explicit_range` writes min/max into the value as real files do for
/// altitudes.
fn leaf(kind: &str, track: &Track, range: ValueRange, explicit_range: bool) -> RawAttribute {
    let value = RawValue {
        max_value_range: explicit_range.then_some(range.max),
        min_value_range: explicit_range.then_some(range.min),
        relative: Some(range.normalise(track.value)),
        logarithmic: explicit_range.then_some(false),
    };
    let keyframes = track
        .keyframes
        .iter()
        .map(|k| RawKeyframe {
            time: k.time,
            value: range.normalise(k.value),
            transition_in: linear(),
            transition_out: linear(),
        })
        .collect();
    RawAttribute {
        kind: kind.into(),
        value: Some(value),
        keyframes: Some(keyframes),
        in_timeline: Some(true),
        attributes: None,
    }
}

fn relative(r: f64) -> RawValue {
    RawValue {
        relative: Some(r),
        ..RawValue::default()
    }
}

/// The raw JSON structure of `project`.
pub fn to_raw(project: &EspProject) -> RawProject {
    let c = &project.camera;
    let mut camera = vec![group(
        "cameraPositionGroup",
        vec![group(
            "position",
            vec![
                leaf("longitude", &c.longitude_deg, LONGITUDE_RANGE, false),
                leaf("latitude", &c.latitude_deg, LATITUDE_RANGE, false),
                leaf("altitude", &c.altitude_m, ALTITUDE_RANGE, true),
            ],
        )],
    )];
    if let Some(p) = &c.poi {
        camera.push(group(
            "cameraTargetEffect",
            vec![
                plain("enabled", relative(1.0)),
                group(
                    "poi",
                    vec![
                        leaf("longitudePOI", &p.longitude_deg, LONGITUDE_RANGE, false),
                        leaf("latitudePOI", &p.latitude_deg, LATITUDE_RANGE, false),
                        leaf("altitudePOI", &p.altitude_m, ALTITUDE_RANGE, true),
                    ],
                ),
                plain("influence", relative(p.influence)),
            ],
        ));
    }
    let mut rotation = Vec::new();
    if let Some(t) = &c.pan_deg {
        rotation.push(leaf("rotationX", t, PAN_RANGE, false));
    }
    if let Some(t) = &c.tilt_deg {
        rotation.push(leaf("rotationY", t, TILT_RANGE, false));
    }
    // Roll stays at Google Earth Studio's default (level); its range is not documented.
    rotation.push(plain("rotationZ", RawValue::default()));
    camera.push(group("cameraRotationGroup", rotation));
    let fov = match &c.fov_deg {
        Some(t) => leaf("fov", t, FOV_RANGE, true),
        None => plain("fov", RawValue::default()),
    };
    camera.push(RawAttribute {
        in_timeline: None,
        ..group(
            "cameraLensGroup",
            vec![
                fov,
                plain("exposure", RawValue::default()),
                plain("aperture", RawValue::default()),
                plain("minFocusLength", RawValue::default()),
            ],
        )
    });
    let duration = f64::from(project.duration_frames);
    RawProject {
        model_version: project.model_version,
        settings: RawSettings {
            name: project.name.clone(),
            frame_rate: project.frame_rate,
            dimensions: RawDimensions {
                width: project.width,
                height: project.height,
            },
            duration,
            time_format: Some("frames".into()),
        },
        scenes: vec![RawScene {
            animation_model: Some(serde_json::json!({
                "roving": false, "logarithmic": false, "groupedPosition": true
            })),
            duration,
            attributes: vec![group("cameraGroup", camera), environment()],
            camera_export: Some(serde_json::json!({"logarithmic": false, "modelVersion": 2})),
        }],
        playback_manager: Some(RawPlayback {
            range: RawRange {
                start: 0.0,
                end: duration,
            },
        }),
    }
}

/// The environment group as real projects carry it, with defaults (sun and clouds off). The
/// world time window is fixed (2024-06-21 12:00 UTC ± 1 day) so that output is reproducible.
fn environment() -> RawAttribute {
    let noon_ms = 1_718_971_200_000.0;
    let day_ms = 86_400_000.0;
    let window = RawValue {
        max_value_range: Some(noon_ms + day_ms),
        min_value_range: Some(noon_ms - day_ms),
        relative: Some(0.5),
        logarithmic: None,
    };
    let empty = |k: &str| plain(k, RawValue::default());
    let bare = |k: &str, a: Vec<RawAttribute>| RawAttribute {
        in_timeline: None,
        ..group(k, a)
    };
    bare(
        "environmentGroup",
        vec![
            bare(
                "sunGroup",
                vec![empty("sunVisibility"), plain("worldTime", window)],
            ),
            bare(
                "cloudGroup",
                vec![
                    empty("cloudVisibility"),
                    empty("cloudopacity"),
                    empty("cloudheight"),
                    plain("clouddate", window),
                ],
            ),
            bare("starsPlanetsGroup", vec![empty("starsEnabled")]),
            bare(
                "seawaterGroup",
                vec![empty("seawater"), plain("influence", relative(1.0))],
            ),
            empty("buildingsEnabled"),
        ],
    )
}

/// Writes `project` as `.esp` JSON (pretty-printed).
///
/// ```
/// use atoll::io::esp::{read_esp, write_esp, EspProject};
/// use atoll::method::plan::{plan_orbit, PlanConfig, Site};
/// let site = Site { name: "Liberty Island".into(), latitude_deg: 40.6892,
///                   longitude_deg: -74.0445, extent_m: 500.0 };
/// let plan = plan_orbit(&site, &PlanConfig { frames: 6, ..PlanConfig::default() }).unwrap();
/// let mut bytes = Vec::new();
/// write_esp(&mut bytes, &EspProject::from_plan(&plan)).unwrap();
/// let back = read_esp(bytes.as_slice()).unwrap();
/// assert!((back.frame(2).position.height_m - plan.altitude_m).abs() < 1e-6); // metres
/// ```
pub fn write_esp<W: Write>(mut w: W, project: &EspProject) -> Result<(), EspError> {
    serde_json::to_writer_pretty(&mut w, &to_raw(project))?;
    w.write_all(b"\n")?;
    Ok(())
}

#[cfg(test)]
mod tests;
