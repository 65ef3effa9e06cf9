//! `atlas.json` and the pages made from it: written after a run, read and joined by a merge.

use super::{read_json, AtlasError};
use crate::atlas::{index_html, islands_geojson, summary_csv, IslandRow, Status};
use crate::io::output::{OutputLock, StagedFolder, StagedOutput};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One row of `atlas.json`: an island's summary and its 0-based place in the manifest.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PositionedRow {
    /// 0-based position in the manifest.
    pub position: usize,
    /// The island's summary.
    #[serde(flatten)]
    pub row: IslandRow,
}

/// `atlas.json`: what one run (or merge) covered.
#[derive(Debug, Serialize, Deserialize)]
pub struct AtlasRecord {
    /// The atoll that wrote it.
    pub atoll_version: String,
    /// The manifest (the manifests, for a merge): as given when relative, else its file name
    /// ([`crate::io::shown::shown_path`]).
    pub manifest: String,
    /// The shard (`K/N`, or `merge of N`).
    pub shard: String,
    /// One row per island, in manifest order.
    pub islands: Vec<PositionedRow>,
}

impl AtlasRecord {
    /// The islands with `status`.
    pub fn count(&self, status: Status) -> usize {
        self.islands
            .iter()
            .filter(|r| r.row.status == status)
            .count()
    }

    /// The names of the failed islands, in manifest order.
    pub fn failed(&self) -> Vec<&str> {
        self.islands
            .iter()
            .filter(|r| r.row.status == Status::Failed)
            .map(|r| r.row.name.as_str())
            .collect()
    }

    /// The islands counted by how they ended, in one line.
    pub fn tally(&self) -> String {
        format!(
            "{} done, {} failed, {} planned only, {} missing",
            self.count(Status::Done),
            self.count(Status::Failed),
            self.count(Status::Planned),
            self.count(Status::Missing)
        )
    }
}

/// Writes atlas.json, summary.csv, islands.geojson and index.html into the locked atlas folder
/// atomically.
pub(super) fn write_atlas(lock: &OutputLock, record: &AtlasRecord) -> Result<(), AtlasError> {
    let dir = lock.target();
    let rows: Vec<IslandRow> = record.islands.iter().map(|p| p.row.clone()).collect();
    let islands = dir.join("islands");
    let coastlines: Vec<(IslandRow, serde_json::Value)> = rows
        .iter()
        .filter(|r| r.status == Status::Done)
        .filter_map(|r| {
            let path = islands.join(&r.slug).join("coastline.geojson");
            path.is_file()
                .then(|| read_json(&path).ok().map(|v| (r.clone(), v)))
                .flatten()
        })
        .collect();
    let geojson = islands_geojson(&coastlines);
    let exists = |slug: &str, file: &str| islands.join(slug).join(file).is_file();
    let title = format!("atoll atlas: {}", record.manifest);
    let html = index_html(&title, &rows, &exists);
    let csv = summary_csv(&rows);
    let mut out = StagedOutput::update_locked(lock)?;
    out.write("atlas.json", |w| {
        serde_json::to_writer_pretty(&mut *w, record)?;
        w.write_all(b"\n")
    })?;
    out.write("summary.csv", |w| w.write_all(csv.as_bytes()))?;
    out.write("islands.geojson", |w| {
        serde_json::to_writer(&mut *w, &geojson)?;
        w.write_all(b"\n")
    })?;
    out.write("index.html", |w| w.write_all(html.as_bytes()))?;
    out.commit()?;
    Ok(())
}

/// Copies a flat island folder into `target` (through a partial folder).
fn copy_island(from: &Path, target: &Path) -> Result<(), AtlasError> {
    let staged = StagedFolder::create(target)?;
    let entries = std::fs::read_dir(from).map_err(|source| AtlasError::Folder {
        what: "list",
        path: from.to_path_buf(),
        source,
    })?;
    for e in entries {
        let e = e?;
        let p = e.path();
        if p.is_file() {
            std::fs::copy(&p, staged.path().join(e.file_name()))
                .map_err(|source| AtlasError::Copy { path: p, source })?;
        }
    }
    staged.commit()?;
    Ok(())
}

/// Joins the atlas folders written by several shards into `out`: their island folders are
/// copied in (a done island wins over a failed one of the same slug) and the atlas files are
/// written from the joined rows, in manifest order. Returns the joined record.
pub fn merge_atlases(shards: &[PathBuf], out: &Path) -> Result<AtlasRecord, AtlasError> {
    // Every shard is read before the merged folder is touched: an unfinished shard leaves
    // nothing behind.
    if out.is_file() {
        return Err(AtlasError::NotAFolder {
            path: out.to_path_buf(),
        });
    }
    let mut records = Vec::with_capacity(shards.len());
    for shard in shards {
        let path = shard.join("atlas.json");
        if shard.is_dir() && !path.exists() {
            return Err(AtlasError::UnfinishedShard {
                path: shard.clone(),
            });
        }
        let record: AtlasRecord = serde_json::from_value(read_json(&path)?)
            .map_err(|source| AtlasError::NotARecord { path, source })?;
        records.push(record);
    }
    let lock = super::lock_atlas(out, "locking the merged atlas folder")?;
    let out_islands = out.join("islands");
    let mut merged: Vec<(PositionedRow, PathBuf)> = Vec::new();
    let mut manifests = Vec::new();
    for (shard, record) in shards.iter().zip(records) {
        if !manifests.contains(&record.manifest) {
            manifests.push(record.manifest.clone());
        }
        for p in record.islands {
            let src = shard.join("islands").join(&p.row.slug);
            match merged.iter_mut().find(|(q, _)| q.row.slug == p.row.slug) {
                Some(slot) => {
                    if slot.0.row.status != Status::Done && p.row.status == Status::Done {
                        *slot = (p, src);
                    }
                }
                None => merged.push((p, src)),
            }
        }
    }
    merged.sort_by(|a, b| {
        a.0.position
            .cmp(&b.0.position)
            .then(a.0.row.name.cmp(&b.0.row.name))
    });
    for (p, src) in &merged {
        let target = out_islands.join(&p.row.slug);
        let same = match (src.canonicalize(), target.canonicalize()) {
            (Ok(a), Ok(b)) => a == b,
            _ => false,
        };
        if src.is_dir() && !same {
            copy_island(src, &target)?;
        }
    }
    let record = AtlasRecord {
        atoll_version: crate::ATOLL_VERSION.to_string(),
        manifest: manifests.join(", "),
        shard: format!("merge of {}", shards.len()),
        islands: merged.into_iter().map(|(p, _)| p).collect(),
    };
    write_atlas(&lock, &record)?;
    Ok(record)
}
