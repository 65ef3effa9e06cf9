//! Inputs that do not fit together are refused (exit 1, one line naming the cause) instead of
//! giving an area: each test damages one input of a copy of the shipped sample.

mod common;

use common::{read_json, repo_root, Harness};
use std::path::{Path, PathBuf};

/// A copy of samples/liberty in the test's folder.
fn sample_copy(h: &Harness) -> PathBuf {
    let dst = h.path("scene");
    copy_dir(&repo_root().join("samples/liberty"), &dst);
    dst
}

fn copy_dir(src: &Path, dst: &Path) {
    std::fs::create_dir_all(dst).unwrap();
    for e in std::fs::read_dir(src).unwrap() {
        let e = e.unwrap();
        let to = dst.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &to);
        } else {
            std::fs::copy(e.path(), to).unwrap();
        }
    }
}

/// Rewrites the scene's tracking export through `edit`.
fn edit_tracking(scene: &Path, edit: impl FnOnce(&mut serde_json::Value)) {
    let path = scene.join("footage/tracking.json");
    let mut t = read_json(&path);
    edit(&mut t);
    std::fs::write(&path, serde_json::to_vec(&t).unwrap()).unwrap();
}

/// Rewrites camera_poses.txt line by line through `edit` (the 16 numbers of each row).
fn edit_poses(scene: &Path, edit: impl FnOnce(Vec<Vec<f64>>) -> Vec<Vec<f64>>) {
    let path = scene.join("reconstruction/camera_poses.txt");
    let rows: Vec<Vec<f64>> = std::fs::read_to_string(&path)
        .unwrap()
        .lines()
        .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
        .collect();
    let text: String = edit(rows)
        .iter()
        .map(|r| {
            let line: Vec<String> = r.iter().map(|x| format!("{x:e}")).collect();
            line.join(" ") + "\n"
        })
        .collect();
    std::fs::write(&path, text).unwrap();
}

/// Runs `atoll run` on the scene and returns it, with `--out` inside the test folder.
fn run(h: &Harness, scene: &Path, extra: &[&str]) -> common::Run {
    let mut args = vec![
        "run".to_string(),
        scene.display().to_string(),
        "--out".into(),
        h.path("out").display().to_string(),
        "--quiet".into(),
        "--no-products".into(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    h.atoll(&args)
}

fn assert_refused(r: &common::Run, needles: &[&str]) {
    let err = r.stderr();
    assert_eq!(r.code(), 1, "{err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    for n in needles {
        assert!(err.contains(n), "{n:?} not in {err}");
    }
}

#[test]
fn the_sample_passes_every_check_and_reports_them() {
    let h = Harness::new();
    let scene = sample_copy(&h);
    run(&h, &scene, &[]).success();
    let c = &read_json(&h.path("out/report.json"))["consistency"];
    assert!(c["alignment_rmse_fraction"].as_f64().unwrap() < 0.01, "{c}");
    assert!(c["rotation_max_deg"].as_f64().unwrap() < 1.0, "{c}");
    let fov = c["fov_vertical_deg"].as_array().unwrap();
    assert!(
        (fov[0].as_f64().unwrap() - fov[1].as_f64().unwrap()).abs() < 0.5,
        "{c}"
    );
    assert_eq!(c["accepted_failures"].as_array().unwrap().len(), 0);
}

#[test]
fn poses_shuffled_between_frames_are_a_poor_alignment() {
    let h = Harness::new();
    let scene = sample_copy(&h);
    edit_poses(&scene, |rows| {
        // A fixed shuffle: frame i gets the pose of frame 7·i mod 90. (A cyclic shift would
        // not do: on a circular orbit it is a rotation of the whole scene, see consistency.rs.)
        (0..rows.len())
            .map(|i| rows[7 * i % rows.len()].clone())
            .collect()
    });
    let r = run(&h, &scene, &[]);
    assert_refused(
        &r,
        &[
            "does not fit the tracked cameras",
            "of the orbit radius",
            "--accept-poor-alignment",
        ],
    );
}

#[test]
fn a_poor_alignment_can_be_accepted_and_is_recorded() {
    let h = Harness::new();
    let scene = sample_copy(&h);
    // Tracked altitudes off by ±40 m, alternately: an RMSE of 8 % of the orbit radius, while
    // the reconstruction itself (poses and cloud) stays consistent and measurable.
    edit_tracking(&scene, |t| {
        for (i, f) in t["cameraFrames"]
            .as_array_mut()
            .unwrap()
            .iter_mut()
            .enumerate()
        {
            let alt = f["coordinate"]["altitude"].as_f64().unwrap();
            let step = if i % 2 == 0 { 40.0 } else { -40.0 };
            f["coordinate"]["altitude"] = serde_json::json!(alt + step);
        }
    });
    assert_refused(&run(&h, &scene, &[]), &["does not fit the tracked cameras"]);
    // On request the run goes on, and the report says what was accepted.
    run(&h, &scene, &["--accept-poor-alignment"]).success();
    let c = &read_json(&h.path("out/report.json"))["consistency"];
    let accepted = c["accepted_failures"].as_array().unwrap();
    assert!(!accepted.is_empty(), "{c}");
    assert!(
        accepted[0].as_str().unwrap().contains("does not fit"),
        "{c}"
    );
}

#[test]
fn tracking_frames_in_reverse_order_are_refused() {
    let h = Harness::new();
    let scene = sample_copy(&h);
    edit_tracking(&scene, |t| {
        t["cameraFrames"].as_array_mut().unwrap().reverse();
    });
    let r = run(&h, &scene, &[]);
    assert_refused(
        &r,
        &["cameras are turned", "in 90 of 90 frames", "frames 0, 1, 2"],
    );
}

#[test]
fn a_field_of_view_other_than_the_reconstructions_is_refused() {
    let h = Harness::new();
    let scene = sample_copy(&h);
    edit_tracking(&scene, |t| {
        for f in t["cameraFrames"].as_array_mut().unwrap() {
            f["fovVertical"] = serde_json::json!(179.0);
        }
    });
    let r = run(&h, &scene, &[]);
    assert_refused(&r, &["vertical field of view 179.00°", "40.00°"]);
}

#[test]
fn world_to_camera_poses_are_refused() {
    let h = Harness::new();
    let scene = sample_copy(&h);
    edit_poses(&scene, |rows| {
        rows.iter()
            .map(|r| {
                let m = nalgebra::Matrix4::from_row_slice(r);
                let inv = m.try_inverse().unwrap();
                inv.transpose().as_slice().to_vec()
            })
            .collect()
    });
    let r = run(&h, &scene, &[]);
    assert_refused(&r, &["camera_poses.txt", "world-to-camera"]);
}

#[test]
fn a_cloud_that_no_camera_sees_is_named_as_such() {
    let h = Harness::new();
    let scene = sample_copy(&h);
    let ply = scene.join("reconstruction/pcd/combined_pcd.ply");
    let file = std::io::BufReader::new(std::fs::File::open(&ply).unwrap());
    let mut cloud = atoll::io::ply::read_ply(file).unwrap();
    // Far behind every camera: a kilometre-scale shift in reconstruction units.
    for p in &mut cloud.positions {
        p[2] += 1e5;
    }
    let mut out = Vec::new();
    atoll::io::ply::write_ply(&mut out, &cloud).unwrap();
    std::fs::write(&ply, out).unwrap();
    let r = run(&h, &scene, &[]);
    assert_refused(
        &r,
        &["does not lie where the cameras look", "camera_poses.txt"],
    );
}

/// Moves the sample's cloud by `shift` (reconstruction units) and writes it back.
fn move_cloud(scene: &Path, shift: [f32; 3]) {
    let ply = scene.join("reconstruction/pcd/combined_pcd.ply");
    let file = std::io::BufReader::new(std::fs::File::open(&ply).unwrap());
    let mut cloud = atoll::io::ply::read_ply(file).unwrap();
    for p in &mut cloud.positions {
        for (v, d) in p.iter_mut().zip(shift) {
            *v += d;
        }
    }
    let mut out = Vec::new();
    atoll::io::ply::write_ply(&mut out, &cloud).unwrap();
    std::fs::write(&ply, out).unwrap();
}

#[test]
fn a_cloud_beside_the_view_is_the_clouds_fault_not_the_masks() {
    let h = Harness::new();
    let scene = sample_copy(&h);
    // Still in view of the cameras, hundreds of metres off the island: the masks cannot agree
    // through it, but the cloud is what is wrong.
    move_cloud(&scene, [3000.0, 0.0, 0.0]);
    let started = std::time::Instant::now();
    let r = run(&h, &scene, &[]);
    assert_refused(
        &r,
        &[
            "does not lie where the cameras look",
            "m from the orbit's centre",
        ],
    );
    assert!(!r.stderr().contains("masks"), "{}", r.stderr());
    assert!(started.elapsed().as_secs() < 20, "refused in seconds");
}

/// Writes `footage/orbit.esp` for the scene: a keyframe at every tracked camera position, as
/// atoll's own plan writes them.
fn write_project(scene: &Path) {
    use atoll::io::esp::{CameraTracks, EspProject, Interpolation, Keyframe, Track};
    let tracking =
        atoll::io::ges::read_tracking_file(&scene.join("footage/tracking.json")).unwrap();
    let n = tracking.frames.len();
    let track = |f: &dyn Fn(&atoll::method::geodesy::Geodetic) -> f64| Track {
        value: f(&tracking.frames[0].coordinate),
        interpolation: Interpolation::Linear,
        keyframes: (0..n)
            .map(|i| Keyframe {
                time: i as f64 / (n - 1) as f64,
                value: f(&tracking.frames[i].coordinate),
            })
            .collect(),
    };
    let project = EspProject {
        model_version: atoll::io::esp::MODEL_VERSION,
        name: "liberty".into(),
        frame_rate: 30.0,
        width: tracking.width,
        height: tracking.height,
        duration_frames: (n - 1) as u32,
        camera: CameraTracks {
            longitude_deg: track(&|g| g.longitude_deg),
            latitude_deg: track(&|g| g.latitude_deg),
            altitude_m: track(&|g| g.height_m),
            poi: None,
            pan_deg: None,
            tilt_deg: None,
            fov_deg: None,
        },
    };
    let file = std::fs::File::create(scene.join("footage/orbit.esp")).unwrap();
    atoll::io::esp::write_esp(file, &project).unwrap();
}

#[test]
fn tracking_shifted_against_the_project_is_refused_and_a_fit_is_reported() {
    let h = Harness::new();
    let scene = sample_copy(&h);
    write_project(&scene);
    let r = run(&h, &scene, &[]);
    assert_eq!(r.code(), 0, "{}", r.stderr());
    let report = read_json(&h.path("out/report.json"));
    let project = &report["consistency"]["project"];
    assert_eq!(project["best_shift_frames"], 0, "{project}");
    assert!(
        project["median_distance_m"].as_f64().unwrap() < 0.01,
        "{project}"
    );

    // Tracking frames rotated by 5 along the closed orbit: the Sim(3) and the masks absorb
    // it (a rotated world), the project does not.
    edit_tracking(&scene, |t| {
        t["cameraFrames"].as_array_mut().unwrap().rotate_left(5);
    });
    let started = std::time::Instant::now();
    let r = run(&h, &scene, &[]);
    assert_refused(&r, &["tracking.json", "orbit.esp", "frame i+5", "shifted"]);
    assert!(started.elapsed().as_secs() < 20, "refused in seconds");
}

/// The second half of the masks listed 5 frames off (a listing that slipped part way): the
/// masks still agree in the main, but disagree over a band along the coast far wider than
/// noise makes it; refused in seconds, and measured (recorded) with --accept-poor-masks.
#[test]
fn masks_listed_some_frames_off_for_half_the_sequence_are_refused() {
    let h = Harness::new();
    let scene = sample_copy(&h);
    let dir = scene.join("masks");
    let mut names: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    names.sort();
    let bytes: Vec<Vec<u8>> = names.iter().map(|p| std::fs::read(p).unwrap()).collect();
    let (n, half) = (names.len(), names.len() / 2);
    for (i, name) in names.iter().enumerate().skip(half) {
        let from = half + (i - half + 5) % (n - half);
        std::fs::write(name, &bytes[from]).unwrap();
    }
    let started = std::time::Instant::now();
    let r = run(&h, &scene, &[]);
    assert_refused(&r, &["masks", "disagree over a band", "px"]);
    assert!(started.elapsed().as_secs() < 20, "refused in seconds");
    let r = run(&h, &scene, &["--accept-poor-masks"]);
    assert_eq!(r.code(), 0, "{}", r.stderr());
    let report = read_json(&h.path("out/report.json"));
    let band = report["consistency"]["split_band"]["width_px"]
        .as_f64()
        .unwrap();
    assert!(band > 20.0, "{band}");
    let accepted = report["consistency"]["accepted_failures"]
        .as_array()
        .unwrap();
    assert!(
        accepted
            .iter()
            .any(|a| a.as_str().unwrap().contains("band")),
        "{accepted:?}"
    );
}
