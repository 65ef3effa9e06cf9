//! `atoll run` and `atoll measure` end to end on scenes from `atoll synth`: accuracy against the
//! scenes' truth, stability under thinning, the report's schema, and bad input.

mod common;

use common::{files_below, read_json, repo_root, Harness};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Scene size used by these tests: fewer, smaller frames than the default so each scene takes a
/// few seconds, at the same geometry (the orbit frames the island the same way).
const TEST_SCENE: [&str; 6] = ["--frames", "48", "--size", "960x540", "--seed", "7"];

/// Generates (once per test run) a scene under cargo's per-target temporary folder.
fn scene(name: &str, extra: &[&str]) -> PathBuf {
    let mut args = TEST_SCENE.to_vec();
    args.extend(extra);
    common::liberty_scene(name, &args)
}

macro_rules! shared_scene {
    ($fn_name:ident, $name:expr, $extra:expr) => {
        fn $fn_name() -> &'static Path {
            static CELL: OnceLock<PathBuf> = OnceLock::new();
            CELL.get_or_init(|| scene($name, $extra))
        }
    };
}

shared_scene!(noisy_scene, "noisy", &[]);
shared_scene!(
    clean_beach_scene,
    "clean-beach",
    &["--clean", "--shore-height", "0.3"]
);
shared_scene!(clean_seawall_scene, "clean-seawall", &["--clean"]);

/// Runs `atoll run` on a scene and returns the report.
fn run_scene(h: &Harness, scene: &Path, extra: &[&str]) -> serde_json::Value {
    let out = h.path("out");
    let mut args = vec![
        "run".to_string(),
        scene.display().to_string(),
        "--out".into(),
    ];
    args.push(out.display().to_string());
    args.push("-q".into());
    args.extend(extra.iter().map(|s| s.to_string()));
    h.atoll(&args).success();
    read_json(&out.join("report.json"))
}

fn truth_area_m2(scene: &Path) -> f64 {
    read_json(&scene.join("truth.json"))["areas"]["land_area_cells_m2"]
        .as_f64()
        .expect("truth area")
}

fn area(report: &serde_json::Value) -> f64 {
    report["area_m2"].as_f64().expect("area_m2")
}

fn relative_error(report: &serde_json::Value, scene: &Path) -> f64 {
    area(report) / truth_area_m2(scene) - 1.0
}

#[test]
fn clean_scene_area_within_one_percent() {
    let h = Harness::new();
    let scene = clean_beach_scene();
    let report = run_scene(&h, scene, &[]);
    let err = relative_error(&report, scene);
    assert!(
        err.abs() < 0.01,
        "clean scene area off by {:.2} %",
        err * 100.0
    );
    // A clean reconstruction aligns exactly.
    assert!(report["alignment"]["rmse_m"].as_f64().unwrap() < 0.01);
    assert_eq!(
        report["alignment"]["frames_dropped"]
            .as_array()
            .unwrap()
            .len(),
        0
    );
    // The paper's estimate is biased low on the thinned cloud (the e^-1 empty cells).
    let paper = report["area_paper_m2"].as_f64().unwrap() / truth_area_m2(scene) - 1.0;
    assert!(paper < -0.10, "paper's rule off by {:.1} %", paper * 100.0);
}

#[test]
fn clean_seawall_scene_area_within_three_percent() {
    // A 2 m vertical seawall adds points on the wall face at the shoreline; each stands for
    // land area (docs/method.md, "Known biases"): measured about +2 %.
    let h = Harness::new();
    let scene = clean_seawall_scene();
    let err = relative_error(&run_scene(&h, scene, &[]), scene);
    assert!(
        err.abs() < 0.03,
        "seawall scene area off by {:.2} %",
        err * 100.0
    );
}

#[test]
fn noisy_scene_area_within_five_percent_and_interval_is_sane() {
    let h = Harness::new();
    let scene = noisy_scene();
    let report = run_scene(&h, scene, &[]);
    let err = relative_error(&report, scene);
    assert!(
        err.abs() < 0.05,
        "noisy scene area off by {:.2} %",
        err * 100.0
    );
    let a = area(&report);
    let lo = report["area_interval_m2"][0].as_f64().unwrap();
    let hi = report["area_interval_m2"][1].as_f64().unwrap();
    assert!(lo < a && a < hi, "interval [{lo}, {hi}] around {a}");
    // The paper's rule with votes >= 3 is reported beside it, and the visibility rule keeps
    // fewer (sea) points than votes >= 3.
    let seg = &report["voting"];
    assert!(seg["points_island"].as_u64() < seg["points_island_paper"].as_u64());
    assert_eq!(seg["rule"], "visibility");
}

#[test]
fn area_is_stable_when_the_cloud_is_thinned() {
    // The same clean scene (same seed, same geometry) at 10 times the density and at the
    // default: the density-normalised estimate agrees within 1 %, the paper's does not need to.
    let h = Harness::new();
    let dense = scene(
        "thin-dense",
        &["--clean", "--shore-height", "0.3", "--keep", "0.5"],
    );
    let sparse = scene(
        "thin-sparse",
        &["--clean", "--shore-height", "0.3", "--keep", "0.05"],
    );
    let a_dense = area(&run_scene(&h, &dense, &[]));
    let a_sparse = area(&run_scene(&h, &sparse, &[]));
    let spread = (a_dense / a_sparse - 1.0).abs();
    assert!(
        spread < 0.01,
        "dense {a_dense:.0} m² vs sparse {a_sparse:.0} m²"
    );
}

#[test]
fn report_matches_its_schema() {
    let h = Harness::new();
    let report = run_scene(&h, noisy_scene(), &[]);
    let schema = read_json(&repo_root().join("schemas/report.schema.json"));
    let validator = jsonschema::validator_for(&schema).expect("the schema compiles");
    let errors: Vec<String> = validator
        .iter_errors(&report)
        .map(|e| e.to_string())
        .collect();
    assert!(
        errors.is_empty(),
        "report.json breaks its schema: {errors:#?}"
    );
    for key in [
        "area_m2",
        "area_interval_m2",
        "area_paper_m2",
        "cell_size_m",
        "mean_spacing_m",
    ] {
        assert!(report.get(key).is_some(), "{key} missing");
    }
    assert_eq!(report["atoll_version"], env!("CARGO_PKG_VERSION"));
    // A report that breaks the schema is caught (the check can fail).
    let mut broken = report.clone();
    broken["area_m2"] = serde_json::json!(-1.0);
    assert!(!validator.is_valid(&broken));
}

#[test]
fn measure_with_explicit_paths_matches_run() {
    let h = Harness::new();
    let scene = noisy_scene();
    let by_run = run_scene(&h, scene, &[]);
    let out = h.path("explicit");
    h.atoll([
        "measure".as_ref(),
        "--tracking".as_ref(),
        scene.join("footage/tracking.json").as_os_str(),
        "--reconstruction".as_ref(),
        scene.join("reconstruction").as_os_str(),
        "--masks".as_ref(),
        scene.join("masks").as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "-q".as_ref(),
    ])
    .success();
    let by_measure = read_json(&out.join("report.json"));
    assert_eq!(by_run["area_m2"], by_measure["area_m2"]);
    assert_eq!(by_run["area_paper_m2"], by_measure["area_paper_m2"]);
}

#[test]
fn paper_rule_can_be_the_headline() {
    let h = Harness::new();
    let report = run_scene(&h, noisy_scene(), &["--rule", "paper"]);
    assert_eq!(report["voting"]["rule"], "min_votes");
    assert!(report["voting"]["min_fraction"].is_null());
}

/// Copies a scene so a test can break it.
fn copy_scene(from: &Path, to: &Path) {
    for rel in files_below(from) {
        let target = to.join(&rel);
        std::fs::create_dir_all(target.parent().unwrap()).unwrap();
        std::fs::copy(from.join(&rel), target).unwrap();
    }
}

/// Runs `atoll run` expecting a failure: returns stderr after checking the exit code and that
/// no product was left in the output folder.
fn run_fails(h: &Harness, scene: &Path, extra: &[&str], code: i32) -> String {
    let out = h.path("out-fail");
    let mut args = vec![
        "run".to_string(),
        scene.display().to_string(),
        "--out".into(),
    ];
    args.push(out.display().to_string());
    args.extend(extra.iter().map(|s| s.to_string()));
    let run = h.atoll(&args);
    assert_eq!(run.code(), code, "stderr: {}", run.stderr());
    if out.exists() {
        assert!(
            files_below(&out).is_empty(),
            "left behind: {:?}",
            files_below(&out)
        );
    }
    let stderr = run.stderr();
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(stderr.trim().lines().count(), 1, "one line: {stderr}");
    stderr
}

#[test]
fn missing_mask_is_a_frame_count_error() {
    let h = Harness::new();
    let broken = h.path("scene");
    copy_scene(noisy_scene(), &broken);
    let masks = atoll::io::masks::list_masks(&broken.join("masks")).unwrap();
    std::fs::remove_file(masks.last().unwrap()).unwrap();
    let err = run_fails(&h, &broken, &[], 1);
    assert!(err.contains("frame counts disagree"), "{err}");
    assert!(err.contains("47 masks"), "{err}");
}

#[test]
fn truncated_cloud_names_the_file() {
    let h = Harness::new();
    let broken = h.path("scene");
    copy_scene(noisy_scene(), &broken);
    let ply = broken.join("reconstruction/pcd/combined_pcd.ply");
    let bytes = std::fs::read(&ply).unwrap();
    std::fs::write(&ply, &bytes[..bytes.len() / 2]).unwrap();
    let err = run_fails(&h, &broken, &[], 1);
    assert!(err.contains("combined_pcd.ply"), "{err}");
}

#[test]
fn blank_masks_explain_that_no_island_was_found() {
    let h = Harness::new();
    let broken = h.path("scene");
    copy_scene(noisy_scene(), &broken);
    for path in atoll::io::masks::list_masks(&broken.join("masks")).unwrap() {
        let m = atoll::io::masks::read_mask_file(&path).unwrap();
        let blank = atoll::method::mask::Mask::empty(m.width(), m.height());
        let file = std::fs::File::create(&path).unwrap();
        atoll::io::masks::write_mask(file, &blank).unwrap();
    }
    let err = run_fails(&h, &broken, &[], 1);
    assert!(err.contains("marks any island pixel"), "{err}");
    assert!(err.contains("masks"), "the masks folder is named: {err}");
}

#[test]
fn bad_options_are_usage_errors() {
    let h = Harness::new();
    let err = run_fails(&h, noisy_scene(), &["--min-fraction", "1.5"], 2);
    assert!(err.contains("--min-fraction"), "{err}");
    let err = run_fails(&h, noisy_scene(), &["--zbuffer-cell", "huge"], 2);
    assert!(err.contains("--zbuffer-cell"), "{err}");
    let run = h.atoll(["run", "--no-such-flag"]);
    assert_eq!(run.code(), 2);
    // The model stages' settings name their flags too, before any frame is read.
    for (args, want) in [
        (
            &["reconstruct", "--chunk", "30", "--overlap", "30"][..],
            "--overlap must be between 1 frame and the chunk's frames less one, got 30",
        ),
        (
            &["reconstruct", "--sample-ratio", "0"][..],
            "--sample-ratio must be in (0, 1], got 0",
        ),
        (
            &["segment", "--std", "0,1,1"][..],
            "--mean/--std must be a finite mean and a positive std per channel",
        ),
        (
            &[
                "segment",
                "--encoder",
                "e.onnx",
                "--decoder",
                "d.onnx",
                "--tracking",
                "t.json",
                "--prompt-min-score",
                "2",
            ][..],
            "--prompt-min-score must be between 0 and 1, got 2",
        ),
    ] {
        let mut argv: Vec<&str> = args.to_vec();
        argv.extend(["--frames", "nowhere", "--out", "o"]);
        if !args.contains(&"--encoder") {
            argv.extend(["--model", "m.onnx"]);
        }
        let run = h.atoll(argv);
        assert_eq!(run.code(), 2, "{args:?}: {}", run.stderr());
        assert!(run.stderr().contains(want), "{args:?}: {}", run.stderr());
    }
    // And the scene generator's, before anything is written.
    let outline = common::repo_root().join("samples/liberty/outline.geojson");
    let out = h.path("synth");
    for (flag, value, want) in [
        (
            "--frames",
            "0",
            "--frames must be between 1 and 100000, got 0",
        ),
        ("--piers", "5000", "--piers must be at most 1000, got 5000"),
        (
            "--tilt",
            "89",
            "--tilt must be between 5 and 85 degrees off nadir, got 89",
        ),
    ] {
        let run = h.atoll([
            "synth".as_ref(),
            outline.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
            flag.as_ref(),
            value.as_ref(),
        ]);
        assert_eq!(run.code(), 2, "{flag}: {}", run.stderr());
        assert!(run.stderr().contains(want), "{flag}: {}", run.stderr());
        assert!(!out.exists(), "nothing written");
    }
}

#[test]
fn missing_scene_and_unwritable_output_fail_cleanly() {
    let h = Harness::new();
    let err = run_fails(&h, &h.path("nowhere"), &[], 1);
    assert!(err.contains("nowhere"), "{err}");
    // The output folder is a file.
    let file = h.path("a-file");
    std::fs::write(&file, b"x").unwrap();
    let run = h.atoll([
        "run".as_ref(),
        noisy_scene().as_os_str(),
        "--out".as_ref(),
        file.as_os_str(),
    ]);
    assert_eq!(run.code(), 1);
    assert!(run.stderr().contains("a-file"), "{}", run.stderr());
    assert_eq!(std::fs::read(&file).unwrap(), b"x");
}

#[test]
fn shipped_sample_runs() {
    // The README's main command.
    let h = Harness::new();
    let sample = repo_root().join("samples/liberty");
    let report = run_scene(&h, &sample, &[]);
    let err = relative_error(&report, &sample);
    assert!(err.abs() < 0.05, "sample area off by {:.2} %", err * 100.0);
}

/// A copy of `base` whose masks `tests/SCRIPT` rewrote as `kind` (`None`: Python or its
/// libraries are missing, and the test is skipped unless CI requires them).
fn rewritten_masks(
    h: &Harness,
    base: &Path,
    script: &str,
    kind: &str,
    install: &str,
) -> Option<PathBuf> {
    let scene = h.path(&format!("scene-{kind}"));
    for sub in ["footage", "reconstruction"] {
        copy_scene(&base.join(sub), &scene.join(sub));
    }
    let script = repo_root().join("tests").join(script);
    let (source, masks) = (base.join("masks"), scene.join("masks"));
    let args = [
        script.to_str().unwrap(),
        source.to_str().unwrap(),
        masks.to_str().unwrap(),
        kind,
    ];
    common::external("python3", &args, install)?;
    Some(scene)
}

/// Masks rewritten by Pillow as segmenters and notebooks save them (`tests/pillow_masks.py`)
/// measure the same island as the binary masks they came from.
#[test]
fn masks_as_segmenters_write_them_measure_the_same_island() {
    let h = Harness::new();
    let base = noisy_scene();
    let reference = area(&run_scene(&h, base, &[]));
    for kind in ["jpeg", "soft", "rgba", "palette", "gray16", "ids"] {
        let Some(scene) = rewritten_masks(&h, base, "pillow_masks.py", kind, "PyPI pillow") else {
            return;
        };
        let got = area(&run_scene(&h, &scene, &[]));
        assert!(
            (got / reference - 1.0).abs() < 0.005,
            "{kind}: {got:.0} m² against {reference:.0} m² from the binary masks"
        );
    }
}

/// Instance masks as SAM's automatic generator (COCO run-length JSON, pycocotools) and
/// instance-segmentation tools (id PNGs) write them (`tests/instance_masks.py`): the island is
/// the instance at the orbit's point of interest; the sea, a neighbour and a nested part are
/// not. Each measures the island of the binary masks they came from.
#[test]
fn instance_masks_measure_the_instance_where_the_orbit_looks() {
    let h = Harness::new();
    let base = noisy_scene();
    let reference = area(&run_scene(&h, base, &[]));
    for kind in ["coco-frames", "coco-results", "coco-dataset", "ids"] {
        let install = "PyPI pycocotools, pillow";
        let Some(scene) = rewritten_masks(&h, base, "instance_masks.py", kind, install) else {
            return;
        };
        let extra: &[&str] = if kind == "ids" {
            &["--mask-instances"]
        } else {
            &[]
        };
        let got = area(&run_scene(&h, &scene, extra));
        assert!(
            (got / reference - 1.0).abs() < 0.005,
            "{kind}: {got:.0} m² against {reference:.0} m² from the binary masks"
        );
    }
}

/// Frames whose masks belong to another take (shifted a quarter of the frame, or blank) are
/// named in report.json and left out of the shore's vote; the headline stays.
#[test]
fn frames_whose_masks_disagree_are_left_out() {
    let h = Harness::new();
    let base = noisy_scene();
    let reference = area(&run_scene(&h, base, &[]));
    let scene = h.path("scene-bad-frames");
    copy_scene(base, &scene);
    let paths = atoll::io::masks::list_masks(&scene.join("masks")).unwrap();
    for (k, path) in paths.iter().enumerate() {
        if ![7, 19, 33].contains(&k) {
            continue;
        }
        let m = atoll::io::masks::read_mask_file(path).unwrap();
        let (w, hh) = (m.width() as usize, m.height() as usize);
        let bits: Vec<bool> = if k == 33 {
            vec![false; w * hh]
        } else {
            (0..w * hh)
                .map(|i| m.bits()[(i / w) * w + (i % w + w - w / 4) % w])
                .collect()
        };
        let bad = atoll::method::mask::Mask::new(m.width(), m.height(), bits).unwrap();
        atoll::io::masks::write_mask(std::fs::File::create(path).unwrap(), &bad).unwrap();
    }
    let r = run_scene(&h, &scene, &[]);
    let out: Vec<u64> = r["masks_left_out"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["frame"].as_u64().unwrap())
        .collect();
    assert_eq!(out, [7, 19, 33], "{}", r["masks_left_out"]);
    let got = area(&r);
    assert!(
        (got / reference - 1.0).abs() < 0.005,
        "{got:.0} against {reference:.0} m²"
    );
}

/// One camera pose of camera_poses.txt inverted (world-to-camera in a camera-to-world file):
/// the drift correction leaves that frame out instead of moving points by hundreds of metres
/// through it (before: +0.4 % on the sample, +20 % on another scene).
#[test]
fn an_inverted_pose_is_left_out_of_the_drift_correction() {
    let h = Harness::new();
    let base = noisy_scene();
    let reference = area(&run_scene(&h, base, &[]));
    let scene = h.path("scene-inverted-pose");
    copy_scene(base, &scene);
    let poses = scene.join("reconstruction/camera_poses.txt");
    let text = std::fs::read_to_string(&poses).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let k = 20;
    let v: Vec<f64> = lines[k]
        .split_whitespace()
        .map(|t| t.parse().unwrap())
        .collect();
    let m = nalgebra::Matrix4::from_row_slice(&v).try_inverse().unwrap();
    lines[k] = m
        .transpose()
        .iter()
        .map(|x| format!("{x:.9e}"))
        .collect::<Vec<_>>()
        .join(" ");
    std::fs::write(&poses, lines.join("\n") + "\n").unwrap();
    let r = run_scene(&h, &scene, &[]);
    assert_eq!(
        r["drift"]["frames_left_out"],
        serde_json::json!([k]),
        "{}",
        r["drift"]
    );
    assert!(r["drift"]["max_shift_m"].as_f64().unwrap() < 50.0);
    let got = area(&r);
    assert!(
        (got / reference - 1.0).abs() < 0.005,
        "{got:.0} against {reference:.0} m²"
    );
}
