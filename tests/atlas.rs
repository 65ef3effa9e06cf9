//! `atoll atlas` end to end on synthetic islands: a failing island does not stop the others, an
//! atlas killed mid-run and resumed ends with every island done exactly once, and shards merged
//! give the same atlas as one full run.

mod common;

use common::{read_json, Harness};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Writes an irregular island outline (GeoJSON, lon/lat) of about 250 m round `(lon0, lat0)`;
/// `wobble` changes its shape.
fn write_outline(h: &Harness, file: &str, lon0: f64, lat0: f64, wobble: f64) {
    let m_lat = 1.0 / 111_130.0;
    let m_lon = m_lat / lat0.to_radians().cos();
    let n = 11;
    let mut pts: Vec<String> = (0..n)
        .map(|i| {
            let a = i as f64 / n as f64 * std::f64::consts::TAU;
            let r = 120.0 + 30.0 * (3.0 * a + wobble).sin() + 15.0 * (5.0 * a).cos();
            format!(
                "[{:.9}, {:.9}]",
                lon0 + r * a.cos() * m_lon,
                lat0 + r * a.sin() * m_lat * 0.8
            )
        })
        .collect();
    pts.push(pts[0].clone());
    let text = format!(
        r#"{{"type": "Polygon", "coordinates": [[{}]]}}"#,
        pts.join(", ")
    );
    std::fs::write(h.path(file), text).expect("outline written");
}

/// Three synthetic scenes (`scenes/a`, `scenes/b`, `scenes/c`) and a broken one without masks.
fn scenes(h: &Harness) {
    let islands = [
        ("a", 174.8662, -41.2606, 0.0, "1"),
        ("b", -74.0445, 40.6892, 1.3, "2"),
        ("c", 7.4246, 43.7384, 2.6, "3"),
        ("broken", 7.4346, 43.7484, 0.7, "4"),
    ];
    for (name, lon, lat, wobble, seed) in islands {
        let outline = format!("{name}.geojson");
        write_outline(h, &outline, lon, lat, wobble);
        let out = format!("scenes/{name}");
        let mut args = vec!["synth", outline.as_str(), "--out", out.as_str()];
        args.extend(common::SMALL_SCENE);
        args.extend(["--seed", seed]);
        h.atoll(args).success();
    }
    std::fs::remove_dir_all(h.path("scenes/broken/masks")).expect("masks removed");
}

const TOML_MANIFEST: &str = r#"
[[island]]
name = "Island A"
scene = "scenes/a"

[[island]]
name = "Island B"
scene = "scenes/b"

[[island]]
name = "Broken"
scene = "scenes/broken"

[[island]]
name = "Island C"
scene = "scenes/c"
reference = "c.geojson"

[[island]]
name = "Only planned"
lat = -41.26
lon = 174.87
extent_m = 400
"#;

const GOOD: [&str; 3] = ["island-a", "island-b", "island-c"];

fn done_marker(dir: &Path, slug: &str) -> Option<String> {
    std::fs::read_to_string(dir.join("islands").join(slug).join("DONE.json")).ok()
}

/// The `event` lines of the atlas log for one island.
fn events(dir: &Path, slug: &str, event: &str) -> usize {
    let log = std::fs::read_to_string(dir.join("atlas-log.jsonl")).unwrap_or_default();
    log.lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|v| v["slug"] == slug && v["event"] == event)
        .count()
}

/// The summary rows as (name, slug, status, figures) without the timing column.
fn summary_rows(dir: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(dir.join("summary.csv")).expect("summary.csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let duration = header
        .iter()
        .position(|c| *c == "duration_s")
        .expect("column");
    lines
        .map(|l| {
            let mut cells: Vec<String> = l.split(',').map(str::to_string).collect();
            if duration < cells.len() {
                cells.remove(duration);
            }
            cells
        })
        .collect()
}

#[test]
fn atlas_survives_a_failure_and_a_kill_and_resumes_without_recomputing() {
    let h = Harness::new();
    scenes(&h);
    std::fs::write(h.path("atlas.toml"), TOML_MANIFEST).expect("manifest");
    let out = h.path("atlas");

    // Run slowly (hidden test delay before each island) and kill it once the first island is done.
    let mut child = Command::new(env!("CARGO_BIN_EXE_atoll"))
        .args(["-q", "atlas", "atlas.toml", "--out", "atlas", "--jobs", "1"])
        .args(["--test-delay-ms", "700"])
        .current_dir(h.root())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("atlas starts");
    let start = Instant::now();
    while GOOD.iter().all(|s| done_marker(&out, s).is_none()) {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no island finished"
        );
        if let Ok(Some(status)) = child.try_wait() {
            panic!("the atlas ended before it was killed: {status}");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().expect("kill");
    child.wait().expect("reaped");
    let before: Vec<Option<String>> = GOOD.iter().map(|s| done_marker(&out, s)).collect();
    let finished_before = before.iter().filter(|m| m.is_some()).count();
    assert!(
        (1..GOOD.len()).contains(&finished_before),
        "killed mid-run: {finished_before} of {} done",
        GOOD.len()
    );
    assert!(
        !out.join("summary.csv").exists(),
        "summaries come after the runs"
    );

    // Resume: the broken island fails again (exit 1), every other one is complete.
    let run = h.atoll(["-q", "atlas", "atlas.toml", "--out", "atlas", "--resume"]);
    assert_eq!(run.code(), 1, "{}", run.stderr());
    assert!(
        run.stderr().contains("1 of 5 islands failed (Broken)"),
        "{}",
        run.stderr()
    );
    for (slug, marker) in GOOD.iter().zip(&before) {
        let now = done_marker(&out, slug).unwrap_or_else(|| panic!("{slug} not done"));
        if let Some(m) = marker {
            assert_eq!(&now, m, "{slug} was recomputed");
            assert_eq!(events(&out, slug, "skipped"), 1, "{slug}");
        }
        // An island finished before the kill has one `done` line, or none when the kill fell
        // between its marker's rename and the log line; either way it was measured once.
        let done = events(&out, slug, "done");
        if marker.is_some() {
            assert!(done <= 1, "{slug} done {done} times");
        } else {
            assert_eq!(done, 1, "{slug} done {done} times");
        }
        let report = read_json(&out.join("islands").join(slug).join("report.json"));
        assert!(report["area_m2"].as_f64().unwrap() > 10_000.0);
    }
    let failed = std::fs::read_to_string(out.join("islands/broken/FAILED.txt")).expect("FAILED");
    assert!(failed.contains("masks"), "{failed}");
    assert!(out.join("islands/only-planned/orbit.esp").is_file());
    let leftovers: Vec<_> = std::fs::read_dir(out.join("islands"))
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "partial folders left: {leftovers:?}");

    // The atlas products.
    let rows = summary_rows(&out);
    let status: Vec<(&str, &str)> = rows
        .iter()
        .map(|r| (r[1].as_str(), r[2].as_str()))
        .collect();
    assert_eq!(
        status,
        [
            ("island-a", "done"),
            ("island-b", "done"),
            ("broken", "failed"),
            ("island-c", "done"),
            ("only-planned", "planned")
        ]
    );
    for r in rows.iter().filter(|r| r[2] == "done") {
        let area: f64 = r[3].parse().expect("area");
        let (lo, hi): (f64, f64) = (r[4].parse().unwrap(), r[5].parse().unwrap());
        assert!(lo <= area && area <= hi, "{r:?}");
        assert!(r[7].parse::<f64>().unwrap() > 0.0, "coastline length {r:?}");
    }
    // Island C has a reference outline (its own true outline): compared after measuring.
    let c = rows.iter().find(|r| r[1] == "island-c").expect("island C");
    let iou: f64 = c[11].parse().expect("reference_iou");
    assert!(iou > 0.9, "IoU of island C with its reference: {c:?}");
    assert!(out.join("islands/island-c/comparison.json").is_file());
    assert!(rows.iter().find(|r| r[1] == "island-a").unwrap()[11].is_empty());
    let geo = read_json(&out.join("islands.geojson"));
    let names: std::collections::BTreeSet<&str> = geo["features"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["properties"]["island"].as_str().unwrap())
        .collect();
    assert_eq!(
        names.into_iter().collect::<Vec<_>>(),
        ["Island A", "Island B", "Island C"]
    );
    let html = std::fs::read_to_string(out.join("index.html")).expect("index");
    for slug in GOOD {
        assert!(
            html.contains(&format!("islands/{slug}/report.html")),
            "{slug}"
        );
        assert!(
            html.contains(&format!("islands/{slug}/heightmap.png")),
            "{slug}"
        );
    }

    // A second resume recomputes nothing: same markers, no new `done` lines.
    let markers: Vec<Option<String>> = GOOD.iter().map(|s| done_marker(&out, s)).collect();
    let done_counts: Vec<usize> = GOOD.iter().map(|s| events(&out, s, "done")).collect();
    assert_eq!(
        h.atoll(["-q", "atlas", "atlas.toml", "--out", "atlas", "--resume"])
            .code(),
        1
    );
    for ((slug, m), done) in GOOD.iter().zip(markers).zip(done_counts) {
        assert_eq!(done_marker(&out, slug), m);
        assert_eq!(events(&out, slug, "done"), done, "{slug}");
    }
}

#[test]
fn shards_merged_equal_one_full_run() {
    let h = Harness::new();
    scenes(&h);
    let csv = "name,scene,lat,lon,query\n\
               Island A,scenes/a,,,\n\
               \"Island B\",scenes/b,,,\n\
               Broken,scenes/broken,,,\n\
               Island C,scenes/c,,,\n\
               Liberty,,,,Liberty Island\n";
    std::fs::write(h.path("atlas.csv"), csv).expect("manifest");
    assert_eq!(
        h.atoll(["-q", "atlas", "atlas.csv", "--out", "full", "--jobs", "2"])
            .code(),
        1
    );
    // Shard 1/2 holds positions 0, 2, 4 (with the broken one), shard 2/2 positions 1 and 3.
    assert_eq!(
        h.atoll(["-q", "atlas", "atlas.csv", "--out", "s1", "--shard", "1/2"])
            .code(),
        1
    );
    h.atoll(["-q", "atlas", "atlas.csv", "--out", "s2", "--shard", "2/2"])
        .success();
    assert_eq!(summary_rows(&h.path("s1")).len(), 3);
    assert_eq!(summary_rows(&h.path("s2")).len(), 2);
    h.atoll(["-q", "atlas", "merge", "s2", "s1", "--out", "merged"])
        .success();
    assert_eq!(
        summary_rows(&h.path("merged")),
        summary_rows(&h.path("full"))
    );
    for slug in GOOD {
        assert!(
            h.path(&format!("merged/islands/{slug}/DONE.json"))
                .is_file(),
            "{slug}"
        );
        assert!(
            h.path(&format!("merged/islands/{slug}/report.html"))
                .is_file(),
            "{slug}"
        );
    }
    let count = |d: &str| {
        read_json(&h.path(d).join("islands.geojson"))["features"]
            .as_array()
            .map_or(0, Vec::len)
    };
    assert!(count("full") >= 3);
    assert_eq!(count("merged"), count("full"));

    // A shard whose run never finished (killed before atlas.json) is refused by name, and
    // the merged folder is not created.
    std::fs::create_dir_all(h.path("s3/islands/island-a")).unwrap();
    let bad = h.atoll(["atlas", "merge", "s1", "s3", "--out", "merged-2"]);
    assert_eq!(bad.code(), 1, "{}", bad.stderr());
    assert!(
        bad.stderr().contains("s3 has no atlas.json") && bad.stderr().contains("--resume"),
        "{}",
        bad.stderr()
    );
    assert!(!h.path("merged-2").exists(), "merge left a folder behind");

    // Partial folders a killed run left (for an island since done, one no longer in the
    // manifest) are removed by the next run on the folder.
    for stale in [".atoll-partial-island-b-99999", ".atoll-partial-gone-12345"] {
        std::fs::create_dir_all(h.path("s2/islands").join(stale).join("masks")).unwrap();
    }
    h.atoll([
        "-q",
        "atlas",
        "atlas.csv",
        "--out",
        "s2",
        "--shard",
        "2/2",
        "--resume",
    ])
    .success();
    let leftovers: Vec<String> = std::fs::read_dir(h.path("s2/islands"))
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "partial folders left: {leftovers:?}");

    // The manifest given where the atlas folder goes is named as such.
    let bad = h.atoll(["atlas", "atlas.csv", "--out", "atlas.csv"]);
    assert_eq!(bad.code(), 1, "{}", bad.stderr());
    assert!(
        bad.stderr().contains("is a file, not an atlas folder"),
        "{}",
        bad.stderr()
    );

    // Bad shards and manifests are usage errors.
    let bad = h.atoll(["atlas", "atlas.csv", "--out", "x", "--shard", "3/2"]);
    assert_eq!(bad.code(), 2, "{}", bad.stderr());
    assert!(bad.stderr().contains("K/N"), "{}", bad.stderr());
    std::fs::write(h.path("bad.toml"), "[[island]]\nname = \"a\"\n").unwrap();
    let bad = h.atoll(["atlas", "bad.toml", "--out", "x"]);
    assert_eq!(bad.code(), 1, "{}", bad.stderr());
    assert!(
        bad.stderr().contains("give a scene folder"),
        "{}",
        bad.stderr()
    );
}

#[test]
fn resume_keeps_a_good_result_checks_the_marker_and_the_folder_is_locked() {
    let h = Harness::new();
    write_outline(&h, "a.geojson", 174.8662, -41.2606, 0.0);
    let mut args = vec!["synth", "a.geojson", "--out", "scenes/a"];
    args.extend(common::SMALL_SCENE);
    h.atoll(args).success();
    // Two links back up the tree: a fingerprint walk that follows them never ends.
    for link in ["up1", "up2"] {
        std::os::unix::fs::symlink("..", h.path("scenes/a").join(link)).unwrap();
    }
    let manifest = "[[island]]\nname = \"Island A\"\nscene = \"scenes/a\"\n";
    std::fs::write(h.path("one.toml"), manifest).unwrap();
    let out = h.path("atlas");
    let atlas = || h.atoll(["-q", "atlas", "one.toml", "--out", "atlas", "--resume"]);
    atlas().success();
    let good = done_marker(&out, "island-a").expect("done");

    // A second atlas process on the same folder is refused.
    let lock = atoll::io::output::OutputLock::acquire_inside(&out).unwrap();
    let busy = atlas();
    assert_eq!(busy.code(), 1, "{}", busy.stderr());
    assert!(
        busy.stderr().contains("another atoll process"),
        "{}",
        busy.stderr()
    );
    drop(lock);

    // A marker written for another island is not trusted, even with a matching fingerprint.
    let marker = out.join("islands/island-a/DONE.json");
    let mut value = read_json(&marker);
    value["name"] = "Someone else".into();
    std::fs::write(&marker, serde_json::to_vec(&value).unwrap()).unwrap();
    atlas().success();
    assert_eq!(events(&out, "island-a", "done"), 2, "measured again");
    let good_again = done_marker(&out, "island-a").expect("done");
    assert_ne!(good_again, good);

    // The scene is briefly unreadable: the failure is recorded, the good result kept.
    std::fs::rename(h.path("scenes/a"), h.path("scenes/a-away")).unwrap();
    let failed = atlas();
    assert_eq!(failed.code(), 1, "{}", failed.stderr());
    assert_eq!(done_marker(&out, "island-a"), Some(good_again.clone()));
    assert!(out.join("islands/island-a/report.json").is_file());
    assert!(!out.join("islands/island-a/FAILED.txt").exists());
    let rows = summary_rows(&out);
    assert_eq!(rows[0][2], "failed", "{rows:?}");
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert!(summary.contains("previous result"), "{summary}");
    let log = std::fs::read_to_string(out.join("atlas-log.jsonl")).unwrap();
    assert!(log.contains("\"kept_previous\":true"), "{log}");
    // Back again: skipped as done.
    std::fs::rename(h.path("scenes/a-away"), h.path("scenes/a")).unwrap();
    atlas().success();
    assert_eq!(done_marker(&out, "island-a"), Some(good_again));
    assert_eq!(summary_rows(&out)[0][2], "done");
}
