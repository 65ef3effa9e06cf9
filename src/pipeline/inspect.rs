//! `atoll inspect` as one library call: find what a path holds (a Google Earth Studio project or
//! tracking export, a Pi-Long folder, a whole scene folder), read it with the `io` readers and
//! summarise it with [`crate::inspect`].

use crate::inspect::{
    orbit_warnings, scene_checks, summarize_orbit, summarize_reconstruction, InspectedKind,
    Inspection, MasksSummary, OrbitInput, PoiSource, ProjectInfo, SceneParts, Span,
};
use crate::io::esp::{read_esp_file, EspProject, Interpolation, MODEL_VERSION};
use crate::io::ges::{read_tracking_file, Tracking};
use crate::io::masks::{MaskFiles, MaskKind};
use crate::io::pilong::{read_reconstruction_dir, Reconstruction, POSES_FILE};
use crate::io::InputError;
use crate::method::camera::{orbit_centre, Camera};
use crate::method::consistency::polarity::{check_polarity, mask_shape};
use crate::method::consistency::ConsistencyConfig;
use crate::method::geodesy::Geodetic;
use crate::method::geodesy::LocalFrame;
use crate::method::measure::{enu_cameras, mean_origin, MaskSource, TrackedCamera};
use std::path::{Path, PathBuf};

/// The tracking export inside a scene folder.
pub const SCENE_TRACKING: &str = "footage/tracking.json";
/// The reconstruction folder inside a scene folder.
pub const SCENE_RECONSTRUCTION: &str = "reconstruction";
/// The mask folder inside a scene folder.
pub const SCENE_MASKS: &str = "masks";
/// The oldest project format version seen in real files.
pub const OLDEST_MODEL_VERSION: u32 = 16;

/// Why a path could not be inspected.
#[derive(Debug, thiserror::Error)]
pub enum InspectError {
    /// Nothing exists at the path.
    #[error("{}: no such file or folder", path.display())]
    Missing {
        /// The path given.
        path: PathBuf,
    },
    /// The path holds nothing `atoll inspect` knows.
    #[error(
        "{}: not a Google Earth Studio project (.esp), tracking export (.json), Pi-Long folder \
         ({POSES_FILE}) or scene folder ({SCENE_TRACKING}, {SCENE_RECONSTRUCTION}/, \
         {SCENE_MASKS}/); give one of those",
        path.display()
    )]
    Unknown {
        /// The path given.
        path: PathBuf,
    },
    /// A part could not be read (the error names the file).
    #[error(transparent)]
    Input(#[from] InputError),
}

/// Inspects `path` (see the module doc); `config` gives the thresholds of the scene checks.
///
/// ```
/// use atoll::method::consistency::ConsistencyConfig;
/// use atoll::inspect::InspectedKind;
/// use atoll::pipeline::inspect::inspect_path;
/// let found = inspect_path("samples/liberty".as_ref(), &ConsistencyConfig::default()).unwrap();
/// assert_eq!(found.kind, InspectedKind::Scene);
/// assert!(found.agrees(), "{:?}", found.checks);
/// let orbit = found.orbit.unwrap();
/// assert!(orbit.radius_m.mean > 100.0); // metres
/// ```
pub fn inspect_path(path: &Path, config: &ConsistencyConfig) -> Result<Inspection, InspectError> {
    let shown = path.display().to_string();
    let empty = |kind| Inspection {
        path: shown.clone(),
        kind,
        project: None,
        orbit: None,
        reconstruction: None,
        masks: None,
        checks: Vec::new(),
        warnings: Vec::new(),
    };
    if !path.exists() {
        return Err(InspectError::Missing {
            path: path.to_path_buf(),
        });
    }
    if path.is_file() {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        return match ext.as_deref() {
            Some("esp") => Ok(project_inspection(
                &read_esp_file(path)?,
                empty(InspectedKind::Project),
            )),
            Some("json") => {
                let tracking = read_tracking_file(path)?;
                let mut found = empty(InspectedKind::Tracking);
                let orbit = summarize_orbit(&tracking_input(&tracking));
                found.warnings = orbit_warnings(&orbit);
                found.orbit = Some(orbit);
                Ok(found)
            }
            _ => Err(InspectError::Unknown {
                path: path.to_path_buf(),
            }),
        };
    }
    if path.join(POSES_FILE).is_file() {
        let rec = read_reconstruction_dir(path)?;
        let mut found = empty(InspectedKind::Reconstruction);
        found.reconstruction = Some(reconstruction_summary(&rec));
        return Ok(found);
    }
    let parts = [SCENE_TRACKING, SCENE_RECONSTRUCTION, SCENE_MASKS].map(|p| path.join(p));
    if !parts.iter().any(|p| p.exists()) {
        return Err(InspectError::Unknown {
            path: path.to_path_buf(),
        });
    }
    let tracking = read_tracking_file(&parts[0])?;
    let rec = read_reconstruction_dir(&parts[1])?;
    let intrinsics: Vec<_> = (0..tracking.frames.len())
        .map(|i| tracking.intrinsics(i))
        .collect();
    let tracked: Vec<TrackedCamera> = tracking
        .frames
        .iter()
        .zip(&intrinsics)
        .map(|(f, k)| TrackedCamera {
            position: f.coordinate,
            rotation_ecef: f.camera_to_ecef(),
            intrinsics: *k,
        })
        .collect();
    let cameras = enu_cameras(&tracked, &LocalFrame::new(mean_origin(&tracked)));
    let masks = masks_summary(&parts[2], &cameras, config)?;
    let project =
        crate::pipeline::scene::match_tracking_project(&parts[0], &tracking, &config.project);
    let mut found = empty(InspectedKind::Scene);
    found.checks = scene_checks(
        &SceneParts {
            tracking: &intrinsics,
            poses: rec.poses.len(),
            intrinsics: rec.intrinsics.as_deref(),
            masks: &masks,
            project: project.as_ref().map(|(_, p)| p),
        },
        config,
    );
    let orbit = summarize_orbit(&tracking_input(&tracking));
    found.warnings = orbit_warnings(&orbit);
    found.orbit = Some(orbit);
    found.reconstruction = Some(reconstruction_summary(&rec));
    found.masks = Some(masks);
    Ok(found)
}

fn project_inspection(project: &EspProject, mut found: Inspection) -> Inspection {
    let n = project.rendered_frames();
    let frames: Vec<_> = (0..n).map(|i| project.frame(i)).collect();
    let orbit = summarize_orbit(&OrbitInput {
        positions: frames.iter().map(|f| f.position).collect(),
        view_dirs_ecef: None,
        point_of_interest: frames.first().and_then(|f| f.poi),
        fov_vertical_deg: frames.iter().filter_map(|f| f.fov_deg).collect(),
        frame_rate: project.frame_rate,
        size: (project.width, project.height),
    });
    found.warnings = orbit_warnings(&orbit);
    if !(OLDEST_MODEL_VERSION..=MODEL_VERSION).contains(&project.model_version) {
        found.warnings.push(format!(
            "modelVersion {} is outside the {OLDEST_MODEL_VERSION} to {MODEL_VERSION} seen in \
             real projects: check the figures against Google Earth Studio",
            project.model_version
        ));
    }
    found.project = Some(ProjectInfo {
        name: project.name.clone(),
        model_version: project.model_version,
        logarithmic_altitude: matches!(
            project.camera.altitude_m.interpolation,
            Interpolation::Power { .. }
        ),
    });
    found.orbit = Some(orbit);
    found
}

fn tracking_input(tracking: &Tracking) -> OrbitInput {
    OrbitInput {
        positions: tracking.frames.iter().map(|f| f.coordinate).collect(),
        view_dirs_ecef: Some(
            tracking
                .frames
                .iter()
                .map(|f| f.camera_to_ecef().column(2).into_owned())
                .collect(),
        ),
        point_of_interest: None,
        fov_vertical_deg: tracking.frames.iter().map(|f| f.fov_vertical_deg).collect(),
        frame_rate: tracking.frame_rate,
        size: (tracking.width, tracking.height),
    }
}

fn reconstruction_summary(rec: &Reconstruction) -> crate::inspect::ReconstructionSummary {
    summarize_reconstruction(rec.poses.len(), rec.cloud.len(), rec.intrinsics.as_deref())
}

/// The masks of `dir`: count, sizes and kind, and, decoded one at a time, the blank and full
/// frames and the polarity gate's verdict (with `cameras`, the tracked cameras in ENU metres).
fn masks_summary(
    dir: &Path,
    cameras: &[Camera],
    config: &ConsistencyConfig,
) -> Result<MasksSummary, InputError> {
    let files = MaskFiles::from_dir(dir)?;
    let poi = orbit_centre(cameras, 0.0).map(|[x, y]| nalgebra::Vector3::new(x, y, 0.0));
    let mut sizes: Vec<((u32, u32), usize)> = Vec::new();
    let (mut blank_frames, mut full_frames, mut shapes) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..files.len() {
        let camera = cameras.get(i);
        let prompt = camera.zip(poi).and_then(|(c, p)| {
            c.project(&p, 0.0).map(|(u, v, _)| {
                [
                    (f64::from(u) + 0.5) / f64::from(c.intrinsics.width.max(1)),
                    (f64::from(v) + 0.5) / f64::from(c.intrinsics.height.max(1)),
                ]
            })
        });
        let mask = files.mask_at(i, prompt).map_err(|e| {
            let path = files.paths().get(i).map_or(dir, PathBuf::as_path);
            InputError::new(path, std::io::Error::other(e.to_string()))
        })?;
        let size = (mask.width(), mask.height());
        match sizes.iter_mut().find(|(s, _)| *s == size) {
            Some((_, n)) => *n += 1,
            None => sizes.push((size, 1)),
        }
        let island = mask.bits().iter().filter(|b| **b).count();
        if island == 0 {
            blank_frames.push(i);
        } else if island == mask.bits().len() {
            full_frames.push(i);
        }
        shapes.push(Some(mask_shape(&mask, camera, poi)));
    }
    let polarity = check_polarity(&shapes, &config.polarity)
        .err()
        .map(|e| e.to_string());
    Ok(MasksSummary {
        count: files.len(),
        sizes,
        kind: Some(files.kind()),
        blank_frames,
        full_frames,
        polarity,
    })
}

fn position(p: &Geodetic) -> String {
    let ns = if p.latitude_deg < 0.0 { 'S' } else { 'N' };
    let ew = if p.longitude_deg < 0.0 { 'W' } else { 'E' };
    format!(
        "{:.6} {ns}, {:.6} {ew}",
        p.latitude_deg.abs(),
        p.longitude_deg.abs()
    )
}

fn span(s: &Span, unit: &str, digits: usize) -> String {
    if (s.max - s.min).abs() < 0.5 * 10f64.powi(-(digits as i32)) {
        format!("{:.digits$}{unit}", s.mean)
    } else {
        format!(
            "{:.digits$}{unit} (from {:.digits$} to {:.digits$}{unit})",
            s.mean, s.min, s.max
        )
    }
}

/// The inspection as text, one figure a line (positions in WGS 84 degrees, lengths in metres),
/// as `atoll inspect` prints it.
pub fn inspection_text(found: &Inspection) -> String {
    let kind = match found.kind {
        InspectedKind::Project => "Google Earth Studio project",
        InspectedKind::Tracking => "Google Earth Studio tracking export",
        InspectedKind::Reconstruction => "Pi-Long reconstruction",
        InspectedKind::Scene => "scene folder",
    };
    let mut out = format!("{}: {kind}\n", found.path);
    if let Some(p) = &found.project {
        out += &format!(
            "  project:          {:?}, modelVersion {}, {} altitude\n",
            p.name,
            p.model_version,
            if p.logarithmic_altitude {
                "logarithmic"
            } else {
                "linear"
            }
        );
    }
    if let Some(o) = &found.orbit {
        out += &format!(
            "  frames:           {} at {} fps ({:.2} s), render {}×{}\n",
            o.frames, o.frame_rate, o.duration_s, o.width, o.height
        );
        out += &format!("  orbit centre:     {}\n", position(&o.centre));
        out += &format!("  orbit radius:     {}\n", span(&o.radius_m, " m", 1));
        out += &format!("  camera altitude:  {}\n", span(&o.altitude_m, " m", 1));
        match (&o.point_of_interest, o.point_of_interest_source) {
            (Some(p), source) => {
                let from = match source {
                    Some(PoiSource::LinesOfSight) => "where the lines of sight meet",
                    _ => "the project's camera target",
                };
                out += &format!(
                    "  point of interest: {}, {:.1} m ({from})\n",
                    position(p),
                    p.height_m
                );
            }
            (None, _) => out += "  point of interest: none\n",
        }
        match &o.fov_vertical_deg {
            Some(f) => out += &format!("  field of view:    {} vertical\n", span(f, "°", 2)),
            None => out += "  field of view:    not stated (Google Earth Studio's default)\n",
        }
    }
    if let Some(r) = &found.reconstruction {
        out += &format!("  reconstruction:   {} poses, {} points", r.poses, r.points);
        if let Some((w, h)) = r.input_size {
            out += &format!(", model input {w:.0}×{h:.0}");
        }
        if let Some(f) = &r.fov_vertical_deg {
            out += &format!(", field of view {} vertical", span(f, "°", 2));
        }
        out += "\n";
    }
    if let Some(m) = &found.masks {
        let sizes: Vec<String> = m
            .sizes
            .iter()
            .map(|((w, h), n)| format!("{n} at {w}×{h}"))
            .collect();
        let kind = match m.kind {
            Some(MaskKind::Images) | None => "images",
            Some(MaskKind::InstanceIds) => "instance-id images",
            Some(MaskKind::CocoPerFrame) => "COCO run-length JSON, one per frame",
            Some(MaskKind::CocoAll) => "COCO run-length JSON, one for all frames",
        };
        out += &format!(
            "  masks:            {} {kind} ({}); {} blank, {} full; polarity {}\n",
            m.count,
            sizes.join(", "),
            m.blank_frames.len(),
            m.full_frames.len(),
            if m.polarity.is_some() {
                "inverted"
            } else {
                "island where the orbit looks"
            }
        );
        out += "  mask agreement:   measured through the cloud by atoll run (report.json \
                consistency.masks)\n";
    }
    if !found.checks.is_empty() {
        out += "  checks:\n";
        for c in &found.checks {
            let mark = if c.ok { "ok  " } else { "FAIL" };
            out += &format!("    {mark} {}: {}\n", c.name, c.detail);
        }
    }
    for w in &found.warnings {
        out += &format!("  warning: {w}\n");
    }
    out
}

#[cfg(test)]
mod text_tests {
    use super::*;

    #[test]
    fn the_sample_scene_as_text() {
        let found =
            inspect_path(Path::new("samples/liberty"), &ConsistencyConfig::default()).unwrap();
        let text = inspection_text(&found);
        assert!(
            text.starts_with(&format!("{}: scene folder\n", found.path)),
            "{text}"
        );
        assert!(text.contains("\n  orbit centre:     40.6"), "{text}");
        assert!(text.contains("\n  checks:\n    ok   "), "{text}");
    }

    #[test]
    fn spans_and_positions() {
        let same = Span {
            min: 2.0,
            mean: 2.0,
            max: 2.0,
        };
        assert_eq!(span(&same, " m", 1), "2.0 m");
        let wide = Span {
            min: 1.0,
            mean: 2.0,
            max: 3.0,
        };
        assert_eq!(span(&wide, " m", 1), "2.0 m (from 1.0 to 3.0 m)");
        let p = Geodetic {
            latitude_deg: -41.5,
            longitude_deg: 174.25,
            height_m: 0.0,
        };
        assert_eq!(position(&p), "41.500000 S, 174.250000 E");
    }
}
