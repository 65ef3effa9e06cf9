//! Every committed fuzz input, `tests/corpus/fuzz/TARGET/*`, run through the fuzz targets' own
//! code (`fuzz/src/lib.rs`, compiled in here) on stable Rust: each must read as `Ok` or `Err`
//! without a panic and keep the target's checks. The inputs are the crashes the fuzzers found
//! (kept after the fix) and hand-made hostile files; docs/robustness.md lists them.
//!
//! `cargo test --release --test fuzz_regressions -- --ignored write_seed_corpus` writes the
//! fuzzers' seed corpora into `fuzz/corpus/` from the shipped sample and generated files.

#[path = "../fuzz/src/lib.rs"]
mod targets;

mod common;

use common::repo_root;
use std::path::{Path, PathBuf};

/// A fuzz target's entry point.
type Target = fn(&[u8]);

/// The targets, by folder name.
const TARGETS: [(&str, Target); 9] = [
    ("ply", targets::ply),
    ("tracking", targets::tracking),
    ("poses", targets::poses),
    ("esp", targets::esp),
    ("mask", targets::mask),
    ("manifest", targets::manifest),
    ("geojson", targets::geojson),
    ("shapefile", targets::shapefile),
    ("gpkg", targets::gpkg),
];

fn corpus(target: &str) -> PathBuf {
    repo_root().join("tests/corpus/fuzz").join(target)
}

fn inputs(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|entries| entries.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    files.retain(|p| p.is_file());
    files.sort();
    files
}

/// Runs every input of `target` and reports each one that panics, by file name.
fn replay(target: &str, run: Target) {
    let files = inputs(&corpus(target));
    assert!(
        !files.is_empty(),
        "no inputs in {}",
        corpus(target).display()
    );
    let mut failures = Vec::new();
    for path in &files {
        let bytes = std::fs::read(path).unwrap();
        if std::panic::catch_unwind(|| run(&bytes)).is_err() {
            failures.push(path.display().to_string());
        }
    }
    assert!(failures.is_empty(), "{target}: panicked on {failures:#?}");
}

#[test]
fn ply_inputs() {
    replay("ply", targets::ply);
}

#[test]
fn tracking_inputs() {
    replay("tracking", targets::tracking);
}

#[test]
fn poses_inputs() {
    replay("poses", targets::poses);
}

#[test]
fn esp_inputs() {
    replay("esp", targets::esp);
}

#[test]
fn mask_inputs() {
    replay("mask", targets::mask);
}

#[test]
fn manifest_inputs() {
    replay("manifest", targets::manifest);
}

#[test]
fn geojson_inputs() {
    replay("geojson", targets::geojson);
}

#[test]
fn shapefile_inputs() {
    replay("shapefile", targets::shapefile);
}

#[test]
fn gpkg_inputs() {
    replay("gpkg", targets::gpkg);
}

#[test]
fn every_target_has_a_corpus_folder() {
    let mut names: Vec<String> = std::fs::read_dir(repo_root().join("tests/corpus/fuzz"))
        .unwrap()
        .flatten()
        .filter(|e| e.path().is_dir())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let mut want: Vec<String> = TARGETS.iter().map(|t| t.0.to_string()).collect();
    want.sort();
    assert_eq!(
        names, want,
        "one folder per fuzz target in tests/corpus/fuzz"
    );
}

#[test]
fn split_parts_inverts_join_parts() {
    let parts: [&[u8]; 3] = [b"shp", b"", b"dbf"];
    let joined = targets::join_parts(&parts);
    assert_eq!(targets::split_parts(&joined), parts.to_vec());
    assert_eq!(targets::split_parts(b"one"), vec![&b"one"[..]]);
}

/// Writes the seed corpora of every target into fuzz/corpus/TARGET/ (run by hand).
#[test]
#[ignore = "writes fuzz/corpus; run by hand before fuzzing"]
fn write_seed_corpus() {
    use atoll::method::cloud::PointCloud;
    let root = repo_root().join("fuzz/corpus");
    let put = |target: &str, name: &str, bytes: &[u8]| {
        let dir = root.join(target);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(name), bytes).unwrap();
    };
    let sample = repo_root().join("samples/liberty");
    // PLY: small binary clouds with and without colours, an ASCII one with a face list, the
    // sample's first points.
    let cloud = PointCloud {
        positions: vec![[0.5, -1.0, 2.0], [1.0, 2.0, 3.0], [-4.0, 5.5, 0.0]],
        colors: Some(vec![[1, 2, 3], [4, 5, 6], [7, 8, 9]]),
    };
    let mut bin = Vec::new();
    atoll::io::ply::write_ply(&mut bin, &cloud).unwrap();
    put("ply", "binary_rgb.ply", &bin);
    let plain = PointCloud {
        colors: None,
        ..cloud.clone()
    };
    let mut bin = Vec::new();
    atoll::io::ply::write_ply(&mut bin, &plain).unwrap();
    put("ply", "binary.ply", &bin);
    put(
        "ply",
        "ascii_faces.ply",
        b"ply\nformat ascii 1.0\ncomment c\nelement vertex 3\nproperty double x\n\
          property double y\nproperty double z\nproperty ushort red\nproperty ushort green\n\
          property ushort blue\nelement face 1\nproperty list uchar int vertex_indices\n\
          end_header\n0 0 0 1 2 3\n1 0 0 4 5 6\n0 1 0 7 8 9\n3 0 1 2\n",
    );
    put(
        "ply",
        "big_endian_face_first.ply",
        &[
            &b"ply\nformat binary_big_endian 1.0\nelement face 1\nproperty list uchar int i\n\
               element vertex 1\nproperty float x\nproperty float y\nproperty float z\n\
               end_header\n"[..],
            &[1, 0, 0, 0, 7],
            &1.0f32.to_be_bytes(),
            &2.0f32.to_be_bytes(),
            &3.0f32.to_be_bytes(),
        ]
        .concat(),
    );
    let sample_ply = std::fs::read(sample.join("reconstruction/pcd/combined_pcd.ply")).unwrap();
    put(
        "ply",
        "sample_head.ply",
        &sample_ply[..sample_ply.len().min(600)],
    );
    // Tracking: the sample cut to two frames.
    let t = atoll::io::ges::read_tracking_file(&sample.join("footage/tracking.json")).unwrap();
    let two = atoll::io::ges::Tracking {
        frames: t.frames[..2].to_vec(),
        ..t
    };
    let mut json = Vec::new();
    atoll::io::ges::write_tracking(&mut json, &two).unwrap();
    put("tracking", "two_frames.json", &json);
    // Poses and intrinsics: the sample's first lines.
    for (name, file) in [
        ("poses.txt", "reconstruction/camera_poses.txt"),
        ("intrinsic.txt", "reconstruction/intrinsic.txt"),
    ] {
        let text = std::fs::read_to_string(sample.join(file)).unwrap();
        let head: Vec<&str> = text.lines().take(3).collect();
        put("poses", name, head.join("\n").as_bytes());
    }
    // .esp: a planned orbit of 4 frames.
    let site = atoll::method::plan::Site {
        name: "Liberty Island".into(),
        latitude_deg: 40.6892,
        longitude_deg: -74.0445,
        extent_m: 500.0,
    };
    let cfg = atoll::method::plan::PlanConfig {
        frames: 4,
        ..atoll::method::plan::PlanConfig::default()
    };
    let plan = atoll::method::plan::plan_orbit(&site, &cfg).unwrap();
    let mut esp = Vec::new();
    atoll::io::esp::write_esp(&mut esp, &atoll::io::esp::EspProject::from_plan(&plan)).unwrap();
    put("esp", "orbit4.esp", &esp);
    // Masks: two of the sample's, and a small written one.
    for name in ["frame_0000.png", "frame_0045.png"] {
        put(
            "mask",
            name,
            &std::fs::read(sample.join("masks").join(name)).unwrap(),
        );
    }
    let m = atoll::method::mask::Mask::new(5, 3, (0..15).map(|i| i % 3 == 0).collect()).unwrap();
    let mut png = Vec::new();
    atoll::io::masks::write_mask(&mut png, &m).unwrap();
    put("mask", "small.png", &png);
    // Manifests.
    put(
        "manifest",
        "atlas.toml",
        b"[[island]]\nname = \"Liberty Island\"\nscene = \"scenes/liberty\"\n\
          reference = \"ref.geojson\"\n\n[[island]]\nname = \"Matiu\"\nlat = -41.26\n\
          lon = 174.87\nextent_m = 900\n\n[[island]]\nname = \"Somes\"\nquery = \"Somes Island\"\n",
    );
    put(
        "manifest",
        "atlas.csv",
        b"name,scene,lat,lon,query,reference,extent_m\n\"Liberty, NY\",scenes/l,,,,r.shp,\n\
          Matiu,,-41.26,174.87,,,900\nSomes,,,,\"Somes \"\"Island\"\"\",,\n",
    );
    // GeoJSON: the sample outline and the shared real references.
    put(
        "geojson",
        "liberty.geojson",
        &std::fs::read(sample.join("outline.geojson")).unwrap(),
    );
    for entry in std::fs::read_dir(sample.join("../../../shared/reference"))
        .into_iter()
        .flatten()
    {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "geojson") {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            put("geojson", &name, &std::fs::read(&p).unwrap());
        }
    }
    // Shapefile: a square with a hole and a NAME attribute, as shp / shx / dbf / prj.
    let tmp = tempfile::tempdir().unwrap();
    let shp = tmp.path().join("ref.shp");
    let table = shapefile::dbase::TableWriterBuilder::new()
        .add_character_field("NAME".try_into().unwrap(), 20);
    let mut w = shapefile::Writer::from_path(&shp, table).unwrap();
    let pt = shapefile::Point::new;
    let square = |x: f64, y: f64, s: f64| {
        vec![
            pt(x, y),
            pt(x, y + s),
            pt(x + s, y + s),
            pt(x + s, y),
            pt(x, y),
        ]
    };
    let mut hole = square(971_950.0, 190_400.0, 20.0);
    hole.reverse();
    let polygon = shapefile::Polygon::with_rings(vec![
        shapefile::PolygonRing::Outer(square(971_900.0, 190_370.0, 100.0)),
        shapefile::PolygonRing::Inner(hole),
    ]);
    let mut rec = shapefile::dbase::Record::default();
    rec.insert(
        "NAME".into(),
        shapefile::dbase::FieldValue::Character(Some("Liberty Island".into())),
    );
    w.write_shape_and_record(&polygon, &rec).unwrap();
    drop(w);
    let read = |ext: &str| std::fs::read(shp.with_extension(ext)).unwrap();
    let prj_text: &[u8] = b"PROJCS[\"NAD_1983_StatePlane_New_York_Long_Island_FIPS_3104_Feet\",\
        GEOGCS[\"GCS_North_American_1983\",DATUM[\"D_North_American_1983\",SPHEROID[\"GRS_1980\",\
        6378137.0,298.257222101]],PRIMEM[\"Greenwich\",0.0],UNIT[\"Degree\",0.0174532925199433]],\
        PROJECTION[\"Lambert_Conformal_Conic\"],PARAMETER[\"False_Easting\",984250.0],\
        PARAMETER[\"False_Northing\",0.0],PARAMETER[\"Central_Meridian\",-74.0],\
        PARAMETER[\"Standard_Parallel_1\",40.66666666666666],PARAMETER[\"Standard_Parallel_2\",\
        41.03333333333333],PARAMETER[\"Latitude_Of_Origin\",40.16666666666666],UNIT[\"Foot_US\",\
        0.3048006096012192]]";
    let (s, x, d) = (read("shp"), read("shx"), read("dbf"));
    put(
        "shapefile",
        "square_hole.bin",
        &targets::join_parts(&[&s, &x, &d, prj_text]),
    );
    put(
        "shapefile",
        "no_shx_no_prj.bin",
        &targets::join_parts(&[&s, b"", &d]),
    );
    // GeoPackage: a generated file, and template inputs with a polygon blob.
    let mut wkb = vec![1u8];
    wkb.extend_from_slice(&3u32.to_le_bytes());
    wkb.extend_from_slice(&1u32.to_le_bytes());
    wkb.extend_from_slice(&5u32.to_le_bytes());
    for (x, y) in [
        (0.0, 0.0),
        (100.0, 0.0),
        (100.0, 100.0),
        (0.0, 100.0),
        (0.0, 0.0),
    ] {
        wkb.extend_from_slice(&(1_750_000.0f64 + x).to_le_bytes());
        wkb.extend_from_slice(&(5_430_000.0f64 + y).to_le_bytes());
    }
    let mut blob = vec![b'G', b'P', 0, 1];
    blob.extend_from_slice(&2193i32.to_le_bytes());
    blob.extend_from_slice(&wkb);
    put(
        "gpkg",
        "template_polygon.bin",
        &[&[1u8][..], &blob].concat(),
    );
    put(
        "gpkg",
        "template_wkt.bin",
        &[&[1u8][..], &targets::join_parts(&[&blob, prj_text])].concat(),
    );
    let file = tmp.path().join("whole.gpkg");
    targets::build_gpkg(&file, &blob, None).unwrap();
    put(
        "gpkg",
        "whole_file.bin",
        &[&[0u8][..], &std::fs::read(&file).unwrap()].concat(),
    );
}
