//! A scene read from its files in one step ([`LoadedScene::read`]): the tracking export and its
//! check against the project beside it, the reconstruction, the masks and their aspect, the
//! tracked cameras, the inputs' sizes and the inference records. What `measure_scene` needs
//! from `io` comes from here, before anything is measured.

use super::{scene, RunConfig, RunError, ScenePaths};
use crate::io::ges;
use crate::io::masks::{self, MaskFiles};
use crate::io::pilong::{self, CLOUD_FILE, INTRINSICS_FILE, POSES_FILE};
use crate::io::report::{
    read_inference, InferenceRecord, InferenceReport, InputInfo, Inputs, INFERENCE_FILE,
};
use crate::io::shown::shown_path;
use crate::method::camera::Pose;
use crate::method::cloud::PointCloud;
use crate::method::consistency::project::ProjectMatch;
use crate::method::measure::TrackedCamera;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Everything a measurement takes from a scene's files.
#[derive(Debug)]
pub struct LoadedScene {
    /// The tracked cameras, in frame order.
    pub tracked: Vec<TrackedCamera>,
    /// The reconstruction's camera-to-world poses, in its own frame.
    pub poses: Vec<Pose>,
    /// The reconstruction's per-frame intrinsics `[fx, fy, cx, cy]`, when it has them.
    pub intrinsics: Option<Vec<[f64; 4]>>,
    /// The reconstruction's point cloud, in its own frame.
    pub cloud: PointCloud,
    /// The masks, decoded on demand.
    pub masks: MaskFiles,
    /// The project (`.esp`) beside the tracking and how the tracking fits it, when there is
    /// one (a shift is refused while reading).
    pub project: Option<(PathBuf, ProjectMatch)>,
    /// The inputs' paths (as the products may name them), sizes and file counts.
    pub inputs: Inputs,
    /// The inference records the model stages left in the input folders.
    pub inference: Option<InferenceReport>,
    /// Seconds the reads took.
    pub read_s: f64,
}

impl LoadedScene {
    /// Reads the scene `paths` under `config` (the mask threshold and layout, the project
    /// check): refuses a tracking shifted against its project and masks of another aspect than
    /// the render, before anything is measured.
    ///
    /// ```
    /// use atoll::pipeline::{LoadedScene, RunConfig, ScenePaths};
    /// let scene = std::path::Path::new("samples/liberty");
    /// let paths = ScenePaths {
    ///     tracking: scene.join("footage/tracking.json"),
    ///     reconstruction: scene.join("reconstruction"),
    ///     masks: scene.join("masks"),
    /// };
    /// let loaded = LoadedScene::read(&paths, &RunConfig::default()).unwrap();
    /// assert_eq!((loaded.tracked.len(), loaded.poses.len()), (90, 90)); // frames
    /// ```
    pub fn read(paths: &ScenePaths, config: &RunConfig) -> Result<LoadedScene, RunError> {
        let start = Instant::now();
        let tracking = ges::read_tracking_file(&paths.tracking)?;
        let project = scene::match_tracking_project(
            &paths.tracking,
            &tracking,
            &config.measure.consistency.project,
        );
        if let Some((path, found)) = &project {
            crate::method::consistency::project::check_project(found).map_err(|source| {
                RunError::TrackingShifted {
                    tracking: paths.tracking.clone(),
                    project: path.clone(),
                    source,
                }
            })?;
        }
        let reconstruction = pilong::read_reconstruction_dir(&paths.reconstruction)?;
        let mut masks = MaskFiles::from_dir(&paths.masks)?.with_threshold(config.mask_threshold);
        if config.mask_instances {
            masks = masks.as_instances();
        }
        let read_s = start.elapsed().as_secs_f64();
        log::info!(
            "read {} frames, {} poses, {} points, {} masks in {read_s:.2} s",
            tracking.frames.len(),
            reconstruction.poses.len(),
            reconstruction.cloud.len(),
            masks.paths().len()
        );
        if let (Some(first), Some(size)) = (masks.paths().first(), masks.first_size()) {
            check_mask_aspect(
                first,
                size,
                (tracking.width, tracking.height),
                &paths.tracking,
            )?;
        }
        let tracked: Vec<TrackedCamera> = tracking
            .frames
            .iter()
            .enumerate()
            .map(|(i, f)| TrackedCamera {
                position: f.coordinate,
                rotation_ecef: f.camera_to_ecef(),
                intrinsics: tracking.intrinsics(i),
            })
            .collect();
        let folder = paths.scene_folder();
        let inputs = Inputs {
            tracking: input_info(
                &paths.tracking,
                &folder,
                std::slice::from_ref(&paths.tracking),
            ),
            reconstruction: input_info(
                &paths.reconstruction,
                &folder,
                &reconstruction_files(&paths.reconstruction),
            ),
            masks: input_info(&paths.masks, &folder, masks.paths()),
        };
        Ok(LoadedScene {
            tracked,
            poses: reconstruction.poses,
            intrinsics: reconstruction.intrinsics,
            cloud: reconstruction.cloud,
            masks,
            project,
            inputs,
            inference: inference_report(&paths.reconstruction, &paths.masks),
            read_s,
        })
    }
}

/// Refuses masks whose aspect ratio differs from the render's `width×height` in the tracking
/// export (masks may be scaled, so only the ratio is compared, within rounding of the mask size
/// to whole pixels). `first` is the first mask file; its header alone is read.
fn check_mask_aspect(
    first: &Path,
    (w_m, h_m): (u32, u32),
    render: (u32, u32),
    tracking: &Path,
) -> Result<(), RunError> {
    if u64::from(w_m) * u64::from(h_m) > masks::MAX_MASK_PIXELS {
        // Decoding it reports the size limit, naming the file.
        return Ok(());
    }
    if !crate::method::consistency::aspect_matches((w_m, h_m), render) {
        return Err(RunError::MaskAspect {
            mask: first.to_path_buf(),
            mask_width: w_m,
            mask_height: h_m,
            tracking: tracking.to_path_buf(),
            render_width: render.0,
            render_height: render.1,
        });
    }
    Ok(())
}

/// The inference records that `atoll reconstruct` and `atoll segment` left in the input
/// folders, if any (an unreadable record is skipped with a warning: it is informative only).
fn inference_report(reconstruction: &Path, masks: &Path) -> Option<InferenceReport> {
    let read = |dir: &Path| -> Option<InferenceRecord> {
        let path = dir.join(INFERENCE_FILE);
        let file = std::fs::File::open(&path).ok()?;
        match read_inference(std::io::BufReader::new(file)) {
            // A record written before models were named as the products name paths.
            Ok(r) => Some(InferenceRecord {
                model: shown_path(Path::new(&r.model), None),
                ..r
            }),
            Err(e) => {
                log::warn!("{}: ignored, not an inference record: {e}", path.display());
                None
            }
        }
    };
    let report = InferenceReport {
        reconstruct: read(reconstruction),
        segment: read(masks),
    };
    (report.reconstruct.is_some() || report.segment.is_some()).then_some(report)
}

fn reconstruction_files(dir: &Path) -> Vec<PathBuf> {
    [POSES_FILE, CLOUD_FILE, INTRINSICS_FILE]
        .iter()
        .map(|f| dir.join(f))
        .filter(|p| p.is_file())
        .collect()
}

/// `report.json`'s record of one input: its path as [`shown_path`] names it (as given when
/// relative, else from the scene folder's name down), its size and file count.
fn input_info(path: &Path, scene: &Path, files: &[PathBuf]) -> InputInfo {
    InputInfo {
        path: shown_path(path, Some(scene)),
        bytes: files
            .iter()
            .filter_map(|f| std::fs::metadata(f).ok())
            .map(|m| m.len())
            .sum(),
        files: files.len() as u64,
    }
}
