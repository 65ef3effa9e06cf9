//! report.json's `products.files` is the staged set itself: every file in the output folder is
//! listed (report.json aside) and every listed file exists (stac.rs checks stac.json's assets
//! against the same folder).

use super::clean_run;
use crate::common::read_json;
use std::collections::BTreeSet;
use std::path::Path;

/// The plain files of `dir` (no folders), by name.
fn folder_files(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| e.file_type().unwrap().is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect()
}

fn listed(report: &serde_json::Value) -> Vec<String> {
    report["products"]["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap().to_string())
        .collect()
}

#[test]
fn every_written_file_is_listed_and_every_listed_file_exists() {
    let (_, out) = clean_run();
    let report = read_json(&out.join("report.json"));
    let files = listed(&report);
    let on_disk = folder_files(out);
    let mut want: BTreeSet<String> = files.iter().cloned().collect();
    assert_eq!(want.len(), files.len(), "no file listed twice: {files:?}");
    want.insert("report.json".into());
    assert_eq!(on_disk, want, "the folder holds exactly the listed files");
    assert_eq!(files.last().map(String::as_str), Some("stac.json"));
    for f in &files {
        assert!(
            std::fs::metadata(out.join(f)).unwrap().len() > 0,
            "{f} is empty"
        );
    }
}
