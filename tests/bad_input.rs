//! The bad-input corpus: `atoll run` and `atoll measure` on small generated scenes with one file
//! broken each. Every case must exit with code 1, print one `atoll: error: ...` line that names
//! the offending file, never panic, and leave no product and no staging folder in `--out`.
//! docs/robustness.md lists the cases and their messages.

mod common;

use common::{files_below, Harness};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// A small clean scene, generated once per test run.
fn base_scene() -> &'static Path {
    static CELL: OnceLock<PathBuf> = OnceLock::new();
    CELL.get_or_init(|| common::small_scene("bad-input", 3))
}

/// A private copy of the base scene at `h`'s `scene/`, to break.
fn scene_copy(h: &Harness) -> PathBuf {
    let to = h.path("scene");
    copy_tree(base_scene(), &to);
    to
}

fn copy_tree(from: &Path, to: &Path) {
    for rel in files_below(from) {
        let target = to.join(&rel);
        std::fs::create_dir_all(target.parent().unwrap()).unwrap();
        std::fs::copy(from.join(&rel), target).unwrap();
    }
}

fn ply_path(scene: &Path) -> PathBuf {
    scene.join("reconstruction/pcd/combined_pcd.ply")
}

fn mask_paths(scene: &Path) -> Vec<PathBuf> {
    atoll::io::masks::list_masks(&scene.join("masks")).unwrap()
}

/// Runs `atoll run SCENE --out OUT -q` and checks the failure contract; returns stderr.
fn run_fails(h: &Harness, scene: &Path, names: &Path) -> String {
    let out = h.path("out");
    let run = h.atoll([
        "run".as_ref(),
        scene.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "-q".as_ref(),
    ]);
    check_failure(&run, &out, names)
}

/// The failure contract: exit code 1, one `atoll: error:` line naming `names`, no panic, and
/// nothing left in `out` (no product, no `.atoll-partial-*` staging folder).
fn check_failure(run: &common::Run, out: &Path, names: &Path) -> String {
    let stderr = run.stderr();
    assert_eq!(run.code(), 1, "exit code; stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    let lines: Vec<&str> = stderr.trim_end().lines().collect();
    assert_eq!(lines.len(), 1, "one line: {stderr}");
    assert!(lines[0].starts_with("atoll: error: "), "{stderr}");
    let name = names.display().to_string();
    assert!(stderr.contains(&name), "does not name {name}: {stderr}");
    assert_no_output(out);
    eprintln!("{stderr}");
    stderr
}

/// `out` is absent or empty: no file below it and no staging folder in it.
fn assert_no_output(out: &Path) {
    if out.exists() {
        assert!(files_below(out).is_empty(), "left: {:?}", files_below(out));
        let entries: Vec<_> = std::fs::read_dir(out)
            .unwrap()
            .flatten()
            .map(|e| e.file_name())
            .collect();
        assert!(entries.is_empty(), "left in the out folder: {entries:?}");
    }
}

fn ply_header(count: u64) -> Vec<u8> {
    format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {count}\nproperty float x\n\
         property float y\nproperty float z\nend_header\n"
    )
    .into_bytes()
}

fn floats(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

// --- PLY -------------------------------------------------------------------------------------

#[test]
fn ply_header_claiming_1e12_points_fails_before_allocating() {
    let h = Harness::new();
    let scene = scene_copy(&h);
    let ply = ply_path(&scene);
    let mut bytes = ply_header(1_000_000_000_000);
    bytes.extend(floats(&[1.0; 30]));
    std::fs::write(&ply, bytes).unwrap();
    let err = run_fails(&h, &scene, &ply);
    assert!(err.contains("claims 1000000000000"), "{err}");
}

#[test]
fn ply_truncated_body_names_the_file() {
    let h = Harness::new();
    let scene = scene_copy(&h);
    let ply = ply_path(&scene);
    let bytes = std::fs::read(&ply).unwrap();
    std::fs::write(&ply, &bytes[..bytes.len() - 7]).unwrap();
    let err = run_fails(&h, &scene, &ply);
    assert!(err.contains("truncated"), "{err}");
}

#[test]
fn ply_truncated_header_names_the_file() {
    let h = Harness::new();
    let scene = scene_copy(&h);
    let ply = ply_path(&scene);
    std::fs::write(
        &ply,
        b"ply\nformat binary_little_endian 1.0\nelement vertex 3\n",
    )
    .unwrap();
    let err = run_fails(&h, &scene, &ply);
    assert!(err.contains("ends before end_header"), "{err}");
}

#[test]
fn ply_header_claiming_fewer_points_than_the_file_holds_names_both_counts() {
    let h = Harness::new();
    let scene = scene_copy(&h);
    let ply = ply_path(&scene);
    let mut bytes = ply_header(2);
    bytes.extend(floats(&[1.0; 15]));
    std::fs::write(&ply, bytes).unwrap();
    let err = run_fails(&h, &scene, &ply);
    assert!(
        err.contains("claims 2 \"vertex\" records") && err.contains("the data holds 5 records"),
        "{err}"
    );
    let text = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n\
                property float z\nend_header\n0 0 0\n1 1 1\n2 2 2\n\n";
    std::fs::write(&ply, text).unwrap();
    let err = run_fails(&h, &scene, &ply);
    assert!(
        err.contains("claims 1 \"vertex\" records, but 2 non-empty lines"),
        "{err}"
    );
}

#[test]
fn ply_lying_count_in_ascii_names_the_file() {
    let h = Harness::new();
    let scene = scene_copy(&h);
    let ply = ply_path(&scene);
    let text = "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\n\
                property float z\nend_header\n0 0 0\n1 1 1\n";
    std::fs::write(&ply, text).unwrap();
    let err = run_fails(&h, &scene, &ply);
    assert!(err.contains("vertex"), "{err}");
}

#[test]
fn ply_without_z_names_the_file() {
    let h = Harness::new();
    let scene = scene_copy(&h);
    let ply = ply_path(&scene);
    let text = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n\
                property list uchar float z\nend_header\n0 0 1 5\n";
    std::fs::write(&ply, text).unwrap();
    let err = run_fails(&h, &scene, &ply);
    assert!(err.contains("no scalar property \"z\""), "{err}");
}

#[test]
fn ply_nan_coordinate_names_the_file_and_the_vertex() {
    let h = Harness::new();
    let scene = scene_copy(&h);
    let ply = ply_path(&scene);
    let mut bytes = ply_header(3);
    bytes.extend(floats(&[0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 2.0, f32::NAN, 2.0]));
    std::fs::write(&ply, bytes).unwrap();
    let err = run_fails(&h, &scene, &ply);
    assert!(err.contains("vertex 2 has a non-finite position"), "{err}");
}

#[test]
fn ply_infinite_coordinate_names_the_file_and_the_vertex() {
    let h = Harness::new();
    let scene = scene_copy(&h);
    let ply = ply_path(&scene);
    let text = "ply\nformat ascii 1.0\nelement vertex 2\nproperty double x\nproperty double y\n\
                property double z\nend_header\n0 0 0\n1e39 -inf 2\n";
    std::fs::write(&ply, text).unwrap();
    let err = run_fails(&h, &scene, &ply);
    assert!(err.contains("vertex 1 has a non-finite position"), "{err}");
}

#[test]
fn ply_with_no_points_names_the_reconstruction() {
    let h = Harness::new();
    let scene = scene_copy(&h);
    std::fs::write(ply_path(&scene), ply_header(0)).unwrap();
    let err = run_fails(&h, &scene, &scene.join("reconstruction"));
    assert!(err.contains("point cloud is empty"), "{err}");
}

// --- Tracking and poses ----------------------------------------------------------------------

fn tracking_path(scene: &Path) -> PathBuf {
    scene.join("footage/tracking.json")
}

fn edit_tracking(scene: &Path, edit: impl FnOnce(&mut serde_json::Value)) {
    let path = tracking_path(scene);
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    edit(&mut v);
    std::fs::write(&path, serde_json::to_string(&v).unwrap()).unwrap();
}

#[test]
fn truncated_tracking_names_the_file() {
    let h = Harness::new();
    let scene = scene_copy(&h);
    let path = tracking_path(&scene);
    let text = std::fs::read(&path).unwrap();
    std::fs::write(&path, &text[..text.len() / 3]).unwrap();
    let err = run_fails(&h, &scene, &path);
    assert!(err.contains("EOF"), "{err}");
}

#[test]
fn tracking_frame_count_disagreeing_names_the_counts() {
    let h = Harness::new();
    let scene = scene_copy(&h);
    edit_tracking(&scene, |v| {
        v["cameraFrames"].as_array_mut().unwrap().pop();
    });
    let err = run_fails(&h, &scene, &scene);
    assert!(err.contains("frame counts disagree"), "{err}");
    assert!(err.contains("tracking has 23"), "{err}");
}

#[test]
fn intrinsics_disagreeing_with_poses_name_the_file() {
    let h = Harness::new();
    let scene = scene_copy(&h);
    let path = scene.join("reconstruction/intrinsic.txt");
    let text = std::fs::read_to_string(&path).unwrap();
    let kept: Vec<&str> = text.lines().skip(1).collect();
    std::fs::write(&path, kept.join("\n")).unwrap();
    let err = run_fails(&h, &scene, &path);
    assert!(err.contains("found 23 intrinsics lines"), "{err}");
}

#[test]
fn poses_frame_count_disagreeing_names_the_counts() {
    let h = Harness::new();
    let scene = scene_copy(&h);
    for file in ["camera_poses.txt", "intrinsic.txt"] {
        let path = scene.join("reconstruction").join(file);
        let text = std::fs::read_to_string(&path).unwrap();
        let kept: Vec<&str> = text.lines().skip(1).collect();
        std::fs::write(&path, kept.join("\n")).unwrap();
    }
    let err = run_fails(&h, &scene, &scene);
    assert!(err.contains("reconstruction has 23 poses"), "{err}");
}

#[test]
fn nan_in_poses_names_the_file_and_line() {
    let h = Harness::new();
    let scene = scene_copy(&h);
    let path = scene.join("reconstruction/camera_poses.txt");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut values: Vec<&str> = lines[4].split_whitespace().collect();
    values[3] = "NaN";
    lines[4] = values.join(" ");
    std::fs::write(&path, lines.join("\n")).unwrap();
    let err = run_fails(&h, &scene, &path);
    assert!(err.contains("line 5, value 4: NaN is not finite"), "{err}");
}

/// Rewrites the rotation block of line `line` (from 1) of the scene's `camera_poses.txt`.
fn edit_pose_rotation(scene: &Path, line: usize, f: impl Fn(&mut [f64; 9])) -> PathBuf {
    let path = scene.join("reconstruction/camera_poses.txt");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut v: Vec<f64> = lines[line - 1]
        .split_whitespace()
        .map(|t| t.parse().unwrap())
        .collect();
    let mut r = [v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10]];
    f(&mut r);
    for (k, at) in [0, 1, 2, 4, 5, 6, 8, 9, 10].into_iter().enumerate() {
        v[at] = r[k];
    }
    lines[line - 1] = v
        .iter()
        .map(|x| format!("{x:e}"))
        .collect::<Vec<_>>()
        .join(" ");
    std::fs::write(&path, lines.join("\n")).unwrap();
    path
}

/// A change to a row-major 3×3 rotation block.
type RotationEdit = fn(&mut [f64; 9]);

#[test]
fn sheared_mirrored_and_zero_pose_rotations_name_the_file_and_line() {
    let cases: [(&str, RotationEdit, &str); 4] = [
        // The 0.5 shear: column 1 gains half of column 0.
        (
            "sheared",
            |r| {
                for row in 0..3 {
                    r[row * 3 + 1] += 0.5 * r[row * 3];
                }
            },
            "is sheared or scaled unevenly",
        ),
        (
            "mirrored",
            |r| r[..3].iter_mut().for_each(|x| *x = -*x),
            "is mirrored",
        ),
        ("zero", |r| r.fill(0.0), "is singular"),
        ("scaled along one axis", |r| r[0] *= 2.0, "scaled unevenly"),
    ];
    for (what, f, needle) in cases {
        let h = Harness::new();
        let scene = scene_copy(&h);
        let path = edit_pose_rotation(&scene, 7, f);
        let err = run_fails(&h, &scene, &path);
        assert!(err.contains("line 7: the rotation block"), "{what}: {err}");
        assert!(
            err.contains(needle) && err.contains("determinant"),
            "{what}: {err}"
        );
    }
}

#[test]
fn uniformly_scaled_pose_rotations_and_byte_order_marks_are_accepted() {
    let h = Harness::new();
    let scene = scene_copy(&h);
    edit_pose_rotation(&scene, 3, |r| r.iter_mut().for_each(|x| *x *= 0.37));
    for rel in ["reconstruction/camera_poses.txt", "footage/tracking.json"] {
        let path = scene.join(rel);
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, [&b"\xEF\xBB\xBF"[..], &bytes].concat()).unwrap();
    }
    let out = h.path("out");
    h.atoll([
        "run".as_ref(),
        scene.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "-q".as_ref(),
    ])
    .success();
    assert!(out.join("report.json").is_file());
}

#[test]
fn nan_in_tracking_names_the_file() {
    // JSON has no NaN; a huge number overflows to infinity and is refused by the parser.
    let h = Harness::new();
    let scene = scene_copy(&h);
    let path = tracking_path(&scene);
    let text = std::fs::read_to_string(&path).unwrap();
    let broken = text.replacen("\"altitude\":", "\"altitude\": 1e999, \"x\":", 1);
    assert_ne!(broken, text);
    std::fs::write(&path, broken).unwrap();
    let err = run_fails(&h, &scene, &path);
    assert!(
        err.contains("invalid Google Earth Studio tracking JSON"),
        "{err}"
    );
}

#[test]
fn tracked_cameras_all_at_one_point_name_the_tracking_file() {
    let h = Harness::new();
    let scene = scene_copy(&h);
    edit_tracking(&scene, |v| {
        let first = v["cameraFrames"][0]["coordinate"].clone();
        for f in v["cameraFrames"].as_array_mut().unwrap() {
            f["coordinate"] = first.clone();
        }
    });
    let tracking = tracking_path(&scene);
    let err = run_fails(&h, &scene, &tracking);
    let expected = format!(
        "{}: aligning the reconstruction to the tracked cameras: all tracked camera centres \
         are at one point",
        tracking.display()
    );
    assert!(err.contains(&expected), "{err}");
}

#[test]
fn reconstructed_cameras_all_at_one_point_fail_cleanly() {
    let h = Harness::new();
    let scene = scene_copy(&h);
    let path = scene.join("reconstruction/camera_poses.txt");
    let text = std::fs::read_to_string(&path).unwrap();
    let first = text.lines().next().unwrap().to_string();
    let same: Vec<&str> = text.lines().map(|_| first.as_str()).collect();
    std::fs::write(&path, same.join("\n")).unwrap();
    let err = run_fails(&h, &scene, &scene);
    assert!(err.contains("aligning"), "{err}");
}

// --- Masks -----------------------------------------------------------------------------------

fn rewrite_masks(scene: &Path, f: impl Fn(u32, u32) -> atoll::method::mask::Mask) {
    map_masks(scene, |m| f(m.width(), m.height()));
}

fn map_masks(scene: &Path, f: impl Fn(&atoll::method::mask::Mask) -> atoll::method::mask::Mask) {
    for path in mask_paths(scene) {
        let m = atoll::io::masks::read_mask_file(&path).unwrap();
        let file = std::fs::File::create(&path).unwrap();
        atoll::io::masks::write_mask(file, &f(&m)).unwrap();
    }
}

fn full(w: u32, h: u32) -> atoll::method::mask::Mask {
    atoll::method::mask::Mask::new(w, h, vec![true; (w * h) as usize]).unwrap()
}

#[test]
fn empty_masks_name_the_masks_folder() {
    let h = Harness::new();
    let scene = scene_copy(&h);
    rewrite_masks(&scene, atoll::method::mask::Mask::empty);
    let masks = scene.join("masks");
    let err = run_fails(&h, &scene, &masks);
    let expected = format!(
        "{}: no frame's mask marks any island pixel: check the segmentation",
        masks.display()
    );
    assert!(err.contains(&expected), "{err}");
}

#[test]
fn all_white_masks_name_the_masks_folder() {
    let h = Harness::new();
    let scene = scene_copy(&h);
    rewrite_masks(&scene, full);
    let masks = scene.join("masks");
    let err = run_fails(&h, &scene, &masks);
    let expected = format!(
        "{}: every mask marks every pixel as island: the segmenter found no sea",
        masks.display()
    );
    assert!(err.contains(&expected), "{err}");
}

#[test]
fn inverted_masks_are_refused_naming_the_masks_folder() {
    // Island 0 and sea 255, a common export mistake: refused before the area and the shore,
    // which would otherwise run on 57 times the island.
    let h = Harness::new();
    let scene = scene_copy(&h);
    map_masks(&scene, |m| {
        let bits = m.bits().iter().map(|b| !b).collect();
        atoll::method::mask::Mask::new(m.width(), m.height(), bits).unwrap()
    });
    let masks = scene.join("masks");
    let err = run_fails(&h, &scene, &masks);
    let expected = format!("{}: the masks look inverted", masks.display());
    assert!(err.contains(&expected), "{err}");
}

#[test]
fn masks_shifted_by_a_quarter_of_the_frame_are_refused() {
    // Masks of another render, or a listing gone wrong: every mask shifted right by a quarter of
    // its width (wrapping round). Before the agreement gate: exit 0 with a seventh of the area.
    let h = Harness::new();
    let scene = scene_copy(&h);
    map_masks(&scene, |m| {
        let (w, hh) = (m.width() as usize, m.height() as usize);
        let bits = (0..w * hh)
            .map(|i| {
                let (u, v) = (i % w, i / w);
                m.bits()[v * w + (u + w - w / 4) % w]
            })
            .collect();
        atoll::method::mask::Mask::new(m.width(), m.height(), bits).unwrap()
    });
    let masks = scene.join("masks");
    let err = run_fails(&h, &scene, &masks);
    let expected = format!(
        "{}: the masks do not agree with each other through the cloud",
        masks.display()
    );
    assert!(err.contains(&expected), "{err}");
    assert!(err.contains("--accept-poor-masks"), "{err}");
}

#[test]
fn masks_all_white_but_one_are_measured() {
    // Only when every mask is full is the segmentation refused: one frame with sea is enough.
    let h = Harness::new();
    let scene = scene_copy(&h);
    let keep = mask_paths(&scene)[3].clone();
    let kept = std::fs::read(&keep).unwrap();
    rewrite_masks(&scene, full);
    std::fs::write(&keep, kept).unwrap();
    let out = h.path("out");
    let run = h.atoll([
        "run".as_ref(),
        scene.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "-q".as_ref(),
    ]);
    assert_eq!(run.code(), 0, "{}", run.stderr());
    assert!(out.join("report.json").is_file());
}

#[test]
fn one_mask_of_the_wrong_size_names_the_file() {
    let h = Harness::new();
    let scene = scene_copy(&h);
    let bad = mask_paths(&scene)[5].clone();
    let file = std::fs::File::create(&bad).unwrap();
    atoll::io::masks::write_mask(file, &full(100, 100)).unwrap();
    let err = run_fails(&h, &scene, &bad);
    assert!(err.contains("100×100"), "{err}");
}

#[test]
fn masks_of_another_aspect_ratio_name_the_first_mask() {
    let h = Harness::new();
    let scene = scene_copy(&h);
    rewrite_masks(&scene, |_, _| full(100, 100));
    let err = run_fails(&h, &scene, &mask_paths(&scene)[0]);
    assert!(
        err.contains("mask size 100×100 pixels has another aspect ratio than the 480×270 render"),
        "{err}"
    );
    assert!(err.contains("tracking.json"), "{err}");
}

#[test]
fn masks_scaled_with_rounding_are_accepted() {
    // 480×270 scaled by 1/3.7 is 129.7×72.97: 130×73 keeps the ratio within rounding.
    let h = Harness::new();
    let scene = scene_copy(&h);
    rewrite_masks(&scene, |_, _| atoll::method::mask::Mask::empty(130, 73));
    let err = run_fails(&h, &scene, &scene.join("masks"));
    assert!(!err.contains("aspect ratio"), "{err}");
    assert!(err.contains("no frame's mask marks any island"), "{err}");
}

#[test]
fn corrupt_mask_names_the_file() {
    let h = Harness::new();
    let scene = scene_copy(&h);
    let bad = mask_paths(&scene)[7].clone();
    let bytes = std::fs::read(&bad).unwrap();
    std::fs::write(&bad, &bytes[..bytes.len() / 2]).unwrap();
    let err = run_fails(&h, &scene, &bad);
    assert!(err.contains("invalid mask PNG"), "{err}");
}

#[test]
fn mask_claiming_a_huge_size_names_the_file() {
    let h = Harness::new();
    let scene = scene_copy(&h);
    let bad = mask_paths(&scene)[0].clone();
    // A valid IHDR for 100 000 × 100 000 pixels and nothing else.
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = b"IHDR".to_vec();
    ihdr.extend(100_000u32.to_be_bytes());
    ihdr.extend(100_000u32.to_be_bytes());
    ihdr.extend([1, 0, 0, 0, 0]);
    png.extend(13u32.to_be_bytes());
    png.extend(&ihdr);
    png.extend(crc32(&ihdr).to_be_bytes());
    std::fs::write(&bad, png).unwrap();
    let err = run_fails(&h, &scene, &bad);
    assert!(err.contains("exceeds"), "{err}");
}

/// CRC-32 (ISO 3309, as PNG uses).
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

// --- Paths and output ------------------------------------------------------------------------

#[test]
fn non_utf8_scene_path_works() {
    use std::os::unix::ffi::OsStrExt;
    let h = Harness::new();
    let name = std::ffi::OsStr::from_bytes(b"scene-\xff\xfe-island");
    let scene = h.root().join(name);
    copy_tree(base_scene(), &scene);
    let out = h.root().join(std::ffi::OsStr::from_bytes(b"out-\xff"));
    let run = h.atoll([
        "run".as_ref(),
        scene.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "-q".as_ref(),
    ]);
    assert_eq!(run.code(), 0, "{}", run.stderr());
    assert!(out.join("report.json").is_file());
    assert!(!run.stderr().contains("panicked"));
}

#[test]
fn non_utf8_missing_scene_fails_cleanly() {
    use std::os::unix::ffi::OsStrExt;
    let h = Harness::new();
    let scene = h.root().join(std::ffi::OsStr::from_bytes(b"gone-\xff"));
    let out = h.path("out");
    let run = h.atoll([
        "run".as_ref(),
        scene.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    check_failure(&run, &out, Path::new("gone-\u{fffd}"));
}

#[test]
fn out_folder_under_a_regular_file_fails_cleanly() {
    let h = Harness::new();
    let file = h.path("a-file");
    std::fs::write(&file, b"x").unwrap();
    let out = file.join("out");
    let run = h.atoll([
        "run".as_ref(),
        base_scene().as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "-q".as_ref(),
    ]);
    check_failure(&run, &out, &out);
    assert_eq!(std::fs::read(&file).unwrap(), b"x");
}

#[test]
fn read_only_out_folder_fails_cleanly() {
    use std::os::unix::fs::PermissionsExt;
    let h = Harness::new();
    let out = h.path("locked");
    std::fs::create_dir(&out).unwrap();
    std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o555)).unwrap();
    // Root ignores permissions: skip when a probe write succeeds.
    let probe = out.join("probe");
    if std::fs::write(&probe, b"").is_ok() {
        std::fs::remove_file(&probe).unwrap();
        eprintln!("skipped: running with permission to write a read-only folder (root)");
        return;
    }
    let run = h.atoll([
        "run".as_ref(),
        base_scene().as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "-q".as_ref(),
    ]);
    let result = std::panic::catch_unwind(|| check_failure(&run, &out, &out));
    std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o755)).unwrap();
    result.unwrap();
}

#[test]
fn failure_while_committing_products_leaves_no_partial_product() {
    // A folder where a product must land: every product is written (staged), then the commit
    // fails before any file is moved into place.
    let h = Harness::new();
    let out = h.path("out");
    let blocker = out.join("report.json");
    std::fs::create_dir_all(blocker.join("keep")).unwrap();
    std::fs::write(blocker.join("keep/file"), b"mine").unwrap();
    let run = h.atoll([
        "run".as_ref(),
        base_scene().as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "-q".as_ref(),
    ]);
    let stderr = run.stderr();
    assert_eq!(run.code(), 1, "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("report.json"), "{stderr}");
    assert_eq!(files_below(&out), vec!["report.json/keep/file".to_string()]);
    let names: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert_eq!(names, vec![std::ffi::OsString::from("report.json")]);
}

#[test]
fn measure_with_a_missing_tracking_file_names_it() {
    let h = Harness::new();
    let scene = base_scene();
    let out = h.path("out");
    let tracking = h.path("no-such-tracking.json");
    let run = h.atoll([
        "measure".as_ref(),
        "--tracking".as_ref(),
        tracking.as_os_str(),
        "--reconstruction".as_ref(),
        scene.join("reconstruction").as_os_str(),
        "--masks".as_ref(),
        scene.join("masks").as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "-q".as_ref(),
    ]);
    let err = check_failure(&run, &out, &tracking);
    assert!(err.contains("cannot read"), "{err}");
}

#[test]
fn an_origin_far_from_the_cameras_names_the_distance() {
    // Before: "no island point falls inside the coastline; check both are in the same ENU frame".
    let h = Harness::new();
    let scene = scene_copy(&h);
    let out = h.path("out");
    let run = h.atoll([
        "run".as_ref(),
        scene.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "-q".as_ref(),
        "--origin".as_ref(),
        "41.5,-73.0".as_ref(),
    ]);
    let err = check_failure(&run, &out, &scene);
    assert!(
        err.contains("the ENU origin lies") && err.contains("km from the cameras"),
        "{err}"
    );
}
