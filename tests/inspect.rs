//! `atoll inspect` driven through the real binary, on the sample scene, a broken copy of a small
//! scene and hand-written Google Earth Studio projects (tests/corpus/inspect, written from the
//! facts in docs/acquisition.md: a logarithmic 2020 project, a 1,080°-wide longitude range).

mod common;

use common::{repo_root, small_scene, Harness};

fn json_of(text: &str) -> serde_json::Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("{e}: {text}"))
}

#[test]
fn sample_scene_parts_agree() {
    let h = Harness::new();
    let scene = repo_root().join("samples/liberty");
    let run = h.atoll(["inspect".as_ref(), scene.as_os_str()]).success();
    let text = run.stdout();
    for line in [
        "scene folder",
        "frames:           90 at 30 fps (2.97 s), render 1920×1080",
        "orbit radius:     498.6 m",
        "camera altitude:  356.6 m",
        "where the lines of sight meet",
        "field of view:    40.00° vertical",
        "90 poses",
        "masks:            90 images (90 at 1920×1080); 0 blank, 0 full; polarity island where \
         the orbit looks",
        "ok   frame counts",
        "ok   field of view",
    ] {
        assert!(text.contains(line), "{line}: {text}");
    }
    let doc = json_of(
        &h.atoll(["inspect".as_ref(), scene.as_os_str(), "--json".as_ref()])
            .success()
            .stdout(),
    );
    assert_eq!(doc["kind"], "scene");
    assert_eq!(doc["orbit"]["frames"], 90);
    assert_eq!(doc["reconstruction"]["poses"], 90);
    let checks = doc["checks"].as_array().unwrap();
    assert_eq!(checks.len(), 3);
    assert!(checks.iter().all(|c| c["ok"] == true), "{checks:?}");
    let poi = &doc["orbit"]["point_of_interest"];
    assert!(
        (poi["latitude_deg"].as_f64().unwrap() - 40.68986).abs() < 1e-4,
        "{poi}"
    );
}

/// Masks inverted (island 0, sea 255) and partly blank are seen before a run: their kind,
/// the blank frames and the polarity gate's verdict.
#[test]
fn inspect_reports_the_masks_kind_blank_frames_and_polarity() {
    let h = Harness::new();
    let sample = repo_root().join("samples/liberty");
    let scene = h.path("scene");
    std::fs::create_dir_all(scene.join("masks")).unwrap();
    for part in [
        "footage/tracking.json",
        "reconstruction/camera_poses.txt",
        "reconstruction/intrinsic.txt",
        "reconstruction/pcd/combined_pcd.ply",
    ] {
        let to = scene.join(part);
        std::fs::create_dir_all(to.parent().unwrap()).unwrap();
        std::fs::copy(sample.join(part), to).unwrap();
    }
    let mut names: Vec<_> = std::fs::read_dir(sample.join("masks"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    names.sort();
    let write = |invert: bool, blank: &[usize]| {
        for (i, p) in names.iter().enumerate() {
            let m = atoll::io::masks::read_mask_file(p).unwrap();
            let bits: Vec<bool> = m
                .bits()
                .iter()
                .map(|b| *b != invert && !blank.contains(&i))
                .collect();
            let out = atoll::method::mask::Mask::new(m.width(), m.height(), bits).unwrap();
            let file =
                std::fs::File::create(scene.join("masks").join(p.file_name().unwrap())).unwrap();
            atoll::io::masks::write_mask(file, &out).unwrap();
        }
    };
    write(false, &[4, 40]);
    let run = h.atoll(["inspect", "scene"]).success();
    assert!(
        run.stdout()
            .contains("90 images (90 at 1920×1080); 2 blank"),
        "{}",
        run.stdout()
    );
    assert!(
        run.stdout()
            .contains("ok   mask content: 2 of 90 masks mark no island (frames 4, 40)"),
        "{}",
        run.stdout()
    );
    write(true, &[]);
    let run = h.atoll(["inspect", "scene", "--json"]);
    assert_eq!(run.code(), 1, "{}", run.stderr());
    let doc = json_of(&run.stdout());
    assert_eq!(doc["masks"]["kind"], "images");
    assert!(
        doc["masks"]["polarity"]
            .as_str()
            .unwrap()
            .contains("look inverted"),
        "{doc}"
    );
    assert!(run.stderr().contains("(mask content)"), "{}", run.stderr());
}

#[test]
fn a_scene_whose_parts_disagree_is_refused_naming_the_check() {
    let scene = small_scene("inspect_disagree", 11);
    let h = Harness::new();
    let copy = h.path("scene");
    for part in ["footage", "reconstruction", "masks"] {
        std::fs::create_dir_all(copy.join(part)).unwrap();
        for entry in std::fs::read_dir(scene.join(part)).unwrap() {
            let entry = entry.unwrap();
            if entry.file_type().unwrap().is_file() {
                std::fs::copy(entry.path(), copy.join(part).join(entry.file_name())).unwrap();
            } else {
                let sub = copy.join(part).join(entry.file_name());
                std::fs::create_dir_all(&sub).unwrap();
                for f in std::fs::read_dir(entry.path()).unwrap() {
                    let f = f.unwrap();
                    std::fs::copy(f.path(), sub.join(f.file_name())).unwrap();
                }
            }
        }
    }
    let mut masks: Vec<_> = std::fs::read_dir(copy.join("masks"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
        .collect();
    masks.sort();
    std::fs::remove_file(masks.last().unwrap()).unwrap();
    let run = h.atoll(["inspect", "scene"]);
    assert_eq!(run.code(), 1, "{}", run.stderr());
    assert!(
        run.stdout().contains("FAIL frame counts"),
        "{}",
        run.stdout()
    );
    assert!(
        run.stderr()
            .contains("the scene's parts disagree (frame counts)"),
        "{}",
        run.stderr()
    );
    // --json still prints the document.
    let run = h.atoll(["inspect", "scene", "--json"]);
    assert_eq!(run.code(), 1);
    assert_eq!(json_of(&run.stdout())["checks"][0]["ok"], false);
}

#[test]
fn real_ges_projects_decode_logarithmic_altitude_and_wide_longitudes() {
    let h = Harness::new();
    let corpus = repo_root().join("tests/corpus/inspect");
    let doc = json_of(
        &h.atoll([
            "inspect".as_ref(),
            corpus.join("logarithmic_2020.esp").as_os_str(),
            "--json".as_ref(),
        ])
        .success()
        .stdout(),
    );
    assert_eq!(doc["project"]["model_version"], 16);
    assert_eq!(doc["project"]["logarithmic_altitude"], true);
    // About 240 m, not the 28,294 km a linear reading gives.
    let alt = doc["orbit"]["altitude_m"]["mean"].as_f64().unwrap();
    assert!((alt - 242.0).abs() < 2.0, "{alt}");
    assert_eq!(doc["orbit"]["frames"], 151);
    assert!((doc["orbit"]["duration_s"].as_f64().unwrap() - 5.0).abs() < 1e-9);
    let text = h
        .atoll([
            "inspect".as_ref(),
            corpus.join("wide_longitude_v17.esp").as_os_str(),
        ])
        .success()
        .stdout();
    for line in [
        "modelVersion 17, linear altitude",
        "49 at 24 fps (2.00 s), render 1080×1920",
        "orbit centre:     16.850000 S, 180.000000 E",
        "orbit radius:     271.9 m (from 0.0 to 532.9 m)",
        "point of interest: 16.860000 S, 180.000000 E",
        "field of view:    35.00° vertical",
    ] {
        assert!(text.contains(line), "{line}: {text}");
    }
}

#[test]
fn unknown_and_broken_inputs_are_refused_readably() {
    let h = Harness::new();
    std::fs::write(h.path("notes.txt"), "hello").unwrap();
    std::fs::write(h.path("bad.json"), "{\"width\": 3}").unwrap();
    std::fs::write(h.path("bad.esp"), "{\"modelVersion\": 18}").unwrap();
    std::fs::create_dir(h.path("empty")).unwrap();
    for (path, expected) in [
        (
            "notes.txt",
            "not a Google Earth Studio project (.esp), tracking export (.json)",
        ),
        ("missing", "missing: no such file or folder"),
        (
            "empty",
            "scene folder (footage/tracking.json, reconstruction/, masks/)",
        ),
        (
            "bad.json",
            "bad.json: invalid Google Earth Studio tracking JSON",
        ),
        (
            "bad.esp",
            "bad.esp: invalid Google Earth Studio project (.esp)",
        ),
    ] {
        let run = h.atoll(["inspect", path]);
        assert_eq!(run.code(), 1, "{path}");
        assert!(run.stderr().contains(expected), "{path}: {}", run.stderr());
        assert!(!run.stderr().contains("panicked"), "{}", run.stderr());
    }
}
