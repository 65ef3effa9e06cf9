//! `atoll bench`: times the whole pipeline, stage by stage, on generated large scenes.
//!
//! A scene of exactly N points is made once with the synthetic generator (a GES-like orbit of
//! F full-HD frames around an island outline, a Pi-Long-like cloud thinned to N points, or
//! above what the generator makes densified to N with jittered copies, one mask per frame)
//! and cached in the work folder; then `atoll run`'s own code measures it while a
//! [`StageClock`] records wall time and peak resident memory per stage: read, align, vote,
//! grid, contour, products. Several sizes (`--points 1M,3M,10M`) show how the cost grows.

use super::measure::{measure_to, MeasureOptions};
use super::stages::{StageClock, StageRecord};
use super::ui::Ui;
use super::UsageError;
use anyhow::{bail, Context, Result};
use atoll::io::outline::read_outline_file;
use atoll::io::output::StagedFolder;
use atoll::io::{pilong, ply};
use atoll::pipeline::ScenePaths;
use atoll::synth::{model_height, write_scene, SynthConfig};
use rand::{Rng, SeedableRng};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `atoll bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Cloud sizes to time, comma-separated; `k` and `M` suffixes allowed (`1M,3M,10M`).
    #[arg(long, default_value = "10M", value_delimiter = ',', value_parser = parse_count)]
    pub points: Vec<u64>,
    /// Frames (masks) per scene.
    #[arg(long, default_value_t = 150)]
    pub frames: usize,
    /// Frame size, WIDTHxHEIGHT pixels.
    #[arg(long, default_value = "1920x1080", value_parser = super::parse_size)]
    pub size: (u32, u32),
    /// Island outline (GeoJSON, WGS 84) the scenes are built around.
    #[arg(
        long,
        value_name = "FILE",
        default_value = "samples/liberty/outline.geojson"
    )]
    pub outline: PathBuf,
    /// Folder for the cached scenes and the outputs.
    #[arg(long, value_name = "DIR", default_value = "target/atoll-bench")]
    pub work: PathBuf,
    /// Also write the results as JSON to this file.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    #[command(flatten)]
    pub options: MeasureOptions,
}

/// Parses `10000000`, `10M`, `2.5M` or `500k`.
fn parse_count(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let (num, scale) = match t.chars().last() {
        Some('k' | 'K') => (&t[..t.len() - 1], 1e3),
        Some('m' | 'M') => (&t[..t.len() - 1], 1e6),
        _ => (t, 1.0),
    };
    let v: f64 = num
        .parse()
        .map_err(|_| format!("{s:?} is not a point count such as 10M, 500k or 3000000"))?;
    let n = (v * scale).round();
    if !(1.0..=1e10).contains(&n) {
        return Err(format!("{s:?}: a point count must be between 1 and 10^10"));
    }
    Ok(n as u64)
}

/// One timed scene.
#[derive(Debug, serde::Serialize)]
struct BenchResult {
    points: u64,
    frames: usize,
    width: u32,
    height: u32,
    total_s: f64,
    peak_rss_bytes: Option<u64>,
    vote_ns_per_point_frame: Option<f64>,
    stages: Vec<StageRecord>,
}

/// Runs `atoll bench`.
pub fn run(args: BenchArgs, ui: &Ui) -> Result<()> {
    let config = args.options.to_run_config()?;
    if args.frames == 0 {
        return Err(UsageError("--frames must be at least 1".into()).into());
    }
    if !args.outline.is_file() {
        bail!(
            "{}: no island outline there; give --outline FILE (a GeoJSON outline in WGS 84, \
             e.g. samples/liberty/outline.geojson from the atoll repository)",
            args.outline.display()
        );
    }
    let mut results = Vec::new();
    for &n in &args.points {
        let scene = ensure_scene(&args, n, ui)?;
        let out = args.work.join(format!("out-{}", scene_name(&args, n)));
        let inputs = ScenePaths {
            tracking: scene.join("footage/tracking.json"),
            reconstruction: scene.join("reconstruction"),
            masks: scene.join("masks"),
        };
        let clock = StageClock::default();
        let start = Instant::now();
        let quiet = Ui { quiet: true };
        measure_to(&inputs, &out, Some("bench"), &config, &quiet, Some(&clock))
            .with_context(|| format!("measuring the bench scene {}", scene.display()))?;
        let total_s = start.elapsed().as_secs_f64();
        let stages = clock.finish();
        let points = read_point_count(&scene)?;
        let vote = stages.iter().find(|s| s.name == "vote");
        let result = BenchResult {
            points,
            frames: args.frames,
            width: args.size.0,
            height: args.size.1,
            total_s,
            peak_rss_bytes: stages.iter().filter_map(|s| s.peak_rss_bytes).max(),
            vote_ns_per_point_frame: vote
                .map(|v| v.seconds * 1e9 / (points as f64 * args.frames as f64)),
            stages,
        };
        print_result(&result);
        results.push(result);
    }
    if results.len() > 1 {
        print_scaling(&results);
    }
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&serde_json::json!({
            "atoll_version": env!("CARGO_PKG_VERSION"),
            "threads": rayon::current_num_threads(),
            "results": results,
        }))?;
        atoll::io::output::write_file_atomic(path, |w| w.write_all(text.as_bytes()))
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

fn scene_name(args: &BenchArgs, n: u64) -> String {
    format!(
        "{n}-points-{}-frames-{}x{}",
        args.frames, args.size.0, args.size.1
    )
}

/// The cached scene of `n` points, made when missing (in a partial folder renamed into place).
fn ensure_scene(args: &BenchArgs, n: u64, ui: &Ui) -> Result<PathBuf> {
    let dir = args.work.join(format!("scene-{}", scene_name(args, n)));
    if dir.join("bench-scene.json").is_file() {
        return Ok(dir);
    }
    let staged = StagedFolder::create(&dir).context("creating the bench folder")?;
    let partial = staged.path();
    let outline = read_outline_file(&args.outline)?;
    let mut cfg = SynthConfig::default();
    cfg.orbit.frames = args.frames;
    (cfg.orbit.width, cfg.orbit.height) = args.size;
    let model_w = cfg.reconstruction.model_width;
    let raw = args.frames as f64
        * f64::from(model_w)
        * f64::from(model_height(model_w, args.size.0, args.size.1));
    // About 69 % of the raw pointmap survives synth's confidence filter; ask for 15 % more
    // than needed, then thin to exactly n below.
    cfg.reconstruction.keep = (1.15 * n as f64 / (0.69 * raw)).min(1.0);
    ui.say(&format!(
        "making a bench scene of {n} points and {} frames in {} (once; it is cached)",
        args.frames,
        dir.display()
    ));
    let t = Instant::now();
    write_scene(&outline, &cfg, partial, None, &|_, _, _| {}).context("making the bench scene")?;
    let kept = resize_to(partial, n)?;
    let marker = serde_json::json!({"points": kept, "frames": args.frames,
        "size": [args.size.0, args.size.1], "seconds": t.elapsed().as_secs_f64()});
    std::fs::write(partial.join("bench-scene.json"), marker.to_string())
        .context("writing the bench scene marker")?;
    staged
        .commit()
        .context("moving the bench scene into place")?;
    Ok(dir)
}

/// Brings the scene's cloud to exactly `n` points, returning the count written: a seeded
/// uniform subset (in cloud order) when the generator gave more; when it gave fewer (it makes
/// about 15 M points at most), each point followed by copies of itself moved by a seeded jitter
/// of at most half the cloud's mean spacing on each axis, the extra copies spread evenly over
/// the cloud. The file is written streaming: a 100 M-point cloud needs only the generator's
/// own cloud in memory.
fn resize_to(scene: &Path, n: u64) -> Result<u64> {
    let path = scene.join("reconstruction").join(pilong::CLOUD_FILE);
    let cloud = ply::read_ply_file(&path)?;
    let len = cloud.positions.len();
    if len == 0 || len as u64 == n {
        return Ok(len as u64);
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0xbe7c);
    let colour = |i: usize| cloud.colors.as_ref().map(|c| c[i]);
    let file = std::fs::File::create(&path).with_context(|| format!("{}", path.display()))?;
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
    written.with_context(|| format!("writing {}", path.display()))?;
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

fn read_point_count(scene: &Path) -> Result<u64> {
    let text = std::fs::read_to_string(scene.join("bench-scene.json"))?;
    let v: serde_json::Value = serde_json::from_str(&text)?;
    v["points"]
        .as_u64()
        .with_context(|| format!("{}: no point count in bench-scene.json", scene.display()))
}

fn mb(bytes: Option<u64>) -> String {
    bytes.map_or("n/a".into(), |b| format!("{:.0} MB", b as f64 / 1e6))
}

fn print_result(r: &BenchResult) {
    println!(
        "\n{} points, {} frames at {}x{}, {} threads",
        r.points,
        r.frames,
        r.width,
        r.height,
        rayon::current_num_threads()
    );
    println!("{:<10} {:>10} {:>12}", "stage", "seconds", "peak RSS");
    for s in &r.stages {
        println!(
            "{:<10} {:>10.2} {:>12}",
            s.name,
            s.seconds,
            mb(s.peak_rss_bytes)
        );
    }
    println!(
        "{:<10} {:>10.2} {:>12}",
        "total",
        r.total_s,
        mb(r.peak_rss_bytes)
    );
    if let Some(ns) = r.vote_ns_per_point_frame {
        println!("vote: {ns:.2} ns per point and frame (wall)");
    }
}

/// Vote cost per point-frame across sizes: constant when the cost is linear in points × frames.
fn print_scaling(results: &[BenchResult]) {
    println!("\nscaling (linear in points × frames when ns per point-frame is flat):");
    println!(
        "{:>12} {:>10} {:>10} {:>14}",
        "points", "total s", "vote s", "vote ns/pt·fr"
    );
    for r in results {
        let vote = r.stages.iter().find(|s| s.name == "vote");
        println!(
            "{:>12} {:>10.2} {:>10.2} {:>14.2}",
            r.points,
            r.total_s,
            vote.map_or(f64::NAN, |v| v.seconds),
            r.vote_ns_per_point_frame.unwrap_or(f64::NAN)
        );
    }
}

#[cfg(test)]
mod tests {
    use super::parse_count;

    #[test]
    fn counts() {
        assert_eq!(parse_count("10M"), Ok(10_000_000));
        assert_eq!(parse_count("2.5m"), Ok(2_500_000));
        assert_eq!(parse_count("500k"), Ok(500_000));
        assert_eq!(parse_count("3000000"), Ok(3_000_000));
        assert!(parse_count("0").is_err() && parse_count("ten").is_err());
    }
}
