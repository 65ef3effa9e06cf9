//! One island of an atlas: skipped when done, measured or planned into a partial folder that
//! is committed whole, or recorded as failed.

use super::{now_ns, Job, JsonFileError};
use crate::atlas::{fnv1a64, Entry, IslandRow, Source, Status};
use crate::gazetteer::{Gazetteer, LocateError};
use crate::io::esp::{write_esp, EspError, EspProject};
use crate::io::output::{write_file_atomic, OutputError, StagedFolder};
use crate::io::report::Report;
use crate::method::plan::{plan_orbit, PlanConfig, PlanError, Site};
use crate::pipeline::staged::{stage_inputs, InputModels, StageError};
use crate::pipeline::{error_chain, find_tracking, measure_scene, RunError, SceneError, Silent};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::{Instant, UNIX_EPOCH};

/// Compares an island's coastline with its reference outline, for an atlas.
pub trait CompareReference: Sync {
    /// Compares `coastline` (a coastline GeoJSON) with `reference`, writing its files into
    /// `out_dir`; returns the intersection over union and the relative area error.
    fn compare(
        &self,
        coastline: &Path,
        reference: &Path,
        out_dir: &Path,
    ) -> Result<(f64, f64), Box<dyn std::error::Error + Send + Sync>>;
}

/// `DONE.json`, the completion marker, written last into an island's folder.
#[derive(Debug, Serialize, Deserialize)]
struct DoneMarker {
    atoll_version: String,
    name: String,
    slug: String,
    /// FNV-1a of the options and the inputs' names, sizes and modification times.
    fingerprint: String,
    finished_unix_ns: u128,
    summary: IslandRow,
}

/// Why one island failed; the message of its row and its `FAILED.txt`.
#[derive(Debug, thiserror::Error)]
enum IslandError {
    /// The scene folder or its tracking export is missing.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The measurement failed.
    #[error("measuring scene {}", scene.display())]
    Measure {
        scene: PathBuf,
        #[source]
        source: Box<MeasureFailure>,
    },
    /// The place of a planned island is not in the gazetteer.
    #[error("looking up {query:?}")]
    Lookup {
        query: String,
        #[source]
        source: LocateError,
    },
    #[error(transparent)]
    Plan(#[from] PlanError),
    #[error(transparent)]
    Esp(#[from] EspError),
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error(transparent)]
    Json(#[from] JsonFileError),
    #[error(transparent)]
    Encode(#[from] serde_json::Error),
    /// A scene reached the planner (a bug).
    #[error("internal: a scene is not planned")]
    SceneNotPlanned,
}

/// How a measurement failed.
#[derive(Debug, thiserror::Error)]
enum MeasureFailure {
    #[error(transparent)]
    Run(#[from] RunError),
    #[error(transparent)]
    Stage(#[from] StageError),
    #[error("atoll panicked on this scene (a bug: please report it)")]
    Panicked,
}

/// Runs one island; the row and whether it was skipped as already done.
pub(super) fn run_one(job: &Job<'_>, entry: &Entry) -> (IslandRow, bool) {
    let final_dir = job.dir.join("islands").join(&entry.slug);
    let result = match &entry.source {
        Source::Scene(scene) => {
            let fingerprint =
                fingerprint(&job.config.options_key, scene, entry.reference.as_deref());
            if job.config.resume {
                if let Some(row) = finished(&final_dir, entry)
                    .filter(|m| m.fingerprint == fingerprint)
                    .map(|m| m.summary)
                {
                    job.event("skipped", entry);
                    return (row, true);
                }
            }
            job.event("start", entry);
            if let Some(pause) = job.config.delay_before_island {
                std::thread::sleep(pause);
            }
            measure_island(job, entry, scene, &final_dir, &fingerprint)
        }
        source => plan_island(entry, source, &final_dir),
    };
    match result {
        Ok(row) => {
            job.event(row.status.as_str(), entry);
            (row, false)
        }
        Err(err) => {
            let mut message = error_chain(&err);
            let mut extra = serde_json::Map::new();
            extra.insert("message".into(), message.clone().into());
            // A rerun that fails (a scene briefly unreadable) keeps the last good result.
            let kept = matches!(&entry.source, Source::Scene(_))
                .then(|| finished(&final_dir, entry))
                .flatten();
            if let Some(previous) = kept {
                message.push_str(&format!(
                    "; the previous result (done at unix time {} s) is kept in islands/{}",
                    previous.finished_unix_ns / 1_000_000_000,
                    entry.slug
                ));
                extra.insert("kept_previous".into(), true.into());
            } else if let Err(e) = write_failed(&final_dir, &message) {
                log::warn!(
                    "{}: cannot record the failure: {}",
                    final_dir.display(),
                    error_chain(&e)
                );
            }
            job.event_with("failed", entry, extra);
            let row = IslandRow::bare(&entry.name, &entry.slug, Status::Failed, Some(message));
            (row, false)
        }
    }
}

/// The summary row of a measured island, from its report (the one report.json holds).
fn island_row(name: &str, slug: &str, report: &Report) -> IslandRow {
    IslandRow {
        area_m2: Some(report.area_m2),
        area_interval_m2: Some(report.area_interval_m2),
        area_paper_m2: Some(report.area_paper_m2),
        coastline_length_m: report.coastline.as_ref().map(|c| c.length_m),
        ruler_m: report.coastline.as_ref().map(|c| c.headline_ruler_m),
        geodesic_area_m2: report.geodesic.as_ref().map(|g| g.area_m2),
        rmse_m: Some(report.alignment.rmse_m),
        duration_s: Some(report.timings_s.total),
        masks_split_share: report.consistency.masks.as_ref().map(|a| a.ambiguous_share),
        masks_left_out: Some(report.masks_left_out.len()),
        ..IslandRow::bare(name, slug, Status::Done, None)
    }
}

/// The completion marker in `dir`, when it was written for this island (its name and slug).
fn finished(dir: &Path, entry: &Entry) -> Option<DoneMarker> {
    let text = std::fs::read_to_string(dir.join("DONE.json")).ok()?;
    let marker: DoneMarker = serde_json::from_str(&text).ok()?;
    (marker.name == entry.name && marker.slug == entry.slug).then_some(marker)
}

fn measure_island(
    job: &Job<'_>,
    entry: &Entry,
    scene: &Path,
    final_dir: &Path,
    fingerprint: &str,
) -> Result<IslandRow, IslandError> {
    if !scene.is_dir() {
        return Err(SceneError::NotAScene(scene.to_path_buf()).into());
    }
    find_tracking(&scene.join("footage"))?;
    let staged = StagedFolder::create(final_dir)?;
    let work = staged.path();
    let start = Instant::now();
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        // A scene with frames and SCENE/models/ but no reconstruction or masks gets them made
        // into the island's folder first, as `atoll run` does.
        let inputs = stage_inputs(scene, work, &InputModels::default(), &|_, _, _| {})
            .map_err(|e| Box::new(MeasureFailure::from(e)))?;
        measure_scene(&inputs, work, Some(&entry.name), &job.config.run, &Silent)
            .map_err(|e| Box::new(MeasureFailure::from(e)))
    }));
    let measured = match outcome {
        Ok(r) => r,
        Err(_) => Err(Box::new(MeasureFailure::Panicked)),
    };
    let report = match measured {
        Ok(report) => report,
        // Dropping `staged` removes the partial folder.
        Err(source) => {
            return Err(IslandError::Measure {
                scene: scene.to_path_buf(),
                source,
            })
        }
    };
    let mut row = island_row(&entry.name, &entry.slug, &report);
    if let (Some(reference), Some(compare)) = (entry.reference.as_deref(), job.compare) {
        // A reference problem does not undo the measurement: the island stays done and the
        // summary says why it has no comparison.
        match compare.compare(&work.join("coastline.geojson"), reference, work) {
            Ok((iou, area_relative_error)) => {
                row.reference_iou = Some(iou);
                row.reference_area_error = Some(area_relative_error);
            }
            Err(e) => {
                row.message = Some(format!(
                    "comparison with the reference failed: {}",
                    error_chain(&*e)
                ))
            }
        }
    }
    row.duration_s = Some(start.elapsed().as_secs_f64());
    let marker = DoneMarker {
        atoll_version: crate::ATOLL_VERSION.to_string(),
        name: entry.name.clone(),
        slug: entry.slug.clone(),
        fingerprint: fingerprint.to_string(),
        finished_unix_ns: now_ns(),
        summary: row.clone(),
    };
    let done = serde_json::to_vec_pretty(&marker)?;
    write_file_atomic(&work.join("DONE.json"), |w| w.write_all(&done))?;
    staged.commit()?;
    Ok(row)
}

/// A planned-only island: an orbit plan (orbit.esp) and PLANNED.json in its folder.
fn plan_island(entry: &Entry, source: &Source, final_dir: &Path) -> Result<IslandRow, IslandError> {
    /// The extent planned for a place whose size nobody gave, metres.
    const DEFAULT_EXTENT_M: f64 = 1000.0;
    let (latitude_deg, longitude_deg, known_extent_m) = match source {
        Source::Coordinates {
            latitude_deg,
            longitude_deg,
        } => (*latitude_deg, *longitude_deg, None),
        Source::Query(q) => {
            let g = Gazetteer::embedded();
            let place = g.locate(q).map_err(|source| IslandError::Lookup {
                query: q.clone(),
                source,
            })?;
            let e = place.extent_m();
            (
                place.latitude_deg,
                place.longitude_deg,
                (e > 0.0).then_some(e),
            )
        }
        Source::Scene(_) => return Err(IslandError::SceneNotPlanned),
    };
    let site = Site {
        name: entry.name.clone(),
        latitude_deg,
        longitude_deg,
        extent_m: entry
            .extent_m
            .or(known_extent_m)
            .unwrap_or(DEFAULT_EXTENT_M),
    };
    let plan = plan_orbit(&site, &PlanConfig::default())?;
    let mut esp = EspProject::from_plan(&plan);
    esp.name = entry.slug.clone();
    let mut bytes = Vec::new();
    write_esp(&mut bytes, &esp)?;
    let staged = StagedFolder::create(final_dir)?;
    write_file_atomic(&staged.path().join("orbit.esp"), |w| w.write_all(&bytes))?;
    let message = format!(
        "planned only: orbit.esp at {latitude_deg:.5}, {longitude_deg:.5} ({:.0} m across); render it in Google Earth Studio, reconstruct, and list the scene",
        site.extent_m
    );
    let row = IslandRow::bare(&entry.name, &entry.slug, Status::Planned, Some(message));
    let planned = serde_json::to_vec_pretty(&row)?;
    write_file_atomic(&staged.path().join("PLANNED.json"), |w| {
        w.write_all(&planned)
    })?;
    staged.commit()?;
    Ok(row)
}

fn write_failed(final_dir: &Path, message: &str) -> Result<(), OutputError> {
    let staged = StagedFolder::create(final_dir)?;
    let text = format!("{message}\n");
    write_file_atomic(&staged.path().join("FAILED.txt"), |w| {
        w.write_all(text.as_bytes())
    })?;
    staged.commit()?;
    Ok(())
}

/// FNV-1a over the options and every file below the scene (and the reference outline): relative
/// name, size and modification time. Content is not read, so a check is cheap.
fn fingerprint(options_key: &str, scene: &Path, reference: Option<&Path>) -> String {
    let mut text = format!("{options_key}\n");
    let mut files = Vec::new();
    let mut stack = vec![scene.to_path_buf()];
    // Each folder once, by its real path: symbolic links to folders are followed, but a link
    // back up the tree (a loop) or a second link to one folder is not walked again.
    let mut visited = std::collections::HashSet::new();
    while let Some(d) = stack.pop() {
        if !d.canonicalize().is_ok_and(|real| visited.insert(real)) {
            continue;
        }
        if let Ok(entries) = std::fs::read_dir(&d) {
            for e in entries.flatten() {
                let p = e.path();
                if p.is_dir() {
                    stack.push(p);
                } else {
                    files.push(p);
                }
            }
        }
    }
    files.sort();
    files.extend(reference.map(Path::to_path_buf));
    for f in files {
        let (len, mtime) = std::fs::metadata(&f).map_or((0, 0), |m| {
            let t = m
                .modified()
                .ok()
                .and_then(|t| t.duration_since(UNIX_EPOCH).ok())
                .map_or(0, |d| d.as_nanos());
            (m.len(), t)
        });
        let rel = f.strip_prefix(scene).unwrap_or(&f);
        text.push_str(&format!("{}\t{len}\t{mtime}\n", rel.display()));
    }
    format!("{:016x}", fnv1a64(text.as_bytes()))
}
