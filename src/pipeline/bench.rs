//! `atoll bench` as library calls: times the whole pipeline, stage by stage, on generated large
//! scenes.
//!
//! A scene of exactly N points is made once with the synthetic generator (a GES-like orbit of
//! F frames around an island outline, a Pi-Long-like cloud thinned to N points, or above what the
//! generator makes densified to N with jittered copies, one mask per frame) and cached in the work
//! folder ([`ensure_scene`]); then [`bench_scene`] measures it with
//! [`measure_scene`] while a [`StageClock`] records wall time and peak resident memory per stage:
//! read, align, vote, grid, contour, products.
//!
//! Peak memory is the process's peak resident set (`VmHWM` in `/proc/self/status`), reset at
//! the start of every stage by writing `5` to `/proc/self/clear_refs` (Linux 4.0 and later).
//! Elsewhere, or where the reset is refused, peaks are not reported.

use crate::io::outline::{read_outline_file, OutlineFileError};
use crate::io::output::{OutputError, StagedFolder};
use crate::io::{pilong, ply, InputError};
use crate::method::measure::Measurement;
use crate::method::stage::Stage;
use crate::method::vote::{projection_floor, Floor, KernelBytes};
use crate::pipeline::{measure_scene, RunConfig, RunError, RunObserver, ScenePaths};
use crate::synth::{model_height, write_scene, SynthConfig, SynthError};
use rand::{Rng, SeedableRng};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

/// The marker file of a finished bench scene (its point count, frames and size).
const MARKER: &str = "bench-scene.json";

/// The scenes a bench measures (besides their point counts).
#[derive(Debug, Clone, PartialEq)]
pub struct BenchConfig {
    /// Frames (masks) per scene.
    pub frames: usize,
    /// Frame size, pixels (width, height).
    pub size: (u32, u32),
    /// Island outline (GeoJSON, WGS 84 lon/lat) the scenes are built around.
    pub outline: PathBuf,
    /// Folder of the cached scenes and the outputs.
    pub work: PathBuf,
    /// Also time the projection-only floor of the vote on the measured cloud and cameras
    /// ([`Roofline`]; default true). Its time is kept out of the stages and the total.
    pub roofline: bool,
}

impl Default for BenchConfig {
    fn default() -> Self {
        BenchConfig {
            frames: 150,
            size: (1920, 1080),
            outline: PathBuf::from("samples/liberty/outline.geojson"),
            work: PathBuf::from("target/atoll-bench"),
            roofline: true,
        }
    }
}

impl BenchConfig {
    /// The scene's name for `n` points: `N-points-F-frames-WxH`.
    ///
    /// ```
    /// use atoll::pipeline::bench::BenchConfig;
    /// assert_eq!(BenchConfig::default().scene_name(1000), "1000-points-150-frames-1920x1080");
    /// ```
    pub fn scene_name(&self, n: u64) -> String {
        format!(
            "{n}-points-{}-frames-{}x{}",
            self.frames, self.size.0, self.size.1
        )
    }
}

/// Why a bench failed.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// No frames asked for.
    #[error("a bench scene needs at least one frame")]
    NoFrames,
    /// The outline file is missing.
    #[error(
        "{}: no island outline there; give a GeoJSON outline in WGS 84, e.g. \
         samples/liberty/outline.geojson from the atoll repository",
        .0.display()
    )]
    NoOutline(PathBuf),
    /// The outline could not be read.
    #[error(transparent)]
    Outline(#[from] OutlineFileError),
    /// The bench folder could not be created.
    #[error("creating the bench folder")]
    Folder(#[source] OutputError),
    /// The scene could not be made.
    #[error("making the bench scene")]
    Synth(#[source] SynthError),
    /// The scene's cloud could not be read back.
    #[error(transparent)]
    Cloud(#[from] InputError),
    /// A file of the scene could not be written or read.
    #[error("{}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The scene's marker holds no point count.
    #[error("{}: no point count in {MARKER}", .0.display())]
    Marker(PathBuf),
    /// The scene could not be moved into place.
    #[error("moving the bench scene into place")]
    Commit(#[source] OutputError),
    /// Measuring the scene failed.
    #[error("measuring the bench scene {}", scene.display())]
    Measure {
        /// The scene folder.
        scene: PathBuf,
        /// Why.
        #[source]
        source: Box<RunError>,
    },
}

/// One finished stage.
#[derive(Debug, Clone, serde::Serialize)]
pub struct StageRecord {
    /// Stage name (`read`, `align`, `vote`, `grid`, `contour`, `products`).
    pub name: String,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// Peak resident memory during the stage, bytes, where the platform tells.
    pub peak_rss_bytes: Option<u64>,
}

/// Times consecutive stages; shared by reference with the code that runs them. As a
/// [`RunObserver`] it starts a stage whenever the run does.
///
/// ```
/// use atoll::pipeline::bench::StageClock;
/// let clock = StageClock::default();
/// clock.start("read");
/// clock.start("read"); // already running: no new stage
/// clock.start("vote");
/// let names: Vec<String> = clock.finish().into_iter().map(|s| s.name).collect();
/// assert_eq!(names, ["read", "vote"]);
/// ```
#[derive(Debug, Default)]
pub struct StageClock {
    state: Mutex<ClockState>,
}

#[derive(Debug, Default)]
struct ClockState {
    current: Option<(String, Instant, bool)>,
    done: Vec<StageRecord>,
}

impl StageClock {
    /// Ends the current stage, if any, and starts `name` (nothing happens when `name` is
    /// already the current stage).
    pub fn start(&self, name: &str) {
        let mut st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        if st.current.as_ref().is_some_and(|(n, _, _)| n == name) {
            return;
        }
        end_current(&mut st);
        let reset = reset_peak_rss();
        st.current = Some((name.to_string(), Instant::now(), reset));
    }

    /// Ends the current stage and returns every stage in order.
    pub fn finish(&self) -> Vec<StageRecord> {
        let mut st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        end_current(&mut st);
        std::mem::take(&mut st.done)
    }
}

impl RunObserver for StageClock {
    fn stage(&self, stage: Stage) {
        self.start(stage.name());
    }
}

fn end_current(st: &mut ClockState) {
    if let Some((name, t, reset)) = st.current.take() {
        st.done.push(StageRecord {
            name,
            seconds: t.elapsed().as_secs_f64(),
            peak_rss_bytes: if reset { peak_rss_bytes() } else { None },
        });
    }
}

/// Resets the kernel's peak-RSS counter of this process to its current RSS.
fn reset_peak_rss() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// The process's peak resident set since the last reset, bytes.
pub fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// One timed scene.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchResult {
    /// Points in the scene's cloud.
    pub points: u64,
    /// Frames (masks).
    pub frames: usize,
    /// Frame width, pixels.
    pub width: u32,
    /// Frame height, pixels.
    pub height: u32,
    /// Wall time of the whole measurement, seconds.
    pub total_s: f64,
    /// Highest peak resident memory of any stage, bytes.
    pub peak_rss_bytes: Option<u64>,
    /// Wall time of the vote per point and frame, nanoseconds.
    pub vote_ns_per_point_frame: Option<f64>,
    /// Every stage, in order.
    pub stages: Vec<StageRecord>,
    /// The vote against its projection-only floor, when timed.
    pub roofline: Option<Roofline>,
}

/// The vote's figures beside those of its floor ([`projection_floor`]: the same points, frames
/// and workers, projected and nothing else), per point and frame.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Roofline {
    /// Frames voted at once (cores busy).
    pub workers: usize,
    /// The vote stage's wall time times its workers, per point and frame, nanoseconds.
    pub vote_core_ns: f64,
    /// The floor's wall time times its workers, per point and frame, nanoseconds.
    pub floor_core_ns: f64,
    /// The floor's wall time per point and frame, nanoseconds.
    pub floor_ns: f64,
    /// The vote's arrays' traffic per point and frame ([`KernelBytes::vote`]).
    pub vote_bytes: KernelBytes,
    /// The floor's ([`KernelBytes::floor`]).
    pub floor_bytes: KernelBytes,
    /// What the floor measured.
    pub floor: Floor,
}

impl Roofline {
    /// The vote's figures from its stage's wall seconds and the floor measured on the same
    /// points and frames, under `run`'s vote tuning.
    ///
    /// ```
    /// use atoll::pipeline::{bench::Roofline, RunConfig};
    /// use atoll::method::vote::Floor;
    /// let floor = Floor { points: 1000, frames: 10, workers: 2, seconds: 1e-5,
    ///                     points_projected: 10_000, points_in_frame: 5000 };
    /// let r = Roofline::new(3e-5, floor, &RunConfig::default());
    /// assert_eq!((r.workers, r.floor_ns), (2, 1.0));
    /// assert!((r.vote_core_ns - 6.0).abs() < 1e-9 && (r.ratio() - 3.0).abs() < 1e-9);
    /// assert_eq!(r.floor_bytes.streamed, 12.0);
    /// ```
    pub fn new(vote_seconds: f64, floor: Floor, run: &RunConfig) -> Roofline {
        let configs = 1 + usize::from(run.measure.paper_pass);
        let plan = run.measure.frames.plan(floor.points, floor.frames, configs);
        let point_frames = (floor.points as f64 * floor.frames as f64).max(1.0);
        let (projected, in_frame) = (floor.projected_share(), floor.in_frame_share());
        Roofline {
            workers: plan.workers,
            vote_core_ns: vote_seconds * 1e9 / point_frames * plan.workers as f64,
            floor_core_ns: floor.core_ns_per_point_frame(),
            floor_ns: floor.ns_per_point_frame(),
            vote_bytes: KernelBytes::vote(plan, configs, projected, in_frame),
            floor_bytes: KernelBytes::floor(projected),
            floor,
        }
    }

    /// The vote's time over the floor's.
    pub fn ratio(&self) -> f64 {
        self.vote_core_ns / self.floor_core_ns
    }
}

/// The bench's observer: the stage clock, and the floor timed once the measurement is done
/// (in a stage of its own, `roofline`, taken out of the results afterwards).
struct BenchObserver<'a> {
    clock: StageClock,
    cfg: &'a BenchConfig,
    run: &'a RunConfig,
    floor: Mutex<Option<Floor>>,
}

/// Name of the floor's own stage in the clock.
const ROOFLINE_STAGE: &str = "roofline";

impl RunObserver for BenchObserver<'_> {
    fn stage(&self, stage: Stage) {
        self.clock.start(stage.name());
    }

    fn measured(&self, m: &Measurement) {
        if !self.cfg.roofline {
            return;
        }
        self.clock.start(ROOFLINE_STAGE);
        let (w, h) = self.cfg.size;
        let cameras: Vec<_> = m
            .cameras
            .iter()
            .map(|c| crate::method::camera::Camera {
                intrinsics: c.intrinsics.scaled_to(w, h),
                pose: c.pose,
            })
            .collect();
        let configs = 1 + usize::from(self.run.measure.paper_pass);
        let points = &m.aligned_cloud.positions;
        let workers = self
            .run
            .measure
            .frames
            .plan(points.len(), cameras.len(), configs)
            .workers;
        let floor = projection_floor(points, &cameras, self.run.measure.vote.min_depth_m, workers);
        *self.floor.lock().unwrap_or_else(|e| e.into_inner()) = Some(floor);
    }
}

/// Checks the configuration before any scene is made.
pub fn check(cfg: &BenchConfig) -> Result<(), BenchError> {
    if cfg.frames == 0 {
        return Err(BenchError::NoFrames);
    }
    if !cfg.outline.is_file() {
        return Err(BenchError::NoOutline(cfg.outline.clone()));
    }
    Ok(())
}

/// Makes (once; it is cached under `cfg.work`) and measures the scene of `n` points with
/// `run`'s configuration, timing every stage. `note` hears what the bench is doing (making a
/// scene, fewer points than asked for).
pub fn bench_scene(
    cfg: &BenchConfig,
    n: u64,
    run: &RunConfig,
    note: &dyn Fn(&str),
) -> Result<BenchResult, BenchError> {
    check(cfg)?;
    let scene = ensure_scene(cfg, n, note)?;
    let out = cfg.work.join(format!("out-{}", cfg.scene_name(n)));
    let inputs = ScenePaths {
        tracking: scene.join("footage/tracking.json"),
        reconstruction: scene.join("reconstruction"),
        masks: scene.join("masks"),
    };
    let observer = BenchObserver {
        clock: StageClock::default(),
        cfg,
        run,
        floor: Mutex::new(None),
    };
    let start = Instant::now();
    measure_scene(&inputs, &out, Some("bench"), run, &observer).map_err(|source| {
        BenchError::Measure {
            scene: scene.clone(),
            source: Box::new(source),
        }
    })?;
    let mut total_s = start.elapsed().as_secs_f64();
    let (stages, floor_stage): (Vec<_>, Vec<_>) = observer
        .clock
        .finish()
        .into_iter()
        .partition(|s| s.name != ROOFLINE_STAGE);
    total_s -= floor_stage.iter().map(|s| s.seconds).sum::<f64>();
    let points = read_point_count(&scene)?;
    let vote = stages.iter().find(|s| s.name == "vote");
    let floor = observer
        .floor
        .into_inner()
        .unwrap_or_else(|e| e.into_inner());
    let roofline = vote
        .zip(floor)
        .map(|(v, f)| Roofline::new(v.seconds, f, run));
    Ok(BenchResult {
        roofline,
        points,
        frames: cfg.frames,
        width: cfg.size.0,
        height: cfg.size.1,
        total_s,
        peak_rss_bytes: stages.iter().filter_map(|s| s.peak_rss_bytes).max(),
        vote_ns_per_point_frame: vote
            .map(|v| v.seconds * 1e9 / (points as f64 * cfg.frames as f64)),
        stages,
    })
}

/// The cached scene of `n` points, made when missing (in a partial folder renamed into place).
pub fn ensure_scene(cfg: &BenchConfig, n: u64, note: &dyn Fn(&str)) -> Result<PathBuf, BenchError> {
    let dir = cfg.work.join(format!("scene-{}", cfg.scene_name(n)));
    if dir.join(MARKER).is_file() {
        return Ok(dir);
    }
    let staged = StagedFolder::create(&dir).map_err(BenchError::Folder)?;
    let partial = staged.path();
    let outline = read_outline_file(&cfg.outline)?;
    let mut synth = SynthConfig::default();
    synth.orbit.frames = cfg.frames;
    (synth.orbit.width, synth.orbit.height) = cfg.size;
    let model_w = synth.reconstruction.model_width;
    let raw = cfg.frames as f64
        * f64::from(model_w)
        * f64::from(model_height(model_w, cfg.size.0, cfg.size.1));
    // About 69 % of the raw pointmap survives synth's confidence filter; ask for 15 % more
    // than needed, then thin to exactly n below.
    synth.reconstruction.keep = (1.15 * n as f64 / (0.69 * raw)).min(1.0);
    note(&format!(
        "making a bench scene of {n} points and {} frames in {} (once; it is cached)",
        cfg.frames,
        dir.display()
    ));
    let t = Instant::now();
    write_scene(&outline, &synth, partial, None, &|_, _, _| {}).map_err(BenchError::Synth)?;
    let kept = resize_to(partial, n)?;
    let marker = serde_json::json!({"points": kept, "frames": cfg.frames,
        "size": [cfg.size.0, cfg.size.1], "seconds": t.elapsed().as_secs_f64()});
    let marker_path = partial.join(MARKER);
    std::fs::write(&marker_path, marker.to_string()).map_err(|source| BenchError::File {
        path: marker_path,
        source,
    })?;
    staged.commit().map_err(BenchError::Commit)?;
    Ok(dir)
}

/// Brings the scene's cloud to exactly `n` points, returning the count written: a seeded
/// uniform subset (in cloud order) when the generator gave more; when it gave fewer (it makes
/// about 15 M points at most), each point followed by copies of itself moved by a seeded jitter
/// of at most half the cloud's mean spacing on each axis, the extra copies spread evenly over
/// the cloud. The file is written streaming: a 100 M-point cloud needs only the generator's
/// own cloud in memory.
fn resize_to(scene: &Path, n: u64) -> Result<u64, BenchError> {
    let path = scene.join("reconstruction").join(pilong::CLOUD_FILE);
    let cloud = ply::read_ply_file(&path)?;
    let len = cloud.positions.len();
    if len == 0 || len as u64 == n {
        return Ok(len as u64);
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0xbe7c);
    let colour = |i: usize| cloud.colors.as_ref().map(|c| c[i]);
    let file_err = |source| BenchError::File {
        path: path.clone(),
        source,
    };
    let file = std::fs::File::create(&path).map_err(file_err)?;
    let w = std::io::BufWriter::with_capacity(1 << 20, file);
    let has_colours = cloud.colors.is_some();
    let written = if len as u64 > n {
        // n < len, so it fits a usize.
        let mut keep = rand::seq::index::sample(&mut rng, len, n as usize).into_vec();
        keep.sort_unstable();
        let points = keep.iter().map(|&i| (cloud.positions[i], colour(i)));
        ply::write_ply_points(w, n, has_colours, points)
    } else {
        let jitter = mean_spacing(&cloud.positions) / 2.0;
        let (each, extra) = (n / len as u64, n % len as u64);
        let copies = move |i: u64| {
            let len = len as u64;
            each + u64::from((i + 1) * extra / len > i * extra / len)
        };
        let points = (0..len).flat_map(|i| {
            let (p, c) = (cloud.positions[i], colour(i));
            (0..copies(i as u64)).map(move |k| (k, p, c))
        });
        let points = points.map(|(k, p, c)| {
            if k == 0 {
                return (p, c);
            }
            (p.map(|v| v + rng.gen_range(-jitter..=jitter)), c)
        });
        ply::write_ply_points(w, n, has_colours, points)
    };
    written.map_err(file_err)?;
    Ok(n)
}

/// Mean spacing of a surface cloud: the square root of the area of its bounding box's two
/// largest sides over the number of points (cloud units).
fn mean_spacing(points: &[[f32; 3]]) -> f32 {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let mut sides: Vec<f64> = (0..3).map(|k| f64::from(hi[k] - lo[k]).max(0.0)).collect();
    sides.sort_by(f64::total_cmp);
    ((sides[1] * sides[2]) / points.len().max(1) as f64).sqrt() as f32
}

fn read_point_count(scene: &Path) -> Result<u64, BenchError> {
    let path = scene.join(MARKER);
    let text = std::fs::read_to_string(&path).map_err(|source| BenchError::File {
        path: path.clone(),
        source,
    })?;
    serde_json::from_str::<serde_json::Value>(&text)
        .ok()
        .and_then(|v| v["points"].as_u64())
        .ok_or_else(|| BenchError::Marker(scene.to_path_buf()))
}

fn mb(bytes: Option<u64>) -> String {
    bytes.map_or("n/a".into(), |b| format!("{:.0} MB", b as f64 / 1e6))
}

/// The result as a table: one row per stage with seconds and peak memory, then the total, on
/// `threads` worker threads.
pub fn result_text(r: &BenchResult, threads: usize) -> String {
    let mut t = format!(
        "\n{} points, {} frames at {}x{}, {threads} threads\n",
        r.points, r.frames, r.width, r.height
    );
    let _ = writeln!(t, "{:<10} {:>10} {:>12}", "stage", "seconds", "peak RSS");
    for s in &r.stages {
        let _ = writeln!(
            t,
            "{:<10} {:>10.2} {:>12}",
            s.name,
            s.seconds,
            mb(s.peak_rss_bytes)
        );
    }
    let _ = writeln!(
        t,
        "{:<10} {:>10.2} {:>12}",
        "total",
        r.total_s,
        mb(r.peak_rss_bytes)
    );
    if let Some(ns) = r.vote_ns_per_point_frame {
        let _ = writeln!(t, "vote: {ns:.2} ns per point and frame (wall)");
    }
    if let Some(f) = &r.roofline {
        t.push_str(&roofline_text(f));
    }
    t
}

/// The roofline as a table: the vote and its floor, per point and frame.
fn roofline_text(r: &Roofline) -> String {
    let mut t = format!(
        "roofline ({} workers; {:.1} % of point-frames projected, {:.1} % in frame):\n",
        r.workers,
        100.0 * r.floor.projected_share(),
        100.0 * r.floor.in_frame_share()
    );
    let _ = writeln!(
        t,
        "{:<16} {:>10} {:>10} {:>12} {:>12}",
        "kernel", "ns wall", "ns core", "B streamed", "B z-buffer"
    );
    let vote_wall = r.vote_core_ns / r.workers.max(1) as f64;
    for (name, wall, core, b) in [
        ("vote", vote_wall, r.vote_core_ns, r.vote_bytes),
        (
            "projection only",
            r.floor_ns,
            r.floor_core_ns,
            r.floor_bytes,
        ),
    ] {
        let _ = writeln!(
            t,
            "{name:<16} {wall:>10.2} {core:>10.2} {:>12.1} {:>12.1}",
            b.streamed, b.zbuffer
        );
    }
    let _ = writeln!(t, "vote / floor: {:.2}", r.ratio());
    t
}

/// Vote cost per point-frame across sizes: constant when the cost is linear in points × frames.
pub fn scaling_text(results: &[BenchResult]) -> String {
    let mut t =
        String::from("\nscaling (linear in points × frames when ns per point-frame is flat):\n");
    let _ = writeln!(
        t,
        "{:>12} {:>10} {:>10} {:>14}",
        "points", "total s", "vote s", "vote ns/pt·fr"
    );
    for r in results {
        let vote = r.stages.iter().find(|s| s.name == "vote");
        let _ = writeln!(
            t,
            "{:>12} {:>10.2} {:>10.2} {:>14.2}",
            r.points,
            r.total_s,
            vote.map_or(f64::NAN, |v| v.seconds),
            r.vote_ns_per_point_frame.unwrap_or(f64::NAN)
        );
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    fn result(points: u64, vote_s: f64) -> BenchResult {
        BenchResult {
            points,
            frames: 2,
            width: 8,
            height: 6,
            total_s: 2.0 * vote_s,
            peak_rss_bytes: Some(5_000_000),
            vote_ns_per_point_frame: Some(vote_s * 1e9 / (points as f64 * 2.0)),
            roofline: None,
            stages: vec![
                StageRecord {
                    name: "read".into(),
                    seconds: vote_s,
                    peak_rss_bytes: None,
                },
                StageRecord {
                    name: "vote".into(),
                    seconds: vote_s,
                    peak_rss_bytes: Some(5_000_000),
                },
            ],
        }
    }

    #[test]
    fn tables() {
        let text = result_text(&result(1000, 1.5), 4);
        assert!(text.starts_with("\n1000 points, 2 frames at 8x6, 4 threads\n"));
        assert!(
            text.contains("read             1.50          n/a\n"),
            "{text}"
        );
        assert!(
            text.contains("total            3.00         5 MB\n"),
            "{text}"
        );
        assert!(text.ends_with("vote: 750000.00 ns per point and frame (wall)\n"));
        let scaling = scaling_text(&[result(1000, 1.0), result(2000, 2.0)]);
        let rows: Vec<&str> = scaling.lines().skip(3).collect();
        assert_eq!(rows.len(), 2, "{scaling}");
        assert!(rows[1].trim_start().starts_with("2000"));
        assert!(rows[1].ends_with("500000.00"), "{scaling}");
    }

    #[test]
    fn refuses_before_making_anything() {
        let tmp = tempfile::tempdir().unwrap();
        let cfg = BenchConfig {
            frames: 0,
            work: tmp.path().join("work"),
            ..BenchConfig::default()
        };
        assert!(matches!(check(&cfg), Err(BenchError::NoFrames)));
        let cfg = BenchConfig {
            frames: 3,
            outline: tmp.path().join("missing.geojson"),
            ..cfg
        };
        let err = bench_scene(&cfg, 10, &RunConfig::default(), &|_| {}).unwrap_err();
        assert!(matches!(err, BenchError::NoOutline(_)), "{err}");
        assert!(!cfg.work.exists());
    }

    #[test]
    fn small_scene_is_made_once_and_timed() {
        let tmp = tempfile::tempdir().unwrap();
        let outline = tmp.path().join("outline.geojson");
        std::fs::write(
            &outline,
            r#"{"type":"Polygon","coordinates":[[[-74.0465,40.6885],[-74.0440,40.6885],
                [-74.0440,40.6905],[-74.0465,40.6905],[-74.0465,40.6885]]]}"#,
        )
        .unwrap();
        let cfg = BenchConfig {
            frames: 12,
            size: (640, 360),
            outline,
            work: tmp.path().join("work"),
            roofline: true,
        };
        let notes = Mutex::new(Vec::new());
        let note = |s: &str| notes.lock().unwrap().push(s.to_string());
        let run = RunConfig {
            georef: None,
            ..RunConfig::default()
        };
        let r = bench_scene(&cfg, 2000, &run, &note).unwrap();
        assert!(r.points > 0 && r.points <= 2000, "{}", r.points);
        let names: Vec<&str> = r.stages.iter().map(|s| s.name.as_str()).collect();
        assert!(
            names.contains(&"read") && names.contains(&"vote") && !names.contains(&"roofline"),
            "{names:?}"
        );
        // The floor ran on the measured cloud and every frame, and is in the table.
        let roof = r.roofline.expect("a roofline");
        assert_eq!(
            (roof.floor.points as u64, roof.floor.frames),
            (r.points, 12)
        );
        assert!(roof.floor.points_in_frame > 0 && roof.floor_core_ns > 0.0);
        assert!(result_text(&r, 2).contains("vote / floor: "));
        assert_eq!(
            notes.lock().unwrap().len() as u64,
            1 + u64::from(r.points < 2000)
        );
        // Cached: the second run makes no scene.
        bench_scene(&cfg, 2000, &run, &note).unwrap();
        assert_eq!(
            notes.lock().unwrap().len() as u64,
            1 + u64::from(r.points < 2000)
        );
    }
}
