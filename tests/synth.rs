//! `atoll synth` end to end: the scene folder parses with atoll's own readers, a clean scene's
//! similarity is recovered exactly, masks and reconstruction agree, and seeds are deterministic.

mod common;

use atoll::io::ges::read_tracking_file;
use atoll::io::masks::{list_masks, read_mask_file};
use atoll::io::pilong::read_reconstruction_dir;
use atoll::method::align::umeyama;
use atoll::method::geodesy::{Geodetic, LocalFrame};
use common::{files_below, read_json, Harness};
use nalgebra::{Matrix3, Vector3};
use std::path::Path;

/// An irregular island of about 300 m × 220 m at 41.26° S (southern hemisphere on purpose),
/// with a pond (a hole), as a GeoJSON Feature in lon/lat.
fn write_outline(h: &Harness) -> std::path::PathBuf {
    let (lon0, lat0): (f64, f64) = (174.8662, -41.2606);
    let m_lat = 1.0 / 111_130.0;
    let m_lon = m_lat / lat0.to_radians().cos();
    let ring = |pts: &[(f64, f64)]| {
        let mut v: Vec<String> = pts
            .iter()
            .map(|(x, y)| format!("[{:.9}, {:.9}]", lon0 + x * m_lon, lat0 + y * m_lat))
            .collect();
        v.push(v[0].clone());
        format!("[{}]", v.join(", "))
    };
    let outer = ring(&[
        (-150.0, -60.0),
        (-90.0, -110.0),
        (10.0, -100.0),
        (120.0, -70.0),
        (150.0, 10.0),
        (100.0, 90.0),
        (20.0, 110.0),
        (-60.0, 80.0),
        (-130.0, 40.0),
    ]);
    let pond = ring(&[(30.0, -20.0), (30.0, 10.0), (60.0, 10.0), (60.0, -20.0)]);
    let text = format!(
        r#"{{"type": "Feature", "properties": {{"name": "test island"}},
            "geometry": {{"type": "Polygon", "coordinates": [{outer}, {pond}]}}}}"#
    );
    let path = h.path("island.geojson");
    std::fs::write(&path, text).expect("outline written");
    path
}

const SMALL: [&str; 8] = common::SMALL_SCENE;

fn synth(h: &Harness, out: &str, extra: &[&str]) {
    let outline = write_outline(h);
    let mut args = vec![
        "synth".to_string(),
        outline.display().to_string(),
        "--out".into(),
        out.into(),
    ];
    args.extend(SMALL.iter().map(|s| s.to_string()));
    args.extend(extra.iter().map(|s| s.to_string()));
    h.atoll(&args).success();
}

fn sim_from_truth(t: &serde_json::Value) -> (f64, Matrix3<f64>, Vector3<f64>) {
    let s = &t["enu_to_reconstruction"];
    let r = Matrix3::from_fn(|i, j| s["rotation"][i][j].as_f64().unwrap());
    let tr = Vector3::from_fn(|i, _| s["translation"][i].as_f64().unwrap());
    (s["scale"].as_f64().unwrap(), r, tr)
}

fn origin(t: &serde_json::Value) -> LocalFrame {
    let o = &t["origin"];
    LocalFrame::new(Geodetic {
        latitude_deg: o["latitude_deg"].as_f64().unwrap(),
        longitude_deg: o["longitude_deg"].as_f64().unwrap(),
        height_m: o["height_m"].as_f64().unwrap(),
    })
}

#[test]
fn clean_scene_parses_and_its_similarity_is_recovered_exactly() {
    let h = Harness::new();
    synth(&h, "scene", &["--clean", "--seed", "5"]);
    let dir = h.path("scene");
    let truth = read_json(&dir.join("truth.json"));
    let tracking = read_tracking_file(&dir.join("footage/tracking.json")).unwrap();
    let rec = read_reconstruction_dir(&dir.join("reconstruction")).unwrap();
    let masks = list_masks(&dir.join("masks")).unwrap();
    assert_eq!(tracking.frames.len(), 24);
    assert_eq!((tracking.width, tracking.height), (480, 270));
    assert_eq!(rec.poses.len(), 24);
    assert_eq!(rec.intrinsics.as_ref().map(Vec::len), Some(24));
    assert_eq!(masks.len(), 24);
    assert_eq!(truth["model_size"], serde_json::json!([126, 70]));
    assert_eq!(
        truth["points"]["kept"].as_u64().unwrap() as usize,
        rec.cloud.len()
    );
    assert!(rec.cloud.len() > 10_000, "{}", rec.cloud.len());
    assert!(truth["command_line"]
        .as_str()
        .unwrap()
        .starts_with("atoll synth "));

    // Areas: the pond is excluded; raster, planar and geodesic agree.
    let a = &truth["areas"];
    let planar = a["outline_planar_area_m2"].as_f64().unwrap();
    let cells = a["land_area_cells_m2"].as_f64().unwrap();
    let geodesic = a["outline_geodesic_area_m2"].as_f64().unwrap();
    assert!(planar > 40_000.0 && planar < 70_000.0, "{planar}");
    assert!(
        (cells - planar).abs() / planar < 0.01,
        "{cells} vs {planar}"
    );
    assert!(
        (geodesic - planar).abs() / planar < 1e-3,
        "{geodesic} vs {planar}"
    );

    // Umeyama from reconstructed camera centres to the true ENU centres (from tracking.json)
    // recovers the inverse of the recorded similarity to rounding.
    let frame = origin(&truth);
    let cams = tracking.cameras_enu(&frame);
    let src: Vec<Vector3<f64>> = rec.poses.iter().map(|p| p.centre).collect();
    let dst: Vec<Vector3<f64>> = cams.iter().map(|c| c.pose.centre).collect();
    let fit = umeyama(&src, &dst).unwrap();
    let (s, r, t) = sim_from_truth(&truth);
    assert!(
        (fit.scale * s - 1.0).abs() < 1e-7,
        "{} vs {}",
        fit.scale,
        1.0 / s
    );
    assert!((fit.rotation - r.transpose()).norm() < 1e-7);
    for (x, y) in src.iter().zip(&dst) {
        assert!(
            (fit.apply(x) - y).norm() < 1e-5,
            "residual {}",
            (fit.apply(x) - y).norm()
        );
    }
    // Poses rotate with the similarity too: rotation_rec = R · rotation_enu.
    for (p, c) in rec.poses.iter().zip(&cams) {
        assert!((r.transpose() * p.rotation - c.pose.rotation).norm() < 1e-7);
    }

    // Land points project inside the masks of the frames that see them.
    let masks: Vec<_> = masks.iter().map(|p| read_mask_file(p).unwrap()).collect();
    assert!(masks.iter().all(|m| (m.width(), m.height()) == (480, 270)));
    let inv = |q: &[f32; 3]| {
        r.transpose() * (Vector3::new(f64::from(q[0]), f64::from(q[1]), f64::from(q[2])) - t) / s
    };
    let (mut seen, mut inside, mut land_points) = (0u64, 0u64, 0u64);
    for q in rec.cloud.positions.iter().step_by(7) {
        let p = inv(q);
        if p.z < 1.0 {
            continue; // sea (z = 0); land starts at the 2 m shore height
        }
        land_points += 1;
        for (cam, mask) in cams.iter().zip(&masks) {
            if let Some((u, v, _)) = cam.project(&p, 1.0) {
                seen += 1;
                inside += u64::from(mask.get(u, v));
            }
        }
    }
    assert!(land_points > 1000, "{land_points}");
    let share = inside as f64 / seen as f64;
    assert!(
        share >= 0.99,
        "{inside} of {seen} land projections inside the masks ({share})"
    );
}

#[test]
fn same_seed_same_bytes_and_other_seed_differs() {
    let h = Harness::new();
    synth(
        &h,
        "a",
        &["--buildings", "3", "--piers", "1", "--frames-rgb"],
    );
    synth(
        &h,
        "b",
        &["--buildings", "3", "--piers", "1", "--frames-rgb"],
    );
    synth(
        &h,
        "c",
        &[
            "--buildings",
            "3",
            "--piers",
            "1",
            "--frames-rgb",
            "--seed",
            "99",
        ],
    );
    let (a, b, c) = (h.path("a"), h.path("b"), h.path("c"));
    let files = files_below(&a);
    assert_eq!(files, files_below(&b));
    assert!(
        files.iter().any(|f| f.starts_with("footage/frames/")),
        "{files:?}"
    );
    let read = |d: &Path, f: &str| std::fs::read(d.join(f)).unwrap();
    for f in &files {
        if f.ends_with("truth.json") || f.ends_with("synth.json") {
            // Only the recorded command line (its --out) differs.
            let strip = |d: &Path| {
                let mut v = read_json(&d.join(f));
                v["command_line"] = serde_json::Value::Null;
                v
            };
            assert_eq!(strip(&a), strip(&b), "{f}");
        } else {
            assert!(
                read(&a, f) == read(&b, f),
                "{f} differs between runs with the same seed"
            );
        }
    }
    let ply = "reconstruction/pcd/combined_pcd.ply";
    assert!(read(&a, ply) != read(&c, ply));
    assert!(read(&a, "masks/frame_0003.png") != read(&c, "masks/frame_0003.png"));
    let truth = read_json(&a.join("truth.json"));
    assert_eq!(truth["boxes"], serde_json::json!([3, 1]));
    assert!(truth["points"]["kept_floaters"].as_u64().unwrap() > 0);
}

#[test]
fn noisy_masks_stay_close_to_clean_ones() {
    let h = Harness::new();
    synth(&h, "clean", &["--clean"]);
    synth(&h, "noisy", &["--false-blobs", "0"]);
    let names = list_masks(&h.path("clean/masks")).unwrap();
    let mut changed = 0usize;
    let mut total = 0usize;
    for p in &names {
        let name = p.file_name().unwrap();
        let c = read_mask_file(p).unwrap();
        let n = read_mask_file(&h.path("noisy/masks").join(name)).unwrap();
        let island = c.bits().iter().filter(|b| **b).count();
        let diff = c
            .bits()
            .iter()
            .zip(n.bits())
            .filter(|(a, b)| a != b)
            .count();
        // Boundary error only: a few pixels along a perimeter, a small share of the island.
        assert!(
            diff > 0 && (diff as f64) < 0.25 * island as f64,
            "{name:?}: {diff} of {island}"
        );
        changed += diff;
        total += island;
    }
    assert!(changed as f64 / (total as f64) < 0.15);
}

#[test]
fn errors_name_the_outline_and_protect_the_output() {
    let h = Harness::new();
    let run = h.atoll(["synth", "missing.geojson", "--out", "x"]);
    assert_ne!(run.code(), 0);
    assert!(run.stderr().contains("missing.geojson"), "{}", run.stderr());

    std::fs::write(
        h.path("bad.geojson"),
        r#"{"type": "Point", "coordinates": [1, 2]}"#,
    )
    .unwrap();
    let run = h.atoll(["synth", "bad.geojson", "--out", "x"]);
    assert_ne!(run.code(), 0);
    let err = run.stderr();
    assert!(
        err.contains("bad.geojson") && err.contains("Polygon"),
        "{err}"
    );

    std::fs::create_dir(h.path("busy")).unwrap();
    std::fs::write(h.path("busy/keep.txt"), "x").unwrap();
    let outline = write_outline(&h);
    let run = h.atoll([
        "synth",
        outline.to_str().unwrap(),
        "--out",
        "busy",
        "--frames",
        "2",
    ]);
    assert_ne!(run.code(), 0);
    assert!(run.stderr().contains("--force"), "{}", run.stderr());

    let run = h.atoll([
        "synth",
        outline.to_str().unwrap(),
        "--out",
        "y",
        "--keep",
        "0",
    ]);
    assert_ne!(run.code(), 0);
    assert!(run.stderr().contains("keep"), "{}", run.stderr());
}

/// Ray-casting speed at full HD (not a pass/fail test): `cargo test --release --test synth --
/// --ignored --nocapture`.
#[test]
#[ignore]
fn bench_ray_casting() {
    use atoll::synth::masks::render_frame;
    use atoll::synth::{build_world, plan_orbit, SynthConfig};
    let h = Harness::new();
    let outline = atoll::io::outline::read_outline_file(&write_outline(&h)).unwrap();
    let cfg = SynthConfig::default();
    let world = build_world(&outline, &cfg.world, cfg.seed).unwrap();
    let orbit = plan_orbit(&world, &cfg.orbit).unwrap();
    let start = std::time::Instant::now();
    let frames = 10;
    for cam in orbit.cameras.iter().take(frames) {
        std::hint::black_box(render_frame(&world, cam, false));
    }
    let secs = start.elapsed().as_secs_f64();
    let rays = (frames * 1920 * 1080) as f64;
    println!(
        "{frames} full-HD frames in {secs:.2} s: {:.1} Mrays/s on {} threads",
        rays / secs / 1e6,
        rayon::current_num_threads()
    );
}

#[test]
fn committed_sample_parses_and_records_its_command() {
    let sample = common::repo_root().join("samples/liberty");
    let truth = read_json(&sample.join("truth.json"));
    let line = truth["command_line"].as_str().unwrap();
    assert_eq!(
        line,
        "atoll synth samples/liberty/outline.geojson --out samples/liberty --force"
    );
    let tracking = read_tracking_file(&sample.join("footage/tracking.json")).unwrap();
    let rec = read_reconstruction_dir(&sample.join("reconstruction")).unwrap();
    assert_eq!(tracking.frames.len(), 90);
    assert_eq!(rec.poses.len(), 90);
    assert_eq!(list_masks(&sample.join("masks")).unwrap().len(), 90);
    assert_eq!(
        truth["points"]["kept"].as_u64().unwrap() as usize,
        rec.cloud.len()
    );
}

/// Regenerating the sample with its recorded command gives the same bytes (about 10 s of CPU:
/// `cargo test --release --test synth -- --ignored`).
#[test]
#[ignore]
fn committed_sample_is_reproduced_byte_for_byte() {
    let sample = common::repo_root().join("samples/liberty");
    let h = Harness::new();
    let outline = sample.join("outline.geojson");
    h.atoll(["synth", outline.to_str().unwrap(), "--out", "again"])
        .success();
    for f in [
        "footage/tracking.json",
        "reconstruction/pcd/combined_pcd.ply",
        "reconstruction/camera_poses.txt",
        "masks/frame_0042.png",
    ] {
        let a = std::fs::read(sample.join(f)).unwrap();
        let b = std::fs::read(h.path("again").join(f)).unwrap();
        assert!(
            a == b,
            "{f} differs from a fresh run of the recorded command"
        );
    }
}
