use super::*;
use std::sync::atomic::AtomicUsize;

/// Counts the observer's calls.
#[derive(Default)]
struct Count {
    started: AtomicUsize,
    islands: AtomicUsize,
}

impl AtlasObserver for Count {
    fn started(&self, selected: usize, total: usize) {
        assert!(selected <= total);
        self.started.fetch_add(1, Ordering::SeqCst);
    }
    fn island(&self, _: usize, _: usize, _: &Entry, _: &IslandRow, _: bool) {
        self.islands.fetch_add(1, Ordering::SeqCst);
    }
}

#[test]
fn an_atlas_runs_in_process_and_records_every_island() {
    let tmp = tempfile::tempdir().unwrap();
    let manifest = tmp.path().join("atlas.csv");
    std::fs::write(
        &manifest,
        "name,scene,lat,lon\nPlanned,,-41.26,174.87\nGone,no-such-scene,,\n",
    )
    .unwrap();
    let dir = tmp.path().join("out");
    let count = Count::default();
    let config = AtlasConfig {
        jobs: 2,
        ..AtlasConfig::default()
    };
    let record = run_atlas(&manifest, &dir, &config, None, &count).unwrap();
    assert_eq!(count.started.load(Ordering::SeqCst), 1);
    assert_eq!(count.islands.load(Ordering::SeqCst), 2);
    let status: Vec<Status> = record.islands.iter().map(|p| p.row.status).collect();
    assert_eq!(status, [Status::Planned, Status::Failed]);
    assert_eq!(record.count(Status::Failed), 1);
    assert!(dir.join("islands/planned/orbit.esp").is_file());
    let failed = std::fs::read_to_string(dir.join("islands/gone/FAILED.txt")).unwrap();
    assert!(failed.contains("not a scene folder"), "{failed}");
    for file in ["atlas.json", "summary.csv", "islands.geojson", "index.html"] {
        assert!(dir.join(file).is_file(), "{file}");
    }
    // Merging the one shard gives the same rows.
    let merged_dir = tmp.path().join("merged");
    let merged = merge_atlases(&[dir], &merged_dir).unwrap();
    assert_eq!(merged.islands.len(), 2);
    assert!(merged_dir.join("islands/planned/PLANNED.json").is_file());
}

#[test]
fn a_missing_manifest_is_a_typed_error() {
    let tmp = tempfile::tempdir().unwrap();
    let err = run_atlas(
        &tmp.path().join("none.toml"),
        &tmp.path().join("out"),
        &AtlasConfig::default(),
        None,
        &crate::pipeline::Silent,
    )
    .unwrap_err();
    assert!(matches!(err, AtlasError::ReadManifest { .. }), "{err}");
    assert!(!tmp.path().join("out").exists());
}
