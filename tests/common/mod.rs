//! A small harness that drives the real `atoll` binary, with a temporary folder per test.
#![allow(dead_code)]

pub mod orbit;

use std::path::{Path, PathBuf};

/// An ESRI `.prj` of NAD83 / New York Long Island in metres (EPSG:32118), with no EPSG code.
pub const NY_32118_PRJ: &str = r#"PROJCS["NAD_1983_StatePlane_New_York_Long_Island_FIPS_3104",GEOGCS["GCS_North_American_1983",DATUM["D_North_American_1983",SPHEROID["GRS_1980",6378137.0,298.257222101]],PRIMEM["Greenwich",0.0],UNIT["Degree",0.0174532925199433]],PROJECTION["Lambert_Conformal_Conic"],PARAMETER["False_Easting",300000.0],PARAMETER["False_Northing",0.0],PARAMETER["Central_Meridian",-74.0],PARAMETER["Standard_Parallel_1",41.0333333333333],PARAMETER["Standard_Parallel_2",40.6666666666667],PARAMETER["Latitude_Of_Origin",40.1666666666667],UNIT["Meter",1.0]]"#;
use std::process::{Command, Output};

/// A test's own temporary folder and the binary under test.
pub struct Harness {
    dir: tempfile::TempDir,
}

/// What one run of the binary did.
pub struct Run {
    /// The process output.
    pub output: Output,
}

impl Run {
    /// The exit code (-1 when killed by a signal).
    pub fn code(&self) -> i32 {
        self.output.status.code().unwrap_or(-1)
    }

    /// Standard error as text.
    pub fn stderr(&self) -> String {
        String::from_utf8_lossy(&self.output.stderr).into_owned()
    }

    /// Standard output as text.
    pub fn stdout(&self) -> String {
        String::from_utf8_lossy(&self.output.stdout).into_owned()
    }

    /// Panics with the process's stderr unless it exited 0.
    pub fn success(self) -> Run {
        assert_eq!(self.code(), 0, "atoll failed:\n{}", self.stderr());
        self
    }
}

impl Harness {
    /// A fresh temporary folder.
    pub fn new() -> Harness {
        Harness {
            dir: tempfile::tempdir().expect("temporary folder"),
        }
    }

    /// A path inside the temporary folder.
    pub fn path(&self, rel: &str) -> PathBuf {
        self.dir.path().join(rel)
    }

    /// The temporary folder.
    pub fn root(&self) -> &Path {
        self.dir.path()
    }

    /// Runs `atoll ARGS` in the temporary folder.
    pub fn atoll<I, S>(&self, args: I) -> Run
    where
        I: IntoIterator<Item = S>,
        S: AsRef<std::ffi::OsStr>,
    {
        let output = Command::new(env!("CARGO_BIN_EXE_atoll"))
            .args(args)
            .current_dir(self.dir.path())
            .env_remove("ATOLL_LOG")
            .output()
            .expect("the atoll binary runs");
        Run { output }
    }
}

impl Harness {
    /// Runs `atoll run SCENE --out OUT -q EXTRA...` and panics unless it succeeds.
    pub fn run_scene(&self, scene: &Path, out: &Path, extra: &[&str]) -> Run {
        let mut args: Vec<&std::ffi::OsStr> = vec![
            "run".as_ref(),
            scene.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ];
        args.push("-q".as_ref());
        args.extend(extra.iter().map(|a| std::ffi::OsStr::new(*a)));
        self.atoll(args).success()
    }
}

/// The repository's root (for committed fixtures such as samples/).
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Reads a JSON file.
pub fn read_json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Every file below `dir`, relative, sorted.
pub fn files_below(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        if let Ok(entries) = std::fs::read_dir(&d) {
            for e in entries.flatten() {
                let p = e.path();
                if p.is_dir() {
                    stack.push(p);
                } else if let Ok(rel) = p.strip_prefix(dir) {
                    out.push(rel.display().to_string());
                }
            }
        }
    }
    out.sort();
    out
}

/// `atoll synth` options for a small, fast test scene (24 frames, 480×270 masks, 126 px model,
/// 20 % of the points kept).
pub const SMALL_SCENE: [&str; 8] = [
    "--frames",
    "24",
    "--size",
    "480x270",
    "--model-width",
    "126",
    "--keep",
    "0.2",
];

/// Writes a small synthetic scene of the Liberty outline ([`SMALL_SCENE`], `seed`) under cargo's
/// per-target temporary folder as `scenes/NAME` and returns its path.
pub fn small_scene(name: &str, seed: u64) -> PathBuf {
    let seed = seed.to_string();
    let mut args: Vec<&str> = vec!["--seed", &seed];
    args.extend(SMALL_SCENE);
    liberty_scene(name, &args)
}

/// Writes a synthetic scene of the Liberty outline made with `atoll synth` and `args` under
/// cargo's per-target temporary folder as `scenes/NAME` and returns its path.
pub fn liberty_scene(name: &str, args: &[&str]) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("scenes")
        .join(name);
    let outline = repo_root().join("samples/liberty/outline.geojson");
    let mut all: Vec<String> = vec![
        "synth".into(),
        outline.display().to_string(),
        "--out".into(),
        dir.display().to_string(),
        "--force".into(),
        "-q".into(),
    ];
    all.extend(args.iter().map(|s| s.to_string()));
    Harness::new().atoll(&all).success();
    dir
}

/// Runs an independent tool (`gdalinfo`, a Python script) and returns its stdout; `None`, with
/// a note naming what to install (`install`), when the tool or a Python module it imports is
/// missing. With `ATOLL_REQUIRE_TOOLS=1` (set by `.ci/run`) a missing tool fails the test instead.
/// A tool that runs and fails always fails the test.
pub fn external(tool: &str, args: &[&str], install: &str) -> Option<String> {
    let require = std::env::var("ATOLL_REQUIRE_TOOLS").is_ok_and(|v| v == "1");
    match Command::new(tool).args(args).output() {
        Ok(o) if o.status.success() => Some(String::from_utf8_lossy(&o.stdout).into_owned()),
        Ok(o) if !require && String::from_utf8_lossy(&o.stderr).contains("ModuleNotFoundError") => {
            eprintln!("note: {install} missing; check skipped");
            None
        }
        Ok(o) => panic!("{tool} failed: {}", String::from_utf8_lossy(&o.stderr)),
        Err(e) => {
            assert!(!require, "{tool} is required here ({install}): {e}");
            eprintln!("note: {tool} not installed ({install}); check skipped");
            None
        }
    }
}

/// What laspy and pyproj read from a LAS/LAZ file (`tests/check_las.py`: version, counts, VLRs,
/// CRS, classes, bounds); `None` where they are not installed (see [`external`]).
pub fn laspy_info(laz: &Path) -> Option<serde_json::Value> {
    let script = repo_root().join("tests/check_las.py");
    let text = external(
        "python3",
        &[script.to_str().unwrap(), laz.to_str().unwrap()],
        "PyPI laspy[lazrs] and pyproj",
    )?;
    Some(serde_json::from_str(text.trim()).unwrap())
}
