//! No product names a folder of the machine it was made on: a run with an absolute scene path
//! and an absolute output folder writes the scene by its folder name alone.

use crate::common::{self, read_json, repo_root, Harness};
use std::path::{Path, PathBuf};

/// `path` and, where it differs, its canonical form (a temporary folder behind a symbolic link).
fn spellings(path: &Path) -> Vec<String> {
    let mut out = vec![path.display().to_string()];
    if let Ok(real) = path.canonicalize() {
        let real = real.display().to_string();
        if !out.contains(&real) {
            out.push(real);
        }
    }
    out
}

#[test]
fn an_absolute_scene_path_leaves_no_local_path_in_any_product() {
    let scene: PathBuf = common::small_scene("absolute-scene", 29);
    let h = Harness::new();
    let out = h.path("out");
    assert!(scene.is_absolute() && out.is_absolute());
    h.run_scene(&scene, &out, &[]);

    // The scene, the test's temporary folder and the checkout (the scene lies below it): none
    // may appear, in any file, text or binary.
    let mut needles = spellings(&scene);
    needles.extend(spellings(h.root()));
    needles.extend(spellings(&repo_root()));
    // A path of a few characters (a checkout at `/src`) could turn up by chance in the base64
    // of report.html's pictures: only paths long enough to mean the folder are looked for.
    needles.retain(|n| n.len() >= 8);
    assert!(needles.len() >= 2, "{needles:?}");
    let files = common::files_below(&out);
    let text_ext = [
        ".json", ".geojson", ".html", ".qgs", ".qml", ".xml", ".prj", ".txt", ".csv", ".pgw",
    ];
    let texts = files
        .iter()
        .filter(|f| text_ext.iter().any(|e| f.ends_with(e)))
        .count();
    for want in [
        "report.json",
        "stac.json",
        "coastline.geojson",
        "report.html",
        "atoll.qgs",
    ] {
        assert!(files.iter().any(|f| f == want), "{want} in {files:?}");
    }
    assert!(texts >= 9, "{files:?}");
    for f in &files {
        let bytes = std::fs::read(out.join(f)).unwrap();
        let text = String::from_utf8_lossy(&bytes);
        for needle in &needles {
            assert!(!text.contains(needle.as_str()), "{f} names {needle}");
        }
    }

    // The scene by its folder name; the inputs from that name down.
    let name = scene.file_name().unwrap().to_str().unwrap();
    let coast = read_json(&out.join("coastline.geojson"));
    assert_eq!(coast["features"][0]["properties"]["source_scene"], name);
    let stac = read_json(&out.join("stac.json"));
    assert_eq!(stac["properties"]["atoll:source_scene"], name);
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains(&format!("from scene <strong>{name}</strong>")));
    let report = read_json(&out.join("report.json"));
    let inputs = &report["inputs"];
    assert_eq!(inputs["masks"]["path"], format!("{name}/masks"));
    assert_eq!(
        inputs["reconstruction"]["path"],
        format!("{name}/reconstruction")
    );
    let tracking = inputs["tracking"]["path"].as_str().unwrap();
    assert!(
        tracking.starts_with(&format!("{name}/footage/")),
        "{tracking}"
    );
}

#[test]
fn a_relative_scene_path_is_kept_as_given() {
    let scene = common::small_scene("relative-scene", 30);
    let h = Harness::new();
    // The scene copied below the harness's folder, named from there.
    let copy = h.path("scenes/islet");
    for f in common::files_below(&scene) {
        let to = copy.join(&f);
        std::fs::create_dir_all(to.parent().unwrap()).unwrap();
        std::fs::copy(scene.join(&f), to).unwrap();
    }
    h.run_scene(Path::new("scenes/islet"), Path::new("out"), &[]);
    let report = read_json(&h.path("out/report.json"));
    assert_eq!(report["inputs"]["masks"]["path"], "scenes/islet/masks");
    let coast = read_json(&h.path("out/coastline.geojson"));
    assert_eq!(coast["features"][0]["properties"]["source_scene"], "islet");
}
