//! What a user checks before a long run: the figures of an orbit (frames, frame rate, render
//! size, duration, orbit centre, radius and altitude, point of interest, field of view) and, for
//! a whole scene, whether its parts agree (frame counts, image sizes, field of view).
//!
//! Pure computation on typed values: `pipeline::inspect` reads the files and fills
//! [`OrbitInput`] and [`SceneParts`]; the command line prints the [`Inspection`]. Angles in
//! degrees, lengths in metres, positions WGS 84.

use crate::method::camera::Intrinsics;
use crate::method::consistency::{
    aspect_matches, check_fov, intrinsics_fov_vertical_deg, ConsistencyConfig,
};
use crate::method::geodesy::{mean_position, Geodetic, LocalFrame};
use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

/// The cameras of an orbit, as a project or a tracking export states them.
#[derive(Debug, Clone, PartialEq)]
pub struct OrbitInput {
    /// Camera position of each rendered frame (height: altitude, metres).
    pub positions: Vec<Geodetic>,
    /// Viewing direction of each frame in ECEF (unit vectors), when known.
    pub view_dirs_ecef: Option<Vec<Vector3<f64>>>,
    /// The point of interest the project states, if any.
    pub point_of_interest: Option<Geodetic>,
    /// Vertical field of view of each frame, degrees (empty: not stated).
    pub fov_vertical_deg: Vec<f64>,
    /// Frames per second.
    pub frame_rate: f64,
    /// Render width and height, pixels.
    pub size: (u32, u32),
}

/// Smallest, mean and largest of a figure.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Span {
    /// Smallest.
    pub min: f64,
    /// Mean.
    pub mean: f64,
    /// Largest.
    pub max: f64,
}

impl Span {
    fn of(values: impl IntoIterator<Item = f64>) -> Option<Span> {
        let (mut min, mut max, mut sum, mut n) = (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0usize);
        for v in values {
            min = min.min(v);
            max = max.max(v);
            sum += v;
            n += 1;
        }
        (n > 0).then(|| Span {
            min,
            mean: sum / n as f64,
            max,
        })
    }
}

/// Where the point of interest comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PoiSource {
    /// The project's camera target (`cameraTargetEffect`), first frame.
    Project,
    /// The point nearest every camera's line of sight (least squares).
    LinesOfSight,
}

/// The figures of an orbit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OrbitSummary {
    /// Rendered frames.
    pub frames: usize,
    /// Frames per second.
    pub frame_rate: f64,
    /// Render width, pixels.
    pub width: u32,
    /// Render height, pixels.
    pub height: u32,
    /// Duration, seconds: (frames − 1) / frame rate, as Google Earth Studio counts it.
    pub duration_s: f64,
    /// Orbit centre: the mean camera position (circular mean of the longitudes), height 0.
    pub centre: Geodetic,
    /// Horizontal distance of the cameras from the centre, metres.
    pub radius_m: Span,
    /// Camera altitude, metres.
    pub altitude_m: Span,
    /// The point the cameras look at, when known.
    pub point_of_interest: Option<Geodetic>,
    /// Where `point_of_interest` comes from.
    pub point_of_interest_source: Option<PoiSource>,
    /// Vertical field of view, degrees, when stated.
    pub fov_vertical_deg: Option<Span>,
}

/// The figures of an orbit.
///
/// ```
/// use atoll::method::geodesy::Geodetic;
/// use atoll::inspect::{summarize_orbit, OrbitInput};
/// // Four cameras 1 km north, east, south and west of a point, 600 m up.
/// let (lat, lon) = (40.0_f64, -74.0_f64);
/// let d_lat = 1000.0 / 111_000.0;
/// let d_lon = d_lat / lat.to_radians().cos();
/// let positions = [(d_lat, 0.0), (0.0, d_lon), (-d_lat, 0.0), (0.0, -d_lon)]
///     .map(|(a, o)| Geodetic { latitude_deg: lat + a, longitude_deg: lon + o, height_m: 600.0 })
///     .to_vec();
/// let s = summarize_orbit(&OrbitInput { positions, view_dirs_ecef: None, point_of_interest: None,
///     fov_vertical_deg: vec![35.0; 4], frame_rate: 30.0, size: (1920, 1080) });
/// assert_eq!(s.frames, 4);
/// assert!((s.duration_s - 0.1).abs() < 1e-12); // seconds
/// assert!((s.radius_m.mean - 1000.0).abs() < 15.0, "{}", s.radius_m.mean); // metres
/// assert!((s.centre.latitude_deg - lat).abs() < 1e-6);
/// ```
pub fn summarize_orbit(input: &OrbitInput) -> OrbitSummary {
    let n = input.positions.len();
    let centre = mean_position(input.positions.iter());
    let frame = LocalFrame::new(centre);
    let radius_m = Span::of(input.positions.iter().map(|p| {
        let v = frame.geodetic_to_enu(&Geodetic {
            height_m: 0.0,
            ..*p
        });
        v.x.hypot(v.y)
    }));
    let zero = Span {
        min: 0.0,
        mean: 0.0,
        max: 0.0,
    };
    let (poi, source) = match (input.point_of_interest, &input.view_dirs_ecef) {
        (Some(p), _) => (Some(p), Some(PoiSource::Project)),
        (None, Some(dirs)) => match lines_of_sight_point(&input.positions, dirs, &frame) {
            Some(p) => (Some(p), Some(PoiSource::LinesOfSight)),
            None => (None, None),
        },
        (None, None) => (None, None),
    };
    OrbitSummary {
        frames: n,
        frame_rate: input.frame_rate,
        width: input.size.0,
        height: input.size.1,
        duration_s: n.saturating_sub(1) as f64 / input.frame_rate,
        centre,
        radius_m: radius_m.unwrap_or(zero),
        altitude_m: Span::of(input.positions.iter().map(|p| p.height_m)).unwrap_or(zero),
        point_of_interest: poi,
        point_of_interest_source: source,
        fov_vertical_deg: Span::of(input.fov_vertical_deg.iter().copied()),
    }
}

/// The point nearest every line of sight (least squares), when the lines are not all parallel.
fn lines_of_sight_point(
    positions: &[Geodetic],
    dirs_ecef: &[Vector3<f64>],
    frame: &LocalFrame,
) -> Option<Geodetic> {
    let to_enu = frame.ecef_to_enu_rotation();
    let (mut a, mut b) = (Matrix3::zeros(), Vector3::zeros());
    for (p, d) in positions.iter().zip(dirs_ecef) {
        let d = (to_enu * d).try_normalize(1e-12)?;
        let c = frame.geodetic_to_enu(p);
        let m = Matrix3::identity() - d * d.transpose();
        a += m;
        b += m * c;
    }
    // Parallel lines (a nadir-only path) leave one direction undetermined.
    let eig = a.symmetric_eigen();
    let smallest = eig
        .eigenvalues
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    if positions.len() < 2 || smallest < 1e-3 * positions.len() as f64 {
        return None;
    }
    Some(frame.enu_to_geodetic(&(a.try_inverse()? * b)))
}

/// The figures of a Pi-Long reconstruction.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReconstructionSummary {
    /// Camera poses (frames).
    pub poses: usize,
    /// Points of the merged cloud.
    pub points: usize,
    /// The model's input size (2·cx × 2·cy of the first intrinsics line), pixels.
    pub input_size: Option<(f64, f64)>,
    /// Vertical field of view of the intrinsics, degrees.
    pub fov_vertical_deg: Option<Span>,
}

/// The figures of a reconstruction from its poses, cloud size and intrinsics.
pub fn summarize_reconstruction(
    poses: usize,
    points: usize,
    intrinsics: Option<&[[f64; 4]]>,
) -> ReconstructionSummary {
    ReconstructionSummary {
        poses,
        points,
        input_size: intrinsics
            .and_then(|k| k.first())
            .map(|k| (2.0 * k[2], 2.0 * k[3])),
        fov_vertical_deg: intrinsics
            .and_then(|k| Span::of(k.iter().map(intrinsics_fov_vertical_deg))),
    }
}

/// The figures of a mask folder.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MasksSummary {
    /// Mask files.
    pub count: usize,
    /// Each distinct size, pixels, with how many masks have it (first the first mask's).
    pub sizes: Vec<((u32, u32), usize)>,
    /// What the files hold (images, instance ids, COCO run-length JSON).
    pub kind: Option<crate::io::masks::MaskKind>,
    /// Frames whose mask marks no island pixel (0-based).
    pub blank_frames: Vec<usize>,
    /// Frames whose mask marks every pixel island.
    pub full_frames: Vec<usize>,
    /// The polarity gate's verdict: `None` when the masks look right (island where the orbit
    /// looks, sea along the border), else the refusal `atoll run` would give.
    pub polarity: Option<String>,
}

/// One agreement check of a scene.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Check {
    /// What is compared.
    pub name: &'static str,
    /// Whether the parts agree.
    pub ok: bool,
    /// The figures, and what to do when they disagree.
    pub detail: String,
}

/// What a scene's parts state, for [`scene_checks`].
#[derive(Debug, Clone, PartialEq)]
pub struct SceneParts<'a> {
    /// The tracking export's intrinsics of each frame, at the render size.
    pub tracking: &'a [Intrinsics],
    /// Camera poses of the reconstruction.
    pub poses: usize,
    /// The reconstruction's intrinsics, when it has them.
    pub intrinsics: Option<&'a [[f64; 4]]>,
    /// The masks.
    pub masks: &'a MasksSummary,
    /// How the tracking fits the project (`.esp`) beside it, when there is one.
    pub project: Option<&'a crate::method::consistency::project::ProjectMatch>,
}

/// Whether a scene's parts agree: frame counts, mask sizes against the render, and the field of
/// view (the checks `atoll run` makes, with the same thresholds).
///
/// ```
/// use atoll::method::camera::Intrinsics;
/// use atoll::method::consistency::ConsistencyConfig;
/// use atoll::inspect::{scene_checks, MasksSummary, SceneParts};
/// let tracking = vec![Intrinsics::from_vertical_fov(40.0, 1920, 1080); 3];
/// let masks = MasksSummary { count: 2, sizes: vec![((960, 540), 2)], kind: None,
///     blank_frames: vec![], full_frames: vec![], polarity: None };
/// let k = vec![[384.6, 384.6, 252.0, 140.0]; 3]; // pixels at 504×280
/// let parts = SceneParts { tracking: &tracking, poses: 3, intrinsics: Some(&k), masks: &masks,
///     project: None };
/// let checks = scene_checks(&parts, &ConsistencyConfig::default());
/// let failed: Vec<_> = checks.iter().filter(|c| !c.ok).map(|c| c.name).collect();
/// assert_eq!(failed, ["frame counts"]);
/// ```
pub fn scene_checks(parts: &SceneParts<'_>, config: &ConsistencyConfig) -> Vec<Check> {
    let frames = parts.tracking.len();
    let mut checks = vec![Check {
        name: "frame counts",
        ok: frames == parts.poses && frames == parts.masks.count,
        detail: format!(
            "{frames} tracked frames, {} reconstruction poses, {} masks{}",
            parts.poses,
            parts.masks.count,
            if frames == parts.poses && frames == parts.masks.count {
                String::new()
            } else {
                "; every part must hold one entry per rendered frame, in the same order".into()
            }
        ),
    }];
    if let Some(first) = parts.tracking.first() {
        let render = (first.width, first.height);
        let wrong: Vec<String> = parts
            .masks
            .sizes
            .iter()
            .filter(|(size, _)| !aspect_matches(*size, render))
            .map(|((w, h), n)| format!("{n} at {w}×{h}"))
            .collect();
        let sizes: Vec<String> = parts
            .masks
            .sizes
            .iter()
            .map(|((w, h), n)| format!("{n} at {w}×{h}"))
            .collect();
        checks.push(Check {
            name: "mask sizes",
            ok: wrong.is_empty() && parts.masks.sizes.len() <= 1,
            detail: format!(
                "render {}×{}, masks: {}{}",
                render.0,
                render.1,
                if sizes.is_empty() {
                    "none".into()
                } else {
                    sizes.join(", ")
                },
                if wrong.is_empty() && parts.masks.sizes.len() <= 1 {
                    String::new()
                } else {
                    "; masks must be the render's frames (scaled is fine), all of one size".into()
                }
            ),
        });
    }
    if let Some(p) = parts.project {
        checks.push(Check {
            name: "tracking against project",
            ok: p.fits(),
            detail: if p.fits() {
                format!(
                    "frame for frame {:.2} m apart over {} frames (tolerance {:.2} m)",
                    p.median_distance_m, p.frames_compared, p.tolerance_m
                )
            } else if p.shifted() {
                format!(
                    "tracking frame i is the project's frame i{:+} ({:.2} m apart there, {:.1} m \
                     frame for frame): the tracking is shifted; export it again from the first \
                     frame",
                    p.best_shift_frames, p.best_shift_distance_m, p.median_distance_m
                )
            } else {
                format!(
                    "the cameras lie a median {:.1} m from the project's (tolerance {:.1} m): \
                     the project was edited after the render, or is another one",
                    p.median_distance_m, p.tolerance_m
                )
            },
        });
    }
    if !parts.masks.blank_frames.is_empty() || parts.masks.polarity.is_some() {
        let m = parts.masks;
        checks.push(Check {
            name: "mask content",
            ok: m.polarity.is_none() && m.blank_frames.len() < m.count.max(1),
            detail: m.polarity.clone().unwrap_or_else(|| {
                format!(
                    "{} of {} masks mark no island (frames {}); they are left out of the vote",
                    m.blank_frames.len(),
                    m.count,
                    list_frames(&m.blank_frames)
                )
            }),
        });
    }
    if let Some(k) = parts.intrinsics {
        let mut failure = None;
        let mut largest = 0.0f64;
        for (i, (t, k)) in parts.tracking.iter().zip(k).enumerate() {
            match check_fov(i, t, k, config.max_fov_mismatch) {
                Ok([a, b]) => largest = largest.max((a - b).abs()),
                Err(e) => {
                    failure = Some(e.to_string());
                    break;
                }
            }
        }
        checks.push(Check {
            name: "field of view",
            ok: failure.is_none(),
            detail: failure.unwrap_or_else(|| {
                format!("tracking and intrinsics agree (largest difference {largest:.2}°)")
            }),
        });
    }
    checks
}

/// Up to eight frame numbers, then how many more.
fn list_frames(frames: &[usize]) -> String {
    let shown: Vec<String> = frames.iter().take(8).map(usize::to_string).collect();
    match frames.len() {
        n if n > 8 => format!("{}, and {} more", shown.join(", "), n - 8),
        _ => shown.join(", "),
    }
}

/// What was inspected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum InspectedKind {
    /// A Google Earth Studio project (`.esp`).
    Project,
    /// A Google Earth Studio 3D camera tracking export (`.json`).
    Tracking,
    /// A Pi-Long reconstruction folder.
    Reconstruction,
    /// A scene folder: `footage/tracking.json`, `reconstruction/`, `masks/`.
    Scene,
}

/// A project's own figures besides its orbit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProjectInfo {
    /// Project name.
    pub name: String,
    /// `modelVersion`.
    pub model_version: u32,
    /// Whether the camera altitude is stored on Google Earth Studio's logarithmic scale.
    pub logarithmic_altitude: bool,
}

/// Everything `atoll inspect` reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Inspection {
    /// The path inspected, as given.
    pub path: String,
    /// What it is.
    pub kind: InspectedKind,
    /// The project's figures (a `.esp`).
    pub project: Option<ProjectInfo>,
    /// The orbit: of the project, or of the tracking export.
    pub orbit: Option<OrbitSummary>,
    /// The reconstruction.
    pub reconstruction: Option<ReconstructionSummary>,
    /// The masks.
    pub masks: Option<MasksSummary>,
    /// Whether a scene's parts agree.
    pub checks: Vec<Check>,
    /// Figures worth a second look (an unseen format version, an altitude beyond 100 km…).
    pub warnings: Vec<String>,
}

impl Inspection {
    /// Whether every check passed.
    pub fn agrees(&self) -> bool {
        self.checks.iter().all(|c| c.ok)
    }
}

/// Warnings about an orbit's figures.
pub fn orbit_warnings(orbit: &OrbitSummary) -> Vec<String> {
    let mut out = Vec::new();
    if orbit.altitude_m.max > 100_000.0 {
        out.push(format!(
            "the camera climbs to {:.0} km: an orbit for measuring an island flies at hundreds of \
             metres (a logarithmic altitude read as linear gives such heights)",
            orbit.altitude_m.max / 1e3
        ));
    }
    if orbit.frames < 2 {
        out.push("a single frame is no orbit: render at least 2 frames".into());
    }
    if orbit.point_of_interest.is_none() {
        out.push("no point of interest: the cameras may not look at the island".into());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::geodesy::Geodetic;

    #[test]
    fn lines_of_sight_meet_at_the_orbit_centre() {
        let target = Geodetic {
            latitude_deg: -41.26,
            longitude_deg: 174.87,
            height_m: 0.0,
        };
        let frame = LocalFrame::new(target);
        let n = 12;
        let (mut positions, mut dirs) = (Vec::new(), Vec::new());
        for i in 0..n {
            let a = i as f64 / n as f64 * std::f64::consts::TAU;
            let c = Vector3::new(800.0 * a.cos(), 800.0 * a.sin(), 500.0);
            positions.push(frame.enu_to_geodetic(&c));
            let d_enu = (-c).normalize();
            dirs.push(frame.ecef_to_enu_rotation().transpose() * d_enu);
        }
        let s = summarize_orbit(&OrbitInput {
            positions,
            view_dirs_ecef: Some(dirs),
            point_of_interest: None,
            fov_vertical_deg: Vec::new(),
            frame_rate: 30.0,
            size: (1920, 1080),
        });
        let poi = s.point_of_interest.unwrap();
        assert_eq!(s.point_of_interest_source, Some(PoiSource::LinesOfSight));
        let off = frame.geodetic_to_enu(&poi);
        assert!(off.norm() < 0.01, "{off:?}");
        assert!((s.radius_m.mean - 800.0).abs() < 0.5, "{:?}", s.radius_m);
        assert!(
            (s.altitude_m.mean - 500.0).abs() < 0.5,
            "{:?}",
            s.altitude_m
        );
        assert!(s.fov_vertical_deg.is_none());
        assert!(orbit_warnings(&s).is_empty());
    }
}
