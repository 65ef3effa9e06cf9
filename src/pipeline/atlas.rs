//! The atlas engine: measure many islands into one folder, resumable and shardable, and join
//! the folders of several shards. `atoll atlas` is argument glue over [`run_atlas`] and
//! [`merge_atlases`]; see docs/atlas.md.
//!
//! Layout of an atlas folder: `islands/<slug>/` (one island's products; `DONE.json` written last
//! marks it complete, `FAILED.txt` marks a failure, `PLANNED.json` + `orbit.esp` a planned-only
//! island), `atlas.json` (the rows of this run, read by a merge), `atlas-log.jsonl` (one line per
//! event, appended), `summary.csv`, `islands.geojson` and `index.html`.
//!
//! The pure parts (manifest, shards, the summary row and pages) are in [`crate::atlas`]; this
//! module owns the files, the worker threads, the fingerprints and the partial folders.
//! Progress reaches the caller through [`AtlasObserver`].

mod island;
mod record;

pub use record::{merge_atlases, AtlasRecord, PositionedRow};

use crate::atlas::{
    parse_manifest, Entry, IslandRow, ManifestError, ManifestFormat, Shard, Status,
};
use crate::io::output::{remove_stale_locks, remove_stale_partials, OutputError, OutputLock};
use island::run_one;
use record::write_atlas;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

pub use island::CompareReference;

/// How an atlas run measures its islands.
#[derive(Debug, Clone)]
pub struct AtlasConfig {
    /// The configuration of every island's run.
    pub run: super::RunConfig,
    /// Identifies the options in the islands' fingerprints: a `DONE.json` written under another
    /// key is not taken as done on resume.
    pub options_key: String,
    /// The slice of the manifest this run covers.
    pub shard: Shard,
    /// Islands measured at the same time (at least 1; each also uses the shared rayon pool).
    pub jobs: usize,
    /// Skip islands whose `DONE.json` matches their current inputs and options.
    pub resume: bool,
    /// Testing aid: a pause before each measured island.
    pub delay_before_island: Option<Duration>,
}

impl Default for AtlasConfig {
    fn default() -> Self {
        AtlasConfig {
            run: super::RunConfig::default(),
            options_key: crate::ATOLL_VERSION.to_string(),
            shard: Shard::default(),
            jobs: 1,
            resume: false,
            delay_before_island: None,
        }
    }
}

/// Progress of an atlas run. Called from the worker threads.
pub trait AtlasObserver: Sync {
    /// The run begins: `selected` of the manifest's `total` islands fall in this shard.
    fn started(&self, _selected: usize, _total: usize) {}
    /// An island is finished (`done` of `selected` so far); `skipped` when resume found it
    /// already done.
    fn island(
        &self,
        _done: usize,
        _selected: usize,
        _entry: &Entry,
        _row: &IslandRow,
        _skipped: bool,
    ) {
    }
}

/// An observer that ignores everything.
impl AtlasObserver for super::Silent {}

/// Why an atlas run or merge could not go on. A failing island is not one of these: it is
/// recorded in its row and in `FAILED.txt`, and the others go on.
#[derive(Debug, thiserror::Error)]
pub enum AtlasError {
    /// The manifest file could not be read.
    #[error("cannot read the manifest {}", path.display())]
    ReadManifest {
        /// The manifest.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The manifest is not valid.
    #[error("{}", path.display())]
    Manifest {
        /// The manifest.
        path: PathBuf,
        /// What is wrong, and where.
        #[source]
        source: ManifestError,
    },
    /// Another atlas run holds the folder, or it cannot be locked.
    #[error("{what}")]
    Lock {
        /// "locking the atlas folder" or "locking the merged atlas folder".
        what: &'static str,
        /// Why.
        #[source]
        source: OutputError,
    },
    /// The atlas folder named is a file (a manifest, most often, given where the folder goes).
    #[error(
        "{} is a file, not an atlas folder: the manifest comes first, the atlas folder after --out",
        path.display()
    )]
    NotAFolder {
        /// The file.
        path: PathBuf,
    },
    /// A shard folder has no `atlas.json`: its run has not finished.
    #[error(
        "{} has no atlas.json: the shard's run did not finish (run it again with --resume and its \
         --shard K/N; what it measured is kept), or the folder is not an atlas",
        path.display()
    )]
    UnfinishedShard {
        /// The shard folder.
        path: PathBuf,
    },
    /// A folder could not be created, listed or written into.
    #[error("cannot {what} {}", path.display())]
    Folder {
        /// "create", "list", "write into".
        what: &'static str,
        /// The folder.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// An island folder could not be copied.
    #[error("cannot copy {}", path.display())]
    Copy {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A JSON file could not be read.
    #[error(transparent)]
    Json(#[from] JsonFileError),
    /// A shard folder holds no atlas record.
    #[error("{}: not an atlas record (run atoll atlas into that folder first)", path.display())]
    NotARecord {
        /// Its `atlas.json`.
        path: PathBuf,
        /// Why it does not parse as one.
        #[source]
        source: serde_json::Error,
    },
    /// Writing the atlas files failed.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A listing failed while copying an island.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

/// A JSON file that cannot be read or parsed.
#[derive(Debug, thiserror::Error)]
pub enum JsonFileError {
    /// The file cannot be read.
    #[error("cannot read {}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The file is not JSON.
    #[error("{}: not valid JSON", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: serde_json::Error,
    },
}

/// Reads a JSON file.
pub(crate) fn read_json(path: &Path) -> Result<serde_json::Value, JsonFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| JsonFileError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    serde_json::from_str(&text).map_err(|source| JsonFileError::Parse {
        path: path.to_path_buf(),
        source,
    })
}

/// What the workers share.
pub(crate) struct Job<'a> {
    pub(crate) dir: &'a Path,
    pub(crate) config: &'a AtlasConfig,
    pub(crate) compare: Option<&'a dyn CompareReference>,
    log: Mutex<Option<std::fs::File>>,
}

/// Measures (or plans) the islands of `manifest_path` that fall in the configured shard into
/// the atlas folder `dir`, then writes `atlas.json`, `summary.csv`, `islands.geojson` and
/// `index.html`. Islands with a reference outline are compared with it through `compare`
/// (none: no comparison). Returns the record of the run: one row per island of the shard, in
/// manifest order, failed ones included.
pub fn run_atlas(
    manifest_path: &Path,
    dir: &Path,
    config: &AtlasConfig,
    compare: Option<&dyn CompareReference>,
    observer: &dyn AtlasObserver,
) -> Result<AtlasRecord, AtlasError> {
    let text =
        std::fs::read_to_string(manifest_path).map_err(|source| AtlasError::ReadManifest {
            path: manifest_path.to_path_buf(),
            source,
        })?;
    let base = manifest_path.parent().unwrap_or(Path::new("."));
    let manifest = parse_manifest(&text, ManifestFormat::from_path(manifest_path), base).map_err(
        |source| AtlasError::Manifest {
            path: manifest_path.to_path_buf(),
            source,
        },
    )?;
    let mine: Vec<&Entry> = manifest
        .islands
        .iter()
        .filter(|e| config.shard.owns(e.position))
        .collect();
    if dir.is_file() {
        return Err(AtlasError::NotAFolder {
            path: dir.to_path_buf(),
        });
    }
    let lock = lock_atlas(dir, "locking the atlas folder")?;
    let islands_dir = dir.join("islands");
    // Under the atlas lock no other atlas writes here: island locks still lying about were
    // left by a killed run.
    let stale = remove_stale_locks(&islands_dir);
    if stale > 0 {
        log::info!("removed {stale} stale island lock files");
    }
    // Partial island folders of a killed run: the island may be done already, or not be in
    // this shard, so nothing else would ever remove them.
    let partial = remove_stale_partials(&islands_dir);
    if partial > 0 {
        log::info!("removed the partial folders of {partial} islands a killed run left");
    }
    let log = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(dir.join("atlas-log.jsonl"))
        .map_err(|source| AtlasError::Folder {
            what: "write into",
            path: dir.to_path_buf(),
            source,
        })?;
    let job = Job {
        dir,
        config,
        compare,
        log: Mutex::new(Some(log)),
    };
    observer.started(mine.len(), manifest.islands.len());
    let rows = run_all(&job, &mine, observer);
    let positioned: Vec<PositionedRow> = mine
        .iter()
        .zip(rows)
        .map(|(e, row)| PositionedRow {
            position: e.position,
            row,
        })
        .collect();
    let record = AtlasRecord {
        atoll_version: crate::ATOLL_VERSION.to_string(),
        manifest: crate::io::shown::shown_path(manifest_path, None),
        shard: config.shard.to_string(),
        islands: positioned,
    };
    write_atlas(&lock, &record)?;
    Ok(record)
}

/// Locks the atlas folder `dir` (`what` says which, in an error) and creates its `islands/`.
pub(crate) fn lock_atlas(dir: &Path, what: &'static str) -> Result<OutputLock, AtlasError> {
    let lock =
        OutputLock::acquire_inside(dir).map_err(|source| AtlasError::Lock { what, source })?;
    let islands = dir.join("islands");
    std::fs::create_dir_all(&islands).map_err(|source| AtlasError::Folder {
        what: "create",
        path: islands,
        source,
    })?;
    Ok(lock)
}

/// Runs every entry on the configured number of worker threads; rows in entry order.
fn run_all(job: &Job<'_>, entries: &[&Entry], observer: &dyn AtlasObserver) -> Vec<IslandRow> {
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let rows: Mutex<Vec<Option<IslandRow>>> = Mutex::new(vec![None; entries.len()]);
    std::thread::scope(|s| {
        for _ in 0..job.config.jobs.min(entries.len()).max(1) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some(entry) = entries.get(i) else { break };
                let (row, skipped) = run_one(job, entry);
                let n = done.fetch_add(1, Ordering::SeqCst) + 1;
                observer.island(n, entries.len(), entry, &row, skipped);
                if let Ok(mut r) = rows.lock() {
                    if let Some(slot) = r.get_mut(i) {
                        *slot = Some(row);
                    }
                }
            });
        }
    });
    let rows = rows.into_inner().unwrap_or_default();
    entries
        .iter()
        .zip(rows)
        .map(|(e, r)| {
            r.unwrap_or_else(|| {
                IslandRow::bare(&e.name, &e.slug, Status::Missing, Some("not run".into()))
            })
        })
        .collect()
}

pub(crate) fn now_ns() -> u128 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos())
}

impl Job<'_> {
    pub(crate) fn event(&self, event: &str, entry: &Entry) {
        self.event_with(event, entry, serde_json::Map::new());
    }

    /// Logs `event` with `extra` fields.
    pub(crate) fn event_with(
        &self,
        event: &str,
        entry: &Entry,
        extra: serde_json::Map<String, serde_json::Value>,
    ) {
        let mut line = serde_json::json!({
            "event": event, "island": entry.name, "slug": entry.slug,
            "pid": std::process::id(), "unix_ns": now_ns().to_string(),
        });
        if let Some(fields) = line.as_object_mut() {
            fields.extend(extra);
        }
        if let Ok(mut guard) = self.log.lock() {
            if let Some(f) = guard.as_mut() {
                let _ = writeln!(f, "{line}");
            }
        }
    }
}

#[cfg(test)]
mod tests;
