//! The parser entry points the fuzz targets drive, one function per target. Each takes the raw
//! fuzz input, runs it through atoll's public readers (the same calls the binary makes) and
//! checks what a successful read promises; an `Err` is always fine, a panic is a bug.
//!
//! The same file is compiled into `tests/fuzz_regressions.rs` (by `#[path]`), so every committed
//! crashing input runs through exactly this code on stable Rust. It must therefore use only
//! crates that atoll itself depends on (or has as dev-dependencies).

use std::path::{Path, PathBuf};

use atoll::atlas::{parse_manifest, ManifestFormat};
use atoll::io::esp::{read_esp, write_esp};
use atoll::io::ges::{read_tracking, write_tracking};
use atoll::io::masks::{read_mask, read_mask_file, write_mask};
use atoll::io::outline::parse_outline;
use atoll::io::pilong::{read_intrinsics, read_poses, write_poses};
use atoll::io::ply::{read_ply, read_ply_file, write_ply};
use atoll::io::reference::{
    parse_reference_geojson, read_reference_file, ReferenceOptions, ReferenceSelection,
};
use atoll::method::geodesy::LocalFrame;

/// Separates the files of a multi-file input (`shapefile`, `gpkg`).
pub const SPLIT: &[u8] = b"ATOLLSPLIT";

/// Splits `data` at every [`SPLIT`].
pub fn split_parts(data: &[u8]) -> Vec<&[u8]> {
    let mut parts = Vec::new();
    let mut rest = data;
    while let Some(at) = rest.windows(SPLIT.len()).position(|w| w == SPLIT) {
        parts.push(&rest[..at]);
        rest = &rest[at + SPLIT.len()..];
    }
    parts.push(rest);
    parts
}

/// Joins files into one multi-file input (the inverse of [`split_parts`]).
pub fn join_parts(parts: &[&[u8]]) -> Vec<u8> {
    parts.join(SPLIT)
}

/// A fresh scratch folder for the readers that need a file.
fn scratch() -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix("atoll-fuzz-")
        .tempdir()
        .expect("a scratch folder in the temporary directory")
}

fn write_file(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).expect("writing a scratch file");
    path
}

/// PLY: [`read_ply`] from memory and [`read_ply_file`] from a file must agree (the file path
/// checks the header's counts against the file length first and reserves accordingly); a cloud
/// read has only finite positions, colours matching them, and survives [`write_ply`].
pub fn ply(data: &[u8]) {
    let from_reader = read_ply(data);
    let dir = scratch();
    let path = write_file(dir.path(), "cloud.ply", data);
    let from_file = read_ply_file(&path);
    match (&from_reader, &from_file) {
        (Ok(a), Ok(b)) => assert_eq!(a, b, "read_ply and read_ply_file disagree"),
        (Err(_), Err(e)) => assert!(e.to_string().contains("cloud.ply"), "{e}"),
        (a, b) => panic!(
            "read_ply and read_ply_file disagree: {:?} vs {:?}",
            a.as_ref().err().map(|e| e.to_string()),
            b.as_ref().err().map(|e| e.to_string())
        ),
    }
    if let Ok(cloud) = from_reader {
        assert!(cloud.positions.iter().flatten().all(|v| v.is_finite()));
        if let Some(c) = &cloud.colors {
            assert_eq!(c.len(), cloud.positions.len());
        }
        let mut bytes = Vec::new();
        write_ply(&mut bytes, &cloud).expect("writing a cloud that was read");
        assert_eq!(read_ply(&bytes[..]).expect("reading back"), cloud);
    }
}

/// Google Earth Studio tracking JSON: a tracking read has frames, gives cameras, and writes
/// back to a file that reads back equal.
pub fn tracking(data: &[u8]) {
    let Ok(t) = read_tracking(data) else {
        return;
    };
    assert!(!t.frames.is_empty());
    let frame = LocalFrame::new(t.centroid_origin());
    assert_eq!(t.cameras_enu(&frame).len(), t.frames.len());
    let _ = t.intrinsics(t.frames.len() - 1);
    let mut out = Vec::new();
    write_tracking(&mut out, &t).expect("writing a tracking that was read");
    assert_eq!(read_tracking(&out[..]).expect("reading back"), t);
}

/// `camera_poses.txt` and `intrinsic.txt`: poses read write back bit for bit.
pub fn poses(data: &[u8]) {
    if let Ok(poses) = read_poses(data) {
        assert!(!poses.is_empty());
        let mut out = Vec::new();
        write_poses(&mut out, &poses).expect("writing poses that were read");
        assert_eq!(read_poses(&out[..]).expect("reading back"), poses);
    }
    if let Ok(k) = read_intrinsics(data) {
        assert!(k.iter().all(|k| k[0] > 0.0 && k[1] > 0.0));
    }
}

/// `.esp` projects: a project read evaluates at its first, middle and last frame and writes.
pub fn esp(data: &[u8]) {
    let Ok(p) = read_esp(data) else {
        return;
    };
    let n = p.rendered_frames();
    for i in [0, n / 2, n - 1] {
        let _ = p.frame(i);
    }
    let mut out = Vec::new();
    let _ = write_esp(&mut out, &p);
}

/// Mask PNGs: a mask read has one flag per pixel, and round-trips through [`write_mask`]; the
/// file reader agrees with the memory reader.
pub fn mask(data: &[u8]) {
    let from_reader = read_mask(std::io::Cursor::new(data));
    if let Ok(m) = &from_reader {
        assert_eq!(
            m.bits().len() as u64,
            u64::from(m.width()) * u64::from(m.height())
        );
        let mut png = Vec::new();
        write_mask(&mut png, m).expect("writing a mask that was read");
        assert_eq!(
            &read_mask(std::io::Cursor::new(&png)).expect("reading back"),
            m
        );
    }
    let dir = scratch();
    let path = write_file(dir.path(), "frame_0000.png", data);
    let from_file = read_mask_file(&path);
    assert_eq!(from_reader.ok(), from_file.ok());
}

/// Atlas manifests, as TOML and as CSV: a manifest read lists islands with unique slugs.
pub fn manifest(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    for format in [ManifestFormat::Toml, ManifestFormat::Csv] {
        if let Ok(m) = parse_manifest(&text, format, Path::new("/base")) {
            assert!(!m.islands.is_empty());
            let mut slugs: Vec<&str> = m.islands.iter().map(|e| e.slug.as_str()).collect();
            slugs.sort_unstable();
            let n = slugs.len();
            slugs.dedup();
            assert_eq!(slugs.len(), n, "duplicate slugs");
        }
    }
}

/// GeoJSON outlines and references: what is read lies in lon/lat.
pub fn geojson(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    let in_range = |x: f64, y: f64| (-180.0..=180.0).contains(&x) && (-90.0..=90.0).contains(&y);
    for selection in [
        ReferenceSelection::All,
        ReferenceSelection::Feature("Liberty Island".into()),
    ] {
        let opts = ReferenceOptions {
            selection,
            crs_override: None,
        };
        if let Ok(r) = parse_reference_geojson(&text, &opts) {
            for p in &r.polygons_lonlat.0 {
                assert!(p.exterior().0.iter().all(|c| in_range(c.x, c.y)));
            }
        }
    }
    if let Ok(mp) = parse_outline(&text) {
        for p in &mp.0 {
            assert!(p.exterior().0.iter().all(|c| in_range(c.x, c.y)));
        }
    }
}

/// Shapefiles: the input is `.shp`, `.shx`, `.dbf` and `.prj` joined by [`SPLIT`] (an empty or
/// absent part is a missing file), read with [`read_reference_file`].
pub fn shapefile(data: &[u8]) {
    let parts = split_parts(data);
    let dir = scratch();
    let path = write_file(dir.path(), "ref.shp", parts[0]);
    for (ext, part) in ["shx", "dbf", "prj"].iter().zip(parts.iter().skip(1)) {
        if !part.is_empty() {
            write_file(dir.path(), &format!("ref.{ext}"), part);
        }
    }
    if let Err(e) = read_reference_file(&path, &ReferenceOptions::default()) {
        assert!(e.to_string().contains("ref.shp"), "{e}");
    }
}

/// GeoPackages. First byte 0: the rest is the whole file. Otherwise the rest is a geometry blob
/// and an optional SRS definition (WKT) joined by [`SPLIT`], put into a minimal valid
/// GeoPackage (a definition makes the SRS organisation `NONE`, so the WKT is parsed).
pub fn gpkg(data: &[u8]) {
    let Some((&mode, rest)) = data.split_first() else {
        return;
    };
    let dir = scratch();
    let path = dir.path().join("ref.gpkg");
    if mode == 0 {
        std::fs::write(&path, rest).expect("writing a scratch file");
    } else {
        let parts = split_parts(rest);
        let definition = parts
            .get(1)
            .map(|d| String::from_utf8_lossy(d).into_owned());
        build_gpkg(&path, parts[0], definition.as_deref()).expect("building a GeoPackage");
    }
    if let Err(e) = read_reference_file(&path, &ReferenceOptions::default()) {
        assert!(e.to_string().contains("ref.gpkg"), "{e}");
    }
}

/// A minimal GeoPackage at `path` with one feature whose geometry is `blob`.
pub fn build_gpkg(path: &Path, blob: &[u8], definition: Option<&str>) -> rusqlite::Result<()> {
    let db = rusqlite::Connection::open(path)?;
    db.execute_batch(
        "PRAGMA journal_mode = OFF; PRAGMA synchronous = OFF;
         CREATE TABLE gpkg_spatial_ref_sys (srs_name TEXT, srs_id INTEGER PRIMARY KEY,
           organization TEXT, organization_coordsys_id INTEGER, definition TEXT, description TEXT);
         CREATE TABLE gpkg_contents (table_name TEXT PRIMARY KEY, data_type TEXT, identifier TEXT,
           srs_id INTEGER);
         INSERT INTO gpkg_contents VALUES ('coast', 'features', 'coast', 2193);
         CREATE TABLE gpkg_geometry_columns (table_name TEXT, column_name TEXT,
           geometry_type_name TEXT, srs_id INTEGER, z INTEGER, m INTEGER);
         INSERT INTO gpkg_geometry_columns VALUES ('coast', 'geom', 'POLYGON', 2193, 0, 0);
         CREATE TABLE coast (fid INTEGER PRIMARY KEY, geom BLOB, name TEXT);",
    )?;
    match definition {
        Some(wkt) => db.execute(
            "INSERT INTO gpkg_spatial_ref_sys VALUES ('custom', 2193, 'NONE', 0, ?1, '')",
            [wkt],
        )?,
        None => db.execute(
            "INSERT INTO gpkg_spatial_ref_sys VALUES ('NZTM', 2193, 'EPSG', 2193, 'undefined', '')",
            [],
        )?,
    };
    db.execute(
        "INSERT INTO coast (geom, name) VALUES (?1, 'Fuzz Island')",
        [blob],
    )?;
    Ok(())
}
