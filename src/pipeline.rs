//! `atoll run` and `atoll measure` as one library call: read a scene's tracking export,
//! Pi-Long reconstruction and masks, measure, georeference, and write `report.json` and the GIS
//! products into one output folder, atomically.
//!
//! ```text
//! files ─io readers→ cameras, poses, cloud, masks ─measure→ Measurement ─georef→ Products
//!       ─io writers→ product files ─assemble→ Report ─→ report.json      (all staged, then committed)
//! ```
//!
//! This is the one place where files and stages meet; every stage it calls is pure, every
//! reader and writer is in [`crate::io`]. Progress reaches the caller through [`RunObserver`].

pub mod atlas;
pub mod bench;
pub mod compare;
pub mod inspect;
mod loaded;
pub mod prompted;
pub mod reconstruct;
pub(crate) mod scene;
pub mod segment;
pub mod staged;
pub mod synth;

pub use loaded::LoadedScene;
pub use scene::{find_tracking, input_source, InputSource, SceneError, SceneInput};

use crate::io::output::{OutputError, ReplacePolicy, StagedOutput};
use crate::io::products::{write_products, write_stac, ProductsMeta, WriteProductsError};
use crate::io::report::{
    write_report, InferenceRecord, InferenceReport, Inputs, Report, ReportParts, RunTimings,
    INFERENCE_FILE,
};
use crate::io::shown::{folder_name, shown_path};
use crate::io::InputError;
use crate::method::align::{AlignError, Centres};
use crate::method::georef::{georeference_with_views, GeorefConfig, GeorefError, Products};
use crate::method::measure::{measure, MeasureConfig, MeasureError, Measurement};
use crate::method::shore::ShoreViews;
use crate::method::stage::Stage;
use std::path::{Component, Path, PathBuf};
use std::time::Instant;

/// The three inputs of a measurement.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScenePaths {
    /// GES 3D camera tracking export (JSON).
    pub tracking: PathBuf,
    /// Pi-Long folder (`camera_poses.txt`, `pcd/combined_pcd.ply`, optional `intrinsic.txt`).
    pub reconstruction: PathBuf,
    /// Folder of mask PNGs, one per frame, in name order.
    pub masks: PathBuf,
}

impl ScenePaths {
    /// The scene the inputs come from, as the user named it: the deepest folder holding all
    /// three (`samples/liberty` for its `footage/tracking.json`, `reconstruction` and `masks`;
    /// `.` for `./footage/tracking.json`, `./reconstruction` and `./masks`), or the
    /// reconstruction folder when they share none (or only the root). The products name it by
    /// its last component alone ([`crate::io::shown::folder_name`]).
    ///
    /// ```
    /// use atoll::pipeline::ScenePaths;
    /// use std::path::{Path, PathBuf};
    /// let scene = Path::new("samples/liberty");
    /// let inputs = ScenePaths {
    ///     tracking: scene.join("footage/tracking.json"),
    ///     reconstruction: scene.join("reconstruction"),
    ///     masks: scene.join("masks"),
    /// };
    /// assert_eq!(inputs.scene_folder(), PathBuf::from("samples/liberty"));
    /// ```
    pub fn scene_folder(&self) -> PathBuf {
        let tracking_dir = self.tracking.parent().unwrap_or(Path::new(""));
        let mut common: Vec<Component> = tracking_dir.components().collect();
        for other in [&self.reconstruction, &self.masks] {
            let same = common
                .iter()
                .zip(other.components())
                .take_while(|(a, b)| **a == *b)
                .count();
            common.truncate(same);
        }
        let named = common.iter().any(|c| {
            matches!(
                c,
                Component::Normal(_) | Component::CurDir | Component::ParentDir
            )
        });
        if named {
            common.iter().collect()
        } else {
            self.reconstruction.clone()
        }
    }
}

/// Tuning of [`measure_scene`].
#[derive(Debug, Clone, Default)]
pub struct RunConfig {
    /// The measurement.
    pub measure: MeasureConfig,
    /// Georeferencing and GIS products; `None` writes `report.json` alone.
    pub georef: Option<GeorefConfig>,
    /// Which output folder the run may replace (by default only one atoll wrote).
    pub replace: ReplacePolicy,
    /// How the masks' pixel values become island (soft masks, JPEG, 0/1 and instance masks).
    pub mask_threshold: crate::io::masks::MaskThreshold,
    /// Read image masks as instance ids: the island is the instance at the orbit's point of
    /// interest in each frame (COCO run-length masks are always read so).
    pub mask_instances: bool,
}

impl RunConfig {
    /// Checks the measurement's and the georeferencing's settings (the first one outside
    /// names itself); [`measure_scene`] refuses a configuration that fails it.
    ///
    /// ```
    /// use atoll::pipeline::RunConfig;
    /// use atoll::setting::Setting;
    /// let mut cfg = RunConfig::default();
    /// assert!(cfg.validate().is_ok());
    /// cfg.measure.vote.depth_tolerance_m = f64::NAN;
    /// assert_eq!(cfg.validate().unwrap_err().setting, Setting::DepthTolerance);
    /// ```
    pub fn validate(&self) -> Result<(), crate::setting::ConfigError> {
        self.measure.validate()?;
        self.georef.as_ref().map_or(Ok(()), GeorefConfig::validate)
    }
}

/// What a run tells its caller while it works. Every method has an empty default.
pub trait RunObserver: Sync {
    /// A stage begins.
    fn stage(&self, _stage: Stage) {}
    /// Frames voted so far, of `total`.
    fn frames_voted(&self, _done: u64, _total: u64) {}
    /// The measurement is done, before the georeferencing: its aligned cloud and the cameras
    /// its votes projected through, for observers that time kernels on them (`atoll bench`'s
    /// roofline).
    fn measured(&self, _m: &Measurement) {}
}

/// An observer that ignores everything.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl RunObserver for Silent {}

/// Why a run failed. Each variant names the input or stage concerned; the chain of sources
/// says the rest.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// A setting is out of range.
    #[error(transparent)]
    Config(#[from] crate::setting::ConfigError),
    /// An input could not be read (the error names the file).
    #[error(transparent)]
    Input(#[from] InputError),
    /// The output folder could not be prepared.
    #[error("creating the output folder")]
    CreateOutput(#[source] OutputError),
    /// Writing or committing the output failed.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The masks have another aspect ratio than the render.
    #[error(
        "{}: mask size {mask_width}×{mask_height} pixels has another aspect ratio than the \
         {render_width}×{render_height} render of {}; the masks must be that render's frames \
         (scaled is fine), in the same order",
        mask.display(),
        tracking.display()
    )]
    MaskAspect {
        /// The first mask file.
        mask: PathBuf,
        /// Its width, pixels.
        mask_width: u32,
        /// Its height, pixels.
        mask_height: u32,
        /// The tracking export.
        tracking: PathBuf,
        /// The render's width, pixels.
        render_width: u32,
        /// The render's height, pixels.
        render_height: u32,
    },
    /// The measurement failed because of one input (the masks or the tracking export).
    #[error("{}", input.display())]
    MeasureInput {
        /// The input concerned.
        input: PathBuf,
        /// Why.
        #[source]
        source: MeasureError,
    },
    /// The measurement as a whole failed.
    #[error("measuring {}", reconstruction.display())]
    Measure {
        /// The reconstruction measured.
        reconstruction: PathBuf,
        /// Why.
        #[source]
        source: MeasureError,
    },
    /// The tracking export is shifted against the project the footage was rendered from.
    #[error("{}: checked against {}", tracking.display(), project.display())]
    TrackingShifted {
        /// The tracking export.
        tracking: PathBuf,
        /// The project (`.esp`).
        project: PathBuf,
        /// What the comparison found.
        #[source]
        source: crate::method::consistency::project::TrackingShifted,
    },
    /// Georeferencing failed.
    #[error("georeferencing the island")]
    Georef(#[from] GeorefError),
    /// A product could not be written.
    #[error(transparent)]
    Products(#[from] WriteProductsError),
}

/// Reads, measures and georeferences the scene `inputs`, and writes `report.json` (and, with
/// `config.georef`, every GIS product) into `out`, which holds either the whole new set or its
/// old content. `name` is the island's name in the products. Returns the report written.
///
/// ```no_run
/// use atoll::pipeline::{measure_scene, RunConfig, ScenePaths, Silent};
/// use std::path::Path;
/// let scene = Path::new("samples/liberty");
/// let inputs = ScenePaths {
///     tracking: scene.join("footage/tracking.json"),
///     reconstruction: scene.join("reconstruction"),
///     masks: scene.join("masks"),
/// };
/// let report = measure_scene(&inputs, Path::new("out/liberty"), Some("liberty"), &RunConfig::default(), &Silent)?;
/// println!("{:.0} m²", report.area_m2); // planar area in local ENU metres
/// # Ok::<(), atoll::pipeline::RunError>(())
/// ```
pub fn measure_scene(
    inputs: &ScenePaths,
    out: &Path,
    name: Option<&str>,
    config: &RunConfig,
    observer: &dyn RunObserver,
) -> Result<Report, RunError> {
    config.validate()?;
    observer.stage(Stage::Read);
    let start = Instant::now();
    let mut output =
        StagedOutput::create_with(out, config.replace).map_err(RunError::CreateOutput)?;
    let scene = LoadedScene::read(inputs, config)?;
    let progress = |stage: Stage, done: u64, total: u64| {
        observer.stage(stage);
        if stage == Stage::Vote {
            observer.frames_voted(done, total);
        }
    };
    let LoadedScene {
        tracked,
        poses,
        intrinsics,
        cloud,
        masks: masks_source,
        project,
        inputs: input_info,
        inference,
        read_s,
    } = scene;
    let mut m = measure(
        &tracked,
        &poses,
        intrinsics.as_deref(),
        cloud,
        &masks_source,
        &config.measure,
        &progress,
    )
    .map_err(|e| place_measure_error(e, inputs))?;
    m.consistency.project = project.map(|(_, found)| found);
    log_measurement(&m);
    observer.measured(&m);
    // The coastline is the headline's source, so it is traced even when no product is written.
    let t = Instant::now();
    observer.stage(Stage::Contour);
    let default_georef = GeorefConfig::default();
    let views = ShoreViews {
        cameras: &m.cameras,
        masks: &masks_source,
    };
    let p = georeference_with_views(
        &m,
        config.georef.as_ref().unwrap_or(&default_georef),
        Some(&views),
    )?;
    check_split_band(&mut m, &p, &config.measure.consistency, inputs)?;
    let written = write_outputs(
        &mut output,
        &m,
        &p,
        RunRecord {
            name,
            inputs,
            config,
            input_info,
            inference,
            read_s,
            start,
            products_start: t,
        },
        observer,
    )?;
    output.commit()?;
    Ok(written)
}

/// What the report says of the run beside the measurement.
struct RunRecord<'a> {
    name: Option<&'a str>,
    inputs: &'a ScenePaths,
    config: &'a RunConfig,
    input_info: Inputs,
    inference: Option<InferenceReport>,
    read_s: f64,
    /// When the run began.
    start: Instant,
    /// When tracing the coastline began (the products' time counts from there).
    products_start: Instant,
}

/// Stages the products (when the run writes them), report.json and stac.json into `output`.
fn write_outputs(
    output: &mut StagedOutput,
    m: &Measurement,
    p: &Products,
    run: RunRecord<'_>,
    observer: &dyn RunObserver,
) -> Result<Report, RunError> {
    let mut products_s = None;
    let products = match &run.config.georef {
        Some(_) => {
            observer.stage(Stage::Products);
            let meta = ProductsMeta {
                island_name: run.name.unwrap_or("island").to_string(),
                source_scene: folder_name(&run.inputs.scene_folder()),
                created_unix_s: std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map_or(0, |d| d.as_secs()),
            };
            let written = write_products(output, m, p, &meta)?;
            products_s = Some(run.products_start.elapsed().as_secs_f64());
            Some((meta, written))
        }
        None => None,
    };
    // report.json lists the staged set itself (stac.json is staged after it).
    let files: Option<Vec<String>> = products.as_ref().map(|(_, written)| {
        let files = written.files().chain(["stac.json"]);
        files.map(String::from).collect()
    });
    let report = Report::new(
        m,
        ReportParts {
            vote: &run.config.measure.vote,
            outline: Some(p),
            products: files.as_deref().map(|files| (p, files)),
            timings: RunTimings {
                read_s: run.read_s,
                products_s,
                total_s: run.start.elapsed().as_secs_f64(),
            },
        },
        run.input_info,
        run.name.map(str::to_string),
        run.inference,
    );
    let mut report_json = Vec::new();
    output.write("report.json", |w| {
        write_report(&mut report_json, &report)?;
        w.write_all(&report_json)
    })?;
    if let Some((meta, mut written)) = products {
        written.record(p, "report.json", &report_json);
        write_stac(output, p, &meta, &written)?;
    }
    Ok(report)
}

fn log_measurement(m: &Measurement) {
    log::info!(
        "alignment: scale {:.6}, RMSE {:.3} m, max {:.3} m, {} frames dropped{}",
        m.alignment.sim3.scale,
        m.alignment.rmse_m,
        m.alignment.max_residual_m,
        m.alignment.frames_dropped.len(),
        if m.alignment.conditioning.coplanar {
            " (coplanar orbit)"
        } else {
            ""
        }
    );
    for (i, st) in m.frame_stats.iter().enumerate() {
        log::debug!(
            "frame {i}: {} in frame, {} visible, {} voted, z-buffer cell {} px",
            st.points_in_frame,
            st.points_visible,
            st.points_voted,
            st.zbuffer_cell_px
        );
    }
    log::info!(
        "timings: align {:.2} s, vote {:.2} s, area {:.2} s",
        m.timings.align_s,
        m.timings.vote_s,
        m.timings.area_s
    );
}

/// Places a measurement error at the input it is about: the masks folder when the masks mark
/// nothing or everything, the tracking file when the tracked cameras cannot be aligned to, and
/// otherwise the reconstruction folder (the measurement as a whole).
fn place_measure_error(e: MeasureError, inputs: &ScenePaths) -> RunError {
    let input = match &e {
        MeasureError::NoIslandInMasks
        | MeasureError::AllMasksFull
        | MeasureError::InvertedMasks(_)
        | MeasureError::PoorMasks(_) => &inputs.masks,
        MeasureError::Align(
            AlignError::Coincident {
                which: Centres::Tracked,
            }
            | AlignError::Collinear {
                which: Centres::Tracked,
                ..
            }
            | AlignError::NonFinite {
                which: Centres::Tracked,
                ..
            },
        ) => &inputs.tracking,
        _ => {
            return RunError::Measure {
                reconstruction: inputs.reconstruction.clone(),
                source: e,
            }
        }
    };
    RunError::MeasureInput {
        input: input.clone(),
        source: e,
    }
}

/// Measures the band where the masks disagree along the traced coastline, records it in the
/// measurement's consistency, and refuses a band too wide for noise (unless poor masks are
/// accepted, or a poor alignment was: then the cloud is what is off).
fn check_split_band(
    m: &mut Measurement,
    p: &Products,
    config: &crate::method::consistency::ConsistencyConfig,
    inputs: &ScenePaths,
) -> Result<(), RunError> {
    use crate::method::consistency::band::{check_split_band, split_band, split_points_near};
    if m.consistency.masks.is_none() {
        return Ok(());
    }
    let Some(centre) = crate::method::camera::orbit_centre(&m.cameras, 0.0) else {
        return Ok(());
    };
    // The island's reach from the orbit's centre, and a margin for a damaged band beside it.
    let reach_m = p
        .coastline
        .islands
        .iter()
        .flat_map(|i| i.polygon.exterior().points())
        .map(|q| (q.x() - centre[0]).hypot(q.y() - centre[1]))
        .fold(0.0, f64::max);
    let radius_m = reach_m + (0.15 * reach_m).max(50.0);
    let split = split_points_near(
        &m.aligned_cloud.positions,
        &m.counts,
        centre,
        radius_m,
        &config.agreement,
    );
    // The density of the island's points: the robust estimate's cells.
    let area_per_point_m2 = m.robust.cell_size_m.powi(2) / m.robust.points_per_cell;
    let gsd_m = crate::method::camera::median_distance_m(&m.cameras, centre)
        .zip(m.cameras.first())
        .map(|(d, c)| d / c.intrinsics.fy);
    let band =
        gsd_m.and_then(|g| split_band(split, area_per_point_m2, p.coastline.headline.length_m, g));
    m.consistency.split_band = band;
    let Some(band) = band else {
        return Ok(());
    };
    if let Err(e) = check_split_band(&band, &config.split_band) {
        if config.agreement.accept_poor_masks || !m.consistency.accepted_failures.is_empty() {
            log::warn!("accepted on request: {e}");
            m.consistency.accepted_failures.push(e.to_string());
        } else {
            return Err(RunError::MeasureInput {
                input: inputs.masks.clone(),
                source: MeasureError::WideSplitBand(e),
            });
        }
    } else if band.width_px > config.split_band.warn_px {
        log::warn!(
            "the masks disagree over a band {:.0} px wide along the coast (well-matched masks: \
             a few pixels, at most 10 on atoll's accuracy matrix); check that they are this \
             render's frames, in order and unshifted",
            band.width_px
        );
    }
    Ok(())
}

/// What a model stage (`reconstruct`, `segment`) ran, for its `inference.json`.
pub(crate) struct ModelRun<'a> {
    /// `"reconstruct"` or `"segment"`.
    pub stage: &'static str,
    /// The ONNX model.
    pub model: &'a Path,
    /// Where it ran.
    pub device: &'a str,
    /// ONNX Runtime's version.
    pub onnxruntime: String,
    /// Frames read.
    pub frames: u64,
    /// Model runs (chunks, or one per frame).
    pub runs: u64,
    /// Model input size, pixels.
    pub input_size: (usize, usize),
    /// Time spent in the model, seconds.
    pub model_s: f64,
    /// The reconstruction model's kind (`pi3`, `vggt`), for `reconstruct`.
    pub model_kind: Option<&'static str>,
}

/// Writes the model stage's `inference.json` into `output` and commits it; returns the record.
pub(crate) fn commit_model_run(
    mut output: StagedOutput,
    run: ModelRun<'_>,
    chunks: Option<Vec<crate::io::report::ChunkRecord>>,
    prompted: Option<crate::io::report::PromptedRecord>,
) -> Result<InferenceRecord, OutputError> {
    let total_ms = run.model_s * 1e3;
    let record = InferenceRecord {
        stage: run.stage.to_string(),
        model: shown_path(run.model, None),
        device: run.device.to_string(),
        onnxruntime: run.onnxruntime,
        frames: run.frames,
        runs: run.runs,
        input_width: run.input_size.0 as u32,
        input_height: run.input_size.1 as u32,
        total_ms,
        per_frame_ms: total_ms / run.frames.max(1) as f64,
        model_kind: run.model_kind.map(str::to_string),
        chunks,
        prompted,
    };
    output.write(INFERENCE_FILE, |w| {
        crate::io::report::write_inference(w, &record)
    })?;
    output.commit()?;
    Ok(record)
}

/// An error and its causes on one line, `outer: inner: ...`, as the binary prints them (and as
/// an atlas records a failed island).
pub fn error_chain(err: &dyn std::error::Error) -> String {
    let mut text = err.to_string();
    let mut source = err.source();
    while let Some(s) = source {
        text.push_str(": ");
        text.push_str(&s.to_string());
        source = s.source();
    }
    text
}
