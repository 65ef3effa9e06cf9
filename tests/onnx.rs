//! ONNX Runtime end to end: `atoll reconstruct`, `atoll segment`, `reconstruct → measure` and
//! `atoll run` with the tiny committed models of tests/models/ (tools/make_onnx_models.py).
//!
//! The frames are rendered here from tests/models/orbit.json, the truth that pi3_orbit.onnx
//! holds: each frame's red channel is its index, island pixels (the ground disc of
//! `island_radius_m`) are green, the sea blue. Tests that run a model need ONNX Runtime
//! (`python3 -m pip install onnxruntime==1.22.1`, or ORT_DYLIB_PATH): they skip with a note
//! without it, and fail instead under ATOLL_REQUIRE_TOOLS=1 (CI).

mod common;

use atoll::io::masks::{list_masks, read_mask_file};
use atoll::io::pilong::read_reconstruction_dir;
use atoll::method::align::umeyama;
use common::orbit::{
    island_pixel, model, orbit, render_frames, write_orbit_tracking, Orbit, FRAME_H, FRAME_W,
};
use common::{read_json, repo_root, Harness, Run};
use nalgebra::{Matrix3, Matrix4, Vector3};
use std::path::Path;
use std::process::Command;

/// The island disc's centre (ENU metres): at the orbit's point of interest.
const ISLAND_AT_POI: [f64; 2] = [0.0, 0.0];

/// Whether ONNX Runtime can be found; prints why not (or panics under ATOLL_REQUIRE_TOOLS=1).
fn runtime() -> bool {
    let require = std::env::var("ATOLL_REQUIRE_TOOLS").is_ok_and(|v| v == "1");
    let env = std::env::var_os("ORT_DYLIB_PATH").filter(|p| !p.is_empty());
    let found = match env {
        Some(p) => Path::new(&p).is_file(),
        None => Command::new("python3")
            .args(["-c", "import onnxruntime"])
            .output()
            .is_ok_and(|o| o.status.success()),
    };
    if !found {
        assert!(
            !require,
            "ONNX Runtime is required here: python3 -m pip install onnxruntime==1.22.1"
        );
        eprintln!(
            "note: ONNX Runtime missing (python3 -m pip install onnxruntime==1.22.1); test skipped"
        );
    }
    found
}

/// Runs the binary with extra environment variables.
fn atoll_env(h: &Harness, args: &[&str], env: &[(&str, &str)], remove: &[&str]) -> Run {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_atoll"));
    cmd.args(args).current_dir(h.root()).env_remove("ATOLL_LOG");
    for k in remove {
        cmd.env_remove(k);
    }
    for (k, v) in env {
        cmd.env(k, v);
    }
    Run {
        output: cmd.output().unwrap(),
    }
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Asserts a failure with exit code 1 and one line of stderr containing `needle`.
fn fails_with(run: &Run, needle: &str) {
    let err = run.stderr();
    assert_eq!(run.code(), 1, "{err}");
    assert_eq!(err.trim().lines().count(), 1, "one line expected:\n{err}");
    assert!(err.contains(needle), "{needle:?} not in {err}");
}

#[test]
fn chunk_merging_recovers_one_consistent_frame() {
    if !runtime() {
        return;
    }
    let o = orbit();
    let h = Harness::new();
    let n = 40;
    render_frames(&o, &h.path("frames"), n, ISLAND_AT_POI);
    let out = h.path("rec");
    h.atoll([
        "reconstruct",
        "--frames",
        s(&h.path("frames")),
        "--model",
        s(&model("pi3_orbit.onnx")),
        "--out",
        s(&out),
        "--width",
        "56",
        "--chunk",
        "12",
        "--overlap",
        "6",
        "--conf-filter",
        "0",
        "--sample-ratio",
        "1",
        "--chunk-clouds",
    ])
    .success();
    let rec = read_reconstruction_dir(&out).unwrap();
    assert_eq!(rec.poses.len(), n);
    assert_eq!(
        rec.cloud.len(),
        n * 56 * 28,
        "every pixel of every frame once"
    );
    let truth: Vec<Matrix4<f64>> = o.poses[..n].to_vec();
    let src: Vec<Vector3<f64>> = rec.poses.iter().map(|p| p.centre).collect();
    let dst: Vec<Vector3<f64>> = truth
        .iter()
        .map(|m| m.fixed_view::<3, 1>(0, 3).into())
        .collect();
    let sim = umeyama(&src, &dst).unwrap();
    // Scene size: the largest distance between two camera centres.
    let size = dst
        .iter()
        .flat_map(|a| dst.iter().map(move |b| (a - b).norm()))
        .fold(0.0, f64::max);
    let mut centre_err: f64 = 0.0;
    let mut rot_err: f64 = 0.0;
    for (p, m) in rec.poses.iter().zip(&truth) {
        let q = sim.apply_pose(p);
        let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into();
        let c: Vector3<f64> = m.fixed_view::<3, 1>(0, 3).into();
        centre_err = centre_err.max((q.centre - c).norm());
        rot_err = rot_err.max((q.rotation - r).norm());
    }
    // Every point lies on the ground plane z = 0 once mapped by the one similarity.
    let mut ground_err: f64 = 0.0;
    for p in &rec.cloud.positions {
        ground_err = ground_err.max(sim.apply_f32(p)[2].abs() as f64);
    }
    println!(
        "merge error over {n} frames in 6 chunks: centres {:.2e}, points {:.2e} of the scene \
         size {size:.0} m; rotations {rot_err:.2e}",
        centre_err / size,
        ground_err / size
    );
    assert!(centre_err < 1e-4 * size, "{centre_err} m");
    assert!(ground_err < 1e-4 * size, "{ground_err} m");
    assert!(rot_err < 1e-4, "{rot_err}");
    // Intrinsics at the model size: f = 28 / (2 tan 20°), centre (28, 14).
    let f = 28.0 / (2.0 * (o.fov_vertical_deg.to_radians() / 2.0).tan());
    for k in rec.intrinsics.unwrap() {
        for (got, want) in k.iter().zip([f, f, 28.0, 14.0]) {
            assert!((got - want).abs() < 1e-3, "{k:?}");
        }
    }
    let inf = read_json(&out.join("inference.json"));
    let chunks = inf["chunks"].as_array().unwrap();
    assert_eq!(chunks.len(), 6);
    assert_eq!(inf["model_kind"], "pi3", "told from the outputs");
    assert_eq!(
        (inf["input_width"].as_u64(), inf["input_height"].as_u64()),
        (Some(56), Some(28))
    );
    assert!(inf["per_frame_ms"].as_f64().unwrap() > 0.0);
    // The chunks really were in different frames.
    assert!(chunks[1..]
        .iter()
        .all(|c| (c["scale"].as_f64().unwrap() - 1.0).abs() > 1e-3));
    for k in 0..6 {
        assert!(out.join(format!("pcd/{k}_pcd.ply")).is_file());
    }
    println!(
        "reconstruct: {} ms per frame on CPU at 56×28",
        inf["per_frame_ms"]
    );
}

#[test]
fn segment_writes_one_mask_per_frame_with_the_right_pixels() {
    if !runtime() {
        return;
    }
    let o = orbit();
    let h = Harness::new();
    render_frames(&o, &h.path("frames"), 5, ISLAND_AT_POI);
    let out = h.path("masks");
    h.atoll([
        "segment",
        "--frames",
        s(&h.path("frames")),
        "--model",
        s(&model("segment_green.onnx")),
        "--out",
        s(&out),
    ])
    .success();
    let masks = list_masks(&out).unwrap();
    assert_eq!(masks.len(), 5);
    for (i, path) in masks.iter().enumerate() {
        assert_eq!(
            path.file_name().unwrap().to_string_lossy(),
            format!("frame_{i:04}.png")
        );
        let m = read_mask_file(path).unwrap();
        assert_eq!((m.width(), m.height()), (FRAME_W, FRAME_H));
        let mut island = 0;
        for v in 0..FRAME_H {
            for u in 0..FRAME_W {
                let want = island_pixel(
                    &o,
                    &o.poses[i],
                    ISLAND_AT_POI,
                    f64::from(u) + 0.5,
                    f64::from(v) + 0.5,
                );
                assert_eq!(m.get(u, v), want, "frame {i} pixel ({u}, {v})");
                island += usize::from(want);
            }
        }
        assert!(island > 500, "the island is in view");
    }
    let inf = read_json(&out.join("inference.json"));
    assert_eq!(inf["stage"], "segment");
    assert_eq!(inf["frames"], 5);
    // A smaller model input: masks still come back at the frame size.
    let small = h.path("small");
    h.atoll([
        "segment",
        "--frames",
        s(&h.path("frames")),
        "--model",
        s(&model("segment_green.onnx")),
        "--out",
        s(&small),
        "--input-size",
        "112x56",
    ])
    .success();
    let m = read_mask_file(&small.join("frame_0000.png")).unwrap();
    assert_eq!((m.width(), m.height()), (FRAME_W, FRAME_H));
}

#[test]
fn reconstruct_then_measure_gives_the_island_area() {
    if !runtime() {
        return;
    }
    let o = orbit();
    let h = Harness::new();
    let n = 40;
    render_frames(&o, &h.path("footage/frames"), n, ISLAND_AT_POI);
    write_orbit_tracking(&o, &h.path("footage/tracking.json"), n, "onnx test orbit");
    let frames = h.path("footage/frames");
    h.atoll([
        "segment",
        "--frames",
        s(&frames),
        "--model",
        s(&model("segment_green.onnx")),
        "--out",
        s(&h.path("masks")),
    ])
    .success();
    h.atoll([
        "reconstruct",
        "--frames",
        s(&frames),
        "--model",
        s(&model("pi3_orbit.onnx")),
        "--out",
        s(&h.path("rec")),
        "--width",
        "112",
        "--chunk",
        "16",
        "--overlap",
        "8",
        "--sample-ratio",
        "0.5",
    ])
    .success();
    h.atoll([
        "measure",
        "--tracking",
        s(&h.path("footage/tracking.json")),
        "--reconstruction",
        s(&h.path("rec")),
        "--masks",
        s(&h.path("masks")),
        "--out",
        s(&h.path("out")),
        "--no-products",
    ])
    .success();
    let report = read_json(&h.path("out/report.json"));
    let truth = std::f64::consts::PI * o.island_radius_m.powi(2);
    let area = report["area_m2"].as_f64().unwrap();
    println!(
        "reconstruct → measure: area {area:.0} m² vs truth {truth:.0} m² ({:+.2} %), \
         alignment RMSE {} m",
        100.0 * (area / truth - 1.0),
        report["alignment"]["rmse_m"]
    );
    assert!((area / truth - 1.0).abs() < 0.03, "{area} vs {truth}");
    assert!(report["alignment"]["rmse_m"].as_f64().unwrap() < 0.01);
    let inf = &report["inference"];
    assert_eq!(inf["reconstruct"]["stage"], "reconstruct");
    assert_eq!(inf["segment"]["frames"], n);
    assert!(inf["reconstruct"]["per_frame_ms"].as_f64().unwrap() > 0.0);
    let schema = read_json(&repo_root().join("schemas/report.schema.json"));
    let validator = jsonschema::validator_for(&schema).unwrap();
    let errors: Vec<String> = validator
        .iter_errors(&report)
        .map(|e| e.to_string())
        .collect();
    assert!(errors.is_empty(), "{errors:#?}");
}

/// A scene of frames 0..n and their tracking, no reconstruction and no masks, with the test
/// models `models` (committed name, name in the scene's `models/`).
fn scene_with_models(o: &Orbit, scene: &Path, n: usize, models: &[(&str, &str)]) {
    render_frames(o, &scene.join("footage/frames"), n, ISLAND_AT_POI);
    write_orbit_tracking(
        o,
        &scene.join("footage/tracking.json"),
        n,
        "onnx test orbit",
    );
    std::fs::create_dir_all(scene.join("models")).unwrap();
    for (from, to) in models {
        std::fs::copy(model(from), scene.join("models").join(to)).unwrap();
    }
}

#[test]
fn run_makes_missing_reconstruction_and_masks_from_frames_and_models() {
    if !runtime() {
        return;
    }
    let o = orbit();
    let h = Harness::new();
    let n = 24;
    let scene = h.path("scene");
    scene_with_models(&o, &scene, n, &[("segment_green.onnx", "segment.onnx")]);
    let before = common::files_below(&scene);
    let out = h.path("out");
    // No reconstruction model anywhere: one clear line.
    let r = h.atoll(["run", s(&scene), "--out", s(&out)]);
    fails_with(&r, "--reconstruct-model");
    h.atoll([
        "run",
        s(&scene),
        "--out",
        s(&out),
        "--reconstruct-model",
        s(&model("pi3_orbit.onnx")),
        "--model-width",
        "56",
        "--sample-ratio",
        "1",
        "--no-products",
    ])
    .success();
    assert_eq!(
        common::files_below(&scene),
        before,
        "the scene is left alone"
    );
    assert!(out.join("reconstruction/camera_poses.txt").is_file());
    assert!(out.join("reconstruction/pcd/combined_pcd.ply").is_file());
    assert_eq!(list_masks(&out.join("masks")).unwrap().len(), n);
    let report = read_json(&out.join("report.json"));
    let inf = &report["inference"];
    assert_eq!(inf["reconstruct"]["device"], "cpu");
    assert_eq!(inf["reconstruct"]["frames"], n);
    assert_eq!(inf["segment"]["frames"], n);
    let truth = std::f64::consts::PI * o.island_radius_m.powi(2);
    let area = report["area_m2"].as_f64().unwrap();
    assert!((area / truth - 1.0).abs() < 0.05, "{area} vs {truth}");
}

#[test]
fn atlas_makes_a_scenes_missing_inputs_from_its_frames_and_models() {
    if !runtime() {
        return;
    }
    let o = orbit();
    let h = Harness::new();
    let n = 24;
    let scene = h.path("scenes/orbit");
    scene_with_models(
        &o,
        &scene,
        n,
        &[
            ("segment_green.onnx", "segment.onnx"),
            ("pi3_orbit.onnx", "reconstruct.onnx"),
        ],
    );
    let before = common::files_below(&scene);
    std::fs::write(
        h.path("atlas.toml"),
        "[[island]]\nname = \"Orbit\"\nscene = \"scenes/orbit\"\n",
    )
    .unwrap();
    h.atoll([
        "-q",
        "atlas",
        s(&h.path("atlas.toml")),
        "--out",
        s(&h.path("atlas")),
    ])
    .success();
    assert_eq!(
        common::files_below(&scene),
        before,
        "the scene is left alone"
    );
    let island = h.path("atlas/islands/orbit");
    assert!(island.join("reconstruction/camera_poses.txt").is_file());
    assert_eq!(list_masks(&island.join("masks")).unwrap().len(), n);
    let report = read_json(&island.join("report.json"));
    assert_eq!(report["inference"]["reconstruct"]["frames"], n);
    assert_eq!(report["inference"]["segment"]["frames"], n);
    let truth = std::f64::consts::PI * o.island_radius_m.powi(2);
    let area = report["area_m2"].as_f64().unwrap();
    println!("atlas with models: {area:.0} m² vs {truth:.0} m²");
    assert!((area / truth - 1.0).abs() < 0.05, "{area} vs {truth}");
}

#[test]
fn a_missing_or_wrong_runtime_is_one_clear_line() {
    let h = Harness::new();
    let o = orbit();
    render_frames(&o, &h.path("frames"), 2, ISLAND_AT_POI);
    let seg = model("segment_green.onnx");
    let args = [
        "segment",
        "--frames",
        "frames",
        "--model",
        s(&seg),
        "--out",
        "m",
    ];
    let r = atoll_env(
        &h,
        &args,
        &[("ORT_DYLIB_PATH", "/no/such/libonnxruntime.so")],
        &[],
    );
    fails_with(
        &r,
        "ORT_DYLIB_PATH=/no/such/libonnxruntime.so: no such file",
    );
    assert!(r.stderr().contains("pip install onnxruntime==1.22.1"));
    std::fs::write(h.path("fake.so"), b"not a library").unwrap();
    let fake = h.path("fake.so");
    let r = atoll_env(&h, &args, &[("ORT_DYLIB_PATH", s(&fake))], &[]);
    fails_with(&r, "not a loadable shared library");
    for lib in ["/lib/x86_64-linux-gnu/libm.so.6", "/usr/lib/libm.so.6"] {
        if Path::new(lib).is_file() {
            let r = atoll_env(&h, &args, &[("ORT_DYLIB_PATH", lib)], &[]);
            fails_with(&r, "without OrtGetApiBase, so not ONNX Runtime");
            break;
        }
    }
    // Neither ORT_DYLIB_PATH nor a python3 on PATH.
    let empty = h.path("empty_path");
    std::fs::create_dir_all(&empty).unwrap();
    let r = atoll_env(&h, &args, &[("PATH", s(&empty))], &["ORT_DYLIB_PATH"]);
    fails_with(
        &r,
        "ONNX Runtime not found: install it with `python3 -m pip install onnxruntime==1.22.1`",
    );
    assert!(!h.path("m").exists() || list_masks(&h.path("m")).is_err());
}

#[test]
fn bad_models_and_frames_are_one_clear_line() {
    let h = Harness::new();
    let o = orbit();
    render_frames(&o, &h.path("frames"), 3, ISLAND_AT_POI);
    std::fs::create_dir_all(h.path("empty")).unwrap();
    let rec = |frames: &str, model_file: &Path| {
        h.atoll([
            "reconstruct",
            "--frames",
            frames,
            "--model",
            s(model_file),
            "--out",
            "rec",
            "--width",
            "56",
        ])
    };
    // These fail before any model is loaded.
    fails_with(&rec("empty", &model("pi3_orbit.onnx")), "no frames (*.png");
    fails_with(&rec("nowhere", &model("pi3_orbit.onnx")), "not a folder");
    std::fs::create_dir_all(h.path("mixed")).unwrap();
    image::RgbImage::new(100, 50)
        .save(h.path("mixed/frame_0.png"))
        .unwrap();
    image::RgbImage::new(100, 60)
        .save(h.path("mixed/frame_1.png"))
        .unwrap();
    fails_with(
        &rec("mixed", &model("pi3_orbit.onnx")),
        "100×60 pixels, but the first frame frame_0.png is 100×50",
    );
    let r = h.atoll([
        "reconstruct",
        "--frames",
        "frames",
        "--model",
        s(&model("pi3_orbit.onnx")),
        "--out",
        "rec",
        "--width",
        "50",
    ]);
    assert_eq!(r.code(), 2, "{}", r.stderr());
    if !runtime() {
        return;
    }
    // Told from its outputs: a graph that is neither kind is one line naming what each wants.
    fails_with(
        &rec("frames", &model("bad_rank.onnx")),
        "neither a Pi3 nor a VGGT graph: its outputs are [\"points\"]; a Pi3 model returns",
    );
    fails_with(
        &rec("frames", &h.path("missing.onnx")),
        "cannot load the ONNX model: no such file",
    );
    std::fs::write(h.path("junk.onnx"), b"not a model").unwrap();
    fails_with(
        &rec("frames", &h.path("junk.onnx")),
        "cannot load the ONNX model",
    );
    // A segmenter handed to reconstruct: wrong signature.
    fails_with(
        &rec("frames", &model("segment_green.onnx")),
        "neither a Pi3 nor a VGGT graph: its outputs are [\"logits\"]",
    );
    // --device cuda: works only with a CUDA build of ONNX Runtime; otherwise one clear line.
    let r = h.atoll([
        "segment",
        "--frames",
        "frames",
        "--model",
        s(&model("segment_green.onnx")),
        "--out",
        "m",
        "--device",
        "cuda",
    ]);
    if r.code() != 0 {
        fails_with(&r, "the CUDA execution provider is not available");
    }
}

#[test]
fn the_model_kind_is_told_from_the_outputs() {
    if !runtime() {
        return;
    }
    use atoll::infer::{ModelKind, Reconstructor, SessionConfig};
    let cfg = SessionConfig::default();
    for (file, kind) in [
        ("pi3_orbit.onnx", ModelKind::Pi3),
        ("vggt_orbit.onnx", ModelKind::Vggt),
    ] {
        let m = Reconstructor::load(&model(file), &cfg, None).unwrap();
        assert_eq!(m.kind(), kind, "{file}");
        // Naming the kind it is also works.
        let m = Reconstructor::load(&model(file), &cfg, Some(kind)).unwrap();
        assert_eq!(m.kind(), kind, "{file}");
    }
    // The wrong kind named: refused with one line listing the outputs and each kind's.
    let h = Harness::new();
    render_frames(&orbit(), &h.path("frames"), 3, ISLAND_AT_POI);
    let r = h.atoll([
        "reconstruct",
        "--frames",
        "frames",
        "--model",
        s(&model("vggt_orbit.onnx")),
        "--out",
        "rec",
        "--width",
        "56",
        "--model-kind",
        "pi3",
    ]);
    fails_with(
        &r,
        "--model-kind pi3 but the graph's outputs are [\"pose_enc\", \"depth\", \"depth_conf\", \
         \"world_points\", \"world_points_conf\"]; a Pi3 model returns [\"points\", \"conf\", \
         \"camera_poses\"], a VGGT model returns \"pose_enc\" with",
    );
    assert!(!h.path("rec").exists(), "nothing written");
}

#[test]
fn vggt_reconstruction_then_run_gives_the_island_area() {
    if !runtime() {
        return;
    }
    let o = orbit();
    let h = Harness::new();
    let n = 40;
    let scene = h.path("scene");
    let frames = scene.join("footage/frames");
    render_frames(&o, &frames, n, ISLAND_AT_POI);
    write_orbit_tracking(
        &o,
        &scene.join("footage/tracking.json"),
        n,
        "onnx test orbit",
    );
    std::fs::create_dir_all(scene.join("models")).unwrap();
    std::fs::copy(
        model("segment_green.onnx"),
        scene.join("models/segment.onnx"),
    )
    .unwrap();
    let rec = scene.join("reconstruction");
    h.atoll([
        "reconstruct",
        "--frames",
        s(&frames),
        "--model",
        s(&model("vggt_orbit.onnx")),
        "--out",
        s(&rec),
        "--width",
        "112",
        "--chunk",
        "16",
        "--overlap",
        "8",
        "--sample-ratio",
        "0.5",
    ])
    .success();
    let inf = read_json(&rec.join("inference.json"));
    assert_eq!(inf["model_kind"], "vggt");
    let chunks = inf["chunks"].as_array().unwrap();
    assert_eq!(chunks.len(), 4);
    // Every chunk came in its own frame and scale, and was merged back.
    assert!(chunks[1..]
        .iter()
        .all(|c| (c["scale"].as_f64().unwrap() - 1.0).abs() > 1e-3));
    let got = read_reconstruction_dir(&rec).unwrap();
    assert_eq!(got.poses.len(), n);
    let src: Vec<Vector3<f64>> = got.poses.iter().map(|p| p.centre).collect();
    let dst: Vec<Vector3<f64>> = o.poses[..n]
        .iter()
        .map(|m| m.fixed_view::<3, 1>(0, 3).into())
        .collect();
    let sim = umeyama(&src, &dst).unwrap();
    let worst = src
        .iter()
        .zip(&dst)
        .map(|(a, b)| (sim.apply(a) - b).norm())
        .fold(0.0, f64::max);
    assert!(
        worst < 0.05,
        "camera centres off by {worst} m after one similarity"
    );
    // Intrinsics from the field of view at the model size 112×56.
    let f = 56.0 / (2.0 * (o.fov_vertical_deg.to_radians() / 2.0).tan());
    for k in got.intrinsics.unwrap() {
        for (g, want) in k.iter().zip([f, f, 56.0, 28.0]) {
            assert!((g - want).abs() < 1e-3, "{k:?}");
        }
    }
    // `atoll run` measures it with masks made from the scene's segmenter.
    let out = h.path("out");
    h.atoll(["run", s(&scene), "--out", s(&out), "--no-products"])
        .success();
    let report = read_json(&out.join("report.json"));
    let truth = std::f64::consts::PI * o.island_radius_m.powi(2);
    let area = report["area_m2"].as_f64().unwrap();
    println!(
        "VGGT reconstruct → run: area {area:.0} m² vs truth {truth:.0} m² ({:+.2} %), \
         alignment RMSE {} m, {} ms per frame (tiny graph: plumbing, not model cost)",
        100.0 * (area / truth - 1.0),
        report["alignment"]["rmse_m"],
        inf["per_frame_ms"]
    );
    assert!((area / truth - 1.0).abs() < 0.03, "{area} vs {truth}");
    assert!(report["alignment"]["rmse_m"].as_f64().unwrap() < 0.01);
    assert_eq!(report["inference"]["reconstruct"]["model_kind"], "vggt");
}
