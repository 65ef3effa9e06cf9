//! Prompted SAM-family segmentation end to end with the tiny graphs of tests/models/
//! (tools/sam_models.py): each pair has a public export's tensor names, and its best mask is the
//! green pixels within 64 grid cells of the first prompt point, scored ~0.83 when the prompt is
//! on green (the island) and ~0 on blue (the sea).
//!
//! Frames are rendered from tests/models/orbit.json as tests/onnx.rs renders them (island
//! green, sea blue), optionally with the island moved away from the orbit's point of interest.
//! Tests that run a model need ONNX Runtime (`python3 -m pip install onnxruntime==1.22.1`):
//! they skip with a note without it, and fail instead under ATOLL_REQUIRE_TOOLS=1 (CI).

mod common;

use atoll::io::masks::{list_masks, read_mask_file};
use atoll::method::prompt::{encoder_image, Detected, Family};
use common::orbit::{
    island_pixel, model, orbit, render_frames, write_orbit_tracking, Orbit, FRAME_H, FRAME_W,
};
use common::{read_json, repo_root, Harness, Run};
use std::path::Path;

/// The SAM-family pairs: (encoder, decoder, family name).
const PAIRS: [(&str, &str, &str); 4] = [
    ("sam_encoder.onnx", "sam_decoder.onnx", "sam"),
    ("sam_encoder_hwc.onnx", "sam_decoder.onnx", "sam"),
    ("sam2_encoder.onnx", "sam2_decoder.onnx", "sam2"),
    (
        "efficient_sam_vitt_encoder.onnx",
        "efficient_sam_vitt_decoder.onnx",
        "efficientsam",
    ),
];

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Whether ONNX Runtime's Python package is there (see `common::external`).
fn runtime() -> bool {
    common::external(
        "python3",
        &["-c", "import onnxruntime"],
        "PyPI onnxruntime==1.22.1",
    )
    .is_some()
}

/// Renders frames 0..n (island green, sea blue) and their GES tracking into `footage`.
fn render_scene(o: &Orbit, footage: &Path, n: usize, centre: [f64; 2]) {
    render_frames(o, &footage.join("frames"), n, centre);
    write_orbit_tracking(o, &footage.join("tracking.json"), n, "sam test orbit");
}

fn segment(h: &Harness, enc: &str, dec: &str, out: &str, extra: &[&str]) -> Run {
    let mut args = vec![
        "segment".to_string(),
        "--frames".into(),
        s(&h.path("footage/frames")).into(),
        "--tracking".into(),
        s(&h.path("footage/tracking.json")).into(),
        "--encoder".into(),
        s(&model(enc)).into(),
        "--decoder".into(),
        s(&model(dec)).into(),
        "--out".into(),
        s(&h.path(out)).into(),
    ];
    args.extend(extra.iter().map(|a| a.to_string()));
    h.atoll(args)
}

#[test]
fn every_family_is_prompted_on_the_island_and_masks_it() {
    if !runtime() {
        return;
    }
    let o = orbit();
    let h = Harness::new();
    let n = 3;
    render_scene(&o, &h.path("footage"), n, [0.0, 0.0]);
    for (enc, dec, family) in PAIRS {
        let out = format!("masks_{}", enc.trim_end_matches(".onnx"));
        let start = std::time::Instant::now();
        segment(&h, enc, dec, &out, &["--prompt-border-negatives"]).success();
        let wall = start.elapsed().as_secs_f64();
        let inf = read_json(&h.path(&out).join("inference.json"));
        let p = &inf["prompted"];
        assert_eq!(p["family"], family, "{enc}");
        assert_eq!(p["low_score_frames"], 0, "{enc}: {p}");
        let masks = list_masks(&h.path(&out)).unwrap();
        assert_eq!(masks.len(), n);
        for (i, path) in masks.iter().enumerate() {
            let rec = &p["frames"][i];
            let [x, y] = [0, 1].map(|k| rec["prompt_px"][k].as_f64().unwrap());
            // The prompt lands where the island is, and scores as on the island.
            assert!(island_pixel(&o, &o.poses[i], [0.0, 0.0], x, y), "{rec}");
            assert!(rec["score"].as_f64().unwrap() > 0.8, "{enc}: {rec}");
            assert_eq!(rec["candidate"], 1, "the 64-cell disc scores best");
            assert_eq!(rec["negatives"], 4);
            let m = read_mask_file(path).unwrap();
            assert_eq!((m.width(), m.height()), (FRAME_W, FRAME_H));
            let (mut island, mut wrong) = (0, 0);
            for v in 0..FRAME_H {
                for u in 0..FRAME_W {
                    let (fu, fv) = (f64::from(u) + 0.5, f64::from(v) + 0.5);
                    let want = island_pixel(&o, &o.poses[i], [0.0, 0.0], fu, fv);
                    island += usize::from(want);
                    wrong += usize::from(m.get(u, v) != want);
                }
            }
            // Disagreement only along the coast (the encoder's 16-pixel pooling blurs it).
            assert!(island > 1000, "the island is in view");
            assert!(
                (wrong as f64) < 0.12 * island as f64,
                "{enc} frame {i}: {wrong} of {island} island pixels wrong"
            );
        }
        println!(
            "{enc} + {dec}: {} ms per frame in the models, {:.0} ms per frame wall (plumbing \
             cost of the tiny graphs, not a model's cost)",
            inf["per_frame_ms"],
            1e3 * wall / n as f64
        );
    }
}

#[test]
fn an_island_away_from_the_point_of_interest_fails_the_prompt_check() {
    if !runtime() {
        return;
    }
    let o = orbit();
    let h = Harness::new();
    let n = 3;
    // The island 170 m east of the point the cameras look at: its coast is 80 m away.
    render_scene(&o, &h.path("footage"), n, [170.0, 0.0]);
    let run = segment(&h, "sam_encoder.onnx", "sam_decoder.onnx", "masks", &[]).success();
    assert!(
        run.stderr().contains("scored below 0.5"),
        "{}",
        run.stderr()
    );
    let p = read_json(&h.path("masks/inference.json"))["prompted"].clone();
    assert_eq!(p["low_score_frames"], n);
    for (i, path) in list_masks(&h.path("masks")).unwrap().iter().enumerate() {
        let rec = &p["frames"][i];
        assert_eq!(rec["low_score"], true);
        assert!(rec["score"].as_f64().unwrap() < 0.1, "{rec}");
        let [x, y] = [0, 1].map(|k| rec["prompt_px"][k].as_f64().unwrap());
        assert!(!island_pixel(&o, &o.poses[i], [170.0, 0.0], x, y));
        // The mask follows the prompt: nothing beyond the best disc (64 cells of 4 model
        // pixels, 56 frame pixels at 1024 / 224) around it.
        let m = read_mask_file(path).unwrap();
        for v in 0..FRAME_H {
            for u in 0..FRAME_W {
                let d = (f64::from(u) + 0.5 - x).hypot(f64::from(v) + 0.5 - y);
                assert!(
                    !m.get(u, v) || d < 57.0,
                    "frame {i} ({u}, {v}) at {d:.1} px"
                );
            }
        }
    }
    // A stricter threshold of 0 flags nothing.
    segment(
        &h,
        "sam_encoder.onnx",
        "sam_decoder.onnx",
        "masks0",
        &["--prompt-min-score", "0"],
    )
    .success();
    let p0 = read_json(&h.path("masks0/inference.json"));
    assert_eq!(p0["prompted"]["low_score_frames"], 0);
}

/// Renders frames 0..n with a second island (a "neighbour" disc of the same radius, the same
/// green) at ENU `neighbour`, beside the island at the point of interest.
fn render_with_neighbour(o: &Orbit, footage: &Path, n: usize, neighbour: [f64; 2]) {
    let dir = footage.join("frames");
    std::fs::create_dir_all(&dir).unwrap();
    for (i, pose) in o.poses.iter().enumerate().take(n) {
        let img = image::RgbImage::from_fn(FRAME_W, FRAME_H, |u, v| {
            let (fu, fv) = (f64::from(u) + 0.5, f64::from(v) + 0.5);
            let land = island_pixel(o, pose, [0.0, 0.0], fu, fv)
                || island_pixel(o, pose, neighbour, fu, fv);
            image::Rgb(if land {
                [i as u8, 200, 40]
            } else {
                [i as u8, 40, 200]
            })
        });
        img.save(dir.join(format!("frame_{i:04}.png"))).unwrap();
    }
    write_orbit_tracking(o, &footage.join("tracking.json"), n, "sam neighbour orbit");
}

#[test]
fn a_neighbour_island_in_the_frames_is_not_the_prompted_instance() {
    if !runtime() {
        return;
    }
    let o = orbit();
    let h = Harness::new();
    let n = 3;
    // A second island of the same colour and size 260 m north, its coast 80 m from the
    // island's: in view of every frame (65 px from the prompt, beyond the best disc's 56) and
    // in the decoder's third candidate (every green pixel), which a segmenter asked for
    // "island" without a point would return.
    let neighbour = [0.0, 260.0];
    render_with_neighbour(&o, &h.path("footage"), n, neighbour);
    for (enc, dec, family) in PAIRS {
        let out = format!("masks_{}", enc.trim_end_matches(".onnx"));
        segment(&h, enc, dec, &out, &["--prompt-border-negatives"]).success();
        let p = read_json(&h.path(&out).join("inference.json"))["prompted"].clone();
        assert_eq!(p["family"], family);
        assert_eq!(p["low_score_frames"], 0, "{enc}: {p}");
        for (i, path) in list_masks(&h.path(&out)).unwrap().iter().enumerate() {
            let rec = &p["frames"][i];
            let [x, y] = [0, 1].map(|k| rec["prompt_px"][k].as_f64().unwrap());
            assert!(island_pixel(&o, &o.poses[i], [0.0, 0.0], x, y), "{rec}");
            assert!(!island_pixel(&o, &o.poses[i], neighbour, x, y), "{rec}");
            assert_eq!(rec["candidate"], 1, "{enc} frame {i}: {rec}");
            let m = read_mask_file(path).unwrap();
            let (mut island, mut island_kept, mut other, mut other_kept) = (0, 0, 0, 0);
            for v in 0..FRAME_H {
                for u in 0..FRAME_W {
                    let (fu, fv) = (f64::from(u) + 0.5, f64::from(v) + 0.5);
                    let on = m.get(u, v);
                    if island_pixel(&o, &o.poses[i], [0.0, 0.0], fu, fv) {
                        island += 1;
                        island_kept += usize::from(on);
                    } else if island_pixel(&o, &o.poses[i], neighbour, fu, fv) {
                        other += 1;
                        other_kept += usize::from(on);
                    }
                }
            }
            assert!(
                other > 200,
                "frame {i}: the neighbour is in view ({other} px)"
            );
            assert_eq!(
                other_kept, 0,
                "{enc} frame {i}: neighbour pixels in the mask"
            );
            assert!(
                island_kept as f64 > 0.85 * island as f64,
                "{enc} frame {i}: {island_kept} of {island} island pixels"
            );
        }
    }
}

#[test]
fn a_pair_fitting_no_family_is_refused_in_one_line() {
    if !runtime() {
        return;
    }
    let o = orbit();
    let h = Harness::new();
    render_scene(&o, &h.path("footage"), 2, [0.0, 0.0]);
    for (enc, dec) in [
        ("sam_encoder.onnx", "sam2_decoder.onnx"),
        ("segment_green.onnx", "sam_decoder.onnx"),
        ("sam_decoder.onnx", "sam_encoder.onnx"),
    ] {
        let r = segment(&h, enc, dec, "m", &[]);
        let err = r.stderr();
        assert_eq!(r.code(), 1, "{err}");
        assert_eq!(err.trim().lines().count(), 1, "one line expected:\n{err}");
        for needle in [
            "fit no SAM-family signature",
            "the encoder has inputs [",
            "expected SAM (samexporter): encoder input input_image",
            "SAM 2: encoder input image",
            "EfficientSAM: encoder input batched_images",
        ] {
            assert!(err.contains(needle), "{needle:?} not in {err}");
        }
        assert!(!h.path("m").exists(), "nothing written");
    }
    // Frames and tracking of different lengths.
    std::fs::remove_file(h.path("footage/frames/frame_0001.png")).unwrap();
    let r = segment(&h, "sam_encoder.onnx", "sam_decoder.onnx", "m", &[]);
    assert_eq!(r.code(), 1);
    assert!(r.stderr().contains("2 tracked frames, but 1 frames"));
}

#[test]
fn preprocessing_round_trips_to_frame_pixels_within_half_a_pixel() {
    // Pure: the point sent to the decoder maps back to the frame pixel, and the encoder image
    // holds that pixel's content there (brightness centroid of one lit pixel).
    for family in [Family::Sam, Family::Sam2, Family::EfficientSam] {
        let d = Detected {
            family,
            image_input: String::new(),
            hwc: false,
        };
        for (u, v) in [(0u32, 0u32), (37, 81), (223, 111), (112, 56)] {
            let want = [f64::from(u) + 0.5, f64::from(v) + 0.5];
            let back = d.frame_point(d.point_coords(want, FRAME_W, FRAME_H), FRAME_W, FRAME_H);
            assert!((back[0] - want[0]).abs() < 1e-9 && (back[1] - want[1]).abs() < 1e-9);
            let mut img = image::RgbImage::new(FRAME_W, FRAME_H);
            img.put_pixel(u, v, image::Rgb([255, 255, 255]));
            let mut spec = d.image_spec(FRAME_W, FRAME_H);
            spec.normalise = None;
            let (values, dims) = encoder_image(&img, &spec);
            let (h, w) = (dims[2], dims[3]);
            let (mut sx, mut sy, mut sum) = (0.0, 0.0, 0.0);
            for y in 0..h {
                for x in 0..w {
                    let g = f64::from(values[w * h + y * w + x]);
                    sx += g * (x as f64 + 0.5);
                    sy += g * (y as f64 + 0.5);
                    sum += g;
                }
            }
            let got = spec.letterbox.to_frame([sx / sum, sy / sum]);
            assert!(
                (got[0] - want[0]).abs() < 0.5 && (got[1] - want[1]).abs() < 0.5,
                "{family:?} ({u}, {v}) came back at {got:?}"
            );
        }
    }
}

#[test]
fn prompted_masks_then_run_give_the_island_area() {
    if !runtime() {
        return;
    }
    let o = orbit();
    let h = Harness::new();
    let n = 24;
    let scene = h.path("scene");
    // With the neighbour of the test above in the frames: the area is the prompted island's.
    render_with_neighbour(&o, &scene.join("footage"), n, [0.0, 260.0]);
    let out = h.path("out");
    h.atoll([
        "run",
        s(&scene),
        "--out",
        s(&out),
        "--reconstruct-model",
        s(&model("pi3_orbit.onnx")),
        "--segment-encoder",
        s(&model("sam_encoder.onnx")),
        "--segment-decoder",
        s(&model("sam_decoder.onnx")),
        "--model-width",
        "56",
        "--sample-ratio",
        "1",
        "--no-products",
    ])
    .success();
    assert_eq!(list_masks(&out.join("masks")).unwrap().len(), n);
    let report = read_json(&out.join("report.json"));
    let seg = &report["inference"]["segment"];
    assert_eq!(seg["prompted"]["family"], "sam");
    assert_eq!(seg["prompted"]["decoder"], "sam_decoder.onnx");
    assert_eq!(seg["prompted"]["frames"].as_array().unwrap().len(), n);
    let truth = std::f64::consts::PI * o.island_radius_m.powi(2);
    let area = report["area_m2"].as_f64().unwrap();
    println!(
        "run with SAM-prompted masks: area {area:.0} m² vs truth {truth:.0} m² ({:+.2} %)",
        100.0 * (area / truth - 1.0)
    );
    assert!((area / truth - 1.0).abs() < 0.05, "{area} vs {truth}");
    let schema = read_json(&repo_root().join("schemas/report.schema.json"));
    let validator = jsonschema::validator_for(&schema).unwrap();
    let errors: Vec<String> = validator
        .iter_errors(&report)
        .map(|e| e.to_string())
        .collect();
    assert!(errors.is_empty(), "{errors:#?}");
}
